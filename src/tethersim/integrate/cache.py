"""The on-disk cache of compiled integrators: its folder, its limits, and checked entries.

A compiled heyoka integrator holds machine code for the CPU it was compiled on, and it is
stored as a pickle, so a cache entry is trusted code: a damaged entry can crash the process
(one flipped byte gave ``Illegal instruction``) and a planted one runs its author's code
when it is unpickled. Hence (``docs/cache.md`` explains the choices):

- the folder is created ``0700`` (and its missing parents too) and is refused
  (:class:`CacheError`) when it belongs to another user or is writable by group or others;
- every entry carries a keyed BLAKE2b-256 MAC of its name and its pickle, under a secret of
  32 random bytes in the folder's ``mac.key`` (``0600``, refused likewise when another user
  could have written or read it); an entry that fails the check is never unpickled: it is
  deleted, compiled again, and one line is logged as a warning;
- the entry's name holds a hash of the host CPU (:func:`host_identity`), since code compiled
  for another CPU can use instructions this one lacks;
- temporary files left by a writer that was killed are deleted once older than
  :data:`STALE_TEMPORARY_AGE`.
"""

from __future__ import annotations

import functools
import hashlib
import hmac
import logging
import math
import os
import pickle
import platform
import secrets
import stat
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["CPU_FIELDS", "CacheError", "DEFAULT_CACHE_LIMIT_MB", "DiskCache", "STALE_TEMPORARY_AGE",
           "cache_directory", "cache_limit", "cache_subfolder", "checked_cache_directory", "cpu_description",
           "host_identity", "prune_cache"]

logger = logging.getLogger(__name__)

#: Size the on-disk cache is kept under unless ``$TETHERSIM_CACHE_MAX_MB`` says otherwise [MiB]
#: (an entry is 0.5-1 MiB; the speed benchmark's tolerance scan writes 64).
DEFAULT_CACHE_LIMIT_MB = 512

#: Age past which a temporary file of the cache folder is a writer's leftover and deleted [s].
#: A live writer writes its temporary file at once (one pickle of about 1 MiB, well under a
#: second even on a slow disk) and renames it, so an hour leaves a wide margin.
STALE_TEMPORARY_AGE = 3600.0

#: First bytes of an entry: the format, then the 32-byte MAC, then the pickle.
_MAGIC = b"tethersim-cache-entry 1\n"
_MAC_SIZE = 32
_KEY_NAME = "mac.key"
_KEY_SIZE = 32


class CacheError(ValueError):
    """The compile cache cannot be used as configured: an environment variable has a bad
    value, or the folder is not a folder or could hold another user's files."""


def cache_directory() -> Path:
    """Folder of the on-disk cache of compiled integrators.

    ``$TETHERSIM_CACHE_DIR``, else ``$XDG_CACHE_HOME/tethersim`` (an absolute path; a
    relative one is ignored, as the XDG specification asks), else ``~/.cache/tethersim``.
    Nothing is created or checked here (:func:`checked_cache_directory` does).
    """
    explicit = os.environ.get("TETHERSIM_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME")
    if not base or not os.path.isabs(base):
        base = str(Path.home() / ".cache")
    return Path(base) / "tethersim"


def _origin() -> str:
    """Where :func:`cache_directory` took the folder from, for messages."""
    return "from TETHERSIM_CACHE_DIR" if os.environ.get("TETHERSIM_CACHE_DIR") else "the default location"


def _advice() -> str:
    return "set TETHERSIM_CACHE_DIR to a folder of your own (it is created if missing)"


