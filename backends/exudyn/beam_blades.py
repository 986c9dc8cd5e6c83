"""Blades as geometrically exact 3D beams (``ObjectBeamGeometricallyExact``, SE(3)-interpolated
shear-deformable beam elements with rigid-body nodes) -- the higher-fidelity option ``--option blades=beam``.

Each blade is a chain of ``n`` equal elements from the root (clamped to the hub) to the tip along the
pitched blade axis. Exudyn's beam has its axis along local x and accepts only a diagonal section stiffness,
so every node's reference frame is the local principal frame: x_b = j3 (span),
y_b = Lj1 = cos(theta_s) j1 - sin(theta_s) j2 (flap direction), z_b = Lj2 = sin(theta_s) j1 + cos(theta_s) j2
(edge direction), theta_s the structural twist at the node (ElastoDyn.f90:6274-6276); the elements
interpolate the twist between their nodes (a stress-free reference twist). Section data per element from
the spec's distributions (linear between the stations, as ElastoDyn interpolates them), averaged over the
element:

* mass per length ``BMassDen * AdjBlMs`` (element mean);
* bending stiffness ``EI_z = FlpStff`` (deflection along y_b) and ``EI_y = EdgStff`` (along z_b), element
  harmonic means;
* the spec has no axial, shear or torsional stiffness (ElastoDyn has neither extension, shear nor torsion):
  EA = GA = max(EI) / (0.5 m)^2 and GJ = 5 max(EI) make those motions stiff (axial strain about 1e-5 at the
  root; shear adds 3 EI / (GA L^2) = 2e-4 to the tip compliance; torsion far above the bending modes) while
  keeping Newton's iteration well conditioned;
* section rotary inertia ``m r_g^2`` (polar) and half of it about y_b, z_b (ElastoDyn has none; the effect on
  bending is of order (r_g / L)^2);
* stiffness-proportional damping per bending direction (diagonal), ``D = 2 zeta / omega`` times that
  direction's stiffness, with ElastoDyn's zeta (BldFlDmp(1), BldEdDmp(1)) and the non-rotating uncoupled
  frequencies of flap 1 and edge 1 (exact for those two modes; flap 2 is then damped more, about 1.4 %).

Rotation stiffening, gravity stiffening and all large-deflection kinematics are part of the beam formulation,
so nothing is added. Tip deflections are the tip node's displacement relative to the (rotating) undeflected
blade axis, in the coned frame (OoPDefl along i1, IPDefl along i2).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backends.exudyn import frames
from backends.exudyn.modal_blades import BladeKinematics, hub_motion
from backends.exudyn.turbine import TurbineModel, clamp
from harness.physics.structure import interp_stations
from harness.spec.dofs import BLADE_MODE_FLAGS, MODE_E1, MODE_F1

#: beam axes (x_b, y_b, z_b) = (j3, j1, j2) in pitched-frame components (columns), before the twist
BEAM_AXES = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
RADIUS_OF_GYRATION = 0.2        # m, section rotary inertia m r_g^2
STIFF_RADIUS = 0.5              # m, EA = GA = max(EI) / STIFF_RADIUS^2
TORSION_FACTOR = 5.0            # GJ = TORSION_FACTOR max(EI)


@dataclass(frozen=True)
class BeamSectionData:
    """Per-element section data (arrays over elements)."""

    r_mid: np.ndarray          # element-centre span (m)
    length: float              # element length (m)
    mass: np.ndarray           # kg/m
    stiffness: np.ndarray      # (n, 6, 6)
    damping: np.ndarray        # (n, 6, 6)
    inertia: np.ndarray        # (n, 3, 3)
    node_axes: np.ndarray      # (n + 1, 3, 3): node frames in pitched-frame components (x_b, y_b, z_b)


def beam_sections(params: Any, n_el: int) -> BeamSectionData:
    """Section data of ``n_el`` equal elements of the blade of ``params`` (see the module docstring)."""
    spec, bp = params.spec, params.blade
    b = spec.blade
    length = bp.flex_length / n_el
    r_mid = (np.arange(n_el) + 0.5) * length
    # element averages of the piecewise-linear distributions (mass: arithmetic mean; bending stiffness:
    # harmonic mean, exact for a segment under uniform moment), by the trapezoid rule on 64 sub-intervals
    sub = np.linspace(0.0, 1.0, 65)
    xs = (np.arange(n_el)[:, None] + sub[None, :]) * length / bp.flex_length      # (n_el, 65)
    w = np.full(sub.size, 1.0 / (sub.size - 1))
    w[[0, -1]] *= 0.5

    def mean(values: np.ndarray) -> np.ndarray:
        return interp_stations(xs, b.BlFract, values) @ w

    def harmonic(values: np.ndarray) -> np.ndarray:
        return 1.0 / ((1.0 / interp_stations(xs, b.BlFract, values)) @ w)

    mass = mean(b.BMassDen) * b.AdjBlMs
    ei_f = harmonic(b.FlpStff) * b.AdjFlSt
    ei_e = harmonic(b.EdgStff) * b.AdjEdSt
    r_nodes = np.arange(n_el + 1) * length
    tw_nodes = np.deg2rad(interp_stations(r_nodes / bp.flex_length, b.BlFract, b.StrcTwst))
    axes = np.array([frames.rot_z(-t) @ BEAM_AXES for t in tw_nodes])
    beta_f = 2.0 * 0.01 * b.BldFlDmp[0] / (2.0 * np.pi * bp.freq[MODE_F1])
    beta_e = 2.0 * 0.01 * b.BldEdDmp[0] / (2.0 * np.pi * bp.freq[MODE_E1])
    rg2 = RADIUS_OF_GYRATION**2
    stiff = np.zeros((n_el, 6, 6))
    damp = np.zeros((n_el, 6, 6))
    iner = np.zeros((n_el, 3, 3))
    for i in range(n_el):
        ei_max = max(ei_f[i], ei_e[i])
        ea = ei_max / STIFF_RADIUS**2
        stiff[i] = np.diag([ea, ea, ea, TORSION_FACTOR * ei_max, ei_e[i], ei_f[i]])
        damp[i] = np.diag([0.0, 0.0, 0.0, 0.0, beta_e * ei_e[i], beta_f * ei_f[i]])
        iner[i] = mass[i] * rg2 * np.diag([1.0, 0.5, 0.5])
    return BeamSectionData(r_mid=r_mid, length=length, mass=mass, stiffness=stiff, damping=damp, inertia=iner,
                           node_axes=axes)


def initial_shape(params: Any, q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ElastoDyn's initial blade deflection at the beam nodes ``r``: displacement (n, 3) and rotation vector
    (n, 3), both in pitched-frame components.

    The lateral deflection ``(Phi q, Psi q)`` at ElastoDyn's nodes (root: zero value and slope; tip values) is
    interpolated by a clamped cubic spline; the span coordinate is shortened so that the centreline keeps its
    length (``z = r - 1/2 int |u'|^2``, ElastoDyn's axial reduction); each section is turned by the smallest
    rotation taking j3 onto a tangent ``t_n``, where ``t_0 = j3`` (clamp) and ``t_{n+1}`` is ``t_n`` mirrored
    about the chord of element n, so that every element's chord bisects its end tangents (an arc, free of
    shear strain in the SE(3)-interpolated beam; exact for circular arcs). The beam is stiff in shear and
    extension, so a start that is not free of them would ring at very high frequency.
    """
    from scipy.interpolate import CubicSpline

    bp = params.blade
    span = np.concatenate([[0.0], bp.r_nodes, [bp.flex_length]])
    lateral = np.stack([np.concatenate([[0.0], q @ bp.phi, [q @ bp.phi_tip]]),
                        np.concatenate([[0.0], q @ bp.psi, [q @ bp.psi_tip]])], axis=1)
    spline = CubicSpline(span, lateral, bc_type=((1, np.zeros(2)), "not-a-knot"))
    fine = np.linspace(0.0, bp.flex_length, 2001)
    slope2 = (spline(fine, 1) ** 2).sum(axis=1)
    shortening = np.concatenate([[0.0], np.cumsum(0.25 * (slope2[1:] + slope2[:-1]) * np.diff(fine))])
    u = np.zeros((r.size, 3))
    u[:, :2] = spline(r)
    u[:, 2] = -np.interp(r, fine, shortening)
    e3 = np.array([0.0, 0.0, 1.0])
    pos = u + r[:, None] * e3
    tangent = np.empty_like(pos)
    tangent[0] = e3
    for n in range(r.size - 1):
        c = pos[n + 1] - pos[n]
        c /= np.linalg.norm(c)
        tangent[n + 1] = 2.0 * (c @ tangent[n]) * c - tangent[n]
    axis = frames.cross(np.broadcast_to(e3, tangent.shape), tangent)
    sin_a = np.linalg.norm(axis, axis=1)
    ang = np.arctan2(sin_a, tangent @ e3)
    rot = np.where(sin_a[:, None] > 0.0, axis * (ang / np.where(sin_a > 0.0, sin_a, 1.0))[:, None], 0.0)
    return u, rot


