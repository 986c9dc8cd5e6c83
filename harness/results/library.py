"""The reference library: where the OpenFAST reference of a (turbine, case) pair is found, and where new
references are stored.

Sources, searched in this order:

1. the user's reference folders: ``--refs DIR`` (the ``refs`` argument), then ``$KANEWT_REFS``
   (folders separated by ``os.pathsep``). ``kanewt reference make`` writes there, one folder per
   reference: ``<refs>/<case>/<spec_hash>/`` holding ``<case>.out.gz`` (OpenFAST's output, gzipped),
   ``case.json`` (the case in file form, every key explicit) and ``reference.json`` (provenance: the
   OpenFAST version, commit and executable, the deck hash, the turbine's name and spec hash, when);
2. the package data ``reference/openfast/<case>.npz`` (:mod:`harness.results.reference`): the project's
   OpenFAST v5 runs of the embedded NREL 5MW turbine, usable without ``../shared``; then the package's
   reference folders of other turbines in the user layout (:data:`PACKAGE_REFERENCE_FOLDERS`:
   ``reference/windpact/``, made by ``scripts/windpact_references.py``);
3. ``../shared/reference/openfast/<case>/`` when it sits beside the checkout: the project's measured runs
   with their decks (``<case>.out`` or ``<case>.out.gz``, and ``case.json``; without ``case.json``, a
   complete deck in ``deck/`` gives the turbine and its own case is the case, named after the folder).

A reference *matches* a request when its case name equals the case's name, it was made for the same turbine
(spec hash; the package and shared NREL 5MW runs are for the embedded default turbine, a shared case with a
complete deck for that deck's turbine) and, when the request gives the case, it simulates the same physics
(:func:`harness.spec.case_compare.physics_difference`: everything but the name, the outputs and the record
length). A reference for the same
case name that does not match is never used silently: :func:`find_reference` says what differs.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.errors import CaseError, KanewtError, MissingDeckFile
from harness.paths import SHARED_DIR
from harness.results.out import read_out, write_out
from harness.results.reference import load_reference as load_package_reference
from harness.results.reference import reference_case_config, reference_cases
from harness.results.result import Result
from harness.spec.case_compare import physics_difference
from harness.spec.model import TurbineSpec

__all__ = ["REFS_ENV", "OPENFAST_PROVENANCE", "ReferenceEntry", "user_reference_dirs", "reference_folder",
           "reference_entries", "find_reference", "find_case", "load_reference", "store_reference"]

#: Environment variable naming the user's reference folders.
REFS_ENV = "KANEWT_REFS"
#: Where the project's measured OpenFAST runs sit when ``../shared`` is beside the checkout.
SHARED_REFERENCE_DIR = SHARED_DIR / "reference" / "openfast"
#: Package-data folders (under ``reference/``) holding references of other turbines in the user layout.
PACKAGE_REFERENCE_FOLDERS = ("windpact",)
#: Metadata of an openfast result kept in a stored reference's provenance (``reference.json``).
OPENFAST_PROVENANCE = ("openfast_version", "openfast_commit", "openfast_header", "openfast_exe", "openfast_precision",
                       "openfast_compiler", "deck_sha256", "deck_files", "backend_version", "kanewt_version",
                       "git_commit", "wall_time_s")
_REFERENCE_JSON = "reference.json"
_FORMAT = "kanewt-reference-1"


@dataclass(frozen=True)
class ReferenceEntry:
    """One reference run: its case, the turbine it was made for and how to load it."""

    case: str
    source: str                        # "user", "package" or "shared"
    location: str                      # the folder or package file it comes from
    spec_hash: Callable[[], str]       # the turbine's spec hash (computed lazily: a shared deck is read)
    settings: Callable[[], dict[str, Any] | None]  # the case in file form, if known
    load: Callable[[], Result]
    provenance: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        return f"{self.source} reference {self.case} ({self.location})"


#: One reference folder, several (searched in order) or none.
RefsArg = str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None


def user_reference_dirs(refs: RefsArg = None) -> list[Path]:
    """``refs`` (a folder or a sequence of folders, if given) then the folders of ``$KANEWT_REFS``, in search
    order."""
    if refs is None:
        dirs: list[Path] = []
    elif isinstance(refs, str | os.PathLike):
        dirs = [Path(refs)]
    else:
        dirs = [Path(r) for r in refs]
    dirs += [Path(p) for p in os.environ.get(REFS_ENV, "").split(os.pathsep) if p.strip()]
    return dirs


def reference_folder(refs: str | os.PathLike[str] | None = None) -> Path:
    """The folder new references are stored in: ``refs``, else the first folder of ``$KANEWT_REFS``.

    Raises:
        KanewtError: neither is given (the message names both).
    """
    dirs = user_reference_dirs(refs)
    if not dirs:
        raise KanewtError(f"no reference folder: give --refs DIR (or --out DIR) or set {REFS_ENV}=DIR")
    return dirs[0]


# ---------------------------------------------------------------------------------------------- sources
@lru_cache(maxsize=1)
def _default_spec_hash() -> str:
    from harness.spec import default_spec, spec_hash

    return spec_hash(default_spec())


def _read_json(path: Path) -> dict[str, Any]:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise KanewtError(f"{path}:{exc.lineno}: invalid JSON: {exc.msg}") from None
    if not isinstance(doc, dict):
        raise KanewtError(f"{path}: expected a JSON object")
    return doc


def _user_entries(folder: Path, source: str = "user") -> Iterable[ReferenceEntry]:
    for meta_path in sorted(folder.glob(f"*/*/{_REFERENCE_JSON}")):
        ref_dir = meta_path.parent
        meta = _read_json(meta_path)
        case = str(meta.get("case", ref_dir.parent.name))
        out = ref_dir / f"{case}.out.gz"
        settings = _read_json(ref_dir / "case.json")
        yield ReferenceEntry(
            case=case, source=source, location=str(ref_dir), spec_hash=lambda m=meta: str(m.get("spec_hash")),
            settings=lambda s=settings: s, load=lambda p=out, m=meta: _with_meta(read_out(p), m),
            provenance=meta)


def _package_entries() -> Iterable[ReferenceEntry]:
    for case in reference_cases():
        yield ReferenceEntry(
            case=case, source="package", location=f"reference/openfast/{case}.npz", spec_hash=_default_spec_hash,
            settings=lambda c=case: _settings_of_doc(reference_case_config(c), f"reference/openfast/{c}"),
            load=lambda c=case: load_package_reference(c))
    from importlib import resources

    for name in PACKAGE_REFERENCE_FOLDERS:
        folder = Path(str(resources.files("reference").joinpath(name)))
        if folder.is_dir():
            yield from _user_entries(folder, source="package")


def _settings_of_doc(doc: dict[str, Any], where: str) -> dict[str, Any]:
    from harness.spec.cases import case_from_dict

    return case_from_dict(doc, where).to_dict()


@lru_cache(maxsize=32)
def _shared_spec_hash(case_dir: str) -> str:
    """The turbine of a shared reference: its deck's when the deck is complete, else the NREL 5MW (the
    shared decks of the NREL 5MW cases hold only the files that differ between cases)."""
    from harness.deck.reader import read_deck
    from harness.spec import spec_hash

    for fst in sorted(Path(case_dir, "deck").glob("*.fst")):
        try:
            return spec_hash(read_deck(fst).spec)
        except MissingDeckFile:
            continue
    return _default_spec_hash()


def _shared_entries() -> Iterable[ReferenceEntry]:
    if not SHARED_REFERENCE_DIR.is_dir():
        return
    for case_dir in sorted(p for p in SHARED_REFERENCE_DIR.iterdir() if p.is_dir()):
        case = case_dir.name
        out = next((p for p in (case_dir / f"{case}.out", case_dir / f"{case}.out.gz") if p.is_file()), None)
        case_json = case_dir / "case.json"
        decks = sorted((case_dir / "deck").glob("*.fst"))
        if out is None or not (case_json.is_file() or decks):
            continue
        settings = (lambda p=case_json: _settings_of_file(p)) if case_json.is_file() else (
            lambda f=str(decks[0]), c=case: _settings_of_deck(f, c))
        yield ReferenceEntry(
            case=case, source="shared", location=str(case_dir),
            spec_hash=lambda d=str(case_dir): _shared_spec_hash(d), settings=settings,
            load=lambda p=out, c=case: _with_meta(read_out(p), {"backend": "openfast", "case": c}))


@lru_cache(maxsize=32)
def _deck_settings(fst: str) -> dict[str, Any]:
    from harness.deck.reader import read_deck
    from harness.spec.cases import case_from_deck

    return case_from_deck(read_deck(fst).case).to_dict()


def _settings_of_deck(fst: str, name: str) -> dict[str, Any] | None:
    """The own case of a shared reference's deck, named ``name``; None when the deck is incomplete."""
    try:
        return dict(_deck_settings(fst), name=name)
    except MissingDeckFile:
        return None


