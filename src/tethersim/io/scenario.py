"""Scenario files: a TOML description of one run, checked and turned into a core Problem.

This is the boundary of tethersim. Units are parsed here (by :mod:`tethersim.io.units`), every
value is checked against its documented range, and the result is a
:class:`~tethersim.integrate.problem.Problem` of plain SI floats. Nothing below this layer
sees a unit, a file or pydantic.

A scenario file has one table per concern; every physical quantity is required (there are no
silent defaults for physics), while the solver settings have defaults::

    [scenario]      name, description (optional)
    [central_body]  name (one of CENTRAL_BODIES), or both mu [m^3/s^2] and radius [m]
    [spacecraft]    mass [kg] (m1_0, includes the stored tether), Ix, Iy, Iz [kg m^2]
                    (z is the orbit normal), exit_arm [m] (Delta)
    [end_body]      mass [kg]
    [tether]        linear_density [kg/m] (rho; 0 is a massless tether), tension_reference
                    ("lagrangian": the laws set the P of the length equation; "exit": the
                    tension at the deployer exit, P + rho l_dot^2 / 2)
    [orbit]         kind = "circular": altitude [m]
                    kind = "elliptic": perigee_altitude, apogee_altitude [m], true_anomaly [rad]
    [initial]       length [m], length_rate [m/s] (may be omitted for a length programme),
                    phi [rad], phi_rate [rad/s], alpha [rad], alpha_rate [rad/s]
    [tension]       law = the name of a registered law (tethersim.control.registry.LAWS; the
                    tables are made from each law's scenario form), and the law's parameters
                    in its units; or
                    law = "tabulated", file (CSV of "time [s]" and "tension [N]" or "length [m]",
                    relative to the scenario file), interpolation (linear | pchip for tension,
                    cubic_spline for length), initial_rate [m/s] (optional, length only); or
                    (in a phase) law = "nominal_programme", k_l, k_v [1] and a
                    [phases.tension.nominal] law whose run (computed when the file is read) is
                    tracked by feedback on the length and rate errors
    [[phases]]      instead of [tension]: a chain of phases, each with name, a
                    [phases.tension] law table and [[phases.ends]] entries (quantity =
                    length | duration | angle | length_rate | spacecraft_angle | time, value in its
                    unit, direction = any | increasing | decreasing); the first end crossed
                    ends the phase and starts the next
    [deployer]      floor_tension [N], floor_rate_coefficient [N s^2/m^2], maximum_braking [N]:
                    the brake-only deployer's friction floor and what its brake can add, on the
                    exit tension (optional)
    [attitude]      control = "pd": proportional_gain [N m/rad], derivative_gain [N m s/rad],
                    maximum_torque [N m], reference_angle [rad]; control = "thrusters": torque
                    [N m], on_angle, off_angle [rad], rate_gain [s], reference_angle [rad]
                    (optional: no table, no attitude control)
    [accelerometer] x_body, y_body [m]: the point of the spacecraft where micro-accelerations
                    are sensed, on its body axes from its centre of mass (optional: the centre)
    [events]        target_length [m], on_target ("stop" | "switch"), on_slack ("stop" | "clip"),
                    minimum_length [m]
    [after_target]  like [tension]; required if and only if on_target = "switch"
    [release]       at = "time" | "length" | "angle" (value in its unit, direction) or
                    "vertical_backswing" (no value): when the end body is released; an extra end
                    of the last phase, the run ends there (optional; needs [capsule])
    [capsule]       ballistic_coefficient [kg/m^2], nose_radius [m], parachute_altitude [m] and
                    parachute_ballistic_coefficient [kg/m^2] (optional, both or neither),
                    entry_interface_altitude [m], inclination, node, argument_of_latitude,
                    greenwich_angle [rad] (the orbit plane and the Earth at the epoch, the start
                    of the run), atmosphere ("us76" | "exponential" with surface_density
                    [kg/m^3] and scale_height [m]), sensitivity_step [s], time_limit [s],
                    output_step [s]: the capsule's flight after the release (needs [release];
                    central_body.name = "earth")
    [simulation]    duration [s] or duration_orbits [1], output_step [s], formulation,
                    dimensionless, engine, tolerance [1], max_steps [1]

A value is a plain number in the SI unit of its field or a string with a unit ("30 km",
"5 deg", "0.2 kg/km"). Reading is done in three stages, and every problem found in a stage is
reported at once in one :class:`ScenarioError`:

1. each table and value on its own: unknown and missing keys, types, units, ranges, and the
   relations inside one table (apogee above perigee, exactly one duration, law parameters);
2. relations between tables that the core does not know about (a target length beyond the
   stored tether, a tension law without an initial length rate, [after_target] without
   on_target = "switch");
3. building the core objects, whose own checks (triangle inequality of the inertias, initial
   length within the stored tether, the initial rate of a length programme, ...) are reported
   with the TOML field names.

A later stage runs only when the earlier ones found nothing, because its checks need valid
values.

Examples
--------
>>> scenario = Scenario.from_toml("examples/demo.toml")  # doctest: +SKIP
>>> problem = scenario.to_problem()  # doctest: +SKIP
"""

import dataclasses
import difflib
import hashlib
import json
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Self, Union, get_args, get_origin, get_type_hints

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    StrictBool,
    StringConstraints,
    ValidationError,
    ValidationInfo,
    create_model,
    model_validator,
)
from pydantic.fields import FieldInfo
from pydantic_core import ErrorDetails, PydanticUndefined, core_schema

from tethersim.mission.atmosphere import US76, exponential_atmosphere
from tethersim.mission.earth import EARTH
from tethersim.mission.flight import Capsule, FlightSettings, Parachute
from tethersim.mission.settings import ReturnSettings
from tethersim.control.base import AttitudeControl, AttitudeError, ScenarioForm, TensionLaw
from tethersim.control.deployer import Deployer, DeployerError
from tethersim.control.registry import ATTITUDE_CONTROLLERS, LAWS, generation
from tethersim.integrate.problem import (
    END_QUANTITIES,
    FORMULATIONS,
    CircularOrbit,
    EllipticOrbit,
    EventSettings,
    InitialTetherState,
    Phase,
    PhaseEnd,
    Problem,
    ProblemError,
    SolverSettings,
)
from tethersim.model.dimensions import readable
from tethersim.model.parameters import CENTRAL_BODIES, CentralBody, ParameterError, Parameters
from tethersim.io.units import DIMENSIONLESS, UnitError, to_si

__all__ = ["Scenario", "ScenarioError"]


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


# --------------------------------------------------------------------------------------------
# Values: quantities with a unit and a range
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------------


