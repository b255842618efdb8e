"""The generated equations against independent derivations.

Three independent routes are compared with the committed generated code:

1. a Lagrangian written again here from the paper's definitions (I_C from eq. 6 as the sum
   over the two points and the tether segment, not the reduced-mass form of eq. 7), turned
   into equations by sympy's ``euler_equations`` (not by our derivation code);
2. the equations as written out in docs/model.md (section 3), typed here;
3. for ``paper``: the Lagrangian with the three differences of docs/model.md, section 5, against the equations
   typed from the printed (21).

Expressions are compared by evaluation at random points in 40-digit arithmetic; two
different rational functions of these variables differ at a random point by O(1), while
the same one agrees to the double-precision rounding of the generated constants.
"""

from __future__ import annotations

import random
from types import SimpleNamespace

import mpmath
import pytest
import sympy as sp
from sympy.calculus.euler import euler_equations

from tethersim.model import _generated as gen
from tethersim.model import equations, paper
from tethersim.symbolic import derive

mpmath.mp.dps = 40
MP = SimpleNamespace(sin=mpmath.sin, cos=mpmath.cos, sqrt=mpmath.sqrt)
N_POINTS = 4
RELATIVE = 1e-12

t = sp.Symbol("t")
r, theta, l, phi, alpha = (sp.Function(n)(t) for n in ("r", "theta", "l", "phi", "alpha"))
m1_0, m2, rho, Ix, Iy, Iz, Delta, mu, P = sp.symbols("m1_0 m2 rho Ix Iy Iz Delta mu P", positive=True)
M_c = sp.Symbol("M_c", real=True)  # control torque on the spacecraft about +z [N m]
COORDS = (r, theta, l, phi, alpha)


def independent_lagrangian(formulation: str, torque: bool = False) -> tuple[sp.Expr, dict[sp.Expr, sp.Expr], sp.Expr, sp.Expr]:
    """L = T - Pi, the generalised forces, I_C and m_l, written from the paper's eq. 2-13 and docs/model.md.

    With ``torque``, a control couple ``M_c`` on the spacecraft: the body's absolute angle is
    ``theta + phi + alpha`` (that is the angle of its kinetic term), so the couple's virtual work
    ``M_c d(theta + phi + alpha)`` adds ``M_c`` to the forces of theta, phi and alpha.
    """
    m = m1_0 + m2
    m_t = rho * l
    m1 = m1_0 - m_t
    r1 = (m2 + m_t / 2) * l / m  # eq. 6: distance from C to the spacecraft
    r2 = (m1 + m_t / 2) * l / m  # distance from C to the end body
    I_C = m1 * r1**2 + m2 * r2**2 + rho / 3 * (r1**3 + r2**3)
    m_l = m1 * (m2 + m_t) / m  # eq. 3
    w_t = sp.diff(theta, t) + sp.diff(phi, t)
    T = (m * (sp.diff(r, t) ** 2 + r**2 * sp.diff(theta, t) ** 2) + m_l * sp.diff(l, t) ** 2
         + I_C * w_t**2 + Iz * (w_t + sp.diff(alpha, t)) ** 2) / 2
    body_angle = alpha if formulation == "paper" else phi + alpha
    Pi = -mu * m / r + mu * I_C * (1 - 3 * sp.cos(phi) ** 2) / (2 * r**3) \
        + 3 * mu * (Ix - Iy) * sp.cos(body_angle) ** 2 / (2 * r**3)
    if formulation != "paper":
        Pi += mu * (2 * Iy - Ix - Iz) / (2 * r**3)
    moment_angle = alpha - phi if formulation == "paper" else alpha
    Q = {r: 0, theta: 0, l: -P, phi: 0, alpha: -P * Delta * sp.sin(moment_angle)}
    if torque:
        for q in (theta, phi, alpha):
            Q[q] = Q[q] + M_c
    return T - Pi, Q, I_C, m_l


