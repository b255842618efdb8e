"""Integration: problems, the two engines and the run driver (plain floats, SI units)."""

from tethersim.integrate.cache import CacheError
from tethersim.integrate.engines import HeyokaEngine, ScipyEngine, cache_directory, cache_limit
from tethersim.integrate.problem import (
    CircularOrbit,
    EllipticOrbit,
    Event,
    EventSettings,
    InitialTetherState,
    Phase,
    PhaseEnd,
    Problem,
    ProblemError,
    RunStatus,
    SolverSettings,
    Trajectory,
)
from tethersim.integrate.run import run

__all__ = [
    "CacheError",
    "CircularOrbit",
    "EllipticOrbit",
    "Event",
    "EventSettings",
    "HeyokaEngine",
    "InitialTetherState",
    "Phase",
    "PhaseEnd",
    "Problem",
    "ProblemError",
    "RunStatus",
    "ScipyEngine",
    "SolverSettings",
    "Trajectory",
    "cache_directory",
    "cache_limit",
    "run",
]
