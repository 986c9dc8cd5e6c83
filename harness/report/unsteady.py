"""Report sections of the figures and of the unsteady cases: turbulence, the DLL controller, the wind step.

What a case shows follows from its settings (``[wind] type``, ``[control]``) and the tolerance file's ``kind``
(:func:`case_features`):

* every case: one row per paper channel, time history left and spectrum right (:func:`figures_html`);
* a *turbulent* case (``[wind] type = "turbsim"`` or ``kind = "turbulent"``): Welch PSDs (log-log, up to
  3 Hz, with the 1P and 3P lines of the reference's mean rotor speed) in place of the DFT amplitudes, whose
  height for a broadband record depends on its length; and the damage-equivalent-load table
  (:func:`fatigue_html`, :mod:`harness.verify.fatigue`);
* a case with ServoDyn's Bladed-DLL controller for torque and pitch (``VSContrl = 5``, ``PCMode = 5``, ROSCO
  in region 3): rows for ``BldPitch1``, ``GenPwr`` and ``GenTq`` beside the paper channels;
* a case with an InflowWind uniform wind file (``[wind] type = "uniform"``): the step response, every
  result over the reference from :data:`STEP_BEFORE_S` before to :data:`STEP_AFTER_S` after the steepest
  change of the reference's hub-height wind ``Wind1VelX`` (:func:`step_window`; 30-70 s for the
  ``rosco_step`` case's 10 -> 16 m/s step at 40 s), with peak values and NRMSE over that window
  (:func:`step_html`).

The DEL table is also shown for the controller and uniform-wind cases (their loads are what such cases are
run for); a free decay has none.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from harness.errors import KanewtError
from harness.report import html as H
from harness.report.figures import PSD_FMAX, channel_row, step_response_figure
from harness.results import Result
from harness.verify.channel_metrics import channel_metrics
from harness.verify.compare import Comparison
from harness.verify.spectra import welch_psd
from harness.verify.tolerances import Tolerances, Window

__all__ = ["CONTROLLER_CHANNELS", "STEP_CHANNELS", "STEP_BEFORE_S", "STEP_AFTER_S", "CaseFeatures",
           "case_features", "settings_of", "rotor_frequency_hz", "step_window", "figures_html", "step_html",
           "fatigue_html"]

#: Controller channels of the region-3 comparison (ServoDyn: blade-1 pitch, electrical power, torque).
CONTROLLER_CHANNELS = ("BldPitch1", "GenPwr", "GenTq")
#: Channels of the wind-step response figure, in order.
STEP_CHANNELS = ("Wind1VelX", "LSSTipVxa", "BldPitch1", "GenTq", "GenPwr", "TTDspFA", "OoPDefl1", "TwrBsMyt")
#: Step-response window: seconds before and after the steepest change of the hub-height wind.
STEP_BEFORE_S = 10.0
STEP_AFTER_S = 30.0
#: Smallest hub-height wind change (m/s) over the record treated as a step.
STEP_MIN_CHANGE = 0.5


@dataclass(frozen=True)
class CaseFeatures:
    """What kind of record a case produces (see the module docstring)."""

    wind_type: str = "steady"  # steady | uniform | turbsim
    turbulent: bool = False
    dll_control: bool = False
    free_decay: bool = False

    @property
    def uniform_wind(self) -> bool:
        return self.wind_type == "uniform"

    @property
    def shows_fatigue(self) -> bool:
        return not self.free_decay and (self.turbulent or self.dll_control or self.wind_type != "steady")

    def info_channels(self, paper: Sequence[str]) -> list[str]:
        """Channels of the informational metrics: the paper's, plus the hub wind and the controller's."""
        extra = (["Wind1VelX"] if self.wind_type != "steady" else []) + (
            list(CONTROLLER_CHANNELS) if self.dll_control else [])
        return list(paper) + [c for c in extra if c not in paper]


def settings_of(ref: Result, results: Sequence[Result], settings: Mapping[str, Any] | None = None
                ) -> Mapping[str, Any] | None:
    """The case in file form: ``settings``, else a result's ``case_settings``, else the reference's
    ``case_config`` (its ``case.json``)."""
    if settings is not None:
        return settings
    for r in results:
        cs = r.metadata.get("case_settings")
        if isinstance(cs, Mapping):
            return cs
    cfg = ref.metadata.get("case_config") or ref.metadata.get("case_settings")
    return cfg if isinstance(cfg, Mapping) else None


def case_features(kind: str, settings: Mapping[str, Any] | None) -> CaseFeatures:
    """Features of a case from its tolerance ``kind`` and its settings (file form; missing keys: defaults)."""
    wind = (settings or {}).get("wind") or {}
    control = (settings or {}).get("control") or {}
    wind_type = str(wind.get("type", "steady")) if isinstance(wind, Mapping) else "steady"
    dll = isinstance(control, Mapping) and control.get("VSContrl") == 5 and control.get("PCMode") == 5
    return CaseFeatures(wind_type=wind_type, turbulent=kind == "turbulent" or wind_type == "turbsim",
                        dll_control=bool(dll), free_decay=kind == "free_decay")


def rotor_frequency_hz(ref: Result, window: tuple[float, float]) -> float | None:
    """1P (Hz): the mean ``RotSpeed`` (else ``LSSTipVxa``) of the reference over ``window``, in rpm / 60."""
    for ch in ("RotSpeed", "LSSTipVxa"):
        if ch in ref.channels:
            w = ref.window(*window)
            rpm = float(np.mean(w[ch])) if w.n_samples else math.nan
            return abs(rpm) / 60.0 if math.isfinite(rpm) and rpm != 0 else None
    return None


def step_window(ref: Result, before: float = STEP_BEFORE_S, after: float = STEP_AFTER_S
                ) -> tuple[float, float] | None:
    """``[t* - before, t* + after]`` (s) inside the record, ``t*`` the whole second nearest the start of the
    steepest sample-to-sample rise or fall of the reference's ``Wind1VelX`` (the first, on a linear ramp);
    None without that channel or when it changes by less than :data:`STEP_MIN_CHANGE` m/s."""
    if "Wind1VelX" not in ref.channels or ref.n_samples < 3:
        return None
    v = ref["Wind1VelX"]
    if float(np.max(v) - np.min(v)) < STEP_MIN_CHANGE:
        return None
    slope = np.abs(np.diff(v) / np.diff(ref.time))
    t_star = float(round(float(ref.time[int(np.argmax(slope))])))
    t0, t1 = max(float(ref.time[0]), t_star - before), min(float(ref.time[-1]), t_star + after)
    return (t0, t1) if t1 > t0 else None


# ============================================================================ figures
def _spectrum_window(ref: Result, results: Sequence[tuple[str, Result]], window: Window
                     ) -> tuple[tuple[float, float], str]:
    end = max((float(r.time[-1]) for _, r in results), default=float(ref.time[-1]))
    end = min(end, float(ref.time[-1]))
    resolved = window.resolve(float(ref.time[0]), end)
    if isinstance(resolved, str):
        return (float(ref.time[0]), end), f" (spectrum window {window} does not fit the record: whole record used)"
    return resolved, ""


def _psd_resolution(ref: Result, channel: str, span: tuple[float, float]) -> float:
    """Frequency step (Hz) of the reference's Welch PSD over ``span`` (its default segment length)."""
    w = ref.window(*span)
    if w.n_samples < 16:
        return math.nan
    f, _ = welch_psd(w[channel], w.dt)
    return float(f[1] - f[0])


