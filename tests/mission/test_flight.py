"""The capsule's flight: J2 secular drift, Allen-Eggers entry, parachute, statuses, bad inputs."""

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
    Parachute,
    exponential_atmosphere,
    orbital_elements,
    propagate_flight,
)
from tethersim.mission.flight import altitude
from tethersim.mission.orbit import Elements, cartesian_state

# --- J2: secular drift of the node and the perigee --------------------------------------------------------

J2_ORBITS = 30
SAMPLES_PER_ORBIT = 64


def secular_rates(a: float, e: float, i: float, body: FlightBody) -> dict[str, float]:
    """Secular rates [rad/s] of the node and the perigee under J2 (Brouwer 1959, mean elements).

    With gamma = J2/2 (R/p)^2, eta = sqrt(1 - e^2), c = cos i:
    first order  dOmega/dt = -3 n gamma c = -(3/2) n J2 (R/p)^2 cos i,
                 domega/dt = (3/2) n gamma (5 c^2 - 1) = (3/4) n J2 (R/p)^2 (5 cos^2 i - 1);
    second order adds n gamma^2 times the polynomials in eta and c below.
    """
    n = math.sqrt(body.mu / a**3)
    eta = math.sqrt(1 - e * e)
    c = math.cos(i)
    gamma = body.j2 / 2 * (body.equatorial_radius / (a * eta * eta)) ** 2
    node_1 = -3 * gamma * c
    node_2 = 3 / 8 * gamma**2 * ((-5 + 12 * eta + 9 * eta**2) * c + (-35 - 36 * eta - 5 * eta**2) * c**3)
    perigee_1 = 1.5 * gamma * (5 * c * c - 1)
    perigee_2 = 3 / 32 * gamma**2 * (-35 + 24 * eta + 25 * eta**2 + (90 - 192 * eta - 126 * eta**2) * c**2
                                     + (385 + 360 * eta + 45 * eta**2) * c**4)
    return {"node_first": n * node_1, "node_second": n * (node_1 + node_2),
            "perigee_first": n * perigee_1, "gamma": gamma}


@pytest.fixture(scope="module", params=[30.0, 110.0], ids=["i30", "i110"])
def j2_drift(request):
    """Measured drift rates over 30 orbits (a = 7500 km, e = 0.05) and the theory's.

    The osculating elements oscillate at the orbital period with amplitude ~J2; their means
    over each orbit (64 equally spaced samples) are fitted by a line in time. The mean a, e,
    i of the run stand for the mean elements of the theory.
    """
    start = Elements(EARTH.mu, 7.5e6, 0.05, math.radians(request.param), 1.0, 2.0, 0.5)
    body = replace(EARTH, rotation_rate=0.0)  # no drag anyway; the rotation only moves the air
    step = start.period / SAMPLES_PER_ORBIT
    settings = FlightSettings(body, US76, Capsule(math.inf, 0.1, None), 120e3, J2_ORBITS * start.period, step)
    flight = propagate_flight(settings, *cartesian_state(start))
    on_grid = np.abs(np.remainder(flight.time / step + 0.5, 1.0) - 0.5) < 1e-9
    elements = [orbital_elements(r, v, body.mu) for r, v in zip(flight.position[on_grid], flight.velocity[on_grid])]
    n = J2_ORBITS * SAMPLES_PER_ORBIT

    def orbit_means(values: np.ndarray) -> np.ndarray:
        return values[:n].reshape(J2_ORBITS, SAMPLES_PER_ORBIT).mean(axis=1)

    times = orbit_means(flight.time[on_grid])
    node = np.polyfit(times, orbit_means(np.unwrap([e.raan for e in elements])), 1)[0]
    perigee = np.polyfit(times, orbit_means(np.unwrap([e.argument_of_perigee for e in elements])), 1)[0]
    mean = {name: np.mean([getattr(e, name) for e in elements[:n]]) for name in ("semi_major_axis", "eccentricity", "inclination")}
    theory = secular_rates(mean["semi_major_axis"], mean["eccentricity"], mean["inclination"], body)
    return {"node": node, "perigee": perigee, **theory}


