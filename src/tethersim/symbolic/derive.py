"""Equations of motion and derived outputs, derived from the Lagrangian by computer algebra.

Each public function returns plain sympy expressions in the *state symbols*
(``r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot``), the parameter
symbols and the tension ``P``. :mod:`tethersim.symbolic.codegen` turns them into the
committed module ``tethersim/model/_generated.py``; the symbolic tests compare them with an
independent derivation.

Forms
-----
``elliptic``
    The full planar model, with ``r`` and ``theta`` integrated.
``circular``
    The centre of mass on a circular orbit of radius ``r``: ``r_dot = 0``,
    ``theta_dot = omega = sqrt(mu / r^3)``, ``theta_ddot = 0``; the ``r`` and ``theta``
    equations are dropped. Imposing ``theta_ddot = 0`` removes exactly the term by which
    ``coupled`` differs from ``corrected``, so the two coincide on a circular orbit.
``dimensionless``
    The circular form in ``tau = omega t``, ``lambda = l / L`` and the groups of docs/model.md, section 3.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from tethersim.symbolic import lagrangian as lag

__all__ = [
    "ACCELERATIONS",
    "DIMENSIONLESS_PARAMETERS",
    "FORMS",
    "FORMULATIONS",
    "STATE",
    "accelerations",
    "circular_substitution",
    "lagrange_residuals",
    "state_symbols",
]

#: The formulations and the forms of the model (CONVENTIONS.md section 2).
FORMULATIONS = ("paper", "corrected", "coupled")
FORMS = ("elliptic", "circular", "dimensionless")

# The names of the state and of the accelerations of each form, from the coordinates of the
# Lagrangian: each coordinate and its rate, in the order of the coordinates.
STATE = tuple(name for q in lag.COORDINATES for name in (q, f"{q}_dot"))
ACCELERATIONS = tuple(f"{q}_ddot" for q in lag.COORDINATES)
#: The coordinates integrated on a circular orbit: all but those of the orbit.
CIRCULAR_COORDINATES = tuple(q for q in lag.COORDINATES if q not in lag.ORBIT_COORDINATES)
CIRCULAR_STATE = tuple(name for q in CIRCULAR_COORDINATES for name in (q, f"{q}_dot"))
CIRCULAR_ACCELERATIONS = tuple(f"{q}_ddot" for q in CIRCULAR_COORDINATES)
#: The dimensionless coordinate of each circular one (``lam = l / L``; the angles are their own),
#: with derivatives in ``tau = omega t`` written ``_prime`` and ``_second``.
DIMENSIONLESS_COORDINATES = {"l": "lam", "phi": "phi", "alpha": "alpha"}
DIMENSIONLESS_STATE = tuple(name for q in CIRCULAR_COORDINATES
                            for name in (DIMENSIONLESS_COORDINATES[q], f"{DIMENSIONLESS_COORDINATES[q]}_prime"))
DIMENSIONLESS_ACCELERATIONS = tuple(f"{DIMENSIONLESS_COORDINATES[q]}_second" for q in CIRCULAR_COORDINATES)
#: Dimensionless groups: end-body mass and tether mass per reference length over the total
#: mass, j_z = Iz/(m L^2), kappa = (Ix - Iy)/Iz, delta = Delta/L.
DIMENSIONLESS_PARAMETERS = ("m2_bar", "rho_bar", "j_z", "kappa", "delta")


#: Symbols standing for the mass functions and their l-derivatives in the derived equations
#: (dimensional, then dimensionless: m_l = m m_l_bar, I_C = m L^2 F, d/dl = (1/L) d/d lam).
MASS_FUNCTIONS = ("m_l", "dm_l", "I_C", "dI_C")
DIMENSIONLESS_MASS_FUNCTIONS = ("m_l_bar", "dm_l_bar", "F", "dF")


@cache
def state_symbols() -> dict[str, sp.Symbol]:
    """Real symbols for the state, the accelerations, the mass functions and the dimensionless variables."""
    names = STATE + ACCELERATIONS + DIMENSIONLESS_STATE + DIMENSIONLESS_ACCELERATIONS
    names += DIMENSIONLESS_PARAMETERS + ("p",)
    out = {name: sp.Symbol(name, real=True) for name in names}
    for name in ("m_l", "I_C", "m_l_bar", "F"):
        out[name] = sp.Symbol(name, positive=True)
    for name in ("dm_l", "dI_C", "dm_l_bar", "dF"):
        out[name] = sp.Symbol(name, real=True)
    out["r"] = sp.Symbol("r", positive=True)
    out["l"] = sp.Symbol("l", positive=True)
    out["lam"] = sp.Symbol("lam", positive=True)
    for name in ("m2_bar", "j_z"):
        out[name] = sp.Symbol(name, positive=True)
    out["rho_bar"] = sp.Symbol("rho_bar", nonnegative=True)
    out["delta"] = sp.Symbol("delta", nonnegative=True)
    return out


def _to_state(expr: sp.Expr) -> sp.Expr:
    """Replace q(t), q'(t), q''(t) and the mass functions by the state and mass symbols."""
    s = state_symbols()
    subs = {}
    for name in lag.COORDINATES:
        f = lag.q_funcs[name]
        subs[f.diff(lag.t, 2)] = s[f"{name}_ddot"]
    for name in lag.COORDINATES:
        f = lag.q_funcs[name]
        subs[f.diff(lag.t)] = s[f"{name}_dot"]
    expr = expr.subs(subs)
    expr = expr.subs({lag.q_funcs[name]: s[name] for name in lag.COORDINATES}).doit()
    l = s["l"]
    expr = expr.subs({
        sp.Derivative(lag.m_l_func(l), l): s["dm_l"],
        sp.Derivative(lag.I_C_func(l), l): s["dI_C"],
    })
    return expr.subs({lag.m_l_func(l): s["m_l"], lag.I_C_func(l): s["I_C"]})


