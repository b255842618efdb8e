"""Study files: many runs of one scenario, its numeric fields set on a grid or drawn at random.

A study file (TOML) names the scenario it varies and how::

    scenario = "demo.toml"        # a path, relative to the study file; or the scenario's tables
                                  # inline: [scenario.spacecraft], [scenario.tension], ...
    [study]
    name = "demo_gains"           # required
    description = "..."           # optional
    seed = 20070925               # integer >= 0; required with [[dispersion]]
    samples = 100                 # draws of the dispersions; required with [[dispersion]]
    sampling = "random"           # or "latin_hypercube" (scipy.stats.qmc)
    metrics = ["final_length_m"]  # which metrics the study keeps (default: all)
    histories = ["l", "phi"]      # variables kept on a common time grid (default: none)
    history_step = "60 s"         # spacing of that grid (required with histories)
    batch = true                  # cases of one phase structure in heyoka's batch mode (default)

    [[grid]]                      # one axis of a grid: values, or start, stop and count
    path = "tension.a"            # the dotted path of a numeric scenario field
    values = [3.5, 4.0, "5"]      # in the field's unit, or strings with a unit
    [[dispersion]]                # a distribution of one field
    path = "initial.length_rate"
    distribution = "normal"       # normal: mean, std; truncated_normal: mean, std and lower
                                  # and/or upper; uniform: lower, upper; log_normal: median,
                                  # log_std [1] (of the natural logarithm); choice: values,
                                  # weights [1] (optional)
    mean = "3 m/s"
    std = "0.1 m/s"

The cases are the points of the grid (every combination of the axes, the first axis varying
slowest) times the ``samples`` draws: case ``k`` is grid point ``k // samples`` with draw
``k % samples`` (every grid point sees the same draws). Draw ``j`` of random sampling takes
its uniform numbers from ``numpy.random.SeedSequence(seed, spawn_key=(j,))``, so any case can
be drawn alone; a Latin hypercube is drawn whole from ``SeedSequence(seed)`` and each draw is a
row of it. A uniform number ``u`` becomes a value through the distribution's inverse CDF.

A path names a numeric field of the scenario as the messages of a scenario do:
``spacecraft.mass``, ``phases[1].tension.a``, ``phases[0].ends[0].value``, ``release.value``,
``capsule.ballistic_coefficient``; its unit is that of the field. Every error names the field
of the study file, the value given and what was expected; a path that is not a numeric field of
the scenario is an error with the closest paths that are.

Each case's scenario is the nominal scenario's document with the varied values set (in SI) and
read again through :meth:`tethersim.io.scenario.Scenario.from_dict`: a drawn value the
scenario refuses raises its :class:`~tethersim.io.scenario.ScenarioError`, which a study keeps
as that case's status.
"""

from __future__ import annotations

import copy
import difflib
import functools
import hashlib
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, StrictBool, StrictInt, ValidationError

from tethersim.integrate.problem import END_QUANTITIES
from tethersim.io.scenario import Scenario, ScenarioError
from tethersim.io.scenario.fields import _Quantity, _toml
from tethersim.io.scenario.messages import _explain_in_table, _message, _PATH_PART, _PYDANTIC_REASONS, _suggestion
from tethersim.io.scenario.tables import RELEASE_CONDITIONS, PhaseEndTable, ReleaseTable, _Table
from tethersim.io.units import DIMENSIONLESS, UnitError, to_si
from tethersim.model.dimensions import readable

__all__ = ["DISTRIBUTIONS", "SAMPLINGS", "Dispersion", "GridAxis", "Study", "StudyError"]


class StudyError(ScenarioError):
    """A study file is invalid; ``errors`` lists every problem, each naming the field of the study file."""


#: The distributions of ``[[dispersion]]`` and the keys each one takes (besides path and distribution).
DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # name: (required keys, optional keys)
    "normal": (("mean", "std"), ()),
    "truncated_normal": (("mean", "std"), ("lower", "upper")),
    "uniform": (("lower", "upper"), ()),
    "log_normal": (("median", "log_std"), ()),
    "choice": (("values",), ("weights",)),
}

#: How the dispersions are drawn.
SAMPLINGS = ("random", "latin_hypercube")

_Text = Annotated[str, Field(strict=True, min_length=1)]


