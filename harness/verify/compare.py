"""The comparison engine: results against the OpenFAST reference, metric by metric, with tolerances.

:func:`compare` aligns a result with the reference (same channel names and units, common time grid over
the overlap; :func:`harness.verify.metrics.align`), computes per channel and window

* the error statistics of :func:`harness.verify.channel_metrics.channel_metrics` -- NRMSE (RMS error over the window /
  reference max - min over the *whole* reference record), RMS, max abs, mean and std error, Pearson r;
* ``mean_rel_error = (mean(x) - mean(ref)) / |mean(ref)|``;
* the three largest spectral peaks of the mean-removed reference (:func:`harness.verify.spectra.spectral_peaks`)
  and, for each, the largest result peak within ``PEAK_BAND`` (0.8..1.25) times its frequency, with the
  relative frequency error; ``dominant_peak_rel_error`` is that of the largest reference peak (matching
  by band keeps the error meaningful when two peaks of similar size swap rank);
* for free decays, frequency and damping ratio by the logarithmic decrement of the signal band-passed
  around the dominant reference peak (:func:`harness.verify.decay.damping_from_decay`, method (a); the
  damped-sinusoid fit, method (b), is kept as ``decay_zeta_fit``): ``decay_freq_rel_error`` and
  ``decay_zeta_error = zeta - zeta_ref`` (fraction of critical);
* the Welch PSD of both signals (:func:`harness.verify.spectra.welch_psd`, JSON only),
* damage-equivalent loads of the tower-base, blade-root and shaft moments (:mod:`harness.verify.fatigue`:
  rainflow counting, Wöhler exponents 4 / 10, 1 Hz equivalent cycles) with
  ``del_rel_error = (DEL - DEL_ref) / DEL_ref``: an informational table (:attr:`Comparison.fatigue`, one
  ``info`` outcome per channel) and a metric a tolerance check may gate,

and evaluates every check the tolerance file (:mod:`harness.verify.tolerances`) declares for the backend and case.
Golden metrics (``reference/golden/``, :mod:`harness.verify.golden`) pin the values of those checks so a
backend's drift is noticed even where the reference tolerance is far away.
"""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from harness.errors import KanewtError
from harness.results import Result
from harness.verify.channel_metrics import channel_metrics
from harness.verify.decay import damping_from_decay
from harness.verify.fatigue import del_metrics, del_table
from harness.verify.metrics import align
from harness.verify.spectra import spectral_peaks, welch_psd
from harness.verify.tolerances import CaseTolerances, Check, Tolerances, load_tolerances, window_label

__all__ = [
    "PEAK_BAND",
    "COMPARE_FORMAT",
    "CompareError",
    "Outcome",
    "Comparison",
    "check_compatible",
    "window_metrics",
    "compare",
    "comparison_document",
    "format_table",
]

#: Search band (multiples of the reference peak frequency) for the matching result peak.
PEAK_BAND = (0.8, 1.25)
#: Number of reference spectral peaks reported per channel.
N_PEAKS = 3
#: Band-pass (multiples of the reference peak) and trimmed periods of the free-decay estimates.
DECAY_BAND = (0.7, 1.4)
DECAY_TRIM_PERIODS = 2.0
#: Highest frequency (Hz) of the Welch PSD stored in the JSON.
PSD_FMAX = 3.0
#: Informational metrics listed for every report channel (no tolerance attached).
INFO_METRICS = ("nrmse", "max_abs_error", "mean_error", "std_error", "correlation", "dominant_peak_rel_error")
DECAY_METRICS = ("decay_freq_rel_error", "decay_zeta_error")
#: Metrics computed only when a check asks for them (or for the DEL table).
FATIGUE_METRICS = ("del_rel_error",)
COMPARE_FORMAT = "kanewt-compare-1"
#: Metadata keys of a result copied into comparison documents and reports.
PROVENANCE_KEYS = ("backend", "backend_version", "case", "spec_hash", "spec_name", "kanewt_version",
                   "git_commit", "wall_time_s", "created", "integrator", "coupling", "source_sha256",
                   "store_key")


class CompareError(KanewtError):
    """Results cannot be compared (missing channels, differing units, no overlap)."""


