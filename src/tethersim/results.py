"""Results of a run as a self-describing xarray Dataset, and its files.

:func:`to_dataset` turns what an engine returns (a :class:`~tethersim.integrate.problem.Trajectory`)
into an :class:`xarray.Dataset` on the dimension ``time`` [s]:

- the state variables ``r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot``,
- ``tension`` [N], ``tension_work`` [J], ``segment`` (index of the law segment),
- the derived outputs of :func:`tethersim.model.derived_outputs` (first integral, energy,
  moments, positions in the orbital frame, ...),
- the coordinate ``time_orbits`` (time in periods of the reference orbit).

Every variable and coordinate carries ``units`` (SI, UDUNITS syntax: ``"m s-1"``,
``"kg m2 s-1"``; ``"1"`` for a pure number) and ``long_name``. The global attributes record
the provenance of the run: the full scenario text and its SHA-256, the tethersim version,
formulation, orbit, engine, tolerance, wall time, number of steps, how the run ended
(``status``, ``status_message``), the located ``events`` (a JSON list), the physical
parameters and the creation time.

netCDF attributes cannot hold booleans or None. Booleans are stored as the integers 0 and 1
(``dimensionless``); an attribute that does not apply (``target_length_m`` without a target)
is absent. Structured values are JSON strings (``events``, ``parameters``, ``law_parameters``,
``orbit_parameters``, ``initial_state``).

Files: :func:`write_netcdf` (netCDF-4 through h5netcdf) and :func:`write_csv` write to a
temporary file in the destination folder and rename it into place, so that a failure never
leaves a half-written file nor replaces a good one. :func:`read_result` reads a file back.
:func:`summary` and :func:`format_summary` give the few numbers a person looks at first.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import fields, is_dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from tethersim.model import OUTPUT_METADATA, derived_outputs
from tethersim.model.microacceleration import STANDARD_GRAVITY

if TYPE_CHECKING:
    from tethersim.control.tension import TensionLaw
    from tethersim.integrate.problem import Problem, Trajectory

__all__ = [
    "MODEL_RANGE_LENGTH_OVER_RADIUS",
    "REQUIRED_VARIABLES",
    "STATE_METADATA",
    "ResultFileError",
    "atomic_output",
    "events_of",
    "format_summary",
    "read_result",
    "summary",
    "tethersim_version",
    "to_dataset",
    "udunits",
    "write_csv",
    "write_netcdf",
]

#: Units (UDUNITS syntax) and long names of the state variables, in state order.
STATE_METADATA: dict[str, tuple[str, str]] = {
    "r": ("m", "distance from the planet's centre to the system centre of mass"),
    "r_dot": ("m s-1", "radial velocity of the system centre of mass"),
    "theta": ("rad", "true anomaly of the system centre of mass"),
    "theta_dot": ("rad s-1", "rate of the true anomaly"),
    "l": ("m", "deployed tether length"),
    "l_dot": ("m s-1", "tether deployment rate"),
    "phi": ("rad", "tether angle from the local vertical, positive in the direction of orbital motion"),
    "phi_dot": ("rad s-1", "rate of the tether angle"),
    "alpha": ("rad", "angle of the spacecraft body axis from the tether"),
    "alpha_dot": ("rad s-1", "rate of the spacecraft angle from the tether"),
}

#: Units and long names of the other variables the engines return.
TRAJECTORY_METADATA: dict[str, tuple[str, str]] = {
    "tension": ("N", "tether tension P of the length equation, positive in traction"),
    "exit_tension": ("N", "tether tension at the deployer exit, P + rho l_dot^2 / 2"),
    "tension_work": ("J", "work of the tension's generalised forces since the start"),
    "segment": ("1", "index of the phase in force (names in the attribute phase_names; an event sample "
                     "belongs to the phase that ended there)"),
    "tension_mode": ("1", "what sets the tension (flag_meanings): the law, the deployer's floor or "
                          "ceiling, or clipped to zero (slack)"),
    "control_torque": ("N m", "attitude-control torque on the spacecraft about the orbit normal"),
    "control_angular_impulse": ("N m s", "time integral of the attitude-control torque since the start"),
    "control_impulse": ("N m s", "time integral of the magnitude of the attitude-control torque since the start"),
    "control_work": ("J", "work of the attitude-control torque since the start (with tension_work, the change "
                          "of energy)"),
}

#: ``l / r`` above which a summary says that the run left the model's range: the neglected
#: third-order gravity (relative size ``l / r``) is then a tenth of the forces or more.
MODEL_RANGE_LENGTH_OVER_RADIUS = 0.1

#: Codes of ``tension_mode`` (CF flag_values / flag_meanings).
TENSION_MODES = ("law", "floor", "ceiling", "clipped")

TIME_METADATA = ("s", "time since the start of the run")
TIME_ORBITS_METADATA = ("1", "time in periods of the reference orbit")

_UNIT_TOKEN = re.compile(r"^([A-Za-z]+)\^?(?:\(?([+-]?\d+)\)?)?$")


def udunits(unit: str) -> str:
    """The unit string ``unit`` in UDUNITS syntax (``"kg m^2/s"`` -> ``"kg m2 s-1"``).

    Accepts products separated by spaces or ``*``/``.``, one ``/`` (everything after it is in
    the denominator), and exponents written ``m2``, ``m^2`` or ``m**2``. ``""``, ``"1"``
    and ``"-"`` give ``"1"``.

    Raises
    ------
    ValueError
        If a factor is not a name with an optional integer exponent.
    """
    text = unit.strip().replace("**", "^")
    if text in ("", "1", "-"):
        return "1"
    numerator, _, denominator = text.partition("/")
    factors: list[str] = []
    for part, sign in ((numerator, 1), (denominator, -1)):
        for token in re.split(r"[\s*·.]+", part.strip()):
            if not token or token == "1":
                continue
            match = _UNIT_TOKEN.match(token)
            if match is None:
                raise ValueError(f"unit {unit!r}: cannot read the factor {token!r}")
            name, exponent = match.group(1), sign * int(match.group(2) or 1)
            factors.append(name if exponent == 1 else f"{name}{exponent}")
    return " ".join(factors) if factors else "1"


def _unit_suffix(unit: str) -> str:
    """Unit as a part of an attribute name: ``"kg m-1"`` -> ``"kg_per_m"``."""
    numerator, denominator = [], []
    factors = udunits(unit)
    for factor in ([] if factors == "1" else factors.split()):
        match = re.match(r"^([A-Za-z]+)(-?\d+)?$", factor)
        assert match is not None
        name, exponent = match.group(1), int(match.group(2) or 1)
        target = numerator if exponent > 0 else denominator
        target.append(name if abs(exponent) == 1 else f"{name}{abs(exponent)}")
    suffix = "_".join(numerator) if numerator else ""
    if denominator:
        suffix = f"{suffix}_per_{'_'.join(denominator)}" if suffix else f"per_{'_'.join(denominator)}"
    return suffix or "1"


def tethersim_version() -> str:
    """Version of tethersim: ``tethersim.__version__``, else the installed distribution's."""
    import tethersim

    version = getattr(tethersim, "__version__", None)
    if version:
        return str(version)
    try:
        from importlib.metadata import PackageNotFoundError, version as package_version

        return package_version("tethersim")
    except (ImportError, PackageNotFoundError):
        return "unknown (not installed)"


