"""Rotor-level aerodynamics shared by every structural backend.

One aero model serves all backends, so differences between backends come from the structure alone. A
backend describes the instantaneous rotor with a :class:`~harness.physics.aero.rotor_state.RotorState`
(conventions in :mod:`harness.physics.aero.rotor_state`); :meth:`RotorAero.evaluate` solves the BEM
(:mod:`harness.physics.aero.bem`) and returns distributed loads plus AeroDyn-named outputs
(:mod:`harness.physics.aero.rotor_outputs`).

What is computed (AeroDyn v15 ``AeroDyn.f90``/``BEMT.f90``, ``BEM_Mod = 1`` legacy blade-element frame)
---------------------------------------------------------------------------------------------------------
* ``Calculate_MeshOrientation_NoSweepPitchTwist``: the blade-element frame of node j keeps only
  the out-of-plane slope: with M = frames[k, j] root_frames[k]^T = Rz(tz) Ry(ty) Rx(tx)
  (NWTC ``EulerExtract`` convention, passive rotations), the element frame is Ry(ty) root
  and the section angle theta = pitch + twist - tz.
* ``AD_CalcWind_Rotor``: the undisturbed wind V_wind(t, p) of every node at its own current (deflected)
  position p and the time t of the structural state, from a wind field of :mod:`harness.physics.inflow`
  (InflowWind: steady, uniform file or TurbSim full field); no tower influence (``TwrPotent = 0``).
* ``SetInputsForBEMT``: relative velocity U_rel = V_wind(t, p) - v_struct at the node (aero-elastic
  coupling), Vx = U_rel . x_e, Vy = U_rel . y_e; r = distance of the node from the shaft axis (``rLocal``).
* ``DiskAvgValues``: V_avg = mean of V_wind over all nodes - mean of v_struct
  (:func:`harness.physics.inflow.rotor_average.rotor_average_wind`), V_dot_x = V_avg . x_s (``RtVAvgxh``),
  skew chi0 = acos(V_dot_x / |V_avg|), skew azimuth psi_s = atan2(-z_root . y_d, z_root . z_d) with
  y_d = (V_dot_x x_s - V_avg) / |.|, z_d = V_avg x x_s / |.|; TSR = rotor_speed r_max / V_dot_x.
* ``SetOutputsFromBEMT``: per unit length, X = Cx q c along x_e, Y = -Cy q c along y_e,
  pitching moment Cm q c^2 about z_e (``UseBlCm``), q = rho W^2 / 2 (N/m, N m/m).
* ``Calc_WriteOutput``: rotor and node channels, :mod:`harness.physics.aero.rotor_outputs`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero.bem import BEMOptions, BEMSolution, Stations, bem_solve
from harness.physics.aero.errors import AeroInputError, node_label
from harness.physics.aero.polars import PolarSet
from harness.physics.aero.rotor_outputs import RotorResult, hub_loads, rotor_channels
from harness.physics.aero.rotor_state import RotorState, WarmStart, rigid_rotor_geometry
from harness.physics.inflow.base import WindField
from harness.physics.inflow.rotor_average import rotor_average_wind
from harness.physics.mapping import Line2Lumping

__all__ = [
    "BEMSolver",
    "RotorAero",
    "RotorResult",
    "RotorState",
    "WarmStart",
    "rigid_rotor_geometry",
]

FloatArray = NDArray[np.float64]

#: The signature of :func:`harness.physics.aero.bem.bem_solve` (the reference
#: :func:`harness.physics.aero.bem_reference.bem_solve_reference` has it too).
BEMSolver = Callable[..., BEMSolution]


class _CheckedState(NamedTuple):
    """The arrays of a :class:`RotorState` after the checks of :meth:`RotorAero.evaluate`."""

    pos: FloatArray      # (B, N, 3) m
    vel: FloatArray      # (B, N, 3) m/s
    frames: FloatArray   # (B, N, 3, 3)
    pitch: FloatArray    # (B,) rad
    hub: FloatArray      # (3,) m
    xs: FloatArray       # (3,) unit shaft axis
    omega: float         # rad/s
    root: FloatArray     # (B, 3, 3)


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


def _check_state(state: RotorState, n_blades: int, span: FloatArray) -> _CheckedState:
    """Shapes and finiteness of every array of ``state`` (errors name the blade and node)."""
    B, N = n_blades, span.size
    pos = np.asarray(state.positions, dtype=float)
    vel = np.asarray(state.velocities, dtype=float)
    frames = np.asarray(state.frames, dtype=float)
    for name, arr, shp in (("position", pos, (B, N, 3)), ("velocity", vel, (B, N, 3)),
                           ("frame", frames, (B, N, 3, 3))):
        if arr.shape != shp:
            raise AeroInputError(f"rotor state: {name} array must have shape {shp}, found {arr.shape}")
        if not np.isfinite(arr).all():
            _check_nodes(name, arr.reshape(B, N, -1), span)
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
    return _CheckedState(pos, vel, frames, pitch, hub, xs, omega, root)


def _element_frames(frames: FloatArray, root: FloatArray, twist: FloatArray, pitch: FloatArray,
                    curve: FloatArray | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``NoSweepPitchTwist`` element axes ``x_e``, ``z_e`` (B, N, 3) and section angle theta (B, N) rad.

    AeroDyn's node orientation is ``O = Rz(-twist) Ry(curve) Rz(-pitch) D root`` (``EulerConstruct`` of
    Init_u's reference orientation ``(0, BlCrvAng, -BlTwist)`` applied to the motion mapped from the
    structure: the pitched, deflected frame; ``D = frames root^T`` the elastic rotation, passive
    matrices). With ``M = O root^T = Rz(tz) Ry(ty) Rx(tx)`` (``EulerExtract``), only the first column of
    ``M`` is needed: ``ty = atan2(M20, hypot(M00, M10))`` (cant) and ``theta = -tz = -atan2(-M10, M00)``;
    the element frame is ``Ry(ty) root``: ``x_e = cos(ty) x0 - sin(ty) z0``, ``z_e = sin(ty) x0 + cos(ty)
    z0``. Without curvature the z-rotations commute with ``Rz(tz_D)`` of ``D`` and ``theta = twist + pitch -
    tz_D`` exactly.
    """
    # first column of D = frames root^T: m0[k, j, a] = frames[k, j, a] . root_x[k]
    x0, z0 = root[:, None, 0, :], root[:, None, 2, :]
    m0 = frames @ root[:, None, 0, :, None]  # (B, N, 3, 1)
    m00, m10, m20 = m0[..., 0, 0], m0[..., 1, 0], m0[..., 2, 0]
    if curve is None:
        ty = np.arctan2(m20, np.hypot(m00, m10))
        theta = twist + pitch[:, None] - np.arctan2(-m10, m00)
    else:
        cp, sp = np.cos(pitch)[:, None], np.sin(pitch)[:, None]
        v0, v1 = cp * m00 - sp * m10, sp * m00 + cp * m10          # Rz(-pitch) m0
        cc, sc = np.cos(curve), np.sin(curve)
        w0, w2 = cc * v0 - sc * m20, sc * v0 + cc * m20            # Ry(curve) v
        ty = np.arctan2(w2, np.hypot(w0, v1))
        theta = twist - np.arctan2(-v1, w0)                         # Rz(-twist) leaves the z row alone
    cy, sy = np.cos(ty)[..., None], np.sin(ty)[..., None]
    xe = cy * x0 - sy * z0
    ze = sy * x0 + cy * z0
    return xe, ze, theta


