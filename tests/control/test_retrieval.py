"""Retrieval (reeling in): the classical growth of the swing, and the bounded-retrieval law.

**What is asserted about the classical instability.** The angle equation (circular orbit,
``Delta = 0``, ``tau = omega t``) is the angular-momentum balance of the tether about C,

    d/dtau [ I_C (1 + phi') ] = -(3/2) I_C sin 2 phi,

so reeling in (``I_C`` shrinking) feeds the swing. Linearised about the quasi-steady angle
``phi_qs`` (``sin 2 phi_qs = -(2/3) d ln I_C / dtau``) it is ``(I_C d')' + 3 cos(2 phi_qs) I_C d = 0``
for ``d = phi - phi_qs``: an oscillator whose "mass" ``I_C`` decreases.

- Exponential retrieval of a massless tether, ``l = l0 exp(-c tau)``: ``d'' - 2 c d' + 3 cos(2 phi_eq) d = 0``
  exactly, so the swing grows as ``exp(c tau) = l0 / l``. Asserted: successive amplitudes
  increase, and their fitted growth rate is ``c omega`` to ``1e-4`` (amplitudes below ``1e-4`` rad).
- Uniform retrieval, ``l_dot = -v``: the coefficients drift slowly (``eps = |d ln I_C/dtau| / 2``,
  ``v / (omega l)`` for a massless tether), and the adiabatic invariant of that oscillator,
  ``I_C nu A^2`` with ``nu^2 = 3 cos 2 phi_qs = 3 + O(eps^2)``, makes ``A sqrt(I_C)`` constant
  to ``O(eps^2)`` (``A l`` for a massless tether). Asserted: successive amplitudes (the
  distance of each extremum of ``phi`` from ``phi_qs`` at that instant) increase strictly, and
  ``A sqrt(I_C)`` stays within ``eps_max^2`` of its first value, for massless, Foton-like and
  heavy tethers.

**Bounded retrieval** (``BoundedRetrieval``, exact case: ``rho = 0``, ``Delta = 0``, circular
orbit): the swing stays within :meth:`swing_bound`, the energy ``E`` never increases, the
length follows ``l0 exp(-c tau + k (phi - phi0))``, a rate error decays at ``g omega``; the
class's values, validation, potential and bound are checked against the model's equations and
independent root finds.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache

import mpmath
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from tethersim.control.tension import BoundedRetrieval, ExponentialDeployment, LawContext, LawError, UniformDeployment
from tethersim.integrate import run
from tethersim.integrate.problem import (
    CircularOrbit,
    InitialTetherState,
    Problem,
    RunStatus,
    SolverSettings,
    Trajectory,
)
from tethersim.model import Parameters, circular_accelerations
from tethersim.model import _generated as gen

from conftest import ALTITUDE, EARTH, SPACECRAFT, circular_rate

OMEGA = circular_rate()
RADIUS = EARTH.radius + ALTITUDE  # m
EXACT = dict(rho=0.0, Delta=0.0)  # the case in which the bounded-retrieval proof holds
FOTON_LIKE: dict[str, float] = {}  # the test spacecraft as it is: rho = 2e-4 kg/m, Delta = 1 m
HEAVY = dict(rho=1e-2, Delta=0.0)  # 200 kg of tether at 20 km against a 20 kg end body
L0 = 20e3  # m, length at the start of every retrieval


def parameters(overrides: dict[str, float]) -> Parameters:
    return Parameters(**{**SPACECRAFT, **overrides})


def retrieve(law, overrides: dict[str, float], *, l_dot: float, phi: float, duration: float,
             phi_dot: float = 0.0, samples: int = 4000) -> Trajectory:
    """Run a retrieval from ``L0`` on the circular test orbit (heyoka, tolerance 1e-15)."""
    problem = Problem(
        params=parameters(overrides),
        orbit=CircularOrbit(RADIUS),
        initial=InitialTetherState(L0, l_dot, phi, phi_dot, 0.0, 0.0),
        law=law,
        duration=duration,
        output_step=duration / samples,
        solver=SolverSettings(engine="heyoka", tolerance=1e-15),
    )
    trajectory = run(problem)
    assert trajectory.status is RunStatus.COMPLETED, trajectory.status
    return trajectory


def extrema(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times and values of the extrema of ``x``, located on a cubic spline of the samples."""
    spline = CubicSpline(t, x)
    times = spline.derivative().roots(extrapolate=False)
    return times, spline(times)


