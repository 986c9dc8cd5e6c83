"""ServoDyn's Bladed-DLL interface: which ``avrSWAP`` records it fills, when it calls, what it does with the answer.

One :class:`BladedInterface` is one ServoDyn instance with ``VSContrl = 5`` and/or ``PCMode = 5`` (and
optionally ``YCMode = 5``, ``HSSBrMode = 5``). Its three entry points are the ServoDyn routines the glue
code calls (``ServoDyn.f90``, OpenFAST v5.0.0):

* :meth:`BladedInterface.calc_output` (``SrvD_CalcOutput``): on the very first call only (t = 0,
  ``m%dll_data%initialized`` false) it calls the DLL with ``avrSWAP(1) = 0``; then it turns the DLL's
  last demands into ServoDyn outputs: generator torque and electrical power (``Torque_CalcOutput`` /
  ``CalculateTorque``), blade pitch command (``Pitch_CalcOutput``), yaw rate/position command,
  HSS brake torque.
* :meth:`BladedInterface.update_states` (``SrvD_UpdateStates`` from ``t`` to ``t + DT``): calls the DLL at
  ``t + DT`` with the inputs at ``t + DT`` (``DLL_controller_call``; only when ``t + DT - DLL_DT`` equals
  the last call time, otherwise the previous demands are held), integrates the DLL yaw rate, and
  stores the torque and electrical power that the *next* call reports in records 23 and 15
  (``GenTrq_prev``, ``ElecPwr_prev``, computed from this call's demand and these inputs).
* :meth:`BladedInterface.close` (``BladedInterface_End``): the final call with ``avrSWAP(1) = -1`` (only
  the status record is changed; everything else is left from the last call), then the library is freed.

Units inside: SI, angles in rad (the ServoDyn file gives degrees and rpm; convert before building
:class:`BladedSettings`).
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harness.physics.controller.avrswap import U_HSS_SPD, U_YAW, U_YAW_RATE, ServoInputs, SwapFill, retrieve_avrswap
from harness.physics.controller.bladed import EXAVRSWAP_SIZE, BladedDLL
from harness.physics.controller.errors import ControllerError
from harness.physics.controller.pitch import BladePitchFilter, dll_pitch_demand, equal_real_nos, pitch_command

__all__ = ["BladedSettings", "ServoOutputs", "BladedInterface", "DllState"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BladedSettings:
    """The ServoDyn input-file values the Bladed interface uses (SI units, rad, rad/s).

    ``library``, ``in_file``, ``proc_name``, ``dll_dt`` (None = "default" = ``dt``), ``dll_ramp``,
    ``bp_cutoff`` (Hz), ``nac_yaw_north``, ``ptch_cntrl`` (0 collective, 1 individual) and the records 5-9,
    13, 16-19, 22 and the torque table are the BLADED INTERFACE section. ``root_name`` is ``avcOUTNAME``:
    ServoDyn passes ``<OutFileRoot>.SrvD``; ROSCO strips the last extension and writes
    ``<OutFileRoot>.RO.dbg`` there, so point it into the results folder. ``bl_pitch_init`` is ElastoDyn's
    initial ``BlPitch`` (``InitInp%BlPitchInit``), ``pit_neut`` ServoDyn's ``PitNeut``. ``gen_eff`` is
    ``GenEff``/100. ``air_dens``/``avg_wind_speed`` go to records 95/96. ``yaw_spr``/``yaw_damp`` (N m/rad,
    N m s/rad) and ``yaw_neut``: ServoDyn's yaw spring; without them :class:`ServoOutputs` has no yaw
    moment. ``vscontrl``, ``pcmode``, ``ycmode``, ``hssbrmode`` select which outputs come from the DLL (5)
    and which do not (0; ``VSContrl``/``YCMode`` values other than 0 and 5 are the caller's business,
    :class:`ServoOutputs` then leaves them None).
    """

    library: Path
    in_file: Path
    root_name: str
    dt: float
    num_blades: int = 3
    bl_pitch_init: tuple[float, ...] = (0.0, 0.0, 0.0)
    pit_neut: tuple[float, ...] = (0.0, 0.0, 0.0)
    proc_name: str = "DISCON"
    dll_dt: float | None = None
    dll_ramp: bool = False
    bp_cutoff: float = 9999.9
    nac_yaw_north: float = 0.0
    ptch_cntrl: int = 0
    ptch_setpnt: float = 0.0
    ptch_min: float = 0.0
    ptch_max: float = 0.0
    ptchrate_min: float = 0.0
    ptchrate_max: float = 0.0
    gain_om: float = 0.0
    genspd_minom: float = 0.0
    genspd_maxom: float = 0.0
    genspd_dem: float = 0.0
    gentrq_dem: float = 0.0
    genpwr_dem: float = 0.0
    torque_table: tuple[tuple[float, float], ...] = ()
    gen_eff: float = 1.0
    tim_gen_on: float = 0.0
    tim_gen_of: float = 9999.9
    tpcon: float = 0.0
    vscontrl: int = 5
    pcmode: int = 5
    ycmode: int = 0
    hssbrmode: int = 0
    hss_br_dt: float = 0.6
    hss_br_tq_f: float = 0.0
    yaw_neut: float = 0.0
    yaw_spr: float | None = None
    yaw_damp: float | None = None
    air_dens: float = 1.225
    avg_wind_speed: float = 0.0
    private_copy: bool = True

    @property
    def comm_interval(self) -> float:
        """``DLL_DT`` (s): the communication interval, ``dt`` when "default"."""
        return self.dt if self.dll_dt is None else self.dll_dt


@dataclass
class DllState:
    """ServoDyn's ``BladedDLLType`` values that persist between calls (``m%dll_data``)."""

    sim_status: int = 0
    gen_state: int = 1
    gen_trq: float = 0.0
    bl_pitch_com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    prev_bl_pitch: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw_rate_com: float = 0.0
    yaw_torque_demand: float = 0.0
    override_yaw_rate_with_torque: bool = False
    brake_flag: int = 0
    hss_br_deployed: bool = False
    time_hss_br_deployed: float = 0.0
    hss_br_trq_demand: float = 0.0
    bl_airfoil_com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gen_trq_prev: float = 0.0
    elec_pwr_prev: float = 0.0
    current_time: float = 0.0
    initialized: bool = False


