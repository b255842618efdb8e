"""Values computed from runtime parameters alone, recorded while a system is traced.

A system's right-hand side and events are written once, as functions of a namespace (``ns``)
of mathematical functions. Traced with :class:`RecordingNamespace`, every subexpression of
runtime parameters and numbers alone becomes a recorded constant (:class:`Constants`), computed
once in Python before each propagation (:func:`constants_function`) instead of as a Taylor
series (the heyoka engine) or at each call of the right-hand side (the scipy engine's
generated Python, :mod:`tethersim.integrate.pysource`). :class:`Scaled` keeps the numeric
coefficients of a series apart while the expression is built.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = ["Constants", "RecordingNamespace", "Scaled", "constants_function", "literal"]


class _Recorded:
    """Arithmetic recorded by a recorder (:class:`Constants`): ``self op other``, and
    ``other op self`` for the reflected methods, with constants, series and numbers."""

    recorder: Any

    def __add__(self, other: Any) -> Any:
        return self.recorder.binary("+", self, other)

    def __radd__(self, other: Any) -> Any:
        return self.recorder.binary("+", other, self)

    def __sub__(self, other: Any) -> Any:
        return self.recorder.binary("-", self, other)

    def __rsub__(self, other: Any) -> Any:
        return self.recorder.binary("-", other, self)

    def __mul__(self, other: Any) -> Any:
        return self.recorder.binary("*", self, other)

    def __rmul__(self, other: Any) -> Any:
        return self.recorder.binary("*", other, self)

    def __truediv__(self, other: Any) -> Any:
        return self.recorder.binary("/", self, other)

    def __rtruediv__(self, other: Any) -> Any:
        return self.recorder.binary("/", other, self)

    def __pow__(self, other: Any) -> Any:
        return self.recorder.binary("**", self, other)

    def __rpow__(self, other: Any) -> Any:
        return self.recorder.binary("**", other, self)


class _Constant(_Recorded):
    """A value computed from runtime parameters and numbers alone, recorded instead of compiled.

    heyoka treats every subexpression as a Taylor series: ``2 * p0 / (p0 + p1)`` becomes
    three series whose derivatives are all zero, and each product or quotient with them costs
    work quadratic in the order at every step. While the integrator is built, the runtime
    parameters are these objects: arithmetic among them (and numbers) is recorded, and a
    value that meets the state or time becomes one new runtime parameter, computed in Python
    before each propagation (:class:`Constants`). The compiled series then only sees
    ``par * series``, which costs linear work.
    """

    __slots__ = ("recorder", "key", "name", "depends")

    def __init__(self, recorder: Constants, key: tuple, name: str, depends: tuple[_Constant, ...]) -> None:
        self.recorder = recorder
        self.key = key
        self.name = name
        self.depends = depends

    def __neg__(self) -> Any:
        return self.recorder.record(("neg", self.key), f"-{self.name}", (self,))

    def __pos__(self) -> Any:
        return self

    def __bool__(self) -> bool:
        raise TypeError("a runtime parameter has no truth value while the integrator is built")



#: Functions of the namespace that are recorded when all their arguments are constants.
_RECORDED_FUNCTIONS = ("sin", "cos", "tan", "sqrt", "exp", "log")


class Constants:
    """Records the arithmetic on runtime parameters while a heyoka integrator is built.

    Parameters
    ----------
    hy : module
        heyoka.
    n_raw : int
        Number of runtime parameters given to the system (``par[0]`` to ``par[n_raw - 1]``);
        the new parameters follow them.
    keep_coefficients : bool
        Whether a function of the state is a scaled series (:class:`Scaled`) whose
        coefficients are multiplied apart; off, it is ``hy``'s expression as it is (the scipy
        engine's generated Python, :mod:`tethersim.integrate.pysource`, where ``hy`` writes
        Python and the operations are kept in the order they were made).

    Attributes
    ----------
    namespace : object
        Stands for ``heyoka`` in the system's expressions: its functions of constants are
        recorded, the others are heyoka's.
    """

    def __init__(self, hy: Any, n_raw: int, keep_coefficients: bool = True) -> None:
        self.hy = hy
        self.n_raw = n_raw
        self.keep_coefficients = keep_coefficients
        self._by_key: dict[tuple, _Constant] = {}
        self._order: dict[str, int] = {}
        self._lines: dict[str, str] = {}
        self._hoisted: list[_Constant] = []
        self._parameter_of: dict[tuple, Any] = {}
        self.namespace = RecordingNamespace(self)

    def parameter(self, index: int) -> _Constant:
        """Runtime parameter ``index`` of the system, as a constant."""
        key = ("p", index)
        constant = self._by_key.get(key)
        if constant is None:
            constant = self._by_key[key] = _Constant(self, key, f"p[{index}]", ())
        return constant

    def record(self, key: tuple, source: str, depends: tuple[_Constant, ...]) -> _Constant:
        """The constant ``source`` (Python over the names of ``depends``), shared by equal keys."""
        constant = self._by_key.get(key)
        if constant is None:
            name = f"c{len(self._lines)}"
            constant = self._by_key[key] = _Constant(self, key, name, depends)
            self._order[name] = len(self._lines)
            self._lines[name] = source
        return constant

    def binary(self, op: str, left: Any, right: Any) -> Any:
        """``left op right`` where at least one side is a constant."""
        if isinstance(left, Scaled) or isinstance(right, Scaled):
            return self.scaled_binary(op, left, right)
        if not (_is_constant_like(left) and _is_constant_like(right)):
            a, b = self.expression(left), self.expression(right)
            if op == "+":
                return a + b
            if op == "-":
                return a - b
            if op == "*":
                return a * b
            if op == "/":
                return a / b
            return a**b
        # heyoka's own simplifications with numbers, so that the compiled system is unchanged.
        if isinstance(right, (int, float)):
            r = float(right)
            if (op in ("+", "-") and r == 0.0) or (op in ("*", "/", "**") and r == 1.0):
                return left
            if op == "*" and r == 0.0:
                return 0.0
        if isinstance(left, (int, float)):
            v = float(left)
            if op == "+" and v == 0.0:
                return right
            if op == "*" and v == 1.0:
                return right
            if op == "*" and v == 0.0:
                return 0.0
            if op == "-" and v == 0.0:
                return -right
        names, depends = [], []
        for side in (left, right):
            if isinstance(side, _Constant):
                names.append(side.name)
                depends.append(side)
            else:
                names.append(literal(float(side)))
        key = (op, _key_of(left), _key_of(right))
        source = f"pow({names[0]}, {names[1]})" if op == "**" else f"{names[0]} {op} {names[1]}"
        return self.record(key, source, tuple(depends))

    def function(self, name: str, args: Sequence[Any]) -> Any:
        """``name(*args)`` of the namespace."""
        if name in _RECORDED_FUNCTIONS and any(isinstance(a, _Constant) for a in args) \
                and all(_is_constant_like(a) for a in args):
            names = [a.name if isinstance(a, _Constant) else literal(float(a)) for a in args]
            key = (name, *(_key_of(a) for a in args))
            return self.record(key, f"{name}({', '.join(names)})", tuple(a for a in args if isinstance(a, _Constant)))
        series = getattr(self.hy, name)(*(self.expression(a) for a in args))
        return Scaled(self, 1.0, series) if self.keep_coefficients else series

    def scaled(self, coefficient: Any, series: Any) -> Any:
        """``coefficient * series`` kept apart (a number or constant times a heyoka expression)."""
        if isinstance(coefficient, (int, float)) and float(coefficient) == 0.0:
            return 0.0
        return Scaled(self, coefficient, series)

    def _coefficient(self, op: str, left: Any, right: Any) -> Any:
        """``left op right`` of two coefficients: a number if both are numbers, else a constant."""
        if isinstance(left, (int, float)) and isinstance(right, (int, float)):
            x, y = float(left), float(right)
            return x * y if op == "*" else x / y if op == "/" else x**y
        return self.binary(op, left, right)

    def scaled_binary(self, op: str, left: Any, right: Any) -> Any:
        """``left op right`` where at least one side is a scaled series.

        Products, quotients and integer powers multiply the coefficients (constants, computed
        before the propagation) and the series apart; a sum of two series with the same
        coefficient keeps it outside. Anything else is formed in full.
        """
        a = left if isinstance(left, Scaled) else None
        b = right if isinstance(right, Scaled) else None
        combine = self._coefficient
        if op == "*":
            if a is not None and b is not None:
                return self.scaled(combine("*", a.coefficient, b.coefficient), a.series * b.series)
            if a is not None and _is_constant_like(right):
                return self.scaled(combine("*", a.coefficient, right), a.series)
            if b is not None and _is_constant_like(left):
                return self.scaled(combine("*", left, b.coefficient), b.series)
        elif op == "/":
            if a is not None and b is not None:
                return self.scaled(combine("/", a.coefficient, b.coefficient), a.series / b.series)
            if a is not None and _is_constant_like(right):
                return self.scaled(combine("/", a.coefficient, right), a.series)
            if b is not None and _is_constant_like(left):
                return self.scaled(combine("/", left, b.coefficient), 1.0 / b.series)
        elif op == "**":
            if a is not None and isinstance(right, (int, float)) and float(right).is_integer():
                return self.scaled(combine("**", a.coefficient, right), a.series ** float(right))
        elif op in ("+", "-") and a is not None and b is not None and _key_of(a.coefficient) == _key_of(b.coefficient):
            return self.scaled(a.coefficient, a.series + b.series if op == "+" else a.series - b.series)
        x, y = self.expression(left), self.expression(right)
        if op == "+":
            return Scaled(self, 1.0, x + y)
        if op == "-":
            return Scaled(self, 1.0, x - y)
        if op == "*":
            return Scaled(self, 1.0, x * y)
        if op == "/":
            return Scaled(self, 1.0, x / y)
        return Scaled(self, 1.0, x**y)

    def expression(self, value: Any) -> Any:
        """``value`` for heyoka: a constant becomes a runtime parameter, a number an expression,
        a scaled series the product of its coefficient's parameter and the series."""
        if isinstance(value, Scaled):
            c = value.coefficient
            if isinstance(c, (int, float)):
                return value.series if float(c) == 1.0 else self.hy.expression(float(c)) * value.series
            return self.expression(c) * value.series
        if isinstance(value, _Constant):
            if value.key[0] == "p":
                return self.hy.par[value.key[1]]
            parameter = self._parameter_of.get(value.key)
            if parameter is None:
                parameter = self.hy.par[self.n_raw + len(self._hoisted)]
                self._parameter_of[value.key] = parameter
                self._hoisted.append(value)
            return parameter
        if isinstance(value, (int, float)):
            return self.hy.expression(float(value))
        return value

    @property
    def n_hoisted(self) -> int:
        """Number of new runtime parameters."""
        return len(self._hoisted)

    def program(self) -> str:
        """Python source of ``constants(p)``: the values of the new parameters from the system's."""
        needed: set[str] = set()
        stack = list(self._hoisted)
        while stack:
            c = stack.pop()
            if c.name in self._lines and c.name not in needed:
                needed.add(c.name)
                stack.extend(c.depends)
        lines = [f"    {name} = {self._lines[name]}" for name in sorted(needed, key=self._order.__getitem__)]
        values = ", ".join(c.name for c in self._hoisted)
        return "def constants(p):\n" + "".join(line + "\n" for line in lines) + f"    return [{values}]\n"


