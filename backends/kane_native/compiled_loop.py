"""kane_native's whole loose-coupling loop in compiled code for the cases without a controller DLL and with a
steady or uniform wind field (or no aerodynamics): no Python per step at all.

The sequence is :func:`backends.kane_native.compiled.compiled_step_loop`'s (OpenFAST v5.0.0 ``FAST_Solver.f90``
``FAST_SolverStep``), step ``t_n -> t_n+1``:

1. ServoDyn's simple laws at ``t_n+1`` (:class:`backends.kane_native.servo_loop.SimpleServoLoop`): the inputs
   extrapolated, ``HSS_Spd = 2 y_n - y_n-1``, the yaw through ``Angles_ExtrapInterp1``; ``Torque_UpdateStates``
   (``TimGenOn``, ``TimGenOf``), the simple variable-speed law (``VS_*``; ``VSContrl = 0``: no torque), ``ElecPwr =
   CalculateElecPwr``, ``YawMom = -YawSpr (Yaw - YawNeut) - YawDamp YawRate``, the pitch at ``PitNeut``;
2. :func:`backends.kane_native.compiled_step.abm4_step`;
3. the level at ``t_n+1``: :func:`~backends.kane_native.compiled_motion.node_motion`, the uniform field's record
   at ``t_n+1`` (``UniformField_GetVel``'s linear interpolation in time) and
   :func:`~harness.physics.inflow.uniform_kernel.uniform_velocity`,
   :func:`~harness.physics.aero.rotor_kernel.rotor_loads`, :func:`~backends.kane_native.compiled_step.level_udot`;
4. at output steps the row: :func:`~backends.kane_native.compiled_outputs.structural_channels`, ServoDyn's
   channels and AeroDyn's raw quantities (:class:`backends.kane_native.compiled_rows.RowStore`).

The loop runs in chunks (:func:`run_chunk`) so that the caller can report progress between them; the state
lives in arrays that every chunk updates in place. A non-zero status stops the chunk at that step and the caller
re-runs the case on the per-step path, which raises the error that names what failed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from backends.kane_native import fast_layout as lay
from backends.kane_native.compiled_motion import node_motion_kin
from backends.kane_native.compiled_outputs import STRUCT_NAMES, structural_channels_kin
from backends.kane_native.compiled_step import angle_interp, check_step, equal_reals, stage_inputs, to_elastodyn
from backends.kane_native.fast_assembly import assemble, solve
from backends.kane_native.fast_kinematics import kinematics
from harness.physics.aero import kernel as bem_rows
from harness.physics.aero.rotor_kernel import OK as ROTOR_OK
from harness.physics.aero.rotor_kernel import rotor_loads
from harness.physics.controller import avrswap as sw
from harness.physics.inflow._grid3d import STATUS_OK, grid3d_velocity
from harness.physics.inflow.uniform_kernel import uniform_velocity
from harness.spec.dofs import I_DRTR, I_GEAZ, I_YAW, NB, NDOF

__all__ = ["run_chunk", "servo_parameters"]

R_GEN, R_YAW, R_PWR = NB, NB + 1, NB + 2
# servo parameter layout
(S_VSCONTRL, S_GEN_EFF, S_YAW_SPR, S_YAW_DAMP, S_YAW_NEUT, S_TIM_ON, S_TIM_OFF, S_HAS_VS, S_RATED, S_RATED_TQ,
 S_K, S_SYNC, S_SLOPE, S_TRANS, S_GBR, S_DT, S_DLL, S_AZ_B1, S_PIT0) = range(19)
#: status of a chunk: 0 fine; 1-3 :func:`abm4_step`'s; 4 a node the BEM or the mapping refused; 5 motoring; 6 a point
#: or time outside the TurbSim field
ST_AERO, ST_MOTORING, ST_WIND = 4, 5, 6
#: TurbSim constants of the wind tuple (``ts_par``): the field's kind (1 TurbSim, 0 uniform/steady) and
#: ``Grid3DFieldType``'s GridBase, InvDZ, InvDY, YHWid, InitXPosition, InvMWS, Rate, Periodic
(W_TURBSIM, W_GRID_BASE, W_INV_DZ, W_INV_DY, W_Y_HALF, W_INIT_X, W_INV_MWS, W_RATE, W_PERIODIC) = range(9)


def servo_parameters(servo, gbr: float, azim_b1_up: float = 0.0) -> np.ndarray:  # noqa: ANN001 - harness ServoDyn
    """ServoDyn's constants for :func:`run_chunk` (``S_*`` layout), from a :class:`ServoDyn`: with a DLL only
    ``S_DLL`` (1), ``S_GBR`` and ``S_AZ_B1`` (``AzimB1Up``, rad) are used (the DLL's inputs are measured, ServoDyn runs
    between the chunks)."""
    vs = servo.simple_vs
    law = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0) if vs is None else (vs.rated_speed, vs.rated_torque, vs.rgn2k,
                                                             vs.sync_speed, vs.slope, vs.transition_speed)
    return np.array([servo.vscontrl, servo.gen_eff, servo.yaw_spr, servo.yaw_damp, servo.yaw_neut, servo.tim_gen_on,
                     servo.tim_gen_of, vs is not None, *law, abs(float(gbr)), servo.dt, servo.uses_dll, azim_b1_up,
                     *servo.pit_neut], dtype=float)




@njit(cache=True)
def _servo_output(t, hss, yaw, yaw_rate, sp, state, row) -> int:
    """``SrvD_CalcOutput`` of the simple laws into ``row``; ``state`` = (generator on line, off for good)."""
    for k in range(NB):
        row[k] = sp[S_PIT0 + k]
    trq = 0.0
    pwr = 0.0
    if state[0] != 0.0 and state[1] == 0.0 and sp[S_VSCONTRL] != 0.0 and sp[S_HAS_VS] != 0.0:
        if hss < 0.0 and not equal_reals(hss, 0.0):
            return ST_MOTORING
        if hss >= sp[S_RATED]:
            trq = sp[S_RATED_TQ]
        elif hss < sp[S_TRANS]:
            trq = sp[S_K] * hss * hss
        else:
            trq = sp[S_SLOPE] * (hss - sp[S_SYNC])
        pwr = trq * hss * sp[S_GEN_EFF] if trq >= 0.0 else trq * hss / sp[S_GEN_EFF]
    row[R_GEN] = trq
    row[R_PWR] = pwr
    row[R_YAW] = -sp[S_YAW_SPR] * (yaw - sp[S_YAW_NEUT]) - sp[S_YAW_DAMP] * yaw_rate
    return 0


@njit(cache=True)
def _servo_step(n, sp, state, yh, row) -> int:
    """ServoDyn from ``t_n`` to ``t_n+1`` (``SrvD_UpdateStates``, then ``CalcOutput`` at ``t_n+1``) with the inputs
    extrapolated from the history ``yh`` (2, 3) (rows ``y_n-1``, ``y_n``: HSS_Spd, Yaw, YawRate)."""
    hss = 2.0 * yh[1, 0] - yh[0, 0]
    yaw_rate = 2.0 * yh[1, 2] - yh[0, 2]
    yaw = angle_interp(yh[0, 1], yh[1, 1], 2.0)   # extrapolated through t_n-1 (0) and t_n (1) to t_n+1
    dt = sp[S_DT]
    t_n = n * dt
    t_next = t_n + dt
    if state[1] == 0.0:
        if state[0] != 0.0:
            if t_next > sp[S_TIM_OFF] or equal_reals(t_next, sp[S_TIM_OFF]):
                state[1] = 1.0
        elif t_next > sp[S_TIM_ON] or equal_reals(t_next, sp[S_TIM_ON]):
            state[0] = 1.0
    return _servo_output(t_n + dt, hss, yaw, yaw_rate, sp, state, row)


#: ServoDyn's inputs from ElastoDyn's channels (kN, kN m; deg/s^2 for the IMU; m/s^2): (U_* entry, channel index,
#: factor to SI) as ``servo_io.servo_inputs_at`` maps them
_DLL_LOADS = np.array([(sw.U_ROT_PWR, STRUCT_NAMES.index("RotPwr"), 0),
                       (sw.U_LSS_TIP_MXA, STRUCT_NAMES.index("RotTorq"), 0),
                       *((sw.U_ROOT_MYC + k, STRUCT_NAMES.index(f"RootMyc{k + 1}"), 0) for k in range(NB)),
                       *((sw.U_ROOT_MXC + k, STRUCT_NAMES.index(f"RootMxc{k + 1}"), 0) for k in range(NB)),
                       *((getattr(sw, "U_" + nm.upper()), STRUCT_NAMES.index(ch), 0) for nm, ch in (
                           ("lss_tip_mya", "LSSTipMya"), ("lss_tip_mza", "LSSTipMza"), ("lss_tip_mys", "LSSTipMys"),
                           ("lss_tip_mzs", "LSSTipMzs"), ("yaw_br_myn", "YawBrMyn"), ("yaw_br_mzn", "YawBrMzn"),
                           ("lss_shft_fxa", "LSShftFxa"), ("lss_shft_fys", "LSShftFys"),
                           ("lss_shft_fzs", "LSShftFzs"))),
                       (sw.U_YAW_BR_TAXP, STRUCT_NAMES.index("YawBrTAxp"), 1),
                       (sw.U_YAW_BR_TAYP, STRUCT_NAMES.index("YawBrTAyp"), 1),
                       *((getattr(sw, "U_NCIMU_RA" + a.upper() + "S"), STRUCT_NAMES.index(f"NcIMURA{a}s"), 2)
                         for a in "xyz")], dtype=np.int64)
TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _dll_measure(x, servo, sp, chan, meas):
    """ServoDyn's inputs at the level (``servo_io.servo_inputs_at`` without the wind: ``U_*`` layout into ``meas``)
    from the state ``x``, ServoDyn's outputs ``servo`` and ElastoDyn's channels ``chan`` at the level."""
    meas[:] = 0.0
    for k in range(NB):
        meas[sw.U_BL_PITCH + k] = servo[k]
    meas[sw.U_HSS_SPD] = sp[S_GBR] * x[NDOF + I_GEAZ]
    meas[sw.U_ROT_SPEED] = x[NDOF + I_GEAZ] + x[NDOF + I_DRTR]
    meas[sw.U_YAW] = meas[sw.U_YAW_ANGLE] = x[I_YAW]
    meas[sw.U_YAW_RATE] = x[NDOF + I_YAW]
    meas[sw.U_LSS_TIP_PXA] = ((x[I_GEAZ] + x[I_DRTR]) + sp[S_AZ_B1] + 0.5 * math.pi) % TWO_PI
    d2r = math.pi / 180.0
    for r in range(_DLL_LOADS.shape[0]):
        kind = _DLL_LOADS[r, 2]
        value = chan[_DLL_LOADS[r, 1]]
        meas[_DLL_LOADS[r, 0]] = value * 1e3 if kind == 0 else (value if kind == 1 else value * d2r)


@njit(cache=True)
def _record_at(w_time, w_cols, t):
    """The uniform record at ``t`` (:meth:`harness.physics.inflow.uniform.UniformWindField.record_at`)."""
    if w_time.size == 1 or t < w_time[0]:
        return w_cols[0].copy()
    if t >= w_time[-1]:
        return w_cols[-1].copy()
    i = np.searchsorted(w_time, t, side="right")
    alpha = (t - w_time[i - 1]) / (w_time[i] - w_time[i - 1])
    out = np.empty(w_cols.shape[1])
    for c in range(out.size):
        out[c] = w_cols[i - 1, c] * (1.0 - alpha) + w_cols[i, c] * alpha
    return out


@njit(cache=True)
def _wind_at(t, wind, positions, out) -> int:
    """InflowWind's velocity (m/s) at ``positions`` (B, N, 3) (m, inertial) at ``t`` into ``out`` (B, N, 3): the
    uniform or steady field (:func:`uniform_velocity`) or the TurbSim field without a wind-box rotation
    (:func:`harness.physics.inflow._grid3d.grid3d_velocity`, as :meth:`TurbSimField.velocity` calls it, on the
    points as one (B N, 3) list). Returns 0, or ``ST_WIND`` for a point or time outside the TurbSim field."""
    w_time, w_cols, ref_h, ref_l, rotate, to_wind, ref_pos, ts_vel, ts_tower, ts_par = wind
    if ts_par[W_TURBSIM] == 0.0:
        uniform_velocity(_record_at(w_time, w_cols, t), ref_h, ref_l, rotate, to_wind, ref_pos, positions, out)
        return 0
    n_b, n_n = positions.shape[0], positions.shape[1]
    points = np.empty((n_b * n_n, 3))        # copied, not reshaped: numba compiles a reshape's shape-error
    vel = np.empty((n_b * n_n, 3))           # message formatting (some seconds) into every caller
    for k in range(n_b):
        for j in range(n_n):
            for c in range(3):
                points[k * n_n + j, c] = positions[k, j, c]
    status, _ = grid3d_velocity(ts_vel, ts_tower, t, points, ts_par[W_GRID_BASE], ts_par[W_INV_DZ],
                                ts_par[W_INV_DY], ts_par[W_Y_HALF], ts_par[W_INIT_X], ts_par[W_INV_MWS],
                                ts_par[W_RATE], ts_par[W_PERIODIC] != 0.0, vel)
    for k in range(n_b):
        for j in range(n_n):
            for c in range(3):
                out[k, j, c] = vel[k * n_n + j, c]
    return 0 if status == STATUS_OK else ST_WIND


@njit(cache=True)
def _point_wind(t, wind, point, out) -> int:
    """InflowWind at one point ``point`` (3,) (m, inertial) into ``out`` (3,); the status of :func:`_wind_at`."""
    pos = np.empty((1, 1, 3))
    vel = np.empty((1, 1, 3))
    for c in range(3):
        pos[0, 0, c] = point[c]
    status = _wind_at(t, wind, pos, vel)
    for c in range(3):
        out[c] = vel[0, 0, c]
    return status


@njit(cache=True)
def _level_aero(t, q, u, pitch, kin, motion, wind, rotor, ab, bf, bm) -> int:
    """AeroDyn at the level into ElastoDyn's blade loads ``bf``, ``bm``: node motion (``node_motion_kin``), wind,
    and the rotor's loads (:func:`~harness.physics.aero.rotor_kernel.rotor_loads`: BEM inputs, BEM, load
    mapping). Returns 0, the wind's status or ``ST_AERO`` (a node the BEM inputs or the BEM refused)."""
    pos, vel, frames, root, hub, xs, p_struct, inflow, warm_phi, warm_valid, bem_out, node_out, rotor_out, force, \
        moment, f_struct, m_struct = ab
    _, _, _, hub_rad, span_mesh, phi_m, psi_m, dphi_m, dpsi_m, axred_m, w_mat, arm_mat = motion
    omega = node_motion_kin(q, u, pitch, kin, hub_rad, span_mesh, phi_m, psi_m, dphi_m, dpsi_m, axred_m, w_mat,
                            arm_mat, pos, vel, frames, root, hub, xs, p_struct)
    ws = _wind_at(t, wind, pos, inflow)
    if ws != 0:
        return ws
    status = rotor_loads(pos, vel, frames, root, pitch, hub, xs, omega, inflow, p_struct, warm_phi, warm_valid,
                         *rotor, bem_out, node_out, rotor_out, force, moment, f_struct, m_struct)
    if status != ROTOR_OK:
        return ST_AERO
    to_elastodyn(f_struct, m_struct, bf, bm)
    return 0


