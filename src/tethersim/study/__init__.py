"""Many runs of one scenario: grids and Monte Carlo dispersions (study files), on Dask.

- :mod:`tethersim.study.run`: :func:`sweep` (every case, serially or on Dask distributed,
  written to zarr chunk by chunk, resumable) and :func:`run_one` (one case alone);
- :mod:`tethersim.study.cases`: one case, from its scenario to its status and metrics;
- :mod:`tethersim.study.metrics`: the metrics kept, their units, the landing's offsets;
- :mod:`tethersim.study.store`: the Dataset with its ``case`` dimension and its zarr store
  (its layout, for readers: :mod:`tethersim.io.study_store`);
- :mod:`tethersim.study.progress`: the progress bar of ``tethersim sweep``.

The study file itself is read by :mod:`tethersim.io.study`. Dask and zarr are imported here
only (``import tethersim`` does not import them).
"""

from __future__ import annotations

from tethersim.study.run import DEFAULT_CHUNK, load_study, run_one, sweep

__all__ = ["DEFAULT_CHUNK", "load_study", "run_one", "sweep"]
