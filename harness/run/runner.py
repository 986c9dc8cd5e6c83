"""Running a backend on a case: timing, provenance metadata and the non-finite guard.

Every result carries ``backend``, ``backend_version``, ``case``, ``spec_hash``, ``kanewt_version``,
``git_commit``, ``wall_time_s`` and ``created`` in its metadata, so a result file says where it came from.
"""

from __future__ import annotations

import datetime as _dt
import subprocess
import time
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from harness.errors import SimulationError
from harness.results import Result, kanewt_version
from harness.run.progress import progress_bar
from harness.run.registry import SimOptions, get_backend
from harness.spec import spec_hash
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec


@lru_cache(maxsize=1)
def git_commit() -> str:
    """The git commit of the kanewt checkout (``"unknown"`` outside a checkout)."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=Path(__file__).resolve().parent,
                             capture_output=True, text=True, timeout=5, check=False)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def check_finite(result: Result, backend: str) -> None:
    """Refuse a result with non-finite values, naming the first channel and time."""
    for name, values in result.channels.items():
        bad = ~np.isfinite(values)
        if bad.any():
            k = int(np.argmax(bad))
            raise SimulationError(f"{backend}: channel {name} is {values[k]} at t = {result.time[k]:.4f} s; "
                                  "the simulation diverged (no result written)")


def run_backend(name: str, spec: TurbineSpec, case: Case, quiet: bool = True,
                extra: dict[str, Any] | None = None, output_dir: Path | None = None,
                output_stem: str | None = None) -> Result:
    """Simulate ``case`` with backend ``name``; the result's metadata records provenance and wall time.
    ``output_dir``/``output_stem``: the run's output folder and file stem (:class:`SimOptions`)."""
    backend = get_backend(name)
    with progress_bar(f"{name}: {case.name}", case.sim.tmax, quiet=quiet) as update:
        t0 = time.perf_counter()
        result = backend.simulate(spec, case, SimOptions(progress=update, extra=dict(extra or {}),
                                                         output_dir=output_dir, output_stem=output_stem))
        wall = time.perf_counter() - t0
    check_finite(result, name)
    result.metadata.update({
        "backend": name, "backend_version": backend.version(), "case": case.name, "spec_hash": spec_hash(spec),
        "spec_name": spec.name, "kanewt_version": kanewt_version(), "git_commit": git_commit(),
        "wall_time_s": wall, "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "case_settings": case.to_dict(),
    })
    return result
