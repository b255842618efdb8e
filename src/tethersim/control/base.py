"""The base classes of the control laws, and what a law declares about itself.

A tension law is a frozen dataclass deriving from :class:`TensionLaw`, a controller one
deriving from :class:`AttitudeControl`; each is registered by name in
:mod:`tethersim.control.registry` (``@register_law``, ``@register_controller``). Everything
that lists laws (the scenario tables, ``tethersim info``, the provenance of a result, the
integrator's variable scales, the registry-driven tests) asks the class itself, through the
hooks defined here, so that a new law is one file and its registry entry (docs/laws.md):

- :meth:`TensionLaw.scenario_form`: how a scenario file writes the law. A law whose fields
  are all floats with units (:func:`~tethersim.model.layout.quantity`) gets its table
  automatically; any other declares a :class:`ScenarioForm` (keys of plain kinds: quantities,
  words, a file, a nested law), or ``None`` to stay out of scenario files.
- :meth:`TensionLaw.length_scales`: the lengths [m] the run's length scale must cover
  (default: its values in ``m``).
- :meth:`TensionLaw.provenance`: what a result records of the law (default: its values
  with their units).
- :meth:`TensionLaw.info`: its line in ``tethersim info``.
- :meth:`TensionLaw.example`: a short run, for ``tests/control/test_registry.py``.

This module imports no other module of :mod:`tethersim.control`: a law's own file imports
it and the registry, and nothing imports a law back (no import circle).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from tethersim.model.layout import Layout, LayoutUnits, check_declared_units, field_layout

__all__ = [
    "AttitudeControl",
    "AttitudeError",
    "LawContext",
    "LawError",
    "ScenarioForm",
    "ScenarioKey",
    "TensionLaw",
]


@dataclass(frozen=True)
class ScenarioKey:
    """One key of a law's scenario table, in terms the scenario layer turns into a check.

    Exactly one kind: a quantity (``unit`` given), a word (``choices`` given), a file
    (``path``), a nested law table (``law``) or, with none of these, a non-empty text.

    Attributes
    ----------
    meaning : str
        What the value is (for messages and the comments of rendered TOML).
    unit : str or None
        UDUNITS unit of a quantity: the file may give any unit of the same dimension.
    choices : tuple of str
        The allowed words.
    path : bool
        A file, relative to the scenario file; the law's builder gets the resolved path.
    law : bool
        A nested law table (any law of the scenario forms that has no nested law itself);
        the builder gets the built law.
    optional : bool
        May be left out: the builder then gets ``None``.
    """

    meaning: str
    unit: str | None = None
    choices: tuple[str, ...] = ()
    path: bool = False
    law: bool = False
    optional: bool = False


@dataclass(frozen=True)
class ScenarioForm:
    """How a scenario file writes a law: ``law = "<name>"`` and the keys of its table.

    Attributes
    ----------
    name : str
        The value of ``law`` (several classes may share one form: ``tabulated`` builds a
        tension or a length history).
    meaning : str
        What the law does, the description of the ``law`` key.
    doc : str
        The table's documentation.
    keys : mapping of str to ScenarioKey
        The other keys, in order.
    build : callable
        ``build(**values)``: the law from the keys' values (quantities as SI floats, paths
        resolved, nested laws built, ``None`` for an optional key left out).
    errors : tuple of exception types
        What ``build`` raises for impossible values. A message that starts with
        ``"<law>.<key> = "`` is reported on that key, any other on ``error_key``.
    error_key : str
        The key blamed for an error that names no key.
    phases_only : str
        If not empty: the law may only be in a ``[[phases]]`` entry, for this reason.
    lagrangian_only : str
        If not empty: the law needs ``tether.tension_reference = "lagrangian"``, for this reason.
    automatic : bool
        Made from the fields of a class (:meth:`TensionLaw.scenario_form`); such names are
        listed in the description of ``law``.
    """

    name: str
    meaning: str
    doc: str
    keys: Mapping[str, ScenarioKey]
    build: Callable[..., Any]
    errors: tuple[type[Exception], ...] = ()
    error_key: str = "law"
    phases_only: str = ""
    lagrangian_only: str = ""
    automatic: bool = False

    @property
    def nests_a_law(self) -> bool:
        """Whether a key of the form is a nested law table."""
        return any(key.law for key in self.keys.values())


class LawError(ValueError):
    """A tension law was given impossible values."""


@dataclass(frozen=True)
class LawContext:
    """Quantities of the system that a law may use, as expressions of the current namespace.

    Attributes
    ----------
    t : time since the start of the run [s] (``tau = omega t`` in the dimensionless form)
    l, l_dot : deployed length [m] and its rate [m/s]
    m_star : reduced mass of the tether system, ``I_C / l^2`` [kg]
    omega : reference orbital rate [rad/s] (circular rate, or mean motion of the initial orbit)
    phi, phi_dot : tether angle to the local vertical [rad] and its rate in the orbital frame [rad/s]
    phase_time : time since the start of the problem's current phase [s], in the unit of ``t``
        (the pieces of a piecewise law share their phase's; ``None`` outside a run, so that a
        law that needs it fails loudly)
    """

    t: Any
    l: Any
    l_dot: Any
    m_star: Any
    omega: Any
    phi: Any = 0.0
    phi_dot: Any = 0.0
    phase_time: Any = None


class TensionLaw:
    """Base of the built-in laws. Subclasses are frozen dataclasses of SI floats, each field
    declared with its unit (``rate: float = quantity("m s-1")``, UDUNITS), which is checked
    when the class is defined."""

    #: Registered name used in scenario files.
    name: ClassVar[str]
    #: ``"tension"`` (the law gives P) or ``"length"`` (the law gives l_ddot).
    kind: ClassVar[str] = "tension"
    #: Units of the values (UDUNITS), in field order: those of :meth:`layout`.
    units = LayoutUnits()
    #: Whether the law can run on the compiled engine.
    compiled: ClassVar[bool] = True
    #: Whether the tension can change sign during a run (a constant cannot: it is checked
    #: once at the start, and no slack event is armed for it).
    can_change_sign: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        check_declared_units(cls)

    @classmethod
    def layout(cls) -> Layout:
        """Names, order and units of the law's values: its fields that carry a unit (the
        runtime parameters of the engine, in this order)."""
        return field_layout(cls)

    def values(self) -> tuple[float, ...]:
        """Numeric values of the law, in the order of :meth:`layout` (the runtime parameters of the engine)."""
        return tuple(float(getattr(self, name)) for name in self.layout().names)

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        """Names of the law's values, in order."""
        return cls.layout().names

    def __post_init__(self) -> None:
        for name in self.layout().names:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise LawError(f"{self.name}.{name} = {value!r}: expected a real number")
            if not math.isfinite(value):
                raise LawError(f"{self.name}.{name} = {value!r}: must be finite")
            object.__setattr__(self, name, float(value))

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        """Tension [N] (``kind == "tension"``) or ``l_ddot`` [m/s^2] (``kind == "length"``)."""
        raise NotImplementedError

    @classmethod
    def scenario_form(cls) -> ScenarioForm | None:
        """How a scenario file writes the law, or ``None`` if it cannot.

        The default: a law whose fields are all floats with a unit is written
        ``law = "<name>"`` with one key per field, in the field's unit; a law with another
        field (a function, a table) cannot be written unless it overrides this.
        """
        if not dataclasses.is_dataclass(cls) or not getattr(cls, "name", None):
            return None
        if any("unit" not in f.metadata for f in dataclasses.fields(cls) if f.init):
            return None
        keys = {name: ScenarioKey(meaning=f"parameter {name} of the {cls.name!r} law", unit=unit)
                for name, unit in zip(cls.parameter_names(), cls.units, strict=True)}
        return ScenarioForm(name=cls.name, meaning="tension law or length programme", doc=cls.__doc__ or "",
                            keys=keys, build=cls, errors=(LawError,), automatic=True)

    def length_scales(self) -> tuple[float, ...]:
        """Lengths [m] of the law that the run's length scale must cover (the integrator scales
        lengths by the largest length of the problem): by default the values in ``m``."""
        return tuple(value for value, unit in zip(self.values(), self.units) if unit == "m")

    def provenance(self) -> dict[str, Any]:
        """What a result records of the law (JSON-able): by default each value with its unit,
        ``{name: {"value": v, "units": u}}``."""
        return {name: {"value": value, "units": unit}
                for name, value, unit in zip(self.parameter_names(), self.values(), self.units)}

    @classmethod
    def info(cls) -> str:
        """The law's entry in ``tethersim info``: name, kind and the keys of its scenario table
        (or its values, for a law that a scenario cannot write)."""
        form = cls.scenario_form()
        if form is not None:
            keys = [f"{name} [{key.unit}]" if key.unit is not None else
                    f"{name} ({' | '.join(key.choices)})" if key.choices else name
                    for name, key in form.keys.items()]
            named = form.name if form.name == cls.name else f"{form.name} -> {cls.name}"
            return f"{named} ({cls.kind}: {', '.join(keys)})"
        values = ", ".join(f"{p} [{u}]" for p, u in zip(cls.parameter_names(), cls.units))
        return f"{cls.name} ({cls.kind}: {values or 'Python API'}; not in scenario files)"

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """A short, physically sensible run of the law, for the test that covers every registered
        law (``tests/control/test_registry.py``); each law defines its own.

        Parameters
        ----------
        omega : float
            Orbital rate of the test system [rad/s].
        m_star : float
            Reduced mass of the test system with a short tether [kg]: the scale of a tension
            ``m_star omega^2 l``.

        Returns
        -------
        dict
            ``law`` (an instance of exactly this class), the initial ``l`` [m], ``l_dot`` [m/s]
            (the rate a length programme requires), ``phi`` [rad] and ``phi_dot`` [rad/s], and
            the ``duration`` [s] of a run in which the law never asks for a negative tension.
        """
        raise NotImplementedError(f"{cls.__name__} has no example: define the classmethod example(cls, *, omega, "
                                  "m_star) in its class (see TensionLaw.example)")


