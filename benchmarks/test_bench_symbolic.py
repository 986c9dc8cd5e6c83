"""Derivation-cost benchmarks: Euler-Lagrange vs Kane on the turbine (backends.lagrange_symbolic, measured by
the derivation-cost study harness.studies.derivation_cost).

* ``test_bench_derive``: in-process pytest-benchmark timings of the symengine derivations (fast).
* ``test_derivation_cost_ci``: the default CI cost run, every method on the DOF sets up to
  ``tower_yaw_drivetrain`` in fresh processes with a 60 s budget each (measured total about 4 min on the
  2-core machine); writes ``derivation_cost_ci.json``, ``.png`` and ``.txt`` to ``$KANEWT_BENCH_OUT``
  (default: the pytest temporary directory).
* ``test_derivation_cost_nightly`` (``-m nightly``): the full hierarchy, 30 min per derivation, medians of
  3 fresh processes.

Timings are data here, never pass/fail criteria; the assertions are that every run either finished or
ran out of budget (no errors) and that the operation counts are reproducible.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from backends.lagrange_symbolic.derive import METHODS, derive
from backends.lagrange_symbolic.dofsets import CI_SETS, DOF_SETS
from harness.studies.derivation_cost.figure import figure_png
from harness.studies.derivation_cost.hierarchy import run_hierarchy, write_table
from harness.studies.derivation_cost.measure import symbolic_derivation
from harness.studies.derivation_cost.statement import markdown_table, statement

CI_BUDGET_S = 60.0
NIGHTLY_BUDGET_S = 1800.0


def _out_dir(tmp_path: Path) -> Path:
    env = os.environ.get("KANEWT_BENCH_OUT")
    out = Path(env) if env else tmp_path
    out.mkdir(parents=True, exist_ok=True)
    return out


def _write_products(table: dict, out: Path, stem: str) -> None:
    write_table(table, out / f"{stem}.json")
    (out / f"{stem}.png").write_bytes(figure_png(table))
    (out / f"{stem}.txt").write_text(statement(table, symbolic_derivation().pairs) + "\n\n" + markdown_table(table)
                                     + "\n")


@pytest.mark.benchmark(group="derive")
@pytest.mark.parametrize("method", ["kane_se", "lagrange_se"])
@pytest.mark.parametrize("set_name", ["tower", "tower_yaw_drivetrain", "flap1"])
def test_bench_derive(benchmark, method, set_name):
    der = benchmark.pedantic(derive, args=(method, DOF_SETS[set_name]), rounds=3, iterations=1)
    assert len(der.f) == len(DOF_SETS[set_name])


@pytest.mark.benchmark(group="cost")
def test_derivation_cost_ci(tmp_path):
    table = run_hierarchy(symbolic_derivation(), CI_SETS, METHODS, budget_s=CI_BUDGET_S, repeats=1, compile_c=True)
    _write_products(table, _out_dir(tmp_path), "derivation_cost_ci")
    assert all(r["status"] in ("ok", "timeout", "skipped") for r in table["runs"]), \
        [r.get("error") for r in table["runs"] if r["status"] == "error"]
    assert all(r["status"] == "ok" for r in table["runs"] if r["method"].endswith("_se"))


@pytest.mark.nightly
@pytest.mark.benchmark(group="cost")
def test_derivation_cost_nightly(tmp_path):
    table = run_hierarchy(symbolic_derivation(), list(DOF_SETS), METHODS, budget_s=NIGHTLY_BUDGET_S, repeats=3,
                          compile_c=True)
    _write_products(table, _out_dir(tmp_path), "derivation_cost_nightly")
    assert all(r["status"] in ("ok", "timeout", "skipped") for r in table["runs"])
    assert all(r.get("deterministic", True) for r in table["runs"] if r["status"] == "ok")
