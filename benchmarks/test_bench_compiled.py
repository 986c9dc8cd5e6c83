"""kane_native's loose-coupling step: the compiled kernels (``kernel = "compiled"``) against the numpy path
(``kernel = "python"``) on the rated case (issue 16).

* one coupled step: ElastoDyn's ABM4 predictor-corrector over the step with ServoDyn's commands interpolated and
  AeroDyn's loads extrapolated, then the new time level (node motion, InflowWind at the 57 nodes, the BEM of all
  nodes, the load mapping and ``du/dt``) -- what every step of :func:`simulate` costs besides ServoDyn and the
  output rows;
* a 2 s run of rated_steady (400 steps, 201 output rows) with each kernel.

Run with ``pytest benchmarks/test_bench_compiled.py --benchmark-enable -q``; everything is compiled (or loaded
from numba's cache) before the timings.
"""

from __future__ import annotations

import numpy as np
import pytest

from backends.kane_native.compiled import CompiledLevels
from backends.kane_native.compiled_step import abm4_step
from backends.kane_native.coupled import AeroElasticLoads
from backends.kane_native.servo_loop import SimpleServoLoop
from backends.kane_native.simulate import CoupledModules, build, simulate
from harness.physics.controller.coupling import LooseServoCoupling
from harness.physics.controller.from_case import servodyn_session
from harness.physics.integrate import ABM4
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.spec.dofs import NB, NDOF

RUN_S = 2.0


@pytest.fixture(scope="module")
def rated():
    """rated_steady's modules at its initial state (a ServoDyn without a DLL: the simple laws)."""
    spec, case = default_spec(), get_case("rated_steady")
    setup = build(spec, case)
    aero = AeroElasticLoads(setup.model, spec, case)
    with servodyn_session(spec, case) as servo:
        yield CoupledModules(setup.model, aero, servo), setup.x0.copy(), case.sim.dt


def test_bench_step_compiled(benchmark, rated) -> None:
    mods, x0, dt = rated
    levels = CompiledLevels(mods)
    loop = SimpleServoLoop(mods.servo, mods.model.gbr)
    servo = loop.start(x0)
    f = levels.level(0.0, x0, servo)
    rows = np.stack([servo, servo])
    hist = np.tile(f, (4, 1))
    bf_prev, bm_prev = levels.bf.copy(), levels.bm.copy()

    def step() -> np.ndarray:
        x, status = abm4_step(3, 0.0, dt, x0, f, hist.copy(), rows, levels.bf, levels.bm, bf_prev, bm_prev,
                              levels.ext, *levels.struct)
        assert status == 0
        return levels.level(dt, x, servo)

    benchmark.extra_info.update({"ratio_group": "coupled_step"})
    f_next = benchmark(step)
    assert np.all(np.isfinite(f_next)) and f_next.shape == (2 * NDOF,)


def test_bench_step_python(benchmark, rated) -> None:
    mods, x0, dt = rated
    q, u = x0[:NDOF], x0[NDOF:]
    cpl = LooseServoCoupling(mods.servo)
    lv = mods.level(0.0, q, u, cpl.start(mods.initial_measure(q, u)))
    cpl.record(mods.measure(lv))
    out_next = cpl.step()
    f0 = np.concatenate([u, lv.udot])

    def step() -> np.ndarray:
        stepper = ABM4(dt)
        stepper.hist = [f0, f0, f0]
        x = stepper.step(3, 0.0, x0, f0, mods.loose_rhs(cpl, lv, lv.aero, dt))
        return mods.level(dt, x[:NDOF], x[NDOF:], out_next).udot

    benchmark.extra_info.update({"ratio_group": "coupled_step", "baseline": True})
    udot = benchmark(step)
    assert np.all(np.isfinite(udot)) and udot.shape == (NDOF,) and NB == 3


@pytest.mark.parametrize("kernel", ["compiled", "python"])
def test_bench_rated_2s(benchmark, kernel: str) -> None:
    spec, case = default_spec(), get_case("rated_steady").with_sim(tmax=RUN_S)
    simulate(spec, case.with_sim(tmax=0.05), kernel=kernel)          # compile / load the caches
    benchmark.extra_info.update({"ratio_group": "rated_2s", "baseline": kernel == "python", "case": case.name,
                                 "simulated_s": RUN_S, "kernel": kernel})
    result = benchmark.pedantic(simulate, args=(spec, case), kwargs={"kernel": kernel}, rounds=3, iterations=1)
    assert result.time[-1] == pytest.approx(RUN_S) and np.all(np.isfinite(result["RotSpeed"]))
