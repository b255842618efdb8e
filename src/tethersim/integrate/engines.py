"""The two integration engines, behind one small interface.

``HeyokaEngine`` (default): heyoka's adaptive Taylor method, compiled once per
(formulation, form, law type, events, tolerance) and cached in memory and on disk; the
model and law values are runtime parameters, so one compiled integrator serves many runs.
Events are located exactly on the Taylor polynomials.

``ScipyEngine`` (fallback): scipy ``solve_ivp`` with DOP853 on the same right-hand side
evaluated with ``math``; events located by scipy's root finder on the dense output. It is
the engine of Python-callable laws.

Both propagate one segment over a grid of output times and stop at the first terminal
event, reporting which one.
"""

from __future__ import annotations

import hashlib
import math
import os
import pickle
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tethersim.integrate.system import DOMAIN_LIMITS, SegmentSystem

__all__ = ["EVENT_NAMES", "HeyokaEngine", "ScipyEngine", "SegmentResult", "cache_directory"]

#: Terminal events an engine can report (see ``SegmentSystem.event_names`` for their order).
EVENT_NAMES = ("slack", "retension", "target_length", *DOMAIN_LIMITS)


@dataclass
class SegmentResult:
    """Samples of one propagation and why it stopped.

    Attributes
    ----------
    times : ndarray (n,)
        Grid times reached (integration units), excluding the start time.
    states : ndarray (n, k)
    stop : str
        ``"end"``, one of :data:`EVENT_NAMES`, ``"non_finite"``, ``"step_limit"`` or ``"failed"``.
    stop_time : float
    stop_state : ndarray (k,)
    n_steps : int
        Integrator steps (heyoka) or right-hand-side evaluations (scipy).
    """

    times: np.ndarray
    states: np.ndarray
    stop: str
    stop_time: float
    stop_state: np.ndarray
    n_steps: int


