"""AeroDyn's aerodynamic-centre offsets (BlCrvAC, BlSwpAC) and curvature angle (BlCrvAng): node positions and
orientations on the structural line mesh, the load transfer back, and the rigid rotor against a live OpenFAST
run of an NREL 5MW whose AeroDyn blade has the offsets of OpenFAST's regression-test blade file."""

from __future__ import annotations

import dataclasses
import functools
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from backends.kane_native.coupled import AeroElasticLoads
from backends.kane_native.fast import FastKane
from backends.kane_native.simulate import build
from harness.deck.aerodyn import cant_angle_deg, read_ad_blade
from harness.physics.aero.bem import Stations
from harness.physics.aero.from_spec import aero_centre_offsets, rotor_aero_from_spec
from harness.physics.aero.rotor import _element_frames, rigid_rotor_geometry
from harness.physics.inflow import SteadyWindField
from harness.physics.mapping import Line2MotionMap, LineToPointMap, lump_line_loads
from harness.results import Result
from harness.run.registry import SimOptions, get_backend
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.spec.model import TurbineSpec

#: The NREL 5MW AeroDyn blade of OpenFAST's regression tests as shipped in the ROSCO wheel (aerodynamic centre
#: off the pitch axis: BlSwpAC down to -0.57 m, BlCrvAC down to -0.12 m).
ROSCO_BLADE = Path("Examples/Test_Cases/NREL-5MW/NRELOffshrBsline5MW_AeroDyn_blade.dat")
PROJECT_BUILD = Path("/work/openfast/install/bin/openfast")


def _rosco_blade_file() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("rosco")
    roots = [Path(p).parent for p in (spec.submodule_search_locations or [])] if spec else []
    for root in roots:
        if (root / ROSCO_BLADE).is_file():
            return root / ROSCO_BLADE
    pytest.skip("the rosco wheel's Examples/Test_Cases (NREL 5MW AeroDyn blade with offsets) is not installed")


@functools.cache
def offset_spec(curvature: bool) -> TurbineSpec:
    """The embedded NREL 5MW with the regression-test blade's BlCrvAC, BlSwpAC; with ``curvature`` also the
    curvature angle AeroDyn computes from that prebend (AeroDyn_IO.f90 setCantAngle)."""
    base = default_spec()
    ab = base.aero_blade
    reg = read_ad_blade(_rosco_blade_file(), len(base.airfoils))
    crv, swp = np.asarray(reg.BlCrvAC, float), np.asarray(reg.BlSwpAC, float)
    ang = cant_angle_deg(np.asarray(ab.BlSpn), crv, np.asarray(ab.BlChord), np.asarray(ab.BlTwist)) if curvature \
        else np.zeros_like(crv)
    return base.replace(aero_blade=dataclasses.replace(ab, BlCrvAC=crv, BlSwpAC=swp, BlCrvAng=ang))


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


# ---------------------------------------------------------------------------------------------- mapping
def test_motion_map_moves_offset_nodes_rigidly() -> None:
    """A rigidly moving straight line (rotation R, translation c, angular velocity w): the mapped offset nodes
    are at c + R p_ref and move with v_c + w x (x - c), exactly (Transfer_Motions_Line2_to_Point)."""
    rng = np.random.default_rng(5)
    src = np.array([0.0, 2.0, 5.5, 9.0, 12.0])
    dst = np.array([0.0, 1.0, 4.0, 7.7, 11.9, 12.0])
    off = rng.normal(0.0, 0.3, (dst.size, 2))
    mm = Line2MotionMap(src, dst, off)
    rot, c, vc, w = _rotation(rng), rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    p_src = np.column_stack([np.zeros((src.size, 2)), src])
    p_dst = np.column_stack([off, dst])
    x_src = c + p_src @ rot.T
    frames = np.broadcast_to(rot.T, (src.size, 3, 3))           # rows: the rotated local axes
    v_src = vc + np.cross(w, x_src - c)
    x = mm.positions(x_src, frames)
    np.testing.assert_allclose(x, c + p_dst @ rot.T, rtol=0, atol=1e-13)
    v = mm.velocities(x, x_src, v_src, np.broadcast_to(w, x_src.shape))
    np.testing.assert_allclose(v, vc + np.cross(w, x - c), rtol=0, atol=1e-13)
    assert mm.has_offsets and not Line2MotionMap(src, dst).has_offsets


