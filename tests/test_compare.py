"""The comparison engine (harness/compare.py) and the tolerance file (harness/tolerances.py).

Signals are built from the OpenFAST reference itself or from closed-form sinusoids, so every expected
metric value is known analytically.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from harness.cli.verify import compare as compare_cmd
from harness.errors import CaseError
from harness.results import Result, write_outb
from harness.results.reference import load_reference
from harness.verify.compare import (
    CompareError,
    check_compatible,
    compare,
    format_table,
    window_metrics,
)
from harness.verify.golden import drift_outcomes, load_golden, write_golden
from harness.verify.tolerances import TolerancesError, load_tolerances, parse_tolerances, window_label

CASE = "free_decay_parked"


@pytest.fixture(scope="module")
def ref() -> Result:
    return load_reference(CASE)


def perturbed(ref: Result, channel: str, scale: float = 1.0, offset: float = 0.0) -> Result:
    """The reference with one channel changed to ``scale * x + offset``, tagged as a backend result."""
    chans = dict(ref.channels)
    chans[channel] = scale * ref[channel] + offset
    meta = {"backend": "kane_native", "case": CASE,
            "case_settings": {"name": CASE, "sim": {"tmax": float(ref.time[-1])}}, "spec_hash": "abc"}
    return Result(ref.time, chans, ref.units, meta)


def tolerance_doc(extra_checks: str = "") -> str:
    return f"""
