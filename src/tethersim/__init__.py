"""tethersim: simulator of orbital tether systems.

A rigid spacecraft, a heavy tether of variable length and an end body, in the planar model
of Aslanov & Stratilatov (2008) with its errors corrected (see ``docs/model.md``).

>>> import tethersim
>>> scenario = tethersim.Scenario.from_toml("examples/demo.toml")   # doctest: +SKIP
>>> result = tethersim.simulate(scenario)                             # doctest: +SKIP

The top-level names, ``__version__`` included, are made on first use, so that ``import
tethersim.model`` stays light and the command's entry point (:mod:`tethersim.console`) installs
its signal handlers within milliseconds of the start.
"""

__all__ = ["Scenario", "ScenarioError", "__version__", "simulate", "sweep"]


def __getattr__(name: str):  # returns Any, unannotated: importing typing would slow the start
    if name == "__version__":
        from importlib import metadata

        try:
            return metadata.version("tethersim")
        except metadata.PackageNotFoundError:  # running from a source tree that is not installed
            return "0.0.0+unknown"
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
