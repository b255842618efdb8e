"""Attitude control of the spacecraft: a torque on the body about its centre of mass.

The torque ``M_c`` [N m] (positive about the orbit normal +z) enters the equations as a
generalised force of the Lagrangian (``Q_theta = Q_phi = Q_alpha = M_c``, see
:mod:`tethersim.symbolic.lagrangian`); the equations stay derived from one source. Both
controllers act on the angle of the body axis to the local vertical, ``beta = phi + alpha``,
and its rate in the orbital frame ``beta_dot = phi_dot + alpha_dot``.

``pd``
    ``M_c = -Kp (beta - beta_ref) - Kd beta_dot``, held to ``|M_c| <= maximum_torque``;
    the start and end of saturation are located events.
``thrusters``
    On/off thrusters with a dead band and hysteresis on the switching function
    ``s = beta - beta_ref + rate_gain beta_dot``: they fire with ``M_c = -torque sign(s)``
    when ``|s|`` reaches ``on_angle`` and stop when ``|s|`` falls back to ``off_angle``
    (``0 <= off_angle < on_angle``). Every switch is a located event.

The run integrates the angular impulse ``H_c = int M_c dt`` [N m s] (by which the first
integral ``K`` changes) and the impulse used ``int |M_c| dt`` [N m s] (what the actuators
spend; for thrusters of arm ``d`` the propellant impulse is this over ``d``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from tethersim.control.base import AttitudeControl, AttitudeError
from tethersim.control.registry import ATTITUDE_CONTROLLERS, register_controller
from tethersim.model.layout import Layout, quantity

__all__ = ["ATTITUDE_CONTROLLERS", "AttitudeControl", "AttitudeError", "PDAttitudeControl", "ThrusterAttitudeControl"]


@register_controller
@dataclass(frozen=True)
class PDAttitudeControl(AttitudeControl):
    """Proportional-derivative torque with a limit.

    Parameters
    ----------
    proportional_gain : float
        ``Kp`` [N m/rad], positive.
    derivative_gain : float
        ``Kd`` [N m s/rad], at least 0.
    maximum_torque : float
        Torque limit [N m], positive.
    reference_angle : float
        ``beta_ref`` [rad], the commanded angle of the body axis to the local vertical.
    """

    proportional_gain: float = quantity("N m rad-1")
    derivative_gain: float = quantity("N m s rad-1")
    maximum_torque: float = quantity("N m")
    reference_angle: float = quantity("rad")
    name: ClassVar[str] = "pd"
    #: 1 in the linear range (0 when saturated), the held torque when saturated, and the sign
    #: of the torque (for ``|M_c|``).
    modes: ClassVar[Layout] = Layout(("w_linear", "saturated_torque", "torque_sign"), ("1", "N m", "1"))

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.proportional_gain <= 0.0:
            raise AttitudeError(f"pd.proportional_gain = {self.proportional_gain!r} N m/rad: must be positive")
        if self.derivative_gain < 0.0:
            raise AttitudeError(f"pd.derivative_gain = {self.derivative_gain!r} N m s/rad: must be at least 0")
        if self.maximum_torque <= 0.0:
            raise AttitudeError(f"pd.maximum_torque = {self.maximum_torque!r} N m: must be positive")

    @staticmethod
    def command(beta: Any, beta_dot: Any, values: Any) -> Any:
        """Unlimited torque command [N m]."""
        kp, kd, _, beta_ref = values[:4]
        return -kp * (beta - beta_ref) - kd * beta_dot

    @classmethod
    def example(cls, *, omega: float, inertia: float) -> "PDAttitudeControl":
        """Critically damped at 10 times the orbital rate, saturated beyond 0.05 rad of error."""
        natural = 10 * omega  # rad/s
        return cls(proportional_gain=inertia * natural**2, derivative_gain=2 * inertia * natural,
                   maximum_torque=inertia * natural**2 * 0.05, reference_angle=0.0)  # rad, rad


@register_controller
@dataclass(frozen=True)
class ThrusterAttitudeControl(AttitudeControl):
    """On/off thrusters with a dead band and hysteresis.

    Parameters
    ----------
    torque : float
        Torque of a firing thruster pair [N m], positive.
    on_angle : float
        Half-width of the dead band [rad]: firing starts when ``|s|`` reaches it.
    off_angle : float
        Firing stops when ``|s|`` falls back to it [rad]; ``0 <= off_angle < on_angle``.
    rate_gain : float
        Rate weighting of the switching function [s], at least 0 (0: angle only).
    reference_angle : float
        ``beta_ref`` [rad].
    """

    torque: float = quantity("N m")
    on_angle: float = quantity("rad")
    off_angle: float = quantity("rad")
    rate_gain: float = quantity("s")
    reference_angle: float = quantity("rad")
    name: ClassVar[str] = "thrusters"
    #: -1, 0 or +1 times the torque, and its absolute value.
    modes: ClassVar[Layout] = Layout(("firing", "firing_abs"), ("1", "1"))

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.torque <= 0.0:
            raise AttitudeError(f"thrusters.torque = {self.torque!r} N m: must be positive")
        if not 0.0 <= self.off_angle < self.on_angle:
            raise AttitudeError(
                f"thrusters.off_angle = {self.off_angle!r} rad: must be at least 0 and below on_angle "
                f"({self.on_angle!r} rad)")
        if self.rate_gain < 0.0:
            raise AttitudeError(f"thrusters.rate_gain = {self.rate_gain!r} s: must be at least 0")

    @staticmethod
    def switching(beta: Any, beta_dot: Any, values: Any) -> Any:
        """Switching function ``s = beta - beta_ref + rate_gain beta_dot`` [rad]."""
        _, _, _, rate_gain, beta_ref = values[:5]
        return beta - beta_ref + rate_gain * beta_dot

    @classmethod
    def example(cls, *, omega: float, inertia: float) -> "ThrusterAttitudeControl":
        """The torque that turns the body by 0.1 rad at 10 times the orbital rate, a dead band of
        1 deg with 0.5 deg of hysteresis, the rate weighted over twice the turn's time scale."""
        natural = 10 * omega  # rad/s
        return cls(torque=inertia * natural**2 * 0.1, on_angle=math.radians(1.0), off_angle=math.radians(0.5),  # rad
                   rate_gain=2 / natural, reference_angle=0.0)  # rad
