"""Exudyn modal blades: the Coriolis terms of ElastoDyn's axial shortening (backends.exudyn.stiffening).

The reference is independent of the implemented formulas: ElastoDyn's node positions in a frame spinning at a
constant omega, ``p_J(t) = R(t) x_J(q0 + qd t)`` with ``x_J = (Phi_J q, Psi_J q, r_J - 1/2 q^T A_J q)``,
differentiated twice in time by central differences; the generalized inertia forces ``-sum m_J p''_J . dp_J/dx``
(modes: partial velocities ``(Phi_a, Psi_a, -(A_J q)_a)``; frame: translation and rotation about the root),
their part odd in omega and odd in qd (the Coriolis part), minus the same for the linear FFRF kinematics
``x_J = (Phi_J q, Psi_J q, r_J)`` that Exudyn's ``ObjectFFRFreducedOrder`` already carries.
"""

from __future__ import annotations

import numpy as np
import pytest

from backends.exudyn.stiffening import axial_coriolis
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec

H = 1e-3       # s, finite-difference step (the error is O(H^2) of a smooth motion)
REL_TOL = 1e-6


@pytest.fixture(scope="module")
def blade():
    return turbine_parameters(default_spec()).blade


def _rotation(omega: np.ndarray, t: float) -> np.ndarray:
    """exp(t [omega]x) by Rodrigues' formula."""
    angle = float(np.linalg.norm(omega)) * t
    if angle == 0.0:
        return np.eye(3)
    k = omega / np.linalg.norm(omega)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx


def _generalized_forces(bp, motion: dict, shortening: bool) -> np.ndarray:
    """(f_modal (3), F (3), M (3)) of the node forces m (g - p'') at t = 0, body frame = inertial at t = 0:
    ``p(t) = 1/2 a0 t^2 + R(t) x(q(t))``, ``R(t) = exp([t omega + 1/2 t^2 alpha]x)`` (angular velocity omega and
    acceleration alpha at t = 0), ``q(t) = q + qd t + 1/2 qdd t^2``."""
    q0, qd, qdd = motion["q"], motion["qd"], motion["qdd"]

    def local(q):
        x3 = bp.r_nodes - (0.5 * np.einsum("a,abj,b->j", q, bp.axred, q) if shortening else 0.0)
        return np.stack([q @ bp.phi, q @ bp.psi, x3], axis=-1)

    def pos(t):
        rot = _rotation(t * motion["omega"] + 0.5 * t * t * motion["alpha"], 1.0)
        return 0.5 * motion["acc0"] * t * t + local(q0 + qd * t + 0.5 * qdd * t * t) @ rot.T

    acc = (pos(H) - 2.0 * pos(0.0) + pos(-H)) / H**2
    force = bp.elem_mass[:, None] * (motion["grav"] - acc)                # (N, 3)
    s = np.einsum("abj,b->aj", bp.axred, q0) if shortening else np.zeros_like(bp.phi)
    partial = np.stack([bp.phi, bp.psi, -s], axis=-1)                     # (3 modes, N, 3)
    modal = np.einsum("ajx,jx->a", partial, force)
    return np.concatenate([modal, force.sum(axis=0), np.cross(local(q0), force).sum(axis=0)])


