"""The reduced literature model (backends/reduced): its sympy-derived equations against an independent
numeric Newton-Euler derivation of the same kinematics, and physical facts of the model.

The hand derivation below sums over the actual ElastoDyn nodes (no shape integrals) and forms every
acceleration from rigid-body kinematics, ``a_P = a_Q + alpha x rho + omega x (omega x rho)
+ 2 omega x v_rel + a_rel``, then Kane's equations ``M_rs = sum m v_r.v_s + w_r.I.w_s``,
``f_r = sum v_r.(F - m a_t) - w_r.(I alpha_t + omega x I omega) - (K q + C u)_r``.
Agreement is required to 1e-9 of each matrix's largest entry.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from backends.reduced.coupling import ReducedAero
from backends.reduced.derive import NDOF, equations
from backends.reduced.model import ReducedModel
from backends.reduced.simulate import _check
from harness.errors import CaseError, SimulationError
from harness.physics.structure import turbine_parameters
from harness.run.registry import SimOptions, get_backend
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.verify.channels import PAPER_CHANNELS

X, Y, Z = np.eye(3)


@pytest.fixture(scope="module")
def params():
    return turbine_parameters(default_spec())


def _model(params, rotation=False, **initial):
    case = get_case("rated_steady")
    case = dataclasses.replace(case, initial=dataclasses.replace(case.initial, Azimuth=37.0, **initial))
    return ReducedModel.from_case(params, case, tower_rotation=rotation)


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def hand_equations(params, model: ReducedModel, q, u, t, rotation: bool):
    """Independent Newton-Euler/Kane assembly over the ElastoDyn nodes: returns ``(M, f)`` (no aero)."""
    spec = params.spec
    bp, tp = params.blade, params.tower
    g = model.p[0]
    om = model.omega
    psi = model.psi0 + om * t
    fa_top, ss_top = tp.phi_fa_top[0], tp.phi_ss_top[0]
    dfa, dss = tp.dphi_fa_top[0], tp.dphi_ss_top[0]
    zs, rh = spec.nacelle.Twr2Shft, spec.rotor.HubRad
    mass = np.zeros((NDOF, NDOF))
    f = np.zeros(NDOF)

    def point(m, v_r, a_t):
        nonlocal mass, f
        mass += m * v_r @ v_r.T
        f += v_r @ (-m * g * Z - m * a_t)

    # tower nodes and tower-top point mass: translation only
    for mt, a, b in zip(tp.elem_mass, tp.phi_fa[0], tp.phi_ss[0], strict=True):
        v = np.zeros((NDOF, 3))
        v[0], v[1] = a * X, -b * Y
        point(mt, v, np.zeros(3))
    v_o = np.zeros((NDOF, 3))
    v_o[0], v_o[1] = fa_top * X, -ss_top * Y
    point(params.nac_mass + params.yaw_br_mass, v_o, np.zeros(3))
    # tower-top frame T, its angular velocity and the velocity-dependent angular acceleration
    if rotation:
        beta, gamma = dss * q[1], dfa * q[0]
        bdot, gdot = dss * u[1], dfa * u[0]
        rot = _rx(beta) @ _ry(gamma)
        tx, ty, tz = rot[:, 0], rot[:, 1], rot[:, 2]
        w_t = np.zeros((NDOF, 3))
        w_t[1], w_t[0] = dss * X, dfa * ty
        omega_t = bdot * X + gdot * ty
        alpha_t = gdot * np.cross(omega_t, ty)
    else:
        tx, ty, tz = X, Y, Z
        w_t = np.zeros((NDOF, 3))
        omega_t = alpha_t = np.zeros(3)
    # rotor frame R turning at Omega about T.x
    ry_ = np.cos(psi) * ty + np.sin(psi) * tz
    rz_ = -np.sin(psi) * ty + np.cos(psi) * tz
    omega_r = omega_t + om * tx
    alpha_r = alpha_t + om * np.cross(omega_t, tx)
    # apex Q (hub mass) and the hub's polar inertia about the shaft
    rho_q = zs * tz
    v_q = v_o + np.cross(w_t, rho_q)
    a_q = np.cross(alpha_t, rho_q) + np.cross(omega_t, np.cross(omega_t, rho_q))
    point(params.hub_mass, v_q, a_q)
    jh = params.hub_iner
    inertia = jh * np.outer(tx, tx)
    mass += w_t @ inertia @ w_t.T
    f -= w_t @ (inertia @ alpha_r + np.cross(omega_r, inertia @ omega_r))
    # blade nodes (and the tip mass, zero for the NREL 5MW)
    r_all = np.concatenate([bp.r_nodes, [bp.flex_length]])
    f_all = np.concatenate([bp.phi[0], [bp.phi_tip[0]]])
    m_all = np.concatenate([bp.elem_mass, [bp.tip_mass]])
    for k in range(3):
        ang = 2 * np.pi * k / 3
        e_k = np.cos(ang) * rz_ - np.sin(ang) * ry_
        for m, r, fl in zip(m_all, r_all, f_all, strict=True):
            rho = (rh + r) * e_k + fl * q[2 + k] * tx
            v_rel = fl * u[2 + k] * tx
            v = v_q + np.cross(w_t, rho)
            v[2 + k] += fl * tx
            a_t = (
                a_q
                + np.cross(alpha_r, rho)
                + np.cross(omega_r, np.cross(omega_r, rho))
                + 2 * np.cross(omega_r, v_rel)
            )
            point(m, v, a_t)
    kk = np.diag([tp.k_fa[0, 0], tp.k_ss[0, 0], *[bp.k_modal[0, 0]] * 3])
    cc = np.diag([tp.c_fa[0, 0], tp.c_ss[0, 0], *[bp.c_modal[0, 0]] * 3])
    return mass, f - kk @ q - cc @ u


@pytest.mark.parametrize("rotation", [False, True])
def test_symbolic_equations_match_hand_newton_euler(params, rotation) -> None:
    """M and f of the sympy derivation (shape integrals) equal the node-wise Newton-Euler assembly to 1e-9
    at random states, for the literature model and the tower-rotation variant."""
    model = _model(params, rotation)
    rng = np.random.default_rng(7 if rotation else 3)
    for _ in range(5):
        q = rng.uniform(-1, 1, NDOF) * np.array([3.0, 3.0, 6.0, 6.0, 6.0])
        u = rng.uniform(-1, 1, NDOF) * np.array([1.0, 1.0, 4.0, 4.0, 4.0])
        t = float(rng.uniform(0, 100))
        m_sym, f_sym = model.mass(q, t), model.forcing(q, u, t)
        m_hand, f_hand = hand_equations(params, model, q, u, t, rotation)
        assert np.max(np.abs(m_sym - m_hand)) <= 1e-9 * np.max(np.abs(m_hand))
        assert np.max(np.abs(f_sym - f_hand)) <= 1e-9 * np.max(np.abs(f_hand))


def test_literature_model_is_linear_time_invariant(params) -> None:
    """Without elastic rotations and axial shortening, M is constant and f = -K q - C u: the rotating
    blades' inertia forces cancel over the three blades and gravity does no work on any DOF."""
    model = _model(params)
    rng = np.random.default_rng(11)
    m0 = model.mass(np.zeros(NDOF), 0.0)
    kk = np.diag([params.tower.k_fa[0, 0], params.tower.k_ss[0, 0], *[params.blade.k_modal[0, 0]] * 3])
    cc = np.diag([params.tower.c_fa[0, 0], params.tower.c_ss[0, 0], *[params.blade.c_modal[0, 0]] * 3])
    for _ in range(4):
        q, u, t = rng.normal(size=NDOF), rng.normal(size=NDOF), float(rng.uniform(0, 50))
        assert np.allclose(model.mass(q, t), m0, rtol=0, atol=1e-9 * np.abs(m0).max())
        assert np.allclose(model.forcing(q, u, t), -kk @ q - cc @ u, rtol=1e-12, atol=1e-9)
    # the side-to-side DOF couples to nothing; the mass matrix is symmetric positive definite
    assert np.all(m0[1, [0, 2, 3, 4]] == 0.0)
    assert np.allclose(m0, m0.T, rtol=0, atol=0)
    assert np.all(np.linalg.eigvalsh(m0) > 0)
    # generalized masses: tower SS1 = sum m phi^2 + tower-top mass phi_top^2; blade = sum m phi^2
    tp, bp = params.tower, params.blade
    assert m0[1, 1] == pytest.approx(
        np.sum(tp.elem_mass * tp.phi_ss[0] ** 2) + params.twr_top_mass * tp.phi_ss_top[0] ** 2, rel=1e-12
    )
    assert m0[2, 2] == pytest.approx(np.sum(bp.elem_mass * bp.phi[0] ** 2), rel=1e-12)


