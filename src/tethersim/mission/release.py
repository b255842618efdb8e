"""Release of the end body: its inertial state, and the spacecraft's, from a model state.

The model's geometry (``tethersim.model``, the paper's eq. 6, CONVENTIONS.md section 3): the system
centre of mass C moves on ``(r, theta)``; in the orbital frame (``x`` up the local vertical,
``y`` along the motion, rotating at ``theta_dot``) the spacecraft O1 sits at ``+r1 e`` and the
end body O2 at ``-r2 e`` from C, with ``e = (cos phi, sin phi)``,
``r1 = (m2 + m_t/2) l / m``, ``r2 = (m1 + m_t/2) l / m``, ``m_t = rho l`` and
``m1 = m1_0 - m_t``. The positions are those of the generated function
``positions_orbital`` of the model itself; their rates are its exact time derivative
(through ``l``, ``l_dot`` and ``phi``, ``phi_dot``), taken by complex-step differentiation of
the same function, so this module never restates the geometry.

Inertial state in the orbit plane (axes ``X`` along ``theta = 0``, ``Y`` 90 degrees ahead):
with ``e_x = (cos theta, sin theta)``, ``e_y = (-sin theta, cos theta)`` and a point at
``(x, y)`` in the orbital frame,

    R = (r + x) e_x + y e_y
    V = (r_dot + x_dot - theta_dot y) e_x + (theta_dot (r + x) + y_dot) e_y.

Lift to 3D (:class:`OrbitPlane`): ``theta`` is measured in the orbit plane from a reference
direction whose argument of latitude is ``u0``, so the argument of latitude of a direction
at angle ``theta`` is ``u = theta + u0``; with the inclination ``i`` and the right ascension
of the ascending node ``raan``, ``R_eci = R3(-raan) R1(-i) R3(-u0) [X, Y, 0]``. The orbit
normal ``+z`` of the orbital frame is the angular-momentum direction of the orbit.

Momentum: at the instant of release nothing moves, so every body keeps the position and
velocity the model state gives it. What remains attached to the spacecraft, the spacecraft
plus the deployed tether (total mass ``m1_0``), has its centre of mass at
``-(m2 / m1_0) x_end`` from C: its velocity is raised by exactly the momentum the end body
carries away, ``m2 V_end + m1_0 V_remaining = m V_C``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike

from tethersim.mission.errors import CapsuleError, require_finite, require_positive
from tethersim.mission.orbit import Elements, circular_speed, orbital_elements
from tethersim.model import positions_orbital
from tethersim.model._layouts import ELLIPTIC_STATE
from tethersim.model.dimensions import readable
from tethersim.model.parameters import Parameters

__all__ = [
    "POINTS",
    "OrbitPlane",
    "ReleaseState",
    "orbital_frame_states",
    "planar_inertial_states",
    "release_state",
]

#: The points whose states this module gives: spacecraft O1, end body O2, centre of mass C,
#: and ``remaining``, the centre of mass of the spacecraft plus the deployed tether.
POINTS = ("spacecraft", "end", "centre", "remaining")

STATE_NAMES = ELLIPTIC_STATE.names
STATE_UNITS = tuple(readable(unit) for unit in ELLIPTIC_STATE.units)  # "m/s" in messages

#: Time step of the complex-step derivative [s]: the derivative is exact to O(step^2), i.e.
#: to round-off for any step below ~1e-8 s; the imaginary parts never mix with the real ones.
_COMPLEX_STEP = 1e-20  # s


def _checked_state(state: Sequence[float] | np.ndarray, params: Parameters) -> tuple[float, ...]:
    if not isinstance(params, Parameters):
        raise CapsuleError(f"params = {params!r}: expected tethersim.model.parameters.Parameters")
    values = list(state)
    if len(values) != 10:
        raise CapsuleError(f"state has {len(values)} components: expected 10 ({', '.join(STATE_NAMES)})")
    checked = tuple(require_finite(n, v, u) for n, v, u in zip(STATE_NAMES, values, STATE_UNITS))
    require_positive("r", checked[0], "m")
    require_positive("l", checked[4], "m")
    if checked[4] >= params.max_length():
        raise CapsuleError(f"l = {checked[4]!r} m: at or beyond the stored tether length {params.max_length()!r} m")
    return checked


def orbital_frame_states(state: Sequence[float] | np.ndarray, params: Parameters) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Positions [m] and their rates [m/s] relative to C, in orbital-frame components.

    The rate is the time derivative of the orbital-frame components (the velocity seen in
    the rotating orbital frame), from ``l_dot`` and ``phi_dot``.

    Parameters
    ----------
    state : sequence of 10 floats
        ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]`` (SI).
    params : Parameters

    Returns
    -------
    dict
        For each name of :data:`POINTS`, ``(position, rate)``: arrays of 2 floats
        ``(x, y)`` [m] and ``(x_dot, y_dot)`` [m/s].
    """
    s = _checked_state(state, params)
    h = _COMPLEX_STEP
    perturbed: list[complex] = list(s)
    perturbed[4] = complex(s[4], h * s[5])  # l + i h l_dot
    perturbed[6] = complex(s[6], h * s[7])  # phi + i h phi_dot
    values = positions_orbital(perturbed, params, np)
    x_sc, y_sc, x_end, y_end = (complex(v) for v in values)
    spacecraft = np.array([x_sc, y_sc])
    end = np.array([x_end, y_end])
    # The deployed tether is uniform between O2 and O1 (the model's geometry), so the
    # spacecraft (mass m1 = m1_0 - rho l) plus the tether has its centre of mass at the
    # mass-weighted mean of O1 and the tether's midpoint. m_t carries l's imaginary part.
    m_t = params.rho * perturbed[4]
    m1 = params.m1_0 - m_t
    remaining = (m1 * spacecraft + m_t * 0.5 * (spacecraft + end)) / params.m1_0
    out = {}
    for name, point in (("spacecraft", spacecraft), ("end", end), ("remaining", remaining),
                        ("centre", np.zeros(2, dtype=complex))):
        out[name] = (point.real.astype(float), (point.imag / h).astype(float))
    return out