@dataclass(frozen=True)
class ServoOutputs:
    """ServoDyn outputs at one time (the ElastoDyn inputs it drives, plus the written channels).

    ``gen_trq`` (N m, HSS) and ``elec_pwr`` (W) are None unless ``VSContrl = 5``; ``yaw_mom`` (N m) is
    ``-YawSpr (Yaw - YawPosCom) - YawDamp (YawRate - YawRateCom)`` (or the DLL's yaw torque), None unless
    ``YCMode`` is 0 or 5 and the yaw spring is given; ``hss_br_trq_c`` (N m, >= 0) is None unless
    ``HSSBrMode = 5``.
    """

    time: float
    bl_pitch_com: np.ndarray
    bl_prate_com: np.ndarray
    gen_trq: float | None
    elec_pwr: float | None
    yaw_mom: float | None
    yaw_pos_com: float | None
    yaw_rate_com: float | None
    hss_br_trq_c: float | None
    bl_airfoil_com: np.ndarray


def calculate_elec_pwr(gen_trq: float, hss_spd: float, gen_eff: float) -> float:
    """``CalculateElecPwr``: ``T w eff`` when generating (T >= 0), ``T w / eff`` when motoring."""
    return gen_trq * hss_spd * gen_eff if gen_trq >= 0.0 else gen_trq * hss_spd / gen_eff