@njit(cache=True)
def _row(i, t, servo, has_aero, wind, ab, out_index, chan, data, raw, times) -> int:
    """Output row ``i`` at ``t`` (:meth:`backends.kane_native.compiled_rows.RowStore.add`): ElastoDyn's channels
    ``chan`` of the level, ServoDyn's outputs and AeroDyn's raw quantities. Returns the status of the reference
    point's wind (:func:`_point_wind`)."""
    n_struct = data.shape[1] - 2 - NB
    for c in range(n_struct):
        data[i, c] = chan[c]
    data[i, n_struct] = 1e-3 * servo[R_GEN]
    data[i, n_struct + 1] = 1e-3 * servo[R_PWR]
    for k in range(NB):
        data[i, n_struct + 2 + k] = math.degrees(servo[k])
    times[i] = t
    if not has_aero:
        return 0
    rotor_out, xs, bem_out, node_out = ab[12], ab[5], ab[10], ab[11]
    for c in range(5):
        raw[i, c] = rotor_out[c]
    for c in range(6):
        raw[i, 5 + c] = rotor_out[5 + NB + c]
    norm = math.sqrt(xs[0] * xs[0] + xs[1] * xs[1] + xs[2] * xs[2])
    for c in range(3):
        raw[i, 11 + c] = xs[c] / norm
    vel = np.empty(3)
    status = _point_wind(t, wind, wind[6], vel)
    for c in range(3):
        raw[i, 14 + c] = vel[c]
    n_out = out_index.size
    srcs = (bem_out[bem_rows.OUT_PHI], node_out[3], bem_out[bem_rows.OUT_A], bem_out[bem_rows.OUT_AP],
            bem_out[bem_rows.OUT_CX], bem_out[bem_rows.OUT_CY], bem_out[bem_rows.OUT_W], bem_out[bem_rows.OUT_CL],
            bem_out[bem_rows.OUT_CD], bem_out[bem_rows.OUT_CM], node_out[0], node_out[1])
    for r in range(12):
        for m in range(n_out):
            raw[i, 17 + r * n_out + m] = srcs[r][out_index[m]]
    return status


