"""The whole aerodynamic evaluation of one rotor state in one compiled call (numba): the same equations as
:meth:`harness.physics.aero.rotor.RotorAero.evaluate` followed by :class:`harness.physics.mapping.LineToPointMap`,
for backends that step many times (kane_native's compiled loose-coupling step, issue 16).

Per node ``(k, j)`` (AeroDyn v15 ``AeroDyn.f90`` ``SetInputsForBEMT``, ``DiskAvgValues``,
``Calculate_MeshOrientation_NoSweepPitchTwist``; ``BEMT.f90`` through :func:`harness.physics.aero.kernel.bem_kernel`;
``SetOutputsFromBEMT``), all vectors inertial IEC:

* element frame: ``m0 = frames[k, j] . root_x[k]``, ``ty = atan2(m0_2, hypot(m0_0, m0_1))``, ``theta =
  twist_j + pitch_k - atan2(-m0_1, m0_0)`` (with AeroDyn's curvature ``BlCrvAng``: the pitch and curvature
  rotations first, :func:`harness.physics.aero.rotor._element_frames`); ``x_e = cos(ty) x0 - sin(ty) z0``,
  ``z_e = sin(ty) x0 + cos(ty) z0``;
* ``U_rel = V_wind - v``, ``Vx = U_rel . x_e``, ``Vy = U_rel . y0``, ``r = |d - (d . x_s) x_s|`` with ``d = p - hub``;
* disk average ``V_avg = mean V_wind - mean v``, ``V_dot_x = V_avg . x_s``, skew ``chi0``, skew azimuth
  ``psi_k``, ``TSR = Omega r_max / V_dot_x`` and the low-TSR fade weight;
* the BEM kernel, then per unit length ``X = Cx q c``, ``Y = -Cy q c``, ``F = X x_e + Y y0`` (N/m), ``M = Cm q c^2
  z_e`` (N m/m), ``q = rho W^2 / 2``;
* OpenFAST's Line2-to-Point load mapping onto the structural nodes (``ModMesh_Mapping.f90``
  ``Transfer_Line2_to_Point``): augmented nodes ``p_aug = I p``, ``F_aug = I F``; lumped point loads
  ``F_pt = L F_aug``, ``M_pt = L M_aug`` plus the element couples ``L/12 (dp x (F_a + F_b))`` and the arms
  ``(p_aug - p_near) x F_pt``; gathered per structural element length (N/m, N m/m).

The sums run in the order of the numpy implementation where it matters; the two agree to rounding (the tests
hold the coupled simulations equal to 1e-10). The constants come packed by :class:`RotorKernelData`.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from harness.atomicio import numba_cache_lock
from harness.physics.aero import kernel
from harness.physics.aero.bem import TSR_FADE
from harness.physics.aero.kernel import bem_kernel
from harness.physics.aero.rotor import RotorAero
from harness.physics.mapping import LineToPointMap

__all__ = ["RotorKernelData", "first_compile_lock", "rotor_finish", "rotor_loads", "rotor_prepare"]

#: ``status`` of :func:`rotor_loads` on success; any other value: redo the step with the numpy path for the error
OK = -1
BAD_INPUT = -2


@dataclass
class RotorKernelData:
    """The constants of :func:`rotor_loads` packed from a :class:`RotorAero` and a :class:`LineToPointMap`."""

    twist: np.ndarray         # (N,) rad
    chord: np.ndarray         # (N,) m
    curve: np.ndarray         # (N,) rad (zeros without curvature)
    has_curve: bool
    nodes_const: np.ndarray   # (N_NODE_ROWS, B N): chord, tip and hub constants filled in
    base: np.ndarray          # (B N,) flat polar-table offsets
    grid: np.ndarray
    coef: np.ndarray
    params: np.ndarray        # (N_PARAMS,) with chi0 and the TSR weight set per call
    low_tsr_fade: bool
    rho: float
    interp: np.ndarray        # (N_aug, N)
    lump: np.ndarray          # (N_aug, N_aug)
    couple_w: np.ndarray      # (N_aug - 1,)
    near: np.ndarray          # (N_aug,) int64
    gather: np.ndarray        # (M, N_aug)
    hub_lump: np.ndarray      # (N, N) the rotor's Line2 lumping matrix (hub loads)

    @classmethod
    def pack(cls, aero: RotorAero, load_map: LineToPointMap) -> RotorKernelData:
        """Pack ``aero``'s stations, polars and options and ``load_map``'s matrices."""
        st, opts = aero.stations, aero.options
        nodes = np.zeros((kernel.N_NODE_ROWS, st.chord.size))
        nodes[kernel.NODE_CHORD] = st.chord.reshape(-1)
        nodes[kernel.NODE_TIP] = np.broadcast_to(st.tip_const, st.chord.shape).reshape(-1)
        nodes[kernel.NODE_HUB] = np.broadcast_to(st.hub_const, st.chord.shape).reshape(-1)
        params = np.zeros(kernel.N_PARAMS)
        params[kernel.PAR_N_BLADES] = st.n_blades
        params[kernel.PAR_SKEW_FACTOR] = opts.skew_factor
        params[kernel.PAR_TOL] = opts.tol
        params[kernel.PAR_MAX_ITER] = opts.max_iter
        for idx, flag in ((kernel.PAR_TIP_LOSS, opts.tip_loss), (kernel.PAR_HUB_LOSS, opts.hub_loss),
                          (kernel.PAR_TAN_IND, opts.tan_ind), (kernel.PAR_AI_DRAG, opts.ai_drag),
                          (kernel.PAR_TI_DRAG, opts.ti_drag), (kernel.PAR_SKEW, opts.skew_correction),
                          (kernel.PAR_USE_CM, opts.use_cm)):
            params[idx] = flag
        curve = np.zeros(aero.n_nodes) if aero.curve is None else np.asarray(aero.curve, dtype=float)
        af = st.af_index.reshape(-1)
        return cls(twist=np.ascontiguousarray(aero.twist, dtype=float),
                   chord=np.ascontiguousarray(aero.chord, dtype=float), curve=curve,
                   has_curve=aero.curve is not None, nodes_const=nodes,
                   base=np.ascontiguousarray(af * aero.polars.n_intervals, dtype=np.int64),
                   grid=aero.polars.grid, coef=aero.polars.coef_table, params=params,
                   low_tsr_fade=bool(opts.low_tsr_fade), rho=aero.rho,
                   interp=np.ascontiguousarray(load_map.interp), lump=np.ascontiguousarray(load_map.lumping.matrix),
                   couple_w=np.ascontiguousarray(load_map.lumping.couple_weight),
                   near=np.ascontiguousarray(load_map.near, dtype=np.int64),
                   gather=np.ascontiguousarray(load_map.gather_per_length),
                   hub_lump=np.ascontiguousarray(aero._lumping.matrix))

    def args(self) -> tuple:
        """The constant arguments of :func:`rotor_loads`, in order."""
        return (self.twist, self.curve, self.has_curve, self.chord, self.nodes_const, self.base, self.grid,
                self.coef, self.params, self.low_tsr_fade, self.rho, self.interp, self.lump, self.couple_w,
                self.near, self.gather, self.hub_lump)


@njit(cache=True)
def _low_tsr_weight(tsr: float, lo: float, hi: float) -> float:
    """AeroDyn's ``check_turnOffBEMT`` weight (:func:`harness.physics.aero.bem.low_tsr_weight`)."""
    x = abs(tsr)
    if x >= hi:
        return 1.0
    if x <= lo:
        return 0.0
    return 0.5 * (1.0 - np.cos((x - lo) / (hi - lo) * np.pi))


