"""The NREL 5MW as an Exudyn multibody system (redundant coordinates + constraints).

Bodies and joints (all positions in the IEC inertial frame, see :mod:`backends.exudyn.frames`):

==================  ===============================================================================
tower               ``ObjectFFRFreducedOrder``, modes FA1 FA2 SS1 SS2 (:func:`modal_bodies.tower_body`),
                    reference node clamped to ground; tower-top frame b = ``MarkerSuperElementRigid``
                    on the four interface nodes (exponential map)
nacelle             rigid body at the yaw bearing O: NacMass at (NacCMxn, NacCMyn, NacCMzn), rotary
                    inertia Nacd2Iner about the yaw axis only (ElastoDyn has no nacelle roll/pitch
                    inertia); ``ObjectJointGeneric`` to b with the rotation about z free (yaw), plus
                    ``ObjectConnectorTorsionalSpringDamper`` (YawSpr, YawDamp about YawNeut)
hub                 rigid body at the apex P = O + Twr2Shft z_n + OverHang x_s: HubMass (HubCM = 0),
                    HubIner about the shaft only; ``ObjectJointGeneric`` to the nacelle, free about x_s
blades 1-3          ``ObjectFFRFreducedOrder`` each (modes F1 E1 F2 of the twisted shapes), reference
                    node at the root P + HubRad i3 in the pitched frame, clamped to the hub
drivetrain          ``Node1D`` q_GeAz (LSS angle at the gearbox, no inertia of its own) and ``Node1D``
                    HSS angle carrying ``ObjectRotationalMass1D`` (GenIner); gear
                    ``ObjectConnectorCoordinate``: HSS = GBRatio q_GeAz; DrTr = the relative hub-nacelle
                    rotation minus q_GeAz through ``ObjectConnectorCoordinateSpringDamper``
                    (DTTorSpr, DTTorDmp)
geometric stiffness ``ObjectGenericODE2`` per blade on its modal coordinates holding K_G, updated once per
                    step from the blade frame's spin and direction (:mod:`backends.exudyn.stiffening`);
                    the tower's constant K_G is part of its FFRF stiffness
==================  ===============================================================================

Disabled ElastoDyn DOFs are coordinate constraints holding the coordinate at its initial value
(GenDOF off: q_GeAz = q_GeAz(0) + RotSpeed t). Gravity is ``LoadMassProportional`` on every body.

Omitted on purpose (second order here, and absent or different in ElastoDyn): the generator's own
gyroscopic coupling with nacelle motion (GenIner GBRatio = 5.2e4 kg m^2 against a rotor inertia of
3.9e7 kg m^2), the axial-shortening Coriolis force in the blades.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backends.exudyn import frames
from backends.exudyn.initial import InitialState
from backends.exudyn.modal_bodies import ModalBodyData, tower_body
from backends.exudyn.stiffening import tower_gravity_stiffness
from harness.physics.structure import TurbineParameters
from harness.spec.cases import Case
from harness.spec.dofs import FLAG_OF_DOF, TOWER_DOFS


@dataclass
class Geometry:
    """The turbine's reference configuration at t = 0 (inertial coordinates)."""

    tower_top: np.ndarray        # O
    r_top: np.ndarray            # R_b
    r_nac: np.ndarray            # R_d
    r_shaft: np.ndarray          # R_s
    r_hub: np.ndarray            # R_h
    apex: np.ndarray             # P
    nac_cm_local: np.ndarray     # nacelle CM in the nacelle frame
    apex_local: np.ndarray       # apex in the nacelle frame
    blade_roots: list[np.ndarray]
    r_blades: list[np.ndarray]   # pitched frames [j1 j2 j3]


