"""Report sections fed by files other issues produce: derivation cost, loss of dynamics (runtime:
:mod:`harness.report.runtime`).

Each loader returns ``None`` when its file does not exist (the section then says "not yet measured" /
"not yet produced") and raises :class:`ReportInputError` naming the file and entry when it is malformed.

* ``<reports>/derivation_cost.json`` (written by :mod:`harness.studies.derivation_cost`): a list of run
  records, or ``{"runs": [...]}``, each with ``method`` (str), ``dofs`` (list of DOF names or a label),
  ``n_dof`` (int), ``derive_time_s`` (or ``derive_s``), ``ops_raw``, ``ops_cse`` (numbers, ``null`` or
  absent if not reached) and ``status`` (``"ok"``, ``"timeout"``, ``"skipped"``, ...).
* ``<reports>/loss_of_dynamics.json``: the reduced-vs-full-vs-OpenFAST study of
  :mod:`harness.studies.loss_of_dynamics` (``"schema": "kanewt-loss-of-dynamics-1"``: models, NRMSE table, the
  paper's claim, ablations, findings), or generic rows ``{"cases": {CASE: {"note": str, "rows": [ROW]}}}``
  / a list of rows with a ``case`` key, a row being a flat object shown as one table line.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from harness.errors import KanewtError
from harness.report.figures import derivation_cost_figure
from harness.report.html import esc, img, table

__all__ = [
    "LOSS_SCHEMA",
    "ReportInputError",
    "DERIVATION_KEYS",
    "load_derivation_cost",
    "derivation_cost_html",
    "load_loss_of_dynamics",
    "loss_of_dynamics_html",
]

#: Keys every derivation-cost record carries.
DERIVATION_KEYS = ("method", "dofs", "n_dof", "derive_time_s", "ops_raw", "ops_cse", "status")


class ReportInputError(KanewtError):
    """A file feeding a report section is malformed."""


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ReportInputError(f"{path}:{exc.lineno}: invalid JSON: {exc.msg}") from None
    except OSError as exc:
        raise ReportInputError(f"{path}: cannot read: {exc}") from None


# ============================================================================ derivation cost
def load_derivation_cost(path: Path) -> list[dict[str, Any]] | None:
    """The derivation-cost records in ``path`` (``None`` if the file does not exist).

    Accepts a list of records or ``{"runs": [...], ...}`` (:mod:`harness.studies.derivation_cost`). Required
    per record: ``method``, ``n_dof`` (int) and ``status``; ``dofs``, ``derive_time_s`` (alias
    ``derive_s``), ``ops_raw`` and ``ops_cse`` are numbers or ``null``/absent where the run did not get
    that far (timeout, skipped).
    """
    if not path.is_file():
        return None
    doc = _read_json(path)
    runs = doc.get("runs") if isinstance(doc, dict) else doc
    if not isinstance(runs, list):
        raise ReportInputError(f"{path}: expected a list of run records or {{\"runs\": [...]}}")
    out = []
    for i, raw in enumerate(runs):
        if not isinstance(raw, dict):
            raise ReportInputError(f"{path}: run {i} is not an object")
        rec = dict(raw)
        if "derive_time_s" not in rec and "derive_s" in rec:
            rec["derive_time_s"] = rec["derive_s"]
        missing = [k for k in ("method", "n_dof", "status") if k not in rec]
        if missing:
            raise ReportInputError(f"{path}: run {i} lacks key(s) {', '.join(missing)}")
        if not isinstance(rec["n_dof"], int) or isinstance(rec["n_dof"], bool):
            raise ReportInputError(f"{path}: run {i}: 'n_dof' must be an integer, found {rec['n_dof']!r}")
        for k in ("derive_time_s", "ops_raw", "ops_cse"):
            v = rec.setdefault(k, None)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int | float)):
                raise ReportInputError(f"{path}: run {i}: '{k}' must be a number or null, found {v!r}")
        rec.setdefault("dofs", rec.get("dof_set", ""))
        out.append(rec)
    return out


def derivation_cost_html(records: list[dict[str, Any]] | None, path: Path) -> str:
    """Table (and figure) of the symbolic derivation cost, or a "not yet measured" note."""
    if records is None:
        return f'<p class="note">Derivation cost: not yet measured (no {esc(path.name)}).</p>'
    if not records:
        return f'<p class="note">{esc(path.name)} holds no runs.</p>'
    rows = sorted(records, key=lambda r: (r["n_dof"], str(r["method"])))
    headers = ["method", "DOF set", "n_dof", "derive time (s)", "ops raw", "ops after CSE", "CSE ratio",
               "status", "note"]

    def dofs(r: dict[str, Any]) -> str:
        d = r.get("dof_set") or r["dofs"]
        return d if isinstance(d, str) else ", ".join(map(str, d))

    def ratio(r: dict[str, Any]) -> float | None:
        return r["ops_cse"] / r["ops_raw"] if r["ops_raw"] and r["ops_cse"] is not None else None

    def note(r: dict[str, Any]) -> str:
        bits = [str(r[k]) for k in ("stage", "reason") if r.get(k)]
        return "; ".join(bits)[:200]

    body = table(headers, [[str(r["method"]), dofs(r), r["n_dof"], r["derive_time_s"], r["ops_raw"],
                            r["ops_cse"], ratio(r), str(r["status"]), note(r)] for r in rows],
                 ["pass" if r["status"] == "ok" else "skip" for r in rows])
    fig = derivation_cost_figure(rows)
    if fig:
        body += img(fig, "derivation cost", "Symbolic derivation time and operation count against the number "
                    "of DOFs (log scale), per method.")
    return body


# ============================================================================ loss of dynamics
LOSS_SCHEMA = "kanewt-loss-of-dynamics-1"


def load_loss_of_dynamics(path: Path, case: str) -> dict[str, Any] | None:
    """The loss-of-dynamics document in ``path`` if it is about ``case`` (``None`` without a file).

    Two layouts are accepted: the study of :mod:`harness.studies.loss_of_dynamics` (``"schema":
    "kanewt-loss-of-dynamics-1"``, one case, with ``models``, ``nrmse``, ``claim``, ``ablations``,
    ``mechanism``), or generic rows ``{"cases": {CASE: {"note", "rows": [flat objects]}}}`` / a list of
    flat rows with a ``case`` key. Returns ``{"kind": "study", "doc": ...}`` or
    ``{"kind": "rows", "rows": [...], "note": str}`` (empty rows when the file is about other cases).
    """
    if not path.is_file():
        return None
    doc = _read_json(path)
    if isinstance(doc, dict) and doc.get("schema") == LOSS_SCHEMA:
        if doc.get("case") != case:
            return {"kind": "rows", "rows": [], "note": f"the study is about {doc.get('case')}"}
        for key in ("models", "nrmse"):
            if not isinstance(doc.get(key), dict):
                raise ReportInputError(f"{path}: '{key}' must be an object")
        return {"kind": "study", "doc": doc}
    note = ""
    if isinstance(doc, dict) and isinstance(doc.get("cases"), dict):
        entry = doc["cases"].get(case)
        if entry is None:
            return {"kind": "rows", "rows": [], "note": ""}
        if not isinstance(entry, dict) or not isinstance(entry.get("rows", []), list):
            raise ReportInputError(f"{path}: cases.{case} must be an object with a 'rows' list")
        rows, note = entry.get("rows", []), str(entry.get("note", ""))
    elif isinstance(doc, list):
        rows = [r for r in doc if isinstance(r, dict) and r.get("case", case) == case]
    else:
        raise ReportInputError(f"{path}: expected the loss-of-dynamics study, {{\"cases\": {{...}}}} or a "
                               "list of rows")
    for i, r in enumerate(rows):
        if not isinstance(r, dict) or any(isinstance(v, dict | list) for v in r.values()):
            raise ReportInputError(f"{path}: {case} row {i} must be a flat object")
    return {"kind": "rows", "rows": rows, "note": note}


def _flat(v: Any) -> Any:
    return json.dumps(v, default=str) if isinstance(v, dict | list) else v


def _study_html(doc: dict[str, Any]) -> str:
    parts = [f"<p>Case {esc(doc.get('case'))}, window {esc(doc.get('window_s'))} s, created "
             f"{esc(doc.get('created', ''))} (kanewt {esc(doc.get('kanewt_version', '?'))}).</p>"]
    models = doc.get("models") or {}
    rows = []
    for key, m in models.items():
        ss = (m or {}).get("ttdspss") or {}
        damp = ss.get("damping") or {}
        rows.append([key, m.get("label"), m.get("change"), m.get("wall_time_s"), ss.get("mean_m"),
                     ss.get("std_m"), ss.get("dominant_freq_hz"), damp.get("zeta_fit"), damp.get("zeta_logdec"),
                     ss.get("note")])
    parts.append("<h3>Models (TTDspSS side-to-side metrics)</h3>")
    parts.append(table(["model", "label", "change", "wall (s)", "mean (m)", "std (m)", "dominant f (Hz)",
                        "zeta fit", "zeta logdec", "note"], rows))
    nr = doc.get("nrmse") or {}
    channels = list(doc.get("paper_channels") or sorted({c for v in nr.values() if isinstance(v, dict)
                                                          for c in v}))
    if nr:
        parts.append("<h3>NRMSE of the paper channels</h3>")
        parts.append(table(["channel", *nr], [[c, *((nr[k] or {}).get(c) for k in nr)] for c in channels]))
    claim = doc.get("claim")
    if isinstance(claim, dict):
        holds = claim.get("holds")
        parts.append("<h3>The paper's claim</h3>")
        parts.append(table(["quantity", "value"], [[k, _flat(v)] for k, v in claim.items()],
                           ["pass" if holds else "fail"] * len(claim) if holds is not None else None))
    abl = doc.get("ablations") or []
    if abl:
        parts.append("<h3>Ablations of the full model (one reduced-model assumption at a time)</h3>")
        parts.append(table(["key", "label", "change", "mean rel.", "freq rel.", "zeta rel.", "wall (s)"],
                           [[a.get("key"), a.get("label"), a.get("change"), (a.get("delta") or {}).get("mean_rel"),
                             (a.get("delta") or {}).get("freq_rel"), (a.get("delta") or {}).get("zeta_rel"),
                             a.get("wall_time_s")] for a in abl]))
    findings = (doc.get("mechanism") or {}).get("findings") or []
    if findings:
        parts.append("<h3>Findings</h3><ul>" + "".join(f"<li>{esc(f)}</li>" for f in findings) + "</ul>")
    return "".join(parts)


def loss_of_dynamics_html(loaded: dict[str, Any] | None, path: Path) -> str:
    if loaded is None:
        return (f'<p class="note">Loss of dynamics (reduced model vs full model vs OpenFAST): not yet '
                f"produced (no {esc(path.name)}).</p>")
    if loaded["kind"] == "study":
        return _study_html(loaded["doc"])
    rows, note = loaded["rows"], loaded["note"]
    if not rows:
        return f'<p class="note">{esc(path.name)} has no results for this case{esc("; " + note if note else "")}.</p>'
    cols: list[str] = []
    for r in rows:
        cols.extend(k for k in r if k not in cols and k != "case")
    body = table(cols, [[r.get(c) for c in cols] for r in rows])
    return body + (f"<p>{esc(note)}</p>" if note else "")
