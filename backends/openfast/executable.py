"""Finding and identifying the OpenFAST executable.

The executable is, in this order: the backend option ``exe`` (``kanewt simulate --option exe=PATH``), the
environment variable ``KANEWT_OPENFAST``, or ``openfast`` on ``PATH``. It is identified by running
``openfast -v``, which prints OpenFAST's banner and ``OpenFAST-<git describe>`` followed by the compile
information (modules/version/src/VersionInfo.f90, CheckArgs and DispCompileRuntimeInfo); a program that
does not print that line is not OpenFAST. kanewt writes OpenFAST v5 input files, so another major version
is refused.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from harness.errors import KanewtError

ENV_VAR = "KANEWT_OPENFAST"
HOW_TO_POINT = (f"pass --option exe=/path/to/openfast, set {ENV_VAR}=/path/to/openfast, "
                "or put an executable named openfast on PATH")
SUPPORTED_MAJOR = 5
PROBE_TIMEOUT_S = 60.0

_BANNER = re.compile(r"^\s*OpenFAST-(\S+)\s*$", re.MULTILINE)
_PRECISION = re.compile(r"Precision:\s*(\w+)")
_COMPILER = re.compile(r"Compiler:\s*(.+)")
_MAJOR = re.compile(r"v(\d+)\.(\d+)")


@dataclass(frozen=True)
class OpenFASTExe:
    """An identified OpenFAST executable: its path, ``git describe`` version and floating-point precision."""

    path: Path
    version: str
    precision: str
    compiler: str


def find_executable(explicit: str | os.PathLike[str] | None = None) -> Path:
    """The OpenFAST executable to run (see the module docstring for the search order)."""
    if explicit is not None and str(explicit).strip():
        return _checked(Path(str(explicit)).expanduser(), "the backend option exe")
    env = os.environ.get(ENV_VAR, "").strip()
    if env:
        return _checked(Path(env).expanduser(), f"the environment variable {ENV_VAR}")
    found = shutil.which("openfast")
    if found:
        return Path(found).resolve()
    raise KanewtError(f"openfast backend: no OpenFAST executable found; {HOW_TO_POINT}")


def _checked(path: Path, source: str) -> Path:
    resolved = shutil.which(str(path)) if not path.is_absolute() and os.sep not in str(path) else str(path)
    p = Path(resolved) if resolved else path
    if not p.is_file() or not os.access(p, os.X_OK):
        raise KanewtError(f"openfast backend: {p} (from {source}) is not an executable file; {HOW_TO_POINT}")
    return p.resolve()


def identify(path: Path) -> OpenFASTExe:
    """Run ``path -v`` and identify OpenFAST from its output; anything else raises a :class:`KanewtError`.

    The answer is remembered per executable file (path, size and modification time), so that the results
    store's keys (the backend's ``version`` and ``fingerprint``) do not start the program for every task."""
    try:
        st = path.stat()
    except OSError:
        return _identify(path, -1, -1)
    return _identify(path, st.st_size, st.st_mtime_ns)


@lru_cache(maxsize=16)
def _identify(path: Path, size: int, mtime_ns: int) -> OpenFASTExe:
    try:
        proc = subprocess.run([str(path), "-v"], capture_output=True, text=True, timeout=PROBE_TIMEOUT_S,
                              stdin=subprocess.DEVNULL, check=False, errors="replace")
    except subprocess.TimeoutExpired:
        raise KanewtError(f"openfast backend: {path} -v did not finish in {PROBE_TIMEOUT_S:.0f} s; it is not an "
                          f"OpenFAST executable ({HOW_TO_POINT})") from None
    except OSError as exc:
        raise KanewtError(f"openfast backend: cannot run {path}: {exc.strerror or exc}; {HOW_TO_POINT}") from exc
    text = proc.stdout + proc.stderr
    banner = _BANNER.search(text)
    if banner is None:
        shown = " ".join(text.split())[:80] or "nothing"
        raise KanewtError(f"openfast backend: {path} is not OpenFAST: '{path.name} -v' printed {shown!r}, not "
                          f"the 'OpenFAST-v{SUPPORTED_MAJOR}...' version line; {HOW_TO_POINT}")
    version = banner.group(1)
    major = _MAJOR.search(version)
    if major is not None and int(major.group(1)) != SUPPORTED_MAJOR:
        raise KanewtError(f"openfast backend: {path} is OpenFAST {version}; kanewt writes OpenFAST "
                          f"v{SUPPORTED_MAJOR} input files")
    precision = _PRECISION.search(text)
    compiler = _COMPILER.search(text)
    return OpenFASTExe(path=path, version=version, precision=precision.group(1) if precision else "unknown",
                       compiler=compiler.group(1).strip() if compiler else "unknown")


def version() -> str:
    """The version of the OpenFAST that the backend would run by default, or why there is none."""
    try:
        return identify(find_executable()).version
    except KanewtError:
        return "not found"