def reference_geometry(params: TurbineParameters, init: InitialState) -> Geometry:
    """Place every body for the initial tower deflection, yaw, azimuth and pitch."""
    spec, tw = params.spec, params.tower
    q = init.q_tower
    top = np.array([q[0] + q[1], -(q[2] + q[3]), tw.flex_length + spec.tower.TowerBsHt])
    r_top = frames.tower_top_rotation(float(tw.dphi_fa_top @ q[:2]), float(tw.dphi_ss_top @ q[2:]))
    r_nac = frames.nacelle_rotation(r_top, init.yaw)
    r_shaft = frames.shaft_rotation(r_nac, params.shaft_tilt)
    r_hub = frames.hub_rotation(r_shaft, init.psi)
    nac = spec.nacelle
    x_s_local = frames.rot_y(-params.shaft_tilt) @ np.array([1.0, 0.0, 0.0])
    apex_local = np.array([0.0, 0.0, nac.Twr2Shft]) + nac.OverHang * x_s_local
    apex = top + r_nac @ apex_local
    roots, r_blades = [], []
    nb = spec.rotor.NumBl
    for k in range(nb):
        cone = frames.coned_rotation(r_hub, k, nb, float(params.precone[k]))
        roots.append(apex + spec.rotor.HubRad * cone[:, 2])
        r_blades.append(frames.pitched_rotation(cone, init.pitch))
    return Geometry(tower_top=top, r_top=r_top, r_nac=r_nac, r_shaft=r_shaft, r_hub=r_hub, apex=apex,
                    nac_cm_local=np.array([nac.NacCMxn, nac.NacCMyn, nac.NacCMzn]), apex_local=apex_local,
                    blade_roots=roots, r_blades=r_blades)


@dataclass
class FlexibleBody:
    """Handles of one FFRF body in the mbs.

    ``gravity_fix`` is a torque load on the floating frame completing Exudyn's gravity on the body (see
    :func:`update_gravity_torque`); ``mass_moment`` (3, n_modes) is ``sum_J m_J Psi_J`` in body axes (kg).
    """

    data: ModalBodyData
    obj: Any
    node_ref: Any
    node_modal: Any
    marker_ref: Any
    gravity_fix: Any = None
    mass_moment: np.ndarray | None = None


@dataclass
class TurbineModel:
    """The Exudyn system and the handles the loads, the solver loop and the outputs need."""

    sc: Any
    mbs: Any
    params: TurbineParameters
    case: Case
    init: InitialState
    geometry: Geometry
    tower: FlexibleBody
    nacelle: Any
    hub: Any
    yaw_joint: Any
    yaw_spring: Any                         # coordinate spring-damper on the yaw angle (measures NacYaw)
    drivetrain: Any                         # spring-damper (measures q_DrTr) or rigid coordinate constraint
    drivetrain_flexible: bool
    node_geaz: Any                          # Node1D: q_GeAz (rad)
    node_hss: Any                           # Node1D: HSS angle = GBRatio q_GeAz (rad)
    marker_hss: Any
    marker_top: Any                         # tower-top frame b
    marker_ground_coord: Any
    base_joint: Any
    top_joint: Any                          # clamp of the yaw bearing to the tower top (yaw-bearing loads)
    gravity: float
    blades: Any = None                      # a blade set (modal_blades.ModalBlades or beam_blades.BeamBlades)
    extra: dict[str, Any] = field(default_factory=dict)


def _rigid_node(mbs: Any, position: np.ndarray, rotation: np.ndarray, velocity: np.ndarray,
                omega: np.ndarray) -> Any:
    """An Euler-parameter rigid-body node at ``position`` with orientation ``rotation`` and the given
    inertial velocity and angular velocity."""
    import exudyn.itemInterface as eii
    from exudyn.rigidBodyUtilities import AngularVelocity2EulerParameters_t, RotationMatrix2EulerParameters

    ep = RotationMatrix2EulerParameters(rotation)
    ep_t = AngularVelocity2EulerParameters_t(omega, ep)
    return mbs.AddNode(eii.NodeRigidBodyEP(referenceCoordinates=list(position) + list(ep),
                                           initialVelocities=list(velocity) + list(ep_t)))


