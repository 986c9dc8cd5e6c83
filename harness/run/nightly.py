"""``kanewt nightly``: every (backend, case) pair of a matrix on Dask, resumable, then gates and reports.

Matrix file (TOML; relative paths are relative to the matrix file)::

    spec = "path/to/turbine"            # optional kanewt turbine folder/toml (default: embedded NREL 5MW)

    [[plugin]]                          # optional extra backends (e.g. test-only ones)
    module = "my_backends.py"           # a .py file or a dotted module defining backends() -> list[Backend]

    [[task]]                            # one pair
    backend = "kane_native"
    case = "free_decay_parked"          # built-in case, case file or a case the tolerance file declares
    label = "fdp-3s"                    # optional
    override = { sim = { tmax = 3.0 } } # optional: merged into the case's file form (any case table)

    [[task]]                            # a turbine of its own: an OpenFAST deck (or spec = a kanewt folder)
    backend = "kane_native"
    deck = "WP.fst"                     # without 'case': the deck's own case (named as a declared case it
                                        # equals, else after the file); 'override' may rename it (name = ...)

    [[product]]                         # a cross product; "*" = all registered (+ plugin) backends /
    backends = ["*"]                    #   all reference cases
    cases = ["*"]
    override = { sim = { tmax = 20.0 } }

    refs = "references"                 # optional: the folder of OpenFAST references (see below)

Without a matrix: every registered backend x every reference case, at the cases' own settings, and x every
case the tolerance file declares with its own turbine (the WindPACT cases) on that turbine. ``deck``/``spec``
are allowed in ``[[task]]`` and ``[[product]]`` entries as well (a product's cases then run on that turbine).

References: each result is compared with the first OpenFAST reference made for its case, turbine and physics
(:func:`harness.results.library.find_reference`) in the nightly's reference folder (``--refs``, else the
matrix's ``refs``, else the first folder of ``$KANEWT_REFS``, else ``<store>/references``), the other user
folders, the package data and ``../shared``. ``openfast`` may be in the matrix like any backend: its tasks run
first (a higher Dask priority), and a case that has no reference gets one from them, so a new case is verified
in the same run: the longest successful openfast run of that case (same physics) is stored in the reference
folder (:func:`harness.results.library.store_reference`) before the gates compare the other backends with it.
An openfast run of a case that has a reference already is compared with that reference like the others. The
results store keys an openfast run by turbine, case, OpenFAST version and the deck kanewt writes
(``Backend.fingerprint``), so it is not recomputed when another backend's code changes.

Each task runs :func:`harness.run.store.execute` on a worker of a ``dask.distributed`` cluster (by default a
``LocalCluster(n_workers=N, threads_per_worker=1, processes=True)`` on 127.0.0.1, or an existing scheduler)
and writes its result atomically to the results store; tasks already recorded are skipped, so a run that
is killed part-way resumes without recomputing or losing finished work. A crash, a non-finite result or a
worker that dies is recorded as ``failed`` with its message and does not stop the other tasks. At the end
the gates (tolerances and golden drift, :mod:`harness.verify.compare`) are evaluated for every result with an
OpenFAST reference, the reports are rebuilt from the store and a summary is printed.
"""

from __future__ import annotations

import copy
import logging
import os
import time
import tomllib
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.errors import KanewtError
from harness.run.nightly_refs import REFERENCE_BACKEND, NightlyReferences, fill_references, nightly_reference_folder
from harness.run.store import ResultStore, Task, make_task, resolve_backend
from harness.spec.cases import Case, case_from_dict, get_case
from harness.verify.compare import CompareError, Outcome, compare
from harness.verify.golden import drift_outcomes
from harness.verify.tolerances import Tolerances, load_tolerances

__all__ = ["MatrixError", "MatrixEntry", "Matrix", "TaskState", "NightlySummary", "default_matrix",
           "load_matrix", "plan", "run_nightly"]

_ALLOWED_TOP = ("spec", "refs", "plugin", "task", "product")
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


class MatrixError(KanewtError):
    """A matrix file is malformed (message names the file and entry)."""


@dataclass(frozen=True)
class MatrixEntry:
    backend: str
    case: Case
    plugin: str | None = None
    label: str = ""
    spec_path: str | None = None     # the entry's own turbine (else the matrix's)
    deck: str | None = None


