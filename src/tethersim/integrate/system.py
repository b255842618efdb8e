"""The integrated system of one phase: right-hand side, events and scalings.

Both engines build their right-hand side and their events here, from the generated
equations, the law's expression, the deployer's limits and the attitude controller, over a
namespace (``heyoka`` for the compiled Taylor integrator, ``math`` for the scipy fallback,
``numpy`` for outputs). What differs between the engines is only how the same expressions
are evaluated.

Integrated variables: the state, then quadratures. ``W`` is the work of the tension's
generalised forces; with an attitude controller, ``H`` is the angular impulse ``int M_c dt``,
``U`` the impulse used ``int |M_c| dt`` and ``V`` the work of the torque's generalised forces,
``int M_c (theta_dot + phi_dot + alpha_dot) dt`` (on a circular orbit, where the Jacobi integral
is the energy, ``int M_c (phi_dot + alpha_dot) dt``):

- elliptic: ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot, W (, H, U, V)]``
- circular: ``[l, l_dot, phi, phi_dot, alpha, alpha_dot, W (, H, U, V)]``
- dimensionless: ``[lam, lam', phi, phi', alpha, alpha', w (, h, u, v)]`` in ``tau = omega t``,
  with ``lam = l / L``, ``w = W / (m omega^2 L^2)``, ``h = H omega / (m omega^2 L^2)``,
  ``v = V / (m omega^2 L^2)`` and ``L`` the orbit radius.

Runtime parameters, in order (:meth:`PhaseSystem.parameter_vector`): the model parameters
of the form; the fixed block (:data:`FIXED_PARS`); the controller's values and modes; one
value per phase end; the law's values. The *modes* (which limit holds the tension, whether
the torque is saturated, whether the thrusters fire) are parameters too: the driver changes
them at located events, and one compiled integrator serves every value.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tethersim.control.attitude import AttitudeControl, PDAttitudeControl, ThrusterAttitudeControl
from tethersim.control.deployer import momentum_flux
from tethersim.control.tension import LawContext, TensionLaw
from tethersim.model import _generated as gen
from tethersim.model import equations
from tethersim.model.parameters import Parameters

__all__ = ["EventSpec", "Modes", "PhaseSystem", "Scaling"]

#: The fixed block of runtime parameters, after the model parameters.
FIXED_PARS = ("omega_ref", "w_demand", "w_floor", "w_ceiling", "minimum_length", "exit_reference",
              "floor_tension", "floor_rate_coefficient", "maximum_braking", "phase_start")
#: Mode parameters appended to each controller's values.
ATTITUDE_MODE_PARS = {"pd": ("w_linear", "saturated_torque", "torque_sign"), "thrusters": ("firing", "firing_abs")}
#: Events that end a run at the limits of its length (see PhaseSystem.domain_limits).
DOMAIN_LIMITS = ("retracted", "mass_exhausted")
STATE_OFFSET = {"elliptic": 4, "circular": 0, "dimensionless": 0}


@dataclass(frozen=True)
class Scaling:
    """Scales between the integrated variables and SI (all 1 except in the dimensionless form).

    Attributes
    ----------
    time : s per unit of integration time (``1 / omega``)
    length : m per unit of length (``L``)
    tension : N per unit of tension (``m omega^2 L``)
    work : J per unit of work (``m omega^2 L^2``), also N m per unit of torque
    """

    time: float = 1.0
    length: float = 1.0
    tension: float = 1.0
    work: float = 1.0

    @functools.cached_property
    def _factors(self) -> dict[str, float]:
        T, L, F, E = self.time, self.length, self.tension, self.work
        return {"1": 1.0, "rad": 1.0, "m": L, "s": T, "N": F, "m/s": L / T, "N m": E, "N m/rad": E,
                "N m s/rad": E * T, "N m s": E * T, "N s2 m-2": F * T * T / (L * L)}

    def factor(self, unit: str) -> float:
        """SI value of one integration unit of ``unit``."""
        return self._factors[unit]

    def law_values(self, law: TensionLaw) -> tuple[float, ...]:
        """The law's values in integration units (lengths, rates and forces scaled)."""
        return tuple(v / self.factor(u) for v, u in zip(law.values(), law.units))


