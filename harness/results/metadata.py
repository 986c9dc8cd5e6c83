"""Result metadata in files: kanewt's JSON header line and OpenFAST's provenance and description lines.

Shared by the text (:mod:`harness.results.out`) and binary (:mod:`harness.results.outb`) writers.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from harness.errors import OutFileError
from harness.results.result import Result, kanewt_version

#: Prefix of the header line that carries kanewt's JSON metadata in a ``.out`` file.
METADATA_PREFIX = "kanewt-metadata:"

#: Metadata key filled by the readers with file provenance; never written back into a file.
SOURCE_KEY = "source"


def _json_default(obj: Any) -> Any:
    """JSON fallback for numpy scalars/arrays, paths and datetimes in metadata."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, _dt.datetime | _dt.date):
        return obj.isoformat()
    raise TypeError(f"metadata value of type {type(obj).__name__} is not JSON-serialisable")


def metadata_json(metadata: Mapping[str, Any]) -> str:
    """Serialise metadata (minus the reader-filled ``source`` key) as one line of JSON."""
    meta = {k: v for k, v in metadata.items() if k != SOURCE_KEY}
    try:
        return json.dumps(meta, default=_json_default, ensure_ascii=True)
    except (TypeError, ValueError) as exc:
        raise OutFileError(f"cannot store metadata: {exc}") from exc


def predictions_line(metadata: Mapping[str, Any], when: _dt.datetime | None = None) -> str:
    """OpenFAST-style provenance line.

    ``Predictions were generated on DD-Mon-YYYY at HH:MM:SS using kanewt V (backend B)``.
    """
    when = when or _dt.datetime.now()
    version = metadata.get("kanewt_version") or kanewt_version()
    backend = metadata.get("backend")
    line = (f"Predictions were generated on {when.strftime('%d-%b-%Y')} at {when.strftime('%H:%M:%S')} "
            f"using kanewt {version}")
    if backend:
        line += f" (backend {backend})"
    return line


def result_description(result: Result, description: str | None = None) -> str:
    """One-line description: ``description``, else ``metadata["description"]``, else case/backend."""
    desc = description if description is not None else result.metadata.get("description")
    if not desc:
        bits = [f"{k} {result.metadata[k]}" for k in ("case", "backend") if result.metadata.get(k)]
        desc = "kanewt result" + (f": {', '.join(bits)}" if bits else "")
    return " ".join(str(desc).split())  # one line, no tabs

