"""exudyn's per-step loads as OpenFAST's ElastoDyn gets its inputs: extrapolated linearly to the step end,
``2 u_n - u_n-1`` (backends/exudyn/extrapolation.py; FAST_Funcs.f90 FAST_ExtrapInterp, ED_Input_ExtrapInterp1)."""

from __future__ import annotations

import numpy as np
import pytest

from backends.exudyn.extrapolation import LinearExtrapolation, join_generalized, split_generalized

DT = 0.005


def test_linear_inputs_are_extrapolated_exactly_and_quadratic_ones_to_second_order() -> None:
    """u = a + b t: the step-end value exactly (1e-12); u = c t^2: error -2 c dt^2 (the first-order
    extrapolation's), i.e. second order in dt; the first step holds u_0 (OpenFAST's history starts filled
    with the initial inputs)."""
    a, b, c = np.array([1.0, -2.0]), np.array([3.0, 0.5]), 40.0
    lin, quad = LinearExtrapolation(), LinearExtrapolation()
    for n in range(6):
        t = n * DT
        got_lin = lin(t, a + b * t)
        got_quad = quad(t, np.array([c * t * t]))
        if n == 0:
            np.testing.assert_array_equal(got_lin, a)
            continue
        np.testing.assert_allclose(got_lin, a + b * (t + DT), rtol=0, atol=1e-12)
        np.testing.assert_allclose(got_quad, [c * (t + DT) ** 2 - 2.0 * c * DT * DT], rtol=0, atol=1e-12)


def test_a_repeated_step_start_replaces_u_n_and_keeps_u_n_minus_1() -> None:
    """A re-evaluation at the same t_n (the loads at t = 0 before the solver starts and again in its first
    pre-step; the outputs at t_end) extrapolates from the same u_n-1."""
    ex = LinearExtrapolation()
    ex(0.0, np.array([1.0]))
    ex(DT, np.array([2.0]))
    np.testing.assert_array_equal(ex(DT, np.array([4.0])), [7.0])          # 2 * 4 - 1
    np.testing.assert_array_equal(ex(2 * DT, np.array([5.0])), [6.0])      # 2 * 5 - 4


def test_generalized_loads_round_trip() -> None:
    """join/split of the blades' [F, M, modal] loads are inverse (B = 3 blades, 3 modes)."""
    rng = np.random.default_rng(3)
    f, m, q = rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    for got, want in zip(split_generalized(join_generalized(f, m, q)), (f, m, q), strict=True):
        np.testing.assert_array_equal(got, want)


def test_step_loads_apply_the_extrapolated_generalized_forces() -> None:
    """Two consecutive step starts of the rated_steady aerodynamics (the blades flapped by hand in between): the
    blade frame loads and modal forces Exudyn receives are the values evaluated at the first step start, then
    2 u_1 - u_0 of the two evaluations (to 1e-12 relative), which differ from the held u_1."""
    pytest.importorskip("exudyn")
    import exudyn as exu

    from backends.exudyn.coupling import StepLoads
    from backends.exudyn.outputs import StructureSensors
    from backends.exudyn.simulate import build, parse_options
    from harness.spec import default_spec
    from harness.spec.cases import get_case

    spec, case = default_spec(), get_case("rated_steady")
    model = build(spec, case, parse_options({}))
    loads = StepLoads.create(model, spec, case)
    StructureSensors.add(model)
    model.blades.add_sensors()
    mbs, blades = model.mbs, model.blades
    mbs.Assemble()
    evaluated: list[np.ndarray] = []

    class Recording(LinearExtrapolation):
        def __call__(self, t: float, u: np.ndarray) -> np.ndarray:
            evaluated.append(np.array(u, dtype=float))
            return super().__call__(t, u)

    loads.aero_extrapolation = Recording()

    def applied() -> np.ndarray:
        f = [mbs.GetLoadParameter(h, "loadVector") for h in blades._force]
        m = [mbs.GetLoadParameter(h, "loadVector") for h in blades._torque]
        q = [mbs.GetObjectParameter(o, "forceVector") for o in blades.extra_ode2]
        return join_generalized(np.array(f), np.array(m), np.array(q))

    loads.step(0.0)
    np.testing.assert_allclose(applied(), evaluated[0], rtol=1e-12, atol=0)
    cur = exu.ConfigurationType.Current
    u = np.array(mbs.systemData.GetODE2Coordinates(cur))
    for body in blades.bodies:
        i = mbs.GetNodeODE2Index(body.node_modal)
        u[i:i + 3] += [0.4, -0.1, 0.05]
    mbs.systemData.SetODE2Coordinates(u.tolist(), cur)
    loads.step(DT)
    u0, u1 = evaluated
    assert np.abs(u1 - u0).max() > 1e-3 * np.abs(u1).max()     # the loads did change
    want = 2.0 * u1 - u0
    np.testing.assert_allclose(applied(), want, rtol=0, atol=1e-12 * np.abs(want).max())
