"""The numba kernel :mod:`backends.kane_native.fast` reproduces the numpy reference :class:`KaneModel`.

At 100 random states (tower, yaw, azimuth, drivetrain and blade-mode coordinates and rates of the size
seen in the free decays and beyond; random individual blade pitch) every :class:`Kinematics` array, the full
``M`` (16 x 16) and ``f`` (16), and ``du/dt`` for the full DOF set and two subsets agree with the
reference to 1e-12 of each array's largest magnitude, with and without random applied loads. The two
implementations sum the same terms in different orders, so they agree to rounding (about 1e-15), not
bit for bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from backends.kane_native.fast import KIN_FIELDS, LOADS_FIELDS, FastKane
from backends.kane_native.model import KaneModel, Kinematics, Loads
from harness.errors import SimulationError
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec
from harness.spec.dofs import DOF_NAMES, NB, NDOF

RTOL = 1e-12
N_STATES = 100
DOF_SETS: dict[str, tuple[str, ...]] = {
    "all": DOF_NAMES,
    # rigid rotor on a flexible tower with yaw and drivetrain (first modes only)
    "tower_drivetrain": ("TFA1", "TSS1", "Yaw", "GeAz", "DrTr"),
    # flexible rotor on the second tower modes, no yaw or drivetrain
    "rotor_tower2": ("TFA2", "TSS2", "GeAz", "B1F1", "B1E1", "B1F2", "B2F1", "B2E1", "B2F2", "B3F1", "B3E1",
                     "B3F2"),
}
# per-DOF amplitudes of q (m or rad) and u (m/s or rad/s); GeAz is drawn separately
Q_AMP = np.array([0.5, 0.02, 0.5, 0.02, 0.1, 0.0, 0.01] + [2.0, 0.5, 0.2] * NB)
U_AMP = np.array([1.0, 0.2, 1.0, 0.2, 0.05, 0.0, 0.05] + [8.0, 3.0, 2.0] * NB)


def close(name: str, fast: np.ndarray, ref: np.ndarray, rtol: float = RTOL) -> None:
    """``max |fast - ref| <= rtol * max |ref|`` (exact equality when ``ref`` is all zero)."""
    fast, ref = np.asarray(fast), np.asarray(ref)
    assert fast.shape == ref.shape, f"{name}: shape {fast.shape} != reference {ref.shape}"
    scale = float(np.max(np.abs(ref))) if ref.size else 0.0
    err = float(np.max(np.abs(fast - ref))) if ref.size else 0.0
    assert err <= rtol * scale, f"{name}: max |fast - ref| = {err:.3e} > {rtol:g} * {scale:.3e}"


@dataclasses.dataclass
class State:
    q: np.ndarray
    u: np.ndarray
    pitch: np.ndarray  # (3,) rad, one per blade
    loads: Loads


def random_loads(rng: np.random.Generator, n_nodes: int, partial: bool) -> Loads:
    """Aerodynamic-size loads: blade line loads ~5 kN/m and 1 kN m/m, nacelle ~100 kN and 1 MN m,
    generator torque ~40 kN m, yaw moment ~1 MN m; ``partial`` drops a random subset of the fields (a
    missing yaw moment means the model's own yaw spring/damper)."""
    keep = rng.random(6) < 0.5 if partial else np.ones(6, dtype=bool)
    return Loads(
        blade_force=rng.uniform(-5e3, 5e3, (NB, n_nodes, 3)) if keep[0] else None,
        blade_moment=rng.uniform(-1e3, 1e3, (NB, n_nodes, 3)) if keep[1] else None,
        nacelle_force=rng.uniform(-1e5, 1e5, 3) if keep[2] else None,
        nacelle_moment=rng.uniform(-1e6, 1e6, 3) if keep[3] else None,
        gen_torque=float(rng.uniform(0.0, 4.5e4)) if keep[4] else 0.0,
        yaw_moment=float(rng.uniform(-1e6, 1e6)) if keep[5] else None,
    )


@pytest.fixture(scope="module")
def params():
    return turbine_parameters(default_spec())


@pytest.fixture(scope="module")
def states(params) -> list[State]:
    rng = np.random.default_rng(20240611)
    n_nodes = params.blade.r_nodes.size
    out = []
    for k in range(N_STATES):
        q = rng.uniform(-1.0, 1.0, NDOF) * Q_AMP
        u = rng.uniform(-1.0, 1.0, NDOF) * U_AMP
        q[5] = rng.uniform(0.0, 2.0 * np.pi)
        u[5] = 1.27 + rng.uniform(-0.2, 0.2)
        pitch = rng.uniform(-0.1, 1.5, NB) if k % 3 else np.full(NB, rng.uniform(-0.1, 1.5))  # individual, collective
        out.append(State(q, u, pitch, random_loads(rng, n_nodes, partial=k % 2 == 1)))
    return out


@pytest.fixture(scope="module")
def models(params) -> dict[str, tuple[KaneModel, FastKane]]:
    out = {}
    for name, dofs in DOF_SETS.items():
        model = KaneModel(params, dofs)
        out[name] = (model, FastKane(model))
    return out


def test_kernel_knows_every_kinematics_and_loads_field() -> None:
    """A field added to Kinematics or Loads in model.py must be added to the kernel too."""
    assert ("q", "u", *KIN_FIELDS) == tuple(f.name for f in dataclasses.fields(Kinematics))
    assert set(LOADS_FIELDS) == {f.name for f in dataclasses.fields(Loads)}


def test_kinematics_equal_reference(models, states) -> None:
    """Every Kinematics array at 100 random states and pitches (the pitch is re-read from the model)."""
    model, fast = models["all"]
    for st in states:
        model.pitch = st.pitch
        ref = model.kinematics(st.q, st.u)
        got = fast.kinematics(st.q, st.u)
        close("q", got.q, ref.q, 0.0)
        close("u", got.u, ref.u, 0.0)
        for name in KIN_FIELDS:
            close(name, getattr(got, name), getattr(ref, name))


@pytest.mark.parametrize("with_loads", [False, True])
def test_mass_matrix_and_forcing_equal_reference(models, states, with_loads: bool) -> None:
    """Full M (symmetric) and f, from a Kinematics and from a (q, u) state."""
    model, fast = models["all"]
    for st in states:
        model.pitch = st.pitch
        loads = st.loads if with_loads else None
        m_ref, f_ref = model.assemble(model.kinematics(st.q, st.u), loads)
        m_fast, f_fast = fast.assemble(fast.kinematics(st.q, st.u), loads)
        close("M", m_fast, m_ref)
        close("f", f_fast, f_ref)
        assert np.array_equal(m_fast, m_fast.T)
        m_state, f_state = fast.assemble((st.q, st.u), loads)
        assert np.array_equal(m_state, m_fast) and np.array_equal(f_state, f_fast)


@pytest.mark.parametrize("with_loads", [False, True])
@pytest.mark.parametrize("dof_set", list(DOF_SETS))
def test_accelerations_equal_reference(models, states, dof_set: str, with_loads: bool) -> None:
    """du/dt over the active DOFs (zero elsewhere) from ``accelerations`` and ``rhs``."""
    model, fast = models[dof_set]
    inactive = np.setdiff1d(np.arange(NDOF), model.active)
    for st in states:
        model.pitch = st.pitch
        loads = st.loads if with_loads else None
        udot_ref, _ = model.accelerations(st.q, st.u, loads)
        udot_fast, kin = fast.accelerations(st.q, st.u, loads)
        close(f"udot[{dof_set}]", udot_fast, udot_ref)
        assert np.all(udot_fast[inactive] == 0.0)
        assert np.array_equal(fast.rhs(st.q, st.u, loads), udot_fast)
        close("a_s_t", kin.a_s_t, model.kinematics(st.q, st.u).a_s_t)


def test_rhs_accepts_state_slices_and_lists(models, states) -> None:
    """The integrator passes views of the state vector x = (q, u); lists and read-only arrays work too."""
    model, fast = models["all"]
    st = states[0]
    model.pitch = st.pitch
    x = np.concatenate([st.q, st.u])
    expected = fast.rhs(st.q.copy(), st.u.copy())
    assert np.array_equal(fast.rhs(x[:NDOF], x[NDOF:]), expected)
    assert np.array_equal(fast.rhs(list(st.q), list(st.u)), expected)
    ro = st.q.copy()
    ro.setflags(write=False)
    assert np.array_equal(fast.rhs(ro, st.u), expected)


def test_bad_load_shape_is_a_simulation_error(models, params) -> None:
    _, fast = models["all"]
    n = params.blade.r_nodes.size
    with pytest.raises(SimulationError, match="blade_force"):
        fast.rhs(np.zeros(NDOF), np.zeros(NDOF), Loads(blade_force=np.zeros((NB, n + 1, 3))))
    with pytest.raises(SimulationError, match="q must have shape"):
        fast.rhs(np.zeros(NDOF - 1), np.zeros(NDOF))


def test_indefinite_mass_matrix_is_a_simulation_error(params) -> None:
    """A negative hub inertia makes M indefinite: the Cholesky solve refuses it with a SimulationError."""
    model = KaneModel(params)
    model.hub_iner = -1.0e9
    q, u = np.zeros(NDOF), np.zeros(NDOF)
    mass, _ = model.assemble(model.kinematics(q, u))
    assert np.min(np.linalg.eigvalsh(mass)) < 0.0
    with pytest.raises(SimulationError, match="not positive definite"):
        FastKane(model).rhs(q, u)


def test_tip_masses_are_refused_like_the_reference(params) -> None:
    model = KaneModel(params)
    model.tip_mass = np.array([10.0, 10.0, 10.0])
    with pytest.raises(NotImplementedError, match="tip masses"):
        FastKane(model)
