"""Spectra of sampled signals: Welch PSD, interpolated FFT peaks and a zero-phase band-pass filter.

Peaks are located on a Hann-windowed, zero-padded FFT and refined by parabolic interpolation of the
log-magnitude (frequency accurate to a small fraction of ``1/T``). References: F. J. Harris, "On the use
of windows for harmonic analysis with the discrete Fourier transform", Proc. IEEE 66(1), 1978 (windows,
leakage); J. O. Smith, "Spectral Audio Signal Processing", 2011, ch. "Quadratic interpolation of spectral
peaks"; P. D. Welch, IEEE Trans. Audio Electroacoust. 15(2), 1967 (PSD).
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np
import scipy.fft
import scipy.signal

from harness.errors import KanewtError
from harness.verify.metrics import positive, vector

__all__ = ["welch_psd", "SpectralPeak", "spectral_peaks", "dominant_frequency", "bandpass"]


def welch_psd(x: Any, dt: float, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of the mean-removed signal by Welch's method.

    ``scipy.signal.welch`` with a Hann window, 50 % overlap and ``fs = 1/dt``; the default
    segment length is the largest power of two not above ``N/4`` (at least 16, at most ``N``).
    Returns ``(f, Pxx)`` in Hz and ``[x]^2/Hz``.
    """
    a = vector(x, "x", min_len=4)
    step = positive(dt, "dt")
    if nperseg is None:
        nperseg = min(a.size, max(16, 2 ** int(math.floor(math.log2(max(a.size / 4, 1))))))
    f, p = scipy.signal.welch(a - a.mean(), fs=1.0 / step, window="hann", nperseg=int(nperseg),
                              detrend="constant", scaling="density")
    return f, p


class SpectralPeak(NamedTuple):
    """A spectral peak: ``frequency`` (Hz) and the amplitude of the equivalent sinusoid (units of x)."""

    frequency: float
    amplitude: float


@functools.lru_cache(maxsize=32)
def _window_shape(window: str, n: int, nfft: int) -> tuple[int, float, float]:
    """Main-lobe half-width (bins of the padded FFT), peak side-lobe level (relative) and sum(w)."""
    w = scipy.signal.get_window(window, n)
    mag = np.abs(scipy.fft.rfft(w, nfft))
    rising = np.nonzero(mag[1:] > mag[:-1])[0]
    half = int(rising[0]) if rising.size else mag.size - 1  # first minimum after the main lobe
    psl = float(mag[half:].max() / mag[0]) if half < mag.size else 0.0
    return half, psl, float(w.sum())


def spectral_peaks(x: Any, dt: float, n: int = 3, *, fmin: float | None = None, fmax: float | None = None,
                   window: str = "hann", pad_factor: int = 16) -> list[SpectralPeak]:
    """The ``n`` largest spectral peaks of a signal, frequency-interpolated, largest first.

    Method: remove the mean, apply ``window`` (Hann by default), zero-pad to at least
    ``pad_factor * N`` points and take the FFT ``X_k``. Each local maximum ``k`` of ``|X_k|`` is
    refined by fitting a parabola to ``ln|X|`` at ``k-1, k, k+1``:
    ``p = (a - c) / (2 (a - 2b + c))``, ``f = (k + p) df``, ``ln|X|_peak = b - (a - c) p / 4``
    (Smith 2011); the amplitude is ``2 |X|_peak / sum(w)``. For a clean sinusoid in a 60 s record
    the frequency error is far below 0.1 %.

    Peaks are accepted greedily by size if they lie at least one window main-lobe half-width
    (``2/T`` for Hann) from every accepted peak and from 0 Hz, and exceed 1.5 times the window's
    peak side-lobe level relative to the largest peak of the whole spectrum, also outside the band
    (so side lobes and leakage are not reported; use
    ``window="blackmanharris"`` to see peaks below about 4 % of the largest). ``fmin``/``fmax``
    (Hz) restrict the search band. Fewer than ``n`` peaks may be returned.
    """
    a = vector(x, "x", min_len=8)
    step = positive(dt, "dt")
    if n < 1:
        raise KanewtError(f"n must be at least 1, got {n}")
    nfft = scipy.fft.next_fast_len(max(int(pad_factor), 1) * a.size, real=True)
    half, psl, wsum = _window_shape(window, a.size, nfft)
    y = a - a.mean()
    if np.max(np.abs(y)) <= 64 * np.finfo(float).eps * np.max(np.abs(a)):
        return []  # constant up to rounding: no oscillation
    mag = np.abs(scipy.fft.rfft(y * scipy.signal.get_window(window, a.size), nfft))
    df = 1.0 / (nfft * step)
    k = np.nonzero((mag[1:-1] >= mag[:-2]) & (mag[1:-1] > mag[2:]))[0] + 1
    k = k[k >= half]
    if k.size == 0:
        return []
    floor = 1.5 * psl * mag[k].max()  # side-lobe level of the largest peak anywhere in the spectrum
    if fmin is not None:
        k = k[k * df >= fmin]
    if fmax is not None:
        k = k[k * df <= fmax]
    if k.size == 0:
        return []
    k = k[np.argsort(mag[k])[::-1]]
    tiny = np.finfo(float).tiny
    accepted: list[SpectralPeak] = []
    for kk in k:
        if mag[kk] < floor or len(accepted) >= n:
            break
        la, lb, lc = np.log(np.maximum(mag[kk - 1:kk + 2], tiny))
        den = la - 2 * lb + lc
        p = 0.5 * (la - lc) / den if den < 0 else 0.0
        f = (kk + p) * df
        if any(abs(f - pk.frequency) < half * df for pk in accepted):
            continue
        amp = 2.0 * math.exp(lb - 0.25 * (la - lc) * p) / wsum
        accepted.append(SpectralPeak(float(f), float(amp)))
    return accepted


def dominant_frequency(x: Any, dt: float, *, fmin: float | None = None, fmax: float | None = None,
                       window: str = "hann") -> float:
    """Frequency (Hz) of the largest spectral peak (:func:`spectral_peaks` with ``n=1``).

    Raises:
        KanewtError: when the signal has no spectral peak (e.g. it is constant) in the band.
    """
    peaks = spectral_peaks(x, dt, n=1, fmin=fmin, fmax=fmax, window=window)
    if not peaks:
        raise KanewtError("the signal has no spectral peak (constant, or no oscillation in the band)")
    return peaks[0].frequency


def bandpass(x: Any, dt: float, band: tuple[float, float], order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth band-pass of ``x`` (``scipy.signal.butter`` + ``sosfiltfilt``).

    ``band = (f_lo, f_hi)`` in Hz with ``0 < f_lo < f_hi < 1/(2 dt)``; the forward-backward pass
    doubles the order (amplitude response ``|H|^2``) and has no phase shift. The first and last few
    periods of ``f_lo`` carry start-up transients of the filter.
    """
    a = vector(x, "x", min_len=16)
    step = positive(dt, "dt")
    lo, hi = float(band[0]), float(band[1])
    if not 0 < lo < hi < 0.5 / step:
        raise KanewtError(f"band must satisfy 0 < f_lo < f_hi < Nyquist ({0.5 / step} Hz), got {band}")
    sos = scipy.signal.butter(order, [lo, hi], btype="bandpass", fs=1.0 / step, output="sos")
    return scipy.signal.sosfiltfilt(sos, a)

