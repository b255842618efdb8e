"""Ctrl-C and SIGTERM, remembered: no interrupt of a command is lost or turned into another error.

Python raises ``KeyboardInterrupt`` wherever the main thread happens to be when SIGINT
arrives. Two places lose it: raised inside a destructor or a weakref callback (as when h5py
frees an object while a netCDF file is written) it is printed as "Exception ignored" and
dropped, and the command goes on to exit 0; raised inside the initialisation of a compiled
module (heyoka while it is imported) it becomes an ``ImportError``, or leaves a half-imported
package behind (``module 'sympy' has no attribute 'core'``).

:func:`install` sets handlers for SIGINT and SIGTERM that raise ``KeyboardInterrupt`` as
Python does and also remember the signal. :func:`check` raises it again at the safe points
(before an output is renamed into place, at the end of a command), and the command line
reports any error that follows an interrupt as the interrupt: one line
(:func:`report`) and the exit status ``128 + signal number`` (:func:`exit_code`: 130 for
Ctrl-C, 143 for SIGTERM). Without :func:`install` (the Python API, a test runner) nothing
changes: :func:`received` is None and :func:`check` does nothing.

This module imports nothing but :mod:`signal` and :mod:`sys`, so that the command's entry point can install the handlers before any heavy
import.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from types import FrameType

__all__ = ["check", "exit_code", "install", "message", "mute", "received", "report"]

#: The signals a command turns into an orderly stop.
SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: Exit status of a command stopped by Ctrl-C (128 + SIGINT, as a shell reports it).
INTERRUPTED = 128 + signal.SIGINT


class _State:
    """The first signal received (None: none) and whether it has been reported."""

    signal: int | None = None
    reported: bool = False


def install() -> None:
    """Handle SIGINT and SIGTERM: remember the first, raise ``KeyboardInterrupt`` on each.

    Once a signal is received, errors Python cannot raise (in destructors: an interrupt
    swallowed there, or a library's half-built object failing to close) are no longer printed:
    the command reports the interrupt, in one line.
    """
    for number in SIGNALS:
        signal.signal(number, _raise_interrupt)
    sys.unraisablehook = _unraisable


def _unraisable(unraisable: sys.UnraisableHookArgs) -> None:
    if _State.signal is None:
        sys.__unraisablehook__(unraisable)


def _raise_interrupt(number: int, frame: FrameType | None) -> None:
    if _State.signal is None:
        _State.signal = number
    raise KeyboardInterrupt


def _remember(number: int, frame: FrameType | None) -> None:
    if _State.signal is None:
        _State.signal = number


def mute() -> None:
    """From now on a signal is only remembered (the command is ending: nothing is interrupted)."""
    for number in SIGNALS:
        signal.signal(number, _remember)


def received() -> int | None:
    """The number of the first signal received since :func:`install`, or None."""
    return _State.signal


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a signal was received (even one a library swallowed)."""
    if _State.signal is not None:
        raise KeyboardInterrupt


def exit_code() -> int:
    """The exit status after an interrupt: ``128 + signal number`` (130 for Ctrl-C)."""
    return 128 + _State.signal if _State.signal is not None else INTERRUPTED


def message() -> str:
    """``"interrupted"`` (Ctrl-C) or ``"terminated (SIGTERM)"``."""
    if _State.signal is None or _State.signal == signal.SIGINT:
        return "interrupted"
    return f"terminated ({signal.Signals(_State.signal).name})"


def report(echo: Callable[[str], None]) -> None:
    """Pass :func:`message` to ``echo``; after a signal, once however often it is called."""
    if _State.signal is None:
        echo(message())
    elif not _State.reported:
        _State.reported = True
        echo(message())