def test_partial_velocities_are_the_velocity_coefficients(params) -> None:
    """v(q, u, t) - v(q, 0, t) = sum_r v_r u_r exactly (u enters the velocities linearly), for the blade
    points and the rotor's angular velocity, in both variants."""
    rng = np.random.default_rng(5)
    span = params.blade.r_nodes
    flap = params.blade.phi[0]
    for rotation in (False, True):
        model = _model(params, rotation)
        q, u, t = rng.normal(size=NDOF), rng.normal(size=NDOF), 3.7
        _, v, part = model.blade_points(q, u, t, span, flap)
        _, v0, _ = model.blade_points(q, np.zeros(NDOF), t, span, flap)
        assert np.allclose(v - v0, np.einsum("knrx,r->knx", part, u), rtol=0, atol=1e-12 * np.abs(v).max())
        _, om, wp, _ = model.rotor(q, u, t)
        _, om0, _, _ = model.rotor(q, np.zeros(NDOF), t)
        assert np.allclose(om - om0, u @ wp, atol=1e-14)
        assert om0 @ model.rotor(q, u, t)[0][0] == pytest.approx(model.omega, rel=1e-12)


def test_rotor_state_global_blade_frames(params) -> None:
    """Undeflected rotor at rest position: the apex on the tower axis at TowerHt + Twr2Shft, nodes at
    HubRad + span along orthonormal right-handed blade frames with i1 downwind, moving at Omega x r."""
    spec = default_spec()
    case = get_case("rated_steady")
    model = ReducedModel.from_case(params, case)
    aero = ReducedAero(model, spec, case)
    st = aero.rotor_state(np.zeros(NDOF), np.zeros(NDOF), 1.3)
    apex = np.array([0.0, 0.0, spec.tower.TowerHt + spec.nacelle.Twr2Shft])
    assert np.allclose(st.hub_position, apex, atol=1e-12)
    fr = st.frames
    assert np.allclose(np.einsum("knab,kncb->knac", fr, fr), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(fr), 1.0, atol=1e-12)
    assert np.allclose(fr[..., 0, :], X, atol=1e-14)
    rad = np.linalg.norm(st.positions - apex, axis=-1)
    assert np.allclose(rad, spec.rotor.HubRad + aero.span_ad, rtol=1e-12)
    assert np.allclose(st.velocities, model.omega * np.cross(X, st.positions - apex), atol=1e-12)
    assert st.rotor_speed == pytest.approx(12.1 * np.pi / 30, rel=1e-12)


