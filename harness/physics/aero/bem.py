"""Blade-element momentum theory solved with Ning's guaranteed-convergence method.

The BEM equations are reduced to one residual in the inflow angle ``phi`` (Ning, "A simple
solution method for the blade element momentum equations with guaranteed convergence",
Wind Energy 17(9), 1327-1345, 2014); the axial and tangential induction factors ``a``, ``a'``
are explicit functions of ``phi``, so a bracketing root finder on ``phi`` always converges.
This module follows the AeroDyn v15 implementation of that method (OpenFAST v5, ``BEM_Mod = 1``
"legacy" 2-D blade-element frame), routine by routine:

``BEMTU_InductionWithResidual`` / ``inductionFactors0`` (``BEMTUncoupled.f90``) -> :func:`residual`
    With sigma' = B c / (2 pi r), cn = Cl cos(phi) [+ Cd sin(phi) if AIDrag],
    ct = Cl sin(phi) [- Cd cos(phi) if TIDrag]:

    * Prandtl loss ``getHubTipLossCorrection``: F = Ftip Fhub,
      Ftip = (2/pi) acos(exp(-B (z_tip - z) / (2 z |sin phi|))),
      Fhub = (2/pi) acos(exp(-B (z - z_hub) / (2 z_hub |sin phi|))), floor F >= 1e-4,
      with z the distance along the blade from the rotor apex (hub radius + BlSpn).
    * k = sigma' cn / (4 F sin^2 phi); momentum region (phi > 0 and Vx >= 0) or (phi < 0 and Vx < 0):
      a = k / (1 + k) for k <= 2/3 (invalid if k < -1), else Buhl's high-induction correction
      a = (g1 - sqrt(g2)) / g3, g1 = 2Fk - (10/9 - F), g2 = 2Fk - F (4/3 - F), g3 = 2Fk - (25/9 - 2F)
      (a = 1 - 1 / (2 sqrt(g2)) when |g3| < 1e-6); propeller-brake region a = k / (k - 1)
      (invalid if k <= 1).
    * k' = sigma' ct / (4 F sin phi cos phi) (sign flipped if Vx < 0), a' = k' / (1 - k') if
      TanInd, else 0.
    * residual f = sin(phi) / (1 - a) - cos(phi) (1 - k') Vx / Vy in the momentum region,
      f = sin(phi) (1 - k) - cos(phi) (1 - k') Vx / Vy in the brake region.
    * Special cases: nodes where Prandtl's constant is zero (hub and tip node with the
      respective loss on, AeroDyn's ``FixedInductions``) have a = 1, a' = 0, f = 0; phi = 0 or
      |Vx|, |Vy| < 1e-3 m/s give a = a' = 0, f = 0.

``BEMT_UnCoupledSolve`` / ``GetSolveRegionOrdering`` / ``FindTestRegion`` (``BEMT.f90``) -> :func:`solve_phi`
    Warm start: a previous valid phi whose |f| < tol is kept.  Otherwise the three regions
    (eps, pi/2 - eps], [-pi/4, -eps], [pi/2 + eps, pi - eps] (mirrored for Vx < 0; the order
    of the last two depends on the previous phi) are tested in turn; the first bracket with a
    sign change (narrowed by the previous phi when that lies inside it) is solved, here with a
    vectorised Chandrupatla method instead of AeroDyn's scalar Brent (``sub_brent``), to
    |f| < tol.  A root flagged invalid sends the node to the next region; a node with no valid
    root gets the geometric phi = atan2(Vx, Vy) and a = a' = 0.  eps = 10 sqrt(machine eps).

``calculate_Inductions_from_BEMT`` / ``limitInductionFactors`` -> :func:`bem_solve`
    Invalid solutions get a = a' = 0; valid ones are clipped to a in [-1, 1.5], a' in [-1, 1].

``ApplySkewedWakeCorrection`` (Skew_Mod = 1, SkewRedistr_Mod = 1, BEM_Mod = 1) -> :func:`skew_correction`
    Pitt/Peters redistribution applied after the solve (not to the fixed-induction nodes):
    chi = (0.6 a + 1) chi0, a <- a (1 + K tan(chi / 2) (r / R) sin(psi_s)), K = 15 pi / 32
    (tan(chi/2) replaced by sign(chi) when |chi| > pi/2).  chi0 is the angle between the
    rotor axis and the disk-averaged relative wind, psi_s the skew azimuth of the blade
    (90 deg where the blade points to the downwind side of the skewed wake, see
    :mod:`harness.physics.aero.rotor`), r the node's distance from the rotor axis, R the largest r of
    that blade.

``check_turnOffBEMT`` -> :func:`low_tsr_weight`
    For tip-speed ratio below 2 the inductions are faded out: a, a' *= w,
    w = (1 - cos(pi (TSR - 1))) / 2 for 1 < TSR < 2, 0 below 1 (``BlendCosine``).

``SetInputs_for_UA_AllNodes`` / ``BEMT_CalcOutput`` -> :func:`bem_solve`
    With the final inductions the inflow angle is recomputed, phi = atan2(Vx (1 - a), Vy (1 + a')),
    W = |(Vx (1 - a), Vy (1 + a'))|, alpha = phi - theta, and the load coefficients always include
    drag: Cx = Cl cos(phi) + Cd sin(phi) (normal to the rotor plane), Cy = Cl sin(phi) - Cd cos(phi)
    (tangential, positive in the direction of rotation).

Angles are in radians, velocities in m/s.  Every function is vectorised over arrays of nodes
of any shape (typically ``(B, N)``, blades by AeroDyn nodes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero.errors import AeroInputError, node_label
from harness.physics.aero.polars import PolarSet, wrap_angle

__all__ = [
    "BEMOptions",
    "Stations",
    "Induction",
    "PhiSolution",
    "BEMSolution",
    "EPS_PHI",
    "residual",
    "axial_induction",
    "solve_phi",
    "skew_correction",
    "low_tsr_weight",
    "bem_solve",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: AeroDyn's ``BEMT_epsilon2``: distance (rad) kept from the singular values phi = 0, +-pi/2.
EPS_PHI: float = 10.0 * float(np.sqrt(np.finfo(float).eps))
#: AeroDyn's ``VelocityIsZero`` threshold (m/s).
V_ZERO: float = 1.0e-3
#: Floor on Prandtl's factor (``BEMTU_InductionWithResidual``: F = max(F, 0.0001)).
F_MIN: float = 1.0e-4
#: AeroDyn's ``InductionLimit`` used at the removable singularities k = -1, k = 1, k' = 1.
INDUCTION_LIMIT: float = 1.0e6
#: ``BEMT_MinInduction``/``BEMT_MaxInduction``: a in [-1, 1.5], a' in [-1, 1].
A_LIMITS: tuple[float, float] = (-1.0, 1.5)
AP_LIMITS: tuple[float, float] = (-1.0, 1.0)
#: ``BEMT_lowerBoundTSR``, ``BEMT_upperBoundTSR``.
TSR_FADE: tuple[float, float] = (1.0, 2.0)
_TINY_F = 4.0 * np.finfo(float).eps  # EqualRealNos(f, 0) for |f| <= 1


@dataclass(frozen=True)
class BEMOptions:
    """Switches of the BEM model, named after the AeroDyn v15 input file.

    ``tol`` is the residual tolerance of the root finder and of the warm-start test
    (AeroDyn's ``IndToler``; AeroDyn's default is 5e-10, the harness uses 1e-10).
    ``skew_factor`` is ``SkewRedistrFactor`` (default 15 pi / 32).  ``backend`` selects the
    implementation of :func:`bem_solve`: ``"numpy"`` (vectorised reference), ``"numba"``
    (compiled per-node kernel :mod:`harness.physics.aero.kernel`, same equations) or ``"auto"``
    (numba when it can be imported).
    """

    tip_loss: bool = True
    hub_loss: bool = True
    tan_ind: bool = True
    ai_drag: bool = False
    ti_drag: bool = False
    skew_correction: bool = True
    skew_factor: float = 15.0 * np.pi / 32.0
    low_tsr_fade: bool = True
    use_cm: bool = True
    tol: float = 1.0e-10
    max_iter: int = 100
    backend: str = "auto"

    def __post_init__(self) -> None:
        if self.backend not in ("auto", "numpy", "numba"):
            raise AeroInputError(f"BEM backend must be 'auto', 'numpy' or 'numba', found {self.backend!r}")
        if not (self.tol > 0.0 and self.max_iter >= 1):
            raise AeroInputError("BEM tolerance must be > 0 and max_iter >= 1")


@dataclass(frozen=True)
class Stations:
    """Static blade-element data of every node (arrays of a common shape, e.g. ``(B, N)``).

    ``chord`` (m), ``twist`` (rad, aerodynamic twist, positive towards feather like pitch),
    ``af_index`` (0-based airfoil of each node), ``tip_const`` = B (z_tip - z) / (2 z) and
    ``hub_const`` = B (z - z_hub) / (2 z_hub) (Prandtl exponents times |sin phi|), ``span`` (m,
    BlSpn, for messages), ``n_blades``.  Build it with :meth:`from_blade`.
    """

    chord: FloatArray
    twist: FloatArray
    af_index: NDArray[np.intp]
    tip_const: FloatArray
    hub_const: FloatArray
    span: FloatArray
    n_blades: int

    @classmethod
    def from_blade(
        cls,
        span: ArrayLike,
        chord: ArrayLike,
        twist_deg: ArrayLike,
        af_index: ArrayLike,
        hub_radius: float,
        n_blades: int,
    ) -> Stations:
        """Stations of ``n_blades`` identical straight blades, shape ``(n_blades, N)``.

        ``span`` is AeroDyn's BlSpn (m, from the blade root), ``af_index`` 0-based (BlAFID - 1).
        The Prandtl constants use z = hub_radius + span, the distance from the rotor apex along
        the blade as in AeroDyn's ``Init_BEMTmodule`` (``zLocal``, ``zHub``, ``zTip``).
        """
        s = np.asarray(span, dtype=float).reshape(-1)
        c = np.asarray(chord, dtype=float).reshape(-1)
        tw = np.deg2rad(np.asarray(twist_deg, dtype=float).reshape(-1))
        af = np.asarray(af_index).reshape(-1)
        n = s.size
        for name, v in (("chord", c), ("twist", tw), ("airfoil index", af)):
            if v.size != n:
                raise AeroInputError(f"blade definition: {name} has {v.size} entries, span has {n}")
        if n_blades < 1:
            raise AeroInputError(f"number of blades must be >= 1, found {n_blades}")
        if not np.isfinite(hub_radius) or hub_radius <= 0.0:
            raise AeroInputError(f"hub radius must be > 0, found {hub_radius}")
        for j in range(n):
            where = node_label(None, j, float(s[j]))
            if not (np.isfinite(s[j]) and np.isfinite(c[j]) and np.isfinite(tw[j])):
                raise AeroInputError(f"{where}: span, chord and twist must be finite")
            if c[j] <= 0.0:
                raise AeroInputError(f"{where}: chord must be > 0, found {c[j]:g} m")
            if af[j] != int(af[j]) or af[j] < 0:
                raise AeroInputError(f"{where}: airfoil index must be a non-negative integer, found {af[j]}")
            if j > 0 and s[j] <= s[j - 1]:
                raise AeroInputError(
                    f"{where}: span must increase from root to tip ({s[j - 1]:g} -> {s[j]:g})"
                )
        if s[0] < 0.0:
            raise AeroInputError(f"{node_label(None, 0, float(s[0]))}: span must be >= 0")
        z = hub_radius + s
        z_tip = z[-1]
        tip = n_blades * (z_tip - z) / (2.0 * z)
        hub = n_blades * (z - hub_radius) / (2.0 * hub_radius)
        # EqualRealNos(const, 0): exact zeros at the hub node (span 0) and the tip node
        tip[np.abs(z_tip - z) <= 1e-12 * z_tip] = 0.0
        hub[np.abs(z - hub_radius) <= 1e-12 * hub_radius] = 0.0

        def rep(v: NDArray) -> NDArray:
            return np.broadcast_to(v, (n_blades, n)).copy()

        return cls(rep(c), rep(tw), rep(af.astype(np.intp)), rep(tip), rep(hub), s.copy(), int(n_blades))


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


class BEMSolution(NamedTuple):
    """Everything :func:`bem_solve` returns (arrays of the node shape; angles in rad).

    ``phi_state``/``valid`` are the solved constraint state, to pass back as warm start;
    ``phi`` is the inflow angle recomputed with the final (limited, skew-corrected, faded)
    inductions ``a``, ``ap``; ``w`` the relative speed (m/s); ``cx``, ``cy`` normal and
    tangential load coefficients including drag; ``residual`` is f(phi_state).  ``n_eval``
    counts residual evaluations: vectorised calls (numpy backend) or the largest count of any
    node (numba backend).
    """

    phi_state: FloatArray
    valid: BoolArray
    phi: FloatArray
    alpha: FloatArray
    a: FloatArray
    ap: FloatArray
    a_qs: FloatArray
    F: FloatArray
    w: FloatArray
    cl: FloatArray
    cd: FloatArray
    cm: FloatArray
    cx: FloatArray
    cy: FloatArray
    residual: FloatArray
    n_eval: int


class _Ctx:
    """Per-call constants of the residual, flattened to 1-D (or (n, 1) for endpoint batches)."""

    def __init__(
        self,
        vx: FloatArray,
        vy: FloatArray,
        r: FloatArray,
        theta: FloatArray,
        st: Stations,
        polars: PolarSet,
        opts: BEMOptions,
        shape: tuple[int, ...],
    ) -> None:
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
        self.span = np.broadcast_to(st.span, shape).reshape(-1) if st.span.size == shape[-1] else None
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
        idx = np.unravel_index(flat, self.shape)
        blade, node = (int(idx[0]), int(idx[-1])) if len(self.shape) >= 2 else (None, int(idx[-1]))
        span = None if self.span is None else float(self.span[flat])
        return node_label(blade, node, span)


def _coverage_error(ctx: _Ctx, alpha: FloatArray, bad: BoolArray) -> AeroInputError:
    flat_bad = np.argwhere(bad)[0]
    node = int(flat_bad[0])
    i = int(ctx.af.reshape(-1)[node])
    p = ctx.polars
    return AeroInputError(
        f"{ctx.where(node)}: angle of attack {np.rad2deg(wrap_angle(alpha[tuple(flat_bad)])):.3f} deg "
        f"outside the polar of airfoil {i + 1} "
        f"[{np.rad2deg(p.alpha_min[i]):.3f}, {np.rad2deg(p.alpha_max[i]):.3f}] deg"
    )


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
        a_buhl = np.where(
            small_g3,
            1.0 - 0.5 / np.sqrt(np.abs(g2)),
            (g1 - np.sqrt(np.abs(g2))) / np.where(small_g3, 1.0, g3),
        )
        a_mom = np.where(k <= 2.0 / 3.0, a_mom, a_buhl)
        km1 = k - 1.0
        a_brk = np.where(km1 == 0.0, INDUCTION_LIMIT, k / np.where(km1 == 0.0, 1.0, km1))
    a = np.where(momentum, a_mom, a_brk)
    valid = np.where(momentum, k >= -1.0, k > 1.0)
    return a, valid


def _chandrupatla(
    fun,
    x1: FloatArray,
    x2: FloatArray,
    f1: FloatArray,
    f2: FloatArray,
    v1: BoolArray,
    v2: BoolArray,
    todo: BoolArray,
    tol: float,
    max_iter: int,
) -> tuple[FloatArray, FloatArray, BoolArray, int]:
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


def residual(
    phi: ArrayLike,
    vx: ArrayLike,
    vy: ArrayLike,
    r: ArrayLike,
    theta: ArrayLike,
    stations: Stations,
    polars: PolarSet,
    opts: BEMOptions | None = None,
) -> Induction:
    """Ning/AeroDyn residual f(phi) and inductions at the nodes (all arrays of the stations' shape).

    ``vx``: inflow normal to the rotor plane (m/s), ``vy``: in-plane inflow in the direction
    opposite to the blade motion (m/s), ``r``: distance from the rotor axis (m), ``theta``:
    pitch + twist (rad).
    """
    opts = opts or BEMOptions()
    shape = stations.chord.shape
    p = np.broadcast_to(np.asarray(phi, dtype=float), shape).reshape(-1)
    c = _Ctx(
        *(np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(-1) for v in (vx, vy, r, theta)),
        stations,
        polars,
        opts,
        shape,
    )
    with np.errstate(all="ignore"):
        ind = _residual(p, c)
    return Induction(*(np.reshape(v, shape) for v in ind))


def _solve_flat(c: _Ctx, phi_prev: FloatArray, valid_prev: BoolArray) -> PhiSolution:
    opts = c.opts
    n = c.vx.size
    tol = opts.tol
    phi = phi_prev.copy()
    valid = np.zeros(n, dtype=bool)
    done = np.zeros(n, dtype=bool)
    # zero-velocity special cases
    vx0 = np.abs(c.vx) < V_ZERO
    vy0 = (np.abs(c.vy) < V_ZERO) & ~vx0
    phi[vx0] = 0.0
    phi[vy0] = np.where(c.vx[vy0] > 0.0, np.pi / 2.0, -np.pi / 2.0)
    done |= vx0 | vy0
    valid |= vx0 | vy0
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
    ends = np.concatenate([lo, up], axis=1)  # (n, 6)
    ind6 = _residual(ends, c.column())
    n_eval += 1
    f_lo, f_up = ind6.f[:, :3], ind6.f[:, 3:]
    v_lo, v_up = ind6.valid[:, :3], ind6.valid[:, 3:]
    phi_in = phi.copy()

    def fun(x: FloatArray) -> tuple[FloatArray, BoolArray]:
        ind = _residual(x, c)
        return ind.f, ind.valid

    for i in range(3):
        todo = ~done
        if not todo.any():
            break
        l, u = lo[:, i], up[:, i]
        f1, f2, v1, v2 = f_lo[:, i], f_up[:, i], v_lo[:, i], v_up[:, i]
        z1, z2 = np.abs(f1) <= _TINY_F, np.abs(f2) <= _TINY_F
        res0 = todo & z1 & z2 & v1 & v2
        small1 = np.abs(f1) < tol
        res4 = (
            todo & ~res0 & ((small1 & (np.abs(f2) < np.abs(f1)) & v2) | (~small1 & (np.abs(f2) < tol) & v2))
        )
        res3 = todo & ~res0 & ~res4 & small1 & v1
        hit = res0 | res3 | res4
        phi = np.where(res0, np.where(l > 0.0, l, u), phi)
        phi = np.where(res3, l, phi)
        phi = np.where(res4, u, phi)
        done |= hit
        valid |= hit
        res1 = todo & ~hit & (np.sign(f1) != np.sign(f2))
        if not res1.any():
            continue
        # narrow the bracket with the previous phi when it is a valid point inside it
        inside = res1 & in_valid & (((l < phi_in) & (phi_in < u)) | ((u < phi_in) & (phi_in < l)))
        opp = np.sign(f1) != np.sign(f_in)
        u2 = np.where(inside & opp, phi_in, u)
        f2b = np.where(inside & opp, f_in, f2)
        v2b = np.where(inside & opp, True, v2)
        l2 = np.where(inside & ~opp, phi_in, l)
        f1b = np.where(inside & ~opp, f_in, f1)
        v1b = np.where(inside & ~opp, True, v1)
        x, fx, vxs, ne = _chandrupatla(fun, l2, u2, f1b, f2b, v1b, v2b, res1, tol, opts.max_iter)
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


def solve_phi(
    vx: ArrayLike,
    vy: ArrayLike,
    r: ArrayLike,
    theta: ArrayLike,
    stations: Stations,
    polars: PolarSet,
    opts: BEMOptions | None = None,
    phi_prev: ArrayLike | None = None,
    valid_prev: ArrayLike | None = None,
) -> PhiSolution:
    """Solve the BEM residual for phi at every node (``BEMT_UnCoupledSolve``, vectorised).

    Inputs as in :func:`residual`.  ``phi_prev``/``valid_prev`` (previous solution and its
    ``ValidPhi`` flag) enable the warm start; without them the solve starts from phi = 0 as
    AeroDyn does at initialisation.
    """
    opts = opts or BEMOptions()
    shape = stations.chord.shape
    flat = [np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(-1) for v in (vx, vy, r, theta)]
    c = _Ctx(*flat, stations, polars, opts, shape)
    _check_finite(c, {"Vx": flat[0], "Vy": flat[1], "r": flat[2], "theta": flat[3]})
    p0 = (
        np.zeros(c.vx.size)
        if phi_prev is None
        else np.broadcast_to(np.asarray(phi_prev, float), shape).reshape(-1)
    )
    v0 = (
        np.zeros(c.vx.size, bool)
        if valid_prev is None
        else np.broadcast_to(np.asarray(valid_prev, bool), shape).reshape(-1)
    )
    with np.errstate(all="ignore"):
        sol = _solve_flat(c, p0, v0)
    return PhiSolution(sol.phi.reshape(shape), sol.valid.reshape(shape), sol.n_eval)


def _check_finite(c: _Ctx, arrays: dict[str, FloatArray]) -> None:
    for name, v in arrays.items():
        bad = ~np.isfinite(v)
        if bad.any():
            j = int(np.argmax(bad))
            raise AeroInputError(f"{c.where(j)}: {name} is not finite ({v[j]})")
    if np.any(arrays["r"] <= 0.0):
        j = int(np.argmax(arrays["r"] <= 0.0))
        raise AeroInputError(
            f"{c.where(j)}: distance from the rotor axis must be > 0, found {arrays['r'][j]:g} m"
        )


def skew_correction(
    a: ArrayLike,
    chi0: float | ArrayLike,
    psi: ArrayLike,
    r_over_R: ArrayLike,
    factor: float = 15.0 * np.pi / 32.0,
) -> tuple[FloatArray, FloatArray]:
    """Pitt/Peters skewed-wake correction of AeroDyn (``ApplySkewedWakeCorrection``, ``BEM_Mod = 1``).

    chi = (0.6 a + 1) chi0 (wrapped to [-pi, pi]); a_skew = a (1 + factor tan(chi/2) (r/R) sin(psi)),
    tan(chi/2) replaced by sign(chi) when |chi| > pi/2.  Returns ``(a_skew, chi)``.
    """
    a = np.asarray(a, dtype=float)
    chi = wrap_angle((0.6 * a + 1.0) * np.asarray(chi0, dtype=float))
    big = np.abs(chi) > np.pi / 2.0
    tan_half = np.where(big, np.sign(chi), np.tan(np.where(big, 0.0, chi) / 2.0))
    return a * (1.0 + factor * tan_half * np.asarray(r_over_R) * np.sin(psi)), chi


def low_tsr_weight(tsr: float) -> float:
    """AeroDyn's ``check_turnOffBEMT`` weight: 0 for |TSR| <= 1, 1 for |TSR| >= 2, cosine blend between."""
    x = abs(float(tsr))
    lo, hi = TSR_FADE
    if x >= hi:
        return 1.0
    if x <= lo:
        return 0.0
    return 0.5 * (1.0 - np.cos((x - lo) / (hi - lo) * np.pi))


def bem_solve(
    vx: ArrayLike,
    vy: ArrayLike,
    r: ArrayLike,
    theta: ArrayLike,
    stations: Stations,
    polars: PolarSet,
    opts: BEMOptions | None = None,
    *,
    chi0: float = 0.0,
    psi_skew: ArrayLike = 0.0,
    r_over_R: ArrayLike = 1.0,
    tsr: float = np.inf,
    phi_prev: ArrayLike | None = None,
    valid_prev: ArrayLike | None = None,
) -> BEMSolution:
    """Full steady BEM of AeroDyn v15 (Wake_Mod = 1, no DBEMT, no UA) at all nodes in one call.

    Solves phi (:func:`solve_phi`), computes the inductions at the solution, zeroes invalid ones
    and limits the others, applies the skewed-wake correction (``chi0`` rad, ``psi_skew`` rad
    per node, ``r_over_R`` per node) and the low-TSR fade (``tsr``), then recomputes phi, the
    angle of attack, relative speed and airfoil coefficients.  See the module docstring.
    """
    opts = opts or BEMOptions()
    shape = stations.chord.shape
    if _use_numba(opts.backend):
        return _bem_solve_numba(
            vx, vy, r, theta, stations, polars, opts, chi0, psi_skew, r_over_R, tsr, phi_prev, valid_prev
        )
    flat = [np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(-1) for v in (vx, vy, r, theta)]
    c = _Ctx(*flat, stations, polars, opts, shape)
    _check_finite(c, {"Vx": flat[0], "Vy": flat[1], "r": flat[2], "theta": flat[3]})
    n = c.vx.size
    p0 = np.zeros(n) if phi_prev is None else np.broadcast_to(np.asarray(phi_prev, float), shape).reshape(-1)
    v0 = (
        np.zeros(n, bool)
        if valid_prev is None
        else np.broadcast_to(np.asarray(valid_prev, bool), shape).reshape(-1)
    )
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


_NUMBA: bool | None = None


def _use_numba(backend: str) -> bool:
    """Resolve ``BEMOptions.backend``; ``"auto"`` imports the numba kernel once."""
    global _NUMBA
    if backend == "numpy":
        return False
    if _NUMBA is None:
        try:
            from harness.physics.aero import kernel  # noqa: F401

            _NUMBA = True
        except ImportError:
            _NUMBA = False
    if backend == "numba" and not _NUMBA:
        raise AeroInputError("BEM backend 'numba' requested but numba is not installed")
    return _NUMBA


def _bem_solve_numba(
    vx: ArrayLike,
    vy: ArrayLike,
    r: ArrayLike,
    theta: ArrayLike,
    st: Stations,
    polars: PolarSet,
    opts: BEMOptions,
    chi0: float,
    psi_skew: ArrayLike,
    r_over_R: ArrayLike,
    tsr: float,
    phi_prev: ArrayLike | None,
    valid_prev: ArrayLike | None,
) -> BEMSolution:
    """:func:`bem_solve` through the compiled per-node kernel :func:`harness.physics.aero.kernel.bem_kernel`."""
    from harness.physics.aero.kernel import bem_kernel

    shape = st.chord.shape
    nodes = np.empty((11,) + shape)
    nodes[0] = 0.0 if phi_prev is None else phi_prev
    nodes[1] = 0.0 if valid_prev is None else valid_prev
    nodes[2] = vx
    nodes[3] = vy
    nodes[4] = r
    nodes[5] = theta
    nodes[6] = st.chord
    nodes[7] = st.tip_const
    nodes[8] = st.hub_const
    nodes[9] = psi_skew
    nodes[10] = r_over_R
    nodes = nodes.reshape(11, -1)
    if not (np.isfinite(nodes[:6]).all() and (nodes[4] > 0.0).all()):
        flat = [nodes[i] for i in (2, 3, 4, 5)]
        _check_finite(
            _Ctx(*flat, st, polars, opts, shape),
            {"Vx": flat[0], "Vy": flat[1], "r": flat[2], "theta": flat[3]},
        )
    af = st.af_index.reshape(-1)
    if af.min() < 0 or af.max() >= polars.n_airfoils:
        raise AeroInputError(f"airfoil index out of range 0..{polars.n_airfoils - 1}")
    w_tsr = low_tsr_weight(tsr) if opts.low_tsr_fade else 1.0
    params = np.array(
        [
            st.n_blades,
            chi0,
            w_tsr,
            opts.skew_factor,
            opts.tol,
            opts.max_iter,
            opts.tip_loss,
            opts.hub_loss,
            opts.tan_ind,
            opts.ai_drag,
            opts.ti_drag,
            opts.skew_correction,
            opts.use_cm,
        ],
        dtype=float,
    )
    out = np.empty((15, nodes.shape[1]))
    status, n_eval = bem_kernel(nodes, af * polars.n_intervals, polars.grid, polars.coef_table, params, out)
    if status >= 0:  # an alpha outside a polar: rerun the numpy solve, which raises the detailed error
        c = _Ctx(nodes[2], nodes[3], nodes[4], nodes[5], st, polars, opts, shape)
        with np.errstate(all="ignore"):
            _solve_flat(c, nodes[0].copy(), nodes[1] != 0.0)
        raise AeroInputError(f"{c.where(int(status))}: angle of attack outside the airfoil polar")
    rows = list(out.reshape((15,) + shape))
    rows[1] = rows[1] > 0.5
    return BEMSolution(*rows, n_eval=int(n_eval))