def mass_definitions() -> dict[sp.Symbol, sp.Expr]:
    """The mass symbols ``m_l, dm_l, I_C, dI_C`` in terms of ``l`` and the parameters."""
    s = state_symbols()
    l = s["l"]
    values = lag.mass_function_values(l)
    return {
        s["m_l"]: values[lag.m_l_func(l)],
        s["dm_l"]: values[sp.Derivative(lag.m_l_func(l), l)],
        s["I_C"]: values[lag.I_C_func(l)],
        s["dI_C"]: values[sp.Derivative(lag.I_C_func(l), l)],
    }


def reduced_mass_definition() -> sp.Expr:
    """``m_star = I_C / l**2`` [kg] in terms of ``l`` and the parameters (a quadratic in ``l``).

    The tension laws scale with it; written out, it costs the integrator no division.
    """
    s = state_symbols()
    l = s["l"]
    value = sp.expand(sp.cancel(mass_definitions()[s["I_C"]] / l**2))
    if value.free_symbols & {l} and sp.Poly(value, l).degree() != 2:
        raise AssertionError(f"m_star is not a quadratic in l: {value}")
    return sp.collect(value, l)


def explicit(expr: sp.Expr) -> sp.Expr:
    """Replace the mass symbols by their definitions (for comparisons with other derivations)."""
    return expr.subs(mass_definitions())


def lagrange_residuals(model: lag.Lagrangian) -> dict[str, sp.Expr]:
    """``d/dt dL/dq_dot - dL/dq - Q`` for each coordinate, in state symbols."""
    L = model.kinetic - model.potential
    out = {}
    for name in lag.COORDINATES:
        q = lag.q_funcs[name]
        q_dot = q.diff(lag.t)
        residual = sp.diff(L, q_dot).diff(lag.t) - sp.diff(L, q) - model.forces[name]
        out[name] = sp.expand(_to_state(residual))
    return out


