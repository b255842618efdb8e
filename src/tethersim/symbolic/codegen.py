"""Write the derived equations to ``tethersim/model/_generated.py`` and the layouts of their
state and parameters to ``tethersim/model/_layouts.py``.

Usage::

    python -m tethersim.symbolic.codegen          # rewrite the generated modules
    python -m tethersim.symbolic.codegen --check  # exit 1 if a committed module is stale

Each generated function takes a namespace ``ns`` providing ``sin``, ``cos`` and ``sqrt``
(``math``, ``numpy``, ``heyoka`` or ``sympy``), so that the same code is the right-hand side
of the compiled Taylor integrator, of the scipy fallback, the vectorised output
computation and, in the tests, a symbolic expression again.

The layouts (:func:`layouts`) name the components of the state, of the accelerations and of
the model parameters of each form, in the order in which the generated functions unpack
them, with their units; the numeric core reads vectors through them
(:class:`tethersim.model.layout.Layout`). Both modules come from the same names, those of
:mod:`tethersim.symbolic.lagrangian` and :mod:`tethersim.symbolic.derive`.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

import sympy as sp
from sympy.printing.str import StrPrinter

from tethersim.model.dimensions import dimension
from tethersim.model.layout import Layout
from tethersim.symbolic import derive as d
from tethersim.symbolic import lagrangian as lag

TARGET = Path(__file__).resolve().parent.parent / "model" / "_generated.py"
LAYOUTS_TARGET = Path(__file__).resolve().parent.parent / "model" / "_layouts.py"


# ---------------------------------------------------------------------------------------
# Layouts


def _per_second(unit: str, power: int) -> str:
    """``unit s-power``: the unit of the ``power``-th time derivative of a quantity in ``unit``."""
    return f"s-{power}" if unit == "1" else f"{unit} s-{power}"


def _dimensionless_unit(unit: str) -> str:
    """The unit of a quantity in the dimensionless form: lengths, times and masses are scaled
    away (by L, 1/omega and m); an angle stays an angle."""
    rad = dimension(unit)["rad"]
    return "1" if rad == 0 else "rad" if rad == 1 else f"rad{rad}"


def _model_symbols(model: lag.Lagrangian) -> set[str]:
    """Names of the symbols of T, Pi, Q and the mass functions, other than time and the inputs."""
    l = lag.q_funcs["l"]
    expressions = [model.kinetic, model.potential, *model.forces.values(), *lag.mass_function_values(l).values()]
    names = {str(x) for e in expressions for x in sp.sympify(e).free_symbols}
    return names - {str(lag.t), *lag.INPUTS}


def _parts(names: tuple[str, ...], groups: dict[str, tuple[str, ...]]) -> tuple[tuple[str, int, int], ...]:
    """``(part, start, stop)`` of each group of names, which must be contiguous in ``names``."""
    out = []
    for part, members in groups.items():
        positions = sorted(names.index(n) for n in members)
        if not positions or positions != list(range(positions[0], positions[0] + len(positions))):
            raise AssertionError(f"the {part} part {members} is not contiguous in {names}")
        out.append((part, positions[0], positions[-1] + 1))
    return tuple(out)


def _dimensionless_quantities() -> dict[str, str]:
    """The dimensional parameter each dimensionless group stands for, where the scaling
    substitutes ``parameter = scale * group`` (``rho = m rho_bar / L``: ``rho_bar`` is ``rho``
    in the dimensionless unit); the other groups stand for themselves (``kappa``)."""
    s = d.state_symbols()
    groups = {s[g]: g for g in d.DIMENSIONLESS_PARAMETERS}
    substitution, _ = d.dimensionless_substitution()
    out = {}
    for name in lag.PARAMETERS:
        value = substitution.get(getattr(lag, name))
        if value is None:
            continue
        for symbol, group in groups.items():
            ratio = sp.simplify(value / symbol)
            if not ratio.free_symbols & set(groups):
                out[group] = name
    return out


def layouts(model: lag.Lagrangian | None = None) -> dict[str, dict[str, Layout]]:
    """The layouts of the state, the accelerations and the model parameters of each form.

    Parameters
    ----------
    model : Lagrangian, optional
        The model whose parameters make the parameter blocks (default: the physical model).
        Every symbol of its ``T``, ``Pi`` and ``Q`` (and of the mass functions) other than
        time and the inputs ``P``, ``M_c`` must be one of its parameters, and each parameter
        must appear.

    Returns
    -------
    dict
        ``{"state": {form: Layout}, "accelerations": {form: Layout}, "model": {form: Layout}}``.
        The elliptic state is each coordinate and its rate (parts ``orbit`` and ``tether``);
        the circular one drops the orbit's coordinates; the dimensionless one has ``lam`` for
        ``l`` and rates in ``tau = omega t``. The circular model block is the elliptic one with
        ``mu`` replaced, in its place, by ``omega = sqrt(mu / r^3)``; the dimensionless one
        holds the groups of :data:`tethersim.symbolic.derive.DIMENSIONLESS_PARAMETERS`.
    """
    model = model if model is not None else lag.physical_lagrangian()
    parameters = dict(model.parameters)
    used = _model_symbols(model)
    unknown, unused = sorted(used - set(parameters)), sorted(set(parameters) - used)
    if unknown or unused:
        raise ValueError(f"the model's parameters do not match its Lagrangian: symbols without a parameter "
                         f"{unknown or 'none'}, parameters that appear nowhere {unused or 'none'}")
    coordinate_units = lag.COORDINATE_UNITS
    units = {q: u for q, u in coordinate_units.items()}
    units |= {f"{q}_dot": _per_second(u, 1) for q, u in coordinate_units.items()}
    units |= {f"{q}_ddot": _per_second(u, 2) for q, u in coordinate_units.items()}
    orbit = tuple(n for q in lag.ORBIT_COORDINATES for n in (q, f"{q}_dot"))
    tether = d.CIRCULAR_STATE
    state = {
        "elliptic": Layout(d.STATE, tuple(units[n] for n in d.STATE), _parts(d.STATE, {"orbit": orbit, "tether": tether})),
        "circular": Layout(tether, tuple(units[n] for n in tether), _parts(tether, {"tether": tether})),
        "dimensionless": Layout(d.DIMENSIONLESS_STATE, tuple(_dimensionless_unit(units[n]) for n in tether),
                                _parts(d.DIMENSIONLESS_STATE, {"tether": d.DIMENSIONLESS_STATE}), tether),
    }
    orbit_acc = tuple(f"{q}_ddot" for q in lag.ORBIT_COORDINATES)
    accelerations = {
        "elliptic": Layout(d.ACCELERATIONS, tuple(units[n] for n in d.ACCELERATIONS),
                           _parts(d.ACCELERATIONS, {"orbit": orbit_acc, "tether": d.CIRCULAR_ACCELERATIONS})),
        "circular": Layout(d.CIRCULAR_ACCELERATIONS, tuple(units[n] for n in d.CIRCULAR_ACCELERATIONS)),
        "dimensionless": Layout(d.DIMENSIONLESS_ACCELERATIONS,
                                tuple(_dimensionless_unit(units[n]) for n in d.CIRCULAR_ACCELERATIONS),
                                quantities=d.CIRCULAR_ACCELERATIONS),
    }
    mu, omega = lag.mu.name, d.OMEGA.name
    circular = {(omega if name == mu else name): ("rad s-1" if name == mu else unit) for name, unit in parameters.items()}
    quantities = _dimensionless_quantities()
    groups = d.DIMENSIONLESS_PARAMETERS
    model_layouts = {
        "elliptic": Layout(tuple(parameters), tuple(parameters.values())),
        "circular": Layout(tuple(circular), tuple(circular.values())),
        "dimensionless": Layout(groups, ("1",) * len(groups), quantities=tuple(quantities.get(g, g) for g in groups)),
    }
    return {"state": state, "accelerations": accelerations, "model": model_layouts}


def _layout_source(name: str, layout: Layout, doc: str) -> str:
    lines = [f"#: {doc}", f"{name} = Layout(", f"    names={layout.names!r},", f"    units={layout.units!r},"]
    if layout.parts:
        lines.append(f"    parts={layout.parts!r},")
    if layout.quantities != layout.names:
        lines.append(f"    quantities={layout.quantities!r},")
    lines.append(")")
    return "\n".join(lines) + "\n"


_LAYOUT_DOCS = {
    "state": "The state of the {form} form, as integrated and as the generated functions unpack it.",
    "accelerations": "The accelerations the {form} generated functions return, in order.",
    "model": "The model parameters of the {form} form, in the order the generated functions unpack them.",
}


def layouts_text() -> str:
    """The full text of the generated layouts module."""
    tables = layouts()
    parts = [LAYOUTS_HEADER, f"#: The formulations of the model.\nFORMULATIONS = {d.FORMULATIONS!r}",
             f"#: The forms of the model.\nFORMS = {d.FORMS!r}\n"]
    for kind, by_form in tables.items():
        for form, layout in by_form.items():
            parts.append(_layout_source(f"{form.upper()}_{kind.upper()}", layout, _LAYOUT_DOCS[kind].format(form=form)))
    for kind, title in (("state", "STATES"), ("accelerations", "ACCELERATIONS"), ("model", "MODEL_PARAMETERS")):
        entries = ", ".join(f'"{form}": {form.upper()}_{kind.upper()}' for form in tables[kind])
        parts.append(f"#: The {kind.replace('model', 'model parameters')} layouts by form.\n{title} = {{{entries}}}")
    return "\n\n".join(parts) + "\n"


LAYOUTS_HEADER = '''"""Names, order and units of the state and of the model parameters of each form. DO NOT EDIT.