def _law_description(law: TensionLaw | None) -> tuple[str, dict[str, Any]]:
    """Name and ``{field: {"value", "units"}}`` of a law (a callable: its qualified name)."""
    if law is None:
        return "", {}
    history = getattr(law, "history", None)
    if history is not None:  # a tabulated law: where its table came from
        return law.name, {"file": history.source, "sha256": history.sha256, "quantity": history.quantity,
                          "interpolation": getattr(law, "interpolation", "cubic_spline"),
                          "samples": int(len(history.time))}
    if not law.compiled and hasattr(law, "function"):
        function = law.function  # type: ignore[attr-defined]
        label = getattr(function, "__qualname__", None) or repr(function)
        module = getattr(function, "__module__", None)
        return law.name, {"function": f"{module}.{label}" if module else label}
    units = tuple(law.units) + ("",) * len(law.parameter_names())
    return law.name, {
        name: {"value": value, "units": udunits(unit)}
        for name, value, unit in zip(law.parameter_names(), law.values(), units)
    }


def _dataclass_values(obj: Any, units: Mapping[str, str]) -> dict[str, Any]:
    """``{field: {"value", "units"}}`` of the float fields of a dataclass."""
    out: dict[str, Any] = {}
    assert is_dataclass(obj)
    for f in fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            out[f.name] = {"value": float(value), "units": units.get(f.name, "1")}
    return out


