"""The rotor kinematics every structural backend hands to the shared aerodynamics.

A backend describes the instantaneous rotor with a :class:`RotorState` (node positions, velocities and
frames at AeroDyn's blade nodes); :meth:`harness.physics.aero.rotor.RotorAero.evaluate` turns it into loads.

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
* ``positions`` and ``velocities`` are those of AeroDyn's nodes, i.e. of the aerodynamic centres: with
  offsets ``BlCrvAC``, ``BlSwpAC`` they lie off the pitch axis, where OpenFAST's Line2-to-Line2 motion mapping
  puts them (:class:`harness.physics.mapping.Line2MotionMap`). The curvature angle ``BlCrvAng`` is a
  property of the blade (:class:`harness.physics.aero.rotor.RotorAero`), not of the state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero.errors import AeroInputError

__all__ = ["RotorState", "WarmStart", "rigid_rotor_geometry"]

FloatArray = NDArray[np.float64]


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
    offsets: ArrayLike | None = None,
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
    apex + (hub_rad + aero_span[j]) i3 + BlCrvAC_j j1 + BlSwpAC_j j2 (``offsets`` (N, 2), m; None = 0) with
    the pitched axes j1 = cos(theta_p) i1 - sin(theta_p) i2, j2 = sin(theta_p) i1 + cos(theta_p) i2
    (ElastoDyn SetCoordSy; AeroDyn's offsets are given at zero pitch and turn with it) and moves with
    v = Omega c1 x (p - apex).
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
    pitch = np.deg2rad(np.broadcast_to(np.asarray(pitch_deg, dtype=float), (n_blades,))).copy()
    pos = apex + (hub_rad + span)[None, :, None] * i3[:, None, :]
    if offsets is not None:
        off = np.asarray(offsets, dtype=float).reshape(span.size, 2)
        cp, sp = np.cos(pitch)[:, None], np.sin(pitch)[:, None]
        j1, j2 = cp * i1 - sp * i2, sp * i1 + cp * i2
        pos = pos + off[None, :, 0, None] * j1[:, None, :] + off[None, :, 1, None] * j2[:, None, :]
    vel = omega * np.cross(c1, pos - apex)
    frames = np.broadcast_to(root[:, None], (n_blades, span.size, 3, 3)).copy()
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
