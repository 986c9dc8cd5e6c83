"""ServoDyn's inputs from kane_native's state: ElastoDyn's and InflowWind's outputs mapped as OpenFAST maps them.

``FAST_Mapping.f90`` (``Custom_ED_to_SrvD``, ``Custom_IfW_to_SrvD``) at OpenFAST v5.0.0, from ElastoDyn's
outputs (``ED_CalcOutput`` lines 1880-1921, :mod:`backends.kane_native.outputs`), SI units, angles in rad:

* ``BlPitch`` = the blade pitch (ElastoDyn's input ``BlPitchCom``), ``HSS_Spd = |GBRatio| QDT(GeAz)``,
  ``RotSpeed = QDT(GeAz) + QDT(DrTr)``, ``Yaw = YawAngle = Q(Yaw)`` (land-based: no platform yaw),
  ``YawRate = QDT(Yaw)``, ``LSSTipPxa = Q(GeAz) + Q(DrTr) + AzimB1Up + pi/2`` in [0, 2 pi);
* load- and acceleration-dependent (only when a DLL reads them; from ElastoDyn's output channels at the
  time, which need the loads and ``du/dt``): ``RotPwr`` (W), ``RootMxc1..3``, ``RootMyc1..3``, ``LSShftMxa``
  (``RotTorq``), ``LSSTipMya/Mza/Mys/Mzs``, ``YawBrMyn/Mzn`` (N m), ``LSShftFxa/Fys/Fzs`` (N),
  ``YawBrTAxp/TAyp`` (m/s^2), ``NcIMURAxs/ys/zs`` (rad/s^2);
* InflowWind's hub wind ``HubVel`` at the *moving* hub (the apex, ElastoDyn's ``HubPtMotion``): ``WindDir =
  atan2(HubVel_y, HubVel_x)``, ``HorWindV = |HubVel_xy|`` (:meth:`ServoInputs.with_wind`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from backends.kane_native.model import KaneModel, Kinematics
from harness.physics.controller.avrswap import ServoInputs
from harness.spec.dofs import I_DRTR, I_GEAZ, I_YAW, NB

__all__ = ["servo_inputs", "servo_inputs_at"]

TWO_PI = 2.0 * math.pi
KILO = 1e3


def servo_inputs(model: KaneModel, kin: Kinematics, hub_wind: np.ndarray,
                 structure: Mapping[str, float] | None) -> ServoInputs:
    """ServoDyn's inputs at the state of ``kin`` (module docstring); ``hub_wind`` (3,) m/s is InflowWind's velocity
    at the moving hub (inertial IEC frame); ``structure`` (ElastoDyn's output channels at that state,
    :func:`~backends.kane_native.outputs.structural_outputs`) gives the load- and acceleration-dependent
    inputs, which stay 0 without it."""
    return servo_inputs_at(model, kin.q, kin.u, hub_wind, structure)


def servo_inputs_at(model: KaneModel, q: np.ndarray, u: np.ndarray, hub_wind: np.ndarray,
                    structure: Mapping[str, float] | None) -> ServoInputs:
    """:func:`servo_inputs` from the state ``(q, u)`` itself (with the blade pitch ``model.pitch``)."""
    yaw = float(q[I_YAW])
    values: dict[str, object] = {
        "bl_pitch": tuple(float(p) for p in model.pitch), "hss_spd": abs(model.gbr) * float(u[I_GEAZ]),
        "rot_speed": float(u[I_GEAZ] + u[I_DRTR]), "yaw": yaw, "yaw_angle": yaw, "yaw_rate": float(u[I_YAW]),
        "lss_tip_pxa": (float(q[I_GEAZ] + q[I_DRTR]) + model.params.azim_b1_up + 0.5 * math.pi) % TWO_PI,
    }
    if structure is not None:
        out = structure
        d2r = math.pi / 180.0
        values.update(
            rot_pwr=out["RotPwr"] * KILO, lss_tip_mxa=out["RotTorq"] * KILO,
            root_myc=tuple(out[f"RootMyc{k}"] * KILO for k in range(1, NB + 1)),
            root_mxc=tuple(out[f"RootMxc{k}"] * KILO for k in range(1, NB + 1)),
            lss_tip_mya=out["LSSTipMya"] * KILO, lss_tip_mza=out["LSSTipMza"] * KILO,
            lss_tip_mys=out["LSSTipMys"] * KILO, lss_tip_mzs=out["LSSTipMzs"] * KILO,
            yaw_br_myn=out["YawBrMyn"] * KILO, yaw_br_mzn=out["YawBrMzn"] * KILO,
            lss_shft_fxa=out["LSShftFxa"] * KILO, lss_shft_fys=out["LSShftFys"] * KILO,
            lss_shft_fzs=out["LSShftFzs"] * KILO, yaw_br_taxp=out["YawBrTAxp"], yaw_br_tayp=out["YawBrTAyp"],
            ncimu_raxs=out["NcIMURAxs"] * d2r, ncimu_rays=out["NcIMURAys"] * d2r, ncimu_razs=out["NcIMURAzs"] * d2r)
    return ServoInputs(**values).with_wind(float(hub_wind[0]), float(hub_wind[1]))  # type: ignore[arg-type]