# ============================================================================ compatibility
def _who(r: Result, i: int) -> str:
    tags = [str(r.metadata[k]) for k in ("backend", "case") if r.metadata.get(k)]
    src = r.metadata.get("source")
    if isinstance(src, dict) and src.get("path"):
        tags.append(Path(str(src["path"])).name)
    return "/".join(tags) or f"result {i}"


def check_compatible(results: Sequence[Result], channels: Iterable[str]) -> None:
    """Refuse, with one message naming every problem, results that lack a channel or disagree on its unit."""
    chans = list(channels)
    problems: list[str] = []
    for i, r in enumerate(results):
        missing = [c for c in chans if c not in r.channels]
        if missing:
            problems.append(f"{_who(r, i)} has no channel(s) {', '.join(missing)}")
    for c in chans:
        units = {(_who(r, i)): r.units[c] for i, r in enumerate(results) if c in r.channels}
        if len(set(units.values())) > 1:
            problems.append(f"units of {c} differ: " + ", ".join(f"{u} in {w}" for w, u in units.items()))
    if problems:
        raise CompareError("cannot compare: " + "; ".join(problems))
    start = max(float(r.time[0]) for r in results)
    end = min(float(r.time[-1]) for r in results)
    if end <= start:
        raise CompareError(f"cannot compare: the records do not overlap in time (latest start {start:g} s, "
                           f"earliest end {end:g} s)")


# ============================================================================ metrics
def _peaks(x: np.ndarray, r: np.ndarray, dt: float) -> list[dict[str, float]]:
    """Largest reference peaks and the matching result peak in ``PEAK_BAND`` around each."""
    out: list[dict[str, float]] = []
    for pk in spectral_peaks(r, dt, n=N_PEAKS):
        hit = spectral_peaks(x, dt, n=1, fmin=PEAK_BAND[0] * pk.frequency, fmax=PEAK_BAND[1] * pk.frequency)
        f = hit[0].frequency if hit else math.nan
        out.append({"ref_freq_hz": pk.frequency, "ref_amplitude": pk.amplitude, "freq_hz": f,
                    "amplitude": hit[0].amplitude if hit else math.nan,
                    "freq_rel_error": (f - pk.frequency) / pk.frequency if hit else math.nan})
    return out


def _decay(t: np.ndarray, x: np.ndarray, r: np.ndarray, f0: float, dt: float) -> dict[str, Any]:
    """Logarithmic-decrement frequency and damping of result and reference about the reference peak ``f0``.

    Both signals are band-passed to ``DECAY_BAND`` times ``f0`` and ``DECAY_TRIM_PERIODS`` periods of the
    lower band edge are dropped at both ends (:func:`harness.verify.decay.damping_from_decay`); on synthetic
    two-mode decays (zeta 0.5-5 %) this recovers zeta within 0.2 % and the frequency within 0.01 %.
    The damped-sinusoid fit of the same function is kept as ``decay_zeta_fit`` (a few per cent there).
    """
    nan = math.nan
    keys = ("decay_freq_hz", "ref_decay_freq_hz", "decay_freq_rel_error", "decay_zeta", "ref_decay_zeta",
            "decay_zeta_error", "decay_zeta_fit", "ref_decay_zeta_fit")
    out: dict[str, Any] = dict.fromkeys(keys, nan)
    if not math.isfinite(f0) or f0 <= 0:
        out["decay_note"] = "no reference spectral peak"
        return out
    band = (DECAY_BAND[0] * f0, DECAY_BAND[1] * f0)
    if band[1] >= 0.5 / dt:
        out["decay_note"] = f"band {band[0]:.3g}-{band[1]:.3g} Hz reaches the Nyquist frequency"
        return out
    try:
        fx = damping_from_decay(t, x, band=band, trim_periods=DECAY_TRIM_PERIODS)
        fr = damping_from_decay(t, r, band=band, trim_periods=DECAY_TRIM_PERIODS)
    except (KanewtError, ValueError, np.linalg.LinAlgError) as exc:
        out["decay_note"] = f"no decay estimate in {band[0]:.3g}-{band[1]:.3g} Hz: {exc}"
        return out
    lx, lr = fx.logdec, fr.logdec
    out.update({
        "decay_freq_hz": lx.frequency_hz, "ref_decay_freq_hz": lr.frequency_hz,
        "decay_freq_rel_error": (lx.frequency_hz - lr.frequency_hz) / lr.frequency_hz,
        "decay_zeta": lx.zeta, "ref_decay_zeta": lr.zeta, "decay_zeta_error": lx.zeta - lr.zeta,
        "decay_zeta_fit": fx.fit.zeta, "ref_decay_zeta_fit": fr.fit.zeta, "decay_band_hz": list(band)})
    return out


