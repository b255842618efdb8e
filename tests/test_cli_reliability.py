"""What a hostile user can do to the command line: every case ends in one clear line and an exit
code, and no output is lost, replaced by another or left half-written.

The cases of outputs and inputs run in-process (typer's runner; the engine replaced by the fake
run where the run does not matter); Ctrl-C, SIGTERM and SIGKILL are sent to the real command in
a subprocess.
"""

from __future__ import annotations

import importlib.metadata
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

import tethersim.simulation
from fake_run import SMALL_SCENARIO, fake_dataset
from tethersim import cli
from tethersim.integrate.problem import RunStatus
from tethersim.io.files import STALE_AGE, write_csv, write_netcdf
from tethersim.io.scenario.fields import MAX_DEPTH, MAX_REPORTED_ERRORS, MAX_SCENARIO_BYTES

runner = CliRunner()

REPO = Path(__file__).resolve().parents[1]
DEMO = REPO / "examples" / "demo.toml"
COMMAND = Path(sys.executable).with_name("tethersim")  # the console script of the installed package

#: The temporary files of tethersim's writes.
TEMPORARY = re.compile(r"\..*\.tethersim-\d+-.*\.tmp")


@pytest.fixture
def fake_engine(monkeypatch):
    """Loading and simulating replaced by the hand-made run; records the runs made."""
    calls: list[object] = []

    def load(path: Path):
        return SimpleNamespace(name="fake", path=path)

    def simulate(scenario, *, law=None, engine=None, progress=None, spectra=False):
        calls.append(scenario)
        return fake_dataset(RunStatus.COMPLETED)

    monkeypatch.setattr(cli, "_load_scenario", load)
    monkeypatch.setattr(tethersim.simulation, "simulate", simulate)
    return calls


@pytest.fixture
def unwritable_folder(tmp_path: Path) -> Path:
    """A folder in which this user cannot create a file (root writes anywhere: /proc then)."""
    if os.geteuid() != 0:
        folder = tmp_path / "read-only"
        folder.mkdir()
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    folder = Path("/proc")
    try:
        (folder / "tethersim-probe").touch()
    except OSError:
        yield folder
        return
    pytest.skip("no folder is read-only for root here")


def error_lines(result) -> list[str]:
    return result.stderr.strip().splitlines()


def temporaries(folder: Path) -> list[str]:
    return sorted(entry.name for entry in folder.iterdir() if TEMPORARY.fullmatch(entry.name))


# --- outputs: checked before the run -----------------------------------------------------

def test_the_same_file_for_the_netcdf_and_the_csv_is_refused_before_the_run(fake_engine, scenario_file, tmp_path):
    out = tmp_path / "x.out"
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(out), "--csv", str(out)])
    assert (result.exit_code, len(error_lines(result)), fake_engine, out.exists()) == (2, 1, [], False)


def test_an_output_among_the_figures_of_the_figure_folder_is_refused(fake_engine, scenario_file, tmp_path):
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(tmp_path / "time_histories.png"),
                                     "--plots", str(tmp_path)])
    assert (result.exit_code, fake_engine) == (2, [])
    assert "both name" in result.stderr


def test_a_figure_folder_inside_the_result_file_is_refused(fake_engine, scenario_file, tmp_path):
    out = tmp_path / "run.nc"
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(out), "--plots", str(out / "figures")])
    assert (result.exit_code, fake_engine) == (2, [])


@pytest.mark.parametrize("option", ["-o", "--csv", "--plots"])
def test_an_unwritable_output_is_refused_before_the_run_naming_it(fake_engine, scenario_file, tmp_path,
                                                                  unwritable_folder, option):
    target = unwritable_folder / ("figures" if option == "--plots" else "run.out")
    args = ["run", str(scenario_file), "-o", str(tmp_path / "run.nc")]
    args = [*args, option, str(target)] if option != "-o" else ["run", str(scenario_file), "-o", str(target)]
    result = runner.invoke(cli.app, args)
    assert (result.exit_code, fake_engine, len(error_lines(result))) == (2, [], 1)
    assert f"{target}: cannot create a file in {unwritable_folder}" in result.stderr


