"""Figures of a deployment: time histories, phase portraits, the orbital frame, the spacecraft.

- :func:`time_histories_figure`: length [km], length rate [m/s], tension [N] and the angles
  phi, alpha and phi + alpha [deg] against time in orbits, with the located events marked.
- :func:`phase_portraits_figure`: phi against phi_dot and alpha against alpha_dot [deg, deg/s].
- :func:`orbital_frame_figure`: the system drawn in the orbital frame at a few instants
  (along-track to the right, local vertical up, origin at the system centre of mass).
- :func:`control_figure`: the spacecraft's angle to the local vertical, the attitude-control
  torque and its impulse, and the micro-acceleration sensed at the accelerometer point.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from tethersim.plot.common import marked_events, new_figure, title, vertical_angle, widen_flat_limits

__all__ = ["CONTROL_VARIABLES", "ORBITAL_FRAME_VARIABLES", "control_figure", "orbital_frame_figure",
           "phase_portraits_figure", "time_histories_figure"]

#: Variables that :func:`orbital_frame_figure` needs.
ORBITAL_FRAME_VARIABLES = ("x_spacecraft_orbital", "y_spacecraft_orbital", "x_end_orbital", "y_end_orbital")

#: Variables that :func:`control_figure` needs.
CONTROL_VARIABLES = ("control_torque", "control_impulse", "sensed_acceleration")


def time_histories_figure(ds: xr.Dataset) -> Figure:
    """Length, length rate, tension and the three angles against time [orbits].

    Events (except the ordinary end) are dashed vertical lines, one colour per kind, named
    in the legend of the top panel.
    """
    orbits = np.asarray(ds["time_orbits"].values, dtype=float)
    panels = [
        (np.asarray(ds["l"].values) / 1e3, "length l [km]"),
        (np.asarray(ds["l_dot"].values), "length rate [m/s]"),
        (np.asarray(ds["tension"].values), "tension P [N]"),
        (np.degrees(np.asarray(ds["phi"].values)), "tether angle phi [deg]"),
        (np.degrees(np.asarray(ds["alpha"].values)), "spacecraft angle\nfrom tether alpha [deg]"),
        (np.degrees(vertical_angle(ds)), "spacecraft angle from\nlocal vertical phi+alpha [deg]"),
    ]
    figure = new_figure(9.0, 13.0)
    axes = figure.subplots(len(panels), 1, sharex=True)
    events = marked_events(ds)
    kinds = sorted({kind for _, kind in events})
    colours = {kind: f"C{index + 1}" for index, kind in enumerate(kinds)}
    for axis, (values, label) in zip(axes, panels):
        axis.plot(orbits, values, color="C0", linewidth=1.0)
        widen_flat_limits(axis, values)
        axis.set_ylabel(label)
        axis.grid(True, alpha=0.3)
        for time, kind in events:
            axis.axvline(time, color=colours[kind], linestyle="--", linewidth=0.9, label=kind)
    if events:
        handles, labels = axes[0].get_legend_handles_labels()
        unique = dict(zip(labels, handles))
        axes[0].legend(unique.values(), unique.keys(), loc="best", fontsize="small", title="events")
    axes[-1].set_xlabel("time [orbits]")
    figure.suptitle(title(ds))
    return figure


def phase_portraits_figure(ds: xr.Dataset) -> Figure:
    """Phase portraits of the tether angle and of the spacecraft angle [deg, deg/s].

    The start is marked by a circle and the end by a square.
    """
    figure = new_figure(11.0, 5.0)
    axes = figure.subplots(1, 2)
    pairs = [("phi", "phi_dot", "tether angle phi"), ("alpha", "alpha_dot", "spacecraft angle from tether alpha")]
    for axis, (angle_name, rate_name, label) in zip(axes, pairs):
        angle = np.degrees(np.asarray(ds[angle_name].values, dtype=float))
        rate = np.degrees(np.asarray(ds[rate_name].values, dtype=float))
        axis.plot(angle, rate, color="C0", linewidth=0.8)
        finite = np.flatnonzero(np.isfinite(angle) & np.isfinite(rate))
        if finite.size:
            axis.plot(angle[finite[0]], rate[finite[0]], "o", color="C2", label="start")
            axis.plot(angle[finite[-1]], rate[finite[-1]], "s", color="C3", label="end")
            axis.legend(loc="best", fontsize="small")
        axis.set_xlabel(f"{label} [deg]")
        axis.set_ylabel(f"rate of {angle_name} [deg/s]")
        axis.grid(True, alpha=0.3)
    figure.suptitle(title(ds))
    return figure


def _instant_indices(ds: xr.Dataset, count: int) -> list[int]:
    """About ``count`` evenly spaced samples with finite positions, first and last included."""
    finite = np.ones(ds.sizes["time"], dtype=bool)
    for name in ORBITAL_FRAME_VARIABLES:
        finite &= np.isfinite(np.asarray(ds[name].values, dtype=float))
    candidates = np.flatnonzero(finite)
    if candidates.size == 0:
        return []
    picks = np.linspace(0, candidates.size - 1, min(count, candidates.size)).round().astype(int)
    return sorted({int(candidates[p]) for p in picks})


def _square_limits(horizontal: np.ndarray, vertical: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """Limits of a square box around all the points, with a margin of 10 %."""
    h_low, h_high = float(np.min(horizontal)), float(np.max(horizontal))
    v_low, v_high = float(np.min(vertical)), float(np.max(vertical))
    half = 0.55 * max(h_high - h_low, v_high - v_low, 1e-6)
    h_mid, v_mid = 0.5 * (h_low + h_high), 0.5 * (v_low + v_high)
    return (h_mid - half, h_mid + half), (v_mid - half, v_mid + half)


def _body_axis_direction(x_sc: float, y_sc: float, x_end: float, y_end: float,
                         alpha: float | None) -> tuple[float, float] | None:
    """Unit vector (x, y) of the spacecraft body axis: the tether direction turned by ``alpha``.

    ``alpha = 0`` is the body axis along the tether towards the end body; positive angles
    turn from the local vertical x towards the along-track y, like phi.
    """
    if alpha is None or not math.isfinite(alpha):
        return None
    dx, dy = x_end - x_sc, y_end - y_sc
    norm = math.hypot(dx, dy)
    if not norm > 0.0:
        return None
    ux, uy = dx / norm, dy / norm
    c, s = math.cos(alpha), math.sin(alpha)
    return c * ux - s * uy, s * ux + c * uy


def orbital_frame_figure(ds: xr.Dataset, instants: int = 6) -> Figure:
    """The system in the orbital frame at ``instants`` evenly spaced times.

    Each panel shows the tether as a line from the end body (circle) to the spacecraft
    (square), the system centre of mass (cross, the origin), and the direction of the
    spacecraft body axis (a short line, where ``alpha`` is known). The along-track axis y
    [km] is horizontal (orbital motion to the right) and the local vertical x [km] points up,
    away from the planet. All panels share their limits and have equal scales.

    Raises
    ------
    KeyError
        If the Dataset lacks the orbital-frame positions.
    """
    missing = [name for name in ORBITAL_FRAME_VARIABLES if name not in ds]
    if missing:
        raise KeyError(f"the result has no {', '.join(missing)}: cannot draw the orbital frame")
    indices = _instant_indices(ds, instants)
    x_sc = np.asarray(ds["x_spacecraft_orbital"].values, dtype=float) / 1e3
    y_sc = np.asarray(ds["y_spacecraft_orbital"].values, dtype=float) / 1e3
    x_end = np.asarray(ds["x_end_orbital"].values, dtype=float) / 1e3
    y_end = np.asarray(ds["y_end_orbital"].values, dtype=float) / 1e3
    orbits = np.asarray(ds["time_orbits"].values, dtype=float)
    alpha = np.asarray(ds["alpha"].values, dtype=float) if "alpha" in ds else None

    columns = min(3, max(1, len(indices)))
    rows = max(1, math.ceil(len(indices) / columns))
    figure = new_figure(4.0 * columns, 4.2 * rows + 0.6)
    axes = np.atleast_1d(figure.subplots(rows, columns, squeeze=False)).ravel()
    (y_low, y_high), (x_low, x_high) = _square_limits(
        np.concatenate([y_sc[indices], y_end[indices], [0.0]]), np.concatenate([x_sc[indices], x_end[indices], [0.0]])
    )
    for axis in axes[len(indices):]:
        axis.set_visible(False)
    for axis, index in zip(axes, indices):
        axis.plot([y_end[index], y_sc[index]], [x_end[index], x_sc[index]], color="0.3", linewidth=1.2, label="tether")
        axis.plot(y_end[index], x_end[index], "o", color="C1", label="end body")
        axis.plot(y_sc[index], x_sc[index], "s", color="C0", label="spacecraft")
        axis.plot(0.0, 0.0, "+", color="k", markersize=8, label="centre of mass")
        direction = _body_axis_direction(x_sc[index], y_sc[index], x_end[index], y_end[index],
                                         None if alpha is None else alpha[index])
        if direction is not None:
            bx, by = direction
            # A fixed on-screen length (0.4 inch): the direction matters, not the size.
            axis.quiver([y_sc[index]], [x_sc[index]], [by], [bx], angles="xy", scale_units="inches", scale=2.5,
                        color="C0", width=0.012, label="body axis")
        axis.set_xlim(y_low, y_high)
        axis.set_ylim(x_low, x_high)
        axis.set_aspect("equal")
        axis.grid(True, alpha=0.3)
        axis.set_title(f"t = {orbits[index]:.3g} orbits")
        axis.set_xlabel("along-track y [km]")
        axis.set_ylabel("local vertical x [km]")
    if indices:
        axes[0].legend(loc="best", fontsize="x-small")
    figure.suptitle(title(ds))
    return figure


def control_figure(ds: xr.Dataset) -> Figure:
    """The spacecraft's response: its angle to the local vertical [deg], the attitude-control
    torque [N m] and the impulse used [N m s], and the sensed micro-acceleration [m/s^2]
    against time [orbits]."""
    orbits = np.asarray(ds["time_orbits"].values, dtype=float)
    panels = [
        (np.degrees(vertical_angle(ds)), "spacecraft angle from\nlocal vertical [deg]"),
        (np.asarray(ds["control_torque"].values), "control torque [N m]"),
        (np.asarray(ds["control_impulse"].values), "control impulse\nint |M| dt [N m s]"),
        (np.asarray(ds["sensed_acceleration"].values), "sensed micro-\nacceleration [m/s^2]"),
    ]
    figure = new_figure(9.0, 9.0)
    axes = figure.subplots(len(panels), 1, sharex=True)
    for axis, (values, label) in zip(axes, panels):
        axis.plot(orbits, values, color="C0", linewidth=1.0)
        widen_flat_limits(axis, values)
        axis.set_ylabel(label)
        axis.grid(True, alpha=0.3)
    point = (ds.attrs.get("accelerometer_x_body_m"), ds.attrs.get("accelerometer_y_body_m"))
    if None not in point:
        axes[-1].set_title(f"accelerometer at x1 = {point[0]:g} m, y1 = {point[1]:g} m", fontsize="small")
    axes[-1].set_xlabel("time [orbits]")
    figure.suptitle(f"{title(ds)}: attitude control {ds.attrs.get('attitude_control', 'none')}")
    return figure
