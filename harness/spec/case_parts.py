"""The ``[wind]``, ``[control]`` and ``[outputs]`` tables of a case (see :mod:`harness.spec.cases` for the
schema): their dataclasses, their checks (errors name the key) and their file form.

Paths in a case file are relative to the case file's folder; a :class:`Wind` or :class:`Control` keeps the
resolved absolute path (compared, used by the backends) and the path as written (not compared, written
back by ``to_dict``).
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.errors import CaseError
from harness.spec.model import TurbineSpec

WIND_TYPES = ("steady", "uniform", "turbsim")
#: The keys of ``[wind]`` each wind type uses (``type`` aside).
WIND_KEYS: dict[str, tuple[str, ...]] = {
    "steady": ("speed", "shear_exp", "direction_deg", "ref_height"),
    "uniform": ("file", "direction_deg", "ref_height", "ref_length"),
    "turbsim": ("file", "direction_deg"),
}
VSCONTRL_VALUES = (0, 1, 5)
PCMODE_VALUES = (0, 5)
ROSCO = "rosco"
#: ``[control]`` keys of the Bladed-DLL interface (only with ``VSContrl = 5`` or ``PCMode = 5``).
DLL_KEYS = ("dll", "dll_input", "dll_proc", "dll_dt", "dll_ramp", "bp_cutoff", "nac_yaw_north", "individual_pitch")
MAX_OUT_NODES = 9  # AeroDyn NBlOuts, NTwOuts (AeroDyn.f90, ValidateInputData)
_CHANNEL = re.compile(r"^[A-Za-z0-9_\-]+$")
_BLADE_NODE_CHANNEL = re.compile(r"^B[1-9]N([1-9])", re.IGNORECASE)
_TOWER_NODE_CHANNEL = re.compile(r"^TwN([1-9])", re.IGNORECASE)
_PROC_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

#: Inclusive ranges of the numbers of these tables; a range check names the key.
RANGES = {
    "wind.speed": (0.0, 80.0), "wind.shear_exp": (-1.0, 2.0), "wind.direction_deg": (-360.0, 360.0),
    "wind.ref_height": (1e-3, 1000.0), "wind.ref_length": (1e-3, 1e4),
    "control.dll_dt": (1e-6, 10.0), "control.bp_cutoff": (1e-6, 1e6), "control.nac_yaw_north": (-360.0, 360.0),
}


def number(where: str, key: str, value: Any, ranges: dict[str, tuple[float, float]] = RANGES) -> float:
    """``value`` as a float, finite and within ``ranges[key]``; the error names ``key``."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise CaseError(f"{where}: '{key}' must be a finite number, found {value!r}")
    lo, hi = ranges[key]
    if not lo <= value <= hi:
        raise CaseError(f"{where}: '{key}' = {value!r} is out of range [{lo}, {hi}]")
    return float(value)


