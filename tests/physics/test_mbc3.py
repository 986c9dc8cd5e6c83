"""MBC3, Floquet and Campbell mode identification on systems with known answers.

The isotropic rotor is Coleman's ground-resonance model: a hub of mass ``M_h`` on an anisotropic support
(``k_x != k_y``) carrying three identical lagging blades (lag hinge at offset ``e``, blade centre of mass ``r``
outboard of it). Linearized Lagrange equations about ``zeta_b = 0`` for ``q = (x, y, zeta_1, zeta_2, zeta_3)``,
``psi_b = psi + 2 pi (b - 1) / 3``::

    M xdd + c_x xd + k_x x + sum_b m r (-zdd_b sin psi_b - 2 Omega zd_b cos psi_b + Omega^2 z_b sin psi_b) = 0
    M ydd + c_y yd + k_y y + sum_b m r ( zdd_b cos psi_b - 2 Omega zd_b sin psi_b - Omega^2 z_b cos psi_b) = 0
    (I_g + m r^2) zdd_b + f_b + (k_z + m e r Omega^2) z_b + m r (-xdd sin psi_b + ydd cos psi_b) = 0

with ``M = M_h + 3 m``. The lag damper is either viscous (``f_b = c_z zd_b``) or a Maxwell element (spring
``k_d`` in series with a dashpot ``c_d``: ``fd_b = -(k_d / c_d) f_b + k_d zd_b``), the latter adding a
first-order rotating state per blade.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from harness.physics.modal.campbell import identify_modes, mac, track_modes
from harness.physics.modal.floquet import floquet, match_exponents, periodic_interpolant, rotor_floquet
from harness.physics.modal.mbc3 import (
    BladeGroup,
    Coordinate,
    ModalError,
    StateLayout,
    mbc3,
    state_transform,
)

PHASE = 2 * np.pi / 3
ROTOR = dict(m=50.0, r=2.0, e=0.3, i_g=10.0, k_z=2.0e4, c_z=150.0, m_h=800.0, k_x=3.0e5, k_y=4.2e5,
             c_x=1.2e3, c_y=0.9e3, k_d=3.0e3, c_d=1.5e3)


def coleman_mck(psi: float, omega: float, maxwell: bool = False, k_z_scale: tuple[float, ...] = (1, 1, 1),
                **over: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping (with the gyroscopic terms) and stiffness matrices over ``(x, y, z1, z2, z3)``."""
    p = {**ROTOR, **over}
    m, r = p["m"], p["r"]
    mass = np.diag([p["m_h"] + 3 * m] * 2 + [p["i_g"] + m * r * r] * 3)
    damp = np.diag([p["c_x"], p["c_y"]] + [0.0 if maxwell else p["c_z"]] * 3)
    stiff = np.diag([p["k_x"], p["k_y"]] + [p["k_z"] * s + m * p["e"] * r * omega**2 for s in k_z_scale])
    for b in range(3):
        s, c = np.sin(psi + b * PHASE), np.cos(psi + b * PHASE)
        j = 2 + b
        mass[0, j] = mass[j, 0] = -m * r * s
        mass[1, j] = mass[j, 1] = m * r * c
        damp[0, j], damp[1, j] = -2 * m * r * omega * c, -2 * m * r * omega * s
        stiff[0, j], stiff[1, j] = m * r * omega**2 * s, -m * r * omega**2 * c
    return mass, damp, stiff


def coleman_a(psi: float, omega: float, maxwell: bool = False, k_z_scale: tuple[float, ...] = (1, 1, 1),
              **over: float) -> np.ndarray:
    """State matrix of the ground-resonance model at blade-1 azimuth ``psi``.

    States: ``(x, y, z1, z2, z3, xd, yd, zd1, zd2, zd3)`` and, with ``maxwell``, the damper moments ``f1..f3``.
    ``k_z_scale`` makes the blades' lag springs differ (an anisotropic rotor).
    """
    p = {**ROTOR, **over}
    mass, damp, stiff = coleman_mck(psi, omega, maxwell, k_z_scale, **over)
    minv = np.linalg.inv(mass)
    n = 5
    nx = 2 * n + (3 if maxwell else 0)
    a = np.zeros((nx, nx))
    a[:n, n:2 * n] = np.eye(n)
    a[n:2 * n, :n] = -minv @ stiff
    a[n:2 * n, n:2 * n] = -minv @ damp
    if maxwell:
        a[n:2 * n, 2 * n:] = -minv[:, 2:5]           # the damper moment acts on the lag equations
        a[2 * n:, 2 * n:] = -p["k_d"] / p["c_d"] * np.eye(3)
        a[2 * n:, n + 2:2 * n] = p["k_d"] * np.eye(3)
    return a


