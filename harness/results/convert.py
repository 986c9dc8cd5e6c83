"""Converting the shared OpenFAST reference runs into kanewt's compact package data (``reference/openfast/``).

For every ``<shared>/<case>/<case>.out`` (with its ``case.json``) :func:`convert_case` writes
``<out>/<case>.npz`` (format described in :mod:`harness.results.reference`; every channel kept as float64
exactly as parsed by :func:`harness.results.read_out`) and copies ``case.json`` to
``<out>/<case>.case.json``. Files are written atomically and each ``.npz`` is read back and compared bit
for bit. ``kanewt reference convert`` runs it.
"""

from __future__ import annotations

import hashlib
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import BinaryIO

import numpy as np

from harness.atomicio import atomic_write
from harness.errors import KanewtError
from harness.paths import REFERENCE_DIR, SHARED_DIR
from harness.results.out import read_out
from harness.results.reference import NPZ_FORMAT

DEFAULT_SHARED = SHARED_DIR / "reference" / "openfast"
DEFAULT_OUT = REFERENCE_DIR / "openfast"


def write_npz(fh: BinaryIO, arrays: dict[str, np.ndarray]) -> None:
    """Write ``arrays`` like ``numpy.savez_compressed``, but byte-reproducible.

    Each array is a deflated ``<key>.npy`` member with a fixed timestamp, so re-running the
    conversion on unchanged inputs gives identical files (no spurious binary diffs in git).
    """
    with zipfile.ZipFile(fh, "w") as zf:
        for key, value in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def convert_case(case_dir: Path, out_dir: Path) -> tuple[Path, Path]:
    """Convert one case folder; return the paths of the written ``.npz`` and ``.case.json``."""
    case = case_dir.name
    src = case_dir / f"{case}.out"
    case_json = case_dir / "case.json"
    if not case_json.is_file():
        raise KanewtError(f"{case_json}: no such file (every reference case needs its case.json)")
    result = read_out(src)
    raw = src.read_bytes()
    time = result.time
    data = np.asfortranarray(result.matrix())
    arrays = {
        "format": np.array(NPZ_FORMAT),
        "time": time,
        "data": data,
        "names": np.array(result.names, dtype=str),
        "units": np.array([result.units[n] for n in result.names], dtype=str),
        "description": np.array(str(result.metadata.get("description", ""))),
        "header": np.array(result.metadata["source"]["header"], dtype=str),
        "source_name": np.array(src.name),
        "source_sha256": np.array(hashlib.sha256(raw).hexdigest()),
    }
    npz_path = out_dir / f"{case}.npz"
    with atomic_write(npz_path, "wb") as fh:
        write_npz(fh, arrays)
    with np.load(npz_path, allow_pickle=False) as back:
        same = (np.array_equal(back["time"].view(np.uint64), time.view(np.uint64))
                and np.array_equal(back["data"].view(np.uint64), data.view(np.uint64)))
    if not same:
        raise KanewtError(f"{npz_path}: read-back differs from {src}")
    json_path = out_dir / f"{case}.case.json"
    with atomic_write(json_path, "wb") as fh:
        fh.write(case_json.read_bytes())
    return npz_path, json_path


def case_dirs(shared: Path, cases: Sequence[str] = ()) -> list[Path]:
    """The case folders to convert: ``cases`` under ``shared``, or every folder holding ``<case>/<case>.out``."""
    if not shared.is_dir():
        raise KanewtError(f"{shared}: no such folder (expected the shared OpenFAST reference runs)")
    dirs = [shared / c for c in cases] if cases else sorted(d for d in shared.iterdir()
                                                               if (d / f"{d.name}.out").is_file())
    if not dirs:
        raise KanewtError(f"{shared}: no <case>/<case>.out found")
    return dirs
