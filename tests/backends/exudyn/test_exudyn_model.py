"""Exudyn backend: building blocks (frames, modal bodies, geometric stiffness, Exudyn conventions the
outputs rely on, initial state, options and loud failure). All fast; no long simulations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from backends.exudyn import frames
from backends.exudyn.initial import initial_state
from backends.exudyn.modal_bodies import blade_body, tower_body, tower_top_mode_values
from backends.exudyn.simulate import ExudynOptions, build, parse_options
from backends.exudyn.solver import SolverOptions, run
from backends.exudyn.stiffening import blade_stiffening, tower_gravity_stiffness
from harness.errors import CaseError, SimulationError
from harness.physics.structure import turbine_parameters
from harness.run.registry import SimOptions, get_backend
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.spec.dofs import MODE_E1, MODE_F1, MODE_F2

exu = pytest.importorskip("exudyn")


@pytest.fixture(scope="module")
def params():
    return turbine_parameters(default_spec())


# ----------------------------------------------------------------------------------------------- frames
def test_frames_are_rotations_and_follow_elastodyn_conventions(params) -> None:
    r_top = frames.tower_top_rotation(0.01, -0.02)
    r_nac = frames.nacelle_rotation(r_top, 0.3)
    r_s = frames.shaft_rotation(r_nac, params.shaft_tilt)
    for k in range(3):
        r_h = frames.hub_rotation(r_s, 0.7)
        r_i = frames.coned_rotation(r_h, k, 3, float(params.precone[k]))
        r_j = frames.pitched_rotation(r_i, 0.2)
        for r in (r_top, r_nac, r_s, r_h, r_i, r_j):
            assert np.allclose(r.T @ r, np.eye(3), atol=1e-12)
            assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)
    # untilted shaft axis of the NREL 5MW points downwind and down (ShftTilt = -5 deg)
    x_s = frames.shaft_rotation(np.eye(3), params.shaft_tilt)[:, 0]
    assert x_s[0] > 0.99 and x_s[2] == pytest.approx(np.sin(np.deg2rad(-5.0)), abs=1e-12)
    # Azimuth 0 (psi = -pi/2): blade 1 points up; precone -2.5 deg tilts it upwind (i3 has -x component
    # relative to the shaft-normal plane)
    r_h = frames.hub_rotation(np.eye(3), -0.5 * np.pi)
    i = frames.coned_rotation(r_h, 0, 3, np.deg2rad(-2.5))
    assert i[:, 2] == pytest.approx([np.sin(np.deg2rad(-2.5)), 0.0, np.cos(np.deg2rad(2.5))], abs=1e-12)
    assert i[:, 1] == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)   # in-plane i2 = +y for the upward blade
    # positive pitch turns about -i3: j1 = cos i1 - sin i2
    j = frames.pitched_rotation(i, 0.1)
    assert j[:, 0] == pytest.approx(np.cos(0.1) * i[:, 0] - np.sin(0.1) * i[:, 1], abs=1e-12)
    # rotor turns about +x_s: blade 1 at Azimuth 90 deg (psi = 0) points along -y
    i90 = frames.coned_rotation(frames.hub_rotation(np.eye(3), 0.0), 0, 3, 0.0)
    assert i90[:, 2] == pytest.approx([0.0, -1.0, 0.0], abs=1e-12)


# ----------------------------------------------------------------------------------------- modal bodies
def test_tower_body_top_nodes_carry_rigid_motion_and_masses(params) -> None:
    tp = params.tower
    body = tower_body(tp)
    u_c, theta = tower_top_mode_values(tp)
    n = tp.h_nodes.size
    assert body.node_mass[:n].sum() == pytest.approx(tp.mass, rel=1e-12)
    assert np.all(body.node_mass[n:] == 0.0)
    # the mean of the four interface nodes moves by exactly q (ElastoDyn: top value 1), and their relative
    # motion is the rotation phi'(H) q about +y (FA) or +x (SS)
    top = body.modes.reshape(-1, 3, 4)[n:]  # (4 nodes, 3, 4 modes)
    assert top.mean(axis=0).T == pytest.approx(u_c, abs=1e-12)
    assert u_c[2] == pytest.approx([0.0, -1.0, 0.0])  # SS1 moves the top along -y (q_TSS along a3 = -y)
    assert theta[0] == pytest.approx([0.0, tp.dphi_fa_top[0], 0.0])
    # reduced mass without the top mass equals ElastoDyn's generalized tower mass MTFA - TwrTpMass
    m_red = body.reduced_mass()
    assert np.diag(m_red)[:2] == pytest.approx(tp.m_fa - params.twr_top_mass, rel=1e-12)
    assert np.diag(m_red)[2:] == pytest.approx(tp.m_ss - params.twr_top_mass, rel=1e-12)
    assert m_red[0, 2] == 0.0  # FA and SS are orthogonal


def test_blade_body_uses_twisted_shapes(params) -> None:
    bp = params.blade
    body = blade_body(bp)
    m = body.reduced_mass()
    expect = np.einsum("j,aj,bj->ab", bp.elem_mass, bp.phi, bp.phi) + np.einsum(
        "j,aj,bj->ab", bp.elem_mass, bp.psi, bp.psi)
    assert m == pytest.approx(expect, rel=1e-12)
    # the twist couples flap and edge: the flap mode moves along y_b too (13 % at the tip)
    assert abs(bp.psi_tip[MODE_F1] / bp.phi_tip[MODE_F1]) > 0.1
    assert body.stiffness == pytest.approx(bp.k_modal)
    assert body.damping[MODE_F1, MODE_F2] != body.damping[MODE_F2, MODE_F1]  # ElastoDyn's damping is not symmetric


def test_geometric_stiffness_matches_elastodyn_summary(params) -> None:
    """Diagonals equal ElastoDyn's KTFAGrav/KTSSGrav (printed in its summary file); the centrifugal blade term is
    within 1 % of ElastoDyn's summary KBFCent at 10 rpm (which uses the untwisted shapes)."""
    k = tower_gravity_stiffness(params.tower, params.twr_top_mass, 9.80665)
    assert np.diag(k) == pytest.approx([-6.2006e4, -6.0539e7, -6.1350e4, -7.7099e7], rel=2e-4)
    st = blade_stiffening(params.blade, 1.5, 9.80665)
    w2 = (10 * np.pi / 30 * np.cos(np.deg2rad(2.5))) ** 2
    kc = st.matrix(w2, 0.0)
    assert kc[MODE_F1, MODE_F1] == pytest.approx(1828.5, rel=0.01)
    assert kc[MODE_F2, MODE_F2] == pytest.approx(3604.6, rel=0.015)
    assert kc[MODE_E1, MODE_E1] == pytest.approx(2280.5, rel=0.01)
    assert np.all(np.linalg.eigvalsh(st.k_omega) > 0)       # rotation stiffens
    assert np.all(np.linalg.eigvalsh(st.k_grav) < 0)        # an upright blade is softened by gravity


