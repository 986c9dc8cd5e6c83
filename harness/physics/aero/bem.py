"""Blade-element momentum theory solved with Ning's guaranteed-convergence method.

The BEM equations are reduced to one residual in the inflow angle ``phi`` (Ning, "A simple
solution method for the blade element momentum equations with guaranteed convergence",
Wind Energy 17(9), 1327-1345, 2014); the axial and tangential induction factors ``a``, ``a'``
are explicit functions of ``phi``, so a bracketing root finder on ``phi`` always converges.
This module follows the AeroDyn v15 implementation of that method (OpenFAST v5, ``BEM_Mod = 1``
"legacy" 2-D blade-element frame), routine by routine. Simulations solve it with the compiled per-node
kernel :mod:`harness.physics.aero.kernel` (:func:`bem_solve`); :mod:`harness.physics.aero.bem_reference`
is an independent vectorised numpy implementation of the same routines, the tests' oracle (its function
for each routine is named after the arrow):

``BEMTU_InductionWithResidual`` / ``inductionFactors0`` (``BEMTUncoupled.f90``) -> ``residual``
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

``BEMT_UnCoupledSolve`` / ``GetSolveRegionOrdering`` / ``FindTestRegion`` (``BEMT.f90``) -> ``solve_phi``
    Warm start: a previous valid phi whose |f| < tol is kept.  Otherwise the three regions
    (eps, pi/2 - eps], [-pi/4, -eps], [pi/2 + eps, pi - eps] (mirrored for Vx < 0; the order
    of the last two depends on the previous phi) are tested in turn; the first bracket with a
    sign change (narrowed by the previous phi when that lies inside it) is solved, here with
    Chandrupatla's method instead of AeroDyn's Brent (``sub_brent``), to
    |f| < tol.  A root flagged invalid sends the node to the next region; a node with no valid
    root gets the geometric phi = atan2(Vx, Vy) and a = a' = 0.  eps = 10 sqrt(machine eps).

``calculate_Inductions_from_BEMT`` / ``limitInductionFactors`` -> ``bem_solve_reference``
    Invalid solutions get a = a' = 0; valid ones are clipped to a in [-1, 1.5], a' in [-1, 1].

``ApplySkewedWakeCorrection`` (Skew_Mod = 1, SkewRedistr_Mod = 1, BEM_Mod = 1) -> ``skew_correction``
    Pitt/Peters redistribution applied after the solve (not to the fixed-induction nodes):
    chi = (0.6 a + 1) chi0, a <- a (1 + K tan(chi / 2) (r / R) sin(psi_s)), K = 15 pi / 32
    (tan(chi/2) replaced by sign(chi) when |chi| > pi/2).  chi0 is the angle between the
    rotor axis and the disk-averaged relative wind, psi_s the skew azimuth of the blade
    (90 deg where the blade points to the downwind side of the skewed wake, see
    :mod:`harness.physics.aero.rotor`), r the node's distance from the rotor axis, R the largest r of
    that blade.

``check_turnOffBEMT`` -> :func:`low_tsr_weight` (here)
    For tip-speed ratio below 2 the inductions are faded out: a, a' *= w,
    w = (1 - cos(pi (TSR - 1))) / 2 for 1 < TSR < 2, 0 below 1 (``BlendCosine``).

``SetInputs_for_UA_AllNodes`` / ``BEMT_CalcOutput`` -> ``bem_solve_reference``
    With the final inductions the inflow angle is recomputed, phi = atan2(Vx (1 - a), Vy (1 + a')),
    W = |(Vx (1 - a), Vy (1 + a'))|, alpha = phi - theta, and the load coefficients always include
    drag: Cx = Cl cos(phi) + Cd sin(phi) (normal to the rotor plane), Cy = Cl sin(phi) - Cd cos(phi)
    (tangential, positive in the direction of rotation).

Angles are in radians, velocities in m/s.  Every function takes arrays of nodes of any shape
(typically ``(B, N)``, blades by AeroDyn nodes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero import kernel
from harness.physics.aero.errors import AeroInputError, node_label
from harness.physics.aero.kernel import EPS_PHI, bem_kernel
from harness.physics.aero.polars import PolarSet, wrap_angle

__all__ = [
    "BEMOptions",
    "Stations",
    "BEMSolution",
    "EPS_PHI",
    "TSR_FADE",
    "low_tsr_weight",
    "bem_solve",
    "check_node_inputs",
    "node_where",
    "polar_coverage_error",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: ``BEMT_lowerBoundTSR``, ``BEMT_upperBoundTSR``.
TSR_FADE: tuple[float, float] = (1.0, 2.0)


@dataclass(frozen=True)
class BEMOptions:
    """Switches of the BEM model, named after the AeroDyn v15 input file.

    ``tol`` is the residual tolerance of the root finder and of the warm-start test
    (AeroDyn's ``IndToler``; AeroDyn's default is 5e-10, the harness uses 1e-10).
    ``skew_factor`` is ``SkewRedistrFactor`` (default 15 pi / 32); ``max_iter`` bounds the root
    finder's iterations per region.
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

    def __post_init__(self) -> None:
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
        offsets: ArrayLike | None = None,
    ) -> Stations:
        """Stations of ``n_blades`` identical blades, shape ``(n_blades, N)``.

        ``span`` is AeroDyn's BlSpn (m, from the blade root), ``af_index`` 0-based (BlAFID - 1),
        ``offsets`` (N, 2) the aerodynamic-centre offsets (BlCrvAC, BlSwpAC, m; None = on the pitch axis).
        The Prandtl constants use the distance z from the rotor apex along the node line as AeroDyn's
        ``Init_BEMTmodule`` does (AeroDyn.f90: ``zHub`` = hub_radius, ``zLocal(1) = zHub + |p_1 - root|``,
        ``zLocal(j) = zLocal(j-1) + |p_j - p_{j-1}|`` with the reference node positions
        ``p = (BlCrvAC, BlSwpAC, BlSpn)``, ``zTip = zLocal(N)``); on the pitch axis z = hub_radius + span.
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
        o = np.zeros((n, 2)) if offsets is None else np.asarray(offsets, dtype=float)
        if o.shape != (n, 2) or not np.all(np.isfinite(o)):
            raise AeroInputError(f"blade definition: offsets must be finite with shape ({n}, 2), found {o.shape}")
        if not o.any():
            z = hub_radius + s
        else:
            pts = np.column_stack([o, s])
            steps = np.linalg.norm(np.diff(np.vstack([np.zeros(3), pts]), axis=0), axis=1)
            z = hub_radius + np.cumsum(steps)
        z_tip = z[-1]
        tip = n_blades * (z_tip - z) / (2.0 * z)
        hub = n_blades * (z - hub_radius) / (2.0 * hub_radius)
        # EqualRealNos(const, 0): exact zeros at the hub node (span 0) and the tip node
        tip[np.abs(z_tip - z) <= 1e-12 * z_tip] = 0.0
        hub[np.abs(z - hub_radius) <= 1e-12 * hub_radius] = 0.0

        def rep(v: NDArray) -> NDArray:
            return np.broadcast_to(v, (n_blades, n)).copy()

        return cls(rep(c), rep(tw), rep(af.astype(np.intp)), rep(tip), rep(hub), s.copy(), int(n_blades))


class BEMSolution(NamedTuple):
    """Everything :func:`bem_solve` returns (arrays of the node shape; angles in rad).

    ``phi_state``/``valid`` are the solved constraint state, to pass back as warm start;
    ``phi`` is the inflow angle recomputed with the final (limited, skew-corrected, faded)
    inductions ``a``, ``ap``; ``w`` the relative speed (m/s); ``cx``, ``cy`` normal and
    tangential load coefficients including drag; ``residual`` is f(phi_state).  ``n_eval``
    counts residual evaluations: the largest count of any node (of vectorised calls in
    :mod:`harness.physics.aero.bem_reference`).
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