# --- exponential retrieval: growth as l0 / l ------------------------------------------------

EXPONENTIAL_RATES = [0.05, 0.1, 0.2]  # [1], c of l = l0 exp(-c omega t)
SWING = 1e-5  # rad, initial offset from phi_eq; grows tenfold over the run


@lru_cache(maxsize=None)
def exponential_swing(c: float) -> tuple[np.ndarray, np.ndarray]:
    """``(tau, A)``: half peak-to-peak swing about ``phi_eq`` during exponential retrieval to ``L0 / 10``."""
    phi_eq = 0.5 * math.asin(4 * c / 3)
    duration = math.log(10.0) / (c * OMEGA)
    trajectory = retrieve(ExponentialDeployment(c=-c), EXACT, l_dot=-c * OMEGA * L0, phi=phi_eq + SWING,
                          duration=duration)
    times, values = extrema(trajectory.time * OMEGA, trajectory.state[:, 6] - phi_eq)
    # Half peak-to-peak removes the O(A^2) shift of the centre that the quadratic term of
    # sin 2 phi about phi_eq gives.
    return 0.5 * (times[1:] + times[:-1]), 0.5 * np.abs(np.diff(values))


@pytest.mark.parametrize("c", EXPONENTIAL_RATES)
def test_exponential_retrieval_swing_amplitudes_increase(c: float) -> None:
    _, amplitude = exponential_swing(c)
    assert np.all(np.diff(amplitude) > 0.0)


@pytest.mark.parametrize("c", EXPONENTIAL_RATES)
def test_exponential_retrieval_swing_grows_as_one_over_length(c: float) -> None:
    """Fitted rate of log A against tau is c (A proportional to l0 / l = exp(c tau))."""
    tau, amplitude = exponential_swing(c)
    rate = np.polyfit(tau, np.log(amplitude), 1)[0]
    # The first nonlinear correction to the averaged amplitude equation is O(A) relative, with
    # A <= 1e-4 rad over the run; 1e-4 relative is that bound with coefficient 1.
    assert rate == pytest.approx(c, rel=1e-4)


# --- uniform retrieval: A sqrt(I_C) is an adiabatic invariant ---------------------------------

UNIFORM_RATES = [0.25, 0.5, 1.0]  # m/s, reeling in from 20 km to 4 km
L_END = 4e3  # m
TETHERS = {"massless": EXACT, "foton_like": FOTON_LIKE, "heavy": HEAVY}


def quasi_steady_angle(params: Parameters, l: np.ndarray, l_dot: float) -> np.ndarray:
    """``sin 2 phi_qs = -(2 / (3 omega)) d ln I_C / dt`` [rad] (docs/model.md, section 7)."""
    _, _, I_C, dI_C = gen.mass_functions(l, params.m1_0, params.m2, params.rho)
    return 0.5 * np.arcsin(-2 / (3 * OMEGA) * dI_C * l_dot / I_C)


@lru_cache(maxsize=None)
def uniform_swing(tether: str, rate: float) -> tuple[np.ndarray, np.ndarray, float]:
    """``(A, I_C, eps_max)`` at the extrema of ``phi`` during uniform retrieval from the vertical."""
    params = parameters(TETHERS[tether])
    trajectory = retrieve(UniformDeployment(rate=-rate), TETHERS[tether], l_dot=-rate, phi=0.0,
                          duration=(L0 - L_END) / rate)
    times, values = extrema(trajectory.time, trajectory.state[:, 6])
    l = np.interp(times, trajectory.time, trajectory.state[:, 4])
    amplitude = np.abs(values - quasi_steady_angle(params, l, -rate))
    _, _, I_C, dI_C = gen.mass_functions(l, params.m1_0, params.m2, params.rho)
    eps_max = float(np.max(dI_C / I_C * rate / (2 * OMEGA)))  # |d ln I_C / dtau| / 2 [1]
    return amplitude, I_C, eps_max


