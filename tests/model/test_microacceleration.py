"""Micro-accelerations sensed on the spacecraft (tethersim.model.microacceleration)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ALTITUDE, EARTH, SPACECRAFT
from numpy.testing import assert_allclose

from tethersim.model import Parameters, accelerations
from tethersim.model import _generated as gen
from tethersim.model.microacceleration import (
    MICROACCELERATION_METADATA,
    STANDARD_GRAVITY,
    sensed_acceleration,
    trajectory_accelerations,
)

PARAMS = Parameters(**SPACECRAFT)
RADIUS = EARTH.radius + ALTITUDE  # m
OMEGA = math.sqrt(EARTH.mu / RADIUS**3)  # rad/s
LENGTH = 20e3  # m
M1 = PARAMS.m1_0 - PARAMS.rho * LENGTH  # kg
# Round-off: each term is a handful of float64 operations on O(1) factors.
RTOL = 1e-12  # [1]


def vertical_state(n: int = 1, *, phi: float = 0.0, alpha: float = 0.0, alpha_dot: float = 0.0,
                   l: float = LENGTH) -> np.ndarray:
    """States on a circular orbit, tether at ``phi``, body at ``alpha`` from it, length still."""
    state = np.zeros((n, 10))
    state[:, 0] = RADIUS
    state[:, 3] = OMEGA
    state[:, 4] = l
    state[:, 6] = phi
    state[:, 8] = alpha
    state[:, 9] = alpha_dot
    return state


def spacecraft_distance(state: np.ndarray) -> np.ndarray:
    """Distance of the spacecraft centre of mass from the planet's centre [m]."""
    x_sc, y_sc, _, _ = gen.positions_orbital(list(state.T), PARAMS.as_tuple(), np)
    return np.hypot(state[:, 0] + x_sc, y_sc)


def equilibrium_tension(l: float) -> float:
    """``P_eq = 3 omega^2 m1 (m2 + m_t/2) l / m`` [N] (docs/model.md, section 7)."""
    m_t = PARAMS.rho * l
    m1 = PARAMS.m1_0 - m_t
    return 3 * OMEGA**2 * m1 * (PARAMS.m2 + m_t / 2) * l / PARAMS.total_mass


# --- at the centre of mass, tether still along the vertical --------------------------------

@pytest.mark.parametrize("tension", [0.0, 0.1, 2.5, 40.0])  # N
def test_sensed_magnitude_at_the_centre_of_mass_is_the_tension_over_m1(tension: float) -> None:
    state = vertical_state()
    acc = trajectory_accelerations(state, PARAMS, np.array([tension]))
    out = sensed_acceleration(state, acc, PARAMS, np.array([tension]), (0.0, 0.0))
    assert_allclose(out["sensed_acceleration"], tension / M1, rtol=RTOL, atol=0.0)


@pytest.mark.parametrize("tension", [0.1, 2.5])  # N
def test_sensed_force_at_the_centre_of_mass_points_down_the_body_axis(tension: float) -> None:
    state = vertical_state()
    out = sensed_acceleration(state, np.zeros((1, 5)), PARAMS, tension, (0.0, 0.0))
    assert_allclose([out["x_sensor_body"][0], out["y_sensor_body"][0]], [-tension / M1, 0.0],
                    rtol=RTOL, atol=0.0)


@pytest.mark.parametrize("l", [1e3, 20e3, 30e3])  # m
def test_equilibrium_tension_holds_the_tether_still(l: float) -> None:
    # Precondition of the next test: P_eq makes l_ddot vanish up to the O(l/r) terms of the
    # second-order potential in the coupled model, l_ddot ~ omega^2 l (l/r) < 1e-8 m/s^2 here.
    state = vertical_state(l=l)
    acc = trajectory_accelerations(state, PARAMS, equilibrium_tension(l))
    assert abs(acc[0, 2]) < 1e-8


