"""OpenFAST's linear input extrapolation over a coupling step, for the loads exudyn sets once per step.

OpenFAST's glue code advances ElastoDyn from ``t_n`` to ``t_n+1`` with its inputs (the blades' aerodynamic
point loads ``BladePtLoads`` among them) *extrapolated* to ``t_n+1`` from the input history at ``t_n`` and
``t_n-1`` (``FAST_Subs.f90`` ``FAST_Solution`` -> ``FAST_Funcs.f90`` ``FAST_ExtrapInterp`` ->
``ElastoDyn_Types.f90`` ``ED_Input_ExtrapInterp1`` with ``InterpOrder = 1``, every mesh field componentwise
by ``MeshExtrapInterp1``)::

    u(t_n+1) = u_n + (t_n+1 - t_n) / (t_n - t_n-1) (u_n - u_n-1) = 2 u_n - u_n-1      (fixed step)

and the history starts filled with the initial inputs (``FAST_Funcs.f90`` ``FAST_InitInputStateArrays``), so
the first step holds ``u_0``. Exudyn's implicit generalized-alpha step evaluates its equations at the step
end ``t_n+1``, where a load evaluated from the state at the step start and held (zero-order) lags by one
step; applying ``2 u_n - u_n-1`` instead is OpenFAST's input at ``t_n+1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class LinearExtrapolation:
    """The step-end value ``2 u_n - u_n-1`` of a per-step input from its values at the step starts.

    Call it once per step start ``t_n`` with ``u_n``; a repeated call at the same ``t_n`` (a re-evaluation)
    replaces ``u_n`` and keeps ``u_n-1``. The first call returns ``u_0`` (OpenFAST's history starts at the
    initial inputs). Fixed step: the times only tell a new step from a repetition.
    """

    t_n: float | None = None
    u_n: np.ndarray | None = None
    u_prev: np.ndarray | None = None

    def __call__(self, t: float, u: np.ndarray) -> np.ndarray:
        value = np.array(u, dtype=float)
        if self.t_n is None or self.u_n is None:
            self.u_prev = value.copy()
        elif abs(float(t) - self.t_n) > 1e-9:
            self.u_prev = self.u_n
        self.t_n, self.u_n = float(t), value.copy()
        assert self.u_prev is not None
        return 2.0 * value - self.u_prev


def join_generalized(f_tot: np.ndarray, m_tot: np.ndarray, modal: np.ndarray) -> np.ndarray:
    """The modal blades' generalized loads ``[F (3), M (3), modal (n)]`` per blade as one (B, 6 + n) array."""
    return np.concatenate([f_tot, m_tot, modal], axis=1)


def split_generalized(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The inverse of :func:`join_generalized`."""
    return u[:, :3], u[:, 3:6], u[:, 6:]
