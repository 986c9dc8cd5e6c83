"""The study in words and as a table: which parts of the paper's claim the measured numbers support.

The claim (paper conclusion 2): Kane's method reduces the labour of deriving the equations of motion, the
more so the more coupled the model. :func:`statement` compares Lagrange with Kane within each library
pair (same kinematics, same library), states the trend of each ratio with the number of DOFs, compares an
optimised Lagrange with a stock Kane across libraries, and counts the model author's labour.
"""

from __future__ import annotations

import statistics
from typing import Any

from harness.studies.derivation_cost.analysis import Pairs, Table, loglog_slope, measured, ratios, rows_by_run, slopes

#: (field, words) of the ratio lines, in order
RATIO_FIELDS = (("derive_s", "derivation time"), ("derive_cpu_s", "derivation CPU time"),
                ("ops_cse", "equation size after cse"), ("ops_raw", "raw equation size"),
                ("peak_rss_derive_mb", "peak memory"))
#: (field, words) of the trend verdicts per pair
TREND_FIELDS = (("derive_s", "derivation time"), ("derive_cpu_s", "derivation CPU time"),
                ("symbolic_s", "time to numeric equations"), ("ops_cse", "size after cse"))


def _fmt(x: float | str) -> str:
    return x if isinstance(x, str) else f"{x:.3g}"


def statement(table: Table, pairs: Pairs) -> str:
    """Plain-text verdict on the paper's claim, from the numbers in ``table`` (``pairs``: library ->
    (Lagrange method, Kane method))."""
    sets = table["meta"]["sets"]
    reps = sorted({int(r.get("repeats", 1)) for r in table["runs"] if r.get("status") == "ok"}) or [1]
    rep_txt = str(reps[0]) if len(reps) == 1 else f"{reps[0]}-{reps[-1]}"
    lines = ["Derivation cost of the turbine's equations of motion, Lagrange vs Kane (same kinematics).",
             f"Budget {table['meta']['budget_s']:g} s per derivation, {rep_txt} fresh process(es) per measurement "
             "(medians)."]
    for field, what in RATIO_FIELDS:
        rat = ratios(table, pairs, field)
        for lib, (lag, kan) in pairs.items():
            vals = rat.get(lib, {})
            if vals:
                txt = ", ".join(f"{s} {_fmt(vals[s])}" for s in sets if s in vals)
                lines.append(f"  {what}, {lib} pair ({lag}/{kan}): {txt}")
    lines.append("")
    for lib, (lag, kan) in pairs.items():
        lines += _pair_verdict(table, pairs, lib, lag, kan)
    lines += _across_libraries(table)
    lines += _reach_and_labour(table)
    return "\n".join(lines)


def _pair_verdict(table: Table, pairs: Pairs, lib: str, lag: str, kan: str) -> list[str]:
    """Who derives faster on how many sets, and the trend of each ratio with the number of DOFs."""
    rt = ratios(table, pairs, "derive_s").get(lib, {})
    if not rt:
        return []
    num = {st: v for st, v in rt.items() if not isinstance(v, str)}
    kane_wins = [st for st, v in rt.items() if (v > 1.0 if not isinstance(v, str) else v.startswith(">"))]
    lag_wins = [st for st, v in rt.items() if (v <= 1.0 if not isinstance(v, str) else v.startswith("Kane"))]
    total = len(kane_wins) + len(lag_wins)
    lines = [f"{lib}: Kane derives faster than Lagrange on {len(kane_wins)} of {total} DOF sets"
             + (f" (Lagrange faster on {', '.join(lag_wins)})" if lag_wins else "") + "."]
    n_of = {r["dof_set"]: r["n_dof"] for r in table["runs"]}
    for field, what in TREND_FIELDS:
        vals = {st: v for st, v in ratios(table, pairs, field).get(lib, {}).items() if not isinstance(v, str)}
        if len(vals) >= 3:
            line = _trend(what, sorted((n_of[st], v) for st, v in vals.items()))
            if line:
                lines.append(line)
    if len(num) < 3:
        lines.append("  (too few uncensored pairs for a trend; censored ratios are lower bounds)")
    sl = slopes(table, "derive_s")
    if sl.get(lag) is not None and sl.get(kan) is not None:
        lines.append(f"  derivation time vs DOF log-log slopes: {lag} {sl[lag]:.2f}, {kan} {sl[kan]:.2f}.")
    return lines