def _rows(channels: Sequence[str], ref: Result, results: Sequence[tuple[str, Result]],
          span: tuple[float, float], note: str, psd_rotor: float | None, psd: bool) -> str:
    parts = []
    for ch in channels:
        if ch not in ref.channels:
            parts.append(f'<p class="note">{H.esc(ch)}: not in the reference.</p>')
            continue
        shown = [(b, r) for b, r in results if ch in r.channels and r.units.get(ch) == ref.units[ch]]
        lacking = [b for b, r in results if (b, r) not in shown]
        if psd:
            p1 = f"1P = {psd_rotor:.3g} Hz, " if psd_rotor else ""
            spec = (f"Welch PSD {span[0]:g}-{span[1]:g} s (Hann window, 50 % overlap, resolution "
                    f"{_psd_resolution(ref, ch, span):.3g} Hz; log-log up to {PSD_FMAX:g} Hz, {p1}dotted lines "
                    "at 1P and 3P)")
        else:
            spec = f"amplitude spectrum {span[0]:g}-{span[1]:g} s, mean removed"
        cap = f"{ch} {ref.units[ch]}: time history (left) and {spec} (right){note}."
        if lacking:
            cap += f" Not shown (channel missing or in other units): {', '.join(lacking)}."
        img = channel_row(ch, ref, shown, span, spectrum="psd" if psd else "amplitude", rotor_hz=psd_rotor)
        parts.append(f'<h3 id="fig-{H.esc(ch)}">{H.esc(ch)}</h3>')
        parts.append(H.img(img, f"{ch} time history and {'PSD' if psd else 'spectrum'}", cap))
    return "".join(parts)


