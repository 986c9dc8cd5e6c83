"""Campbell diagrams: a backend's modes over rotor speed, from its periodic linearization and MBC3.

For every rotor speed the structure alone is analysed, as OpenFAST's ``CalcSteady`` linearization with the
generator DOF off does it (``FAST_Subs.f90, FAST_InitializeAll``: a fixed ``GenDOF`` sets ``TrimCase`` to
none, a zero ``RotSpeed`` sets ``NLinTimes = 1``): :func:`campbell_case` turns a case into that operating case
(aerodynamics off, generator DOF off so that the rotor speed is held, no generator torque, zero initial
deflections, the case's azimuth, pitch and yaw). The backend finds the periodic operating point, linearizes at
``n_azimuth`` blade-1 azimuths over one revolution, applies MBC3 and the azimuth average
(:mod:`harness.physics.modal.mbc3`) and names the modes (:func:`harness.physics.modal.campbell.identify_modes`);
:func:`run_campbell` calls it rotor speed by rotor speed (the registry's ``Backend.campbell`` capability) and
follows the modes over speed (:func:`harness.physics.modal.campbell.track_modes`).

Rotor speeds on the command line are ``start:stop:count`` (``0:12.1:7`` = 7 evenly spaced speeds from 0 to
12.1 rpm, both ends included) or a comma-separated list (``0,6,12.1``).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.errors import CaseError, KanewtError
from harness.physics.modal.campbell import CampbellMode, ModeTrack, track_modes
from harness.run.registry import get_backend
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

__all__ = ["CampbellRun", "NamedSeries", "campbell_case", "modes_to_json", "parse_rpms", "run_campbell"]

SCHEMA = "kanewt-campbell-1"
MAX_AZIMUTHS = 360
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*:\s*({_NUMBER})\s*:\s*(\d+)\s*$")
_LIST = re.compile(rf"^\s*{_NUMBER}\s*(,\s*{_NUMBER}\s*)*$")


def parse_rpms(text: str) -> list[float]:
    """Rotor speeds (rpm) from ``start:stop:count`` or ``a,b,c``; raises :class:`CaseError` on anything else."""
    m = _RANGE.match(text)
    if m:
        start, stop, count = float(m.group(1)), float(m.group(2)), int(m.group(3))
        if count < 1:
            raise CaseError(f"--rpm {text!r}: the count must be at least 1")
        speeds = [start] if count == 1 else list(np.linspace(start, stop, count))
    elif _LIST.match(text):
        speeds = [float(x) for x in text.split(",")]
    else:
        raise CaseError(f"--rpm {text!r}: expected start:stop:count (e.g. 0:12.1:7) or a list (e.g. 0,6,12.1) "
                        "of rotor speeds in rpm")
    for s in speeds:
        if not math.isfinite(s) or s < 0:
            raise CaseError(f"--rpm {text!r}: rotor speeds must be finite and >= 0 rpm, found {s:g}")
    if len(set(speeds)) != len(speeds):
        raise CaseError(f"--rpm {text!r}: a rotor speed is repeated")
    return [float(round(s, 12)) for s in speeds]


def check_azimuths(n_azimuth: int) -> int:
    """The number of linearization azimuths per revolution, checked (OpenFAST's ``NLinTimes``)."""
    if isinstance(n_azimuth, bool) or not isinstance(n_azimuth, int | np.integer) or not 1 <= n_azimuth <= MAX_AZIMUTHS:
        raise CaseError(f"--azimuths: expected a whole number of azimuths from 1 to {MAX_AZIMUTHS}, found "
                        f"{n_azimuth!r}")
    return int(n_azimuth)


def campbell_case(case: Case, rpm: float) -> Case:
    """The structural operating case of ``case`` at ``rpm``: aero off, ``GenDOF`` off, ``VSContrl = 0``,
    ``RotSpeed = rpm``, zero initial blade and tower deflections; azimuth, pitch, yaw, gravity and the other
    DOF flags as in ``case``."""
    if not math.isfinite(rpm) or rpm < 0:
        raise CaseError(f"Campbell rotor speed must be finite and >= 0 rpm, found {rpm!r}")
    dofs = dict(case.dofs)
    dofs["GenDOF"] = False
    ini = dataclasses.replace(case.initial, RotSpeed=float(rpm), OoPDefl=0.0, IPDefl=0.0, TTDspFA=0.0, TTDspSS=0.0)
    return dataclasses.replace(case, name=f"{case.name}_campbell_{rpm:g}rpm", aero_enabled=False, dofs=dofs,
                               initial=ini, vscontrl=0)


def modes_to_json(modes: Sequence[CampbellMode]) -> list[dict[str, Any]]:
    """Each mode as ``{name, description, natural_frequency_hz, damped_frequency_hz, damping_ratio,
    participation}`` (participations below 1e-3 left out)."""
    return [{"name": m.name, "description": m.description, "natural_frequency_hz": m.natural_frequency_hz,
             "damped_frequency_hz": m.damped_frequency_hz, "damping_ratio": m.damping_ratio,
             "participation": {k: round(v, 6) for k, v in m.participation.items() if v >= 1e-3}} for m in modes]


@dataclass(frozen=True)
class NamedSeries:
    """The modes of one name over the rotor speeds of a run (``nan`` where absent)."""

    name: str
    description: str
    natural_frequency_hz: np.ndarray
    damping_ratio: np.ndarray


@dataclass
class CampbellRun:
    """One backend's Campbell diagram: the mode sets per rotor speed and the tracks through them."""

    backend: str
    case: str
    n_azimuth: int
    rpms: list[float]
    modes: list[list[CampbellMode]]
    wall_time_s: list[float]
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def tracks(self) -> list[ModeTrack]:
        """Modes followed from one rotor speed to the next by their participation vectors (MAC)."""
        return track_modes(self.rpms, self.modes)

    def by_name(self) -> list[NamedSeries]:
        """One series per mode name (names are unique at each rotor speed, :func:`identify_modes`), ordered by
        frequency at the first speed where the name appears; ``nan`` where a speed has no mode of that name."""
        names: dict[str, tuple[int, float, str]] = {}
        for i, ms in enumerate(self.modes):
            for m in ms:
                names.setdefault(m.name, (i, m.natural_frequency_hz, m.description))
        nan = float("nan")
        out = []
        for name, (_, _, text) in sorted(names.items(), key=lambda kv: (kv[1][1], kv[1][0])):
            found = [{m.name: m for m in ms}.get(name) for ms in self.modes]
            out.append(NamedSeries(name, text, np.array([m.natural_frequency_hz if m else nan for m in found]),
                                   np.array([m.damping_ratio if m else nan for m in found])))
        return out

    def to_json(self) -> dict[str, Any]:
        """Frequencies and damping ratios per mode per rotor speed (tracks) and the raw mode sets."""
        tracks = [{"name": t.name, "description": t.description,
                   "natural_frequency_hz": [_finite(x) for x in t.natural_frequency_hz],
                   "damping_ratio": [_finite(x) for x in t.damping_ratio], "names": t.names} for t in self.tracks]
        return {"schema": SCHEMA, "backend": self.backend, "case": self.case, "n_azimuth": self.n_azimuth,
                "rotor_speed_rpm": self.rpms, "wall_time_s": self.wall_time_s, "metadata": self.metadata,
                "modes_by_name": [{"name": n.name, "description": n.description,
                                   "natural_frequency_hz": [_finite(x) for x in n.natural_frequency_hz],
                                   "damping_ratio": [_finite(x) for x in n.damping_ratio]} for n in self.by_name()],
                "tracks": tracks,
                "points": [{"rotor_speed_rpm": r, "modes": modes_to_json(ms)} for r, ms in zip(self.rpms, self.modes,
                                                                                            strict=True)]}


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def run_campbell(backend_name: str, spec: TurbineSpec, case: Case, rpms: Sequence[float], n_azimuth: int = 36, *,
                 options: dict[str, Any] | None = None,
                 progress: Callable[[float, float], None] | None = None) -> CampbellRun:
    """Campbell diagram of ``case`` with backend ``backend_name`` at ``rpms`` (rpm), ``n_azimuth`` azimuths.

    The backend's ``campbell(spec, case, [rpm], n_azimuth, options=...)`` is called once per rotor speed (so
    that ``progress(done, total)`` can follow the points); raises :class:`KanewtError` when the backend has no
    Campbell capability.
    """
    backend = get_backend(backend_name)
    if backend.campbell is None:
        raise KanewtError(f"backend {backend_name} cannot compute a Campbell diagram (no periodic linearization); "
                          "backends that can: " + ", ".join(_capable()))
    n_azimuth = check_azimuths(n_azimuth)
    speeds = [float(r) for r in rpms]
    if not speeds:
        raise CaseError("Campbell diagram: no rotor speeds given")
    for r in speeds:
        campbell_case(case, r)   # validates the speed
    modes: list[list[CampbellMode]] = []
    walls: list[float] = []
    for i, rpm in enumerate(speeds):
        t0 = time.perf_counter()
        found = backend.campbell(spec, case, [rpm], n_azimuth, options=dict(options or {}))
        if len(found) != 1:
            raise KanewtError(f"backend {backend_name}: campbell returned {len(found)} mode sets for one rotor speed")
        modes.append(list(found[0]))
        walls.append(time.perf_counter() - t0)
        if progress is not None:
            progress(i + 1, len(speeds))
    meta = {"backend_version": backend.version(), "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "spec_name": spec.name}
    return CampbellRun(backend=backend_name, case=case.name, n_azimuth=n_azimuth, rpms=speeds, modes=modes,
                       wall_time_s=walls, metadata=meta)


def _capable() -> list[str]:
    from harness.run.registry import available_backends

    return sorted(n for n, b in available_backends().items() if b.campbell is not None) or ["none"]
