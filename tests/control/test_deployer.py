"""The brake-only deployer: limits, located limit events, and the exit/Lagrangian tension."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tethersim.control.deployer import Deployer, DeployerError, momentum_flux
from tethersim.control.tension import CallableTension, ConstantTension, LinearFeedback
from tethersim.integrate import run
from tethersim.integrate.problem import EventSettings
from tethersim.model._generated import mass_functions

from conftest import circular_rate

OMEGA = circular_rate()
PERIOD = 2 * math.pi / OMEGA
DEPLOYER = Deployer(floor_tension=0.02, floor_rate_coefficient=0.004, maximum_braking=0.3)
FEEDBACK = LinearFeedback(a=4.0, b=3.0, c=3.11, l_c=8e3)


# ---- unit ---------------------------------------------------------------------------------

def test_floor_grows_with_the_square_of_the_rate() -> None:
    assert DEPLOYER.floor(3.0) == pytest.approx(0.02 + 0.004 * 9.0, rel=1e-15)


def test_ceiling_is_the_floor_plus_the_braking() -> None:
    assert DEPLOYER.ceiling(3.0) == pytest.approx(0.02 + 0.004 * 9.0 + 0.3, rel=1e-15)


def test_momentum_flux_is_half_rho_l_dot_squared() -> None:
    # docs/model.md, section 6: at 5 m/s and 0.3 kg/km the flux is 3.75e-3 N.
    assert momentum_flux(3e-4, 5.0) == pytest.approx(3.75e-3, rel=1e-15)


@pytest.mark.parametrize(("values", "message"), [
    ((0.0, 0.0, 1.0), "deployer.floor_tension = 0.0 N: must be positive"),
    ((0.1, -1.0, 1.0), "deployer.floor_rate_coefficient = -1.0 N s2 m-2: must be at least 0"),
    ((0.1, 0.0, 0.0), "deployer.maximum_braking = 0.0 N: must be positive"),
    ((math.nan, 0.0, 1.0), "deployer.floor_tension = nan: expected a finite number"),
])
def test_impossible_limits_are_refused(values, message) -> None:
    with pytest.raises(DeployerError, match=f"^{message.replace('(', '[(]').replace(')', '[)]')}$"):
        Deployer(*values)


# ---- runs ---------------------------------------------------------------------------------

@pytest.fixture
def braked(make_problem):
    """A feedback deployment from 200 m at 3 m/s held to the deployer's limits, one orbit."""
    problem = make_problem(FEEDBACK, duration=PERIOD, output_step=20.0, l=200.0, l_dot=3.0, phi=0.02,
                           events=EventSettings(on_slack="clip"))
    return replace(problem, deployer=DEPLOYER, tension_reference="exit")


@pytest.fixture
def braked_run(braked):
    return run(braked)


def exit_tension(trajectory, problem):
    return trajectory.tension + momentum_flux(problem.params.rho, trajectory.state[:, 5])


def test_both_limits_act_during_the_run(braked_run) -> None:
    kinds = {e.kind for e in braked_run.events}
    assert {"deployer_floor", "deployer_ceiling", "deployer_release"} <= kinds


def test_exit_tension_never_falls_below_the_floor(braked_run, braked) -> None:
    floor = DEPLOYER.floor(braked_run.state[:, 5])
    # 1e-12 N: round-off of the tension evaluated from the state.
    assert np.all(exit_tension(braked_run, braked) >= floor - 1e-12)


def test_exit_tension_never_exceeds_the_ceiling(braked_run, braked) -> None:
    assert np.all(exit_tension(braked_run, braked) <= DEPLOYER.ceiling(braked_run.state[:, 5]) + 1e-12)


def law_demand(state, problem) -> np.ndarray:
    """The feedback law's demand [N] at full states (as exit tension, since tension_reference = exit)."""
    p = problem.params
    l, l_dot = state[:, 4], state[:, 5]
    _, _, I_C, _ = mass_functions(l, p.m1_0, p.m2, p.rho)
    m_star = I_C / l**2
    return m_star * OMEGA**2 * (FEEDBACK.a * (l - FEEDBACK.l_c) + FEEDBACK.b * l_dot / OMEGA + FEEDBACK.c * FEEDBACK.l_c)


def test_demand_equals_the_limit_at_each_limit_event(braked_run, braked) -> None:
    # (The run starts below the floor: that first event at t = 0 is a start, not a crossing.)
    times = [e.time for e in braked_run.events
             if e.kind in ("deployer_floor", "deployer_ceiling", "deployer_release") and e.time > 0.0]
    index = [int(np.flatnonzero(braked_run.time == t)[0]) for t in times]
    state = braked_run.state[index]
    demand = law_demand(state, braked)
    floor, ceiling = DEPLOYER.floor(state[:, 5]), DEPLOYER.ceiling(state[:, 5])
    limit = np.where(np.abs(demand - ceiling) < np.abs(demand - floor), ceiling, floor)
    # Located events: the demand crosses the limit there, to round-off of the demand.
    np.testing.assert_allclose(demand, limit, rtol=1e-9)


def test_tension_follows_the_law_between_the_limits(braked_run, braked) -> None:
    within = braked_run.tension_mode == "law"
    np.testing.assert_allclose(exit_tension(braked_run, braked)[within], law_demand(braked_run.state[within], braked),
                               rtol=1e-12)


def test_exit_reference_subtracts_the_momentum_flux(make_problem) -> None:
    problem = make_problem(ConstantTension(0.2), duration=2000.0, output_step=20.0, l=200.0, l_dot=3.0,
                           params={"rho": 1e-3})
    trajectory = run(replace(problem, tension_reference="exit"))
    np.testing.assert_allclose(trajectory.tension, 0.2 - 0.5 * 1e-3 * trajectory.state[:, 5] ** 2, rtol=1e-13)


def test_lagrangian_reference_is_the_law_itself(make_problem) -> None:
    problem = make_problem(ConstantTension(0.2), duration=2000.0, output_step=20.0, l=200.0, l_dot=3.0,
                           params={"rho": 1e-3})
    np.testing.assert_allclose(run(problem).tension, 0.2, rtol=1e-15)


def test_exit_reference_run_equals_the_lagrangian_run_of_the_converted_law(make_problem, with_engine) -> None:
    # The conversion applied by hand in a Python-callable law (scipy engine) gives the same motion.
    rho = 1e-3
    base = make_problem(ConstantTension(0.2), duration=2000.0, output_step=20.0, l=200.0, l_dot=3.0,
                        params={"rho": rho})
    by_exit = run(with_engine(replace(base, tension_reference="exit"), "scipy", 1e-13))
    converted = CallableTension(lambda t, y: 0.2 - 0.5 * rho * y[1] ** 2)  # circular state: y[1] = l_dot
    by_hand = run(with_engine(replace(base, law=converted), "scipy", 1e-13))
    np.testing.assert_allclose(by_exit.state[-1, 4], by_hand.state[-1, 4], rtol=1e-11)
