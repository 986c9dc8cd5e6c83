"""Rotor aerodynamics against OpenFAST's rigid_rated_aero, load transfer, geometry and coupling."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from test_aero_data import RIGID_OUT, needs_shared, nrel5mw_polars, read_ad_blade, read_out

from harness.physics.aero.bem import BEMOptions, bem_solve
from harness.physics.aero.bem_reference import bem_solve_reference
from harness.physics.aero.rotor import RotorAero, RotorState, rigid_rotor_geometry
from harness.physics.inflow import SteadyWindField
from harness.physics.mapping import lump_line_loads, transfer_line_loads
from harness.spec.cases import get_case

# ElastoDyn.dat of the NREL 5MW deck
TIP, HUB, PRECONE, TILT, OVERHANG = 63.0, 1.5, -2.5, -5.0, -5.0191
HUB_HEIGHT = 87.6 + 1.96256 + OVERHANG * np.sin(np.deg2rad(TILT))  # TowerHt + Twr2Shft + OverHang c1.z
RPM, WIND = 12.1, 11.4
#: AeroDyn BlOutNd of the OpenFAST reference runs (the built-in cases' [outputs] blade_nodes)
OUT_NODES = get_case("rigid_rated_aero").outputs.blade_nodes
#: the compiled solve and the numpy reference (same arguments and result)
SOLVERS = {"numba": bem_solve, "numpy": bem_solve_reference}


@functools.cache
def _rotor(backend: str = "numba") -> RotorAero:
    b = read_ad_blade()
    return RotorAero(
        b["span"],
        b["chord"],
        b["twist"],
        b["af"],
        nrel5mw_polars(),
        hub_radius=HUB,
        options=BEMOptions(),
        solver=SOLVERS[backend],
        out_nodes=OUT_NODES,
    )


def _geometry(azimuth_deg: float, pitch_deg: float = 0.0) -> RotorState:
    return rigid_rotor_geometry(
        TIP, HUB, PRECONE, TILT, OVERHANG, HUB_HEIGHT, azimuth_deg, RPM, pitch_deg, read_ad_blade()["span"]
    )


@functools.cache
def _rigid_rated(backend: str) -> tuple[dict[str, float], dict[str, float], dict[str, np.ndarray]]:
    """Means over the last 5 s of the reference and of our model at the reference's azimuths."""
    ref = read_out(RIGID_OUT)
    sel = ref["Time"] > ref["Time"][-1] - 5.0 + 1e-9
    rot = _rotor(backend)
    wind = SteadyWindField(WIND)
    warm = None
    rows: list[dict[str, float]] = []
    for az in ref["Azimuth"][sel]:
        res = rot.evaluate(_geometry(float(az)), wind, warm, t=0.0)
        warm = res.warm
        rows.append({**res.rotor, **res.node_channels()})
    mine = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    ref_sel = {k: v[sel] for k, v in ref.items()}
    return (
        {k: float(v.mean()) for k, v in ref_sel.items()},
        {k: float(v.mean()) for k, v in mine.items()},
        {**{f"ref:{k}": v for k, v in ref_sel.items()}, **{f"our:{k}": v for k, v in mine.items()}},
    )


# ---------------------------------------------------------------- (a) OpenFAST rigid_rated_aero
@needs_shared
@pytest.mark.skipif(not RIGID_OUT.exists(), reason="reference run not available")
@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_rigid_rated_aero_matches_openfast(backend: str) -> None:
    ref, our, series = _rigid_rated(backend)
    assert series["ref:Time"].size == 500
    # acceptance criteria of the issue
    for k in ("RtAeroCp", "RtAeroCt"):
        assert our[k] == pytest.approx(ref[k], rel=5e-3), k
    fx_scale = max(abs(ref[f"B1N{m}Fx"]) for m in range(1, 10))
    fy_scale = max(abs(ref[f"B1N{m}Fy"]) for m in range(1, 10))
    for m in range(1, 10):
        n = f"B1N{m}"
        assert our[n + "Alpha"] == pytest.approx(ref[n + "Alpha"], abs=0.1), n
        assert our[n + "AxInd"] == pytest.approx(ref[n + "AxInd"], abs=0.005), n
        assert our[n + "Fx"] == pytest.approx(ref[n + "Fx"], abs=0.01 * max(abs(ref[n + "Fx"]), fx_scale)), n
        assert our[n + "Fy"] == pytest.approx(ref[n + "Fy"], abs=0.01 * max(abs(ref[n + "Fy"]), fy_scale)), n
    # measured agreement is at the 7-digit output precision of the .out file: guard it tightly
    for k in ("RtAeroCp", "RtAeroCt", "RtAeroCq", "RtAeroFxh", "RtAeroMxh", "RtAeroPwr", "RtTSR", "RtVAvgxh"):
        assert our[k] == pytest.approx(ref[k], rel=2e-6), k
    assert our["RtSkew"] == pytest.approx(5.0, abs=1e-9)
    for m in range(1, 10):
        n = f"B1N{m}"
        for q, tol in (
            ("Alpha", 1e-4),
            ("Phi", 1e-4),
            ("AxInd", 1e-5),
            ("TnInd", 1e-5),
            ("Fx", 1e-5),
            ("Fy", 1e-5),
        ):
            # per sample, not just the mean: the skew model follows the azimuth exactly
            err = np.max(np.abs(series[f"our:{n}{q}"] - series[f"ref:{n}{q}"]))
            assert err < tol * max(1.0, abs(ref[n + q])), (n + q, err)


