"""``kanewt nightly --scheduler tcp://...`` against a real Dask cluster: a ``dask scheduler`` and two ``dask worker``
processes started from the venv's ``bin`` on 127.0.0.1 (not a LocalCluster), sharing the results store folder.
The tasks run in the worker processes, every result is stored and complete, and a second run computes nothing.

Nightly: the cluster's Python processes cost about 27 CPU-s (kernels already in numba's cache). The default
run keeps the same path through a LocalCluster (tests/run/test_nightly.py: failed tasks recorded, only good
results stored) and the planning of a partly stored matrix; what only this test adds is ``--scheduler`` (a
``Client`` on an existing address)."""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from harness.paths import REPO_ROOT
from harness.run.store import ResultStore

REPO = REPO_ROOT
BIN = Path(sys.executable).parent
TMAXES = (2.0, 2.5, 3.0, 3.5)  # records long enough for the spectral gates of free_decay_parked
_ADDRESS = re.compile(r"Scheduler at:\s*(tcp://127\.0\.0\.1:\d+)")


def _env() -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        env[var] = "1"
    return env


def _wait_for(predicate: object, what: str, log: Path, timeout: float = 90.0) -> object:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()  # type: ignore[operator]
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"{what} within {timeout:g} s; log:\n{log.read_text() if log.is_file() else ''}")


def _stop(proc: subprocess.Popen) -> None:
    """SIGTERM the process group (a worker's nanny and its worker process), then SIGKILL what is left."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _ancestors(pid: int) -> set[int]:
    """``pid`` and its parent processes (from /proc)."""
    found = set()
    while pid > 1 and pid not in found:
        found.add(pid)
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            break
        pid = int(stat.rsplit(")", 1)[1].split()[1])
    return found


@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """A scheduler (its port chosen by the OS and read from its log) and two single-threaded workers."""
    procs: list[subprocess.Popen] = []
    try:
        log = tmp_path / "scheduler.log"
        with open(log, "w") as fh:
            procs.append(subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                           "--no-dashboard"], cwd=tmp_path, env=_env(), stdout=fh,
                                          stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True))

        def address() -> str | None:
            m = _ADDRESS.search(log.read_text())
            return m.group(1) if m else None

        addr = str(_wait_for(address, "the scheduler did not print its address", log))
        for i in (1, 2):
            folder = tmp_path / f"worker{i}"  # each worker in its own folder: the store is found by its path
            folder.mkdir()
            with open(folder / "worker.log", "w") as fh:
                procs.append(subprocess.Popen(
                    [str(BIN / "dask"), "worker", addr, "--nthreads", "1", "--nworkers", "1", "--host", "127.0.0.1",
                     "--no-dashboard", "--name", f"kanewt-test-{i}", "--local-directory", str(folder)],
                    cwd=folder, env=_env(), stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                    start_new_session=True))
        for i in (1, 2):
            _wait_for(lambda i=i: "Registered to" in (tmp_path / f"worker{i}" / "worker.log").read_text(),
                      f"worker {i} did not register", tmp_path / f"worker{i}" / "worker.log")
        yield addr, procs[1:]
    finally:
        for proc in reversed(procs):
            _stop(proc)


@pytest.mark.nightly
def test_nightly_on_a_scheduler_and_two_worker_processes(tmp_path: Path,
                                                        dask_cluster: tuple[str, list[subprocess.Popen]]) -> None:
    addr, workers = dask_cluster
    matrix = tmp_path / "m.toml"
    matrix.write_text("".join(f'[[task]]\nbackend = "kane_native"\ncase = "free_decay_parked"\n'
                              f"override = {{ sim = {{ tmax = {t} }} }}\n" for t in TMAXES))
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "harness.cli", "nightly", "--matrix", str(matrix), "--scheduler", addr,
           "--store", str(store), "--no-reports"]
    first = subprocess.run(cmd, cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=400)
    assert first.returncode == 0, first.stdout + first.stderr
    assert f"running {len(TMAXES)} task(s) on {addr}" in first.stdout

    records = {p.stem: json.loads(p.read_text()) for p in (store / "results").glob("*.json")}
    assert len(records) == len(TMAXES) and all(r["status"] == "ok" for r in records.values())
    ran_in = set()
    for rec in records.values():  # every task ran in a process of one of the two workers, none in the client
        owners = [i for i, w in enumerate(workers) if w.pid in _ancestors(int(rec["pid"]))]
        assert len(owners) == 1, (rec["pid"], [w.pid for w in workers])
        ran_in.add(owners[0])
    assert ran_in == {0, 1}  # both workers took tasks
    lengths = sorted(float(ResultStore(store).load(k).time[-1]) for k in records)
    assert lengths == pytest.approx(list(TMAXES), abs=1e-9)  # each result complete and loadable

    mtimes = {p.name: p.stat().st_mtime_ns for p in (store / "results").iterdir()}
    second = subprocess.run(cmd, cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=200)
    assert second.returncode == 0, second.stdout + second.stderr
    assert f"{len(TMAXES)} already in the store" in second.stdout and "0 to run" in second.stdout
    assert "running" not in second.stdout  # no task was submitted
    assert {p.name: p.stat().st_mtime_ns for p in (store / "results").iterdir()} == mtimes
