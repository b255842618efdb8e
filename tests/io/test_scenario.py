"""The scenario layer: TOML and dicts in, a checked core Problem out, every error at once."""

import copy
import hashlib
import math
import tomllib
from pathlib import Path

import numpy.testing as npt
import pytest

from tethersim.control.tension import ExponentialDeployment, LinearFeedback, UniformDeployment
from tethersim.integrate.problem import EllipticOrbit, Problem
from tethersim.model.parameters import CENTRAL_BODIES
from tethersim.io.scenario import Scenario, ScenarioError

DEMO = Path(__file__).resolve().parents[2] / "examples" / "demo.toml"
EARTH = CENTRAL_BODIES["earth"]

#: The demo scenario written with plain SI numbers only.
DEMO_IN_SI = {
    "scenario": {"name": "demo"},
    "central_body": {"name": "earth"},
    "spacecraft": {"mass": 6000.0, "Ix": 3000.0, "Iy": 12000.0, "Iz": 12000.0, "exit_arm": 1.2},
    "end_body": {"mass": 20.0},
    "tether": {"linear_density": 2e-4},
    "orbit": {"kind": "circular", "altitude": 330_000.0},
    "initial": {"length": 100.0, "length_rate": 3.0, "phi": 0.0, "phi_rate": 0.0, "alpha": 0.0, "alpha_rate": 0.0},
    "tension": {"law": "linear_feedback", "a": 4.0, "b": 3.0, "c": 3.1145, "l_c": 25_000.0},
    "events": {"on_slack": "clip"},
    "simulation": {"duration_orbits": 3, "output_step": 10.0},
}


@pytest.fixture
def document():
    """The demo scenario as nested dicts (values as written in the file), a fresh copy per test."""
    return tomllib.loads(DEMO.read_text(encoding="utf-8"))


def changed(document, **values):
    """A copy of ``document`` with ``table__key=value`` set (``None`` removes the key)."""
    result = copy.deepcopy(document)
    for dotted, value in values.items():
        table, key = dotted.split("__")
        if value is None:
            result[table].pop(key)
        else:
            result[table][key] = value
    return result


def errors_of(document):
    """The messages of the ScenarioError raised for ``document``."""
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_dict(document)
    return caught.value.errors


def problem_of(document):
    return Scenario.from_dict(document).to_problem()


# ---- the demo ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def demo_problem():
    return Scenario.from_toml(DEMO).to_problem()


@pytest.mark.parametrize(
    ("quantity", "expected"),
    [
        (lambda p: p.params.m1_0, 6000.0),
        (lambda p: p.params.m2, 20.0),
        (lambda p: p.params.rho, 2e-4),
        (lambda p: p.params.Ix, 3000.0),
        (lambda p: p.params.Iy, 12000.0),
        (lambda p: p.params.Iz, 12000.0),
        (lambda p: p.params.Delta, 1.2),
        (lambda p: p.params.mu, EARTH.mu),
        (lambda p: p.orbit.radius, 6_378_137.0 + 330_000.0),
        (lambda p: p.initial.l, 100.0),
        (lambda p: p.initial.l_dot, 3.0),
        (lambda p: p.initial.phi, 0.0),
        (lambda p: p.initial.alpha_dot, 0.0),
        (lambda p: p.law.l_c, 25_000.0),
        (lambda p: p.output_step, 10.0),
        (lambda p: p.solver.tolerance, 1e-14),
    ],
)
def test_demo_converts_to_si(demo_problem, quantity, expected):
    npt.assert_allclose(quantity(demo_problem), expected, rtol=1e-15)


def test_demo_runs_three_orbits(demo_problem):
    npt.assert_allclose(demo_problem.duration, 3.0 * demo_problem.orbital_period(), rtol=1e-15)


@pytest.mark.parametrize(
    ("setting", "expected"),
    [
        (lambda p: type(p.law), LinearFeedback),
        (lambda p: p.orbit.kind, "circular"),
        (lambda p: p.events.on_slack, "clip"),
        (lambda p: p.events.target_length, None),
        (lambda p: p.formulation, "coupled"),
        (lambda p: p.dimensionless, False),
        (lambda p: p.solver.engine, "heyoka"),
    ],
)
def test_demo_settings(demo_problem, setting, expected):
    assert setting(demo_problem) == expected


def test_demo_is_a_problem(demo_problem):
    assert isinstance(demo_problem, Problem)


def test_text_of_a_file_is_the_file():
    assert Scenario.from_toml(DEMO).text == DEMO.read_text(encoding="utf-8")


