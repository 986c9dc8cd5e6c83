"""The coupled aero-elastic run of kane_native against OpenFAST (issue: coupled simulation; aero check 1).

NRMSE over a window = RMS(kanewt - OpenFAST over the window) / (max - min of OpenFAST over the whole
record). The default run checks a shortened record; the full 100 s record runs under ``nightly``.
"""

from __future__ import annotations

import numpy as np
import pytest

from harness.physics.controller.simple_vs import SimpleVSController
from harness.results.reference import load_reference
from harness.spec import default_spec
from harness.verify.channels import PAPER_CHANNELS
from harness.verify.decay import envelope_at
from harness.verify.metrics import nrmse
from harness.verify.spectra import dominant_frequency

Q_RATED = ("Q_TFA1", "Q_TFA2", "Q_TSS1", "Q_TSS2", "Q_Yaw", "Q_DrTr", "Q_B1F1", "Q_B1E1", "Q_B1F2", "Q_B2F1",
           "Q_B2E1", "Q_B2F2", "Q_B3F1", "Q_B3E1", "Q_B3F2")


def _window(res, ref, ch, t0, t1):
    n = res.time.size
    sel = (res.time >= t0 - 1e-9) & (res.time <= t1 + 1e-9)
    return res[ch][sel], ref[ch][:n][sel]


def test_controller_regions() -> None:
    ctrl = SimpleVSController.from_spec(default_spec())
    rated = ctrl.rated_speed
    assert ctrl.torque(0.0, 1.01 * rated) == pytest.approx(47403.0)
    w2 = 0.5 * ctrl.transition_speed
    assert ctrl.torque(0.0, w2) == pytest.approx(0.025576 * (w2 * 30 / np.pi) ** 2)
    # continuity where region 2 meets the 2 1/2 ramp, and at rated speed
    w = ctrl.transition_speed
    assert ctrl.torque(0.0, w * (1 - 1e-9)) == pytest.approx(ctrl.torque(0.0, w), rel=1e-6)
    assert ctrl.torque(0.0, rated * (1 - 1e-12)) == pytest.approx(47403.0, rel=1e-6)
    assert ctrl.power(47403.0, rated) == pytest.approx(47403.0 * rated * 0.944)


@pytest.fixture(scope="module")
def rigid(simulated):
    """The 10 s record of the gates (checked here over 2..3 s)."""
    return simulated("kane_native", "rigid_rated_aero", 10.0), load_reference("rigid_rated_aero")


def test_rigid_rotor_aero_through_kane_native(rigid) -> None:
    """rigid_rated_aero: rotor coefficients and node aerodynamics of the kane_native-driven rotor."""
    res, ref = rigid
    for ch, tol in (("RtAeroCp", 0.005), ("RtAeroCt", 0.005)):
        a, b = _window(res, ref, ch, 2.0, 3.0)
        assert abs(a.mean() - b.mean()) <= tol * abs(b.mean()), ch
    fx_max = max(abs(_window(res, ref, f"B1N{k}Fx", 2.0, 3.0)[1]).max() for k in range(1, 10))
    for k in range(1, 10):
        a, b = _window(res, ref, f"B1N{k}Alpha", 2.0, 3.0)
        assert abs(a.mean() - b.mean()) <= 0.1
        a, b = _window(res, ref, f"B1N{k}AxInd", 2.0, 3.0)
        assert abs(a.mean() - b.mean()) <= 0.005
        a, b = _window(res, ref, f"B1N{k}Fx", 2.0, 3.0)
        assert abs(a.mean() - b.mean()) <= max(0.01 * abs(b.mean()), 0.01 * fx_max)


@pytest.fixture(scope="module")
def rated_short(simulated):
    """The 20 s record of the gates (``ci_tmax``), simulated once per session."""
    return simulated("kane_native", "rated_steady", 20.0), load_reference("rated_steady")


def test_rated_short_record_matches_openfast(rated_short) -> None:
    res, ref = rated_short
    bad = []
    for ch in PAPER_CHANNELS:
        tol = 0.05 if ch == "NacYaw" else 0.02
        a, b = _window(res, ref, ch, 0.0, 20.0)
        v = nrmse(a, b, float(np.ptp(ref[ch])))
        if v > tol:
            bad.append(f"{ch} {v:.4f}")
    for ch in Q_RATED:
        if np.ptp(ref[ch]) < 0.005:
            continue
        a, b = _window(res, ref, ch, 0.0, 20.0)
        v = nrmse(a, b, float(np.ptp(ref[ch])))
        if v > 0.03:
            bad.append(f"{ch} {v:.4f}")
    assert not bad, bad
    for ch in ("GenTq", "GenPwr", "RotThrust", "RotTorq", "RtAeroCp", "BldPitch1"):
        assert ch in res.names


@pytest.mark.nightly
def test_rated_full_record_matches_openfast(simulated) -> None:
    res, ref = simulated("kane_native", "rated_steady", 100.0), load_reference("rated_steady")
    bad = []
    for ch in PAPER_CHANNELS:
        tol_all, tol_late = (0.05, 0.03) if ch == "NacYaw" else (0.02, 0.01)
        rng = float(np.ptp(ref[ch]))
        for (t0, t1), tol in (((0.0, 100.0), tol_all), ((20.0, 100.0), tol_late)):
            a, b = _window(res, ref, ch, t0, t1)
            v = nrmse(a, b, rng)
            if v > tol:
                bad.append(f"{ch} NRMSE {t0:g}..{t1:g} {v:.4f} > {tol}")
        a, b = _window(res, ref, ch, 20.0, 100.0)
        fa, fb = dominant_frequency(a - a.mean(), 0.01), dominant_frequency(b - b.mean(), 0.01)
        if abs(fa - fb) > 0.01 * fb:
            bad.append(f"{ch} peak {fa:.4f} vs {fb:.4f} Hz")
    for ch in ("OoPDefl1", "TTDspFA", "LSSTipVxa", "RtAeroCp", "GenPwr"):
        a, b = _window(res, ref, ch, 20.0, 100.0)
        if abs(a.mean() - b.mean()) > 0.01 * abs(b.mean()):
            bad.append(f"{ch} mean {a.mean():.5g} vs {b.mean():.5g}")
    t = res.time
    for tq in (50.0, 100.0):
        e_k = envelope_at(t, res["TTDspSS"], tq)
        e_o = envelope_at(t, ref["TTDspSS"][: t.size], tq)
        if abs(e_k - e_o) > 0.05 * abs(e_o):
            bad.append(f"TTDspSS envelope at {tq:g} s {e_k:.5g} vs {e_o:.5g}")
    for ch in Q_RATED:
        rng = float(np.ptp(ref[ch]))
        if rng >= 0.005 and nrmse(res[ch], ref[ch][: t.size], rng) > 0.03:
            bad.append(f"{ch} NRMSE")
    for ch in ("GenPwr", "RotThrust", "RtAeroCp"):
        a, b = _window(res, ref, ch, 90.0, 100.0)
        if abs(a.mean() - b.mean()) > 0.01 * abs(b.mean()):
            bad.append(f"{ch} end mean {a.mean():.5g} vs {b.mean():.5g}")
    assert not bad, bad
