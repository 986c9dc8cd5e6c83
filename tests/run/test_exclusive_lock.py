"""harness.atomicio.exclusive_lock: a second process waits for the first one's body to end; folder_lock and
numba_cache_lock: where the lock file goes, and no lock where there can be none."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from harness.atomicio import FILE_LOCKS, exclusive_lock, folder_lock, numba_cache_lock
from harness.paths import REPO_ROOT

_HOLDER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from harness.atomicio import exclusive_lock
    lock, folder = Path(sys.argv[1]), Path(sys.argv[2])
    with exclusive_lock(lock):
        (folder / "entered").write_text("1")
        time.sleep(0.5)
        (folder / "left").write_text("1")
""")


@pytest.mark.skipif(not FILE_LOCKS, reason="no fcntl file locks on this platform")
def test_second_holder_waits_for_the_first(tmp_path: Path) -> None:
    """The lock is taken only after the other process has finished its body (its last write is seen)."""
    lock = tmp_path / "run.lock"
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(lock), str(tmp_path)], env=env)
    try:
        deadline = time.monotonic() + 60.0
        while not (tmp_path / "entered").exists():
            assert holder.poll() is None, "the holder process ended before it took the lock"
            assert time.monotonic() < deadline, "the holder process never took the lock"
            time.sleep(0.01)
        with exclusive_lock(lock):
            assert (tmp_path / "left").exists()
    finally:
        holder.wait(timeout=60)
    assert holder.returncode == 0


def test_folder_lock_creates_its_folder_and_runs_unlocked_where_it_cannot(tmp_path: Path) -> None:
    with folder_lock(tmp_path / "a" / "b", "x.lock"):
        assert (tmp_path / "a" / "b" / "x.lock").is_file()
    (tmp_path / "file").write_text("not a folder")
    lock = folder_lock(tmp_path / "file" / "sub", "x.lock")   # its parent is a file: no folder, no lock
    assert isinstance(lock, contextlib.nullcontext)
    with lock:
        pass


def test_numba_cache_lock_sits_beside_the_functions_cache(tmp_path: Path) -> None:
    class _Cache:
        cache_path = str(tmp_path / "numba")

    class _Cached:
        _cache = _Cache()

    with numba_cache_lock(_Cached(), "kanewt-x.lock"):
        assert (tmp_path / "numba" / "kanewt-x.lock").is_file()
    assert isinstance(numba_cache_lock(object(), "kanewt-x.lock"), contextlib.nullcontext)   # no on-disk cache
