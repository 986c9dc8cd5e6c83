"""The registered backends ``kane_symbolic`` and ``lagrange_symbolic`` on the free-decay cases."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from harness.errors import CaseError
from harness.results.reference import load_reference
from harness.run.registry import available_backends
from harness.run.runner import run_backend
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.verify.metrics import nrmse

CHANNELS = ("OoPDefl1", "IPDefl1", "TTDspFA", "TTDspSS", "NacYaw")


# Derived models go to the test run's cache (conftest.py), not the user's.


@pytest.fixture(scope="module")
def spec():
    return default_spec()


@pytest.fixture(scope="module")
def parked(spec):
    case = get_case("free_decay_parked").with_sim(tmax=20.0)
    return case, run_backend("kane_symbolic", spec, case)


def test_both_backends_are_registered():
    names = available_backends()
    assert "kane_symbolic" in names and "lagrange_symbolic" in names


def test_initial_outputs_are_the_case_initial_conditions(parked):
    case, res = parked
    ini = case.initial
    for ch, val in (("OoPDefl1", ini.OoPDefl), ("IPDefl1", ini.IPDefl), ("TTDspFA", ini.TTDspFA),
                    ("TTDspSS", ini.TTDspSS), ("RotSpeed", ini.RotSpeed), ("Azimuth", ini.Azimuth)):
        assert res.channels[ch][0] == pytest.approx(val, abs=1e-9), ch
    assert res.units["OoPDefl1"] == "(m)" and res.units["RotSpeed"] == "(rpm)" and res.units["NacYaw"] == "(deg)"
    assert res.units["Q_Yaw"] == "(rad)" and res.units["QD_TFA1"] == "(m/s)"
    assert res.time[-1] == pytest.approx(case.sim.tmax)


@pytest.mark.parametrize("case_name", ["free_decay_parked", "free_decay_spinning"])
def test_free_decay_matches_openfast(spec, parked, case_name):
    """Against the OpenFAST v5 reference over the first 20 s (same ABM4 integrator and dt): NRMSE <= 0.1 %
    on the deflections and rotor speed, <= 1 % on NacYaw, whose 0.01-0.04 deg response also carries the
    exact-vs-small-slope tower-top rate difference and OpenFAST's lagged ServoDyn yaw spring."""
    case, res = parked if case_name == "free_decay_parked" else (None, None)
    if res is None:
        case = get_case(case_name).with_sim(tmax=20.0)
        res = run_backend("kane_symbolic", spec, case)
    ref = load_reference(case.name)
    n = len(res.time)
    assert np.allclose(ref.time[:n], res.time, atol=1e-9)
    for ch in (*CHANNELS, "RotSpeed"):
        r = ref.channels[ch]
        if np.ptp(r) == 0.0:
            assert np.max(np.abs(res.channels[ch] - r[:n])) <= 1e-9, ch
            continue
        err = nrmse(res.channels[ch], r[:n], float(np.ptp(r)))
        assert err <= (1e-2 if ch == "NacYaw" else 1e-3), (ch, err)


def test_lagrange_backend_gives_the_same_decay_as_the_kane_backend(spec):
    """Same kinematics, same equations: a tower-and-yaw free decay agrees to 1e-9 m."""
    base = get_case("free_decay_parked").with_sim(tmax=3.0)
    flags = {k: k in ("TwFADOF1", "TwSSDOF1", "YawDOF") for k in base.dofs}
    case = dataclasses.replace(base, dofs=flags)
    a = run_backend("lagrange_symbolic", spec, case)
    b = run_backend("kane_symbolic", spec, case)
    for ch in ("TTDspFA", "TTDspSS", "NacYaw"):
        assert np.max(np.abs(a.channels[ch] - b.channels[ch])) <= 1e-9 * max(1.0, np.ptp(b.channels[ch]))
    assert np.ptp(b.channels["NacYaw"]) > 1e-6   # the yaw DOF is excited by the side-side motion


def test_aero_cases_and_unknown_options_are_refused(spec):
    with pytest.raises(CaseError, match="aerodynamics"):
        run_backend("kane_symbolic", spec, get_case("rated_steady").with_sim(tmax=0.1))
    with pytest.raises(CaseError, match="unknown option"):
        run_backend("kane_symbolic", spec, get_case("free_decay_parked").with_sim(tmax=0.1), extra={"bogus": "1"})
    with pytest.raises(CaseError, match="method"):
        run_backend("lagrange_symbolic", spec, get_case("free_decay_parked").with_sim(tmax=0.1),
                    extra={"method": "kane_se"})
