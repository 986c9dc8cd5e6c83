"""kane_native's loose-coupling step loop on compiled kernels (``kernel = "compiled"``, the default; issue 16).

The same sequence as :func:`backends.kane_native.simulate._step_loop` (OpenFAST v5.0.0 ``FAST_Solver.f90``
``FAST_SolverStep``; see :mod:`backends.kane_native.simulate`), with every per-step array operation in numba.

The fused loop (:func:`_fused_loop`; every wind field except a rotated TurbSim box) runs whole steps in
:func:`backends.kane_native.compiled_loop.run_chunk`: without a DLL one simulated second per call (ServoDyn's
simple laws compiled too); with a Bladed DLL one step per call and, between the calls, exactly one ServoDyn step
(:meth:`backends.kane_native.servo_loop.DllServoLoop.step_vector`): the inputs the kernel measured at the last level
(``U_*`` vector: speeds, azimuth, pitch, ElastoDyn's load and acceleration channels the DLL reads; the hub wind
mapped by :func:`_measured`) extrapolated to ``t_n+1`` on arrays, written into the preallocated ``avrSWAP`` from a
record template (:class:`harness.physics.controller.avrswap.SwapFill`), one ``DISCON`` call per ``DLL_DT``, the
demands read back into ServoDyn's outputs row. No ServoInputs, dict or dataclass is built per step except
ServoDyn's outputs.

The per-step loop (``fused = False``, and for a rotated TurbSim box) does the same with Python between the
kernels:

1. ServoDyn at ``t_n+1`` (:mod:`backends.kane_native.servo_loop`: the simple laws on floats, or the Bladed DLL
   through :class:`harness.physics.controller.coupling.LooseServoCoupling` and ctypes);
2. :func:`backends.kane_native.compiled_step.abm4_step`: ElastoDyn's ABM4 (RK4 for n <= 2) with ServoDyn's
   commands interpolated and AeroDyn's loads extrapolated over the step, the azimuth wrap and the checks;
3. the time level at ``t_n+1``: :func:`backends.kane_native.compiled_motion.node_motion` (kinematics and
   AeroDyn's node motion), InflowWind at the nodes (steady and uniform fields compiled,
   :func:`harness.physics.inflow.uniform_kernel.uniform_velocity`; TurbSim through :meth:`WindField.velocity`),
   :func:`harness.physics.aero.rotor_kernel.rotor_loads` (BEM of all nodes and the Line2-to-Point load
   mapping) and :func:`backends.kane_native.compiled_step.level_udot` (ElastoDyn's ``du/dt`` with the loads);
   ServoDyn's input history from the state (and, with a DLL, ElastoDyn's output channels).

The fused and the per-step loop give the same numbers bit for bit (the same kernels in the same order). Output
rows are gathered into preallocated arrays (:class:`backends.kane_native.compiled_rows.RowStore`) and turned into
channels after the loop. The numbers equal the numpy path's to rounding (the kernels sum some terms in another
order; tests/backends/kane_native/test_compiled_step.py holds whole runs equal to 1e-10). A failing kernel (a
singular mass matrix, a non-finite node, a BEM that leaves its polar, a point outside the TurbSim field) hands the
level to the Python path, which raises the error that names what failed.
"""
from __future__ import annotations

import math
import sys
from collections.abc import Callable

import numpy as np

from backends.kane_native import fast_layout as lay
from backends.kane_native.checks import check_state
from backends.kane_native.cold_compile import ensure_compiled
from backends.kane_native.compiled_loop import ST_AERO, ST_WIND, W_TURBSIM, run_chunk, servo_parameters
from backends.kane_native.compiled_motion import node_motion
from backends.kane_native.compiled_outputs import STRUCT_NAMES
from backends.kane_native.compiled_rows import RowStore
from backends.kane_native.compiled_step import abm4_step, level_udot
from backends.kane_native.servo_io import servo_inputs_at
from backends.kane_native.servo_loop import R_GEN, R_YAW, DllServoLoop, SimpleServoLoop
from harness.errors import SimulationError
from harness.physics.aero import kernel as bem_rows
from harness.physics.aero.rotor_kernel import OK, RotorKernelData, rotor_loads
from harness.physics.controller.avrswap import N_U, U_HOR_WIND_V, U_WIND_DIR, U_YAW_ANGLE, U_YAW_ERR, ServoInputs
from harness.physics.inflow.base import WindField
from harness.physics.inflow.turbsim import TurbSimField
from harness.physics.inflow.uniform_kernel import uniform_constants, uniform_velocity
from harness.spec.cases import Case
from harness.spec.dofs import NB, NDOF

