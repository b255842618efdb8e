"""tethersim: simulator of orbital tether systems.

A rigid spacecraft, a heavy tether of variable length and an end body, in the planar model
of Aslanov & Stratilatov (2008) with its errors corrected (see ``docs/model.md``).

>>> import tethersim
>>> scenario = tethersim.Scenario.from_toml("examples/demo.toml")   # doctest: +SKIP
>>> result = tethersim.simulate(scenario)                             # doctest: +SKIP

The top-level names are imported lazily, so that ``import tethersim.model`` stays light.
"""

from __future__ import annotations

from importlib import metadata as _metadata
from typing import Any

try:
    __version__ = _metadata.version("tethersim")
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["Scenario", "ScenarioError", "__version__", "simulate", "sweep"]


def __getattr__(name: str) -> Any:
    if name in ("Scenario", "ScenarioError"):
        from tethersim.io import scenario

        return getattr(scenario, name)
    if name == "simulate":
        from tethersim.simulation import simulate

        return simulate
    if name == "sweep":
        from tethersim.study import sweep

        return sweep
    raise AttributeError(f"module 'tethersim' has no attribute {name!r}")
