"""InflowWind's uniform and steady fields (``WindType`` 1 and 2) at many points in one compiled call (numba): the
equations of :meth:`harness.physics.inflow.uniform.UniformWindField._velocity_in_wind_frame` (InflowWind
``IfW_UniformWind.f90`` ``UniformField_GetVel``) inside the wind-box rotation of
:meth:`harness.physics.inflow.base.WindField.velocity`, for backends that evaluate the wind at every node of
every step (kane_native's compiled loop, issue 16).

With the record ``(V, delta, V_z, shr_h, shr_v, lin_v, V_gust, gamma)`` interpolated at ``t``
(:meth:`UniformWindField.record_at`) and a point ``(x, y, z)`` in the wind frame: ``V_h = V ((z/H)^shr_v +
(shr_h (y cos delta + x sin delta) + lin_v (z - H))/L) + V_gust``, the velocity ``(V_h' cos delta, -V_h' sin
delta, sin(gamma) V_h + cos(gamma) V_z)`` with ``V_h' = cos(gamma) V_h - sin(gamma) V_z``; zero at or below the
ground. Terms that vanish for the record are skipped exactly as the numpy code skips them, so both give the
same numbers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from harness.physics.inflow.base import WindField
from harness.physics.inflow.uniform import UniformWindField

__all__ = ["uniform_constants", "uniform_velocity"]


def uniform_constants(field: WindField) -> tuple[float, float, bool, np.ndarray, np.ndarray] | None:
    """``(ref_height, ref_length, rotate, to_wind, ref_position)`` of a uniform or steady ``field`` for
    :func:`uniform_velocity`, or None for any other field (TurbSim: evaluate it through its own method)."""
    if not isinstance(field, UniformWindField):
        return None
    return (float(field.ref_height), float(field.ref_length), bool(field._rotate),
            np.ascontiguousarray(field._to_wind, dtype=float), np.ascontiguousarray(field.ref_position, dtype=float))


@njit(cache=True)
def _point(rec, ref_height, ref_length, x, y, z, out):
    """The velocity of the record ``rec`` (8,) at the wind-frame point ``(x, y, z)`` into ``out`` (3,)."""
    vel_h, ang_h, vel_v, shr_h, shr_v, lin_shr_v, vel_gust, ang_v = rec[0], rec[1], rec[2], rec[3], rec[4], \
        rec[5], rec[6], rec[7]
    if z <= 0.0:
        out[0] = out[1] = out[2] = 0.0
        return
    v1 = vel_h if shr_v == 0.0 else (z / ref_height) ** shr_v
    if shr_h != 0.0 or lin_shr_v != 0.0:
        lin = (shr_h * (y * math.cos(ang_h) + x * math.sin(ang_h)) + lin_shr_v * (z - ref_height)) / ref_length
        v1 = vel_h * ((1.0 if shr_v == 0.0 else v1) + lin)
    elif shr_v != 0.0:
        v1 = vel_h * v1
    if vel_gust != 0.0:
        v1 = v1 + vel_gust
    cos_h, sin_h = math.cos(ang_h), math.sin(ang_h)
    if ang_v == 0.0:
        out[0] = v1 * cos_h
        out[1] = -(v1 * sin_h)
        out[2] = vel_v
    else:
        cos_v, sin_v = math.cos(ang_v), math.sin(ang_v)
        v1_rot = cos_v * v1 - sin_v * vel_v
        out[0] = v1_rot * cos_h
        out[1] = -(v1_rot * sin_h)
        out[2] = sin_v * v1 + cos_v * vel_v


@njit(cache=True)
def uniform_velocity(rec, ref_height, ref_length, rotate, to_wind, ref_pos, positions, out):
    """Wind velocity (m/s, inertial) at ``positions`` (B, N, 3) (m, inertial) into ``out`` (B, N, 3) for the record
    ``rec`` (8,) at the time (module docstring); ``to_wind`` the wind-box rotation about ``ref_pos``."""
    v = np.empty(3)
    p = np.empty(3)
    for k in range(positions.shape[0]):
        for j in range(positions.shape[1]):
            for x in range(3):
                p[x] = positions[k, j, x]
            if rotate:
                d0, d1, d2 = p[0] - ref_pos[0], p[1] - ref_pos[1], p[2] - ref_pos[2]
                for x in range(3):
                    p[x] = d0 * to_wind[x, 0] + d1 * to_wind[x, 1] + d2 * to_wind[x, 2] + ref_pos[x]
            _point(rec, ref_height, ref_length, p[0], p[1], p[2], v)
            if rotate:
                for x in range(3):
                    out[k, j, x] = v[0] * to_wind[0, x] + v[1] * to_wind[1, x] + v[2] * to_wind[2, x]
            else:
                for x in range(3):
                    out[k, j, x] = v[x]