def _settings_of_file(path: Path) -> dict[str, Any]:
    from harness.spec.cases import read_case

    return read_case(path).to_dict()


def _with_meta(result: Result, meta: dict[str, Any]) -> Result:
    result.metadata.update({k: v for k, v in meta.items() if k not in result.metadata or k == "backend"})
    result.metadata.setdefault("backend", "openfast")
    return result


def reference_entries(refs: RefsArg = None) -> list[ReferenceEntry]:
    """Every reference the library knows, in search order (user folders, package data, ``../shared``)."""
    entries: list[ReferenceEntry] = []
    for folder in user_reference_dirs(refs):
        if folder.is_dir():
            entries.extend(_user_entries(folder))
    entries.extend(_package_entries())
    entries.extend(_shared_entries())
    return entries


# ----------------------------------------------------------------------------------------------- lookup
def find_reference(case_name: str, spec: TurbineSpec | None = None, settings: dict[str, Any] | None = None,
                   refs: RefsArg = None) -> ReferenceEntry:
    """The first reference of ``case_name`` made for turbine ``spec`` (default: the embedded turbine) with case
    settings equal to ``settings`` (when given) except the record length and the output selection.

    Raises:
        CaseError: no reference of that name, or none that matches (the message says what differs and
            how to make one with ``kanewt reference make``).
    """
    from harness.spec import default_spec
    from harness.spec import spec_hash as hash_of

    spec = spec or default_spec()
    want_spec = hash_of(spec)

    same_name = [e for e in reference_entries(refs) if e.case == case_name]
    hint = (f"make one with `kanewt reference make --case {case_name} --refs DIR` (the case name or its file, with "
            f"the same --spec/--deck; needs an OpenFAST executable) and find it with --refs DIR or {REFS_ENV}=DIR")
    if not same_name:
        raise CaseError(f"no OpenFAST reference for case {case_name!r}; {hint}")
    reasons = []
    for entry in same_name:
        if entry.spec_hash() != want_spec:
            reasons.append(f"{entry.describe()} is for turbine {entry.spec_hash()}, not {want_spec}")
            continue
        have = entry.settings()
        diff = None if settings is None or have is None else physics_difference(have, settings, spec.hub_height)
        if diff is not None:
            reasons.append(f"{entry.describe()} was run with other case settings ({diff})")
            continue
        return entry
    raise CaseError(f"no matching OpenFAST reference for case {case_name!r}: " + "; ".join(reasons) + f"; {hint}")


