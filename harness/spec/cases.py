"""Load cases: what to simulate on a turbine.

A case is a TOML or JSON file with exactly these keys; omitted keys take the defaults shown. Paths are
relative to the case file's folder (a case read from a file records them resolved; ``to_dict`` writes them
back as the file gave them, ``to_dict(resolved=True)`` absolute).

=============  ==========================================================================================
``name``       string
``[wind]``     ``type``: ``"steady"`` (default; InflowWind ``WindType = 1``), ``"uniform"`` (an InflowWind
               uniform wind file, ``WindType = 2``) or ``"turbsim"`` (a TurbSim ``.bts`` full-field file,
               ``WindType = 3``).
               steady: ``speed`` (m/s, 11.4; ``HWindSpeed``), ``shear_exp`` (-, 0.0; ``PLExp``),
               ``ref_height`` (m; ``RefHt``, the power law's reference height).
               uniform: ``file`` (required, must exist; ``FileName_Uni``), ``ref_height`` (m; ``RefHt_Uni``),
               ``ref_length`` (m, required; ``RefLength``, the length of the linear shears).
               turbsim: ``file`` (required, must exist; ``FileName_BTS``).
               all: ``direction_deg`` (deg, 0; ``PropagationDir``).
               ``ref_height`` defaults to the turbine's hub height (ElastoDyn's ``HubHt``, see
               ``Wind.reference_height``). A file gives its own mean speed and shear, so ``speed`` and
               ``shear_exp`` with a file (and ``ref_height`` with a TurbSim file, whose reference height is
               the file's) are errors naming the key.
``[aero]``     ``enabled`` (true)
``[dofs]``     ElastoDyn flags ``FlapDOF1 FlapDOF2 EdgeDOF DrTrDOF GenDOF YawDOF TwFADOF1 TwFADOF2
               TwSSDOF1 TwSSDOF2``, each true by default; GenDOF false holds the rotor at its initial speed
``[initial]``  ``OoPDefl IPDefl TTDspFA TTDspSS`` (m), ``BlPitch Azimuth NacYaw`` (deg), ``RotSpeed`` (rpm,
               12.1); all others 0
``[control]``  ``VSContrl``: 1 = ServoDyn's simple variable-speed torque law (default), 0 = no generator
               torque, 5 = the Bladed-style DLL's torque demand. ``PCMode``: 0 = pitch held at
               ``initial.BlPitch`` (default), 5 = the DLL's pitch demand. Every combination is accepted
               (ServoDyn handles each: ServoDyn.f90, Torque_CalcOutput and Pitch_CalcOutput).
               With VSContrl = 5 or PCMode = 5 (only then; otherwise these keys are errors):
               ``dll`` (required): the library, a path or ``"rosco"`` for ``libdiscon.so`` of the ``rosco``
               package (ServoDyn ``DLL_FileName``); ``dll_input`` (required, must exist; ``DLL_InFile``);
               ``dll_proc`` ("DISCON"; ``DLL_ProcName``); ``dll_dt`` (s, the case's ``dt``; ``DLL_DT``,
               an integer multiple of ``dt``); ``dll_ramp`` (false; ``DLL_Ramp``); ``bp_cutoff`` (Hz,
               9999.9, i.e. no filter; ``BPCutoff``); ``nac_yaw_north`` (deg, 0; ``NacYaw_North``);
               ``individual_pitch`` (true; ``Ptch_Cntrl = 1``: the three demands, records 42-44, are
               used, as in ROSCO's NREL-5MW ServoDyn file; false: record 45 for all blades).
``[outputs]``  ``blade_nodes`` (AeroDyn ``BlOutNd``: up to 9 node numbers, 1-based, for the
               ``B1N1..`` channels), ``tower_nodes`` (``TwOutNd``, up to 9), ``channels`` (OpenFAST
               channel names requested in addition to kanewt's standard set,
               :func:`harness.deck.channels.standard_outlist`; AeroDyn node channels must name listed
               nodes). Default when absent: no node outputs and no extra channels. The built-in NREL 5MW
               cases list ``blade_nodes = [3, 5, 7, 9, 11, 13, 15, 17, 18]``, the nodes the OpenFAST
               references output (``B1N1`` .. ``B1N9``).
``[sim]``      ``tmax`` (s, 100), ``dt`` (s, 0.005), ``dt_out`` (s, 0.01)
``gravity``    optional, m/s^2, 9.80665
=============  ==========================================================================================

Unknown keys and out-of-range values are errors naming the key. The built-in cases (``rated_steady``,
``free_decay_parked``, ``free_decay_spinning``, ``rigid_rated_aero``) are the OpenFAST reference cases
(``reference/cases/*.toml``).
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.errors import CaseError
from harness.paths import REFERENCE_DIR
from harness.spec.case_parts import (
    Control,
    Outputs,
    Wind,
    control_from_table,
    number,
    outputs_from_table,
    wind_from_table,
)
from harness.spec.dofs import DOF_FLAGS

CASES_DIR = REFERENCE_DIR / "cases"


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
    control: Control = field(default_factory=Control)
    sim: Sim = field(default_factory=Sim)
    gravity: float = 9.80665
    outputs: Outputs = field(default_factory=Outputs)
    #: The folder relative paths were resolved against (the case file's), None when built in memory.
    base_dir: Path | None = field(default=None, compare=False, repr=False)

    @property
    def vscontrl(self) -> int:
        """ServoDyn's ``VSContrl`` (``control.VSContrl``)."""
        return self.control.VSContrl

    def to_dict(self, resolved: bool = False) -> dict[str, Any]:
        """The case in file form, every key explicit; paths as the case file gave them, or absolute with
        ``resolved`` (a form that reads back to the same case from any folder)."""
        wind, control = self.wind, self.control
        if resolved:
            wind = dataclasses.replace(wind, written={})
            control = dataclasses.replace(control, written={})
        return {"name": self.name, "wind": wind.to_dict(), "aero": {"enabled": self.aero_enabled},
                "dofs": dict(self.dofs), "initial": dataclasses.asdict(self.initial),
                "control": control.to_dict(), "sim": dataclasses.asdict(self.sim), "gravity": self.gravity,
                "outputs": self.outputs.to_dict()}

    def with_sim(self, **changes: float) -> Case:
        """A copy with some ``[sim]`` values changed (e.g. a shorter ``tmax`` for CI)."""
        return dataclasses.replace(self, sim=dataclasses.replace(self.sim, **changes))

    @property
    def n_steps(self) -> int:
        return int(round(self.sim.tmax / self.sim.dt))

    @property
    def output_every(self) -> int:
        """Time steps per output sample: ``DT_Out / DT``."""
        return int(round(self.sim.dt_out / self.sim.dt))


