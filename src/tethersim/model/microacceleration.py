"""Micro-accelerations sensed by an accelerometer fixed on the spacecraft.

An ideal accelerometer at a point S of the spacecraft measures the specific force, the
acceleration of S minus the gravitational acceleration at S. With ``rho_s`` the position
of S from the spacecraft centre of mass O1 (fixed in the body), and gravity expanded to first
order about O1,

    f_S = F / m1 + eps x rho_s + w x (w x rho_s) - G rho_s

where

- ``F = -P e`` is the non-gravitational force on the spacecraft: the tether pull, towards the
  end body (``e = (cos phi, sin phi)`` points from the end body to the spacecraft), plus an
  optional control force;
- ``w = theta_dot + phi_dot + alpha_dot`` is the body's absolute angular rate about ``+z`` and
  ``eps = theta_ddot + phi_ddot + alpha_ddot`` its derivative;
- ``G = (mu / R^3)(3 u u^T - I)`` is the gravity-gradient tensor at O1, ``R`` the distance of
  O1 from the planet's centre and ``u`` the local vertical at O1 (both exact: O1 sits at
  ``(r + x_spacecraft_orbital, y_spacecraft_orbital)`` from the planet, so ``u`` is tilted from
  the orbital frame's ``x`` by ``atan(y / (r + x))``, about ``r1 sin(phi) / r``).

What is neglected (each the caller's to judge):

- **Variable mass.** The tether force is applied as the Lagrangian tension ``P``. The exit
  tension is ``P + rho l_dot^2 / 2`` (docs/model.md, section 6), and the paid-out tether, accelerated
  from rest to ``l_dot`` inside the deployer, pushes back on the spacecraft with its momentum
  flux ``rho l_dot^2`` along ``+e``; how that reaction reaches the rigid structure (where the
  accelerometer is) depends on the deployer. The error is of order ``rho l_dot^2 / m1``:
  1.25e-6 m/s^2 (1.3e-7 g0) at 5 m/s, 0.3 kg/km and 6000 kg. Set ``l_dot = 0`` segments aside
  when that matters, or add the correction as ``control_force``.
- **Second order in the sensor offset.** Gravity is linearised about O1 (relative error
  ``|rho_s| / R``, about 1e-7 for a metre).
- **The planar model.** Out-of-plane motion, atmospheric drag, solar pressure, structural
  vibration and internal machinery (deployer friction, reaction wheels) are not modelled;
  the model's own accuracy (second-order potential, rigid tether) carries over.
- **Consistency of ``control_force``.** The equations of motion do not contain it; it is only
  added to the sensed force (for example a thruster modelled elsewhere).

All inputs and outputs are plain numpy float64 arrays in SI units.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np

from tethersim.model import _generated as gen
from tethersim.model import equations
from tethersim.model._layouts import ELLIPTIC_ACCELERATIONS, ELLIPTIC_MODEL, ELLIPTIC_STATE
from tethersim.model.parameters import Parameters

__all__ = [
    "MICROACCELERATION_METADATA",
    "STANDARD_GRAVITY",
    "acceleration_terms",
    "sensed_acceleration",
    "sensed_terms",
    "trajectory_accelerations",
]

#: Standard gravity g0 (CGPM 1901, exact) [m/s^2], the unit of ``sensed_acceleration_g0``.
STANDARD_GRAVITY = 9.80665  # m/s^2

#: The namespace :func:`sensed_terms` is evaluated in on arrays.
_NUMPY = SimpleNamespace(sin=np.sin, cos=np.cos, sqrt=np.sqrt, hypot=np.hypot, atan2=np.arctan2)

#: Units and long names of the keys returned by :func:`sensed_acceleration`.
MICROACCELERATION_METADATA: dict[str, tuple[str, str]] = {
    "x_sensor_body": ("m s-2", "sensed specific force along the spacecraft body axis x1"),
    "y_sensor_body": ("m s-2", "sensed specific force along the spacecraft body axis y1"),
    "sensed_acceleration": ("m s-2", "magnitude of the sensed specific force"),
    "sensed_acceleration_g0": ("1", "magnitude of the sensed specific force in units of standard gravity"),
    "x_tension_term_body": ("m s-2", "tether pull over spacecraft mass, along x1"),
    "y_tension_term_body": ("m s-2", "tether pull over spacecraft mass, along y1"),
    "x_control_term_body": ("m s-2", "control force over spacecraft mass, along x1"),
    "y_control_term_body": ("m s-2", "control force over spacecraft mass, along y1"),
    "x_rotation_term_body": ("m s-2", "angular and centripetal acceleration of the sensor point, along x1"),
    "y_rotation_term_body": ("m s-2", "angular and centripetal acceleration of the sensor point, along y1"),
    "x_gravity_gradient_term_body": ("m s-2", "gravity-gradient (tidal) term at the sensor point, along x1"),
    "y_gravity_gradient_term_body": ("m s-2", "gravity-gradient (tidal) term at the sensor point, along y1"),
}


def trajectory_accelerations(state: np.ndarray, params: Parameters, tension: np.ndarray,
                             formulation: str = "coupled", orbit_kind: str = "elliptic",
                             control_torque: np.ndarray | None = None) -> np.ndarray:
    """Second derivatives of the model at each sample of a trajectory.

    Parameters
    ----------
    state : ndarray, shape (n, 10)
        ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]``
        [m, m/s, rad, rad/s, m, m/s, rad, rad/s, rad, rad/s].
    params : Parameters
    tension : ndarray, shape (n,)
        Tension ``P`` [N] acting at each sample.
    formulation : {"paper", "corrected", "coupled"}
    orbit_kind : {"elliptic", "circular"}
        ``"circular"`` uses the circular form at the rate ``sqrt(mu / r^3)`` of each sample's
        ``r`` and sets ``r_ddot = theta_ddot = 0``; use it for runs made on a circular orbit.
    control_torque : ndarray, shape (n,), optional
        Attitude-control torque on the spacecraft about +z [N m] at each sample (None: 0);
        its part of the accelerations comes from the same generated equations.

    Returns
    -------
    ndarray, shape (n, 5)
        ``(r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot)``
        [m/s^2, rad/s^2, m/s^2, rad/s^2, rad/s^2].
    """
    state = _as_state(state)
    n = state.shape[0]
    tension = np.broadcast_to(np.asarray(tension, dtype=float), (n,))
    torque = np.zeros(n) if control_torque is None else np.broadcast_to(np.asarray(control_torque, dtype=float), (n,))
    model = dict(zip(ELLIPTIC_MODEL.names, params.block(ELLIPTIC_MODEL)))
    acc = acceleration_terms(formulation, orbit_kind, list(state.T), model, tension, torque, np)
    return np.column_stack([np.broadcast_to(np.asarray(a, dtype=float), (n,)) for a in acc])


def acceleration_terms(formulation: str, orbit_kind: str, state: Sequence[Any], model: Mapping[str, Any],
                       tension: Any, torque: Any, ns: Any) -> tuple[Any, ...]:
    """``(r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot)`` as expressions in the namespace ``ns``.

    The one definition behind :func:`trajectory_accelerations` (numpy arrays) and its
    compiled form (heyoka expressions, :mod:`tethersim.integrate.outputs`): the generated
    accelerations of the tension plus those of the control torque. ``state`` holds the 10
    components of the elliptic state, ``model`` the parameters of ``ELLIPTIC_MODEL`` by name,
    ``ns`` provides ``sin``, ``cos`` and ``sqrt``; the other arguments are those of
    :func:`trajectory_accelerations`.
    """
    columns = list(state)
    if orbit_kind == "elliptic":
        p = tuple(model[name] for name in ELLIPTIC_MODEL.names)
        acc = equations(formulation, "elliptic").accelerations(columns, p, tension, ns)
        extra = getattr(gen, f"{formulation}_elliptic_torque_accelerations")(columns, p, torque, ns)
    elif orbit_kind == "circular":
        eq = equations(formulation, "circular")
        column = dict(zip(ELLIPTIC_STATE.names, columns))
        circular_state = [column[name] for name in eq.layout("state")]
        circular_params = tuple(ns.sqrt(model["mu"] / column["r"] ** 3) if name == "omega" else model[name]
                                for name in eq.layout("parameters").names)
        # The orbit's accelerations are zero on a circular orbit; the others by name.
        circular = dict(zip(eq.layout("outputs").names, eq.accelerations(circular_state, circular_params, tension, ns)))
        torque_part = dict(zip(eq.layout("outputs").names, getattr(gen, f"{formulation}_circular_torque_accelerations")(
            circular_state, circular_params, torque, ns)))
        acc = tuple(circular.get(name, 0.0) for name in ELLIPTIC_ACCELERATIONS)
        extra = tuple(torque_part.get(name, 0.0) for name in ELLIPTIC_ACCELERATIONS)
    else:
        raise ValueError(f"orbit_kind = {orbit_kind!r}: expected 'elliptic' or 'circular'")
    return tuple(a + b for a, b in zip(acc, extra, strict=True))


def sensed_acceleration(state: np.ndarray, accelerations: np.ndarray, params: Parameters,
                        tension: np.ndarray, point_body: tuple[float, float],
                        control_force: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Specific force sensed by an accelerometer fixed on the spacecraft, with its terms.

    ``f = (-P e + F_control) / m1 + eps x rho_s + w x (w x rho_s) - G rho_s``, all resolved
    on the body axes; see the module docstring for the terms and what is neglected.

    Parameters
    ----------
    state : ndarray, shape (n, 10)
        ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]``
        [m, m/s, rad, rad/s, m, m/s, rad, rad/s, rad, rad/s].
    accelerations : ndarray, shape (n, 5)
        ``(r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot)`` at the same samples
        [m/s^2, rad/s^2, m/s^2, rad/s^2, rad/s^2], for example from
        :func:`trajectory_accelerations`. Only ``theta_ddot + phi_ddot + alpha_ddot`` is used.
    params : Parameters
        The spacecraft mass is ``m1 = m1_0 - rho l``.
    tension : ndarray, shape (n,) or float
        Lagrangian tension ``P`` [N], positive in traction.
    point_body : (float, float)
        Sensor position ``(x1, y1)`` from the spacecraft centre of mass O1 along the body axes
        ``e_x1 = (cos(phi + alpha), sin(phi + alpha))`` and ``e_y1 = z x e_x1`` [m].
    control_force : ndarray, shape (n, 2), optional
        Further non-gravitational force on the spacecraft along ``(x1, y1)`` [N]. It is not in
        the equations of motion; it is only added to the sensed force. Default none.

    Returns
    -------
    dict of str to ndarray, each shape (n,)
        ``x_sensor_body``, ``y_sensor_body``
            Sensed specific force along x1 and y1 [m/s^2].
        ``sensed_acceleration``
            Its magnitude [m/s^2].
        ``sensed_acceleration_g0``
            Its magnitude over standard gravity ``g0 = 9.80665 m/s^2`` [1].
        ``x_tension_term_body``, ``y_tension_term_body``
            ``-P e / m1`` [m/s^2].
        ``x_control_term_body``, ``y_control_term_body``
            ``F_control / m1`` (zero without a control force) [m/s^2].
        ``x_rotation_term_body``, ``y_rotation_term_body``
            ``eps x rho_s + w x (w x rho_s)`` [m/s^2].
        ``x_gravity_gradient_term_body``, ``y_gravity_gradient_term_body``
            ``-G rho_s`` [m/s^2].

        Units and long names are in :data:`MICROACCELERATION_METADATA`.

    Examples
    --------
    At the centre of mass of a spacecraft whose tether hangs still along the local vertical,
    only the tether pull is felt, straight down the body axis:

    >>> import numpy as np
    >>> from tethersim.model import Parameters
    >>> p = Parameters(m1_0=6000.0, m2=20.0, rho=2e-4, Ix=3000.0, Iy=12000.0, Iz=12000.0,
    ...                Delta=1.0, mu=3.986004418e14)
    >>> r = 6.708e6
    >>> state = np.array([[r, 0.0, 0.0, (p.mu / r**3) ** 0.5, 1e4, 0.0, 0.0, 0.0, 0.0, 0.0]])
    >>> out = sensed_acceleration(state, np.zeros((1, 5)), p, 1.2, (0.0, 0.0))
    >>> float(out["x_sensor_body"][0]) == -1.2 / (6000.0 - 2e-4 * 1e4)
    True
    """
    state = _as_state(state)
    n = state.shape[0]
    accelerations = np.asarray(accelerations, dtype=float)
    if accelerations.shape != (n, len(ELLIPTIC_ACCELERATIONS)):
        raise ValueError(f"accelerations has shape {accelerations.shape}: expected ({n}, {len(ELLIPTIC_ACCELERATIONS)}) "
                         f"({', '.join(ELLIPTIC_ACCELERATIONS.names)})")
    tension = np.broadcast_to(np.asarray(tension, dtype=float), (n,))
    x1, y1 = (float(c) for c in point_body)
    theta_ddot, phi_ddot, alpha_ddot = (accelerations[:, ELLIPTIC_ACCELERATIONS.index(name)] for name in
                                        ("theta_ddot", "phi_ddot", "alpha_ddot"))
    if control_force is None:
        x_force, y_force = np.zeros(n), np.zeros(n)
    else:
        force = np.broadcast_to(np.asarray(control_force, dtype=float), (n, 2))
        x_force, y_force = force[:, 0], force[:, 1]
    model = dict(zip(ELLIPTIC_MODEL.names, params.block(ELLIPTIC_MODEL)))
    out = sensed_terms(list(state.T), (theta_ddot, phi_ddot, alpha_ddot), model, tension, (x1, y1),
                       (x_force, y_force), _NUMPY)
    return {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in out.items()}


