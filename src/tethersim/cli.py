"""Command-line interface: ``tethersim run | validate | plot | compare | info``.

Commands
--------
``run SCENARIO -o OUT.nc [--csv OUT.csv] [--plots DIR] [--engine heyoka|scipy]``
    Run a scenario, write its result (netCDF, optionally CSV and figures), print its summary
    (and, for a return, the mission summary).
``validate SCENARIO``
    Read and check a scenario down to the problem it builds, integrating nothing; print
    ``ok: NAME`` or every error.
``plot RESULT -o DIR``
    Write the figures of a result file.
``compare RESULT... -o FIG.png -v VARIABLE...``
    Chosen variables of several result files on common axes.
``info``
    Versions, formulations, laws, attitude controllers, engines and the compile cache.

Exit codes
----------
0
    Success (``run``: the run ended as the scenario intended: ``completed``, ``target_reached``,
    ``phases_complete``, ``retracted`` or ``released``).
1
    ``run`` only: the run ended early in a failure status (``slack``, ``mass_exhausted``,
    ``below_surface``: a body reached the surface, ``length_ratio``: the tether left the model's
    range, ``non_finite``, ``step_limit``, ``wall_time_limit``, ``failed``). The result is still
    written: failure is data.
2
    Bad input: an invalid scenario (every error is printed, one a line), a missing file, an
    output folder that does not exist, wrong options.
3
    Anything else went wrong (a bug, a full disk, ...).
4
    ``run`` of a return scenario (``[release]`` and ``[capsule]``) only: the deployment ended as
    intended but the capsule did not land (it skipped out, stayed in orbit, ran out of time),
    or the end body was never released. The result is still written.

Errors are one line ``error: <message>`` on standard error; add ``--debug`` (before or
after the command) to see the traceback. Outputs are written to a temporary file and
renamed into place, so an existing file is never replaced by a partial one.
"""

from __future__ import annotations

import enum
import json
import platform
import sys
import threading
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version as package_version
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Optional

import typer

if TYPE_CHECKING:
    from rich.progress import Progress, TaskID

__all__ = ["app", "main"]

EXIT_OK = 0
EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3
EXIT_NOT_LANDED = 4

#: Seconds a run must last before the progress bar appears.
PROGRESS_DELAY = 1.0

