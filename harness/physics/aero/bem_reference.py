"""Independent numpy implementation of the BEM solve: the tests' oracle for the compiled kernel.

Simulations never run this module: they use :func:`harness.physics.aero.bem.bem_solve` (the numba kernel
:mod:`harness.physics.aero.kernel`). This is a second, readable implementation of the same AeroDyn v15
routines (equations in the docstring of :mod:`harness.physics.aero.bem`), vectorised over nodes instead of
looping over them (about 10 times slower per rotor evaluation), with the bracketing done by a vectorised
Chandrupatla method: the tests check that both agree on random inflow, and test its pieces
(:func:`axial_induction`, :func:`residual`, :func:`skew_correction`) against closed forms.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero.bem import (
    BEMOptions,
    BEMSolution,
    Stations,
    check_node_inputs,
    low_tsr_weight,
    node_where,
    polar_coverage_error,
)
from harness.physics.aero.kernel import (
    A_MAX,
    A_MIN,
    AP_MAX,
    AP_MIN,
    EPS_PHI,
    F_MIN,
    INDUCTION_LIMIT,
    TINY_F,
    V_ZERO,
)
from harness.physics.aero.polars import PolarSet, wrap_angle

__all__ = [
    "Induction",
    "PhiSolution",
    "axial_induction",
    "bem_solve_reference",
    "residual",
    "skew_correction",
    "solve_phi",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
A_LIMITS: tuple[float, float] = (A_MIN, A_MAX)
AP_LIMITS: tuple[float, float] = (AP_MIN, AP_MAX)


class Induction(NamedTuple):
    """Residual and induction factors at a given phi (arrays of the node shape)."""

    f: FloatArray  # residual (-)
    a: FloatArray  # axial induction (-)
    ap: FloatArray  # tangential induction (-)
    k: FloatArray
    kp: FloatArray
    F: FloatArray  # Prandtl factor (-)
    valid: BoolArray  # False where k < -1 (momentum) or k <= 1 (brake): not a BEM solution


class PhiSolution(NamedTuple):
    """Result of :func:`solve_phi`: ``phi`` (rad), ``valid`` (AeroDyn's ``ValidPhi``), ``n_eval``
    (number of vectorised residual evaluations)."""

    phi: FloatArray
    valid: BoolArray
    n_eval: int


class _Ctx:
    """Per-call constants of the residual, flattened to 1-D (or (n, 1) for endpoint batches)."""

    def __init__(self, vx: FloatArray, vy: FloatArray, r: FloatArray, theta: FloatArray, st: Stations,
                 polars: PolarSet, opts: BEMOptions, shape: tuple[int, ...]) -> None:
        self.shape = shape
        self.vx, self.vy, self.theta, self.r = vx, vy, theta, r
        self.sigma = st.n_blades * st.chord.reshape(-1) / (2.0 * np.pi * r)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.vx_over_vy = vx / vy
        self.tip = st.tip_const.reshape(-1)
        self.hub = st.hub_const.reshape(-1)
        self.base = polars.row_base(st.af_index.reshape(-1))
        self.af = st.af_index.reshape(-1)
        self.fixed = np.zeros(vx.shape, dtype=bool)
        if opts.tip_loss:
            self.fixed |= self.tip == 0.0
        if opts.hub_loss:
            self.fixed |= self.hub == 0.0
        self.special = (np.abs(vx) < V_ZERO) | (np.abs(vy) < V_ZERO)
        self.span_row = st.span
        self.polars, self.opts = polars, opts

    def column(self) -> _Ctx:
        """View with every per-node array as a column (n, 1), to broadcast against (n, m) phi."""
        new = object.__new__(_Ctx)
        new.__dict__.update(self.__dict__)
        for name in ("vx", "vy", "theta", "sigma", "vx_over_vy", "tip", "hub", "base", "fixed", "special"):
            setattr(new, name, getattr(self, name)[:, None])
        return new

    def where(self, flat: int) -> str:
        """Blade/node label of flat node index ``flat``."""
        return node_where(flat, self.shape, self.span_row)


def _coverage_error(ctx: _Ctx, alpha: FloatArray, bad: BoolArray) -> Exception:
    flat_bad = np.argwhere(bad)[0]
    node = int(flat_bad[0])
    return polar_coverage_error(ctx.where(node), float(alpha[tuple(flat_bad)]), int(ctx.af[node]), ctx.polars)


def _residual(phi: FloatArray, c: _Ctx) -> Induction:
    """Vectorised ``BEMTU_InductionWithResidual`` + ``inductionFactors0`` (see module docstring)."""
    opts = c.opts
    sphi = np.sin(phi)
    cphi = np.cos(phi)
    alpha = phi - c.theta
    cl, cd, _ = c.polars.lookup(None, alpha, base=c.base)
    bad = np.isnan(cl) | np.isnan(cd)
    if bad.any():
        raise _coverage_error(c, alpha, bad)
    cx = cl * cphi + cd * sphi if opts.ai_drag else cl * cphi
    cy = cl * sphi - cd * cphi if opts.ti_drag else cl * sphi
    asphi = np.abs(sphi)
    F = np.ones_like(phi)
    nz = asphi > 0.0
    if opts.tip_loss:
        F = np.where(nz, (2.0 / np.pi) * np.arccos(np.minimum(1.0, np.exp(-c.tip / asphi))), F)
    if opts.hub_loss:
        F = F * np.where(nz, (2.0 / np.pi) * np.arccos(np.minimum(1.0, np.exp(-c.hub / asphi))), 1.0)
    F = np.maximum(F, F_MIN)
    k = c.sigma * cx / (4.0 * F * sphi * sphi)
    momentum = ((phi > 0.0) & (c.vx >= 0.0)) | ((phi < 0.0) & (c.vx < 0.0))
    a, valid = axial_induction(k, F, momentum)
    if opts.tan_ind:
        c_zero = cphi == 0.0
        kp = c.sigma * cy / (4.0 * F * sphi * np.where(c_zero, 1.0, cphi))
        kp = np.where(c.vx < 0.0, -kp, kp)
        omk = 1.0 - kp
        ap = np.where(omk == 0.0, INDUCTION_LIMIT, kp / np.where(omk == 0.0, 1.0, omk))
        if c_zero.any():
            ap = np.where(c_zero, -1.0, ap)
            kp = np.where(c_zero, np.sign(cy * sphi) * np.sign(c.vx) * INDUCTION_LIMIT, kp)
    else:
        kp = np.zeros_like(phi)
        ap = np.zeros_like(phi)
    tang = cphi * (1.0 - kp) * c.vx_over_vy
    a_is_one = a == 1.0
    f_mom = np.where(a_is_one, -tang, sphi / np.where(a_is_one, 0.5, 1.0 - a) - tang)
    f = np.where(momentum, f_mom, sphi * (1.0 - k) - tang)
    # special cases (fixed inductions at hub/tip node; phi = 0 or a zero velocity)
    zero = c.special | (phi == 0.0)
    fix = c.fixed
    if zero.any() or fix.any():
        both = zero | fix
        f = np.where(both, 0.0, f)
        a = np.where(fix, 1.0, np.where(zero, 0.0, a))
        ap = np.where(both, 0.0, ap)
        k = np.where(both, 0.0, k)
        kp = np.where(both, 0.0, kp)
        F = np.where(both, 1.0, F)
        valid = valid | both
    return Induction(f, a, ap, k, kp, F, valid)


def axial_induction(k: ArrayLike, F: ArrayLike, momentum: ArrayLike = True) -> tuple[FloatArray, BoolArray]:
    """Axial induction from Ning's k = sigma' cn / (4 F sin^2 phi) (``inductionFactors0``).

    Momentum region: a = k / (1 + k) for k <= 2/3 (a <= 0.4), Buhl's empirical correction above
    (continuous with momentum theory at k = 2/3 for every F); propeller brake a = k / (k - 1).
    Returns ``(a, valid)``; valid is False for k < -1 (momentum) or k <= 1 (brake).
    """
    k = np.asarray(k, dtype=float)
    F = np.asarray(F, dtype=float)
    momentum = np.asarray(momentum, dtype=bool)
    with np.errstate(all="ignore"):
        one_pk = 1.0 + k
        a_mom = np.where(one_pk == 0.0, -INDUCTION_LIMIT, k / np.where(one_pk == 0.0, 1.0, one_pk))
        two_fk = 2.0 * F * k
        g1 = two_fk - (10.0 / 9.0 - F)
        g2 = two_fk - (4.0 / 3.0 - F) * F
        g3 = two_fk - (25.0 / 9.0 - 2.0 * F)
        small_g3 = np.abs(g3) < 1e-6
        a_buhl = np.where(small_g3, 1.0 - 0.5 / np.sqrt(np.abs(g2)),
                          (g1 - np.sqrt(np.abs(g2))) / np.where(small_g3, 1.0, g3))
        a_mom = np.where(k <= 2.0 / 3.0, a_mom, a_buhl)
        km1 = k - 1.0
        a_brk = np.where(km1 == 0.0, INDUCTION_LIMIT, k / np.where(km1 == 0.0, 1.0, km1))
    a = np.where(momentum, a_mom, a_brk)
    valid = np.where(momentum, k >= -1.0, k > 1.0)
    return a, valid


def _chandrupatla(fun: Callable[[FloatArray], tuple[FloatArray, BoolArray]], x1: FloatArray, x2: FloatArray,
                  f1: FloatArray, f2: FloatArray, v1: BoolArray, v2: BoolArray, todo: BoolArray, tol: float,
                  max_iter: int) -> tuple[FloatArray, FloatArray, BoolArray, int]:
    """Vectorised Chandrupatla bracketing root finder (Chandrupatla, Adv. Eng. Softw. 28, 1997).

    Inverse quadratic interpolation when the last three points allow it, bisection otherwise;
    converged where |f| < tol or the bracket is at machine precision.  ``fun(x)`` evaluates all
    nodes and returns ``(f, valid)``; entries with ``todo`` False are left untouched.
    Returns ``(x, f(x), valid(x), evaluations)``.
    """
    a, fa, va = x2.copy(), f2.copy(), v2.copy()  # newest point
    b, fb, vb = x1.copy(), f1.copy(), v1.copy()  # bracket partner
    c, fc = a.copy(), fa.copy()
    t = np.full(a.shape, 0.5)
    active = todo.copy()
    xm = np.where(np.abs(fa) < np.abs(fb), a, b)
    fm = np.where(np.abs(fa) < np.abs(fb), fa, fb)
    vm = np.where(np.abs(fa) < np.abs(fb), va, vb)
    active &= ~(np.abs(fm) < tol)
    n_eval = 0
    eps = np.finfo(float).eps
    while active.any() and n_eval < max_iter:
        xt = a + t * (b - a)
        ft, vt = fun(np.where(active, xt, xm))
        n_eval += 1
        same = np.sign(ft) == np.sign(fa)
        c = np.where(active, np.where(same, a, b), c)
        fc = np.where(active, np.where(same, fa, fb), fc)
        nb = np.where(same, b, a)
        nfb = np.where(same, fb, fa)
        nvb = np.where(same, vb, va)
        b = np.where(active, nb, b)
        fb = np.where(active, nfb, fb)
        vb = np.where(active, nvb, vb)
        a = np.where(active, xt, a)
        fa = np.where(active, ft, fa)
        va = np.where(active, vt, va)
        use_a = np.abs(fa) < np.abs(fb)
        xm = np.where(active, np.where(use_a, a, b), xm)
        fm = np.where(active, np.where(use_a, fa, fb), fm)
        vm = np.where(active, np.where(use_a, va, vb), vm)
        with np.errstate(divide="ignore", invalid="ignore"):
            tlim = (2.0 * eps * np.abs(xm) + 1e-300) / np.abs(b - c)
            active &= ~((np.abs(fm) < tol) | (tlim > 0.5))
            if not active.any():
                break
            xi = (a - b) / (c - b)
            ph = (fa - fb) / (fc - fb)
            iqi = (ph * ph < xi) & ((1.0 - ph) ** 2 < 1.0 - xi)
            t_iqi = fa / (fb - fa) * fc / (fb - fc) + (c - a) / (b - a) * fa / (fc - fa) * fb / (fc - fb)
        t = np.where(iqi & np.isfinite(t_iqi), t_iqi, 0.5)
        t = np.clip(t, tlim, 1.0 - tlim)
    return xm, fm, vm, n_eval


def _region_bounds(vx: FloatArray, phi_in: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``GetSolveRegionOrdering``: (n, 3) lower and upper bounds of the three test regions."""
    e = EPS_PHI
    pi, h = np.pi, np.pi / 2.0
    near0 = (phi_in < pi / 4.0) & (phi_in > -pi / 4.0)
    pos = vx > 0.0
    lo = np.empty(vx.shape + (3,))
    up = np.empty(vx.shape + (3,))
    # Vx > 0
    lo_p = np.stack(
        [np.full(vx.shape, e), np.where(near0, -pi / 4.0, h + e), np.where(near0, h + e, -pi / 4.0)], -1
    )
    up_p = np.stack([np.full(vx.shape, h - e), np.where(near0, -e, pi - e), np.where(near0, pi - e, -e)], -1)
    # Vx <= 0 (AeroDyn's mirrored ordering, bounds kept in its lower/upper order)
    lo_n = np.stack(
        [np.full(vx.shape, -e), np.where(near0, pi / 4.0, -h - e), np.where(near0, -h - e, pi / 4.0)], -1
    )
    up_n = np.stack([np.full(vx.shape, -h + e), np.where(near0, e, -pi + e), np.where(near0, -pi + e, e)], -1)
    lo[...] = np.where(pos[:, None], lo_p, lo_n)
    up[...] = np.where(pos[:, None], up_p, up_n)
    return lo, up


def residual(phi: ArrayLike, vx: ArrayLike, vy: ArrayLike, r: ArrayLike, theta: ArrayLike, stations: Stations,
             polars: PolarSet, opts: BEMOptions | None = None) -> Induction:
    """Ning/AeroDyn residual f(phi) and inductions at the nodes (all arrays of the stations' shape).

    ``vx``: inflow normal to the rotor plane (m/s), ``vy``: in-plane inflow in the direction
    opposite to the blade motion (m/s), ``r``: distance from the rotor axis (m), ``theta``:
    pitch + twist (rad).
    """
    opts = opts or BEMOptions()
    shape = stations.chord.shape
    p = np.broadcast_to(np.asarray(phi, dtype=float), shape).reshape(-1)
    c = _Ctx(*(np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(-1) for v in (vx, vy, r, theta)),
             stations, polars, opts, shape)
    with np.errstate(all="ignore"):
        ind = _residual(p, c)
    return Induction(*(np.reshape(v, shape) for v in ind))


def _zero_velocity(c: _Ctx, phi: FloatArray) -> BoolArray:
    """AeroDyn's zero-velocity special cases (phi = 0 for Vx = 0, +-pi/2 for Vy = 0), set in ``phi``."""
    vx0 = np.abs(c.vx) < V_ZERO
    vy0 = (np.abs(c.vy) < V_ZERO) & ~vx0
    phi[vx0] = 0.0
    phi[vy0] = np.where(c.vx[vy0] > 0.0, np.pi / 2.0, -np.pi / 2.0)
    return vx0 | vy0


def _region_endpoint_roots(todo: BoolArray, l: FloatArray, u: FloatArray, f1: FloatArray, f2: FloatArray,
                           v1: BoolArray, v2: BoolArray, tol: float) -> tuple[BoolArray, FloatArray]:
    """AeroDyn's end-point tests of one region: the nodes solved by an end point, and that end point."""
    z1, z2 = np.abs(f1) <= TINY_F, np.abs(f2) <= TINY_F
    res0 = todo & z1 & z2 & v1 & v2
    small1 = np.abs(f1) < tol
    res4 = todo & ~res0 & ((small1 & (np.abs(f2) < np.abs(f1)) & v2) | (~small1 & (np.abs(f2) < tol) & v2))
    res3 = todo & ~res0 & ~res4 & small1 & v1
    x = np.where(res0, np.where(l > 0.0, l, u), np.where(res3, l, u))
    return res0 | res3 | res4, x


def _narrowed_bracket(res1: BoolArray, in_valid: BoolArray, phi_in: FloatArray, f_in: FloatArray, l: FloatArray,
                      u: FloatArray, f1: FloatArray, f2: FloatArray, v1: BoolArray, v2: BoolArray) -> tuple:
    """The bracket ``(l, u, f1, f2, v1, v2)`` narrowed by the previous phi where that is a valid point
    inside it."""
    inside = res1 & in_valid & (((l < phi_in) & (phi_in < u)) | ((u < phi_in) & (phi_in < l)))
    opp = np.sign(f1) != np.sign(f_in)
    upper = inside & opp
    lower = inside & ~opp
    return (np.where(lower, phi_in, l), np.where(upper, phi_in, u), np.where(lower, f_in, f1),
            np.where(upper, f_in, f2), np.where(lower, True, v1), np.where(upper, True, v2))


def _solve_flat(c: _Ctx, phi_prev: FloatArray, valid_prev: BoolArray) -> PhiSolution:
    """``BEMT_UnCoupledSolve`` over flat node arrays (module docstring of :mod:`harness.physics.aero.bem`)."""
    opts = c.opts
    n = c.vx.size
    tol = opts.tol
    phi = phi_prev.copy()
    done = _zero_velocity(c, phi)
    valid = done.copy()
    n_eval = 0
    # warm start
    cand = ~done & valid_prev & (phi != 0.0) & (np.abs(phi) != np.pi / 2.0)
    f_in = np.zeros(n)
    in_valid = np.zeros(n, dtype=bool)
    if cand.any():
        ind = _residual(np.where(cand, phi, 0.0), c)
        n_eval += 1
        f_in = ind.f
        in_valid = cand & ind.valid
        ok = cand & (np.abs(ind.f) < tol) & ind.valid
        done |= ok
        valid |= ok
    if done.all():
        return PhiSolution(phi, valid, n_eval)
    # residual at the six region end points, one batched evaluation
    lo, up = _region_bounds(c.vx, phi)
    ind6 = _residual(np.concatenate([lo, up], axis=1), c.column())  # (n, 6)
    n_eval += 1
    phi_in = phi.copy()

    def fun(x: FloatArray) -> tuple[FloatArray, BoolArray]:
        ind = _residual(x, c)
        return ind.f, ind.valid

    for i in range(3):
        todo = ~done
        if not todo.any():
            break
        l, u = lo[:, i], up[:, i]
        f1, f2, v1, v2 = ind6.f[:, i], ind6.f[:, 3 + i], ind6.valid[:, i], ind6.valid[:, 3 + i]
        hit, x_end = _region_endpoint_roots(todo, l, u, f1, f2, v1, v2, tol)
        phi = np.where(hit, x_end, phi)
        done |= hit
        valid |= hit
        res1 = todo & ~hit & (np.sign(f1) != np.sign(f2))
        if not res1.any():
            continue
        l2, u2, f1b, f2b, v1b, v2b = _narrowed_bracket(res1, in_valid, phi_in, f_in, l, u, f1, f2, v1, v2)
        x, _, vxs, ne = _chandrupatla(fun, l2, u2, f1b, f2b, v1b, v2b, res1, tol, opts.max_iter)
        n_eval += ne
        good = res1 & vxs
        phi = np.where(good, x, phi)
        done |= good
        valid |= good
    # no valid BEM solution: geometric inflow angle
    rest = ~done
    if rest.any():
        phi = np.where(rest, np.arctan2(c.vx, c.vy), phi)
    return PhiSolution(phi, valid, n_eval)


def _previous(phi_prev: ArrayLike | None, valid_prev: ArrayLike | None, shape: tuple[int, ...]
              ) -> tuple[FloatArray, BoolArray]:
    """Flat warm-start arrays (zeros when absent: AeroDyn's start from phi = 0)."""
    n = int(np.prod(shape))
    p0 = np.zeros(n) if phi_prev is None else np.broadcast_to(np.asarray(phi_prev, float), shape).reshape(-1)
    v0 = np.zeros(n, bool) if valid_prev is None else np.broadcast_to(np.asarray(valid_prev, bool), shape).reshape(-1)
    return p0, v0


def solve_phi(vx: ArrayLike, vy: ArrayLike, r: ArrayLike, theta: ArrayLike, stations: Stations, polars: PolarSet,
              opts: BEMOptions | None = None, phi_prev: ArrayLike | None = None,
              valid_prev: ArrayLike | None = None) -> PhiSolution:
    """Solve the BEM residual for phi at every node (``BEMT_UnCoupledSolve``, vectorised).

    Inputs as in :func:`residual`.  ``phi_prev``/``valid_prev`` (previous solution and its
    ``ValidPhi`` flag) enable the warm start; without them the solve starts from phi = 0 as
    AeroDyn does at initialisation.
    """
    opts = opts or BEMOptions()
    shape = stations.chord.shape
    flat = [np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(-1) for v in (vx, vy, r, theta)]
    c = _Ctx(*flat, stations, polars, opts, shape)
    check_node_inputs(shape, stations.span, dict(zip(("Vx", "Vy", "r", "theta"), flat, strict=True)))
    p0, v0 = _previous(phi_prev, valid_prev, shape)
    with np.errstate(all="ignore"):
        sol = _solve_flat(c, p0, v0)
    return PhiSolution(sol.phi.reshape(shape), sol.valid.reshape(shape), sol.n_eval)


def skew_correction(a: ArrayLike, chi0: float | ArrayLike, psi: ArrayLike, r_over_R: ArrayLike,
                    factor: float = 15.0 * np.pi / 32.0) -> tuple[FloatArray, FloatArray]:
    """Pitt/Peters skewed-wake correction of AeroDyn (``ApplySkewedWakeCorrection``, ``BEM_Mod = 1``).

    chi = (0.6 a + 1) chi0 (wrapped to [-pi, pi]); a_skew = a (1 + factor tan(chi/2) (r/R) sin(psi)),
    tan(chi/2) replaced by sign(chi) when |chi| > pi/2.  Returns ``(a_skew, chi)``.
    """
    a = np.asarray(a, dtype=float)
    chi = wrap_angle((0.6 * a + 1.0) * np.asarray(chi0, dtype=float))
    big = np.abs(chi) > np.pi / 2.0
    tan_half = np.where(big, np.sign(chi), np.tan(np.where(big, 0.0, chi) / 2.0))
    return a * (1.0 + factor * tan_half * np.asarray(r_over_R) * np.sin(psi)), chi


def bem_solve_reference(vx: ArrayLike, vy: ArrayLike, r: ArrayLike, theta: ArrayLike, stations: Stations,
                        polars: PolarSet, opts: BEMOptions | None = None, *, chi0: float = 0.0,
                        psi_skew: ArrayLike = 0.0, r_over_R: ArrayLike = 1.0, tsr: float = np.inf,
                        phi_prev: ArrayLike | None = None, valid_prev: ArrayLike | None = None) -> BEMSolution:
    """:func:`harness.physics.aero.bem.bem_solve` in numpy, vectorised over the nodes (same arguments and
    result): solves phi (:func:`solve_phi`), computes the inductions at the solution, zeroes invalid ones
    and limits the others, applies the skewed-wake correction and the low-TSR fade, then recomputes phi,
    the angle of attack, relative speed and airfoil coefficients."""
    opts = opts or BEMOptions()
    shape = stations.chord.shape
    flat = [np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(-1) for v in (vx, vy, r, theta)]
    c = _Ctx(*flat, stations, polars, opts, shape)
    check_node_inputs(shape, stations.span, dict(zip(("Vx", "Vy", "r", "theta"), flat, strict=True)))
    p0, v0 = _previous(phi_prev, valid_prev, shape)
    with np.errstate(all="ignore"):
        sol = _solve_flat(c, p0, v0)
        ind = _residual(sol.phi, c)
        ok = sol.valid & ind.valid
        a = np.where(ok, np.clip(ind.a, *A_LIMITS), 0.0)
        ap = np.where(ok, np.clip(ind.ap, *AP_LIMITS), 0.0)
        a_qs = a.copy()
        if opts.skew_correction:
            psi = np.broadcast_to(np.asarray(psi_skew, float), shape).reshape(-1)
            rr = np.broadcast_to(np.asarray(r_over_R, float), shape).reshape(-1)
            a_sk, _ = skew_correction(a, chi0, psi, rr, opts.skew_factor)
            a = np.where(c.fixed, a, a_sk)
        if opts.low_tsr_fade:
            w_tsr = low_tsr_weight(tsr)
            if w_tsr != 1.0:
                a = a * w_tsr
                ap = ap * w_tsr
        ux = c.vx * (1.0 - a)
        uy = c.vy * (1.0 + ap)
        phi = np.where((ux == 0.0) & (uy == 0.0), 0.0, np.arctan2(ux, uy))
        w = np.hypot(ux, uy)
        alpha = wrap_angle(phi - c.theta)
        cl, cd, cm = polars.lookup(None, alpha, base=c.base)
        bad = np.isnan(cl) | np.isnan(cd) | np.isnan(cm)
        if bad.any():
            raise _coverage_error(c, alpha, bad)
        if not opts.use_cm:
            cm = np.zeros_like(cm)
        sphi, cphi = np.sin(phi), np.cos(phi)
        cx = cl * cphi + cd * sphi
        cy = cl * sphi - cd * cphi
    out = (sol.phi, sol.valid, phi, alpha, a, ap, a_qs, ind.F, w, cl, cd, cm, cx, cy, ind.f)
    return BEMSolution(*(np.reshape(v, shape) for v in out), n_eval=sol.n_eval)
