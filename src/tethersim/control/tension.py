"""Tension laws: how the deployer sets the tether tension.

Two kinds of law exist:

*Tension laws* give the tension ``P`` [N] from time and state (``constant``,
``linear_feedback``, a Python callable). The length then follows from the length equation.

*Length programmes* prescribe ``l(t)`` (``uniform``, ``exponential``); the tension is
whatever the length equation requires for that ``l_ddot``. They reproduce the classical
deployment results.

Every built-in law is written once, as an expression over a namespace ``ns`` (``math``,
``numpy`` or ``heyoka``), so that the compiled engine and the fallback engine share it.
The numeric values of a law are runtime parameters: one compiled integrator serves every
value (see :meth:`TensionLaw.values`).

The base class and its hooks are in :mod:`tethersim.control.base`; each law here is registered
by name with ``@register_law`` (:mod:`tethersim.control.registry`, docs/laws.md).

Sign convention: ``P > 0`` is traction. The tension set by a law is the Lagrangian
tension ``P`` of the length equation (docs/model.md, section 6), not the exit tension at the deployer.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from tethersim.control.base import LawContext, LawError, TensionLaw
from tethersim.control.registry import LAWS, register_law
from tethersim.model.layout import quantity

__all__ = [
    "BoundedRetrieval",
    "CallableTension",
    "ConstantTension",
    "ExponentialDeployment",
    "LAWS",
    "LawContext",
    "LawError",
    "LinearFeedback",
    "TensionLaw",
    "UniformDeployment",
]


@register_law
@dataclass(frozen=True)
class ConstantTension(TensionLaw):
    """``P = tension`` [N]."""

    tension: float = quantity("N")
    name: ClassVar[str] = "constant"
    can_change_sign: ClassVar[bool] = False

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        (tension,) = values
        return tension + 0.0 * ctx.l

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """Half the gravity-gradient tension at 2 km: the tether pays out from 2 km."""
        l0 = 2e3  # m
        return dict(law=cls(tension=1.5 * m_star * omega**2 * l0), l=l0,
                    l_dot=1.0,  # m/s
                    phi=0.05, phi_dot=0.0,  # rad, rad/s
                    duration=0.3 * 2 * math.pi / omega)  # 0.3 orbit [s]


@register_law
@dataclass(frozen=True)
class LinearFeedback(TensionLaw):
    """Kissel-type feedback ``P = m_star omega^2 [a (l - l_c) + b l_dot / omega + c l_c]``.

    Parameters
    ----------
    a, b, c : float
        Dimensionless gains. For a massless tether a fixed-length station at ``l_c`` is
        stable for ``a > 3, b > 0`` with ``c = 3`` (the equilibrium tension).
    l_c : float
        Commanded length [m].
    """

    a: float = quantity("1")
    b: float = quantity("1")
    c: float = quantity("1")
    l_c: float = quantity("m")
    name: ClassVar[str] = "linear_feedback"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.l_c <= 0.0:
            raise LawError(f"linear_feedback.l_c = {self.l_c!r} m: the commanded length must be positive")

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        a, b, c, l_c = values
        w = ctx.omega
        return ctx.m_star * w**2 * (a * (ctx.l - l_c) + b * ctx.l_dot / w + c * l_c)

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """A stable station gain (``a > 3, b > 0``) pulling a tether from 2 km towards 3 km."""
        return dict(law=cls(a=4.0, b=3.0, c=3.0, l_c=3e3),  # l_c [m]
                    l=2e3, l_dot=1.0,  # m, m/s
                    phi=0.05, phi_dot=0.0,  # rad, rad/s
                    duration=0.5 * 2 * math.pi / omega)  # half an orbit [s]


@register_law
@dataclass(frozen=True)
class UniformDeployment(TensionLaw):
    """Length programme ``l_dot = rate`` (constant; negative for retrieval) [m/s].

    The initial length rate of the run must equal ``rate``.
    """

    rate: float = quantity("m s-1")
    name: ClassVar[str] = "uniform"
    kind: ClassVar[str] = "length"

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        return 0.0 * ctx.l

    def initial_rate(self, l0: float, omega: float) -> float:
        """The length rate [m/s] that the programme requires at the start."""
        return self.rate

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """A deployment at 2 m/s from 1 km."""
        return dict(law=cls(rate=2.0),  # m/s
                    l=1e3, l_dot=2.0,  # m, m/s
                    phi=0.0, phi_dot=0.0,  # rad, rad/s
                    duration=0.5 * 2 * math.pi / omega)  # half an orbit [s]


@register_law
@dataclass(frozen=True)
class ExponentialDeployment(TensionLaw):
    """Length programme ``l = l0 exp(c omega t)``: ``l_ddot = (c omega)^2 l``.

    Parameters
    ----------
    c : float
        Dimensionless rate; the massless-tether deployment angle settles at
        ``sin 2 phi = -4 c / 3`` (exists for ``c <= 3/4``). Negative ``c`` retrieves.
    """

    c: float = quantity("1")
    name: ClassVar[str] = "exponential"
    kind: ClassVar[str] = "length"

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        (c,) = values
        return (c * ctx.omega) ** 2 * ctx.l

    def initial_rate(self, l0: float, omega: float) -> float:
        """The length rate [m/s] that the programme requires at the start: ``c omega l0``."""
        return self.c * omega * l0

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """The slow static deployment (``c = 0.15``, 5.8 deg behind the vertical) from 1 km."""
        law, l0 = cls(c=0.15), 1e3  # m
        return dict(law=law, l=l0, l_dot=law.initial_rate(l0, omega),
                    phi=0.0, phi_dot=0.0,  # rad, rad/s
                    duration=0.5 * 2 * math.pi / omega)  # half an orbit [s]


@dataclass(frozen=True, eq=False)
class CallableTension(TensionLaw):
    """A user's Python function ``P = function(t, state)`` [N].

    ``state`` is the integrated state array in SI units (elliptic:
    ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]``; circular:
    ``[l, l_dot, phi, phi_dot, alpha, alpha_dot]``). Such a law runs on the fallback scipy
    engine, one Python call per right-hand-side evaluation: expect it to be 20x or more
    slower than a built-in law. It cannot be written to a scenario file.
    """

    function: Callable[[float, Sequence[float]], float]
    name: ClassVar[str] = "callable"
    compiled: ClassVar[bool] = False

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise LawError(f"callable.function = {self.function!r}: expected a callable")

    def provenance(self) -> dict[str, Any]:
        """The function's qualified name (module and name), ``{"function": ...}``."""
        label = getattr(self.function, "__qualname__", None) or repr(self.function)
        module = getattr(self.function, "__module__", None)
        return {"function": f"{module}.{label}" if module else label}



