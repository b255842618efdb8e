"""Result files: netCDF-4 and CSV, written atomically, and read back.

:func:`write_netcdf` (netCDF-4 through h5netcdf) and :func:`write_csv` write to a temporary
file in the destination folder and rename it into place, so that a failure never leaves a
half-written file nor replaces a good one. :func:`read_result` reads a file back.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import xarray as xr

from tethersim.io.dataset import STATE_METADATA

__all__ = ["REQUIRED_VARIABLES", "ResultFileError", "atomic_output", "read_result", "write_csv", "write_netcdf"]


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