def _motion(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    return {"omega": np.array([1.27, 0.3, 0.2]) * rng.uniform(0.5, 1.5, 3),     # rad/s
            "alpha": rng.normal(0.0, 0.2, 3),                                  # rad/s^2
            "acc0": rng.normal(0.0, 2.0, 3),                                   # m/s^2
            "grav": np.array([0.0, 0.0, -9.80665]) @ _rotation(rng.normal(size=3), 1.0),
            "q": rng.normal(0.0, [2.0, 0.8, 0.3]),                             # m: F1, E1, F2
            "qd": rng.normal(0.0, [1.5, 0.8, 0.5]),                            # m/s
            "qdd": rng.normal(0.0, [3.0, 2.0, 2.0])}                           # m/s^2


def _missing(bp, motion: dict) -> np.ndarray:
    """ElastoDyn's generalized forces minus the linear FFRF's."""
    return _generalized_forces(bp, motion, True) - _generalized_forces(bp, motion, False)


def _flip(motion: dict, w_sign: float, v_sign: float) -> dict:
    """Only omega and qd, the rest zero: their odd-odd part is the Coriolis part."""
    z = np.zeros(3)
    return {"omega": w_sign * motion["omega"], "alpha": z, "acc0": z, "grav": z, "q": motion["q"],
            "qd": v_sign * motion["qd"], "qdd": z}


@pytest.mark.parametrize("seed", [0, 1])
def test_modal_coriolis_equals_elastodyn_kinematics_minus_linear_ffrf(blade, seed) -> None:
    motion = _motion(seed)
    parts = [_missing(blade, _flip(motion, ws, vs)) for ws, vs in ((1, 1), (-1, 1), (1, -1), (-1, -1))]
    odd = 0.25 * (parts[0] - parts[1] - parts[2] + parts[3])
    cor = axial_coriolis(blade)
    got = cor.gyroscopic(motion["omega"][None], motion["q"][None])[0] @ motion["qd"]
    err = np.abs(got - odd[:3]) / np.abs(odd[:3]).max()
    assert np.abs(odd[:3]).max() > 0.0
    assert err.max() <= REL_TOL, err


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_frame_loads_equal_elastodyn_kinematics_minus_linear_ffrf(blade, seed) -> None:
    """F and M: every inertia and gravity term of the shortening (spin, angular and root acceleration,
    gravity, modal accelerations), against finite-differenced node positions."""
    motion = _motion(seed)
    missing = _missing(blade, motion)
    cor = axial_coriolis(blade)
    keys = ("omega", "alpha", "acc0", "grav", "q", "qd", "qdd")
    force, moment = cor.frame_loads(*(motion[k][None] for k in keys))
    for got, want in ((force[0], missing[3:6]), (moment[0], missing[6:])):
        err = np.abs(got - want) / np.abs(want).max()
        assert np.abs(want).max() > 0.0
        assert err.max() <= 10 * REL_TOL, err


def test_modal_coupling_is_gyroscopic(blade) -> None:
    """G is skew-symmetric: the modal Coriolis forces do no work on the modal rates, qd^T G qd = 0."""
    cor = axial_coriolis(blade)
    rng = np.random.default_rng(3)
    g = cor.gyroscopic(rng.normal(size=(4, 3)), rng.normal(size=(4, 3)))
    np.testing.assert_allclose(g, -np.swapaxes(g, -1, -2), atol=0.0)
    qd = rng.normal(size=(4, 3))
    power = np.einsum("ka,kab,kb->k", qd, g, qd)
    assert np.all(np.abs(power) <= 1e-12 * np.abs(g).max() * np.abs(qd).max() ** 2)
    assert np.abs(g).max() > 0.0


def test_no_coriolis_without_spin_and_none_from_a_pitch_rate(blade) -> None:
    """omega = 0 (parked) and omega along the span (a pitch rate, which ElastoDyn with PitchDOF = False does
    not have) give G = 0; an undeflected blade at rest relative to its frame (q = qd = 0) gets no shortening
    loads at all."""
    cor = axial_coriolis(blade)
    q = np.array([[1.0, 0.5, 0.2]])
    for omega in (np.zeros((1, 3)), np.array([[0.0, 0.0, 0.3]])):
        assert np.abs(cor.gyroscopic(omega, q)).max() == 0.0
    rng = np.random.default_rng(7)
    vec = [rng.normal(size=(1, 3)) for _ in range(4)]
    force, moment = cor.frame_loads(*vec, np.zeros((1, 3)), np.zeros((1, 3)), rng.normal(size=(1, 3)))
    assert np.abs(force).max() == 0.0
    assert np.abs(moment).max() == 0.0


def test_step_terms_are_the_body_frame_terms_in_inertial_components(blade) -> None:
    """The per-step kernel: K_G from (omega_perp^2, e_z . j3) plus the root acceleration's axial force,
    the damping matrix -G and F, M rotated to the inertial frame, for blades in arbitrary orientations."""
    from backends.exudyn.stiffening import blade_state_factors, blade_stiffening

    p = turbine_parameters(default_spec())
    g, hub_rad = 9.80665, p.spec.rotor.HubRad
    stiff = blade_stiffening(blade, hub_rad, g)
    cor = axial_coriolis(blade)
    rng = np.random.default_rng(5)
    rots = np.array([_rotation(rng.normal(size=3), 1.0) for _ in range(3)])
    omega, alpha, acc0, q, qd, qdd = (rng.normal(size=(3, 3)) for _ in range(6))
    k_geo, damping, f_in, m_in = cor.step_terms(stiff, hub_rad, g, omega, alpha, acc0, rots, q, qd, qdd)

    def body(v):
        return np.einsum("kxa,kx->ka", rots, v)

    grav = body(np.tile([0.0, 0.0, -g], (3, 1)))
    gyro, force, moment = cor.evaluate(body(omega), body(alpha), body(acc0), grav, q, qd, qdd)
    for k in range(3):
        w_perp_sq, up = blade_state_factors(omega[k], rots[k][:, 2])
        expected = stiff.matrix(w_perp_sq, up) - (body(acc0)[k, 2] + w_perp_sq * hub_rad) * stiff.k_mass
        np.testing.assert_allclose(k_geo[k], expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_allclose(damping, -gyro, rtol=1e-12)
    np.testing.assert_allclose(f_in, np.einsum("kxa,ka->kx", rots, force), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(m_in, np.einsum("kxa,ka->kx", rots, moment), rtol=1e-12, atol=1e-9)


def test_root_acceleration_axial_force_is_the_k_mass_term(blade) -> None:
    """K_mass = sum m_J A_J: a root acceleration a towards the tip (no spin, no gravity) loads node J with
    -m_J a along the span, so K_G = sum A_J (F_J . j3) = -a K_mass."""
    from backends.exudyn.stiffening import blade_stiffening

    stiff = blade_stiffening(blade, 1.5, 9.80665)
    expected = np.einsum("j,abj->ab", blade.elem_mass, blade.axred)
    np.testing.assert_allclose(stiff.k_mass, expected, rtol=1e-14)
    np.testing.assert_allclose(stiff.k_grav, -9.80665 * stiff.k_mass, rtol=1e-14)
