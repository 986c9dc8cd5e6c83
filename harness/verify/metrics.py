"""Error statistics between simulated and reference time series, and their alignment on one time grid.

Notation: ``x`` is the signal under test, ``ref`` the reference on the same samples, ``e = x - ref``,
``N`` samples, sample step ``dt`` (s). RMS, NRMSE (``RMS(e) / (max - min of the reference)``), max |e|,
mean and standard deviation of ``e``, Pearson r. Spectra are in :mod:`harness.verify.spectra`, free-decay
identification in :mod:`harness.verify.decay`, the per-channel bundle in :mod:`harness.verify.channel_metrics`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from harness.errors import KanewtError
from harness.results import Result

__all__ = ["vector", "pair", "positive", "align", "rms", "nrmse", "max_abs_error", "mean_error", "std_error",
           "correlation"]


# ====================================================================== helpers
def vector(x: Any, what: str, min_len: int = 1) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1 or a.size < min_len:
        raise KanewtError(f"{what} must be a 1-D array with at least {min_len} samples, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise KanewtError(f"{what} contains non-finite values")
    return a


def pair(x: Any, ref: Any) -> tuple[np.ndarray, np.ndarray]:
    a, b = vector(x, "x"), vector(ref, "ref")
    if a.shape != b.shape:
        raise KanewtError(f"x and ref must have the same length, got {a.size} and {b.size}")
    return a, b


def positive(value: float, what: str) -> float:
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
        step = positive(dt, "dt")
        n = int(math.floor((t1 - t0) / step + 1e-9)) + 1
        grid = t0 + step * np.arange(n)
    if grid.size == 0:
        raise KanewtError(f"no common samples in the overlap [{t0}, {t1}] s")
    return [r.select(chans).resample(grid) for r in results]


# ====================================================================== error statistics
def rms(x: Any) -> float:
    """Root mean square ``sqrt(mean(x^2))``."""
    a = vector(x, "x")
    return float(np.sqrt(np.mean(a * a)))


def nrmse(x: Any, ref: Any, ref_range: float) -> float:
    """Normalised RMS error ``sqrt(mean((x - ref)^2)) / ref_range``.

    ``ref_range`` is passed in because the project defines it as ``max(ref) - min(ref)`` over the
    *whole* reference record while the RMS is taken over a window. It must be positive.
    """
    a, b = pair(x, ref)
    return rms(a - b) / positive(ref_range, "ref_range")


def max_abs_error(x: Any, ref: Any) -> float:
    """Largest absolute error ``max |x - ref|``."""
    a, b = pair(x, ref)
    return float(np.max(np.abs(a - b)))


def mean_error(x: Any, ref: Any) -> float:
    """Mean error (bias) ``mean(x - ref)``."""
    a, b = pair(x, ref)
    return float(np.mean(a - b))


def std_error(x: Any, ref: Any) -> float:
    """Population standard deviation of the error ``sqrt(mean((e - mean(e))^2))``, ``e = x - ref``."""
    a, b = pair(x, ref)
    return float(np.std(a - b))


def correlation(x: Any, ref: Any) -> float:
    """Pearson correlation ``cov(x, ref) / (std(x) std(ref))``; NaN if either signal is constant."""
    a, b = pair(x, ref)
    da, db = a - a.mean(), b - b.mean()
    den = math.sqrt(float(np.dot(da, da)) * float(np.dot(db, db)))
    return float(np.dot(da, db) / den) if den > 0 else math.nan


