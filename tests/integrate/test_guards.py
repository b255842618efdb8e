"""Every run ends with a status, in bounded time: the physical guards (a body at the surface,
the tether no longer short against the orbit radius), the step budget, the wall-clock limit and
a non-finite law, on both engines; the guards change nothing in a run that reaches none."""

from __future__ import annotations

import importlib
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tethersim.control.tension import CallableTension, ConstantTension, LinearFeedback, UniformDeployment
from tethersim.integrate import RunStatus, run
from tethersim.integrate.engines import HeyokaEngine
from tethersim.integrate.problem import (
    DEFAULT_MAX_LENGTH_RATIO,
    CircularOrbit,
    EllipticOrbit,
    EventSettings,
    InitialTetherState,
    Problem,
    ProblemError,
    SolverSettings,
)
from tethersim.model import positions_orbital
from tethersim.model.parameters import Parameters
from tethersim.report.summaries import MODEL_RANGE_LENGTH_OVER_RADIUS

from conftest import EARTH, SPACECRAFT, circular_rate

ENGINES = [("heyoka", 1e-15), ("scipy", 3e-14)]
LOW = 10e3  # m: an orbit altitude below the 25 km the demo's law deploys to
LOW_ORBIT = CircularOrbit(EARTH.radius + LOW)
PERIOD_LOW = 2 * math.pi / circular_rate(LOW)
SURFACE = EventSettings(surface_radius=EARTH.radius, on_slack="clip")
DEMO_LAW = LinearFeedback(a=4.0, b=3.0, c=3.1145, l_c=25e3)  # the demo's feedback to 25 km
DEMO = Path(__file__).resolve().parents[2] / "examples" / "demo.toml"


@pytest.fixture(params=ENGINES, ids=[e for e, _ in ENGINES])
def engine(request) -> tuple[str, float]:
    return request.param


def _distances(trajectory, params: dict, row: int = -1) -> tuple[float, float]:
    """Distances [m] of the spacecraft and of the end body from the planet's centre at a sample."""
    state = trajectory.state[row]
    x_s, y_s, x_e, y_e = positions_orbital(state, Parameters(**params), ns=math)
    r = state[0]
    return math.hypot(r + x_s, y_s), math.hypot(r + x_e, y_e)


@pytest.fixture(scope="module")
def low_orbit_runs() -> dict:
    """The demo's deployment at 10 km altitude, on each engine (the end body meets the ground)."""
    runs = {}
    for name, tol in ENGINES:
        problem = Problem(params=Parameters(**SPACECRAFT), orbit=LOW_ORBIT,
                          initial=InitialTetherState(l=100.0, l_dot=3.0, phi=0.0, phi_dot=0.0, alpha=0.0, alpha_dot=0.0),
                          law=DEMO_LAW, duration=PERIOD_LOW, output_step=10.0, events=SURFACE,
                          solver=SolverSettings(engine=name, tolerance=tol))
        runs[name] = run(problem)
    return runs


@pytest.mark.parametrize("name", [e for e, _ in ENGINES])
def test_an_end_body_meeting_the_ground_ends_the_run_below_surface(low_orbit_runs, name: str) -> None:
    assert low_orbit_runs[name].status is RunStatus.BELOW_SURFACE


@pytest.mark.parametrize("name", [e for e, _ in ENGINES])
def test_the_run_stops_where_the_end_body_is_at_the_surface(low_orbit_runs, name: str) -> None:
    # The event function is 2**-20 (d^2 - R^2) / L^2; its root is found to a few eps of time
    # (~1e-12 s at 3000 s, moving the end body by ~1e-11 m at its ~3 m/s), and the function
    # itself rounds by a few eps of L^2 / (2 R) ~ 3e6 m: 1e-9 m. 1e-6 m is 1000x that.
    _, end = _distances(low_orbit_runs[name], SPACECRAFT)
    assert abs(end - EARTH.radius) < 1e-6


