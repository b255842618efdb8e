"""Every registered tension law and attitude controller, run on both engines, with the energy balance.

The laws are taken from the registry itself, :mod:`tethersim.control.registry`: ``LAWS`` (every
registered tension law and length programme, the tabulated laws and their pieces among them)
and ``ATTITUDE_CONTROLLERS``, plus no controller. A new law or controller is covered here with
no edit of this file, once it has its registry entry (``@register_law``, ``@register_controller``)
and its example values: a classmethod ``example`` on its class, in its own file (see
``TensionLaw.example`` and ``AttitudeControl.example``). A registered class without one fails
here, saying what to add.

For every law and every controller (and none), the law's example runs on a circular orbit in
the ``coupled`` formulation, on both engines, and the tests check that:

- the example runs its whole duration and ends as intended, on the engine asked for;
- the engines locate the same events and agree on the state and on the tension to the error
  their tolerances allow (derived at :func:`accumulated_error`);
- the energy (the Jacobi integral, generated ``energy``) changes by the work of the tension
  (the integrated generated ``tension_power``) plus the work of the control torque, to the
  same allowance; and that both works are far above it, so that the balance cannot hold by
  leaving one out.
"""

from __future__ import annotations

import dataclasses
from functools import cache
from typing import Any

import numpy as np
import pytest

from physics.test_integrals import derived, work_energy_residual
from tethersim.control.base import AttitudeControl, TensionLaw
from tethersim.control.registry import ATTITUDE_CONTROLLERS, LAWS
from tethersim.integrate import CircularOrbit, InitialTetherState, Problem, SolverSettings, Trajectory, run
from tethersim.integrate.engines import RTOL_FLOOR
from tethersim.model._generated import mass_functions
from tethersim.model.layout import quantity
from tethersim.model.parameters import Parameters
from tethersim.simulation import _with_engine, ENGINES

from conftest import ALTITUDE, EARTH, SPACECRAFT

PARAMS = Parameters(**SPACECRAFT)
ORBIT = CircularOrbit(EARTH.radius + ALTITUDE)
OMEGA = ORBIT.rate(PARAMS.mu)  # rad/s
#: Reduced mass I_C / l^2 with a short (1 m) tether [kg], the mass scale the laws' examples get.
M_STAR = mass_functions(1.0, PARAMS.m1_0, PARAMS.m2, PARAMS.rho)[2] / 1.0**2
#: The body starts 0.1 rad off the tether, so that the tension moment and the controllers act.
ALPHA0 = 0.1  # rad
OUTPUT_STEP = 60.0  # s
#: heyoka's Taylor tolerance; scipy raises it to its floor, RTOL_FLOOR (see SolverSettings).
TOLERANCE = 1e-15  # [1]
EXAMPLE_KEYS = {"law", "l", "l_dot", "phi", "phi_dot", "duration"}


#: Every registered law by name, as the tests are collected.
LAW_TYPES: dict[str, type[TensionLaw]] = dict(LAWS)
CONTROLLER_TYPES: dict[str, type[AttitudeControl] | None] = {"none": None, **ATTITUDE_CONTROLLERS}


def _missing_example(cls: type, signature: str, base: str, returns: str) -> str:
    return (f"{cls.__module__}.{cls.__qualname__} has no example values of its own: add to the class, in its "
            f"own file, a classmethod {signature} that returns {returns} (see {base}.example and the other "
            "registered classes)")


def law_example(law_type: type[TensionLaw]) -> dict[str, Any]:
    """The law's example (:meth:`TensionLaw.example`), or a test failure saying what to add."""
    missing = _missing_example(law_type, "example(cls, *, omega, m_star)", "TensionLaw",
                               "dict(law=an instance of the class, l=, l_dot=, phi=, phi_dot=, duration=)")
    if not hasattr(law_type, "example"):
        pytest.fail(missing)
    try:
        example = law_type.example(omega=OMEGA, m_star=M_STAR)
    except NotImplementedError:  # TensionLaw's
        pytest.fail(missing)
    except TypeError as exc:  # an inherited example that cannot build this class
        if "example" in vars(law_type):
            raise
        pytest.fail(f"{missing}; the inherited one fails: {exc}")
    if not isinstance(example, dict) or set(example) != EXAMPLE_KEYS:
        pytest.fail(f"{law_type.__qualname__}.example returned {example!r}; expected a dict with the keys "
                    f"{sorted(EXAMPLE_KEYS)}")
    if type(example["law"]) is not law_type:
        pytest.fail(f"{missing}; it gives the example of {type(example['law']).__qualname__}")
    return example


