"""ElastoDyn's ABM4 step of kane_native's loose coupling in one compiled call (numba): the predictor-corrector
(RK4 for ``n <= 2``) of :class:`harness.physics.integrate.ABM4` with the right-hand side of
:meth:`backends.kane_native.simulate.CoupledModules.loose_rhs`, then the azimuth wrap and the state checks.

At a stage time ``t_n + s DT`` (ElastoDyn's ``ED_Input_ExtrapInterp``; OpenFAST v5.0.0 ``FAST_Solver.f90``):
ServoDyn's commands are *interpolated* between ``out_n`` and ``out_n+1`` with ``s`` clipped to [0, 1] -- the
pitch per blade through ``Angles_ExtrapInterp1`` (``NWTC_Num.f90``), ``GenTrq`` and ``YawMom`` linearly --
and AeroDyn's blade loads *extrapolated* linearly, ``F = F_n + s (F_n - F_n-1)``. The history of
derivatives ``f_n, f_n-1, f_n-2, f_n-3`` lives in a (4, 2 NDOF) array the caller keeps (row 0 the newest).

``status`` (second return value): 0, 1 the mass matrix is not positive definite (at some stage), 2 the state
is not finite, 3 the deflections exceed 100 m (tower) or 200 m (blades); the caller raises the matching error
of the Python path (:func:`backends.kane_native.checks.check_state`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from backends.kane_native import fast_layout as lay
from backends.kane_native.fast_assembly import rhs
from harness.spec.dofs import I_BLADE0, I_DRTR, I_GEAZ, I_TFA1, I_TSS1, NB, NDOF

__all__ = ["abm4_step", "angle_interp", "check_step", "equal_reals", "extrapolate", "level_udot", "stage_inputs",
           "to_elastodyn"]

TWO_PI = 2.0 * math.pi
_EQUAL_TOL = 50.0 * float(np.finfo(np.float64).eps)


@njit(cache=True)
def equal_reals(a: float, b: float) -> bool:
    """``EqualRealNos`` (:func:`harness.physics.controller.pitch.equal_real_nos`)."""
    return abs(a - b) <= max(abs(a + b), 1.0) * _EQUAL_TOL


@njit(cache=True)
def angle_interp(a_n: float, a_next: float, s: float) -> float:
    """``Angles_ExtrapInterp1`` through ``(1, a_next)`` and ``(0, a_n)`` at ``s``
    (:func:`harness.physics.controller.pitch.elastodyn_pitch_input`)."""
    if a_next == a_n:
        return a_next
    new = a_n + int((a_next - a_n) / TWO_PI) * TWO_PI
    for _ in range(10):
        delta = a_next - new
        if abs(delta) <= math.pi or equal_reals(a_next, new):
            break
        new += math.copysign(TWO_PI, delta)
    return a_next + (new - a_next) * (s - 1.0) / (0.0 - 1.0)


@njit(cache=True)
def extrapolate(cur, prev, s):
    """``cur + s (cur - prev)`` element by element for (B, M, 3) arrays (an explicit loop: numba compiles a
    whole-array expression of 3-d arrays about four times slower, to the same numbers)."""
    out = np.empty_like(cur)
    for k in range(cur.shape[0]):
        for n in range(cur.shape[1]):
            for c in range(cur.shape[2]):
                out[k, n, c] = cur[k, n, c] + s * (cur[k, n, c] - prev[k, n, c])
    return out


@njit(cache=True)
def stage_inputs(tt, t0, dt, servo, bf_cur, bm_cur, bf_prev, bm_prev, ext0):
    """ElastoDyn's inputs at the stage time ``tt`` of the step from ``t0`` (length ``dt``): ``(pitch, bf, bm,
    ext)``. ``servo`` (2, 3 + 2): rows ``out_n``, ``out_n+1`` with the pitch per blade, ``GenTrq`` and ``YawMom``,
    interpolated within the step (pitch by ``Angles_ExtrapInterp1``); the blade loads extrapolated linearly
    through ``(t0 - dt, *_prev)`` and ``(t0, *_cur)``; ``ext0`` the loads' flags (:mod:`.fast_layout` ``E_*``)."""
    s = (tt - t0) / dt
    sc_ = min(max(s, 0.0), 1.0)
    pitch = np.empty(NB)
    for k in range(NB):
        pitch[k] = angle_interp(servo[0, k], servo[1, k], sc_)
    ext = ext0.copy()
    ext[lay.E_GEN] = servo[0, NB] + sc_ * (servo[1, NB] - servo[0, NB])
    ext[lay.E_YAW] = servo[0, NB + 1] + sc_ * (servo[1, NB + 1] - servo[0, NB + 1])
    return pitch, extrapolate(bf_cur, bf_prev, s), extrapolate(bm_cur, bm_prev, s), ext


@njit(cache=True)
def _stage_rhs(tt, xx, t0, dt, servo, bf_cur, bm_cur, bf_prev, bm_prev, ext0, sc, bl, tw, kc, active):
    """``dx/dt`` (2 NDOF,) at stage time ``tt`` and state ``xx`` and the mass-matrix status, with the inputs of
    :func:`stage_inputs`."""
    pitch, bf, bm, ext = stage_inputs(tt, t0, dt, servo, bf_cur, bm_cur, bf_prev, bm_prev, ext0)
    udot, status = rhs(xx[:NDOF].copy(), xx[NDOF:].copy(), pitch, sc, bl, tw, kc, bf, bm, ext, active)
    out = np.empty(2 * NDOF)
    out[:NDOF] = xx[NDOF:]
    out[NDOF:] = udot
    return out, status


