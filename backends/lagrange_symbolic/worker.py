"""One measured derivation, run in a fresh process (``python -m backends.lagrange_symbolic.worker``).

Stages, each timed and written to the JSON record as soon as it ends (so a parent that kills the process
at its budget still learns how far it got): imports; kinematics (the shared description in the method's
library); derivation; export to plain symengine symbols (sympy methods); raw operation count; one
``symengine.cse``; casadi SX function; optional C code generation and gcc compilation; right-hand-side
timing (``du/dt = M^-1 f`` with a dense LU, casadi VM; and the compiled function if built). Memory is the
peak resident set size (``getrusage``) above the baseline after all imports. Wall times (``*_s``) and CPU
times of the process (``*_cpu_s``, robust to other jobs on the shared cores) are both recorded.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import time
from pathlib import Path
from typing import Any

T_START = time.perf_counter()


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _write(path: Path, record: dict[str, Any]) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}")
    tmp.write_text(json.dumps(record, indent=1))
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--method", required=True)
    ap.add_argument("--dofs", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--compile", action="store_true")
    ap.add_argument("--save", default=None, help="save the casadi Mf function here")
    ap.add_argument("--rhs-time", type=float, default=0.3, help="seconds spent timing the rhs")
    args = ap.parse_args(argv)
    out = Path(args.out)

    import casadi as ca
    import numpy as np
    import symengine as se
    import sympy as sp

    from backends.lagrange_symbolic import codegen
    from backends.lagrange_symbolic.derive import build_description
    from backends.lagrange_symbolic.derive_symengine import kane_se, lagrange_se
    from backends.lagrange_symbolic.derive_sympy import export, kanes_method, lagranges_method
    from backends.lagrange_symbolic.dofsets import resolve_dofs
    from backends.lagrange_symbolic.numeric import constant_values_names
    from harness.spec.dofs import DOF_NAMES

    label, dofs = resolve_dofs(args.dofs)
    names = constant_values_names()
    import_s = time.perf_counter() - T_START
    base = _rss_mb()
    rec: dict[str, Any] = {
        "method": args.method, "dof_set": label, "dofs": list(dofs), "n_dof": len(dofs), "status": "running",
        "stage": "kinematics", "import_s": import_s, "baseline_rss_mb": base,
        "versions": {"python": platform.python_version(), "sympy": sp.__version__, "symengine": se.__version__,
                     "casadi": ca.__version__}, "pythonhashseed": os.environ.get("PYTHONHASHSEED"),
    }
    _write(out, rec)

    t0, c0 = time.perf_counter(), time.process_time()
    desc, back = build_description(args.method, dofs)
    rec["kinematics_s"] = time.perf_counter() - t0
    rec["kinematics_cpu_s"] = time.process_time() - c0
    rec["stage"] = "derive"
    _write(out, rec)

    t0, c0 = time.perf_counter(), time.process_time()
    if args.method == "lagrange_se":
        m, f = lagrange_se(desc)
    elif args.method == "kane_se":
        m, f = kane_se(desc)
    elif args.method == "lagrange":
        ms, fs = lagranges_method(desc)
    else:
        ms, fs = kanes_method(desc)
    rec["derive_s"] = time.perf_counter() - t0
    rec["derive_cpu_s"] = time.process_time() - c0
    rec["peak_rss_derive_mb"] = _rss_mb() - base
    if args.method in ("lagrange", "kane"):
        rec["stage"] = "export"
        _write(out, rec)
        t0, c0 = time.perf_counter(), time.process_time()
        m, f = export(ms, fs, back)
        rec["export_s"] = time.perf_counter() - t0
        rec["export_cpu_s"] = time.process_time() - c0
    else:
        rec["export_s"] = rec["export_cpu_s"] = 0.0
    rec["stage"] = "count"
    _write(out, rec)

    exprs = codegen.upper(m) + list(f)
    rec["ops_raw"] = codegen.count_ops(exprs)
    rec["stage"] = "cse"
    _write(out, rec)
    c0 = time.process_time()
    red = codegen.reduce(m, f, count_raw=False)
    rec["cse_s"] = red.cse_s
    rec["cse_cpu_s"] = time.process_time() - c0
    rec["ops_cse"] = red.ops_cse
    rec["n_cse_symbols"] = len(red.replacements)
    rec["stage"] = "casadi"
    _write(out, rec)

    nm = codegen.to_casadi(red, dofs, names)
    rec["casadi_build_s"] = nm.build_s
    rec["casadi_instructions"] = nm.n_instructions
    if args.save:
        nm.function.save(args.save)
    rhs = codegen.rhs_function(nm)
    from backends.lagrange_symbolic.constants import constant_values
    from harness.physics.structure import turbine_parameters
    from harness.spec import default_spec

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
    rec["stage"] = "compile" if args.compile else "rhs"
    _write(out, rec)
    if args.compile:
        comp = codegen.compile_c(nm.function)
        rec["codegen_s"] = comp.codegen_s
        rec["compile_s"] = comp.compile_s
        rec["code_bytes"] = comp.code_bytes
        rec["stage"] = "rhs"
        _write(out, rec)
        check = np.array(comp.function(q16, u16, p)[1]) - np.array(nm.function(q16, u16, p)[1])
        rec["compiled_max_abs_diff_f"] = float(np.abs(check).max())
        c_rhs = codegen.rhs_function(codegen.NumericModel(comp.function, nm.dofs, nm.param_names, 0.0, 0))
        single, batched = codegen.time_per_call(c_rhs, [q16, u16, p], min_time=args.rhs_time)
        rec["rhs_call_c_us"] = single * 1e6
        rec["rhs_eval_c_us"] = batched * 1e6
    single, batched = codegen.time_per_call(rhs, [q16, u16, p], min_time=args.rhs_time)
    rec["rhs_call_us"] = single * 1e6
    rec["rhs_eval_us"] = batched * 1e6
    rec["peak_rss_mb"] = _rss_mb() - base
    rec["total_s"] = time.perf_counter() - T_START
    rec["total_cpu_s"] = time.process_time()
    rec["status"] = "ok"
    rec["stage"] = "done"
    _write(out, rec)
    return 0


if __name__ == "__main__":
    sys.exit(main())