@pytest.mark.parametrize("name", [e for e, _ in ENGINES])
def test_the_surface_event_names_the_end_body(low_orbit_runs, name: str) -> None:
    last = low_orbit_runs[name].events[-1]
    assert (last.kind, last.detail.split(" reached")[0]) == ("below_surface", "the end body")


def test_the_engines_meet_the_ground_at_the_same_time(low_orbit_runs) -> None:
    # The engines agree on the demo's states to ~1e-12 relative (tests/integrate/test_engines.py);
    # the event time inherits it: 1e-10 relative (3e-7 s) is 100x that.
    heyoka, scipy = (low_orbit_runs[name].time[-1] for name in ("heyoka", "scipy"))
    assert heyoka == pytest.approx(scipy, rel=1e-10)


def test_a_spacecraft_meeting_the_ground_ends_the_run_below_surface(make_problem, engine) -> None:
    """A light spacecraft under a heavy end body, the tether upside down (phi = pi): the
    spacecraft hangs below the centre of mass and meets the ground first."""
    name, tol = engine
    params = dict(m1_0=20.0, m2=6000.0)
    problem = make_problem(UniformDeployment(rate=3.0), duration=PERIOD_LOW, output_step=10.0, l=100.0, l_dot=3.0,
                           phi=math.pi, params=params, orbit=LOW_ORBIT,
                           events=EventSettings(surface_radius=EARTH.radius), engine=name, tolerance=tol)
    trajectory = run(problem)
    assert (trajectory.status, trajectory.events[-1].detail.split(" reached")[0]) == \
        (RunStatus.BELOW_SURFACE, "the spacecraft")


def test_the_spacecraft_stops_at_the_surface(make_problem, engine) -> None:
    name, tol = engine
    params = dict(m1_0=20.0, m2=6000.0)
    problem = make_problem(UniformDeployment(rate=3.0), duration=PERIOD_LOW, output_step=10.0, l=100.0, l_dot=3.0,
                           phi=math.pi, params=params, orbit=LOW_ORBIT,
                           events=EventSettings(surface_radius=EARTH.radius), engine=name, tolerance=tol)
    spacecraft, _ = _distances(run(problem), {**SPACECRAFT, **params})
    assert abs(spacecraft - EARTH.radius) < 1e-6  # as for the end body above


RATIO = 1e-3  # [1]: l/r reached at 6.7 km, about 2200 s into a 3 m/s deployment


def test_a_tether_reaching_max_length_ratio_ends_the_run_length_ratio(make_problem, engine) -> None:
    name, tol = engine
    problem = make_problem(UniformDeployment(rate=3.0), duration=4000.0, output_step=10.0, l=100.0, l_dot=3.0,
                           events=EventSettings(max_length_ratio=RATIO), engine=name, tolerance=tol)
    assert run(problem).status is RunStatus.LENGTH_RATIO


def test_the_run_stops_at_max_length_ratio(make_problem, engine) -> None:
    # The root is found to a few eps of time (~1e-12 s at 2200 s): the length moves by 3 m/s
    # times that, 5e-16 of l; the programme's length is integrated to ~1e-14 relative.
    # rtol = 1e-12 is 100x the larger.
    name, tol = engine
    problem = make_problem(UniformDeployment(rate=3.0), duration=4000.0, output_step=10.0, l=100.0, l_dot=3.0,
                           events=EventSettings(max_length_ratio=RATIO), engine=name, tolerance=tol)
    trajectory = run(problem)
    assert trajectory.state[-1, 4] / trajectory.state[-1, 0] == pytest.approx(RATIO, rel=1e-12)


def test_a_scenarios_length_ratio_is_where_the_summary_says_the_model_stops() -> None:
    from tethersim.io.scenario import Scenario

    ratio = Scenario.from_toml(DEMO).to_problem().events.max_length_ratio
    assert ratio == DEFAULT_MAX_LENGTH_RATIO == MODEL_RANGE_LENGTH_OVER_RADIUS


