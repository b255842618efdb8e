"""Named layouts of vectors: which component is which, in what order and in what unit.

The engines pass the state and the runtime parameters as flat vectors. A :class:`Layout`
names their components once, so that code reads and writes them by name
(``state[layout.index("l_dot")]``) rather than by a position written by hand. The layouts of
the state and of the model parameters of each form are generated with the equations
(``tethersim/model/_layouts.py``, from :mod:`tethersim.symbolic`); those of the laws, the
controllers and the deployer are their dataclass fields, each declared with its unit
(:func:`quantity`); :class:`tethersim.integrate.system.PhaseSystem` concatenates them into
the layout of its runtime parameters.

Units are UDUNITS text (:mod:`tethersim.model.dimensions`), the spelling results carry.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from tethersim.model.dimensions import UnitSpellingError, canonical

__all__ = ["Layout", "LayoutError", "LayoutUnits", "check_declared_units", "field_layout", "quantity"]


class LayoutError(LookupError):
    """A name that a layout does not have, or a vector that does not fit it."""


@dataclass(frozen=True)
class Layout:
    """Names, order and units of the components of a vector.

    Parameters
    ----------
    names : tuple of str
        The components, in order; unique.
    units : tuple of str
        The unit of each component (UDUNITS, canonical spelling; ``"1"`` for a pure number).
    parts : tuple of (str, int, int)
        Named contiguous parts ``(name, start, stop)``, e.g. the tether part of the elliptic state.
    quantities : tuple of str
        The physical quantity each component stands for, where it is not its name (the
        dimensionless ``lam`` stands for ``l``); empty: the names themselves.

    Raises
    ------
    LayoutError
        If names or quantities repeat, the tuples differ in length or a part leaves the layout.
    tethersim.model.dimensions.UnitSpellingError
        If a unit is not canonical UDUNITS.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    parts: tuple[tuple[str, int, int], ...] = ()
    quantities: tuple[str, ...] = ()
    _index: dict[str, int] = field(init=False, repr=False, compare=False)
    _quantity_index: dict[str, int] = field(init=False, repr=False, compare=False)
    _parts: dict[str, Layout] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        names, units = tuple(self.names), tuple(self.units)
        quantities = tuple(self.quantities) or names
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "units", units)
        object.__setattr__(self, "quantities", quantities)
        object.__setattr__(self, "parts", tuple((str(p), int(a), int(b)) for p, a, b in self.parts))
        if len(units) != len(names) or len(quantities) != len(names):
            raise LayoutError(f"layout {names}: {len(names)} names, {len(units)} units and {len(quantities)} quantities")
        for label, items in (("name", names), ("quantity", quantities)):
            repeated = sorted({n for n in items if items.count(n) > 1})
            if repeated:
                raise LayoutError(f"layout {names}: the {label} {', '.join(map(repr, repeated))} appears more than once")
        for name, unit in zip(names, units):
            try:
                spelled = canonical(unit)
            except UnitSpellingError as exc:
                raise UnitSpellingError(f"component {name!r}: {exc}") from None
            if spelled != unit:
                raise UnitSpellingError(f"component {name!r}: unit {unit!r} is spelled {spelled!r} in UDUNITS")
        part_names = [p for p, _, _ in self.parts]
        for part, start, stop in self.parts:
            if part_names.count(part) > 1 or not 0 <= start <= stop <= len(names):
                raise LayoutError(f"layout {names}: part {part!r} [{start}:{stop}] is repeated or outside the layout")
        object.__setattr__(self, "_index", {name: i for i, name in enumerate(names)})
        object.__setattr__(self, "_quantity_index", {q: i for i, q in enumerate(quantities)})
        object.__setattr__(self, "_parts", {})

    # -- lookups --------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def index(self, name: str) -> int:
        """Position of the component ``name``."""
        try:
            return self._index[name]
        except KeyError:
            raise LayoutError(f"no component {name!r} in the layout ({', '.join(self.names)})") from None

    def quantity_index(self, quantity: str) -> int:
        """Position of the component that stands for ``quantity`` (``"l"`` is ``lam`` in the
        dimensionless form, ``l`` elsewhere)."""
        try:
            return self._quantity_index[quantity]
        except KeyError:
            raise LayoutError(f"no component stands for {quantity!r} in the layout "
                              f"({', '.join(self.quantities)})") from None

    def unit(self, name: str) -> str:
        """Unit of the component ``name``."""
        return self.units[self.index(name)]

    @property
    def indices(self) -> dict[str, int]:
        """``{name: position}`` (a copy)."""
        return dict(self._index)

    def slice(self, part: str) -> slice:
        """The positions of a named part."""
        for name, start, stop in self.parts:
            if name == part:
                return slice(start, stop)
        raise LayoutError(f"no part {part!r} in the layout (parts: {', '.join(p for p, _, _ in self.parts) or 'none'})")

    def part(self, part: str) -> Layout:
        """The layout of a named part (its own parts dropped; made once per layout and part)."""
        made = self._parts.get(part)
        if made is None:
            s = self.slice(part)
            made = self._parts[part] = Layout(self.names[s], self.units[s], quantities=self.quantities[s])
        return made

    def block(self, part: str, separator: str = ".") -> Layout:
        """A block of a concatenated layout (:meth:`concatenate`), named as in its own layout."""
        s = self.slice(part)
        prefix = f"{part}{separator}"
        inner = [(p[len(prefix):], a - s.start, b - s.start) for p, a, b in self.parts if p.startswith(prefix)]
        return Layout(tuple(n.removeprefix(prefix) for n in self.names[s]), self.units[s], tuple(inner),
                      tuple(q.removeprefix(prefix) for q in self.quantities[s]))

    # -- vectors --------------------------------------------------------------------

    def values(self, vector: Sequence[Any]) -> dict[str, Any]:
        """``{name: component}`` of a vector of this layout."""
        if len(vector) != len(self.names):
            raise LayoutError(f"a vector of {len(vector)} components for a layout of {len(self.names)} "
                              f"({', '.join(self.names)})")
        return dict(zip(self.names, vector))

    def vector(self, values: Mapping[str, Any]) -> list[Any]:
        """The components of ``values`` in the order of the layout; every name, and no other."""
        missing = [name for name in self.names if name not in values]
        unknown = [name for name in values if name not in self._index]
        if missing or unknown:
            raise LayoutError(f"values do not fit the layout ({', '.join(self.names)}): "
                              f"missing {missing or 'none'}, unknown {unknown or 'none'}")
        return [values[name] for name in self.names]

    # -- building -------------------------------------------------------------------

    @classmethod
    def concatenate(cls, blocks: Mapping[str, Layout], separator: str = ".") -> Layout:
        """Blocks one after the other: components ``"<block>.<name>"``, one part per block
        (and ``"<block>.<part>"`` for the parts of each block)."""
        names: list[str] = []
        units: list[str] = []
        quantities: list[str] = []
        parts: list[tuple[str, int, int]] = []
        for block, layout in blocks.items():
            start = len(names)
            names += [f"{block}{separator}{n}" for n in layout.names]
            quantities += [f"{block}{separator}{q}" for q in layout.quantities]
            units += layout.units
            parts.append((block, start, len(names)))
            parts += [(f"{block}{separator}{p}", start + a, start + b) for p, a, b in layout.parts]
        return cls(tuple(names), tuple(units), tuple(parts), tuple(quantities))