class _Table(BaseModel):
    """A TOML table: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class ScenarioInfo(_Table):
    """``[scenario]``: what the scenario is called and what it is for."""

    name: _NonEmptyText = Field(description="name of the scenario")
    description: _NonEmptyText | None = Field(None, description="what the scenario is for")


class CentralBodyTable(_Table):
    """``[central_body]``: a catalogue name, or both ``mu`` and ``radius``."""

    name: Literal[tuple(CENTRAL_BODIES)] | None = Field(  # type: ignore[valid-type]
        None, description="catalogue name of the central body"
    )
    mu: Annotated[float | None, _positive("m^3/s^2", "gravitational parameter mu", "mu must be positive")] = None
    radius: Annotated[float | None, _positive("m", "equatorial radius", "the radius must be positive")] = None

    @model_validator(mode="after")
    def _one_form(self) -> Self:
        custom = [key for key in ("mu", "radius") if getattr(self, key) is not None]
        if self.name is not None and custom:
            raise _TableError(("name", *custom), "give either name or both mu and radius, not both")
        if self.name is None and not custom:
            forms = f"name (one of {_quoted(CENTRAL_BODIES)}) or both mu [m^3/s^2] and radius [m]"
            raise _TableError(("name",), f"missing; give {forms}")
        if self.name is None and len(custom) == 1:
            (missing,) = {"mu", "radius"} - set(custom)
            raise _TableError((missing,), f"missing; with {custom[0]} given, {missing} is needed too")
        return self

    def body(self) -> CentralBody:
        """The central body: from the catalogue, or a custom one named ``"custom"``."""
        if self.name is not None:
            return CENTRAL_BODIES[self.name]
        return CentralBody("custom", mu=self.mu, radius=self.radius)  # type: ignore[arg-type]


_MASS_REASON = "a mass must be positive"
_INERTIA_REASON = "a principal moment of inertia must be positive"


class SpacecraftTable(_Table):
    """``[spacecraft]``: the rigid spacecraft that holds the stored tether."""

    mass: Annotated[float, _positive("kg", "spacecraft mass m1_0, including the stored tether", _MASS_REASON)]
    Ix: Annotated[float, _positive("kg m^2", "principal moment of inertia about the body axis x", _INERTIA_REASON)]
    Iy: Annotated[float, _positive("kg m^2", "principal moment of inertia about y", _INERTIA_REASON)]
    Iz: Annotated[float, _positive("kg m^2", "principal moment of inertia about z, the orbit normal", _INERTIA_REASON)]
    exit_arm: Annotated[
        float,
        _non_negative(
            "m", "distance Delta from the spacecraft centre of mass to the tether exit point", "a distance cannot be negative"
        ),
    ]


class EndBodyTable(_Table):
    """``[end_body]``: the point mass at the far end of the tether."""

    mass: Annotated[float, _positive("kg", "end-body mass m2", _MASS_REASON)]


class TetherTable(_Table):
    """``[tether]``: the heavy, inextensible tether."""

    linear_density: Annotated[
        float, _non_negative("kg/m", "tether linear density rho (0: massless)", "a density cannot be negative")
    ]
    tension_reference: Literal["lagrangian", "exit"] = Field(
        "lagrangian",
        description="what the tension laws set: the Lagrangian P of the length equation, or the exit "
        "tension at the deployer, P + rho l_dot^2 / 2",
    )


_BELOW_SURFACE = "the orbit would be at or below the surface"
_ORBIT_KIND = "orbit kind (circular or elliptic)"


class CircularOrbitTable(_Table):
    """``[orbit]`` with ``kind = "circular"``."""

    kind: Literal["circular"] = Field(description=_ORBIT_KIND)
    altitude: Annotated[float, _positive("m", "altitude of the centre of mass above the surface", _BELOW_SURFACE)]

    def build(self, body: CentralBody) -> CircularOrbit:
        """The core orbit: radius = body radius + altitude [m]."""
        return CircularOrbit(radius=body.radius + self.altitude)


class EllipticOrbitTable(_Table):
    """``[orbit]`` with ``kind = "elliptic"``, started at ``true_anomaly``."""

    kind: Literal["elliptic"] = Field(description=_ORBIT_KIND)
    perigee_altitude: Annotated[float, _positive("m", "perigee altitude above the surface", _BELOW_SURFACE)]
    apogee_altitude: Annotated[float, _positive("m", "apogee altitude above the surface", _BELOW_SURFACE)]
    true_anomaly: Annotated[float, _Quantity(_ANGLE, "true anomaly of the starting point")]

    @model_validator(mode="after")
    def _apogee_above_perigee(self) -> Self:
        if self.apogee_altitude < self.perigee_altitude:
            raise _TableError(
                ("apogee_altitude",),
                f"below the perigee altitude; expected >= perigee_altitude ({_number(self.perigee_altitude)} m)",
            )
        return self

    def build(self, body: CentralBody) -> EllipticOrbit:
        """The core orbit state at the starting point (radii = body radius + altitudes [m])."""
        return EllipticOrbit.from_perigee_apogee(
            body.mu, body.radius + self.perigee_altitude, body.radius + self.apogee_altitude, self.true_anomaly
        )


class InitialTable(_Table):
    """``[initial]``: the tether and attitude state at t = 0."""

    length: Annotated[float, _positive("m", "deployed tether length l", "the deployed length must be positive")]
    length_rate: Annotated[
        float | None, _Quantity("m/s", "deployment rate l_dot (a length programme implies it if omitted)")
    ] = None
    phi: Annotated[float, _Quantity(_ANGLE, "tether angle from the local vertical, + in the direction of motion")]
    phi_rate: Annotated[float, _Quantity(_RATE, "rate of phi")]
    alpha: Annotated[float, _Quantity(_ANGLE, "angle of the spacecraft body axis from the tether")]
    alpha_rate: Annotated[float, _Quantity(_RATE, "rate of alpha")]


def _build_core(table: _Table, core_class: type, key: str, error: type[Exception]) -> Any:
    """The core object named by a table's ``key``, built from the table's other keys.

    A core error ``"<name>.<field> = ...: reason"`` becomes a :class:`_TableError` on that
    field of the table (or on ``key`` when the message names no field).
    """
    names = core_class.parameter_names()
    try:
        return core_class(**{name: getattr(table, name) for name in names})
    except error as exc:
        split = _split_core_message(str(exc), {f"{core_class.name}.{name}": name for name in names})
        if split is None:
            raise _TableError((key,), str(exc)) from None
        keys, rest = split
        raise _TableError(keys, rest.partition(": ")[2] or rest) from None


def _core_table(core_class: type, key: str, choices: Sequence[str], kind: str, description: str,
                base: type[_Table]) -> type[_Table]:
    """The table of one registered core class: ``key = "<name>"`` and its parameters in their units.

    ``kind`` names the class in the parameters' meanings (``"law"``: "parameter a of the
    'linear_feedback' law"); ``description`` is that of ``key``, followed by the ``choices``.
    """
    fields: dict[str, Any] = {key: (Literal[core_class.name], Field(description=f"{description} ({', '.join(choices)})"))}
    for name, unit in zip(core_class.parameter_names(), core_class.units, strict=True):
        meaning = f"parameter {name} of the {core_class.name!r} {kind}"
        fields[name] = (Annotated[float, _Quantity(readable(unit), meaning)], ...)  # the core's UDUNITS, as pint reads it
    return create_model(f"{core_class.__name__}Table", __base__=base, __doc__=core_class.__doc__, **fields)


class _LawTable(_Table):
    """Base of ``[tension]``, ``[after_target]`` and ``[phases.tension]``: one table per scenario
    form of the registered laws (:func:`_law_table`), which builds the law with the form's
    ``build``."""

    _law: TensionLaw | None = PrivateAttr(default=None)
    #: The law's scenario form (set on each table made by :func:`_law_table`).
    _form: ClassVar[ScenarioForm]

    @model_validator(mode="after")
    def _build_law(self, info: ValidationInfo) -> Self:
        form = type(self)._form
        base = Path((info.context or {}).get("base", "."))
        values: dict[str, Any] = {}
        for name, key in form.keys.items():
            value = getattr(self, name)
            if value is not None and key.path:
                value = Path(value) if Path(value).is_absolute() else base / value
            elif value is not None and key.law:
                value = value.build()
            values[name] = value
        try:
            self._law = form.build(**values)
        except form.errors as exc:
            split = _split_core_message(str(exc), {f"{form.name}.{name}": name for name in form.keys})
            if split is None:
                raise _TableError((form.error_key,), str(exc)) from None
            keys, rest = split
            raise _TableError(keys, rest.partition(": ")[2] or rest) from None
        return self

    def build(self) -> TensionLaw:
        """The core tension law."""
        assert self._law is not None
        return self._law


def _scenario_forms() -> dict[str, ScenarioForm]:
    """The scenario forms of the registered laws, by the name a scenario writes, in the order of
    the registry (classes that share a form, like the two tabulated laws, give it once)."""
    forms: dict[str, ScenarioForm] = {}
    for law in LAWS.values():
        form = law.scenario_form()
        if form is None:
            continue
        if forms.setdefault(form.name, form) is not form:
            raise TypeError(f"{law.__module__}.{law.__qualname__}: its scenario form {form.name!r} is not the one "
                            "another registered law declares under that name")
    return forms


def _key_field(name: str, key: Any, nested: Any) -> tuple[Any, Any]:
    """The pydantic field of one key of a scenario form (``nested``: the type of a nested law)."""
    if key.unit is not None:
        kind: Any = Annotated[float, _Quantity(readable(key.unit), key.meaning)]  # the core's UDUNITS, as pint reads it
        return (Annotated[float | None, _Quantity(readable(key.unit), key.meaning)], None) if key.optional else (kind, ...)
    if key.choices:
        kind = Literal[key.choices]  # type: ignore[valid-type]
    elif key.law:
        kind = nested
    else:
        kind = _NonEmptyText
    if key.optional:
        return kind | None, Field(None, description=key.meaning)
    return kind, Field(description=key.meaning)


def _law_table(form: ScenarioForm, choices: Sequence[str], nested: Any) -> type[_LawTable]:
    """The table of one scenario form: ``law = "<name>"`` and the form's keys.

    The ``law`` key of a form made from a law's fields lists ``choices`` (those forms' names).
    """
    meaning = f"{form.meaning} ({', '.join(choices)})" if form.automatic else form.meaning
    fields: dict[str, Any] = {"law": (Literal[form.name], Field(description=meaning))}
    for name, key in form.keys.items():
        fields[name] = _key_field(name, key, nested)
    law = LAWS.get(form.name)
    title = f"{law.__name__}Table" if form.automatic and law is not None else f"{form.name.title().replace('_', '')}LawTable"
    table = create_model(title, __base__=_LawTable, __doc__=form.doc, **fields)
    table._form = form
    return table  # type: ignore[return-value]


def _law_tables() -> dict[str, type[_LawTable]]:
    """A table per scenario form of the registered laws, by name. A form with a nested law
    takes any of the others."""
    forms = _scenario_forms()
    choices = [name for name, form in forms.items() if form.automatic]
    tables: dict[str, type[_LawTable]] = {}
    plain = [form for form in forms.values() if not form.nests_a_law]
    for form in plain:
        tables[form.name] = _law_table(form, choices, None)
    nested = _union([tables[form.name] for form in plain])
    for form in forms.values():
        if form.nests_a_law:
            tables[form.name] = _law_table(form, choices, nested)
    return {name: tables[name] for name in forms}


def _union(tables: Sequence[type[_Table]]) -> Any:
    return Annotated[Union[tuple(tables)], Field(discriminator="law")]  # type: ignore[valid-type]


#: The law tables, by the name a scenario writes (refreshed from the registry, see
#: :func:`_refresh_registered_tables`), and the registry generation they were made from.
_LAW_TABLES: dict[str, type[_LawTable]] = _law_tables()
_LAW_TABLES_GENERATION = generation()
LawTable = _union(list(_LAW_TABLES.values()))

_ORBIT_TABLES: dict[str, type[_Table]] = {"circular": CircularOrbitTable, "elliptic": EllipticOrbitTable}

OrbitTable = Annotated[Union[tuple(_ORBIT_TABLES.values())], Field(discriminator="kind")]  # type: ignore[valid-type]


_END_MEANINGS = {
    "length": "deployed length l",
    "duration": "time since the phase started",
    "angle": "tether angle phi to the local vertical",
    "length_rate": "deployment rate l_dot",
    "spacecraft_angle": "spacecraft angle phi + alpha to the local vertical",
    "time": "time since the start of the run",
}


class PhaseEndTable(_Table):
    """An entry of ``[[phases.ends]]``: the phase ends when ``quantity`` crosses ``value``."""

    quantity: Literal[tuple(END_QUANTITIES)] = Field(  # type: ignore[valid-type]
        description="what ends the phase: " + ", ".join(f"{q} [{readable(u)}]" for q, u in END_QUANTITIES.items())
    )
    value: Any = Field(description="the value whose crossing ends the phase, in the unit of the quantity")
    direction: Literal["any", "increasing", "decreasing"] = Field(
        "any", description="which crossings count (any, increasing, decreasing)"
    )

    _end: PhaseEnd | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _build_end(self) -> Self:
        unit = readable(END_QUANTITIES[self.quantity])  # the core's UDUNITS, as pint reads it
        try:
            value = to_si(self.value, unit)
        except UnitError as exc:
            raise _TableError(("value",), f"{exc.reason} (the {_END_MEANINGS[self.quantity]})") from None
        try:
            self._end = PhaseEnd(self.quantity, value, self.direction)
        except ProblemError as exc:
            raise _TableError(("value",), str(exc).partition(": ")[2] or str(exc)) from None
        return self

    def build(self) -> PhaseEnd:
        """The core phase end."""
        assert self._end is not None
        return self._end


class PhaseTable(_Table):
    """An entry of ``[[phases]]``: a name, a ``[phases.tension]`` law and its ``[[phases.ends]]``."""

    name: _NonEmptyText = Field(description="name of the phase")
    tension: LawTable  # type: ignore[valid-type]
    ends: list[PhaseEndTable] = Field(
        default_factory=list, description="what ends the phase (none: it lasts to the end of the run)"
    )

    def build(self) -> Phase:
        """The core phase."""
        return Phase(self.tension.build(), tuple(end.build() for end in self.ends), self.name)


class DeployerTable(_Table):
    """``[deployer]``: a brake-only deployer; the laws' demand is held between its limits."""

    floor_tension: Annotated[
        float, _positive("N", "friction floor of the exit tension at rest", "the deployer's friction must be positive")
    ]
    floor_rate_coefficient: Annotated[
        float,
        _non_negative("N s^2/m^2", "growth of the friction floor with the square of the deployment rate",
                      "the friction cannot fall with the rate"),
    ]
    maximum_braking: Annotated[
        float, _positive("N", "strongest braking the brake adds to the friction", "a braking force must be positive")
    ]

    _deployer: Deployer | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _build_deployer(self) -> Self:
        try:
            self._deployer = Deployer(self.floor_tension, self.floor_rate_coefficient, self.maximum_braking)
        except DeployerError as exc:  # the ranges of the fields already hold the core's checks
            raise _TableError(("floor_tension",), str(exc).partition(": ")[2] or str(exc)) from None
        return self

    def build(self) -> Deployer:
        """The core deployer."""
        assert self._deployer is not None
        return self._deployer