def _disk_averages(v_avg: FloatArray, xs: FloatArray, root: FloatArray) -> tuple[float, float, FloatArray]:
    """``DiskAvgValues``: ``(V_dot_x (m/s), chi0 (rad), psi_s (B,) rad)`` of the disk-averaged relative wind
    ``v_avg`` (3,) (module docstring); 3-vectors as Python floats (faster than numpy for one vector)."""
    va = v_avg.tolist()
    x = xs.tolist()
    v_dot_x = va[0] * x[0] + va[1] * x[1] + va[2] * x[2]
    v_norm = math.sqrt(va[0] ** 2 + va[1] ** 2 + va[2] ** 2)
    chi0 = math.acos(min(max(v_dot_x / v_norm, -1.0), 1.0)) if v_norm > 0.0 else 0.0
    t = [v_dot_x * x[i] - va[i] for i in range(3)]
    t_n = math.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
    if t_n > 1e-12 * max(v_norm, 1.0):
        yd = np.array(t) / t_n
        zd = np.array([va[1] * x[2] - va[2] * x[1], va[2] * x[0] - va[0] * x[2], va[0] * x[1] - va[1] * x[0]]) / t_n
    else:  # no skew: any in-plane basis (the correction vanishes with chi0)
        zd = np.cross(xs, root[0, 2])
        zd = zd / np.linalg.norm(zd)
        yd = np.cross(zd, xs)
    zr = root[:, 2, :]
    psi = np.arctan2(-(zr @ yd), zr @ zd)
    return v_dot_x, chi0, psi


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
        1-based AeroDyn nodes reported as ``B{k}N{m}...`` channels (AeroDyn's ``BlOutNd``; default none).
    offsets:
        (N, 2) aerodynamic-centre offsets ``BlCrvAC`` (out of plane, positive downwind) and ``BlSwpAC`` (in
        plane, positive opposite to the rotation) (m) of the blade at zero pitch, or None (on the pitch
        axis). The backends place the nodes there (:class:`harness.physics.mapping.Line2MotionMap`); here they
        set the Prandtl distances (:meth:`Stations.from_blade`) and the reference element lengths of the
        load integration (3-D distances of the nodes, as AeroDyn's Line2 mesh).
    curve_deg:
        (N,) AeroDyn's curvature angle ``BlCrvAng`` (deg) of the reference node orientation, or None (0).
    solver:
        The BEM solve (default the compiled :func:`~harness.physics.aero.bem.bem_solve`); the tests pass
        the numpy reference :func:`~harness.physics.aero.bem_reference.bem_solve_reference` as an oracle.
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
        out_nodes: Sequence[int] = (),
        solver: BEMSolver = bem_solve,
        offsets: ArrayLike | None = None,
        curve_deg: ArrayLike | None = None,
    ) -> None:
        self.stations = Stations.from_blade(span, chord, twist_deg, af_index, hub_radius, n_blades, offsets)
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
        self.solver = solver
        self.offsets = np.zeros((self.span.size, 2)) if offsets is None else np.asarray(offsets, dtype=float)
        ref = np.column_stack([self.offsets, self.span])
        self._lumping = Line2Lumping(np.linalg.norm(np.diff(ref, axis=0), axis=1) if self.offsets.any()
                                     else np.diff(self.span))
        crv = np.zeros(self.span.size) if curve_deg is None else np.asarray(curve_deg, dtype=float).reshape(-1)
        if crv.shape != self.span.shape or not np.all(np.isfinite(crv)):
            raise AeroInputError(f"curvature angles must be {self.span.size} finite values, found shape {crv.shape}")
        self.curve = np.deg2rad(crv) if crv.any() else None

    @property
    def n_nodes(self) -> int:
        """Number of AeroDyn nodes per blade."""
        return int(self.span.size)

    def evaluate(self, state: RotorState, wind: WindField, warm: WarmStart | None = None, *, t: float
                 ) -> RotorResult:
        """Aerodynamic loads and AeroDyn outputs for one rotor state at time ``t`` (s) in ``wind`` (all blades,
        all nodes; every node sees the wind at its own position at ``t``)."""
        st = _check_state(state, self.n_blades, self.span)
        xe, ze, theta = _element_frames(st.frames, st.root, self.twist, st.pitch, self.curve)
        y0 = st.root[:, None, 1, :]
        inflow = wind.velocity(t, st.pos)
        v_avg = rotor_average_wind(inflow, st.vel)
        urel = inflow - st.vel
        vx = (urel * xe).sum(axis=-1)
        vy = (urel[..., None, :] @ st.root[:, None, 1, :, None])[..., 0, 0]
        d = st.pos - st.hub
        dx = d @ st.xs
        r_local = np.sqrt(np.maximum((d * d).sum(axis=-1) - dx * dx, 0.0))
        if not (r_local > 0.0).all():
            k, j = (int(i) for i in np.argwhere(~(r_local > 0.0))[0])
            raise AeroInputError(f"{node_label(k, j, float(self.span[j]))}: node lies on the rotor axis")
        v_dot_x, chi0, psi = _disk_averages(v_avg, st.xs, st.root)
        r_tip = r_local.max(axis=1)
        r_max = float(r_tip.max())
        tsr = st.omega * r_max / v_dot_x if v_dot_x != 0.0 else 0.0
        sol = self.solver(vx, vy, r_local, theta, self.stations, self.polars, self.options, chi0=chi0,
                          psi_skew=psi[:, None], r_over_R=r_local / r_tip[:, None], tsr=tsr,
                          phi_prev=None if warm is None else warm.phi,
                          valid_prev=None if warm is None else warm.valid)
        qc = (0.5 * self.rho) * self.chord * sol.w**2
        x_load = sol.cx * qc
        y_load = -sol.cy * qc
        force = x_load[..., None] * xe + y_load[..., None] * y0
        moment = (sol.cm * qc * self.chord)[..., None] * ze
        f_tot, m_tot = hub_loads(self._lumping, force, moment, d)
        rotor = rotor_channels(f_tot, m_tot, st.xs, st.omega, tsr, v_dot_x, chi0, r_max, self.rho)
        return RotorResult(force=force, moment=moment, rotor=rotor, force_hub=f_tot, moment_hub=m_tot, bem=sol,
                           vx=vx, vy=vy, r_local=r_local, theta=theta, psi_skew=psi,
                           warm=WarmStart(sol.phi_state, sol.valid), x_load=x_load, y_load=y_load,
                           out_nodes=self.out_nodes, inflow=inflow)
