"""Linearization of kane_native and its modes.

The first-order system ``x' = g(x)``, ``x = (q_a, u_a)`` over the active DOFs, ``g = (u_a, M^-1 f)``, is
differentiated by central finite differences at an operating point (step 1e-6 scaled per state), giving
``A = dg/dx``. Each complex eigenvalue pair ``lambda = -zeta w_n +- i w_n sqrt(1 - zeta^2)`` is one mode:
natural frequency ``w_n / 2 pi`` (Hz) and damping ratio ``zeta = -Re(lambda) / |lambda|``. Real
eigenvalues (rigid-body or overdamped motion) are reported with frequency 0.

For a spinning rotor the system is periodic; this linearizes at one azimuth (no MBC3 averaging), which is
what the parked case needs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from backends.kane_native.model import KaneModel
from harness.physics.modal.modes import Mode, modes_from_eigen
from harness.spec.dofs import DOF_NAMES, NDOF

if TYPE_CHECKING:
    from backends.kane_native.fast import FastKane
    from backends.kane_native.simulate import LoadFn

__all__ = ["Mode", "modes", "state_matrix"]


def state_matrix(model: KaneModel | FastKane, q0: np.ndarray, u0: np.ndarray, rel_step: float = 1e-6,
                 loads: LoadFn | None = None) -> np.ndarray:
    """``A = d(u_a, M^-1 f)/d(q_a, u_a)`` by central differences about (q0, u0); ``loads(t, q, u, kin)``
    (evaluated at t = 0 from each perturbed state, e.g. ServoDyn's generator torque law) is part of
    ``f`` when given."""
    act = model.active
    n = act.size
    scale_q = np.ones(n)
    scale_u = np.ones(n)

    def g(qa: np.ndarray, ua: np.ndarray) -> np.ndarray:
        q, u = q0.copy(), u0.copy()
        q[act], u[act] = qa, ua
        udot, _ = model.accelerations(q, u, None if loads is None else loads(0.0, q, u, model.kinematics(q, u)))
        return np.concatenate([ua, udot[act]])

    x0 = np.concatenate([q0[act], u0[act]])
    steps = rel_step * np.concatenate([scale_q, scale_u]) * np.maximum(1.0, np.abs(x0))
    a = np.empty((2 * n, 2 * n))
    for k in range(2 * n):
        xp, xm = x0.copy(), x0.copy()
        xp[k] += steps[k]
        xm[k] -= steps[k]
        a[:, k] = (g(xp[:n], xp[n:]) - g(xm[:n], xm[n:])) / (2 * steps[k])
    return a


def modes(model: KaneModel, q0: np.ndarray | None = None, u0: np.ndarray | None = None) -> list[Mode]:
    """All modes of the linearized model, sorted by natural frequency (one per conjugate pair)."""
    q0 = np.zeros(NDOF) if q0 is None else np.asarray(q0, dtype=float)
    u0 = np.zeros(NDOF) if u0 is None else np.asarray(u0, dtype=float)
    a = state_matrix(model, q0, u0)
    n = model.active.size
    lam, vec = np.linalg.eig(a)
    return modes_from_eigen(lam, vec[:n], [DOF_NAMES[i] for i in model.active])
