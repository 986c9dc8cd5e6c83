"""The ``openfast`` backend: run OpenFAST v5 itself on the deck of a kanewt spec and case.

:func:`simulate` writes the deck (:func:`harness.deck.writer.write_deck`) into a run folder, runs the
executable (:mod:`backends.openfast.executable`) there, follows its status lines ("Time: t of T seconds")
for progress, and reads ``kanewt.out`` into a :class:`~harness.results.Result` whose metadata records the
provenance: OpenFAST's version line from the output header, the executable, its precision, and the SHA-256
of the deck files. A failed run (fatal error, killed, stopped early, no output) raises a
:class:`~harness.errors.SimulationError` carrying OpenFAST's own message on one line, and leaves nothing
behind (the temporary run folder is removed).

Backend options (``SimOptions.extra``): ``exe`` (the executable), ``run_dir`` (keep the run in this folder
instead of a temporary one), ``timeout`` (s of wall time before the run is stopped).
"""

from __future__ import annotations

import contextlib
import os
import re
import selectors
import shutil
import signal
import subprocess
import tempfile
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

from backends.openfast.executable import OpenFASTExe, find_executable, identify
from harness.deck.writer import deck_files, deck_hash, write_deck
from harness.errors import CaseError, KanewtError, SimulationError
from harness.results import Result, read_out
from harness.run.registry import SimOptions
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

OPTIONS = ("exe", "run_dir", "timeout")
ROOT = "kanewt"
_STATUS = re.compile(r"Time:\s*([-+0-9.Ee]+)\s+of\s+([-+0-9.Ee]+)\s+seconds")
_HEADER_COMMIT = re.compile(r"at commit (\S+)")
_NORMAL_END = "OpenFAST terminated normally"
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")
_TAIL_LINES = 400


def simulate(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
    """Run OpenFAST on ``case`` (see the module docstring)."""
    unknown = sorted(set(options.extra) - set(OPTIONS))
    if unknown:
        raise CaseError(f"openfast: unknown option(s) {', '.join(unknown)}; known: {', '.join(OPTIONS)}")
    exe = identify(find_executable(options.extra.get("exe")))
    timeout = _timeout(options.extra.get("timeout"))
    keep = options.extra.get("run_dir")
    folder = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="kanewt-openfast-"))
    if keep and folder.exists() and any(folder.iterdir()):
        raise KanewtError(f"openfast: run_dir {folder} is not empty; give a new or empty folder")
    try:
        fst = write_deck(spec, case, folder, root=ROOT)
        files = [str(p.relative_to(folder)) for p in deck_files(fst)]
        digest = deck_hash(fst)
        log = _run(exe, fst, case.sim.tmax, options.progress, timeout)
        result = _read_result(fst, case, log)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    if not keep:
        shutil.rmtree(folder, ignore_errors=True)
    header = result.metadata.pop("openfast_header", "")
    result.metadata.update({
        "backend": "openfast", "case": case.name, "openfast_version": exe.version,
        "openfast_commit": _commit(header), "openfast_header": header, "openfast_exe": str(exe.path),
        "openfast_precision": exe.precision, "openfast_compiler": exe.compiler, "deck_sha256": digest,
        "deck_files": files, "run_dir": str(folder) if keep else None,
    })
    return result


def _timeout(value: Any) -> float | None:
    if value in (None, ""):
        return None
    try:
        t = float(value)
    except (TypeError, ValueError):
        raise CaseError(f"openfast: option timeout must be a number of seconds, found {value!r}") from None
    if not t > 0:
        raise CaseError(f"openfast: option timeout must be > 0 s, found {value!r}")
    return t


def _run(exe: OpenFASTExe, fst: Path, tmax: float, progress: Callable[[float, float], None] | None,
         timeout: float | None) -> list[str]:
    """Run OpenFAST in the deck's folder; return the tail of its output lines, or raise naming the failure."""
    cmd = [str(exe.path), fst.name]
    tail: deque[str] = deque(maxlen=_TAIL_LINES)
    log_path = fst.with_suffix(".log")
    start = time.monotonic()
    with open(log_path, "wb") as log, subprocess.Popen(cmd, cwd=fst.parent, stdout=subprocess.PIPE,
                                                        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                                        start_new_session=True) as proc:
        try:
            _follow(proc, log, tail, tmax, progress, start, timeout)
        except BaseException:
            _stop(proc)
            raise
        rc = proc.wait()
    if rc < 0:
        name = signal.Signals(-rc).name if -rc in signal.valid_signals() else str(-rc)
        raise SimulationError(f"openfast: OpenFAST was killed by signal {name} before the end of the run "
                              f"({_last_time(tail)}); no result written")
    if rc != 0 or not any(_NORMAL_END in line for line in tail):
        raise SimulationError(f"openfast: OpenFAST failed (exit code {rc}): {fatal_message(list(tail))}")
    if progress is not None:
        progress(tmax, tmax)
    return list(tail)


