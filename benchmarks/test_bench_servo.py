"""Per-step cost of ServoDyn's DLL call (ROSCO) inside a coupled kane_native run, with steady and turbulent wind.

The cases are the shared references ``rosco_16ms`` (steady 16 m/s) and ``turb_16ms_rosco`` (TurbSim 21 x 21 grid),
both ROSCO 2.10.6 with all 16 DOFs, ``bench_tmax`` simulated seconds (at most 5) at dt = 0.005 s. Both run on the
fused compiled loop (:func:`backends.kane_native.compiled_loop.run_chunk`, one step per call with a DLL). While the
run is timed, its pieces are timed too by wrapping them (``time.perf_counter`` around each call; the wrapper's own
cost, ~0.3 us a call, is included):

* ``compiled_step``: each :func:`run_chunk` call: ElastoDyn's step, the wind at the 57 AeroDyn nodes, the hub and
  the output point, AeroDyn, ElastoDyn's output channels and ServoDyn's measured inputs (the DLL reads loads and
  accelerations), the output row;
* ``dll_update``: :meth:`ServoDyn.update_states_vector` (the extrapolated inputs into ``avrSWAP``, ``DISCON``, the
  demands read back; once per step), of which ``dll_call`` is :meth:`BladedDLL.call` (the controller's own time);
* ``servo_output``: :meth:`ServoDyn.calc_output_vector` (ServoDyn's outputs from the demands).

``extra_info`` holds each as microseconds per time step (without the DLL's initialisation call, the longest
``DISCON`` call of a run, ``dll_init_s``) and as a fraction of the whole step; what is left
(``python_rest_us_per_step``) is the Python between them (the input extrapolation, the loop). Skipped without
``../shared`` or ROSCO. Run with ``pytest benchmarks/test_bench_servo.py --benchmark-enable``.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any

import pytest

from backends.kane_native import compiled
from backends.kane_native import simulate as kane_simulate
from harness.physics.controller.bladed import BladedDLL
from harness.physics.controller.errors import ControllerLoadError
from harness.physics.controller.rosco import find_rosco
from harness.physics.controller.servo import ServoDyn
from harness.results.library import SHARED_REFERENCE_DIR
from harness.spec import default_spec
from harness.spec.cases import read_case

pytestmark = [pytest.mark.benchmark]
CASES = ("rosco_16ms", "turb_16ms_rosco")


class Timers:
    """Accumulated wall time (s) and calls of wrapped callables; ``longest`` the longest single call (the DLL's
    initialisation call reads its input files and tables: excluded from the per-step figures)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self.longest: dict[str, float] = {}

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = time.perf_counter() - t0
                self.seconds[name] = self.seconds.get(name, 0.0) + dt
                self.calls[name] = self.calls.get(name, 0) + 1
                self.longest[name] = max(self.longest.get(name, 0.0), dt)

        return timed


def _rosco_case(name: str):
    path = SHARED_REFERENCE_DIR / name / "case.json"
    if not path.is_file():
        pytest.skip(f"shared reference case not found at {path}")
    try:
        find_rosco()
    except ControllerLoadError as exc:
        pytest.skip(f"ROSCO not available: {exc}")
    return read_case(path)


@pytest.mark.parametrize("case_name", CASES)
def test_bench_coupled_step_dll(benchmark, monkeypatch, case_name: str, bench_tmax: float, bench_rounds: int) -> None:
    spec = default_spec()
    case = _rosco_case(case_name).with_sim(tmax=min(bench_tmax, 5.0))
    kane_simulate.simulate(spec, case.with_sim(tmax=0.05))              # compile, load caches
    timers = Timers()
    monkeypatch.setattr(ServoDyn, "update_states_vector", timers.wrap("dll_update", ServoDyn.update_states_vector))
    monkeypatch.setattr(ServoDyn, "calc_output_vector", timers.wrap("servo_output", ServoDyn.calc_output_vector))
    monkeypatch.setattr(BladedDLL, "call", timers.wrap("dll_call", BladedDLL.call))
    monkeypatch.setattr(compiled, "run_chunk", timers.wrap("compiled_step", compiled.run_chunk))
    walls: list[float] = []

    def run():
        t0 = time.perf_counter()
        res = kane_simulate.simulate(spec, case)
        walls.append(time.perf_counter() - t0)
        return res

    result = benchmark.pedantic(run, rounds=bench_rounds, iterations=1)
    steps = case.n_steps * len(walls)
    init = timers.longest["dll_call"] * len(walls)                     # about: the initialisation calls
    step_us = 1e6 * (sum(walls) - init) / steps
    info: dict[str, Any] = {"case": case.name, "simulated_s": case.sim.tmax, "steps_per_run": case.n_steps,
                            "step_us": step_us, "dll_init_s": timers.longest["dll_call"]}
    for name, seconds in timers.seconds.items():
        if name in ("dll_call", "servo_output"):                        # the t = 0 output makes the first call
            seconds -= init
        info[f"{name}_us_per_step"] = 1e6 * seconds / steps
        info[f"{name}_fraction"] = 1e6 * seconds / steps / step_us
        info[f"{name}_calls_per_step"] = timers.calls[name] / steps
    parts = ("compiled_step", "dll_update", "servo_output")
    info["python_rest_us_per_step"] = step_us - sum(info[f"{p}_us_per_step"] for p in parts)
    benchmark.extra_info.update(info)
    assert result.time[-1] == pytest.approx(case.sim.tmax, abs=case.sim.dt_out)
    assert timers.calls["dll_update"] == steps                          # one DLL step per time step
    assert timers.calls["compiled_step"] == steps + len(walls)          # one per step and the level at t = 0
    assert info["dll_update_us_per_step"] < step_us and info["compiled_step_us_per_step"] < step_us
