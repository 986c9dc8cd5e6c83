"""ElastoDyn's chain of reference frames, written as rotation matrices in IEC inertial coordinates.

Exudyn works in one inertial frame; this backend uses the IEC/OpenFAST one: x downwind (at zero yaw), y to
the left looking downwind, z up. ElastoDyn stores every vector in the triad (z1, z2, z3) = (x, z, -y)
(ElastoDyn.f90 ``SetCoordSy``, where ``z2`` is up); the frames below are the same frames, expressed in (x, y, z). Each
function returns a 3x3 matrix whose *columns* are the frame's unit vectors in inertial coordinates, so a
vector with frame components ``v_loc`` is ``R @ v_loc`` in inertial coordinates.

Frames (ElastoDyn ``SetCoordSy``, ElastoDyn.f90:6033-6388):

* tower top / baseplate b: the tower-top rotation.  Exudyn's ``MarkerSuperElementRigid`` (exponential map)
  turns the rotation vector ``theta = (theta_SS, theta_FA, 0)`` with ``theta_FA = sum phi'_FA,i(H) q_FA,i``
  and ``theta_SS = sum phi'_SS,i(H) q_SS,i`` into ``R_b = exp(skew(theta))``. ElastoDyn's SmllRotTrans
  (v5 quaternion form) is a rotation about the same axis by ``2 asin(|theta|/2)``; the two differ by
  ``O(|theta|^3)`` (about 1e-7 here).
* nacelle d: ``R_d = R_b Rz(yaw)``; yaw positive about +z (ED: d1 = cos b1 - sin b3, b3 = -y).
* shaft s (ED c): ``R_s = R_d Ry(-tilt)``; ED's c1 = cos(tilt) d1 + sin(tilt) d2 is the shaft axis x_s,
  so with ShftTilt = -5 deg the downwind end points down.
* azimuth / hub h (ED e, g): ``R_h = R_s Rx(psi)`` with ElastoDyn's internal azimuth
  ``psi = q_GeAz + q_DrTr = Azimuth - AzimB1Up - pi/2``; blade K uses ``psi + 2 pi (K-1)/NumBl``.
* coned blade c_K (ED i): the blade axis ``i3 = sin(beta) x_g - cos(beta) y_g``, ``i1 = cos(beta) x_g +
  sin(beta) y_g``, ``i2 = z_g``, so at Azimuth 0 blade 1 points up and precone beta < 0 tilts it upwind.
* pitched blade b_K (ED j): ``j1 = cos(theta) i1 - sin(theta) i2``, ``j2 = sin(theta) i1 + cos(theta) i2``,
  ``j3 = i3`` (positive pitch about -i3).
"""

from __future__ import annotations

import numpy as np


def rot_x(a: float) -> np.ndarray:
    """Active rotation by ``a`` (rad) about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Active rotation by ``a`` (rad) about y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Active rotation by ``a`` (rad) about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis with broadcasting (much faster than ``np.cross`` for small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(np.shape(a), np.shape(b)))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def skew(v: np.ndarray) -> np.ndarray:
    """The cross-product matrix ``skew(v) @ w = v x w``."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def exp_rotation(theta: np.ndarray) -> np.ndarray:
    """Rodrigues' formula ``exp(skew(theta))`` for a rotation vector ``theta`` (rad)."""
    theta = np.asarray(theta, dtype=float)
    ang = float(np.linalg.norm(theta))
    if ang < 1e-14:
        return np.eye(3) + skew(theta)
    k = skew(theta / ang)
    return np.eye(3) + np.sin(ang) * k + (1.0 - np.cos(ang)) * (k @ k)