def _solve_one(equation: sp.Expr, unknown: sp.Symbol) -> sp.Expr:
    """Solve an equation linear in one unknown; it must contain no other acceleration."""
    equation = sp.expand(equation)
    coefficient = equation.coeff(unknown)
    rest = sp.expand(equation - coefficient * unknown)
    others = _acceleration_symbols() - {unknown}
    if rest.has(unknown) or coefficient.has(*others) or rest.has(*others):
        raise AssertionError(f"the equation for {unknown} is not decoupled")
    return -rest / sp.factor(coefficient)


@cache
def _acceleration_symbols() -> frozenset[sp.Symbol]:
    s = state_symbols()
    return frozenset([s[a] for a in ACCELERATIONS] + [sp.Symbol("psi2_ddot", real=True), sp.Symbol("psi3_ddot", real=True)])


def _solve(res: dict[str, sp.Expr], orbit_equation: sp.Expr | None) -> dict[str, sp.Expr]:
    """Accelerations from the Lagrange residuals, solved in absolute angles.

    In ``psi2 = theta + phi`` (the tether's absolute angle) and ``psi3 = theta + phi +
    alpha`` (the body's) the mass matrix is diagonal, ``diag(m r^2, I_C, Iz)``: the
    residual combinations ``res_phi - res_alpha`` and ``res_alpha`` are the Lagrange
    equations of ``psi2`` and ``psi3`` (chain rule), each with one acceleration, and
    ``orbit_equation`` (``res_theta - res_phi``, or assumption (16)) has ``theta_ddot``
    alone. Then ``phi_ddot = psi2_ddot - theta_ddot``, ``alpha_ddot = psi3_ddot - psi2_ddot``.
    Without ``orbit_equation`` (a circular orbit) ``theta_ddot = 0``. ``r`` and ``l`` are
    already decoupled (``T`` has no cross terms with them).
    """
    s = state_symbols()
    psi2, psi3 = sp.Symbol("psi2_ddot", real=True), sp.Symbol("psi3_ddot", real=True)
    theta_ddot = s["theta_ddot"] if orbit_equation is not None else sp.S.Zero
    absolute = {s["phi_ddot"]: psi2 - theta_ddot, s["alpha_ddot"]: psi3 - psi2}
    out = {}
    if "r" in res:
        out["r_ddot"] = _solve_one(res["r"], s["r_ddot"])
    out["l_ddot"] = _solve_one(res["l"], s["l_ddot"])
    psi2_ddot = _solve_one((res["phi"] - res["alpha"]).subs(absolute), psi2)
    psi3_ddot = _solve_one(res["alpha"].subs(absolute), psi3)
    if orbit_equation is not None:
        out["theta_ddot"] = theta_ddot = _solve_one(orbit_equation, s["theta_ddot"])
    out["phi_ddot"] = psi2_ddot - theta_ddot
    out["alpha_ddot"] = psi3_ddot - psi2_ddot
    return out


def _tidy(expr: sp.Expr) -> sp.Expr:
    """A compact form: cancel the rational function, then collect over its denominator."""
    numerator, denominator = sp.fraction(sp.cancel(sp.together(expr)))
    return sp.collect(sp.expand(numerator), [sp.Symbol("P", real=True)]) / sp.factor(denominator)


def _physical_or_paper(formulation: str) -> lag.Lagrangian:
    return lag.paper_lagrangian() if formulation == "paper" else lag.physical_lagrangian()


@cache
def elliptic_accelerations(formulation: str) -> dict[str, sp.Expr]:
    """Accelerations ``(r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot)`` for ``corrected`` or ``coupled``.

    ``coupled`` solves the exact Lagrange equations. ``corrected`` replaces the theta
    equation by assumption (16) of the paper, ``d/dt (m r^2 theta_dot) = 0``, which drops
    the libration torque on the orbit, and solves the others with it.
    """
    if formulation not in ("corrected", "coupled"):
        raise ValueError(f"no derivation for formulation {formulation!r}")
    res = lagrange_residuals(lag.physical_lagrangian())
    orbit = _assumption_16() if formulation == "corrected" else res["theta"] - res["phi"]
    sol = _solve(res, orbit)
    return {a: sol[a] for a in ACCELERATIONS}


