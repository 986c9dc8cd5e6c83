"""``kanewt bench`` results: the stored documents, comparison with the previous run of the same machine, tables.

A result (:func:`harness.run.bench.run_bench`) is stored as ``<folder>/YYYYmmddTHHMMSSZ.json`` (default
folder ``reports/bench``; the UTC time the run started; ``-1``, ``-2`` ... appended on a clash), written
atomically. Its ``schema`` is :data:`SCHEMA`; :func:`check_result` names the first missing or mistyped
field.

Regressions. :func:`compare_results` matches the rows of two results by (case, backend, record length) and
computes ``change = median_new / median_old - 1``; a change above ``+threshold`` (default 10 %) is a
regression, below ``-threshold`` an improvement. Only a previous result of the same machine fingerprint
(:func:`harness.run.machine.machine_fingerprint`) is compared (:func:`previous_result`): wall times of
different machines say nothing about the code.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.errors import KanewtError
from harness.run.bench_suite import read_json_file

__all__ = ["SCHEMA", "REGRESSION_THRESHOLD", "RowChange", "check_result", "result_path", "save_result",
           "stored_results", "load_result", "previous_result", "latest_result", "compare_results",
           "format_table", "format_changes", "case_rows"]

SCHEMA = "kanewt-bench-2"
#: A median this much slower (relative) than the previous same-machine run is a regression.
REGRESSION_THRESHOLD = 0.10
_NAME = re.compile(r"^\d{8}T\d{6}Z(-\d+)?\.json$")

# field -> required type(s), of the document and of each row
_DOC_FIELDS: dict[str, type | tuple[type, ...]] = {
    "schema": str, "created": str, "git_commit": str, "machine": dict, "fingerprint": str, "software": dict,
    "load_average": dict, "settings": dict, "openfast": dict, "rows": list, "skipped": list, "cold": list}
_ROW_FIELDS: dict[str, type | tuple[type, ...]] = {
    "case": str, "backend": str, "tmax_s": (int, float), "walls_s": list, "median_s": (int, float),
    "min_s": (int, float), "max_s": (int, float), "spread_s": (int, float),
    "sim_per_wall": (int, float, type(None)), "openfast_speedup": (int, float, type(None))}


def _check_fields(obj: Any, fields: dict[str, type | tuple[type, ...]], where: str) -> None:
    if not isinstance(obj, dict):
        raise KanewtError(f"{where}: must be an object, found {type(obj).__name__}")
    for key, kind in fields.items():
        if key not in obj:
            raise KanewtError(f"{where}: missing field '{key}'")
        value = obj[key]
        if isinstance(value, bool) or not isinstance(value, kind):
            raise KanewtError(f"{where}: field '{key}' has the wrong type ({type(value).__name__})")


def check_result(doc: Any, where: str = "<bench result>") -> dict[str, Any]:
    """``doc`` if it is a ``kanewt bench`` result of :data:`SCHEMA`, else a :class:`KanewtError` naming the
    first bad field (``where`` names the file)."""
    _check_fields(doc, _DOC_FIELDS, where)
    if doc["schema"] != SCHEMA:
        raise KanewtError(f"{where}: field 'schema' is {doc['schema']!r}, expected {SCHEMA!r}")
    for k, row in enumerate(doc["rows"]):
        _check_fields(row, _ROW_FIELDS, f"{where}: rows[{k}]")
        if not row["walls_s"] or any(not isinstance(w, int | float) or w < 0 for w in row["walls_s"]):
            raise KanewtError(f"{where}: rows[{k}]: 'walls_s' must be a non-empty list of wall times (s)")
    return doc


def result_path(folder: Path, created: str) -> Path:
    """A new file name in ``folder`` for a result started at ``created`` (ISO 8601, UTC)."""
    stamp = re.sub(r"[-:]", "", created.split("+")[0]).replace(".", "")[:15] + "Z"
    path = folder / f"{stamp}.json"
    k = 1
    while path.exists():
        path = folder / f"{stamp}-{k}.json"
        k += 1
    return path


def save_result(doc: dict[str, Any], folder: Path) -> Path:
    """Store ``doc`` (checked) atomically in ``folder``; returns the file."""
    check_result(doc)
    folder.mkdir(parents=True, exist_ok=True)
    path = result_path(folder, doc["created"])
    with atomic_write(path) as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    return path


def stored_results(folder: Path) -> list[Path]:
    """The stored result files of ``folder``, oldest first (the names are UTC timestamps)."""
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if _NAME.match(p.name))


def load_result(path: Path) -> dict[str, Any]:
    """Read and check one result file."""
    return check_result(read_json_file(path, "bench result"), str(path))


def _same_machine(folder: Path, fingerprint: str, exclude: Path | None) -> list[tuple[Path, dict[str, Any]]]:
    out = []
    for p in stored_results(folder):
        if exclude is not None and p.resolve() == exclude.resolve():
            continue
        try:
            doc = load_result(p)
        except KanewtError:
            continue  # an unreadable or older-format file is not a result to compare with
        if doc["fingerprint"] == fingerprint:
            out.append((p, doc))
    return out


def previous_result(folder: Path, new: dict[str, Any], exclude: Path | None = None
                    ) -> tuple[Path, dict[str, Any]] | None:
    """The newest stored result of ``new``'s machine fingerprint created before ``new`` (not ``exclude``)."""
    older = [(p, d) for p, d in _same_machine(folder, new["fingerprint"], exclude) if d["created"] < new["created"]]
    return older[-1] if older else None