class AttitudeError(ValueError):
    """Impossible controller values."""


class AttitudeControl:
    """Base of the controllers: frozen dataclasses of SI floats, each field declared with its
    unit (``torque: float = quantity("N m")``, UDUNITS), checked when the class is defined."""

    name: ClassVar[str]
    #: Units of the values (UDUNITS), in field order: those of :meth:`layout`.
    units = LayoutUnits()
    #: The controller's modes: runtime parameters that the driver changes at located events,
    #: after its values, with their units.
    modes: ClassVar[Layout] = Layout((), ())

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        check_declared_units(cls)

    @classmethod
    def layout(cls) -> Layout:
        """Names, order and units of the controller's values (its fields)."""
        return field_layout(cls)

    def __post_init__(self) -> None:
        for name in self.layout().names:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise AttitudeError(f"{self.name}.{name} = {value!r}: expected a finite number")
            object.__setattr__(self, name, float(value))

    def values(self) -> tuple[float, ...]:
        """Numeric values in the order of :meth:`layout`."""
        return tuple(float(getattr(self, name)) for name in self.layout().names)

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        """Names of the controller's values, in order."""
        return cls.layout().names

    @classmethod
    def info(cls) -> str:
        """The controller's entry in ``tethersim info``: its name and values with their units."""
        return f"{cls.name} ({', '.join(f'{p} [{u}]' for p, u in zip(cls.parameter_names(), cls.units))})"

    @classmethod
    def example(cls, *, omega: float, inertia: float) -> "AttitudeControl":
        """A controller that holds the test system's spacecraft, for the test that covers every
        registered controller (``tests/control/test_registry.py``); each controller defines its own.

        ``omega`` [rad/s] is the orbital rate and ``inertia`` [kg m^2] the spacecraft's moment of
        inertia ``Iz``; the controller must hold the body against the tension moment of a
        tether of a few km.
        """
        raise NotImplementedError(f"{cls.__name__} has no example: define the classmethod example(cls, *, omega, "
                                  "inertia) in its class (see AttitudeControl.example)")
