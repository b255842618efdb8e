"""Physical parameters: immutable, no defaults, impossible values rejected with a reason."""

from __future__ import annotations

import dataclasses
import math

import pytest

from tethersim.model import CENTRAL_BODIES, ParameterError, Parameters

VALID = dict(m1_0=6000.0, m2=20.0, rho=2e-4, Ix=3000.0, Iy=12000.0, Iz=12000.0, Delta=1.0, mu=3.986004418e14)


def test_parameters_are_immutable() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(Parameters(**VALID), "m2", 1.0)  # an assignment to a field, which the type checker refuses


@pytest.mark.parametrize("missing", sorted(VALID))
def test_every_parameter_is_required(missing: str) -> None:
    values = {k: v for k, v in VALID.items() if k != missing}
    with pytest.raises(TypeError, match=missing):
        Parameters(**values)


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("m1_0", 0.0, "m1_0 = 0.0 kg: the spacecraft mass must be positive"),
        ("m2", -1.0, "m2 = -1.0 kg: the end-body mass must be positive"),
        ("rho", -1e-4, "rho = -0.0001 kg/m: the tether density cannot be negative"),
        ("Iz", 0.0, "Iz = 0.0 kg m^2: Iz must be positive"),
        ("Delta", -0.1, "Delta = -0.1 m: the exit-point arm cannot be negative"),
        ("mu", math.nan, "mu = nan: must be finite"),
        ("m2", math.inf, "m2 = inf: must be finite"),
        ("Ix", "3000", "Ix = '3000': expected a real number"),
        ("Iy", True, "Iy = True: expected a real number"),
    ],
)
def test_impossible_values_are_rejected_with_the_reason(field: str, value: object, message: str) -> None:
    with pytest.raises(ParameterError) as error:
        Parameters(**{**VALID, field: value})
    assert str(error.value) == message


def test_inertias_must_satisfy_the_triangle_inequality() -> None:
    with pytest.raises(ParameterError, match="triangle inequality"):
        Parameters(**{**VALID, "Ix": 1000.0, "Iy": 12000.0, "Iz": 10000.0})


@pytest.mark.parametrize("field", ["rho", "Delta"])
def test_massless_tether_and_zero_arm_are_legal(field: str) -> None:
    assert getattr(Parameters(**{**VALID, field: 0.0}), field) == 0.0


def test_max_length_is_where_the_spacecraft_mass_runs_out() -> None:
    assert Parameters(**VALID).max_length() == pytest.approx(6000.0 / 2e-4, rel=1e-15)


def test_tuple_order_is_that_of_the_generated_code() -> None:
    assert Parameters(**VALID).as_tuple() == tuple(VALID[name] for name in Parameters.names)


def test_catalogue_earth_uses_the_wgs84_radius() -> None:
    assert CENTRAL_BODIES["earth"].radius == 6378137.0