# ---------------------------------------------------------------- integration and load transfer
def _exact_integrals(s: np.ndarray, f: np.ndarray, m: np.ndarray, axis: np.ndarray):
    """int f ds and int (s axis x f + m) ds for piecewise-linear f, m (Simpson is exact here)."""
    F = np.zeros(3)
    M = np.zeros(3)
    for j in range(s.size - 1):
        L = s[j + 1] - s[j]
        for w, t in ((1 / 6, 0.0), (4 / 6, 0.5), (1 / 6, 1.0)):
            sj = s[j] + t * L
            fj = (1 - t) * f[j] + t * f[j + 1]
            mj = (1 - t) * m[j] + t * m[j + 1]
            F += w * L * fj
            M += w * L * (np.cross(sj * axis, fj) + mj)
    return F, M


@needs_shared
@pytest.mark.parametrize("struct", ["elastodyn17", "nonuniform"])
def test_transfer_line_loads_conserves_force_and_root_moment(struct: str) -> None:
    span = read_ad_blade()["span"]
    rng = np.random.default_rng(11)
    f = rng.normal(size=(span.size, 3)) * 1e3
    m = rng.normal(size=(span.size, 3)) * 1e2
    if struct == "elastodyn17":  # ElastoDyn: BldNodes = 17 equal elements over BldFlexL = 61.5 m
        dr = np.full(17, 61.5 / 17)
        s_str = (np.arange(17) + 0.5) * dr
    else:
        dr = np.array([2.7333, 2.7333, 2.7333] + [4.1] * 11 + [2.7333, 2.7333, 2.7333])
        s_str = np.cumsum(dr) - dr / 2
    axis = np.array([0.0, 0.0, 1.0])
    fd, md = transfer_line_loads(span, f, m, s_str, struct_dr=dr if struct == "nonuniform" else None)
    assert fd.shape == (s_str.size, 3)
    F_exact, M_exact = _exact_integrals(span, f, m, axis)
    F_got = (fd * dr[:, None]).sum(axis=0)
    M_got = (np.cross(s_str[:, None] * axis, fd * dr[:, None]) + md * dr[:, None]).sum(axis=0)
    np.testing.assert_allclose(F_got, F_exact, rtol=1e-12, atol=1e-12 * np.abs(F_exact).max())
    np.testing.assert_allclose(M_got, M_exact, rtol=1e-12, atol=1e-12 * np.abs(M_exact).max())
    # a uniform line load stays (nearly) uniform on equal structural elements
    if struct == "elastodyn17":
        fu, _ = transfer_line_loads(
            span, np.tile([1.0, 2.0, 0.0], (span.size, 1)), np.zeros((span.size, 3)), s_str
        )
        assert (fu * dr[:, None]).sum(axis=0) == pytest.approx([61.4999, 2 * 61.4999, 0.0])