def independent_residuals(formulation: str, torque: bool = False) -> list[sp.Expr]:
    """Euler-Lagrange residuals (with assumption (16) unless ``coupled``), in state and acceleration symbols.

    Each residual is linear in the accelerations; the accelerations are solved for
    numerically at each test point (a symbolic solve of these expressions is slow).
    """
    L, Q, I_C, m_l = independent_lagrangian(formulation, torque)
    eqs = euler_equations(L, list(COORDS), t)
    residual = {q: eq.lhs + Q[q] for q, eq in zip(COORDS, eqs)}  # dL/dq - d/dt dL/dq_dot + Q = 0
    if formulation != "coupled":
        residual[theta] = sp.diff(theta, t, 2) + 2 * sp.diff(r, t) * sp.diff(theta, t) / r
    if formulation == "paper":  # the printed length equation (20) doubles the dI_C/dl term
        x = sp.Symbol("x")
        dI_C = sp.diff(I_C.subs(l, x), x).subs(x, l)
        bracket = (sp.diff(theta, t) + sp.diff(phi, t)) ** 2 - mu / r**3 * (1 - 3 * sp.cos(phi) ** 2)
        # residual of l: -m_l (l_ddot - rhs); adding m_l * excess shifts l_ddot by +excess
        residual[l] = residual[l] + dI_C * bracket / 2
    return [residual[q].subs(_state_subs()) for q in COORDS]


_RESIDUALS: dict[tuple[str, bool], list[sp.Expr]] = {}


def independent_accelerations_at(formulation: str, point: dict[str, float], torque: bool = False) -> dict[str, mpmath.mpf]:
    """Accelerations of the independent derivation at a point, solved in 40 digits."""
    if (formulation, torque) not in _RESIDUALS:
        _RESIDUALS[formulation, torque] = independent_residuals(formulation, torque)
    s = derive.state_symbols()
    acc = [s[a] for a in derive.ACCELERATIONS]
    rows, rhs = [], []
    for residual in _RESIDUALS[formulation, torque]:
        values = {sym: sp.Float(mpmath.mpf(point[sym.name]), 40) for sym in residual.free_symbols if sym not in acc}
        linear = sp.expand(residual.subs(values))
        rows.append([mpmath.mpf(sp.N(linear.coeff(a), 40)) for a in acc])
        rhs.append(-mpmath.mpf(sp.N(linear.subs({a: 0 for a in acc}), 40)))
    solution = mpmath.lu_solve(mpmath.matrix(rows), mpmath.matrix(rhs))
    return dict(zip(derive.ACCELERATIONS, solution))


def _state_subs(inverse: bool = False) -> dict:
    s = derive.state_symbols()
    pairs = {}
    for q, name in zip(COORDS, ("r", "theta", "l", "phi", "alpha")):
        pairs[sp.diff(q, t, 2)] = s[f"{name}_ddot"]
        pairs[sp.diff(q, t)] = s[f"{name}_dot"]
    for q, name in zip(COORDS, ("r", "theta", "l", "phi", "alpha")):
        pairs[q] = s[name]
    if inverse:
        return {v: k for k, v in pairs.items()}
    return pairs


def random_point(seed: int) -> dict[str, float]:
    """A physically plausible random state and parameter set."""
    rng = random.Random(seed)
    radius = 6.6e6 + rng.uniform(0, 5e5)
    omega = (3.986004418e14 / radius**3) ** 0.5
    return dict(
        m1_0=rng.uniform(500, 8000), m2=rng.uniform(5, 500), rho=rng.uniform(0, 5e-3),
        Ix=rng.uniform(1000, 3000), Iy=rng.uniform(3000, 9000), Iz=rng.uniform(6000, 11000),
        Delta=rng.uniform(0, 3), mu=3.986004418e14, P=rng.uniform(-5, 50),
        r=radius, r_dot=rng.uniform(-50, 50), theta=rng.uniform(0, 6), theta_dot=omega * rng.uniform(0.95, 1.05),
        l=rng.uniform(100, 40e3), l_dot=rng.uniform(-10, 10), phi=rng.uniform(-1.2, 1.2),
        phi_dot=omega * rng.uniform(-1, 1), alpha=rng.uniform(-1, 1), alpha_dot=rng.uniform(-0.01, 0.01),
    )


