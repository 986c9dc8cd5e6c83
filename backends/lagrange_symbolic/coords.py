"""Generalized coordinates and speeds of a DOF subset, as each derivation needs them.

* symengine (``lagrange_se``, ``kane_se``) and the exported equations of every method: plain Symbols
  ``q_<DOF>``, ``u_<DOF>`` (u = dq/dt).
* sympy KanesMethod: ``dynamicsymbols`` q(t) and u(t) with the kinematic equations ``q' = u``.
* sympy LagrangesMethod: ``dynamicsymbols`` q(t) and their derivatives q'(t).

Inactive DOFs that keep a value (:data:`~.dofsets.PRESCRIBED_WHEN_INACTIVE`): the yaw angle is a constant
symbol ``q_Yaw`` (rate 0); the generator azimuth is time-dependent with constant rate ``u_GeAz`` (in sympy
a dynamicsymbol whose first derivative is replaced by ``u_GeAz`` and second by 0 after the derivation).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from backends.lagrange_symbolic.dofsets import PRESCRIBED_WHEN_INACTIVE, RATE_WHEN_INACTIVE
from harness.spec.dofs import DOF_NAMES


def plain_coords(lib: Any, dofs: Sequence[str]) -> dict[str, tuple[Any, Any]]:
    """``{dof: (q, dq/dt)}`` with plain symbols (``lib`` a :class:`~.symlib.SymLib`)."""
    out = {}
    for d in DOF_NAMES:
        if d in dofs:
            out[d] = (lib.symbol(f"q_{d}"), lib.symbol(f"u_{d}"))
        elif d in PRESCRIBED_WHEN_INACTIVE:
            rate = lib.symbol(f"u_{d}") if d in RATE_WHEN_INACTIVE else lib.zero
            out[d] = (lib.symbol(f"q_{d}"), rate)
    return out


def sympy_coords(dofs: Sequence[str], speeds: str) -> tuple[dict[str, tuple[Any, Any]], dict[Any, Any]]:
    """Coordinates for sympy.physics.mechanics and the ``xreplace`` map back to plain symbols.

    ``speeds`` is ``"kane"`` (u(t) dynamicsymbols) or ``"lagrange"`` (q'(t))."""
    import sympy as sp
    from sympy.physics.mechanics import dynamicsymbols

    t = dynamicsymbols._t
    coords: dict[str, tuple[Any, Any]] = {}
    back: dict[Any, Any] = {}
    for d in DOF_NAMES:
        qs, us = sp.Symbol(f"q_{d}"), sp.Symbol(f"u_{d}")
        if d in dofs:
            qf = dynamicsymbols(f"q_{d}")
            if speeds == "kane":
                uf = dynamicsymbols(f"u_{d}")
                back[uf] = us
                back[uf.diff(t)] = sp.Symbol(f"ud_{d}")
            else:
                uf = qf.diff(t)
                back[qf.diff(t, 2)] = sp.Symbol(f"ud_{d}")
            back[qf.diff(t)] = us
            back[qf] = qs
            coords[d] = (qf, uf)
        elif d in RATE_WHEN_INACTIVE:
            qf = dynamicsymbols(f"q_{d}")
            back[qf.diff(t, 2)] = sp.Integer(0)
            back[qf.diff(t)] = us
            back[qf] = qs
            coords[d] = (qf, qf.diff(t))
        elif d in PRESCRIBED_WHEN_INACTIVE:
            coords[d] = (qs, sp.Integer(0))
    return coords, back
