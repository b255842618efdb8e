"""Spectra, peaks and RMS values of time series (tethersim.report.spectra)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tethersim.report.spectra import peak, rms, spectrum, uniform_samples

STEP = 0.5  # s
N = 2000  # samples
TIME = STEP * np.arange(N)  # s
RESOLUTION = 1.0 / (N * STEP)  # Hz, the periodogram's bin spacing


def sine(amplitude: float, frequency: float, time: np.ndarray = TIME) -> np.ndarray:
    return amplitude * np.sin(2 * math.pi * frequency * time + 0.3)


@pytest.mark.parametrize(("amplitude", "frequency"), [
    (1e-6, 37 * RESOLUTION),     # m/s^2, Hz: on a bin
    (2.0, 120.4 * RESOLUTION),   # between two bins
    (3e-3, 0.3),                 # close to the Nyquist frequency 1 Hz
])
def test_spectrum_peak_lies_at_the_sine_frequency(amplitude: float, frequency: float) -> None:
    f, a = spectrum(TIME, sine(amplitude, frequency))
    # The peak bin is the nearest bin: within half a bin of the frequency.
    assert abs(peak(f, a)[0] - frequency) <= RESOLUTION / 2


@pytest.mark.parametrize(("amplitude", "frequency"), [
    (1e-6, 37 * RESOLUTION),
    (2.0, 120.4 * RESOLUTION),
    (3e-3, 0.3),
])
def test_amplitude_spectrum_peak_is_the_sine_amplitude(amplitude: float, frequency: float) -> None:
    f, a = spectrum(TIME, sine(amplitude, frequency))
    # Flat-top window: scalloping loss below 0.02 dB (0.25 %) anywhere between bins.
    assert_allclose(peak(f, a)[1], amplitude, rtol=2.5e-3)


def test_hann_periodogram_on_a_bin_gives_the_exact_amplitude() -> None:
    frequency = 37 * RESOLUTION  # Hz
    f, a = spectrum(TIME, sine(2.0, frequency), window="hann")
    assert_allclose(peak(f, a)[1], 2.0, rtol=1e-10)


def test_spectrum_frequencies_reach_the_nyquist_frequency() -> None:
    f, _ = spectrum(TIME, sine(1.0, 0.1))
    assert_allclose(f[-1], 1 / (2 * STEP), rtol=1e-15)


def test_psd_integrates_to_the_variance() -> None:
    # Parseval: the one-sided PSD integrates to the mean square of the (zero-mean) signal;
    # with a Hann window and the sine on a bin the window's power leaks into 3 bins only.
    values = sine(2.0, 37 * RESOLUTION)
    f, psd = spectrum(TIME, values, kind="psd")
    assert_allclose(np.sum(psd) * (f[1] - f[0]), np.var(values), rtol=1e-3)


def test_welch_finds_the_same_peak_frequency() -> None:
    frequency = 0.125  # Hz, on a bin of 256-sample segments (1/128 s^-1 spacing)
    f, a = spectrum(TIME, sine(1.0, frequency), method="welch")
    assert peak(f, a)[0] == pytest.approx(frequency, abs=1e-12)


def test_welch_amplitude_is_the_sine_amplitude() -> None:
    f, a = spectrum(TIME, sine(1.0, 0.125), method="welch")
    assert_allclose(peak(f, a)[1], 1.0, rtol=2.5e-3)


def test_peak_searches_only_the_band() -> None:
    values = sine(2.0, 37 * RESOLUTION) + sine(0.5, 400 * RESOLUTION)
    f, a = spectrum(TIME, values)
    assert abs(peak(f, a, band=(300 * RESOLUTION, 500 * RESOLUTION))[0] - 400 * RESOLUTION) <= RESOLUTION / 2


# --- non-uniform sampling -------------------------------------------------------------------

def with_events(time: np.ndarray, values_of: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """A result's samples: the grid plus an event between two grid points and one repeated on a grid point."""
    extra = np.array([time[500] + 0.37 * STEP, time[1200]])  # s
    t = np.sort(np.concatenate([time, extra]), kind="stable")
    return t, values_of(t)


def test_uneven_samples_are_rejected_by_default() -> None:
    t, v = with_events(TIME, lambda s: sine(1.0, 0.1, s))
    with pytest.raises(ValueError, match="not uniform"):
        spectrum(t, v)


def test_drop_recovers_the_output_grid() -> None:
    t, v = with_events(TIME, lambda s: sine(1.0, 0.1, s))
    kept, _, _ = uniform_samples(t, v, uneven="drop")
    assert_allclose(kept, TIME, rtol=0.0, atol=0.0)


def test_drop_gives_the_spectrum_of_the_grid_samples() -> None:
    t, v = with_events(TIME, lambda s: sine(1.0, 0.1, s))
    _, expected = spectrum(TIME, sine(1.0, 0.1))
    _, got = spectrum(t, v, uneven="drop")
    assert_allclose(got, expected, rtol=1e-12, atol=1e-15)


