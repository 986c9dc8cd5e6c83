"""BEM solver: Ning's guarantee, momentum-theory limits, Buhl continuity, AeroDyn rules, and the compiled
kernel (``bem_solve``) against the independent numpy reference (``bem_solve_reference``)."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from test_aero_data import needs_shared, nrel5mw_polars, read_ad_blade

from harness.physics.aero.bem import EPS_PHI, BEMOptions, Stations, bem_solve, low_tsr_weight
from harness.physics.aero.bem_reference import (
    axial_induction,
    bem_solve_reference,
    residual,
    skew_correction,
    solve_phi,
)
from harness.physics.aero.polars import Polar, PolarSet

#: the compiled solve and the numpy reference (same arguments and result)
SOLVERS = {"numba": bem_solve, "numpy": bem_solve_reference}

TIP, HUB = 63.0, 1.5


_THIN_ALPHA = np.array([-180.0, -20.0, 20.0, 180.0])
_THIN_CL = 2.0 * np.pi * np.deg2rad(np.array([0.0, -20.0, 20.0, 0.0]))


def _thin_airfoil() -> PolarSet:
    """Linear lift Cl = 2 pi alpha (|alpha| <= 20 deg, tapering to 0 at +-180), no drag."""
    return PolarSet([Polar(_THIN_ALPHA, _THIN_CL, np.zeros(4), np.zeros(4))])


def _nrel(n_blades: int = 3):
    b = read_ad_blade()
    return b, Stations.from_blade(b["span"], b["chord"], b["twist"], b["af"], HUB, n_blades)


@functools.cache
def _nrel_and_polars():
    return _nrel(), nrel5mw_polars()


# ---------------------------------------------------------------- (b) Ning's guarantee
@needs_shared
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tsr=st.floats(1.0, 20.0), pitch_deg=st.floats(-5.0, 30.0), backend=st.sampled_from(["numba", "numpy"]))
def test_every_station_converges_for_any_tsr_and_pitch(tsr: float, pitch_deg: float, backend: str) -> None:
    (blade, sta), pol = _nrel_and_polars()
    r = HUB + blade["span"]
    vx = np.full(sta.chord.shape, 11.4)
    vy = vx * tsr * r / TIP
    theta = sta.twist + np.deg2rad(pitch_deg)
    opts = BEMOptions()
    sol = SOLVERS[backend](vx, vy, r, theta, sta, pol, opts, tsr=tsr)
    for arr in (sol.phi_state, sol.phi, sol.a, sol.ap, sol.cx, sol.cy, sol.w):
        assert np.all(np.isfinite(arr))
    # every node has a valid BEM solution (hub/tip nodes: AeroDyn's fixed inductions, f = 0)
    assert sol.valid.all()
    assert np.max(np.abs(sol.residual)) < 1e-10
    ind = residual(sol.phi_state, vx, vy, r, theta, sta, pol, opts)
    assert np.max(np.abs(ind.f)) < 1e-10


# ---------------------------------------------------------------- (c) limits
@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("tsr", [4.0, 7.0, 10.0])
def test_no_loss_no_drag_matches_classic_momentum_theory(tsr: float, backend: str) -> None:
    """F = 1, drag and wake rotation off: a = kappa/(1+kappa) and the annulus momentum balance holds,
    and a matches an independent scalar solve of the classic equations a = 1/(4 sin^2 phi/(sigma' Cn) + 1)."""
    pol = _thin_airfoil()
    span = np.linspace(5.0, 60.0, 12)
    chord = np.full(span.size, 1.2)  # low solidity: lightly loaded annuli
    sta = Stations.from_blade(span, chord, np.full(span.size, 2.0), np.zeros(span.size, int), HUB, 3)
    opts = BEMOptions(tip_loss=False, hub_loss=False, tan_ind=False, skew_correction=False)
    r = HUB + span
    vx = np.full(sta.chord.shape, 10.0)
    vy = vx * tsr * r / TIP
    sol = SOLVERS[backend](vx, vy, r, sta.twist, sta, pol, opts, tsr=tsr)
    assert sol.valid.all() and np.all(sol.F == 1.0)
    phi = sol.phi_state
    cn = pol.lookup(0, phi - sta.twist)[0] * np.cos(phi)
    sigma = 3 * sta.chord / (2 * np.pi * r)
    kappa = sigma * cn / (4 * np.sin(phi) ** 2)
    np.testing.assert_allclose(sol.a, kappa / (1 + kappa), rtol=1e-12)
    assert np.all((sol.a > 0.0) & (sol.a < 0.4))
    # axial momentum of the annulus: sigma' cn (W/Vx)^2 = 4 a (1 - a), W = Vx (1 - a) / sin(phi)
    np.testing.assert_allclose(sigma * cn * (sol.w / vx) ** 2, 4 * sol.a * (1 - sol.a), rtol=1e-9)
    for idx in np.ndindex(phi.shape):
        s, lam, th = sigma[idx], vy[idx] / vx[idx], sta.twist[idx]

        def g(a: float, s=s, lam=lam, th=th) -> float:
            ph = np.arctan2(1 - a, lam)
            cl = np.interp(np.rad2deg(ph - th), _THIN_ALPHA, _THIN_CL)
            return a - 1.0 / (4 * np.sin(ph) ** 2 / (s * cl * np.cos(ph)) + 1.0)

        assert sol.a[idx] == pytest.approx(brentq(g, 1e-9, 0.39, xtol=1e-15), abs=1e-9)


@pytest.mark.parametrize("F", [1.0, 0.8, 0.5, 0.2, 0.05, 1e-4])
def test_buhl_correction_is_continuous_with_momentum_at_the_switch(F: float) -> None:
    k_sw = 2.0 / 3.0
    dk = 1e-9
    a_lo, _ = axial_induction(k_sw, F)
    a_hi, _ = axial_induction(k_sw * (1 + dk), F)
    assert float(a_lo) == pytest.approx(0.4, abs=1e-15)
    assert float(a_hi) == pytest.approx(0.4, abs=1e-8)
    # slope continuity: da/dk of momentum theory is 1/(1+k)^2 = 0.36 (Buhl curvature ~ 1/F: small h)
    h = 1e-6 * F
    slope_lo = (axial_induction(k_sw, F)[0] - axial_induction(k_sw - h, F)[0]) / h
    slope_hi = (axial_induction(k_sw + h, F)[0] - axial_induction(k_sw, F)[0]) / h
    assert float(slope_lo) == pytest.approx(0.36, rel=1e-4)
    assert float(slope_hi) == pytest.approx(float(slope_lo), rel=1e-3)
    # Buhl tends to 1 only as k -> infinity; propeller brake a = k / (k - 1)
    a_big, valid = axial_induction(1e9, F)
    assert 0.9 < float(a_big) < 1.0 and bool(valid)
    a_brk, valid_brk = axial_induction([0.5, 3.0], F, momentum=False)
    np.testing.assert_allclose(a_brk, [-1.0, 1.5])
    assert valid_brk.tolist() == [False, True]


def test_momentum_k_below_minus_one_is_invalid() -> None:
    a, valid = axial_induction([-0.5, -1.5], 1.0)
    np.testing.assert_allclose(a, [-1.0, 3.0])
    assert valid.tolist() == [True, False]


# ---------------------------------------------------------------- AeroDyn rules
@needs_shared
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_hub_and_tip_nodes_have_aerodyn_fixed_inductions(backend: str) -> None:
    blade, sta = _nrel()
    pol = nrel5mw_polars()
    r = HUB + blade["span"]
    vx = np.full(sta.chord.shape, 11.4)
    vy = 1.2671 * r * np.ones_like(vx)
    sol = SOLVERS[backend](vx, vy, r, sta.twist, sta, pol, BEMOptions(), chi0=0.0, tsr=7.0)
    for j in (0, 18):
        assert np.all(sol.a[:, j] == 1.0) and np.all(sol.ap[:, j] == 0.0)
        np.testing.assert_allclose(sol.phi[:, j], 0.0, atol=1e-15)  # atan2(Vx (1 - a), ...) = 0
        np.testing.assert_allclose(sol.alpha[:, j], -sta.twist[:, j], atol=1e-15)
    # with tip loss off the tip node is an ordinary BEM node
    sol2 = SOLVERS[backend](vx, vy, r, sta.twist, sta, pol, BEMOptions(tip_loss=False), tsr=7.0)
    assert 0.0 < sol2.a[0, 18] < 0.6


@needs_shared
def test_warm_start_reuses_the_previous_phi_and_numba_agrees_with_numpy() -> None:
    blade, sta = _nrel()
    pol = nrel5mw_polars()
    rng = np.random.default_rng(7)
    r = HUB + blade["span"]
    vx = 11.4 + rng.uniform(-2, 2, sta.chord.shape)
    vy = 1.2671 * r * (1 + rng.uniform(-0.1, 0.1, sta.chord.shape))
    theta = sta.twist + np.deg2rad(rng.uniform(-2, 8, sta.chord.shape))
    psi = rng.uniform(0, 2 * np.pi, (3, 1))
    kw = dict(chi0=np.deg2rad(8.0), psi_skew=psi, r_over_R=r / r[-1], tsr=7.0)
    s_np = bem_solve_reference(vx, vy, r, theta, sta, pol, BEMOptions(), **kw)
    s_nb = bem_solve(vx, vy, r, theta, sta, pol, BEMOptions(), **kw)
    for name in ("phi_state", "phi", "alpha", "a", "ap", "w", "cl", "cd", "cm", "cx", "cy"):
        np.testing.assert_allclose(getattr(s_nb, name), getattr(s_np, name), rtol=0, atol=1e-9, err_msg=name)
    assert (s_nb.valid == s_np.valid).all()
    warm = solve_phi(
        vx,
        vy,
        r,
        theta,
        sta,
        pol,
        BEMOptions(),
        phi_prev=s_np.phi_state,
        valid_prev=s_np.valid,
    )
    assert warm.n_eval == 1
    np.testing.assert_array_equal(warm.phi, s_np.phi_state)
    cold = solve_phi(vx, vy, r, theta, sta, pol, BEMOptions())
    assert cold.n_eval > 3


def test_zero_velocity_special_cases_follow_aerodyn() -> None:
    pol = _thin_airfoil()
    sta = Stations.from_blade([0.0, 10.0, 20.0, 30.0], [1.0] * 4, [0.0] * 4, [0] * 4, HUB, 3)
    vx = np.array([[5.0, 0.0, 5.0, 5.0]] * 3)
    vy = np.array([[10.0, 10.0, 0.0, -0.0005]] * 3)
    r = HUB + np.array([0.0, 10.0, 20.0, 30.0])
    for solve in SOLVERS.values():
        sol = solve(vx, vy, r, 0.0, sta, pol, BEMOptions(tip_loss=False))
        np.testing.assert_allclose(sol.phi_state[:, 1], 0.0)  # Vx = 0: phi = 0
        np.testing.assert_allclose(sol.phi_state[:, 2:], np.pi / 2)  # Vy = 0: phi = +pi/2 for Vx > 0
        assert sol.valid.all()
    sol = solve_phi(vx, vy, r, 0.0, sta, pol, BEMOptions(tip_loss=False))
    np.testing.assert_allclose(sol.phi[:, 1], 0.0)
    np.testing.assert_allclose(sol.phi[:, 2:], np.pi / 2)
    assert sol.valid.all()


def test_region_search_finds_propeller_brake_and_falls_back_to_geometric_phi() -> None:
    """Negative lift at positive phi pushes the root into the [-pi/4, -eps] region (brake solutions
    with k > 1 are valid); a node without any valid root keeps the geometric phi with a = a' = 0."""
    pol = PolarSet([Polar([-180, 180], [-3.0, -3.0], [0.0, 0.0], [0.0, 0.0])])  # constant Cl = -3
    sta = Stations.from_blade([10.0, 20.0], [4.0, 4.0], [0.0, 0.0], [0, 0], HUB, 3)
    r = HUB + np.array([10.0, 20.0])
    vx = np.full((3, 2), 10.0)
    vy = np.full((3, 2), 30.0)
    for solve in SOLVERS.values():
        opts = BEMOptions(tip_loss=False, hub_loss=False, skew_correction=False)
        sol = solve(vx, vy, r, 0.0, sta, pol, opts)
        ind = residual(sol.phi_state, vx, vy, r, 0.0, sta, pol, opts)
        for idx in np.ndindex(vx.shape):
            if sol.valid[idx]:
                assert abs(ind.f[idx]) < 1e-10 and ind.valid[idx]
            else:
                assert sol.phi_state[idx] == pytest.approx(np.arctan2(vx[idx], vy[idx]))
                assert sol.a[idx] == 0.0 and sol.ap[idx] == 0.0


def test_skew_correction_formula_and_low_tsr_fade() -> None:
    a = np.array([0.3, 0.3, 0.3, 0.2])
    chi0 = np.deg2rad(10.0)
    psi = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi / 2])
    rr = np.array([1.0, 0.5, 0.5, 1.0])
    a_s, chi = skew_correction(a, chi0, psi, rr)
    chi_w = (0.6 * a + 1) * chi0
    np.testing.assert_allclose(chi, chi_w)
    np.testing.assert_allclose(a_s, a * (1 + 15 * np.pi / 32 * np.tan(chi_w / 2) * rr * np.sin(psi)))
    assert a_s[0] == pytest.approx(0.3) and a_s[1] > 0.3 > a_s[2]
    big, chi_big = skew_correction(0.5, np.deg2rad(80.0), np.pi / 2, 1.0)  # chi = 104 deg > 90: tan -> 1
    assert float(big) == pytest.approx(0.5 * (1 + 15 * np.pi / 32))
    assert float(chi_big) == pytest.approx(np.deg2rad(104.0))
    assert low_tsr_weight(0.5) == 0.0 and low_tsr_weight(1.0) == 0.0
    assert low_tsr_weight(1.5) == pytest.approx(0.5) and low_tsr_weight(-1.5) == pytest.approx(0.5)
    assert low_tsr_weight(2.0) == 1.0 and low_tsr_weight(9.0) == 1.0


