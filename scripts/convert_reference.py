#!/usr/bin/env python3
"""Convert the shared OpenFAST reference runs into kanewt's compact package data.

For every ``<shared>/<case>/<case>.out`` (with its ``case.json``) this writes
``reference/openfast/<case>.npz`` (format described in :mod:`harness.results.reference`; every
channel kept as float64 exactly as parsed by :func:`harness.results.read_out`) and copies
``case.json`` to ``reference/openfast/<case>.case.json``. Files are written atomically and each
``.npz`` is read back and compared bit for bit before the script reports success.

Usage::

    python scripts/convert_reference.py [--shared DIR] [--out DIR] [CASE ...]

Defaults: ``--shared ../shared/reference/openfast`` (relative to the repository root),
``--out reference/openfast``. Exit code 2 with a one-line message on a user error.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import zipfile
from pathlib import Path
from typing import BinaryIO

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from harness.atomicio import atomic_write  # noqa: E402
from harness.errors import KanewtError  # noqa: E402
from harness.results import read_out  # noqa: E402
from harness.results.reference import NPZ_FORMAT  # noqa: E402

DEFAULT_SHARED = REPO.parent / "shared" / "reference" / "openfast"
DEFAULT_OUT = REPO / "reference" / "openfast"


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


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the process exit code."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shared", type=Path, default=DEFAULT_SHARED, help="folder holding <case>/<case>.out")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (reference/openfast)")
    ap.add_argument("cases", nargs="*", help="cases to convert (default: every folder with <case>.out)")
    args = ap.parse_args(argv)
    try:
        if not args.shared.is_dir():
            raise KanewtError(f"{args.shared}: no such folder (expected the shared OpenFAST reference runs)")
        dirs = ([args.shared / c for c in args.cases] if args.cases else
                sorted(d for d in args.shared.iterdir() if (d / f"{d.name}.out").is_file()))
        if not dirs:
            raise KanewtError(f"{args.shared}: no <case>/<case>.out found")
        args.out.mkdir(parents=True, exist_ok=True)
        total = 0
        for d in dirs:
            npz_path, json_path = convert_case(d, args.out)
            size = npz_path.stat().st_size + json_path.stat().st_size
            total += size
            src_size = (d / f"{d.name}.out").stat().st_size
            npz_mb = npz_path.stat().st_size / 1e6
            print(f"{d.name:24s} {src_size / 1e6:7.2f} MB .out -> {npz_mb:6.2f} MB .npz")
        print(f"{'total':24s} {total / 1e6:22.2f} MB in {args.out}")
    except KanewtError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
