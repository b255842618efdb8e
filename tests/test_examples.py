"""Every bundled scenario in examples/ validates and runs to the end it is designed for, and gives
the numbers README.md quotes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tethersim.io.dataset import events_of
from tethersim.report.summaries import summary
from tethersim.io.scenario import Scenario
from tethersim.simulation import simulate

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCENARIOS = sorted(EXAMPLES.glob("*.toml"))


def test_the_examples_are_bundled() -> None:
    names = {path.stem for path in SCENARIOS}
    assert {"demo", "static", "dynamic", "attitude_off", "attitude_thrusters", "attitude_pd",
            "retrieval_uniform", "retrieval_bounded"} <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=[path.stem for path in SCENARIOS])
def test_example_validates(path: Path) -> None:
    assert Scenario.from_toml(path).name


@pytest.mark.parametrize("path", SCENARIOS, ids=[path.stem for path in SCENARIOS])
def test_example_runs_to_a_good_end(path: Path) -> None:
    assert summary(simulate(path))["ok"]


@pytest.fixture(scope="module")
def results():
    """The results of the examples whose numbers the README quotes."""
    names = ("static", "dynamic", "attitude_off", "attitude_thrusters", "attitude_pd",
             "retrieval_uniform", "retrieval_bounded")
    return {name: simulate(EXAMPLES / f"{name}.toml") for name in names}


@pytest.fixture(scope="module")
def runs(results):
    """The summaries of the examples whose numbers the README quotes."""
    return {name: summary(ds) for name, ds in results.items()}


def test_static_deployment_keeps_the_tether_near_the_vertical(runs) -> None:
    # Quasi-static angle of the programme: asin(4 c / 3) / 2 = 5.77 deg for c = 0.15.
    assert runs["static"]["max_abs_phi_deg"] < 7.0


def test_dynamic_deployment_swings_the_end_body_far_off_the_vertical(runs) -> None:
    assert runs["dynamic"]["max_abs_phi_deg"] > 45.0


def test_dynamic_deployment_is_braked_to_a_small_final_swing(runs) -> None:
    assert runs["dynamic"]["final_swing_amplitude_deg"] < 1.0


def test_attitude_control_off_lets_the_spacecraft_swing(runs) -> None:
    assert runs["attitude_off"]["max_abs_vertical_angle_deg"] > 45.0


@pytest.mark.parametrize(("name", "bound"), [("attitude_thrusters", 2.0), ("attitude_pd", 1.0)])
def test_attitude_control_on_holds_the_spacecraft_near_the_vertical(runs, name, bound) -> None:
    # Thrusters: the 2 deg dead band (the switching function includes 100 s of rate);
    # PD: within a degree under the largest tension moment.
    assert runs[name]["max_abs_vertical_angle_deg"] < bound


@pytest.mark.parametrize("name", ["attitude_thrusters", "attitude_pd"])
def test_attitude_control_uses_an_impulse(runs, name) -> None:
    assert runs[name]["control_impulse_n_m_s"] > 0.0


def test_uniform_retrieval_swings_wider_than_bounded_retrieval(runs) -> None:
    assert runs["retrieval_uniform"]["max_abs_phi_deg"] > 3 * runs["retrieval_bounded"]["max_abs_phi_deg"]


def test_bounded_retrieval_stays_within_its_bound(runs) -> None:
    from tethersim.control.tension import BoundedRetrieval

    law = Scenario.from_toml(EXAMPLES / "retrieval_bounded.toml").to_problem().law
    assert isinstance(law, BoundedRetrieval)
    omega = Scenario.from_toml(EXAMPLES / "retrieval_bounded.toml").to_problem().reference_rate()
    low, high = law.swing_bound(0.0, 0.0, omega)
    # The bound is proven for rho = 0, Delta = 0; this heavy tether with a 1 m arm stays inside it too.
    assert math.degrees(max(abs(low), abs(high))) > runs["retrieval_bounded"]["max_abs_phi_deg"]


@pytest.mark.parametrize("name", ["retrieval_uniform", "retrieval_bounded"])
def test_retrievals_end_at_the_minimum_length(runs, name) -> None:
    assert runs[name]["status"] == "retracted"


# ---- the numbers README.md quotes ("Missions"), to the digits it quotes ---------------------------------
# Each number is rounded as the README writes it: "1564 N m s" is round(value) == 1564, "5.9 deg"
# is round(value, 1) == 5.9, "4.7e-4 m/s^2" two significant digits. The YES2 numbers are checked
# in tests/test_yes2.py, those of the YES2 return in tests/test_return.py.


def significant(value: float, digits: int) -> float:
    """``value`` rounded to ``digits`` significant digits."""
    return float(f"{value:.{digits - 1}e}")


def switch_time(ds) -> float:
    """Time [s] of the first law switch (the end of the first phase)."""
    return next(e["time"] for e in events_of(ds) if e["kind"] == "law_switch")


def run_out(ds) -> np.ndarray:
    """The tether angle phi [rad] up to the first law switch."""
    return np.asarray(ds["phi"].values)[np.asarray(ds["time"].values) <= switch_time(ds)]


def last_orbit_half_range(ds, name: str) -> float:
    """Half the range of a variable over the last orbital period of the run (an amplitude)."""
    time = np.asarray(ds["time"].values)
    values = np.asarray(ds[name].values)[time >= time[-1] - float(ds.attrs["orbital_period_s"])]
    return 0.5 * float(values.max() - values.min())


def bounded_retrieval_bound() -> float:
    """The proven swing bound [rad] of examples/retrieval_bounded.toml (its largest |phi|)."""
    problem = Scenario.from_toml(EXAMPLES / "retrieval_bounded.toml").to_problem()
    return max(abs(end) for end in problem.law.swing_bound(0.0, 0.0, problem.reference_rate()))


#: (what the README says, its number as written, the value of the run, the rounding).
README_NUMBERS = [
    ("static: quasi-static angle asin(4c/3)/2 = 5.8 deg", 5.8,
     lambda r, s: math.degrees(math.asin(4 * 0.15 / 3) / 2), lambda v: round(v, 1)),
    ("static: 500 m out to 19 km in about six hours", 6,
     lambda r, s: switch_time(r["static"]) / 3600, lambda v: round(v)),
    ("static: largest swing 5.9 deg", 5.9, lambda r, s: s["static"]["max_abs_phi_deg"], lambda v: round(v, 1)),
    ("dynamic: the run-out swings the end body 60 deg off the vertical", 60,
     lambda r, s: math.degrees(np.abs(run_out(r["dynamic"])).max()), lambda v: round(v)),
    ("dynamic: ... by 15 km (55 minutes)", 55, lambda r, s: switch_time(r["dynamic"]) / 60, lambda v: round(v)),
    ("dynamic: an overshoot to 26 km", 26, lambda r, s: float(r["dynamic"]["l"].max()) / 1e3, lambda v: round(v)),
    ("dynamic: 19.5 km after three orbits", 19.5, lambda r, s: s["dynamic"]["final_length_m"] / 1e3,
     lambda v: round(v, 1)),
    ("dynamic: three orbits", 3, lambda r, s: s["dynamic"]["duration_orbits"], lambda v: round(v)),
    ("attitude off: the body axis up to 106 deg from the local vertical", 106,
     lambda r, s: s["attitude_off"]["max_abs_vertical_angle_deg"], lambda v: round(v)),
    ("attitude off: librating by about 43 deg (half its range over the last orbit)", 43,
     lambda r, s: math.degrees(last_orbit_half_range(r["attitude_off"], "spacecraft_vertical_angle")),
     lambda v: round(v)),
    ("thrusters: within 1.7 deg", 1.7, lambda r, s: s["attitude_thrusters"]["max_abs_vertical_angle_deg"],
     lambda v: round(v, 1)),
    ("thrusters: 1564 N m s of impulse", 1564, lambda r, s: s["attitude_thrusters"]["control_impulse_n_m_s"],
     lambda v: round(v)),
    ("PD: within 0.2 deg", 0.2, lambda r, s: s["attitude_pd"]["max_abs_vertical_angle_deg"], lambda v: round(v, 1)),
    ("PD: 1968 N m s", 1968, lambda r, s: s["attitude_pd"]["control_impulse_n_m_s"], lambda v: round(v)),
    *[(f"{name}: micro-acceleration up to 4.7e-4 m/s^2", 4.7e-4,
       lambda r, s, name=name: s[name]["max_sensed_acceleration_m_per_s2"], lambda v: significant(v, 2))
      for name in ("attitude_off", "attitude_thrusters", "attitude_pd")],
    *[(f"{name}: micro-acceleration up to 4.8e-5 g", 4.8e-5,
       lambda r, s, name=name: s[name]["max_sensed_acceleration_g0"], lambda v: significant(v, 2))
      for name in ("attitude_off", "attitude_thrusters", "attitude_pd")],
    *[(f"{name}: 20 km in to 2 km in 3.7 orbits", 3.7, lambda r, s, name=name: s[name]["duration_orbits"],
       lambda v: round(v, 1)) for name in ("retrieval_uniform", "retrieval_bounded")],
    ("uniform retrieval: the swing grows to 21 deg", 21, lambda r, s: s["retrieval_uniform"]["max_abs_phi_deg"],
     lambda v: round(v)),
    ("bounded retrieval: its proven bound (7.7 deg)", 7.7, lambda r, s: math.degrees(bounded_retrieval_bound()),
     lambda v: round(v, 1)),
    ("bounded retrieval: at most 5.7 deg", 5.7, lambda r, s: s["retrieval_bounded"]["max_abs_phi_deg"],
     lambda v: round(v, 1)),
]


@pytest.mark.parametrize(("quoted", "value", "rounding"), [case[1:] for case in README_NUMBERS],
                         ids=[case[0] for case in README_NUMBERS])
def test_the_readme_quotes_the_run_to_its_digits(results, runs, quoted, value, rounding) -> None:
    measured = value(results, runs)
    assert rounding(measured) == quoted, f"the run gives {measured!r}"


def test_the_static_programme_holds_the_tether_ahead_of_the_vertical(results) -> None:
    # The README: "5.8 deg ahead of the vertical" during the programme. CONVENTIONS.md: phi < 0 is ahead.
    ds = results["static"]
    programme = np.asarray(ds["time"].values) <= switch_time(ds)
    assert np.max(np.asarray(ds["phi"].values)[programme]) < 0.0


def test_the_dynamic_final_swing_is_below_a_tenth_of_a_degree(runs) -> None:
    # The README: "a final swing below 0.1 deg".
    assert runs["dynamic"]["final_swing_amplitude_deg"] < 0.1


def test_the_dynamic_run_out_swings_the_end_body_ahead_of_the_vertical(results) -> None:
    # The README: "60 deg ahead of the vertical". CONVENTIONS.md: phi < 0 is ahead.
    phi = run_out(results["dynamic"])
    assert phi[np.argmax(np.abs(phi))] < 0.0


def test_the_readme_quotes_these_numbers() -> None:
    # The table above is the README's: each number, as written, is in its Missions section.
    readme = (EXAMPLES.parent / "README.md").read_text(encoding="utf-8")
    text = " ".join(readme.split("## Missions", 1)[1].split("\n## ", 1)[0].split())
    written = {"5.8 deg` ahead", "about six hours", "below 0.1 deg", "5.9 deg", "60 deg ahead", "(55 minutes)",
               "26 km", "19.5 km", "106 deg", "about 43 deg", "1.7 deg", "1564 N m s", "0.2 deg", "1968 N m s", "4.7e-4 m/s^2",
               "4.8e-5 g", "3.7 orbits", "21 deg", "(7.7 deg)", "5.7 deg"}
    assert sorted(w for w in written if w not in text) == []
