"""The level-by-level symengine-to-casadi translation (:mod:`backends.lagrange_symbolic.codegen`) builds the
same casadi function as a plain node-by-node translation: the serialized functions (instructions, constants,
operand order) are identical, so the symbolic models' numbers do not depend on how the translation is
batched."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import pytest

from backends.lagrange_symbolic import codegen
from backends.lagrange_symbolic.derive import derive
from backends.lagrange_symbolic.dofsets import DOF_SETS
from backends.lagrange_symbolic.numeric import constant_values_names


def _node_by_node(env: dict[Any, Any]):
    """Reference translator: one casadi operation per symengine node, recursively, with a memo."""
    memo: dict[Any, Any] = {}

    def conv(e: Any) -> Any:
        if e in memo:
            return memo[e]
        if e.is_Symbol:
            out = env[e]
        elif e.is_Number:
            out = float(e)
        elif e.is_Add or e.is_Mul:
            args = [conv(a) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = out + a if e.is_Add else out * a
        elif e.is_Pow:
            b, ex = conv(e.args[0]), e.args[1]
            if ex.is_Integer:
                k = int(ex)
                out = {-1: lambda: 1.0 / b, 2: lambda: b * b, -2: lambda: 1.0 / (b * b)}.get(k, lambda: b ** k)()
            else:
                x = float(ex)
                out = {0.5: lambda: ca.sqrt(b), -0.5: lambda: 1.0 / ca.sqrt(b)}.get(x, lambda: b ** x)()
        elif type(e).__name__ in ("sin", "cos"):
            out = getattr(ca, type(e).__name__)(conv(e.args[0]))
        else:
            assert type(e).__name__ == "Pi", e
            out = float(np.pi)
        memo[e] = out
        return out

    return conv


@pytest.mark.parametrize(("method", "set_name"), [("kane_se", "tower_yaw"), ("lagrange_se", "tower1")])
def test_translation_equals_node_by_node(method, set_name):
    der = derive(method, DOF_SETS[set_name])
    names = constant_values_names()
    n = len(der.f)

    # direct translation (simulation backends): M and f, then casadi's cse
    q16, u16, p, env = codegen._inputs(names)
    conv = _node_by_node(env)
    mm = ca.SX.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            mm[i, j] = conv(der.m[i][j])
            mm[j, i] = mm[i, j]
    out = ca.cse(ca.vertcat(ca.vec(mm), ca.vertcat(*[conv(e) for e in der.f])))
    ref = ca.Function("Mf", [q16, u16, p], [ca.reshape(out[: n * n], n, n), out[n * n:]], ["q", "u", "p"],
                      ["M", "f"])
    new = codegen.direct_casadi(der.m, der.f, der.dofs, names)
    assert new.function.serialize() == ref.serialize()
    assert new.n_instructions == ref.n_instructions()

    # the cost-measurement path: one symengine cse, its replacements in order
    red = codegen.reduce(der.m, der.f, count_raw=False)
    q16, u16, p, env = codegen._inputs(names)
    conv = _node_by_node(env)
    for sym, expr in red.replacements:
        env[sym] = conv(expr)
    vals = [conv(e) for e in red.exprs]
    mc = ca.SX.zeros(n, n)
    k = 0
    for i in range(n):
        for j in range(i, n):
            mc[i, j] = mc[j, i] = vals[k]
            k += 1
    ref_cse = ca.Function("Mf", [q16, u16, p], [mc, ca.vertcat(*vals[k:])], ["q", "u", "p"], ["M", "f"])
    assert codegen.to_casadi(red, der.dofs, names).function.serialize() == ref_cse.serialize()
