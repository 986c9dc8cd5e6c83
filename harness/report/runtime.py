"""The report's runtime section: wall times, and a ratio to OpenFAST only from a same-machine measurement.

A ratio of wall times means something only when both were measured on the same machine, under the same
load, in the same session. So the ratio to OpenFAST (``x faster = median_OpenFAST / median_backend``) is
taken only from the latest ``kanewt bench`` result of *this* machine (same fingerprint,
:func:`harness.run.machine.machine_fingerprint`; results in ``<reports>/bench``,
:mod:`harness.run.bench_results`) in which OpenFAST ran the case. Without one the section shows the stored
OpenFAST wall time of ``reference/tolerances.toml [openfast]`` with where and when it was measured
(``source``) and no ratio. The report's own runs are listed with their wall times (result provenance: a
cached result keeps the wall time, and the machine, of the run that produced it) and never divided by
anything.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.report.html import esc, table
from harness.run.bench_results import case_rows, latest_result
from harness.run.bench_suite import BenchRow, load_bench, stored_runs, summarise
from harness.run.machine import machine_fingerprint, machine_info
from harness.verify.tolerances import Tolerances

__all__ = ["SameMachine", "same_machine_bench", "runtime_html", "runtime_md", "latest_suite_run"]


@dataclass(frozen=True)
class SameMachine:
    """The latest ``kanewt bench`` result of this machine that measured the case."""

    path: Path
    doc: dict[str, Any]
    rows: list[dict[str, Any]]

    @property
    def has_openfast(self) -> bool:
        """OpenFAST ran the case in that result, so its rows carry ratios."""
        return any(r["backend"] == "openfast" for r in self.rows)

    def speedup(self, backend: str) -> float | None:
        """``median_OpenFAST / median_backend`` of ``backend`` in that result, if both were measured."""
        for r in self.rows:
            if r["backend"] == backend:
                return r.get("openfast_speedup")
        return None

    def describe(self) -> str:
        m, la = self.doc["machine"], self.doc["load_average"]
        return (f"kanewt bench {self.path.name}, {self.doc['created']}, commit {self.doc['git_commit']}, on "
                f"{m.get('hostname')} ({m.get('cpu_model')}, {m.get('usable_cores')} cores), load average before "
                f"{la.get('before')}, after {la.get('after')}")


def same_machine_bench(folder: Path, case: str, fingerprint: str | None = None) -> SameMachine | None:
    """The latest result of ``folder`` with this machine's fingerprint (or ``fingerprint``) and rows of ``case``."""
    fp = fingerprint or machine_fingerprint(machine_info())
    found = latest_result(folder, fp)
    if found is None:
        return None
    rows = case_rows(found[1], case)
    return SameMachine(found[0], found[1], rows) if rows else None


def latest_suite_run(folder: Path) -> Path | None:
    """The newest pytest-benchmark suite run (``bench-*.json``, ``kanewt bench --suite``)."""
    runs = stored_runs(folder)
    return runs[-1] if runs else None


def _stored_note(case: str, tolerances: Tolerances) -> str:
    wall = tolerances.openfast_walltime_s.get(case)
    if wall is None:
        return f"No OpenFAST wall time stored for {case} (reference/tolerances.toml [openfast])."
    sim = tolerances.openfast_simulated_s.get(case)
    where = tolerances.openfast_source or "where and when not recorded"
    return (f"Stored OpenFAST wall time (not measured here): {wall:g} s for {sim:g} s simulated; {where}. "
            "No ratio is shown: run kanewt bench for a side-by-side measurement on this machine.")


def _bench_html(sm: SameMachine) -> str:
    rows = [[r["backend"], r["tmax_s"], len(r["walls_s"]), r["median_s"], r["spread_s"], r["openfast_speedup"],
             r["sim_per_wall"]] for r in sm.rows]
    note = "" if sm.has_openfast else (
        f'<p class="note">OpenFAST did not run this case in that result '
        f"({esc(sm.doc['openfast'].get('reason'))}): no ratio.</p>")
    return (f"<h3>Side by side on this machine</h3><p>{esc(sm.describe())}; warm runs "
            f"({esc(sm.doc['settings'].get('warmup'))}).</p>" +
            table(["backend", "simulated (s)", "runs", "wall median (s)", "spread max-min (s)",
                   "x faster than OpenFAST", "simulated / wall"], rows) + note)


