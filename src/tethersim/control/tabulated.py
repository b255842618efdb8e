"""Laws that are piecewise polynomials in time: tabulated histories and the nominal programme.

A *tabulated history* is a table of time and tension, or time and length, read from a CSV
file (:func:`read_history`) so that a flight reconstruction can be replayed:

- :class:`TabulatedTension` interpolates the tension, linearly (``"linear"``, error
  ``O(h^2)`` in the knot spacing ``h``) or by monotone cubic Hermite interpolation
  (``"pchip"``, :class:`scipy.interpolate.PchipInterpolator`, the weighted harmonic-mean
  slopes of Fritsch and Butland, 1984):
  each cubic piece is monotone between its two knots, so a table of non-negative tensions
  never interpolates below zero and never overshoots a step.
- :class:`TabulatedLength` is a length programme: a C2 cubic spline ``l_ref(t)`` through
  the lengths (:class:`scipy.interpolate.CubicSpline`, not-a-knot, or clamped at the start
  to a given initial rate), whose ``l_ddot`` is continuous and piecewise linear. Like every
  length programme the law returns ``l_ddot``; the run follows the table only if it starts
  at the table's first length and at the spline's initial rate (both checked when it is the
  first phase of a problem, see :meth:`TimePolynomialLength.initial_rate`).

The *nominal programme* (:class:`NominalProgramme`) tracks a reference run made with a
nominal law: ``P = P_nom(t) + m_star omega^2 [k_l (l - l_ref(t)) + k_v (l_dot - l_dot_ref(t)) / omega]``,
with ``l_ref`` the cubic Hermite interpolant of the reference's length and rate (error
``O(h^4)``) and ``P_nom`` the PCHIP of its tension.

**How they run.** Each of these laws is a :class:`PiecewiseLaw`: one polynomial in time per
knot interval (:meth:`PiecewiseLaw.pieces`). ``Problem.phase_list()`` expands a phase whose
law has pieces into one internal phase per piece, ended by a ``duration`` end at its last
knot (plus the phase's own ends); the driver goes from one piece to the next without an
event and without restarting the phase's clock, and an end of the phase's own skips the
pieces left. Each piece is an ordinary law of one class (:class:`TimePolynomialTension`,
:class:`TimePolynomialLength`, :class:`TimePolynomialTracking`) whose start, duration and
coefficients are runtime parameters, so one compiled integrator serves every piece. A piece
is written in the normalised time ``s = (phase_time - start) / duration`` in ``[0, 1]``,
with coefficients in the unit of the interpolated quantity, which keeps the polynomials well
conditioned and their values in the units the engines already scale.

**Time.** ``LawContext.t`` is the time since the start of the *run* (the integrator's time;
``tau = omega t`` in the dimensionless form); ``LawContext.phase_time`` is the time since
the start of the current phase of the problem, in the same unit (the pieces of a phase share
it, so a ``duration`` end of the phase keeps its meaning). A piece uses ``phase_time``. A
history's time column may start anywhere (a flight's mission time): its first row is the
start of the phase that replays it, whenever that phase starts.

**After the last knot** the phase ends (status ``phases_complete`` if it is the last phase):
a table says nothing beyond its end, and holding a value there would be a silent default.
To hold the last tension, follow the phase with a ``constant`` law.

The numeric core: numpy and scipy only, SI units.
"""

from __future__ import annotations

import csv
import hashlib
import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # scipy.interpolate takes ~0.3 s to import: only where a table is interpolated
    from scipy.interpolate import CubicHermiteSpline, CubicSpline, PchipInterpolator, PPoly

from tethersim.control.base import LawContext, LawError, ScenarioForm, ScenarioKey, TensionLaw
from tethersim.control.registry import register_law
from tethersim.model._layouts import ELLIPTIC_STATE
from tethersim.model.layout import Layout, quantity

__all__ = [
    "History",
    "HistoryError",
    "NominalProgramme",
    "PiecewiseLaw",
    "TabulatedLength",
    "TabulatedTension",
    "TimePolynomialLength",
    "TimePolynomialTension",
    "TimePolynomialTracking",
    "read_history",
    "tabulated_law",
]

#: Columns of a history file and their (SI) units: time, then one of tension or length.
HISTORY_UNITS: dict[str, str] = {"time": "s", "tension": "N", "length": "m"}
#: Interpolations of each tabulated quantity.
INTERPOLATIONS: dict[str, tuple[str, ...]] = {"tension": ("linear", "pchip"), "length": ("cubic_spline",)}
_HEADER_FIELD = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_ ]*?)\s*\[\s*([^\]]*?)\s*\]\s*$")


class HistoryError(LawError):
    """A tabulated history is unreadable or impossible (the message names where and why)."""


