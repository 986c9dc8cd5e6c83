"""``kanewt bench --suite``: run the pytest-benchmark suite in ``benchmarks/``, store its JSON, derive ratios.

The suite (``benchmarks/``: right-hand-side evaluation, aerodynamics evaluation, full runs per backend)
runs in a subprocess ``python -m pytest benchmarks --benchmark-enable --benchmark-json FILE``; the JSON
(with the machine information added by ``benchmarks/conftest.py``) is kept as
``<out_dir>/bench-YYYYmmddTHHMMSSZ.json`` (default ``reports/bench``). The side-by-side comparison of whole
runs against OpenFAST on this machine, which the reports read, is plain ``kanewt bench``
(:mod:`harness.run.bench`).

Ratios. A benchmark can declare itself part of a comparison in ``benchmark.extra_info``:

* ``ratio_group``: benchmarks measured in the same run and compared with each other (e.g. ``"rhs"``);
  the one with ``baseline = True`` is the denominator, so ``ratio = median / median_baseline`` (numpy vs
  fast kernel, exudyn vs kane_native, ...);
* ``case`` and ``simulated_s``: a full simulation; its wall time per simulated second is divided by
  OpenFAST's stored one (``[openfast]`` in ``reference/tolerances.toml``, measured on another machine: an
  indication only; ``kanewt bench`` measures the ratio side by side).

``kanewt bench --suite --compare`` matches benchmarks by ``fullname`` with the previous stored run and flags a
median more than 10 % slower as a regression.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.errors import KanewtError
from harness.paths import REPO_ROOT
from harness.verify.tolerances import Tolerances, load_tolerances

__all__ = [
    "REGRESSION_THRESHOLD",
    "BenchRow",
    "Change",
    "benchmarks_dir",
    "default_bench_dir",
    "stored_runs",
    "load_bench",
    "summarise",
    "compare_runs",
    "run_suite",
    "format_summary",
    "format_changes",
]

#: A median this much slower (relative) than the previous run is flagged.
REGRESSION_THRESHOLD = 0.10

_REPO = REPO_ROOT


def benchmarks_dir() -> Path:
    """The ``benchmarks/`` folder of the checkout."""
    return _REPO / "benchmarks"


def default_bench_dir() -> Path:
    """Where ``kanewt bench`` stores its JSON: ``reports/bench`` in the working directory."""
    return Path.cwd() / "reports" / "bench"


def stored_runs(folder: Path) -> list[Path]:
    """The stored benchmark JSON files in ``folder``, oldest first (names carry UTC timestamps)."""
    if not folder.is_dir():
        return []
    return sorted(folder.glob("bench-*.json"))


def read_json_file(path: Path, what: str) -> Any:
    """The JSON document of ``path``; a missing file or invalid JSON is a :class:`KanewtError` naming the file
    (and the line) and ``what`` it should have been."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise KanewtError(f"{path}: {what} not found") from None
    except json.JSONDecodeError as exc:
        raise KanewtError(f"{path}:{exc.lineno}: invalid {what} JSON: {exc.msg}") from None


def load_bench(path: Path) -> dict[str, Any]:
    """A pytest-benchmark JSON document (``benchmarks`` list required)."""
    doc = read_json_file(path, "benchmark file")
    if not isinstance(doc, dict) or not isinstance(doc.get("benchmarks"), list):
        raise KanewtError(f"{path}: not a pytest-benchmark JSON file (no 'benchmarks' list)")
    return doc


@dataclass(frozen=True)
class BenchRow:
    """One benchmark of a run with its ratios (``None`` where no baseline exists)."""

    name: str
    fullname: str
    group: str
    median_s: float
    min_s: float
    rounds: int
    ratio_group: str | None
    baseline: bool
    baseline_ratio: float | None
    openfast_ratio: float | None
    extra: dict[str, Any]


