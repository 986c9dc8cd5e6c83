"""Load cases (harness.spec.cases): defaults, errors naming the key, TOML/JSON files, the built-in cases."""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest

from harness.deck.reader import read_deck
from harness.errors import CaseError
from harness.spec.cases import (
    builtin_case_names,
    case_from_deck,
    case_from_dict,
    get_case,
    read_case,
)
from harness.spec.dofs import DOF_FLAGS

# The defaults documented in harness/spec/cases.py (and README), written out independently of the code.
DOCUMENTED_DEFAULTS: dict[str, Any] = {
    "wind": {"type": "steady", "speed": 11.4, "shear_exp": 0.0, "direction_deg": 0.0, "ref_height": None},
    "aero": {"enabled": True},
    "dofs": dict.fromkeys(DOF_FLAGS, True),
    "initial": {"OoPDefl": 0.0, "IPDefl": 0.0, "TTDspFA": 0.0, "TTDspSS": 0.0, "BlPitch": 0.0, "Azimuth": 0.0,
                "NacYaw": 0.0, "RotSpeed": 12.1},
    "control": {"VSContrl": 1, "PCMode": 0},
    "sim": {"tmax": 100.0, "dt": 0.005, "dt_out": 0.01},
    "gravity": 9.80665,
    "outputs": {"blade_nodes": [], "tower_nodes": [], "channels": []},
}
#: What the built-in case files add to the shared case.json files, which predate these keys: the output nodes
#: of the references (AeroDyn BlOutNd of rated_steady's deck) and, with wind, the references' RefHt.
BUILTIN_ADDITIONS: dict[str, Any] = {"outputs": {"blade_nodes": [3, 5, 7, 9, 11, 13, 15, 17, 18]}}


def with_defaults(doc: dict[str, Any]) -> dict[str, Any]:
    """``doc`` over the documented defaults, every key explicit (the form of ``Case.to_dict``)."""
    full = copy.deepcopy(DOCUMENTED_DEFAULTS)
    for key, value in doc.items():
        if isinstance(value, dict):
            full[key].update(value)
        else:
            full[key] = value
    return full


def test_defaults_are_the_documented_ones() -> None:
    case = case_from_dict({"name": "only a name"})
    assert case.to_dict() == with_defaults({"name": "only a name"})
    assert DOF_FLAGS == ("FlapDOF1", "FlapDOF2", "EdgeDOF", "DrTrDOF", "GenDOF", "YawDOF", "TwFADOF1",
                         "TwFADOF2", "TwSSDOF1", "TwSSDOF2")
    assert case.n_steps == 20000


def test_builtin_names() -> None:
    assert builtin_case_names() == ["free_decay_parked", "free_decay_spinning", "rated_steady",
                                    "rigid_rated_aero"]


def test_builtin_equals_shared_case_json(shared_dir: Path, reference_case: str) -> None:
    """Built-in case == shared/reference/openfast/<case>/case.json, including every defaulted key."""
    doc = json.loads((shared_dir / "reference" / "openfast" / reference_case / "case.json").read_text())
    doc.update(copy.deepcopy(BUILTIN_ADDITIONS))
    if "wind" in doc:
        doc["wind"]["ref_height"] = 90.0
    builtin = get_case(reference_case)
    assert builtin == case_from_dict(doc, "case.json")
    assert builtin.to_dict() == with_defaults(doc)


def test_rated_steady_deck_gives_rated_steady(nrel5mw_fst: Path) -> None:
    case = case_from_deck(read_deck(nrel5mw_fst).case)
    assert dataclasses.replace(case, name="rated_steady") == get_case("rated_steady")


def test_to_dict_round_trip() -> None:
    for name in builtin_case_names():
        case = get_case(name)
        assert case_from_dict(case.to_dict()) == case