def evaluate_symbolic(expr: sp.Expr, point: dict[str, float]) -> mpmath.mpf:
    """Value of an expression (in q(t) and derivatives, or in state symbols) at a point, 40 digits."""
    expr = expr.subs(_state_subs())
    values = {sym: sp.Float(mpmath.mpf(point[sym.name]), 40) for sym in expr.free_symbols}
    return mpmath.mpf(sp.N(expr.subs(values), 40))


def _state(point: dict[str, float], names: tuple[str, ...]) -> list[mpmath.mpf]:
    return [mpmath.mpf(point[n]) for n in names]


PARAMS = ("m1_0", "m2", "rho", "Ix", "Iy", "Iz", "Delta", "mu")


def generated_elliptic(formulation: str, point: dict[str, float]) -> dict[str, mpmath.mpf]:
    acc = equations(formulation, "elliptic").accelerations(
        _state(point, derive.STATE), _state(point, PARAMS), mpmath.mpf(point["P"]), MP)
    return dict(zip(derive.ACCELERATIONS, acc))


def assert_close(actual: mpmath.mpf, expected: mpmath.mpf, what: str) -> None:
    scale = max(abs(expected), mpmath.mpf("1e-30"))
    assert abs(actual - expected) <= RELATIVE * scale, f"{what}: {actual} != {expected}"


@pytest.mark.parametrize("seed", range(N_POINTS))
@pytest.mark.parametrize("formulation", ["corrected", "coupled", "paper"])
def test_elliptic_equations_equal_independent_euler_lagrange(formulation: str, seed: int) -> None:
    point = random_point(seed)
    expected = independent_accelerations_at(formulation, point)
    actual = generated_elliptic(formulation, point)
    for name in derive.ACCELERATIONS:
        assert_close(actual[name], expected[name], f"{formulation} {name}")


@pytest.mark.parametrize("seed", range(2))
@pytest.mark.parametrize("formulation", ["corrected", "coupled"])
def test_control_torque_response_equals_independent_euler_lagrange(formulation: str, seed: int) -> None:
    # The generated accelerations plus the generated torque part, against Euler-Lagrange with
    # the couple's generalised forces, at a torque of a few N m.
    point = random_point(seed) | {"M_c": random.Random(100 + seed).uniform(-3.0, 3.0)}
    expected = independent_accelerations_at(formulation, point, torque=True)
    eq = equations(formulation, "elliptic")
    state, params = _state(point, derive.STATE), _state(point, PARAMS)
    base = eq.accelerations(state, params, mpmath.mpf(point["P"]), MP)
    extra = getattr(gen, f"{formulation}_elliptic_torque_accelerations")(state, params, mpmath.mpf(point["M_c"]), MP)
    for name, a, b in zip(derive.ACCELERATIONS, base, extra):
        assert_close(a + b, expected[name], f"{formulation} {name} with torque")


@pytest.mark.parametrize("formulation", ["corrected", "coupled", "paper"])
def test_control_torque_moves_only_the_spacecraft_angle(formulation: str) -> None:
    # A pure couple on the body changes only alpha_ddot, by M_c / Iz (the absolute-angle form of docs/model.md, section 2).
    torque = derive.torque_accelerations(formulation, "elliptic")
    expected = {name: 0 for name in derive.ACCELERATIONS} | {"alpha_ddot": derive.lag.M_c / derive.lag.Iz}
    assert {name: sp.simplify(torque[name]) for name in derive.ACCELERATIONS} == expected


