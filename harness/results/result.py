"""The :class:`Result` time-series type: sampled output channels with OpenFAST names and units.

A :class:`Result` holds sampled output channels named and unitised as OpenFAST writes them
(``OoPDefl1`` in ``(m)``, ``RotSpeed`` in ``(rpm)``, ``RootMyc1`` in ``(kN-m)``, ...), the time
vector in seconds, and free-form JSON-able metadata (``backend``, ``case``, ``spec_hash``,
``kanewt_version``, ``wall_time_s``, ``created``, ...). Files: :mod:`harness.results.out` (text
``.out``) and :mod:`harness.results.outb` (binary ``.outb``).
"""

from __future__ import annotations

import copy
import difflib
import importlib.metadata
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.errors import ChannelError, KanewtError

__all__ = ["Result", "kanewt_version"]


def kanewt_version() -> str:
    """Return the installed kanewt version string (``"unknown"`` when not installed)."""
    try:
        return importlib.metadata.version("kanewt")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def _as_unit(unit: str) -> str:
    """Normalise a unit string to OpenFAST's parenthesised form: ``"m"``, ``"[m]"`` -> ``"(m)"``."""
    u = str(unit).strip()
    if not u:
        return "(-)"
    if u.startswith("(") and u.endswith(")"):
        return u
    if u.startswith("[") and u.endswith("]"):
        u = u[1:-1]
    return f"({u})"