def test_motion_map_of_a_bent_line_carries_the_rotated_arm() -> None:
    """Two source nodes with different rotations: the destination is the shape-function average of each node's
    position plus its own rotated arm (not the interpolated position), the difference is second order."""
    src, dst = np.array([0.0, 4.0]), np.array([1.0])
    mm = Line2MotionMap(src, dst, [[0.2, -0.5]])
    a = 0.05
    r1 = np.eye(3)
    r2 = np.array([[np.cos(a), 0.0, -np.sin(a)], [0.0, 1.0, 0.0], [np.sin(a), 0.0, np.cos(a)]])  # rows
    x_src = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 4.0]])
    x = mm.positions(x_src, np.stack([r1, r2]))
    arm1, arm2 = np.array([0.2, -0.5, 1.0]), np.array([0.2, -0.5, -3.0])
    expect = 0.75 * (x_src[0] + arm1 @ r1) + 0.25 * (x_src[1] + arm2 @ r2)
    np.testing.assert_allclose(x[0], expect, rtol=0, atol=1e-15)
    assert abs(x[0, 0] - (0.25 * 0.1 + 0.2)) > 1e-3  # the rotated arm shifts the node off the chord


def test_load_map_with_offsets_conserves_force_and_moment() -> None:
    """Line loads on an offset (curved) line: the structural point loads have the same resultant and the same
    moment about the origin, with the offsets' arms (exact integral of the piecewise-linear loads)."""
    spec = offset_spec(False)
    span = np.asarray(spec.aero_blade.BlSpn)
    off = aero_centre_offsets(spec)
    r_nodes = (np.arange(17) + 0.5) * 61.5 / 17
    dr = np.full(17, 61.5 / 17)
    lmap = LineToPointMap(span, r_nodes, dr, off)
    ref_lengths = np.linalg.norm(np.diff(np.column_stack([off, span]), axis=0), axis=1)
    assert np.max(ref_lengths - np.diff(span)) > 1e-3  # the offset line is longer than its span
    rng = np.random.default_rng(9)
    p_aero = np.column_stack([off, span]) + rng.normal(0.0, 0.02, (span.size, 3))
    p_struct = np.column_stack([np.zeros((17, 2)), r_nodes]) + rng.normal(0.0, 0.02, (17, 3))
    f, m = rng.normal(0.0, 1e3, (span.size, 3)), rng.normal(0.0, 1e2, (span.size, 3))
    fs, ms = lmap(p_aero, f, m, p_struct)
    f_pt, m_pt = lump_line_loads(p_aero, f, m, lengths=ref_lengths)
    np.testing.assert_allclose((fs * dr[:, None]).sum(0), f_pt.sum(0), rtol=1e-12, atol=1e-8)
    np.testing.assert_allclose(((np.cross(p_struct, fs) + ms) * dr[:, None]).sum(0),
                               (np.cross(p_aero, f_pt) + m_pt).sum(0), rtol=1e-12, atol=1e-6)
    # a pure out-of-plane line load (a hat on node 6) on the swept line twists the structure about the pitch
    # axis by -int BlSwpAC(s) f_x(s) ds (BlSwpAC linear along each element)
    f1 = np.zeros_like(f)
    f1[6, 0] = 1.0
    _, m1 = lmap(np.column_stack([off, span]), f1, np.zeros_like(f1), np.column_stack([np.zeros((17, 2)), r_nodes]))
    swp, ln = off[:, 1], ref_lengths
    exact = -(ln[5] * (swp[5] / 6 + swp[6] / 3) + ln[6] * (swp[6] / 3 + swp[7] / 6))
    assert swp[6] < -0.5 and (m1 * dr[:, None]).sum(0)[2] == pytest.approx(exact, rel=1e-12)