class _AttitudeTable(_Table):
    """Base of the ``[attitude]`` tables; :func:`_attitude_table` makes one per controller."""

    _controller: AttitudeControl | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _build_controller(self) -> Self:
        self._controller = _build_core(self, ATTITUDE_CONTROLLERS[self.control], "control",  # type: ignore[attr-defined]
                                       AttitudeError)
        return self

    def build(self) -> AttitudeControl:
        """The core attitude controller."""
        assert self._controller is not None
        return self._controller


def _attitude_table(controller: type[AttitudeControl]) -> type[_AttitudeTable]:
    """The table of one controller: ``control = "<name>"`` and its parameters in their units."""
    return _core_table(controller, "control", list(ATTITUDE_CONTROLLERS), "attitude control",  # type: ignore[return-value]
                       "attitude controller", _AttitudeTable)


class AccelerometerTable(_Table):
    """``[accelerometer]``: where the micro-accelerations are sensed (optional; default: the
    spacecraft's centre of mass)."""

    x_body: Annotated[float, _Quantity("m", "position of the accelerometer along the body axis x1 from the "
                                            "spacecraft centre of mass")]
    y_body: Annotated[float, _Quantity("m", "position of the accelerometer along the body axis y1")]


_ATTITUDE_TABLES: dict[str, type[_AttitudeTable]] = {
    name: _attitude_table(controller) for name, controller in ATTITUDE_CONTROLLERS.items()
}
AttitudeTable = Annotated[Union[tuple(_ATTITUDE_TABLES.values())], Field(discriminator="control")]  # type: ignore[valid-type]

