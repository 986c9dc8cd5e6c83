"""Free-decay identification: natural frequency and damping ratio from a decaying oscillation.

Two methods on the (optionally band-passed) signal: (a) the logarithmic decrement of successive
half-cycle extrema (L. Meirovitch, "Fundamentals of Vibrations", 2001, sec. 2.6), and (b) a least-squares
fit of a damped sinusoid ``A exp(-zeta wn t) cos(wd t + phi) + c``; plus the decay envelope.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from harness.errors import KanewtError
from harness.verify.metrics import vector
from harness.verify.spectra import bandpass

__all__ = ["ModalEstimate", "DecayFit", "damping_from_decay", "envelope", "envelope_at"]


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
    tt = vector(t, "t", min_len=8)
    xx = vector(x, "x", min_len=8)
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
    tt = vector(t, "t", min_len=8)
    xx = vector(x, "x", min_len=8)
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
    tt = vector(t, "t", min_len=8)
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

