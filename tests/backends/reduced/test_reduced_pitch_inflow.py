"""The reduced model's time-varying inputs: a prescribed per-blade blade pitch (backends/reduced/pitch.py) and a
time-varying InflowWind field at the blade nodes; the refusal of a controller DLL and its alternative.

Facts checked:

* a prescribed constant pitch reaches the aerodynamics: the run's rotor loads equal the shared rotor model
  (:class:`harness.physics.aero.rotor.RotorAero`) evaluated directly at that pitch (1e-9), and differ from
  those at zero pitch (pitching 5 deg to feather at 11.4 m/s lowers the thrust by more than 10 %);
* a pitch ramp to feather lowers the rotor thrust ``RtAeroFxh`` and torque ``RtAeroMxh`` (the sign of
  dF/dtheta), ``BldPitch1..3`` are the prescribed per-blade values;
* a uniform wind step reaches every node at its own time: for the rigid rotor (no structural velocity along
  the shaft) the disk-averaged inflow ``RtVAvgxh`` equals the file's speed at every output time (1e-12), so a
  lag of one step (0.005 s, 2 m/s during the ramp) would fail;
* a TurbSim field reaches them at its frozen-turbulence time ``t + (x0 - x)/U_mean`` likewise;
* a case with a DLL is refused with the reason (an "unsupported" run), and runs with the pitch of a file.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from backends.reduced.coupling import ReducedAero
from backends.reduced.model import ReducedModel
from backends.reduced.pitch import PitchSchedule, pitch_schedule
from backends.reduced.simulate import simulate
from harness.errors import CaseError, UnsupportedCaseError
from harness.physics.aero.from_spec import aero_centre_offsets, rotor_aero_from_spec, wind_from_case
from harness.physics.inflow import write_turbsim
from harness.physics.structure import turbine_parameters
from harness.results import Result, write_out
from harness.results.library import load_reference
from harness.run.inputs import case_inputs
from harness.run.runner import run_backend
from harness.run.store import classify_exception
from harness.spec import default_spec
from harness.spec.cases import get_case, read_case

SPEC = default_spec()
D2R = math.pi / 180.0
RIGID = {"TwFADOF1": False, "TwSSDOF1": False, "FlapDOF1": False}


def _rated(tmax: float, rigid: bool = False):
    case = get_case("rated_steady").with_sim(tmax=tmax, dt_out=0.005)
    return dataclasses.replace(case, dofs={**case.dofs, **RIGID}) if rigid else case


def test_prescribed_pitch_gives_the_rotor_loads_at_that_pitch() -> None:
    """5 deg on every blade of the rigid rotor at 11.4 m/s: RtAeroFxh, RtAeroMxh, RtAeroCp and the node angles of
    attack at t = 0.25 s equal RotorAero at the same node motion with pitch 5 deg (1e-9 relative)."""
    case = _rated(0.25, rigid=True)
    res = simulate(SPEC, case, pitch=PitchSchedule.constant(5.0 * D2R, "test"))
    assert res.metadata["pitch"] == "test"
    for k in (1, 2, 3):
        np.testing.assert_allclose(res[f"BldPitch{k}"], 5.0, rtol=0.0, atol=1e-13)
    assert not aero_centre_offsets(SPEC).any()   # the node motion does not depend on the pitch here
    model = ReducedModel.from_case(turbine_parameters(SPEC), case)
    t = float(res.time[-1])
    zeros = np.zeros(5)
    state = ReducedAero(model, SPEC, case).rotor_state(zeros, zeros, t)
    rotor, wind = rotor_aero_from_spec(SPEC, case), wind_from_case(case, SPEC)
    direct = rotor.evaluate(dataclasses.replace(state, pitch=np.full(3, 5.0 * D2R)), wind, t=t)
    unpitched = rotor.evaluate(state, wind, t=t)
    for name in ("RtAeroFxh", "RtAeroMxh", "RtAeroCp"):
        assert res[name][-1] == pytest.approx(float(direct.rotor[name]), rel=1e-9), name
    nodes = direct.node_channels((0,))
    for name in ("B1N5Alpha", "B1N9Fx", "B1N9Alpha"):
        assert res[name][-1] == pytest.approx(nodes[name], rel=1e-9, abs=1e-9), name
    assert direct.rotor["RtAeroFxh"] < 0.9 * unpitched.rotor["RtAeroFxh"]


def test_pitch_ramp_to_feather_lowers_thrust_and_torque() -> None:
    """Flexible model at 11.4 m/s, pitch 0 until 0.3 s, then a ramp to 6/8/10 deg (blades 1/2/3) by 0.4 s, against
    the same run at zero pitch (same start-up transient): BldPitch1..3 follow the schedule (1e-12 deg); the
    runs agree exactly before the ramp; during it the thrust difference falls monotonically; at its end the
    aerodynamic torque is lower by more than 20 % (over the first degrees it rises slightly: 0 deg is not the
    torque optimum at 11.4 m/s, and afterwards it rebounds with the blades' flap rebound, neither constrained);
    after it the thrust stays lower by more than 15 %."""
    case = _rated(0.6)
    times = np.array([0.0, 0.3, 0.4, 0.6])
    final = np.array([6.0, 8.0, 10.0])
    deg = np.vstack([np.zeros(3), np.zeros(3), final, final])
    res = simulate(SPEC, case, pitch=PitchSchedule(times, deg * D2R, "ramp"))
    base = simulate(SPEC, case, pitch=PitchSchedule.constant(0.0, "zero"))
    t = res.time
    for k in range(3):
        np.testing.assert_allclose(res[f"BldPitch{k + 1}"], np.interp(t, times, deg[:, k]), rtol=0.0, atol=1e-12)
    before, ramp, after = t <= 0.3 + 1e-9, (t >= 0.3 - 1e-9) & (t <= 0.4 + 1e-9), t >= 0.4 - 1e-9
    d_fx = res["RtAeroFxh"] - base["RtAeroFxh"]
    d_mx = res["RtAeroMxh"] - base["RtAeroMxh"]
    assert np.array_equal(res["RtAeroFxh"][before], base["RtAeroFxh"][before])
    assert np.all(np.diff(d_fx[ramp]) < 0.0)
    assert np.all(d_fx[after] < -0.15 * base["RtAeroFxh"][after])
    assert d_mx[ramp][-1] < -0.2 * base["RtAeroMxh"][ramp][-1]


def test_uniform_wind_step_reaches_the_nodes_at_its_time(tmp_path: Path) -> None:
    """A uniform wind file 8 m/s -> 12 m/s over 0.300..0.310 s: RtVAvgxh (rigid rotor) and Wind1VelX equal the
    file's speed at every output time, 10 m/s at 0.305 s (1e-12 relative)."""
    (tmp_path / "step.wnd").write_text("0.0 8 0 0 0 0 0 0\n0.30 8 0 0 0 0 0 0\n0.31 12 0 0 0 0 0 0\n"
                                       "10.0 12 0 0 0 0 0 0\n")
    (tmp_path / "step.toml").write_text(
        'name = "wind_step"\n[wind]\ntype = "uniform"\nfile = "step.wnd"\nref_height = 90.0\nref_length = 125.88\n'
        '[dofs]\nTwFADOF1 = false\nTwSSDOF1 = false\nFlapDOF1 = false\n[initial]\nRotSpeed = 12.1\n'
        '[sim]\ntmax = 0.4\ndt = 0.005\ndt_out = 0.005\n')
    case = read_case(tmp_path / "step.toml")
    res = run_backend("reduced", SPEC, case)
    expect = np.interp(res.time, [0.0, 0.3, 0.31, 10.0], [8.0, 8.0, 12.0, 12.0])
    np.testing.assert_allclose(res["RtVAvgxh"], expect, rtol=1e-12)
    np.testing.assert_allclose(res["Wind1VelX"], expect, rtol=1e-12)
    assert res["RtVAvgxh"][int(np.argmin(np.abs(res.time - 0.305)))] == pytest.approx(10.0, rel=1e-12)
    assert res.units["Wind1VelX"] == "(m/s)" and np.all(res["Wind1VelY"] == 0.0)
    assert res["RtAeroFxh"][-1] > 1.3 * res["RtAeroFxh"][0]    # the step loads the rotor


def test_turbsim_field_reaches_the_nodes_at_its_frozen_time(tmp_path: Path) -> None:
    """A TurbSim file uniform over its grid with u ramping 8 -> 10 m/s over the planes tau = 7.1..7.3 s
    (U_mean = 10 m/s, half-width Y_hw = 70 m, so a rotor-plane point, x = 0, sees tau = t + 7 s): RtVAvgxh of the
    rigid rotor and Wind1VelX equal u(t + 7 s) at every output time (1e-6 relative: the file's float32)."""
    planes = np.arange(301) * 0.05      # 15 s: the coverage check asks for the upwind edge of the rotor disk
    u = np.interp(planes, [0.0, 7.1, 7.3, 15.0], [8.0, 8.0, 10.0, 10.0])
    vel = np.zeros((planes.size, 3, 3, 3))
    vel[..., 0] = u[:, None, None]
    write_turbsim(tmp_path / "ramp.bts", vel, dz=70.0, dy=70.0, dt=0.05, mean_speed=10.0, hub_height=90.0,
                  z_bottom=20.0, scaling=[[1000.0, -10000.0], [1000.0, 0.0], [1000.0, 0.0]])
    (tmp_path / "ts.toml").write_text(
        'name = "ts_ramp"\n[wind]\ntype = "turbsim"\nfile = "ramp.bts"\n'
        '[dofs]\nTwFADOF1 = false\nTwSSDOF1 = false\nFlapDOF1 = false\n[initial]\nRotSpeed = 12.1\n'
        '[sim]\ntmax = 0.4\ndt = 0.005\ndt_out = 0.005\n')
    res = run_backend("reduced", SPEC, read_case(tmp_path / "ts.toml"))
    expect = np.interp(res.time + 7.0, planes, u)
    np.testing.assert_allclose(res["RtVAvgxh"], expect, rtol=1e-6)
    np.testing.assert_allclose(res["Wind1VelX"], expect, rtol=1e-6)
    assert expect[0] == 8.0 and expect[-1] == 10.0


def _dll_case(folder: Path) -> Path:
    """A case calling a (never loaded) DLL for torque and pitch at 11.4 m/s."""
    (folder / "lib.so").write_bytes(b"")
    (folder / "ctrl.in").write_text("unused\n")
    path = folder / "dll_case.toml"
    path.write_text('name = "dll_case"\n[control]\nVSContrl = 5\nPCMode = 5\ndll = "lib.so"\ndll_input = "ctrl.in"\n'
                    '[sim]\ntmax = 0.05\ndt = 0.005\ndt_out = 0.005\n')
    return path


def test_a_dll_case_is_refused_with_the_reason_and_runs_with_a_prescribed_pitch(tmp_path: Path) -> None:
    """DLL case, default pitch source: UnsupportedCaseError (a CaseError, 'unsupported' in the store) naming the
    constant rotor speed and the alternatives; with --option pitch=FILE (a .out with BldPitch1..3) it runs and
    BldPitch1..3 are the file's values, interpolated linearly at the output times (1e-5 deg: the .out's print
    precision)."""
    case = read_case(_dll_case(tmp_path))
    with pytest.raises(UnsupportedCaseError, match=r"rotor speed is constant by definition.*pitch=reference") as err:
        run_backend("reduced", SPEC, case)
    assert isinstance(err.value, CaseError) and classify_exception(err.value)[0] == "unsupported"
    times = np.array([0.0, 0.02, 0.05])
    pitch = {f"BldPitch{k}": np.array([1.0, 2.0 + k, 4.0]) for k in (1, 2, 3)}
    out = write_out(Result(times, pitch, {n: "(deg)" for n in pitch}), tmp_path / "pitch.out")
    res = run_backend("reduced", SPEC, case, extra={"pitch": str(out)})
    for k in (1, 2, 3):
        np.testing.assert_allclose(res[f"BldPitch{k}"], np.interp(res.time, times, pitch[f"BldPitch{k}"]),
                                   atol=1e-5)
    assert res.metadata["pitch"] == str(out)


def test_bad_pitch_sources_are_named(tmp_path: Path) -> None:
    """A missing file, a file without BldPitch1, a series shorter than TMax: CaseError/KanewtError naming the
    file; unknown reference case: the library's error."""
    case = _rated(0.05)
    with pytest.raises(CaseError, match=r"nope.out: pitch file .* does not exist"):
        pitch_schedule(SPEC, case, str(tmp_path / "nope.out"))
    other = write_out(Result(np.array([0.0, 1.0]), {"GenTq": np.zeros(2)}, {"GenTq": "(kN-m)"}), tmp_path / "a.out")
    with pytest.raises(CaseError, match=r"a.out: no channel BldPitch1"):
        pitch_schedule(SPEC, case, str(other))
    short = write_out(Result(np.array([0.0, 0.01]), {"BldPitch1": np.zeros(2)}, {"BldPitch1": "(deg)"}),
                      tmp_path / "b.out")
    with pytest.raises(CaseError, match=r"b.out: the blade pitch is given over \[0, 0.01\] s, .* \[0, 0.05\] s"):
        pitch_schedule(SPEC, case, str(short))


def test_reference_pitch_of_a_rosco_case() -> None:
    """rosco_step (ROSCO, 10 m/s) with --option pitch=reference over 0.1 s: BldPitch1..3 are OpenFAST's at the
    output times (1e-9 deg; the output times are the reference's), the DLL is not loaded; skipped without the
    shared references."""
    try:
        spec, case = case_inputs("rosco_step")
        ref = load_reference("rosco_step", spec, case.to_dict())
    except CaseError as exc:
        pytest.skip(f"shared reference rosco_step not available: {exc}")
    case = case.with_sim(tmax=0.1)
    res = run_backend("reduced", spec, case, extra={"pitch": "reference"})
    for k in (1, 2, 3):
        np.testing.assert_allclose(res[f"BldPitch{k}"], np.interp(res.time, ref.time, ref[f"BldPitch{k}"]),
                                   rtol=0.0, atol=1e-9)
    assert "OpenFAST reference of rosco_step" in res.metadata["pitch"]
    assert np.ptp(ref["BldPitch1"]) > 5.0   # the reference does pitch (to feather after the 40 s wind step)
