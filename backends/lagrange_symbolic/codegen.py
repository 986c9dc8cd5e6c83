"""From symbolic ``[M; f]`` to numbers: operation counts, one common-subexpression elimination, a casadi
SX function and (optionally) compiled C.

* Operation count: symengine's ``count_ops`` (the size of the expression *tree*: every arithmetic
  operation and function call counted each time it occurs, as sympy's ``count_ops`` does). "raw" is the
  count of the upper triangle of M and of f as derived; "after cse" is the total count of the cse
  replacements and the reduced expressions (each cse symbol a leaf).
* cse: ``symengine.cse`` once on the upper triangle of M and f together (same routine for every method).
* casadi: the cse result is translated into casadi ``SX``, one casadi operation per symengine node (no
  further symbolic work; the operations are issued level by level as vector operations, see
  :class:`_ToCasadi`) and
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
    """Translate symengine trees into casadi SX with a memo (one SX node per distinct subtree).

    Two passes, so that casadi is called once per (DAG level, operation) instead of once per node (the
    Python-to-casadi call overhead dominated the translation): :meth:`node` records each distinct subtree as
    an operation on earlier nodes, :meth:`values` evaluates the recorded operations level by level as
    elementwise operations on column vectors. Each node becomes the same scalar casadi operation, on the same
    operands in the same order, as a node-by-node translation would make (``a + b``, ``a * b``, ``1.0 / b``,
    ``b ** k``, ``sqrt``, ``sin``, ``cos``; an n-ary sum or product folded left to right), so the SX
    expressions, hence the numbers, are those of the node-by-node translation. Operations on numbers only
    are done at once in Python floats, as the node-by-node translation did."""

    def __init__(self, env: dict[Any, Any]) -> None:
        self.env = env
        self.memo: dict[Any, int] = {}
        self.value: list[Any] = []            # per node: SX or float once known, None while pending
        self.op: list[tuple[str, tuple[int, ...], Any] | None] = []
        self.level: list[int] = []

    def __call__(self, e: Any) -> int:
        """The node of ``e`` (translated on demand by :meth:`values`)."""
        hit = self.memo.get(e)
        if hit is not None:
            return hit
        out = self._convert(e)
        self.memo[e] = out
        return out

    def bind(self, sym: Any, node: int) -> None:
        """Let the symbol ``sym`` stand for ``node`` (a cse replacement)."""
        self.memo[sym] = node

    def _leaf(self, value: Any) -> int:
        self.value.append(value)
        self.op.append(None)
        self.level.append(0)
        return len(self.value) - 1

    def _apply(self, kind: str, args: tuple[int, ...], param: Any = None) -> int:
        vals = [self.value[a] for a in args]
        if all(v is not None and not isinstance(v, ca.SX) for v in vals):
            return self._leaf(_op(kind, vals, param))   # numbers only: done now, in Python
        self.value.append(None)
        self.op.append((kind, args, param))
        self.level.append(1 + max(self.level[a] for a in args))
        return len(self.value) - 1

    def _fold(self, kind: str, args: Sequence[Any]) -> int:
        nodes = [self(a) for a in args]
        out = nodes[0]
        for a in nodes[1:]:
            out = self._apply(kind, (out, a))
        return out

    def _convert(self, e: Any) -> int:
        if e.is_Symbol:
            try:
                return self._leaf(self.env[e])
            except KeyError:
                raise KeyError(f"symbol {e} has no value (not an input or a named constant)") from None
        if e.is_Number:
            return self._leaf(float(e))
        if e.is_Add:
            return self._fold("add", e.args)
        if e.is_Mul:
            return self._fold("mul", e.args)
        if e.is_Pow:
            base, ex = e.args
            b = self(base)
            if ex.is_Integer:
                k = int(ex)
                if k == -1:
                    return self._apply("inv", (b,))
                if k == 2:
                    return self._apply("mul", (b, b))
                if k == -2:
                    return self._apply("inv", (self._apply("mul", (b, b)),))
                return self._apply("pow", (b,), k)
            x = float(ex)
            if x == 0.5:
                return self._apply("sqrt", (b,))
            if x == -0.5:
                return self._apply("inv", (self._apply("sqrt", (b,)),))
            return self._apply("pow", (b,), x)
        name = type(e).__name__
        if name in ("sin", "cos"):
            return self._apply(name, (self(e.args[0]),))
        if name == "Pi":
            return self._leaf(float(np.pi))
        raise TypeError(f"cannot translate {name} ({e}) to casadi")

    def values(self, nodes: Sequence[int]) -> list[Any]:
        """The casadi values (SX, or float for a number) of ``nodes``, evaluating every pending node."""
        groups: dict[tuple[int, str, Any], list[int]] = {}
        for i, op in enumerate(self.op):
            if op is not None and self.value[i] is None:
                key = (self.level[i], op[0], op[2] if op[0] == "pow" else None)
                groups.setdefault(key, []).append(i)
        for key in sorted(groups, key=lambda k: k[0]):
            ids = groups[key]
            cols = [ca.vertcat(*[self.value[self.op[i][1][j]] for i in ids]) for j in range(len(self.op[ids[0]][1]))]
            out = _op(key[1], cols, key[2])
            for i, v in zip(ids, ca.vertsplit(out), strict=True):
                self.value[i] = v
        return [self.value[n] for n in nodes]


def _op(kind: str, args: Sequence[Any], param: Any) -> Any:
    """One operation of :class:`_ToCasadi`, on numbers (Python floats) or elementwise on SX column vectors."""
    if kind == "add":
        return args[0] + args[1]
    if kind == "mul":
        return args[0] * args[1]
    if kind == "inv":
        return 1.0 / args[0]
    if kind == "pow":
        return args[0] ** param
    return {"sqrt": ca.sqrt, "sin": ca.sin, "cos": ca.cos}[kind](args[0])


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
        conv.bind(sym, conv(expr))
    m, f = _mass_and_forcing(conv.values([conv(e) for e in red.exprs]), red.n)
    fun = ca.Function("Mf", [q16, u16, p], [m, f], ["q", "u", "p"], ["M", "f"])
    return NumericModel(fun, tuple(dofs), list(param_names), time.perf_counter() - t0, int(fun.n_instructions()))


def _mass_and_forcing(vals: Sequence[Any], n: int) -> tuple[Any, Any]:
    """The symmetric ``n x n`` SX mass matrix from the row-major upper triangle at the start of ``vals`` and the
    forcing column from the rest."""
    m = ca.SX.zeros(n, n)
    k = 0
    for i in range(n):
        for j in range(i, n):
            m[i, j] = vals[k]
            m[j, i] = vals[k]
            k += 1
    return m, (ca.vertcat(*vals[k:]) if n else ca.SX.zeros(0, 1))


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
    node (one casadi operation per distinct subtree: shared subtrees stay shared) and casadi's own ``cse``
    merges equal nodes. Numerically the same function as :func:`to_casadi` (checked in the tests), much
    cheaper to build for large Lagrange equations; used by the simulation backends, not by the cost
    measurement."""
    t0 = time.perf_counter()
    q16, u16, p, env = _inputs(param_names)
    conv = _ToCasadi(env)
    n = len(f)
    mm, ff = _mass_and_forcing(conv.values([conv(e) for e in upper(m)] + [conv(e) for e in f]), n)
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