@njit(cache=True, inline="always")
def _abm4(n, t, h, x_s, f_s, hist, kst, rows, bf, bm, bf_prev, bm_prev, ext, struct):
    """ElastoDyn's ABM4 step from ``t_n`` (RK4 for ``n <= 2``): :func:`compiled_step.abm4_step`'s arithmetic on
    the state ``x_s`` and its derivative ``f_s``; ``(x_n+1, status)`` (status 1 a singular mass matrix)."""
    sc, bl, tw, kc, active = struct
    for r in range(3, 0, -1):
        hist[r] = hist[r - 1]
    hist[0] = f_s
    n_stages = 3 if n <= 2 else 1
    x = np.empty(2 * NDOF)
    for stg in range(n_stages):     # explicit loops over the state: numba compiles them faster than the
        xx = np.empty(2 * NDOF)      # whole-array expressions, to the same numbers
        if n <= 2:
            frac = 0.5 if stg < 2 else 1.0
            slope = f_s if stg == 0 else kst[stg - 1]
            for i in range(2 * NDOF):
                xx[i] = x_s[i] + frac * h * slope[i]
            tt = t + frac * h
        else:
            for i in range(2 * NDOF):
                xx[i] = x_s[i] + (h / 24.0) * (55.0 * hist[0, i] - 59.0 * hist[1, i] + 37.0 * hist[2, i]
                                               - 9.0 * hist[3, i])
            tt = t + h
        pitch_s, bf_s, bm_s, ext_s = stage_inputs(tt, t, h, rows, bf, bm, bf_prev, bm_prev, ext)
        qq, uu = xx[:NDOF].copy(), xx[NDOF:].copy()
        kin_s = kinematics(qq, uu, pitch_s, sc, bl, tw)
        mass, fv = assemble(qq, uu, kin_s, sc, bl, tw, kc, bf_s, bm_s, ext_s)
        udot, status = solve(mass, fv, active)
        if status != 0:
            return x, 1
        kst[stg, :NDOF] = xx[NDOF:]
        kst[stg, NDOF:] = udot
    if n <= 2:
        for i in range(2 * NDOF):
            x[i] = x_s[i] + (h / 6.0) * (f_s[i] + 2.0 * kst[0, i] + 2.0 * kst[1, i] + kst[2, i])
    else:
        for i in range(2 * NDOF):
            x[i] = x_s[i] + (h / 24.0) * (9.0 * kst[0, i] + 19.0 * hist[0, i] - 5.0 * hist[1, i] + hist[2, i])
    return x, 0


