"""The machine a benchmark ran on: its description and a fingerprint saying "the same machine".

Timings are comparable only on the same hardware, so every ``kanewt bench`` result (:mod:`harness.run.bench`)
stores :func:`machine_info` and is compared only with earlier results of the same
:func:`machine_fingerprint`. The fingerprint hashes what fixes the hardware a run sees: the host name, the CPU
model, the logical CPU count, the cores this process may use (``sched_getaffinity``), the total memory
(rounded to 0.1 GiB) and the architecture. The software versions (python, numpy, numba, exudyn) and the git
commit are *not* part of it: a slower numba or a slower commit on the same machine is exactly the regression
a comparison must show. The load average (``/proc/loadavg``: runnable processes averaged over 1, 5 and
15 min) is recorded before and after the run because the machine is shared: a busy machine explains a slow
median, it does not change the machine.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import platform
import sys
from pathlib import Path
from typing import Any

__all__ = ["FINGERPRINT_KEYS", "SOFTWARE", "cpu_model", "usable_cores", "mem_total_gib", "load_average",
           "software_versions", "machine_info", "machine_fingerprint"]

#: The keys of :func:`machine_info` that identify the hardware (hashed by :func:`machine_fingerprint`).
FINGERPRINT_KEYS = ("hostname", "cpu_model", "logical_cpus", "usable_cores", "mem_total_gib", "arch")
#: Python distributions whose versions are stored with a benchmark.
SOFTWARE = ("numpy", "scipy", "numba", "exudyn", "sympy", "rosco")


def cpu_model() -> str:
    """The CPU model name (``model name`` in ``/proc/cpuinfo``, else :func:`platform.processor`)."""
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace").splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity), else the logical CPU count."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 0


def mem_total_gib() -> float | None:
    """Total memory in GiB (``MemTotal`` of ``/proc/meminfo``, kiB / 2**20), rounded to 0.1 GiB."""
    try:
        for line in Path("/proc/meminfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2**20, 1)
    except (OSError, ValueError, IndexError):
        pass
    return None


def load_average() -> list[float] | None:
    """The 1, 5 and 15 min load averages (runnable processes), or None where the OS has none."""
    if not hasattr(os, "getloadavg"):
        return None
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def software_versions() -> dict[str, str | None]:
    """Versions of python and of :data:`SOFTWARE` (None for a distribution that is not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for dist in SOFTWARE:
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = None
    return out


def machine_info() -> dict[str, Any]:
    """The hardware (:data:`FINGERPRINT_KEYS`) and the interpreter of this process; see the module docstring."""
    return {
        "hostname": platform.node(),
        "cpu_model": cpu_model(),
        "logical_cpus": os.cpu_count() or 0,
        "usable_cores": usable_cores(),
        "mem_total_gib": mem_total_gib(),
        "arch": platform.machine(),
        "system": f"{platform.system()} {platform.release()}",
        "python_executable": sys.executable,
    }


def machine_fingerprint(info: dict[str, Any]) -> str:
    """A 16-hex-digit SHA-256 of the :data:`FINGERPRINT_KEYS` values of ``info`` (a :func:`machine_info`)."""
    key = json.dumps({k: info.get(k) for k in FINGERPRINT_KEYS}, sort_keys=True)
    return hashlib.sha256(key.encode("utf-8")).hexdigest()[:16]