def latest_result(folder: Path, fingerprint: str) -> tuple[Path, dict[str, Any]] | None:
    """The newest stored result of machine ``fingerprint``, or None."""
    found = _same_machine(folder, fingerprint, None)
    return found[-1] if found else None


@dataclass(frozen=True)
class RowChange:
    """The median of one (case, backend, record length) in the previous and the new result."""

    case: str
    backend: str
    tmax_s: float
    old_median_s: float
    new_median_s: float
    change: float          # new / old - 1
    status: str            # "regression", "faster" or "same"


def compare_results(old: dict[str, Any], new: dict[str, Any], threshold: float = REGRESSION_THRESHOLD
                    ) -> list[RowChange]:
    """Rows of ``new`` matched with ``old`` by (case, backend, tmax); see the module docstring."""
    if threshold < 0:
        raise KanewtError(f"regression threshold must be >= 0, found {threshold}")
    before = {(r["case"], r["backend"], float(r["tmax_s"])): float(r["median_s"]) for r in old["rows"]}
    out = []
    for r in new["rows"]:
        key = (r["case"], r["backend"], float(r["tmax_s"]))
        if key not in before or before[key] <= 0:
            continue
        change = float(r["median_s"]) / before[key] - 1.0
        status = "regression" if change > threshold else ("faster" if change < -threshold else "same")
        out.append(RowChange(key[0], key[1], key[2], before[key], float(r["median_s"]), change, status))
    return out


def case_rows(doc: dict[str, Any], case: str) -> list[dict[str, Any]]:
    """The rows of ``doc`` about ``case``."""
    return [r for r in doc["rows"] if r["case"] == case]


def _table(head: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)).rstrip(),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)).rstrip() for b in body]
    return "\n".join(lines)


def format_table(doc: dict[str, Any]) -> str:
    """The text table of a result: case, backend, runs, median, spread, OpenFAST speed-up, real-time factor."""
    head = ("case", "backend", "tmax (s)", "runs", "wall median (s)", "spread (s)", "x faster than OpenFAST",
            "sim/wall")
    body = []
    for r in doc["rows"]:
        rel = r.get("spread_rel")
        spread = f"{r['spread_s']:.2f}" + (f" ({rel:.0%})" if isinstance(rel, int | float) else "")
        of = r["openfast_speedup"]
        body.append((r["case"], r["backend"], f"{r['tmax_s']:g}", str(len(r["walls_s"])), f"{r['median_s']:.2f}",
                     spread, "-" if of is None else f"{of:.2f}",
                     "-" if r["sim_per_wall"] is None else f"{r['sim_per_wall']:.2f}"))
    return _table(head, body)


def format_changes(changes: Sequence[RowChange], threshold: float = REGRESSION_THRESHOLD) -> str:
    """The comparison with the previous result; regressions in capitals."""
    body = []
    for c in changes:
        flag = {"regression": f"REGRESSION (> +{threshold:.0%})", "faster": f"faster (< -{threshold:.0%})"}
        body.append((c.case, c.backend, f"{c.tmax_s:g}", f"{c.old_median_s:.2f}", f"{c.new_median_s:.2f}",
                     f"{c.change:+.1%}", flag.get(c.status, "")))
    return _table(("case", "backend", "tmax (s)", "previous (s)", "now (s)", "change", ""), body)
