"""The two engines against each other, and the compile cache."""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tethersim.integrate import HeyokaEngine, SolverSettings, cache_directory, run
from tethersim.integrate.recording import Constants as _Constants, constants_function as _constants_function
from tethersim.integrate.problem import EllipticOrbit
from tethersim.io.scenario import Scenario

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


def _current_entry(folder: Path, name: str, size: int, age: float) -> Path:
    """A cache entry of the current sources, ``size`` bytes, last used ``age`` seconds ago."""
    import os
    import time

    from tethersim.integrate.engines import _source_fingerprint

    entry = folder / f"heyoka-{_source_fingerprint()}-{name}.pickle"
    entry.write_bytes(b"x" * size)
    os.utime(entry, (time.time() - age, time.time() - age))
    return entry


@pytest.fixture
def crowded_cache(demo_problem, tmp_path, monkeypatch):
    """Three old entries of 1 MiB each and a limit of 2 MiB; then a run compiles its own."""
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("TETHERSIM_CACHE_MAX_MB", "2")
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    old = {age: _current_entry(tmp_path, f"old{age}", 2**20, age) for age in (300.0, 200.0, 100.0)}
    run(replace(demo_problem, duration=600.0))
    written = [p for p in tmp_path.glob("heyoka-*.pickle") if p not in old.values()]
    return old, written


def test_the_cache_is_kept_under_its_limit(crowded_cache, tmp_path) -> None:
    assert sum(p.stat().st_size for p in tmp_path.glob("heyoka-*.pickle")) <= 2 * 2**20


def test_the_least_recently_used_entries_go_first(crowded_cache) -> None:
    old, _ = crowded_cache
    assert [age for age, entry in old.items() if entry.exists()] == [100.0]


def test_the_entry_just_written_is_kept(crowded_cache) -> None:
    _, written = crowded_cache
    assert len(written) == 1


def test_a_disk_hit_renews_the_entry(demo_problem, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    short = replace(demo_problem, duration=600.0)
    run(short)
    (entry,) = tmp_path.glob("heyoka-*.pickle")
    import os

    os.utime(entry, (1.0, 1.0))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    run(short)
    assert entry.stat().st_mtime > 1.0


@pytest.mark.parametrize("text", ["abc", "-1", "nan"])
def test_a_bad_cache_limit_is_refused_with_its_value(monkeypatch, text: str) -> None:
    from tethersim.integrate import cache_limit

    monkeypatch.setenv("TETHERSIM_CACHE_MAX_MB", text)
    with pytest.raises(ValueError, match=f"TETHERSIM_CACHE_MAX_MB = '{text}': expected a size in MiB, at least 0"):
        cache_limit()


# -- runtime constants: subexpressions of parameters alone are computed in Python ---------------


def _compiled_demo(demo_problem, tmp_path, monkeypatch, duration: float = 600.0):
    """The one compiled integrator of a short demo run (fresh memory and disk caches)."""
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    run(replace(demo_problem, duration=duration))
    (compiled,) = HeyokaEngine._memory.values()
    return compiled


def test_no_series_of_parameters_alone_is_compiled(demo_problem, tmp_path, monkeypatch) -> None:
    # A Taylor series of parameters alone (like p0 + p1) has zero derivatives, yet each product
    # with it costs quadratic work per step; every entry past the state must involve the state.
    compiled = _compiled_demo(demo_problem, tmp_path, monkeypatch)
    ta = compiled.integrator
    n_state = len(ta.state)
    entries = [str(expression) for expression, _ in ta.decomposition[n_state:-n_state]]
    parameters_alone = [e for e in entries if not re.search(r"\bu_\d+\b|\bz\d+\b|\bt\b", e)]
    assert parameters_alone == [], parameters_alone


def test_recorded_constants_become_one_parameter_each() -> None:
    import heyoka as hy

    constants = _Constants(hy, n_raw=2)
    p0, p1 = constants.parameter(0), constants.parameter(1)
    x = hy.make_vars("x")
    expression = constants.expression((p0 + p1) * 2.0 * x)
    assert str(expression) == "(p2 * x)"


def test_recorded_constants_are_evaluated_from_the_parameters() -> None:
    import heyoka as hy

    constants = _Constants(hy, n_raw=2)
    p0, p1 = constants.parameter(0), constants.parameter(1)
    x = hy.make_vars("x")
    constants.expression(constants.namespace.sqrt(p0 + p1) / p1 * x)
    values = _constants_function(constants.program())([7.0, 2.0])
    assert values == [math.sqrt(9.0) / 2.0]  # the same floating-point operations, so exact


@pytest.mark.parametrize("make, expected", [
    (lambda c, ns: 1.0 / (c.parameter(0) - c.parameter(1)), math.inf),
    (lambda c, ns: ns.sqrt(c.parameter(0) - 2.0 * c.parameter(1)), math.nan),
])
def test_constants_python_refuses_become_inf_or_nan_as_compiled_code_gives(make, expected: float) -> None:
    # math raises on 1/0 and sqrt(-1); the compiled integrator would carry inf or nan into the
    # state and stop as non_finite, so the constants must be inf or nan too, not an exception.
    import heyoka as hy

    constants = _Constants(hy, n_raw=2)
    constants.expression(make(constants, constants.namespace) * hy.make_vars("x"))
    (value,) = _constants_function(constants.program())([1.0, 1.0])
    assert (math.isnan(value) if math.isnan(expected) else value == expected), value


def test_an_integrator_shared_by_two_problems_uses_each_ones_parameters(demo_problem, tmp_path,
                                                                        monkeypatch) -> None:
    # Other values of m2 and l_c compile to the same integrator; its constants (1 / (m1_0 + m2),
    # omega^2 l_c, ...) must come from the problem being run, not from the one compiled first.
    heavier = replace(demo_problem, params=replace(demo_problem.params, m2=35.0),
                      law=replace(demo_problem.law, l_c=20e3), duration=1200.0)
    _compiled_demo(demo_problem, tmp_path / "first", monkeypatch)
    after_another = run(heavier)
    assert len(HeyokaEngine._memory) == 1  # the demo's integrator served the other problem
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path / "second"))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    fresh = run(heavier)
    np.testing.assert_array_equal(after_another.state, fresh.state)


