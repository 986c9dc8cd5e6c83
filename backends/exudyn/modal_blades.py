"""Blades as reduced-order FFRF bodies with ElastoDyn's twisted assumed modes (the default variant).

Each blade is an ``ObjectFFRFreducedOrder`` (:mod:`backends.exudyn.modal_bodies`) whose floating frame is
the clamped root in the pitched blade frame b = (j1, j2, j3); its modal coordinates are ElastoDyn's
(q_F1, q_E1, q_F2), in kanewt's mode order (:data:`harness.spec.dofs.BLADE_MODES`). An
``ObjectGenericODE2`` on the same modal coordinates carries, per step,

* the geometric stiffness ``K_G = omega_perp^2 K_omega + (e_z . j3) K_grav`` from the blade frame's current
  angular velocity and direction (:mod:`backends.exudyn.stiffening`),
* the Coriolis coupling of the axial shortening as the damping matrix ``-G(omega, q)`` (skew, so the modal
  rates enter implicitly within the step; omega and q from the step start), the shortening's inertia force
  and moment on the floating frame as two loads set at the step start from the state and accelerations there
  (:class:`backends.exudyn.stiffening.AxialCoriolis`), and
* the modal part of the aerodynamic loads (see :meth:`ModalBlades.apply_point_loads`).

Tip deflections are ElastoDyn's: ``d_j = (sum phi_m,tip q_m, sum psi_m,tip q_m)`` in (j1, j2), so
``OoPDefl = cos(pitch) d1 + sin(pitch) d2`` and ``IPDefl = -sin(pitch) d1 + cos(pitch) d2`` (ElastoDyn.f90
``ED_CalcOutput``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backends.exudyn import frames
from backends.exudyn.extrapolation import join_generalized, split_generalized
from backends.exudyn.modal_bodies import blade_body
from backends.exudyn.stiffening import axial_coriolis, blade_stiffening
from backends.exudyn.turbine import (
    FlexibleBody,
    TurbineModel,
    _add_flexible,
    _lock_coordinate,
    clamp,
    hub_root_marker,
    update_gravity_torque,
)
from harness.spec.dofs import BLADE_MODE_FLAGS, BLADE_MODES

#: Exudyn's ``ObjectJointGeneric`` ``TorqueLocal`` is ``(T_x, -T_y, -T_z)`` of the torque on marker 0
ROOT_TORQUE_SIGN = np.array([1.0, -1.0, -1.0])


def hub_motion(mbs: Any, hub: int, ov: Any, cur: Any) -> tuple[np.ndarray, np.ndarray, float]:
    """The rotor apex position, the shaft axis (hub body x) and the rotor speed about it, from the hub body."""
    origin = [0.0, 0.0, 0.0]
    apex = mbs.GetObjectOutputBody(hub, ov.Position, localPosition=origin, configuration=cur)
    r_hub = mbs.GetObjectOutputBody(hub, ov.RotationMatrix, localPosition=origin, configuration=cur).reshape(3, 3)
    w_hub = mbs.GetObjectOutputBody(hub, ov.AngularVelocity, localPosition=origin, configuration=cur)
    xs = r_hub[:, 0]
    return apex, xs, float(w_hub @ xs)


@dataclass
class BladeKinematics:
    """Motion of a blade line mesh (root, element-centre nodes, tip), inertial frame.

    ``positions``/``velocities`` (B, M, 3); ``rotvec`` (B, M, 3) the elastic rotation (rad) of the section
    relative to the undeflected pitched frame, inertial components; ``span`` (M,) undeflected span (m);
    ``pitched`` and ``coned`` (B, 3, 3) the undeflected pitched (columns j1, j2, j3) and coned (i1, i2, i3)
    frames at the root; ``apex`` (3,), ``shaft_axis`` (3,), ``rotor_speed`` (rad/s); ``q`` (B, n_modes) the
    modal coordinates (modal blades only, else None); ``omega`` (B, M, 3) the angular velocities of the
    mesh nodes' sections (rad/s, inertial; ElastoDyn's ``AngVelEM``).
    """

    span: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    rotvec: np.ndarray
    pitched: np.ndarray
    coned: np.ndarray
    apex: np.ndarray
    shaft_axis: np.ndarray
    rotor_speed: float
    q: np.ndarray | None = None
    omega: np.ndarray | None = None
    pitch: np.ndarray | None = None


@dataclass
class ModalBlades:
    """The three FFRF blades of a :class:`TurbineModel` and what the loads and outputs need of them."""

    model: TurbineModel
    bodies: list[FlexibleBody]
    extra_ode2: list[Any]
    root_joints: list[Any]
    stiffening: Any
    kind: str = "modal"
    #: each blade's current pitch (rad): the case's initial ``BlPitch`` unless a ServoDyn drives it
    #: (:meth:`prescribe_pitch`; updated at every step start by :class:`backends.exudyn.servo.ExudynServo`)
    pitch: np.ndarray | None = None
    #: True once :meth:`prescribe_pitch` drives the root clamps: the aerodynamic kinematics then drop the
    #: pitch rate as ElastoDyn with ``PitchDOF = False`` does (:meth:`kinematics`)
    pitch_driven: bool = False
    #: :class:`backends.exudyn.stiffening.AxialCoriolis` of the blades and its per-blade (force, torque) loads
    coriolis: Any = None
    coriolis_loads: list[tuple[Any, Any]] = field(default_factory=list)
    sensors: dict[str, list[Any]] = field(default_factory=dict)
    _force: list[Any] = field(default_factory=list)
    _torque: list[Any] = field(default_factory=list)
    _mesh: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        bp = self.model.params.blade
        if self.pitch is None:
            self.pitch = np.full(len(self.bodies), self.model.init.pitch)
        z1, z3 = np.zeros((3, 1)), np.zeros((3, 3, 1))
        self._mesh = {
            "span": np.concatenate([[0.0], bp.r_nodes, [bp.flex_length]]),
            "phi": np.concatenate([z1, bp.phi, bp.phi_tip[:, None]], axis=1),
            "psi": np.concatenate([z1, bp.psi, bp.psi_tip[:, None]], axis=1),
            "dphi": np.concatenate([z1, bp.dphi, bp.dphi_tip[:, None]], axis=1),
            "dpsi": np.concatenate([z1, bp.dpsi, bp.dpsi_tip[:, None]], axis=1),
            "axred": np.concatenate([z3, bp.axred, bp.axred_tip[:, :, None]], axis=2),
        }

    # ------------------------------------------------------------------ construction
    @classmethod
    def attach(cls, model: TurbineModel) -> ModalBlades:
        import exudyn.itemInterface as eii

        mbs, geo, init, p = model.mbs, model.geometry, model.init, model.params
        data = blade_body(p.blade)
        omega = init.rotor_speed * geo.r_shaft[:, 0]
        bodies, extra, joints, cor_loads = [], [], [], []
        z3 = np.zeros((3, 3))
        for k in range(p.spec.rotor.NumBl):
            root = geo.blade_roots[k]
            vel = np.cross(omega, root - geo.apex)
            body = _add_flexible(mbs, data, root, geo.r_blades[k], vel, omega, init.q_blade, model.gravity,
                                 f"blade{k + 1}")
            joints.append(clamp(model, hub_root_marker(model, k), body.marker_ref))
            extra.append(mbs.AddObject(eii.ObjectGenericODE2(
                nodeNumbers=[body.node_modal], massMatrix=z3, stiffnessMatrix=z3, dampingMatrix=z3,
                forceVector=[0.0, 0.0, 0.0], visualization=eii.VObjectGenericODE2(show=False))))
            cor_loads.append((mbs.AddLoad(eii.LoadForceVector(markerNumber=body.marker_ref, loadVector=[0.0] * 3)),
                              mbs.AddLoad(eii.LoadTorqueVector(markerNumber=body.marker_ref, loadVector=[0.0] * 3))))
            for i, flag in enumerate(BLADE_MODE_FLAGS):
                if not model.case.dofs[flag]:
                    _lock_coordinate(mbs, model.marker_ground_coord, body.node_modal, i,
                                     float(init.q_blade[i]))
            bodies.append(body)
        stiff = blade_stiffening(p.blade, p.spec.rotor.HubRad, model.gravity)
        return cls(model=model, bodies=bodies, extra_ode2=extra, root_joints=joints, stiffening=stiff,
                   coriolis=axial_coriolis(p.blade), coriolis_loads=cor_loads)

    def prescribe_pitch(self, pitch: Any) -> None:
        """Drive each blade's rotation about its pitch axis by ``pitch`` (a
        :class:`backends.exudyn.servo.PrescribedPitch`; before ``Assemble``).

        The root clamp's hub-side frame is the blade frame pitched by the initial ``BlPitch``; its
        ``offsetUserFunction`` adds the rotation ``-(theta_k(t) - BlPitch)`` about the pitch axis j3 (the last
        of Exudyn's Tait-Bryan offset angles, applied to the hub-side frame in the index-3 constraints, so the
        blade frame is ``[i1 i2 i3] Rz(-theta_k(t))`` exactly, ``frames.pitched_rotation``). The offset holds
        the step-end pitch over each step and :meth:`turn_pitch` turns the state to it at the step start, so
        the constraint never moves the blade about its pitch axis: no pitch rate enters the blade's
        velocities and inertia forces, as in ElastoDyn with ``PitchDOF = False``. (Left to the index-3
        constraint, the pitch rate would: at ROSCO's 10 deg/s pitch-rate limit the deflected blades' inertia
        about the pitch axis, ``sum m r x_flap`` ~ 2e6 kg m^2 per blade, then moves the rotor speed by 0.15 rpm
        whenever the rate switches, and rosco_step's TTDspSS was 4.4 % NRMSE off OpenFAST instead of 1.1 %.)
        The aerodynamic kinematics use the hub's rotation for the blade frames (:attr:`pitch_driven`).
        """
        mbs, ref = self.model.mbs, float(self.model.init.pitch)
        for k, joint in enumerate(self.root_joints):
            mbs.SetObjectParameter(joint, "offsetUserFunction", pitch.root_offset(k, ref))
        self.pitch_driven = True

    def turn_pitch(self, delta: np.ndarray) -> None:
        """Turn every blade frame about its pitch axis by ``delta_k`` (rad, a pitch increment) in the state at
        the step start, without changing its inertial angular velocity: ElastoDyn's pitch is an angle only
        (``PitchDOF = False``: ``SetCoordSy`` turns the blade triads and mode shapes by ``BlPitch``,
        ElastoDyn.f90:6260-6323, and no velocity or inertia term has a pitch rate).

        The blade frame becomes ``A Rz(-delta_k)`` (positive pitch turns j1, j2 about ``-j3``), i.e. the root
        node's Euler parameters ``p`` become ``Q(r) p`` (:func:`frames.quaternion_right_product`, ``r`` those
        of ``Rz(-delta_k)``) and so do their rates, in Exudyn's current and start-of-step states (the
        coordinates are displacements from the reference parameters); the root position, the modal
        coordinates and all inertial velocities stay. The root clamps' offset holds the step-end pitch
        (:meth:`prescribe_pitch`), which the turned state then satisfies: the pitch rate never enters the
        blades' kinematics or inertia.
        """
        import exudyn as exu

        delta = np.asarray(delta, dtype=float)
        if not np.any(delta):
            return
        mbs, sd = self.model.mbs, self.model.mbs.systemData
        turns = [(mbs.GetNodeODE2Index(b.node_ref) + 3,
                  np.asarray(mbs.GetNodeParameter(b.node_ref, "referenceCoordinates"), dtype=float)[3:7],
                  frames.quaternion_right_product(frames.z_rotation_parameters(-float(d))))
                 for b, d in zip(self.bodies, delta, strict=True) if d != 0.0]
        for cfg in (exu.ConfigurationType.Current, exu.ConfigurationType.StartOfStep):
            u = np.array(sd.GetODE2Coordinates(configuration=cfg))
            rates = [np.array(sd.GetODE2Coordinates_t(configuration=cfg)),
                     np.array(sd.GetODE2Coordinates_tt(configuration=cfg))]
            for i, ref, q in turns:
                u[i:i + 4] = q @ (ref + u[i:i + 4]) - ref
                for r in rates:
                    r[i:i + 4] = q @ r[i:i + 4]
            sd.SetODE2Coordinates(u.tolist(), configuration=cfg)
            sd.SetODE2Coordinates_t(rates[0].tolist(), configuration=cfg)
            sd.SetODE2Coordinates_tt(rates[1].tolist(), configuration=cfg)

    def root_moments(self, pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``RootMxc``, ``RootMyc`` (N m) of every blade in the coned frame from the root clamps' torques in the
        current state: Exudyn's ``TorqueLocal`` is ``(T_x, -T_y, -T_z)`` in the clamp's hub-side frame *with*
        the pitch offset, i.e. the blade frame pitched by ``pitch`` (measured)."""
        import exudyn as exu

        mbs = self.model.mbs
        mxc, myc = np.zeros(len(self.root_joints)), np.zeros(len(self.root_joints))
        for k, joint in enumerate(self.root_joints):
            m_j = np.ravel(mbs.GetObjectOutput(joint, exu.OutputVariableType.TorqueLocal)) * ROOT_TORQUE_SIGN
            m_i = frames.coned_from_pitched(float(pitch[k])) @ m_j
            mxc[k], myc[k] = m_i[0], m_i[1]
        return mxc, myc

    def add_aero_loads(self) -> None:
        """Loads that carry the aerodynamic resultant to each blade's floating frame (set per step)."""
        import exudyn.itemInterface as eii

        mbs = self.model.mbs
        for body in self.bodies:
            m = body.marker_ref
            self._force.append(mbs.AddLoad(eii.LoadForceVector(markerNumber=m, loadVector=[0.0] * 3)))
            self._torque.append(mbs.AddLoad(eii.LoadTorqueVector(markerNumber=m, loadVector=[0.0] * 3)))

    def add_sensors(self) -> None:
        import exudyn as exu
        import exudyn.itemInterface as eii

        mbs = self.model.mbs
        ov = exu.OutputVariableType
        for key, var in (("q", ov.Coordinates), ("qd", ov.Coordinates_t)):
            self.sensors[key] = [mbs.AddSensor(eii.SensorNode(nodeNumber=b.node_modal, outputVariableType=var,
                                                              storeInternal=True)) for b in self.bodies]

    # ------------------------------------------------------------------ per step
    def update_stiffening(self) -> None:
        """Per-step terms of ElastoDyn's axial shortening from every blade frame's motion (angular velocity and
        acceleration, root acceleration, direction) and the modal state at the step start: K_G, the Coriolis
        damping matrix ``-G`` and the shortening's inertia force and moment on the floating frame
        (:mod:`backends.exudyn.stiffening`); and the gravity moment of the deflection
        (:func:`turbine.update_gravity_torque`)."""
        import exudyn as exu

        mbs = self.model.mbs
        for body in self.bodies:
            update_gravity_torque(mbs, body, self.model.gravity)
        ov, cur = exu.OutputVariableType, exu.ConfigurationType.Current
        get = mbs.GetNodeOutput
        omega = np.array([get(b.node_ref, ov.AngularVelocity, cur) for b in self.bodies])
        rots = np.array([get(b.node_ref, ov.RotationMatrix, cur) for b in self.bodies]).reshape(-1, 3, 3)
        alpha = np.array([get(b.node_ref, ov.AngularAcceleration, cur) for b in self.bodies])
        acc0 = np.array([get(b.node_ref, ov.Acceleration, cur) for b in self.bodies])
        q = np.array([get(b.node_modal, ov.Coordinates, cur) for b in self.bodies])
        qd = np.array([get(b.node_modal, ov.Coordinates_t, cur) for b in self.bodies])
        qdd = np.array([get(b.node_modal, ov.Coordinates_tt, cur) for b in self.bodies])
        hub_rad = float(self.model.params.spec.rotor.HubRad)
        k_geo, damping, f_in, m_in = self.coriolis.step_terms(self.stiffening, hub_rad, self.model.gravity, omega,
                                                              alpha, acc0, rots, q, qd, qdd)
        for k, obj in enumerate(self.extra_ode2):
            for name, value in (("stiffnessMatrix", k_geo[k]), ("dampingMatrix", damping[k])):
                mat = exu.MatrixContainer()
                mat.SetWithDenseMatrix(value, useDenseMatrix=True)
                mbs.SetObjectParameter(obj, name, mat)
            f_load, m_load = self.coriolis_loads[k]
            mbs.SetLoadParameter(f_load, "loadVector", f_in[k].tolist())
            mbs.SetLoadParameter(m_load, "loadVector", m_in[k].tolist())

    def kinematics(self) -> BladeKinematics:
        """Positions, velocities and elastic rotations of the blade line mesh (root, BldNodes nodes, tip).

        Node J of blade k: ``p = r_0 + A (x_J + (Phi_J q) j1 + (Psi_J q) j2 - 1/2 q^T S_J q j3)`` with
        ElastoDyn's axial reduction S (so the aerodynamic nodes move as ElastoDyn's do),
        ``v = v_0 + omega x (p - r_0) + A (Phi_J qd, Psi_J qd, -q^T S_J qd)``; elastic rotation
        ``A (-Psi'_J q, Phi'_J q, 0)`` and the section's angular velocity ``omega + A (-Psi'_J qd, Phi'_J qd,
        0)`` (PAngVelEM, ED.f90:6979-6987).
        """
        import exudyn as exu

        mbs = self.model.mbs
        ov, cur = exu.OutputVariableType, exu.ConfigurationType.Current
        mesh = self._mesh
        span, phi, psi, dphi, dpsi, axred = (mesh[k] for k in ("span", "phi", "psi", "dphi", "dpsi", "axred"))

        def node_out(attr: str, var: Any) -> np.ndarray:
            return np.array([mbs.GetNodeOutput(getattr(b, attr), var, cur) for b in self.bodies])

        r0 = node_out("node_ref", ov.Position)
        v0 = node_out("node_ref", ov.Velocity)
        w = node_out("node_ref", ov.AngularVelocity)
        a = node_out("node_ref", ov.RotationMatrix).reshape(-1, 3, 3)   # columns j1, j2, j3
        q = node_out("node_modal", ov.Coordinates)
        qd = node_out("node_modal", ov.Coordinates_t)
        sq = np.einsum("abm,ka->kbm", axred, q)
        # local (j-frame) displacements and rates at the mesh points, (B, M) each
        x1, x2, x3 = q @ phi, q @ psi, span - 0.5 * np.einsum("kbm,kb->km", sq, q)
        v1, v2, v3 = qd @ phi, qd @ psi, -np.einsum("kbm,kb->km", sq, qd)
        w = self.aero_frame_rate(w, a)
        j1, j2, j3 = a[:, None, :, 0], a[:, None, :, 1], a[:, None, :, 2]
        rel = x1[..., None] * j1 + x2[..., None] * j2 + x3[..., None] * j3
        pos = r0[:, None] + rel
        vel = v0[:, None] + frames.cross(w[:, None], rel) + v1[..., None] * j1 + v2[..., None] * j2 \
            + v3[..., None] * j3
        rot = -(q @ dpsi)[..., None] * j1 + (q @ dphi)[..., None] * j2
        omega = w[:, None] - (qd @ dpsi)[..., None] * j1 + (qd @ dphi)[..., None] * j2
        pitched = a
        pitch = np.asarray(self.pitch, dtype=float).copy()
        coned = a @ np.swapaxes(np.array([frames.coned_from_pitched(float(p)) for p in pitch]), -1, -2)
        apex, xs, speed = hub_motion(mbs, self.model.hub, ov, cur)
        return BladeKinematics(span=span, positions=pos, velocities=vel, rotvec=rot, pitched=pitched,
                               coned=coned, apex=apex, shaft_axis=xs, rotor_speed=speed, q=q, omega=omega,
                               pitch=pitch)

    def aero_frame_rate(self, w: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The blade frames' angular velocities (B, 3) (rad/s, inertial) as the aerodynamic kinematics see them:
        ``w`` itself, or, once a ServoDyn drives the pitch (:attr:`pitch_driven`), ``w`` without any rate
        about each span axis ``j3 = a[:, :, 2]`` relative to the hub, ``w - ((w - w_hub) . j3) j3``, as ElastoDyn
        with ``PitchDOF = False`` (the pitch enters its kinematics as an angle only; with :meth:`turn_pitch`
        the blade frames carry no pitch rate, so this removes only the Newton residual's share)."""
        if not self.pitch_driven:
            return w
        import exudyn as exu

        w_hub = np.ravel(self.model.mbs.GetObjectOutputBody(
            self.model.hub, exu.OutputVariableType.AngularVelocity, localPosition=[0.0, 0.0, 0.0],
            configuration=exu.ConfigurationType.Current))
        return w - np.einsum("ka,ka->k", w - w_hub, a[:, :, 2])[:, None] * a[:, :, 2]

    def load_spans(self) -> tuple[np.ndarray, np.ndarray]:
        """Undeflected spans (BldNodes,) of the load-carrying nodes (ElastoDyn's element centres) and their
        element lengths (BldNodes,)."""
        bp = self.model.params.blade
        return bp.r_nodes.copy(), np.full(bp.r_nodes.size, bp.dr)

    def structural_nodes(self, kin: BladeKinematics) -> np.ndarray:
        """Current positions (B, BldNodes, 3) of the load-carrying nodes."""
        return kin.positions[:, 1:-1]

    def apply_point_loads(self, kin: BladeKinematics, forces: np.ndarray, moments: np.ndarray,
                          step_end: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        """Apply point forces/moments (B, BldNodes, 3) (N, N m, inertial) at the blade nodes; ``step_end`` (if
        given) maps the generalized loads below, joined per blade as ``[F, M, f]``
        (:func:`extrapolation.join_generalized`), to the values applied over the step (the coupling's input
        extrapolation, :mod:`backends.exudyn.extrapolation`).

        Their virtual work on the FFRF coordinates: the resultant ``sum F_J`` at the floating frame, the
        moment ``sum (p_J - r_0) x F_J + M_J`` about it, and the modal forces

            f_a = sum_J [ Psi_J,a . (A^T F_J) - (S_J q)_a (F_J . j3) + (A (-Psi'_a, Phi'_a, 0)) . M_J ]

        as ElastoDyn's ``PLinVelES . FSAero + PAngVelEM . MMAero`` (ED.f90:8240-8346): the second term is the
        work of the spanwise load component through the axial shortening (the aerodynamic part of the
        geometric stiffness; the node force follows the deflected section, so ``F . j3 ~ -slope X``).
        """
        mbs, bp = self.model.mbs, self.model.params.blade
        a = kin.pitched
        f_loc = np.einsum("kmx,kxa->kma", forces, a)        # components along j1, j2, j3
        m_loc = np.einsum("kmx,kxa->kma", moments, a)
        arm = kin.positions[:, 1:-1] - kin.positions[:, :1]
        f_tot = forces.sum(axis=1)
        m_tot = frames.cross(arm, forces).sum(axis=1) + moments.sum(axis=1)
        modal = (f_loc[..., 0] @ bp.phi.T + f_loc[..., 1] @ bp.psi.T
                 - np.einsum("abm,kb,km->ka", bp.axred, kin.q, f_loc[..., 2])
                 - m_loc[..., 0] @ bp.dpsi.T + m_loc[..., 1] @ bp.dphi.T)
        if step_end is not None:
            f_tot, m_tot, modal = split_generalized(step_end(join_generalized(f_tot, m_tot, modal)))
        for k in range(len(self.bodies)):
            mbs.SetLoadParameter(self._force[k], "loadVector", f_tot[k].tolist())
            mbs.SetLoadParameter(self._torque[k], "loadVector", m_tot[k].tolist())
            mbs.SetObjectParameter(self.extra_ode2[k], "forceVector", modal[k].tolist())

    # ------------------------------------------------------------------ outputs
    def channels(self, rows: np.ndarray, pitch: np.ndarray | None = None
                 ) -> tuple[dict[str, np.ndarray], dict[str, str]]:
        """OoPDefl/IPDefl and Q_/QD_ of the blade modes at the sensor rows ``rows``; ``pitch`` (rows, B) each
        blade's pitch (rad) at those times (default: the initial ``BlPitch``)."""
        mbs, p = self.model.mbs, self.model.params
        bp = p.blade
        if pitch is None:
            pitch = np.full((len(rows), len(self.bodies)), self.model.init.pitch)
        ch: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for k in range(len(self.bodies)):
            c, s = np.cos(pitch[:, k]), np.sin(pitch[:, k])
            q = mbs.GetSensorStoredData(self.sensors["q"][k])[rows, 1:]
            qd = mbs.GetSensorStoredData(self.sensors["qd"][k])[rows, 1:]
            d1, d2 = q @ bp.phi_tip, q @ bp.psi_tip
            ch[f"OoPDefl{k + 1}"] = c * d1 + s * d2
            ch[f"IPDefl{k + 1}"] = -s * d1 + c * d2
            units[f"OoPDefl{k + 1}"] = units[f"IPDefl{k + 1}"] = "(m)"
            for i, name in enumerate(BLADE_MODES):
                ch[f"Q_B{k + 1}{name}"] = q[:, i]
                ch[f"QD_B{k + 1}{name}"] = qd[:, i]
                units[f"Q_B{k + 1}{name}"] = "(m)"
                units[f"QD_B{k + 1}{name}"] = "(m/s)"
        return ch, units

