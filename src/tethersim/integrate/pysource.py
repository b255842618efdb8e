"""The scipy engine's right-hand side and events as flat, generated Python functions.

:meth:`PhaseSystem.right_hand_side` builds the derivatives from the generated equations,
the law, the deployer's limits and the attitude controller, through several layers of
Python (lists of parameters, a law context, generic helpers): evaluated with ``math`` at
every call of the scipy engine it cost five to nine times a plain script's right-hand side
of the same equations (``benchmarks/overhead.py``). This module runs those functions once
per system signature over recording values instead of floats, and writes what they compute
as the source of one flat Python function:

- values of the runtime parameters alone (``omega**2``, ``1 / (m1_0 + m2)``) are recorded by
  the heyoka engine's machinery (:class:`tethersim.integrate.engines.Constants`) and
  computed once per propagation, not at every call;
- every other operation becomes one line ``vN = a op b`` of the function, in the order
  Python performed it, on the same operands: the result is the same floating-point number
  as the layered evaluation gives (an operation repeated on the same operands is written
  once; lines whose value is not used are left out);
- ``math``'s functions and the parameters are bound as local (closure) names.

The source is compiled with :func:`compile` once per signature and kept in memory
(:meth:`tethersim.integrate.ScipyEngine.python_system`); a propagation calls its ``build``
with the runtime parameters, which computes the constants and returns the right-hand side
and the event functions (:class:`PythonSystem`). Where Python floats raise on a state (a
division by zero), a generated function returns what the system's own function gives
there, so that the engine behaves as it did when it evaluated those at every call.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from tethersim.integrate.recording import Constants, literal
from tethersim.integrate.system import DEMAND_EVENTS, EventSpec, PhaseSystem

__all__ = ["PythonSystem", "python_system"]


class _Value:
    """A value of the generated function: a local name (state, time or an operation on
    them), a parameter bound in the closure, or a literal number.

    Arithmetic with floats and other values writes one line of the current function (see
    :class:`_Writer`); arithmetic with a :class:`_Constant` is left to the constant, which
    records it (``NotImplemented`` here), so that a value of parameters alone is never
    computed inside the function.
    """

    __slots__ = ("writer", "name", "local")

    def __init__(self, writer: _Writer, name: str, local: bool) -> None:
        self.writer = writer
        self.name = name
        self.local = local  # a name defined by a line of the current function

    def __neg__(self) -> _Value:
        return self.writer.unary("-", self)

    def __pos__(self) -> _Value:
        return self

    def __abs__(self) -> _Value:
        return self.writer.call("abs", (self,))

    def __bool__(self) -> bool:
        raise TypeError("a state-dependent value has no truth value while the Python source is generated")


def _binary(op: str, reflected: bool) -> Callable[[_Value, Any], Any]:
    """The method of ``_Value`` for ``self op other`` (``other op self`` if ``reflected``)."""
    def method(self: _Value, other: Any) -> Any:
        if isinstance(other, _Value):
            operand = other
        elif isinstance(other, (int, float)) and not isinstance(other, bool):
            operand = self.writer.number(float(other))
        else:
            return NotImplemented  # a _Constant records the operation itself
        if reflected:
            return self.writer.binary(op, operand, self)
        return self.writer.binary(op, self, operand)
    return method


for _op, _name in (("+", "add"), ("-", "sub"), ("*", "mul"), ("/", "truediv"), ("**", "pow")):
    setattr(_Value, f"__{_name}__", _binary(_op, False))
    setattr(_Value, f"__r{_name}__", _binary(_op, True))


class _Par:
    """``par[i]`` of the writer: the runtime parameter (or recorded constant) ``i`` as a closure name."""

    def __init__(self, writer: _Writer) -> None:
        self._writer = writer

    def __getitem__(self, index: int) -> _Value:
        return self._writer.parameter(index)


class _Writer:
    """Stands for ``heyoka`` in :class:`Constants`: its expressions are lines of Python.

    Parameters
    ----------
    n_raw : int
        Number of runtime parameters of the system; ``par[i]`` for ``i >= n_raw`` is the
        ``i - n_raw``-th recorded constant.
    """

    def __init__(self, n_raw: int) -> None:
        self.n_raw = n_raw
        self.par = _Par(self)
        self.parameters: dict[int, _Value] = {}
        self.functions: set[str] = set()
        self._lines: list[tuple[str, str, tuple[str, ...]]] = []  # (name, expression, locals used)
        self._known: dict[tuple, _Value] = {}
        self._count = 0

    # -- the current function ----------------------------------------------------------

    def start(self, inputs: Sequence[str]) -> list[_Value]:
        """Start a new function body whose locals ``inputs`` are given; their values."""
        self._lines, self._known = [], {}
        return [_Value(self, name, True) for name in inputs]

    def body(self, outputs: Sequence[_Value], indent: str) -> tuple[list[str], list[str]]:
        """Lines of the current body that the outputs need, in order, and the input names used."""
        needed = {v.name for v in outputs if v.local}
        lines = []
        for name, expression, used in reversed(self._lines):
            if name in needed:
                lines.append(f"{indent}{name} = {expression}")
                needed.update(used)
        defined = {name for name, _, _ in self._lines}
        return lines[::-1], sorted(needed - defined)

    def _emit(self, key: tuple, expression: str, operands: Sequence[_Value]) -> _Value:
        value = self._known.get(key)
        if value is None:
            name = f"v{self._count}"
            self._count += 1
            self._lines.append((name, expression, tuple(o.name for o in operands if o.local)))
            value = self._known[key] = _Value(self, name, True)
        return value

    def binary(self, op: str, left: _Value, right: _Value) -> _Value:
        if op == "**" and not _integer_literal(right):
            # math.pow raises where float ** would give a complex number (a negative base).
            return self.call("pow", (left, right))
        return self._emit((op, left.name, right.name), f"{left.name} {op} {right.name}", (left, right))

    def unary(self, op: str, operand: _Value) -> _Value:
        return self._emit((op, operand.name), f"{op}{operand.name}", (operand,))

    def call(self, function: str, args: Sequence[_Value]) -> _Value:
        self.functions.add(function)
        names = ", ".join(a.name for a in args)
        return self._emit((function, *(a.name for a in args)), f"{function}({names})", args)

    # -- heyoka's interface, as Constants uses it ----------------------------------------

    def expression(self, value: float) -> _Value:
        """A number as a value (heyoka's ``expression(x)``)."""
        return self.number(value)

    def number(self, value: float) -> _Value:
        text = literal(value)
        if text.startswith("-"):
            text = f"({text})"
        return _Value(self, text, False)

    def parameter(self, index: int) -> _Value:
        value = self.parameters.get(index)
        if value is None:
            name = f"p_{index}" if index < self.n_raw else f"k_{index - self.n_raw}"
            value = self.parameters[index] = _Value(self, name, False)
        return value

    def __getattr__(self, name: str) -> Callable[..., _Value]:
        if name.startswith("_") or not callable(getattr(math, name, None)):
            raise AttributeError(name)

        def function(*args: Any) -> _Value:
            return self.call(name, [a if isinstance(a, _Value) else self.number(float(a)) for a in args])
        return function


def _integer_literal(value: _Value) -> bool:
    try:
        return not value.local and float(value.name.strip("()")).is_integer()
    except ValueError:  # a parameter's name
        return False


@dataclass
class PythonSystem:
    """The generated source of one phase system and its compiled ``build``.

    ``build(p, demand, slow_rhs, slow_events)`` takes the runtime parameters, the demand
    function of a Python-callable law (or ``None``) and the system's own functions, and
    returns ``(rhs, events, flags)``: ``rhs(t, y)`` (``y`` an ndarray) returns the
    derivatives as a list; ``events`` maps each event's name to its function ``g(t, y)``;
    ``flags[0]`` becomes true once a right-hand side was not finite. Where Python floats
    raise (a division by zero, an overflow, ``math``'s domain), a function returns what the
    system's own function (``slow_rhs``, ``slow_events[name]``) gives, which evaluates the
    state as numpy scalars (inf or nan) or raises as it always did. ``build`` raises where
    ``math`` refuses a constant, where the system's own functions would raise at every call.
    """

    source: str
    build: Callable[..., tuple[Callable, dict[str, Callable], list[bool]]]


def python_system(system: PhaseSystem, n_pars: int, callable_law: bool) -> PythonSystem:
    """Trace the system's right-hand side and events into the source of one ``build`` function.

    Parameters
    ----------
    system : PhaseSystem
    n_pars : int
        Number of runtime parameters.
    callable_law : bool
        The law is a Python callable: its demand ``demand(t, y)`` is called first and
        replaces the law's expression (``tension_override``), and the demand events are
        the demand against zero or the deployer's limits.

    Raises
    ------
    Exception
        Whatever the system's functions raise on recording values (a branch on the value
        of a state, a function ``math`` lacks): the caller evaluates them as they are.
    """
    writer = _Writer(n_pars)
    constants = Constants(writer, n_pars, keep_coefficients=False)
    pars = [constants.parameter(i) for i in range(n_pars)]
    state_names = [f"y{i}" for i in range(system.n_state)]

    def value(x: Any) -> _Value:
        result = constants.expression(x)
        return result if isinstance(result, _Value) else writer.number(float(result))

    functions: list[tuple[str, list[str], list[str], str]] = []  # (name, inputs used, lines, return)

    def trace(name: str, evaluate: Callable[[_Value, list[_Value], _Value | None], Any], many: bool) -> None:
        t, override, *y = writer.start(["t", "u", *state_names])
        result = evaluate(t, y, override if callable_law else None)
        outputs = [value(r) for r in (result if many else [result])]
        lines, inputs = writer.body(outputs, "        ")
        returned = f"[{', '.join(o.name for o in outputs)}]" if many else outputs[0].name
        functions.append((name, inputs, lines, returned))

    trace("rhs", lambda t, y, u: system.right_hand_side(constants.namespace, t, y, pars, tension_override=u), True)
    event_names: list[str] = []
    for spec in system.events():
        if callable_law and spec.name in DEMAND_EVENTS:
            def demand_event(t: _Value, y: list[_Value], u: _Value | None, event: str = spec.name) -> Any:
                if event == "tension_zero":
                    return u
                floor, ceiling = system.limits(y, pars)
                return u - (floor if event == "demand_floor" else ceiling)
            trace(f"event_{len(event_names)}", demand_event, False)
        else:
            def event(t: _Value, y: list[_Value], u: _Value | None, spec: EventSpec = spec) -> Any:
                return spec.function(constants.namespace, t, y, pars)
            trace(f"event_{len(event_names)}", event, False)
        event_names.append(spec.name)

    source = _build_source(writer, constants, functions, event_names, state_names)
    namespace: dict[str, Any] = {"inf": math.inf, "nan": math.nan, "math": math,
                                 **{f: getattr(math, f) for f in ("sin", "cos", "tan", "sqrt", "exp", "log", "pow")}}
    exec(compile(source, f"<tethersim scipy system {system.formulation} {system.form} {system.signature()}>",
                 "exec"), namespace)
    return PythonSystem(source, namespace["build"])


def _build_source(writer: _Writer, constants: Constants, functions: list[tuple[str, list[str], list[str], str]],
                  event_names: list[str], state_names: list[str]) -> str:
    """The source of ``build(p, demand, slow_rhs, slow_events)`` (see :class:`PythonSystem`)."""
    lines = ["def build(p, demand, slow_rhs, slow_events):"]
    # math's functions as local names of build, closure names of the functions below
    # (bound before the constants, whose function reads the same names).
    for function in sorted(writer.functions - {"abs"} | {"pow"}):
        lines.append(f"    {function} = math.{function}")
    lines.append("    isfinite = math.isfinite")
    # The recorded constants, computed once per propagation.
    lines += ["    " + line for line in constants.program().splitlines()]
    n_hoisted = constants.n_hoisted
    if n_hoisted:
        lines.append(f"    {', '.join(f'k_{j}' for j in range(n_hoisted))}, = constants(p)")
    for index in sorted(i for i in writer.parameters if i < writer.n_raw):
        lines.append(f"    p_{index} = p[{index}]")
    lines.append("    flags = [False]")
    for index, (name, inputs, body, returned) in enumerate(functions):
        slow = "slow_rhs" if name == "rhs" else f"slow_events[{event_names[index - 1]!r}]"
        if name != "rhs":
            lines.append(f"    slow_{name} = {slow}")
            slow = f"slow_{name}"
        lines.append(f"    def {name}(t, y):")
        lines.append("        try:")  # free in Python >= 3.11 while nothing is raised
        if "u" in inputs:
            lines.append("            u = demand(t, y)")
        if any(n.startswith("y") for n in inputs):
            # Python floats: arithmetic on numpy scalars is several times slower.
            targets = [n if n in inputs else "_" for n in state_names]
            lines.append(f"            {', '.join(targets)}, = y.tolist()")
        lines += ["    " + line for line in body]
        lines.append(f"            out = {returned}")
        lines.append("        except (ArithmeticError, ValueError):")
        lines.append(f"            out = {slow}(t, y)")
        if name == "rhs":
            # sum(out) * 0.0 is 0.0 for finite derivatives (nan otherwise, or on an overflow
            # of the sum, which the full check then clears).
            lines.append("        if sum(out) * 0.0 and not all(map(isfinite, out)):")
            lines.append("            flags[0] = True")
        lines.append("        return out")
    events = ", ".join(f"{n!r}: event_{i}" for i, n in enumerate(event_names))
    lines.append(f"    return rhs, {{{events}}}, flags")
    return "\n".join(lines) + "\n"
