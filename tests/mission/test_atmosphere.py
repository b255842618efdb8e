"""The density tables: U.S. Standard Atmosphere 1976 and the exponential atmosphere."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tethersim.mission import US76, CapsuleError, PiecewiseExponentialAtmosphere, exponential_atmosphere
from tethersim.mission.atmosphere import US76_UPPER_TABLE, us76_lower_density

#: Densities printed in the U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562, Table I) at
#: geometric altitudes [m], 5 significant digits [kg/m^3].
PRINTED_LOWER = {
    0.0: 1.2250, 11e3: 3.6480e-1, 20e3: 8.8910e-2, 25e3: 4.0084e-2, 30e3: 1.8410e-2, 40e3: 3.9957e-3,
    50e3: 1.0269e-3, 60e3: 3.0968e-4, 70e3: 8.2829e-5, 80e3: 1.8458e-5,
}


@pytest.mark.parametrize("altitude", PRINTED_LOWER)
def test_lower_atmosphere_reproduces_the_printed_table(altitude: float) -> None:
    """The defining equations against the printed 5 digits: rounding is at most 5e-5 relative."""
    assert_allclose(us76_lower_density(altitude), PRINTED_LOWER[altitude], rtol=5e-5)


def test_lower_atmosphere_meets_the_printed_86_km_value() -> None:
    """The computed top of the lower atmosphere joins the tabulated upper part (4 digits: 7e-5)."""
    assert_allclose(us76_lower_density(86e3), US76_UPPER_TABLE[0][1], rtol=1e-4)


def test_interpolated_density_is_within_5e4_of_the_defining_equations_below_86_km() -> None:
    """The documented bound of the log-linear interpolation between the 1 km nodes and layer
    boundaries: curvature <= 3.7e-3 km^-2 times (1 km)^2 / 8 = 4.6e-4."""
    h = np.linspace(0.0, 86e3, 861)
    exact = np.array([us76_lower_density(x) for x in h])
    assert np.max(np.abs(US76.density(h) / exact - 1)) < 5e-4


@pytest.mark.parametrize("altitude, density", US76_UPPER_TABLE)
def test_table_passes_through_its_upper_nodes(altitude: float, density: float) -> None:
    assert_allclose(US76.density(altitude), density, rtol=1e-14)


def test_density_is_continuous_at_every_node() -> None:
    """Both neighbouring layers give the node's density (round-off)."""
    nodes = US76.altitudes[1:-1]
    below = np.array([US76.layer(k).base_density * math.exp(-(h - US76.layer(k).base_altitude)
                                                            * US76.layer(k).inverse_scale_height)
                      for k, h in enumerate(nodes)])
    assert_allclose(below, US76.densities[1:-1], rtol=1e-12)


def test_density_decreases_with_altitude() -> None:
    h = np.linspace(0.0, 1.2e6, 5000)
    assert np.all(np.diff(US76.density(h)) < 0.0)


@pytest.mark.parametrize("altitude", [0.0, 7e3, 40e3, 120e3, -1e3])
def test_exponential_atmosphere_is_exponential_everywhere(altitude: float) -> None:
    atmosphere = exponential_atmosphere(1.225, 7200.0)
    assert_allclose(atmosphere.density(altitude), 1.225 * math.exp(-altitude / 7200.0), rtol=1e-14)


def test_layer_index_at_a_node_is_the_layer_above() -> None:
    k = US76.layer_index(120e3)
    assert US76.layer(k).lower == 120e3


def test_table_with_decreasing_altitudes_is_refused() -> None:
    with pytest.raises(CapsuleError, match=r"altitudes = \[0.0, 2.0, 1.0\] m: must be finite and strictly increasing"):
        PiecewiseExponentialAtmosphere([0.0, 2.0, 1.0], [1.0, 0.5, 0.2], name="bad")


def test_table_with_zero_density_is_refused() -> None:
    with pytest.raises(CapsuleError, match=r"density = 0.0 kg/m\^3 in the table"):
        PiecewiseExponentialAtmosphere([0.0, 1.0], [1.0, 0.0], name="bad")


def test_negative_scale_height_names_field_value_and_unit() -> None:
    with pytest.raises(CapsuleError, match=r"scale_height = -7200.0 m: must be positive"):
        exponential_atmosphere(1.225, -7200.0)


def test_lower_density_outside_its_range_is_refused() -> None:
    with pytest.raises(CapsuleError, match=r"altitude = 90000.0 m: the lower U.S. 1976 atmosphere covers 0 to 86000 m"):
        us76_lower_density(90e3)
