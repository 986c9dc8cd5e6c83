"""Uniform wind files (InflowWind WindType = 2): synthetic files with closed-form answers, and every error path."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from harness.errors import KanewtError
from harness.physics.inflow import UniformWindField, WindFileError, read_uniform_wind, wind_field_from_case

H, L = 90.0, 125.88
ROW0 = "0.0 10.0 0.0 0.0 0.0 0.0 0.0 0.0"


def _field(tmp_path: Path, body: str, name: str = "w.wnd", **kw) -> UniformWindField:
    path = tmp_path / name
    path.write_text(body)
    return wind_field_from_case("uniform", file=name, base_dir=tmp_path, ref_height=H, ref_length=L, **kw)


def _one_record(tmp_path: Path, speed=10.0, direction=0.0, vert=0.0, hshear=0.0, plexp=0.0, vlin=0.0, gust=0.0,
                upflow: float | None = None) -> UniformWindField:
    cols = [0.0, speed, direction, vert, hshear, plexp, vlin, gust] + ([] if upflow is None else [upflow])
    return _field(tmp_path, " ".join(f"{c:g}" for c in cols) + "\n")


def test_power_law_shear(tmp_path: Path) -> None:
    wind = _one_record(tmp_path, plexp=0.2)
    v = wind.velocity(3.0, [[0, 0, H], [0, 0, 45.0], [7, -20, 150.0], [0, 0, 0.0]])
    assert v[:, 0] == pytest.approx([10.0, 10 * 0.5**0.2, 10 * (150 / H) ** 0.2, 0.0], rel=1e-15)
    assert np.all(v[:, 1:] == 0.0)


def test_horizontal_linear_shear_uses_reflength(tmp_path: Path) -> None:
    """V = V_H (1 + s_H y / L) at zero direction: +10 % at y = L/2 for s_H = 0.2."""
    wind = _one_record(tmp_path, hshear=0.2)
    v = wind.velocity(0.0, [[0, L / 2, H], [0, -L / 2, H], [30.0, 0.0, H]])
    assert v[:, 0] == pytest.approx([11.0, 9.0, 10.0], rel=1e-14)


def test_direction_rotates_wind_and_horizontal_shear(tmp_path: Path) -> None:
    """Direction 90 deg: wind along -y; the horizontal shear then varies along x (x sin theta term)."""
    wind = _one_record(tmp_path, direction=90.0, hshear=0.2)
    v = wind.velocity(0.0, [[0, 0, H], [L / 2, 0, H], [0, L / 2, H]])
    assert v[:, 1] == pytest.approx([-10.0, -11.0, -10.0], rel=1e-14)
    assert np.abs(v[:, 0]).max() < 1e-14
    diag = _one_record(tmp_path, speed=8.0, direction=-30.0).hub_velocity(0.0)
    assert diag == pytest.approx([8 * math.cos(math.radians(30)), 8 * math.sin(math.radians(30)), 0.0], rel=1e-14)


def test_linear_vertical_shear(tmp_path: Path) -> None:
    wind = _one_record(tmp_path, vlin=0.3)
    v = wind.velocity(0.0, [[0, 0, H + L / 3], [0, 0, H - L / 3]])
    assert v[:, 0] == pytest.approx([11.0, 9.0], rel=1e-14)


def test_gust_added_after_shear(tmp_path: Path) -> None:
    """The gust speed is added to the sheared speed, not sheared itself."""
    wind = _one_record(tmp_path, plexp=0.2, gust=3.0)
    v = wind.velocity(0.0, [[0, 0, H], [0, 0, 45.0]])
    assert v[:, 0] == pytest.approx([13.0, 10 * 0.5**0.2 + 3.0], rel=1e-15)


def test_vertical_speed_and_upflow(tmp_path: Path) -> None:
    assert _one_record(tmp_path, vert=1.5).hub_velocity(0.0) == pytest.approx([10.0, 0.0, 1.5], rel=1e-15)
    up = _one_record(tmp_path, upflow=6.0).hub_velocity(0.0)
    g = math.radians(6.0)
    assert up == pytest.approx([10 * math.cos(g), 0.0, 10 * math.sin(g)], rel=1e-14)
    both = _one_record(tmp_path, vert=1.0, upflow=6.0).hub_velocity(0.0)  # V_V is rotated by the upflow too
    assert both == pytest.approx([10 * math.cos(g) - math.sin(g), 0.0, 10 * math.sin(g) + math.cos(g)], rel=1e-14)


def test_time_interpolation_and_holds(tmp_path: Path) -> None:
    """Linear between records, first record before the start, last record held after the end."""
    wind = _field(tmp_path, "! time speed ...\n 2.0 10 0 0 0 0 0 0\n 4.0 14 0 0 0 0 0 1\n 8.0 6 0 0 0 0 0 0\n")
    hub = [0.0, 0.0, H]
    expect = {0.0: 10.0, 1.999: 10.0, 2.0: 10.0, 3.0: 12.5, 4.0: 15.0, 6.0: 10.5, 8.0: 6.0, 9.0: 6.0, 1e5: 6.0}
    for t, speed in expect.items():
        assert wind.velocity(t, hub)[0] == pytest.approx(speed, rel=1e-14), t
    assert wind.velocity(5.0, [[0, 0, 30.0]])[0, 0] == pytest.approx(12.0 + 0.75, rel=1e-14)  # speed 12, gust 0.75


def test_direction_interpolates_through_north(tmp_path: Path) -> None:
    """350 deg -> 10 deg is unwrapped to 350 -> 370: halfway the wind is at 0 deg, not 180 deg."""
    wind = _field(tmp_path, "0 10 350 0 0 0 0 0\n10 10 10 0 0 0 0 0\n")
    assert wind.velocity(5.0, [0, 0, H]) == pytest.approx([10.0, 0.0, 0.0], abs=1e-13)
    assert math.degrees(wind.table.direction[1]) == pytest.approx(370.0)


def test_comments_blank_lines_and_columns(tmp_path: Path) -> None:
    body = ("! header\n# more\n% more\n\n"
            " 0.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0  ! trailing comment\n"
            "10.0  12.0  0.0  0.0  0.0  0.0  0.0  0.0  4.0D0 # Fortran D exponent\n")
    table = read_uniform_wind(_field(tmp_path, body).table.source)
    assert table.n_columns == 9 and table.lines == (5, 6)
    assert np.degrees(table.upflow) == pytest.approx([4.0, 4.0])
    assert read_uniform_wind(_field(tmp_path, ROW0 + "\n", name="b.wnd").table.source).n_columns == 8


def test_reference_step_file_semantics(tmp_path: Path) -> None:
    """The rosco_step file's shape: 10 m/s, ramp over 40-40.5 s to 16 m/s."""
    body = " 0.0 10 0 0 0 0 0 0\n40.0 10 0 0 0 0 0 0\n40.5 16 0 0 0 0 0 0\n200 16 0 0 0 0 0 0\n"
    wind = _field(tmp_path, body)
    assert [wind.hub_velocity(t)[0] for t in (39.99, 40.25, 40.5, 100.0)] == pytest.approx([10, 13, 16, 16])