_EVENT_DEFAULTS = EventSettings()
_SOLVER_DEFAULTS = SolverSettings()
_PROBLEM_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Problem) if f.default is not dataclasses.MISSING}
# The allowed words of the core settings (Literal types), so that the file accepts exactly those.
_EVENT_CHOICES = get_type_hints(EventSettings)
_SOLVER_CHOICES = get_type_hints(SolverSettings)


class EventsTable(_Table):
    """``[events]``: what ends or switches a run (optional table)."""

    target_length: Annotated[
        float | None, _positive("m", "length whose crossing is an event", "the target length must be positive")
    ] = None
    on_target: _EVENT_CHOICES["on_target"] = Field(  # type: ignore[valid-type]
        _EVENT_DEFAULTS.on_target, description="at the target length: stop, or switch to [after_target]"
    )
    on_slack: _EVENT_CHOICES["on_slack"] = Field(  # type: ignore[valid-type]
        _EVENT_DEFAULTS.on_slack, description="when the law asks for negative tension: stop, or clip it to zero"
    )
    minimum_length: Annotated[
        float,
        _non_negative("m", "length at which a retrieval ends (end body docked)", "the minimum length cannot be negative"),
    ] = _EVENT_DEFAULTS.minimum_length


class SimulationTable(_Table):
    """``[simulation]``: how long, how often, which equations and which engine."""

    duration: Annotated[float | None, _positive("s", "end time of the run", "the duration must be positive")] = None
    duration_orbits: Annotated[
        float | None,
        _positive(DIMENSIONLESS, "end time in periods of the reference orbit", "the duration must be positive"),
    ] = None
    output_step: Annotated[
        float | None, _positive("s", "spacing of the output samples (default: duration/1000)", "a step must be positive")
    ] = None
    formulation: Literal[FORMULATIONS] = Field(  # type: ignore[valid-type]
        _PROBLEM_DEFAULTS["formulation"], description="equations of motion"
    )
    dimensionless: StrictBool = Field(
        _PROBLEM_DEFAULTS["dimensionless"], description="integrate the dimensionless form (circular orbits only)"
    )
    engine: _SOLVER_CHOICES["engine"] = Field(  # type: ignore[valid-type]
        _SOLVER_DEFAULTS.engine, description="integrator: Taylor (heyoka, compiled) or DOP853 (scipy)"
    )
    tolerance: Annotated[
        float,
        _Quantity(DIMENSIONLESS, "integrator tolerance", lower=0.0, upper=1e-3, reason="not a usable tolerance"),
    ] = _SOLVER_DEFAULTS.tolerance
    max_steps: Annotated[int, Field(strict=True, ge=0, description="upper bound on heyoka's steps in one run (0: none)")] = (
        _SOLVER_DEFAULTS.max_steps
    )

    @model_validator(mode="after")
    def _one_duration(self) -> Self:
        given = [key for key in ("duration", "duration_orbits") if getattr(self, key) is not None]
        if len(given) == 2:
            raise _TableError(given, "give exactly one of duration [s] and duration_orbits [orbits], not both")
        if not given:
            forms = "duration [s] or duration_orbits [orbits of the reference orbit]"
            raise _TableError(("duration",), f"missing; give {forms}")
        return self

# ---- the return of the end body: [release] and [capsule] -----------------------------------

#: What ``[release] at`` may be, with the unit of its ``value`` (None: no value).
RELEASE_CONDITIONS: dict[str, str | None] = {
    "time": "s",
    "length": "m",
    "angle": _ANGLE,
    "vertical_backswing": None,
}
_RELEASE_MEANINGS = {
    "time": "time since the start of the run",
    "length": "deployed length l",
    "angle": "tether angle phi to the local vertical",
}


class ReleaseTable(_Table):
    """``[release]``: when the end body is released; an extra end of the last phase.

    ``at = "time"``, ``"length"`` or ``"angle"`` releases it when the time since the start of
    the run [s], the deployed length l [m] or the tether angle phi [rad] crosses ``value`` (in
    the ``direction`` given, default any). A time release must fall within the last phase.

    ``at = "vertical_backswing"`` releases it at the crossing of the local vertical on the
    back-swing: ``phi`` crosses 0 *increasing*. Why increasing (CONVENTIONS.md section 3,
    docs/return.md section 3): the end body sits at ``-r2 e`` from the centre of mass, so
    ``phi < 0`` puts it ahead of the vertical, where the Coriolis force puts it during
    deployment; swinging back from there it crosses the vertical with ``phi_dot > 0``, moving
    backwards against the orbital motion, and its velocity deficit is then the largest,
    ``omega r2 (3/2 + sqrt(3) sin phi_max)``. No ``value`` or ``direction`` is given.
    """

    at: Literal[tuple(RELEASE_CONDITIONS)] = Field(  # type: ignore[valid-type]
        description="what releases the end body: time [s], length [m], angle [rad] crossing value, or "
        "vertical_backswing (phi crosses 0 increasing: the end body moves backwards through the vertical)"
    )
    value: Any = Field(None, description="the value whose crossing releases the end body, in the unit of at")
    direction: Literal["any", "increasing", "decreasing"] | None = Field(
        None, description="which crossings of value count (any, increasing, decreasing; default any)"
    )

    _end: PhaseEnd | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _build_end(self) -> Self:
        unit = RELEASE_CONDITIONS[self.at]
        if unit is None:
            given = [key for key in ("value", "direction") if getattr(self, key) is not None]
            if given:
                raise _TableError(given, 'not used with at = "vertical_backswing" (the release is the crossing of '
                                         "phi = 0 with phi increasing); remove it")
            self._end = PhaseEnd("angle", 0.0, "increasing")
            return self
        if self.value is None:
            raise _TableError(("value",), f"missing; at = {_toml(self.at)} needs the {_RELEASE_MEANINGS[self.at]} "
                                          f"[{unit}] whose crossing releases the end body")
        try:
            value = to_si(self.value, unit)
        except UnitError as exc:
            raise _TableError(("value",), f"{exc.reason} (the {_RELEASE_MEANINGS[self.at]})") from None
        if self.at in ("time", "length") and not value > 0.0:
            raise _TableError(("value",), f"must be positive; expected > 0 {unit}")
        direction = self.direction or "any"
        if self.at == "time" and direction == "decreasing":
            raise _TableError(("direction",), 'time only increases; expected "any" or "increasing"')
        self._end = PhaseEnd(self.at, value, direction)
        return self

    def build(self) -> PhaseEnd:
        """The core release condition (a phase end)."""
        assert self._end is not None
        return self._end


_FLIGHT_DEFAULTS = {"time_limit": 86400.0, "output_step": 1.0}  # s; solver settings of the flight, not physics