def equilibrate_rotations(sec: BeamSectionData, span: np.ndarray, u0: np.ndarray,
                          rot0: np.ndarray) -> np.ndarray:
    """Section rotations (n, 3) in moment equilibrium for the prescribed node displacements ``u0``.

    ElastoDyn's deflected mode shape is not an equilibrium of the beam: left as it is, the unbalanced bending
    moments at the nodes act on the tiny section rotary inertia and ring the shear-rotation modes (several
    kHz), which the Newton iteration of the first step cannot follow. A static solution of one blade with
    every node position held at ``u0`` (root clamped) and the rotations free removes that, leaving the
    lateral deflection (and so ElastoDyn's initial tip deflections) unchanged. Pitched-frame components;
    ``rot0`` is the starting guess.
    """
    import exudyn as exu
    import exudyn.itemInterface as eii
    from exudyn.rigidBodyUtilities import RotationMatrix2EulerParameters

    from harness.errors import SimulationError

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    n_ground = mbs.AddNode(eii.NodePointGround())
    m_gc = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
    nodes = []
    for n, r in enumerate(span):
        r_ref = sec.node_axes[n]
        ep_ref = np.asarray(RotationMatrix2EulerParameters(r_ref))
        ep0 = np.asarray(RotationMatrix2EulerParameters(frames.exp_rotation(rot0[n]) @ r_ref))
        nodes.append(mbs.AddNode(eii.NodeRigidBodyEP(referenceCoordinates=[0.0, 0.0, float(r)] + list(ep_ref),
                                                     initialCoordinates=list(u0[n]) + list(ep0 - ep_ref))))
    for i in range(span.size - 1):
        bs = exu.BeamSection()
        bs.massPerLength = float(sec.mass[i])
        bs.stiffnessMatrix = sec.stiffness[i]
        bs.inertia = sec.inertia[i]
        mbs.AddObject(eii.ObjectBeamGeometricallyExact(nodeNumbers=[nodes[i], nodes[i + 1]],
                                                       length=sec.length, sectionData=bs))
    m_g = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localHT=exu.HT(rotation=sec.node_axes[0])))
    m_root = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=nodes[0]))
    mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_g, m_root], constrainedAxes=[1] * 6))
    for n in range(1, span.size):
        for c in range(3):
            m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[n], coordinate=c))
            mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[m_gc, m], offset=float(u0[n, c])))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.solution.file.write = False  # no solution/coordinatesSolution.txt in the working directory
    ss.staticSolver.verboseMode = 0
    ss.staticSolver.newton.relativeTolerance = 1e-10
    ss.staticSolver.newton.maxIterations = 30
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    solver = exu.MainSolverStatic()
    if not solver.SolveSystem(mbs, ss):
        raise SimulationError("exudyn: the static set-up of the initial beam-blade deflection did not "
                              "converge")
    out = np.zeros((span.size, 3))
    for n in range(1, span.size):
        mat = mbs.GetNodeOutput(nodes[n], exu.OutputVariableType.RotationMatrix).reshape(3, 3)
        rot = mat @ sec.node_axes[n].T
        ang = np.arccos(np.clip(0.5 * (np.trace(rot) - 1.0), -1.0, 1.0))
        vee = 0.5 * np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
        out[n] = vee * (ang / np.sin(ang) if ang > 1e-12 else 1.0)
    return out


