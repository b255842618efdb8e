"""Two-body orbits: classical elements from a Cartesian state and back, vis-viva.

Plain floats and numpy arrays in SI units; angles in radians. Only bound (elliptic) orbits
are handled: a released capsule is always bound, and an unbound state is an error here.

Conventions
-----------
The inertial frame is the one the state is given in (for the capsule, the Earth-centred
inertial frame of :mod:`tethersim.mission.release`). ``inclination`` is the angle from its
``+z`` axis to the angular momentum; ``raan`` the angle from ``+x`` to the ascending node,
measured about ``+z``; ``argument_of_perigee`` and ``true_anomaly`` are measured in the
orbit plane in the direction of motion.

Degenerate orbits: for an equatorial orbit (``sin i`` below :data:`DEGENERATE`) the node is
undefined; ``raan`` is then 0 and the angles in the plane are measured from ``+x``. For a
circular orbit (``e`` below :data:`DEGENERATE`) the perigee is undefined;
``argument_of_perigee`` is then 0 and ``true_anomaly`` is the argument of latitude. Near
these limits the split between the angles is ill-conditioned (their sum is not).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from tethersim.mission.errors import CapsuleError, require_finite, require_positive, require_vector3

__all__ = [
    "DEGENERATE",
    "Elements",
    "cartesian_state",
    "circular_speed",
    "orbital_elements",
    "vis_viva_semi_major_axis",
    "vis_viva_speed",
]

#: Below this value of e or sin(i) an angle is taken as undefined (see the module notes) [1].
DEGENERATE = 1e-13


@dataclass(frozen=True)
class Elements:
    """Classical elements of a bound two-body orbit.

    Attributes
    ----------
    mu : float
        Gravitational parameter of the central body [m^3/s^2].
    semi_major_axis : float
        [m].
    eccentricity : float
        [1], ``0 <= e < 1``.
    inclination : float
        [rad], in ``[0, pi]``.
    raan : float
        Right ascension of the ascending node [rad], in ``[0, 2 pi)``.
    argument_of_perigee : float
        [rad], in ``[0, 2 pi)``.
    true_anomaly : float
        [rad], in ``[0, 2 pi)``.
    """

    mu: float
    semi_major_axis: float
    eccentricity: float
    inclination: float
    raan: float
    argument_of_perigee: float
    true_anomaly: float

    def __post_init__(self) -> None:
        require_positive("mu", self.mu, "m^3/s^2")
        require_positive("semi_major_axis", self.semi_major_axis, "m")
        require_finite("eccentricity", self.eccentricity, "1")
        if not 0.0 <= self.eccentricity < 1.0:
            raise CapsuleError(f"eccentricity = {self.eccentricity!r} (1): a bound orbit needs 0 <= e < 1")
        require_finite("inclination", self.inclination, "rad")
        if not 0.0 <= self.inclination <= math.pi:
            raise CapsuleError(f"inclination = {self.inclination!r} rad: must be in [0, pi]")
        for name in ("raan", "argument_of_perigee", "true_anomaly"):
            require_finite(name, getattr(self, name), "rad")

    @property
    def perigee_radius(self) -> float:
        """``a (1 - e)`` [m]."""
        return self.semi_major_axis * (1.0 - self.eccentricity)

    @property
    def apogee_radius(self) -> float:
        """``a (1 + e)`` [m]."""
        return self.semi_major_axis * (1.0 + self.eccentricity)

    @property
    def semi_latus_rectum(self) -> float:
        """``p = a (1 - e^2)`` [m]."""
        return self.semi_major_axis * (1.0 - self.eccentricity**2)

    @property
    def mean_motion(self) -> float:
        """``n = sqrt(mu / a^3)`` [rad/s]."""
        return math.sqrt(self.mu / self.semi_major_axis**3)

    @property
    def period(self) -> float:
        """``2 pi / n`` [s]."""
        return 2.0 * math.pi / self.mean_motion

    @property
    def argument_of_latitude(self) -> float:
        """``argument_of_perigee + true_anomaly`` modulo 2 pi [rad]."""
        return (self.argument_of_perigee + self.true_anomaly) % (2.0 * math.pi)

    @property
    def eccentric_anomaly(self) -> float:
        """``E`` [rad], in ``[0, 2 pi)``."""
        e, nu = self.eccentricity, self.true_anomaly
        return math.atan2(math.sqrt(1.0 - e * e) * math.sin(nu), e + math.cos(nu)) % (2.0 * math.pi)

    @property
    def mean_anomaly(self) -> float:
        """``M = E - e sin E`` [rad], in ``[0, 2 pi)``."""
        E = self.eccentric_anomaly
        return (E - self.eccentricity * math.sin(E)) % (2.0 * math.pi)

    @property
    def perigee_position(self) -> np.ndarray:
        """Position of the perigee [m], shape (3,), in the frame of the elements (at ``a (1 - e)``
        along the eccentricity vector; for a circular orbit, where ``argument_of_perigee`` is 0,
        at the ascending node)."""
        return cartesian_state(replace(self, true_anomaly=0.0))[0]

    @property
    def apogee_position(self) -> np.ndarray:
        """Position of the apogee [m], shape (3,): at ``a (1 + e)``, opposite the perigee."""
        return cartesian_state(replace(self, true_anomaly=math.pi))[0]


def vis_viva_speed(mu: float, radius: float, semi_major_axis: float) -> float:
    """Speed on an orbit of semi-major axis ``a`` at ``radius``: ``sqrt(mu (2/r - 1/a))`` [m/s]."""
    require_positive("mu", mu, "m^3/s^2")
    require_positive("radius", radius, "m")
    require_positive("semi_major_axis", semi_major_axis, "m")
    value = mu * (2.0 / radius - 1.0 / semi_major_axis)
    if value < 0.0:
        raise CapsuleError(f"radius = {radius!r} m: beyond the apogee reach 2a = {2 * semi_major_axis!r} m")
    return math.sqrt(value)


def vis_viva_semi_major_axis(mu: float, radius: float, speed: float) -> float:
    """Semi-major axis from vis-viva, ``1 / (2/r - v^2/mu)`` [m]; the orbit must be bound."""
    require_positive("mu", mu, "m^3/s^2")
    require_positive("radius", radius, "m")
    require_finite("speed", speed, "m/s")
    inverse = 2.0 / radius - speed * speed / mu
    if inverse <= 0.0:
        raise CapsuleError(f"speed = {speed!r} m/s at radius {radius!r} m: at or above the escape speed "
                           f"{math.sqrt(2 * mu / radius)!r} m/s (the orbit is not bound)")
    return 1.0 / inverse


def circular_speed(mu: float, radius: float) -> float:
    """``sqrt(mu / r)`` [m/s]."""
    require_positive("mu", mu, "m^3/s^2")
    require_positive("radius", radius, "m")
    return math.sqrt(mu / radius)


def orbital_elements(position: ArrayLike, velocity: ArrayLike, mu: float) -> Elements:
    """Classical elements of the osculating orbit of a Cartesian state.

    Parameters
    ----------
    position : sequence of 3 floats
        Position from the centre of the central body [m].
    velocity : sequence of 3 floats
        Inertial velocity [m/s].
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    Elements

    Raises
    ------
    CapsuleError
        If the inputs are not finite, the position is zero, the motion is rectilinear
        (no angular momentum) or the orbit is not bound.
    """
    require_positive("mu", mu, "m^3/s^2")
    r_vec = require_vector3("position", position, "m")
    v_vec = require_vector3("velocity", velocity, "m/s")
    r = float(np.linalg.norm(r_vec))
    if r == 0.0:
        raise CapsuleError("position = [0, 0, 0] m: the state is at the centre of the body")
    v2 = float(v_vec @ v_vec)
    h_vec = np.cross(r_vec, v_vec)
    h = float(np.linalg.norm(h_vec))
    if h <= DEGENERATE * r * math.sqrt(v2 + mu / r):
        raise CapsuleError(f"velocity = {v_vec.tolist()!r} m/s: no angular momentum (rectilinear motion)")
    energy = 0.5 * v2 - mu / r
    if energy >= 0.0:
        raise CapsuleError(f"velocity = {v_vec.tolist()!r} m/s: specific energy {energy!r} J/kg >= 0, the orbit is not bound")
    a = -mu / (2.0 * energy)
    e_vec = ((v2 - mu / r) * r_vec - float(r_vec @ v_vec) * v_vec) / mu
    e = float(np.linalg.norm(e_vec))
    w = h_vec / h
    inclination = math.atan2(math.hypot(w[0], w[1]), w[2])
    two_pi = 2.0 * math.pi
    # In-plane basis (p, q): p towards the node (or +x for an equatorial orbit), q = w x p.
    if math.hypot(w[0], w[1]) > DEGENERATE:
        raan = math.atan2(w[0], -w[1]) % two_pi
        p = np.array([math.cos(raan), math.sin(raan), 0.0])
    else:
        raan = 0.0
        p = np.array([1.0, 0.0, 0.0]) - w * w[0]
        p /= np.linalg.norm(p)
    q = np.cross(w, p)
    latitude = math.atan2(float(r_vec @ q), float(r_vec @ p)) % two_pi
    if e > DEGENERATE:
        argp = math.atan2(float(e_vec @ q), float(e_vec @ p)) % two_pi
        # The true anomaly from the components of r along the eccentricity vector and
        # perpendicular to it (better conditioned than (latitude - argp) for small e).
        e_hat = e_vec / e
        nu = math.atan2(float(r_vec @ np.cross(w, e_hat)), float(r_vec @ e_hat)) % two_pi
    else:
        argp, nu = 0.0, latitude
    return Elements(mu, a, min(e, math.nextafter(1.0, 0.0)), inclination, raan, argp, nu)


def cartesian_state(elements: Elements) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and velocity [m/s] on the orbit of ``elements`` at its true anomaly."""
    a, e = elements.semi_major_axis, elements.eccentricity
    i, raan, argp, nu = elements.inclination, elements.raan, elements.argument_of_perigee, elements.true_anomaly
    p = a * (1.0 - e * e)
    r = p / (1.0 + e * math.cos(nu))
    speed_factor = math.sqrt(elements.mu / p)
    # Perifocal components, then the rotation R3(-raan) R1(-i) R3(-argp).
    r_pf = np.array([r * math.cos(nu), r * math.sin(nu), 0.0])
    v_pf = np.array([-speed_factor * math.sin(nu), speed_factor * (e + math.cos(nu)), 0.0])
    rotation = _perifocal_to_inertial(i, raan, argp)
    return rotation @ r_pf, rotation @ v_pf


def _perifocal_to_inertial(inclination: float, raan: float, argp: float) -> np.ndarray:
    """Rotation matrix whose columns are the perifocal axes (P, Q, W) in the inertial frame."""
    cO, sO = math.cos(raan), math.sin(raan)
    ci, si = math.cos(inclination), math.sin(inclination)
    cw, sw = math.cos(argp), math.sin(argp)
    return np.array([
        [cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si],
        [sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si],
        [sw * si, cw * si, ci],
    ])
