"""``kanewt study``: the paper's studies (``loss``, ``derive``), contributed by :mod:`harness.studies`.

``kanewt derive`` stays as an alias of ``kanewt study derive``.
"""

from __future__ import annotations

import click

from harness.studies import study_commands


@click.group("study")
def study_group() -> None:
    """The paper's studies: loss of dynamics (loss) and derivation cost (derive)."""


_STUDIES = study_commands()
for _name, _command in _STUDIES.items():
    study_group.add_command(_command, _name)

#: ``kanewt derive``: the derivation-cost study under its earlier name
derive_alias = _STUDIES["derive"]

COMMANDS = (study_group,)
