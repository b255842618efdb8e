"""One run: segments of constant law, switched and ended by located events.

The driver owns the logic of events (what a slack tension or a reached target does);
the engines only propagate and say why they stopped.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tethersim.control.tension import CallableTension, TensionLaw
from tethersim.integrate.engines import HeyokaEngine, ScipyEngine, SegmentResult
from tethersim.integrate.problem import Event, Problem, ProblemError, RunStatus, Trajectory
from tethersim.integrate.system import DOMAIN_LIMITS, Scaling, SegmentSystem

__all__ = ["run"]


@dataclass
class _Segment:
    law: TensionLaw
    target: float | None
    index: int


def _form(problem: Problem) -> str:
    if problem.orbit.kind == "elliptic":
        return "elliptic"
    return "dimensionless" if problem.dimensionless else "circular"


def _scaling(problem: Problem, form: str) -> Scaling:
    if form != "dimensionless":
        return Scaling()
    omega = problem.orbit.rate(problem.params.mu)
    L = problem.orbit.radius  # type: ignore[union-attr]
    m = problem.params.total_mass
    return Scaling(time=1.0 / omega, length=L, tension=m * omega**2 * L, work=m * omega**2 * L**2)


def _orbit_state(problem: Problem) -> tuple[float, float, float, float]:
    o = problem.orbit
    if o.kind == "elliptic":
        return (o.r, o.r_dot, o.theta, o.theta_dot)  # type: ignore[union-attr]
    return (o.radius, 0.0, 0.0, o.rate(problem.params.mu))  # type: ignore[union-attr]


def _engine(problem: Problem, law: TensionLaw, scales: np.ndarray, time_scale: float) -> HeyokaEngine | ScipyEngine:
    settings = problem.solver
    if settings.engine == "heyoka" and law.compiled:
        return HeyokaEngine(settings.tolerance, scales, time_scale, settings.max_steps)
    return ScipyEngine(settings.tolerance, scales, settings.max_steps)


def _variable_scales(problem: Problem, form: str) -> tuple[np.ndarray, float]:
    """Scale of each integrated variable and of time, in integration units.

    Lengths scale with the largest length of the problem (initial, target or commanded),
    rates with that length times the reference rate omega, angles with 1 rad (the true
    anomaly with the total angle of the run), the work with ``m2 (omega l)^2``, time with
    ``1 / omega``. Both engines use them: heyoka integrates the scaled variables, scipy
    takes them as the scale of its absolute tolerance.
    """
    omega = problem.reference_rate()
    l_scale = max(problem.initial.l, problem.events.target_length or 0.0, getattr(problem.law, "l_c", 0.0), 1.0)
    work = problem.params.m2 * (omega * l_scale) ** 2
    if form == "dimensionless":
        L = problem.orbit.radius  # type: ignore[union-attr]
        m = problem.params.total_mass
        lam = l_scale / L
        return np.array([lam, lam, 1.0, 1.0, 1.0, 1.0, work / (m * omega**2 * L**2)]), 1.0
    tether = [l_scale, l_scale * omega, 1.0, omega, 1.0, omega]
    if form == "circular":
        return np.array([*tether, work]), 1.0 / omega
    r = _orbit_state(problem)[0]
    turns = max(1.0, omega * problem.duration)
    return np.array([r, r * omega, turns, omega, *tether, work]), 1.0 / omega


def run(problem: Problem, progress: Callable[[float], None] | None = None) -> Trajectory:
    """Integrate a problem to its end time or to a terminal event.

    Parameters
    ----------
    problem : Problem
    progress : callable, optional
        Called with the fraction of the duration done (0 to 1) as the run goes on.

    Returns
    -------
    Trajectory
        Samples on the output grid plus the instants of events, the status and the events.
    """
    form = _form(problem)
    if isinstance(problem.law, CallableTension) and form == "dimensionless":
        raise ProblemError("a Python-callable tension law needs the dimensional form (dimensionless = false)")
    scaling = _scaling(problem, form)
    omega = problem.orbit.rate(problem.params.mu)
    omega_ref = problem.reference_rate()
    orbit_state = _orbit_state(problem)
    ev = problem.events

    segments = [_Segment(problem.law, ev.target_length, 0)]
    if ev.on_target == "switch" and ev.law_after_target is not None:
        segments.append(_Segment(ev.law_after_target, None, 1))

    grid_si = np.arange(1, int(math.floor(problem.duration / problem.output_step + 1e-9)) + 1) * problem.output_step
    if grid_si.size == 0 or grid_si[-1] < problem.duration * (1 - 1e-12):
        grid_si = np.append(grid_si, problem.duration)
    grid = grid_si / scaling.time

    system = SegmentSystem(problem.formulation, form, type(segments[0].law))
    y = np.asarray(system.initial_vector(orbit_state, _tether_state(problem), scaling), dtype=float)
    t = 0.0
    times, states, flags, seg_ids = [np.array([0.0])], [y[None, :]], [], []
    events: list[Event] = []
    status = RunStatus.COMPLETED
    engine_names: set[str] = set()
    n_steps = 0
    start_wall = time.perf_counter()

    seg = segments[0]
    tension_on = True
    pars = system.parameter_vector(problem.params, omega, omega_ref, scaling, seg.law, True, seg.target,
                                   ev.minimum_length)
    tension_on, status = _start_law(_demand(system, seg.law, t, y, pars, scaling) * scaling.tension,
                                    ev.on_slack, 0.0, events)
    flags.append(np.array([tension_on]))
    seg_ids.append(np.array([0]))

    scales, time_scale = _variable_scales(problem, form)
    chunks = _chunks(grid, 50 if progress is not None else 1)
    chunk_index = 0
    resume = False
    while status is RunStatus.COMPLETED and chunk_index < len(chunks):
        chunk = chunks[chunk_index]
        remaining = chunk[chunk > t * (1 + 1e-15) + 1e-300]
        if remaining.size == 0:
            chunk_index += 1
            continue
        engine = _engine(problem, seg.law, scales, time_scale)
        engine_names.add(engine.name)
        pars = system.parameter_vector(problem.params, omega, omega_ref, scaling, seg.law, tension_on, seg.target,
                                       ev.minimum_length)
        # The events that can act now: the one zero of the law's demand that matters (none
        # for a law whose tension cannot change sign), the target, the length limits.
        active = set(DOMAIN_LIMITS)
        if seg.law.can_change_sign:
            active.add("slack" if tension_on or seg.law.kind == "length" else "retension")
        if seg.target is not None:
            active.add("target_length")
        kwargs = _callable_closures(system, seg.law, pars, tension_on) if isinstance(seg.law, CallableTension) else {}
        result: SegmentResult = engine.propagate(system, pars, y, t, remaining, seg.target is not None, active,
                                                 resume=resume, **kwargs)
        resume = True  # from here on, the same segment goes on from where this propagation stopped
        n_steps += result.n_steps
        _append(times, states, flags, seg_ids, result.times, result.states, tension_on, seg.index)
        t, y = result.stop_time, result.stop_state
        if result.stop == "end":
            if progress is not None:
                progress(min(1.0, t / grid[-1]))
            chunk_index += 1
            continue
        if result.stop in ("non_finite", "step_limit", "failed"):
            status = {"non_finite": RunStatus.NON_FINITE, "step_limit": RunStatus.STEP_LIMIT,
                      "failed": RunStatus.FAILED}[result.stop]
            events.append(Event(t * scaling.time, result.stop, status.value))
            break
        # A located event: record its state as a sample, then act on it.
        if result.stop not in active:
            continue  # cannot act in this state (e.g. a re-tension while taut)
        _append(times, states, flags, seg_ids, np.array([t]), y[None, :], tension_on, seg.index)
        t_si = t * scaling.time
        if result.stop == "slack":
            if ev.on_slack == "stop":
                status = RunStatus.SLACK
                events.append(Event(t_si, "slack", "the law asks for negative tension: run stopped"))
            else:
                tension_on = False
                events.append(Event(t_si, "slack", "the law asks for negative tension: tension clipped to zero"))
        elif result.stop == "retension":
            tension_on = True
            events.append(Event(t_si, "retension", "the law asks for positive tension again: clipping ends"))
        elif result.stop in DOMAIN_LIMITS:
            status = RunStatus.RETRACTED if result.stop == "retracted" else RunStatus.MASS_EXHAUSTED
            events.append(Event(t_si, result.stop, status.value))
        elif result.stop == "target_length":
            events.append(Event(t_si, "target_length", f"the tether reached {seg.target:.6g} m"))
            if ev.on_target == "stop":
                status = RunStatus.TARGET_REACHED
            else:
                seg = segments[1]
                system = SegmentSystem(problem.formulation, form, type(seg.law))
                resume = False
                events.append(Event(t_si, "law_switch", f"tension law switched to {seg.law.name!r}"))
                pars = system.parameter_vector(problem.params, omega, omega_ref, scaling, seg.law, True, None,
                                               ev.minimum_length)
                tension_on, status = _start_law(_demand(system, seg.law, t, y, pars, scaling) * scaling.tension,
                                                ev.on_slack, t_si, events)
    wall = time.perf_counter() - start_wall
    if status is RunStatus.COMPLETED:
        events.append(Event(float(grid_si[-1]), "end", "reached the end time"))
    if progress is not None:
        progress(1.0)
    return _trajectory(problem, form, scaling, omega, orbit_state[0], segments, times, states, flags, seg_ids,
                       status, events, "+".join(sorted(engine_names)) or problem.solver.engine, wall, n_steps)


def _start_law(demand: float, on_slack: str, t_si: float, events: list[Event]) -> tuple[bool, RunStatus]:
    """Whether a law starting now pulls (``tension_on``), and the status: a law that asks for
    negative tension [N] at its start stops the run or starts clipped, as ``on_slack`` says."""
    if demand >= 0.0:
        return True, RunStatus.COMPLETED
    if on_slack == "stop":
        events.append(Event(t_si, "slack", f"the law asks for {demand:.6g} N at its start: run stopped"))
        return False, RunStatus.SLACK
    events.append(Event(t_si, "slack", f"the law asks for {demand:.6g} N at its start: tension clipped to zero"))
    return False, RunStatus.COMPLETED


def _tether_state(problem: Problem) -> tuple[float, ...]:
    i = problem.initial
    return (i.l, i.l_dot, i.phi, i.phi_dot, i.alpha, i.alpha_dot)


def _chunks(grid: np.ndarray, n: int) -> list[np.ndarray]:
    return [c for c in np.array_split(grid, min(n, grid.size)) if c.size]


def _append(times: list, states: list, flags: list, seg_ids: list, t: np.ndarray, y: np.ndarray,
            tension_on: bool, index: int) -> None:
    if len(t) == 0:
        return
    if t[0] <= times[-1][-1]:  # an event exactly on the last sample: that sample already holds it
        t, y = t[1:], y[1:]
        if len(t) == 0:
            return
    times.append(np.asarray(t, dtype=float))
    states.append(np.asarray(y, dtype=float))
    flags.append(np.full(len(t), tension_on))
    seg_ids.append(np.full(len(t), index))


def _demand(system: SegmentSystem, law: TensionLaw, t: float, y: np.ndarray, pars: list[float], scaling: Scaling) -> float:
    if isinstance(law, CallableTension):
        return float(law.function(t, y[: system.n_state - 1])) / scaling.tension
    return float(system.demand(math, t, y, pars))


def _callable_closures(system: SegmentSystem, law: CallableTension, pars: list[float], tension_on: bool) -> dict:
    n = system.n_state - 1
    on = 1.0 if tension_on else 0.0

    def rhs(t: float, y: np.ndarray) -> list[float]:
        return system.derivatives(math, y, pars, on * float(law.function(t, y[:n])))

    def demand(t: float, y: np.ndarray) -> float:
        return float(law.function(t, y[:n]))

    return {"rhs": rhs, "demand": demand}


def _trajectory(problem: Problem, form: str, scaling: Scaling, omega: float, radius: float, segments: list[_Segment],
                times: list, states: list, flags: list, seg_ids: list, status: RunStatus, events: list[Event],
                engine: str, wall: float, n_steps: int) -> Trajectory:
    t_int = np.concatenate(times)
    y_int = np.concatenate(states)
    on = np.concatenate(flags)
    seg = np.concatenate(seg_ids)
    omega_ref = problem.reference_rate()
    tension = np.zeros(t_int.size)
    for segment in segments:
        mask = seg == segment.index
        if not mask.any():
            continue
        system = SegmentSystem(problem.formulation, form, type(segment.law))
        pars = system.parameter_vector(problem.params, omega, omega_ref, scaling, segment.law, True, segment.target,
                                       problem.events.minimum_length)
        if isinstance(segment.law, CallableTension):
            demand = np.array([segment.law.function(tt, yy[: system.n_state - 1]) for tt, yy in zip(t_int[mask], y_int[mask])])
        else:
            demand = np.asarray(system.demand(np, t_int[mask], list(y_int[mask].T), pars), dtype=float) * scaling.tension
            demand = np.broadcast_to(demand, (int(mask.sum()),))
        tension[mask] = np.where(on[mask] | (segment.law.kind == "length"), demand, 0.0)
    system = SegmentSystem(problem.formulation, form, type(segments[0].law))
    t_si, full, work = system.to_si(t_int, y_int, radius, omega, scaling)
    return Trajectory(time=t_si, state=full, tension=tension, tension_work=work, segment=seg, status=status,
                      events=events, engine=engine, wall_time=wall, n_steps=n_steps)
