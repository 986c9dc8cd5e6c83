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


def _inertia_forces(bp, omega, q0, qd, shortening: bool) -> np.ndarray:
    """(f_modal (3), F (3), M (3)) of -m p'' at t = 0, body frame = inertial frame at t = 0."""

    def local(q):
        x3 = bp.r_nodes - (0.5 * np.einsum("a,abj,b->j", q, bp.axred, q) if shortening else 0.0)
        return np.stack([q @ bp.phi, q @ bp.psi, x3], axis=-1)

    def pos(t):
        return local(q0 + qd * t) @ _rotation(omega, t).T

    acc = (pos(H) - 2.0 * pos(0.0) + pos(-H)) / H**2
    force = -bp.elem_mass[:, None] * acc                                  # (N, 3)
    s = np.einsum("abj,b->aj", bp.axred, q0) if shortening else np.zeros_like(bp.phi)
    partial = np.stack([bp.phi, bp.psi, -s], axis=-1)                     # (3 modes, N, 3)
    modal = np.einsum("ajx,jx->a", partial, force)
    return np.concatenate([modal, force.sum(axis=0), np.cross(local(q0), force).sum(axis=0)])


def _coriolis_part(bp, omega, q0, qd, shortening: bool) -> np.ndarray:
    f = lambda w, v: _inertia_forces(bp, w, q0, v, shortening)  # noqa: E731
    return 0.25 * (f(omega, qd) - f(-omega, qd) - f(omega, -qd) + f(-omega, -qd))


@pytest.mark.parametrize("seed", [0, 1])
def test_terms_equal_elastodyn_kinematics_minus_linear_ffrf(blade, seed) -> None:
    rng = np.random.default_rng(seed)
    omega = np.array([1.27, 0.3, 0.2]) * rng.uniform(0.5, 1.5, 3)        # rad/s, body frame
    q0 = rng.normal(0.0, [2.0, 0.8, 0.3])                                # m: F1, E1, F2
    qd = rng.normal(0.0, [1.5, 0.8, 0.5])                                # m/s
    missing = _coriolis_part(blade, omega, q0, qd, True) - _coriolis_part(blade, omega, q0, qd, False)
    cor = axial_coriolis(blade)
    modal = cor.gyroscopic(omega[None], q0[None])[0] @ qd
    force, moment = cor.frame_loads(omega[None], q0[None], qd[None])
    got = np.concatenate([modal, force[0], moment[0]])
    scale = np.abs(missing).reshape(3, 3).max(axis=1).repeat(3)
    assert np.all(scale > 0.0)
    err = np.abs(got - missing) / scale
    assert err.max() <= REL_TOL, err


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


def test_no_terms_without_spin_and_no_pitch_rate_in_the_shortening_terms(blade) -> None:
    """omega = 0 (parked) gives no Coriolis terms, so the parked results are unchanged; omega along the span
    (a pitch rate, which ElastoDyn with PitchDOF = False does not have) leaves G and F at zero."""
    cor = axial_coriolis(blade)
    q, qd = np.array([[1.0, 0.5, 0.2]]), np.array([[0.7, -0.4, 0.1]])
    force, moment = cor.frame_loads(np.zeros((1, 3)), q, qd)
    assert np.abs(cor.gyroscopic(np.zeros((1, 3)), q)).max() == 0.0
    assert np.abs(force).max() == 0.0
    assert np.abs(moment).max() == 0.0
    pitch_rate = np.array([[0.0, 0.0, 0.3]])
    force, _ = cor.frame_loads(pitch_rate, q, qd)
    assert np.abs(cor.gyroscopic(pitch_rate, q)).max() == 0.0
    assert np.abs(force).max() == 0.0


def test_step_terms_are_the_body_frame_terms_in_inertial_components(blade) -> None:
    """The per-step kernel: K_G from (omega_perp^2, e_z . j3), the damping matrix -G and F, M rotated to the
    inertial frame, for blades in arbitrary orientations."""
    from backends.exudyn.stiffening import blade_state_factors, blade_stiffening

    p = turbine_parameters(default_spec())
    stiff = blade_stiffening(blade, p.spec.rotor.HubRad, 9.80665)
    cor = axial_coriolis(blade)
    rng = np.random.default_rng(5)
    rots = np.array([_rotation(rng.normal(size=3), 1.0) for _ in range(3)])
    omega, q, qd = rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    k_geo, damping, f_in, m_in = cor.step_terms(stiff, omega, rots, q, qd)
    w_b = np.einsum("kxa,kx->ka", rots, omega)
    gyro, force, moment = cor.evaluate(w_b, q, qd)
    for k in range(3):
        expected = stiff.matrix(*blade_state_factors(omega[k], rots[k][:, 2]))
        np.testing.assert_allclose(k_geo[k], expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_allclose(damping, -gyro, rtol=1e-12)
    np.testing.assert_allclose(f_in, np.einsum("kxa,ka->kx", rots, force), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(m_in, np.einsum("kxa,ka->kx", rots, moment), rtol=1e-12, atol=1e-9)