@njit(cache=True)
def _element(frames, root, twist, curve, has_curve, pitch, k, j):
    """``(x_e, z_e, theta)`` of node ``(k, j)`` (:func:`harness.physics.aero.rotor._element_frames`)."""
    m00 = frames[k, j, 0, 0] * root[k, 0, 0] + frames[k, j, 0, 1] * root[k, 0, 1] + frames[k, j, 0, 2] * root[k, 0, 2]
    m10 = frames[k, j, 1, 0] * root[k, 0, 0] + frames[k, j, 1, 1] * root[k, 0, 1] + frames[k, j, 1, 2] * root[k, 0, 2]
    m20 = frames[k, j, 2, 0] * root[k, 0, 0] + frames[k, j, 2, 1] * root[k, 0, 1] + frames[k, j, 2, 2] * root[k, 0, 2]
    if not has_curve:
        ty = math.atan2(m20, math.hypot(m00, m10))
        theta = twist[j] + pitch[k] - math.atan2(-m10, m00)
    else:
        cp, sp = math.cos(pitch[k]), math.sin(pitch[k])
        v0, v1 = cp * m00 - sp * m10, sp * m00 + cp * m10
        cc, scv = math.cos(curve[j]), math.sin(curve[j])
        w0, w2 = cc * v0 - scv * m20, scv * v0 + cc * m20
        ty = math.atan2(w2, math.hypot(w0, v1))
        theta = twist[j] - math.atan2(-v1, w0)
    cy, sy = math.cos(ty), math.sin(ty)
    xe = np.empty(3)
    ze = np.empty(3)
    for x in range(3):
        xe[x] = cy * root[k, 0, x] - sy * root[k, 2, x]
        ze[x] = sy * root[k, 0, x] + cy * root[k, 2, x]
    return xe, ze, theta


