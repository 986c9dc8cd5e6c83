"""The turbine and the case a command runs on: one place that resolves ``--spec``, ``--deck`` and ``--case``.

A turbine comes from the embedded default, a kanewt turbine folder or ``turbine.toml`` (``--spec``), or an
OpenFAST deck (``--deck``), and is validated; a case is a built-in name or a case file, or the deck's own
case when a deck is given without one.
"""

from __future__ import annotations

from pathlib import Path

from harness.errors import KanewtError
from harness.spec import default_spec
from harness.spec.cases import Case, case_from_deck, get_case
from harness.spec.model import TurbineSpec

__all__ = ["load_spec", "resolve_inputs"]


def load_spec(path: str | Path | None = None, deck: str | Path | None = None) -> TurbineSpec:
    """The default turbine, a kanewt turbine folder/TOML (``path``) or an OpenFAST deck (``deck``)."""
    from harness.spec.validate import validate

    if deck is not None:
        from harness.deck.reader import read_deck

        return validate(read_deck(deck).spec, str(deck))
    if path is not None:
        from harness.spec.files import read_spec

        return validate(read_spec(path), str(path))
    return default_spec()


def resolve_inputs(case: str | None, deck: str | Path | None = None,
                   spec_path: str | Path | None = None) -> tuple[TurbineSpec, Case]:
    """The turbine and the case named on the command line (a deck also supplies its own case when ``case``
    is None)."""
    spec = load_spec(spec_path, deck)
    if case is not None:
        return spec, get_case(case)
    if deck is None:
        raise KanewtError("give --case NAME_OR_FILE (or --deck FILE.fst to use the deck's own case)")
    from harness.deck.reader import read_deck

    return spec, case_from_deck(read_deck(deck).case)
