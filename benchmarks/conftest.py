"""pytest-benchmark configuration of ``benchmarks/``: machine information stored with every run.

``kanewt bench`` (harness/bench.py) runs this folder with ``--benchmark-enable --benchmark-json``; the JSON's
``machine_info`` gets, besides pytest-benchmark's own fields, the CPU model, the usable core count, the
load average when the run started (the machine's 2 cores are shared, so a busy machine explains slow
medians), total memory, the versions of kanewt, numpy, scipy, numba, exudyn and casadi, and the kanewt git
commit.

Conventions for benchmark authors (read by harness/bench.py):
``benchmark.extra_info["ratio_group"] = "rhs"`` puts benchmarks measured in the same run into one comparison
group and ``benchmark.extra_info["baseline"] = True`` marks its denominator (ratio = median / baseline
median, e.g. numpy kernel vs fast kernel); ``extra_info["case"]`` and ``extra_info["simulated_s"]`` on a full
simulation give the ratio to OpenFAST's stored wall time per simulated second.
"""

from __future__ import annotations

import importlib.metadata
import os
from pathlib import Path
from typing import Any

import pytest

#: Simulated time (s) of the full-run benchmarks (``kanewt bench --tmax`` sets it).
DEFAULT_TMAX = 10.0
#: Timed rounds of each full run.
DEFAULT_ROUNDS = 3


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform

    return platform.processor() or "unknown"


def _mem_total_gb() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2**20, 2)
    except (OSError, ValueError, IndexError):
        pass
    return None


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def pytest_benchmark_update_machine_info(config: pytest.Config, machine_info: dict[str, Any]) -> None:
    """Add kanewt's machine and software information to the benchmark JSON."""
    from harness.run.runner import git_commit

    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 0
    machine_info.update({
        "kanewt_cpu_model": _cpu_model(),
        "kanewt_cores": cores,
        "kanewt_loadavg": [round(x, 2) for x in os.getloadavg()] if hasattr(os, "getloadavg") else None,
        "kanewt_mem_total_gb": _mem_total_gb(),
        "kanewt_version": _version("kanewt"),
        "kanewt_git_commit": git_commit(),
        "kanewt_bench_tmax_s": bench_tmax_value(),
        "kanewt_versions": {d: _version(d) for d in ("numpy", "scipy", "numba", "exudyn", "casadi", "pin",
                                                     "pytest-benchmark")},
        "kanewt_thread_env": {v: os.environ.get(v) for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                                              "NUMBA_NUM_THREADS")},
    })


def bench_tmax_value() -> float:
    """``$KANEWT_BENCH_TMAX`` (s) or :data:`DEFAULT_TMAX`."""
    raw = os.environ.get("KANEWT_BENCH_TMAX")
    return float(raw) if raw else DEFAULT_TMAX


@pytest.fixture(scope="session")
def bench_tmax() -> float:
    """Simulated time of the full-run benchmarks (s)."""
    return bench_tmax_value()


@pytest.fixture(scope="session")
def bench_rounds() -> int:
    """Timed rounds per full run (``$KANEWT_BENCH_ROUNDS``, default 3)."""
    return int(os.environ.get("KANEWT_BENCH_ROUNDS", DEFAULT_ROUNDS))