def _assumption_16() -> sp.Expr:
    """The orbit equation under assumption (16): ``d/dt (m r^2 theta_dot) = 0``."""
    s = state_symbols()
    m = lag.m1_0 + lag.m2
    return m * s["r"] ** 2 * s["theta_ddot"] + 2 * m * s["r"] * s["r_dot"] * s["theta_dot"]


OMEGA = sp.Symbol("omega", positive=True)
#: The control torque in units of ``m omega^2 L^2`` (dimensionless form).
DIMENSIONLESS_TORQUE = sp.Symbol("M_c_bar", real=True)


def circular_substitution() -> dict[sp.Symbol, sp.Expr]:
    """Substitution that puts the centre of mass on a circular orbit of radius ``r``.

    ``r_dot = 0``, ``theta_dot = omega``, ``theta_ddot = r_ddot = 0`` and
    ``mu = omega^2 r^3``: the circular model depends on the orbit through ``omega`` only.
    """
    s = state_symbols()
    return {s["r_dot"]: 0, s["theta_dot"]: OMEGA, s["theta_ddot"]: 0, s["r_ddot"]: 0,
            lag.mu: OMEGA**2 * s["r"] ** 3}


@cache
def circular_accelerations(formulation: str) -> dict[str, sp.Expr]:
    """Accelerations ``(l_ddot, phi_ddot, alpha_ddot)`` on a circular orbit of radius ``r``.

    ``corrected`` and ``coupled``: the ``l``, ``phi`` and ``alpha`` Lagrange equations under
    :func:`circular_substitution`. ``paper``: the paper's equations under the same
    substitution, from :func:`paper_equations_from_lagrangian`, which the symbolic tests
    prove equal to the typed printed model.
    """
    sub = circular_substitution()
    if formulation == "paper":
        acc = paper_equations_from_lagrangian()
        return {a: acc[a].subs(sub) for a in CIRCULAR_ACCELERATIONS}
    res = lagrange_residuals(lag.physical_lagrangian())
    sol = _solve({name: sp.expand(res[name].subs(sub)) for name in ("l", "phi", "alpha")}, None)
    return {a: sol[a] for a in CIRCULAR_ACCELERATIONS}


def dimensionless_substitution() -> tuple[dict[sp.Symbol, sp.Expr], dict[str, sp.Expr]]:
    """The scaling of docs/model.md, section 3 and the factors that scale each acceleration.

    Returns
    -------
    substitution : dict
        Dimensional symbols in terms of dimensionless ones and the scales ``m``, ``L``, ``r``.
    scale : dict
        For each circular acceleration, the factor by which it is divided to become the
        dimensionless second derivative (``omega^2 L`` for ``l_ddot``, ``omega^2`` for angles).
    """
    s = state_symbols()
    m_total, L_ref = sp.symbols("m_total L_ref", positive=True)
    omega = OMEGA
    sub = {
        lag.m1_0: m_total * (1 - s["m2_bar"]),
        lag.m2: m_total * s["m2_bar"],
        lag.rho: m_total * s["rho_bar"] / L_ref,
        lag.Iz: m_total * L_ref**2 * s["j_z"],
        lag.Ix: lag.Iy + s["kappa"] * m_total * L_ref**2 * s["j_z"],
        lag.Delta: s["delta"] * L_ref,
        lag.P: m_total * omega**2 * L_ref * s["p"],
        lag.M_c: m_total * omega**2 * L_ref**2 * DIMENSIONLESS_TORQUE,
        s["l"]: L_ref * s["lam"],
        s["l_dot"]: omega * L_ref * s["lam_prime"],
        s["phi_dot"]: omega * s["phi_prime"],
        s["alpha_dot"]: omega * s["alpha_prime"],
        s["m_l"]: m_total * s["m_l_bar"],
        s["dm_l"]: m_total / L_ref * s["dm_l_bar"],
        s["I_C"]: m_total * L_ref**2 * s["F"],
        s["dI_C"]: m_total * L_ref * s["dF"],
    }
    scale = {"l_ddot": omega**2 * L_ref, "phi_ddot": omega**2, "alpha_ddot": omega**2}
    return sub, scale


