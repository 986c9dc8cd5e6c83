"""The OpenFAST references of a nightly run: where they are looked up and stored, and filling in missing ones.

The nightly's reference folder is ``--refs``, else the matrix's ``refs``, else the first folder of
``$KANEWT_REFS``, else ``<store>/references`` (so that a reference a nightly made is found by the next one
without any setting). A task's reference is the first one the library finds for its case name, turbine and
physics (:func:`harness.results.library.find_reference`), searching that folder first, then ``$KANEWT_REFS``,
the package data and ``../shared``.

:func:`fill_references` turns openfast runs of the results store into references: for every case without a
matching reference, the longest successful ``openfast`` run of that case is stored
(:func:`harness.results.library.store_reference`) with its provenance and its results-store key, by which the
gates recognise it and do not compare it with itself.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness.errors import CaseError
from harness.results.library import (
    OPENFAST_PROVENANCE,
    ReferenceEntry,
    find_reference,
    store_reference,
    user_reference_dirs,
)
from harness.run.store import ResultStore, Task

if TYPE_CHECKING:
    from harness.results import Result
    from harness.spec.model import TurbineSpec

__all__ = ["REFERENCE_BACKEND", "NightlyReferences", "fill_references", "nightly_reference_folder"]

#: The backend whose runs become references.
REFERENCE_BACKEND = "openfast"


def nightly_reference_folder(store: ResultStore, refs: str | os.PathLike[str] | None,
                             matrix_refs: str | None) -> Path:
    """``refs``, else ``matrix_refs``, else the first folder of ``$KANEWT_REFS``, else ``<store>/references``."""
    for choice in (refs, matrix_refs):
        if choice:
            return Path(choice)
    env = user_reference_dirs()
    return env[0] if env else store.root / "references"


@dataclass
class NightlyReferences:
    """Reference lookup for the tasks of one nightly run (results cached per reference folder). ``spec`` is
    the matrix's turbine; a task that names its own (``spec_path``/``deck``) is looked up for that one."""

    folder: Path
    spec: TurbineSpec
    _loaded: dict[str, Result] = field(default_factory=dict)
    _specs: dict[tuple[str | None, str | None], TurbineSpec] = field(default_factory=dict)

    def spec_of(self, task: Task) -> TurbineSpec:
        """The turbine of ``task``: its deck's or spec folder's when it names one, else the matrix's."""
        if task.deck is None and task.spec_path is None:
            return self.spec
        key = (task.spec_path, task.deck)
        if key not in self._specs:
            from harness.run.inputs import load_spec

            self._specs[key] = load_spec(task.spec_path, task.deck)
        return self._specs[key]

    def find(self, task: Task) -> ReferenceEntry | str:
        """The reference of ``task`` or, when there is none, the library's message saying why."""
        try:
            return find_reference(task.case_name, self.spec_of(task), task.case, [self.folder])
        except CaseError as exc:
            return str(exc)

    def load(self, entry: ReferenceEntry) -> Result:
        if entry.location not in self._loaded:
            result = entry.load()
            result.metadata["reference_source"] = entry.describe()
            self._loaded[entry.location] = result
        return self._loaded[entry.location]

    def reference_of(self, task: Task) -> tuple[Result | None, str]:
        """``(reference, "")``; ``(None, why)`` without one; ``(None, "")`` when ``task`` is the reference."""
        entry = self.find(task)
        if isinstance(entry, str):
            return None, entry
        if entry.provenance.get("store_key") == task.key:
            return None, ""
        return self.load(entry), ""


def fill_references(states: Sequence[Any], store: ResultStore, refs: NightlyReferences,
                    echo: Callable[[str], None]) -> list[str]:
    """Store the longest successful openfast run of each case that has no reference (see the module docstring);
    return the folders written. ``states`` are the nightly's task states (``.task``, ``.status``)."""
    from harness.spec import spec_hash

    written = []
    runs = [st for st in states if st.task.backend == REFERENCE_BACKEND and st.status == "ok"]
    for st in sorted(runs, key=lambda s: -s.task.tmax):
        if isinstance(refs.find(st.task), ReferenceEntry):
            continue
        result = store.load(st.task.key)
        provenance = {k: result.metadata[k] for k in OPENFAST_PROVENANCE if k in result.metadata}
        provenance.update(store_key=st.task.key, made_by="kanewt nightly", label=st.task.label)
        spec = refs.spec_of(st.task)
        folder = store_reference(result, st.task.case, spec.name, spec_hash(spec), refs.folder, provenance)
        written.append(str(folder))
        echo(f"nightly: stored the openfast run {st.task.label} as the reference of {st.task.case_name} in {folder}")
    return written
