"""Compiled assembly and solve of the kane_native equations ``M du/dt = f`` (numba), the same sums as
:meth:`backends.kane_native.model.KaneModel.assemble` (ElastoDyn.f90 ``FillAugMat``, assembled directly):

    M_rs = sum_p m_p v_r.v_s + sum_b J_b (w_r.a_b)(w_s.a_b)
    f_r  = sum_p v_r.(F_p - m_p g z2 - m_p a_t) - sum_b w_r.J_b [a_b (a_b.alpha_t) + (a_b.omega) omega x a_b]
           + blade line loads dR + nacelle loads - (K q + C u)_r - generator torque and yaw terms

over the tower and blade nodes and the point masses (nacelle CM, hub CM, yaw bearing) and the bodies with
inertia about one axis (nacelle about d2, hub about e1, generator about c1). Only the upper triangle of
``M`` is summed (then mirrored) and only the nonzero rows of the partial velocities are visited (see
:mod:`.fast_kinematics`). The active-DOF block of ``M`` (symmetric positive definite) is solved by
Cholesky factorisation. Inputs are laid out as :mod:`.fast_layout` says.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from backends.kane_native import fast_layout as lay
from backends.kane_native.fast_kinematics import cross3, kinematics
from backends.kane_native.fast_layout import N_HUB, KinArrays
from harness.spec.dofs import I_BLADE0, NB, NDOF

__all__ = ["assemble", "rhs", "solve"]


@njit(cache=True)
def _add_point_mass(mass, f, pm, v, a_t, g):
    """Point mass ``pm`` with partial velocities ``v`` (nonzero in the hub-chain rows 0-6 at most):
    ``M_rs += pm v_r.v_s`` (upper triangle) and ``f_r -= pm v_r.(g z2 + a_t)``."""
    g0, g1, g2 = a_t[0], g + a_t[1], a_t[2]
    for r in range(N_HUB):
        for s in range(r, N_HUB):
            mass[r, s] += pm * (v[r, 0] * v[s, 0] + v[r, 1] * v[s, 1] + v[r, 2] * v[s, 2])
        f[r] -= pm * (v[r, 0] * g0 + v[r, 1] * g1 + v[r, 2] * g2)


@njit(cache=True)
def _add_axial_body(mass, f, jj, a0, a1, a2, w, omega, alpha_t):
    """Rigid body with inertia ``I = J a a^T`` about the unit axis ``a`` and partial angular velocities
    ``w`` (nonzero in rows 0-6 at most): ``M_rs += J (w_r.a)(w_s.a)`` (upper triangle) and
    ``f_r -= w_r.(J [a (a.alpha_t) + (a.omega) omega x a])``."""
    a_al = a0 * alpha_t[0] + a1 * alpha_t[1] + a2 * alpha_t[2]
    a_om = a0 * omega[0] + a1 * omega[1] + a2 * omega[2]
    x0, x1, x2 = cross3(omega[0], omega[1], omega[2], a0, a1, a2)
    tq0 = jj * (a0 * a_al + a_om * x0)
    tq1 = jj * (a1 * a_al + a_om * x1)
    tq2 = jj * (a2 * a_al + a_om * x2)
    for r in range(N_HUB):
        wr = w[r, 0] * a0 + w[r, 1] * a1 + w[r, 2] * a2
        for s in range(r, N_HUB):
            mass[r, s] += jj * wr * (w[s, 0] * a0 + w[s, 1] * a1 + w[s, 2] * a2)
        f[r] -= w[r, 0] * tq0 + w[r, 1] * tq1 + w[r, 2] * tq2


@njit(cache=True, inline="always")
def _add_tower_nodes(mass, f, tw, kin: KinArrays, g):
    """Tower node masses (DOFs 0-3): ``M_rs += m v_r.v_s``, ``f_r -= m v_r.(g + a_t) z2`` (gravity and
    ``a_t,t`` have only a z2 component)."""
    v_t, a_t_t = kin.v_t, kin.a_t_t
    for n in range(tw.shape[1]):
        mt = tw[lay.T_MASS, n]
        gy = g + a_t_t[n, 1]
        for r in range(4):
            for s in range(r, 4):
                mass[r, s] += mt * (v_t[n, r, 0] * v_t[n, s, 0] + v_t[n, r, 1] * v_t[n, s, 1]
                                    + v_t[n, r, 2] * v_t[n, s, 2])
            f[r] -= mt * (v_t[n, r, 1] * gy)


@njit(cache=True, inline="always")
def _add_blade_nodes(mass, f, bl, kin: KinArrays, bf, bm, ext, g):
    """Blade node masses over the hub-chain DOFs 0-6 and the blade's own 3 (index list in increasing
    order); returns the generalized blade line forces ``sum v_r.F`` and moments ``sum w_r.M`` (per unit
    length, to be times dR)."""
    v_s, w_m, a_s_t = kin.v_s, kin.w_m, kin.a_s_t
    has_bf = ext[lay.E_HAS_BF] != 0.0
    has_bm = ext[lay.E_HAS_BM] != 0.0
    idx = np.empty(10, dtype=np.int64)
    fbf = np.zeros(NDOF)
    fbm = np.zeros(NDOF)
    for r in range(N_HUB):
        idx[r] = r
    for k in range(NB):
        for m in range(3):
            idx[N_HUB + m] = I_BLADE0 + 3 * k + m
        for n in range(bl.shape[1]):
            mn = bl[lay.B_MASS, n]
            g0, g1, g2 = a_s_t[k, n, 0], g + a_s_t[k, n, 1], a_s_t[k, n, 2]
            for ia in range(10):
                r = idx[ia]
                v0, v1, v2 = v_s[k, n, r, 0], v_s[k, n, r, 1], v_s[k, n, r, 2]
                for ib in range(ia, 10):
                    s = idx[ib]
                    mass[r, s] += mn * (v0 * v_s[k, n, s, 0] + v1 * v_s[k, n, s, 1] + v2 * v_s[k, n, s, 2])
                f[r] -= mn * (v0 * g0 + v1 * g1 + v2 * g2)
                if has_bf:
                    fbf[r] += v0 * bf[k, n, 0] + v1 * bf[k, n, 1] + v2 * bf[k, n, 2]
                if has_bm:
                    fbm[r] += w_m[k, n, r, 0] * bm[k, n, 0] + w_m[k, n, r, 1] * bm[k, n, 1] \
                        + w_m[k, n, r, 2] * bm[k, n, 2]
    return fbf, fbm


@njit(cache=True, inline="always")
def _add_applied(f, q, u, sc, kc, kin: KinArrays, fbf, fbm, ext):
    """Applied loads: blade line loads times the element length, nacelle force at O (DOFs 0-3) and moment
    (0-4), elastic and damping forces ``-(K q + C u)``, generator torque (FillAugMat: ``-GBoxTrq`` on
    GeAz) and ServoDyn's yaw moment when given, else its yaw spring/damper
    ``-(YawSpr (q_Yaw - YawNeut) + YawDamp u_Yaw)``."""
    dr = sc[lay.DR]
    for r in range(NDOF):
        f[r] += fbf[r] * dr + fbm[r] * dr
    v_o, w_n = kin.v_o, kin.w_n
    if ext[lay.E_HAS_NF] != 0.0:
        for r in range(4):
            f[r] += v_o[r, 0] * ext[lay.E_NF] + v_o[r, 1] * ext[lay.E_NF + 1] + v_o[r, 2] * ext[lay.E_NF + 2]
    if ext[lay.E_HAS_NM] != 0.0:
        for r in range(5):
            f[r] += w_n[r, 0] * ext[lay.E_NM] + w_n[r, 1] * ext[lay.E_NM + 1] + w_n[r, 2] * ext[lay.E_NM + 2]
    for r in range(NDOF):
        acc = 0.0
        for s in range(NDOF):
            acc += kc[0, r, s] * q[s] + kc[1, r, s] * u[s]
        f[r] -= acc
    f[5] -= sc[lay.GBR] * ext[lay.E_GEN]
    if ext[lay.E_HAS_YAW] != 0.0:
        f[4] += ext[lay.E_YAW]
    else:
        f[4] -= sc[lay.YAW_SPR] * (q[4] - sc[lay.YAW_NEUT]) + sc[lay.YAW_DAMP] * u[4]


@njit(cache=True)
def assemble(q, u, kin: KinArrays, sc, bl, tw, kc, bf, bm, ext):
    """Full 16 x 16 mass matrix ``M`` and 16-vector forcing ``f`` at ``(q, u)`` with kinematics ``kin``
    and the applied loads ``bf``, ``bm`` (per unit length at the blade nodes) and ``ext``."""
    g = sc[lay.GRAV]
    mass = np.zeros((NDOF, NDOF))
    f = np.zeros(NDOF)
    _add_tower_nodes(mass, f, tw, kin, g)
    fbf, fbm = _add_blade_nodes(mass, f, bl, kin, bf, bm, ext, g)
    _add_point_mass(mass, f, sc[lay.NAC_MASS], kin.v_u, kin.a_u_t, g)
    _add_point_mass(mass, f, sc[lay.HUB_MASS], kin.v_c, kin.a_c_t, g)
    _add_point_mass(mass, f, sc[lay.YAWBR_MASS], kin.v_o, kin.a_o_t, g)
    d, e, c = kin.d, kin.e, kin.c
    _add_axial_body(mass, f, sc[lay.NACD2], d[1, 0], d[1, 1], d[1, 2], kin.w_n, kin.omega_n, kin.alpha_n_t)
    _add_axial_body(mass, f, sc[lay.HUB_INER], e[0, 0], e[0, 1], e[0, 2], kin.w_h, kin.omega_h, kin.alpha_h_t)
    _add_axial_body(mass, f, sc[lay.GEN_INER], c[0, 0], c[0, 1], c[0, 2], kin.w_g, kin.omega_g, kin.alpha_g_t)
    for r in range(NDOF):
        for s in range(r + 1, NDOF):
            mass[s, r] = mass[r, s]
    _add_applied(f, q, u, sc, kc, kin, fbf, fbm, ext)
    return mass, f


@njit(cache=True)
def solve(mass, f, active):
    """``M_aa du_a = f_a`` over the ``active`` DOFs by Cholesky factorisation: ``(du/dt (16,), status)``,
    ``du/dt`` zero for inactive DOFs, status 0, or 1 when ``M_aa`` is not positive definite."""
    udot = np.zeros(NDOF)
    na = active.size
    lo = np.zeros((na, na))
    y = np.empty(na)
    for ia in range(na):
        for ib in range(ia + 1):
            acc = mass[active[ia], active[ib]]
            for kk in range(ib):
                acc -= lo[ia, kk] * lo[ib, kk]
            if ia == ib:
                if not acc > 0.0:
                    return udot, 1
                lo[ia, ia] = math.sqrt(acc)
            else:
                lo[ia, ib] = acc / lo[ib, ib]
    for ia in range(na):
        acc = f[active[ia]]
        for kk in range(ia):
            acc -= lo[ia, kk] * y[kk]
        y[ia] = acc / lo[ia, ia]
    for ia in range(na - 1, -1, -1):
        acc = y[ia]
        for kk in range(ia + 1, na):
            acc -= lo[kk, ia] * udot[active[kk]]
        udot[active[ia]] = acc / lo[ia, ia]
    return udot, 0


@njit(cache=True)
def rhs(q, u, pitch, sc, bl, tw, kc, bf, bm, ext, active):
    """``(du/dt, status)`` at ``(q, u)``: :func:`kinematics`, :func:`assemble` and :func:`solve` in one
    compiled call, so that the integrator does not box the kinematics."""
    kin = kinematics(q, u, pitch, sc, bl, tw)
    mass, f = assemble(q, u, kin, sc, bl, tw, kc, bf, bm, ext)
    return solve(mass, f, active)
