"""Speed of one run: tethersim's default engine against a plain scipy script.

The reference deployment is the demo scenario (``examples/demo.toml``: linear-feedback
deployment of a 25 km tether, formulation ``coupled``, 3 orbits) on its circular orbit and
on an elliptic orbit (perigee 300 km, apogee 360 km). Each case is integrated twice:

* by tethersim's default engine, ``tethersim.integrate.run`` with heyoka;
* by a plain script: scipy ``solve_ivp(method="DOP853")`` with a pure-Python right-hand
  side that calls the same generated equations (``tethersim.model.equations``) with
  ``math`` and writes the linear feedback law inline.

The demo starts with a slack phase (the law asks for ``P < 0`` while the tether is short, and
the scenario clips the tension to zero). The script reproduces it the way a script would: a
terminal ``solve_ivp`` event on the sign of the law's demand, and a restart with the tension
switched on or off. Both sides therefore integrate the same piecewise-smooth problem with the
same located switches. The script integrates only the physical state; tethersim also
integrates the work of the tension as a quadrature (one more variable), which is not
counted in its favour.

Accuracy is matched, not tolerances. The tight reference is the script at ``rtol = 1e-13``
(an independent method, so that neither side is judged against itself). The error of a run is the largest of
``|phi - phi_ref|``, ``|alpha - alpha_ref|`` [rad] and ``|l - l_ref| / l_c`` over the 10 s
output grid. The script runs at ``rtol`` (1e-10 by default, ``atol`` scaled per component);
heyoka runs at the largest tolerance of the scan 1e-8, 5e-9, 2e-9, 1e-9, ..., 1e-18 whose error is at
most the script's. (heyoka's tolerance sets its Taylor order; tolerances that give the same
order give the same steps.)
Two checks of the reference are printed: the script at ``rtol = 1e-12`` and heyoka at 1e-16,
both against it; the second also shows that both sides integrate the same problem.

Times are warm medians of repeated runs, interleaved in rounds (one script run, then six heyoka
runs); the ratio is the median over the rounds of each round's script time over the median
heyoka time of the same round, so that a slow spell of a shared machine that spans a round
hits both sides of its ratio. It is measured in this process. The cold start (a fresh
interpreter, compile cache on disk warm) is measured in a subprocess.

Run from the repository root::

    python benchmarks/single_run.py            # full run
    python benchmarks/single_run.py --quick    # smoke run: fewer repeats
    python benchmarks/single_run.py --rtol 1e-9

The first run compiles one heyoka integrator per tolerance of the scan and orbit (cached on
disk under ``tethersim.integrate.cache_directory()``); later runs take well under a minute.

The last line printed is the speed ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from tethersim.integrate import EllipticOrbit, Problem, SolverSettings, Trajectory, run
from tethersim.model import equations
from tethersim.model.parameters import CENTRAL_BODIES
from tethersim.io.scenario import Scenario

REPO = Path(__file__).resolve().parent.parent
DEMO = REPO / "examples" / "demo.toml"
REFERENCE_RTOL = 1e-13
CHECK_RTOL = 1e-12
CHECK_TOLERANCE = 1e-16
HEYOKA_TOLERANCES = tuple(m * 10.0**-k for k in range(8, 19) for m in (5.0, 2.0, 1.0))[1:]
COLD_START_GOAL = 1.5  # s
SPEED_GOAL = 80.0


# -- the reference deployment ---------------------------------------------------------------


def reference_problems() -> dict[str, Problem]:
    """The demo deployment on a circular and on an elliptic orbit.

    Returns
    -------
    dict of str to Problem
        ``"circular"``: the demo as written (330 km). ``"elliptic"``: the same deployment on
        the orbit of perigee 300 km and apogee 360 km, starting at perigee.
    """
    demo = Scenario.from_toml(DEMO).to_problem()
    earth = CENTRAL_BODIES["earth"]
    orbit = EllipticOrbit.from_perigee_apogee(earth.mu, earth.radius + 300e3, earth.radius + 360e3, 0.0)
    assert demo.formulation == "coupled" and demo.law.name == "linear_feedback"
    return {"circular": demo, "elliptic": dataclasses.replace(demo, orbit=orbit)}


def with_tolerance(problem: Problem, tolerance: float) -> Problem:
    """The problem on the heyoka engine at ``tolerance``."""
    return dataclasses.replace(problem, solver=SolverSettings(engine="heyoka", tolerance=tolerance))


def output_grid(problem: Problem) -> np.ndarray:
    """Output times [s] after t = 0: every ``output_step``, and the end time."""
    n = int(math.floor(problem.duration / problem.output_step + 1e-9))
    grid = np.arange(1, n + 1) * problem.output_step
    if grid[-1] < problem.duration * (1 - 1e-12):
        grid = np.append(grid, problem.duration)
    return grid


# -- the plain scipy script -------------------------------------------------------------------


@dataclass
class ScriptResult:
    """What the script returns: the output grid and the tether coordinates on it."""

    time: np.ndarray
    l: np.ndarray
    phi: np.ndarray
    alpha: np.ndarray
    n_rhs: int
    n_switches: int


def scipy_script(problem: Problem, rtol: float) -> ScriptResult:
    """Integrate ``problem`` the way a plain script would, with ``solve_ivp`` DOP853.

    Parameters
    ----------
    problem : Problem
        A ``linear_feedback`` deployment (circular or elliptic orbit) with ``on_slack = "clip"``.
    rtol : float
        Relative tolerance; ``atol`` is ``rtol`` times a scale of each component (``l_c`` for
        lengths, the orbit radius for ``r``, 1 rad for angles, times ``omega`` for rates).

    Returns
    -------
    ScriptResult
    """
    p = problem.params
    law = problem.law
    a, b, c, l_c = law.a, law.b, law.c, law.l_c
    omega = problem.reference_rate()
    m = p.m1_0 + p.m2
    elliptic = problem.orbit.kind == "elliptic"
    acc = equations(problem.formulation, "elliptic" if elliptic else "circular").accelerations
    if elliptic:
        o = problem.orbit
        params = (p.m1_0, p.m2, p.rho, p.Ix, p.Iy, p.Iz, p.Delta, p.mu)
        y0 = [o.r, o.r_dot, o.theta, o.theta_dot]
        scale = [o.r, o.r * omega, 1.0, omega]
    else:
        params = (p.m1_0, p.m2, p.rho, p.Ix, p.Iy, p.Iz, p.Delta, omega)
        y0, scale = [], []
    i = problem.initial
    y0 += [i.l, i.l_dot, i.phi, i.phi_dot, i.alpha, i.alpha_dot]
    scale += [l_c, l_c * omega, 1.0, omega, 1.0, omega]
    k = 4 if elliptic else 0  # index of l in the state

    def demand(t, y):
        # Linear feedback P = m_star omega^2 [a (l - l_c) + b l_dot / omega + c l_c], with
        # I_C = m_star l^2 and m_star = (2 m1 + m_t)(2 m2 + m_t) / (4 m) - m_t / 6.
        l, l_dot = y[k], y[k + 1]
        m_t = p.rho * l
        m_star = (2 * (p.m1_0 - m_t) + m_t) * (2 * p.m2 + m_t) / (4 * m) - m_t / 6
        return m_star * omega**2 * (a * (l - l_c) + b * l_dot / omega + c * l_c)

    def rhs(t, y, on):
        y = y.tolist()  # Python floats: arithmetic on numpy scalars is several times slower
        tension = demand(t, y) if on else 0.0
        dd = acc(y, params, tension, math)
        out = []
        for rate, second in zip(y[1::2], dd):
            out += [rate, second]
        return out

    def slack(t, y, on):
        return demand(t, y)

    slack.terminal = True

    grid = output_grid(problem)
    atol = rtol * np.array(scale)
    t, y = 0.0, np.array(y0)
    on = demand(t, y) >= 0.0
    times, states, n_rhs, n_switches = [], [], 0, 0
    while True:
        # Taut: stop where the demand falls through zero; slack: where it rises through zero.
        slack.direction = -1.0 if on else 1.0
        sol = solve_ivp(rhs, (t, problem.duration), y, method="DOP853", t_eval=grid[grid > t],
                        events=slack, args=(on,), rtol=rtol, atol=atol)
        times.append(sol.t)
        states.append(sol.y)
        n_rhs += sol.nfev
        if sol.status != 1:
            break
        t, y, on = float(sol.t_events[0][0]), sol.y_events[0][0], not on
        n_switches += 1
    if sol.status != 0:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    y_all = np.concatenate(states, axis=1)
    return ScriptResult(np.concatenate(times), y_all[k], y_all[k + 2], y_all[k + 4], n_rhs, n_switches)


# -- accuracy -------------------------------------------------------------------------------


def on_grid(trajectory: Trajectory, grid: np.ndarray) -> ScriptResult:
    """The tether coordinates of a tethersim trajectory at the output grid (event rows dropped)."""
    rows = np.searchsorted(trajectory.time, grid)
    rows = np.minimum(rows, trajectory.time.size - 1)
    if not np.array_equal(trajectory.time[rows], grid):
        raise RuntimeError("the trajectory does not hold every output time")
    s = trajectory.state[rows]
    return ScriptResult(grid, s[:, 4], s[:, 6], s[:, 8], trajectory.n_steps, 0)


def error(result: ScriptResult, reference: ScriptResult, l_scale: float) -> float:
    """Largest of |phi - phi_ref|, |alpha - alpha_ref| [rad] and |l - l_ref| / l_scale on the grid."""
    if not np.array_equal(result.time, reference.time):
        raise RuntimeError("the two results are not on the same grid")
    return float(max(np.max(np.abs(result.phi - reference.phi)),
                     np.max(np.abs(result.alpha - reference.alpha)),
                     np.max(np.abs(result.l - reference.l)) / l_scale))


# -- timing -----------------------------------------------------------------------------------


def interleaved_times(fast: Callable[[], object], slow: Callable[[], object], rounds: int,
                      fast_per_round: int) -> tuple[list[float], list[float]]:
    """Wall times [s] of ``slow`` once and ``fast`` ``fast_per_round`` times, in each of ``rounds``."""
    fast_times, slow_times = [], []
    for _ in range(rounds):
        start = time.perf_counter()
        slow()
        slow_times.append(time.perf_counter() - start)
        for _ in range(fast_per_round):
            start = time.perf_counter()
            fast()
            fast_times.append(time.perf_counter() - start)
    return fast_times, slow_times


COLD_START_CHILD = """
import json, sys, time
t_spawn = float(sys.argv[1])
t0 = time.time()
import heyoka, tethersim, tethersim.simulation
t1 = time.time()
ds = tethersim.simulate(sys.argv[2])
t2 = time.time()
print(json.dumps({"interpreter": t0 - t_spawn, "imports": t1 - t0, "simulate": t2 - t1,
                  "first_result": t2 - t_spawn, "status": ds.attrs.get("status", "?")}))