def coleman_layout(maxwell: bool = False) -> StateLayout:
    coords = [Coordinate("HubX", (0, 5)), Coordinate("HubY", (1, 6))]
    coords += [Coordinate(f"B{b + 1}E1", (2 + b, 7 + b)) for b in range(3)]
    groups = [BladeGroup("E1", (2, 3, 4))]
    if maxwell:
        coords += [Coordinate(f"B{b + 1}D", (10 + b,)) for b in range(3)]
        groups.append(BladeGroup("D", (5, 6, 7)))
    return StateLayout(13 if maxwell else 10, tuple(coords), tuple(groups))


def azimuths(n: int, offset: float = 0.1) -> np.ndarray:
    return offset + 2 * np.pi * np.arange(n) / n


@pytest.mark.parametrize("maxwell", [False, True])
def test_isotropic_rotor_gives_azimuth_independent_nonrotating_matrices(maxwell: bool) -> None:
    omega = 3.0
    psi = azimuths(36)
    res = mbc3([coleman_a(p, omega, maxwell) for p in psi], psi, omega, coleman_layout(maxwell))
    assert res.azimuth_spread() < 1e-12
    assert res.names[2:5] == ("E1 coll", "E1 cos", "E1 sin")
    # the rotating-frame matrices themselves do vary with azimuth (the check is not vacuous)
    a_rot = np.array([coleman_a(p, omega, maxwell) for p in psi])
    assert np.max(np.abs(a_rot - a_rot.mean(axis=0))) > 1e-3 * np.max(np.abs(a_rot))


@pytest.mark.parametrize("maxwell", [False, True])
def test_isotropic_mbc_eigenvalues_equal_floquet_exponents(maxwell: bool) -> None:
    omega = 3.0
    res = mbc3(coleman_a(0.4, omega, maxwell), [0.4], omega, coleman_layout(maxwell))
    lam = np.linalg.eigvals(res.a_avg)
    fl = rotor_floquet(lambda p: coleman_a(p, omega, maxwell), omega, azimuth0=0.4)
    _, diff = match_exponents(lam, fl.exponents, fl.period)
    assert np.max(np.abs(diff)) < 1e-9 * np.max(np.abs(lam))


def test_anisotropic_rotor_is_detected_by_both_checks() -> None:
    """One blade 10 % stiffer: A_NR varies with azimuth and the averaged eigenvalues are only approximate."""
    omega, scale = 3.0, (1.1, 1.0, 1.0)
    psi = azimuths(36)
    res = mbc3([coleman_a(p, omega, k_z_scale=scale) for p in psi], psi, omega, coleman_layout())
    assert res.azimuth_spread() > 1e-3
    lam = np.linalg.eigvals(res.a_avg)
    fl = rotor_floquet(lambda p: coleman_a(p, omega, k_z_scale=scale), omega, azimuth0=psi[0])
    _, diff = match_exponents(lam, fl.exponents, fl.period)
    err = np.max(np.abs(diff)) / np.max(np.abs(lam))
    assert 1e-5 < err < 2e-2


