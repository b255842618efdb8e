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
