"""ElastoDyn's output channels of kane_native in one compiled call (numba): the equations of
:func:`backends.kane_native.outputs.structural_outputs` (ElastoDyn.f90 ``ED_CalcOutput`` at OpenFAST v5.0.0),
written into a vector in the order of :data:`STRUCT_NAMES` (the order of the Python function's dict).

Loads are those the part above a cut applies to the part below: external + gravity - inertia, with the
accelerations ``a = a_t + sum_s v_s du_s/dt`` of the fresh derivative (kN, kN m); blade loads per unit length
times the element length ``dr``; no nacelle loads (the coupled path applies none).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from backends.kane_native.fast_kinematics import kinematics
from backends.kane_native.model import KaneModel
from harness.spec.dofs import DOF_NAMES, I_DRTR, I_GEAZ, I_YAW, NB, NDOF

__all__ = ["STRUCT_NAMES", "output_constants", "structural_channels", "structural_channels_kin"]

_MOTION = ("OoPDefl1", "IPDefl1", "TipDzb1", "TipDxb1", "TipDyb1", "OoPDefl2", "IPDefl2", "OoPDefl3", "IPDefl3",
           "TTDspFA", "TTDspSS", "TTDspAx", "NacYaw", "Azimuth", "RotSpeed", "LSSTipVxa", "LSSGagVxa", "GenSpeed",
           "HSShftV", "BldPitch1", "BldPitch2", "BldPitch3")
_DOFS = tuple(name for d in DOF_NAMES for name in (f"Q_{d}", f"QD_{d}"))
_LOADS = ("RootMxc1", "RootMyc1", "RootFxc1", "RootFyc1", "RootFzc1", "RootMzc1", "RootMxb1", "RootMyb1",
          "RootMxc2", "RootMyc2", "RootMxc3", "RootMyc3", "RotThrust", "LSShftFxa", "RotTorq", "RotPwr", "LSShftFys",
          "LSShftFzs", "LSSTipMya", "LSSTipMza", "LSSTipMys", "LSSTipMzs", "YawBrFxp", "YawBrFyp", "YawBrFzp",
          "YawBrMxp", "YawBrMyp", "YawBrMzp", "YawBrMyn", "YawBrMzn", "YawBrTAxp", "YawBrTAyp", "NcIMURAxs",
          "NcIMURAys", "NcIMURAzs", "TwrBsFxt", "TwrBsFyt", "TwrBsMxt", "TwrBsMyt", "TwrBsMzt")
#: The channels of :func:`structural_channels`, in its output order
STRUCT_NAMES: tuple[str, ...] = _MOTION + _DOFS + _LOADS
_I_DOFS = len(_MOTION)
_I_LOADS = len(_MOTION) + len(_DOFS)
KILO = 1e-3
RPM = 30.0 / np.pi

# output_constants layout
(C_G, C_FLEX, C_TWR_BS, C_TWR_HT, C_AZ_B1, C_GBR, C_DR, C_HUB_M, C_HUB_I, C_NAC_M, C_YBR_M, C_NACD2,
 C_GEN_I) = range(13)


def output_constants(model: KaneModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(c, m_bn, m_tn)``: the scalars of the channels (``C_*`` layout) and the blade and tower element masses."""
    c = np.array([model.gravity, model.flex_l, model.tower_bs, model.tower_ht, model.params.azim_b1_up, model.gbr,
                  float(model.dr), model.hub_mass, model.hub_iner, model.nac_mass, model.yaw_br_mass, model.nacd2,
                  model.gen_iner], dtype=float)
    return c, np.ascontiguousarray(model.m_bn, dtype=float), np.ascontiguousarray(model.m_tn, dtype=float)


@njit(cache=True, inline="always")
def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@njit(cache=True, inline="always")
def _sub(a, b):
    return np.array([a[0] - b[0], a[1] - b[1], a[2] - b[2]])


@njit(cache=True)
def _rigid(inertia, axis, alpha, omega):
    """``I alpha + omega x (I omega)`` for ``I = inertia axis axis^T``."""
    a, w, cr = _dot(axis, alpha), _dot(axis, omega), _cross(omega, axis)
    out = np.empty(3)
    for x in range(3):
        out[x] = inertia * (axis[x] * a + w * cr[x])
    return out


@njit(cache=True)
def _acc(a_t, v, udot):
    """``a_t + udot @ v`` for one point, ``v`` (NDOF, 3)."""
    out = a_t.copy()
    for s in range(NDOF):
        for x in range(3):
            out[x] += udot[s] * v[s, x]
    return out


