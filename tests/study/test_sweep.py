"""A study run serially: one row per case, the inputs with their units, statuses, metrics, histories."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import tethersim
from studies import DEMO, differences, gains, write
from tethersim.io.study import Study
from tethersim.study import run_one, sweep
from tethersim.study import cases as cases_module
from tethersim.study.store import StoreError


@pytest.fixture(scope="module")
def study_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # Each case run alone, as simulate runs it: its numbers are compared bit for bit with
    # simulate's (the batched cases agree with them to the tolerance: test_batch_sweep.py).
    return write(tmp_path_factory.mktemp("gains"), gains(batch=False))


@pytest.fixture(scope="module")
def result(study_file: Path, tmp_path_factory: pytest.TempPathFactory) -> xr.Dataset:
    return sweep(study_file, tmp_path_factory.mktemp("out") / "gains.zarr", workers=0, chunk=3)


def test_the_dataset_has_a_row_per_case(result: xr.Dataset) -> None:
    assert result.sizes["case"] == 4


def test_an_input_carries_its_unit_and_scenario_path(result: xr.Dataset) -> None:
    assert (result["initial_length_rate"].attrs["units"], result["initial_length_rate"].attrs["scenario_path"]) == \
        ("m s-1", "initial.length_rate")


def test_the_inputs_are_those_the_study_draws(result: xr.Dataset, study_file: Path) -> None:
    study = Study.from_toml(study_file)
    assert result["initial_length_rate"].values.tolist() == [study.case_values(k)["initial.length_rate"]
                                                             for k in range(4)]


def test_every_case_of_the_demo_completes(result: xr.Dataset) -> None:
    assert result["status"].values.tolist() == ["completed"] * 4


def test_a_case_metric_is_that_of_the_summary_of_its_own_run(result: xr.Dataset, study_file: Path) -> None:
    ds = tethersim.simulate(Study.from_toml(study_file).case_scenario(3))
    assert float(result["final_length_m"].values[3]) == json.loads(ds.attrs["summary"])["final_length_m"]


def test_a_history_is_the_run_on_the_common_time_grid(result: xr.Dataset, study_file: Path) -> None:
    ds = tethersim.simulate(Study.from_toml(study_file).case_scenario(1))
    expected = np.interp(result["history_time"].values, ds["time"].values, ds["l"].values)
    assert np.array_equal(result["history_l"].values[1], expected)


def test_a_metric_carries_its_unit(result: xr.Dataset) -> None:
    assert result["peak_tension_n"].attrs["units"] == "N"


def test_the_provenance_holds_the_study_and_the_scenario(result: xr.Dataset, study_file: Path) -> None:
    assert (result.attrs["study_text"], result.attrs["scenario_text"]) == \
        (study_file.read_text(encoding="utf-8"), DEMO.read_text(encoding="utf-8"))


def test_the_store_holds_what_sweep_returns_in_memory(result: xr.Dataset, study_file: Path) -> None:
    in_memory = sweep(study_file, workers=0, chunk=3)
    # The store reads strings back as numpy's StringDType: compare their text.
    strings = ["status", "status_message", "mission_status", "mission_status_message"]
    assert differences(in_memory.drop_vars(strings), result.drop_vars(strings)) == []


def test_a_case_run_alone_gives_the_numbers_of_the_study(result: xr.Dataset, study_file: Path) -> None:
    alone = run_one(study_file, 2)
    assert [alone.metrics[name] for name in ("final_length_m", "max_abs_phi_deg", "peak_tension_n")] == \
        [float(result[name].values[2]) for name in ("final_length_m", "max_abs_phi_deg", "peak_tension_n")]


def test_an_invalid_drawn_value_is_the_status_of_its_case(tmp_path: Path) -> None:
    study = write(tmp_path, f'scenario = "{DEMO}"\n[study]\nname = "bad"\n[[grid]]\npath = "spacecraft.mass"\n'
                            'values = ["-1 kg", "6 t"]\n')
    ds = sweep(study, workers=0)
    assert ds["status"].values.tolist() == ["invalid", "completed"]


def test_an_invalid_case_says_which_field_and_why(tmp_path: Path) -> None:
    study = write(tmp_path, f'scenario = "{DEMO}"\n[study]\nname = "bad"\n[[grid]]\npath = "spacecraft.mass"\n'
                            'values = ["-1 kg"]\n')
    message = str(sweep(study, workers=0)["status_message"].values[0])
    assert message == "spacecraft.mass = -1.0: a mass must be positive; expected > 0 kg"


def test_an_invalid_case_has_no_metrics(tmp_path: Path) -> None:
    study = write(tmp_path, f'scenario = "{DEMO}"\n[study]\nname = "bad"\n[[grid]]\npath = "spacecraft.mass"\n'
                            'values = ["-1 kg"]\n')
    assert math.isnan(float(sweep(study, workers=0)["final_length_m"].values[0]))


def test_a_case_that_raises_is_recorded_and_the_study_goes_on(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # batch = false: the cases run through simulate, which the test makes raise.
    study = write(tmp_path, f'scenario = "{DEMO}"\n[study]\nname = "raises"\nbatch = false\n[[grid]]\n'
                            'path = "tension.b"\nvalues = [2.0, 2.5]\n')
    real = cases_module.simulate

    def failing(scenario: object, **kwargs: object) -> xr.Dataset:
        if scenario.to_problem().law.b == 2.0:  # type: ignore[attr-defined]
            raise RuntimeError("a disk went away")
        return real(scenario, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(cases_module, "simulate", failing)
    ds = sweep(study, workers=0)
    assert [ds["status"].values.tolist(), str(ds["status_message"].values[0]).split(" (at ")[0]] == \
        [["error", "completed"], "RuntimeError: a disk went away"]


def test_an_existing_output_is_not_overwritten(study_file: Path, tmp_path: Path) -> None:
    (tmp_path / "out.zarr").mkdir()
    with pytest.raises(StoreError, match="--force"):
        sweep(study_file, tmp_path / "out.zarr", workers=0)


def test_force_replaces_an_existing_output(study_file: Path, tmp_path: Path, result: xr.Dataset) -> None:
    (tmp_path / "out.zarr").mkdir()
    (tmp_path / "out.zarr" / "stale").write_text("x", encoding="utf-8")
    assert differences(sweep(study_file, tmp_path / "out.zarr", workers=0, chunk=3, force=True), result) == []


def test_resume_refuses_the_store_of_another_study(study_file: Path, tmp_path: Path) -> None:
    other = write(tmp_path, gains().replace("seed = 7", "seed = 8"))
    target = tmp_path / "gains.zarr"
    sweep(study_file, target, workers=0, chunk=3)
    with pytest.raises(StoreError, match="another study"):
        sweep(other, target, workers=0, resume=True)


def test_import_tethersim_and_a_run_import_neither_dask_nor_zarr() -> None:
    import subprocess
    import sys

    code = ("import sys, tethersim; tethersim.simulate; tethersim.Scenario; import tethersim.io.study; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed', 'zarr')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
