"""Cost of reading an OpenFAST text output (harness/results/out.py).

``read_out`` of the shared ``rated_steady.out`` reference: 10,001 samples x 147 channels, 100 s at 0.01 s, the
largest uncompressed record kanewt reads. Run with ``pytest benchmarks/test_bench_results_io.py
--benchmark-enable``.
"""

from __future__ import annotations

import pytest

from harness.paths import SHARED_DIR
from harness.results.out import read_out

pytestmark = [pytest.mark.benchmark]

OUT = SHARED_DIR / "reference" / "openfast" / "rated_steady" / "rated_steady.out"


def test_bench_read_out_rated_steady(benchmark) -> None:
    if not OUT.is_file():
        pytest.skip(f"reference output not found at {OUT}")
    result = benchmark(read_out, OUT)
    assert result.matrix().shape == (10001, 147)