@pytest.mark.parametrize("tether", TETHERS)
@pytest.mark.parametrize("rate", UNIFORM_RATES)
def test_uniform_retrieval_swing_amplitudes_increase(tether: str, rate: float) -> None:
    amplitude, _, _ = uniform_swing(tether, rate)
    assert amplitude.size >= 8 and np.all(np.diff(amplitude) > 0.0)


@pytest.mark.parametrize("tether", TETHERS)
@pytest.mark.parametrize("rate", UNIFORM_RATES)
def test_uniform_retrieval_keeps_the_adiabatic_invariant(tether: str, rate: float) -> None:
    """A sqrt(I_C) constant to O(eps^2): the frequency change (cos 2 phi_qs = 1 - O(eps^2)), the
    motion of phi_qs and the nonlinearity at A ~ phi_qs = O(eps) are all O(eps^2); asserted with
    coefficient 1 (for a massless tether, A l: the swing grows as 1 / l)."""
    amplitude, I_C, eps_max = uniform_swing(tether, rate)
    invariant = amplitude * np.sqrt(I_C)
    assert np.abs(invariant / invariant[0] - 1.0).max() < eps_max**2


# --- BoundedRetrieval: values and validation --------------------------------------------------


@pytest.mark.parametrize(
    "values, message",
    [
        (dict(c=0.0, k=0.5, g=1.0), "bounded_retrieval.c = 0.0: the retrieval rate must lie in (0, 3/4)"),
        (dict(c=0.75, k=1.0, g=1.0), "bounded_retrieval.c = 0.75: the retrieval rate must lie in (0, 3/4)"),
        (dict(c=-0.1, k=0.5, g=1.0), "bounded_retrieval.c = -0.1: the retrieval rate must lie in (0, 3/4)"),
        (dict(c=0.1, k=0.1, g=1.0), "bounded_retrieval.k = 0.1: the angle-rate gain must exceed c = 0.1"),
        (dict(c=0.1, k=0.5, g=-0.5), "bounded_retrieval.g = -0.5: the tracking gain must not be negative"),
        (dict(c=math.nan, k=0.5, g=1.0), "bounded_retrieval.c = nan: must be finite"),
        (dict(c=0.1, k="0.5", g=1.0), "bounded_retrieval.k = '0.5': expected a real number"),
    ],
)
def test_impossible_bounded_retrieval_values_are_rejected(values: dict, message: str) -> None:
    with pytest.raises(LawError) as error:
        BoundedRetrieval(**values)
    assert str(error.value) == message


def test_bounded_retrieval_accepts_g_zero() -> None:
    assert BoundedRetrieval(c=0.1, k=0.5, g=0.0).g == 0.0


@pytest.mark.parametrize("phi_dot", [0.0, 0.03 * OMEGA, -0.2 * OMEGA])
def test_initial_rate_is_the_command(phi_dot: float) -> None:
    law = BoundedRetrieval(c=0.2, k=0.7, g=1.0)
    assert law.initial_rate(L0, OMEGA, phi_dot) == pytest.approx(L0 * (-0.2 * OMEGA + 0.7 * phi_dot), rel=1e-15)


def test_problem_accepts_a_run_started_on_the_command() -> None:
    law = BoundedRetrieval(c=0.2, k=0.7, g=1.0)
    problem = Problem(params=parameters(EXACT), orbit=CircularOrbit(RADIUS),
                      initial=InitialTetherState(L0, law.initial_rate(L0, OMEGA), 0.0, 0.0, 0.0, 0.0),
                      law=law, duration=100.0, output_step=10.0)
    assert problem.first_law is law


@pytest.mark.parametrize("c", [0.01, 0.1, 0.4, 0.74])
def test_equilibrium_angle_is_the_root_of_the_angle_equation(c: float) -> None:
    """Independent root of 3 sin phi cos phi = 2 c (massless retrieval at l'/l = -c) on (0, pi/4)."""
    law = BoundedRetrieval(c=c, k=2 * c, g=1.0)
    root = brentq(lambda phi: 3 * math.sin(phi) * math.cos(phi) - 2 * c, 0.0, 0.25 * math.pi, xtol=1e-16)
    # The root is well conditioned (slope 3 cos 2 phi >= 1.1): agreement to a few ulps.
    assert law.equilibrium_angle() == pytest.approx(root, abs=1e-15)


