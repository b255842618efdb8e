"""The compile cache cannot hurt: a damaged or planted entry is never loaded, the folder is the
user's own, leftovers are pruned, and bad settings are refused in one line.

The tests run as root here and in CI, so another user's folder is simulated by changing the
uid the process sees (``os.geteuid``), not by files of another owner.
"""

from __future__ import annotations

import logging
import os
import pickle
import stat
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tethersim import cli
from tethersim.integrate import CacheError, HeyokaEngine, SolverSettings, run
from tethersim.integrate import engines
from tethersim.integrate.cache import (
    _MAGIC,
    STALE_TEMPORARY_AGE,
    DiskCache,
    _mac,
    cache_directory,
    cache_subfolder,
    checked_cache_directory,
    cpu_description,
)
from tethersim.io.scenario import Scenario

DEMO = Path(__file__).resolve().parents[2] / "examples" / "demo.toml"
LOGGER = "tethersim.integrate.cache"


@pytest.fixture(scope="module")
def short_demo():
    return replace(Scenario.from_toml(DEMO).to_problem(), duration=600.0)


@pytest.fixture
def folder(tmp_path, monkeypatch) -> Path:
    """An empty cache folder of its own and an empty memory cache."""
    path = tmp_path / "cache"
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(path))
    monkeypatch.delenv("TETHERSIM_CACHE_MAX_MB", raising=False)
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    return path


def _only_entry(folder: Path) -> Path:
    (entry,) = folder.glob("heyoka-*.pickle")
    return entry


@pytest.fixture
def filled(folder, short_demo):
    """The folder after one run of the short demo: (its one entry, the run's states)."""
    states = run(short_demo).state
    HeyokaEngine._memory.clear()
    return _only_entry(folder), states


# -- a damaged entry is discarded, compiled again, and the run is unchanged ---------------------

def _flip(data: bytes, offset: int) -> bytes:
    return data[:offset] + bytes([data[offset] ^ 0xFF]) + data[offset + 1:]


