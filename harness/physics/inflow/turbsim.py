"""TurbSim full-field binary wind (``.bts``, InflowWind ``WindType = 3``).

File format (``InflowWind_IO.f90, IfW_TurbSim_Init``; written by ``TS_FileIO.f90, WrBinTURBSIM``),
little-endian, no record markers:
``int16`` ID (7 = not periodic, 8 = periodic); ``int32`` nz, ny, n_tower, n_steps; ``float32`` dz,
dy, dt, U_mean (m/s at hub height), z_hub, z_bottom (m); ``float32`` slope/offset pairs of u, v, w;
``int32`` length of the description and its ASCII bytes; then for each time step the grid as
``int16`` (3, ny, nz) (component fastest, then y, then z) followed by the tower points as ``int16``
(3, n_tower).  A velocity is v = (int16 - offset) / slope, computed and stored in single precision
as InflowWind does (this matters at the 1e-7 level).  InflowWind does not check the ID; kanewt
accepts only 7 and 8, and checks the file length against the header.

Grid placement (``IfW_TurbSim_Init``): lateral points y_j = -Y_hw + (j - 1) dy with the half-width
Y_hw = (ny - 1) dy / 2 (centred on y = 0, not on the hub), vertical points z_k = z_bottom + (k - 1) dz,
tower point k (k = 1..n_tower, directly below the grid, on y = 0) at z = z_bottom - (k - 1) dz.
z_hub is only the reference height RefHt (rotation point and hub-velocity point).

Frozen turbulence (``IfW_FlowField.f90, Grid3DField_GetCell/GetBoundsT``): a point at x sees, at
time t, the file plane of time  tau = t + (x0 - x) / U_mean, where x0 (``InitXPosition``) = Y_hw for a
non-periodic file (the plane of tau = 0 sits Y_hw downwind of the tower at t = 0, so no point with
x <= Y_hw, i.e. no rotor point, starts before the file) and x0 = 0 for a periodic file (tau taken modulo the period
n_steps dt).  tau is turned into the grid coordinate T = tau / dt; with IT = floor(T) + 1 and the
fraction xi_t = 2 frac(T) - 1 the field is linear in time between planes IT and IT + 1.  Periodic
files wrap from the last plane to the first.  A non-periodic file, past its last plane by less
than one dt, holds the last plane for frac(T) <= 0.5005 and, beyond that, InflowWind reuses the last
interval's weights (planes n-1, n with xi_t) - a quirk reproduced here; later or negative tau is a
fatal error ("GF wind array was exhausted").

Space (``GetBoundsY``/``GetBoundsZ``, ``Grid3DField_GetVelLinear``): bilinear in (y, z) inside the
grid, with a tolerance of 1e-3 cell (``GridTol``) on each edge.  Points with z <= 0 get zero.
Below the grid the tower points, if any, are interpolated linearly in z along the tower line
(y ignored), towards zero at the ground below the last tower point; with no tower points a point
below the grid is a fatal error, as are points above or beside it.  (InflowWind extrapolates
beyond the box only for OLAF and LiDAR points, ``BoxExceedAllow``, which AeroDyn's BEM never
sets; that path is not implemented.)

Why not ``openfast_io.turbsim_file`` (openfast-io 5.0.0 on PyPI): it imports pandas, deepdiff
and ruamel-yaml for a 70-byte header and one array; it un-scales in double precision
(InflowWind does it in single precision, a difference of up to 5e-7 m/s at 10 m/s, the size of
the issue's tolerance); it rounds dt to 8 decimals (the file's float32 0.05 is 0.0500000007, and
InflowWind uses the float32 value); and it checks neither the ID nor the file length (a truncated
file becomes a numpy reshape error).  The reader here is a few lines of ``struct``/``numpy``.
"""

from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.inflow import _grid3d
from harness.physics.inflow.base import FloatArray, WindField
from harness.physics.inflow.errors import WindFileError, WindRangeError

__all__ = ["TurbSimGrid", "read_turbsim", "write_turbsim", "TurbSimField"]

_HEADER = struct.Struct("<h4i12fi")  # ID; nz, ny, n_tower, n_steps; 6 grid floats, 6 scaling floats; desc length
_INT16_MIN, _INT16_MAX = -32768.0, 32767.0
_MAX_DESCRIPTION = 1 << 20