class _StudyInfo(_Table):
    """``[study]``: name, seed, samples, sampling and what is kept."""

    name: _Text = Field(description="name of the study")
    description: _Text | None = Field(None, description="what the study is for")
    seed: Annotated[StrictInt, Field(ge=0)] | None = Field(
        None, description="seed of the draws, an integer >= 0 (required with [[dispersion]])")
    samples: Annotated[StrictInt, Field(ge=1)] | None = Field(
        None, description="number of draws of the dispersions, an integer >= 1 (required with [[dispersion]])")
    sampling: Literal["random", "latin_hypercube"] = Field("random", description="how the dispersions are drawn")
    metrics: list[_Text] | None = Field(None, description="names of the metrics kept (default: all)")
    histories: list[_Text] | None = Field(None, description="variables of the result kept on a common time grid")
    history_step: Any = Field(None, description="spacing of the common time grid of the histories [s]")
    batch: StrictBool = Field(True, description="run cases that share their phase systems in heyoka's batch mode")


class _GridTable(_Table):
    """An entry of ``[[grid]]``: one axis, by its values or by start, stop and count."""

    path: _Text = Field(description="dotted path of a numeric scenario field, such as 'tension.a'")
    values: list[Any] | None = Field(None, description="the values of the axis, in the unit of the field")
    start: Any = Field(None, description="first value of an evenly spaced axis, in the unit of the field")
    stop: Any = Field(None, description="last value of an evenly spaced axis, in the unit of the field")
    count: Annotated[StrictInt, Field(ge=1)] | None = Field(None, description="number of values from start to stop")


class _DispersionTable(_Table):
    """An entry of ``[[dispersion]]``: the distribution of one field."""

    path: _Text = Field(description="dotted path of a numeric scenario field, such as 'release.value'")
    distribution: Literal["normal", "truncated_normal", "uniform", "log_normal", "choice"] = Field(
        description="the distribution")
    mean: Any = Field(None, description="mean, in the unit of the field")
    std: Any = Field(None, description="standard deviation, in the unit of the field")
    lower: Any = Field(None, description="lower bound, in the unit of the field")
    upper: Any = Field(None, description="upper bound, in the unit of the field")
    median: Any = Field(None, description="median, in the unit of the field")
    log_std: Any = Field(None, description="standard deviation of the natural logarithm [1]")
    values: list[Any] | None = Field(None, description="the values to choose from, in the unit of the field")
    weights: list[Any] | None = Field(None, description="relative weights of the values [1]")


class _StudyTables(_Table):
    """The tables of a study file."""

    scenario: str | dict[str, Any] = Field(description="the scenario varied: a path, or its tables inline")
    study: _StudyInfo
    grid: list[_GridTable] = Field(default_factory=list, description="the axes of a grid")
    dispersion: list[_DispersionTable] = Field(default_factory=list, description="the dispersed fields")


@dataclass(frozen=True)
class GridAxis:
    """One axis of a study's grid.

    Attributes
    ----------
    path : str
        Dotted path of the scenario field.
    unit : str
        SI unit of the field.
    values : tuple of float
        The values of the axis [unit].
    """

    path: str
    unit: str
    values: tuple[float, ...]


@dataclass(frozen=True)
class Dispersion:
    """The distribution of one scenario field; :meth:`value` maps a uniform number to a value.

    Attributes
    ----------
    path : str
        Dotted path of the scenario field.
    unit : str
        SI unit of the field.
    distribution : str
        One of :data:`DISTRIBUTIONS`.
    parameters : dict
        The distribution's parameters in ``unit`` (``log_std`` and ``weights`` [1];
        ``values`` a tuple).
    """

    path: str
    unit: str
    distribution: str
    parameters: Mapping[str, Any]

    def value(self, uniform: float) -> float:
        """The value [unit] whose cumulative probability is ``uniform`` (in (0, 1)).

        normal: ``mean + std ndtri(u)``; log-normal: ``median exp(log_std ndtri(u))``;
        truncated normal: :func:`scipy.stats.truncnorm` ``ppf``; uniform:
        ``lower + u (upper - lower)``; choice: the first value whose cumulative weight
        exceeds ``u`` (``ndtri`` is the inverse of the standard normal CDF, :mod:`scipy.special`).
        """
        from scipy import special, stats

        p = self.parameters
        if self.distribution == "normal":
            return float(p["mean"] + p["std"] * float(special.ndtri(uniform)))
        if self.distribution == "truncated_normal":
            a = (p.get("lower", -math.inf) - p["mean"]) / p["std"]
            b = (p.get("upper", math.inf) - p["mean"]) / p["std"]
            return float(stats.truncnorm.ppf(uniform, a, b, loc=p["mean"], scale=p["std"]))
        if self.distribution == "uniform":
            return float(p["lower"] + uniform * (p["upper"] - p["lower"]))
        if self.distribution == "log_normal":
            return float(p["median"] * math.exp(p["log_std"] * float(special.ndtri(uniform))))
        values = p["values"]
        weights = np.asarray(p.get("weights", [1.0] * len(values)), dtype=float)
        cumulative = np.cumsum(weights) / weights.sum()
        return float(values[min(int(np.searchsorted(cumulative, uniform, side="right")), len(values) - 1)])


