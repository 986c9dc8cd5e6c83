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

__all__ = ["FILE_LOCKS", "atomic_write", "exclusive_lock", "folder_lock", "numba_cache_lock"]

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


def folder_lock(folder: str | os.PathLike[str], name: str) -> contextlib.AbstractContextManager[None]:
    """:func:`exclusive_lock` on the file ``name`` in ``folder`` (created if missing); a null context when the
    folder cannot be created (a read-only cache location): the body then runs unlocked."""
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
    except OSError:
        return contextlib.nullcontext()
    return exclusive_lock(Path(folder) / name)


def numba_cache_lock(dispatcher: Any, name: str) -> contextlib.AbstractContextManager[None]:
    """:func:`folder_lock` on ``name`` beside numba's on-disk cache of the compiled function ``dispatcher``
    (``cache=True``), for a first compilation that concurrent processes should do once: the others wait, then
    load it from the cache. A null context for a function without an on-disk cache."""
    try:
        folder = dispatcher._cache.cache_path
    except AttributeError:
        return contextlib.nullcontext()
    return folder_lock(folder, name)
