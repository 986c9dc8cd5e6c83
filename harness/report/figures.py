"""Report figures (matplotlib, Agg backend) returned as base64 PNG for embedding in self-contained HTML.

:func:`channel_row` draws one row of the paper's Figs 6-11 layout: the time history of every backend over
the OpenFAST reference on the left, their Fourier amplitude spectra on the right. The spectrum of a record
``x_n`` (``N`` samples, step ``dt``) is the one-sided amplitude ``A_k = 2 |X_k| / N`` of the DFT of the
mean-removed signal, at ``f_k = k / (N dt)``: a sinusoid of amplitude ``a`` at a bin frequency shows as a
peak of height ``a``.

For turbulent records the right panel is the Welch PSD instead (:func:`harness.verify.spectra.welch_psd`:
Hann window, 50 % overlap, one-sided ``[x]^2/Hz``), log-log up to ``PSD_FMAX`` with the rotor's 1P and 3P
frequencies marked; a DFT amplitude of a broadband signal depends on the record length, a PSD does not.
:func:`step_response_figure` shows a grid of time histories over one window (the wind-step response).
"""

from __future__ import annotations

import base64
import io
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402 - the backend must be chosen first
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from harness.results import Result  # noqa: E402
from harness.verify.spectra import welch_psd  # noqa: E402

__all__ = ["REF_STYLE", "PSD_FMAX", "amplitude_spectrum", "channel_row", "step_response_figure",
           "derivation_cost_figure", "png_base64"]

#: Line style of the OpenFAST reference.
REF_STYLE = {"color": "black", "linewidth": 1.6, "label": "OpenFAST"}
_COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b")
_DASHES = ("--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1)), (0, (1, 1)))
#: Upper frequency limit of the spectra (Hz): above the 2nd tower and blade modes of the NREL 5MW.
SPECTRUM_FMAX = 2.5
#: Upper frequency limit of the Welch PSDs (Hz).
PSD_FMAX = 3.0


def png_base64(fig: Figure, dpi: int = 90) -> str:
    """Render ``fig`` to PNG and return it base64-encoded (ASCII); the figure is closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def amplitude_spectrum(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum ``(f_k, 2 |X_k| / N)`` of the mean-removed ``x`` (Hz, units of x)."""
    y = np.asarray(x, dtype=np.float64)
    y = y - y.mean()
    n = y.size
    amp = 2.0 * np.abs(np.fft.rfft(y)) / n
    return np.fft.rfftfreq(n, dt), amp


def _series_style(i: int, label: str) -> dict:
    return {"color": _COLORS[i % len(_COLORS)], "linestyle": _DASHES[i % len(_DASHES)], "linewidth": 1.2,
            "label": label}


def _spectrum_record(res: Result, spectrum_window: tuple[float, float] | None) -> Result | None:
    if spectrum_window is None:
        return res
    lo = max(spectrum_window[0], float(res.time[0]))
    hi = min(spectrum_window[1], float(res.time[-1]))
    return res.window(lo, hi) if hi - lo >= 8 * res.dt else None


def _draw_psd(ax, series: Sequence[tuple[str, Result, dict]], channel: str,
              spectrum_window: tuple[float, float] | None, rotor_hz: float | None) -> None:
    """Welch PSDs (log-log, 0 < f <= PSD_FMAX) with the 1P and 3P lines of ``rotor_hz``."""
    for label, res, style in series:
        rec = _spectrum_record(res, spectrum_window)
        if rec is None or rec.n_samples < 16:
            continue
        f, p = welch_psd(rec[channel], rec.dt)
        keep = (f > 0) & (f <= PSD_FMAX) & (p > 0)
        ax.loglog(f[keep], p[keep], **{**style, "label": label})
    if rotor_hz is not None and rotor_hz > 0:
        for k, name in ((1, "1P"), (3, "3P")):
            if k * rotor_hz <= PSD_FMAX:
                ax.axvline(k * rotor_hz, color="0.45", linestyle=":", linewidth=1.0)
                ax.text(k * rotor_hz, 1.0, f" {name}", transform=ax.get_xaxis_transform(), va="top",
                        fontsize=8, color="0.3")
    ax.set_xlim(right=PSD_FMAX)


def _draw_amplitude(ax, series: Sequence[tuple[str, Result, dict]], channel: str,
                    spectrum_window: tuple[float, float] | None) -> None:
    for label, res, style in series:
        rec = _spectrum_record(res, spectrum_window)
        if rec is None:
            continue
        f, a = amplitude_spectrum(rec[channel], rec.dt)
        keep = f <= SPECTRUM_FMAX
        ax.plot(f[keep], a[keep], **{**style, "label": label})
    ax.set_xlim(0.0, SPECTRUM_FMAX)


def channel_row(channel: str, ref: Result, results: Sequence[tuple[str, Result]],
                spectrum_window: tuple[float, float] | None = None, *, spectrum: str = "amplitude",
                rotor_hz: float | None = None) -> str:
    """One report row for ``channel``: time histories (left) and spectra (right), base64 PNG.

    ``results`` are ``(label, result)`` pairs plotted over the reference; the spectra use
    ``spectrum_window`` (s) of each record (default: the whole record), the time axis spans the longest
    result (or the reference when there is none). ``spectrum="amplitude"`` draws DFT amplitudes,
    ``"psd"`` Welch PSDs (log-log) with the 1P and 3P lines of ``rotor_hz`` (Hz).
    """
    if spectrum not in ("amplitude", "psd"):
        raise ValueError(f"spectrum must be 'amplitude' or 'psd', got {spectrum!r}")
    fig, (ax_t, ax_f) = plt.subplots(1, 2, figsize=(12.0, 2.8), gridspec_kw={"width_ratios": [1.7, 1.0]})
    unit = ref.units.get(channel, "")
    t_end = max((float(r.time[-1]) for _, r in results), default=float(ref.time[-1]))
    shown = ref.window(None, min(t_end, float(ref.time[-1])))
    ax_t.plot(shown.time, shown[channel], **REF_STYLE)
    series = [("OpenFAST", ref, REF_STYLE)]
    for i, (label, res) in enumerate(results):
        style = _series_style(i, label)
        ax_t.plot(res.time, res[channel], **style)
        series.append((label, res, style))
    ax_t.set_xlim(float(shown.time[0]), t_end)
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel(f"{channel} {unit}")
    ax_t.grid(True, alpha=0.3)
    span = "" if spectrum_window is None else f", {spectrum_window[0]:g}-{spectrum_window[1]:g} s"
    ax_f.set_xlabel(f"frequency (Hz){span}")
    if spectrum == "psd":
        _draw_psd(ax_f, series, channel, spectrum_window, rotor_hz)
        ax_f.set_ylabel(f"PSD {unit.strip('()')}^2/Hz")
        ax_f.grid(True, which="both", alpha=0.3)
    else:
        _draw_amplitude(ax_f, series, channel, spectrum_window)
        ax_f.set_ylabel(f"amplitude {unit}")
        ax_f.grid(True, alpha=0.3)
    handles, labels = ax_t.get_legend_handles_labels()
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.9))
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=9, frameon=False,
               bbox_to_anchor=(0.5, 1.0))
    return png_base64(fig)


