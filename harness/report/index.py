"""The report index page and the per-case ``summary.md`` / ``metrics.json`` helpers.

:func:`build_index` writes ``<reports>/index.html`` linking every case folder whose ``metrics.json`` has the
format :data:`REPORT_FORMAT`; :func:`summary_md` is the Markdown digest beside each case's ``index.html``.
"""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.report import html as H
from harness.report.runtime import runtime_md
from harness.results import kanewt_version
from harness.verify.compare import Comparison
from harness.verify.tolerances import Tolerances

__all__ = ["REPORT_FORMAT", "now_utc", "git_commit", "summary_md", "read_case_summary", "build_index"]

REPORT_FORMAT = "kanewt-report-1"


def now_utc() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def git_commit() -> str:
    """The checkout's commit (:func:`harness.run.runner.git_commit`)."""
    from harness.run.runner import git_commit as commit

    return commit()


def _md_row(cells: Sequence[Any]) -> str:
    text = (H.fmt(c) if not isinstance(c, str) else c.replace("|", "/") for c in cells)
    return "| " + " | ".join(text) + " |"


def summary_md(case: str, entries: Sequence[dict[str, Any]], comps: dict[str, Comparison],
               counts: dict[str, int], d_counts: dict[str, int], runs: Sequence[dict[str, Any]],
               tol: Tolerances, fatigue: bool = False, bench_folder: Path | None = None) -> str:
    """The Markdown digest of a case report: runs, checks (failures first), DELs (``fatigue``), runtimes (a
    ratio to OpenFAST only from a ``kanewt bench`` result of this machine in ``bench_folder``)."""
    lines = [f"# kanewt report: {case}", "",
             f"Generated {now_utc()} by kanewt {kanewt_version()} (commit {git_commit()}).", "",
             f"Checks: {counts['pass']} passed, {counts['fail']} failed, {counts['skip']} skipped; "
             f"drift vs golden: {d_counts['pass']} passed, {d_counts['fail']} failed.", "",
             "| backend | run | note |", "|---|---|---|"]
    lines += [_md_row([e["backend"], e["status"], e["message"] or ""]) for e in entries]
    checks = [o for c in comps.values() for o in c.checks]
    if checks:
        lines += ["", "## Checks", "",
                  "| backend | channel | metric | window (s) | value | tolerance | status |",
                  "|---|---|---|---|---|---|---|"]
        order = {"fail": 0, "pass": 1, "skip": 2}
        for o in sorted(checks, key=lambda o: (order.get(o.status, 3), o.backend)):
            lines.append(_md_row([o.backend, o.channel, o.metric, o.window, o.value, o.bound,
                                  o.status.upper()]))
    dels = [(c.backend, r) for c in comps.values() for r in c.fatigue] if fatigue else []
    if dels:
        lines += ["", "## Damage-equivalent loads", "",
                  "| backend | channel | m | DEL OpenFAST | DEL | rel. error |", "|---|---|---|---|---|---|"]
        lines += [_md_row([b, r["channel"], r["wohler_m"], r["ref_del"], r["del"], r["del_rel_error"]])
                  for b, r in dels]
    lines += runtime_md(case, runs, tol, bench_folder)
    return "\n".join(lines) + "\n"


def read_case_summary(folder: Path) -> dict[str, Any] | None:
    """The ``metrics.json`` of a case report folder, or ``None``."""
    p = folder / "metrics.json"
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    return doc if doc.get("format") == REPORT_FORMAT else None


def build_index(out_root: Path) -> Path:
    """``out_root/index.html`` linking every case report found in ``out_root``."""
    rows, classes = [], []
    for folder in sorted(p for p in out_root.iterdir() if p.is_dir()):
        doc = read_case_summary(folder)
        if doc is None or not (folder / "index.html").is_file():
            continue
        c, d = doc.get("counts", {}), doc.get("drift_counts", {})
        backends = ", ".join(f"{e['backend']} ({e['status']})" for e in doc.get("entries", []))
        link = f'<a href="{H.esc(folder.name)}/index.html">{H.esc(folder.name)}</a>'
        rows.append((link, backends, c.get("pass", 0), c.get("fail", 0), c.get("skip", 0), d.get("fail", 0),
                     doc.get("generated", "")))
        crashed = any(e["status"] == "failed" for e in doc.get("entries", []))
        bad = c.get("fail", 0) or d.get("fail", 0) or crashed
        ran = any(e["status"] == "ok" for e in doc.get("entries", []))
        classes.append("fail" if bad else ("pass" if ran else "skip"))
    head = "".join(f"<th>{h}</th>" for h in ("case", "backends", "checks passed", "failed", "skipped",
                                              "drift failures", "generated"))
    body_rows = "".join(
        f'<tr class="{cls}"><td>{r[0]}</td><td>{H.esc(r[1])}</td>' +
        "".join(f'<td class="num">{H.esc(v)}</td>' for v in r[2:6]) + f"<td>{H.esc(r[6])}</td></tr>"
        for r, cls in zip(rows, classes, strict=True))
    body = (f"<p>Generated {H.esc(now_utc())} by kanewt {H.esc(kanewt_version())} "
            f"(commit {H.esc(git_commit())}).</p>"
            f"<table><thead><tr>{head}</tr></thead><tbody>{body_rows}</tbody></table>")
    if not rows:
        body += '<p class="note">No case reports yet (kanewt report --case NAME).</p>'
    path = out_root / "index.html"
    with atomic_write(path) as fh:
        fh.write(H.page("kanewt reports", body))
    return path