@njit(cache=True)
def _disk(inflow, vel, xs, root, psi):
    """``DiskAvgValues``: ``(V_dot_x, chi0)`` and the skew azimuths into ``psi`` (B,)
    (:func:`harness.physics.aero.rotor._disk_averages`)."""
    nb, nn = inflow.shape[0], inflow.shape[1]
    n = nb * nn
    sw = np.zeros(3)
    sv = np.zeros(3)
    for k in range(nb):
        for j in range(nn):
            for x in range(3):
                sw[x] += inflow[k, j, x]
                sv[x] += vel[k, j, x]
    va = sw / n - sv / n
    v_dot_x = va[0] * xs[0] + va[1] * xs[1] + va[2] * xs[2]
    v_norm = math.sqrt(va[0] ** 2 + va[1] ** 2 + va[2] ** 2)
    chi0 = math.acos(min(max(v_dot_x / v_norm, -1.0), 1.0)) if v_norm > 0.0 else 0.0
    t = np.empty(3)
    for x in range(3):
        t[x] = v_dot_x * xs[x] - va[x]
    t_n = math.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
    if t_n > 1e-12 * max(v_norm, 1.0):
        yd = t / t_n
        zd = np.array([va[1] * xs[2] - va[2] * xs[1], va[2] * xs[0] - va[0] * xs[2],
                       va[0] * xs[1] - va[1] * xs[0]]) / t_n
    else:
        zr = root[0, 2]
        zd = np.array([xs[1] * zr[2] - xs[2] * zr[1], xs[2] * zr[0] - xs[0] * zr[2], xs[0] * zr[1] - xs[1] * zr[0]])
        zd = zd / math.sqrt(zd[0] ** 2 + zd[1] ** 2 + zd[2] ** 2)
        yd = np.array([zd[1] * xs[2] - zd[2] * xs[1], zd[2] * xs[0] - zd[0] * xs[2], zd[0] * xs[1] - zd[1] * xs[0]])
    for k in range(nb):
        a = root[k, 2, 0] * yd[0] + root[k, 2, 1] * yd[1] + root[k, 2, 2] * yd[2]
        b = root[k, 2, 0] * zd[0] + root[k, 2, 1] * zd[1] + root[k, 2, 2] * zd[2]
        psi[k] = math.atan2(-a, b)
    return v_dot_x, chi0


@njit(cache=True)
def _banded_product(mat, vec):
    """``mat @ vec`` for a Line2 lumping matrix (tridiagonal, (n, n)) and ``vec`` (n, 3), without BLAS."""
    n = mat.shape[0]
    out = np.zeros((n, 3))
    for i in range(n):
        for j in range(max(i - 1, 0), min(i + 2, n)):
            w = mat[i, j]
            for x in range(3):
                out[i, x] += w * vec[j, x]
    return out