def window_metrics(result: Result, ref: Result, channel: str, t0: float, t1: float, *,
                   decay: bool = False, psd: bool = False, fatigue: bool = False) -> dict[str, Any]:
    """Every metric of ``channel`` over ``[t0, t1]`` s (see the module docstring); JSON-able.

    ``decay`` adds the free-decay frequency/damping estimates, ``psd`` the Welch PSD (``f <= PSD_FMAX``),
    ``fatigue`` the damage-equivalent loads (:func:`harness.verify.fatigue.del_metrics`).
    """
    m = channel_metrics(result, ref, channel, window=(t0, t1))
    a, b = align([result, ref], [channel])
    a, b = a.window(t0, t1), b.window(t0, t1)
    x, r, dt = a[channel], b[channel], a.dt
    mean_ref = float(np.mean(r))
    m["mean"] = float(np.mean(x))
    m["ref_mean"] = mean_ref
    m["mean_rel_error"] = (m["mean"] - mean_ref) / abs(mean_ref) if mean_ref != 0 else math.nan
    enough = x.size >= 16 and dt > 0
    try:
        m["peaks"] = _peaks(x, r, dt) if enough else []
    except KanewtError:
        m["peaks"] = []
    m["dominant_peak_rel_error"] = m["peaks"][0]["freq_rel_error"] if m["peaks"] else math.nan
    if decay:
        f0 = m["peaks"][0]["ref_freq_hz"] if m["peaks"] else math.nan
        m.update(_decay(a.time, x, r, f0, dt) if enough else {"decay_note": "too few samples"})
    if fatigue:
        m.update(del_metrics(x, r, a.time, channel))
    if psd and enough:
        f, px = welch_psd(x, dt)
        _, pr = welch_psd(r, dt)
        keep = f <= PSD_FMAX
        m["psd"] = {"f_hz": f[keep].tolist(), "psd": px[keep].tolist(), "ref_psd": pr[keep].tolist(),
                    "units": f"{ref.units[channel]}^2/Hz"}
    return m


# ============================================================================ outcomes
@dataclass
class Outcome:
    """One evaluated check: ``status`` is ``"pass"``, ``"fail"``, ``"skip"`` or ``"info"`` (no tolerance)."""

    backend: str
    case: str
    channel: str
    metric: str
    window: str
    value: float
    bound: str
    status: str
    note: str = ""
    golden: float | None = None

    def to_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in ("backend", "case", "channel", "metric", "window", "value", "bound",
                                           "status", "note")}
        if self.golden is not None:
            d["golden"] = self.golden
        return d

    def describe(self) -> str:
        """One line naming case, channel, metric, value and tolerance (used by the gates' messages)."""
        txt = (f"{self.backend} on {self.case}: {self.channel} {self.metric} over {self.window} = "
               f"{self.value:.6g} (tolerance {self.bound})")
        return txt + (f" [{self.note}]" if self.note else "")

    @property
    def check_id(self) -> str:
        return f"{self.channel}|{self.metric}|{self.window}"


@dataclass
class Comparison:
    """The comparison of one result with the reference on one case."""

    backend: str
    case: str
    provenance: dict[str, Any]
    record: tuple[float, float]
    window: tuple[float, float]
    metrics: dict[str, dict[str, dict[str, Any]]]
    outcomes: list[Outcome] = field(default_factory=list)
    #: Damage-equivalent loads over ``window`` (:func:`harness.verify.fatigue.del_table` rows).
    fatigue: list[dict[str, Any]] = field(default_factory=list)

    @property
    def checks(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.status in ("pass", "fail", "skip")]

    @property
    def failures(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.status == "fail"]

    def counts(self) -> dict[str, int]:
        out = {"pass": 0, "fail": 0, "skip": 0}
        for o in self.checks:
            out[o.status] += 1
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"backend": self.backend, "case": self.case, "provenance": self.provenance,
                "record_s": list(self.record), "window_s": list(self.window), "counts": self.counts(),
                "outcomes": [o.to_dict() for o in self.outcomes], "metrics": self.metrics,
                "fatigue": self.fatigue}