format = "kanewt-tolerances-1"
[paper]
channels = ["OoPDefl1", "TTDspFA"]
[drift]
default = 1e-6
[case.{CASE}]
kind = "free_decay"
ci_tmax = 20.0
[[case.{CASE}.check]]
backends = ["kane_native"]
channels = ["OoPDefl1"]
metric = "nrmse"
tol = 0.01
window = "full"
[[case.{CASE}.check]]
backends = ["*"]
channels = ["Q_*"]
exclude = ["Q_GeAz", "Q_B2*"]
min_ref_range = 0.005
metric = "nrmse"
tol = 0.02
window = [10.0, 30.0]
{extra_checks}
"""


@pytest.fixture
def tol_file(tmp_path: Path) -> Path:
    p = tmp_path / "tol.toml"
    p.write_text(tolerance_doc())
    return p


# ----------------------------------------------------------------------------------------- metrics
def test_scaled_channel_gives_the_analytic_nrmse(ref: Result) -> None:
    # x = 1.01 r: e = 0.01 r, so NRMSE = 0.01 rms(r) / (max r - min r) over the whole record
    x = perturbed(ref, "OoPDefl1", scale=1.01)
    r = ref["OoPDefl1"]
    expected = 0.01 * math.sqrt(np.mean(r * r)) / np.ptp(r)
    m = window_metrics(x, ref, "OoPDefl1", 0.0, 60.0)
    assert m["nrmse"] == pytest.approx(expected, rel=1e-9)
    assert m["correlation"] == pytest.approx(1.0, abs=1e-12)
    assert m["mean_rel_error"] == pytest.approx(0.01, rel=1e-9)  # scaling changes the mean by 1 %


def test_offset_shows_as_mean_error_not_std_error(ref: Result) -> None:
    x = perturbed(ref, "TTDspFA", offset=0.002)
    m = window_metrics(x, ref, "TTDspFA", 20.0, 60.0)
    assert m["mean_error"] == pytest.approx(0.002, rel=1e-9)
    assert m["std_error"] == pytest.approx(0.0, abs=1e-12)
    assert m["max_abs_error"] == pytest.approx(0.002, rel=1e-9)
    assert m["t_start"] == pytest.approx(20.0) and m["t_end"] == pytest.approx(60.0)


def test_frequency_shift_and_damping_of_a_synthetic_decay() -> None:
    # ref: 0.5 Hz, zeta 2 %; result: 0.3 % higher frequency, zeta 2.5 %, same amplitude.
    t = np.arange(0.0, 60.0 + 1e-9, 0.01)

    def decay(f: float, zeta: float) -> np.ndarray:
        wn = 2 * math.pi * f
        return np.exp(-zeta * wn * t) * np.cos(wn * math.sqrt(1 - zeta**2) * t)

    ref = Result(t, {"TTDspFA": decay(0.5, 0.02)}, {"TTDspFA": "(m)"})
    res = Result(t, {"TTDspFA": decay(0.5015, 0.025)}, {"TTDspFA": "(m)"})
    m = window_metrics(res, ref, "TTDspFA", 0.0, 60.0, decay=True, psd=True)
    # the spectral peak of a decaying signal sits near f_d; its relative shift is close to 0.3 %
    assert m["dominant_peak_rel_error"] == pytest.approx(0.003, abs=3e-4)
    assert m["decay_freq_rel_error"] == pytest.approx(0.003, abs=2e-4)
    assert m["ref_decay_zeta"] == pytest.approx(0.02, rel=0.01)
    assert m["decay_zeta_error"] == pytest.approx(0.005, abs=2e-4)
    f, p = np.array(m["psd"]["f_hz"]), np.array(m["psd"]["ref_psd"])
    assert f[np.argmax(p)] == pytest.approx(0.5, abs=f[1] - f[0])  # Welch PSD peaks at the mode


def test_peaks_are_matched_in_a_band_not_by_rank() -> None:
    # Two nearly equal peaks whose rank differs between result and reference: matching by band keeps
    # the frequency error small while rank-by-rank comparison jumps to the other mode.
    t = np.arange(0.0, 40.0, 0.01)
    ref = Result(t, {"x": np.sin(2 * math.pi * 0.7 * t) + 0.98 * np.sin(2 * math.pi * 2.0 * t)}, {"x": "(m)"})
    res = Result(t, {"x": 0.98 * np.sin(2 * math.pi * 0.7 * t) + np.sin(2 * math.pi * 2.0 * t)}, {"x": "(m)"})
    m = window_metrics(res, ref, "x", 0.0, float(t[-1]))
    assert abs(m["dominant_peak_rel_error"]) < 1e-3
    assert abs(m["peak_freq_rel_error"]) > 1.0  # the naive dominant-vs-dominant error: 2.0 vs 0.7 Hz


# ------------------------------------------------------------------------------------- refusals
def test_differing_units_are_refused_with_both_units(ref: Result) -> None:
    units = dict(ref.units, NacYaw="(rad)")
    other = Result(ref.time, ref.channels, units, {"backend": "exudyn"})
    with pytest.raises(CompareError, match=r"units of NacYaw differ: \(rad\) in exudyn.*\(deg\)"):
        check_compatible([other, ref], ["NacYaw", "OoPDefl1"])


def test_missing_channels_are_refused_naming_them(ref: Result) -> None:
    short = ref.select(["OoPDefl1"])
    short.metadata["backend"] = "reduced"
    with pytest.raises(CompareError, match="reduced.*has no channel.*TTDspSS"):
        compare(short, ref, case=CASE, channels=["OoPDefl1", "TTDspSS"])


def test_non_overlapping_records_are_refused(ref: Result) -> None:
    late = Result(ref.time + 100.0, ref.channels, ref.units)
    with pytest.raises(CompareError, match="do not overlap"):
        check_compatible([late, ref], ["OoPDefl1"])


# -------------------------------------------------------------------------------------- checks
def test_checks_pass_fail_and_skip(ref: Result, tol_file: Path) -> None:
    tol = load_tolerances(tol_file)
    x = perturbed(ref, "OoPDefl1", scale=1.05)  # NRMSE about 1.3 % > 1 %
    comp = compare(x, ref, case=CASE, tolerances=tol)
    by = {(o.channel, o.metric): o for o in comp.checks}
    bad = by[("OoPDefl1", "nrmse")]
    assert bad.status == "fail" and bad.window == "0:60" and bad.value > 0.01
    assert "OoPDefl1 nrmse over 0:60" in bad.describe() and "tolerance <= 0.01" in bad.describe()
    q = {o.channel for o in comp.checks if o.channel.startswith("Q_")}
    # Q_* resolved against the reference: Q_GeAz and Q_B2* excluded, tiny ranges (Q_TFA2, Q_Yaw) dropped
    assert "Q_B1F1" in q and "Q_TFA1" in q
    assert not q & {"Q_GeAz", "Q_B2F1", "Q_TFA2", "Q_Yaw"}
    assert all(o.status == "pass" and o.window == "10:30" for o in comp.checks if o.channel.startswith("Q_"))
    # a 20 s record cannot hold the 10..30 s window: skipped with the reason
    short = compare(x.window(0, 20), ref, case=CASE, tolerances=tol)
    skipped = [o for o in short.checks if o.status == "skip"]
    assert skipped and all("outside the record [0, 20]" in o.note for o in skipped)
    assert "FAIL" in format_table(comp.outcomes)


def test_window_option_evaluates_only_matching_checks(ref: Result, tol_file: Path) -> None:
    tol = load_tolerances(tol_file)
    comp = compare(perturbed(ref, "OoPDefl1", 1.001), ref, case=CASE, tolerances=tol, window=(10.0, 30.0))
    assert comp.checks and {o.window for o in comp.checks} == {"10:30"}
    assert {o.window for o in comp.outcomes if o.status == "info"} == {"10:30"}
    with pytest.raises(CompareError, match="not inside"):
        compare(ref, ref, case=CASE, tolerances=tol, window=(50.0, 70.0))


def test_duplicate_tolerance_is_an_error(ref: Result, tmp_path: Path) -> None:
    dup = f"""[[case.{CASE}.check]]