class CapsuleTable(_Table):
    """``[capsule]``: the released end body's flight, the orbit plane and the Earth at the epoch.

    The epoch is the start of the run (``t = 0``). ``node`` and ``argument_of_latitude`` place
    the orbit plane and the system centre of mass in the Earth-centred inertial frame at the
    epoch, ``greenwich_angle`` the Earth; the flight has point-mass gravity plus J2 (WGS-84,
    EGM2008 J2) and drag in the rotating atmosphere (``tethersim.mission.flight``).
    """

    ballistic_coefficient: Annotated[float, _positive(
        "kg/m^2", "ballistic coefficient m / (C_D A) of the capsule", "a ballistic coefficient must be positive")]
    nose_radius: Annotated[float, _positive(
        "m", "nose radius of the Sutton-Graves heating indicator", "a radius must be positive")]
    parachute_altitude: Annotated[float | None, _positive(
        "m", "altitude at which the parachute opens (descending); optional", "an altitude must be positive")] = None
    parachute_ballistic_coefficient: Annotated[float | None, _positive(
        "kg/m^2", "ballistic coefficient under the parachute", "a ballistic coefficient must be positive")] = None
    entry_interface_altitude: Annotated[float, _positive(
        "m", "altitude of the entry interface (120 km is the usual choice for Earth)", "an altitude must be positive")]
    inclination: Annotated[float, _Quantity(
        _ANGLE, "inclination of the orbit plane", lower=0.0, lower_inclusive=True, upper=math.pi,
        reason="an inclination lies between 0 and 180 deg")]
    node: Annotated[float, _Quantity(_ANGLE, "right ascension of the ascending node at the epoch")]
    argument_of_latitude: Annotated[float, _Quantity(
        _ANGLE, "argument of latitude of the system centre of mass at the epoch (the start of the run)")]
    greenwich_angle: Annotated[float, _Quantity(_ANGLE, "Greenwich sidereal angle at the epoch")]
    atmosphere: Literal["us76", "exponential"] = Field(
        description="density model: us76 (U.S. Standard Atmosphere 1976, 0-1000 km) or exponential "
        "(surface_density, scale_height)")
    surface_density: Annotated[float | None, _positive(
        "kg/m^3", "density at the surface of the exponential atmosphere", "a density must be positive")] = None
    scale_height: Annotated[float | None, _positive(
        "m", "scale height of the exponential atmosphere", "a scale height must be positive")] = None
    sensitivity_step: Annotated[float, _positive(
        "s", "release-time error of the landing sensitivity (releases at t_rel - dt and t_rel + dt)",
        "a time step must be positive")]
    time_limit: Annotated[float, _positive(
        "s", "longest flight (default 1 day)", "a time limit must be positive")] = _FLIGHT_DEFAULTS["time_limit"]
    output_step: Annotated[float, _positive(
        "s", "spacing of the flight's samples (default 1 s)", "a step must be positive")] = _FLIGHT_DEFAULTS["output_step"]

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        chute = [key for key in ("parachute_altitude", "parachute_ballistic_coefficient") if getattr(self, key) is not None]
        if len(chute) == 1:
            (missing,) = {"parachute_altitude", "parachute_ballistic_coefficient"} - set(chute)
            raise _TableError((missing,), f"missing; with {chute[0]} given, {missing} is needed too")
        if self.parachute_altitude is not None and self.parachute_altitude >= self.entry_interface_altitude:
            raise _TableError(("parachute_altitude",), "at or above the entry interface; expected < "
                                                       f"entry_interface_altitude ({_number(self.entry_interface_altitude)} m)")
        layer = [key for key in ("surface_density", "scale_height") if getattr(self, key) is not None]
        missing = [key for key in ("surface_density", "scale_height") if key not in layer]
        if self.atmosphere == "exponential" and missing:
            raise _TableError(missing, 'missing; atmosphere = "exponential" needs surface_density [kg/m^3] and '
                                       "scale_height [m]")
        if self.atmosphere == "us76" and layer:
            raise _TableError(layer, 'not used with atmosphere = "us76"; remove it or set atmosphere = "exponential"')
        if self.output_step > self.time_limit:
            raise _TableError(("output_step",), f"longer than the flight's time limit; expected <= time_limit "
                                                f"({_number(self.time_limit)} s)")
        return self

    def build(self) -> ReturnSettings:
        """The core settings of the return: the flight (Earth, atmosphere, capsule) and the plane."""
        if self.atmosphere == "us76":
            atmosphere = US76
        else:
            atmosphere = exponential_atmosphere(self.surface_density, self.scale_height)  # type: ignore[arg-type]
        chute = None
        if self.parachute_altitude is not None:
            chute = Parachute(self.parachute_altitude, self.parachute_ballistic_coefficient)  # type: ignore[arg-type]
        flight = FlightSettings(EARTH, atmosphere, Capsule(self.ballistic_coefficient, self.nose_radius, chute),
                                self.entry_interface_altitude, self.time_limit, self.output_step)
        return ReturnSettings(flight, self.inclination, self.node, self.argument_of_latitude, self.greenwich_angle,
                              self.sensitivity_step)


# Names the core uses in its messages, and the TOML fields they come from.
_PARAMETER_FIELDS = {
    "m1_0": "spacecraft.mass",
    "m2": "end_body.mass",
    "rho": "tether.linear_density",
    "Ix": "spacecraft.Ix",
    "Iy": "spacecraft.Iy",
    "Iz": "spacecraft.Iz",
    "Delta": "spacecraft.exit_arm",
    "mu": "central_body.mu",
}
_PROBLEM_FIELDS = {
    "formulation": "simulation.formulation",
    "dimensionless": "simulation.dimensionless",
    "duration": "simulation.duration",
    "output_step": "simulation.output_step",
    "initial length": "initial.length",
    "initial length rate": "initial.length_rate",
    "on_slack": "events.on_slack",
    "on_target": "events.on_target",
    "minimum_length": "events.minimum_length",
}