@dataclass
class Matrix:
    path: str | None
    spec_path: str | None
    entries: list[MatrixEntry]
    plugins: list[str] = field(default_factory=list)
    refs: str | None = None
    #: backends a ``"*"`` left out, with the reason (:attr:`harness.run.registry.Backend.unavailable`)
    left_out: dict[str, str] = field(default_factory=dict)


def _merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in override.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _case(name: str | None, override: Any, where: str, base_dir: Path | None, spec_path: str | None = None,
          deck: str | None = None) -> tuple[Case, str | None, str | None]:
    """``(case, spec_path, deck)`` of a matrix entry: a built-in case, a case file, a case the tolerance file
    declares (with its turbine unless the entry names one) or, with a deck and no case, the deck's own."""
    from harness.run.inputs import declared_inputs, declared_sources, resolve_inputs

    if name is None:
        case = resolve_inputs(None, deck, spec_path)[1]
    else:
        path = Path(name)
        if base_dir is not None and path.suffix.lower() in (".toml", ".json") and not path.is_absolute():
            path = base_dir / path
        declared = None if path.suffix else declared_inputs(name)
        if declared is not None and spec_path is None and deck is None:
            spec_path, deck = declared_sources(name)
        case = declared[1] if declared is not None else get_case(str(path) if path.suffix else name)
    if override is None:
        return case, spec_path, deck
    if not isinstance(override, dict):
        raise MatrixError(f"{where}: 'override' must be a table, found {override!r}")
    return case_from_dict(_merge(case.to_dict(), override), where), spec_path, deck


def default_matrix() -> Matrix:
    """Every registered backend x every OpenFAST reference case, at the cases' own settings, and x every case
    the tolerance file declares with its own turbine whose files are there."""
    from harness.results.reference import reference_cases
    from harness.run.inputs import declared_inputs, declared_sources
    from harness.run.registry import available_backends

    backends = sorted(available_backends())
    entries = [MatrixEntry(b, get_case(c)) for b in backends for c in reference_cases()]
    tol = load_tolerances()
    for name, ct in tol.cases.items():
        try:
            found = declared_inputs(name, tol) if ct.declares_inputs else None
        except KanewtError:
            continue  # a declared deck outside the checkout (../shared) is not there
        if found is not None:
            spec_path, deck = declared_sources(name, tol)
            entries += [MatrixEntry(b, found[1], spec_path=spec_path, deck=deck) for b in backends]
    return Matrix(path=None, spec_path=None, entries=entries)


def _plugins(p: Path, raw: list[Any], local: Callable[[str], str]) -> tuple[list[str], dict[str, str]]:
    """The matrix's ``[[plugin]]`` modules and the backend names each defines."""
    from harness.run.store import _load_plugin_module

    plugins: list[str] = []
    plugin_backends: dict[str, str] = {}
    for i, pl in enumerate(raw):
        if not isinstance(pl, dict) or not isinstance(pl.get("module"), str):
            raise MatrixError(f"{p}: plugin[{i}] needs a 'module' string")
        mod = local(pl["module"])
        plugins.append(mod)
        fn = getattr(_load_plugin_module(mod), "backends", None)
        if not callable(fn):
            raise MatrixError(f"{p}: plugin[{i}] {mod} defines no backends() function")
        for b in fn():
            plugin_backends[b.name] = mod
    return plugins, plugin_backends


