"""``kanewt reference``: the OpenFAST references kanewt compares with.

``make`` runs the ``openfast`` backend (through the registry, :func:`harness.run.runner.run_backend`) on a case
and stores the run in a user reference folder (:func:`harness.results.library.store_reference`); ``list`` shows
every reference the library finds (user folders, package data, ``../shared``); ``convert`` maintains the
package data (``reference/openfast/``) from the shared runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from harness.cli.options import deck_option, parse_key_values, spec_option

refs_option = click.option("--refs", "--out", "refs", type=click.Path(file_okay=False), default=None,
                           help="User reference folder (default: the first folder of $KANEWT_REFS).")


@click.group("reference")
def reference_group() -> None:
    """OpenFAST references: make one for any case, list them, convert the shipped data."""


@reference_group.command("make")
@click.option("--case", "case_name", default=None,
              help="Built-in case name or case file (default with --deck: the deck's own case).")
@deck_option
@spec_option
@refs_option
@click.option("--tmax", type=float, default=None, help="Override the case's simulated time (s).")
@click.option("--option", "options", multiple=True, metavar="KEY=VALUE",
              help="openfast backend option: exe=PATH (the executable), timeout=S, run_dir=DIR (keep the run).")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def make(case_name: str | None, deck: str | None, spec_path: str | None, refs: str | None, tmax: float | None,
         options: tuple[str, ...], quiet: bool) -> None:
    """Run OpenFAST on a case and store the run as a reference in the user reference folder.

    The folder is --refs/--out, else the first folder of $KANEWT_REFS; the reference goes to
    <folder>/<case>/<spec hash>/ (OpenFAST's output, the case, and provenance: OpenFAST version and commit,
    executable, deck hash, turbine, kanewt version, when). The executable is --option exe=PATH, else
    $KANEWT_OPENFAST, else openfast on PATH. A failed run stores nothing.
    """
    from harness.results.library import OPENFAST_PROVENANCE, reference_folder, store_reference
    from harness.run.inputs import resolve_inputs
    from harness.run.runner import run_backend
    from harness.spec import spec_hash

    folder = reference_folder(refs)
    spec, case = resolve_inputs(case_name, deck, spec_path)
    if tmax is not None:
        case = case.with_sim(tmax=tmax)
    result = run_backend("openfast", spec, case, quiet=quiet, extra=parse_key_values(options))
    meta = result.metadata
    provenance: dict[str, Any] = {k: meta[k] for k in OPENFAST_PROVENANCE if k in meta}
    provenance.update(spec_source=str(Path(deck or spec_path).resolve()) if (deck or spec_path) else "embedded",
                      case_source=str(Path(case_name).resolve()) if case_name and Path(case_name).is_file()
                      else (case_name or f"deck {deck}"))
    where = store_reference(result, case.to_dict(), spec.name, spec_hash(spec), folder, provenance)
    click.echo(f"OpenFAST {meta.get('openfast_version')} (commit {meta.get('openfast_commit')}) ran {case.name} "
               f"for {spec.name}: {case.sim.tmax:g} s simulated in {meta.get('wall_time_s', 0.0):.1f} s wall, "
               f"{len(result.names)} channels; stored the reference in {where}")


def settings_summary(settings: dict[str, Any] | None) -> str:
    """A case's physics in a few words: wind, aerodynamics, rotor speed, pitch, control, DOFs off, record."""
    if not settings:
        return "settings unknown"
    wind = settings.get("wind", {})
    ini = settings.get("initial", {})
    ctl = settings.get("control", {})
    sim = settings.get("sim", {})
    kind = wind.get("type", "steady")
    parts = [f"wind {kind} {wind['speed']:g} m/s" if "speed" in wind else f"wind {kind}"]
    parts.append("aero on" if settings.get("aero", {}).get("enabled", True) else "aero off")
    parts.append(f"{ini.get('RotSpeed', 0.0):g} rpm, pitch {ini.get('BlPitch', 0.0):g} deg")
    control = f"VSContrl {ctl.get('VSContrl', 0)}, PCMode {ctl.get('PCMode', 0)}"
    parts.append(control + (f" ({Path(str(ctl['dll'])).name})" if ctl.get("dll") else ""))
    off = [k for k, v in settings.get("dofs", {}).items() if not v]
    parts.append("DOFs off: " + " ".join(off) if off else "all DOFs")
    if "tmax" in sim:
        parts.append(f"{sim['tmax']:g} s at dt {sim.get('dt', float('nan')):g}")
    return "; ".join(parts)


@reference_group.command("list")
@refs_option
def list_references(refs: str | None) -> None:
    """Every reference the library finds, in search order: user folders (--refs, $KANEWT_REFS), the package
    data, ../shared. The first match of a case name, turbine and settings is the one used."""
    from harness.results.library import reference_entries, user_reference_dirs
    from harness.spec import default_spec, spec_hash

    default_hash = spec_hash(default_spec())
    entries = reference_entries(refs)
    searched = [str(d) for d in user_reference_dirs(refs)]
    none = "none (give --refs DIR or set KANEWT_REFS)"
    click.echo(f"user reference folders: {', '.join(searched) if searched else none}")
    click.echo(f"{'source':<8} {'case':<28} {'turbine':<38} settings")
    for e in entries:
        h = e.spec_hash()
        name = e.provenance.get("spec_name") or ("NREL 5MW embedded" if h == default_hash else "deck turbine")
        made = f" [OpenFAST {e.provenance['openfast_version']}]" if e.provenance.get("openfast_version") else ""
        click.echo(f"{e.source:<8} {e.case:<28} {f'{name} {h}':<38} {settings_summary(e.settings())}{made}")
    click.echo(f"{len(entries)} reference(s)")


@reference_group.command("convert")
@click.argument("cases", nargs=-1)
@click.option("--shared", "shared", type=click.Path(file_okay=False), default=None,
              help="Folder holding <case>/<case>.out and case.json (default: ../shared/reference/openfast).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Output folder (default: reference/openfast).")
def convert(cases: tuple[str, ...], shared: str | None, out_dir: str | None) -> None:
    """Convert the shared OpenFAST reference runs (CASES, default: all) into compact, byte-reproducible .npz
    package data, each read back and compared bit for bit."""
    from harness.results.convert import DEFAULT_OUT, DEFAULT_SHARED, case_dirs, convert_case

    dirs = case_dirs(Path(shared) if shared else DEFAULT_SHARED, cases)
    out = Path(out_dir) if out_dir else DEFAULT_OUT
    out.mkdir(parents=True, exist_ok=True)
    total = 0
    for d in dirs:
        npz_path, json_path = convert_case(d, out)
        total += npz_path.stat().st_size + json_path.stat().st_size
        src_mb = (d / f"{d.name}.out").stat().st_size / 1e6
        click.echo(f"{d.name:24s} {src_mb:7.2f} MB .out -> {npz_path.stat().st_size / 1e6:6.2f} MB .npz")
    click.echo(f"{'total':24s} {total / 1e6:22.2f} MB in {out}")


COMMANDS = (reference_group,)