def _phase_description(phase: Any) -> dict[str, Any]:
    """``{"name", "law", "law_parameters", "ends"}`` of a phase, for the attributes."""
    name, parameters = _law_description(phase.law)
    ends = [{"quantity": end.quantity, "value": end.value, "direction": end.direction} for end in phase.ends]
    return {"name": phase.name, "law": name, "law_parameters": parameters, "ends": ends}


def _controller_values(controller: Any) -> dict[str, Any]:
    """``{field: {"value", "units"}}`` of an attitude controller (``{}`` without one)."""
    if controller is None:
        return {}
    return {name: {"value": value, "units": udunits(unit)}
            for name, value, unit in zip(controller.parameter_names(), controller.values(), controller.units)}


_DEPLOYER_UNITS = {"floor_tension": "N", "floor_rate_coefficient": "N s2 m-2", "maximum_braking": "N"}
_ORBIT_UNITS = {"radius": "m", "r": "m", "r_dot": "m s-1", "theta": "rad", "theta_dot": "rad s-1", "semi_major_axis": "m"}
_INITIAL_UNITS = {name: units for name, (units, _) in STATE_METADATA.items()}


def _attribute_value(name: str, value: Any) -> Any:
    """A value netCDF can store as an attribute: bools become 0/1, numpy scalars Python ones."""
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (str, int, float)):
        return value
    raise TypeError(f"attribute {name!r} = {value!r}: netCDF attributes must be strings or numbers")


def _provenance(
    trajectory: Trajectory,
    problem: Problem,
    scenario_text: str,
    scenario_sha256: str,
    scenario_name: str,
    engine_note: str,
) -> dict[str, Any]:
    params = problem.params
    law_name, law_parameters = _law_description(problem.law)
    after_name, after_parameters = _law_description(problem.events.law_after_target)
    attrs: dict[str, Any] = {
        "title": f"tethersim run of {scenario_name}",
        "tethersim_version": tethersim_version(),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "scenario_name": scenario_name,
        "scenario_sha256": scenario_sha256,
        "scenario_toml": scenario_text,
        "formulation": problem.formulation,
        "orbit": problem.orbit.kind,
        "orbit_parameters": json.dumps(_dataclass_values(problem.orbit, _ORBIT_UNITS)),
        "reference_rate_rad_per_s": problem.reference_rate(),
        "orbital_period_s": problem.orbital_period(),
        "dimensionless": bool(problem.dimensionless),
        "initial_state": json.dumps(_dataclass_values(problem.initial, _INITIAL_UNITS)),
        "law": law_name,
        "law_parameters": json.dumps(law_parameters),
        "phases": json.dumps([_phase_description(phase) for phase in (problem.phases or problem.phase_list())]),
        "phase_names": json.dumps(list(trajectory.phase_names)),
        "tension_reference": problem.tension_reference,
        "deployer": json.dumps(_dataclass_values(problem.deployer, _DEPLOYER_UNITS) if problem.deployer else None),
        "attitude_control": problem.attitude.name if problem.attitude is not None else "none",
        "attitude_parameters": json.dumps(_controller_values(problem.attitude)),
        "law_after_target": after_name,
        "law_after_target_parameters": json.dumps(after_parameters),
        "on_target": problem.events.on_target,
        "on_slack": problem.events.on_slack,
        "target_length_m": problem.events.target_length,
        "duration_s": problem.duration,
        "output_step_s": problem.output_step,
        "engine": trajectory.engine,
        "engine_requested": problem.solver.engine,
        "engine_note": engine_note,
        "tolerance": problem.solver.tolerance,
        "max_steps": problem.solver.max_steps,
        "wall_time_s": float(trajectory.wall_time),
        "n_steps": int(trajectory.n_steps),
        "status": trajectory.status.code,
        "status_message": trajectory.status.value,
        "status_ok": trajectory.status.ok,
        "events": json.dumps(
            [{"time": float(e.time), "kind": e.kind, "detail": e.detail} for e in trajectory.events]
        ),
        "parameters": json.dumps(
            {name: {"value": value, "units": udunits(unit)}
             for name, value, unit in zip(params.names, params.as_tuple(), params.units)}
        ),
    }
    for name, value, unit in zip(params.names, params.as_tuple(), params.units):
        attrs[f"{name}_{_unit_suffix(unit)}"] = float(value)
    return {name: _attribute_value(name, value) for name, value in attrs.items() if value is not None}


