"""The paper's studies, built on the backends through the registry: loss of dynamics and derivation cost.

Each study contributes one command to ``kanewt study`` (:func:`study_commands`); the CLI
(:mod:`harness.cli`) attaches them, so it never needs to know a study's modules.
"""

from __future__ import annotations

import click


def study_commands() -> dict[str, click.Command]:
    """The studies' commands by name: ``loss`` (:mod:`.loss_of_dynamics`) and ``derive``
    (:mod:`.derivation_cost`)."""
    from harness.studies.derivation_cost.cli import derive_command
    from harness.studies.loss_of_dynamics.cli import loss_command

    return {"loss": loss_command, "derive": derive_command}
