"""Wall time of the Exudyn backend on full-length cases, both blade variants, kane_native in the same run.

Cases: ``rated_steady`` (100 s, aerodynamics and generator control) and ``free_decay_parked`` (60 s), the two
with stored OpenFAST wall times (27 s and 8.0 s, ``reference/tolerances.toml [openfast]``). Each benchmark is
``harness.run.runner.run_backend`` (model build, integration, outputs), timed once per round after an untimed
probe of a few steps (imports, numba caches). ``extra_info``: ``ratio_group = "exudyn:<case>"`` with
kane_native as ``baseline`` (ratio = median / kane_native median), ``case`` and ``simulated_s`` (ratio to
OpenFAST). ``$KANEWT_EXUDYN_BENCH_TMAX`` shortens the records (default: the full case),
``$KANEWT_BENCH_ROUNDS`` sets the rounds (default 1 here: a full rated run of the beam variant takes minutes).

Run: ``nice -n 10 pytest benchmarks/test_bench_exudyn.py --benchmark-enable -q``.
"""

from __future__ import annotations

import os

import pytest

from harness.run.registry import available_backends
from harness.run.runner import run_backend
from harness.spec import default_spec
from harness.spec.cases import get_case

pytest.importorskip("exudyn")

CASES = ("rated_steady", "free_decay_parked")
#: (label, backend, options)
VARIANTS = (("exudyn_modal", "exudyn", {}), ("exudyn_beam", "exudyn", {"blades": "beam"}),
            ("kane_native", "kane_native", {}))


def _tmax(case_name: str) -> float:
    raw = os.environ.get("KANEWT_EXUDYN_BENCH_TMAX")
    return float(raw) if raw else get_case(case_name).sim.tmax


def _rounds() -> int:
    return int(os.environ.get("KANEWT_BENCH_ROUNDS", "1"))


@pytest.mark.benchmark(group="exudyn_full")
@pytest.mark.parametrize("case_name", CASES)
@pytest.mark.parametrize(("label", "backend", "options"), VARIANTS, ids=[v[0] for v in VARIANTS])
def test_bench_exudyn_full(benchmark, case_name: str, label: str, backend: str, options: dict) -> None:
    if backend not in available_backends():
        pytest.skip(f"backend {backend} is not registered")
    spec = default_spec()
    base = get_case(case_name)
    tmax = _tmax(case_name)
    run_backend(backend, spec, base.with_sim(tmax=10 * base.sim.dt), extra=options)   # untimed probe
    case = base.with_sim(tmax=tmax)
    result = benchmark.pedantic(run_backend, args=(backend, spec, case), kwargs={"extra": options},
                                rounds=_rounds(), iterations=1)
    benchmark.extra_info.update({"backend": label, "case": case_name, "simulated_s": tmax,
                                 "ratio_group": f"exudyn:{case_name}", "baseline": label == "kane_native"})
    assert result.time[-1] == pytest.approx(tmax, abs=case.sim.dt_out)
