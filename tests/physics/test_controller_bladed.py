"""The Bladed-style DLL interface: ServoDyn's records and call sequence, errors, and ROSCO against OpenFAST.

* A small C controller (``echo_controller.c``, compiled here with gcc; skipped without gcc) logs every
  ``avrSWAP`` it receives, so the tests assert exactly which records ServoDyn's ``Fill_avrSWAP`` fills
  with what at which call, the DLL_DT hold, the ramp, the final call, and the error paths.
* ROSCO 2.10.6 (the ``rosco`` wheel's ``libdiscon.so``; skipped when not installed) is driven open loop
  with the measured signals of the OpenFAST reference runs ``rosco_16ms`` and ``rosco_step``: its pitch
  and torque commands must equal OpenFAST's ``BlPitchC1``/``GenTq`` to the precision of the records.
"""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from harness.errors import KanewtError, SimulationError
from harness.physics.controller.avrswap import ServoInputs
from harness.physics.controller.bladed import BladedDLL
from harness.physics.controller.coupling import LooseServoCoupling
from harness.physics.controller.errors import (
    ControllerAbort,
    ControllerError,
    ControllerLoadError,
    ControllerProtocolError,
)
from harness.physics.controller.replay import replay
from harness.physics.controller.rosco import check_discon, find_rosco, rosco_settings
from harness.physics.controller.servodyn import BladedInterface, BladedSettings

F32 = np.float32


# ---------------------------------------------------------------------------------------------------------------
# the echo controller
# ---------------------------------------------------------------------------------------------------------------


def echo_settings(lib: Path, folder: Path, mode: str = "normal", **kw: object) -> BladedSettings:
    infile = folder / "echo.in"
    infile.write_text(f"mode {mode}\n")
    base = dict(library=lib, in_file=infile, root_name=str(folder / "run.SrvD"), dt=0.01, dll_dt=0.02,
                bl_pitch_init=(0.15, 0.16, 0.17), pit_neut=(0.15, 0.16, 0.17), ptch_cntrl=1, gen_eff=0.9,
                nac_yaw_north=0.05, air_dens=1.2, avg_wind_speed=11.0, ptch_min=0.01)
    base.update(kw)
    return BladedSettings(**base)  # type: ignore[arg-type]


def sample(k: int) -> ServoInputs:
    """Distinct, smoothly varying measurements at step k."""
    return ServoInputs(bl_pitch=(0.15 + 0.001 * k, 0.16, 0.17), hss_spd=100.0 + 2.0 * k + 0.1 * k * k,
                       rot_speed=1.0 + 0.01 * k, rot_pwr=3.0e6 + 1.0e3 * k, yaw=0.02 * k, yaw_angle=0.02 * k,
                       root_myc=(1e5, 2e5, 3e5), root_mxc=(4e4, 5e4, 6e4), yaw_br_taxp=0.1 * k, yaw_br_tayp=-0.05,
                       lss_tip_pxa=0.5 + 0.1 * k, lss_tip_mxa=4.0e6, lss_shft_fxa=7.0e5).with_wind(12.0, 1.0)


def run_echo(settings: BladedSettings, n_steps: int) -> tuple[list[np.ndarray], list[str], list]:
    """Drive the echo controller through the loose-coupling sequence; return its log rows, strings, outputs."""
    with BladedInterface(settings) as bi:
        cpl = LooseServoCoupling(bi)
        outs = [cpl.start(sample(0))]
        cpl.record(sample(0))
        for k in range(n_steps):
            outs.append(cpl.step())
            cpl.record(sample(k + 1))
    lines = Path(settings.root_name + ".echo").read_text().splitlines()
    rows = [np.array([float(v) for v in ln.split("|")[0].split()]) for ln in lines]
    strings = [ln.split("|")[1:3] for ln in lines]
    return rows, strings, outs


def rec(row: np.ndarray, record: int) -> float:
    """Record ``record`` of a log row (row[0] is the call number, then 1..130, 200, 1000..1018)."""
    if record <= 130:
        return row[record]
    return row[131] if record == 200 else row[132 + record - 1000]


