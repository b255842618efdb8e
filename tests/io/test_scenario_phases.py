"""Scenario tables: [[phases]], [deployer], [attitude] and tether.tension_reference."""

import copy
import hashlib
import json
import math

import numpy as np

import pytest

from tethersim.control.attitude import PDAttitudeControl, ThrusterAttitudeControl
from tethersim.control.deployer import Deployer
from tethersim.control.tension import ConstantTension, LinearFeedback
from tethersim.integrate.problem import PhaseEnd
from tethersim.io.scenario import Scenario, ScenarioError

#: A two-phase deployment with a deployer and PD attitude control, values as a user writes them.
PHASED = {
    "scenario": {"name": "phased"},
    "central_body": {"name": "earth"},
    "spacecraft": {"mass": "6400 kg", "Ix": "3000 kg m^2", "Iy": "12000 kg m^2", "Iz": "12000 kg m^2",
                   "exit_arm": "1 m"},
    "end_body": {"mass": "14 kg"},
    "tether": {"linear_density": "0.17 kg/km", "tension_reference": "exit"},
    "orbit": {"kind": "circular", "altitude": "280 km"},
    "initial": {"length": "10 m", "length_rate": "3 m/s", "phi": "0 deg", "phi_rate": "0 deg/s",
                "alpha": "3 deg", "alpha_rate": "0 deg/s"},
    "phases": [
        {"name": "stage 1",
         "tension": {"law": "linear_feedback", "a": 4.0, "b": 3.0, "c": 3.0, "l_c": "3.6 km"},
         "ends": [{"quantity": "length", "value": "3.5 km", "direction": "increasing"}]},
        {"name": "hold",
         "tension": {"law": "constant", "tension": "0.05 N"},
         "ends": [{"quantity": "duration", "value": "30 min"}, {"quantity": "angle", "value": "-10 deg"}]},
    ],
    "deployer": {"floor_tension": "0.01 N", "floor_rate_coefficient": "0.001 N s^2/m^2", "maximum_braking": "2 N"},
    "attitude": {"control": "pd", "proportional_gain": "5 N m/rad", "derivative_gain": "500 N m s/rad",
                 "maximum_torque": "0.5 N m", "reference_angle": "0 deg"},
    "simulation": {"duration": "4 h", "output_step": "60 s"},
}


@pytest.fixture
def document():
    return copy.deepcopy(PHASED)


def errors_of(document):
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_dict(document)
    return caught.value.errors


@pytest.fixture
def problem(document):
    return Scenario.from_dict(document).to_problem()


# ---- what a valid file builds --------------------------------------------------------------

def test_phases_are_built_in_order(problem) -> None:
    assert [phase.name for phase in problem.phases] == ["stage 1", "hold"]


def test_phase_law_is_built_with_si_values(problem) -> None:
    assert problem.phases[0].law == LinearFeedback(a=4.0, b=3.0, c=3.0, l_c=3600.0)


def test_second_phase_law(problem) -> None:
    assert problem.phases[1].law == ConstantTension(tension=0.05)


def test_phase_end_in_si(problem) -> None:
    assert problem.phases[0].ends == (PhaseEnd("length", 3500.0, "increasing"),)


@pytest.mark.parametrize(("index", "expected"), [(0, PhaseEnd("duration", 1800.0)),
                                                 (1, PhaseEnd("angle", -math.radians(10.0)))])
def test_several_ends_of_one_phase(problem, index, expected) -> None:
    assert problem.phases[1].ends[index] == expected


def test_no_single_law_with_phases(problem) -> None:
    assert problem.law is None


def test_deployer_limits_in_si(problem) -> None:
    assert problem.deployer == Deployer(0.01, 0.001, 2.0)


def test_pd_attitude_control_in_si(problem) -> None:
    assert problem.attitude == PDAttitudeControl(5.0, 500.0, 0.5, 0.0)


def test_thruster_attitude_control_in_si(document) -> None:
    document["attitude"] = {"control": "thrusters", "torque": "0.4 N m", "on_angle": "2 deg", "off_angle": "1 deg",
                            "rate_gain": "100 s", "reference_angle": "0 deg"}
    expected = ThrusterAttitudeControl(0.4, math.radians(2.0), math.radians(1.0), 100.0, 0.0)
    assert Scenario.from_dict(document).to_problem().attitude == expected


def test_tension_reference_is_read(problem) -> None:
    assert problem.tension_reference == "exit"


def test_tension_reference_is_lagrangian_when_not_given(document) -> None:
    del document["tether"]["tension_reference"]
    assert Scenario.from_dict(document).to_problem().tension_reference == "lagrangian"


def test_rendered_text_reads_back_to_the_same_problem(document, problem) -> None:
    assert Scenario.from_text(Scenario.from_dict(document).text).to_problem() == problem


# ---- bad input, one test per class, the message checked --------------------------------------

def _set(document, path, value):
    """Set ``value`` at a path of keys and list indices (``None`` deletes)."""
    target = document
    for part in path[:-1]:
        target = target[part]
    if value is None:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return document


