"""The report's runtime section (harness/report/runtime.py): a ratio to OpenFAST only from a ``kanewt bench``
result of this machine that ran OpenFAST on the case; otherwise the stored OpenFAST wall time with its
source and no ratio. The documents are synthetic; no timing is measured.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from harness.report.runtime import runtime_html, runtime_md, same_machine_bench
from harness.run.bench_results import SCHEMA, save_result
from harness.run.machine import machine_fingerprint, machine_info
from harness.verify.tolerances import load_tolerances

CASE = "rated_steady"
#: The report's own run: 30 s wall for 100 s simulated (0.3 s per simulated s).
RUNS = [{"backend": "kane_native", "wall_time_s": 30.0, "tmax": 100.0}]
#: What dividing by the stored 27 s OpenFAST figure would print (0.3 / 0.27 and 0.27 / 0.3).
STORED_RATIOS = ("1.111", "0.9</td>")


def result(fingerprint: str, medians: dict[str, float], created: str = "2026-12-17T01:00:00+00:00"
           ) -> dict[str, Any]:
    of = medians.get("openfast")
    rows = [{"case": CASE, "backend": b, "tmax_s": 100.0, "walls_s": [m], "median_s": m, "min_s": m, "max_s": m,
             "spread_s": 0.0, "sim_per_wall": 100.0 / m, "openfast_speedup": None if of is None else of / m}
            for b, m in medians.items()]
    return {"schema": SCHEMA, "created": created, "git_commit": "abc1234",
            "machine": {"hostname": "h", "cpu_model": "Test CPU", "usable_cores": 2}, "fingerprint": fingerprint,
            "software": {}, "load_average": {"before": [0.5, 0.5, 0.5], "after": [0.7, 0.6, 0.5]},
            "settings": {"warmup": "10 steps untimed"},
            "openfast": {"measured": of is not None, "reason": None if of else "no OpenFAST executable found"},
            "rows": rows, "skipped": [], "cold": []}


@pytest.fixture
def here() -> str:
    return machine_fingerprint(machine_info())


def test_without_a_same_machine_measurement_no_ratio_is_shown(tmp_path: Path) -> None:
    tol = load_tolerances()
    html = runtime_html(CASE, RUNS, tol, tmp_path / "bench")
    assert "Stored OpenFAST wall time (not measured here): 27 s for 100 s simulated" in html
    assert tol.openfast_source is not None and "2026-12-15" in tol.openfast_source
    assert "2026-12-15" in html and "shared reference runs" in html
    assert "x faster than OpenFAST" not in html and "ratio to OpenFAST" not in html
    assert not any(s in html for s in STORED_RATIOS)
    assert '<td class="num">0.3</td>' in html  # the run's wall per simulated second is still shown
    md = "\n".join(runtime_md(CASE, RUNS, tol, tmp_path / "bench"))
    assert "No ratio is shown" in md and "faster" not in md


def test_a_measurement_of_another_machine_gives_no_ratio(tmp_path: Path, here: str) -> None:
    save_result(result("f" * 16 if here != "f" * 16 else "e" * 16, {"kane_native": 10.0, "openfast": 80.0}),
                tmp_path)
    assert same_machine_bench(tmp_path, CASE) is None
    html = runtime_html(CASE, RUNS, load_tolerances(), tmp_path)
    assert "x faster than OpenFAST" not in html and '<td class="num">8</td>' not in html
    assert "not yet measured on this machine" in html


def test_the_same_machine_side_by_side_ratio_is_shown(tmp_path: Path, here: str) -> None:
    save_result(result(here, {"kane_native": 10.0, "openfast": 80.0, "exudyn": 40.0}), tmp_path)
    save_result(result(here, {"kane_native": 99.0}, created="2026-12-17T00:00:00+00:00"), tmp_path)  # older
    html = runtime_html(CASE, RUNS, load_tolerances(), tmp_path)
    assert "Side by side on this machine" in html and "20261217T010000Z.json" in html
    assert '<td>kane_native</td><td class="num">100</td><td class="num">1</td><td class="num">10</td>' \
           '<td class="num">0</td><td class="num">8</td>' in html  # 80 s / 10 s
    assert '<td>exudyn</td><td class="num">100</td><td class="num">1</td><td class="num">40</td>' \
           '<td class="num">0</td><td class="num">2</td>' in html  # 80 s / 40 s
    assert "Stored OpenFAST wall time" not in html and not any(s in html for s in STORED_RATIOS)
    md = "\n".join(runtime_md(CASE, RUNS, load_tolerances(), tmp_path))
    assert "| kane_native | 100 | 1 | 10 | 0 | 8 | 10 |" in md


def test_a_same_machine_run_without_openfast_has_no_ratio(tmp_path: Path, here: str) -> None:
    save_result(result(here, {"kane_native": 10.0}), tmp_path)
    html = runtime_html(CASE, RUNS, load_tolerances(), tmp_path)
    assert "OpenFAST did not run this case in that result (no OpenFAST executable found): no ratio" in html
    assert "Stored OpenFAST wall time (not measured here)" in html
    assert '<td class="num">10</td><td class="num">0</td><td>-</td>' in html  # the ratio cell is empty


def test_the_stored_figure_source_must_be_text() -> None:
    import tomllib

    from harness.verify.tolerances import TolerancesError, default_tolerance_path, parse_tolerances

    doc = tomllib.loads(default_tolerance_path().read_text(encoding="utf-8"))
    doc["openfast"]["source"] = 27
    with pytest.raises(TolerancesError, match=r"t.toml: openfast.source: must be a non-empty string, found 27"):
        parse_tolerances(doc, "t.toml")
    del doc["openfast"]["source"]
    assert parse_tolerances(doc, "t.toml").openfast_source is None
