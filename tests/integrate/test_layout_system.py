"""The phase system builds its runtime parameters by name and reads them back by name.

Every block the integrator sees has a layout (the model block of the form, the fixed block,
the deployer, the controller's values and modes, the phase ends, the law); the system's
vector is their concatenation, and a block with one more name (a model being extended)
moves the others without any index to change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pytest

from tethersim.control import ATTITUDE_CONTROLLERS, Deployer, LinearFeedback, PDAttitudeControl, UniformDeployment
from tethersim.integrate.system import FIXED_PARS, Modes, PhaseSystem, Scaling, integrated_variables
from tethersim.model import FORMS, MODEL_PARAMETERS, STATES, Equations, Parameters, equations
from tethersim.model._layouts import ELLIPTIC_MODEL
from tethersim.model.layout import Layout

from conftest import EARTH, SPACECRAFT

PARAMS = Parameters(**SPACECRAFT)
RADIUS = EARTH.radius + 330e3  # m
OMEGA = math.sqrt(EARTH.mu / RADIUS**3)  # rad/s
LAW = LinearFeedback(a=4.0, b=3.0, c=3.11, l_c=8e3)
DEPLOYER = Deployer(floor_tension=0.05, floor_rate_coefficient=2e-3, maximum_braking=1.5)
PD = PDAttitudeControl(proportional_gain=600.0, derivative_gain=6000.0, maximum_torque=5.0, reference_angle=0.01)
ENDS = (("length", "increasing"), ("length_rate", "decreasing"), ("duration", "increasing"))
END_VALUES = (20e3, 0.5, 3000.0)  # m, m/s, s


def _vector(system: PhaseSystem, scaling: Scaling = Scaling(), modes: Modes | None = None) -> list[float]:
    return system.parameter_vector(PARAMS, OMEGA, 1.01 * OMEGA, scaling, LAW, modes or Modes(), 150.0,
                                   exit_reference=True, deployer=DEPLOYER, attitude=PD, end_values=END_VALUES,
                                   phase_start=120.0)


@pytest.fixture
def system() -> PhaseSystem:
    return PhaseSystem("coupled", "circular", LinearFeedback, ENDS, True, PDAttitudeControl)


@pytest.mark.parametrize("name, value", [
    ("model.m2", PARAMS.m2), ("model.Delta", PARAMS.Delta), ("model.omega", OMEGA), ("fixed.omega_ref", 1.01 * OMEGA),
    ("fixed.minimum_length", 150.0), ("fixed.exit_reference", 1.0), ("fixed.phase_start", 120.0),
    ("deployer.floor_rate_coefficient", DEPLOYER.floor_rate_coefficient), ("attitude.maximum_torque", PD.maximum_torque),
    ("attitude_modes.torque_sign", 1.0), ("ends.end_1", 0.5), ("law.l_c", LAW.l_c), ("law.a", LAW.a),
])
def test_each_value_is_placed_where_the_layout_says(system: PhaseSystem, name: str, value: float) -> None:
    assert _vector(system)[system.parameters.index(name)] == value


def test_the_vector_has_one_value_per_name_of_the_layout(system: PhaseSystem) -> None:
    assert len(_vector(system)) == len(system.parameters)


def test_the_blocks_follow_one_another_in_their_order(system: PhaseSystem) -> None:
    blocks = [part for part, _, _ in system.parameters.parts if "." not in part]
    assert blocks == ["model", "fixed", "deployer", "attitude", "attitude_modes", "ends", "law"]


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("controller", [None, *ATTITUDE_CONTROLLERS.values()])
def test_every_runtime_parameter_has_a_unique_name(form: str, controller: Any) -> None:
    names = PhaseSystem("coupled", form, UniformDeployment, ENDS, True, controller).parameters.names
    assert len(set(names)) == len(names)


def test_the_fixed_block_is_its_layout(system: PhaseSystem) -> None:
    assert system.parameters.block("fixed") == FIXED_PARS


def test_the_modes_are_read_by_name(system: PhaseSystem) -> None:
    saturated = Modes(w_linear=0.0, saturated_torque=-5.0, torque_sign=-1.0)
    pars = _vector(system, modes=saturated)
    y = [1e3, 1.0, 0.1, 1e-4, 0.3, 1e-4, 0.0, 0.0, 0.0, 0.0]
    assert system.torque(y, pars) == (-5.0, 5.0)


def test_a_mode_switch_changes_only_the_mode_parameters(system: PhaseSystem) -> None:
    before = _vector(system)
    after = _vector(system, modes=Modes(tension="floor"))
    changed = {system.parameters.names[i] for i, (a, b) in enumerate(zip(before, after)) if a != b}
    assert changed == {"fixed.w_demand", "fixed.w_floor"}


# -- the dimensionless form: each value scaled by the unit of its layout -----------------------

M = PARAMS.total_mass
DIMENSIONLESS = Scaling(time=1.0 / OMEGA, length=RADIUS, tension=M * OMEGA**2 * RADIUS, work=M * OMEGA**2 * RADIUS**2)


@pytest.mark.parametrize("name, expected", [
    # from_si: the value times the scales of the unit's denominator, over those of its numerator.
    ("fixed.omega_ref", 1.01 * OMEGA * DIMENSIONLESS.time),
    ("fixed.minimum_length", 150.0 / RADIUS),
    ("fixed.phase_start", 120.0 / DIMENSIONLESS.time),
    ("deployer.floor_tension", DEPLOYER.floor_tension / DIMENSIONLESS.tension),
    ("deployer.floor_rate_coefficient",  # N s2 m-2
     DEPLOYER.floor_rate_coefficient * (RADIUS * RADIUS) / (DIMENSIONLESS.tension * DIMENSIONLESS.time * DIMENSIONLESS.time)),
    ("attitude.proportional_gain", PD.proportional_gain / DIMENSIONLESS.work),  # N m rad-1
    ("attitude.derivative_gain", PD.derivative_gain / (DIMENSIONLESS.work * DIMENSIONLESS.time)),  # N m s rad-1
    ("ends.end_1", 0.5 * DIMENSIONLESS.time / RADIUS),  # m s-1
    ("law.l_c", LAW.l_c / RADIUS),
    ("model.rho_bar", PARAMS.rho * RADIUS / M),
])
def test_dimensionless_values_are_scaled_by_the_unit_of_their_field(name: str, expected: float) -> None:
    system = PhaseSystem("coupled", "dimensionless", LinearFeedback, ENDS, True, PDAttitudeControl)
    assert _vector(system, DIMENSIONLESS)[system.parameters.index(name)] == expected


@pytest.mark.parametrize("unit, expected", [
    # The scales the engines used before units were parsed: the same floating-point operations.
    ("m", RADIUS), ("s", 1.0 / OMEGA), ("N", M * OMEGA**2 * RADIUS), ("m s-1", RADIUS / (1.0 / OMEGA)),
    ("N m", M * OMEGA**2 * RADIUS**2), ("N m rad-1", M * OMEGA**2 * RADIUS**2),
    ("N m s", M * OMEGA**2 * RADIUS**2 * (1.0 / OMEGA)), ("N m s rad-1", M * OMEGA**2 * RADIUS**2 * (1.0 / OMEGA)),
    ("N s2 m-2", M * OMEGA**2 * RADIUS * (1.0 / OMEGA) * (1.0 / OMEGA) / (RADIUS * RADIUS)),
])
def test_the_scale_of_a_unit_is_that_of_its_dimension(unit: str, expected: float) -> None:
    assert DIMENSIONLESS.factor(unit) == expected


def test_a_kilogram_is_a_force_times_a_time_squared_over_a_length() -> None:
    # 1 kg = 1 N s2 m-1: in the dimensionless form, the total mass m is one unit of mass
    # (to round-off: F T^2 / L = (m omega^2 L)(1/omega)^2 / L, a few roundings of 1e-16).
    assert DIMENSIONLESS.factor("kg") == pytest.approx(M, rel=1e-15)


@pytest.mark.parametrize("form", ["circular", "dimensionless"])
def test_the_initial_vector_comes_back_as_the_si_state(form: str) -> None:
    # Round trip through the integration units: at most two roundings each way, 1e-15 relative.
    scaling = DIMENSIONLESS if form == "dimensionless" else Scaling()
    system = PhaseSystem("coupled", form, LinearFeedback, (), False, PDAttitudeControl)
    tether = (2e3, 3.0, -0.2, 1e-4, 0.1, -2e-4)
    y0 = system.initial_vector((RADIUS, 0.0, 0.0, OMEGA), tether, scaling)
    _, full, *_ = system.to_si(np.array([0.0]), np.array(y0), RADIUS, OMEGA, scaling)
    np.testing.assert_allclose(full[0, 4:], tether, rtol=1e-15, atol=0.0)


def test_the_integrated_variables_of_the_dimensionless_form_stand_for_the_circular_ones() -> None:
    circular = integrated_variables("circular", True)
    assert integrated_variables("dimensionless", True).quantities == circular.quantities


# -- a model block with one more parameter -----------------------------------------------------

@dataclass(frozen=True)
class _J2Parameters(Parameters):
    """The parameters with the central body's J2 [1] and equatorial radius R_e [m]."""

    J2: float = 0.0
    R_e: float = 0.0


