"""The physics, written once: kinetic energy, potential energy and generalised forces.

This is the single source of the model (docs/model.md, sections 1-2). Everything else — the
equations of motion of the ``corrected`` and ``coupled`` formulations, the tension a length
programme needs, the first integral, the energy, the moments — is derived from the
expressions here by :mod:`tethersim.symbolic.derive` and written to
``tethersim/model/_generated.py``.

The module needs sympy and is used at development time and by the symbolic tests; the
numeric core never imports it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import sympy as sp

__all__ = [
    "COORDINATES",
    "COORDINATE_UNITS",
    "INPUTS",
    "ORBIT_COORDINATES",
    "PARAMETERS",
    "PARAMETER_UNITS",
    "Lagrangian",
    "physical_lagrangian",
    "reduced_masses",
    "symbols",
]

# Time and the generalised coordinates q = (r, theta, l, phi, alpha) as functions of time, with
# their units (UDUNITS). Their order is the order of the state of every form
# (tethersim/model/_layouts.py, generated from these names).
t = sp.Symbol("t", real=True)
COORDINATE_UNITS: dict[str, str] = {"r": "m", "theta": "rad", "l": "m", "phi": "rad", "alpha": "rad"}
COORDINATES = tuple(COORDINATE_UNITS)
#: The coordinates of the orbit of the centre of mass: integrated on an elliptic orbit, given
#: on a circular one (``r`` constant, ``theta = omega t``).
ORBIT_COORDINATES = ("r", "theta")
q_funcs = {name: sp.Function(name, real=True)(t) for name in COORDINATES}

#: Physical parameters with their units (UDUNITS), in the order of the model parameters of the
#: generated equations and of tethersim.model.Parameters (both follow this table).
PARAMETER_UNITS: dict[str, str] = {"m1_0": "kg", "m2": "kg", "rho": "kg m-1", "Ix": "kg m2", "Iy": "kg m2",
                                   "Iz": "kg m2", "Delta": "m", "mu": "m3 s-2"}
PARAMETERS = tuple(PARAMETER_UNITS)
m1_0, m2, rho, Ix, Iy, Iz, Delta, mu = sp.symbols(PARAMETERS, positive=True)
P = sp.Symbol("P", real=True)  # tether tension [N], positive in traction
#: Control torque on the spacecraft about its centre of mass [N m], positive about +z (the
#: orbit normal). A pure couple: its virtual work is ``M_c d(theta + phi + alpha)``.
M_c = sp.Symbol("M_c", real=True)
#: The inputs of the model, besides time: not parameters, they are given at each instant.
INPUTS = ("P", "M_c")


def symbols() -> dict[str, sp.Basic]:
    """Symbols of the model, by name (parameters, ``P`` and ``t``)."""
    names = dict(zip(PARAMETERS, (m1_0, m2, rho, Ix, Iy, Iz, Delta, mu)))
    names.update(P=P, M_c=M_c, t=t)
    return names


def reduced_masses(l: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Return ``(m_l, m_star, I_C)`` for deployed length ``l`` (docs/model.md, section 1).

    ``m_l = m1 (m2 + m_t) / m`` is the reduced mass of the length coordinate,
    ``m_star = (2 m1 + m_t)(2 m2 + m_t)/(4 m) - m_t/6`` and ``I_C = m_star l^2`` the moment
    of inertia of the tether and the two end points about the system centre of mass,
    with ``m_t = rho l``, ``m1 = m1_0 - m_t`` and ``m = m1_0 + m2``.
    """
    m = m1_0 + m2
    m_t = rho * l
    m1 = m1_0 - m_t
    m_l = m1 * (m2 + m_t) / m
    m_star = (2 * m1 + m_t) * (2 * m2 + m_t) / (4 * m) - m_t / 6
    return m_l, m_star, m_star * l**2


