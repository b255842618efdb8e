"""A return study's Dataset built by the study's own store code, with metrics made up from a known model.

No case runs: the inputs are the study's own draws (two dispersions of the YES2 return), and
each case's metrics are a linear function of its inputs plus normal noise, its landing the point
at its offsets from a nominal landing. So the statistics of the figures have known answers.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import xarray as xr

from tethersim.io.study import Study
from tethersim.io.study_store import frame_attributes, landing_point
from tethersim.mission.earth import EARTH
from tethersim.study.cases import CaseResult, Nominal
from tethersim.study.metrics import LandingFrame
from tethersim.study.store import results_dataset

YES2_RETURN = Path(__file__).resolve().parents[2] / "examples" / "yes2_return.toml"

METRICS = ("landing_latitude_deg", "landing_longitude_deg", "downrange_from_nominal_m", "crossrange_from_nominal_m",
           "peak_deceleration_g0")

#: The nominal release point and landing [rad] (near the YES2 return's).
RELEASE = (math.radians(20.0), math.radians(-60.0))
LANDING = (math.radians(50.5), math.radians(67.3))

#: Downrange per unit of the standardised ballistic coefficient and of the ejection speed [m],
#: and the noise of each offset [m].
DOWN_PER_BETA, DOWN_PER_SPEED, DOWN_NOISE = 20e3, 4e3, 2e3
CROSS_PER_SPEED, CROSS_NOISE = 3e3, 1e3

BETA_MEAN, BETA_STD = 51.9, 3.0  # kg/m^2
SPEED_MEAN, SPEED_STD = 3.0, 0.1  # m/s


def study(samples: int) -> Study:
    """The YES2 return with its capsule's ballistic coefficient and its ejection speed dispersed."""
    return Study.from_text(f'''scenario = "{YES2_RETURN}"
[study]
name = "synthetic_return"
seed = 11
samples = {samples}
metrics = {list(METRICS)!r}
[[dispersion]]
path = "capsule.ballistic_coefficient"
distribution = "normal"
mean = {BETA_MEAN}
std = {BETA_STD}
[[dispersion]]
path = "initial.length_rate"
distribution = "normal"
mean = {SPEED_MEAN}
std = {SPEED_STD}
''', source=str(YES2_RETURN.parent / "synthetic.toml"))


def frame() -> LandingFrame:
    return LandingFrame.from_points(RELEASE, LANDING, EARTH.mean_radius)


def dataset(samples: int = 400, failed: dict[int, str] | None = None) -> xr.Dataset:
    """The Dataset of ``samples`` cases; ``failed`` maps a case to its status (``invalid``,
    ``error``, ``skip_out``: a release whose capsule skipped out)."""
    failed = failed or {}
    loaded = study(samples)
    nominal = Nominal(True, frame(), np.zeros(0), {}, {})
    attrs = frame_attributes(nominal.frame.up, nominal.frame.downrange, nominal.frame.radius)
    rng = np.random.default_rng(5)
    results = []
    for case in range(loaded.n_cases):
        values = loaded.case_values(case)
        beta = (values["capsule.ballistic_coefficient"] - BETA_MEAN) / BETA_STD
        speed = (values["initial.length_rate"] - SPEED_MEAN) / SPEED_STD
        down = DOWN_PER_BETA * beta + DOWN_PER_SPEED * speed + DOWN_NOISE * rng.standard_normal()
        cross = CROSS_PER_SPEED * speed + CROSS_NOISE * rng.standard_normal()
        latitude, longitude = landing_point(attrs, np.array(down), np.array(cross))
        metrics = dict(zip(METRICS, (float(latitude), float(longitude), down, cross, 7.0 + 0.5 * beta)))
        status = failed.get(case)
        if status in ("invalid", "error"):
            results.append(CaseResult(case, status, f"made up: {status}", "", "",
                                      dict.fromkeys(METRICS, math.nan)))
        elif status == "skip_out":
            results.append(CaseResult(case, "released", "released", "skip_out", "made up: skipped out",
                                      {**metrics, **dict.fromkeys(METRICS[:4], math.nan)}))
        else:
            results.append(CaseResult(case, "released", "released", "landed", "landed", metrics))
    return results_dataset(loaded, nominal, results)
