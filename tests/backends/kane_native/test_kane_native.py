"""kane_native: structural model checks (issue: kane_native, checks 1-3, 5, 6 and bad input).

NRMSE = RMS(kanewt - OpenFAST) / (max - min of OpenFAST over the whole record).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from backends.kane_native.linearize import modes
from backends.kane_native.model import KaneModel
from backends.kane_native.run import modes_for_case
from backends.kane_native.simulate import build, simulate, simulate_adaptive
from harness.errors import SimulationError
from harness.physics.structure import turbine_parameters
from harness.results.reference import load_reference
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.spec.dofs import DOF_NAMES, NDOF
from harness.verify.channels import PAPER_CHANNELS
from harness.verify.metrics import nrmse
from harness.verify.spectra import dominant_frequency

CI_SECONDS = 20.0


def _q_channels(ref) -> list[str]:
    return [f"Q_{d}" for d in DOF_NAMES if d != "GeAz" and f"Q_{d}" in ref.names and np.ptp(ref[f"Q_{d}"]) >= 0.005]


@pytest.fixture(scope="module", params=["free_decay_parked", "free_decay_spinning"])
def decay(request, simulated):
    """The first 20 s (the gates' record, simulated once per session)."""
    return request.param, simulated("kane_native", request.param, CI_SECONDS), load_reference(request.param)


def _check_decay(res, ref, tmax: float) -> None:
    n = res.time.size
    assert np.allclose(res.time, ref.time[:n])
    failures = []
    for ch in PAPER_CHANNELS + tuple(_q_channels(ref)):
        tol = 0.05 if ch == "NacYaw" else 0.02
        value = nrmse(res[ch], ref[ch][:n], float(np.ptp(ref[ch])))
        if not value <= tol:
            failures.append(f"{ch}: NRMSE {value:.4f} > {tol}")
    for ch in _q_channels(ref):
        f_k = dominant_frequency(res[ch], 0.01)
        f_o = dominant_frequency(ref[ch][:n], 0.01)
        if not abs(f_k - f_o) <= 0.005 * f_o:
            failures.append(f"{ch}: dominant peak {f_k:.4f} Hz vs OpenFAST {f_o:.4f} Hz")
    assert not failures, "; ".join(failures)


def test_free_decay_matches_openfast(decay) -> None:
    _, res, ref = decay
    _check_decay(res, ref, CI_SECONDS)


@pytest.mark.nightly
@pytest.mark.parametrize("case_name", ["free_decay_parked", "free_decay_spinning"])
def test_free_decay_matches_openfast_full(case_name: str, simulated) -> None:
    res, ref = simulated("kane_native", case_name, 60.0), load_reference(case_name)
    _check_decay(res, ref, 60.0)


def test_mass_matrix_symmetric_positive_definite() -> None:
    params = turbine_parameters(default_spec())
    model = KaneModel(params, pitch=np.deg2rad(3.0))
    rng = np.random.default_rng(1)
    scale_q = np.array([0.5, 0.02, 0.5, 0.02, 0.1, np.pi, 0.01] + [2.0, 0.5, 0.2] * 3)
    scale_u = np.array([0.3, 0.05, 0.3, 0.05, 0.02, 1.3, 0.05] + [2.0, 1.0, 0.5] * 3)
    for _ in range(100):
        q = rng.uniform(-1, 1, NDOF) * scale_q
        u = rng.uniform(-1, 1, NDOF) * scale_u
        m = model.mass_matrix(q, u)
        assert np.max(np.abs(m - m.T)) <= 1e-12 * np.max(np.abs(m))
        assert np.linalg.eigvalsh(0.5 * (m + m.T)).min() > 0.0


def _undamped(spec):
    return spec.replace(blade=dataclasses.replace(spec.blade, BldFlDmp=(0.0, 0.0), BldEdDmp=(0.0,)),
                        tower=dataclasses.replace(spec.tower, TwrFADmp=(0.0, 0.0), TwrSSDmp=(0.0, 0.0)),
                        drivetrain=dataclasses.replace(spec.drivetrain, DTTorDmp=0.0),
                        yaw=dataclasses.replace(spec.yaw, YawDamp=0.0))


def test_energy_conserved_without_damping() -> None:
    """Kinetic + strain + gravitational energy of the undamped spinning decay is constant (DOP853)."""
    case = get_case("free_decay_spinning").with_sim(tmax=20.0, dt_out=0.1)
    t, x, model = simulate_adaptive(_undamped(default_spec()), case, rtol=1e-10, atol=1e-12)
    energy = np.array([model.energy(s[:NDOF], s[NDOF:])["total"] for s in x])
    kinetic0 = model.energy(x[0, :NDOF], x[0, NDOF:])["kinetic"]
    assert kinetic0 > 1e7  # the rotor really spins
    assert np.max(np.abs(energy - energy[0])) <= 1e-6 * abs(energy[0])


def test_energy_never_increases_with_damping() -> None:
    case = get_case("free_decay_spinning").with_sim(tmax=10.0, dt_out=0.05)
    t, x, model = simulate_adaptive(default_spec(), case, rtol=1e-10, atol=1e-12)
    energy = np.array([model.energy(s[:NDOF], s[NDOF:])["total"] for s in x])
    steps = np.diff(energy)
    assert np.all(steps <= 1e-9 * abs(energy[0])), steps.max()
    assert energy[-1] < energy[0] - 1e5  # and damping really dissipates (J)


def test_modes_match_openfast_spectral_peaks() -> None:
    """Every dominant spectral peak of the OpenFAST parked decay's Q_* channels is a linearized mode (1 %)."""
    found = [m.frequency_hz for m in modes_for_case(default_spec(), get_case("free_decay_parked"))]
    ref = load_reference("free_decay_parked")
    for ch in _q_channels(ref):
        f_ref = dominant_frequency(ref[ch], 0.01)
        nearest = min(found, key=lambda f: abs(f - f_ref))
        assert abs(nearest - f_ref) <= 0.01 * f_ref, (ch, f_ref, nearest)


@pytest.mark.parametrize("dof,ratio,freq", [
    ("TFA1", ("tower", "TwrFADmp", 0), ("tower", "freq_fa", 0)),
    ("TFA2", ("tower", "TwrFADmp", 1), ("tower", "freq_fa", 1)),
    ("TSS1", ("tower", "TwrSSDmp", 0), ("tower", "freq_ss", 0)),
    ("TSS2", ("tower", "TwrSSDmp", 1), ("tower", "freq_ss", 1)),
    ("B1F1", ("blade", "BldFlDmp", 0), ("blade", "freq", 0)),
    ("B1F2", ("blade", "BldFlDmp", 1), ("blade", "freq", 2)),
    ("B1E1", ("blade", "BldEdDmp", 0), ("blade", "freq", 1)),
])
def test_isolated_mode_damping_reproduces_spec(dof: str, ratio, freq) -> None:
    """ElastoDyn defines C = 2 zeta K / w_1 with w_1 the uncoupled frequency without tip/top mass, so an
    isolated mode of frequency f has damping ratio zeta * f / f_1 (gravity off: the stiffness is K)."""
    spec = default_spec()
    params = turbine_parameters(spec)
    model = KaneModel(params, [dof], gravity=0.0)
    (mode,) = modes(model)
    zeta_spec = getattr(getattr(spec, ratio[0]), ratio[1])[ratio[2]] / 100.0
    f1 = getattr(getattr(params, freq[0]), freq[1])[freq[2]]
    assert mode.damping_ratio == pytest.approx(zeta_spec * mode.frequency_hz / f1, rel=1e-4)


@pytest.mark.nightly
def test_abm4_converged_in_dt_full() -> None:
    _check_convergence(60.0)


def test_abm4_converged_in_dt() -> None:
    _check_convergence(10.0)


def _check_convergence(tmax: float) -> None:
    """ABM4 alone (``coupling = "monolithic"``: ServoDyn's yaw moment from the current state) is converged at
    dt = 0.005 s: halving dt changes the paper channels by NRMSE < 1e-4 (measured <= 7.8e-6 over 10 s). With
    OpenFAST's loose coupling the yaw spring's moment lags (ServoDyn's output from the extrapolated yaw,
    interpolated over the step; kane_native reproduces OpenFAST's free decays with it to 1e-8): a second-order
    error in dt that shows in NacYaw (measured 2.2e-3, and 5.4e-4 for dt/2 against dt/4); everything else
    changes by < 1e-3 (measured <= 4.8e-5)."""
    spec = default_spec()
    case = get_case("free_decay_spinning").with_sim(tmax=tmax)
    for coupling, bound, yaw_bound in (("monolithic", 1e-4, 1e-4), ("loose", 1e-3, 5e-3)):
        coarse = simulate(spec, case, coupling=coupling)
        fine = simulate(spec, case.with_sim(dt=0.0025), coupling=coupling)
        for ch in PAPER_CHANNELS:
            rng = float(np.ptp(fine[ch]))
            assert nrmse(coarse[ch], fine[ch], rng) < (yaw_bound if ch == "NacYaw" else bound), (coupling, ch)


def test_diverging_run_stops_with_a_clear_message() -> None:
    case = get_case("free_decay_parked").with_sim(tmax=5.0, dt=0.1, dt_out=0.1)
    with pytest.raises(SimulationError, match=r"step \d+, t = "):
        simulate(default_spec(), case)


def test_initial_conditions_follow_elastodyn() -> None:
    setup = build(default_spec(), get_case("free_decay_parked"))
    q = setup.x0[:NDOF]
    assert q[DOF_NAMES.index("TFA1")] == 0.5
    assert q[DOF_NAMES.index("TSS1")] == -0.3          # q_TSS along -y
    assert q[DOF_NAMES.index("GeAz")] == pytest.approx(1.5 * np.pi)   # Azimuth 0 -> -pi/2 wrapped
    res = simulate(default_spec(), get_case("free_decay_parked").with_sim(tmax=0.02))
    assert res["OoPDefl1"][0] == pytest.approx(2.0, abs=1e-12)
    assert res["IPDefl1"][0] == pytest.approx(0.5, abs=1e-12)
    assert res["TTDspSS"][0] == pytest.approx(0.3, abs=1e-12)


def test_cli_refuses_unstable_case_and_writes_no_file(tmp_path, capsys) -> None:
    from harness.cli import main

    case = tmp_path / "too_coarse.toml"
    case.write_text('name = "too_coarse"\n[aero]\nenabled = false\n[control]\nVSContrl = 0\n'
                    '[initial]\nOoPDefl = 2.0\nTTDspFA = 0.5\n[sim]\ntmax = 5.0\ndt = 0.1\ndt_out = 0.1\n')
    out = tmp_path / "x.out"
    code = main(["simulate", "--backend", "kane_native", "--case", str(case), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert "non-finite" in err or "exceed" in err
    assert "step" in err and "t = " in err
    assert "Traceback" not in err
    assert not out.exists()