def exp_rotations(theta: np.ndarray) -> np.ndarray:
    """Rodrigues' formula for an array of rotation vectors ``theta`` (..., 3) -> (..., 3, 3)."""
    th = np.asarray(theta, dtype=float)
    ang = np.sqrt((th * th).sum(axis=-1))
    small = ang < 1e-8
    safe = np.where(small, 1.0, ang)
    # sin(a)/a and (1 - cos(a))/a^2 with their series near 0
    a = np.where(small, 1.0 - ang**2 / 6.0, np.sin(ang) / safe)
    b = np.where(small, 0.5 - ang**2 / 24.0, (1.0 - np.cos(ang)) / safe**2)
    k = np.zeros(th.shape[:-1] + (3, 3))
    x, y, z = th[..., 0], th[..., 1], th[..., 2]
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -z, y, -x
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = z, -y, x
    return np.eye(3) + a[..., None, None] * k + b[..., None, None] * (k @ k)


def tower_top_rotation(theta_fa: float, theta_ss: float) -> np.ndarray:
    """R_b from the tower-top slopes: FA tilts the top about +y, SS (along -y) about +x (ED.f90:6146-6158:
    PAngVelEB(TFA) = -phi' a3 = +phi' y, PAngVelEB(TSS) = +phi' a1 = +phi' x)."""
    return exp_rotation(np.array([theta_ss, theta_fa, 0.0]))


def nacelle_rotation(r_top: np.ndarray, yaw: float) -> np.ndarray:
    """R_d = R_b Rz(yaw)."""
    return r_top @ rot_z(yaw)


def shaft_rotation(r_nac: np.ndarray, tilt: float) -> np.ndarray:
    """R_s = R_d Ry(-tilt): columns (c1, -c3, c2) of ElastoDyn's shaft triad c."""
    return r_nac @ rot_y(-tilt)


def hub_rotation(r_shaft: np.ndarray, psi: float) -> np.ndarray:
    """R_h = R_s Rx(psi), psi = ElastoDyn's internal rotor azimuth (rad), blade 1 horizontal at psi = 0."""
    return r_shaft @ rot_x(psi)


def coned_rotation(r_hub: np.ndarray, k: int, n_blades: int, precone: float) -> np.ndarray:
    """Columns (i1, i2, i3) of ElastoDyn's coned frame of blade ``k`` (0-based) on a hub frame ``r_hub``."""
    r_g = r_hub @ rot_x(2.0 * np.pi * k / n_blades)
    cb, sb = np.cos(precone), np.sin(precone)
    i1 = r_g @ np.array([cb, sb, 0.0])
    i2 = r_g @ np.array([0.0, 0.0, 1.0])
    i3 = r_g @ np.array([sb, -cb, 0.0])
    return np.column_stack([i1, i2, i3])


def pitched_rotation(r_coned: np.ndarray, pitch: float) -> np.ndarray:
    """Columns (j1, j2, j3) of the pitched blade frame: ``[i1 i2 i3] Rz(-pitch)``."""
    return r_coned @ rot_z(-pitch)


def coned_from_pitched(pitch: float) -> np.ndarray:
    """The matrix turning pitched-frame components (j) into coned-frame components (i): ``Rz(-pitch)``."""
    return rot_z(-pitch)


def quaternion_right_product(r: np.ndarray) -> np.ndarray:
    """The 4x4 matrix ``Q(r)`` with ``Q(r) p = p (x) r`` (Hamilton product of Euler parameters ``(e0, e1, e2,
    e3)``), so that ``R(Q(r) p) = R(p) R(r)``: a constant body-fixed rotation ``R(r)`` appended to a frame.
    Linear in ``p``: the rates ``Q(r) p_t``, ``Q(r) p_tt`` describe the same inertial angular velocity and
    acceleration as ``p_t``, ``p_tt`` do for ``p``."""
    r0, r1, r2, r3 = (float(x) for x in r)
    return np.array([[r0, -r1, -r2, -r3],
                     [r1, r0, r3, -r2],
                     [r2, -r3, r0, r1],
                     [r3, r2, -r1, r0]])


def z_rotation_parameters(angle: float) -> np.ndarray:
    """Euler parameters of ``rot_z(angle)``: ``(cos(angle/2), 0, 0, sin(angle/2))``."""
    return np.array([np.cos(0.5 * angle), 0.0, 0.0, np.sin(0.5 * angle)])
