"""Running and analysing the loss-of-dynamics study (paper section 4, Fig 12).

The runs (:mod:`.runs`) go through the registry (:func:`harness.run.runner.run_backend`); each is stored
as ``<out_dir>/<study>/<key>.out.gz`` and read back, so that an analysis of stored runs (``--reuse``)
gives the same numbers. The report (:func:`analyse`) has the schema ``kanewt-loss-of-dynamics-1``::

    variant ("full" or "short"), case, created, kanewt_version, window_s [t0, t1], ss_band_hz [f0, f1],
    paper_channels [...]
    models: {key: {label, backend, change, out_file (relative to out_dir; null for OpenFAST),
                   wall_time_s, ttdspss: <ss_metrics>}}         keys: openfast and the study's models
    nrmse: {"reduced_vs_full", "reduced_vs_openfast", "full_vs_openfast",
            "reduced_tower_rotation_vs_full" (when run): {channel: value}}
    errors: {"reduced_vs_full", "full_vs_openfast": {channel: {rms_error, mean_error, ref_range}}}
            (channel units: m, deg, rpm)
    claim: <claim> + damping_basis ("reduced" or "reduced_kicked")
    ablations: [{key, label, change, out_file, wall_time_s, ttdspss: <ss_metrics>,
                 delta: {mean_rel, freq_rel, zeta_rel} (relative to full; null if undefined),
                 nrmse_vs_full: {channel: value}}]
    mechanism: {static_estimate: <static_ss_estimate>, modes: <modal_summary>, findings: [str]}

``<ss_metrics>``: {mean_m, std_m, excited, dominant_freq_hz, damping: {zeta_fit, zeta_logdec,
freq_fit_hz, r_squared, n_extrema} | null, note}. Numbers are SI (m, Hz, damping ratio as a fraction);
non-finite numbers are written as null.

The paper's claim holds if ``|mean_reduced - mean_full| > 0.5 |mean_full|`` and the damping ratios differ
by more than a factor 2 (the reduced model's from ``reduced`` if excited, else from ``reduced_kicked``).
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from harness.atomicio import atomic_write
from harness.paths import REPORTS_DIR
from harness.results import Result, kanewt_version, read_out, write_out
from harness.spec import default_spec
from harness.spec.cases import Case, get_case
from harness.spec.model import TurbineSpec
from harness.studies.loss_of_dynamics.findings import findings
from harness.studies.loss_of_dynamics.metrics import (
    SS_BAND,
    channel_errors,
    channel_nrmse,
    claim,
    delta,
    ss_metrics,
    static_ss_estimate,
)
from harness.studies.loss_of_dynamics.modes import modal_summary
from harness.studies.loss_of_dynamics.runs import FULL, STORE_CHANNELS, Run, StudyConfig
from harness.verify.channels import PAPER_CHANNELS

SCHEMA = "kanewt-loss-of-dynamics-1"


def base_case(config: StudyConfig) -> Case:
    """The study's baseline case (its ``tmax`` applied)."""
    case = get_case(config.case_name)
    return case if config.tmax is None else case.with_sim(tmax=config.tmax)


def run_one(run: Run, spec: TurbineSpec, base: Case, folder: Path, reuse: bool,
            log: Callable[[str], None] = print) -> Result:
    """Simulate ``run`` (or read its stored file with ``reuse``), store its channels, return the stored result."""
    from harness.run.runner import run_backend

    path = folder / f"{run.key}.out.gz"
    if reuse and path.is_file():
        log(f"reuse {path}")
        return read_out(path)
    log(f"run {run.key}: {run.backend} {run.change}")
    res = run_backend(run.backend, run.spec(spec), run.case(base), quiet=True, extra=dict(run.extra))
    res.metadata["study_run"] = run.key
    write_out(res.select([c for c in STORE_CHANNELS if c in res.channels]), path)
    return read_out(path)  # the stored values, so that a --reuse run gives the same numbers


def run_all(out_dir: Path, config: StudyConfig = FULL, reuse: bool = False,
            log: Callable[[str], None] = print) -> dict[str, Result]:
    """Every run of the study, stored in ``out_dir/<config.name>``."""
    folder = Path(out_dir) / config.name
    folder.mkdir(parents=True, exist_ok=True)
    spec, base = default_spec(), base_case(config)
    return {run.key: run_one(run, spec, base, folder, reuse, log) for run in config.runs}