class BladedInterface:
    """ServoDyn with a Bladed-style DLL (see the module docstring for the call sequence)."""

    def __init__(self, settings: BladedSettings) -> None:
        s = settings
        _validate(s)
        self.settings = s
        self.dll_dt = s.comm_interval
        self.dll = BladedDLL(s.library, s.proc_name, swap_size=EXAVRSWAP_SIZE, private_copy=s.private_copy)
        self._fill = SwapFill(s, self.dll.swap.size, self.dll_dt)
        self._in_file = os.fspath(s.in_file)
        nb = s.num_blades
        init = np.array(s.bl_pitch_init, dtype=float)
        self.state = DllState(bl_pitch_com=init.copy(), prev_bl_pitch=init.copy(), bl_airfoil_com=np.zeros(nb))
        self.last_time_called = -self.dll_dt
        self.first_warn = True
        self.calls = 0
        self.filter = BladePitchFilter(s.dt, s.bp_cutoff, nb)
        self.yaw_pos_com_int = s.yaw_neut
        self.gen_online = s.tim_gen_on <= 0.0
        self.off_for_good = False

    @property
    def dt(self) -> float:
        """The glue-code time step ``DT`` (s)."""
        return self.settings.dt

    # -- DLL_controller_call ---------------------------------------------------------------------------------------
    def call_dll(self, t: float, u: ServoInputs) -> bool:
        """Call the DLL at ``t`` if a communication instant is due (``DLL_controller_call``); True if called."""
        return self.call_dll_vector(t, u.as_vector())

    def call_dll_vector(self, t: float, u: np.ndarray) -> bool:
        """:meth:`call_dll` with the inputs as a vector (:meth:`ServoInputs.as_vector`)."""
        if not equal_real_nos(t - self.dll_dt, self.last_time_called):
            if self.first_warn:
                log.warning("%s: t = %.4f s is not a DLL_DT step after the last call (%.4f s); using the last "
                            "values from the DLL until the next DLL_DT", self.dll.library.name, t,
                            self.last_time_called)
                self.first_warn = False
            return False
        st = self.state
        st.prev_bl_pitch = st.bl_pitch_com.copy()
        self.last_time_called = t
        self._fill.fill(self.dll, st, t, u)
        self.dll.call(self._in_file, self.settings.root_name)
        self.calls += 1
        for warning in retrieve_avrswap(self.dll, self.settings, st):
            log.warning("%s", warning)
            self.dll.messages.append(warning)
        st.sim_status = 1
        st.initialized = True
        return True

    # -- SrvD_CalcOutput -------------------------------------------------------------------------------------------
    def calc_output(self, t: float, u: ServoInputs) -> ServoOutputs:
        """ServoDyn's outputs at ``t`` from the inputs ``u`` at ``t`` (the first call also initialises the DLL)."""
        return self.calc_output_vector(t, u.as_vector())

    def calc_output_vector(self, t: float, u: np.ndarray) -> ServoOutputs:
        """:meth:`calc_output` with the inputs as a vector (:meth:`ServoInputs.as_vector`)."""
        s, st = self.settings, self.state
        if not st.initialized:
            self.call_dll_vector(t, u)
        gen_trq = elec_pwr = None
        if s.vscontrl == 5:
            gen_trq, elec_pwr = self._torque(u)
        dll_cmd = None
        if s.pcmode == 5:
            demand = dll_pitch_demand(t, self.last_time_called, self.dll_dt, st.prev_bl_pitch, st.bl_pitch_com,
                                      s.dll_ramp)
            dll_cmd = self.filter(t, *demand)
        pitch, rate = pitch_command(t, s.pcmode, s.tpcon, s.pit_neut, dll_cmd)
        yaw_mom, yaw_pos, yaw_rate = self._yaw(t, u)
        brake = abs(st.hss_br_trq_demand) if s.hssbrmode == 5 else None
        return ServoOutputs(t, pitch, rate, gen_trq, elec_pwr, yaw_mom, yaw_pos, yaw_rate, brake,
                            st.bl_airfoil_com.copy())

    def _torque(self, u: np.ndarray) -> tuple[float, float]:
        if not self.gen_online or self.off_for_good or self.state.gen_state == 0:
            return 0.0, 0.0
        trq = self.state.gen_trq
        return trq, calculate_elec_pwr(trq, float(u[U_HSS_SPD]), self.settings.gen_eff)

    def _yaw(self, t: float, u: np.ndarray) -> tuple[float | None, float | None, float | None]:
        s, st = self.settings, self.state
        if s.ycmode == 5 and st.override_yaw_rate_with_torque:
            return st.yaw_torque_demand, None, None
        if s.ycmode == 5:
            pos, rate = self.yaw_pos_com_int + st.yaw_rate_com * s.dt, st.yaw_rate_com
        elif s.ycmode == 0:
            pos, rate = s.yaw_neut, 0.0
        else:
            return None, None, None
        if s.yaw_spr is None or s.yaw_damp is None:
            return None, pos, rate
        return -s.yaw_spr * (float(u[U_YAW]) - pos) - s.yaw_damp * (float(u[U_YAW_RATE]) - rate), pos, rate

    # -- SrvD_UpdateStates -----------------------------------------------------------------------------------------
    def update_states(self, t: float, u_next: ServoInputs) -> bool:
        """Advance ServoDyn from ``t`` to ``t + DT`` with the inputs at ``t + DT``; True if the DLL was called."""
        return self.update_states_vector(t, u_next.as_vector())

    def update_states_vector(self, t: float, u_next: np.ndarray) -> bool:
        """:meth:`update_states` with the inputs as a vector (:meth:`ServoInputs.as_vector`)."""
        s = self.settings
        t_next = t + s.dt
        called = self.call_dll_vector(t_next, u_next)
        self._update_generator(t_next)
        if s.ycmode == 5 and not self.state.override_yaw_rate_with_torque:
            self.yaw_pos_com_int += self.state.yaw_rate_com * s.dt
        st = self.state
        if self.gen_online and not self.off_for_good:
            st.gen_trq_prev, st.elec_pwr_prev = self._torque(u_next) if s.vscontrl == 5 else (0.0, 0.0)
        else:
            st.gen_trq_prev = st.elec_pwr_prev = 0.0
        return called

    def _update_generator(self, t_next: float) -> None:
        """``Torque_UpdateStates`` for timed start-up and shut-down (``GenTiStr = GenTiStp = True``)."""
        s = self.settings
        if self.off_for_good:
            return
        if self.gen_online:
            if t_next > s.tim_gen_of or equal_real_nos(t_next, s.tim_gen_of):
                self.off_for_good = True
        elif t_next > s.tim_gen_on or equal_real_nos(t_next, s.tim_gen_on):
            self.gen_online = True

    # -- BladedInterface_End ---------------------------------------------------------------------------------------
    def close(self, raise_errors: bool = True) -> None:
        """The final DLL call (``avrSWAP(1) = -1``, nothing else refilled) if it was ever called, then free it.

        With ``raise_errors=False`` (leaving a ``with`` block on an exception) an abort of the final call is
        logged instead of raised, so it does not hide the original error.
        """
        if self.dll.closed:
            return
        try:
            if self.state.sim_status != 0:
                self.dll[1] = -1.0
                self.state.sim_status = -1
                self.dll.call(self.settings.in_file, self.settings.root_name)
                self.state.sim_status = 0
        except ControllerError as err:
            if raise_errors:
                raise
            log.warning("final controller call failed: %s", err)
        finally:
            self.dll.close()

    def __enter__(self) -> BladedInterface:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        self.close(raise_errors=exc_type is None)


