"""What an OpenFAST run's result is a function of, for the key of the results store (``Backend.fingerprint``).

OpenFAST's output is determined by the program (its version is the backend's ``version``, part of the store key
already; its floating-point precision is added here) and by its input files. The fingerprint is therefore the
SHA-256 of

* the deck kanewt writes for the spec and the case (:func:`harness.deck.writer.write_deck` into a temporary
  folder, hashed by :func:`harness.deck.writer.deck_hash`: every input file, names and contents), the same call
  :func:`backends.openfast.run.simulate` makes;
* the contents of the files the deck names outside its folder (absolute paths in the ``fst_vt`` dictionary of
  :func:`harness.deck.writer.build_fst_vt`: a controller library and its input file, a wind file), so that a
  rebuilt controller is a new run. Files those name in turn (e.g. the Cp surface a ROSCO ``DISCON.IN`` reads)
  are not followed;
* the executable's precision (single or double, from ``openfast -v``);
* the sources that turn OpenFAST's output into a result: :mod:`backends.openfast.run` and the ``.out`` reader
  :mod:`harness.results.out`.

kanewt's physics (``harness/physics``) is not among them: editing kane_native never recomputes an OpenFAST run,
while any change of the deck writer that changes a written file does. A case the writer cannot express gets a
fingerprint naming the error, so that the task is planned and then fails with the writer's own message.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from harness.errors import KanewtError
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

__all__ = ["fingerprint", "external_files"]


def external_files(value: Any) -> Iterator[Path]:
    """The existing files named by absolute paths anywhere in ``value`` (nested dicts, lists and strings)."""
    if isinstance(value, dict):
        for v in value.values():
            yield from external_files(v)
    elif isinstance(value, list | tuple):
        for v in value:
            yield from external_files(v)
    elif isinstance(value, str) and os.path.isabs(value) and os.path.isfile(value):
        yield Path(value)


def _result_sources() -> list[Path]:
    import backends.openfast.run as run_module
    import harness.results.out as out_module

    return [Path(run_module.__file__), Path(out_module.__file__)]


def _precision() -> str:
    from backends.openfast.executable import find_executable, identify

    try:
        return identify(find_executable()).precision
    except KanewtError:
        return "no executable"


def fingerprint(spec: TurbineSpec, case: Case) -> str:
    """SHA-256 (16 hex digits) of the deck of ``spec`` and ``case``, the files it names, the executable's
    precision and the result-reading sources (see the module docstring)."""
    from backends.openfast.run import ROOT
    from harness.deck.writer import build_fst_vt, deck_hash, write_deck

    h = hashlib.sha256()
    try:
        with tempfile.TemporaryDirectory(prefix="kanewt-openfast-key-") as folder:
            h.update(deck_hash(write_deck(spec, case, folder, root=ROOT)).encode())
        for path in sorted(set(external_files(build_fst_vt(spec, case)))):
            h.update(str(path).encode() + b"\0" + hashlib.sha256(path.read_bytes()).digest())
    except KanewtError as exc:
        h.update(f"deck not writable: {exc}".encode())
    h.update(_precision().encode())
    for path in _result_sources():
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]