def test_node_drifts_at_the_first_order_secular_rate(j2_drift) -> None:
    """The first-order rate omits the second-order term, 5.1 gamma relative at 30 deg
    (gamma = J2/2 (R/p)^2 = 3.9e-4), 0.3 gamma at 110 deg; rtol = 10 gamma."""
    assert_allclose(j2_drift["node"], j2_drift["node_first"], rtol=10 * j2_drift["gamma"])


def test_perigee_drifts_at_the_first_order_secular_rate(j2_drift) -> None:
    """Second-order term 6.5 gamma relative at 30 deg, 0.6 gamma at 110 deg; rtol = 10 gamma."""
    assert_allclose(j2_drift["perigee"], j2_drift["perigee_first"], rtol=10 * j2_drift["gamma"])


def test_node_drifts_at_the_second_order_secular_rate(j2_drift) -> None:
    """With Brouwer's second-order term the node rate agrees to 4e-6 (measured); rtol 2e-5 is
    1 % of the second-order term at 30 deg, so this resolves that term."""
    assert_allclose(j2_drift["node"], j2_drift["node_second"], rtol=2e-5)


# --- Allen-Eggers ballistic entry ---------------------------------------------------------------------

RHO0 = 1.225  # kg/m^3
SCALE_HEIGHT = 7200.0  # m
BETA = 100.0  # kg/m^2
ENTRY_SPEED = 7000.0  # m/s
ENTRY_ANGLE = math.radians(-30.0)  # rad
ENTRY_ALTITUDE = 120e3  # m
EXPONENTIAL = exponential_atmosphere(RHO0, SCALE_HEIGHT)


def allen_eggers_peak(entry_density: float) -> tuple[float, float]:
    """Peak deceleration [m/s^2] and its altitude [m] of a straight, gravity-free entry.

    v = v_E exp(-(rho - rho_E) H / (2 beta s)), s = sin|gamma|, so the deceleration
    rho v^2 / (2 beta) peaks at rho* = beta s / H:
    a_max = v_E^2 s / (2 e H) exp(rho_E H / (beta s)),  h* = H ln(rho0 H / (beta s)).
    The factor exp(rho_E H/(beta s)) = 1 + 1.0e-5 here (the density at the interface).
    """
    s = math.sin(-ENTRY_ANGLE)
    a_max = ENTRY_SPEED**2 * s / (2 * math.e * SCALE_HEIGHT) * math.exp(entry_density * SCALE_HEIGHT / (BETA * s))
    return a_max, SCALE_HEIGHT * math.log(RHO0 * SCALE_HEIGHT / (BETA * s))


def steep_entry(body: FlightBody):
    r = [body.equatorial_radius + ENTRY_ALTITUDE, 0.0, 0.0]
    v = [ENTRY_SPEED * math.sin(ENTRY_ANGLE), ENTRY_SPEED * math.cos(ENTRY_ANGLE), 0.0]
    settings = FlightSettings(body, EXPONENTIAL, Capsule(BETA, 0.1, None), ENTRY_ALTITUDE + 1.0, 600.0, 1.0)
    flight = propagate_flight(settings, r, v)
    peak = flight.events_of("drag_maximum")[0]
    deceleration = float(np.asarray(flight.drag_acceleration)[np.argmin(np.abs(flight.time - peak.time))])
    return flight, peak, deceleration


#: Gravity off and a radius of 1e11 m: the path is straight and the local horizontal turns by
#: only (downrange / R) = 1.4e-6 rad over the entry, changing sin|gamma| by 2.4e-6 relative.
FLAT = FlightBody("flat", mu=0.0, equatorial_radius=1e11, flattening=0.0, j2=0.0, rotation_rate=0.0)
#: A non-rotating sphere with point-mass gravity.
SPHERE = FlightBody("sphere", mu=EARTH.mu, equatorial_radius=EARTH.equatorial_radius, flattening=0.0, j2=0.0,
                    rotation_rate=0.0)


