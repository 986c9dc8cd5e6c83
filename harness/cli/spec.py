"""``kanewt spec`` (the turbine specification) and ``kanewt cases`` (load cases)."""

from __future__ import annotations

import click

from harness.cli.options import deck_option, spec_option

#: (ElastoDyn .sum name, label, format) of the mass summary; units from harness.physics.structure
_MASS_ROWS = (("HubHt", "Hub height", "{:.3f}"), ("RotMass", "Rotor mass", "{:.2f}"),
              ("RotIner", "Rotor inertia about the shaft", "{:.2f}"), ("TwrTpMass", "Tower-top mass", "{:.2f}"),
              ("TwrMass", "Tower mass", "{:.2f}"), ("TurbMass", "Turbine mass", "{:.2f}"),
              ("BldMass", "Blade mass (each)", "{:.2f}"), ("FirstMom", "Blade first mass moment", "{:.2f}"),
              ("SecondMom", "Blade second mass moment", "{:.2f}"), ("BldCG", "Blade CM from the root", "{:.3f}"))
_FREQUENCIES = ("FreqBF1", "FreqBF2", "FreqBE1", "FreqTFA1", "FreqTFA2", "FreqTSS1", "FreqTSS2")


@click.group("spec")
def spec_group() -> None:
    """The turbine specification."""


@spec_group.command("show")
@deck_option
@spec_option
def spec_show(deck: str | None, spec_path: str | None) -> None:
    """Print the mass and frequency summary the way ElastoDyn's .sum file does."""
    from harness.physics.structure import SUMMARY_UNITS, turbine_parameters
    from harness.run.inputs import load_spec
    from harness.spec import spec_hash

    s = load_spec(spec_path, deck)
    summ = turbine_parameters(s).summary()
    src = deck or spec_path or "embedded default"
    click.echo(f"Turbine: {s.name}  (source: {src}; spec hash {spec_hash(s)})")
    click.echo("")
    click.echo("Rotor and tower mass properties (ElastoDyn summary):")
    for key, label, fmt in _MASS_ROWS:
        click.echo(f"  {key:<10} {fmt.format(summ[key]):>16} {SUMMARY_UNITS[key]:<7} {label}")
    click.echo("")
    click.echo("Uncoupled non-rotating modal frequencies (no tip/top mass; they set the structural damping):")
    for key in _FREQUENCIES:
        click.echo(f"  {key:<10} {summ[key]:>16.4f} Hz")
    click.echo("")
    click.echo(f"  BldNodes {s.blade.BldNodes}, TwrNodes {s.tower.TwrNodes}, "
               f"{len(s.aero_blade.BlSpn)} aerodynamic nodes, {len(s.airfoils)} airfoils")


@spec_group.command("write")
@click.argument("folder", type=click.Path(file_okay=False))
@deck_option
@spec_option
def spec_write(folder: str, deck: str | None, spec_path: str | None) -> None:
    """Write the turbine (e.g. read from an OpenFAST deck) in kanewt's own format to FOLDER."""
    from harness.run.inputs import load_spec
    from harness.spec.files import write_spec

    click.echo(f"wrote {write_spec(load_spec(spec_path, deck), folder)}")


@click.group("cases")
def cases_group() -> None:
    """Load cases."""


@cases_group.command("list")
def cases_list() -> None:
    """List the built-in cases."""
    from harness.spec.cases import builtin_case_names, get_case

    for name in builtin_case_names():
        c = get_case(name)
        active = [k for k, v in c.dofs.items() if v]
        wind = f"{c.wind.speed:g} m/s" if c.aero_enabled else "no aero"
        click.echo(f"{name:<22} {wind:<10} {c.initial.RotSpeed:5.1f} rpm  {c.sim.tmax:6.1f} s  "
                   f"VSContrl {c.vscontrl}  {len(active)} ElastoDyn DOF flags on")


@cases_group.command("show")
@click.argument("case")
def cases_show(case: str) -> None:
    """Print a case (built-in name or file) with every key explicit, as JSON."""
    import json

    from harness.spec.cases import get_case

    click.echo(json.dumps(get_case(case).to_dict(), indent=2))


COMMANDS = (spec_group, cases_group)