def spec_equations(formulation: str, point: dict[str, float]) -> dict[str, mpmath.mpf]:
    """The equations of docs/model.md, section 3, typed from its text."""
    p = {k: mpmath.mpf(v) for k, v in point.items()}
    sin, cos = mpmath.sin, mpmath.cos
    m = p["m1_0"] + p["m2"]
    m_t = p["rho"] * p["l"]
    m1 = p["m1_0"] - m_t
    m_l = m1 * (p["m2"] + m_t) / m
    m_star = (2 * m1 + m_t) * (2 * p["m2"] + m_t) / (4 * m) - m_t / 6
    I_C = m_star * p["l"] ** 2
    dI_C = mpmath.diff(lambda x: ((2 * (p["m1_0"] - p["rho"] * x) + p["rho"] * x) * (2 * p["m2"] + p["rho"] * x) / (4 * m) - p["rho"] * x / 6) * x**2, p["l"])
    dm_l = mpmath.diff(lambda x: (p["m1_0"] - p["rho"] * x) * (p["m2"] + p["rho"] * x) / m, p["l"])
    r_, rd, td, ld = p["r"], p["r_dot"], p["theta_dot"], p["l_dot"]
    ph, phd, al = p["phi"], p["phi_dot"], p["alpha"]
    Ix_, Iy_, Iz_, D, mu_, P_ = p["Ix"], p["Iy"], p["Iz"], p["Delta"], p["mu"], p["P"]
    w = td + phd
    I_C_dot = dI_C * ld
    r_ddot = (r_ * td**2 - mu_ / r_**2 + 3 * mu_ * I_C * (1 - 3 * cos(ph) ** 2) / (2 * m * r_**4)
              + 3 * mu_ * (3 * (Ix_ - Iy_) * cos(ph + al) ** 2 + 2 * Iy_ - Ix_ - Iz_) / (2 * m * r_**4))
    theta_ddot = -2 * rd * td / r_
    phi_ddot = 2 * rd * td / r_ - (I_C_dot / I_C) * w - (3 * mu_ / r_**3) * sin(ph) * cos(ph) + (P_ * D / I_C) * sin(al)
    alpha_ddot = ((3 * mu_ / (2 * r_**3)) * ((Ix_ - Iy_) / Iz_) * sin(2 * (ph + al)) - P_ * D * (1 / Iz_ + 1 / I_C) * sin(al)
                  + (I_C_dot / I_C) * w + (3 * mu_ / r_**3) * sin(ph) * cos(ph))
    l_ddot = (1 / m_l) * (-dm_l * ld**2 / 2 + dI_C / 2 * (w**2 - (mu_ / r_**3) * (1 - 3 * cos(ph) ** 2)) - P_)
    if formulation == "coupled":
        Pi_phi = (3 * mu_ / r_**3) * (I_C * sin(ph) * cos(ph) - (Ix_ - Iy_) * sin(ph + al) * cos(ph + al))
        theta_ddot = theta_ddot + Pi_phi / (m * r_**2)
        phi_ddot = phi_ddot - Pi_phi / (m * r_**2)
    return dict(r_ddot=r_ddot, theta_ddot=theta_ddot, l_ddot=l_ddot, phi_ddot=phi_ddot, alpha_ddot=alpha_ddot)


@pytest.mark.parametrize("seed", range(N_POINTS))
@pytest.mark.parametrize("name", derive.ACCELERATIONS)
@pytest.mark.parametrize("formulation", ["corrected", "coupled"])
def test_elliptic_equations_equal_the_spec(formulation: str, name: str, seed: int) -> None:
    point = random_point(100 + seed)
    assert_close(generated_elliptic(formulation, point)[name], spec_equations(formulation, point)[name],
                 f"{formulation} {name}")


@pytest.mark.parametrize("name", derive.ACCELERATIONS)
def test_typed_paper_equals_its_lagrangian_with_the_three_differences(name: str) -> None:
    typed = derive.paper_elliptic_accelerations()[name]
    from_lagrangian = derive.explicit(derive.paper_equations_from_lagrangian()[name]).subs(derive.lag.M_c, 0)
    assert sp.simplify(typed - from_lagrangian) == 0


def test_paper_length_equation_exceeds_corrected_by_exactly_half_dIC_bracket() -> None:
    s = derive.state_symbols()
    difference = derive.paper_elliptic_accelerations()["l_ddot"] - derive.explicit(derive.accelerations("corrected", "elliptic")["l_ddot"])
    m_l, _, I_C = (expr.subs(sp.Symbol("x"), s["l"]) for expr in _reduced(s["l"]))
    bracket = (s["theta_dot"] + s["phi_dot"]) ** 2 - mu / s["r"] ** 3 * (1 - 3 * sp.cos(s["phi"]) ** 2)
    expected = sp.diff(I_C, s["l"]) * bracket / (2 * m_l)
    assert sp.simplify(difference - expected.subs({mu: derive.lag.mu, m1_0: derive.lag.m1_0, m2: derive.lag.m2, rho: derive.lag.rho})) == 0


