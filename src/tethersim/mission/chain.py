"""The return's chain on plain floats: from the deployment's release to the capsule on the ground.

:func:`fly_return` takes the :class:`~tethersim.integrate.problem.Trajectory` of a deployment
that ended at its located release (status ``released``) and gives a :class:`ReturnFlight`:
the release state of the model's last sample lifted to the inertial frame
(:mod:`tethersim.mission.release`), the capsule's flight to the ground
(:mod:`tethersim.mission.flight`), its outputs (:mod:`tethersim.mission.entry`) and the
landing sensitivity to the release time.

Landing sensitivity to the release time: the deployment is run again with the release at the
times ``t_rel - dt`` and ``t_rel + dt`` (a ``time`` release in the last phase, located
exactly), the capsule is flown from each of the three release states, and the landing point's
central differences are taken (:func:`tethersim.mission.entry.landing_sensitivity_from_states`).
Held fixed: the deployment up to the last phase, the last phase's law (the tether goes on
swinging under it until the shifted release), the orbit plane, the epoch and its Greenwich
angle, the capsule and the atmosphere. Not held fixed: the release state (the model's own
state at the shifted instant) and the Earth's rotation angle at the release, which follows
the release time. A release ``dt`` later than the start of the last phase is not possible;
the sensitivity is then ``None`` with a note. The derivations are in ``docs/return.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from tethersim.integrate import run
from tethersim.integrate.problem import PhaseEnd, Problem, RunStatus, Trajectory
from tethersim.mission.entry import LandingSensitivity, MissionOutputs, landing_sensitivity_from_states, mission_outputs
from tethersim.mission.errors import CapsuleError
from tethersim.mission.flight import Flight, FlightStatus, propagate_flight
from tethersim.mission.release import ReleaseState, release_state
from tethersim.mission.settings import ReturnSettings

__all__ = ["MISSION_STATUSES", "ReturnFlight", "fly_return", "not_released_message"]

#: Values of a mission's status: the flight statuses, and ``not_released``.
MISSION_STATUSES = ("landed", "skip_out", "in_orbit", "time_limit", "non_finite", "not_released")

#: What the sensitivity re-runs hold fixed and what follows the release time.
SENSITIVITY_NOTE = (
    "deployment re-run with a time release at t_rel - dt and t_rel + dt in its last phase; held fixed: the "
    "phases and their laws, the orbit plane, the epoch and its Greenwich angle, the capsule, the atmosphere; "
    "the release state and the Earth's rotation angle follow the release time")


@dataclass(frozen=True)
class ReturnFlight:
    """The return after a located release, on plain floats (SI).

    Attributes
    ----------
    release_time : float
        Time of the release since the start of the run [s].
    model_state : ndarray of shape (10,)
        The model's state at the release, in the order of ``Trajectory.STATE_NAMES`` (SI).
    released : ReleaseState
        Inertial states of the capsule, the spacecraft and the rest of the system.
    flight : Flight
        The capsule's flight from the release to its end.
    outputs : MissionOutputs
        Entry, peaks, landing and downrange of the flight.
    sensitivity : LandingSensitivity or None
        Central differences of the landing point in the release time; ``None`` when they
        could not be computed (``sensitivity_note`` says why).
    sensitivity_note : str
        What the sensitivity holds fixed, or why it is missing.
    """

    release_time: float
    model_state: np.ndarray
    released: ReleaseState
    flight: Flight
    outputs: MissionOutputs
    sensitivity: LandingSensitivity | None
    sensitivity_note: str

    @property
    def status(self) -> FlightStatus:
        """How the capsule's flight ended."""
        return self.flight.status


def not_released_message(trajectory: Trajectory, problem: Problem) -> str:
    """Why a return's deployment gave no capsule flight (its run ended before the release)."""
    release = problem.release.describe() if problem.release is not None else "none"
    return (f"not_released: the deployment ended as {trajectory.status.code!r} before the release condition "
            f"({release}) was met")


def fly_return(trajectory: Trajectory, problem: Problem, settings: ReturnSettings) -> ReturnFlight | None:
    """The capsule's flight from the release that ended ``trajectory``.

    Parameters
    ----------
    trajectory : Trajectory
        The deployment of ``problem``, run to its release.
    problem : Problem
        With ``release`` set; also re-run for the landing sensitivity.
    settings : ReturnSettings
        The capsule, its flight and the orbit plane.

    Returns
    -------
    ReturnFlight or None
        ``None`` if the deployment did not end at the release (its status is not
        ``released``).

    Raises
    ------
    ValueError
        If ``problem.release`` is None.
    """
    if problem.release is None:
        raise ValueError("problem.release is None: nothing releases the end body")
    if trajectory.status is not RunStatus.RELEASED:
        return None
    names = Trajectory.STATE_NAMES
    state = np.asarray(trajectory.state[-1], dtype=float)
    plane = settings.plane(float(trajectory.state[0][names.index("theta")]))
    t_release = float(trajectory.time[-1])
    released = release_state(state, problem.params, plane)
    flight = propagate_flight(settings.flight, released.end_position, released.end_velocity)
    outputs = mission_outputs(flight, t_release, settings.greenwich_angle_at_epoch)
    sensitivity, note = _sensitivity(problem, settings, t_release, released, flight)
    return ReturnFlight(t_release, state, released, flight, outputs, sensitivity, note)


def _sensitivity(problem: Problem, settings: ReturnSettings, t_release: float, released: ReleaseState,
                 flight: Flight) -> tuple[LandingSensitivity | None, str]:
    """The landing sensitivity from the releases at ``t_rel -+ dt`` of re-run deployments, and a note."""
    dt = settings.sensitivity_step
    if flight.status is not FlightStatus.LANDED:
        return None, f"not computed: the nominal flight ended as {flight.status.code}, not landed"
    releases = []
    for t in (t_release - dt, t_release + dt):
        shifted = dataclasses.replace(problem, release=PhaseEnd("time", t, "increasing"),
                                      duration=max(problem.duration, t + dt))
        trajectory = run(shifted)
        if trajectory.status is not RunStatus.RELEASED:
            return None, (f"not computed: a release at t = {t:.6g} s is not in the last phase (the deployment "
                          f"re-run ended as {trajectory.status.code}); choose a smaller capsule.sensitivity_step")
        shifted_state = release_state(trajectory.state[-1], problem.params, released.plane)
        releases.append((float(trajectory.time[-1]), shifted_state.end_position, shifted_state.end_velocity))
    releases.insert(1, (t_release, released.end_position, released.end_velocity))
    try:
        sensitivity = landing_sensitivity_from_states(settings.flight, releases, settings.greenwich_angle_at_epoch)
    except CapsuleError as exc:
        return None, f"not computed: {exc}"
    return sensitivity, SENSITIVITY_NOTE