# (key, low, high) inclusive ranges; a range check names the key.
_RANGES = {
    "initial.OoPDefl": (-20.0, 20.0), "initial.IPDefl": (-20.0, 20.0), "initial.TTDspFA": (-10.0, 10.0),
    "initial.TTDspSS": (-10.0, 10.0), "initial.BlPitch": (-30.0, 95.0), "initial.Azimuth": (-360.0, 360.0),
    "initial.NacYaw": (-180.0, 180.0), "initial.RotSpeed": (0.0, 30.0), "sim.tmax": (1e-9, 1e5),
    "sim.dt": (1e-6, 0.1), "sim.dt_out": (1e-6, 100.0), "gravity": (0.0, 30.0),
}
_TOP = ("name", "wind", "aero", "dofs", "initial", "control", "sim", "gravity", "outputs")
_TABLES = {"wind": ("type", "speed", "shear_exp", "direction_deg", "ref_height", "ref_length", "file"),
           "control": ("VSContrl", "PCMode", "dll", "dll_input", "dll_proc", "dll_dt", "dll_ramp", "bp_cutoff",
                       "nac_yaw_north", "individual_pitch"),
           "outputs": ("blade_nodes", "tower_nodes", "channels")}


def _table(where: str, doc: dict[str, Any], key: str, allowed: tuple[str, ...]) -> dict[str, Any]:
    raw = doc.get(key, {})
    if not isinstance(raw, dict):
        raise CaseError(f"{where}: '{key}' must be a table, found {raw!r}")
    unknown = sorted(set(raw) - set(allowed))
    if unknown:
        raise CaseError(f"{where}: unknown key(s) {', '.join(f'{key}.{u}' for u in unknown)}; "
                        f"allowed: {', '.join(allowed)}")
    return raw


