"""The modal blades' per-step line-mesh motion and load projection in compiled kernels (numba), for the compiled
loads of :class:`backends.exudyn.coupling.StepLoads` (issue 16): the equations of
:meth:`backends.exudyn.modal_blades.ModalBlades.kinematics` and
:meth:`~backends.exudyn.modal_blades.ModalBlades.apply_point_loads` (the numpy path, ``aero_kernel=numpy``, which
tests/backends/exudyn/test_compiled_loads.py holds equal to these to rounding; a change of those equations must
be made in both).

Motion of mesh node J of blade k (ElastoDyn's shape functions with the axial reduction S, ED.f90:6979-6987): with
the floating frame's origin ``r_0``, velocity ``v_0``, angular velocity ``omega``, rotation ``A = [j1 j2 j3]`` and
the modal coordinates ``q``, rates ``qd``,

* ``p = r_0 + A (Phi_J q, Psi_J q, x_J - 1/2 q^T S_J q)``,
* ``v = v_0 + omega x (p - r_0) + A (Phi_J qd, Psi_J qd, -q^T S_J qd)``,
* the elastic rotation ``A (-Psi'_J q, Phi'_J q, 0)``, the section's angular velocity
  ``omega + A (-Psi'_J qd, Phi'_J qd, 0)``, the coned frame ``A Rz(-pitch)^T``.

Point loads ``F_J``, ``M_J`` (N, N m, inertial) at the structural nodes: the resultant at the floating frame, the
moment ``sum (p_J - r_0) x F_J + M_J`` about it and the modal forces
``f_a = sum_J [Phi_J,a F_J.j1 + Psi_J,a F_J.j2 - (S_J q)_a F_J.j3 - Psi'_J,a M_J.j1 + Phi'_J,a M_J.j2]``
(ElastoDyn's ``PLinVelES . FSAero + PAngVelEM . MMAero``, ED.f90:8240-8346).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from backends.exudyn.extrapolation import join_generalized, split_generalized
from backends.exudyn.modal_blades import BladeKinematics, hub_motion

__all__ = ["apply_modal_loads", "modal_kinematics"]


@njit(cache=True)
def mesh_motion(r0, v0, w, a, q, qd, pitch, span, phi, psi, dphi, dpsi, axred, pos, vel, rot, omega, coned):
    """The line-mesh motion (module docstring) of every blade into ``pos``, ``vel``, ``rot``, ``omega``
    (B, M, 3) and ``coned`` (B, 3, 3); ``r0``, ``v0``, ``w`` (B, 3), ``a`` (B, 3, 3), ``q``, ``qd`` (B, n), mesh
    tables ``span`` (M,), ``phi`` ... ``dpsi`` (n, M), ``axred`` (n, n, M)."""
    nb, nm, nq = r0.shape[0], span.shape[0], q.shape[1]
    for k in range(nb):
        for m in range(nm):
            x1 = x2 = v1 = v2 = r1 = r2 = o1 = o2 = 0.0
            qsq = qsqd = 0.0
            for i in range(nq):
                x1 += q[k, i] * phi[i, m]
                x2 += q[k, i] * psi[i, m]
                v1 += qd[k, i] * phi[i, m]
                v2 += qd[k, i] * psi[i, m]
                r1 += q[k, i] * dpsi[i, m]
                r2 += q[k, i] * dphi[i, m]
                o1 += qd[k, i] * dpsi[i, m]
                o2 += qd[k, i] * dphi[i, m]
                sq = 0.0
                for j in range(nq):
                    sq += axred[j, i, m] * q[k, j]
                qsq += sq * q[k, i]
                qsqd += sq * qd[k, i]
            x3 = span[m] - 0.5 * qsq
            v3 = -qsqd
            rel = np.empty(3)
            for x in range(3):
                rel[x] = x1 * a[k, x, 0] + x2 * a[k, x, 1] + x3 * a[k, x, 2]
                pos[k, m, x] = r0[k, x] + rel[x]
                rot[k, m, x] = -r1 * a[k, x, 0] + r2 * a[k, x, 1]
                omega[k, m, x] = w[k, x] - o1 * a[k, x, 0] + o2 * a[k, x, 1]
            vel[k, m, 0] = v0[k, 0] + (w[k, 1] * rel[2] - w[k, 2] * rel[1])
            vel[k, m, 1] = v0[k, 1] + (w[k, 2] * rel[0] - w[k, 0] * rel[2])
            vel[k, m, 2] = v0[k, 2] + (w[k, 0] * rel[1] - w[k, 1] * rel[0])
            for x in range(3):
                vel[k, m, x] += v1 * a[k, x, 0] + v2 * a[k, x, 1] + v3 * a[k, x, 2]
        c, s = math.cos(pitch[k]), math.sin(pitch[k])
        for x in range(3):
            coned[k, x, 0] = c * a[k, x, 0] + s * a[k, x, 1]
            coned[k, x, 1] = -s * a[k, x, 0] + c * a[k, x, 1]
            coned[k, x, 2] = a[k, x, 2]


@njit(cache=True)
def modal_loads(forces, moments, scale, pos, a, q, phi, psi, dphi, dpsi, axred, f_tot, m_tot, modal):
    """The resultants ``f_tot``, ``m_tot`` (B, 3) and modal forces ``modal`` (B, n) (module docstring) of the
    point loads ``scale_J forces``, ``scale_J moments`` (B, M, 3) at the structural nodes (mesh nodes 1..M of
    ``pos`` (B, M + 2, 3)); ``phi`` ... ``dpsi`` (n, M) and ``axred`` (n, n, M) at the structural nodes."""
    nb, ns, nq = forces.shape[0], forces.shape[1], q.shape[1]
    for k in range(nb):
        for x in range(3):
            f_tot[k, x] = 0.0
            m_tot[k, x] = 0.0
        for i in range(nq):
            modal[k, i] = 0.0
        for m in range(ns):
            f0, f1, f2 = scale[m] * forces[k, m, 0], scale[m] * forces[k, m, 1], scale[m] * forces[k, m, 2]
            n0, n1, n2 = scale[m] * moments[k, m, 0], scale[m] * moments[k, m, 1], scale[m] * moments[k, m, 2]
            d0 = pos[k, m + 1, 0] - pos[k, 0, 0]
            d1 = pos[k, m + 1, 1] - pos[k, 0, 1]
            d2 = pos[k, m + 1, 2] - pos[k, 0, 2]
            f_tot[k, 0] += f0
            f_tot[k, 1] += f1
            f_tot[k, 2] += f2
            m_tot[k, 0] += d1 * f2 - d2 * f1 + n0
            m_tot[k, 1] += d2 * f0 - d0 * f2 + n1
            m_tot[k, 2] += d0 * f1 - d1 * f0 + n2
            fl0 = f0 * a[k, 0, 0] + f1 * a[k, 1, 0] + f2 * a[k, 2, 0]
            fl1 = f0 * a[k, 0, 1] + f1 * a[k, 1, 1] + f2 * a[k, 2, 1]
            fl2 = f0 * a[k, 0, 2] + f1 * a[k, 1, 2] + f2 * a[k, 2, 2]
            ml0 = n0 * a[k, 0, 0] + n1 * a[k, 1, 0] + n2 * a[k, 2, 0]
            ml1 = n0 * a[k, 0, 1] + n1 * a[k, 1, 1] + n2 * a[k, 2, 1]
            for i in range(nq):
                sq = 0.0
                for j in range(nq):
                    sq += axred[i, j, m] * q[k, j]
                modal[k, i] += (fl0 * phi[i, m] + fl1 * psi[i, m] - sq * fl2 - ml0 * dpsi[i, m]
                                + ml1 * dphi[i, m])


def _node_states(blades: Any) -> tuple[np.ndarray, ...]:
    """``r_0, v_0, omega`` (B, 3), ``A`` (B, 3, 3), ``q``, ``qd`` (B, n) of every blade's floating frame and modal
    node in the current configuration (Exudyn's node outputs)."""
    import exudyn as exu

    mbs = blades.model.mbs
    ov, cur = exu.OutputVariableType, exu.ConfigurationType.Current
    get = mbs.GetNodeOutput
    out = []
    for attr, var in (("node_ref", ov.Position), ("node_ref", ov.Velocity), ("node_ref", ov.AngularVelocity),
                      ("node_ref", ov.RotationMatrix), ("node_modal", ov.Coordinates),
                      ("node_modal", ov.Coordinates_t)):
        out.append(np.array([get(getattr(b, attr), var, cur) for b in blades.bodies]))
    out[3] = out[3].reshape(-1, 3, 3)
    return tuple(out)


def modal_kinematics(blades: Any) -> BladeKinematics:
    """:meth:`backends.exudyn.modal_blades.ModalBlades.kinematics` of ``blades`` on :func:`mesh_motion`."""
    import exudyn as exu

    r0, v0, w, a, q, qd = _node_states(blades)
    w = np.ascontiguousarray(blades.aero_frame_rate(w, a))
    mesh = blades._mesh
    nb, nm = r0.shape[0], mesh["span"].size
    pos, vel, rot, omega = (np.empty((nb, nm, 3)) for _ in range(4))
    coned = np.empty((nb, 3, 3))
    pitch = np.asarray(blades.pitch, dtype=float).copy()
    mesh_motion(r0, v0, w, a, q, qd, pitch, mesh["span"], mesh["phi"], mesh["psi"], mesh["dphi"], mesh["dpsi"],
                mesh["axred"], pos, vel, rot, omega, coned)
    apex, xs, speed = hub_motion(blades.model.mbs, blades.model.hub, exu.OutputVariableType,
                                 exu.ConfigurationType.Current)
    return BladeKinematics(span=mesh["span"], positions=pos, velocities=vel, rotvec=rot, pitched=a, coned=coned,
                           apex=apex, shaft_axis=xs, rotor_speed=speed, q=q, omega=omega, pitch=pitch)


class ModalLoadTables:
    """The structural-node tables of :func:`modal_loads` (contiguous copies of the blade parameters)."""

    def __init__(self, blades: Any) -> None:
        bp = blades.model.params.blade
        c = np.ascontiguousarray
        self.tables = tuple(c(x, dtype=float) for x in (bp.phi, bp.psi, bp.dphi, bp.dpsi, bp.axred))
        nb, nq = len(blades.bodies), bp.phi.shape[0]
        self.f_tot, self.m_tot, self.modal = np.empty((nb, 3)), np.empty((nb, 3)), np.empty((nb, nq))


def apply_modal_loads(blades: Any, tables: ModalLoadTables, kin: BladeKinematics, forces: np.ndarray,
                      moments: np.ndarray, scale: np.ndarray,
                      step_end: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
    """:meth:`backends.exudyn.modal_blades.ModalBlades.apply_point_loads` of the point loads ``scale_J forces``,
    ``scale_J moments`` (``scale`` (M,) the element lengths of loads per unit length) on :func:`modal_loads`;
    ``step_end`` as there."""
    modal_loads(forces, moments, scale, kin.positions, kin.pitched, kin.q, *tables.tables, tables.f_tot,
                tables.m_tot, tables.modal)
    mbs = blades.model.mbs
    f_tot, m_tot, modal = tables.f_tot, tables.m_tot, tables.modal
    if step_end is not None:
        f_tot, m_tot, modal = split_generalized(step_end(join_generalized(f_tot, m_tot, modal)))
    f_tot, m_tot, modal = f_tot.tolist(), m_tot.tolist(), modal.tolist()
    for k in range(len(blades.bodies)):
        mbs.SetLoadParameter(blades._force[k], "loadVector", f_tot[k])
        mbs.SetLoadParameter(blades._torque[k], "loadVector", m_tot[k])
        mbs.SetObjectParameter(blades.extra_ode2[k], "forceVector", modal[k])