@pytest.mark.parametrize(("path", "value", "message"), [
    (("phases", 1, "tension", "tension"), "1 m", 'phases[1].tension.tension = "1 m": has dimension [length]'),
    (("phases", 0, "tension", "P"), 1.0,
     'phases[0].tension.P: unknown key; the keys of [phases.tension] are "law", "a", "b", "c", "l_c"'),
    (("phases", 0, "nmae"), "x", "phases[0].nmae: unknown key; did you mean 'name'?"),
    (("phases", 0, "name"), None, "phases[0].name: missing; expected name of the phase"),
    (("phases", 0, "ends", 0, "quantity"), "lenght",
     'phases[0].ends[0].quantity = "lenght": expected one of "length", "duration", "angle", "length_rate", '
     '"spacecraft_angle"'),
    (("phases", 0, "ends", 0, "value"), "3.5 kg",
     'phases[0].ends[0].value = "3.5 kg": has dimension [mass]; expected m ([length]) (the deployed length l)'),
    (("phases", 1, "ends", 0, "value"), "-5 min",
     'phases[1].ends[0].value = "-5 min": must be positive'),
    (("phases", 0, "ends", 0, "direction"), "up",
     'phases[0].ends[0].direction = "up": expected one of "any", "increasing", "decreasing"'),
    (("phases", 0, "ends", 0, "value"), float("nan"), "phases[0].ends[0].value = nan: not finite; expected a finite value in m ([length])"),
    (("deployer", "maximum_braking"), "-5 mN",
     'deployer.maximum_braking = "-5 mN": a braking force must be positive; expected > 0 N, got -0.005 N'),
    (("deployer", "floor_tension"), "0 N",
     'deployer.floor_tension = "0 N": the deployer\'s friction must be positive; expected > 0 N, got 0 N'),
    (("deployer", "floor_rate_coefficient"), "1 N",
     'deployer.floor_rate_coefficient = "1 N"'),
    (("attitude", "proportional_gain"), "-5 N m/rad", 'attitude.proportional_gain = "-5 N m/rad": must be positive'),
    (("attitude", "control"), "pid", "attitude.control = \"pid\": expected one of \"pd\", \"thrusters\"; did you mean 'pd'?"),
    (("tether", "tension_reference"), "exits",
     'tether.tension_reference = "exits": expected one of "lagrangian", "exit"; did you mean \'exit\'?'),
])
def test_bad_value_is_named_with_its_field(document, path, value, message) -> None:
    errors = errors_of(_set(document, path, value))
    assert any(error.startswith(message) for error in errors), errors


def test_tension_and_phases_together_are_refused(document) -> None:
    document["tension"] = {"law": "constant", "tension": "1 N"}
    assert errors_of(document) == [
        "tension, phases: both [tension] and [[phases]] given; give one law in [tension], or a chain of [[phases]]"]


def test_neither_tension_nor_phases_is_refused(document) -> None:
    del document["phases"]
    assert errors_of(document) == [
        "tension, phases: neither given; give one law in [tension], or a chain of [[phases]]"]


def test_target_length_with_phases_is_refused(document) -> None:
    document["events"] = {"target_length": "5 km"}
    assert errors_of(document) == [
        'events.target_length, after_target: not used with [[phases]]; end a phase with [[phases.ends]] '
        'quantity = "length" instead']


def test_every_error_of_the_phases_is_reported_at_once(document) -> None:
    document["phases"][0]["tension"]["a"] = "x"
    document["phases"][1]["ends"][0]["value"] = "5 kg"
    assert len(errors_of(document)) == 2


# ---- law = "tabulated": a CSV history, relative to the scenario file --------------------------

HISTORY = "time [s],tension [N]\n0,0.05\n600,0.08\n1200,0.1\n"


@pytest.fixture
def tabulated_file(tmp_path, document):
    """A scenario file whose second phase replays ``history.csv`` next to it."""
    (tmp_path / "history.csv").write_text(HISTORY, encoding="utf-8")
    document["phases"][1]["tension"] = {"law": "tabulated", "file": "history.csv", "interpolation": "linear"}
    document["phases"][1]["ends"] = [{"quantity": "duration", "value": "15 min"}]
    path = tmp_path / "scenario.toml"
    path.write_text(Scenario.from_dict(document, source=str(path)).text, encoding="utf-8")
    return path


def test_tabulated_law_reads_the_file_next_to_the_scenario(tabulated_file) -> None:
    law = Scenario.from_toml(tabulated_file).to_problem().phases[1].law
    np.testing.assert_array_equal(law.history.value, [0.05, 0.08, 0.1])


def test_tabulated_law_interpolates_as_asked(tabulated_file) -> None:
    law = Scenario.from_toml(tabulated_file).to_problem().phases[1].law
    assert law.interpolation == "linear"


