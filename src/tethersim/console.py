"""The ``tethersim`` command's entry point: the signal handlers first, then the command line.

Importing the command line (typer) and, inside a command, heyoka takes a second or more. A
Ctrl-C (or SIGTERM) there must end the command as one anywhere else does: one line
``error: interrupted`` and exit status 130 (143), never a traceback and never exit 0. So this
module imports only :mod:`tethersim.io.interrupts` (which imports only :mod:`signal`), installs
its handlers, and imports the rest inside its ``try``; :func:`tethersim.cli.main` takes over
from there.
"""

from __future__ import annotations

import sys

from tethersim.io import interrupts

__all__ = ["main"]


def main() -> None:
    """Entry point of the ``tethersim`` command (``[project.scripts]`` of pyproject.toml)."""
    interrupts.install()
    try:
        from tethersim.cli import main as command_line

        command_line()  # always raises SystemExit
    except BaseException:  # noqa: BLE001 - an interrupt anywhere, whatever it became
        if interrupts.received() is None:
            raise
        interrupts.mute()
        interrupts.report(lambda text: print(f"error: {text}", file=sys.stderr))
        sys.exit(interrupts.exit_code())