class Scenario(_Table):
    """A checked scenario file; :meth:`to_problem` gives the core :class:`Problem`.

    Build it with :meth:`from_toml`, :meth:`from_text` or :meth:`from_dict`; they raise
    :class:`ScenarioError` listing every problem at once. The fields are the tables of the
    file, with values in SI units.
    """

    scenario: ScenarioInfo
    central_body: CentralBodyTable
    spacecraft: SpacecraftTable
    end_body: EndBodyTable
    tether: TetherTable
    orbit: OrbitTable
    initial: InitialTable
    tension: LawTable | None = None
    phases: list[PhaseTable] | None = None
    deployer: DeployerTable | None = None
    attitude: AttitudeTable | None = None
    accelerometer: AccelerometerTable | None = None
    events: EventsTable = EventsTable()
    after_target: LawTable | None = None
    release: ReleaseTable | None = None
    capsule: CapsuleTable | None = None
    simulation: SimulationTable

    _problem: Problem | None = PrivateAttr(default=None)
    _text: str | None = PrivateAttr(default=None)
    _source: str = PrivateAttr(default="<dict>")

    # ---- construction ---------------------------------------------------------------------

    @classmethod
    def from_toml(cls, path: str | Path) -> Self:
        """Read a scenario file (UTF-8 TOML).

        Raises
        ------
        ScenarioError
            If the file is not valid TOML or the scenario is invalid.
        OSError
            If the file cannot be read.
        """
        try:
            text = Path(path).read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise ScenarioError([f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})"], str(path)) from None
        return cls.from_text(text, source=str(path))

    @classmethod
    def from_text(cls, text: str, source: str = "<string>") -> Self:
        """Read a scenario from TOML text; ``source`` names it in messages."""
        try:
            document = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError([f"{source}: TOML syntax error: {exc}{_syntax_hint(text, str(exc))}"], source) from None
        scenario = cls.from_dict(document, source=source)
        scenario._text = text
        return scenario

    @classmethod
    def from_dict(cls, document: Mapping[str, Any], source: str = "<dict>") -> Self:
        """Build a scenario from nested dicts (tables), values as SI numbers or unit strings.

        Parameters
        ----------
        document : mapping
            ``{"scenario": {"name": ...}, "spacecraft": {"mass": "6000 kg", ...}, ...}``.
        source : str
            Names the scenario in messages.

        Raises
        ------
        ScenarioError
            Listing every problem found.
        """
        base = Path(source).parent if source not in ("<dict>", "<string>") else Path.cwd()
        _refresh_registered_tables()
        try:
            scenario = cls.model_validate(document, context={"base": str(base)})
        except ValidationError as exc:
            raise ScenarioError(_explain_all(exc, document), source) from None
        scenario._source = source
        return scenario

    @model_validator(mode="wrap")
    @classmethod
    def _assemble(cls, document: Any, handler: Any) -> Self:
        """After the tables are valid on their own, check them together and build the Problem."""
        scenario = handler(document)
        scenario._problem = scenario._build_problem(document if isinstance(document, Mapping) else {})
        return scenario

    # ---- results --------------------------------------------------------------------------

    def to_problem(self) -> Problem:
        """The core problem, in plain SI floats."""
        assert self._problem is not None
        return self._problem

    def accelerometer_point(self) -> tuple[float, float]:
        """Position [m] of the accelerometer on the spacecraft body axes (x1, y1): the
        ``[accelerometer]`` table, or the centre of mass ``(0, 0)`` without one."""
        if self.accelerometer is None:
            return (0.0, 0.0)
        return (self.accelerometer.x_body, self.accelerometer.y_body)

    @property
    def text(self) -> str:
        """The TOML text the scenario was read from, or (when built from dicts) a canonical
        rendering: every table in schema order, values in SI with their unit as a comment."""
        return self._text if self._text is not None else self._render()

    @property
    def sha256(self) -> str:
        """Hex SHA-256 digest of :attr:`text` (UTF-8)."""
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    @property
    def name(self) -> str:
        """The scenario's name (``scenario.name`` of the file)."""
        return self.scenario.name

    @property
    def source(self) -> str:
        """Where the scenario came from: a path, ``"<string>"`` or ``"<dict>"``."""
        return self._source

    # ---- checks across tables and the core objects ----------------------------------------

    def _build_problem(self, document: Mapping[str, Any]) -> Problem:
        """Check the relations between tables, then build the core objects.

        Raises
        ------
        _ChecksFailed
            With one message per problem, in the TOML field names.
        """
        messages: list[str] = []
        body = self.central_body.body()
        try:
            params: Parameters | None = Parameters(
                m1_0=self.spacecraft.mass,
                m2=self.end_body.mass,
                rho=self.tether.linear_density,
                Ix=self.spacecraft.Ix,
                Iy=self.spacecraft.Iy,
                Iz=self.spacecraft.Iz,
                Delta=self.spacecraft.exit_arm,
                mu=body.mu,
            )
        except ParameterError as exc:
            params = None
            messages.append(_relabel(exc, _PARAMETER_FIELDS))
        orbit = self.orbit.build(body)
        if (self.tension is None) == (self.phases is None):
            given = "both [tension] and [[phases]]" if self.tension is not None else "neither"
            raise _ChecksFailed([f"tension, phases: {given} given; give one law in [tension], or a chain of [[phases]]"])
        if self.phases is not None and not self.phases:
            raise _ChecksFailed(["phases: empty; give at least one [[phases]] entry"])
        for name in ("tension", "after_target"):
            table = getattr(self, name)
            if table is not None and table._form.phases_only:
                raise _ChecksFailed([f"{name}.law = {_toml(table.law)}: only in a [[phases]] entry "
                                     f"({table._form.phases_only})"])
        phases = tuple(phase.build() for phase in self.phases) if self.phases is not None else ()
        law = self.tension.build() if self.tension is not None else phases[0].law
        first_law_field = "" if self.tension is not None else " of phases[0].tension"
        law_after_target = self.after_target.build() if self.after_target is not None else None
        omega = orbit.rate(body.mu)
        if phases and (self.events.target_length is not None or self.after_target is not None):
            messages.append(
                "events.target_length, after_target: not used with [[phases]]; end a phase with "
                '[[phases.ends]] quantity = "length" instead'
            )

        length_rate = self.initial.length_rate
        if length_rate is None and law.kind == "length":
            length_rate = law.initial_rate(self.initial.length, omega)  # type: ignore[attr-defined]
        if length_rate is None:
            messages.append(
                f"initial.length_rate: missing; the tension law {law.name!r}{first_law_field} needs the "
                "initial deployment rate [m/s] (only a length programme implies it)"
            )
        if self.events.on_target == "switch" and law_after_target is None:
            messages.append('after_target: missing table; events.on_target = "switch" needs the law to switch to')
        if self.events.on_target != "switch" and law_after_target is not None:
            messages.append(
                f"after_target: the table is given, but events.on_target = {_toml(self.events.on_target)}; "
                'set on_target = "switch" or remove [after_target]'
            )
        target = self.events.target_length
        if params is not None and target is not None and target >= params.max_length():
            messages.append(
                _message(
                    document,
                    ["events.target_length"],
                    f"beyond the stored tether; expected < {_number(params.max_length())} m "
                    "(spacecraft.mass / tether.linear_density)",
                )
            )
        simulation = self.simulation
        if simulation.duration is not None:
            duration = simulation.duration
        else:
            duration = simulation.duration_orbits * 2.0 * math.pi / omega  # type: ignore[operator]
        messages += self._return_messages(document, params, duration)
        messages += self._lagrangian_only_messages()
        if messages:
            raise _ChecksFailed(messages)
        assert params is not None and length_rate is not None
        try:
            problem = Problem(
                params=params,
                orbit=orbit,
                initial=InitialTetherState(
                    l=self.initial.length,
                    l_dot=length_rate,
                    phi=self.initial.phi,
                    phi_dot=self.initial.phi_rate,
                    alpha=self.initial.alpha,
                    alpha_dot=self.initial.alpha_rate,
                ),
                law=law if not phases else None,
                phases=phases,
                deployer=self.deployer.build() if self.deployer is not None else None,
                attitude=self.attitude.build() if self.attitude is not None else None,
                tension_reference=self.tether.tension_reference,
                release=self.release.build() if self.release is not None else None,
                duration=duration,
                output_step=simulation.output_step if simulation.output_step is not None else duration / 1000.0,
                formulation=simulation.formulation,
                dimensionless=simulation.dimensionless,
                events=EventSettings(
                    target_length=target,
                    on_target=self.events.on_target,
                    law_after_target=law_after_target,
                    on_slack=self.events.on_slack,
                    minimum_length=self.events.minimum_length,
                ),
                solver=SolverSettings(
                    engine=simulation.engine, tolerance=simulation.tolerance, max_steps=simulation.max_steps
                ),
            )
            return problem
        except ProblemError as exc:
            raise _ChecksFailed([_relabel(exc, _PROBLEM_FIELDS)]) from None

    def _lagrangian_only_messages(self) -> list[str]:
        """A law of a phase whose form needs the Lagrangian tension (a nominal programme tracks
        the Lagrangian tension of its nominal run)."""
        for table in self.phases or ():
            form = table.tension._form
            if form.lagrangian_only and self.tether.tension_reference != "lagrangian":
                return [f"tether.tension_reference = {_toml(self.tether.tension_reference)}: "
                        f'{form.lagrangian_only}; expected "lagrangian"']
        return []

    def _return_messages(self, document: Mapping[str, Any], params: Parameters | None, duration: float) -> list[str]:
        """The checks of [release] and [capsule] against each other and the other tables."""
        messages = []
        if self.release is not None and self.capsule is None:
            messages.append("capsule: missing table; [release] needs [capsule] (the capsule and the orbit plane "
                            "of its flight after the release)")
        if self.capsule is not None and self.release is None:
            messages.append("release: missing table; [capsule] needs [release] (when the end body is released)")
        if self.capsule is not None and self.central_body.name != "earth":
            given = ["central_body.name"] if self.central_body.name is not None else ["central_body.mu"]
            messages.append(_message(document, given, 'the capsule flies in the Earth\'s gravity and atmosphere '
                                                      '(WGS-84, J2, US76); expected central_body.name = "earth"'))
        end = self.release.build() if self.release is not None else None
        if end is not None and end.quantity == "length" and params is not None and end.value >= params.max_length():
            messages.append(_message(document, ["release.value"], "beyond the stored tether; expected < "
                                     f"{_number(params.max_length())} m (spacecraft.mass / tether.linear_density)"))
        if end is not None and end.quantity == "time" and end.value >= duration:
            messages.append(_message(document, ["release.value"], "at or after the end of the run; expected < "
                                     f"{_number(duration)} s (simulation.duration)"))
        return messages

    # ---- canonical text -------------------------------------------------------------------

    def _render(self) -> str:
        """TOML text of the scenario: tables in schema order, SI values, a comment per line."""
        blocks: list[str] = []
        for table_name in type(self).model_fields:
            table = getattr(self, table_name)
            if isinstance(table, list):
                for entry in table:
                    _render_table(blocks, f"[[{table_name}]]", table_name, entry)
            elif table is not None:
                _render_table(blocks, f"[{table_name}]", table_name, table)
        return "\n\n".join(blocks) + "\n"


