"""Output channels of kane_native with OpenFAST names, units and signs (ElastoDyn.f90 ``ED_CalcOutput``,
lines 841-1500 at OpenFAST v5.0.0: tip deflections, tower-top displacements, blade pitch, blade-root,
rotor, low-speed-shaft, yaw-bearing and tower-base loads, tower-top and nacelle accelerations; among them
every ElastoDyn output ServoDyn's Bladed interface reads, ED_CalcOutput lines 1880-1921).

Loads are those the part above a cut applies to the part below: external + gravity - inertia, with
accelerations from the fresh derivative at the output time (as ED_CalcOutput does); kN and kN m.
"""

from __future__ import annotations

import numpy as np

from backends.kane_native.frames import cross
from backends.kane_native.model import A1, A2, A3, KaneModel, Kinematics, Loads
from harness.spec.dofs import ANGULAR_DOFS, DOF_NAMES, I_DRTR, I_GEAZ, I_YAW, NB

RPM = 30.0 / np.pi

STRUCTURAL_UNITS: dict[str, str] = {
    "Azimuth": "(deg)", "RotSpeed": "(rpm)", "GenSpeed": "(rpm)", "NacYaw": "(deg)",
    **{f"BldPitch{k}": "(deg)" for k in (1, 2, 3)},
    **{f"OoPDefl{k}": "(m)" for k in (1, 2, 3)}, **{f"IPDefl{k}": "(m)" for k in (1, 2, 3)},
    "TipDzb1": "(m)", "TipDxb1": "(m)", "TipDyb1": "(m)", "TTDspFA": "(m)", "TTDspSS": "(m)", "TTDspAx": "(m)",
    "LSSTipVxa": "(rpm)", "LSSGagVxa": "(rpm)", "HSShftV": "(rpm)",
    **{f"RootMxc{k}": "(kN-m)" for k in (1, 2, 3)}, **{f"RootMyc{k}": "(kN-m)" for k in (1, 2, 3)},
    "RootMzc1": "(kN-m)", "RootMxb1": "(kN-m)", "RootMyb1": "(kN-m)", "RootFxc1": "(kN)", "RootFyc1": "(kN)",
    "RootFzc1": "(kN)", "RotThrust": "(kN)", "RotTorq": "(kN-m)", "RotPwr": "(kW)", "LSShftFxa": "(kN)",
    "LSShftFys": "(kN)", "LSShftFzs": "(kN)", "LSSTipMya": "(kN-m)", "LSSTipMza": "(kN-m)", "LSSTipMys": "(kN-m)",
    "LSSTipMzs": "(kN-m)", "YawBrTAxp": "(m/s^2)", "YawBrTAyp": "(m/s^2)", "NcIMURAxs": "(deg/s^2)",
    "NcIMURAys": "(deg/s^2)", "NcIMURAzs": "(deg/s^2)",
    "YawBrFxp": "(kN)", "YawBrFyp": "(kN)", "YawBrFzp": "(kN)", "YawBrMxp": "(kN-m)", "YawBrMyp": "(kN-m)",
    "YawBrMzp": "(kN-m)", "YawBrMyn": "(kN-m)", "YawBrMzn": "(kN-m)", "TwrBsFxt": "(kN)", "TwrBsFyt": "(kN)",
    "TwrBsMxt": "(kN-m)", "TwrBsMyt": "(kN-m)", "TwrBsMzt": "(kN-m)",
}
for _d in DOF_NAMES:
    STRUCTURAL_UNITS[f"Q_{_d}"] = "(rad)" if _d in ANGULAR_DOFS else "(m)"
    STRUCTURAL_UNITS[f"QD_{_d}"] = "(rad/s)" if _d in ANGULAR_DOFS else "(m/s)"


