"""The ``kanewt`` command line.

Exit codes: 0 success, 1 a comparison or gate failed, 2 bad input (one-line message, no traceback).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from harness.errors import KanewtError


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="kanewt")
def cli() -> None:
    """kanewt: verification and benchmarking harness for flexible multibody wind-turbine models.

    One turbine specification (default: the NREL 5MW land-based turbine) is built in several
    independent backends (Kane's method, Exudyn, symbolic Euler-Lagrange, a reduced literature model)
    and compared with OpenFAST reference results.
    """


# ------------------------------------------------------------------------------------------------- spec
@cli.group()
def spec() -> None:
    """The turbine specification."""


_deck_opt = click.option("--deck", type=click.Path(dir_okay=False), default=None,
                         help="Read the turbine from an OpenFAST .fst deck instead of the default.")
_spec_opt = click.option("--spec", "spec_path", type=click.Path(), default=None,
                         help="Read the turbine from a kanewt turbine folder or turbine.toml.")


@spec.command("show")
@_deck_opt
@_spec_opt
def spec_show(deck: str | None, spec_path: str | None) -> None:
    """Print the mass and frequency summary the way ElastoDyn's .sum file does."""
    from harness.physics.structure import turbine_parameters
    from harness.spec import load_spec, spec_hash

    s = load_spec(spec_path, deck)
    p = turbine_parameters(s)
    summ = p.summary()
    src = deck or spec_path or "embedded default"
    click.echo(f"Turbine: {s.name}  (source: {src}; spec hash {spec_hash(s)})")
    click.echo("")
    click.echo("Rotor and tower mass properties (ElastoDyn summary):")
    rows = [("HubHt", "Hub height", "m", "{:.3f}"), ("RotMass", "Rotor mass", "kg", "{:.2f}"),
            ("RotIner", "Rotor inertia about the shaft", "kg m^2", "{:.2f}"),
            ("TwrTpMass", "Tower-top mass", "kg", "{:.2f}"), ("TwrMass", "Tower mass", "kg", "{:.2f}"),
            ("TurbMass", "Turbine mass", "kg", "{:.2f}"), ("BldMass", "Blade mass (each)", "kg", "{:.2f}"),
            ("FirstMom", "Blade first mass moment", "kg m", "{:.2f}"),
            ("SecondMom", "Blade second mass moment", "kg m^2", "{:.2f}"),
            ("BldCG", "Blade CM from the root", "m", "{:.3f}")]
    for key, label, unit, fmt in rows:
        click.echo(f"  {key:<10} {fmt.format(summ[key]):>16} {unit:<7} {label}")
    click.echo("")
    click.echo("Uncoupled non-rotating modal frequencies (no tip/top mass; they set the structural damping):")
    for key in ("FreqBF1", "FreqBF2", "FreqBE1", "FreqTFA1", "FreqTFA2", "FreqTSS1", "FreqTSS2"):
        click.echo(f"  {key:<10} {summ[key]:>16.4f} Hz")
    click.echo("")
    click.echo(f"  BldNodes {s.blade.BldNodes}, TwrNodes {s.tower.TwrNodes}, "
               f"{len(s.aero_blade.BlSpn)} aerodynamic nodes, {len(s.airfoils)} airfoils")


@spec.command("write")
@click.argument("folder", type=click.Path(file_okay=False))
@_deck_opt
@_spec_opt
def spec_write(folder: str, deck: str | None, spec_path: str | None) -> None:
    """Write the turbine (e.g. read from an OpenFAST deck) in kanewt's own format to FOLDER."""
    from harness.spec import load_spec
    from harness.spec.files import write_spec

    click.echo(f"wrote {write_spec(load_spec(spec_path, deck), folder)}")


# ------------------------------------------------------------------------------------------------ cases
@cli.group()
def cases() -> None:
    """Load cases."""


@cases.command("list")
def cases_list() -> None:
    """List the built-in cases."""
    from harness.spec.cases import builtin_case_names, get_case

    for name in builtin_case_names():
        c = get_case(name)
        active = [k for k, v in c.dofs.items() if v]
        wind = f"{c.wind.speed:g} m/s" if c.aero_enabled else "no aero"
        click.echo(f"{name:<22} {wind:<10} {c.initial.RotSpeed:5.1f} rpm  {c.sim.tmax:6.1f} s  "
                   f"VSContrl {c.vscontrl}  {len(active)} ElastoDyn DOF flags on")


@cases.command("show")
@click.argument("case")
def cases_show(case: str) -> None:
    """Print a case (built-in name or file) with every key explicit, as JSON."""
    import json

    from harness.spec.cases import get_case

    click.echo(json.dumps(get_case(case).to_dict(), indent=2))


# --------------------------------------------------------------------------------------------- backends
@cli.command("backends")
def backends_cmd() -> None:
    """List the registered backends."""
    from harness.run.registry import available_backends, broken_backends

    for name, b in sorted(available_backends().items()):
        click.echo(f"{name:<20} {b.version():<12} {b.description}")
    for pkg, why in broken_backends().items():
        click.echo(f"{pkg:<20} FAILED TO LOAD: {why}")


# --------------------------------------------------------------------------------------------- simulate
def resolve_inputs(case: str | None, deck: str | None, spec_path: str | None):
    """The turbine and the case named on the command line (a deck also supplies its own case)."""
    from harness.spec import load_spec
    from harness.spec.cases import case_from_deck, get_case

    spec_ = load_spec(spec_path, deck)
    if case is None:
        if deck is None:
            raise KanewtError("give --case NAME_OR_FILE (or --deck FILE.fst to use the deck's own case)")
        from harness.deck.reader import read_deck

        return spec_, case_from_deck(read_deck(deck).case)
    return spec_, get_case(case)


@cli.command()
@click.option("--backend", "backend_name", required=True, help="Backend name (see `kanewt backends`).")
@click.option("--case", "case", default=None, help="Built-in case name or a .toml/.json case file.")
@_deck_opt
@_spec_opt
@click.option("--out", "out", type=click.Path(dir_okay=False), required=True, help="Output .out file.")
@click.option("--tmax", type=float, default=None, help="Override the case's simulated time (s).")
@click.option("--option", "options", multiple=True, metavar="KEY=VALUE", help="Backend-specific option.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def simulate(backend_name: str, case: str | None, deck: str | None, spec_path: str | None, out: str,
             tmax: float | None, options: tuple[str, ...], quiet: bool) -> None:
    """Run one backend on one case and write an OpenFAST-style .out file.

    A controller DLL's own files (ROSCO's debug file X.RO.dbg for --out X.out) are written beside the
    output file, never beside the controller's input file."""
    from harness.run.runner import run_backend

    spec_, case_ = resolve_inputs(case, deck, spec_path)
    if tmax is not None:
        case_ = case_.with_sim(tmax=tmax)
    extra = {}
    for opt in options:
        if "=" not in opt:
            raise KanewtError(f"--option expects KEY=VALUE, found {opt!r}")
        k, v = opt.split("=", 1)
        extra[k.strip()] = v.strip()
    t0 = time.perf_counter()
    target = Path(out)
    if not target.parent.is_dir():
        raise KanewtError(f"{target.parent}: output folder of --out does not exist")
    stem = target.name[: -len(".out.gz")] if target.name.endswith(".out.gz") else target.stem
    result = run_backend(backend_name, spec_, case_, quiet=quiet, extra=extra, output_dir=target.parent,
                         output_stem=stem)
    from harness.results import write_out

    path = write_out(result, out)
    click.echo(f"{backend_name} on {case_.name}: {case_.sim.tmax:g} s simulated in "
               f"{result.metadata.get('wall_time_s', time.perf_counter() - t0):.2f} s wall; wrote {path}")


# click >= 8.2 raises this for a group called without a command; older versions print the help and exit.
_NO_ARGS_IS_HELP: type[BaseException] | tuple[()] = getattr(click.exceptions, "NoArgsIsHelpError", ())


def _one_line(text: str) -> str:
    """``text`` on one line: its non-blank lines joined by ``"; "``."""
    parts = [line.strip() for line in text.splitlines() if line.strip()]
    return "; ".join(parts)


@cli.command("modes")
@click.option("--backend", "backend_name", default="kane_native", show_default=True)
@click.option("--case", "case", required=True, help="Built-in case name or case file.")
@_deck_opt
@_spec_opt
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None, help="Also write JSON.")
def modes_cmd(backend_name: str, case: str, deck: str | None, spec_path: str | None,
              json_path: str | None) -> None:
    """Linearize about the case's state with zero deflections and print each mode (Hz, % damping)."""
    import json

    from harness.atomicio import atomic_write
    from harness.run.registry import get_backend

    backend = get_backend(backend_name)
    if backend.modes is None:
        raise KanewtError(f"backend {backend_name} does not provide a linearization")
    spec_, case_ = resolve_inputs(case, deck, spec_path)
    found = backend.modes(spec_, case_)
    click.echo(f"{'mode':>4} {'freq (Hz)':>10} {'damping (%)':>12}  dominant DOF")
    for k, m in enumerate(found, start=1):
        click.echo(f"{k:>4} {m.frequency_hz:>10.4f} {100 * m.damping_ratio:>12.3f}  {m.dominant_dof}")
    if json_path:
        doc = {"backend": backend_name, "case": case_.name,
               "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                          "dominant_dof": m.dominant_dof, "participation": m.participation} for m in found]}
        with atomic_write(json_path) as fh:
            json.dump(doc, fh, indent=2)


def _attach_commands() -> None:
    """The harness commands (compare, report, nightly, bench) and the symbolic derivation command."""
    from harness.cli.verify import COMMANDS

    for command in COMMANDS:
        cli.add_command(command)
    try:
        from backends.lagrange_symbolic.cli import derive_command
    except ImportError:  # pragma: no cover - the symbolic backend failed to import; `kanewt backends` says why
        return
    cli.add_command(derive_command)


_attach_commands()


def main(argv: list[str] | None = None) -> int:
    """Entry point: user errors print one line and exit 2; a command's ``ctx.exit(code)`` is returned."""
    try:
        rv = cli.main(args=argv, prog_name="kanewt", standalone_mode=False)
    except KanewtError as exc:
        click.echo("kanewt: error: " + (_one_line(str(exc)) or type(exc).__name__), err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("kanewt: aborted", err=True)
        return 130
    except _NO_ARGS_IS_HELP as exc:  # bare `kanewt` or `kanewt spec`: show the help
        exc.show()
        return 2
    except click.UsageError as exc:
        hint = f" (see '{exc.ctx.command_path} --help')" if exc.ctx is not None else ""
        click.echo(f"kanewt: error: {_one_line(exc.format_message())}{hint}", err=True)
        return 2
    except click.ClickException as exc:
        click.echo(f"kanewt: error: {_one_line(exc.format_message())}", err=True)
        return 2
    except click.exceptions.Exit as exc:
        return int(exc.exit_code)
    except SystemExit as exc:  # click may raise this for --help/--version
        return int(exc.code or 0)
    # In non-standalone mode click returns the exit code of ctx.exit(code) (and None otherwise).
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
