"""The shared symbolic description: consistent kinematics and shape integrals equal to the node sums."""

from __future__ import annotations

import numpy as np
import pytest
import symengine as se

from backends.lagrange_symbolic.constants import BLADE_CANON, constant_values, gram_name
from backends.lagrange_symbolic.derive import build_description
from backends.lagrange_symbolic.dofsets import DOF_SETS
from backends.lagrange_symbolic.kinematics import smll_rot_trans
from backends.lagrange_symbolic.symlib import SymLib, dot
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec
from harness.spec.dofs import DOF_NAMES


@pytest.fixture(scope="module")
def params():
    return turbine_parameters(default_spec())


@pytest.fixture(scope="module")
def values(params):
    return constant_values(params)


def _subs_map(desc, values, q16, u16):
    m = {se.Symbol(k): v for k, v in values.items()}
    for i, d in enumerate(DOF_NAMES):
        m[se.Symbol(f"q_{d}")] = q16[i]
        m[se.Symbol(f"u_{d}")] = u16[i]
    return m


def _num(e, m) -> float:
    return float(se.sympify(e).xreplace(m).evalf())


def test_smll_rot_trans_is_orthonormal_and_matches_the_v5_formula():
    """OpenFAST v5 SmllRotTrans(t1, 0, t3) is exactly orthonormal; the rotation angle is 2 asin(|t|/2)."""
    lib = SymLib("symengine")
    t1, t3 = 0.13, -0.07
    rows, _ = smll_rot_trans(lib, se.Float(t1), se.Float(t3))
    t = np.array([[float(x) for x in r] for r in rows])
    assert np.abs(t @ t.T - np.eye(3)).max() < 1e-15
    angle = np.arccos((np.trace(t) - 1.0) / 2.0)
    assert angle == pytest.approx(2 * np.arcsin(np.hypot(t1, t3) / 2), rel=1e-12)


def test_tower_top_angular_velocity_is_the_exact_rate_of_the_frame(values):
    """omega_b (quaternion formula) equals skew^-1(-dT/dt T^T) of the SmllRotTrans frame, by central
    differences along a trajectory q(t) = q0 + u t (1e-7 relative)."""
    dofs = DOF_SETS["tower"]
    desc, _ = build_description("kane_se", dofs)
    q0 = np.zeros(16)
    u = np.zeros(16)
    q0[:4] = [0.4, 0.01, -0.3, 0.008]
    u[:4] = [0.3, -0.02, 0.25, 0.03]
    om = desc.frames["b"].omega
    m = _subs_map(desc, values, q0, u)
    om_num = np.array([_num(c, m) for c in om])
    lib = SymLib("symengine")

    def frame(q):
        th_fa = -(values["Twr_dphiFA_top1"] * q[0] + values["Twr_dphiFA_top2"] * q[1])
        th_ss = values["Twr_dphiSS_top1"] * q[2] + values["Twr_dphiSS_top2"] * q[3]
        rows, _ = smll_rot_trans(lib, se.Float(th_ss), se.Float(th_fa))
        return np.array([[float(x) for x in r] for r in rows])

    h = 1e-5
    t_dot = (frame(q0 + h * u) - frame(q0 - h * u)) / (2 * h)
    skew = -t_dot @ frame(q0).T          # omega in b components: -(dE/dt) E^T
    fd = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
    assert np.abs(fd - om_num).max() <= 1e-7 * np.abs(om_num).max()


@pytest.mark.parametrize("set_name", ["tower_yaw_drivetrain", "flap1_edge1"])
def test_velocities_are_time_derivatives_of_the_positions(values, set_name):
    """For every point and every shape feature, d(height)/dt = z2 . v (the heights are z2 . position):
    the velocities the description gives are the exact rates of its positions, which is what makes
    Lagrange's and Kane's equations of the same description identical (1e-12 relative)."""
    dofs = DOF_SETS[set_name]
    desc, _ = build_description("kane_se", dofs)
    rng = np.random.default_rng(3)
    q16, u16 = rng.normal(0, 0.3, 16), rng.normal(0, 0.5, 16)
    m = _subs_map(desc, values, q16, u16)
    items = [(desc.frames[p.frame].up, p.vel, p.height) for p in desc.points]
    for b in desc.flex:
        items += [(desc.frames[b.frame].up, v, h) for v, h in zip(b.vel, b.height, strict=True)]
    assert len(items) > 10
    for up, vel, height in items:
        rate = se.Integer(0)
        for qi, ui in zip(desc.q, desc.u, strict=True):
            rate += se.diff(height, qi) * ui
        for qp, up_rate in desc.prescribed:
            rate += se.diff(height, qp) * up_rate
        lhs, rhs = _num(rate, m), _num(dot(up, vel), m)
        assert abs(lhs - rhs) <= 1e-12 * max(1.0, abs(rhs))


def test_shape_integrals_reproduce_the_mass_summary(params, values):
    """Gram entries of the rigid features are ElastoDyn's blade mass summary; the modal Gram entries of
    the tower are its generalized masses without the top mass (parameters.TowerParameters.m_fa)."""
    b, t = params.blade, params.tower
    hr = params.spec.rotor.HubRad
    g = {k: v for k, v in values.items()}
    assert g[gram_name("Bl", BLADE_CANON, "1", "1")] == pytest.approx(b.mass, rel=1e-12)
    assert g[gram_name("Bl", BLADE_CANON, "1", "rho")] == pytest.approx(b.first_mom + hr * b.mass, rel=1e-12)
    assert g[gram_name("Bl", BLADE_CANON, "rho", "rho")] == pytest.approx(
        b.second_mom + 2 * hr * b.first_mom + hr**2 * b.mass, rel=1e-12)
    assert g["Twr_G_PhiFA1_PhiFA1"] == pytest.approx(t.m_fa[0] - params.twr_top_mass, rel=1e-12)
    assert g["Twr_G_PhiSS2_PhiSS2"] == pytest.approx(t.m_ss[1] - params.twr_top_mass, rel=1e-12)
    # the axial-shortening first moment is the tower's gravity destiffening integral sum m_J AxRed_J
    assert g["Twr_mu_SFA11"] == pytest.approx(float(np.sum(t.elem_mass * t.axred_fa[0, 0])), rel=1e-12)


def test_expression_size_does_not_depend_on_the_number_of_nodes():
    """The equations contain no node data, only the named constants (shape integrals), whose set is the
    same for a 17-node and a 60-node blade (only their values change): the expressions, hence their size,
    are independent of the number of analysis nodes."""
    import dataclasses

    from backends.lagrange_symbolic.codegen import count_ops, upper
    from backends.lagrange_symbolic.derive import derive

    spec = default_spec()
    fine = spec.replace(blade=dataclasses.replace(spec.blade, BldNodes=60))
    v17 = constant_values(turbine_parameters(spec))
    v60 = constant_values(turbine_parameters(fine))
    assert set(v17) == set(v60)
    assert v17["Bl_G_1_1"] != v60["Bl_G_1_1"]
    der = derive("kane_se", DOF_SETS["reduced"])
    # the derived expressions contain only named constants, never node data
    free = set()
    for e in upper(der.m) + der.f:
        free |= {str(s) for s in e.free_symbols}
    assert free - {f"q_{d}" for d in DOF_NAMES} - {f"u_{d}" for d in DOF_NAMES} <= set(v17)
    assert count_ops(upper(der.m) + der.f) > 0