def cache_directory() -> Path:
    """Folder of the on-disk cache of compiled integrators.

    ``$TETHERSIM_CACHE_DIR``, else ``$XDG_CACHE_HOME/tethersim``, else ``~/.cache/tethersim``.
    """
    explicit = os.environ.get("TETHERSIM_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tethersim"


def _source_fingerprint() -> str:
    """Hash of the sources that define the compiled right-hand side."""
    here = Path(__file__).resolve().parent
    files = [here / "system.py", here / "engines.py", here.parent / "model" / "_generated.py",
             here.parent / "model" / "paper.py", here.parent / "control" / "tension.py"]
    digest = hashlib.sha256()
    for f in files:
        digest.update(f.read_bytes())
    return digest.hexdigest()[:16]


class HeyokaEngine:
    """Compiled Taylor integration with heyoka."""

    name = "heyoka"
    _memory: dict[str, Any] = {}

    def __init__(self, tolerance: float, max_steps: int = 0) -> None:
        self.tolerance = tolerance
        self.max_steps = max_steps

    def _key(self, system: SegmentSystem, has_target: bool) -> str:
        import heyoka as hy

        text = "|".join([hy.__version__, _source_fingerprint(), system.formulation, system.form,
                         system.law_type.__name__, str(has_target), repr(self.tolerance)])
        return hashlib.sha256(text.encode()).hexdigest()[:24]

    def integrator(self, system: SegmentSystem, has_target: bool, n_pars: int) -> Any:
        """The compiled integrator of a segment (from the memory or disk cache, else compiled)."""
        key = self._key(system, has_target)
        ta = self._memory.get(key)
        if ta is not None:
            return ta
        path = cache_directory() / f"heyoka-{key}.pickle"
        if path.exists():
            try:
                ta = pickle.loads(path.read_bytes())
            except Exception:  # a corrupt or incompatible cache entry is rebuilt
                ta = None
        if ta is None:
            ta = self._compile(system, has_target, n_pars)
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp = path.with_suffix(f".{os.getpid()}.tmp")
                tmp.write_bytes(pickle.dumps(ta))
                tmp.replace(path)
            except OSError:
                pass  # caching is an optimisation; a read-only home is not an error
        self._memory[key] = ta
        return ta

    def _compile(self, system: SegmentSystem, has_target: bool, n_pars: int) -> Any:
        import heyoka as hy

        names = [f"y{i}" for i in range(system.n_state)]
        variables = list(hy.make_vars(*names))
        pars = [hy.par[i] for i in range(n_pars)]
        rhs = system.right_hand_side(hy, hy.time, variables, pars)
        events = []
        names = system.event_names(has_target)
        if "slack" in names:
            demand = system.demand(hy, hy.time, variables, pars)
            events.append(hy.t_event(demand, direction=hy.event_direction.negative))
            events.append(hy.t_event(demand, direction=hy.event_direction.positive))
        if has_target:
            k = system.n_model_pars + 2
            events.append(hy.t_event(variables[system.length_index()] - pars[k]))
        for limit in system.domain_limits(variables, pars):
            events.append(hy.t_event(limit, direction=hy.event_direction.negative))
        # heyoka sizes the parameter array to the highest index the expressions use; values
        # the law does not use (e.g. the rate of a uniform programme) are not passed.
        return hy.taylor_adaptive(list(zip(variables, rhs)), [0.0] * system.n_state,
                                  t_events=events, tol=self.tolerance)

    def propagate(self, system: SegmentSystem, pars: Sequence[float], y0: Sequence[float], t0: float,
                  grid: np.ndarray, has_target: bool, active: set[str]) -> SegmentResult:
        """Propagate from ``(t0, y0)`` over ``grid`` (times > t0), stopping at any event.

        All events of the compiled integrator are armed; ``active`` is for the interface
        only, and the caller ignores an event that cannot act in its state.
        """
        import heyoka as hy

        ta = self.integrator(system, has_target, len(pars))
        resuming = ta.time == t0 and np.array_equal(ta.state, y0)
        ta.time = t0
        ta.state[:] = y0
        ta.pars[:] = pars[: len(ta.pars)]
        if not resuming and ta.with_events:
            # A fresh start; when resuming after an event, the cooldowns keep it from
            # triggering again at the same instant.
            ta.reset_cooldowns()
        full_grid = np.concatenate([[t0], grid])
        outcome, _, _, n_steps, _, out = ta.propagate_grid(full_grid, max_steps=self.max_steps)
        reached = out.shape[0]
        # The first row is the start of this call, which the caller has already recorded.
        stop = self._outcome_name(hy, outcome, system.event_names(has_target))
        return SegmentResult(full_grid[1:reached], out[1:reached], stop, float(ta.time),
                             np.array(ta.state, dtype=float), int(n_steps))

    @staticmethod
    def _outcome_name(hy: Any, outcome: Any, event_names: tuple[str, ...]) -> str:
        if outcome == hy.taylor_outcome.time_limit:
            return "end"
        if outcome == hy.taylor_outcome.err_nf_state:
            return "non_finite"
        if outcome == hy.taylor_outcome.step_limit:
            return "step_limit"
        code = int(outcome)
        if code < 0 and -code - 1 < len(event_names):
            return event_names[-code - 1]
        return "failed"


#: scipy's smallest relative tolerance (100 machine epsilons); smaller requests are raised to it.
RTOL_FLOOR = 100 * np.finfo(float).eps


class ScipyEngine:
    """scipy ``solve_ivp`` DOP853 on the same right-hand side, evaluated with ``math``.

    ``rtol`` is the tolerance (at least :data:`RTOL_FLOOR`); ``atol`` is ``rtol`` times the
    scale of each integrated variable.
    """

    name = "scipy"

    def __init__(self, tolerance: float, max_steps: int = 0, atol_scale: Sequence[float] | None = None) -> None:
        self.tolerance = tolerance
        self.max_steps = max_steps
        self.atol_scale = atol_scale

    def propagate(self, system: SegmentSystem, pars: Sequence[float], y0: Sequence[float], t0: float,
                  grid: np.ndarray, has_target: bool, active: set[str],
                  rhs: Callable[[float, Sequence[float]], list[float]] | None = None,
                  demand: Callable[[float, Sequence[float]], float] | None = None) -> SegmentResult:
        """Propagate from ``(t0, y0)`` over ``grid`` (times > t0), stopping at an active event."""
        from scipy.integrate import solve_ivp

        pars = list(pars)
        if rhs is None:
            def rhs(t: float, y: Sequence[float]) -> list[float]:
                return system.right_hand_side(math, t, y, pars)
        if demand is None:
            def demand(t: float, y: Sequence[float]) -> float:
                return system.demand(math, t, y, pars)

        events, names = [], []
        armed = system.event_names(has_target)
        active = (active & set(armed)) | set(DOMAIN_LIMITS)
        if "slack" in active:
            events.append(_event(demand, -1.0)), names.append("slack")
        if "retension" in active:
            events.append(_event(demand, +1.0)), names.append("retension")
        if has_target and "target_length" in active:
            k = system.n_model_pars + 2
            index = system.length_index()
            events.append(_event(lambda t, y: y[index] - pars[k], 0.0)), names.append("target_length")
        for i, name in enumerate(DOMAIN_LIMITS):
            events.append(_event(lambda t, y, i=i: system.domain_limits(y, pars)[i], -1.0)), names.append(name)
        rtol = max(self.tolerance, RTOL_FLOOR)
        atol = rtol * (np.asarray(self.atol_scale) if self.atol_scale is not None else np.maximum(np.abs(y0), 1.0))
        t_end = float(grid[-1])
        non_finite_derivative = False

        def checked_rhs(t: float, y: Sequence[float]) -> list[float]:
            nonlocal non_finite_derivative
            derivatives = rhs(t, y)
            if not all(map(math.isfinite, derivatives)):
                non_finite_derivative = True
            return derivatives

        sol = solve_ivp(checked_rhs, (t0, t_end), np.asarray(y0, dtype=float), method="DOP853", t_eval=grid,
                        events=events or None, rtol=rtol, atol=atol)
        states = sol.y.T
        stop = "end"
        stop_time, stop_state = t_end, (states[-1] if len(states) else np.asarray(y0, dtype=float))
        if sol.status == 1:
            for name, t_ev, y_ev in zip(names, sol.t_events, sol.y_events):
                if len(t_ev):
                    stop, stop_time, stop_state = name, float(t_ev[0]), np.asarray(y_ev[0])
                    break
        elif sol.status == -1:
            stop = "non_finite" if non_finite_derivative or not np.all(np.isfinite(states)) else "failed"
            stop_time = float(sol.t[-1]) if len(sol.t) else t0
        finite = np.all(np.isfinite(states), axis=1) if len(states) else np.zeros(0, dtype=bool)
        if len(states) and not finite.all():
            first_bad = int(np.argmin(finite))
            states, times = states[:first_bad], sol.t[:first_bad]
            stop = "non_finite"
            stop_time = float(times[-1]) if len(times) else t0
            stop_state = states[-1] if len(states) else np.asarray(y0, dtype=float)
        else:
            times = sol.t
        if stop == "end" and not np.all(np.isfinite(stop_state)):
            stop = "non_finite"
        return SegmentResult(np.asarray(times), np.asarray(states), stop, stop_time, np.asarray(stop_state), int(sol.nfev))


def _event(function: Callable[[float, Sequence[float]], float], direction: float) -> Callable[[float, Sequence[float]], float]:
    def event(t: float, y: Sequence[float]) -> float:
        return function(t, y)

    event.terminal = True  # type: ignore[attr-defined]
    event.direction = direction  # type: ignore[attr-defined]
    return event
