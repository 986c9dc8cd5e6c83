"""``kanewt bench``: whole simulations of several backends against OpenFAST, side by side on this machine.

What is measured. For every case (default: the rated case ``rated_steady``, the ROSCO case ``rosco_16ms``
and the turbulent case ``turb_8ms_vs``; cases are found by name like ``--case`` anywhere,
:func:`harness.run.inputs.case_inputs`, so the shared ones need ``../shared``) and every backend (default:
``kane_native``, ``openfast``, ``exudyn``, ``reduced``), the wall time of
:func:`harness.run.runner.run_backend` over ``tmax`` simulated seconds: what a user waits for, including
OpenFAST's deck writing and output reading. The repeats alternate the backends run by run (repeat ``r``
runs them in the listed order rotated by ``r``), so a change of the machine's load spreads over all of
them instead of falling on one; the median and the spread ``max - min`` of the repeats are kept.

Warm start. Before the timed runs every (case, backend) runs 10 time steps untimed: numba compiles (or
loads its cache), DLLs and files are loaded, and a backend that cannot run the case is skipped with the
reason (a ``NotImplementedError`` is "unsupported", anything else "failed"). The timed runs therefore
exclude numba compilation; ``cold`` (``--cold``) measures the first run separately, in a fresh
subprocess with an empty ``NUMBA_CACHE_DIR`` (:mod:`harness.run.bench_cold`).

Ratios. ``openfast_speedup = median_OpenFAST / median_backend`` (how many times faster than OpenFAST;
OpenFAST's row is 1) exists only when OpenFAST ran the same case and record length in the same run; it is
never taken from a wall time measured elsewhere. ``sim_per_wall = tmax / median`` is the real-time factor.
OpenFAST is measured when its executable is found (``$KANEWT_OPENFAST`` or ``openfast`` on ``PATH``,
backends/openfast/executable.py), else skipped with that reason (:func:`openfast_status`).

The result document (schema :data:`harness.run.bench_results.SCHEMA`) also holds the machine
(:mod:`harness.run.machine`), its fingerprint, the software versions, the git commit, the date and the load
average before and after.
"""

from __future__ import annotations

import datetime as _dt
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from harness.errors import KanewtError
from harness.results import kanewt_version
from harness.run.machine import load_average, machine_fingerprint, machine_info, software_versions
from harness.run.progress import progress_bar
from harness.run.registry import available_backends, get_backend
from harness.run.runner import git_commit, run_backend
from harness.run.store import classify_exception
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

__all__ = ["DEFAULT_CASES", "DEFAULT_BACKENDS", "DEFAULT_REPEATS", "WARMUP_STEPS", "OPENFAST", "BenchCase",
           "BenchSettings", "openfast_status", "resolve_cases", "backend_order", "summarise_walls",
           "run_bench"]

#: The rated case, a ROSCO case and a turbulent case (issue 16).
DEFAULT_CASES = ("rated_steady", "rosco_16ms", "turb_8ms_vs")
#: kane_native against OpenFAST, exudyn and the reduced model.
DEFAULT_BACKENDS = ("kane_native", "openfast", "exudyn", "reduced")
DEFAULT_REPEATS = 3
#: Time steps of the untimed warm-up run of every (case, backend).
WARMUP_STEPS = 10
OPENFAST = "openfast"
_OPENFAST_HINT = "set KANEWT_OPENFAST=/path/to/openfast or put openfast on PATH"

Echo = Callable[[str], None]


@dataclass(frozen=True)
class BenchCase:
    """A case to measure: its turbine and case (``tmax`` already set), or why it cannot be run here."""

    name: str
    spec: TurbineSpec | None
    case: Case | None
    reason: str | None = None


@dataclass(frozen=True)
class BenchSettings:
    """What ``kanewt bench`` measures: case names, backend names, record length (None: each case's own),
    timed repeats per (case, backend), and whether the cold start is measured too."""

    cases: tuple[str, ...] = DEFAULT_CASES
    backends: tuple[str, ...] = DEFAULT_BACKENDS
    tmax: float | None = None
    repeats: int = DEFAULT_REPEATS
    cold: bool = False
    extra: dict[str, dict[str, str]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"cases": list(self.cases), "backends": list(self.backends), "tmax_s": self.tmax,
                "repeats": self.repeats, "cold": self.cold,
                "warmup": f"{WARMUP_STEPS} time steps of each (case, backend) untimed before the timed runs: "
                          "numba compilation is not in the timed runs" +
                          ("; cold start measured separately (fresh subprocess, empty NUMBA_CACHE_DIR)"
                           if self.cold else "; cold start not measured (--cold)")}


