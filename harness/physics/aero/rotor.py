"""Rotor-level aerodynamics shared by every structural backend.

One aero model serves all backends, so differences between backends come from the structure
alone.  A backend describes the instantaneous rotor with a :class:`RotorState` (node positions,
velocities and frames at AeroDyn's blade nodes), :meth:`RotorAero.evaluate` solves the BEM
(:mod:`harness.physics.aero.bem`) and returns distributed loads plus AeroDyn-named outputs.

Conventions (OpenFAST / ElastoDyn, stated once for all arrays here)
--------------------------------------------------------------------
* Inertial frame: OpenFAST/IEC: ``x`` downwind at zero yaw, ``z`` up, ``y`` to the left
  looking downwind.  Positions in m, velocities in m/s, angles in rad unless named ``_deg``.
* Shaft axis ``x_s`` (unit vector) points downwind along the tilted shaft.  The rotor turns
  positively about ``+x_s``; ``rotor_speed`` (rad/s) is the component of the hub's angular
  velocity on ``x_s``.
* Blade ``k`` (0-based), AeroDyn node ``j`` (0-based; AeroDyn numbers them ``j + 1``).  The
  node frame ``frames[k, j]`` is a DCM whose *rows* are the unit vectors, in inertial
  coordinates, of ElastoDyn's coned blade frame ``i`` rotated by the local elastic deflection
  (slopes, and torsion if the structure has it), *without* pitch and aerodynamic twist:
  row 0 = ``i1`` (out of plane, roughly downwind), row 1 = ``i2`` (in plane, opposite to the
  blade's motion: a blade point moves along ``-i2``, so the rotational inflow is ``+i2``),
  row 2 = ``i3`` (along the blade, root to tip).  Pitch ``theta_p`` is a rotation about
  ``-i3`` (``j1 = cos i1 - sin i2``, ``j2 = sin i1 + cos i2``); the aerodynamic twist turns the
  section further the same way, so the section angle is theta = pitch + twist (+ elastic torsion).
* ``root_frames[k]`` is the undeflected coned frame at the blade root (default: the frame
  of node 0, which is the root for AeroDyn's BlSpn(1) = 0 and has zero slope on a cantilever).

What is computed (AeroDyn v15, ``BEM_Mod = 1`` legacy blade-element frame)
--------------------------------------------------------------------------
* ``Calculate_MeshOrientation_NoSweepPitchTwist``: the blade-element frame of node j keeps only
  the out-of-plane slope: with M = frames[k, j] root_frames[k]^T = Rz(tz) Ry(ty) Rx(tx)
  (NWTC ``EulerExtract`` convention, passive rotations), the element frame is Ry(ty) root
  and the section angle theta = pitch + twist - tz.
* ``SetInputsForBEMT``: relative velocity U_rel = V_wind(p) - v_struct at the node's current
  position (aero-elastic coupling), Vx = U_rel . x_e, Vy = U_rel . y_e; r = distance of the node
  from the shaft axis (``rLocal``).
* ``DiskAvgValues``: V_avg = mean of U_rel over all nodes, V_dot_x = V_avg . x_s,
  skew chi0 = acos(V_dot_x / |V_avg|), skew azimuth psi_s = atan2(-z_root . y_d, z_root . z_d) with
  y_d = (V_dot_x x_s - V_avg) / |.|, z_d = V_avg x x_s / |.|; TSR = rotor_speed r_max / V_dot_x.
* ``SetOutputsFromBEMT``: per unit length, X = Cx q c along x_e, Y = -Cy q c along y_e,
  pitching moment Cm q c^2 about z_e (``UseBlCm``), q = rho W^2 / 2.
* ``Calc_WriteOutput``: loads are integrated as AeroDyn's Line2 mesh does
  (``Lump_Line2_to_Point`` then point-to-point transfer to the hub): exact integral of the
  piecewise-linear line load, lumped F_j = sum L/6 (2 f_j + f_other) with element lengths L
  from the reference span, moments about the hub from the current node positions.
  RtAeroFxh = F . x_s, RtAeroMxh = M . x_s, RtAeroPwr = Omega RtAeroMxh, RtArea = pi r_max^2,
  RtAeroCp = P / (rho/2 A V_dot_x^3), RtAeroCt = Fxh / (rho/2 A V_dot_x^2),
  RtAeroCq = Mxh / (rho/2 A V_dot_x^2 r_max).
* Node outputs ``B{k}N{m}Alpha`` (deg, phi - theta in [-180, 180)), ``AxInd``, ``TnInd``,
  ``Phi`` (deg), ``Fx`` = X (N/m, normal to the rotor plane, positive downwind) and
  ``Fy`` = -Y (N/m, in-plane, positive in the direction of rotation), for AeroDyn's
  ``BlOutNd`` nodes.

Inflow: :class:`SteadyWind` (InflowWind ``WindType = 1``): V(z) = V_hub (z / RefHt)^PLexp,
propagating along (cos d, -sin d, 0) with d = PropagationDir (InflowWind: "meteorological
rotation from aligned with X, positive rotates towards -Y").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero.bem import BEMOptions, BEMSolution, Stations, bem_solve
from harness.physics.aero.errors import AeroInputError, node_label
from harness.physics.aero.polars import PolarSet, wrap_angle

__all__ = [
    "SteadyWind",
    "RotorState",
    "WarmStart",
    "RotorResult",
    "RotorAero",
    "lump_line_loads",
    "transfer_line_loads",
    "rigid_rotor_geometry",
    "AD_OUT_NODES",
]

FloatArray = NDArray[np.float64]

#: AeroDyn ``BlOutNd`` of the reference runs (1-based AeroDyn node numbers of B1N1..B1N9).
AD_OUT_NODES: tuple[int, ...] = (3, 5, 7, 9, 11, 13, 15, 17, 18)


@dataclass(frozen=True)
class SteadyWind:
    """Steady power-law wind (InflowWind ``WindType = 1``).

    ``speed`` (m/s) at ``ref_height`` (m), shear exponent ``shear_exp`` (PLexp), and
    ``propagation_dir_deg`` (PropagationDir, deg; positive rotates the propagation direction
    from +x towards -y).  Points at or below the ground (z <= 0) get zero velocity.
    """

    speed: float
    ref_height: float = 90.0
    shear_exp: float = 0.0
    propagation_dir_deg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("speed", "ref_height", "shear_exp", "propagation_dir_deg"):
            if not np.isfinite(getattr(self, name)):
                raise AeroInputError(f"wind: {name} must be finite")
        if self.ref_height <= 0.0:
            raise AeroInputError(f"wind: reference height must be > 0, found {self.ref_height}")

    @property
    def direction(self) -> FloatArray:
        """Unit propagation direction (inertial)."""
        d = np.deg2rad(self.propagation_dir_deg)
        return np.array([np.cos(d), -np.sin(d), 0.0])

    def velocity(self, positions: ArrayLike) -> FloatArray:
        """Wind velocity (m/s) at ``positions`` (..., 3) (m)."""
        p = np.asarray(positions, dtype=float)
        z = p[..., 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(z > 0.0, z / self.ref_height, 0.0)
            mag = (
                self.speed * ratio**self.shear_exp
                if self.shear_exp != 0.0
                else np.where(z > 0.0, self.speed, 0.0)
            )
        return mag[..., None] * self.direction


@dataclass(frozen=True)
class RotorState:
    """Instantaneous rotor kinematics at AeroDyn's blade nodes (see module docstring).

    Shapes: ``positions``, ``velocities`` (B, N, 3); ``frames`` (B, N, 3, 3) (rows i1, i2, i3);
    ``pitch`` (B,) rad; ``hub_position`` (3,) m, the rotor apex; ``shaft_axis`` (3,) unit, downwind;
    ``rotor_speed`` rad/s; ``root_frames`` (B, 3, 3) or None (then ``frames[:, 0]``).
    """

    positions: FloatArray
    velocities: FloatArray
    frames: FloatArray
    pitch: FloatArray
    hub_position: FloatArray
    shaft_axis: FloatArray
    rotor_speed: float
    root_frames: FloatArray | None = None


class WarmStart(NamedTuple):
    """Solved inflow angles (B, N) and AeroDyn's ``ValidPhi`` flags, to pass to the next call."""

    phi: FloatArray
    valid: NDArray[np.bool_]


