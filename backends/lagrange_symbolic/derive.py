"""One entry point for the four derivations of the shared turbine description.

=============  ==================================================================  ==========
method         algorithm                                                            library
=============  ==================================================================  ==========
``lagrange``   (a) ``sympy.physics.mechanics.LagrangesMethod`` on ``L = T - V``     sympy
``lagrange_se`` (b) structured Euler-Lagrange (p = dT/du, M = dp/du, ...)            symengine
``kane``       (c) ``sympy.physics.mechanics.KanesMethod`` (+ flexible bodies)       sympy
``kane_se``    (d) Jacobian Kane (M = sum J^T m J, f from a_t)                       symengine
=============  ==================================================================  ==========

:func:`derive` builds the description in the method's library (timed separately as "kinematics"),
derives ``M`` and ``f`` (timed as "derivation") and, for the sympy methods, exports them to plain
symengine symbols (timed as "export"), so that every method hands the same kind of expressions to
:mod:`.codegen`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from backends.lagrange_symbolic.coords import plain_coords, sympy_coords
from backends.lagrange_symbolic.dofsets import ordered
from backends.lagrange_symbolic.kinematics import Description, describe
from backends.lagrange_symbolic.symlib import SymLib
from harness.errors import KanewtError

METHODS: tuple[str, ...] = ("lagrange", "lagrange_se", "kane", "kane_se")
#: The Lagrange/Kane pairs on the same library.
PAIRS: dict[str, tuple[str, str]] = {"sympy": ("lagrange", "kane"), "symengine": ("lagrange_se", "kane_se")}


@dataclass
class Derived:
    """``M`` (n x n, symmetric) and ``f`` (n) as plain-symbol symengine expressions, and the timings."""

    method: str
    dofs: tuple[str, ...]
    m: list[list[Any]]
    f: list[Any]
    kinematics_s: float
    derive_s: float
    export_s: float
    description: Description


def build_description(method: str, dofs: Sequence[str], yaw_spring: bool = True) -> tuple[Description, dict]:
    """The shared description in ``method``'s library, and the map back to plain symbols (sympy)."""
    dofs = ordered(dofs)
    if method in ("lagrange_se", "kane_se"):
        lib = SymLib("symengine")
        return describe(lib, dofs, plain_coords(lib, dofs), yaw_spring=yaw_spring), {}
    if method in ("lagrange", "kane"):
        lib = SymLib("sympy")
        coords, back = sympy_coords(dofs, "kane" if method == "kane" else "lagrange")
        return describe(lib, dofs, coords, yaw_spring=yaw_spring), back
    raise KanewtError(f"unknown derivation method {method!r}; known: {', '.join(METHODS)}")


def derive(method: str, dofs: Sequence[str], yaw_spring: bool = True) -> Derived:
    """Derive ``M du/dt = f`` of the turbine with active ``dofs`` by ``method``."""
    t0 = time.perf_counter()
    desc, back = build_description(method, dofs, yaw_spring)
    t1 = time.perf_counter()
    if method == "lagrange_se":
        from backends.lagrange_symbolic.derive_symengine import lagrange_se

        m, f = lagrange_se(desc)
        t2 = time.perf_counter()
        return Derived(method, desc.dofs, m, f, t1 - t0, t2 - t1, 0.0, desc)
    if method == "kane_se":
        from backends.lagrange_symbolic.derive_symengine import kane_se

        m, f = kane_se(desc)
        t2 = time.perf_counter()
        return Derived(method, desc.dofs, m, f, t1 - t0, t2 - t1, 0.0, desc)
    from backends.lagrange_symbolic.derive_sympy import export, kanes_method, lagranges_method

    ms, fs = (lagranges_method if method == "lagrange" else kanes_method)(desc)
    t2 = time.perf_counter()
    m, f = export(ms, fs, back)
    t3 = time.perf_counter()
    return Derived(method, desc.dofs, m, f, t1 - t0, t2 - t1, t3 - t2, desc)
