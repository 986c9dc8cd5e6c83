"""All comparison metrics of one channel of a result against a reference, as one JSON-able record."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from harness.errors import KanewtError
from harness.results import Result
from harness.verify.metrics import align, correlation, max_abs_error, mean_error, rms, std_error
from harness.verify.spectra import dominant_frequency

__all__ = ["channel_metrics"]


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
