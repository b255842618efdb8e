"""Nominal programmes resolved when a run starts: each tracking phase gets the run it tracks.

A phase whose law is a :class:`~tethersim.control.tabulated.NominalTracking` tracks the run
of the same problem with the tracking's nominal law in its place. :func:`resolve_nominal_programmes`
integrates that reference run (the problem up to and including the phase, earlier programmes
already resolved, without release) and replaces the phase's law by the
:class:`~tethersim.control.tabulated.NominalProgramme` of its samples in the phase, from the
instant the phase starts. :func:`tethersim.integrate.run` calls it first, so reading or
checking a scenario never integrates.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from tethersim.control.tabulated import NominalTracking
from tethersim.integrate.problem import Problem, ProblemError, Trajectory

__all__ = ["has_nominal_programmes", "resolve_nominal_programmes"]


def has_nominal_programmes(problem: Problem) -> bool:
    """Whether a phase of ``problem`` tracks a nominal run still to be made."""
    return any(isinstance(phase.law, NominalTracking) for phase in problem.phases)


def resolve_nominal_programmes(problem: Problem, integrate: Callable[[Problem], Trajectory]) -> Problem:
    """``problem`` with each nominal tracking replaced by the programme of its nominal run.

    Parameters
    ----------
    problem : Problem
    integrate : callable
        Runs a problem without nominal trackings (the run driver).

    Returns
    -------
    Problem
        ``problem`` itself when no phase tracks a nominal run.

    Raises
    ------
    ProblemError
        If the problem's laws set the exit tension (a programme tracks the Lagrangian tension
        of its nominal run), or a nominal run never reaches its phase.
    """
    tracked = [i for i, phase in enumerate(problem.phases) if isinstance(phase.law, NominalTracking)]
    if not tracked:
        return problem
    if problem.tension_reference != "lagrangian":
        raise ProblemError('tension_reference = "exit": a nominal_programme tracks the Lagrangian tension of its '
                           'nominal run; expected "lagrangian"')
    phases = list(problem.phases)
    for i in tracked:
        tracking = phases[i].law
        assert isinstance(tracking, NominalTracking)
        nominal_phases = (*phases[:i], dataclasses.replace(phases[i], law=tracking.nominal))
        reference = integrate(dataclasses.replace(problem, phases=nominal_phases, release=None))
        inside = np.flatnonzero(np.asarray(reference.segment) == i)
        if inside.size < 2:
            raise ProblemError(f"phases[{i}].tension: the nominal run never reaches this phase, or ends at "
                               f"its start ({reference.status.value}); there is nothing to track")
        first = inside[0] - 1 if inside[0] > 0 else inside[0]  # the switch instant closes the phase before
        knots = slice(first, inside[-1] + 1)
        tension = np.array(reference.tension[knots], dtype=float)
        if first < inside[0] and inside.size >= 4:
            # The switch sample carries the tension of the phase before; the nominal law's own
            # tension there is extrapolated from the phase's first four samples (a cubic: error
            # of order h^4 times the fourth derivative of P, h the output step).
            fit = np.polyfit(reference.time[inside[:4]] - reference.time[first], reference.tension[inside[:4]], 3)
            tension[0] = np.polyval(fit, 0.0)
        samples = dataclasses.replace(reference, time=reference.time[knots], state=reference.state[knots],
                                      tension=tension)
        phases[i] = dataclasses.replace(phases[i], law=tracking.programme(samples))
    return dataclasses.replace(problem, phases=tuple(phases))
