"""OpenFAST text output files (``.out``, optionally gzipped): reading and writing :class:`Result`.

The text format follows OpenFAST's ``WrOutputLine``/``WrFileHeader`` layout (NWTC Library,
``NWTC_IO.f90``; OpenFAST docs, "Output Files"): six header lines, the tab-separated channel
names starting with ``Time``, the tab-separated units starting with ``(s)``, then one tab-separated
row per output step. kanewt writes every value as Fortran ``ES15.7E2`` (``"  1.2345670E+00"``) and
stores its metadata as JSON on header line 3 (``kanewt-metadata: {...}``), where OpenFAST writes
its "linked with" line, so tools that expect the names row on line 7 still work.
"""

from __future__ import annotations

import gzip
import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from harness.atomicio import atomic_write
from harness.errors import OutFileError
from harness.results.metadata import (
    METADATA_PREFIX,
    SOURCE_KEY,
    metadata_json,
    predictions_line,
    result_description,
)
from harness.results.result import Result

__all__ = ["read_out", "write_out"]

#: Fortran ES15.7E2 equivalent: width 15, 7 digits after the point, at least 2 exponent digits.
_VALUE_FMT = "%15.7E"


def _check_token(kind: str, token: str, path: Path) -> None:
    if not token or any(ch.isspace() for ch in token):
        raise OutFileError(f"{kind} {token!r} is empty or contains whitespace; it cannot be stored in a "
                           "tab/whitespace-separated .out file", file=str(path))


def _check_finite(result: Result, path: Path) -> None:
    for name, values in result.channels.items():
        bad = ~np.isfinite(values)
        if bad.any():
            k = int(np.argmax(bad))
            raise OutFileError(
                f"channel {name!r} is {values[k]} at t = {result.time[k]} s; refusing to write "
                "non-finite values (pass allow_nonfinite=True to write them)", file=str(path))


def write_out(
    result: Result,
    path: str | os.PathLike[str],
    *,
    description: str | None = None,
    allow_nonfinite: bool = False,
) -> Path:
    """Write ``result`` as an OpenFAST text ``.out`` file, atomically; return the path.

    Layout (line numbers 1-based)::

        1  (blank)
        2  Predictions were generated on DD-Mon-YYYY at HH:MM:SS using kanewt V (backend B)
        3  kanewt-metadata: {json}
        4  (blank)
        5  Description: <description>
        6  (blank)
        7  Time<TAB>name1<TAB>...
        8  (s)<TAB>(unit1)<TAB>...
        9+ one row per output step, every value as ES15.7E2, tab separated

    ``description`` defaults to ``metadata["description"]`` or a summary of case/backend.
    A path ending in ``.gz`` is gzip-compressed. Non-finite values raise :class:`OutFileError`
    unless ``allow_nonfinite`` (they are then written as ``NAN``/``INF``, which :func:`read_out`
    and ``numpy.loadtxt`` accept).
    """
    path = Path(path)
    for name in result.names:
        _check_token("channel name", name, path)
        _check_token("unit", result.units[name], path)
    if not allow_nonfinite:
        _check_finite(result, path)
    header = [
        "",
        predictions_line(result.metadata),
        f"{METADATA_PREFIX} {metadata_json(result.metadata)}",
        "",
        f"Description: {result_description(result, description)}",
        "",
        "\t".join(["Time", *result.names]),
        "\t".join(["(s)", *(result.units[n] for n in result.names)]),
    ]
    ncol = 1 + len(result.names)
    row_fmt = "\t".join([_VALUE_FMT] * ncol) + "\n"
    table = np.column_stack([result.time, result.matrix()]) if result.names else result.time[:, None]
    body = "".join(row_fmt % tuple(row) for row in table.tolist())
    text = "\n".join(header) + "\n" + body
    try:
        if path.suffix == ".gz":
            with atomic_write(path, "wb") as fh:
                fh.write(gzip.compress(text.encode("ascii"), compresslevel=6, mtime=0))
        else:
            with atomic_write(path, "w", encoding="ascii") as fh:
                fh.write(text)
    except OSError as exc:
        raise OutFileError(f"cannot write: {exc.strerror or exc}", file=str(path)) from exc
    except UnicodeEncodeError as exc:
        raise OutFileError(f"non-ASCII text in header ({exc.reason})", file=str(path)) from exc
    return path


# ====================================================================== reading .out
def _split_fields(line: str) -> list[str]:
    """Split a names/units row: on tabs when present (OpenFAST), otherwise on whitespace."""
    s = line.strip()
    if "\t" in s:
        return [tok.strip() for tok in s.split("\t")]
    return s.split()


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _read_text(path: Path) -> str:
    if not path.exists():
        raise OutFileError("no such file", file=str(path))
    if path.is_dir():
        raise OutFileError("is a directory, expected an OpenFAST .out file", file=str(path))
    try:
        raw = path.read_bytes()
        if path.suffix == ".gz" or raw[:2] == b"\x1f\x8b":
            raw = gzip.decompress(raw)
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise OutFileError(f"cannot read: {exc}", file=str(path)) from exc
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return raw.decode("utf-16")
    return raw.decode("latin-1")


def _next_line(text: str, pos: int) -> tuple[str, int]:
    """Return the line starting at ``pos`` (without its newline) and the start of the next line."""
    end = text.find("\n", pos)
    end = len(text) if end < 0 else end
    return text[pos:end].rstrip("\r"), end + 1