def test_flat_entry_peak_deceleration_is_allen_eggers() -> None:
    """Residual: the 2.4e-6 curvature effect (measured 8e-6 before the interface-density
    factor was included); rtol 1e-5."""
    _, _, deceleration = steep_entry(FLAT)
    expected, _ = allen_eggers_peak(EXPONENTIAL.density(ENTRY_ALTITUDE))
    assert_allclose(deceleration, expected, rtol=1e-5)


def test_flat_entry_peak_altitude_is_allen_eggers() -> None:
    """Curvature moves the peak by H x 2.4e-6 = 0.02 m; atol 0.1 m (of 37.2 km)."""
    flight, peak, _ = steep_entry(FLAT)
    _, expected = allen_eggers_peak(EXPONENTIAL.density(ENTRY_ALTITUDE))
    assert_allclose(float(altitude(peak.position, FLAT)), expected, rtol=0, atol=0.1)


def test_flat_entry_speed_at_the_peak_is_exp_minus_half() -> None:
    """v* = v_E exp(-1/2) exp(rho_E H / (2 beta s)) in the same solution; rtol 1e-5."""
    _, peak, _ = steep_entry(FLAT)
    s = math.sin(-ENTRY_ANGLE)
    expected = ENTRY_SPEED * math.exp(-0.5 + EXPONENTIAL.density(ENTRY_ALTITUDE) * SCALE_HEIGHT / (2 * BETA * s))
    assert_allclose(np.linalg.norm(peak.velocity), expected, rtol=1e-5)


def test_earth_entry_peak_deceleration_is_allen_eggers_within_a_few_per_cent() -> None:
    """On the non-rotating sphere with gravity the measured peak is 4.7 % above Allen-Eggers
    (entry values at 120 km). Gravity is the cause: it adds g sin|gamma| along the path (the
    speed at the peak is 1.2 % above v_E exp(-1/2), +2.5 % in v^2), it steepens the path
    more than the curvature flattens it, and it enters the peak condition itself,
    a* = (v*^2/(2H) + g) sin|gamma*| (next test). Tolerance: 6 %."""
    _, _, deceleration = steep_entry(SPHERE)
    expected, _ = allen_eggers_peak(EXPONENTIAL.density(ENTRY_ALTITUDE))
    assert_allclose(deceleration, expected, rtol=0.06)


def test_earth_entry_peak_altitude_is_allen_eggers_within_a_few_per_cent() -> None:
    """Measured 0.43 % (160 m) below; tolerance 2 % of h*."""
    _, peak, _ = steep_entry(SPHERE)
    _, expected = allen_eggers_peak(EXPONENTIAL.density(ENTRY_ALTITUDE))
    assert_allclose(float(altitude(peak.position, SPHERE)), expected, rtol=0.02)


def test_earth_entry_peak_satisfies_the_exact_peak_condition() -> None:
    """d ln(a)/dt = 0 with h_dot = v sin(gamma) and v_dot = -a - g sin(gamma) gives, exactly for an
    exponential atmosphere on a non-rotating sphere, a* = (v*^2/(2H) + g*) sin|gamma*| at the
    located maximum (g* = mu/r*^2); the event is located to round-off, so rtol 1e-10."""
    _, peak, deceleration = steep_entry(SPHERE)
    r, v = np.linalg.norm(peak.position), np.linalg.norm(peak.velocity)
    sin_gamma = -float(peak.position @ peak.velocity) / (r * v)
    assert_allclose(deceleration, (v**2 / (2 * SCALE_HEIGHT) + SPHERE.mu / r**2) * sin_gamma, rtol=1e-10)


# --- parachute and the ground -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def parachute_drop():
    """Dropped from 10 km over the equator; the parachute opens at 5 km, a node of the US76 table."""
    settings = FlightSettings(EARTH, US76, Capsule(100.0, 0.1, Parachute(5e3, 5.0)), 120e3, 2e4, 10.0)
    r = EARTH.equatorial_radius + 10e3
    return propagate_flight(settings, [r, 0.0, 0.0], [0.0, 100.0, 0.0])


def test_drop_lands(parachute_drop) -> None:
    assert parachute_drop.status is FlightStatus.LANDED


