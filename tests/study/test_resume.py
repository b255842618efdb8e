"""Nothing lost: a real sweep killed with SIGKILL mid-way and resumed gives the store of an
uninterrupted sweep, bit for bit, recomputing only the cases its manifest does not list."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import xarray as xr

from studies import differences, gains, write
from tethersim.study import sweep
from tethersim.study.store import MANIFEST

CASES = 16
CHUNK = 2


@dataclass
class Interrupted:
    finished_at_kill: list[int]
    return_code: int
    resumed_runs: int
    resumed: xr.Dataset
    manifest_after: list[int]
    uninterrupted: xr.Dataset


def _finished(store: Path) -> list[int] | None:
    try:
        return list(json.loads((store / MANIFEST).read_text(encoding="utf-8"))["finished_cases"])
    except (OSError, ValueError):
        return None


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory: pytest.TempPathFactory) -> Interrupted:
    folder = tmp_path_factory.mktemp("resume")
    study = write(folder, gains(cases_b=CASES // 2, samples=2))
    store = folder / "killed.zarr"
    process = subprocess.Popen([sys.executable, "-m", "tethersim.cli", "sweep", str(study), "-o", str(store),
                                "--workers", "0", "--chunk", str(CHUNK)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 600.0
    finished: list[int] = []
    try:
        while time.monotonic() < deadline and process.poll() is None:
            finished = _finished(store) or []
            if finished:
                process.send_signal(signal.SIGKILL)
                break
            time.sleep(0.005)
    finally:
        if process.poll() is None:
            process.kill()
        process.wait()
    at_kill = _finished(store) or []
    runs = []
    resumed = sweep(study, store, workers=0, resume=True, progress=lambda done, total: runs.append(done))
    uninterrupted = sweep(study, folder / "uninterrupted.zarr", workers=0, chunk=CHUNK)
    return Interrupted(at_kill, process.returncode, len(runs), resumed, _finished(store) or [], uninterrupted)


def test_the_sweep_was_killed(interrupted: Interrupted) -> None:
    assert interrupted.return_code == -signal.SIGKILL


def test_the_kill_came_mid_way(interrupted: Interrupted) -> None:
    assert 0 < len(interrupted.finished_at_kill) < CASES


def test_the_manifest_lists_whole_chunks(interrupted: Interrupted) -> None:
    chunks = {case // CHUNK for case in interrupted.finished_at_kill}
    assert sorted(interrupted.finished_at_kill) == sorted(c * CHUNK + i for c in chunks for i in range(CHUNK))


def test_the_resume_runs_only_the_missing_cases(interrupted: Interrupted) -> None:
    assert interrupted.resumed_runs == CASES - len(interrupted.finished_at_kill)


def test_the_resumed_manifest_lists_every_case(interrupted: Interrupted) -> None:
    assert interrupted.manifest_after == list(range(CASES))


def test_the_resumed_store_equals_an_uninterrupted_one_bit_for_bit(interrupted: Interrupted) -> None:
    assert differences(interrupted.resumed, interrupted.uninterrupted) == []


def test_resuming_a_finished_store_runs_nothing(tmp_path: Path) -> None:
    study = write(tmp_path, gains(cases_b=1, samples=2))
    sweep(study, tmp_path / "done.zarr", workers=0)
    runs: list[int] = []
    sweep(study, tmp_path / "done.zarr", workers=0, resume=True, progress=lambda done, total: runs.append(done))
    assert runs == []