@functools.lru_cache(maxsize=8)
def _latin_hypercube(seed: int, samples: int, dimensions: int) -> np.ndarray:
    """A Latin hypercube of ``samples`` points in ``dimensions`` dimensions, drawn from ``SeedSequence(seed)``."""
    from scipy.stats import qmc

    sampler = qmc.LatinHypercube(d=dimensions, rng=np.random.default_rng(np.random.SeedSequence(seed)))
    design = np.asarray(sampler.random(samples), dtype=float)
    design.setflags(write=False)
    return design


def _numeric_fields(table: _Table, prefix: str, out: dict[str, str]) -> None:
    """Add the dotted path and SI unit of every numeric field of ``table`` (and its sub-tables) to ``out``."""
    for key, info in type(table).model_fields.items():
        value = getattr(table, key)
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, _Table):
            _numeric_fields(value, path, out)
        elif isinstance(value, list) and value and all(isinstance(item, _Table) for item in value):
            for index, item in enumerate(value):
                _numeric_fields(item, f"{path}[{index}]", out)
        else:
            quantity = next((item for item in info.metadata if isinstance(item, _Quantity)), None)
            if quantity is not None:
                out[path] = quantity.unit
            elif isinstance(table, PhaseEndTable) and key == "value":
                out[path] = readable(END_QUANTITIES[table.quantity])
            elif isinstance(table, ReleaseTable) and key == "value" and RELEASE_CONDITIONS[table.at] is not None:
                out[path] = str(RELEASE_CONDITIONS[table.at])


def numeric_fields(scenario: Scenario) -> dict[str, str]:
    """The dotted path and SI unit of every numeric field of a scenario that a study can vary.

    A field of a table the scenario has is one, set or not (``simulation.tolerance``,
    ``initial.length_rate``); the fields of an absent table (``[deployer]``) are not.
    """
    out: dict[str, str] = {}
    _numeric_fields(scenario, "", out)
    return out


def with_values(document: Mapping[str, Any], values: Mapping[str, float]) -> dict[str, Any]:
    """A deep copy of a scenario document with ``values`` (dotted path -> SI value) set in it.

    The tables a path passes through are made if the document lacks them (a table with defaults,
    like ``[events]``); an entry of an array of tables must exist.
    """
    out = copy.deepcopy(dict(document))
    for path, value in values.items():
        parts = _PATH_PART.findall(path)
        node: Any = out
        for part, following in zip(parts[:-1], parts[1:]):
            if part.startswith("["):
                node = node[int(part[1:-1])]
            else:
                node = node.setdefault(part, [] if following.startswith("[") else {})
        node[parts[-1]] = float(value)
    return out


