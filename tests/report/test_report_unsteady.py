"""Report sections of the turbulent, controller and wind-step cases (harness/report/unsteady.py), built from
the OpenFAST references themselves (``../shared/reference/openfast/<case>/``) against an exact and a
perturbed copy: the PSD rows and the 1P/3P frequency, the DEL table and the error a perturbation makes, the
controller rows of the ROSCO cases and the step window of the uniform-wind case."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from test_report import check_page

from harness.paths import SHARED_DIR
from harness.report import Entry, build_case_report
from harness.report.unsteady import (
    CONTROLLER_CHANNELS,
    case_features,
    rotor_frequency_hz,
    step_window,
)
from harness.results import Result
from harness.verify.fatigue import DEL_CHANNELS
from harness.verify.tolerances import load_tolerances

SHARED = SHARED_DIR / "reference" / "openfast"
#: Perturbation of the "exudyn" copy: fluctuations about the mean scaled by these factors.
SCALE = {"TwrBsMyt": 1.08, "RootMyc1": 0.95, "BldPitch1": 1.1, "GenPwr": 1.02}

_cache: dict[str, tuple[Result, dict]] = {}


def shared_case(case: str) -> tuple[Result, dict]:
    """The OpenFAST output and case.json of a shared reference case (skip when ../shared is absent)."""
    if case not in _cache:
        out = SHARED / case / f"{case}.out.gz"
        if not out.is_file():
            pytest.skip(f"shared reference not found at {out}")
        from harness.results.out import read_out

        ref = read_out(out)
        ref.metadata.update({"backend": "openfast", "case": case})
        _cache[case] = (ref, json.loads((SHARED / case / "case.json").read_text()))
    return _cache[case]


def copy_of(ref: Result, settings: dict, backend: str, scale: dict[str, float]) -> Result:
    chans = {n: (v - v.mean()) * scale[n] + v.mean() if n in scale else v for n, v in ref.channels.items()}
    return Result(ref.time, chans, ref.units, {"backend": backend, "case": settings["name"], "wall_time_s": 90.0,
                                               "case_settings": settings})


def build(case: str, tmp_path: Path) -> tuple[str, dict, object]:
    ref, settings = shared_case(case)
    entries = [Entry("kane_native", copy_of(ref, settings, "kane_native", {})),
               Entry("exudyn", copy_of(ref, settings, "exudyn", SCALE))]
    rep = build_case_report(case, entries, tmp_path, ref=ref, golden_folder=tmp_path / "no-golden")
    page = check_page(rep.index)
    doc = json.loads((tmp_path / case / "metrics.json").read_text())
    return rep.index.read_text(), doc, page


def fatigue_rows(doc: dict) -> dict[tuple[str, str], dict]:
    return {(c["backend"], r["channel"]): r for c in doc["compare"]["comparisons"] for r in c["fatigue"]}


def alts(html: str) -> list[str]:
    return re.findall(r'alt="([^"]*)"', html)


def test_turbulent_case_shows_psds_and_the_del_table(tmp_path: Path) -> None:
    html, doc, page = build("turb_8ms_vs", tmp_path)
    paper = load_tolerances().paper_channels
    # one PSD row per paper channel (no amplitude spectra), no controller rows: the simple VS law
    assert [a for a in alts(html) if "time history" in a] == [f"{c} time history and PSD" for c in paper]
    assert "amplitude spectrum" not in html and "fig-BldPitch1" not in page.ids
    ref, _ = shared_case("turb_8ms_vs")
    f1p = float(np.mean(ref["RotSpeed"])) / 60.0
    assert 0.12 < f1p < 0.2  # 8 m/s, region 2: about 9.5 rpm
    assert f"1P = {f1p:.3g} Hz" in html
    assert "resolution 0.0488 Hz" in html  # 2048-sample segments of the 10,001 samples at 0.01 s
    assert {"fatigue", "metrics"} <= page.ids and "step" not in page.ids
    rows = fatigue_rows(doc)
    assert {ch for b, ch in rows if b == "kane_native"} == set(DEL_CHANNELS)
    for ch in DEL_CHANNELS:
        assert rows[("kane_native", ch)]["del_rel_error"] == 0.0
    # the DEL is linear in the fluctuation about the mean: +8 % tower fore-aft, -5 % flap moment
    assert rows[("exudyn", "TwrBsMyt")]["del_rel_error"] == pytest.approx(0.08, rel=1e-6)
    assert rows[("exudyn", "RootMyc1")]["del_rel_error"] == pytest.approx(-0.05, rel=1e-6)
    assert rows[("exudyn", "TwrBsMxt")]["del_rel_error"] == 0.0
    assert rows[("exudyn", "TwrBsMyt")]["wohler_m"] == 4 and rows[("exudyn", "RootMyc1")]["wohler_m"] == 10
    table = html[html.index('id="fatigue"'):]
    table = table[: table.index("</table>")]
    assert "<td>exudyn</td><td>TwrBsMyt</td>" in table and '<td class="num">0.08</td>' in table
    md = (tmp_path / "turb_8ms_vs" / "summary.md").read_text()
    assert "## Damage-equivalent loads" in md and "| exudyn | TwrBsMyt | 4 |" in md
    # Wind1VelX joins the informational metrics of a case with a wind file
    info = doc["compare"]["comparisons"][0]["metrics"]
    assert all("Wind1VelX" in chans for chans in info.values())


def test_rosco_case_shows_the_controller_channels(tmp_path: Path) -> None:
    html, doc, page = build("rosco_16ms", tmp_path)
    assert {f"fig-{c}" for c in CONTROLLER_CHANNELS} <= page.ids
    # steady wind: DFT amplitude spectra, as for the paper's cases
    assert "BldPitch1 time history and spectrum" in alts(html) and "Welch PSD" not in html
    assert "fatigue" in page.ids and "step" not in page.ids
    comp = next(c for c in doc["compare"]["comparisons"] if c["backend"] == "exudyn")
    pitch = next(iter(comp["metrics"].values()))["BldPitch1"]
    assert pitch["nrmse"] > 0 and pitch["units"] == "(deg)"
    ref, _ = shared_case("rosco_16ms")
    # region 3: ROSCO pitches to hold rated power, 5 MW electrical (GenPwr in kW) over the last 50 s
    late = ref.window(50.0, 100.0)
    assert np.mean(late["BldPitch1"]) > 8.0 and np.mean(late["GenPwr"]) == pytest.approx(5000.0, rel=0.02)


def test_wind_step_case_shows_the_step_response(tmp_path: Path) -> None:
    ref, _ = shared_case("rosco_step")
    assert step_window(ref) == (30.0, 70.0)  # the 10 -> 16 m/s ramp over 40-40.5 s
    html, doc, page = build("rosco_step", tmp_path)
    assert {"step", "fatigue", "fig-GenTq"} <= page.ids
    assert "wind step response" in alts(html) and "30-70 s" in html
    table = html[html.index('id="step"'):]
    table = table[: table.index("</table>")]
    rows = re.findall(r"<tr[^>]*>(.*?)</tr>", table)
    by = {tuple(re.findall(r"<td>([^<]*)</td>", r)[:2]): re.findall(r'<td class="num">([^<]*)</td>', r)
          for r in rows[1:]}
    # the exact copy has no error, the perturbed pitch overshoots: max - max ref > 0, NRMSE > 0
    assert by[("kane_native", "BldPitch1")][2] == "0" and by[("kane_native", "BldPitch1")][5] == "0"
    assert float(by[("exudyn", "BldPitch1")][2]) > 0 and float(by[("exudyn", "BldPitch1")][5]) > 0
    assert by[("exudyn", "Wind1VelX")][5] == "0"


def test_turbulent_rosco_case_has_both(tmp_path: Path) -> None:
    html, doc, page = build("turb_16ms_rosco", tmp_path)
    assert "GenTq time history and PSD" in alts(html) and "fig-BldPitch1" in page.ids
    rows = fatigue_rows(doc)
    assert rows[("exudyn", "TwrBsMyt")]["del_rel_error"] == pytest.approx(0.08, rel=1e-6)


def test_case_features_follow_wind_control_and_kind() -> None:
    f = case_features("operating", {"wind": {"type": "turbsim"}, "control": {"VSContrl": 1}})
    assert f.turbulent and not f.dll_control and f.shows_fatigue
    f = case_features("turbulent", {"wind": {"speed": 16.0}})
    assert f.turbulent and f.wind_type == "steady"
    f = case_features("operating", {"wind": {"type": "uniform"}, "control": {"VSContrl": 5, "PCMode": 5}})
    assert f.uniform_wind and f.dll_control and not f.turbulent
    assert f.info_channels(["OoPDefl1"]) == ["OoPDefl1", "Wind1VelX", *CONTROLLER_CHANNELS]
    f = case_features("free_decay", None)
    assert not (f.turbulent or f.dll_control or f.shows_fatigue)
    f = case_features("operating", {"control": {"VSContrl": 5, "PCMode": 0}})
    assert not f.dll_control and not f.shows_fatigue


def test_rotor_frequency_and_step_window_on_synthetic_records() -> None:
    t = np.arange(0.0, 60.0 + 1e-9, 0.01)
    wind = np.where(t < 25.0, 8.0, 12.0)
    r = Result(t, {"RotSpeed": np.full(t.size, 12.0), "Wind1VelX": wind}, {"RotSpeed": "(rpm)",
                                                                         "Wind1VelX": "(m/s)"}, {})
    assert rotor_frequency_hz(r, (0.0, 60.0)) == pytest.approx(0.2)
    assert step_window(r) == (15.0, 55.0)
    calm = Result(t, {"Wind1VelX": 8.0 + 0.1 * np.sin(t)}, {"Wind1VelX": "(m/s)"}, {})
    assert step_window(calm) is None