def to_dataset(
    trajectory: Trajectory,
    problem: Problem,
    *,
    scenario_text: str,
    scenario_sha256: str,
    scenario_name: str,
    derived: Mapping[str, np.ndarray] | None = None,
    derived_metadata: Mapping[str, tuple[str, str]] | None = None,
    engine_note: str = "",
) -> xr.Dataset:
    """The result of one run as a self-describing Dataset.

    Parameters
    ----------
    trajectory : Trajectory
        What the engine returned.
    problem : Problem
        The problem that was integrated (its parameters, orbit, law and solver settings
        go into the attributes; its orbital period makes ``time_orbits``).
    scenario_text : str
        Full text of the scenario file (TOML), stored as ``scenario_toml``.
    scenario_sha256 : str
        SHA-256 hex digest of ``scenario_text``.
    scenario_name : str
        Name of the scenario.
    derived : mapping of str to ndarray of shape (n,), optional
        Derived outputs in SI units. By default they are computed with
        :func:`tethersim.model.derived_outputs`.
    derived_metadata : mapping of str to (units, long_name), optional
        Units and long names of ``derived``; by default ``tethersim.model.OUTPUT_METADATA``.
        Units are rewritten in UDUNITS syntax.
    engine_note : str, optional
        Why the engine differs from the one requested, if it does (``""`` otherwise).

    Returns
    -------
    xarray.Dataset
        Dimension ``time`` [s], coordinate ``time_orbits`` [1], state variables, ``tension``
        [N], ``tension_work`` [J], ``segment`` [1], the derived outputs, and the provenance
        attributes described in the module docstring.

    Raises
    ------
    ValueError
        If the arrays of the trajectory or of ``derived`` do not have matching lengths, or a
        derived output has no units and long name.
    """
    time = np.asarray(trajectory.time, dtype=float)
    n = time.shape[0]
    state = np.asarray(trajectory.state, dtype=float)
    names = tuple(trajectory.STATE_NAMES)
    if time.ndim != 1 or state.shape != (n, len(names)):
        raise ValueError(f"trajectory: time has shape {time.shape} and state {state.shape}; expected (n,) and (n, {len(names)})")
    if derived is None:
        derived = derived_outputs(problem.formulation, problem.orbit.kind, state, problem.params,
                                  np.asarray(trajectory.tension, dtype=float))
    metadata = dict(OUTPUT_METADATA if derived_metadata is None else derived_metadata)

    variables: dict[str, tuple[np.ndarray, str, str]] = {}
    for column, name in enumerate(names):
        variables[name] = (state[:, column], *STATE_METADATA[name])
    variables["tension"] = (np.asarray(trajectory.tension, dtype=float), *TRAJECTORY_METADATA["tension"])
    variables["tension_work"] = (np.asarray(trajectory.tension_work, dtype=float), *TRAJECTORY_METADATA["tension_work"])
    variables["segment"] = (np.asarray(trajectory.segment).astype(np.int32), *TRAJECTORY_METADATA["segment"])
    l_dot = state[:, names.index("l_dot")]
    variables["exit_tension"] = (np.asarray(trajectory.tension, dtype=float) + 0.5 * problem.params.rho * l_dot**2,
                                 *TRAJECTORY_METADATA["exit_tension"])
    modes = np.asarray(trajectory.tension_mode).astype(str)
    unknown = set(np.unique(modes)) - set(TENSION_MODES)
    if unknown:
        raise ValueError(f"trajectory.tension_mode: unknown modes {sorted(unknown)}; expected {TENSION_MODES}")
    codes = {mode: code for code, mode in enumerate(TENSION_MODES)}
    variables["tension_mode"] = (np.array([codes[mode] for mode in modes], dtype=np.int32),
                                 *TRAJECTORY_METADATA["tension_mode"])
    for name in ("control_torque", "control_angular_impulse", "control_impulse", "control_work"):
        variables[name] = (np.asarray(getattr(trajectory, name), dtype=float), *TRAJECTORY_METADATA[name])
    for name, values in derived.items():
        if name in variables:
            raise ValueError(f"derived output {name!r} has the name of a state or trajectory variable")
        entry = metadata.get(name)
        if entry is None:
            raise ValueError(f"derived output {name!r} has no units and long name")
        units, long_name = entry
        variables[name] = (np.asarray(values, dtype=float), udunits(units), long_name)

    data_vars = {}
    for name, (values, units, long_name) in variables.items():
        if values.shape != (n,):
            raise ValueError(f"{name}: shape {values.shape}, expected ({n},) like the time")
        data_vars[name] = xr.Variable(("time",), values, {"units": units, "long_name": long_name})
    data_vars["tension_mode"].attrs.update(flag_values=np.arange(len(TENSION_MODES), dtype=np.int32),
                                           flag_meanings=" ".join(TENSION_MODES))
    coords = {
        "time": xr.Variable(("time",), time, {"units": TIME_METADATA[0], "long_name": TIME_METADATA[1]}),
        "time_orbits": xr.Variable(("time",), time / problem.orbital_period(),
                                   {"units": TIME_ORBITS_METADATA[0], "long_name": TIME_ORBITS_METADATA[1]}),
    }
    attrs = _provenance(trajectory, problem, scenario_text, scenario_sha256, scenario_name, engine_note)
    ds = xr.Dataset(data_vars, coords=coords, attrs=attrs)
    ds.attrs["summary"] = json.dumps(summary(ds))
    return ds


