"""Integration: problems, the two engines and the run driver (plain floats, SI units)."""

from tethersim.integrate.engines import HeyokaEngine, ScipyEngine, cache_directory
from tethersim.integrate.problem import (
    CircularOrbit,
    EllipticOrbit,
    Event,
    EventSettings,
    InitialTetherState,
    Problem,
    ProblemError,
    RunStatus,
    SolverSettings,
    Trajectory,
)
from tethersim.integrate.run import run

__all__ = [
    "CircularOrbit",
    "EllipticOrbit",
    "Event",
    "EventSettings",
    "HeyokaEngine",
    "InitialTetherState",
    "Problem",
    "ProblemError",
    "RunStatus",
    "ScipyEngine",
    "SolverSettings",
    "Trajectory",
    "cache_directory",
    "run",
]