def _provenance(result: Result) -> dict[str, Any]:
    meta = result.metadata
    prov = {k: meta[k] for k in PROVENANCE_KEYS if k in meta}
    if "case_settings" in meta:
        prov["case_settings"] = meta["case_settings"]
    src = meta.get("source")
    if isinstance(src, dict) and src.get("path"):
        prov["file"] = str(src["path"])
    return prov


def _ref_ranges(ref: Result) -> dict[str, float]:
    return {n: float(np.max(v) - np.min(v)) for n, v in ref.channels.items()}


def compare(result: Result, ref: Result, *, case: str, backend: str | None = None,
            tolerances: Tolerances | None = None, channels: Sequence[str] | None = None,
            window: tuple[float, float] | None = None, psd: bool = False,
            info_channels: Sequence[str] | None = None) -> Comparison:
    """Compare ``result`` with ``ref`` on ``case``: informational metrics plus every declared check.

    Args:
        result: the result under test; ``backend`` defaults to ``result.metadata["backend"]``.
        ref: the OpenFAST reference (:func:`harness.results.reference.load_reference`).
        case: case name, selects the tolerances.
        tolerances: parsed tolerance file (default :func:`harness.verify.tolerances.load_tolerances`).
        channels: channels of the informational metrics (default: the paper channels); also restricts
            the checks to these channels when given.
        window: ``(t0, t1)`` s. Informational metrics are taken over it (default: the whole overlap);
            with a window only the checks declared for exactly that window are evaluated.
        psd: store the Welch PSD of the informational channels.
        info_channels: informational channels without restricting the checks (overrides ``channels``
            for the informational metrics only).

    Raises:
        CompareError: a requested channel is missing or units differ, or the records do not overlap.
    """
    tol = tolerances or load_tolerances()
    ct: CaseTolerances = tol.case(case)
    name = backend or str(result.metadata.get("backend") or "result")
    if info_channels is not None:
        info = list(info_channels)
    elif channels:
        info = list(channels)
    else:
        info = [c for c in tol.paper_channels if c in ref.channels]
    check_compatible([result, ref], info)
    start, end = max(result.time[0], ref.time[0]), min(result.time[-1], ref.time[-1])
    start, end = float(start), float(end)
    if window is not None:
        w0, w1 = float(window[0]), float(window[1])
        if not (start - 1e-9 <= w0 < w1 <= end + 1e-9):
            raise CompareError(f"window {w0:g}:{w1:g} s is not inside the compared record "
                               f"[{start:g}, {end:g}] s")
    else:
        w0, w1 = start, end
    decay = ct.kind == "free_decay"  # decay metrics for the informational channels
    cache: dict[tuple[str, str], dict[str, Any]] = {}

    def metrics_of(ch: str, t0: float, t1: float, with_psd: bool = False, with_decay: bool = False,
                   with_del: bool = False) -> dict[str, Any]:
        key = (ch, window_label(t0, t1))
        m = cache.get(key)
        if (m is None or (with_decay and "decay_zeta" not in m) or (with_psd and "psd" not in m)
                or (with_del and "del_rel_error" not in m)):
            cache[key] = m = window_metrics(result, ref, ch, t0, t1, decay=with_decay, psd=with_psd,
                                            fatigue=with_del)
        return m

    outcomes: list[Outcome] = []
    for ch in info:
        m = metrics_of(ch, w0, w1, with_psd=psd, with_decay=decay)
        for metric in INFO_METRICS + (DECAY_METRICS if decay else ()):
            outcomes.append(Outcome(name, case, ch, metric, window_label(w0, w1), float(m[metric]), "-",
                                    "info"))
    checked = _evaluate_checks(ct.checks_for(name), result, ref, name, case, (start, end), metrics_of,
                               restrict=set(channels) if channels else None,
                               only_window=(w0, w1) if window is not None else None)
    fatigue = del_table(result, ref, window=(w0, w1))
    for row in fatigue:
        outcomes.append(Outcome(name, case, row["channel"], "del_rel_error", window_label(w0, w1),
                                float(row["del_rel_error"]), "-", "info", f"m = {row['wohler_m']:g}"))
    metrics: dict[str, dict[str, dict[str, Any]]] = {}
    for (ch, label), m in cache.items():
        metrics.setdefault(label, {})[ch] = m
    return Comparison(backend=name, case=case, provenance=_provenance(result), record=(start, end),
                      window=(w0, w1), metrics=metrics, outcomes=checked + outcomes, fatigue=fatigue)


