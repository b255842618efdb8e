"""The pieces every scenario table is made of: quantities with units, errors, TOML text.

:class:`_Quantity` reads a number or a string with a unit into SI (through
:func:`tethersim.io.units.to_si`) and checks its range; :class:`ScenarioError` lists every
problem of a file at once; the ``_toml`` helpers write values back as TOML.
"""

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal, get_args, get_origin

from pydantic import StringConstraints
from pydantic.fields import FieldInfo
from pydantic_core import core_schema

from tethersim.io.units import DIMENSIONLESS, to_si


class ScenarioError(ValueError):
    """A scenario is invalid. ``str(error)`` lists every problem found, one per line.

    Parameters
    ----------
    errors : sequence of str
        One message per problem; each names the dotted TOML field (``spacecraft.mass``), the
        value given and what was expected.
    source : str
        Where the scenario came from (a path, ``"<string>"`` or ``"<dict>"``).

    Attributes
    ----------
    errors : list of str
    source : str
    """

    def __init__(self, errors: Sequence[str], source: str = "<string>") -> None:
        self.errors = list(errors)
        self.source = source
        super().__init__("\n".join(self.errors))


@dataclass(frozen=True)
class _Quantity:
    """Declares a physical value of a table: its SI unit, its meaning and its valid range.

    Used as ``Annotated[float, _Quantity(...)]``. The value is converted with
    :func:`tethersim.io.units.to_si` and then checked against the range.

    Attributes
    ----------
    unit : str
        SI unit of the field (``"1"`` for a dimensionless number).
    meaning : str
        What the value is, for messages and for the comments of rendered TOML.
    lower, upper : float or None
        Bounds of the valid range in ``unit`` (None: unbounded).
    lower_inclusive, upper_inclusive : bool
        Whether the bounds themselves are valid.
    reason : str
        Why a value outside the range is impossible.
    """

    unit: str
    meaning: str
    lower: float | None = None
    lower_inclusive: bool = False
    upper: float | None = None
    upper_inclusive: bool = True
    reason: str = "out of range"

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> core_schema.CoreSchema:
        return core_schema.no_info_plain_validator_function(self.validate)

    def validate(self, raw: object) -> float:
        """The value of ``raw`` in ``unit``; raises ValueError if it is outside the range."""
        value = to_si(raw, self.unit)
        if not self.contains(value):
            got = f", got {_number(value)}{self.unit_suffix}" if isinstance(raw, str) else ""
            raise ValueError(f"{self.reason}; expected {self.expectation()}{got}")
        return value

    def contains(self, value: float) -> bool:
        """Whether ``value`` [unit] is inside the valid range."""
        if self.lower is not None and not (value >= self.lower if self.lower_inclusive else value > self.lower):
            return False
        return self.upper is None or (value <= self.upper if self.upper_inclusive else value < self.upper)

    @property
    def unit_suffix(self) -> str:
        """``" kg"``, or nothing for a dimensionless value."""
        return "" if self.unit == DIMENSIONLESS else f" {self.unit}"

    def expectation(self) -> str:
        """The valid range in words, e.g. ``"> 0 kg"`` or ``"in (0, 0.001]"``."""
        if self.lower is not None and self.upper is not None:
            opening, closing = "[" if self.lower_inclusive else "(", "]" if self.upper_inclusive else ")"
            return f"in {opening}{_number(self.lower)}, {_number(self.upper)}{closing}{self.unit_suffix}"
        if self.lower is not None:
            return f"{'>=' if self.lower_inclusive else '>'} {_number(self.lower)}{self.unit_suffix}"
        if self.upper is not None:
            return f"{'<=' if self.upper_inclusive else '<'} {_number(self.upper)}{self.unit_suffix}"
        return f"a value in {self.unit}" if self.unit != DIMENSIONLESS else "a number"

    def documentation(self) -> str:
        """Meaning, unit and range, e.g. ``"end-body mass m2 [kg], > 0 kg"``."""
        bounded = self.lower is not None or self.upper is not None
        return f"{self.meaning} [{self.unit}]" + (f", {self.expectation()}" if bounded else "")


def _positive(unit: str, meaning: str, reason: str) -> _Quantity:
    return _Quantity(unit, meaning, lower=0.0, reason=reason)


def _non_negative(unit: str, meaning: str, reason: str) -> _Quantity:
    return _Quantity(unit, meaning, lower=0.0, lower_inclusive=True, reason=reason)


def _number(value: float) -> str:
    """A float for messages: up to 12 significant digits, no trailing ``.0``."""
    return f"{value:.12g}"


_ANGLE = "rad"


_RATE = "rad/s"


_NonEmptyText = Annotated[str, StringConstraints(strict=True, min_length=1)]


class _TableError(ValueError):
    """Raised by a table's own checks: ``keys`` of the table are wrong for ``reason``."""

    def __init__(self, keys: Sequence[str], reason: str) -> None:
        super().__init__(reason)
        self.keys = tuple(keys)
        self.reason = reason


class _ChecksFailed(ValueError):
    """Raised by the checks across tables; carries finished messages."""

    def __init__(self, messages: Sequence[str]) -> None:
        super().__init__("\n".join(messages))
        self.messages = list(messages)


def _split_core_message(message: str, names: Mapping[str, str]) -> tuple[tuple[str, ...], str] | None:
    """Split a core error ``"Ix, Iy = 1.0, 2.0 kg m^2: reason"`` into renamed fields and the rest.

    The core classes start their messages with the names of the offending values followed
    by ``" = "``. Returns ``(fields, rest)`` with each name replaced by ``names[name]`` and
    ``rest`` the text after ``" = "``, or None if the message does not start that way.
    """
    head, separator, rest = message.partition(" = ")
    parts = head.split(", ")
    if not separator or not all(part in names for part in parts):
        return None
    return tuple(names[part] for part in parts), rest


def _relabel(error: Exception, names: Mapping[str, str]) -> str:
    """The message of a core error with its value names replaced by dotted TOML fields."""
    split = _split_core_message(str(error), names)
    if split is None:
        return str(error)
    fields, rest = split
    return f"{', '.join(fields)} = {rest}"


def _choices(annotation: Any) -> tuple[Any, ...]:
    """The values of a ``Literal`` annotation (also inside ``Optional``)."""
    if get_origin(annotation) is Literal:
        return get_args(annotation)
    return tuple(value for part in get_args(annotation) for value in _choices(part))


def _quoted(values: Sequence[Any] | Mapping[str, Any]) -> str:
    return ", ".join(_toml(value) for value in values)


def _documentation(info: FieldInfo) -> str:
    """What a field holds, with its unit and range, from its declaration."""
    quantity = next((item for item in info.metadata if isinstance(item, _Quantity)), None)
    if quantity is not None:
        return quantity.documentation()
    choices = _choices(info.annotation)
    described = info.description or "a value"
    return f"{described} (one of {_quoted(choices)})" if len(choices) > 1 else described


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml(key)


def _toml(value: Any) -> str:
    """A value as TOML text (also used to show given values in messages)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(item) for item in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_toml_key(str(k))} = {_toml(v)}" for k, v in value.items()) + " }"
    return repr(value)