def load_runs(out_dir: Path, config: StudyConfig = FULL) -> dict[str, Result]:
    """The stored runs of a previous study (``out_dir/<config.name>/<key>.out.gz``)."""
    folder = Path(out_dir) / config.name
    return {run.key: read_out(folder / f"{run.key}.out.gz") for run in config.runs}


def _entry(run: Run, res: Result, config: StudyConfig) -> dict[str, Any]:
    """The report entry of one run: what it is, its file, its wall time and its side-to-side metrics."""
    return {"label": run.label, "backend": run.backend, "change": run.change,
            "out_file": f"{config.name}/{run.key}.out.gz", "wall_time_s": res.metadata.get("wall_time_s"),
            "ttdspss": ss_metrics(res, config.window)}


def _nrmse_and_errors(results: dict[str, Result], ref: Result) -> tuple[dict[str, Any], dict[str, Any]]:
    """The report's ``nrmse`` and ``errors`` tables (``ref``: OpenFAST on the paper channels)."""
    nr = {"reduced_vs_full": channel_nrmse(results["reduced"], results["full"]),
          "reduced_vs_openfast": channel_nrmse(results["reduced"], ref),
          "full_vs_openfast": channel_nrmse(results["full"], ref)}
    if "reduced_tower_rotation" in results:
        nr["reduced_tower_rotation_vs_full"] = channel_nrmse(results["reduced_tower_rotation"], results["full"])
    errors = {"reduced_vs_full": channel_errors(results["reduced"], results["full"]),
              "full_vs_openfast": channel_errors(results["full"], ref)}
    return nr, errors


def analyse(results: dict[str, Result], config: StudyConfig = FULL) -> dict[str, Any]:
    """The study's report from its runs (module docstring for the schema)."""
    from harness.results.reference import load_reference

    spec, base = default_spec(), base_case(config)
    ref = load_reference(config.case_name)
    n = results["full"].time.size
    ref = Result(ref.time[:n], {c: ref[c][:n] for c in PAPER_CHANNELS}, {c: ref.units[c] for c in PAPER_CHANNELS})
    models = {"openfast": {"label": "OpenFAST v5.0.0", "backend": "openfast", "change": "reference",
                           "out_file": None, "wall_time_s": None, "ttdspss": ss_metrics(ref, config.window)}}
    models.update({run.key: _entry(run, results[run.key], config) for run in config.models})
    full_ss, red_ss = models["full"]["ttdspss"], models["reduced"]["ttdspss"]
    basis = "reduced" if red_ss["damping"] else "reduced_kicked"
    verdict = claim(red_ss, models[basis]["ttdspss"]["damping"], full_ss)
    verdict["damping_basis"] = basis
    nr, errors = _nrmse_and_errors(results, ref)
    ablations = []
    for run in config.ablations:
        e = _entry(run, results[run.key], config)
        e.update(key=run.key, delta=delta(e["ttdspss"], full_ss),
                 nrmse_vs_full=channel_nrmse(results[run.key], results["full"]))
        ablations.append(e)
    full = results["full"]
    sel = (full.time >= config.window[0]) & (full.time <= config.window[1])
    rpm = float(full["LSSTipVxa"][sel].mean())
    mech = {"static_estimate": static_ss_estimate(spec, full, config.window),
            "modes": modal_summary(spec, base, rpm)}
    report = {"schema": SCHEMA, "variant": config.variant, "case": config.case_name,
              "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"), "kanewt_version": kanewt_version(),
              "window_s": list(config.window), "ss_band_hz": list(SS_BAND), "paper_channels": list(PAPER_CHANNELS),
              "models": models, "nrmse": nr, "errors": errors, "claim": verdict, "ablations": ablations,
              "mechanism": mech}
    mech["findings"] = findings(report)
    return _finite(report)


def study(out_dir: Path | None = None, config: StudyConfig = FULL, reuse: bool = False,
          log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run (or with ``reuse`` re-analyse) the study and write ``<out_dir>/<config.name>.json`` and the run
    files ``<out_dir>/<config.name>/*.out.gz`` (``out_dir`` defaults to ``reports/``); returns the report."""
    out_dir = Path(out_dir) if out_dir is not None else REPORTS_DIR
    report = analyse(run_all(out_dir, config, reuse, log), config)
    path = out_dir / f"{config.name}.json"
    with atomic_write(path) as fh:
        fh.write(json.dumps(report, indent=1) + "\n")
    log(f"wrote {path}")
    return report


def _finite(obj: Any) -> Any:
    """JSON has no inf/NaN: replace them by None."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