def test_records_filled_at_the_initialisation_call(echo_lib: Path, tmp_path: Path) -> None:
    s = echo_settings(echo_lib, tmp_path)
    rows, strings, _ = run_echo(s, 0)
    first, u = rows[0], sample(0)
    assert len(rows) == 2 and rec(rows[1], 1) == -1.0       # init call, then only the final call
    expect = {1: 0, 2: 0, 3: F32(0.02), 4: F32(u.bl_pitch[0]), 33: F32(0.16), 34: F32(0.17), 6: F32(0.01),
              10: 0, 11: F32(0.15), 12: 0, 14: F32(u.rot_pwr), 15: 0, 20: F32(u.hss_spd), 21: F32(u.rot_speed),
              23: 0, 24: F32(np.arctan2(1.0, 12.0)), 25: 0, 26: 0, 27: F32(np.hypot(12.0, 1.0)), 28: 1, 29: 0,
              30: 1e5, 31: 2e5, 32: 3e5, 35: 1, 37: F32(-0.05), 49: 8197, 50: len(str(s.in_file)) + 1,
              51: len(s.root_name) + 1, 53: 0, 54: F32(-0.05), 60: F32(0.5), 61: 3, 62: 300, 63: 165, 64: 12601,
              66: 1001, 69: 4e4, 70: 5e4, 71: 6e4, 95: F32(1.2), 96: 11, 109: 4e6, 110: 7e5, 129: 3300,
              1000: 1, 1001: 0, 1018: 0}
    for record, value in expect.items():
        assert rec(first, record) == pytest.approx(float(value), rel=1e-7, abs=1e-12), f"avrSWAP({record})"
    assert strings[0] == [str(s.in_file), s.root_name]


def test_call_sequence_hold_extrapolation_and_final_call(echo_lib: Path, tmp_path: Path) -> None:
    """DLL_DT = 2 DT: calls at t = 0, 0.02, 0.04 with 2 y_n - y_n-1; demands held in between."""
    s = echo_settings(echo_lib, tmp_path, yaw_spr=1.0e6, yaw_damp=1.0e4, yaw_neut=0.01)
    rows, _, outs = run_echo(s, 4)
    times = [rec(r, 2) for r in rows]
    assert [rec(r, 1) for r in rows] == [0, 1, 1, -1]
    assert times == pytest.approx([0.0, 0.02, 0.04, 0.04], abs=1e-7)   # the final call re-sends the last time
    for call, n in ((1, 1), (2, 3)):   # the call at t_n+1 sees the extrapolation from steps n and n-1
        u = 2.0 * sample(n).hss_spd - sample(n - 1).hss_spd
        assert rec(rows[call], 20) == pytest.approx(float(F32(u)), rel=1e-7)
        assert rec(rows[call], 60) == pytest.approx(0.5 + 0.1 * (n + 1), rel=1e-6)
    torque = [float(F32(1000.0 * (c + 1) + F32(rec(rows[c], 20)))) for c in range(3)]
    # records 23/15 report the previous demand and its power at the speed of the last update's inputs
    assert rec(rows[1], 23) == pytest.approx(torque[0], rel=1e-7)
    speed_step1 = 2.0 * sample(0).hss_spd - sample(0).hss_spd          # first step: y_-1 = y_0
    assert rec(rows[1], 15) == pytest.approx(torque[0] * speed_step1 * 0.9, rel=1e-6)
    assert rec(rows[1], 11) == pytest.approx(float(F32(0.1)), rel=1e-7)   # previous blade-1 demand
    assert rec(rows[2], 200) == 1.0                                     # records ServoDyn does not fill persist
    pitch = [o.bl_pitch_com[0] for o in outs]                           # ServoDyn output at t = 0..0.04
    p = [float(F32(0.1) + F32(0.01) * F32(c)) for c in range(3)]
    assert pitch == pytest.approx([p[0], p[0], p[1], p[1], p[2]], rel=1e-7)
    assert outs[3].gen_trq == pytest.approx(torque[1], rel=1e-7)
    assert outs[3].elec_pwr == pytest.approx(torque[1] * (2 * sample(2).hss_spd - sample(1).hss_spd) * 0.9, rel=1e-6)
    assert outs[0].bl_pitch_com[2] == pytest.approx(0.3, rel=1e-6)       # individual pitch, record 44
    # YCMode = 0: -YawSpr (Yaw - YawNeut) - YawDamp YawRate with ServoDyn's (extrapolated) yaw at t = 0.03
    assert outs[3].yaw_mom == pytest.approx(-1.0e6 * (2 * 0.04 - 0.02 - 0.01), rel=1e-12)
    assert outs[3].yaw_pos_com == 0.01 and outs[3].yaw_rate_com == 0.0