def cache_limit() -> int:
    """Bytes the on-disk cache is kept under: ``$TETHERSIM_CACHE_MAX_MB`` MiB, else
    :data:`DEFAULT_CACHE_LIMIT_MB`; the least recently used entries are deleted first.

    Raises
    ------
    CacheError
        The variable is not a finite number of MiB at least 0.
    """
    text = os.environ.get("TETHERSIM_CACHE_MAX_MB")
    if text is None or not text.strip():
        return DEFAULT_CACHE_LIMIT_MB * 2**20
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0.0):
        raise CacheError(f"TETHERSIM_CACHE_MAX_MB = {text!r}: expected a size in MiB, at least 0 "
                         f"(such as {DEFAULT_CACHE_LIMIT_MB}, the size when it is unset)")
    return int(value * 2**20)


def _make_folders(folder: Path) -> None:
    """Create ``folder`` and its missing parents, each ``0700`` (umask aside)."""
    try:
        os.mkdir(folder, 0o700)
    except FileExistsError:
        return
    except FileNotFoundError:
        _make_folders(folder.parent)
        try:
            os.mkdir(folder, 0o700)
        except FileExistsError:
            return
    os.chmod(folder, 0o700)  # mkdir's mode is narrowed by the umask, never widened: set it exactly


def _check_owned(path: Path, status: os.stat_result, what: str) -> None:
    """Refuse a file or folder that another user owns or, besides its owner, can write."""
    if not hasattr(os, "geteuid"):  # no POSIX owners and modes (Windows): nothing to check
        return
    uid = os.geteuid()
    if status.st_uid != uid:
        raise CacheError(f"{what} {path} ({_origin()}) belongs to uid {status.st_uid}, not to you (uid {uid}), "
                         f"so its entries could run another user's code: {_advice()}")
    if status.st_mode & 0o022:
        raise CacheError(f"{what} {path} ({_origin()}) is writable by group or others "
                         f"(mode {stat.S_IMODE(status.st_mode):04o}): run `chmod go-w {path}` or {_advice()}")


def _checked_folder(folder: Path, what: str) -> Path | None:
    try:
        try:
            status = os.stat(folder)
        except FileNotFoundError:
            _make_folders(folder)
            status = os.stat(folder)
    except NotADirectoryError:
        raise CacheError(f"{what} {folder} ({_origin()}): a part of the path is a file, not a folder: "
                         f"{_advice()}") from None
    except OSError:  # cannot be created (read-only or foreign home): run without a disk cache
        return None
    if not stat.S_ISDIR(status.st_mode):
        raise CacheError(f"{what} {folder} ({_origin()}) is a file, not a folder: {_advice()}")
    _check_owned(folder, status, what)
    return folder


def checked_cache_directory() -> Path | None:
    """:func:`cache_directory`, created ``0700`` with its missing parents if need be and
    checked, or ``None`` when it cannot be created (a read-only home: no disk cache).

    Raises
    ------
    CacheError
        The path is a file, belongs to another user or is writable by group or others.
    """
    return _checked_folder(cache_directory(), "compile cache folder")


def cache_subfolder(name: str) -> Path | None:
    """Subfolder ``name`` of the checked cache folder (created ``0700``, checked alike), for
    another library's cache (pint's parsed definitions); ``None`` as for
    :func:`checked_cache_directory`. Raises :class:`CacheError` likewise."""
    folder = checked_cache_directory()
    return None if folder is None else _checked_folder(folder / name, "cache folder")


#: The fields of ``/proc/cpuinfo`` that tell the CPU's model and instruction-set extensions
#: (x86: vendor to flags; ARM: implementer to features; POWER, RISC-V, s390 their own).
CPU_FIELDS = ("vendor_id", "cpu family", "model", "model name", "stepping", "flags", "Features", "features",
              "CPU implementer", "CPU architecture", "CPU variant", "CPU part", "CPU revision", "cpu", "isa",
              "uarch", "mmu")


def cpu_description(cpuinfo: str) -> str:
    """The lines of :data:`CPU_FIELDS` in the first processor's block of a ``/proc/cpuinfo``
    text, normalised (``""`` when it has none); clock speeds and counters are left out."""
    lines = []
    for line in cpuinfo.splitlines():
        if not line.strip():
            break  # the end of the first processor's block
        name, _, value = line.partition(":")
        if name.strip() in CPU_FIELDS:
            lines.append(f"{name.strip()}: {value.strip()}")
    return "\n".join(lines)


