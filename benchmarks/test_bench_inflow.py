"""Cost of the wind at the rotor's 57 AeroDyn nodes (3 blades x 19) against one BEM evaluation of the rotor.

The issue requires the turbulent wind at 57 nodes not to cost more than the BEM itself.  Both are timed
in the same run and group (``ratio_group = "inflow"``, the BEM as baseline): one ``TurbSimField.velocity``
call on the reference ``ntm_8ms_s11.bts`` (21 x 21 x 2600, numba kernel), the same call on the steady
field, and one warm-started numba BEM step of the embedded NREL 5MW rotor (as in test_bench_aero.py).
Run with ``pytest benchmarks/test_bench_inflow.py --benchmark-enable``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness.physics.aero.from_spec import rotor_aero_from_spec
from harness.physics.aero.rotor import rigid_rotor_geometry
from harness.physics.inflow import SteadyWindField, TurbSimField
from harness.spec import default_spec

pytestmark = [pytest.mark.benchmark]

BTS = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "openfast" / "turb_8ms_vs" / \
    "ntm_8ms_s11.bts"
SPAN = [0.0, 1.3667, 4.1, 6.8333, 10.25, 14.35, 18.45, 22.55, 26.65, 30.75, 34.85, 38.95, 43.05, 47.15, 51.25,
        54.6667, 57.4, 60.1333, 61.4999]


def _state(azimuth: float):
    return rigid_rotor_geometry(63.0, 1.5, -2.5, -5.0, -5.0191, 90.0, azimuth, 12.1, 0.0, SPAN)


@pytest.fixture(scope="module")
def turbsim() -> TurbSimField:
    if not BTS.is_file():
        pytest.skip(f"reference TurbSim file not found at {BTS}")
    return TurbSimField.from_file(BTS)


def test_bench_turbsim_57_nodes(benchmark, turbsim: TurbSimField) -> None:
    nodes = _state(30.0).positions
    assert nodes.shape == (3, 19, 3)
    turbsim.velocity(12.3, nodes)  # compile / load the numba cache
    benchmark.extra_info.update(ratio_group="inflow", nodes=57)
    vel = benchmark(turbsim.velocity, 12.3, nodes)
    assert vel.shape == (3, 19, 3) and 4.0 < vel[..., 0].mean() < 12.0


def test_bench_steady_57_nodes(benchmark) -> None:
    nodes = _state(30.0).positions
    wind = SteadyWindField(11.4, shear_exp=0.2)
    benchmark.extra_info.update(ratio_group="inflow", nodes=57)
    vel = benchmark(wind.velocity, 12.3, nodes)
    assert np.allclose(vel[..., 0], 11.4 * (nodes[..., 2] / 90.0) ** 0.2) and not vel[..., 1:].any()


def test_bench_bem_rotor_step(benchmark) -> None:
    rotor = rotor_aero_from_spec(default_spec())
    wind = SteadyWindField(11.4)
    prev = rotor.evaluate(_state(30.0), wind, t=0.0)
    state = _state(30.726)
    benchmark.extra_info.update(ratio_group="inflow", baseline=True)
    res = benchmark(rotor.evaluate, state, wind, prev.warm, t=0.0)
    assert res.rotor["RtAeroCp"] == pytest.approx(0.4807, abs=2e-3)