def quantity(unit: str, **kwargs: Any) -> Any:
    """A dataclass field that holds a physical value in ``unit`` (UDUNITS, e.g. ``"m s-1"``).

    Used in the fields of laws, controllers and the deployer (``rate: float = quantity("m s-1")``):
    the field's unit is its metadata, from which the integrator scales it in the
    dimensionless form and the scenario layer reads it from a file.
    """
    return field(metadata={"unit": unit}, **kwargs)


def _checked_unit(owner: str, name: str, unit: object) -> str:
    """``unit`` if it is canonical UDUNITS, else :class:`UnitSpellingError` naming ``owner.name``."""
    try:
        if not isinstance(unit, str):  # the message canonical() gives, for any declared object
            raise UnitSpellingError(f"unit {unit!r}: expected a string")
        spelled = canonical(unit)
    except UnitSpellingError as exc:
        raise UnitSpellingError(f"{owner}.{name}: {exc}") from None
    if spelled != unit:
        raise UnitSpellingError(f"{owner}.{name}: unit {unit!r} is spelled {spelled!r} in UDUNITS")
    return spelled


def check_declared_units(cls: type) -> None:
    """Check the units of the fields a class declares: as the class is defined (from
    ``__init_subclass__``, before the dataclass decorator turns the declarations into fields)
    or after it is made a dataclass.

    Every field declared ``float`` must carry a unit (:func:`quantity`), and every unit must
    be canonical UDUNITS. Raises :class:`UnitSpellingError` naming the class, the field and the unit.
    """
    annotations = cls.__dict__.get("__annotations__", {})
    processed = cls.__dict__.get("__dataclass_fields__", {})
    for name, annotation in annotations.items():
        text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", repr(annotation))
        if text.startswith(("ClassVar", "typing.ClassVar")):
            continue
        declared = processed.get(name, cls.__dict__.get(name))
        if isinstance(declared, dataclasses.Field) and "unit" in declared.metadata:
            _checked_unit(cls.__name__, name, declared.metadata["unit"])
        elif text == "float":
            raise UnitSpellingError(f"{cls.__name__}.{name}: a float field needs a unit; declare it as "
                                    f"'{name}: float = quantity(\"<UDUNITS unit>\")'")


#: The layouts :func:`field_layout` has made, by class (a class's fields do not change).
_FIELD_LAYOUTS: dict[type, Layout] = {}


def field_layout(cls: type) -> Layout:
    """The layout of a dataclass's fields that carry a unit, in field order.

    Raises :class:`UnitSpellingError` naming the class, the field and the unit if a unit is
    not canonical UDUNITS.
    """
    layout = _FIELD_LAYOUTS.get(cls)
    if layout is None:
        chosen = [f for f in dataclasses.fields(cls) if "unit" in f.metadata]
        units = tuple(_checked_unit(cls.__name__, f.name, f.metadata["unit"]) for f in chosen)
        layout = _FIELD_LAYOUTS[cls] = Layout(tuple(f.name for f in chosen), units)
    return layout


class _LaidOut(Protocol):
    """A class with a :meth:`layout` (a law, a controller, the deployer)."""

    @classmethod
    def layout(cls) -> Layout: ...


class LayoutUnits:
    """A class attribute ``units``: the units of the class's :meth:`layout`, in field order
    (for code that reads a law's or a controller's units beside its ``parameter_names()``)."""

    def __get__(self, instance: object, owner: type[_LaidOut]) -> tuple[str, ...]:
        return owner.layout().units