__all__ = ["CompiledLevels", "compiled_step_loop"]


def turbsim_constants(field: WindField) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(velocity, tower, ts_par)`` of a TurbSim ``field`` without a wind-box rotation for
    :func:`backends.kane_native.compiled_loop.run_chunk` (``ts_par`` in its ``W_*`` layout: the double-precision
    ``Grid3DFieldType`` parameters :meth:`TurbSimField.velocity` passes to ``grid3d_velocity``), else None."""
    if not isinstance(field, TurbSimField) or field._rotate:
        return None
    par = np.zeros(9)
    par[W_TURBSIM:] = (1.0, field.grid_base, field.inv_dz, field.inv_dy, field.y_half_width, field.init_x,
                       field.inv_mean_speed, field.rate, float(field.periodic))
    return field.grid.velocity, field.grid.tower, par


class CompiledLevels:
    """The packed constants and preallocated arrays of one run; :meth:`level` evaluates a time level.

    ``mods`` is the run's :class:`backends.kane_native.simulate.CoupledModules` (its model, FastKane, AeroDyn and
    ServoDyn); the arrays of the current level (``bf``, ``bm`` ElastoDyn's blade loads per unit length, ``f`` the
    derivative ``(u, du/dt)``) and of the AeroDyn evaluation are overwritten by every call.
    """

    def __init__(self, mods) -> None:  # noqa: ANN001 - CoupledModules (import cycle with simulate)
        self.mods = mods
        fast, model, aero = mods.fast, mods.model, mods.aero
        self.struct = (fast._sc, fast._bl, fast._tw, fast._kc, fast.active)
        m, b = model.n_bn, NB
        self.bf, self.bm = np.zeros((b, m, 3)), np.zeros((b, m, 3))
        self.ext = np.zeros(lay.N_EXT)
        self.has_aero = aero is not None
        self.f_struct, self.m_struct = np.zeros((b, m, 3)), np.zeros((b, m, 3))
        if aero is None:
            return
        self.ext[lay.E_HAS_BF] = self.ext[lay.E_HAS_BM] = 1.0
        n = aero.span_ad.size
        c = np.ascontiguousarray
        self.motion = (fast._sc, fast._bl, fast._tw, float(model.hub_rad), c(aero.span_mesh), c(aero.phi_m),
                       c(aero.psi_m), c(aero.dphi_m), c(aero.dpsi_m), c(aero.axred_m), c(aero.motion.matrix),
                       c(aero.motion.arm_matrices))
        self.pos, self.vel = np.empty((b, n, 3)), np.empty((b, n, 3))
        self.frames, self.root = np.empty((b, n, 3, 3)), np.empty((b, 3, 3))
        self.hub, self.xs, self.p_struct = np.empty(3), np.empty(3), np.empty((b, m, 3))
        self.rotor_data = RotorKernelData.pack(aero.aero, aero.load_map).args()
        self.warm_phi, self.warm_valid = np.zeros(b * n), np.zeros(b * n)
        self.bem_out, self.node_out = np.empty((bem_rows.N_OUT_ROWS, b * n)), np.empty((4, b * n))
        self.rotor_out = np.empty(11 + b)
        self.force, self.moment = np.empty((b, n, 3)), np.empty((b, n, 3))
        self.inflow = np.empty((b, n, 3))
        self.omega = 0.0
        self.wind = aero.wind
        self.uniform = uniform_constants(aero.wind)
        self.turbsim = turbsim_constants(aero.wind)

    def _aero(self, t: float, x: np.ndarray, pitch: np.ndarray) -> None:
        """Node motion, wind and AeroDyn's loads at ``(t, x)`` into the level's arrays."""
        q, u = x[:NDOF], x[NDOF:]
        self.omega = node_motion(q, u, pitch, *self.motion, self.pos, self.vel, self.frames, self.root, self.hub,
                                 self.xs, self.p_struct)
        if self.uniform is None:
            self.inflow = self.wind.velocity(t, self.pos)
        else:
            uniform_velocity(self.wind.record_at(t), *self.uniform, self.pos, self.inflow)
        status = rotor_loads(self.pos, self.vel, self.frames, self.root, pitch, self.hub, self.xs, self.omega,
                             self.inflow, self.p_struct, self.warm_phi, self.warm_valid, *self.rotor_data,
                             self.bem_out, self.node_out, self.rotor_out, self.force, self.moment, self.f_struct,
                             self.m_struct)
        if status != OK:       # the numpy path names the node and the reason
            self.mods.model.pitch = pitch
            self.mods.aero.evaluate(t, q, u, self.mods.fast.kinematics(q, u))
            raise SimulationError(f"kane_native: AeroDyn's compiled evaluation failed at t = {t:.4f} s "
                                  f"(status {status}) where the numpy path did not")

    def level(self, t: float, x: np.ndarray, servo: np.ndarray) -> np.ndarray:
        """ElastoDyn's derivative ``(u, du/dt)`` at ``t`` with ServoDyn's outputs ``servo`` (a row of
        :mod:`.servo_loop`) and AeroDyn's loads (the level's arrays are updated)."""
        pitch = servo[:NB].copy()
        if self.has_aero:
            self._aero(t, x, pitch)
        self.ext[lay.E_GEN] = servo[R_GEN]
        self.ext[lay.E_YAW] = servo[R_YAW]
        self.ext[lay.E_HAS_YAW] = 1.0
        f, status = level_udot(x, pitch, self.f_struct, self.m_struct, self.has_aero, self.bf, self.bm, self.ext,
                               *self.struct)
        if status != 0:
            self.mods.fast._not_spd(x[:NDOF])
        return f

    def loop_buffers(self) -> tuple:
        """The AeroDyn buffers in :func:`backends.kane_native.compiled_loop.run_chunk`'s order (small dummies of the
        same types without aerodynamics, so that every case shares one compiled signature)."""
        if not self.has_aero:
            z1, z2, z3 = np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1, 1))
            return (z3, z3, np.zeros((1, 1, 1, 1)), z3, z1, z1, z3, z3, z1, z1, z2, z2, z1, z3, z3, self.f_struct,
                    self.m_struct)
        return (self.pos, self.vel, self.frames, self.root, self.hub, self.xs, self.p_struct, self.inflow,
                self.warm_phi, self.warm_valid, self.bem_out, self.node_out, self.rotor_out, self.force,
                self.moment, self.f_struct, self.m_struct)

    @property
    def fusable(self) -> bool:
        """The wind (if any) is one :func:`run_chunk` evaluates itself: uniform/steady, or TurbSim without rotation."""
        return not self.has_aero or self.uniform is not None or self.turbsim is not None

    def loop_constants(self) -> tuple[tuple, tuple, tuple]:
        """``(motion, wind, rotor)`` constants of :func:`run_chunk` (dummies without aerodynamics; the wind tuple
        ``(time, columns, ref_height, ref_length, rotate, to_wind, ref_position, ts_vel, ts_tower, ts_par)`` holds
        the uniform field's records or the TurbSim grid, ``ts_par`` in the ``W_*`` layout)."""
        ts_none = (np.zeros((1, 1, 1, 3), dtype=np.float32), np.zeros((1, 0, 3), dtype=np.float32), np.zeros(9))
        if self.has_aero:
            w = self.wind
            if self.uniform is not None:
                return self.motion, (w._time, w._columns, *self.uniform, *ts_none), self.rotor_data
            ref = (float(w.ref_height), 1.0, False, np.eye(3), np.ascontiguousarray(w.ref_position, dtype=float))
            return self.motion, (np.zeros(1), np.zeros((1, 8)), *ref, *self.turbsim), self.rotor_data
        z1, z2, z3, i1 = np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1, 1)), np.zeros(1, dtype=np.int64)
        motion = (*self.struct[:3], 0.0, z1, z2, z2, z2, z2, z3, z2, z3)
        wind = (z1, np.zeros((1, 8)), 1.0, 1.0, False, np.eye(3), z1.repeat(3), *ts_none)
        rotor = (z1, z1, False, z1, z2, i1, z1, z2, z1, False, 1.0, z2, z2, z1, i1, z2, z2)
        return motion, wind, rotor

    def reference_wind(self, t: float) -> np.ndarray:
        """InflowWind's velocity (3,) m/s at the field's reference point ``(0, 0, RefHt)`` at ``t``
        (``Wind1VelX/Y/Z``, :func:`harness.physics.inflow.inflow_channels`)."""
        if self.uniform is None:
            return self.wind.hub_velocity(t)
        out = np.empty((1, 1, 3))
        uniform_velocity(self.wind.record_at(t), *self.uniform, self.wind.ref_position.reshape(1, 1, 3), out)
        return out[0, 0]

    def hub_wind(self, t: float) -> np.ndarray:
        """InflowWind at the moving hub (the apex of the last :meth:`level`), zero without aerodynamics."""
        return self.wind.velocity(t, self.hub) if self.has_aero else np.zeros(3)



