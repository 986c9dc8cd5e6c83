"""Compact OpenFAST reference data in reference/openfast/."""

from __future__ import annotations

import hashlib
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from harness.errors import CaseError
from harness.paths import REPO_ROOT, SHARED_DIR
from harness.results import read_out
from harness.results.reference import load_reference, reference_case_config, reference_cases, reference_dir
from harness.verify.channels import PAPER_CHANNELS

REPO = REPO_ROOT
SHARED = SHARED_DIR / "reference" / "openfast"
CASES = ["free_decay_parked", "free_decay_spinning", "rated_steady", "rigid_rated_aero"]


def test_cases_listed() -> None:
    assert reference_cases() == CASES
    assert Path(str(reference_dir())).resolve() == REPO / "reference" / "openfast"


@pytest.mark.parametrize("case", CASES)
def test_case_loads(case: str) -> None:
    r = load_reference(case)
    assert r.metadata["backend"] == "openfast" and r.metadata["case"] == case
    assert r.metadata["case_config"]["name"] == case
    assert r.metadata["description"] == f"NREL 5MW land-based; case {case}"
    tmax = r.metadata["case_config"]["sim"]["tmax"]
    assert r.time[0] == 0.0 and r.time[-1] == tmax
    assert r.n_samples == round(tmax / 0.01) + 1
    np.testing.assert_allclose(np.diff(r.time), 0.01, atol=1e-9)
    for ch in (*PAPER_CHANNELS, "Q_TFA1", "QD_TFA1", "Q_B1F1", "QD_B1F1"):
        assert ch in r.channels
        assert np.all(np.isfinite(r[ch]))
    assert r.units["OoPDefl1"] == "(m)" and r.units["LSSTipVxa"] == "(rpm)" and r.units["NacYaw"] == "(deg)"


def test_physical_spot_checks() -> None:
    parked = load_reference("free_decay_parked")
    assert parked["OoPDefl1"][0] == 2.0 and parked["IPDefl1"][0] == 0.5 and parked["TTDspFA"][0] == 0.5
    assert np.max(np.abs(parked["RotSpeed"])) < 1.0  # GenDOF off: rotor (nearly) held
    rigid = load_reference("rigid_rated_aero")
    np.testing.assert_allclose(rigid["RotSpeed"], 12.1, rtol=1e-6)  # rotor held at 12.1 rpm
    assert np.all(rigid["OoPDefl1"] == 0.0)  # no flexible DOFs
    rated = load_reference("rated_steady")
    assert rated["RotSpeed"][0] == 12.1
    assert set(np.unique(rated["Wind1VelX"])) == {11.4}


def test_case_config_matches_copy() -> None:
    assert reference_case_config("rated_steady")["wind"]["speed"] == 11.4


def test_unknown_case() -> None:
    with pytest.raises(CaseError, match="no OpenFAST reference for case .nope.; available: free_decay_p"):
        load_reference("nope")


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/reference/openfast not available")
@pytest.mark.parametrize("case", CASES)
def test_equals_shared_out_exactly(case: str) -> None:
    src = SHARED / case / f"{case}.out"
    compact = load_reference(case)
    parsed = read_out(src)
    assert compact.names == parsed.names
    assert compact.units == parsed.units
    assert np.array_equal(compact.time.view(np.uint64), parsed.time.view(np.uint64))
    for n in parsed.names:  # bit-for-bit, including the sign of -0.0
        assert np.array_equal(compact[n].view(np.uint64), parsed[n].view(np.uint64)), n
    assert compact.metadata["source_sha256"] == hashlib.sha256(src.read_bytes()).hexdigest()
    assert (REPO / "reference" / "openfast" / f"{case}.case.json").read_bytes() == (
        SHARED / case / "case.json").read_bytes()


def test_loads_without_shared(tmp_path: Path) -> None:
    """Load every case in a fresh interpreter that refuses to open anything under ../shared."""
    code = textwrap.dedent(f"""
        import sys
        SHARED = {str(SHARED_DIR)!r}
        def guard(event, args):
            if event == "open" and isinstance(args[0], str) and args[0].startswith(SHARED):
                raise RuntimeError("opened " + args[0])
        sys.addaudithook(guard)
        from harness.results.reference import load_reference, reference_cases
        print(sum(load_reference(c).n_samples for c in reference_cases()))
    """)
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}, timeout=120)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip()) == 6001 + 6001 + 10001 + 1001


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/reference/openfast not available")
def test_conversion_reproduces_committed_file(tmp_path: Path) -> None:
    """``kanewt reference convert`` is byte-reproducible and the committed data is up to date."""
    from harness.cli import main
    from harness.results.convert import convert_case

    npz, case_json = convert_case(SHARED / "rigid_rated_aero", tmp_path)
    committed = REPO / "reference" / "openfast"
    assert npz.read_bytes() == (committed / "rigid_rated_aero.npz").read_bytes()
    assert case_json.read_bytes() == (committed / "rigid_rated_aero.case.json").read_bytes()
    assert main(["reference", "convert", "--shared", str(tmp_path / "missing")]) == 2
    assert main(["reference", "convert", "--shared", str(SHARED), "--out", str(tmp_path / "all"),
                 "rigid_rated_aero"]) == 0
    assert (tmp_path / "all" / "rigid_rated_aero.npz").read_bytes() == npz.read_bytes()
