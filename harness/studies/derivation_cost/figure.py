"""The cost figure: each cost against the number of DOFs on log-log axes, one line per method.

Runs that ran out of budget are drawn as censored (open, upward) markers at the budget; each legend entry
gives the method's fitted log-log slope.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from typing import Any

from harness.studies.derivation_cost.analysis import Table, measured, slopes

#: Metrics plotted by :func:`figure_png`: (field, axis label).
PLOTTED = (("derive_s", "derivation wall time (s)"), ("derive_cpu_s", "derivation CPU time (s)"),
           ("symbolic_s", "derivation + export + cse + casadi (s)"),
           ("peak_rss_derive_mb", "peak memory above baseline (MB)"),
           ("ops_raw", "operations in [M; f], raw"), ("ops_cse", "operations after cse"),
           ("cse_s", "cse time (s)"), ("compile_s", "C compile time (s)"),
           ("code_bytes", "generated C code (bytes)"), ("rhs_eval_us", "rhs evaluation incl. M solve (us)"))
#: (colour, marker, line style) per method; sympy solid, symengine dashed
STYLE = {"lagrange": ("tab:red", "s", "-"), "kane": ("tab:blue", "o", "-"),
         "lagrange_se": ("tab:orange", "s", "--"), "kane_se": ("tab:cyan", "o", "--")}
#: fields whose timeouts are drawn at the budget
_CENSORED_AT_BUDGET = ("derive_s", "derive_cpu_s", "symbolic_s", "wall_s")


def _panel(ax: Any, table: Table, field: str, label: str, field_slopes: dict[str, float | None]) -> None:
    """One log-log panel (a matplotlib Axes ``ax``) of ``field`` against the number of DOFs."""
    from matplotlib.ticker import NullLocator

    for m in table["meta"]["methods"]:
        color, marker, ls = STYLE.get(m, ("k", "x", "-"))
        ok = sorted((r["n_dof"], measured(r, field)) for r in table["runs"]
                    if r["method"] == m and measured(r, field))
        cens = sorted(r["n_dof"] for r in table["runs"] if r["method"] == m and measured(r, field) is None
                      and r["status"] != "ok")
        s = field_slopes[m]
        lab = f"{m}" + (f" (slope {s:.2f})" if s is not None else "")
        if ok:
            ax.plot([x for x, _ in ok], [y for _, y in ok], ls, color=color, marker=marker, label=lab)
        if cens and field in _CENSORED_AT_BUDGET:
            budget = table["meta"]["budget_s"]
            ax.plot(cens, [budget] * len(cens), linestyle="none", marker="^", markerfacecolor="none",
                    color=color, markersize=9, label=f"{m} timeout (> {budget:g} s)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ticks = sorted({r["n_dof"] for r in table["runs"]})
    ax.set_xticks(ticks)
    ax.set_xticklabels([str(t) for t in ticks])
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xlabel("number of DOF")
    ax.set_ylabel(label)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


def figure_png(table: Table, fields: Sequence[tuple[str, str]] = PLOTTED, dpi: int = 110) -> bytes:
    """Log-log plots of each cost against the number of DOFs (PNG bytes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fields = [f for f in fields if any(r.get(f[0]) for r in table["runs"]) or f[0] == "derive_s"]
    ncol = 2
    nrow = math.ceil(len(fields) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(10, 3.2 * nrow), squeeze=False)
    for ax, (field, label) in zip(axes.ravel(), fields, strict=False):
        _panel(ax, table, field, label, slopes(table, field))
    for ax in axes.ravel()[len(fields):]:
        ax.axis("off")
    fig.suptitle("Derivation cost: Euler-Lagrange vs Kane (sympy: solid, symengine: dashed)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()