def _reduced(l_symbol: sp.Symbol) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    lag = derive.lag
    m = lag.m1_0 + lag.m2
    m_t = lag.rho * l_symbol
    m1 = lag.m1_0 - m_t
    return m1 * (lag.m2 + m_t) / m, sp.S.Zero, ((2 * m1 + m_t) * (2 * lag.m2 + m_t) / (4 * m) - m_t / 6) * l_symbol**2


def test_moment_of_inertia_of_eq6_equals_reduced_mass_form_of_eq7() -> None:
    lag = derive.lag
    x = sp.Symbol("x", positive=True)
    m = lag.m1_0 + lag.m2
    m_t = lag.rho * x
    m1 = lag.m1_0 - m_t
    r1, r2 = (lag.m2 + m_t / 2) * x / m, (m1 + m_t / 2) * x / m
    eq6 = m1 * r1**2 + lag.m2 * r2**2 + lag.rho / 3 * (r1**3 + r2**3)
    assert sp.simplify(eq6 - lag.reduced_masses(x)[2]) == 0


@pytest.mark.parametrize("seed", range(N_POINTS))
def test_reduced_mass_is_moment_of_inertia_of_eq6_over_length_squared(seed: int) -> None:
    """``m_star`` as the tension laws see it (a quadratic in l) is ``I_C / l**2`` of eq. 6."""
    point = random_point(150 + seed)
    _, _, I_C, _ = independent_lagrangian("coupled")
    expected = evaluate_symbolic(I_C / l**2, point)
    actual = gen.reduced_mass(*_state(point, ("l", "m1_0", "m2", "rho")))
    assert_close(actual, expected, "m_star")


@pytest.mark.parametrize("seed", range(N_POINTS))
def test_dimensionless_reduced_mass_is_reduced_mass_over_total_mass(seed: int) -> None:
    point = random_point(160 + seed)
    p = {k: mpmath.mpf(v) for k, v in point.items()}
    m, L = p["m1_0"] + p["m2"], p["r"]
    actual = gen.dimensionless_reduced_mass(p["l"] / L, p["m2"] / m, p["rho"] * L / m)
    expected = gen.reduced_mass(p["l"], p["m1_0"], p["m2"], p["rho"]) / m
    assert_close(actual, expected, "m_star / m")


@pytest.mark.parametrize("name", ["corrected_elliptic_accelerations", "coupled_elliptic_accelerations",
                                  "corrected_elliptic_torque_accelerations",
                                  "corrected_elliptic_tension_for_length_acceleration"])
def test_elliptic_right_hand_side_divides_by_r_once(name: str) -> None:
    """The integrator's elliptic right-hand side takes ``1/r`` once and its powers by products
    (a division of a Taylor series costs several products); the values are checked above."""
    import inspect
    import re

    source = inspect.getsource(getattr(gen, name))
    divisions = len(re.findall(r"/\(?r\b", source)) + len(re.findall(r"\br\*\*\(?-", source))
    assert divisions == source.count("r_inv = 1/r") <= 1


@pytest.mark.parametrize("seed", range(N_POINTS))
@pytest.mark.parametrize("formulation", ["corrected", "coupled", "paper"])
def test_circular_form_is_the_elliptic_corrected_form_on_a_circular_orbit(formulation: str, seed: int) -> None:
    """On a circular orbit theta_ddot = 0 is imposed: corrected and coupled coincide there."""
    point = random_point(200 + seed)
    omega = mpmath.sqrt(mpmath.mpf(point["mu"]) / mpmath.mpf(point["r"]) ** 3)
    point.update(r_dot=0.0, theta_dot=omega)
    reference = "paper" if formulation == "paper" else "corrected"
    elliptic = generated_elliptic(reference, point)
    circular = equations(formulation, "circular").accelerations(
        _state(point, derive.CIRCULAR_STATE), _state(point, PARAMS[:-1]) + [omega], mpmath.mpf(point["P"]), MP)
    for name, value in zip(derive.CIRCULAR_ACCELERATIONS, circular):
        assert_close(value, elliptic[name], f"{formulation} circular {name}")


