"""OpenFAST binary output files (``.outb``): reader and writer.

Layout (Fortran stream access, little-endian; OpenFAST ``NWTC_IO.f90``, ``WrBinFAST``)::

    int16    FileID                      1 WithTime, 2 WithoutTime, 3 NoCompressWithoutTime, 4 ChanLen_In
    int16    LenName                     only when FileID == 4 (otherwise names are 10 characters)
    int32    NumOutChans                 channels, excluding Time
    int32    NT                          output steps
    float64  TimeScl, TimeOff            FileID == 1: packed time  t_int = TimeScl * t + TimeOff
    float64  TimeOut1, TimeIncr          otherwise: t_k = TimeOut1 + k * TimeIncr
    float32  ColScl[NumOutChans]         not for FileID == 3: packed x_int = ColScl * x + ColOff
    float32  ColOff[NumOutChans]
    int32    LenDesc; uint8 DescStr[LenDesc]
    char     ChanName[NumOutChans + 1][LenName]   (Time first, blank padded)
    char     ChanUnit[NumOutChans + 1][LenName]   ("(s)", "(m)", ...)
    int32    PackedTime[NT]              FileID == 1 only
    int16    Data[NT][NumOutChans]       (float64 for FileID == 3), row-major: time step outer

Decoding: ``x = (x_int - ColOff) / ColScl`` and ``t = (t_int - TimeOff) / TimeScl``.
OpenFAST's scaling maps each channel's [min, max] onto the int16 range [-32768, 32767]
(``ColScl = 65535 / (max - min)``, ``ColOff = -32768 - ColScl * min``, both float32; a constant
channel uses ``ColScl = 65535 / sqrt(eps_float32)``) and time onto [-65536, 65535]
(``TimeScl = 131071 / (tmax - tmin)``). The writer here uses the same formulas but rounds in
double precision, so a compressed channel round-trips within half an int16 step,
``(max - min) / 131070``, except where the float32 rounding of ``ColScl``/``ColOff`` pushes a
channel extreme outside the int16 range (channels with ``|x| >> max - min``); the exact bound is
:func:`quantisation_bound`. Packed time (FileID 1) round-trips within ``(tmax - tmin) / 262142``.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import struct
from pathlib import Path
from typing import Any

import numpy as np

from harness.atomicio import atomic_write
from harness.errors import KanewtError, OutFileError
from harness.results.metadata import METADATA_PREFIX, metadata_json, predictions_line, result_description
from harness.results.result import Result

__all__ = [
    "FMT_WITH_TIME",
    "FMT_WITHOUT_TIME",
    "FMT_NO_COMPRESS_WITHOUT_TIME",
    "FMT_CHANLEN_IN",
    "read_outb",
    "write_outb",
    "quantisation_bound",
    "channel_scaling",
]

FMT_WITH_TIME = 1
FMT_WITHOUT_TIME = 2
FMT_NO_COMPRESS_WITHOUT_TIME = 3
FMT_CHANLEN_IN = 4
_FORMATS = (FMT_WITH_TIME, FMT_WITHOUT_TIME, FMT_NO_COMPRESS_WITHOUT_TIME, FMT_CHANLEN_IN)

_DEFAULT_LEN_NAME = 10
_INT_MIN, _INT_MAX = -32768.0, 32767.0
_INT_RNG = np.float32(_INT_MAX - _INT_MIN)
_INT32_MIN, _INT32_MAX = -65536.0, 65535.0  # OpenFAST's (deliberately small) time range
_INT32_RNG = _INT32_MAX - _INT32_MIN


class _Reader:
    """Sequential little-endian reader over the file bytes with bounds checks."""

    def __init__(self, raw: bytes, path: Path) -> None:
        self.raw, self.pos, self.path = raw, 0, path

    def take(self, dtype: str, count: int, what: str) -> np.ndarray:
        nbytes = np.dtype(dtype).itemsize * count
        if count < 0 or self.pos + nbytes > len(self.raw):
            raise OutFileError(
                f"truncated at byte {self.pos}: expected {nbytes} bytes of {what}, "
                f"found {max(0, len(self.raw) - self.pos)}", file=str(self.path))
        out = np.frombuffer(self.raw, dtype=dtype, count=count, offset=self.pos)
        self.pos += nbytes
        return out

    def scalar(self, dtype: str, what: str) -> Any:
        return self.take(dtype, 1, what)[0].item()

    def strings(self, count: int, length: int, what: str) -> list[str]:
        block = self.take("u1", count * length, what).tobytes()
        return [block[i * length:(i + 1) * length].decode("latin-1").strip() for i in range(count)]


def _split_description(desc: str) -> dict[str, Any]:
    """kanewt JSON metadata (after ``kanewt-metadata:``) if present, else ``{"description": desc}``."""
    k = desc.find(METADATA_PREFIX)
    if k >= 0:
        try:
            parsed = json.loads(desc[k + len(METADATA_PREFIX):])
        except json.JSONDecodeError:
            parsed = None
        if isinstance(parsed, dict):
            return parsed
    return {"description": desc}


def read_outb(path: str | os.PathLike[str]) -> Result:
    """Read an OpenFAST binary output file (FileFmtID 1-4) into a :class:`Result`.

    ``metadata`` is kanewt's JSON when the description string carries one (so kanewt files
    round-trip exactly), else ``{"description": DescStr}``; ``source = {"path", "format": "outb",
    "file_fmt_id", "description"}`` is always added.

    Raises:
        OutFileError: missing file, unknown FileFmtID, truncated or over-long file, bad counts.
    """
    path = Path(path)
    if not path.is_file():
        raise OutFileError("no such file" if not path.exists() else "not a regular file", file=str(path))
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise OutFileError(f"cannot read: {exc.strerror or exc}", file=str(path)) from exc
    rd = _Reader(raw, path)
    fmt = rd.scalar("<i2", "FileFmtID")
    if fmt not in _FORMATS:
        raise OutFileError(f"expected FileFmtID 1, 2, 3 or 4 in the first two bytes, found {fmt} "
                           "(not an OpenFAST .outb file?)", file=str(path))
    len_name = rd.scalar("<i2", "LenName") if fmt == FMT_CHANLEN_IN else _DEFAULT_LEN_NAME
    nchan = rd.scalar("<i4", "NumOutChans")
    nt = rd.scalar("<i4", "NT")
    if len_name <= 0 or nchan < 0 or nt <= 0:
        raise OutFileError(f"bad header counts: LenName={len_name}, NumOutChans={nchan}, NT={nt}",
                           file=str(path))
    t_a = rd.scalar("<f8", "time scaling")
    t_b = rd.scalar("<f8", "time scaling")
    if fmt != FMT_NO_COMPRESS_WITHOUT_TIME:
        col_scl = rd.take("<f4", nchan, "ColScl").astype(np.float64)
        col_off = rd.take("<f4", nchan, "ColOff").astype(np.float64)
    len_desc = rd.scalar("<i4", "LenDesc")
    desc = rd.take("u1", len_desc, "description").tobytes().decode("latin-1").strip()
    names = rd.strings(nchan + 1, len_name, "channel names")
    units = rd.strings(nchan + 1, len_name, "channel units")
    if fmt == FMT_WITH_TIME:
        packed_t = rd.take("<i4", nt, "packed time").astype(np.float64)
        time = (packed_t - t_b) / t_a
    else:
        time = t_a + t_b * np.arange(nt, dtype=np.float64)
    if fmt == FMT_NO_COMPRESS_WITHOUT_TIME:
        data = rd.take("<f8", nt * nchan, "channel data").reshape(nt, nchan).astype(np.float64)
    else:
        packed = rd.take("<i2", nt * nchan, "channel data").reshape(nt, nchan).astype(np.float64)
        data = (packed - col_off) / col_scl
    if rd.pos != len(raw):
        raise OutFileError(f"{len(raw) - rd.pos} unexpected bytes after the data (expected {rd.pos} bytes "
                           f"for FileFmtID {fmt}, {nchan} channels, {nt} steps)", file=str(path))
    meta = _split_description(desc)
    meta["source"] = {"path": str(path), "format": "outb", "file_fmt_id": fmt, "description": desc}
    try:
        return Result.from_matrix(time, data, names[1:], units[1:], meta)
    except KanewtError as exc:  # Result validation (e.g. non-increasing packed time) -> file error
        raise OutFileError(str(exc), file=str(path)) from exc


def channel_scaling(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """OpenFAST's per-channel int16 scaling (float32 ``ColScl``, ``ColOff``) of a ``(NT, NC)`` array."""
    cmin = values.min(axis=0).astype(np.float32)
    cmax = values.max(axis=0).astype(np.float32)
    span = (cmax - cmin).astype(np.float32)
    const_scl = np.float32(_INT_RNG / np.sqrt(np.finfo(np.float32).eps))
    scl = np.where(span > 0, _INT_RNG / np.where(span > 0, span, 1), const_scl).astype(np.float32)
    off = (np.float32(_INT_MIN) - scl * cmin).astype(np.float32)
    return scl, off


