"""A backend's Campbell diagram against OpenFAST's: stored reference points, pairing of modes, the issue's targets.

References, per rotor speed, in this order:

* ``reference/campbell/openfast_<rpm>rpm.json`` (written by ``scripts/campbell_reference.py`` through the
  openfast backend: OpenFAST v5's ``CalcSteady`` linearization at 36 azimuths, MBC3, named modes), used when its
  spec hash, structural case and number of azimuths are those of the run;
* ``shared/reference/openfast/campbell_6rpm/freq.txt`` (the shared 6 rpm point, frequencies and damping ratios
  without names) for the same turbine and case;
* with ``live=True``, OpenFAST itself through the registry's ``openfast`` backend when an executable is found.

Pairing: by mode name when the reference has names (each name once), otherwise, and for modes left over, by
the assignment minimizing ``sum |ln(f / f_ref)|``. Targets (issue 17): every reference mode below 3 Hz within
1 % in natural frequency and 0.5 percentage points in damping ratio.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from harness.errors import KanewtError
from harness.paths import REFERENCE_DIR as _PACKAGE_REFERENCE
from harness.paths import SHARED_DIR
from harness.physics.modal.campbell import CampbellMode
from harness.run.campbell import CampbellRun, campbell_case
from harness.spec import default_spec, spec_hash
from harness.spec.cases import Case, get_case
from harness.spec.model import TurbineSpec

__all__ = ["FREQ_TXT", "ModeComparison", "PointComparison", "REFERENCE_DIR", "ReferenceMode", "ReferencePoint",
           "compare_modes", "compare_run", "load_reference", "read_freq_txt", "reference_path", "reference_points"]

REFERENCE_SCHEMA = "kanewt-campbell-reference-1"
REFERENCE_DIR = _PACKAGE_REFERENCE / "campbell"
FREQ_TXT = SHARED_DIR / "reference" / "openfast" / "campbell_6rpm" / "freq.txt"
FREQ_TXT_CASE = "free_decay_parked"
FREQ_LIMIT_HZ = 3.0
FREQ_REL_TOL = 0.01
DAMPING_TOL = 0.005
_FREQ_LINE = re.compile(r"^\s*([-+\d.eE]+)\s+Hz\s+zeta\s+([-+\d.eE]+)\s+%\s*$")
_FREQ_HEADER = re.compile(r"^#\s*(\d+)\s+azimuths,\s*rotor speed\s+([\d.]+)\s+rpm")


class CampbellReferenceError(KanewtError):
    """A Campbell reference file is malformed."""


@dataclass(frozen=True)
class ReferenceMode:
    name: str | None
    natural_frequency_hz: float
    damping_ratio: float


@dataclass(frozen=True)
class ReferencePoint:
    """OpenFAST's modes at one rotor speed; ``source`` says where they come from."""

    rpm: float
    modes: tuple[ReferenceMode, ...]
    source: str
    n_azimuth: int | None = None
    metadata: dict[str, Any] = field(default_factory=dict)


def reference_path(rpm: float, folder: Path = REFERENCE_DIR) -> Path:
    """``<folder>/openfast_<rpm>rpm.json`` (``rpm`` in shortest form: 0, 3, 12.1)."""
    return Path(folder) / f"openfast_{rpm:g}rpm.json"


def read_freq_txt(path: Path = FREQ_TXT) -> ReferencePoint:
    """The shared ``freq.txt``: a header ``# N azimuths, rotor speed R rpm; ...`` and lines ``f Hz  zeta z %``."""
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as exc:
        raise CampbellReferenceError(f"{path}: cannot read: {exc.strerror or exc}") from None
    head = _FREQ_HEADER.match(lines[0]) if lines else None
    if head is None:
        raise CampbellReferenceError(f"{path}:1: expected '# <N> azimuths, rotor speed <R> rpm; ...'")
    modes = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip() or line.startswith("#"):
            continue
        m = _FREQ_LINE.match(line)
        if m is None:
            raise CampbellReferenceError(f"{path}:{number}: expected '<f> Hz  zeta <z> %', found {line.strip()!r}")
        modes.append(ReferenceMode(None, float(m.group(1)), float(m.group(2)) / 100.0))
    return ReferencePoint(rpm=float(head.group(2)), modes=tuple(modes), source=str(path), n_azimuth=int(head.group(1)))


