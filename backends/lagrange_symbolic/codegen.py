"""From symbolic ``[M; f]`` to numbers: operation counts, one common-subexpression elimination, a casadi
SX function and (optionally) compiled C.

* Operation count: symengine's ``count_ops`` (the size of the expression *tree*: every arithmetic
  operation and function call counted each time it occurs, as sympy's ``count_ops`` does). "raw" is the
  count of the upper triangle of M and of f as derived; "after cse" is the total count of the cse
  replacements and the reduced expressions (each cse symbol a leaf).
* cse: ``symengine.cse`` once on the upper triangle of M and f together (same routine for every method).
* casadi: the cse result is translated node by node into casadi ``SX`` (no further symbolic work) and
  wrapped in ``Function("Mf", [q16, u16, p], [M, f])``; ``q16``/``u16`` are the full 16-vectors in kanewt
  order, ``p`` the named constants in :func:`.constants.constant_values` order.
* C: ``Function.generate`` and ``gcc -O1 -shared``; the library is loaded back with ``casadi.external``.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import symengine as se

from harness.spec.dofs import DOF_NAMES


def count_ops(exprs: Sequence[Any]) -> int:
    """Tree operation count of a list of symengine expressions."""
    return int(sum(se.count_ops(e) for e in exprs))


def upper(m: Sequence[Sequence[Any]]) -> list[Any]:
    n = len(m)
    return [m[i][j] for i in range(n) for j in range(i, n)]


@dataclass
class Reduced:
    """``[M upper; f]`` after one cse: ``replacements`` [(symbol, expr)] then ``exprs``."""

    n: int
    replacements: list[tuple[Any, Any]]
    exprs: list[Any]
    cse_s: float
    ops_raw: int
    ops_cse: int
    extra: dict[str, float] = field(default_factory=dict)


def reduce(m: Sequence[Sequence[Any]], f: Sequence[Any], count_raw: bool = True) -> Reduced:
    """Count, cse and count again."""
    exprs = upper(m) + list(f)
    raw = count_ops(exprs) if count_raw else -1
    t0 = time.perf_counter()
    repl, red = se.cse(exprs)
    cse_s = time.perf_counter() - t0
    ops = count_ops([e for _, e in repl]) + count_ops(red)
    return Reduced(len(f), list(repl), list(red), cse_s, raw, ops)


class _ToCasadi:
    """Translate symengine trees into casadi SX with a memo (one SX node per distinct subtree)."""

    def __init__(self, env: dict[Any, Any]) -> None:
        self.env = env
        self.memo: dict[Any, Any] = {}

    def __call__(self, e: Any) -> Any:
        hit = self.memo.get(e)
        if hit is not None:
            return hit
        out = self._convert(e)
        self.memo[e] = out
        return out

    def _convert(self, e: Any) -> Any:
        if e.is_Symbol:
            try:
                return self.env[e]
            except KeyError:
                raise KeyError(f"symbol {e} has no value (not an input or a named constant)") from None
        if e.is_Number:
            return float(e)
        if e.is_Add:
            args = [self(a) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = out + a
            return out
        if e.is_Mul:
            args = [self(a) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = out * a
            return out
        if e.is_Pow:
            base, ex = e.args
            b = self(base)
            if ex.is_Integer:
                k = int(ex)
                if k == -1:
                    return 1.0 / b
                if k == 2:
                    return b * b
                if k == -2:
                    return 1.0 / (b * b)
                return b ** k
            x = float(ex)
            if x == 0.5:
                return ca.sqrt(b)
            if x == -0.5:
                return 1.0 / ca.sqrt(b)
            return b ** x
        name = type(e).__name__
        if name == "sin":
            return ca.sin(self(e.args[0]))
        if name == "cos":
            return ca.cos(self(e.args[0]))
        if name == "Pi":
            return float(np.pi)
        raise TypeError(f"cannot translate {name} ({e}) to casadi")


@dataclass
class NumericModel:
    """A casadi ``Function("Mf", [q16, u16, p], [M, f])`` and its metadata."""

    function: ca.Function
    dofs: tuple[str, ...]
    param_names: list[str]
    build_s: float
    n_instructions: int


def to_casadi(red: Reduced, dofs: Sequence[str], param_names: Sequence[str]) -> NumericModel:
    """The casadi SX function of a cse-reduced ``[M; f]``."""
    t0 = time.perf_counter()
    q16, u16, p, env = _inputs(param_names)
    conv = _ToCasadi(env)
    for sym, expr in red.replacements:
        env[sym] = conv(expr)
    vals = [conv(e) for e in red.exprs]
    n = red.n
    m = ca.SX.zeros(n, n)
    k = 0
    for i in range(n):
        for j in range(i, n):
            m[i, j] = vals[k]
            m[j, i] = vals[k]
            k += 1
    f = ca.vertcat(*vals[k:]) if n else ca.SX.zeros(0, 1)
    fun = ca.Function("Mf", [q16, u16, p], [m, f], ["q", "u", "p"], ["M", "f"])
    return NumericModel(fun, tuple(dofs), list(param_names), time.perf_counter() - t0, int(fun.n_instructions()))


def _inputs(param_names: Sequence[str]) -> tuple[Any, Any, Any, dict[Any, Any]]:
    q16 = ca.SX.sym("q", len(DOF_NAMES))
    u16 = ca.SX.sym("u", len(DOF_NAMES))
    p = ca.SX.sym("p", len(param_names))
    env: dict[Any, Any] = {}
    for i, d in enumerate(DOF_NAMES):
        env[se.Symbol(f"q_{d}")] = q16[i]
        env[se.Symbol(f"u_{d}")] = u16[i]
    for i, name in enumerate(param_names):
        env[se.Symbol(name)] = p[i]
    return q16, u16, p, env


def direct_casadi(m: Sequence[Sequence[Any]], f: Sequence[Any], dofs: Sequence[str],
                  param_names: Sequence[str]) -> NumericModel:
    """The casadi function of ``[M; f]`` without symengine's cse: the expression DAG is translated node by
    node (shared subtrees stay shared) and casadi's own ``cse`` merges equal nodes. Numerically the same
    function as :func:`to_casadi` (checked in the tests), much cheaper to build for large Lagrange
    equations; used by the simulation backends, not by the cost measurement."""
    t0 = time.perf_counter()
    q16, u16, p, env = _inputs(param_names)
    conv = _ToCasadi(env)
    n = len(f)
    mm = ca.SX.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            mm[i, j] = conv(m[i][j])
            mm[j, i] = mm[i, j]
    ff = ca.vertcat(*[conv(e) for e in f]) if n else ca.SX.zeros(0, 1)
    out = ca.cse(ca.vertcat(ca.vec(mm), ff))
    mm, ff = ca.reshape(out[: n * n], n, n), out[n * n:]
    fun = ca.Function("Mf", [q16, u16, p], [mm, ff], ["q", "u", "p"], ["M", "f"])
    return NumericModel(fun, tuple(dofs), list(param_names), time.perf_counter() - t0, int(fun.n_instructions()))


def rhs_function(model: NumericModel) -> ca.Function:
    """``Function("rhs", [q16, u16, p], [du/dt over the active DOFs])``, ``du/dt = M^-1 f`` by a dense LU
    (casadi linsol ``lapacklu``) inside the function."""
    q = ca.MX.sym("q", len(DOF_NAMES))
    u = ca.MX.sym("u", len(DOF_NAMES))
    p = ca.MX.sym("p", len(model.param_names))
    m, f = model.function(q, u, p)
    solver = ca.Linsol("lu", "lapacklu", m.sparsity())
    acc = solver.solve(m, f)
    return ca.Function("rhs", [q, u, p], [acc], ["q", "u", "p"], ["udot"])


@dataclass
class Compiled:
    function: ca.Function
    codegen_s: float
    compile_s: float
    code_bytes: int


def compile_c(fun: ca.Function, workdir: str | os.PathLike[str] | None = None, opt: str = "-O1") -> Compiled:
    """C code generation of ``fun`` and compilation with gcc into a shared library loaded back."""
    tmp = Path(workdir) if workdir is not None else Path(tempfile.mkdtemp(prefix="kanewt_cg_"))
    tmp.mkdir(parents=True, exist_ok=True)
    name = f"{fun.name()}_{os.getpid()}_{int(time.time() * 1e6) % 10**9}"
    t0 = time.perf_counter()
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    cg.add(fun)
    cg.generate(str(tmp) + os.sep)
    t1 = time.perf_counter()
    src = tmp / f"{name}.c"
    lib = tmp / f"{name}.so"
    proc = subprocess.run(["gcc", opt, "-shared", "-fPIC", "-o", str(lib), str(src), "-lm"],
                          capture_output=True, text=True, check=False)
    t2 = time.perf_counter()
    if proc.returncode != 0:
        raise RuntimeError(f"gcc failed on {src}: {proc.stderr[:2000]}")
    ext = ca.external(fun.name(), str(lib))
    return Compiled(ext, t1 - t0, t2 - t1, src.stat().st_size)


def time_per_call(fun: ca.Function, args: Sequence[np.ndarray], min_time: float = 0.2,
                  batch: int = 1000) -> tuple[float, float]:
    """``(single_call_s, batched_s)``: wall time per evaluation of ``fun`` called from Python one state at a
    time (includes Python/casadi call overhead) and per evaluation inside ``fun.map(batch)`` (the
    function's own cost). Medians over repeats lasting at least ``min_time`` each."""
    dm = [ca.DM(a) for a in args]
    fun(*dm)
    reps = []
    for _ in range(3):
        k, t0 = 0, time.perf_counter()
        while True:
            fun(*dm)
            k += 1
            el = time.perf_counter() - t0
            if el >= min_time / 3 and k >= 5:
                break
        reps.append(el / k)
    mapped = fun.map(batch)
    big = [ca.DM(np.tile(np.asarray(a, dtype=float).reshape(-1, 1), (1, batch))) for a in args]
    mapped(*big)
    breps = []
    for _ in range(3):
        k, t0 = 0, time.perf_counter()
        while True:
            mapped(*big)
            k += 1
            el = time.perf_counter() - t0
            if el >= min_time / 3 and k >= 2:
                break
        breps.append(el / (k * batch))
    return float(np.median(reps)), float(np.median(breps))
