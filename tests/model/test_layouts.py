"""The generated layouts: names, order and units of the state and model parameters of each form.

The symbolic side (``lagrangian.py``, ``derive.py``) is the one source of the names; these
tests check that the generated layouts say what it says, that the generated equations unpack
their vectors in the layouts' order, and that a model with one more parameter yields a
layout with that parameter at a named position.
"""

from __future__ import annotations

import dataclasses
import inspect
import re

import pytest
import sympy as sp

from tethersim.model import _generated as gen
from tethersim.model import ACCELERATIONS, FORMS, FORMULATIONS, MODEL_PARAMETERS, STATES, Parameters, equations
from tethersim.model._layouts import CIRCULAR_STATE, ELLIPTIC_MODEL, ELLIPTIC_STATE
from tethersim.model.dimensions import UnitSpellingError
from tethersim.model.layout import Layout, LayoutError
from tethersim.symbolic import codegen, derive
from tethersim.symbolic import lagrangian as lag

GENERATED = [(kind, form, table[form]) for kind, table in
             (("state", STATES), ("accelerations", ACCELERATIONS), ("model", MODEL_PARAMETERS)) for form in FORMS]


@pytest.mark.parametrize("kind, form, layout", GENERATED, ids=[f"{k}-{f}" for k, f, _ in GENERATED])
def test_every_generated_layout_has_unique_names(kind: str, form: str, layout: Layout) -> None:
    assert len(set(layout.names)) == len(layout.names)


@pytest.mark.parametrize("kind, form, layout", GENERATED, ids=[f"{k}-{f}" for k, f, _ in GENERATED])
def test_every_generated_layout_has_one_unit_per_name(kind: str, form: str, layout: Layout) -> None:
    assert len(layout.units) == len(layout.names)


def test_the_layouts_module_is_up_to_date() -> None:
    assert codegen.LAYOUTS_TARGET.read_text() == codegen.layouts_text()


@pytest.mark.parametrize("form, names", [("elliptic", derive.STATE), ("circular", derive.CIRCULAR_STATE),
                                         ("dimensionless", derive.DIMENSIONLESS_STATE)])
def test_state_layouts_are_the_state_of_the_derivation(form: str, names: tuple[str, ...]) -> None:
    assert STATES[form].names == names


@pytest.mark.parametrize("form, names", [("elliptic", derive.ACCELERATIONS), ("circular", derive.CIRCULAR_ACCELERATIONS),
                                         ("dimensionless", derive.DIMENSIONLESS_ACCELERATIONS)])
def test_acceleration_layouts_are_those_of_the_derivation(form: str, names: tuple[str, ...]) -> None:
    assert ACCELERATIONS[form].names == names


@pytest.mark.parametrize("form", FORMS)
def test_every_state_name_is_a_symbol_of_the_derivation(form: str) -> None:
    symbols = derive.state_symbols()
    assert all(isinstance(symbols.get(name), sp.Symbol) for name in STATES[form].names)


def test_the_elliptic_state_is_each_coordinate_then_its_rate_in_the_order_of_the_lagrangian() -> None:
    expected = tuple(name for q in lag.COORDINATES for name in (q, f"{q}_dot"))
    assert ELLIPTIC_STATE.names == expected


def test_the_tether_part_of_the_elliptic_state_is_the_circular_state() -> None:
    assert ELLIPTIC_STATE.part("tether").names == CIRCULAR_STATE.names


def test_the_orbit_part_of_the_elliptic_state_holds_the_orbit_coordinates_and_rates() -> None:
    assert ELLIPTIC_STATE.part("orbit").names == tuple(n for q in lag.ORBIT_COORDINATES for n in (q, f"{q}_dot"))


def test_each_dimensionless_state_component_stands_for_the_circular_one_in_its_place() -> None:
    assert STATES["dimensionless"].quantities == CIRCULAR_STATE.names


def test_state_units_are_the_coordinate_units_and_their_rates() -> None:
    expected = tuple(u for q, unit in lag.COORDINATE_UNITS.items() for u in (unit, f"{unit} s-1"))
    assert ELLIPTIC_STATE.units == expected


def test_the_elliptic_model_block_is_the_parameter_table_of_the_lagrangian() -> None:
    assert (ELLIPTIC_MODEL.names, ELLIPTIC_MODEL.units) == (tuple(lag.PARAMETER_UNITS), tuple(lag.PARAMETER_UNITS.values()))