def test_collective_pitch_and_ramp(echo_lib: Path, tmp_path: Path) -> None:
    s = echo_settings(echo_lib, tmp_path, ptch_cntrl=0, dll_ramp=True)
    rows, _, outs = run_echo(s, 3)
    assert rec(rows[0], 28) == 0
    c0, c1 = (float(F32(0.05) + F32(0.01) * F32(c)) for c in range(2))
    init = np.array(s.bl_pitch_init)
    # ramp: from the previous demand (BlPitchInit before the first) to the new one over the next DLL_DT
    assert outs[0].bl_pitch_com == pytest.approx(init, rel=1e-12)
    assert outs[1].bl_pitch_com == pytest.approx(init + 0.5 * (c0 - init), rel=1e-7)
    assert outs[2].bl_pitch_com == pytest.approx([c0] * 3, rel=1e-7)
    assert outs[3].bl_pitch_com == pytest.approx([0.5 * (c0 + c1)] * 3, rel=1e-7)
    assert outs[0].bl_prate_com == pytest.approx((c0 - init) / 0.02, rel=1e-6)
    assert outs[3].bl_prate_com == pytest.approx([(c1 - c0) / 0.02] * 3, rel=1e-5)


def test_pitneut_before_tpcon(echo_lib: Path, tmp_path: Path) -> None:
    """Before TPCOn ServoDyn holds PitNeut, not ElastoDyn's initial pitch and not the DLL's demand."""
    s = echo_settings(echo_lib, tmp_path, tpcon=0.025, pit_neut=(0.0, 0.0, 0.0))
    _, _, outs = run_echo(s, 3)
    assert [o.bl_pitch_com[0] for o in outs[:3]] == [0.0, 0.0, 0.0]
    assert outs[3].bl_pitch_com[0] == pytest.approx(0.11, rel=1e-6)


def test_abort_warning_and_protocol_errors(echo_lib: Path, tmp_path: Path) -> None:
    with pytest.raises(ControllerAbort) as err:
        run_echo(echo_settings(echo_lib, tmp_path, mode="abort 0.015"), 3)
    assert err.value.message == "echo controller: abort requested at t = 0.020 s"
    assert err.value.time == pytest.approx(0.02) and err.value.status == 1 and err.value.fail == -1
    assert isinstance(err.value, SimulationError) and "abort requested" in str(err.value)
    with BladedInterface(echo_settings(echo_lib, tmp_path, mode="warn")) as bi:
        bi.calc_output(0.0, sample(0))
        assert bi.dll.messages == ["echo controller: just a warning"]
    with pytest.raises(ControllerProtocolError, match=r"avrSWAP\(35\) to 0 or 1"):
        run_echo(echo_settings(echo_lib, tmp_path, mode="badgen"), 1)