def test_landing_is_located_at_zero_altitude(parachute_drop) -> None:
    """Located on the Taylor polynomial: |h| ~ eps x 6.4e6 m = 1.4e-9 m; atol 1e-6 m."""
    assert abs(parachute_drop.altitude[-1]) < 1e-6


def test_parachute_opens_at_its_altitude(parachute_drop) -> None:
    opening = parachute_drop.events_of("parachute")[0]
    assert_allclose(float(altitude(opening.position, EARTH)), 5e3, rtol=0, atol=1e-6)


def test_parachute_descent_reaches_terminal_speed_at_the_ground(parachute_drop) -> None:
    """At terminal speed the drag balances the effective gravity of the rotating frame
    (point mass + J2 + centrifugal, evaluated here independently). The speed still falls
    with the density at dv/dt = -v^2/(2H) = 5e-3 m/s^2, 5e-4 of g; rtol 2e-3. (With the
    parachute at a node of the table, a density layer left stale by the coincident events
    once gave 8.28 instead of 9.78 m/s^2 here.)"""
    r = parachute_drop.position[-1]
    rr = np.linalg.norm(r)
    z2 = (r[2] / rr) ** 2
    k = 1.5 * EARTH.j2 * EARTH.mu * EARTH.equatorial_radius**2 / rr**5
    gravity = -EARTH.mu * r / rr**3 - k * r * np.array([1 - 5 * z2, 1 - 5 * z2, 3 - 5 * z2])
    omega = np.array([0.0, 0.0, EARTH.rotation_rate])
    effective = gravity - np.cross(omega, np.cross(omega, r))
    assert_allclose(parachute_drop.drag_acceleration[-1], np.linalg.norm(effective), rtol=2e-3)


def test_parachute_changes_the_ballistic_coefficient(parachute_drop) -> None:
    after = parachute_drop.time >= parachute_drop.events_of("parachute")[0].time
    assert np.all(parachute_drop.ballistic_coefficient[after] == 5.0)


# --- statuses ------------------------------------------------------------------------------------------


def test_grazing_pass_skips_out() -> None:
    """Perigee at 105 km, apogee 2000 km, beta 1000 kg/m^2: the capsule loses too little in
    one pass to stay in; it climbs back through the interface."""
    R = EARTH.equatorial_radius
    perigee, apogee = R + 105e3, R + 2000e3
    start = Elements(EARTH.mu, (perigee + apogee) / 2, (apogee - perigee) / (apogee + perigee), 0.9, 0.1, 0.2, math.pi)
    settings = FlightSettings(EARTH, US76, Capsule(1000.0, 0.1, None), 120e3, 2e4, 10.0)
    flight = propagate_flight(settings, *cartesian_state(start))
    assert flight.status is FlightStatus.SKIP_OUT


def test_short_time_limit_in_the_atmosphere_is_reported() -> None:
    R = EARTH.equatorial_radius
    settings = FlightSettings(EARTH, US76, Capsule(100.0, 0.1, None), 120e3, 5.0, 1.0)
    flight = propagate_flight(settings, [R + 50e3, 0.0, 0.0], [0.0, 2000.0, 0.0])
    assert flight.status is FlightStatus.TIME_LIMIT


def test_time_limit_reached_on_an_orbit_above_the_interface_is_in_orbit() -> None:
    R = EARTH.equatorial_radius
    settings = FlightSettings(EARTH, US76, Capsule(100.0, 0.1, None), 120e3, 600.0, 60.0)
    r = R + 400e3
    flight = propagate_flight(settings, [r, 0.0, 0.0], [0.0, math.sqrt(EARTH.mu / r), 0.0])
    assert flight.status is FlightStatus.IN_ORBIT


# --- the entry interface at a node of the atmosphere table -------------------------------------------------

#: 120 km is a node of the US76 table: the layer boundary stops the step on the interface crossing,
#: where heyoka records the interface's own (non-terminal) event in some steps and not in others.
#: States differing by round-off (k ulp of the speed) land on both sides of that: each must record
#: the crossing once (before the fix, 7 of 20 such states recorded none).
ROUND_OFF_STEPS = range(12)