def _find_names_row(text: str, path: Path) -> tuple[int, int, list[str]]:
    """Locate the first line whose first field is ``Time`` (case-insensitive).

    Returns (0-based line index, offset of that line, header lines before it).
    """
    header: list[str] = []
    pos = 0
    while pos < len(text):
        line, nxt = _next_line(text, pos)
        first = line.split(None, 1)[0] if line.strip() else ""
        if first.lower() == "time":
            return len(header), pos, header
        header.append(line)
        pos = nxt
    raise OutFileError("no header row starting with 'Time' (expected the OpenFAST channel-names row)",
                       file=str(path))


def _diagnose_rows(data_lines: list[str], first_lineno: int, names: list[str], path: Path) -> None:
    """Locate the first malformed data row and raise OutFileError naming its line."""
    ncol = len(names)
    for k, line in enumerate(data_lines):
        toks = line.split()
        if not toks:
            continue
        lineno = first_lineno + k
        if len(toks) != ncol:
            raise OutFileError(f"expected {ncol} values (one per channel), found {len(toks)}",
                               file=str(path), line=lineno)
        for j, tok in enumerate(toks):
            if not _is_number(tok):
                raise OutFileError(f"expected a number for channel {names[j]!r}, found {tok!r}",
                                   file=str(path), line=lineno)


def _header_metadata(header: list[str], path: Path) -> tuple[dict[str, Any], str | None]:
    """Parse kanewt JSON metadata (``kanewt-metadata:`` line) and the description from the header.

    Returns ``(metadata, description)``; metadata is empty when the file has no kanewt line.
    """
    meta: dict[str, Any] = {}
    description = None
    for k, line in enumerate(header):
        s = line.strip()
        if s.startswith(METADATA_PREFIX):
            try:
                parsed = json.loads(s[len(METADATA_PREFIX):])
            except json.JSONDecodeError as exc:
                raise OutFileError(f"invalid JSON after '{METADATA_PREFIX}': {exc.msg}",
                                   file=str(path), line=k + 1) from exc
            if not isinstance(parsed, dict):
                raise OutFileError(f"expected a JSON object after '{METADATA_PREFIX}'", file=str(path),
                                   line=k + 1)
            meta.update(parsed)
        elif description is None and s.lower().startswith("description"):
            description = s.split(":", 1)[1].strip() if ":" in s else s
    return meta, description


def read_out(path: str | os.PathLike[str]) -> Result:
    """Read an OpenFAST text output file (``.out``, optionally ``.gz``) into a :class:`Result`.

    The header may have any number of lines; the names row is the first line whose first field
    is ``Time`` (case-insensitive), and the units row must follow it with one entry per name.
    Data rows are whitespace/tab separated numbers (Fortran ``ES``/``F`` formats, ``NaN``/``Inf``).
    Blank lines are ignored. ``metadata`` receives the JSON of a ``kanewt-metadata:`` header line
    (if any; it is then taken as the complete metadata, so kanewt files round-trip exactly), else
    ``description`` from the header, and always ``source = {"path", "format": "out",
    "description", "header"}``.

    Raises:
        OutFileError: naming file and line for a missing file, no ``Time`` row, a missing or
            wrong-length units row, a row with the wrong number of values, a non-numeric value,
            or non-increasing time.
    """
    path = Path(path)
    text = _read_text(path)

    name_idx, names_pos, header = _find_names_row(text, path)
    names_line, units_pos = _next_line(text, names_pos)
    units_line, body_pos = _next_line(text, units_pos)
    names = _split_fields(names_line)
    names_lineno, units_lineno = name_idx + 1, name_idx + 2
    if any(not n for n in names):
        raise OutFileError("empty channel name in the names row", file=str(path), line=names_lineno)
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise OutFileError(f"duplicate channel name(s) {', '.join(dup)}", file=str(path), line=names_lineno)
    units = _split_fields(units_line)
    if not units or not units_line.strip() or _is_number(units[0]):
        found = repr(units_line.strip()[:40]) if units_line.strip() else "end of file or a blank line"
        raise OutFileError(f"expected the units row (e.g. '(s) (m) ...') under the names row, found {found}",
                           file=str(path), line=units_lineno)
    if len(units) != len(names):
        raise OutFileError(f"expected {len(names)} units (one per channel name), found {len(units)}",
                           file=str(path), line=units_lineno)

    body = text[body_pos:]
    first_data_lineno = name_idx + 3
    if not body.strip():
        raise OutFileError("no data rows after the units row", file=str(path), line=first_data_lineno)
    try:
        table = np.loadtxt(io.StringIO(body), dtype=np.float64, comments=None, ndmin=2)
    except ValueError as exc:
        _diagnose_rows(body.splitlines(), first_data_lineno, names, path)
        raise OutFileError(f"unreadable data rows ({exc})", file=str(path)) from exc
    if table.shape[1] != len(names):
        _diagnose_rows(body.splitlines(), first_data_lineno, names, path)
        raise OutFileError(f"expected {len(names)} values per row, found {table.shape[1]}", file=str(path))

    time = table[:, 0]
    ok = np.isfinite(time)
    ok[1:] &= np.diff(time) > 0
    if not ok.all():
        bad = int(np.argmin(ok))
        data_linenos = [first_data_lineno + k for k, ln in enumerate(body.splitlines()) if ln.strip()]
        found = f"{time[bad]!r}" + (f" after {time[bad - 1]!r}" if bad else "")
        raise OutFileError(f"expected strictly increasing, finite time, found {found}",
                           file=str(path), line=data_linenos[bad])

    meta, description = _header_metadata(header, path)
    if not meta and description is not None:  # a plain OpenFAST file
        meta["description"] = description
    meta[SOURCE_KEY] = {"path": str(path), "format": "out", "description": description, "header": header}
    chan_names = names[1:]
    return Result.from_matrix(time, table[:, 1:], chan_names, units[1:], meta)

