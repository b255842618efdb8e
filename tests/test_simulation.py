"""``simulate``: from a Problem or a scenario file to a result (short runs on the scipy engine)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from typing import Any
from pathlib import Path

import numpy as np
import pytest

from fake_run import SMALL_SCENARIO, fake_problem
from tethersim.control.tension import ConstantTension, LinearFeedback
from tethersim.integrate.problem import EventSettings, Problem, SolverSettings
from tethersim.model import OUTPUT_METADATA
from tethersim.simulation import simulate


def station_problem() -> Problem:
    """A quarter orbit of a 1 km tether held by a feedback law, on the scipy engine."""
    problem = fake_problem()
    return dataclasses.replace(
        problem,
        initial=dataclasses.replace(problem.initial, l=1000.0, l_dot=0.0, phi=0.01),
        law=LinearFeedback(a=4.0, b=1.0, c=3.0, l_c=1000.0),
        events=EventSettings(),
        duration=0.25 * problem.orbital_period(),
        output_step=60.0,
        solver=SolverSettings(engine="scipy", tolerance=1e-10),
    )


def test_simulate_a_problem():
    ds = simulate(station_problem())
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["engine"] == "scipy"
    assert ds.attrs["scenario_name"] == "python_problem"
    assert ds.attrs["scenario_sha256"] == hashlib.sha256(ds.attrs["scenario_toml"].encode()).hexdigest()
    assert "Problem(" in ds.attrs["scenario_toml"]
    assert set(OUTPUT_METADATA) <= set(ds.data_vars)
    for name, variable in ds.variables.items():
        assert variable.attrs["units"] and variable.attrs["long_name"], name
    assert ds["l"].values[0] == 1000.0
    assert np.all(np.isfinite(ds["first_integral"].values))


def test_a_callable_law_runs_on_scipy_and_says_why():
    problem = dataclasses.replace(station_problem(), solver=SolverSettings(engine="heyoka", tolerance=1e-10))
    calls = []

    def hold(t, state):
        calls.append(len(state))
        return 0.2

    ds = simulate(problem, law=hold)
    assert ds.attrs["engine"] == "scipy"
    assert ds.attrs["engine_requested"] == "scipy"
    assert "callable" in ds.attrs["engine_note"]
    assert ds.attrs["law"] == "callable"
    assert "hold" in json.loads(ds.attrs["law_parameters"])["function"]
    assert "CallableTension" in ds.attrs["law_override"]
    assert calls and set(calls) == {6}  # circular orbit: [l, l_dot, phi, phi_dot, alpha, alpha_dot]
    np.testing.assert_allclose(ds["tension"].values, 0.2)


def test_a_built_in_law_overrides_the_problem_law():
    ds = simulate(station_problem(), law=ConstantTension(tension=0.3))
    assert ds.attrs["law"] == "constant"
    assert json.loads(ds.attrs["law_parameters"]) == {"tension": {"value": 0.3, "units": "N"}}
    assert ds.attrs["engine_note"] == ""


def test_an_unknown_engine_or_law_is_refused():
    with pytest.raises(ValueError, match="engine"):
        simulate(station_problem(), engine="euler")
    with pytest.raises(TypeError, match="law"):
        not_a_law: Any = 3.0  # deliberately of the wrong type
        simulate(station_problem(), law=not_a_law)


def test_simulate_a_scenario_file(tmp_path: Path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL_SCENARIO, encoding="utf-8")
    ds = simulate(path)
    assert ds.attrs["scenario_name"] == "small_station"
    assert ds.attrs["scenario_toml"] == SMALL_SCENARIO
    assert ds.attrs["scenario_sha256"] == hashlib.sha256(SMALL_SCENARIO.encode()).hexdigest()
    assert ds.attrs["status"] == "completed"