class RecordingNamespace:
    """``heyoka`` as the system's expressions see it while the integrator is built."""

    def __init__(self, constants: Constants) -> None:
        self._constants = constants

    def __getattr__(self, name: str) -> Callable[..., Any]:
        constants = self._constants

        def call(*args: Any) -> Any:
            return constants.function(name, args)
        return call


class Scaled(_Recorded):
    """A heyoka expression times a coefficient (a number or a :class:`_Constant`), while the
    integrator is built.

    Every product of a runtime parameter and a series costs a Taylor integrator a pass over
    all orders at every step. Keeping the coefficient apart lets products and quotients of
    scaled series multiply their coefficients as constants (computed in Python before each
    propagation): ``(s_r z)**-2 * mu`` becomes one parameter times ``z**-2``. Sums keep a
    shared coefficient outside; no coefficient is ever divided out of a sum (a runtime
    coefficient may be zero).
    """

    __slots__ = ("recorder", "coefficient", "series")

    def __init__(self, recorder: Constants, coefficient: Any, series: Any) -> None:
        self.recorder = recorder
        self.coefficient = coefficient
        self.series = series

    def __neg__(self) -> Any:
        return self.recorder.scaled(-self.coefficient, self.series)

    def __pos__(self) -> Any:
        return self

    def __bool__(self) -> bool:
        raise TypeError("a series has no truth value while the integrator is built")