#: The elliptic model block with J2 and R_e before mu: every name after rho moves.
J2_MODEL = Layout(("m1_0", "m2", "rho", "J2", "R_e", "Ix", "Iy", "Iz", "Delta", "mu"),
                  ("kg", "kg", "kg m-1", "1", "m", "kg m2", "kg m2", "kg m2", "m", "m3 s-2"))
J2_PARAMS = _J2Parameters(**SPACECRAFT, J2=1.08263e-3, R_e=EARTH.radius)


def _j2_equations() -> Equations:
    """The coupled elliptic equations with the planar J2 acceleration added to r_ddot,
    ``-3 mu J2 R_e^2 / (2 r^4)``, the parameters read by name from the extended block."""
    plain = equations("coupled", "elliptic")

    def accelerations(state: Any, params: Any, tension: Any, ns: Any) -> tuple[Any, ...]:
        p = J2_MODEL.values(params)
        r = state[STATES["elliptic"].index("r")]
        acc = list(plain.accelerations(state, [p[name] for name in ELLIPTIC_MODEL.names], tension, ns))
        acc[plain.outputs.index("r_ddot")] += -1.5 * p["mu"] * p["J2"] * p["R_e"] ** 2 / r**4
        return tuple(acc)

    def tension_for_length_acceleration(state: Any, params: Any, l_ddot: Any, ns: Any) -> Any:
        p = J2_MODEL.values(params)
        return plain.tension_for_length_acceleration(state, [p[name] for name in ELLIPTIC_MODEL.names], l_ddot, ns)

    return Equations("coupled", "elliptic", accelerations, tension_for_length_acceleration, parameters=J2_MODEL)


