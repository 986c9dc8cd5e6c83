"""The harness commands of the ``kanewt`` CLI: ``compare``, ``report`` and ``nightly`` (``bench``: :mod:`.bench`).

Each is a :class:`click.Command` the main group (``harness.cli``) attaches; exit codes follow the CLI's
contract: 0 success, 1 a comparison, gate or benchmark regression failed, 2 bad input (a
:class:`harness.errors.KanewtError`, printed on one line by ``harness.cli.main``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from harness.cli.options import deck_option, refs_option, spec_option, split_list
from harness.errors import KanewtError

if TYPE_CHECKING:
    from harness.results import Result
    from harness.spec.cases import Case
    from harness.spec.model import TurbineSpec

__all__ = ["compare", "report", "nightly", "COMMANDS"]

_RESULT_SUFFIXES = (".out", ".outb", ".out.gz")


def _parse_window(text: str | None) -> tuple[float, float] | None:
    """``"20:100"`` -> ``(20.0, 100.0)``."""
    if text is None:
        return None
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        t0, t1 = float(parts[0]), float(parts[1])
    except ValueError:
        raise KanewtError(f"--window expects T0:T1 in seconds (e.g. 20:100), found {text!r}") from None
    if not t1 > t0:
        raise KanewtError(f"--window {text}: the end must be after the start")
    return t0, t1


def _absolute(path: str | None) -> str | None:
    """A path given on the command line, absolute (tasks may read it from another working folder)."""
    return None if path is None else str(Path(path).resolve())


def _is_result_path(text: str) -> bool:
    return Path(text).is_file() or text.lower().endswith(_RESULT_SUFFIXES)


def _results(inputs: tuple[str, ...], spec: TurbineSpec, case: Case, quiet: bool) -> list[tuple[str, Result]]:
    """``(name, result)`` of each RESULT_OR_BACKEND: a result file of ``case`` read, or a backend run on
    ``spec`` and ``case``."""
    from harness.results import load_result

    results = []
    for item in inputs:
        if _is_result_path(item):
            res = load_result(item)
            got = res.metadata.get("case")
            if got and got != case.name:
                raise KanewtError(f"{item} is a result of case {got}, not {case.name}")
            results.append((str(res.metadata.get("backend") or Path(item).name), res))
        else:
            from harness.run.registry import get_backend
            from harness.run.runner import run_backend

            get_backend(item)  # a clear error for an unknown name before anything runs
            res = run_backend(item, spec, case, quiet=quiet)
            if not quiet:
                click.echo(f"ran {item} on {case.name}: {case.sim.tmax:g} s simulated in "
                           f"{res.metadata['wall_time_s']:.2f} s wall")
            results.append((item, res))
    return results


# ---------------------------------------------------------------------------------------------- compare
@click.command("compare")
@click.argument("inputs", nargs=-1, required=True, metavar="RESULT_OR_BACKEND...")
@click.option("--case", "case_name", default=None,
              help="Reference case (built-in name, case file or a case the tolerance file declares; default with "
                   "--deck: the deck's own case).")
@deck_option
@spec_option
@click.option("--channels", default=None, help="Comma-separated channels (default: the paper channels).")
@click.option("--window", default=None, metavar="T0:T1", help="Compare over this window only (s).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None,
              help="JSON output (default: reports/<case>/compare.json).")
@click.option("--tolerances", "tol_path", type=click.Path(dir_okay=False), default=None,
              help="Tolerance file (default: reference/tolerances.toml).")
@click.option("--tmax", type=float, default=None, help="Simulated time for backends run here (s).")
@click.option("--ci", is_flag=True,
              help="Run backends with the case's ci_tmax (the default-run gates' length).")
@click.option("--drift", is_flag=True, help="Also gate against the golden metrics (reference/golden).")
@click.option("--write-golden", "store_golden", is_flag=True,
              help="Store the checked metrics as golden values (reference/golden).")
@click.option("--quiet", is_flag=True, help="No progress bar; list only failing checks and the summary line.")
@refs_option
@click.pass_context
def compare(ctx: click.Context, inputs: tuple[str, ...], case_name: str | None, deck: str | None,
            spec_path: str | None, channels: str | None, window: str | None, json_path: str | None,
            tol_path: str | None, tmax: float | None, ci: bool, drift: bool, store_golden: bool, quiet: bool,
            refs: str | None) -> None:
    """Compare results or backends with the OpenFAST reference of --case.

    Each RESULT_OR_BACKEND is a result file (.out, .outb, .out.gz) or a backend name, which is then run
    on the case with the turbine of --spec/--deck (default: the embedded one). The reference is the first
    one made for that case, turbine and physics in --refs, $KANEWT_REFS, the package data or ../shared
    (`kanewt reference list`; `kanewt reference make` makes one). Prints channel, metric, value, tolerance
    and pass/fail and writes JSON; exits 1 when a check fails its tolerance.
    """
    from harness.atomicio import atomic_write
    from harness.results.library import load_reference
    from harness.run.inputs import resolve_inputs
    from harness.verify.compare import compare as run_compare
    from harness.verify.compare import comparison_document, format_table
    from harness.verify.golden import drift_outcomes, write_golden
    from harness.verify.tolerances import load_tolerances

    if store_golden and (deck or spec_path):
        raise KanewtError("--write-golden stores the golden metrics of the case's own turbine (the embedded one, "
                          "or the one the tolerance file declares for it): do not combine it with --spec or --deck")
    tol = load_tolerances(tol_path)
    spec, case = resolve_inputs(case_name, deck, spec_path)
    ref = load_reference(case.name, spec, case.to_dict(), refs)
    if ci:
        ci_tmax = tol.case(case.name).ci_tmax
        if ci_tmax is None:
            raise KanewtError(f"--ci: no ci_tmax declared for {case.name} in {tol.path}")
        tmax = ci_tmax
    if tmax is not None:
        case = case.with_sim(tmax=tmax)
    chans = split_list(channels)
    win = _parse_window(window)
    results = _results(inputs, spec, case, quiet)
    comps, drifts = [], []
    for name, res in results:
        comp = run_compare(res, ref, case=case.name, backend=name, tolerances=tol, channels=chans, window=win)
        comps.append(comp)
        if drift:
            d = drift_outcomes(comp, res, tol)
            if isinstance(d, str):
                click.echo(f"drift: {d}")
            else:
                drifts.extend(d)
        if store_golden:
            if win is not None or chans is not None:
                raise KanewtError("--write-golden stores the full set of checks: do not combine it with "
                                  "--window or --channels")
            click.echo(f"wrote golden metrics {write_golden(comp)}")
    outcomes = [o for c in comps for o in c.outcomes] + drifts
    shown = outcomes if not quiet else [o for o in outcomes if o.status == "fail"]
    if shown:
        click.echo(format_table(shown))
    doc = comparison_document(comps, ref, case.name, drifts)
    out = Path(json_path) if json_path else Path("reports") / case.name / "compare.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(out) as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    n = doc["counts"]
    click.echo(f"{case.name}: {n['pass']} passed, {n['fail']} failed, {n['skip']} skipped; wrote {out}")
    if n["fail"]:
        ctx.exit(1)


# ----------------------------------------------------------------------------------------------- report
@click.command("report")
@click.option("--case", "case_names", multiple=True, help="Case to report (repeatable).")
@click.option("--all", "all_cases", is_flag=True, help="Every reference case, plus the index page.")
@click.option("--backends", default=None, help="Comma-separated backends (default: all registered).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="reports", show_default=True)
@click.option("--store", "store_dir", type=click.Path(file_okay=False), default=None,
              help="Results store (default: $KANEWT_CACHE or ./.kanewt-cache).")
@click.option("--tmax", type=float, default=None, help="Simulated time (s) instead of the case's.")
@click.option("--no-run", is_flag=True, help="Use stored results only; never simulate.")
@refs_option
@deck_option
@spec_option
@click.pass_context
def report(ctx: click.Context, case_names: tuple[str, ...], all_cases: bool, backends: str | None,
           out_dir: str, store_dir: str | None, tmax: float | None, no_run: bool, refs: str | None,
           deck: str | None, spec_path: str | None) -> None:
    """Write reports/<case>/index.html (self-contained), summary.md and metrics.json.

    Results come from the results store; only (spec, case, backend, version) combinations not stored yet
    are simulated. The reference of a case is found as `kanewt compare` finds it (--refs, $KANEWT_REFS, the
    package data, ../shared). With --deck (or --spec) the cases run on that turbine; --deck without --case
    reports the deck's own case. Exits 1 when a check fails.
    """
    from harness.report import report_cases
    from harness.results.reference import reference_cases
    from harness.run.registry import available_backends
    from harness.run.store import ResultStore

    if all_cases:
        names = reference_cases()
    elif case_names or deck:
        names = list(case_names)
    else:
        raise KanewtError("give --case NAME (repeatable), --all or --deck FILE.fst")
    chosen = split_list(backends) or sorted(available_backends())
    reports = report_cases(names, chosen, Path(out_dir), ResultStore(store_dir), tmax=tmax, run=not no_run,
                           index=True, refs=refs, echo=click.echo, spec_path=_absolute(spec_path),
                           deck=_absolute(deck))
    if any(r.failed for r in reports):
        ctx.exit(1)


# ---------------------------------------------------------------------------------------------- nightly
@click.command("nightly")
@click.option("--matrix", "matrix_path", type=click.Path(dir_okay=False), default=None,
              help="Matrix TOML (default: every implemented backend x every reference case).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT", help="An existing Dask scheduler.")
@click.option("--workers", type=int, default=2, show_default=True, help="Local Dask workers (processes).")
@click.option("--store", "store_dir", type=click.Path(file_okay=False), default=None,
              help="Results store (default: $KANEWT_CACHE or ./.kanewt-cache).")
@click.option("--reports", "reports_dir", type=click.Path(file_okay=False), default="reports",
              show_default=True)
@click.option("--retry-failed", is_flag=True, help="Rerun tasks recorded as failed or unsupported.")
@click.option("--no-reports", is_flag=True, help="Do not rebuild the reports at the end.")
@click.option("--refs", "refs", type=click.Path(file_okay=False), default=None,
              help="Reference folder: searched first, and where openfast runs of cases without a reference are "
                   "stored (default: the matrix's refs, the first folder of $KANEWT_REFS, or <store>/references).")
@click.pass_context
def nightly(ctx: click.Context, matrix_path: str | None, scheduler: str | None, workers: int,
            store_dir: str | None, reports_dir: str, retry_failed: bool, no_reports: bool, refs: str | None) -> None:
    """Cross-validate every (backend, case) of a matrix on Dask; exits 1 if a task or gate fails.

    Finished tasks are kept in the results store, so an interrupted run resumes where it stopped. With
    openfast in the matrix, its runs go first and a case without an OpenFAST reference gets one from them.
    """
    from harness.run.nightly import load_matrix, run_nightly
    from harness.run.store import ResultStore

    matrix = load_matrix(matrix_path)
    summary = run_nightly(matrix, ResultStore(store_dir), scheduler=scheduler, workers=workers,
                          reports_dir=None if no_reports else Path(reports_dir), retry_failed=retry_failed,
                          refs=refs, echo=click.echo)
    if summary.failed:
        ctx.exit(1)


COMMANDS = (compare, report, nightly)
