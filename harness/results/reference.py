"""Compact OpenFAST reference data shipped with kanewt (``reference/openfast/``).

Each reference case ``<case>`` (``rated_steady``, ``free_decay_parked``, ``free_decay_spinning``,
``rigid_rated_aero``) is stored as two package-data files made by ``kanewt reference convert``
(:mod:`harness.results.convert`) from the OpenFAST v5 runs in ``../shared/reference/openfast/<case>/``:

* ``<case>.npz`` (``numpy.savez_compressed``, no pickles) with keys

  - ``format``: ``"kanewt-reference-npz-1"``
  - ``time``: float64 ``(NT,)`` output times (s)
  - ``data``: float64 ``(NT, NC)`` every channel exactly as parsed from the ``.out`` text
    (:func:`harness.results.read_out`), stored column-major for better compression
  - ``names``, ``units``: ``(NC,)`` strings (units with parentheses, as OpenFAST writes them)
  - ``description``: the ``Description from the FAST input file`` text
  - ``header``: the ``.out`` header lines
  - ``source_name``, ``source_sha256``: file name and SHA-256 of the source ``.out``
* ``<case>.case.json``: the kanewt-neutral case description copied from ``case.json``.

Everything here works without ``../shared``.
"""

from __future__ import annotations

import json
from importlib import resources
from importlib.resources.abc import Traversable
from typing import Any

import numpy as np

from harness.errors import CaseError, OutFileError
from harness.results import Result

__all__ = ["NPZ_FORMAT", "reference_dir", "reference_cases", "load_reference", "reference_case_config"]

#: Value of the ``format`` key of the reference ``.npz`` files.
NPZ_FORMAT = "kanewt-reference-npz-1"
_KEYS = ("format", "time", "data", "names", "units", "description", "header", "source_name",
         "source_sha256")


def reference_dir() -> Traversable:
    """The ``reference/openfast`` package-data folder (located via :mod:`importlib.resources`)."""
    return resources.files("reference").joinpath("openfast")


def reference_cases() -> list[str]:
    """Sorted names of the reference cases that have a compact ``<case>.npz`` file."""
    folder = reference_dir()
    if not folder.is_dir():
        return []
    return sorted(p.name[: -len(".npz")] for p in folder.iterdir() if p.name.endswith(".npz"))


def _case_file(case: str, suffix: str) -> Traversable:
    cases = reference_cases()
    if case not in cases:
        raise CaseError(f"no OpenFAST reference for case {case!r}; available: {', '.join(cases) or 'none'}")
    return reference_dir().joinpath(case + suffix)


def reference_case_config(case: str) -> dict[str, Any]:
    """The case description (``<case>.case.json``) the reference run was made from."""
    f = _case_file(case, ".case.json")
    try:
        doc = json.loads(f.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise CaseError(f"reference case {case!r} has no {case}.case.json") from exc
    except json.JSONDecodeError as exc:
        raise OutFileError(f"invalid JSON: {exc.msg}", file=str(f), line=exc.lineno) from exc
    return doc


def load_reference(case: str) -> Result:
    """Load the OpenFAST reference run of ``case`` as a :class:`Result`.

    ``metadata``: ``backend="openfast"``, ``case``, ``description``, ``case_config`` (the parsed
    ``case.json``), ``source_sha256`` of the original ``.out`` and ``source`` (file provenance).

    Raises:
        CaseError: unknown case.
        OutFileError: a damaged or incomplete ``.npz`` file.
    """
    f = _case_file(case, ".npz")
    with resources.as_file(f) as path:
        try:
            with np.load(path, allow_pickle=False) as npz:
                missing = [k for k in _KEYS if k not in npz.files]
                if missing:
                    raise OutFileError(f"missing keys {', '.join(missing)}", file=str(path))
                if str(npz["format"]) != NPZ_FORMAT:
                    raise OutFileError(f"expected format {NPZ_FORMAT!r}, found {str(npz['format'])!r}",
                                       file=str(path))
                arrays = {k: npz[k] for k in _KEYS}
        except (OSError, ValueError) as exc:
            raise OutFileError(f"cannot read reference data: {exc}", file=str(path)) from exc
        meta: dict[str, Any] = {
            "backend": "openfast",
            "case": case,
            "description": str(arrays["description"]),
            "case_config": reference_case_config(case),
            "source_sha256": str(arrays["source_sha256"]),
            "source": {"path": str(path), "format": "npz", "original": str(arrays["source_name"]),
                       "header": [str(h) for h in arrays["header"]]},
        }
    names = [str(n) for n in arrays["names"]]
    units = [str(u) for u in arrays["units"]]
    return Result.from_matrix(arrays["time"], arrays["data"], names, units, meta)