def test_load_and_file_errors(echo_lib: Path, tmp_path: Path) -> None:
    with pytest.raises(ControllerLoadError, match="controller library not found") as err:
        BladedDLL(tmp_path / "nowhere.so")
    assert err.value.path == str(tmp_path / "nowhere.so")
    libm = next((p for p in (Path("/lib/x86_64-linux-gnu/libm.so.6"), Path("/usr/lib64/libm.so.6")) if p.is_file()),
                None)
    if libm is not None:
        with pytest.raises(ControllerLoadError, match=r"no procedure 'DISCON'"):
            BladedDLL(libm, private_copy=False)
    with pytest.raises(ControllerLoadError, match=r"no procedure 'discon'.*case sensitive"):
        BladedDLL(echo_lib, "discon")
    (tmp_path / "not_a_library.so").write_text("text")
    with pytest.raises(ControllerLoadError, match="cannot load the controller library"):
        BladedDLL(tmp_path / "not_a_library.so")
    s = echo_settings(echo_lib, tmp_path)
    with BladedInterface(replace(s, in_file=tmp_path / "missing.in")) as bi, \
            pytest.raises(ControllerLoadError, match="missing.in: controller input file not found"):
        bi.calc_output(0.0, sample(0))
    with BladedInterface(replace(s, root_name=str(tmp_path / "no" / "run.SrvD"))) as bi, \
            pytest.raises(ControllerLoadError, match="does not exist"):
        bi.calc_output(0.0, sample(0))
    with pytest.raises(ControllerError, match="integer multiple of DT"):
        BladedInterface(replace(s, dll_dt=0.015))
    assert issubclass(ControllerError, KanewtError)


# ---------------------------------------------------------------------------------------------------------------
# ROSCO against the OpenFAST reference
# ---------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def rosco_lib() -> Path:
    try:
        return find_rosco().library
    except ControllerLoadError as err:
        pytest.skip(f"ROSCO not available: {err}")


def rosco_case(shared: Path, case: str, out: Path) -> tuple[object, BladedInterface]:
    from harness.results import read_out

    folder = shared / "reference" / "openfast" / case
    ref = read_out(folder / f"{case}.out.gz")
    settings = rosco_settings(folder / "DISCON.IN", out / case, dt=0.005, bl_pitch_init=np.deg2rad(ref["BldPitch1"][0]),
                              gen_eff=0.944, avg_wind_speed=float(ref["Wind1VelX"][0]))
    return ref, BladedInterface(settings)


@pytest.mark.parametrize(("case", "tmax"), [("rosco_16ms", 100.0), ("rosco_step", 60.0)])
def test_rosco_open_loop_replay_matches_openfast(shared_dir: Path, rosco_lib: Path, tmp_path: Path, case: str,
                                                 tmax: float) -> None:
    """ROSCO driven with OpenFAST's recorded inputs reproduces OpenFAST's commands to single precision.

    The loop is open, so only the inputs' precision and the call timing can make a difference. ROSCO's
    commands are single-precision radians (one ulp at 0.2 rad is 8.5e-7 deg) and newton-metres (0.004 N m
    at 43 kN m); the .out prints 8 digits (1e-6 deg, 1e-6 kN m); the inputs at the unrecorded half steps
    are spline-interpolated, which flips the last bits of a few inputs. 2e-5 deg and 2e-5 kN m (25 ulp)
    bound that; a one-step error in the timing semantics (holding y_n instead of 2 y_n - y_n-1) gives
    0.02 deg and 15 N m.
    """
    ref, bi = rosco_case(shared_dir, case, tmp_path)
    rep = replay(ref, bi, tmax=tmax)
    n = int(round(tmax / 0.01)) + 1
    pitch = np.rad2deg(rep.bl_pitch_com[::2][:n])
    torque_kn = rep.gen_trq[::2][:n] / 1e3
    assert np.ptp(ref["BlPitchC1"][:n]) > 0.5                     # the pitch controller is active
    for k in range(3):
        assert np.max(np.abs(pitch[:, k] - ref[f"BlPitchC{k + 1}"][:n])) < 2e-5
    assert np.max(np.abs(torque_kn - ref["GenTq"][:n])) < 2e-5
    # GenPwr = GenTq GenEff u_HSS: the generator speed ServoDyn used is the extrapolation 2 y_n - y_n-1
    late = ref.time[:n] >= 0.5
    pwr = rep.elec_pwr[::2][:n] / 1e3
    assert np.max(np.abs(pwr - ref["GenPwr"][:n])[late] / ref["GenPwr"][:n][late]) < 2e-6


