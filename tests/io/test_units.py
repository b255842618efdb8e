"""Quantities at the boundary: parsing, conversion to SI, and the messages of bad values."""

import math

import numpy.testing as npt
import pytest

from tethersim.io.units import UnitError, unit_description, registry, to_si


@pytest.mark.parametrize(
    ("value", "unit", "expected"),
    [
        ("30 km", "m", 30_000.0),
        ("5 deg", "rad", math.radians(5.0)),
        ("0.17 kg/km", "kg/m", 1.7e-4),
        ("2500 kg m^2", "kg m^2", 2500.0),
        ("3.986004418e14 m^3/s^2", "m^3/s^2", 3.986004418e14),
        ("2 m/s", "m/s", 2.0),
        ("0.5 deg/s", "rad/s", math.radians(0.5)),
        ("1 rpm", "rad/s", 2.0 * math.pi / 60.0),
        ("10 min", "s", 600.0),
        ("3 h", "s", 10_800.0),
        ("20 N", "N", 20.0),
        ("-5 km", "m", -5000.0),
        (".5 km", "m", 500.0),
        ("4", "1", 4.0),
        ("5 %", "1", 0.05),
        ("1e-14", "1", 1e-14),
    ],
)
def test_strings_with_units_convert_to_si(value, unit, expected):
    npt.assert_allclose(to_si(value, unit), expected, rtol=1e-15)


@pytest.mark.parametrize(("value", "unit"), [(6000, "kg"), (2e-4, "kg/m"), (0.1, "rad"), (-3, "m/s")])
def test_plain_numbers_are_taken_as_si(value, unit):
    assert to_si(value, unit) == float(value)


def test_plain_integers_become_floats():
    assert type(to_si(6000, "kg")) is float


@pytest.mark.parametrize(
    ("value", "unit", "message"),
    [
        ("30 kg", "m", "'30 kg': has dimension [mass]; expected m ([length])"),
        ("2 m/s", "kg/m", "'2 m/s': has dimension [length] / [time]; expected kg/m ([mass] / [length])"),
        ("nan m", "m", "'nan m': not finite; expected a finite value in m ([length])"),
        ("inf m", "m", "'inf m': not finite; expected a finite value in m ([length])"),
        ("1e999 m", "m", "'1e999 m': not finite; expected a finite value in m ([length])"),
        (math.nan, "m", "nan: not finite; expected a finite value in m ([length])"),
        (-math.inf, "s", "-inf: not finite; expected a finite value in s ([time])"),
        (True, "kg", "True: a boolean is not a number; expected a number (in kg) or a string with a unit, such as '1.5 kg'"),
        ([6000], "kg", "[6000]: expected a number (in kg) or a string with a unit, such as '1.5 kg'"),
        (None, "kg", "None: expected a number (in kg) or a string with a unit, such as '1.5 kg'"),
        ("km", "m", "'km': cannot be read as a number followed by a unit, such as '1.5 m'"),
        ("", "m", "'': cannot be read as a number followed by a unit, such as '1.5 m'"),
        ("30 kmm", "m", "'30 kmm': cannot parse the unit 'kmm' ('kmm' is not defined in the unit registry)"),
        ("1 m)", "m", "'1 m)': cannot parse the unit 'm)' (malformed unit expression)"),
        ("2 Hz", "rad/s", "'2 Hz': lacks an angle unit (such as rad or deg); expected rad/s (an angular rate)"),
        ("0.1", "rad", "'0.1': lacks an angle unit (such as rad or deg); expected rad (an angle)"),
        ("30 deg", "1", "'30 deg': carries an angle unit; expected a dimensionless number"),
    ],
)
def test_bad_values_are_rejected_with_a_message(value, unit, message):
    with pytest.raises(UnitError) as caught:
        to_si(value, unit)
    assert str(caught.value) == message


def test_unit_error_is_a_value_error():
    assert issubclass(UnitError, ValueError)


def test_unit_error_keeps_the_reason_without_the_value():
    with pytest.raises(UnitError) as caught:
        to_si("30 kg", "m")
    assert caught.value.reason == "has dimension [mass]; expected m ([length])"


def test_the_registry_is_created_once():
    assert registry() is registry()


@pytest.mark.parametrize(
    ("unit", "description"),
    [
        ("m", "m ([length])"),
        ("rad", "rad (an angle)"),
        ("rad/s", "rad/s (an angular rate)"),
        ("1", "a dimensionless number"),
        ("m^3/s^2", "m^3/s^2 ([length] ** 3 / [time] ** 2)"),
    ],
)
def test_units_are_described_with_their_dimension(unit, description):
    assert unit_description(unit) == description
