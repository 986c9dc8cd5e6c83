"""Outputs of the shared rotor aerodynamics with AeroDyn's names and units (AeroDyn v15
``AeroDyn_IO.f90`` ``Calc_WriteOutput``).

Rotor channels: the line loads are integrated as AeroDyn's Line2 mesh does (``Lump_Line2_to_Point``, then
point-to-point transfer to the hub; :class:`harness.physics.mapping.Line2Lumping`): the exact integral of
the piecewise-linear line loads, with element lengths from the reference span and moment arms ``d_j`` from
the apex to the current node positions, ``F = sum_j F_j``, ``M = sum_j (d_j x F_j + M_j)``. Then
RtAeroFxh = F . x_s (N), RtAeroMxh = M . x_s (N m), RtAeroPwr = Omega RtAeroMxh (W), RtArea = pi r_max^2,
RtAeroCp = P / (rho/2 A V_dot_x^3), RtAeroCt = Fxh / (rho/2 A V_dot_x^2),
RtAeroCq = Mxh / (rho/2 A V_dot_x^2 r_max) (zero when |V_dot_x| < 0.04 m/s), RtTSR, RtVAvgxh = V_dot_x (m/s),
RtSkew (deg), RtSpeed (rpm).

Node channels ``B{k}N{m}Alpha`` (deg, phi - theta in [-180, 180)), ``AxInd``, ``TnInd``, ``Phi`` (deg),
``Fx`` = X (N/m, normal to the rotor plane, positive downwind), ``Fy`` = -Y (N/m, in-plane, positive in the
direction of rotation), ``Vx``, ``Vy``, ``Vrel`` (m/s), ``Cl``, ``Cd``, ``Cm``, for AeroDyn's ``BlOutNd``
nodes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from harness.physics.aero.bem import BEMSolution
from harness.physics.aero.polars import wrap_angle
from harness.physics.aero.rotor_state import WarmStart
from harness.physics.mapping import Line2Lumping

__all__ = ["RotorResult", "hub_loads", "rotor_channels"]

FloatArray = NDArray[np.float64]

@dataclass
class RotorResult:
    """Output of :meth:`harness.physics.aero.rotor.RotorAero.evaluate`.

    ``force`` (B, N, 3) N/m and ``moment`` (B, N, 3) N m/m: distributed aerodynamic loads at the
    AeroDyn nodes, inertial frame.  ``rotor`` holds the rotor channels with AeroDyn names and
    units (RtAeroCp, RtAeroCt, RtAeroCq, RtAeroFxh [N], RtAeroMxh [N-m], RtAeroPwr [W], RtTSR,
    RtVAvgxh [m/s], RtSkew [deg], RtArea [m^2], RtSpeed [rpm]).  ``force_hub``/``moment_hub``
    (3,) are the total load on the rotor about the apex (inertial).  ``bem`` has the per-node BEM
    quantities (B, N); ``vx``, ``vy``, ``r_local`` (B, N); ``theta`` (B, N) section angle (rad);
    ``psi_skew`` (B,) rad; ``warm`` the warm start for the next call; ``x_load``, ``y_load``
    (B, N) AeroDyn's X (normal) and Y (tangential, = -Fy) loads per unit length (N/m); ``inflow`` (B, N, 3)
    the undisturbed wind (m/s, inertial) at the nodes.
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
    out_nodes: tuple[int, ...] = field(default=())
    inflow: FloatArray | None = None

    def node_channels(self, blades: Sequence[int] = (0,)) -> dict[str, float]:
        """AeroDyn node channels ``B{k}N{m}{Alpha,AxInd,TnInd,Phi,Fx,Fy,Vx,Vy,Vrel,Cl,Cd,Cm}``.

        ``blades`` are 0-based; ``m`` counts ``out_nodes`` (AeroDyn's ``BlOutNd``) from 1.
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


def hub_loads(lumping: Line2Lumping, force: FloatArray, moment: FloatArray, arm: FloatArray
              ) -> tuple[FloatArray, FloatArray]:
    """Total aerodynamic force (N) and moment about the apex (N m), (3,) each, of the line loads ``force``
    (B, N, 3) N/m and ``moment`` (B, N, 3) N m/m with moment arms ``arm`` (B, N, 3) m from the apex.

    The lumping's zero-sum couple does not change the totals and is left out.
    """
    f_pt = lumping.lump(force).reshape(-1, 3)
    f_tot = f_pt.sum(axis=0)
    s = arm.reshape(-1, 3).T @ f_pt  # sum_j d_j F_j^T; its antisymmetric part is sum d x F
    m_line = lumping.lump(moment).reshape(-1, 3).sum(axis=0)
    m_tot = np.array([s[1, 2] - s[2, 1], s[2, 0] - s[0, 2], s[0, 1] - s[1, 0]]) + m_line
    return f_tot, m_tot


def rotor_channels(f_tot: FloatArray, m_tot: FloatArray, shaft_axis: FloatArray, omega: float, tsr: float,
                   v_dot_x: float, chi0: float, r_max: float, rho: float) -> dict[str, float]:
    """AeroDyn's rotor channels (module docstring) from the hub loads ``f_tot``, ``m_tot``, the shaft axis
    ``x_s``, rotor speed ``omega`` (rad/s), tip-speed ratio, disk-averaged axial wind ``v_dot_x`` (m/s),
    skew ``chi0`` (rad), largest node radius ``r_max`` (m) and air density ``rho`` (kg/m^3)."""
    fxh = float(f_tot @ shaft_axis)
    mxh = float(m_tot @ shaft_axis)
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
        den = 0.5 * rho * area * v_dot_x**2
        rotor.update(RtAeroCp=pwr / (den * v_dot_x), RtAeroCt=fxh / den, RtAeroCq=mxh / (den * r_max))
    return rotor
