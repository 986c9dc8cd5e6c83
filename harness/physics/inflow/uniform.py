"""Steady and uniform (hub-height time series) wind: InflowWind ``WindType = 1`` and ``2``.

Reading a uniform wind file (``InflowWind_IO.f90, IfW_UniformWind_Init``; the lines come from
``NWTC_IO.f90, ProcessComFile``/``ReadLine``)
---------------------------------------------------------------------------------------------
* Everything after the first ``!``, ``#`` or ``%`` on a line is a comment; blank lines are skipped.
* Each remaining line is one record of 8 or 9 numbers: time (s), horizontal speed V_H (m/s),
  direction theta_H (deg), vertical speed V_V (m/s), horizontal linear shear s_H (-), power-law
  exponent alpha (-), vertical linear shear s_LV (-), gust speed V_G (m/s) and, optionally, the
  upflow angle theta_V (deg).  The first record decides whether the upflow column is present.
  InflowWind reads rows list-directed (extra numbers ignored); kanewt is stricter: every row must
  have the first row's column count (8 or 9), and times must increase strictly (InflowWind only
  checks that for more than two rows).
* Directions are unwrapped: theta_H(i) is shifted by multiples of 360 deg until
  |theta_H(i) - theta_H(i-1)| < 180 deg (no interpolation across the +-180 deg jump).

Time interpolation (``IfW_FlowField.f90, UniformField_InterpLinear``, ``VelInterpCubic = False``)
----------------------------------------------------------------------------------------------
Before the first record (t < T_1) and for a single record the first record is used; at or after
the last (t >= T_N) the last record is held; in between every column (including the angles) is
interpolated linearly between T_{i-1} <= t < T_i.  The uniform field is the same at every x: no
propagation delay.

Velocity at a point (``IfW_FlowField.f90, UniformField_GetVel``), in the wind-file frame
-------------------------------------------------------------------------------------------
With the reference height H (``RefHt_Uni``) and reference length L (``RefLength``), for z > 0::

    V1  = V_H [ (z/H)^alpha + ( s_H (y cos theta_H + x sin theta_H) + s_LV (z - H) ) / L ] + V_G
    V1r = cos(theta_V) V1 - sin(theta_V) V_V,    Vz = sin(theta_V) V1 + cos(theta_V) V_V
    u   = ( V1r cos theta_H,  -V1r sin theta_H,  Vz )

and u = 0 for z <= 0 (``IfW_FlowField_GetVelAcc``).  The gust is added to the speed after the
shear terms (it is not sheared).  Steady wind (``IfW_SteadyWind_Init``) is the same field with one
record (V_H = HWindSpeed, alpha = PLexp, all else zero), H = RefHt and L = 1 m.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from harness.physics.inflow.base import FloatArray, WindField, finite_parameter
from harness.physics.inflow.errors import WindFileError

__all__ = ["UniformWindTable", "read_uniform_wind", "UniformWindField", "SteadyWindField", "UNIFORM_COLUMNS"]

#: Column names of a uniform wind file, in file order (the ninth is optional).
UNIFORM_COLUMNS = ("Time", "HWindSpeed", "WindDir", "VWindSpeed", "HLinShr", "VShr", "VLinShr", "GustSpeed",
                   "UpflowAngle")
_COMMENT_CHARS = "!#%"
_MAX_UNWRAP_TRIES = 100  # InflowWind_IO.f90, IfW_UniformWind_Init: MaxTries


@dataclass(frozen=True)
class UniformWindTable:
    """The records of a uniform wind file, SI units, angles in rad (direction already unwrapped).

    Every array has one entry per record: ``time`` (s), ``speed`` V_H (m/s), ``direction`` theta_H
    (rad), ``vertical_speed`` V_V (m/s), ``horizontal_shear`` s_H, ``power_law_exp`` alpha,
    ``linear_vertical_shear`` s_LV, ``gust`` V_G (m/s), ``upflow`` theta_V (rad; zeros when the
    file has 8 columns).  ``source`` is the file (or a label), ``lines`` the 1-based file line of
    each record, ``n_columns`` 8 or 9.
    """

    time: FloatArray
    speed: FloatArray
    direction: FloatArray
    vertical_speed: FloatArray
    horizontal_shear: FloatArray
    power_law_exp: FloatArray
    linear_vertical_shear: FloatArray
    gust: FloatArray
    upflow: FloatArray
    source: str
    lines: tuple[int, ...]
    n_columns: int

    def stacked(self) -> FloatArray:
        """(n_records, 8): V_H, theta_H, V_V, s_H, alpha, s_LV, V_G, theta_V (interpolated together)."""
        return np.column_stack([self.speed, self.direction, self.vertical_speed, self.horizontal_shear,
                                self.power_law_exp, self.linear_vertical_shear, self.gust, self.upflow])


def _parse_number(token: str) -> float:
    """A Fortran list-directed real: Python syntax plus ``D`` exponents; NaN/Inf rejected by the caller."""
    return float(token.replace("D", "E").replace("d", "e"))


def _data_rows(path: Path, text: str) -> list[tuple[int, list[str]]]:
    rows: list[tuple[int, list[str]]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        cut = min((i for i in (raw.find(c) for c in _COMMENT_CHARS) if i >= 0), default=len(raw))
        line = raw[:cut].strip()
        if not line:
            continue
        if line.startswith("@"):
            raise WindFileError(path, "include lines ('@file') are not supported in uniform wind files", lineno)
        rows.append((lineno, line.replace(",", " ").split()))
    return rows


def _row_values(path: Path, lineno: int, tokens: list[str], n_columns: int) -> list[float]:
    if len(tokens) != n_columns:
        raise WindFileError(path, f"expected {n_columns} columns ({', '.join(UNIFORM_COLUMNS[:n_columns])}) "
                                  f"like the first record, found {len(tokens)}: {' '.join(tokens)!r}", lineno)
    values = []
    for name, token in zip(UNIFORM_COLUMNS, tokens, strict=False):
        try:
            value = _parse_number(token)
        except ValueError:
            raise WindFileError(path, f"expected a number for {name}, found {token!r}", lineno) from None
        if not math.isfinite(value):
            raise WindFileError(path, f"expected a finite number for {name}, found {token!r}", lineno)
        values.append(value)
    return values


def _unwrap_directions(path: Path, direction: FloatArray, lines: tuple[int, ...]) -> FloatArray:
    """InflowWind's shift of theta_H(i) by 2 pi (at most 100 times) until |theta_H(i) - theta_H(i-1)| < pi."""
    out = direction.copy()
    for i in range(1, out.size):
        tries = 1
        while tries < _MAX_UNWRAP_TRIES:
            diff = out[i] - out[i - 1]
            if abs(diff) < math.pi:
                break
            out[i] -= math.copysign(2.0 * math.pi, diff)
            tries += 1
        else:
            raise WindFileError(path, f"expected a wind direction within {_MAX_UNWRAP_TRIES} turns of the previous "
                                      f"record's, found {math.degrees(direction[i]):g} deg", lines[i])
    return out