backends = ["kane_native"]
channels = ["OoPDefl1"]
metric = "nrmse"
tol = 0.5
window = "full"
"""
    p = tmp_path / "dup.toml"
    p.write_text(tolerance_doc(dup))
    with pytest.raises(CompareError, match="two tolerances"):
        compare(perturbed(ref, "OoPDefl1"), ref, case=CASE, tolerances=load_tolerances(p))


@pytest.mark.parametrize("bad,message", [
    ('metric = "nrsme"', "unknown metric 'nrsme'"),
    ('min = 0.9', "exactly one of 'tol'"),
    ('window = [30.0, 10.0]', "0 <= t0 < t1"),
    ('colour = "red"', "unknown key"),
])
def test_malformed_checks_name_the_entry(bad: str, message: str) -> None:
    import tomllib

    check = f"""[[case.{CASE}.check]]
backends = ["kane_native"]
channels = ["OoPDefl1"]
metric = "nrmse"
tol = 0.5
window = "full"
"""
    key = bad.split(" = ")[0]
    lines = [line for line in check.splitlines() if not line.startswith(key + " ")] + [bad]
    doc = tomllib.loads(tolerance_doc("\n".join(lines)))
    with pytest.raises(TolerancesError, match=message) as err:
        parse_tolerances(doc, "t.toml")
    assert f"case.{CASE}.check[2]" in str(err.value)


def test_shipped_tolerances_hold_the_issue_numbers() -> None:
    """The issues' accuracy targets are ceilings: no shipped bound is looser than the number an issue set."""
    tol = load_tolerances()
    fd = tol.case("free_decay_parked")
    assert fd.kind == "free_decay" and fd.ci_tmax == 20.0

    def bound(case: str, backend: str, channel: str, metric: str, window: str = "full") -> float:
        ct = tol.case(case)
        hits = [c.bound for c in ct.checks_for(backend) if c.metric == metric and str(c.window) == window
                and channel in c.resolve_channels([channel], {channel: 1.0})]
        assert len(hits) == 1, (case, backend, channel, metric, window, hits)
        return hits[0]

    for case in ("free_decay_parked", "free_decay_spinning"):
        assert bound(case, "kane_native", "OoPDefl1", "nrmse") <= 0.02
        assert bound(case, "kane_native", "NacYaw", "nrmse") <= 0.05
        assert bound(case, "kane_native", "Q_B1F1", "nrmse") <= 0.02
        assert bound(case, "kane_native", "Q_B1F1", "dominant_peak_rel_error") <= 0.005
        assert bound(case, "exudyn", "TTDspSS", "nrmse") <= 0.03
        assert bound(case, "exudyn", "Q_TFA1", "dominant_peak_rel_error") <= 0.01
    assert bound("rated_steady", "kane_native", "TTDspFA", "nrmse", "20..100 s") <= 0.01
    assert bound("rated_steady", "kane_native", "NacYaw", "nrmse", "20..100 s") <= 0.03
    assert bound("rated_steady", "kane_native", "GenPwr", "mean_rel_error", "20..100 s") <= 0.01
    assert bound("rated_steady", "kane_native", "Q_DrTr", "nrmse") <= 0.03
    assert bound("rigid_rated_aero", "kane_native", "RtAeroCt", "mean_rel_error", "last 5 s") <= 0.005
    assert tol.openfast_seconds_per_simulated_second("rated_steady") == pytest.approx(0.27)
    assert tol.openfast_seconds_per_simulated_second("free_decay_parked") == pytest.approx(8.0 / 60.0)


# --------------------------------------------------------------------------------------- golden
def test_golden_drift_gate(ref: Result, tol_file: Path, tmp_path: Path) -> None:
    tol = load_tolerances(tol_file)
    gold = tmp_path / "golden"
    x = perturbed(ref, "OoPDefl1", scale=1.001)
    comp = compare(x, ref, case=CASE, tolerances=tol)
    assert isinstance(drift_outcomes(comp, x, tol, gold), str)  # nothing stored yet: a reason, not a gate
    write_golden(comp, gold)
    doc = load_golden("kane_native", CASE, gold)
    assert "tmax=60" in doc["variants"]
    same = drift_outcomes(comp, x, tol, gold)
    assert same and all(o.status == "pass" for o in same)
    # a 1e-5 relative change of one channel moves its NRMSE by ~3e-6 > 1e-6: caught although the
    # reference tolerance (1 %) is far away
    y = perturbed(ref, "OoPDefl1", scale=1.00101)
    drifted = drift_outcomes(compare(y, ref, case=CASE, tolerances=tol), y, tol, gold)
    bad = [o for o in drifted if o.status == "fail"]
    assert [(o.channel, o.metric) for o in bad] == [("OoPDefl1", "drift:nrmse")]
    assert "--write-golden" in bad[0].note
    # golden values of a 60 s record do not gate a 20 s record
    assert "tmax = 20" in drift_outcomes(compare(x.window(0, 20), ref, case=CASE, tolerances=tol),
                                         perturbed(ref.window(0, 20), "OoPDefl1"), tol, gold)