def node_where(flat: int, shape: tuple[int, ...], span: FloatArray | None) -> str:
    """Blade/node label of flat node index ``flat`` of nodes of ``shape`` (``span`` per node along the
    last axis, or None)."""
    idx = np.unravel_index(flat, shape)
    blade, node = (int(idx[0]), int(idx[-1])) if len(shape) >= 2 else (None, int(idx[-1]))
    s = None if span is None or span.size != shape[-1] else float(span[int(idx[-1])])
    return node_label(blade, node, s)


def check_node_inputs(shape: tuple[int, ...], span: FloatArray | None, arrays: dict[str, FloatArray]) -> None:
    """Flat node arrays ``Vx``, ``Vy``, ``r``, ``theta`` finite and ``r > 0``, else an error naming the node."""
    for name, v in arrays.items():
        bad = ~np.isfinite(v)
        if bad.any():
            j = int(np.argmax(bad))
            raise AeroInputError(f"{node_where(j, shape, span)}: {name} is not finite ({v[j]})")
    if np.any(arrays["r"] <= 0.0):
        j = int(np.argmax(arrays["r"] <= 0.0))
        raise AeroInputError(
            f"{node_where(j, shape, span)}: distance from the rotor axis must be > 0, found {arrays['r'][j]:g} m"
        )


def polar_coverage_error(where: str, alpha: float, airfoil: int, polars: PolarSet) -> AeroInputError:
    """The error for an angle of attack ``alpha`` (rad) outside the polar of ``airfoil`` (0-based)."""
    return AeroInputError(
        f"{where}: angle of attack {np.rad2deg(wrap_angle(alpha)):.3f} deg "
        f"outside the polar of airfoil {airfoil + 1} "
        f"[{np.rad2deg(polars.alpha_min[airfoil]):.3f}, {np.rad2deg(polars.alpha_max[airfoil]):.3f}] deg"
    )


def low_tsr_weight(tsr: float) -> float:
    """AeroDyn's ``check_turnOffBEMT`` weight: 0 for |TSR| <= 1, 1 for |TSR| >= 2, cosine blend between."""
    x = abs(float(tsr))
    lo, hi = TSR_FADE
    if x >= hi:
        return 1.0
    if x <= lo:
        return 0.0
    return 0.5 * (1.0 - np.cos((x - lo) / (hi - lo) * np.pi))


