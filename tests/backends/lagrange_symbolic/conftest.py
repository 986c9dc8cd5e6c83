"""One derivation cache for the symbolic backend's tests: each (method, DOF set, options) is derived once per
test run and loaded by every other test, module and pytest-xdist worker that needs it.

The cache is a fresh folder of this test run (never the user's ``~/.cache/kanewt``), so every entry is derived
from the checked-out source in this run; entries are keyed by the source hash
(:func:`backends.lagrange_symbolic.numeric.source_version`), and a lock file per entry makes a second worker
wait for the first instead of deriving again (:func:`backends.lagrange_symbolic.numeric.load_or_derive`). A
saved casadi function loads back as the same instructions, so the numbers are those of the derivation.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from harness.atomicio import FILE_LOCKS


@pytest.fixture(scope="session", autouse=True)
def symbolic_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """``$KANEWT_CACHE`` for the session: the folder the xdist workers share (the parent of their base
    temporary folders) when file locks are available, else a temporary folder of this process."""
    if os.environ.get("PYTEST_XDIST_WORKER") and FILE_LOCKS:
        folder = tmp_path_factory.getbasetemp().parent / "kanewt-symbolic-cache"
        folder.mkdir(exist_ok=True)
    else:
        folder = tmp_path_factory.mktemp("kanewt_symbolic_cache")
    mp = pytest.MonkeyPatch()
    mp.setenv("KANEWT_CACHE", str(folder))
    yield str(folder)
    mp.undo()
