"""The scipy engine's generated Python right-hand side and events against the system's own."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from tethersim.control.attitude import PDAttitudeControl, ThrusterAttitudeControl
from tethersim.control.deployer import Deployer
from tethersim.control.tabulated import TimePolynomialTracking
from tethersim.control.tension import (
    BoundedRetrieval,
    CallableTension,
    ConstantTension,
    ExponentialDeployment,
    LinearFeedback,
    UniformDeployment,
)
from tethersim.integrate import ScipyEngine
from tethersim.integrate.engines import _callable_event
from tethersim.integrate.system import DEMAND_EVENTS
from tethersim.integrate.pysource import python_system
from tethersim.integrate.system import Modes, PhaseSystem, Scaling
from tethersim.model import FORMS, FORMULATIONS
from tethersim.model.parameters import Parameters

from conftest import SPACECRAFT, circular_rate

# The generated code performs the operations of the system's functions in the same order on the
# same operands, so the two agree to the last bit but for round-off of the few operations
# evaluated differently (x**2 on a numpy scalar against a float, x + 0.0 and x * 1.0 of
# parameters left out): a few ulps. 1e-13 relative is ~450 ulps, room for that.
RTOL = 1e-13

LAWS = {
    "constant": ConstantTension(tension=2.0),
    "linear_feedback": LinearFeedback(a=4.0, b=3.0, c=3.1145, l_c=25e3),
    "uniform": UniformDeployment(rate=3.0),
    "exponential": ExponentialDeployment(c=0.2),
    "bounded_retrieval": BoundedRetrieval(c=0.2, k=0.5, g=1.0),
    "tracking": TimePolynomialTracking(start=10.0, duration=300.0, a0=1e3, a1=900.0, a2=-40.0, a3=5.0,
                                       p0=0.5, p1=0.1, p2=-0.02, p3=0.01, k_l=4.0, k_v=3.0),
    "callable": CallableTension(lambda t, y: 0.0),  # its demand is the override below
}
ATTITUDE = {
    "pd": PDAttitudeControl(proportional_gain=50.0, derivative_gain=900.0, maximum_torque=2.0, reference_angle=0.1),
    "thrusters": ThrusterAttitudeControl(torque=1.5, on_angle=0.05, off_angle=0.01, rate_gain=20.0,
                                         reference_angle=-0.05),
}
#: Every kind of phase end, with a value of each.
ENDS = ((("length", "increasing"), 2e4), (("duration", "increasing"), 900.0), (("angle", "any"), 0.3),
        (("length_rate", "decreasing"), 1.0), (("spacecraft_angle", "any"), -0.2), (("time", "increasing"), 1e3))


def _system(formulation: str, form: str, law: str, attitude: str | None, deployer: bool) -> tuple[PhaseSystem, list[float]]:
    """A phase system with every kind of end, and a parameter vector with no zero in it."""
    system = PhaseSystem(formulation, form, type(LAWS[law]), tuple(end for end, _ in ENDS), has_deployer=deployer,
                         attitude_type=type(ATTITUDE[attitude]) if attitude else None)
    pars = system.parameter_vector(
        Parameters(**SPACECRAFT), circular_rate(), circular_rate(), Scaling(), LAWS[law], Modes(), 50.0,
        exit_reference=True, deployer=Deployer(0.2, 0.01, 5.0) if deployer else None,
        attitude=ATTITUDE[attitude] if attitude else None, end_values=[value for _, value in ENDS], phase_start=20.0)
    # Every parameter, the mode weights included, perturbed away from 0 and 1 so that no term
    # of the right-hand side drops out of the comparison.
    rng = np.random.default_rng(7)
    return system, [(v if v != 0.0 else 1.0) * rng.uniform(0.6, 1.4) for v in pars]


def _state(system: PhaseSystem) -> np.ndarray:
    """A state off every equilibrium (SI for the dimensional forms)."""
    tether = [3e3, 4.0, -0.3, 2e-4, 0.2, -1e-3]
    if system.form == "dimensionless":
        tether = [0.4, 0.3, -0.3, 0.2, 0.2, -0.1]
    orbit = [6.71e6, 12.0, 0.4, 1.1e-3] if system.form == "elliptic" else []
    quadratures = [5.0, 0.1, 0.2, 0.3][: system.n_state - system.n_base]
    return np.array(orbit + tether + quadratures)


def _demand(system: PhaseSystem) -> Callable[[float, np.ndarray], float]:
    """A Python-callable law's demand: depends on time and the state (as the driver's does)."""
    o = system.variables.slice("tether").start  # the length, then its rate
    return lambda t, y: float(0.3 + 1e-4 * t + 2e-5 * y[o] - 0.05 * y[o + 1])


def _refuse(*args: object) -> None:
    raise AssertionError("the system's own function was called: the generated one gave no value")


def _build(system: PhaseSystem, pars: list[float], demand: Callable | None) -> tuple:
    """The generated functions alone (the system's own, their fallback, refuse to run)."""
    slow_events = {spec.name: _refuse for spec in system.events()}
    return python_system(system, len(pars), demand is not None).build(pars, demand, _refuse, slow_events)


CASES = [(f, form, law, None, False) for f in FORMULATIONS for form in FORMS for law in LAWS] + \
        [(f, form, law, attitude, True) for f in FORMULATIONS for form in FORMS for law in ("linear_feedback", "callable")
         for attitude in ATTITUDE]


def _ids(case: tuple) -> str:
    formulation, form, law, attitude, deployer = case
    return f"{formulation}-{form}-{law}-{attitude or 'free'}{'-deployer' if deployer else ''}"


@pytest.mark.parametrize("case", CASES, ids=[_ids(c) for c in CASES])
def test_generated_right_hand_side_equals_the_systems(case: tuple) -> None:
    system, pars = _system(*case)
    y, t = _state(system), 40.0
    callable_law = case[2] == "callable"
    demand = _demand(system) if callable_law else None
    rhs, _, _ = _build(system, pars, demand)
    expected = system.right_hand_side(math, t, y, pars, tension_override=demand(t, y) if demand else None)
    np.testing.assert_allclose(rhs(t, y), expected, rtol=RTOL, atol=0.0)


@pytest.mark.parametrize("case", CASES, ids=[_ids(c) for c in CASES])
def test_generated_events_equal_the_systems(case: tuple) -> None:
    system, pars = _system(*case)
    y, t = _state(system), 40.0
    callable_law = case[2] == "callable"
    demand = _demand(system) if callable_law else None
    _, events, _ = _build(system, pars, demand)
    expected = {spec.name: (_callable_event(system, spec.name, demand, pars)(t, y)
                            if callable_law and spec.name in DEMAND_EVENTS else spec.function(math, t, y, pars))
                for spec in system.events()}
    actual = {name: events[name](t, y) for name in expected}
    np.testing.assert_allclose(list(actual.values()), list(expected.values()), rtol=RTOL, atol=0.0)


def test_generated_events_are_the_systems_events() -> None:
    system, pars = _system("coupled", "elliptic", "linear_feedback", "pd", True)
    _, events, _ = _build(system, pars, None)
    assert list(events) == [spec.name for spec in system.events()]


@pytest.mark.parametrize("case", CASES, ids=[_ids(c) for c in CASES])
def test_the_engine_uses_the_generated_functions(case: tuple) -> None:
    system, pars = _system(*case)
    demand = _demand(system) if case[2] == "callable" else None
    rhs, _, _ = ScipyEngine(1e-10, np.ones(system.n_state)).functions(system, pars, demand)
    assert rhs.__code__.co_filename.startswith("<tethersim scipy system")


def test_the_right_hand_side_of_the_demo_law_is_exactly_the_systems() -> None:
    # The unperturbed parameters of a plain run (exit weight 0, tension mode "law"): the
    # system skips the exit flux, the generated code subtracts 0 times it, which is exact.
    system = PhaseSystem("coupled", "circular", LinearFeedback)
    pars = system.parameter_vector(Parameters(**SPACECRAFT), circular_rate(), circular_rate(), Scaling(),
                                   LAWS["linear_feedback"], Modes(), 50.0)
    y = _state(system)
    rhs, _, _ = _build(system, pars, None)
    assert rhs(40.0, y) == system.right_hand_side(math, 40.0, y, pars)


class _BranchingLaw(LinearFeedback):
    """A law whose expression branches on the state: no Python source can be traced for it."""

    name = "branching"

    @staticmethod
    def expression(ns, ctx, values):
        return LinearFeedback.expression(ns, ctx, values) if ctx.l > 1e3 else 0.0 * ctx.l


def test_a_law_that_branches_on_the_state_is_evaluated_as_it_is() -> None:
    system = PhaseSystem("coupled", "circular", _BranchingLaw)
    pars = system.parameter_vector(Parameters(**SPACECRAFT), circular_rate(), circular_rate(), Scaling(),
                                   _BranchingLaw(a=4.0, b=3.0, c=3.1, l_c=25e3), Modes(), 50.0)
    y = _state(system)
    rhs, _, _ = ScipyEngine(1e-10, np.ones(system.n_state)).functions(system, pars)
    assert rhs(40.0, y) == system.right_hand_side(math, 40.0, y, pars)


@pytest.mark.filterwarnings("ignore:divide by zero:RuntimeWarning")
def test_a_constant_math_refuses_leaves_the_right_hand_side_raising_as_the_systems() -> None:
    # m1_0 + m2 = 0: 1 / (m1_0 + m2) is a constant of the generated code; the system's own
    # evaluation raises ZeroDivisionError at every call, and so must the engine's.
    system = PhaseSystem("coupled", "circular", LinearFeedback)
    pars = system.parameter_vector(Parameters(**SPACECRAFT), circular_rate(), circular_rate(), Scaling(),
                                   LAWS["linear_feedback"], Modes(), 50.0)
    pars[1] = -pars[0]
    rhs, _, _ = ScipyEngine(1e-10, np.ones(system.n_state)).functions(system, pars)
    with pytest.raises(ZeroDivisionError):
        rhs(40.0, _state(system))


@pytest.mark.filterwarnings("ignore:divide by zero:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
def test_where_floats_raise_the_right_hand_side_is_the_systems() -> None:
    # At l = 0, I_C = 0 and l_dot / l divide by zero: Python floats raise, the system's own
    # evaluation on numpy scalars gives inf or nan (and the run stops as non_finite).
    system = PhaseSystem("coupled", "circular", BoundedRetrieval)
    pars = system.parameter_vector(Parameters(**SPACECRAFT), circular_rate(), circular_rate(), Scaling(),
                                   LAWS["bounded_retrieval"], Modes(), 50.0)
    y = _state(system)
    y[0] = 0.0
    rhs, _, non_finite = ScipyEngine(1e-10, np.ones(system.n_state)).functions(system, pars)
    np.testing.assert_array_equal(rhs(40.0, y), system.right_hand_side(math, 40.0, y, pars))


@pytest.mark.parametrize("bad, flagged", [(False, False), (True, True)])
def test_a_non_finite_right_hand_side_is_flagged(bad: bool, flagged: bool) -> None:
    system, pars = _system("coupled", "circular", "linear_feedback", None, False)
    y = _state(system)
    if bad:
        y[3] = math.inf  # phi_dot
    rhs, _, non_finite = ScipyEngine(1e-10, np.ones(system.n_state)).functions(system, pars)
    rhs(40.0, y)
    assert non_finite() is flagged


def test_generated_functions_are_cached_by_signature() -> None:
    system, pars = _system("coupled", "circular", "linear_feedback", None, False)
    again = PhaseSystem(system.formulation, system.form, system.law_type, system.ends)
    assert ScipyEngine.python_system(system, len(pars), False) is ScipyEngine.python_system(again, len(pars), False)