@njit(cache=True)
def _map_loads(pos, force, moment, p_struct, interp, lump, couple_w, near, gather, f_struct, m_struct):
    """Line2-to-Point load mapping of blade ``k``'s line loads into ``f_struct``, ``m_struct`` (B, M, 3)
    (:meth:`harness.physics.mapping.LineToPointMap.__call__`)."""
    nb, na, nn = pos.shape[0], interp.shape[0], interp.shape[1]
    ms = gather.shape[0]
    for k in range(nb):
        p_aug = np.zeros((na, 3))
        f_aug = np.zeros((na, 3))
        m_aug = np.zeros((na, 3))
        for i in range(na):
            for j in range(nn):
                w = interp[i, j]
                if w != 0.0:
                    for x in range(3):
                        p_aug[i, x] += w * pos[k, j, x]
                        f_aug[i, x] += w * force[k, j, x]
                        m_aug[i, x] += w * moment[k, j, x]
        f_pt = _banded_product(lump, f_aug)
        m_pt = _banded_product(lump, m_aug)
        for e in range(na - 1):
            d0, d1, d2 = p_aug[e + 1, 0] - p_aug[e, 0], p_aug[e + 1, 1] - p_aug[e, 1], p_aug[e + 1, 2] - p_aug[e, 2]
            s0, s1, s2 = f_aug[e, 0] + f_aug[e + 1, 0], f_aug[e, 1] + f_aug[e + 1, 1], f_aug[e, 2] + f_aug[e + 1, 2]
            cw = couple_w[e]
            c0, c1, c2 = cw * (d1 * s2 - d2 * s1), cw * (d2 * s0 - d0 * s2), cw * (d0 * s1 - d1 * s0)
            m_pt[e, 0] += c0
            m_pt[e, 1] += c1
            m_pt[e, 2] += c2
            m_pt[e + 1, 0] -= c0
            m_pt[e + 1, 1] -= c1
            m_pt[e + 1, 2] -= c2
        for i in range(na):
            r0 = p_aug[i, 0] - p_struct[k, near[i], 0]
            r1 = p_aug[i, 1] - p_struct[k, near[i], 1]
            r2 = p_aug[i, 2] - p_struct[k, near[i], 2]
            m_pt[i, 0] += r1 * f_pt[i, 2] - r2 * f_pt[i, 1]
            m_pt[i, 1] += r2 * f_pt[i, 0] - r0 * f_pt[i, 2]
            m_pt[i, 2] += r0 * f_pt[i, 1] - r1 * f_pt[i, 0]
        for m in range(ms):
            for x in range(3):
                f_struct[k, m, x] = 0.0
                m_struct[k, m, x] = 0.0
            for i in range(na):
                g = gather[m, i]
                if g != 0.0:
                    for x in range(3):
                        f_struct[k, m, x] += g * f_pt[i, x]
                        m_struct[k, m, x] += g * m_pt[i, x]


@njit(cache=True)
def _node_inputs(pos, vel, frames, root, pitch, hub, xs, inflow, twist, curve, has_curve, nodes, xe_all, ze_all,
                 node_out):
    """Element frames, ``Vx``, ``Vy``, ``r`` and ``theta`` of every node into ``nodes`` (BEM kernel rows),
    ``xe_all``, ``ze_all`` (B, N, 3) and ``node_out`` (rows vx, vy, r_local, theta; B N columns).
    Returns False when a node is not finite or lies on the rotor axis."""
    nb, nn = pos.shape[0], pos.shape[1]
    for k in range(nb):
        for j in range(nn):
            c = k * nn + j
            xe, ze, theta = _element(frames, root, twist, curve, has_curve, pitch, k, j)
            u0 = inflow[k, j, 0] - vel[k, j, 0]
            u1 = inflow[k, j, 1] - vel[k, j, 1]
            u2 = inflow[k, j, 2] - vel[k, j, 2]
            vx = u0 * xe[0] + u1 * xe[1] + u2 * xe[2]
            vy = u0 * root[k, 1, 0] + u1 * root[k, 1, 1] + u2 * root[k, 1, 2]
            d0, d1, d2 = pos[k, j, 0] - hub[0], pos[k, j, 1] - hub[1], pos[k, j, 2] - hub[2]
            dx = d0 * xs[0] + d1 * xs[1] + d2 * xs[2]
            r = math.sqrt(max(d0 * d0 + d1 * d1 + d2 * d2 - dx * dx, 0.0))
            if not (r > 0.0 and math.isfinite(vx) and math.isfinite(vy) and math.isfinite(theta)):
                return False
            nodes[kernel.NODE_VX, c] = vx
            nodes[kernel.NODE_VY, c] = vy
            nodes[kernel.NODE_R, c] = r
            nodes[kernel.NODE_THETA, c] = theta
            node_out[0, c], node_out[1, c], node_out[2, c], node_out[3, c] = vx, vy, r, theta
            for x in range(3):
                xe_all[k, j, x] = xe[x]
                ze_all[k, j, x] = ze[x]
    return True


