"""TurbSim full-field files (InflowWind WindType = 3): synthetic files with exact answers, and every error path."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest

from harness.errors import KanewtError
from harness.physics.inflow import TurbSimField, WindFileError, WindRangeError, read_turbsim, write_turbsim

NZ, NY, NT = 5, 6, 40
DZ, DY, DT, U, ZHUB, ZBOT = 5.0, 4.0, 0.25, 8.0, 30.0, 20.0
YHW = 0.5 * (NY - 1) * DY                      # 10 m
SLOPES = [4.0, 8.0, 16.0]                      # powers of two: (count - 0) / slope is exact in float32
#: counts = base + per iy, iz, it (a linear field, exactly representable)
LINEAR = np.array([[4000, 10, 7, 3], [-300, 5, -2, 1], [100, -3, 4, -2]], dtype=np.int64)


def _linear_counts(n_steps: int = NT) -> np.ndarray:
    it, iz, iy = np.meshgrid(np.arange(n_steps), np.arange(NZ), np.arange(NY), indexing="ij")
    return np.stack([c[0] + c[1] * iy + c[2] * iz + c[3] * it for c in LINEAR], axis=-1)


def _linear_value(y: np.ndarray, z: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """The linear field at (y, z) and file time tau, in m/s."""
    g = [(y + YHW) / DY, (z - ZBOT) / DZ, tau / DT]
    return np.stack([(c[0] + c[1] * g[0] + c[2] * g[1] + c[3] * g[2]) / s for c, s in zip(LINEAR, SLOPES,
                                                                                        strict=True)], -1)


def _write(path: Path, counts: np.ndarray, periodic: bool = False, tower: np.ndarray | None = None) -> Path:
    vel = counts / np.array(SLOPES)
    twr = None if tower is None else tower / np.array(SLOPES)
    return write_turbsim(path, vel, dz=DZ, dy=DY, dt=DT, mean_speed=U, hub_height=ZHUB, z_bottom=ZBOT,
                         tower=twr, periodic=periodic, scaling=[[s, 0.0] for s in SLOPES])


@pytest.fixture
def linear_file(tmp_path: Path) -> Path:
    return _write(tmp_path / "linear.bts", _linear_counts())


def test_header_and_round_trip(linear_file: Path) -> None:
    grid = read_turbsim(linear_file)
    assert grid.file_id == 7 and not grid.periodic and grid.shape == (NT, NZ, NY, 0)
    assert (grid.dz, grid.dy, grid.dt, grid.mean_speed, grid.hub_height, grid.z_bottom) == (DZ, DY, DT, U, ZHUB, ZBOT)
    assert grid.velocity.dtype == np.float32 and grid.description == "written by kanewt"
    assert np.array_equal(grid.velocity, (_linear_counts() / np.array(SLOPES)).astype(np.float32))


def test_default_scaling_round_trip(tmp_path: Path) -> None:
    """TurbSim's own scaling (full int16 range): values come back within half a count."""
    vel = np.random.default_rng(3).normal(8.0, 1.5, size=(NT, NZ, NY, 3))
    grid = read_turbsim(write_turbsim(tmp_path / "r.bts", vel, dz=DZ, dy=DY, dt=DT, mean_speed=U,
                                      hub_height=ZHUB, z_bottom=ZBOT))
    half_count = 0.5 / grid.slopes.astype(float) * (1 + 1e-5)
    assert np.all(np.abs(grid.velocity - vel) <= half_count + 1e-6)


def test_linear_field_reproduced_exactly(linear_file: Path) -> None:
    """Bilinear in (y, z), linear in time, with tau = t + (Y_hw - x) / U for a non-periodic file."""
    field = TurbSimField.from_file(linear_file)
    rng = np.random.default_rng(11)
    pts = rng.uniform([-6.0, -YHW, ZBOT], [6.0, YHW, ZBOT + (NZ - 1) * DZ], size=(3, 19, 3))
    for t in (0.0, 1.37, 4.0, 6.9):
        tau = t + (YHW - pts[..., 0]) / U
        assert np.all((tau >= 0) & (tau <= (NT - 1) * DT))
        np.testing.assert_allclose(field.velocity(t, pts), _linear_value(pts[..., 1], pts[..., 2], tau),
                                   rtol=0.0, atol=1e-11)