@cache
def dimensionless_accelerations(formulation: str) -> dict[str, sp.Expr]:
    """Second derivatives ``(lam'', phi'', alpha'')`` in ``tau = omega t``.

    Obtained from :func:`circular_accelerations` by the substitution of
    :func:`dimensionless_substitution`; the result is checked to depend on the
    dimensionless groups only.
    """
    s = state_symbols()
    sub, scale = dimensionless_substitution()
    acc = circular_accelerations(formulation)
    names = dict(zip(CIRCULAR_ACCELERATIONS, DIMENSIONLESS_ACCELERATIONS))
    out = {}
    allowed = {s[n] for n in DIMENSIONLESS_STATE + DIMENSIONLESS_PARAMETERS + DIMENSIONLESS_MASS_FUNCTIONS + ("p",)}
    allowed.add(DIMENSIONLESS_TORQUE)
    for key, expr in acc.items():
        scaled = _tidy(expr.subs(sub, simultaneous=True) / scale[key])
        extra = scaled.free_symbols - allowed
        if extra:
            raise AssertionError(f"dimensionless {key} still depends on {sorted(map(str, extra))}")
        out[names[key]] = scaled
    return out


def dimensionless_mass_definitions() -> dict[sp.Symbol, sp.Expr]:
    """``m_l_bar, dm_l_bar, F, dF`` in terms of ``lam`` and the dimensionless groups."""
    s = state_symbols()
    sub, _ = dimensionless_substitution()
    m_total, L_ref = sp.symbols("m_total L_ref", positive=True)
    defs = mass_definitions()
    scale = {"m_l_bar": m_total, "dm_l_bar": m_total / L_ref, "F": m_total * L_ref**2, "dF": m_total * L_ref}
    dimensional = {"m_l_bar": "m_l", "dm_l_bar": "dm_l", "F": "I_C", "dF": "dI_C"}
    out = {}
    allowed = {s["lam"]} | {s[n] for n in DIMENSIONLESS_PARAMETERS}
    for name, dim in dimensional.items():
        value = sp.factor(sp.cancel(defs[s[dim]].subs(sub, simultaneous=True) / scale[name]))
        extra = value.free_symbols - allowed
        if extra:
            raise AssertionError(f"{name} still depends on {sorted(map(str, extra))}")
        out[s[name]] = value
    return out


def dimensionless_reduced_mass_definition() -> sp.Expr:
    """``m_star / m = F / lam**2`` in terms of ``lam`` and the dimensionless groups."""
    s = state_symbols()
    lam = s["lam"]
    value = sp.expand(sp.cancel(dimensionless_mass_definitions()[s["F"]] / lam**2))
    return sp.collect(value, lam)


def paper_elliptic_accelerations() -> dict[str, sp.Expr]:
    """The typed printed equations (21) evaluated on sympy symbols (see ``tethersim.model.paper``)."""
    from tethersim.model import paper

    s = state_symbols()
    state = [s[n] for n in STATE]
    params = [getattr(lag, n) for n in lag.PARAMETERS]
    values = paper.accelerations(state, params, lag.P, sp)
    return dict(zip(ACCELERATIONS, (sp.sympify(v) for v in values)))