def _raise_step(mods, status: int, x: np.ndarray, n: int, t: float) -> None:  # noqa: ANN001 - CoupledModules
    """The error of the Python path for a failed step (``status`` of :func:`abm4_step`)."""
    if status == 1:
        mods.fast._not_spd(x[:NDOF])
    check_state(x, n, t)
    raise SimulationError(f"kane_native: the compiled step failed at step {n}, t = {t:.4f} s (status {status})")


def _measure(levels: CompiledLevels, t: float, x: np.ndarray, f: np.ndarray, servo: np.ndarray,
             store: RowStore) -> ServoInputs:
    """ServoDyn's inputs at the level for a DLL (with ElastoDyn's load channels from the compiled outputs)."""
    mods = levels.mods
    mods.model.pitch = servo[:NB].copy()
    channels = store.structure_now(x, f, levels.bf, levels.bm, servo)
    return servo_inputs_at(mods.model, x[:NDOF], x[NDOF:], levels.hub_wind(t), channels)


def _loop_state(levels: CompiledLevels, x: np.ndarray, servo: np.ndarray, history: np.ndarray) -> tuple:
    """The state tuple of :func:`backends.kane_native.compiled_loop.run_chunk` at t = 0 (``history`` its ``y_hist``)."""
    servo_dyn = levels.mods.servo
    generator = np.array([servo_dyn.gen_online, servo_dyn.off_for_good], dtype=float)
    return (x.copy(), np.zeros(2 * NDOF), np.zeros((4, 2 * NDOF)), servo.copy(), np.zeros(NB + 3), levels.bf,
            levels.bm, levels.bf.copy(), levels.bm.copy(), levels.ext, generator, history, np.zeros(1, dtype=np.int64),
            np.zeros(len(STRUCT_NAMES)), np.zeros(N_U), np.zeros(3))


