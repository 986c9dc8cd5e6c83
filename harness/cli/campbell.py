"""``kanewt campbell``: a backend's Campbell diagram (modes of the periodic linearization after MBC3 over rpm).

The command is a :class:`click.Command` for the main group (``harness.cli``); errors of input (a bad ``--rpm``,
a backend without the capability, an unknown case) are :class:`harness.errors.KanewtError`, printed on one line
with exit code 2 by ``harness.cli.main``; exit code 1 when a comparison with OpenFAST misses the targets.
"""

from __future__ import annotations

import json
import math
from typing import Any

import click

from harness.cli.options import parse_key_values
from harness.errors import KanewtError

__all__ = ["campbell_command", "format_table"]

_REFERENCE_CHOICES = ("stored", "live", "none")


def format_table(run: Any) -> list[str]:
    """Lines of the table: one row per mode name, frequency (Hz) and damping ratio (%) per rotor speed."""
    series = run.by_name()
    width = max([len(n.name) for n in series] + [4])
    block = 19
    lines = [f"{'':<{width}}" + "".join(f"{f'{rpm:g} rpm':>{block}}" for rpm in run.rpms),
             f"{'mode':<{width}}" + f"{'f (Hz)':>10}{'zeta (%)':>9}" * len(run.rpms)]
    lines.append("-" * len(lines[1]))
    for n in series:
        cells = [f"{f:>10.4f}{100 * z:>9.3f}" if math.isfinite(f) else f"{'-':>10}{'':>9}"
                 for f, z in zip(n.natural_frequency_hz, n.damping_ratio, strict=True)]
        lines.append(f"{n.name:<{width}}" + "".join(cells))
    return lines


def _comparison_lines(comparisons: list[Any]) -> list[str]:
    lines = []
    for c in comparisons:
        worst_f = max(c.checked, key=lambda r: abs(r.frequency_rel_error or math.inf), default=None)
        worst_z = max(c.checked, key=lambda r: abs(r.damping_error_pp or math.inf), default=None)
        verdict = "PASS" if c.passed else "FAIL"
        if worst_f is None or worst_z is None:
            lines.append(f"{c.rpm:g} rpm vs {c.source}: no reference mode below the frequency limit")
            continue
        lines.append(f"{c.rpm:g} rpm vs {c.source}: {verdict} ({len(c.checked)} modes below 3 Hz; worst frequency "
                     f"{100 * c.worst_frequency_rel_error:.4f} % ({worst_f.name}), worst damping "
                     f"{c.worst_damping_error_pp:.4f} pp ({worst_z.name}); targets 1 %, 0.5 pp)")
    return lines


@click.command("campbell")
@click.option("--backend", "backend_name", default="kane_native", show_default=True, help="Backend name.")
@click.option("--case", "case", required=True, help="Built-in case name or case file (made structural per rpm).")
@click.option("--spec", "spec_path", type=click.Path(), default=None, help="kanewt turbine folder or turbine.toml.")
@click.option("--deck", type=click.Path(dir_okay=False), default=None, help="Read the turbine from an OpenFAST deck.")
@click.option("--rpm", "rpm_text", required=True, metavar="START:STOP:COUNT",
              help="Rotor speeds in rpm: start:stop:count (both ends included) or a list a,b,c.")
@click.option("--azimuths", type=int, default=36, show_default=True, help="Linearization azimuths per revolution.")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None, help="Write the result as JSON.")
@click.option("--reference", type=click.Choice(_REFERENCE_CHOICES), default="stored", show_default=True,
              help="Compare with OpenFAST: stored reference points, also live runs where none is stored, or not.")
@click.option("--option", "options", multiple=True, metavar="KEY=VALUE", help="Backend-specific option.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
@click.pass_context
def campbell_command(ctx: click.Context, backend_name: str, case: str, spec_path: str | None, deck: str | None,
                     rpm_text: str, azimuths: int, json_path: str | None, reference: str, options: tuple[str, ...],
                     quiet: bool) -> None:
    """Campbell diagram: modes (frequency, damping) of the periodic linearization after MBC3, per rotor speed."""
    from harness.atomicio import atomic_write
    from harness.run.campbell import check_azimuths, parse_rpms, run_campbell
    from harness.run.inputs import load_spec
    from harness.run.progress import progress_bar
    from harness.run.registry import get_backend
    from harness.spec.cases import get_case
    from harness.verify.campbell import compare_run, reference_points

    rpms = parse_rpms(rpm_text)
    n_az = check_azimuths(azimuths)
    if get_backend(backend_name).campbell is None:
        raise KanewtError(f"backend {backend_name} cannot compute a Campbell diagram (no periodic linearization)")
    spec_, case_ = load_spec(spec_path, deck), get_case(case)
    extra = parse_key_values(options)
    with progress_bar(f"{backend_name}: campbell", len(rpms), quiet=quiet) as update:
        run = run_campbell(backend_name, spec_, case_, rpms, n_az, options=extra, progress=update)
    for line in format_table(run):
        click.echo(line)
    comparisons = []
    if reference != "none":
        refs = reference_points(spec_, case_, rpms, n_az, live=reference == "live")
        comparisons = compare_run(run, refs)
        click.echo("")
        for line in _comparison_lines(comparisons) or ["no OpenFAST reference for these rotor speeds, turbine and "
                                                       "case (use --reference live with an OpenFAST executable)"]:
            click.echo(line)
    if json_path:
        doc = run.to_json()
        doc["comparison"] = [c.to_json() for c in comparisons]
        with atomic_write(json_path) as fh:
            json.dump(doc, fh, indent=1, allow_nan=False)
        click.echo(f"wrote {json_path}")
    if comparisons and not all(c.passed for c in comparisons):
        ctx.exit(1)
