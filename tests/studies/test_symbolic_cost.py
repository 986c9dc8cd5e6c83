"""The derivation-cost machinery: fresh-process measurements, budgets, determinism, table, figure, text."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from click.testing import CliRunner

from backends.lagrange_symbolic.dofsets import DOF_SETS, resolve_dofs
from harness.cli import main
from harness.errors import KanewtError
from harness.paths import REPO_ROOT as REPO
from harness.studies.derivation_cost import hierarchy
from harness.studies.derivation_cost.analysis import loglog_slope, ratios
from harness.studies.derivation_cost.cli import derive_command
from harness.studies.derivation_cost.figure import figure_png
from harness.studies.derivation_cost.measure import run_one, symbolic_derivation
from harness.studies.derivation_cost.statement import markdown_table, statement

COUNTS = ("ops_raw", "ops_cse", "n_cse_symbols", "casadi_instructions")
DERIVATION = symbolic_derivation()
PAIRS = DERIVATION.pairs
#: The measured table of the default run: the symengine pair (a few s of CPU per fresh process) on the two
#: smallest sets. sympy's KanesMethod (``kane``, tens of s of CPU on tower1) is measured on tfa1 by
#: :func:`test_sympy_counts_are_deterministic_under_the_measurement_seed`; the table with it on both sets is the
#: ``nightly`` parameter of :func:`small_table`.
SMALL_SETS = ("tfa1", "tower1")
SMALL_METHODS = ("lagrange_se", "kane_se")
#: The tests that read the module's measured table (one xdist worker measures it).
SMALL_TABLE = pytest.mark.xdist_group("derivation_cost_small_table")
#: Right-hand-side timing (s) per measurement: the tests check that the timings are recorded, not their values
#: (the study's own default is 0.3 s).
RHS_TIME = 0.01


@SMALL_TABLE
def test_operation_counts_are_deterministic(small_table):
    """Two fresh processes (the table's measurement and one more) give identical operation counts (all of
    :data:`COUNTS`), for symengine even with different Python hash seeds (its expression order does not depend
    on Python's string hashing): the second process derives with ``PYTHONHASHSEED=12345`` instead of the
    measurement's 0, so it also covers a repeat under the same seed."""
    a = {(r["method"], r["dof_set"]): r for r in small_table[0]["runs"]}[("kane_se", "tower1")]
    assert a["status"] == "ok"
    assert a["ops_raw"] > a["ops_cse"] > 0
    env = dict(os.environ, PYTHONHASHSEED="12345")
    code = ("import json; from backends.lagrange_symbolic.derive import derive; "
            "from backends.lagrange_symbolic.codegen import reduce, to_casadi; "
            "from backends.lagrange_symbolic.numeric import constant_values_names; "
            "d = derive('kane_se', ['TFA1', 'TSS1']); r = reduce(d.m, d.f); "
            "n = to_casadi(r, d.dofs, constant_values_names()).n_instructions; "
            "print(json.dumps([r.ops_raw, r.ops_cse, len(r.replacements), n]))")
    out = subprocess.run([sys.executable, "-c", code], cwd=str(REPO), env=env, capture_output=True, text=True,
                         check=True, timeout=120)
    assert json.loads(out.stdout) == [a[k] for k in COUNTS], {k: a[k] for k in COUNTS}


def test_sympy_counts_are_deterministic_under_the_measurement_seed():
    """sympy's KanesMethod gives identical operation counts in two fresh processes (the measurement seed)."""
    a = run_one(DERIVATION, "kane", "tfa1", budget_s=120, rhs_time=RHS_TIME)
    b = run_one(DERIVATION, "kane", "tfa1", budget_s=120, rhs_time=RHS_TIME)
    assert a["status"] == b["status"] == "ok"
    assert all(a[k] == b[k] for k in COUNTS)


def test_budget_is_enforced_and_the_stage_reported():
    r = run_one(DERIVATION, "lagrange", "tower1", budget_s=3.0)   # sympy's Lagrange needs minutes on tower1
    assert r["status"] == "timeout"
    assert r["stage"] in ("startup", "kinematics", "derive")  # startup: killed while importing (loaded machine)
    assert r["wall_s"] < 3.0 + 6.0   # the budget and the margin of the former 6 s budget / 12 s bound
    assert "derive_s" not in r


def test_unknown_dof_set_is_a_user_error():
    with pytest.raises(KanewtError, match="not a named set"):
        resolve_dofs("towr")
    assert resolve_dofs("B1F1, TFA1") == ("TFA1,B1F1", ("TFA1", "B1F1"))


@pytest.fixture(scope="module", params=[SMALL_METHODS, pytest.param((*SMALL_METHODS, "kane"),
                                                                     marks=pytest.mark.nightly)],
                ids=["symengine", "with_sympy_kane"])
def small_table(request, tmp_path_factory):
    """The hierarchy measured on :data:`SMALL_SETS` with the parameter's methods (fresh processes): the table
    and the JSON file it was written to."""
    out = tmp_path_factory.mktemp("cost") / "cost.json"
    table = hierarchy.run_hierarchy(DERIVATION, list(SMALL_SETS), list(request.param), budget_s=90.0, repeats=1,
                                    compile_c=False, out=out, rhs_time=RHS_TIME)
    return table, out


@SMALL_TABLE
def test_table_records_each_run(small_table):
    table, out = small_table
    methods = table["meta"]["methods"]
    assert set(SMALL_METHODS) <= set(methods)
    assert json.loads(out.read_text())["runs"] == json.loads(json.dumps(table["runs"], default=str))
    rows = {(r["method"], r["dof_set"]): r for r in table["runs"]}
    assert set(rows) == {(m, s) for m in methods for s in SMALL_SETS}
    for s in SMALL_SETS:
        for m in methods:
            r = rows[(m, s)]
            assert r["status"] == "ok" and r["n_dof"] == len(DOF_SETS[s])
            for k in ("derive_s", "ops_raw", "ops_cse", "cse_s", "casadi_instructions", "rhs_eval_us",
                      "peak_rss_derive_mb", "export_s"):
                assert k in r, k
    assert all(r["wall_s"] < r["budget_s"] for r in table["runs"])
    assert table["labour"]["tower1"]["lagrange_inputs"] > table["labour"]["tower1"]["kane_inputs"]


@SMALL_TABLE
def test_ratios_slopes_and_statement(small_table):
    table, _ = small_table
    rows = {(r["method"], r["dof_set"]): r for r in table["runs"]}
    rat = ratios(table, PAIRS, "ops_cse")["symengine"]
    for s in ("tfa1", "tower1"):
        assert rat[s] == pytest.approx(rows[("lagrange_se", s)]["ops_cse"] / rows[("kane_se", s)]["ops_cse"])
    pts = [(1.0, 2.0), (2.0, 8.0), (4.0, 32.0)]
    assert loglog_slope(pts) == pytest.approx(2.0)
    text = statement(table, PAIRS)
    assert "symengine pair" in text and "Largest model derived" in text
    md = markdown_table(table)
    assert md.count("\n") == len(table["runs"]) + 1


def test_censored_ratios_are_bounds():
    """A Lagrange timeout gives the lower bound budget / Kane time; the verdict counts it for Kane."""
    def row(m, s, st, t=None):
        r = {"method": m, "dof_set": s, "n_dof": len(DOF_SETS[s]), "status": st, "budget_s": 60.0}
        if t is not None:
            r.update(derive_s=t, ops_cse=100 if m.startswith("kane") else 300, ops_raw=1000, wall_s=t + 2)
        return r

    table = {"meta": {"sets": ["tfa1", "tower1"], "methods": ["lagrange", "kane"], "budget_s": 60.0,
                      "repeats": 1},
             "runs": [row("lagrange", "tfa1", "ok", 8.0), row("kane", "tfa1", "ok", 1.0),
                      row("lagrange", "tower1", "timeout"), row("kane", "tower1", "ok", 12.0)]}
    rat = ratios(table, PAIRS, "derive_s")["sympy"]
    assert rat["tfa1"] == pytest.approx(8.0)
    assert rat["tower1"].startswith("> 4.92 ")   # (budget - 1 s imports) / Kane time
    text = statement(table, PAIRS)
    assert "sympy: Kane derives faster than Lagrange on 2 of 2 DOF sets." in text


@SMALL_TABLE
def test_figure_is_a_png(small_table):
    table, _ = small_table
    png = figure_png(table)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_derive_command_writes_the_record(tmp_path):
    out = tmp_path / "rec.json"
    res = CliRunner().invoke(derive_command, ["--method", "kane_se", "--dofs", "tfa1", "--no-compile",
                                              "--json", str(out), "--timeout", "120"])
    assert res.exit_code == 0, res.output
    rec = json.loads(out.read_text())
    assert rec["status"] == "ok" and rec["method"] == "kane_se" and rec["dofs"] == ["TFA1"]
    assert "kane_se" in res.output and "derive" in res.output


def test_sets_containing_a_timed_out_set_are_skipped(monkeypatch):
    """After a timeout on tower1, the method is not run on tower (which contains tower1) but still on the
    sets that do not contain it."""
    calls = []

    def fake(derivation, method, dofs, **kw):
        calls.append((method, dofs))
        status = "timeout" if (method, dofs) == ("kane", "tower1") else "ok"
        rec = {"method": method, "dof_set": dofs, "dofs": list(DOF_SETS[dofs]), "n_dof": len(DOF_SETS[dofs]),
               "status": status, "budget_s": kw["budget_s"], "stage": "derive"}
        if status == "ok":
            rec.update(derive_s=1.0, ops_raw=10, ops_cse=5, cse_s=0.1, wall_s=2.0)
        return rec

    monkeypatch.setattr(hierarchy, "run_one", fake)
    table = hierarchy.run_hierarchy(DERIVATION, ["tfa1", "tower1", "tower", "reduced"], ["kane"], budget_s=5.0,
                                    compile_c=False)
    status = {r["dof_set"]: r["status"] for r in table["runs"]}
    assert status == {"tfa1": "ok", "tower1": "timeout", "tower": "skipped", "reduced": "skipped"}
    assert calls == [("kane", "tfa1"), ("kane", "tower1")]


def test_derive_is_a_study_command_with_an_alias(capsys):
    """``kanewt study derive`` and its alias ``kanewt derive`` are one command; an unknown method is a user
    error (exit 2, one line)."""
    assert main(["study", "derive", "--help"]) == 0
    assert main(["derive", "--help"]) == 0
    out = capsys.readouterr().out
    assert "Usage: kanewt study derive [OPTIONS]" in out and "Usage: kanewt derive [OPTIONS]" in out
    assert out.count("--hierarchy [ci|all]") == 2
    assert main(["derive", "--method", "hamilton", "--dofs", "tfa1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--method 'hamilton': not one of lagrange, lagrange_se, kane, kane_se" in err


def test_reference_statement_is_unchanged_by_the_move():
    """The statement and table of the stored hierarchy (reference/derivation/derivation_cost.json) from the
    study's analysis: the published numbers' wording."""
    table = json.loads((REPO / "reference" / "derivation" / "derivation_cost.json").read_text())
    text = statement(table, PAIRS)
    assert text.splitlines()[1] == "Budget 1800 s per derivation, 1-3 fresh process(es) per measurement (medians)."
    assert "sympy: Kane derives faster than Lagrange on 9 of 9 DOF sets." in text
    assert markdown_table(table).count("\n") == len(table["runs"]) + 1