@njit(cache=True)
def run_chunk(n0, n1, n_steps, every, dt, st, has_aero, sp, motion, wind, rotor, ab, struct, outc, out_index,
              data, raw, times, init):
    """Steps ``n0 .. n1 - 1`` of the loop (module docstring; the last chunk ends with ``n1 = n_steps + 1``).

    Compiled kernel: the whole per-step sequence in one call. numba re-optimises and re-emits every compiled
    function with all it calls, and specialises a helper once per distinct argument layout, so the heavy
    kernels sit at most one compiled level below here, each under one caller: the structural kinematics,
    assembly and solve here and in the inlined :func:`_abm4`, the output channels here, AeroDyn's kernels
    under :func:`_level_aero`. (The loop had the level at t = 0 and the level after a step as two copies, and
    the channels under two helpers: 104 s of cold compilation against 87 s now, the same numbers bit for
    bit.) ``st`` = (x, f, hist, servo_n,
    servo_next, bf, bm, bf_prev, bm_prev, ext, servo_state, y_hist, row_count, chan, meas, hub_wind) is the
    loop's state, updated in place. An iteration is a level at ``t_m`` (with ``init`` first the level at t = 0,
    then after each step ``t_n -> t_n+1`` the level at ``t_n+1``): AeroDyn's loads, ElastoDyn's derivative, with
    a DLL (``sp[S_DLL]``) ServoDyn's measured inputs into ``chan``, ``meas`` and ``hub_wind``, and at output
    steps (``m % every == 0``) the output row. With a DLL ``servo_next`` is the caller's (ServoDyn runs between
    the chunks, one step per chunk, ``n1 <= n_steps``). Returns ``(status, n)``: 0 and ``n1``, or the failing
    status and step (the state ``x`` then holds the failed step's result when there is one)."""
    x_s, f_s, hist, servo, servo_next, bf, bm, bf_prev, bm_prev, ext, sstate, yh, count, chan, meas, hub_w = st
    dll = sp[S_DLL] != 0.0
    sc, bl, tw, kc, active = struct
    rows = np.empty((2, NB + 3))
    kst = np.empty((3, 2 * NDOF))
    n = n0
    first = init                                # the level at t = 0 comes before any step
    while first or n < n1:
        if first:
            m, t_level = 0, 0.0
        else:
            if n == n_steps:
                return 0, n + 1
            t = n * dt
            if not dll:
                status = _servo_step(n, sp, sstate, yh, servo_next)
                if status != 0:
                    return status, n + 1
            rows[0] = servo
            rows[1] = servo_next
            x, status = _abm4(n, t, dt, x_s, f_s, hist, kst, rows, bf, bm, bf_prev, bm_prev, ext, struct)
            if status != 0:
                return 1, n + 1
            status = check_step(x)
            x_s[...] = x
            if status != 0:
                return status, n + 1
            bf_prev[...] = bf
            bm_prev[...] = bm
            servo[...] = servo_next
            m, t_level = n + 1, t + dt
        # the level at t_m
        q, u = x_s[:NDOF].copy(), x_s[NDOF:].copy()
        pitch = servo[:NB].copy()
        kin = kinematics(q, u, pitch, sc, bl, tw)
        if has_aero:
            status = _level_aero(t_level, q, u, pitch, kin, motion, wind, rotor, ab, bf, bm)
            if status != 0:
                return status, m
        ext[lay.E_GEN], ext[lay.E_YAW], ext[lay.E_HAS_YAW] = servo[R_GEN], servo[R_YAW], 1.0
        mass, fv = assemble(q, u, kin, sc, bl, tw, kc, bf, bm, ext)
        udot, status = solve(mass, fv, active)
        if status != 0:
            return 1, m
        f_s[:NDOF] = x_s[NDOF:]
        f_s[NDOF:] = udot
        if first:
            bf_prev[...] = bf
            bm_prev[...] = bm
        row = m % every == 0
        ws = 0
        if dll or row:                          # ElastoDyn's channels at the level
            structural_channels_kin(q, u, udot.copy(), pitch, kin, bf, bm, has_aero, outc[0], outc[1], outc[2],
                                    chan)
        if dll:                                 # ServoDyn's measured inputs and the hub wind
            _dll_measure(x_s, servo, sp, chan, meas)
            hub_w[:] = 0.0
            if has_aero:
                ws = _point_wind(t_level, wind, ab[4], hub_w)
        if row:
            ws = max(ws, _row(count[0], m * dt, servo, has_aero, wind, ab, out_index, chan, data, raw, times))
            count[0] += 1
        if ws != 0:
            return ws, m
        if not first:
            yh[0] = yh[1]
            yh[1, 0] = sp[S_GBR] * x_s[NDOF + I_GEAZ]
            yh[1, 1] = x_s[I_YAW]
            yh[1, 2] = x_s[NDOF + I_YAW]
            n += 1
        first = False
    return 0, n1
