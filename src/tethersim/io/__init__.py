"""Input and output at the boundary: units, scenario files, result Datasets and their files.

- :mod:`tethersim.io.units`: quantities with units (``"30 km"``) to SI floats, the only place
  where units are parsed;
- :mod:`tethersim.io.scenario`: scenario files (TOML), validated, to a Problem;
- :mod:`tethersim.io.dataset`: a Trajectory to a self-describing xarray Dataset;
- :mod:`tethersim.io.mission_dataset`: a return's capsule flight added to that Dataset;
- :mod:`tethersim.io.files`: netCDF and CSV files, written atomically, read back; outputs
  checked before a run;
- :mod:`tethersim.io.interrupts`: Ctrl-C and SIGTERM remembered, so that none is lost;
- :mod:`tethersim.io.study`: study files (grids and dispersions of a scenario's fields);
- :mod:`tethersim.io.study_store`: the layout of a study's Dataset, for the code that reads one.
"""
