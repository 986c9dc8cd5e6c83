"""Cold start of ``kanewt bench --cold``: the first run of a backend in a fresh process, numba cache empty.

``python -m harness.run.bench_cold [--out OUT] BACKEND CASE TMAX`` does what the first ``kanewt simulate``
on a fresh clone does: imports kanewt, resolves the case by name (:func:`harness.run.inputs.case_inputs`),
runs it once over ``TMAX`` s, writes the ``.out`` file ``OUT`` (the parent always asks for it) and prints one
JSON line ``{"import_s", "simulate_s", "write_s"}``: the import time of the harness and the backend's
registry, the wall time of :func:`harness.run.runner.run_backend` (numba compilation included) and of writing
the ``.out``. The parent (:func:`measure_cold`) starts it with ``NUMBA_CACHE_DIR`` set to a new empty folder,
so every ``cache=True`` kernel compiles again, and ``PYTHONPATH`` starting with this checkout, and measures
the whole process: ``process_s`` the wall time of interpreter start, imports, compilation, the run and the
file; ``cpu_s`` the user + system CPU time of the process and any it started (:func:`resource.getrusage`
``RUSAGE_CHILDREN``), the figure that does not depend on the load of a shared machine. OpenFAST compiles
nothing at run time, so it has no cold start here.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from harness.errors import KanewtError
from harness.paths import REPO_ROOT

__all__ = ["COLD_BACKENDS_EXCLUDED", "cold_command", "measure_cold", "main"]

#: Backends without a just-in-time compilation step.
COLD_BACKENDS_EXCLUDED = ("openfast",)
#: A cold run that takes longer than this (s) is stopped and recorded as failed.
COLD_TIMEOUT_S = 3600.0


def cold_command(backend: str, case: str, tmax: float, out: str | None = None) -> list[str]:
    """The subprocess command of one cold run (writing the ``.out`` file ``out`` if given)."""
    return [sys.executable, "-m", "harness.run.bench_cold", *(["--out", out] if out else []), backend, case,
            repr(float(tmax))]


def _children_cpu_s() -> float:
    """User + system CPU time (s) of the finished child processes so far."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _cold_env(cache_dir: str) -> dict[str, str]:
    env = dict(os.environ)
    env["NUMBA_CACHE_DIR"] = cache_dir
    env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return env


def _one_cold(backend: str, case: str, tmax: float) -> dict[str, Any]:
    """Run one cold subprocess; the measured times or the failure."""
    row: dict[str, Any] = {"case": case, "backend": backend, "tmax_s": tmax, "numba_cache": "empty"}
    with tempfile.TemporaryDirectory(prefix="kanewt-numba-cold-") as cache:
        out = os.path.join(cache, f"{case}.out")
        t0, cpu0 = time.perf_counter(), _children_cpu_s()
        try:
            proc = subprocess.run(cold_command(backend, case, tmax, out), env=_cold_env(cache), capture_output=True,
                                  text=True, timeout=COLD_TIMEOUT_S, check=False, cwd=REPO_ROOT)
        except subprocess.TimeoutExpired:
            return {**row, "error": f"no result within {COLD_TIMEOUT_S:.0f} s"}
        row["process_s"] = time.perf_counter() - t0
        row["cpu_s"] = _children_cpu_s() - cpu0
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = " ".join((proc.stderr or proc.stdout).split())[-300:]
        return {**row, "error": f"exit code {proc.returncode}: {tail}"}
    row.update(json.loads(lines[-1]))
    return row


def measure_cold(cases: Mapping[str, Any], plan: Mapping[str, Sequence[str]],
                 echo: Callable[[str], None]) -> list[dict[str, Any]]:
    """One cold run of every planned (case, backend) but OpenFAST; ``cases[name].case.sim.tmax`` is used."""
    rows = []
    for name, backends in plan.items():
        tmax = float(cases[name].case.sim.tmax)
        for b in backends:
            if b in COLD_BACKENDS_EXCLUDED:
                continue
            echo(f"cold start: {name} {b} (fresh process, empty NUMBA_CACHE_DIR)")
            row = _one_cold(b, name, tmax)
            echo(f"cold start: {name} {b}: " + (f"{row['process_s']:.2f} s wall, {row['cpu_s']:.1f} s CPU"
                                                if "error" not in row else row["error"]))
            rows.append(row)
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """``[--out OUT] BACKEND CASE TMAX``: one run (written to ``OUT``), its times printed as a JSON line."""
    args = list(sys.argv[1:] if argv is None else argv)
    out = None
    if args[:1] == ["--out"] and len(args) > 1:
        out, args = args[1], args[2:]
    if len(args) != 3:
        print("usage: python -m harness.run.bench_cold [--out OUT] BACKEND CASE TMAX", file=sys.stderr)
        return 2
    backend, case_name, tmax = args[0], args[1], float(args[2])
    t0 = time.perf_counter()
    from harness.results import write_out
    from harness.run.inputs import case_inputs
    from harness.run.registry import get_backend
    from harness.run.runner import run_backend

    get_backend(backend)
    import_s = time.perf_counter() - t0
    try:
        spec, case = case_inputs(case_name)
        t1 = time.perf_counter()
        result = run_backend(backend, spec, case.with_sim(tmax=tmax), quiet=True)
        t2 = time.perf_counter()
        if out is not None:
            write_out(result, out)
    except KanewtError as exc:
        print(f"kanewt bench --cold: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({"import_s": import_s, "simulate_s": t2 - t1, "write_s": time.perf_counter() - t2}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
