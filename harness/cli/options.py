"""Options shared by several ``kanewt`` commands."""

from __future__ import annotations

import click

from harness.errors import KanewtError

deck_option = click.option("--deck", type=click.Path(dir_okay=False), default=None,
                           help="Read the turbine from an OpenFAST .fst deck instead of the default.")
refs_option = click.option("--refs", "refs", type=click.Path(file_okay=False), default=None,
                           help="A folder of user OpenFAST references (`kanewt reference make`), searched before "
                                "$KANEWT_REFS, the package data and ../shared.")
spec_option = click.option("--spec", "spec_path", type=click.Path(), default=None,
                           help="Read the turbine from a kanewt turbine folder or turbine.toml.")


def split_list(text: str | None) -> list[str] | None:
    """``"a, b,"`` -> ``["a", "b"]`` (None for no text or no items)."""
    if text is None:
        return None
    items = [t.strip() for t in text.split(",") if t.strip()]
    return items or None


def parse_key_values(options: tuple[str, ...]) -> dict[str, str]:
    """``("k=v", ...)`` (repeated ``--option``) -> ``{"k": "v"}``."""
    extra = {}
    for opt in options:
        if "=" not in opt:
            raise KanewtError(f"--option expects KEY=VALUE, found {opt!r}")
        k, v = opt.split("=", 1)
        extra[k.strip()] = v.strip()
    return extra