# ------------------------------------------------------------------------------------------ CLI
def test_cli_compare_exit_codes_and_json(ref: Result, tol_file: Path, tmp_path: Path) -> None:
    good = write_outb(perturbed(ref, "OoPDefl1", scale=1.001), tmp_path / "good.outb")
    bad = write_outb(perturbed(ref, "OoPDefl1", scale=1.2), tmp_path / "bad.outb")
    runner = CliRunner()
    out = tmp_path / "c.json"
    r = runner.invoke(compare_cmd, [str(good), "--case", CASE, "--tolerances", str(tol_file), "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert "OoPDefl1" in r.output and "PASS" in r.output
    doc = json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert doc["counts"]["fail"] == 0 and doc["counts"]["pass"] > 0
    r = runner.invoke(compare_cmd, [str(bad), "--case", CASE, "--tolerances", str(tol_file), "--json", str(out)])
    assert r.exit_code == 1
    line = next(x for x in r.output.splitlines() if "FAIL" in x)
    assert line.split()[:3] == ["kane_native", "OoPDefl1", "nrmse"] and "<= 0.01" in line


def test_cli_compare_refuses_a_result_of_another_case(ref: Result, tmp_path: Path) -> None:
    path = write_outb(perturbed(ref, "OoPDefl1"), tmp_path / "x.outb")
    r = CliRunner().invoke(compare_cmd, [str(path), "--case", "rated_steady", "--json", str(tmp_path / "j")])
    assert r.exit_code != 0 and "not rated_steady" in str(r.exception)


# Floors of the tolerance file for cross-platform noise (stated in reference/tolerances.toml).
# max_abs_error is used only for Wind1VelX (m/s): the .out's float32 print precision up to 32 m/s.
TOLERANCE_FLOORS = {"nrmse": 1e-5, "mean_rel_error": 2.5e-7, "dominant_peak_rel_error": 1e-5, "max_abs_error": 1.5e-6}


def test_accuracy_bounds_are_at_most_five_times_the_measured_error() -> None:
    """Every accuracy bound is at most 5x the largest value its check measured in the stored golden runs
    (over its channels, cases and record lengths), or the stated floor: a real loss of accuracy fails."""
    from harness.results.library import load_reference as find_reference
    from harness.run.inputs import case_inputs

    tol = load_tolerances()
    worst: dict[str, float] = {}
    checks = {}
    for case, ct in tol.cases.items():
        spec, case_obj = case_inputs(case, tol)
        try:
            ref = find_reference(case, spec, case_obj.to_dict())
            names, ranges = ref.names, {c: float(np.ptp(ref[c])) for c in ref.names}
        except CaseError:  # a declared case whose reference is in ../shared only: the golden's channels
            golden_names = {k.split("|")[0] for b in {b for c in ct.checks for b in c.backends}
                            for v in (load_golden(b, case) or {"variants": {}})["variants"].values()
                            for k in v["values"]}
            names, ranges = sorted(golden_names), dict.fromkeys(golden_names, math.inf)
        for chk in ct.checks:
            checks[chk.origin] = chk
            for backend in chk.backends:
                golden = load_golden(backend, case)
                assert golden is not None, f"no golden metrics for {backend} on {case}"
                for variant in golden["variants"].values():
                    window = chk.window.resolve(0.0, variant["tmax"])
                    if isinstance(window, str):
                        continue
                    label = window_label(*window)
                    for ch in chk.resolve_channels(names, ranges):
                        value = variant["values"].get(f"{ch}|{chk.metric}|{label}")
                        if value is not None:
                            worst[chk.origin] = max(worst.get(chk.origin, 0.0), abs(value))
    assert set(worst) == set(checks), sorted(set(checks) - set(worst))
    for origin, chk in checks.items():
        allowed = max(5.0 * worst[origin], TOLERANCE_FLOORS[chk.metric])
        assert chk.bound <= allowed * (1 + 1e-12), (origin, chk.bound, worst[origin])

