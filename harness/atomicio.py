"""Atomic file writes (write to a temporary file in the target directory, then ``os.replace``) and exclusive
file locks between processes.

A reader never sees a half-written result: either the old file or the complete new one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

try:
    import fcntl
except ImportError:  # not POSIX: no advisory locks
    fcntl = None  # type: ignore[assignment]

__all__ = ["FILE_LOCKS", "atomic_write", "exclusive_lock"]

#: Whether :func:`exclusive_lock` excludes other processes here (POSIX ``fcntl.flock``)
FILE_LOCKS = fcntl is not None


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", encoding: str = "utf-8") -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path`` for writing; on success move it onto ``path``.

    The temporary file lives in the same directory (so ``os.replace`` is atomic on POSIX),
    is flushed and fsync'ed before the rename, and is removed if the body raises.
    ``mode`` is ``"w"`` (text, newline translation disabled) or ``"wb"``.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write mode must be 'w' or 'wb', not {mode!r}")
    target = Path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        if mode == "wb":
            fh: IO[Any] = os.fdopen(fd, "wb")
        else:
            fh = os.fdopen(fd, "w", encoding=encoding, newline="")
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp_name, 0o644)
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise


@contextlib.contextmanager
def exclusive_lock(path: str | os.PathLike[str]) -> Iterator[None]:
    """Hold an exclusive advisory lock (``flock``) on the file ``path``, created if missing, for the body: a
    second process asking for the same lock waits until the first leaves. Without :data:`FILE_LOCKS` the body
    runs unlocked."""
    with open(path, "a+b") as handle:
        if fcntl is None:
            yield
            return
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
