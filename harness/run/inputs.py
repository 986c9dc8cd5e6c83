"""The turbine and the case a command runs on: one place that resolves ``--spec``, ``--deck`` and ``--case``.

A turbine comes from the embedded default, a kanewt turbine folder or ``turbine.toml`` (``--spec``), or an
OpenFAST deck (``--deck``), and is validated; a case is a built-in name, a case file or the name of a user or
shared reference (its ``case.json``), or the deck's own case when a deck is given without one.

The tolerance file (:mod:`harness.verify.tolerances`) may declare cases of other turbines (a ``spec`` or
``deck`` and a ``case_file``): such a case name works wherever a built-in one does and brings its turbine
(:func:`declared_inputs`), and a deck's own case that is one of them, same turbine and same physics, takes
its name (:func:`declared_name`), so that its references, tolerances and golden metrics are found.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

from harness.errors import KanewtError
from harness.spec import default_spec
from harness.spec.cases import Case, builtin_case_names, case_from_deck, get_case
from harness.spec.model import TurbineSpec

if TYPE_CHECKING:
    from harness.verify.tolerances import Tolerances

__all__ = ["case_inputs", "declared_inputs", "declared_name", "declared_sources", "load_spec", "named_case",
           "resolve_inputs"]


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


def named_case(name: str | Path) -> Case:
    """A case file, a built-in case, or the case of a user or shared reference of that name (its case.json,
    :func:`harness.results.library.find_case`: e.g. ``rosco_16ms`` of ``../shared/reference/openfast``)."""
    text = str(name)
    if Path(text).suffix.lower() in (".toml", ".json") or text in builtin_case_names():
        return get_case(text)
    from harness.results.library import find_case

    return find_case(text)


def _deck_case(deck: str | Path) -> Case:
    from harness.deck.reader import read_deck

    return case_from_deck(read_deck(deck).case)


def declared_inputs(name: str, tolerances: Tolerances | None = None) -> tuple[TurbineSpec, Case] | None:
    """The turbine and case of ``name`` when the tolerance file declares them (``spec``/``deck``,
    ``case_file``), named ``name``; None when it does not. A declared deck or file that is missing is a
    :class:`~harness.errors.KanewtError` naming it."""
    from harness.verify.tolerances import load_tolerances

    ct = (tolerances or load_tolerances()).cases.get(name)
    if ct is None or not ct.declares_inputs:
        return None
    for what, p in (("turbine", ct.spec_path), ("deck", ct.deck_path), ("case file", ct.case_path)):
        if p is not None and not Path(p).exists():
            raise KanewtError(f"case {name!r}: its {what} {p} (declared in the tolerance file) does not exist")
    spec = load_spec(ct.spec_path, ct.deck_path)
    if ct.case_path is not None:
        case = get_case(ct.case_path)
    elif ct.deck_path is not None:
        case = _deck_case(ct.deck_path)
    else:
        case = get_case(name)
    return spec, dataclasses.replace(case, name=name)


def declared_sources(name: str, tolerances: Tolerances | None = None) -> tuple[str | None, str | None]:
    """``(spec_path, deck)`` the tolerance file declares for case ``name`` (both None: the embedded turbine),
    the files a task gives its worker to read the turbine from."""
    from harness.verify.tolerances import load_tolerances

    ct = (tolerances or load_tolerances()).cases.get(name)
    return (None, None) if ct is None else (ct.spec_path, ct.deck_path)


def case_inputs(name: str, tolerances: Tolerances | None = None) -> tuple[TurbineSpec, Case]:
    """The turbine and case of a case name of the gates, reports and nightly: as the tolerance file declares
    them (:func:`declared_inputs`), else the built-in case, case file or reference case (:func:`named_case`) on
    the embedded turbine."""
    return declared_inputs(name, tolerances) or (default_spec(), named_case(name))


def declared_name(spec: TurbineSpec, case: Case, tolerances: Tolerances | None = None) -> str | None:
    """The tolerance file's case with the turbine of ``spec`` and the physics of ``case`` (everything but the
    name, the outputs and the record length, :func:`harness.spec.case_compare.physics_difference`), or None."""
    from harness.spec import spec_hash
    from harness.spec.case_compare import physics_difference
    from harness.verify.tolerances import load_tolerances

    tol = tolerances or load_tolerances()
    want = spec_hash(spec)
    for name, ct in tol.cases.items():
        if not ct.declares_inputs:
            continue
        try:
            found = declared_inputs(name, tol)
        except KanewtError:
            continue
        if found is None or spec_hash(found[0]) != want:
            continue
        if physics_difference(found[1].to_dict(), case.to_dict(), spec.hub_height) is None:
            return name
    return None


def resolve_inputs(case: str | None, deck: str | Path | None = None,
                   spec_path: str | Path | None = None) -> tuple[TurbineSpec, Case]:
    """The turbine and the case named on the command line: ``case`` a built-in name, a case file or a case the
    tolerance file declares (which brings its own turbine unless ``deck``/``spec_path`` give one); a deck also
    supplies its own case when ``case`` is None, named after the declared case it equals, if any, else after
    the ``.fst`` file."""
    if case is not None:
        declared = None if Path(case).suffix.lower() in (".toml", ".json") else declared_inputs(case)
        if declared is not None:
            spec = load_spec(spec_path, deck) if (deck or spec_path) else declared[0]
            return spec, declared[1]
        return load_spec(spec_path, deck), named_case(case)
    if deck is None:
        raise KanewtError("give --case NAME_OR_FILE (or --deck FILE.fst to use the deck's own case)")
    spec, own = load_spec(spec_path, deck), _deck_case(deck)
    name = declared_name(spec, own)
    return spec, own if name is None else dataclasses.replace(own, name=name)