def test_general_transform_equals_bir_closed_form() -> None:
    """``T^-1 (A T - dT/dt)`` equals Bir's ``blockdiag(T1^-1) (A [[T1,0],[W T2,T1]] - [[W T2,0],[W^2 T3 + Wd T2,
    2 W T2]])`` for a second-order system with arbitrary (non-isotropic) lower rows, with rotor acceleration."""
    rng = np.random.default_rng(7)
    names = ["Yaw", "B1F1", "B2F1", "B3F1", "B1E1", "B2E1", "B3E1"]
    layout = StateLayout.second_order(names)
    n = len(names)
    a = rng.normal(size=(2 * n, 2 * n))
    a[:n] = np.hstack([np.zeros((n, n)), np.eye(n)])   # q rows of a second-order system: d/dt q = qdot
    psi, om, omd = 1.234, 1.3, 0.2
    t1, t2, t3 = np.eye(n), np.zeros((n, n)), np.zeros((n, n))
    for trip in ((1, 2, 3), (4, 5, 6)):
        for b, row in enumerate(trip):
            c, s = np.cos(psi + b * PHASE), np.sin(psi + b * PHASE)
            t1[row, :] = 0
            t1[row, list(trip)] = (1, c, s)
            t2[row, list(trip)] = (0, -s, c)
            t3[row, list(trip)] = (0, -c, -s)
    z = np.zeros((n, n))
    t1i = np.linalg.inv(t1)
    bir = np.block([[t1i, z], [z, t1i]]) @ (a @ np.block([[t1, z], [om * t2, t1]])
                                            - np.block([[om * t2, z], [om**2 * t3 + omd * t2, 2 * om * t2]]))
    res = mbc3(a, [psi], om, layout, rotor_acceleration=omd)
    np.testing.assert_allclose(res.a_nr[0], bir, rtol=0, atol=1e-12 * np.max(np.abs(bir)))
    t, tdot = state_transform(layout, psi, om, omd)
    np.testing.assert_allclose(t[:n, :n], t1, atol=1e-15)
    np.testing.assert_allclose(tdot[n:, :n], om**2 * t3 + omd * t2, atol=1e-15)


def test_result_does_not_depend_on_state_ordering() -> None:
    """A permuted state vector (e.g. kanewt's blade-major order) gives the permuted non-rotating matrices."""
    omega, psi = 2.0, azimuths(12)
    layout = coleman_layout(maxwell=True)
    mats = [coleman_a(p, omega, maxwell=True, k_z_scale=(1.0, 1.05, 0.97)) for p in psi]
    ref = mbc3(mats, psi, omega, layout)
    perm = np.random.default_rng(3).permutation(layout.n_states)   # new state i is old state perm[i]
    inv = np.argsort(perm)
    coords = tuple(Coordinate(c.name, tuple(int(inv[s]) for s in c.states)) for c in layout.coordinates)
    permuted = StateLayout(layout.n_states, coords, layout.blade_groups)
    res = mbc3([m[np.ix_(perm, perm)] for m in mats], psi, omega, permuted)
    np.testing.assert_allclose(res.a_avg, ref.a_avg[np.ix_(perm, perm)], atol=1e-12 * np.max(np.abs(ref.a_avg)))


def test_inputs_and_outputs_of_isotropic_rotor_are_azimuth_independent() -> None:
    """Blade lag moments (rotating inputs) and lag angles (rotating outputs) with hub forces and hub x."""
    omega, psi = 2.5, azimuths(9)
    layout = coleman_layout()
    mats, bs, cs, ds = [], [], [], []
    for p in psi:
        a = coleman_a(p, omega)
        mats.append(a)
        b = np.zeros((10, 5))                                  # inputs: Fx, Fy, lag moments M1, M2, M3
        b[5:10] = np.linalg.inv(coleman_mck(p, omega)[0])
        c = np.zeros((4, 10))                                  # outputs: x, zeta_1..3
        c[0, 0] = 1.0
        c[1:4, 2:5] = np.eye(3)
        bs.append(b)
        cs.append(c)
        ds.append(np.zeros((4, 5)))
    res = mbc3(mats, psi, omega, layout, b=bs, c=cs, d=ds, input_triplets=[(2, 3, 4)], output_triplets=[(1, 2, 3)])
    for arr in (res.b_nr, res.c_nr):
        assert arr is not None
        assert np.max(np.abs(arr - arr.mean(axis=0))) < 1e-12 * np.max(np.abs(arr))
    assert res.c_avg is not None
    np.testing.assert_allclose(res.c_avg[1:4, 2:5], np.eye(3), atol=1e-14)   # lag output = lag NR coordinate


