"""Signal analysis of result time series: spectra, spectral peaks and RMS values.

Meant for quantities such as the sensed micro-accelerations
(:mod:`tethersim.model.microacceleration`), but works on any series sampled in time.

Sampling. The spectral estimates need uniform sampling. The samples of a run are the output
grid *plus the instants of events* (a law switch, a located slack instant), so a result is
uniform only once those extra instants are dealt with; :func:`spectrum` does that according
to ``uneven``:

``"error"`` (default)
    Raise ``ValueError`` if the steps are not uniform.
``"drop"``
    Keep only the samples on the regular grid ``t0 + k dt`` (``dt`` the median step), and the
    first of samples at the same instant; this drops the event instants of a result. Raise if
    the remaining samples still leave a gap.
``"resample"``
    Interpolate linearly onto ``t0 + k dt`` up to the last sample (``dt`` the median step, or
    ``step`` if given). Repeated instants keep their first sample. Linear interpolation
    low-pass filters near the Nyquist frequency; keep ``dt`` small against the periods of
    interest.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import xarray as xr

from tethersim.io.dataset import FREQUENCY_METADATA

__all__ = ["FLATTOP_COEFFICIENTS", "add_micro_acceleration_spectra", "flattop_window",
           "micro_acceleration_spectra", "peak", "rms", "spectrum", "uniform_samples"]

#: Relative tolerance on the sampling step, against the step [1] (round-off of accumulated times).
STEP_RTOL = 1e-6  # [1]


def uniform_samples(time: np.ndarray, values: np.ndarray, *,
                    uneven: Literal["error", "drop", "resample"] = "error",
                    step: float | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Uniformly sampled copy of a series, following the ``uneven`` policy of the module.

    Parameters
    ----------
    time : ndarray, shape (n,)
        Sample times, non-decreasing [s].
    values : ndarray, shape (n,)
        Samples [any unit].
    uneven : {"error", "drop", "resample"}
        What to do with non-uniform sampling (see the module docstring).
    step : float, optional
        Sampling step of the resampled grid [s]; only with ``uneven="resample"``.
        Default: the median step.

    Returns
    -------
    time : ndarray
        Uniform sample times [s].
    values : ndarray
        Samples at those times [unit of ``values``].
    step : float
        Sampling step [s].
    """
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    if time.ndim != 1 or values.shape != time.shape:
        raise ValueError(f"time {time.shape} and values {values.shape} must be 1-D of the same length")
    if time.size < 2:
        raise ValueError("need at least 2 samples")
    if not np.all(np.isfinite(time)) or np.any(np.diff(time) < 0):
        raise ValueError("time must be finite and non-decreasing")
    if step is not None and uneven != "resample":
        raise ValueError("step is only used with uneven='resample'")

    # Repeated instants (an event on a grid point): keep the first sample.
    keep = np.concatenate(([True], np.diff(time) > 0))
    diffs = np.diff(time[keep])
    dt = float(np.median(diffs)) if step is None else float(step)
    if not dt > 0:
        raise ValueError(f"step = {dt!r} s: must be positive")
    tol = STEP_RTOL * dt

    if uneven == "error":
        if np.any(~keep) or np.any(np.abs(np.diff(time) - dt) > tol):
            raise ValueError("the samples are not uniform (events add instants to a result); "
                             "pass uneven='drop' or uneven='resample'")
        return time, values, dt
    if uneven == "drop":
        t, v = time[keep], values[keep]
        k = (t - t[0]) / dt
        on_grid = np.abs(k - np.round(k)) * dt <= tol
        t, v = t[on_grid], v[on_grid]
        if np.any(np.abs(np.diff(t) - dt) > tol):
            raise ValueError("dropping the off-grid instants leaves a gap in the samples; "
                             "use uneven='resample'")
        return t, v, dt
    if uneven == "resample":
        t, v = time[keep], values[keep]
        n = int(np.floor((t[-1] - t[0]) / dt * (1 + STEP_RTOL))) + 1
        grid = t[0] + dt * np.arange(n)
        return grid, np.interp(grid, t, v), dt
    raise ValueError(f"uneven = {uneven!r}: expected 'error', 'drop' or 'resample'")


