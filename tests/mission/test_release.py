"""Release of the end body: velocity deficit, swing, continuity with the model, lift to 3D.

Notation: ``r2`` is the end body's distance from the system centre of mass,
``r2 = (m1 + m_t/2) l / m`` (the issue's ``L``; it differs from the tether length ``l`` by the
factor ``1 - (m2 + m_t/2)/m``, 0.38 % here, more than the O(L/r) correction tested below), and
``rho_r = r2 / r``. docs/return.md derives every formula used here.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from tethersim.mission import (
    EARTH,
    Capsule,
    CapsuleError,
    FlightSettings,
    OrbitPlane,
    US76,
    orbital_elements,
    propagate_flight,
    release_state,
)
from tethersim.mission.orbit import vis_viva_semi_major_axis
from tethersim.mission.release import planar_inertial_states
from tethersim.control.tension import UniformDeployment
from tethersim.integrate import run
from tethersim.integrate.problem import (
    CircularOrbit,
    EllipticOrbit,
    InitialTetherState,
    Phase,
    PhaseEnd,
    Problem,
    SolverSettings,
)
from tethersim.model.parameters import Parameters

from capsule_cases import OMEGA, PARAMS, PLANE, RADIUS, TETHERED, end_body_distance, vertical_state

EPS = np.finfo(float).eps

# --- still tether along the vertical -----------------------------------------------------------------


@pytest.mark.parametrize("length", [1e3, 10e3, 30e3, 100e3])
def test_vertical_release_deficit_correction_is_r2_over_4r(length: float) -> None:
    """deficit = sqrt(mu/(r - r2)) - (r - r2) omega = (3/2) omega r2 (1 + rho_r/4 + 5 rho_r^2/24 + ...).

    The relative excess over (3/2) omega r2 is rho_r/4; the next term makes it differ from
    rho_r/4 by the relative amount (5/6) rho_r, so rtol = rho_r bounds it (with the rho_r^2
    term of the series; round-off in the deficit is ~1e-12 m/s, 1e-7 of the smallest
    correction tested).
    """
    rel = release_state(vertical_state(length), PARAMS, PLANE)
    r2 = end_body_distance(PARAMS, length)
    rho_r = r2 / RADIUS
    excess = rel.velocity_deficit / (1.5 * OMEGA * r2) - 1.0
    assert_allclose(excess, rho_r / 4, rtol=rho_r)


@pytest.mark.parametrize("length", [1e3, 30e3])
def test_vertical_release_deficit_is_the_exact_geometric_one(length: float) -> None:
    """Without the series: the end body at r - r2 moving at (r - r2) omega (round-off: 1e-9 relative)."""
    rel = release_state(vertical_state(length), PARAMS, PLANE)
    r_end = RADIUS - end_body_distance(PARAMS, length)
    expected = math.sqrt(EARTH.mu / r_end) - r_end * OMEGA
    assert_allclose(rel.velocity_deficit, expected, rtol=1e-9)


def test_vertical_release_perigee_from_vis_viva_equals_propagated_minimum_radius() -> None:
    """Released at apogee (horizontal velocity): r_p = 2 a - r_a with a from vis-viva; the
    two-body propagation (no drag, no J2) locates its minimum radius at r . v = 0 to ~1e-9 m
    (Taylor tolerance 2.2e-16 on lengths in units of 6378 km); rtol 1e-12 allows 7e-6 m."""
    rel = release_state(vertical_state(30e3), PARAMS, PLANE)
    a = vis_viva_semi_major_axis(EARTH.mu, rel.end_radius, rel.end_speed)
    perigee_vis_viva = 2 * a - rel.end_radius
    body = replace(EARTH, j2=0.0)
    period = 2 * math.pi * math.sqrt(a**3 / EARTH.mu)
    settings = FlightSettings(body, US76, Capsule(math.inf, 0.1, None), 120e3, period, period / 8)
    flight = propagate_flight(settings, rel.end_position, rel.end_velocity)
    perigees = flight.events_of("perigee")
    assert_allclose(np.linalg.norm(perigees[0].position), perigee_vis_viva, rtol=1e-12)


def test_vertical_release_puts_the_capsule_at_apogee() -> None:
    """The flight-path angle is zero: the velocity is horizontal (round-off ~1e-16 rad)."""
    rel = release_state(vertical_state(30e3), PARAMS, PLANE)
    assert abs(rel.end_flight_path_angle) < 1e-13


# --- release at the vertical crossing of a swing -------------------------------------------------------


def swing_to_the_vertical(phi_max: float, length: float) -> np.ndarray:
    """Model state where a locked-length tether, let go at phi = phi_max at rest, crosses the vertical."""
    problem = Problem(
        params=PARAMS,
        orbit=CircularOrbit(RADIUS),
        initial=InitialTetherState(length, 0.0, phi_max, 0.0, 0.0, 0.0),
        law=None,
        duration=3000.0,
        output_step=10.0,
        phases=(Phase(UniformDeployment(rate=0.0), (PhaseEnd("angle", 0.0, "any"),), "swing"),),
        solver=SolverSettings(tolerance=1e-15),
    )
    trajectory = run(problem)
    assert trajectory.status.code == "phases_complete", trajectory.status
    return trajectory.state[-1]


SWINGS = [math.radians(10.0), math.radians(45.0)]


@pytest.mark.parametrize("phi_max", SWINGS)
@pytest.mark.parametrize("start", ["ahead", "behind"])
def test_swing_release_deficit_follows_the_pendulum_relation(phi_max: float, start: str) -> None:
    """deficit = (3/2) omega r2 (1 + rho_r/4) + r2 phi_dot, phi_dot = +-sqrt(3) omega sin(phi_max).

    Started ahead (phi = -phi_max) the end body crosses the vertical moving backwards
    (phi_dot > 0, the back-swing): the deficit grows. The dropped term of the series is
    (3/2)(5/24) rho_r^2 omega r2 = 2.1e-4 m/s here; atol is 1.2 times it.
    """
    length = 30e3
    sign = -1.0 if start == "ahead" else 1.0
    state = swing_to_the_vertical(sign * phi_max, length)
    rel = release_state(state, PARAMS, PLANE)
    r2 = end_body_distance(PARAMS, length)
    rho_r = r2 / RADIUS
    phi_dot = -sign * math.sqrt(3.0) * OMEGA * math.sin(phi_max)
    expected = 1.5 * OMEGA * r2 * (1 + rho_r / 4) + r2 * phi_dot
    assert_allclose(rel.velocity_deficit, expected, rtol=0, atol=1.2 * (1.5 * 5 / 24) * rho_r**2 * OMEGA * r2)


@pytest.mark.parametrize("phi_max", SWINGS)
def test_swing_rate_at_the_vertical_is_sqrt3_omega_sin_phi_max(phi_max: float) -> None:
    """The libration integral phi_dot^2 = 3 omega^2 (sin^2 phi_max - sin^2 phi) is exact for a
    locked length and Delta = 0; the run's error is ~1e-13 relative (tolerance 1e-15)."""
    state = swing_to_the_vertical(-phi_max, 30e3)
    assert_allclose(state[7], math.sqrt(3.0) * OMEGA * math.sin(phi_max), rtol=1e-11)


