"""The integrated system of one run segment: right-hand side, events and scalings.

Both engines build their right-hand side here, from the generated equations and the law's
expression, over a namespace (``heyoka`` for the compiled Taylor integrator, ``math`` for
the scipy fallback, ``numpy`` for outputs). What differs between the engines is only how
the same expressions are evaluated.

Integrated variables (``W`` is the work of the tension's generalised forces, integrated
alongside as a quadrature):

- elliptic: ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot, W]``
- circular: ``[l, l_dot, phi, phi_dot, alpha, alpha_dot, W]``
- dimensionless: ``[lam, lam', phi, phi', alpha, alpha', w]`` in ``tau = omega t``, with
  ``lam = l / L``, ``w = W / (m omega^2 L^2)`` and ``L`` the orbit radius (the paper's ``l_bar``).

Runtime parameters: the model parameters of the form, then ``omega_ref`` (the laws'
reference rate), ``tension_on`` (1, or 0 while a slack tension is clipped),
``target_length`` and the law's values. One compiled integrator serves every value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tethersim.control.tension import LawContext, TensionLaw
from tethersim.model import _generated as gen
from tethersim.model import equations
from tethersim.model.parameters import Parameters

__all__ = ["Scaling", "SegmentSystem"]

N_FIXED_PARS = 4  # omega_ref, tension_on, target_length, minimum_length
#: Events that end a run at the limits of its length (see SegmentSystem.domain_limits).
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
    work : J per unit of work (``m omega^2 L^2``)
    """

    time: float = 1.0
    length: float = 1.0
    tension: float = 1.0
    work: float = 1.0

    def law_values(self, law: TensionLaw) -> tuple[float, ...]:
        """The law's values in integration units (lengths, rates and forces scaled)."""
        factor = {"m": self.length, "N": self.tension, "m/s": self.length / self.time, "1": 1.0}
        return tuple(v / factor[u] for v, u in zip(law.values(), law.units))