@njit(cache=True)
def _motion(q, u, pitch, kin, c, out):
    """Deflections, angles, speeds and the DOF values into ``out`` (:func:`.outputs._motion_outputs`)."""
    i = 0
    for k in range(NB):
        tip = kin.tip_s0s[k] - c[C_FLEX] * kin.j[k, 2]
        out[i], out[i + 1] = _dot(tip, kin.i[k, 0]), _dot(tip, kin.i[k, 1])
        i += 2
        if k == 0:
            out[i], out[i + 1], out[i + 2] = _dot(tip, kin.i[k, 2]), _dot(tip, kin.j[k, 0]), _dot(tip, kin.j[k, 1])
            i += 3
    r_opo = kin.r_o.copy()
    r_opo[1] -= c[C_TWR_BS] + c[C_TWR_HT] - c[C_TWR_BS]
    out[i], out[i + 1], out[i + 2] = r_opo[0], -r_opo[2], r_opo[1]
    out[i + 3] = np.rad2deg(q[I_YAW])
    az = (q[I_GEAZ] + q[I_DRTR] + c[C_AZ_B1] + 0.5 * np.pi) % (2 * np.pi)
    out[i + 4] = np.rad2deg(az)
    out[i + 5] = out[i + 6] = (u[I_GEAZ] + u[I_DRTR]) * RPM
    out[i + 7] = u[I_GEAZ] * RPM
    out[i + 8] = out[i + 9] = abs(c[C_GBR]) * u[I_GEAZ] * RPM
    for k in range(NB):
        out[i + 10 + k] = np.rad2deg(pitch[k])
    for n in range(NDOF):
        out[_I_DOFS + 2 * n] = q[n]
        out[_I_DOFS + 2 * n + 1] = u[n]


@njit(cache=True)
def _rotor(u, udot, kin, c, m_bn, bf, bm, has_blade_loads, out):
    """Blade-root and rotor loads into ``out``; returns the rotor's force and moment about the apex."""
    g = np.array([0.0, c[C_G], 0.0])
    nbn = m_bn.size
    o = _I_LOADS
    frc_rot = np.zeros(3)
    mom_rot = np.zeros(3)
    for k in range(NB):
        mom_root = np.zeros(3)
        frc_root = np.zeros(3)
        for n in range(nbn):       # per component: numba compiles this faster than 3-vector expressions
            a_s = _acc(kin.a_s_t[k, n], kin.v_s[k, n], udot)
            fb = np.empty(3)
            mb = np.zeros(3)
            for x in range(3):
                fb[x] = -m_bn[n] * (g[x] + a_s[x])
            if has_blade_loads:
                for x in range(3):
                    fb[x] = fb[x] + bf[k, n, x] * c[C_DR]
                    mb[x] = mb[x] + bm[k, n, x] * c[C_DR]
            m_root, m_rot = _cross(kin.r_s0s[k, n], fb), _cross(kin.r_qs[k, n], fb)
            for x in range(3):
                mom_root[x] += m_root[x] + mb[x]
                frc_root[x] += fb[x]
                frc_rot[x] += fb[x]
                mom_rot[x] += m_rot[x] + mb[x]
        i1, i2, i3 = kin.i[k, 0], kin.i[k, 1], kin.i[k, 2]
        if k == 0:
            out[o], out[o + 1] = _dot(mom_root, i1) * KILO, _dot(mom_root, i2) * KILO
            out[o + 2], out[o + 3], out[o + 4] = (_dot(frc_root, i1) * KILO, _dot(frc_root, i2) * KILO,
                                                  _dot(frc_root, i3) * KILO)
            out[o + 5] = _dot(mom_root, i3) * KILO
            out[o + 6], out[o + 7] = _dot(mom_root, kin.j[0, 0]) * KILO, _dot(mom_root, kin.j[0, 1]) * KILO
        else:
            out[o + 6 + 2 * k], out[o + 7 + 2 * k] = _dot(mom_root, i1) * KILO, _dot(mom_root, i2) * KILO
    alpha_h = _acc(kin.alpha_h_t, kin.w_h, udot)
    a_c = _acc(kin.a_c_t, kin.v_c, udot)
    f_hub, r_cq = np.empty(3), np.empty(3)
    for x in range(3):
        f_hub[x] = -c[C_HUB_M] * (g[x] + a_c[x])
        r_cq[x] = kin.r_c[x] - kin.r_q[x]
    m_hub = _cross(r_cq, f_hub)
    m_rigid = _rigid(c[C_HUB_I], kin.e[0], alpha_h, kin.omega_h)
    for x in range(3):
        frc_rot[x] += f_hub[x]
        mom_rot[x] += m_hub[x] - m_rigid[x]
    e1, e2, e3, c2, c3 = kin.e[0], kin.e[1], kin.e[2], kin.c[1], kin.c[2]
    o += 12
    out[o] = out[o + 1] = _dot(frc_rot, e1) * KILO
    out[o + 2] = _dot(mom_rot, e1) * KILO
    out[o + 3] = out[o + 2] * (u[I_GEAZ] + u[I_DRTR])
    out[o + 4], out[o + 5] = -_dot(frc_rot, c3) * KILO, _dot(frc_rot, c2) * KILO
    out[o + 6], out[o + 7] = _dot(mom_rot, e2) * KILO, _dot(mom_rot, e3) * KILO
    out[o + 8], out[o + 9] = -_dot(mom_rot, c3) * KILO, _dot(mom_rot, c2) * KILO
    return frc_rot, mom_rot