# -- reading --------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class History:
    """A tabulated history: strictly increasing times and one quantity, SI units.

    Attributes
    ----------
    quantity : {"tension", "length"}
    time : ndarray, shape (n,)
        Times [s], strictly increasing, ``n >= 2``. Only differences matter: the first time
        is the start of the phase that replays the history.
    value : ndarray, shape (n,)
        Tension [N] (non-negative) or length [m] (positive).
    source : str
        Where the history came from (the file path, or ``"arrays"``).
    sha256 : str
        Hash of the file's bytes (empty for arrays), for provenance.
    """

    quantity: str
    time: np.ndarray
    value: np.ndarray
    source: str = "arrays"
    sha256: str = ""

    def __post_init__(self) -> None:
        if self.quantity not in INTERPOLATIONS:
            raise HistoryError(f"history quantity = {self.quantity!r}: expected tension or length")
        time = np.array(self.time, dtype=float)
        value = np.array(self.value, dtype=float)
        if time.ndim != 1 or value.shape != time.shape:
            raise HistoryError(f"{self.source}: time and {self.quantity} must be 1-d arrays of one length, "
                               f"got shapes {time.shape} and {value.shape}")
        labels = (f"time [{HISTORY_UNITS['time']}]", f"{self.quantity} [{HISTORY_UNITS[self.quantity]}]")
        _check_samples(time, value, self.quantity, lambda i: f"{self.source}, sample {i}", labels)
        time.setflags(write=False)
        value.setflags(write=False)
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "value", value)

    @property
    def unit(self) -> str:
        """SI unit of ``value``."""
        return HISTORY_UNITS[self.quantity]


