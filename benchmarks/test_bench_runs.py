"""Full simulations per registered backend: wall time of ``harness.run.runner.run_backend`` on a case.

Each (backend, case) is first run for 10 time steps untimed (JIT compilation, caches, and a probe: a backend
that cannot run the case yet is skipped with the reason), then timed ``bench_rounds`` times over
``bench_tmax`` simulated seconds. ``extra_info`` carries the case and simulated time (ratio to OpenFAST's
stored wall time) and the ratio group ``full_run:<case>`` with kane_native as the in-run baseline.
"""

from __future__ import annotations

import pytest

from harness.run.registry import available_backends
from harness.run.runner import run_backend
from harness.run.store import classify_exception
from harness.spec import default_spec
from harness.spec.cases import get_case

BACKENDS = sorted(available_backends())
#: The two cases with stored OpenFAST wall times (reference/tolerances.toml [openfast]).
CASES = ("free_decay_parked", "rated_steady")
BASELINE = "kane_native"


@pytest.mark.benchmark(group="full_run")
@pytest.mark.parametrize("case_name", CASES)
@pytest.mark.parametrize("backend", BACKENDS)
def test_full_run(benchmark, backend: str, case_name: str, bench_tmax: float, bench_rounds: int) -> None:
    spec = default_spec()
    base = get_case(case_name)
    case = base.with_sim(tmax=bench_tmax)
    try:
        run_backend(backend, spec, base.with_sim(tmax=10 * base.sim.dt))
    except Exception as exc:  # noqa: BLE001 - classify: not implemented yet -> skip, else a real failure
        status, message = classify_exception(exc)
        if status == "unsupported":
            pytest.skip(f"{backend} cannot run {case_name} yet: {message}")
        raise
    result = benchmark.pedantic(run_backend, args=(backend, spec, case), rounds=bench_rounds, iterations=1)
    benchmark.extra_info.update({"backend": backend, "case": case_name, "simulated_s": bench_tmax,
                                 "ratio_group": f"full_run:{case_name}", "baseline": backend == BASELINE})
    assert result.time[-1] == pytest.approx(bench_tmax, abs=case.sim.dt_out)
