"""Results: the :class:`Result` time series, its files (``.out``, ``.outb``) and the stored references.

``load_result(path)`` reads any result file by its suffix.
"""

from __future__ import annotations

import os
from pathlib import Path

from harness.errors import OutFileError
from harness.results.out import read_out, write_out
from harness.results.outb import read_outb, write_outb
from harness.results.result import Result, kanewt_version

__all__ = ["Result", "kanewt_version", "load_result", "read_out", "read_outb", "write_out", "write_outb"]


def load_result(path: str | os.PathLike[str]) -> Result:
    """Load a result file, dispatching on its suffix: ``.out``, ``.out.gz`` or ``.outb``."""
    p = Path(path)
    name = p.name.lower()
    if name.endswith(".outb"):
        return read_outb(p)
    if name.endswith(".out") or name.endswith(".out.gz"):
        return read_out(p)
    raise OutFileError("unknown result file type, expected a name ending in .out, .out.gz or .outb",
                       file=str(p))
