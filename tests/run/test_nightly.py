"""``kanewt nightly`` on a local Dask cluster (2 worker processes on 127.0.0.1): matrix files, a run killed
part-way and resumed without recomputing or losing finished tasks, and crashing/diverging tasks recorded
as failed while the others complete."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.run.nightly import MatrixError, load_matrix, plan
from harness.run.store import ResultStore

PLUGIN = '''
import numpy as np
from harness.run.registry import Backend
from harness.results import Result


def _crash(spec, case, options):
    raise RuntimeError("boom: this test backend always fails")


def _nan(spec, case, options):
    t = np.arange(0.0, case.sim.tmax + 1e-9, case.sim.dt_out)
    x = np.cos(t)
    x[t.size // 2] = np.nan
    return Result(t, {"OoPDefl1": x}, {"OoPDefl1": "(m)"})


def backends():
    return [Backend("crasher", "raises", _crash, lambda: "0"), Backend("nanner", "NaN output", _nan, lambda: "0")]
'''


def nightly_cmd(matrix: Path, store: Path, *extra: str, workers: int = 2) -> list[str]:
    return [sys.executable, "-m", "harness.cli", "nightly", "--matrix", str(matrix), "--workers", str(workers),
            "--store", str(store), *extra]


def records(store: Path) -> dict[str, dict]:
    folder = store / "results"
    return {p.stem: json.loads(p.read_text()) for p in folder.glob("*.json")} if folder.is_dir() else {}


def live_members(pgid: int) -> list[int]:
    """Processes of group ``pgid`` that are not zombies."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(d.name))
    return out


def test_matrix_overrides_products_and_errors(tmp_path: Path) -> None:
    m = tmp_path / "m.toml"
    m.write_text("""
[[task]]
backend = "kane_native"
case = "free_decay_parked"
label = "short"
override = { sim = { tmax = 2.5 }, initial = { TTDspFA = 0.1 } }
[[product]]
backends = ["kane_native"]
cases = ["free_decay_parked", "free_decay_spinning"]
override = { sim = { tmax = 4.0 } }
""")
    matrix = load_matrix(m)
    got = [(e.backend, e.case.name, e.case.sim.tmax, e.label) for e in matrix.entries]
    assert got == [("kane_native", "free_decay_parked", 2.5, "short"),
                   ("kane_native", "free_decay_parked", 4.0, ""), ("kane_native", "free_decay_spinning", 4.0, "")]
    first = matrix.entries[0].case
    assert first.initial.TTDspFA == 0.1 and first.initial.OoPDefl == 2.0  # merged, not replaced
    states = plan(matrix, ResultStore(tmp_path / "store"))
    assert len({s.task.key for s in states}) == 3 and all(s.status == "pending" for s in states)
    m.write_text('[[task]]\nbackend = "no_such_backend"\ncase = "free_decay_parked"\n')
    with pytest.raises(Exception, match="no_such_backend"):
        load_matrix(m)
    m.write_text('[[task]]\nbackend = "kane_native"\ncase = "free_decay_parked"\ncolour = 1\n')
    with pytest.raises(MatrixError, match=r"task\[0\]: unknown key\(s\) colour"):
        load_matrix(m)
    m.write_text('[[task]]\nbackend = "kane_native"\ncase = "free_decay_parked"\n'
                 'override = { sim = { tmax = -1.0 } }\n')
    with pytest.raises(Exception, match="sim.tmax"):
        load_matrix(m)


def test_a_partly_stored_matrix_plans_only_the_missing_tasks(tmp_path: Path) -> None:
    """The resume logic without the kill (the default run's version of the test below, which runs under
    nightly): tasks finished by a worker (:func:`harness.run.store.execute`, here in-process) are planned as
    cached with their stored records, untouched, and only the others as pending; a rerun of the planning
    neither rewrites nor loses them, and each stored result is the full record."""
    from harness.run.store import execute

    tmaxes = (0.5, 1.0, 1.5)
    matrix = tmp_path / "m.toml"
    matrix.write_text("".join(f'[[task]]\nbackend = "kane_native"\ncase = "free_decay_parked"\n'
                              f"override = {{ sim = {{ tmax = {t} }} }}\n" for t in tmaxes))
    store = ResultStore(tmp_path / "store")
    states = plan(load_matrix(matrix), store)
    assert [s.status for s in states] == ["pending"] * 3
    done = [execute(s.task, store.root) for s in states[:2]]   # the run is stopped after two tasks
    assert [r["status"] for r in done] == ["ok", "ok"]
    mtimes = {s.task.key: store.record_path(s.task.key).stat().st_mtime_ns for s in states[:2]}
    again = plan(load_matrix(matrix), store)
    assert [(s.cached, s.status) for s in again] == [(True, "ok"), (True, "ok"), (False, "pending")]
    assert [s.record for s in again[:2]] == done
    assert {k: store.record_path(k).stat().st_mtime_ns for k in mtimes} == mtimes
    lengths = [float(store.load(s.task.key).time[-1]) for s in again[:2]]
    assert lengths == pytest.approx(list(tmaxes[:2]), abs=1e-9)