def controller_example(controller_type: type[AttitudeControl] | None) -> AttitudeControl | None:
    """The controller's example (:meth:`AttitudeControl.example`), or a test failure saying what to add."""
    if controller_type is None:
        return None
    missing = _missing_example(controller_type, "example(cls, *, omega, inertia)", "AttitudeControl",
                               "an instance of the class")
    if not hasattr(controller_type, "example"):
        pytest.fail(missing)
    try:
        controller = controller_type.example(omega=OMEGA, inertia=PARAMS.Iz)
    except NotImplementedError:  # AttitudeControl's
        pytest.fail(missing)
    except TypeError as exc:  # an inherited example that cannot build this class
        if "example" in vars(controller_type):
            raise
        pytest.fail(f"{missing}; the inherited one fails: {exc}")
    if type(controller) is not controller_type:
        pytest.fail(f"{missing}; it gives the example of {type(controller).__qualname__}")
    return controller


@cache
def example_run(law_name: str, controller_name: str, engine: str) -> tuple[Problem, Trajectory]:
    """The law's example with the controller, on the engine (a problem built by the scenario's
    engine switch, ``tethersim.simulation._with_engine``), and its run."""
    example = law_example(LAW_TYPES[law_name])
    problem = Problem(
        params=PARAMS,
        orbit=ORBIT,
        initial=InitialTetherState(l=example["l"], l_dot=example["l_dot"], phi=example["phi"],
                                   phi_dot=example["phi_dot"], alpha=ALPHA0, alpha_dot=0.0),
        law=example["law"],
        duration=example["duration"],
        output_step=OUTPUT_STEP,
        formulation="coupled",
        solver=SolverSettings(engine="heyoka", tolerance=TOLERANCE),
        attitude=controller_example(CONTROLLER_TYPES[controller_name]),
    )
    problem, _ = _with_engine(problem, engine)
    return problem, run(problem)


def accumulated_error(problem: Problem, trajectory: Trajectory) -> float:
    """Bound of the relative error that a run's integration leaves in a quantity [1].

    Each engine holds the local error of a step to its tolerance times the scale of each
    variable: heyoka to ``tol max(1, |z|)`` of the scaled variables ``z = y / scale`` (the
    scales are the largest length of the problem, that length times omega for rates, 1 rad
    and omega for the angles and their rates), scipy to ``rtol |y| + rtol scale``, that is at
    most twice ``rtol`` of the larger of ``|y|`` and the scale. A step cannot be more
    accurate than the round-off of its arithmetic, so the tolerance counts as at least one
    machine epsilon (scipy's at least its floor of 100). Local errors add at most linearly
    over the steps: ``n`` steps leave at most ``2 n tol`` of the scale. For heyoka ``n`` is
    its step count; for scipy the run counts right-hand-side evaluations (12 per DOP853
    step), more than its steps, so the bound is on the safe side there. A smooth function of
    the state (the tension of a law, the energy and the work) inherits the bound relative to
    the size of its terms; the runs here last under an orbit, so the swing dynamics do not
    amplify errors by more than a factor of order one.
    """
    floor = RTOL_FLOOR if problem.solver.engine == "scipy" else np.finfo(float).eps
    return 2 * trajectory.n_steps * max(problem.solver.tolerance, floor)


def state_scales(trajectory: Trajectory) -> np.ndarray:
    """Scale of ``l, l_dot, phi, phi_dot, alpha, alpha_dot`` in a run: the largest length and that
    length times omega, at least the engines' scales (``accumulated_error``), 1 rad and omega."""
    length = float(np.abs(trajectory.state[:, 4]).max())  # m
    rate = max(float(np.abs(trajectory.state[:, 5]).max()), length * OMEGA)  # m/s
    return np.array([length, rate, 1.0, OMEGA, 1.0, OMEGA])


CASES = [pytest.param(law, controller, id=f"{law}-{controller}")
         for law in LAW_TYPES for controller in CONTROLLER_TYPES]