def test_a_problem_built_in_python_has_no_length_ratio_guard_unless_given() -> None:
    """The equations may be studied beyond their physics (tests/physics deploy to l >> r)."""
    assert EventSettings().max_length_ratio is None


@pytest.mark.parametrize("events, l, phi, match", [
    (EventSettings(max_length_ratio=0.1), 0.2 * (EARTH.radius + 330e3), 0.0, "initial length = .* of the orbit radius"),
    (EventSettings(surface_radius=EARTH.radius), 20e3, 0.0, "initial length = .* puts the end body"),
    (EventSettings(surface_radius=EARTH.radius), 20e3, math.pi, "initial length = .* puts the spacecraft"),
], ids=["beyond the ratio", "end body underground", "spacecraft underground"])
def test_a_start_outside_the_model_is_refused(make_problem, events, l: float, phi: float, match: str) -> None:
    params = dict(m1_0=20.0, m2=6000.0, rho=0.0) if phi else dict(rho=0.0)
    with pytest.raises(ProblemError, match=match):
        make_problem(ConstantTension(tension=1.0), duration=600.0, output_step=10.0, l=l, phi=phi, params=params,
                     orbit=LOW_ORBIT if events.surface_radius else None, events=events)


@pytest.mark.parametrize("speed, match", [(1.5, "orbit eccentricity = .*: the orbit is not bound"),
                                          (0.9, "orbit perigee radius = .*: at or below the surface")],
                         ids=["escaping", "perigee underground"])
def test_an_orbit_that_is_not_bound_or_meets_the_ground_is_refused(make_problem, speed: float, match: str) -> None:
    """Started at 330 km at 1.5 (0.9) times the circular speed: above escape speed (sqrt 2), or
    at the apogee of an orbit whose perigee, 1 / (2 / 0.81 - 1) of the radius, is underground."""
    r = EARTH.radius + 330e3  # m
    rate = speed * circular_rate()
    orbit = EllipticOrbit(r=r, r_dot=0.0, theta=0.0, theta_dot=rate, semi_major_axis=r)
    with pytest.raises(ProblemError, match=match):
        make_problem(ConstantTension(tension=1.0), duration=600.0, output_step=10.0, l=100.0, orbit=orbit,
                     events=EventSettings(surface_radius=EARTH.radius))


def test_an_apogee_whose_eccentricity_rounds_to_one_is_refused() -> None:
    with pytest.raises(ProblemError, match="eccentricity .* rounds to 1"):
        EllipticOrbit.from_perigee_apogee(EARTH.mu, EARTH.radius + 330e3, 1e23, 0.0)


@pytest.mark.parametrize("max_length_ratio", [0.0, -0.1, 1.5, math.nan])
def test_a_length_ratio_outside_0_to_1_is_refused(max_length_ratio: float) -> None:
    with pytest.raises(ProblemError, match="max_length_ratio"):
        EventSettings(max_length_ratio=max_length_ratio)


# --- the guards change nothing in a run that reaches none ----------------------------------


def test_the_guards_leave_every_step_of_the_demo_as_it_was(monkeypatch, tmp_path) -> None:
    """The demo (heyoka) with and without the guards' events compiled: the same steps, the
    same samples, bit for bit (heyoka counts events in its step-size control, so this is what
    the guards' scaling and form must ensure)."""
    run_module = importlib.import_module("tethersim.integrate.run")
    from tethersim.integrate import system as system_module
    from tethersim.io.scenario import Scenario

    problem = Scenario.from_toml(DEMO).to_problem()
    guarded = run(problem)
    events = system_module.PhaseSystem.events
    monkeypatch.setattr(system_module.PhaseSystem, "events",
                        lambda self: [spec for spec in events(self) if spec.name not in system_module.GUARDS])
    monkeypatch.setattr(run_module, "_SYSTEMS", {})
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    monkeypatch.setattr(HeyokaEngine, "_keys", {})
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path))  # not the guarded integrators of the cache
    plain = run(problem)
    assert (guarded.n_steps, guarded.time.tobytes(), guarded.state.tobytes()) == \
        (plain.n_steps, plain.time.tobytes(), plain.state.tobytes())


