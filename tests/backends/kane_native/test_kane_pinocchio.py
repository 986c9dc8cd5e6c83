"""Pinocchio as an independent oracle for the rigid-body part of kane_native (issue: kane_native check 4).

The rigid turbine on a fixed tower top (yaw, shaft tilt, overhang, azimuth, drivetrain, hub, three rigid
preconed blades carrying the blade mass distribution, GenIner = 0) is built as a Pinocchio kinematic
tree; its joint-space inertia (CRBA) and nonlinear effects (RNEA, gravity included) must equal
kane_native's M and -f (less the yaw and drivetrain spring/damper torques) at random states.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from backends.kane_native.frames import to_iec  # noqa: E402
from backends.kane_native.model import KaneModel  # noqa: E402
from harness.physics.structure import turbine_parameters  # noqa: E402
from harness.spec import default_spec  # noqa: E402
from harness.spec.dofs import I_DRTR, I_GEAZ, I_YAW  # noqa: E402


def _rot_y(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _pinocchio_turbine(params) -> pin.Model:
    spec = params.spec
    nac, rot = spec.nacelle, spec.rotor
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    # yaw joint at the tower top; nacelle: point mass at its CM with inertia about the yaw axis only
    yaw = model.addJoint(0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([0.0, 0.0, spec.tower.TowerHt])), "yaw")
    nac_inertia = np.diag([0.0, 0.0, params.nacd2_iner])
    model.appendBodyToJoint(yaw, pin.Inertia(params.nac_mass, np.array([nac.NacCMxn, nac.NacCMyn, nac.NacCMzn]),
                                             nac_inertia), pin.SE3.Identity())
    # shaft: local x = c1 (tilted), origin at the rotor apex (Twr2Shft up, OverHang along c1)
    r_tilt = _rot_y(-np.deg2rad(nac.ShftTilt))
    apex = np.array([0.0, 0.0, nac.Twr2Shft]) + nac.OverHang * r_tilt[:, 0]
    geaz = model.addJoint(yaw, pin.JointModelRX(), pin.SE3(r_tilt, apex), "geaz")
    drtr = model.addJoint(geaz, pin.JointModelRX(), pin.SE3.Identity(), "drtr")
    model.appendBodyToJoint(drtr, pin.Inertia(params.hub_mass, np.array([rot.HubCM, 0.0, 0.0]),
                                              np.diag([params.hub_iner, 0.0, 0.0])), pin.SE3.Identity())
    # rigid blades: ElastoDyn's element point masses along the coned blade axes (at azimuth 0: e = c)
    bp = params.blade
    for k in range(3):
        az = 2 * np.pi * k / 3
        beta = params.precone[k]
        axis_ed = np.array([np.sin(beta), -np.cos(beta) * np.sin(az), np.cos(beta) * np.cos(az)])  # in (c1,c2,c3)
        axis = to_iec(axis_ed)  # shaft-joint local axes are (c1, -c3, c2)
        for r, m in zip(bp.r_nodes, bp.elem_mass, strict=True):
            model.appendBodyToJoint(drtr, pin.Inertia(m, (rot.HubRad + r) * axis, np.zeros((3, 3))),
                                    pin.SE3.Identity())
    return model


@pytest.fixture(scope="module")
def models():
    spec = default_spec()
    # An unbalanced variant (different cone angles, offset hub and nacelle CMs) so that gravity,
    # centrifugal and gyroscopic terms all reach the yaw, azimuth and drivetrain equations.
    spec = spec.replace(masses=dataclasses.replace(spec.masses, GenIner=0.0),
                        rotor=dataclasses.replace(spec.rotor, PreCone=(-2.5, 1.0, -6.0), HubCM=0.5),
                        nacelle=dataclasses.replace(spec.nacelle, NacCMyn=0.3))
    params = turbine_parameters(spec)
    kane = KaneModel(params, dofs=["Yaw", "GeAz", "DrTr"])
    return kane, _pinocchio_turbine(params)


def test_rigid_rotor_matches_pinocchio(models) -> None:
    kane, pmodel = models
    data = pmodel.createData()
    rng = np.random.default_rng(7)
    worst_m = worst_f = 0.0
    samples = []
    for _ in range(50):
        q = np.zeros(16)
        u = np.zeros(16)
        idx = [I_YAW, I_GEAZ, I_DRTR]
        q[idx] = rng.uniform(-np.pi, np.pi, 3)
        u[idx] = rng.normal(0.0, [0.1, 1.3, 0.05])
        m_kane = kane.mass_matrix(q, u)
        f_kane = kane.forcing(q, u)
        # remove the ServoDyn yaw spring/damper and the drivetrain spring/damper (not in the tree)
        f_kane = f_kane.copy()
        f_kane[0] += kane.yaw_spring_moment(q, u)
        f_kane[2] += kane.K[I_DRTR, I_DRTR] * q[I_DRTR] + kane.C[I_DRTR, I_DRTR] * u[I_DRTR]
        qp, vp = q[idx], u[idx]
        m_pin = pin.crba(pmodel, data, qp)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        nle = pin.nonLinearEffects(pmodel, data, qp, vp)
        worst_m = max(worst_m, np.max(np.abs(m_kane - m_pin)) / np.max(np.abs(m_pin)))
        samples.append((f_kane, -nle))
    # f relative to its typical size over the samples (individual entries pass through zero)
    scale = max(np.max(np.abs(ref)) for _, ref in samples)
    assert scale > 1e5  # the unbalanced rotor really loads these DOFs (N m)
    worst_f = max(np.max(np.abs(fk - ref)) for fk, ref in samples) / scale
    assert worst_m <= 1e-9, worst_m
    assert worst_f <= 1e-9, worst_f
