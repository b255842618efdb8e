"""Shared builders of problems and files for the tests (plain SI values, written out in each test)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from tethersim.control.tension import TensionLaw
from tethersim.integrate.problem import (
    CircularOrbit,
    EventSettings,
    InitialTetherState,
    Problem,
    SolverSettings,
)
from tethersim.model.parameters import CENTRAL_BODIES, Parameters

EARTH = CENTRAL_BODIES["earth"]
#: A Foton-like spacecraft with a YES2-like end body and tether, SI units.
SPACECRAFT = dict(m1_0=6000.0, m2=20.0, rho=2e-4, Ix=3000.0, Iy=12000.0, Iz=12000.0, Delta=1.0, mu=EARTH.mu)
ALTITUDE = 330e3  # m


def circular_rate(altitude: float = ALTITUDE) -> float:
    """Orbital rate [rad/s] of a circular orbit at ``altitude`` [m] above the Earth."""
    return math.sqrt(EARTH.mu / (EARTH.radius + altitude) ** 3)


@pytest.fixture
def make_problem() -> Callable[..., Problem]:
    """Builder of a circular-orbit problem; keyword arguments override any part."""

    def build(law: TensionLaw, *, duration: float, output_step: float, l: float, l_dot: float = 0.0,
              phi: float = 0.0, phi_dot: float = 0.0, alpha: float = 0.0, alpha_dot: float = 0.0,
              params: dict[str, float] | None = None, orbit: Any = None, formulation: str = "coupled",
              dimensionless: bool = False, events: EventSettings | None = None,
              engine: str = "heyoka", tolerance: float = 1e-15) -> Problem:
        values = dict(SPACECRAFT)
        values.update(params or {})
        return Problem(
            params=Parameters(**values),
            orbit=orbit if orbit is not None else CircularOrbit(EARTH.radius + ALTITUDE),
            initial=InitialTetherState(l, l_dot, phi, phi_dot, alpha, alpha_dot),
            law=law,
            duration=duration,
            output_step=output_step,
            formulation=formulation,
            dimensionless=dimensionless,
            events=events or EventSettings(),
            solver=SolverSettings(engine=engine, tolerance=tolerance),
        )

    return build


@pytest.fixture
def with_engine() -> Callable[[Problem, str, float], Problem]:
    """Copy of a problem on another engine and tolerance."""

    def switch(problem: Problem, engine: str, tolerance: float) -> Problem:
        return replace(problem, solver=SolverSettings(engine=engine, tolerance=tolerance))

    return switch


@pytest.fixture
def scenario_file(tmp_path: Path) -> Path:
    """A scenario file that only a faked loader reads (the CLI tests replace the loading)."""
    path = tmp_path / "scenario.toml"
    path.write_text('name = "fake"\n', encoding="utf-8")
    return path