# ------------------------------------------------------------------------------- Exudyn conventions used
def test_generic_joint_reaction_sign_convention() -> None:
    """ForceLocal is the force on marker 0; TorqueLocal is (T_x, -T_y, -T_z) of the torque on marker 0, in
    marker-0 axes (what backends.exudyn.outputs.TORQUE_SIGN corrects)."""
    import exudyn.itemInterface as eii
    from scipy.spatial.transform import Rotation

    from backends.exudyn.outputs import TORQUE_SIGN

    rot = Rotation.from_rotvec([0.3, -0.7, 1.1]).as_matrix()
    arm, force, torque = np.array([2.0, 0.5, -1.0]), np.array([0.0, 0.0, -10.0]), np.array([1.0, 2.0, 5.0])
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    m0 = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localHT=exu.HT(rotation=rot)))
    node = mbs.AddNode(eii.NodeRigidBodyEP(referenceCoordinates=[0, 0, 0, 1, 0, 0, 0]))
    body = mbs.AddObject(eii.ObjectRigidBody(nodeNumber=node, mass=1.0, inertia=[1, 1, 1, 0, 0, 0]))
    m1 = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localHT=exu.HT(rotation=rot)))
    m_arm = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=list(arm)))
    mbs.AddLoad(eii.LoadForceVector(markerNumber=m_arm, loadVector=list(force)))
    mbs.AddLoad(eii.LoadTorqueVector(markerNumber=m_arm, loadVector=list(torque)))
    joint = mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m0, m1], constrainedAxes=[1] * 6))
    mbs.Assemble()
    run(mbs, 0.05, 0.01, 0.01, SolverOptions())
    f_loc = mbs.GetObjectOutput(joint, exu.OutputVariableType.ForceLocal)
    t_loc = mbs.GetObjectOutput(joint, exu.OutputVariableType.TorqueLocal) * TORQUE_SIGN
    assert f_loc == pytest.approx(rot.T @ force, abs=1e-8)
    assert t_loc == pytest.approx(rot.T @ (np.cross(arm, force) + torque), abs=1e-8)