def _fused_loop(levels: CompiledLevels, store: RowStore, loop: SimpleServoLoop | DllServoLoop, x: np.ndarray,
                servo: np.ndarray, case: Case, progress: Callable[[float, float], None] | None) -> int:
    """Steps 0 .. n_steps in :func:`backends.kane_native.compiled_loop.run_chunk`, one simulated second per call
    (progress in between), or with a DLL one step per call and ServoDyn in between (:func:`_dll_steps`); returns 0,
    or the status of the step that failed (without a DLL; with one the error is raised)."""
    mods = levels.mods
    dt, n_steps, every = case.sim.dt, case.n_steps, case.output_every
    history = np.zeros((2, 3)) if loop.uses_dll else np.array([loop._y[0], loop._y[0]])
    state = _loop_state(levels, x, servo, history)
    motion, wind, rotor = levels.loop_constants()
    args = (levels.has_aero, servo_parameters(mods.servo, mods.model.gbr, mods.model.params.azim_b1_up), motion, wind,
            rotor, levels.loop_buffers(), levels.struct, store.consts, store.out_index, store.data, store.raw,
            store._time)
    ensure_compiled((0, 0, n_steps, every, dt, state, *args, True),   # on a terminal: one line before it compiles
                    log=(lambda msg: print(msg, file=sys.stderr)) if sys.stderr.isatty() else None)
    if loop.uses_dll:
        _dll_steps(levels, loop, state, args, case, progress)
        store.n = int(state[12][0])
        return 0
    chunk = max(1, int(round(1.0 / dt)))
    n = 0
    while n <= n_steps:
        status, n = run_chunk(n, min(n + chunk, n_steps + 1), n_steps, every, dt, state, *args, n == 0)
        if status != 0:
            return status
        if progress is not None:
            progress(min(n, n_steps) * dt, case.sim.tmax)
    store.n = int(state[12][0])
    return 0


def _measured(state: tuple) -> np.ndarray:
    """ServoDyn's inputs at the chunk's last level (``run_chunk``'s ``meas`` with the hub wind mapped as
    ``Custom_IfW_to_SrvD`` maps it, :meth:`ServoInputs.with_wind`)."""
    y = state[14].copy()
    vel_x, vel_y = float(state[15][0]), float(state[15][1])
    wind_dir = math.atan2(vel_y, vel_x)
    y[U_WIND_DIR], y[U_HOR_WIND_V], y[U_YAW_ERR] = wind_dir, math.hypot(vel_x, vel_y), wind_dir - y[U_YAW_ANGLE]
    return y


