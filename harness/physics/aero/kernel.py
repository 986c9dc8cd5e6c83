"""Numba-compiled per-node version of :func:`harness.physics.aero.bem.bem_solve` (same algorithm).

The numpy implementation in :mod:`harness.physics.aero.bem` is the reference: it is vectorised over
nodes but pays numpy's per-call overhead (~90 us per residual evaluation of 57 nodes).  This
module evaluates the identical equations node by node in compiled code (AeroDyn itself loops
over nodes the same way in ``UpdatePhi``/``BEMT_UnCoupledSolve``).  The formulas and the
region/bracketing logic are documented in :mod:`harness.physics.aero.bem`; tests check that both
implementations agree.  Status codes: ``-1`` success, ``j >= 0`` node ``j`` (flat index) hit
an angle of attack outside its polar.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_EPS = float(np.finfo(float).eps)
EPS_PHI = 10.0 * math.sqrt(_EPS)
V_ZERO = 1.0e-3
F_MIN = 1.0e-4
IND_LIMIT = 1.0e6
TINY_F = 4.0 * _EPS
PI = math.pi
HALF_PI = 0.5 * math.pi


@njit(cache=True, inline="always")
def _wrap(x: float) -> float:
    return (x + PI) % (2.0 * PI) - PI


@njit(cache=True, inline="always")
def _lookup(alpha: float, base: int, grid, coef, n_int: int, q: int) -> float:
    """Linear interpolation of coefficient ``q`` (0 cl, 1 cd, 2 cm) at alpha (rad, wrapped)."""
    a = _wrap(alpha)
    m = np.searchsorted(grid, a, side="right") - 1
    if m < 0:
        m = 0
    elif m > n_int - 1:
        m = n_int - 1
    row = base + m
    return coef[row, q] + coef[row, q + 3] * (a - grid[m])


@njit(cache=True)
def _residual(
    phi,
    vx,
    vx_over_vy,
    theta,
    sigma,
    tip,
    hub,
    fixed,
    special,
    base,
    grid,
    coef,
    n_int,
    tip_loss,
    hub_loss,
    tan_ind,
    ai_drag,
    ti_drag,
):
    """Scalar ``BEMTU_InductionWithResidual``/``inductionFactors0``: returns (f, a, ap, F, valid, ok)."""
    if fixed:
        return 0.0, 1.0, 0.0, 1.0, True, True
    if special or phi == 0.0:
        return 0.0, 0.0, 0.0, 1.0, True, True
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    alpha = phi - theta
    cl = _lookup(alpha, base, grid, coef, n_int, 0)
    cd = _lookup(alpha, base, grid, coef, n_int, 1)
    if math.isnan(cl) or math.isnan(cd):
        return 0.0, 0.0, 0.0, 1.0, False, False
    cx = cl * cphi + cd * sphi if ai_drag else cl * cphi
    cy = cl * sphi - cd * cphi if ti_drag else cl * sphi
    asphi = abs(sphi)
    F = 1.0
    if asphi > 0.0:
        if tip_loss:
            F *= (2.0 / PI) * math.acos(min(1.0, math.exp(-tip / asphi)))
        if hub_loss:
            F *= (2.0 / PI) * math.acos(min(1.0, math.exp(-hub / asphi)))
    F = max(F, F_MIN)
    k = sigma * cx / (4.0 * F * sphi * sphi)
    momentum = (phi > 0.0 and vx >= 0.0) or (phi < 0.0 and vx < 0.0)
    if momentum:
        valid = k >= -1.0
        if k <= 2.0 / 3.0:
            a = -IND_LIMIT if 1.0 + k == 0.0 else k / (1.0 + k)
        else:
            two_fk = 2.0 * F * k
            g1 = two_fk - (10.0 / 9.0 - F)
            g2 = two_fk - (4.0 / 3.0 - F) * F
            g3 = two_fk - (25.0 / 9.0 - 2.0 * F)
            if abs(g3) < 1e-6:
                a = 1.0 - 0.5 / math.sqrt(abs(g2))
            else:
                a = (g1 - math.sqrt(abs(g2))) / g3
    else:
        valid = k > 1.0
        a = IND_LIMIT if k - 1.0 == 0.0 else k / (k - 1.0)
    kp = 0.0
    ap = 0.0
    if tan_ind:
        if cphi == 0.0:
            ap = -1.0
            s = 1.0 if cy * sphi > 0.0 else (-1.0 if cy * sphi < 0.0 else 0.0)
            sv = 1.0 if vx > 0.0 else (-1.0 if vx < 0.0 else 0.0)
            kp = s * sv * IND_LIMIT
        else:
            kp = sigma * cy / (4.0 * F * sphi * cphi)
            if vx < 0.0:
                kp = -kp
            ap = IND_LIMIT if 1.0 - kp == 0.0 else kp / (1.0 - kp)
    tang = cphi * (1.0 - kp) * vx_over_vy
    if momentum:
        f = -tang if a == 1.0 else sphi / (1.0 - a) - tang
    else:
        f = sphi * (1.0 - k) - tang
    return f, a, ap, F, valid, True


@njit(cache=True)
def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(cache=True)
def _solve_node(
    phi_in,
    valid_in,
    vx,
    vy,
    vx_over_vy,
    theta,
    sigma,
    tip,
    hub,
    fixed,
    special,
    base,
    grid,
    coef,
    n_int,
    tip_loss,
    hub_loss,
    tan_ind,
    ai_drag,
    ti_drag,
    tol,
    max_iter,
):
    """Scalar ``BEMT_UnCoupledSolve``: returns (phi, valid, n_eval, ok)."""
    if abs(vx) < V_ZERO:
        return 0.0, True, 0, True
    if abs(vy) < V_ZERO:
        return (HALF_PI if vx > 0.0 else -HALF_PI), True, 0, True
    n_eval = 0
    phi = phi_in
    f_in = 0.0
    in_valid = False
    if valid_in and phi != 0.0 and abs(phi) != HALF_PI:
        f_in, a_, ap_, F_, v_, ok = _residual(
            phi,
            vx,
            vx_over_vy,
            theta,
            sigma,
            tip,
            hub,
            fixed,
            special,
            base,
            grid,
            coef,
            n_int,
            tip_loss,
            hub_loss,
            tan_ind,
            ai_drag,
            ti_drag,
        )
        n_eval += 1
        if not ok:
            return phi, False, n_eval, False
        in_valid = v_
        if abs(f_in) < tol and v_:
            return phi, True, n_eval, True
    e = EPS_PHI
    near0 = -PI / 4.0 < phi < PI / 4.0
    lo = np.empty(3)
    up = np.empty(3)
    if vx > 0.0:
        lo[0], up[0] = e, HALF_PI - e
        if near0:
            lo[1], up[1], lo[2], up[2] = -PI / 4.0, -e, HALF_PI + e, PI - e
        else:
            lo[2], up[2], lo[1], up[1] = -PI / 4.0, -e, HALF_PI + e, PI - e
    else:
        lo[0], up[0] = -e, -HALF_PI + e
        if near0:
            lo[1], up[1], lo[2], up[2] = PI / 4.0, e, -HALF_PI - e, -PI + e
        else:
            lo[2], up[2], lo[1], up[1] = PI / 4.0, e, -HALF_PI - e, -PI + e
    for i in range(3):
        l, u = lo[i], up[i]
        f1, _, _, _, v1, ok1 = _residual(
            l,
            vx,
            vx_over_vy,
            theta,
            sigma,
            tip,
            hub,
            fixed,
            special,
            base,
            grid,
            coef,
            n_int,
            tip_loss,
            hub_loss,
            tan_ind,
            ai_drag,
            ti_drag,
        )
        f2, _, _, _, v2, ok2 = _residual(
            u,
            vx,
            vx_over_vy,
            theta,
            sigma,
            tip,
            hub,
            fixed,
            special,
            base,
            grid,
            coef,
            n_int,
            tip_loss,
            hub_loss,
            tan_ind,
            ai_drag,
            ti_drag,
        )
        n_eval += 2
        if not (ok1 and ok2):
            return phi, False, n_eval, False
        if abs(f1) <= TINY_F and abs(f2) <= TINY_F and v1 and v2:
            return (l if l > 0.0 else u), True, n_eval, True
        if abs(f1) < tol:
            if abs(f2) < abs(f1) and v2:
                return u, True, n_eval, True
            if v1:
                return l, True, n_eval, True
        elif abs(f2) < tol and v2:
            return u, True, n_eval, True
        if _sign(f1) == _sign(f2):
            continue
        if in_valid and ((l < phi_in < u) or (u < phi_in < l)):
            if _sign(f1) != _sign(f_in):
                u, f2, v2 = phi_in, f_in, True
            else:
                l, f1, v1 = phi_in, f_in, True
        # Chandrupatla on [l, u]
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
            ft, _, _, _, vt, okt = _residual(
                xt,
                vx,
                vx_over_vy,
                theta,
                sigma,
                tip,
                hub,
                fixed,
                special,
                base,
                grid,
                coef,
                n_int,
                tip_loss,
                hub_loss,
                tan_ind,
                ai_drag,
                ti_drag,
            )
            n_eval += 1
            it += 1
            if not okt:
                return phi, False, n_eval, False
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
        if vm:
            return xm, True, n_eval, True
    return math.atan2(vx, vy), False, n_eval, True


#: rows of the ``nodes`` input of :func:`bem_kernel`
NODE_ROWS = ("phi_prev", "valid_prev", "vx", "vy", "r", "theta", "chord", "tip", "hub", "psi", "r_over_R")
#: entries of the ``params`` input of :func:`bem_kernel`
PARAMS = (
    "n_blades",
    "chi0",
    "w_tsr",
    "skew_factor",
    "tol",
    "max_iter",
    "tip_loss",
    "hub_loss",
    "tan_ind",
    "ai_drag",
    "ti_drag",
    "skew",
    "use_cm",
)


@njit(cache=True)
def bem_kernel(nodes, base, grid, coef, params, out):
    """Solve and post-process every node.

    ``nodes`` (11, n) holds the rows :data:`NODE_ROWS`, ``params`` the values :data:`PARAMS`
    (booleans as 0/1), ``base`` (n,) the flat polar-table offsets.  ``out`` (15, n) receives the
    rows of ``BEMSolution`` (phi_state, valid, phi, alpha, a, ap, a_qs, F, w, cl, cd, cm, cx, cy,
    residual).  Returns (status, n_eval_max): status -1 on success, else the failing node.
    """
    n_blades = params[0]
    chi0 = params[1]
    w_tsr = params[2]
    skew_factor = params[3]
    tol = params[4]
    max_iter = int(params[5])
    tip_loss = params[6] != 0.0
    hub_loss = params[7] != 0.0
    tan_ind = params[8] != 0.0
    ai_drag = params[9] != 0.0
    ti_drag = params[10] != 0.0
    skew = params[11] != 0.0
    use_cm = params[12] != 0.0
    n_int = grid.size - 1
    n = nodes.shape[1]
    n_eval_max = 0
    for j in range(n):
        vx = nodes[2, j]
        vy = nodes[3, j]
        r = nodes[4, j]
        theta = nodes[5, j]
        tip = nodes[7, j]
        hub = nodes[8, j]
        bj = base[j]
        fixed = (tip_loss and tip == 0.0) or (hub_loss and hub == 0.0)
        special = abs(vx) < V_ZERO or abs(vy) < V_ZERO
        sigma = n_blades * nodes[6, j] / (2.0 * PI * r)
        vxy = vx / vy if vy != 0.0 else math.copysign(math.inf, vx)
        phs, val, ne, ok = _solve_node(
            nodes[0, j],
            nodes[1, j] != 0.0,
            vx,
            vy,
            vxy,
            theta,
            sigma,
            tip,
            hub,
            fixed,
            special,
            bj,
            grid,
            coef,
            n_int,
            tip_loss,
            hub_loss,
            tan_ind,
            ai_drag,
            ti_drag,
            tol,
            max_iter,
        )
        if not ok:
            return j, n_eval_max
        n_eval_max = max(n_eval_max, ne)
        f, a, ap, F, vres, ok = _residual(
            phs,
            vx,
            vxy,
            theta,
            sigma,
            tip,
            hub,
            fixed,
            special,
            bj,
            grid,
            coef,
            n_int,
            tip_loss,
            hub_loss,
            tan_ind,
            ai_drag,
            ti_drag,
        )
        if not ok:
            return j, n_eval_max
        if val and vres:
            a = min(max(a, -1.0), 1.5)
            ap = min(max(ap, -1.0), 1.0)
        else:
            a = 0.0
            ap = 0.0
        a_qs = a
        if skew and not fixed:
            chi = _wrap((0.6 * a + 1.0) * chi0)
            th = (
                (1.0 if chi > 0 else (-1.0 if chi < 0 else 0.0))
                if abs(chi) > HALF_PI
                else math.tan(0.5 * chi)
            )
            a = a * (1.0 + skew_factor * th * nodes[10, j] * math.sin(nodes[9, j]))
        a *= w_tsr
        ap *= w_tsr
        ux = vx * (1.0 - a)
        uy = vy * (1.0 + ap)
        ph = 0.0 if (ux == 0.0 and uy == 0.0) else math.atan2(ux, uy)
        alpha = _wrap(ph - theta)
        cl = _lookup(alpha, bj, grid, coef, n_int, 0)
        cd = _lookup(alpha, bj, grid, coef, n_int, 1)
        cm = _lookup(alpha, bj, grid, coef, n_int, 2) if use_cm else 0.0
        if math.isnan(cl) or math.isnan(cd) or math.isnan(cm):
            return j, n_eval_max
        sp, cp = math.sin(ph), math.cos(ph)
        out[0, j] = phs
        out[1, j] = 1.0 if val else 0.0
        out[2, j] = ph
        out[3, j] = alpha
        out[4, j] = a
        out[5, j] = ap
        out[6, j] = a_qs
        out[7, j] = F
        out[8, j] = math.hypot(ux, uy)
        out[9, j] = cl
        out[10, j] = cd
        out[11, j] = cm
        out[12, j] = cl * cp + cd * sp
        out[13, j] = cl * sp - cd * cp
        out[14, j] = f
    return -1, n_eval_max
