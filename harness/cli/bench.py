"""``kanewt bench``: whole runs of the backends side by side with OpenFAST on this machine
(:mod:`harness.run.bench`), or with ``--suite`` the pytest-benchmark suite of ``benchmarks/``
(:mod:`harness.run.bench_suite`).

Exit codes: 0 (also with regressions, which are printed), 1 a regression with ``--fail-on-regression`` (or
``--suite --compare``) or a failed suite run, 2 bad input.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
from collections.abc import Iterator
from pathlib import Path

import click

from harness.cli.options import split_list
from harness.errors import KanewtError

__all__ = ["bench", "COMMANDS"]


def _echo_err(line: str) -> None:
    click.echo(line, err=True)


@contextlib.contextmanager
def _stdout_to_stderr(active: bool) -> Iterator[None]:
    """With ``active``, file descriptor 1 goes to 2 (a controller DLL such as ROSCO prints its banner on
    the process's stdout, which would corrupt ``--json``)."""
    if not active:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _print_result(doc: dict, path: Path | None, as_json: bool) -> None:
    from harness.run.bench_results import format_table

    if as_json:
        click.echo(json.dumps(doc, indent=1))
        if path is not None:
            _echo_err(f"result: {path}")
        return
    m, la = doc["machine"], doc["load_average"]
    click.echo(f"kanewt bench {doc['created']} (commit {doc['git_commit']}) on {m.get('hostname')}: "
               f"{m.get('cpu_model')}, {m.get('usable_cores')} cores; load average before {la.get('before')}, "
               f"after {la.get('after')}")
    sw = doc["software"]
    click.echo(", ".join(f"{k} {v}" for k, v in sw.items() if v) +
               (f"; OpenFAST {doc['openfast']['version']}" if doc["openfast"].get("version") else ""))
    click.echo(f"warm runs: {doc['settings']['warmup']}")
    click.echo(format_table(doc))
    if not doc["openfast"].get("measured"):
        click.echo(f"OpenFAST not measured: {doc['openfast'].get('reason')} (no ratio to OpenFAST)")
    for s in doc["skipped"]:
        click.echo(f"skipped: {s['case']} {s['backend'] or '(all backends)'}: {s['reason']}")
    for c in doc["cold"]:
        what = (f"process {c['process_s']:.2f} s (run {c.get('simulate_s', float('nan')):.2f} s, imports "
                f"{c.get('import_s', float('nan')):.2f} s)" if "error" not in c else c["error"])
        click.echo(f"cold start (fresh process, empty NUMBA_CACHE_DIR): {c['case']} {c['backend']} "
                   f"{c['tmax_s']:g} s: {what}")
    if path is not None:
        click.echo(f"result: {path}")


def _compare(doc: dict, folder: Path, path: Path | None, threshold: float, as_json: bool) -> bool:
    """Print the comparison with the previous same-machine result; True when a row regressed."""
    from harness.run.bench_results import compare_results, format_changes, previous_result

    prev = previous_result(folder, doc, exclude=path)
    out = _echo_err if as_json else click.echo
    if prev is None:
        out(f"no previous result of this machine (fingerprint {doc['fingerprint']}) in {folder} to compare with")
        return False
    changes = compare_results(prev[1], doc, threshold)
    out(f"compared with {prev[0].name} ({prev[1]['created']}, commit {prev[1]['git_commit']}, load average "
        f"before {prev[1]['load_average'].get('before')}):")
    out(format_changes(changes, threshold))
    bad = [c for c in changes if c.status == "regression"]
    if bad:
        out(f"REGRESSION: {len(bad)} of {len(changes)} median(s) more than {threshold:.0%} slower than the "
            "previous run of this machine (check the load averages before blaming the code)")
    return bool(bad)


def _side_by_side(ctx: click.Context, case_names: tuple[str, ...], backends: str | None, tmax: float | None,
                  repeats: int, cold: bool, as_json: bool, folder: Path, no_save: bool, no_run: bool,
                  threshold: float, fail_on_regression: bool, quiet: bool) -> None:
    from harness.run.bench import DEFAULT_BACKENDS, DEFAULT_CASES, BenchSettings, run_bench
    from harness.run.bench_results import latest_result, save_result
    from harness.run.machine import machine_fingerprint, machine_info

    path: Path | None
    if no_run:
        found = latest_result(folder, machine_fingerprint(machine_info()))
        if found is None:
            raise KanewtError(f"no stored kanewt bench result of this machine in {folder}")
        path, doc = found
    else:
        settings = BenchSettings(cases=tuple(case_names) or DEFAULT_CASES,
                                 backends=tuple(split_list(backends) or DEFAULT_BACKENDS), tmax=tmax,
                                 repeats=repeats, cold=cold)
        with _stdout_to_stderr(as_json):
            doc = run_bench(settings, echo=None if quiet else _echo_err, quiet=quiet or as_json)
        path = None if no_save else save_result(doc, folder)
    _print_result(doc, path, as_json)
    regressed = _compare(doc, folder, path, threshold, as_json)
    if regressed and fail_on_regression:
        ctx.exit(1)


def _suite(ctx: click.Context, do_compare: bool, folder: Path, select: str | None, tmax: float | None,
           no_run: bool, threshold: float) -> None:
    """The pytest-benchmark suite (the former ``kanewt bench``)."""
    from harness.run.bench_suite import (
        compare_runs,
        format_changes,
        format_summary,
        load_bench,
        run_suite,
        stored_runs,
        summarise,
    )

    if no_run:
        runs = stored_runs(folder)
        if not runs:
            raise KanewtError(f"no stored benchmark runs in {folder}")
        new_path, code = runs[-1], 0
    else:
        code, new_path = run_suite(folder, select=select, tmax=tmax)
        if not new_path.is_file():
            raise KanewtError(f"the benchmark run wrote no JSON (pytest exit code {code})")
        if code != 0:
            click.echo(f"kanewt bench: pytest exited with code {code}", err=True)
    doc = load_bench(new_path)
    click.echo(f"benchmarks: {new_path}")
    click.echo(format_summary(summarise(doc)))
    status = 0 if code == 0 else 1
    if do_compare:
        previous = [p for p in stored_runs(folder) if p != new_path and p.name < new_path.name]
        if not previous:
            click.echo("no previous run to compare with")
        else:
            changes, gone, new = compare_runs(load_bench(previous[-1]), doc, threshold)
            click.echo(f"compared with {previous[-1].name}:")
            click.echo(format_changes(changes, threshold))
            for name in gone:
                click.echo(f"  only in the previous run: {name}")
            for name in new:
                click.echo(f"  new: {name}")
            if any(c.regression for c in changes):
                status = 1
    if status:
        ctx.exit(status)


@click.command("bench")
@click.option("--case", "case_names", multiple=True,
              help="Case by name (repeatable; default rated_steady, rosco_16ms, turb_8ms_vs).")
@click.option("--backends", default=None,
              help="Comma-separated backends (default kane_native,openfast,exudyn,reduced).")
@click.option("--tmax", type=float, default=None, help="Simulated time of every run (s; default: the case's).")
@click.option("--repeats", type=click.IntRange(1, 100), default=3, show_default=True,
              help="Timed runs per (case, backend), alternating the backends run by run.")
@click.option("--cold", is_flag=True, help="Also time a first run in a fresh process with an empty NUMBA_CACHE_DIR.")
@click.option("--json", "as_json", is_flag=True, help="Print the result document as JSON (progress on stderr).")
@click.option("--out-dir", type=click.Path(file_okay=False), default=None,
              help="Where results are stored (default: reports/bench).")
@click.option("--no-save", is_flag=True, help="Do not store the result.")
@click.option("--no-run", is_flag=True, help="Show the latest stored result of this machine (or of --suite).")
@click.option("--threshold", type=float, default=None, help="Regression threshold (default 0.10 = 10 %).")
@click.option("--fail-on-regression", is_flag=True, help="Exit 1 when a median regressed.")
@click.option("--quiet", is_flag=True, help="No progress lines or bar.")
@click.option("--suite", is_flag=True, help="Run the pytest-benchmark suite of benchmarks/ instead.")
@click.option("-k", "select", default=None, help="--suite: pytest -k expression selecting benchmarks.")
@click.option("--compare", "do_compare", is_flag=True,
              help="--suite: compare with the previous stored suite run; exit 1 on a regression.")
@click.pass_context
def bench(ctx: click.Context, case_names: tuple[str, ...], backends: str | None, tmax: float | None,
          repeats: int, cold: bool, as_json: bool, out_dir: str | None, no_save: bool, no_run: bool,
          threshold: float | None, fail_on_regression: bool, quiet: bool, suite: bool, select: str | None,
          do_compare: bool) -> None:
    """Time kane_native, OpenFAST, exudyn and reduced side by side on this machine; store and compare."""
    from harness.run.bench_results import REGRESSION_THRESHOLD
    from harness.run.bench_suite import default_bench_dir

    folder = Path(out_dir) if out_dir else default_bench_dir()
    limit = REGRESSION_THRESHOLD if threshold is None else threshold
    if limit < 0:
        raise KanewtError(f"--threshold must be >= 0, found {limit}")
    if suite:
        _suite(ctx, do_compare, folder, select, tmax, no_run, limit)
        return
    if select or do_compare:
        raise KanewtError("-k and --compare belong to --suite (side-by-side runs always compare)")
    _side_by_side(ctx, case_names, backends, tmax, repeats, cold, as_json, folder, no_save, no_run, limit,
                  fail_on_regression, quiet)
    sys.stdout.flush()


COMMANDS = (bench,)