@register_law
@dataclass(frozen=True)
class BoundedRetrieval(TensionLaw):
    """Length programme for retrieval with a provably bounded in-plane swing.

    The commanded rate is ``l_dot_cmd = l (-c omega + k phi_dot)``: retrieval at the nominal
    dimensionless rate ``c``, slowed while the tether swings forwards (``phi_dot > 0``) and
    sped up while it swings back. The programme returns

    ``l_ddot = l_dot (-c omega + k phi_dot) + k l phi_ddot + g omega (l_dot_cmd - l_dot)``,

    the time derivative of the command plus a tracking term, with the massless-tether angle
    acceleration ``phi_ddot = -2 (l_dot / l) (omega + phi_dot) - 3 omega^2 sin phi cos phi``.
    That expression is exact for a massless tether (``rho = 0``), no exit arm
    (``Delta = 0``) and a circular orbit; otherwise it is an approximation and so is the bound
    below. In the exact case the rate error ``e = l_dot - l_dot_cmd`` obeys
    ``e_dot = -g omega e``: a run started on the command stays on it, one started off it
    converges at the rate ``g omega``.

    **Bound** (massless tether, ``Delta = 0``, circular orbit, run started on the command).
    In ``tau = omega t`` with ``' = d/d tau`` the length is ``l = l0 exp(-c tau + k (phi - phi0))``
    and the angle equation ``phi'' + 2 (l'/l)(1 + phi') + 3 sin phi cos phi = 0`` becomes

    ``phi'' + U'(phi) = -2 phi' (k - c + k phi')``, ``U(phi) = (3/2) sin^2 phi - 2 c phi``,

    so ``E = phi'^2 / 2 + U(phi)`` has ``E' = -2 phi'^2 (k - c + k phi')``: ``E`` cannot
    increase while ``phi' > -(k - c) / k``. ``U`` has its minimum at the quasi-steady
    retrieval angle ``phi_eq = asin(4 c / 3) / 2`` and a barrier at ``pi/2 - phi_eq``. If
    ``E(0)`` is below the barrier and ``E(0) - U(phi_eq) < ((k - c) / k)^2 / 2``, then for all
    time ``phi`` stays in the interval around ``phi_eq`` where ``U(phi) <= E(0)``
    (:meth:`swing_bound`). Proof: as long as ``E <= E(0)``, ``phi`` cannot leave that well and
    ``phi'^2 <= 2 (E(0) - U(phi_eq)) < ((k - c) / k)^2``, so ``phi'`` cannot reach
    ``-(k - c) / k``, which is what ``E' <= 0`` needs. ``E`` decreases whenever the tether
    swings (LaSalle): the swing is damped towards ``phi_eq``.

    The bound says nothing about the tension: the programme asks for whatever tension its
    ``l_ddot`` needs, and a run whose demand falls below zero stops as ``slack``.

    Parameters
    ----------
    c : float
        Nominal dimensionless retrieval rate, ``0 < c < 3/4`` (the quasi-steady angle
        exists only below 3/4) [1].
    k : float
        Gain on the angle rate, ``k > c`` [1].
    g : float
        Gain of the tracking of the commanded rate, ``g >= 0`` [1].

    Notes
    -----
    :meth:`initial_rate` is the command ``l0 (-c omega + k phi_dot0)``. The problem checks the
    initial rate with ``phi_dot0 = 0``, so a run must start with ``l_dot = -c omega l0``; the
    bound is exact when it also starts with ``phi_dot = 0``. A run started with another
    ``phi_dot`` starts off the command and is not covered by the bound.
    """

    c: float = quantity("1")
    k: float = quantity("1")
    g: float = quantity("1")
    name: ClassVar[str] = "bounded_retrieval"
    kind: ClassVar[str] = "length"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 < self.c < 0.75:
            raise LawError(f"bounded_retrieval.c = {self.c!r}: the retrieval rate must lie in (0, 3/4)")
        if not self.k > self.c:
            raise LawError(f"bounded_retrieval.k = {self.k!r}: the angle-rate gain must exceed c = {self.c!r}")
        if self.g < 0.0:
            raise LawError(f"bounded_retrieval.g = {self.g!r}: the tracking gain must not be negative")

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        c, k, g = values
        w = ctx.omega
        nu = -c * w + k * ctx.phi_dot  # commanded l_dot / l [1/s]
        phi_ddot = -2 * ctx.l_dot / ctx.l * (w + ctx.phi_dot) - 3 * w**2 * ns.sin(ctx.phi) * ns.cos(ctx.phi)
        return ctx.l_dot * nu + k * ctx.l * phi_ddot + g * w * (ctx.l * nu - ctx.l_dot)

    def initial_rate(self, l0: float, omega: float, phi_dot: float = 0.0) -> float:
        """The commanded length rate [m/s] at length ``l0`` [m], rate ``omega`` [rad/s] and
        angle rate ``phi_dot`` [rad/s]: ``l0 (-c omega + k phi_dot)``."""
        return l0 * (-self.c * omega + self.k * phi_dot)

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """A retrieval from 5 km at ``c = 0.1``, ``k = 0.5``, started on the command."""
        law, l0 = cls(c=0.1, k=0.5, g=1.0), 5e3  # m
        return dict(law=law, l=l0, l_dot=law.initial_rate(l0, omega),
                    phi=0.05, phi_dot=0.0,  # rad, rad/s
                    duration=0.5 * 2 * math.pi / omega)  # half an orbit [s]

    def equilibrium_angle(self) -> float:
        """Quasi-steady retrieval angle ``asin(4 c / 3) / 2``, the minimum of ``U`` [rad]."""
        return 0.5 * math.asin(4 * self.c / 3)

    def potential(self, phi: Any) -> Any:
        """``U(phi) = (3/2) sin^2 phi - 2 c phi`` [1]; ``phi`` [rad], float or numpy array."""
        return 1.5 * np.sin(phi) ** 2 - 2 * self.c * phi

    def energy(self, phi: Any, phi_dot: Any, omega: float) -> Any:
        """``E = (phi_dot / omega)^2 / 2 + U(phi)`` [1], non-increasing under the bound's assumptions.

        ``phi`` [rad], ``phi_dot`` [rad/s] (floats or numpy arrays), ``omega`` [rad/s].
        """
        return 0.5 * (phi_dot / omega) ** 2 + self.potential(phi)

    def swing_bound(self, phi0: float, phi_dot0: float, omega: float) -> tuple[float, float]:
        """Interval ``[phi_min, phi_max]`` [rad] that contains ``phi`` for all time.

        It is the well of ``U(phi) <= E(0)`` around the equilibrium angle, for a run that
        starts on the command (see the class notes) at angle ``phi0`` [rad] and rate
        ``phi_dot0`` [rad/s]; ``omega`` [rad/s] is the orbital rate. The interval contains
        the exact well of these inputs: floating-point ``U`` is monotone only to round-off,
        so a bisection for ``E(0)`` itself can end a few ulps inside it (it misses ``phi0``
        when ``phi_dot0 = 0``). Each end is therefore the outer end of a bisection bracket
        of the level ``E(0) + delta``, with ``delta`` 16 machine epsilons of the size of the
        terms of ``U`` and ``E``, more than the round-off of either; the checks below are
        made with the same allowance, on the safe side.

        Raises
        ------
        LawError
            If the initial state is outside the well, its energy is above the barrier, or
            the swing could be fast enough to reverse the sign of ``E'``.
        """
        phi_eq = self.equilibrium_angle()
        left, right = -0.5 * math.pi - phi_eq, 0.5 * math.pi - phi_eq  # the barriers of U [rad]
        e0 = float(self.energy(phi0, phi_dot0, omega))
        if not left < phi0 < right:
            raise LawError(f"phi0 = {phi0!r} rad: outside the potential well ({left!r}, {right!r}) rad")
        # Round-off allowance [1]: bounds the error of U (terms up to 3/2 and 2 c |phi|) and of E(0).
        delta = 16 * sys.float_info.epsilon * (1.5 + 2 * self.c * abs(left) + 0.5 * (phi_dot0 / omega) ** 2)
        barrier = min(float(self.potential(left)), float(self.potential(right)))
        if not e0 + 2 * delta < barrier:
            raise LawError(f"E(0) = {e0!r}: at or above the barrier U = {barrier!r}; the swing is not bounded")
        u_eq = float(self.potential(phi_eq))
        limit = 0.5 * ((self.k - self.c) / self.k) ** 2
        if not (e0 + delta) - (u_eq - delta) < limit:
            raise LawError(
                f"E(0) - U(phi_eq) = {e0 - u_eq!r} is not below ((k - c) / k)^2 / 2 = "
                f"{limit!r}: the bound does not apply"
            )
        return self._level(phi_eq, left, e0 + delta), self._level(phi_eq, right, e0 + delta)

    def _level(self, inside: float, outside: float, level: float) -> float:
        """The point between ``inside`` (``U <= level``) and ``outside`` (``U > level``) where
        ``U`` crosses ``level``, as the outer end of a bisection bracket [rad]."""
        while True:
            middle = 0.5 * (inside + outside)
            if middle in (inside, outside):
                return outside
            if self.potential(middle) <= level:
                inside = middle
            else:
                outside = middle
