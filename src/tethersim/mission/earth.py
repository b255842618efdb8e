"""The Earth of the return: its shape, rotation and gravity constants, and its frames.

The Earth-fixed frame is ``R3(theta_G) r_eci`` with the Greenwich sidereal angle
``theta_G(t) = theta_G0 + omega_E t``, ``t`` counted from an epoch at which the angle is
``theta_G0`` (an input: no precession, nutation or polar motion). Longitudes are east of
Greenwich, in ``(-pi, pi]``. Latitudes are given both *geodetic* (normal to the reference
ellipsoid; what a map shows) and *geocentric* (angle of the radius from the equator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike

from tethersim.mission.errors import CapsuleError, require_finite, require_non_negative, require_positive

__all__ = ["EARTH", "FlightBody", "GroundPoint", "earth_fixed", "geodetic_altitude", "geodetic_coordinates",
           "great_circle_distance", "greenwich_angle", "ground_point"]


@dataclass(frozen=True)
class FlightBody:
    """The central body of the flight.

    Attributes
    ----------
    name : str
    mu : float
        Gravitational parameter [m^3/s^2]; ``0`` switches gravity off (for checks against
        gravity-free analytic solutions).
    equatorial_radius : float
        ``Re`` [m].
    flattening : float
        ``f`` of the reference ellipsoid [1], in ``[0, 1)``; ``0`` is a sphere.
    j2 : float
        Second zonal harmonic ``J2`` [1] (``0``: point-mass gravity).
    rotation_rate : float
        Rotation rate of the body and its atmosphere about ``+z`` [rad/s].
    """

    name: str
    mu: float
    equatorial_radius: float
    flattening: float
    j2: float
    rotation_rate: float

    def __post_init__(self) -> None:
        require_non_negative("mu", self.mu, "m^3/s^2")
        require_positive("equatorial_radius", self.equatorial_radius, "m")
        require_non_negative("flattening", self.flattening, "1")
        if self.flattening >= 1.0:
            raise CapsuleError(f"flattening = {self.flattening!r} (1): must be below 1")
        require_finite("j2", self.j2, "1")
        require_finite("rotation_rate", self.rotation_rate, "rad/s")

    @property
    def eccentricity_squared(self) -> float:
        """First eccentricity squared of the ellipsoid, ``f (2 - f)`` [1]."""
        return self.flattening * (2.0 - self.flattening)

    @property
    def mean_radius(self) -> float:
        """Mean radius ``(2 a + b) / 3 = a (1 - f / 3)`` [m] (IUGG R1)."""
        return self.equatorial_radius * (1.0 - self.flattening / 3.0)


#: The Earth: WGS-84 ellipsoid (a = 6378137 m, 1/f = 298.257223563) and rotation rate
#: (7.292115e-5 rad/s); mu = 3.986004418e14 m^3/s^2 and J2 = -sqrt(5) C20 with the normalised
#: C20 = -4.84165143790815e-4 of EGM2008 (tide-free).
EARTH = FlightBody(
    name="earth",
    mu=3.986004418e14,
    equatorial_radius=6378137.0,
    flattening=1.0 / 298.257223563,
    j2=math.sqrt(5.0) * 4.84165143790815e-4,
    rotation_rate=7.292115e-5,
)





def greenwich_angle(angle_at_epoch: float, time_since_epoch: float, rotation_rate: float) -> float:
    """``theta_G0 + omega_E t`` [rad], reduced to ``[0, 2 pi)``."""
    return (angle_at_epoch + rotation_rate * time_since_epoch) % (2.0 * math.pi)


def earth_fixed(position: np.ndarray, angle: float) -> np.ndarray:
    """Earth-fixed components [m] of inertial positions [m] (shape (..., 3)) at Greenwich angle ``angle`` [rad]."""
    p = np.asarray(position, dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1], p[..., 2]], axis=-1)


def geodetic_coordinates(position_fixed: Sequence[float] | np.ndarray, body: FlightBody) -> tuple[float, float, float]:
    """Geodetic latitude [rad], longitude [rad] and ellipsoidal height [m] of an Earth-fixed position [m].

    Fixed-point iteration on the latitude (Bowring's form of the height), converged to
    round-off in a few iterations for any point outside the polar axis.
    """
    x, y, z = (float(c) for c in position_fixed)
    a, e2 = body.equatorial_radius, body.eccentricity_squared
    p = math.hypot(x, y)
    longitude = math.atan2(y, x)
    latitude = math.atan2(z, p * (1.0 - e2))
    for _ in range(20):
        sin_lat = math.sin(latitude)
        n = a / math.sqrt(1.0 - e2 * sin_lat * sin_lat)
        updated = math.atan2(z + e2 * n * sin_lat, p)
        done = abs(updated - latitude) < 1e-15
        latitude = updated
        if done:
            break
    sin_lat, cos_lat = math.sin(latitude), math.cos(latitude)
    n = a / math.sqrt(1.0 - e2 * sin_lat * sin_lat)
    height = p * cos_lat + z * sin_lat - a * a / n
    return latitude, longitude, height


def geodetic_altitude(position: Sequence[float] | np.ndarray, body: FlightBody) -> float:
    """Geodetic altitude [m]: the height above the reference ellipsoid, along its normal, of a
    position [m] from the body's centre.

    Inertial or Earth-fixed alike: a rotation about the polar axis does not change it.
    """
    return geodetic_coordinates(position, body)[2]


def great_circle_distance(a: ArrayLike, b: ArrayLike, radius: float) -> float:
    """Distance [m] along a great circle of a sphere of ``radius`` [m] between the directions of ``a`` and ``b``."""
    u, v = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    angle = math.atan2(float(np.linalg.norm(np.cross(u, v))), float(u @ v))
    return radius * angle


@dataclass(frozen=True)
class GroundPoint:
    """A point under the capsule.

    Attributes
    ----------
    time : float
        Time since the epoch [s].
    geodetic_latitude, geocentric_latitude, longitude : float
        [rad]; longitude east of Greenwich.
    position_fixed : ndarray (3,)
        Earth-fixed position [m].
    """

    time: float
    geodetic_latitude: float
    geocentric_latitude: float
    longitude: float
    position_fixed: np.ndarray


def ground_point(position: ArrayLike, time_since_epoch: float, greenwich_angle_at_epoch: float,
                 body: FlightBody) -> GroundPoint:
    """The point under an inertial ``position`` [m] at ``time_since_epoch`` [s]."""
    fixed = earth_fixed(np.asarray(position, dtype=float), greenwich_angle(greenwich_angle_at_epoch, time_since_epoch,
                                                                           body.rotation_rate))
    lat, lon, _ = geodetic_coordinates(fixed, body)
    geocentric = math.atan2(float(fixed[2]), math.hypot(float(fixed[0]), float(fixed[1])))
    return GroundPoint(float(time_since_epoch), lat, geocentric, lon, fixed)