def read_uniform_wind(path: str | Path) -> UniformWindTable:
    """Read an InflowWind uniform wind file (``.wnd``, ``.hh``); see the module docstring.

    Raises :class:`WindFileError` ("FILE:LINE: expected ..., found ...") for a missing or empty
    file, a row with a wrong column count or a non-numeric/non-finite entry, or a time that
    does not increase.
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("latin-1")
    except OSError as exc:
        raise WindFileError(path, f"cannot read the uniform wind file: {exc.strerror or exc}") from None
    rows = _data_rows(path, text)
    if not rows:
        raise WindFileError(path, "expected at least one record (time, speed, direction, ...), found none")
    first_line, first_tokens = rows[0]
    n_columns = len(first_tokens)
    if n_columns not in (8, 9):
        raise WindFileError(path, f"expected 8 or 9 columns ({', '.join(UNIFORM_COLUMNS)}; the last is "
                                  f"optional), found {n_columns}: {' '.join(first_tokens)!r}", first_line)
    data = np.array([_row_values(path, ln, tok, n_columns) for ln, tok in rows], dtype=np.float64)
    if n_columns == 8:
        data = np.column_stack([data, np.zeros(len(rows))])
    lines = tuple(ln for ln, _ in rows)
    time = data[:, 0]
    for i in range(1, time.size):
        if not time[i] > time[i - 1]:
            raise WindFileError(path, f"expected time > {time[i - 1]:g} s (the previous record, line "
                                      f"{lines[i - 1]}), found {time[i]:g} s: time must increase", lines[i])
    return UniformWindTable(
        time=time, speed=data[:, 1], direction=_unwrap_directions(path, np.radians(data[:, 2]), lines),
        vertical_speed=data[:, 3], horizontal_shear=data[:, 4], power_law_exp=data[:, 5],
        linear_vertical_shear=data[:, 6], gust=data[:, 7], upflow=np.radians(data[:, 8]),
        source=str(path), lines=lines, n_columns=n_columns,
    )


class UniformWindField(WindField):
    """Uniform wind from a :class:`UniformWindTable` (InflowWind ``WindType = 2``).

    ``ref_height`` is ``RefHt_Uni`` (m), ``ref_length`` is ``RefLength`` (m, > 0).
    """

    wind_type = 2

    def __init__(self, table: UniformWindTable, ref_height: float, ref_length: float,
                 propagation_dir_deg: float = 0.0, upflow_deg: float = 0.0) -> None:
        super().__init__(ref_height, propagation_dir_deg, upflow_deg)
        self.ref_length = finite_parameter("ref_length", ref_length, positive=True)
        self.table = table
        self._time = np.ascontiguousarray(table.time)
        self._columns = np.ascontiguousarray(table.stacked())

    @classmethod
    def from_file(cls, path: str | Path, ref_height: float, ref_length: float,
                  propagation_dir_deg: float = 0.0, upflow_deg: float = 0.0) -> UniformWindField:
        """Read ``path`` (:func:`read_uniform_wind`) and build the field."""
        return cls(read_uniform_wind(path), ref_height, ref_length, propagation_dir_deg, upflow_deg)

    def record_at(self, t: float) -> NDArray[np.float64]:
        """The 8 interpolated columns at time ``t`` (order of :meth:`UniformWindTable.stacked`)."""
        time, cols = self._time, self._columns
        if time.size == 1 or t < time[0]:
            return cols[0].copy()
        if t >= time[-1]:
            return cols[-1].copy()
        i = int(np.searchsorted(time, t, side="right"))  # first record with t < time[i]
        alpha = (t - time[i - 1]) / (time[i] - time[i - 1])
        return cols[i - 1] * (1.0 - alpha) + cols[i] * alpha

    def _velocity_in_wind_frame(self, t: float, positions: FloatArray) -> FloatArray:
        """``UniformField_GetVel`` (module docstring). Terms that are exactly zero for this record (no power-law
        or linear shear, no upflow) are skipped: the result is bit-identical and a steady field costs a few
        array operations per call."""
        vel_h, ang_h, vel_v, shr_h, shr_v, lin_shr_v, vel_gust, ang_v = self.record_at(t).tolist()
        x, y, z = positions[:, 0], positions[:, 1], positions[:, 2]
        if shr_v == 0.0:
            v1 = np.full(z.shape, vel_h)                       # (z/H)^0 = 1
        else:
            with np.errstate(invalid="ignore", divide="ignore"):
                v1 = (z / self.ref_height) ** shr_v
            v1[z <= 0.0] = 0.0                                 # zeroed below anyway; no NaN carried along
        if shr_h != 0.0 or lin_shr_v != 0.0:
            lin = (shr_h * (y * math.cos(ang_h) + x * math.sin(ang_h)) + lin_shr_v * (z - self.ref_height)
                   ) / self.ref_length
            v1 = vel_h * ((1.0 if shr_v == 0.0 else v1) + lin)
        elif shr_v != 0.0:
            v1 = vel_h * v1
        if vel_gust != 0.0:
            v1 = v1 + vel_gust
        cos_h, sin_h = math.cos(ang_h), math.sin(ang_h)
        out = np.empty_like(positions)
        if ang_v == 0.0:
            out[:, 0] = v1 * cos_h
            out[:, 1] = -(v1 * sin_h)
            out[:, 2] = vel_v
        else:
            cos_v, sin_v = math.cos(ang_v), math.sin(ang_v)
            v1_rot = cos_v * v1 - sin_v * vel_v
            out[:, 0] = v1_rot * cos_h
            out[:, 1] = -(v1_rot * sin_h)
            out[:, 2] = sin_v * v1 + cos_v * vel_v
        below = z <= 0.0
        if below.any():
            out[below] = 0.0
        return out

    def describe(self) -> dict[str, Any]:
        path = Path(self.table.source)
        info: dict[str, Any] = {"type": "uniform", "WindType": 2, "file": str(path)}
        if path.is_file():
            raw = path.read_bytes()
            info.update(bytes=len(raw), sha256=hashlib.sha256(raw).hexdigest())
        info.update(records=int(self._time.size), columns=self.table.n_columns,
                    time_range_s=[float(self._time[0]), float(self._time[-1])], ref_length_m=self.ref_length)
        info.update(self._frame_description())
        return info


class SteadyWindField(UniformWindField):
    """Steady power-law wind (InflowWind ``WindType = 1``): V(z) = V_hub (z / RefHt)^PLexp.

    ``speed`` (HWindSpeed, m/s, >= 0; InflowWind itself requires > 0), ``ref_height`` (RefHt, m),
    ``shear_exp`` (PLexp); zero at and below the ground.  Built as InflowWind does, as a uniform
    field with one record and L = 1 m.
    """

    wind_type = 1

    def __init__(self, speed: float, ref_height: float = 90.0, shear_exp: float = 0.0,
                 propagation_dir_deg: float = 0.0, upflow_deg: float = 0.0) -> None:
        self.speed = finite_parameter("speed", speed, non_negative=True)
        self.shear_exp = finite_parameter("shear_exp", shear_exp)
        one = np.ones(1)
        table = UniformWindTable(
            time=np.zeros(1), speed=one * self.speed, direction=np.zeros(1), vertical_speed=np.zeros(1),
            horizontal_shear=np.zeros(1), power_law_exp=one * self.shear_exp, linear_vertical_shear=np.zeros(1),
            gust=np.zeros(1), upflow=np.zeros(1), source="steady", lines=(), n_columns=8,
        )
        super().__init__(table, ref_height, 1.0, propagation_dir_deg, upflow_deg)

    def describe(self) -> dict[str, Any]:
        info: dict[str, Any] = {"type": "steady", "WindType": 1, "speed_mps": self.speed, "shear_exp": self.shear_exp}
        info.update(self._frame_description())
        return info