@functools.cache
def host_identity() -> str:
    """Hash of the host CPU as the compiled code depends on it (computed once per process).

    heyoka compiles for the host CPU (LLVM's host CPU name and features, e.g.
    ``skylake-avx512`` with ``+avx512f``), which LLVM reads from CPUID; on Linux the kernel
    shows the same in ``/proc/cpuinfo`` (:func:`cpu_description` of its first processor,
    hashed with the machine type). Elsewhere ``platform.machine()`` and
    ``platform.processor()`` are hashed, which tell the architecture but not always its
    extensions.
    """
    text = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as cpuinfo:
            for line in cpuinfo:  # the first block only: the file has one per processor
                if not line.strip():
                    break
                text += line
    except OSError:
        pass
    description = cpu_description(text) or platform.processor()
    return hashlib.sha256(f"{platform.machine()}\n{description}".encode()).hexdigest()[:16]


def _new_key(folder: Path, replace: bool) -> bytes:
    """Write a new secret to the folder's key file (``0600``): atomically, and unless another
    process has just written one (then that one is used), or replacing a damaged one."""
    path = folder / _KEY_NAME
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=f"{_KEY_NAME}.", suffix=".tmp")
    key = secrets.token_bytes(_KEY_SIZE)
    try:
        with os.fdopen(handle, "wb") as file:
            file.write(key)
        if replace:
            os.replace(temporary, path)
            return key
        try:
            os.link(temporary, path)  # fails if another process has made the key meanwhile
        except FileExistsError:
            return _read_key(folder, create=False)
        except OSError:  # a file system without hard links: the last of two racing writers wins
            os.replace(temporary, path)
        return key
    finally:
        Path(temporary).unlink(missing_ok=True)


def _read_key(folder: Path, create: bool = True) -> bytes:
    """The folder's secret, created on first use. Raises :class:`CacheError` when the key
    file belongs to another user or others could read or write it."""
    path = folder / _KEY_NAME
    try:
        handle = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except FileNotFoundError:
        if not create:
            raise
        return _new_key(folder, replace=False)
    with os.fdopen(handle, "rb") as file:
        status = os.fstat(file.fileno())
        if not stat.S_ISREG(status.st_mode):
            raise CacheError(f"compile cache key {path} ({_origin()}) is not a file: remove it")
        _check_owned(path, status, "compile cache key")
        if hasattr(os, "geteuid") and status.st_mode & 0o077:
            raise CacheError(f"compile cache key {path} ({_origin()}) is readable by group or others "
                             f"(mode {stat.S_IMODE(status.st_mode):04o}): remove it (the entries are "
                             "compiled again) and check who else uses the folder")
        key = file.read(_KEY_SIZE + 1)
    if len(key) != _KEY_SIZE:
        logger.warning("warning: compile cache key %s is damaged (%d bytes, expected %d); a new key is made "
                       "and the entries are compiled again", path, len(key), _KEY_SIZE)
        return _new_key(folder, replace=True)
    return key


def _mac(key: bytes, name: str, payload: bytes | memoryview) -> bytes:
    """Keyed BLAKE2b-256 of an entry's name and pickle (the name binds the pickle to its key)."""
    digest = hashlib.blake2b(key=key, digest_size=_MAC_SIZE, person=b"tethersim-cache")
    digest.update(name.encode())
    digest.update(b"\0")
    digest.update(payload)
    return digest.digest()


