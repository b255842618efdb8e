"""Units as text in the numeric core: UDUNITS strings read into powers of base units.

The numeric core never converts units (it works in SI); it only needs to know, for a value
declared in some SI unit, its dimension, so that the dimensionless form can scale it
(:class:`tethersim.integrate.system.Scaling`). Units are written in the UDUNITS syntax that
results carry (``"m s-1"``, ``"N m s rad-1"``, ``"kg m2"``, ``"1"``); :func:`dimension` reads
them into powers of ``m``, ``s``, ``kg`` and ``rad``. No pint here: the boundary
(:mod:`tethersim.io.units`) parses what people write, and reads the core's units through
:func:`readable`.

Accepted: the SI names ``m, s, kg, N, J, W, rad`` and ``1``; factors separated by spaces,
each a name with an optional signed integer exponent (``s-1``, ``m2``). The canonical
spelling (:func:`canonical`) is the one the fields of laws and controllers must use.
"""

from __future__ import annotations

import functools
import re

__all__ = ["BASE_UNITS", "UnitSpellingError", "canonical", "dimension", "readable"]

#: The base units of a dimension, in the order of :func:`dimension`.
BASE_UNITS = ("m", "s", "kg", "rad")

#: Each accepted unit name in powers of the base units.
_NAMES: dict[str, dict[str, int]] = {
    "m": {"m": 1},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
}
_FACTOR = re.compile(r"^([A-Za-z]+)([+-]?\d+)?$")


class UnitSpellingError(ValueError):
    """A unit string is not a UDUNITS product of the accepted SI names."""


def _factors(unit: str) -> tuple[tuple[str, int], ...]:
    """``((name, exponent), ...)`` of a UDUNITS string, in the order written."""
    if not isinstance(unit, str):
        raise UnitSpellingError(f"unit {unit!r}: expected a string")
    return _parsed(unit)


@functools.lru_cache(maxsize=1024)
def _parsed(unit: str) -> tuple[tuple[str, int], ...]:
    """:func:`_factors` of a string (read once per string: runs read the same few units often)."""
    text = unit.strip()
    if text == "1":
        return ()
    if not text:
        raise UnitSpellingError(f"unit {unit!r}: empty (write '1' for a dimensionless number)")
    out = []
    for token in text.split():
        match = _FACTOR.match(token)
        if match is None:
            raise UnitSpellingError(f"unit {unit!r}: cannot read the factor {token!r} (UDUNITS: names with "
                                    "integer exponents separated by spaces, such as 'm s-1')")
        name, exponent = match.group(1), int(match.group(2) or 1)
        if name not in _NAMES:
            raise UnitSpellingError(f"unit {unit!r}: unknown unit {name!r} (expected one of "
                                    f"{', '.join(_NAMES)}, in SI)")
        if exponent == 0:
            raise UnitSpellingError(f"unit {unit!r}: the factor {token!r} has exponent 0")
        out.append((name, exponent))
    names = [name for name, _ in out]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise UnitSpellingError(f"unit {unit!r}: {', '.join(repeated)} written more than once")
    return tuple(out)


def dimension(unit: str) -> dict[str, int]:
    """Powers of ``m``, ``s``, ``kg`` and ``rad`` of a UDUNITS unit (all four keys, zeros included).

    Examples
    --------
    >>> dimension("N s2 m-2")
    {'m': -1, 's': 0, 'kg': 1, 'rad': 0}

    Raises
    ------
    UnitSpellingError
        If the string is not a product of the accepted names with integer exponents.
    """
    return dict(_powers(_factors(unit)))


@functools.lru_cache(maxsize=1024)
def _powers(factors: tuple[tuple[str, int], ...]) -> tuple[tuple[str, int], ...]:
    powers = dict.fromkeys(BASE_UNITS, 0)
    for name, exponent in factors:
        for base, power in _NAMES[name].items():
            powers[base] += power * exponent
    return tuple(powers.items())


def canonical(unit: str) -> str:
    """The unit as written, checked, with every exponent in the UDUNITS form (``"m s-1"``)."""
    factors = _factors(unit)
    if not factors:
        return "1"
    return " ".join(name if exponent == 1 else f"{name}{exponent}" for name, exponent in factors)


def readable(unit: str) -> str:
    """The unit as the boundary's parser (pint) reads it: ``"m s-1"`` -> ``"m/s"``,
    ``"N m s rad-1"`` -> ``"N m s/rad"``, ``"kg m2"`` -> ``"kg m^2"``, ``"1"`` -> ``"1"``."""
    factors = _factors(unit)
    if not factors:
        return "1"

    def text(items: list[tuple[str, int]]) -> str:
        return " ".join(name if abs(e) == 1 else f"{name}^{abs(e)}" for name, e in items)

    numerator = [(n, e) for n, e in factors if e > 0]
    denominator = [(n, e) for n, e in factors if e < 0]
    if not denominator:
        return text(numerator)
    return f"{text(numerator) or '1'}/{text(denominator)}"

