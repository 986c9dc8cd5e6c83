"""Shared fixtures: the read-only ``shared/`` folder beside the repository and writable copies of its decks,
and :func:`simulated`, the session's one simulation of each (backend, case, record length).

``shared/`` (the public NREL 5MW OpenFAST deck and the OpenFAST reference runs) sits at ``../shared`` from
the repository root on developer machines and in CI. Tests that need it skip when it is absent.
"""

from __future__ import annotations

import functools
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from harness.paths import SHARED_DIR
from harness.results import Result
from harness.run.inputs import case_inputs
from harness.run.runner import run_backend

SHARED = SHARED_DIR
REFERENCE_CASES = ("rated_steady", "free_decay_parked", "free_decay_spinning", "rigid_rated_aero")


def copy_writable(src: Path, dst: Path) -> Path:
    """Copy the folder ``src`` to ``dst`` with fresh (writable) permissions; ``shared/`` is read-only."""
    for path in src.rglob("*"):
        target = dst / path.relative_to(src)
        if path.is_dir():
            target.mkdir(parents=True, exist_ok=True)
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, target)
    return dst


@pytest.fixture(params=REFERENCE_CASES)
def reference_case(request: pytest.FixtureRequest) -> str:
    """Each OpenFAST reference case in turn (``shared/reference/openfast/<case>/``)."""
    return request.param


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """``../shared`` from the repository root; skips the test when it is not there."""
    if not (SHARED / "nrel5mw" / "NREL5MW_Land.fst").is_file():
        pytest.skip(f"shared material not found at {SHARED}")
    return SHARED


@pytest.fixture(scope="session")
def nrel5mw_fst(shared_dir: Path) -> Path:
    """The public NREL 5MW land-based deck (read-only)."""
    return shared_dir / "nrel5mw" / "NREL5MW_Land.fst"


@pytest.fixture
def deck_dir(tmp_path: Path, shared_dir: Path) -> Path:
    """A writable copy of ``shared/nrel5mw``: .fst, ElastoDyn, blade, tower, AeroDyn, airfoil files, ..."""
    return copy_writable(shared_dir / "nrel5mw", tmp_path / "nrel5mw")


@pytest.fixture
def reference_deck(tmp_path: Path, shared_dir: Path) -> Callable[[str], Path]:
    """``make(case)``: the OpenFAST reference deck of ``case`` completed with the shared turbine files.

    The reference case folders hold only the files that differ between cases (``.fst``, ElastoDyn, AeroDyn,
    InflowWind, ServoDyn); the blade, tower, AeroDyn-blade and airfoil files are the ones in ``nrel5mw/``
    (see ``shared/reference/openfast/README.md``). Returns the path of the case's ``case.fst``.
    """

    def make(case: str) -> Path:
        dst = tmp_path / case
        nrel = shared_dir / "nrel5mw"
        copy_writable(nrel / "Airfoils", dst / "Airfoils")
        for name in ("Blade.dat", "Tower.dat", "AD_blade.dat"):
            shutil.copyfile(nrel / name, dst / name)
        copy_writable(shared_dir / "reference" / "openfast" / case / "deck", dst)
        return dst / "case.fst"

    return make


@functools.cache
def _simulation(backend: str, case_name: str, tmax: float) -> Result:
    """``backend`` on the case ``case_name`` (its turbine and case as the gates build them,
    :func:`harness.run.inputs.case_inputs`) over the first ``tmax`` s; its arrays are read-only (shared)."""
    spec, case = case_inputs(case_name)
    result = run_backend(backend, spec, case.with_sim(tmax=tmax))
    for array in (result.time, *result.channels.values()):
        array.flags.writeable = False
    return result


@pytest.fixture(scope="session")
def simulated() -> Callable[[str, str, float], Result]:
    """``simulated(backend, case_name, tmax)``: the result of that run, simulated once per session.

    The default-run gates (``tests/verify/test_gates.py``, each case over its ``ci_tmax``) and the backend tests
    that check the same record (e.g. kane_native and exudyn on 20 s of ``rated_steady`` and of the free decays)
    share one simulation instead of repeating it. The result is shared: its arrays are read-only.
    """
    return _simulation
