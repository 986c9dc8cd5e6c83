"""``kanewt bench`` side by side (harness/run/bench.py, bench_results.py, machine.py, bench_cold.py).

Timings are never asserted: the backends are replaced by recorders (their wall times are whatever the
machine gives, only their structure is checked) or the result documents are synthetic.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

import harness.run.bench as bench
from harness.cli.bench import bench as bench_cmd
from harness.errors import KanewtError
from harness.physics.controller.errors import ControllerLoadError
from harness.run.bench_cold import _cold_env, cold_command
from harness.run.bench_cold import main as cold_main
from harness.run.bench_results import (
    SCHEMA,
    check_result,
    compare_results,
    latest_result,
    previous_result,
    save_result,
    stored_results,
)
from harness.run.machine import FINGERPRINT_KEYS, machine_fingerprint, machine_info


class FakeBackend:
    def __init__(self, name: str) -> None:
        self.name = name

    def version(self) -> str:
        return f"{self.name}-1"


def install_fakes(monkeypatch: pytest.MonkeyPatch, names: tuple[str, ...], calls: list[tuple[str, float]],
                  unsupported: tuple[str, ...] = ()) -> None:
    """Backends ``names`` that record (backend, tmax) per run instead of simulating."""
    fakes = {n: FakeBackend(n) for n in names}

    def fake_run(name: str, spec: Any, case: Any, quiet: bool = True, extra: Any = None) -> None:
        if name in unsupported:
            raise NotImplementedError(f"{name}: the Bladed-DLL controller is not wired in yet")
        calls.append((name, case.sim.tmax))

    monkeypatch.setattr(bench, "available_backends", lambda: fakes)
    monkeypatch.setattr(bench, "get_backend", lambda n: fakes[n])
    monkeypatch.setattr(bench, "run_backend", fake_run)


def result_doc(fingerprint: str, created: str, medians: dict[tuple[str, str], float], tmax: float = 100.0
               ) -> dict[str, Any]:
    """A synthetic result of the schema with the given medians (three identical repeats each)."""
    rows = [{"case": c, "backend": b, "tmax_s": tmax, "walls_s": [m, m, m], "median_s": m, "min_s": m, "max_s": m,
             "spread_s": 0.0, "sim_per_wall": tmax / m, "openfast_speedup": None} for (c, b), m in medians.items()]
    return {"schema": SCHEMA, "created": created, "git_commit": "abc", "machine": {"hostname": "h"},
            "fingerprint": fingerprint, "software": {}, "load_average": {"before": [0.1], "after": [0.2]},
            "settings": {"warmup": "w"}, "openfast": {"measured": False}, "rows": rows, "skipped": [], "cold": []}


# --------------------------------------------------------------------------------------------- running
def test_run_alternates_the_backends_and_writes_the_schema(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[str, float]] = []
    install_fakes(monkeypatch, ("kane_native", "exudyn", "reduced"), calls)
    monkeypatch.setattr(bench, "openfast_status", lambda: (None, "no OpenFAST executable found (test)"))
    settings = bench.BenchSettings(cases=("rated_steady",), backends=("kane_native", "exudyn", "reduced"),
                                   tmax=2.0, repeats=3)
    doc = check_result(bench.run_bench(settings))
    # warm-up: 10 steps of dt = 5 ms untimed per backend, then repeat r runs the list rotated by r
    warm = [c for c in calls if c[1] == pytest.approx(10 * 0.005)]
    timed = [c[0] for c in calls if c[1] == 2.0]
    assert len(warm) == 3
    assert timed == ["kane_native", "exudyn", "reduced", "exudyn", "reduced", "kane_native",
                     "reduced", "kane_native", "exudyn"]
    assert [(r["backend"], len(r["walls_s"]), r["tmax_s"]) for r in doc["rows"]] == [
        ("kane_native", 3, 2.0), ("exudyn", 3, 2.0), ("reduced", 3, 2.0)]
    assert all(r["openfast_speedup"] is None for r in doc["rows"])  # OpenFAST was not requested
    assert doc["openfast"]["measured"] is False
    assert doc["fingerprint"] == machine_fingerprint(machine_info())
    assert len(doc["load_average"]["before"]) == 3 and len(doc["load_average"]["after"]) == 3
    assert {"python", "numpy", "numba", "exudyn"} <= set(doc["software"])
    assert doc["machine"]["usable_cores"] >= 1 and doc["machine"]["cpu_model"]
    assert "numba compilation is not in the timed runs" in doc["settings"]["warmup"]
    assert doc["created"] <= doc["finished"] and len(doc["git_commit"]) >= 7


def test_openfast_without_an_executable_is_skipped_with_the_reason(monkeypatch: pytest.MonkeyPatch,
                                                                   tmp_path: Path) -> None:
    monkeypatch.delenv("KANEWT_OPENFAST", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # no openfast on PATH
    version, reason = bench.openfast_status()
    assert version is None and "no OpenFAST executable found" in reason and "KANEWT_OPENFAST" in reason
    calls: list[tuple[str, float]] = []
    install_fakes(monkeypatch, ("kane_native", "openfast"), calls)
    monkeypatch.setattr(bench, "openfast_status", lambda: (version, reason))
    doc = bench.run_bench(bench.BenchSettings(cases=("rated_steady",), backends=("kane_native", "openfast"),
                                              tmax=1.0, repeats=1))
    assert doc["skipped"] == [{"case": "rated_steady", "backend": "openfast", "reason": reason}]
    assert doc["openfast"] == {"measured": False, "version": None, "reason": reason}
    assert [r["backend"] for r in doc["rows"]] == ["kane_native"] and doc["rows"][0]["openfast_speedup"] is None
    assert all(name != "openfast" for name, _ in calls)  # never started


def test_unsupported_backends_and_missing_cases_are_skipped(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[str, float]] = []
    install_fakes(monkeypatch, ("kane_native", "exudyn"), calls, unsupported=("exudyn",))
    doc = bench.run_bench(bench.BenchSettings(cases=("rated_steady", "no_such_case"),
                                              backends=("kane_native", "exudyn"), tmax=1.0, repeats=1))
    reasons = {(s["case"], s["backend"]): s["reason"] for s in doc["skipped"]}
    assert reasons[("rated_steady", "exudyn")].startswith("unsupported: not implemented: exudyn")
    assert reasons[("no_such_case", None)].startswith("case not found: unknown case 'no_such_case'")
    assert [(r["case"], r["backend"]) for r in doc["rows"]] == [("rated_steady", "kane_native")]


def test_a_rosco_case_without_rosco_is_skipped(monkeypatch: pytest.MonkeyPatch, shared_dir: Path) -> None:
    import harness.physics.controller.rosco as rosco

    def absent(*_args: Any, **_kw: Any) -> None:
        raise ControllerLoadError("the ROSCO controller (Python distribution 'rosco') is not installed")

    monkeypatch.setattr(rosco, "find_rosco", absent)
    (bc,) = bench.resolve_cases(["rosco_16ms"], tmax=5.0)
    assert bc.case is None and bc.reason is not None and bc.reason.startswith("ROSCO is not available: the ROSCO")


def test_speedup_only_against_openfast_of_the_same_run() -> None:
    cases = {bc.name: bc for bc in bench.resolve_cases(["rated_steady"], tmax=10.0)}
    walls = {("rated_steady", "kane_native"): [2.0, 2.2, 1.8], ("rated_steady", "openfast"): [9.0, 8.0, 10.0]}
    rows = {r["backend"]: r for r in bench._rows(cases, walls)}
    assert rows["kane_native"]["openfast_speedup"] == pytest.approx(9.0 / 2.0, rel=1e-12)
    assert rows["openfast"]["openfast_speedup"] == pytest.approx(1.0, rel=1e-12)
    assert rows["kane_native"]["spread_s"] == pytest.approx(0.4, rel=1e-12)
    assert rows["kane_native"]["sim_per_wall"] == pytest.approx(10.0 / 2.0, rel=1e-12)
    (alone,) = bench._rows(cases, {("rated_steady", "kane_native"): [2.0]})
    assert alone["openfast_speedup"] is None


def test_bad_settings_are_refused() -> None:
    with pytest.raises(KanewtError, match="--repeats must be at least 1"):
        bench.run_bench(bench.BenchSettings(repeats=0))
    with pytest.raises(KanewtError, match="--tmax must be positive"):
        bench.run_bench(bench.BenchSettings(tmax=-1.0))
    assert bench.backend_order(["a", "b", "c"], 4) == ["b", "c", "a"]


# ----------------------------------------------------------------------------------- results and regressions
def test_regressions_are_flagged_above_ten_percent_either_side() -> None:
    old = result_doc("f", "2026-12-17T01:00:00+00:00", {("c", "a"): 10.0, ("c", "b"): 10.0, ("c", "x"): 10.0,
                                                         ("c", "y"): 10.0, ("c", "gone"): 1.0})
    new = result_doc("f", "2026-12-17T02:00:00+00:00", {("c", "a"): 10.9, ("c", "b"): 11.1, ("c", "x"): 9.1,
                                                         ("c", "y"): 8.9, ("c", "added"): 1.0})
    got = {c.backend: (round(c.change, 9), c.status) for c in compare_results(old, new)}
    assert got == {"a": (0.09, "same"), "b": (0.11, "regression"), "x": (-0.09, "same"), "y": (-0.11, "faster")}
    other_length = result_doc("f", "2026-12-17T03:00:00+00:00", {("c", "b"): 50.0}, tmax=20.0)
    assert compare_results(old, other_length) == []  # 20 s records are not compared with 100 s ones
    assert [c.status for c in compare_results(old, new, threshold=0.2)] == ["same"] * 4


def test_previous_result_is_the_newest_older_one_of_the_same_machine(tmp_path: Path) -> None:
    here = machine_fingerprint(machine_info())
    a = save_result(result_doc(here, "2026-12-17T01:00:00+00:00", {("c", "k"): 1.0}), tmp_path)
    save_result(result_doc("elsewhere", "2026-12-17T02:00:00+00:00", {("c", "k"): 9.0}), tmp_path)
    (tmp_path / "20261217T025959Z.json").write_text("{not json")  # ignored, never compared
    new = result_doc(here, "2026-12-17T03:00:00+00:00", {("c", "k"): 1.2})
    b = save_result(new, tmp_path)
    assert [p.name for p in stored_results(tmp_path)] == ["20261217T010000Z.json", "20261217T020000Z.json",
                                                           "20261217T025959Z.json", "20261217T030000Z.json"]
    prev = previous_result(tmp_path, new, exclude=b)
    assert prev is not None and prev[0] == a
    assert latest_result(tmp_path, here)[0] == b  # type: ignore[index]
    assert latest_result(tmp_path, "nobody") is None
    again = save_result(new, tmp_path)  # same start second: a new name, nothing overwritten
    assert again.name == "20261217T030000Z-1.json" and json.loads(b.read_text()) == new


def test_fingerprint_follows_the_hardware_not_the_software() -> None:
    info = machine_info()
    assert set(FINGERPRINT_KEYS) <= set(info)
    fp = machine_fingerprint(info)
    assert len(fp) == 16 and machine_fingerprint(dict(info)) == fp
    assert machine_fingerprint({**info, "python_executable": "/other/python"}) == fp
    assert machine_fingerprint({**info, "cpu_model": "Other CPU"}) != fp
    assert machine_fingerprint({**info, "hostname": "other-host"}) != fp


def test_a_malformed_result_names_the_field() -> None:
    doc = result_doc("f", "2026-12-17T01:00:00+00:00", {("c", "k"): 1.0})
    del doc["rows"][0]["median_s"]
    with pytest.raises(KanewtError, match=r"x.json: rows\[0\]: missing field 'median_s'"):
        check_result(doc, "x.json")
    with pytest.raises(KanewtError, match="field 'schema' is 'kanewt-bench-1'"):
        check_result({**result_doc("f", "t", {}), "schema": "kanewt-bench-1"})


def test_cli_prints_regressions_and_fails_only_when_asked(tmp_path: Path) -> None:
    here = machine_fingerprint(machine_info())
    save_result(result_doc(here, "2026-12-17T01:00:00+00:00", {("rated_steady", "kane_native"): 10.0}), tmp_path)
    save_result(result_doc(here, "2026-12-17T02:00:00+00:00", {("rated_steady", "kane_native"): 12.0}), tmp_path)
    r = CliRunner().invoke(bench_cmd, ["--no-run", "--out-dir", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "REGRESSION (> +10%)" in r.output and "+20.0%" in r.output
    assert "OpenFAST not measured" in r.output
    r = CliRunner().invoke(bench_cmd, ["--no-run", "--fail-on-regression", "--out-dir", str(tmp_path)])
    assert r.exit_code == 1, r.output
    r = CliRunner().invoke(bench_cmd, ["--no-run", "--threshold", "0.25", "--fail-on-regression",
                                       "--out-dir", str(tmp_path)])
    assert r.exit_code == 0 and "REGRESSION" not in r.output, r.output
    r = CliRunner().invoke(bench_cmd, ["--no-run", "--json", "--out-dir", str(tmp_path)])
    assert json.loads(r.stdout)["rows"][0]["median_s"] == 12.0


# ------------------------------------------------------------------------------------------------ cold
def test_cold_runs_get_an_empty_numba_cache_and_this_checkout(tmp_path: Path) -> None:
    from harness.paths import REPO_ROOT

    env = _cold_env(str(tmp_path))
    assert env["NUMBA_CACHE_DIR"] == str(tmp_path) and not any(tmp_path.iterdir())
    assert env["PYTHONPATH"].split(os.pathsep)[0] == str(REPO_ROOT)
    assert cold_command("kane_native", "rated_steady", 5.0)[-3:] == ["kane_native", "rated_steady", "5.0"]
    assert cold_main(["kane_native"]) == 2
