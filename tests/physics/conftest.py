"""Fixtures of the physics tests: the OpenFAST v5 Campbell reference (``shared/reference/openfast/campbell_6rpm``)."""

from __future__ import annotations

import tarfile
from pathlib import Path

import pytest

from harness.paths import SHARED_DIR

CAMPBELL = SHARED_DIR / "reference" / "openfast" / "campbell_6rpm"


@pytest.fixture(scope="module")
def campbell_ref() -> Path:
    """The reference folder (``rpm6.0.lin.tar.gz``, ``freq.txt``); skips when ``shared/`` is absent."""
    if not (CAMPBELL / "rpm6.0.lin.tar.gz").is_file() or not (CAMPBELL / "freq.txt").is_file():
        pytest.skip(f"OpenFAST Campbell reference not found at {CAMPBELL.resolve()}")
    return CAMPBELL


@pytest.fixture(scope="module")
def lin_dir(campbell_ref: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The 36 ``case.<k>.lin`` files of the 6 rpm linearization, extracted to a temporary folder."""
    dst = tmp_path_factory.mktemp("rpm6_lin")
    with tarfile.open(campbell_ref / "rpm6.0.lin.tar.gz") as tar:
        if hasattr(tarfile, "data_filter"):   # Python >= 3.11.4: refuse links and paths outside dst
            tar.extractall(dst, filter="data")
        else:
            tar.extractall(dst)
    return dst