def flag(where: str, key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise CaseError(f"{where}: '{key}' must be true or false, found {value!r}")
    return value


def existing_file(where: str, key: str, value: Any, base_dir: Path, what: str) -> Path:
    """The file named by ``value`` (relative to ``base_dir``), resolved; it must exist."""
    if not isinstance(value, str) or not value.strip():
        raise CaseError(f"{where}: '{key}' must be a file name ({what}), found {value!r}")
    path = Path(value)
    path = Path(os.path.abspath(path if path.is_absolute() else base_dir / path))
    if not path.is_file():
        raise CaseError(f"{where}: '{key}' = {value!r}: {what} not found at {path}")
    return path


def written_path(path: Path | None, written: dict[str, str], key: str) -> str | None:
    """The path in file form: as the case file wrote it, else absolute."""
    return None if path is None else written.get(key, str(path))


# ----------------------------------------------------------------------------------------------------- wind
@dataclass
class Wind:
    """``[wind]``: InflowWind's wind (``WindType`` 1 steady, 2 uniform file, 3 TurbSim full field).

    ``speed`` is None for the file types (the file gives the wind); ``path`` is the resolved wind file;
    ``ref_height`` None means the turbine's hub height (:meth:`reference_height`).
    """

    speed: float | None = 11.4
    shear_exp: float = 0.0
    direction_deg: float = 0.0
    type: str = "steady"
    ref_height: float | None = None
    ref_length: float | None = None
    path: Path | None = None
    written: dict[str, str] = field(default_factory=dict, compare=False, repr=False)

    @property
    def inflowwind_type(self) -> int:
        """InflowWind's ``WindType``."""
        return WIND_TYPES.index(self.type) + 1

    def reference_height(self, spec: TurbineSpec) -> float | None:
        """InflowWind's ``RefHt`` (steady) or ``RefHt_Uni`` (uniform) in m: ``ref_height``, by default the hub
        height (ElastoDyn's ``HubHt``, :attr:`TurbineSpec.hub_height`). None for a TurbSim file, whose
        reference height is the file's own (InflowWind_Subs.f90 reads ``RefHt`` for ``WindType = 1`` only).
        """
        if self.type == "turbsim":
            return None
        return spec.hub_height if self.ref_height is None else self.ref_height

    def to_dict(self) -> dict[str, Any]:
        values = {"speed": self.speed, "shear_exp": self.shear_exp, "direction_deg": self.direction_deg,
                  "ref_height": self.ref_height, "ref_length": self.ref_length,
                  "file": written_path(self.path, self.written, "file")}
        return {"type": self.type, **{k: values[k] for k in WIND_KEYS[self.type]}}


def wind_from_table(where: str, raw: dict[str, Any], base_dir: Path) -> Wind:
    """Check ``[wind]`` (see the schema in :mod:`harness.spec.cases`)."""
    kind = raw.get("type", "steady")
    if kind not in WIND_TYPES:
        raise CaseError(f"{where}: 'wind.type' must be one of {', '.join(WIND_TYPES)}, found {kind!r}")
    allowed = WIND_KEYS[kind]
    wrong = sorted(set(raw) - {"type", *allowed})
    if wrong:
        raise CaseError(f"{where}: {', '.join(f'wind.{k}' for k in wrong)} not used with wind.type = {kind!r} "
                        f"(it takes {', '.join(allowed)}); the file gives the mean wind speed and shear")
    nums = {k: None if raw[k] is None and k in ("ref_height", "ref_length") else number(where, f"wind.{k}", raw[k])
            for k in ("speed", "shear_exp", "direction_deg", "ref_height", "ref_length") if k in raw}
    wind = Wind(type=kind, speed=nums.get("speed", 11.4) if kind == "steady" else None,
                shear_exp=nums.get("shear_exp", 0.0), direction_deg=nums.get("direction_deg", 0.0),
                ref_height=nums.get("ref_height"), ref_length=nums.get("ref_length"))
    if kind != "steady":
        if "file" not in raw:
            raise CaseError(f"{where}: 'wind.file' is required with wind.type = {kind!r} (InflowWind "
                            f"{'FileName_Uni' if kind == 'uniform' else 'FileName_BTS'})")
        what = "uniform wind file" if kind == "uniform" else "TurbSim full-field file (.bts)"
        wind.path = existing_file(where, "wind.file", raw["file"], base_dir, what)
        wind.written["file"] = raw["file"]
    if kind == "uniform" and wind.ref_length is None:
        raise CaseError(f"{where}: 'wind.ref_length' is required with wind.type = 'uniform' (InflowWind RefLength, "
                        "m: the length of the linear shears)")
    return wind


# -------------------------------------------------------------------------------------------------- control
@dataclass
class Control:
    """``[control]``: ServoDyn's torque (``VSContrl``) and pitch (``PCMode``) control, and the Bladed-style DLL.

    ``dll`` is ``"rosco"`` or the resolved library path; ``dll_input`` the resolved controller input file;
    ``dll_dt`` None means the case's ``dt`` (ServoDyn ``DLL_DT = "default"``).
    """

    VSContrl: int = 1
    PCMode: int = 0
    dll: str | None = None
    dll_input: Path | None = None
    dll_proc: str = "DISCON"
    dll_dt: float | None = None
    dll_ramp: bool = False
    bp_cutoff: float = 9999.9
    nac_yaw_north: float = 0.0
    individual_pitch: bool = True
    written: dict[str, str] = field(default_factory=dict, compare=False, repr=False)

    @property
    def uses_dll(self) -> bool:
        """ServoDyn calls the Bladed-style DLL (``VSContrl = 5`` or ``PCMode = 5``)."""
        return self.VSContrl == 5 or self.PCMode == 5

    @property
    def dll_path(self) -> Path | None:
        """The library file, None for ``"rosco"`` (found at run time, harness.physics.controller.rosco) or no DLL."""
        return None if self.dll in (None, ROSCO) else Path(self.dll)

    def communication_interval(self, dt: float) -> float:
        """``DLL_DT`` in s (``dt`` when "default")."""
        return dt if self.dll_dt is None else self.dll_dt

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"VSContrl": self.VSContrl, "PCMode": self.PCMode}
        if self.uses_dll:
            dll = self.dll if self.dll == ROSCO else self.written.get("dll", str(self.dll))
            out.update({"dll": dll, "dll_input": written_path(self.dll_input, self.written, "dll_input"),
                        "dll_proc": self.dll_proc, "dll_dt": self.dll_dt, "dll_ramp": self.dll_ramp,
                        "bp_cutoff": self.bp_cutoff, "nac_yaw_north": self.nac_yaw_north,
                        "individual_pitch": self.individual_pitch})
        return out


