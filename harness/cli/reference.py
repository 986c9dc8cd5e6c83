"""``kanewt reference``: maintaining the shipped OpenFAST reference data (``reference/openfast/``)."""

from __future__ import annotations

from pathlib import Path

import click


@click.group("reference")
def reference_group() -> None:
    """The OpenFAST reference data shipped with kanewt."""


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