def _suite_table(rows: Sequence[BenchRow]) -> str:
    return table(["benchmark", "group", "median (s)", "min (s)", "rounds", "ratio to in-run baseline"],
                 [[r.name, r.ratio_group or r.group, r.median_s, r.min_s, r.rounds,
                   "baseline" if r.baseline else r.baseline_ratio] for r in rows])


def _suite_html(folder: Path, tolerances: Tolerances) -> str:
    path = latest_suite_run(folder)
    if path is None:
        return ""
    doc = load_bench(path)
    rows = summarise(doc, tolerances)
    info = doc.get("machine_info") or {}
    cpu = info.get("kanewt_cpu_model") or (info.get("cpu") or {}).get("brand_raw") or "unknown CPU"
    return (f"<h3>Latest pytest-benchmark suite run ({esc(path.name)})</h3>"
            f"<p>{esc(cpu)}; {esc(info.get('kanewt_cores', info.get('cpu_count', '?')))} cores; "
            f"load average at start {esc(info.get('kanewt_loadavg', '?'))}; {esc(doc.get('datetime', ''))}</p>" +
            (_suite_table(rows) if rows else '<p class="note">The run holds no benchmarks.</p>'))


def runtime_html(case: str, runs: Sequence[dict[str, Any]], tolerances: Tolerances, bench_folder: Path,
                 fingerprint: str | None = None) -> str:
    """The runtime section (see the module docstring). ``runs`` hold ``backend``, ``wall_time_s`` and
    ``tmax`` of each result of the report; ``fingerprint`` overrides this machine's (tests)."""
    sm = same_machine_bench(bench_folder, case, fingerprint)
    parts = [_bench_html(sm)] if sm is not None else []
    if sm is None or not sm.has_openfast:
        parts.append(f'<p class="note">{esc(_stored_note(case, tolerances))}</p>')
    if sm is None:
        parts.append('<p class="note">Side-by-side benchmark: not yet measured on this machine (run '
                     "<code>kanewt bench</code>).</p>")
    rows = [[r["backend"], r.get("tmax"), r.get("wall_time_s"),
             (r["wall_time_s"] / r["tmax"]) if r.get("wall_time_s") and r.get("tmax") else None] for r in runs]
    if rows:
        parts.append("<h3>Runs of this report</h3>" +
                     table(["backend", "simulated (s)", "wall (s)", "wall per simulated s"], rows) +
                     '<p class="note">Wall times from the result provenance (a cached result keeps the wall time '
                     "and the machine of the run that produced it); not divided by OpenFAST's.</p>")
    parts.append(_suite_html(bench_folder, tolerances))
    return "".join(parts)


def _md_row(cells: Sequence[Any]) -> str:
    text = ["-" if c is None else (f"{c:.4g}" if isinstance(c, float) else str(c)) for c in cells]
    return "| " + " | ".join(text) + " |"


def runtime_md(case: str, runs: Sequence[dict[str, Any]], tolerances: Tolerances, bench_folder: Path | None,
               fingerprint: str | None = None) -> list[str]:
    """The Markdown lines of the runtime section of ``summary.md`` (empty without runs or a benchmark)."""
    sm = same_machine_bench(bench_folder, case, fingerprint) if bench_folder is not None else None
    lines: list[str] = []
    if sm is not None:
        lines += ["", "## Runtime side by side on this machine", "", sm.describe() + ".", "",
                  "| backend | simulated (s) | runs | wall median (s) | spread (s) | x faster than OpenFAST | "
                  "simulated / wall |", "|---|---|---|---|---|---|---|"]
        lines += [_md_row([r["backend"], r["tmax_s"], len(r["walls_s"]), r["median_s"], r["spread_s"],
                           r["openfast_speedup"], r["sim_per_wall"]]) for r in sm.rows]
    if runs:
        lines += ["", "## Runtime of this report's runs", "", "| backend | simulated (s) | wall (s) |", "|---|---|---|"]
        lines += [_md_row([r["backend"], r.get("tmax"), r.get("wall_time_s")]) for r in runs]
    if lines and (sm is None or not sm.has_openfast):
        lines += ["", _stored_note(case, tolerances)]
    return lines
