"""What tethersim costs around an integration, each cost as a ratio measured in this run.

(a) **simulate against run**: a warm ``tethersim.simulate(scenario)`` of the demo against
    ``tethersim.integrate.run`` of its problem (the derived outputs and the Dataset are the
    difference). Goal: within 1.5x.
(b) **progress callback**: heyoka's steps of the demo with and without
    ``integrate.run(problem, progress=...)``. Goal: equal.
(c) **command line**: a ``tethersim run examples/demo.toml -o x.nc`` process (the
    virtual environment's ``tethersim``, cache warm) against ``python -c "import heyoka,
    xarray"``, the imports it cannot avoid. Goal: within 1.5x.
(d) **scipy right-hand side per call**: the function the scipy engine gives DOP853
    on the demo (taut phase), against the plain inlined script's right-hand side
    (``baselines.plain_system``) at the same states; also the engine's right-hand side as it
    was before it was generated (``ScipyEngine.generated_code = False``: the system's
    functions evaluated at every call). Goal: within 2x.

Every ratio is paired: each round times both sides, the ratio is the median over the rounds
of the round's ratio. The load average is printed beside each.

Run from the repository root::

    python benchmarks/overhead.py            # ~30-60 s
    python benchmarks/overhead.py --quick
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import tethersim  # noqa: E402
from tethersim.integrate import run  # noqa: E402

from baselines import (  # noqa: E402
    DEMO,
    REPO,
    demo_scenario,
    load_average,
    paired_ratio,
    paired_times,
    plain_system,
    wall_time,
    with_tolerance,
)

GOALS = {"simulate_vs_run": 1.5, "cli_vs_imports": 1.5, "scipy_rhs_vs_plain": 2.0}


@dataclass
class Result:
    """One measured overhead and its goal."""

    label: str
    value: float
    goal: float
    met: bool
    detail: str
    load: str

    def line(self) -> str:
        return (f"{self.label}: {self.value:.2f}{'x' if self.goal else ''} "
                f"(goal {'within ' + format(self.goal, 'g') + 'x' if self.goal else 'equal'}): "
                f"{'met' if self.met else 'NOT met'}  [{self.detail}; {self.load}]")


# -- (a) simulate against run ------------------------------------------------------------------


def simulate_against_run(rounds: int, per_round: int) -> Result:
    scenario = demo_scenario()
    problem = scenario.to_problem()
    tethersim.simulate(scenario)
    run(problem)  # warm: compile cache, lazy imports
    paired = paired_times(lambda: tethersim.simulate(scenario), {"run": lambda: run(problem)}, rounds, per_round)
    ratio = paired.ratio("run")
    return Result("(a) warm simulate(demo) / integrate.run(demo)", ratio, GOALS["simulate_vs_run"],
                  ratio <= GOALS["simulate_vs_run"],
                  f"simulate {1e3 * statistics.median(paired.slow):.2f} ms, run {1e3 * paired.median('run'):.2f} ms, "
                  f"{rounds} rounds", load_average())


# -- (b) progress callback ---------------------------------------------------------------------


def steps_with_progress(problem: Any) -> tuple[int, int, int]:
    """heyoka's steps without and with a progress callback, and the number of its calls."""
    calls: list[float] = []
    without = run(problem).n_steps
    with_callback = run(problem, progress=calls.append).n_steps
    return without, with_callback, len(calls)


def progress_steps() -> Result:
    without, with_callback, n_calls = steps_with_progress(demo_scenario().to_problem())
    return Result("(b) heyoka steps with / without a progress callback", with_callback / without, 0.0,
                  with_callback == without, f"{with_callback} steps with ({n_calls} calls), {without} without",
                  load_average())


# -- (c) the command line ----------------------------------------------------------------------


def process_time(command: Sequence[str]) -> float:
    """Wall time [s] of a process, from spawn to exit (it must succeed)."""
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, cwd=REPO)
    return time.perf_counter() - start


def cli_against_imports(rounds: int) -> Result:
    bin_dir = REPO / ".venv" / "bin"
    cli, python = bin_dir / "tethersim", bin_dir / "python"
    with tempfile.TemporaryDirectory() as folder:
        output = str(Path(folder) / "x.nc")
        run_cli = [str(cli), "run", str(DEMO), "-o", output]
        imports = [str(python), "-c", "import heyoka, xarray"]
        process_time(run_cli), process_time(imports)  # warm: compile cache, file cache
        cli_times, import_times = [], []
        for _ in range(rounds):
            cli_times.append(process_time(run_cli))
            import_times.append(process_time(imports))
    ratio = paired_ratio(cli_times, [[t] for t in import_times])
    return Result("(c) tethersim run demo.toml -o x.nc / python -c 'import heyoka, xarray'", ratio,
                  GOALS["cli_vs_imports"], ratio <= GOALS["cli_vs_imports"],
                  f"process {statistics.median(cli_times):.2f} s, imports {statistics.median(import_times):.2f} s, "
                  f"median of {rounds}", load_average())