def _sim(where: str, doc: dict[str, Any]) -> Sim:
    s = _table(where, doc, "sim", ("tmax", "dt", "dt_out"))
    sim = Sim(**{k: number(where, f"sim.{k}", v, _RANGES) for k, v in s.items()})
    ratio = sim.dt_out / sim.dt
    if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
        raise CaseError(f"{where}: 'sim.dt_out' ({sim.dt_out}) must be a positive multiple of "
                        f"'sim.dt' ({sim.dt})")
    steps = sim.tmax / sim.dt
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise CaseError(f"{where}: 'sim.tmax' ({sim.tmax}) must be a multiple of 'sim.dt' ({sim.dt})")
    return sim


def case_from_dict(doc: dict[str, Any], where: str = "case", base_dir: str | Path | None = None) -> Case:
    """Build and check a case from its file form; relative paths are taken relative to ``base_dir``
    (the case file's folder; the current folder when None)."""
    if not isinstance(doc, dict):
        raise CaseError(f"{where}: a case must be a table/object")
    unknown = sorted(set(doc) - set(_TOP))
    if unknown:
        raise CaseError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_TOP)}")
    name = doc.get("name")
    if not isinstance(name, str) or not name:
        raise CaseError(f"{where}: 'name' must be a non-empty string, found {name!r}")
    base = Path.cwd() if base_dir is None else Path(base_dir)
    wind = wind_from_table(where, _table(where, doc, "wind", _TABLES["wind"]), base)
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
    initial = Initial(**{k: number(where, f"initial.{k}", v, _RANGES) for k, v in i.items()})
    sim = _sim(where, doc)
    control = control_from_table(where, _table(where, doc, "control", _TABLES["control"]), base, sim.dt)
    outputs = outputs_from_table(where, _table(where, doc, "outputs", _TABLES["outputs"]))
    gravity = number(where, "gravity", doc.get("gravity", 9.80665), _RANGES)
    return Case(name=name, wind=wind, aero_enabled=aero, dofs=dofs, initial=initial, control=control, sim=sim,
                gravity=gravity, outputs=outputs, base_dir=None if base_dir is None else base)


def read_case(path: str | Path) -> Case:
    """Read a ``.toml`` or ``.json`` case file (paths in it are relative to its folder)."""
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
    return case_from_dict(doc, str(path), path.resolve().parent)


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
    """The case an OpenFAST deck describes (see :class:`harness.deck.reader.DeckCase`); its file paths are
    absolute (resolved as OpenFAST resolves them, relative to the module file naming them)."""
    fst = deck_case.sources.get("fst", "deck")
    doc = {"name": Path(fst).stem, "wind": deck_case.wind, "aero": {"enabled": deck_case.aero_enabled},
           "dofs": deck_case.dofs, "initial": deck_case.initial, "control": deck_case.control,
           "sim": {"tmax": deck_case.tmax, "dt": deck_case.dt, "dt_out": deck_case.dt_out},
           "gravity": deck_case.gravity, "outputs": deck_case.outputs}
    return case_from_dict(doc, fst, Path(fst).resolve().parent)


__all__ = ["CASES_DIR", "DOF_FLAGS", "Case", "Control", "Initial", "Outputs", "Sim", "Wind", "builtin_case_names",
           "case_from_deck", "case_from_dict", "get_case", "read_case"]