def load_reference(path: Path) -> ReferencePoint:
    """A reference point written by ``scripts/campbell_reference.py``."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise CampbellReferenceError(f"{path}: cannot read the Campbell reference: {exc}") from None
    if not isinstance(doc, dict) or doc.get("schema") != REFERENCE_SCHEMA:
        raise CampbellReferenceError(f"{path}: expected a JSON object with schema {REFERENCE_SCHEMA!r}")
    try:
        modes = tuple(ReferenceMode(str(m["name"]), float(m["natural_frequency_hz"]), float(m["damping_ratio"]))
                      for m in doc["modes"])
        rpm, n_az = float(doc["rotor_speed_rpm"]), int(doc["n_azimuth"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CampbellReferenceError(f"{path}: malformed mode table ({type(exc).__name__}: {exc})") from None
    meta = {k: v for k, v in doc.items() if k != "modes"}
    return ReferencePoint(rpm=rpm, modes=modes, source=str(path), n_azimuth=n_az, metadata=meta)


def _structural_settings(case: Case | Mapping[str, Any]) -> dict[str, Any]:
    """A case's settings without its name, simulation times and wind (which the structural point ignores)."""
    d = dict(case.to_dict() if isinstance(case, Case) else case)
    d.pop("name", None)
    d.pop("sim", None)
    d.pop("wind", None)
    return d


def _stored(spec: TurbineSpec, case: Case, rpm: float, n_azimuth: int, folder: Path) -> ReferencePoint | None:
    path = reference_path(rpm, folder)
    if path.is_file():
        ref = load_reference(path)
        stored = ref.metadata.get("case_settings")
        same_case = isinstance(stored, dict) and _structural_settings(stored) == _structural_settings(
            campbell_case(case, rpm))
        if ref.metadata.get("spec_hash") == spec_hash(spec) and same_case and ref.n_azimuth in (n_azimuth, 1):
            return ref
    if FREQ_TXT.is_file() and n_azimuth == 36 and spec_hash(spec) == spec_hash(default_spec()):
        if _structural_settings(campbell_case(case, rpm)) == _structural_settings(campbell_case(
                get_case(FREQ_TXT_CASE), rpm)):
            ref = read_freq_txt(FREQ_TXT)
            if math.isclose(ref.rpm, rpm, abs_tol=1e-9):
                return ref
    return None


def reference_points(spec: TurbineSpec, case: Case, rpms: Sequence[float], n_azimuth: int = 36, *,
                     live: bool = False, folder: Path = REFERENCE_DIR,
                     options: Mapping[str, Any] | None = None) -> dict[float, ReferencePoint]:
    """OpenFAST's modes at those of ``rpms`` where a reference exists (see the module docstring)."""
    out: dict[float, ReferencePoint] = {}
    missing = []
    for rpm in rpms:
        ref = _stored(spec, case, float(rpm), n_azimuth, folder)
        if ref is not None:
            out[float(rpm)] = ref
        else:
            missing.append(float(rpm))
    if live and missing:
        from harness.run.registry import get_backend

        backend = get_backend("openfast")
        if backend.campbell is None or backend.version() == "not found":
            raise KanewtError("a live OpenFAST reference was asked for, but no OpenFAST executable is found "
                              "(set KANEWT_OPENFAST or put openfast on PATH)")
        for rpm in missing:
            modes = backend.campbell(spec, case, [rpm], n_azimuth, options=dict(options or {}))[0]
            out[rpm] = ReferencePoint(rpm=rpm, source=f"OpenFAST {backend.version()} (live run)", n_azimuth=n_azimuth,
                                      modes=tuple(ReferenceMode(m.name, m.natural_frequency_hz, m.damping_ratio)
                                                  for m in modes))
    return out


