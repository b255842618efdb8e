"""A tether-assisted return in one run: deployment to the release, the capsule's flight to the ground.

:func:`simulate_return` runs a scenario with ``[release]`` and ``[capsule]`` tables (what
:func:`tethersim.simulate` dispatches to) and returns one xarray Dataset:

- the deployment on the dimension ``time``, exactly as :func:`tethersim.simulation.simulate`
  gives it (its phases in ``segment`` and ``phase_names``), ending at the located release
  (status ``released``, event ``release``);
- the capsule's flight on its own dimension ``capsule_time`` [s since the start of the run,
  the epoch], with the coordinate ``capsule_flight_time`` [s since the release] and the
  variables ``capsule_*`` (inertial state, altitude, geodetic latitude, longitude, speeds,
  flight-path angles, drag deceleration, Sutton-Graves heat flux, density, ballistic
  coefficient, downrange), each with ``units`` and ``long_name``;
- the mission outputs and the landing sensitivity as attributes whose names end in their unit
  (``release_time_s``, ``peak_deceleration_m_per_s2``, ``landing_ground_rate_m_per_s``, ...),
  and the same as JSON (``mission_outputs``, ``landing_sensitivity``), with the release state
  (``release_state``), the flight's events (``capsule_events``), the capsule settings
  (``capsule_settings``), the two phases of the mission (``mission_phases``), the status of
  the whole (``mission_status``: ``landed``, a flight status ``skip_out``, ``in_orbit``,
  ``time_limit``, ``non_finite``, or ``not_released``) and a summary (``mission_summary``).

The chain (derivations in ``docs/return.md``): the model state of the last deployment sample,
at the located release, gives the end body's inertial state (``tethersim.capsule.release``,
the orbit plane of ``[capsule]``); ``tethersim.capsule.flight`` propagates it to the ground;
``tethersim.capsule.entry.mission_outputs`` reads the flight.

Landing sensitivity to the release time: the deployment is run again with the release at the
times ``t_rel - dt`` and ``t_rel + dt`` (a ``time`` release in the last phase, located
exactly), the capsule is flown from each of the three release states, and the landing point's
central differences are taken (:func:`tethersim.capsule.entry.landing_sensitivity_from_states`).
Held fixed: the deployment up to the last phase, the last phase's law (the tether goes on
swinging under it until the shifted release), the orbit plane, the epoch and its Greenwich
angle, the capsule and the atmosphere. Not held fixed: the release state (the model's own
state at the shifted instant) and the Earth's rotation angle at the release, which follows
the release time. A release ``dt`` later than the start of the last phase is not possible;
the sensitivity is then NaN with a note (``landing_sensitivity_note``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from tethersim.capsule.entry import (
    STANDARD_GRAVITY,
    LandingSensitivity,
    MissionOutputs,
    earth_fixed,
    geodetic_coordinates,
    great_circle_distance,
    greenwich_angle,
    landing_sensitivity_from_states,
    mission_outputs,
    sutton_graves_heat_flux,
)
from tethersim.capsule.errors import CapsuleError
from tethersim.capsule.flight import Flight, FlightStatus, altitude, propagate_flight, relative_velocity
from tethersim.capsule.release import ReleaseState, orbital_frame_states, release_state
from tethersim.capsule.settings import ReturnSettings
from tethersim.integrate.problem import PhaseEnd, Problem, RunStatus

if TYPE_CHECKING:
    from tethersim.scenario import Scenario

__all__ = [
    "MISSION_STATUSES",
    "format_mission_summary",
    "mission_summary",
    "simulate_return",
]

#: Values of the ``mission_status`` attribute besides the flight statuses.
MISSION_STATUSES = ("landed", "skip_out", "in_orbit", "time_limit", "non_finite", "not_released")

_STATE = ("r", "r_dot", "theta", "theta_dot", "l", "l_dot", "phi", "phi_dot", "alpha", "alpha_dot")

#: Units and long names of the capsule variables.
CAPSULE_METADATA: dict[str, tuple[str, str]] = {
    "capsule_x_inertial": ("m", "capsule position along x of the Earth-centred inertial frame (x to the equinox of the "
                                "epoch's Greenwich angle, z the rotation axis)"),
    "capsule_y_inertial": ("m", "capsule position along y of the Earth-centred inertial frame"),
    "capsule_z_inertial": ("m", "capsule position along z (the Earth's rotation axis) of the inertial frame"),
    "capsule_x_dot_inertial": ("m s-1", "capsule velocity along x of the Earth-centred inertial frame"),
    "capsule_y_dot_inertial": ("m s-1", "capsule velocity along y of the Earth-centred inertial frame"),
    "capsule_z_dot_inertial": ("m s-1", "capsule velocity along z of the Earth-centred inertial frame"),
    "capsule_altitude": ("m", "capsule altitude above the WGS-84 ellipsoid, along the radius"),
    "capsule_latitude": ("rad", "geodetic latitude of the point under the capsule"),
    "capsule_longitude": ("rad", "longitude east of Greenwich of the point under the capsule"),
    "capsule_speed": ("m s-1", "capsule speed in the inertial frame"),
    "capsule_relative_speed": ("m s-1", "capsule speed relative to the rotating atmosphere"),
    "capsule_flight_path_angle": ("rad", "angle of the inertial velocity above the local horizontal"),
    "capsule_relative_flight_path_angle": ("rad", "angle of the velocity relative to the atmosphere above the local "
                                                  "horizontal"),
    "capsule_deceleration": ("m s-2", "drag deceleration rho v_rel^2 / (2 beta)"),
    "capsule_deceleration_g0": ("1", "drag deceleration in units of g0 = 9.80665 m/s^2"),
    "capsule_heat_flux": ("W m-2", "Sutton-Graves stagnation-point heat flux k sqrt(rho / R_n) v_rel^3"),
    "capsule_density": ("kg m-3", "atmospheric density at the capsule"),
    "capsule_ballistic_coefficient": ("kg m-2", "ballistic coefficient m / (C_D A) in force (parachute after it opens)"),
    "capsule_downrange": ("m", "great-circle distance on the mean sphere from the point under the release"),
}
CAPSULE_TIME_METADATA = ("s", "time since the start of the run (the epoch), capsule flight")
CAPSULE_FLIGHT_TIME_METADATA = ("s", "time since the release")


# --------------------------------------------------------------------------------------------
# The chain
# --------------------------------------------------------------------------------------------


def simulate_return(
    scenario: Scenario | str | os.PathLike[str],
    *,
    law: Any = None,
    engine: str | None = None,
    progress: Callable[[float], None] | None = None,
    accelerometer_body: tuple[float, float] | None = None,
) -> xr.Dataset:
    """Run the deployment to the release, fly the capsule to the ground, and return one Dataset.

    Parameters
    ----------
    scenario : Scenario, str or path-like
        A scenario with ``[release]`` and ``[capsule]`` tables, or the path of its file.
    law : None
        Not supported for a return (a law override would change the deployment that the
        release belongs to); give ``None``.
    engine : {"heyoka", "scipy"}, optional
        Replaces the scenario's engine (deployment and sensitivity runs).
    progress : callable, optional
        Called with the fraction of the deployment done, in [0, 1].
    accelerometer_body : (float, float), optional
        As in :func:`tethersim.simulation.simulate` [m].

    Returns
    -------
    xarray.Dataset
        See the module notes. ``mission_status`` says how the mission ended.

    Raises
    ------
    ValueError
        If the scenario has no ``[release]`` or ``[capsule]``, or ``law`` is given.
    """
    from tethersim.results import summary
    from tethersim.scenario import Scenario
    from tethersim.simulation import simulate

    if isinstance(scenario, (str, os.PathLike)):
        scenario = Scenario.from_toml(Path(scenario))
    if scenario.release is None or scenario.capsule is None:
        raise ValueError(f"scenario {scenario.name!r}: a return needs the [release] and [capsule] tables")
    if law is not None:
        raise ValueError("law: a return scenario cannot replace its deployment law; change its [[phases]]")
    settings = scenario.capsule.build()
    problem = scenario.to_problem()
    point = accelerometer_body if accelerometer_body is not None else scenario.accelerometer_point()
    # A Problem is never dispatched back here: simulate runs the deployment to the release.
    ds = simulate(problem, engine=engine, progress=progress, accelerometer_body=point)
    ds.attrs.update(title=f"tethersim run of {scenario.name}", scenario_name=scenario.name,
                    scenario_sha256=scenario.sha256, scenario_toml=scenario.text)
    ds.attrs["summary"] = json.dumps(summary(ds))
    if engine is not None:
        problem = dataclasses.replace(problem, solver=dataclasses.replace(problem.solver, engine=engine))
    return add_return(ds, problem, settings)


def add_return(ds: xr.Dataset, problem: Problem, settings: ReturnSettings) -> xr.Dataset:
    """The deployment ``ds`` of ``problem`` (ended by its release) with the capsule's flight added.

    Parameters
    ----------
    ds : xarray.Dataset
        The deployment's result (:func:`tethersim.simulation.simulate` of ``problem``).
    problem : Problem
        With ``release`` set; also used for the sensitivity runs.
    settings : ReturnSettings

    Returns
    -------
    xarray.Dataset
        ``ds`` with the ``capsule_time`` variables and the mission attributes; if the
        deployment did not end at the release, ``ds`` with ``mission_status = "not_released"``.
    """
    if problem.release is None:
        raise ValueError("problem.release is None: nothing releases the end body")
    ds = ds.copy()
    ds.attrs["capsule_settings"] = json.dumps(_settings_description(settings))
    if ds.attrs.get("status") != RunStatus.RELEASED.code:
        message = (f"not_released: the deployment ended as {ds.attrs.get('status')!r} before the release condition "
                   f"({problem.release.describe()}) was met")
        ds.attrs.update(mission_status="not_released", mission_status_message=message)
        ds.attrs["mission_summary"] = json.dumps(mission_summary(ds))
        return ds
    t_release = float(ds["time"].values[-1])
    state = [float(ds[name].values[-1]) for name in _STATE]
    plane = settings.plane(float(ds["theta"].values[0]))
    released = release_state(state, problem.params, plane)
    flight = propagate_flight(settings.flight, released.end_position, released.end_velocity)
    outputs = mission_outputs(flight, t_release, settings.greenwich_angle_at_epoch)
    sensitivity, note = _sensitivity(problem, settings, t_release, released, flight)

    ds = ds.assign_coords(_capsule_coordinates(flight, t_release))
    for name, values in _capsule_variables(flight, outputs, settings).items():
        units, long_name = CAPSULE_METADATA[name]
        ds[name] = xr.Variable(("capsule_time",), values, {"units": units, "long_name": long_name})
    status = flight.status.code
    ds.attrs.update(mission_status=status, mission_status_message=flight.status.value,
                    capsule_status=status, capsule_status_message=flight.status.value)
    quantities = _mission_quantities(ds, problem, released, outputs, sensitivity, settings)
    for name, (value, _) in quantities.items():
        ds.attrs[name] = value
    ds.attrs["mission_outputs"] = json.dumps({name: {"value": value, "units": units}
                                              for name, (value, units) in quantities.items()})
    ds.attrs["landing_sensitivity"] = json.dumps(_sensitivity_description(sensitivity, settings))
    ds.attrs["landing_sensitivity_note"] = note
    ds.attrs["release_state"] = json.dumps(_release_description(released, state, problem))
    ds.attrs["capsule_events"] = json.dumps([
        {"time_since_release": e.time, "kind": e.kind, "altitude": float(altitude(e.position, settings.flight.body)),
         "units": {"time_since_release": "s", "altitude": "m"}} for e in flight.events])
    ds.attrs["mission_phases"] = json.dumps([
        {"name": "deployment", "dimension": "time", "start": float(ds["time"].values[0]), "end": t_release,
         "units": "s", "phases": json.loads(ds.attrs.get("phase_names", "[]"))},
        {"name": "capsule flight", "dimension": "capsule_time", "start": t_release,
         "end": t_release + flight.final_time, "units": "s", "status": status},
    ])
    ds.attrs["mission_summary"] = json.dumps(mission_summary(ds))
    return ds


def _sensitivity(problem: Problem, settings: ReturnSettings, t_release: float, released: ReleaseState,
                 flight: Flight) -> tuple[LandingSensitivity | None, str]:
    """The landing sensitivity from the releases at ``t_rel -+ dt`` of re-run deployments, and a note."""
    from tethersim.integrate import run

    dt = settings.sensitivity_step
    held = ("deployment re-run with a time release at t_rel - dt and t_rel + dt in its last phase; held fixed: the "
            "phases and their laws, the orbit plane, the epoch and its Greenwich angle, the capsule, the atmosphere; "
            "the release state and the Earth's rotation angle follow the release time")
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
    return sensitivity, held


# --------------------------------------------------------------------------------------------
# Dataset pieces
# --------------------------------------------------------------------------------------------


def _capsule_coordinates(flight: Flight, t_release: float) -> dict[str, xr.Variable]:
    return {
        "capsule_time": xr.Variable(("capsule_time",), t_release + flight.time,
                                    {"units": CAPSULE_TIME_METADATA[0], "long_name": CAPSULE_TIME_METADATA[1]}),
        "capsule_flight_time": xr.Variable(("capsule_time",), np.array(flight.time, dtype=float),
                                           {"units": CAPSULE_FLIGHT_TIME_METADATA[0],
                                            "long_name": CAPSULE_FLIGHT_TIME_METADATA[1]}),
    }


def _path_angle(position: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    radial = np.einsum("ij,ij->i", position, velocity)
    return np.arcsin(radial / (np.linalg.norm(position, axis=1) * np.linalg.norm(velocity, axis=1)))


def _capsule_variables(flight: Flight, outputs: MissionOutputs, settings: ReturnSettings) -> dict[str, np.ndarray]:
    """The ``capsule_*`` time series of a flight (SI)."""
    body = settings.flight.body
    r, v = flight.position, flight.velocity
    t_since_epoch = outputs.release_point.time + flight.time
    fixed = np.array([earth_fixed(p, greenwich_angle(settings.greenwich_angle_at_epoch, t, body.rotation_rate))
                      for p, t in zip(r, t_since_epoch)])
    geodetic = np.array([geodetic_coordinates(p, body)[:2] for p in fixed])
    v_rel = relative_velocity(r, v, body)
    h = flight.altitude
    density = np.asarray(settings.flight.atmosphere.density(h), dtype=float)
    relative_speed = np.linalg.norm(v_rel, axis=1)
    deceleration = flight.drag_acceleration
    start = outputs.release_point.position_fixed
    downrange = np.array([great_circle_distance(start, p, body.mean_radius) for p in fixed])
    return {
        "capsule_x_inertial": r[:, 0], "capsule_y_inertial": r[:, 1], "capsule_z_inertial": r[:, 2],
        "capsule_x_dot_inertial": v[:, 0], "capsule_y_dot_inertial": v[:, 1], "capsule_z_dot_inertial": v[:, 2],
        "capsule_altitude": h,
        "capsule_latitude": geodetic[:, 0],
        "capsule_longitude": geodetic[:, 1],
        "capsule_speed": np.linalg.norm(v, axis=1),
        "capsule_relative_speed": relative_speed,
        "capsule_flight_path_angle": _path_angle(r, v),
        "capsule_relative_flight_path_angle": _path_angle(r, v_rel),
        "capsule_deceleration": deceleration,
        "capsule_deceleration_g0": deceleration / STANDARD_GRAVITY,
        "capsule_heat_flux": np.asarray(sutton_graves_heat_flux(density, relative_speed,
                                                                settings.flight.capsule.nose_radius), dtype=float),
        "capsule_density": density,
        "capsule_ballistic_coefficient": np.asarray(flight.ballistic_coefficient, dtype=float),
        "capsule_downrange": downrange,
    }


def _mission_quantities(ds: xr.Dataset, problem: Problem, released: ReleaseState, outputs: MissionOutputs,
                        sensitivity: LandingSensitivity | None, settings: ReturnSettings
                        ) -> dict[str, tuple[float, str]]:
    """``{attribute name (ending in its unit): (value, UDUNITS units)}`` of the mission.

    Every altitude is geodetic (above the reference ellipsoid along its normal; see
    :mod:`tethersim.capsule.entry`); the orbits' perigee and apogee radii are given beside
    their geodetic altitudes.
    """
    from tethersim.capsule.entry import geodetic_altitude

    body = settings.flight.body
    nan = math.nan
    landing = outputs.landing
    spacecraft = released.remaining_elements
    q: dict[str, tuple[float, str]] = {
        "release_time_s": (float(ds["time"].values[-1]), "s"),
        "release_length_m": (float(ds["l"].values[-1]), "m"),
        "release_angle_rad": (float(ds["phi"].values[-1]), "rad"),
        "release_angle_rate_rad_per_s": (float(ds["phi_dot"].values[-1]), "rad s-1"),
        "release_geodetic_altitude_m": (outputs.release_geodetic_altitude, "m"),
        "release_speed_m_per_s": (released.end_speed, "m s-1"),
        "release_local_circular_speed_m_per_s": (released.local_circular_speed, "m s-1"),
        "release_velocity_deficit_m_per_s": (outputs.velocity_deficit, "m s-1"),
        "release_flight_path_angle_rad": (released.end_flight_path_angle, "rad"),
        "release_latitude_rad": (outputs.release_point.geodetic_latitude, "rad"),
        "release_longitude_rad": (outputs.release_point.longitude, "rad"),
        "capsule_perigee_geodetic_altitude_m": (outputs.perigee_geodetic_altitude, "m"),
        "capsule_apogee_geodetic_altitude_m": (outputs.apogee_geodetic_altitude, "m"),
        "capsule_perigee_radius_m": (outputs.perigee_radius, "m"),
        "capsule_apogee_radius_m": (outputs.apogee_radius, "m"),
        "capsule_period_s": (outputs.period, "s"),
        "spacecraft_perigee_geodetic_altitude_after_release_m": (geodetic_altitude(spacecraft.perigee_position, body),
                                                                 "m"),
        "spacecraft_apogee_geodetic_altitude_after_release_m": (geodetic_altitude(spacecraft.apogee_position, body),
                                                                "m"),
        "spacecraft_perigee_radius_after_release_m": (spacecraft.perigee_radius, "m"),
        "spacecraft_apogee_radius_after_release_m": (spacecraft.apogee_radius, "m"),
        "entry_geodetic_altitude_m": (outputs.entry_geodetic_altitude, "m"),
        "entry_time_since_release_s": (outputs.entry_time, "s"),
        "entry_speed_m_per_s": (outputs.entry_speed, "m s-1"),
        "entry_flight_path_angle_rad": (outputs.entry_flight_path_angle, "rad"),
        "entry_relative_speed_m_per_s": (outputs.entry_relative_speed, "m s-1"),
        "entry_relative_flight_path_angle_rad": (outputs.entry_relative_flight_path_angle, "rad"),
        "peak_deceleration_m_per_s2": (outputs.peak_deceleration, "m s-2"),
        "peak_deceleration_g0": (outputs.peak_deceleration_g, "1"),
        "peak_deceleration_geodetic_altitude_m": (outputs.peak_deceleration_geodetic_altitude, "m"),
        "peak_deceleration_time_since_release_s": (outputs.peak_deceleration_time, "s"),
        "parachute_opening_deceleration_m_per_s2": (outputs.parachute_opening_deceleration, "m s-2"),
        "peak_heat_flux_w_per_m2": (outputs.peak_heat_flux, "W m-2"),
        "peak_heat_flux_geodetic_altitude_m": (outputs.peak_heat_flux_geodetic_altitude, "m"),
        "peak_heat_flux_time_since_release_s": (outputs.peak_heat_flux_time, "s"),
        "flight_time_s": (outputs.flight_time, "s"),
        "downrange_m": (outputs.downrange, "m"),
        "landing_latitude_rad": (landing.geodetic_latitude if landing else nan, "rad"),
        "landing_longitude_rad": (landing.longitude if landing else nan, "rad"),
        "landing_time_s": (landing.time if landing else nan, "s"),
        "sensitivity_time_step_s": (settings.sensitivity_step, "s"),
        "landing_latitude_rate_rad_per_s": (sensitivity.latitude_rate if sensitivity else nan, "rad s-1"),
        "landing_longitude_rate_rad_per_s": (sensitivity.longitude_rate if sensitivity else nan, "rad s-1"),
        "landing_time_rate": (sensitivity.landing_time_rate if sensitivity else nan, "1"),
        "landing_ground_rate_m_per_s": (sensitivity.ground_rate if sensitivity else nan, "m s-1"),
    }
    return {name: (float(value), units) for name, (value, units) in q.items()}


def _settings_description(settings: ReturnSettings) -> dict[str, Any]:
    flight = settings.flight
    chute = flight.capsule.parachute
    return {
        "ballistic_coefficient": {"value": flight.capsule.ballistic_coefficient, "units": "kg m-2"},
        "nose_radius": {"value": flight.capsule.nose_radius, "units": "m"},
        "parachute_altitude": {"value": chute.deployment_altitude if chute else None, "units": "m"},
        "parachute_ballistic_coefficient": {"value": chute.ballistic_coefficient if chute else None, "units": "kg m-2"},
        "entry_interface_altitude": {"value": flight.entry_interface_altitude, "units": "m"},
        "inclination": {"value": settings.inclination, "units": "rad"},
        "node": {"value": settings.raan, "units": "rad"},
        "argument_of_latitude_at_epoch": {"value": settings.argument_of_latitude_at_epoch, "units": "rad"},
        "greenwich_angle_at_epoch": {"value": settings.greenwich_angle_at_epoch, "units": "rad"},
        "sensitivity_step": {"value": settings.sensitivity_step, "units": "s"},
        "time_limit": {"value": flight.time_limit, "units": "s"},
        "output_step": {"value": flight.sample_interval, "units": "s"},
        "atmosphere": repr(flight.atmosphere),
        "body": flight.body.name,
        "rotation_rate": {"value": flight.body.rotation_rate, "units": "rad s-1"},
    }


def _sensitivity_description(sensitivity: LandingSensitivity | None, settings: ReturnSettings) -> dict[str, Any]:
    if sensitivity is None:
        return {"time_step": {"value": settings.sensitivity_step, "units": "s"}, "releases": []}
    return {
        "time_step": {"value": settings.sensitivity_step, "units": "s"},
        "releases": [{"release_time": float(t), "landing_latitude": p.geodetic_latitude,
                      "landing_longitude": p.longitude, "landing_time": p.time,
                      "units": {"release_time": "s", "landing_latitude": "rad", "landing_longitude": "rad",
                                "landing_time": "s"}}
                     for t, p in zip(sensitivity.release_times, sensitivity.landings)],
        "latitude_rate": {"value": sensitivity.latitude_rate, "units": "rad s-1"},
        "longitude_rate": {"value": sensitivity.longitude_rate, "units": "rad s-1"},
        "landing_time_rate": {"value": sensitivity.landing_time_rate, "units": "1"},
        "ground_rate": {"value": sensitivity.ground_rate, "units": "m s-1"},
    }


def _release_description(released: ReleaseState, state: list[float], problem: Problem) -> dict[str, Any]:
    """Inertial states at the release and the end body's rate in the orbital frame (JSON-ready)."""
    end_orbital = orbital_frame_states(state, problem.params)["end"]

    def vector(values: np.ndarray, units: str) -> dict[str, Any]:
        return {"value": [float(c) for c in values], "units": units}

    return {
        "frame": "Earth-centred inertial",
        "capsule_position": vector(released.end_position, "m"),
        "capsule_velocity": vector(released.end_velocity, "m s-1"),
        "spacecraft_position": vector(released.spacecraft_position, "m"),
        "spacecraft_velocity": vector(released.spacecraft_velocity, "m s-1"),
        "remaining_position": vector(released.remaining_position, "m"),
        "remaining_velocity": vector(released.remaining_velocity, "m s-1"),
        "centre_position": vector(released.centre_position, "m"),
        "centre_velocity": vector(released.centre_velocity, "m s-1"),
        "end_position_orbital": vector(end_orbital[0], "m"),
        "end_rate_orbital": vector(end_orbital[1], "m s-1"),
        "model_state": {name: value for name, value in zip(_STATE, state)},
    }


