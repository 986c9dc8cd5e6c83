"""Airfoil polar tables with vectorised linear interpolation in angle of attack.

Each airfoil is a table ``alpha (deg), Cl, Cd, Cm`` (AirfoilInfo v1.01 layout, one Reynolds
number, ``AFTabMod = 1``).  AeroDyn v15 interpolates these tables linearly in alpha
(``AFI_ComputeAirfoilCoefs`` with ``InterpOrd = 1``); so does this module.

To evaluate many blade nodes, each with its own airfoil, in one vectorised call, all tables
are resampled onto the union ``A`` of their alpha breakpoints.  A piecewise-linear function
sampled at a superset of its own breakpoints is reproduced *exactly* by linear interpolation
between the samples, so one ``searchsorted`` on ``A`` plus one gather of per-interval
coefficients ``c0 + c1 (alpha - A_m)`` serves every node without approximation.

Angles of attack are wrapped into [-pi, pi) before lookup (AeroDyn reports and looks up
alpha in that range).  A table that does not span the requested alpha raises
:class:`~harness.physics.aero.errors.AeroInputError` naming the node.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero.errors import AeroInputError, node_label

__all__ = ["Polar", "PolarSet", "wrap_angle"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


def wrap_angle(x: ArrayLike) -> FloatArray:
    """Wrap angles (rad) into [-pi, pi)."""
    return np.mod(np.asarray(x, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


@dataclass(frozen=True)
class Polar:
    """One airfoil table: ``alpha_deg`` strictly increasing (deg), ``cl``, ``cd``, ``cm`` (-)."""

    alpha_deg: FloatArray
    cl: FloatArray
    cd: FloatArray
    cm: FloatArray
    name: str = ""

    def __post_init__(self) -> None:
        cols = {}
        for field in ("alpha_deg", "cl", "cd", "cm"):
            v = np.array(getattr(self, field), dtype=float).reshape(-1)
            object.__setattr__(self, field, v)
            cols[field] = v
        n = cols["alpha_deg"].size
        label = f"airfoil {self.name!r}" if self.name else "airfoil"
        if n < 2:
            raise AeroInputError(f"{label}: polar needs at least 2 rows, found {n}")
        for field, v in cols.items():
            if v.size != n:
                raise AeroInputError(f"{label}: column {field} has {v.size} rows, alpha has {n}")
            if not np.all(np.isfinite(v)):
                raise AeroInputError(f"{label}: column {field} contains NaN or inf")
        if np.any(np.diff(cols["alpha_deg"]) <= 0.0):
            raise AeroInputError(f"{label}: alpha must be strictly increasing")


class PolarSet:
    """All airfoil tables of a rotor, resampled on the union of their alpha breakpoints.

    Parameters
    ----------
    polars:
        Sequence of :class:`Polar` (or ``(alpha_deg, cl, cd, cm)`` tuples); airfoil index ``i``
        in :meth:`lookup` refers to ``polars[i]`` (0-based; AeroDyn's ``BlAFID`` minus one).
    """

    def __init__(self, polars: Sequence[Polar | tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike]]) -> None:
        pols = [p if isinstance(p, Polar) else Polar(*p) for p in polars]
        if not pols:
            raise AeroInputError("PolarSet needs at least one airfoil table")
        self.polars: tuple[Polar, ...] = tuple(pols)
        grid = np.unique(np.concatenate([np.deg2rad(p.alpha_deg) for p in pols]))
        self.grid: FloatArray = grid  # union breakpoints A_m (rad), size M
        n_af, n_int = len(pols), grid.size - 1
        # per-airfoil coverage (rad)
        self.alpha_min: FloatArray = np.array([np.deg2rad(p.alpha_deg[0]) for p in pols])
        self.alpha_max: FloatArray = np.array([np.deg2rad(p.alpha_deg[-1]) for p in pols])
        # c0[i, m, q] + c1[i, m, q] * (alpha - A_m), q in (cl, cd, cm); NaN outside the table
        vals = np.empty((n_af, grid.size, 3))
        for i, p in enumerate(pols):
            a_i = np.deg2rad(p.alpha_deg)
            for q, col in enumerate((p.cl, p.cd, p.cm)):
                v = np.interp(grid, a_i, col)
                v[(grid < a_i[0]) | (grid > a_i[-1])] = np.nan
                vals[i, :, q] = v
        dA = np.diff(grid)
        c0 = vals[:, :-1, :]
        c1 = (vals[:, 1:, :] - vals[:, :-1, :]) / dA[None, :, None]
        # flat table: row (i * n_int + m) holds (c0_cl, c0_cd, c0_cm, c1_cl, c1_cd, c1_cm)
        self._coef: FloatArray = np.concatenate([c0, c1], axis=2).reshape(n_af * n_int, 6)
        self._n_int = n_int

    @property
    def coef_table(self) -> FloatArray:
        """Flat coefficient table (n_airfoils * n_intervals, 6): (c0, c1) of cl, cd, cm per interval."""
        return self._coef

    @property
    def n_intervals(self) -> int:
        """Number of intervals of the union alpha grid."""
        return self._n_int

    @property
    def n_airfoils(self) -> int:
        """Number of airfoil tables."""
        return len(self.polars)

    def row_base(self, af_index: ArrayLike) -> IntArray:
        """Flat-table offset ``af_index * n_intervals`` (precompute once per blade layout)."""
        af = np.asarray(af_index, dtype=np.intp)
        if np.any(af < 0) or np.any(af >= self.n_airfoils):
            raise AeroInputError(f"airfoil index out of range 0..{self.n_airfoils - 1}")
        return af * self._n_int

    def lookup(
        self, af_index: ArrayLike, alpha: ArrayLike, *, base: IntArray | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return ``(cl, cd, cm)`` at angles of attack ``alpha`` (rad, any range: wrapped).

        ``af_index`` (0-based airfoil of each node) broadcasts against ``alpha``.  ``base`` may be
        given instead, as returned by :meth:`row_base`, to skip the index validation in inner
        loops.  Entries outside an airfoil's table come back as NaN; use :meth:`check_coverage`
        to raise a proper error.
        """
        a = wrap_angle(alpha)
        if base is None:
            base = self.row_base(af_index)
        m = np.searchsorted(self.grid, a, side="right") - 1
        np.clip(m, 0, self._n_int - 1, out=m)
        c = self._coef[base + m]
        d = (a - self.grid[m])[..., None]
        v = c[..., :3] + c[..., 3:] * d
        return v[..., 0], v[..., 1], v[..., 2]

    def check_coverage(self, af_index: ArrayLike, alpha: ArrayLike, spans: ArrayLike | None = None) -> None:
        """Raise :class:`AeroInputError` if a node's alpha (rad) lies outside its airfoil table.

        ``af_index`` and ``alpha`` have shape ``(B, N)`` (blade, node) or ``(N,)``; ``spans``
        (N,) is used in the message.
        """
        a = wrap_angle(alpha)
        af = np.broadcast_to(np.asarray(af_index, dtype=np.intp), a.shape)
        bad = (a < self.alpha_min[af] - 1e-12) | (a > self.alpha_max[af] + 1e-12)
        if np.any(bad):
            idx = np.argwhere(bad)[0]
            blade, node = (int(idx[0]), int(idx[1])) if a.ndim == 2 else (None, int(idx[0]))
            span = None if spans is None else float(np.asarray(spans).reshape(-1)[node])
            i = int(af[tuple(idx)])
            raise AeroInputError(
                f"{node_label(blade, node, span)}: angle of attack {np.rad2deg(a[tuple(idx)]):.3f} deg "
                f"outside the polar of airfoil {i + 1} "
                f"[{np.rad2deg(self.alpha_min[i]):.3f}, {np.rad2deg(self.alpha_max[i]):.3f}] deg"
            )