def test_prandtl_distances_follow_the_offset_line() -> None:
    """zLocal is the arc length along AeroDyn's node line from the apex (AeroDyn.f90 Init_BEMTmodule)."""
    span = np.array([0.0, 10.0, 20.0, 30.0])
    off = np.array([[0.0, 0.0], [0.0, -0.6], [-0.8, -0.6], [-0.8, -0.6]])
    st = Stations.from_blade(span, [1.0] * 4, [0.0] * 4, [0] * 4, 1.5, 3, off)
    z = 1.5 + np.array([0.0, np.hypot(10.0, 0.6), np.hypot(10.0, 0.6) + np.hypot(10.0, 0.8),
                        np.hypot(10.0, 0.6) + np.hypot(10.0, 0.8) + 10.0])
    np.testing.assert_allclose(st.tip_const[0], 3 * (z[-1] - z) / (2 * z), rtol=1e-14, atol=0)
    np.testing.assert_allclose(st.hub_const[0], 3 * (z - 1.5) / (2 * 1.5), rtol=1e-14, atol=0)
    plain = Stations.from_blade(span, [1.0] * 4, [0.0] * 4, [0] * 4, 1.5, 3)
    assert np.array_equal(plain.tip_const, Stations.from_blade(span, [1.0] * 4, [0.0] * 4, [0] * 4, 1.5, 3,
                                                                np.zeros((4, 2))).tip_const)


def _passive(axis: int, a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i] = m[j, j] = c
    m[i, j], m[j, i] = s, -s
    return m


def test_element_frames_with_curvature_follow_aerodyns_euler_angles() -> None:
    """Calculate_MeshOrientation_NoSweepPitchTwist with the node orientation Rz(-twist) Ry(BlCrvAng) of Init_u
    applied to the pitched, deflected frame: the full matrix product, then EulerExtract, equals the
    first-column algebra of the shared rotor."""
    rng = np.random.default_rng(2)
    root = _rotation(rng)[None]
    nodes = 5
    defl = np.stack([_passive(0, rng.normal(0, 0.02)) @ _passive(1, rng.normal(0, 0.05))
                     @ _passive(2, rng.normal(0, 0.01)) for _ in range(nodes)])
    frames = (defl @ root[0])[None]
    twist, pitch, curve = rng.normal(0, 0.2, nodes), np.array([0.3]), rng.normal(0, 0.15, nodes)
    xe, ze, theta = _element_frames(frames, root, twist, pitch, curve)
    for j in range(nodes):
        o = _passive(2, -twist[j]) @ _passive(1, curve[j]) @ _passive(2, -pitch[0]) @ frames[0, j]
        mm = o @ root[0].T
        ty = np.arctan2(mm[2, 0], np.hypot(mm[0, 0], mm[1, 0]))
        assert theta[0, j] == pytest.approx(-np.arctan2(-mm[1, 0], mm[0, 0]), abs=1e-13)
        np.testing.assert_allclose(xe[0, j], (_passive(1, ty) @ root[0])[0], atol=1e-14)
        np.testing.assert_allclose(ze[0, j], (_passive(1, ty) @ root[0])[2], atol=1e-14)
    xe0, _, theta0 = _element_frames(frames, root, twist, pitch, None)
    _, _, theta_zero = _element_frames(frames, root, twist, pitch, np.zeros(nodes))
    np.testing.assert_allclose(theta_zero, theta0, atol=1e-14)
    assert np.max(np.abs(theta - theta0)) > 1e-3