def quantisation_bound(values: np.ndarray) -> np.ndarray:
    """Per-channel bound on ``|x - decode(encode(x))|`` for the compressed formats (units of x).

    With ``y = ColScl*x + ColOff`` (float64) the writer stores ``q = rint(clip(y, -32768, 32767))``,
    so the error is at most ``max(0.5, e_lo, e_hi) / ColScl`` where
    ``e_lo = max(0, -32768 - y(min))`` and ``e_hi = max(0, y(max) - 32767)`` are how far the
    float32-rounded scaling pushes the channel extremes outside the int16 range (a few counts at
    most when ``|x| >> max - min``; zero for a well-conditioned channel, leaving half a step,
    ``(max - min) / 131070``). A float64 decode-rounding allowance is added.
    """
    values = np.asarray(values, dtype=np.float64)
    scl, off = channel_scaling(values)
    s64, o64 = scl.astype(np.float64), off.astype(np.float64)
    e_lo = np.maximum(0.0, _INT_MIN - (s64 * values.min(axis=0) + o64))
    e_hi = np.maximum(0.0, (s64 * values.max(axis=0) + o64) - _INT_MAX)
    rounding = 8 * np.finfo(np.float64).eps * (np.abs(o64) + 32768.0) / s64
    return np.maximum(0.5, np.maximum(e_lo, e_hi)) / s64 + rounding


