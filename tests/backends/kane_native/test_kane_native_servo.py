"""kane_native with ServoDyn in OpenFAST's loose coupling: individual blade pitch, the DLL's call sequence and
inputs inside a coupled run, the simple-VS law on ServoDyn's interpolated-command path, where a controller's
files go, and the exit-2 paths of a bad controller or wind file (nothing written).

The controller is the echo DLL of ``tests/physics/echo_controller.c`` (compiled with gcc; skipped without):
its call ``n`` (n = 0 at t = 0, one call per step) demands the pitch ``0.1 + 0.01 n``, ``0.2 + 0.01 n``,
``0.3 + 0.01 n`` rad (records 42-44) and the torque ``1000 (n + 1) + avrSWAP(20)`` N m, i.e. it echoes the
generator speed it was given; it writes ``<avcOUTNAME>.echo``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from backends.kane_native.fast import FastKane
from backends.kane_native.model import KaneModel
from backends.kane_native.simulate import simulate
from harness.cli import main
from harness.errors import CaseError
from harness.physics.controller.simple_vs import SimpleVSController
from harness.physics.inflow import write_turbsim
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec
from harness.spec.cases import get_case, read_case
from harness.spec.dofs import NDOF

F32 = np.float32
RPM = np.pi / 30.0




def _echo_case(folder: Path, lib: Path, mode: str = "normal", proc: str = "DISCON", tmax: float = 0.1) -> Path:
    """A case file calling the echo DLL for torque and pitch (aerodynamics off), written to ``folder``."""
    (folder / "echo.in").write_text(f"mode {mode}\n")
    path = folder / "echo_case.toml"
    path.write_text(f'name = "echo_case"\n[aero]\nenabled = false\n[initial]\nRotSpeed = 12.1\n'
                    f'[control]\nVSContrl = 5\nPCMode = 5\ndll = "{lib}"\ndll_input = "echo.in"\n'
                    f'dll_proc = "{proc}"\n[sim]\ntmax = {tmax}\ndt = 0.005\ndt_out = 0.005\n')
    return path


def test_individual_pitch_rotates_only_its_own_blade() -> None:
    """ElastoDyn with PitchDOF = False: blade k's frame j is its coned frame i turned by its own pitch about -i3
    (j1 = cos i1 - sin i2), in the numpy reference and the compiled kernel; the other blades do not move."""
    model = KaneModel(turbine_parameters(default_spec()))
    fast = FastKane(model)
    rng = np.random.default_rng(5)
    q, u = rng.uniform(-0.05, 0.05, NDOF), rng.uniform(-0.05, 0.05, NDOF)
    model.pitch = (0.1, 0.3, -0.2)
    ref, got = model.kinematics(q, u), fast.kinematics(q, u)
    for k, p in enumerate((0.1, 0.3, -0.2)):
        i1, i2, i3 = ref.i[k]
        np.testing.assert_allclose(ref.j[k], [np.cos(p) * i1 - np.sin(p) * i2, np.sin(p) * i1 + np.cos(p) * i2, i3],
                                   atol=1e-15)
    np.testing.assert_allclose(got.j, ref.j, atol=1e-14)
    np.testing.assert_allclose(got.r_s, ref.r_s, atol=1e-12)
    model.pitch = (0.1, 0.5, -0.2)
    moved = fast.kinematics(q, u)
    assert np.array_equal(moved.r_s[[0, 2]], got.r_s[[0, 2]]) and np.array_equal(moved.j[[0, 2]], got.j[[0, 2]])
    assert np.abs(moved.r_s[1] - got.r_s[1]).max() > 1e-3
    with pytest.raises(ValueError, match="pitch must be finite"):
        model.pitch = (0.1, np.nan, 0.0)


def test_dll_call_sequence_and_inputs_inside_a_coupled_run(echo_lib: Path, tmp_path: Path) -> None:
    """The DLL's call n at t_n: its individual pitch demands become BldPitch1..3 = BlPitchC1..3 at t_n (ElastoDyn
    takes ServoDyn's command), its torque GenTq at t_n; the generator speed it was given (avrSWAP(20), logged by
    the DLL) is the extrapolation 2 w_n-1 - w_n-2 of the structure's speed rounded to single precision (1 ulp,
    7.6e-6 rad/s at 122 rad/s), which differs from w_n by up to ~1e-3 rad/s here (the echo torque ramps by
    1000 N m per step)."""
    case = read_case(_echo_case(tmp_path, echo_lib))
    out = tmp_path / "out"
    out.mkdir()
    res = simulate(default_spec(), case, output_dir=out)
    n = np.arange(res.time.size)
    for k, base in enumerate((0.1, 0.2, 0.3), start=1):
        demand = np.rad2deg(np.array(F32(base) + F32(0.01) * n.astype(F32), dtype=F32).astype(float))
        np.testing.assert_allclose(res[f"BldPitch{k}"], demand, rtol=0, atol=2e-6)
        assert np.array_equal(res[f"BlPitchC{k}"], res[f"BldPitch{k}"])
    calls = [line.split("|")[0].split() for line in (out / "echo_case.SrvD.echo").read_text().splitlines()]
    assert [int(c[0]) for c in calls] == [*range(n.size), n.size]            # one call per step, then the final
    assert [float(c[1]) for c in calls] == [0.0] + [1.0] * (n.size - 1) + [-1.0]   # status 0, 1, ..., -1
    np.testing.assert_allclose([float(c[2]) for c in calls[:-1]], res.time, atol=1e-8)   # avrSWAP(2) = t_n
    seen = np.array([float(c[20]) for c in calls[:-1]])                      # avrSWAP(20): generator speed
    w = res["GenSpeed"] * RPM
    extrap = np.concatenate([[w[0], w[0]], 2.0 * w[1:-1] - w[:-2]])         # y_-1 = y_0 for the first step
    assert np.max(np.abs(seen - extrap.astype(F32))) <= 8e-6
    assert np.max(np.abs(seen[4:] - w[4:])) > 3e-4
    torque = (1000.0 * (n + 1)).astype(F32) + seen.astype(F32)              # the DLL's float32 demand
    np.testing.assert_allclose(res["GenTq"] * 1e3, torque, rtol=0, atol=1e-9)
    assert "DLL" in res.metadata["servodyn"]


def test_simple_vs_torque_and_power_from_the_extrapolated_speed() -> None:
    """VSContrl = 1 goes through ServoDyn's path as in OpenFAST: GenTq(t_n) is the VS law at the extrapolated
    generator speed 2 w_n-1 - w_n-2 and GenPwr = GenTq GenEff times that speed (ServoDyn's input), not w_n."""
    spec = default_spec()
    res = simulate(spec, get_case("rated_steady").with_sim(tmax=0.5, dt_out=0.005))
    law = SimpleVSController.from_spec(spec)
    w = res["GenSpeed"] * RPM
    extrap = np.concatenate([[w[0], w[0]], 2.0 * w[1:-1] - w[:-2]])
    torque = np.array([law.law_torque(x) for x in extrap])
    np.testing.assert_allclose(res["GenTq"] * 1e3, torque, rtol=1e-12)
    np.testing.assert_allclose(res["GenPwr"] * 1e3, torque * extrap * 0.944, rtol=1e-12)
    assert np.max(np.abs(res["GenPwr"] * 1e3 - torque * w * 0.944)) > 10.0       # W: not the current speed


def test_controller_files_kept_beside_the_results_or_deleted(echo_lib: Path, tmp_path: Path) -> None:
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    case = read_case(_echo_case(inputs, echo_lib, tmax=0.02))
    results = tmp_path / "results"
    results.mkdir()
    res = simulate(default_spec(), case, output_dir=results, output_stem="run1")
    kept = results / "run1.SrvD.echo"
    assert [Path(p) for p in res.metadata["controller_files"]] == [kept.resolve()]
    assert len(kept.read_text().splitlines()) == 6        # calls at t = 0, 0.005 .. 0.02 and the final call
    assert sorted(p.name for p in results.iterdir()) == ["run1.SrvD.echo"]
    assert sorted(p.name for p in inputs.iterdir()) == ["echo.in", "echo_case.toml"]
    assert simulate(default_spec(), case).metadata["controller_files"] == []


@pytest.mark.parametrize(("mode", "proc", "message"), [
    ("abort 0.009", "DISCON", "controller aborted (aviFAIL = -1) at t = 0.0100 s, status 1: echo controller: "
                             "abort requested at t = 0.010 s"),
    ("normal", "NoSuchProc", "has no procedure 'NoSuchProc'"),
])
def test_a_failing_controller_exits_2_and_writes_nothing(echo_lib: Path, tmp_path: Path, capsys, mode: str,
                                                         proc: str, message: str) -> None:
    case = _echo_case(tmp_path, echo_lib, mode=mode, proc=proc)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    code = main(["simulate", "--backend", "kane_native", "--case", str(case), "--out", str(out_dir / "x.out"),
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert list(out_dir.iterdir()) == []


def test_missing_controller_library_or_rosco_exits_2(tmp_path: Path, capsys, monkeypatch) -> None:
    (tmp_path / "echo.in").write_text("mode normal\n")
    case = tmp_path / "c.toml"
    case.write_text('name = "c"\n[control]\nVSContrl = 5\nPCMode = 5\ndll = "missing.so"\ndll_input = "echo.in"\n')
    assert main(["simulate", "--backend", "kane_native", "--case", str(case), "--out", str(tmp_path / "x.out")]) == 2
    assert "controller library not found" in capsys.readouterr().err
    case.write_text('name = "c"\n[control]\nVSContrl = 5\nPCMode = 5\ndll = "rosco"\ndll_input = "echo.in"\n'
                    '[sim]\ntmax = 0.01\n')
    monkeypatch.setenv("KANEWT_ROSCO_LIB", str(tmp_path / "no_libdiscon.so"))
    assert main(["simulate", "--backend", "kane_native", "--case", str(case), "--out", str(tmp_path / "x.out")]) == 2
    assert "no_libdiscon.so: ROSCO library named by KANEWT_ROSCO_LIB not found" in capsys.readouterr().err
    assert not (tmp_path / "x.out").exists()


def test_monolithic_coupling_refuses_a_dll(echo_lib: Path, tmp_path: Path) -> None:
    with pytest.raises(CaseError, match="calls a controller DLL once per step"):
        simulate(default_spec(), read_case(_echo_case(tmp_path, echo_lib)), coupling="monolithic")


def test_turbsim_grid_smaller_than_the_rotor_exits_2(tmp_path: Path, capsys) -> None:
    grid = np.full((40, 5, 5, 3), 0.0, np.float32)
    grid[..., 0] = 10.0
    bts = write_turbsim(tmp_path / "small.bts", grid, dz=10.0, dy=10.0, dt=0.5, mean_speed=10.0, hub_height=90.0,
                        z_bottom=70.0)
    case = tmp_path / "turb.toml"
    case.write_text('name = "turb"\n[wind]\ntype = "turbsim"\nfile = "small.bts"\n[sim]\ntmax = 1.0\n')
    code = main(["simulate", "--backend", "kane_native", "--case", str(case), "--out", str(tmp_path / "x.out")])
    err = capsys.readouterr().err
    assert code == 2 and f"{bts}: the TurbSim grid does not cover the rotor" in err
    assert "the grid +-20 m" in err and not (tmp_path / "x.out").exists()


def test_node_channels_follow_the_case_outputs(tmp_path: Path) -> None:
    """The AeroDyn node channels are those of [outputs] blade_nodes (none without), B1N{m} = the m-th listed node."""
    spec = default_spec()
    base = get_case("rigid_rated_aero").with_sim(tmax=0.02)
    assert {c for c in simulate(spec, base).channels if c.startswith("B1N")} >= {"B1N9Alpha", "B1N1Fx"}
    doc = base.to_dict()
    doc["outputs"]["blade_nodes"] = [10, 5]
    from harness.spec.cases import case_from_dict

    two = simulate(spec, case_from_dict(doc))
    assert sorted(c for c in two.channels if c.startswith("B1N")) == sorted(
        f"B1N{m}{q}" for m in (1, 2) for q in ("Alpha", "AxInd", "TnInd", "Phi", "Fx", "Fy"))
    doc["outputs"]["blade_nodes"] = [5]
    one = simulate(spec, case_from_dict(doc))
    assert np.array_equal(one["B1N1Alpha"], two["B1N2Alpha"])
    doc["outputs"]["blade_nodes"] = []
    assert not any(c.startswith("B1N") for c in simulate(spec, case_from_dict(doc)).channels)
    assert {"Wind1VelX", "RtVAvgxh", "BlPitchC1", "GenPwr"} <= set(two.channels)


def test_rosco_debug_file_beside_the_output_file(tmp_path: Path, capsys) -> None:
    """`kanewt simulate --out X.out` on the shared ROSCO case writes X.RO.dbg (LoggingLevel = 1) next to X.out,
    one row per DLL call, and nothing into the read-only case folder. Skipped without ../shared or ROSCO."""
    from harness.physics.controller.errors import ControllerLoadError
    from harness.physics.controller.rosco import find_rosco
    from harness.results.library import SHARED_REFERENCE_DIR

    folder = SHARED_REFERENCE_DIR / "rosco_16ms"
    if not (folder / "case.json").is_file():
        pytest.skip(f"shared reference case not found at {folder}")
    try:
        find_rosco()
    except ControllerLoadError as exc:
        pytest.skip(f"ROSCO not available: {exc}")
    before = sorted(p.name for p in folder.iterdir())
    code = main(["simulate", "--backend", "kane_native", "--case", str(folder / "case.json"), "--tmax", "0.05",
                 "--out", str(tmp_path / "X.out"), "--quiet"])
    assert code == 0, capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["X.RO.dbg", "X.out"]
    rows = (tmp_path / "X.RO.dbg").read_text().splitlines()[3:]
    assert [float(r.split()[0]) for r in rows] == pytest.approx(np.arange(11) * 0.005, abs=1e-6)
    assert sorted(p.name for p in folder.iterdir()) == before