def test_grid_placement_and_edges(linear_file: Path) -> None:
    """Grid centred on y = 0 from z_bottom up; a 1e-3-cell tolerance on each edge, none beyond."""
    field = TurbSimField.from_file(linear_file)
    assert field.y_half_width == YHW and field.grid_base == ZBOT and field.grid_top == ZBOT + (NZ - 1) * DZ
    t = 1.0
    corners = np.array([[YHW, -YHW, ZBOT], [YHW, YHW, field.grid_top]])  # x = Y_hw: tau = t
    np.testing.assert_allclose(field.velocity(t, corners), _linear_value(corners[:, 1], corners[:, 2], t), atol=1e-12)
    eps_y, eps_z = 5e-4 * DY, 5e-4 * DZ  # inside the tolerance: the edge value
    near = np.array([[YHW, YHW + eps_y, ZBOT + 7], [YHW, -YHW - eps_y, ZBOT - eps_z],
                     [YHW, 0.0, field.grid_top + eps_z]])
    snapped = np.array([[YHW, ZBOT + 7], [-YHW, ZBOT], [0.0, field.grid_top]])
    np.testing.assert_allclose(field.velocity(t, near), _linear_value(snapped[:, 0], snapped[:, 1], t), atol=1e-12)
    for bad, word in (([YHW, YHW + 3e-3 * DY, 30.0], "beside the grid"),
                      ([YHW, 0.0, field.grid_top + 3e-3 * DZ], "above the grid top"),
                      ([YHW, 0.0, ZBOT - 3e-3 * DZ], "below the grid bottom .* no tower points")):
        with pytest.raises(WindRangeError, match=word) as err:
            field.velocity(t, bad)
        assert str(linear_file) in str(err.value) and isinstance(err.value, KanewtError)
    assert np.array_equal(field.velocity(t, [[0, 0, 0.0], [0, 0, -4.0]]), np.zeros((2, 3)))  # ground: zero


def test_frozen_turbulence_shift(tmp_path: Path) -> None:
    """A random field: the velocity at (x + U s, t + s) equals that at (x, t); at x = Y_hw, t = 0 it is plane 0."""
    counts = np.random.default_rng(5).integers(-20000, 20000, size=(NT, NZ, NY, 3))
    field = TurbSimField.from_file(_write(tmp_path / "rand.bts", counts))
    pts = np.random.default_rng(6).uniform([-5.0, -YHW, ZBOT], [5.0, YHW, ZBOT + 20.0], size=(57, 3))
    for s in (0.125, 0.4, 2.0):
        moved = pts + [U * s, 0.0, 0.0]
        np.testing.assert_allclose(field.velocity(1.0 + s, moved), field.velocity(1.0, pts), rtol=1e-12, atol=1e-9)
    ys, zs = np.meshgrid(-YHW + DY * np.arange(NY), ZBOT + DZ * np.arange(NZ))
    nodes = np.stack([np.full(ys.shape, YHW), ys, zs], axis=-1)
    assert np.array_equal(field.velocity(0.0, nodes), field.grid.velocity[0].astype(np.float64))
    assert np.array_equal(field.velocity(2 * DT, nodes - [U * DT, 0, 0]), field.grid.velocity[3].astype(np.float64))


def test_time_outside_non_periodic_file(linear_file: Path) -> None:
    """Before plane 0 and more than one step after the last plane: fatal; the step after the last plane
    holds the last plane up to frac 0.5005, then reuses the last interval's weights (InflowWind's GetBoundsT)."""
    field = TurbSimField.from_file(linear_file)
    last = (NT - 1) * DT
    at = np.array([YHW, 1.0, 27.0])  # x = Y_hw: tau = t
    plane = [_linear_value(np.array(1.0), np.array(27.0), np.array(k * DT)) for k in (NT - 2, NT - 1)]
    assert field.velocity(last + 0.3 * DT, at) == pytest.approx(plane[1], abs=1e-11)
    assert field.velocity(last + 0.7 * DT, at) == pytest.approx(0.3 * plane[0] + 0.7 * plane[1], abs=1e-11)
    for t in (last + 1.2 * DT, -0.01):
        with pytest.raises(WindRangeError, match=r"outside the file in time") as err:
            field.velocity(t, at)
        assert str(linear_file) in str(err.value)
    with pytest.raises(WindRangeError, match="outside the file in time"):  # downwind of x0 = Y_hw at t = 0: tau < 0
        field.velocity(0.0, [YHW + 1.0, 0.0, 30.0])