Generated by ``python -m tethersim.symbolic.codegen`` with ``_generated.py``, from the names of
``tethersim/symbolic/lagrangian.py`` (coordinates, parameters and their units) and
``tethersim/symbolic/derive.py`` (the forms); ``make generate`` rewrites it and ``make test``
fails when it is stale. Units are UDUNITS; a dimensionless component says in ``quantities``
which quantity it stands for.
"""

# ruff: noqa
# fmt: off

from tethersim.model.layout import Layout
'''


# ---------------------------------------------------------------------------------------
# Equations

_LAYOUTS = layouts()
PARAMS = ", ".join(_LAYOUTS["model"]["elliptic"].names)
CIRCULAR_PARAMS = ", ".join(_LAYOUTS["model"]["circular"].names)
DIMENSIONLESS_PARAMS = ", ".join(_LAYOUTS["model"]["dimensionless"].names)


class _Printer(StrPrinter):
    """Python source for floats, heyoka expressions and sympy alike."""

    def __init__(self) -> None:
        super().__init__({"full_prec": True})

    def _print_Rational(self, expr: sp.Rational) -> str:
        return f"({expr.p}/{expr.q})"

    def _print_Half(self, expr: sp.Rational) -> str:
        return "(1/2)"


def _body(exprs: list[sp.Expr], names: list[str]) -> list[str]:
    printer = _Printer()
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_x"), optimizations="basic")
    lines = [f"{sym} = {printer.doprint(value)}" for sym, value in replacements]
    lines += [f"{name} = {printer.doprint(value)}" for name, value in zip(names, reduced)]
    return lines


_SEEN: dict[tuple, str] = {}


def _function(name: str, signature: str, doc: str, unpack: list[str], exprs: list[sp.Expr],
              outputs: list[str], *, single: bool = False, namespace: bool = True) -> str:
    """Source of one function; an alias where an earlier function has the same equations."""
    key = (signature, tuple(unpack), tuple(sp.srepr(e) for e in exprs), tuple(outputs), single)
    if key in _SEEN:
        return f"#: Identical equations (derived separately, found equal).\n{name} = {_SEEN[key]}\n"
    _SEEN[key] = name
    lines = [f"def {name}({signature}):", textwrap.indent(f'"""{doc}"""', "    ")]
    functions = ["sin, cos, sqrt = ns.sin, ns.cos, ns.sqrt"] if namespace else []
    inverse: list[str] = []
    if UNPACK_STATE in unpack:
        exprs, inverse = _with_inverse_radius(exprs)
    body = unpack + functions + inverse + _body(exprs, outputs)
    ret = outputs[0] if single else "(" + ", ".join(outputs) + ",)"
    body.append(f"return {ret}")
    lines += ["    " + line for line in body]
    return "\n".join(lines) + "\n"


def _with_inverse_radius(exprs: list[sp.Expr]) -> tuple[list[sp.Expr], list[str]]:
    """``exprs`` with every ``r**-k`` written as ``r_inv``, ``r_inv2``, ..., and the lines that
    define them.

    ``r_inv = 1/r`` is the one division; higher powers are products of lower ones (squares
    where they can be). In a Taylor integrator a division or a general power of a series costs
    several times a product (its recurrence is sequential in the order), so the elliptic
    equations' ``mu/r**2``, ``mu/r**3`` and ``mu/r**4`` cost one division and three
    products instead of three powers and two divisions. The expressions are unchanged.
    """
    r = d.state_symbols()["r"]
    # (a r**k + b r**k)**-1 -> ((a + b) r**k)**-1 -> (a + b)**-1 r**-k
    exprs = [sp.expand_power_base(e.replace(
        lambda x: x.is_Pow and x.exp.is_negative and x.base.is_Add and x.base.has(r),
        lambda x: sp.factor(x.base) ** x.exp), force=True) for e in exprs]
    powers: set[int] = set()
    for expr in exprs:
        for power in expr.atoms(sp.Pow):
            if power.base == r and power.exp.is_Integer and power.exp < 0:
                powers.add(int(-power.exp))
    if not powers:
        return exprs, []
    names = {1: "r_inv"}
    needed: set[int] = set()  # the powers above 1 and the factors they are built from
    stack = list(powers)
    while stack:
        k = stack.pop()
        if k > 1 and k not in needed:
            needed.add(k)
            stack += [k // 2, k - k // 2]
    lines = ["r_inv = 1/r"]
    for k in sorted(needed):
        names[k] = f"r_inv{k}"
        a, b = k // 2, k - k // 2
        lines.append(f"{names[k]} = {names[a]}*{names[b]}")
    symbols = {k: sp.Symbol(names[k], positive=True) for k in names}
    replaced = [e.replace(lambda x: x.is_Pow and x.base == r and x.exp.is_Integer and x.exp < 0,
                          lambda x: symbols[int(-x.exp)]) for e in exprs]
    for e in replaced:
        left = [x for x in e.atoms(sp.Pow) if x.base.has(r) and x.exp.is_negative]
        if left:
            raise AssertionError(f"negative powers of r left after the substitution: {left}")
    return replaced, lines


UNPACK_STATE = ", ".join(_LAYOUTS["state"]["elliptic"].names) + " = state"
UNPACK_CIRCULAR = ", ".join(_LAYOUTS["state"]["circular"].names) + " = state"
UNPACK_DIMENSIONLESS = ", ".join(_LAYOUTS["state"]["dimensionless"].names) + " = state"


def _mass_arguments(definitions: dict[sp.Symbol, sp.Expr], variable: str, parameters: tuple[str, ...]) -> str:
    """``variable, <the parameters the mass functions depend on, in block order>``."""
    used = {str(x) for value in definitions.values() for x in value.free_symbols}
    return ", ".join([variable, *(p for p in parameters if p in used)])


MASS_ARGUMENTS = _mass_arguments(d.mass_definitions(), "l", _LAYOUTS["model"]["elliptic"].names)
DIMENSIONLESS_MASS_ARGUMENTS = _mass_arguments(d.dimensionless_mass_definitions(), d.DIMENSIONLESS_COORDINATES["l"],
                                               _LAYOUTS["model"]["dimensionless"].names)
MASSES = f"{', '.join(d.MASS_FUNCTIONS)} = mass_functions({MASS_ARGUMENTS})"
DIMENSIONLESS_MASSES = (f"{', '.join(d.DIMENSIONLESS_MASS_FUNCTIONS)} = "
                        f"dimensionless_mass_functions({DIMENSIONLESS_MASS_ARGUMENTS})")


def _listed(names: tuple[str, ...]) -> str:
    return "[" + ", ".join(n.replace("_prime", "'") for n in names) + "]"


def _forms() -> dict[str, dict]:
    """Unpacking, parameters and docs of each form."""
    return {
        "elliptic": dict(
            unpack=[UNPACK_STATE, f"{PARAMS} = params", MASSES],
            state=f"{_listed(d.STATE)} (SI)",
            params=f"({PARAMS}) (SI)",
            outputs=list(d.ACCELERATIONS),
        ),
        "circular": dict(
            unpack=[UNPACK_CIRCULAR, f"{CIRCULAR_PARAMS} = params", MASSES],
            state=f"{_listed(d.CIRCULAR_STATE)} (SI)",
            params=f"({CIRCULAR_PARAMS}): omega = sqrt(mu / r^3) [rad/s]",
            outputs=list(d.CIRCULAR_ACCELERATIONS),
        ),
        "dimensionless": dict(
            unpack=[UNPACK_DIMENSIONLESS, f"{DIMENSIONLESS_PARAMS} = params", DIMENSIONLESS_MASSES],
            state=f"{_listed(d.DIMENSIONLESS_STATE)} (lam = l/L, ' = d/d(omega t))",
            params=f"({DIMENSIONLESS_PARAMS})",
            outputs=list(d.DIMENSIONLESS_ACCELERATIONS),
        ),
    }


def module_text() -> str:
    """The full text of the generated module."""
    s = d.state_symbols()
    _SEEN.clear()
    parts = [HEADER]
    # Mass functions.
    defs = d.mass_definitions()
    parts.append(_function(
        "mass_functions", MASS_ARGUMENTS,
        "Return ``(m_l, dm_l/dl, I_C, dI_C/dl)`` [kg, kg/m, kg m^2, kg m] for length ``l`` [m].",
        [], [defs[s[n]] for n in d.MASS_FUNCTIONS], list(d.MASS_FUNCTIONS), namespace=False))
    ddefs = d.dimensionless_mass_definitions()
    parts.append(_function(
        "dimensionless_mass_functions", DIMENSIONLESS_MASS_ARGUMENTS,
        "Return ``(m_l/m, d(m_l/m)/d lam, I_C/(m L^2), d(I_C/(m L^2))/d lam)`` for ``lam = l/L``.",
        [], [ddefs[s[n]] for n in d.DIMENSIONLESS_MASS_FUNCTIONS], list(d.DIMENSIONLESS_MASS_FUNCTIONS),
        namespace=False))
    parts.append(_function(
        "reduced_mass", MASS_ARGUMENTS,
        "Return ``m_star = I_C / l**2`` [kg] for length ``l`` [m] (a quadratic in ``l``, no division by it).",
        [], [d.reduced_mass_definition()], ["m_star"], single=True, namespace=False))
    parts.append(_function(
        "dimensionless_reduced_mass", DIMENSIONLESS_MASS_ARGUMENTS,
        "Return ``m_star / m = (I_C / (m L^2)) / lam**2`` for ``lam = l/L``.",
        [], [d.dimensionless_reduced_mass_definition()], ["m_star_bar"], single=True, namespace=False))

    forms = _forms()
    # Paper last: its circular forms are found equal to the others' and written as aliases of them.
    order = ("corrected", "coupled", "paper")
    assert sorted(order) == sorted(d.FORMULATIONS)
    for formulation in order:
        for form, spec in forms.items():
            if formulation == "paper" and form == "elliptic":
                continue  # typed by hand in tethersim.model.paper
            acc = d.accelerations(formulation, form)
            tension_name = "p" if form == "dimensionless" else "P"
            parts.append(_function(
                f"{formulation}_{form}_accelerations", "state, params, tension, ns",
                f"Accelerations of ``{formulation}``, {form} form.\n\n"
                f"state: {spec['state']}\nparams: {spec['params']}\n"
                f"tension: {'p = P / (m omega^2 L)' if form == 'dimensionless' else 'P [N]'}\n"
                f"returns: {', '.join(spec['outputs'])}",
                spec["unpack"] + [f"{tension_name} = tension"],
                [acc[o] for o in spec["outputs"]], spec["outputs"]))
        for form, spec in forms.items():
            torque = d.torque_accelerations(formulation, form)
            torque_name = "M_c_bar" if form == "dimensionless" else "M_c"
            parts.append(_function(
                f"{formulation}_{form}_torque_accelerations", "state, params, torque, ns",
                f"Part of the ``{formulation}`` accelerations ({form}) due to a control torque on the spacecraft.\n\n"
                f"state: {spec['state']}\nparams: {spec['params']}\n"
                f"torque: {'M_c / (m omega^2 L^2)' if form == 'dimensionless' else 'M_c [N m]'}, about +z\n"
                f"returns: {', '.join(spec['outputs'])} (add them to the accelerations)",
                spec["unpack"] + [f"{torque_name} = torque"],
                [torque[o] for o in spec["outputs"]], spec["outputs"]))
        for form, spec in forms.items():
            accel_symbol = "lam_second" if form == "dimensionless" else "l_ddot"
            expr = d.tension_for_length_acceleration(formulation, form)
            out = "p" if form == "dimensionless" else "P"
            parts.append(_function(
                f"{formulation}_{form}_tension_for_length_acceleration",
                f"state, params, {accel_symbol}, ns",
                f"Tension for which the ``{formulation}`` length equation ({form}) gives ``{accel_symbol}``.\n\n"
                f"state: {spec['state']}\nparams: {spec['params']}\nreturns: {out}",
                spec["unpack"], [expr], [out], single=True))
        # Derived outputs on the full state.
        elliptic = forms["elliptic"]
        derived = {
            "first_integral": (d.first_integral(formulation, "elliptic"), "K = dL/d theta_dot [kg m^2/s]"),
            "energy": (d.energy(formulation, "elliptic"), "T + Pi [J]"),
            "tension_power": (d.tension_power(formulation), "sum Q_j q_dot_j of the tension [W] (tension P [N])"),
            "tension_moment": (d.tension_moment(formulation), "Q_alpha, moment of the tension on the spacecraft [N m]"),
            "gravity_gradient_moment": (d.gravity_gradient_moment(formulation), "-dPi/d alpha [N m]"),
        }
        for name, (expr, doc) in derived.items():
            needs_tension = expr.has(lag.P)
            parts.append(_function(
                f"{formulation}_{name}", "state, params, tension, ns" if needs_tension else "state, params, ns",
                f"{doc} of ``{formulation}``.\n\nstate: {elliptic['state']}\nparams: {elliptic['params']}",
                elliptic["unpack"] + (["P = tension"] if needs_tension else []), [expr], [name], single=True))
        jacobi = d.energy(formulation, "circular")
        parts.append(_function(
            f"{formulation}_jacobi_integral", "state, params, ns",
            f"Jacobi integral of ``{formulation}`` on a circular orbit [J] (constants dropped).\n\n"
            f"state: {forms['circular']['state']}\nparams: {forms['circular']['params']}",
            forms["circular"]["unpack"], [jacobi], ["jacobi_integral"], single=True))
    positions = d.positions_orbital()
    parts.append(_function(
        "positions_orbital", "state, params, ns",
        "Spacecraft and end-body positions in the orbital frame [m]: x up the local vertical, y along the motion.\n\n"
        f"state: {forms['elliptic']['state']}\nreturns: x_spacecraft, y_spacecraft, x_end, y_end",
        [UNPACK_STATE, f"{PARAMS} = params"], list(positions.values()), list(positions)))
    return "\n\n".join(parts)


HEADER = '''"""Equations of motion and derived outputs, generated from the Lagrangian. DO NOT EDIT.

Generated by ``python -m tethersim.symbolic.codegen`` from ``tethersim/symbolic/lagrangian.py``
(T, Pi and the generalised forces) and ``tethersim/symbolic/derive.py``; ``make generate``
rewrites it and ``make test`` fails when it is stale. Every function takes a namespace ``ns``
with ``sin``, ``cos`` and ``sqrt`` (math, numpy, heyoka or sympy).
"""

# ruff: noqa
# fmt: off
'''


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if a committed module is stale")
    args = parser.parse_args(argv)
    targets = {TARGET: module_text(), LAYOUTS_TARGET: layouts_text()}
    if args.check:
        stale = [path for path, text in targets.items() if (path.read_text() if path.exists() else "") != text]
        for path in stale:
            print(f"{path} is stale: run `make generate` and commit the result", file=sys.stderr)
        if stale:
            return 1
        print(", ".join(path.name for path in targets) + " up to date")
        return 0
    for path, text in targets.items():
        path.write_text(text)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