# --------------------------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------------------------


def mission_summary(ds: xr.Dataset) -> dict[str, Any]:
    """The numbers of a return a person looks at first (from the attributes of ``ds``).

    Returns
    -------
    dict
        ``mission_status`` and ``mission_status_message``; ``landed`` (bool); and, when the
        end body was released, ``release_time_s``, ``release_length_m``, ``release_angle_deg``,
        ``release_geodetic_altitude_m``, ``release_velocity_deficit_m_per_s``, the capsule's
        perigee and apogee (``capsule_perigee_geodetic_altitude_m``, ``..._radius_m``),
        ``entry_speed_m_per_s``, ``entry_flight_path_angle_deg``, ``peak_deceleration_g0``,
        ``peak_deceleration_geodetic_altitude_m``, ``peak_heat_flux_w_per_m2``,
        ``peak_heat_flux_geodetic_altitude_m``, ``flight_time_s``, ``downrange_m``,
        ``landing_latitude_deg``, ``landing_longitude_deg``, ``landing_ground_rate_m_per_s``
        (the sensitivity of the landing point to the release time), ``landing_time_rate``,
        ``sensitivity_time_step_s``, and the spacecraft's perigee and apogee after the
        release (``spacecraft_perigee_geodetic_altitude_after_release_m``, ...). Every
        altitude is geodetic.
    """
    a = ds.attrs
    status = str(a.get("mission_status", "unknown"))
    out: dict[str, Any] = {"mission_status": status,
                           "mission_status_message": str(a.get("mission_status_message", status)),
                           "landed": status == "landed"}
    if "release_time_s" not in a:
        return out
    for name in ("release_time_s", "release_length_m", "release_velocity_deficit_m_per_s",
                 "release_geodetic_altitude_m", "capsule_perigee_geodetic_altitude_m",
                 "capsule_apogee_geodetic_altitude_m", "capsule_perigee_radius_m", "capsule_apogee_radius_m",
                 "entry_speed_m_per_s", "peak_deceleration_g0", "peak_deceleration_geodetic_altitude_m",
                 "peak_heat_flux_w_per_m2", "peak_heat_flux_geodetic_altitude_m", "flight_time_s", "downrange_m",
                 "landing_ground_rate_m_per_s", "landing_time_rate", "sensitivity_time_step_s",
                 "spacecraft_perigee_geodetic_altitude_after_release_m",
                 "spacecraft_apogee_geodetic_altitude_after_release_m", "spacecraft_perigee_radius_after_release_m",
                 "spacecraft_apogee_radius_after_release_m"):
        out[name] = float(a[name])
    for name in ("release_angle", "entry_flight_path_angle", "landing_latitude", "landing_longitude"):
        out[f"{name}_deg"] = math.degrees(float(a[f"{name}_rad"]))
    out["release_angle_rate_deg_per_s"] = math.degrees(float(a["release_angle_rate_rad_per_s"]))
    return out


