"""Every bundled scenario in examples/ validates and runs to the end it is designed for."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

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
def runs():
    """The summaries of the examples whose numbers the README quotes."""
    names = ("static", "dynamic", "attitude_off", "attitude_thrusters", "attitude_pd",
             "retrieval_uniform", "retrieval_bounded")
    return {name: summary(simulate(EXAMPLES / f"{name}.toml")) for name in names}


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