@dataclass
class RotorResult:
    """Output of :meth:`RotorAero.evaluate`.

    ``force`` (B, N, 3) N/m and ``moment`` (B, N, 3) N m/m: distributed aerodynamic loads at the
    AeroDyn nodes, inertial frame.  ``rotor`` holds the rotor channels with AeroDyn names and
    units (RtAeroCp, RtAeroCt, RtAeroCq, RtAeroFxh [N], RtAeroMxh [N-m], RtAeroPwr [W], RtTSR,
    RtVAvgxh [m/s], RtSkew [deg], RtArea [m^2], RtSpeed [rpm]).  ``force_hub``/``moment_hub``
    (3,) are the total load on the rotor about the apex (inertial).  ``bem`` has the per-node BEM
    quantities (B, N); ``vx``, ``vy``, ``r_local`` (B, N); ``theta`` (B, N) section angle (rad);
    ``psi_skew`` (B,) rad; ``warm`` the warm start for the next call; ``x_load``, ``y_load``
    (B, N) AeroDyn's X (normal) and Y (tangential, = -Fy) loads per unit length (N/m).
    """

    force: FloatArray
    moment: FloatArray
    rotor: dict[str, float]
    force_hub: FloatArray
    moment_hub: FloatArray
    bem: BEMSolution
    vx: FloatArray
    vy: FloatArray
    r_local: FloatArray
    theta: FloatArray
    psi_skew: FloatArray
    warm: WarmStart
    x_load: FloatArray
    y_load: FloatArray
    out_nodes: tuple[int, ...] = field(default=AD_OUT_NODES)

    def node_channels(self, blades: Sequence[int] = (0,)) -> dict[str, float]:
        """AeroDyn node channels ``B{k}N{m}{Alpha,AxInd,TnInd,Phi,Fx,Fy,Vx,Vy,Vrel,Cl,Cd,Cm}``.

        ``blades`` are 0-based; ``m`` counts ``out_nodes`` from 1 (B1N1 = AeroDyn node 3 by default).
        Units: Alpha, Phi in deg; Fx, Fy in N/m; Vx, Vy, Vrel in m/s.
        """
        b = self.bem
        out: dict[str, float] = {}
        x_load, y_load = self.x_load, self.y_load
        for k in blades:
            for m, nd in enumerate(self.out_nodes, start=1):
                j = nd - 1
                pre = f"B{k + 1}N{m}"
                out[pre + "Alpha"] = float(np.rad2deg(wrap_angle(b.phi[k, j] - self.theta[k, j])))
                out[pre + "AxInd"] = float(b.a[k, j])
                out[pre + "TnInd"] = float(b.ap[k, j])
                out[pre + "Phi"] = float(np.rad2deg(b.phi[k, j]))
                out[pre + "Fx"] = float(x_load[k, j])
                out[pre + "Fy"] = float(-y_load[k, j])
                out[pre + "Vx"] = float(self.vx[k, j])
                out[pre + "Vy"] = float(self.vy[k, j])
                out[pre + "Vrel"] = float(b.w[k, j])
                out[pre + "Cl"] = float(b.cl[k, j])
                out[pre + "Cd"] = float(b.cd[k, j])
                out[pre + "Cm"] = float(b.cm[k, j])
        return out


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product over the last axis (faster than ``np.cross`` for small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def lump_line_loads(
    positions: ArrayLike, f_line: ArrayLike, m_line: ArrayLike, lengths: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Lump piecewise-linear line loads onto the line's nodes (OpenFAST ``Lump_Line2_to_Point``).

    ``positions`` (..., N, 3) m; ``f_line``, ``m_line`` (..., N, 3) per unit length.  For each
    element (j, j+1) of length L (``lengths`` (N-1,), default |p_{j+1} - p_j|):
    F_j += L/6 (2 f_j + f_{j+1}), F_{j+1} += L/6 (f_j + 2 f_{j+1}), same for the moments, plus the
    zero-sum couple (L/12) (p_{j+1} - p_j) x (f_j + f_{j+1}) added at j and removed at j+1.  The
    result is the exact integral of the piecewise-linear load: sum F_j = int f ds and
    sum (p_j x F_j + M_j) = int (p x f + m) ds with p linear along each element.
    Returns point loads ``(F, M)`` (..., N, 3).
    """
    p = np.asarray(positions, dtype=float)
    f = np.asarray(f_line, dtype=float)
    m = np.asarray(m_line, dtype=float)
    dp = p[..., 1:, :] - p[..., :-1, :]
    L = (
        np.linalg.norm(dp, axis=-1)
        if lengths is None
        else np.broadcast_to(np.asarray(lengths, float), dp.shape[:-1])
    )
    w = (L / 6.0)[..., None]
    F = np.zeros(np.broadcast_shapes(f.shape, p.shape))
    M = np.zeros_like(F)
    F[..., :-1, :] += w * (2.0 * f[..., :-1, :] + f[..., 1:, :])
    F[..., 1:, :] += w * (f[..., :-1, :] + 2.0 * f[..., 1:, :])
    M[..., :-1, :] += w * (2.0 * m[..., :-1, :] + m[..., 1:, :])
    M[..., 1:, :] += w * (m[..., :-1, :] + 2.0 * m[..., 1:, :])
    couple = 0.5 * w * _cross(dp, f[..., :-1, :] + f[..., 1:, :])
    M[..., :-1, :] += couple
    M[..., 1:, :] -= couple
    return F, M


def _as_points(s: ArrayLike, axis: FloatArray, what: str) -> FloatArray:
    a = np.asarray(s, dtype=float)
    if a.ndim == 1:
        return a[:, None] * axis
    if a.ndim == 2 and a.shape[1] == 3:
        return a
    raise AeroInputError(f"{what}: expected spans (N,) or positions (N, 3), found shape {a.shape}")


def transfer_line_loads(
    aero_span: ArrayLike,
    f_line: ArrayLike,
    m_line: ArrayLike,
    struct_span: ArrayLike,
    struct_dr: ArrayLike | None = None,
    axis: ArrayLike = (0.0, 0.0, 1.0),
) -> tuple[FloatArray, FloatArray]:
    """Map line loads at the aero nodes onto structural nodes, conserving force and moment.

    As OpenFAST maps AeroDyn's Line2 load mesh onto ElastoDyn's blade point mesh
    (``Transfer_Line2_to_Point``, see :class:`harness.physics.mapping.LineToPointMap`): the line mesh
    is augmented with the projections of the structural nodes, the piecewise-linear loads are lumped
    onto the augmented nodes (:func:`lump_line_loads`), each lumped load is carried to the *nearest*
    structural node with the transfer moment (p_aero - p_struct) x F, and the point loads are divided
    by the structural element length dR to give loads per unit length (as ElastoDyn does with
    ``BladePtLoads / DRNodes``). The mapping is found from the spans along ``axis``.

    ``aero_span`` (N,) and ``struct_span`` (M,) are spans (m) along the unit vector ``axis`` of
    the load frame (default z = blade axis ``i3``), or (N, 3)/(M, 3) positions.  ``f_line``,
    ``m_line``: (..., N, 3) per unit length (N/m, N m/m).  ``struct_dr`` (M,) defaults to the
    lengths of cells centred on the structural nodes starting at ``aero_span[0]`` (ElastoDyn's
    DRNodes for its element-centre nodes); it requires 1-D spans.  Returns (..., M, 3) force and
    moment per unit length at the structural nodes; sum(F dR) equals the integrated line force
    and sum(q x F dR + M dR) the integrated moment about the origin, to rounding.
    """
    ax = np.asarray(axis, dtype=float)
    ax = ax / np.linalg.norm(ax)
    p = _as_points(aero_span, ax, "aero_span")
    q = _as_points(struct_span, ax, "struct_span")
    f = np.asarray(f_line, dtype=float)
    m = np.asarray(m_line, dtype=float)
    if f.shape[-2:] != p.shape or m.shape != f.shape:
        raise AeroInputError(
            f"transfer_line_loads: loads must have shape (..., {p.shape[0]}, 3), "
            f"found {f.shape} and {m.shape}"
        )
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(m))):
        raise AeroInputError("transfer_line_loads: line loads contain NaN or inf")
    if struct_dr is None:
        s = np.asarray(struct_span, dtype=float)
        if s.ndim != 1:
            raise AeroInputError("transfer_line_loads: struct_dr is required when positions (M, 3) are given")
        a0 = (
            float(np.asarray(aero_span, dtype=float).reshape(-1)[0])
            if np.asarray(aero_span).ndim == 1
            else 0.0
        )
        dr = np.empty(s.size)
        b = a0
        for i, si in enumerate(s):
            dr[i] = 2.0 * (si - b)
            b = b + dr[i]
    else:
        dr = np.asarray(struct_dr, dtype=float).reshape(-1)
    if dr.size != q.shape[0] or np.any(~np.isfinite(dr)) or np.any(dr <= 0.0):
        raise AeroInputError(
            f"transfer_line_loads: structural element lengths must be {q.shape[0]} positive "
            f"values, found {np.round(dr, 6).tolist()}"
        )
    from harness.physics.mapping import LineToPointMap

    lmap = LineToPointMap(p @ ax, q @ ax, dr)
    return lmap(p, f, m, q)


def _unit(v: ArrayLike, what: str) -> FloatArray:
    a = np.asarray(v, dtype=float).reshape(3)
    n = np.linalg.norm(a)
    if not np.isfinite(n) or n == 0.0:
        raise AeroInputError(f"{what} must be a finite non-zero vector")
    return a / n


def _check_nodes(name: str, arr: FloatArray, span: FloatArray) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = np.argwhere(bad)[0]
        k, j = int(idx[0]), int(idx[1])
        raise AeroInputError(f"{node_label(k, j, float(span[j]))}: {name} is not finite")


class RotorAero:
    """BEM rotor model of AeroDyn v15 for a rotor of identical straight blades.

    Parameters
    ----------
    span, chord, twist_deg, af_index:
        AeroDyn blade table (BlSpn m from the root, BlChord m, BlTwist deg, BlAFID - 1 0-based).
    polars:
        :class:`~harness.physics.aero.polars.PolarSet` indexed by ``af_index``.
    hub_radius:
        HubRad (m): the blade root lies ``hub_radius`` from the apex along the blade axis.
    n_blades, rho:
        Number of blades, air density (kg/m^3).
    options:
        :class:`~harness.physics.aero.bem.BEMOptions` (AeroDyn switches).
    out_nodes:
        1-based AeroDyn nodes reported as ``B{k}N{m}...`` channels (default the reference ``BlOutNd``).
    """

    def __init__(
        self,
        span: ArrayLike,
        chord: ArrayLike,
        twist_deg: ArrayLike,
        af_index: ArrayLike,
        polars: PolarSet,
        hub_radius: float,
        n_blades: int = 3,
        rho: float = 1.225,
        options: BEMOptions | None = None,
        out_nodes: Sequence[int] = AD_OUT_NODES,
    ) -> None:
        self.stations = Stations.from_blade(span, chord, twist_deg, af_index, hub_radius, n_blades)
        self.polars = polars
        polars.row_base(self.stations.af_index)  # validates airfoil indices
        self.span = self.stations.span
        self.twist = self.stations.twist[0].copy()
        self.chord = self.stations.chord[0].copy()
        self.hub_radius = float(hub_radius)
        self.n_blades = int(n_blades)
        if not np.isfinite(rho) or rho <= 0.0:
            raise AeroInputError(f"air density must be > 0, found {rho}")
        self.rho = float(rho)
        self.options = options or BEMOptions()
        nds = tuple(int(n) for n in out_nodes)
        if any(n < 1 or n > self.span.size for n in nds):
            raise AeroInputError(f"output nodes must lie in 1..{self.span.size}, found {nds}")
        self.out_nodes = nds
        self._lengths = np.diff(self.span)
        self._w_lump = (self._lengths / 6.0)[:, None]
        trap = np.zeros(self.span.size)
        trap[:-1] += 0.5 * self._lengths
        trap[1:] += 0.5 * self._lengths
        self._w_trap = trap[:, None]  # integral weights of a piecewise-linear function

    @property
    def n_nodes(self) -> int:
        """Number of AeroDyn nodes per blade."""
        return int(self.span.size)

    def evaluate(self, state: RotorState, wind: SteadyWind, warm: WarmStart | None = None) -> RotorResult:
        """Aerodynamic loads and AeroDyn outputs for one rotor state (all blades, all nodes)."""
        B, N = self.n_blades, self.n_nodes
        pos = np.asarray(state.positions, dtype=float)
        vel = np.asarray(state.velocities, dtype=float)
        frames = np.asarray(state.frames, dtype=float)
        for name, arr, shp in (
            ("position", pos, (B, N, 3)),
            ("velocity", vel, (B, N, 3)),
            ("frame", frames, (B, N, 3, 3)),
        ):
            if arr.shape != shp:
                raise AeroInputError(f"rotor state: {name} array must have shape {shp}, found {arr.shape}")
            if not np.isfinite(arr).all():
                _check_nodes(name, arr.reshape(B, N, -1), self.span)
        pitch = np.broadcast_to(np.asarray(state.pitch, dtype=float), (B,))
        if not np.isfinite(pitch).all():
            raise AeroInputError(f"blade {int(np.argmax(~np.isfinite(pitch))) + 1}: pitch is not finite")
        hub = np.asarray(state.hub_position, dtype=float).reshape(3)
        if not np.isfinite(hub).all():
            raise AeroInputError("rotor state: hub position is not finite")
        xs = _unit(state.shaft_axis, "rotor state: shaft axis")
        omega = float(state.rotor_speed)
        if not np.isfinite(omega):
            raise AeroInputError("rotor state: rotor speed is not finite")
        root = frames[:, 0] if state.root_frames is None else np.asarray(state.root_frames, dtype=float)
        if root.shape != (B, 3, 3) or not np.isfinite(root).all():
            raise AeroInputError(f"rotor state: root frames must be finite with shape {(B, 3, 3)}")

        # element frames (legacy NoSweepPitchTwist): keep the out-of-plane slope only.
        # first column of M = frames root^T: m0[k, j, a] = frames[k, j, a] . root_x[k]
        x0, y0, z0 = root[:, None, 0, :], root[:, None, 1, :], root[:, None, 2, :]
        m0 = frames @ root[:, None, 0, :, None]  # (B, N, 3, 1)
        m00, m10, m20 = m0[..., 0, 0], m0[..., 1, 0], m0[..., 2, 0]
        ty = np.arctan2(m20, np.hypot(m00, m10))
        cy, sy = np.cos(ty)[..., None], np.sin(ty)[..., None]
        xe = cy * x0 - sy * z0
        ze = sy * x0 + cy * z0
        theta = self.twist + pitch[:, None] - np.arctan2(-m10, m00)

        urel = wind.velocity(pos)
        urel -= vel
        vx = (urel * xe).sum(axis=-1)
        vy = urel[..., None, :] @ root[:, None, 1, :, None]
        vy = vy[..., 0, 0]
        d = pos - hub
        dx = d @ xs
        r_local = np.sqrt(np.maximum((d * d).sum(axis=-1) - dx * dx, 0.0))
        if not (r_local > 0.0).all():
            k, j = (int(i) for i in np.argwhere(~(r_local > 0.0))[0])
            raise AeroInputError(f"{node_label(k, j, float(self.span[j]))}: node lies on the rotor axis")

        # disk averages, skew angle and skew azimuth (DiskAvgValues, SetInputsForBEMT); 3-vectors in floats
        va = urel.reshape(-1, 3).mean(axis=0).tolist()
        x = xs.tolist()
        v_dot_x = va[0] * x[0] + va[1] * x[1] + va[2] * x[2]
        v_norm = math.sqrt(va[0] ** 2 + va[1] ** 2 + va[2] ** 2)
        chi0 = math.acos(min(max(v_dot_x / v_norm, -1.0), 1.0)) if v_norm > 0.0 else 0.0
        t = [v_dot_x * x[i] - va[i] for i in range(3)]
        t_n = math.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
        if t_n > 1e-12 * max(v_norm, 1.0):
            yd = np.array(t) / t_n
            zd = (
                np.array(
                    [va[1] * x[2] - va[2] * x[1], va[2] * x[0] - va[0] * x[2], va[0] * x[1] - va[1] * x[0]]
                )
                / t_n
            )
        else:  # no skew: any in-plane basis (the correction vanishes with chi0)
            zd = np.cross(xs, root[0, 2])
            zd = zd / np.linalg.norm(zd)
            yd = np.cross(zd, xs)
        zr = root[:, 2, :]
        psi = np.arctan2(-(zr @ yd), zr @ zd)
        r_tip = r_local.max(axis=1)
        r_max = float(r_tip.max())
        tsr = omega * r_max / v_dot_x if v_dot_x != 0.0 else 0.0

        sol = bem_solve(
            vx,
            vy,
            r_local,
            theta,
            self.stations,
            self.polars,
            self.options,
            chi0=chi0,
            psi_skew=psi[:, None],
            r_over_R=r_local / r_tip[:, None],
            tsr=tsr,
            phi_prev=None if warm is None else warm.phi,
            valid_prev=None if warm is None else warm.valid,
        )

        qc = (0.5 * self.rho) * self.chord * sol.w**2
        x_load = sol.cx * qc
        y_load = -sol.cy * qc
        force = x_load[..., None] * xe + y_load[..., None] * y0
        moment = (sol.cm * qc * self.chord)[..., None] * ze

        # exact integral of the piecewise-linear line loads (consistent lumping, see lump_line_loads;
        # its zero-sum couple does not change the totals and is omitted here)
        w = self._w_lump  # (N-1, 1): L / 6
        F = np.empty_like(force)
        F[:, :-1] = w * (2.0 * force[:, :-1] + force[:, 1:])
        F[:, -1] = 0.0
        F[:, 1:] += w * (force[:, :-1] + 2.0 * force[:, 1:])
        Ff = F.reshape(-1, 3)
        f_tot = Ff.sum(axis=0)
        S = d.reshape(-1, 3).T @ Ff  # sum_j d_j F_j^T; its antisymmetric part is sum d x F
        m_line = (self._w_trap * moment).reshape(-1, 3).sum(axis=0)
        m_tot = np.array([S[1, 2] - S[2, 1], S[2, 0] - S[0, 2], S[0, 1] - S[1, 0]]) + m_line
        fxh = float(f_tot @ xs)
        mxh = float(m_tot @ xs)
        pwr = omega * mxh
        area = math.pi * r_max**2
        rotor = {
            "RtAeroFxh": fxh,
            "RtAeroMxh": mxh,
            "RtAeroPwr": pwr,
            "RtTSR": tsr,
            "RtVAvgxh": v_dot_x,
            "RtSkew": math.degrees(chi0),
            "RtArea": area,
            "RtSpeed": omega * 30.0 / math.pi,
        }
        if abs(v_dot_x) < 0.04:
            rotor.update(RtAeroCp=0.0, RtAeroCt=0.0, RtAeroCq=0.0)
        else:
            den = 0.5 * self.rho * area * v_dot_x**2
            rotor.update(RtAeroCp=pwr / (den * v_dot_x), RtAeroCt=fxh / den, RtAeroCq=mxh / (den * r_max))
        return RotorResult(
            force=force,
            moment=moment,
            rotor=rotor,
            force_hub=f_tot,
            moment_hub=m_tot,
            bem=sol,
            vx=vx,
            vy=vy,
            r_local=r_local,
            theta=theta,
            psi_skew=psi,
            warm=WarmStart(sol.phi_state, sol.valid),
            x_load=x_load,
            y_load=y_load,
            out_nodes=self.out_nodes,
        )


def rigid_rotor_geometry(
    tip_rad: float,
    hub_rad: float,
    precone_deg: float,
    tilt_deg: float,
    overhang: float,
    hub_height: float,
    azimuth_deg: float,
    rot_speed_rpm: float,
    pitch_deg: float | ArrayLike,
    aero_span: ArrayLike,
    n_blades: int = 3,
) -> RotorState:
    """Undeflected rotor kinematics of a rigid turbine with fixed tower and zero yaw (ElastoDyn geometry).

    ElastoDyn definitions: shaft axis c1 = cos(tilt) d1 + sin(tilt) d2 (d1 downwind, d2 up; the
    NREL 5MW ShftTilt = -5 deg points the shaft's downwind end down), the apex lies ``overhang``
    (m, negative upwind) along c1 from the yaw axis and ``hub_height`` (m) above the ground, i.e.
    at (overhang cos(tilt), 0, hub_height) [for the NREL 5MW: TowerHt + Twr2Shft + OverHang
    sin(tilt) = 87.6 + 1.96256 + 0.43745 = 90.000 m].  Blade K (0-based) has azimuth
    psi_K = azimuth + 360 K / B deg (0 = blade pointing up, positive about +c1); its in-plane radial
    direction is g = cos(psi) c2 + sin(psi) c3 with c2 = -sin(tilt) d1 + cos(tilt) d2, c3 = c1 x c2, and with
    precone beta the blade axis is i3 = sin(beta) c1 + cos(beta) g (negative precone tilts the
    blades upwind), i1 = cos(beta) c1 - sin(beta) g, i2 = i3 x i1.  Node j sits at
    apex + (hub_rad + aero_span[j]) i3 and moves with v = Omega c1 x (p - apex).
    ``tip_rad`` is only checked against hub_rad + aero_span[-1].  ``pitch_deg`` is scalar or (B,).
    """
    span = np.asarray(aero_span, dtype=float).reshape(-1)
    if abs(hub_rad + span[-1] - tip_rad) > 1e-3 * tip_rad:
        raise AeroInputError(
            f"tip radius {tip_rad} m does not match hub radius + last span {hub_rad + span[-1]} m"
        )
    t = np.deg2rad(tilt_deg)
    beta = np.deg2rad(precone_deg)
    c1 = np.array([np.cos(t), 0.0, np.sin(t)])
    c2 = np.array([-np.sin(t), 0.0, np.cos(t)])
    c3 = np.cross(c1, c2)
    apex = np.array([overhang * np.cos(t), 0.0, hub_height])
    omega = rot_speed_rpm * np.pi / 30.0
    psi = np.deg2rad(azimuth_deg + 360.0 * np.arange(n_blades) / n_blades)
    g = np.cos(psi)[:, None] * c2 + np.sin(psi)[:, None] * c3
    i3 = np.sin(beta) * c1 + np.cos(beta) * g
    i1 = np.cos(beta) * c1 - np.sin(beta) * g
    i2 = np.cross(i3, i1)
    root = np.stack([i1, i2, i3], axis=1)  # (B, 3, 3) rows
    pos = apex + (hub_rad + span)[None, :, None] * i3[:, None, :]
    vel = omega * np.cross(c1, pos - apex)
    frames = np.broadcast_to(root[:, None], (n_blades, span.size, 3, 3)).copy()
    pitch = np.deg2rad(np.broadcast_to(np.asarray(pitch_deg, dtype=float), (n_blades,))).copy()
    return RotorState(
        positions=pos,
        velocities=vel,
        frames=frames,
        pitch=pitch,
        hub_position=apex,
        shaft_axis=c1,
        rotor_speed=omega,
        root_frames=root,
    )