#: (c, k, phi - phi_eq [rad], phi' = phi_dot / omega [1]): states for the identities of the proof.
STATES = [(0.1, 0.5, 0.0, 0.0), (0.1, 0.5, 0.2, -0.3), (0.3, 0.35, -0.4, 0.1), (0.6, 3.0, 0.15, 0.05),
          (0.05, 0.2, 1.0, -0.6)]


def exact_model_rates(law: BoundedRetrieval, l: float, phi: float, phi_dot: float) -> tuple[float, float]:
    """``(l_dot, phi_ddot)`` of the exact case on the command (the model's phi_ddot)."""
    l_dot = law.initial_rate(l, OMEGA, phi_dot)
    # With Delta = 0 the angle acceleration does not depend on the tension.
    _, phi_ddot, _ = circular_accelerations("coupled", [l, l_dot, phi, phi_dot, 0.0, 0.0], parameters(EXACT), RADIUS, 1.0)
    return l_dot, phi_ddot


@pytest.mark.parametrize("c, k, offset, phi_prime", STATES)
def test_potential_is_that_of_the_angle_equation(c: float, k: float, offset: float, phi_prime: float) -> None:
    """The proof's ``phi'' + U'(phi) = -2 phi' (k - c + k phi')`` on the model's equations."""
    law = BoundedRetrieval(c=c, k=k, g=1.0)
    phi = law.equilibrium_angle() + offset
    _, phi_ddot = exact_model_rates(law, 7e3, phi, phi_prime * OMEGA)
    h = 1e-6  # rad, central difference of U: error ~h^2 = 1e-12
    dU = (law.potential(phi + h) - law.potential(phi - h)) / (2 * h)
    left = phi_ddot / OMEGA**2 + dU
    assert left == pytest.approx(-2 * phi_prime * (k - c + k * phi_prime), abs=1e-9)


@pytest.mark.parametrize("c, k, offset, phi_prime", STATES)
def test_energy_rate_is_that_of_the_proof(c: float, k: float, offset: float, phi_prime: float) -> None:
    """``dE/dtau = -2 phi'^2 (k - c + k phi')`` with E from :meth:`energy` and the model's phi_ddot."""
    law = BoundedRetrieval(c=c, k=k, g=1.0)
    phi, phi_dot = law.equilibrium_angle() + offset, phi_prime * OMEGA
    _, phi_ddot = exact_model_rates(law, 7e3, phi, phi_dot)
    dt = 1e-3 / OMEGA  # s: a step of 1e-3 in tau along the tangent; central difference error ~1e-6^2
    forward = law.energy(phi + phi_dot * dt, phi_dot + phi_ddot * dt, OMEGA)
    backward = law.energy(phi - phi_dot * dt, phi_dot - phi_ddot * dt, OMEGA)
    rate = (forward - backward) / (2 * dt * OMEGA)
    # Along the tangent the central difference is exact up to O(dtau^2) = 1e-6 in the quadratic
    # part of E and the curvature of U; 1e-5 is ten times that.
    assert rate == pytest.approx(-2 * phi_prime**2 * (k - c + k * phi_prime), abs=1e-5)


@pytest.mark.parametrize("c, k, offset, phi_prime", STATES)
def test_programme_is_the_time_derivative_of_the_command(c: float, k: float, offset: float, phi_prime: float) -> None:
    """On the command, the law's l_ddot equals d/dt [l (-c omega + k phi_dot)] with the model's phi_ddot."""
    law = BoundedRetrieval(c=c, k=k, g=2.0)
    l, phi, phi_dot = 7e3, law.equilibrium_angle() + offset, phi_prime * OMEGA  # m, rad, rad/s
    l_dot, phi_ddot = exact_model_rates(law, l, phi, phi_dot)
    context = LawContext(t=0.0, l=l, l_dot=l_dot, m_star=1.0, omega=OMEGA, phi=phi, phi_dot=phi_dot)
    expected = l_dot * (-c * OMEGA + k * phi_dot) + k * l * phi_ddot
    # Sums of terms of size l omega^2 ~ 1e-2 m/s^2: round-off 1e-17 m/s^2.
    assert law.expression(math, context, law.values()) == pytest.approx(expected, abs=1e-15)


