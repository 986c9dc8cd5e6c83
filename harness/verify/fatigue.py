"""Damage-equivalent loads (DEL) by rainflow counting, and their comparison with the OpenFAST reference.

Definition: the short-term DEL of G. J. Hayman, "MLife Theory Manual for Version 1.00", NREL, 2012, as
pyFAST/welib's ``fatigue.equivalent_load`` computes it (its comment cites Eq. 26 of that manual):

    DEL = ( sum_i n_i S_i^m / N_eq )^(1/m),        N_eq = f_eq T,

with ``S_i`` the load range of rainflow cycle ``i`` (max - min, units of the channel), ``n_i`` its count (1
for a full cycle, 0.5 for a half cycle of the residue, as ASTM E1049-85 section 5.4.4 counts them), ``m``
the Wöhler (S-N curve) exponent, ``T = t_end - t_start`` the elapsed time of the record (s) and ``f_eq`` the
DEL frequency. kanewt uses ``f_eq = 1 Hz`` (:data:`DEL_FREQUENCY_HZ`, pyFAST's default ``Teq = 1 s``), so a
record sampled from 0 to 100 s has ``N_eq = 100`` equivalent cycles. Ranges are used exactly as counted (no
binning, unlike pyFAST's default of 100 bins) and with no mean-stress (Goodman) correction, so a DEL does
not depend on the mean of the signal. A DEL is the range of the constant-amplitude 1 Hz cycling that does
the same Palmgren-Miner damage as the record.

Wöhler exponents (:data:`WOHLER_EXPONENTS`): 4 for the steel tower (``TwrBsMxt``, ``TwrBsMyt``: ElastoDyn's
tower-base side-to-side and fore-aft moments) and the low-speed shaft torque (``RotTorq``, ElastoDyn's
``LSShftTq``), 10 for the composite blades (``RootMxc1``/``RootMyc1``: in-plane / out-of-plane blade-1
root moments in the coned, non-pitching frame; ``RootMxb1``/``RootMyb1``: edgewise / flapwise about the
pitched blade axes). ElastoDyn.f90 ``ED_CalcOutput`` defines these channels; both the OpenFAST references
and kane_native write all seven, in kN-m.

Rainflow counting: the ``rainflow`` package (PyPI, MIT, no dependencies; its ``extract_cycles`` is the
three-point algorithm of ASTM E1049-85 (2011) section 5.4.4, with the residue counted as half cycles).
Alternatives considered: ``fatpack`` (ISC, numpy; four-point algorithm) first sorts the loads into ``k``
classes (64 by default: ranges quantised) and counts the residue as full cycles of the residue repeated,
not as ASTM's half cycles; ``py-fatigue`` pins ``numba < 0.66`` (kanewt uses 0.68) and pulls pandas, plotly
and pydantic; pyFAST/welib and wetb bring whole toolboxes and bin the ranges. ``rainflow`` counts the exact
sampled ranges as the standard does and costs about 1.5 ms per 10,001-sample channel here. The tests check
it against an independent four-point counter with half-cycle residue (tests/verify/test_fatigue.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import rainflow

from harness.errors import KanewtError
from harness.results import Result
from harness.verify.metrics import align, positive, vector

__all__ = [
    "DEL_FREQUENCY_HZ",
    "WOHLER_EXPONENTS",
    "DEL_CHANNELS",
    "rainflow_cycles",
    "equivalent_cycles",
    "damage_equivalent_load",
    "wohler_exponent",
    "del_metrics",
    "del_table",
]

#: DEL frequency f_eq (Hz): N_eq = f_eq * T equivalent cycles over a record of T seconds.
DEL_FREQUENCY_HZ = 1.0

#: Wöhler exponent m per channel: 4 for the steel tower and shaft, 10 for the composite blades.
WOHLER_EXPONENTS: dict[str, float] = {
    "TwrBsMxt": 4.0, "TwrBsMyt": 4.0,
    "RootMxc1": 10.0, "RootMyc1": 10.0, "RootMxb1": 10.0, "RootMyb1": 10.0,
    "RotTorq": 4.0,
}

#: Channels of the DEL table, in report order.
DEL_CHANNELS: tuple[str, ...] = tuple(WOHLER_EXPONENTS)


def rainflow_cycles(x: Any) -> tuple[np.ndarray, np.ndarray]:
    """Rainflow cycles of a load history: ``(ranges, counts)``, counts 1.0 (full) or 0.5 (half cycle).

    ASTM E1049-85 (2011) section 5.4.4 (``rainflow.extract_cycles``): the history is reduced to its
    reversals (first and last samples included), a range ``Y`` is closed as a full cycle when the next
    range ``X >= Y`` and ``Y`` does not hold the starting point, as a half cycle when it does; the ranges
    left at the end are half cycles. A constant signal has no cycles.
    """
    a = vector(x, "load history", min_len=1)
    ranges: list[float] = []
    counts: list[float] = []
    for rng, _mean, count, _i0, _i1 in rainflow.extract_cycles(a.tolist()):
        if rng > 0.0:
            ranges.append(rng)
            counts.append(count)
    return np.asarray(ranges, dtype=np.float64), np.asarray(counts, dtype=np.float64)


def equivalent_cycles(duration_s: float, frequency_hz: float = DEL_FREQUENCY_HZ) -> float:
    """``N_eq = f_eq T``: the number of equivalent cycles of a record lasting ``duration_s`` seconds."""
    return positive(duration_s, "record duration (s)") * positive(frequency_hz, "DEL frequency (Hz)")


def damage_equivalent_load(x: Any, m: float, n_eq: float) -> float:
    """``DEL = (sum_i n_i S_i^m / N_eq)^(1/m)`` of the load history ``x`` (units of ``x``).

    Computed as ``S_max (sum_i n_i (S_i/S_max)^m / N_eq)^(1/m)`` so that ``m = 10`` on kN-m ranges of
    10^4 cannot overflow. Returns 0 for a signal without cycles.
    """
    exponent = positive(m, "Wöhler exponent m")
    neq = positive(n_eq, "number of equivalent cycles")
    ranges, counts = rainflow_cycles(x)
    if ranges.size == 0:
        return 0.0
    top = float(ranges.max())
    return top * float(np.sum(counts * (ranges / top) ** exponent) / neq) ** (1.0 / exponent)


def wohler_exponent(channel: str) -> float | None:
    """The Wöhler exponent kanewt uses for ``channel`` (:data:`WOHLER_EXPONENTS`), or None."""
    return WOHLER_EXPONENTS.get(channel)


def del_metrics(x: np.ndarray, r: np.ndarray, time: np.ndarray, channel: str) -> dict[str, Any]:
    """DEL of result ``x`` and reference ``r`` sampled at ``time`` (s), and the relative error.

    Keys: ``wohler_m``, ``n_eq`` (``f_eq (t_end - t_start)``), ``del``, ``ref_del`` (units of the channel)
    and ``del_rel_error = (DEL - DEL_ref) / DEL_ref`` (0 if both are 0, inf if only the reference is);
    NaN values and a ``del_note`` when the channel has no Wöhler exponent or the record is too short.
    """
    m = wohler_exponent(channel)
    nan = math.nan
    out: dict[str, Any] = {"wohler_m": nan if m is None else m, "n_eq": nan, "del": nan, "ref_del": nan,
                           "del_rel_error": nan}
    if m is None:
        out["del_note"] = f"no Wöhler exponent for {channel} (harness.verify.fatigue.WOHLER_EXPONENTS)"
        return out
    t = np.asarray(time, dtype=np.float64)
    if t.size < 2 or not t[-1] > t[0]:
        out["del_note"] = "record too short for a DEL"
        return out
    neq = equivalent_cycles(float(t[-1] - t[0]))
    d, d_ref = damage_equivalent_load(x, m, neq), damage_equivalent_load(r, m, neq)
    if d_ref > 0:
        rel = (d - d_ref) / d_ref
    else:
        rel = 0.0 if d == 0 else math.inf
    out.update({"n_eq": neq, "del": d, "ref_del": d_ref, "del_rel_error": rel})
    return out


def del_table(result: Result, ref: Result, window: tuple[float, float] | None = None,
              channels: Sequence[str] | None = None) -> list[dict[str, Any]]:
    """One row per DEL channel present in both records with the same unit: result vs reference DEL.

    Both are aligned on one grid (:func:`harness.verify.metrics.align`) and cut to ``window`` (s, default
    the overlap). Rows: ``channel``, ``units``, ``t_start``, ``t_end`` and the keys of :func:`del_metrics`.
    """
    wanted = DEL_CHANNELS if channels is None else tuple(channels)
    chans = [c for c in wanted if c in result.channels and c in ref.channels
             and result.units[c] == ref.units[c]]
    if not chans:
        return []
    a, b = align([result, ref], chans)
    if window is not None:
        a, b = a.window(*window), b.window(*window)
    if a.n_samples < 2:
        raise KanewtError("DEL table: fewer than two samples in the compared window")
    rows = []
    for ch in chans:
        row: dict[str, Any] = {"channel": ch, "units": ref.units[ch], "t_start": float(a.time[0]),
                               "t_end": float(a.time[-1])}
        row.update(del_metrics(a[ch], b[ch], a.time, ch))
        rows.append(row)
    return rows