# ------------------------------------------------------------------------------------- initial state
def test_initial_state_follows_elastodyn(params) -> None:
    case = get_case("free_decay_parked")
    init = initial_state(params, case)
    assert init.q_tower == pytest.approx([0.5, 0.0, -0.3, 0.0])    # QT(TSS1) = -TTDspSS
    assert init.psi == pytest.approx(-0.5 * np.pi)                # Azimuth - AzimB1Up - pi/2
    bp = params.blade
    assert bp.phi_tip @ init.q_blade == pytest.approx(2.0) and bp.psi_tip @ init.q_blade == pytest.approx(0.5)
    off = dataclasses.replace(case, dofs={**case.dofs, "TwFADOF1": False})
    assert initial_state(params, off).q_tower == pytest.approx([0.0, 0.5, -0.3, 0.0])  # mode 2 takes it


@pytest.mark.parametrize("case_name", ["free_decay_parked", "free_decay_spinning"])
def test_model_is_consistent_at_t0_and_has_elastodyn_dofs(case_name: str) -> None:
    """16 DOFs (15 with GenDOF off), no redundant constraints, and the t = 0 channels are the case's initial
    values (constraints satisfied by the initial placement, gear ratio exact)."""
    case = get_case(case_name).with_sim(tmax=0.02)
    model = build(default_spec(), case, ExudynOptions())
    model.mbs.Assemble()
    dof = model.mbs.ComputeSystemDegreeOfFreedom()
    assert int(dof["degreeOfFreedom"]) == (16 if case.dofs["GenDOF"] else 15)
    assert int(dof["redundantConstraints"]) == 0
    res = get_backend("exudyn").simulate(default_spec(), case, SimOptions())
    ini = case.initial
    assert res["OoPDefl1"][0] == pytest.approx(ini.OoPDefl, abs=1e-9)
    assert res["IPDefl3"][0] == pytest.approx(ini.IPDefl, abs=1e-9)
    assert res["TTDspFA"][0] == pytest.approx(ini.TTDspFA, abs=1e-9)
    assert res["TTDspSS"][0] == pytest.approx(ini.TTDspSS, abs=1e-9)
    assert res["RotSpeed"][0] == pytest.approx(ini.RotSpeed, abs=1e-9)
    assert res["Azimuth"][0] == pytest.approx(ini.Azimuth, abs=1e-9)
    assert res["GenSpeed"] == pytest.approx(97.0 * res["LSSGagVxa"], rel=1e-12)
    assert res.time == pytest.approx([0.0, 0.01, 0.02])