@dataclass(frozen=True)
class TurbSimGrid:
    """The content of a ``.bts`` file.

    ``velocity`` float32 (n_steps, nz, ny, 3) and ``tower`` float32 (n_steps, n_tower, 3) in m/s
    (u, v, w in the wind-file frame); header values as float32 from the file: ``dz``, ``dy``, ``dt``,
    ``mean_speed`` (m/s), ``hub_height``, ``z_bottom`` (m); ``slopes``/``offsets`` (3,) float32;
    ``file_id`` 7 or 8; ``description``; ``source`` path, ``n_bytes`` and ``sha256`` of the file.
    """

    file_id: int
    dz: np.float32
    dy: np.float32
    dt: np.float32
    mean_speed: np.float32
    hub_height: np.float32
    z_bottom: np.float32
    slopes: NDArray[np.float32]
    offsets: NDArray[np.float32]
    description: str
    velocity: NDArray[np.float32]
    tower: NDArray[np.float32]
    source: str
    n_bytes: int
    sha256: str

    @property
    def periodic(self) -> bool:
        """ID 8: the file is one period of a periodic field."""
        return self.file_id == 8

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(n_steps, nz, ny, n_tower)."""
        return (*self.velocity.shape[:3], self.tower.shape[1])  # type: ignore[return-value]


def _check_header(path: Path, values: tuple[Any, ...], size: int) -> None:
    file_id, nz, ny, n_tower, n_steps = values[:5]
    dz, dy, dt, mws = values[5:9]
    slopes = values[11:17:2]
    if file_id not in (7, 8):
        raise WindFileError(path, f"expected the TurbSim ID 7 (not periodic) or 8 (periodic) in the first two bytes, "
                                  f"found {file_id}: not a TurbSim .bts file")
    for name, value, low in (("nz", nz, 2), ("ny", ny, 2), ("n_tower", n_tower, 0), ("n_steps", n_steps, 2)):
        if value < low:
            raise WindFileError(path, f"expected {name} >= {low} in the header, found {value}")
    for name, value in (("dz", dz), ("dy", dy), ("dt", dt), ("mean wind speed", mws)):
        if not (np.isfinite(value) and value > 0.0):
            raise WindFileError(path, f"expected {name} > 0 in the header, found {value}")
    if not np.all(np.isfinite(values[5:17])) or any(s == 0.0 for s in slopes):
        raise WindFileError(path, f"expected finite heights and non-zero scaling slopes in the header, found "
                                  f"{values[5:17]}")
    desc_len = values[17]
    if not 0 <= desc_len <= min(_MAX_DESCRIPTION, size - _HEADER.size):
        raise WindFileError(path, f"expected a description length between 0 and {size - _HEADER.size} bytes, "
                                  f"found {desc_len}")


def read_turbsim(path: str | Path) -> TurbSimGrid:
    """Read a TurbSim ``.bts`` file strictly (see the module docstring).

    Raises :class:`WindFileError` naming the file for: a missing file, a file shorter than the
    header, an ID other than 7/8, an impossible header (sizes < 2, non-positive spacing or mean
    speed, zero slopes), a file shorter (truncated) or longer than the header says.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise WindFileError(path, f"cannot read the TurbSim file: {exc.strerror or exc}") from None
    if len(raw) < _HEADER.size:
        raise WindFileError(path, f"truncated: expected a {_HEADER.size}-byte TurbSim header, found {len(raw)} bytes")
    values = _HEADER.unpack_from(raw)
    _check_header(path, values, len(raw))
    file_id, nz, ny, n_tower, n_steps = values[:5]
    desc_len = values[17]
    data_start = _HEADER.size + desc_len
    per_step = 3 * (ny * nz + n_tower)
    expected = data_start + 2 * per_step * n_steps
    if len(raw) != expected:
        what = "truncated" if len(raw) < expected else "too long"
        raise WindFileError(path, f"{what}: expected {expected} bytes ({n_steps} time steps of {nz} x {ny} grid points "
                                  f"and {n_tower} tower points), found {len(raw)}")
    counts = np.frombuffer(raw, dtype="<i2", offset=data_start).reshape(n_steps, per_step)
    f32 = np.float32
    slopes = np.array(values[11:17:2], dtype=f32)
    offsets = np.array(values[12:17:2], dtype=f32)
    grid = counts[:, : 3 * ny * nz].reshape(n_steps, nz, ny, 3).astype(f32)
    twr = counts[:, 3 * ny * nz:].reshape(n_steps, n_tower, 3).astype(f32)
    velocity = np.ascontiguousarray((grid - offsets) / slopes, dtype=f32)  # float32 arithmetic, as InflowWind
    tower = np.ascontiguousarray((twr - offsets) / slopes, dtype=f32)
    dz, dy, dt, mws, zhub, zbot = (f32(v) for v in values[5:11])
    return TurbSimGrid(
        file_id=file_id, dz=dz, dy=dy, dt=dt, mean_speed=mws, hub_height=zhub, z_bottom=zbot,
        slopes=slopes, offsets=offsets, description=raw[_HEADER.size:data_start].decode("latin-1"),
        velocity=velocity, tower=tower, source=str(path), n_bytes=len(raw), sha256=hashlib.sha256(raw).hexdigest(),
    )


