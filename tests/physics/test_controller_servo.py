"""ServoDyn of a case (harness.physics.controller.servo, .from_case): the simple variable-speed law, PitNeut and the
yaw spring as ServoDyn outputs, the generator's timed start-up, the loose coupling of a simple ServoDyn, the
output channels, and the case-to-settings mapping of the Bladed interface."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from harness.errors import SimulationError
from harness.physics.controller.avrswap import ServoInputs
from harness.physics.controller.coupling import LooseServoCoupling
from harness.physics.controller.errors import ControllerError
from harness.physics.controller.from_case import bladed_settings_from_case, servodyn_from_case, servodyn_session
from harness.physics.controller.servo import SERVO_UNITS, ServoDyn, servo_channels
from harness.physics.controller.simple_vs import SimpleVSController
from harness.spec import default_spec
from harness.spec.cases import get_case, read_case

SPEC = default_spec()
LAW = SimpleVSController.from_spec(SPEC)


def _servo(**kw: object) -> ServoDyn:
    base: dict[str, object] = dict(dt=0.005, vscontrl=1, pcmode=0, pit_neut=(0.1, 0.1, 0.1), gen_eff=0.944,
                                   yaw_spr=9.02832e9, yaw_damp=1.916e7, yaw_neut=0.0, simple_vs=LAW)
    base.update(kw)
    return ServoDyn(**base)  # type: ignore[arg-type]


def test_simple_servodyn_outputs() -> None:
    """GenTrq = VS law(u%HSS_Spd), ElecPwr = T w GenEff, BlPitchCom = PitNeut, YawMom = -k (yaw - neut) - c rate."""
    u = ServoInputs(hss_spd=115.0, yaw=0.002, yaw_rate=-0.001)
    out = _servo().calc_output(0.3, u)
    assert out.gen_trq == LAW.law_torque(115.0) and 0.0 < out.gen_trq < 47403.0          # region 2 1/2
    assert out.elec_pwr == pytest.approx(out.gen_trq * 115.0 * 0.944, rel=1e-15)
    assert np.array_equal(out.bl_pitch_com, [0.1, 0.1, 0.1]) and not out.bl_prate_com.any()
    assert out.yaw_mom == pytest.approx(-9.02832e9 * 0.002 + 1.916e7 * 0.001, rel=1e-15)
    assert _servo().calc_output(0.0, ServoInputs(hss_spd=130.0)).gen_trq == 47403.0      # region 3
    assert _servo(vscontrl=0, simple_vs=None).calc_output(0.0, u).gen_trq == 0.0
    ch = servo_channels(out)
    assert set(ch) == set(SERVO_UNITS) and ch["GenTq"] == out.gen_trq / 1e3
    assert ch["BlPitchC2"] == pytest.approx(math.degrees(0.1))


def test_generator_comes_on_line_at_timgenon() -> None:
    """Torque_UpdateStates: off line until t >= TimGenOn at an update (GenTiStr = True), then the law applies."""
    servo = _servo(tim_gen_on=0.01)
    u = ServoInputs(hss_spd=120.0)
    assert servo.calc_output(0.0, u).gen_trq == 0.0
    servo.update_states(0.0, u)                      # to t = 0.005 < 0.01
    assert servo.calc_output(0.005, u).gen_trq == 0.0
    servo.update_states(0.005, u)                    # to t = 0.01: on line
    assert servo.calc_output(0.01, u).gen_trq == LAW.law_torque(120.0)
    with pytest.raises(SimulationError, match="HSS_Spd is negative"):
        servo.calc_output(0.01, ServoInputs(hss_spd=-1.0))


def test_loose_coupling_of_a_simple_servodyn() -> None:
    """ServoDyn's outputs at t_n+1 come from 2 y_n - y_n-1 (y_-1 = y_0); within the step ElastoDyn sees them
    interpolated between t_n and t_n+1."""
    cpl = LooseServoCoupling(_servo())
    speeds = [110.0, 111.0, 113.0]
    out0 = cpl.start(ServoInputs(hss_spd=speeds[0]))
    cpl.record(ServoInputs(hss_spd=speeds[0]))
    out1 = cpl.step()
    assert out1.gen_trq == LAW.law_torque(110.0) and out1.time == pytest.approx(0.005)    # constant first step
    mid = cpl.ed_inputs(0.5)
    assert mid.gen_trq == pytest.approx(0.5 * (out0.gen_trq + out1.gen_trq), rel=1e-15)
    cpl.record(ServoInputs(hss_spd=speeds[1]))
    out2 = cpl.step()
    assert out2.gen_trq == LAW.law_torque(112.0)                                          # 2 * 111 - 110
    assert out2.elec_pwr == pytest.approx(LAW.law_torque(112.0) * 112.0 * 0.944, rel=1e-15)


def test_servodyn_needs_its_parts() -> None:
    with pytest.raises(ControllerError, match="needs the Bladed DLL interface"):
        _servo(vscontrl=5)
    with pytest.raises(ControllerError, match="needs the simple variable-speed law"):
        _servo(simple_vs=None)
    with pytest.raises(ControllerError, match="GenEff"):
        _servo(gen_eff=0.0)


def test_case_without_a_dll_has_no_controller_files(tmp_path: Path) -> None:
    case = get_case("rated_steady")
    with servodyn_session(SPEC, case, output_dir=tmp_path) as servo:
        assert not servo.uses_dll and servo.vscontrl == 1
    assert servo.output_files == [] and list(tmp_path.iterdir()) == []
    assert servodyn_from_case(SPEC, case).pit_neut.tolist() == [0.0, 0.0, 0.0]


def test_bladed_settings_follow_the_case_and_spec(tmp_path: Path) -> None:
    (tmp_path / "ctrl.in").write_text("mode normal\n")
    (tmp_path / "lib.so").write_bytes(b"")
    (tmp_path / "c.toml").write_text(
        'name = "c"\n[initial]\nBlPitch = 4.0\n[control]\nVSContrl = 1\nPCMode = 5\ndll = "lib.so"\n'
        'dll_input = "ctrl.in"\ndll_proc = "CONTROL"\ndll_dt = 0.01\ndll_ramp = true\nbp_cutoff = 2.0\n'
        'nac_yaw_north = 10.0\nindividual_pitch = false\n')
    case = read_case(tmp_path / "c.toml")
    s = bladed_settings_from_case(SPEC, case, tmp_path / "out" / "c")
    assert s.library == tmp_path / "lib.so" and s.in_file == (tmp_path / "ctrl.in").resolve()
    assert s.root_name == f"{(tmp_path / 'out' / 'c').resolve()}.SrvD"
    assert (s.proc_name, s.dll_dt, s.dll_ramp, s.bp_cutoff, s.ptch_cntrl) == ("CONTROL", 0.01, True, 2.0, 0)
    assert s.nac_yaw_north == pytest.approx(math.radians(10.0))
    assert s.bl_pitch_init == s.pit_neut == (math.radians(4.0),) * 3
    assert (s.vscontrl, s.pcmode, s.yaw_spr, s.yaw_damp) == (1, 5, 9.02832e9, 1.916e7)
    assert s.gen_eff == pytest.approx(0.944, rel=1e-15)


def _random_inputs(rng: np.random.Generator) -> ServoInputs:
    """ServoInputs with every field random; angles anywhere in (-4 pi, 4 pi) (some equal to the other sample's)."""
    values = ServoInputs().as_vector()
    values[:] = rng.normal(scale=1e3, size=values.size)
    out = ServoInputs.from_vector(values)
    return ServoInputs(**{**vars(out), "bl_pitch": tuple(rng.uniform(-0.2, 1.6, 3)),
                          "yaw": float(rng.uniform(-4 * math.pi, 4 * math.pi)), "yaw_err": float(rng.normal()),
                          "wind_dir": float(rng.uniform(-math.pi, math.pi)), "yaw_angle": 0.25})


def test_inputs_as_vectors_extrapolate_like_the_dataclass() -> None:
    """``extrapolate_vector`` (the compiled loop's) gives exactly ``extrapolate_inputs`` (the dataclass path) for
    inputs with small and wrapping angle changes and unchanged entries, and the vector round-trips."""
    from harness.physics.controller.coupling import extrapolate_inputs, extrapolate_vector

    rng = np.random.default_rng(7)
    for k in range(200):
        y_prev, y_n = _random_inputs(rng), _random_inputs(rng)
        if k % 2:   # small changes: the array fast path
            y_n = ServoInputs.from_vector(y_prev.as_vector() + rng.normal(scale=1e-2, size=y_prev.as_vector().size))
        ref = extrapolate_inputs(y_n, y_prev).as_vector()
        got = extrapolate_vector(y_n.as_vector(), y_prev.as_vector())
        assert np.array_equal(got, ref), k
        assert ServoInputs.from_vector(y_n.as_vector()) == y_n
