"""Exudyn backend, check 2: the aero-elastic rated case (shared BEM ``harness.physics.aero`` and the shared ServoDyn
simple VS controller ``harness.physics.controller.simple_vs``) against OpenFAST.

NRMSE over a window = RMS(exudyn - OpenFAST over the window) / (max - min of OpenFAST over its whole record).
Nightly: the full record, t = 20..100 s, NRMSE <= 3 % and means within 2 % for the six paper channels. Default
run: the rigid rotor (rotor coefficients) and the first 20 s of the rated case.
"""

from __future__ import annotations

import numpy as np
import pytest

from harness.results.reference import load_reference
from harness.run.registry import SimOptions, get_backend
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.verify.channels import PAPER_CHANNELS
from harness.verify.metrics import nrmse

pytest.importorskip("exudyn")  # an external program: may be absent; kanewt's own modules must import



def _run(case_name: str, tmax: float):
    case = get_case(case_name).with_sim(tmax=tmax)
    return get_backend("exudyn").simulate(default_spec(), case, SimOptions()), load_reference(case_name)


def _window(res, ref, ch: str, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
    n = res.time.size
    assert np.allclose(res.time, ref.time[:n], atol=1e-9)
    sel = (res.time >= t0 - 1e-9) & (res.time <= t1 + 1e-9)
    return res[ch][sel], ref[ch][:n][sel]


def test_rigid_rotor_coefficients_and_loads() -> None:
    """rigid_rated_aero: the Exudyn rotor state drives the shared BEM as OpenFAST's does (Cp, Ct within
    0.5 %), and the blade-root and yaw-bearing reactions of the clamped model carry those loads (within
    1 %)."""
    res, ref = _run("rigid_rated_aero", 3.0)
    for ch, tol in (("RtAeroCp", 0.005), ("RtAeroCt", 0.005), ("RootMyc1", 0.01), ("YawBrFxp", 0.01),
                    ("YawBrMxp", 0.01)):
        a, b = _window(res, ref, ch, 2.0, 3.0)
        assert abs(a.mean() - b.mean()) <= tol * abs(b.mean()), f"{ch}: {a.mean():.5g} vs {b.mean():.5g}"
    assert res["GenTq"] == pytest.approx(ref["GenTq"][: res.time.size], rel=1e-6)


def test_rated_first_20_s(simulated) -> None:
    """The start-up transient (aerodynamic loads switched on at t = 0 on the undeflected turbine): NRMSE 3 %,
    NacYaw 5 % (OpenFAST applies ServoDyn's yaw spring explicitly, from extrapolated inputs, in its loose
    coupling; here it is an implicit spring-damper, which matters in the transient, not at steady state)."""
    res, ref = simulated("exudyn", "rated_steady", 20.0), load_reference("rated_steady")  # the gates' record
    bad = []
    for ch in PAPER_CHANNELS:
        a, b = _window(res, ref, ch, 0.0, 20.0)
        v = nrmse(a, b, float(np.ptp(ref[ch])))
        if not v <= (0.05 if ch == "NacYaw" else 0.03):
            bad.append(f"{ch}: NRMSE {100 * v:.2f} %")
    assert not bad, "; ".join(bad)


@pytest.mark.nightly
def test_rated_steady_full_record(simulated) -> None:
    res, ref = simulated("exudyn", "rated_steady", 100.0), load_reference("rated_steady")
    bad = []
    for ch in PAPER_CHANNELS:
        a, b = _window(res, ref, ch, 20.0, 100.0)
        v = nrmse(a, b, float(np.ptp(ref[ch])))
        if not v <= 0.03:
            bad.append(f"{ch}: NRMSE {100 * v:.2f} %")
        if not abs(a.mean() - b.mean()) <= 0.02 * abs(b.mean()):
            bad.append(f"{ch}: mean {a.mean():.5g} vs {b.mean():.5g}")
    assert not bad, "; ".join(bad)