def _validate(s: BladedSettings) -> None:
    """``BladedInterface_Init`` checks, plus what this port supports."""
    problems = []
    n = s.comm_interval / s.dt
    if not s.dt > 0.0:
        problems.append(f"DT must be positive, found {s.dt}")
    elif not s.comm_interval > np.finfo(float).eps:
        problems.append("DLL_DT must be larger than zero")
    elif not equal_real_nos(round(n) * s.dt, s.comm_interval):
        problems.append(f"DLL_DT must be an integer multiple of DT (DLL_DT = {s.comm_interval}, DT = {s.dt})")
    if not s.bp_cutoff > np.finfo(float).eps:
        problems.append("BPCutoff must be greater than 0")
    if s.ptch_cntrl not in (0, 1):
        problems.append(f"Ptch_Cntrl must be 0 (collective) or 1 (individual), found {s.ptch_cntrl}")
    if s.pcmode not in (0, 5) or s.hssbrmode not in (0, 5) or s.ycmode not in (0, 5):
        problems.append(f"this interface handles PCMode, YCMode, HSSBrMode in (0, 5); found {s.pcmode}, "
                        f"{s.ycmode}, {s.hssbrmode}")
    if 5 not in (s.vscontrl, s.pcmode, s.ycmode, s.hssbrmode):
        problems.append("none of VSContrl, PCMode, YCMode, HSSBrMode is 5: ServoDyn would not use the DLL")
    if not 1 <= s.num_blades <= 3 or len(s.bl_pitch_init) != s.num_blades or len(s.pit_neut) != s.num_blades:
        problems.append(f"num_blades must be 1..3 with as many BlPitchInit/PitNeut values, found {s.num_blades}, "
                        f"{len(s.bl_pitch_init)}, {len(s.pit_neut)}")
    if any(not -math.pi < p <= math.pi for p in s.bl_pitch_init):
        problems.append("BlPitchInit must be in the range (-pi, pi] rad")
    if s.genspd_minom < 0 or len(s.torque_table) > 1000:
        problems.append("GenSpd_MinOM must be >= 0 and the torque table (DLL_NumTrq) at most 1000 points")
    if not os.fspath(s.root_name):
        problems.append("root_name (avcOUTNAME) must not be empty")
    if problems:
        raise ControllerError(f"{s.library}: Bladed interface settings: " + "; ".join(problems))