def test_with_sim_changes_only_sim() -> None:
    case = get_case("rated_steady")
    short = case.with_sim(tmax=2.0)
    assert short.sim.tmax == 2.0 and short.sim.dt == case.sim.dt and short.n_steps == 400
    assert dataclasses.replace(short, sim=case.sim) == case
    assert case.sim.tmax == 100.0


# --------------------------------------------------------------------------------------------- errors
@pytest.mark.parametrize(("doc", "key"), [
    ({"name": "x", "turbulence": 0.1}, "turbulence"),
    ({"name": "x", "wind": {"speeed": 11.4}}, "wind.speeed"),
    ({"name": "x", "dofs": {"PitchDOF": True}}, "dofs.PitchDOF"),
    ({"name": "x", "initial": {"RotSpeed": 12.1, "GenSpeed": 1173.7}}, "initial.GenSpeed"),
    ({"name": "x", "sim": {"t_max": 10}}, "sim.t_max"),
    ({"name": "x", "control": {"PCmode": 0}}, "control.PCmode"),
    ({"name": "x", "outputs": {"BlOutNd": [1]}}, "outputs.BlOutNd"),
])
def test_unknown_key_is_named(doc: dict[str, Any], key: str) -> None:
    with pytest.raises(CaseError, match=rf"unknown key\(s\) {key}; allowed: "):
        case_from_dict(doc, "my.toml")


@pytest.mark.parametrize(("doc", "key", "value"), [
    ({"wind": {"speed": -1.0}}, "wind.speed", -1.0),
    ({"wind": {"speed": 100}}, "wind.speed", 100),
    ({"wind": {"shear_exp": 3.0}}, "wind.shear_exp", 3.0),
    ({"initial": {"RotSpeed": 40.0}}, "initial.RotSpeed", 40.0),
    ({"initial": {"BlPitch": 120.0}}, "initial.BlPitch", 120.0),
    ({"initial": {"OoPDefl": -25.0}}, "initial.OoPDefl", -25.0),
    ({"sim": {"dt": 0.5}}, "sim.dt", 0.5),
    ({"sim": {"tmax": 0.0}}, "sim.tmax", 0.0),
    ({"gravity": 100.0}, "gravity", 100.0),
])
def test_out_of_range_is_named(doc: dict[str, Any], key: str, value: float) -> None:
    with pytest.raises(CaseError, match=rf"my\.toml: '{key}' = {value!r} is out of range \["):
        case_from_dict({"name": "x", **doc}, "my.toml")


@pytest.mark.parametrize(("doc", "message"), [
    ({"wind": {"speed": "fast"}}, r"'wind\.speed' must be a finite number, found 'fast'"),
    ({"wind": {"speed": True}}, r"'wind\.speed' must be a finite number, found True"),
    ({"wind": {"speed": float("nan")}}, r"'wind\.speed' must be a finite number, found nan"),
    ({"dofs": {"GenDOF": 0}}, r"'dofs\.GenDOF' must be true or false, found 0"),
    ({"aero": {"enabled": "yes"}}, r"'aero\.enabled' must be true or false, found 'yes'"),
    ({"control": {"VSContrl": 2}}, r"'control\.VSContrl' must be 0 or 1 or 5 \(0 no generator torque, .*found 2"),
    ({"control": {"VSContrl": True}}, r"'control\.VSContrl' must be 0 or 1 or 5 .*, found True"),
    ({"control": {"PCMode": 3}}, r"'control\.PCMode' must be 0 or 5 \(0 pitch held, 5 Bladed-style DLL\), found 3"),
    ({"wind": 11.4}, r"'wind' must be a table, found 11\.4"),
    ({"sim": {"dt": 0.005, "dt_out": 0.0125}}, r"'sim\.dt_out' \(0\.0125\) must be a positive multiple of "
                                               r"'sim\.dt' \(0\.005\)"),
    ({"sim": {"dt": 0.01, "dt_out": 0.005}}, r"'sim\.dt_out' \(0\.005\) must be a positive multiple"),
    ({"sim": {"tmax": 10.001, "dt": 0.005}}, r"'sim\.tmax' \(10\.001\) must be a multiple of 'sim\.dt'"),
])
def test_bad_value_is_named(doc: dict[str, Any], message: str) -> None:
    with pytest.raises(CaseError, match=message):
        case_from_dict({"name": "x", **doc}, "my.toml")