@pytest.mark.parametrize("l", [1e3, 20e3, 30e3])  # m
def test_sensed_force_at_equilibrium_is_hills_minus_three_omega_squared_x(l: float) -> None:
    # A point held at x above the centre of mass of a circular orbit needs the specific force
    # -3 omega^2 x (Hill's equations), and the spacecraft sits at x = r1 = (m2 + m_t/2) l / m.
    state = vertical_state(l=l)
    tension = equilibrium_tension(l)
    acc = trajectory_accelerations(state, PARAMS, tension)
    out = sensed_acceleration(state, acc, PARAMS, tension, (0.0, 0.0))
    x_sc, _, _, _ = gen.positions_orbital(list(state.T), PARAMS.as_tuple(), np)
    assert_allclose(out["x_sensor_body"], -3 * OMEGA**2 * x_sc, rtol=RTOL, atol=0.0)


def test_magnitude_in_g0_is_the_magnitude_over_standard_gravity() -> None:
    state = vertical_state()
    out = sensed_acceleration(state, np.zeros((1, 5)), PARAMS, 2.5, (0.3, -0.4))
    assert_allclose(out["sensed_acceleration_g0"], out["sensed_acceleration"] / 9.80665, rtol=1e-15)


def test_standard_gravity_is_the_cgpm_value() -> None:
    assert STANDARD_GRAVITY == 9.80665


# --- rotation terms for a manufactured small oscillation ------------------------------------

BETA0 = 1e-2  # rad
OMEGA_BODY = 7 * OMEGA  # rad/s, libration rate of the body
D = 1.5  # m, sensor offset