@dataclass(eq=False)
class Result:
    """Sampled output channels of one simulation (or reference run).

    Attributes:
        time: 1-D strictly increasing float64 array of output times (s).
        channels: ordered mapping channel name -> 1-D float64 array, same length as ``time``
            (``Time`` itself is not a channel).
        units: channel name -> unit string as OpenFAST writes it, with parentheses
            (``"(m)"``, ``"(deg)"``, ``"(rpm)"``, ``"(kN-m)"``). Units given without parentheses
            (or in brackets) are put in parentheses; entries for absent channels are dropped.
        metadata: free-form JSON-able dictionary (``backend``, ``case``, ``spec_hash``,
            ``kanewt_version``, ``wall_time_s``, ``created``, ``description``, ...).

    Raises:
        KanewtError: when shapes disagree, time is not strictly increasing and finite,
            or a channel has no unit.

    Instances compare by identity (``eq=False``); compare arrays explicitly.
    """

    time: np.ndarray
    channels: dict[str, np.ndarray]
    units: dict[str, str]
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.array(self.time, dtype=np.float64, copy=True)
        if t.ndim != 1 or t.size == 0:
            raise KanewtError(f"Result.time must be a non-empty 1-D array, got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise KanewtError("Result.time contains non-finite values")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            k = int(np.argmin(np.diff(t) > 0))
            raise KanewtError(
                f"Result.time must be strictly increasing; t[{k}]={t[k]!r} >= t[{k + 1}]={t[k + 1]!r}"
            )
        self.time = t
        chans: dict[str, np.ndarray] = {}
        for name, values in self.channels.items():
            name = str(name)
            if name == "Time":
                raise KanewtError("'Time' must be given as Result.time, not as a channel")
            arr = np.array(values, dtype=np.float64, copy=True)
            if arr.shape != t.shape:
                raise KanewtError(
                    f"channel {name!r} has shape {arr.shape}, expected {t.shape} (same as time)"
                )
            chans[name] = arr
        self.channels = chans
        missing = [n for n in chans if n not in self.units]
        if missing:
            raise KanewtError(f"no unit given for channel(s) {', '.join(missing)}")
        self.units = {n: _as_unit(self.units[n]) for n in chans}  # units of absent channels are dropped
        self.metadata = dict(self.metadata)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_matrix(
        cls,
        time: np.ndarray,
        data: np.ndarray,
        names: Sequence[str],
        units: Sequence[str],
        metadata: Mapping[str, Any] | None = None,
    ) -> Result:
        """Build a Result from a ``(n_samples, n_channels)`` matrix and parallel name/unit lists."""
        data = np.asarray(data, dtype=np.float64)
        if data.ndim != 2 or data.shape[1] != len(names) or len(units) != len(names):
            raise KanewtError(
                f"data shape {data.shape} does not match {len(names)} names and {len(units)} units"
            )
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if list(names).count(n) > 1})
            raise KanewtError(f"duplicate channel name(s): {', '.join(dup)}")
        chans = {str(n): data[:, j] for j, n in enumerate(names)}
        return cls(np.asarray(time), chans, dict(zip(map(str, names), units, strict=True)),
                   dict(metadata or {}))

    # ------------------------------------------------------------------ access
    @property
    def names(self) -> list[str]:
        """Channel names in order (``Time`` excluded)."""
        return list(self.channels)

    @property
    def n_samples(self) -> int:
        """Number of output steps."""
        return int(self.time.size)

    @property
    def dt(self) -> float:
        """Median output time step (s); 0.0 for a single sample."""
        return float(np.median(np.diff(self.time))) if self.time.size > 1 else 0.0

    def __len__(self) -> int:
        return self.n_samples

    def __contains__(self, name: object) -> bool:
        return name == "Time" or name in self.channels

    def __getitem__(self, name: str) -> np.ndarray:
        """Return the samples of channel ``name`` (``"Time"`` gives the time vector)."""
        if name == "Time":
            return self.time
        try:
            return self.channels[name]
        except KeyError:
            raise self._missing(name) from None

    def unit(self, name: str) -> str:
        """Return the unit string of channel ``name`` (``"(s)"`` for ``Time``)."""
        if name == "Time":
            return "(s)"
        if name not in self.units:
            raise self._missing(name)
        return self.units[name]

    def _missing(self, name: str) -> ChannelError:
        close = difflib.get_close_matches(name, self.names, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        who = self.metadata.get("backend") or self.metadata.get("case")
        src = f" of {who}" if who else ""
        return ChannelError(f"no channel {name!r} in the result{src}{hint}")

    def matrix(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Return the channels as a ``(n_samples, n_channels)`` float64 matrix."""
        names = self.names if names is None else list(names)
        if not names:
            return np.empty((self.n_samples, 0))
        return np.column_stack([self[n] for n in names])

    # ------------------------------------------------------------------ derived results
    def _derived(self, time: np.ndarray, channels: dict[str, np.ndarray]) -> Result:
        units = {n: self.units[n] for n in channels}
        return Result(time, channels, units, copy.deepcopy(self.metadata))

    def window(self, t0: float | None = None, t1: float | None = None) -> Result:
        """Return the samples with ``t0 <= time <= t1`` (bounds inclusive, tolerance 1e-9 relative).

        ``None`` means the start/end of the record. Raises :class:`KanewtError` when the window is
        empty or ``t1 < t0``.
        """
        lo = self.time[0] if t0 is None else float(t0)
        hi = self.time[-1] if t1 is None else float(t1)
        if hi < lo:
            raise KanewtError(f"window end {hi} s is before its start {lo} s")
        tol = 1e-9 * max(1.0, abs(lo), abs(hi))
        mask = (self.time >= lo - tol) & (self.time <= hi + tol)
        if not mask.any():
            raise KanewtError(
                f"window [{lo}, {hi}] s contains no samples (record spans "
                f"[{self.time[0]}, {self.time[-1]}] s)"
            )
        return self._derived(self.time[mask], {n: v[mask] for n, v in self.channels.items()})

    def select(self, names: Iterable[str]) -> Result:
        """Return a Result holding only the listed channels, in the given order."""
        names = list(names)
        for n in names:
            if n not in self.channels:
                raise self._missing(n)
        return self._derived(self.time, {n: self.channels[n] for n in names})

    def resample(self, time_grid: np.ndarray) -> Result:
        """Linearly interpolate every channel onto ``time_grid`` (s).

        The grid must be 1-D, strictly increasing and inside the record (tolerance 1e-9
        relative); no extrapolation is done.
        """
        grid = np.asarray(time_grid, dtype=np.float64)
        if grid.ndim != 1 or grid.size == 0:
            raise KanewtError(f"resample grid must be a non-empty 1-D array, got shape {grid.shape}")
        if grid.size > 1 and not np.all(np.diff(grid) > 0):
            raise KanewtError("resample grid must be strictly increasing")
        tol = 1e-9 * max(1.0, abs(self.time[0]), abs(self.time[-1]))
        if grid[0] < self.time[0] - tol or grid[-1] > self.time[-1] + tol:
            raise KanewtError(
                f"resample grid [{grid[0]}, {grid[-1]}] s extends outside the record "
                f"[{self.time[0]}, {self.time[-1]}] s"
            )
        chans = {n: np.interp(grid, self.time, v) for n, v in self.channels.items()}
        return self._derived(grid, chans)