def test_eps_phi_is_aerodyn_bemt_epsilon2() -> None:
    assert EPS_PHI == pytest.approx(10 * np.sqrt(np.finfo(float).eps))


@needs_shared
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1))
def test_arbitrary_inflow_never_raises_and_backends_agree(seed: int) -> None:
    """Reverse flow, negative rotation, large pitch: finite results, |f| < 1e-10 wherever AeroDyn's
    rules admit a BEM solution, and the numba kernel reproduces the numpy reference."""
    (blade, sta), pol = _nrel_and_polars()
    rng = np.random.default_rng(seed)
    r = HUB + blade["span"]
    vx = rng.uniform(-20.0, 20.0, sta.chord.shape)
    vy = rng.uniform(-100.0, 100.0, sta.chord.shape)
    theta = np.deg2rad(rng.uniform(-30.0, 90.0, sta.chord.shape))
    kw = dict(chi0=0.3, psi_skew=rng.uniform(0, 2 * np.pi, (3, 1)), r_over_R=r / r[-1], tsr=5.0)
    s_np = bem_solve_reference(vx, vy, r, theta, sta, pol, BEMOptions(), **kw)
    s_nb = bem_solve(vx, vy, r, theta, sta, pol, BEMOptions(), **kw)
    for s in (s_np, s_nb):
        assert all(np.all(np.isfinite(getattr(s, n))) for n in ("phi", "a", "ap", "w", "cx", "cy", "cm"))
        assert np.all(np.abs(s.residual[s.valid]) < 1e-10)
    assert (s_np.valid == s_nb.valid).all()
    np.testing.assert_allclose(s_nb.phi_state, s_np.phi_state, atol=1e-8)
    np.testing.assert_allclose(s_nb.cx, s_np.cx, atol=1e-7)
