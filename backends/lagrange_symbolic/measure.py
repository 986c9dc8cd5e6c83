"""One derivation of the turbine measured stage by stage, in the current (fresh) process.

Run by :mod:`.worker` in a process of its own (the derivation-cost study of
:mod:`harness.studies.derivation_cost` starts it and enforces the wall budget). Stages, each timed and
written to the JSON record as soon as it ends (so a parent that kills the process at its budget still
learns how far it got): imports; kinematics (the shared description in the method's library);
derivation; export to plain symengine symbols (sympy methods); raw operation count; one
``symengine.cse``; casadi SX function; optional C code generation and gcc compilation; right-hand-side
timing (``du/dt = M^-1 f`` with a dense LU, casadi VM; and the compiled function if built). Memory is the
peak resident set size (``getrusage``, MB) above the baseline after all imports. Wall times (``*_s``)
and CPU times of the process (``*_cpu_s``, robust to other jobs on the shared cores) are both recorded;
right-hand-side times are per call in microseconds (``*_us``).
"""

from __future__ import annotations

import json
import os
import platform
import resource
import time
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.run.capabilities import MeasureJob

Record = dict[str, Any]


def _rss_mb() -> float:
    """Peak resident set size of this process so far (MB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class _Recorder:
    """The record of one measurement, rewritten atomically to ``path`` at every stage."""

    def __init__(self, path: Path, record: Record) -> None:
        self.path = path
        self.rec = record
        self.stage(record["stage"])

    def stage(self, name: str) -> None:
        """Enter stage ``name``: the record on disk says how far the measurement got."""
        self.rec["stage"] = name
        with atomic_write(self.path) as fh:
            fh.write(json.dumps(self.rec, indent=1))


def measure(job: MeasureJob) -> None:
    """Measure ``job.method`` on ``job.dofs``; the record (module docstring) ends with ``status = "ok"``."""
    import casadi as ca
    import symengine as se
    import sympy as sp

    from backends.lagrange_symbolic import codegen, derive, derive_symengine, derive_sympy  # noqa: F401
    from backends.lagrange_symbolic.dofsets import resolve_dofs
    from backends.lagrange_symbolic.numeric import constant_values_names

    # every import above counts in import_s, none in the stages
    label, dofs = resolve_dofs(job.dofs)
    names = constant_values_names()
    import_s = time.perf_counter() - job.started
    base = _rss_mb()
    rec = _Recorder(Path(job.out), {
        "method": job.method, "dof_set": label, "dofs": list(dofs), "n_dof": len(dofs), "status": "running",
        "stage": "kinematics", "import_s": import_s, "baseline_rss_mb": base,
        "versions": {"python": platform.python_version(), "sympy": sp.__version__, "symengine": se.__version__,
                     "casadi": ca.__version__}, "pythonhashseed": os.environ.get("PYTHONHASHSEED"),
    })
    m, f = _derive(job.method, dofs, rec, base)
    rec.stage("count")
    rec.rec["ops_raw"] = codegen.count_ops(codegen.upper(m) + list(f))
    rec.stage("cse")
    c0 = time.process_time()
    red = codegen.reduce(m, f, count_raw=False)
    rec.rec.update(cse_s=red.cse_s, cse_cpu_s=time.process_time() - c0, ops_cse=red.ops_cse,
                   n_cse_symbols=len(red.replacements))
    rec.stage("casadi")
    nm = codegen.to_casadi(red, dofs, names)
    rec.rec.update(casadi_build_s=nm.build_s, casadi_instructions=nm.n_instructions)
    if job.save:
        nm.function.save(job.save)
    _time_rhs(nm, dofs, names, job, rec)
    rec.rec.update(peak_rss_mb=_rss_mb() - base, total_s=time.perf_counter() - job.started,
                   total_cpu_s=time.process_time(), status="ok")
    rec.stage("done")


def _derive(method: str, dofs: tuple[str, ...], rec: _Recorder, base_rss_mb: float) -> tuple[Any, Any]:
    """The kinematics, derivation and (sympy methods) export stages; ``(M, f)`` in plain symengine
    symbols."""
    from backends.lagrange_symbolic.derive import build_description
    from backends.lagrange_symbolic.derive_symengine import kane_se, lagrange_se
    from backends.lagrange_symbolic.derive_sympy import export, kanes_method, lagranges_method

    t0, c0 = time.perf_counter(), time.process_time()
    desc, back = build_description(method, dofs)
    rec.rec.update(kinematics_s=time.perf_counter() - t0, kinematics_cpu_s=time.process_time() - c0)
    rec.stage("derive")
    t0, c0 = time.perf_counter(), time.process_time()
    derivations = {"lagrange_se": lagrange_se, "kane_se": kane_se, "lagrange": lagranges_method,
                   "kane": kanes_method}
    m, f = derivations[method](desc)
    rec.rec.update(derive_s=time.perf_counter() - t0, derive_cpu_s=time.process_time() - c0,
                   peak_rss_derive_mb=_rss_mb() - base_rss_mb)
    if method not in ("lagrange", "kane"):
        rec.rec["export_s"] = rec.rec["export_cpu_s"] = 0.0
        return m, f
    rec.stage("export")
    t0, c0 = time.perf_counter(), time.process_time()
    m, f = export(m, f, back)
    rec.rec.update(export_s=time.perf_counter() - t0, export_cpu_s=time.process_time() - c0)
    return m, f


def _time_rhs(nm: Any, dofs: tuple[str, ...], names: list[str], job: MeasureJob, rec: _Recorder) -> None:
    """The optional C compile stage and the right-hand-side timings at a random state of the embedded
    turbine (seeded: the same state in every measurement)."""
    import numpy as np

    from backends.lagrange_symbolic import codegen
    from backends.lagrange_symbolic.constants import constant_values
    from harness.physics.structure import turbine_parameters
    from harness.spec import default_spec
    from harness.spec.dofs import DOF_NAMES

    rhs = codegen.rhs_function(nm)
    vals = constant_values(turbine_parameters(default_spec()))
    p = np.array([vals[k] for k in names])
    q16 = np.zeros(len(DOF_NAMES))
    u16 = np.zeros(len(DOF_NAMES))
    rng = np.random.default_rng(1)
    act = [DOF_NAMES.index(d) for d in dofs]
    q16[act] = 0.05 * rng.standard_normal(len(act))
    u16[act] = 0.05 * rng.standard_normal(len(act))
    q16[DOF_NAMES.index("GeAz")] = 1.0
    u16[DOF_NAMES.index("GeAz")] = 1.27
    rec.stage("compile" if job.compile_c else "rhs")
    if job.compile_c:
        comp = codegen.compile_c(nm.function)
        rec.rec.update(codegen_s=comp.codegen_s, compile_s=comp.compile_s, code_bytes=comp.code_bytes)
        rec.stage("rhs")
        check = np.array(comp.function(q16, u16, p)[1]) - np.array(nm.function(q16, u16, p)[1])
        rec.rec["compiled_max_abs_diff_f"] = float(np.abs(check).max())
        c_rhs = codegen.rhs_function(codegen.NumericModel(comp.function, nm.dofs, nm.param_names, 0.0, 0))
        single, batched = codegen.time_per_call(c_rhs, [q16, u16, p], min_time=job.rhs_time)
        rec.rec.update(rhs_call_c_us=single * 1e6, rhs_eval_c_us=batched * 1e6)
    single, batched = codegen.time_per_call(rhs, [q16, u16, p], min_time=job.rhs_time)
    rec.rec.update(rhs_call_us=single * 1e6, rhs_eval_us=batched * 1e6)
