"""The landing's offsets from the nominal landing, and the units of the metrics."""

from __future__ import annotations

import math

import pytest

from tethersim.study.metrics import LandingFrame, RETURN_METRICS, RUN_METRICS, landing_offsets, metric_unit

RADIUS = 6371e3  # m
#: A flight northwards along the meridian 0, landing on the equator.
NORTHWARD = LandingFrame.from_points(release=(math.radians(-10.0), 0.0), landing=(0.0, 0.0), radius=RADIUS)


def test_a_landing_beyond_the_nominal_along_the_flight_is_downrange() -> None:
    down, _ = landing_offsets(NORTHWARD, math.radians(0.1), 0.0)
    # An arc of 0.1 deg of the sphere; round-off of atan2 on unit vectors, 1e-9 m.
    assert down == pytest.approx(RADIUS * math.radians(0.1), abs=1e-6)


def test_a_landing_along_the_flight_has_no_crossrange() -> None:
    _, cross = landing_offsets(NORTHWARD, math.radians(0.1), 0.0)
    assert abs(cross) < 1e-6


def test_a_landing_to_the_right_of_a_northward_flight_is_east_and_positive() -> None:
    _, cross = landing_offsets(NORTHWARD, 0.0, math.radians(0.1))
    assert cross == pytest.approx(RADIUS * math.radians(0.1), abs=1e-6)


def test_the_nominal_landing_has_no_offset() -> None:
    assert landing_offsets(NORTHWARD, 0.0, 0.0) == (0.0, 0.0)


@pytest.mark.parametrize("name", RUN_METRICS + RETURN_METRICS)
def test_every_metric_has_a_unit(name: str) -> None:
    assert metric_unit(name)


def test_a_metric_unit_follows_its_longest_suffix() -> None:
    assert [metric_unit("peak_heat_flux_w_per_m2"), metric_unit("release_velocity_deficit_m_per_s"),
            metric_unit("max_abs_vertical_rate_deg_per_s")] == ["W m-2", "m s-1", "degree s-1"]