def test_generalized_aero_forces_project_the_loads(params) -> None:
    """For arbitrary nodal loads: Q_TFA1 = phi_FA(top) sum F_x dR, Q_TSS1 = -phi_SS(top) sum F_y dR,
    Q_BkF1 = sum phi_F1 F_x dR over blade k; moments do no work (no elastic rotation)."""
    spec = default_spec()
    case = get_case("rated_steady")
    model = ReducedModel.from_case(params, case)
    aero = ReducedAero(model, spec, case)
    rng = np.random.default_rng(2)
    f_st = rng.normal(size=(3, params.blade.r_nodes.size, 3)) * 1e3
    m_st = rng.normal(size=f_st.shape) * 1e3
    qa = aero.generalized_forces(rng.normal(size=NDOF), rng.normal(size=NDOF), 2.0, f_st, m_st)
    dr, tp = params.blade.dr, params.tower
    assert qa[0] == pytest.approx(tp.phi_fa_top[0] * f_st[..., 0].sum() * dr, rel=1e-12)
    assert qa[1] == pytest.approx(-tp.phi_ss_top[0] * f_st[..., 1].sum() * dr, rel=1e-12)
    for k in range(3):
        assert qa[2 + k] == pytest.approx(np.sum(params.blade.phi[0] * f_st[k, :, 0]) * dr, rel=1e-12)