def test_rosco_debug_file_goes_to_the_output_root(shared_dir: Path, rosco_lib: Path, tmp_path: Path) -> None:
    """LoggingLevel = 1 writes <root>.RO.dbg where asked; the (read-only) input folder stays untouched."""
    folder = shared_dir / "reference" / "openfast" / "rosco_16ms"
    before = sorted(p.name for p in folder.iterdir())
    out = tmp_path / "results.v1"                               # a dot in the folder name is harmless
    out.mkdir()
    ref, bi = rosco_case(shared_dir, "rosco_16ms", out)
    replay(ref, bi, tmax=0.2)
    dbg = out / "rosco_16ms.RO.dbg"
    lines = dbg.read_text().splitlines()
    assert lines[1].split()[:3] == ["Time", "WE_Cp", "WE_b"]
    times = [float(ln.split()[0]) for ln in lines[3:]]
    assert times == pytest.approx(np.arange(41) * 0.005, abs=1e-5)  # every call from t = 0 to 0.2 s
    assert sorted(p.name for p in folder.iterdir()) == before
    assert sorted(p.name for p in out.iterdir()) == ["rosco_16ms.RO.dbg"]


def test_rosco_input_file_errors(shared_dir: Path, rosco_lib: Path, tmp_path: Path) -> None:
    src = shared_dir / "reference" / "openfast" / "rosco_16ms" / "DISCON.IN"
    text = src.read_text()
    (tmp_path / "DISCON.IN").write_text(text)                    # Cp table not copied beside it
    with pytest.raises(ControllerLoadError, match=r"Cp_Ct_Cq.NREL5MW.txt: file named by PerfFileName"):
        check_discon(tmp_path / "DISCON.IN")
    shutil.copy(src.parent / "Cp_Ct_Cq.NREL5MW.txt", tmp_path)
    assert check_discon(tmp_path / "DISCON.IN") == [tmp_path / "Cp_Ct_Cq.NREL5MW.txt"]
    (tmp_path / "DISCON.IN").write_text("\n".join(ln for ln in text.splitlines() if "! VS_RtTq" not in ln))
    settings = rosco_settings(tmp_path / "DISCON.IN", tmp_path / "bad", dt=0.005, bl_pitch_init=0.2, gen_eff=0.944)
    with BladedInterface(settings) as bi, pytest.raises(ControllerAbort, match="VS_RtTq") as err:
        bi.calc_output(0.0, ServoInputs(bl_pitch=(0.2,) * 3, hss_spd=122.0, rot_speed=1.27, hor_wind_v=16.0))
    assert err.value.message.startswith("ROSCO:")
    (tmp_path / "DISCON.IN").write_text(text.replace("0                   ! Echo", "1                   ! Echo"))
    with pytest.raises(ControllerLoadError, match="Echo must be 0"):
        check_discon(tmp_path / "DISCON.IN")


def test_rosco_refuses_a_second_start_of_one_loaded_library(shared_dir: Path, rosco_lib: Path,
                                                            tmp_path: Path) -> None:
    """ROSCO keeps SAVE'd state; a second initialisation of the same loaded file aborts, a private copy does not."""
    src = shared_dir / "reference" / "openfast" / "rosco_16ms" / "DISCON.IN"
    shared_libs = [BladedDLL(rosco_lib, private_copy=False) for _ in range(2)]
    messages = []
    for k, dll in enumerate(shared_libs):
        dll[1], dll[3], dll[20], dll[21], dll[27], dll[61] = 0, 0.005, 122.0, 1.27, 16.0, 3
        try:
            dll.call(src, str(tmp_path / f"shared{k}.SrvD"))
        except ControllerAbort as err:
            messages.append(err.message)
    assert messages and messages[-1] == "ROSCO:ERROR: This ROSCO dynamic library has already been loaded."
    fresh = BladedDLL(rosco_lib)
    fresh[1], fresh[3], fresh[20], fresh[21], fresh[27], fresh[61] = 0, 0.005, 122.0, 1.27, 16.0, 3
    assert fresh.call(src, str(tmp_path / "fresh.SrvD")) == ""
    assert fresh[47] > 0.0
