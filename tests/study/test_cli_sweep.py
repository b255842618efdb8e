"""``tethersim sweep``: exit codes, messages, the store it writes and ``--case``."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from studies import DEMO, gains, write
from tethersim import cli
from tethersim.study.store import open_store

runner = CliRunner()


@pytest.fixture(scope="module")
def study_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write(tmp_path_factory.mktemp("cli"), gains(cases_b=1))


def test_sweep_writes_the_store_and_exits_0(study_file: Path, tmp_path: Path) -> None:
    outcome = runner.invoke(cli.app, ["sweep", str(study_file), "-o", str(tmp_path / "out.zarr"), "--workers", "0"])
    assert (outcome.exit_code, open_store(tmp_path / "out.zarr").sizes["case"]) == (0, 2)


def test_an_invalid_study_exits_2_with_every_error(tmp_path: Path) -> None:
    bad = write(tmp_path, f'scenario = "{DEMO}"\n[study]\nname = "x"\nsead = 1\n[[grid]]\npath = "tension.aa"\n'
                          'values = [1]\n')
    outcome = runner.invoke(cli.app, ["sweep", str(bad), "-o", str(tmp_path / "out.zarr")])
    assert (outcome.exit_code, outcome.stderr.splitlines()[1:]) == (2, ["  study.sead: unknown key; did you mean 'seed'?"])


def test_an_existing_output_exits_2_and_is_kept(study_file: Path, tmp_path: Path) -> None:
    (tmp_path / "out.zarr").mkdir()
    outcome = runner.invoke(cli.app, ["sweep", str(study_file), "-o", str(tmp_path / "out.zarr"), "--workers", "0"])
    assert (outcome.exit_code, list((tmp_path / "out.zarr").iterdir())) == (2, [])


def test_case_prints_the_numbers_of_the_store(study_file: Path, tmp_path: Path) -> None:
    runner.invoke(cli.app, ["sweep", str(study_file), "-o", str(tmp_path / "out.zarr"), "--workers", "0"])
    outcome = runner.invoke(cli.app, ["sweep", str(study_file), "--case", "1"])
    printed = dict(line.split(" = ", 1) for line in outcome.stdout.splitlines() if " = " in line)
    assert float(printed["final_length_m"]) == float(open_store(tmp_path / "out.zarr")["final_length_m"].values[1])


def test_a_case_beyond_the_study_exits_2(study_file: Path) -> None:
    assert runner.invoke(cli.app, ["sweep", str(study_file), "--case", "2"]).exit_code == 2


def test_workers_and_a_scheduler_together_exit_2(study_file: Path, tmp_path: Path) -> None:
    outcome = runner.invoke(cli.app, ["sweep", str(study_file), "-o", str(tmp_path / "out.zarr"), "--workers", "2",
                                      "--scheduler", "tcp://127.0.0.1:1"])
    assert outcome.exit_code == 2
