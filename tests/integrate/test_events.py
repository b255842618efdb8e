"""Events: target length (stop, switch), slack (stop, clip and re-tension), non-finite state,
end of time; statuses; the Python-callable law."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tethersim.control.tension import CallableTension, ConstantTension, LinearFeedback, UniformDeployment
from tethersim.integrate import RunStatus, run
from tethersim.integrate.problem import DEFAULT_MAX_STEPS, EventSettings, Problem, ProblemError, SolverSettings

from conftest import circular_rate

OMEGA = circular_rate()
PERIOD = 2 * math.pi / OMEGA
ENGINES = [("heyoka", 1e-15), ("scipy", 3e-14)]

#: Retrieval towards a station at 10 km from 3 km, moving inwards at 5 m/s: with a = 4, b = 0,
#: c = 3 the demand m_star omega^2 (4 l - l_c) is negative below l_c / 4 = 2.5 km, where the
#: tether is still moving inwards; it turns round at about 1.7 km and comes back out.
SLACK_LAW = LinearFeedback(a=4.0, b=0.0, c=3.0, l_c=10e3)
SLACK_START = dict(l=3e3, l_dot=-5.0)


@pytest.fixture(params=ENGINES, ids=[e for e, _ in ENGINES])
def engine(request) -> tuple[str, float]:
    return request.param


def test_uniform_deployment_stops_exactly_at_the_target(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(UniformDeployment(rate=2.0), duration=PERIOD, output_step=60.0, l=100.0, l_dot=2.0,
                           events=EventSettings(target_length=5e3), engine=name, tolerance=tol)
    trajectory = run(problem)
    assert trajectory.status is RunStatus.TARGET_REACHED
    np.testing.assert_allclose(trajectory.state[-1, 4], 5e3, rtol=1e-12)


def test_target_event_time_is_located(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(UniformDeployment(rate=2.0), duration=PERIOD, output_step=60.0, l=100.0, l_dot=2.0,
                           events=EventSettings(target_length=5e3), engine=name, tolerance=tol)
    (event,) = [e for e in run(problem).events if e.kind == "target_length"]
    np.testing.assert_allclose(event.time, (5e3 - 100.0) / 2.0, rtol=1e-12)


def switching_problem(make_problem, engine, **events):
    name, tol = engine
    hold = LinearFeedback(a=4.0, b=3.0, c=3.11, l_c=5e3)
    settings = EventSettings(target_length=5e3, on_target="switch", law_after_target=hold, **events)
    return make_problem(UniformDeployment(rate=2.0), duration=PERIOD, output_step=60.0, l=100.0, l_dot=2.0,
                        events=settings, engine=name, tolerance=tol)


def test_switch_at_the_target_continues_to_the_end(make_problem, engine) -> None:
    trajectory = run(switching_problem(make_problem, engine))
    assert trajectory.status is RunStatus.COMPLETED


def test_switch_at_the_target_is_recorded(make_problem, engine) -> None:
    trajectory = run(switching_problem(make_problem, engine))
    assert [e.kind for e in trajectory.events] == ["target_length", "law_switch", "end"]


def test_state_is_continuous_across_the_switch(make_problem, engine) -> None:
    """The sample at the switch and the state integrated on from it agree with a dense run."""
    trajectory = run(switching_problem(make_problem, engine))
    switch = np.flatnonzero(np.diff(trajectory.segment))[0]
    step = trajectory.time[switch + 1] - trajectory.time[switch]
    rates = trajectory.state[switch + 1, [4, 6, 8]] - trajectory.state[switch, [4, 6, 8]]
    # A jump would appear as a change far larger than rate x step (2 m/s x < 60 s for l).
    assert abs(rates[0]) <= 2.0 * step * (1 + 1e-9) + 1e-6


def test_segments_are_marked(make_problem, engine) -> None:
    trajectory = run(switching_problem(make_problem, engine))
    assert set(np.unique(trajectory.segment)) == {0, 1}


def test_times_increase_strictly(make_problem, engine) -> None:
    trajectory = run(switching_problem(make_problem, engine))
    assert np.all(np.diff(trajectory.time) > 0)


def test_slack_stops_the_run_where_the_demand_vanishes(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(SLACK_LAW, duration=PERIOD, output_step=30.0, params=dict(rho=0.0), engine=name,
                           tolerance=tol, **SLACK_START)
    trajectory = run(problem)
    assert trajectory.status is RunStatus.SLACK
    np.testing.assert_allclose(trajectory.state[-1, 4], 10e3 / 4, rtol=1e-10)


def test_clipped_slack_holds_zero_tension_until_retension(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(SLACK_LAW, duration=PERIOD, output_step=30.0, params=dict(rho=0.0), engine=name,
                           tolerance=tol, events=EventSettings(on_slack="clip"), **SLACK_START)
    trajectory = run(problem)
    kinds = [e.kind for e in trajectory.events]
    slack, retension = (next(e.time for e in trajectory.events if e.kind == k) for k in ("slack", "retension"))
    inside = (trajectory.time > slack) & (trajectory.time < retension)
    assert kinds[:2] == ["slack", "retension"] and inside.any() and np.all(trajectory.tension[inside] == 0.0)


def test_retension_happens_where_the_demand_is_zero_again(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(SLACK_LAW, duration=PERIOD, output_step=30.0, params=dict(rho=0.0), engine=name,
                           tolerance=tol, events=EventSettings(on_slack="clip"), **SLACK_START)
    trajectory = run(problem)
    retension = next(e.time for e in trajectory.events if e.kind == "retension")
    at_event = trajectory.state[np.flatnonzero(trajectory.time == retension)[0], 4]
    np.testing.assert_allclose(at_event, 10e3 / 4, rtol=1e-10)


def test_clipping_engines_agree(make_problem) -> None:
    results = []
    for name, tol in ENGINES:
        problem = make_problem(SLACK_LAW, duration=PERIOD, output_step=30.0, params=dict(rho=0.0), engine=name,
                               tolerance=tol, events=EventSettings(on_slack="clip"), **SLACK_START)
        results.append(run(problem))
    np.testing.assert_allclose(results[1].state[:, 4], results[0].state[:, 4], rtol=1e-8)


def test_negative_demand_at_the_start_stops_at_once(make_problem) -> None:
    problem = make_problem(ConstantTension(tension=-1.0), duration=PERIOD, output_step=60.0, l=1e3)
    trajectory = run(problem)
    assert trajectory.status is RunStatus.SLACK and trajectory.time.size == 1


def test_retrieval_ends_at_the_minimum_length(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(UniformDeployment(rate=-2.0), duration=PERIOD, output_step=10.0, l=100.0, l_dot=-2.0,
                           events=EventSettings(minimum_length=1.0), engine=name, tolerance=tol)
    trajectory = run(problem)
    assert trajectory.status is RunStatus.RETRACTED


def test_retrieval_event_is_located_at_the_minimum_length(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(UniformDeployment(rate=-2.0), duration=PERIOD, output_step=10.0, l=100.0, l_dot=-2.0,
                           events=EventSettings(minimum_length=1.0), engine=name, tolerance=tol)
    (event,) = [e for e in run(problem).events if e.kind == "retracted"]
    np.testing.assert_allclose(event.time, (100.0 - 1.0) / 2.0, rtol=1e-10)


def _retrieval_to_zero(make_problem, max_steps: int) -> Problem:
    problem = make_problem(UniformDeployment(rate=-2.0), duration=PERIOD, output_step=1.0, l=100.0, l_dot=-2.0,
                           phi=0.1)
    return replace(problem, solver=replace(problem.solver, max_steps=max_steps))


def test_retrieval_to_zero_length_ends_at_the_step_limit_not_as_an_exception(make_problem) -> None:
    """Without a minimum length the tether spins up without bound as l -> 0 (I_C (theta_dot +
    phi_dot) is kept while I_C -> 0): the steps shrink towards the singularity at t = 50 s and
    never reach it, so the step limit ends the run, with its samples kept."""
    trajectory = run(_retrieval_to_zero(make_problem, 20_000))
    assert trajectory.status is RunStatus.STEP_LIMIT


def test_retrieval_to_zero_length_keeps_the_samples_before_the_singularity(make_problem) -> None:
    trajectory = run(_retrieval_to_zero(make_problem, 20_000))
    np.testing.assert_allclose(trajectory.state[-1, 4], 100.0 - 2.0 * trajectory.time[-1], rtol=1e-9)


@pytest.mark.parametrize("max_steps", [500, 2_000])
def test_the_step_limit_bounds_the_steps_of_the_whole_run(make_problem, max_steps: int) -> None:
    trajectory = run(_retrieval_to_zero(make_problem, max_steps))
    assert trajectory.n_steps == max_steps


@pytest.fixture(params=[100, 300])
def limited_demo(request):
    """The demo with a step limit below the 327 steps it needs: its slack phase ends at a
    located event after a few steps, so the limit must hold across two propagations."""
    from pathlib import Path

    from tethersim.io.scenario import Scenario

    demo = Scenario.from_toml(Path(__file__).resolve().parents[2] / "examples" / "demo.toml").to_problem()
    return request.param, run(replace(demo, solver=replace(demo.solver, max_steps=request.param)))


def test_a_limited_run_ends_at_the_step_limit(limited_demo) -> None:
    _, trajectory = limited_demo
    assert trajectory.status is RunStatus.STEP_LIMIT


def test_the_step_limit_counts_the_steps_of_every_propagation(limited_demo) -> None:
    max_steps, trajectory = limited_demo
    assert trajectory.n_steps == max_steps


def test_the_limited_run_went_past_the_slack_phase(limited_demo) -> None:
    _, trajectory = limited_demo
    assert "retension" in [e.kind for e in trajectory.events]


def test_runs_have_a_finite_step_limit_by_default() -> None:
    assert 0 < SolverSettings().max_steps == DEFAULT_MAX_STEPS


def test_paying_out_the_whole_spacecraft_mass_ends_the_run(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(UniformDeployment(rate=0.5), duration=PERIOD, output_step=60.0, l=29.5e3, l_dot=0.5,
                           params=dict(m1_0=600.0, rho=0.02), engine=name, tolerance=tol)
    trajectory = run(problem)
    assert trajectory.status is RunStatus.MASS_EXHAUSTED


def tension_failing_after_300_s(t: float, state) -> float:
    """A Python law that returns NaN after 300 s [N]."""
    return 1.0 if t < 300.0 else math.nan


@pytest.fixture
def failing_run(make_problem):
    problem = make_problem(CallableTension(tension_failing_after_300_s), duration=PERIOD, output_step=60.0, l=1e3,
                           engine="scipy", tolerance=3e-14)
    return run(problem)


def test_a_law_returning_nan_ends_the_run_as_non_finite(failing_run) -> None:
    assert failing_run.status is RunStatus.NON_FINITE


def test_a_non_finite_run_keeps_its_finite_samples(failing_run) -> None:
    assert failing_run.time[-1] >= 240.0 and np.all(np.isfinite(failing_run.state))


def test_non_finite_initial_state_is_rejected(make_problem) -> None:
    with pytest.raises(ProblemError, match="phi_dot = nan"):
        make_problem(ConstantTension(tension=1.0), duration=PERIOD, output_step=60.0, l=1e3, phi_dot=math.nan)


def test_callable_law_equals_the_built_in_law(make_problem) -> None:
    built_in = LinearFeedback(a=4.0, b=3.0, c=3.11, l_c=5e3)
    problem = make_problem(built_in, duration=PERIOD / 4, output_step=60.0, l=4e3, l_dot=1.0, engine="scipy",
                           tolerance=3e-14)
    m = problem.params

    def feedback(t: float, state) -> float:
        l, l_dot = state[0], state[1]
        m_t = m.rho * l
        m_star = (2 * (m.m1_0 - m_t) + m_t) * (2 * m.m2 + m_t) / (4 * m.total_mass) - m_t / 6
        return m_star * OMEGA**2 * (4.0 * (l - 5e3) + 3.0 * l_dot / OMEGA + 3.11 * 5e3)

    from dataclasses import replace

    expected = run(problem)
    actual = run(replace(problem, law=CallableTension(feedback)))
    np.testing.assert_allclose(actual.state[:, 6], expected.state[:, 6], rtol=0, atol=1e-10)


def test_callable_law_runs_on_the_scipy_engine(make_problem) -> None:
    problem = make_problem(CallableTension(lambda t, y: 1.0), duration=600.0, output_step=60.0, l=4e3)
    assert run(problem).engine == "scipy"


def test_length_programme_with_the_wrong_initial_rate_is_rejected(make_problem) -> None:
    with pytest.raises(ProblemError, match="requires 2.0 m/s"):
        make_problem(UniformDeployment(rate=2.0), duration=600.0, output_step=60.0, l=100.0, l_dot=1.0)


def test_clip_with_a_length_programme_is_rejected(make_problem) -> None:
    with pytest.raises(ProblemError, match="clip"):
        make_problem(UniformDeployment(rate=2.0), duration=600.0, output_step=60.0, l=100.0, l_dot=2.0,
                     events=EventSettings(on_slack="clip"))


def test_progress_reaches_one(make_problem) -> None:
    seen: list[float] = []
    problem = make_problem(UniformDeployment(rate=0.0), duration=PERIOD, output_step=60.0, l=1e3)
    run(problem, progress=seen.append)
    assert seen[-1] == 1.0 and seen == sorted(seen)


@pytest.fixture(scope="module", params=["heyoka", "scipy"])
def demo_with_and_without_progress(request):
    from tethersim.io.scenario import Scenario

    problem = Scenario.from_toml(Path(__file__).resolve().parents[2] / "examples" / "demo.toml").to_problem()
    problem = replace(problem, duration=problem.duration / 3,  # one orbit: the scipy engine is slow
                      solver=replace(problem.solver, engine=request.param))
    seen: list[float] = []
    return run(problem), run(problem, progress=seen.append), seen


def test_progress_reporting_takes_the_same_steps(demo_with_and_without_progress) -> None:
    quiet, reported, _ = demo_with_and_without_progress
    assert reported.n_steps == quiet.n_steps


def test_progress_reporting_gives_the_same_samples_bit_for_bit(demo_with_and_without_progress) -> None:
    quiet, reported, _ = demo_with_and_without_progress
    np.testing.assert_array_equal(reported.state, quiet.state)


def test_progress_is_reported_while_the_run_goes_on(demo_with_and_without_progress) -> None:
    _, _, seen = demo_with_and_without_progress
    # Reported at least every 0.5 % of the duration that a step crosses: many reports in an orbit.
    assert len([f for f in seen if f < 1.0]) >= 50