# --- BoundedRetrieval: the swing bound --------------------------------------------------------


def exact_energy(law: BoundedRetrieval, phi0: float, phi_dot0: float) -> mpmath.mpf:
    return mpmath.mpf(phi_dot0) ** 2 / (2 * mpmath.mpf(OMEGA) ** 2) + exact_potential(law, phi0)


def exact_potential(law: BoundedRetrieval, phi) -> mpmath.mpf:
    phi = mpmath.mpf(phi)
    return mpmath.mpf(3) / 2 * mpmath.sin(phi) ** 2 - 2 * mpmath.mpf(law.c) * phi


#: (c, k, phi0 - phi_eq [rad], phi_dot0 / omega [1]). The last one is a state on the edge of
#: the well (phi_dot0 = 0) at which the bound, before its round-off allowance, ended 1.3e-15 rad
#: (24 ulps) inside phi0.
BOUND_CASES = [
    (0.1, 0.5, None, 0.0),  # None: phi0 = 0, the vertical
    (0.1, 0.5, 0.2, 0.0),
    (0.1, 0.2, -0.25, 0.1),
    (0.3, 0.6, -0.15, 0.05),
    (0.6, 2.0, 0.1, 0.0),
    (0.658212965913073, 1.6158646810456099, "edge", 0.0),
]


def bound_case(case) -> tuple[BoundedRetrieval, float, float]:
    c, k, offset, phi_prime = case
    law = BoundedRetrieval(c=c, k=k, g=1.0)
    if offset is None:
        phi0 = 0.0
    elif offset == "edge":
        phi0 = 0.4875451404086796  # rad
    else:
        phi0 = law.equilibrium_angle() + offset
    return law, phi0, phi_prime * OMEGA