def _rigid_torque(inertia: float, axis: np.ndarray, alpha: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``I alpha + omega x (I omega)`` for ``I = inertia * axis axis^T``."""
    return inertia * (axis * float(axis @ alpha) + float(axis @ omega) * cross(omega, axis))


def structural_outputs(model: KaneModel, kin: Kinematics, udot: np.ndarray, loads: Loads | None
                       ) -> dict[str, float]:
    """All structural channels at one time from the state, its kinematics and accelerations."""
    out = _motion_outputs(model, kin)
    out.update(_load_outputs(model, kin, udot, loads or Loads()))
    return out


def _motion_outputs(model: KaneModel, kin: Kinematics) -> dict[str, float]:
    """Deflections (m), angles (deg), speeds (rpm) and the DOF values ``Q_*``, ``QD_*``."""
    q, u = kin.q, kin.u
    out: dict[str, float] = {}
    for k in range(NB):
        tip = kin.tip_s0s[k] - model.flex_l * kin.j[k, 2]
        out[f"OoPDefl{k + 1}"] = float(tip @ kin.i[k, 0])
        out[f"IPDefl{k + 1}"] = float(tip @ kin.i[k, 1])
        if k == 0:
            out["TipDzb1"] = float(tip @ kin.i[k, 2])
            out["TipDxb1"] = float(tip @ kin.j[k, 0])
            out["TipDyb1"] = float(tip @ kin.j[k, 1])
    r_opo = kin.r_o - (model.tower_bs + model.tower_ht - model.tower_bs) * A2
    out["TTDspFA"] = float(r_opo @ A1)
    out["TTDspSS"] = float(-(r_opo @ A3))
    out["TTDspAx"] = float(r_opo @ A2)
    out["NacYaw"] = float(np.rad2deg(q[I_YAW]))
    az = (q[I_GEAZ] + q[I_DRTR] + model.params.azim_b1_up + 0.5 * np.pi) % (2 * np.pi)
    out["Azimuth"] = float(np.rad2deg(az))
    out["RotSpeed"] = out["LSSTipVxa"] = float((u[I_GEAZ] + u[I_DRTR]) * RPM)
    out["LSSGagVxa"] = float(u[I_GEAZ] * RPM)
    out["GenSpeed"] = out["HSShftV"] = float(abs(model.gbr) * u[I_GEAZ] * RPM)
    for k in range(NB):
        out[f"BldPitch{k + 1}"] = float(np.rad2deg(model.pitch[k]))
    for n, d in enumerate(DOF_NAMES):
        out[f"Q_{d}"] = float(q[n])
        out[f"QD_{d}"] = float(u[n])
    return out


def _load_outputs(model: KaneModel, kin: Kinematics, udot: np.ndarray, loads: Loads) -> dict[str, float]:
    """Blade-root, rotor, yaw-bearing and tower-base loads (kN, kN m): external + gravity - inertia of
    everything above each cut."""
    g = model.gravity * A2
    kilo = 1e-3
    out: dict[str, float] = {}
    dr = model.dr
    a_s = kin.a_s_t + np.einsum("knsx,s->knx", kin.v_s, udot)
    fb = -model.m_bn[None, :, None] * (g + a_s)
    mb = np.zeros_like(fb)
    if loads.blade_force is not None:
        fb = fb + loads.blade_force * dr
    if loads.blade_moment is not None:
        mb = mb + loads.blade_moment * dr
    # blade roots (ElastoDyn MomH0B, FrcS0B): all moments in the coned frame, the rest for blade 1
    for k in range(NB):
        mom_root = cross(kin.r_s0s[k], fb[k]).sum(axis=0) + mb[k].sum(axis=0)
        i1, i2, i3 = kin.i[k]
        out[f"RootMxc{k + 1}"], out[f"RootMyc{k + 1}"] = float(mom_root @ i1) * kilo, float(mom_root @ i2) * kilo
        if k == 0:
            frc_root = fb[0].sum(axis=0)
            out["RootFxc1"], out["RootFyc1"], out["RootFzc1"] = (float(frc_root @ v) * kilo for v in (i1, i2, i3))
            out["RootMzc1"] = float(mom_root @ i3) * kilo
            j1, j2 = kin.j[0, 0], kin.j[0, 1]
            out["RootMxb1"], out["RootMyb1"] = float(mom_root @ j1) * kilo, float(mom_root @ j2) * kilo
    # rotor (hub + blades) at the apex
    alpha_h = kin.alpha_h_t + udot @ kin.w_h
    a_c = kin.a_c_t + udot @ kin.v_c
    f_hub = -model.hub_mass * (g + a_c)
    frc_rot = fb.sum(axis=(0, 1)) + f_hub
    mom_rot = cross(kin.r_qs, fb).sum(axis=(0, 1)) + mb.sum(axis=(0, 1)) + cross(kin.r_c - kin.r_q, f_hub) \
        - _rigid_torque(model.hub_iner, kin.e[0], alpha_h, kin.omega_h)
    (e1, e2, e3), (_, c2, c3) = kin.e, kin.c
    out["RotThrust"] = out["LSShftFxa"] = float(frc_rot @ e1) * kilo
    out["RotTorq"] = float(mom_rot @ e1) * kilo
    out["RotPwr"] = out["RotTorq"] * float(kin.u[I_GEAZ] + kin.u[I_DRTR])      # kW
    out["LSShftFys"], out["LSShftFzs"] = -float(frc_rot @ c3) * kilo, float(frc_rot @ c2) * kilo
    out["LSSTipMya"], out["LSSTipMza"] = float(mom_rot @ e2) * kilo, float(mom_rot @ e3) * kilo
    out["LSSTipMys"], out["LSSTipMzs"] = -float(mom_rot @ c3) * kilo, float(mom_rot @ c2) * kilo
    out.update(_tower_outputs(model, kin, udot, loads, frc_rot, mom_rot))
    return out


def _tower_outputs(model: KaneModel, kin: Kinematics, udot: np.ndarray, loads: Loads, frc_rot: np.ndarray,
                   mom_rot: np.ndarray) -> dict[str, float]:
    """Yaw-bearing loads (everything above it, about the tower top O) and tower-base loads (kN, kN m) from
    the rotor's force ``frc_rot`` and moment ``mom_rot`` about the apex."""
    g = model.gravity * A2
    kilo = 1e-3
    out: dict[str, float] = {}
    alpha_n = kin.alpha_n_t + udot @ kin.w_n
    alpha_g = kin.alpha_g_t + udot @ kin.w_g
    a_u = kin.a_u_t + udot @ kin.v_u
    a_o = kin.a_o_t + udot @ kin.v_o
    f_nac = -model.nac_mass * (g + a_u)
    f_ybr = -model.yaw_br_mass * (g + a_o)
    frc_top = frc_rot + f_nac + f_ybr
    mom_top = mom_rot + cross(kin.r_q - kin.r_o, frc_rot) + cross(kin.r_u - kin.r_o, f_nac) \
        - _rigid_torque(model.nacd2, kin.d[1], alpha_n, kin.omega_n) \
        - _rigid_torque(model.gen_iner, kin.c[0], alpha_g, kin.omega_g)
    if loads.nacelle_force is not None:
        frc_top = frc_top + loads.nacelle_force
    if loads.nacelle_moment is not None:
        mom_top = mom_top + loads.nacelle_moment
    b1, b3, d2, d3 = kin.b[0], kin.b[2], kin.d[1], kin.d[2]
    out["YawBrFxp"], out["YawBrFyp"], out["YawBrFzp"] = (float(frc_top @ b1) * kilo, float(-(frc_top @ b3)) * kilo,
                                                         float(frc_top @ d2) * kilo)
    out["YawBrMxp"], out["YawBrMyp"], out["YawBrMzp"] = (float(mom_top @ b1) * kilo, float(-(mom_top @ b3)) * kilo,
                                                         float(mom_top @ d2) * kilo)
    out["YawBrMyn"], out["YawBrMzn"] = -float(mom_top @ d3) * kilo, float(mom_top @ d2) * kilo
    out["YawBrTAxp"], out["YawBrTAyp"] = float(a_o @ b1), -float(a_o @ b3)       # m/s^2, without gravity
    c1, c2, c3 = kin.c
    out["NcIMURAxs"], out["NcIMURAys"], out["NcIMURAzs"] = (float(np.rad2deg(alpha_n @ c1)),
                                                            -float(np.rad2deg(alpha_n @ c3)),
                                                            float(np.rad2deg(alpha_n @ c2)))   # deg/s^2
    # tower base
    a_t = kin.a_t_t + np.einsum("nsx,s->nx", kin.v_t, udot)
    ft = -model.m_tn[:, None] * (g + a_t)
    r_base = model.tower_bs * A2
    frc_base = frc_top + ft.sum(axis=0)
    mom_base = mom_top + cross(kin.r_o - r_base, frc_top) + cross(kin.r_t - r_base, ft).sum(axis=0)
    out["TwrBsFxt"], out["TwrBsFyt"] = float(frc_base @ A1) * kilo, float(-(frc_base @ A3)) * kilo
    out["TwrBsMxt"], out["TwrBsMyt"] = float(mom_base @ A1) * kilo, float(-(mom_base @ A3)) * kilo
    out["TwrBsMzt"] = float(mom_base @ A2) * kilo
    return out
