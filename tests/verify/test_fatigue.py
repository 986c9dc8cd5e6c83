"""Damage-equivalent loads (harness/verify/fatigue.py): rainflow counts against an independent four-point
counter, DELs of signals whose cycles are known, the 1 Hz equivalent-cycle convention, and the DEL block and
``del_rel_error`` check of the comparison engine."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from harness.paths import SHARED_DIR
from harness.results import Result
from harness.verify.compare import compare
from harness.verify.fatigue import (
    DEL_CHANNELS,
    damage_equivalent_load,
    del_metrics,
    del_table,
    equivalent_cycles,
    rainflow_cycles,
)
from harness.verify.tolerances import METRICS, parse_tolerances

REL = 1e-12  # rounding of sums of ~100 powers


# ------------------------------------------------------------------ an independent rainflow counter
def _reversals(x: np.ndarray) -> list[float]:
    """Turning points of ``x`` (first and last sample included, plateaus merged)."""
    pts = [float(x[0])]
    for v in map(float, x[1:]):
        if v == pts[-1]:
            continue
        if len(pts) >= 2 and (pts[-1] - pts[-2]) * (v - pts[-1]) > 0:
            pts[-1] = v  # still rising (or falling): move the extreme
        else:
            pts.append(v)
    return pts


def four_point_cycles(x: np.ndarray) -> tuple[list[float], list[float]]:
    """Four-point rainflow (Amzallag et al., Int. J. Fatigue 16, 1994): full-cycle ranges and the residue's
    half-cycle ranges. Of four consecutive turning points, the inner range closes a cycle when it is not
    larger than either outer range; what stays on the stack is counted as half cycles."""
    stack: list[float] = []
    full: list[float] = []
    for p in _reversals(x):
        stack.append(p)
        while len(stack) >= 4:
            a, b, c, d = stack[-4:]
            inner = abs(c - b)
            if inner <= abs(b - a) and inner <= abs(d - c):
                full.append(inner)
                del stack[-3:-1]
            else:
                break
    return full, [abs(q - p) for p, q in zip(stack[:-1], stack[1:], strict=True)]


def _multiset(ranges: list[float] | np.ndarray, counts: list[float] | np.ndarray) -> Counter:
    return Counter((round(float(r), 9), float(c)) for r, c in zip(ranges, counts, strict=True) if r > 0)


def test_rainflow_counts_equal_an_independent_four_point_counter() -> None:
    rng = np.random.default_rng(20260101)
    for _ in range(200):
        x = rng.normal(size=int(rng.integers(2, 400))) * rng.uniform(0.1, 1e4)
        ranges, counts = rainflow_cycles(x)
        full, half = four_point_cycles(x)
        assert _multiset(ranges, counts) == _multiset(full + half, [1.0] * len(full) + [0.5] * len(half))
        assert set(counts.tolist()) <= {0.5, 1.0}


def test_rainflow_damage_equals_four_point_damage_with_ties() -> None:
    # equal ranges (rounded data): ASTM may count two half cycles where the four-point method counts one
    # full cycle; the damage sum_i n_i S_i^m is the same
    rng = np.random.default_rng(7)
    for _ in range(200):
        x = np.round(rng.normal(size=int(rng.integers(3, 300))), 1)
        ranges, counts = rainflow_cycles(x)
        full, half = four_point_cycles(x)
        for m in (4.0, 10.0):
            ours = float(np.sum(counts * ranges**m))
            theirs = sum(r**m for r in full) + 0.5 * sum(r**m for r in half)
            assert ours == pytest.approx(theirs, rel=REL)


# ------------------------------------------------------------------ DELs of known signals
@pytest.mark.parametrize("m", [4.0, 10.0])
def test_cosine_gives_its_range_scaled_by_the_cycle_ratio(m: float) -> None:
    a, f, n, per = 3.7, 0.5, 40, 64  # amplitude, Hz, periods, samples per period
    t = np.arange(n * per + 1) / (per * f)
    x = a * np.cos(2 * np.pi * f * t)
    neq = equivalent_cycles(t[-1] - t[0])
    assert neq == pytest.approx(n / f, rel=1e-14)  # 1 Hz equivalent cycles over the record
    assert damage_equivalent_load(x, m, neq) == pytest.approx(2 * a * (n / neq) ** (1 / m), rel=REL)
    assert damage_equivalent_load(x, m, n) == pytest.approx(2 * a, rel=REL)  # N_eq = n: the range itself


@pytest.mark.parametrize("m", [4.0, 10.0])
def test_sine_from_zero_has_two_half_range_half_cycles(m: float) -> None:
    # 0, A, -A, ..., A, -A, 0: (2n - 1) half cycles of range 2A and two of range A
    a, n, per = 2.0, 25, 40
    x = a * np.sin(2 * np.pi * np.arange(n * per + 1) / per)
    x[np.abs(x) < 1e-12] = 0.0
    ranges, counts = rainflow_cycles(x)
    assert float(np.sum(counts)) == pytest.approx(n + 0.5, abs=1e-12)
    damage = (n - 0.5) * (2 * a) ** m + a**m
    assert damage_equivalent_load(x, m, 10.0) == pytest.approx((damage / 10.0) ** (1 / m), rel=1e-9)


def test_sum_of_two_sines_counts_the_combined_range() -> None:
    # A1 cos(w t) + A2 cos(k w t) with k odd: both peak together at t = 0 and both are -1 at half periods, so
    # rainflow closes n1 cycles of range 2 (A1 + A2); the small cycles in between have ranges below 2 A2
    a1, a2, f1, k, n1, per = 1.0, 0.2, 0.1, 31, 10, 31 * 40
    t = np.arange(n1 * per + 1) / (per * f1)
    x = a1 * np.cos(2 * np.pi * f1 * t) + a2 * np.cos(2 * np.pi * k * f1 * t)
    neq = equivalent_cycles(t[-1])
    big = n1 * (2 * (a1 + a2)) ** 10
    # m = 10: the (k - 1) n1 small cycles add at most ((2 A2) / (2 (A1 + A2)))^10 (k - 1) = 2e-7 of the damage
    assert damage_equivalent_load(x, 10.0, neq) == pytest.approx((big / neq) ** 0.1, rel=1e-7)
    lo = (n1 * (2 * (a1 + a2)) ** 4 / neq) ** 0.25
    hi = ((n1 * (2 * (a1 + a2)) ** 4 + (k - 1) * n1 * (2 * a2) ** 4) / neq) ** 0.25
    d4 = damage_equivalent_load(x, 4.0, neq)
    assert lo < d4 < hi
    # the large cycles are not those of the big sine alone: 2 (A1 + A2) and not 2 A1
    assert damage_equivalent_load(x, 10.0, neq) > 1.19 * damage_equivalent_load(a1 * np.cos(2 * np.pi * f1 * t),
                                                                                  10.0, neq)


def test_del_is_independent_of_the_mean_and_linear_in_the_amplitude() -> None:
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(size=3000))
    for m in (4.0, 10.0):
        d = damage_equivalent_load(x, m, 30.0)
        assert d > 0
        assert damage_equivalent_load(x + 1.0e4, m, 30.0) == pytest.approx(d, rel=1e-9)
        assert damage_equivalent_load(-2.5 * x, m, 30.0) == pytest.approx(2.5 * d, rel=1e-12)
        assert damage_equivalent_load(x, m, 60.0) == pytest.approx(d * 0.5 ** (1 / m), rel=1e-12)
    assert damage_equivalent_load(np.full(50, 3.0), 4.0, 1.0) == 0.0  # no cycles


def test_del_metrics_reports_a_channel_without_exponent() -> None:
    t = np.linspace(0.0, 10.0, 101)
    m = del_metrics(np.sin(t), np.sin(t), t, "OoPDefl1")
    assert math.isnan(m["del_rel_error"]) and "no Wöhler exponent for OoPDefl1" in m["del_note"]
    m = del_metrics(1.1 * np.sin(t), np.sin(t), t, "TwrBsMyt")
    assert m["wohler_m"] == 4.0 and m["n_eq"] == pytest.approx(10.0)
    assert m["del_rel_error"] == pytest.approx(0.1, rel=1e-12)


# ------------------------------------------------------------------ the comparison engine
def _loads_result(scale: dict[str, float], backend: str, tmax: float = 60.0) -> Result:
    """A synthetic record: tower loads at 0.3 Hz, blade loads at 0.2 Hz, plus a paper channel."""
    t = np.arange(0.0, tmax + 1e-9, 0.01)
    rng = np.random.default_rng(11)
    noise = np.cumsum(rng.normal(size=t.size)) * 2.0
    base = {"TwrBsMxt": 3000 + 800 * np.sin(2 * np.pi * 0.3 * t) + noise,
            "TwrBsMyt": 20000 + 5000 * np.sin(2 * np.pi * 0.31 * t) + 3 * noise,
            "RootMyc1": 8000 + 2000 * np.cos(2 * np.pi * 0.2 * t) + noise,
            "OoPDefl1": 4 + np.sin(2 * np.pi * 0.2 * t)}
    chans = {c: (v - v.mean()) * scale.get(c, 1.0) + v.mean() for c, v in base.items()}
    units = {c: "(m)" if c == "OoPDefl1" else "(kN-m)" for c in chans}
    return Result(t, chans, units, {"backend": backend, "case": "synthetic"})


def test_comparison_holds_the_del_table_and_gates_del_rel_error() -> None:
    ref = _loads_result({}, "openfast")
    res = _loads_result({"TwrBsMyt": 1.05}, "kane_native")
    doc = {"format": "kanewt-tolerances-1", "paper": {"channels": ["OoPDefl1"]},
           "case": {"synthetic": {"kind": "turbulent", "check": [
               {"backends": ["*"], "channels": ["TwrBsMxt", "TwrBsMyt"], "metric": "del_rel_error",
                "tol": 0.01, "window": "full"},
               {"backends": ["*"], "channels": ["OoPDefl1"], "metric": "del_rel_error", "tol": 0.01,
                "window": [0.0, 20.0]}]}}}
    tol = parse_tolerances(doc, "test.toml")
    assert "del_rel_error" in METRICS and tol.case("synthetic").kind == "turbulent"
    comp = compare(res, ref, case="synthetic", tolerances=tol)
    rows = {r["channel"]: r for r in comp.fatigue}
    assert list(rows) == [c for c in DEL_CHANNELS if c in ref.channels]  # RootMyc1 too, OoPDefl1 not
    assert rows["TwrBsMyt"]["del_rel_error"] == pytest.approx(0.05, rel=1e-9)  # DEL is linear in amplitude
    assert rows["TwrBsMxt"]["del_rel_error"] == 0.0 and rows["RootMyc1"]["wohler_m"] == 10.0
    assert rows["TwrBsMyt"]["n_eq"] == pytest.approx(60.0)
    status = {(o.channel, o.metric): o for o in comp.checks}
    assert status[("TwrBsMxt", "del_rel_error")].status == "pass"
    assert status[("TwrBsMyt", "del_rel_error")].status == "fail"
    bad = status[("OoPDefl1", "del_rel_error")]
    assert bad.status == "fail" and "no Wöhler exponent" in bad.note
    info = [o for o in comp.outcomes if o.status == "info" and o.metric == "del_rel_error"]
    assert {o.channel for o in info} == set(rows)
    assert comp.to_dict()["fatigue"] == comp.fatigue


# ------------------------------------------------------------------ on the OpenFAST references
SHARED = SHARED_DIR / "reference" / "openfast"


@pytest.mark.parametrize("case", ["turb_8ms_vs", "turb_16ms_rosco"])
def test_del_table_of_the_turbulent_references(case: str) -> None:
    out = SHARED / case / f"{case}.out.gz"
    if not out.is_file():
        pytest.skip(f"shared reference not found at {out}")
    from harness.results.out import read_out

    ref = read_out(out)
    rows = del_table(ref, ref)
    assert [r["channel"] for r in rows] == list(DEL_CHANNELS)  # OpenFAST writes all seven
    for r in rows:
        assert r["del_rel_error"] == 0.0 and r["n_eq"] == pytest.approx(100.0) and r["units"] == "(kN-m)"
        # a DEL lies between the smallest and the largest counted range scaled by the cycle ratio
        ranges, counts = rainflow_cycles(ref[r["channel"]])
        total = float(np.sum(counts))
        m = r["wohler_m"]
        assert ranges.min() * (total / 100.0) ** (1 / m) <= r["ref_del"] <= ranges.max() * (total / 100.0) ** (1 / m)
    scaled = Result(ref.time, {**ref.channels, "RootMyc1": 0.97 * (ref["RootMyc1"] - 5.0)}, ref.units, {})
    by = {r["channel"]: r for r in del_table(scaled, ref)}
    assert by["RootMyc1"]["del_rel_error"] == pytest.approx(-0.03, rel=1e-9)
    assert by["TwrBsMyt"]["del_rel_error"] == 0.0
