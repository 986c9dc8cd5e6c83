"""The ``avrSWAP`` records ServoDyn fills before each DLL call and reads after it.

``Fill_avrSWAP``/``Fill_EXavrSWAP`` and ``Retrieve_avrSWAP``/``CheckDLLReturnValues`` of
``BladedInterface.f90`` and ``BladedInterface_EX.f90`` (OpenFAST v5.0.0). Record numbers are the
Bladed manual's 1-based ones. The measured values come from :class:`ServoInputs` (ServoDyn's input
type ``u`` at the call time; in loose coupling these are ElastoDyn's and InflowWind's outputs
*extrapolated* to the call time, see :mod:`harness.physics.controller.coupling`).

Filled on every call (``->``), SI units:

=====  =============================================================================================
1      status: 0 first call, 1 later calls, -1 final call (set by the caller of the final call only)
2      time t (single precision)
3      communication interval ``DLL_DT``
4      blade 1 pitch ``u%BlPitch(1)`` (33, 34: blades 2, 3)
5-9    ``Ptch_SetPnt``, ``Ptch_Min``, ``Ptch_Max``, ``PtchRate_Min``, ``PtchRate_Max`` (ServoDyn file)
10     0 (pitch position actuator)
11     ServoDyn's current demanded pitch of blade 1 = the DLL's previous demand (``BlPitchInit`` at first)
12     0 (demanded pitch rate)
13     ``GenPwr_Dem``; 16-19 ``Gain_OM`` (0 with a torque table), ``GenSpd_MinOM``, ``GenSpd_MaxOM``,
       ``GenSpd_Dem``; 22 ``GenTrq_Dem``
14     measured shaft power ``u%RotPwr`` (ElastoDyn ``RotPwr``)
15     electrical power from the previous step (``ElecPwr_prev``, 0 at the first two calls)
20     generator speed ``u%HSS_Spd`` (ElastoDyn ``|GBRatio| QDT(GeAz)``, channel ``GenSpeed``)
21     rotor speed ``u%RotSpeed`` (``QDT(GeAz) + QDT(DrTr)``, channel ``RotSpeed``)
23     generator torque from the previous step (``GenTrq_prev``: the previous DLL demand; 0 at first)
24     yaw error ``u%YawErr = WindDir - YawAngle`` with ``WindDir = atan2(HubVel_y, HubVel_x)``
25, 26 torque table start record (165, or 0 without a table) and ``DLL_NumTrq``
27     hub wind speed ``u%HorWindV = sqrt(HubVel_x^2 + HubVel_y^2)``: InflowWind's horizontal wind at the
       (moving) hub, not the rotor-averaged or the fixed-point ``Wind1VelX``
28     ``Ptch_Cntrl``; 29: 0 (yaw rate control)
30-32  blade root out-of-plane moments ``u%RootMyc`` (ElastoDyn ``RootMyc1..3``); 69-71 in-plane ``RootMxc``
35     generator contactor: the DLL's previous value (1 at first); record 36 (brake) is *not* refilled
37     nacelle yaw from North ``YawAngle - NacYaw_North``
49-51  message, input-file, root-name buffer lengths + 1; 64 ``avcOUTNAME`` buffer length (set by
       :class:`~harness.physics.controller.bladed.BladedDLL`)
53, 54 tower-top fore-aft / side-side acceleration ``YawBrTAxp``, ``YawBrTAyp`` (ElastoDyn, m/s^2, the
       yaw bearing's acceleration without gravity along the tower-top axes)
60     rotor azimuth ``u%LSSTipPxa`` (ElastoDyn ``QT(GeAz) + QT(DrTr) + AzimB1Up + pi/2`` in [0, 2 pi))
61-63  number of blades, 300 (logging channels), 165 + 2 DLL_NumTrq (logging start record)
66     1001 (start of platform motions); 73-78 ``LSSTipMya, LSSTipMza, LSSTipMys, LSSTipMzs, YawBrMyn,
       YawBrMzn``; 82-84 ``NcIMURAxs, NcIMURAys, NcIMURAzs``; 95, 96 ``AirDens``, ``AvgWindSpeed``; 98: 0;
       109 ``LSShftMxa`` (shaft torque); 110-112 ``LSShftFxa, LSShftFys, LSShftFzs``; 117: 0; 129: 3300
165..  torque-speed table (speed, torque pairs)
1000   1.0 (extended-array version); 1001-1018 platform displacement, rotation (small-angle), velocity,
       angular velocity, acceleration, angular acceleration (all 0 on land)
=====  =============================================================================================

Read after every call (``<-``): 35 generator contactor (must be 0 or 1), 36 brake flag (0 off; 1 on:
linear ramp from the deployment time over ``HSSBrDT`` to ``HSSBrTqF``; 16: torque from record 107),
41 yaw torque demand, 42-44 individual pitch demands (``Ptch_Cntrl = 1``) or 45 collective (46, the
rate, is ignored), 47 generator torque demand, 48 yaw rate demand, 55/56 pitch/torque override (must be
0), 65 number of logging channels (<= 300), 102 yaw-control flag (0, or 4 = use the torque of
record 41), 120-122 airfoil commands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from harness.physics.controller.bladed import MAX_LOGGING_CHANNELS, BladedDLL
from harness.physics.controller.errors import ControllerProtocolError

if TYPE_CHECKING:
    from harness.physics.controller.servodyn import BladedSettings, DllState

__all__ = ["ServoInputs", "fill_avrswap", "retrieve_avrswap", "TABLE_START", "EXAVRSWAP_VERSION"]

TABLE_START = 165          # BladedInterface.f90, R = R_v43
EXAVRSWAP_VERSION = 1.0    # BladedInterface_EX.f90, EXavrSWAP_Ver


#: records set from the ``values`` tuple of :func:`fill_avrswap`, in that order
_FILLED = np.array([*range(1, 33), 35, 37, 53, 54, 60, 61, 62, 63, 66, 69, 70, 71, *range(73, 79), 82, 83, 84,
                    95, 96, 98, 109, 110, 111, 112, 117, 129])


def _zeros3() -> tuple[float, float, float]:
    return (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ServoInputs:
    """ServoDyn's inputs used by the Bladed interface (``SrvD_InputType``), SI units, angles in rad.

    From ElastoDyn (``Custom_ED_to_SrvD`` in ``FAST_Mapping.f90``): ``bl_pitch`` (``y%BlPitch``),
    ``hss_spd``, ``rot_speed``, ``rot_pwr``, ``root_myc``/``root_mxc``, ``yaw`` (nacelle yaw DOF),
    ``yaw_rate``, ``yaw_angle`` (yaw + platform yaw), ``yaw_br_taxp``/``yaw_br_tayp``, ``lss_tip_pxa``
    (azimuth), ``lss_tip_mxa`` (``LSShftMxa``), ``lss_tip_mya``, ..., ``ptfm_motion`` (18 values: TDX..RAZ).
    From InflowWind (``Custom_IfW_to_SrvD``): ``wind_dir = atan2(HubVel_y, HubVel_x)`` and ``hor_wind_v``;
    ``yaw_err`` is ``wind_dir - yaw_angle`` (:meth:`with_wind` sets it).
    """

    bl_pitch: tuple[float, ...] = _zeros3()
    hss_spd: float = 0.0
    rot_speed: float = 0.0
    rot_pwr: float = 0.0
    hor_wind_v: float = 0.0
    wind_dir: float = 0.0
    yaw_err: float = 0.0
    yaw: float = 0.0
    yaw_rate: float = 0.0
    yaw_angle: float = 0.0
    root_myc: tuple[float, ...] = _zeros3()
    root_mxc: tuple[float, ...] = _zeros3()
    yaw_br_taxp: float = 0.0
    yaw_br_tayp: float = 0.0
    lss_tip_pxa: float = 0.0
    lss_tip_mxa: float = 0.0
    lss_tip_mya: float = 0.0
    lss_tip_mza: float = 0.0
    lss_tip_mys: float = 0.0
    lss_tip_mzs: float = 0.0
    yaw_br_myn: float = 0.0
    yaw_br_mzn: float = 0.0
    ncimu_raxs: float = 0.0
    ncimu_rays: float = 0.0
    ncimu_razs: float = 0.0
    lss_shft_fxa: float = 0.0
    lss_shft_fys: float = 0.0
    lss_shft_fzs: float = 0.0
    ptfm_motion: tuple[float, ...] = field(default_factory=lambda: (0.0,) * 18)

    def with_wind(self, vel_x: float, vel_y: float) -> ServoInputs:
        """A copy with the hub wind ``(HubVel_x, HubVel_y)`` mapped as ``Custom_IfW_to_SrvD`` does."""
        wind_dir = math.atan2(vel_y, vel_x)
        values = dict(vars(self), wind_dir=wind_dir, hor_wind_v=math.hypot(vel_x, vel_y),
                      yaw_err=wind_dir - self.yaw_angle)
        return ServoInputs(**values)


def fill_avrswap(dll: BladedDLL, s: BladedSettings, st: DllState, t: float, u: ServoInputs, dll_dt: float) -> None:
    """Set the records ServoDyn sends (``Fill_avrSWAP`` + ``Fill_EXavrSWAP``); see the module table.

    On the first call (``st.sim_status == 0``) the whole array is zeroed first and the ServoDyn-side
    DLL state is reset (``Fill_CONTROL_vars``: contactor 1, torque 0, pitch demands = ``BlPitchInit``).
    """
    nb = s.num_blades
    if st.sim_status == 0:
        dll.swap[:] = 0.0
        st.gen_state, st.gen_trq, st.yaw_rate_com, st.hss_br_trq_demand = 1, 0.0, 0.0, 0.0
        st.brake_flag, st.hss_br_deployed = 0, False
        st.prev_bl_pitch = np.array(s.bl_pitch_init, dtype=float)
        st.bl_pitch_com = np.array(s.bl_pitch_init, dtype=float)
        st.bl_airfoil_com = np.zeros(nb)
    st.current_time = t
    st.override_yaw_rate_with_torque = False
    ntrq = len(s.torque_table)
    pitch = tuple(u.bl_pitch) + (0.0,) * (3 - nb)
    values = (
        st.sim_status, np.float32(t), dll_dt, pitch[0], s.ptch_setpnt, s.ptch_min, s.ptch_max, s.ptchrate_min,
        s.ptchrate_max, 0.0, st.bl_pitch_com[0], 0.0, s.genpwr_dem, u.rot_pwr, st.elec_pwr_prev,
        0.0 if ntrq else s.gain_om, s.genspd_minom, s.genspd_maxom, s.genspd_dem, u.hss_spd, u.rot_speed,
        s.gentrq_dem, st.gen_trq_prev, u.yaw_err, TABLE_START if ntrq else 0.0, ntrq, u.hor_wind_v,
        s.ptch_cntrl, 0.0, *u.root_myc, st.gen_state, u.yaw_angle - s.nac_yaw_north, u.yaw_br_taxp,
        u.yaw_br_tayp, u.lss_tip_pxa, nb, MAX_LOGGING_CHANNELS, TABLE_START + 2 * ntrq, 1001.0, *u.root_mxc,
        u.lss_tip_mya, u.lss_tip_mza, u.lss_tip_mys, u.lss_tip_mzs, u.yaw_br_myn, u.yaw_br_mzn, u.ncimu_raxs,
        u.ncimu_rays, u.ncimu_razs, s.air_dens, s.avg_wind_speed, 0.0, u.lss_tip_mxa, u.lss_shft_fxa,
        u.lss_shft_fys, u.lss_shft_fzs, 0.0, dll.swap.size,
    )
    dll.swap[_FILLED - 1] = values
    if nb > 1:
        dll[33] = pitch[1]
    if nb > 2:
        dll[34] = pitch[2]
    for i, (speed, torque) in enumerate(s.torque_table):
        dll[TABLE_START + 2 * i] = speed
        dll[TABLE_START + 2 * i + 1] = torque
    if dll.swap.size >= 2000:
        dll[1000] = EXAVRSWAP_VERSION
        dll.swap[1000:1018] = np.asarray(u.ptfm_motion, dtype=np.float32)


def retrieve_avrswap(dll: BladedDLL, s: BladedSettings, st: DllState) -> list[str]:
    """Read the DLL's demands into ``st`` (``Retrieve_avrSWAP`` + ``CheckDLLReturnValues``).

    Returns ServoDyn's non-fatal complaints (``ErrID_Severe``: pitch or torque override requested,
    invalid yaw-control flag); the fatal ones raise.

    Raises:
        ControllerProtocolError: generator contactor not 0 or 1, brake flag not 0, 1 or 16, or more logging
            channels than 300 (ServoDyn's ``ErrID_Fatal`` checks; the message names the record).
    """
    lib = str(dll.library)
    warnings: list[str] = []
    st.gen_state = int(round(dll[35]))
    st.brake_flag = int(round(dll[36]))
    st.yaw_torque_demand = dll[41]
    if s.ptch_cntrl == 1:
        st.bl_pitch_com = np.array([dll[42 + k] for k in range(s.num_blades)], dtype=float)
    else:
        st.bl_pitch_com = np.full(s.num_blades, dll[45], dtype=float)
    st.gen_trq = dll[47]
    st.yaw_rate_com = dll[48]
    if int(round(dll[55])) != 0:
        warnings.append(f"Built-in pitch override unsupported. Set avrSWAP(55) to 0 in {lib}.")
    if int(round(dll[56])) != 0:
        warnings.append(f"Built-in torque override unsupported. Set avrSWAP(56) to 0 in {lib}.")
    fatal = []
    if int(round(dll[65])) > MAX_LOGGING_CHANNELS:
        fatal.append(f"Return variables exceed maximum number allowed. Set avrSWAP(65) to a number no larger "
                     f"than {MAX_LOGGING_CHANNELS} in {lib}.")
    st.override_yaw_rate_with_torque = dll[102] == 4.0
    if dll[102] not in (0.0, 4.0):
        warnings.append(f"Invalid yaw control flag. Set avrSWAP(102) to 0 or 4 in {lib}.")
    if st.brake_flag == 16:
        st.hss_br_trq_demand = dll[107]
    st.bl_airfoil_com = np.array([dll[120 + k] for k in range(s.num_blades)], dtype=float)
    if st.gen_state not in (0, 1):
        fatal.append(f"Only off and main generators supported. Set avrSWAP(35) to 0 or 1 in {lib}.")
    if st.brake_flag == 0:
        st.hss_br_trq_demand, st.hss_br_deployed = 0.0, False
    elif st.brake_flag == 1:
        if not st.hss_br_deployed:
            st.time_hss_br_deployed, st.hss_br_deployed, st.hss_br_trq_demand = st.current_time, True, 0.0
        elif st.current_time < st.time_hss_br_deployed + s.hss_br_dt:
            st.hss_br_trq_demand = (st.current_time - st.time_hss_br_deployed) / s.hss_br_dt * s.hss_br_tq_f
        else:
            st.hss_br_trq_demand = s.hss_br_tq_f
    elif st.brake_flag == 16:
        st.hss_br_deployed = False
    else:
        st.hss_br_deployed = False
        fatal.append(f"Shaft brake status set improperly. Set avrSWAP(36) to 0, 1, or 16 in {lib}.")
    if fatal:
        raise ControllerProtocolError("; ".join(fatal), library=lib, time=dll[2])
    return warnings
