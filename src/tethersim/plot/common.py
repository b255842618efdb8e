"""What every figure of tethersim shares: an Agg canvas, titles, event marks, atomic PNG files.

Figures are built on :class:`matplotlib.figure.Figure` with an Agg canvas, never through
``pyplot``: nothing is left in matplotlib's global state, so the functions are safe in
scripts, tests and threads, and never open a window.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from tethersim.io.dataset import events_of
from tethersim.io.files import atomic_output

__all__ = ["DPI", "UNMARKED_EVENT_KINDS", "marked_events", "new_figure", "title", "vertical_angle",
           "widen_flat_limits", "write_figure"]

#: Event kinds not drawn on the time histories (the end of the run is the end of the axis).
UNMARKED_EVENT_KINDS = ("end",)

DPI = 150


def new_figure(width: float, height: float) -> Figure:
    """An empty figure of ``width`` x ``height`` inches on an Agg canvas (no pyplot)."""
    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def title(ds: xr.Dataset) -> str:
    """The scenario, formulation, orbit and status of a result, for a figure's title."""
    name = ds.attrs.get("scenario_name", "")
    status = ds.attrs.get("status", "")
    formulation = ds.attrs.get("formulation", "")
    return f"{name} ({formulation}, {ds.attrs.get('orbit', '')} orbit): {status}"


def vertical_angle(ds: xr.Dataset) -> np.ndarray:
    """``phi + alpha`` [rad]."""
    if "spacecraft_vertical_angle" in ds:
        return np.asarray(ds["spacecraft_vertical_angle"].values, dtype=float)
    return np.asarray(ds["phi"].values, dtype=float) + np.asarray(ds["alpha"].values, dtype=float)


def marked_events(ds: xr.Dataset) -> list[tuple[float, str]]:
    """Times [orbits] and kinds of the events to mark."""
    period = float(ds.attrs.get("orbital_period_s", 0.0)) or None
    if period is None:
        time = np.asarray(ds["time"].values, dtype=float)
        orbits = np.asarray(ds["time_orbits"].values, dtype=float)
        period = float(time[-1] / orbits[-1]) if orbits.size and orbits[-1] != 0 else 1.0
    return [(float(e["time"]) / period, str(e["kind"])) for e in events_of(ds) if e["kind"] not in UNMARKED_EVENT_KINDS]


def widen_flat_limits(axis, values: np.ndarray) -> None:
    """Show a (nearly) constant curve as a flat line, not as round-off noise magnified."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return
    low, high = float(finite.min()), float(finite.max())
    scale = max(abs(low), abs(high))
    if high - low <= 1e-9 * scale or high == low:
        margin = 1e-3 * scale if scale > 0.0 else 1.0
        axis.set_ylim(low - margin, high + margin)
        axis.ticklabel_format(axis="y", useOffset=False)


def write_figure(figure: Figure, path: Path) -> Path:
    """Write ``figure`` as a PNG file at ``path``, atomically; returns ``path``."""
    with atomic_output(path) as temporary:
        figure.savefig(temporary, format="png", dpi=DPI)
    return path