def planar_inertial_states(state: Sequence[float] | np.ndarray, params: Parameters) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Inertial positions [m] and velocities [m/s] in the orbit plane.

    Axes: ``X`` along the direction ``theta = 0``, ``Y`` 90 degrees ahead in the direction
    of motion; origin at the planet's centre.

    Returns
    -------
    dict
        For each name of :data:`POINTS`, ``(position, velocity)``, arrays of 2 floats.
    """
    s = _checked_state(state, params)
    r, r_dot, theta, theta_dot = s[:4]
    e_x = np.array([math.cos(theta), math.sin(theta)])
    e_y = np.array([-math.sin(theta), math.cos(theta)])
    out = {}
    for name, ((x, y), (x_dot, y_dot)) in orbital_frame_states(s, params).items():
        position = (r + x) * e_x + y * e_y
        velocity = (r_dot + x_dot - theta_dot * y) * e_x + (theta_dot * (r + x) + y_dot) * e_y
        out[name] = (position, velocity)
    return out


@dataclass(frozen=True)
class OrbitPlane:
    """Orientation of the model's orbit plane in the Earth-centred inertial frame.

    Attributes
    ----------
    inclination : float
        Inclination of the orbit (angular momentum from ``+z``) [rad], in ``[0, pi]``.
    raan : float
        Right ascension of the ascending node [rad].
    reference_latitude : float
        ``u0``: argument of latitude of the in-plane direction ``theta = 0`` [rad], so that
        a direction at ``theta`` has argument of latitude ``u = theta + u0``.
    """

    inclination: float
    raan: float
    reference_latitude: float

    def __post_init__(self) -> None:
        for name in ("inclination", "raan", "reference_latitude"):
            object.__setattr__(self, name, require_finite(name, getattr(self, name), "rad"))
        if not 0.0 <= self.inclination <= math.pi:
            raise CapsuleError(f"inclination = {self.inclination!r} rad: must be in [0, pi]")

    @classmethod
    def from_epoch(cls, inclination: float, raan: float, latitude_at_epoch: float, theta_at_epoch: float) -> "OrbitPlane":
        """The plane in which the orbital-frame ``x`` axis, at ``theta = theta_at_epoch`` [rad],
        has argument of latitude ``latitude_at_epoch`` [rad] (``u0 = u - theta``)."""
        require_finite("latitude_at_epoch", latitude_at_epoch, "rad")
        require_finite("theta_at_epoch", theta_at_epoch, "rad")
        return cls(inclination, raan, latitude_at_epoch - theta_at_epoch)

    def argument_of_latitude(self, theta: float) -> float:
        """``u = theta + u0`` [rad] of the direction at in-plane angle ``theta`` [rad]."""
        return theta + self.reference_latitude

    def rotation(self) -> np.ndarray:
        """3x2 matrix taking in-plane ``(X, Y)`` components to inertial ``(x, y, z)``."""
        ci, si = math.cos(self.inclination), math.sin(self.inclination)
        cO, sO = math.cos(self.raan), math.sin(self.raan)
        node = np.array([cO, sO, 0.0])              # ascending node, u = 0
        ahead = np.array([-sO * ci, cO * ci, si])   # u = 90 deg, in the direction of motion
        cu, su = math.cos(self.reference_latitude), math.sin(self.reference_latitude)
        return np.column_stack([cu * node + su * ahead, -su * node + cu * ahead])

    def to_inertial(self, planar_position: ArrayLike, planar_velocity: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Inertial position [m] and velocity [m/s] of an in-plane state."""
        m = self.rotation()
        return m @ np.asarray(planar_position, dtype=float), m @ np.asarray(planar_velocity, dtype=float)