@njit(cache=True)
def _tower(udot, kin, c, m_tn, frc_rot, mom_rot, out):
    """Yaw-bearing, nacelle-IMU and tower-base channels into ``out`` (:func:`.outputs._tower_outputs`)."""
    g = np.array([0.0, c[C_G], 0.0])
    alpha_n = _acc(kin.alpha_n_t, kin.w_n, udot)
    alpha_g = _acc(kin.alpha_g_t, kin.w_g, udot)
    a_u = _acc(kin.a_u_t, kin.v_u, udot)
    a_o = _acc(kin.a_o_t, kin.v_o, udot)
    f_nac, frc_top, mom_top = np.empty(3), np.empty(3), np.empty(3)   # per component (see _rotor)
    for x in range(3):
        f_nac[x] = -c[C_NAC_M] * (g[x] + a_u[x])
        frc_top[x] = frc_rot[x] + f_nac[x] + -c[C_YBR_M] * (g[x] + a_o[x])
    m_q, m_u = _cross(_sub(kin.r_q, kin.r_o), frc_rot), _cross(_sub(kin.r_u, kin.r_o), f_nac)
    m_n = _rigid(c[C_NACD2], kin.d[1], alpha_n, kin.omega_n)
    m_g = _rigid(c[C_GEN_I], kin.c[0], alpha_g, kin.omega_g)
    for x in range(3):
        mom_top[x] = mom_rot[x] + m_q[x] + m_u[x] - m_n[x] - m_g[x]
    b1, b3, d2, d3 = kin.b[0], kin.b[2], kin.d[1], kin.d[2]
    o = _I_LOADS + 22
    out[o], out[o + 1], out[o + 2] = _dot(frc_top, b1) * KILO, -_dot(frc_top, b3) * KILO, _dot(frc_top, d2) * KILO
    out[o + 3], out[o + 4], out[o + 5] = _dot(mom_top, b1) * KILO, -_dot(mom_top, b3) * KILO, _dot(mom_top, d2) * KILO
    out[o + 6], out[o + 7] = -_dot(mom_top, d3) * KILO, _dot(mom_top, d2) * KILO
    out[o + 8], out[o + 9] = _dot(a_o, b1), -_dot(a_o, b3)
    c1, c2, c3 = kin.c[0], kin.c[1], kin.c[2]
    out[o + 10] = np.rad2deg(_dot(alpha_n, c1))
    out[o + 11] = -np.rad2deg(_dot(alpha_n, c3))
    out[o + 12] = np.rad2deg(_dot(alpha_n, c2))
    frc_base = frc_top.copy()
    mom_t = np.zeros(3)
    r_base = np.array([0.0, c[C_TWR_BS], 0.0])
    ft = np.empty(3)
    for n in range(m_tn.size):
        a_t = _acc(kin.a_t_t[n], kin.v_t[n], udot)
        for x in range(3):
            ft[x] = -m_tn[n] * (g[x] + a_t[x])
        m_t = _cross(_sub(kin.r_t[n], r_base), ft)
        for x in range(3):
            frc_base[x] += ft[x]
            mom_t[x] += m_t[x]
    m_o = _cross(_sub(kin.r_o, r_base), frc_top)
    mom_base = np.empty(3)
    for x in range(3):
        mom_base[x] = mom_top[x] + m_o[x] + mom_t[x]
    out[o + 13], out[o + 14] = frc_base[0] * KILO, -frc_base[2] * KILO
    out[o + 15], out[o + 16], out[o + 17] = mom_base[0] * KILO, -mom_base[2] * KILO, mom_base[1] * KILO


@njit(cache=True)
def structural_channels(q, u, udot, pitch, bf, bm, has_blade_loads, sc, bl, tw, c, m_bn, m_tn, out):
    """Every channel of :data:`STRUCT_NAMES` at ``(q, u)`` with ``du/dt = udot``, blade pitch ``pitch`` and the
    blade loads ``bf``, ``bm`` (B, M, 3) per unit length (ElastoDyn basis) into ``out``."""
    kin = kinematics(q, u, pitch, sc, bl, tw)
    structural_channels_kin(q, u, udot, pitch, kin, bf, bm, has_blade_loads, c, m_bn, m_tn, out)


@njit(cache=True)
def structural_channels_kin(q, u, udot, pitch, kin, bf, bm, has_blade_loads, c, m_bn, m_tn, out):
    """:func:`structural_channels` with the kinematics ``kin`` of the state given (a :class:`KinArrays`)."""
    _motion(q, u, pitch, kin, c, out)
    frc_rot, mom_rot = _rotor(u, udot, kin, c, m_bn, bf, bm, has_blade_loads, out)
    _tower(udot, kin, c, m_tn, frc_rot, mom_rot, out)
