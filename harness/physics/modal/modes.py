"""Modes from the eigen-decomposition of a linearized first-order system, shared by the backends.

Each complex-conjugate eigenvalue pair ``lambda = -zeta w_n +- i w_n sqrt(1 - zeta^2)`` is one mode with
natural frequency ``w_n / 2 pi`` (Hz) and damping ratio ``zeta = -Re(lambda) / |lambda|``; real eigenvalues
(rigid-body or overdamped motion) are kept with frequency 0 or dropped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass
class Mode:
    frequency_hz: float
    damping_ratio: float
    dominant_dof: str
    participation: dict[str, float]


def modes_from_eigen(lam: np.ndarray, shapes: np.ndarray, names: Sequence[str], keep_real: bool = True
                     ) -> list[Mode]:
    """Modes sorted by frequency. ``shapes[:, k]`` is eigenvector ``k`` in the coordinates ``names``
    (only magnitudes are used: the participation of each coordinate, normalised to 1)."""
    amp = np.abs(np.asarray(shapes))
    used = np.zeros(lam.size, dtype=bool)
    out: list[Mode] = []
    for k in np.argsort(np.abs(lam)):
        if used[k]:
            continue
        used[k] = True
        lk = lam[k]
        oscillating = abs(lk.imag) > 1e-9 * max(1.0, abs(lk))
        if oscillating:
            used[int(np.argmin(np.abs(lam - np.conj(lk)) + used * 1e300))] = True
        elif not keep_real:
            continue
        wn = abs(lk)
        shape = amp[:, k]
        shape = shape / shape.max() if shape.max() > 0 else shape
        out.append(Mode(frequency_hz=float(wn / (2 * np.pi)) if oscillating else 0.0,
                        damping_ratio=float(-lk.real / wn) if wn > 0 else 0.0,
                        dominant_dof=names[int(np.argmax(shape))],
                        participation={nm: float(s) for nm, s in zip(names, shape, strict=True)}))
    out.sort(key=lambda m: m.frequency_hz)
    return out
