"""The public entry points of tethersim.model."""

from __future__ import annotations

import math

import pytest

from tethersim.model import Parameters, accelerations, circular_accelerations, equations

VALID = dict(m1_0=6000.0, m2=20.0, rho=2e-4, Ix=3000.0, Iy=12000.0, Iz=12000.0, Delta=1.0, mu=3.986004418e14)


def test_public_accelerations_match_the_generated_coupled_equations() -> None:
    params = Parameters(**VALID)
    r = 6.708e6
    state = [r, 1.0, 0.2, (params.mu / r**3) ** 0.5, 1e4, 2.0, 0.1, 1e-4, 0.05, 1e-3]
    expected = equations("coupled", "elliptic").accelerations(state, params.as_tuple(), 1.5, math)
    assert accelerations("coupled", state, params, tension=1.5) == tuple(expected)


def test_public_accelerations_reject_a_short_state() -> None:
    with pytest.raises(ValueError, match="expected 10"):
        accelerations("coupled", [1.0] * 6, Parameters(**VALID), tension=1.0)


def test_circular_accelerations_use_the_circular_rate_of_the_radius() -> None:
    params = Parameters(**VALID)
    radius = 6.708e6
    state = [1e4, 2.0, 0.1, 1e-4, 0.05, 1e-3]
    omega = math.sqrt(params.mu / radius**3)
    expected = equations("coupled", "circular").accelerations(state, params.as_tuple()[:-1] + (omega,), 1.5, math)
    assert circular_accelerations("coupled", state, params, radius, tension=1.5) == tuple(expected)


def _positions(l: float, phi: float):
    from tethersim.model import positions_orbital

    params = Parameters(**VALID)
    state = [6.708e6, 0.0, 0.0, 1.1e-3, l, 0.0, phi, 0.0, 0.3, 0.0]
    return params, positions_orbital(state, params, math)


@pytest.mark.parametrize("phi", [0.0, 0.4, -1.1])
def test_orbital_positions_are_the_tether_length_apart(phi: float) -> None:
    _, (x_sc, y_sc, x_end, y_end) = _positions(2.5e4, phi)
    assert math.hypot(x_end - x_sc, y_end - y_sc) == pytest.approx(2.5e4, rel=1e-14)


@pytest.mark.parametrize("phi", [0.0, 0.4, -1.1])
def test_orbital_positions_have_the_centre_of_mass_at_the_origin(phi: float) -> None:
    """The spacecraft (m1 = m1_0 - rho l), the uniform tether between the two points and the end
    body balance about the origin of the orbital frame."""
    l = 2.5e4
    params, (x_sc, y_sc, x_end, y_end) = _positions(l, phi)
    m_t = params.rho * l
    m1 = params.m1_0 - m_t
    moment = [m1 * a + params.m2 * b + m_t * (a + b) / 2 for a, b in ((x_sc, x_end), (y_sc, y_end))]
    assert max(abs(v) for v in moment) <= 1e-12 * params.total_mass * l
