"""Physical quantities at the boundary: text with units in, plain SI floats out.

This is the only module of tethersim that knows about units. The scenario layer calls
:func:`to_si` once per value while it reads a file; everything below it (model, control,
integrate) works on plain floats in SI units.

A value is either

* a plain number (``int`` or ``float``, not ``bool``), taken as already being in the SI unit
  of the field (angles in rad, angular rates in rad/s), or
* a string made of a number and a unit, such as ``"30 km"``, ``"5 deg"``, ``"0.17 kg/km"``,
  ``"2500 kg m^2"``, ``"3.986004418e14 m^3/s^2"``, ``"0.5 deg/s"`` or ``"10 min"``.
  The unit is parsed by pint; a string without a unit is a dimensionless number.

Angles. pint treats the radian as dimensionless, so on its own it would turn ``"2 Hz"`` into
``2 rad/s`` and a gain of ``"30 deg"`` into ``0.52``. Here a string must carry an angle unit
exactly where an angle is expected: ``"0.5 deg/s"`` and ``"1 rpm"`` are angular rates,
``"2 Hz"`` is not (a cycle is 2 pi rad; write what you mean).

Not accepted: booleans, NaN and infinities (as numbers or as strings such as ``"nan m"``),
a unit without a number (``"km"``), arithmetic (``"3*60 s"``, ``"1 m + 0.2 m"``: a ``+`` or
``-`` is refused unless it is the sign of the number or of an exponent, ``"1 s^-1"``),
characters that are not part of a unit (``;``, ``,``, ``!``, ...), decimal commas
(``"1,5 m"``) and strings longer than :data:`MAX_QUANTITY_LENGTH` characters.
"""

from __future__ import annotations

import functools
import math
import re
import sys
from typing import cast


def _import_pint() -> None:
    """Import pint without letting it import dask.

    pint imports ``dask.base`` when dask is installed (it does for studies), to recognise dask
    arrays, which tethersim never gives it: 0.9-1.4 s of every run's start on a shared machine.
    With ``sys.modules["dask"]`` set to None while pint is imported, pint finds no dask; the
    entry is removed afterwards, and a dask imported before is left alone.
    """
    hidden = "dask" not in sys.modules
    if hidden:
        cast(dict, sys.modules)["dask"] = None  # an import of dask now fails at once
    try:
        import pint  # noqa: F401
    finally:
        if hidden and sys.modules.get("dask", 0) is None:
            del sys.modules["dask"]


_import_pint()
import pint  # noqa: E402 - imported by _import_pint, without dask

from tethersim.integrate.cache import cache_subfolder

__all__ = ["DIMENSIONLESS", "UnitError", "unit_description", "registry", "to_si"]

#: A number at the start of a quantity string: decimal or scientific notation, NaN or infinity
#: (the last two are recognised so that they can be rejected with a clear message).
_QUANTITY_TEXT = re.compile(
    r"""\s*(?P<number>[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf(?:inity)?))
        \s*(?P<unit>.*?)\s*""",
    re.IGNORECASE | re.VERBOSE,
)

#: What pint's unit parser raises on malformed input, with a message worth showing (others
#: are as likely: TypeError, ZeroDivisionError, OverflowError, ...; they are all refused).
_READABLE_PARSE_ERRORS = (pint.PintError, ValueError)

#: Longest quantity string read: a number and a unit are far shorter [characters].
MAX_QUANTITY_LENGTH = 100

#: The characters of a unit: names (letters, digits, ``_``, ``°``, ``µ``...), spaces, ``*``, ``/``,
#: ``^``, parentheses, ``.`` and ``%``; and ``-`` for the sign of an exponent.
_UNIT_CHARACTERS = re.compile(r"[\w\s%°.*/^()-]*")

#: A ``-`` that is not the sign of an exponent (``s^-1``, ``s**-1``, ``s^(-1)``): arithmetic.
_ARITHMETIC_SIGN = re.compile(r"\+|(?<!\^)(?<!\*\*)(?<!\^\()(?<!\*\*\()-")

#: The name of the dimensionless unit in field declarations (as in ``TensionLaw.units``).
DIMENSIONLESS = "1"


class UnitError(ValueError):
    """A value cannot be read as a quantity in the expected unit.

    Attributes
    ----------
    value : object
        The value as given.
    reason : str
        What is wrong and what was expected, without repeating the value.
    """

    def __init__(self, value: object, reason: str) -> None:
        super().__init__(f"{value!r}: {reason}")
        self.value = value
        self.reason = reason


@functools.cache
def registry() -> pint.UnitRegistry:
    """The unit registry of tethersim, created on first use.

    Parsing pint's definitions takes 0.5-1 s; pint keeps the parsed definitions in
    ``pint/`` of tethersim's cache folder (``tethersim info`` shows it), which brings a later
    process's registry to about 0.05 s. A cache that cannot be used falls back to parsing.
    """
    try:
        folder = cache_subfolder("pint")  # pint's cache is pickles too: only in a checked folder
        return pint.UnitRegistry(cache_folder=folder) if folder is not None else pint.UnitRegistry()
    except Exception:  # noqa: BLE001 - any failure of the cache: parse the definitions instead
        return pint.UnitRegistry()


def unit_description(unit: str) -> str:
    """Describe an SI unit for an error message, e.g. ``"kg/m ([mass] / [length])"``.

    Parameters
    ----------
    unit : str
        A unit understood by pint, or ``"1"`` for a dimensionless number.
    """
    if unit == DIMENSIONLESS:
        return "a dimensionless number"
    dimensionality = registry().get_dimensionality(unit)
    if _angle_power(registry().parse_units(unit)) == 1:
        return f"{unit} ({'an angle' if not dimensionality else 'an angular rate'})"
    return f"{unit} ({dimensionality})"


def to_si(value: object, unit: str) -> float:
    """Convert a plain number or a quantity string to a float in the SI unit ``unit``.

    Parameters
    ----------
    value : int, float or str
        A plain number (taken as already in ``unit``) or a string such as ``"30 km"``.
    unit : str
        The SI unit the field expects, e.g. ``"m"``, ``"kg m^2"``, ``"rad/s"``, or ``"1"``
        for a dimensionless number.

    Returns
    -------
    float
        The value in ``unit``; finite.

    Raises
    ------
    UnitError
        If the value is a boolean or of another type, cannot be parsed, has the wrong
        dimension (or carries an angle where none is expected, or lacks one where one is),
        or is not finite.

    Examples
    --------
    >>> to_si("30 km", "m")
    30000.0
    >>> to_si(2.0, "m/s")
    2.0
    """
    expected = f"expected a number (in {unit}) or a string with a unit, such as '{_example(unit)}'"
    if isinstance(value, bool):
        raise UnitError(value, f"a boolean is not a number; {expected}")
    if not isinstance(value, (int, float, str)):
        raise UnitError(value, expected)
    converted = _convert_text(value, unit) if isinstance(value, str) else _as_float(value)
    if not math.isfinite(converted):
        raise UnitError(value, f"not finite; expected a finite value in {unit_description(unit)}")
    return converted


def _as_float(number: int | float) -> float:
    """``float(number)``, with integers too large for a float mapped to infinity."""
    try:
        return float(number)
    except OverflowError:
        return math.inf if number > 0 else -math.inf


@functools.lru_cache(maxsize=4096)
def _convert_text(text: str, unit: str) -> float:
    """Parse ``"<number> <unit>"`` and convert it to ``unit``.

    Kept for the texts seen last (a study reads the same quantities in every case; pint's
    parser takes ~0.5 ms a text); an error is raised anew each time.
    """
    if len(text) > MAX_QUANTITY_LENGTH:
        raise UnitError(text, f"{len(text)} characters; a quantity is a number and a unit, at most "
                              f"{MAX_QUANTITY_LENGTH} characters, such as '{_example(unit)}'")
    match = _QUANTITY_TEXT.fullmatch(text)
    if match is None:
        raise UnitError(text, f"cannot be read as a number followed by a unit, such as '{_example(unit)}'")
    number = float(match["number"])
    given_text = match["unit"]
    if _ARITHMETIC_SIGN.search(given_text):
        raise UnitError(text, f"arithmetic is not accepted; write one number and its unit, such as "
                              f"'{_example(unit)}' (a '-' in a unit is only the sign of an exponent, as in 's^-1')")
    stray = _UNIT_CHARACTERS.sub("", given_text)
    if stray:
        raise UnitError(text, f"cannot parse the unit {given_text!r} (the character {stray[0]!r} is not part of "
                              "a unit)")
    try:
        given_unit = registry().parse_units(given_text)
    except Exception as exc:  # noqa: BLE001 - pint's parser of free text fails in many ways: all are refused
        detail = str(exc) if isinstance(exc, _READABLE_PARSE_ERRORS) and str(exc) else "malformed unit expression"
        raise UnitError(text, f"cannot parse the unit {given_text!r} ({detail})") from None
    target_unit = registry().parse_units("" if unit == DIMENSIONLESS else unit)
    try:
        given_angle, target_angle = _angle_power(given_unit), _angle_power(target_unit)
        if given_angle != target_angle:
            problem = "lacks an angle unit (such as rad or deg)" if target_angle else "carries an angle unit"
            raise UnitError(text, f"{problem}; expected {unit_description(unit)}")
        return float(registry().Quantity(number, given_unit).m_as(target_unit))
    except pint.DimensionalityError:
        dimensionality = registry().get_dimensionality(given_unit)
        raise UnitError(text, f"has dimension {dimensionality}; expected {unit_description(unit)}") from None
    except (ArithmeticError, TypeError, ValueError) as exc:
        if isinstance(exc, UnitError):
            raise
        # pint's arithmetic on absurd units (km^1000 overflows, powers that are not numbers)
        raise UnitError(text, f"cannot convert the unit {given_text!r} to {unit} ({type(exc).__name__}); "
                              f"expected {unit_description(unit)}") from None


def _angle_power(unit: pint.Unit) -> int:
    """Power of the radian in ``unit`` once reduced to root units (deg/s -> 1, Hz -> 0)."""
    _, root = registry().get_root_units(unit)
    # pint types an exponent as any Number (complex too); those of a unit are real.
    return int(cast(float, dict(registry().Quantity(1.0, root).unit_items()).get("radian", 0)))


def _example(unit: str) -> str:
    """An example quantity string in ``unit`` for messages."""
    return "1.5" if unit == DIMENSIONLESS else f"1.5 {unit}"
