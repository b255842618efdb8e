"""Speed of one run of the demo: tethersim against the plain scipy scripts a user would write.

The reference deployment is the demo scenario (``examples/demo.toml``: linear-feedback
deployment of a 25 km tether, formulation ``coupled``, 3 orbits) on its circular orbit and
on an elliptic orbit (perigee 300 km, apogee 360 km, same duration). tethersim is timed two
ways, warm (compile cache warm, one call made before timing):

* ``tethersim.integrate.run(problem)``: the integration and its trajectory;
* ``tethersim.simulate(problem)``: the call users make, which also computes the derived
  outputs and builds the xarray Dataset.

Against two baselines, each with the plain inlined right-hand side of the same equations
(``benchmarks/baselines.py``: the generated accelerations called directly, the feedback law
written inline, Python floats):

* ``scipy.integrate.solve_ivp(method="DOP853")``, the slack phase located by a terminal
  event and a restart;
* ``scipy.integrate.odeint`` (LSODA), which has no events: the tension is ``max(demand, 0)``.

**At equal achieved error.** Each baseline runs at ``rtol`` 1e-6, 1e-8 and 1e-10 (``atol``
``rtol`` times a scale per component). Its error is the largest of ``|phi - phi_ref|``,
``|alpha - alpha_ref|`` [rad] and ``|l - l_ref| / l_c`` over the 10 s output grid, against
DOP853 at ``rtol = 1e-13``. heyoka runs at the loosest tolerance of the scan 2e-5, 1e-5, 5e-6,
2e-6, ..., 1e-15 whose error is no worse; that is what is timed against that baseline. Two
checks of the reference are printed (DOP853 at 1e-12 and heyoka at 1e-16 against it).

**Timing.** For each case, baseline and tolerance, ``rounds`` rounds of one baseline run and
``per_round`` runs of each tethersim call (alternated), after a warm-up. A ratio is the median
over the rounds of the round's baseline time over the median tethersim time of the same
round, so that a slow spell of the shared machine that spans a round hits both sides of it.
The load average is printed beside each row.

**Goals.** ``simulate`` at least 60x DOP853 and at least 12x odeint at each tolerance. The
last line printed is the worst ``simulate`` ratio against its goal.

Run from the repository root::

    python benchmarks/single_run.py            # full run (~1-2 min with the compile cache warm)
    python benchmarks/single_run.py --quick    # smoke run: one round

The first run compiles one heyoka integrator per tolerance of the scan and orbit (66, cached
on disk under ``tethersim.integrate.cache_directory()``); it takes a few minutes more.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import tethersim  # noqa: E402
from tethersim.integrate import run  # noqa: E402

from baselines import (  # noqa: E402
    BASELINES,
    dop853_script,
    error,
    load_average,
    loosest_matching,
    on_grid,
    output_grid,
    paired_times,
    plain_system,
    reference_problems,
    with_tolerance,
)

REFERENCE_RTOL = 1e-13
CHECK_RTOL = 1e-12
CHECK_TOLERANCE = 1e-16
BASELINE_RTOLS = (1e-6, 1e-8, 1e-10)
HEYOKA_TOLERANCES = tuple(m * 10.0**-k for k in range(5, 16) for m in (5.0, 2.0, 1.0))[1:]
#: Goals of ``simulate`` against each baseline (times faster, per trajectory, equal error).
GOALS = {"DOP853": 60.0, "odeint": 12.0}


@dataclass
class Row:
    """One baseline at one tolerance, against tethersim at the matching tolerance."""

    case: str
    baseline: str
    rtol: float
    baseline_error: float
    tolerance: float
    heyoka_error: float
    matched: bool
    heyoka_steps: int
    baseline_rhs: int
    baseline_time: float = 0.0
    run_time: float = 0.0
    simulate_time: float = 0.0
    run_ratio: float = 0.0
    simulate_ratio: float = 0.0
    load: str = ""

    @property
    def goal(self) -> float:
        return GOALS[self.baseline]

    @property
    def met(self) -> bool:
        """Whether ``simulate`` reached its goal at equal error."""
        return self.matched and self.simulate_ratio >= self.goal


@dataclass
class Case:
    """The accuracy of every side on one problem, and the rows timed on it."""

    name: str
    reference_rtol: float
    check_rtol: float
    reference_check: float
    check_tolerance: float
    heyoka_check: float
    scan: dict[float, float]
    rows: list[Row] = field(default_factory=list)


def accuracy(name: str, problem: Any, rtols: Sequence[float] = BASELINE_RTOLS,
             tolerances: Sequence[float] = HEYOKA_TOLERANCES, reference_rtol: float = REFERENCE_RTOL,
             check_rtol: float = CHECK_RTOL, check_tolerance: float = CHECK_TOLERANCE) -> Case:
    """The errors of the baselines at ``rtols`` and of heyoka at ``tolerances``, and the
    heyoka tolerance that matches each baseline (the loosest whose error is no worse).
    The reference is DOP853 at ``reference_rtol``, checked by DOP853 at ``check_rtol`` and
    heyoka at ``check_tolerance``."""
    grid = output_grid(problem)
    l_scale = problem.law.l_c
    system = plain_system(problem)
    reference = dop853_script(problem, reference_rtol, system)
    reference_check = error(dop853_script(problem, check_rtol, system), reference, l_scale)
    heyoka_check = error(on_grid(run(with_tolerance(problem, check_tolerance)), grid), reference, l_scale)
    trajectories = {tol: run(with_tolerance(problem, tol)) for tol in tolerances}
    scan = {tol: error(on_grid(tr, grid), reference, l_scale) for tol, tr in trajectories.items()}
    case = Case(name, reference_rtol, check_rtol, reference_check, check_tolerance, heyoka_check, scan)
    for baseline, script in BASELINES.items():
        for rtol in rtols:
            result = script(problem, rtol, system)
            baseline_error = error(result, reference, l_scale)
            tolerance, matched = loosest_matching(scan, baseline_error)
            case.rows.append(Row(name, baseline, rtol, baseline_error, tolerance, scan[tolerance], matched,
                                 trajectories[tolerance].n_steps, result.n_rhs))
    return case


def time_rows(problem: Any, case: Case, rounds: int, per_round: int) -> None:
    """Time each row of ``case``: its baseline against ``run`` and ``simulate`` at its tolerance."""
    system = plain_system(problem)
    for row in case.rows:
        fast = with_tolerance(problem, row.tolerance)
        run(fast)
        tethersim.simulate(fast)  # warm: the integrator in memory, the lazy imports done
        script = BASELINES[row.baseline]
        paired = paired_times(lambda: script(problem, row.rtol, system),
                              {"run": lambda: run(fast), "simulate": lambda: tethersim.simulate(fast)},
                              rounds, per_round)
        row.baseline_time = statistics.median(paired.slow)
        row.run_time, row.simulate_time = paired.median("run"), paired.median("simulate")
        row.run_ratio, row.simulate_ratio = paired.ratio("run"), paired.ratio("simulate")
        row.load = load_average()


def worst(rows: Sequence[Row]) -> Row:
    """The row whose ``simulate`` ratio is smallest against its goal (an unmatched row first)."""
    return min(rows, key=lambda r: (r.matched, r.simulate_ratio / r.goal))


def verdict(row: Row) -> str:
    """The last line: the worst ``simulate`` ratio, where it is, and whether its goal is met."""
    note = "" if row.matched else " (heyoka did not reach the baseline's error: the ratio overstates its speed)"
    return (f"worst simulate ratio: {row.case}, {row.baseline} at rtol {row.rtol:.0e}: {row.simulate_ratio:.1f}x "
            f"(goal {row.goal:.0f}x): {'met' if row.met else 'NOT met'}{note}")


def report(cases: Sequence[Case], rounds: int, per_round: int, quick: bool) -> list[str]:
    """The printed lines; the last one is :func:`verdict` of the worst row."""
    lines = [f"tethersim single-run benchmark: demo deployment, coupled, 3 orbits ({'quick' if quick else 'full'}; "
             f"python {sys.version.split()[0]}; {load_average()} at the end)",
             "error = max over the 10 s grid of |dphi|, |dalpha| [rad], |dl|/l_c against DOP853 at a tight rtol", ""]
    for case in cases:
        lines.append(f"{case.name}: reference DOP853 at rtol {case.reference_rtol:g}; checks: DOP853 at rtol {case.check_rtol:g} {case.reference_check:.1e}, "
                     f"heyoka at tol {case.check_tolerance:g} {case.heyoka_check:.1e}")
        lines.append("  heyoka scan (tol:error): " + "  ".join(f"{t:.0e}:{e:.1e}" for t, e in case.scan.items()))
    lines.append("")
    header = (f"{'orbit':<9} {'baseline':<8} {'rtol':>6} {'error':>8} {'rhs':>6} | {'heyoka tol':>10} {'error':>8} "
              f"{'steps':>5} | {'base [ms]':>9} {'run [ms]':>8} {'sim [ms]':>8} | {'run x':>6} {'sim x':>6} "
              f"{'goal':>5} {'simulate':>8} | load 1/5/15 min")
    lines += [header, "-" * len(header)]
    for case in cases:
        for r in case.rows:
            lines.append(
                f"{r.case:<9} {r.baseline:<8} {r.rtol:>6.0e} {r.baseline_error:>8.1e} {r.baseline_rhs:>6d} | "
                f"{r.tolerance:>10.0e} {r.heyoka_error:>8.1e}{'' if r.matched else '*'} {r.heyoka_steps:>5d} | "
                f"{1e3 * r.baseline_time:>9.1f} {1e3 * r.run_time:>8.2f} {1e3 * r.simulate_time:>8.2f} | "
                f"{r.run_ratio:>5.0f}x {r.simulate_ratio:>5.1f}x {r.goal:>4.0f}x {'met' if r.met else 'NOT met':>8} | "
                f"{r.load.removeprefix('load ')}")
    rows = [r for case in cases for r in case.rows]
    if not all(r.matched for r in rows):
        lines.append("* heyoka did not reach the baseline's error at any tolerance of the scan")
    lines.append(f"rhs: right-hand sides of the baseline; steps: heyoka's; times: medians; ratios: median over "
                 f"{rounds} rounds of the baseline / the median tethersim time of the round ({per_round} runs "
                 f"of each per round); run = tethersim.integrate.run, sim = tethersim.simulate")
    lines.append("")
    lines.append(verdict(worst(rows)))
    return lines


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark and print its table; the last line is the worst ratio against its goal."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: one round")
    args = parser.parse_args(argv)
    rounds, per_round = (1, 1) if args.quick else (9, 3)
    cases = []
    for name, problem in reference_problems().items():
        case = accuracy(name, problem)
        time_rows(problem, case, rounds, per_round)
        cases.append(case)
    print("\n".join(report(cases, rounds, per_round, args.quick)))


if __name__ == "__main__":
    main()
