"""``kanewt study derive`` (alias ``kanewt derive``): measure one symbolic derivation or the cost hierarchy."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import click

from harness.errors import KanewtError
from harness.studies.derivation_cost.measure import DEFAULT_BACKEND

if TYPE_CHECKING:
    from harness.run.capabilities import Derivation


def _summary(r: dict[str, Any]) -> str:
    if r.get("status") == "ok":
        return (f"{r['method']:<12} {r['dof_set']:<22} {r['n_dof']:>2} DOF  derive {r['derive_s']:.3f} s  "
                f"ops {r['ops_raw']} raw / {r['ops_cse']} after cse ({r['cse_s']:.2f} s)  "
                f"casadi {r['casadi_instructions']} instr  rhs {r['rhs_eval_us']:.1f} us  "
                f"peak {r.get('peak_rss_derive_mb', 0):.0f} MB")
    return (f"{r['method']:<12} {r['dof_set']:<22} {r['n_dof']:>2} DOF  {r['status'].upper()} at stage "
            f"{r.get('stage', '?')} (budget {r['budget_s']:g} s)")


def _hierarchy(derivation: Derivation, which: str, methods: list[str], timeout: float, repeats: int, compile_c: bool,
               json_path: str | None, png_path: str | None) -> None:
    """Measure the hierarchy (``which``: ci or all), print the statement, write the figure and table."""
    from harness.studies.derivation_cost.figure import figure_png
    from harness.studies.derivation_cost.hierarchy import run_hierarchy
    from harness.studies.derivation_cost.statement import statement

    sets = list(derivation.ci_sets) if which == "ci" else list(derivation.dof_sets)
    table = run_hierarchy(derivation, sets, methods, budget_s=timeout, repeats=repeats, compile_c=compile_c,
                          out=json_path, log=click.echo)
    click.echo("")
    click.echo(statement(table, derivation.pairs))
    if png_path:
        with open(png_path, "wb") as fh:
            fh.write(figure_png(table))
        click.echo(f"wrote {png_path}")
    if json_path:
        click.echo(f"wrote {json_path}")


@click.command("derive")
@click.option("--method", "method", default="kane_se", show_default=True,
              help="Derivation method of the backend (lagrange, lagrange_se, kane, kane_se), or all.")
@click.option("--dofs", "dofs", default="tower", show_default=True,
              help="Named DOF set of the hierarchy (e.g. tfa1, tower, full16) or a comma-separated DOF list.")
@click.option("--timeout", "timeout", type=float, default=1800.0, show_default=True,
              help="Wall budget per derivation process (s).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None,
              help="Write the record(s) (or the cost table with --hierarchy) as JSON.")
@click.option("--repeats", type=int, default=1, show_default=True, help="Fresh processes per measurement.")
@click.option("--compile/--no-compile", "compile_c", default=True, show_default=True,
              help="Also generate C with casadi and compile it with gcc.")
@click.option("--hierarchy", type=click.Choice(["ci", "all"]), default=None,
              help="Measure every DOF set of the hierarchy (ci: up to tower_yaw_drivetrain) instead of --dofs.")
@click.option("--png", "png_path", type=click.Path(dir_okay=False), default=None,
              help="With --hierarchy: write the cost figure.")
@click.option("--backend", "backend", default=DEFAULT_BACKEND, show_default=True,
              help="The backend whose symbolic derivations are measured.")
def derive_command(method: str, dofs: str, timeout: float, json_path: str | None, repeats: int, compile_c: bool,
                   hierarchy: str | None, png_path: str | None, backend: str) -> None:
    """Derive the turbine's equations of motion symbolically (Euler-Lagrange or Kane) and measure the cost:
    wall time, peak memory, operation counts raw and after cse, code generation, compile and rhs time.
    Each derivation runs in a fresh process with the --timeout budget."""
    from harness.studies.derivation_cost.hierarchy import aggregate
    from harness.studies.derivation_cost.measure import run_one, symbolic_derivation

    if repeats < 1:
        raise KanewtError(f"--repeats must be at least 1, found {repeats}")
    if timeout <= 0:
        raise KanewtError(f"--timeout must be positive, found {timeout}")
    if png_path and hierarchy is None:
        raise KanewtError("--png needs --hierarchy")
    derivation = symbolic_derivation(backend)
    if method != "all" and method not in derivation.methods:
        raise KanewtError(f"--method {method!r}: not one of {', '.join([*derivation.methods, 'all'])}")
    methods = list(derivation.methods) if method == "all" else [method]
    if hierarchy is not None:
        _hierarchy(derivation, hierarchy, methods, timeout, repeats, compile_c, json_path, png_path)
        return
    records = []
    for m in methods:
        runs = [run_one(derivation, m, dofs, budget_s=timeout, compile_c=compile_c) for _ in range(repeats)]
        rec = aggregate(runs)
        records.append(rec)
        click.echo(_summary(rec))
        if rec.get("status") == "error":
            click.echo(rec.get("error", ""), err=True)
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(records[0] if len(records) == 1 else records, fh, indent=1, default=str)
        click.echo(f"wrote {json_path}")
