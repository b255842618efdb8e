"""Values shared by the capsule tests (SI units, written out)."""

from __future__ import annotations

import math

from tethersim.mission import EARTH, OrbitPlane
from tethersim.model.parameters import Parameters

#: A Foton-like spacecraft with a YES2-like end body and tether; Delta = 0 so that the
#: tether's libration is not coupled to the spacecraft's attitude (a clean pendulum).
TETHERED = dict(m1_0=6000.0, m2=20.0, rho=2e-4, Ix=3000.0, Iy=12000.0, Iz=12000.0, Delta=0.0, mu=EARTH.mu)
PARAMS = Parameters(**TETHERED)
ALTITUDE = 330e3  # m, of the system centre of mass
RADIUS = EARTH.equatorial_radius + ALTITUDE  # m
OMEGA = math.sqrt(EARTH.mu / RADIUS**3)  # rad/s
#: A Foton-M3-like orbit plane: 62.9 deg inclination.
PLANE = OrbitPlane(inclination=math.radians(62.9), raan=math.radians(40.0), reference_latitude=math.radians(15.0))


def end_body_distance(params: Parameters, length: float) -> float:
    """r2 = (m1 + m_t/2) l / m [m], the end body's distance from the system centre of mass."""
    m_t = params.rho * length
    return (params.m1_0 - m_t + m_t / 2) * length / params.total_mass


def vertical_state(length: float, phi_dot: float = 0.0, theta: float = 0.0) -> list[float]:
    """Circular-orbit model state with the tether along the local vertical (phi = 0)."""
    return [RADIUS, 0.0, theta, OMEGA, length, 0.0, 0.0, phi_dot, 0.0, 0.0]