# --- bounded time: the step budget, the wall clock, a non-finite law ---------------------------

#: A tension no tether survives: the length collapses within milliseconds towards l = 0, where
#: the steps shrink without end; only a budget ends such a run.
CRUSHING = ConstantTension(tension=1e9)


@pytest.mark.parametrize("max_steps", [3_000])
def test_the_step_budget_ends_a_run_on_either_engine(make_problem, engine, max_steps: int) -> None:
    name, tol = engine
    problem = make_problem(CRUSHING, duration=600.0, output_step=10.0, l=100.0, l_dot=3.0, engine=name, tolerance=tol)
    trajectory = run(replace(problem, solver=replace(problem.solver, max_steps=max_steps)))
    assert trajectory.status is RunStatus.STEP_LIMIT


def test_the_step_budget_is_spent_before_the_run_ends(make_problem, engine) -> None:
    """heyoka stops at the budget exactly; scipy, which counts right-hand-side evaluations,
    after the step that spent it (a DOP853 step: 12 evaluations, 11 more per rejected try;
    its first step size costs 2)."""
    name, tol = engine
    problem = make_problem(CRUSHING, duration=600.0, output_step=10.0, l=100.0, l_dot=3.0, engine=name, tolerance=tol)
    trajectory = run(replace(problem, solver=replace(problem.solver, max_steps=3_000)))
    assert 3_000 <= trajectory.n_steps < 3_000 + (12 if name == "scipy" else 1) * 100


@pytest.mark.parametrize("name, tol, law", [("heyoka", 1e-15, "built-in"), ("scipy", 3e-14, "built-in"),
                                           ("scipy", 3e-14, "python")])
def test_the_wall_clock_limit_ends_a_run_on_either_engine(make_problem, name: str, tol: float, law: str) -> None:
    tension = CRUSHING if law == "built-in" else CallableTension(lambda t, state: 1e9)
    problem = make_problem(tension, duration=600.0, output_step=10.0, l=100.0, l_dot=3.0, engine=name, tolerance=tol)
    limited = replace(problem.solver, max_steps=0, wall_time_limit=0.5)  # s; no step budget
    assert run(replace(problem, solver=limited)).status is RunStatus.WALL_TIME_LIMIT


@pytest.mark.parametrize("on_slack", ["stop", "clip"])
def test_a_law_returning_nan_from_the_start_ends_the_run_before_any_step(make_problem, on_slack: str) -> None:
    """A NaN demand is neither traction nor slack: the run ends where the law starts."""
    problem = make_problem(CallableTension(lambda t, state: math.nan), duration=600.0, output_step=10.0, l=100.0,
                           engine="scipy", tolerance=3e-14, events=EventSettings(on_slack=on_slack))
    trajectory = run(problem)
    assert (trajectory.status, trajectory.n_steps) == (RunStatus.NON_FINITE, 0)


def test_a_law_turning_nan_at_the_first_trial_point_ends_the_run_at_once(make_problem) -> None:
    """From NaN derivatives DOP853's first step size is NaN and it never returns: the run ends
    as non_finite after the two evaluations that choose that step."""
    problem = make_problem(CallableTension(lambda t, state: 1.0 if t == 0.0 else math.nan), duration=600.0,
                           output_step=10.0, l=100.0, engine="scipy", tolerance=3e-14)
    trajectory = run(problem)
    assert (trajectory.status, trajectory.n_steps) == (RunStatus.NON_FINITE, 2)


def test_a_law_turning_nan_ends_the_run_at_the_last_finite_step(make_problem) -> None:
    problem = make_problem(CallableTension(lambda t, state: 1.0 if t < 300.0 else math.nan), duration=600.0,
                           output_step=10.0, l=1e3, engine="scipy", tolerance=3e-14)
    trajectory = run(problem)
    assert (trajectory.status, bool(np.all(np.isfinite(trajectory.state)))) == (RunStatus.NON_FINITE, True)
