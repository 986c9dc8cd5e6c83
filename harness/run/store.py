"""The results store: simulation results cached on disk, keyed by what determines them.

Layout under the store root (default ``./.kanewt-cache``, or ``$KANEWT_CACHE``)::

    results/<key>.outb    the result (OpenFAST binary FileFmtID 3: float64, lossless, metadata kept;
                          ``<key>.out`` text when a channel name does not fit the 10-character field)
    results/<key>.json    the status record; written last, so its presence marks a finished task

``key`` is the SHA-256 (first 24 hex digits) of the turbine spec hash, the case in file form (every key
explicit), the backend name and version, the kanewt version and a fingerprint of what determines the
simulation: by default the source files of the backend's package and of the harness modules it builds on
(:data:`SIMULATION_SOURCES`), so an edited model never reuses a stale result; a backend that declares
``Backend.fingerprint`` gives its own (``openfast``: the deck kanewt writes for the case, the files it names
and the executable's precision, so an OpenFAST run is keyed by turbine, case and OpenFAST version and is not
recomputed when kanewt's physics code changes). Both files are written atomically
(:func:`harness.atomicio.atomic_write`): a killed task leaves either nothing or a complete result. The
status is ``ok``, ``failed`` (exception or non-finite values; message and traceback kept) or ``unsupported``
(the backend cannot run this case yet: ``NotImplementedError``).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import importlib
import importlib.util
import json
import math
import os
import platform
import sys
import time
import traceback
from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.errors import KanewtError, OutFileError
from harness.paths import REPO_ROOT
from harness.results import Result, kanewt_version, load_result, write_out, write_outb
from harness.run.registry import Backend, SimOptions, get_backend
from harness.spec.cases import Case, case_from_dict

__all__ = [
    "STORE_FORMAT",
    "SIMULATION_SOURCES",
    "Task",
    "ResultStore",
    "default_store_root",
    "resolve_backend",
    "code_fingerprint",
    "classify_exception",
    "make_task",
    "execute",
    "get_or_run",
]

STORE_FORMAT = "kanewt-store-1"

#: Harness sources (relative to the repository root) every backend's results depend on.
SIMULATION_SOURCES = ("harness/physics", "harness/spec", "harness/deck", "harness/results",
                      "harness/run/runner.py", "harness/run/registry.py")

_ROOT = REPO_ROOT


def default_store_root() -> Path:
    """``$KANEWT_CACHE`` if set, else ``.kanewt-cache`` in the working directory."""
    env = os.environ.get("KANEWT_CACHE")
    return Path(env) if env else Path.cwd() / ".kanewt-cache"


# ============================================================================ backends and fingerprints
def _load_plugin_module(plugin: str) -> Any:
    """Import a plugin given as a ``.py`` path or a dotted module name."""
    if plugin.endswith(".py") or os.sep in plugin:
        path = Path(plugin).resolve()
        if not path.is_file():
            raise KanewtError(f"backend plugin {plugin}: file not found")
        name = "kanewt_plugin_" + hashlib.sha256(str(path).encode()).hexdigest()[:12]
        if name in sys.modules:
            return sys.modules[name]
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            raise KanewtError(f"backend plugin {plugin}: cannot be imported")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        try:
            spec.loader.exec_module(mod)
        except BaseException:
            del sys.modules[name]
            raise
        return mod
    return importlib.import_module(plugin)


def resolve_backend(name: str, plugin: str | None = None) -> Backend:
    """The backend ``name``: from the registry, or from ``plugin``'s ``backends()`` when given."""
    if plugin is None:
        return get_backend(name)
    mod = _load_plugin_module(plugin)
    fn = getattr(mod, "backends", None)
    if not callable(fn):
        raise KanewtError(f"backend plugin {plugin} defines no backends() function")
    found = {b.name: b for b in fn()}
    if name not in found:
        raise KanewtError(f"backend plugin {plugin} has no backend {name!r}; it defines "
                          f"{', '.join(sorted(found)) or 'none'}")
    return found[name]


def _source_files(backend: Backend) -> list[Path]:
    mod_name = getattr(backend.simulate, "__module__", None) or ""
    files: list[Path] = []
    mod = sys.modules.get(mod_name)
    mod_file = Path(getattr(mod, "__file__", "") or "")
    if mod_name.startswith("backends."):
        pkg = importlib.import_module(".".join(mod_name.split(".")[:2]))
        files.extend(sorted(Path(pkg.__file__).resolve().parent.rglob("*.py")))
    elif mod_file.is_file():
        files.append(mod_file.resolve())
    for rel in SIMULATION_SOURCES:
        p = _ROOT / rel
        files.extend(sorted(p.rglob("*.py")) if p.is_dir() else ([p] if p.is_file() else []))
    return files


