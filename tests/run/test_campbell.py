"""``kanewt campbell`` and its parts: rotor-speed parsing, the structural case, the backend-neutral driver, the
comparison with OpenFAST, the JSON output and the report's Campbell figure and table."""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np
import pytest

from harness.errors import CaseError, KanewtError
from harness.run.campbell import SCHEMA, campbell_case, parse_rpms, run_campbell
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.verify.campbell import ReferenceMode, ReferencePoint, compare_modes, compare_run, reference_points

CASE = "free_decay_parked"


def kanewt(argv: list[str]) -> int:
    """``kanewt ARGV`` in process (``harness.cli.main``): the exit code."""
    from harness.cli import main

    return main(argv)


def test_parse_rpms() -> None:
    assert parse_rpms("0:12.1:7") == pytest.approx([0.0, 12.1 / 6, 12.1 / 3, 6.05, 12.1 * 2 / 3, 12.1 * 5 / 6, 12.1])
    assert parse_rpms("0:12.1:7")[-1] == 12.1
    assert parse_rpms("6") == [6.0] and parse_rpms("0, 6,12.1") == [0.0, 6.0, 12.1] and parse_rpms("3:9:1") == [3.0]
    for bad, why in (("0:12", "start:stop:count"), ("a:b:3", "start:stop:count"), ("0:12:0", "at least 1"),
                     ("-1:5:3", ">= 0"), ("6,6", "repeated"), ("", "start:stop:count"), ("1e400", "finite")):
        with pytest.raises(CaseError, match=why):
            parse_rpms(bad)


def test_campbell_case_is_the_structural_operating_case() -> None:
    base = get_case("rated_steady")
    c = campbell_case(base, 9.0)
    assert not c.aero_enabled and c.dofs["GenDOF"] is False and c.vscontrl == 0
    assert c.initial.RotSpeed == 9.0 and c.initial.Azimuth == base.initial.Azimuth
    assert (c.initial.OoPDefl, c.initial.IPDefl, c.initial.TTDspFA, c.initial.TTDspSS) == (0.0, 0.0, 0.0, 0.0)
    assert {k: v for k, v in c.dofs.items() if k != "GenDOF"} == {k: v for k, v in base.dofs.items() if k != "GenDOF"}
    with pytest.raises(CaseError, match=">= 0 rpm"):
        campbell_case(base, -3.0)


def test_cli_bad_input_exits_2_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    for argv, text in ((["campbell", "--case", CASE, "--rpm", "0:12"], "start:stop:count"),
                       (["campbell", "--case", CASE, "--rpm", "6", "--azimuths", "0"], "--azimuths"),
                       (["campbell", "--backend", "reduced", "--case", CASE, "--rpm", "6"], "Campbell"),
                       (["campbell", "--case", "no_such_case", "--rpm", "6"], "no_such_case")):
        assert kanewt(argv) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("kanewt: error:") and "\n" not in err and text in err, (argv, err)


def test_cli_table_json_and_comparison(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "campbell.json"
    assert kanewt(["campbell", "--case", CASE, "--rpm", "0,6", "--azimuths", "36", "--json", str(out),
                   "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "F1 BW" in text and "0 rpm" in text and "6 rpm vs" in text and "PASS" in text
    doc = json.loads(out.read_text())
    assert doc["schema"] == SCHEMA and doc["backend"] == "kane_native" and doc["rotor_speed_rpm"] == [0.0, 6.0]
    by_name = {m["name"]: m for m in doc["modes_by_name"]}
    assert len(by_name) == 15 and by_name["TFA1"]["natural_frequency_hz"][1] == pytest.approx(0.3242, abs=1e-4)
    assert all(len(m["damping_ratio"]) == 2 for m in doc["modes_by_name"])
    assert {t["name"] for t in doc["tracks"]} >= {"TSS1", "TFA1", "Yaw"}
    assert [c["rotor_speed_rpm"] for c in doc["comparison"]] == [0.0, 6.0]
    assert all(c["passed"] for c in doc["comparison"])


def test_driver_refuses_a_backend_without_the_capability() -> None:
    with pytest.raises(KanewtError, match="cannot compute a Campbell diagram"):
        run_campbell("reduced", default_spec(), get_case(CASE), [6.0])


def test_comparison_pairs_by_frequency_without_names_and_holds_the_targets() -> None:
    from harness.physics.modal.campbell import CampbellMode

    def mode(name: str, f: float, z: float) -> CampbellMode:
        return CampbellMode(name, name, complex(-z * 2 * math.pi * f, 2 * math.pi * f), f, f, z, {name: 1.0}, {}, {})

    modes = [mode("A", 1.0, 0.01), mode("B", 1.02, 0.02), mode("C", 4.0, 0.2)]
    ref = ReferencePoint(6.0, (ReferenceMode(None, 1.019, 0.0205), ReferenceMode(None, 1.005, 0.0101),
                               ReferenceMode(None, 3.5, 0.05)), "test")
    rows = compare_modes(modes, ref)
    assert [r.name for r in rows] == ["B", "A", "C"]               # nearest in ln f, each mode once
    assert rows[0].within and rows[1].within and not rows[2].checked   # above 3 Hz: not held to the target
    bad = ReferencePoint(6.0, (ReferenceMode("A", 1.02, 0.01),), "test")
    assert not compare_modes(modes, bad)[0].within                  # 2 % off in frequency


def test_stored_references_are_found_only_for_the_same_turbine_and_case() -> None:
    refs = reference_points(default_spec(), get_case(CASE), [0.0, 6.0, 7.5], 36)
    assert set(refs) == {0.0, 6.0} and refs[6.0].source.endswith("openfast_6rpm.json")
    pitched = get_case(CASE)
    pitched.initial.BlPitch = 5.0
    assert reference_points(default_spec(), pitched, [6.0], 36) == {}


@pytest.fixture(scope="module")
def run6():
    return run_campbell("kane_native", default_spec(), get_case(CASE), [0.0, 6.0], 12)


def test_report_figure_and_table(run6) -> None:
    from harness.report.campbell import campbell_figure, campbell_html

    refs = reference_points(default_spec(), get_case(CASE), run6.rpms, 36)
    png = base64.b64decode(campbell_figure([run6], refs))
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    html = campbell_html([run6.to_json()], refs)
    assert html.startswith("<figure>") and html.count("<tr") == 1 + 15 + 15     # header, kane_native, OpenFAST
    assert "OpenFAST (reference)" in html and "kane_native" in html and "0.3242" in html
    with pytest.raises(KanewtError, match="schema"):
        campbell_html([{"schema": "other"}])
    assert len(compare_run(run6, refs)) == 2


def test_by_name_series_match_the_mode_sets(run6) -> None:
    series = {s.name: s for s in run6.by_name()}
    for i, modes in enumerate(run6.modes):
        for m in modes:
            assert series[m.name].natural_frequency_hz[i] == m.natural_frequency_hz
    assert np.all(np.isfinite(series["Yaw"].damping_ratio))