def _pad(strings: list[str], length: int, what: str, path: Path) -> bytes:
    out = bytearray()
    for s in strings:
        try:
            b = s.encode("ascii")
        except UnicodeEncodeError as exc:
            raise OutFileError(f"{what} {s!r} is not ASCII", file=str(path)) from exc
        if len(b) > length:
            raise OutFileError(f"{what} {s!r} is longer than {length} characters; use fmt=4 "
                               "(ChanLen_In), which stores the name length", file=str(path))
        out += b.ljust(length, b" ")
    return bytes(out)


def write_outb(
    result: Result,
    path: str | os.PathLike[str],
    fmt: int = FMT_NO_COMPRESS_WITHOUT_TIME,
    *,
    description: str | None = None,
    allow_nonfinite: bool = False,
) -> Path:
    """Write ``result`` as an OpenFAST binary ``.outb`` with FileFmtID ``fmt``, atomically.

    ``fmt``: 1 WithTime (int16 channels, int32 packed time), 2 WithoutTime (int16 channels,
    start + increment), 3 NoCompressWithoutTime (float64, lossless; default), 4 ChanLen_In (as 2
    with the name length stored, so names longer than 10 characters fit). Formats 2-4 need a
    uniform time step (relative deviation <= 1e-6). The description string carries the provenance
    line, the description and ``kanewt-metadata: {json}``.

    Raises:
        OutFileError: unknown fmt, non-uniform time for fmt 2-4, names too long or not ASCII,
            non-finite values (always for compressed formats; for fmt 3 unless ``allow_nonfinite``).
    """
    path = Path(path)
    if fmt not in _FORMATS:
        raise OutFileError(f"expected fmt 1, 2, 3 or 4, found {fmt!r}", file=str(path))
    data = result.matrix()
    nt, nchan = data.shape
    finite = np.isfinite(data)
    if not finite.all() and (fmt != FMT_NO_COMPRESS_WITHOUT_TIME or not allow_nonfinite):
        i, j = np.argwhere(~finite)[0]
        extra = "" if fmt != FMT_NO_COMPRESS_WITHOUT_TIME else " (pass allow_nonfinite=True to write them)"
        raise OutFileError(f"channel {result.names[j]!r} is {data[i, j]} at t = {result.time[i]} s; "
                           f"FileFmtID {fmt} cannot store non-finite values{extra}", file=str(path))
    time = result.time
    names = ["Time", *result.names]
    units = ["(s)", *(result.units[n] for n in result.names)]
    len_name = max(1, *(len(s) for s in names + units)) if fmt == FMT_CHANLEN_IN else _DEFAULT_LEN_NAME

    parts: list[bytes] = [struct.pack("<h", fmt)]
    if fmt == FMT_CHANLEN_IN:
        parts.append(struct.pack("<h", len_name))
    parts.append(struct.pack("<ii", nchan, nt))
    time_header, packed_t = _time_record(time, fmt, path)
    parts.append(time_header)
    if fmt != FMT_NO_COMPRESS_WITHOUT_TIME:
        scl, off = channel_scaling(data) if nchan else (np.empty(0, np.float32), np.empty(0, np.float32))
        packed = np.rint(np.clip(data * scl.astype(np.float64) + off.astype(np.float64),
                                 _INT_MIN, _INT_MAX)).astype("<i2")
        parts += [scl.astype("<f4").tobytes(), off.astype("<f4").tobytes()]
    meta = result.metadata
    desc = "; ".join([predictions_line(meta, _dt.datetime.now()),
                      f"Description: {result_description(result, description)}",
                      f"{METADATA_PREFIX} {metadata_json(meta)}"])
    try:
        desc_b = desc.encode("ascii")
    except UnicodeEncodeError as exc:
        raise OutFileError("description is not ASCII", file=str(path)) from exc
    parts += [struct.pack("<i", len(desc_b)), desc_b,
              _pad(names, len_name, "channel name", path), _pad(units, len_name, "unit", path)]
    if packed_t is not None:
        parts.append(packed_t.tobytes())
    if fmt == FMT_NO_COMPRESS_WITHOUT_TIME:
        parts.append(np.ascontiguousarray(data, dtype="<f8").tobytes())
    else:
        parts.append(np.ascontiguousarray(packed).tobytes())
    try:
        with atomic_write(path, "wb") as fh:
            for p in parts:
                fh.write(p)
    except OSError as exc:
        raise OutFileError(f"cannot write: {exc.strerror or exc}", file=str(path)) from exc
    return path


