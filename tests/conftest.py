"""Shared fixtures: the read-only ``shared/`` folder beside the repository and writable copies of its decks,
and :func:`simulated`, the session's one simulation of each (backend, case, record length).

``shared/`` (the public NREL 5MW OpenFAST deck and the OpenFAST reference runs) sits at ``../shared`` from
the repository root on developer machines and in CI. Tests that need it skip when it is absent.
"""

from __future__ import annotations

import functools
import os
import pickle
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

from harness.atomicio import FILE_LOCKS, atomic_write, exclusive_lock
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


def _run_read_only(backend: str, case_name: str, tmax: float) -> Result:
    """``backend`` on the case ``case_name`` (its turbine and case as the gates build them,
    :func:`harness.run.inputs.case_inputs`) over the first ``tmax`` s."""
    spec, case = case_inputs(case_name)
    return run_backend(backend, spec, case.with_sim(tmax=tmax))


def _shared_run(folder: Path, backend: str, case_name: str, tmax: float) -> Result:
    """The run of :func:`_run_read_only`, simulated by the first pytest-xdist worker that asks for it and read
    back (pickled: the same arrays bit for bit) by the others. A lock file per run makes a second worker wait
    for the first instead of repeating the simulation; an interrupted run leaves no result file."""
    path = folder / f"{backend}-{case_name}-{tmax!r}.pickle"
    with exclusive_lock(path.with_suffix(".lock")):
        if path.is_file():
            return pickle.loads(path.read_bytes())
        result = _run_read_only(backend, case_name, tmax)
        with atomic_write(path, "wb") as fh:
            pickle.dump(result, fh, protocol=pickle.HIGHEST_PROTOCOL)
        return result


@functools.cache
def _simulation(backend: str, case_name: str, tmax: float, share: Path | None = None) -> Result:
    """:func:`_run_read_only` once per process (once per test run with ``share``, the folder the xdist workers
    share); its arrays are read-only (shared)."""
    if share is None:
        result = _run_read_only(backend, case_name, tmax)
    else:
        result = _shared_run(share, backend, case_name, tmax)
    for array in (result.time, *result.channels.values()):
        array.flags.writeable = False
    return result


def xdist_shared_dir(tmp_path_factory: pytest.TempPathFactory, name: str) -> Path | None:
    """A folder that every pytest-xdist worker of this test run sees (the parent of the workers' base
    temporary folders), or None when the tests run in one process (or without file locks: each worker then
    simulates for itself)."""
    if not os.environ.get("PYTEST_XDIST_WORKER") or not FILE_LOCKS:
        return None
    folder = tmp_path_factory.getbasetemp().parent / name
    folder.mkdir(exist_ok=True)
    return folder


@pytest.fixture(scope="session")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str, str, float], Result]:
    """``simulated(backend, case_name, tmax)``: the result of that run, simulated once per session.

    The default-run gates (``tests/verify/test_gates.py``, each case over its ``ci_tmax``) and the backend tests
    that check the same record (e.g. kane_native and exudyn on 20 s of ``rated_steady`` and of the free decays)
    share one simulation instead of repeating it; with pytest-xdist (``make test`` runs ``-n auto``) the workers
    share it too (:func:`_shared_run`). The result is shared: its arrays are read-only.
    """
    share = xdist_shared_dir(tmp_path_factory, "kanewt-simulated")
    return functools.partial(_simulation, share=share)


ECHO_SOURCE = Path(__file__).resolve().parent / "physics" / "echo_controller.c"


@pytest.fixture(scope="session")
def echo_lib(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The echo controller DLL (``tests/physics/echo_controller.c``) built once per test process with gcc
    (the tests that call it skip without gcc)."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc not available to build the test controller")
    out = tmp_path_factory.mktemp("echo") / "libecho.so"
    subprocess.run([gcc, "-shared", "-fPIC", "-O1", "-o", str(out), str(ECHO_SOURCE)], check=True)
    return out


def _one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    """The single stderr line of a failed command (stdout must be empty, no traceback)."""
    out, err = capsys.readouterr()
    assert out == ""
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("kanewt: error: ")
    return lines[0]


@pytest.fixture()
def one_line_error() -> Callable[[pytest.CaptureFixture[str]], str]:
    """:func:`_one_line_error`: ``one_line_error(capsys)`` gives the one ``kanewt: error:`` line a failed CLI
    command printed."""
    return _one_line_error