def openfast_status() -> tuple[str | None, str | None]:
    """``(version, None)`` when the openfast backend finds an OpenFAST executable, else ``(None, reason)``."""
    found = available_backends()
    if OPENFAST not in found:
        return None, "the openfast backend is not registered"
    version = found[OPENFAST].version()
    if not version or version == "not found":
        return None, f"no OpenFAST executable found ({_OPENFAST_HINT})"
    return version, None


def _rosco_reason(case: Case) -> str | None:
    """Why a case that calls ROSCO cannot run here (ROSCO not installed), else None."""
    if not (case.control.uses_dll and case.control.dll == "rosco"):
        return None
    from harness.physics.controller.rosco import find_rosco

    try:
        find_rosco()
    except KanewtError as exc:
        return f"ROSCO is not available: {exc}"
    return None


def resolve_cases(names: Sequence[str], tmax: float | None) -> list[BenchCase]:
    """The cases by name (built-in, declared or a reference's ``case.json``) with ``tmax`` applied; a case
    that is not found (``../shared`` absent) or needs ROSCO that is not installed carries the reason."""
    from harness.run.inputs import case_inputs

    out = []
    for name in names:
        try:
            spec, case = case_inputs(name)
        except KanewtError as exc:
            out.append(BenchCase(name, None, None, f"case not found: {exc}"))
            continue
        if tmax is not None:
            case = case.with_sim(tmax=float(tmax))
        reason = _rosco_reason(case)
        out.append(BenchCase(name, None if reason else spec, None if reason else case, reason))
    return out


def backend_order(backends: Sequence[str], repeat: int) -> list[str]:
    """The backends of repeat ``repeat`` (0-based): the list rotated left by ``repeat``."""
    n = len(backends)
    if n == 0:
        return []
    k = repeat % n
    return list(backends[k:]) + list(backends[:k])


def summarise_walls(walls: Sequence[float], tmax: float) -> dict[str, Any]:
    """Median, min, max, spread ``max - min`` (s and relative to the median) and ``tmax / median``."""
    if not walls:
        raise KanewtError("summarise_walls: no wall times")
    med = float(statistics.median(walls))
    lo, hi = float(min(walls)), float(max(walls))
    return {"walls_s": [float(w) for w in walls], "median_s": med, "min_s": lo, "max_s": hi,
            "spread_s": hi - lo, "spread_rel": (hi - lo) / med if med > 0 else None,
            "sim_per_wall": tmax / med if med > 0 else None}


def _warm_up(backend: str, bc: BenchCase, extra: dict[str, str]) -> str | None:
    """Run ``WARMUP_STEPS`` steps untimed; the reason when the backend cannot run the case, else None."""
    assert bc.case is not None and bc.spec is not None
    short = bc.case.with_sim(tmax=WARMUP_STEPS * bc.case.sim.dt)
    try:
        run_backend(backend, bc.spec, short, quiet=True, extra=extra)
    except Exception as exc:  # noqa: BLE001 - a backend that cannot run a case is skipped with the reason
        status, message = classify_exception(exc)
        return f"{status}: {message}"
    return None


def _runnable(settings: BenchSettings, cases: Sequence[BenchCase], echo: Echo
              ) -> tuple[dict[str, list[str]], list[dict[str, Any]], dict[str, Any]]:
    """Per runnable case, the backends that passed the warm-up; the skipped pairs; OpenFAST's status."""
    skipped: list[dict[str, Any]] = []
    of_version, of_reason = openfast_status() if OPENFAST in settings.backends else (None, None)
    known = available_backends()
    plan: dict[str, list[str]] = {}
    for bc in cases:
        if bc.reason:
            skipped.append({"case": bc.name, "backend": None, "reason": bc.reason})
            continue
        plan[bc.name] = []
        for b in settings.backends:
            reason = (f"unknown backend; available: {', '.join(sorted(known))}" if b not in known
                      else of_reason if b == OPENFAST and of_reason else None)
            if reason is None:
                echo(f"warm-up: {bc.name} {b} ({WARMUP_STEPS} steps)")
                reason = _warm_up(b, bc, settings.extra.get(b, {}))
            if reason:
                skipped.append({"case": bc.name, "backend": b, "reason": reason})
            else:
                plan[bc.name].append(b)
    status = {"measured": of_version is not None and OPENFAST in settings.backends, "version": of_version,
              "reason": of_reason if OPENFAST in settings.backends else "not requested (--backends)"}
    return plan, skipped, status


