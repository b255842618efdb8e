"""The limits at the boundary: outputs checked, temporary files cleaned, interrupts kept, units
and scenario errors bounded."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from fake_run import SMALL_SCENARIO, fake_dataset
from tethersim.io import interrupts
from tethersim.io.files import (
    STALE_AGE,
    Output,
    OutputError,
    atomic_output,
    check_outputs,
    remove_stale_temporaries,
    write_netcdf,
)
from tethersim.io.scenario import Scenario, ScenarioError
from tethersim.io.scenario.fields import MAX_REPORTED_ERRORS, MESSAGE_LIMIT
from tethersim.io.units import MAX_QUANTITY_LENGTH, UnitError, to_si


def aged(path: Path, seconds: float) -> Path:
    then = time.time() - seconds
    os.utime(path, (then, then))
    return path


def dead_pid() -> int:
    """The id of a process that has ended (a child, reaped)."""
    pid = os.fork()
    if pid == 0:
        os._exit(0)
    os.waitpid(pid, 0)
    return pid


# --- temporary files ---------------------------------------------------------------------

def test_an_old_temporary_file_of_an_ended_process_is_removed(tmp_path):
    stale = tmp_path / f".run.nc.tethersim-{dead_pid()}-abc123.tmp"
    stale.write_bytes(b"x" * 10)
    aged(stale, STALE_AGE + 60.0)
    assert remove_stale_temporaries(tmp_path) == [stale]


def test_a_recent_temporary_file_is_kept(tmp_path):
    recent = tmp_path / f".run.nc.tethersim-{dead_pid()}-abc123.tmp"
    recent.write_bytes(b"x")
    assert (remove_stale_temporaries(tmp_path), recent.exists()) == ([], True)


def test_an_old_temporary_file_of_a_running_process_is_kept(tmp_path):
    mine = tmp_path / f".run.nc.tethersim-{os.getpid()}-abc123.tmp"
    mine.write_bytes(b"x")
    aged(mine, STALE_AGE + 60.0)
    assert (remove_stale_temporaries(tmp_path), mine.exists()) == ([], True)


@pytest.mark.parametrize("name", [".run.nc.abc123.tmp", "run.nc.tethersim-1-abc.tmp", ".notes.tmp",
                                  ".run.nc.tethersim-x-a.tmp"])
def test_an_old_file_not_named_as_a_temporary_file_of_tethersim_is_kept(tmp_path, name):
    other = tmp_path / name
    other.write_bytes(b"x")
    aged(other, STALE_AGE + 60.0)
    assert (remove_stale_temporaries(tmp_path), other.exists()) == ([], True)


def test_an_interrupted_write_leaves_no_temporary_file(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(tmp_path / "run.nc") as temporary:
            temporary.write_bytes(b"partial")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_a_library_swallowed_stops_the_rename(tmp_path, monkeypatch):
    monkeypatch.setattr(interrupts._State, "signal", signal.SIGINT)  # as the handler records it
    with pytest.raises(KeyboardInterrupt):
        write_netcdf(fake_dataset(), tmp_path / "run.nc")
    assert list(tmp_path.iterdir()) == []


def test_the_exit_code_after_a_signal_is_128_plus_its_number(monkeypatch):
    monkeypatch.setattr(interrupts._State, "signal", signal.SIGTERM)
    assert (interrupts.exit_code(), interrupts.message()) == (143, "terminated (SIGTERM)")


# --- outputs -----------------------------------------------------------------------------

def test_outputs_through_a_symbolic_link_are_the_same_file(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "alias").symlink_to(tmp_path / "real")
    with pytest.raises(OutputError, match="both name"):
        check_outputs([Output("output", tmp_path / "real" / "a.nc"), Output("CSV output", tmp_path / "alias" / "a.nc")])


def test_a_file_in_the_figure_folder_that_is_no_figure_is_accepted(tmp_path):
    check_outputs([Output("output", tmp_path / "run.nc"), Output("figure folder", tmp_path, files=("a.png",))])


def test_a_figure_folder_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "figures").write_text("a file")
    with pytest.raises(OutputError, match="is not a folder"):
        check_outputs([Output("figure folder", tmp_path / "figures", files=("a.png",))])


def test_checking_outputs_creates_nothing(tmp_path):
    check_outputs([Output("output", tmp_path / "run.nc"), Output("figure folder", tmp_path / "new" / "figures",
                                                                  files=("a.png",))])
    assert list(tmp_path.iterdir()) == []


# --- units -------------------------------------------------------------------------------

@pytest.mark.parametrize("text", ["1 m + 0.2 m", "1 m - 0.2 m", "1 m+m", "3 m s-1", "1 m / 0", "1 m^(1/0)", "1 m^nan",
                                  "1 km**1000", "1 m ** m", "1 m;", "1 m!", "1 m,s"])
def test_malformed_unit_text_is_a_unit_error(text):
    with pytest.raises(UnitError):
        to_si(text, "m")


@pytest.mark.parametrize("text, expected", [("2 s^-1", 2.0), ("2 s**-1", 2.0), ("2 s^(-1)", 2.0), ("-2 Hz", -2.0)])
def test_a_minus_sign_of_an_exponent_or_of_the_number_is_accepted(text, expected):
    assert to_si(text, "1/s") == expected


def test_arithmetic_is_refused_in_plain_words():
    with pytest.raises(UnitError, match="arithmetic is not accepted"):
        to_si("1 m + 0.2 m", "m")


def test_a_quantity_string_beyond_the_length_cap_is_refused_without_parsing():
    with pytest.raises(UnitError, match=f"at most {MAX_QUANTITY_LENGTH} characters"):
        to_si("1" + " " * 100_000 + "x", "m")


# --- scenario errors ---------------------------------------------------------------------

def test_a_scenario_error_keeps_the_first_problems_and_counts_the_others():
    error = ScenarioError([f"problem {i}" for i in range(MAX_REPORTED_ERRORS + 7)])
    assert (len(error.errors), error.omitted, str(error).splitlines()[-1]) == (MAX_REPORTED_ERRORS, 7, "... and 7 more")


def test_a_scenario_error_cuts_a_long_message():
    (message,) = ScenarioError(["x" * 10 * MESSAGE_LIMIT]).errors
    assert message == "x" * MESSAGE_LIMIT + f"... ({10 * MESSAGE_LIMIT} characters)"


def test_an_unknown_key_of_a_million_characters_is_shortened():
    text = SMALL_SCENARIO.replace("[spacecraft]\n", f"[spacecraft]\n{'k' * 1_000_000} = 1\n")
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_text(text)
    assert caught.value.errors[0].startswith(f"spacecraft.{'k' * 80}... (1000000 characters): unknown key")