def test_lumping_is_the_exact_integral_in_three_dimensions() -> None:
    rng = np.random.default_rng(5)
    p = np.cumsum(rng.uniform(0.5, 2.0, size=(6, 3)), axis=0)
    f = rng.normal(size=(2, 6, 3))
    m = rng.normal(size=(2, 6, 3))
    F, M = lump_line_loads(p, f, m)
    for b in range(2):
        Fe = np.zeros(3)
        Me = np.zeros(3)
        for j in range(5):
            L = np.linalg.norm(p[j + 1] - p[j])
            for w, t in ((1 / 6, 0.0), (4 / 6, 0.5), (1 / 6, 1.0)):
                pt = (1 - t) * p[j] + t * p[j + 1]
                ft = (1 - t) * f[b, j] + t * f[b, j + 1]
                Fe += w * L * ft
                Me += w * L * (np.cross(pt, ft) + (1 - t) * m[b, j] + t * m[b, j + 1])
        np.testing.assert_allclose(F[b].sum(axis=0), Fe, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose((np.cross(p, F[b]) + M[b]).sum(axis=0), Me, rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------- geometry, inflow and coupling
@needs_shared
def test_rigid_geometry_follows_elastodyn_conventions() -> None:
    st = _geometry(0.0)
    assert st.hub_position[2] == pytest.approx(90.0, abs=1e-4)
    assert st.hub_position[0] == pytest.approx(OVERHANG * np.cos(np.deg2rad(TILT)))
    np.testing.assert_allclose(st.shaft_axis, [np.cos(np.deg2rad(5)), 0.0, -np.sin(np.deg2rad(5))])
    i1, i2, i3 = st.root_frames[0]
    assert i3[2] > 0.99 and i3 @ st.shaft_axis == pytest.approx(
        np.sin(np.deg2rad(PRECONE))
    )  # up, coned upwind
    assert i2 == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)  # blade 1 up: moves towards -y = -i2
    assert np.cross(i1, i2) == pytest.approx(i3)
    v = st.velocities[0, -1]
    assert v @ i2 == pytest.approx(-RPM * np.pi / 30 * (HUB + 61.4999) * np.cos(np.deg2rad(2.5)))
    st90 = _geometry(90.0)
    assert st90.root_frames[0, 2, 1] < -0.99  # azimuth 90 deg: blade 1 points to -y
    np.testing.assert_allclose(st.positions[1], _geometry(120.0).positions[0], atol=1e-12)


def test_steady_wind_shear_and_propagation_direction() -> None:
    w = SteadyWindField(10.0, ref_height=90.0, shear_exp=0.2, propagation_dir_deg=90.0)
    v = w.velocity(0.0, np.array([[0.0, 0.0, 45.0], [3.0, 1.0, 90.0], [0.0, 0.0, -1.0]]))
    assert v[0] == pytest.approx([0.0, -10.0 * 0.5**0.2, 0.0], abs=1e-12)
    assert v[1] == pytest.approx([0.0, -10.0, 0.0], abs=1e-12)
    assert v[2] == pytest.approx([0.0, 0.0, 0.0])
    assert SteadyWindField(10.0, propagation_dir_deg=30.0).hub_velocity(0.0) == pytest.approx(
        [10.0 * np.cos(np.pi / 6), -10.0 * np.sin(np.pi / 6), 0.0], abs=1e-12
    )


@needs_shared
def test_structural_velocity_enters_the_relative_wind() -> None:
    """Moving every node downwind at u is the same as a wind slower by u (no shear)."""
    rot = _rotor()
    st = _geometry(33.0)
    u = 1.7
    moved = RotorState(
        st.positions,
        st.velocities + np.array([u, 0.0, 0.0]),
        st.frames,
        st.pitch,
        st.hub_position,
        st.shaft_axis,
        st.rotor_speed,
        st.root_frames,
    )
    a = rot.evaluate(moved, SteadyWindField(WIND), t=0.0)
    b = rot.evaluate(st, SteadyWindField(WIND - u), t=0.0)
    np.testing.assert_allclose(a.force, b.force, rtol=1e-12, atol=1e-9)
    assert a.rotor["RtAeroPwr"] == pytest.approx(b.rotor["RtAeroPwr"], rel=1e-12)
    assert a.rotor["RtAeroPwr"] < rot.evaluate(st, SteadyWindField(WIND), t=0.0).rotor["RtAeroPwr"]


@needs_shared
def test_loads_are_consistent_with_rotor_outputs_and_node_channels() -> None:
    rot = _rotor()
    st = _geometry(47.0, pitch_deg=2.0)
    res = rot.evaluate(st, SteadyWindField(WIND, shear_exp=0.2), t=0.0)
    ch = res.node_channels(blades=(0, 1, 2))
    # node channels are the loads projected on the element frame
    j = 8  # AeroDyn node 9 = B{k}N4
    for k in range(3):
        xe = st.root_frames[k, 0]
        assert ch[f"B{k + 1}N4Fx"] == pytest.approx(res.force[k, j] @ xe, rel=1e-12)
        assert ch[f"B{k + 1}N4Fy"] == pytest.approx(-(res.force[k, j] @ st.root_frames[k, 1]), rel=1e-12)
        assert ch[f"B{k + 1}N4Alpha"] == pytest.approx(ch[f"B{k + 1}N4Phi"] - 2.0 - 7.795, abs=1e-9)
    # power = Omega * (shaft torque) and thrust from the lumped loads about the apex
    assert res.rotor["RtAeroPwr"] == pytest.approx(st.rotor_speed * res.moment_hub @ st.shaft_axis, rel=1e-12)
    assert res.rotor["RtAeroFxh"] == pytest.approx(res.force_hub @ st.shaft_axis, rel=1e-12)
    # shear makes the blades differ; pitching to feather lowers the thrust
    assert abs(ch["B1N6AxInd"] - ch["B2N6AxInd"]) > 1e-3
    assert (
        res.rotor["RtAeroCt"]
        < rot.evaluate(_geometry(47.0), SteadyWindField(WIND, shear_exp=0.2), t=0.0).rotor["RtAeroCt"]
    )


@needs_shared
def test_warm_start_gives_identical_loads_with_one_evaluation() -> None:
    rot = _rotor("numpy")
    st = _geometry(12.0)
    cold = rot.evaluate(st, SteadyWindField(WIND), t=0.0)
    warm = rot.evaluate(st, SteadyWindField(WIND), cold.warm, t=0.0)
    assert warm.bem.n_eval == 1 and cold.bem.n_eval > 3
    np.testing.assert_array_equal(warm.force, cold.force)