def _turbsim_scaling(values: NDArray[np.float32]) -> tuple[np.float32, np.float32]:
    """TurbSim's slope and offset of one component (``WrBinTURBSIM``): the full int16 range."""
    vmin, vmax = np.float32(values.min()), np.float32(values.max())
    slope = np.float32(1.0) if vmax == vmin else np.float32(np.float32(_INT16_MAX - _INT16_MIN) / (vmax - vmin))
    return slope, np.float32(np.float32(_INT16_MIN) - slope * vmin)


def write_turbsim(path: str | Path, velocity: ArrayLike, *, dz: float, dy: float, dt: float, mean_speed: float,
                  hub_height: float, z_bottom: float, tower: ArrayLike | None = None, periodic: bool = False,
                  description: str = "written by kanewt", scaling: ArrayLike | None = None) -> Path:
    """Write a ``.bts`` file: ``velocity`` (n_steps, nz, ny, 3) m/s, ``tower`` (n_steps, n_tower, 3).

    ``scaling`` (3, 2) gives (slope, offset) per component; by default TurbSim's (the full int16
    range of each component).  Counts are rounded to nearest and clipped to int16, as TurbSim does.
    """
    vel = np.asarray(velocity, dtype=np.float32)
    n_steps, nz, ny, _ = vel.shape
    twr = np.zeros((n_steps, 0, 3), np.float32) if tower is None else np.asarray(tower, dtype=np.float32)
    both = np.concatenate([vel.reshape(n_steps, -1, 3), twr], axis=1)
    if scaling is None:
        pairs = [_turbsim_scaling(both[..., c]) for c in range(3)]
    else:
        pairs = [(np.float32(s), np.float32(o)) for s, o in np.asarray(scaling, dtype=np.float64)]
    slopes = np.array([p[0] for p in pairs], np.float32)
    offsets = np.array([p[1] for p in pairs], np.float32)
    counts = np.clip(np.rint(both * slopes + offsets), _INT16_MIN, _INT16_MAX).astype("<i2")
    text = description.encode("latin-1")
    header = _HEADER.pack(8 if periodic else 7, nz, ny, twr.shape[1], n_steps, dz, dy, dt, mean_speed, hub_height,
                          z_bottom, slopes[0], offsets[0], slopes[1], offsets[1], slopes[2], offsets[2], len(text))
    path = Path(path)
    path.write_bytes(header + text + counts.tobytes())
    return path


