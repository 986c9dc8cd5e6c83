"""``kanewt bench --suite`` (harness/run/bench_suite.py): ratios from a pytest-benchmark JSON, regressions against
the previous run, and one real (short) run of the suite that stores its JSON with the machine information.

Timings are never asserted here: the documents are synthetic, or only their structure is checked.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from harness.cli.bench import bench as bench_cmd
from harness.run.bench_suite import compare_runs, run_suite, summarise


def bench_doc(medians: dict[str, float], extra: dict[str, dict] | None = None) -> dict:
    extra = extra or {}
    return {"machine_info": {"node": "x"}, "datetime": "2026-01-01T00:00:00",
            "benchmarks": [{"name": n, "fullname": f"benchmarks/test_x.py::{n}", "group": None,
                            "stats": {"median": m, "min": 0.9 * m, "rounds": 5}, "extra_info": extra.get(n, {})}
                           for n, m in medians.items()]}


def test_ratios_to_the_in_run_baseline_and_to_openfast() -> None:
    doc = bench_doc({"numpy_rhs": 1e-3, "fast_rhs": 2.5e-5, "run_parked": 4.0, "run_rated": 30.0, "other": 1.0},
                    {"numpy_rhs": {"ratio_group": "rhs", "baseline": True}, "fast_rhs": {"ratio_group": "rhs"},
                     "run_parked": {"case": "free_decay_parked", "simulated_s": 10.0},
                     "run_rated": {"case": "rated_steady", "simulated_s": 100.0},
                     "other": {"ratio_group": "no-baseline"}})
    rows = {r.name: r for r in summarise(doc)}
    assert rows["fast_rhs"].baseline_ratio == pytest.approx(0.025)
    assert rows["numpy_rhs"].baseline and rows["numpy_rhs"].baseline_ratio == pytest.approx(1.0)
    assert rows["other"].baseline_ratio is None
    # OpenFAST: 8.0 s per 60 s simulated (parked), 27 s per 100 s (rated)
    assert rows["run_parked"].openfast_ratio == pytest.approx((4.0 / 10.0) / (8.0 / 60.0))
    assert rows["run_rated"].openfast_ratio == pytest.approx((30.0 / 100.0) / 0.27)
    assert rows["other"].openfast_ratio is None


def test_regressions_above_ten_percent_are_flagged() -> None:
    old = bench_doc({"a": 1.0, "b": 1.0, "c": 1.0, "gone": 1.0})
    new = bench_doc({"a": 1.05, "b": 1.2, "c": 0.5, "added": 1.0})
    changes, gone, added = compare_runs(old, new)
    flags = {c.fullname.rsplit("::", 1)[1]: (round(c.change, 6), c.regression) for c in changes}
    assert flags == {"a": (0.05, False), "b": (0.2, True), "c": (-0.5, False)}
    assert gone == ["benchmarks/test_x.py::gone"] and added == ["benchmarks/test_x.py::added"]


def test_bench_compare_command_exit_code(tmp_path: Path) -> None:
    (tmp_path / "bench-20260101T000000Z.json").write_text(json.dumps(bench_doc({"a": 1.0, "b": 2.0})))
    (tmp_path / "bench-20260102T000000Z.json").write_text(json.dumps(bench_doc({"a": 1.02, "b": 2.5})))
    r = CliRunner().invoke(bench_cmd, ["--suite", "--no-run", "--compare", "--out-dir", str(tmp_path)])
    assert r.exit_code == 1, r.output
    assert "REGRESSION" in next(line for line in r.output.splitlines() if line.startswith("benchmarks/test_x.py::b"))
    r = CliRunner().invoke(bench_cmd, ["--suite", "--no-run", "--compare", "--threshold", "0.3",
                                       "--out-dir", str(tmp_path)])
    assert r.exit_code == 0, r.output


def test_a_short_run_of_the_suite_stores_json_with_machine_info(tmp_path: Path,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("KANEWT_BENCH_ROUNDS", "1")
    # The suite is a pytest session of its own: under pytest-xdist (make test) the worker's PYTEST_XDIST_*
    # variables would make pytest-benchmark take it for an xdist worker and disable the benchmarks.
    for var in [v for v in os.environ if v.startswith("PYTEST_XDIST_")]:
        monkeypatch.delenv(var)
    code, path = run_suite(tmp_path, select="test_full_run and kane_native and free_decay_parked", tmax=0.5)
    assert code == 0 and path.is_file()
    doc = json.loads(path.read_text())
    info = doc["machine_info"]
    assert info["kanewt_cores"] >= 1 and info["kanewt_bench_tmax_s"] == 0.5
    assert {"numpy", "numba", "exudyn"} <= set(info["kanewt_versions"])
    (b,) = doc["benchmarks"]
    assert b["extra_info"] == {"backend": "kane_native", "case": "free_decay_parked", "simulated_s": 0.5,
                               "ratio_group": "full_run:free_decay_parked", "baseline": True}
    (row,) = summarise(doc)
    assert row.openfast_ratio is not None and row.openfast_ratio > 0