@njit(cache=True)
def rotor_loads(pos, vel, frames, root, pitch, hub, xs, omega, inflow, p_struct, warm_phi, warm_valid,
                twist, curve, has_curve, chord, nodes_const, base, grid, coef, params_const, low_tsr_fade, rho,
                interp, lump, couple_w, near, gather, hub_lump, bem_out, node_out, rotor_out, force, moment, f_struct,
                m_struct):
    """One rotor state (module docstring) into the preallocated outputs: ``bem_out`` (N_OUT_ROWS, B N) the BEM
    kernel's rows, ``node_out`` (4, B N) vx, vy, r_local, theta, ``rotor_out`` (11 + B,) ``V_dot_x, chi0, TSR,
    r_max, omega``, the skew azimuths and the hub loads ``F, M`` (N, N m about the hub, :func:`_hub_loads`),
    ``force``, ``moment`` (B, N, 3) the line loads (N/m, N m/m, IEC) and
    ``f_struct``, ``m_struct`` (B, M, 3) the mapped loads per unit length at the structural nodes. ``warm_phi``,
    ``warm_valid`` (B N,) the warm start (updated in place). Returns :data:`OK`, :data:`BAD_INPUT` or the BEM
    kernel's failing node (flat index)."""
    ok, nodes, params, xe_all, ze_all = rotor_prepare(pos, vel, frames, root, pitch, hub, xs, omega, inflow,
                                                      warm_phi, warm_valid, twist, curve, has_curve, nodes_const,
                                                      params_const, low_tsr_fade, node_out, rotor_out)
    if not ok:
        return BAD_INPUT
    status, _ = bem_kernel(nodes, base, grid, coef, params, bem_out)
    if status >= 0:
        return status
    rotor_finish(pos, root, hub, p_struct, warm_phi, warm_valid, chord, rho, interp, lump, couple_w, near, gather,
                 hub_lump, xe_all, ze_all, bem_out, rotor_out, force, moment, f_struct, m_struct)
    return OK


@njit(cache=True)
def rotor_prepare(pos, vel, frames, root, pitch, hub, xs, omega, inflow, warm_phi, warm_valid, twist, curve,
                  has_curve, nodes_const, params_const, low_tsr_fade, node_out, rotor_out):
    """The BEM kernel's inputs of :func:`rotor_loads`: ``(ok, nodes, params, x_e, z_e)``; ``rotor_out[:5]`` and
    the skew azimuths are set."""
    nb, nn = pos.shape[0], pos.shape[1]
    nodes = nodes_const.copy()
    xe_all = np.empty((nb, nn, 3))
    ze_all = np.empty((nb, nn, 3))
    params = params_const.copy()
    if not _node_inputs(pos, vel, frames, root, pitch, hub, xs, inflow, twist, curve, has_curve, nodes, xe_all,
                        ze_all, node_out):
        return False, nodes, params, xe_all, ze_all
    psi = np.empty(nb)
    v_dot_x, chi0 = _disk(inflow, vel, xs, root, psi)
    r_max = 0.0
    for k in range(nb):
        r_tip = 0.0
        for j in range(nn):
            r_tip = max(r_tip, node_out[2, k * nn + j])
        r_max = max(r_max, r_tip)
        for j in range(nn):
            c = k * nn + j
            nodes[kernel.NODE_R_OVER_R, c] = node_out[2, c] / r_tip
            nodes[kernel.NODE_PSI, c] = psi[k]
            nodes[kernel.NODE_PHI_PREV, c] = warm_phi[c]
            nodes[kernel.NODE_VALID_PREV, c] = warm_valid[c]
    tsr = omega * r_max / v_dot_x if v_dot_x != 0.0 else 0.0
    params[kernel.PAR_CHI0] = chi0
    params[kernel.PAR_W_TSR] = _low_tsr_weight(tsr, TSR_FADE[0], TSR_FADE[1]) if low_tsr_fade else 1.0
    rotor_out[0], rotor_out[1], rotor_out[2], rotor_out[3], rotor_out[4] = v_dot_x, chi0, tsr, r_max, omega
    for k in range(nb):
        rotor_out[5 + k] = psi[k]
    return True, nodes, params, xe_all, ze_all


