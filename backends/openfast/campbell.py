r"""OpenFAST's own periodic linearization (``CalcSteady``) of a Campbell point, read back through its ``.lin`` files.

Deck (:func:`linearization_overrides` on the deck of :func:`harness.run.campbell.campbell_case`): aerodynamics
off (``CompAero = 0``), ElastoDyn ``GenDOF = False`` (the rotor is held at ``RotSpeed``), ``VSContrl = 0``, zero
initial deflections, and in the ``.fst``'s linearization section (``FAST_Subs.f90, FAST_ReadPrimaryFile``)
``Linearize = True``, ``CalcSteady = True``, ``TrimCase = 3`` (it must be 1, 2 or 3, ``FAST_Subs.f90,
ValidateInputData``, but a fixed generator DOF sets it to none, ``FAST_InitializeAll``), ``TrimTol = 1e-4``,
``TrimGain = 0.01`` (unused), ``Twr_Kdmp = Bld_Kdmp = 0`` (no artificial damping while converging),
``NLinTimes = N`` azimuths (``LinTimes`` is not read with ``CalcSteady``), ``LinInputs = LinOutputs = 0`` (the
files hold the state matrix ``A`` only), ``OutFmt = "ES15.7E2"`` (the matrices' number format, 8 significant
digits), a short ``OutList`` (``Azimuth``, ``RotSpeed``) every second. InflowWind stays on (kanewt's deck writer
always writes it; with ``CompAero = 0`` it loads nothing, has no states, and its steady outputs do not change
``CalcSteady``'s convergence test): the 6 rpm deck gives ``A`` matrices identical to the shared reference run's.

``ModGlue_CalcSteady`` (``FAST_ModGlue.f90``) marches until the glue-code outputs interpolated to each target
azimuth repeat from one revolution to the next within ``TrimTol``, saves the operating point at the first
step past each target and writes ``<root>.<k>.lin``, ``k = 1..N``; OpenFAST then stops. If it does not
converge before ``TMax`` it linearizes once at the end ("Steady state not found before end of simulation"),
which is refused here. A parked rotor (``RotSpeed = 0``) is linearized once, at ``t = 0`` (``CalcSteady =
False``, ``NLinTimes = 1``, ``LinTimes = 0``, ``TMax`` two steps): at the initial state with zero deflections,
as kane_native and ``kanewt modes`` do. (With ``CalcSteady`` a parked rotor gets ``NLinTimes = 1``,
``FAST_Subs.f90, FAST_InitializeAll``, but its convergence test compares the free vibration from the initial
state step by step, so it runs to ``TMax`` and linearizes there, at whatever the decay left.)

MBC3 uses each file's ``Azimuth`` and ``Rotor Speed`` header values, as OpenFAST's MBC3 post-processors do.
Backend options: ``exe``, ``run_dir`` (keep the run there), ``timeout`` (s), ``tmax`` (s, default 1200).
"""

from __future__ import annotations

import math
import re
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from backends.openfast.executable import find_executable, identify
from backends.openfast.run import _run, fatal_message
from harness.deck.writer import deck_hash, write_deck
from harness.errors import CaseError, KanewtError, SimulationError
from harness.physics.modal.campbell import CampbellMode, identify_modes
from harness.physics.modal.lin_files import LinSeries, lin_paths, read_lin_series
from harness.physics.modal.mbc3 import MBCResult, mbc3
from harness.run.campbell import campbell_case, check_azimuths
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

__all__ = ["OpenFASTLinearization", "campbell_for_case", "linearization_overrides", "linearize"]

OPTIONS = ("exe", "run_dir", "timeout", "tmax")
ROOT = "kanewt"
TMAX = 1200.0
OUT_CHANNELS = ("Azimuth", "RotSpeed")
_NOT_STEADY = "Steady state not found"
_HEADER = re.compile(r"at commit (\S+)")


def linearization_overrides(n_azimuth: int, tmax: float, dt_out: float = 1.0, *,
                            parked: bool = False) -> dict[str, dict[str, Any]]:
    """The ``.fst`` settings of a ``CalcSteady`` linearization at ``n_azimuth`` azimuths (see the module
    docstring); ``parked``: one linearization at ``t = 0`` instead (``CalcSteady = False``, ``LinTimes = 0``)."""
    return {"Fst": {"TMax": float(tmax), "DT_Out": float(dt_out), "Linearize": True, "CalcSteady": not parked,
                    "TrimCase": 3, "TrimTol": 1e-4, "TrimGain": 0.01, "Twr_Kdmp": 0.0, "Bld_Kdmp": 0.0,
                    "NLinTimes": 1 if parked else int(n_azimuth), "LinTimes": [0.0], "LinInputs": 0,
                    "LinOutputs": 0, "LinOutJac": False, "LinOutMod": False, "OutFmt": "ES15.7E2"}}


@dataclass
class OpenFASTLinearization:
    """One Campbell point from OpenFAST: the ``.lin`` series, its MBC3, the modes and the run's provenance."""

    rpm: float
    series: LinSeries
    mbc: MBCResult
    modes: list[CampbellMode]
    metadata: dict[str, Any] = field(default_factory=dict)


