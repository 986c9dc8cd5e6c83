"""``kanewt study loss``: run the loss-of-dynamics study and (optionally) refresh its stored numbers."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("loss")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Output folder (default: reports/): <out>/loss_of_dynamics.json and the run files.")
@click.option("--reuse", is_flag=True, help="Re-analyse the stored run files instead of re-running them.")
@click.option("--short", is_flag=True,
              help="The short study (full, reduced and kicked reduced model, 50 s; about 45 s of CPU) that the "
                   "default test run repeats.")
@click.option("--write-golden", "write_golden", is_flag=True,
              help="Also store the study's numbers in reference/reduced/ (study.json; with --short "
                   "short_study.json and short_run.json).")
@click.option("--quiet", is_flag=True, help="Print only the files written.")
def loss_command(out_dir: str | None, reuse: bool, short: bool, write_golden: bool, quiet: bool) -> None:
    """Loss-of-dynamics study (paper section 4, Fig 12): the reduced literature model against the full
    kane_native model and OpenFAST on rated_steady, with the ablations of the full model. The full study
    is 13 runs of 100 s (about 10 min of CPU; use nice)."""
    from harness.studies.loss_of_dynamics import golden
    from harness.studies.loss_of_dynamics.runs import FULL, SHORT
    from harness.studies.loss_of_dynamics.study import study

    config = SHORT if short else FULL
    log = (lambda _msg: None) if quiet else click.echo
    report = study(Path(out_dir) if out_dir else None, config, reuse=reuse, log=log)
    for line in report["mechanism"]["findings"]:
        log(line)
    if write_golden:
        click.echo(f"wrote {golden.write(golden.STUDY_FILES[config.variant], golden.study_numbers(report))}")
        if short:
            click.echo(f"wrote {golden.write('short_run.json', golden.short_run_numbers())}")