def oscillation(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States and accelerations for ``phi = 0``, ``alpha = beta = BETA0 sin(OMEGA_BODY t)``."""
    beta = BETA0 * np.sin(OMEGA_BODY * t)
    beta_dot = BETA0 * OMEGA_BODY * np.cos(OMEGA_BODY * t)
    beta_ddot = -OMEGA_BODY**2 * beta
    state = vertical_state(t.size)
    state[:, 2] = OMEGA * t
    state[:, 8] = beta
    state[:, 9] = beta_dot
    acc = np.zeros((t.size, 5))
    acc[:, 4] = beta_ddot
    return state, acc


TIMES = np.linspace(0.0, 2 * math.pi / OMEGA_BODY, 17)  # s


@pytest.mark.parametrize(("point_body", "component"), [
    ((D, 0.0), "x"), ((D, 0.0), "y"), ((0.0, D), "x"), ((0.0, D), "y"),
])
def test_rotation_term_matches_the_second_derivative_of_the_inertial_offset(
        point_body: tuple[float, float], component: str) -> None:
    # Body angle psi = omega t + beta(t). A point d along x1 is at d (cos psi, sin psi) in an
    # inertial frame; its second derivative on the body axes is (-d psi_dot^2, d psi_ddot).
    # A point d along y1, at d (-sin psi, cos psi), gives (-d psi_ddot, -d psi_dot^2).
    state, acc = oscillation(TIMES)
    psi_dot = OMEGA + BETA0 * OMEGA_BODY * np.cos(OMEGA_BODY * TIMES)
    psi_ddot = -BETA0 * OMEGA_BODY**2 * np.sin(OMEGA_BODY * TIMES)
    if point_body[0] != 0.0:
        expected = {"x": -D * psi_dot**2, "y": D * psi_ddot}
    else:
        expected = {"x": -D * psi_ddot, "y": -D * psi_dot**2}
    out = sensed_acceleration(state, acc, PARAMS, 1.0, point_body)
    # atol: round-off against the largest term, omega_b^2 beta0 d ~ 1e-7 m/s^2.
    assert_allclose(out[f"{component}_rotation_term_body"], expected[component],
                    rtol=RTOL, atol=1e-12 * OMEGA_BODY**2 * D)


def test_total_is_the_sum_of_the_terms() -> None:
    state, acc = oscillation(TIMES)
    control = np.column_stack([np.full(TIMES.size, 0.02), np.full(TIMES.size, -0.01)])  # N
    out = sensed_acceleration(state, acc, PARAMS, 1.0, (D, -D), control_force=control)
    terms = ("tension", "control", "rotation", "gravity_gradient")
    total = [sum(out[f"{c}_{t}_term_body"] for t in terms) for c in ("x", "y")]
    assert_allclose(np.column_stack(total), np.column_stack([out["x_sensor_body"], out["y_sensor_body"]]),
                    rtol=RTOL, atol=0.0)


def test_control_force_adds_force_over_m1_on_the_body_axes() -> None:
    state = vertical_state()
    out = sensed_acceleration(state, np.zeros((1, 5)), PARAMS, 0.0, (0.0, 0.0), control_force=[[0.3, -0.2]])
    assert_allclose([out["x_sensor_body"][0], out["y_sensor_body"][0]], [0.3 / M1, -0.2 / M1], rtol=RTOL)


# --- gravity gradient --------------------------------------------------------------------

@pytest.mark.parametrize(("beta", "point_body", "expected_over_n2d"), [
    (0.0, (D, 0.0), (-2.0, 0.0)),           # along the local vertical: pulled apart, held in
    (0.0, (0.0, D), (0.0, 1.0)),            # along the motion: squeezed towards the centre of mass
    (math.pi / 2, (D, 0.0), (1.0, 0.0)),    # body axis along the motion
    (math.pi / 2, (0.0, D), (0.0, -2.0)),   # y1 now down the local vertical
    (math.pi, (D, 0.0), (-2.0, 0.0)),       # upside down: x1 points at the planet
])
def test_gravity_gradient_term_matches_the_tidal_values(
        beta: float, point_body: tuple[float, float], expected_over_n2d: tuple[float, float]) -> None:
    # sensed = -G rho, G rho = (mu/R^3)(3 u (u . rho) - rho): -2 n^2 d along the vertical,
    # +n^2 d across it, with n^2 = mu / R^3 at the spacecraft (R = r + r1 for phi = 0).
    state = vertical_state(alpha=beta)
    n2 = PARAMS.mu / spacecraft_distance(state)[0] ** 3
    out = sensed_acceleration(state, np.zeros((1, 5)), PARAMS, 0.0, point_body)
    got = [out["x_gravity_gradient_term_body"][0], out["y_gravity_gradient_term_body"][0]]
    # atol: round-off of cos(pi/2) ~ 6e-17 times the term 2 n^2 d.
    assert_allclose(got, np.array(expected_over_n2d) * n2 * D, rtol=RTOL, atol=1e-15 * n2 * D)


@pytest.mark.parametrize("beta", [0.0, 0.4, -1.1, 2.5])  # rad
def test_earth_pointing_body_point_on_the_vertical_feels_minus_three_n_squared_d(beta: float) -> None:
    # Rotation at the orbital rate plus the gradient: -(omega^2 + 2 n^2) d along the vertical;
    # omega is the rate of the centre of mass and n^2 = mu/R^3 at the spacecraft.
    state = vertical_state(alpha=beta)
    n2 = PARAMS.mu / spacecraft_distance(state)[0] ** 3
    vertical_body = (D * math.cos(beta), -D * math.sin(beta))
    out = sensed_acceleration(state, np.zeros((1, 5)), PARAMS, 0.0, vertical_body)
    got = out["x_rotation_term_body"] + out["x_gravity_gradient_term_body"]
    assert_allclose(got, -(OMEGA**2 + 2 * n2) * D * math.cos(beta), rtol=RTOL, atol=1e-15 * n2 * D)


def test_gravity_gradient_uses_the_local_vertical_of_the_spacecraft() -> None:
    # With the tether tilted, the spacecraft sits at y = r1 sin(phi) ahead of the vertical of the
    # centre of mass; the gradient term, rotated to the orbital frame, is -G rho with the
    # vertical u = (r + x, y) / R of the spacecraft's own position.
    phi, alpha = 0.3, -0.1  # rad
    state = vertical_state(phi=phi, alpha=alpha)
    point = np.array([D, 0.7 * D])  # m
    out = sensed_acceleration(state, np.zeros((1, 5)), PARAMS, 0.0, tuple(point))
    x_sc, y_sc, _, _ = gen.positions_orbital(list(state.T), PARAMS.as_tuple(), np)
    position = np.array([RADIUS + x_sc[0], y_sc[0]])
    distance = np.linalg.norm(position)
    u = position / distance
    b = phi + alpha
    rotation = np.array([[math.cos(b), -math.sin(b)], [math.sin(b), math.cos(b)]])
    rho_orbital = rotation @ point
    expected_orbital = -(PARAMS.mu / distance**3) * (3 * u * (u @ rho_orbital) - rho_orbital)
    got = rotation @ np.array([out["x_gravity_gradient_term_body"][0], out["y_gravity_gradient_term_body"][0]])
    assert_allclose(got, expected_orbital, rtol=1e-10, atol=1e-15 * PARAMS.mu / distance**3 * D)


# --- frames and signs --------------------------------------------------------------------

def test_body_rotated_by_90_degrees_sees_the_pull_along_plus_y1() -> None:
    # alpha = +90 deg: the tether direction e lies along -y1, so the pull -P e lies along +y1.
    tension = 2.0  # N
    state = vertical_state(alpha=math.pi / 2)
    out = sensed_acceleration(state, np.zeros((1, 5)), PARAMS, tension, (0.0, 0.0))
    assert_allclose([out["x_sensor_body"][0], out["y_sensor_body"][0]], [0.0, tension / M1],
                    rtol=RTOL, atol=1e-15 * tension / M1)


@pytest.mark.parametrize("rotation", [math.pi / 2, -math.pi / 2, math.pi])  # rad
def test_rotating_the_body_rotates_the_body_components_the_other_way(rotation: float) -> None:
    phi, alpha = 0.2, 0.05  # rad
    tension = 2.0  # N
    before = sensed_acceleration(vertical_state(phi=phi, alpha=alpha), np.zeros((1, 5)), PARAMS, tension, (0.0, 0.0))
    after = sensed_acceleration(vertical_state(phi=phi, alpha=alpha + rotation), np.zeros((1, 5)), PARAMS, tension,
                                (0.0, 0.0))
    c, s = math.cos(rotation), math.sin(rotation)
    expected = np.array([[c, s], [-s, c]]) @ np.array([before["x_sensor_body"][0], before["y_sensor_body"][0]])
    assert_allclose([after["x_sensor_body"][0], after["y_sensor_body"][0]], expected,
                    rtol=RTOL, atol=1e-15 * tension / M1)


@pytest.mark.parametrize(("phi", "alpha"), [(0.0, 0.0), (0.3, 0.0), (-0.4, 1.2), (0.1, -2.8)])  # rad
def test_tension_term_in_the_orbital_frame_is_minus_p_e_over_m1(phi: float, alpha: float) -> None:
    tension = 1.7  # N
    out = sensed_acceleration(vertical_state(phi=phi, alpha=alpha), np.zeros((1, 5)), PARAMS, tension, (0.0, 0.0))
    b = phi + alpha
    body = np.array([out["x_tension_term_body"][0], out["y_tension_term_body"][0]])
    orbital = np.array([[math.cos(b), -math.sin(b)], [math.sin(b), math.cos(b)]]) @ body
    assert_allclose(orbital, -tension / M1 * np.array([math.cos(phi), math.sin(phi)]),
                    rtol=RTOL, atol=1e-15 * tension / M1)


# --- plumbing ------------------------------------------------------------------------------

@pytest.mark.parametrize("formulation", ["paper", "corrected", "coupled"])
def test_trajectory_accelerations_match_the_scalar_accelerations(formulation: str) -> None:
    state = np.array([[6.708e6, 1.0, 0.2, 1.15e-3, 1e4, 2.0, 0.1, 1e-4, 0.05, 1e-3],
                      [6.71e6, -0.5, 0.3, 1.14e-3, 2e4, -1.0, -0.2, 2e-4, -0.1, -2e-3]])
    tension = np.array([1.5, 0.7])  # N
    expected = [accelerations(formulation, list(row), PARAMS, float(p)) for row, p in zip(state, tension)]
    assert_allclose(trajectory_accelerations(state, PARAMS, tension, formulation), expected, rtol=1e-14, atol=0.0)


def test_circular_trajectory_accelerations_have_no_orbital_acceleration() -> None:
    acc = trajectory_accelerations(vertical_state(3, phi=0.1), PARAMS, 1.0, orbit_kind="circular")
    assert_allclose(acc[:, :2], 0.0, atol=0.0)


def test_every_output_has_metadata() -> None:
    out = sensed_acceleration(vertical_state(2), np.zeros((2, 5)), PARAMS, 1.0, (0.0, 0.0))
    assert set(out) == set(MICROACCELERATION_METADATA)


def test_accelerations_of_the_wrong_shape_are_rejected() -> None:
    with pytest.raises(ValueError, match="expected \\(2, 5\\)"):
        sensed_acceleration(vertical_state(2), np.zeros((2, 3)), PARAMS, 1.0, (0.0, 0.0))