def _kernel_nodes(vx: ArrayLike, vy: ArrayLike, r: ArrayLike, theta: ArrayLike, st: Stations,
                  psi_skew: ArrayLike, r_over_R: ArrayLike, phi_prev: ArrayLike | None,
                  valid_prev: ArrayLike | None) -> FloatArray:
    """The kernel's ``nodes`` input (``kernel.NODE_*`` rows, one column per node)."""
    nodes = np.empty((kernel.N_NODE_ROWS,) + st.chord.shape)
    nodes[kernel.NODE_PHI_PREV] = 0.0 if phi_prev is None else phi_prev
    nodes[kernel.NODE_VALID_PREV] = 0.0 if valid_prev is None else valid_prev
    nodes[kernel.NODE_VX] = vx
    nodes[kernel.NODE_VY] = vy
    nodes[kernel.NODE_R] = r
    nodes[kernel.NODE_THETA] = theta
    nodes[kernel.NODE_CHORD] = st.chord
    nodes[kernel.NODE_TIP] = st.tip_const
    nodes[kernel.NODE_HUB] = st.hub_const
    nodes[kernel.NODE_PSI] = psi_skew
    nodes[kernel.NODE_R_OVER_R] = r_over_R
    return nodes.reshape(kernel.N_NODE_ROWS, -1)


def _kernel_params(st: Stations, opts: BEMOptions, chi0: float, tsr: float) -> FloatArray:
    """The kernel's ``params`` input (``kernel.PAR_*`` entries)."""
    params = np.empty(kernel.N_PARAMS)
    params[kernel.PAR_N_BLADES] = st.n_blades
    params[kernel.PAR_CHI0] = chi0
    params[kernel.PAR_W_TSR] = low_tsr_weight(tsr) if opts.low_tsr_fade else 1.0
    params[kernel.PAR_SKEW_FACTOR] = opts.skew_factor
    params[kernel.PAR_TOL] = opts.tol
    params[kernel.PAR_MAX_ITER] = opts.max_iter
    params[kernel.PAR_TIP_LOSS] = opts.tip_loss
    params[kernel.PAR_HUB_LOSS] = opts.hub_loss
    params[kernel.PAR_TAN_IND] = opts.tan_ind
    params[kernel.PAR_AI_DRAG] = opts.ai_drag
    params[kernel.PAR_TI_DRAG] = opts.ti_drag
    params[kernel.PAR_SKEW] = opts.skew_correction
    params[kernel.PAR_USE_CM] = opts.use_cm
    return params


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

    ``vx``: inflow normal to the rotor plane (m/s), ``vy``: in-plane inflow in the direction opposite to
    the blade motion (m/s), ``r``: distance from the rotor axis (m), ``theta``: pitch + twist (rad), all of
    the stations' shape (or broadcastable). Solves phi, computes the inductions at the solution, zeroes
    invalid ones and limits the others, applies the skewed-wake correction (``chi0`` rad, ``psi_skew`` rad
    per node, ``r_over_R`` per node) and the low-TSR fade (``tsr``), then recomputes phi, the angle of
    attack, relative speed and airfoil coefficients (module docstring), in the compiled
    :func:`harness.physics.aero.kernel.bem_kernel`. ``phi_prev``/``valid_prev`` (the previous solution and
    its ``ValidPhi`` flag) enable the warm start; without them the solve starts from phi = 0 as AeroDyn
    does at initialisation.
    """
    opts = opts or BEMOptions()
    st = stations
    shape = st.chord.shape
    nodes = _kernel_nodes(vx, vy, r, theta, st, psi_skew, r_over_R, phi_prev, valid_prev)
    rows = (kernel.NODE_VX, kernel.NODE_VY, kernel.NODE_R, kernel.NODE_THETA)
    if not (np.isfinite(nodes[list(rows)]).all() and (nodes[kernel.NODE_R] > 0.0).all()):
        check_node_inputs(shape, st.span, dict(zip(("Vx", "Vy", "r", "theta"), (nodes[i] for i in rows), strict=True)))
    af = st.af_index.reshape(-1)
    if af.min() < 0 or af.max() >= polars.n_airfoils:
        raise AeroInputError(f"airfoil index out of range 0..{polars.n_airfoils - 1}")
    out = np.empty((kernel.N_OUT_ROWS, nodes.shape[1]))
    status, n_eval = bem_kernel(nodes, af * polars.n_intervals, polars.grid, polars.coef_table,
                                _kernel_params(st, opts, chi0, tsr), out)
    if status >= 0:
        j = int(status)
        raise polar_coverage_error(node_where(j, shape, st.span), float(out[kernel.OUT_ALPHA, j]), int(af[j]),
                                   polars)
    fields = list(out.reshape((kernel.N_OUT_ROWS,) + shape))
    fields[kernel.OUT_VALID] = fields[kernel.OUT_VALID] > 0.5
    return BEMSolution(*fields, n_eval=int(n_eval))
