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
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec
from harness.verify.tolerances import Tolerances, load_tolerances

__all__ = ["collect_entries", "report_cases"]


def collect_entries(case: Case, backends: Sequence[str], store: ResultStore, spec, *,
                    spec_path: str | None = None, run: bool = True, deck: str | None = None,
                    echo: Callable[[str], None] | None = None) -> list[Entry]:
    """One :class:`Entry` per backend: its stored (or freshly run) result, or why there is none; ``spec`` is
    read from ``spec_path`` or ``deck`` where a task runs."""
    entries = []
    for name in backends:
        try:
            task = make_task(name, case, spec, spec_path=spec_path, deck=deck)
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


def _case_inputs(name: str | None, spec_path: str | None, deck: str | None, tol: Tolerances
                 ) -> tuple[TurbineSpec, Case, str | None, str | None]:
    """``(spec, case, spec_path, deck)`` of one report case: with ``--deck``/``--spec`` that turbine and the
    named case (a deck's own case when ``name`` is None); else the case as the tolerance file declares it or
    the built-in case on the embedded turbine (:mod:`harness.run.inputs`)."""
    from harness.run.inputs import case_inputs, declared_sources, resolve_inputs

    if deck is not None or spec_path is not None:
        spec, case = resolve_inputs(name, deck, spec_path)
        return spec, case, spec_path, deck
    if name is None:
        raise KanewtError("give --case NAME (repeatable), --all or --deck FILE.fst")
    spec, case = case_inputs(name, tol)
    return (spec, case, *declared_sources(name, tol))


def report_cases(cases: Sequence[str], backends: Sequence[str], out_root: Path, store: ResultStore, *,
                 tmax: float | None = None, run: bool = True, tolerances: Tolerances | None = None,
                 spec_path: str | None = None, index: bool = True, refs: RefsArg = None,
                 deck: str | None = None, echo: Callable[[str], None] | None = None) -> list[CaseReport]:
    """Build the report of every case in ``cases`` (and the index page when ``index``).

    A case is a built-in name, a case file or a case the tolerance file declares (with its own turbine); with
    ``deck`` (or ``spec_path``) every case runs on that turbine, and an empty ``cases`` with a deck is the
    deck's own case. Each case is compared with the first OpenFAST reference made for it, its turbine and its
    physics in ``refs``, ``$KANEWT_REFS``, the package data or ``../shared``
    (:func:`harness.results.library.load_reference`; none: a :class:`~harness.errors.CaseError` saying how to
    make one), found before anything runs.
    """
    from harness.results.library import load_reference

    tol = tolerances or load_tolerances()
    reports = []
    for name in list(cases) or [None]:
        spec, case, case_spec_path, case_deck = _case_inputs(name, spec_path, deck, tol)
        if tmax is not None:
            case = case.with_sim(tmax=tmax)
        ref = load_reference(case.name, spec, case.to_dict(), refs)
        entries = collect_entries(case, backends, store, spec, spec_path=case_spec_path, deck=case_deck, run=run,
                                  echo=echo)
        reports.append(build_case_report(case.name, entries, out_root, tolerances=tol, ref=ref,
                                         settings=case.to_dict(), echo=echo))
    if index:
        path = build_index(out_root)
        if echo:
            echo(f"wrote {path}")
    return reports
