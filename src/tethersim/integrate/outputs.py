"""The derived outputs of a run, compiled: one heyoka ``cfunc`` over all its samples.

A run's derived outputs (:func:`tethersim.model.derived_outputs`) and sensed
micro-accelerations (:func:`tethersim.model.microacceleration.trajectory_accelerations` and
:func:`~tethersim.model.microacceleration.sensed_acceleration`) are written once, as
functions of a namespace (:func:`tethersim.model.derived_terms`,
:func:`~tethersim.model.microacceleration.acceleration_terms`,
:func:`~tethersim.model.microacceleration.sensed_terms`). numpy evaluates them one array
operation at a time; here heyoka compiles the same functions, over heyoka variables, into one
function evaluated over the whole sample array, compiled once per formulation and orbit and
cached in memory and on disk beside the integrators (:func:`tethersim.integrate.cache_directory`).

The values equal numpy's to round-off: the operations are the same, but heyoka orders the
terms of its sums and products as it likes and has its own ``sin``, ``cos`` and ``atan2``
(``tests/integrate/test_outputs.py`` bounds the difference).
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from tethersim.integrate.cache import DiskCache, host_identity
from tethersim.integrate.engines import _source_fingerprint
from tethersim.model import derived_terms
from tethersim.model._layouts import ELLIPTIC_MODEL, ELLIPTIC_STATE
from tethersim.model.microacceleration import acceleration_terms, sensed_terms
from tethersim.model.parameters import Parameters

__all__ = ["CompiledOutputs", "compiled_outputs"]

#: The outputs that are zero without a control force (not compiled).
_ZERO = ("x_control_term_body", "y_control_term_body")

#: The inputs of the compiled function, one row each: the elliptic state, then these.
_INPUTS = (*ELLIPTIC_STATE.names, "tension", "control_torque")

#: Its runtime parameters: the model's, then the sensor point on the body axes [m].
_PARAMETERS = (*ELLIPTIC_MODEL.names, "x1", "y1")


class _HeyokaNamespace:
    """``sin``, ``cos``, ``sqrt``, ``atan2`` and ``hypot`` of heyoka expressions."""

    def __init__(self, hy: Any) -> None:
        self.sin, self.cos, self.sqrt, self.atan2 = hy.sin, hy.cos, hy.sqrt, hy.atan2

    def hypot(self, x: Any, y: Any) -> Any:
        return self.sqrt(x * x + y * y)


@dataclass
class CompiledOutputs:
    """The compiled derived outputs of one formulation on one orbit kind.

    Attributes
    ----------
    formulation, orbit_kind : str
    names : tuple of str
        The outputs the function computes, in its output order (the keys of
        ``OUTPUT_METADATA`` and ``MICROACCELERATION_METADATA`` but the control-force terms).
    function : heyoka.cfunc
        Inputs: the rows ``_INPUTS``; parameters: ``_PARAMETERS``.
    """

    formulation: str
    orbit_kind: str
    names: tuple[str, ...]
    function: Any

    def __call__(self, state: np.ndarray, tension: np.ndarray, control_torque: np.ndarray | None, params: Parameters,
                 point_body: tuple[float, float]) -> dict[str, np.ndarray]:
        """The derived outputs and the sensed micro-accelerations (without a control force) at
        each sample: the keys of ``OUTPUT_METADATA`` and ``MICROACCELERATION_METADATA``.

        ``state`` has shape (n, 10) (SI), ``tension`` [N] and ``control_torque`` [N m] shape
        (n,) (None: no torque), ``point_body`` is the sensor's ``(x1, y1)`` [m] on the body axes.
        """
        state = np.asarray(state, dtype=float)
        n = state.shape[0]
        inputs = np.empty((len(_INPUTS), n))
        inputs[: len(ELLIPTIC_STATE)] = state.T
        inputs[len(ELLIPTIC_STATE)] = tension
        inputs[len(ELLIPTIC_STATE) + 1] = 0.0 if control_torque is None else control_torque
        values = [*params.block(ELLIPTIC_MODEL), float(point_body[0]), float(point_body[1])]  # as _PARAMETERS
        pars = np.repeat(np.array(values, dtype=float)[:, None], n, axis=1)
        rows = self.function(inputs, pars=pars)
        out = dict(zip(self.names, rows))
        for name in _ZERO:
            out[name] = np.zeros(n)
        return out


def _compile(formulation: str, orbit_kind: str) -> CompiledOutputs:
    import heyoka as hy

    ns = _HeyokaNamespace(hy)
    variables = list(hy.make_vars(*_INPUTS))
    column = dict(zip(_INPUTS, variables))
    state = variables[: len(ELLIPTIC_STATE)]
    model = {name: hy.par[_PARAMETERS.index(name)] for name in ELLIPTIC_MODEL.names}
    point = (hy.par[_PARAMETERS.index("x1")], hy.par[_PARAMETERS.index("y1")])
    tension, torque = column["tension"], column["control_torque"]
    expressions: dict[str, Any] = dict(derived_terms(formulation, orbit_kind, state, model, tension, ns))
    acc = dict(zip(("r_ddot", "theta_ddot", "l_ddot", "phi_ddot", "alpha_ddot"),
                   acceleration_terms(formulation, orbit_kind, state, model, tension, torque, ns)))
    sensed = sensed_terms(state, (acc["theta_ddot"], acc["phi_ddot"], acc["alpha_ddot"]), model, tension, point,
                          (0.0, 0.0), ns)
    expressions.update({name: value for name, value in sensed.items() if name not in _ZERO})
    names = tuple(expressions)
    # An output that is a plain number (none is on these formulations) becomes a constant expression.
    function = hy.cfunc([hy.expression(e) if isinstance(e, (int, float)) else e for e in expressions.values()],
                        variables)
    return CompiledOutputs(formulation, orbit_kind, names, function)


@functools.cache
def _memory(formulation: str, orbit_kind: str) -> CompiledOutputs:
    text = f"{_source_fingerprint()}|{host_identity()}|outputs|{formulation}|{orbit_kind}"
    key = hashlib.sha256(text.encode()).hexdigest()[:24]
    name = f"heyoka-{_source_fingerprint()}-outputs-{key}.pickle"
    disk = DiskCache.open()  # checks the folder and the environment (CacheError)
    if disk is not None:
        loaded = disk.load(name)  # checked before it is unpickled
        if isinstance(loaded, CompiledOutputs):
            return loaded
    compiled = _compile(formulation, orbit_kind)
    if disk is not None:
        disk.store(name, compiled, current=f"heyoka-{_source_fingerprint()}-")
    return compiled


def compiled_outputs(formulation: str, orbit_kind: str) -> CompiledOutputs:
    """The compiled derived outputs of ``formulation`` on an ``orbit_kind`` orbit (from the
    memory or disk cache, else compiled: 0.2-1 s)."""
    if orbit_kind not in ("elliptic", "circular"):
        raise ValueError(f"orbit_kind = {orbit_kind!r}: expected 'elliptic' or 'circular'")
    return _memory(formulation, orbit_kind)

