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

:class:`SwapFill` holds the record layout of one ServoDyn (the constant records computed once) and fills the
array from the inputs as a vector (:meth:`ServoInputs.as_vector`, ``U_*`` layout) in one assignment; the values
are those of the table (the float64 values cast to the array's single precision once, as before).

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

__all__ = ["ServoInputs", "SwapFill", "fill_avrswap", "retrieve_avrswap", "TABLE_START", "EXAVRSWAP_VERSION", "N_U",
           "U_ANGLES"]

TABLE_START = 165          # BladedInterface.f90, R = R_v43
EXAVRSWAP_VERSION = 1.0    # BladedInterface_EX.f90, EXavrSWAP_Ver


#: records set from the ``values`` tuple of :func:`fill_avrswap`, in that order
_FILLED = np.array([*range(1, 33), 35, 37, 53, 54, 60, 61, 62, 63, 66, 69, 70, 71, *range(73, 79), 82, 83, 84,
                    95, 96, 98, 109, 110, 111, 112, 117, 129])


#: :class:`ServoInputs` as a float vector (:meth:`ServoInputs.as_vector`): its fields in order, the per-blade
#: tuples as 3 entries (0 beyond the number of blades), ``ptfm_motion`` as 18
U_BL_PITCH, U_HSS_SPD, U_ROT_SPEED, U_ROT_PWR, U_HOR_WIND_V, U_WIND_DIR, U_YAW_ERR, U_YAW, U_YAW_RATE, U_YAW_ANGLE = \
    0, 3, 4, 5, 6, 7, 8, 9, 10, 11
U_ROOT_MYC, U_ROOT_MXC = 12, 15
(U_YAW_BR_TAXP, U_YAW_BR_TAYP, U_LSS_TIP_PXA, U_LSS_TIP_MXA, U_LSS_TIP_MYA, U_LSS_TIP_MZA, U_LSS_TIP_MYS,
 U_LSS_TIP_MZS, U_YAW_BR_MYN, U_YAW_BR_MZN, U_NCIMU_RAXS, U_NCIMU_RAYS, U_NCIMU_RAZS, U_LSS_SHFT_FXA, U_LSS_SHFT_FYS,
 U_LSS_SHFT_FZS, U_PTFM_MOTION) = range(18, 35)
N_U = U_PTFM_MOTION + 18
#: the entries extrapolated as angles (``Angles_ExtrapInterp`` in ``SrvD_Input_ExtrapInterp1``)
U_ANGLES = (U_BL_PITCH, U_BL_PITCH + 1, U_BL_PITCH + 2, U_YAW, U_YAW_ERR, U_WIND_DIR, U_YAW_ANGLE)
_U_TUPLES = {"bl_pitch": (U_BL_PITCH, 3), "root_myc": (U_ROOT_MYC, 3), "root_mxc": (U_ROOT_MXC, 3),
             "ptfm_motion": (U_PTFM_MOTION, 18)}
_U_SCALARS = {"hss_spd": U_HSS_SPD, "rot_speed": U_ROT_SPEED, "rot_pwr": U_ROT_PWR, "hor_wind_v": U_HOR_WIND_V,
              "wind_dir": U_WIND_DIR, "yaw_err": U_YAW_ERR, "yaw": U_YAW, "yaw_rate": U_YAW_RATE,
              "yaw_angle": U_YAW_ANGLE, "yaw_br_taxp": U_YAW_BR_TAXP, "yaw_br_tayp": U_YAW_BR_TAYP,
              "lss_tip_pxa": U_LSS_TIP_PXA, "lss_tip_mxa": U_LSS_TIP_MXA, "lss_tip_mya": U_LSS_TIP_MYA,
              "lss_tip_mza": U_LSS_TIP_MZA, "lss_tip_mys": U_LSS_TIP_MYS, "lss_tip_mzs": U_LSS_TIP_MZS,
              "yaw_br_myn": U_YAW_BR_MYN, "yaw_br_mzn": U_YAW_BR_MZN, "ncimu_raxs": U_NCIMU_RAXS,
              "ncimu_rays": U_NCIMU_RAYS, "ncimu_razs": U_NCIMU_RAZS, "lss_shft_fxa": U_LSS_SHFT_FXA,
              "lss_shft_fys": U_LSS_SHFT_FYS, "lss_shft_fzs": U_LSS_SHFT_FZS}
#: DllState values of the filled records (:class:`SwapFill`)
_ST_STATUS, _ST_TIME, _ST_PITCH_COM, _ST_ELEC_PWR_PREV, _ST_GEN_TRQ_PREV, _ST_GEN_STATE = range(6)


#: the records :func:`retrieve_avrswap` reads
_READ = np.array([35, 36, 41, 42, 43, 44, 45, 47, 48, 55, 56, 65, 102, 107, 120, 121, 122])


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

    def as_vector(self) -> np.ndarray:
        """The inputs as a float vector (``N_U`` entries, ``U_*`` layout)."""
        v = np.zeros(N_U)
        values = vars(self)
        for name, index in _U_SCALARS.items():
            v[index] = values[name]
        for name, (start, _) in _U_TUPLES.items():
            entries = values[name]
            v[start:start + len(entries)] = entries
        return v

    @classmethod
    def from_vector(cls, v: np.ndarray, num_blades: int = 3) -> ServoInputs:
        """The inputs of a vector of :meth:`as_vector` (``num_blades`` entries per blade tuple)."""
        values: dict[str, object] = {name: float(v[index]) for name, index in _U_SCALARS.items()}
        for name, (start, size) in _U_TUPLES.items():
            n = num_blades if size == 3 else size
            values[name] = tuple(float(x) for x in v[start:start + n])
        return cls(**values)  # type: ignore[arg-type]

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
    :class:`SwapFill` with the inputs as a vector (:meth:`ServoInputs.as_vector`).
    """
    SwapFill(s, dll.swap.size, dll_dt).fill(dll, st, t, u.as_vector())


class SwapFill:
    """``Fill_avrSWAP`` + ``Fill_EXavrSWAP`` for one ServoDyn (settings ``s``, array size, ``DLL_DT``): the records
    of the module table with the constant ones (settings, sizes, zeros) computed once; :meth:`fill` sets every
    record in one assignment from ServoDyn's inputs as a vector (``U_*`` layout) and the DLL state."""

    def __init__(self, s: BladedSettings, size: int, dll_dt: float) -> None:
        nb, ntrq = s.num_blades, len(s.torque_table)
        self.settings = s
        u = {name: ("u", index) for name, index in _U_SCALARS.items()}
        root_myc = [("u", U_ROOT_MYC + k) for k in range(3)]
        root_mxc = [("u", U_ROOT_MXC + k) for k in range(3)]
        sources: list[tuple[str, float]] = [
            ("state", _ST_STATUS), ("state", _ST_TIME), ("const", dll_dt), ("u", U_BL_PITCH), ("const", s.ptch_setpnt),
            ("const", s.ptch_min), ("const", s.ptch_max), ("const", s.ptchrate_min), ("const", s.ptchrate_max),
            ("const", 0.0), ("state", _ST_PITCH_COM), ("const", 0.0), ("const", s.genpwr_dem), u["rot_pwr"],
            ("state", _ST_ELEC_PWR_PREV), ("const", 0.0 if ntrq else s.gain_om), ("const", s.genspd_minom),
            ("const", s.genspd_maxom), ("const", s.genspd_dem), u["hss_spd"], u["rot_speed"], ("const", s.gentrq_dem),
            ("state", _ST_GEN_TRQ_PREV), u["yaw_err"], ("const", TABLE_START if ntrq else 0.0), ("const", ntrq),
            u["hor_wind_v"], ("const", s.ptch_cntrl), ("const", 0.0), *root_myc, ("state", _ST_GEN_STATE),
            ("yaw", U_YAW_ANGLE), u["yaw_br_taxp"], u["yaw_br_tayp"], u["lss_tip_pxa"], ("const", nb),
            ("const", MAX_LOGGING_CHANNELS), ("const", TABLE_START + 2 * ntrq), ("const", 1001.0), *root_mxc,
            *(u[n] for n in ("lss_tip_mya", "lss_tip_mza", "lss_tip_mys", "lss_tip_mzs", "yaw_br_myn", "yaw_br_mzn",
                             "ncimu_raxs", "ncimu_rays", "ncimu_razs")),
            ("const", s.air_dens), ("const", s.avg_wind_speed), ("const", 0.0), u["lss_tip_mxa"],
            *(u[n] for n in ("lss_shft_fxa", "lss_shft_fys", "lss_shft_fzs")), ("const", 0.0), ("const", size)]
        records: dict[int, tuple[str, float]] = dict(zip(_FILLED.tolist(), sources, strict=True))
        for k in range(1, min(nb, 3)):
            records[32 + k] = ("u", U_BL_PITCH + k)              # records 33, 34: blades 2, 3
        for i, (speed, torque) in enumerate(s.torque_table):
            records[TABLE_START + 2 * i], records[TABLE_START + 2 * i + 1] = ("const", speed), ("const", torque)
        if size >= 2000:
            records[1000] = ("const", EXAVRSWAP_VERSION)
            for k in range(18):
                records[1001 + k] = ("u", U_PTFM_MOTION + k)
        order = sorted(records)
        self.index = np.array(order, dtype=np.intp) - 1
        self.values = np.array([v if kind == "const" else 0.0 for kind, v in (records[r] for r in order)])
        where = {kind: [(i, int(records[r][1])) for i, r in enumerate(order) if records[r][0] == kind]
                 for kind in ("u", "state", "yaw")}
        self.u_pos = np.array([i for i, _ in where["u"]], dtype=np.intp)
        self.u_src = np.array([j for _, j in where["u"]], dtype=np.intp)
        self.state_pos = {j: i for i, j in where["state"]}
        self.yaw_pos = [i for i, _ in where["yaw"]]

    def fill(self, dll: BladedDLL, st: DllState, t: float, u: np.ndarray) -> None:
        """Set the records from the inputs ``u`` (``U_*`` layout) at the call time ``t`` and the state ``st``
        (the first call, ``st.sim_status == 0``, zeroes the array and resets ``st`` first; :func:`fill_avrswap`)."""
        s = self.settings
        if st.sim_status == 0:
            dll.swap[:] = 0.0
            st.gen_state, st.gen_trq, st.yaw_rate_com, st.hss_br_trq_demand = 1, 0.0, 0.0, 0.0
            st.brake_flag, st.hss_br_deployed = 0, False
            st.prev_bl_pitch = np.array(s.bl_pitch_init, dtype=float)
            st.bl_pitch_com = np.array(s.bl_pitch_init, dtype=float)
            st.bl_airfoil_com = np.zeros(s.num_blades)
        st.current_time = t
        st.override_yaw_rate_with_torque = False
        values, pos = self.values, self.state_pos
        values[self.u_pos] = u[self.u_src]
        for i in self.yaw_pos:
            values[i] = u[U_YAW_ANGLE] - s.nac_yaw_north
        values[pos[_ST_STATUS]] = st.sim_status
        values[pos[_ST_TIME]] = np.float32(t)
        values[pos[_ST_PITCH_COM]] = st.bl_pitch_com[0]
        values[pos[_ST_ELEC_PWR_PREV]] = st.elec_pwr_prev
        values[pos[_ST_GEN_TRQ_PREV]] = st.gen_trq_prev
        values[pos[_ST_GEN_STATE]] = st.gen_state
        dll.swap[self.index] = values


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
    rec = dict(zip(_READ.tolist(), dll.swap[_READ - 1].tolist(), strict=True))   # avrSWAP(r) as Python floats
    st.gen_state = int(round(rec[35]))
    st.brake_flag = int(round(rec[36]))
    st.yaw_torque_demand = rec[41]
    if s.ptch_cntrl == 1:
        st.bl_pitch_com = np.array([rec[42 + k] for k in range(s.num_blades)], dtype=float)
    else:
        st.bl_pitch_com = np.full(s.num_blades, rec[45], dtype=float)
    st.gen_trq = rec[47]
    st.yaw_rate_com = rec[48]
    if int(round(rec[55])) != 0:
        warnings.append(f"Built-in pitch override unsupported. Set avrSWAP(55) to 0 in {lib}.")
    if int(round(rec[56])) != 0:
        warnings.append(f"Built-in torque override unsupported. Set avrSWAP(56) to 0 in {lib}.")
    fatal = []
    if int(round(rec[65])) > MAX_LOGGING_CHANNELS:
        fatal.append(f"Return variables exceed maximum number allowed. Set avrSWAP(65) to a number no larger "
                     f"than {MAX_LOGGING_CHANNELS} in {lib}.")
    st.override_yaw_rate_with_torque = rec[102] == 4.0
    if rec[102] not in (0.0, 4.0):
        warnings.append(f"Invalid yaw control flag. Set avrSWAP(102) to 0 or 4 in {lib}.")
    if st.brake_flag == 16:
        st.hss_br_trq_demand = rec[107]
    st.bl_airfoil_com = np.array([rec[120 + k] for k in range(s.num_blades)], dtype=float)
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
