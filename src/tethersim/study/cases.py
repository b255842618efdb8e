"""One case of a study: its scenario built and checked, run with :func:`tethersim.simulate`,
reduced to its status, its metrics and its histories on the common time grid.

A case never raises: a drawn value that the scenario refuses gives the status ``invalid`` with
the scenario's messages, an exception of the run the status ``error`` with its type and message;
the study goes on. Everything here is plain numpy, so that a case runs the same on any worker.
"""

from __future__ import annotations

import json
import math
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tethersim.io.scenario import ScenarioError
from tethersim.io.study import Study
from tethersim.mission.earth import EARTH
from tethersim.simulation import simulate
from tethersim.study.metrics import LandingFrame, case_metrics, metric_names

__all__ = ["ERROR", "INVALID", "CaseResult", "Nominal", "empty_result", "nominal", "run_case"]

#: Status of a case whose scenario refuses a drawn value (its messages are the case's message).
INVALID = "invalid"

#: Status of a case whose run raised (the exception's type and message are the case's message).
ERROR = "error"


@dataclass(frozen=True)
class CaseResult:
    """What a study keeps of one case.

    Attributes
    ----------
    case : int
    status, status_message : str
        The run's status code (:class:`tethersim.integrate.problem.RunStatus`), or
        :data:`INVALID` or :data:`ERROR`, and its message.
    mission_status, mission_status_message : str
        How a return's mission ended (``""`` for a deployment, an invalid or a failed case).
    metrics : dict
        Metric name -> value (NaN where the case has none).
    histories : dict
        Variable -> values on the study's common time grid (NaN after the case's end).
    """

    case: int
    status: str
    status_message: str
    mission_status: str
    mission_status_message: str
    metrics: Mapping[str, float]
    histories: Mapping[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class Nominal:
    """The nominal case: what the cases are compared with and share.

    Attributes
    ----------
    is_return : bool
    frame : LandingFrame or None
        The nominal landing and flight direction (a return that landed), else None.
    history_time : ndarray
        The common time grid of the histories [s] (empty without histories).
    summary : dict
        The nominal run's summary.
    variables : dict
        The variables of the nominal result on its ``time`` dimension, with their units.
    """

    is_return: bool
    frame: LandingFrame | None
    history_time: np.ndarray
    summary: Mapping[str, Any]
    variables: Mapping[str, str]


def nominal(study: Study) -> Nominal:
    """Run the study's nominal scenario (unchanged) and derive what the cases share."""
    ds = simulate(study.nominal_scenario())
    is_return = "mission_summary" in ds.attrs
    frame = None
    if is_return and ds.attrs.get("mission_status") == "landed":
        release = (float(ds["capsule_latitude"].values[0]), float(ds["capsule_longitude"].values[0]))
        landing = (float(ds.attrs["landing_latitude_rad"]), float(ds.attrs["landing_longitude_rad"]))
        frame = LandingFrame.from_points(release, landing, EARTH.mean_radius)
    history_time = np.zeros(0)
    if study.histories and study.history_step is not None:
        end = float(ds["time"].values[-1])
        history_time = np.arange(0.0, end + 0.5 * study.history_step, study.history_step)
    variables = {str(name): str(variable.attrs.get("units", "1")) for name, variable in ds.variables.items()
                 if variable.dims == ("time",)}
    return Nominal(is_return, frame, history_time, json.loads(ds.attrs["summary"]), variables)


def empty_result(study: Study, case: int, nominal_case: Nominal, status: str, message: str) -> CaseResult:
    """A case without a run: NaN metrics and histories, ``status`` and ``message``."""
    metrics = {name: math.nan for name in metric_names(nominal_case.is_return)}
    histories = {name: np.full(nominal_case.history_time.size, np.nan) for name in study.histories}
    return CaseResult(case, status, message, "", "", metrics, histories)


def run_case(study: Study, case: int, nominal_case: Nominal) -> CaseResult:
    """Run case ``case`` of ``study`` and reduce it to a :class:`CaseResult` (never raises)."""
    try:
        scenario = study.case_scenario(case)
    except ScenarioError as exc:
        return empty_result(study, case, nominal_case, INVALID, "; ".join(exc.errors))
    try:
        ds = simulate(scenario)
    except Exception as exc:  # noqa: BLE001 - a failing case is data; the study goes on
        last = traceback.extract_tb(exc.__traceback__)[-1]
        return empty_result(study, case, nominal_case, ERROR,
                      f"{type(exc).__name__}: {exc} (at {last.filename}:{last.lineno})")
    summary = json.loads(ds.attrs["summary"])
    mission = json.loads(ds.attrs["mission_summary"]) if "mission_summary" in ds.attrs else None
    landing = None
    if mission is not None and mission.get("landed"):
        landing = (float(ds.attrs["landing_latitude_rad"]), float(ds.attrs["landing_longitude_rad"]))
    metrics = case_metrics(summary, mission, nominal_case.frame, landing)
    histories = {}
    if study.histories:
        time = np.asarray(ds["time"].values, dtype=float)
        for name in study.histories:
            values = np.interp(nominal_case.history_time, time, np.asarray(ds[name].values, dtype=float))
            histories[name] = np.where(nominal_case.history_time <= time[-1], values, np.nan)
    return CaseResult(case, str(summary["status"]), str(summary["status_message"]),
                      str(mission["mission_status"]) if mission else "",
                      str(mission["mission_status_message"]) if mission else "", metrics, histories)