def test_a_device_as_output_is_refused(fake_engine, scenario_file):
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", os.devnull])
    assert (result.exit_code, fake_engine) == (2, [])
    assert "not a regular file" in result.stderr


def test_an_output_through_a_hard_link_to_the_scenario_is_refused(fake_engine, scenario_file, tmp_path):
    link = tmp_path / "link.nc"
    os.link(scenario_file, link)
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(link)])
    assert (result.exit_code, scenario_file.read_text()) == (2, 'name = "fake"\n')


def test_an_output_over_the_history_file_a_scenario_reads_is_refused(tmp_path):
    history = tmp_path / "history.csv"
    history.write_text("time [s],tension [N]\n0,1.0\n900,1.0\n", encoding="utf-8")
    scenario = tmp_path / "replay.toml"
    scenario.write_text(SMALL_SCENARIO.replace('law = "linear_feedback"\na = 4\nb = 1\nc = 3\nl_c = "1 km"\n',
                                               'law = "tabulated"\nfile = "history.csv"\ninterpolation = "linear"\n'),
                        encoding="utf-8")
    result = runner.invoke(cli.app, ["run", str(scenario), "-o", str(tmp_path / "run.nc"), "--csv", str(history)])
    assert (result.exit_code, history.read_text().startswith("time [s],tension [N]\n0,1.0")) == (2, True)
    assert "would overwrite the file read by the scenario" in result.stderr


def test_compare_refuses_to_overwrite_one_of_its_results(tmp_path):
    first = write_netcdf(fake_dataset(), tmp_path / "a.nc")
    before = first.read_bytes()
    result = runner.invoke(cli.app, ["compare", str(first), "-v", "phi", "-o", str(first)])
    assert (result.exit_code, first.read_bytes() == before) == (2, True)


def test_plot_into_an_unwritable_folder_is_refused_in_one_line(tmp_path, unwritable_folder):
    path = write_netcdf(fake_dataset(), tmp_path / "run.nc")
    result = runner.invoke(cli.app, ["plot", str(path), "-o", str(unwritable_folder / "figures")])
    assert (result.exit_code, len(error_lines(result))) == (2, 1)


def test_a_failed_write_names_the_output_not_its_temporary_file(fake_engine, scenario_file, tmp_path, monkeypatch):
    def full_disk(self, path, **kwargs):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr("xarray.Dataset.to_netcdf", full_disk)
    out = tmp_path / "run.nc"
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(out)])
    assert (result.exit_code, temporaries(tmp_path)) == (3, [])
    assert f"cannot write {out}: No space left on device" in result.stderr and ".tmp" not in result.stderr


# --- inputs: every message names what to fix ---------------------------------------------

def scenario_with(tmp_path: Path, old: str, new: str) -> Path:
    text = SMALL_SCENARIO
    assert old in text
    path = tmp_path / "edited.toml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


def test_unit_arithmetic_is_refused_naming_the_field_with_the_other_errors(tmp_path):
    path = scenario_with(tmp_path, 'mass = "6000 kg"', 'mass = "6000 kg + 10 kg"')
    path.write_text(path.read_text().replace('altitude = "350 km"', 'altitude = "350 kg"'), encoding="utf-8")
    result = runner.invoke(cli.app, ["validate", str(path)])
    lines = error_lines(result)
    assert (result.exit_code, len(lines)) == (2, 3)
    assert lines[1].startswith('  spacecraft.mass = "6000 kg + 10 kg": arithmetic is not accepted')
    assert lines[2].startswith('  orbit.altitude = "350 kg": has dimension [mass]')