def test_the_circular_model_block_has_omega_in_the_place_of_mu() -> None:
    expected = tuple("omega" if name == "mu" else name for name in ELLIPTIC_MODEL.names)
    assert MODEL_PARAMETERS["circular"].names == expected


def test_the_dimensionless_model_block_is_the_groups_of_the_derivation() -> None:
    assert MODEL_PARAMETERS["dimensionless"].names == derive.DIMENSIONLESS_PARAMETERS


def test_each_dimensionless_group_stands_for_the_parameter_it_scales() -> None:
    # rho = m rho_bar / L and so on (derive.dimensionless_substitution); kappa scales no single one.
    assert MODEL_PARAMETERS["dimensionless"].quantities == ("m2", "rho", "Iz", "kappa", "Delta")


def test_the_fields_of_parameters_are_the_elliptic_model_block_in_order() -> None:
    assert tuple(f.name for f in dataclasses.fields(Parameters)) == ELLIPTIC_MODEL.names


def test_formulations_and_forms_are_those_of_the_derivation() -> None:
    assert (FORMULATIONS, FORMS) == (derive.FORMULATIONS, derive.FORMS)


def test_the_result_state_metadata_follows_the_state_layout() -> None:
    from tethersim.io.dataset import STATE_METADATA

    assert tuple((name, unit) for name, (unit, _) in STATE_METADATA.items()) == tuple(
        zip(ELLIPTIC_STATE.names, ELLIPTIC_STATE.units))


# -- the generated equations unpack their vectors in the layouts' order -----------------------

def _unpacked(function, vector: str) -> tuple[str, ...]:
    """The names a generated function unpacks from its argument ``vector`` (``a, b = vector``)."""
    match = re.search(rf"^\s+([\w, ]+) = {vector}$", inspect.getsource(function), re.MULTILINE)
    assert match is not None, function.__name__
    return tuple(name.strip() for name in match.group(1).split(","))


GENERATED_FUNCTIONS = [(f, form) for f in FORMULATIONS for form in FORMS]


@pytest.mark.parametrize("formulation, form", GENERATED_FUNCTIONS)
def test_the_torque_accelerations_unpack_the_state_in_layout_order(formulation: str, form: str) -> None:
    function = getattr(gen, f"{formulation}_{form}_torque_accelerations")
    assert _unpacked(function, "state") == STATES[form].names


@pytest.mark.parametrize("formulation, form", GENERATED_FUNCTIONS)
def test_the_torque_accelerations_unpack_the_model_block_in_layout_order(formulation: str, form: str) -> None:
    function = getattr(gen, f"{formulation}_{form}_torque_accelerations")
    assert _unpacked(function, "params") == MODEL_PARAMETERS[form].names


@pytest.mark.parametrize("formulation, form", [(f, form) for f, form in GENERATED_FUNCTIONS
                                               if (f, form) != ("paper", "elliptic")])
def test_the_generated_accelerations_unpack_the_model_block_in_layout_order(formulation: str, form: str) -> None:
    assert _unpacked(equations(formulation, form).accelerations, "params") == MODEL_PARAMETERS[form].names


def test_the_typed_paper_equations_unpack_the_elliptic_layouts_in_order() -> None:
    from tethersim.model import paper

    unpacked = (_unpacked(paper.accelerations, "state"), _unpacked(paper.accelerations, "params"))
    assert tuple(tuple(n.lstrip("_") for n in names) for names in unpacked) == (ELLIPTIC_STATE.names, ELLIPTIC_MODEL.names)


@pytest.mark.parametrize("formulation, form", GENERATED_FUNCTIONS)
def test_the_equations_carry_the_layouts_of_their_form(formulation: str, form: str) -> None:
    eq = equations(formulation, form)
    assert (eq.state, eq.parameters, eq.outputs) == (STATES[form], MODEL_PARAMETERS[form], ACCELERATIONS[form])


@pytest.mark.parametrize("form", FORMS)
def test_the_symbols_of_the_derived_accelerations_are_in_the_layouts_of_their_form(form: str) -> None:
    # Besides the tension (P, or p = P / (m omega^2 L)) and the mass functions (their own arguments).
    acc = derive.accelerations("coupled", form)
    symbols = {str(x) for expression in acc.values() for x in expression.free_symbols}
    inputs = {"p"} if form == "dimensionless" else {"P"}
    mass = set(derive.DIMENSIONLESS_MASS_FUNCTIONS if form == "dimensionless" else derive.MASS_FUNCTIONS)
    assert symbols - inputs - mass <= set(STATES[form].names) | set(MODEL_PARAMETERS[form].names)


