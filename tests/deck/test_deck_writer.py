"""The OpenFAST v5 deck writer: every deck it writes reads back, through kanewt's strict reader, to the same
spec and case, and through OpenFAST's own Python reader (openfast_io) to the same values."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from harness.deck.crosscheck import crosscheck, read_fst_vt
from harness.deck.fst_vt import DllController, WindFile, never
from harness.deck.reader import read_deck
from harness.deck.writer import DEFAULT_OUTLIST, write_deck
from harness.errors import KanewtError, SpecError
from harness.physics.inflow import write_turbsim
from harness.spec import default_spec
from harness.spec.cases import (
    DOF_FLAGS,
    Case,
    Initial,
    builtin_case_names,
    case_from_deck,
    case_from_dict,
    get_case,
)
from harness.spec.model import TurbineSpec, iter_fields

RTOL = 1e-12


def expected_spec(spec: TurbineSpec, case: Case) -> TurbineSpec:
    """The spec the deck describes: one Gravity, the case's (the one backends simulate with); with
    VSContrl = 0 the generator is kept off line (TimGenOn after TMax)."""
    spec = spec.replace(environment=dataclasses.replace(spec.environment, Gravity=case.gravity))
    if case.vscontrl == 0:
        return spec.replace(generator=dataclasses.replace(spec.generator, TimGenOn=never(case.sim.tmax)))
    return spec


def field_differences(a: TurbineSpec, b: TurbineSpec) -> list[str]:
    """Field-by-field comparison over harness.spec.model.iter_fields, relative tolerance RTOL."""
    fa = {n: v for n, v, _ in iter_fields(a)}
    fb = {n: v for n, v, _ in iter_fields(b)}
    assert fa.keys() == fb.keys()
    bad = []
    for name, va in fa.items():
        vb = fb[name]
        if isinstance(va, str | bool):
            if va != vb:
                bad.append(f"{name}: {va!r} != {vb!r}")
            continue
        xa, xb = np.asarray(va, dtype=float), np.asarray(vb, dtype=float)
        if xa.shape != xb.shape or not np.allclose(xa, xb, rtol=RTOL, atol=0.0):
            bad.append(f"{name}: {va!r} != {vb!r}")
    return bad


def expected_case(spec: TurbineSpec, case: Case) -> Case:
    """The case the deck describes: a default reference height is written as the hub height it stands for."""
    if case.wind.type != "turbsim" and case.wind.ref_height is None:
        wind = dataclasses.replace(case.wind, ref_height=case.wind.reference_height(spec))
        return dataclasses.replace(case, wind=wind)
    return case


def assert_round_trip(spec: TurbineSpec, case: Case, folder: Path) -> Path:
    fst = write_deck(spec, case, folder, root=case.name)
    deck = read_deck(fst)
    assert field_differences(expected_spec(spec, case), deck.spec) == []
    back = case_from_deck(deck.case)
    # openfast_io writes each module's OutList in OpenFAST's channel-table order: the same channels, reordered.
    assert sorted(back.outputs.channels) == sorted(case.outputs.channels)
    back = dataclasses.replace(back, outputs=dataclasses.replace(back.outputs, channels=case.outputs.channels))
    assert back == expected_case(spec, case)
    read_fst_vt(fst)  # openfast_io reads it without error
    assert crosscheck(fst, rtol=RTOL) == []  # ... and to the same values as kanewt
    return fst


@pytest.mark.parametrize("name", builtin_case_names())
def test_builtin_case_round_trips(name: str, tmp_path: Path) -> None:
    assert_round_trip(default_spec(), get_case(name), tmp_path / name)


def test_the_builtin_cases_are_the_four_references() -> None:
    assert builtin_case_names() == ["free_decay_parked", "free_decay_spinning", "rated_steady", "rigid_rated_aero"]


_dt = st.sampled_from([0.001, 0.0025, 0.005, 0.01])
#: Channels outside kanewt's standard set, of ElastoDyn, ServoDyn and AeroDyn (openfast_io's OutList tables).
_EXTRA_CHANNELS = ("BldPitch2", "BldPitch3", "BlPitchC2", "BlPitchC3", "TipDzb2", "RootMyb2", "LSSGagMya",
                   "YawBrTAxp", "RtAeroFyh", "B2N1Alpha", "B3N1Phi")


@st.composite
def wind_tables(draw: st.DrawFn) -> dict[str, Any]:
    kind = draw(st.sampled_from(["steady", "uniform", "turbsim"]))
    table: dict[str, Any] = {"type": kind, "direction_deg": draw(st.floats(-45, 45))}
    if kind == "steady":
        table.update(speed=draw(st.floats(0, 30)), shear_exp=draw(st.floats(0, 0.5)))
    if kind != "turbsim":
        table["ref_height"] = draw(st.one_of(st.none(), st.floats(30.0, 150.0)))
    if kind == "uniform":
        table.update(file="wind/step.wnd", ref_length=draw(st.floats(50.0, 200.0)))
    if kind == "turbsim":
        table["file"] = "box.bts"
    return table


@st.composite
def control_tables(draw: st.DrawFn, dt: float) -> dict[str, Any]:
    table: dict[str, Any] = {"VSContrl": draw(st.sampled_from([0, 1, 5])), "PCMode": draw(st.sampled_from([0, 5]))}
    if 5 in table.values():
        table.update(dll="lib/libctrl.so", dll_input="ctrl.in", dll_proc=draw(st.sampled_from(["DISCON", "ctrl_2"])),
                     dll_dt=draw(st.one_of(st.none(), st.integers(1, 4).map(lambda k: k * dt))),
                     dll_ramp=draw(st.booleans()), bp_cutoff=draw(st.floats(0.5, 9999.9)),
                     nac_yaw_north=draw(st.floats(-180, 180)), individual_pitch=draw(st.booleans()))
    return table


@st.composite
def output_tables(draw: st.DrawFn) -> dict[str, Any]:
    nodes = draw(st.lists(st.integers(1, 19), min_size=0, max_size=9))
    tower = draw(st.lists(st.integers(1, 9), min_size=0, max_size=9))
    pool = [c for c in _EXTRA_CHANNELS if not (c[0] == "B" and c[2] == "N" and not nodes)]
    return {"blade_nodes": nodes, "tower_nodes": tower,
            "channels": draw(st.lists(st.sampled_from(pool), unique=True, max_size=4))}


@st.composite
def cases(draw: st.DrawFn) -> dict[str, Any]:
    """A case in file form, with every table drawn; its files are written by :func:`write_case_files`."""
    dt = draw(_dt)
    sim = {"tmax": draw(st.integers(1, 20000)) * dt, "dt": dt, "dt_out": draw(st.integers(1, 10)) * dt}
    ini = {"OoPDefl": draw(st.floats(-5, 5)), "IPDefl": draw(st.floats(-2, 2)), "TTDspFA": draw(st.floats(-1, 1)),
           "TTDspSS": draw(st.floats(-1, 1)), "BlPitch": draw(st.floats(-5, 90)), "Azimuth": draw(st.floats(0, 360)),
           "NacYaw": draw(st.floats(-30, 30)), "RotSpeed": draw(st.floats(0, 15))}
    return {"name": "generated", "wind": draw(wind_tables()), "aero": {"enabled": draw(st.booleans())},
            "dofs": {k: draw(st.booleans()) for k in DOF_FLAGS}, "initial": ini,
            "control": draw(control_tables(dt)), "sim": sim, "gravity": draw(st.floats(9.7, 9.9)),
            "outputs": draw(output_tables())}


def write_case_files(folder: Path) -> None:
    """The files the generated cases name: a uniform wind file, a small TurbSim box, a controller and its input."""
    (folder / "wind").mkdir(parents=True, exist_ok=True)
    (folder / "wind" / "step.wnd").write_text("! time speed dir vz hshear pl vshear gust\n0 10 0 0 0 0 0 0\n"
                                              "40 16 0 0 0 0 0 0\n")
    rng = np.random.default_rng(7)
    velocity = 8.0 + rng.normal(0.0, 1.0, (20, 9, 9, 3))
    write_turbsim(folder / "box.bts", velocity, dz=20.0, dy=20.0, dt=0.5, mean_speed=8.0, hub_height=90.0,
                  z_bottom=10.0)
    (folder / "lib").mkdir(exist_ok=True)
    (folder / "lib" / "libctrl.so").write_bytes(b"not loaded by the deck reader or writer")
    (folder / "ctrl.in").write_text("! controller input\n")


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(doc=cases())
def test_generated_cases_round_trip(doc: dict[str, Any], tmp_path_factory: pytest.TempPathFactory) -> None:
    """Every table of the case schema, wind files, the DLL block and the outputs included, survives the deck."""
    folder = tmp_path_factory.mktemp("generated")
    write_case_files(folder / "case")
    case = case_from_dict(doc, "generated", folder / "case")
    fst = assert_round_trip(default_spec(), case, folder / "deck")
    vt = read_fst_vt(fst)
    assert vt["InflowWind"]["WindType"] == case.wind.inflowwind_type
    assert (vt["ServoDyn"]["PCMode"], vt["ServoDyn"]["VSContrl"]) == (case.control.PCMode, case.control.VSContrl)


def test_case_outputs_are_the_deck_outputs(tmp_path: Path) -> None:
    """BlOutNd/TwOutNd and the OutLists follow ``[outputs]``: the standard channels for the listed nodes plus the
    extra channels, each in its module."""
    base = get_case("rated_steady")
    case = dataclasses.replace(base, outputs=dataclasses.replace(base.outputs, blade_nodes=(2, 19), tower_nodes=(3,),
                                                                  channels=("BldPitch2", "B1N2Fx", "RtAeroFyh")))
    vt = read_fst_vt(write_deck(default_spec(), case, tmp_path))
    ad = vt["AeroDyn"]
    assert (ad["NBlOuts"], [int(k) for k in ad["BlOutNd"]], ad["NTwOuts"], ad["NumTwrNds"]) == (2, [2, 19], 1, 3)
    assert ad["TwrElev"] == [0.0, 43.8, 87.6]  # the nodes AeroDyn requires for TwOutNd, along the ElastoDyn tower
    written = deck_channels(tmp_path)
    assert "B1N2Fx" in written["AeroDyn"] and "B1N3Fx" not in written["AeroDyn"]  # 2 nodes: B1N1.., B1N2..
    assert "BldPitch2" in written["ElastoDyn"] and "RtAeroFyh" in written["AeroDyn"]
    assert read_deck(tmp_path / "kanewt.fst").case.outputs["channels"] == ["BldPitch2", "RtAeroFyh"]


def test_generated_spec_changes_round_trip(tmp_path: Path) -> None:
    """A spec other than the default (every numeric scalar and array scaled) survives the deck too."""
    spec = default_spec()
    blade = dataclasses.replace(spec.blade, AdjBlMs=1.1, BMassDen=spec.blade.BMassDen * 1.0123456789,
                                PitchAxis=spec.blade.PitchAxis + 0.0101)
    tower = dataclasses.replace(spec.tower, TMassDen=spec.tower.TMassDen * 0.987654321, TwrFADmp=(1.1, 1.2))
    spec = spec.replace(name="scaled NREL 5MW", blade=blade, tower=tower,
                        drivetrain=dataclasses.replace(spec.drivetrain, DTTorSpr=8.1e8 + 1 / 3),
                        aero=dataclasses.replace(spec.aero, TanInd=False, UseBlCm=False, IndToler=1e-9))
    assert_round_trip(spec, get_case("rated_steady").with_sim(tmax=1.0), tmp_path)


def test_servodyn_holds_the_initial_pitch(tmp_path: Path) -> None:
    """PCMode = 0: ServoDyn commands PitNeut (ServoDyn.f90, Pitch_CalcOutput), so PitNeut = BlPitch."""
    case = dataclasses.replace(get_case("rated_steady"), initial=Initial(BlPitch=7.25, RotSpeed=11.0))
    vt = read_fst_vt(write_deck(default_spec(), case, tmp_path))
    assert [vt["ServoDyn"][f"PitNeut({k})"] for k in (1, 2, 3)] == [7.25] * 3
    assert [vt["ElastoDyn"][f"BlPitch{k}"] for k in (1, 2, 3)] == [7.25] * 3
    assert vt["ServoDyn"]["PCMode"] == 0 and vt["ElastoDyn"]["PitchDOF"] is False


def test_reference_settings(tmp_path: Path) -> None:
    """The settings every OpenFAST reference uses (../shared/reference/openfast/README.md)."""
    case = get_case("rated_steady")
    vt = read_fst_vt(write_deck(default_spec(), case, tmp_path))
    fst, ed, ad, srv = vt["Fst"], vt["ElastoDyn"], vt["AeroDyn"], vt["ServoDyn"]
    assert (fst["ModCoupling"], fst["InterpOrder"], ed["Method"]) == (1, 1, 3)
    assert (fst["DT"], fst["DT_Out"], fst["TMax"]) == (0.005, 0.01, 100.0)
    assert (fst["Gravity"], fst["AirDens"], ad["AirDens"]) == (9.80665, 1.225, 1.225)
    assert (ad["Wake_Mod"], ad["BEM_Mod"], ad["Skew_Mod"], ad["SkewRedistr_Mod"], ad["DBEMT_Mod"],
            ad["UA_Mod"], ad["TwrPotent"], ad["TwrShadow"]) == (1, 1, 1, 1, 0, 0, 0, 0)
    assert (ad["TipLoss"], ad["HubLoss"], ad["TanInd"], ad["AIDrag"], ad["TIDrag"], ad["SkewMomCorr"],
            ad["AoA34"], ad["TwrAero"], ad["UseBlCm"]) == (True, True, True, False, False, False, False, False, True)
    assert ad["BlOutNd"] == ["3", "5", "7", "9", "11", "13", "15", "17", "18"]
    assert (srv["VSContrl"], srv["YCMode"], srv["YawSpr"], srv["YawDamp"]) == (1, 0, 9.02832e9, 1.916e7)
    assert vt["InflowWind"]["WindType"] == 1 and vt["InflowWind"]["RefHt"] == 90.0
    assert [float(z) for z in vt["InflowWind"]["WindVziList"]] == [90.0]


def written_channels(path: Path) -> list[str]:
    """The channel names of every OutList block of an input file (quoted names up to the END line)."""
    names: list[str] = []
    inside = False
    for line in path.read_text().splitlines():
        word = line.split()[0] if line.split() else ""
        if word.startswith("OutList"):
            inside = True
        elif inside and word.upper().startswith("END"):
            inside = False
        elif inside:
            names += re.findall(r'"([^"]+)"', line)
    return names


def deck_channels(folder: Path, root: str = "kanewt") -> dict[str, list[str]]:
    return {mod: written_channels(folder / f"{root}_{mod}.dat")
            for mod in ("ElastoDyn", "AeroDyn", "InflowWind", "ServoDyn")}


def test_outlist_holds_every_default_channel(tmp_path: Path) -> None:
    write_deck(default_spec(), get_case("rated_steady"), tmp_path)
    written = deck_channels(tmp_path)
    on = [ch for names in written.values() for ch in names]
    assert sorted(on) == sorted(DEFAULT_OUTLIST)
    assert "GenPwr" in written["ServoDyn"] and "B1N9Fy" in written["AeroDyn"] and "Wind1VelX" in written["InflowWind"]
    assert {f"Q_{s}" for s in ("B3F2", "GeAz", "TSS2")} | {f"QD_{s}" for s in ("B3F2", "DrTr")} <= set(on)
    # the references' 144 module channels (their .out adds the glue code's ConvIter ConvError NumUJac) and the
    # rates of blades 2 and 3
    assert len(DEFAULT_OUTLIST) == len(set(DEFAULT_OUTLIST)) == 144 + 6


def test_custom_outlist_and_bad_channel(tmp_path: Path) -> None:
    write_deck(default_spec(), get_case("rated_steady"), tmp_path / "a", outlist=["RotSpeed", "genpwr"])
    assert deck_channels(tmp_path / "a") == {"ElastoDyn": ["RotSpeed"], "AeroDyn": [], "InflowWind": [],
                                             "ServoDyn": ["GenPwr"]}
    with pytest.raises(KanewtError, match="'RotSped' is not an output of ElastoDyn"):
        write_deck(default_spec(), get_case("rated_steady"), tmp_path / "b", outlist=["RotSped"])


def test_bad_inputs_are_refused(tmp_path: Path) -> None:
    spec, case = default_spec(), get_case("rated_steady")
    with pytest.raises(KanewtError, match="blade_out_nodes .*1..19"):
        write_deck(spec, case, tmp_path / "a", blade_out_nodes=(3, 25))
    with pytest.raises(KanewtError, match="'Wind1VelQ' is not an output"):
        write_deck(spec, dataclasses.replace(case, outputs=dataclasses.replace(case.outputs, channels=("Wind1VelQ",))),
                   tmp_path / "e")
    with pytest.raises(KanewtError, match="root name 'a b'"):
        write_deck(spec, case, tmp_path / "b", root="a b")
    renamed = spec.replace(airfoils=[dataclasses.replace(spec.airfoils[0], name="../x"), *spec.airfoils[1:]])
    with pytest.raises(KanewtError, match="airfoil name '../x'"):
        write_deck(renamed, case, tmp_path / "c")
    broken = spec.replace(blade=dataclasses.replace(spec.blade, BMassDen=-spec.blade.BMassDen))
    with pytest.raises(SpecError, match="BMassDen"):
        write_deck(broken, case, tmp_path / "d")


def test_wind_file_and_dll_hooks(tmp_path: Path) -> None:
    """WindType 2/3 file paths and the Bladed-DLL controller fields given explicitly, as ServoDyn/InflowWind
    read them; kanewt's reader reads the decks back to file-wind and DLL cases."""
    write_case_files(tmp_path)
    spec, case = default_spec(), get_case("rated_steady")
    vt = read_fst_vt(write_deck(spec, case, tmp_path / "u", wind_file=WindFile("uniform", tmp_path / "wind/step.wnd")))
    ifw = vt["InflowWind"]
    assert ifw["WindType"] == 2 and Path(ifw["FileName_Uni"]) == tmp_path / "wind" / "step.wnd"
    assert (ifw["RefHt_Uni"], ifw["RefLength"]) == (90.0, 126.0)  # RefLength: the rotor diameter 2 TipRad
    dll = DllController(tmp_path / "lib" / "libctrl.so", tmp_path / "ctrl.in")
    fst = write_deck(spec, case, tmp_path / "t", wind_file=WindFile("turbsim", tmp_path / "box.bts"), dll=dll)
    vt = read_fst_vt(fst)
    assert vt["InflowWind"]["WindType"] == 3 and Path(vt["InflowWind"]["FileName_BTS"]).name == "box.bts"
    assert [float(z) for z in vt["InflowWind"]["WindVziList"]] == [90.0]  # Wind1Vel* at the TurbSim file's hub height
    srv = vt["ServoDyn"]
    assert (srv["PCMode"], srv["VSContrl"], srv["DLL_ProcName"]) == (5, 5, "DISCON")
    assert srv["DLL_DT"].strip('"') == "default"
    assert Path(srv["DLL_FileName"]) == tmp_path / "lib" / "libctrl.so"
    back = case_from_deck(read_deck(fst).case)
    assert (back.wind.type, back.wind.path, back.wind.speed) == ("turbsim", tmp_path / "box.bts", None)
    assert (back.control.dll, back.control.dll_input) == (str(tmp_path / "lib" / "libctrl.so"), tmp_path / "ctrl.in")


def test_never_is_after_the_run() -> None:
    assert never(100.0) == 9999.9 and never(5000.0) == 50000.0
    assert all(never(t) > t for t in (1e-3, 1.0, 1e4, 1e5)) and math.isfinite(never(1e5))


def test_overrides_hook_for_linearization(tmp_path: Path) -> None:
    lin = {"Fst": {"Linearize": True, "CalcSteady": True, "NLinTimes": 36, "TrimCase": 3}}
    vt = read_fst_vt(write_deck(default_spec(), get_case("rated_steady"), tmp_path / "a", overrides=lin))
    # (openfast_io 5.0.0 keeps these two flags as the strings it read)
    assert (str(vt["Fst"]["Linearize"]), str(vt["Fst"]["CalcSteady"]), vt["Fst"]["NLinTimes"]) == ("True", "True", 36)
    with pytest.raises(KanewtError, match="Fst has no variable.s. Linearise"):
        write_deck(default_spec(), get_case("rated_steady"), tmp_path / "b", overrides={"Fst": {"Linearise": 1}})
    with pytest.raises(KanewtError, match="no module 'HydroDyn'"):
        write_deck(default_spec(), get_case("rated_steady"), tmp_path / "c", overrides={"HydroDyn": {"x": 1}})
