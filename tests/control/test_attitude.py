"""The spacecraft's attitude control: PD with a torque limit, on/off thrusters with a dead band.

What is shown: the controllers' validation; the first integral K changes by exactly the time
integral of the control torque (coupled formulation, elliptic orbit) and the energy by exactly
the torque's work (circular orbit, length locked); the torque respects its
limit and its saturation is located; the thrusters keep the switching function inside the dead
band after settling; the impulse used is the torque times the firing time; the attitude
control off (the paper's failure case) lets the spacecraft swing, on it holds it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tethersim.control.attitude import AttitudeError, PDAttitudeControl, ThrusterAttitudeControl
from tethersim.control.tension import LinearFeedback, UniformDeployment
from tethersim.integrate import run
from tethersim.integrate.problem import EllipticOrbit, EventSettings
from tethersim.model import derived_outputs

from conftest import EARTH, circular_rate

OMEGA = circular_rate()
PERIOD = 2 * math.pi / OMEGA
ELLIPTIC = EllipticOrbit.from_perigee_apogee(EARTH.mu, EARTH.radius + 300e3, EARTH.radius + 360e3, 0.3)
FEEDBACK = LinearFeedback(a=4.0, b=3.0, c=3.11, l_c=8e3)
PD = PDAttitudeControl(proportional_gain=2.0, derivative_gain=400.0, maximum_torque=0.02, reference_angle=0.0)
ON, OFF = math.radians(1.0), math.radians(0.5)
#: 0.5 N m: above the largest tension moment of the run (P Delta sin alpha <= 0.14 N m).
THRUSTERS = ThrusterAttitudeControl(torque=0.5, on_angle=ON, off_angle=OFF, rate_gain=200.0, reference_angle=0.0)


# ---- validation ---------------------------------------------------------------------------

@pytest.mark.parametrize(("build", "message"), [
    (lambda: PDAttitudeControl(0.0, 1.0, 1.0, 0.0), "pd.proportional_gain = 0.0 N m/rad: must be positive"),
    (lambda: PDAttitudeControl(1.0, -1.0, 1.0, 0.0), "pd.derivative_gain = -1.0 N m s/rad: must be at least 0"),
    (lambda: PDAttitudeControl(1.0, 1.0, 0.0, 0.0), "pd.maximum_torque = 0.0 N m: must be positive"),
    (lambda: ThrusterAttitudeControl(0.0, 0.02, 0.01, 0.0, 0.0), "thrusters.torque = 0.0 N m: must be positive"),
    (lambda: ThrusterAttitudeControl(1.0, 0.02, 0.02, 0.0, 0.0),
     "thrusters.off_angle = 0.02 rad: must be at least 0 and below on_angle (0.02 rad)"),
    (lambda: ThrusterAttitudeControl(1.0, 0.02, 0.01, -1.0, 0.0), "thrusters.rate_gain = -1.0 s: must be at least 0"),
    (lambda: PDAttitudeControl(math.inf, 1.0, 1.0, 0.0), "pd.proportional_gain = inf: expected a finite number"),
])
def test_impossible_controllers_are_refused(build, message) -> None:
    with pytest.raises(AttitudeError) as caught:
        build()
    assert str(caught.value) == message


def test_pd_command_is_minus_kp_error_minus_kd_rate() -> None:
    assert PDAttitudeControl.command(0.1, 0.01, (2.0, 400.0, 0.02, 0.05)) == pytest.approx(-2.0 * 0.05 - 400.0 * 0.01)


def test_switching_function_adds_the_weighted_rate() -> None:
    assert ThrusterAttitudeControl.switching(0.1, 0.01, (0.05, ON, OFF, 200.0, 0.05)) == pytest.approx(0.05 + 2.0)


# ---- runs ---------------------------------------------------------------------------------

def spacecraft_angle(trajectory) -> np.ndarray:
    return trajectory.state[:, 6] + trajectory.state[:, 8]


def spacecraft_rate(trajectory) -> np.ndarray:
    return trajectory.state[:, 7] + trajectory.state[:, 9]


@pytest.fixture
def deployment(make_problem):
    """A feedback deployment on an elliptic orbit, body tilted 0.1 rad from the tether, 1 orbit."""
    return make_problem(FEEDBACK, duration=PERIOD, output_step=20.0, l=500.0, l_dot=3.0, phi=0.05, alpha=0.1,
                        orbit=ELLIPTIC, events=EventSettings(on_slack="clip"))


@pytest.fixture(params=["pd", "thrusters"])
def controlled(request, deployment):
    controller = PD if request.param == "pd" else THRUSTERS
    problem = replace(deployment, attitude=controller)
    return problem, run(problem)


def test_first_integral_changes_by_the_time_integral_of_the_control_torque(controlled) -> None:
    problem, trajectory = controlled
    K = derived_outputs("coupled", "elliptic", trajectory.state, problem.params, trajectory.tension)["first_integral"]
    # K ~ 1e14 kg m^2/s for the whole system; the torque integral is ~10 N m s: a relative
    # 1e-14 of K is far below the effect, and the check is of the exact balance dK/dt = M_c.
    np.testing.assert_allclose(K - K[0], trajectory.control_angular_impulse, rtol=0, atol=1e-14 * abs(K[0]))


def test_control_changes_the_first_integral_measurably(controlled) -> None:
    # The balance above would hold trivially if the torque integral were zero.
    _, trajectory = controlled
    assert abs(trajectory.control_angular_impulse[-1]) > 0.1  # N m s


@pytest.fixture(params=["pd", "thrusters"])
def held_length(request, make_problem):
    """Length locked (the tension does no work) and no arm: only the controller changes the
    energy (the Jacobi integral on this circular orbit)."""
    controller = PD if request.param == "pd" else THRUSTERS
    problem = make_problem(UniformDeployment(rate=0.0), duration=PERIOD, output_step=20.0, l=20e3, phi=0.3,
                           alpha=0.2, params=dict(Delta=0.0))
    problem = replace(problem, attitude=controller)
    trajectory = run(problem)
    energy = derived_outputs("coupled", "circular", trajectory.state, problem.params, trajectory.tension)["energy"]
    return trajectory, energy


def test_energy_changes_by_the_work_of_the_control_torque(held_length) -> None:
    trajectory, energy = held_length
    residual = energy - energy[0] - trajectory.tension_work - trajectory.control_work
    np.testing.assert_allclose(residual, 0.0, rtol=0, atol=1e-12 * abs(energy[0]))


def test_the_control_torque_does_measurable_work(held_length) -> None:
    # The balance above would hold trivially if the torque did no work.
    trajectory, energy = held_length
    assert np.abs(trajectory.control_work).max() > 1e3 * 1e-12 * abs(energy[0])


@pytest.mark.parametrize("controller", [PD, THRUSTERS], ids=["pd", "thrusters"])
def test_dimensionless_form_gives_the_same_control_work(make_problem, controller) -> None:
    runs = [run(replace(make_problem(UniformDeployment(rate=0.0), duration=PERIOD, output_step=20.0, l=20e3, phi=0.3,
                                     alpha=0.2, params=dict(Delta=0.0), dimensionless=dimensionless),
                        attitude=controller)) for dimensionless in (False, True)]
    dimensional, scaled = (r.control_work for r in runs)
    np.testing.assert_allclose(scaled, dimensional, rtol=0, atol=1e-10 * np.abs(dimensional).max())


def test_pd_torque_never_exceeds_its_limit(deployment) -> None:
    trajectory = run(replace(deployment, attitude=PD))
    assert np.max(np.abs(trajectory.control_torque)) <= PD.maximum_torque * (1 + 1e-12)


def test_pd_saturation_is_located_at_the_limit(deployment) -> None:
    trajectory = run(replace(deployment, attitude=PD))
    times = [e.time for e in trajectory.events if e.kind in ("torque_limit", "torque_release") and e.time > 0.0]
    index = [int(np.flatnonzero(trajectory.time == t)[0]) for t in times]
    command = PDAttitudeControl.command(spacecraft_angle(trajectory)[index], spacecraft_rate(trajectory)[index], PD.values())
    assert len(times) > 0 and np.allclose(np.abs(command), PD.maximum_torque, rtol=1e-9)


def test_pd_torque_is_the_command_when_not_saturated(deployment) -> None:
    trajectory = run(replace(deployment, attitude=PD))
    command = PDAttitudeControl.command(spacecraft_angle(trajectory), spacecraft_rate(trajectory), PD.values())
    linear = np.abs(command) < PD.maximum_torque
    np.testing.assert_allclose(trajectory.control_torque[linear], command[linear], rtol=1e-12, atol=1e-15)


def test_pd_impulse_used_is_the_integral_of_the_absolute_torque(deployment) -> None:
    trajectory = run(replace(deployment, attitude=PD))
    # Trapezoid on the samples (events included) against the integrated quadrature: the torque
    # is smooth between samples 20 s apart, so the trapezoid agrees to ~1e-3 relative.
    trapezoid = np.trapezoid(np.abs(trajectory.control_torque), trajectory.time)
    np.testing.assert_allclose(trajectory.control_impulse[-1], trapezoid, rtol=2e-3)


def test_thruster_impulse_is_torque_times_firing_time(deployment) -> None:
    trajectory = run(replace(deployment, attitude=THRUSTERS))
    on = [e.time for e in trajectory.events if e.kind == "thrusters_on"]
    off = [e.time for e in trajectory.events if e.kind == "thrusters_off"]
    # The run starts outside the dead band (beta = 0.15 rad): firing from t = 0.
    starts = ([0.0] if off and (not on or off[0] < on[0]) else []) + on
    firing = sum(stop - start for start, stop in zip(starts, off))
    if len(starts) > len(off):
        firing += trajectory.time[-1] - starts[-1]
    np.testing.assert_allclose(trajectory.control_impulse[-1], THRUSTERS.torque * firing, rtol=1e-9)


def settled(trajectory) -> np.ndarray:
    """Samples from the first entry of the spacecraft angle into the dead band on."""
    inside = np.abs(spacecraft_angle(trajectory)) <= ON
    return trajectory.time >= trajectory.time[np.argmax(inside)]


def test_thrusters_keep_the_switching_function_in_the_dead_band_after_settling(deployment) -> None:
    trajectory = run(replace(deployment, attitude=THRUSTERS))
    s = ThrusterAttitudeControl.switching(spacecraft_angle(trajectory), spacecraft_rate(trajectory), THRUSTERS.values())
    # Firing flips the sign of s_dot at once (rate_gain * torque / Iz exceeds the free s_dot), so
    # |s| cannot pass the on-angle; 1e-9 rad is the event location's round-off.
    assert np.max(np.abs(s[settled(trajectory)])) <= ON + 1e-9


def test_thrusters_keep_the_spacecraft_angle_in_the_dead_band_after_settling(deployment) -> None:
    trajectory = run(replace(deployment, attitude=THRUSTERS))
    assert np.max(np.abs(spacecraft_angle(trajectory)[settled(trajectory)])) <= ON


def test_settling_happens_within_the_first_orbit(deployment) -> None:
    trajectory = run(replace(deployment, attitude=THRUSTERS))
    assert np.count_nonzero(settled(trajectory)) > 0.5 * trajectory.time.size


def test_without_control_the_spacecraft_swings_far_wider(deployment) -> None:
    # The paper's failure case: the tension moment drives the free body to tens of degrees.
    free = run(deployment)
    held = run(replace(deployment, attitude=THRUSTERS))
    start = held.time[settled(held)][0]
    assert np.max(np.abs(spacecraft_angle(free)[free.time >= start])) > 10 * ON


@pytest.mark.parametrize("engine", ["heyoka", "scipy"])
def test_pd_command_starting_at_zero_does_not_stall_the_run(make_problem, with_engine, engine) -> None:
    # On the vertical and at rest the command is exactly zero at t = 0 and only touches zero
    # there; the sign event must not trigger again and again at the start (it once did).
    problem = make_problem(FEEDBACK, duration=600.0, output_step=20.0, l=500.0, l_dot=3.0, phi=0.0, alpha=0.0,
                           events=EventSettings(on_slack="clip"))
    trajectory = run(with_engine(replace(problem, attitude=PD), engine, 1e-13))
    assert trajectory.time[-1] == 600.0 and trajectory.n_steps < 10_000
