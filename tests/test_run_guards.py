"""What a hostile user of `tethersim` finds: every run ends with a status and an exit code, a
scenario `validate` accepts does not die in `run`, and the docs give phi's sign as CONVENTIONS.md.

Each case is the bundled demo with one line changed."""

from __future__ import annotations

import json
import re
import time
from dataclasses import replace
from pathlib import Path

import pytest
import xarray as xr
from typer.testing import CliRunner

from tethersim import cli
from tethersim.io.scenario import Scenario
from tethersim.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
DEMO = (ROOT / "examples" / "demo.toml").read_text(encoding="utf-8")
runner = CliRunner()

def _scenario(tmp_path: Path, **changes: str) -> Path:
    """The demo with ``key = value`` lines replaced (``key`` the start of the line)."""
    text = DEMO
    for key, value in changes.items():
        text, count = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
        assert count == 1, key
    path = tmp_path / "case.toml"
    path.write_text(text, encoding="utf-8")
    return path


# --- bodies underground: the run ends below_surface, exit 1, the result written ----------------

@pytest.mark.parametrize("engine", ["heyoka", "scipy"])
def test_a_run_whose_end_body_meets_the_ground_exits_1_with_one_line(tmp_path, engine: str) -> None:
    path = _scenario(tmp_path, altitude='"10 km"')
    result = runner.invoke(cli.app, ["run", str(path), "-o", str(tmp_path / "out.nc"), "--engine", engine])
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert (result.exit_code, len(errors), "below_surface" in errors[0], "end body" in errors[0]) == (1, 1, True, True)


@pytest.mark.parametrize("engine", ["heyoka", "scipy"])
def test_the_result_of_a_run_below_the_surface_is_written_with_its_status(tmp_path, engine: str) -> None:
    path = _scenario(tmp_path, altitude='"10 km"')
    runner.invoke(cli.app, ["run", str(path), "-o", str(tmp_path / "out.nc"), "--engine", engine])
    with xr.open_dataset(tmp_path / "out.nc") as ds:
        assert (ds.attrs["status"], json.loads(ds.attrs["events"])[-1]["kind"]) == ("below_surface", "below_surface")


@pytest.mark.parametrize("engine", ["heyoka", "scipy"])
def test_the_papers_runaway_ends_below_the_surface(engine: str) -> None:
    """The README's `paper` line: the printed equations have no station for the demo's law, and
    the tether runs out until the end body meets the ground (it would reach 25,787 km)."""
    problem = Scenario.from_toml(ROOT / "examples" / "demo.toml").to_problem()
    paper = replace(problem, formulation="paper", solver=replace(problem.solver, engine=engine))
    assert simulate(paper).attrs["status"] == "below_surface"


# --- validate refuses what run could not do, naming the field ----------------------------------

#: Case: (the line replaced, by the line, the message's start expected). Each of these passed
#: `validate` and then died in `run` (MemoryError, OverflowError, a hang) or crashed `validate`.
REFUSED = {
    "orbit altitude 1 m": ('altitude = "330 km"', 'altitude = "1 m"', "initial.length = 100.0 m: puts the end body"),
    "tether longer than the orbit radius": ('length = "100 m"', 'length = "7000 km"',
                                            "initial.length = 7000000.0 m: 1.044 of the orbit radius"),
    "output step 1e-6 s": ('output_step = "10 s"', 'output_step = "1e-6 s"',
                           "simulation.output_step = 1e-06 s: 1.64e+10 output samples"),
    "output step 1e-320 s": ('output_step = "10 s"', 'output_step = "1e-320 s"',
                             "simulation.output_step = 1e-320 s: inf output samples"),
    "duration 1e9 s": ("duration_orbits = 3 ", 'duration = "1e9 s"',
                       "simulation.output_step = 10.0 s: 1e+08 output samples over the duration of 1e+09 s"),
    "tolerance 1e-60": ("tolerance = 1e-14", "tolerance = 1e-60", "simulation.tolerance = 1e-60: below the floor"),
    "tolerance 1e-100": ("tolerance = 1e-14", "tolerance = 1e-100", "simulation.tolerance = 1e-100: below the floor"),
    "apogee 1e20 km": ('kind = "circular"', 'kind = "elliptic"\nperigee_altitude = "330 km"\n'
                       'apogee_altitude = "1e20 km"\ntrue_anomaly = "0 deg"\n#',
                       'orbit.apogee_altitude = "1e20 km": the eccentricity'),
    "orbit altitude 3.3e302 km": ('altitude = "330 km"', 'altitude = "3.3e302 km"',
                                  'orbit.altitude = "3.3e302 km": too large, its rate'),
}


def _refused_case(tmp_path: Path, case: str) -> tuple[Path, str]:
    old, new, expected = REFUSED[case]
    text = DEMO
    if case == "apogee 1e20 km":  # the circular orbit's altitude goes with it
        text = text.replace('altitude = "330 km"', "# altitude")
    assert text.count(old) == 1, old
    path = tmp_path / "case.toml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path, expected