# -- a model with one more parameter ----------------------------------------------------------

def _with_j2(parameters: dict[str, str]) -> lag.Lagrangian:
    """The physical model with the planar J2 term of the central body's potential,
    ``-mu m J2 R_e^2 / (2 r^3)`` on the equator, and the given parameter table."""
    J2, R_e = sp.symbols("J2 R_e", positive=True)
    model = lag.physical_lagrangian()
    r = lag.q_funcs["r"]
    extra = -lag.mu * (lag.m1_0 + lag.m2) * J2 * R_e**2 / (2 * r**3)
    return lag.Lagrangian(model.kinetic, model.potential + extra, model.forces, parameters)


def _j2_table() -> dict[str, str]:
    """The parameter table with J2 [1] and R_e [m] before mu, so that mu is not the last."""
    table = {name: unit for name, unit in lag.PARAMETER_UNITS.items() if name != "mu"}
    return table | {"J2": "1", "R_e": "m", "mu": lag.PARAMETER_UNITS["mu"]}


def test_a_model_with_j2_has_j2_at_its_named_place_in_the_elliptic_block() -> None:
    layouts = codegen.layouts(_with_j2(_j2_table()))
    assert layouts["model"]["elliptic"].index("J2") == list(_j2_table()).index("J2")


def test_a_model_with_j2_keeps_the_unit_of_j2() -> None:
    layouts = codegen.layouts(_with_j2(_j2_table()))
    assert layouts["model"]["elliptic"].unit("R_e") == "m"


def test_a_model_with_j2_has_omega_where_mu_is_in_the_circular_block() -> None:
    layouts = codegen.layouts(_with_j2(_j2_table()))
    assert layouts["model"]["circular"].index("omega") == layouts["model"]["elliptic"].index("mu")


def test_a_model_with_j2_keeps_the_state_layouts() -> None:
    layouts = codegen.layouts(_with_j2(_j2_table()))
    assert layouts["state"] == dict(STATES)


def test_a_parameter_of_the_lagrangian_missing_from_its_table_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"symbols without a parameter \['J2', 'R_e'\]"):
        codegen.layouts(_with_j2(dict(lag.PARAMETER_UNITS)))


def test_a_parameter_of_the_table_that_appears_nowhere_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"parameters that appear nowhere \['J2'\]"):
        codegen.layouts(lag.Lagrangian(*dataclasses.astuple(lag.physical_lagrangian())[:3],
                                       dict(lag.PARAMETER_UNITS) | {"J2": "1"}))


# -- the Layout class ------------------------------------------------------------------------

def test_a_layout_refuses_a_repeated_name() -> None:
    with pytest.raises(LayoutError, match="'l' appears more than once"):
        Layout(("l", "l"), ("m", "m"))


def test_a_layout_refuses_a_unit_not_spelled_in_udunits() -> None:
    with pytest.raises(UnitSpellingError, match="'l_dot'"):
        Layout(("l_dot",), ("m/s",))


def test_a_layout_vector_is_ordered_by_name() -> None:
    assert ELLIPTIC_MODEL.vector(dict(zip(reversed(ELLIPTIC_MODEL.names), range(8)))) == list(range(8))[::-1]


def test_a_layout_vector_names_what_is_missing() -> None:
    with pytest.raises(LayoutError, match=r"missing \['mu'\]"):
        ELLIPTIC_MODEL.vector({name: 1.0 for name in ELLIPTIC_MODEL.names if name != "mu"})


def test_concatenated_blocks_qualify_their_names_and_keep_their_parts() -> None:
    joined = Layout.concatenate({"model": ELLIPTIC_MODEL, "state": ELLIPTIC_STATE})
    assert joined.slice("state.tether") == slice(len(ELLIPTIC_MODEL) + 4, len(ELLIPTIC_MODEL) + 10)


def test_a_block_of_concatenated_layouts_is_its_own_layout_again() -> None:
    joined = Layout.concatenate({"model": ELLIPTIC_MODEL, "state": STATES["dimensionless"]})
    assert joined.block("state") == STATES["dimensionless"]


def test_a_quantity_is_found_in_the_dimensionless_state_under_its_own_name() -> None:
    assert STATES["dimensionless"].quantity_index("l_dot") == STATES["dimensionless"].index("lam_prime")
