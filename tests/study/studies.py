"""Small studies of the demo shared by the study tests (tens of cases at most: the machine is shared)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "examples" / "demo.toml"
YES2_RETURN = ROOT / "examples" / "yes2_return.toml"


def gains(cases_b: int = 2, samples: int = 2, batch: bool | None = None) -> str:
    """A grid over the rate gain b times draws of the ejection speed (``cases_b * samples`` cases);
    ``batch`` is written as the study's option when given."""
    values = ", ".join(repr(2.0 + 0.5 * i) for i in range(cases_b))
    option = "" if batch is None else f"batch = {str(batch).lower()}\n"
    return f"""scenario = "{DEMO}"
[study]
name = "gains"
seed = 7
samples = {samples}
{option}histories = ["l", "phi"]
history_step = "10 min"
[[grid]]
path = "tension.b"
values = [{values}]
[[dispersion]]
path = "initial.length_rate"
distribution = "normal"
mean = "3 m/s"
std = "0.1 m/s"
"""


def write(folder: Path, text: str, name: str = "study.toml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def differences(a: xr.Dataset, b: xr.Dataset) -> list[str]:
    """The variables and attributes in which two study Datasets differ (bit for bit), by name."""
    out = [f"variables {sorted(set(a.variables) ^ set(b.variables))}"] if set(a.variables) != set(b.variables) else []
    for name in sorted(set(a.variables) & set(b.variables)):
        x, y = a[name], b[name]
        if x.dims != y.dims or x.dtype != y.dtype:
            out.append(f"{name}: {x.dims} {x.dtype} against {y.dims} {y.dtype}")
        elif x.dtype.kind == "f":
            if not np.array_equal(x.values.view(np.uint64), y.values.view(np.uint64)):
                out.append(f"{name}: values differ")
        elif not np.array_equal(x.values, y.values):
            out.append(f"{name}: values differ")
        elif x.attrs != y.attrs:
            out.append(f"{name}: attributes differ")
    if a.attrs != b.attrs:
        out.append("attributes of the Dataset differ")
    return out