def figures_html(case: str, ref: Result, results: Sequence[tuple[str, Result]], tol: Tolerances,
                 features: CaseFeatures) -> str:
    """The figure rows: paper channels, then (DLL control) the controller channels."""
    span, note = _spectrum_window(ref, results, tol.case(case).spectrum_window)
    rotor = rotor_frequency_hz(ref, span) if features.turbulent else None
    body = ""
    if features.turbulent:
        body += ("<p>Turbulent inflow: spectra are Welch power spectral densities (the DFT amplitude of a "
                 "broadband record depends on its length; a PSD does not).</p>")
    body += _rows(tol.paper_channels, ref, results, span, note, rotor, features.turbulent)
    if features.dll_control:
        body += ("<h3>Controller channels (Bladed-DLL torque and pitch control)</h3>"
                 "<p>Blade-1 pitch, generator power and torque, the region-3 comparison.</p>")
        body += _rows(CONTROLLER_CHANNELS, ref, results, span, note, rotor, features.turbulent)
    return body


# ============================================================================ wind step
def _step_rows(ref: Result, results: Sequence[tuple[str, Result]], channels: Sequence[str],
               window: tuple[float, float]) -> tuple[list[list[Any]], list[str]]:
    rows: list[list[Any]] = []
    r_win = ref.window(*window)
    for backend, res in results:
        if float(res.time[0]) > window[0] or float(res.time[-1]) < window[1]:
            continue  # a shorter record (the CI length) does not cover the step
        for ch in channels:
            if ch not in res.channels or res.units.get(ch) != ref.units[ch]:
                continue
            try:
                m = channel_metrics(res, ref, ch, window=window)
            except KanewtError:
                continue
            w = res.window(*window)
            peak, ref_peak = float(np.max(w[ch])), float(np.max(r_win[ch]))
            rows.append([backend, ch, ref.units[ch], ref_peak, peak, peak - ref_peak, float(np.min(r_win[ch])),
                         float(np.min(w[ch])), m["nrmse"], m["max_abs_error"]])
    return rows, ["info"] * len(rows)


def step_html(ref: Result, results: Sequence[tuple[str, Result]]) -> str:
    """The wind-step response figure and table, or a note when the reference has no step."""
    window = step_window(ref)
    if window is None:
        return ('<p class="note">No step in the reference hub-height wind (Wind1VelX changes by less than '
                f"{STEP_MIN_CHANGE:g} m/s, or is not written).</p>")
    channels = [c for c in STEP_CHANNELS if c in ref.channels]
    img = step_response_figure(channels, ref, results, window)
    body = (f"<p>Response to the change of the hub-height wind: {window[0]:g}-{window[1]:g} s "
            f"({STEP_BEFORE_S:g} s before to {STEP_AFTER_S:g} s after the steepest change of Wind1VelX).</p>")
    body += H.img(img, "wind step response", f"Step response {window[0]:g}-{window[1]:g} s: "
                  + ", ".join(channels) + "; OpenFAST solid black.")
    rows, classes = _step_rows(ref, results, channels, window)
    if rows:
        body += H.table(["backend", "channel", "unit", "max ref", "max", "max - max ref", "min ref", "min",
                         f"NRMSE {window[0]:g}-{window[1]:g} s", "max |e|"], rows, classes, table_id="step")
        body += ('<p class="note">NRMSE over the step window, normalised by the reference range over its whole '
                 "record (as everywhere in kanewt).</p>")
    return body


# ============================================================================ damage-equivalent loads
def fatigue_html(comps: Mapping[str, Comparison]) -> str:
    """The DEL table of every comparison; rows coloured by a declared ``del_rel_error`` check, if any."""
    rows: list[list[Any]] = []
    classes: list[str] = []
    for comp in comps.values():
        status = {o.channel: o.status for o in comp.checks if o.metric == "del_rel_error"
                  and o.window == f"{comp.window[0]:g}:{comp.window[1]:g}"}
        for r in comp.fatigue:
            rows.append([comp.backend, r["channel"], r["units"], r["wohler_m"], r["n_eq"], r["ref_del"], r["del"],
                         r["del_rel_error"], f"{r['t_start']:g}-{r['t_end']:g}"])
            classes.append(status.get(r["channel"], "info"))
    if not rows:
        return ('<p class="note">No damage-equivalent loads: the results and the reference share none of the '
                "tower-base, blade-root or shaft moment channels.</p>")
    intro = ("<p>Damage-equivalent loads DEL = (sum n_i S_i^m / N_eq)^(1/m): rainflow ranges S_i (ASTM E1049-85, "
             "half cycles counted 0.5), N_eq = 1 Hz x record length, Wöhler exponent m = 4 for the tower base "
             "and shaft, 10 for the blade root (harness/verify/fatigue.py).</p>")
    return intro + H.table(["backend", "channel", "unit", "m", "N_eq", "DEL OpenFAST", "DEL", "rel. error",
                            "window (s)"], rows, classes, table_id="fatigue")
