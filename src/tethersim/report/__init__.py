"""What a person reads from a result: summaries and spectra.

- :mod:`tethersim.report.summaries`: the run summary and the mission summary;
- :mod:`tethersim.report.spectra`: spectra, spectral peaks and RMS values of time series.
"""