@dataclass(frozen=True)
class ModeComparison:
    """One reference mode and the backend mode paired with it (``None`` fields: not paired)."""

    reference_name: str | None
    name: str | None
    frequency_ref_hz: float
    frequency_hz: float | None
    damping_ref: float
    damping: float | None
    checked: bool               # below the frequency limit: held to the targets

    @property
    def frequency_rel_error(self) -> float | None:
        return None if self.frequency_hz is None else self.frequency_hz / self.frequency_ref_hz - 1.0

    @property
    def damping_error_pp(self) -> float | None:
        """Damping-ratio difference in percentage points."""
        return None if self.damping is None else 100.0 * (self.damping - self.damping_ref)

    @property
    def within(self) -> bool:
        fe, de = self.frequency_rel_error, self.damping_error_pp
        return fe is not None and de is not None and abs(fe) <= FREQ_REL_TOL and abs(de) <= 100.0 * DAMPING_TOL


def compare_modes(modes: Sequence[CampbellMode], ref: ReferencePoint,
                  freq_limit_hz: float = FREQ_LIMIT_HZ) -> list[ModeComparison]:
    """Pair ``modes`` with the reference modes (by name, then by frequency); one row per reference mode."""
    pairs: dict[int, int] = {}
    by_name = {m.name: i for i, m in enumerate(modes)}
    for j, r in enumerate(ref.modes):
        if r.name is not None and r.name in by_name:
            pairs[j] = by_name[r.name]
    free_ref = [j for j in range(len(ref.modes)) if j not in pairs]
    free_mod = [i for i in range(len(modes)) if i not in pairs.values()]
    if free_ref and free_mod:
        cost = np.array([[abs(math.log(max(modes[i].natural_frequency_hz, 1e-12) / ref.modes[j].natural_frequency_hz))
                          for i in free_mod] for j in free_ref])
        rows, cols = linear_sum_assignment(cost)
        pairs.update({free_ref[r]: free_mod[c] for r, c in zip(rows, cols, strict=True)})
    out = []
    for j, r in enumerate(ref.modes):
        m = modes[pairs[j]] if j in pairs else None
        out.append(ModeComparison(reference_name=r.name, name=m.name if m else None,
                                  frequency_ref_hz=r.natural_frequency_hz,
                                  frequency_hz=m.natural_frequency_hz if m else None, damping_ref=r.damping_ratio,
                                  damping=m.damping_ratio if m else None,
                                  checked=r.natural_frequency_hz < freq_limit_hz))
    return out


@dataclass(frozen=True)
class PointComparison:
    rpm: float
    source: str
    rows: tuple[ModeComparison, ...]

    @property
    def checked(self) -> list[ModeComparison]:
        return [r for r in self.rows if r.checked]

    @property
    def worst_frequency_rel_error(self) -> float:
        errs = [abs(r.frequency_rel_error) for r in self.checked if r.frequency_rel_error is not None]
        return max(errs) if len(errs) == len(self.checked) and errs else math.inf

    @property
    def worst_damping_error_pp(self) -> float:
        errs = [abs(r.damping_error_pp) for r in self.checked if r.damping_error_pp is not None]
        return max(errs) if len(errs) == len(self.checked) and errs else math.inf

    @property
    def passed(self) -> bool:
        return all(r.within for r in self.checked)

    def to_json(self) -> dict[str, Any]:
        return {"rotor_speed_rpm": self.rpm, "source": self.source, "passed": self.passed,
                "worst_frequency_rel_error": _finite(self.worst_frequency_rel_error),
                "worst_damping_error_pp": _finite(self.worst_damping_error_pp),
                "modes": [{"reference_name": r.reference_name, "name": r.name, "frequency_ref_hz": r.frequency_ref_hz,
                           "frequency_hz": r.frequency_hz, "frequency_rel_error": r.frequency_rel_error,
                           "damping_ref": r.damping_ref, "damping": r.damping, "damping_error_pp": r.damping_error_pp,
                           "checked": r.checked, "within": r.within} for r in self.rows]}


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def compare_run(run: CampbellRun, references: Mapping[float, ReferencePoint],
                freq_limit_hz: float = FREQ_LIMIT_HZ) -> list[PointComparison]:
    """Each rotor speed of ``run`` that has a reference, compared with it."""
    out = []
    for rpm, modes in zip(run.rpms, run.modes, strict=True):
        ref = references.get(float(rpm))
        if ref is not None:
            out.append(PointComparison(rpm=float(rpm), source=ref.source,
                                       rows=tuple(compare_modes(modes, ref, freq_limit_hz))))
    return out