def _add_flexible(mbs: Any, data: ModalBodyData, position: np.ndarray, rotation: np.ndarray,
                  velocity: np.ndarray, omega: np.ndarray, q0: np.ndarray, gravity: float,
                  name: str) -> FlexibleBody:
    """Add an ``ObjectFFRFreducedOrder`` built from ``data`` (FFRF invariants by Exudyn's
    ``ObjectFFRFreducedOrderInterface`` from the lumped nodal masses; stiffness and damping from ``data``)."""
    import exudyn as exu
    import exudyn.itemInterface as eii
    import scipy.sparse as sps
    from exudyn.FEM import FEMinterface, ObjectFFRFreducedOrderInterface

    fem = FEMinterface()
    fem.nodes = {"Position": np.asarray(data.nodes, dtype=float)}
    fem.massMatrix = sps.diags(np.repeat(data.node_mass, 3)).tocsr()
    n3 = 3 * data.nodes.shape[0]
    fem.stiffnessMatrix = sps.csr_matrix((n3, n3))
    fem.modeBasis = {"matrix": np.asarray(data.modes, dtype=float), "type": "NormalModes"}
    fem.surface = []
    cms = ObjectFFRFreducedOrderInterface(fem, roundMassMatrix=0.0, roundStiffnessMatrix=0.0)
    node_ref = _rigid_node(mbs, position, rotation, velocity, omega)
    nm = data.n_modes
    node_modal = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=nm, referenceCoordinates=[0.0] * nm,
                                                 initialCoordinates=list(map(float, q0)),
                                                 initialCoordinates_t=[0.0] * nm))

    def mc(mat: np.ndarray) -> Any:
        out = exu.MatrixContainer()
        out.SetWithDenseMatrix(np.asarray(mat, dtype=float), useDenseMatrix=True)
        return out

    obj = mbs.AddObject(eii.ObjectFFRFreducedOrder(
        name=name, nodeNumbers=[node_ref, node_modal], massMatrixReduced=mc(cms.massMatrixReduced),
        stiffnessMatrixReduced=mc(data.stiffness), dampingMatrixReduced=mc(data.damping),
        modeBasis=cms.modeBasis, referencePositions=cms.xRef, mass=cms.totalMass, inertia=cms.inertiaLocal,
        centerOfMass=cms.chiU, mPsiTildePsi=cms.mPsiTildePsi, mPsiTildePsiTilde=cms.mPsiTildePsiTilde,
        mPhitTPsi=cms.mPhitTPsi, mPhitTPsiTilde=cms.mPhitTPsiTilde, mXRefTildePsi=cms.mXRefTildePsi,
        mXRefTildePsiTilde=cms.mXRefTildePsiTilde, computeFFRFterms=True,
        visualization=eii.VObjectFFRFreducedOrder(show=False)))
    marker_ref = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=node_ref))
    body = FlexibleBody(data=data, obj=obj, node_ref=node_ref, node_modal=node_modal, marker_ref=marker_ref)
    if gravity != 0.0:
        m_body = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=obj))
        mbs.AddLoad(eii.LoadMassProportional(markerNumber=m_body, loadVector=[0.0, 0.0, -gravity]))
        body.mass_moment = np.einsum("j,jxm->xm", data.node_mass, data.modes.reshape(-1, 3, nm))
        body.gravity_fix = mbs.AddLoad(eii.LoadTorqueVector(markerNumber=marker_ref,
                                                            loadVector=[0.0, 0.0, 0.0]))
    return body


def update_gravity_torque(mbs: Any, body: FlexibleBody, gravity: float) -> None:
    """Complete the gravity moment on an FFRF body's floating frame for its current deflection.

    Exudyn 1.13.6 applies ``LoadMassProportional`` on an ``ObjectFFRFreducedOrder`` as the weight at the
    *undeformed* centre of mass plus the modal forces ``Psi^T M A^T g`` (measured, and visible in
    ``CObjectFFRFreducedOrder::GetAccessFunctionBody``, DisplacementMassIntegral_q); the moment of the weight
    about the frame lacks ``(A sum_J m_J Psi_J q) x g``, i.e. the shift of the centre of mass by the
    deflection. Without it the rotor's weight moment on the tower top misses about 64 kN m per metre of
    flap tip deflection (350 kN m at rated). This adds it as a torque on the frame, updated once per step.
    """
    import exudyn as exu

    if body.gravity_fix is None:
        return
    cur = exu.ConfigurationType.Current
    q = mbs.GetNodeOutput(body.node_modal, exu.OutputVariableType.Coordinates, cur)
    a = mbs.GetNodeOutput(body.node_ref, exu.OutputVariableType.RotationMatrix, cur).reshape(3, 3)
    d = a @ (body.mass_moment @ q)
    # d x (0, 0, -g)
    mbs.SetLoadParameter(body.gravity_fix, "loadVector", [-gravity * d[1], gravity * d[0], 0.0])