"""


def cold_start(repeats: int) -> dict[str, Any]:
    """Median times [s] of a fresh interpreter running ``tethersim.simulate(demo)`` once.

    The first subprocess warms the disk cache and is not counted. ``first_result`` runs from
    just before the spawn to the return of ``simulate``; ``imports`` is ``import heyoka,
    tethersim, tethersim.simulation``; ``simulate`` is the first call (its lazy imports, the
    cache load, the integration and the Dataset).
    """
    samples = []
    for _ in range(repeats + 1):
        proc = subprocess.run([sys.executable, "-c", COLD_START_CHILD, repr(time.time()), str(DEMO)],
                              capture_output=True, text=True, check=True, cwd=REPO)
        samples.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    samples = samples[1:]
    out = {key: statistics.median(s[key] for s in samples) for key in ("interpreter", "imports", "simulate", "first_result")}
    out["status"] = samples[0]["status"]
    return out


# -- the benchmark ----------------------------------------------------------------------------


@dataclass
class Case:
    """Measured numbers of one orbit."""

    name: str
    scipy_error: float
    heyoka_tolerance: float
    heyoka_error: float
    scipy_time: float
    heyoka_time: float
    best_ratio: float
    paired_ratio: float
    heyoka_engine_time: float
    heyoka_steps: int
    scipy_rhs: int
    scan: dict[float, float]
    script_check: float
    heyoka_check: float

    @property
    def matched(self) -> bool:
        """Whether heyoka reached the script's error at some tolerance of the scan."""
        return self.heyoka_error <= self.scipy_error

    @property
    def ratio(self) -> float:
        """The median over the timing rounds of the round's script time over the median heyoka
        time of the same round (a slow spell of the machine that spans a round cancels)."""
        return self.paired_ratio