#: Ways an entry can be damaged: a byte flipped in the format line, in the MAC, in the middle
#: and at the end of the pickle (machine code: the ``Illegal instruction`` case), cut short.
DAMAGES = {
    "format": lambda data: _flip(data, 3),
    "mac": lambda data: _flip(data, 30),
    "middle": lambda data: _flip(data, len(data) // 2),
    "last": lambda data: _flip(data, len(data) - 1),
    "truncated": lambda data: data[: len(data) // 2],
}


@pytest.fixture(params=sorted(DAMAGES))
def damaged_run(request, filled, short_demo, caplog):
    """A run over a damaged entry: (the entry, the first run's states, this run's states,
    the warnings logged, the damaged bytes)."""
    entry, states = filled
    damaged = DAMAGES[request.param](entry.read_bytes())
    entry.write_bytes(damaged)
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        again = run(short_demo).state
    warnings = [r.getMessage() for r in caplog.records if r.name == LOGGER]
    return entry, states, again, warnings, damaged


def test_a_run_over_a_damaged_entry_equals_the_first_run(damaged_run) -> None:
    _, states, again, _, _ = damaged_run
    np.testing.assert_array_equal(again, states)


def test_a_damaged_entry_gives_one_warning_naming_it(damaged_run) -> None:
    entry, _, _, warnings, _ = damaged_run
    assert len(warnings) == 1 and str(entry) in warnings[0] and "\n" not in warnings[0], warnings


def test_a_damaged_entry_is_written_again(damaged_run) -> None:
    entry, _, _, _, damaged = damaged_run
    assert entry.read_bytes() != damaged


def test_the_entry_written_again_loads_without_a_warning(damaged_run, short_demo, caplog) -> None:
    HeyokaEngine._memory.clear()
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        run(short_demo)
    assert [r.getMessage() for r in caplog.records if r.name == LOGGER] == []


def test_a_sound_entry_loads_without_a_warning(filled, short_demo, caplog) -> None:
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        run(short_demo)
    assert [r.getMessage() for r in caplog.records if r.name == LOGGER] == []


def test_a_sound_entry_is_served_from_the_disk(filled, short_demo, monkeypatch) -> None:
    def no_compile(*args, **kwargs):
        raise AssertionError("compiled although the disk cache holds the integrator")

    monkeypatch.setattr(HeyokaEngine, "_compile", no_compile)
    entry, states = filled
    np.testing.assert_array_equal(run(short_demo).state, states)


# -- a planted entry is never unpickled --------------------------------------------------------

class _Marker:
    """An object whose unpickling creates the file ``path`` (as a planted pickle could run
    any code)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (open, (str(self.path), "w"))


def _plant_raw(entry: Path, marker: Path) -> None:
    entry.write_bytes(pickle.dumps(_Marker(marker)))


def _plant_with_a_checksum(entry: Path, marker: Path) -> None:
    # The author writes the format line and a checksum of the pickle in the MAC's place.
    import hashlib

    payload = pickle.dumps(_Marker(marker))
    entry.write_bytes(_MAGIC + hashlib.sha256(payload).digest() + payload)


def _plant_with_another_key(entry: Path, marker: Path) -> None:
    # A well-formed entry, signed with a key other than the folder's.
    payload = pickle.dumps(_Marker(marker))
    entry.write_bytes(_MAGIC + _mac(b"k" * 32, entry.name, payload) + payload)


@pytest.mark.parametrize("plant", [_plant_raw, _plant_with_a_checksum, _plant_with_another_key])
def test_a_planted_pickle_is_never_unpickled(filled, short_demo, tmp_path, plant) -> None:
    entry, _ = filled
    marker = tmp_path / "marker"
    plant(entry, marker)
    run(short_demo)
    assert not marker.exists()


def test_an_entry_copied_under_another_name_is_refused(filled, folder, short_demo, caplog) -> None:
    # The MAC covers the name, so a sound entry of another integrator (here another tolerance)
    # cannot be served in place of this one.
    entry, states = filled
    other = replace(short_demo, solver=SolverSettings(engine="heyoka", tolerance=1e-12))
    run(other)
    (other_entry,) = set(folder.glob("heyoka-*.pickle")) - {entry}
    entry.write_bytes(other_entry.read_bytes())
    HeyokaEngine._memory.clear()
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        run(short_demo)
    assert any(str(entry) in r.getMessage() for r in caplog.records if r.name == LOGGER)


# -- the key of an entry: the CPU ----------------------------------------------------------------

def test_an_entry_of_another_cpu_is_not_served(filled, folder, short_demo, monkeypatch) -> None:
    monkeypatch.setattr(engines, "host_identity", lambda: "another-cpu")
    monkeypatch.setattr(HeyokaEngine, "_keys", {})
    run(short_demo)
    assert len(list(folder.glob("heyoka-*.pickle"))) == 2


X86_BLOCK = """\
processor\t: {processor}
vendor_id\t: GenuineIntel
cpu family\t: 6
model\t\t: 85
model name\t: Intel(R) Xeon(R) Processor @ 2.00GHz
stepping\t: 4
microcode\t: 0x1
cpu MHz\t\t: {mhz}
flags\t\t: fpu sse sse2 avx avx2 {extra}
bogomips\t: {bogomips}

"""


def _cpuinfo(mhz: str = "2000.170", bogomips: str = "4000.34", extra: str = "avx512f", processor: int = 0) -> str:
    return X86_BLOCK.format(mhz=mhz, bogomips=bogomips, extra=extra, processor=processor)


def test_the_cpu_description_ignores_clock_speeds() -> None:
    assert cpu_description(_cpuinfo(mhz="1200.000", bogomips="2400.00")) == cpu_description(_cpuinfo())


def test_the_cpu_description_follows_the_instruction_set_extensions() -> None:
    assert cpu_description(_cpuinfo(extra="")) != cpu_description(_cpuinfo())


def test_the_cpu_description_reads_the_first_processor_only() -> None:
    assert cpu_description(_cpuinfo() + _cpuinfo(extra="", processor=1)) == cpu_description(_cpuinfo())


# -- the folder is the user's own ------------------------------------------------------------------

def test_a_new_folder_and_its_new_parents_are_owner_only(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path / "a" / "b"))
    checked_cache_directory()
    modes = [stat.S_IMODE(os.stat(p).st_mode) for p in (tmp_path / "a", tmp_path / "a" / "b")]
    assert modes == [0o700, 0o700]


def test_entries_and_key_are_owner_only(filled, folder) -> None:
    entry, _ = filled
    assert [stat.S_IMODE(os.stat(p).st_mode) for p in (entry, folder / "mac.key")] == [0o600, 0o600]


def test_pint_s_subfolder_is_owner_only(folder) -> None:
    subfolder = cache_subfolder("pint")
    assert stat.S_IMODE(os.stat(subfolder).st_mode) == 0o700


def test_an_existing_folder_readable_by_others_is_accepted(folder) -> None:
    folder.mkdir(mode=0o755)
    os.chmod(folder, 0o755)  # the entries are no secret; the key file is 0600
    assert checked_cache_directory() == folder


@pytest.mark.parametrize("mode", [0o777, 0o775, 0o757, 0o720], ids=lambda mode: f"{mode:04o}")
def test_a_folder_writable_by_group_or_others_is_refused(folder, mode: int) -> None:
    folder.mkdir()
    os.chmod(folder, mode)
    with pytest.raises(CacheError, match=f"writable by group or others \\(mode {mode:04o}\\): run `chmod go-w"):
        checked_cache_directory()


def test_a_folder_of_another_user_is_refused(folder, monkeypatch) -> None:
    folder.mkdir(mode=0o700)
    uid = os.stat(folder).st_uid
    monkeypatch.setattr(os, "geteuid", lambda: uid + 1)
    with pytest.raises(CacheError, match=f"belongs to uid {uid}, not to you \\(uid {uid + 1}\\)"):
        checked_cache_directory()


def test_a_key_readable_by_others_is_refused(filled, folder) -> None:
    os.chmod(folder / "mac.key", 0o644)
    with pytest.raises(CacheError, match="mac.key .* is readable by group or others"):
        DiskCache.open()


def test_a_key_of_another_user_is_refused(filled, folder, monkeypatch) -> None:
    uid = os.stat(folder).st_uid
    real_fstat = os.fstat

    def fstat(fd: int) -> os.stat_result:  # the key file as another user's
        status = list(real_fstat(fd))
        status[stat.ST_UID] = uid + 1
        return os.stat_result(status)

    monkeypatch.setattr(os, "fstat", fstat)
    with pytest.raises(CacheError, match=f"mac.key .* belongs to uid {uid + 1}"):
        DiskCache.open()


def test_a_damaged_key_is_replaced_by_a_new_one(filled, folder, caplog) -> None:
    (folder / "mac.key").write_bytes(b"short")
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        disk = DiskCache.open()
    assert len(disk.key) == 32 and (folder / "mac.key").read_bytes() == disk.key


def test_a_key_made_meanwhile_by_another_process_is_the_one_used(folder) -> None:
    from tethersim.integrate.cache import _new_key

    checked_cache_directory()
    (folder / "mac.key").write_bytes(b"o" * 32)
    os.chmod(folder / "mac.key", 0o600)
    assert _new_key(folder, replace=False) == b"o" * 32


def test_a_key_is_made_on_a_file_system_without_hard_links(folder, monkeypatch) -> None:
    def no_link(source, target):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "link", no_link)
    disk = DiskCache.open()
    assert (folder / "mac.key").read_bytes() == disk.key


def test_a_folder_that_cannot_be_created_means_no_disk_cache(tmp_path, monkeypatch) -> None:
    def refused(path, mode=0o777):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(tmp_path / "read-only"))
    monkeypatch.setattr(os, "mkdir", refused)
    assert DiskCache.open() is None


def test_a_relative_xdg_cache_home_is_ignored(monkeypatch) -> None:
    monkeypatch.delenv("TETHERSIM_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")
    assert cache_directory() == Path.home() / ".cache" / "tethersim"


# -- leftovers of a killed writer ------------------------------------------------------------------

@pytest.fixture
def leftovers(folder, short_demo):
    """A stale and a fresh temporary file in the folder, then a run that writes an entry:
    (the stale one, the fresh one)."""
    folder.mkdir(mode=0o700)
    stale, fresh = folder / "heyoka-x.pickle.stale.tmp", folder / "heyoka-x.pickle.live.tmp"
    for path in (stale, fresh):
        path.write_bytes(b"half an entry")
    old = time.time() - STALE_TEMPORARY_AGE - 60.0
    os.utime(stale, (old, old))
    run(short_demo)
    return stale, fresh


def test_a_stale_temporary_file_is_removed(leftovers) -> None:
    stale, _ = leftovers
    assert not stale.exists()


def test_a_fresh_temporary_file_is_kept(leftovers) -> None:
    # It may be another process's entry being written.
    _, fresh = leftovers
    assert fresh.exists()


def test_a_write_leaves_no_temporary_file(filled, folder) -> None:
    assert list(folder.glob("*.tmp")) == []


# -- settings refused through the command line: exit 2, one line ---------------------------------

runner = CliRunner()


def _cli_run(tmp_path: Path) -> object:
    return runner.invoke(cli.app, ["run", str(DEMO), "-o", str(tmp_path / "out.nc")])


@pytest.mark.parametrize("text", ["abc", "-1", "nan", "inf", "1e400", "12 MB"])
def test_a_bad_cache_size_exits_2_in_one_line(folder, tmp_path, monkeypatch, text: str) -> None:
    monkeypatch.setenv("TETHERSIM_CACHE_MAX_MB", text)
    result = _cli_run(tmp_path)
    assert (result.exit_code, result.stderr.splitlines()) == (
        2, [f"error: TETHERSIM_CACHE_MAX_MB = {text!r}: expected a size in MiB, at least 0 "
            "(such as 512, the size when it is unset)"])


def test_a_cache_folder_that_is_a_file_exits_2_in_one_line(tmp_path, monkeypatch) -> None:
    file = tmp_path / "file"
    file.write_text("not a folder")
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(file))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    result = _cli_run(tmp_path)
    assert (result.exit_code, result.stderr.splitlines()) == (
        2, [f"error: compile cache folder {file} (from TETHERSIM_CACHE_DIR) is a file, not a folder: "
            "set TETHERSIM_CACHE_DIR to a folder of your own (it is created if missing)"])


def test_a_cache_folder_under_a_file_exits_2_in_one_line(tmp_path, monkeypatch) -> None:
    file = tmp_path / "file"
    file.write_text("not a folder")
    monkeypatch.setenv("TETHERSIM_CACHE_DIR", str(file / "cache"))
    monkeypatch.setattr(HeyokaEngine, "_memory", {})
    result = _cli_run(tmp_path)
    assert (result.exit_code, len(result.stderr.splitlines())) == (2, 1), result.stderr


def test_a_cache_folder_of_another_user_exits_2_in_one_line(folder, tmp_path, monkeypatch) -> None:
    folder.mkdir(mode=0o700)
    uid = os.stat(folder).st_uid
    monkeypatch.setattr(os, "geteuid", lambda: uid + 1)
    result = _cli_run(tmp_path)
    assert (result.exit_code, len(result.stderr.splitlines()), "Traceback" in result.output) == (2, 1, False)


def test_a_cache_folder_writable_by_others_exits_2_in_one_line(folder, tmp_path) -> None:
    folder.mkdir()
    os.chmod(folder, 0o777)
    result = _cli_run(tmp_path)
    assert (result.exit_code, len(result.stderr.splitlines()), "Traceback" in result.output) == (2, 1, False)