def find_case(case_name: str, refs: str | os.PathLike[str] | None = None) -> Any:
    """The :class:`~harness.spec.cases.Case` named ``case_name``: a built-in case, else the ``case.json`` a user or
    shared reference of that name was run from (read with its folder as the base of relative paths, so its
    wind files, DLL input files and Cp tables are found beside it).

    Raises:
        CaseError: neither a built-in case nor a reference with a ``case.json`` has that name (e.g. a shared
            case when ``../shared`` is not beside the checkout).
    """
    from harness.spec.cases import builtin_case_names, get_case, read_case

    if case_name in builtin_case_names():
        return get_case(case_name)
    for entry in reference_entries(refs):
        path = Path(entry.location) / "case.json"
        if entry.case == case_name and entry.source in ("user", "shared") and path.is_file():
            return read_case(path)
    raise CaseError(f"unknown case {case_name!r}: not a built-in case ({', '.join(builtin_case_names())}) and no "
                    f"reference of that name with a case.json (user references, {SHARED_REFERENCE_DIR})")


def load_reference(case_name: str, spec: TurbineSpec | None = None, settings: dict[str, Any] | None = None,
                   refs: RefsArg = None) -> Result:
    """Load the matching reference (see :func:`find_reference`); its metadata names the source."""
    entry = find_reference(case_name, spec, settings, refs)
    result = entry.load()
    result.metadata["reference_source"] = entry.describe()
    return result


# ---------------------------------------------------------------------------------------------- storing
def store_reference(result: Result, case_settings: dict[str, Any], spec_name: str, spec_hash: str,
                    refs: str | os.PathLike[str], provenance: dict[str, Any] | None = None) -> Path:
    """Store an OpenFAST run as a user reference ``<refs>/<case>/<spec_hash>/`` and return that folder.

    The data file and ``case.json`` are written first and ``reference.json`` last, each atomically, so a
    folder without ``reference.json`` is an interrupted store and is never found by the library. A reference
    already in that folder is replaced: its ``reference.json`` is removed first, so that an interrupted
    replacement never pairs the old provenance with the new data.
    """
    case = str(case_settings["name"])
    folder = Path(refs) / case / spec_hash
    folder.mkdir(parents=True, exist_ok=True)
    (folder / _REFERENCE_JSON).unlink(missing_ok=True)
    write_out(result, folder / f"{case}.out.gz")
    with atomic_write(folder / "case.json") as fh:
        json.dump(case_settings, fh, indent=1, sort_keys=True)
        fh.write("\n")
    meta = {"format": _FORMAT, "case": case, "spec_name": spec_name, "spec_hash": spec_hash,
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"), **(provenance or {})}
    with atomic_write(folder / _REFERENCE_JSON) as fh:
        json.dump(meta, fh, indent=1, sort_keys=True, default=str)
        fh.write("\n")
    return folder
