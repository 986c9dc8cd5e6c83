"""The shared aerodynamics in a time-varying field: every AeroDyn node sees the wind at its own position and at the
time of the structural state; RtVAvgxh is AeroDyn's rotor average; the case's field is built with its reference
height and a TurbSim grid must cover the rotor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness.physics.aero.from_spec import rotor_aero_from_spec, wind_from_case
from harness.physics.aero.rotor_state import rigid_rotor_geometry
from harness.physics.inflow import (
    SteadyWindField,
    TurbSimField,
    UniformWindField,
    WindFileError,
    inflow_channels,
    rotor_average_wind_x,
    write_turbsim,
)
from harness.spec import default_spec
from harness.spec.cases import case_from_dict

SPEC = default_spec()
SPAN = np.asarray(SPEC.aero_blade.BlSpn, dtype=float)
DT, U_MEAN = 0.25, 10.0


def _state(azimuth_deg: float = 30.0):
    return rigid_rotor_geometry(63.0, 1.5, -2.5, -5.0, -5.0191, SPEC.hub_height, azimuth_deg, 12.1, 0.0, SPAN)


def _linear_box(path: Path) -> TurbSimField:
    """A TurbSim box whose u is linear in y, z and the file time (bilinear-in-space, linear-in-time
    interpolation reproduces it up to the file's int16 quantization): u = 10 + 0.02 y + 0.03 (z - 90) + 0.4 tau."""
    ny = nz = 15
    dy = dz = 10.0
    y = -0.5 * (ny - 1) * dy + dy * np.arange(ny)
    z = 20.0 + dz * np.arange(nz)
    tau = DT * np.arange(200)
    grid = np.zeros((tau.size, nz, ny, 3), np.float32)
    grid[..., 0] = 10.0 + 0.02 * y[None, None, :] + 0.03 * (z[None, :, None] - 90.0) + 0.4 * tau[:, None, None]
    grid[..., 2] = 0.5
    write_turbsim(path, grid, dz=dz, dy=dy, dt=DT, mean_speed=U_MEAN, hub_height=90.0, z_bottom=20.0)
    return TurbSimField.from_file(path)


def test_each_node_sees_the_wind_at_its_own_position_and_time(tmp_path: Path) -> None:
    field = _linear_box(tmp_path / "linear.bts")
    rotor = rotor_aero_from_spec(SPEC)
    state = _state()
    t = 3.1
    res = rotor.evaluate(state, field, t=t)
    assert np.array_equal(res.inflow, field.velocity(t, state.positions))
    x, y, z = np.moveaxis(state.positions, -1, 0)
    tau = t + (field.init_x - x) / U_MEAN                       # frozen turbulence, InflowWind's GetBoundsT
    expected = 10.0 + 0.02 * y + 0.03 * (z - 90.0) + 0.4 * tau
    quantum = 1.0 / float(field.grid.slopes[0])                # one int16 count of u in the file (m/s)
    np.testing.assert_allclose(res.inflow[..., 0], expected, rtol=0.0, atol=0.5 * quantum + 1e-5)
    assert np.ptp(res.inflow[..., 0]) > 2.0                      # blades at different heights see different wind
    later = rotor.evaluate(state, field, t=t + 1.0, warm=res.warm)
    np.testing.assert_allclose(later.inflow[..., 0] - res.inflow[..., 0], 0.4, atol=quantum + 2e-5)
    assert later.rotor["RtAeroFxh"] > res.rotor["RtAeroFxh"]
    assert res.rotor["RtVAvgxh"] == pytest.approx(
        rotor_average_wind_x(res.inflow, state.velocities, state.shaft_axis), rel=1e-14)


def test_uniform_step_enters_at_the_time_of_the_state(tmp_path: Path) -> None:
    wnd = tmp_path / "step.wnd"
    wnd.write_text("! time speed dir vert hshear plexp linvshear gust\n0 10 0 0 0 0 0 0\n40 10 0 0 0 0 0 0\n"
                   "40.5 16 0 0 0 0 0 0\n100 16 0 0 0 0 0 0\n")
    field = UniformWindField.from_file(wnd, 90.0, 125.88)
    rotor = rotor_aero_from_spec(SPEC)
    before, mid, after = (rotor.evaluate(_state(), field, t=t) for t in (39.0, 40.25, 41.0))
    assert np.all(before.inflow[..., 0] == 10.0) and np.all(after.inflow[..., 0] == 16.0)
    assert np.allclose(mid.inflow[..., 0], 13.0, rtol=1e-15)
    assert before.rotor["RtAeroFxh"] < mid.rotor["RtAeroFxh"] < after.rotor["RtAeroFxh"]
    assert inflow_channels(field, 40.25) == {"Wind1VelX": pytest.approx(13.0, rel=1e-15), "Wind1VelY": 0.0,
                                             "Wind1VelZ": 0.0}


def test_case_wind_field_and_turbsim_coverage(tmp_path: Path) -> None:
    steady = wind_from_case(case_from_dict({"name": "s", "wind": {"speed": 9.0, "shear_exp": 0.2}}), SPEC)
    assert isinstance(steady, SteadyWindField) and steady.ref_height == SPEC.hub_height   # RefHt: the hub height
    tall = wind_from_case(case_from_dict({"name": "s", "wind": {"speed": 9.0, "ref_height": 80.0}}), SPEC)
    assert tall.ref_height == 80.0
    _linear_box(tmp_path / "box.bts")              # 140 m wide, 20..160 m high: covers a 63 m rotor at 90 m
    case = case_from_dict({"name": "t", "wind": {"type": "turbsim", "file": "box.bts"}, "sim": {"tmax": 30.0}},
                          base_dir=tmp_path)
    assert isinstance(wind_from_case(case, SPEC), TurbSimField)
    with pytest.raises(WindFileError, match=r"box.bts: the TurbSim grid does not cover the rotor: the file's "
                                            r"49.75 s end before"):
        wind_from_case(case.with_sim(tmax=60.0), SPEC)
    small = np.zeros((20, 4, 4, 3), np.float32)
    write_turbsim(tmp_path / "small.bts", small, dz=20.0, dy=20.0, dt=DT, mean_speed=U_MEAN, hub_height=90.0,
                  z_bottom=60.0)
    case = case_from_dict({"name": "t", "wind": {"type": "turbsim", "file": "small.bts"}, "sim": {"tmax": 1.0}},
                          base_dir=tmp_path)
    with pytest.raises(WindFileError, match=r"small.bts: .*laterally the rotor spans y = -63..63 m, the grid \+-30 m"):
        wind_from_case(case, SPEC)