def test_short_rated_run_is_symmetric_and_registered() -> None:
    """rated_steady, 2 s through the registry: the three blades deflect identically and the tower
    side-to-side motion stays zero (uniform wind, no tilt, no gravity work: nothing excites it); outputs
    carry OpenFAST names with NacYaw = 0, IPDefl1 = 0 and LSSTipVxa = 12.1 rpm."""
    res = get_backend("reduced").simulate(
        default_spec(), get_case("rated_steady").with_sim(tmax=2.0), SimOptions()
    )
    assert np.max(np.abs(res["TTDspSS"])) < 1e-12
    assert np.max(np.abs(res["OoPDefl1"] - res["OoPDefl2"])) < 1e-9
    assert np.all(res["NacYaw"] == 0) and np.all(res["IPDefl1"] == 0)
    assert np.allclose(res["LSSTipVxa"], 12.1)
    assert res["OoPDefl1"][-1] > 3.0 and res["TTDspFA"].max() > 0.2  # the thrust bends blades and tower
    assert res.units["OoPDefl1"] == "(m)" and res.units["RtAeroCp"] == "(-)"
    assert 0.4 < res["RtAeroCp"][-1] < 0.55


def test_user_errors() -> None:
    spec = default_spec()
    case = get_case("rated_steady").with_sim(tmax=0.01)
    with pytest.raises(CaseError, match="unknown option"):
        get_backend("reduced").simulate(spec, case, SimOptions(extra={"bogus": "1"}))
    with pytest.raises(CaseError, match="1: pitch file .* does not exist"):
        get_backend("reduced").simulate(spec, case, SimOptions(extra={"pitch": "1"}))
    with pytest.raises(CaseError, match="tower_rotation"):
        get_backend("reduced").simulate(spec, case, SimOptions(extra={"tower_rotation": "maybe"}))
    yawed = dataclasses.replace(case, initial=dataclasses.replace(case.initial, NacYaw=5.0))
    with pytest.raises(CaseError, match="no nacelle yaw"):
        get_backend("reduced").simulate(spec, yawed, SimOptions())


def test_free_decay_without_aero_matches_closed_form() -> None:
    """free_decay_parked (no aero): the side-to-side DOF is an uncoupled oscillator, so TTDspSS follows
    the closed-form damped cosine of k_SS, c_SS and its generalized mass to integration accuracy."""
    params = turbine_parameters(default_spec())
    case = get_case("free_decay_parked").with_sim(tmax=10.0)
    res = get_backend("reduced").simulate(default_spec(), case, SimOptions())
    m = ReducedModel.from_case(params, case).mass(np.zeros(NDOF), 0.0)[1, 1]
    k, c = params.tower.k_ss[0, 0], params.tower.c_ss[0, 0]
    wn = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    x0 = case.initial.TTDspSS
    t = res.time
    exact = x0 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    assert np.max(np.abs(res["TTDspSS"] - exact)) < 1e-6 * abs(x0)
    assert equations(False) is equations(False)  # the derivation is cached per variant


