"""Rotation helpers in ElastoDyn's internal vector basis.

ElastoDyn stores every 3-vector in the inertial triad ``(z1, z2, z3) = (x_i, z_i, -y_i)`` (downwind, up,
minus lateral); it is right-handed (``z1 x z2 = z3``). kane_native uses the same basis internally so the
formulas of ElastoDyn.f90 (``SetCoordSy``, ``CalculatePositions``, ...) apply literally; :func:`to_iec`
converts for outputs and aerodynamics.
"""

from __future__ import annotations

import numpy as np


def smll_rot_trans(theta1: float, theta2: float, theta3: float) -> np.ndarray:
    """NWTC ``SmllRotTrans`` (OpenFAST v5, quaternion form, exactly orthonormal).

    Passive direction-cosine matrix ``T`` of a small rotation by ``theta = (theta1, theta2, theta3)``
    about the axes of the undeflected frame: the deflected basis vectors are ``x_i = T_ij X_j``. With
    ``w = sqrt(1 - |theta/2|^2)``:
    ``T11 = 1 - (th2^2 + th3^2)/2``, ``T12 = th1 th2/2 + th3 w``, ``T13 = th1 th3/2 - th2 w``, and cyclic
    (NWTC_Num.f90:5842-5918, PR #3233). It is a rotation by ``2 asin(|theta|/2)`` about ``theta/|theta|``.
    """
    t1, t2, t3 = theta1, theta2, theta3
    h2 = 0.25 * (t1 * t1 + t2 * t2 + t3 * t3)
    w = np.sqrt(max(1.0 - h2, 0.0))
    return np.array([
        [1.0 - 0.5 * (t2 * t2 + t3 * t3), 0.5 * t1 * t2 + t3 * w, 0.5 * t1 * t3 - t2 * w],
        [0.5 * t1 * t2 - t3 * w, 1.0 - 0.5 * (t1 * t1 + t3 * t3), 0.5 * t2 * t3 + t1 * w],
        [0.5 * t1 * t3 + t2 * w, 0.5 * t2 * t3 - t1 * w, 1.0 - 0.5 * (t1 * t1 + t2 * t2)],
    ])


def smll_rot_trans_many(theta1: np.ndarray, theta2: np.ndarray, theta3: np.ndarray) -> np.ndarray:
    """:func:`smll_rot_trans` for arrays of angles; returns DCMs of shape ``theta1.shape + (3, 3)``."""
    t1, t2, t3 = np.broadcast_arrays(np.asarray(theta1, float), np.asarray(theta2, float), np.asarray(theta3, float))
    w = np.sqrt(np.maximum(1.0 - 0.25 * (t1 * t1 + t2 * t2 + t3 * t3), 0.0))
    out = np.empty(t1.shape + (3, 3))
    out[..., 0, 0] = 1.0 - 0.5 * (t2 * t2 + t3 * t3)
    out[..., 0, 1] = 0.5 * t1 * t2 + t3 * w
    out[..., 0, 2] = 0.5 * t1 * t3 - t2 * w
    out[..., 1, 0] = 0.5 * t1 * t2 - t3 * w
    out[..., 1, 1] = 1.0 - 0.5 * (t1 * t1 + t3 * t3)
    out[..., 1, 2] = 0.5 * t2 * t3 + t1 * w
    out[..., 2, 0] = 0.5 * t1 * t3 + t2 * w
    out[..., 2, 1] = 0.5 * t2 * t3 - t1 * w
    out[..., 2, 2] = 1.0 - 0.5 * (t1 * t1 + t2 * t2)
    return out


_TO_IEC = np.array([0, 2, 1])
_TO_IEC_SIGN = np.array([1.0, -1.0, 1.0])
_FROM_IEC_SIGN = np.array([1.0, 1.0, -1.0])


def to_iec(v: np.ndarray) -> np.ndarray:
    """ElastoDyn basis ``(x, z, -y)`` to IEC ``(x, y, z)`` on the last axis: ``(v1, -v3, v2)``."""
    return np.asarray(v)[..., _TO_IEC] * _TO_IEC_SIGN


def from_iec(v: np.ndarray) -> np.ndarray:
    """IEC ``(x, y, z)`` to ElastoDyn ``(x, z, -y)`` on the last axis: ``(v1, v3, -v2)``."""
    return np.asarray(v)[..., _TO_IEC] * _FROM_IEC_SIGN


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product on the last axis with broadcasting (faster than ``np.cross`` for small arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out