def _refresh_registered_tables() -> None:
    """Remake the law and controller tables if a registry changed since they were made (a law
    or controller registered after this module was imported, or removed): the tables of
    ``[tension]``, ``[after_target]``, ``[phases.tension]`` and ``[attitude]`` are always those
    of the registered classes."""
    global _LAW_TABLES_GENERATION, LawTable, AttitudeTable
    if _LAW_TABLES_GENERATION == generation():
        return
    tables = _law_tables()
    _LAW_TABLES.clear()
    _LAW_TABLES.update(tables)
    LawTable = _union(list(tables.values()))
    _ATTITUDE_TABLES.clear()
    _ATTITUDE_TABLES.update({name: _attitude_table(controller) for name, controller in ATTITUDE_CONTROLLERS.items()})
    AttitudeTable = Annotated[Union[tuple(_ATTITUDE_TABLES.values())], Field(discriminator="control")]  # type: ignore[valid-type]
    # The models that hold a law table, inner ones first (a rebuilt model takes the schemas of
    # the models it holds as they are).
    for model, name, annotation, default in ((PhaseTable, "tension", LawTable, PydanticUndefined),
                                             (Scenario, "tension", LawTable | None, None),
                                             (Scenario, "after_target", LawTable | None, None),
                                             (Scenario, "attitude", AttitudeTable | None, None)):
        model.__pydantic_fields__[name] = FieldInfo.from_annotated_attribute(annotation, default)
    PhaseTable.model_rebuild(force=True)
    Scenario.model_rebuild(force=True)
    _LAW_TABLES_GENERATION = generation()


def _render_table(blocks: list[str], header: str, path: str, table: _Table) -> None:
    """Append the TOML blocks of ``table`` (its scalar keys, then its sub-tables) to ``blocks``."""
    lines, nested = [header], []
    for key, info in type(table).model_fields.items():
        value = getattr(table, key)
        if isinstance(value, _Table):
            nested.append((f"[{path}.{key}]", f"{path}.{key}", value))
        elif isinstance(value, list) and all(isinstance(item, _Table) for item in value):
            nested += [(f"[[{path}.{key}]]", f"{path}.{key}", item) for item in value]
        elif value is not None:
            if isinstance(table, PhaseEndTable) and key == "value":
                value = table.build().value  # in SI, like every rendered value
            lines.append(f"{_toml_key(key)} = {_toml(value)}  # {_documentation(info)}")
    blocks.append("\n".join(lines))
    for nested_header, nested_path, item in nested:
        _render_table(blocks, nested_header, nested_path, item)


#: Tables whose model is chosen by a key (the discriminator): table -> (key, {value: model}).
_VARIANTS: dict[str, tuple[str, Mapping[str, type[_Table]]]] = {
    "orbit": ("kind", _ORBIT_TABLES),
    "tension": ("law", _LAW_TABLES),
    "after_target": ("law", _LAW_TABLES),
    "attitude": ("control", _ATTITUDE_TABLES),
}


# --------------------------------------------------------------------------------------------
# Messages
# --------------------------------------------------------------------------------------------

_ABSENT = object()


def _explain_all(exc: ValidationError, document: Mapping[str, Any]) -> list[str]:
    """The messages of a failed validation, those of the checks across tables included."""
    messages = []
    for error in exc.errors():
        cause = error.get("ctx", {}).get("error")
        if isinstance(cause, _ChecksFailed):
            messages.extend(cause.messages)
        else:
            messages.append(_explain(error, document))
    return messages


def _explain(error: ErrorDetails, document: Mapping[str, Any]) -> str:
    """One pydantic error as a message that names the dotted field, the value and the expectation."""
    loc = error["loc"]
    kind = error["type"]
    if not loc:
        return f"the scenario = {_toml(error['input'])}: expected a table of tables, such as [scenario]"
    if loc[0] == "phases":
        return _explain_phases(error, document)
    if loc[0] in ("tension", "after_target") and _is_nested_law(loc[1:3]):
        # The nested law of a law table (a nominal programme's nominal) is read like a [tension] table.
        nested_key = str(loc[2])
        table_document = document.get(str(loc[0]))
        nested = table_document.get(nested_key) if isinstance(table_document, Mapping) else None
        inner = _explain({**error, "loc": ("tension", *loc[3:])}, {"tension": nested} if nested is not None else {})
        return f"{loc[0]}.{nested_key}{inner[len('tension'):]}"
    table_name = str(loc[0])
    if table_name in _VARIANTS and len(loc) >= 2:
        tag, key = str(loc[1]), (str(loc[2]) if len(loc) > 2 else None)
        table = _VARIANTS[table_name][1].get(tag)
    else:
        key = str(loc[1]) if len(loc) > 1 else None
        table = _plain_table(table_name)
    field = f"{table_name}.{key}" if key is not None else table_name

    if kind == "missing":
        if key is None:
            return f"{table_name}: missing table [{table_name}]"
        return f"{field}: missing; expected {_documentation(table.model_fields[key]) if table else 'a value'}"
    if kind == "extra_forbidden":
        return _explain_unknown_key(table_name, key, table)
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        discriminator, variants = _VARIANTS[table_name]
        field = f"{table_name}.{discriminator}"
        if kind == "union_tag_not_found":
            return f"{field}: missing; expected one of {_quoted(variants)}"
        suggestion = _suggestion(error["ctx"]["tag"], variants)
        return _message(document, [field], f"expected one of {_quoted(variants)}{suggestion}")
    if kind == "literal_error" and table is not None and key is not None:
        choices = _choices(table.model_fields[key].annotation)
        return _message(document, [field], f"expected one of {_quoted(choices)}{_suggestion(error['input'], choices)}")
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return _message(document, [field], f"expected a table [{table_name}]")
    if kind == "value_error":
        cause = error["ctx"]["error"]
        if isinstance(cause, _TableError):
            return _message(document, [f"{table_name}.{k}" for k in cause.keys], cause.reason)
        reason = cause.reason if isinstance(cause, UnitError) else str(cause)
        return _message(document, [field], reason)
    return _message(document, [field], _PYDANTIC_REASONS.get(kind, error["msg"]))


def _is_nested_law(tag_and_key: Sequence[Any]) -> bool:
    """Whether ``(law name, key)`` of an error location is a nested law table of that law's form."""
    if len(tag_and_key) < 2:
        return False
    table = _LAW_TABLES.get(str(tag_and_key[0]))
    key = table._form.keys.get(str(tag_and_key[1])) if table is not None else None
    return key is not None and key.law


