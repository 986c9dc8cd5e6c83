"""The case keys of the inflow, controller and output issues (harness.spec.cases, harness.spec.case_parts):
[wind] types and files, [control] with the Bladed-style DLL, [outputs]; errors naming the key; paths relative
to the case file; to_dict round trips; the shared reference case files."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import pytest

from harness.errors import CaseError
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec
from harness.spec.cases import case_from_dict, get_case, read_case

ALL_REFERENCE_CASES = ("rated_steady", "free_decay_parked", "free_decay_spinning", "rigid_rated_aero", "rosco_16ms",
                       "rosco_step", "turb_8ms_vs", "turb_16ms_rosco")


@pytest.fixture
def files(tmp_path: Path) -> Path:
    """A case folder with a uniform wind file, a TurbSim file name, a controller library and its input file."""
    (tmp_path / "wind").mkdir()
    (tmp_path / "wind" / "gust.wnd").write_text("! t V dir Vz hsh pl vsh gust\n0 8 0 0 0 0 0 0\n")
    (tmp_path / "box.bts").write_bytes(b"\x07\x00")
    (tmp_path / "ctrl").mkdir()
    (tmp_path / "ctrl" / "libctrl.so").write_bytes(b"")
    (tmp_path / "DISCON.IN").write_text("! input\n")
    return tmp_path


def write(folder: Path, doc: dict[str, Any], name: str = "case.json") -> Path:
    path = folder / name
    path.write_text(json.dumps(doc))
    return path


DLL = {"VSContrl": 5, "PCMode": 5, "dll": "ctrl/libctrl.so", "dll_input": "DISCON.IN"}


def test_file_paths_are_relative_to_the_case_file(files: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    doc = {"name": "gust", "wind": {"type": "uniform", "file": "wind/gust.wnd", "ref_length": 125.88},
           "control": dict(DLL)}
    monkeypatch.chdir(tmp_path.parent)  # the current folder does not matter
    case = read_case(write(files, doc))
    assert case.wind.path == files / "wind" / "gust.wnd" and case.wind.path.is_absolute()
    assert case.control.dll == str(files / "ctrl" / "libctrl.so") and case.control.dll_input == files / "DISCON.IN"
    assert (case.wind.inflowwind_type, case.wind.speed, case.wind.ref_height, case.wind.ref_length) == (2, None, None,
                                                                                                      125.88)
    back = case.to_dict()
    assert back["wind"]["file"] == "wind/gust.wnd" and back["control"]["dll"] == "ctrl/libctrl.so"
    assert case_from_dict(back, "again", files) == case
    resolved = case.to_dict(resolved=True)
    assert resolved["wind"]["file"] == str(files / "wind" / "gust.wnd")
    assert case_from_dict(resolved, "anywhere") == case


def test_every_new_key_round_trips(files: Path) -> None:
    doc = {"name": "all", "wind": {"type": "steady", "speed": 9.0, "shear_exp": 0.14, "direction_deg": -8.0,
                                   "ref_height": 84.2876},
           "control": {**DLL, "PCMode": 0, "dll_proc": "my_ctrl", "dll_dt": 0.01, "dll_ramp": True, "bp_cutoff": 2.5,
                       "nac_yaw_north": 12.0, "individual_pitch": False},
           "outputs": {"blade_nodes": [1, 8, 17], "tower_nodes": [2, 4],
                       "channels": ["BldPitch2", "B1N3Phi", "TwN2Vrel"]},
           "sim": {"dt": 0.005}}
    case = read_case(write(files, doc))
    out = case.to_dict()
    for table in ("wind", "control", "outputs"):
        assert {k: out[table][k] for k in doc[table]} == doc[table]
    assert case_from_dict(out, "again", files) == case
    assert case.control.communication_interval(case.sim.dt) == 0.01 and case.control.uses_dll


def test_defaults_of_the_dll_keys(files: Path) -> None:
    case = read_case(write(files, {"name": "d", "control": dict(DLL), "sim": {"dt": 0.004, "dt_out": 0.008}}))
    c = case.control
    assert (c.dll_proc, c.dll_dt, c.dll_ramp, c.bp_cutoff, c.nac_yaw_north, c.individual_pitch) == (
        "DISCON", None, False, 9999.9, 0.0, True)
    assert c.communication_interval(case.sim.dt) == 0.004
    rosco = case_from_dict({"name": "r", "control": {**DLL, "dll": "rosco"}}, "r", files)
    assert rosco.control.dll == "rosco" and rosco.control.dll_path is None
    assert rosco.to_dict()["control"]["dll"] == "rosco"


@pytest.mark.parametrize(("vs", "pc"), [(0, 5), (1, 5), (5, 0), (5, 5)])
def test_every_servodyn_combination_with_a_dll(files: Path, vs: int, pc: int) -> None:
    """ServoDyn takes the DLL's torque when VSContrl = 5 and its pitch when PCMode = 5, independently
    (ServoDyn.f90, Torque_CalcOutput / Pitch_CalcOutput)."""
    case = case_from_dict({"name": "c", "control": {**DLL, "VSContrl": vs, "PCMode": pc}}, "c", files)
    assert (case.vscontrl, case.control.PCMode, case.control.uses_dll) == (vs, pc, True)


def test_reference_height_defaults_to_elastodyn_hub_height() -> None:
    """HubHt = TowerHt + Twr2Shft + OverHang sin(ShftTilt) (ElastoDyn's summary), 90.0000 m for the NREL 5MW."""
    spec = default_spec()
    case = case_from_dict({"name": "h"})
    assert case.wind.ref_height is None
    hub = case.wind.reference_height(spec)
    assert hub == turbine_parameters(spec).hub_height
    n = spec.nacelle
    assert hub == pytest.approx(spec.tower.TowerHt + n.Twr2Shft + n.OverHang * math.sin(math.radians(n.ShftTilt)),
                                rel=1e-15)
    assert hub == pytest.approx(90.0, abs=1e-3)
    assert get_case("rated_steady").wind.reference_height(spec) == 90.0


def test_turbsim_reference_height_is_the_files(files: Path) -> None:
    case = case_from_dict({"name": "t", "wind": {"type": "turbsim", "file": "box.bts"}}, "t", files)
    assert case.wind.reference_height(default_spec()) is None and case.wind.speed is None
    assert case.to_dict()["wind"] == {"type": "turbsim", "file": "box.bts", "direction_deg": 0.0}


@pytest.mark.parametrize(("table", "message"), [
    ({"wind": {"type": "gusty"}}, r"'wind\.type' must be one of steady, uniform, turbsim, found 'gusty'"),
    ({"wind": {"type": "turbsim"}}, r"'wind\.file' is required with wind\.type = 'turbsim' \(InflowWind FileName_BTS"),
    ({"wind": {"type": "turbsim", "file": "nothing.bts"}},
     r"'wind\.file' = 'nothing\.bts': TurbSim full-field file \(\.bts\) not found at .*nothing\.bts"),
    ({"wind": {"type": "turbsim", "file": "box.bts", "speed": 12.0}},
     r"wind\.speed not used with wind\.type = 'turbsim' \(it takes file, direction_deg\); the file gives the mean"),
    ({"wind": {"type": "turbsim", "file": "box.bts", "ref_height": 90}}, r"wind\.ref_height not used with"),
    ({"wind": {"type": "uniform", "file": "wind/gust.wnd", "shear_exp": 0.2}}, r"wind\.shear_exp not used with"),
    ({"wind": {"type": "uniform", "file": "wind/gust.wnd"}}, r"'wind\.ref_length' is required with wind\.type = "),
    ({"wind": {"type": "steady", "file": "wind/gust.wnd"}}, r"wind\.file not used with wind\.type = 'steady'"),
    ({"wind": {"ref_height": 0.0}}, r"'wind\.ref_height' = 0\.0 is out of range"),
    ({"wind": {"type": "uniform", "file": 3, "ref_length": 1.0}}, r"'wind\.file' must be a file name"),
    ({"control": {"VSContrl": 5}}, r"'control\.dll' \(the controller library, a path or \"rosco\"\) is required"),
    ({"control": {"PCMode": 5, "dll": "rosco"}}, r"'control\.dll_input' \(its input file\) is required"),
    ({"control": {**DLL, "dll": "ctrl/missing.so"}}, r"'control\.dll' = 'ctrl/missing\.so': controller library not "
                                                       r"found at"),
    ({"control": {**DLL, "dll_input": "NO.IN"}}, r"'control\.dll_input' = 'NO\.IN': controller input file not found"),
    ({"control": {"VSContrl": 1, "dll": "rosco"}}, r"control\.dll only used with VSContrl = 5 or PCMode = 5"),
    ({"control": {"VSContrl": 1, "bp_cutoff": 1.0}}, r"control\.bp_cutoff only used with VSContrl = 5"),
    ({"control": {**DLL, "dll_dt": 0.0075}, "sim": {"dt": 0.005}},
     r"'control\.dll_dt' \(0\.0075\) must be an integer multiple of 'sim\.dt' \(0\.005\)"),
    ({"control": {**DLL, "dll_proc": "bad name"}}, r"'control\.dll_proc' must be a C procedure name"),
    ({"control": {**DLL, "dll_ramp": "yes"}}, r"'control\.dll_ramp' must be true or false"),
    ({"control": {**DLL, "bp_cutoff": 0.0}}, r"'control\.bp_cutoff' = 0\.0 is out of range"),
    ({"outputs": {"blade_nodes": list(range(1, 11))}}, r"'outputs\.blade_nodes' must be a list of at most 9 node"),
    ({"outputs": {"tower_nodes": [0]}}, r"'outputs\.tower_nodes' must be a list of at most 9 node numbers >= 1"),
    ({"outputs": {"blade_nodes": [2.5]}}, r"'outputs\.blade_nodes' must be a list"),
    ({"outputs": {"channels": ["RotSpeed", "rotspeed"]}}, r"'outputs\.channels' names RotSpeed, rotspeed more than"),
    ({"outputs": {"channels": ["Rot Speed"]}}, r"'outputs\.channels' must be a list of OpenFAST channel names"),
    ({"outputs": {"blade_nodes": [3], "channels": ["B1N2Alpha"]}},
     r"'outputs\.channels' asks for B1N2Alpha, output node 2, but 'outputs\.blade_nodes' lists 1 node"),
    ({"outputs": {"channels": ["TwN1VUndx"]}},
     r"'outputs\.channels' asks for TwN1VUndx, output node 1, but 'outputs\.tower_nodes' lists 0 node"),
])
def test_bad_new_key_is_named(files: Path, table: dict[str, Any], message: str) -> None:
    with pytest.raises(CaseError, match=rf"my\.json: {message}"):
        case_from_dict({"name": "x", **table}, "my.json", files)


def test_blade_nodes_must_exist_on_the_turbine() -> None:
    case = case_from_dict({"name": "x", "outputs": {"blade_nodes": [3, 20]}})
    with pytest.raises(CaseError, match=r"'outputs\.blade_nodes' must lie in 1\.\.19 .*found \[20\]"):
        case.outputs.check_turbine(default_spec(), "x")
    get_case("rated_steady").outputs.check_turbine(default_spec())


def test_builtin_cases_list_the_reference_output_nodes() -> None:
    for name in ("rated_steady", "free_decay_parked", "free_decay_spinning", "rigid_rated_aero"):
        assert get_case(name).outputs.blade_nodes == (3, 5, 7, 9, 11, 13, 15, 17, 18)


@pytest.mark.parametrize("name", ALL_REFERENCE_CASES)
def test_every_shared_reference_case_reads(shared_dir: Path, name: str) -> None:
    """The shared case.json files read, their wind files and DISCON.IN resolved beside the case file."""
    folder = shared_dir / "reference" / "openfast" / name
    case = read_case(folder / "case.json")
    assert case.name == name and case.base_dir == folder
    if case.wind.type != "steady":
        assert case.wind.path is not None and case.wind.path.parent == folder and case.wind.path.is_file()
        assert case.wind.path.suffix == {"uniform": ".wnd", "turbsim": ".bts"}[case.wind.type]
    if case.control.uses_dll:
        assert (case.control.dll, case.control.dll_input) == ("rosco", folder / "DISCON.IN")
        assert (case.vscontrl, case.control.PCMode, case.control.dll_proc) == (5, 5, "DISCON")
    assert case_from_dict(case.to_dict(resolved=True), "anywhere") == case


def test_shared_reference_case_values(shared_dir: Path) -> None:
    root = shared_dir / "reference" / "openfast"
    step = read_case(root / "rosco_step" / "case.json")
    assert (step.wind.type, step.wind.ref_height, step.wind.ref_length) == ("uniform", 90.0, 125.88)
    assert step.wind.path == root / "rosco_step" / "step_10_16.wnd"
    turb = read_case(root / "turb_8ms_vs" / "case.json")
    assert (turb.wind.type, turb.wind.path.name, turb.vscontrl, turb.control.uses_dll) == (
        "turbsim", "ntm_8ms_s11.bts", 1, False)
    assert dataclasses.asdict(read_case(root / "rosco_16ms" / "case.json").initial)["BlPitch"] == 11.5
