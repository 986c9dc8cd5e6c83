"""AeroDyn's RtVAvgxh (``AeroDyn.f90, DiskAvgValues``): formula checks and the turb_8ms_vs reference run."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from harness.physics.aero.rotor import rigid_rotor_geometry
from harness.physics.inflow import (
    SteadyWindField,
    TurbSimField,
    WindInputError,
    rotor_average_wind,
    rotor_average_wind_x,
)
from harness.results import read_out

#: NREL 5MW AeroDyn blade nodes (BlSpn of AD_blade.dat, m), hub radius 1.5 m, precone -2.5 deg, tilt -5 deg.
SPAN = [0.0, 1.3667, 4.1, 6.8333, 10.25, 14.35, 18.45, 22.55, 26.65, 30.75, 34.85, 38.95, 43.05, 47.15, 51.25,
        54.6667, 57.4, 60.1333, 61.4999]
OVERHANG = -5.0191
APEX_HEIGHT = 87.6 + 1.96256 + OVERHANG * math.sin(math.radians(-5.0))  # TowerHt + Twr2Shft + OverHang sin(tilt)


def _rotor(azimuth: float, rpm: float):
    return rigid_rotor_geometry(63.0, 1.5, -2.5, -5.0, OVERHANG, APEX_HEIGHT, azimuth, rpm, 0.0, SPAN)


def test_rotation_does_not_count_and_translation_does() -> None:
    """Uniform wind U along x on a spinning rigid rotor: RtVAvgxh = U cos(tilt), whatever the rotor speed;
    a rigid fore-aft translation v of all nodes subtracts v cos(tilt)."""
    st = _rotor(17.0, 12.1)
    wind = np.broadcast_to([10.0, 0.0, 0.0], st.positions.shape)
    cos_tilt = math.cos(math.radians(5.0))
    assert rotor_average_wind_x(wind, st.velocities, st.shaft_axis) == pytest.approx(10.0 * cos_tilt, rel=1e-13)
    moving = st.velocities + [0.4, 0.0, 0.0]
    assert rotor_average_wind_x(wind, moving, st.shaft_axis) == pytest.approx(9.6 * cos_tilt, rel=1e-13)


def test_equal_weights_over_all_nodes() -> None:
    """The average is the plain mean over the B x N nodes (no span or area weighting)."""
    wind = np.zeros((3, 19, 3))
    wind[1, 18] = [57.0, 0.0, 0.0]      # one tip node carries all the wind
    still = np.zeros_like(wind)
    assert rotor_average_wind(wind, still) == pytest.approx([1.0, 0.0, 0.0])
    assert rotor_average_wind_x(wind, still, [0.0, 1.0, 0.0]) == 0.0


def test_sheared_wind_average_below_hub_speed() -> None:
    """Power-law shear: the node average of a 0.2-exponent profile differs from the hub value."""
    st = _rotor(0.0, 12.1)
    field = SteadyWindField(11.4, shear_exp=0.2)
    avg = rotor_average_wind_x(field.velocity(0.0, st.positions), st.velocities, st.shaft_axis)
    expected = float(np.mean(11.4 * (st.positions[..., 2] / 90.0) ** 0.2)) * math.cos(math.radians(5.0))
    assert avg == pytest.approx(expected, rel=1e-13)
    assert avg < 11.4 * math.cos(math.radians(5.0))


@pytest.mark.parametrize(("wind", "struct", "axis", "word"), [
    (np.zeros((3, 19)), np.zeros((3, 19)), [1, 0, 0], "shape"),
    (np.zeros((3, 19, 3)), np.zeros((3, 18, 3)), [1, 0, 0], "structural velocities"),
    (np.zeros((3, 19, 3)), np.zeros((3, 19, 3)), [2, 0, 0], "unit vector"),
    (np.zeros((3, 19, 3)), np.zeros((3, 19, 3)), [np.nan, 0, 0], "unit vector"),
])
def test_bad_input(wind, struct, axis, word: str) -> None:
    with pytest.raises(WindInputError, match=word):
        rotor_average_wind_x(wind, struct, axis)


@pytest.fixture(scope="module")
def turb_8ms(shared_dir: Path):
    folder = shared_dir / "reference" / "openfast" / "turb_8ms_vs"
    if not (folder / "turb_8ms_vs.out.gz").is_file():
        pytest.skip(f"reference run turb_8ms_vs not found in {folder}")
    return TurbSimField.from_file(folder / "ntm_8ms_s11.bts"), read_out(folder / "turb_8ms_vs.out.gz")


def test_reference_at_start(turb_8ms) -> None:
    """t = 0: rotor undeflected and without elastic rates (ElastoDyn's initial state: Azimuth 0, 9 rpm), so the
    rigid geometry is exact and RtVAvgxh is the node mean of the TurbSim wind; OpenFAST prints float32 with
    8 digits, hence |error| <= ulp32/2 + 5e-8 = 5.3e-7 m/s and the same printed text."""
    field, res = turb_8ms
    assert float(res["Azimuth"][0]) == 0.0 and float(res["RotSpeed"][0]) == 9.0
    st = _rotor(0.0, 9.0)
    value = rotor_average_wind_x(field.velocity(0.0, st.positions), st.velocities, st.shaft_axis)
    ref = float(res["RtVAvgxh"][0])
    assert abs(value - ref) <= 5.3e-7
    assert f"{np.float32(value):.7E}" == f"{np.float32(ref):.7E}"


def _rates(res, q: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """QD_* channels; the reference runs print them for blade 1 only, so blades 2 and 3 get 4th-order central
    differences of Q_* at the 0.01 s output step (checked on blade 1 to change RtVAvgxh by < 4e-5 m/s)."""
    rates = np.zeros_like(q)
    h = 0.01
    for i, name in enumerate(names):
        if name.startswith(("B2", "B3")):
            f = q[:, i]
            rates[2:-2, i] = (-f[4:] + 8 * f[3:-1] - 8 * f[1:-3] + f[:-4]) / (12 * h)
        else:
            rates[:, i] = np.asarray(res[f"QD_{name}"])
    return rates


def test_reference_whole_record_with_elastic_kinematics(turb_8ms) -> None:
    """With the node motion rebuilt from the printed ElastoDyn DOFs (kane_native's AeroDyn-node mapping, whose
    tip deflections reproduce OoPDefl/IPDefl to 1e-7 m), RtVAvgxh follows OpenFAST to 1e-3 m/s rms.  The
    residual (rms 8.4e-4, max 2.6e-3 m/s, samples every 0.5 s from t = 1 s) correlates with the structural
    term, not the wind: a ~0.3 % difference of the node velocities along the shaft between this mapping and
    AeroDyn's mesh mapping.  Leaving out the structural velocity (rms 0.13 m/s) or using the hub-point wind
    (rms 1.07 m/s) fails by more than 0.1 m/s."""
    from backends.kane_native.coupled import AeroElasticLoads
    from backends.kane_native.simulate import build
    from harness.spec import default_spec
    from harness.spec.cases import Case
    from harness.spec.dofs import DOF_NAMES

    field, res = turb_8ms
    spec, case = default_spec(), Case(name="turb_8ms_vs")
    setup = build(spec, case)
    mapping = AeroElasticLoads(setup.model, spec, case)
    time = np.asarray(res["Time"])
    q = np.stack([np.asarray(res[f"Q_{d}"]) for d in DOF_NAMES], axis=-1)
    qd = _rates(res, q, DOF_NAMES)
    ref = np.asarray(res["RtVAvgxh"])
    err, err_still, err_hub = [], [], []
    for k in range(100, time.size - 2, 50):
        st = mapping.rotor_state(q[k], qd[k], setup.model.kinematics(q[k], qd[k]))
        t = round(time[k] / 0.005) * 0.005
        wind = field.velocity(t, st.positions)
        err.append(rotor_average_wind_x(wind, st.velocities, st.shaft_axis) - ref[k])
        err_still.append(rotor_average_wind_x(wind, np.zeros_like(wind), st.shaft_axis) - ref[k])
        err_hub.append(float(field.velocity(t, st.hub_position) @ st.shaft_axis) - ref[k])
    err = np.array(err)
    assert np.sqrt(np.mean(err**2)) < 1.5e-3 and np.abs(err).max() < 5e-3, (np.sqrt(np.mean(err**2)), err.max())
    assert np.sqrt(np.mean(np.square(err_still))) > 0.1 and np.sqrt(np.mean(np.square(err_hub))) > 0.1
