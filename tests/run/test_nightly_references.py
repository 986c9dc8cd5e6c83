"""OpenFAST in the nightly: the results store keys an openfast run by its deck and the OpenFAST version (never by
kanewt's physics sources), and a case without a reference gets one from the openfast task of the same run,
against which the other backends are then compared; a second run computes and stores nothing."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import backends.openfast.executable as exe_mod
import harness.deck.writer as writer_mod
import harness.run.store as store_mod
from harness.paths import REPO_ROOT
from harness.run.nightly import MatrixError, load_matrix
from harness.run.store import make_task
from harness.spec import default_spec, spec_hash
from harness.spec.cases import case_from_dict, get_case

REPO = REPO_ROOT
CASE = get_case("rated_steady").with_sim(tmax=2.0)


def live_executable() -> Path:
    """The OpenFAST executable of ``$KANEWT_OPENFAST`` or ``openfast`` on PATH (the backend's own lookup); skips
    the test, saying how to point kanewt at one, when there is none."""
    from backends.openfast.executable import find_executable
    from harness.errors import KanewtError

    try:
        return find_executable()
    except KanewtError as exc:
        pytest.skip(str(exc))


# ------------------------------------------------------------------------------------------- store keys
def test_openfast_key_ignores_kanewt_physics_sources(monkeypatch: pytest.MonkeyPatch) -> None:
    spec = default_spec()
    native, openfast = make_task("kane_native", CASE, spec), make_task("openfast", CASE, spec)
    monkeypatch.setattr(store_mod, "_fingerprint_files", lambda paths: "physics sources edited")
    assert make_task("kane_native", CASE, spec).key != native.key    # an edited model is rerun
    assert make_task("openfast", CASE, spec).key == openfast.key     # OpenFAST's result does not depend on it
    assert openfast.identity["code"] != native.identity["code"]


def test_openfast_key_follows_case_version_and_written_deck(monkeypatch: pytest.MonkeyPatch) -> None:
    spec = default_spec()
    key = make_task("openfast", CASE, spec).key
    assert make_task("openfast", CASE, spec).key == key                           # deterministic
    assert make_task("openfast", CASE.with_sim(tmax=3.0), spec).key != key         # another record length
    windier = CASE.to_dict()
    windier["wind"]["speed"] = 12.0
    assert make_task("openfast", case_from_dict(windier, "test"), spec).key != key  # other physics

    monkeypatch.setattr(exe_mod, "version", lambda: "v5.0.1")
    assert make_task("openfast", CASE, spec).key != key                            # another OpenFAST
    monkeypatch.undo()

    write = writer_mod.write_deck

    def changed_writer(*args: object, **kwargs: object) -> Path:  # a writer edit that changes a written file
        fst = write(*args, **kwargs)
        ed = fst.parent / "kanewt_ElastoDyn.dat"
        ed.write_text(ed.read_text() + "\n")
        return fst

    monkeypatch.setattr(writer_mod, "write_deck", changed_writer)
    assert make_task("openfast", CASE, spec).key != key


def test_matrix_refs_must_be_a_folder_name(tmp_path: Path) -> None:
    m = tmp_path / "m.toml"
    m.write_text('refs = "my_refs"\n[[task]]\nbackend = "openfast"\ncase = "free_decay_parked"\n')
    assert load_matrix(m).refs == str(tmp_path / "my_refs")
    m.write_text('refs = 3\n[[task]]\nbackend = "openfast"\ncase = "free_decay_parked"\n')
    with pytest.raises(MatrixError, match="'refs' must be a folder name"):
        load_matrix(m)


# ------------------------------------------------------------------------------------- live: fill-in
def test_live_nightly_makes_the_missing_reference_then_compares_with_it(tmp_path: Path) -> None:
    exe = live_executable()
    (tmp_path / "new_case.toml").write_text('name = "nightly_new_case"\n[wind]\nspeed = 10.0\n'
                                            '[initial]\nRotSpeed = 11.0\n')
    matrix = tmp_path / "m.toml"
    matrix.write_text('[[product]]\nbackends = ["kane_native", "openfast"]\ncases = ["new_case.toml"]\n'
                      'override = { sim = { tmax = 1.0 } }\n')
    store = tmp_path / "store"
    env = dict(os.environ, PYTHONPATH=str(REPO), KANEWT_OPENFAST=str(exe))
    env.pop("KANEWT_REFS", None)
    cmd = [sys.executable, "-m", "harness.cli", "nightly", "--matrix", str(matrix), "--workers", "1", "--store",
           str(store), "--reports", str(tmp_path / "reports")]
    first = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=400)
    assert first.returncode == 0, first.stdout + first.stderr
    done = [line for line in first.stdout.splitlines() if line.startswith("  [")]
    assert done[0].startswith("  [1/2] openfast/nightly_new_case"), first.stdout  # the reference runs first
    folder = store / "references" / "nightly_new_case" / spec_hash(default_spec())
    assert f"stored the openfast run openfast/nightly_new_case/tmax=1 as the reference of nightly_new_case in " \
           f"{folder}" in first.stdout
    prov = json.loads((folder / "reference.json").read_text())
    records = {r["backend"]: r for r in (json.loads(p.read_text()) for p in (store / "results").glob("*.json"))}
    assert prov["store_key"] == records["openfast"]["key"] and prov["openfast_version"].startswith("v5")

    metrics = json.loads((tmp_path / "reports" / "nightly_new_case" / "metrics.json").read_text())
    assert [e["backend"] for e in metrics["entries"]] == ["kane_native"]  # the reference is not compared with itself
    nrmse = {o["channel"]: o["value"] for c in metrics["compare"]["comparisons"] for o in c["outcomes"]
             if o["metric"] == "nrmse"}
    assert len(nrmse) == 6 and max(nrmse.values()) < 1e-2, nrmse  # measured at most 2.0e-3 (1 s record)
    assert f"user reference nightly_new_case ({folder})" in metrics["compare"]["reference"]["reference_source"]

    mtime = (folder / "reference.json").stat().st_mtime_ns
    second = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=400)
    assert second.returncode == 0, second.stdout + second.stderr
    assert "2 already in the store" in second.stdout and "0 to run" in second.stdout
    assert "stored the openfast run" not in second.stdout
    assert (folder / "reference.json").stat().st_mtime_ns == mtime