def test_floquet_recovers_exponents_of_a_lyapunov_floquet_transformed_system() -> None:
    """``x = P(t) z``, ``zd = R z`` with a periodic ``P``: ``A = (Pd + P R) P^-1`` has exponents ``eig(R)``."""
    rng = np.random.default_rng(11)
    period = 1.7
    w = 2 * np.pi / period
    e1, e2 = (m / np.linalg.norm(m, 2) for m in rng.normal(size=(2, 4, 4)))
    lam_r = np.array([-0.1 + 2.0j, -0.1 - 2.0j, -0.3 + 5.0j, -0.3 - 5.0j])
    basis = rng.normal(size=(4, 4))
    blocks = np.zeros((4, 4))
    for k in (0, 2):
        blocks[k:k + 2, k:k + 2] = [[lam_r[k].real, lam_r[k].imag], [-lam_r[k].imag, lam_r[k].real]]
    r_mat = basis @ blocks @ np.linalg.inv(basis)

    def a_of_t(t: float) -> np.ndarray:
        p = np.eye(4) + 0.3 * np.sin(w * t) * e1 + 0.2 * np.cos(2 * w * t) * e2
        pd = 0.3 * w * np.cos(w * t) * e1 - 0.4 * w * np.sin(2 * w * t) * e2
        return (pd + p @ r_mat) @ np.linalg.inv(p)

    res = floquet(a_of_t, period)
    _, diff = match_exponents(lam_r, res.exponents, period)
    assert np.max(np.abs(diff)) < 1e-8
    np.testing.assert_allclose(np.sort_complex(res.multipliers), np.sort_complex(np.exp(lam_r * period)), atol=1e-9)


def test_periodic_interpolant_reproduces_a_trigonometric_polynomial() -> None:
    psi = azimuths(11, offset=0.3)
    c0, c1, s2 = np.arange(6.0).reshape(2, 3), np.ones((2, 3)), np.eye(2, 3)

    def f(p: float) -> np.ndarray:
        return c0 + c1 * np.cos(p) + s2 * np.sin(2 * p)

    interp = periodic_interpolant(psi, np.array([f(p) for p in psi]))
    for p in (0.0, 1.0, 4.0):
        np.testing.assert_allclose(interp(p), f(p), atol=1e-12)


# ---------------------------------------------------------------------------------------------------------
# mode identification


def synthetic_system(freqs_hz: dict[str, float], mixing: float = 0.05) -> tuple[np.ndarray, StateLayout]:
    """A real 8-state NR system (``TFA1`` + one flap group) whose modes are, by construction, the pure
    fixed-DOF, collective, backward- and forward-whirl motions named in ``freqs_hz`` (plus a small mixing)."""
    layout = StateLayout.second_order(["TFA1", "B1F1", "B2F1", "B3F1"])
    q_shape = {"TFA1": [1, 0, 0, 0], "F1 coll": [0, 1, 0, 0],
               "F1 FW": [0, 0, 1, -1j], "F1 BW": [0, 0, 1, 1j]}   # phase(sin) - phase(cos): -90 FW, +90 BW
    cols, lams = [], []
    for k, (name, f) in enumerate(freqs_hz.items()):
        lam = 2 * np.pi * f * (-0.02 + 1j * np.sqrt(1 - 0.02**2))
        q = np.array(q_shape[name], dtype=complex) + mixing * np.roll([1, 0.5, -0.3, 0.2j], k)
        for lk, qk in ((lam, q), (np.conj(lam), np.conj(q))):
            cols.append(np.concatenate([qk, lk * qk]))
            lams.append(lk)
    v = np.array(cols).T
    a = (v @ np.diag(lams) @ np.linalg.inv(v)).real
    return a, layout


@pytest.mark.parametrize("freqs", list(itertools.permutations([0.4, 0.9, 1.3, 2.2])))
def test_collective_and_whirl_modes_are_named_whatever_their_frequency_order(freqs: tuple[float, ...]) -> None:
    spec = dict(zip(["TFA1", "F1 coll", "F1 BW", "F1 FW"], freqs, strict=True))
    a, layout = synthetic_system(spec)
    modes = identify_modes(a, layout)
    assert len(modes) == 4
    for m in modes:
        assert m.natural_frequency_hz == pytest.approx(spec[m.name], rel=1e-10)
        assert m.damping_ratio == pytest.approx(0.02, rel=1e-9)
        assert m.participation[m.name] > 0.8
        if m.name.endswith("W"):
            assert m.whirl_phase_deg["F1"] == pytest.approx(90.0 if m.name.endswith("BW") else -90.0, abs=10.0)
    assert {m.description for m in modes} >= {"1st flap backward whirl", "1st flap forward whirl",
                                              "1st flap collective", "1st tower fore-aft"}


