"""Sensors of the Exudyn turbine and their conversion to OpenFAST output channels.

Channel definitions and signs follow ElastoDyn (ElastoDyn.f90 ``ED_CalcOutput``):

* ``TTDspFA = q_TFA1 + q_TFA2`` (m), ``TTDspSS = -(q_TSS1 + q_TSS2)`` (m, lateral along +y);
* ``NacYaw`` (deg) the relative nacelle-bearing rotation about the yaw axis;
* ``LSSTipVxa = RotSpeed = (qd_GeAz + qd_DrTr) 30/pi`` (rpm), ``LSSGagVxa = qd_GeAz 30/pi``,
  ``GenSpeed = HSShftV = |GBRatio| LSSGagVxa`` (rpm);
* ``Azimuth = q_GeAz + q_DrTr + AzimB1Up + pi/2`` (deg, mod 360); ``Q_GeAz`` wrapped as ElastoDyn does
  (``q_GeAz - 2 pi floor((q_GeAz + q_DrTr) / 2 pi)``);
* blade-root loads of blade 1 at the root S(0) (``RootFxc1 ... RootMzc1`` in the coned frame i, ``RootMxb1``,
  ``RootMyb1`` in the pitched frame j), yaw-bearing loads (``YawBrFxp ... YawBrMzp`` in the tower-top frame b)
  and tower-base loads (``TwrBsFxt ... TwrBsMzt``, ``TwrBsMyt`` about +y),
  each the load the part above the cut applies to the part below (kN, kN m). They are the reaction forces
  of the root and base clamps: Exudyn's ``ForceLocal`` of an ``ObjectJointGeneric`` is the force on marker 0
  in marker-0 axes, and its ``TorqueLocal`` is (T_x, -T_y, -T_z) of the torque on marker 0 (measured on
  single-body tests with known loads, ``tests/backends/exudyn/test_exudyn_model.py``). As index-3 Lagrange
  multipliers they
  carry the generalized-alpha algorithmic lag of a few steps at t = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backends.exudyn import frames
from backends.exudyn.turbine import TurbineModel
from harness.spec.dofs import TOWER_DOFS

TORQUE_SIGN = np.array([1.0, -1.0, -1.0])


@dataclass
class StructureSensors:
    """Sensor indices of the non-blade parts."""

    ids: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def add(cls, model: TurbineModel) -> StructureSensors:
        import exudyn as exu
        import exudyn.itemInterface as eii

        mbs = model.mbs
        ov = exu.OutputVariableType
        ids: dict[str, Any] = {}

        def node(name: str, n: Any, var: Any) -> None:
            ids[name] = mbs.AddSensor(eii.SensorNode(nodeNumber=n, outputVariableType=var,
                                                     storeInternal=True))

        def obj(name: str, o: Any, var: Any) -> None:
            ids[name] = mbs.AddSensor(eii.SensorObject(objectNumber=o, outputVariableType=var,
                                                       storeInternal=True))

        node("tower_q", model.tower.node_modal, ov.Coordinates)
        node("tower_qd", model.tower.node_modal, ov.Coordinates_t)
        node("geaz", model.node_geaz, ov.Coordinates)
        node("geaz_d", model.node_geaz, ov.Coordinates_t)
        obj("yaw", model.yaw_spring, ov.Displacement)
        obj("yaw_d", model.yaw_spring, ov.Velocity)
        if model.drivetrain_flexible:
            obj("drtr", model.drivetrain, ov.Displacement)
            obj("drtr_d", model.drivetrain, ov.Velocity)
        obj("root_f", model.blades.root_joints[0], ov.ForceLocal)
        obj("root_m", model.blades.root_joints[0], ov.TorqueLocal)
        obj("top_f", model.top_joint, ov.ForceLocal)
        obj("top_m", model.top_joint, ov.TorqueLocal)
        obj("base_f", model.base_joint, ov.ForceLocal)
        obj("base_m", model.base_joint, ov.TorqueLocal)
        return cls(ids=ids)


def output_rows(time: np.ndarray, dt_out: float, tmax: float) -> np.ndarray:
    """Indices of the stored sensor rows on the output grid 0, dt_out, ..., tmax (one per grid time)."""
    n = int(round(tmax / dt_out)) + 1
    k = np.rint(time / dt_out).astype(int)
    on_grid = np.abs(time - k * dt_out) < 1e-6 * dt_out + 1e-9
    rows = np.full(n, -1)
    for i in np.flatnonzero(on_grid & (k >= 0) & (k < n)):
        rows[k[i]] = i
    if np.any(rows < 0):
        missing = int(np.flatnonzero(rows < 0)[0])
        raise RuntimeError(f"exudyn sensors have no sample at t = {missing * dt_out:.4f} s")
    return rows


def _coned_from_pitched_rows(pitch: np.ndarray) -> np.ndarray:
    """``Rz(-pitch)`` (t, 3, 3) for a pitch history (rad): pitched-frame to coned-frame components."""
    c, s = np.cos(pitch), np.sin(pitch)
    out = np.zeros((pitch.size, 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, s, -s, c, 1.0
    return out


def structure_channels(model: TurbineModel, sens: StructureSensors, rows: np.ndarray,
                       pitch: np.ndarray | None = None) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Tower, yaw, drivetrain and load channels (see the module docstring); ``pitch`` (rows, B) each blade's
    pitch (rad) at the output times (default: the initial ``BlPitch``)."""
    mbs, p = model.mbs, model.params

    def get(name: str) -> np.ndarray:
        return mbs.GetSensorStoredData(sens.ids[name])[rows, 1:]

    ch: dict[str, np.ndarray] = {}
    un: dict[str, str] = {}

    def put(name: str, value: np.ndarray, unit: str) -> None:
        ch[name] = np.asarray(value, dtype=float)
        un[name] = unit

    q, qd = get("tower_q"), get("tower_qd")
    for i, name in enumerate(TOWER_DOFS):
        put(f"Q_{name}", q[:, i], "(m)")
        put(f"QD_{name}", qd[:, i], "(m/s)")
    put("TTDspFA", q[:, 0] + q[:, 1], "(m)")
    put("TTDspSS", -(q[:, 2] + q[:, 3]), "(m)")
    yaw, yaw_d = get("yaw")[:, 0], get("yaw_d")[:, 0]
    put("NacYaw", np.rad2deg(yaw), "(deg)")
    put("Q_Yaw", yaw, "(rad)")
    put("QD_Yaw", yaw_d, "(rad/s)")
    geaz, geaz_d = get("geaz")[:, 0], get("geaz_d")[:, 0]
    if model.drivetrain_flexible:
        drtr, drtr_d = get("drtr")[:, 0], get("drtr_d")[:, 0]
    else:
        drtr = drtr_d = np.zeros_like(geaz)
    two_pi = 2.0 * np.pi
    put("Q_GeAz", geaz - two_pi * np.floor((geaz + drtr) / two_pi), "(rad)")
    put("QD_GeAz", geaz_d, "(rad/s)")
    put("Q_DrTr", drtr, "(rad)")
    put("QD_DrTr", drtr_d, "(rad/s)")
    rpm = 30.0 / np.pi
    azimuth = np.mod(np.rad2deg(geaz + drtr + p.azim_b1_up + 0.5 * np.pi), 360.0)
    put("Azimuth", np.where(azimuth > 360.0 - 1e-9, 0.0, azimuth), "(deg)")
    put("RotSpeed", (geaz_d + drtr_d) * rpm, "(rpm)")
    put("LSSTipVxa", (geaz_d + drtr_d) * rpm, "(rpm)")
    put("LSSGagVxa", geaz_d * rpm, "(rpm)")
    put("GenSpeed", abs(p.gb_ratio) * geaz_d * rpm, "(rpm)")
    put("HSShftV", abs(p.gb_ratio) * geaz_d * rpm, "(rpm)")
    if pitch is None:
        pitch = np.full((len(rows), p.spec.rotor.NumBl), model.init.pitch)
    for k in range(p.spec.rotor.NumBl):
        put(f"BldPitch{k + 1}", np.rad2deg(pitch[:, k]), "(deg)")

    # blade-1 root loads: marker 0 is the hub-side clamp; its axes in pitched-frame (j) components are the
    # columns of the blade set's root_axes (identity for the modal blades). ForceLocal is in that frame as
    # built (pitched by the initial BlPitch), TorqueLocal in it turned by the pitch drive's offset, i.e. in
    # the blade frame pitched by the current pitch (both measured, tests/backends/exudyn/test_pitch.py).
    axes = np.asarray(getattr(model.blades, "root_axes", np.eye(3)))
    f_j = (get("root_f") * 1e-3) @ axes.T
    m_j = (get("root_m") * TORQUE_SIGN * 1e-3) @ axes.T
    f_i = f_j @ frames.coned_from_pitched(model.init.pitch).T
    m_i = np.einsum("tab,tb->ta", _coned_from_pitched_rows(pitch[:, 0]), m_j)
    for axis, col in (("x", 0), ("y", 1), ("z", 2)):
        put(f"RootF{axis}c1", f_i[:, col], "(kN)")
        put(f"RootM{axis}c1", m_i[:, col], "(kN-m)")
    put("RootMxb1", m_j[:, 0], "(kN-m)")
    put("RootMyb1", m_j[:, 1], "(kN-m)")
    # yaw bearing: marker 0 is the tower-top frame b (ElastoDyn YawBrFxp = FrcONcRt . b1,
    # YawBrFyp = -FrcONcRt . b3 = FrcONcRt . y_b)
    ft = get("top_f") * 1e-3
    mt = get("top_m") * TORQUE_SIGN * 1e-3
    for axis, col in (("x", 0), ("y", 1), ("z", 2)):
        put(f"YawBrF{axis}p", ft[:, col], "(kN)")
        put(f"YawBrM{axis}p", mt[:, col], "(kN-m)")
    # tower base: marker 0 is the ground (inertial axes)
    fb = get("base_f") * 1e-3
    mb = get("base_m") * TORQUE_SIGN * 1e-3
    for axis, col in (("x", 0), ("y", 1), ("z", 2)):
        put(f"TwrBsF{axis}t", fb[:, col], "(kN)")
        put(f"TwrBsM{axis}t", mb[:, col], "(kN-m)")
    return ch, un