def format_mission_summary(summary: Mapping[str, Any]) -> str:
    """A short block of text for a person, from :func:`mission_summary` (altitudes geodetic)."""
    s = summary
    lines = [f"mission           {s['mission_status_message']}"]
    if "release_time_s" not in s:
        return "\n".join(lines)
    lines += [
        f"release           at {s['release_time_s'] / 60:.5g} min, length {s['release_length_m'] / 1e3:.5g} km, "
        f"phi {s['release_angle_deg']:.4g} deg, phi' {s['release_angle_rate_deg_per_s']:.4g} deg/s, "
        f"geodetic altitude {s['release_geodetic_altitude_m'] / 1e3:.5g} km",
        f"velocity deficit  {s['release_velocity_deficit_m_per_s']:.4g} m/s below the local circular speed",
        f"capsule orbit     perigee {s['capsule_perigee_geodetic_altitude_m'] / 1e3:.5g} km, apogee "
        f"{s['capsule_apogee_geodetic_altitude_m'] / 1e3:.5g} km geodetic (radii "
        f"{s['capsule_perigee_radius_m'] / 1e3:.6g} x {s['capsule_apogee_radius_m'] / 1e3:.6g} km)",
        f"spacecraft orbit  after release: perigee "
        f"{s['spacecraft_perigee_geodetic_altitude_after_release_m'] / 1e3:.5g} km, apogee "
        f"{s['spacecraft_apogee_geodetic_altitude_after_release_m'] / 1e3:.5g} km geodetic (radii "
        f"{s['spacecraft_perigee_radius_after_release_m'] / 1e3:.6g} x "
        f"{s['spacecraft_apogee_radius_after_release_m'] / 1e3:.6g} km)",
        f"entry (interface) {s['entry_speed_m_per_s']:.5g} m/s, flight-path angle {s['entry_flight_path_angle_deg']:.4g} deg",
        f"peak deceleration {s['peak_deceleration_g0']:.4g} g at "
        f"{s['peak_deceleration_geodetic_altitude_m'] / 1e3:.4g} km",
        f"peak heat flux    {s['peak_heat_flux_w_per_m2'] / 1e6:.4g} MW/m^2 at "
        f"{s['peak_heat_flux_geodetic_altitude_m'] / 1e3:.4g} km (Sutton-Graves)",
        f"flight            {s['flight_time_s'] / 60:.5g} min, downrange {s['downrange_m'] / 1e3:.6g} km",
        f"landing           {s['landing_latitude_deg']:.4f} deg N, {s['landing_longitude_deg']:.4f} deg E",
        f"sensitivity       {s['landing_ground_rate_m_per_s'] / 1e3:.4g} km of ground per s of release-time "
        f"error (+-{s['sensitivity_time_step_s']:.3g} s), landing {s['landing_time_rate']:.4g} s later per s",
    ]
    return "\n".join(lines)