def read_history(path: str | os.PathLike[str]) -> History:
    """Read a history of tension or length against time from a CSV file.

    The file has a header naming the two columns with their units in brackets,
    ``time [s],tension [N]`` or ``time [s],length [m]``, then one row per sample. Units
    must be SI (convert before writing). Blank lines and lines starting with ``#`` are
    skipped. Times must increase strictly, every value must be a finite number, a tension
    must not be negative and a length must be positive; at least two rows are needed.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file (a scenario resolves it relative to the scenario file).

    Returns
    -------
    History

    Raises
    ------
    HistoryError
        Naming the file, the row and line, the column and the value at fault.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise HistoryError(f"{path}: cannot read the history file ({exc.strerror or exc})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise HistoryError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    lines = [(number, line) for number, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    expected = "a header 'time [s],tension [N]' or 'time [s],length [m]'"
    if not lines:
        raise HistoryError(f"{path}: no header and no rows; expected {expected}")
    header_line, header_text = lines[0]
    header = [item.strip() for item in next(csv.reader([header_text]))]
    if len(header) != 2:
        raise HistoryError(f"{path}, line {header_line} (header): {len(header)} column(s) {header!r}; expected 2, "
                           f"{expected}")
    names = []
    for column, (item, allowed) in enumerate(zip(header, (("time",), ("tension", "length"))), start=1):
        match = _HEADER_FIELD.match(item)
        if match is None:
            raise HistoryError(f"{path}, line {header_line} (header), column {column}: {item!r} is not "
                               f"'name [unit]'; expected {' or '.join(f'{a!r} [{HISTORY_UNITS[a]}]' for a in allowed)}")
        name, unit = match.group(1).strip().lower(), match.group(2)
        if name not in allowed:
            raise HistoryError(f"{path}, line {header_line} (header), column {column}: {item!r}: column "
                               f"{name!r}, expected {' or '.join(repr(a) for a in allowed)}")
        if unit != HISTORY_UNITS[name]:
            raise HistoryError(f"{path}, line {header_line} (header), column {column}: {item!r}: unit {unit!r}, "
                               f"expected {HISTORY_UNITS[name]!r} (histories are read in SI units)")
        names.append(name)
    quantity = names[1]
    labels = (f"time [{HISTORY_UNITS['time']}]", f"{quantity} [{HISTORY_UNITS[quantity]}]")
    rows = lines[1:]
    if len(rows) < 2:
        raise HistoryError(f"{path}: {len(rows)} row(s) after the header; a history needs at least 2")
    time = np.empty(len(rows))
    value = np.empty(len(rows))

    def where(i: int) -> str:
        return f"{path}, row {i + 1} (line {rows[i][0]})"

    for i, (_, line) in enumerate(rows):
        items = [item.strip() for item in next(csv.reader([line]))]
        if len(items) != 2:
            raise HistoryError(f"{where(i)}: {len(items)} value(s) {items!r}; expected 2 ({labels[0]}, {labels[1]})")
        for column, (label, item) in enumerate(zip(labels, items)):
            try:
                number = float(item)
            except ValueError:
                raise HistoryError(f"{where(i)}, column {label!r}: {item!r} is not a number") from None
            (time if column == 0 else value)[i] = number
    _check_samples(time, value, quantity, where, labels)
    return History(quantity, time, value, source=str(path), sha256=hashlib.sha256(data).hexdigest())


def _check_samples(time: np.ndarray, value: np.ndarray, quantity: str, where: Callable[[int], str],
                   labels: tuple[str, str]) -> None:
    """Raise :class:`HistoryError` at the first impossible sample (``where(i)`` locates sample i)."""
    if time.size < 2:
        raise HistoryError(f"{where(0) if time.size else labels[0]}: {time.size} sample(s); a history needs at least 2")
    time, value = time.tolist(), value.tolist()  # Python floats, for the messages
    for i in range(len(time)):
        for label, number in zip(labels, (time[i], value[i])):
            if not math.isfinite(number):
                raise HistoryError(f"{where(i)}, column {label!r}: value {number!r}: must be finite")
        if i > 0 and not time[i] > time[i - 1]:
            raise HistoryError(f"{where(i)}, column {labels[0]!r}: value {time[i]!r} s is not after the previous "
                               f"time {time[i - 1]!r} s (times must increase strictly)")
        if quantity == "tension" and value[i] < 0.0:
            raise HistoryError(f"{where(i)}, column {labels[1]!r}: value {value[i]!r} N: a tension must not be "
                               "negative (a slack tether is tension 0)")
        if quantity == "length" and not value[i] > 0.0:
            raise HistoryError(f"{where(i)}, column {labels[1]!r}: value {value[i]!r} m: a length must be positive")


# -- the pieces: polynomials in the normalised phase time -------------------------------------


def _horner(s: Any, coefficients: Sequence[Any]) -> Any:
    """``sum_k coefficients[k] s^k``."""
    out = coefficients[-1]
    for c in coefficients[-2::-1]:
        out = c + s * out
    return out


class Piece(Protocol):
    """A law of one knot interval: it starts at ``start`` [s] of its phase and lasts ``duration`` [s]."""

    name: ClassVar[str]

    @property
    def start(self) -> float: ...

    @property
    def duration(self) -> float: ...


def _check_interval(law: Piece) -> None:
    if not law.start >= 0.0:
        raise LawError(f"{law.name}.start = {law.start!r} s: must not be negative")
    if not law.duration > 0.0:
        raise LawError(f"{law.name}.duration = {law.duration!r} s: must be positive")


class _TablePiece(TensionLaw):
    """A law of one knot interval of a tabulated law: made by that law, never written in a
    scenario file, and with no length of the tether among its values."""

    @classmethod
    def scenario_form(cls) -> ScenarioForm | None:
        """None: a piece is made by a tabulated law, never written in a scenario file."""
        return None

    def length_scales(self) -> tuple[float, ...]:
        """Nothing: the coefficients are those of a polynomial, not lengths the tether reaches
        (all but the first are differences over the piece); the run's length scale comes
        from its initial length and its ends."""
        return ()


@register_law
@dataclass(frozen=True)
class TimePolynomialTension(_TablePiece):
    """One piece of a tabulated tension: ``P = c0 + c1 s + c2 s^2 + c3 s^3`` [N].

    ``s = (phase_time - start) / duration`` runs from 0 to 1 over the piece.

    Parameters
    ----------
    start : float
        Time of the piece's first knot since the phase started [s].
    duration : float
        Length of the piece [s].
    c0, c1, c2, c3 : float
        Coefficients [N].

    Notes
    -----
    A piece must be non-negative on ``[0, 1]`` (checked): it is a piece of a linear or PCHIP
    interpolant of non-negative tensions, so no slack event is armed for it (the start of
    each piece is still checked by the driver).
    """

    start: float = quantity("s")
    duration: float = quantity("s")
    c0: float = quantity("N")
    c1: float = quantity("N")
    c2: float = quantity("N")
    c3: float = quantity("N")
    name: ClassVar[str] = "time_polynomial_tension"
    can_change_sign: ClassVar[bool] = False

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_interval(self)
        coefficients = (self.c0, self.c1, self.c2, self.c3)
        lowest = _minimum_on_unit_interval(coefficients)
        # Round-off of the coefficients of a piece whose knots hold 0 N leaves ~1e-16 relative.
        if lowest < -1e-12 * max(abs(c) for c in coefficients):
            raise LawError(f"{self.name}: the piece falls to {lowest!r} N inside its interval; a tabulated "
                           "tension must not be negative")

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        start, duration, *coefficients = values
        return _horner((ctx.phase_time - start) / duration, coefficients)

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """A piece rising from half the gravity-gradient tension at 2 km and falling back, over
        0.3 orbit, while the tether pays out from 2 km."""
        duration, p0 = 0.3 * 2 * math.pi / omega, 1.5 * m_star * omega**2 * 2e3  # s, N
        return dict(law=cls(start=0.0, duration=duration, c0=p0, c1=0.5 * p0, c2=-0.25 * p0, c3=0.0),
                    l=2e3, l_dot=1.0,  # m, m/s
                    phi=0.05, phi_dot=0.0,  # rad, rad/s
                    duration=duration)


@register_law
@dataclass(frozen=True)
class TimePolynomialLength(_TablePiece):
    """One piece of a length programme: ``l_ref = c0 + c1 s + c2 s^2 + c3 s^3`` [m].

    ``s = (phase_time - start) / duration``; the law returns
    ``l_ddot = (2 c2 + 6 c3 s) / duration^2`` [m/s^2].

    Parameters
    ----------
    start : float
        Time of the piece's first knot since the phase started [s].
    duration : float
        Length of the piece [s].
    c0, c1, c2, c3 : float
        Coefficients [m]: ``c0`` is the length at the start of the piece and ``c1 / duration``
        its rate.
    """

    start: float = quantity("s")
    duration: float = quantity("s")
    c0: float = quantity("m")
    c1: float = quantity("m")
    c2: float = quantity("m")
    c3: float = quantity("m")
    name: ClassVar[str] = "time_polynomial_length"
    kind: ClassVar[str] = "length"

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_interval(self)

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        start, duration, _, _, c2, c3 = values
        return (2 * c2 + 6 * c3 * ((ctx.phase_time - start) / duration)) / duration**2

    def initial_rate(self, l0: float, omega: float) -> float:
        """The rate [m/s] the piece requires at its start, ``c1 / duration``.

        Raises
        ------
        LawError
            If the initial length ``l0`` [m] is not the programme's start length ``c0``
            (to 1e-12 relative): the programme gives ``l_ddot`` only, so a run started
            elsewhere would follow the table shifted. ``omega`` [rad/s] is not used.
        """
        if not math.isclose(l0, self.c0, rel_tol=1e-12, abs_tol=1e-12):
            raise LawError(f"initial length = {l0!r} m: the tabulated length programme starts at {self.c0!r} m")
        return self.c1 / self.duration

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """A deployment from 1 km at 1.5 m/s, speeding up to 2 m/s over 0.3 orbit."""
        duration = 0.3 * 2 * math.pi / omega  # s
        law = cls(start=0.0, duration=duration, c0=1e3, c1=1.5 * duration, c2=0.25 * duration, c3=0.0)  # m
        return dict(law=law, l=1e3, l_dot=law.initial_rate(1e3, omega),  # m
                    phi=0.0, phi_dot=0.0,  # rad, rad/s
                    duration=duration)


@register_law
@dataclass(frozen=True)
class TimePolynomialTracking(_TablePiece):
    """One piece of a nominal programme.

    ``P = P_nom + m_star omega^2 [k_l (l - l_ref) + k_v (l_dot - l_dot_ref) / omega]`` with
    ``l_ref = a0 + a1 s + a2 s^2 + a3 s^3``, ``l_dot_ref = d l_ref / dt`` and
    ``P_nom = p0 + p1 s + p2 s^2 + p3 s^3``, ``s = (phase_time - start) / duration``.

    Parameters
    ----------
    start : float
        Time of the piece's first knot since the phase started [s].
    duration : float
        Length of the piece [s].
    a0, a1, a2, a3 : float
        Coefficients of the reference length [m].
    p0, p1, p2, p3 : float
        Coefficients of the nominal tension [N].
    k_l, k_v : float
        Gains on the length error and on the rate error [1].
    """

    start: float = quantity("s")
    duration: float = quantity("s")
    a0: float = quantity("m")
    a1: float = quantity("m")
    a2: float = quantity("m")
    a3: float = quantity("m")
    p0: float = quantity("N")
    p1: float = quantity("N")
    p2: float = quantity("N")
    p3: float = quantity("N")
    k_l: float = quantity("1")
    k_v: float = quantity("1")
    name: ClassVar[str] = "time_polynomial_tracking"

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_interval(self)

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        start, duration, a0, a1, a2, a3, p0, p1, p2, p3, k_l, k_v = values
        s = (ctx.phase_time - start) / duration
        l_ref = _horner(s, (a0, a1, a2, a3))
        l_dot_ref = _horner(s, (a1, 2 * a2, 3 * a3)) / duration
        w = ctx.omega
        return _horner(s, (p0, p1, p2, p3)) + ctx.m_star * w**2 * (k_l * (ctx.l - l_ref)
                                                                   + k_v * (ctx.l_dot - l_dot_ref) / w)

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """Tracking of a deployment from 1 km at 1.5 m/s under the gravity-gradient tension,
        over 0.3 orbit, started 50 m short of the reference."""
        duration = 0.3 * 2 * math.pi / omega  # s
        gradient = 3 * m_star * omega**2  # N/m
        law = cls(start=0.0, duration=duration, a0=1e3, a1=1.5 * duration, a2=0.0, a3=0.0,  # m
                  p0=gradient * 1e3, p1=gradient * 1.5 * duration, p2=0.0, p3=0.0, k_l=4.0, k_v=2.0)  # N, N, [1]
        return dict(law=law, l=950.0, l_dot=1.5,  # m, m/s
                    phi=0.0, phi_dot=0.0,  # rad, rad/s
                    duration=duration)


def _minimum_on_unit_interval(coefficients: Sequence[float]) -> float:
    """Smallest value of ``sum_k c_k s^k`` for ``s`` in ``[0, 1]``."""
    candidates = [0.0, 1.0]
    derivative = [k * c for k, c in enumerate(coefficients)][1:]
    if any(derivative):
        roots = np.roots(derivative[::-1])  # highest power first; leading zeros are dropped
        candidates += [float(r.real) for r in roots if abs(r.imag) < 1e-12 and 0.0 < r.real < 1.0]
    return min(_horner(s, list(coefficients)) for s in candidates)


def _unit_coefficients(ppoly: PPoly) -> tuple[np.ndarray, np.ndarray]:
    """Durations ``h_i`` [s] and coefficients ``(n, 4)`` of each piece in ``s = (t - x_i) / h_i``.

    scipy's :class:`~scipy.interpolate.PPoly` holds ``c[k, i]`` of ``(t - x_i)^(K - k)``;
    the coefficient of ``s^m`` is ``c[K - m, i] h_i^m``.
    """
    h = np.diff(ppoly.x)
    degree = ppoly.c.shape[0] - 1
    out = np.zeros((h.size, 4))
    for m in range(degree + 1):
        out[:, m] = ppoly.c[degree - m] * h**m
    return h, out


# -- the laws made of pieces ------------------------------------------------------------------


class PiecewiseLaw(TensionLaw):
    """A law made of pieces in time, each an ordinary law with a ``start`` and a ``duration`` [s].

    ``Problem.phase_list()`` expands a phase with such a law into one internal phase per
    piece (see the module notes); the law itself is never integrated. Its values are not
    runtime parameters (:meth:`values` is empty); the pieces' are.
    """

    compiled: ClassVar[bool] = True

    #: The laws of the knot intervals (set once by :meth:`_set_pieces`).
    _pieces: tuple[Any, ...]

    def pieces(self) -> tuple[Any, ...]:
        """The laws of the knot intervals, in order (:class:`TensionLaw` objects that are also
        :class:`Piece`: each has a ``start`` and a ``duration`` [s])."""
        return self._pieces

    @property
    def duration(self) -> float:
        """Time the law covers, from the first knot to the last [s]."""
        last: Piece = self.pieces()[-1]
        return last.start + last.duration

    @classmethod
    def layout(cls) -> Layout:
        """Empty: the law is run as its pieces, whose values are the runtime parameters."""
        return Layout((), ())

    def _set_pieces(self, piece: Callable[..., TensionLaw], interpolants: dict[str, PPoly], *constants: float) -> None:
        """Keep the interpolants (as attributes of these names; all on the same knots) and make
        one ``piece`` per knot interval: its start and duration, the coefficients of each
        interpolant in turn, the constants."""
        coefficients = []
        for name, interpolant in interpolants.items():
            object.__setattr__(self, name, interpolant)
            durations, c = _unit_coefficients(interpolant)
            coefficients.append(c)
        starts = next(iter(interpolants.values())).x[:-1]
        rows = np.hstack(coefficients)
        object.__setattr__(self, "_pieces", tuple(piece(x0, h, *row, *constants)
                                                  for x0, h, row in zip(starts, durations, rows)))

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        raise LawError("a piecewise law is run as its pieces: put it in a Phase of a Problem, whose "
                       "phase_list() expands it")


@register_law
@dataclass(frozen=True, eq=False)
class TabulatedTension(PiecewiseLaw):
    """Tension interpolated in a tabulated history.

    Parameters
    ----------
    history : History
        A tension history; its first time is the start of the phase.
    interpolation : {"linear", "pchip"}
        ``linear``: piecewise linear, continuous tension, error ``O(h^2)``. ``pchip``: monotone
        piecewise cubic, continuous tension and rate, no overshoot (never below zero).

    Attributes
    ----------
    interpolant : scipy.interpolate.PPoly
        The tension [N] against the time since the phase started [s].
    """

    history: History
    interpolation: str
    name: ClassVar[str] = "tabulated_tension"
    interpolant: PPoly = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.history, History) or self.history.quantity != "tension":
            raise HistoryError(f"{self.name}.history: expected a tension History, got {self.history!r}")
        if self.interpolation not in INTERPOLATIONS["tension"]:
            raise HistoryError(f"{self.name}.interpolation = {self.interpolation!r}: expected one of "
                               f"{', '.join(INTERPOLATIONS['tension'])}")
        from scipy.interpolate import PchipInterpolator, PPoly

        x = self.history.time - self.history.time[0]
        y = self.history.value
        if self.interpolation == "linear":
            interpolant = PPoly(np.vstack([np.diff(y) / np.diff(x), y[:-1]]), x, extrapolate=False)
        else:
            interpolant = PchipInterpolator(x, y, extrapolate=False)
        self._set_pieces(TimePolynomialTension, {"interpolant": interpolant})

    @classmethod
    def scenario_form(cls) -> ScenarioForm:
        """``law = "tabulated"``: a history file (tension or length), shared with the other tabulated law."""
        return TABULATED_FORM

    def provenance(self) -> dict[str, Any]:
        """Where the table came from: file, SHA-256, quantity, interpolation, number of samples."""
        return _history_provenance(self.history, self.interpolation)

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """Five tensions about half the gravity-gradient tension at 2 km, PCHIP, over 0.3 orbit,
        while the tether pays out from 2 km."""
        duration, p0 = 0.3 * 2 * math.pi / omega, 1.5 * m_star * omega**2 * 2e3  # s, N
        history = History("tension", np.linspace(0.0, duration, 5), p0 * np.array([1.0, 1.2, 0.9, 1.1, 1.0]))
        return dict(law=cls(history, "pchip"), l=2e3, l_dot=1.0,  # m, m/s
                    phi=0.05, phi_dot=0.0,  # rad, rad/s
                    duration=duration)


@register_law
@dataclass(frozen=True, eq=False)
class TabulatedLength(PiecewiseLaw):
    """Length programme through a tabulated length history (C2 cubic spline).

    Parameters
    ----------
    history : History
        A length history; its first time is the start of the phase.
    start_rate : float or None
        Rate [m/s] at the first knot: the spline is clamped to it there (not-a-knot at the
        end). ``None``: not-a-knot at both ends, and the initial rate is the spline's.

    Attributes
    ----------
    interpolant : scipy.interpolate.CubicSpline
        The length [m] against the time since the phase started [s].
    """

    history: History
    start_rate: float | None = None
    name: ClassVar[str] = "tabulated_length"
    kind: ClassVar[str] = "length"
    interpolant: CubicSpline = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.history, History) or self.history.quantity != "length":
            raise HistoryError(f"{self.name}.history: expected a length History, got {self.history!r}")
        rate = self.start_rate
        if rate is not None and not (isinstance(rate, (int, float)) and math.isfinite(rate)):
            raise HistoryError(f"{self.name}.start_rate = {rate!r} m/s: must be a finite number or None")
        from scipy.interpolate import CubicSpline

        x = self.history.time - self.history.time[0]
        if rate is None:
            bc: Any = "not-a-knot"
        elif x.size == 2:
            bc = ((1, float(rate)), (2, 0.0))  # two knots: clamped start, no curvature at the end
        else:
            bc = ((1, float(rate)), "not-a-knot")
        self._set_pieces(TimePolynomialLength,
                         {"interpolant": CubicSpline(x, self.history.value, bc_type=bc, extrapolate=False)})

    @classmethod
    def scenario_form(cls) -> ScenarioForm:
        """``law = "tabulated"``: a history file (tension or length), shared with the other tabulated law."""
        return TABULATED_FORM

    def provenance(self) -> dict[str, Any]:
        """Where the table came from: file, SHA-256, quantity, interpolation, number of samples."""
        return _history_provenance(self.history, "cubic_spline")

    def initial_rate(self, l0: float, omega: float) -> float:
        """The rate [m/s] the programme requires at its start (``l0`` [m] must be the first length)."""
        first = self.pieces()[0]
        if not isinstance(first, TimePolynomialLength):
            raise LawError(f"{self.name}: its pieces are not length programmes")
        return first.initial_rate(l0, omega)

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """Four lengths of a deployment from 1 km speeding up from 1.5 to 2 m/s over 0.3 orbit."""
        duration = 0.3 * 2 * math.pi / omega  # s
        time = np.linspace(0.0, duration, 4)  # s
        law = cls(History("length", time, 1e3 + 1.5 * time + 0.25 * time**2 / duration), start_rate=1.5)  # m, m/s
        return dict(law=law, l=1e3, l_dot=1.5,  # m, m/s
                    phi=0.0, phi_dot=0.0,  # rad, rad/s
                    duration=duration)


@register_law
@dataclass(frozen=True, eq=False)
class NominalProgramme(PiecewiseLaw):
    """Tracking of a nominal run by feedback on the length and rate errors.

    ``P = P_nom(t) + m_star omega^2 [k_l (l - l_ref(t)) + k_v (l_dot - l_dot_ref(t)) / omega]``

    ``t`` is the time since the phase started; ``(l_ref, l_dot_ref)`` is the cubic Hermite
    interpolant of the nominal length and rate (C1, error ``O(h^4)``), ``P_nom`` the PCHIP of
    the nominal tension (the Lagrangian ``P`` of a :class:`~tethersim.integrate.Trajectory`,
    so use the programme with ``tension_reference = "lagrangian"``). A run that starts on the
    nominal state follows the nominal run to the interpolation error; one that starts off it
    converges back. For a massless tether near the local vertical the length error obeys
    ``e'' + k_v e' + (k_l - 3) e = 0`` (``' = d / d(omega t)``): stable for ``k_l > 3``,
    ``k_v > 0``, critically damped at ``k_v = 2 sqrt(k_l - 3)``.

    Parameters
    ----------
    time : array_like
        Sample times of the nominal run [s], strictly increasing.
    length, length_rate : array_like
        Its length [m] and rate [m/s] at those times.
    tension : array_like
        Its (Lagrangian) tension [N].
    k_l, k_v : float
        Gains on the length and rate errors [1].
    """

    time: np.ndarray
    length: np.ndarray
    length_rate: np.ndarray
    tension: np.ndarray
    k_l: float = quantity("1")
    k_v: float = quantity("1")
    name: ClassVar[str] = "nominal_programme"
    reference: CubicHermiteSpline = field(init=False, repr=False)
    nominal_tension: PchipInterpolator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        arrays = {}
        for label in ("time", "length", "length_rate", "tension"):
            array = np.array(getattr(self, label), dtype=float)
            if array.ndim != 1 or array.size != np.size(self.time):
                raise LawError(f"{self.name}.{label}: expected a 1-d array as long as time ({np.size(self.time)})")
            bad = np.flatnonzero(~np.isfinite(array))
            if bad.size:
                raise LawError(f"{self.name}.{label}[{bad[0]}] = {array[bad[0]]!r}: must be finite")
            array.setflags(write=False)
            arrays[label] = array
            object.__setattr__(self, label, array)
        for gain in ("k_l", "k_v"):
            value = getattr(self, gain)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise LawError(f"{self.name}.{gain} = {value!r}: expected a finite real number")
            object.__setattr__(self, gain, float(value))
        # The same checks as a history (increasing times, positive lengths), with sample indices.
        History("length", arrays["time"], arrays["length"], source=self.name)
        from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

        x = arrays["time"] - arrays["time"][0]
        self._set_pieces(TimePolynomialTracking,
                         {"reference": CubicHermiteSpline(x, arrays["length"], arrays["length_rate"], extrapolate=False),
                          "nominal_tension": PchipInterpolator(x, arrays["tension"], extrapolate=False)},
                         self.k_l, self.k_v)

    @classmethod
    def scenario_form(cls) -> ScenarioForm:
        """``law = "nominal_programme"`` (in a phase): gains and a nested nominal law; the
        scenario builds a :class:`NominalTracking`, which the run turns into this programme."""
        return NOMINAL_PROGRAMME_FORM

    @classmethod
    def from_trajectory(cls, trajectory: Any, k_l: float, k_v: float) -> "NominalProgramme":
        """The programme that tracks a run's samples.

        Parameters
        ----------
        trajectory : Trajectory
            The nominal run (its ``time`` [s], ``state`` columns ``l``, ``l_dot`` and
            ``tension`` [N]); the knots are its samples. A sample closer than 1e-9 of the
            run's span to the sample before it (an event next to an output time) is dropped,
            so that no piece is too short for its end to be located.
        k_l, k_v : float
            Gains [1].
        """
        time = np.asarray(trajectory.time, dtype=float)
        keep = np.ones(time.size, dtype=bool)
        shortest = 1e-9 * (time[-1] - time[0])  # s
        last = time[0]
        for i in range(1, time.size):
            if time[i] - last <= shortest:
                keep[i] = False
            else:
                last = time[i]
        state = np.asarray(trajectory.state, dtype=float)
        l, l_dot = ELLIPTIC_STATE.index("l"), ELLIPTIC_STATE.index("l_dot")
        return cls(time[keep], state[keep, l], state[keep, l_dot], np.asarray(trajectory.tension, dtype=float)[keep],
                   k_l, k_v)

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """Tracking of seven samples of a deployment from 1 km at 1.5 m/s under the
        gravity-gradient tension, over 0.3 orbit, started 50 m short of the reference."""
        time = np.linspace(0.0, 0.3 * 2 * math.pi / omega, 7)  # s
        length = 1e3 + 1.5 * time  # m
        law = cls(time, length, np.full(time.size, 1.5), 3 * m_star * omega**2 * length, k_l=4.0, k_v=2.0)  # m/s, N
        return dict(law=law, l=950.0, l_dot=1.5,  # m, m/s
                    phi=0.0, phi_dot=0.0,  # rad, rad/s
                    duration=float(time[-1]))


def tabulated_law(history: History, interpolation: str, initial_rate: float | None = None) -> PiecewiseLaw:
    """The law that replays a history: what a scenario's ``law = "tabulated"`` builds.

    Parameters
    ----------
    history : History
        From :func:`read_history`.
    interpolation : str
        ``"linear"`` or ``"pchip"`` for a tension history, ``"cubic_spline"`` for a length one.
    initial_rate : float or None
        Length histories only: the rate [m/s] to clamp the spline to at the first knot
        (``None``: the spline's own, not-a-knot).

    Raises
    ------
    HistoryError
        If the interpolation does not fit the quantity, or an initial rate is given for a
        tension history.
    """
    allowed = INTERPOLATIONS[history.quantity]
    if interpolation not in allowed:
        raise HistoryError(f"interpolation = {interpolation!r} for the {history.quantity} history {history.source}: "
                           f"expected {' or '.join(repr(a) for a in allowed)}")
    if history.quantity == "tension":
        if initial_rate is not None:
            raise HistoryError(f"initial_rate = {initial_rate!r} m/s: only a length history takes an initial rate")
        return TabulatedTension(history, interpolation)
    return TabulatedLength(history, initial_rate)


@dataclass(frozen=True)
class NominalTracking(TensionLaw):
    """Track the run of a nominal law: a :class:`NominalProgramme` made when the run starts.

    A phase with this law tracks, by feedback on the length and rate errors, the run of the
    same problem with ``nominal`` in its place; that reference run is integrated when the
    run starts (:func:`tethersim.integrate.nominal.resolve_nominal_programmes`), never when
    a scenario is read or checked. The law itself is never integrated.

    Parameters
    ----------
    nominal : TensionLaw
        The nominal law whose run is tracked (not itself a nominal tracking).
    k_l, k_v : float
        Gains on the length and rate errors [1].
    """

    nominal: TensionLaw
    k_l: float = quantity("1")
    k_v: float = quantity("1")
    name: ClassVar[str] = "nominal_programme"

    def __post_init__(self) -> None:
        if not isinstance(self.nominal, TensionLaw) or isinstance(self.nominal, NominalTracking):
            raise LawError(f"{self.name}.nominal = {self.nominal!r}: expected a tension law other than a "
                           "nominal programme")
        for gain in ("k_l", "k_v"):
            value = getattr(self, gain)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise LawError(f"{self.name}.{gain} = {value!r}: expected a finite real number")
            object.__setattr__(self, gain, float(value))

    def values(self) -> tuple[float, ...]:
        return ()

    def provenance(self) -> dict[str, Any]:
        """The gains and the nominal law (its name and its own provenance)."""
        return {"k_l": {"value": self.k_l, "units": "1"}, "k_v": {"value": self.k_v, "units": "1"},
                "nominal": {"law": self.nominal.name, "law_parameters": self.nominal.provenance()}}

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        return ()

    def programme(self, nominal_run: Any) -> NominalProgramme:
        """The tracking law of a nominal run's samples (a Trajectory of the tracked phase only)."""
        return NominalProgramme.from_trajectory(nominal_run, self.k_l, self.k_v)


def _history_provenance(history: History, interpolation: str) -> dict[str, Any]:
    return {"file": history.source, "sha256": history.sha256, "quantity": history.quantity,
            "interpolation": interpolation, "samples": int(len(history.time))}


def _tabulated_from_scenario(file: Path, interpolation: str, initial_rate: float | None) -> PiecewiseLaw:
    return tabulated_law(read_history(file), interpolation, initial_rate)


#: The scenario form ``law = "tabulated"`` (both tabulated laws).
TABULATED_FORM = ScenarioForm(
    name="tabulated",
    meaning="replay a tabulated history from a CSV file",
    doc="""``law = "tabulated"``: replay a history read from a CSV file (time and tension, or time
    and length; see :func:`tethersim.control.tabulated.read_history`).""",
    keys={
        "file": ScenarioKey("CSV file with columns 'time [s]' and 'tension [N]' or 'length [m]', relative to the "
                            "scenario file", path=True),
        "interpolation": ScenarioKey("linear or pchip (tension history), cubic_spline (length history)",
                                     choices=tuple(sorted({i for values in INTERPOLATIONS.values() for i in values}))),
        "initial_rate": ScenarioKey("length rate the spline starts with (length history)", unit="m s-1", optional=True),
    },
    build=_tabulated_from_scenario,
    errors=(HistoryError, OSError),
    error_key="file",
)

#: The scenario form ``law = "nominal_programme"`` (a phase that tracks the run of a nominal law).
NOMINAL_PROGRAMME_FORM = ScenarioForm(
    name="nominal_programme",
    meaning="track the run of a nominal law by feedback",
    doc="""``law = "nominal_programme"`` (in a phase): track the run of a nominal law.

    The reference is the run of the same scenario with the nominal law in this phase
    (``[phases.tension.nominal]``, any other law), integrated when the run starts (never when
    the scenario is read or checked); this phase then applies ``P = P_nom(t) + m_star
    omega^2 [k_l (l - l_ref(t)) + k_v (l_dot - l_dot_ref(t)) / omega]``
    (:class:`tethersim.control.tabulated.NominalTracking`) with the phase's own ends.
    Requires ``tether.tension_reference = "lagrangian"`` (the reference tension is the
    Lagrangian one).
    """,
    keys={
        "k_l": ScenarioKey("gain on the length error", unit="1"),
        "k_v": ScenarioKey("gain on the rate error", unit="1"),
        "nominal": ScenarioKey("the nominal law whose run is tracked", law=True),
    },
    build=lambda k_l, k_v, nominal: NominalTracking(nominal, k_l, k_v),
    errors=(LawError,),
    phases_only="its reference is the run of the nominal law in that phase",
    lagrangian_only="a nominal_programme tracks the Lagrangian tension of its nominal run",
)