def test_cli_simulate_reduced(tmp_path) -> None:
    """``kanewt simulate --backend reduced`` writes an OpenFAST-style .out with the paper channels."""
    from harness.cli import main
    from harness.results import read_out

    out = tmp_path / "r.out"
    code = main(
        [
            "simulate",
            "--backend",
            "reduced",
            "--case",
            "rated_steady",
            "--tmax",
            "0.5",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert code in (0, None)
    r = read_out(out)
    for ch in (*PAPER_CHANNELS, "Q_B1F1", "RtAeroCp"):
        assert ch in r.channels
    assert r.metadata["backend"] == "reduced" and r.time[-1] == pytest.approx(0.5)


def test_linear_model_is_the_linearized_equations() -> None:
    """The registered ``linear_model`` (``M du/dt = -K q - C u`` about zero deflection) equals the central
    differences of the model's accelerations there, and its mass matrix is ``M(0, 0)``."""
    spec, case = default_spec(), get_case("rated_steady")
    lin = get_backend("reduced").linear_model(spec, case, case.initial.RotSpeed, False)
    model = ReducedModel.from_case(turbine_parameters(spec), case)
    assert lin.dofs == tuple(model.dofs)
    np.testing.assert_allclose(lin.mass, model.mass(np.zeros(NDOF), 0.0), rtol=1e-14)
    n, h = NDOF, 1e-6
    a = np.empty((2 * n, 2 * n))
    for k in range(2 * n):
        x = np.zeros(2 * n)
        x[k] = h
        up = model.accelerations(x[:n], x[n:], 0.0)
        dn = model.accelerations(-x[:n], -x[n:], 0.0)
        a[:n, k] = x[n:] / h
        a[n:, k] = (up - dn) / (2 * h)
    np.testing.assert_allclose(lin.a, a, rtol=1e-6, atol=1e-9 * np.abs(a).max())


def test_compiled_aero_equals_numpy_path(params) -> None:
    """The shared compiled kernels (CompiledRotor: wind, BEM, load mapping) give the numpy path's generalized
    forces to 1e-10 relative and its output channels (same names, same order) to 1e-10 relative, over three
    successive warm-started evaluations of a deflected, moving state; on both paths the channels of the recorded
    evaluations turned into columns at once (``record`` / ``output_table``, as the simulation does) are exactly
    the channels of each evaluation (same names, same order, bit-identical numbers)."""
    spec, case = default_spec(), get_case("rated_steady")
    model = ReducedModel.from_case(params, case)
    fast, slow = ReducedAero(model, spec, case), ReducedAero(model, spec, case, compiled=False)
    assert fast.kernel is not None and slow.kernel is None
    rng = np.random.default_rng(5)
    q, u = np.zeros(NDOF), np.zeros(NDOF)
    rows_f: list[dict[str, float]] = []
    rows_s: list[dict[str, float]] = []
    for n in range(3):
        t = 0.005 * n
        q = q + rng.normal(size=NDOF) * 0.05
        u = u + rng.normal(size=NDOF) * 0.1
        qa_f, qa_s = fast(t, q, u), slow(t, q, u)
        assert np.abs(qa_s).max() > 1e3
        assert np.abs(qa_f - qa_s).max() <= 1e-10 * np.abs(qa_s).max()
        out_f, out_s = fast.outputs(t), slow.outputs(t)
        assert list(out_f) == list(out_s)
        for name, want in out_s.items():
            assert out_f[name] == pytest.approx(want, rel=1e-10, abs=1e-12), name
        fast.record(t)
        slow.record(t)
        rows_f.append(out_f)
        rows_s.append(out_s)
    times = 0.005 * np.arange(3)
    for aero, rows in ((fast, rows_f), (slow, rows_s)):
        table = aero.output_table(times)
        assert list(table) == list(rows[0])
        for name, col in table.items():
            assert np.array_equal(col, [r[name] for r in rows]), name


def test_first_compiled_evaluation_holds_the_compile_lock(params, monkeypatch: pytest.MonkeyPatch) -> None:
    """The shared kernels' first evaluation in a process (which may compile them) runs under the lock file beside
    numba's cache of rotor_loads, so that a concurrent first run (an xdist worker, kane_native's compile child)
    waits and then loads them; later evaluations do not take it."""
    import contextlib

    from harness.physics.aero import rotor_compiled, rotor_kernel

    entered: list[int] = []

    @contextlib.contextmanager
    def recording_lock():  # noqa: ANN202 - a context manager
        entered.append(1)
        with rotor_kernel.first_compile_lock():
            yield

    monkeypatch.setattr(rotor_compiled, "first_compile_lock", recording_lock)
    spec, case = default_spec(), get_case("rated_steady")
    aero = ReducedAero(ReducedModel.from_case(params, case), spec, case)
    for n in range(3):
        aero(0.005 * n, np.zeros(NDOF), np.zeros(NDOF))
    assert entered == [1]
    assert (Path(rotor_kernel.rotor_loads._cache.cache_path) / "kanewt-rotor_loads.lock").is_file()


def test_state_check_names_nonfinite_channel_and_large_deflection() -> None:
    """The step check of the simulation: a finite state within 100 m passes, also with a rate above 100 m/s (only
    deflections are bounded); a NaN names its channel (QD_ for a rate); a 150 m deflection is refused."""
    x = np.zeros(2 * NDOF)
    x[:NDOF] = 99.0
    x[NDOF:] = 1e3
    _check(x, 1, 0.005)
    bad = x.copy()
    bad[NDOF + 2] = np.nan
    with pytest.raises(SimulationError, match=r"non-finite \(QD_B1F1\)"):
        _check(bad, 1, 0.005)
    bad = x.copy()
    bad[1] = -150.0
    with pytest.raises(SimulationError, match="deflections exceed 100 m"):
        _check(bad, 1, 0.005)