@pytest.mark.parametrize("case", list(REFUSED))
def test_validate_refuses_a_scenario_run_could_not_do_and_exits_2(tmp_path, case: str) -> None:
    path, _ = _refused_case(tmp_path, case)
    assert runner.invoke(cli.app, ["validate", str(path)]).exit_code == 2


@pytest.mark.parametrize("case", list(REFUSED))
def test_validates_error_names_the_field_its_value_and_unit(tmp_path, case: str) -> None:
    path, expected = _refused_case(tmp_path, case)
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert expected in result.stderr


def test_validate_refuses_a_capsule_flight_of_too_many_samples(tmp_path) -> None:
    text = (ROOT / "examples" / "yes2_return.toml").read_text(encoding="utf-8")
    old = 'output_step = "1 s"                             # spacing of the flight\'s samples [s]'
    assert text.count(old) == 1
    path = tmp_path / "case.toml"
    path.write_text(text.replace(old, 'output_step = "1e-6 s"'), encoding="utf-8")
    result = runner.invoke(cli.app, ["validate", str(path)])
    assert (result.exit_code, 'capsule.output_step = "1e-6 s": 8.64e+10 samples' in result.stderr) == (2, True)


def test_the_tightest_tolerance_of_the_project_is_still_accepted(tmp_path) -> None:
    """1e-16, the benchmarks' reference tolerance, is above the floor (5.6e-17)."""
    assert runner.invoke(cli.app, ["validate", str(_scenario(tmp_path, tolerance="1e-16"))]).exit_code == 0


def test_the_length_ratio_is_a_scenario_setting(tmp_path) -> None:
    path = tmp_path / "case.toml"
    path.write_text(DEMO.replace('on_target = "stop"', 'on_target = "stop"\nmax_length_ratio = 0.002'), encoding="utf-8")
    assert Scenario.from_toml(path).to_problem().events.max_length_ratio == 0.002


def test_the_wall_clock_limit_is_a_scenario_setting(tmp_path) -> None:
    path = tmp_path / "case.toml"
    path.write_text(DEMO + 'wall_time_limit = "2 min"\n', encoding="utf-8")
    assert Scenario.from_toml(path).to_problem().solver.wall_time_limit == 120.0


# --- a slow start shows its progress ----------------------------------------------------------

def test_the_progress_bar_appears_for_a_run_that_has_reported_nothing() -> None:
    """A compile or a first step slower than the delay: the bar appears all the same."""
    bar = cli._ProgressBar(enabled=True, delay=0.05)
    deadline = time.monotonic() + 10.0  # s: the timer fires after 0.05 s; 10 s of slack for a loaded machine
    while bar._progress is None and time.monotonic() < deadline:
        time.sleep(0.01)
    shown = bar._progress is not None
    bar.close()
    assert shown


def test_a_closed_progress_bar_never_appears() -> None:
    bar = cli._ProgressBar(enabled=True, delay=0.05)
    bar.close()
    time.sleep(0.2)  # s: four times the delay
    assert bar._progress is None


# --- the sign of phi in words -----------------------------------------------------------------

DOCUMENTS = [ROOT / "README.md", ROOT / "CONVENTIONS.md", *sorted((ROOT / "docs").glob("*.md")),
             *sorted((ROOT / "examples").glob("*.toml"))]


def _sign_statements() -> list[tuple[str, str, str]]:
    """``(file, sign, word)``: each explicit sign of phi and the nearest of "ahead"/"behind" on its
    line that is said of the end body (not of the spacecraft: "spacecraft ahead")."""
    found = []
    for path in DOCUMENTS:
        for line in path.read_text(encoding="utf-8").splitlines():
            for sign in re.finditer(r"phi\s*([<>])\s*0", line):
                words = [(abs(m.start() - sign.start()), m.group(0)) for m in re.finditer(r"\b(ahead|behind)\b", line)
                         if "spacecraft" not in line[max(0, m.start() - 12):m.start()]]
                if words:
                    found.append((path.name, sign.group(1), min(words)[1]))
    return found


def test_the_docs_state_the_sign_of_phi_somewhere() -> None:
    assert len(_sign_statements()) >= 5


@pytest.mark.parametrize("path", DOCUMENTS, ids=lambda p: p.name)
def test_negative_phi_is_ahead_and_positive_phi_behind_in_every_document(path: Path) -> None:
    wrong = [(name, sign, word) for name, sign, word in _sign_statements()
             if name == path.name and word != {"<": "ahead", ">": "behind"}[sign]]
    assert wrong == []


@pytest.mark.parametrize("path", [ROOT / "README.md", ROOT / "examples" / "dynamic.toml"], ids=lambda p: p.name)
def test_the_dynamic_run_out_swings_the_end_body_ahead(path: Path) -> None:
    """The run-out puts the end body at phi < 0 (the dynamic example's test): ahead of the vertical."""
    text = path.read_text(encoding="utf-8")
    assert re.search(r"60 deg ahead of the (local )?vertical", text) and not re.search(r"deg behind", text)
