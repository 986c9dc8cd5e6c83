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

import numpy as np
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


#: Simulated time (s) of the short coupled runs below (100 steps of 5 ms).
STEP_RUN_S = 0.5


def _assembled_rated(aero_kernel: str):  # noqa: ANN202 - (model, loads)
    """rated_steady's Exudyn model, assembled at its initial state, and its per-step loads."""
    from backends.exudyn.coupling import StepLoads
    from backends.exudyn.outputs import StructureSensors
    from backends.exudyn.simulate import build, parse_options

    spec, case = default_spec(), get_case("rated_steady")
    model = build(spec, case, parse_options({"aero_kernel": aero_kernel}))
    loads = StepLoads.create(model, spec, case, compiled=aero_kernel == "compiled")
    StructureSensors.add(model)
    model.blades.add_sensors()
    model.mbs.Assemble()
    return model, loads


@pytest.mark.benchmark(group="exudyn_step")
@pytest.mark.parametrize("aero_kernel", ["compiled", "numpy"])
def test_bench_exudyn_step_loads(benchmark, aero_kernel: str) -> None:
    """The Python work of one coupled step of rated_steady (Exudyn's pre-step function: the tower's and the
    blades' gravity moments, the blades' geometric stiffness, the blade-mesh motion, InflowWind at the nodes, the
    BEM of all nodes, the load mapping and projection, the generator torque), at an output time, with the
    compiled kernels (default) and with the numpy path (``aero_kernel=numpy``, the baseline)."""
    from backends.exudyn.turbine import update_gravity_torque

    model, loads = _assembled_rated(aero_kernel)

    def step() -> None:
        update_gravity_torque(model.mbs, model.tower, model.gravity)
        model.blades.update_stiffening()
        loads.step(0.0)

    step()   # numba compiles or loads its cache
    benchmark(step)
    benchmark.extra_info.update({"ratio_group": "exudyn_step", "baseline": aero_kernel == "numpy"})
    assert set(loads.records[0.0]) >= {"GenTq", "GenPwr"}
    assert np.isfinite(loads._kernel.f_struct).all() if aero_kernel == "compiled" else loads.warm is not None


@pytest.mark.benchmark(group="exudyn_step_run")
@pytest.mark.parametrize("aero_kernel", ["compiled", "numpy"])
def test_bench_exudyn_coupled_steps(benchmark, aero_kernel: str) -> None:
    """100 coupled steps of rated_steady (0.5 s: model build, Exudyn's implicit generalized-alpha steps with the
    pre-step loads, outputs) with each aerodynamics path; the median per step is the median / 100."""
    spec, base = default_spec(), get_case("rated_steady")
    options = {"aero_kernel": aero_kernel}
    run_backend("exudyn", spec, base.with_sim(tmax=10 * base.sim.dt), extra=options)   # untimed probe
    case = base.with_sim(tmax=STEP_RUN_S)
    result = benchmark.pedantic(run_backend, args=("exudyn", spec, case), kwargs={"extra": options},
                                rounds=_rounds(), iterations=1)
    benchmark.extra_info.update({"ratio_group": "exudyn_step_run", "baseline": aero_kernel == "numpy",
                                 "steps": case.n_steps})
    assert result.time[-1] == pytest.approx(STEP_RUN_S, abs=case.sim.dt_out)
    assert np.isfinite(result.channels["RtAeroPwr"]).all()
