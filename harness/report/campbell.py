"""The report's Campbell diagram: natural frequency against rotor speed per backend, with per-rev lines, and a table.

Inputs are :class:`harness.run.campbell.CampbellRun` objects or their JSON (``kanewt campbell --json``, schema
``kanewt-campbell-1``), and optionally OpenFAST reference points (:mod:`harness.verify.campbell`). Modes of
the same name are joined over rotor speed; every backend has its own marker, OpenFAST is black. The per-rev
lines ``f = k Omega / 2 pi`` (``k = 1, 3, 6``) are the excitation frequencies of a three-bladed rotor in the
fixed frame. :func:`campbell_figure` returns base64 PNG (as :mod:`harness.report.figures`),
:func:`campbell_html` an HTML fragment (figure and table, as :mod:`harness.report.sections`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402 - the backend must be chosen first
import numpy as np  # noqa: E402

from harness.errors import KanewtError  # noqa: E402
from harness.report.figures import png_base64  # noqa: E402
from harness.report.html import esc, img, table  # noqa: E402
from harness.run.campbell import SCHEMA, CampbellRun  # noqa: E402
from harness.verify.campbell import ReferencePoint  # noqa: E402

__all__ = ["PER_REV", "campbell_figure", "campbell_html", "campbell_table"]

PER_REV = (1, 3, 6)
_MARKERS = ("o", "s", "^", "D", "v", "P", "X")
_COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b")
_OPENFAST = "openfast"


@dataclass(frozen=True)
class _Diagram:
    """One backend's (or reference's) modes by name: ``freq[name]``, ``zeta[name]`` over ``rpms``."""

    label: str
    rpms: np.ndarray
    names: tuple[str, ...]
    freq: dict[str, np.ndarray]
    zeta: dict[str, np.ndarray]

    @property
    def is_openfast(self) -> bool:
        return self.label.lower().startswith(_OPENFAST)


def _from_run(run: CampbellRun | Mapping[str, Any]) -> _Diagram:
    if isinstance(run, CampbellRun):
        series = [(n.name, n.natural_frequency_hz, n.damping_ratio) for n in run.by_name()]
        return _Diagram(run.backend, np.asarray(run.rpms, float), tuple(s[0] for s in series),
                        {s[0]: np.asarray(s[1], float) for s in series},
                        {s[0]: np.asarray(s[2], float) for s in series})
    if not isinstance(run, Mapping) or run.get("schema") != SCHEMA:
        raise KanewtError(f"Campbell figure: expected a CampbellRun or a JSON document with schema {SCHEMA!r}")
    try:
        rpms = np.asarray(run["rotor_speed_rpm"], float)
        rows = run["modes_by_name"]

        def arr(values: Sequence[float | None]) -> np.ndarray:
            return np.array([math.nan if v is None else float(v) for v in values])

        freq = {str(r["name"]): arr(r["natural_frequency_hz"]) for r in rows}
        zeta = {str(r["name"]): arr(r["damping_ratio"]) for r in rows}
    except (KeyError, TypeError, ValueError) as exc:
        raise KanewtError(f"Campbell figure: malformed Campbell JSON ({type(exc).__name__}: {exc})") from None
    if any(v.shape != rpms.shape for v in (*freq.values(), *zeta.values())):
        raise KanewtError("Campbell figure: a mode series does not have one value per rotor speed")
    return _Diagram(str(run.get("backend", "?")), rpms, tuple(freq), freq, zeta)


def _from_references(refs: Mapping[float, ReferencePoint]) -> _Diagram | None:
    if not refs:
        return None
    rpms = np.array(sorted(refs), float)
    names: list[str] = []
    for r in rpms:
        for k, m in enumerate(refs[float(r)].modes):
            label = m.name or f"mode {k + 1}"
            if label not in names:
                names.append(label)
    freq = {n: np.full(rpms.size, math.nan) for n in names}
    zeta = {n: np.full(rpms.size, math.nan) for n in names}
    for i, r in enumerate(rpms):
        for k, m in enumerate(refs[float(r)].modes):
            label = m.name or f"mode {k + 1}"
            freq[label][i], zeta[label][i] = m.natural_frequency_hz, m.damping_ratio
    return _Diagram("OpenFAST (reference)", rpms, tuple(names), freq, zeta)


def _diagrams(runs: Sequence[CampbellRun | Mapping[str, Any]],
              references: Mapping[float, ReferencePoint] | None) -> list[_Diagram]:
    out = [_from_run(r) for r in runs]
    ref = _from_references(references or {})
    if ref is not None and not any(d.is_openfast for d in out):
        out.append(ref)
    if not out:
        raise KanewtError("Campbell figure: no Campbell runs or references given")
    return out


def campbell_figure(runs: Sequence[CampbellRun | Mapping[str, Any]],
                    references: Mapping[float, ReferencePoint] | None = None, fmax_hz: float | None = None) -> str:
    """Frequency against rotor speed (base64 PNG): markers per backend (OpenFAST black), 1P, 3P and 6P lines."""
    diagrams = _diagrams(runs, references)
    fig, ax = plt.subplots(figsize=(8.5, 5.5))
    others = [d for d in diagrams if not d.is_openfast]
    top = 0.0
    for d in diagrams:
        if d.is_openfast:
            style = {"color": "black", "marker": "o", "markerfacecolor": "none", "markersize": 7, "zorder": 2}
        else:
            k = others.index(d)
            style = {"color": _COLORS[k % len(_COLORS)], "marker": _MARKERS[(k + 1) % len(_MARKERS)], "markersize": 4,
                     "zorder": 3}
        for j, name in enumerate(d.names):
            f = d.freq[name]
            ax.plot(d.rpms, f, linestyle="-", linewidth=0.7, label=d.label if j == 0 else None, **style)
            if np.any(np.isfinite(f)):
                top = max(top, float(np.nanmax(f)))
    rpm_max = max(float(np.max(d.rpms)) for d in diagrams)
    fmax = fmax_hz if fmax_hz is not None else 1.05 * top
    x = np.array([0.0, max(rpm_max, 1e-6) * 1.05])
    for k in PER_REV:
        ax.plot(x, k * x / 60.0, color="0.5", linestyle="--", linewidth=0.9)
        x_end = min(x[1], 60.0 * fmax / k * 0.97)
        ax.text(x_end, k * x_end / 60.0, f" {k}P", color="0.4", fontsize=8, va="bottom")
    ax.set_xlim(x[0], x[1])
    ax.set_ylim(0.0, fmax)
    ax.set_xlabel("rotor speed (rpm)")
    ax.set_ylabel("natural frequency (Hz)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, frameon=False, loc="upper left")
    fig.tight_layout()
    return png_base64(fig)


def campbell_table(runs: Sequence[CampbellRun | Mapping[str, Any]],
                   references: Mapping[float, ReferencePoint] | None = None) -> str:
    """HTML table: one row per source and mode, ``f (Hz) / zeta (%)`` per rotor speed."""
    diagrams = _diagrams(runs, references)
    rpms = sorted({float(r) for d in diagrams for r in d.rpms})
    rows = []
    for d in diagrams:
        index = {float(r): i for i, r in enumerate(d.rpms)}
        for name in d.names:
            cells = []
            for r in rpms:
                i = index.get(r)
                f = d.freq[name][i] if i is not None else math.nan
                z = d.zeta[name][i] if i is not None else math.nan
                cells.append(f"{f:.4f} / {100 * z:.3f}" if math.isfinite(f) else "-")
            rows.append([d.label, name, *cells])
    return table(["source", "mode", *(f"{r:g} rpm: f (Hz) / zeta (%)" for r in rpms)], rows)


def campbell_html(runs: Sequence[CampbellRun | Mapping[str, Any]],
                  references: Mapping[float, ReferencePoint] | None = None, fmax_hz: float | None = None) -> str:
    """The Campbell section body: the figure and the table of frequencies and damping ratios."""
    labels = ", ".join(d.label for d in _diagrams(runs, references))
    caption = (f"Campbell diagram ({labels}): natural frequencies of the periodic linearization after MBC3 and "
               "azimuth averaging, against rotor speed; dashed: 1P, 3P, 6P.")
    return img(campbell_figure(runs, references, fmax_hz), "Campbell diagram", caption) + \
        f"<h3>{esc('Frequencies and damping ratios')}</h3>" + campbell_table(runs, references)