@pytest.fixture
def j2_system() -> PhaseSystem:
    return PhaseSystem("coupled", "elliptic", LinearFeedback, ENDS, True, PDAttitudeControl, model=J2_MODEL,
                       equations=_j2_equations())


def _j2_vector(system: PhaseSystem, params: Parameters) -> list[float]:
    return system.parameter_vector(params, OMEGA, OMEGA, Scaling(), LAW, Modes(), 150.0, deployer=DEPLOYER,
                                   attitude=PD, end_values=END_VALUES)


STATE = [RADIUS, 1.0, 0.3, OMEGA, 2e3, 3.0, -0.2, 1e-4, 0.1, -2e-4, 0.0, 0.0, 0.0, 0.0]


def test_an_extra_model_parameter_is_placed_where_its_layout_says(j2_system: PhaseSystem) -> None:
    pars = _j2_vector(j2_system, J2_PARAMS)
    assert pars[j2_system.parameters.index("model.J2")] == J2_PARAMS.J2


def test_the_parameters_after_an_extra_one_move_with_it(j2_system: PhaseSystem) -> None:
    plain = PhaseSystem("coupled", "elliptic", LinearFeedback, ENDS, True, PDAttitudeControl)
    moved = j2_system.parameters.index("model.mu") - plain.parameters.index("model.mu")
    assert moved == 2


def test_the_right_hand_side_reads_the_extra_parameter_by_name(j2_system: PhaseSystem) -> None:
    plain = PhaseSystem("coupled", "elliptic", LinearFeedback, ENDS, True, PDAttitudeControl)
    with_j2 = j2_system.right_hand_side(math, 0.0, STATE, _j2_vector(j2_system, J2_PARAMS))
    without = plain.right_hand_side(math, 0.0, STATE, _j2_vector(plain, PARAMS))
    i = j2_system.variables.index("r_dot")  # its derivative is r_ddot
    expected = -1.5 * PARAMS.mu * J2_PARAMS.J2 * EARTH.radius**2 / RADIUS**4
    # The same r_ddot plus the J2 term (1.3e-2 m/s^2): the two sums with r_ddot ~ 8.9 m/s^2 and the
    # torque's part round to a few ulp of 8.9 (2e-15 m/s^2 each), 1e-12 of the term at most.
    assert with_j2[i] - without[i] == pytest.approx(expected, rel=1e-12)


def test_the_right_hand_side_reads_every_other_parameter_by_name(j2_system: PhaseSystem) -> None:
    # With J2 = 0 the extended system is the plain one, though every parameter after rho moved.
    plain = PhaseSystem("coupled", "elliptic", LinearFeedback, ENDS, True, PDAttitudeControl)
    no_j2 = replace(J2_PARAMS, J2=0.0)
    assert j2_system.right_hand_side(math, 0.0, STATE, _j2_vector(j2_system, no_j2)) == \
        plain.right_hand_side(math, 0.0, STATE, _j2_vector(plain, PARAMS))


def test_the_events_read_the_extended_block_by_name(j2_system: PhaseSystem) -> None:
    plain = PhaseSystem("coupled", "elliptic", LinearFeedback, ENDS, True, PDAttitudeControl)
    pars_j2, pars = _j2_vector(j2_system, J2_PARAMS), _j2_vector(plain, PARAMS)
    values = [spec.function(math, 0.0, STATE, pars_j2) for spec in j2_system.events()]
    assert values == [spec.function(math, 0.0, STATE, pars) for spec in plain.events()]


def test_a_model_block_without_a_parameter_value_is_refused_by_name() -> None:
    system = PhaseSystem("coupled", "elliptic", LinearFeedback, model=J2_MODEL, equations=_j2_equations())
    with pytest.raises(LookupError, match="'J2'"):
        system.parameter_vector(PARAMS, OMEGA, OMEGA, Scaling(), LAW, Modes(), 150.0)


@pytest.mark.parametrize("form", FORMS)
def test_the_default_model_block_is_the_generated_one(form: str) -> None:
    assert PhaseSystem("coupled", form, LinearFeedback).parameters.block("model") == MODEL_PARAMETERS[form]
