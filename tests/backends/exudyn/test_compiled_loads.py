"""The exudyn backend's compiled per-step aerodynamics (backends/exudyn/compiled_loads.py, aero_nodes.py) against
its numpy path (StepLoads.rotor_state, RotorAero.evaluate, LineToPointMap): the same equations, so the node
motion, the mapped loads and the output channels agree to rounding."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("exudyn")

from backends.exudyn.coupling import StepLoads  # noqa: E402
from backends.exudyn.outputs import StructureSensors  # noqa: E402
from backends.exudyn.simulate import build, parse_options  # noqa: E402
from harness.run.registry import SimOptions, get_backend  # noqa: E402
from harness.spec import default_spec  # noqa: E402
from harness.spec.cases import get_case  # noqa: E402


def _assembled(case_name: str = "rated_steady"):  # noqa: ANN202 - (model, loads)
    spec, case = default_spec(), get_case(case_name)
    model = build(spec, case, parse_options({}))
    loads = StepLoads.create(model, spec, case)
    StructureSensors.add(model)
    model.blades.add_sensors()
    model.mbs.Assemble()
    return model, loads


def _deflect(model) -> None:  # noqa: ANN001 - TurbineModel
    """Give every blade a flap/edge deflection and modal rates in the current state, so that the elastic
    rotations and the motion-map arms are not trivial."""
    import exudyn as exu

    mbs, cur = model.mbs, exu.ConfigurationType.Current
    q, qd = mbs.systemData.GetODE2Coordinates(cur), mbs.systemData.GetODE2Coordinates_t(cur)
    for k, body in enumerate(model.blades.bodies):
        i = mbs.GetNodeODE2Index(body.node_modal)
        q[i:i + 3] = np.array([1.5, -0.4, 0.2]) * (1.0 + 0.3 * k)
        qd[i:i + 3] = np.array([0.8, 0.3, -0.1]) * (1.0 - 0.2 * k)
    mbs.systemData.SetODE2Coordinates(q, cur)
    mbs.systemData.SetODE2Coordinates_t(qd, cur)


def test_node_motion_equals_numpy_rotor_state() -> None:
    """AeroDyn's node positions, velocities and frames of the compiled motion mapping equal the numpy path's
    to 1e-12 (relative to the largest value) with deflected blades."""
    from backends.exudyn.aero_nodes import node_motion
    from harness.physics.mapping import Line2MotionMap

    model, loads = _assembled()
    _deflect(model)
    kin = model.blades.kinematics()
    assert np.abs(kin.rotvec).max() > 1e-3          # the deflection reached the kinematics
    state = loads.rotor_state(kin)
    motion = Line2MotionMap(kin.span, loads.span_ad, loads.offsets)
    b, n = state.positions.shape[:2]
    pos, vel, frames, root = np.empty((b, n, 3)), np.empty((b, n, 3)), np.empty((b, n, 3, 3)), np.empty((b, 3, 3))
    node_motion(kin.positions, kin.velocities, kin.omega, kin.rotvec, kin.pitched, kin.coned, motion.matrix,
                np.ascontiguousarray(motion.arm_matrices), pos, vel, frames, root)
    for got, want in ((pos, state.positions), (vel, state.velocities), (frames, state.frames),
                      (root, state.root_frames)):
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


def test_modal_blade_kernels_equal_numpy() -> None:
    """The compiled line-mesh motion and load projection of the modal blades equal ModalBlades.kinematics and
    apply_point_loads (the resultants and modal forces Exudyn receives) to 1e-12 relative, deflected."""
    from backends.exudyn import blade_kernels

    model, _ = _assembled()
    _deflect(model)
    blades, mbs = model.blades, model.mbs
    kin_n, kin_c = blades.kinematics(), blade_kernels.modal_kinematics(blades)
    for name in ("positions", "velocities", "rotvec", "omega", "coned", "pitched", "q", "apex", "shaft_axis"):
        want, got = getattr(kin_n, name), getattr(kin_c, name)
        assert np.abs(got - want).max() <= 1e-12 * max(np.abs(want).max(), 1.0), name
    rng = np.random.default_rng(7)
    n_s = blades.model.params.blade.r_nodes.size
    f, m = rng.normal(size=(3, n_s, 3)) * 1e3, rng.normal(size=(3, n_s, 3)) * 1e2
    dr = np.full(n_s, blades.model.params.blade.dr)

    def applied() -> list[np.ndarray]:
        return [np.array(mbs.GetLoadParameter(h, "loadVector")) for h in blades._force + blades._torque] + \
            [np.array(mbs.GetObjectParameter(o, "forceVector")) for o in blades.extra_ode2]

    blades.apply_point_loads(kin_n, f * dr[:, None], m * dr[:, None])
    want = applied()
    blade_kernels.apply_modal_loads(blades, blade_kernels.ModalLoadTables(blades), kin_c, f, m, dr)
    for w, g in zip(want, applied(), strict=True):
        assert np.abs(w).max() > 1.0
        assert np.abs(g - w).max() <= 1e-12 * np.abs(w).max()


def test_compiled_loads_equal_numpy_loads() -> None:
    """The mapped loads per unit length at the structural nodes agree to 1e-11 relative, the warm start too."""
    model, loads = _assembled()
    _deflect(model)
    kin = model.blades.kinematics()
    nodes = model.blades.structural_nodes(kin)
    for t in (0.0, 0.005):      # the second call starts from each path's warm start
        f_c, m_c = (a.copy() for a in loads._compiled_aero(kin, nodes, t, True))
        f_n, m_n = loads._numpy_aero(kin, nodes, t, {})
        assert np.abs(f_c - f_n).max() <= 1e-11 * np.abs(f_n).max()
        assert np.abs(m_c - m_n).max() <= 1e-11 * np.abs(m_n).max()
        assert np.abs(f_n).max() > 1e3                  # N/m: the rotor is loaded
    np.testing.assert_allclose(loads._kernel.warm_phi, loads.warm.phi.reshape(-1), rtol=0, atol=1e-12)


def test_coupled_run_compiled_equals_numpy() -> None:
    """0.2 s of rated_steady: every channel of the compiled path equals the numpy path's within 1e-6 of the
    channel's largest magnitude (Newton's relative tolerance 1e-8 lets rounding differences move the converged
    state by about that), with the same channel names."""
    backend = get_backend("exudyn")
    case = get_case("rated_steady").with_sim(tmax=0.2)
    spec = default_spec()
    res_c = backend.simulate(spec, case, SimOptions(extra={}))
    res_n = backend.simulate(spec, case, SimOptions(extra={"aero_kernel": "numpy"}))
    assert list(res_c.channels) == list(res_n.channels)
    assert {"RtAeroCp", "B1N1Alpha", "Wind1VelX", "GenTq"} <= set(res_c.channels)
    for name, want in res_n.channels.items():
        scale = max(np.abs(want).max(), 1e-9)
        assert np.abs(res_c.channels[name] - want).max() <= 1e-6 * scale, name


def test_beam_blades_compiled_equals_numpy() -> None:
    """The beam blades (no pitch in their kinematics: the case's BlPitch) on the compiled aerodynamics: 10 steps
    of rated_steady equal the numpy path within 1e-6 of each channel's largest magnitude."""
    backend = get_backend("exudyn")
    case = get_case("rated_steady").with_sim(tmax=0.05)
    spec = default_spec()
    res_c = backend.simulate(spec, case, SimOptions(extra={"blades": "beam"}))
    res_n = backend.simulate(spec, case, SimOptions(extra={"blades": "beam", "aero_kernel": "numpy"}))
    assert res_c["RtAeroPwr"][-1] > 1e6
    for name, want in res_n.channels.items():
        assert np.abs(res_c.channels[name] - want).max() <= 1e-6 * max(np.abs(want).max(), 1e-9), name