def test_sha256_is_the_digest_of_the_text():
    assert Scenario.from_toml(DEMO).sha256 == hashlib.sha256(DEMO.read_bytes()).hexdigest()


def test_source_of_a_file_is_its_path():
    assert Scenario.from_toml(DEMO).source == str(DEMO)


# ---- SI numbers, unit strings and the canonical text --------------------------------------


def test_si_numbers_and_unit_strings_give_the_same_problem(demo_problem):
    assert problem_of(DEMO_IN_SI) == demo_problem


def test_canonical_text_reads_back_to_the_same_problem(document):
    scenario = Scenario.from_dict(document)
    assert Scenario.from_text(scenario.text).to_problem() == scenario.to_problem()


def test_canonical_text_does_not_depend_on_how_values_were_written(document):
    with_units = Scenario.from_dict(changed(document, scenario__description=None)).sha256
    assert Scenario.from_dict(DEMO_IN_SI).sha256 == with_units


def test_canonical_text_does_not_depend_on_key_order():
    reversed_document = {table: dict(reversed(keys.items())) for table, keys in reversed(DEMO_IN_SI.items())}
    assert Scenario.from_dict(reversed_document).text == Scenario.from_dict(DEMO_IN_SI).text


def test_canonical_text_comments_each_value_with_its_unit():
    text = Scenario.from_dict(DEMO_IN_SI).text
    assert "linear_density = 0.0002  # tether linear density rho (0: massless) [kg/m], >= 0 kg/m" in text.splitlines()


# ---- bad values: one error class each ------------------------------------------------------