# -- (d) the scipy engine's right-hand side ----------------------------------------------------


def scipy_right_hand_side(problem: Any, generated: bool = True, n_record: int = 200
                          ) -> tuple[Callable, list[tuple[float, np.ndarray]]]:
    """The right-hand side the scipy engine gives DOP853 in the last propagation of a run of
    ``problem`` (the demo's taut phase), and the first ``n_record`` calls' arguments.

    ``scipy.integrate.DOP853`` is looked up by the engine at each propagation; it is replaced
    for the run by a spy that keeps the function and records the arguments it is called with.
    """
    import scipy.integrate

    from tethersim.integrate import ScipyEngine

    original, before = scipy.integrate.DOP853, ScipyEngine.generated_code
    captured: list[tuple[Callable, list]] = []

    def spy(fun: Callable, t0: float, y0: Any, t_bound: float, **options: Any) -> Any:
        calls: list[tuple[float, np.ndarray]] = []

        def recording(t: float, y: np.ndarray) -> Any:
            if len(calls) < n_record:
                calls.append((t, y.copy()))
            return fun(t, y)
        captured.append((fun, calls))
        return original(recording, t0, y0, t_bound, **options)

    scipy.integrate.DOP853 = spy  # type: ignore[assignment, misc]
    ScipyEngine.generated_code = generated
    try:
        run(with_tolerance(problem, 1e-10, engine="scipy"))
    finally:
        scipy.integrate.DOP853 = original  # type: ignore[misc]
        ScipyEngine.generated_code = before
    return captured[-1]


def per_call(function: Callable, calls: Sequence[tuple], repeats: int) -> float:
    """Seconds per call of ``function`` over the recorded arguments, ``repeats`` times over."""
    def loop() -> None:
        for _ in range(repeats):
            for args in calls:
                function(*args)
    return wall_time(loop) / (repeats * len(calls))


def rhs_per_call(rounds: int, repeats: int) -> tuple[Result, str]:
    problem = demo_scenario().to_problem()
    new, calls = scipy_right_hand_side(problem, generated=True)
    old, _ = scipy_right_hand_side(problem, generated=False)
    plain = plain_system(problem)
    n = len(plain.y0)
    # The propagation starts where the demand rises through zero (located to round-off):
    # only the states where the law is on, which both sides then evaluate.
    taut = [(t, y) for t, y in calls if plain.demand(t, y) > 0.0]
    if len(taut) < len(calls) // 2:
        raise RuntimeError("the last propagation of the demo is not taut: the plain script would compute no law")
    calls = taut
    plain_calls = [(t, y[:n].copy(), True) for t, y in calls]  # the physical state only, taut
    per_call(new, calls, 2), per_call(old, calls, 2), per_call(plain.rhs, plain_calls, 2)  # warm
    new_times, old_times, plain_times = [], [], []
    for _ in range(rounds):
        plain_times.append(per_call(plain.rhs, plain_calls, repeats))
        new_times.append(per_call(new, calls, repeats))
        old_times.append(per_call(old, calls, repeats))
    ratio = paired_ratio(new_times, [[t] for t in plain_times])
    old_ratio = paired_ratio(old_times, [[t] for t in plain_times])
    load = load_average()
    detail = (f"generated {1e6 * statistics.median(new_times):.2f} us, plain script "
              f"{1e6 * statistics.median(plain_times):.2f} us per call (fastest rounds {1e6 * min(new_times):.2f} "
              f"and {1e6 * min(plain_times):.2f} us: {min(new_times) / min(plain_times):.2f}x), {len(calls)} recorded "
              f"states, {rounds} rounds")
    before = (f"    before: the system's functions at every call {1e6 * statistics.median(old_times):.2f} us per call "
              f"(fastest {1e6 * min(old_times):.2f} us), {old_ratio:.2f}x the plain script [{load}]")
    return Result("(d) scipy engine right-hand side / plain inlined script, per call", ratio,
                  GOALS["scipy_rhs_vs_plain"], ratio <= GOALS["scipy_rhs_vs_plain"], detail, load), before


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: fewer rounds")
    args = parser.parse_args(argv)
    rounds, per_round, processes, rhs_rounds, repeats = (2, 2, 2, 2, 5) if args.quick else (15, 5, 5, 9, 50)
    print(f"tethersim overhead benchmark ({'quick' if args.quick else 'full'}; python {sys.version.split()[0]}; "
          f"{load_average()} at the start)")
    results = []
    for measure in (lambda: simulate_against_run(rounds, per_round), progress_steps,
                    lambda: cli_against_imports(processes)):
        results.append(measure())
        print(results[-1].line(), flush=True)
    rhs, before = rhs_per_call(rhs_rounds, repeats)
    print(rhs.line())
    print(before)
    results.append(rhs)
    failed = [r.label.split()[0] for r in results if not r.met]
    print(f"goals: {len(results) - len(failed)} of {len(results)} met" + (f"; NOT met: {' '.join(failed)}" if failed else ""))


if __name__ == "__main__":
    main()