def _follow(proc: subprocess.Popen, log: Any, tail: deque[str], tmax: float,
            progress: Callable[[float, float], None] | None, start: float, timeout: float | None) -> None:
    """Copy the output to the log, keep its last lines and report the simulated time as it advances.

    OpenFAST rewrites its status line with carriage returns ("\\r Time: 3 of 10 seconds."); lines end with
    newlines, and blank lines separate its messages (kept, for :func:`fatal_message`).
    """
    assert proc.stdout is not None
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    pending = ""
    while True:
        if timeout is not None and time.monotonic() - start > timeout:
            raise SimulationError(f"openfast: OpenFAST did not finish within the timeout of {timeout:g} s "
                                  f"({_last_time(tail)}); the run was stopped, no result written")
        if not sel.select(timeout=0.5):
            continue
        chunk = os.read(proc.stdout.fileno(), 65536)
        if not chunk:
            break
        log.write(chunk)
        *lines, pending = (pending + chunk.decode("latin-1")).split("\n")
        for line in lines:
            segments = line.split("\r")
            _report(segments, tmax, progress)
            tail.append(next((x.strip() for x in reversed(segments) if x.strip()), ""))
        *done, pending = pending.split("\r")
        _report(done, tmax, progress)
        if done:
            tail.append(done[-1].strip())
    if pending.strip():
        tail.append(pending.strip())


def _report(segments: list[str], tmax: float, progress: Callable[[float, float], None] | None) -> None:
    for seg in segments:
        status = _STATUS.search(seg)
        if status and progress is not None:
            progress(min(float(status.group(1)), tmax), tmax)


def _stop(proc: subprocess.Popen) -> None:
    """Terminate OpenFAST (and only it: it runs in its own session) and wait for it."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _last_time(tail: deque[str] | list[str]) -> str:
    for line in reversed(tail):
        status = _STATUS.search(line)
        if status:
            return f"last status: t = {status.group(1)} of {status.group(2)} s"
    return "no time step reported"


def fatal_message(lines: list[str]) -> str:
    """OpenFAST's error message on one line.

    OpenFAST reports a fatal error as a message block (``Routine:Routine:message``, possibly wrapped over
    several lines), a blank line, then "OpenFAST encountered an error ..." and "Simulation error level:
    FATAL ERROR" (FAST_Subs.f90, ExitThisProgram_T); the block and the "encountered" line are returned.
    Without that line, the last lines that mention an error are returned, else the last output line.
    """
    text = [" ".join(_CONTROL.sub(" ", s).split()) for s in lines]  # OpenFAST rings a bell (BEL) on errors
    for i, line in enumerate(text):
        if re.match(r"(Open)?FAST encountered an error", line):
            j = i - 1
            while j >= 0 and not text[j]:
                j -= 1
            block: list[str] = []
            while j >= 0 and text[j] and not _STATUS.search(text[j]):
                block.insert(0, text[j])
                j -= 1
            return _clip(f"{' '.join(block)} [{line}]" if block else line)
    errors = [s for s in text if re.search(r"error|fatal|abort", s, re.IGNORECASE)]
    if errors:
        return _clip(" ".join(errors[-3:]))
    nonblank = [s for s in text if s]
    return _clip(nonblank[-1] if nonblank else "no output at all")


def _clip(text: str, n: int = 600) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _read_result(fst: Path, case: Case, tail: list[str]) -> Result:
    out = fst.with_suffix(".out")
    if not out.is_file():
        raise SimulationError(f"openfast: OpenFAST ended without writing {out.name}: {fatal_message(tail)}")
    result = read_out(out)
    end = float(result.time[-1])
    if end < case.sim.tmax - 0.5 * case.sim.dt_out:
        raise SimulationError(f"openfast: OpenFAST stopped at t = {end} s before TMax = {case.sim.tmax} s: "
                              f"{fatal_message(tail)}")
    source = result.metadata.pop("source", {}) or {}
    header = next((h.strip() for h in source.get("header", []) if "Predictions were generated" in h), "")
    result.metadata["openfast_header"] = header
    result.metadata["description"] = source.get("description")
    return result


def _commit(header: str) -> str:
    m = _HEADER_COMMIT.search(header)
    return m.group(1) if m else "unknown"
