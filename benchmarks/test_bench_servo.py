"""Per-step cost of ServoDyn's DLL call (ROSCO) and of the turbulent wind inside a coupled kane_native run.

The case is the shared reference ``turb_16ms_rosco`` (TurbSim 21 x 21 grid, ROSCO 2.10.6, all 16 DOFs),
``bench_tmax`` simulated seconds at dt = 0.005 s. While the run is timed, the three pieces are timed too by
wrapping them (``time.perf_counter`` around each call; the wrapper's own cost, ~0.3 us a call, is included):

* the DLL step: :meth:`ServoDyn.update_states` (fill ``avrSWAP``, call ``DISCON``, read the demands; once per
  step) plus :meth:`ServoDyn.calc_output` (ServoDyn's outputs from the demands);
* the wind: every :meth:`TurbSimField.velocity` call (the 57 AeroDyn nodes, the hub point for ServoDyn and the
  ``Wind1Vel`` output point);
* ServoDyn's inputs: ElastoDyn's output channels every step (the DLL reads loads and accelerations).

``extra_info`` holds each as microseconds per time step and as a fraction of the whole step. Skipped without
``../shared`` or ROSCO. Run with ``pytest benchmarks/test_bench_servo.py --benchmark-enable``.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any

import pytest

from backends.kane_native import simulate as kane_simulate
from harness.physics.controller.errors import ControllerLoadError
from harness.physics.controller.rosco import find_rosco
from harness.physics.controller.servo import ServoDyn
from harness.physics.inflow import TurbSimField
from harness.results.library import SHARED_REFERENCE_DIR
from harness.spec import default_spec
from harness.spec.cases import read_case

pytestmark = [pytest.mark.benchmark]
CASE_FILE = SHARED_REFERENCE_DIR / "turb_16ms_rosco" / "case.json"


class Timers:
    """Accumulated wall time (s) and calls of wrapped callables."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t0
                self.calls[name] = self.calls.get(name, 0) + 1

        return timed


@pytest.fixture(scope="module")
def turbulent_rosco_case():
    if not CASE_FILE.is_file():
        pytest.skip(f"shared reference case not found at {CASE_FILE}")
    try:
        find_rosco()
    except ControllerLoadError as exc:
        pytest.skip(f"ROSCO not available: {exc}")
    return read_case(CASE_FILE)


def test_bench_coupled_step_dll_and_turbulent_wind(benchmark, monkeypatch, turbulent_rosco_case, bench_tmax: float,
                                                   bench_rounds: int) -> None:
    spec = default_spec()
    case = turbulent_rosco_case.with_sim(tmax=min(bench_tmax, 5.0))
    kane_simulate.simulate(spec, case.with_sim(tmax=0.05))              # compile, load caches
    timers = Timers()
    monkeypatch.setattr(ServoDyn, "update_states", timers.wrap("dll_update", ServoDyn.update_states))
    monkeypatch.setattr(ServoDyn, "calc_output", timers.wrap("servo_output", ServoDyn.calc_output))
    monkeypatch.setattr(TurbSimField, "velocity", timers.wrap("wind", TurbSimField.velocity))
    monkeypatch.setattr(kane_simulate.CoupledModules, "structure",
                        timers.wrap("servo_inputs_structure", kane_simulate.CoupledModules.structure))
    walls: list[float] = []

    def run():
        t0 = time.perf_counter()
        res = kane_simulate.simulate(spec, case)
        walls.append(time.perf_counter() - t0)
        return res

    result = benchmark.pedantic(run, rounds=bench_rounds, iterations=1)
    steps = case.n_steps * len(walls)
    step_us = 1e6 * sum(walls) / steps
    info: dict[str, Any] = {"case": case.name, "simulated_s": case.sim.tmax, "steps_per_run": case.n_steps,
                            "step_us": step_us}
    for name, seconds in timers.seconds.items():
        info[f"{name}_us_per_step"] = 1e6 * seconds / steps
        info[f"{name}_fraction"] = 1e6 * seconds / steps / step_us
        info[f"{name}_calls_per_step"] = timers.calls[name] / steps
    benchmark.extra_info.update(info)
    assert result.time[-1] == pytest.approx(case.sim.tmax, abs=case.sim.dt_out)
    assert timers.calls["dll_update"] == steps                          # one DLL step per time step
    assert info["dll_update_us_per_step"] < step_us and info["wind_us_per_step"] < step_us
