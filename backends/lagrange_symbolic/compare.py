"""Comparing mass matrices and forcing vectors of two models, and sampling states to compare them at.

The comparison is relative in the mass-weighted norm: with ``D = diag(M_ref)^(-1/2)``,

    err_M = max_ij |D (M - M_ref) D|_ij      (|D M_ref D|_ij <= 1 for a positive definite M_ref)
    err_f = max_i |D (f - f_ref)|_i / max_i |D f_ref|_i

so that rows of very different physical scale (a 4e7 kg m^2 drivetrain next to a 1e3 kg blade mode)
are compared on the same footing: the weighted forcing is ``sqrt(mass) x acceleration`` per DOF.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from harness.spec.dofs import DOF_NAMES

#: Typical magnitudes for random states: (q scale, u scale) per DOF kind (m, rad; m/s, rad/s).
_SCALES = {"TFA1": (0.4, 0.3), "TFA2": (0.01, 0.05), "TSS1": (0.3, 0.3), "TSS2": (0.01, 0.05),
           "Yaw": (0.5, 0.05), "DrTr": (0.01, 0.05), "F1": (1.5, 2.0), "E1": (0.5, 1.0), "F2": (0.1, 0.5)}


def random_states(dofs: Sequence[str], n: int, seed: int = 0, zero_tower: bool = False
                  ) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` random ``(q16, u16)`` with realistic magnitudes for the active ``dofs``; inactive flexible
    DOFs are zero, yaw and azimuth random, the azimuth rate random (also when GeAz is inactive)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = np.zeros(len(DOF_NAMES))
        u = np.zeros(len(DOF_NAMES))
        for d in dofs:
            i = DOF_NAMES.index(d)
            key = d if d in _SCALES else d[2:]
            if d == "GeAz":
                continue
            sq, su = _SCALES[key]
            q[i] = sq * rng.standard_normal()
            u[i] = su * rng.standard_normal()
        q[DOF_NAMES.index("Yaw")] = rng.uniform(-np.pi, np.pi) if "Yaw" in dofs else rng.uniform(-0.3, 0.3)
        q[DOF_NAMES.index("GeAz")] = rng.uniform(0.0, 2 * np.pi)
        u[DOF_NAMES.index("GeAz")] = rng.uniform(0.0, 1.6)
        if zero_tower:
            q[:4] = 0.0
        out.append((q, u))
    return out


def relative_errors(m: np.ndarray, f: np.ndarray, m_ref: np.ndarray, f_ref: np.ndarray) -> tuple[float, float]:
    """``(err_M, err_f)`` as defined in the module docstring."""
    d = 1.0 / np.sqrt(np.abs(np.diag(m_ref)))
    em = float(np.max(np.abs(d[:, None] * (m - m_ref) * d[None, :])))
    ef = float(np.max(np.abs(d * (f - f_ref))) / max(np.max(np.abs(d * f_ref)), 1e-300))
    return em, ef