@dataclass(frozen=True)
class Study:
    """A checked study file: the nominal scenario, the grid, the dispersions and what is kept.

    Build it with :meth:`from_toml` or :meth:`from_text`, which raise :class:`StudyError`
    listing every problem at once.

    Attributes
    ----------
    name, description : str
    text : str
        The study file's text.
    source : str
        Where the study came from.
    scenario_text : str
        The text of the nominal scenario (its file, or the rendering of the inline tables).
    scenario_source : str
        Where the nominal scenario came from; relative files of the scenario are found from it.
    scenario_document : dict
        The nominal scenario as read from its TOML, before validation.
    grid : tuple of GridAxis
    dispersions : tuple of Dispersion
    seed : int or None
    samples : int
        Draws of the dispersions (1 without dispersions).
    sampling : str
    metrics : tuple of str or None
        Metric names kept (None: all).
    histories : tuple of str
        Variables kept on the common time grid.
    history_step : float or None
        Spacing of that grid [s].
    batch : bool
        Whether the cases that share their phase systems run in heyoka's batch mode
        (:mod:`tethersim.integrate.batch`); the others, and all with ``False``, run one by one.
    """

    name: str
    description: str
    text: str
    source: str
    scenario_text: str
    scenario_source: str
    scenario_document: Mapping[str, Any]
    grid: tuple[GridAxis, ...]
    dispersions: tuple[Dispersion, ...]
    seed: int | None
    samples: int
    sampling: str
    metrics: tuple[str, ...] | None
    histories: tuple[str, ...]
    history_step: float | None
    batch: bool = True

    # ---- construction ---------------------------------------------------------------------

    @classmethod
    def from_toml(cls, path: str | Path) -> Study:
        """Read a study file (UTF-8 TOML); a relative scenario path is taken from its folder."""
        try:
            text = Path(path).read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise StudyError([f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})"], str(path)) from None
        return cls.from_text(text, source=str(path))

    @classmethod
    def from_text(cls, text: str, source: str = "<string>") -> Study:
        """Read a study from TOML text; ``source`` names it and locates a relative scenario path."""
        try:
            document = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise StudyError([f"{source}: TOML syntax error: {exc}"], source) from None
        try:
            tables = _StudyTables.model_validate(document)
        except ValidationError as exc:
            raise StudyError([_explain_study(error, document) for error in exc.errors()], source) from None
        base = Path(source).parent if source not in ("<string>", "<dict>") else Path.cwd()
        scenario, scenario_text, scenario_source, scenario_document = _nominal(tables.scenario, base, source)
        fields = numeric_fields(scenario)
        messages: list[str] = []
        grid = tuple(axis for index, table in enumerate(tables.grid)
                     if (axis := _grid_axis(table, index, document, fields, messages)) is not None)
        dispersions = tuple(dispersion for index, table in enumerate(tables.dispersion)
                            if (dispersion := _dispersion(table, index, document, fields, messages)) is not None)
        paths = [*(f"grid[{i}].path" for i in range(len(tables.grid))),
                 *(f"dispersion[{i}].path" for i in range(len(tables.dispersion)))]
        seen: dict[str, str] = {}
        for field, varied in zip(paths, [*(t.path for t in tables.grid), *(t.path for t in tables.dispersion)]):
            if varied in seen:
                messages.append(_message(document, [field], f"varied twice; {seen[varied]} varies it already"))
            seen.setdefault(varied, field)
        info = tables.study
        if tables.dispersion and info.seed is None:
            messages.append("study.seed: missing; [[dispersion]] needs the seed of the draws (an integer >= 0)")
        if tables.dispersion and info.samples is None:
            messages.append("study.samples: missing; [[dispersion]] needs the number of draws (an integer >= 1)")
        if not tables.dispersion and info.samples is not None:
            messages.append(_message(document, ["study.samples"], "not used without [[dispersion]]; the grid "
                                                                  "alone sets the cases"))
        if not tables.grid and not tables.dispersion:
            messages.append("grid, dispersion: neither given; a study varies at least one field")
        history_step = None
        if info.histories and info.history_step is None:
            messages.append("study.history_step: missing; study.histories needs the spacing of the common time "
                            "grid [s]")
        if info.history_step is not None:
            try:
                history_step = _Quantity("s", "spacing of the histories", lower=0.0,
                                         reason="a step must be positive").validate(info.history_step)
            except ValueError as exc:
                messages.append(_message(document, ["study.history_step"], getattr(exc, "reason", str(exc))))
        if messages:
            raise StudyError(messages, source)
        return cls(name=info.name, description=info.description or "", text=text, source=source,
                   scenario_text=scenario_text, scenario_source=scenario_source,
                   scenario_document=scenario_document, grid=grid, dispersions=dispersions, seed=info.seed,
                   samples=info.samples if info.samples is not None else 1, sampling=info.sampling,
                   metrics=tuple(info.metrics) if info.metrics is not None else None,
                   histories=tuple(info.histories or ()), history_step=history_step, batch=info.batch)

    # ---- the cases --------------------------------------------------------------------------

    @property
    def sha256(self) -> str:
        """Hex SHA-256 of the study text and of the nominal scenario's text."""
        return hashlib.sha256((self.text + "\0" + self.scenario_text).encode("utf-8")).hexdigest()

    @property
    def grid_points(self) -> int:
        """Number of points of the grid (1 without a grid)."""
        return math.prod(len(axis.values) for axis in self.grid)

    @property
    def n_cases(self) -> int:
        """Number of cases: the grid's points times the draws."""
        return self.grid_points * self.samples

    @property
    def paths(self) -> tuple[str, ...]:
        """The varied paths: the grid's axes, then the dispersions."""
        return tuple(axis.path for axis in self.grid) + tuple(d.path for d in self.dispersions)

    @property
    def units(self) -> tuple[str, ...]:
        """The SI units of :attr:`paths`."""
        return tuple(axis.unit for axis in self.grid) + tuple(d.unit for d in self.dispersions)

    def uniforms(self, draw: int) -> np.ndarray:
        """The uniform numbers, in (0, 1), of draw ``draw``, one per dispersion [1]."""
        if not 0 <= draw < self.samples:
            raise IndexError(f"draw {draw}: the study has draws 0 to {self.samples - 1}")
        n = len(self.dispersions)
        if self.sampling == "latin_hypercube":
            row = _latin_hypercube(self.seed or 0, self.samples, n)[draw]
        else:
            rng = np.random.default_rng(np.random.SeedSequence(self.seed or 0, spawn_key=(draw,)))
            row = rng.random(n)
        # rng.random and the hypercube lie in [0, 1); 0 would be an infinite value of a normal.
        return np.where(row > 0.0, row, np.nextafter(0.0, 1.0))

    def case_values(self, case: int) -> dict[str, float]:
        """The values [SI] of the varied fields in case ``case``, by path (computed alone)."""
        if not 0 <= case < self.n_cases:
            raise IndexError(f"case {case}: the study has cases 0 to {self.n_cases - 1}")
        point, draw = divmod(case, self.samples)
        values: dict[str, float] = {}
        sizes = [len(axis.values) for axis in self.grid]
        for axis, index in zip(self.grid, np.unravel_index(point, sizes) if sizes else ()):
            values[axis.path] = axis.values[int(index)]
        if self.dispersions:
            for dispersion, u in zip(self.dispersions, self.uniforms(draw)):
                values[dispersion.path] = dispersion.value(float(u))
        return values

    def case_document(self, case: int) -> dict[str, Any]:
        """The scenario document of case ``case``: the nominal one with the case's values set."""
        return with_values(self.scenario_document, self.case_values(case))

    def case_scenario(self, case: int) -> Scenario:
        """The checked scenario of case ``case``.

        Raises
        ------
        ScenarioError
            If the scenario refuses a value of the case.
        """
        return Scenario.from_dict(self.case_document(case), source=self.scenario_source)

    def nominal_scenario(self) -> Scenario:
        """The nominal scenario, read from its document as every case's is."""
        return Scenario.from_dict(self.scenario_document, source=self.scenario_source)


