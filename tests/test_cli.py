"""The command line: exit codes, error messages, outputs (the engine is replaced by a fake run)."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

import tethersim.simulation
from fake_run import SMALL_SCENARIO, fake_dataset
from tethersim import cli
from tethersim.io import scenario
from tethersim.integrate.problem import RunStatus
from tethersim.io.files import read_result

runner = CliRunner()

BAD_SCENARIO = """\
name = "broken"
formulation = "nonsense"
duration = "-3 orbits"

[section_that_does_not_exist]
x = 1
"""

REPO = Path(__file__).resolve().parents[1]
DEMO = REPO / "examples" / "demo.toml"


@pytest.fixture
def fake_engine(monkeypatch):
    """Replace loading and simulating by the hand-made run; returns the calls made."""
    calls: list[dict] = []
    state = SimpleNamespace(status=RunStatus.COMPLETED, error=None)

    def load(path: Path):
        if not path.is_file():
            raise cli.InputError(f"scenario file not found: {path}")
        return SimpleNamespace(name="fake", path=path)

    def simulate(scenario, *, law=None, engine=None, progress=None, spectra=False):
        calls.append({"scenario": scenario, "engine": engine, "progress": progress})
        if state.error is not None:
            raise state.error
        if progress is not None:
            progress(0.5)
            progress(1.0)
        return fake_dataset(state.status)

    monkeypatch.setattr(cli, "_load_scenario", load)
    monkeypatch.setattr(tethersim.simulation, "simulate", simulate)
    return SimpleNamespace(calls=calls, state=state)


# --- validate ---------------------------------------------------------------------------

def test_validate_bad_scenario_prints_every_error_and_exits_2(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD_SCENARIO, encoding="utf-8")
    with pytest.raises(scenario.ScenarioError) as raised:
        scenario.Scenario.from_toml(path).to_problem()
    errors = raised.value.errors
    assert errors, "ScenarioError.errors should list the problems"
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    for line in errors:
        assert str(line) in result.stderr
    assert result.stderr.startswith("error: ")


def test_validate_unparsable_toml_exits_2_without_traceback(tmp_path):
    path = tmp_path / "syntax.toml"
    path.write_text('name = "unterminated\n[[[', encoding="utf-8")
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "error:" in result.stderr


def test_validate_demo_is_ok():
    result = runner.invoke(cli.app, ["validate", str(DEMO)])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == f"ok: {scenario.Scenario.from_toml(DEMO).name}"


def test_validate_missing_file_exits_2(tmp_path):
    result = runner.invoke(cli.app, ["validate", str(tmp_path / "missing.toml")])
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: scenario file not found: {tmp_path / 'missing.toml'}"


def test_scenario_errors_are_printed_one_a_line(monkeypatch, scenario_file):
    class FakeScenarioError(ValueError):
        def __init__(self, errors):
            super().__init__("\n".join(errors))
            self.errors = errors

    errors = ["spacecraft.mass: must be positive, got -1 kg", "duration: missing"]

    def load(path):
        raise FakeScenarioError(errors)

    monkeypatch.setattr(cli, "_scenario_error_type", lambda: FakeScenarioError)
    monkeypatch.setattr(cli, "_load_scenario", load)
    result = runner.invoke(cli.app, ["validate", str(scenario_file)])
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert lines[0] == f"error: {scenario_file} is not a valid scenario (2 problems):"
    assert lines[1:] == [f"  {e}" for e in errors]
    assert "Traceback" not in result.output


# --- run --------------------------------------------------------------------------------

def test_run_writes_the_result_and_prints_the_summary(fake_engine, scenario_file, tmp_path):
    out = tmp_path / "run.nc"
    csv = tmp_path / "run.csv"
    plots = tmp_path / "figures"
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(out), "--csv", str(csv),
                                     "--plots", str(plots), "--engine", "scipy"])
    assert result.exit_code == 0, result.output
    assert fake_engine.calls[0]["engine"] == "scipy"
    assert read_result(out).attrs["scenario_name"] == "fake"
    assert csv.read_text().startswith("time [s],")
    assert (plots / "time_histories.png").is_file()
    assert "max |phi|" in result.stdout
    assert "peak tension" in result.stdout
    assert f"wrote {out}" in result.stdout
    assert result.stderr == ""


def test_run_failure_status_exits_1_and_still_writes(fake_engine, scenario_file, tmp_path):
    fake_engine.state.status = RunStatus.SLACK
    out = tmp_path / "run.nc"
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(out)])
    assert result.exit_code == 1
    assert read_result(out).attrs["status"] == "slack"
    error_lines = result.stderr.splitlines()
    assert len(error_lines) == 1
    assert error_lines[0].startswith("error: ")
    assert RunStatus.SLACK.value in error_lines[0]
    assert str(out) in error_lines[0]


def test_run_error_is_one_line_and_keeps_the_existing_output(fake_engine, scenario_file, tmp_path):
    out = tmp_path / "run.nc"
    out.write_bytes(b"an earlier good result")
    fake_engine.state.error = RuntimeError("the engine broke")
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(out)])
    assert result.exit_code == 3
    assert "Traceback" not in result.output
    assert result.stderr.splitlines()[0] == "error: RuntimeError: the engine broke"
    assert out.read_bytes() == b"an earlier good result"


@pytest.mark.parametrize("where", ["global", "command"])
def test_debug_shows_the_traceback(fake_engine, scenario_file, tmp_path, where):
    fake_engine.state.error = RuntimeError("the engine broke")
    args = ["run", str(scenario_file), "-o", str(tmp_path / "run.nc")]
    args = ["--debug", *args] if where == "global" else [*args, "--debug"]
    result = runner.invoke(cli.app, args)
    assert result.exit_code == 3
    assert "Traceback" in result.stderr
    assert "error: RuntimeError: the engine broke" in result.stderr


def test_run_checks_the_output_folder_before_running(fake_engine, scenario_file, tmp_path):
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(tmp_path / "nowhere" / "run.nc")])
    assert result.exit_code == 2
    assert "does not exist" in result.stderr
    assert fake_engine.calls == []


def test_run_refuses_to_overwrite_the_scenario(fake_engine, scenario_file):
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(scenario_file)])
    assert result.exit_code == 2
    assert scenario_file.read_text() == 'name = "fake"\n'


def test_run_missing_scenario_exits_2(fake_engine, tmp_path):
    result = runner.invoke(cli.app, ["run", str(tmp_path / "missing.toml"), "-o", str(tmp_path / "run.nc")])
    assert result.exit_code == 2
    assert "scenario file not found" in result.stderr
    assert "Traceback" not in result.output


def test_run_rejects_an_unknown_engine(fake_engine, scenario_file, tmp_path):
    result = runner.invoke(cli.app, ["run", str(scenario_file), "-o", str(tmp_path / "run.nc"), "--engine", "euler"])
    assert result.exit_code == 2
    assert fake_engine.calls == []


def test_progress_bar_only_after_the_delay():
    bar = cli._ProgressBar(enabled=True, delay=3600.0)
    bar(0.5)
    assert bar._progress is None
    bar.close()
    silent = cli._ProgressBar(enabled=False, delay=0.0)
    silent(0.5)
    assert silent._progress is None


# --- plot and info ----------------------------------------------------------------------

def test_plot_writes_the_figures(tmp_path):
    from tethersim.io.files import write_netcdf

    path = write_netcdf(fake_dataset(), tmp_path / "run.nc")
    result = runner.invoke(cli.app, ["plot", str(path), "-o", str(tmp_path / "figures")])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == [
        "orbital_frame.png", "phase_portraits.png", "time_histories.png"]


def test_compare_writes_one_figure_of_several_results(tmp_path):
    from tethersim.io.files import write_netcdf

    first = write_netcdf(fake_dataset(), tmp_path / "a.nc")
    second = write_netcdf(fake_dataset(), tmp_path / "b.nc")
    out = tmp_path / "compare.png"
    result = runner.invoke(cli.app, ["compare", str(first), str(second), "-v", "phi", "-v", "l", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes().startswith(b"\x89PNG")


def test_compare_of_a_missing_variable_exits_2_in_one_line(tmp_path):
    from tethersim.io.files import write_netcdf

    first = write_netcdf(fake_dataset(), tmp_path / "a.nc")
    result = runner.invoke(cli.app, ["compare", str(first), "-v", "nothing", "-o", str(tmp_path / "c.png")])
    assert result.exit_code == 2
    assert result.stderr.startswith("error: ") and len(result.stderr.splitlines()) == 1


def test_plot_of_a_file_that_is_not_a_result_exits_2(tmp_path):
    path = tmp_path / "run.nc"
    path.write_text("not netCDF")
    result = runner.invoke(cli.app, ["plot", str(path), "-o", str(tmp_path / "figures")])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert result.stderr.startswith("error: ") and len(result.stderr.splitlines()) == 1


def test_info_lists_versions_formulations_laws_and_cache():
    result = runner.invoke(cli.app, ["info"])
    assert result.exit_code == 0, result.output
    text = result.stdout
    for word in ("tethersim", "heyoka", "numpy", "scipy", "xarray", "coupled", "linear_feedback", "compile cache"):
        assert word in text


def test_main_entry_point(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["tethersim", "info"])
    with pytest.raises(SystemExit) as exited:
        cli.main()
    assert exited.value.code == 0
    assert "formulations" in capsys.readouterr().out


def test_run_demo_end_to_end(tmp_path):
    out = tmp_path / "demo.nc"
    result = runner.invoke(cli.app, ["run", str(DEMO), "-o", str(out)])
    assert result.exit_code in (0, 1), result.output
    ds = read_result(out)
    assert ds.attrs["scenario_toml"] == DEMO.read_text(encoding="utf-8")
    assert np.isfinite(ds["l"].values[0])


def test_run_small_scenario_end_to_end(tmp_path):
    """The real chain: scenario file, scipy engine, derived outputs, netCDF, CSV, figures."""
    path = tmp_path / "small.toml"
    path.write_text(SMALL_SCENARIO, encoding="utf-8")
    out = tmp_path / "small.nc"
    result = runner.invoke(cli.app, ["run", str(path), "-o", str(out), "--csv", str(tmp_path / "small.csv"),
                                     "--plots", str(tmp_path / "figures")])
    assert result.exit_code == 0, result.output
    ds = read_result(out)
    assert ds.attrs["scenario_toml"] == SMALL_SCENARIO
    assert ds.attrs["status"] == "completed"
    for name, variable in ds.variables.items():
        assert variable.attrs["units"] and variable.attrs["long_name"], name
    assert "ok: small_station" in runner.invoke(cli.app, ["validate", str(path)]).stdout
    # time histories, phase portraits, orbital frame, spacecraft response
    assert len(list((tmp_path / "figures").glob("*.png"))) == 4