def test_tension_at_each_sample_follows_its_mode(demo_problem) -> None:
    # The outputs of the runs of one phase are evaluated at once with per-sample modes: clipped
    # samples carry no tension, the others the feedback law
    # P = m_star omega^2 [a (l - l_c) + b l_dot / omega + c l_c], written out here independently.
    trajectory = run(replace(demo_problem, duration=1200.0))
    p, law = demo_problem.params, demo_problem.law
    omega = demo_problem.reference_rate()
    l, l_dot = trajectory.state[:, 4], trajectory.state[:, 5]
    m_t = p.rho * l
    m_star = (2 * p.m1_0 - m_t) * (2 * p.m2 + m_t) / (4 * (p.m1_0 + p.m2)) - m_t / 6
    demand = m_star * omega**2 * (law.a * (l - law.l_c) + law.b * l_dot / omega + law.c * law.l_c)
    clipped = trajectory.tension_mode == "clipped"
    assert clipped.any() and (~clipped).any()  # the demo starts slack and re-tensions
    np.testing.assert_array_equal(trajectory.tension[clipped], 0.0)
    # 1e-12 relative: the same law evaluated in another order of operations
    np.testing.assert_allclose(trajectory.tension[~clipped], demand[~clipped], rtol=1e-12, atol=1e-12 * demand.max())


def _compiled_and_math_derivatives(problem) -> tuple[np.ndarray, np.ndarray]:
    """First Taylor coefficients of the compiled integrator at the start of a run, and the same
    derivatives from the right-hand side evaluated with ``math`` (both in scaled variables)."""
    import importlib

    driver_module = importlib.import_module("tethersim.integrate.run")
    driver = driver_module._Driver(problem, None)
    phase = driver.phases[0]
    system = driver.system(phase)
    y0 = np.asarray(system.initial_vector(driver.orbit_state, driver_module._tether_state(problem), driver.scaling))
    driver.start_attitude_mode(y0)
    pars = driver.parameters(system, phase, 0.0)
    driver.start_tension_mode(system, phase, 0.0, y0, pars)
    pars = driver.parameters(system, phase, 0.0)
    engine = driver.engine(phase)
    compiled = engine._compiled(system, len(pars))
    raw = [*pars, *engine._raw_tail]
    ta = compiled.integrator
    ta.pars[:] = raw + compiled.constants(raw)
    ta.time = 0.0
    ta.state[:] = y0 / engine.scales
    ta.step(write_tc=True)
    expected = engine.time_scale / engine.scales * np.asarray(system.right_hand_side(math, 0.0, list(y0), pars))
    return np.array(ta.tc[:, 1]), expected


@pytest.mark.parametrize("orbit", ["circular", "elliptic"])
def test_compiled_right_hand_side_equals_the_math_right_hand_side(demo_problem, orbit: str) -> None:
    """The compiled system (coefficients kept apart from the series, constants computed in
    Python) gives the derivatives that the same equations give in floats."""
    problem = replace(demo_problem, initial=replace(demo_problem.initial, l=3e3, l_dot=4.0, phi=-0.3, phi_dot=2e-4,
                                                        alpha=0.2, alpha_dot=-1e-3))
    if orbit == "elliptic":
        problem = replace(problem, orbit=EllipticOrbit.from_perigee_apogee(
            EARTH.mu, EARTH.radius + 300e3, EARTH.radius + 360e3, 1.0))
    compiled, expected = _compiled_and_math_derivatives(problem)
    np.testing.assert_allclose(compiled, expected, rtol=1e-12, atol=1e-15 * np.max(np.abs(expected)))


def test_scaled_series_multiply_their_coefficients_apart() -> None:
    import heyoka as hy

    constants = _Constants(hy, n_raw=2)
    x, y = hy.make_vars("x", "y")
    product = constants.scaled(constants.parameter(0), x) * constants.scaled(constants.parameter(1), y) ** 2
    assert str(constants.expression(product)) == "(p2 * (x * y**2.0000000000000000))"


def test_differently_scaled_series_are_summed_in_full() -> None:
    # p0 x + p1 y is never p0 (x + (p1/p0) y): a runtime coefficient may be zero.
    import heyoka as hy

    constants = _Constants(hy, n_raw=2)
    x, y = hy.make_vars("x", "y")
    total = constants.scaled(constants.parameter(0), x) + constants.scaled(constants.parameter(1), y)
    assert str(constants.expression(total)) == "((p0 * x) + (p1 * y))"