class SegmentSystem:
    """The ODE of one segment: a formulation, a form and a law class.

    Parameters
    ----------
    formulation : {"paper", "corrected", "coupled"}
    form : {"elliptic", "circular", "dimensionless"}
    law_type : type of TensionLaw
        The law's class; its values are runtime parameters.
    """

    def __init__(self, formulation: str, form: str, law_type: type[TensionLaw]) -> None:
        self.formulation = formulation
        self.form = form
        self.law_type = law_type
        self.equations = equations(formulation, form)
        self.n_model_pars = {"elliptic": 8, "circular": 8, "dimensionless": 5}[form]
        self.n_state = 11 if form == "elliptic" else 7
        self.offset = STATE_OFFSET[form]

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
                         law: TensionLaw, tension_on: bool, target_length: float | None,
                         minimum_length: float) -> list[float]:
        """All runtime parameters, in integration units."""
        target = math.inf if target_length is None else target_length / scaling.length
        return [*self.model_parameters(params, omega, scaling.length), omega_ref * scaling.time,
                1.0 if tension_on else 0.0, target, minimum_length / scaling.length, *scaling.law_values(law)]

    # -- expressions ------------------------------------------------------------------

    def _split(self, y: Sequence[Any], pars: Sequence[Any]) -> tuple[list[Any], list[Any], Any, Any, list[Any]]:
        k = self.n_model_pars
        model_pars = list(pars[:k])
        omega_ref, tension_on = pars[k], pars[k + 1]
        law_values = list(pars[k + N_FIXED_PARS:])
        return list(y[: self.n_state - 1]), model_pars, omega_ref, tension_on, law_values

    def _context(self, ns: Any, t: Any, state: list[Any], model_pars: list[Any], omega_ref: Any) -> LawContext:
        o = self.offset
        l, l_dot = state[o], state[o + 1]
        if self.form == "dimensionless":
            m2_bar, rho_bar = model_pars[0], model_pars[1]
            _, _, F, _ = gen.dimensionless_mass_functions(l, m2_bar, rho_bar)
        else:
            m1_0, m2, rho = model_pars[:3]
            _, _, F, _ = gen.mass_functions(l, m1_0, m2, rho)
        return LawContext(t=t, l=l, l_dot=l_dot, m_star=F / l**2, omega=omega_ref)

    def demand(self, ns: Any, t: Any, y: Sequence[Any], pars: Sequence[Any]) -> Any:
        """The tension the law asks for, before clipping (integration units)."""
        state, model_pars, omega_ref, _, law_values = self._split(y, pars)
        ctx = self._context(ns, t, state, model_pars, omega_ref)
        value = self.law_type.expression(ns, ctx, law_values)
        if self.law_type.kind == "length":
            return self.equations.tension_for_length_acceleration(state, model_pars, value, ns)
        return value

    def right_hand_side(self, ns: Any, t: Any, y: Sequence[Any], pars: Sequence[Any]) -> list[Any]:
        """Derivatives of the integrated variables under the segment's law."""
        state, model_pars, omega_ref, tension_on, law_values = self._split(y, pars)
        ctx = self._context(ns, t, state, model_pars, omega_ref)
        value = self.law_type.expression(ns, ctx, law_values)
        if self.law_type.kind == "length":
            tension = self.equations.tension_for_length_acceleration(state, model_pars, value, ns)
            return self.derivatives(ns, y, pars, tension, length_acceleration=value)
        return self.derivatives(ns, y, pars, tension_on * value)

    def derivatives(self, ns: Any, y: Sequence[Any], pars: Sequence[Any], tension: Any,
                    length_acceleration: Any = None) -> list[Any]:
        """Derivatives of the integrated variables for a given tension.

        ``length_acceleration``, when given, replaces the length equation's ``l_ddot`` (a
        length programme, whose tension was computed to produce exactly that value).
        """
        state, model_pars, *_ = self._split(y, pars)
        acc = list(self.equations.accelerations(state, model_pars, tension, ns))
        if length_acceleration is not None:
            acc[-3] = length_acceleration
        rates = state[1::2]
        out: list[Any] = []
        for rate, a in zip(rates, acc):
            out += [rate, a]
        out.append(self.power(ns, state, model_pars, tension))
        return out

    def power(self, ns: Any, state: list[Any], model_pars: list[Any], tension: Any) -> Any:
        """Power of the tension's generalised forces (integration units)."""
        o = self.offset
        l, l_dot, phi, phi_dot, alpha, alpha_dot = state[o:o + 6]
        delta = model_pars[4] if self.form == "dimensionless" else model_pars[6]
        full = [1.0, 0.0, 0.0, 0.0, l, l_dot, phi, phi_dot, alpha, alpha_dot]
        placeholder = [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, delta, 1.0]
        return getattr(gen, f"{self.formulation}_tension_power")(full, placeholder, tension, ns)

    def event_names(self, has_target: bool) -> tuple[str, ...]:
        """Terminal events of the segment, in order: the law's demand crossing zero (if its
        tension can change sign; a slack while taut, a re-tension while clipped), the
        target length, then the two limits of :meth:`domain_limits`."""
        names: tuple[str, ...] = ("tension_zero",) if self.law_type.can_change_sign else ()
        return names + (("target_length",) if has_target else ()) + DOMAIN_LIMITS

    def domain_limits(self, y: Sequence[Any], pars: Sequence[Any]) -> list[Any]:
        """Quantities whose fall through zero ends the run.

        ``retracted``: ``l - minimum_length`` (reeled in to the minimum length).
        ``mass_exhausted``: the spacecraft mass ``m1 = m1_0 - rho l`` (all of its mass paid
        out as tether, the model's own limit; never for a massless tether).
        """
        l = y[self.offset]
        minimum_length = pars[self.n_model_pars + 3]
        if self.form == "dimensionless":
            m2_bar, rho_bar = pars[0], pars[1]
            return [l - minimum_length, 1.0 - m2_bar - rho_bar * l]
        m1_0, rho = pars[0], pars[2]
        return [l - minimum_length, m1_0 - rho * l]

    def length_index(self) -> int:
        """Index of ``l`` (or ``lam``) in the integrated variables."""
        return self.offset

    # -- conversions ----------------------------------------------------------------

    def initial_vector(self, orbit_state: Sequence[float], tether_state: Sequence[float], scaling: Scaling) -> list[float]:
        """Integrated variables at the start from SI orbit ``(r, r_dot, theta, theta_dot)`` and tether states."""
        l, l_dot, phi, phi_dot, alpha, alpha_dot = tether_state
        if self.form == "elliptic":
            return [*orbit_state, l, l_dot, phi, phi_dot, alpha, alpha_dot, 0.0]
        T, L = scaling.time, scaling.length
        return [l / L, l_dot * T / L, phi, phi_dot * T, alpha, alpha_dot * T, 0.0]

    def to_si(self, times: np.ndarray, ys: np.ndarray, orbit_radius: float, omega: float,
              scaling: Scaling) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Times [s], full SI states (n, 10) and work [J] from integrated samples."""
        ys = np.atleast_2d(ys)
        n = ys.shape[0]
        t_si = np.asarray(times, dtype=float) * scaling.time
        if self.form == "elliptic":
            return t_si, ys[:, :10].copy(), ys[:, 10].copy()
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
        return t_si, full, ys[:, 6] * scaling.work