def both(law: str, controller: str) -> tuple[tuple[Problem, Trajectory], tuple[Problem, Trajectory]]:
    return example_run(law, controller, "heyoka"), example_run(law, controller, "scipy")


# ---- the registries and the examples -------------------------------------------------------------

def test_the_registries_hold_the_built_in_laws() -> None:
    # What this module iterates over: a law missing here would be untested.
    assert set(LAW_TYPES) >= {"constant", "linear_feedback", "uniform", "exponential", "bounded_retrieval",
                              "tabulated_tension", "tabulated_length", "nominal_programme"}


@pytest.mark.parametrize("law", LAW_TYPES)
def test_each_registered_law_has_an_example_of_its_own_class(law: str) -> None:
    assert type(law_example(LAW_TYPES[law])["law"]) is LAW_TYPES[law]


@pytest.mark.parametrize("controller", ATTITUDE_CONTROLLERS)
def test_each_registered_controller_has_an_example_of_its_own_class(controller: str) -> None:
    assert type(controller_example(ATTITUDE_CONTROLLERS[controller])) is ATTITUDE_CONTROLLERS[controller]


def test_a_law_without_an_example_fails_saying_what_to_add() -> None:
    class Unexampled(TensionLaw):
        name = "unexampled"

    with pytest.raises(pytest.fail.Exception, match=r"add to the class, in its own file, a classmethod "
                                                    r"example\(cls, \*, omega, m_star\)"):
        law_example(Unexampled)


def test_a_law_whose_inherited_example_cannot_build_it_fails_saying_what_to_add() -> None:
    registered: Any = LAW_TYPES["constant"]  # a class from the registry: no static type to derive from

    @dataclasses.dataclass(frozen=True)
    class Variant(registered):
        extra: float = quantity("1")
        name = "variant"

    with pytest.raises(pytest.fail.Exception, match=r"Variant has no example values of its own.*the inherited one "
                                                    r"fails"):
        law_example(Variant)


def test_a_law_whose_example_builds_another_class_fails_saying_what_to_add() -> None:
    class Other(TensionLaw):
        name = "other"

        @classmethod
        def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
            return LAW_TYPES["constant"].example(omega=omega, m_star=m_star)

    with pytest.raises(pytest.fail.Exception, match="Other has no example values of its own.*gives the example of "
                                                    "ConstantTension"):
        law_example(Other)


def test_a_controller_without_an_example_fails_saying_what_to_add() -> None:
    class Unexampled(AttitudeControl):
        name = "unexampled"

    with pytest.raises(pytest.fail.Exception, match=r"a classmethod example\(cls, \*, omega, inertia\)"):
        controller_example(Unexampled)


