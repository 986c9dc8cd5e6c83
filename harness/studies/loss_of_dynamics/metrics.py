"""The study's metrics: the side-to-side motion ``TTDspSS``, channel errors and the paper's claim.

``ss_metrics`` on ``TTDspSS`` over the window: mean, standard deviation, dominant frequency (largest
spectral peak) and the damping ratio of the side-to-side oscillation from ``damping_from_decay``
band-passed to ``0.2..0.45 Hz`` around the tower side-to-side frequency (least-squares fit of a damped
sinusoid; the logarithmic decrement is reported too). A signal whose standard deviation is below
``1e-9 m`` is *not excited*: no frequency or damping is defined. The paper channels are compared by NRMSE
over the whole record, ``RMS(x - x_ref) / (max - min of x_ref)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from harness.errors import KanewtError
from harness.results import Result
from harness.spec.model import TurbineSpec
from harness.verify.channels import PAPER_CHANNELS
from harness.verify.decay import damping_from_decay
from harness.verify.metrics import nrmse
from harness.verify.spectra import dominant_frequency

#: Band of the side-to-side damping fit (Hz), around the tower's first side-to-side frequency.
SS_BAND = (0.2, 0.45)
#: Below this standard deviation (m) the side-to-side motion counts as not excited.
NOT_EXCITED_STD = 1e-9


def ss_metrics(result: Result, window: tuple[float, float], band: tuple[float, float] = SS_BAND) -> dict[str, Any]:
    """Mean, spread, dominant frequency and damping of ``TTDspSS`` over ``window`` (module docstring).
    Keys: ``mean_m``, ``std_m``, ``excited``, ``dominant_freq_hz``, ``damping`` (``zeta_fit``,
    ``zeta_logdec``, ``freq_fit_hz``, ``r_squared``, ``n_extrema``) or None, ``note``."""
    t = result.time
    sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    tt, x = t[sel], result["TTDspSS"][sel]
    out: dict[str, Any] = {"mean_m": float(x.mean()), "std_m": float(x.std()),
                           "excited": bool(x.std() >= NOT_EXCITED_STD), "dominant_freq_hz": None, "damping": None,
                           "note": ""}
    if not out["excited"]:
        out["note"] = f"not excited: std {x.std():.2e} m < {NOT_EXCITED_STD:g} m; no frequency or damping defined"
        return out
    dt = float(np.median(np.diff(tt)))
    out["dominant_freq_hz"] = float(dominant_frequency(x, dt))
    try:
        fit = damping_from_decay(tt, x, band=band)
    except KanewtError as exc:
        out["note"] = f"no damping estimate: {exc}"
        return out
    out["damping"] = {"zeta_fit": fit.fit.zeta, "zeta_logdec": fit.logdec.zeta, "freq_fit_hz": fit.fit.frequency_hz,
                      "r_squared": fit.r_squared, "n_extrema": fit.n_extrema}
    return out


def channel_nrmse(result: Result, ref: Result, channels: tuple[str, ...] = PAPER_CHANNELS) -> dict[str, float]:
    """NRMSE of each channel over the common record, normalised by the reference's range over its whole
    record (a constant reference of range 0 gives ``inf`` unless the error is 0 too)."""
    n = min(result.time.size, ref.time.size)
    if not np.allclose(result.time[:n], ref.time[:n], atol=1e-9):
        raise KanewtError("channel_nrmse: the results must share their output times")
    out: dict[str, float] = {}
    for ch in channels:
        r = ref[ch]
        rng = float(r.max() - r.min())
        err = result[ch][:n] - r[:n]
        if rng > 0:
            out[ch] = float(nrmse(result[ch][:n], r[:n], rng))
        else:
            out[ch] = 0.0 if not np.any(err) else math.inf
    return out


def channel_errors(result: Result, ref: Result,
                   channels: tuple[str, ...] = PAPER_CHANNELS) -> dict[str, dict[str, float]]:
    """Absolute error statistics over the common record: ``rms_error``, ``mean_error`` (``mean(x - ref)``) and
    the reference's range ``ref_range`` (channel units), per channel."""
    n = min(result.time.size, ref.time.size)
    out: dict[str, dict[str, float]] = {}
    for ch in channels:
        e = result[ch][:n] - ref[ch][:n]
        out[ch] = {"rms_error": float(np.sqrt(np.mean(e * e))), "mean_error": float(e.mean()),
                   "ref_range": float(ref[ch].max() - ref[ch].min())}
    return out


def claim(reduced: dict[str, Any], reduced_damping: dict[str, Any] | None, full: dict[str, Any]) -> dict[str, Any]:
    """The paper's claim from the side-to-side metrics: mean off by > 50 % of the full model's and damping
    ratio off by > 2x. ``reduced_damping`` is the damping dict used for the reduced model."""
    mf, mr = full["mean_m"], reduced["mean_m"]
    rel = abs(mr - mf) / abs(mf) if mf != 0 else math.inf
    zf = full["damping"]["zeta_fit"] if full["damping"] else None
    zr = reduced_damping["zeta_fit"] if reduced_damping else None
    factor = max(zr / zf, zf / zr) if zf and zr and zf > 0 and zr > 0 else None
    return {"mean_rel_diff": rel, "mean_holds": rel > 0.5, "zeta_full": zf, "zeta_reduced": zr,
            "damping_factor": factor, "damping_holds": factor is not None and factor > 2.0,
            "holds": rel > 0.5 and factor is not None and factor > 2.0}


def delta(m: dict[str, Any], ref: dict[str, Any]) -> dict[str, float | None]:
    """Relative changes of the mean, dominant frequency and damping ratio of ``m`` against ``ref`` (both
    :func:`ss_metrics`); None where either is undefined."""
    def rel(a: float | None, b: float | None) -> float | None:
        return None if a is None or b is None or b == 0 else (a - b) / abs(b)

    za = m["damping"]["zeta_fit"] if m["damping"] else None
    zb = ref["damping"]["zeta_fit"] if ref["damping"] else None
    return {"mean_rel": rel(m["mean_m"], ref["mean_m"]),
            "freq_rel": rel(m["dominant_freq_hz"], ref["dominant_freq_hz"]), "zeta_rel": rel(za, zb)}


def static_ss_estimate(spec: TurbineSpec, full: Result, window: tuple[float, float]) -> dict[str, float]:
    """The side-to-side mean from the rotor torque alone: the aerodynamic torque ``M_x`` (N m) about the shaft
    reaches the first side-to-side mode only through the tower-top slope, ``Q_TSS1 = phi'_SS1(top) M_x``, so
    ``TTDspSS ~ -phi_SS1(top) phi'_SS1(top) M_x / k_SS1`` (m; ``k_SS1`` without gravity softening, N/m)."""
    from harness.physics.structure import turbine_parameters

    tp = turbine_parameters(spec).tower
    t = full.time
    sel = (t >= window[0]) & (t <= window[1])
    mx = float(full["RtAeroMxh"][sel].mean())
    q_tss = tp.dphi_ss_top[0] * mx / tp.k_ss[0, 0]
    return {"rotor_torque_Nm": mx, "dphi_ss_top_per_m": float(tp.dphi_ss_top[0]), "k_ss1_N_per_m": float(tp.k_ss[0, 0]),
            "q_tss1_m": float(q_tss), "ttdspss_m": float(-tp.phi_ss_top[0] * q_tss),
            "ttdspss_full_mean_m": float(full["TTDspSS"][sel].mean())}
