"""Chosen variables of several results on common axes (attitude control off against on, ...)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from tethersim.plot.common import new_figure, write_figure

__all__ = ["comparison_figure", "write_comparison"]


#: How :func:`comparison_figure` shows a variable: scale to the plotted unit, and the axis label.
_COMPARED = {"rad": (math.degrees(1.0), "deg"), "rad s-1": (math.degrees(1.0), "deg/s"), "m": (1e-3, "km")}


def comparison_figure(datasets: list[xr.Dataset], labels: list[str], variables: list[str]) -> Figure:
    """Variables of several results against time [orbits], one panel per variable.

    Angles are shown in degrees and lengths in km; other variables in their own units.

    Raises
    ------
    ValueError
        If the lists of datasets and labels differ in length, or a result lacks a variable.
    """
    if len(datasets) != len(labels) or not datasets:
        raise ValueError(f"comparison: {len(datasets)} results and {len(labels)} labels; give one label per result")
    for ds, label in zip(datasets, labels):
        missing = [name for name in variables if name not in ds]
        if missing:
            raise ValueError(f"comparison: result {label!r} has no variable {', '.join(missing)}")
    figure = new_figure(9.0, 2.4 * len(variables) + 1.0)
    axes = np.atleast_1d(figure.subplots(len(variables), 1, sharex=True))
    for axis, name in zip(axes, variables):
        units = str(datasets[0][name].attrs.get("units", ""))
        scale, shown = _COMPARED.get(units, (1.0, units))
        for index, (ds, label) in enumerate(zip(datasets, labels)):
            axis.plot(np.asarray(ds["time_orbits"].values), scale * np.asarray(ds[name].values, dtype=float),
                      color=f"C{index}", linewidth=1.0, label=label)
        axis.set_ylabel(f"{name} [{shown}]")
        axis.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [orbits]")
    return figure


def write_comparison(datasets: list[xr.Dataset], labels: list[str], variables: list[str],
                     path: str | os.PathLike[str]) -> Path:
    """Write :func:`comparison_figure` as a PNG file, atomically."""
    return write_figure(comparison_figure(datasets, labels, variables), Path(path))