def _mode(where: str, raw: dict[str, Any], key: str, default: int, allowed: tuple[int, ...], what: str) -> int:
    value = raw.get(key, default)
    if isinstance(value, bool) or value not in allowed:
        raise CaseError(f"{where}: 'control.{key}' must be {' or '.join(map(str, allowed))} ({what}), found {value!r}")
    return int(value)


def control_from_table(where: str, raw: dict[str, Any], base_dir: Path, dt: float) -> Control:
    """Check ``[control]`` (see the schema in :mod:`harness.spec.cases`); ``dt`` is the case's time step."""
    ctl = Control(VSContrl=_mode(where, raw, "VSContrl", 1, VSCONTRL_VALUES,
                                 "0 no generator torque, 1 simple variable-speed law, 5 Bladed-style DLL"),
                  PCMode=_mode(where, raw, "PCMode", 0, PCMODE_VALUES, "0 pitch held, 5 Bladed-style DLL"))
    given = [k for k in DLL_KEYS if k in raw]
    if not ctl.uses_dll:
        if given:
            raise CaseError(f"{where}: {', '.join(f'control.{k}' for k in given)} only used with VSContrl = 5 or "
                            "PCMode = 5 (the Bladed-style DLL)")
        return ctl
    for key, what in (("dll", 'the controller library, a path or "rosco"'), ("dll_input", "its input file")):
        if key not in raw:
            raise CaseError(f"{where}: 'control.{key}' ({what}) is required with VSContrl = 5 or PCMode = 5")
    if raw["dll"] == ROSCO:
        ctl.dll = ROSCO
    else:
        ctl.dll = str(existing_file(where, "control.dll", raw["dll"], base_dir, "controller library"))
        ctl.written["dll"] = raw["dll"]
    ctl.dll_input = existing_file(where, "control.dll_input", raw["dll_input"], base_dir, "controller input file")
    ctl.written["dll_input"] = raw["dll_input"]
    proc = raw.get("dll_proc", "DISCON")
    if not isinstance(proc, str) or not _PROC_NAME.match(proc):
        raise CaseError(f"{where}: 'control.dll_proc' must be a C procedure name (ServoDyn DLL_ProcName), "
                        f"found {proc!r}")
    ctl.dll_proc = proc
    if raw.get("dll_dt") is not None:
        ctl.dll_dt = number(where, "control.dll_dt", raw["dll_dt"])
        ratio = ctl.dll_dt / dt
        if abs(ratio - round(ratio)) > 1e-6 * max(1.0, ratio) or round(ratio) < 1:
            raise CaseError(f"{where}: 'control.dll_dt' ({ctl.dll_dt}) must be an integer multiple of 'sim.dt' "
                            f"({dt}) (ServoDyn, BladedInterface_Init)")
    for key in ("dll_ramp", "individual_pitch"):
        if key in raw:
            setattr(ctl, key, flag(where, f"control.{key}", raw[key]))
    for key in ("bp_cutoff", "nac_yaw_north"):
        if key in raw:
            setattr(ctl, key, number(where, f"control.{key}", raw[key]))
    return ctl