def load_matrix(path: str | Path | None) -> Matrix:
    """Read a matrix file (format in the module docstring); ``None`` gives :func:`default_matrix`."""
    if path is None:
        return default_matrix()
    p = Path(path)
    if not p.is_file():
        raise MatrixError(f"{p}: matrix file not found")
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise MatrixError(f"{p}: not valid TOML: {exc}") from None
    unknown = sorted(set(doc) - set(_ALLOWED_TOP))
    if unknown:
        raise MatrixError(f"{p}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_ALLOWED_TOP)}")
    base = p.resolve().parent

    def local(x: str) -> str:
        q = Path(x)
        return str(base / q) if (x.endswith(".py") or "/" in x) and not q.is_absolute() else x

    spec_path = local(doc["spec"]) if "spec" in doc else None
    if "refs" in doc and not isinstance(doc["refs"], str):
        raise MatrixError(f"{p}: 'refs' must be a folder name (a string), found {doc['refs']!r}")
    refs = str(base / doc["refs"]) if "refs" in doc else None
    plugins, plugin_backends = _plugins(p, doc.get("plugin", []), local)

    from harness.results.reference import reference_cases
    from harness.run.registry import available_backends

    left_out: dict[str, str] = {}

    def all_backends() -> list[str]:
        """Every registered and plugin backend that can run here (``"*"``); the others go to ``left_out``."""
        names = []
        for name in sorted(set(available_backends()) | set(plugin_backends)):
            be = available_backends().get(name)
            why = be.unavailable() if be is not None and be.unavailable is not None else None
            if why:
                left_out[name] = why
            else:
                names.append(name)
        return names

    def turbine(entry: dict[str, Any], where: str) -> tuple[str | None, str | None]:
        """The entry's own ``spec``/``deck`` (paths relative to the matrix file), or the matrix's spec."""
        for key in ("spec", "deck"):
            if key in entry and not isinstance(entry[key], str):
                raise MatrixError(f"{where}: '{key}' must be a path (a string), found {entry[key]!r}")
        if "spec" in entry and "deck" in entry:
            raise MatrixError(f"{where}: give 'spec' or 'deck', not both")
        if "deck" in entry:
            return None, str((base / entry["deck"]).resolve())
        return (str((base / entry["spec"]).resolve()) if "spec" in entry else spec_path), None

    entries: list[MatrixEntry] = []
    for i, t in enumerate(doc.get("task", [])):
        where = f"{p}: task[{i}]"
        if not (isinstance(t, dict) and isinstance(t.get("backend"), str)
                and (isinstance(t.get("case"), str) or ("case" not in t and isinstance(t.get("deck"), str)))):
            raise MatrixError(f"{where}: needs 'backend' and 'case' strings (or a 'deck' for its own case)")
        extra = sorted(set(t) - {"backend", "case", "label", "override", "spec", "deck"})
        if extra:
            raise MatrixError(f"{where}: unknown key(s) {', '.join(extra)}")
        case, sp, dk = _case(t.get("case"), t.get("override"), where, base, *turbine(t, where))
        entries.append(MatrixEntry(t["backend"], case, plugin_backends.get(t["backend"]), str(t.get("label", "")),
                                   spec_path=sp, deck=dk))
    for i, pr in enumerate(doc.get("product", [])):
        where = f"{p}: product[{i}]"
        if not isinstance(pr, dict) or not isinstance(pr.get("backends"), list) or not isinstance(
                pr.get("cases"), list):
            raise MatrixError(f"{where}: needs 'backends' and 'cases' lists")
        backends = all_backends() if "*" in pr["backends"] else [str(b) for b in pr["backends"]]
        cases = reference_cases() if "*" in pr["cases"] else [str(c) for c in pr["cases"]]
        own = turbine(pr, where)
        for b in backends:
            for c in cases:
                case, sp, dk = _case(c, pr.get("override"), where, base, *own)
                entries.append(MatrixEntry(b, case, plugin_backends.get(b), spec_path=sp, deck=dk))
    if not entries:
        raise MatrixError(f"{p}: the matrix has no [[task]] or [[product]] entries")
    for e in entries:
        resolve_backend(e.backend, e.plugin)  # unknown backend: fail now, naming it
    return Matrix(path=str(p), spec_path=spec_path, entries=entries, plugins=plugins, refs=refs, left_out=left_out)


# ============================================================================ planning and running
@dataclass
class TaskState:
    task: Task
    record: dict[str, Any] | None = None
    cached: bool = False

    @property
    def status(self) -> str:
        return "pending" if self.record is None else str(self.record.get("status"))


@dataclass
class NightlySummary:
    states: list[TaskState]
    gate_outcomes: list[Outcome] = field(default_factory=list)
    gate_notes: list[str] = field(default_factory=list)
    reports: list[Any] = field(default_factory=list)
    references_made: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0

    def count(self, status: str) -> int:
        return sum(1 for s in self.states if s.status == status)

    @property
    def gate_failures(self) -> list[Outcome]:
        return [o for o in self.gate_outcomes if o.status == "fail"]

    @property
    def failed(self) -> bool:
        return self.count("failed") > 0 or self.count("pending") > 0 or bool(self.gate_failures)