def test_kane_native_places_the_nodes_where_rigid_geometry_does() -> None:
    """At zero deflection the mapped AeroDyn nodes of kane_native are the rigid rotor's, offsets turned with
    the pitch (2.6 deg) and the azimuth."""
    spec = offset_spec(False)
    case = get_case("rigid_rated_aero").with_sim(tmax=0.01)
    case = dataclasses.replace(case, initial=dataclasses.replace(case.initial, BlPitch=2.6, Azimuth=33.0))
    setup = build(spec, case)
    loads = AeroElasticLoads(setup.model, spec, case)
    q, u = setup.x0[:16], setup.x0[16:]
    st = loads.rotor_state(q, u, FastKane(setup.model).kinematics(q, u))
    rot, nac = spec.rotor, spec.nacelle
    geo = rigid_rotor_geometry(rot.TipRad, rot.HubRad, rot.PreCone[0], nac.ShftTilt, nac.OverHang, spec.hub_height,
                               33.0, case.initial.RotSpeed, 2.6, spec.aero_blade.BlSpn,
                               offsets=aero_centre_offsets(spec))
    np.testing.assert_allclose(st.positions, geo.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(st.velocities, geo.velocities, rtol=0, atol=1e-9)
    plain = rigid_rotor_geometry(rot.TipRad, rot.HubRad, rot.PreCone[0], nac.ShftTilt, nac.OverHang, spec.hub_height,
                                 33.0, case.initial.RotSpeed, 2.6, spec.aero_blade.BlSpn)
    assert np.max(np.linalg.norm(geo.positions - plain.positions, axis=-1)) > 0.5


def test_offsets_change_the_rotor_loads() -> None:
    """The same rigid rotor with and without the offsets: the sweep moves the nodes by up to 0.58 m and Cp by
    more than 1e-3 (so the OpenFAST comparison below, at 1e-6, sees them)."""
    rot = default_spec().rotor
    nac = default_spec().nacelle

    def cp(spec: TurbineSpec) -> float:
        st = rigid_rotor_geometry(rot.TipRad, rot.HubRad, rot.PreCone[0], nac.ShftTilt, nac.OverHang,
                                  spec.hub_height, 0.0, 12.1, 0.0, spec.aero_blade.BlSpn,
                                  offsets=aero_centre_offsets(spec))
        return rotor_aero_from_spec(spec).evaluate(st, SteadyWindField(11.4), t=0.0).rotor["RtAeroCp"]

    assert abs(cp(offset_spec(False)) / cp(default_spec()) - 1.0) > 1e-3


# ---------------------------------------------------------------------------------------------- live OpenFAST
def _openfast() -> Path:
    for candidate in (os.environ.get("KANEWT_OPENFAST"), shutil.which("openfast"), str(PROJECT_BUILD)):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return Path(candidate)
    pytest.skip("no OpenFAST executable: set KANEWT_OPENFAST or put openfast on PATH")


RIGID_3S = get_case("rigid_rated_aero").with_sim(tmax=3.0)


@functools.cache
def _plain_run() -> Result:
    """kane_native on rigid_rated_aero (3 s) with the embedded blade (no offsets)."""
    return get_backend("kane_native").simulate(default_spec(), RIGID_3S, SimOptions())


@functools.cache
def _runs(curvature: bool) -> tuple[Result, Result, Result]:
    """OpenFAST and kane_native on rigid_rated_aero (3 s) with the offset blade, and kane_native without."""
    exe = _openfast()
    spec = offset_spec(curvature)
    ref = get_backend("openfast").simulate(spec, RIGID_3S, SimOptions(extra={"exe": str(exe)}))
    ours = get_backend("kane_native").simulate(spec, RIGID_3S, SimOptions())
    return ref, ours, _plain_run()


@pytest.mark.parametrize("curvature", [False, True], ids=["offsets", "offsets+BlCrvAng"])
def test_rigid_rotor_with_offsets_matches_openfast(curvature: bool) -> None:
    """rigid_rated_aero with the offset blade: rotor coefficients, node aerodynamics and blade-root loads as
    close to OpenFAST as for the blade without offsets (7-digit output precision): means over the last
    second within 2e-6 relative, node quantities per sample within 1e-5."""
    ref, ours, plain = _runs(curvature)
    sel = ref.time > 2.0 + 1e-9
    n = ours.n_samples
    assert n == ref.n_samples
    for ch in ("RtAeroCp", "RtAeroCt", "RtAeroFxh", "RtAeroMxh", "RtTSR", "RootMxc1", "RootMyc1", "RotThrust",
               "RotTorq"):
        mean_ref = ref[ch][sel].mean()
        assert ours[ch][sel].mean() == pytest.approx(mean_ref, rel=2e-6), ch
        # the offsets change each of these by far more than the agreement
        assert abs(plain[ch][sel].mean() - mean_ref) > 100 * 2e-6 * abs(mean_ref) or ch == "RtTSR", ch
    # the blade-root pitching moment carries the moment of the swept aerodynamic centres
    mz = ref["RootMzc1"][sel].mean()
    assert ours["RootMzc1"][sel].mean() == pytest.approx(mz, abs=1e-5 * abs(ref["RootMyc1"][sel].mean()))
    assert abs(plain["RootMzc1"][sel].mean() - mz) > 50.0  # kN m: the sweep's arm times the normal force
    for m in range(1, 10):
        for q in ("Alpha", "Phi", "AxInd", "TnInd", "Fx", "Fy"):
            name = f"B1N{m}{q}"
            err = np.max(np.abs(ours[name][sel] - ref[name][sel]))
            assert err < 1e-5 * max(1.0, abs(ref[name][sel].mean())), (name, err)
