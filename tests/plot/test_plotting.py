"""Figures of a hand-made result (no engine)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fake_run import TARGET_TIME_INDEX, fake_dataset
from tethersim.integrate.problem import RunStatus
from tethersim.plot.deployment import _body_axis_direction, orbital_frame_figure, ORBITAL_FRAME_VARIABLES, phase_portraits_figure, time_histories_figure
from tethersim.plot import plot_result

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SRC = Path(__file__).resolve().parents[2] / "src"
TESTS = Path(__file__).resolve().parents[1]


def test_plot_result_writes_three_pngs(tmp_path):
    paths = plot_result(fake_dataset(), tmp_path / "figures")
    assert [p.name for p in paths] == ["time_histories.png", "phase_portraits.png", "orbital_frame.png"]
    for path in paths:
        data = path.read_bytes()
        assert data.startswith(PNG_SIGNATURE)
        assert len(data) > 10_000
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == sorted(p.name for p in paths)


def test_prefix_and_missing_orbital_positions(tmp_path):
    ds = fake_dataset().drop_vars(list(ORBITAL_FRAME_VARIABLES))
    paths = plot_result(ds, tmp_path, prefix="run1_")
    assert [p.name for p in paths] == ["run1_time_histories.png", "run1_phase_portraits.png"]
    with pytest.raises(KeyError, match="orbital"):
        orbital_frame_figure(ds)


def test_time_histories_panels_units_and_events():
    ds = fake_dataset()
    figure = time_histories_figure(ds)
    assert isinstance(figure, Figure)
    assert isinstance(figure.canvas, FigureCanvasAgg)
    axes = figure.axes
    labels = [axis.get_ylabel() for axis in axes]
    assert len(axes) == 6
    assert "[km]" in labels[0] and "[m/s]" in labels[1] and "[N]" in labels[2]
    assert all("[deg]" in label for label in labels[3:])
    assert axes[-1].get_xlabel() == "time [orbits]"
    np.testing.assert_allclose(axes[0].lines[0].get_ydata(), ds["l"].values / 1e3)
    np.testing.assert_allclose(axes[3].lines[0].get_ydata(), np.degrees(ds["phi"].values))
    np.testing.assert_allclose(axes[0].lines[0].get_xdata(), ds["time_orbits"].values)
    # The law switch is marked on every panel, the ordinary end of the run is not.
    switch = ds["time_orbits"].values[TARGET_TIME_INDEX]
    for axis in axes:
        marks = [line for line in axis.lines[1:] if line.get_label() == "law_switch"]
        assert len(marks) == 1
        assert marks[0].get_xdata()[0] == pytest.approx(switch, rel=1e-12)
        assert not [line for line in axis.lines if line.get_label() == "end"]
    assert axes[0].get_legend() is not None


def test_phase_portraits_in_degrees():
    ds = fake_dataset()
    figure = phase_portraits_figure(ds)
    phi_axis, alpha_axis = figure.axes
    np.testing.assert_allclose(phi_axis.lines[0].get_xdata(), np.degrees(ds["phi"].values))
    np.testing.assert_allclose(phi_axis.lines[0].get_ydata(), np.degrees(ds["phi_dot"].values))
    np.testing.assert_allclose(alpha_axis.lines[0].get_ydata(), np.degrees(ds["alpha_dot"].values))
    assert "[deg]" in phi_axis.get_xlabel() and "[deg/s]" in phi_axis.get_ylabel()


def test_orbital_frame_draws_the_tether_from_end_body_to_spacecraft():
    ds = fake_dataset()
    figure = orbital_frame_figure(ds, instants=4)
    visible = [axis for axis in figure.axes if axis.get_visible()]
    assert len(visible) == 4
    last = ds.sizes["time"] - 1
    axis = visible[-1]
    tether = axis.lines[0]
    # Along-track y horizontal, local vertical x up, in km.
    np.testing.assert_allclose(tether.get_xdata(), [ds["y_end_orbital"].values[last] / 1e3,
                                                    ds["y_spacecraft_orbital"].values[last] / 1e3])
    np.testing.assert_allclose(tether.get_ydata(), [ds["x_end_orbital"].values[last] / 1e3,
                                                    ds["x_spacecraft_orbital"].values[last] / 1e3])
    assert "along-track" in axis.get_xlabel() and "vertical" in axis.get_ylabel()
    x_low, x_high = axis.get_xlim()
    y_low, y_high = axis.get_ylim()
    assert x_high - x_low == pytest.approx(y_high - y_low)
    assert y_low < ds["x_end_orbital"].values[last] / 1e3 < y_high


def test_body_axis_direction():
    # End body straight below the spacecraft: alpha = 0 points down the tether.
    assert _body_axis_direction(0.0, 0.0, -10.0, 0.0, 0.0) == pytest.approx((-1.0, 0.0))
    # Positive angles turn from the local vertical x towards the along-track y, like phi.
    assert _body_axis_direction(0.0, 0.0, 10.0, 0.0, math.pi / 2) == pytest.approx((0.0, 1.0))
    assert _body_axis_direction(0.0, 0.0, 0.0, 0.0, 0.1) is None
    assert _body_axis_direction(0.0, 0.0, 1.0, 0.0, math.nan) is None


def test_plots_of_a_run_that_became_non_finite(tmp_path):
    ds = fake_dataset(RunStatus.NON_FINITE)
    for name in ds.data_vars:
        if np.issubdtype(ds[name].dtype, np.floating):
            ds[name].values[-5:] = np.nan
    paths = plot_result(ds, tmp_path)
    assert len(paths) == 3
    assert all(p.stat().st_size > 0 for p in paths)


def test_constant_curve_is_drawn_flat():
    ds = fake_dataset()
    ds["l_dot"].values[:] = 1.8 + 1e-15 * np.sin(np.arange(ds.sizes["time"]))
    axis = time_histories_figure(ds).axes[1]
    low, high = axis.get_ylim()
    assert high - low > 1e-4


def test_plotting_leaves_no_pyplot_state(tmp_path):
    code = (
        "import sys\n"
        "from fake_run import fake_dataset\n"
        "from tethersim.plot import plot_result\n"
        f"plot_result(fake_dataset(), {str(tmp_path)!r})\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot was imported'\n"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), str(TESTS)]))
    env.pop("MPLBACKEND", None)
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert completed.returncode == 0, completed.stderr


def _with_control_outputs(ds):
    """The fake result plus the micro-acceleration a real run carries."""
    out = ds.copy()
    out["sensed_acceleration"] = ("time", np.linspace(1e-5, 2e-5, ds.sizes["time"]), {"units": "m s-2"})
    return out


def test_plot_result_adds_the_spacecraft_response_when_the_result_has_it(tmp_path):
    from tethersim.plot.deployment import CONTROL_VARIABLES

    ds = _with_control_outputs(fake_dataset())
    assert all(name in ds for name in CONTROL_VARIABLES)
    names = [p.name for p in plot_result(ds, tmp_path)]
    assert names[-1] == "spacecraft_response.png"


def test_control_figure_has_four_panels():
    from tethersim.plot.deployment import control_figure

    figure = control_figure(_with_control_outputs(fake_dataset()))
    assert len(figure.axes) == 4


def test_comparison_draws_one_line_per_result_in_degrees():
    from tethersim.plot.comparison import comparison_figure

    ds = fake_dataset()
    figure = comparison_figure([ds, ds], ["a", "b"], ["phi"])
    lines = figure.axes[0].get_lines()
    assert len(lines) == 2 and np.allclose(lines[0].get_ydata(), np.degrees(ds["phi"].values))


def test_comparison_needs_one_label_per_result():
    from tethersim.plot.comparison import comparison_figure

    with pytest.raises(ValueError, match="2 results and 1 labels"):
        comparison_figure([fake_dataset(), fake_dataset()], ["a"], ["phi"])


def test_comparison_names_a_missing_variable():
    from tethersim.plot.comparison import comparison_figure

    with pytest.raises(ValueError, match="result 'a' has no variable nothing"):
        comparison_figure([fake_dataset()], ["a"], ["nothing"])
