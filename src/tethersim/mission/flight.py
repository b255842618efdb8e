"""The capsule's flight from release to the ground.

Dynamics, in the Earth-centred inertial frame (``+z`` the rotation axis):

    r_ddot = -mu r / |r|^3 + a_J2 + a_drag
    a_J2   = -(3/2) J2 mu Re^2 / |r|^5 [x (1 - 5 z^2/|r|^2), y (1 - 5 z^2/|r|^2), z (3 - 5 z^2/|r|^2)]
    a_drag = -(1 / (2 beta)) rho(h) |v_rel| v_rel,   v_rel = v - omega_E z_hat x r

with the ballistic coefficient ``beta = m / (C_D A)`` [kg/m^2] and the atmosphere rotating
with the Earth. The altitude ``h = |r| - R(r)`` is the height above the reference ellipsoid
measured along the radius, with ``R = Re sqrt(1 - e^2) / sqrt(1 - e^2 cos^2(latitude))`` the
ellipsoid's radius at the geocentric latitude of ``r`` (``e^2 = f (2 - f)``); it differs from
the geodetic height by less than 1 m below 120 km, and equals ``|r| - Re`` for a sphere.

Integrator: heyoka (the project's Taylor integrator, events located on the Taylor
polynomials). The density is the piecewise exponential of
:mod:`tethersim.mission.atmosphere`: the current layer's base altitude, base density and
inverse scale height are runtime parameters, and the crossing of the layer's lower or upper
altitude is a terminal event after which the next layer's values are set and the
integration goes on from the located state. The Taylor series therefore never straddles a
kink of the density, and one compiled integrator serves every atmosphere, body and
capsule. The parachute is another terminal event (the ballistic coefficient changes), the
ground (``h = 0``) ends the flight. Non-terminal events record the entry-interface
crossing, the local maxima of the drag deceleration and of the Sutton-Graves heating
indicator (zeros of their logarithmic time derivatives), and the perigee and apogee
passages (``r . v = 0``).

Variables are scaled (lengths by ``Re``, speeds by ``sqrt(mu / Re)``) so that heyoka's error
control, relative to ``max(1, |state|)``, acts on quantities of order one.
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tethersim.mission.atmosphere import PiecewiseExponentialAtmosphere
from tethersim.mission.earth import FlightBody
from tethersim.mission.errors import CapsuleError, require_positive, require_vector3
from tethersim.mission.orbit import orbital_elements

__all__ = [
    "Capsule",
    "Flight",
    "FlightEvent",
    "FlightSettings",
    "FlightStatus",
    "Parachute",
    "altitude",
    "drag_acceleration",
    "propagate_flight",
    "relative_velocity",
]


@dataclass(frozen=True)
class Parachute:
    """A parachute opening at ``deployment_altitude`` [m] (descending), after which the
    ballistic coefficient is ``ballistic_coefficient`` [kg/m^2]."""

    deployment_altitude: float
    ballistic_coefficient: float

    def __post_init__(self) -> None:
        require_positive("deployment_altitude", self.deployment_altitude, "m")
        require_positive("parachute ballistic_coefficient", self.ballistic_coefficient, "kg/m^2")


@dataclass(frozen=True)
class Capsule:
    """The released end body as a ballistic vehicle.

    Attributes
    ----------
    ballistic_coefficient : float
        ``beta = m / (C_D A)`` [kg/m^2]; ``math.inf`` means no drag.
    nose_radius : float
        Nose radius ``R_n`` [m] of the Sutton-Graves heating indicator.
    parachute : Parachute or None
    """

    ballistic_coefficient: float
    nose_radius: float
    parachute: Parachute | None

    def __post_init__(self) -> None:
        beta = self.ballistic_coefficient
        if isinstance(beta, bool) or not isinstance(beta, (int, float)) or math.isnan(beta) or beta <= 0.0:
            raise CapsuleError(f"ballistic_coefficient = {beta!r} kg/m^2: must be positive (math.inf for no drag)")
        require_positive("nose_radius", self.nose_radius, "m")
        if self.parachute is not None and not isinstance(self.parachute, Parachute):
            raise CapsuleError(f"parachute = {self.parachute!r}: expected a Parachute or None")


@dataclass(frozen=True)
class FlightSettings:
    """Everything the flight needs besides the initial state.

    Attributes
    ----------
    body : FlightBody
    atmosphere : PiecewiseExponentialAtmosphere
    capsule : Capsule
    entry_interface_altitude : float
        Altitude of the entry interface [m] (120 km is the usual choice for Earth). Its downward crossing is
        recorded; an upward crossing afterwards ends the flight as ``skip_out``.
    time_limit : float
        Longest flight [s].
    sample_interval : float
        Spacing of the output samples [s]; event instants are added to them.
    tolerance : float
        heyoka's Taylor tolerance on the scaled variables [1].
    """

    body: FlightBody
    atmosphere: PiecewiseExponentialAtmosphere
    capsule: Capsule
    entry_interface_altitude: float
    time_limit: float
    sample_interval: float
    tolerance: float = float(np.finfo(float).eps)

    def __post_init__(self) -> None:
        if not isinstance(self.body, FlightBody):
            raise CapsuleError(f"body = {self.body!r}: expected a FlightBody")
        if not isinstance(self.atmosphere, PiecewiseExponentialAtmosphere):
            raise CapsuleError(f"atmosphere = {self.atmosphere!r}: expected a PiecewiseExponentialAtmosphere")
        if not isinstance(self.capsule, Capsule):
            raise CapsuleError(f"capsule = {self.capsule!r}: expected a Capsule")
        require_positive("entry_interface_altitude", self.entry_interface_altitude, "m")
        require_positive("time_limit", self.time_limit, "s")
        require_positive("sample_interval", self.sample_interval, "s")
        if self.sample_interval > self.time_limit:
            raise CapsuleError(f"sample_interval = {self.sample_interval!r} s: must be at most the time limit "
                               f"({self.time_limit!r} s)")
        tol = require_positive("tolerance", self.tolerance, "1")
        if tol >= 1e-3:
            raise CapsuleError(f"tolerance = {tol!r} (1): must be well below 1 (typically 1e-16 to 1e-10)")
        p = self.capsule.parachute
        if p is not None and p.deployment_altitude >= self.entry_interface_altitude:
            raise CapsuleError(f"parachute deployment_altitude = {p.deployment_altitude!r} m: must be below the "
                               f"entry interface ({self.entry_interface_altitude!r} m)")


class FlightStatus(enum.Enum):
    """How a flight ended. The value is a message a person can act on."""

    LANDED = "landed: the altitude reached 0 (located exactly)"
    SKIP_OUT = "skip_out: the capsule climbed back through the entry interface; propagate on from the final state if wanted"
    IN_ORBIT = "in_orbit: time limit reached with the osculating perigee still above the entry interface"
    TIME_LIMIT = "time_limit: time limit reached in the atmosphere before landing"
    NON_FINITE = "non_finite: the state became NaN or infinite"

    @property
    def code(self) -> str:
        """Short machine name, e.g. ``"landed"``."""
        return self.value.split(":", 1)[0]


@dataclass(frozen=True)
class FlightEvent:
    """An event located during the flight.

    Attributes
    ----------
    kind : str
        ``entry_interface``, ``drag_maximum``, ``heating_maximum``, ``perigee``, ``apogee``,
        ``layer`` (a density-layer boundary), ``parachute``, ``landing``, ``skip_out``.
    time : float
        Time since release [s].
    position, velocity : ndarray (3,)
        Inertial state [m, m/s].
    ballistic_coefficient : float
        In force just after the event [kg/m^2].
    """

    kind: str
    time: float
    position: np.ndarray
    velocity: np.ndarray
    ballistic_coefficient: float


@dataclass
class Flight:
    """A propagated flight: samples, events and how it ended.

    Attributes
    ----------
    settings : FlightSettings
    status : FlightStatus
    time : ndarray (n,)
        Time since release [s]: the sample grid plus the event instants.
    position, velocity : ndarray (n, 3)
        Inertial state [m, m/s].
    ballistic_coefficient : ndarray (n,)
        In force at each sample [kg/m^2] (after a switch at that instant).
    events : list of FlightEvent
    n_steps : int
        Taylor steps taken.
    """

    settings: FlightSettings
    status: FlightStatus
    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    ballistic_coefficient: np.ndarray
    events: list[FlightEvent] = field(default_factory=list)
    n_steps: int = 0

    def events_of(self, kind: str) -> list[FlightEvent]:
        """The events of one kind, in time order."""
        return [e for e in self.events if e.kind == kind]

    @property
    def final_time(self) -> float:
        """Time of the last state [s]."""
        return float(self.time[-1])

    @property
    def altitude(self) -> np.ndarray:
        """Altitude of each sample [m]."""
        return altitude(self.position, self.settings.body)

    @property
    def drag_acceleration(self) -> np.ndarray:
        """Magnitude of the drag acceleration of each sample [m/s^2]."""
        return drag_acceleration(self.position, self.velocity, self.ballistic_coefficient, self.settings)


# --- formulas shared by the compiled integrator (heyoka expressions) and numpy ---------------------


def _altitude_expression(ns: Any, x: Any, y: Any, z: Any, radius: Any, e2: Any) -> Any:
    rr2 = x * x + y * y + z * z
    rr = ns.sqrt(rr2)
    ellipsoid = radius * ns.sqrt(1.0 - e2) / ns.sqrt(1.0 - e2 * (x * x + y * y) / rr2)
    return rr - ellipsoid


def _relative_velocity_expression(x: Any, y: Any, vx: Any, vy: Any, vz: Any, omega: Any) -> tuple[Any, Any, Any]:
    return vx + omega * y, vy - omega * x, vz


def _gravity_expression(ns: Any, x: Any, y: Any, z: Any, mu: Any, j2: Any, radius: Any) -> tuple[Any, Any, Any]:
    rr2 = x * x + y * y + z * z
    rr = ns.sqrt(rr2)
    central = -mu / (rr2 * rr)
    zonal = -1.5 * j2 * mu * radius * radius / (rr2 * rr2 * rr)
    zz = 5.0 * z * z / rr2
    return (central * x + zonal * x * (1.0 - zz), central * y + zonal * y * (1.0 - zz),
            central * z + zonal * z * (3.0 - zz))


def altitude(position: np.ndarray, body: FlightBody) -> np.ndarray:
    """Altitude above the reference ellipsoid along the radius [m], for positions [m] of shape (..., 3)."""
    p = np.asarray(position, dtype=float)
    return _altitude_expression(np, p[..., 0], p[..., 1], p[..., 2], body.equatorial_radius, body.eccentricity_squared)


def relative_velocity(position: np.ndarray, velocity: np.ndarray, body: FlightBody) -> np.ndarray:
    """Velocity relative to the co-rotating atmosphere [m/s], shape (..., 3)."""
    p, v = np.asarray(position, dtype=float), np.asarray(velocity, dtype=float)
    return np.stack(_relative_velocity_expression(p[..., 0], p[..., 1], v[..., 0], v[..., 1], v[..., 2],
                                                  body.rotation_rate), axis=-1)


def drag_acceleration(position: np.ndarray, velocity: np.ndarray, ballistic_coefficient: np.ndarray | float,
                      settings: FlightSettings) -> np.ndarray:
    """Magnitude of the drag acceleration ``rho v_rel^2 / (2 beta)`` [m/s^2]."""
    rho = settings.atmosphere.density(altitude(position, settings.body))
    speed = np.linalg.norm(relative_velocity(position, velocity, settings.body), axis=-1)
    return 0.5 * rho * speed**2 / np.asarray(ballistic_coefficient, dtype=float)


# --- the compiled integrator -------------------------------------------------------------------------

# Runtime parameters of the compiled integrator.
_PARS = ("mu", "j2", "radius", "e2", "omega", "inverse_beta", "base_density", "base_altitude",
         "inverse_scale_height", "lower", "upper", "parachute", "interface", "length_unit", "speed_unit")
_P = {name: i for i, name in enumerate(_PARS)}
_TERMINAL = ("ground", "layer_lower", "layer_upper", "parachute", "skip_out")
_NON_TERMINAL = ("entry_interface", "drag_maximum", "heating_maximum", "perigee", "apogee")
#: Stand-ins for absent boundaries (no layer below or above, no parachute) [m]: out of reach,
#: but not huge: heyoka's event detection misses roots of *other* events in a step where an
#: event function is of order 1e30 (found with a 1e30 stand-in: the ground was not detected).
_NO_LOWER = -1e6  # m, below the ground, which ends the flight
_NO_UPPER = 1e9  # m, beyond any bound orbit of interest
#: Two boundaries closer than this are crossed together [m] (events are located to ~1e-9 m).
_COINCIDENT = 1e-6  # m
#: Two records of one crossing are this close in time [s]: _COINCIDENT over a descent rate of
#: at least 1e-3 m/s (a capsule crossing the interface descends at metres to kilometres per second).
_COINCIDENT_TIME = 1e-3  # s


class _Recorder:
    """Non-terminal event callback: keeps the located times and states."""

    def __init__(self) -> None:
        self.hits: list[tuple[float, np.ndarray]] = []

    def __call__(self, ta: Any, time: float, d_sgn: Any) -> None:
        ta.update_d_output(time)
        self.hits.append((float(time), np.array(ta.d_output, dtype=float)))


@functools.cache
def _integrator(tolerance: float) -> tuple[Any, list[_Recorder]]:
    """The compiled flight integrator (one per tolerance and process) and its event recorders."""
    import heyoka as hy

    X = list(hy.make_vars("X", "Y", "Z", "U", "V", "W"))
    par = {name: hy.par[i] for name, i in _P.items()}
    L, V = par["length_unit"], par["speed_unit"]
    x, y, z = (L * c for c in X[:3])
    vx, vy, vz = (V * c for c in X[3:])
    gx, gy, gz = _gravity_expression(hy, x, y, z, par["mu"], par["j2"], par["radius"])
    h = _altitude_expression(hy, x, y, z, par["radius"], par["e2"])
    ux, uy, uz = _relative_velocity_expression(x, y, vx, vy, vz, par["omega"])
    speed = hy.sqrt(ux * ux + uy * uy + uz * uz)
    rho = par["base_density"] * hy.exp(-(h - par["base_altitude"]) * par["inverse_scale_height"])
    k = -0.5 * rho * speed * par["inverse_beta"]
    ax, ay, az = gx + k * ux, gy + k * uy, gz + k * uz
    time_unit = L / V
    rhs = [(X[i], X[i + 3]) for i in range(3)] + [(X[3 + i], a * time_unit / V) for i, a in enumerate((ax, ay, az))]
    # Rates of the event functions (physical units, per second).
    h_dot = sum(hy.diff(h, X[i]) * X[i + 3] for i in range(3)) / time_unit
    omega = par["omega"]
    u_dot = (ax + omega * vy, ay - omega * vx, az)  # d/dt of v - omega z x r
    log_speed_dot = (ux * u_dot[0] + uy * u_dot[1] + uz * u_dot[2]) / (speed * speed)
    log_rho_dot = -h_dot * par["inverse_scale_height"]
    drag_log_rate = log_rho_dot + 2.0 * log_speed_dot
    heating_log_rate = 0.5 * log_rho_dot + 3.0 * log_speed_dot
    radial = x * vx + y * vy + z * vz
    neg, pos = hy.event_direction.negative, hy.event_direction.positive
    terminal = [
        hy.t_event(h, direction=neg),
        hy.t_event(h - par["lower"], direction=neg),
        hy.t_event(h - par["upper"], direction=pos),
        hy.t_event(h - par["parachute"], direction=neg),
        hy.t_event(h - par["interface"], direction=pos),
    ]
    non_terminal = [
        hy.nt_event(h - par["interface"], _Recorder(), direction=neg),
        hy.nt_event(drag_log_rate, _Recorder(), direction=neg),
        hy.nt_event(heating_log_rate, _Recorder(), direction=neg),
        hy.nt_event(radial, _Recorder(), direction=pos),
        hy.nt_event(radial, _Recorder(), direction=neg),
    ]
    ta = hy.taylor_adaptive(rhs, [1.0, 0.0, 0.0, 0.0, 1.0, 0.0], pars=[1.0] * len(_PARS),
                            t_events=terminal, nt_events=non_terminal, tol=tolerance)
    # heyoka keeps copies of the callbacks: use those.
    recorders = [ev.callback for ev in ta.nt_events]
    return ta, recorders


def propagate_flight(settings: FlightSettings, position: ArrayLike, velocity: ArrayLike) -> Flight:
    """Propagate the capsule from its release state to the ground (or another end).

    Parameters
    ----------
    settings : FlightSettings
    position : sequence of 3 floats
        Inertial position at release [m].
    velocity : sequence of 3 floats
        Inertial velocity at release [m/s].

    Returns
    -------
    Flight
        Time is counted from release.

    Raises
    ------
    CapsuleError
        If the state is not finite or starts at or below the ground.
    """
    r0 = require_vector3("position", position, "m")
    v0 = require_vector3("velocity", velocity, "m/s")
    body, atm, capsule = settings.body, settings.atmosphere, settings.capsule
    h0 = float(altitude(r0, body))
    if h0 <= 0.0:
        raise CapsuleError(f"position = {r0.tolist()!r} m: altitude {h0!r} m, at or below the ground")
    ta, recorders = _integrator(settings.tolerance)
    for recorder in recorders:
        recorder.hits.clear()
    L = body.equatorial_radius
    V = math.sqrt(body.mu / L) if body.mu > 0.0 else max(float(np.linalg.norm(v0)), 1.0)
    T = L / V
    beta = capsule.ballistic_coefficient
    chute = capsule.parachute
    chute_open = chute is not None and h0 <= chute.deployment_altitude
    chute_opened_at: float | None = None
    if chute_open:
        assert chute is not None
        beta = chute.ballistic_coefficient  # released below the opening altitude: open at once
        chute_opened_at = 0.0
    layer_index = _layer_for(atm, h0, _altitude_rate(r0, v0))

    def set_layer(index: int) -> None:
        layer = atm.layer(index)
        ta.pars[_P["base_density"]] = layer.base_density
        ta.pars[_P["base_altitude"]] = layer.base_altitude
        ta.pars[_P["inverse_scale_height"]] = layer.inverse_scale_height
        ta.pars[_P["lower"]] = layer.lower if math.isfinite(layer.lower) else _NO_LOWER
        ta.pars[_P["upper"]] = layer.upper if math.isfinite(layer.upper) else _NO_UPPER

    values = dict(mu=body.mu, j2=body.j2, radius=L, e2=body.eccentricity_squared, omega=body.rotation_rate,
                  inverse_beta=1.0 / beta,
                  parachute=chute.deployment_altitude if chute is not None and not chute_open else _NO_LOWER,
                  interface=settings.entry_interface_altitude, length_unit=L, speed_unit=V)
    for name, value in values.items():
        ta.pars[_P[name]] = value
    set_layer(layer_index)
    ta.time = 0.0
    ta.state[:] = np.concatenate([r0 / L, v0 / V])
    ta.reset_cooldowns()

    grid = np.arange(1, int(math.floor(settings.time_limit / settings.sample_interval)) + 1) * settings.sample_interval
    samples: list[tuple[float, np.ndarray, float]] = [(0.0, np.concatenate([r0, v0]), beta)]
    events: list[FlightEvent] = []
    scale = np.array([L, L, L, V, V, V])
    n_steps = 0
    next_grid = 0
    status: FlightStatus | None = None
    hy = _heyoka()
    while status is None:
        start = float(ta.time) * T
        outcome, _, _, steps, c_out, _ = ta.propagate_until(settings.time_limit / T, c_output=True)
        n_steps += int(steps)
        now = float(ta.time) * T
        stop = next_grid
        while stop < grid.size and grid[stop] < now:
            stop += 1
        inside = grid[next_grid:stop]
        inside = inside[inside > start]
        if inside.size and c_out is not None:
            states = np.atleast_2d(c_out(inside / T)) * scale
            samples += [(float(t), state, beta) for t, state in zip(inside, states)]
        next_grid = stop
        state_now = np.array(ta.state, dtype=float) * scale
        if outcome == hy.taylor_outcome.err_nf_state or not np.all(np.isfinite(state_now)):
            status = FlightStatus.NON_FINITE
            break
        r_now, v_now = state_now[:3], state_now[3:]

        def mark(kind: str) -> None:
            events.append(FlightEvent(kind, now, r_now.copy(), v_now.copy(), beta))

        if outcome == hy.taylor_outcome.time_limit:
            samples.append((now, state_now, beta))
            status = _orbit_or_time_limit(state_now, settings)
            break
        code = int(outcome)
        kind = _TERMINAL[-code - 1] if -len(_TERMINAL) <= code < 0 else None
        if kind is None:
            raise CapsuleError(f"the flight integrator stopped with outcome {outcome!r} at t = {now!r} s")
        if kind == "ground":
            samples.append((now, state_now, beta))
            mark("landing")
            status = FlightStatus.LANDED
            break
        # Several boundaries can sit at one altitude (a parachute or the entry interface at a
        # node of the table); heyoka stops at one of them, so every crossing that the stop
        # implies is handled here from the altitude and its rate.
        h_now, h_rate = float(altitude(r_now, body)), _altitude_rate(r_now, v_now)
        if kind == "skip_out" or (h_rate > 0.0 and abs(h_now - settings.entry_interface_altitude) < _COINCIDENT):
            samples.append((now, state_now, beta))
            mark("skip_out")
            status = FlightStatus.SKIP_OUT
            break
        if h_rate < 0.0 and abs(h_now - settings.entry_interface_altitude) < _COINCIDENT:
            # A boundary at the interface (120 km is a node of US76) stopped the step on the
            # crossing: heyoka then records the interface's non-terminal event in some steps
            # and not in others (a root at the end of a truncated step); record it here.
            mark("entry_interface")
        layer_now = _layer_for(atm, h_now, h_rate)
        if layer_now != layer_index:
            layer_index = layer_now
            set_layer(layer_index)
            mark("layer")
        if chute is not None and chute_opened_at is None and h_now <= chute.deployment_altitude + _COINCIDENT:
            beta = chute.ballistic_coefficient
            chute_opened_at = now
            ta.pars[_P["inverse_beta"]] = 1.0 / beta
            ta.pars[_P["parachute"]] = _NO_LOWER
            mark("parachute")
        samples.append((now, state_now, beta))

    marked = [e.time for e in events if e.kind == "entry_interface"]
    for name, recorder in zip(_NON_TERMINAL, recorders):
        for t_event, s in recorder.hits:
            state = s * scale
            t_s = t_event * T
            if name == "entry_interface" and any(abs(t_s - t) <= _COINCIDENT_TIME for t in marked):
                continue  # the same crossing, already recorded at the stop it coincides with
            events.append(FlightEvent(name, t_s, state[:3], state[3:], _beta_at(t_s, chute_opened_at, capsule)))
    events.sort(key=lambda e: e.time)
    for e in events:
        if e.kind not in ("landing", "skip_out", "layer", "parachute"):
            samples.append((e.time, np.concatenate([e.position, e.velocity]), e.ballistic_coefficient))
    samples.sort(key=lambda s: s[0])
    times = np.array([s[0] for s in samples])
    keep = np.concatenate([[True], np.diff(times) > 0.0])
    states = np.array([s[1] for s in samples])[keep]
    return Flight(settings, status, times[keep], states[:, :3], states[:, 3:],
                  np.array([s[2] for s in samples])[keep], events, n_steps)


def _altitude_rate(position: np.ndarray, velocity: np.ndarray) -> float:
    """Radial speed [m/s]: the sign of the altitude rate wherever the sign matters (at a boundary)."""
    return float(position @ velocity) / float(np.linalg.norm(position))


def _layer_for(atmosphere: PiecewiseExponentialAtmosphere, h: float, h_rate: float) -> int:
    """The layer the capsule is in or about to enter: at a node, the one it is moving into."""
    k = atmosphere.layer_index(h)
    nodes = atmosphere.altitudes
    if h_rate < 0.0 and k > 0 and abs(h - nodes[k]) < _COINCIDENT:
        return k - 1
    if h_rate > 0.0 and k + 1 < atmosphere.n_layers and abs(h - nodes[k + 1]) < _COINCIDENT:
        return k + 1
    return k


def _heyoka() -> Any:
    import heyoka as hy

    return hy


def _beta_at(time: float, chute_opened_at: float | None, capsule: Capsule) -> float:
    """Ballistic coefficient in force at ``time`` [s], given when the parachute opened (if it did)."""
    if chute_opened_at is not None and time >= chute_opened_at:
        assert capsule.parachute is not None
        return capsule.parachute.ballistic_coefficient
    return capsule.ballistic_coefficient


def _orbit_or_time_limit(state: np.ndarray, settings: FlightSettings) -> FlightStatus:
    """``in_orbit`` if the osculating perigee is above the entry interface, else ``time_limit``."""
    body = settings.body
    if body.mu <= 0.0:
        return FlightStatus.TIME_LIMIT
    try:
        elements = orbital_elements(state[:3], state[3:], body.mu)
    except CapsuleError:
        return FlightStatus.TIME_LIMIT
    if elements.perigee_radius - body.equatorial_radius > settings.entry_interface_altitude:
        return FlightStatus.IN_ORBIT
    return FlightStatus.TIME_LIMIT