# -------------------------------------------------------------------------------------------------- outputs
@dataclass
class Outputs:
    """``[outputs]``: AeroDyn's output nodes (``BlOutNd``, ``TwOutNd``, 1-based) and extra OutList channels."""

    blade_nodes: tuple[int, ...] = ()
    tower_nodes: tuple[int, ...] = ()
    channels: tuple[str, ...] = ()

    def check_turbine(self, spec: TurbineSpec, where: str = "case") -> None:
        """The blade nodes must exist on the turbine's AeroDyn blade (``1..NumBlNds``, AeroDyn.f90
        ValidateInputData). Tower nodes are AeroDyn tower nodes, which the spec does not describe."""
        n = len(spec.aero_blade.BlSpn)
        bad = [k for k in self.blade_nodes if k > n]
        if bad:
            raise CaseError(f"{where}: 'outputs.blade_nodes' must lie in 1..{n} (the AeroDyn blade nodes, NumBlNds "
                            f"of {spec.name!r}), found {bad}")

    def to_dict(self) -> dict[str, Any]:
        return {"blade_nodes": list(self.blade_nodes), "tower_nodes": list(self.tower_nodes),
                "channels": list(self.channels)}


def _nodes(where: str, key: str, value: Any) -> tuple[int, ...]:
    if not isinstance(value, list | tuple) or len(value) > MAX_OUT_NODES or any(
            isinstance(k, bool) or not isinstance(k, int) or k < 1 for k in value):
        raise CaseError(f"{where}: 'outputs.{key}' must be a list of at most {MAX_OUT_NODES} node numbers >= 1 "
                        f"(1-based), found {value!r}")
    return tuple(int(k) for k in value)


def outputs_from_table(where: str, raw: dict[str, Any]) -> Outputs:
    """Check ``[outputs]`` (see the schema in :mod:`harness.spec.cases`)."""
    out = Outputs(blade_nodes=_nodes(where, "blade_nodes", raw.get("blade_nodes", [])),
                  tower_nodes=_nodes(where, "tower_nodes", raw.get("tower_nodes", [])))
    channels = raw.get("channels", [])
    if not isinstance(channels, list | tuple) or any(not isinstance(c, str) or not _CHANNEL.match(c)
                                                     for c in channels):
        raise CaseError(f"{where}: 'outputs.channels' must be a list of OpenFAST channel names (letters, digits, "
                        f"_ and -), found {channels!r}")
    lowered = [c.lower() for c in channels]
    dup = sorted({c for c in channels if lowered.count(c.lower()) > 1})
    if dup:
        raise CaseError(f"{where}: 'outputs.channels' names {', '.join(dup)} more than once")
    for c in channels:
        for pattern, nodes, key in ((_BLADE_NODE_CHANNEL, out.blade_nodes, "blade_nodes"),
                                    (_TOWER_NODE_CHANNEL, out.tower_nodes, "tower_nodes")):
            m = pattern.match(c)
            if m and int(m.group(1)) > len(nodes):
                raise CaseError(f"{where}: 'outputs.channels' asks for {c}, output node {m.group(1)}, but "
                                f"'outputs.{key}' lists {len(nodes)} node(s)")
    out.channels = tuple(channels)
    return out