@dataclass
class Modes:
    """The discrete state of a run, changed only at located events.

    Attributes
    ----------
    tension : {"law", "floor", "ceiling", "clipped"}
        What sets the tension: the law's demand, the deployer's floor or ceiling, or nothing
        (a slack tether clipped to zero).
    w_linear, saturated_torque, torque_sign : float
        PD controller: 1 in the linear range (0 when saturated), the held torque when
        saturated [N m], and the sign of the torque (for ``|M_c|``).
    firing : float
        Thrusters: -1, 0 or +1 times their torque.
    """

    tension: str = "law"
    w_linear: float = 1.0
    saturated_torque: float = 0.0
    torque_sign: float = 1.0
    firing: float = 0.0


@dataclass(frozen=True)
class EventSpec:
    """An event of the system: ``function(ns, t, y, pars)`` crosses zero in ``direction``."""

    name: str
    function: Callable[[Any, Any, Sequence[Any], Sequence[Any]], Any]
    direction: str = "any"  # "any", "increasing", "decreasing"


class PhaseSystem:
    """The ODE of one phase: a formulation, a form, a law class, and what acts beside it.

    Parameters
    ----------
    formulation : {"paper", "corrected", "coupled"}
    form : {"elliptic", "circular", "dimensionless"}
    law_type : type of TensionLaw
        The law's class; its values are runtime parameters.
    ends : tuple of (quantity, direction)
        The phase's end conditions (their values are runtime parameters).
    has_deployer : bool
        Whether the tension is held between the deployer's limits.
    attitude_type : type of AttitudeControl or None
    """

    def __init__(self, formulation: str, form: str, law_type: type[TensionLaw],
                 ends: tuple[tuple[str, str], ...] = (), has_deployer: bool = False,
                 attitude_type: type[AttitudeControl] | None = None) -> None:
        self.formulation = formulation
        self.form = form
        self.law_type = law_type
        self.ends = tuple(ends)
        self.has_deployer = has_deployer
        self.attitude_type = attitude_type
        self.equations = equations(formulation, form)
        self._torque_accelerations = getattr(gen, f"{formulation}_{form}_torque_accelerations")
        self.n_model_pars = {"elliptic": 8, "circular": 8, "dimensionless": 5}[form]
        self.n_base = 10 if form == "elliptic" else 6
        self.n_state = self.n_base + 1 + (3 if attitude_type is not None else 0)
        self.offset = STATE_OFFSET[form]
        k = self.n_model_pars
        self._fixed = {name: k + i for i, name in enumerate(FIXED_PARS)}
        self._attitude_start = k + len(FIXED_PARS)
        n_attitude = 0
        if attitude_type is not None:
            n_attitude = len(attitude_type.parameter_names()) + len(ATTITUDE_MODE_PARS[attitude_type.name])
        self._ends_start = self._attitude_start + n_attitude
        self._law_start = self._ends_start + len(self.ends)

    def signature(self) -> tuple:
        """What the compiled code depends on (besides the formulation and form)."""
        attitude = self.attitude_type.name if self.attitude_type is not None else "none"
        return (self.law_type.__name__, self.ends, self.has_deployer, attitude)

    # -- parameters -----------------------------------------------------------------

    def model_parameters(self, params: Parameters, omega: float, length_scale: float) -> tuple[float, ...]:
        """Model parameters of the form, in integration units."""
        if self.form == "elliptic":
            return params.as_tuple()
        if self.form == "circular":
            return params.as_tuple()[:-1] + (omega,)
        m = params.total_mass
        return (params.m2 / m, params.rho * length_scale / m, params.Iz / (m * length_scale**2),
                (params.Ix - params.Iy) / params.Iz, params.Delta / length_scale)

    def parameter_vector(self, params: Parameters, omega: float, omega_ref: float, scaling: Scaling,
                         law: TensionLaw, modes: Modes, minimum_length: float, *, exit_reference: bool = False,
                         deployer: Any = None, attitude: AttitudeControl | None = None,
                         end_values: Sequence[float] = (), phase_start: float = 0.0) -> list[float]:
        """All runtime parameters, in integration units (``end_values`` and ``phase_start`` in SI)."""
        weights = {"law": (1.0, 0.0, 0.0), "floor": (0.0, 1.0, 0.0), "ceiling": (0.0, 0.0, 1.0),
                   "clipped": (0.0, 0.0, 0.0)}[modes.tension]
        if deployer is not None:
            limits = (deployer.floor_tension / scaling.factor("N"),
                      deployer.floor_rate_coefficient / scaling.factor("N s2 m-2"),
                      deployer.maximum_braking / scaling.factor("N"))
        else:
            limits = (0.0, 0.0, 0.0)
        out = [*self.model_parameters(params, omega, scaling.length), omega_ref * scaling.time, *weights,
               minimum_length / scaling.length, 1.0 if exit_reference else 0.0, *limits, phase_start / scaling.time]
        if self.attitude_type is not None:
            assert attitude is not None
            out += [v / scaling.factor(u) for v, u in zip(attitude.values(), attitude.units)]
            if self.attitude_type.name == "pd":
                out += [modes.w_linear, modes.saturated_torque / scaling.factor("N m"), modes.torque_sign]
            else:
                out += [modes.firing, abs(modes.firing)]
        unit = {"length": "m", "duration": "s", "angle": "rad", "length_rate": "m/s", "spacecraft_angle": "rad",
                "time": "s"}
        for (quantity, _), value in zip(self.ends, end_values, strict=True):
            out.append(value / scaling.factor(unit[quantity]))
        out += list(scaling.law_values(law))
        return out

    # -- pieces of the right-hand side --------------------------------------------------

    def _context(self, t: Any, state: Sequence[Any], pars: Sequence[Any]) -> LawContext:
        o = self.offset
        l, l_dot = state[o], state[o + 1]
        if self.form == "dimensionless":
            m_star = gen.dimensionless_reduced_mass(l, pars[0], pars[1])
        else:
            m_star = gen.reduced_mass(l, *pars[:3])
        return LawContext(t=t, l=l, l_dot=l_dot, m_star=m_star, omega=pars[self._fixed["omega_ref"]],
                          phi=state[o + 2], phi_dot=state[o + 3], phase_time=t - pars[self._fixed["phase_start"]])

    def _flux(self, state: Sequence[Any], pars: Sequence[Any]) -> Any:
        """``rho l_dot^2 / 2`` in integration units (exit minus Lagrangian tension)."""
        rho = pars[1] if self.form == "dimensionless" else pars[2]
        return momentum_flux(rho, state[self.offset + 1])

    def _law_output(self, ns: Any, t: Any, state: Sequence[Any], pars: Sequence[Any]) -> tuple[Any, Any]:
        """``(demand, programmed l_ddot or None)``: the Lagrangian tension the law asks for."""
        model_pars = list(pars[: self.n_model_pars])
        value = self.law_type.expression(ns, self._context(t, state, pars), list(pars[self._law_start:]))
        if self.law_type.kind == "length":
            return self.equations.tension_for_length_acceleration(list(state), model_pars, value, ns), value
        exit_weight = pars[self._fixed["exit_reference"]]
        if isinstance(exit_weight, float) and exit_weight == 0.0:
            return value, None  # evaluated on numbers: a Lagrangian law has no flux term to subtract
        return value - exit_weight * self._flux(state, pars), None

    def limits(self, state: Sequence[Any], pars: Sequence[Any]) -> tuple[Any, Any]:
        """The deployer's floor and ceiling as Lagrangian tensions (integration units)."""
        f = self._fixed
        l_dot = state[self.offset + 1]
        flux = self._flux(state, pars)
        floor = pars[f["floor_tension"]] + pars[f["floor_rate_coefficient"]] * l_dot * l_dot - flux
        return floor, floor + pars[f["maximum_braking"]]

    def demand(self, ns: Any, t: Any, y: Sequence[Any], pars: Sequence[Any]) -> Any:
        """The Lagrangian tension the law asks for, before any limit (integration units)."""
        return self._law_output(ns, t, y[: self.n_base], pars)[0]

    def tension(self, ns: Any, t: Any, y: Sequence[Any], pars: Sequence[Any]) -> Any:
        """The Lagrangian tension applied in the current modes (integration units)."""
        return self._tension_and_programme(ns, t, y[: self.n_base], pars)[0]

    def _tension_and_programme(self, ns: Any, t: Any, state: Sequence[Any], pars: Sequence[Any]) -> tuple[Any, Any]:
        f = self._fixed
        demand, programme = self._law_output(ns, t, state, pars)
        tension = pars[f["w_demand"]] * demand
        if self.has_deployer:
            floor, ceiling = self.limits(state, pars)
            tension = tension + pars[f["w_floor"]] * floor + pars[f["w_ceiling"]] * ceiling
        return tension, programme

    def _beta(self, state: Sequence[Any]) -> tuple[Any, Any]:
        o = self.offset
        return state[o + 2] + state[o + 4], state[o + 3] + state[o + 5]

    def torque(self, y: Sequence[Any], pars: Sequence[Any]) -> tuple[Any, Any]:
        """``(M_c, |M_c|)`` of the controller in the current modes (integration units; 0 without one)."""
        if self.attitude_type is None:
            return 0.0, 0.0
        beta, beta_dot = self._beta(y)
        a = self._attitude_start
        values = list(pars[a:a + len(self.attitude_type.parameter_names())])
        modes = list(pars[a + len(values):self._ends_start])
        if self.attitude_type is PDAttitudeControl:
            w_linear, saturated, sign = modes
            m = w_linear * PDAttitudeControl.command(beta, beta_dot, values) + saturated
            return m, sign * m
        firing, firing_abs = modes
        return firing * values[0], firing_abs * values[0]

    def right_hand_side(self, ns: Any, t: Any, y: Sequence[Any], pars: Sequence[Any],
                        tension_override: Any = None) -> list[Any]:
        """Derivatives of the integrated variables.

        ``tension_override`` replaces the law's demand (a Python-callable law, evaluated
        outside the namespace); the modes still apply.
        """
        state = list(y[: self.n_base])
        model_pars = list(pars[: self.n_model_pars])
        f = self._fixed
        if tension_override is None:
            tension, programme = self._tension_and_programme(ns, t, state, pars)
        else:
            tension, programme = pars[f["w_demand"]] * tension_override, None
            if self.has_deployer:
                floor, ceiling = self.limits(state, pars)
                tension = tension + pars[f["w_floor"]] * floor + pars[f["w_ceiling"]] * ceiling
        acc = list(self.equations.accelerations(state, model_pars, tension, ns))
        torque, torque_abs = self.torque(y, pars)
        if self.attitude_type is not None:
            acc = [a + b for a, b in zip(acc, self._torque_accelerations(state, model_pars, torque, ns))]
        if programme is not None:
            # The programme's tension gives exactly its l_ddot; use it to avoid round-off drift.
            w = pars[f["w_demand"]]
            acc[-3] = w * programme + (1.0 - w) * acc[-3]
        out: list[Any] = []
        for rate, a in zip(state[1::2], acc):
            out += [rate, a]
        out.append(self.power(state, model_pars, tension, ns))
        if self.attitude_type is not None:
            out += [torque, torque_abs, self.torque_power(state, torque)]
        return out

    def torque_power(self, state: Sequence[Any], torque: Any) -> Any:
        """Power of the control torque's generalised forces (``Q_theta = Q_phi = Q_alpha = M_c``),
        in integration units: ``M_c`` times the body's absolute rate (its rate relative to the
        orbital frame on a circular orbit, where the energy is the Jacobi integral)."""
        o = self.offset
        rate = state[o + 3] + state[o + 5]
        if self.form == "elliptic":
            rate = state[3] + rate
        return torque * rate

    def power(self, state: list[Any], model_pars: list[Any], tension: Any, ns: Any) -> Any:
        """Power of the tension's generalised forces (integration units)."""
        o = self.offset
        l, l_dot, phi, phi_dot, alpha, alpha_dot = state[o:o + 6]
        delta = model_pars[4] if self.form == "dimensionless" else model_pars[6]
        full = [1.0, 0.0, 0.0, 0.0, l, l_dot, phi, phi_dot, alpha, alpha_dot]
        placeholder = [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, delta, 1.0]
        return getattr(gen, f"{self.formulation}_tension_power")(full, placeholder, tension, ns)

    # -- events -------------------------------------------------------------------------

    def events(self) -> list[EventSpec]:
        """The system's events, in a fixed order (the engines report the name).

        Mode switches (their meaning depends on the mode, which the driver knows):
        ``tension_zero`` (the demand crosses zero; no deployer, a law that can change
        sign), ``demand_floor`` and ``demand_ceiling`` (the demand crosses a deployer
        limit), ``torque_upper``/``torque_lower``/``torque_zero`` (PD command crosses
        ``+-maximum_torque`` or 0), ``upper_on``/``lower_on``/``upper_off``/``lower_off``
        (thruster switching function crosses ``+-on_angle``, ``+-off_angle``). Then one
        ``end_<i>`` per phase end, then the domain limits.
        """
        f = self._fixed
        specs: list[EventSpec] = []
        if self.has_deployer:
            def minus_limit(i: int) -> Callable:
                def g(ns: Any, t: Any, y: Sequence[Any], pars: Sequence[Any]) -> Any:
                    return self.demand(ns, t, y, pars) - self.limits(y, pars)[i]
                return g
            specs += [EventSpec("demand_floor", minus_limit(0)), EventSpec("demand_ceiling", minus_limit(1))]
        elif self.law_type.can_change_sign:
            specs.append(EventSpec("tension_zero", lambda ns, t, y, pars: self.demand(ns, t, y, pars)))
        if self.attitude_type is PDAttitudeControl:
            a = self._attitude_start

            def command(y: Sequence[Any], pars: Sequence[Any]) -> Any:
                beta, beta_dot = self._beta(y)
                return PDAttitudeControl.command(beta, beta_dot, list(pars[a:a + 4]))
            specs += [EventSpec("torque_upper", lambda ns, t, y, pars: command(y, pars) - pars[a + 2]),
                      EventSpec("torque_lower", lambda ns, t, y, pars: command(y, pars) + pars[a + 2]),
                      # Signed by the mode's torque_sign and located only when decreasing: the
                      # crossing that flips the sign, never the touch at a restart (a command
                      # that starts at zero, or the crossing just handled).
                      EventSpec("torque_zero", lambda ns, t, y, pars: pars[a + 6] * command(y, pars), "decreasing")]
        elif self.attitude_type is ThrusterAttitudeControl:
            a = self._attitude_start

            def switching(y: Sequence[Any], pars: Sequence[Any]) -> Any:
                beta, beta_dot = self._beta(y)
                return ThrusterAttitudeControl.switching(beta, beta_dot, list(pars[a:a + 5]))
            specs += [EventSpec("upper_on", lambda ns, t, y, pars: switching(y, pars) - pars[a + 1]),
                      EventSpec("lower_on", lambda ns, t, y, pars: switching(y, pars) + pars[a + 1]),
                      EventSpec("upper_off", lambda ns, t, y, pars: switching(y, pars) - pars[a + 2]),
                      EventSpec("lower_off", lambda ns, t, y, pars: switching(y, pars) + pars[a + 2])]
        o = self.offset
        quantity_of = {
            "length": lambda t, y: y[o],
            "duration": lambda t, y: t,
            "angle": lambda t, y: y[o + 2],
            "length_rate": lambda t, y: y[o + 1],
            "spacecraft_angle": lambda t, y: y[o + 2] + y[o + 4],
            "time": lambda t, y: t,  # time since the start of the run
        }
        for i, (quantity, direction) in enumerate(self.ends):
            k = self._ends_start + i
            if quantity == "duration":
                def g(ns: Any, t: Any, y: Sequence[Any], pars: Sequence[Any], k: int = k) -> Any:
                    return t - pars[f["phase_start"]] - pars[k]
                specs.append(EventSpec(f"end_{i}", g, "increasing"))
            else:
                value_of = quantity_of[quantity]

                def g(ns: Any, t: Any, y: Sequence[Any], pars: Sequence[Any], k: int = k, value_of: Callable = value_of) -> Any:
                    return value_of(t, y) - pars[k]
                specs.append(EventSpec(f"end_{i}", g, direction))
        for i, name in enumerate(DOMAIN_LIMITS):
            specs.append(EventSpec(name, lambda ns, t, y, pars, i=i: self.domain_limits(y, pars)[i], "decreasing"))
        return specs

    def domain_limits(self, y: Sequence[Any], pars: Sequence[Any]) -> list[Any]:
        """Quantities whose fall through zero ends the run.

        ``retracted``: ``l - minimum_length`` (reeled in to the minimum length).
        ``mass_exhausted``: the spacecraft mass ``m1 = m1_0 - rho l`` (all of its mass paid
        out as tether, the model's own limit; never for a massless tether).
        """
        l = y[self.offset]
        minimum_length = pars[self._fixed["minimum_length"]]
        if self.form == "dimensionless":
            return [l - minimum_length, 1.0 - pars[0] - pars[1] * l]
        return [l - minimum_length, pars[0] - pars[2] * l]

    # -- conversions ----------------------------------------------------------------

    def initial_vector(self, orbit_state: Sequence[float], tether_state: Sequence[float], scaling: Scaling) -> list[float]:
        """Integrated variables at the start from SI orbit ``(r, r_dot, theta, theta_dot)`` and tether states."""
        l, l_dot, phi, phi_dot, alpha, alpha_dot = tether_state
        quadratures = [0.0] * (self.n_state - self.n_base)
        if self.form == "elliptic":
            return [*orbit_state, l, l_dot, phi, phi_dot, alpha, alpha_dot, *quadratures]
        T, L = scaling.time, scaling.length
        return [l / L, l_dot * T / L, phi, phi_dot * T, alpha, alpha_dot * T, *quadratures]

    def to_si(self, times: np.ndarray, ys: np.ndarray, orbit_radius: float, omega: float,
              scaling: Scaling) -> tuple[np.ndarray, ...]:
        """Times [s], full SI states (n, 10), work [J], angular impulse and impulse used [N m s],
        work of the control torque [J]."""
        ys = np.atleast_2d(ys)
        n = ys.shape[0]
        t_si = np.asarray(times, dtype=float) * scaling.time
        nb = self.n_base
        work = ys[:, nb] * scaling.work
        impulse_scale = scaling.factor("N m s")
        if self.attitude_type is not None:
            angular, used = ys[:, nb + 1] * impulse_scale, ys[:, nb + 2] * impulse_scale
            control_work = ys[:, nb + 3] * scaling.work
        else:
            angular, used, control_work = np.zeros(n), np.zeros(n), np.zeros(n)
        if self.form == "elliptic":
            return t_si, ys[:, :10], work, angular, used, control_work  # a view: the SI state as integrated
        T, L = scaling.time, scaling.length
        full = np.empty((n, 10))
        full[:, 0] = orbit_radius
        full[:, 1] = 0.0
        full[:, 2] = omega * t_si
        full[:, 3] = omega
        full[:, 4] = ys[:, 0] * L
        full[:, 5] = ys[:, 1] * L / T
        full[:, 6] = ys[:, 2]
        full[:, 7] = ys[:, 3] / T
        full[:, 8] = ys[:, 4]
        full[:, 9] = ys[:, 5] / T
        return t_si, full, work, angular, used, control_work
