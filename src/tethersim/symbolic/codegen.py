"""Write the derived equations to ``tethersim/model/_generated.py``.

Usage::

    python -m tethersim.symbolic.codegen          # rewrite the generated module
    python -m tethersim.symbolic.codegen --check  # exit 1 if the committed module is stale

Each generated function takes a namespace ``ns`` providing ``sin``, ``cos`` and ``sqrt``
(``math``, ``numpy``, ``heyoka`` or ``sympy``), so that the same code is the right-hand side
of the compiled Taylor integrator, of the scipy fallback, the vectorised output
computation and, in the tests, a symbolic expression again.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

import sympy as sp
from sympy.printing.str import StrPrinter

from tethersim.symbolic import derive as d
from tethersim.symbolic import lagrangian as lag

TARGET = Path(__file__).resolve().parent.parent / "model" / "_generated.py"

PARAMS = ", ".join(lag.PARAMETERS)
CIRCULAR_PARAMS = ", ".join(lag.PARAMETERS[:-1] + ("omega",))
DIMENSIONLESS_PARAMS = ", ".join(d.DIMENSIONLESS_PARAMETERS)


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


UNPACK_STATE = "r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot = state"
UNPACK_CIRCULAR = "l, l_dot, phi, phi_dot, alpha, alpha_dot = state"
UNPACK_DIMENSIONLESS = "lam, lam_prime, phi, phi_prime, alpha, alpha_prime = state"
MASSES = "m_l, dm_l, I_C, dI_C = mass_functions(l, m1_0, m2, rho)"
DIMENSIONLESS_MASSES = "m_l_bar, dm_l_bar, F, dF = dimensionless_mass_functions(lam, m2_bar, rho_bar)"


def _forms() -> dict[str, dict]:
    """Unpacking, parameters and docs of each form."""
    return {
        "elliptic": dict(
            unpack=[UNPACK_STATE, f"{PARAMS} = params", MASSES],
            state="[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot] (SI)",
            params=f"({PARAMS}) (SI)",
            outputs=list(d.ACCELERATIONS),
        ),
        "circular": dict(
            unpack=[UNPACK_CIRCULAR, f"{CIRCULAR_PARAMS} = params", MASSES],
            state="[l, l_dot, phi, phi_dot, alpha, alpha_dot] (SI)",
            params=f"({CIRCULAR_PARAMS}): omega = sqrt(mu / r^3) [rad/s]",
            outputs=list(d.CIRCULAR_ACCELERATIONS),
        ),
        "dimensionless": dict(
            unpack=[UNPACK_DIMENSIONLESS, f"{DIMENSIONLESS_PARAMS} = params", DIMENSIONLESS_MASSES],
            state="[lam, lam', phi, phi', alpha, alpha'] (lam = l/L, ' = d/d(omega t))",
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
        "mass_functions", "l, m1_0, m2, rho",
        "Return ``(m_l, dm_l/dl, I_C, dI_C/dl)`` [kg, kg/m, kg m^2, kg m] for length ``l`` [m].",
        [], [defs[s[n]] for n in d.MASS_FUNCTIONS], list(d.MASS_FUNCTIONS), namespace=False))
    ddefs = d.dimensionless_mass_definitions()
    parts.append(_function(
        "dimensionless_mass_functions", "lam, m2_bar, rho_bar",
        "Return ``(m_l/m, d(m_l/m)/d lam, I_C/(m L^2), d(I_C/(m L^2))/d lam)`` for ``lam = l/L``.",
        [], [ddefs[s[n]] for n in d.DIMENSIONLESS_MASS_FUNCTIONS], list(d.DIMENSIONLESS_MASS_FUNCTIONS),
        namespace=False))
    parts.append(_function(
        "reduced_mass", "l, m1_0, m2, rho",
        "Return ``m_star = I_C / l**2`` [kg] for length ``l`` [m] (a quadratic in ``l``, no division by it).",
        [], [d.reduced_mass_definition()], ["m_star"], single=True, namespace=False))
    parts.append(_function(
        "dimensionless_reduced_mass", "lam, m2_bar, rho_bar",
        "Return ``m_star / m = (I_C / (m L^2)) / lam**2`` for ``lam = l/L``.",
        [], [d.dimensionless_reduced_mass_definition()], ["m_star_bar"], single=True, namespace=False))

    forms = _forms()
    for formulation in ("corrected", "coupled", "paper"):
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
    parser.add_argument("--check", action="store_true", help="fail if the committed module is stale")
    args = parser.parse_args(argv)
    text = module_text()
    if args.check:
        current = TARGET.read_text() if TARGET.exists() else ""
        if current != text:
            print(f"{TARGET} is stale: run `make generate` and commit the result", file=sys.stderr)
            return 1
        print(f"{TARGET.name} is up to date")
        return 0
    TARGET.write_text(text)
    print(f"wrote {TARGET}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
