"""A study whose cases share their phase systems runs them in heyoka's batch mode: the same
statuses and, to the integrator's tolerance, the same metrics and histories as case by case."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from studies import DEMO, differences, gains, write
from tethersim.io.study import Study, StudyError
from tethersim.study import run_one, sweep
from tethersim.study import cases as cases_module
from tethersim.study.metrics import RUN_METRICS

CHUNK = 4  # cases per chunk: 9 cases make chunks of 4, 4 and 1 (a batch padded, a case alone)

# The batch's lanes follow the scalar runs to 10 x tolerance x steps of each variable's scale
# (tests/integrate/test_batch.py): the demo's tolerance 1e-14 and its at most ~400 steps give
# 4e-11. A metric is a sample of the state or the tension, or a difference of two, so it agrees
# to that bound relative to its magnitude, with 1 of its unit as the floor of a metric near
# zero (a difference of two samples, such as the final swing). Observed: 2e-13 at most.
BOUND = 10 * 1e-14 * 400  # [1]


@pytest.fixture(scope="module")
def batched() -> xr.Dataset:
    return sweep(Study.from_text(gains(3, 3, batch=True), "batched"), workers=0, chunk=CHUNK)


@pytest.fixture(scope="module")
def alone() -> xr.Dataset:
    return sweep(Study.from_text(gains(3, 3, batch=False), "alone"), workers=0, chunk=CHUNK)


def test_a_study_is_batched_by_default() -> None:
    assert Study.from_text(gains(), "default").batch is True


def test_batch_false_runs_every_case_alone() -> None:
    assert Study.from_text(gains(batch=False), "off").batch is False


def test_a_batch_option_that_is_not_a_boolean_names_the_field() -> None:
    text = gains().replace("[study]\n", "[study]\nbatch = \"yes\"\n")
    with pytest.raises(StudyError, match="study.batch"):
        Study.from_text(text, "bad")


def test_the_cases_run_in_batches(monkeypatch: pytest.MonkeyPatch) -> None:
    sizes: list[int] = []
    real = cases_module.simulate_batch

    def counting(scenarios):  # type: ignore[no-untyped-def]
        sizes.append(len(scenarios))
        return real(scenarios)

    monkeypatch.setattr(cases_module, "simulate_batch", counting)
    sweep(Study.from_text(gains(3, 3, batch=True), "counted"), workers=0, chunk=CHUNK)
    assert sizes == [4, 4]  # the chunks of 4; the last chunk's single case runs alone


def test_batched_cases_have_the_statuses_of_cases_run_alone(batched: xr.Dataset, alone: xr.Dataset) -> None:
    assert batched["status"].values.tolist() == alone["status"].values.tolist()


@pytest.mark.parametrize("name", RUN_METRICS)
def test_a_batched_metric_is_that_of_the_case_run_alone(batched: xr.Dataset, alone: xr.Dataset, name: str) -> None:
    x, y = batched[name].values, alone[name].values
    assert np.all(np.abs(x - y) <= BOUND * np.maximum(np.abs(y), 1.0))


def test_a_batched_history_is_that_of_the_case_run_alone(batched: xr.Dataset, alone: xr.Dataset) -> None:
    x, y = batched["history_l"].values, alone["history_l"].values
    assert np.all(np.abs(x - y) <= BOUND * np.max(np.abs(y)))


def test_a_case_run_again_gives_the_numbers_of_the_batched_study(batched: xr.Dataset) -> None:
    again = run_one(Study.from_text(gains(3, 3, batch=True), "batched"), 5, chunk=CHUNK)
    names = ("final_length_m", "max_abs_phi_deg", "peak_tension_n", "final_swing_amplitude_deg")
    assert [again.metrics[name] for name in names] == [float(batched[name].values[5]) for name in names]


def test_a_case_on_the_scipy_engine_runs_alone_in_a_batched_study(tmp_path: Path) -> None:
    scenario = write(tmp_path, DEMO.read_text(encoding="utf-8").replace('engine = "heyoka"', 'engine = "scipy"')
                     .replace("duration_orbits = 3", "duration_orbits = 0.2"), "scipy.toml")
    text = f'scenario = "{scenario}"\n[study]\nname = "scipy"\n[[grid]]\npath = "tension.b"\nvalues = [2.0, 2.5]\n'
    on = sweep(Study.from_text(text, "on"), workers=0)
    off = sweep(Study.from_text(text.replace("[study]\n", "[study]\nbatch = false\n"), "off"), workers=0)
    # The same runs bit for bit (the study texts, in the attributes, differ by the option).
    assert differences(_metrics(on), _metrics(off)) == []


def _metrics(ds: xr.Dataset) -> xr.Dataset:
    out = ds[list(RUN_METRICS) + ["status"]]
    out.attrs = {}
    return out
