"""Packed inputs of the compiled kane_native kernels (:mod:`.fast_kinematics`, :mod:`.fast_assembly`).

The model's constants travel as four float64 arrays so that each kernel has one compiled signature:
``sc`` (scalars), ``bl`` (blade table, rows x N nodes), ``tw`` (tower table, rows x NT nodes) and ``kc``
(stacked K and C); the applied loads as ``bf``, ``bm`` (3, N, 3) and ``ext``. Their layouts are the named
index constants below (numba freezes module-level integers into compile-time constants, so named indexing
costs nothing). The kinematics come back as the namedtuple :class:`KinArrays` (the fields of
:class:`backends.kane_native.model.Kinematics` after ``q`` and ``u``).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from backends.kane_native.model import KaneModel, Kinematics
from harness.errors import SpecError
from harness.spec.dofs import NB

__all__ = ["KIN_FIELDS", "KinArrays", "N_HUB", "pack"]


class KinArrays(NamedTuple):
    """The kinematics arrays of one state, in the field order of :class:`Kinematics` after (q, u); see
    there for shapes and meaning (vectors in ElastoDyn's basis ``(x, z, -y)``)."""

    b: np.ndarray
    d: np.ndarray
    c: np.ndarray
    e: np.ndarray
    i: np.ndarray
    j: np.ndarray
    r_o: np.ndarray
    r_u: np.ndarray
    r_q: np.ndarray
    r_c: np.ndarray
    r_s: np.ndarray
    r_qs: np.ndarray
    r_s0s: np.ndarray
    r_t: np.ndarray
    tip_s0s: np.ndarray
    v_o: np.ndarray
    v_u: np.ndarray
    v_q: np.ndarray
    v_c: np.ndarray
    v_s: np.ndarray
    v_t: np.ndarray
    w_b: np.ndarray
    w_n: np.ndarray
    w_h: np.ndarray
    w_g: np.ndarray
    w_m: np.ndarray
    omega_n: np.ndarray
    omega_h: np.ndarray
    omega_g: np.ndarray
    a_o_t: np.ndarray
    a_u_t: np.ndarray
    a_c_t: np.ndarray
    a_s_t: np.ndarray
    a_t_t: np.ndarray
    alpha_n_t: np.ndarray
    alpha_h_t: np.ndarray
    alpha_g_t: np.ndarray


#: Kinematics fields returned by the kernel, in the dataclass order after (q, u).
KIN_FIELDS: tuple[str, ...] = KinArrays._fields
if tuple(f.name for f in dataclasses.fields(Kinematics)) != ("q", "u", *KIN_FIELDS):
    raise ImportError("backends.kane_native.fast_layout: the Kinematics fields changed; update KinArrays and the "
                      "kernels")

#: hub-chain DOFs TFA1..DrTr: the only ones that move the nacelle, hub and generator
N_HUB = 7

# ---- layout of the packed scalar constants ``sc``
(TWR_HT, TWR_BS, NAC_X, NAC_Y, NAC_Z, TWR2SHFT, OVERHANG, HUB_CM, HUB_RAD, CT, ST, FLEX_L,
 NAC_MASS, NACD2, HUB_MASS, HUB_INER, GEN_INER, GBR, YAWBR_MASS, YAW_SPR, YAW_DAMP, YAW_NEUT,
 GRAV, DR) = range(24)
CB = 24        # (3,) cos(precone) per blade
SB = 27        # (3,) sin(precone)
CAZ = 30       # (3,) cos of the blade azimuth offsets
SAZ = 33       # (3,) sin
DFA_TOP = 36   # (2,) tower-top FA mode slopes
DSS_TOP = 38   # (2,) tower-top SS mode slopes
AXFA_TOP = 40  # (2, 2) tower-top FA axial-reduction matrix, row major
AXSS_TOP = 44  # (2, 2)
PHI_TIP = 48   # (3,) blade-tip shapes along j1 (kanewt mode order)
PSI_TIP = 51   # (3,) along j2
AX_TIP = 54    # (3, 3) blade-tip axial-reduction matrix, row major
N_SC = 63
# ---- rows of the packed blade table ``bl`` (rows x N nodes)
B_R, B_MASS = 0, 1
B_PHI, B_PSI, B_DPHI, B_DPSI = 2, 5, 8, 11   # 3 rows each (mode m)
B_AX = 14                                     # 9 rows: axred[a, b] at row 14 + 3 a + b
N_BL = 23
# ---- rows of the packed tower table ``tw`` (rows x NT nodes)
T_H, T_MASS = 0, 1
T_PFA, T_PSS = 2, 4                           # 2 rows each
T_AFA, T_ASS = 6, 10                          # 4 rows each: axred[a, b] at row + 2 a + b
N_TW = 14
# ---- layout of ``ext``: nacelle force (3), nacelle moment (3), generator torque, yaw moment, presence flags
E_NF, E_NM, E_GEN, E_YAW = 0, 3, 6, 7
E_HAS_BF, E_HAS_BM, E_HAS_NF, E_HAS_NM, E_HAS_YAW = 8, 9, 10, 11, 12
N_EXT = 13


def _pack_scalars(model: KaneModel) -> np.ndarray:
    """The model's scalar constants as ``sc`` (layout above)."""
    sc = np.zeros(N_SC)
    sc[TWR_HT], sc[TWR_BS] = model.tower_ht, model.tower_bs
    sc[NAC_X], sc[NAC_Y], sc[NAC_Z] = model.nac_cm
    sc[TWR2SHFT], sc[OVERHANG], sc[HUB_CM], sc[HUB_RAD] = (model.twr2shft, model.overhang, model.hub_cm,
                                                           model.hub_rad)
    sc[CT], sc[ST], sc[FLEX_L] = model.ct, model.st, model.flex_l
    sc[NAC_MASS], sc[NACD2], sc[HUB_MASS], sc[HUB_INER] = (model.nac_mass, model.nacd2, model.hub_mass,
                                                           model.hub_iner)
    sc[GEN_INER], sc[GBR], sc[YAWBR_MASS] = model.gen_iner, model.gbr, model.yaw_br_mass
    sc[YAW_SPR], sc[YAW_DAMP], sc[YAW_NEUT] = model.yaw_spr, model.yaw_damp, model.yaw_neut
    sc[GRAV] = model.gravity
    dr = np.asarray(model.dr, dtype=float)
    if dr.size != 1:
        raise SpecError("kane_native fast kernel: the blade element length must be uniform (scalar dr)")
    sc[DR] = float(dr)
    sc[CB:CB + 3] = np.broadcast_to(model.cb, (NB,))
    sc[SB:SB + 3] = np.broadcast_to(model.sb, (NB,))
    sc[CAZ:CAZ + 3], sc[SAZ:SAZ + 3] = model.caz, model.saz
    sc[DFA_TOP:DFA_TOP + 2], sc[DSS_TOP:DSS_TOP + 2] = model.dphi_fa_top, model.dphi_ss_top
    sc[AXFA_TOP:AXFA_TOP + 4] = np.asarray(model.ax_fa_top).reshape(4)
    sc[AXSS_TOP:AXSS_TOP + 4] = np.asarray(model.ax_ss_top).reshape(4)
    sc[PHI_TIP:PHI_TIP + 3], sc[PSI_TIP:PSI_TIP + 3] = model.phi_tip, model.psi_tip
    sc[AX_TIP:AX_TIP + 9] = np.asarray(model.axred_tip).reshape(9)
    return sc


def pack(model: KaneModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The model's constants as the kernels' arrays ``(sc, bl, tw, kc)`` (layouts above)."""
    nbn = model.n_bn
    bl = np.zeros((N_BL, nbn))
    bl[B_R], bl[B_MASS] = model.r_nodes, model.m_bn
    bl[B_PHI:B_PHI + 3], bl[B_PSI:B_PSI + 3] = model.phi, model.psi
    bl[B_DPHI:B_DPHI + 3], bl[B_DPSI:B_DPSI + 3] = model.dphi, model.dpsi
    bl[B_AX:B_AX + 9] = np.asarray(model.axred).reshape(9, nbn)

    ntn = model.n_tn
    tw = np.zeros((N_TW, ntn))
    tw[T_H], tw[T_MASS] = model.h_nodes, model.m_tn
    tw[T_PFA:T_PFA + 2], tw[T_PSS:T_PSS + 2] = model.phi_fa, model.phi_ss
    tw[T_AFA:T_AFA + 4] = np.asarray(model.ax_fa).reshape(4, ntn)
    tw[T_ASS:T_ASS + 4] = np.asarray(model.ax_ss).reshape(4, ntn)

    kc = np.stack([np.asarray(model.K, dtype=float), np.asarray(model.C, dtype=float)])
    return _pack_scalars(model), np.ascontiguousarray(bl), np.ascontiguousarray(tw), np.ascontiguousarray(kc)