@pytest.mark.parametrize("case", BOUND_CASES)
def test_swing_bound_agrees_with_brentq(case) -> None:
    law, phi0, phi_dot0 = bound_case(case)
    low, high = law.swing_bound(phi0, phi_dot0, OMEGA)
    phi_eq = law.equilibrium_angle()
    level = float(law.energy(phi0, phi_dot0, OMEGA))
    crossing = lambda phi: float(law.potential(phi)) - level  # noqa: E731
    roots = (brentq(crossing, -0.5 * math.pi - phi_eq, phi_eq, xtol=1e-16),
             brentq(crossing, phi_eq, 0.5 * math.pi - phi_eq, xtol=1e-16))
    # The bound is widened by its round-off allowance, delta / |U'| with delta <= 1.5e-14 and
    # |U'| >= 0.066 at these crossings, so by 2.3e-13 rad at most; brentq is exact to a few ulps.
    assert_allclose((low, high), roots, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("case", BOUND_CASES)
def test_swing_bound_contains_the_exact_well(case) -> None:
    """The crossings of U = E(0) computed in 40-digit arithmetic lie inside the bound."""
    law, phi0, phi_dot0 = bound_case(case)
    low, high = law.swing_bound(phi0, phi_dot0, OMEGA)
    with mpmath.workdps(40):
        level = exact_energy(law, phi0, phi_dot0)
        phi_eq = mpmath.asin(4 * mpmath.mpf(law.c) / 3) / 2
        crossing = lambda phi: exact_potential(law, phi) - level  # noqa: E731
        lower = mpmath.findroot(crossing, (-mpmath.pi / 2 - phi_eq, phi_eq), solver="anderson")
        upper = mpmath.findroot(crossing, (phi_eq, mpmath.pi / 2 - phi_eq), solver="anderson")
        assert low <= lower and upper <= high


@pytest.mark.parametrize("case", [c for c in BOUND_CASES if c[3] == 0.0])
def test_swing_bound_contains_a_start_at_rest(case) -> None:
    """Started at rest, phi0 is itself an end of the well, and must lie in the bound."""
    law, phi0, _ = bound_case(case)
    low, high = law.swing_bound(phi0, 0.0, OMEGA)
    assert low <= phi0 <= high


def test_swing_bound_of_a_start_at_equilibrium_is_tight() -> None:
    """E(0) = U(phi_eq): the well is one point; the round-off allowance delta = 16 eps
    (1.5 + 2 c |phi|) = 6.5e-15 widens it by sqrt(2 delta / U'') = 6.6e-8 rad on each side
    (U'' = 3 cos 2 phi_eq = 2.97), so the width stays below 1.5e-7 rad."""
    law = BoundedRetrieval(c=0.1, k=0.5, g=1.0)
    phi_eq = law.equilibrium_angle()
    low, high = law.swing_bound(phi_eq, 0.0, OMEGA)
    assert low <= phi_eq <= high and high - low < 1.5e-7


def test_swing_bound_rejects_a_start_outside_the_well() -> None:
    law = BoundedRetrieval(c=0.1, k=0.5, g=1.0)
    with pytest.raises(LawError, match=r"^phi0 = 2\.0 rad: outside the potential well \("):
        law.swing_bound(2.0, 0.0, OMEGA)


def test_swing_bound_rejects_an_energy_above_the_barrier() -> None:
    """U(pi/2 - phi_eq) - U(phi_eq) = 1.2 for c = 0.1; a start at phi_eq with phi' = 2 has E - U_eq = 2."""
    law = BoundedRetrieval(c=0.1, k=0.5, g=1.0)
    with pytest.raises(LawError, match=r"at or above the barrier U = .*; the swing is not bounded$"):
        law.swing_bound(law.equilibrium_angle(), 2.0 * OMEGA, OMEGA)


def test_swing_bound_rejects_a_swing_fast_enough_to_feed_itself() -> None:
    """k = 0.5, c = 0.1: ((k - c)/k)^2 / 2 = 0.32 < 0.405 = E - U_eq at phi' = 0.9 (below the barrier)."""
    law = BoundedRetrieval(c=0.1, k=0.5, g=1.0)
    with pytest.raises(LawError, match=re.escape("is not below ((k - c) / k)^2 / 2 = 0.32") + ".*does not apply$"):
        law.swing_bound(law.equilibrium_angle(), 0.9 * OMEGA, OMEGA)


# --- BoundedRetrieval: runs of the simulator in the exact case ----------------------------------

#: (c, k, g, phi0 - phi_eq or None for the vertical [rad]): starts at rest, on the command.
RUN_CASES = [
    (0.1, 0.5, 1.0, None),
    (0.1, 0.2, 0.0, 0.25),
    (0.1, 0.12, 1.0, -0.08),  # k close to c: E(0) - U_eq = 0.0095 against the limit 0.0139
    (0.3, 0.6, 2.0, -0.15),
    (0.6, 2.5, 1.0, 0.1),
]


def run_case(case) -> tuple[BoundedRetrieval, float]:
    c, k, g, offset = case
    law = BoundedRetrieval(c=c, k=k, g=g)
    return law, 0.0 if offset is None else law.equilibrium_angle() + offset


@lru_cache(maxsize=None)
def bounded_run(case) -> Trajectory:
    """Bounded retrieval from ``L0`` to about ``L0 / 10`` (``c tau = ln 10``), exact case."""
    law, phi0 = run_case(case)
    return retrieve(law, EXACT, l_dot=law.initial_rate(L0, OMEGA), phi=phi0,
                    duration=math.log(10.0) / (law.c * OMEGA))


@pytest.mark.parametrize("case", RUN_CASES)
def test_run_cases_satisfy_the_hypotheses_of_the_bound(case) -> None:
    """Guard: swing_bound raises unless E(0) is below the barrier and the margin holds."""
    law, phi0 = run_case(case)
    low, high = law.swing_bound(phi0, 0.0, OMEGA)
    assert low < high


@pytest.mark.parametrize("case", RUN_CASES)
def test_bounded_retrieval_keeps_the_swing_within_its_bound(case) -> None:
    law, phi0 = run_case(case)
    low, high = law.swing_bound(phi0, 0.0, OMEGA)
    phi = bounded_run(case).state[:, 6]
    # Integration error of phi: tolerance 1e-15 per step, < 1e3 steps.
    assert low - 1e-12 <= phi.min() and phi.max() <= high + 1e-12


@pytest.mark.parametrize("case", RUN_CASES)
def test_bounded_retrieval_energy_never_increases(case) -> None:
    law, _ = run_case(case)
    trajectory = bounded_run(case)
    energy = law.energy(trajectory.state[:, 6], trajectory.state[:, 7], OMEGA)
    # E = O(0.1); its evaluation error is a few 1e-17 and the integration error between two
    # neighbouring samples a few 1e-16: an increase above 1e-14 would be real.
    assert np.diff(energy).max() <= 1e-14


@pytest.mark.parametrize("case", RUN_CASES)
def test_bounded_retrieval_energy_decreases(case) -> None:
    """The swing is damped: E falls by more than 1 % of E(0) - U(phi_eq) over the run."""
    law, phi0 = run_case(case)
    trajectory = bounded_run(case)
    energy = law.energy(trajectory.state[:, 6], trajectory.state[:, 7], OMEGA)
    well = energy[0] - law.potential(law.equilibrium_angle())
    assert energy[0] - energy[-1] > 0.01 * well


@pytest.mark.parametrize("case", RUN_CASES)
def test_bounded_retrieval_length_follows_the_angle(case) -> None:
    """On the command, l = l0 exp(-c tau + k (phi - phi0))."""
    law, phi0 = run_case(case)
    trajectory = bounded_run(case)
    tau, l, phi = trajectory.time * OMEGA, trajectory.state[:, 4], trajectory.state[:, 6]
    # Relative integration error of l: 1e-15 per step, < 1e3 steps.
    assert_allclose(l, L0 * np.exp(-law.c * tau + law.k * (phi - phi0)), rtol=1e-12)


@pytest.mark.parametrize("g", [0.5, 1.0, 3.0])
def test_rate_error_decays_at_g_omega(g: float) -> None:
    """Started with l_dot = -c omega l0 but phi_dot0 != 0, the run is off the command by
    e0 = -k l0 phi_dot0 and e = l_dot - l (-c omega + k phi_dot) decays as e0 exp(-g omega t)."""
    law = BoundedRetrieval(c=0.1, k=0.5, g=g)
    phi_dot0 = 0.05 * OMEGA  # rad/s
    duration = 5.0 / (g * OMEGA)  # s: e decays by e^5
    trajectory = retrieve(law, EXACT, l_dot=law.initial_rate(L0, OMEGA), phi=law.equilibrium_angle(),
                          phi_dot=phi_dot0, duration=duration, samples=500)
    state = trajectory.state
    error = state[:, 5] - state[:, 4] * (-law.c * OMEGA + law.k * state[:, 7])
    e0 = -law.k * L0 * phi_dot0
    # e is a difference of O(l omega) = 23 m/s terms, each with error ~1e-12 m/s; at its
    # smallest (e0 e^-5 = 4e-3 m/s) that is 3e-10 relative.
    assert_allclose(error, e0 * np.exp(-g * OMEGA * trajectory.time), rtol=1e-8)


# --- uniform against bounded: the comparison ------------------------------------------


def test_uniform_retrieval_swings_beyond_the_bound_the_law_keeps() -> None:
    """From the station on the vertical at 20 km to 2 km in the same time: uniform reeling in
    (0.9 m/s) swings the tether past the bounded law's bound (c = 0.1, k = 0.5, g = 1)."""
    law = BoundedRetrieval(c=0.1, k=0.5, g=1.0)
    duration = math.log(10.0) / (law.c * OMEGA)  # s
    rate = (L0 - L0 / 10) / duration  # m/s
    uniform = retrieve(UniformDeployment(rate=-rate), EXACT, l_dot=-rate, phi=0.0, duration=duration)
    _, high = law.swing_bound(0.0, 0.0, OMEGA)
    assert np.abs(uniform.state[:, 6]).max() > 2 * high
