"""Analytic results of docs/model.md, section 7, reproduced by time-domain runs and by the equations.

Every tolerance below is either the issue's or follows from an order estimate written next
to it; none was widened to make a run pass.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.interpolate import CubicSpline

from tethersim.control.tension import ConstantTension, ExponentialDeployment, UniformDeployment
from tethersim.integrate import run
from tethersim.integrate.problem import CircularOrbit, EllipticOrbit
from tethersim.model import Parameters, equations
from tethersim.model import _generated as gen

from conftest import ALTITUDE, EARTH, SPACECRAFT, circular_rate

OMEGA = circular_rate()
PERIOD = 2 * math.pi / OMEGA


def equilibrium_tension_formula(params: Parameters, l: float, omega: float) -> float:
    """docs/model.md, section 7: P_eq = 3 omega^2 m1 (m2 + m_t / 2) l / m [N]."""
    m_t = params.rho * l
    return 3 * omega**2 * (params.m1_0 - m_t) * (params.m2 + m_t / 2) * l / params.total_mass


# --- equilibrium tension -------------------------------------------------------------------


@pytest.mark.parametrize("rho", [0.0, 2e-4, 5e-3])
@pytest.mark.parametrize("length", [1e3, 30e3])
@pytest.mark.parametrize("formulation, factor", [("corrected", 1.0), ("coupled", 1.0), ("paper", 2.0)])
def test_equilibrium_tension_of_a_vertical_tether(formulation: str, factor: float, rho: float, length: float) -> None:
    params = Parameters(**{**SPACECRAFT, "rho": rho})
    state = [length, 0.0, 0.0, 0.0, 0.0, 0.0]
    circular = params.as_tuple()[:-1] + (OMEGA,)
    tension = equations(formulation, "circular").tension_for_length_acceleration(state, circular, 0.0, math)
    assert_allclose(tension, factor * equilibrium_tension_formula(params, length, OMEGA), rtol=1e-12)


# --- small libration with the length locked --------------------------------------------------


def stiffness_matrix(params: Parameters, l: float, omega: float) -> np.ndarray:
    """docs/model.md, section 7: K = [[3 w^2, -k_t], [g_b - 3 w^2, g_b + k_b + k_t]] for q = (phi, alpha)."""
    _, _, I_C, _ = gen.mass_functions(l, params.m1_0, params.m2, params.rho)
    P = equilibrium_tension_formula(params, l, omega)
    k_t, k_b = P * params.Delta / I_C, P * params.Delta / params.Iz
    g_b = 3 * omega**2 * (params.Iy - params.Ix) / params.Iz
    return np.array([[3 * omega**2, -k_t], [g_b - 3 * omega**2, g_b + k_b + k_t]])


def zero_crossings(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Times where x changes sign, located on a cubic spline of the samples."""
    spline = CubicSpline(t, x)
    return np.array([root for root in spline.roots(extrapolate=False)])