def _nominal(given: str | dict[str, Any], base: Path, source: str) -> tuple[Scenario, str, str, dict[str, Any]]:
    """The nominal scenario of a study: validated, its text, its source and its raw document."""
    if isinstance(given, str):
        path = Path(given) if Path(given).is_absolute() else base / given
        if not path.is_file():
            raise StudyError([f"scenario = {_toml(given)}: no such file ({path})"], source)
        try:
            scenario = Scenario.from_toml(path)
        except ScenarioError as exc:
            raise StudyError([f"scenario ({path}): {line}" for line in exc.errors], source) from None
        text = path.read_text(encoding="utf-8")
        return scenario, text, str(path), tomllib.loads(text)
    scenario_source = source if source not in ("<string>", "<dict>") else str(base / "<inline>")
    try:
        scenario = Scenario.from_dict(given, source=scenario_source)
    except ScenarioError as exc:
        raise StudyError([f"scenario.{line}" for line in exc.errors], source) from None
    return scenario, scenario.text, scenario_source, copy.deepcopy(given)


def _path_error(document: Mapping[str, Any], field: str, path: str, fields: Mapping[str, str]) -> str:
    """``grid[0].path = "tension.aa": not a numeric field of the scenario; did you mean ...?``"""
    close = difflib.get_close_matches(path, list(fields), n=3, cutoff=0.5)
    hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else \
        f"; the numeric fields are {', '.join(list(fields)[:12])}, ..."
    return _message(document, [field], f"not a numeric field of the scenario{hint}")