def test_deep_nesting_is_refused_naming_the_field_and_the_line(tmp_path):
    path = scenario_with(tmp_path, 'mass = "6000 kg"', "mass = " + "[" * 5000 + "]" * 5000)
    result = runner.invoke(cli.app, ["validate", str(path)])
    line = SMALL_SCENARIO.splitlines().index('mass = "6000 kg"') + 1
    assert (result.exit_code, len(error_lines(result))) == (2, 2)
    assert f"line {line} (spacecraft.mass): arrays or inline tables nested more than {MAX_DEPTH}" in result.stderr


def test_nesting_the_parser_reads_is_refused_at_the_depth_limit(tmp_path):
    path = scenario_with(tmp_path, 'mass = "6000 kg"', "mass = " + "[" * 40 + "]" * 40)
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert result.exit_code == 2
    assert f"spacecraft.mass{'[0]' * (MAX_DEPTH - 1)}: tables or arrays nested more than" in result.stderr


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + SMALL_SCENARIO.encode("utf-8"))
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert (result.exit_code, result.stdout.strip()) == (0, "ok: small_station")


def test_a_folder_as_the_scenario_is_named_a_folder(tmp_path):
    result = runner.invoke(cli.app, ["validate", str(tmp_path)])
    assert (result.exit_code, error_lines(result)) == (2, [f"error: {tmp_path} is a folder, not a scenario file"])


def test_a_device_as_the_scenario_is_refused_without_reading_it():
    result = runner.invoke(cli.app, ["validate", "/dev/zero"])
    assert result.exit_code == 2
    assert "/dev/zero: not a regular file" in result.stderr


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_an_unreadable_scenario_is_one_message(tmp_path):
    path = tmp_path / "secret.toml"
    path.write_text(SMALL_SCENARIO, encoding="utf-8")
    path.chmod(0)
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert (result.exit_code, "cannot read it (Permission denied)" in result.stderr) == (2, True)