def _evaluate_checks(checks: Sequence[Check], result: Result, ref: Result, backend: str, case: str,
                     record: tuple[float, float], metrics_of: Any, restrict: set[str] | None,
                     only_window: tuple[float, float] | None) -> list[Outcome]:
    ranges = _ref_ranges(ref)
    out: list[Outcome] = []
    seen: dict[tuple[str, str, str], str] = {}
    for chk in checks:
        resolved = chk.window.resolve(*record)
        for ch in chk.resolve_channels(ref.names, ranges):
            if restrict is not None and ch not in restrict:
                continue
            if isinstance(resolved, str):
                if only_window is None:
                    out.append(Outcome(backend, case, ch, chk.metric, str(chk.window), math.nan,
                                       chk.bound_text, "skip", resolved))
                continue
            t0, t1 = resolved
            if only_window is not None and max(abs(t0 - only_window[0]), abs(t1 - only_window[1])) > 1e-6:
                continue
            label = window_label(t0, t1)
            ident = (ch, chk.metric, label)
            if ident in seen:
                raise CompareError(f"{case}: {ch} {chk.metric} over {label} s has two tolerances "
                                   f"({seen[ident]} and {chk.origin}) for {backend}")
            seen[ident] = chk.origin
            missing = [src for src, r in (("result", result), ("reference", ref)) if ch not in r.channels]
            if missing:
                out.append(Outcome(backend, case, ch, chk.metric, label, math.nan, chk.bound_text, "fail",
                                   f"channel missing in the {' and '.join(missing)}"))
                continue
            if result.units[ch] != ref.units[ch]:
                raise CompareError(f"cannot compare: units of {ch} differ: {result.units[ch]} in the result "
                                   f"vs {ref.units[ch]} in the reference")
            m = metrics_of(ch, t0, t1, with_decay=chk.metric.startswith("decay_"),
                           with_del=chk.metric in FATIGUE_METRICS)
            value = float(m[chk.metric])
            note = chk.note or m.get("decay_note" if chk.metric.startswith("decay_") else "del_note", "")
            if not math.isfinite(value) and not note:
                note = "metric not computable"
            out.append(Outcome(backend, case, ch, chk.metric, label, value, chk.bound_text,
                               "pass" if chk.passes(value) else "fail", note))
    return out


# ============================================================================ documents and tables
def jsonable(x: Any) -> Any:
    """Replace non-finite floats by None (strict JSON) recursively."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return jsonable(x.item())
    return x


def comparison_document(comparisons: Sequence[Comparison], ref: Result, case: str,
                        drift: Sequence[Outcome] = ()) -> dict[str, Any]:
    """The JSON document ``kanewt compare`` writes (non-finite numbers as ``null``)."""
    counts = {"pass": 0, "fail": 0, "skip": 0}
    for c in comparisons:
        for k, v in c.counts().items():
            counts[k] += v
    for o in drift:
        counts[o.status] = counts.get(o.status, 0) + 1
    doc = {"format": COMPARE_FORMAT, "case": case,
           "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
           "reference": {k: ref.metadata.get(k) for k in ("backend", "case", "description", "source_sha256",
                                                          "reference_source", "openfast_version", "deck_sha256")},
           "counts": counts, "comparisons": [c.to_dict() for c in comparisons],
           "drift": [o.to_dict() for o in drift]}
    return jsonable(doc)


def _fmt(v: float) -> str:
    if not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return f"{v:.4g}" if v == 0 or 1e-3 <= abs(v) < 1e4 else f"{v:.3e}"


def format_table(outcomes: Sequence[Outcome]) -> str:
    """Fixed-width text table: backend, channel, metric, window, value, tolerance, status, note."""
    head = ("backend", "channel", "metric", "window (s)", "value", "tolerance", "status")
    rows = [(o.backend, o.channel, o.metric, o.window, _fmt(o.value), o.bound,
             o.status.upper() if o.status in ("pass", "fail") else o.status) for o in outcomes]
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    for o, r in zip(outcomes, rows, strict=True):
        line = "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True))
        lines.append(line + (f"  {o.note}" if o.note else ""))
    return "\n".join(line.rstrip() for line in lines)