def _timed_runs(settings: BenchSettings, cases: dict[str, BenchCase], plan: dict[str, list[str]],
                echo: Echo, quiet: bool) -> dict[tuple[str, str], list[float]]:
    """The timed, alternating repeats: wall time (s) per (case, backend)."""
    walls: dict[tuple[str, str], list[float]] = {(c, b): [] for c, bs in plan.items() for b in bs}
    total = len(walls) * settings.repeats
    done = 0
    with progress_bar("kanewt bench", max(total, 1), quiet=quiet, min_seconds=0.0) as update:
        for name, backends in plan.items():
            bc = cases[name]
            assert bc.spec is not None and bc.case is not None
            for r in range(settings.repeats):
                for b in backend_order(backends, r):
                    t0 = time.perf_counter()
                    run_backend(b, bc.spec, bc.case, quiet=True, extra=settings.extra.get(b, {}))
                    wall = time.perf_counter() - t0
                    walls[(name, b)].append(wall)
                    done += 1
                    update(done, total)
                    echo(f"[{done}/{total}] {name} {b} repeat {r + 1}: {wall:.2f} s")
    return walls


def _rows(cases: dict[str, BenchCase], walls: dict[tuple[str, str], list[float]]) -> list[dict[str, Any]]:
    rows = []
    for (name, b), ws in walls.items():
        case = cases[name].case
        assert case is not None
        rows.append({"case": name, "backend": b, "tmax_s": case.sim.tmax, "dt_s": case.sim.dt,
                     "backend_version": get_backend(b).version(), **summarise_walls(ws, case.sim.tmax),
                     "openfast_speedup": None})
    for row in rows:
        of = walls.get((row["case"], OPENFAST))
        if of:
            row["openfast_speedup"] = float(statistics.median(of)) / row["median_s"]
    return rows


def run_bench(settings: BenchSettings, echo: Echo | None = None, quiet: bool = False) -> dict[str, Any]:
    """Measure ``settings`` and return the result document (not yet stored; see
    :func:`harness.run.bench_results.save_result`). ``echo`` gets one line per warm-up and timed run."""
    say: Echo = echo or (lambda _line: None)
    if settings.repeats < 1:
        raise KanewtError(f"kanewt bench: --repeats must be at least 1, found {settings.repeats}")
    if settings.tmax is not None and not settings.tmax > 0:
        raise KanewtError(f"kanewt bench: --tmax must be positive, found {settings.tmax}")
    info = machine_info()
    before = load_average()
    started = _dt.datetime.now(_dt.UTC)
    resolved = resolve_cases(settings.cases, settings.tmax)
    plan, skipped, of_status = _runnable(settings, resolved, say)
    by_name = {bc.name: bc for bc in resolved}
    walls = _timed_runs(settings, by_name, plan, say, quiet)
    cold: list[dict[str, Any]] = []
    if settings.cold:
        from harness.run.bench_cold import measure_cold

        cold = measure_cold(by_name, plan, say)
    for s in skipped:
        say(f"skipped: {s['case']} {s['backend'] or '(all backends)'}: {s['reason']}")
    return {
        "schema": "kanewt-bench-2",
        "created": started.isoformat(timespec="seconds"),
        "finished": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "git_commit": git_commit(), "kanewt_version": kanewt_version(),
        "machine": info, "fingerprint": machine_fingerprint(info), "software": software_versions(),
        "load_average": {"before": before, "after": load_average()},
        "settings": settings.as_dict(), "openfast": of_status,
        "rows": _rows(by_name, walls), "skipped": skipped, "cold": cold,
    }
