"""Mission outputs: ground points, peaks, downrange, and the landing point's sensitivity to the release time."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tethersim.mission import (
    EARTH,
    US76,
    Capsule,
    CapsuleError,
    FlightBody,
    FlightSettings,
    FlightStatus,
    OrbitPlane,
    Parachute,
    ground_point,
    landing_sensitivity,
    landing_sensitivity_from_states,
    mission_outputs,
    propagate_flight,
    release_state,
)
from tethersim.mission.entry import SUTTON_GRAVES_EARTH, sutton_graves_heat_flux
from tethersim.mission.earth import earth_fixed, geodetic_coordinates, great_circle_distance
from tethersim.mission.flight import altitude

from capsule_cases import OMEGA, PARAMS, PLANE, vertical_state

# --- frames -----------------------------------------------------------------------------------------


def ellipsoid_point(latitude: float, longitude: float, height: float) -> np.ndarray:
    """Earth-fixed position of a geodetic point (the closed form)."""
    a, e2 = EARTH.equatorial_radius, EARTH.eccentricity_squared
    n = a / math.sqrt(1 - e2 * math.sin(latitude) ** 2)
    return np.array([(n + height) * math.cos(latitude) * math.cos(longitude),
                     (n + height) * math.cos(latitude) * math.sin(longitude),
                     (n * (1 - e2) + height) * math.sin(latitude)])


POINTS = [(0.3, 1.0, 0.0), (-1.2, -2.5, 250e3), (1.5, 3.0, 10e3), (0.0, 0.0, 1e6)]


@pytest.mark.parametrize("latitude, longitude, height", POINTS)
def test_geodetic_latitude_round_trip(latitude: float, longitude: float, height: float) -> None:
    """Converged iteration: round-off, 1e-14 rad."""
    lat, _, _ = geodetic_coordinates(ellipsoid_point(latitude, longitude, height), EARTH)
    assert_allclose(lat, latitude, rtol=0, atol=1e-14)


@pytest.mark.parametrize("latitude, longitude, height", POINTS)
def test_geodetic_height_round_trip(latitude: float, longitude: float, height: float) -> None:
    """Round-off on 7e6 m: 1e-8 m."""
    _, _, h = geodetic_coordinates(ellipsoid_point(latitude, longitude, height), EARTH)
    assert_allclose(h, height, rtol=0, atol=1e-8)


def test_longitude_is_measured_from_greenwich() -> None:
    """The inertial x axis lies at longitude -theta_G."""
    point = ground_point([7e6, 0.0, 0.0], time_since_epoch=100.0, greenwich_angle_at_epoch=0.5, body=EARTH)
    assert_allclose(point.longitude, -(0.5 + EARTH.rotation_rate * 100.0), rtol=0, atol=1e-15)


def test_a_point_fixed_on_the_earth_keeps_its_earth_fixed_position() -> None:
    fixed = np.array([4e6, 3e6, 2e6])
    t = 3600.0  # s
    angle = 0.2 + EARTH.rotation_rate * t
    inertial = earth_fixed(fixed, -angle)  # the inverse rotation
    assert_allclose(ground_point(inertial, t, 0.2, EARTH).position_fixed, fixed, rtol=0, atol=1e-8)


def test_sutton_graves_value() -> None:
    """k sqrt(rho / R_n) v^3 with k = 1.7415e-4 kg^0.5/m: 1e-4 kg/m^3, 0.5 m, 7 km/s -> 8.4468e5 W/m^2."""
    assert_allclose(sutton_graves_heat_flux(1e-4, 7000.0, 0.5), SUTTON_GRAVES_EARTH * math.sqrt(2e-4) * 7000.0**3,
                    rtol=1e-15)


# --- a YES2-like release and its mission outputs ------------------------------------------------------

#: Fotino-like capsule: about 6 kg behind a 0.4 m heat shield, C_D ~ 1: beta = 48 kg/m^2;
#: a 2 kg/m^2 parachute at 4 km.
CAPSULE = Capsule(ballistic_coefficient=48.0, nose_radius=0.2, parachute=Parachute(4e3, 2.0))
SETTINGS = FlightSettings(EARTH, US76, CAPSULE, 120e3, 3 * 5400.0, 5.0)
GREENWICH_AT_EPOCH = 0.3  # rad


def swing_state(t: float) -> list[float]:
    """Vertical crossing of a 45 deg back-swing at t = 0 (small-amplitude phase law around it)."""
    rate = math.sqrt(3) * OMEGA
    amplitude = math.radians(45.0)
    state = vertical_state(30e3, phi_dot=amplitude * rate * math.cos(rate * t), theta=OMEGA * t)
    state[6] = amplitude * math.sin(rate * t)
    return state


def rotated_swing_state(t: float) -> list[float]:
    """The release state of ``swing_state(0)`` carried along the circular orbit to ``theta = omega t``."""
    state = swing_state(0.0)
    state[2] = OMEGA * t
    return state


@pytest.fixture(scope="module")
def yes2_flight():
    rel = release_state(swing_state(0.0), PARAMS, PLANE)
    flight = propagate_flight(SETTINGS, rel.end_position, rel.end_velocity)
    return rel, flight, mission_outputs(flight, release_time=0.0, greenwich_angle_at_epoch=GREENWICH_AT_EPOCH)


def test_yes2_like_capsule_lands_on_its_first_revolution(yes2_flight) -> None:
    rel, _, outputs = yes2_flight
    assert outputs.flight_time < rel.end_elements.period


def test_yes2_like_capsule_lands(yes2_flight) -> None:
    _, _, outputs = yes2_flight
    assert outputs.status is FlightStatus.LANDED


def test_deficit_output_is_the_release_deficit(yes2_flight) -> None:
    rel, _, outputs = yes2_flight
    assert_allclose(outputs.velocity_deficit, rel.velocity_deficit, rtol=1e-12)


def test_peak_heating_is_at_a_located_maximum_or_a_layer_boundary(yes2_flight) -> None:
    """Exactness of the peak: it falls on a located event, not on a grid sample."""
    _, flight, outputs = yes2_flight
    located = [e.time for e in flight.events if e.kind in ("heating_maximum", "layer")]
    assert np.min(np.abs(np.array(located) - outputs.peak_heat_flux_time)) == 0.0


def test_peak_deceleration_is_at_a_located_maximum_or_a_layer_boundary(yes2_flight) -> None:
    _, flight, outputs = yes2_flight
    located = [e.time for e in flight.events if e.kind in ("drag_maximum", "layer")]
    assert np.min(np.abs(np.array(located) - outputs.peak_deceleration_time)) == 0.0


def test_entry_state_is_located_at_the_interface(yes2_flight) -> None:
    """Located on the Taylor polynomial: 1e-6 m."""
    _, flight, _ = yes2_flight
    entry = flight.events_of("entry_interface")[0]
    assert_allclose(float(altitude(entry.position, EARTH)), 120e3, rtol=0, atol=1e-6)


def test_entry_flight_path_angle_is_descending(yes2_flight) -> None:
    _, _, outputs = yes2_flight
    assert outputs.entry_flight_path_angle < 0.0


def test_landing_latitude_is_within_the_inclination(yes2_flight) -> None:
    """No ground point of an orbit inclined at i exceeds |geocentric latitude| = i (J2 moves i by ~1e-3)."""
    _, _, outputs = yes2_flight
    assert abs(outputs.final_point.geocentric_latitude) <= PLANE.inclination + 1e-3


# --- sensitivity to the release time ------------------------------------------------------------------


def test_releases_along_one_trajectory_land_at_one_point() -> None:
    """The flight's dynamics are autonomous in the inertial frame (zonal gravity, axisymmetric
    rotating air), so states taken along one flight land at the same place and instant: every
    rate vanishes (to the integration's ~1e-9 s in the landing time)."""
    rel = release_state(swing_state(0.0), PARAMS, PLANE)
    reference = propagate_flight(replace(SETTINGS, sample_interval=1.0), rel.end_position, rel.end_velocity)
    releases = [(t, reference.position[k], reference.velocity[k])
                for t in (10.0, 12.0, 14.0) for k in [int(np.flatnonzero(reference.time == t)[0])]]
    sensitivity = landing_sensitivity_from_states(SETTINGS, releases, GREENWICH_AT_EPOCH)
    assert abs(sensitivity.landing_time_rate) < 1e-6


def test_equatorial_release_later_moves_the_landing_east_at_omega_minus_earth_rate() -> None:
    """Equatorial orbit: a rotation about z is a symmetry of the whole flight model (J2, the
    ellipsoid, the rotating air). Releasing dt later rotates the trajectory by omega dt and
    delays it by dt, so the landing longitude moves at omega - omega_E (round-off of the
    flights ~1e-12 rad over 2 s)."""
    plane = OrbitPlane(0.0, 0.0, 0.0)

    def release_at(t: float):
        rel = release_state(rotated_swing_state(t), PARAMS, plane)
        return rel.end_position, rel.end_velocity

    sensitivity = landing_sensitivity(SETTINGS, release_at, 0.0, 1.0, GREENWICH_AT_EPOCH)
    assert_allclose(sensitivity.longitude_rate, OMEGA - EARTH.rotation_rate, rtol=1e-8)


@pytest.fixture(scope="module")
def still_sphere_sensitivity():
    """Non-rotating sphere without J2: the flight stays in the orbit plane, and releasing dt
    later rotates it by omega dt in that plane and delays it by dt."""
    sphere = FlightBody("sphere", EARTH.mu, EARTH.equatorial_radius, 0.0, 0.0, 0.0)

    def release_at(t: float):
        rel = release_state(rotated_swing_state(t), PARAMS, PLANE)
        return rel.end_position, rel.end_velocity

    return sphere, landing_sensitivity(replace(SETTINGS, body=sphere), release_at, 0.0, 2.0, GREENWICH_AT_EPOCH)


def test_release_later_on_a_still_sphere_moves_the_landing_at_omega_r(still_sphere_sensitivity) -> None:
    """The landing moves along the orbit's great circle: ground rate = omega R (1e-8 relative)."""
    sphere, sensitivity = still_sphere_sensitivity
    assert_allclose(sensitivity.ground_rate, OMEGA * sphere.mean_radius, rtol=1e-8)


def test_release_later_on_a_still_sphere_delays_the_landing_by_as_much(still_sphere_sensitivity) -> None:
    _, sensitivity = still_sphere_sensitivity
    assert_allclose(sensitivity.landing_time_rate, 1.0, rtol=1e-9)


def test_swing_release_sensitivity_converges_with_the_step() -> None:
    """Central differences with dt = 1 s and 2 s agree to O(dt^2): the measured rate is a
    derivative, not noise (relative change 1e-5 measured; rtol 1e-4)."""
    def release_at(t: float):
        rel = release_state(swing_state(t), PARAMS, PLANE)
        return rel.end_position, rel.end_velocity

    one = landing_sensitivity(SETTINGS, release_at, 0.0, 1.0, GREENWICH_AT_EPOCH)
    two = landing_sensitivity(SETTINGS, release_at, 0.0, 2.0, GREENWICH_AT_EPOCH)
    assert_allclose(two.ground_rate, one.ground_rate, rtol=1e-4)


def test_great_circle_quarter_turn() -> None:
    assert_allclose(great_circle_distance([1.0, 0.0, 0.0], [0.0, 2.0, 0.0], 6.371e6), 6.371e6 * math.pi / 2,
                    rtol=1e-15)


# --- bad inputs ---------------------------------------------------------------------------------------


def test_sensitivity_needs_two_releases() -> None:
    with pytest.raises(CapsuleError, match="releases: 1 given, at least 2"):
        landing_sensitivity_from_states(SETTINGS, [(0.0, [7e6, 0, 0], [0, 7e3, 0])], 0.0)


def test_sensitivity_refuses_a_flight_that_does_not_land() -> None:
    r = EARTH.equatorial_radius + 400e3
    circular = [0.0, math.sqrt(EARTH.mu / r), 0.0]
    short = replace(SETTINGS, time_limit=600.0, sample_interval=60.0)
    with pytest.raises(CapsuleError, match=r"release at t = 0.0 s: the flight ended as in_orbit, not landed"):
        landing_sensitivity_from_states(short, [(0.0, [r, 0, 0], circular), (1.0, [r, 0, 0], circular)], 0.0)


def test_sensitivity_step_must_be_positive() -> None:
    with pytest.raises(CapsuleError, match=r"time_step = 0.0 s: must be positive"):
        landing_sensitivity(SETTINGS, lambda t: ([7e6, 0, 0], [0, 7e3, 0]), 0.0, 0.0, 0.0)


# --- the altitude reference of the outputs ------------------------------------------------------------

#: Drag off, a minute of flight: the outputs of the release orbit without an entry.
COAST = FlightSettings(EARTH, US76, Capsule(math.inf, 0.2, None), 120e3, 60.0, 10.0)


def release_at_apogee(latitude: float, height: float):
    """Mission outputs of a release at the geodetic point (``latitude`` [rad], longitude 0,
    ``height`` [m]) with a horizontal velocity 0.5 % below the circular speed: the release
    point is the apogee of an elliptic orbit (about 250 x 120 km above the ellipsoid)."""
    position = ellipsoid_point(latitude, 0.0, height)
    horizontal = np.cross(position, [0.0, 1.0, 0.0])  # the point is in the x-z plane
    speed = 0.995 * math.sqrt(EARTH.mu / np.linalg.norm(position))  # m/s
    flight = propagate_flight(COAST, position, speed * horizontal / np.linalg.norm(horizontal))
    return position, mission_outputs(flight, release_time=0.0, greenwich_angle_at_epoch=0.0)


@pytest.mark.parametrize("latitude", [0.0, math.radians(45.0), math.radians(61.7), math.pi / 2])
def test_a_release_at_apogee_reads_the_same_geodetic_altitude_as_the_apogee(latitude: float) -> None:
    """The apogee comes from the elements of the release state: their round trip leaves ~1e-9 m
    on 7e6 m, and along the track at the apogee the height changes only to second order."""
    _, outputs = release_at_apogee(latitude, 250e3)
    assert_allclose(outputs.release_geodetic_altitude, outputs.apogee_geodetic_altitude, rtol=0, atol=1e-6)


@pytest.mark.parametrize("latitude", [0.0, math.radians(45.0), math.radians(61.7), math.pi / 2])
def test_the_release_geodetic_altitude_is_the_height_of_its_ellipsoid_point(latitude: float) -> None:
    """geodetic_coordinates against the closed form: 1e-8 m (the round trip above)."""
    _, outputs = release_at_apogee(latitude, 250e3)
    assert_allclose(outputs.release_geodetic_altitude, 250e3, rtol=0, atol=1e-8)


@pytest.mark.parametrize("latitude", [0.0, math.radians(45.0), math.radians(61.7), math.pi / 2])
def test_geodetic_and_equatorial_radius_altitudes_differ_by_the_ellipsoid_below_the_apogee(latitude: float) -> None:
    """At geodetic latitude phi and height h the point is at |r| from the centre, the closed form
    of the ellipsoid: the height above the equatorial radius, |r| - a, is below h by a + h - |r|
    (0 at the equator, a - b = a f = 21384.686 m at the pole)."""
    position, outputs = release_at_apogee(latitude, 250e3)
    expected = EARTH.equatorial_radius + 250e3 - np.linalg.norm(position)  # m
    difference = outputs.apogee_geodetic_altitude - (outputs.apogee_radius - EARTH.equatorial_radius)
    assert_allclose(difference, expected, rtol=0, atol=1e-6)


def test_over_the_pole_the_geodetic_apogee_is_higher_than_above_the_equatorial_radius_by_a_f() -> None:
    """a - b = a f = 6378137 m / 298.257223563 = 21384.686 m: the difference at the pole."""
    _, outputs = release_at_apogee(math.pi / 2, 250e3)
    difference = outputs.apogee_geodetic_altitude - (outputs.apogee_radius - EARTH.equatorial_radius)
    assert_allclose(difference, EARTH.equatorial_radius * EARTH.flattening, rtol=0, atol=1e-6)


@pytest.mark.parametrize("latitude, surface", [(0.0, "equatorial"), (-math.pi / 2, "polar")])
def test_the_perigee_geodetic_altitude_is_the_perigee_radius_less_the_ellipsoid_radius_there(latitude: float,
                                                                                             surface: str) -> None:
    """The perigee is opposite the apogee: over the equator for a release over the equator, over
    the north pole for one over the south pole, where the ellipsoid's normal is the radius and
    the geodetic altitude is |r_p| - a, or |r_p| - b with b = a (1 - f)."""
    _, outputs = release_at_apogee(latitude, 250e3)
    a = EARTH.equatorial_radius  # m
    radius = a if surface == "equatorial" else a * (1 - EARTH.flattening)  # m
    assert_allclose(outputs.perigee_geodetic_altitude, outputs.perigee_radius - radius, rtol=0, atol=1e-6)