# --- continuity with the model ---------------------------------------------------------------------------

MOVING_STATES = {
    # deploying at 3 m/s, swung ahead and rotating, on an elliptic orbit (r_dot != 0)
    "deploying": [RADIUS + 5e3, 12.0, 0.7, 1.0007 * OMEGA, 10e3, 3.0, -0.3, 2e-4, 0.05, 1e-3],
    # retrieving, behind the vertical
    "retrieving": [RADIUS, -4.0, 2.0, OMEGA, 25e3, -1.5, 0.4, -8e-4, 0.0, 0.0],
}


def hand_end_body_planar_state(state: list[float], params: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """The end body's planar inertial state, differentiated by hand from CONVENTIONS.md section 3.

    x_end = -r2 e, e = (cos phi, sin phi), r2 = (m1_0 - rho l/2) l / m, dr2/dl = (m1_0 - rho l)/m.
    """
    r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot = state[:8]
    m = params.total_mass
    r2 = (params.m1_0 - params.rho * l / 2) * l / m
    dr2 = (params.m1_0 - params.rho * l) / m
    e = np.array([math.cos(phi), math.sin(phi)])
    e_perp = np.array([-math.sin(phi), math.cos(phi)])
    x, y = -r2 * e
    x_dot, y_dot = -dr2 * l_dot * e - r2 * phi_dot * e_perp
    e_x = np.array([math.cos(theta), math.sin(theta)])
    e_y = np.array([-math.sin(theta), math.cos(theta)])
    position = (r + x) * e_x + y * e_y
    velocity = (r_dot + x_dot - theta_dot * y) * e_x + (theta_dot * (r + x) + y_dot) * e_y
    return position, velocity


@pytest.mark.parametrize("case", MOVING_STATES)
def test_end_body_velocity_equals_hand_differentiation(case: str) -> None:
    """Complex-step derivative of the model's geometry vs the hand formula: round-off only
    (a few eps of the largest term, r theta_dot ~ 7.7e3 m/s)."""
    state = MOVING_STATES[case]
    _, velocity = planar_inertial_states(state, PARAMS)["end"]
    _, expected = hand_end_body_planar_state(state, PARAMS)
    assert_allclose(velocity, expected, rtol=0, atol=16 * EPS * 7.8e3)


@pytest.mark.parametrize("case", MOVING_STATES)
def test_end_body_position_equals_hand_geometry(case: str) -> None:
    """Round-off of positions ~7e6 m."""
    state = MOVING_STATES[case]
    position, _ = planar_inertial_states(state, PARAMS)["end"]
    expected, _ = hand_end_body_planar_state(state, PARAMS)
    assert_allclose(position, expected, rtol=0, atol=16 * EPS * 7e6)


@pytest.fixture(scope="module")
def deploying_run():
    """A 20 s model run: elliptic orbit, deploying at 3 m/s, swinging, sampled every 0.25 s."""
    params = Parameters(**{**TETHERED, "Delta": 1.0})
    orbit = EllipticOrbit.from_perigee_apogee(params.mu, RADIUS - 30e3, RADIUS + 70e3, 1.0)
    problem = Problem(params=params, orbit=orbit, initial=InitialTetherState(10e3, 3.0, -0.3, 2e-4, 0.05, 1e-3),
                      law=UniformDeployment(rate=3.0), duration=20.0, output_step=0.25,
                      solver=SolverSettings(tolerance=1e-16))
    return params, run(problem)


@pytest.mark.parametrize("point", ["end", "spacecraft"])
def test_release_velocity_equals_finite_difference_along_a_model_run(deploying_run, point: str) -> None:
    """Five-point central difference of the released position along the integrated run.

    Truncation h^4/30 |x^(5)| with |x^(5)| ~ omega^5 r = 1.4e-8 m/s^5, h = 0.25 s: 2e-12 m/s.
    Round-off: the 18 eps |R| / (12 h) of the stencil on |R| ~ 6.7e6 m is 9e-9 m/s; the
    integrator's error is smooth along the run and differentiates to far less. atol = 3 x
    round-off; a velocity wrong by 1e-4 of the ~15 m/s relative motion fails by 100x.
    """
    params, trajectory = deploying_run
    h = 0.25  # s, the output step
    k = int(np.searchsorted(trajectory.time, 10.0))
    assert_allclose(trajectory.time[k - 2:k + 3] - trajectory.time[k], h * np.arange(-2, 3), atol=1e-12)
    positions = np.array([getattr(release_state(trajectory.state[k + j], params, PLANE), f"{point}_position")
                          for j in range(-2, 3)])
    finite_difference = (positions[0] - 8 * positions[1] + 8 * positions[3] - positions[4]) / (12 * h)
    velocity = getattr(release_state(trajectory.state[k], params, PLANE), f"{point}_velocity")
    assert_allclose(velocity, finite_difference, rtol=0, atol=3 * 18 * EPS * 6.8e6 / (12 * h))


def test_flight_starts_from_the_released_state_exactly() -> None:
    """The handoff copies the state: bit for bit."""
    rel = release_state(MOVING_STATES["deploying"], PARAMS, PLANE)
    settings = FlightSettings(EARTH, US76, Capsule(50.0, 0.2, None), 120e3, 10.0, 1.0)
    flight = propagate_flight(settings, rel.end_position, rel.end_velocity)
    assert_array_equal(np.concatenate([flight.position[0], flight.velocity[0]]),
                       np.concatenate([rel.end_position, rel.end_velocity]))


# --- momentum and the spacecraft's new orbit -------------------------------------------------------------


@pytest.mark.parametrize("case", MOVING_STATES)
def test_momentum_is_shared_between_capsule_and_the_rest(case: str) -> None:
    """m2 V_end + m1_0 V_remaining = m V_C (round-off on m |V| ~ 5e7 kg m/s)."""
    rel = release_state(MOVING_STATES[case], PARAMS, PLANE)
    momentum = PARAMS.m2 * rel.end_velocity + PARAMS.m1_0 * rel.remaining_velocity
    assert_allclose(momentum, PARAMS.total_mass * rel.centre_velocity, rtol=0, atol=64 * EPS * 6020 * 7.8e3)


@pytest.mark.parametrize("case", MOVING_STATES)
def test_remaining_centre_of_mass_is_opposite_the_end_body(case: str) -> None:
    """The model's geometry puts C at the centre of mass: m2 (R_end - R_C) + m1_0 (R_rest - R_C) = 0."""
    rel = release_state(MOVING_STATES[case], PARAMS, PLANE)
    balance = PARAMS.m2 * (rel.end_position - rel.centre_position) + PARAMS.m1_0 * (rel.remaining_position - rel.centre_position)
    assert_allclose(balance, 0.0, atol=64 * EPS * 6020 * 7e6)


def test_release_raises_the_rest_of_the_system() -> None:
    """After a vertical release the rest is at perigee of an orbit whose apogee is above C's circle."""
    rel = release_state(vertical_state(30e3), PARAMS, PLANE)
    assert rel.remaining_elements.apogee_radius > RADIUS


# --- the lift to 3D ----------------------------------------------------------------------------------


@pytest.mark.parametrize("inclination", [0.3, math.radians(62.9), 2.5])
def test_lifted_centre_orbit_has_the_plane_inclination(inclination: float) -> None:
    plane = OrbitPlane(inclination, 1.2, 0.4)
    rel = release_state(MOVING_STATES["deploying"], PARAMS, plane)
    elements = orbital_elements(rel.centre_position, rel.centre_velocity, EARTH.mu)
    assert_allclose(elements.inclination, inclination, rtol=0, atol=1e-14)


@pytest.mark.parametrize("inclination", [0.3, math.radians(62.9), 2.5])
def test_lifted_centre_orbit_has_the_plane_node(inclination: float) -> None:
    plane = OrbitPlane(inclination, 1.2, 0.4)
    rel = release_state(MOVING_STATES["deploying"], PARAMS, plane)
    elements = orbital_elements(rel.centre_position, rel.centre_velocity, EARTH.mu)
    assert_allclose(elements.raan, 1.2, rtol=0, atol=1e-14)


def test_centre_argument_of_latitude_is_theta_plus_u0() -> None:
    state = MOVING_STATES["deploying"]
    plane = OrbitPlane(1.0, 1.2, 0.4)
    rel = release_state(state, plane=plane, params=PARAMS)
    elements = orbital_elements(rel.centre_position, rel.centre_velocity, EARTH.mu)
    assert_allclose(elements.argument_of_latitude, (state[2] + 0.4) % (2 * math.pi), rtol=0, atol=1e-13)


def test_plane_from_epoch_puts_the_x_axis_at_the_given_latitude() -> None:
    plane = OrbitPlane.from_epoch(1.0, 1.2, latitude_at_epoch=0.9, theta_at_epoch=0.7)
    assert_allclose(plane.argument_of_latitude(0.7), 0.9, rtol=0, atol=1e-15)


# --- bad inputs -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("index, value, words", [
    (0, -1.0, ["r = -1.0 m", "positive"]),
    (4, 0.0, ["l = 0.0 m", "positive"]),
    (7, math.nan, ["phi_dot = nan rad/s", "finite"]),
    (4, 4e7, ["l = 40000000.0 m", "stored tether"]),
])
def test_bad_state_names_field_value_and_unit(index: int, value: float, words: list[str]) -> None:
    state = list(MOVING_STATES["deploying"])
    state[index] = value
    with pytest.raises(CapsuleError) as error:
        release_state(state, PARAMS, PLANE)
    assert all(w in str(error.value) for w in words), str(error.value)


def test_short_state_is_refused() -> None:
    with pytest.raises(CapsuleError, match="9 components: expected 10"):
        release_state(MOVING_STATES["deploying"][:9], PARAMS, PLANE)


def test_inclination_out_of_range_names_value_and_unit() -> None:
    with pytest.raises(CapsuleError, match=r"inclination = 3.5 rad: must be in \[0, pi\]"):
        OrbitPlane(3.5, 0.0, 0.0)
