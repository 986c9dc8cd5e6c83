"""Building the per-case reports (``reports/<case>/index.html``, ``summary.md``, ``metrics.json``).

A case report shows, for each paper channel (``[paper]`` in ``reference/tolerances.toml``: OoPDefl1,
IPDefl1, TTDspFA, TTDspSS, NacYaw, LSSTipVxa), the time history of every backend over the OpenFAST
reference and its spectra (one row per channel, time left, spectrum right: the layout of the paper's
Figs 6-11; Welch PSDs for turbulent records, plus the controller channels, the wind-step response and the
damage-equivalent loads where a case has them: :mod:`harness.report.unsteady`); the metrics table coloured by
pass/fail (:mod:`harness.verify.compare`), drift against the golden metrics, free-decay frequency and damping,
runtimes (a ratio to OpenFAST only from a ``kanewt bench`` run on this machine,
:mod:`harness.report.runtime`), the symbolic derivation cost,
the loss-of-dynamics comparison when its results exist, and the provenance of every result. Everything is
embedded: the page has no external resources. The index page is :mod:`harness.report.index`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.paths import REFERENCE_DIR
from harness.report import html as H
from harness.report.index import REPORT_FORMAT, build_index, git_commit, now_utc, read_case_summary, summary_md
from harness.report.runtime import runtime_html
from harness.report.sections import (
    derivation_cost_html,
    load_derivation_cost,
    load_loss_of_dynamics,
    loss_of_dynamics_html,
)
from harness.report.unsteady import CaseFeatures, case_features, fatigue_html, figures_html, settings_of, step_html
from harness.results import Result, kanewt_version
from harness.results.library import load_reference
from harness.verify.compare import (
    CompareError,
    Comparison,
    Outcome,
    compare,
    comparison_document,
)
from harness.verify.golden import drift_outcomes
from harness.verify.tolerances import Tolerances, load_tolerances

__all__ = ["REPORT_FORMAT", "Entry", "CaseReport", "build_case_report", "build_index", "read_case_summary"]


@dataclass
class Entry:
    """One backend in a report: its result, or why there is none (store record / message)."""

    backend: str
    result: Result | None
    status: str = "ok"  # ok | failed | unsupported | missing
    message: str = ""
    record: dict[str, Any] | None = None


@dataclass
class CaseReport:
    """What :func:`build_case_report` wrote and found."""

    case: str
    folder: Path
    counts: dict[str, int]
    drift_counts: dict[str, int]
    entries: list[dict[str, Any]] = field(default_factory=list)

    @property
    def index(self) -> Path:
        return self.folder / "index.html"

    @property
    def failed(self) -> bool:
        return self.counts.get("fail", 0) > 0 or self.drift_counts.get("fail", 0) > 0 or any(
            e["status"] == "failed" for e in self.entries)


def _tmax(result: Result) -> float:
    sim = (result.metadata.get("case_settings") or {}).get("sim") or {}
    return float(sim.get("tmax", result.time[-1]))


def _counts(outcomes: Sequence[Outcome]) -> dict[str, int]:
    out = {"pass": 0, "fail": 0, "skip": 0}
    for o in outcomes:
        if o.status in out:
            out[o.status] += 1
    return out


# ============================================================================ sections
def _summary_html(entries: Sequence[Entry], comps: dict[str, Comparison],
                  drift: dict[str, list[Outcome] | str], errors: dict[str, str]) -> str:
    rows, classes = [], []
    for e in entries:
        comp = comps.get(e.backend)
        c = comp.counts() if comp else {"pass": 0, "fail": 0, "skip": 0}
        d = drift.get(e.backend)
        if isinstance(d, list):
            dc = _counts(d)
            drift_txt = f"{dc['pass']} pass, {dc['fail']} fail"
        else:
            drift_txt = "not gated" if d is None else "no golden"
        status = e.status if e.backend not in errors else "failed"
        note = errors.get(e.backend) or e.message
        record = f"{comp.record[0]:g}..{comp.record[1]:g} s" if comp else "-"
        rows.append([e.backend, status, c["pass"], c["fail"], c["skip"], drift_txt, record, note])
        failed = status == "failed" or c["fail"] > 0 or (isinstance(d, list) and _counts(d)["fail"] > 0)
        classes.append("fail" if failed else ("pass" if status == "ok" else "skip"))
    return H.table(["backend", "run", "checks passed", "failed", "skipped", "drift vs golden", "record",
                    "note"], rows, classes)


def _checks_html(comps: dict[str, Comparison], drift: dict[str, list[Outcome] | str]) -> str:
    checks = [o for c in comps.values() for o in c.checks]
    parts = []
    if checks:
        order = {"fail": 0, "pass": 1, "skip": 2}
        checks.sort(key=lambda o: (order.get(o.status, 3), o.backend))
        parts.append(H.table(["backend", "channel", "metric", "window (s)", "value", "tolerance", "status",
                              "note"],
                             [[o.backend, o.channel, o.metric, o.window, o.value, o.bound, o.status.upper(),
                               o.note] for o in checks], [o.status for o in checks], table_id="checks"))
    else:
        parts.append('<p class="note">No tolerances declared for these backends on this case.</p>')
    dr = [o for d in drift.values() if isinstance(d, list) for o in d]
    notes = [f"{b}: {d}" for b, d in drift.items() if isinstance(d, str)]
    parts.append("<h3>Drift against the golden metrics (reference/golden)</h3>")
    if dr:
        bad = [o for o in dr if o.status == "fail"]
        parts.append(f"<p>{len(dr) - len(bad)} of {len(dr)} within the drift tolerance.</p>")
        shown = bad + [o for o in dr if o.status != "fail"][: max(0, 12 - len(bad))]
        parts.append(H.table(["backend", "channel", "metric", "window (s)", "golden", "delta", "tolerance",
                              "status", "note"],
                             [[o.backend, o.channel, o.metric, o.window, o.golden, o.value, o.bound,
                               o.status.upper(), o.note] for o in shown], [o.status for o in shown]))
        if len(shown) < len(dr):
            parts.append(f'<p class="note">{len(dr) - len(shown)} further passing rows in metrics.json.</p>')
    for n in notes:
        parts.append(f'<p class="note">{H.esc(n)}</p>')
    return "".join(parts)


def _info_html(comps: dict[str, Comparison]) -> str:
    rows = []
    for comp in comps.values():
        label = f"{comp.window[0]:g}:{comp.window[1]:g}"
        for ch, m in comp.metrics.get(label, {}).items():
            if "nrmse" not in m:
                continue
            rows.append([comp.backend, ch, m["units"], m["nrmse"], m["max_abs_error"], m["mean_error"],
                         m["std_error"], m["correlation"], m["mean_rel_error"],
                         m["peaks"][0]["ref_freq_hz"] if m.get("peaks") else None,
                         m["dominant_peak_rel_error"]])
    if not rows:
        return ""
    return ("<h3>All metrics over the whole compared record</h3>" +
            H.table(["backend", "channel", "unit", "NRMSE", "max |e|", "mean e", "std e", "correlation",
                     "mean rel. error", "ref. peak (Hz)", "peak freq. rel. error"], rows,
                    ["info"] * len(rows)))


def _decay_html(comps: dict[str, Comparison]) -> str:
    rows = []
    for comp in comps.values():
        label = f"{comp.window[0]:g}:{comp.window[1]:g}"
        for ch, m in comp.metrics.get(label, {}).items():
            if "decay_zeta" not in m:
                continue
            rows.append([comp.backend, ch, m["ref_decay_freq_hz"], m["decay_freq_hz"],
                         m["decay_freq_rel_error"], _pct(m["ref_decay_zeta"]), _pct(m["decay_zeta"]),
                         _pct(m["decay_zeta_error"]), _pct(m["ref_decay_zeta_fit"]),
                         _pct(m["decay_zeta_fit"]), m.get("decay_note", "")])
    if not rows:
        return ""
    return ("<p>Logarithmic decrement of each channel band-passed to 0.7-1.4 times its largest reference "
            "peak (2 periods trimmed at each end); damping ratios in % of critical, also from a fitted "
            "damped sinusoid.</p>" +
            H.table(["backend", "channel", "f ref (Hz)", "f (Hz)", "f rel. error", "zeta ref (%)", "zeta (%)",
                     "zeta error (%)", "zeta ref fit (%)", "zeta fit (%)", "note"], rows))


def _pct(v: Any) -> Any:
    return v * 100.0 if isinstance(v, int | float) and math.isfinite(v) else v


def _provenance_html(ref: Result, entries: Sequence[Entry], comps: dict[str, Comparison]) -> str:
    keys = ("backend_version", "kanewt_version", "git_commit", "spec_hash", "spec_name", "integrator",
            "coupling", "created", "wall_time_s", "store_key", "file")
    provs = []
    for e in entries:
        prov = comps[e.backend].provenance if e.backend in comps else (
            {k: e.result.metadata.get(k) for k in keys} if e.result is not None else {})
        provs.append(dict(prov, run=e.status))
    body = H.table(["", *(e.backend for e in entries)],
                   [[k, *(p.get(k) for p in provs)] for k in ("run", *keys)])
    made_by = f"OpenFAST {ref.metadata.get('openfast_version') or 'v5.0.0'}"
    source = ref.metadata.get("reference_source", "reference/openfast")
    body += H.table(["reference", "description", "source SHA-256 / deck SHA-256"],
                    [[f"{made_by}: {source}", ref.metadata.get("description", ""),
                      ref.metadata.get("source_sha256") or ref.metadata.get("deck_sha256", "")]])
    settings = next((c.provenance.get("case_settings") for c in comps.values()
                     if c.provenance.get("case_settings")), None)
    if settings is not None:
        body += "<h3>Case settings of the runs</h3>" + H.pre_json(settings)
    errors = [(e.backend, e.record) for e in entries if e.record and e.record.get("error")]
    for backend, rec in errors:
        body += f"<h3>{H.esc(backend)}: {H.esc(rec['status'])}</h3>" + H.pre_json(rec["error"])
    return body


# ============================================================================ main entry points
def _compare_entries(case: str, entries: Sequence[Entry], ref: Result, tol: Tolerances, info: Sequence[str],
                     golden_folder: Path | None
                     ) -> tuple[dict[str, Comparison], dict[str, list[Outcome] | str], dict[str, str]]:
    """Compare every entry with a result; drift against the golden metrics; errors by backend."""
    comps: dict[str, Comparison] = {}
    drift: dict[str, list[Outcome] | str] = {}
    errors: dict[str, str] = {}
    for e in entries:
        if e.result is None:
            continue
        try:
            comps[e.backend] = compare(e.result, ref, case=case, backend=e.backend, tolerances=tol,
                                       info_channels=[c for c in info if c in e.result.channels])
        except CompareError as exc:
            errors[e.backend] = str(exc)
            continue
        drift[e.backend] = drift_outcomes(comps[e.backend], e.result, tol, golden_folder)
    return comps, drift, errors


def _body(case: str, entries: Sequence[Entry], ref: Result, tol: Tolerances, features: CaseFeatures,
          comps: dict[str, Comparison], drift: dict[str, list[Outcome] | str], errors: dict[str, str],
          runs: Sequence[dict[str, Any]], out_root: Path) -> tuple[str, list[tuple[str, str]]]:
    """The page body (every section) and its navigation links."""
    results = [(e.backend, e.result) for e in entries if e.result is not None]
    body = H.section("summary", "Summary", _summary_html(entries, comps, drift, errors))
    body += H.section("figures", "Time histories and spectra", figures_html(case, ref, results, tol, features))
    nav = [("summary", "Summary"), ("figures", "Figures")]
    if features.uniform_wind:
        body += H.section("step", "Wind-step response", step_html(ref, results))
        nav.append(("step", "Step response"))
    if features.shows_fatigue:
        body += H.section("fatigue", "Damage-equivalent loads", fatigue_html(comps))
        nav.append(("fatigue", "DEL"))
    body += H.section("metrics", "Metrics and tolerances", _checks_html(comps, drift) + _info_html(comps))
    nav.append(("metrics", "Metrics"))
    if features.free_decay:
        body += H.section("modal", "Free-decay frequency and damping", _decay_html(comps))
        nav.append(("modal", "Frequency and damping"))
    cost_path = out_root / "derivation_cost.json"
    if not cost_path.is_file():  # the measured table stored with the project (harness.studies.derivation_cost)
        cost_path = REFERENCE_DIR / "derivation" / "derivation_cost.json"
    lod_path = out_root / "loss_of_dynamics.json"
    body += H.section("runtime", "Runtime", runtime_html(case, runs, tol, out_root / "bench"))
    body += H.section("derivation", "Derivation cost",
                      derivation_cost_html(load_derivation_cost(cost_path), cost_path))
    body += H.section("loss", "Loss of dynamics",
                      loss_of_dynamics_html(load_loss_of_dynamics(lod_path, case), lod_path))
    body += H.section("provenance", "Provenance", _provenance_html(ref, entries, comps))
    nav += [("runtime", "Runtime"), ("derivation", "Derivation cost"), ("loss", "Loss of dynamics"),
            ("provenance", "Provenance")]
    return body, nav


def build_case_report(case: str, entries: Sequence[Entry], out_root: Path, *,
                      tolerances: Tolerances | None = None, ref: Result | None = None,
                      golden_folder: Path | None = None, settings: Mapping[str, Any] | None = None,
                      echo: Callable[[str], None] | None = None) -> CaseReport:
    """Write ``out_root/<case>/{index.html, summary.md, metrics.json}`` for ``entries`` on ``case``.

    ``settings`` is the case in file form (:meth:`harness.spec.cases.Case.to_dict`; default: a result's
    ``case_settings`` or the reference's ``case.json``): its ``[wind] type`` and ``[control]`` select the
    turbulence, controller and wind-step sections (:func:`harness.report.unsteady.case_features`).
    Side inputs are read from ``out_root``: ``derivation_cost.json``, ``loss_of_dynamics.json`` and
    ``bench/`` (``kanewt bench`` results).
    """
    tol = tolerances or load_tolerances()
    ref = ref if ref is not None else load_reference(case)  # the embedded turbine's reference of that name
    folder = out_root / case
    folder.mkdir(parents=True, exist_ok=True)
    features = case_features(tol.case(case).kind,
                             settings_of(ref, [e.result for e in entries if e.result is not None], settings))
    info = [c for c in features.info_channels(tol.paper_channels) if c in ref.channels]
    comps, drift, errors = _compare_entries(case, entries, ref, tol, info, golden_folder)
    counts = _counts([o for c in comps.values() for o in c.checks])
    d_counts = _counts([o for d in drift.values() if isinstance(d, list) for o in d])
    runs = [{"backend": b, "wall_time_s": c.provenance.get("wall_time_s"),
             "tmax": _tmax(next(e.result for e in entries if e.backend == b and e.result is not None))}
            for b, c in comps.items()]
    overall = "fail" if counts["fail"] or d_counts["fail"] or errors else ("pass" if comps else "skip")
    head = (f"<p>{H.badge(overall, overall.upper())} {counts['pass']} checks passed, "
            f"{counts['fail']} failed, {counts['skip']} skipped; drift {d_counts['pass']} passed, "
            f"{d_counts['fail']} failed. Generated {H.esc(now_utc())} by kanewt {H.esc(kanewt_version())} "
            f"(commit {H.esc(git_commit())}); tolerances: {H.esc(Path(tol.path).name)}.</p>")
    body, nav = _body(case, entries, ref, tol, features, comps, drift, errors, runs, out_root)
    with atomic_write(folder / "index.html") as fh:
        fh.write(H.page(f"kanewt report: {case}", head + body, nav))

    entry_docs = [{"backend": e.backend, "status": "failed" if e.backend in errors else e.status,
                   "message": errors.get(e.backend) or e.message} for e in entries]
    all_drift = [o for d in drift.values() if isinstance(d, list) for o in d]
    doc = {"format": REPORT_FORMAT, "case": case, "generated": now_utc(), "kanewt_version": kanewt_version(),
           "git_commit": git_commit(), "tolerances": tol.path, "counts": counts, "drift_counts": d_counts,
           "entries": entry_docs, "runtime": runs,
           "compare": comparison_document(list(comps.values()), ref, case, all_drift)}
    with atomic_write(folder / "metrics.json") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    with atomic_write(folder / "summary.md") as fh:
        fh.write(summary_md(case, entry_docs, comps, counts, d_counts, runs, tol, features.shows_fatigue,
                            bench_folder=out_root / "bench"))
    if echo:
        echo(f"{case}: {counts['pass']} pass, {counts['fail']} fail, {counts['skip']} skip; "
             f"wrote {folder / 'index.html'}")
    return CaseReport(case=case, folder=folder, counts=counts, drift_counts=d_counts, entries=entry_docs)