app = typer.Typer(
    name="tethersim",
    help="Simulate a spacecraft, a heavy tether of variable length and an end body in orbit.",
    epilog="Exit codes: 0 ok, 1 the run ended in a failure status (result written), 2 bad input, 3 other errors, "
    "4 a return whose capsule did not land (result written).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


class Engine(str, enum.Enum):
    """Integration engines selectable on the command line."""

    heyoka = "heyoka"
    scipy = "scipy"


class InputError(ValueError):
    """The command line names a file or folder that cannot be used."""


DebugOption = Annotated[bool, typer.Option("--debug", help="Show the traceback of an error.")]


@app.callback()
def _root(ctx: typer.Context, debug: DebugOption = False) -> None:
    """Simulate a spacecraft, a heavy tether of variable length and an end body in orbit."""
    ctx.obj = {"debug": debug}


def _debug_requested(ctx: typer.Context, debug: bool) -> bool:
    return debug or bool((ctx.obj or {}).get("debug", False))


def _scenario_error_type() -> type[BaseException] | None:
    try:
        from tethersim.io.scenario import ScenarioError
    except ImportError:
        return None
    return ScenarioError


def _bad_input_types() -> tuple[type[BaseException], ...]:
    from tethersim.control.tension import LawError
    from tethersim.integrate.problem import ProblemError
    from tethersim.io.files import ResultFileError
    from tethersim.model.parameters import ParameterError

    return (InputError, ProblemError, ParameterError, LawError, ResultFileError, FileNotFoundError, IsADirectoryError, NotADirectoryError)


def _one_line(text: str) -> str:
    return "; ".join(line.strip() for line in text.splitlines() if line.strip())


def _echo_error(message: str) -> None:
    typer.echo(f"error: {message}", err=True)


@contextmanager
def _reported_errors(debug: bool, scenario: Path | None = None) -> Iterator[None]:
    """Turn an exception into ``error: ...`` lines on stderr and an exit code.

    ``typer.Exit`` passes through. The traceback is printed only when ``debug`` is set.
    """
    try:
        yield
    except (typer.Exit, typer.Abort):
        raise
    except KeyboardInterrupt:
        _echo_error("interrupted")
        raise typer.Exit(130) from None
    except Exception as exc:  # noqa: BLE001 - the one place where every error is reported
        if debug:
            typer.echo(traceback.format_exc().rstrip(), err=True)
        scenario_error = _scenario_error_type()
        if scenario_error is not None and isinstance(exc, scenario_error):
            errors = [str(e) for e in getattr(exc, "errors", [])] or [str(exc)]
            where = f"{scenario} is not a valid scenario" if scenario is not None else "invalid scenario"
            _echo_error(f"{where} ({len(errors)} problem{'s' if len(errors) != 1 else ''}):")
            for line in errors:
                typer.echo(f"  {line}", err=True)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        if isinstance(exc, _bad_input_types()):
            _echo_error(_one_line(str(exc)) or type(exc).__name__)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        message = _one_line(str(exc))
        _echo_error(f"{type(exc).__name__}: {message}" if message else type(exc).__name__)
        if not debug:
            typer.echo("(run again with --debug for the traceback)", err=True)
        raise typer.Exit(EXIT_INTERNAL) from None


def _load_scenario(path: Path) -> Any:
    """The scenario of ``path``, checked down to the Problem (raises ScenarioError and kin)."""
    if not path.is_file():
        raise InputError(f"scenario file not found: {path}")
    from tethersim.io.scenario import Scenario

    scenario = Scenario.from_toml(path)
    scenario.to_problem()
    return scenario


def _check_output(path: Path, scenario: Path, what: str) -> None:
    """Refuse an output that cannot be written, before a long run rather than after it."""
    folder = path.parent
    if not folder.is_dir():
        raise InputError(f"{what} {path}: the folder {folder} does not exist")
    if path.is_dir():
        raise InputError(f"{what} {path} is a folder; give a file name")
    if path.exists() and path.resolve() == scenario.resolve():
        raise InputError(f"{what} {path} is the scenario file itself")


class _ProgressBar:
    """Progress callback that shows a rich progress bar once a run has lasted ``delay`` s.

    The bar appears after ``delay`` s even when the run has reported nothing yet (a compile,
    a first step that takes long, a run whose steps have collapsed): a timer starts it, and
    its elapsed time keeps moving while the fraction does not. Nothing is shown when
    ``enabled`` is false (standard output is not a terminal).
    """

    def __init__(self, enabled: bool, delay: float = PROGRESS_DELAY) -> None:
        self.enabled = enabled
        self.delay = delay
        self._start = time.monotonic()
        self._progress: Progress | None = None
        self._task: TaskID | None = None
        self._fraction = 0.0
        self._closed = False
        self._lock = threading.Lock()
        self._timer: threading.Timer | None = None
        if enabled:
            self._timer = threading.Timer(delay, self._show)
            self._timer.daemon = True
            self._timer.start()

    def _show(self) -> None:
        """Start the bar at the fraction reached so far (from the timer or a report)."""
        with self._lock:
            if self._progress is not None or self._closed:
                return
            from rich.progress import (BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn,
                                       TimeRemainingColumn)

            self._progress = Progress(TextColumn("integrating"), BarColumn(), TaskProgressColumn(),
                                      TimeElapsedColumn(), TimeRemainingColumn(), transient=True)
            self._progress.start()
            self._task = self._progress.add_task("integrating", total=1.0)
            self._progress.update(self._task, completed=self._fraction)

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        self._fraction = min(max(float(fraction), 0.0), 1.0)
        if self._progress is None:
            if time.monotonic() - self._start < self.delay:
                return
            self._show()
        with self._lock:
            if self._progress is not None and self._task is not None:
                self._progress.update(self._task, completed=self._fraction)

    def close(self) -> None:
        """Remove the bar from the terminal (and stop the timer that would start it)."""
        if self._timer is not None:
            self._timer.cancel()
        with self._lock:
            self._closed = True
            if self._progress is not None:
                self._progress.stop()
                self._progress = None


@app.command()
def run(
    ctx: typer.Context,
    scenario: Annotated[Path, typer.Argument(help="Scenario file (TOML).")],
    output: Annotated[Path, typer.Option("--output", "-o", help="Result file to write (netCDF-4).")],
    csv: Annotated[Optional[Path], typer.Option(
        "--csv", help="Also write the time series as CSV (a return: the capsule's flight in NAME_capsule.csv too).")] = None,
    plots: Annotated[Optional[Path], typer.Option("--plots", help="Also write the figures (PNG) into this folder.")] = None,
    engine: Annotated[Optional[Engine], typer.Option("--engine", help="Override the scenario's engine.")] = None,
    debug: DebugOption = False,
) -> None:
    """Run a scenario, write its result and print a summary."""
    with _reported_errors(_debug_requested(ctx, debug), scenario):
        loaded = _load_scenario(scenario)
        _check_output(output, scenario, "output")
        if csv is not None:
            _check_output(csv, scenario, "CSV output")
        from tethersim.io.files import write_csv, write_netcdf
        from tethersim.io.mission_dataset import is_return
        from tethersim.report.summaries import format_mission_summary, format_summary
        from tethersim.simulation import simulate

        bar = _ProgressBar(enabled=sys.stdout.isatty())
        try:
            ds = simulate(loaded, engine=None if engine is None else engine.value, progress=bar, spectra=True)
        finally:
            bar.close()
        written = [write_netcdf(ds, output)]
        if csv is not None:
            written.append(write_csv(ds, csv))
            if is_return(ds) and "capsule_time" in ds.dims:  # the capsule's flight beside the deployment
                written.append(write_csv(ds, csv.with_name(f"{csv.stem}_capsule{csv.suffix}"), "capsule_time"))
        if plots is not None:
            from tethersim.plot import plot_result

            written.extend(plot_result(ds, plots))
        result = json.loads(ds.attrs["summary"])
        typer.echo(format_summary(result))
        if is_return(ds):  # the release, the capsule's flight and its landing
            typer.echo(format_mission_summary(json.loads(ds.attrs["mission_summary"])))
        if ds.attrs.get("engine_note"):
            typer.echo(f"note: {ds.attrs['engine_note']}")
        for path in written:
            typer.echo(f"wrote {path}")
        if not result["ok"]:
            events = json.loads(ds.attrs.get("events", "[]"))
            # The event that ended the run says more than its status (which body met the ground).
            last = events[-1] if events else {}
            said = f": {last['detail']}" if last.get("kind") == result["status"] \
                and last.get("detail") != result["status_message"] else ""
            _echo_error(
                f"the run ended early at t = {result['duration_orbits']:.4g} orbits: {result['status_message']}{said} "
                f"(the result is in {output})"
            )
            raise typer.Exit(EXIT_RUN_FAILED)
        if is_return(ds) and ds.attrs["mission_status"] != "landed":
            _echo_error(f"the capsule did not land: {ds.attrs.get('mission_status_message')} (the result is in {output})")
            raise typer.Exit(EXIT_NOT_LANDED)


@app.command()
def validate(
    ctx: typer.Context,
    scenario: Annotated[Path, typer.Argument(help="Scenario file (TOML).")],
    debug: DebugOption = False,
) -> None:
    """Check a scenario file without running it: print "ok: NAME" or every error."""
    with _reported_errors(_debug_requested(ctx, debug), scenario):
        loaded = _load_scenario(scenario)
        typer.echo(f"ok: {loaded.name}")


@app.command()
def plot(
    ctx: typer.Context,
    result: Annotated[Path, typer.Argument(help="Result file (netCDF) written by `tethersim run`.")],
    out_dir: Annotated[Path, typer.Option("--output-dir", "-o", help="Folder of the figures (created if needed).")],
    debug: DebugOption = False,
) -> None:
    """Write the figures of a result file."""
    with _reported_errors(_debug_requested(ctx, debug)):
        from tethersim.io.files import read_result
        from tethersim.plot import plot_result

        for path in plot_result(read_result(result), out_dir):
            typer.echo(f"wrote {path}")


@app.command()
def compare(
    ctx: typer.Context,
    results: Annotated[list[Path], typer.Argument(help="Result files (netCDF) written by `tethersim run`.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="PNG file of the figure.")],
    variable: Annotated[list[str], typer.Option("--variable", "-v",
                                                help="Variable to compare (repeat for several panels).")] = ["phi"],
    debug: DebugOption = False,
) -> None:
    """Plot variables of several results on common axes (labels: the scenario names)."""
    with _reported_errors(_debug_requested(ctx, debug)):
        from tethersim.io.files import read_result
        from tethersim.plot.comparison import write_comparison

        datasets = [read_result(path) for path in results]
        labels = [str(ds.attrs.get("scenario_name", path.stem)) for ds, path in zip(datasets, results)]
        for ds, path in zip(datasets, results):
            missing = [name for name in variable if name not in ds]
            if missing:
                raise InputError(f"{path} has no variable {', '.join(missing)}")
        typer.echo(f"wrote {write_comparison(datasets, labels, list(variable), output)}")


def _distribution_version(name: str) -> str:
    try:
        return package_version(name)
    except PackageNotFoundError:
        return "not installed"


def info_lines() -> list[str]:
    """What ``tethersim info`` prints: versions, formulations, laws, engines, cache folder."""
    from tethersim.io.dataset import tethersim_version

    lines = [f"tethersim {tethersim_version()}", f"python {platform.python_version()} ({sys.executable})"]
    packages = ["heyoka", "numpy", "scipy", "xarray", "h5netcdf", "h5py", "matplotlib", "pydantic", "pint", "typer"]
    lines.append("packages: " + ", ".join(f"{name} {_distribution_version(name)}" for name in packages))
    from tethersim.control.registry import ATTITUDE_CONTROLLERS, LAWS
    from tethersim.integrate.problem import FORMULATIONS, Problem, SolverSettings

    default_formulation = Problem.__dataclass_fields__["formulation"].default
    lines.append(f"formulations: {', '.join(FORMULATIONS)} (default {default_formulation})")
    # Each registered law and controller says what it is (TensionLaw.info, AttitudeControl.info).
    lines.append("laws: " + "; ".join(law.info() for law in LAWS.values())
                 + "; and any Python function P(t, state) through the Python API (scipy engine)")
    lines.append("attitude control: " + "; ".join(controller.info() for controller in ATTITUDE_CONTROLLERS.values()))
    lines.append(f"engines: heyoka, scipy (default {SolverSettings.engine})")
    try:
        from tethersim.integrate import cache_directory, cache_limit

        cache = f"{cache_directory()} (kept under {cache_limit() / 2**20:.4g} MiB, least recently used first out)"
    except Exception as exc:  # noqa: BLE001 - info must print what it can
        cache = f"unknown ({type(exc).__name__}: {_one_line(str(exc))})"
    lines.append(f"compile cache: {cache}")
    return lines


@app.command()
def info(ctx: typer.Context, debug: DebugOption = False) -> None:
    """Print versions, formulations, laws, engines and the compile-cache folder."""
    with _reported_errors(_debug_requested(ctx, debug)):
        for line in info_lines():
            typer.echo(line)


def main() -> None:
    """Entry point of the ``tethersim`` command."""
    app(prog_name="tethersim")


if __name__ == "__main__":  # pragma: no cover
    main()