def _file_mode(path: Path) -> int:
    """Permissions for a new ``path``: those of the file it replaces, else 0o666 less the umask."""
    try:
        return path.stat().st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Context for writing ``path`` atomically: a temporary path in the same folder.

    The body writes the temporary file; when it ends without an exception, the file is
    renamed to ``path`` (an atomic replacement on POSIX). On an exception the temporary
    file is removed and an existing ``path`` is left as it was.

    Raises
    ------
    FileNotFoundError
        If the folder of ``path`` does not exist.
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"cannot write {target}: the folder {folder} does not exist")
    handle, temporary_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    os.close(handle)
    temporary = Path(temporary_name)
    try:
        yield temporary
        os.chmod(temporary, _file_mode(target))
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to a netCDF-4 file (engine h5netcdf), atomically.

    The file is written to a temporary file in the same folder and renamed into place: a
    failure never leaves a half-written file nor replaces an existing one.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    target = Path(path)
    with atomic_output(target) as temporary:
        ds.to_netcdf(temporary, engine="h5netcdf")
    return target


def write_csv(ds: xr.Dataset, path: str | os.PathLike[str], dimension: str = "time") -> Path:
    """Write the variables of ``ds`` along ``dimension`` as CSV, atomically.

    One column per coordinate and data variable on ``dimension`` (default ``time``; a return
    result also has ``capsule_time``), the dimension's coordinate first;
    the header names each column with its units, e.g. ``l [m]``. Floats are written with 17
    significant digits, so the file reads back exactly. Attributes are not written (the
    netCDF file is the complete record).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    if dimension not in ds.dims:
        raise ValueError(f"dimension = {dimension!r}: the result has the dimensions {', '.join(map(str, ds.dims))}")
    names = [dimension] + [name for name in ds.coords if name != dimension and ds[name].dims == (dimension,)]
    names += [name for name in ds.data_vars if ds[name].dims == (dimension,)]
    columns = [np.asarray(ds[name].values) for name in names]
    header = ",".join(f"{name} [{ds[name].attrs.get('units', '?')}]" for name in names)
    formats = ["%d" if np.issubdtype(c.dtype, np.integer) else "%.17g" for c in columns]
    table = np.column_stack([c.astype(float) for c in columns]) if columns else np.empty((0, 0))
    target = Path(path)
    with atomic_output(target) as temporary:
        np.savetxt(temporary, table, fmt=formats, delimiter=",", header=header, comments="", encoding="utf-8")
    return target


class ResultFileError(ValueError):
    """A file is not a tethersim result (not netCDF-4, or without the variables of a run)."""


#: Variables every result has; :func:`read_result` refuses a file without them.
REQUIRED_VARIABLES = ("time", "time_orbits", *STATE_METADATA, "tension")


def read_result(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a result written by :func:`write_netcdf` into memory (the file is closed).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ResultFileError
        If ``path`` is not a netCDF-4 file, or lacks the variables of a tethersim result.
    """
    target = Path(path)
    if not target.is_file():
        raise FileNotFoundError(f"no result file at {target}")
    try:
        with xr.open_dataset(target, engine="h5netcdf", decode_times=False, decode_timedelta=False) as ds:
            loaded = ds.load()
    except OSError as exc:
        raise ResultFileError(f"{target} is not a netCDF-4 file ({exc})") from exc
    missing = [name for name in REQUIRED_VARIABLES if name not in loaded.variables]
    if missing:
        raise ResultFileError(f"{target} is not a tethersim result: it has no {', '.join(missing)}")
    return loaded


