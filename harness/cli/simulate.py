"""``kanewt backends``, ``kanewt simulate`` and ``kanewt modes``: the backends and running them."""

from __future__ import annotations

import time

import click

from harness.cli.options import deck_option, parse_key_values, spec_option
from harness.errors import KanewtError


@click.command("backends")
def backends_cmd() -> None:
    """List the registered backends."""
    from harness.run.registry import available_backends, broken_backends

    for name, b in sorted(available_backends().items()):
        click.echo(f"{name:<20} {b.version():<12} {b.description}")
    for pkg, why in broken_backends().items():
        click.echo(f"{pkg:<20} FAILED TO LOAD: {why}")


@click.command("simulate")
@click.option("--backend", "backend_name", required=True, help="Backend name (see `kanewt backends`).")
@click.option("--case", "case", default=None, help="Built-in case name or a .toml/.json case file.")
@deck_option
@spec_option
@click.option("--out", "out", type=click.Path(dir_okay=False), required=True, help="Output .out file.")
@click.option("--tmax", type=float, default=None, help="Override the case's simulated time (s).")
@click.option("--option", "options", multiple=True, metavar="KEY=VALUE", help="Backend-specific option.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def simulate(backend_name: str, case: str | None, deck: str | None, spec_path: str | None, out: str,
             tmax: float | None, options: tuple[str, ...], quiet: bool) -> None:
    """Run one backend on one case and write an OpenFAST-style .out file."""
    from harness.results import write_out
    from harness.run.inputs import resolve_inputs
    from harness.run.runner import run_backend

    spec_, case_ = resolve_inputs(case, deck, spec_path)
    if tmax is not None:
        case_ = case_.with_sim(tmax=tmax)
    extra = parse_key_values(options)
    t0 = time.perf_counter()
    result = run_backend(backend_name, spec_, case_, quiet=quiet, extra=extra)
    path = write_out(result, out)
    click.echo(f"{backend_name} on {case_.name}: {case_.sim.tmax:g} s simulated in "
               f"{result.metadata.get('wall_time_s', time.perf_counter() - t0):.2f} s wall; wrote {path}")


@click.command("modes")
@click.option("--backend", "backend_name", default="kane_native", show_default=True)
@click.option("--case", "case", required=True, help="Built-in case name or case file.")
@deck_option
@spec_option
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None, help="Also write JSON.")
@click.option("--option", "options", multiple=True, metavar="KEY=VALUE",
              help="Backend-specific option (openfast: exe=PATH, run_dir=DIR, timeout=S).")
def modes_cmd(backend_name: str, case: str, deck: str | None, spec_path: str | None,
              json_path: str | None, options: tuple[str, ...]) -> None:
    """Linearize about the case's state with zero deflections and print each mode (Hz, % damping).

    The structure alone (no aerodynamics, no generator torque) with the case's DOFs, rotor speed, azimuth,
    pitch and yaw; --backend openfast runs OpenFAST's own linearization (its .lin file).
    """
    import inspect
    import json

    from harness.atomicio import atomic_write
    from harness.run.inputs import resolve_inputs
    from harness.run.registry import get_backend

    backend = get_backend(backend_name)
    if backend.modes is None:
        raise KanewtError(f"backend {backend_name} does not provide a linearization")
    extra = parse_key_values(options)
    if extra and "options" not in inspect.signature(backend.modes).parameters:
        raise KanewtError(f"backend {backend_name}'s linearization takes no options; found {', '.join(extra)}")
    spec_, case_ = resolve_inputs(case, deck, spec_path)
    found = backend.modes(spec_, case_, options=extra) if extra else backend.modes(spec_, case_)
    click.echo(f"{'mode':>4} {'freq (Hz)':>10} {'damping (%)':>12}  dominant DOF")
    for k, m in enumerate(found, start=1):
        click.echo(f"{k:>4} {m.frequency_hz:>10.4f} {100 * m.damping_ratio:>12.3f}  {m.dominant_dof}")
    if json_path:
        doc = {"backend": backend_name, "case": case_.name,
               "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                          "dominant_dof": m.dominant_dof, "participation": m.participation} for m in found]}
        with atomic_write(json_path) as fh:
            json.dump(doc, fh, indent=2)


COMMANDS = (backends_cmd, simulate, modes_cmd)