def _is_constant_like(value: Any) -> bool:
    return isinstance(value, (_Constant, int, float))


def _key_of(value: Any) -> tuple:
    return value.key if isinstance(value, _Constant) else ("n", repr(float(value)))


def literal(value: float) -> str:
    if math.isfinite(value):
        return repr(value)
    return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")


def constants_function(program: str) -> Callable[[Sequence[float]], list[float]]:
    """``constants(p)`` from its source, evaluated in floats; where ``math`` refuses (a division
    by zero, the square root of a negative number) it is evaluated again in numpy, which gives
    inf or nan as the compiled code would."""
    fast: dict[str, Any] = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "sqrt": math.sqrt,
                            "exp": math.exp, "log": math.log, "pow": math.pow, "inf": math.inf, "nan": math.nan}
    exec(compile(program, "<tethersim runtime constants>", "exec"), fast)
    careful: dict[str, Any] = {"sin": np.sin, "cos": np.cos, "tan": np.tan, "sqrt": np.sqrt, "exp": np.exp,
                               "log": np.log, "pow": np.power, "inf": np.inf, "nan": np.nan}
    exec(compile(program, "<tethersim runtime constants>", "exec"), careful)
    fast_function, careful_function = fast["constants"], careful["constants"]

    def constants(p: Sequence[float]) -> list[float]:
        try:
            return fast_function(p)
        except (ArithmeticError, ValueError):
            with np.errstate(all="ignore"):
                return [float(v) for v in careful_function(np.asarray(p, dtype=float))]
    return constants