def plan(matrix: Matrix, store: ResultStore, retry_failed: bool = False) -> list[TaskState]:
    """One :class:`TaskState` per distinct task of ``matrix``, with the records already stored."""
    from harness.run.inputs import load_spec

    specs: dict[tuple[str | None, str | None], Any] = {}
    states: dict[str, TaskState] = {}
    for e in matrix.entries:
        source = (e.spec_path or matrix.spec_path, e.deck)
        if source not in specs:
            specs[source] = load_spec(*source)
        t = make_task(e.backend, e.case, specs[source], spec_path=source[0], plugin=e.plugin, deck=e.deck,
                      label=e.label or f"{e.backend}/{e.case.name}/tmax={e.case.sim.tmax:g}")
        if t.key in states:
            continue
        rec = store.record(t.key)
        if rec is not None and rec.get("status") != "ok" and retry_failed:
            rec = None
        states[t.key] = TaskState(t, rec, cached=rec is not None)
    return list(states.values())


def _cluster(scheduler: str | None, workers: int) -> tuple[Any, Any]:
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="30s"), None
    for var in _THREAD_VARS:  # one thread per worker process: the machine's cores are shared
        os.environ.setdefault(var, "1")
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _execute_all(pending: Sequence[TaskState], store: ResultStore, scheduler: str | None, workers: int,
                 echo: Callable[[str], None]) -> None:
    from distributed import as_completed

    from harness.run.store import execute

    client, cluster = _cluster(scheduler, workers)
    try:
        where = scheduler or f"local cluster, {workers} worker process(es) on 127.0.0.1"
        echo(f"nightly: running {len(pending)} task(s) on {where}")
        futures = {}
        for st in sorted(pending, key=lambda s: (s.task.backend != REFERENCE_BACKEND, -s.task.cost)):
            first = st.task.backend == REFERENCE_BACKEND  # references first: the others are compared with them
            fut = client.submit(execute, st.task.as_dict(), str(store.root.resolve()), pure=False,
                                priority=1 if first else 0, key=f"kanewt-{st.task.key}-{uuid.uuid4().hex[:8]}")
            futures[fut] = st
        for done, fut in enumerate(as_completed(list(futures)), start=1):
            st = futures[fut]
            try:
                st.record = fut.result()
            except Exception as exc:  # noqa: BLE001 - a dead worker fails only its task
                st.record = store.save_status(st.task.key, {
                    "key": st.task.key, "backend": st.task.backend, "case": st.task.case_name,
                    "label": st.task.label, "case_settings": st.task.case, "status": "failed",
                    "error": {"type": type(exc).__name__, "message": f"the task did not return: "
                              f"{type(exc).__name__}: {exc}"}})
            rec = st.record
            detail = (f"{rec.get('wall_time_s', 0.0):.1f} s wall" if rec.get("status") == "ok"
                      else (rec.get("error") or {}).get("message", ""))
            echo(f"  [{done}/{len(futures)}] {st.task.label}: {rec.get('status')} ({detail})")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _gates(states: Sequence[TaskState], store: ResultStore, tol: Tolerances,
           refs: NightlyReferences) -> tuple[list[Outcome], list[str]]:
    outcomes: list[Outcome] = []
    notes: list[str] = []
    for st in states:
        if st.status != "ok":
            continue
        ref, why = refs.reference_of(st.task)
        if ref is None:
            note = f"{st.task.case_name}: not compared: {why}" if why else ""
            if note and note not in notes:
                notes.append(note)
            continue
        result = store.load(st.task.key)
        try:
            comp = compare(result, ref, case=st.task.case_name, backend=st.task.backend, tolerances=tol,
                           info_channels=[])
        except CompareError as exc:
            outcomes.append(Outcome(st.task.backend, st.task.case_name, "-", "compare", "-", float("nan"),
                                    "-", "fail", str(exc)))
            continue
        outcomes.extend(comp.checks)
        if st.task.backend == REFERENCE_BACKEND:
            continue  # OpenFAST against a reference: its tolerance checks only (no golden metrics of a model)
        d = drift_outcomes(comp, result, tol)
        if isinstance(d, str):
            if d not in notes:
                notes.append(d)
        else:
            outcomes.extend(d)
    return outcomes, notes


