"""A hand-made run, so that the results, plotting and CLI tests do not depend on an engine.

The trajectory is not a solution of the equations of motion; its extremes are placed at
known samples so that the summary numbers can be checked exactly. ``SMALL_SCENARIO`` is a
valid scenario file of a short run, for the tests that do use an engine.
"""

from __future__ import annotations

import math

import numpy as np

from tethersim.control.tension import ConstantTension
from tethersim.integrate.problem import (
    CircularOrbit,
    Event,
    EventSettings,
    InitialTetherState,
    Problem,
    RunStatus,
    Trajectory,
)
from tethersim.model.parameters import Parameters

MU_EARTH = 3.986004418e14  # m^3/s^2
RADIUS = 6378137.0 + 350e3  # m, 350 km circular orbit
N_SAMPLES = 201
#: Sample of the largest |phi| (a negative swing) and its value [rad].
PHI_PEAK_INDEX, PHI_PEAK = 37, -0.3
#: Sample of the largest |phi + alpha| and its value [rad].
VERTICAL_PEAK_INDEX, VERTICAL_PEAK = 150, 0.5
#: Sample of the peak tension and its value [N].
TENSION_PEAK_INDEX, TENSION_PEAK = 80, 12.5
FINAL_LENGTH = 20e3  # m
TARGET_TIME_INDEX = 120

#: A quarter orbit of a 1 km tether held by a feedback law (scipy engine: about a second).
SMALL_SCENARIO = """\
[scenario]
name = "small_station"
description = "a 1 km tether held by a linear feedback law for a quarter of an orbit"

[central_body]
name = "earth"

[spacecraft]
mass = "6000 kg"
Ix = "3000 kg m^2"
Iy = "3200 kg m^2"
Iz = "3500 kg m^2"
exit_arm = "1.5 m"

[end_body]
mass = "50 kg"

[tether]
linear_density = "0.3 kg/km"

[orbit]
kind = "circular"
altitude = "350 km"

[initial]
length = "1 km"
length_rate = "0 m/s"
phi = "1 deg"
phi_rate = "0 rad/s"
alpha = "0 deg"
alpha_rate = "0 rad/s"

[tension]
law = "linear_feedback"
a = 4
b = 1
c = 3
l_c = "1 km"

[simulation]
duration_orbits = 0.25
output_step = "60 s"
engine = "scipy"
tolerance = 1e-10
"""



def fake_problem() -> Problem:
    """A valid circular-orbit problem of two orbits with a constant tension."""
    params = Parameters(m1_0=6000.0, m2=50.0, rho=3e-4, Ix=3000.0, Iy=3200.0, Iz=3500.0, Delta=1.5, mu=MU_EARTH)
    orbit = CircularOrbit(radius=RADIUS)
    period = 2 * math.pi / orbit.rate(MU_EARTH)
    return Problem(
        params=params,
        orbit=orbit,
        initial=InitialTetherState(l=100.0, l_dot=2.0, phi=0.0, phi_dot=0.0, alpha=0.0, alpha_dot=0.0),
        law=ConstantTension(tension=1.0),
        duration=2 * period,
        output_step=2 * period / (N_SAMPLES - 1),
        formulation="coupled",
        events=EventSettings(target_length=15e3, on_target="switch", law_after_target=ConstantTension(tension=2.0)),
    )


def fake_trajectory(problem: Problem, status: RunStatus = RunStatus.COMPLETED) -> Trajectory:
    """Samples on the output grid with extremes at the indices above."""
    time = np.linspace(0.0, problem.duration, N_SAMPLES)
    omega = problem.reference_rate()
    state = np.zeros((N_SAMPLES, 10))
    state[:, 0] = problem.orbit.radius
    state[:, 3] = omega
    state[:, 2] = omega * time
    state[:, 4] = np.linspace(problem.initial.l, FINAL_LENGTH, N_SAMPLES)
    state[:, 5] = np.gradient(state[:, 4], time)
    state[:, 6] = 0.1 * np.sin(math.sqrt(3) * omega * time)
    state[PHI_PEAK_INDEX, 6] = PHI_PEAK
    state[:, 7] = np.gradient(state[:, 6], time)
    state[:, 8] = 0.05 * np.sin(3 * omega * time)
    state[VERTICAL_PEAK_INDEX, 8] = VERTICAL_PEAK - state[VERTICAL_PEAK_INDEX, 6]
    state[:, 9] = np.gradient(state[:, 8], time)
    tension = 1.0 + 0.5 * np.cos(omega * time)
    tension[TENSION_PEAK_INDEX] = TENSION_PEAK
    segment = np.where(np.arange(N_SAMPLES) >= TARGET_TIME_INDEX, 1, 0)
    events = [
        Event(time=float(time[TARGET_TIME_INDEX]), kind="law_switch", detail="the tether reached 15 km; law switched"),
        Event(time=float(time[-1]), kind="end", detail="reached the end time"),
    ]
    return Trajectory(
        time=time,
        state=state,
        tension=tension,
        tension_work=np.cumsum(tension) * 1e-3,
        segment=segment,
        status=status,
        events=events,
        engine="fake",
        wall_time=0.25,
        n_steps=1234,
    )


def fake_derived(problem: Problem, trajectory: Trajectory) -> dict[str, np.ndarray]:
    """Derived outputs with the names and shapes of ``tethersim.model.derived_outputs``."""
    state = trajectory.state
    l, phi, alpha = state[:, 4], state[:, 6], state[:, 8]
    params = problem.params
    m1 = params.m1_0 - params.rho * l
    share_end = m1 / params.total_mass  # rough: the end body's distance from C is l m1 / m
    n = len(trajectory.time)
    return {
        "first_integral": np.full(n, 1.0e12),
        "energy": np.full(n, -2.0e11),
        "tension_power": trajectory.tension * state[:, 5],
        "tension_moment": -trajectory.tension * params.Delta * np.sin(alpha),
        "gravity_gradient_moment": np.zeros(n),
        "spacecraft_vertical_angle": phi + alpha,
        "x_spacecraft_orbital": (1 - share_end) * l * np.cos(phi),
        "y_spacecraft_orbital": (1 - share_end) * l * np.sin(phi),
        "x_end_orbital": -share_end * l * np.cos(phi),
        "y_end_orbital": -share_end * l * np.sin(phi),
    }


def fake_dataset(status: RunStatus = RunStatus.COMPLETED):
    """The fake run as a Dataset, with its summary attached as :func:`tethersim.simulate` does."""
    import json

    from tethersim.io.dataset import to_dataset
    from tethersim.report.summaries import summary

    problem = fake_problem()
    trajectory = fake_trajectory(problem, status)
    ds = to_dataset(
        trajectory,
        problem,
        scenario_text='name = "fake"\n# a hand-made scenario text\n',
        scenario_sha256="0" * 64,
        scenario_name="fake",
        derived=fake_derived(problem, trajectory),
    )
    ds.attrs["summary"] = json.dumps(summary(ds))
    return ds