def benchmark_case(name: str, problem: Problem, rtol: float, rounds: int, heyoka_per_round: int) -> Case:
    """Match the accuracy of the two sides on one problem, then time them warm.

    Parameters
    ----------
    name : str
    problem : Problem
    rtol : float
        Relative tolerance of the scipy script.
    rounds, heyoka_per_round : int
        Timing rounds; each runs the script once and heyoka ``heyoka_per_round`` times.

    Returns
    -------
    Case
    """
    grid = output_grid(problem)
    l_scale = problem.law.l_c
    reference = scipy_script(problem, REFERENCE_RTOL)
    script_check = error(scipy_script(problem, CHECK_RTOL), reference, l_scale)
    heyoka_check = error(on_grid(run(with_tolerance(problem, CHECK_TOLERANCE)), grid), reference, l_scale)
    script = scipy_script(problem, rtol)  # also the warm-up of the script
    scipy_error = error(script, reference, l_scale)

    scan = {tol: error(on_grid(run(with_tolerance(problem, tol)), grid), reference, l_scale)
            for tol in HEYOKA_TOLERANCES}
    matching = [tol for tol in HEYOKA_TOLERANCES if scan[tol] <= scipy_error]
    tolerance = max(matching) if matching else min(HEYOKA_TOLERANCES)
    fast = with_tolerance(problem, tolerance)
    trajectory = run(fast)  # warm-up: the compiled integrator is now in memory

    engine_times: list[float] = []

    def heyoka_run() -> None:
        engine_times.append(run(fast).wall_time)

    heyoka_times, scipy_times = interleaved_times(heyoka_run, lambda: scipy_script(problem, rtol),
                                                  rounds, heyoka_per_round)
    paired = [script_time / statistics.median(heyoka_times[i * heyoka_per_round:(i + 1) * heyoka_per_round])
              for i, script_time in enumerate(scipy_times)]
    return Case(name, scipy_error, tolerance, scan[tolerance], statistics.median(scipy_times),
                statistics.median(heyoka_times), min(scipy_times) / min(heyoka_times), statistics.median(paired),
                statistics.median(engine_times), trajectory.n_steps, script.n_rhs, scan, script_check,
                heyoka_check)


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark and print a table; the last line is the speed ratio."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: fewer repeats")
    parser.add_argument("--rtol", type=float, default=1e-10, help="rtol of the scipy script (default 1e-10)")
    args = parser.parse_args(argv)
    rounds, per_round, cold_repeats = (1, 5, 1) if args.quick else (9, 6, 3)

    cases = [benchmark_case(name, problem, args.rtol, rounds, per_round)
             for name, problem in reference_problems().items()]
    cold = cold_start(cold_repeats)

    print(f"tethersim single-run benchmark: demo deployment, coupled, 3 orbits"
          f" ({'quick' if args.quick else 'full'}; python {sys.version.split()[0]})")
    print(f"error = max over the 10 s grid of |dphi|, |dalpha| [rad], |dl|/l_c against the script at rtol {REFERENCE_RTOL:g}")
    print()
    for case in cases:
        print(f"{case.name}: reference checks: script at rtol {CHECK_RTOL:g} {case.script_check:.1e}, "
              f"heyoka at tol {CHECK_TOLERANCE:g} {case.heyoka_check:.1e}")
        scan = "  ".join(f"{tol:.0e}:{err:.1e}" for tol, err in case.scan.items())
        print(f"  heyoka tolerance scan (tol:error): {scan}")
    print()
    header = f"{'orbit':<9} {'scipy rtol':>10} {'error':>8} {'heyoka tol':>10} {'error':>8} " \
             f"{'scipy [ms]':>10} {'heyoka [ms]':>11} {'engine [ms]':>11} {'steps':>6} {'rhs calls':>9} {'ratio':>7} {'(min)':>6}"
    print(header)
    print("-" * len(header))
    for c in cases:
        print(f"{c.name:<9} {args.rtol:>10.0e} {c.scipy_error:>8.1e} {c.heyoka_tolerance:>10.0e} {c.heyoka_error:>8.1e} "
              f"{1e3 * c.scipy_time:>10.1f} {1e3 * c.heyoka_time:>11.2f} {1e3 * c.heyoka_engine_time:>11.2f} "
              f"{c.heyoka_steps:>6d} {c.scipy_rhs:>9d} {c.ratio:>6.0f}x{'' if c.matched else '*'} {c.best_ratio:>5.0f}x")
    if not all(c.matched for c in cases):
        print("* heyoka did not reach the script's error at any tolerance of the scan: the ratio compares "
              "a less accurate heyoka run and overstates its speed")
    print("heyoka [ms]: one call of tethersim.integrate.run; engine [ms]: its integration part (Trajectory.wall_time)")
    print(f"timing: {rounds} rounds of one scipy run and {per_round} heyoka runs, after a warm-up; times are medians; "
          "ratio: median over the rounds of scipy / heyoka within the round; (min): ratio of the fastest runs")
    print()
    verdict = "within" if cold["first_result"] <= COLD_START_GOAL else "NOT within"
    print(f"cold start (fresh interpreter, disk cache warm, median of {cold_repeats}): first result of "
          f"simulate('examples/demo.toml') after {cold['first_result']:.2f} s, {verdict} {COLD_START_GOAL} s "
          f"[interpreter {cold['interpreter']:.2f} s, import heyoka+tethersim {cold['imports']:.2f} s, "
          f"first simulate {cold['simulate']:.2f} s; status {cold['status']}]")
    slow = [c.name for c in cases if c.ratio < SPEED_GOAL]
    print(f"speed goal {SPEED_GOAL:.0f}x per trajectory: {'met' if not slow else 'NOT met for ' + ', '.join(slow)}")
    print("speed ratio (scipy/heyoka, warm, per trajectory, equal error): "
          + ", ".join(f"{c.name} {c.ratio:.0f}x{'' if c.matched else ' (error not matched)'}" for c in cases))


if __name__ == "__main__":
    main()