def measured_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Angular frequency from a linear fit of the zero-crossing times (half periods) [rad/s]."""
    crossings = zero_crossings(t, x)
    index = np.arange(crossings.size)
    half_period = np.polyfit(index, crossings, 1)[0]
    return math.pi / half_period


def circular_orbit_of_the_full_model(params: Parameters, radius: float, length: float) -> EllipticOrbit:
    """Initial state on the circular orbit of the elliptic model with the tether hanging vertically.

    The tether's quadrupole pulls C inwards by ~1e-7 g; starting with theta_dot = omega
    would give an epicycle whose orbital-rate forcing of phi is ~1e-7 rad, 1 % of the
    libration amplitude. theta_dot is set so that r_ddot = 0 instead.
    """
    state = [radius, 0.0, 0.0, OMEGA, length, 0.0, 0.0, 0.0, 0.0, 0.0]
    tension = equations("coupled", "elliptic").tension_for_length_acceleration(state, params.as_tuple(), 0.0, math)
    r_ddot = equations("coupled", "elliptic").accelerations(state, params.as_tuple(), tension, math)[0]
    theta_dot = math.sqrt(OMEGA**2 - r_ddot / radius)
    return EllipticOrbit(r=radius, r_dot=0.0, theta=0.0, theta_dot=theta_dot, semi_major_axis=radius)


LIBRATION_CASES = {
    # Delta = 0: the modes decouple: the tether at sqrt(3) omega, the body at its pitch frequency.
    "no_arm": dict(Delta=0.0),
    # Delta = 1.2 m: coupled by the tension moment.
    "arm": dict(Delta=1.2),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", LIBRATION_CASES)
@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("form", ["circular", "elliptic"])
def test_libration_frequencies_match_stiffness_matrix(make_problem, case: str, mode: int, form: str) -> None:
    length = 20e3
    params = Parameters(**{**SPACECRAFT, **LIBRATION_CASES[case]})
    K = stiffness_matrix(params, length, OMEGA)
    eigenvalues, eigenvectors = np.linalg.eig(K)
    order = np.argsort(eigenvalues)
    frequency = math.sqrt(eigenvalues[order][mode])
    shape = eigenvectors[:, order][:, mode]
    amplitude = 1e-5  # rad: nonlinear shift ~ amplitude^2 ~ 1e-10, far below the 1e-6 asked
    phi0, alpha0 = amplitude * shape / np.abs(shape).max()
    radius = EARTH.radius + ALTITUDE
    orbit = circular_orbit_of_the_full_model(params, radius, length) if form == "elliptic" else None
    periods = 20
    duration = periods * 2 * math.pi / frequency
    problem = make_problem(UniformDeployment(rate=0.0), duration=duration, output_step=duration / (periods * 400),
                           l=length, phi=phi0, alpha=alpha0, params=LIBRATION_CASES[case], orbit=orbit)
    trajectory = run(problem)
    # The mode coordinate: project (phi, alpha) on the left eigenvector of this mode.
    left = np.linalg.inv(eigenvectors[:, order])[mode]
    coordinate = trajectory.state[:, 6] * left[0] + trajectory.state[:, 8] * left[1]
    assert_allclose(measured_frequency(trajectory.time, coordinate), frequency, rtol=1e-6)


def test_tether_libration_frequency_is_sqrt3_omega_without_arm() -> None:
    params = Parameters(**{**SPACECRAFT, "Delta": 0.0})
    eigenvalues = np.sort(np.linalg.eigvals(stiffness_matrix(params, 20e3, OMEGA)))
    pitch = 3 * OMEGA**2 * (params.Iy - params.Ix) / params.Iz
    assert_allclose(eigenvalues, np.sort([3 * OMEGA**2, pitch]), rtol=1e-14)


# --- exponential deployment, massless tether -------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("c", [0.1, 0.3, 0.5, 0.7])
def test_exponential_deployment_settles_at_the_analytic_angle(make_problem, c: float) -> None:
    """sin 2 phi = -4 c / 3; the transient decays as exp(-c omega t) (damping 2 c omega).

    Started on the vertical, |phi - phi_eq| < 0.6 exp(-c omega t) < 1e-10 rad once
    c omega t > 22.5; the run goes to c omega t = 25.
    """
    duration = 25.0 / (c * OMEGA)
    l0 = 1.0  # m; massless, so the angle equation only sees l_dot / l = c omega
    problem = make_problem(ExponentialDeployment(c=c), duration=duration, output_step=duration / 200, l=l0,
                           l_dot=c * OMEGA * l0, params=dict(rho=0.0, Delta=0.0))
    trajectory = run(problem)
    phi_eq = -0.5 * math.asin(4 * c / 3)
    assert abs(trajectory.state[-1, 6] - phi_eq) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("c", [0.1, 0.5])
def test_exponential_deployment_tension_matches_formula(make_problem, c: float) -> None:
    """P = m_star l omega^2 (3 cos^2 phi - c^2) once the angle has settled (massless tether)."""
    duration = 25.0 / (c * OMEGA)
    problem = make_problem(ExponentialDeployment(c=c), duration=duration, output_step=duration / 200, l=1.0,
                           l_dot=c * OMEGA, params=dict(rho=0.0, Delta=0.0))
    trajectory = run(problem)
    params = problem.params
    m_star = params.m1_0 * params.m2 / params.total_mass
    l, phi = trajectory.state[-1, 4], trajectory.state[-1, 6]
    assert_allclose(trajectory.tension[-1], m_star * l * OMEGA**2 * (3 * math.cos(phi) ** 2 - c**2), rtol=1e-9)


# --- quasi-steady deflection, heavy tether -------------------------------------------------


def quasi_steady_angle(params: Parameters, l: np.ndarray, l_dot: float) -> np.ndarray:
    """sin 2 phi_qs = -(2 / (3 omega)) d ln(I_C)/dt for the prescribed l(t)."""
    _, _, I_C, dI_C = gen.mass_functions(l, params.m1_0, params.m2, params.rho)
    return -0.5 * np.arcsin(2 / (3 * OMEGA) * dI_C * l_dot / I_C)


@pytest.mark.slow
@pytest.mark.parametrize("rate", [0.25, 0.5])
def test_quasi_steady_deflection_of_a_heavy_tether(make_problem, rate: float) -> None:
    """Uniform slow deployment of a heavy tether (tether mass 2.5-5 times the end body).

    With eps = l_dot / (omega l), phi_qs = O(eps) and the neglected phi_ddot and
    (I_C_dot/I_C) phi_dot terms give phi - phi_qs = O(eps^3) (written out in
    docs/model.md): the bound 2 eps^3 holds with margin. The heavy-tether formula must fit
    far better than the massless one, whose d ln I_C/dt = 2 l_dot / l.
    """
    heavy = dict(rho=1e-2, Delta=0.0)
    params = Parameters(**{**SPACECRAFT, **heavy})
    l0, l1 = 5e3, 10e3
    duration = (l1 - l0) / rate
    phi0 = float(quasi_steady_angle(params, np.array(l0), rate))
    h = 1.0  # s, central difference for the initial rate of the quasi-steady angle
    phi_dot0 = float((quasi_steady_angle(params, np.array(l0 + rate * h), rate)
                      - quasi_steady_angle(params, np.array(l0 - rate * h), rate)) / (2 * h))
    problem = make_problem(UniformDeployment(rate=rate), duration=duration, output_step=duration / 400, l=l0,
                           l_dot=rate, phi=phi0, phi_dot=phi_dot0, params=heavy)
    trajectory = run(problem)
    l = trajectory.state[:, 4]
    phi = trajectory.state[:, 6]
    eps = rate / (OMEGA * l0)
    deviation = np.abs(phi - quasi_steady_angle(params, l, rate)).max()
    massless = -0.5 * np.arcsin(4 * rate / (3 * OMEGA * l))
    assert deviation < 2 * eps**3
    # The massless formula is off by O(eps) (the tether's share of I_C); the heavy one by O(eps^3).
    assert deviation < 2 * eps**2 * np.abs(phi - massless).max()


# --- constant-tension instability --------------------------------------------------------------


@pytest.mark.slow
def test_constant_equilibrium_tension_with_free_length_grows_at_analytic_rate(make_problem) -> None:
    """Massless tether, P = P_eq fixed: s^2 = (-2 + sqrt(13)) omega^2 (docs/model.md, section 7).

    The unstable eigenvector of the linearised (l, phi) system is excited at 1e-9 l_e; the
    rate is measured between 1e-7 and 1e-5 l_e, where nonlinear terms are ~1e-5 relative.
    """
    l_e = 10e3
    params = Parameters(**{**SPACECRAFT, "rho": 0.0, "Delta": 0.0})
    m_star = params.m1_0 * params.m2 / params.total_mass
    s = OMEGA * math.sqrt(math.sqrt(13) - 2)
    x0 = 1e-9
    phi_over_x = (s**2 - 3 * OMEGA**2) / (2 * OMEGA * s)
    duration = math.log(1e-5 / x0) / s * 1.05
    problem = make_problem(ConstantTension(tension=3 * OMEGA**2 * m_star * l_e), duration=duration,
                           output_step=duration / 400, l=l_e * (1 + x0), l_dot=l_e * x0 * s,
                           phi=phi_over_x * x0, phi_dot=phi_over_x * x0 * s, params=dict(rho=0.0, Delta=0.0))
    trajectory = run(problem)
    x = (trajectory.state[:, 4] - l_e) / l_e
    window = (x > 1e-7) & (x < 1e-5)
    slope = np.polyfit(trajectory.time[window], np.log(x[window]), 1)[0]
    assert_allclose(slope, s, rtol=1e-5)


# --- dimensionless against dimensional ---------------------------------------------------------


@pytest.mark.parametrize("formulation", ["paper", "corrected", "coupled"])
@pytest.mark.parametrize("variable", [4, 5, 6, 7, 8, 9])
def test_dimensionless_runs_equal_dimensional_runs(make_problem, formulation: str, variable: int) -> None:
    from tethersim.control.tension import LinearFeedback

    law = LinearFeedback(a=4.0, b=3.0, c=3.11, l_c=25e3)
    kwargs = dict(duration=PERIOD, output_step=60.0, l=5e3, l_dot=3.0, phi=0.1, alpha=0.05, formulation=formulation)
    dimensional = run(make_problem(law, **kwargs))
    dimensionless = run(make_problem(law, dimensionless=True, **kwargs))
    assert_allclose(dimensionless.time, dimensional.time, rtol=1e-14)
    scale = np.abs(dimensional.state[:, variable]).max()
    assert_allclose(dimensionless.state[:, variable], dimensional.state[:, variable], rtol=0, atol=1e-10 * scale)