def test_describe(tmp_path: Path) -> None:
    info = _field(tmp_path, ROW0 + "\n5 11 0 0 0 0 0 0\n").describe()
    assert info["type"] == "uniform" and info["WindType"] == 2 and info["records"] == 2
    assert info["ref_length_m"] == L and len(info["sha256"]) == 64 and info["time_range_s"] == [0.0, 5.0]


@pytest.mark.parametrize(("body", "line", "pattern"), [
    (ROW0 + "\n1.0 10.0 0.0\n", 2, r"expected 8 columns .* found 3"),
    ("0 10 0 0 0 0 0\n", 1, r"expected 8 or 9 columns .* found 7"),
    ("0 10 0 0 0 0 0 0 0 0\n", 1, r"expected 8 or 9 columns .* found 10"),
    ("0 10 0 0 0 0 0 0 0\n1 10 0 0 0 0 0 0\n", 2, r"expected 9 columns .* found 8"),
    (ROW0 + "\n1.0 1O.0 0 0 0 0 0 0\n", 2, r"expected a number for HWindSpeed, found '1O.0'"),
    (ROW0 + "\n1.0 nan 0 0 0 0 0 0\n", 2, r"expected a finite number for HWindSpeed"),
    (ROW0 + "\n! c\n0.0 11 0 0 0 0 0 0\n", 3, r"expected time > 0 s .* found 0 s"),
    (ROW0 + "\n5 11 0 0 0 0 0 0\n4 11 0 0 0 0 0 0\n", 3, r"time must increase"),
    ("Time Speed Dir\n" + ROW0 + "\n", 1, r"expected 8 or 9 columns"),
    ("@other.wnd\n", 1, r"include lines"),
    (ROW0 + "\n1 10 1e6 0 0 0 0 0\n", 2, r"within 100 turns"),
])
def test_malformed_files(tmp_path: Path, body: str, line: int, pattern: str) -> None:
    path = tmp_path / "bad.wnd"
    path.write_text(body)
    with pytest.raises(WindFileError, match=pattern) as err:
        read_uniform_wind(path)
    assert str(err.value).startswith(f"{path}:{line}: ")
    assert isinstance(err.value, KanewtError) and err.value.line == line


def test_empty_and_missing_files(tmp_path: Path) -> None:
    empty = tmp_path / "empty.wnd"
    empty.write_text("! only comments\n\n   \n")
    with pytest.raises(WindFileError, match="expected at least one record") as err:
        read_uniform_wind(empty)
    assert str(err.value).startswith(str(empty))
    with pytest.raises(WindFileError, match="cannot read the uniform wind file"):
        wind_field_from_case("uniform", file=tmp_path / "nope.wnd", ref_length=L)
    good = tmp_path / "good.wnd"
    good.write_text(ROW0 + "\n")
    with pytest.raises(KanewtError, match="ref_length must be > 0"):
        UniformWindField.from_file(good, H, 0.0)