# ---- runs on both engines ---------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("law, controller", CASES)
def test_the_example_runs_on_the_engine_asked_for(law: str, controller: str, engine: str) -> None:
    # The engine switch moves a law the compiled engine cannot run to scipy: the comparison
    # below would then compare scipy with itself.
    _, trajectory = example_run(law, controller, engine)
    assert trajectory.engine == engine


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("law, controller", CASES)
def test_the_example_runs_its_whole_duration(law: str, controller: str, engine: str) -> None:
    problem, trajectory = example_run(law, controller, engine)
    # A run stopped early (slack tether, non-finite state) ends before its end time.
    assert trajectory.time[-1] == pytest.approx(problem.duration, rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("law, controller", CASES)
def test_the_example_ends_as_intended(law: str, controller: str, engine: str) -> None:
    # Not slack, non-finite, failed or at the step limit.
    _, trajectory = example_run(law, controller, engine)
    assert trajectory.status.ok, trajectory.status


@pytest.mark.slow
@pytest.mark.parametrize("law, controller", CASES)
def test_the_engines_locate_the_same_events(law: str, controller: str) -> None:
    (_, heyoka), (_, scipy) = both(law, controller)
    assert [e.kind for e in scipy.events] == [e.kind for e in heyoka.events]


@pytest.mark.slow
@pytest.mark.parametrize("law, controller", CASES)
def test_the_engines_sample_the_same_times(law: str, controller: str) -> None:
    (hp, heyoka), (sp, scipy) = both(law, controller)
    # The grid is common; an event's instant is located on each engine's dense output, whose
    # error relative to the motion's time scale 1/omega is that of the state.
    tolerance = (accumulated_error(hp, heyoka) + accumulated_error(sp, scipy)) / OMEGA  # s
    np.testing.assert_allclose(scipy.time, heyoka.time, rtol=0, atol=tolerance)


@pytest.mark.slow
@pytest.mark.parametrize("law, controller", CASES)
def test_the_engines_agree_on_the_state(law: str, controller: str) -> None:
    (hp, heyoka), (sp, scipy) = both(law, controller)
    # Each engine is within its accumulated error of the exact solution, relative to each
    # variable's scale. That bound also covers the offset of an event sample located at
    # instants dt apart on the two engines (|y_dot| dt, dt from the same bound).
    error = accumulated_error(hp, heyoka) + accumulated_error(sp, scipy)
    scales = np.maximum(state_scales(heyoka), state_scales(scipy))
    np.testing.assert_allclose(scipy.state[:, 4:] / scales, heyoka.state[:, 4:] / scales, rtol=0, atol=error)


@pytest.mark.slow
@pytest.mark.parametrize("law, controller", CASES)
def test_the_engines_agree_on_the_tension(law: str, controller: str) -> None:
    (hp, heyoka), (sp, scipy) = both(law, controller)
    # The tension is a smooth function of the state (and, for a length programme, of its
    # acceleration) whose relative sensitivity to the scaled state is of order one for these
    # laws (their gains are of order one in units of m_star omega^2): the state's bound,
    # relative to the largest tension.
    error = accumulated_error(hp, heyoka) + accumulated_error(sp, scipy)
    scale = max(np.abs(heyoka.tension).max(), np.abs(scipy.tension).max())  # N
    np.testing.assert_allclose(scipy.tension, heyoka.tension, rtol=0, atol=error * scale)


# ---- the energy balance --------------------------------------------------------------------------------

def energy_terms(problem: Problem, trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The energy (the Jacobi integral on this circular orbit), the tension's work and the
    control torque's work at each sample [J]."""
    return derived(trajectory, problem)["energy"], trajectory.tension_work, trajectory.control_work


def balance_tolerance(problem: Problem, trajectory: Trajectory) -> float:
    """Allowed ``max |E - E0 - W - V|`` [J]: the accumulated error relative to the size of the
    terms (each of ``E``, ``W`` and ``V`` is a smooth function of the integrated variables).
    The round-off of evaluating ``E`` (a few epsilons of its largest term) is far smaller."""
    energy, tension_work, control_work = energy_terms(problem, trajectory)
    size = np.abs(energy).max() + np.abs(tension_work).max() + np.abs(control_work).max()
    return accumulated_error(problem, trajectory) * size


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("law, controller", CASES)
def test_the_energy_changes_by_the_work_of_the_tension_and_of_the_control_torque(law: str, controller: str,
                                                                                 engine: str) -> None:
    problem, trajectory = example_run(law, controller, engine)
    work = trajectory.tension_work + trajectory.control_work
    # test_integrals' residual max |E - E0 - W| / max |W|, with W the work of both generalised forces.
    residual = work_energy_residual(dataclasses.replace(trajectory, tension_work=work), problem)
    assert residual * np.abs(work).max() < balance_tolerance(problem, trajectory)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("law, controller", CASES)
def test_the_tension_does_work_far_above_the_balance_tolerance(law: str, controller: str, engine: str) -> None:
    # The balance above would hold without the tension's work if that work were below its tolerance.
    problem, trajectory = example_run(law, controller, engine)
    assert np.abs(trajectory.tension_work).max() > 100 * balance_tolerance(problem, trajectory)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("law, controller", [case for case in CASES if case.values[1] != "none"])
def test_the_control_torque_does_work_far_above_the_balance_tolerance(law: str, controller: str,
                                                                      engine: str) -> None:
    # Likewise for the control torque's work, which is small beside the tension's here.
    problem, trajectory = example_run(law, controller, engine)
    assert np.abs(trajectory.control_work).max() > 100 * balance_tolerance(problem, trajectory)


@pytest.mark.slow
@pytest.mark.parametrize("law, controller", [case for case in CASES if case.values[1] == "none"])
def test_without_a_controller_there_is_no_control_work(law: str, controller: str) -> None:
    _, trajectory = example_run(law, controller, "heyoka")
    assert not np.any(trajectory.control_work)