@lru_cache(maxsize=32)
def _fingerprint_files(paths: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(p.encode())
        h.update(b"\0")
        h.update(Path(p).read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def code_fingerprint(backend: Backend) -> str:
    """SHA-256 (16 hex digits) of the backend's package sources and :data:`SIMULATION_SOURCES`."""
    files = _source_files(backend)
    rel = tuple(str(p) for p in files)
    return _fingerprint_files(rel)


def classify_exception(exc: BaseException) -> tuple[str, str]:
    """``("unsupported", why)`` for a feature the backend does not implement (``NotImplementedError``),
    else ``("failed", message)``; a missing or broken kanewt module is a failure, never "unsupported"."""
    if isinstance(exc, NotImplementedError):
        return "unsupported", f"not implemented: {exc}" if str(exc) else "not implemented"
    return "failed", f"{type(exc).__name__}: {exc}"


# ============================================================================ tasks
@dataclass(frozen=True)
class Task:
    """One (backend, case) simulation; plain data so it can be shipped to a Dask worker."""

    key: str
    backend: str
    case: dict[str, Any]
    spec_path: str | None = None
    plugin: str | None = None
    label: str = ""
    identity: dict[str, Any] = field(default_factory=dict)
    deck: str | None = None          # the turbine as an OpenFAST deck (instead of spec_path)

    @property
    def case_name(self) -> str:
        return str(self.case["name"])

    @property
    def tmax(self) -> float:
        return float(self.case["sim"]["tmax"])

    @property
    def cost(self) -> float:
        """Relative cost estimate: number of time steps."""
        return float(self.case["sim"]["tmax"]) / float(self.case["sim"]["dt"])

    def as_dict(self) -> dict[str, Any]:
        return {"key": self.key, "backend": self.backend, "case": self.case, "spec_path": self.spec_path,
                "plugin": self.plugin, "label": self.label, "identity": self.identity, "deck": self.deck}


def make_task(backend: str, case: Case, spec: Any, spec_path: str | None = None, plugin: str | None = None,
              label: str = "", deck: str | None = None) -> Task:
    """The task of running ``backend`` on ``case`` with turbine ``spec`` (read, where the task runs, from
    ``spec_path`` or ``deck``; the embedded turbine without either), with its store key."""
    from harness.spec import spec_hash

    be = resolve_backend(backend, plugin)
    code = be.fingerprint(spec, case) if be.fingerprint is not None else code_fingerprint(be)
    identity = {"format": STORE_FORMAT, "spec_hash": spec_hash(spec), "case": case.to_dict(),
                "backend": backend, "backend_version": be.version(), "kanewt_version": kanewt_version(),
                "code": code}
    blob = json.dumps(identity, sort_keys=True, separators=(",", ":")).encode()
    key = hashlib.sha256(blob).hexdigest()[:24]
    # the task carries absolute paths (wind files, controller library and input file) so that it runs from any
    # folder or worker; the key keeps the case as written
    return Task(key=key, backend=backend, case=case.to_dict(resolved=True), spec_path=spec_path, plugin=plugin,
                label=label or f"{backend}/{case.name}", identity=identity, deck=deck)


# ============================================================================ store
class ResultStore:
    """Results and status records under ``root/results``."""

    def __init__(self, root: str | os.PathLike[str] | None = None) -> None:
        self.root = Path(root) if root is not None else default_store_root()
        self.dir = self.root / "results"

    def record_path(self, key: str) -> Path:
        return self.dir / f"{key}.json"

    def record(self, key: str) -> dict[str, Any] | None:
        """The status record of ``key``, or ``None`` if the task has not finished."""
        p = self.record_path(key)
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None
        except (OSError, json.JSONDecodeError):
            return None  # unreadable record: treat as not finished (it is rewritten on the rerun)
        if doc.get("status") == "ok" and not (self.dir / str(doc.get("result_file", ""))).is_file():
            return None
        return doc

    def load(self, key: str) -> Result:
        """The stored result of a finished task (``status == "ok"``)."""
        rec = self.record(key)
        if rec is None or rec.get("status") != "ok":
            raise KanewtError(f"no stored result for key {key} in {self.dir}")
        result = load_result(self.dir / rec["result_file"])
        result.metadata["store_key"] = key
        return result

    def save(self, key: str, result: Result, record: dict[str, Any]) -> dict[str, Any]:
        """Write the result, then its record (atomically, in that order)."""
        self.dir.mkdir(parents=True, exist_ok=True)
        try:
            path = write_outb(result, self.dir / f"{key}.outb")
        except OutFileError:
            path = write_out(result, self.dir / f"{key}.out")
        rec = dict(record, status="ok", result_file=path.name)
        self._write_record(key, rec)
        return rec

    def save_status(self, key: str, record: dict[str, Any]) -> dict[str, Any]:
        """Write a ``failed``/``unsupported`` record."""
        self.dir.mkdir(parents=True, exist_ok=True)
        self._write_record(key, record)
        return record

    def _write_record(self, key: str, record: dict[str, Any]) -> None:
        with atomic_write(self.record_path(key)) as fh:
            json.dump(record, fh, indent=1, sort_keys=True, default=str)
            fh.write("\n")

    def records(self) -> Iterator[dict[str, Any]]:
        """Every readable status record."""
        if not self.dir.is_dir():
            return
        for p in sorted(self.dir.glob("*.json")):
            rec = self.record(p.stem)
            if rec is not None:
                yield rec


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


def _run(task: Task) -> Result:
    """Simulate ``task``; registry backends go through :func:`harness.run.runner.run_backend`."""
    from harness.run.inputs import load_spec
    from harness.run.runner import check_finite, git_commit, run_backend
    from harness.spec import spec_hash

    spec = load_spec(task.spec_path, task.deck)
    case = case_from_dict(task.case, f"task {task.label}")
    if task.plugin is None:
        return run_backend(task.backend, spec, case, quiet=True)
    backend = resolve_backend(task.backend, task.plugin)
    t0 = time.perf_counter()
    result = backend.simulate(spec, case, SimOptions())
    wall = time.perf_counter() - t0
    check_finite(result, task.backend)
    result.metadata.update({
        "backend": task.backend, "backend_version": backend.version(), "case": case.name,
        "spec_hash": spec_hash(spec), "spec_name": spec.name, "kanewt_version": kanewt_version(),
        "git_commit": git_commit(), "wall_time_s": wall, "created": _now(),
        "case_settings": case.to_dict(), "plugin": task.plugin})
    return result


def execute(task: Task | dict[str, Any], root: str | os.PathLike[str]) -> dict[str, Any]:
    """Run one task and store its result or failure; never raises for a failing simulation.

    This is the function the nightly ships to Dask workers. Returns the status record.
    """
    t = task if isinstance(task, Task) else Task(**task)
    store = ResultStore(root)
    base = {"format": STORE_FORMAT, "key": t.key, "backend": t.backend, "case": t.case_name,
            "label": t.label, "case_settings": t.case, "plugin": t.plugin, "identity": t.identity,
            "host": platform.node(), "pid": os.getpid(), "started": _now()}
    t0 = time.perf_counter()
    try:
        result = _run(t)
    except Exception as exc:  # noqa: BLE001 - a crashing backend is recorded, the others go on
        status, message = classify_exception(exc)
        tb = traceback.format_exception(exc)
        rec = dict(base, status=status, error={"type": type(exc).__name__, "message": message,
                                                "traceback": "".join(tb)[-4000:]},
                   elapsed_s=time.perf_counter() - t0, finished=_now())
        return store.save_status(t.key, rec)
    result.metadata["store_key"] = t.key
    rec = dict(base, wall_time_s=float(result.metadata.get("wall_time_s", math.nan)),
               elapsed_s=time.perf_counter() - t0, finished=_now(),
               spec_hash=result.metadata.get("spec_hash"),
               backend_version=result.metadata.get("backend_version"),
               git_commit=result.metadata.get("git_commit"))
    return store.save(t.key, result, rec)


def get_or_run(store: ResultStore, task: Task, run: bool = True, retry_failed: bool = False
               ) -> tuple[Result | None, dict[str, Any] | None]:
    """The stored result of ``task`` (running it in this process first when needed and ``run``).

    Returns ``(result, record)``; ``result`` is ``None`` for a failed/unsupported task, and both are
    ``None`` when the task has not run and ``run`` is false.
    """
    rec = store.record(task.key)
    if rec is not None and (rec.get("status") == "ok" or not retry_failed):
        return (store.load(task.key) if rec.get("status") == "ok" else None), rec
    if not run:
        return None, None
    rec = execute(task, store.root)
    return (store.load(task.key) if rec.get("status") == "ok" else None), rec