def sensed_terms(state: Sequence[Any], angular_accelerations: tuple[Any, Any, Any], model: Mapping[str, Any],
                 tension: Any, point_body: tuple[Any, Any], control_force: tuple[Any, Any], ns: Any) -> dict[str, Any]:
    """The outputs of :func:`sensed_acceleration` as expressions in the namespace ``ns``.

    The one definition behind :func:`sensed_acceleration` (numpy arrays) and its compiled
    form (heyoka expressions, :mod:`tethersim.integrate.outputs`). ``state`` holds the 10
    components of the elliptic state, ``angular_accelerations`` is ``(theta_ddot, phi_ddot,
    alpha_ddot)``, ``model`` the parameters of ``ELLIPTIC_MODEL`` by name, ``point_body`` the
    sensor's ``(x1, y1)`` [m] and ``control_force`` the force along ``(x1, y1)`` [N];
    ``ns`` provides ``sin``, ``cos``, ``sqrt``, ``hypot`` and ``atan2``.
    """
    column = dict(zip(ELLIPTIC_STATE.names, state))
    r, theta_dot, l, phi, phi_dot, alpha, alpha_dot = (column[name] for name in
                                                       ("r", "theta_dot", "l", "phi", "phi_dot", "alpha", "alpha_dot"))
    theta_ddot, phi_ddot, alpha_ddot = angular_accelerations
    x1, y1 = point_body
    mu = model["mu"]
    m1 = model["m1_0"] - model["rho"] * l
    beta = phi + alpha

    # Tether pull -P e; e is at angle -alpha from the body axis x1.
    x_tension = -tension * ns.cos(alpha) / m1
    y_tension = tension * ns.sin(alpha) / m1

    x_control = control_force[0] / m1
    y_control = control_force[1] / m1

    # Rigid-body kinematics about +z: eps x rho = eps (-y1, x1), w x (w x rho) = -w^2 (x1, y1).
    w = theta_dot + phi_dot + alpha_dot
    eps = theta_ddot + phi_ddot + alpha_ddot
    x_rotation = -eps * y1 - w**2 * x1
    y_rotation = eps * x1 - w**2 * y1

    # Gravity gradient at O1: -G rho = (mu / R^3)(rho - 3 u (u . rho)), u the local vertical at O1.
    x_sc, y_sc, _, _ = gen.positions_orbital(list(state), tuple(model[name] for name in ELLIPTIC_MODEL.names), ns)
    x_planet_to_sc = r + x_sc
    y_planet_to_sc = y_sc
    distance = ns.hypot(x_planet_to_sc, y_planet_to_sc)
    vertical_angle_body = ns.atan2(y_planet_to_sc, x_planet_to_sc) - beta
    ux, uy = ns.cos(vertical_angle_body), ns.sin(vertical_angle_body)
    along_vertical = ux * x1 + uy * y1
    gradient = mu / distance**3
    x_gradient = gradient * (x1 - 3 * ux * along_vertical)
    y_gradient = gradient * (y1 - 3 * uy * along_vertical)

    x_total = x_tension + x_control + x_rotation + x_gradient
    y_total = y_tension + y_control + y_rotation + y_gradient
    magnitude = ns.hypot(x_total, y_total)
    return {
        "x_sensor_body": x_total,
        "y_sensor_body": y_total,
        "sensed_acceleration": magnitude,
        "sensed_acceleration_g0": magnitude / STANDARD_GRAVITY,
        "x_tension_term_body": x_tension,
        "y_tension_term_body": y_tension,
        "x_control_term_body": x_control,
        "y_control_term_body": y_control,
        "x_rotation_term_body": x_rotation,
        "y_rotation_term_body": y_rotation,
        "x_gravity_gradient_term_body": x_gradient,
        "y_gravity_gradient_term_body": y_gradient,
    }


def _as_state(state: np.ndarray) -> np.ndarray:
    state = np.atleast_2d(np.asarray(state, dtype=float))
    if state.ndim != 2 or state.shape[1] != len(ELLIPTIC_STATE):
        raise ValueError(f"state has shape {state.shape}: expected (n, {len(ELLIPTIC_STATE)}) "
                         f"({', '.join(ELLIPTIC_STATE.names)})")
    return state