def test_regressing_and_advancing_lag_modes_of_a_stiff_hub() -> None:
    """Hub 1e4 times heavier and stiffer: the lag modes are those of blades on a fixed hub, at ``w_z -+ Omega``
    in the fixed frame (regressing = backward whirl, advancing = forward whirl) and ``w_z`` collective."""
    omega = 2.0
    over = dict(m_h=8.0e6, k_x=3.0e9, k_y=4.2e9, c_x=0.0, c_y=0.0, c_z=0.0)
    res = mbc3(coleman_a(0.0, omega, **over), [0.0], omega, coleman_layout())
    modes = {m.name: m for m in identify_modes(res.a_avg, coleman_layout())}
    w_z = np.sqrt((ROTOR["k_z"] + ROTOR["m"] * ROTOR["e"] * ROTOR["r"] * omega**2)
                  / (ROTOR["i_g"] + ROTOR["m"] * ROTOR["r"] ** 2))
    assert 2 * np.pi * modes["E1 BW"].natural_frequency_hz == pytest.approx(w_z - omega, rel=2e-5)
    assert 2 * np.pi * modes["E1 FW"].natural_frequency_hz == pytest.approx(w_z + omega, rel=2e-5)
    assert 2 * np.pi * modes["E1 coll"].natural_frequency_hz == pytest.approx(w_z, rel=2e-5)
    assert modes["E1 BW"].whirl_phase_deg["E1"] == pytest.approx(90.0, abs=1.0)
    assert modes["E1 FW"].whirl_phase_deg["E1"] == pytest.approx(-90.0, abs=1.0)


def test_tracking_follows_modes_over_rotor_speed_in_any_order() -> None:
    speeds_rad = np.linspace(0.5, 4.0, 8)
    rng = np.random.default_rng(5)
    sets = []
    for om in speeds_rad:
        res = mbc3(coleman_a(0.0, om), [0.0], om, coleman_layout())
        modes = identify_modes(res.a_avg, coleman_layout())
        rng.shuffle(modes)
        sets.append(modes)
    tracks = track_modes(speeds_rad * 30 / np.pi, sets)
    assert sorted(t.name for t in tracks) == ["E1 BW", "E1 FW", "E1 coll", "HubX", "HubY"]
    by = {t.name: t for t in tracks}
    for t in tracks:
        assert t.names == [t.name] * speeds_rad.size
        assert np.all(np.isfinite(t.natural_frequency_hz))
    assert np.all(np.diff(by["E1 BW"].natural_frequency_hz) < 0)   # regressing lag: w_z(Omega) - Omega
    assert np.all(np.diff(by["E1 FW"].natural_frequency_hz) > 0)
    assert mac(sets[0][0].participation, sets[0][0].participation) == pytest.approx(1.0)


# ---------------------------------------------------------------------------------------------------------
# bad input


def test_bad_inputs_raise_modal_errors() -> None:
    layout = coleman_layout()
    a = coleman_a(0.0, 1.0)
    with pytest.raises(ModalError, match="not spread evenly"):
        mbc3([a, a, a], [0.0, 0.1, 0.2], 1.0, layout)
    with pytest.raises(ModalError, match="expected 10 x 10"):
        mbc3(a[:8, :8], [0.0], 1.0, layout)
    with pytest.raises(ModalError, match="expected 2 matrices"):
        mbc3([a], [0.0, np.pi], 1.0, layout)
    with pytest.raises(ModalError, match="not in exactly one coordinate"):
        StateLayout(10, layout.coordinates[:-1], ())
    with pytest.raises(ModalError, match="blades \\[1, 2\\]"):
        StateLayout.second_order(["TFA1", "B1F1", "B2F1"])
    with pytest.raises(ModalError, match="expected 10 x 10"):
        identify_modes(np.eye(3), layout)
