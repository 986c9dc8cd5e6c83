"""Timing of one full-rotor aerodynamic evaluation (3 blades x 19 AeroDyn nodes, BEM solve included).

Run with ``pytest benchmarks/test_bench_aero.py --benchmark-enable``.  Cases: a cold solve (no
previous phi), a time-marching step (warm start from the solution one 0.01 s output step
earlier, 0.726 deg of azimuth), and the pure-numpy reference implementation cold.
"""

from __future__ import annotations

import pytest

from harness.physics.aero.bem import bem_solve
from harness.physics.aero.bem_reference import bem_solve_reference
from harness.physics.aero.from_spec import rotor_aero_from_spec
from harness.physics.aero.rotor import RotorAero, rigid_rotor_geometry
from harness.physics.inflow import SteadyWindField
from harness.spec import default_spec

pytestmark = [pytest.mark.benchmark]


def _rotor(backend: str) -> RotorAero:
    """The embedded NREL 5MW rotor (the same numbers as the public AeroDyn deck), solved by the compiled
    kernel (``"numba"``) or the numpy reference (``"numpy"``)."""
    rot = rotor_aero_from_spec(default_spec())
    rot.solver = {"numba": bem_solve, "numpy": bem_solve_reference}[backend]
    return rot


def _state(azimuth: float):
    return rigid_rotor_geometry(
        63.0,
        1.5,
        -2.5,
        -5.0,
        -5.0191,
        90.0,
        azimuth,
        12.1,
        0.0,
        [
            0.0,
            1.3667,
            4.1,
            6.8333,
            10.25,
            14.35,
            18.45,
            22.55,
            26.65,
            30.75,
            34.85,
            38.95,
            43.05,
            47.15,
            51.25,
            54.6667,
            57.4,
            60.1333,
            61.4999,
        ],
    )


WIND = SteadyWindField(11.4)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_bench_rotor_cold(benchmark, backend: str) -> None:
    rot = _rotor(backend)
    st = _state(30.0)
    rot.evaluate(st, WIND, t=0.0)  # compile / warm caches
    res = benchmark(rot.evaluate, st, WIND, t=0.0)
    assert res.rotor["RtAeroCp"] == pytest.approx(0.4807, abs=2e-3)


def test_bench_rotor_time_step_warm_start(benchmark) -> None:
    rot = _rotor("numba")
    prev = rot.evaluate(_state(30.0), WIND, t=0.0)
    st = _state(30.726)
    res = benchmark(rot.evaluate, st, WIND, prev.warm, t=0.0)
    assert res.rotor["RtAeroCp"] == pytest.approx(0.4807, abs=2e-3)


def test_bench_offset_motion_map(benchmark) -> None:
    """OpenFAST's Line2-to-Line2 motion mapping of one state onto AeroDyn's offset nodes (the WindPACT: 3 blades,
    ElastoDyn's 17 line-mesh nodes -> 17 AeroDyn nodes with BlCrvAC/BlSwpAC): positions and velocities."""
    import numpy as np

    from harness.paths import REFERENCE_DIR
    from harness.physics.aero.from_spec import aero_centre_offsets
    from harness.physics.mapping import Line2MotionMap
    from harness.physics.structure import turbine_parameters
    from harness.run.inputs import load_spec

    spec = load_spec(REFERENCE_DIR / "windpact" / "turbine")
    bp = turbine_parameters(spec).blade
    mesh = np.concatenate([[0.0], bp.r_nodes, [bp.flex_length]])
    mm = Line2MotionMap(mesh, spec.aero_blade.BlSpn, aero_centre_offsets(spec))
    rng = np.random.default_rng(1)
    pos, vel, omega = (rng.normal(size=(3, mesh.size, 3)) for _ in range(3))
    frames = np.broadcast_to(np.eye(3), (3, mesh.size, 3, 3)).copy()

    def step() -> np.ndarray:
        x = mm.positions(pos, frames)
        return mm.velocities(x, pos, vel, omega)

    assert benchmark(step).shape == (3, 17, 3)
