"""Classical elements: round trip with Cartesian states, constancy under two-body propagation."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tethersim.mission import EARTH, US76, Capsule, CapsuleError, FlightSettings, propagate_flight
from tethersim.mission.orbit import (
    Elements,
    cartesian_state,
    orbital_elements,
    vis_viva_semi_major_axis,
    vis_viva_speed,
)

MU = EARTH.mu
ELEMENTS = {
    "release_orbit": Elements(MU, 6.62e6, 0.013, math.radians(62.9), 0.7, 3.0, 2.0),
    "eccentric_retrograde": Elements(MU, 9.0e6, 0.25, 2.3, 5.5, 0.4, 4.0),
    "near_polar": Elements(MU, 7.1e6, 0.002, math.radians(89.0), 3.1, 1.5, 0.1),
}
ANGLES = ("inclination", "raan", "argument_of_perigee", "true_anomaly")


@pytest.mark.parametrize("case", ELEMENTS)
@pytest.mark.parametrize("name", ["semi_major_axis", "eccentricity", *ANGLES])
def test_elements_survive_the_round_trip_through_cartesian(case: str, name: str) -> None:
    """Round-off: a to 1e-13 relative; e to 1e-13; the angles to 1e-13 rad divided by e for the
    perigee angles (their conditioning is 1/e)."""
    elements = ELEMENTS[case]
    back = orbital_elements(*cartesian_state(elements), MU)
    value, expected = getattr(back, name), getattr(elements, name)
    if name == "semi_major_axis":
        assert_allclose(value, expected, rtol=1e-13)
    else:
        scale = 1.0 / elements.eccentricity if name in ("argument_of_perigee", "true_anomaly") else 1.0
        difference = math.remainder(value - expected, 2 * math.pi) if name in ANGLES else value - expected
        assert abs(difference) < 1e-13 * scale, (name, value, expected)


@pytest.mark.parametrize("case", ELEMENTS)
def test_speed_from_vis_viva_matches_the_cartesian_state(case: str) -> None:
    elements = ELEMENTS[case]
    r, v = cartesian_state(elements)
    assert_allclose(vis_viva_speed(MU, np.linalg.norm(r), elements.semi_major_axis), np.linalg.norm(v), rtol=1e-14)


@pytest.mark.parametrize("case", ELEMENTS)
def test_semi_major_axis_from_vis_viva_matches_the_elements(case: str) -> None:
    elements = ELEMENTS[case]
    r, v = cartesian_state(elements)
    assert_allclose(vis_viva_semi_major_axis(MU, np.linalg.norm(r), np.linalg.norm(v)), elements.semi_major_axis,
                    rtol=1e-13)


def test_perigee_and_apogee_radii_bracket_the_orbit() -> None:
    e = ELEMENTS["eccentric_retrograde"]
    assert_allclose([e.perigee_radius, e.apogee_radius], [9.0e6 * 0.75, 9.0e6 * 1.25], rtol=1e-15)


def test_period_is_kepler_third_law() -> None:
    e = ELEMENTS["release_orbit"]
    assert_allclose(e.period, 2 * math.pi * math.sqrt(e.semi_major_axis**3 / MU), rtol=1e-15)


# --- constancy over 10 orbits without drag and J2 -----------------------------------------------------

#: Above the atmosphere's effect: no drag anyway (beta = inf), perigee 272 km.
CONSTANT_ORBIT = Elements(MU, 7.0e6, 0.05, math.radians(51.6), 1.0, 2.0, 0.5)


@pytest.fixture(scope="module")
def two_body_flight():
    body = replace(EARTH, j2=0.0)
    period = CONSTANT_ORBIT.period
    settings = FlightSettings(body, US76, Capsule(math.inf, 0.1, None), 120e3, 10 * period, period / 16)
    flight = propagate_flight(settings, *cartesian_state(CONSTANT_ORBIT))
    return flight, [orbital_elements(r, v, MU) for r, v in zip(flight.position, flight.velocity)]


@pytest.mark.parametrize("name", ["semi_major_axis", "eccentricity", "inclination", "raan", "argument_of_perigee"])
def test_elements_are_constant_to_1e10_over_10_orbits(two_body_flight, name: str) -> None:
    """The issue's 1e-10 (a relative, the others absolute [1] or [rad])."""
    _, elements = two_body_flight
    values = np.array([getattr(e, name) for e in elements])
    expected = getattr(CONSTANT_ORBIT, name)
    deviation = np.abs(values - expected) / (expected if name == "semi_major_axis" else 1.0)
    assert deviation.max() < 1e-10, deviation.max()


