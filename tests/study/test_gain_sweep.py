"""examples/studies/gain_sweep.toml runs as a study: the feedback station of a massless tether is held
for a > 3 and lost for a < 3 (docs/stability.md)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from studies import ROOT
from tethersim.study import sweep

L_C = 25e3  # m, the demo's commanded length


@pytest.fixture(scope="module")
def result() -> xr.Dataset:
    return sweep(ROOT / "examples" / "studies" / "gain_sweep.toml", workers=0)


def test_every_case_runs_to_the_end(result: xr.Dataset) -> None:
    assert set(result["status"].values.tolist()) == {"completed"}


def test_below_a_3_the_station_is_lost(result: xr.Dataset) -> None:
    below = result["final_length_m"].values[result["tension_a"].values < 3.0]
    # Unstable: the law reels the tether in to almost nothing (measured under 20 m of 25 km).
    assert bool(np.all(below < 0.01 * L_C))


def test_above_a_3_the_station_is_held(result: xr.Dataset) -> None:
    above = result["final_length_m"].values[result["tension_a"].values > 3.0]
    # Stable: within 5 % of l_c after 3 orbits (measured 0.01-1.8 %: the over-damped approach is
    # slow, so the bound says the station is held, not how fast it is reached).
    assert bool(np.all(np.abs(above - L_C) < 0.05 * L_C))


def test_the_grid_has_the_massless_tether_in_every_case(result: xr.Dataset) -> None:
    assert result["tether_linear_density"].values.tolist() == [0.0] * 6