def _time_record(time: np.ndarray, fmt: int, path: Path) -> tuple[bytes, np.ndarray | None]:
    """The time header of FileFmtID ``fmt`` and, for WithTime, the int32-packed times.

    WithTime stores ``(scale, offset)`` with ``packed = rint(scale t + offset)`` over the int32 range; the
    other formats store ``(t0, dt)`` and need a uniform step (relative deviation <= 1e-6).
    """
    nt = time.size
    if fmt == FMT_WITH_TIME:
        tmin, tmax = float(time.min()), float(time.max())
        t_scl = 1.0 if tmax == tmin else _INT32_RNG / (tmax - tmin)
        t_off = _INT32_MIN - t_scl * tmin
        packed_t = np.rint(np.clip(t_scl * time + t_off, _INT32_MIN, _INT32_MAX)).astype("<i4")
        return struct.pack("<dd", t_scl, t_off), packed_t
    dt = (time[-1] - time[0]) / (nt - 1) if nt > 1 else 0.0
    dev = np.max(np.abs(time - (time[0] + dt * np.arange(nt)))) if nt > 1 else 0.0
    if dev > 1e-6 * max(dt, 1e-300):
        raise OutFileError(f"FileFmtID {fmt} stores time as start + increment, but the time step is "
                           f"not uniform (deviation {dev:.3g} s); use fmt=1 (WithTime)", file=str(path))
    return struct.pack("<dd", float(time[0]), float(dt)), None