def _rigid_body(mbs: Any, node: Any, mass: float, com: np.ndarray, inertia_com: np.ndarray,
                gravity: float) -> Any:
    """A rigid body on ``node`` with ``mass`` at local ``com`` and the 3x3 inertia ``inertia_com`` about the
    COM (body axes); Exudyn takes the inertia about the reference point (parallel-axis theorem)."""
    import exudyn.itemInterface as eii

    c = np.asarray(com, dtype=float)
    j = np.asarray(inertia_com, dtype=float) + mass * (float(c @ c) * np.eye(3) - np.outer(c, c))
    body = mbs.AddObject(eii.ObjectRigidBody(
        nodeNumber=node, mass=mass, centerOfMass=list(c),
        inertia=[j[0, 0], j[1, 1], j[2, 2], j[1, 2], j[0, 2], j[0, 1]],
        visualization=eii.VObjectRigidBody(show=False)))
    if gravity != 0.0:
        m_body = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=body))
        mbs.AddLoad(eii.LoadMassProportional(markerNumber=m_body, loadVector=[0.0, 0.0, -gravity]))
    return body


def _lock_coordinate(mbs: Any, ground_marker: Any, node: Any, index: int, value: float,
                     rate: float = 0.0) -> Any:
    """Hold coordinate ``index`` of ``node`` at ``value + rate t`` (a disabled ElastoDyn DOF)."""
    import exudyn.itemInterface as eii

    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=index))
    if rate == 0.0:
        return mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ground_marker, m], offset=value))

    def offset(mbs_: Any, t: float, item: int, loffset: float) -> float:
        return loffset + rate * t

    return mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ground_marker, m], offset=value,
                                                       offsetUserFunction=offset))


def build_turbine(params: TurbineParameters, case: Case, init: InitialState,
                  blade_factory: Callable[[TurbineModel], Any]) -> TurbineModel:
    """Create the Exudyn system for ``case`` (gravity is the only load); ``blade_factory(model)`` adds the
    blades to the hub and returns the blade set. Call ``model.mbs.Assemble()`` afterwards."""
    import exudyn as exu
    import exudyn.itemInterface as eii

    g = float(case.gravity)
    geo = reference_geometry(params, init)
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround(visualization=eii.VObjectGround(show=False)))
    m_ground = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground))
    n_ground = mbs.AddNode(eii.NodePointGround())
    m_ground_coord = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
    tower, base_joint, m_top = _add_tower(mbs, params, case, init, m_ground, m_ground_coord)
    nacelle, top_joint, yaw_joint, yaw_spring, bearing_node = _add_nacelle(mbs, params, case, init, geo, m_top,
                                                                           m_ground_coord)
    hub, shaft_local = _add_hub(mbs, params, case, init, geo, nacelle)
    n_geaz, n_hss, m_hss, drivetrain = _add_drivetrain(mbs, params, case, init, nacelle, hub, shaft_local,
                                                       m_ground_coord)
    model = TurbineModel(sc=sc, mbs=mbs, params=params, case=case, init=init, geometry=geo, tower=tower,
                         nacelle=nacelle, hub=hub, yaw_joint=yaw_joint, yaw_spring=yaw_spring,
                         drivetrain=drivetrain, drivetrain_flexible=bool(case.dofs["DrTrDOF"]), node_geaz=n_geaz,
                         node_hss=n_hss, marker_hss=m_hss, marker_top=m_top,
                         marker_ground_coord=m_ground_coord,
                         base_joint=base_joint, top_joint=top_joint, gravity=g,
                         extra={"bearing_node": bearing_node})
    model.blades = blade_factory(model)
    return model


def _add_tower(mbs: Any, params: TurbineParameters, case: Case, init: InitialState, m_ground: Any,
               m_ground_coord: Any) -> tuple[FlexibleBody, Any, Any]:
    """The tower: a clamped FFRF body with the constant gravity softening in its stiffness; returns the body,
    its base clamp and the tower-top marker (frame b)."""
    import exudyn.itemInterface as eii

    g = float(case.gravity)
    zero = np.zeros(3)
    k_tower_g = tower_gravity_stiffness(params.tower, params.twr_top_mass, g)
    tdata = tower_body(params.tower, k_tower_g)
    base = np.array([0.0, 0.0, params.spec.tower.TowerBsHt])
    tower = _add_flexible(mbs, tdata, base, np.eye(3), zero, zero, init.q_tower, g, "tower")
    base_joint = mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_ground, tower.marker_ref],
                                                      constrainedAxes=[1] * 6,
                                                      visualization=eii.VObjectJointGeneric(show=False)))
    n_if = len(tdata.interface_nodes)
    m_top = mbs.AddMarker(eii.MarkerSuperElementRigid(
        bodyNumber=tower.obj, meshNodeNumbers=list(tdata.interface_nodes),
        weightingFactors=[1.0 / n_if] * n_if, rotationsExponentialMap=2))
    for i, name in enumerate(TOWER_DOFS):
        if not case.dofs[FLAG_OF_DOF[name]]:
            _lock_coordinate(mbs, m_ground_coord, tower.node_modal, i, float(init.q_tower[i]))
    return tower, base_joint, m_top


