"""Gathering the results a report shows: from the results store, running what is missing.

A report of case ``C`` with backends ``B1, B2, ...`` looks up each ``(spec, C, Bi, version, code)`` in
the store (:mod:`harness.run.store`); only combinations not stored yet are simulated, so an unchanged setup
never reruns.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from harness.errors import KanewtError
from harness.report.build import CaseReport, Entry, build_case_report, build_index
from harness.results.library import RefsArg
from harness.run.store import ResultStore, get_or_run, make_task
from harness.spec.cases import Case, get_case
from harness.verify.tolerances import Tolerances, load_tolerances

__all__ = ["collect_entries", "report_cases"]


def collect_entries(case: Case, backends: Sequence[str], store: ResultStore, spec, *,
                    spec_path: str | None = None, run: bool = True,
                    echo: Callable[[str], None] | None = None) -> list[Entry]:
    """One :class:`Entry` per backend: its stored (or freshly run) result, or why there is none."""
    entries = []
    for name in backends:
        try:
            task = make_task(name, case, spec, spec_path=spec_path)
        except KanewtError as exc:
            entries.append(Entry(name, None, "failed", str(exc)))
            continue
        cached = store.record(task.key) is not None
        if not cached and run and echo:
            echo(f"running {name} on {case.name} ({case.sim.tmax:g} s simulated)...")
        result, rec = get_or_run(store, task, run=run)
        if rec is None:
            entries.append(Entry(name, None, "missing", "not in the results store (run without --no-run)"))
        elif result is None:
            msg = (rec.get("error") or {}).get("message", rec.get("status", ""))
            entries.append(Entry(name, None, str(rec.get("status")), msg, rec))
        else:
            entries.append(Entry(name, result, "ok", "cached result" if cached else "", rec))
    return entries


def report_cases(cases: Sequence[str], backends: Sequence[str], out_root: Path, store: ResultStore, *,
                 tmax: float | None = None, run: bool = True, tolerances: Tolerances | None = None,
                 spec_path: str | None = None, index: bool = True, refs: RefsArg = None,
                 echo: Callable[[str], None] | None = None) -> list[CaseReport]:
    """Build the report of every case in ``cases`` (and the index page when ``index``).

    Each case is compared with the first OpenFAST reference made for it, its turbine and its physics in
    ``refs``, ``$KANEWT_REFS``, the package data or ``../shared`` (:func:`harness.results.library.load_reference`;
    none: a :class:`~harness.errors.CaseError` saying how to make one), found before anything runs.
    """
    from harness.results.library import load_reference
    from harness.run.inputs import load_spec

    tol = tolerances or load_tolerances()
    spec = load_spec(spec_path)
    reports = []
    for name in cases:
        case = get_case(name)
        if tmax is not None:
            case = case.with_sim(tmax=tmax)
        ref = load_reference(case.name, spec, case.to_dict(), refs)
        entries = collect_entries(case, backends, store, spec, spec_path=spec_path, run=run, echo=echo)
        reports.append(build_case_report(case.name, entries, out_root, tolerances=tol, ref=ref, echo=echo))
    if index:
        path = build_index(out_root)
        if echo:
            echo(f"wrote {path}")
    return reports
