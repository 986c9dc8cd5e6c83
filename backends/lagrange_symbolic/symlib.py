"""The few symbolic operations the turbine description needs, for sympy or symengine.

The kinematic description (:mod:`.kinematics`) is written once against this interface and built with
either library: symengine for the structured Euler-Lagrange and Jacobian-Kane derivations, sympy (with
``dynamicsymbols``) for ``sympy.physics.mechanics``' LagrangesMethod and KanesMethod. Vectors are plain
3-tuples of expressions (components in a named frame); nothing is simplified or expanded.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

Vec = tuple[Any, Any, Any]


class SymLib:
    """A symbolic library: ``"symengine"`` or ``"sympy"``. Constants are created once per name."""

    def __init__(self, name: str) -> None:
        if name == "symengine":
            import symengine as mod
        elif name == "sympy":
            import sympy as mod
        else:
            raise ValueError(f"unknown symbolic library {name!r}")
        self.name = name
        self.mod = mod
        self.sin = mod.sin
        self.cos = mod.cos
        self.sqrt = mod.sqrt
        self.pi = mod.pi
        self.zero = mod.Integer(0)
        self.one = mod.Integer(1)
        self._consts: dict[str, Any] = {}

    def symbol(self, name: str) -> Any:
        return self.mod.Symbol(name)

    def const(self, name: str) -> Any:
        """The symbol of the named constant ``name`` (see :mod:`.constants`)."""
        s = self._consts.get(name)
        if s is None:
            s = self._consts[name] = self.mod.Symbol(name)
        return s

    @property
    def constants(self) -> dict[str, Any]:
        """Named constants used so far, in creation order."""
        return dict(self._consts)

    def rational(self, p: int, q: int) -> Any:
        return self.mod.Rational(p, q)

    def integer(self, n: int) -> Any:
        return self.mod.Integer(n)

    def diff(self, expr: Any, x: Any) -> Any:
        return self.mod.diff(expr, x)


# ------------------------------------------------------------------------------------- vector algebra
def add(*vs: Vec) -> Vec:
    return (sum((v[0] for v in vs[1:]), vs[0][0]), sum((v[1] for v in vs[1:]), vs[0][1]),
            sum((v[2] for v in vs[1:]), vs[0][2]))


def scale(s: Any, v: Vec) -> Vec:
    return (s * v[0], s * v[1], s * v[2])


def cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a: Vec, b: Vec) -> Any:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def matvec(m: Sequence[Sequence[Any]], v: Vec) -> Vec:
    """``m v`` for a 3x3 nested sequence: components in a child frame from those in its parent when the
    rows of ``m`` are the child's unit vectors in parent components."""
    return tuple(m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] for i in range(3))  # type: ignore[return-value]