# ------------------------------------------------------------------------------ options and failures
def test_unknown_or_bad_options_are_case_errors() -> None:
    with pytest.raises(CaseError, match="unknown option"):
        parse_options({"blade": "beam"})
    with pytest.raises(CaseError, match="modal' or 'beam"):
        parse_options({"blades": "rigid"})
    with pytest.raises(CaseError, match="beam_elements"):
        parse_options({"beam_elements": "1"})
    assert parse_options({"blades": "beam", "beam_elements": "8"}).beam_elements == 8


def test_failing_newton_iteration_is_a_loud_simulation_error() -> None:
    """A step whose Newton iteration cannot converge stops the run at once, naming the step and the time."""
    case = get_case("free_decay_parked").with_sim(tmax=0.05)
    model = build(default_spec(), case, ExudynOptions())
    model.mbs.Assemble()
    strict = SolverOptions(relative_tolerance=1e-300, absolute_tolerance=1e-300, max_iterations=2)
    with pytest.raises(SimulationError, match=r"step 1 \(t = 0\.0000 s"):
        run(model.mbs, 0.05, 0.005, 0.01, strict)


def test_pre_step_exception_becomes_simulation_error() -> None:
    case = get_case("free_decay_parked").with_sim(tmax=0.05)
    model = build(default_spec(), case, ExudynOptions())
    model.mbs.Assemble()

    def bad(t: float) -> None:
        if t > 0.02:
            raise ValueError("boom")

    with pytest.raises(SimulationError, match="pre-step function raised ValueError: boom") as info:
        run(model.mbs, 0.05, 0.005, 0.01, SolverOptions(), pre_step=bad)
    assert isinstance(info.value.__cause__, ValueError)


# ----------------------------------------------------------------------------------------- load mappings
def test_gravity_moment_of_a_deflected_ffrf_body_is_exact(params) -> None:
    """Exudyn's mass-proportional load on an FFRF body uses the undeformed centre of mass for the frame's
    moment; with backends.exudyn.turbine.update_gravity_torque the clamp reaction equals sum_J r_J x m_J g
    exactly."""
    import exudyn.itemInterface as eii

    from backends.exudyn.outputs import TORQUE_SIGN
    from backends.exudyn.turbine import (
        _add_flexible,
        _lock_coordinate,
        _rigid_body,
        _rigid_node,
        update_gravity_torque,
    )

    data = blade_body(params.blade)
    rot = np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])   # blade horizontal along -x
    q0 = np.zeros(3)
    q0[[MODE_F1, MODE_F2, MODE_E1]] = 3.0, 0.5, 1.0
    g = 9.81
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    m_ground = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground))
    n_gc = mbs.AddNode(eii.NodePointGround())
    m_gc = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_gc, coordinate=0))
    zero = np.zeros(3)
    hub_node = _rigid_node(mbs, zero, np.eye(3), zero, zero)
    hub = _rigid_body(mbs, hub_node, 1000.0, zero, 1000.0 * np.eye(3), 0.0)
    joint = mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_ground, mbs.AddMarker(eii.MarkerBodyRigid(
        bodyNumber=hub))], constrainedAxes=[1] * 6))
    body = _add_flexible(mbs, data, zero, rot, zero, zero, q0, g, "b")
    m_hub = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=hub, localHT=exu.HT(rotation=rot)))
    mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_hub, body.marker_ref], constrainedAxes=[1] * 6))
    for i in range(3):
        _lock_coordinate(mbs, m_gc, body.node_modal, i, float(q0[i]))
    mbs.Assemble()
    update_gravity_torque(mbs, body, g)
    run(mbs, 0.03, 0.01, 0.01, SolverOptions())
    torque = mbs.GetObjectOutput(joint, exu.OutputVariableType.TorqueLocal) * TORQUE_SIGN
    pos = (data.nodes + (data.modes @ q0).reshape(-1, 3)) @ rot.T
    exact = np.cross(pos, data.node_mass[:, None] * np.array([0.0, 0.0, -g])).sum(axis=0)
    assert torque == pytest.approx(exact, rel=1e-9, abs=1e-3)
    assert abs(exact[0]) > 1e4        # the deflection's share (edge deflection along y) is not negligible