@pytest.mark.parametrize("seed", range(N_POINTS))
@pytest.mark.parametrize("formulation", ["corrected", "coupled", "paper"])
def test_dimensionless_form_is_the_scaled_circular_form(formulation: str, seed: int) -> None:
    point = random_point(300 + seed)
    p = {k: mpmath.mpf(v) for k, v in point.items()}
    omega = mpmath.sqrt(p["mu"] / p["r"] ** 3)
    L = p["r"]
    m = p["m1_0"] + p["m2"]
    circular = equations(formulation, "circular").accelerations(
        _state(point, derive.CIRCULAR_STATE), _state(point, PARAMS[:-1]) + [omega], p["P"], MP)
    state = [p["l"] / L, p["l_dot"] / (omega * L), p["phi"], p["phi_dot"] / omega, p["alpha"], p["alpha_dot"] / omega]
    groups = [p["m2"] / m, p["rho"] * L / m, p["Iz"] / (m * L**2), (p["Ix"] - p["Iy"]) / p["Iz"], p["Delta"] / L]
    dimensionless = equations(formulation, "dimensionless").accelerations(state, groups, p["P"] / (m * omega**2 * L), MP)
    scales = (omega**2 * L, omega**2, omega**2)
    for name, value, scale, expected in zip(derive.CIRCULAR_ACCELERATIONS, dimensionless, scales, circular):
        assert_close(value * scale, expected, f"{formulation} dimensionless {name}")


@pytest.mark.parametrize("seed", range(N_POINTS))
@pytest.mark.parametrize("form", ["elliptic", "circular"])
@pytest.mark.parametrize("formulation", ["corrected", "coupled", "paper"])
def test_tension_for_length_acceleration_inverts_the_length_equation(formulation: str, form: str, seed: int) -> None:
    point = random_point(400 + seed)
    eq = equations(formulation, form)
    if form == "elliptic":
        state, params = _state(point, derive.STATE), _state(point, PARAMS)
    else:
        omega = mpmath.sqrt(mpmath.mpf(point["mu"]) / mpmath.mpf(point["r"]) ** 3)
        state, params = _state(point, derive.CIRCULAR_STATE), _state(point, PARAMS[:-1]) + [omega]
    target = mpmath.mpf("0.0123")
    tension = eq.tension_for_length_acceleration(state, params, target, MP)
    l_ddot = eq.accelerations(state, params, tension, MP)[-3]
    assert_close(l_ddot, target, f"{formulation} {form} l_ddot")


@pytest.mark.parametrize("seed", range(N_POINTS))
def test_energy_is_independent_T_plus_Pi(seed: int) -> None:
    point = random_point(500 + seed)
    L = independent_lagrangian("coupled")[0]
    hamiltonian = sum(sp.diff(q, t) * sp.diff(L, sp.diff(q, t)) for q in COORDS) - L  # = T + Pi (T quadratic)
    expected = evaluate_symbolic(hamiltonian, point)
    actual = gen.coupled_energy(_state(point, derive.STATE), _state(point, PARAMS), MP)
    assert_close(actual, expected, "energy")


@pytest.mark.parametrize("seed", range(N_POINTS))
def test_first_integral_is_dL_dtheta_dot(seed: int) -> None:
    point = random_point(600 + seed)
    L = independent_lagrangian("coupled")[0]
    expected = evaluate_symbolic(sp.diff(L, sp.diff(theta, t)), point)
    actual = gen.coupled_first_integral(_state(point, derive.STATE), _state(point, PARAMS), MP)
    assert_close(actual, expected, "K")


def test_generated_module_is_up_to_date() -> None:
    from tethersim.symbolic import codegen

    assert codegen.TARGET.read_text() == codegen.module_text()