def test_missing_history_file_is_named_with_its_field(tabulated_file) -> None:
    (tabulated_file.parent / "history.csv").unlink()
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_toml(tabulated_file)
    assert caught.value.errors[0].startswith('phases[1].tension.file = "history.csv": ')


def test_bad_history_is_reported_with_its_row(tabulated_file) -> None:
    (tabulated_file.parent / "history.csv").write_text("time [s],tension [N]\n0,0.05\n600,-1\n", encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_toml(tabulated_file)
    assert "row 2" in caught.value.errors[0] and "negative" in caught.value.errors[0]


def test_interpolation_must_fit_the_history(tabulated_file) -> None:
    text = tabulated_file.read_text(encoding="utf-8").replace('interpolation = "linear"', 'interpolation = "cubic_spline"')
    tabulated_file.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_toml(tabulated_file)
    assert "expected 'linear' or 'pchip'" in caught.value.errors[0]


def test_tabulated_run_records_the_file_and_its_hash(tabulated_file) -> None:
    from tethersim.simulation import simulate

    ds = simulate(tabulated_file)
    parameters = json.loads(ds.attrs["phases"])[1]["law_parameters"]
    assert parameters["sha256"] == hashlib.sha256(HISTORY.encode("utf-8")).hexdigest()


# ---- law = "nominal_programme": track the run of a nominal law ---------------------------------

FEEDBACK_TABLE = {"law": "linear_feedback", "a": 4.0, "b": 3.0, "c": 3.0, "l_c": "8 km"}


@pytest.fixture
def tracking(document):
    """Deploy to 3.5 km, then an hour that tracks the run of a feedback law (no deployer)."""
    del document["deployer"], document["attitude"]
    document["tether"]["tension_reference"] = "lagrangian"
    document["events"] = {"on_slack": "clip"}
    document["simulation"] = {"duration": "3 h", "output_step": "30 s"}
    document["phases"][1] = {"name": "track", "tension": {"law": "nominal_programme", "k_l": 7.0, "k_v": 4.0,
                                                          "nominal": dict(FEEDBACK_TABLE)},
                             "ends": [{"quantity": "duration", "value": "1 h"}]}
    return document


def test_reading_a_nominal_programme_integrates_nothing(tracking, monkeypatch) -> None:
    import importlib

    from tethersim.control.tabulated import NominalTracking

    run_module = importlib.import_module("tethersim.integrate.run")  # the module, not the function

    def refuse(self):
        raise AssertionError("a scenario was integrated while it was read")

    monkeypatch.setattr(run_module._Driver, "run", refuse)
    assert isinstance(Scenario.from_dict(tracking).to_problem().phases[1].law, NominalTracking)


def test_the_run_builds_the_nominal_programme_from_the_nominal_run(tracking) -> None:
    from tethersim.control.tabulated import NominalProgramme
    from tethersim.integrate import run
    from tethersim.integrate.nominal import resolve_nominal_programmes

    problem = Scenario.from_dict(tracking).to_problem()
    assert isinstance(resolve_nominal_programmes(problem, run).phases[1].law, NominalProgramme)


def test_a_nominal_run_that_never_reaches_its_phase_is_refused_when_the_run_starts(tracking) -> None:
    from tethersim.integrate import ProblemError, run

    tracking["phases"][0]["ends"] = [{"quantity": "duration", "value": "4 h"}]  # beyond the 3 h run
    problem = Scenario.from_dict(tracking).to_problem()
    with pytest.raises(ProblemError, match="never reaches this phase"):
        run(problem)


def test_tracking_from_the_nominal_state_follows_the_nominal_run(tracking) -> None:
    from tethersim.integrate import run

    tracked = run(Scenario.from_dict(tracking).to_problem())
    nominal = copy.deepcopy(tracking)
    nominal["phases"][1]["tension"] = dict(FEEDBACK_TABLE)
    reference = run(Scenario.from_dict(nominal).to_problem())
    # Knots every 30 s: cubic Hermite reference, error O(h^4); measured 2.4e-4 m after an hour.
    np.testing.assert_allclose(tracked.state[-1, 4], reference.state[-1, 4], rtol=0, atol=5e-3)


def test_nominal_programme_needs_the_lagrangian_reference(tracking) -> None:
    tracking["tether"]["tension_reference"] = "exit"
    assert errors_of(tracking) == ['tether.tension_reference = "exit": a nominal_programme tracks the Lagrangian '
                                   'tension of its nominal run; expected "lagrangian"']


def test_nominal_law_errors_are_named_inside_the_phase(tracking) -> None:
    tracking["phases"][1]["tension"]["nominal"]["law"] = "nope"
    assert errors_of(tracking)[0].startswith("phases[1].tension.nominal")


def test_nominal_programme_is_refused_outside_a_phase(tracking) -> None:
    tracking["tension"] = tracking["phases"][1]["tension"]
    del tracking["phases"]
    assert errors_of(tracking) == ['tension.law = "nominal_programme": only in a [[phases]] entry (its reference '
                                   'is the run of the nominal law in that phase)']