def spectrum(time: np.ndarray, values: np.ndarray, *,
             kind: Literal["amplitude", "psd"] = "amplitude",
             method: Literal["periodogram", "welch"] = "periodogram",
             window: str | None = None, segment_length: int | None = None,
             uneven: Literal["error", "drop", "resample"] = "error",
             step: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One-sided spectrum of a uniformly sampled series (scipy.signal periodogram or Welch).

    The mean is removed before the transform (``detrend="constant"``).

    Parameters
    ----------
    time : ndarray, shape (n,)
        Sample times [s].
    values : ndarray, shape (n,)
        Samples [U, any unit].
    kind : {"amplitude", "psd"}
        ``"amplitude"``: the amplitude of the sinusoid at each frequency,
        ``sqrt(2 S)`` with ``S`` scipy's ``scaling="spectrum"`` (a sine ``A sin(2 pi f t)``
        gives a peak ``A`` at ``f``) [U]. ``"psd"``: the one-sided power spectral density
        (``scaling="density"``) [U^2/Hz].
    method : {"periodogram", "welch"}
        One windowed transform of the whole series (finest resolution ``1 / T``), or Welch's
        average of half-overlapping segments (less variance, resolution ``1 / T_segment``).
    window : str, optional
        A scipy.signal window name. Default ``"flattop"`` for ``kind="amplitude"`` (amplitude
        within 0.1 % between bins; with ``"hann"`` a sine between two bins reads up to 15 %
        low) and ``"hann"`` for ``kind="psd"``.
    segment_length : int, optional
        Samples per Welch segment; default ``min(n, 256)`` (scipy's). Only with ``"welch"``.
    uneven : {"error", "drop", "resample"}
        Non-uniform sampling policy (module docstring).
    step : float, optional
        Resampling step [s], only with ``uneven="resample"``.

    Returns
    -------
    frequency : ndarray
        Frequencies from 0 to the Nyquist frequency ``1 / (2 dt)`` [Hz].
    spectrum : ndarray
        Amplitude [U] or power spectral density [U^2/Hz] at each frequency.
    """
    _, samples, dt = uniform_samples(time, values, uneven=uneven, step=step)
    if window is None:
        window = "flattop" if kind == "amplitude" else "hann"
    if kind == "amplitude":
        scaling = "spectrum"
    elif kind == "psd":
        scaling = "density"
    else:
        raise ValueError(f"kind = {kind!r}: expected 'amplitude' or 'psd'")
    fs = 1.0 / dt
    if method == "periodogram":
        if segment_length is not None:
            raise ValueError("segment_length is only used with method='welch'")
        if window == "flattop" and scaling == "spectrum":
            # The default: numpy's FFT gives scipy.signal's estimate to round-off without the
            # 0.3-0.9 s that importing scipy.signal costs (checked in the tests).
            frequency, estimate = _flattop_periodogram(samples, fs)
        else:
            from scipy import signal  # imported here: scipy.signal takes 0.3-0.9 s to import

            frequency, estimate = signal.periodogram(samples, fs=fs, window=window, scaling=scaling)
    elif method == "welch":
        nperseg = min(samples.size, 256) if segment_length is None else int(segment_length)
        from scipy import signal

        frequency, estimate = signal.welch(samples, fs=fs, window=window, nperseg=nperseg, scaling=scaling)
    else:
        raise ValueError(f"method = {method!r}: expected 'periodogram' or 'welch'")
    if kind == "amplitude":
        estimate = np.sqrt(2.0 * estimate)
    return frequency, estimate


#: Coefficients of the flat-top window, the five-term cosine sum of
#: ``scipy.signal.windows.flattop``: ``w = sum_k a_k cos(k x)``, ``x`` from ``-pi`` to ``pi`` [1].
FLATTOP_COEFFICIENTS = (0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368)


def flattop_window(n: int) -> np.ndarray:
    """The periodic (DFT-even) flat-top window of ``n`` points [1], as scipy.signal's ``get_window("flattop", n)``."""
    x = np.linspace(-np.pi, np.pi, n + 1)[:n]
    return sum((a * np.cos(k * x) for k, a in enumerate(FLATTOP_COEFFICIENTS)), np.zeros(n))


def _flattop_periodogram(samples: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectrum (``scaling="spectrum"``) of the mean-removed samples, flat-top window.

    ``S_k = c_k |sum_n w_n (x_n - mean x) exp(-2 pi i k n / N)|^2 / (sum_n w_n)^2`` with
    ``c_k = 2`` except at zero frequency and, for even ``N``, at the Nyquist frequency.
    """
    n = samples.size
    window = flattop_window(n)
    transform = np.fft.rfft((samples - samples.mean()) * window)
    estimate = (transform.real**2 + transform.imag**2) / window.sum() ** 2
    if n % 2:
        estimate[1:] *= 2.0
    else:
        estimate[1:-1] *= 2.0
    return np.fft.rfftfreq(n, 1.0 / fs), estimate


def peak(frequency: np.ndarray, spectrum: np.ndarray,
         band: tuple[float, float] | None = None) -> tuple[float, float]:
    """The largest value of a spectrum and its frequency, optionally within a band.

    Parameters
    ----------
    frequency : ndarray, shape (m,)
        Frequencies [Hz].
    spectrum : ndarray, shape (m,)
        Spectrum values [U or U^2/Hz].
    band : (float, float), optional
        Closed interval ``(low, high)`` of frequencies to search [Hz]. Default: all, except
        the zero frequency.

    Returns
    -------
    frequency : float
        Frequency of the largest value, on the frequency grid (resolution ``1 / T``) [Hz].
    value : float
        The largest value [unit of ``spectrum``].
    """
    frequency = np.asarray(frequency, dtype=float)
    spectrum = np.asarray(spectrum, dtype=float)
    if frequency.shape != spectrum.shape or frequency.ndim != 1:
        raise ValueError("frequency and spectrum must be 1-D of the same length")
    mask = frequency > 0 if band is None else (frequency >= band[0]) & (frequency <= band[1])
    if not np.any(mask):
        raise ValueError(f"no frequency in the band {band!r} Hz")
    index = np.flatnonzero(mask)[np.argmax(spectrum[mask])]
    return float(frequency[index]), float(spectrum[index])


def rms(values: np.ndarray, time: np.ndarray | None = None, *, remove_mean: bool = False) -> float:
    """Root mean square of a series.

    Parameters
    ----------
    values : ndarray, shape (n,)
        Samples [U].
    time : ndarray, shape (n,), optional
        Sample times [s]. Without it the samples are taken as uniform and equally weighted
        (``sqrt(mean(v^2))``); with it the time average ``sqrt(integral v^2 dt / T)`` is taken
        by the trapezoidal rule, which weights non-uniform samples (event instants) correctly.
    remove_mean : bool
        Subtract the (time-)mean first, giving the standard deviation about it.

    Returns
    -------
    float
        RMS value [U].
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size == 0:
        raise ValueError("values must be a non-empty 1-D array")
    if time is None:
        v = values - values.mean() if remove_mean else values
        return float(np.sqrt(np.mean(v**2)))
    time = np.asarray(time, dtype=float)
    if time.shape != values.shape:
        raise ValueError(f"time {time.shape} and values {values.shape} must have the same length")
    duration = time[-1] - time[0]
    if not duration > 0 or np.any(np.diff(time) < 0):
        raise ValueError("time must be non-decreasing and span a positive duration")
    v = values - np.trapezoid(values, time) / duration if remove_mean else values
    return float(np.sqrt(np.trapezoid(v**2, time) / duration))


def micro_acceleration_spectra(time: np.ndarray, series: dict[str, tuple[np.ndarray, str]],
                               step: float) -> tuple[np.ndarray, dict[str, tuple[np.ndarray, str, str]]] | None:
    """The amplitude spectra :func:`add_micro_acceleration_spectra` adds, as arrays.

    Parameters
    ----------
    time : ndarray, shape (n,)
        Sample times [s].
    series : dict of str to (ndarray, str)
        ``{name: (values [m s-2], long name)}`` of the series (``x_sensor_body``, ``y_sensor_body``).
    step : float
        Step [s] the samples are linearly resampled on.

    Returns
    -------
    (ndarray, dict) or None
        The frequencies [Hz] and ``{f"{name}_spectrum": (amplitude [m s-2], "m s-2", long
        name)}``; None for fewer than 16 samples.
    """
    if time.size < 16:
        return None
    frequency = np.zeros(0)
    spectra: dict[str, tuple[np.ndarray, str, str]] = {}
    for name, (values, long_name) in series.items():
        frequency, amplitude = spectrum(time, values, uneven="resample", step=step)
        spectra[f"{name}_spectrum"] = (amplitude, "m s-2", f"amplitude spectrum of {long_name}")
    return frequency, spectra


def add_micro_acceleration_spectra(ds: xr.Dataset) -> None:
    """Add the amplitude spectra of the sensed acceleration's body-axis components to a result.

    ``x_sensor_body_spectrum`` and ``y_sensor_body_spectrum`` [m s-2] on the dimension
    ``frequency`` [Hz]: the amplitude of the sinusoid at each frequency (:func:`spectrum`,
    flat-top window, mean removed), of the samples linearly resampled on the output step (the
    instants of events make the samples uneven). Nothing is added to a result of fewer than
    16 samples. The run summary (:func:`tethersim.report.summaries.summary`) reads the
    spectral peak from them.
    """
    time = np.asarray(ds["time"].values, dtype=float)
    if time.size < 16 or "x_sensor_body" not in ds:
        return
    step = float(ds.attrs.get("output_step_s", np.median(np.diff(time))))
    result = micro_acceleration_spectra(
        time, {name: (np.asarray(ds.variables[name].values, dtype=float), ds.variables[name].attrs.get("long_name", name))
               for name in ("x_sensor_body", "y_sensor_body")}, step)
    assert result is not None
    frequency, spectra = result
    # One update (each assignment to a Dataset merges and aligns all its variables).
    ds.update(xr.Dataset({name: xr.Variable(("frequency",), values, {"units": units, "long_name": long_name})
                          for name, (values, units, long_name) in spectra.items()},
                         coords={"frequency": xr.Variable(("frequency",), frequency,
                                                          {"units": FREQUENCY_METADATA[0],
                                                           "long_name": FREQUENCY_METADATA[1]})}))
