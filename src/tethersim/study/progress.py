"""A study's progress on one line of a terminal: cases done of all, rate and time left.

:class:`ProgressBar` is the ``progress`` callback of :func:`tethersim.study.sweep`, which calls
it with (cases finished, cases) each time a case finishes, on whichever executor it ran (in this
process, or as the futures of Dask distributed complete); a resumed study counts the cases its
store held already. The rate is the cases finished since the first call over the time since it,
so that neither the nominal run, nor a cluster's start, nor the first compilation, nor the cases
of an earlier run count; the time left is the cases left at that rate. The line is redrawn in
place (a carriage return) at most every ``interval`` seconds, and always for the last case.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["ProgressBar", "format_duration"]

#: Seconds between two redraws of the line (the last case is always drawn).
INTERVAL = 0.1  # s

#: Characters of the bar itself.
WIDTH = 24


def format_duration(seconds: float) -> str:
    """``H:MM:SS`` of a duration [s] (rounded up to the second), ``--:--:--`` when unknown."""
    if not math.isfinite(seconds) or seconds < 0.0:
        return "--:--:--"
    whole = int(math.ceil(seconds))
    return f"{whole // 3600}:{whole // 60 % 60:02d}:{whole % 60:02d}"


class ProgressBar:
    """Draws ``cases 12/100 [###.....]  12%  2.40 cases/s  0:00:37 left`` on ``stream``.

    Parameters
    ----------
    stream : text stream
        Where the line goes (standard error in ``tethersim sweep``).
    clock : callable, optional
        Seconds of a monotonic clock [s] (:func:`time.monotonic`).
    interval : float, optional
        Least time between two redraws [s].
    """

    def __init__(self, stream: TextIO, *, clock: Callable[[], float] = time.monotonic,
                 interval: float = INTERVAL) -> None:
        self.stream = stream
        self.clock = clock
        self.interval = interval
        self._start: tuple[float, int] | None = None
        self._drawn_at = -math.inf
        self._width = 0

    def line(self, finished: int, total: int, now: float) -> str:
        """The text of the bar after ``finished`` of ``total`` cases at time ``now`` [s]."""
        start_time, start_cases = self._start if self._start is not None else (now, finished)
        elapsed, done = now - start_time, finished - start_cases
        rate = done / elapsed if elapsed > 0.0 and done > 0 else math.nan
        left = (total - finished) / rate if math.isfinite(rate) else (0.0 if finished >= total else math.nan)
        fraction = finished / total if total else 1.0
        filled = int(WIDTH * fraction)
        shown_rate = f"{rate:.3g} cases/s" if math.isfinite(rate) else "-- cases/s"
        return (f"cases {finished}/{total} [{'#' * filled}{'.' * (WIDTH - filled)}] {100.0 * fraction:3.0f}%  "
                f"{shown_rate}  {format_duration(left)} left")

    def __call__(self, finished: int, total: int) -> None:
        now = self.clock()
        if self._start is None:
            self._start = (now, finished)
        if finished < total and now - self._drawn_at < self.interval:
            return
        self._drawn_at = now
        text = self.line(finished, total, now)
        self.stream.write("\r" + text + " " * max(self._width - len(text), 0))
        self.stream.flush()
        self._width = len(text)

    def close(self) -> None:
        """End the line (when one was drawn)."""
        if self._width:
            self.stream.write("\n")
            self.stream.flush()
            self._width = 0