def test_drop_rejects_a_gap() -> None:
    t = np.delete(TIME, [700, 701, 702])
    with pytest.raises(ValueError, match="gap"):
        uniform_samples(t, sine(1.0, 0.1, t), uneven="drop")


def test_resample_fills_a_gap_on_the_median_step() -> None:
    t = np.delete(TIME, [700, 701, 702])
    grid, _, step = uniform_samples(t, sine(1.0, 0.1, t), uneven="resample")
    assert_allclose(grid, TIME, rtol=0.0, atol=1e-12)


def test_resample_peak_is_the_sine_amplitude() -> None:
    # Linear interpolation of a 0.02 Hz sine at 0.5 s: relative error (2 pi f dt)^2 / 8 ~ 5e-5
    # at the few interpolated points only, far below the flat-top window's 2.5e-3.
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, TIME[-1], N))
    f, a = spectrum(t, sine(1.0, 0.02, t), uneven="resample", step=STEP)
    assert_allclose(peak(f, a)[1], 1.0, rtol=2.5e-3)


def test_resample_uses_the_given_step() -> None:
    _, _, step = uniform_samples(TIME, sine(1.0, 0.1), uneven="resample", step=0.25)
    assert step == 0.25


# --- RMS ------------------------------------------------------------------------------------

@pytest.mark.parametrize("amplitude", [1e-6, 1.0, 3.5])
def test_rms_of_a_sine_is_the_amplitude_over_sqrt_2(amplitude: float) -> None:
    # 20 whole periods of 100 samples each: the discrete mean of sin^2 is exactly 1/2.
    values = sine(amplitude, 1 / (100 * STEP))
    assert_allclose(rms(values), amplitude / math.sqrt(2), rtol=1e-12)


def test_time_weighted_rms_of_uneven_samples_is_the_amplitude_over_sqrt_2() -> None:
    # Trapezoidal rule on samples 0.5 s apart (plus the events) over 20 periods of 50 s:
    # relative error ~ (2 pi f dt)^2 / 12 ~ 3e-4 at worst, far less over whole periods.
    t, v = with_events(TIME[:N // 2 * 2], lambda s: sine(2.0, 1 / (100 * STEP), s))
    t, v = t[t <= 1000 * STEP], v[t <= 1000 * STEP]
    assert_allclose(rms(v, t), 2.0 / math.sqrt(2), rtol=1e-3)


def test_rms_without_the_mean_is_the_standard_deviation() -> None:
    values = 5.0 + sine(1.0, 1 / (100 * STEP))
    assert_allclose(rms(values, remove_mean=True), np.std(values), rtol=1e-12)


def test_rms_of_a_constant_is_its_absolute_value() -> None:
    assert rms(np.full(10, -3.0)) == 3.0


# ---- the default amplitude spectrum without scipy.signal ---------------------------------------

@pytest.mark.parametrize("n", [16, 17, 256, 1643])
def test_the_flattop_window_is_scipys(n) -> None:
    from scipy import signal

    from tethersim.report.spectra import flattop_window

    # The same cosine sum evaluated the same way: equal to a few ulps of the window's peak (1).
    np.testing.assert_allclose(flattop_window(n), signal.get_window("flattop", n), rtol=0, atol=1e-15)


@pytest.mark.parametrize("n", [16, 17, 1000, 1643])
def test_the_default_amplitude_spectrum_is_scipys_periodogram(n) -> None:
    from scipy import signal

    samples = np.random.default_rng(n).normal(size=n)
    time = 10.0 * np.arange(n)  # s
    _, expected = signal.periodogram(samples, fs=0.1, window="flattop", scaling="spectrum")
    _, amplitude = spectrum(time, samples)
    # Both sum the same n products in a different order: round-off of order n eps relative.
    np.testing.assert_allclose(amplitude, np.sqrt(2.0 * expected), rtol=1e-12, atol=1e-12 * amplitude.max())


def test_the_default_amplitude_spectrum_does_not_import_scipy_signal() -> None:
    import subprocess
    import sys

    code = ("import sys, numpy as np\n"
            "from tethersim.report.spectra import spectrum\n"
            "spectrum(np.arange(64.0), np.sin(np.arange(64.0)))\n"
            "print('scipy.signal' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_spectra_of_simulate_are_those_added_to_its_result_afterwards() -> None:
    from pathlib import Path

    from tethersim.report.spectra import add_micro_acceleration_spectra
    from tethersim.simulation import simulate

    scenario = Path(__file__).resolve().parents[2] / "examples" / "demo.toml"
    with_spectra = simulate(scenario, spectra=True)
    added = simulate(scenario)
    add_micro_acceleration_spectra(added)
    names = ("frequency", "x_sensor_body_spectrum", "y_sensor_body_spectrum")
    assert all(with_spectra[name].identical(added[name]) for name in names)