@dataclass(frozen=True)
class ReleaseState:
    """Inertial states at the instant of release (Earth-centred inertial frame, SI).

    Attributes
    ----------
    mu : float
        Gravitational parameter [m^3/s^2].
    plane : OrbitPlane
    end_position, end_velocity : ndarray (3,)
        The released end body (capsule) [m, m/s].
    spacecraft_position, spacecraft_velocity : ndarray (3,)
        The spacecraft's centre of mass O1 [m, m/s].
    remaining_position, remaining_velocity : ndarray (3,)
        Centre of mass of the spacecraft plus the deployed tether [m, m/s].
    centre_position, centre_velocity : ndarray (3,)
        The system centre of mass C before release [m, m/s].
    end_mass : float
        ``m2`` [kg].
    remaining_mass : float
        ``m1_0``, spacecraft plus all its tether [kg].
    """

    mu: float
    plane: OrbitPlane
    end_position: np.ndarray
    end_velocity: np.ndarray
    spacecraft_position: np.ndarray
    spacecraft_velocity: np.ndarray
    remaining_position: np.ndarray
    remaining_velocity: np.ndarray
    centre_position: np.ndarray
    centre_velocity: np.ndarray
    end_mass: float
    remaining_mass: float

    @property
    def end_radius(self) -> float:
        """``|R_end|`` [m]."""
        return float(np.linalg.norm(self.end_position))

    @property
    def end_speed(self) -> float:
        """``|V_end|`` [m/s]."""
        return float(np.linalg.norm(self.end_velocity))

    @property
    def local_circular_speed(self) -> float:
        """``sqrt(mu / |R_end|)`` [m/s]."""
        return circular_speed(self.mu, self.end_radius)

    @property
    def velocity_deficit(self) -> float:
        """Release velocity deficit: local circular speed minus the end body's speed [m/s]."""
        return self.local_circular_speed - self.end_speed

    @property
    def end_flight_path_angle(self) -> float:
        """Angle of ``V_end`` above the local horizontal [rad]."""
        r, v = self.end_position, self.end_velocity
        return math.asin(float(r @ v) / (self.end_radius * self.end_speed))

    @property
    def end_elements(self) -> Elements:
        """Osculating two-body elements of the capsule."""
        return orbital_elements(self.end_position, self.end_velocity, self.mu)

    @property
    def remaining_elements(self) -> Elements:
        """Osculating two-body elements of the spacecraft plus its deployed tether."""
        return orbital_elements(self.remaining_position, self.remaining_velocity, self.mu)

    @property
    def spacecraft_elements(self) -> Elements:
        """Osculating two-body elements of the spacecraft's centre of mass O1."""
        return orbital_elements(self.spacecraft_position, self.spacecraft_velocity, self.mu)


def release_state(state: Sequence[float] | np.ndarray, params: Parameters, plane: OrbitPlane) -> ReleaseState:
    """Inertial states of the end body, the spacecraft and the rest at the instant of release.

    Parameters
    ----------
    state : sequence of 10 floats
        Model state ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]``
        [m, m/s, rad, rad/s, m, m/s, rad, rad/s, rad, rad/s] (elliptic form; a circular-orbit
        state has ``r_dot = 0``, ``theta_dot = sqrt(mu / r^3)``).
    params : Parameters
    plane : OrbitPlane
        Orientation of the orbit plane; ``theta`` of the state is measured from the in-plane
        direction whose argument of latitude is ``plane.reference_latitude``.

    Returns
    -------
    ReleaseState

    Examples
    --------
    >>> import math
    >>> from tethersim.model import Parameters
    >>> p = Parameters(m1_0=6000.0, m2=20.0, rho=2e-4, Ix=3000.0, Iy=12000.0, Iz=12000.0,
    ...                Delta=1.0, mu=3.986004418e14)
    >>> r = 6.708e6
    >>> state = [r, 0.0, 0.0, math.sqrt(p.mu / r**3), 3e4, 0.0, 0.0, 0.0, 0.0, 0.0]
    >>> rel = release_state(state, p, OrbitPlane(inclination=1.1, raan=0.3, reference_latitude=0.0))
    >>> round(rel.velocity_deficit, 1)
    51.6
    """
    planar = planar_inertial_states(state, params)
    vectors = {name: plane.to_inertial(*planar[name]) for name in POINTS}
    return ReleaseState(
        mu=params.mu,
        plane=plane,
        end_position=vectors["end"][0], end_velocity=vectors["end"][1],
        spacecraft_position=vectors["spacecraft"][0], spacecraft_velocity=vectors["spacecraft"][1],
        remaining_position=vectors["remaining"][0], remaining_velocity=vectors["remaining"][1],
        centre_position=vectors["centre"][0], centre_velocity=vectors["centre"][1],
        end_mass=params.m2,
        remaining_mass=params.m1_0,
    )
