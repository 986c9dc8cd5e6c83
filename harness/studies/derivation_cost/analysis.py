"""Lagrange/Kane cost ratios per library pair and DOF set, and log-log slopes of cost against DOF count.

A run that ran out of budget is censored: its cost is only known to exceed a lower bound
(:func:`censored_lower_bound`), so a ratio with a censored Lagrange run is a lower bound (a string
``"> x"``) and one with a censored Kane run is not a number at all.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

Table = dict[str, Any]
#: library -> (Euler-Lagrange method, Kane method), e.g. ``{"sympy": ("lagrange", "kane")}``
Pairs = Mapping[str, tuple[str, str]]


def loglog_slope(points: Sequence[tuple[float, float]]) -> float | None:
    """Least-squares slope of log(y) against log(x) (None with fewer than 2 distinct x)."""
    pts = [(math.log(x), math.log(y)) for x, y in points if x > 0 and y > 0]
    if len({x for x, _ in pts}) < 2:
        return None
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sxx


def rows_by_run(table: Table) -> dict[tuple[str, str], dict[str, Any]]:
    """The table's runs keyed by ``(method, dof_set)``."""
    return {(r["method"], r["dof_set"]): r for r in table["runs"]}


def measured(row: dict[str, Any] | None, field: str) -> float | None:
    """The measured value of ``field`` (also from a run that ran out of budget at a later stage)."""
    if row is None:
        return None
    v = row.get(field)
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) and v > 0 else None


def censored_lower_bound(row: dict[str, Any], field: str) -> float | None:
    """For a run that ran out of budget before ``field`` was measured: a lower bound of ``field`` (wall
    budget minus the import time for wall-time fields; CPU spent until the kill minus imports for
    ``derive_cpu_s``), None for other fields."""
    imp = float(row.get("import_s", 1.0) or 1.0)
    if field in ("derive_s", "symbolic_s", "wall_s", "total_s"):
        return max(float(row["budget_s"]) - imp, 0.0)
    if field == "derive_cpu_s" and isinstance(row.get("child_cpu_s"), int | float):
        return max(float(row["child_cpu_s"]) - imp, 0.0)
    return None


def _censored_ratio(lag: dict[str, Any], field: str, kane_value: float) -> str:
    lb = censored_lower_bound(lag, field)
    how = "skipped after a timeout on a subset" if lag["status"] == "skipped" else "censored"
    return f"> {lb / kane_value:.3g} (Lagrange {how})" if lb else f"Lagrange {how}"


def ratios(table: Table, pairs: Pairs, field: str = "derive_s") -> dict[str, dict[str, float | str]]:
    """Lagrange/Kane ratio of ``field`` per library pair and DOF set; a string when censored (with the lower
    bound from :func:`censored_lower_bound` when only Lagrange ran out of budget)."""
    rows = rows_by_run(table)
    out: dict[str, dict[str, float | str]] = {}
    for lib, (lag, kan) in pairs.items():
        out[lib] = {}
        for name in table["meta"]["sets"]:
            a, b = rows.get((lag, name)), rows.get((kan, name))
            if a is None or b is None:
                continue
            va, vb = measured(a, field), measured(b, field)
            if va is not None and vb is not None:
                out[lib][name] = va / vb
            elif va is None and vb is not None:
                out[lib][name] = _censored_ratio(a, field, vb)
            elif va is not None and vb is None:
                out[lib][name] = "Kane censored"
            else:
                out[lib][name] = "both censored"
    return out


def slopes(table: Table, field: str) -> dict[str, float | None]:
    """Log-log slope of ``field`` against the number of DOFs, per method (measured runs only)."""
    out = {}
    for m in table["meta"]["methods"]:
        pts = [(r["n_dof"], measured(r, field)) for r in table["runs"] if r["method"] == m and measured(r, field)]
        out[m] = loglog_slope(pts)
    return out