@pytest.mark.parametrize(
    ("values", "message"),
    [
        # wrong type
        (
            {"spacecraft__mass": [6000]},
            "spacecraft.mass = [6000]: expected a number (in kg) or a string with a unit, such as '1.5 kg'",
        ),
        (
            {"spacecraft__mass": True},
            "spacecraft.mass = true: a boolean is not a number; expected a number (in kg) "
            "or a string with a unit, such as '1.5 kg'",
        ),
        ({"simulation__dimensionless": 1}, "simulation.dimensionless = 1: expected true or false"),
        ({"scenario__name": 3}, "scenario.name = 3: expected a string"),
        # out of range, or not one of the words
        ({"simulation__tolerance": 1.0}, "simulation.tolerance = 1.0: not a usable tolerance; expected in (0, 0.001]"),
        ({"events__on_target": "maybe"}, 'events.on_target = "maybe": expected one of "stop", "switch"'),
        (
            {"simulation__engine": "heyoak"},
            "simulation.engine = \"heyoak\": expected one of \"heyoka\", \"scipy\"; did you mean 'heyoka'?",
        ),
        # wrong dimension, not finite
        ({"initial__length": "30 kg"}, 'initial.length = "30 kg": has dimension [mass]; expected m ([length])'),
        ({"initial__length": "nan m"}, 'initial.length = "nan m": not finite; expected a finite value in m ([length])'),
        ({"initial__length": math.inf}, "initial.length = inf: not finite; expected a finite value in m ([length])"),
        ({"end_body__mass": math.nan}, "end_body.mass = nan: not finite; expected a finite value in kg ([mass])"),
        (
            {"initial__phi": "0.1"},
            'initial.phi = "0.1": lacks an angle unit (such as rad or deg); expected rad (an angle)',
        ),
        # physically impossible
        ({"initial__length": 0}, "initial.length = 0: the deployed length must be positive; expected > 0 m"),
        (
            {"spacecraft__mass": "-5 kg"},
            'spacecraft.mass = "-5 kg": a mass must be positive; expected > 0 kg, got -5 kg',
        ),
        (
            {"tether__linear_density": -1e-4},
            "tether.linear_density = -0.0001: a density cannot be negative; expected >= 0 kg/m",
        ),
        (
            {"orbit__altitude": "-10 km"},
            'orbit.altitude = "-10 km": the orbit would be at or below the surface; expected > 0 m, got -10000 m',
        ),
        ({"orbit__altitude": 0}, "orbit.altitude = 0: the orbit would be at or below the surface; expected > 0 m"),
        (
            {"spacecraft__Iz": 0},
            "spacecraft.Iz = 0: a principal moment of inertia must be positive; expected > 0 kg m^2",
        ),
        (
            {"spacecraft__Iz": "20000 kg m^2"},
            "spacecraft.Ix, spacecraft.Iy, spacecraft.Iz = 3000.0, 12000.0, 20000.0 kg m^2: principal moments "
            "of a rigid body must satisfy the triangle inequality (each at most the sum of the other two)",
        ),
        (
            {"spacecraft__exit_arm": "-1 m"},
            'spacecraft.exit_arm = "-1 m": a distance cannot be negative; expected >= 0 m, got -1 m',
        ),
        (
            {"initial__length": "40000 km"},
            "initial.length = 40000000.0 m: exceeds the stored tether (30000000.0 m)",
        ),
        (
            {"events__target_length": "40000 km"},
            'events.target_length = "40000 km": beyond the stored tether; expected < 30000000 m '
            "(spacecraft.mass / tether.linear_density)",
        ),
        (
            {"simulation__duration_orbits": None, "simulation__duration": "0 s"},
            'simulation.duration = "0 s": the duration must be positive; expected > 0 s, got 0 s',
        ),
        (
            {"simulation__output_step": "10 h"},
            "simulation.output_step = 36000.0 s: must be positive and at most the duration",
        ),
        # unknown and missing keys
        (
            {"tether__linear_densty": "0.2 kg/km"},
            "tether.linear_densty: unknown key; did you mean 'linear_density'?",
        ),
        ({"spacecraft__ix": 3000}, "spacecraft.ix: unknown key; did you mean 'Ix'?"),
        (
            {"tension__rate": "2 m/s"},
            'tension.rate: not a key of law = "linear_feedback"; its keys are "law", "a", "b", "c", "l_c"',
        ),
        (
            {"spacecraft__mass": None},
            "spacecraft.mass: missing; expected spacecraft mass m1_0, including the stored tether [kg], > 0 kg",
        ),
        (
            {"initial__length_rate": None},
            "initial.length_rate: missing; the tension law 'linear_feedback' needs the initial deployment rate "
            "[m/s] (only a length programme implies it)",
        ),
        (
            {"simulation__duration_orbits": None},
            "simulation.duration: missing; give duration [s] or duration_orbits [orbits of the reference orbit]",
        ),
        (
            {"simulation__duration": "3 h"},
            'simulation.duration, simulation.duration_orbits = "3 h", 3: give exactly one of duration [s] '
            "and duration_orbits [orbits], not both",
        ),
        # the law's own checks, named by the TOML field
        ({"tension__l_c": "-3 km"}, 'tension.l_c = "-3 km": the commanded length must be positive'),
        (
            {"tension__law": "linear_feedbak"},
            'tension.law = "linear_feedbak": expected one of "constant", "linear_feedback", "uniform", '
            "\"exponential\", \"bounded_retrieval\", \"tabulated\", \"nominal_programme\"; did you mean 'linear_feedback'?",
        ),
        # the central body
        (
            {"central_body__mu": "1e14 m^3/s^2"},
            'central_body.name, central_body.mu = "earth", "1e14 m^3/s^2": give either name or both mu '
            "and radius, not both",
        ),
        (
            {"central_body__name": "eart"},
            "central_body.name = \"eart\": expected one of \"earth\", \"moon\", \"mars\"; did you mean 'earth'?",
        ),
        # events
        (
            {"events__on_target": "switch", "events__target_length": "20 km"},
            'after_target: missing table; events.on_target = "switch" needs the law to switch to',
        ),
    ],
)
def test_bad_value_is_reported_with_field_value_and_expectation(document, values, message):
    assert errors_of(changed(document, **values)) == [message]


@pytest.mark.parametrize(
    ("tables", "message"),
    [
        ({"spacecraft": None}, "spacecraft: missing table [spacecraft]"),
        ({"spacecrat": {}}, "spacecrat: unknown table; did you mean 'spacecraft'?"),
        ({"spacecraft": 5}, "spacecraft = 5: expected a table [spacecraft]"),
        ({"orbit": {"kind": "parabolic"}}, 'orbit.kind = "parabolic": expected one of "circular", "elliptic"'),
        ({"orbit": {"altitude": "330 km"}}, 'orbit.kind: missing; expected one of "circular", "elliptic"'),
        ({"central_body": {"mu": 3.9e14}}, "central_body.radius: missing; with mu given, radius is needed too"),
        (
            {"orbit": {"kind": "elliptic", "perigee_altitude": "300 km", "apogee_altitude": "200 km", "true_anomaly": 0}},
            'orbit.apogee_altitude = "200 km": below the perigee altitude; expected >= perigee_altitude (300000 m)',
        ),
        (
            {"orbit": {"kind": "elliptic", "perigee_altitude": "-1 km", "apogee_altitude": "200 km", "true_anomaly": 0}},
            'orbit.perigee_altitude = "-1 km": the orbit would be at or below the surface; expected > 0 m, got -1000 m',
        ),
        (
            {"orbit": {"kind": "elliptic", "apogee_altitude": "200 km", "true_anomaly": 0}},
            "orbit.perigee_altitude: missing; expected perigee altitude above the surface [m], > 0 m",
        ),
        (
            {"orbit": {"kind": "elliptic", "altitude": "300 km", "perigee_altitude": 3e5, "apogee_altitude": 4e5, "true_anomaly": 0}},
            'orbit.altitude: not a key of kind = "elliptic"; its keys are "kind", "perigee_altitude", '
            '"apogee_altitude", "true_anomaly"',
        ),
        (
            {"after_target": {"law": "constant", "tension": "1 N"}},
            'after_target: the table is given, but events.on_target = "stop"; set on_target = "switch" '
            "or remove [after_target]",
        ),
    ],
)
def test_bad_table_is_reported(document, tables, message):
    result = copy.deepcopy(document)
    for name, table in tables.items():
        if table is None:
            result.pop(name)
        else:
            result[name] = table
    assert errors_of(result) == [message]