@pytest.fixture(scope="module")
def descent_from_apogee():
    """A YES2-like capsule orbit, 25 x 250 km, started at its apogee."""
    R = EARTH.equatorial_radius
    perigee, apogee = R + 25e3, R + 250e3
    start = Elements(EARTH.mu, (perigee + apogee) / 2, (apogee - perigee) / (apogee + perigee), 1.1, 2.6, 0.3, math.pi)
    settings = FlightSettings(EARTH, US76, Capsule(52.0, 0.2, None), 120e3, 2e4, 10.0)
    return settings, cartesian_state(start)


@pytest.mark.parametrize("ulps", ROUND_OFF_STEPS)
def test_entry_interface_at_a_table_node_is_recorded_once(descent_from_apogee, ulps) -> None:
    settings, (position, velocity) = descent_from_apogee
    flight = propagate_flight(settings, position, np.asarray(velocity) * (1.0 + ulps * np.finfo(float).eps))
    assert len(flight.events_of("entry_interface")) == 1


def test_entry_interface_is_recorded_at_its_altitude(descent_from_apogee) -> None:
    settings, (position, velocity) = descent_from_apogee
    entry = propagate_flight(settings, position, velocity).events_of("entry_interface")[0]
    assert float(altitude(entry.position, EARTH)) == pytest.approx(120e3, abs=1e-6)  # located to _COINCIDENT


# --- bad inputs -----------------------------------------------------------------------------------------


def test_release_below_the_ground_is_refused() -> None:
    settings = FlightSettings(EARTH, US76, Capsule(100.0, 0.1, None), 120e3, 600.0, 60.0)
    with pytest.raises(CapsuleError, match=r"position = .* m: altitude -1000.0\d* m, at or below the ground"):
        propagate_flight(settings, [EARTH.equatorial_radius - 1e3, 0.0, 0.0], [0.0, 7e3, 0.0])


@pytest.mark.parametrize("kwargs, message", [
    (dict(ballistic_coefficient=-5.0, nose_radius=0.1, parachute=None), r"ballistic_coefficient = -5.0 kg/m\^2"),
    (dict(ballistic_coefficient=50.0, nose_radius=0.0, parachute=None), r"nose_radius = 0.0 m: must be positive"),
])
def test_bad_capsule_names_field_value_and_unit(kwargs: dict, message: str) -> None:
    with pytest.raises(CapsuleError, match=message):
        Capsule(**kwargs)


def test_bad_parachute_altitude_names_field_value_and_unit() -> None:
    with pytest.raises(CapsuleError, match=r"deployment_altitude = -3.0 m: must be positive"):
        Parachute(-3.0, 5.0)


def test_parachute_above_the_interface_is_refused() -> None:
    with pytest.raises(CapsuleError, match=r"parachute deployment_altitude = 130000.0 m: must be below the entry"):
        FlightSettings(EARTH, US76, Capsule(50.0, 0.1, Parachute(130e3, 5.0)), 120e3, 600.0, 60.0)


@pytest.mark.parametrize("field, value, message", [
    ("time_limit", -1.0, r"time_limit = -1.0 s: must be positive"),
    ("sample_interval", math.inf, r"sample_interval = inf s: must be finite"),
    ("entry_interface_altitude", 0.0, r"entry_interface_altitude = 0.0 m: must be positive"),
])
def test_bad_settings_name_field_value_and_unit(field: str, value: float, message: str) -> None:
    values = dict(body=EARTH, atmosphere=US76, capsule=Capsule(50.0, 0.1, None), entry_interface_altitude=120e3,
                  time_limit=600.0, sample_interval=60.0)
    values[field] = value
    with pytest.raises(CapsuleError, match=message):
        FlightSettings(**values)


def test_bad_flattening_names_field_value_and_unit() -> None:
    with pytest.raises(CapsuleError, match=r"flattening = 1.5 \(1\): must be below 1"):
        replace(EARTH, flattening=1.5)