def _quantity(raw: Any, unit: str, field: str, document: Mapping[str, Any], messages: list[str]) -> float | None:
    """``raw`` in ``unit``, or None with a message naming ``field`` if it cannot be read."""
    try:
        return to_si(raw, unit)
    except UnitError as exc:
        messages.append(_message(document, [field], exc.reason))
        return None


def _grid_axis(table: _GridTable, index: int, document: Mapping[str, Any], fields: Mapping[str, str],
               messages: list[str]) -> GridAxis | None:
    prefix = f"grid[{index}]"
    if table.path not in fields:
        messages.append(_path_error(document, f"{prefix}.path", table.path, fields))
        return None
    unit = fields[table.path]
    spaced = [key for key in ("start", "stop", "count") if getattr(table, key) is not None]
    if table.values is not None and spaced:
        messages.append(_message(document, [f"{prefix}.{key}" for key in spaced],
                                 "give either values or start, stop and count, not both"))
        return None
    if table.values is not None:
        if not table.values:
            messages.append(_message(document, [f"{prefix}.values"], "empty; expected at least one value"))
            return None
        values = [_quantity(raw, unit, f"{prefix}.values[{i}]", document, messages) for i, raw in enumerate(table.values)]
        if any(value is None for value in values):
            return None
        return GridAxis(table.path, unit, tuple(float(v) for v in values if v is not None))
    missing = [key for key in ("start", "stop", "count") if getattr(table, key) is None]
    if missing:
        messages.append(f"{prefix}.{', '.join(missing)}: missing; give values, or start, stop and count")
        return None
    start = _quantity(table.start, unit, f"{prefix}.start", document, messages)
    stop = _quantity(table.stop, unit, f"{prefix}.stop", document, messages)
    if start is None or stop is None or table.count is None:
        return None
    if table.count == 1 and start != stop:
        messages.append(_message(document, [f"{prefix}.count"], "one value cannot span start to stop; expected >= 2"))
        return None
    return GridAxis(table.path, unit, tuple(float(v) for v in np.linspace(start, stop, table.count)))