@dataclass(frozen=True)
class Lagrangian:
    """A planar model given by ``T``, ``Pi`` and the generalised forces ``Q``.

    Attributes
    ----------
    kinetic : sympy.Expr
        Kinetic energy ``T`` in terms of ``q(t)`` and ``q'(t)`` [J].
    potential : sympy.Expr
        Potential energy ``Pi`` [J].
    forces : dict[str, sympy.Expr]
        Generalised force for each coordinate name (zero where absent) [N or N m].
    parameters : mapping of str to str
        The model's parameters with their units (UDUNITS), in the order of the generated
        model-parameter block (:data:`PARAMETER_UNITS` unless a model adds one).
    """

    kinetic: sp.Expr
    potential: sp.Expr
    forces: dict[str, sp.Expr]
    parameters: Mapping[str, str] = field(default_factory=lambda: dict(PARAMETER_UNITS))


#: The reduced mass of the length coordinate and the system's moment of inertia as
#: functions of the length, kept abstract during the derivation so that the equations stay
#: compact and well conditioned; :func:`mass_function_values` gives their definitions.
m_l_func = sp.Function("m_l", positive=True)
I_C_func = sp.Function("I_C", positive=True)


def mass_function_values(l: sp.Expr) -> dict[sp.Expr, sp.Expr]:
    """Definitions of ``m_l(l)``, ``I_C(l)`` and their first two l-derivatives."""
    m_l, _, I_C = reduced_masses(l)
    x = sp.Dummy("x", positive=True)
    m_l_x, _, I_C_x = reduced_masses(x)
    out = {}
    for func, definition in ((m_l_func, m_l_x), (I_C_func, I_C_x)):
        out[func(l)] = definition.subs(x, l)
        out[sp.Derivative(func(l), l)] = sp.diff(definition, x).subs(x, l)
    return out


def physical_lagrangian() -> Lagrangian:
    """The model of docs/model.md, section 2: T (eq. 10), Pi to second order in l/r, Q of the tension
    and of the control torque ``M_c`` on the spacecraft (``Q_theta = Q_phi = Q_alpha = M_c``,
    since the body's absolute angle is ``theta + phi + alpha``)."""
    r, theta, l, phi, alpha = (q_funcs[n] for n in COORDINATES)
    m = m1_0 + m2
    m_l, I_C = m_l_func(l), I_C_func(l)
    omega_tether = theta.diff(t) + phi.diff(t)
    omega_body = omega_tether + alpha.diff(t)
    kinetic = sp.Rational(1, 2) * (
        m * (r.diff(t) ** 2 + r**2 * theta.diff(t) ** 2)
        + m_l * l.diff(t) ** 2
        + I_C * omega_tether**2
        + Iz * omega_body**2
    )
    potential = (
        -mu * m / r
        + mu * I_C * (1 - 3 * sp.cos(phi) ** 2) / (2 * r**3)
        + 3 * mu * (Ix - Iy) * sp.cos(phi + alpha) ** 2 / (2 * r**3)
        + mu * (2 * Iy - Ix - Iz) / (2 * r**3)
    )
    forces = {"r": sp.S.Zero, "theta": M_c, "l": -P, "phi": M_c,
              "alpha": -P * Delta * sp.sin(alpha) + M_c}
    return Lagrangian(kinetic, potential, forces)


def paper_lagrangian() -> Lagrangian:
    """The energies and forces behind the printed equations (21) (docs/model.md, section 3, ``paper``).

    Differs from :func:`physical_lagrangian` in the body gravity gradient
    (``cos^2(alpha)`` for ``cos^2(phi + alpha)``, no ``2 Iy - Ix - Iz`` term, eq. 12–13 as
    printed) and in the tension moment (``-P Delta sin(alpha - phi)``). The doubled
    ``dI_C/dl`` term of the printed length equation (20) is not Lagrangian and is applied
    to the derived equations by :func:`tethersim.symbolic.derive.paper_equations`.
    """
    physical = physical_lagrangian()
    r, _, l, phi, alpha = (q_funcs[n] for n in COORDINATES)
    m = m1_0 + m2
    I_C = I_C_func(l)
    potential = (
        -mu * m / r
        + mu * I_C * (1 - 3 * sp.cos(phi) ** 2) / (2 * r**3)
        + 3 * mu * (Ix - Iy) * sp.cos(alpha) ** 2 / (2 * r**3)
    )
    forces = dict(physical.forces)
    forces["alpha"] = -P * Delta * sp.sin(alpha - phi) + M_c
    return Lagrangian(physical.kinetic, potential, forces)