def events_of(ds: xr.Dataset) -> list[dict[str, Any]]:
    """Events located during the run: a list of ``{"time" [s], "kind", "detail"}``."""
    return list(json.loads(ds.attrs.get("events", "[]")))


def _largest_magnitude(ds: xr.Dataset, values: np.ndarray) -> tuple[float, float]:
    """Largest ``|values|`` over the finite samples, and its time [orbits] (NaN if none)."""
    magnitude = np.abs(np.asarray(values, dtype=float))
    finite = np.isfinite(magnitude)
    if not finite.any():
        return math.nan, math.nan
    index = int(np.argmax(np.where(finite, magnitude, -np.inf)))
    return float(magnitude[index]), float(ds["time_orbits"].values[index])


def summary(ds: xr.Dataset) -> dict[str, Any]:
    """The few numbers a person looks at first.

    Returns
    -------
    dict
        ``scenario_name``; ``status`` (code) and ``status_message``; ``ok`` (the run ended
        as intended); ``duration_s`` and ``duration_orbits`` (time simulated);
        ``n_samples``; ``n_events``; ``final_length_m`` (last finite length);
        ``max_abs_phi_deg`` and ``max_abs_phi_time_orbits`` (largest tether swing from the
        local vertical); ``max_abs_vertical_angle_deg`` and
        ``max_abs_vertical_angle_time_orbits`` (largest angle of the spacecraft body axis
        from the local vertical, ``|phi + alpha|``); ``peak_tension_n`` and
        ``peak_tension_time_orbits``; ``final_tension_n``; ``wall_time_s``; and

        - ``deployment_time_s``: the time of the last ``target_length`` event (a phase or the
          run ended at a length), else the first time the length reaches 99 % of its largest
          value, NaN if the length did not grow (a retrieval); ``deployment_time_basis`` says
          which;
        - ``final_swing_amplitude_deg``: half the peak-to-peak range of ``phi`` over the last
          in-plane libration period ``T_orbit / sqrt(3)`` of the run (the whole run if shorter);
        - ``max_abs_vertical_rate_deg_per_s``: largest ``|phi_dot + alpha_dot|``;
        - ``max_sensed_acceleration_m_per_s2`` and ``max_sensed_acceleration_g0`` (NaN if the
          result has no ``sensed_acceleration``) and the time of the largest;
        - ``rms_sensed_acceleration_m_per_s2``: RMS of the sensed magnitude over the samples;
        - ``micro_acceleration_peak_frequency_hz`` and ``..._amplitude_m_per_s2``: the largest
          peak (zero frequency excluded) of the body-axis spectra, when the result has them
          (:func:`tethersim.simulation.add_micro_acceleration_spectra`), else NaN;
        - ``control_impulse_n_m_s``: ``int |M_c| dt`` over the run (0 without control);
        - ``max_length_over_radius``: largest ``l / r``. The model's gravity is second order
          in ``l / r``; the neglected third-order terms change the tension and the libration
          by a fraction of about ``l / r`` (``docs/model.md`` section 6: 0.36 % for the demo at
          ``l / r = 0.0037``). :func:`format_summary` flags a run beyond
          :data:`MODEL_RANGE_LENGTH_OVER_RADIUS`.

        Extremes ignore non-finite samples (NaN if there are none).
    """
    from tethersim.integrate.problem import RunStatus

    code = str(ds.attrs.get("status", "unknown"))
    ok = any(status.code == code and status.ok for status in RunStatus)
    time = np.asarray(ds["time"].values, dtype=float)
    time_orbits = np.asarray(ds["time_orbits"].values, dtype=float)
    length = np.asarray(ds["l"].values, dtype=float)
    finite_length = length[np.isfinite(length)]
    phi = np.asarray(ds["phi"].values, dtype=float)
    if "spacecraft_vertical_angle" in ds:
        vertical = np.asarray(ds["spacecraft_vertical_angle"].values, dtype=float)
    else:
        vertical = phi + np.asarray(ds["alpha"].values, dtype=float)
    max_phi, max_phi_time = _largest_magnitude(ds, phi)
    max_vertical, max_vertical_time = _largest_magnitude(ds, vertical)
    tension = np.asarray(ds["tension"].values, dtype=float)
    finite_tension = np.isfinite(tension)
    if finite_tension.any():
        peak_index = int(np.argmax(np.where(finite_tension, tension, -np.inf)))
        peak_tension, peak_time = float(tension[peak_index]), float(time_orbits[peak_index])
    else:
        peak_tension, peak_time = math.nan, math.nan
    finite_t = tension[finite_tension]
    events = events_of(ds)
    at_length = [e["time"] for e in events if e["kind"] == "target_length"]
    if at_length:
        deployment_time, basis = float(at_length[-1]), "target_length event"
    elif finite_length.size and finite_length[-1] <= finite_length[0]:
        deployment_time, basis = math.nan, "no deployment: the length did not grow"
    elif finite_length.size:
        reached = np.flatnonzero(length >= 0.99 * finite_length.max())
        deployment_time, basis = float(time[reached[0]]), "first reached 99 % of the largest length"
    else:
        deployment_time, basis = math.nan, "no finite length"
    period = float(ds.attrs.get("orbital_period_s", math.nan))
    last = time >= time[-1] - period / math.sqrt(3.0) if time.size else np.zeros(0, dtype=bool)
    last_phi = phi[last & np.isfinite(phi)]
    final_swing = 0.5 * float(last_phi.max() - last_phi.min()) if last_phi.size else math.nan
    vertical_rate = np.asarray(ds["phi_dot"].values, dtype=float) + np.asarray(ds["alpha_dot"].values, dtype=float)
    max_rate, _ = _largest_magnitude(ds, vertical_rate)
    if "sensed_acceleration" in ds:
        sensed = np.asarray(ds["sensed_acceleration"].values, dtype=float)
        max_sensed, max_sensed_time = _largest_magnitude(ds, sensed)
        finite_sensed = sensed[np.isfinite(sensed)]
        rms_sensed = float(np.sqrt(np.mean(finite_sensed**2))) if finite_sensed.size else math.nan
    else:
        max_sensed, max_sensed_time, rms_sensed = math.nan, math.nan, math.nan
    peak_frequency, peak_amplitude = math.nan, math.nan
    for name in ("x_sensor_body_spectrum", "y_sensor_body_spectrum"):
        if name in ds and ds[name].size > 1:
            amplitude = np.asarray(ds[name].values, dtype=float)[1:]  # without the zero frequency
            index = int(np.argmax(amplitude))
            if not amplitude[index] <= peak_amplitude:
                peak_amplitude = float(amplitude[index])
                peak_frequency = float(np.asarray(ds["frequency"].values)[1:][index])
    impulse = np.asarray(ds["control_impulse"].values, dtype=float) if "control_impulse" in ds else np.zeros(1)
    ratio = length / np.asarray(ds["r"].values, dtype=float)
    ratio = ratio[np.isfinite(ratio)]
    max_ratio = float(ratio.max()) if ratio.size else math.nan
    return {
        "scenario_name": str(ds.attrs.get("scenario_name", "")),
        "status": code,
        "status_message": str(ds.attrs.get("status_message", code)),
        "ok": ok,
        "duration_s": float(time[-1] - time[0]) if time.size else 0.0,
        "duration_orbits": float(time_orbits[-1] - time_orbits[0]) if time.size else 0.0,
        "n_samples": int(time.size),
        "n_events": len(events_of(ds)),
        "final_length_m": float(finite_length[-1]) if finite_length.size else math.nan,
        "max_abs_phi_deg": math.degrees(max_phi),
        "max_abs_phi_time_orbits": max_phi_time,
        "max_abs_vertical_angle_deg": math.degrees(max_vertical),
        "max_abs_vertical_angle_time_orbits": max_vertical_time,
        "peak_tension_n": peak_tension,
        "peak_tension_time_orbits": peak_time,
        "final_tension_n": float(finite_t[-1]) if finite_t.size else math.nan,
        "deployment_time_s": deployment_time,
        "deployment_time_basis": basis,
        "final_swing_amplitude_deg": math.degrees(final_swing),
        "max_abs_vertical_rate_deg_per_s": math.degrees(max_rate),
        "max_sensed_acceleration_m_per_s2": max_sensed,
        "max_sensed_acceleration_g0": max_sensed / STANDARD_GRAVITY,
        "max_sensed_acceleration_time_orbits": max_sensed_time,
        "rms_sensed_acceleration_m_per_s2": rms_sensed,
        "micro_acceleration_peak_frequency_hz": peak_frequency,
        "micro_acceleration_peak_amplitude_m_per_s2": peak_amplitude,
        "control_impulse_n_m_s": float(impulse[np.isfinite(impulse)][-1]) if np.isfinite(impulse).any() else math.nan,
        "max_length_over_radius": max_ratio,
        "wall_time_s": float(ds.attrs.get("wall_time_s", math.nan)),
    }