def _explain_phases(error: ErrorDetails, document: Mapping[str, Any]) -> str:
    """An error inside ``[[phases]]``, named ``phases[i].tension.a``, ``phases[i].ends[j].value``, ..."""
    loc, kind = error["loc"], error["type"]
    if len(loc) < 2 or not isinstance(loc[1], int):
        if kind == "list_type":
            return _message(document, ["phases"], "expected an array of tables [[phases]]")
        return _message(document, ["phases"], _PYDANTIC_REASONS.get(kind, error["msg"]))
    index = loc[1]
    prefix = f"phases[{index}]"
    phase_document = _lookup(document, prefix)
    phase_document = phase_document if isinstance(phase_document, Mapping) else {}
    rest = loc[2:]
    if not rest:
        return _message(document, [prefix], "expected a table with name, [phases.tension] and [[phases.ends]]")
    if rest[0] == "tension" and _is_nested_law(rest[1:3]):
        # The nested law of a law table (a nominal programme's nominal) is itself read like a [tension] table.
        nested_key = str(rest[2])
        tension_document = phase_document.get("tension")
        nested = tension_document.get(nested_key) if isinstance(tension_document, Mapping) else None
        inner = _explain({**error, "loc": ("tension", *rest[3:])}, {"tension": nested} if nested is not None else {})
        return f"{prefix}.tension.{nested_key}{inner[len('tension'):]}"
    if rest[0] == "tension":
        # The law table of a phase is read like the top-level [tension] table.
        inner = _explain({**error, "loc": rest}, {"tension": phase_document.get("tension", _ABSENT)}
                         if "tension" in phase_document else {})
        return f"{prefix}.{inner}".replace("of [tension]", "of [phases.tension]")
    if rest[0] == "ends" and len(rest) >= 2 and isinstance(rest[1], int):
        field = f"{prefix}.ends[{rest[1]}]"
        key = str(rest[2]) if len(rest) > 2 else None
        return _explain_in_table(error, document, field, key, PhaseEndTable)
    return _explain_in_table(error, document, prefix, str(rest[0]), PhaseTable)


def _explain_in_table(error: ErrorDetails, document: Mapping[str, Any], table_field: str, key: str | None,
                      table: type[_Table]) -> str:
    """An error of ``key`` in a table that sits at ``table_field`` (an entry of an array of tables)."""
    kind = error["type"]
    field = f"{table_field}.{key}" if key is not None else table_field
    if kind == "missing":
        return f"{field}: missing; expected {_documentation(table.model_fields[key]) if key else 'a value'}"
    if kind == "extra_forbidden":
        keys = list(table.model_fields)
        return f"{field}: unknown key{_suggestion(key, keys) or f'; the keys are {_quoted(keys)}'}"
    if kind == "literal_error" and key is not None:
        choices = _choices(table.model_fields[key].annotation)
        return _message(document, [field], f"expected one of {_quoted(choices)}{_suggestion(error['input'], choices)}")
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return _message(document, [field], "expected a table")
    if kind == "list_type":
        return _message(document, [field], "expected an array of tables")
    if kind == "value_error":
        cause = error["ctx"]["error"]
        if isinstance(cause, _TableError):
            return _message(document, [f"{table_field}.{k}" for k in cause.keys], cause.reason)
        return _message(document, [field], cause.reason if isinstance(cause, UnitError) else str(cause))
    return _message(document, [field], _PYDANTIC_REASONS.get(kind, error["msg"]))


#: Plain words for the pydantic error types that the tables can produce.
_PYDANTIC_REASONS = {
    "string_type": "expected a string",
    "string_too_short": "expected a non-empty string",
    "bool_type": "expected true or false",
    "int_type": "expected an integer",
    "int_from_float": "expected an integer",
    "greater_than_equal": "expected an integer >= 0",
}


def _explain_unknown_key(table_name: str, key: str | None, table: type[_Table] | None) -> str:
    """``tether.linear_densty: unknown key; did you mean 'linear_density'?``."""
    if key is None:
        tables = list(Scenario.model_fields)
        return f"{table_name}: unknown table{_suggestion(table_name, tables) or f'; the tables are {_quoted(tables)}'}"
    keys = list(table.model_fields) if table is not None else []
    if table_name in _VARIANTS and table is not None:
        discriminator, variants = _VARIANTS[table_name]
        (tag,) = _choices(table.model_fields[discriminator].annotation)
        if any(key in other.model_fields for other in variants.values()):
            return f"{table_name}.{key}: not a key of {discriminator} = {_toml(tag)}; its keys are {_quoted(keys)}"
    hint = _suggestion(key, keys) or f"; the keys of [{table_name}] are {_quoted(keys)}"
    return f"{table_name}.{key}: unknown key{hint}"


def _plain_table(name: str) -> type[_Table] | None:
    """The model of a table that has only one form, or None for an unknown name."""
    info = Scenario.model_fields.get(name)
    annotation = info.annotation if info is not None else None
    # An optional table (``DeployerTable | None``) has the model of its one table form.
    annotation = next((a for a in get_args(annotation) if isinstance(a, type) and issubclass(a, _Table)), annotation)
    return annotation if isinstance(annotation, type) and issubclass(annotation, _Table) else None


def _message(document: Mapping[str, Any], fields: Sequence[str], reason: str) -> str:
    """``"a.b = <value given>: reason"``, or ``"a.b: reason"`` when a field has no value."""
    values = [_lookup(document, field) for field in fields]
    names = ", ".join(fields)
    if any(value is _ABSENT for value in values):
        return f"{names}: {reason}"
    return f"{names} = {', '.join(_toml(value) for value in values)}: {reason}"


def _lookup(document: Mapping[str, Any], dotted: str) -> Any:
    """The raw value at ``table.key`` in the document, or ``_ABSENT``."""
    value: Any = document
    for part in _PATH_PART.findall(dotted):
        if part.startswith("["):
            position = int(part[1:-1])
            if not isinstance(value, Sequence) or isinstance(value, str) or position >= len(value):
                return _ABSENT
            value = value[position]
        elif not isinstance(value, Mapping) or part not in value:
            return _ABSENT
        else:
            value = value[part]
    return value


#: The parts of a field path: ``phases[1].ends[0].value`` -> phases, [1], ends, [0], value.
_PATH_PART = re.compile(r"\[\d+\]|[^.\[\]]+")


def _suggestion(word: object, candidates: Sequence[str] | Mapping[str, Any]) -> str:
    """``"; did you mean 'x'?"`` for the closest candidate (case-insensitive), or ``""``."""
    if not isinstance(word, str):
        return ""
    by_lower = {candidate.lower(): candidate for candidate in candidates}
    matches = difflib.get_close_matches(word.lower(), list(by_lower), n=1)
    return f"; did you mean {by_lower[matches[0]]!r}?" if matches else ""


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


_ERROR_LINE = re.compile(r"at line (\d+)")
_UNQUOTED_QUANTITY = re.compile(r"\s*(?P<key>[\w-]+)\s*=\s*(?P<value>[-+]?[\d.][\w.+-]*\s+[A-Za-z%][^#]*?)\s*(#.*)?")


def _syntax_hint(text: str, message: str) -> str:
    """A hint for the commonest slip, a unit outside quotes (``mass = 6000 kg``)."""
    found = _ERROR_LINE.search(message)
    lines = text.splitlines()
    if found is None or int(found[1]) > len(lines):
        return ""
    unquoted = _UNQUOTED_QUANTITY.fullmatch(lines[int(found[1]) - 1])
    if unquoted is None:
        return ""
    return f"; a value with a unit is a string: {unquoted['key']} = {_toml(unquoted['value'])}"


# --------------------------------------------------------------------------------------------
# A small TOML writer (the tables of a scenario are flat)
# --------------------------------------------------------------------------------------------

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