@cache
def paper_equations_from_lagrangian() -> dict[str, sp.Expr]:
    """An independent route to ``paper``: its Lagrangian, assumption (16), and the doubled term.

    The printed length equation (20) has ``dI_C/dl [...]`` where the Lagrangian gives
    ``1/2 dI_C/dl [...]``; that is the one non-Lagrangian difference and is added here as
    the extra term ``+1/2 dI_C/dl [(theta_dot + phi_dot)^2 - mu/r^3 (1 - 3 cos^2 phi)] / m_l``.
    The printed r equation also lacks the ``2 Iy - Ix - Iz`` term, which
    :func:`tethersim.symbolic.lagrangian.paper_lagrangian` already omits.
    """
    sol = _solve(lagrange_residuals(lag.paper_lagrangian()), _assumption_16())
    out = {a: sol[a] for a in ACCELERATIONS}
    out["l_ddot"] = out["l_ddot"] + paper_length_excess()
    return out


def paper_length_excess() -> sp.Expr:
    """The term by which the printed ``l_ddot`` exceeds the Lagrangian one (docs/model.md, section 3)."""
    s = state_symbols()
    bracket = (s["theta_dot"] + s["phi_dot"]) ** 2 - lag.mu / s["r"] ** 3 * (1 - 3 * sp.cos(s["phi"]) ** 2)
    return sp.Rational(1, 2) * s["dI_C"] * bracket / s["m_l"]


def _accelerations_with_torque(formulation: str, form: str) -> dict[str, sp.Expr]:
    if form == "elliptic":
        if formulation == "paper":
            typed = paper_elliptic_accelerations()
            torque = paper_equations_from_lagrangian()
            return {a: typed[a] + sp.diff(torque[a], lag.M_c) * lag.M_c for a in ACCELERATIONS}
        return elliptic_accelerations(formulation)
    if form == "circular":
        return circular_accelerations(formulation)
    if form == "dimensionless":
        return dimensionless_accelerations(formulation)
    raise ValueError(f"unknown form {form!r}")


def accelerations(formulation: str, form: str) -> dict[str, sp.Expr]:
    """Accelerations of a formulation (``paper``, ``corrected``, ``coupled``) in a form,
    without control torque (``M_c = 0``; see :func:`torque_accelerations`)."""
    torque = DIMENSIONLESS_TORQUE if form == "dimensionless" else lag.M_c
    return {k: v.subs(torque, 0) for k, v in _accelerations_with_torque(formulation, form).items()}


@cache
def torque_accelerations(formulation: str, form: str) -> dict[str, sp.Expr]:
    """The part of each acceleration due to the control torque ``M_c`` on the spacecraft.

    The generalised forces are linear in ``M_c`` and the accelerations are linear in the
    forces, so the accelerations with control are ``accelerations + torque_accelerations``;
    this is checked here. For ``paper`` the printed equations have no control torque, and its
    response is that of the paper's Lagrangian. In the dimensionless form the torque is
    ``M_c_bar = M_c / (m omega^2 L^2)``.
    """
    torque = DIMENSIONLESS_TORQUE if form == "dimensionless" else lag.M_c
    out = {}
    for key, expr in _accelerations_with_torque(formulation, form).items():
        coefficient = sp.simplify(sp.diff(expr, torque))
        if coefficient.has(torque) or coefficient.has(lag.P):
            raise AssertionError(f"{key} is not linear in the control torque")
        out[key] = coefficient * torque
    return out


# ---------------------------------------------------------------------------------------
# Derived outputs


def tension_for_length_acceleration(formulation: str, form: str) -> sp.Expr:
    """The tension ``P`` for which the length equation gives a prescribed ``l_ddot``.

    ``l_ddot`` is linear in ``P``; solving it for ``P`` is how a length programme sets the
    tension. In the elliptic and circular forms the result is in terms of the symbol
    ``l_ddot``; in the dimensionless form ``p`` in terms of ``lam_second``.
    """
    s = state_symbols()
    acc = accelerations(formulation, form)
    if form == "dimensionless":
        sol = sp.solve(sp.Eq(s["lam_second"], acc["lam_second"]), s["p"])
    else:
        sol = sp.solve(sp.Eq(s["l_ddot"], acc["l_ddot"]), lag.P)
    (expr,) = sol
    return sp.simplify(expr)