@pytest.mark.nightly
def test_killed_run_resumes_without_recomputing_or_losing_tasks(tmp_path: Path) -> None:
    tmaxes = (2.0, 3.0, 4.0, 5.0, 6.0)
    matrix = tmp_path / "m.toml"
    matrix.write_text("".join(f'[[task]]\nbackend = "kane_native"\ncase = "free_decay_parked"\n'
                              f"override = {{ sim = {{ tmax = {t} }} }}\n" for t in tmaxes))
    store = tmp_path / "store"
    log = (tmp_path / "first.log").open("w")
    proc = subprocess.Popen(nightly_cmd(matrix, store, "--no-reports"), cwd=tmp_path, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 150
        while not any(r["status"] == "ok" for r in records(store).values()):
            assert proc.poll() is None, (tmp_path / "first.log").read_text()
            assert time.monotonic() < deadline, "no task finished in time"
            time.sleep(0.1)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 10
    while live_members(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not live_members(proc.pid), "workers survived the kill"
    before = {k: (r, (store / "results" / f"{k}.json").stat().st_mtime_ns)
              for k, r in records(store).items()}
    assert 1 <= len(before) < len(tmaxes), "the kill must interrupt the run"
    assert all(r["status"] == "ok" for r, _ in before.values())

    rerun = subprocess.run(nightly_cmd(matrix, store, "--reports", str(tmp_path / "reports")), cwd=tmp_path,
                           capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"{len(before)} already in the store" in rerun.stdout
    assert f"{len(tmaxes) - len(before)} to run" in rerun.stdout
    after = records(store)
    assert len(after) == len(tmaxes) and all(r["status"] == "ok" for r in after.values())
    for key, (rec, mtime) in before.items():  # finished tasks were neither recomputed nor rewritten
        assert after[key] == rec
        assert (store / "results" / f"{key}.json").stat().st_mtime_ns == mtime
    st = ResultStore(store)
    lengths = sorted(float(st.load(k).time[-1]) for k in after)
    assert lengths == pytest.approx(list(tmaxes), abs=1e-9)  # every result complete and loadable
    assert (tmp_path / "reports" / "free_decay_parked" / "index.html").is_file()
    assert "gates: " in rerun.stdout and " 0 failed" in rerun.stdout.split("gates: ")[1].splitlines()[0]


def test_crashing_and_diverging_tasks_are_recorded_as_failed(tmp_path: Path) -> None:
    (tmp_path / "plugin_backends.py").write_text(PLUGIN)
    matrix = tmp_path / "m.toml"
    matrix.write_text("""
[[plugin]]
module = "plugin_backends.py"
[[task]]
backend = "crasher"
case = "free_decay_parked"
[[task]]
backend = "nanner"
case = "free_decay_parked"
override = { sim = { tmax = 2.0 } }
[[task]]
backend = "kane_native"
case = "free_decay_parked"
label = "diverging"
override = { sim = { tmax = 2.0, dt = 0.1, dt_out = 0.1 } }
[[task]]
backend = "kane_native"
case = "free_decay_parked"
label = "good"
override = { sim = { tmax = 2.0 } }
""")
    store = tmp_path / "store"
    # one worker process: what is checked is how each failure is recorded, not the spread over workers
    run = subprocess.run(nightly_cmd(matrix, store, "--no-reports", workers=1), cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 1, run.stdout + run.stderr
    recs = {r["label"]: r for r in records(store).values()}
    assert recs["good"]["status"] == "ok"
    assert recs["crasher/free_decay_parked/tmax=60"]["status"] == "failed"
    assert recs["crasher/free_decay_parked/tmax=60"]["error"]["message"] == (
        "RuntimeError: boom: this test backend always fails")
    assert "_crash" in recs["crasher/free_decay_parked/tmax=60"]["error"]["traceback"]
    nan = recs["nanner/free_decay_parked/tmax=2"]
    assert nan["status"] == "failed" and "channel OoPDefl1 is nan at t = 1.0000 s" in nan["error"]["message"]
    div = recs["diverging"]
    assert div["status"] == "failed" and "unstable" in div["error"]["message"]
    assert "1 ok, 3 failed" in run.stdout and "FAILED: diverging: SimulationError" in run.stdout
    assert len(list((store / "results").glob("*.outb"))) == 1  # only the good result is stored


def test_star_leaves_out_openfast_without_an_executable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``backends = ["*"]`` runs only the backends that can run here: with no OpenFAST executable (no
    KANEWT_OPENFAST, no ``openfast`` on PATH) the openfast backend is left out with the executable lookup's own
    reason; named explicitly it stays in the matrix (and its tasks fail with that reason)."""
    monkeypatch.delenv("KANEWT_OPENFAST", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    m = tmp_path / "m.toml"
    m.write_text('[[product]]\nbackends = ["*"]\ncases = ["free_decay_parked"]\n')
    matrix = load_matrix(m)
    assert "openfast" not in {e.backend for e in matrix.entries} and "kane_native" in {e.backend for e in
                                                                                          matrix.entries}
    assert "no OpenFAST executable found" in matrix.left_out["openfast"]
    m.write_text('[[product]]\nbackends = ["openfast", "kane_native"]\ncases = ["free_decay_parked"]\n')
    assert {e.backend for e in load_matrix(m).entries} == {"openfast", "kane_native"}
    exe = tmp_path / "openfast"                    # an executable on PATH makes it part of "*" again (found,
    exe.write_text("#!/bin/sh\nexit 0\n")          # not yet run: the version probe happens when a task runs)
    exe.chmod(0o755)
    m.write_text('[[product]]\nbackends = ["*"]\ncases = ["free_decay_parked"]\n')
    matrix = load_matrix(m)
    assert "openfast" in {e.backend for e in matrix.entries} and not matrix.left_out
