"""The planar model: three formulations, each in three forms, and the derived outputs.

Formulations (docs/model.md, section 3):

``paper``
    Equations (21)/(22) of Aslanov & Stratilatov (2008) as printed, errors included.
``corrected``
    The paper's assumption (16) kept, its errors fixed.
``coupled`` (default)
    The exact Lagrange equations; the orbit feels the libration torque.

Forms: ``elliptic`` (``r`` and ``theta`` integrated), ``circular`` (the centre of mass on a
circular orbit; ``corrected`` and ``coupled`` coincide there), ``dimensionless`` (the
circular form in ``tau = omega t``).

All functions take plain floats (or numpy arrays) in SI units.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from tethersim.model import _generated as gen
from tethersim.model import paper as _paper
from tethersim.model._layouts import (
    ACCELERATIONS,
    ELLIPTIC_MODEL,
    ELLIPTIC_STATE,
    FORMS,
    FORMULATIONS,
    MODEL_PARAMETERS,
    STATES,
)
from tethersim.model.layout import Layout, LayoutError
from tethersim.model.parameters import CENTRAL_BODIES, CentralBody, ParameterError, Parameters

__all__ = [
    "ACCELERATIONS",
    "CENTRAL_BODIES",
    "FORMS",
    "FORMULATIONS",
    "MODEL_PARAMETERS",
    "OUTPUT_METADATA",
    "STATES",
    "CentralBody",
    "Equations",
    "Layout",
    "LayoutError",
    "ParameterError",
    "Parameters",
    "accelerations",
    "circular_accelerations",
    "derived_outputs",
    "derived_terms",
    "equations",
    "positions_orbital",
]



@dataclass(frozen=True)
class Equations:
    """The generated functions of one formulation in one form.

    Attributes
    ----------
    accelerations : callable
        ``(state, params, tension, ns) -> tuple`` of second derivatives.
    tension_for_length_acceleration : callable
        ``(state, params, l_ddot, ns) -> P``: the tension a length programme needs.
    state, parameters, outputs : Layout
        What the functions take and return: the state and the model-parameter block of the
        form, in the order they unpack them, and the accelerations in the order they return them.
    """

    formulation: str
    form: str
    accelerations: Callable[..., tuple[Any, ...]]
    tension_for_length_acceleration: Callable[..., Any]
    state: Layout | None = None
    parameters: Layout | None = None
    outputs: Layout | None = None

    def __post_init__(self) -> None:
        if self.form in STATES:
            defaults = {"state": STATES[self.form], "parameters": MODEL_PARAMETERS[self.form],
                        "outputs": ACCELERATIONS[self.form]}
            for name, layout in defaults.items():
                if getattr(self, name) is None:
                    object.__setattr__(self, name, layout)

    def layout(self, which: Literal["state", "parameters", "outputs"]) -> Layout:
        """The layout ``which`` (``state``, ``parameters`` or ``outputs``): the one given, else the form's.

        Raises :class:`ValueError` if none was given and the form has no default.
        """
        layout: Layout | None = getattr(self, which)
        if layout is None:
            raise ValueError(f"equations of form {self.form!r}: no {which} layout given and none by default")
        return layout


def equations(formulation: str, form: str) -> Equations:
    """The equations of ``formulation`` (paper, corrected, coupled) in ``form`` (elliptic, circular, dimensionless)."""
    if formulation not in FORMULATIONS:
        raise ValueError(f"formulation = {formulation!r}: expected one of {', '.join(FORMULATIONS)}")
    if form not in FORMS:
        raise ValueError(f"form = {form!r}: expected one of {', '.join(FORMS)}")
    if formulation == "paper" and form == "elliptic":
        acc = _paper.accelerations
    else:
        acc = getattr(gen, f"{formulation}_{form}_accelerations")
    tension = getattr(gen, f"{formulation}_{form}_tension_for_length_acceleration")
    return Equations(formulation, form, acc, tension)


def accelerations(formulation: str, state: Sequence[float], params: Parameters, tension: float) -> tuple[float, ...]:
    """Second derivatives of the elliptic-orbit model.

    Parameters
    ----------
    formulation : {"paper", "corrected", "coupled"}
    state : sequence of 10 floats
        ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]``
        [m, m/s, rad, rad/s, m, m/s, rad, rad/s, rad, rad/s].
    params : Parameters
    tension : float
        Tether tension ``P`` [N], positive in traction.

    Returns
    -------
    tuple of float
        ``(r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot)`` [m/s^2, rad/s^2, m/s^2, rad/s^2, rad/s^2].

    Examples
    --------
    >>> from tethersim.model import Parameters, accelerations
    >>> p = Parameters(m1_0=6000.0, m2=20.0, rho=2e-4, Ix=3000.0, Iy=12000.0, Iz=12000.0,
    ...                Delta=1.0, mu=3.986004418e14)
    >>> r = 6.708e6
    >>> state = [r, 0.0, 0.0, (p.mu / r**3) ** 0.5, 1e4, 0.0, 0.0, 0.0, 0.0, 0.0]
    >>> len(accelerations("coupled", state, p, tension=1.0))
    5
    """
    if len(state) != len(ELLIPTIC_STATE):
        raise ValueError(f"state has {len(state)} components: expected {len(ELLIPTIC_STATE)} "
                         f"({', '.join(ELLIPTIC_STATE.names)})")
    eq = equations(formulation, "elliptic")
    return tuple(float(a) for a in eq.accelerations(list(state), params.block(eq.layout("parameters")), tension, math))


def circular_accelerations(formulation: str, state: Sequence[float], params: Parameters, radius: float,
                           tension: float) -> tuple[float, ...]:
    """Second derivatives ``(l_ddot, phi_ddot, alpha_ddot)`` on a circular orbit of radius ``radius`` [m].

    ``state`` is ``[l, l_dot, phi, phi_dot, alpha, alpha_dot]`` in SI units, ``tension`` in N.
    """
    eq = equations(formulation, "circular")
    expected = eq.layout("state")
    if len(state) != len(expected):
        raise ValueError(f"state has {len(state)} components: expected {len(expected)} ({', '.join(expected.names)})")
    circular = params.block(eq.layout("parameters"), {"omega": math.sqrt(params.mu / radius**3)})
    return tuple(float(a) for a in eq.accelerations(list(state), circular, tension, math))


#: Units and long names of the derived outputs.
OUTPUT_METADATA: dict[str, tuple[str, str]] = {
    "first_integral": ("kg m2 s-1", "first integral K (angular momentum about the planet's centre)"),
    "energy": ("J", "energy T + Pi (elliptic orbit) or Jacobi integral (circular orbit)"),
    "tension_power": ("W", "power of the tension's generalised forces"),
    "tension_moment": ("N m", "moment of the tether tension on the spacecraft"),
    "gravity_gradient_moment": ("N m", "gravity-gradient moment on the spacecraft"),
    "spacecraft_vertical_angle": ("rad", "spacecraft body axis angle to the local vertical (phi + alpha)"),
    "x_spacecraft_orbital": ("m", "spacecraft position along the local vertical (orbital frame, from the system centre of mass)"),
    "y_spacecraft_orbital": ("m", "spacecraft position along the orbital motion (orbital frame)"),
    "x_end_orbital": ("m", "end-body position along the local vertical (orbital frame, from the system centre of mass)"),
    "y_end_orbital": ("m", "end-body position along the orbital motion (orbital frame)"),
}


def positions_orbital(state: Sequence[Any], params: Parameters, ns: Any = np) -> tuple[Any, Any, Any, Any]:
    """Positions of the spacecraft's point O1 and of the end body in the orbital frame.

    Parameters
    ----------
    state : sequence of 10
        ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]`` (SI): floats,
        arrays (one column per component) or complex numbers.
    params : Parameters
    ns : namespace, optional
        Provides ``sin`` and ``cos`` (numpy by default; ``cmath`` or numpy for complex states).

    Returns
    -------
    tuple
        ``(x_spacecraft, y_spacecraft, x_end, y_end)`` [m] from the system's centre of mass, x up
        the local vertical, y along the orbital motion (generated from the model's geometry).
    """
    return tuple(gen.positions_orbital(list(state), params.block(ELLIPTIC_MODEL), ns))


def derived_outputs(formulation: str, orbit_kind: str, state: np.ndarray, params: Parameters,
                    tension: np.ndarray) -> dict[str, np.ndarray]:
    """Derived outputs at each sample, computed from the same generated source as the equations.

    Parameters
    ----------
    formulation : {"paper", "corrected", "coupled"}
    orbit_kind : {"elliptic", "circular"}
        On a circular orbit ``energy`` is the Jacobi integral.
    state : ndarray, shape (n, 10)
        Full states in SI (on a circular orbit with ``r`` constant and ``theta_dot = omega``).
    params : Parameters
    tension : ndarray, shape (n,)
        Tension ``P`` [N].

    Returns
    -------
    dict of str to ndarray
        The keys of :data:`OUTPUT_METADATA`.
    """
    state = np.asarray(state, dtype=float)
    model = dict(zip(ELLIPTIC_MODEL.names, params.block(ELLIPTIC_MODEL)))
    out = derived_terms(formulation, orbit_kind, list(state.T), model, tension, np)
    n = state.shape[0]
    return {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in out.items()}


def derived_terms(formulation: str, orbit_kind: str, state: Sequence[Any], model: Mapping[str, Any], tension: Any,
                  ns: Any) -> dict[str, Any]:
    """The derived outputs of :data:`OUTPUT_METADATA` as expressions in the namespace ``ns``.

    The one definition behind :func:`derived_outputs` (numpy arrays) and its compiled form
    (heyoka expressions, :mod:`tethersim.integrate.outputs`).

    Parameters
    ----------
    formulation : {"paper", "corrected", "coupled"}
    orbit_kind : {"elliptic", "circular"}
    state : sequence of 10
        ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]`` (SI): arrays
        or expressions.
    model : mapping of str
        The parameters of :data:`ELLIPTIC_MODEL` by name (SI): floats or expressions.
    tension : array or expression
        Tension ``P`` [N].
    ns : namespace
        Provides ``sin``, ``cos`` and ``sqrt``.

    Returns
    -------
    dict of str
        The keys of :data:`OUTPUT_METADATA`.
    """
    columns = list(state)
    column = {name: columns[i] for name, i in ELLIPTIC_STATE.indices.items()}
    p = tuple(model[name] for name in ELLIPTIC_MODEL.names)
    if orbit_kind == "circular":
        omega = ns.sqrt(model["mu"] / column["r"] ** 3)
        circular = _block(MODEL_PARAMETERS["circular"], model, {"omega": omega})
        energy = getattr(gen, f"{formulation}_jacobi_integral")([column[n] for n in STATES["circular"]], circular, ns)
    else:
        energy = getattr(gen, f"{formulation}_energy")(columns, p, ns)
    x_sc, y_sc, x_end, y_end = gen.positions_orbital(columns, p, ns)
    return {
        "first_integral": getattr(gen, f"{formulation}_first_integral")(columns, p, ns),
        "energy": energy,
        "tension_power": getattr(gen, f"{formulation}_tension_power")(columns, p, tension, ns),
        "tension_moment": getattr(gen, f"{formulation}_tension_moment")(columns, p, tension, ns),
        "gravity_gradient_moment": getattr(gen, f"{formulation}_gravity_gradient_moment")(columns, p, ns),
        "spacecraft_vertical_angle": column["phi"] + column["alpha"],
        "x_spacecraft_orbital": x_sc,
        "y_spacecraft_orbital": y_sc,
        "x_end_orbital": x_end,
        "y_end_orbital": y_end,
    }


def _block(layout: Layout, model: Mapping[str, Any], extra: Mapping[str, Any]) -> tuple[Any, ...]:
    """The values of a model-parameter block by name, from ``extra`` and then ``model``
    (like :meth:`Parameters.block`, for values that are expressions)."""
    values = []
    for name in layout.names:
        if name in extra:
            values.append(extra[name])
        elif name in model:
            values.append(model[name])
        else:
            raise LayoutError(f"the model block needs {name!r}, which is neither a parameter nor given")
    return tuple(values)