def _energies_in_state(formulation: str) -> tuple[sp.Expr, sp.Expr]:
    model = _physical_or_paper(formulation)
    return _to_state(model.kinetic), _to_state(model.potential)


def first_integral(formulation: str, form: str) -> sp.Expr:
    """The cyclic-coordinate integral ``K = dL/d theta_dot`` [kg m^2/s] (circular: with theta_dot = omega)."""
    s = state_symbols()
    T, _ = _energies_in_state(formulation)
    K = sp.diff(T, s["theta_dot"])
    if form == "circular":
        K = K.subs(circular_substitution())
    return sp.simplify(K)


def energy(formulation: str, form: str) -> sp.Expr:
    """``T + Pi`` [J] on the elliptic form; the Jacobi integral on the circular form.

    On a circular orbit the Lagrangian ``L_c(q, q_dot)`` with ``theta = omega t`` does not
    depend on time, and ``h = sum q_dot dL_c/dq_dot - L_c`` is its energy integral; the
    terms that do not depend on the state (``-m r^2 omega^2/2 - mu m / r`` and the
    like) are dropped, so that ``h`` is zero for a point-like system at rest in the orbital frame. Its rate, like that of ``T + Pi``, is the power
    of the generalised forces.
    """
    s = state_symbols()
    T, Pi = _energies_in_state(formulation)
    if form == "elliptic":
        return T + Pi
    sub = circular_substitution()
    L_c = (T - Pi).subs(sub)
    rates = [s[f"{q}_dot"] for q in CIRCULAR_COORDINATES]
    h = sp.expand(sum(v * sp.diff(L_c, v) for v in rates) - L_c)
    variables = [s[n] for n in CIRCULAR_STATE]
    constant, _ = h.as_independent(*variables, as_Add=True)
    return h - constant


def tension_power(formulation: str) -> sp.Expr:
    """Power of the generalised forces of the tension, ``sum Q_j q_dot_j`` [W]."""
    s = state_symbols()
    model = _physical_or_paper(formulation)
    power = sum(_to_state(model.forces[n]) * s[f"{n}_dot"] for n in lag.COORDINATES)
    return sp.expand(power).subs(lag.M_c, 0)


def tension_moment(formulation: str) -> sp.Expr:
    """Moment of the tension on the spacecraft about its centre of mass, ``Q_alpha`` [N m]."""
    return _to_state(_physical_or_paper(formulation).forces["alpha"]).subs(lag.M_c, 0)


def gravity_gradient_moment(formulation: str) -> sp.Expr:
    """Gravity-gradient moment on the spacecraft, ``-dPi/d alpha`` [N m]."""
    s = state_symbols()
    _, Pi = _energies_in_state(formulation)
    return sp.simplify(-sp.diff(Pi, s["alpha"]))


def positions_orbital() -> dict[str, sp.Expr]:
    """Spacecraft and end-body positions in the orbital frame centred at the system centre of mass.

    Frame: ``x`` along the local vertical, away from the planet; ``y`` along the orbital
    motion. The tether direction from the end body to the spacecraft is
    ``(cos phi, sin phi)``; the spacecraft sits at ``r1 = (m2 + m_t/2) l / m`` from C
    and the end body at ``r2 = (m1 + m_t/2) l / m`` on the other side (eq. 6 of the paper).
    """
    s = state_symbols()
    m = lag.m1_0 + lag.m2
    m_t = lag.rho * s["l"]
    m1 = lag.m1_0 - m_t
    r1 = (lag.m2 + m_t / 2) * s["l"] / m
    r2 = (m1 + m_t / 2) * s["l"] / m
    c, sn = sp.cos(s["phi"]), sp.sin(s["phi"])
    return {
        "x_spacecraft_orbital": r1 * c,
        "y_spacecraft_orbital": r1 * sn,
        "x_end_orbital": -r2 * c,
        "y_end_orbital": -r2 * sn,
    }