class TurbSimField(WindField):
    """Full-field turbulent wind from a TurbSim file (InflowWind ``WindType = 3``).

    ``ref_height`` is the file's hub height (RefHt); the rotation of ``propagation_dir_deg`` /
    ``upflow_deg`` is about (0, 0, RefHt).  Grid parameters are the double-precision values that
    InflowWind derives from the float32 header (``IfW_TurbSim_Init``).
    """

    wind_type = 3

    def __init__(self, grid: TurbSimGrid, propagation_dir_deg: float = 0.0, upflow_deg: float = 0.0) -> None:
        super().__init__(float(grid.hub_height), propagation_dir_deg, upflow_deg)
        self.grid = grid
        n_steps, nz, ny, _ = grid.shape
        self.dt = float(grid.dt)
        self.rate = 1.0 / self.dt
        self.inv_dy = 1.0 / float(grid.dy)
        self.inv_dz = 1.0 / float(grid.dz)
        self.y_half_width = 0.5 * (ny - 1) / self.inv_dy
        self.z_half_height = 0.5 * (nz - 1) / self.inv_dz
        self.grid_base = float(grid.z_bottom)
        self.mean_speed = float(grid.mean_speed)
        self.inv_mean_speed = 1.0 / self.mean_speed
        self.periodic = grid.periodic
        self.init_x = 0.0 if self.periodic else self.y_half_width
        self.total_time = (n_steps if self.periodic else n_steps - 1) * self.dt

    @classmethod
    def from_file(cls, path: str | Path, propagation_dir_deg: float = 0.0, upflow_deg: float = 0.0) -> TurbSimField:
        """Read ``path`` (:func:`read_turbsim`) and build the field."""
        return cls(read_turbsim(path), propagation_dir_deg, upflow_deg)

    @property
    def grid_top(self) -> float:
        """Height of the top row of the grid (m)."""
        return self.grid_base + 2.0 * self.z_half_height

    def _velocity_in_wind_frame(self, t: float, positions: FloatArray) -> FloatArray:
        out = np.empty_like(positions)
        status, index = _grid3d.grid3d_velocity(
            self.grid.velocity, self.grid.tower, t, positions, self.grid_base, self.inv_dz, self.inv_dy,
            self.y_half_width, self.init_x, self.inv_mean_speed, self.rate, self.periodic, out)
        if status != _grid3d.STATUS_OK:
            raise WindRangeError(self._range_message(status, t, positions[index]))
        return out

    def _range_message(self, status: int, t: float, point: FloatArray) -> str:
        x, y, z = (float(v) for v in point)
        where = f"{self.grid.source}: wind at t = {t:g} s, wind-frame point (x, y, z) = ({x:g}, {y:g}, {z:g}) m"
        if status == _grid3d.STATUS_TIME:
            tau = t + (self.init_x - x) * self.inv_mean_speed
            return (f"{where}: outside the file in time: the frozen-turbulence time {tau:g} s is not within "
                    f"[0, {(self.grid.shape[0] - 1) * self.dt:g}] s (non-periodic file)")
        if status == _grid3d.STATUS_BELOW:
            return f"{where}: below the grid bottom z = {self.grid_base:g} m and the file has no tower points"
        if status == _grid3d.STATUS_ABOVE:
            return f"{where}: above the grid top z = {self.grid_top:g} m"
        if status == _grid3d.STATUS_BESIDE:
            return f"{where}: beside the grid, expected |y| <= {self.y_half_width:g} m"
        return f"{where}: expected a finite position"

    def check_covers(self, radius: float, hub_height: float, *, hub_y: float = 0.0, tmax: float | None = None) -> None:
        """Check that the rotor disk (``radius`` m about (hub_y, hub_height)) lies inside the grid.

        Tower points do not count (InflowWind uses them only along the tower line).  With ``tmax``
        (s) and a non-periodic file, also checks that points within ``radius`` of x = 0 stay inside
        the file's time span until ``tmax``.  Raises :class:`WindFileError` naming the file.
        """
        tol_y, tol_z = _grid3d.GRID_TOL / self.inv_dy, _grid3d.GRID_TOL / self.inv_dz
        problems = []
        if abs(hub_y) + radius > self.y_half_width + tol_y:
            problems.append(f"laterally the rotor spans y = {hub_y - radius:g}..{hub_y + radius:g} m, the grid "
                            f"+-{self.y_half_width:g} m")
        if hub_height - radius < self.grid_base - tol_z:
            problems.append(f"the rotor bottom z = {hub_height - radius:g} m is below the grid bottom "
                            f"{self.grid_base:g} m")
        if hub_height + radius > self.grid_top + tol_z:
            problems.append(f"the rotor top z = {hub_height + radius:g} m is above the grid top {self.grid_top:g} m")
        if tmax is not None and not self.periodic:
            last = tmax + (self.init_x + radius) * self.inv_mean_speed
            if last > (self.grid.shape[0] - 1) * self.dt:
                problems.append(f"the file's {(self.grid.shape[0] - 1) * self.dt:g} s end before the rotor's "
                                f"upwind edge needs {last:g} s at t = {tmax:g} s")
        if problems:
            raise WindFileError(self.grid.source, "the TurbSim grid does not cover the rotor: " + "; ".join(problems))

    def describe(self) -> dict[str, Any]:
        n_steps, nz, ny, n_tower = self.grid.shape
        info: dict[str, Any] = {
            "type": "turbsim", "WindType": 3, "file": self.grid.source, "bytes": self.grid.n_bytes,
            "sha256": self.grid.sha256, "file_id": self.grid.file_id, "periodic": self.periodic,
            "grid": {"nz": nz, "ny": ny, "n_tower": n_tower, "n_steps": n_steps, "dz_m": float(self.grid.dz),
                     "dy_m": float(self.grid.dy), "dt_s": self.dt, "z_bottom_m": self.grid_base,
                     "z_top_m": self.grid_top, "y_half_width_m": self.y_half_width},
            "mean_speed_mps": self.mean_speed, "description": self.grid.description,
        }
        info.update(self._frame_description())
        return info
