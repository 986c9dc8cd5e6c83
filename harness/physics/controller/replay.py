"""Open-loop replay: drive a Bladed DLL with the measured signals of an OpenFAST output file.

The structure is not simulated: ServoDyn's inputs ``y_k`` at every glue step ``t_k = k DT`` are taken
from the recorded ElastoDyn/InflowWind channels (cubic-spline interpolated between output samples when
``DT`` is finer than the output interval), and :class:`~harness.physics.controller.coupling.LooseServoCoupling`
calls the DLL exactly as OpenFAST's loose coupling does (first call at t = 0 with ``y_0``, then at
``t_k+1`` with ``2 y_k - y_k-1``). The recorded ``y_0`` also stands for the first call's inputs (in
OpenFAST computed without aerodynamic loads), which changes only load-dependent records that ROSCO's
NREL-5MW configuration does not use. Because the loop is open, the commands differ from the recorded ones
only through the inputs' precision (the ``.out`` prints 8 significant digits; the DLL sees single
precision anyway) and the interpolation at the unrecorded steps.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from harness.errors import ChannelError
from harness.physics.controller.avrswap import ServoInputs
from harness.physics.controller.coupling import LooseServoCoupling
from harness.physics.controller.servodyn import BladedInterface
from harness.results import Result

__all__ = ["ReplayResult", "servo_inputs_from_channels", "resample_channels", "replay"]

D2R = np.pi / 180.0
RPM2RADS = np.pi / 30.0

#: ``.out`` channel -> (ServoInputs field, factor to SI); ``*`` fields are per blade (channel name + 1..3)
CHANNEL_MAP: dict[str, tuple[str, float]] = {
    "BldPitch*": ("bl_pitch", D2R),
    "GenSpeed": ("hss_spd", RPM2RADS),
    "RotSpeed": ("rot_speed", RPM2RADS),
    "RotPwr": ("rot_pwr", 1e3),
    "NacYaw": ("yaw", D2R),
    "QD_Yaw": ("yaw_rate", 1.0),
    "RootMyc*": ("root_myc", 1e3),
    "RootMxc*": ("root_mxc", 1e3),
    "YawBrTAxp": ("yaw_br_taxp", 1.0),
    "YawBrTAyp": ("yaw_br_tayp", 1.0),
    "Azimuth": ("lss_tip_pxa", D2R),
    "RotTorq": ("lss_tip_mxa", 1e3),
    "LSShftFxa": ("lss_shft_fxa", 1e3),
    "LSSTipMya": ("lss_tip_mya", 1e3),
    "LSSTipMza": ("lss_tip_mza", 1e3),
    "LSSTipMys": ("lss_tip_mys", 1e3),
    "LSSTipMzs": ("lss_tip_mzs", 1e3),
    "YawBrMyn": ("yaw_br_myn", 1e3),
    "YawBrMzn": ("yaw_br_mzn", 1e3),
}
REQUIRED = ("GenSpeed", "RotSpeed", "BldPitch1", "Azimuth", "Wind1VelX")


def servo_inputs_from_channels(row: Mapping[str, float], num_blades: int = 3) -> ServoInputs:
    """ServoDyn's inputs from one sample of OpenFAST channels (OpenFAST units), missing channels -> 0.

    Blade channels missing for blades 2..3 take blade 1's value (``BldPitch``) or 0. The hub wind is
    taken from ``Wind1VelX``/``Wind1VelY`` (InflowWind's first output point; equal to ``HubVel`` for a
    uniform field without shear, which is what the ROSCO reference cases use). ``yaw_angle = NacYaw``
    (no platform).
    """
    kw: dict[str, object] = {}
    for chan, (name, factor) in CHANNEL_MAP.items():
        if chan.endswith("*"):
            base = chan[:-1]
            if f"{base}1" not in row:
                continue
            first = row[f"{base}1"]
            fallback = first if name == "bl_pitch" else 0.0
            kw[name] = tuple(factor * row.get(f"{base}{k}", fallback) for k in range(1, num_blades + 1))
        elif chan in row:
            kw[name] = factor * row[chan]
    vx, vy = row.get("Wind1VelX", 0.0), row.get("Wind1VelY", 0.0)
    kw["yaw_angle"] = yaw = kw.get("yaw", 0.0)
    kw["wind_dir"] = wind_dir = math.atan2(vy, vx)
    kw["hor_wind_v"] = math.hypot(vx, vy)
    kw["yaw_err"] = wind_dir - yaw  # type: ignore[operator]
    return ServoInputs(**kw)  # type: ignore[arg-type]


def resample_channels(result: Result, times: np.ndarray, names: list[str]) -> dict[str, np.ndarray]:
    """The channels ``names`` at ``times``: exact at recorded times, not-a-knot cubic splines in between.

    ``Azimuth`` is unwrapped before and wrapped to [0, 360) deg after the interpolation.
    """
    out: dict[str, np.ndarray] = {}
    tr = result.time
    for name in names:
        y = np.asarray(result[name], dtype=float)
        if name == "Azimuth":
            y = np.rad2deg(np.unwrap(np.deg2rad(y)))
        v = CubicSpline(tr, y)(times)
        idx = np.searchsorted(tr, times)
        hit = (idx < tr.size) & np.isclose(tr[np.minimum(idx, tr.size - 1)], times, rtol=0.0, atol=1e-9)
        v[hit] = y[idx[hit]]
        out[name] = np.mod(v, 360.0) if name == "Azimuth" else v
    return out


@dataclass(frozen=True)
class ReplayResult:
    """Commands of an open-loop replay at every glue step ``time`` (s).

    ``bl_pitch_com`` (rad, steps x blades), ``gen_trq`` (N m), ``elec_pwr`` (W) are ServoDyn's outputs at
    each step (the ``.out`` channels ``BlPitchC1..3``, ``GenTq``, ``GenPwr``); ``hss_spd_in`` (rad/s) is the
    generator speed the DLL saw at each call time.
    """

    time: np.ndarray
    bl_pitch_com: np.ndarray
    gen_trq: np.ndarray
    elec_pwr: np.ndarray
    hss_spd_in: np.ndarray


def replay(result: Result, interface: BladedInterface, tmax: float | None = None) -> ReplayResult:
    """Replay ``result``'s measured channels through ``interface`` (its ``settings.dt`` is the glue step).

    Raises:
        ChannelError: a required channel (``GenSpeed``, ``RotSpeed``, ``BldPitch1``, ``Azimuth``,
            ``Wind1VelX``) is missing.
    """
    missing = [c for c in REQUIRED if c not in result.channels]
    if missing:
        raise ChannelError(f"replay needs the channels {', '.join(missing)}, not in the result")
    dt = interface.settings.dt
    t_end = float(result.time[-1] if tmax is None else min(tmax, result.time[-1]))
    n_steps = int(np.floor(t_end / dt + 1e-9))
    times = np.arange(n_steps + 1) * dt
    names = [c for c in result.channels if _used(c)]
    samples = resample_channels(result, times, names)
    nb = interface.settings.num_blades
    rows = [dict(zip(names, vals, strict=True)) for vals in zip(*(samples[c].tolist() for c in names), strict=True)]

    def y_at(k: int) -> ServoInputs:
        return servo_inputs_from_channels(rows[k], nb)

    cpl = LooseServoCoupling(interface)
    outs = [cpl.start(y_at(0))]
    cpl.record(y_at(0))
    seen = [y_at(0).hss_spd]
    try:
        for k in range(n_steps):
            outs.append(cpl.step())
            seen.append(cpl.last_inputs.hss_spd)
            cpl.record(y_at(k + 1))
    finally:
        cpl.close()
    return ReplayResult(times, np.array([o.bl_pitch_com for o in outs]),
                        np.array([np.nan if o.gen_trq is None else o.gen_trq for o in outs]),
                        np.array([np.nan if o.elec_pwr is None else o.elec_pwr for o in outs]), np.array(seen))


def _used(channel: str) -> bool:
    if channel in ("Wind1VelX", "Wind1VelY"):
        return True
    return any(channel == c or (c.endswith("*") and channel[:-1] == c[:-1] and channel[-1] in "123")
               for c in CHANNEL_MAP)
