"""Units as UDUNITS text in the numeric core: dimensions, canonical spelling, the boundary's spelling."""

from __future__ import annotations

import pytest

from tethersim.model.dimensions import UnitSpellingError, canonical, dimension, readable


@pytest.mark.parametrize("unit, powers", [
    ("1", {"m": 0, "s": 0, "kg": 0, "rad": 0}),
    ("m s-1", {"m": 1, "s": -1, "kg": 0, "rad": 0}),
    ("N", {"m": 1, "s": -2, "kg": 1, "rad": 0}),
    ("N s2 m-2", {"m": -1, "s": 0, "kg": 1, "rad": 0}),
    ("N m s rad-1", {"m": 2, "s": -1, "kg": 1, "rad": -1}),
    ("J", {"m": 2, "s": -2, "kg": 1, "rad": 0}),
    ("W", {"m": 2, "s": -3, "kg": 1, "rad": 0}),
    ("m3 s-2", {"m": 3, "s": -2, "kg": 0, "rad": 0}),
])
def test_a_unit_is_read_into_powers_of_the_base_units(unit: str, powers: dict[str, int]) -> None:
    assert dimension(unit) == powers


@pytest.mark.parametrize("unit", ["m/s", "km", "m^2", "", "N m m", "s0", "deg"])
def test_a_unit_outside_the_udunits_si_products_is_refused(unit: str) -> None:
    with pytest.raises(UnitSpellingError):
        dimension(unit)


def test_the_refusal_names_the_unit_and_the_factor() -> None:
    with pytest.raises(UnitSpellingError, match=r"unit 'N m/rad': cannot read the factor 'm/rad'"):
        dimension("N m/rad")


@pytest.mark.parametrize("unit, spelled", [("m s-1", "m s-1"), ("m s+1", "m s"), ("kg m+2", "kg m2"), ("1", "1")])
def test_the_canonical_spelling_writes_exponents_as_results_do(unit: str, spelled: str) -> None:
    assert canonical(unit) == spelled


@pytest.mark.parametrize("unit, text", [("m s-1", "m/s"), ("N m rad-1", "N m/rad"), ("N m s rad-1", "N m s/rad"),
                                        ("N s2 m-2", "N s^2/m^2"), ("kg m2", "kg m^2"), ("s-1", "1/s"), ("1", "1")])
def test_the_boundary_spelling_is_the_one_pint_reads(unit: str, text: str) -> None:
    assert readable(unit) == text


@pytest.mark.parametrize("unit", ["m s-1", "N m rad-1", "N m s rad-1", "N s2 m-2", "kg m2", "rad s-1", "m3 s-2", "W"])
def test_pint_reads_the_boundary_spelling_with_the_same_dimension(unit: str) -> None:
    # pint counts the radian as dimensionless; the other base units must agree.
    from tethersim.io.units import registry

    powers = dimension(unit)
    expected = {f"[{name}]": powers[base] for base, name in (("m", "length"), ("s", "time"), ("kg", "mass"))
                if powers[base]}
    assert dict(registry().get_dimensionality(readable(unit))) == expected
