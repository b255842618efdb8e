"""Physical parameters of the spacecraft–tether–end-body system.

All values are plain floats in SI units. There are no defaults for physical quantities:
every parameter must be given. A small catalogue of central bodies is provided for
convenience (`CENTRAL_BODIES`), each entry naming its source.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from tethersim.model._layouts import ELLIPTIC_MODEL
from tethersim.model.layout import Layout, LayoutError

__all__ = ["CENTRAL_BODIES", "CentralBody", "Parameters", "ParameterError"]


class ParameterError(ValueError):
    """A physical parameter is impossible (valid in type, but not in physics)."""


@dataclass(frozen=True)
class CentralBody:
    """A central body of the gravitational field.

    Attributes
    ----------
    name : str
        Catalogue name.
    mu : float
        Gravitational parameter [m^3/s^2].
    radius : float
        Equatorial radius [m], used to turn altitudes into radii and to reject orbits
        below the surface.
    """

    name: str
    mu: float
    radius: float


#: Named central bodies. Earth: EGM2008 / WGS-84 values (mu 3.986004418e14 m^3/s^2,
#: equatorial radius 6378.137 km). Moon and Mars: IAU 2015 nominal values.
CENTRAL_BODIES: dict[str, CentralBody] = {
    "earth": CentralBody("earth", mu=3.986004418e14, radius=6378137.0),
    "moon": CentralBody("moon", mu=4.9028e12, radius=1737400.0),
    "mars": CentralBody("mars", mu=4.282837e13, radius=3396200.0),
}


@dataclass(frozen=True)
class Parameters:
    """Physical parameters of the planar model (docs/model.md, section 1).

    Parameters
    ----------
    m1_0 : float
        Initial spacecraft mass, including the stored tether [kg].
    m2 : float
        End-body mass [kg].
    rho : float
        Tether linear density [kg/m]; ``0`` is a massless tether.
    Ix, Iy, Iz : float
        Spacecraft principal moments of inertia [kg m^2]; ``z`` is the orbit normal.
    Delta : float
        Distance from the spacecraft centre of mass O1 to the tether exit point A [m].
    mu : float
        Gravitational parameter of the central body [m^3/s^2].

    Raises
    ------
    ParameterError
        If a value is not finite or is physically impossible (non-positive masses,
        negative density or arm, ``Iz <= 0``, inertias that violate the triangle
        inequality, non-positive ``mu``).
    """

    m1_0: float
    m2: float
    rho: float
    Ix: float
    Iy: float
    Iz: float
    Delta: float
    mu: float

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"{field.name} = {value!r}: expected a real number")
            if not math.isfinite(value):
                raise ParameterError(f"{field.name} = {value!r}: must be finite")
            object.__setattr__(self, field.name, float(value))
        checks = [
            (self.m1_0 > 0.0, "m1_0", self.m1_0, "kg", "the spacecraft mass must be positive"),
            (self.m2 > 0.0, "m2", self.m2, "kg", "the end-body mass must be positive"),
            (self.rho >= 0.0, "rho", self.rho, "kg/m", "the tether density cannot be negative"),
            (self.Iz > 0.0, "Iz", self.Iz, "kg m^2", "Iz must be positive"),
            (self.Ix > 0.0, "Ix", self.Ix, "kg m^2", "Ix must be positive"),
            (self.Iy > 0.0, "Iy", self.Iy, "kg m^2", "Iy must be positive"),
            (self.Delta >= 0.0, "Delta", self.Delta, "m", "the exit-point arm cannot be negative"),
            (self.mu > 0.0, "mu", self.mu, "m^3/s^2", "the gravitational parameter must be positive"),
        ]
        for ok, name, value, unit, reason in checks:
            if not ok:
                raise ParameterError(f"{name} = {value!r} {unit}: {reason}")
        ix, iy, iz = self.Ix, self.Iy, self.Iz
        if ix + iy < iz or iy + iz < ix or iz + ix < iy:
            raise ParameterError(
                f"Ix, Iy, Iz = {ix!r}, {iy!r}, {iz!r} kg m^2: principal moments of a rigid "
                "body must satisfy the triangle inequality (each at most the sum of the other two)"
            )

    @property
    def total_mass(self) -> float:
        """Total system mass ``m = m1_0 + m2`` [kg] (constant)."""
        return self.m1_0 + self.m2

    def max_length(self) -> float:
        """Tether length at which the stored tether would run out, ``m1_0 / rho`` [m]."""
        return math.inf if self.rho == 0.0 else self.m1_0 / self.rho

    def as_tuple(self) -> tuple[float, ...]:
        """Values in the order of the elliptic model block of the generated code
        (:data:`tethersim.model._layouts.ELLIPTIC_MODEL`: ``m1_0, m2, rho, Ix, Iy, Iz, Delta, mu``)."""
        return tuple(getattr(self, name) for name in ELLIPTIC_MODEL.names)

    def block(self, layout: Layout, extra: Mapping[str, Any] | None = None) -> tuple[Any, ...]:
        """The values of a model-parameter block, by name: the parameters, and ``extra`` for
        the names that are not parameters (``{"omega": ...}`` for the circular block; floats
        or arrays).

        Raises
        ------
        LayoutError
            If a name of the layout is neither a parameter nor in ``extra``.
        """
        extra = extra or {}
        own = {f.name for f in fields(self)}
        values = []
        for name in layout.names:
            if name in extra:
                values.append(extra[name])
            elif name in own:
                values.append(getattr(self, name))
            else:
                raise LayoutError(f"the model block needs {name!r}, which is not a parameter; give it in extra")
        return tuple(values)

    #: Names and units (UDUNITS) in the order of :meth:`as_tuple`.
    names = ELLIPTIC_MODEL.names
    units = ELLIPTIC_MODEL.units
