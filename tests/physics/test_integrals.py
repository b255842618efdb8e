"""First integrals: K, the energy, and the work-energy balance (docs/model.md, sections 2, 3, 7)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tethersim.control.tension import LinearFeedback, UniformDeployment
from tethersim.integrate import run
from tethersim.integrate.problem import EllipticOrbit, EventSettings
from tethersim.model import derived_outputs
from tethersim.model._generated import mass_functions

from conftest import EARTH, circular_rate

OMEGA = circular_rate()
PERIOD = 2 * math.pi / OMEGA
#: A slightly eccentric orbit (300 x 360 km) so that r and theta_dot vary.
ELLIPTIC = EllipticOrbit.from_perigee_apogee(EARTH.mu, EARTH.radius + 300e3, EARTH.radius + 360e3, 0.3)
#: Deployment with tension feedback, slack clipped: the tension does work, Delta moves the body.
DEPLOYMENT = LinearFeedback(a=4.0, b=3.0, c=3.11, l_c=20e3)


def derived(trajectory, problem) -> dict[str, np.ndarray]:
    return derived_outputs(problem.formulation, problem.orbit.kind, trajectory.state, problem.params, trajectory.tension)


def relative_spread(values: np.ndarray) -> float:
    return float(np.abs(values - values[0]).max() / abs(values[0]))


def elliptic_deployment(make_problem, formulation: str, orbits: float = 10.0):
    return make_problem(DEPLOYMENT, duration=orbits * PERIOD, output_step=60.0, l=500.0, l_dot=3.0, phi=0.05,
                        alpha=0.1, orbit=ELLIPTIC, formulation=formulation, events=EventSettings(on_slack="clip"))


@pytest.mark.slow
def test_coupled_conserves_the_first_integral(make_problem) -> None:
    problem = elliptic_deployment(make_problem, "coupled")
    trajectory = run(problem)
    assert relative_spread(derived(trajectory, problem)["first_integral"]) < 1e-13


@pytest.mark.slow
def test_corrected_conserves_the_first_integral_only_to_order_IC_over_m_r2(make_problem) -> None:
    """Assumption (16) drops the libration torque on the orbit: K drifts by O(I_C / (m r^2))."""
    problem = elliptic_deployment(make_problem, "corrected")
    trajectory = run(problem)
    _, _, I_C, _ = mass_functions(20e3, problem.params.m1_0, problem.params.m2, problem.params.rho)
    bound = I_C / (problem.params.total_mass * ELLIPTIC.r**2)
    spread = relative_spread(derived(trajectory, problem)["first_integral"])
    assert 1e-3 * bound < spread < 10 * bound


@pytest.mark.slow
@pytest.mark.parametrize("form", ["elliptic", "circular"])
def test_coupled_conserves_energy_with_the_length_locked_and_no_arm(make_problem, form: str) -> None:
    """P is a constraint force then (l_dot = 0) and Delta = 0: T + Pi (Jacobi on a circular orbit) is constant."""
    orbit = ELLIPTIC if form == "elliptic" else None
    problem = make_problem(UniformDeployment(rate=0.0), duration=10 * PERIOD, output_step=60.0, l=20e3, phi=0.3,
                           phi_dot=1e-4, alpha=0.2, alpha_dot=-1e-4, orbit=orbit, params=dict(Delta=0.0))
    trajectory = run(problem)
    assert relative_spread(derived(trajectory, problem)["energy"]) < 1e-12


def work_energy_residual(trajectory, problem) -> float:
    """max |E - E0 - W| / max |W|: W is the integrated power of the tension's generalised forces."""
    energy = derived(trajectory, problem)["energy"]
    work = trajectory.tension_work
    return float(np.abs(energy - energy[0] - work).max() / np.abs(work).max())


def deployment(make_problem, formulation: str = "coupled", orbit=None):
    return make_problem(DEPLOYMENT, duration=3 * PERIOD, output_step=60.0, l=500.0, l_dot=3.0, phi=0.05,
                        alpha=0.1, orbit=orbit, formulation=formulation, events=EventSettings(on_slack="clip"))


@pytest.mark.slow
def test_work_energy_balance_holds_during_deployment_for_coupled(make_problem) -> None:
    """Circular orbit: the Jacobi integral changes by exactly the work of the tension."""
    problem = deployment(make_problem)
    assert work_energy_residual(run(problem), problem) < 1e-9


@pytest.mark.slow
def test_work_energy_balance_on_an_elliptic_orbit_holds_to_the_round_off_of_the_orbital_energy(make_problem) -> None:
    """On an elliptic orbit E = T + Pi carries the orbital energy -mu m / (2a) ~ 1e11 J. A
    relative error tol in r per step is an error 2 |E0| tol in E, accumulating as
    sqrt(steps): ~1e-7 of the tension's work here. The balance is checked against that
    floor, not against 1e-9 (which the circular form meets).
    """
    problem = deployment(make_problem, orbit=ELLIPTIC)
    trajectory = run(problem)
    energy = derived(trajectory, problem)["energy"]
    tol = max(problem.solver.tolerance, np.finfo(float).eps)
    floor = 2 * abs(energy[0]) * tol * math.sqrt(trajectory.n_steps)
    residual = np.abs(energy - energy[0] - trajectory.tension_work).max()
    assert residual < floor


@pytest.mark.slow
def test_paper_fails_the_work_energy_balance(make_problem) -> None:
    """Its length equation doubles the dI_C/dl term, which no Lagrangian gives."""
    problem = deployment(make_problem, formulation="paper")
    assert work_energy_residual(run(problem), problem) > 0.1


@pytest.mark.slow
def test_tension_work_is_the_integral_of_the_tension_power(make_problem) -> None:
    """The quadrature W integrated with the state equals the trapezoidal integral of the sampled power."""
    problem = make_problem(DEPLOYMENT, duration=PERIOD, output_step=2.0, l=500.0, l_dot=3.0, phi=0.05, alpha=0.1,
                           events=EventSettings(on_slack="clip"))
    trajectory = run(problem)
    power = derived(trajectory, problem)["tension_power"]
    trapezoid = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(trajectory.time))])
    # The trapezoidal rule on a 2 s grid is accurate to ~ (2 s)^2 / 12 * max|P_ddot| ~ 1e-4 of |W|.
    np.testing.assert_allclose(trapezoid, trajectory.tension_work, rtol=0, atol=1e-3 * np.abs(trajectory.tension_work).max())