def _add_nacelle(mbs: Any, params: TurbineParameters, case: Case, init: InitialState, geo: Geometry, m_top: Any,
                 m_ground_coord: Any) -> tuple[Any, Any, Any, Any, Any]:
    """The nacelle on the yaw bearing; returns the nacelle body, the tower-top clamp, the yaw joint, the
    yaw spring-damper and the yaw bearing's node (its acceleration is ElastoDyn's ``LinAccEO``).

    The bearing is a massless rigid body clamped to the tower-top frame b, so that the yaw angle is a
    relative-rotation coordinate (MarkerBodiesRelativeRotationCoordinate does not accept FFRF bodies)
    carrying a coordinate spring-damper; Exudyn's torsional spring-damper on the FFRF marker gave a wrong
    linearization (eigenvalues) at deflected tower states."""
    import exudyn as exu
    import exudyn.itemInterface as eii

    spec, dofs, g = params.spec, case.dofs, float(case.gravity)
    zero = np.zeros(3)
    n_brg = _rigid_node(mbs, geo.tower_top, geo.r_top, zero, zero)
    bearing = _rigid_body(mbs, n_brg, 0.0, zero, np.zeros((3, 3)), 0.0)
    m_brg = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=bearing))
    top_joint = mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_top, m_brg], constrainedAxes=[1] * 6,
                                                     visualization=eii.VObjectJointGeneric(show=False)))
    n_nac = _rigid_node(mbs, geo.tower_top, geo.r_nac, zero, zero)
    nacelle = _rigid_body(mbs, n_nac, spec.masses.NacMass, geo.nac_cm_local,
                          np.diag([0.0, 0.0, params.nacd2_iner]), g)
    m_nac_yaw = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=nacelle,
                                                  localHT=exu.HT(rotation=frames.rot_z(-init.yaw))))
    yaw_free = 0 if dofs["YawDOF"] else 1
    yaw_joint = mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_brg, m_nac_yaw],
                                                     constrainedAxes=[1, 1, 1, 1, 1, yaw_free],
                                                     visualization=eii.VObjectJointGeneric(show=False)))
    n_yawdata = mbs.AddNode(eii.NodeGenericData(numberOfDataCoordinates=1, initialCoordinates=[init.yaw]))
    m_yaw = mbs.AddMarker(eii.MarkerBodiesRelativeRotationCoordinate(
        bodyNumbers=[bearing, nacelle], nodeNumber=n_yawdata, axis0=[0.0, 0.0, 1.0]))
    yaw = spec.yaw
    # the spring-damper acts on (q_yaw - 0 - YawNeut) and measures NacYaw (ServoDyn's yaw spring, YCMode = 0)
    yaw_spring = mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[m_ground_coord, m_yaw], stiffness=yaw.YawSpr if dofs["YawDOF"] else 0.0,
        damping=yaw.YawDamp if dofs["YawDOF"] else 0.0, offset=float(np.deg2rad(yaw.YawNeut)),
        visualization=eii.VObjectConnectorCoordinateSpringDamper(show=False)))
    return nacelle, top_joint, yaw_joint, yaw_spring, n_brg


def _add_hub(mbs: Any, params: TurbineParameters, case: Case, init: InitialState, geo: Geometry, nacelle: Any
             ) -> tuple[Any, np.ndarray]:
    """The hub on the low-speed shaft bearing of the nacelle (free about the shaft axis x_s); returns the hub
    body and the shaft frame in nacelle axes."""
    import exudyn as exu
    import exudyn.itemInterface as eii

    zero = np.zeros(3)
    omega_rotor = init.rotor_speed * geo.r_shaft[:, 0]
    n_hub = _rigid_node(mbs, geo.apex, geo.r_hub, zero, omega_rotor)
    hub = _rigid_body(mbs, n_hub, params.hub_mass, zero, np.diag([params.hub_iner, 0.0, 0.0]), float(case.gravity))
    shaft_local = frames.rot_y(-params.shaft_tilt)
    m_nac_shaft = mbs.AddMarker(eii.MarkerBodyRigid(
        bodyNumber=nacelle, localHT=exu.HT(rotation=shaft_local, translation=geo.apex_local)))
    m_hub_shaft = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=hub,
                                                    localHT=exu.HT(rotation=frames.rot_x(-init.psi))))
    mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_nac_shaft, m_hub_shaft],
                                         constrainedAxes=[1, 1, 1, 0, 1, 1],
                                         visualization=eii.VObjectJointGeneric(show=False)))
    return hub, shaft_local


