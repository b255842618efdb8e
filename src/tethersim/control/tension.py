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

Sign convention: ``P > 0`` is traction. The tension set by a law is the Lagrangian
tension ``P`` of the length equation (spec section 4), not the exit tension at the deployer.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar

__all__ = [
    "CallableTension",
    "ConstantTension",
    "ExponentialDeployment",
    "LAWS",
    "LawError",
    "LinearFeedback",
    "TensionLaw",
    "UniformDeployment",
]


class LawError(ValueError):
    """A tension law was given impossible values."""


@dataclass(frozen=True)
class LawContext:
    """Quantities of the system that a law may use, as expressions of the current namespace.

    Attributes
    ----------
    t : time [s]
    l, l_dot : deployed length [m] and its rate [m/s]
    m_star : reduced mass of the tether system, ``I_C / l^2`` [kg]
    omega : reference orbital rate [rad/s] (circular rate, or mean motion of the initial orbit)
    """

    t: Any
    l: Any
    l_dot: Any
    m_star: Any
    omega: Any


class TensionLaw:
    """Base of the built-in laws. Subclasses are frozen dataclasses of SI floats."""

    #: Registered name used in scenario files.
    name: ClassVar[str]
    #: ``"tension"`` (the law gives P) or ``"length"`` (the law gives l_ddot).
    kind: ClassVar[str] = "tension"
    #: Units of the fields, in field order.
    units: ClassVar[tuple[str, ...]] = ()
    #: Whether the law can run on the compiled engine.
    compiled: ClassVar[bool] = True
    #: Whether the tension can change sign during a run (a constant cannot: it is checked
    #: once at the start, and no slack event is armed for it).
    can_change_sign: ClassVar[bool] = True

    def values(self) -> tuple[float, ...]:
        """Numeric values of the law, in field order (the runtime parameters of the engine)."""
        return tuple(float(getattr(self, f.name)) for f in fields(self))  # type: ignore[arg-type]

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        """Names of the law's fields, in order."""
        return tuple(f.name for f in fields(cls))  # type: ignore[arg-type]

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise LawError(f"{self.name}.{f.name} = {value!r}: expected a real number")
            if not math.isfinite(value):
                raise LawError(f"{self.name}.{f.name} = {value!r}: must be finite")
            object.__setattr__(self, f.name, float(value))

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        """Tension [N] (``kind == "tension"``) or ``l_ddot`` [m/s^2] (``kind == "length"``)."""
        raise NotImplementedError


@dataclass(frozen=True)
class ConstantTension(TensionLaw):
    """``P = tension`` [N]."""

    tension: float
    name: ClassVar[str] = "constant"
    units: ClassVar[tuple[str, ...]] = ("N",)
    can_change_sign: ClassVar[bool] = False

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        (tension,) = values
        return tension + 0.0 * ctx.l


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

    a: float
    b: float
    c: float
    l_c: float
    name: ClassVar[str] = "linear_feedback"
    units: ClassVar[tuple[str, ...]] = ("1", "1", "1", "m")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.l_c <= 0.0:
            raise LawError(f"linear_feedback.l_c = {self.l_c!r} m: the commanded length must be positive")

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        a, b, c, l_c = values
        w = ctx.omega
        return ctx.m_star * w**2 * (a * (ctx.l - l_c) + b * ctx.l_dot / w + c * l_c)


@dataclass(frozen=True)
class UniformDeployment(TensionLaw):
    """Length programme ``l_dot = rate`` (constant; negative for retrieval) [m/s].

    The initial length rate of the run must equal ``rate``.
    """

    rate: float
    name: ClassVar[str] = "uniform"
    kind: ClassVar[str] = "length"
    units: ClassVar[tuple[str, ...]] = ("m/s",)

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        return 0.0 * ctx.l

    def initial_rate(self, l0: float, omega: float) -> float:
        """The length rate [m/s] that the programme requires at the start."""
        return self.rate


@dataclass(frozen=True)
class ExponentialDeployment(TensionLaw):
    """Length programme ``l = l0 exp(c omega t)``: ``l_ddot = (c omega)^2 l``.

    Parameters
    ----------
    c : float
        Dimensionless rate; the massless-tether deployment angle settles at
        ``sin 2 phi = -4 c / 3`` (exists for ``c <= 3/4``). Negative ``c`` retrieves.
    """

    c: float
    name: ClassVar[str] = "exponential"
    kind: ClassVar[str] = "length"
    units: ClassVar[tuple[str, ...]] = ("1",)

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        (c,) = values
        return (c * ctx.omega) ** 2 * ctx.l

    def initial_rate(self, l0: float, omega: float) -> float:
        """The length rate [m/s] that the programme requires at the start: ``c omega l0``."""
        return self.c * omega * l0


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

    def values(self) -> tuple[float, ...]:
        return ()

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        return ()


#: Registered built-in laws by scenario name.
LAWS: dict[str, type[TensionLaw]] = {
    law.name: law for law in (ConstantTension, LinearFeedback, UniformDeployment, ExponentialDeployment)
}