@dataclass
class BeamBlades:
    """Three geometrically exact beam blades of a :class:`TurbineModel`."""

    model: TurbineModel
    n_elements: int
    nodes: list[list[Any]]
    root_joints: list[Any]
    sections: BeamSectionData
    span: np.ndarray
    kind: str = "beam"
    sensors: dict[str, list[Any]] = field(default_factory=dict)
    _force: list[list[Any]] = field(default_factory=list)
    _torque: list[list[Any]] = field(default_factory=list)
    _markers: list[list[Any]] = field(default_factory=list)

    @classmethod
    def attach(cls, model: TurbineModel, n_el: int) -> BeamBlades:
        import exudyn as exu
        import exudyn.itemInterface as eii
        from exudyn.rigidBodyUtilities import (
            AngularVelocity2EulerParameters_t,
            RotationMatrix2EulerParameters,
        )

        from harness.errors import CaseError

        off = [f for f in BLADE_MODE_FLAGS if not model.case.dofs[f]]
        if off:
            raise CaseError(f"exudyn: case {model.case.name} switches off {', '.join(off)}; beam blades have "
                            "no modal DOFs to switch off (use --option blades=modal)")
        mbs, geo, init, p = model.mbs, model.geometry, model.init, model.params
        sec = beam_sections(p, n_el)
        span = np.arange(n_el + 1) * sec.length
        u0, rot0 = initial_shape(p, init.q_blade, span)
        if np.any(u0 != 0.0):
            rot0 = equilibrate_rotations(sec, span, u0, rot0)
        omega = init.rotor_speed * geo.r_shaft[:, 0]
        bsec = []
        for i in range(n_el):
            bs = exu.BeamSection()
            bs.massPerLength = float(sec.mass[i])
            bs.stiffnessMatrix = sec.stiffness[i]
            bs.dampingMatrix = sec.damping[i]
            bs.inertia = sec.inertia[i]
            bsec.append(bs)
        nodes_all, joints, markers = [], [], []
        for k in range(p.spec.rotor.NumBl):
            r_j = geo.r_blades[k]
            nodes = []
            for n, r in enumerate(span):
                r_ref = r_j @ sec.node_axes[n]
                ep_ref = RotationMatrix2EulerParameters(r_ref)
                p_ref = geo.blade_roots[k] + r * r_j[:, 2]
                p0 = p_ref + r_j @ u0[n]
                r0 = frames.exp_rotation(r_j @ rot0[n]) @ r_ref
                ep0 = RotationMatrix2EulerParameters(r0)
                v0 = np.cross(omega, p0 - geo.apex)
                ep_t = AngularVelocity2EulerParameters_t(omega, ep0)
                nodes.append(mbs.AddNode(eii.NodeRigidBodyEP(
                    referenceCoordinates=list(p_ref) + list(ep_ref),
                    initialCoordinates=list(p0 - p_ref) + list(np.asarray(ep0) - np.asarray(ep_ref)),
                    initialVelocities=list(v0) + list(ep_t))))
            for i in range(n_el):
                beam = mbs.AddObject(eii.ObjectBeamGeometricallyExact(
                    nodeNumbers=[nodes[i], nodes[i + 1]], length=sec.length, sectionData=bsec[i],
                    visualization=eii.VObjectBeamGeometricallyExact(show=False)))
                if model.gravity != 0.0:
                    m_mass = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=beam))
                    mbs.AddLoad(eii.LoadMassProportional(markerNumber=m_mass,
                                                         loadVector=[0.0, 0.0, -model.gravity]))
            m_root = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=nodes[0]))
            # a hub marker at the root whose frame is the root node's reference frame
            m_hub_beam = mbs.AddMarker(eii.MarkerBodyRigid(
                bodyNumber=model.hub,
                localHT=exu.HT(rotation=geo.r_hub.T @ r_j @ sec.node_axes[0],
                               translation=geo.r_hub.T @ (geo.blade_roots[k] - geo.apex))))
            joints.append(clamp(model, m_hub_beam, m_root))
            markers.append([mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=nd)) for nd in nodes])
            nodes_all.append(nodes)
        return cls(model=model, n_elements=n_el, nodes=nodes_all, root_joints=joints, sections=sec, span=span,
                   _markers=markers)

    # ------------------------------------------------------------------ loads and sensors
    def add_aero_loads(self) -> None:
        import exudyn.itemInterface as eii

        mbs = self.model.mbs
        for marks in self._markers:
            self._force.append([mbs.AddLoad(eii.LoadForceVector(markerNumber=m, loadVector=[0.0] * 3))
                                for m in marks])
            self._torque.append([mbs.AddLoad(eii.LoadTorqueVector(markerNumber=m, loadVector=[0.0] * 3))
                                 for m in marks])

    @property
    def root_axes(self) -> np.ndarray:
        """Axes of the root clamp's hub-side marker in pitched-frame components (the root node frame)."""
        return self.sections.node_axes[0]

    def add_sensors(self) -> None:
        import exudyn as exu
        import exudyn.itemInterface as eii

        mbs = self.model.mbs
        ov = exu.OutputVariableType
        self.sensors["tip"] = [mbs.AddSensor(eii.SensorNode(nodeNumber=n[-1], outputVariableType=ov.Position,
                                                            storeInternal=True)) for n in self.nodes]
        self.sensors["root"] = [mbs.AddSensor(eii.SensorNode(nodeNumber=n[0], outputVariableType=ov.Position,
                                                             storeInternal=True)) for n in self.nodes]
        self.sensors["root_rot"] = [mbs.AddSensor(eii.SensorNode(
            nodeNumber=n[0], outputVariableType=ov.RotationMatrix, storeInternal=True)) for n in self.nodes]

    def update_stiffening(self) -> None:
        """Nothing to do: the beams stiffen by themselves."""

    # ------------------------------------------------------------------ per-step kinematics and loads
    def kinematics(self) -> BladeKinematics:
        """Node positions, velocities and elastic rotations (relative to the rotating undeflected blade)."""
        import exudyn as exu

        mbs = self.model.mbs
        ov, cur = exu.OutputVariableType, exu.ConfigurationType.Current
        nb, nn = len(self.nodes), self.span.size
        pos = np.empty((nb, nn, 3))
        vel = np.empty((nb, nn, 3))
        rot = np.empty((nb, nn, 3))
        omega = np.empty((nb, nn, 3))
        pitched = np.empty((nb, 3, 3))
        for k, nodes in enumerate(self.nodes):
            mats = np.array([mbs.GetNodeOutput(n, ov.RotationMatrix, cur) for n in nodes]).reshape(nn, 3, 3)
            pos[k] = [mbs.GetNodeOutput(n, ov.Position, cur) for n in nodes]
            vel[k] = [mbs.GetNodeOutput(n, ov.Velocity, cur) for n in nodes]
            omega[k] = [mbs.GetNodeOutput(n, ov.AngularVelocity, cur) for n in nodes]
            axes = self.sections.node_axes
            r_j = mats[0] @ axes[0].T                                # current undeflected pitched frame
            rel = mats @ np.swapaxes(r_j @ axes, -1, -2)       # elastic rotation of each node, inertial axes
            rot[k] = 0.5 * np.stack([rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0],
                                     rel[:, 1, 0] - rel[:, 0, 1]], axis=1)
            pitched[k] = r_j
        coned = pitched @ frames.coned_from_pitched(self.model.init.pitch).T
        apex, xs, speed = hub_motion(mbs, self.model.hub, ov, cur)
        return BladeKinematics(span=self.span, positions=pos, velocities=vel, rotvec=rot, pitched=pitched,
                               coned=coned, apex=apex, shaft_axis=xs, rotor_speed=speed, omega=omega)

    def load_spans(self) -> tuple[np.ndarray, np.ndarray]:
        """All beam nodes carry loads: their spans and tributary lengths (half elements at root and tip)."""
        dr = np.full(self.span.size, self.sections.length)
        dr[[0, -1]] *= 0.5
        return self.span.copy(), dr

    def structural_nodes(self, kin: BladeKinematics) -> np.ndarray:
        return kin.positions

    def apply_point_loads(self, kin: BladeKinematics, forces: np.ndarray, moments: np.ndarray,
                          step_end: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        """Point forces/moments (B, nodes, 3) (N, N m, inertial) at the beam nodes; ``step_end`` (if given) maps
        the stacked ``[forces, moments]`` to the values applied over the step (the coupling's input
        extrapolation, :mod:`backends.exudyn.extrapolation`)."""
        if step_end is not None:
            forces, moments = step_end(np.stack([forces, moments]))
        mbs = self.model.mbs
        for k in range(len(self.nodes)):
            for n in range(self.span.size):
                mbs.SetLoadParameter(self._force[k][n], "loadVector", forces[k, n].tolist())
                mbs.SetLoadParameter(self._torque[k][n], "loadVector", moments[k, n].tolist())

    # ------------------------------------------------------------------ outputs
    def channels(self, rows: np.ndarray) -> tuple[dict[str, np.ndarray], dict[str, str]]:
        mbs = self.model.mbs
        length = self.model.params.blade.flex_length
        c2i = frames.coned_from_pitched(self.model.init.pitch)
        ch: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for k in range(len(self.nodes)):
            tip = mbs.GetSensorStoredData(self.sensors["tip"][k])[rows, 1:]
            root = mbs.GetSensorStoredData(self.sensors["root"][k])[rows, 1:]
            rr = mbs.GetSensorStoredData(self.sensors["root_rot"][k])[rows, 1:].reshape(-1, 3, 3)
            pitched = rr @ self.sections.node_axes[0].T                 # (t, 3, 3) columns j1 j2 j3
            d_j = np.einsum("tab,ta->tb", pitched, tip - root) - np.array([0.0, 0.0, length])
            d_i = d_j @ c2i.T
            ch[f"OoPDefl{k + 1}"] = d_i[:, 0]
            ch[f"IPDefl{k + 1}"] = d_i[:, 1]
            ch[f"TipDzc{k + 1}"] = d_i[:, 2]
            units[f"OoPDefl{k + 1}"] = units[f"IPDefl{k + 1}"] = units[f"TipDzc{k + 1}"] = "(m)"
        return ch, units