def test_periodic_file(tmp_path: Path) -> None:
    """ID 8: x0 = 0, tau taken modulo n dt, and the last plane wraps to the first."""
    field = TurbSimField.from_file(_write(tmp_path / "per.bts", _linear_counts(), periodic=True))
    assert field.periodic and field.init_x == 0.0 and field.total_time == NT * DT
    p = np.array([[0.0, 1.0, 27.0], [-6.0, -3.0, 33.0]])
    period = NT * DT
    for t in (0.3, 3.3, 9.9):
        np.testing.assert_allclose(field.velocity(t + period, p), field.velocity(t, p), atol=1e-11)
        np.testing.assert_allclose(field.velocity(t + 7 * period, p), field.velocity(t, p), atol=1e-10)
    first = _linear_value(np.array(1.0), np.array(27.0), np.array(0.0))
    last = _linear_value(np.array(1.0), np.array(27.0), np.array((NT - 1) * DT))
    assert field.velocity(period - 0.5 * DT, p[0]) == pytest.approx(0.5 * (first + last), abs=1e-11)
    assert field.velocity(0.0, [0.5 * DT * U, 1.0, 27.0]) == pytest.approx(  # x > 0 at t = 0: tau < 0 wraps
        field.velocity(period - 0.5 * DT, p[0]), abs=1e-11)


def test_tower_points(tmp_path: Path) -> None:
    """Below the grid: linear in z along the tower line (y ignored), linear to zero at the ground."""
    n_twr = 3
    tower = np.zeros((NT, n_twr, 3), dtype=np.int64)
    tower[..., 0] = 4000 + 100 * np.arange(n_twr)[None, :]     # u counts 4000, 4100, 4200 at z = 20, 15, 10 m
    tower[..., 1] = 80
    tower[..., 2] = -32 + np.arange(NT)[:, None]
    field = TurbSimField.from_file(_write(tmp_path / "twr.bts", _linear_counts(), tower=tower))
    t = 1.0
    u = field.velocity(t, [[YHW, 0.0, 17.5], [YHW, 25.0, 12.5], [YHW, -9.0, 5.0], [YHW, 0.0, 10.0]])[:, 0]
    assert u == pytest.approx(np.array([4050.0, 4150.0, 0.5 * 4200.0, 4200.0]) / 4.0, abs=1e-11)
    w = field.velocity(t + 0.5 * DT, [YHW, 3.0, 15.0])[2]
    assert w == pytest.approx((-32 + 4.5) / 16.0, abs=1e-12)   # linear in time between tower planes


def test_propagation_direction_rotates_box(linear_file: Path) -> None:
    """PropagationDir delta: the box turns about (0, 0, z_hub); frozen turbulence travels along (cos, -sin, 0)."""
    delta = 25.0
    field = TurbSimField.from_file(linear_file, propagation_dir_deg=delta)
    plain = TurbSimField.from_file(linear_file)
    d = math.radians(delta)
    rot = np.array([[math.cos(d), math.sin(d), 0.0], [-math.sin(d), math.cos(d), 0.0], [0.0, 0.0, 1.0]])  # M^T
    p_file = np.array([[1.0, 2.0, 28.0], [-3.0, -5.0, 33.0]])       # points in the wind-file frame
    ref = np.array([0.0, 0.0, ZHUB])
    p_inertial = (p_file - ref) @ rot.T + ref
    np.testing.assert_allclose(field.velocity(1.0, p_inertial), plain.velocity(1.0, p_file) @ rot.T, atol=1e-11)
    s = 0.5
    moved = p_inertial + U * s * np.array([math.cos(d), -math.sin(d), 0.0])
    np.testing.assert_allclose(field.velocity(1.0 + s, moved), field.velocity(1.0, p_inertial), atol=1e-11)


def test_check_covers(linear_file: Path) -> None:
    field = TurbSimField.from_file(linear_file)
    field.check_covers(9.9, 30.0)
    field.check_covers(10.0, 30.0, tmax=7.0)
    for args, kw, word in (((11.0, 30.0), {}, "laterally"), ((8.0, 27.0), {}, "below the grid bottom"),
                           ((8.0, 33.0), {}, "above the grid top"), ((8.0, 30.0), {"hub_y": 3.0}, "laterally"),
                           ((8.0, 30.0), {"tmax": 8.0}, "end before")):
        with pytest.raises(WindFileError, match=word) as err:
            field.check_covers(*args, **kw)
        assert str(err.value).startswith(f"{linear_file}: the TurbSim grid does not cover the rotor")


