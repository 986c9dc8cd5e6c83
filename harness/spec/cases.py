"""Load cases: what to simulate on a turbine.

A case is a TOML or JSON file with exactly these keys; omitted keys take the defaults shown:

========================  =========================================================================
``name``                  string
``[wind]``                ``speed`` (m/s, 11.4), ``shear_exp`` (-, 0.0; power law about 90 m),
                          ``direction_deg`` (deg, 0; InflowWind ``PropagationDir``)
``[aero]``                ``enabled`` (true)
``[dofs]``                ElastoDyn flags ``FlapDOF1 FlapDOF2 EdgeDOF DrTrDOF GenDOF YawDOF TwFADOF1
                          TwFADOF2 TwSSDOF1 TwSSDOF2``, each true by default; GenDOF false holds the rotor
                          at its initial speed
``[initial]``             ``OoPDefl IPDefl TTDspFA TTDspSS`` (m), ``BlPitch Azimuth NacYaw`` (deg),
                          ``RotSpeed`` (rpm, 12.1); all others 0
``[control]``             ``VSContrl``: 1 = ServoDyn's simple variable-speed torque law (default),
                          0 = no generator torque
``[sim]``                 ``tmax`` (s, 100), ``dt`` (s, 0.005), ``dt_out`` (s, 0.01)
``gravity``               optional, m/s^2, 9.80665
========================  =========================================================================

Unknown keys and out-of-range values are errors naming the key. The built-in cases (``rated_steady``,
``free_decay_parked``, ``free_decay_spinning``, ``rigid_rated_aero``) are the OpenFAST reference cases
(``reference/cases/*.toml``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.errors import CaseError
from harness.paths import REFERENCE_DIR
from harness.spec.dofs import DOF_FLAGS

CASES_DIR = REFERENCE_DIR / "cases"


@dataclass
class Wind:
    speed: float = 11.4
    shear_exp: float = 0.0
    direction_deg: float = 0.0


@dataclass
class Initial:
    OoPDefl: float = 0.0
    IPDefl: float = 0.0
    TTDspFA: float = 0.0
    TTDspSS: float = 0.0
    BlPitch: float = 0.0
    Azimuth: float = 0.0
    NacYaw: float = 0.0
    RotSpeed: float = 12.1


@dataclass
class Sim:
    tmax: float = 100.0
    dt: float = 0.005
    dt_out: float = 0.01


@dataclass
class Case:
    name: str
    wind: Wind = field(default_factory=Wind)
    aero_enabled: bool = True
    dofs: dict[str, bool] = field(default_factory=lambda: dict.fromkeys(DOF_FLAGS, True))
    initial: Initial = field(default_factory=Initial)
    vscontrl: int = 1
    sim: Sim = field(default_factory=Sim)
    gravity: float = 9.80665

    def to_dict(self) -> dict[str, Any]:
        """The case in file form (all keys explicit)."""
        return {"name": self.name, "wind": dataclasses.asdict(self.wind),
                "aero": {"enabled": self.aero_enabled}, "dofs": dict(self.dofs),
                "initial": dataclasses.asdict(self.initial),
                "control": {"VSContrl": self.vscontrl}, "sim": dataclasses.asdict(self.sim),
                "gravity": self.gravity}

    def with_sim(self, **changes: float) -> Case:
        """A copy with some ``[sim]`` values changed (e.g. a shorter ``tmax`` for CI)."""
        return dataclasses.replace(self, sim=dataclasses.replace(self.sim, **changes))

    @property
    def n_steps(self) -> int:
        return int(round(self.sim.tmax / self.sim.dt))


# (key, low, high) inclusive ranges; a range check names the key.
_RANGES = {
    "wind.speed": (0.0, 80.0), "wind.shear_exp": (-1.0, 2.0), "wind.direction_deg": (-360.0, 360.0),
    "initial.OoPDefl": (-20.0, 20.0), "initial.IPDefl": (-20.0, 20.0), "initial.TTDspFA": (-10.0, 10.0),
    "initial.TTDspSS": (-10.0, 10.0), "initial.BlPitch": (-30.0, 95.0), "initial.Azimuth": (-360.0, 360.0),
    "initial.NacYaw": (-180.0, 180.0), "initial.RotSpeed": (0.0, 30.0), "sim.tmax": (1e-9, 1e5),
    "sim.dt": (1e-6, 0.1), "sim.dt_out": (1e-6, 100.0), "gravity": (0.0, 30.0),
}


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise CaseError(f"{where}: '{key}' must be a finite number, found {value!r}")
    lo, hi = _RANGES[key]
    if not lo <= value <= hi:
        raise CaseError(f"{where}: '{key}' = {value!r} is out of range [{lo}, {hi}]")
    return float(value)


def _table(where: str, doc: dict[str, Any], key: str, allowed: tuple[str, ...]) -> dict[str, Any]:
    raw = doc.get(key, {})
    if not isinstance(raw, dict):
        raise CaseError(f"{where}: '{key}' must be a table, found {raw!r}")
    unknown = sorted(set(raw) - set(allowed))
    if unknown:
        raise CaseError(f"{where}: unknown key(s) {', '.join(f'{key}.{u}' for u in unknown)}; "
                        f"allowed: {', '.join(allowed)}")
    return raw


def case_from_dict(doc: dict[str, Any], where: str = "case") -> Case:
    """Build and check a case from its file form."""
    if not isinstance(doc, dict):
        raise CaseError(f"{where}: a case must be a table/object")
    top = ("name", "wind", "aero", "dofs", "initial", "control", "sim", "gravity")
    unknown = sorted(set(doc) - set(top))
    if unknown:
        raise CaseError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(top)}")
    name = doc.get("name")
    if not isinstance(name, str) or not name:
        raise CaseError(f"{where}: 'name' must be a non-empty string, found {name!r}")
    w = _table(where, doc, "wind", ("speed", "shear_exp", "direction_deg"))
    wind = Wind(**{k: _number(where, f"wind.{k}", v) for k, v in w.items()})
    a = _table(where, doc, "aero", ("enabled",))
    aero = a.get("enabled", True)
    if not isinstance(aero, bool):
        raise CaseError(f"{where}: 'aero.enabled' must be true or false, found {aero!r}")
    d = _table(where, doc, "dofs", DOF_FLAGS)
    dofs = dict.fromkeys(DOF_FLAGS, True)
    for k, v in d.items():
        if not isinstance(v, bool):
            raise CaseError(f"{where}: 'dofs.{k}' must be true or false, found {v!r}")
        dofs[k] = v
    i = _table(where, doc, "initial", tuple(f.name for f in dataclasses.fields(Initial)))
    initial = Initial(**{k: _number(where, f"initial.{k}", v) for k, v in i.items()})
    c = _table(where, doc, "control", ("VSContrl",))
    vs = c.get("VSContrl", 1)
    if isinstance(vs, bool) or vs not in (0, 1):
        raise CaseError(f"{where}: 'control.VSContrl' must be 0 or 1, found {vs!r}")
    s = _table(where, doc, "sim", ("tmax", "dt", "dt_out"))
    sim = Sim(**{k: _number(where, f"sim.{k}", v) for k, v in s.items()})
    ratio = sim.dt_out / sim.dt
    if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
        raise CaseError(f"{where}: 'sim.dt_out' ({sim.dt_out}) must be a positive multiple of "
                        f"'sim.dt' ({sim.dt})")
    steps = sim.tmax / sim.dt
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise CaseError(f"{where}: 'sim.tmax' ({sim.tmax}) must be a multiple of 'sim.dt' ({sim.dt})")
    gravity = _number(where, "gravity", doc.get("gravity", 9.80665))
    return Case(name=name, wind=wind, aero_enabled=aero, dofs=dofs, initial=initial, vscontrl=int(vs),
                sim=sim, gravity=gravity)


def read_case(path: str | Path) -> Case:
    """Read a ``.toml`` or ``.json`` case file."""
    path = Path(path)
    if not path.is_file():
        raise CaseError(f"{path}: case file not found")
    text = path.read_text()
    try:
        if path.suffix.lower() == ".json":
            doc = json.loads(text)
        elif path.suffix.lower() == ".toml":
            doc = tomllib.loads(text)
        else:
            raise CaseError(f"{path}: a case file must end in .toml or .json")
    except json.JSONDecodeError as exc:
        raise CaseError(f"{path}:{exc.lineno}: not valid JSON: {exc.msg}") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: not valid TOML: {exc}") from None
    return case_from_dict(doc, str(path))


def builtin_case_names() -> list[str]:
    return sorted(p.stem for p in CASES_DIR.glob("*.toml"))


def get_case(name_or_path: str | Path) -> Case:
    """A built-in case by name, or a case file by path."""
    key = str(name_or_path)
    builtin = CASES_DIR / f"{key}.toml"
    if builtin.is_file() and not Path(key).suffix:
        return read_case(builtin)
    if Path(key).suffix.lower() in (".toml", ".json"):
        return read_case(key)
    raise CaseError(f"unknown case '{key}': not a built-in case ({', '.join(builtin_case_names())}) "
                    "and not a .toml/.json file")


def case_from_deck(deck_case: Any) -> Case:
    """The case an OpenFAST deck describes (see :class:`harness.deck.reader.DeckCase`)."""
    doc = {"name": Path(deck_case.sources.get("fst", "deck")).stem, "wind": deck_case.wind,
           "aero": {"enabled": deck_case.aero_enabled}, "dofs": deck_case.dofs, "initial": deck_case.initial,
           "control": {"VSContrl": deck_case.vscontrl},
           "sim": {"tmax": deck_case.tmax, "dt": deck_case.dt, "dt_out": deck_case.dt_out},
           "gravity": deck_case.gravity}
    return case_from_dict(doc, deck_case.sources.get("fst", "deck"))