def test_mean_anomaly_advances_at_the_mean_motion_over_10_orbits(two_body_flight) -> None:
    """The phase along the orbit, M - M0 - n t, stays below the issue's 1e-10 rad too."""
    flight, elements = two_body_flight
    mean = np.array([e.mean_anomaly for e in elements])
    drift = np.remainder(mean - CONSTANT_ORBIT.mean_anomaly - CONSTANT_ORBIT.mean_motion * flight.time + math.pi,
                         2 * math.pi) - math.pi
    assert np.abs(drift).max() < 1e-10, np.abs(drift).max()


def test_two_body_flight_ends_in_orbit(two_body_flight) -> None:
    flight, _ = two_body_flight
    assert flight.status.code == "in_orbit"


# --- bad inputs --------------------------------------------------------------------------------------


def test_unbound_state_is_refused_with_its_energy() -> None:
    r = [7e6, 0.0, 0.0]
    v = [0.0, 1.5 * math.sqrt(2 * MU / 7e6), 0.0]
    with pytest.raises(CapsuleError, match=r"velocity = .* m/s: specific energy .* J/kg >= 0"):
        orbital_elements(r, v, MU)


def test_eccentricity_of_one_is_refused() -> None:
    with pytest.raises(CapsuleError, match=r"eccentricity = 1.0 \(1\): a bound orbit needs 0 <= e < 1"):
        Elements(MU, 7e6, 1.0, 0.1, 0.0, 0.0, 0.0)


def test_non_finite_position_is_refused_by_name() -> None:
    with pytest.raises(CapsuleError, match=r"position = \[7000000.0, nan, 0.0\] m: every component must be finite"):
        orbital_elements([7e6, math.nan, 0.0], [0.0, 7.5e3, 0.0], MU)


def test_negative_mu_is_refused_with_its_unit() -> None:
    with pytest.raises(CapsuleError, match=r"mu = -1.0 m\^3/s\^2: must be positive"):
        orbital_elements([7e6, 0.0, 0.0], [0.0, 7.5e3, 0.0], -1.0)


# --- the apsides -----------------------------------------------------------------------------------


@pytest.mark.parametrize("case", ELEMENTS)
def test_perigee_position_is_at_the_perigee_radius(case: str) -> None:
    """Round-off on 7e6 m: 1e-15 relative."""
    elements = ELEMENTS[case]
    assert_allclose(np.linalg.norm(elements.perigee_position), elements.perigee_radius, rtol=1e-15)


@pytest.mark.parametrize("case", ELEMENTS)
def test_apogee_position_is_at_the_apogee_radius(case: str) -> None:
    elements = ELEMENTS[case]
    assert_allclose(np.linalg.norm(elements.apogee_position), elements.apogee_radius, rtol=1e-15)


@pytest.mark.parametrize("case", ELEMENTS)
def test_perigee_lies_along_the_eccentricity_vector(case: str) -> None:
    """e = ((v^2 - mu/r) r - (r . v) v) / mu of the state at the elements' true anomaly; its
    direction is conditioned by 1/e: 1e-14 / e."""
    elements = ELEMENTS[case]
    r, v = cartesian_state(elements)
    e_vec = ((v @ v - MU / np.linalg.norm(r)) * r - (r @ v) * v) / MU
    direction = elements.perigee_position / elements.perigee_radius
    assert_allclose(direction, e_vec / np.linalg.norm(e_vec), rtol=0, atol=1e-14 / elements.eccentricity)


@pytest.mark.parametrize("case", ELEMENTS)
def test_apogee_is_opposite_the_perigee(case: str) -> None:
    elements = ELEMENTS[case]
    opposite = -elements.perigee_position * elements.apogee_radius / elements.perigee_radius
    assert_allclose(elements.apogee_position, opposite, rtol=0, atol=1e-15 * elements.apogee_radius)
