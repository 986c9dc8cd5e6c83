"""exudyn's prescribed blade pitch (ElastoDyn PitchDOF = False: the pitch is an angle, never a rate): the blade
frames follow the commanded angle exactly while their angular velocity stays the hub's (no pitch rate in the
kinematics or inertia), the interpolation within a step is ElastoDyn's, the Euler-parameter turn is exact, and
the Exudyn joint-output frames the root loads rely on."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("exudyn")

from backends.exudyn import frames  # noqa: E402
from backends.exudyn.servo import PrescribedPitch  # noqa: E402
from backends.exudyn.simulate import ExudynOptions, build  # noqa: E402
from backends.exudyn.solver import SolverOptions, run  # noqa: E402
from harness.spec import default_spec  # noqa: E402
from harness.spec.cases import get_case  # noqa: E402

CUBIC = np.array([5.0, 10.0, -8.0])            # rad/s^3: theta_k(t) = theta_0 + c_k t^3 (a smooth start)


def test_interpolation_within_a_step_is_elastodyns() -> None:
    """Linear between the commands at t_n and t_n+1, held outside the step; the root offset is -(theta - ref) of
    the step-end pitch throughout the step."""
    p = PrescribedPitch(0.01, np.zeros(3))
    np.testing.assert_array_equal(p.at(0.3), np.zeros(3))
    p.set_step(0.5, np.array([0.1, 0.2, 0.3]), np.array([0.2, 0.2, 0.1]))
    np.testing.assert_allclose(p.at(0.5025), [0.125, 0.2, 0.25], atol=1e-15)
    np.testing.assert_allclose(p.at(0.6), [0.2, 0.2, 0.1], atol=1e-15)
    np.testing.assert_allclose(p.at(0.4), [0.1, 0.2, 0.3], atol=1e-15)
    np.testing.assert_allclose(p.held(), [0.2, 0.2, 0.1], atol=1e-15)
    assert p.root_offset(2, 0.05)(None, 0.5025, 0, None) == pytest.approx([0, 0, 0, 0, 0, -0.05], abs=1e-14)


def test_quaternion_right_product_appends_a_body_rotation() -> None:
    """R(Q(r) p) = R(p) Rz(a) to round-off, Q(r) is orthogonal (the Euler-parameter norm and p . p_t stay), and
    Q(r) p_t gives the same inertial angular velocity G(p) p_t (Exudyn's EulerParameters2G) as p_t for p."""
    from exudyn.rigidBodyUtilities import (
        EulerParameters2G,
        EulerParameters2RotationMatrix,
        RotationMatrix2EulerParameters,
    )

    p = np.array(RotationMatrix2EulerParameters(frames.exp_rotation(np.array([0.3, -0.7, 1.1]))))
    w = np.array([0.4, -1.3, 2.2])
    p_t = 0.25 * np.array(EulerParameters2G(p)).T @ w          # Exudyn's G: w = G p_t, G G^T = 4 I
    a = -0.37
    q = frames.quaternion_right_product(frames.z_rotation_parameters(a))
    np.testing.assert_allclose(EulerParameters2RotationMatrix(q @ p),
                               np.array(EulerParameters2RotationMatrix(p)) @ frames.rot_z(a), atol=1e-15)
    np.testing.assert_allclose(q @ q.T, np.eye(4), atol=1e-15)
    np.testing.assert_allclose(np.array(EulerParameters2G(p)) @ p_t, w, atol=1e-14)
    np.testing.assert_allclose(np.array(EulerParameters2G(q @ p)) @ (q @ p_t), w, atol=1e-14)


def test_pitched_blades_turn_by_exactly_the_commanded_angle_without_a_pitch_rate() -> None:
    """A parked, deflecting turbine whose blades pitch by theta_k = theta_0 + c_k t^3 (the step's turn at every
    step start, as ExudynServo.advance_pitch does): after 0.2 s blade k's floating frame is its current coned
    frame (from the hub body) turned by theta_k(t) about -i3 (to 1e-9), while its angular velocity is the hub's
    (to 1e-6 rad/s, the Newton tolerance; with the pitch rate it would differ by 3 c_k t^2 = 0.6 rad/s for
    blade 2)."""
    import exudyn as exu

    case = get_case("free_decay_parked").with_sim(tmax=0.2, dt=0.01, dt_out=0.01)
    model = build(default_spec(), case, ExudynOptions())
    theta0 = float(model.init.pitch)
    pitch = PrescribedPitch(case.sim.dt, np.full(3, theta0))
    model.blades.prescribe_pitch(pitch)
    mbs = model.mbs
    mbs.Assemble()

    def pre_step(t: float) -> None:
        pitch.set_step(t, theta0 + CUBIC * t**3, theta0 + CUBIC * (t + case.sim.dt) ** 3)
        model.blades.turn_pitch(pitch.held() - pitch.at(t))

    run(mbs, case.sim.tmax, case.sim.dt, case.sim.dt_out, SolverOptions(), pre_step=pre_step)
    ov, cur = exu.OutputVariableType, exu.ConfigurationType.Current
    r_hub = mbs.GetObjectOutputBody(model.hub, ov.RotationMatrix, localPosition=[0.0] * 3,
                                    configuration=cur).reshape(3, 3)
    w_hub = mbs.GetObjectOutputBody(model.hub, ov.AngularVelocity, localPosition=[0.0] * 3, configuration=cur)
    theta = theta0 + CUBIC * case.sim.tmax**3
    for k, body in enumerate(model.blades.bodies):
        coned = frames.coned_rotation(r_hub, k, 3, float(model.params.precone[k]))
        a = mbs.GetNodeOutput(body.node_ref, ov.RotationMatrix, cur).reshape(3, 3)
        np.testing.assert_allclose(a, frames.pitched_rotation(coned, float(theta[k])), atol=1e-9)
        w = mbs.GetNodeOutput(body.node_ref, ov.AngularVelocity, cur)
        np.testing.assert_allclose(w, w_hub, atol=1e-6)
    assert abs(np.rad2deg(theta[1] - theta0)) > 4.0     # the blades did turn (4.6 deg)


def test_joint_output_frames_with_a_rotation_offset() -> None:
    """Exudyn 1.13.6's ObjectJointGeneric with an offsetUserFunction rotation: ForceLocal is in the hub-side
    marker frame as built, TorqueLocal is (T_x, -T_y, -T_z) in that frame turned by the offset (what
    ModalBlades.root_moments and outputs.structure_channels assume); a clamped rigid body under a known
    force and torque, to 1e-8."""
    import exudyn as exu
    import exudyn.itemInterface as eii
    from exudyn.rigidBodyUtilities import RotationMatrix2EulerParameters

    base, offset = 0.3, 0.5
    force, torque = np.array([1.0, 2.0, 3.0]), np.array([10.0, 20.0, 30.0])
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    node = mbs.AddNode(eii.NodeRigidBodyEP(referenceCoordinates=[1.0, 0.0, 0.0]
                                           + list(RotationMatrix2EulerParameters(frames.rot_z(base + offset)))))
    body = mbs.AddObject(eii.ObjectRigidBody(nodeNumber=node, mass=1.0, inertia=[1.0, 1.0, 1.0, 0.0, 0.0, 0.0]))
    m_body = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body))
    m_ground = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localHT=exu.HT(rotation=frames.rot_z(base),
                                                                                  translation=[1.0, 0.0, 0.0])))
    joint = mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_ground, m_body], constrainedAxes=[1] * 6))
    mbs.SetObjectParameter(joint, "offsetUserFunction", lambda mbs_, t, i, p: [0.0] * 5 + [offset])
    mbs.AddLoad(eii.LoadForceVector(markerNumber=m_body, loadVector=list(force)))
    mbs.AddLoad(eii.LoadTorqueVector(markerNumber=m_body, loadVector=list(torque)))
    mbs.Assemble()
    run(mbs, 0.01, 0.001, 0.001, SolverOptions())
    f = mbs.GetObjectOutput(joint, exu.OutputVariableType.ForceLocal)
    m = mbs.GetObjectOutput(joint, exu.OutputVariableType.TorqueLocal)
    np.testing.assert_allclose(f, frames.rot_z(base).T @ force, atol=1e-8)
    np.testing.assert_allclose(m * np.array([1.0, -1.0, -1.0]), frames.rot_z(base + offset).T @ torque, atol=1e-8)