def _trend(what: str, by_n: list[tuple[int, float]]) -> str | None:
    """The verdict on one Lagrange/Kane ratio against the number of DOFs ``by_n`` (sorted (n, ratio))."""
    trend = loglog_slope(by_n)
    if trend is None:
        return None
    values = [v for _, v in by_n]
    lo, hi = min(values), max(values)
    favour = "Kane" if statistics.median(values) > 1.0 else "Lagrange"
    ns = sorted({n for n, _ in by_n})
    n_star = next((n for n in ns if all(v > 1.0 for m, v in by_n if m >= n)), None)
    smaller = [v for m, v in by_n if n_star is not None and m < n_star]
    if n_star is not None and smaller and any(v <= 1.0 for v in smaller):
        k = sum(1 for v in smaller if v <= 1.0)
        return (f"  {what}: Lagrange/Kane {lo:.3g}-{hi:.3g}; Kane is cheaper on every set from {n_star} "
                f"DOF on, Lagrange on {k} of the {len(smaller)} smaller sets (log-log slope of the "
                f"ratio {trend:+.2f}): the advantage turns to Kane as the model gets more coupled.")
    if abs(trend) <= 0.1:
        how = "no clear trend with the number of DOF"
    elif (trend > 0) == (favour == "Kane"):
        how = f"{favour}'s advantage grows with the number of DOF"
    else:
        how = f"{favour}'s advantage shrinks with the number of DOF"
    return (f"  {what}: Lagrange/Kane {lo:.3g}-{hi:.3g}, log-log slope vs DOF {trend:+.2f}: {how}"
            + (" (supports 'the more so the more coupled')." if favour == "Kane" and trend > 0.1 else "."))


def _across_libraries(table: Table) -> list[str]:
    """The symengine Euler-Lagrange against sympy's KanesMethod: implementation against method."""
    rows = rows_by_run(table)
    both = [s for s in table["meta"]["sets"] if measured(rows.get(("lagrange_se", s)), "derive_s")
            and measured(rows.get(("kane", s)), "derive_s")]
    if not both:
        return []
    faster = [s for s in both
              if measured(rows[("lagrange_se", s)], "derive_s") < measured(rows[("kane", s)], "derive_s")]
    return [f"Across libraries: the symengine Euler-Lagrange derivation is faster than sympy's "
            f"KanesMethod on {len(faster)} of {len(both)} sets: the implementation matters more than the "
            "method for raw derivation time."]


def _reach_and_labour(table: Table) -> list[str]:
    """The largest model each method derived within the budget, and the author labour of the largest set."""
    reach = []
    for m in table["meta"]["methods"]:
        okn = [r["n_dof"] for r in table["runs"] if r["method"] == m and measured(r, "derive_s")]
        reach.append(f"{m} {max(okn) if okn else 0} DOF")
    lines = ["Largest model derived within the budget (derivation finished): " + ", ".join(reach) + "."]
    lab = table.get("labour", {})
    if lab:
        s = table["meta"]["sets"][-1]
        lb = lab[s]
        bh = lb["by_hand"]
        lines.append(f"Author labour ({s}, {lb['n_dof']} DOF): the same description serves both; Kane needs "
                     f"{lb['kane_inputs']} written quantities, Lagrange {lb['lagrange_inputs']} (the extra ones are "
                     f"the heights for the potential). By hand Kane would ask for {bh['kane_partial_velocities']} "
                     f"partial velocities, {bh['kane_partial_angular_velocities']} partial angular velocities and "
                     f"{bh['kane_accelerations']} accelerations, Lagrange for {bh['lagrange_differentiations']} "
                     "differentiations of the energies.")
    return lines


_MD_COLS = (("derive_s", "derive s", "{:.3g}"), ("export_s", "export s", "{:.3g}"), ("ops_raw", "ops raw", "{:d}"),
            ("ops_cse", "ops cse", "{:d}"), ("cse_s", "cse s", "{:.3g}"),
            ("casadi_instructions", "casadi instr", "{:d}"), ("compile_s", "gcc s", "{:.3g}"),
            ("code_bytes", "C bytes", "{:d}"), ("rhs_eval_us", "rhs us", "{:.3g}"),
            ("peak_rss_derive_mb", "peak MB", "{:.3g}"))


def markdown_table(table: dict[str, Any]) -> str:
    """The cost table as markdown (one row per method and DOF set)."""
    lines = ["| set | n | method | status | " + " | ".join(c[1] for c in _MD_COLS) + " |",
             "|" + "---|" * (4 + len(_MD_COLS))]
    for r in table["runs"]:
        st = r["status"] if r["status"] == "ok" else f"{r['status']} ({r.get('stage', '-')}, {r['budget_s']:g} s)"
        cells = []
        for key, _, fmt in _MD_COLS:
            v = r.get(key)
            cells.append(fmt.format(v) if isinstance(v, int | float) else "-")
        lines.append(f"| {r['dof_set']} | {r['n_dof']} | {r['method']} | {st} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
