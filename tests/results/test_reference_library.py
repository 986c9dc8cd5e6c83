"""The reference library: package, user and shared references found by case, turbine and settings."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from harness.errors import CaseError
from harness.results.library import (
    REFS_ENV,
    SHARED_REFERENCE_DIR,
    find_reference,
    load_reference,
    reference_entries,
    store_reference,
)
from harness.results.reference import load_reference as load_package_reference
from harness.spec import default_spec, spec_hash
from harness.spec.cases import get_case

DEFAULT = default_spec()
DEFAULT_HASH = spec_hash(DEFAULT)
OTHER = DEFAULT.replace(drivetrain=dataclasses.replace(DEFAULT.drivetrain, DTTorDmp=1.0e7))
OTHER_HASH = spec_hash(OTHER)


@pytest.fixture(autouse=True)
def _no_env_refs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(REFS_ENV, raising=False)


def _short_result(case: str = "free_decay_parked"):
    ref = load_package_reference(case)
    return ref.window(0.0, 1.0).select(["OoPDefl1", "TTDspFA"])


def test_package_reference_found_for_the_default_turbine() -> None:
    case = get_case("rated_steady")
    entry = find_reference("rated_steady", DEFAULT, case.to_dict())
    assert entry.source == "package"
    ref = load_reference("rated_steady", DEFAULT, case.with_sim(tmax=20.0).to_dict())
    assert ref.n_samples == 10001 and "package" in ref.metadata["reference_source"]


def test_other_turbine_or_settings_are_refused_naming_the_difference() -> None:
    case = get_case("rated_steady")
    with pytest.raises(CaseError, match=f"is for turbine {DEFAULT_HASH}, not {OTHER_HASH}.*kanewt reference make"):
        find_reference("rated_steady", OTHER, case.to_dict())
    changed = case.to_dict()
    changed["wind"]["speed"] = 12.0
    with pytest.raises(CaseError, match=r"other case settings \(wind.speed: reference 11.4, case 12.0\)"):
        find_reference("rated_steady", DEFAULT, changed)
    with pytest.raises(CaseError, match="no OpenFAST reference for case 'no_such_case'"):
        find_reference("no_such_case")


def test_user_reference_round_trip_and_search_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    result = _short_result()
    case = get_case("free_decay_parked").to_dict()
    folder = store_reference(result, case, "NREL 5MW", DEFAULT_HASH, tmp_path / "refs",
                             {"openfast_version": "v5.0.0"})
    assert folder == tmp_path / "refs" / "free_decay_parked" / DEFAULT_HASH
    assert {p.name for p in folder.iterdir()} == {"free_decay_parked.out.gz", "case.json", "reference.json"}
    entry = find_reference("free_decay_parked", DEFAULT, case, refs=tmp_path / "refs")
    assert entry.source == "user"                      # user folders come before the package data
    loaded = entry.load()
    np.testing.assert_allclose(loaded["OoPDefl1"], result["OoPDefl1"], rtol=1e-6, atol=1e-12)
    assert loaded.metadata["openfast_version"] == "v5.0.0"
    monkeypatch.setenv(REFS_ENV, str(tmp_path / "refs"))
    assert find_reference("free_decay_parked", DEFAULT, case).source == "user"


def test_user_reference_for_another_turbine_is_found_by_its_hash(tmp_path: Path) -> None:
    case = get_case("free_decay_parked").to_dict()
    store_reference(_short_result(), case, "other", OTHER_HASH, tmp_path)
    assert find_reference("free_decay_parked", OTHER, case, refs=tmp_path).source == "user"
    assert find_reference("free_decay_parked", DEFAULT, case, refs=tmp_path).source == "package"


def test_an_interrupted_store_is_never_found(tmp_path: Path) -> None:
    case = get_case("free_decay_parked").to_dict()
    folder = store_reference(_short_result(), case, "other", OTHER_HASH, tmp_path)
    (folder / "reference.json").unlink()
    with pytest.raises(CaseError, match="is for turbine"):
        find_reference("free_decay_parked", OTHER, case, refs=tmp_path)


def test_damaged_user_reference_names_the_file(tmp_path: Path) -> None:
    case = get_case("free_decay_parked").to_dict()
    folder = store_reference(_short_result(), case, "other", OTHER_HASH, tmp_path)
    (folder / "reference.json").write_text("{not json")
    with pytest.raises(Exception, match="reference.json:1: invalid JSON"):
        reference_entries(tmp_path)


@pytest.mark.skipif(not SHARED_REFERENCE_DIR.is_dir(), reason="../shared/reference/openfast not available")
def test_shared_references_are_found_with_their_case_files() -> None:
    names = {e.case for e in reference_entries() if e.source == "shared"}
    assert {"rosco_16ms", "rosco_step", "turb_8ms_vs", "turb_16ms_rosco"} <= names
    entry = next(e for e in reference_entries() if e.source == "shared" and e.case == "rated_steady")
    assert entry.spec_hash() == DEFAULT_HASH      # a partial NREL 5MW deck: the embedded turbine
    doc = json.loads((SHARED_REFERENCE_DIR / "rated_steady" / "case.json").read_text())
    assert entry.settings()["wind"]["speed"] == doc["wind"]["speed"]