def _float_option(opts: Mapping[str, Any], key: str, default: float | None) -> float | None:
    value = opts.get(key)
    if value in (None, ""):
        return default
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise CaseError(f"openfast campbell: option {key} must be a number of seconds, found {value!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise CaseError(f"openfast campbell: option {key} must be > 0 s, found {value!r}")
    return x


def _check_options(options: Mapping[str, Any] | None) -> dict[str, Any]:
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(OPTIONS))
    if unknown:
        raise CaseError(f"openfast campbell: unknown option(s) {', '.join(unknown)}; known: {', '.join(OPTIONS)}")
    return opts


def linearize(spec: TurbineSpec, case: Case, rpm: float, n_azimuth: int = 36, *,
              options: Mapping[str, Any] | None = None,
              progress: Callable[[float, float], None] | None = None) -> OpenFASTLinearization:
    """Run OpenFAST's ``CalcSteady`` linearization of ``campbell_case(case, rpm)`` and analyse its ``.lin`` files."""
    opts = _check_options(options)
    n_azimuth = check_azimuths(n_azimuth)
    tmax = _float_option(opts, "tmax", TMAX)
    assert tmax is not None
    parked = rpm == 0
    ccase = campbell_case(case, rpm)
    if parked:
        tmax = 2.0 * ccase.sim.dt
    ccase = ccase.with_sim(tmax=tmax, dt_out=min(1.0, tmax))
    overrides = linearization_overrides(n_azimuth, tmax, min(1.0, tmax), parked=parked)
    series, meta = run_linearization(spec, ccase, overrides, 1 if parked else n_azimuth, f"at {rpm:g} rpm", opts,
                                     progress)
    res = mbc3(series.a, series.azimuths, series.rotor_speed, series.layout)
    modes = identify_modes(res.a_avg, series.layout)
    return OpenFASTLinearization(rpm=float(rpm), series=series, mbc=res, modes=modes, metadata=meta)


def run_linearization(spec: TurbineSpec, lin_case: Case, overrides: dict[str, dict[str, Any]], expected: int,
                      where: str, opts: Mapping[str, Any],
                      progress: Callable[[float, float], None] | None = None) -> tuple[LinSeries, dict[str, Any]]:
    """Write the deck of ``lin_case`` with the linearization ``overrides`` (:func:`linearization_overrides`), run
    OpenFAST and read its ``expected`` ``.lin`` files; return them and the run's provenance. The run folder is
    removed unless the option ``run_dir`` keeps it; ``where`` ("at 6 rpm") names the operating point in errors."""
    timeout = _float_option(opts, "timeout", None)
    exe = identify(find_executable(opts.get("exe")))
    keep = opts.get("run_dir")
    folder = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="kanewt-openfast-lin-"))
    if keep and folder.exists() and any(folder.iterdir()):
        raise KanewtError(f"openfast linearization: run_dir {folder} is not empty; give a new or empty folder")
    try:
        fst = write_deck(spec, lin_case, folder, root=ROOT, outlist=OUT_CHANNELS, overrides=overrides)
        digest = deck_hash(fst)
        t0 = time.perf_counter()
        tail = _run(exe, fst, lin_case.sim.tmax, progress, timeout)
        wall = time.perf_counter() - t0
        series = _read_series(folder, expected, where, tail)
        header = _header_line(series.files[0].path)
    finally:
        if not keep:
            shutil.rmtree(folder, ignore_errors=True)
    steady = bool(overrides["Fst"].get("CalcSteady"))
    settings = {k: v for k, v in overrides["Fst"].items() if not (steady and k == "LinTimes")}  # unread then
    meta = {"openfast_version": exe.version, "openfast_commit": _commit(header), "openfast_header": header,
            "openfast_exe": str(exe.path), "openfast_precision": exe.precision, "deck_sha256": digest,
            "deck_settings": {"Fst": settings, "ElastoDyn": {"GenDOF": lin_case.dofs["GenDOF"],
                                                             "RotSpeed": lin_case.initial.RotSpeed},
                              "ServoDyn": {"VSContrl": lin_case.control.VSContrl},
                              "CompAero": 2 if lin_case.aero_enabled else 0, "DT": lin_case.sim.dt},
            "lin_times_s": [f.time for f in series.files], "wall_time_s": wall,
            "run_dir": str(folder) if keep else None}
    return series, meta


def _read_series(folder: Path, expected: int, where: str, tail: list[str]) -> LinSeries:
    paths = lin_paths(folder, f"{ROOT}.*.lin")
    if any(_NOT_STEADY in line for line in tail) or (len(paths) == 1 and expected > 1):
        raise SimulationError(f"openfast campbell: CalcSteady found no periodic operating point {where} "
                              "before TMax (OpenFAST linearized once at the end); raise the option tmax")
    if len(paths) != expected:
        raise SimulationError(f"openfast linearization: expected {expected} linearization files {where}, found "
                              f"{len(paths)}: {fatal_message(tail)}")
    return read_lin_series(paths)


def _header_line(path: Path) -> str:
    with open(path, encoding="latin-1") as fh:
        for line in fh:
            if "Predictions were generated" in line:
                return line.strip()
    return ""


def _commit(header: str) -> str:
    m = _HEADER.search(header)
    return m.group(1) if m else "unknown"


def campbell_for_case(spec: TurbineSpec, case: Case, rpms: Sequence[float], n_azimuth: int = 36, *,
                      options: Mapping[str, Any] | None = None) -> list[list[CampbellMode]]:
    """The registry's ``campbell`` capability: OpenFAST's modes at each rotor speed of ``rpms`` (rpm)."""
    return [linearize(spec, case, float(r), n_azimuth, options=options).modes for r in rpms]