@njit(cache=True)
def abm4_step(n, t, dt, x, f_n, hist, servo, bf_cur, bm_cur, bf_prev, bm_prev, ext0, sc, bl, tw, kc, active):
    """``x_n+1`` from ``x_n`` (module docstring) and the status; ``f_n`` (2 NDOF,) the derivative at ``t_n``,
    pushed onto ``hist`` (4, 2 NDOF) first. Then the azimuth wrap (``ED_UpdateStates``) and the checks."""
    for r in range(3, 0, -1):
        hist[r] = hist[r - 1]
    hist[0] = f_n
    h = dt
    a = (sc, bl, tw, kc, active)
    status = 0
    m = x.size     # explicit loops over the state: numba compiles them faster than whole-array expressions
    x_new = np.empty(m)
    if n <= 2:
        k1 = f_n
        xs = np.empty(m)
        for i in range(m):
            xs[i] = x[i] + 0.5 * h * k1[i]
        k2, s2 = _stage_rhs(t + 0.5 * h, xs, t, dt, servo, bf_cur, bm_cur, bf_prev, bm_prev, ext0, *a)
        xs = np.empty(m)
        for i in range(m):
            xs[i] = x[i] + 0.5 * h * k2[i]
        k3, s3 = _stage_rhs(t + 0.5 * h, xs, t, dt, servo, bf_cur, bm_cur, bf_prev, bm_prev, ext0, *a)
        xs = np.empty(m)
        for i in range(m):
            xs[i] = x[i] + h * k3[i]
        k4, s4 = _stage_rhs(t + h, xs, t, dt, servo, bf_cur, bm_cur, bf_prev, bm_prev, ext0, *a)
        status = max(s2, s3, s4)
        for i in range(m):
            x_new[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    else:
        f0, f1, f2, f3 = hist[0], hist[1], hist[2], hist[3]
        xp = np.empty(m)
        for i in range(m):
            xp[i] = x[i] + (h / 24.0) * (55.0 * f0[i] - 59.0 * f1[i] + 37.0 * f2[i] - 9.0 * f3[i])
        fp, status = _stage_rhs(t + h, xp, t, dt, servo, bf_cur, bm_cur, bf_prev, bm_prev, ext0, *a)
        for i in range(m):
            x_new[i] = x[i] + (h / 24.0) * (9.0 * fp[i] + 19.0 * f0[i] - 5.0 * f1[i] + f2[i])
    if status != 0:
        return x_new, 1
    return x_new, check_step(x_new)


@njit(cache=True)
def check_step(x_new) -> int:
    """The azimuth wrap (``ED_UpdateStates``) on ``x_new`` in place, then the status of the checks (0, 2, 3)."""
    if x_new[I_GEAZ] + x_new[I_DRTR] >= TWO_PI:
        x_new[I_GEAZ] = x_new[I_GEAZ] - TWO_PI
    for i in range(2 * NDOF):
        if not math.isfinite(x_new[i]):
            return 2
    if max(abs(x_new[I_TFA1]), abs(x_new[I_TSS1])) > 100.0:
        return 3
    for i in range(I_BLADE0, NDOF):
        if abs(x_new[i]) > 200.0:
            return 3
    return 0


@njit(cache=True)
def to_elastodyn(f_iec, m_iec, bf, bm) -> None:
    """AeroDyn's mapped loads (IEC ``(x, y, z)``) as ElastoDyn's blade loads ``(x, z, -y)`` into ``bf``, ``bm``."""
    for k in range(bf.shape[0]):
        for n in range(bf.shape[1]):
            bf[k, n, 0], bf[k, n, 1], bf[k, n, 2] = f_iec[k, n, 0], f_iec[k, n, 2], -f_iec[k, n, 1]
            bm[k, n, 0], bm[k, n, 1], bm[k, n, 2] = m_iec[k, n, 0], m_iec[k, n, 2], -m_iec[k, n, 1]


@njit(cache=True)
def level_udot(x, pitch, f_iec, m_iec, has_aero, bf, bm, ext, sc, bl, tw, kc, active):
    """``(f, status)``: ``f = (u, du/dt)`` (2 NDOF,) at a time level with ElastoDyn's inputs there; with
    ``has_aero`` the blade loads ``bf``, ``bm`` (B, M, 3) are first set from AeroDyn's mapped loads ``f_iec``,
    ``m_iec`` (IEC ``(x, y, z)`` -> ElastoDyn ``(x, z, -y)``)."""
    if has_aero:
        to_elastodyn(f_iec, m_iec, bf, bm)
    udot, status = rhs(x[:NDOF].copy(), x[NDOF:].copy(), pitch, sc, bl, tw, kc, bf, bm, ext, active)
    out = np.empty(2 * NDOF)
    out[:NDOF] = x[NDOF:]
    out[NDOF:] = udot
    return out, status