def test_non_finite_position(linear_file: Path) -> None:
    with pytest.raises(WindRangeError, match="expected a finite position"):
        TurbSimField.from_file(linear_file).velocity(0.0, [[10.0, 0.0, 30.0], [np.nan, 0.0, 30.0]])


def _corrupt(src: Path, dst: Path, offset: int | None = None, data: bytes = b"", cut: int = 0,
             add: bytes = b"") -> Path:
    raw = bytearray(src.read_bytes())
    if offset is not None:
        raw[offset:offset + len(data)] = data
    raw = raw[: len(raw) - cut] + add
    dst.write_bytes(bytes(raw))
    return dst


@pytest.mark.parametrize(("edit", "pattern"), [
    ({"cut": 2}, r"truncated: expected \d+ bytes .* found \d+"),
    ({"cut": 2 * 3 * NY * NZ * NT}, r"truncated"),
    ({"add": b"\0\0"}, r"too long: expected"),
    ({"offset": 0, "data": struct.pack("<h", 9)}, r"expected the TurbSim ID 7 .* or 8 .* found 9"),
    ({"offset": 0, "data": struct.pack(">h", 7)}, r"found 1792: not a TurbSim"),
    ({"offset": 2, "data": struct.pack("<i", 1)}, r"expected nz >= 2 in the header, found 1"),
    ({"offset": 26, "data": struct.pack("<f", 0.0)}, r"expected dt > 0"),
    ({"offset": 30, "data": struct.pack("<f", -8.0)}, r"expected mean wind speed > 0"),
    ({"offset": 42, "data": struct.pack("<f", 0.0)}, r"non-zero scaling slopes"),
    ({"offset": 66, "data": struct.pack("<i", 10**8)}, r"expected a description length"),
])
def test_malformed_files(linear_file: Path, tmp_path: Path, edit: dict, pattern: str) -> None:
    bad = _corrupt(linear_file, tmp_path / "bad.bts", **edit)
    with pytest.raises(WindFileError, match=pattern) as err:
        read_turbsim(bad)
    assert str(err.value).startswith(f"{bad}: ") and isinstance(err.value, KanewtError)


def test_short_and_missing_files(tmp_path: Path) -> None:
    short = tmp_path / "short.bts"
    short.write_bytes(b"\x07\x00\x05")
    with pytest.raises(WindFileError, match="truncated: expected a 70-byte TurbSim header, found 3 bytes"):
        read_turbsim(short)
    with pytest.raises(WindFileError, match="cannot read the TurbSim file"):
        read_turbsim(tmp_path / "missing.bts")


def test_describe(linear_file: Path) -> None:
    info = TurbSimField.from_file(linear_file).describe()
    assert info["type"] == "turbsim" and info["WindType"] == 3 and info["periodic"] is False
    assert info["grid"]["n_steps"] == NT and info["grid"]["z_top_m"] == ZBOT + (NZ - 1) * DZ
    assert len(info["sha256"]) == 64 and info["bytes"] == linear_file.stat().st_size


def test_reference_file_layout_matches_openfast_io(shared_dir: Path) -> None:
    """Cross-check of the data layout (component, y, z order) against openfast_io's independent reader:
    equal to single-precision rounding (openfast_io un-scales in double precision)."""
    turbsim_file = pytest.importorskip("openfast_io.turbsim_file", reason="openfast_io not installed")
    path = shared_dir / "reference" / "openfast" / "turb_8ms_vs" / "ntm_8ms_s11.bts"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    mine = read_turbsim(path)
    theirs = turbsim_file.TurbSimFile(str(path))["u"]          # (3, nt, ny, nz)
    as_mine = np.transpose(theirs, (1, 3, 2, 0))                  # (nt, nz, ny, 3)
    assert as_mine.shape == mine.velocity.shape == (2600, 21, 21, 3)
    np.testing.assert_allclose(mine.velocity, as_mine, rtol=2.5e-7, atol=0.0)