def _dll_steps(levels: CompiledLevels, loop: DllServoLoop, state: tuple, args: tuple, case: Case,
               progress: Callable[[float, float], None] | None) -> None:
    """The loop with a controller DLL: ServoDyn's step (one DLL call per ``DLL_DT``) on the measured inputs as
    vectors, then one structural step and level in :func:`run_chunk`; a failed step raises its error."""
    dt, n_steps, every = case.sim.dt, case.n_steps, case.output_every
    report = max(1, int(round(1.0 / dt)))
    servo_next = state[4]
    status, _ = run_chunk(0, 0, n_steps, every, dt, state, *args, True)
    if status != 0:
        _raise_dll(levels, status, state, 0, 0.0)
    loop.record_vector(_measured(state))
    for n in range(n_steps):
        servo_next[...] = loop.step_vector()
        status, _ = run_chunk(n, n + 1, n_steps, every, dt, state, *args, False)
        if status != 0:
            _raise_dll(levels, status, state, n + 1, (n + 1) * dt)
        loop.record_vector(_measured(state))
        if progress is not None and ((n + 1) % report == 0 or n + 1 == n_steps):
            progress((n + 1) * dt, case.sim.tmax)


def _raise_dll(levels: CompiledLevels, status: int, state: tuple, n: int, t: float) -> None:
    """The error of a failed step of :func:`_dll_steps` (the per-step path's, where it can be named)."""
    x = state[0]
    if status == ST_WIND:                               # names the point and the time
        levels.wind.velocity(t, levels.pos)
        levels.wind.velocity(t, levels.hub)
        levels.reference_wind(t)
        raise SimulationError(f"kane_native: InflowWind's compiled evaluation failed at t = {t:.4f} s")
    if status == ST_AERO:
        levels._aero(t, x, state[4][:NB].copy())       # names the node and the reason
        raise SimulationError(f"kane_native: AeroDyn's compiled evaluation failed at t = {t:.4f} s")
    _raise_step(levels.mods, status, x, n, t)


def compiled_step_loop(mods, x0: np.ndarray, case: Case,  # noqa: ANN001 - CoupledModules
                       progress: Callable[[float, float], None] | None, fused: bool = True
                       ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Run ``case`` from ``x0`` in the loose coupling; the output times and the channels every ``dt_out``.

    With a steady, uniform or unrotated TurbSim wind (or no aerodynamics) the loop runs fused (:func:`_fused_loop`,
    unless ``fused`` is False; with a DLL ServoDyn runs between one-step chunks); otherwise, and to name the error
    of a failed step without a DLL, the per-step loop below runs with ServoDyn (and the wind field) in Python
    between the kernels."""
    dt, n_steps, every = case.sim.dt, case.n_steps, case.output_every
    levels = CompiledLevels(mods)
    store = RowStore(mods, levels, n_steps // every + 1)
    x = np.ascontiguousarray(x0, dtype=float).copy()
    loop = DllServoLoop(mods.servo) if mods.servo.uses_dll else SimpleServoLoop(mods.servo, mods.model.gbr)
    fuse = fused and levels.fusable
    if fuse and loop.uses_dll:
        servo = loop.start_vector(mods.initial_measure(x[:NDOF], x[NDOF:]).as_vector())
    else:
        servo = loop.start(x, lambda: mods.initial_measure(x[:NDOF], x[NDOF:]))
    if fuse:
        if not loop.uses_dll:
            loop.record(x)
        if _fused_loop(levels, store, loop, x, servo, case, progress) == 0:
            return store.times(), store.channels()
        return compiled_step_loop(mods, x0, case, progress, fused=False)   # the per-step path names the error
    f = levels.level(0.0, x, servo)
    loop.record(x, lambda: _measure(levels, 0.0, x, f, servo, store))
    bf_prev, bm_prev = levels.bf.copy(), levels.bm.copy()
    hist = np.zeros((4, 2 * NDOF))
    rows = np.empty((2, NB + 3))
    for n in range(n_steps + 1):
        t = n * dt
        if n % every == 0:
            store.add(t, x, f, servo)
            if progress is not None:
                progress(t, case.sim.tmax)
        if n == n_steps:
            break
        servo_next = loop.step()
        rows[0], rows[1] = servo, servo_next
        x, status = abm4_step(n, t, dt, x, f, hist, rows, levels.bf, levels.bm, bf_prev, bm_prev, levels.ext,
                              *levels.struct)
        if status != 0:
            _raise_step(mods, status, x, n + 1, t + dt)
        bf_prev[...], bm_prev[...] = levels.bf, levels.bm
        servo = servo_next
        f = levels.level(t + dt, x, servo)
        loop.record(x, lambda tt=t + dt, xx=x, ff=f, sv=servo: _measure(levels, tt, xx, ff, sv, store))
    return store.times(), store.channels()