def test_several_errors_are_reported_at_once(document):
    bad = changed(document, spacecraft__mass=-1, spacecraft__ix=3, orbit__altitude="3 kg", simulation__engine="scipi")
    assert errors_of(bad) == [
        "spacecraft.mass = -1: a mass must be positive; expected > 0 kg",
        "spacecraft.ix: unknown key; did you mean 'Ix'?",
        'orbit.altitude = "3 kg": has dimension [mass]; expected m ([length])',
        "simulation.engine = \"scipi\": expected one of \"heyoka\", \"scipy\"; did you mean 'scipy'?",
    ]


def test_error_text_lists_every_error_on_its_own_line(document):
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_dict(changed(document, spacecraft__mass=-1, end_body__mass=0))
    assert str(caught.value).splitlines() == caught.value.errors


def test_scenario_error_is_a_value_error():
    assert issubclass(ScenarioError, ValueError)


def test_a_document_that_is_not_a_table_is_an_error():
    assert errors_of([1]) == ["the scenario = [1]: expected a table of tables, such as [scenario]"]


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[scenario]\nname = 'demo'\n[spacecraft]\nmass = 6000 kg\n", "(at line 4, column 13)"),
        ("[scenario]\nname = 'demo'\n[spacecraft]\nmass = 6000 kg\n", 'a value with a unit is a string: mass = "6000 kg"'),
        ("[scenario]\nname = 'demo'\n[scenario]\n", "(at line 3,"),
    ],
)
def test_toml_syntax_error_names_the_line(text, fragment):
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_text(text, source="bad.toml")
    assert fragment in str(caught.value)


def test_toml_syntax_error_names_the_source():
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_text("x = = 1\n", source="bad.toml")
    assert str(caught.value).startswith("bad.toml: TOML syntax error:")


# ---- legal edge cases ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("values", "quantity"),
    [
        ({"tether__linear_density": 0}, lambda p: p.params.rho),
        ({"tether__linear_density": "0 kg/km"}, lambda p: p.params.rho),
        ({"spacecraft__exit_arm": 0}, lambda p: p.params.Delta),
    ],
)
def test_massless_tether_and_zero_arm_are_legal(document, values, quantity):
    assert quantity(problem_of(changed(document, **values))) == 0.0


def test_custom_central_body(document):
    body = {"mu": "4.9028e12 m^3/s^2", "radius": "1737.4 km"}
    problem = problem_of({**document, "central_body": body})
    npt.assert_allclose(problem.orbit.radius, 1_737_400.0 + 330_000.0, rtol=1e-15)


def test_duration_in_time_units(document):
    problem = problem_of(changed(document, simulation__duration_orbits=None, simulation__duration="2 h"))
    assert problem.duration == 7200.0


def test_output_step_defaults_to_a_thousandth_of_the_duration(document):
    problem = problem_of(
        changed(document, simulation__duration_orbits=None, simulation__duration="2 h", simulation__output_step=None)
    )
    npt.assert_allclose(problem.output_step, 7.2, rtol=1e-15)


def test_switch_at_target_builds_the_law_after_target(document):
    switching = changed(document, events__on_target="switch", events__target_length="25 km")
    switching["after_target"] = {"law": "constant", "tension": "0.5 N"}
    assert problem_of(switching).events.law_after_target.tension == 0.5