@pytest.mark.parametrize("doc", [{}, {"name": ""}, {"name": 3}])
def test_name_is_required(doc: dict[str, Any]) -> None:
    with pytest.raises(CaseError, match=r"'name' must be a non-empty string"):
        case_from_dict(doc)


def test_dt_out_equal_to_dt_and_multiples_pass() -> None:
    assert case_from_dict({"name": "x", "sim": {"dt": 0.005, "dt_out": 0.005}}).sim.dt_out == 0.005
    assert case_from_dict({"name": "x", "sim": {"tmax": 0.3, "dt": 0.001, "dt_out": 0.003}}).n_steps == 300


# ---------------------------------------------------------------------------------------------- files
TOML = """\
name = "gusty"
gravity = 9.81

[wind]
speed = 18.0
shear_exp = 0.2

[dofs]
YawDOF = false

[initial]
BlPitch = 15.0
RotSpeed = 12.1

[sim]
tmax = 20
dt = 0.004
dt_out = 0.02
"""


def test_toml_and_json_files_agree(tmp_path: Path) -> None:
    toml_path = tmp_path / "gusty.toml"
    toml_path.write_text(TOML)
    json_path = tmp_path / "gusty.json"
    doc = {"name": "gusty", "gravity": 9.81, "wind": {"speed": 18.0, "shear_exp": 0.2},
           "dofs": {"YawDOF": False}, "initial": {"BlPitch": 15.0, "RotSpeed": 12.1},
           "sim": {"tmax": 20, "dt": 0.004, "dt_out": 0.02}}
    json_path.write_text(json.dumps(doc))
    a, b = read_case(toml_path), get_case(str(json_path))
    assert a == b
    assert (a.wind.speed, a.wind.shear_exp, a.gravity, a.initial.BlPitch) == (18.0, 0.2, 9.81, 15.0)
    assert a.dofs["YawDOF"] is False and sum(a.dofs.values()) == 9
    assert a.n_steps == 5000


def test_file_errors_name_the_file(tmp_path: Path) -> None:
    bad_json = tmp_path / "bad.json"
    bad_json.write_text('{"name": "x",\n "wind": {"speed": 11.4,}}')
    with pytest.raises(CaseError, match=rf"{bad_json}:2: not valid JSON"):
        read_case(bad_json)
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text('name = "x"\n[wind\nspeed = 3\n')
    with pytest.raises(CaseError, match=rf"{bad_toml}: not valid TOML"):
        read_case(bad_toml)
    unknown = tmp_path / "unknown.toml"
    unknown.write_text('name = "x"\n[wind]\nspeed = 3\ngust = 5\n')
    with pytest.raises(CaseError, match=rf"{unknown}: unknown key\(s\) wind\.gust"):
        read_case(unknown)
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]")
    with pytest.raises(CaseError, match="a case must be a table/object"):
        read_case(listed)
    with pytest.raises(CaseError, match="case file not found"):
        read_case(tmp_path / "missing.toml")
    yaml = tmp_path / "case.yaml"
    yaml.write_text("name: x\n")
    with pytest.raises(CaseError, match=r"must end in \.toml or \.json"):
        read_case(yaml)


def test_unknown_case_name_lists_the_builtins() -> None:
    msg = (r"unknown case 'rated_stedy': not a built-in case \(free_decay_parked, free_decay_spinning, "
           r"rated_steady, rigid_rated_aero\)")
    with pytest.raises(CaseError, match=msg):
        get_case("rated_stedy")
