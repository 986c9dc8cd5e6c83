"""Compiled point loop of the full-field (Grid3D) wind: InflowWind v5 ``IfW_FlowField.f90``.

One call evaluates all points at one time, exactly as ``IfW_FlowField_GetVelAcc`` loops over
points with ``Grid3DField_GetCell`` (its ``GetBoundsT``, ``GetBoundsZ``, ``GetBoundsY`` and
``GetCellInTower`` without extrapolation) and ``Grid3DField_GetVelLinear``.  The formulas are
documented in :mod:`harness.physics.inflow.turbsim`.  Indices are kept 1-based inside the kernel,
as in the Fortran, and shifted by one only when the arrays are read.

Status returned with the index of the first offending point (InflowWind aborts the whole call):
0 success, 1 time outside the file (``GetBoundsT``), 2 below the grid with no tower points,
3 above the grid, 4 beside the grid (``GetBoundsY``), 5 non-finite position.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: ``IfW_FlowField.f90``: tolerance (fraction of a cell) for a point on the edge of the grid.
GRID_TOL = 1.0e-3
STATUS_OK, STATUS_TIME, STATUS_BELOW, STATUS_ABOVE, STATUS_BESIDE, STATUS_NONFINITE = 0, 1, 2, 3, 4, 5
_INDEX_LIMIT = 1.0e9  # larger grid coordinates are outside any file (and would overflow an integer)


@njit(cache=True, inline="always")
def _fortran_modulo(a: float, p: float) -> float:
    """Fortran ``MODULO`` for reals (result has the sign of ``p``)."""
    r = np.fmod(a, p)
    if r != 0.0 and (r < 0.0) != (p < 0.0):
        r += p
    return r


@njit(cache=True)
def _time_bounds(t_grid: float, n_steps: int, periodic: bool) -> tuple[int, int, float, bool]:
    """``GetBoundsT`` after the shift: (it_lo, it_hi, xi_t, ok), 1-based indices, xi_t in [-1, 1]."""
    if periodic:
        t_grid = _fortran_modulo(t_grid, float(n_steps))
        t_grid = _fortran_modulo(t_grid, float(n_steps))
    if not (-_INDEX_LIMIT < t_grid < _INDEX_LIMIT):
        return 0, 0, 0.0, False
    it_lo = int(math.floor(t_grid)) + 1
    it_hi = it_lo + 1
    xi_t = 2.0 * (t_grid - math.trunc(t_grid)) - 1.0
    if it_lo >= 1 and it_hi <= n_steps:
        return it_lo, it_hi, xi_t, True
    if it_lo == n_steps:
        if periodic:
            return it_lo, 1, xi_t, True
        if xi_t <= GRID_TOL:
            return it_lo, it_lo, -1.0, True
        return n_steps - 1, n_steps, xi_t, True
    return 0, 0, 0.0, False


@njit(cache=True)
def _z_bounds(z: float, z_grid: float, nz: int, n_tower: int, grid_base: float,
              inv_dz: float) -> tuple[int, int, float, int]:
    """``GetBoundsZ`` without extrapolation: (iz_lo, iz_hi, xi_z, where) with where 0 grid, 1 tower,
    or an error status (STATUS_BELOW, STATUS_ABOVE)."""
    if not (-_INDEX_LIMIT < z_grid < _INDEX_LIMIT):
        return 0, 0, 0.0, STATUS_ABOVE if z_grid > 0.0 else STATUS_BELOW
    iz_lo = int(math.floor(z_grid))
    iz_hi = iz_lo + 1
    xi_z = z_grid - math.trunc(z_grid)
    if iz_lo >= 1 and iz_hi <= nz:
        return iz_lo, iz_hi, 2.0 * xi_z - 1.0, 0
    if iz_lo < 1:
        if iz_lo == 0 and xi_z >= 1.0 - GRID_TOL:
            return 1, 2, -1.0, 0
        if n_tower > 0:
            # tower points run downwards: tower point k sits at z = grid_base - (k - 1) dz
            iz_lo = int(-(z_grid - 1.0)) + 1
            if iz_lo >= n_tower:
                iz_lo = n_tower
                xi_z = 1.0 - 2.0 * (z / (grid_base - float(iz_lo - 1) / inv_dz))
            else:
                xi_z = 2.0 * (float(2 - iz_lo) - z_grid) - 1.0
            return iz_lo, iz_lo + 1, xi_z, 1
        return 0, 0, 0.0, STATUS_BELOW
    if iz_hi == nz + 1 and xi_z <= GRID_TOL:
        return nz - 1, nz, 1.0, 0
    return 0, 0, 0.0, STATUS_ABOVE


@njit(cache=True)
def _y_bounds(y_grid: float, ny: int) -> tuple[int, int, float, bool]:
    """``GetBoundsY`` without extrapolation: (iy_lo, iy_hi, xi_y, ok)."""
    if not (-_INDEX_LIMIT < y_grid < _INDEX_LIMIT):
        return 0, 0, 0.0, False
    iy_lo = int(math.floor(y_grid))
    iy_hi = iy_lo + 1
    xi_y = y_grid - math.trunc(y_grid)
    if iy_lo >= 1 and iy_hi <= ny:
        return iy_lo, iy_hi, 2.0 * xi_y - 1.0, True
    if iy_lo == 0 and xi_y >= 1.0 - GRID_TOL:
        return 1, 2, -1.0, True
    if iy_lo == ny and xi_y <= GRID_TOL:
        return ny - 1, ny, 1.0, True
    return 0, 0, 0.0, False


@njit(cache=True)
def grid3d_velocity(vel, tower, t: float, positions, grid_base: float, inv_dz: float, inv_dy: float,
                    y_half_width: float, init_x: float, inv_mean_speed: float, rate: float, periodic: bool,
                    out) -> tuple[int, int]:
    """Velocities ``out`` (n, 3) at wind-frame ``positions`` (n, 3); returns (status, point index).

    ``vel`` (n_steps, nz, ny, 3) and ``tower`` (n_steps, n_tower, 3) are the float32 arrays of the
    file; every other argument is the double-precision parameter of the same name in
    ``Grid3DFieldType`` (GridBase, InvDZ, InvDY, YHWid, InitXPosition, InvMWS, Rate, Periodic).
    """
    n_steps, nz, ny = vel.shape[0], vel.shape[1], vel.shape[2]
    n_tower = tower.shape[1]
    for i in range(positions.shape[0]):
        x, y, z = positions[i, 0], positions[i, 1], positions[i, 2]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            return STATUS_NONFINITE, i
        if z <= 0.0:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            out[i, 2] = 0.0
            continue
        # frozen turbulence: the plane at x is the one that passed x = init_x (x - init_x)/U earlier
        time_shifted = t + (init_x - x) * inv_mean_speed
        it_lo, it_hi, xi_t, ok = _time_bounds(time_shifted * rate, n_steps, periodic)
        if not ok:
            return STATUS_TIME, i
        iz_lo, iz_hi, xi_z, where = _z_bounds(z, (z - grid_base) * inv_dz + 1.0, nz, n_tower, grid_base, inv_dz)
        if where > 1:
            return where, i
        if where == 0:
            iy_lo, iy_hi, xi_y, ok = _y_bounds((y + y_half_width) * inv_dy + 1.0, ny)
            if not ok:
                return STATUS_BESIDE, i
            a_lo = (1.0 - xi_y) * (1.0 - xi_z)
            b_lo = (1.0 + xi_y) * (1.0 - xi_z)
            a_hi = (1.0 - xi_y) * (1.0 + xi_z)
            b_hi = (1.0 + xi_y) * (1.0 + xi_z)
            w_t0 = (1.0 - xi_t) / 8.0
            w_t1 = (1.0 + xi_t) / 8.0
            t0, t1 = it_lo - 1, it_hi - 1
            z0, z1, y0, y1 = iz_lo - 1, iz_hi - 1, iy_lo - 1, iy_hi - 1
            for c in range(3):
                out[i, c] = (
                    np.float64(vel[t0, z0, y0, c]) * a_lo * w_t0 + np.float64(vel[t0, z0, y1, c]) * b_lo * w_t0
                    + np.float64(vel[t0, z1, y0, c]) * a_hi * w_t0 + np.float64(vel[t0, z1, y1, c]) * b_hi * w_t0
                    + np.float64(vel[t1, z0, y0, c]) * a_lo * w_t1 + np.float64(vel[t1, z0, y1, c]) * b_lo * w_t1
                    + np.float64(vel[t1, z1, y0, c]) * a_hi * w_t1 + np.float64(vel[t1, z1, y1, c]) * b_hi * w_t1
                )
        else:
            # below the grid: 2-D interpolation along the tower line (y ignored), zero at the ground
            w00 = (1.0 - xi_z) * (1.0 - xi_t) / 4.0
            w10 = (1.0 + xi_z) * (1.0 - xi_t) / 4.0
            w01 = (1.0 - xi_z) * (1.0 + xi_t) / 4.0
            w11 = (1.0 + xi_z) * (1.0 + xi_t) / 4.0
            t0, t1, k0, k1 = it_lo - 1, it_hi - 1, iz_lo - 1, iz_hi - 1
            for c in range(3):
                upper0 = np.float64(tower[t0, k0, c])
                upper1 = np.float64(tower[t1, k0, c])
                lower0 = np.float64(tower[t0, k1, c]) if iz_hi <= n_tower else 0.0
                lower1 = np.float64(tower[t1, k1, c]) if iz_hi <= n_tower else 0.0
                out[i, c] = upper0 * w00 + lower0 * w10 + upper1 * w01 + lower1 * w11
    return STATUS_OK, -1
