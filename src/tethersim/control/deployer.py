"""The deployer: a brake that holds the tension a law asks for between two limits.

A deployer of the YES2 kind can only brake the tether as it leaves the spacecraft. Its
tension at the exit is the passive friction of the mechanism plus what its brake adds, from
nothing to the strongest braking it can apply::

    P_floor_exit = floor_tension + floor_rate_coefficient * l_dot^2   (spool friction)
    P_ceiling_exit = P_floor_exit + maximum_braking

(The brake adds to the friction rather than capping the total: a friction that grows with the
rate can exceed any fixed cap, and a brake cannot make the friction smaller.)

A law's demand is held to ``[P_floor_exit, P_ceiling_exit]``; each time the demand leaves or
re-enters that interval is a located event of the run (``deployer_floor``,
``deployer_ceiling``, ``deployer_release``).

Exit tension and Lagrangian tension (docs/model.md, section 6): the paid-out tether is accelerated
from rest to ``l_dot`` at the exit, so the ``P`` of the Lagrangian length equation is the
exit tension minus the momentum flux ``rho l_dot^2 / 2`` (:func:`momentum_flux`). The
deployer's limits are exit tensions by definition; whether a *law* gives the exit or the
Lagrangian tension is the problem's ``tension_reference``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from tethersim.model.layout import Layout, check_declared_units, field_layout, quantity

__all__ = ["Deployer", "DeployerError", "momentum_flux"]


class DeployerError(ValueError):
    """Impossible deployer limits."""


def momentum_flux(rho: Any, l_dot: Any) -> Any:
    """``rho l_dot^2 / 2`` [N]: exit tension minus the Lagrangian tension ``P`` (docs/model.md, section 6).

    Parameters
    ----------
    rho : tether linear density [kg/m] (or ``rho_bar`` in the dimensionless form)
    l_dot : deployment rate [m/s] (or ``lam'``)

    Works on floats, numpy arrays and heyoka expressions.
    """
    return 0.5 * rho * l_dot * l_dot


@dataclass(frozen=True)
class Deployer:
    """Limits of a brake-only deployer, as exit tensions.

    Parameters
    ----------
    floor_tension : float
        Passive friction at rest [N]; must be positive (a real mechanism has friction, and
        a positive floor keeps the rigid-tether model in its domain: the tension never
        reaches zero).
    floor_rate_coefficient : float
        Growth of the friction with the square of the deployment rate [N s^2/m^2] (0 for
        a constant friction).
    maximum_braking : float
        Strongest braking the brake adds to the friction [N]; positive.
    """

    floor_tension: float = quantity("N")
    floor_rate_coefficient: float = quantity("N s2 m-2")
    maximum_braking: float = quantity("N")

    @classmethod
    def layout(cls) -> Layout:
        """Names, order and units of the deployer's values (its fields)."""
        return field_layout(cls)

    def values(self) -> tuple[float, ...]:
        """Numeric values in the order of :meth:`layout`."""
        return tuple(getattr(self, name) for name in self.layout().names)

    def __post_init__(self) -> None:
        for name in self.layout().names:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise DeployerError(f"deployer.{name} = {value!r}: expected a finite number")
            object.__setattr__(self, name, float(value))
        if self.floor_tension <= 0.0:
            raise DeployerError(f"deployer.floor_tension = {self.floor_tension!r} N: must be positive")
        if self.floor_rate_coefficient < 0.0:
            raise DeployerError(
                f"deployer.floor_rate_coefficient = {self.floor_rate_coefficient!r} N s2 m-2: must be at least 0")
        if self.maximum_braking <= 0.0:
            raise DeployerError(f"deployer.maximum_braking = {self.maximum_braking!r} N: must be positive")

    def floor(self, l_dot: Any) -> Any:
        """Passive floor of the exit tension [N] at deployment rate ``l_dot`` [m/s]."""
        return self.floor_tension + self.floor_rate_coefficient * l_dot * l_dot

    def ceiling(self, l_dot: Any) -> Any:
        """Strongest exit tension [N] at deployment rate ``l_dot`` [m/s]: the floor plus the braking."""
        return self.floor(l_dot) + self.maximum_braking


check_declared_units(Deployer)