def step_response_figure(channels: Sequence[str], ref: Result, results: Sequence[tuple[str, Result]],
                         window: tuple[float, float]) -> str:
    """Time histories of ``channels`` over ``window`` (s), two per row, every result over the reference."""
    ncol = 2
    nrow = (len(channels) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(12.0, 2.3 * nrow), squeeze=False, sharex=True)
    for k, ch in enumerate(channels):
        ax = axes[k // ncol][k % ncol]
        r = ref.window(*window)
        ax.plot(r.time, r[ch], **REF_STYLE)
        for i, (label, res) in enumerate(results):
            if ch in res.channels:
                w = res.window(max(window[0], float(res.time[0])), min(window[1], float(res.time[-1])))
                ax.plot(w.time, w[ch], **_series_style(i, label))
        ax.set_ylabel(f"{ch} {ref.units.get(ch, '')}")
        ax.set_xlim(*window)
        ax.grid(True, alpha=0.3)
    for k in range(len(channels), nrow * ncol):
        axes[k // ncol][k % ncol].set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.25 / nrow))
    fig.legend(handles, labels, loc="upper center", ncol=max(1, len(labels)), fontsize=9, frameon=False,
               bbox_to_anchor=(0.5, 1.0))
    return png_base64(fig)


def derivation_cost_figure(records: Sequence[dict]) -> str | None:
    """Derivation time and operation count (after CSE) against the number of DOFs, one line per method."""
    ok = [r for r in records if r.get("status") == "ok" and r.get("n_dof") is not None]
    if not ok:
        return None
    fig, (ax_time, ax_ops) = plt.subplots(1, 2, figsize=(11.0, 3.2))
    methods = sorted({str(r["method"]) for r in ok})
    for i, m in enumerate(methods):
        rows = sorted((r for r in ok if str(r["method"]) == m), key=lambda r: r["n_dof"])
        n = [r["n_dof"] for r in rows]
        style = {"color": _COLORS[i % len(_COLORS)], "marker": "o", "label": m}
        ax_time.plot(n, [r.get("derive_time_s") or np.nan for r in rows], **style)
        ax_ops.plot(n, [r.get("ops_cse") or np.nan for r in rows], **style)
    for ax, what in ((ax_time, "derivation time (s)"), (ax_ops, "operations after CSE")):
        ax.set_xlabel("number of DOFs")
        ax.set_ylabel(what)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    return png_base64(fig)
