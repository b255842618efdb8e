"""Units of the laws', controllers' and deployer's fields: declared once, in UDUNITS, checked
when the class is defined, and usable by the integrator's scaling and the scenario's reader."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import pytest

from tethersim.control import ATTITUDE_CONTROLLERS, LAWS, AttitudeControl, Deployer, TensionLaw
from tethersim.control.tabulated import PiecewiseLaw
from tethersim.integrate.system import Scaling
from tethersim.model.dimensions import UnitSpellingError, canonical, readable
from tethersim.model.layout import quantity

#: Every registered law (the pieces of the tabulated laws among them), controller, and the deployer.
CLASSES = [*LAWS.values(), *ATTITUDE_CONTROLLERS.values(), Deployer]
UNITS = sorted({(cls.__name__, name, unit) for cls in CLASSES
                for name, unit in zip(cls.layout().names, cls.layout().units)})


@pytest.mark.parametrize("cls", CLASSES, ids=[c.__name__ for c in CLASSES])
def test_every_float_field_of_a_registered_class_is_in_its_layout(cls: type) -> None:
    floats = tuple(f.name for f in fields(cls) if f.type in ("float", float))
    # A piecewise law is run as its pieces: its own layout is empty, the pieces' hold the values.
    assert cls.layout().names == (() if issubclass(cls, PiecewiseLaw) else floats)


@pytest.mark.parametrize("owner, name, unit", UNITS)
def test_every_declared_unit_is_canonical_udunits(owner: str, name: str, unit: str) -> None:
    assert canonical(unit) == unit


@pytest.mark.parametrize("owner, name, unit", UNITS)
def test_every_declared_unit_has_a_scale_in_the_dimensionless_form(owner: str, name: str, unit: str) -> None:
    scaling = Scaling(time=1.0 / 1.1e-3, length=6.7e6, tension=6.0e3 * 1.1e-3**2 * 6.7e6,
                      work=6.0e3 * 1.1e-3**2 * 6.7e6**2)
    factor = scaling.factor(unit)
    assert math.isfinite(factor) and factor > 0.0


@pytest.mark.parametrize("owner, name, unit", UNITS)
def test_every_declared_unit_is_read_by_the_boundary(owner: str, name: str, unit: str) -> None:
    from tethersim.io.units import to_si

    assert to_si(f"2.5 {readable(unit)}", readable(unit)) == 2.5


def test_the_units_attribute_is_the_layout_of_the_fields() -> None:
    assert LAWS["uniform"].units == ("m s-1",)


def test_a_law_with_a_unit_not_spelled_in_udunits_fails_when_it_is_defined() -> None:
    with pytest.raises(UnitSpellingError, match=r"SlowLaw\.rate: unit 'm/s'"):
        @dataclass(frozen=True)
        class SlowLaw(TensionLaw):
            rate: float = quantity("m/s")
            name: ClassVar[str] = "slow"


def test_a_law_with_an_unknown_unit_fails_when_it_is_defined() -> None:
    with pytest.raises(UnitSpellingError, match=r"FurlongLaw\.rate: unit 'furlong s-1'"):
        @dataclass(frozen=True)
        class FurlongLaw(TensionLaw):
            rate: float = quantity("furlong s-1")
            name: ClassVar[str] = "furlong"


def test_a_law_with_a_float_field_without_a_unit_fails_when_it_is_defined() -> None:
    with pytest.raises(UnitSpellingError, match=r"BareLaw\.gain: a float field needs a unit"):
        @dataclass(frozen=True)
        class BareLaw(TensionLaw):
            gain: float
            name: ClassVar[str] = "bare"


def test_a_controller_with_a_unit_not_spelled_in_udunits_fails_when_it_is_defined() -> None:
    with pytest.raises(UnitSpellingError, match=r"SpinControl\.gain: unit 'N m/rad'"):
        @dataclass(frozen=True)
        class SpinControl(AttitudeControl):
            gain: float = quantity("N m/rad")
            name: ClassVar[str] = "spin"


def test_a_law_with_any_valid_unit_is_scaled_by_its_dimension() -> None:
    @dataclass(frozen=True)
    class PowerLaw(TensionLaw):
        power: float = quantity("W")
        name: ClassVar[str] = "power"

        @staticmethod
        def expression(ns: Any, ctx: Any, values: Any) -> Any:
            (power,) = values
            return power / ctx.l_dot

    F, L, T, E = 3.0, 5.0, 7.0, 11.0
    # W = N m s-1: one work over one time.
    assert Scaling(time=T, length=L, tension=F, work=E).law_values(PowerLaw(2.0)) == (2.0 * T / E,)
