"""One derivation measurement in a fresh subprocess, with a wall-clock budget.

A fresh interpreter per measurement keeps sympy's caches (and symengine's) from carrying over between
runs, and lets the budget be enforced by killing the process. ``PYTHONHASHSEED=0`` makes the expression
construction order, hence the operation counts, reproducible. The process is the backend's worker
(``Derivation.worker``), given a :class:`harness.run.capabilities.MeasureJob` as JSON.
"""

from __future__ import annotations

import dataclasses
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from harness.errors import KanewtError
from harness.paths import REPO_ROOT
from harness.run.capabilities import Derivation, MeasureJob

#: The backend whose derivations the study measures by default.
DEFAULT_BACKEND = "lagrange_symbolic"


def symbolic_derivation(backend: str = DEFAULT_BACKEND) -> Derivation:
    """The ``derivation`` capability of the registered backend ``backend``."""
    from harness.run.registry import get_backend

    found = get_backend(backend).derivation
    if found is None:
        raise KanewtError(f"backend {backend} has no symbolic derivation to measure")
    return found


def run_one(derivation: Derivation, method: str, dofs: str, budget_s: float = 1800.0, compile_c: bool = False,
            save: str | os.PathLike[str] | None = None, nice: int = 0, rhs_time: float = 0.3) -> dict[str, Any]:
    """Measure ``method`` on the DOF set ``dofs`` (name or comma list) in a subprocess.

    Returns the worker's record with ``status`` ``ok``, ``timeout`` (``budget_s`` exceeded; the record
    says which ``stage`` was running: ``startup`` when the worker was killed before it wrote its first record,
    i.e. still starting the interpreter and importing) or ``error`` (``error`` holds the end of stderr), plus
    ``wall_s`` and ``child_cpu_s`` (CPU time of the whole process, also of a killed one; s)."""
    if method not in derivation.methods:
        raise KanewtError(f"unknown derivation method {method!r}; known: {', '.join(derivation.methods)}")
    label, dof_list = derivation.resolve_dofs(dofs)
    with tempfile.TemporaryDirectory(prefix="kanewt_derive_") as tmp:
        out = Path(tmp) / "record.json"
        job = MeasureJob(method=method, dofs=dofs, out=str(out), compile_c=compile_c, rhs_time=rhs_time,
                         save=None if save is None else str(save))
        doc = {k: v for k, v in dataclasses.asdict(job).items() if k != "started"}
        cmd = [sys.executable, "-m", derivation.worker, json.dumps(doc)]
        if nice:
            cmd = ["nice", "-n", str(int(nice)), *cmd]
        env = dict(os.environ, PYTHONHASHSEED="0", OMP_NUM_THREADS="1")
        env["PYTHONPATH"] = str(REPO_ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        t0 = time.perf_counter()
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        status, err = "ok", ""
        try:
            proc = subprocess.run(cmd, cwd=str(REPO_ROOT), env=env, capture_output=True, text=True,
                                  timeout=budget_s, check=False)
            if proc.returncode != 0:
                status, err = "error", proc.stderr[-3000:]
        except subprocess.TimeoutExpired:
            status = "timeout"
        wall = time.perf_counter() - t0
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        child_cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
        record: dict[str, Any] = {}
        if out.is_file():
            try:
                record = json.loads(out.read_text())
            except json.JSONDecodeError:
                record = {}
    record.setdefault("method", method)
    record.setdefault("dof_set", label)
    record.setdefault("dofs", list(dof_list))
    record.setdefault("n_dof", len(dof_list))
    record.update(wall_s=wall, child_cpu_s=child_cpu, budget_s=float(budget_s))
    if status != "ok" or record.get("status") != "ok":
        record["status"] = status if status != "ok" else "error"
        if status == "timeout":
            record.setdefault("stage", "startup")
        if err:
            record["error"] = err
    return record
