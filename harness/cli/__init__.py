"""The ``kanewt`` command line: one click group.

Commands: ``spec``, ``cases`` (:mod:`.spec`); ``backends``, ``simulate``, ``modes`` (:mod:`.simulate`);
``compare``, ``report``, ``nightly`` (:mod:`.verify`); ``bench`` (:mod:`.bench`); ``campbell``
(:mod:`.campbell`); ``study loss``, ``study derive`` and the alias ``derive`` (:mod:`.study`, contributed by
:mod:`harness.studies`);
``reference make``, ``reference list`` and ``reference convert`` (:mod:`.reference`).

Exit codes: 0 success, 1 a comparison or gate failed, 2 bad input (one-line message, no traceback).
``python -m harness.cli`` is the same program.
"""

from __future__ import annotations

import click

from harness.cli import bench, reference, simulate, spec, study, verify
from harness.cli.campbell import campbell_command
from harness.errors import KanewtError

__all__ = ["cli", "main"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="kanewt")
def cli() -> None:
    """kanewt: verification and benchmarking harness for flexible multibody wind-turbine models.

    One turbine specification (default: the NREL 5MW land-based turbine) is built in several
    independent backends (Kane's method, Exudyn, symbolic Euler-Lagrange, a reduced literature model)
    and compared with OpenFAST reference results.
    """


for _command in (*spec.COMMANDS, *simulate.COMMANDS, *verify.COMMANDS, *bench.COMMANDS, *study.COMMANDS,
                 *reference.COMMANDS):
    cli.add_command(_command)
cli.add_command(study.derive_alias, "derive")
cli.add_command(campbell_command)

# click >= 8.2 raises this for a group called without a command; older versions print the help and exit.
_NO_ARGS_IS_HELP: type[BaseException] | tuple[()] = getattr(click.exceptions, "NoArgsIsHelpError", ())


def _one_line(text: str) -> str:
    """``text`` on one line: its non-blank lines joined by ``"; "``."""
    parts = [line.strip() for line in text.splitlines() if line.strip()]
    return "; ".join(parts)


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
