"""Compiled per-node BEM solve behind :func:`harness.physics.aero.bem.bem_solve` (numba).

The equations and the region/bracketing logic are AeroDyn v15's (``BEMTUncoupled.f90``
``BEMTU_InductionWithResidual``/``inductionFactors0``, ``BEMT.f90`` ``BEMT_UnCoupledSolve``), written out in
the docstring of :mod:`harness.physics.aero.bem`; AeroDyn loops over nodes the same way. The numpy module
:mod:`harness.physics.aero.bem_reference` implements them independently (vectorised over nodes) and the
tests check that both agree.

Inputs and outputs are float64 arrays whose rows and entries are named by the module constants below
(``NODE_*`` rows of ``nodes``, ``PAR_*`` entries of ``params``, ``OUT_*`` rows of ``out``): numba freezes
module-level integers into compile-time constants, so named indexing costs nothing over literals, and plain
float64 arrays keep one compiled signature (a structured-array or namedtuple argument would be unboxed
field by field at every call). Inside the kernel the per-node values travel in the namedtuple records
:class:`Node`, :class:`PolarTable` and :class:`Switches`, which LLVM passes in registers.

Status codes of :func:`bem_kernel`: ``-1`` success, ``j >= 0`` node ``j`` (flat index) hit an angle of
attack outside its polar (that angle, wrapped, is left in ``out[OUT_ALPHA, j]``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

_EPS = float(np.finfo(float).eps)
#: AeroDyn's ``BEMT_epsilon2``: distance (rad) kept from the singular values phi = 0, +-pi/2.
EPS_PHI: float = 10.0 * math.sqrt(_EPS)
#: AeroDyn's ``VelocityIsZero`` threshold (m/s).
V_ZERO: float = 1.0e-3
#: Floor on Prandtl's factor (``BEMTU_InductionWithResidual``: F = max(F, 0.0001)).
F_MIN: float = 1.0e-4
#: AeroDyn's ``InductionLimit`` used at the removable singularities k = -1, k = 1, k' = 1.
INDUCTION_LIMIT: float = 1.0e6
#: ``BEMT_MinInduction``/``BEMT_MaxInduction``: a in [-1, 1.5], a' in [-1, 1].
A_MIN, A_MAX, AP_MIN, AP_MAX = -1.0, 1.5, -1.0, 1.0
#: ``EqualRealNos(f, 0)`` for |f| <= 1.
TINY_F: float = 4.0 * _EPS
PI = math.pi
HALF_PI = 0.5 * math.pi

#: rows of the ``nodes`` input (one column per node)
(NODE_PHI_PREV, NODE_VALID_PREV, NODE_VX, NODE_VY, NODE_R, NODE_THETA, NODE_CHORD, NODE_TIP, NODE_HUB,
 NODE_PSI, NODE_R_OVER_R) = range(11)
N_NODE_ROWS = 11
#: entries of the ``params`` input (booleans as 0/1)
(PAR_N_BLADES, PAR_CHI0, PAR_W_TSR, PAR_SKEW_FACTOR, PAR_TOL, PAR_MAX_ITER, PAR_TIP_LOSS, PAR_HUB_LOSS,
 PAR_TAN_IND, PAR_AI_DRAG, PAR_TI_DRAG, PAR_SKEW, PAR_USE_CM) = range(13)
N_PARAMS = 13
#: rows of the ``out`` output, in the field order of :class:`harness.physics.aero.bem.BEMSolution`
(OUT_PHI_STATE, OUT_VALID, OUT_PHI, OUT_ALPHA, OUT_A, OUT_AP, OUT_A_QS, OUT_F, OUT_W, OUT_CL, OUT_CD, OUT_CM,
 OUT_CX, OUT_CY, OUT_RESIDUAL) = range(15)
N_OUT_ROWS = 15


class Node(NamedTuple):
    """Constants of one node's residual: ``vx``, ``vy`` (m/s), ``vx_over_vy``, ``theta`` (rad),
    ``sigma`` = B c / (2 pi r), Prandtl constants ``tip``, ``hub``, ``fixed`` (AeroDyn's fixed inductions),
    ``special`` (a zero velocity) and ``base``, the node's first row in the polar table."""

    vx: float
    vy: float
    vx_over_vy: float
    theta: float
    sigma: float
    tip: float
    hub: float
    fixed: bool
    special: bool
    base: int


class PolarTable(NamedTuple):
    """:class:`harness.physics.aero.polars.PolarSet` as arrays: ``grid`` (rad), ``coef`` rows
    ``(c0 cl, cd, cm, c1 cl, cd, cm)`` per interval, ``n_int`` intervals per airfoil."""

    grid: np.ndarray
    coef: np.ndarray
    n_int: int


class Switches(NamedTuple):
    """AeroDyn switches of the residual (``TipLoss``, ``HubLoss``, ``TanInd``, ``AIDrag``, ``TIDrag``)."""

    tip_loss: bool
    hub_loss: bool
    tan_ind: bool
    ai_drag: bool
    ti_drag: bool


@njit(cache=True, inline="always")
def _wrap(x: float) -> float:
    return (x + PI) % (2.0 * PI) - PI


@njit(cache=True)
def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(cache=True, inline="always")
def _lookup(alpha: float, base: int, pol: PolarTable, q: int) -> float:
    """Linear interpolation of coefficient ``q`` (0 cl, 1 cd, 2 cm) at alpha (rad, wrapped)."""
    a = _wrap(alpha)
    m = np.searchsorted(pol.grid, a, side="right") - 1
    if m < 0:
        m = 0
    elif m > pol.n_int - 1:
        m = pol.n_int - 1
    row = base + m
    return pol.coef[row, q] + pol.coef[row, q + 3] * (a - pol.grid[m])


@njit(cache=True, inline="always")
def _axial_induction(k: float, F: float, momentum: bool) -> tuple[float, bool]:
    """``inductionFactors0`` axial part: ``(a, valid)`` from k (Buhl above k = 2/3; brake a = k/(k-1))."""
    if not momentum:
        return (INDUCTION_LIMIT if k - 1.0 == 0.0 else k / (k - 1.0)), k > 1.0
    if k <= 2.0 / 3.0:
        return (-INDUCTION_LIMIT if 1.0 + k == 0.0 else k / (1.0 + k)), k >= -1.0
    two_fk = 2.0 * F * k
    g1 = two_fk - (10.0 / 9.0 - F)
    g2 = two_fk - (4.0 / 3.0 - F) * F
    g3 = two_fk - (25.0 / 9.0 - 2.0 * F)
    if abs(g3) < 1e-6:
        return 1.0 - 0.5 / math.sqrt(abs(g2)), k >= -1.0
    return (g1 - math.sqrt(abs(g2))) / g3, k >= -1.0


@njit(cache=True, inline="always")
def _tangential_induction(sphi: float, cphi: float, cy: float, F: float, nd: Node) -> tuple[float, float]:
    """``inductionFactors0`` tangential part with ``TanInd``: ``(k', a')``."""
    if cphi == 0.0:
        return _sign(cy * sphi) * _sign(nd.vx) * INDUCTION_LIMIT, -1.0
    kp = nd.sigma * cy / (4.0 * F * sphi * cphi)
    if nd.vx < 0.0:
        kp = -kp
    return kp, (INDUCTION_LIMIT if 1.0 - kp == 0.0 else kp / (1.0 - kp))


@njit(cache=True)
def _residual(phi: float, nd: Node, pol: PolarTable, sw: Switches) -> tuple[float, float, float, float, bool, bool]:
    """Scalar ``BEMTU_InductionWithResidual``: returns (f, a, ap, F, valid, ok); ok is False where the
    polar does not cover alpha = phi - theta."""
    if nd.fixed:
        return 0.0, 1.0, 0.0, 1.0, True, True
    if nd.special or phi == 0.0:
        return 0.0, 0.0, 0.0, 1.0, True, True
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    alpha = phi - nd.theta
    cl = _lookup(alpha, nd.base, pol, 0)
    cd = _lookup(alpha, nd.base, pol, 1)
    if math.isnan(cl) or math.isnan(cd):
        return 0.0, 0.0, 0.0, 1.0, False, False
    cx = cl * cphi + cd * sphi if sw.ai_drag else cl * cphi
    cy = cl * sphi - cd * cphi if sw.ti_drag else cl * sphi
    asphi = abs(sphi)
    F = 1.0
    if asphi > 0.0:
        if sw.tip_loss:
            F *= (2.0 / PI) * math.acos(min(1.0, math.exp(-nd.tip / asphi)))
        if sw.hub_loss:
            F *= (2.0 / PI) * math.acos(min(1.0, math.exp(-nd.hub / asphi)))
    F = max(F, F_MIN)
    k = nd.sigma * cx / (4.0 * F * sphi * sphi)
    momentum = (phi > 0.0 and nd.vx >= 0.0) or (phi < 0.0 and nd.vx < 0.0)
    a, valid = _axial_induction(k, F, momentum)
    kp, ap = _tangential_induction(sphi, cphi, cy, F, nd) if sw.tan_ind else (0.0, 0.0)
    tang = cphi * (1.0 - kp) * nd.vx_over_vy
    if momentum:
        f = -tang if a == 1.0 else sphi / (1.0 - a) - tang
    else:
        f = sphi * (1.0 - k) - tang
    return f, a, ap, F, valid, True


@njit(cache=True)
def _region_bounds(vx: float, phi: float) -> tuple[float, float, float, float, float, float]:
    """``GetSolveRegionOrdering``: ``(lo0, up0, lo1, up1, lo2, up2)`` of the three test regions."""
    e = EPS_PHI
    near0 = -PI / 4.0 < phi < PI / 4.0
    if vx > 0.0:
        if near0:
            return e, HALF_PI - e, -PI / 4.0, -e, HALF_PI + e, PI - e
        return e, HALF_PI - e, HALF_PI + e, PI - e, -PI / 4.0, -e
    if near0:
        return -e, -HALF_PI + e, PI / 4.0, e, -HALF_PI - e, -PI + e
    return -e, -HALF_PI + e, -HALF_PI - e, -PI + e, PI / 4.0, e


@njit(cache=True)
def _chandrupatla(l: float, u: float, f1: float, f2: float, v1: bool, v2: bool, nd: Node, pol: PolarTable,
                  sw: Switches, tol: float, max_iter: int) -> tuple[float, bool, int, bool]:
    """Chandrupatla's bracketing root finder on [l, u] (Chandrupatla, Adv. Eng. Softw. 28, 1997): inverse
    quadratic interpolation when the last three points allow it, bisection otherwise. Returns
    ``(x, valid(x), n_eval, ok)``; when ok is False, ``x`` is the phi whose alpha the polar misses."""
    a, fa, va = u, f2, v2
    b, fb, vb = l, f1, v1
    c, fc = a, fa
    t = 0.5
    if abs(fa) < abs(fb):
        xm, fm, vm = a, fa, va
    else:
        xm, fm, vm = b, fb, vb
    it = 0
    while abs(fm) >= tol and it < max_iter:
        xt = a + t * (b - a)
        ft, _, _, _, vt, okt = _residual(xt, nd, pol, sw)
        it += 1
        if not okt:
            return xt, False, it, False
        if _sign(ft) == _sign(fa):
            c, fc = a, fa
        else:
            c, fc = b, fb
            b, fb, vb = a, fa, va
        a, fa, va = xt, ft, vt
        if abs(fa) < abs(fb):
            xm, fm, vm = a, fa, va
        else:
            xm, fm, vm = b, fb, vb
        tlim = (2.0 * _EPS * abs(xm) + 1e-300) / abs(b - c)
        if abs(fm) < tol or tlim > 0.5:
            break
        xi = (a - b) / (c - b)
        ph = (fa - fb) / (fc - fb)
        t = 0.5
        if ph * ph < xi and (1.0 - ph) ** 2 < 1.0 - xi:
            tq = fa / (fb - fa) * fc / (fb - fc) + (c - a) / (b - a) * fa / (fc - fa) * fb / (fc - fb)
            if math.isfinite(tq):
                t = tq
        t = min(1.0 - tlim, max(tlim, t))
    return xm, vm, it, True


@njit(cache=True)
def _endpoint_root(l: float, u: float, f1: float, f2: float, v1: bool, v2: bool, tol: float) -> float:
    """AeroDyn's end-point tests of a region: the end point that already solves the residual, else NaN."""
    if abs(f1) <= TINY_F and abs(f2) <= TINY_F and v1 and v2:
        return l if l > 0.0 else u
    if abs(f1) < tol:
        if abs(f2) < abs(f1) and v2:
            return u
        if v1:
            return l
    elif abs(f2) < tol and v2:
        return u
    return math.nan


@njit(cache=True)
def _solve_node(phi_in: float, valid_in: bool, nd: Node, pol: PolarTable, sw: Switches, tol: float,
                max_iter: int) -> tuple[float, bool, int, bool]:
    """Scalar ``BEMT_UnCoupledSolve``: returns (phi, valid, n_eval, ok); when ok is False, phi is the
    inflow angle whose angle of attack the polar does not cover."""
    if abs(nd.vx) < V_ZERO:
        return 0.0, True, 0, True
    if abs(nd.vy) < V_ZERO:
        return (HALF_PI if nd.vx > 0.0 else -HALF_PI), True, 0, True
    n_eval = 0
    f_in = 0.0
    in_valid = False
    if valid_in and phi_in != 0.0 and abs(phi_in) != HALF_PI:   # warm start
        f_in, _, _, _, v_in, ok = _residual(phi_in, nd, pol, sw)
        n_eval += 1
        if not ok:
            return phi_in, False, n_eval, False
        in_valid = v_in
        if abs(f_in) < tol and v_in:
            return phi_in, True, n_eval, True
    bounds = _region_bounds(nd.vx, phi_in)
    for i in range(3):
        l, u = bounds[2 * i], bounds[2 * i + 1]
        f1, _, _, _, v1, ok1 = _residual(l, nd, pol, sw)
        if not ok1:
            return l, False, n_eval + 1, False
        f2, _, _, _, v2, ok2 = _residual(u, nd, pol, sw)
        n_eval += 2
        if not ok2:
            return u, False, n_eval, False
        at_end = _endpoint_root(l, u, f1, f2, v1, v2, tol)
        if not math.isnan(at_end):
            return at_end, True, n_eval, True
        if _sign(f1) == _sign(f2):
            continue
        if in_valid and ((l < phi_in < u) or (u < phi_in < l)):   # narrow the bracket by the warm start
            if _sign(f1) != _sign(f_in):
                u, f2, v2 = phi_in, f_in, True
            else:
                l, f1, v1 = phi_in, f_in, True
        x, vx_, ne, okc = _chandrupatla(l, u, f1, f2, v1, v2, nd, pol, sw, tol, max_iter)
        n_eval += ne
        if not okc:
            return x, False, n_eval, False
        if vx_:
            return x, True, n_eval, True
    return math.atan2(nd.vx, nd.vy), False, n_eval, True


@njit(cache=True, inline="always")
def _node(nodes: np.ndarray, j: int, base: int, n_blades: float, sw: Switches) -> Node:
    """The residual constants of node ``j``."""
    vx = nodes[NODE_VX, j]
    vy = nodes[NODE_VY, j]
    tip = nodes[NODE_TIP, j]
    hub = nodes[NODE_HUB, j]
    fixed = (sw.tip_loss and tip == 0.0) or (sw.hub_loss and hub == 0.0)
    special = abs(vx) < V_ZERO or abs(vy) < V_ZERO
    sigma = n_blades * nodes[NODE_CHORD, j] / (2.0 * PI * nodes[NODE_R, j])
    vxy = vx / vy if vy != 0.0 else math.copysign(math.inf, vx)
    return Node(vx, vy, vxy, nodes[NODE_THETA, j], sigma, tip, hub, fixed, special, base)


@njit(cache=True, inline="always")
def _skewed_wake(a: float, chi0: float, skew_factor: float, r_over_r: float, psi: float) -> float:
    """``ApplySkewedWakeCorrection`` (Pitt/Peters): a (1 + K tan(chi/2) (r/R) sin(psi)),
    chi = (0.6 a + 1) chi0, tan(chi/2) -> sign(chi) beyond |chi| = pi/2."""
    chi = _wrap((0.6 * a + 1.0) * chi0)
    th = _sign(chi) if abs(chi) > HALF_PI else math.tan(0.5 * chi)
    return a * (1.0 + skew_factor * th * r_over_r * math.sin(psi))


@njit(cache=True, inline="always")
def _finish_node(nodes: np.ndarray, j: int, phs: float, val: bool, nd: Node, pol: PolarTable, sw: Switches,
                 params: np.ndarray, use_cm: bool, out: np.ndarray) -> bool:
    """Inductions at the solution (zeroed if invalid, else limited), skew correction, low-TSR fade, final
    inflow angle and coefficients of node ``j`` into ``out[:, j]``; False if the polar misses alpha."""
    f, a, ap, F, vres, ok = _residual(phs, nd, pol, sw)
    if not ok:
        out[OUT_ALPHA, j] = _wrap(phs - nd.theta)
        return False
    if val and vres:
        a = min(max(a, A_MIN), A_MAX)
        ap = min(max(ap, AP_MIN), AP_MAX)
    else:
        a = 0.0
        ap = 0.0
    a_qs = a
    if params[PAR_SKEW] != 0.0 and not nd.fixed:
        a = _skewed_wake(a, params[PAR_CHI0], params[PAR_SKEW_FACTOR], nodes[NODE_R_OVER_R, j], nodes[NODE_PSI, j])
    w_tsr = params[PAR_W_TSR]
    a *= w_tsr
    ap *= w_tsr
    ux = nd.vx * (1.0 - a)
    uy = nd.vy * (1.0 + ap)
    ph = 0.0 if (ux == 0.0 and uy == 0.0) else math.atan2(ux, uy)
    alpha = _wrap(ph - nd.theta)
    out[OUT_ALPHA, j] = alpha
    cl = _lookup(alpha, nd.base, pol, 0)
    cd = _lookup(alpha, nd.base, pol, 1)
    cm = _lookup(alpha, nd.base, pol, 2) if use_cm else 0.0
    if math.isnan(cl) or math.isnan(cd) or math.isnan(cm):
        return False
    sp, cp = math.sin(ph), math.cos(ph)
    out[OUT_PHI_STATE, j] = phs
    out[OUT_VALID, j] = 1.0 if val else 0.0
    out[OUT_PHI, j] = ph
    out[OUT_A, j] = a
    out[OUT_AP, j] = ap
    out[OUT_A_QS, j] = a_qs
    out[OUT_F, j] = F
    out[OUT_W, j] = math.hypot(ux, uy)
    out[OUT_CL, j] = cl
    out[OUT_CD, j] = cd
    out[OUT_CM, j] = cm
    out[OUT_CX, j] = cl * cp + cd * sp
    out[OUT_CY, j] = cl * sp - cd * cp
    out[OUT_RESIDUAL, j] = f
    return True


@njit(cache=True)
def bem_kernel(nodes: np.ndarray, base: np.ndarray, grid: np.ndarray, coef: np.ndarray, params: np.ndarray,
               out: np.ndarray) -> tuple[int, int]:
    """Solve and post-process every node.

    ``nodes`` (:data:`N_NODE_ROWS`, n) holds the ``NODE_*`` rows, ``params`` (:data:`N_PARAMS`,) the
    ``PAR_*`` values, ``base`` (n,) the flat polar-table offsets, ``grid``/``coef`` the polar table.
    ``out`` (:data:`N_OUT_ROWS`, n) receives the ``OUT_*`` rows. Returns (status, n_eval_max): status -1 on
    success, else the failing node.
    """
    sw = Switches(params[PAR_TIP_LOSS] != 0.0, params[PAR_HUB_LOSS] != 0.0, params[PAR_TAN_IND] != 0.0,
                  params[PAR_AI_DRAG] != 0.0, params[PAR_TI_DRAG] != 0.0)
    pol = PolarTable(grid, coef, grid.size - 1)
    tol = params[PAR_TOL]
    max_iter = int(params[PAR_MAX_ITER])
    use_cm = params[PAR_USE_CM] != 0.0
    n_eval_max = 0
    for j in range(nodes.shape[1]):
        nd = _node(nodes, j, base[j], params[PAR_N_BLADES], sw)
        phs, val, ne, ok = _solve_node(nodes[NODE_PHI_PREV, j], nodes[NODE_VALID_PREV, j] != 0.0, nd, pol, sw,
                                       tol, max_iter)
        if not ok:
            out[OUT_ALPHA, j] = _wrap(phs - nd.theta)
            return j, n_eval_max
        n_eval_max = max(n_eval_max, ne)
        if not _finish_node(nodes, j, phs, val, nd, pol, sw, params, use_cm, out):
            return j, n_eval_max
    return -1, n_eval_max