def summarise(doc: dict[str, Any], tolerances: Tolerances | None = None) -> list[BenchRow]:
    """Rows of a benchmark run: medians, ratios to the in-run baseline and to OpenFAST's wall time."""
    tol = tolerances or load_tolerances()
    benches = [b for b in doc.get("benchmarks", []) if isinstance(b, dict) and "stats" in b]
    base: dict[str, float] = {}
    for b in benches:
        extra = b.get("extra_info") or {}
        if extra.get("ratio_group") and extra.get("baseline"):
            base[str(extra["ratio_group"])] = float(b["stats"]["median"])
    rows = []
    for b in benches:
        extra = dict(b.get("extra_info") or {})
        med = float(b["stats"]["median"])
        grp = extra.get("ratio_group")
        b_ratio = med / base[str(grp)] if grp and str(grp) in base and base[str(grp)] > 0 else None
        of_ratio = None
        per_sim = tol.openfast_seconds_per_simulated_second(str(extra.get("case", "")))
        sim = extra.get("simulated_s")
        if per_sim and isinstance(sim, int | float) and sim > 0:
            of_ratio = (med / float(sim)) / per_sim
        rows.append(BenchRow(name=str(b.get("name")), fullname=str(b.get("fullname", b.get("name"))),
                             group=str(b.get("group") or ""), median_s=med, min_s=float(b["stats"]["min"]),
                             rounds=int(b["stats"].get("rounds", 0)),
                             ratio_group=None if grp is None else str(grp),
                             baseline=bool(extra.get("baseline")), baseline_ratio=b_ratio,
                             openfast_ratio=of_ratio, extra=extra))
    return rows


@dataclass(frozen=True)
class Change:
    """Median of one benchmark in the previous and the new run; ``regression`` when slower than allowed."""

    fullname: str
    old_median_s: float
    new_median_s: float
    change: float  # new / old - 1
    regression: bool


def compare_runs(old: dict[str, Any], new: dict[str, Any], threshold: float = REGRESSION_THRESHOLD
                 ) -> tuple[list[Change], list[str], list[str]]:
    """Match benchmarks by ``fullname``; returns (changes, only in old, only in new)."""
    def medians(doc: dict[str, Any]) -> dict[str, float]:
        return {str(b.get("fullname", b.get("name"))): float(b["stats"]["median"])
                for b in doc.get("benchmarks", []) if isinstance(b, dict) and "stats" in b}

    mo, mn = medians(old), medians(new)
    changes = []
    for name in sorted(set(mo) & set(mn)):
        ch = mn[name] / mo[name] - 1.0 if mo[name] > 0 else math.inf
        changes.append(Change(name, mo[name], mn[name], ch, ch > threshold))
    return changes, sorted(set(mo) - set(mn)), sorted(set(mn) - set(mo))


def run_suite(out_dir: Path, select: str | None = None, tmax: float | None = None,
              extra_args: Sequence[str] = ()) -> tuple[int, Path]:
    """Run ``benchmarks/`` with pytest-benchmark enabled; returns (pytest exit code, JSON path)."""
    bdir = benchmarks_dir()
    if not bdir.is_dir():
        raise KanewtError(f"no benchmarks folder at {bdir} (kanewt bench needs a source checkout)")
    out_dir.mkdir(parents=True, exist_ok=True)
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    path = out_dir / f"bench-{stamp}.json"
    k = 1
    while path.exists():
        path = out_dir / f"bench-{stamp}-{k}.json"
        k += 1
    cmd = [sys.executable, "-m", "pytest", str(bdir), "--benchmark-enable", f"--benchmark-json={path}",
           "-p", "no:cacheprovider", "-q", "-rs"]
    if select:
        cmd += ["-k", select]
    cmd += list(extra_args)
    env = dict(os.environ)
    if tmax is not None:
        env["KANEWT_BENCH_TMAX"] = f"{tmax:g}"
    proc = subprocess.run(cmd, cwd=_REPO, env=env, check=False)
    return proc.returncode, path


def _fmt_ratio(r: float | None) -> str:
    return "-" if r is None else f"{r:.3g}"


def format_summary(rows: Sequence[BenchRow]) -> str:
    """Text table: benchmark, median, min, rounds, ratio to the in-run baseline, ratio to OpenFAST's stored wall
    time (measured on another machine: an indication, not a comparison; ``kanewt bench`` measures one)."""
    head = ("benchmark", "median (s)", "min (s)", "rounds", "vs baseline", "vs stored OpenFAST (other machine)")
    body = [(r.name, f"{r.median_s:.4g}", f"{r.min_s:.4g}", str(r.rounds),
             "baseline" if r.baseline else _fmt_ratio(r.baseline_ratio), _fmt_ratio(r.openfast_ratio))
            for r in rows]
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)).rstrip() for b in body]
    return "\n".join(lines)


def format_changes(changes: Sequence[Change], threshold: float = REGRESSION_THRESHOLD) -> str:
    """Text table of median changes against the previous run; regressions marked."""
    lines = [f"{'benchmark':<60} {'old (s)':>10} {'new (s)':>10} {'change':>8}"]
    for c in changes:
        flag = f"  REGRESSION (> {threshold:.0%})" if c.regression else ""
        lines.append(f"{c.fullname[-60:]:<60} {c.old_median_s:>10.4g} {c.new_median_s:>10.4g} "
                     f"{c.change:>+8.1%}{flag}")
    return "\n".join(lines)
