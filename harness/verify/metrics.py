"""Comparison metrics between simulated and reference time series.

Pure numpy/scipy functions used by the pytest gates and the reports. Notation: ``x`` is the
signal under test, ``ref`` the reference on the same samples, ``e = x - ref``, ``N`` samples,
sample step ``dt`` (s), record length ``T = N dt``.

* error statistics: RMS, NRMSE, max |e|, mean and standard deviation of ``e``, Pearson r;
* spectra: Welch PSD and interpolated FFT peaks (frequency accurate to a small fraction of 1/T);
* free-decay identification: logarithmic decrement and a least-squares damped-sinusoid fit;
* decay envelopes;
* :func:`channel_metrics`, which bundles the above for one channel of a result vs a reference.

References: F. J. Harris, "On the use of windows for harmonic analysis with the discrete Fourier
transform", Proc. IEEE 66(1), 1978 (windows, leakage); J. O. Smith, "Spectral Audio Signal
Processing", 2011, ch. "Quadratic interpolation of spectral peaks" (log-magnitude parabolic
interpolation); P. D. Welch, IEEE Trans. Audio Electroacoust. 15(2), 1967 (PSD); L. Meirovitch,
"Fundamentals of Vibrations", 2001, sec. 2.6 (logarithmic decrement).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import scipy.fft
import scipy.optimize
import scipy.signal

from harness.errors import KanewtError
from harness.results import Result

__all__ = [
    "align",
    "rms",
    "nrmse",
    "max_abs_error",
    "mean_error",
    "std_error",
    "correlation",
    "welch_psd",
    "bandpass",
    "SpectralPeak",
    "spectral_peaks",
    "dominant_frequency",
    "ModalEstimate",
    "DecayFit",
    "damping_from_decay",
    "envelope",
    "envelope_at",
    "channel_metrics",
]


# ====================================================================== helpers
def _vector(x: Any, what: str, min_len: int = 1) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1 or a.size < min_len:
        raise KanewtError(f"{what} must be a 1-D array with at least {min_len} samples, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise KanewtError(f"{what} contains non-finite values")
    return a


def _pair(x: Any, ref: Any) -> tuple[np.ndarray, np.ndarray]:
    a, b = _vector(x, "x"), _vector(ref, "ref")
    if a.shape != b.shape:
        raise KanewtError(f"x and ref must have the same length, got {a.size} and {b.size}")
    return a, b


def _positive(value: float, what: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise KanewtError(f"{what} must be a positive finite number, got {value!r}")
    return v


def _label(result: Result, index: int) -> str:
    tags = [str(result.metadata[k]) for k in ("backend", "case") if result.metadata.get(k)]
    return f"result {index}" + (f" ({'/'.join(tags)})" if tags else "")


# ====================================================================== alignment
def align(results: Sequence[Result], channels: Sequence[str] | None = None,
          dt: float | None = None) -> list[Result]:
    """Put several results on one common time grid over their overlapping time span.

    The overlap is ``[max_i t_i[0], min_i t_i[-1]]``. With ``dt=None`` the grid is the samples of
    the coarsest result (largest median step) inside the overlap, so identical grids are kept
    bit-exact; otherwise the grid is ``t0 + k dt``. Every result is linearly interpolated onto it
    (:meth:`Result.resample`) and restricted to ``channels`` (default: the channels common to all,
    in the first result's order).

    Raises:
        KanewtError: fewer than one result, a channel missing in a result, differing units for a
            channel, no overlap, or a non-positive ``dt``.
    """
    results = list(results)
    if not results:
        raise KanewtError("align needs at least one result")
    if channels is None:
        common = set(results[0].names).intersection(*(r.names for r in results[1:]))
        chans = [n for n in results[0].names if n in common]
        if not chans:
            raise KanewtError("the results have no channel in common")
    else:
        chans = list(channels)
    for i, r in enumerate(results):
        missing = [c for c in chans if c not in r.channels]
        if missing:
            raise KanewtError(f"channel(s) {', '.join(missing)} missing in {_label(r, i)}")
    for c in chans:
        u0 = results[0].units[c]
        for i, r in enumerate(results[1:], start=1):
            if r.units[c] != u0:
                raise KanewtError(f"units differ for channel {c}: {u0} in {_label(results[0], 0)} vs "
                                  f"{r.units[c]} in {_label(r, i)}")
    t0 = max(float(r.time[0]) for r in results)
    t1 = min(float(r.time[-1]) for r in results)
    if t1 < t0:
        raise KanewtError(f"the results do not overlap in time (latest start {t0} s > earliest end {t1} s)")
    tol = 1e-9 * max(1.0, abs(t0), abs(t1))
    if dt is None:
        coarse = max(results, key=lambda r: r.dt)
        grid = coarse.time[(coarse.time >= t0 - tol) & (coarse.time <= t1 + tol)]
        grid = np.clip(grid, t0, t1)
    else:
        step = _positive(dt, "dt")
        n = int(math.floor((t1 - t0) / step + 1e-9)) + 1
        grid = t0 + step * np.arange(n)
    if grid.size == 0:
        raise KanewtError(f"no common samples in the overlap [{t0}, {t1}] s")
    return [r.select(chans).resample(grid) for r in results]


# ====================================================================== error statistics
def rms(x: Any) -> float:
    """Root mean square ``sqrt(mean(x^2))``."""
    a = _vector(x, "x")
    return float(np.sqrt(np.mean(a * a)))


def nrmse(x: Any, ref: Any, ref_range: float) -> float:
    """Normalised RMS error ``sqrt(mean((x - ref)^2)) / ref_range``.

    ``ref_range`` is passed in because the project defines it as ``max(ref) - min(ref)`` over the
    *whole* reference record while the RMS is taken over a window. It must be positive.
    """
    a, b = _pair(x, ref)
    return rms(a - b) / _positive(ref_range, "ref_range")


def max_abs_error(x: Any, ref: Any) -> float:
    """Largest absolute error ``max |x - ref|``."""
    a, b = _pair(x, ref)
    return float(np.max(np.abs(a - b)))


def mean_error(x: Any, ref: Any) -> float:
    """Mean error (bias) ``mean(x - ref)``."""
    a, b = _pair(x, ref)
    return float(np.mean(a - b))


def std_error(x: Any, ref: Any) -> float:
    """Population standard deviation of the error ``sqrt(mean((e - mean(e))^2))``, ``e = x - ref``."""
    a, b = _pair(x, ref)
    return float(np.std(a - b))


def correlation(x: Any, ref: Any) -> float:
    """Pearson correlation ``cov(x, ref) / (std(x) std(ref))``; NaN if either signal is constant."""
    a, b = _pair(x, ref)
    da, db = a - a.mean(), b - b.mean()
    den = math.sqrt(float(np.dot(da, da)) * float(np.dot(db, db)))
    return float(np.dot(da, db) / den) if den > 0 else math.nan


# ====================================================================== spectra
def welch_psd(x: Any, dt: float, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of the mean-removed signal by Welch's method.

    ``scipy.signal.welch`` with a Hann window, 50 % overlap and ``fs = 1/dt``; the default
    segment length is the largest power of two not above ``N/4`` (at least 16, at most ``N``).
    Returns ``(f, Pxx)`` in Hz and ``[x]^2/Hz``.
    """
    a = _vector(x, "x", min_len=4)
    step = _positive(dt, "dt")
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
    a = _vector(x, "x", min_len=8)
    step = _positive(dt, "dt")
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
    a = _vector(x, "x", min_len=16)
    step = _positive(dt, "dt")
    lo, hi = float(band[0]), float(band[1])
    if not 0 < lo < hi < 0.5 / step:
        raise KanewtError(f"band must satisfy 0 < f_lo < f_hi < Nyquist ({0.5 / step} Hz), got {band}")
    sos = scipy.signal.butter(order, [lo, hi], btype="bandpass", fs=1.0 / step, output="sos")
    return scipy.signal.sosfiltfilt(sos, a)


# ====================================================================== free decay
@dataclass(frozen=True)
class ModalEstimate:
    """Modal parameters of one decaying mode.

    ``frequency_hz`` is the undamped natural frequency ``f_n``, ``damped_frequency_hz`` the
    damped one ``f_d = f_n sqrt(1 - zeta^2)``, ``zeta`` the damping ratio (fraction of critical)
    and ``log_decrement`` ``delta = 2 pi zeta / sqrt(1 - zeta^2)``.
    """

    frequency_hz: float
    damped_frequency_hz: float
    zeta: float
    log_decrement: float


@dataclass(frozen=True)
class DecayFit:
    """Result of :func:`damping_from_decay`: both estimates plus the fitted signal parameters.

    ``fit`` model: ``x(t) = amplitude e^{-zeta w_n (t - t0)} cos(w_d (t - t0) + phase) + offset``.
    ``rms_residual`` is the RMS of the fit residual, ``r_squared = 1 - rms_residual^2 / var(x)``
    (close to 1 for a single clean mode), ``n_extrema`` the number of half-cycle extrema used by
    the logarithmic decrement.
    """

    logdec: ModalEstimate
    fit: ModalEstimate
    amplitude: float
    phase: float
    offset: float
    t0: float
    rms_residual: float
    r_squared: float
    n_extrema: int


def _modal(omega_d: float, sigma: float) -> ModalEstimate:
    """Modal parameters from the damped angular frequency and decay rate (1/s)."""
    omega_n = math.hypot(omega_d, sigma)
    zeta = sigma / omega_n
    delta = 2 * math.pi * sigma / omega_d
    return ModalEstimate(omega_n / (2 * math.pi), omega_d / (2 * math.pi), zeta, delta)


def _half_cycle_extrema(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times and values of the extremum of each complete half-cycle about the mean.

    Half-cycles are the lobes between successive crossings of the mean; the partial lobes before
    the first and after the last crossing are discarded, lobes smaller than 1e-6 of the largest
    excursion are merged into their neighbours (crossing chatter), and each extremum is refined by
    a parabola through its sample and the two neighbours.
    """
    y = x - x.mean()
    sign = np.sign(y)
    big = np.max(np.abs(y))
    if big == 0:
        return np.empty(0), np.empty(0)
    nz = np.nonzero(sign)[0]
    sign = sign[nz]
    cross = nz[np.nonzero(sign[1:] != sign[:-1])[0] + 1]  # first sample of each new lobe
    lobes = [(int(cross[i]), int(cross[i + 1])) for i in range(cross.size - 1)]
    idx: list[int] = []
    for lo, hi in lobes:
        seg = y[lo:hi]
        j = lo + int(np.argmax(np.abs(seg)))
        if abs(y[j]) < 1e-6 * big:
            continue
        if idx and np.sign(y[idx[-1]]) == np.sign(y[j]):  # merge same-sign lobes split by chatter
            if abs(y[j]) > abs(y[idx[-1]]):
                idx[-1] = j
            continue
        idx.append(j)
    times, values = [], []
    for j in idx:
        if 0 < j < t.size - 1:
            h0, h1 = t[j] - t[j - 1], t[j + 1] - t[j]
            ym, y0, yp = x[j - 1], x[j], x[j + 1]
            # vertex of the parabola through (-h0, ym), (0, y0), (h1, yp)
            a2 = ((yp - y0) / h1 + (ym - y0) / h0) / (h0 + h1)
            a1 = ((yp - y0) / h1 * h0 - (ym - y0) / h0 * h1) / (h0 + h1)
            if a2 != 0:
                s = float(np.clip(-a1 / (2 * a2), -h0, h1))
                times.append(t[j] + s)
                values.append(y0 + a1 * s + a2 * s * s)
                continue
        times.append(t[j])
        values.append(x[j])
    return np.asarray(times), np.asarray(values)


def _swings(t: Any, x: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Extremum times, mid-times and peak-to-peak swings ``|e_{k+1} - e_k|`` of a decay."""
    tt = _vector(t, "t", min_len=8)
    xx = _vector(x, "x", min_len=8)
    if tt.shape != xx.shape:
        raise KanewtError(f"t and x must have the same length, got {tt.size} and {xx.size}")
    if not np.all(np.diff(tt) > 0):
        raise KanewtError("t must be strictly increasing")
    te, ve = _half_cycle_extrema(tt, xx)
    if te.size < 3:
        raise KanewtError(f"too few oscillations for a decay analysis: {te.size} complete half-cycles "
                          "found (need at least 3)")
    return te, 0.5 * (te[1:] + te[:-1]), np.abs(np.diff(ve))


def damping_from_decay(t: Any, x: Any, band: tuple[float, float] | None = None,
                       trim_periods: float = 3.0) -> DecayFit:
    """Frequency and damping ratio of a single-mode free decay, by two independent methods.

    (a) Logarithmic decrement. With ``e_k`` the extremum of each complete half-cycle (at ``tau_k``)
    the peak-to-peak swings ``s_k = |e_{k+1} - e_k|`` do not depend on the (unknown) equilibrium and
    decay as ``e^{-sigma t}``, ``sigma = zeta w_n``. Least-squares lines through ``tau_k`` vs ``k``
    (slope ``T_d / 2``) and ``ln s_k`` vs the swing mid-times (slope ``-sigma``) give
    ``w_d = 2 pi / T_d``, ``delta = sigma T_d`` and ``zeta = delta / sqrt(4 pi^2 + delta^2)``; with
    two swings this is the classic ``delta = ln(x_i / x_{i+1})`` over successive peaks.

    (b) Least-squares fit (``scipy.optimize.least_squares``, trust-region) of
    ``A e^{-zeta w_n (t - t0)} cos(w_n sqrt(1 - zeta^2) (t - t0) + phi) + c`` to all samples,
    started from (a) with ``A, phi, c`` from the linear least-squares problem at fixed
    ``zeta, w_n``.

    For a signal holding several modes pass ``band = (f_lo, f_hi)`` (Hz) around one of them: the
    signal is first band-passed (:func:`bandpass`, uniform ``t`` required) and ``trim_periods``
    periods of ``f_lo`` are dropped at both ends to discard the filter transients (on synthetic
    three-mode decays the damping ratio is then recovered to a few per cent).

    Raises:
        KanewtError: fewer than three complete half-cycles, or bad inputs.
    """
    tt = _vector(t, "t", min_len=8)
    xx = _vector(x, "x", min_len=8)
    if tt.shape != xx.shape:
        raise KanewtError(f"t and x must have the same length, got {tt.size} and {xx.size}")
    if band is not None:
        steps = np.diff(tt)
        step = float(np.median(steps))
        if np.max(np.abs(steps - step)) > 1e-6 * step:
            raise KanewtError("band-passing needs uniformly sampled t")
        xx = bandpass(xx, step, band)
        edge = trim_periods / float(band[0])
        keep = (tt >= tt[0] + edge) & (tt <= tt[-1] - edge)
        tt, xx = tt[keep], xx[keep]
        if tt.size < 8:
            raise KanewtError(f"record too short for band {band} after trimming {trim_periods} periods")
    te, tm, sw = _swings(tt, xx)
    half_period = float(np.polyfit(np.arange(te.size), te, 1)[0])
    omega_d0 = math.pi / half_period
    sigma0 = -float(np.polyfit(tm, np.log(sw), 1)[0]) if sw.size >= 2 else 0.0
    logdec = _modal(omega_d0, sigma0)

    t0 = float(tt[0])
    tau = tt - t0

    def basis(zeta: float, wn: float) -> np.ndarray:
        decay = np.exp(-zeta * wn * tau)
        wd = wn * math.sqrt(max(1.0 - zeta * zeta, 0.0))
        return np.column_stack([decay * np.cos(wd * tau), decay * np.sin(wd * tau), np.ones_like(tau)])

    coef, *_ = np.linalg.lstsq(basis(logdec.zeta, 2 * math.pi * logdec.frequency_hz), xx, rcond=None)
    amp0, phi0 = math.hypot(coef[0], coef[1]), math.atan2(-coef[1], coef[0])

    def residual(p: np.ndarray) -> np.ndarray:
        amp, phi, zeta, wn, c = p
        wd = wn * math.sqrt(max(1.0 - zeta * zeta, 0.0))
        return amp * np.exp(-zeta * wn * tau) * np.cos(wd * tau + phi) + c - xx

    zeta0 = float(np.clip(logdec.zeta, -0.9, 0.9))
    p0 = np.array([amp0, phi0, zeta0, 2 * math.pi * logdec.frequency_hz, coef[2]])
    lower = [-np.inf, -np.inf, -0.95, 1e-9, -np.inf]
    upper = [np.inf, np.inf, 0.95, np.inf, np.inf]
    sol = scipy.optimize.least_squares(residual, p0, bounds=(lower, upper), method="trf", x_scale="jac",
                                       xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    amp, phi, zeta, wn, c = (float(v) for v in sol.x)
    if amp < 0:
        amp, phi = -amp, phi + math.pi
    phi = (phi + math.pi) % (2 * math.pi) - math.pi
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    fit = _modal(wd, zeta * wn)
    res_rms = float(np.sqrt(np.mean(sol.fun ** 2)))
    var = float(np.var(xx))
    r2 = 1.0 - res_rms ** 2 / var if var > 0 else math.nan
    return DecayFit(logdec, fit, amp, phi, c, t0, res_rms, r2, int(te.size))


def envelope(t: Any, x: Any) -> np.ndarray:
    """Amplitude envelope ``a(t)`` of a slowly decaying oscillation about its (moving) mean.

    Node values are half the peak-to-peak swings between successive half-cycle extrema,
    ``a(tau_mid_k) = |e_{k+1} - e_k| / 2``, placed at the swing mid-times; ``ln a`` is interpolated
    linearly between nodes (exponential decay between them) and extrapolated linearly from the
    first/last two nodes. For ``x = c + A e^{-sigma t} cos(w_d t)`` the result is
    ``A e^{-sigma t} cosh(sigma T_d / 4)``: a relative bias of about ``(pi zeta)^2 / 8``
    (0.012 % at zeta = 1 %, 0.31 % at zeta = 5 %). Needs at least three complete half-cycles.
    """
    tt = _vector(t, "t", min_len=8)
    return envelope_at(tt, x, tt)


def envelope_at(t: Any, x: Any, t_query: Any) -> Any:
    """The :func:`envelope` of ``x(t)`` evaluated at ``t_query`` (scalar in, float out)."""
    _, tm, sw = _swings(t, x)
    la = np.log(np.maximum(sw / 2.0, np.finfo(float).tiny))
    q = np.asarray(t_query, dtype=np.float64)
    out = np.interp(q, tm, la)
    if tm.size >= 2:
        lo_slope = (la[1] - la[0]) / (tm[1] - tm[0])
        hi_slope = (la[-1] - la[-2]) / (tm[-1] - tm[-2])
        out = np.where(q < tm[0], la[0] + lo_slope * (q - tm[0]), out)
        out = np.where(q > tm[-1], la[-1] + hi_slope * (q - tm[-1]), out)
    env = np.exp(out)
    return float(env) if env.ndim == 0 else env


# ====================================================================== bundle
def channel_metrics(result: Result, ref: Result, channel: str,
                    window: tuple[float | None, float | None] | None = None,
                    dt: float | None = None) -> dict[str, Any]:
    """All comparison metrics of one channel of ``result`` against ``ref``, as a JSON-able dict.

    Both are aligned (:func:`align`, grid step ``dt`` or the coarser of the two) and cut to
    ``window = (t0, t1)`` s (``None`` = overlap). Keys: ``channel``, ``units``, ``t_start``,
    ``t_end``, ``n_samples``, ``dt``, ``ref_range`` (max - min of the reference over its *whole*
    record), ``rms_error``, ``nrmse`` (``rms_error / ref_range``; 0 if both are 0, ``inf`` if only
    the range is 0), ``max_abs_error``, ``mean_error``, ``std_error``, ``correlation``,
    ``peak_freq_hz`` and ``ref_peak_freq_hz`` (:func:`dominant_frequency` of each, NaN when there is
    no peak) and ``peak_freq_rel_error = (f - f_ref) / f_ref``.
    """
    if channel not in ref.channels:
        raise KanewtError(f"channel {channel} missing in the reference")
    full = ref[channel]
    ref_range = float(np.max(full) - np.min(full))
    a, b = align([result, ref], [channel], dt)
    if window is not None:
        a, b = a.window(*window), b.window(*window)
    x, r = a[channel], b[channel]
    step = a.dt
    err_rms = rms(x - r)
    if ref_range > 0:
        nr = err_rms / ref_range
    else:
        nr = 0.0 if err_rms == 0 else math.inf

    def peak(sig: np.ndarray) -> float:
        try:
            return dominant_frequency(sig, step) if sig.size >= 8 and step > 0 else math.nan
        except KanewtError:
            return math.nan

    f_x, f_r = peak(x), peak(r)
    rel = (f_x - f_r) / f_r if math.isfinite(f_x) and math.isfinite(f_r) and f_r != 0 else math.nan
    return {
        "channel": channel,
        "units": ref.units[channel],
        "t_start": float(a.time[0]),
        "t_end": float(a.time[-1]),
        "n_samples": int(a.n_samples),
        "dt": float(step),
        "ref_range": ref_range,
        "rms_error": err_rms,
        "nrmse": float(nr),
        "max_abs_error": max_abs_error(x, r),
        "mean_error": mean_error(x, r),
        "std_error": std_error(x, r),
        "correlation": correlation(x, r),
        "peak_freq_hz": float(f_x),
        "ref_peak_freq_hz": float(f_r),
        "peak_freq_rel_error": float(rel),
    }
