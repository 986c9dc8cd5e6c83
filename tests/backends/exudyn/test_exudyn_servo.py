"""exudyn with ServoDyn in OpenFAST's loose coupling: the call sequence and inputs ServoDyn gets are those of
kane_native's loop for the same measured signals, the commands are interpolated within a step, ROSCO runs the
shared reference cases with its debug file beside the results, and the refusals that are left say why."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from backends.exudyn.servo import ExudynServo
from harness.errors import CaseError, SimulationError
from harness.physics.controller.avrswap import ServoInputs
from harness.physics.controller.coupling import LooseServoCoupling
from harness.physics.controller.servodyn import ServoOutputs

DT = 0.005


class RecordingServo:
    """A ServoDyn stand-in: logs every call with the inputs it received; its commands depend on the call number
    and on the generator speed it was given (pitch 0.1 + 0.001 n rad on blade k, scaled by k; torque
    1000 n + 10 HSS_Spd N m)."""

    dt = DT

    def __init__(self) -> None:
        self.log: list[tuple[str, float, ServoInputs]] = []
        self.n = 0

    def calc_output(self, t: float, u: ServoInputs) -> ServoOutputs:
        self.log.append(("calc_output", round(t, 9), u))
        pitch = np.array([0.1 + 0.001 * self.n * k for k in (1, 2, 3)])
        return ServoOutputs(t, pitch, np.zeros(3), 1000.0 * self.n + 10.0 * u.hss_spd, 0.0, None, 0.0, 0.0, None,
                            np.zeros(3))

    def update_states(self, t: float, u_next: ServoInputs) -> bool:
        self.log.append(("update_states", round(t, 9), u_next))
        self.n += 1
        return True

    def close(self) -> None:
        self.log.append(("close", 0.0, ServoInputs()))


def measured(t: float) -> ServoInputs:
    """Scripted measurements: a generator speed and azimuth varying nonlinearly in time."""
    return ServoInputs(bl_pitch=(0.1, 0.1, 0.1), hss_spd=120.0 + 5.0 * math.sin(3.0 * t), rot_speed=1.2 + t * t,
                       lss_tip_pxa=(2.0 * t) % (2.0 * math.pi)).with_wind(16.0 + t, 0.5 * t)


def test_call_sequence_and_inputs_are_kane_natives() -> None:
    """Same measurements in, same ServoDyn calls out: kane_native's loop (``_step_loop``: start(y_init),
    record(y_0), then per step step() and record(y_n+1)) and ExudynServo (start, then pre_step(t_n) once per
    step) make identical calls at identical times with identical (extrapolated) inputs, and exudyn's output
    record at t_n is ServoDyn's output at t_n."""
    n_steps = 6
    kane = RecordingServo()
    cpl = LooseServoCoupling(kane)
    outs = [cpl.start(measured(0.0))]
    cpl.record(measured(0.0))
    for n in range(n_steps):
        outs.append(cpl.step())
        cpl.record(measured((n + 1) * DT))
    cpl.close()

    exu_servo = RecordingServo()
    blades = SimpleNamespace(pitch=None, prescribe_pitch=lambda p: None)
    model = SimpleNamespace(params=SimpleNamespace(spec=SimpleNamespace(rotor=SimpleNamespace(NumBl=3))),
                            init=SimpleNamespace(pitch=0.1), case=SimpleNamespace(name="scripted"), blades=blades)
    coupled = ExudynServo(model, exu_servo, DT, lambda t, x: np.zeros(3))   # type: ignore[arg-type]
    seen_pitch = []
    coupled._measure = lambda t, loads: (seen_pitch.append(coupled.pitch.at(t)), measured(t))[1]  # type: ignore
    coupled.start()
    for n in range(n_steps):
        coupled.pre_step(n * DT)
    # the final measurement (record of y at t_N) happens in kane_native's loop only after the last step
    coupled.coupling.record(measured(n_steps * DT))
    coupled.coupling.close()

    assert [(a, b) for a, b, _ in exu_servo.log] == [(a, b) for a, b, _ in kane.log]
    for (_, _, u_exu), (_, _, u_kane) in zip(exu_servo.log, kane.log, strict=True):
        assert u_exu == u_kane
    # the DLL at t_n+1 saw 2 y_n - y_n-1 (the generator speed extrapolated linearly)
    calls = [u for name, _, u in kane.log if name == "update_states"]
    assert calls[2].hss_spd == pytest.approx(2.0 * measured(2 * DT).hss_spd - measured(DT).hss_spd, abs=1e-12)
    times = np.arange(n_steps + 1) * DT
    ch, units = coupled.channels(times)
    np.testing.assert_allclose(ch["GenTq"], [1e-3 * o.gen_trq for o in outs], rtol=1e-15)
    np.testing.assert_allclose(ch["BlPitchC3"], [math.degrees(o.bl_pitch_com[2]) for o in outs], rtol=1e-15)
    assert np.array_equal(ch["BldPitch2"], ch["BlPitchC2"]) and units["BldPitch1"] == "(deg)"
    # the blades were measured at the command in effect at t_n (ElastoDyn's BlPitch = BlPitchCom)
    np.testing.assert_allclose(seen_pitch[2], outs[1].bl_pitch_com, atol=1e-15)