@njit(cache=True)
def rotor_finish(pos, root, hub, p_struct, warm_phi, warm_valid, chord, rho, interp, lump, couple_w, near, gather,
                 hub_lump, xe_all, ze_all, bem_out, rotor_out, force, moment, f_struct, m_struct):
    """The loads of :func:`rotor_loads` from the BEM solution ``bem_out``: line loads, the warm start, the mapped
    loads and the hub loads."""
    nb, nn = pos.shape[0], pos.shape[1]
    for k in range(nb):
        for j in range(nn):
            c = k * nn + j
            w = bem_out[kernel.OUT_W, c]
            qc = (0.5 * rho) * chord[j] * w ** 2
            x_load = bem_out[kernel.OUT_CX, c] * qc
            y_load = -bem_out[kernel.OUT_CY, c] * qc
            mq = bem_out[kernel.OUT_CM, c] * qc * chord[j]
            for x in range(3):
                force[k, j, x] = x_load * xe_all[k, j, x] + y_load * root[k, 1, x]
                moment[k, j, x] = mq * ze_all[k, j, x]
            warm_phi[c] = bem_out[kernel.OUT_PHI_STATE, c]
            warm_valid[c] = bem_out[kernel.OUT_VALID, c]
    _map_loads(pos, force, moment, p_struct, interp, lump, couple_w, near, gather, f_struct, m_struct)
    _hub_loads(hub_lump, force, moment, pos, hub, rotor_out[5 + nb:11 + nb])


@njit(cache=True)
def _hub_loads(hub_lump, force, moment, pos, hub, out):
    """Total force (N) and moment about the hub (N m) of the line loads into ``out`` (6,): Line2-lumped point loads
    ``F_j = sum_i L_ji f_i`` with arms ``d_j = p_j - hub`` (:func:`harness.physics.aero.rotor_outputs.hub_loads`)."""
    nb, nn = force.shape[0], force.shape[1]
    for x in range(6):
        out[x] = 0.0
    for k in range(nb):
        f_pt = _banded_product(hub_lump, force[k])
        m_pt = _banded_product(hub_lump, moment[k])
        for j in range(nn):
            d0, d1, d2 = pos[k, j, 0] - hub[0], pos[k, j, 1] - hub[1], pos[k, j, 2] - hub[2]
            out[0] += f_pt[j, 0]
            out[1] += f_pt[j, 1]
            out[2] += f_pt[j, 2]
            out[3] += d1 * f_pt[j, 2] - d2 * f_pt[j, 1] + m_pt[j, 0]
            out[4] += d2 * f_pt[j, 0] - d0 * f_pt[j, 2] + m_pt[j, 1]
            out[5] += d0 * f_pt[j, 1] - d1 * f_pt[j, 0] + m_pt[j, 2]


def first_compile_lock() -> contextlib.AbstractContextManager[None]:
    """The lock of a first compilation of :func:`rotor_loads` and the kernels compiled with it (the BEM, the wind
    at the nodes): a file beside numba's cache of this module. Callers that may compile them (exudyn's and the
    reduced model's first evaluation, kane_native's compile child) hold it, so that two processes on an empty
    cache (pytest-xdist workers, a nightly matrix) do not compile the same kernels at the same time: the second
    waits, then loads them from the cache."""
    return numba_cache_lock(rotor_loads, "kanewt-rotor_loads.lock")
