"""The ``paper`` formulation: equations (21) of Aslanov & Stratilatov (2008) as printed.

This is the one place where equations are typed by hand, so that the paper's results can
be reproduced with its errors. The OCR of the paper is decoded and the dimensionally
impossible typesetting slips are repaired as docs/model.md (section 4) lists:

- in ``phi_ddot`` the Coriolis term carries ``1 / (m_star l^2)`` and a minus sign;
- in the length equation (20) the leading ``1/m_1`` is the reduced mass ``m_l``.

The three *physical* errors of the printed model are kept on purpose:

1. body gravity gradient ``cos^2(alpha)`` instead of ``cos^2(phi + alpha)``;
2. tension moment ``-P Delta sin(alpha - phi)`` instead of ``-P Delta sin(alpha)``;
3. the coefficient of ``dI_C/dl [...]`` in the length equation is 1 instead of 1/2.

The function works on any namespace ``ns`` that provides ``sin`` and ``cos`` (``math``,
``numpy``, ``heyoka``, ``sympy``), so that one transcription serves both integration
engines and the symbolic tests. Circular and dimensionless forms of ``paper`` are derived
from it by substitution in :mod:`tethersim.symbolic.derive`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["accelerations"]


def accelerations(state: Sequence[Any], params: Sequence[Any], tension: Any, ns: Any) -> tuple[Any, ...]:
    """Accelerations of the printed model (21), elliptic orbit, assumption (16).

    Parameters
    ----------
    state : sequence
        ``[r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot]``
        [m, m/s, rad, rad/s, m, m/s, rad, rad/s, rad, rad/s].
    params : sequence
        ``(m1_0, m2, rho, Ix, Iy, Iz, Delta, mu)`` [kg, kg, kg/m, kg m^2 (x3), m, m^3/s^2].
    tension : scalar or expression
        Tether tension ``P`` [N], positive in traction.
    ns : module-like
        Provides ``sin`` and ``cos``.

    Returns
    -------
    tuple
        ``(r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot)`` [m/s^2, rad/s^2, m/s^2, rad/s^2, rad/s^2].
    """
    r, r_dot, _theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot = state
    m1_0, m2, rho, Ix, Iy, Iz, Delta, mu = params
    P = tension
    sin, cos = ns.sin, ns.cos

    # Masses (eq. 2, 3, 7): m_t = rho S l, m1 = m1_0 - m_t, m = m1 + m2 + m_t.
    m = m1_0 + m2
    m_t = rho * l
    m1 = m1_0 - m_t
    m_l = m1 * (m2 + m_t) / m
    m_star = (2 * m1 + m_t) * (2 * m2 + m_t) / (4 * m) - m_t / 6
    # l-derivatives, written out as the paper writes them (d m_1/dl, d m_*/dl).
    dm_l = (-rho * (m2 + m_t) + m1 * rho) / m
    dm_star = (-rho * (2 * m2 + m_t) + (2 * m1 + m_t) * rho) / (4 * m) - rho / 6
    I_C = m_star * l**2
    dI_C = dm_star * l**2 + 2 * m_star * l  # the paper's (dm_*/dl l^2 + 2 m_* l)
    I_C_dot = dI_C * l_dot  # d(m_* l^2)/dt
    w = theta_dot + phi_dot
    n3 = mu / r**3

    r_ddot = (
        r * theta_dot**2
        - mu / r**2
        + 3 * mu * I_C * (1 - 3 * cos(phi) ** 2) / (2 * m * r**4)
        + 9 * mu * (Ix - Iy) * cos(alpha) ** 2 / (2 * m * r**4)
    )
    theta_ddot = -2 * r_dot * theta_dot / r
    phi_ddot = (
        2 * r_dot * theta_dot / r
        - (I_C_dot / I_C) * w
        - 3 * n3 * (sin(phi) * cos(phi) + (Ix - Iy) / I_C * sin(alpha) * cos(alpha))
        + (P * Delta / I_C) * sin(alpha - phi)
    )
    alpha_ddot = (
        3 * n3 * (Ix - Iy) * (1 / Iz + 1 / I_C) * sin(alpha) * cos(alpha)
        - P * Delta * (1 / Iz + 1 / I_C) * sin(alpha - phi)
        + (I_C_dot / I_C) * w
        + 3 * n3 * sin(phi) * cos(phi)
    )
    l_ddot = (1 / m_l) * (
        -dm_l * l_dot**2 / 2 + dI_C * (w**2 - n3 * (1 - 3 * cos(phi) ** 2)) - P
    )
    return r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot
