"""The compiled derived outputs (tethersim.integrate.outputs) against their numpy reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ALTITUDE, EARTH, SPACECRAFT

import tethersim
from tethersim.integrate import outputs
from tethersim.integrate.outputs import compiled_outputs
from tethersim.model import FORMULATIONS, OUTPUT_METADATA, Parameters, derived_outputs
from tethersim.model.microacceleration import (
    MICROACCELERATION_METADATA,
    sensed_acceleration,
    trajectory_accelerations,
)

PARAMS = Parameters(**SPACECRAFT)
RADIUS = EARTH.radius + ALTITUDE  # m
OMEGA = math.sqrt(EARTH.mu / RADIUS**3)  # rad/s
POINT = (0.4, -0.3)  # m, a sensor off the centre of mass (every term of the sensed force non-zero)

# Both paths evaluate the same expressions in float64; they differ only in the order heyoka
# gives the terms of its sums and products and in the last bits of sin, cos, atan2 and
# sqrt(x^2 + y^2) (numpy: hypot). Reordering a chain of n rounded operations changes its
# result by at most about n eps times the largest intermediate magnitude. The longest chains
# are the generated accelerations (~300 operations; eps = 2.2e-16), and on these samples no
# intermediate exceeds about 5 times the series' largest value (the outputs are not small
# differences of large terms). 300 x 2.2e-16 x 5 = 3.3e-13 of the series' largest magnitude;
# the differences seen on the bundled examples are at most 2.3e-15 of it.
RTOL_SCALE = 3.3e-13  # [1]


def samples(n: int = 200, elliptic: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States of a deploying, swinging tether (lengths 1-25 km, angles up to 1 rad), with
    tension and control torque at each."""
    rng = np.random.default_rng(20261217)
    state = np.zeros((n, 10))
    state[:, 0] = RADIUS * (1.0 + (0.005 * rng.standard_normal(n) if elliptic else 0.0))
    state[:, 1] = 30.0 * rng.standard_normal(n) if elliptic else 0.0
    state[:, 2] = rng.uniform(0.0, 2 * math.pi, n)
    state[:, 3] = OMEGA * (1.0 + (0.01 * rng.standard_normal(n) if elliptic else 0.0))
    state[:, 4] = rng.uniform(1e3, 25e3, n)
    state[:, 5] = rng.uniform(-5.0, 5.0, n)
    state[:, 6] = rng.uniform(-1.0, 1.0, n)
    state[:, 7] = 2e-3 * rng.standard_normal(n)
    state[:, 8] = rng.uniform(-1.0, 1.0, n)
    state[:, 9] = 5e-3 * rng.standard_normal(n)
    return state, rng.uniform(0.0, 3.0, n), rng.uniform(-5.0, 5.0, n)


def reference(formulation: str, orbit_kind: str, state: np.ndarray, tension: np.ndarray,
              torque: np.ndarray, point: tuple[float, float], params: Parameters = PARAMS) -> dict[str, np.ndarray]:
    out = derived_outputs(formulation, orbit_kind, state, params, tension)
    acc = trajectory_accelerations(state, params, tension, formulation, orbit_kind, torque)
    out.update(sensed_acceleration(state, acc, params, tension, point))
    return out


def assert_close_to_round_off(compiled: dict[str, np.ndarray], expected: dict[str, np.ndarray]) -> None:
    for name, values in expected.items():
        scale = float(np.max(np.abs(values)))
        np.testing.assert_allclose(compiled[name], values, rtol=0.0, atol=RTOL_SCALE * scale, err_msg=name)


@pytest.mark.parametrize("orbit_kind", ["circular", "elliptic"])
@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_compiled_outputs_equal_the_numpy_outputs_to_round_off(formulation: str, orbit_kind: str) -> None:
    state, tension, torque = samples(elliptic=orbit_kind == "elliptic")
    compiled = compiled_outputs(formulation, orbit_kind)(state, tension, torque, PARAMS, POINT)
    assert_close_to_round_off(compiled, reference(formulation, orbit_kind, state, tension, torque, POINT))


def test_compiled_outputs_are_every_derived_output_and_micro_acceleration() -> None:
    state, tension, torque = samples(5)
    compiled = compiled_outputs("coupled", "circular")(state, tension, torque, PARAMS, POINT)
    assert set(compiled) == set(OUTPUT_METADATA) | set(MICROACCELERATION_METADATA)


def test_compiled_outputs_without_a_torque_are_those_of_a_zero_torque() -> None:
    state, tension, _ = samples(20)
    function = compiled_outputs("coupled", "elliptic")
    without = function(state, tension, None, PARAMS, POINT)
    zero = function(state, tension, np.zeros(20), PARAMS, POINT)
    assert all(np.array_equal(without[name], zero[name]) for name in zero)


def test_compiled_outputs_read_from_the_disk_cache_equal_the_freshly_compiled_ones(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path))
    state, tension, torque = samples(20)
    outputs._memory.cache_clear()
    try:
        fresh = compiled_outputs("paper", "circular")(state, tension, torque, PARAMS, POINT)
        outputs._memory.cache_clear()
        cached = compiled_outputs("paper", "circular")(state, tension, torque, PARAMS, POINT)
    finally:
        outputs._memory.cache_clear()
    assert len(list(tmp_path.glob("heyoka-*-outputs-*.pickle"))) == 1
    assert all(np.array_equal(cached[name], fresh[name]) for name in fresh)


def test_compiled_outputs_refuse_an_unknown_orbit_kind() -> None:
    with pytest.raises(ValueError, match="orbit_kind"):
        compiled_outputs("coupled", "dimensionless")


def test_simulate_outputs_equal_the_numpy_outputs_of_its_trajectory_to_round_off() -> None:
    scenario = tethersim.Scenario.from_toml("examples/attitude_pd.toml")
    ds = tethersim.simulate(scenario)
    problem = scenario.to_problem()
    state = np.column_stack([ds[name].values for name in ("r", "r_dot", "theta", "theta_dot", "l", "l_dot", "phi",
                                                           "phi_dot", "alpha", "alpha_dot")])
    point = (ds.attrs["accelerometer_x_body_m"], ds.attrs["accelerometer_y_body_m"])
    expected = reference(problem.formulation, problem.orbit.kind, state, ds["tension"].values,
                         ds["control_torque"].values, point, problem.params)
    assert_close_to_round_off({name: ds[name].values for name in expected}, expected)