def test_a_scenario_file_beyond_the_cap_is_refused_naming_the_cap(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text(SMALL_SCENARIO + "#" * MAX_SCENARIO_BYTES, encoding="utf-8")
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert result.exit_code == 2
    assert "a scenario file is at most 1 MiB" in result.stderr


@pytest.fixture
def tabulated_scenario(tmp_path: Path):
    """A scenario whose law replays ``history.csv`` (written by each test)."""
    return scenario_with(tmp_path, 'law = "linear_feedback"\na = 4\nb = 1\nc = 3\nl_c = "1 km"\n',
                         'law = "tabulated"\nfile = "history.csv"\ninterpolation = "linear"\n')


def test_a_device_as_a_history_file_is_refused_naming_the_field(tabulated_scenario):
    (tabulated_scenario.parent / "history.csv").symlink_to("/dev/zero")
    result = runner.invoke(cli.app, ["validate", str(tabulated_scenario)])
    assert result.exit_code == 2
    assert 'tension.file = "history.csv": not a regular file' in result.stderr


def test_a_history_file_beyond_the_cap_is_refused_naming_the_field(tabulated_scenario):
    with open(tabulated_scenario.parent / "history.csv", "wb") as handle:
        handle.truncate(65 * 2**20)  # sparse: nothing written
    result = runner.invoke(cli.app, ["validate", str(tabulated_scenario)])
    assert result.exit_code == 2
    assert 'tension.file = "history.csv": 65 MiB; a CSV file is at most 64 MiB' in result.stderr


def test_validate_shortens_a_long_name(tmp_path):
    path = scenario_with(tmp_path, 'name = "small_station"', f'name = "{"n" * 900_000}"')
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert (result.exit_code, result.stdout.strip()) == (0, f"ok: {'n' * cli.ECHO_LIMIT}... (900000 characters)")


def test_a_long_value_is_shortened_in_its_message(tmp_path):
    path = scenario_with(tmp_path, 'name = "earth"', f'name = "{"e" * 100_000}"')
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert (result.exit_code, max(len(line) for line in error_lines(result)) < 300) == (2, True)


def test_many_errors_are_reported_as_the_first_ones_and_a_count(tmp_path):
    path = tmp_path / "many.toml"
    path.write_text(SMALL_SCENARIO + "".join(f"[t{i}]\n" for i in range(20_000)), encoding="utf-8")
    result = runner.invoke(cli.app, ["validate", str(path)])
    lines = error_lines(result)
    assert (result.exit_code, len(lines)) == (2, 1 + MAX_REPORTED_ERRORS + 1)
    assert lines[0] == f"error: {path} is not a valid scenario (20000 problems):"
    assert lines[-1] == f"  ... and {20_000 - MAX_REPORTED_ERRORS} more"


# --- compare and --version ---------------------------------------------------------------

@pytest.fixture
def result_on_three_dimensions(tmp_path: Path) -> Path:
    """The fake run with a capsule flight on ``capsule_time``, a spectrum on ``frequency``, a
    single value and a two-dimensional variable."""
    ds = fake_dataset()
    flight = np.linspace(0.0, 3000.0, 31)  # s after the release
    ds.coords["capsule_time"] = ("capsule_time", 1000.0 + flight, {"units": "s", "long_name": "time"})
    ds["capsule_flight_time"] = ("capsule_time", flight, {"units": "s", "long_name": "time after release"})
    ds["capsule_altitude"] = ("capsule_time", np.linspace(300e3, 0.0, 31), {"units": "m", "long_name": "altitude"})
    ds.coords["frequency"] = ("frequency", np.linspace(0.0, 0.05, 11), {"units": "Hz", "long_name": "frequency"})
    ds["tension_spectrum"] = ("frequency", np.linspace(1.0, 0.0, 11), {"units": "N", "long_name": "spectrum"})
    ds["single"] = ((), 1.0, {"units": "1", "long_name": "a single value"})
    ds["grid"] = (("frequency", "capsule_time"), np.zeros((11, 31)), {"units": "1", "long_name": "a grid"})
    return write_netcdf(ds, tmp_path / "three.nc")


def test_compare_draws_variables_on_other_dimensions_than_time(result_on_three_dimensions, tmp_path):
    out = tmp_path / "compare.png"
    result = runner.invoke(cli.app, ["compare", str(result_on_three_dimensions), "-v", "phi", "-v",
                                     "capsule_altitude", "-v", "tension_spectrum", "-o", str(out)])
    assert (result.exit_code, out.read_bytes()[:4]) == (0, b"\x89PNG"), result.output


@pytest.mark.parametrize("variable", ["single", "grid"])
def test_compare_says_which_variable_it_cannot_draw(result_on_three_dimensions, tmp_path, variable):
    result = runner.invoke(cli.app, ["compare", str(result_on_three_dimensions), "-v", variable,
                                     "-o", str(tmp_path / "compare.png")])
    assert (result.exit_code, len(error_lines(result))) == (2, 1)
    assert f"cannot compare {variable}" in result.stderr


def test_a_reader_that_goes_away_ends_the_command_quietly(tmp_path):
    assert COMMAND.is_file(), f"the console script {COMMAND} is not installed"
    process = subprocess.Popen([str(COMMAND), "validate", str(DEMO)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    process.stdout.close()  # as `tethersim validate ... | true` does, before the command prints
    stderr = process.stderr.read()
    assert (process.wait(timeout=600), stderr) == (1, "")


def test_version_is_the_installed_distribution():
    result = runner.invoke(cli.app, ["--version"])
    assert (result.exit_code, result.stdout.strip()) == (0, f"tethersim {importlib.metadata.version('tethersim')}")


# --- signals: the real command in a subprocess --------------------------------------------

#: The demo with samples every 0.5 s: a CSV of tens of MB, written for about a second.
LONG_OUTPUT = DEMO.read_text(encoding="utf-8").replace('output_step = "10 s"', 'output_step = "0.5 s"')


def caught_signals(pid: int) -> int:
    """The mask of the signals a process handles (Linux, /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return int(line.split()[1], 16)
    raise AssertionError("no SigCgt line")


def start(args: list[str], cwd: Path) -> subprocess.Popen:
    assert COMMAND.is_file(), f"the console script {COMMAND} is not installed"
    process = subprocess.Popen([str(COMMAND), *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    # "Right after the start": once tethersim's entry point handles SIGTERM (Python itself does
    # not); before that, the interpreter is still starting and its own rules apply.
    deadline = time.monotonic() + 60.0
    while not caught_signals(process.pid) & (1 << (signal.SIGTERM - 1)):
        assert process.poll() is None and time.monotonic() < deadline, "the command ended before handling signals"
        time.sleep(0.0005)
    return process


def _size(entry: Path) -> int:
    """The size of ``entry`` [bytes], 0 when it is gone (renamed into place since it was listed)."""
    try:
        return entry.stat().st_size
    except FileNotFoundError:
        return 0


def wait_for_temporary(folder: Path, process: subprocess.Popen) -> None:
    """Wait until an output is being written (a temporary file with bytes in it)."""
    deadline = time.monotonic() + 600.0
    while not any(_size(entry) > 0 for entry in folder.iterdir() if TEMPORARY.fullmatch(entry.name)):
        assert process.poll() is None and time.monotonic() < deadline, "the run ended before writing"
        time.sleep(0.001)


linux_only = pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc/PID/status")


@linux_only
@pytest.mark.parametrize("moment", ["start", 0.05, 0.3, 1.0, 2.0, "writing"])
def test_ctrl_c_at_any_moment_exits_130_in_one_line_leaving_no_file(tmp_path, moment):
    scenario = tmp_path / "long.toml"
    scenario.write_text(LONG_OUTPUT, encoding="utf-8")
    process = start(["run", str(scenario), "-o", "run.nc", "--csv", "run.csv"], tmp_path)
    if moment == "writing":
        wait_for_temporary(tmp_path, process)
    elif moment != "start":
        time.sleep(moment)
    assert process.poll() is None, "the run ended before the signal"
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=600)
    left = sorted(entry.name for entry in tmp_path.iterdir() if entry != scenario)
    assert (process.returncode, stderr.strip().splitlines(), left) == (130, ["error: interrupted"],
                                                                     ["run.nc"] if "run.nc" in left else [])


@linux_only
def test_sigterm_while_writing_exits_143_and_removes_the_temporary_file(tmp_path):
    scenario = tmp_path / "long.toml"
    scenario.write_text(LONG_OUTPUT, encoding="utf-8")
    process = start(["run", str(scenario), "-o", "run.nc", "--csv", "run.csv"], tmp_path)
    wait_for_temporary(tmp_path, process)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=600)
    assert (process.returncode, stderr.strip().splitlines(), temporaries(tmp_path)) == (
        143, ["error: terminated (SIGTERM)"], [])


@linux_only
def test_the_temporary_file_of_a_killed_write_is_removed_by_a_later_write_once_stale(tmp_path):
    scenario = tmp_path / "long.toml"
    scenario.write_text(LONG_OUTPUT, encoding="utf-8")
    process = start(["run", str(scenario), "-o", "run.nc", "--csv", "run.csv"], tmp_path)
    wait_for_temporary(tmp_path, process)
    process.kill()
    process.communicate(timeout=600)
    (left,) = temporaries(tmp_path)
    write_csv(fake_dataset(), tmp_path / "other.csv")
    assert temporaries(tmp_path) == [left], "a recent temporary file is kept"
    old = time.time() - STALE_AGE - 60.0
    os.utime(tmp_path / left, (old, old))
    write_csv(fake_dataset(), tmp_path / "other.csv")
    assert temporaries(tmp_path) == []