def test_events_table_is_optional(document):
    without_events = {name: table for name, table in document.items() if name != "events"}
    assert problem_of(without_events).events.on_slack == "stop"


# ---- elliptic orbits -----------------------------------------------------------------------


def elliptic(document, true_anomaly):
    orbit = {"kind": "elliptic", "perigee_altitude": "300 km", "apogee_altitude": "1500 km", "true_anomaly": true_anomaly}
    return problem_of({**document, "orbit": orbit})


@pytest.mark.parametrize("true_anomaly", ["0 deg", "45 deg", "180 deg", "-100 deg"])
def test_elliptic_orbit_satisfies_vis_viva(document, true_anomaly):
    orbit = elliptic(document, true_anomaly).orbit
    speed_squared = orbit.r_dot**2 + (orbit.r * orbit.theta_dot) ** 2
    npt.assert_allclose(speed_squared, EARTH.mu * (2.0 / orbit.r - 1.0 / orbit.semi_major_axis), rtol=1e-13)


@pytest.mark.parametrize("true_anomaly", ["0 deg", "45 deg", "180 deg", "-100 deg"])
def test_elliptic_orbit_radius_follows_the_conic(document, true_anomaly):
    orbit = elliptic(document, true_anomaly).orbit
    r_perigee, r_apogee = EARTH.radius + 300e3, EARTH.radius + 1500e3
    e = (r_apogee - r_perigee) / (r_apogee + r_perigee)
    p = 2.0 * r_perigee * r_apogee / (r_perigee + r_apogee)
    npt.assert_allclose(orbit.r, p / (1.0 + e * math.cos(math.radians(float(true_anomaly.split()[0])))), rtol=1e-14)


def test_elliptic_semi_major_axis_is_the_mean_radius(document):
    orbit = elliptic(document, "10 deg").orbit
    npt.assert_allclose(orbit.semi_major_axis, EARTH.radius + 900e3, rtol=1e-15)


def test_elliptic_orbit_is_the_core_orbit(document):
    assert isinstance(elliptic(document, "10 deg").orbit, EllipticOrbit)


def test_dimensionless_form_needs_a_circular_orbit(document):
    orbit = {"kind": "elliptic", "perigee_altitude": "300 km", "apogee_altitude": "400 km", "true_anomaly": 0}
    bad = {**changed(document, simulation__dimensionless=True), "orbit": orbit}
    assert errors_of(bad) == ["simulation.dimensionless = true: the dimensionless form exists for circular orbits only"]


# ---- length programmes ---------------------------------------------------------------------


def programme(document, law, length_rate=None):
    """The demo with a length programme (which cannot clip the tension)."""
    result = changed(document, events__on_slack="stop", initial__length_rate=length_rate)
    result["tension"] = law
    return result


def test_uniform_programme_without_rate_starts_at_its_rate(document):
    problem = problem_of(programme(document, {"law": "uniform", "rate": "3 m/s"}))
    assert problem.initial.l_dot == 3.0


def test_exponential_programme_without_rate_starts_at_c_omega_l0(document):
    problem = problem_of(programme(document, {"law": "exponential", "c": 0.2}))
    npt.assert_allclose(problem.initial.l_dot, 0.2 * problem.reference_rate() * 100.0, rtol=1e-15)


@pytest.mark.parametrize(
    ("law", "law_class"),
    [({"law": "uniform", "rate": "3 m/s"}, UniformDeployment), ({"law": "exponential", "c": 0.2}, ExponentialDeployment)],
)
def test_programme_builds_its_law(document, law, law_class):
    assert type(problem_of(programme(document, law)).law) is law_class


def test_programme_with_the_same_rate_given_is_legal(document):
    problem = problem_of(programme(document, {"law": "uniform", "rate": "3 m/s"}, length_rate="3 m/s"))
    assert problem.initial.l_dot == 3.0


def test_programme_with_another_rate_given_is_an_error(document):
    bad = programme(document, {"law": "uniform", "rate": "3 m/s"}, length_rate="2 m/s")
    assert errors_of(bad) == ["initial.length_rate = 2.0 m/s: the 'uniform' programme requires 3.0 m/s at the start"]


def test_programme_cannot_clip_the_tension(document):
    bad = changed(programme(document, {"law": "uniform", "rate": "2 m/s"}), events__on_slack="clip")
    assert errors_of(bad) == [
        "events.on_slack = 'clip' with the length programme 'uniform': a clipped tension would no longer "
        "follow the programme; use on_slack = 'stop'"
    ]


def test_name_is_the_scenario_name():
    assert Scenario.from_toml(DEMO).name == "demo"