def test_commands_are_interpolated_within_a_step() -> None:
    """Within [t_n, t_n+1] the generator torque and the pitch are linear between out_n and out_n+1."""
    servo = RecordingServo()
    model = SimpleNamespace(params=SimpleNamespace(spec=SimpleNamespace(rotor=SimpleNamespace(NumBl=3))),
                            init=SimpleNamespace(pitch=0.1), case=SimpleNamespace(name="scripted"),
                            blades=SimpleNamespace(pitch=None))
    coupled = ExudynServo(model, servo, DT, lambda t, x: np.zeros(3))   # type: ignore[arg-type]
    coupled._measure = lambda t, loads: measured(t)                     # type: ignore[method-assign]
    out0 = coupled.start()
    coupled.pre_step(0.0)
    out1 = coupled.out_n
    assert out1 is not None and out0.gen_trq is not None and out1.gen_trq is not None
    mid = 0.25 * DT
    assert coupled.torque.at(mid) == pytest.approx(0.75 * out0.gen_trq + 0.25 * out1.gen_trq, rel=1e-14)
    assert coupled.torque.load(None, DT, 0.0) == pytest.approx(-out1.gen_trq, rel=1e-14)
    np.testing.assert_allclose(coupled.pitch.at(mid), 0.75 * out0.bl_pitch_com + 0.25 * out1.bl_pitch_com,
                               atol=1e-15)
    np.testing.assert_allclose(model.blades.pitch, out0.bl_pitch_com, atol=0)     # the blades at t_0


# ------------------------------------------------------------------------------------------ ROSCO, coupled
@pytest.fixture(scope="module")
def rosco_case():
    pytest.importorskip("exudyn")
    from harness.physics.controller.errors import ControllerLoadError
    from harness.physics.controller.rosco import find_rosco
    from harness.results.library import find_case

    try:
        find_rosco()
    except ControllerLoadError as err:
        pytest.skip(f"ROSCO not available: {err}")
    try:
        return find_case("rosco_16ms")
    except Exception as err:  # noqa: BLE001 - the shared references are optional
        pytest.skip(f"shared reference rosco_16ms not available: {err}")


def test_rosco_16ms_first_seconds_against_openfast(rosco_case, tmp_path: Path) -> None:
    """exudyn with ROSCO over the first 2 s of rosco_16ms: BldPitch1 = BlPitchC1 (PitchDOF = False), the pitch
    moves, and BldPitch1, GenTq and LSSTipVxa follow OpenFAST's (largest differences measured: 0.114 deg,
    0.070 kN m of 43, 0.040 rpm, from the structural model's start-up transient; bounds 2x); ROSCO's debug
    file is in the output folder named after the stem, nothing is left elsewhere."""
    from backends.exudyn.simulate import simulate
    from harness.results.library import load_reference
    from harness.run.registry import SimOptions
    from harness.spec import default_spec

    spec = default_spec()
    case = rosco_case.with_sim(tmax=2.0)
    out = tmp_path / "out"
    out.mkdir()
    res = simulate(spec, case, SimOptions(output_dir=out, output_stem="run1"))
    ref = load_reference("rosco_16ms", spec)
    assert np.array_equal(res["BldPitch1"], res["BlPitchC1"])
    assert np.ptp(res["BldPitch1"]) > 0.5
    for name, bound in (("BldPitch1", 0.23), ("GenTq", 0.14), ("LSSTipVxa", 0.081)):
        want = np.interp(res.time, ref.time, ref[name])
        assert np.max(np.abs(res[name] - want)) <= bound, name
    assert sorted(p.name for p in out.iterdir()) == ["run1.RO.dbg"]
    assert [Path(p).name for p in res.metadata["controller_files"]] == ["run1.RO.dbg"]
    assert {"Wind1VelX", "GenPwr", "BlPitchC3"} <= set(res.channels)


def test_beam_blades_refuse_a_dll_case(rosco_case) -> None:
    """The beam blades keep the initial pitch: a DLL case is refused, naming the option to use."""
    from backends.exudyn.simulate import simulate
    from harness.run.registry import SimOptions
    from harness.spec import default_spec

    with pytest.raises(CaseError, match="only blades=modal supports"):
        simulate(default_spec(), rosco_case.with_sim(tmax=0.01), SimOptions(extra={"blades": "beam"}))


def test_a_first_pitch_command_other_than_blpitch_is_refused(tmp_path: Path, echo_lib: Path) -> None:
    """The echo DLL (tests/physics/echo_controller.c) demands 0.1, 0.2, 0.3 rad at its first call while the
    blades are built at BlPitch = 0: refused with both values named (ElastoDyn would start from the command),
    no controller file left behind."""
    pytest.importorskip("exudyn")
    from backends.exudyn.simulate import simulate
    from harness.run.registry import SimOptions
    from harness.spec import default_spec
    from harness.spec.cases import read_case

    lib = echo_lib
    (tmp_path / "echo.in").write_text("mode normal\n")
    path = tmp_path / "echo_case.toml"
    path.write_text(f'name = "echo_case"\n[aero]\nenabled = false\n[initial]\nRotSpeed = 12.1\n'
                    f'[control]\nVSContrl = 5\nPCMode = 5\ndll = "{lib}"\ndll_input = "echo.in"\n'
                    f'[sim]\ntmax = 0.02\ndt = 0.005\ndt_out = 0.005\n')
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(SimulationError, match=r"first pitch command at t = 0 \(5\.72958, 11\.4592, 17\.1887 deg\) "
                                              r"differs from the initial BlPitch 0 deg"):
        simulate(default_spec(), read_case(path), SimOptions(output_dir=out))
    assert list(out.iterdir()) == []