def _dispersion(table: _DispersionTable, index: int, document: Mapping[str, Any], fields: Mapping[str, str],
                messages: list[str]) -> Dispersion | None:
    prefix = f"dispersion[{index}]"
    if table.path not in fields:
        messages.append(_path_error(document, f"{prefix}.path", table.path, fields))
        return None
    unit = fields[table.path]
    required, optional = DISTRIBUTIONS[table.distribution]
    keys = ("mean", "std", "lower", "upper", "median", "log_std", "values", "weights")
    unused = [key for key in keys if getattr(table, key) is not None and key not in required + optional]
    if unused:
        takes = ", ".join(required + optional)
        messages.append(_message(document, [f"{prefix}.{key}" for key in unused],
                                 f"not used with distribution = {_toml(table.distribution)} (it takes {takes})"))
    missing = [key for key in required if getattr(table, key) is None]
    if missing:
        messages.append(f"{prefix}.{', '.join(missing)}: missing; distribution = {_toml(table.distribution)} "
                        f"needs {', '.join(required)}")
    if unused or missing:
        return None
    before = len(messages)
    parameters: dict[str, Any] = {}
    for key in ("mean", "std", "lower", "upper", "median"):
        raw = getattr(table, key)
        if raw is not None:
            parameters[key] = _quantity(raw, unit, f"{prefix}.{key}", document, messages)
    if table.log_std is not None:
        parameters["log_std"] = _quantity(table.log_std, DIMENSIONLESS, f"{prefix}.log_std", document, messages)
    if table.values is not None:
        parameters["values"] = tuple(_quantity(raw, unit, f"{prefix}.values[{i}]", document, messages)
                                     for i, raw in enumerate(table.values))
    if table.weights is not None:
        parameters["weights"] = tuple(_quantity(raw, DIMENSIONLESS, f"{prefix}.weights[{i}]", document, messages)
                                      for i, raw in enumerate(table.weights))
    if len(messages) > before:
        return None
    suffix = "" if unit == DIMENSIONLESS else f" {unit}"
    for key in ("std", "log_std", "median"):
        if key in parameters and not parameters[key] > 0.0:
            messages.append(_message(document, [f"{prefix}.{key}"], f"must be positive; expected > 0{suffix if key != 'log_std' else ''}"))
    if table.distribution == "truncated_normal" and "lower" not in parameters and "upper" not in parameters:
        messages.append(f"{prefix}.lower, upper: missing; a truncated normal needs lower, upper or both")
    if "lower" in parameters and "upper" in parameters and not parameters["lower"] < parameters["upper"]:
        messages.append(_message(document, [f"{prefix}.lower", f"{prefix}.upper"],
                                 f"expected lower < upper (in{suffix or ' the unit of the field'})"))
    if table.distribution == "truncated_normal" and "mean" in parameters and "std" in parameters \
            and parameters["std"] > 0.0:
        low, high = parameters.get("lower", -math.inf), parameters.get("upper", math.inf)
        if (low - parameters["mean"]) / parameters["std"] > 30.0 or (parameters["mean"] - high) / parameters["std"] > 30.0:
            messages.append(_message(document, [f"{prefix}.mean"], "more than 30 std outside [lower, upper]: "
                                                                   "the truncated normal has no probability there"))
    if "values" in parameters and not parameters["values"]:
        messages.append(_message(document, [f"{prefix}.values"], "empty; expected at least one value"))
    if "weights" in parameters:
        weights = parameters["weights"]
        if len(weights) != len(parameters.get("values", ())):
            messages.append(_message(document, [f"{prefix}.weights"],
                                     f"{len(weights)} weights for {len(parameters.get('values', ()))} values; "
                                     "expected one weight per value"))
        elif any(w < 0.0 for w in weights) or not sum(weights) > 0.0:
            messages.append(_message(document, [f"{prefix}.weights"], "expected weights >= 0 with a positive sum"))
    if len(messages) > before:
        return None
    return Dispersion(table.path, unit, table.distribution, parameters)


_TABLES: dict[str, type[_Table]] = {"study": _StudyInfo, "grid": _GridTable, "dispersion": _DispersionTable}


def _explain_study(error: Any, document: Mapping[str, Any]) -> str:
    """One pydantic error of a study file as a message naming the field and the value given."""
    loc, kind = error["loc"], error["type"]
    if not loc:
        return "the study: expected a table of tables, such as [study]"
    name = str(loc[0])
    if len(loc) == 1:
        if kind == "extra_forbidden":
            tables = list(_StudyTables.model_fields)
            listing = "; the keys are " + ", ".join(tables)
            return f"{name}: unknown key{_suggestion(name, tables) or listing}"
        if kind == "missing":
            expected = "the scenario varied: a path, or its tables inline" if name == "scenario" else f"a table [{name}]"
            return f"{name}: missing; expected {expected}"
        if name == "scenario":
            return _message(document, [name], "expected a path (a string) or the scenario's tables inline")
        if name in ("grid", "dispersion"):
            return _message(document, [name], f"expected an array of tables [[{name}]]")
        return _message(document, [name], "expected a table")
    if name == "scenario":
        return _message(document, ["scenario"], "expected a path (a string) or the scenario's tables inline")
    table = _TABLES[name]
    if name == "study":
        return _explain_in_table(error, document, "study", str(loc[1]), table)
    if not isinstance(loc[1], int):
        return _message(document, [name], _PYDANTIC_REASONS.get(kind, error["msg"]))
    key = str(loc[2]) if len(loc) > 2 else None
    explained = _explain_in_table(error, document, f"{name}[{loc[1]}]", key, table)
    return explained


_UNSAFE = re.compile(r"[^A-Za-z0-9]+")


def variable_name(path: str) -> str:
    """The name of the Dataset variable of a varied path: ``phases[1].tension.a`` -> ``phases_1_tension_a``."""
    return _UNSAFE.sub("_", path).strip("_")

