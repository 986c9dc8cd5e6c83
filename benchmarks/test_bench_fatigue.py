"""Cost of the damage-equivalent loads of one comparison (harness/verify/fatigue.py).

``del_table`` of the OpenFAST ``turb_8ms_vs`` record against itself: 7 channels (tower base, blade root,
shaft), 10,001 samples each, rainflow counting of both records (14 counts). Grouped with one rainflow count
of a single channel (``ratio_group = "fatigue"``, the single count as baseline). Run with
``pytest benchmarks/test_bench_fatigue.py --benchmark-enable``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.results import Result
from harness.verify.fatigue import DEL_CHANNELS, del_table, rainflow_cycles

pytestmark = [pytest.mark.benchmark]

OUT = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "openfast" / "turb_8ms_vs" / \
    "turb_8ms_vs.out.gz"


@pytest.fixture(scope="module")
def record() -> Result:
    if not OUT.is_file():
        pytest.skip(f"reference output not found at {OUT}")
    from harness.results.out import read_out

    return read_out(OUT).select(DEL_CHANNELS)


def test_bench_rainflow_one_channel(benchmark, record: Result) -> None:
    benchmark.extra_info.update({"ratio_group": "fatigue", "baseline": True})
    ranges, counts = benchmark(rainflow_cycles, record["TwrBsMyt"])
    assert ranges.size == counts.size > 50


def test_bench_del_table(benchmark, record: Result) -> None:
    benchmark.extra_info.update({"ratio_group": "fatigue"})
    rows = benchmark(del_table, record, record)
    assert len(rows) == len(DEL_CHANNELS) and all(r["del_rel_error"] == 0.0 for r in rows)
