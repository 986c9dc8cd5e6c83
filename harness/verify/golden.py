"""Golden metrics: the stored values of every evaluated check, per backend, case and record length.

A golden document (``reference/golden/<backend>__<case>.json``, format ``kanewt-golden-1``) pins the
values of the tolerance checks of one backend on one case, one variant per record length (``tmax=20``
for the default-run gates, the full length otherwise). :func:`drift_outcomes` gates
``|metric - golden| <= drift tolerance`` (``[drift]`` of the tolerance file), so a change of a backend's
dynamics is noticed even where the reference tolerance is far away.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.errors import KanewtError
from harness.paths import REFERENCE_DIR
from harness.results import Result
from harness.verify.compare import Comparison, Outcome, jsonable
from harness.verify.tolerances import Tolerances, load_tolerances

__all__ = ["GOLDEN_FORMAT", "golden_dir", "golden_path", "golden_variant_name", "load_golden", "write_golden",
           "drift_outcomes"]

GOLDEN_FORMAT = "kanewt-golden-1"


def golden_dir() -> Path:
    """``reference/golden`` of the checkout (golden metrics JSON, one file per backend and case)."""
    return REFERENCE_DIR / "golden"


def golden_path(backend: str, case: str, folder: Path | None = None) -> Path:
    return (folder or golden_dir()) / f"{backend}__{case}.json"


def golden_variant_name(tmax: float) -> str:
    """Golden values depend on the record length (``tmax=20`` for the default-run gates, full otherwise)."""
    return f"tmax={tmax:g}"


def _tmax_of(result: Result) -> float:
    sim = (result.metadata.get("case_settings") or {}).get("sim") or {}
    return float(sim.get("tmax", result.time[-1]))


def load_golden(backend: str, case: str, folder: Path | None = None) -> dict[str, Any] | None:
    """The golden document of ``backend`` on ``case``, or ``None`` if none is stored."""
    path = golden_path(backend, case, folder)
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise KanewtError(f"{path}:{exc.lineno}: invalid golden JSON: {exc.msg}") from None
    if doc.get("format") != GOLDEN_FORMAT:
        raise KanewtError(f"{path}: expected format {GOLDEN_FORMAT!r}, found {doc.get('format')!r}")
    return doc


def write_golden(comparison: Comparison, folder: Path | None = None) -> Path:
    """Store the values of ``comparison``'s evaluated checks as the golden variant of its record length."""
    folder = folder or golden_dir()
    folder.mkdir(parents=True, exist_ok=True)
    doc = load_golden(comparison.backend, comparison.case, folder) or {
        "format": GOLDEN_FORMAT, "backend": comparison.backend, "case": comparison.case, "variants": {}}
    prov = comparison.provenance
    tmax = float((prov.get("case_settings") or {}).get("sim", {}).get("tmax", comparison.record[1]))
    values = {o.check_id: o.value for o in comparison.outcomes if o.status in ("pass", "fail")}
    doc["variants"][golden_variant_name(tmax)] = jsonable({
        "tmax": tmax, "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "provenance": {k: prov.get(k) for k in ("backend_version", "spec_hash", "kanewt_version",
                                                 "git_commit", "wall_time_s", "created")},
        "case_settings": prov.get("case_settings"), "values": values})
    path = golden_path(comparison.backend, comparison.case, folder)
    with atomic_write(path) as fh:
        json.dump(doc, fh, indent=1, sort_keys=True)
        fh.write("\n")
    return path


def drift_outcomes(comparison: Comparison, result: Result, tolerances: Tolerances | None = None,
                   folder: Path | None = None) -> list[Outcome] | str:
    """Gate ``|metric - golden| <= drift tolerance`` for every evaluated check of ``comparison``.

    Returns the outcomes (metric names prefixed ``drift:``), or a string saying why there is nothing to
    compare (no golden file, or none for this record length): the caller decides whether that is a skip.
    A golden variant made from different case settings or a different turbine spec fails every row.
    """
    tol = tolerances or load_tolerances()
    doc = load_golden(comparison.backend, comparison.case, folder)
    hint = f"write it with `kanewt compare {comparison.backend} --case {comparison.case} --write-golden`"
    if doc is None:
        return f"no golden metrics stored for {comparison.backend} on {comparison.case}; {hint}"
    tmax = _tmax_of(result)
    variant = doc.get("variants", {}).get(golden_variant_name(tmax))
    if variant is None:
        stored = ", ".join(doc.get("variants", {})) or "none"
        return (f"no golden metrics for {comparison.backend} on {comparison.case} with tmax = {tmax:g} s "
                f"(stored: {stored}); {hint} (add --ci for the CI length)")
    stale = []
    settings = comparison.provenance.get("case_settings")
    if settings is not None and variant.get("case_settings") not in (None, settings):
        stale.append("the case settings changed since the golden run")
    g_spec = (variant.get("provenance") or {}).get("spec_hash")
    if g_spec and comparison.provenance.get("spec_hash") not in (None, g_spec):
        stale.append(f"the spec hash changed ({g_spec} -> {comparison.provenance.get('spec_hash')})")
    values: dict[str, Any] = variant.get("values", {})
    out: list[Outcome] = []
    for o in comparison.outcomes:
        if o.status not in ("pass", "fail"):
            continue
        d_tol = tol.drift_tolerance(o.metric)
        golden = values.get(o.check_id)
        g = math.nan if golden is None else float(golden)
        delta = o.value - g
        note = "; ".join(stale)
        if golden is None:
            status, note = "fail", f"no golden value for this check; {hint}"
        elif stale:
            status = "fail"
            note += f"; {hint}"
        elif math.isfinite(delta) and abs(delta) <= d_tol:
            status = "pass"
        elif math.isnan(o.value) and math.isnan(g):
            status = "pass"
        else:
            status = "fail"
            note = f"golden {g:.6g}, drift {delta:+.3g}; if intended, {hint}"
        out.append(Outcome(o.backend, o.case, o.channel, f"drift:{o.metric}", o.window, delta,
                           f"<= {d_tol:g}", status, note, golden=None if golden is None else g))
    return out