def _add_drivetrain(mbs: Any, params: TurbineParameters, case: Case, init: InitialState, nacelle: Any, hub: Any,
                    shaft_local: np.ndarray, m_ground_coord: Any) -> tuple[Any, Any, Any, Any]:
    """q_GeAz, the generator on the HSS through the gearbox and the DrTr spring-damper (a rigid coordinate
    constraint when DrTrDOF is off); returns the q_GeAz and HSS nodes, the HSS marker and the drivetrain
    connector.

    q_GeAz carries ElastoDyn's value (Azimuth - AzimB1Up - pi/2 at t = 0, DrTr = 0), so that the relative
    hub-nacelle rotation measured about x_s (= q_GeAz + q_DrTr) minus q_GeAz is the twist (coordinate markers
    read the displacement coordinate without the reference value)."""
    import exudyn.itemInterface as eii

    dofs = case.dofs
    gbr = params.gb_ratio
    n_geaz = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[init.psi],
                                    initialVelocities=[init.rotor_speed]))
    n_hss = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[gbr * init.psi],
                                   initialVelocities=[gbr * init.rotor_speed]))
    mbs.AddObject(eii.ObjectRotationalMass1D(nodeNumber=n_hss, inertia=params.gen_iner,
                                             visualization=eii.VObjectRotationalMass1D(show=False)))
    m_geaz = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_geaz, coordinate=0))
    m_hss = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_hss, coordinate=0))
    mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[m_hss, m_geaz], factor1=gbr,
                                                visualization=eii.VObjectConnectorCoordinate(show=False)))
    n_azdata = mbs.AddNode(eii.NodeGenericData(numberOfDataCoordinates=1, initialCoordinates=[init.psi]))
    m_rel = mbs.AddMarker(eii.MarkerBodiesRelativeRotationCoordinate(
        bodyNumbers=[nacelle, hub], nodeNumber=n_azdata, axis0=list(shaft_local[:, 0])))
    if dofs["DrTrDOF"]:
        dt = params.spec.drivetrain
        drivetrain = mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamper(
            markerNumbers=[m_geaz, m_rel], stiffness=dt.DTTorSpr, damping=dt.DTTorDmp,
            visualization=eii.VObjectConnectorCoordinateSpringDamper(show=False)))
    else:
        drivetrain = mbs.AddObject(eii.ObjectConnectorCoordinate(
            markerNumbers=[m_geaz, m_rel], visualization=eii.VObjectConnectorCoordinate(show=False)))
    if not dofs["GenDOF"]:
        _lock_coordinate(mbs, m_ground_coord, n_geaz, 0, init.psi, init.rotor_speed)
    return n_geaz, n_hss, m_hss, drivetrain


def hub_root_marker(model: TurbineModel, k: int) -> Any:
    """A rigid marker on the hub at blade ``k``'s root whose frame is the pitched blade frame (t = 0)."""
    import exudyn as exu
    import exudyn.itemInterface as eii

    geo = model.geometry
    local_root = geo.r_hub.T @ (geo.blade_roots[k] - geo.apex)
    return model.mbs.AddMarker(eii.MarkerBodyRigid(
        bodyNumber=model.hub, localHT=exu.HT(rotation=geo.r_hub.T @ geo.r_blades[k], translation=local_root)))


def clamp(model: TurbineModel, marker0: Any, marker1: Any) -> Any:
    """A joint locking all six relative motions of two rigid markers."""
    import exudyn.itemInterface as eii

    return model.mbs.AddObject(eii.ObjectJointGeneric(
        markerNumbers=[marker0, marker1], constrainedAxes=[1] * 6,
        visualization=eii.VObjectJointGeneric(show=False)))