def format_summary(result_summary: Mapping[str, Any]) -> str:
    """A short block of text for a person, from :func:`summary`."""
    s = result_summary
    lines = [
        f"scenario          {s['scenario_name']}",
        f"status            {s['status_message']}",
        f"simulated         {s['duration_s']:.6g} s ({s['duration_orbits']:.4g} orbits), "
        f"{s['n_samples']} samples, {s['n_events']} event{'' if s['n_events'] == 1 else 's'}, "
        f"{s['wall_time_s']:.3g} s wall time",
        f"final length      {s['final_length_m'] / 1e3:.6g} km",
        f"max |phi|         {s['max_abs_phi_deg']:.4g} deg at {s['max_abs_phi_time_orbits']:.4g} orbits",
        f"max |phi+alpha|   {s['max_abs_vertical_angle_deg']:.4g} deg at "
        f"{s['max_abs_vertical_angle_time_orbits']:.4g} orbits",
        f"peak tension      {s['peak_tension_n']:.4g} N at {s['peak_tension_time_orbits']:.4g} orbits, "
        f"final {s['final_tension_n']:.4g} N",
        f"deployment time   {s['deployment_time_s'] / 60:.5g} min ({s['deployment_time_basis']})",
        f"final swing       {s['final_swing_amplitude_deg']:.4g} deg (amplitude over the last libration period)",
        f"max |phi'+alpha'| {s['max_abs_vertical_rate_deg_per_s']:.4g} deg/s",
        f"max micro-acc.    {s['max_sensed_acceleration_m_per_s2']:.4g} m/s^2 "
        f"({s['max_sensed_acceleration_g0']:.4g} g) at {s['max_sensed_acceleration_time_orbits']:.4g} orbits, "
        f"RMS {s['rms_sensed_acceleration_m_per_s2']:.4g} m/s^2, spectral peak "
        f"{s['micro_acceleration_peak_amplitude_m_per_s2']:.3g} m/s^2 at {s['micro_acceleration_peak_frequency_hz']:.4g} Hz",
        f"control impulse   {s['control_impulse_n_m_s']:.4g} N m s",
        f"max l/r           {s['max_length_over_radius']:.3g} (the relative size of the neglected "
        f"third-order gravity)"
        + (" -- beyond the model's range" if s["max_length_over_radius"] > MODEL_RANGE_LENGTH_OVER_RADIUS else ""),
    ]
    return "\n".join(lines)
