"""The two engines against each other, and the compile cache."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tethersim.integrate import HeyokaEngine, SolverSettings, cache_directory, run
from tethersim.integrate.problem import EllipticOrbit
from tethersim.scenario import Scenario

from conftest import EARTH

DEMO = Path(__file__).resolve().parents[2] / "examples" / "demo.toml"


@pytest.fixture(scope="module")
def demo_problem():
    return Scenario.from_toml(DEMO).to_problem()


@pytest.fixture(scope="module")
def demo_runs(demo_problem):
    heyoka = run(replace(demo_problem, solver=SolverSettings(engine="heyoka", tolerance=1e-15)))
    scipy = run(replace(demo_problem, solver=SolverSettings(engine="scipy", tolerance=3e-14)))
    return heyoka, scipy


def test_demo_lasts_three_orbits(demo_problem) -> None:
    assert math.isclose(demo_problem.duration, 3 * demo_problem.orbital_period(), rel_tol=1e-15)


@pytest.mark.slow
def test_engines_sample_the_same_times_on_the_demo(demo_runs) -> None:
    heyoka, scipy = demo_runs
    np.testing.assert_allclose(scipy.time, heyoka.time, rtol=0, atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("column, name", [(6, "phi"), (8, "alpha")])
def test_engines_agree_on_the_demo_angles_to_1e_8_rad(demo_runs, column: int, name: str) -> None:
    heyoka, scipy = demo_runs
    np.testing.assert_allclose(scipy.state[:, column], heyoka.state[:, column], rtol=0, atol=1e-8, err_msg=name)


@pytest.mark.slow
def test_engines_agree_on_the_demo_length(demo_runs) -> None:
    heyoka, scipy = demo_runs
    np.testing.assert_allclose(scipy.state[:, 4], heyoka.state[:, 4], rtol=1e-9)


@pytest.mark.slow
def test_engines_locate_the_demo_events_at_the_same_times(demo_runs) -> None:
    heyoka, scipy = demo_runs
    assert [e.kind for e in scipy.events] == [e.kind for e in heyoka.events]
    np.testing.assert_allclose([e.time for e in scipy.events], [e.time for e in heyoka.events], rtol=0, atol=1e-4)


@pytest.mark.slow
def test_engines_agree_on_an_elliptic_orbit(demo_problem) -> None:
    orbit = EllipticOrbit.from_perigee_apogee(EARTH.mu, EARTH.radius + 300e3, EARTH.radius + 360e3, 0.0)
    problem = replace(demo_problem, orbit=orbit, duration=demo_problem.duration / 3)
    heyoka = run(replace(problem, solver=SolverSettings(engine="heyoka", tolerance=1e-15)))
    scipy = run(replace(problem, solver=SolverSettings(engine="scipy", tolerance=3e-14)))
    np.testing.assert_allclose(scipy.state[:, 6], heyoka.state[:, 6], rtol=0, atol=1e-8)


def test_compiled_integrator_is_cached_on_disk(demo_problem, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    short = replace(demo_problem, duration=600.0)
    run(short)
    assert len(list(tmp_path.glob("heyoka-*.pickle"))) == 1


def test_a_run_from_the_disk_cache_equals_a_freshly_compiled_run(demo_problem, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    short = replace(demo_problem, duration=600.0)
    fresh = run(short)
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    cached = run(short)
    np.testing.assert_array_equal(cached.state, fresh.state)


def test_cache_directory_follows_the_environment(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path / "here"))
    assert cache_directory() == tmp_path / "here"


def test_repeated_runs_are_bit_identical(demo_problem) -> None:
    short = replace(demo_problem, duration=1200.0)
    np.testing.assert_array_equal(run(short).state, run(short).state)


def test_entries_compiled_from_other_sources_are_removed(demo_problem, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    stale = tmp_path / "heyoka-0000000000000000-old.pickle"
    stale.write_bytes(b"compiled by another version")
    run(replace(demo_problem, duration=600.0))
    assert not stale.exists()