def prune_cache(folder: Path, keep: Path, limit: int, current: str, now: float | None = None) -> None:
    """Delete the folder's stale entries and leftovers.

    The temporary files older than :data:`STALE_TEMPORARY_AGE` (a killed writer's), the
    entries whose name does not start with ``current`` (compiled from other sources, another
    tethersim or heyoka), then the least recently used entries (oldest modification time; a
    disk hit renews it) until the entries take at most ``limit`` bytes, never ``keep`` (the
    entry just written).
    """
    now = time.time() if now is None else now
    for temporary in folder.glob("*.tmp"):
        try:
            if now - temporary.stat().st_mtime > STALE_TEMPORARY_AGE:
                temporary.unlink(missing_ok=True)
        except OSError:
            continue
    entries = []
    for entry in folder.glob("heyoka-*.pickle"):
        if not entry.name.startswith(current):
            entry.unlink(missing_ok=True)
            continue
        try:
            status = entry.stat()
        except OSError:
            continue
        entries.append((status.st_mtime, status.st_size, entry))
    total = sum(size for _, size, _ in entries)
    for _, size, entry in sorted(entries):
        if total <= limit:
            break
        if entry != keep:
            entry.unlink(missing_ok=True)
            total -= size


@dataclass(frozen=True)
class DiskCache:
    """The checked cache folder, its secret and its size limit (one per lookup: cheap)."""

    folder: Path
    key: bytes
    limit: int

    @classmethod
    def open(cls) -> DiskCache | None:
        """The cache as the environment configures it, or ``None`` when its folder cannot be
        created or written (no disk cache: compiled integrators are then kept in memory only).

        Raises
        ------
        CacheError
            A bad ``$TETHERSIM_CACHE_MAX_MB``, or a folder or key file that is not a folder or
            file of the user's own (:func:`checked_cache_directory`).
        """
        limit = cache_limit()
        folder = checked_cache_directory()
        if folder is None:
            return None
        try:
            key = _read_key(folder)
        except OSError:  # a read-only folder: no key can be made, so nothing is trusted
            return None
        return cls(folder, key, limit)

    def load(self, name: str) -> Any | None:
        """The object of entry ``name``, or ``None`` when there is none or it fails its check
        (then it is deleted and a warning names it); a hit renews the entry's time."""
        path = self.folder / name
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return None
        except OSError as exc:
            self._discard(path, f"cannot be read ({exc.strerror})")
            return None
        view = memoryview(data)
        start = len(_MAGIC) + _MAC_SIZE
        if view[: len(_MAGIC)] != _MAGIC or len(data) < start:
            self._discard(path, "is not a tethersim cache entry")
            return None
        if not hmac.compare_digest(view[len(_MAGIC): start], _mac(self.key, name, view[start:])):
            self._discard(path, "fails its check (damaged, or not written with this folder's key)")
            return None
        try:
            value = pickle.loads(view[start:])
        except Exception as exc:  # noqa: BLE001 - signed but not loadable (another heyoka build)
            self._discard(path, f"cannot be loaded ({type(exc).__name__})")
            return None
        try:
            os.utime(path)  # recently used: the last to be pruned
        except OSError:
            pass
        return value

    def store(self, name: str, value: Any, current: str) -> None:
        """Write entry ``name`` (atomically: a temporary file, then a rename), then prune the
        folder (:func:`prune_cache`, with ``current`` the prefix of the entries to keep).
        Errors of the disk are ignored: caching is an optimisation."""
        path = self.folder / name
        payload = pickle.dumps(value)
        try:
            handle, temporary = tempfile.mkstemp(dir=self.folder, prefix=f"{name}.", suffix=".tmp")
            try:
                with os.fdopen(handle, "wb") as file:
                    file.writelines((_MAGIC, _mac(self.key, name, payload), payload))
                os.replace(temporary, path)
            finally:
                Path(temporary).unlink(missing_ok=True)
            prune_cache(self.folder, path, self.limit, current)
        except OSError:
            pass

    @staticmethod
    def _discard(path: Path, reason: str) -> None:
        logger.warning("warning: compile cache entry %s %s; it is compiled again", path, reason)
        try:
            path.unlink(missing_ok=True)
        except OSError:
            pass  # the new entry replaces it, or the folder is read-only
