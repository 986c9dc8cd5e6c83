"""The cost table: every DOF set of the hierarchy with every method, each measurement repeated.

Per run the table holds the medians of the timings over the repeats and the operation counts (which must
be the same in every repeat: ``deterministic``). A method that runs out of budget on a set is not run on
the sets that contain it (``status = "skipped"``).
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import statistics
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.run.capabilities import Derivation
from harness.studies.derivation_cost.measure import run_one

TIMING_FIELDS = ("import_s", "kinematics_s", "derive_s", "export_s", "cse_s", "casadi_build_s", "symbolic_s",
                 "kinematics_cpu_s", "derive_cpu_s", "export_cpu_s", "cse_cpu_s", "total_cpu_s", "codegen_s",
                 "compile_s", "rhs_call_us", "rhs_eval_us", "rhs_call_c_us", "rhs_eval_c_us", "peak_rss_derive_mb",
                 "peak_rss_mb", "total_s", "wall_s")
COUNT_FIELDS = ("ops_raw", "ops_cse", "n_cse_symbols", "casadi_instructions", "code_bytes")
PIPELINE_PARTS = ("kinematics_s", "derive_s", "export_s", "cse_s", "casadi_build_s")


def _add_pipeline(r: dict[str, Any]) -> dict[str, Any]:
    """``symbolic_s``: kinematics + derivation + export + cse + casadi build, the time from the description
    to a numeric function (only when every part finished)."""
    if all(isinstance(r.get(k), int | float) for k in PIPELINE_PARTS):
        r["symbolic_s"] = float(sum(r[k] for k in PIPELINE_PARTS))
    return r


def aggregate(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """One row from repeated runs: medians of timings, counts checked for equality."""
    runs = [_add_pipeline(dict(r)) for r in runs]
    ok = [r for r in runs if r.get("status") == "ok"]
    row = dict(runs[-1])
    row["repeats"] = len(runs)
    if len(ok) != len(runs):
        bad = next(r for r in runs if r.get("status") != "ok")
        row = dict(bad)
        row["repeats"] = len(runs)
        return row
    for k in TIMING_FIELDS:
        vals = [r[k] for r in ok if k in r]
        if vals:
            row[k] = statistics.median(vals)
            row[f"{k}_all"] = vals
    det = True
    for k in COUNT_FIELDS:
        vals = {r.get(k) for r in ok}
        if len(vals) > 1:
            det = False
            row[f"{k}_all"] = [r.get(k) for r in ok]
    row["deterministic"] = det
    return row


def _log_row(log: Callable[[str], None], row: dict[str, Any], budget_s: float) -> None:
    method, name = row["method"], row["dof_set"]
    if row["status"] == "ok":
        log(f"{method:<12} {name:<22} derive {row['derive_s']:9.3f} s  ops {row['ops_raw']:>12} raw "
            f"{row['ops_cse']:>8} cse  cse {row['cse_s']:7.2f} s  wall {row['wall_s']:7.1f} s")
    else:
        log(f"{method:<12} {name:<22} {row['status']} at stage {row.get('stage')} "
            f"(budget {budget_s:g} s) {row.get('error', '')[-300:]}")


def run_hierarchy(derivation: Derivation, sets: Sequence[str] | None = None, methods: Sequence[str] | None = None,
                  budget_s: float = 1800.0, repeats: int = 1, compile_c: bool = True,
                  out: str | os.PathLike[str] | None = None, nice: int = 0,
                  log: Callable[[str], None] | None = None, rhs_time: float = 0.3) -> dict[str, Any]:
    """Measure the hierarchy (default: ``derivation.ci_sets`` with every method); returns
    ``{"meta": ..., "runs": [...], "labour": {...}}`` and writes it to ``out`` when given. ``rhs_time``: the
    seconds each measurement spends timing the right-hand side (:func:`.measure.run_one`)."""
    sets = list(derivation.ci_sets if sets is None else sets)
    methods = list(derivation.methods if methods is None else methods)
    rows: list[dict[str, Any]] = []
    timed_out: dict[str, list[set[str]]] = {m: [] for m in methods}
    for name in sets:
        dofs = set(derivation.dof_sets[name])
        for method in methods:
            if any(s <= dofs for s in timed_out[method]):
                rows.append({"method": method, "dof_set": name, "dofs": list(derivation.dof_sets[name]),
                             "n_dof": len(dofs), "status": "skipped", "budget_s": budget_s,
                             "reason": "contains a DOF set on which this method ran out of budget"})
                if log:
                    log(f"{method:<12} {name:<22} skipped (contains a timed-out set)")
                continue
            runs = []
            for _ in range(max(1, repeats)):
                r = run_one(derivation, method, name, budget_s=budget_s, compile_c=compile_c, nice=nice,
                            rhs_time=rhs_time)
                runs.append(r)
                if r.get("status") != "ok":
                    break
            row = aggregate(runs)
            rows.append(row)
            if row["status"] == "timeout":
                timed_out[method].append(dofs)
            if log:
                _log_row(log, row, budget_s)
    table = {
        "meta": {"created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"), "budget_s": budget_s,
                 "repeats": repeats, "compile_c": compile_c, "sets": sets, "methods": methods,
                 "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                             "python": platform.python_version()},
                 "notes": "timings are medians over fresh processes; ops are symengine count_ops (tree size) of "
                          "the upper triangle of M and f, raw and after one symengine.cse"},
        "runs": rows,
        "labour": {name: derivation.labour(derivation.dof_sets[name]) for name in sets},
    }
    if out is not None:
        write_table(table, out)
    return table


def write_table(table: dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """Write the cost table as JSON (atomically); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as fh:
        fh.write(json.dumps(table, indent=1, default=str))
    return path