def _rebuild_reports(states: Sequence[TaskState], store: ResultStore, reports_dir: Path, tol: Tolerances,
                     refs: NightlyReferences, echo: Callable[[str], None]) -> list[Any]:
    from harness.report import Entry, build_case_report, build_index

    best: dict[tuple[str, str], TaskState] = {}

    def rank(st: TaskState) -> tuple[bool, float]:
        return (st.status == "ok", st.task.tmax)

    for st in states:  # per (case, backend): the longest successful run, else the longest attempt
        k = (st.task.case_name, st.task.backend)
        if st.record is not None and (k not in best or rank(st) > rank(best[k])):
            best[k] = st
    reports = []
    for case in sorted({c for c, _ in best}):
        chosen = [(backend, st, *refs.reference_of(st.task)) for (c, backend), st in sorted(best.items()) if c == case]
        ref = next((r for _, _, r, _ in chosen if r is not None), None)
        if ref is None:
            continue
        entries = []
        for backend, st, own_ref, why in chosen:
            rec = st.record or {}
            if own_ref is None and not why:
                continue  # the run that is this case's reference
            if rec.get("status") == "ok":
                entries.append(Entry(backend, store.load(st.task.key), "ok", "", rec))
            else:
                entries.append(Entry(backend, None, str(rec.get("status")),
                                     (rec.get("error") or {}).get("message", ""), rec))
        reports.append(build_case_report(case, entries, reports_dir, tolerances=tol, ref=ref, echo=echo))
    if reports:
        echo(f"wrote {build_index(reports_dir)}")
    return reports


def run_nightly(matrix: Matrix, store: ResultStore, *, scheduler: str | None = None, workers: int = 2,
                reports_dir: Path | None = None, retry_failed: bool = False,
                tolerances: Tolerances | None = None, refs: str | os.PathLike[str] | None = None,
                echo: Callable[[str], None] = print) -> NightlySummary:
    """Run the matrix (skipping stored tasks; openfast first), store the missing references from its openfast
    runs, evaluate the gates, rebuild the reports, print a summary. ``refs``: the reference folder (default:
    the matrix's ``refs``, ``$KANEWT_REFS`` or ``<store>/references``, :mod:`harness.run.nightly_refs`)."""
    from harness.run.inputs import load_spec

    if workers < 1:
        raise KanewtError(f"--workers must be at least 1, found {workers}")
    t0 = time.perf_counter()
    tol = tolerances or load_tolerances()
    references = NightlyReferences(nightly_reference_folder(store, refs, matrix.refs), load_spec(matrix.spec_path))
    for name, why in matrix.left_out.items():
        echo(f"nightly: {name} left out of the matrix's \"*\": {why}")
    states = plan(matrix, store, retry_failed)
    pending = [s for s in states if s.record is None]
    cached = len(states) - len(pending)
    echo(f"nightly: {len(states)} task(s) in the matrix, {cached} already in the store ({store.dir}), "
         f"{len(pending)} to run")
    if pending:
        _execute_all(pending, store, scheduler, workers, echo)
    summary = NightlySummary(states)
    summary.references_made = fill_references(states, store, references, echo)
    summary.gate_outcomes, summary.gate_notes = _gates(states, store, tol, references)
    if reports_dir is not None:
        summary.reports = _rebuild_reports(states, store, reports_dir, tol, references, echo)
    summary.elapsed_s = time.perf_counter() - t0
    _print_summary(summary, echo)
    return summary


def _print_summary(s: NightlySummary, echo: Callable[[str], None]) -> None:
    ran = [st for st in s.states if not st.cached]
    echo(f"nightly summary: {len(s.states)} task(s): {s.count('ok')} ok, {s.count('failed')} failed, "
         f"{s.count('unsupported')} unsupported, {s.count('pending')} not finished; {len(ran)} run now, "
         f"{len(s.states) - len(ran)} reused from the store; {s.elapsed_s:.1f} s")
    timed = sorted((st for st in s.states if st.status == "ok"),
                   key=lambda st: -float(st.record.get("wall_time_s") or 0.0))[:5]
    if timed:
        echo("slowest tasks:")
        for st in timed:
            echo(f"  {float(st.record.get('wall_time_s') or 0.0):8.1f} s  {st.task.label}")
    for st in s.states:
        if st.status in ("failed", "unsupported"):
            msg = (st.record.get("error") or {}).get("message", "")
            echo(f"  {st.status.upper()}: {st.task.label}: {msg}")
    if s.references_made:
        echo(f"references made from openfast runs: {len(s.references_made)} ({', '.join(s.references_made)})")
    n = {k: sum(1 for o in s.gate_outcomes if o.status == k) for k in ("pass", "fail", "skip")}
    echo(f"gates: {n['pass']} passed, {n['fail']} failed, {n['skip']} skipped")
    for o in s.gate_failures:
        echo(f"  FAIL {o.describe()}")
    for note in s.gate_notes:
        echo(f"  note: {note}")
