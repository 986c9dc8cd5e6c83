"""The loss-of-dynamics study (paper section 4, Fig 12): reduced literature model vs kane_native vs OpenFAST.

Runs (case ``rated_steady``, 100 s each, written as ``reports/loss_of_dynamics/<key>.out.gz``):

* ``full``: kane_native with all 16 DOFs (reproduces OpenFAST, NRMSE < 0.3 %);
* ``reduced``: the 5-DOF literature model (:mod:`backends.reduced`);
* ``reduced_kicked``: the same with an initial side-to-side tower-top displacement ``TTDspSS = -0.05 m``,
  to measure the reduced model's own side-to-side damping (in ``rated_steady`` nothing excites it);
* ``reduced_tower_rotation``: the reduced model plus the tower-top rotation (inverse ablation);
* ablations of kane_native, one assumption of the reduced model at a time: constant rotor speed
  (GenDOF off), no yaw, no drivetrain torsion, no second modes (FlapDOF2, TwFADOF2, TwSSDOF2 off), no edge
  modes, no axial shortening, no shaft tilt and precone; and all of these together.

Metrics (``harness.verify.metrics``) on ``TTDspSS`` over ``t = 20..100 s``: mean, standard deviation, dominant
frequency (largest spectral peak) and the damping ratio of the side-to-side oscillation from
``damping_from_decay`` band-passed to ``0.2..0.45 Hz`` around the tower side-to-side frequency (least-squares
fit of a damped sinusoid; the logarithmic decrement is reported too). A signal whose standard deviation
is below ``1e-9 m`` is *not excited*: no frequency or damping is defined. The other paper channels are
compared by NRMSE over the whole record, ``RMS(x - x_ref) / (max - min of x_ref)`` with the full model
(or OpenFAST) as the reference.

The paper's claim holds if ``|mean_reduced - mean_full| > 0.5 |mean_full|`` and the damping ratios differ
by more than a factor 2 (the reduced model's from ``reduced`` if excited, else from ``reduced_kicked``).

``python -m backends.reduced.loss [--reuse] [--out DIR]`` runs the study (about 10 min of CPU; use
``nice -n 10``) and writes ``DIR/loss_of_dynamics.json`` (schema :data:`SCHEMA`, see :func:`study`).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from harness.errors import KanewtError
from harness.results import Result, kanewt_version, read_out, write_out
from harness.spec import default_spec
from harness.spec.cases import Case, get_case
from harness.spec.model import TurbineSpec
from harness.verify.decay import damping_from_decay
from harness.verify.metrics import nrmse
from harness.verify.spectra import dominant_frequency

SCHEMA = "kanewt-loss-of-dynamics-1"
PAPER = ("OoPDefl1", "IPDefl1", "TTDspFA", "TTDspSS", "NacYaw", "LSSTipVxa")
WINDOW = (20.0, 100.0)
SS_BAND = (0.2, 0.45)
NOT_EXCITED_STD = 1e-9
KICK_TTDSPSS = -0.05
STORE_CHANNELS = PAPER + (
    "Azimuth",
    "RotSpeed",
    "Q_TFA1",
    "Q_TSS1",
    "Q_B1F1",
    "RtAeroCp",
    "RtAeroCt",
    "RtAeroFxh",
    "RtAeroMxh",
    "GenTq",
)
REPO = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Run:
    """One simulation of the study: backend, how the case and spec differ from the baseline, options."""

    key: str
    label: str
    backend: str
    dofs_off: tuple[str, ...] = ()
    extra: dict[str, str] = field(default_factory=dict)
    flat_rotor: bool = False  # ShftTilt = 0 and PreCone = 0
    initial: dict[str, float] = field(default_factory=dict)
    change: str = ""

    def case(self, base: Case) -> Case:
        case = base
        if self.dofs_off:
            case = dataclasses.replace(case, dofs={**case.dofs, **dict.fromkeys(self.dofs_off, False)})
        if self.initial:
            case = dataclasses.replace(case, initial=dataclasses.replace(case.initial, **self.initial))
        return case

    def spec(self, base: TurbineSpec) -> TurbineSpec:
        if not self.flat_rotor:
            return base
        return dataclasses.replace(
            base,
            nacelle=dataclasses.replace(base.nacelle, ShftTilt=0.0),
            rotor=dataclasses.replace(base.rotor, PreCone=(0.0,) * len(base.rotor.PreCone)),
        )


_SECOND = ("FlapDOF2", "TwFADOF2", "TwSSDOF2")
ABLATIONS: tuple[Run, ...] = (
    Run("no_gen_dof", "constant rotor speed", "kane_native", ("GenDOF",), change="GenDOF = false"),
    Run("no_yaw", "no nacelle yaw", "kane_native", ("YawDOF",), change="YawDOF = false"),
    Run("no_drivetrain", "no drivetrain torsion", "kane_native", ("DrTrDOF",), change="DrTrDOF = false"),
    Run(
        "no_second_modes",
        "first modes only",
        "kane_native",
        _SECOND,
        change="FlapDOF2 = TwFADOF2 = TwSSDOF2 = false",
    ),
    Run("no_edge", "no edge modes", "kane_native", ("EdgeDOF",), change="EdgeDOF = false"),
    Run(
        "no_axial_shortening",
        "no axial shortening",
        "kane_native",
        extra={"axial_shortening": "false"},
        change="kane_native axial_shortening = false",
    ),
    Run(
        "no_tilt_precone",
        "no shaft tilt, no precone",
        "kane_native",
        flat_rotor=True,
        change="ShftTilt = 0, PreCone = 0",
    ),
    Run(
        "all_switchable",
        "all of the above",
        "kane_native",
        ("GenDOF", "YawDOF", "DrTrDOF", "EdgeDOF", *_SECOND),
        extra={"axial_shortening": "false"},
        flat_rotor=True,
        change="every switch above at once",
    ),
)
MODELS: tuple[Run, ...] = (
    Run("full", "kane_native (16 DOFs)", "kane_native", change="none (baseline)"),
    Run("reduced", "reduced literature model (5 DOFs)", "reduced", change="the literature model"),
    Run(
        "reduced_kicked",
        "reduced, initial TTDspSS = -0.05 m",
        "reduced",
        initial={"TTDspSS": KICK_TTDSPSS},
        change="initial TTDspSS = -0.05 m",
    ),
    Run(
        "reduced_tower_rotation",
        "reduced + tower-top rotation",
        "reduced",
        extra={"tower_rotation": "true"},
        change="tower-top rotation restored",
    ),
)


# ====================================================================== metrics
def ss_metrics(
    result: Result, window: tuple[float, float] = WINDOW, band: tuple[float, float] = SS_BAND
) -> dict[str, Any]:
    """Mean, spread, dominant frequency and damping of ``TTDspSS`` over ``window`` (module docstring).
    Keys: ``mean_m``, ``std_m``, ``excited``, ``dominant_freq_hz``, ``damping`` (``zeta_fit``,
    ``zeta_logdec``, ``freq_fit_hz``, ``r_squared``, ``n_extrema``) or None, ``note``."""
    t = result.time
    sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    tt, x = t[sel], result["TTDspSS"][sel]
    out: dict[str, Any] = {
        "mean_m": float(x.mean()),
        "std_m": float(x.std()),
        "excited": bool(x.std() >= NOT_EXCITED_STD),
        "dominant_freq_hz": None,
        "damping": None,
        "note": "",
    }
    if not out["excited"]:
        out["note"] = (
            f"not excited: std {x.std():.2e} m < {NOT_EXCITED_STD:g} m; no frequency or damping defined"
        )
        return out
    dt = float(np.median(np.diff(tt)))
    out["dominant_freq_hz"] = float(dominant_frequency(x, dt))
    try:
        fit = damping_from_decay(tt, x, band=band)
    except KanewtError as exc:
        out["note"] = f"no damping estimate: {exc}"
        return out
    out["damping"] = {
        "zeta_fit": fit.fit.zeta,
        "zeta_logdec": fit.logdec.zeta,
        "freq_fit_hz": fit.fit.frequency_hz,
        "r_squared": fit.r_squared,
        "n_extrema": fit.n_extrema,
    }
    return out


def channel_nrmse(result: Result, ref: Result, channels: tuple[str, ...] = PAPER) -> dict[str, float]:
    """NRMSE of each channel over the common record, normalised by the reference's range over its whole
    record (a constant reference of range 0 gives ``inf`` unless the error is 0 too)."""
    n = min(result.time.size, ref.time.size)
    if not np.allclose(result.time[:n], ref.time[:n], atol=1e-9):
        raise KanewtError("channel_nrmse: the results must share their output times")
    out: dict[str, float] = {}
    for ch in channels:
        r = ref[ch]
        rng = float(r.max() - r.min())
        err = result[ch][:n] - r[:n]
        if rng > 0:
            out[ch] = float(nrmse(result[ch][:n], r[:n], rng))
        else:
            out[ch] = 0.0 if not np.any(err) else math.inf
    return out


def channel_errors(
    result: Result, ref: Result, channels: tuple[str, ...] = PAPER
) -> dict[str, dict[str, float]]:
    """Absolute error statistics over the common record: ``rms_error``, ``mean_error`` (``mean(x - ref)``) and
    the reference's range ``ref_range`` (channel units), per channel."""
    n = min(result.time.size, ref.time.size)
    out: dict[str, dict[str, float]] = {}
    for ch in channels:
        e = result[ch][:n] - ref[ch][:n]
        out[ch] = {
            "rms_error": float(np.sqrt(np.mean(e * e))),
            "mean_error": float(e.mean()),
            "ref_range": float(ref[ch].max() - ref[ch].min()),
        }
    return out


def claim(
    reduced: dict[str, Any], reduced_damping: dict[str, Any] | None, full: dict[str, Any]
) -> dict[str, Any]:
    """The paper's claim from the side-to-side metrics: mean off by > 50 % of the full model's and damping
    ratio off by > 2x. ``reduced_damping`` is the damping dict used for the reduced model."""
    mf, mr = full["mean_m"], reduced["mean_m"]
    rel = abs(mr - mf) / abs(mf) if mf != 0 else math.inf
    zf = full["damping"]["zeta_fit"] if full["damping"] else None
    zr = reduced_damping["zeta_fit"] if reduced_damping else None
    factor = max(zr / zf, zf / zr) if zf and zr and zf > 0 and zr > 0 else None
    return {
        "mean_rel_diff": rel,
        "mean_holds": rel > 0.5,
        "zeta_full": zf,
        "zeta_reduced": zr,
        "damping_factor": factor,
        "damping_holds": factor is not None and factor > 2.0,
        "holds": rel > 0.5 and factor is not None and factor > 2.0,
    }


def static_ss_estimate(
    spec: TurbineSpec, full: Result, window: tuple[float, float] = WINDOW
) -> dict[str, float]:
    """The side-to-side mean from the rotor torque alone: the aerodynamic torque ``M_x`` about the shaft
    reaches the first side-to-side mode only through the tower-top slope, ``Q_TSS1 = phi'_SS1(top) M_x``, so
    ``TTDspSS ~ -phi_SS1(top) phi'_SS1(top) M_x / k_SS1`` (``k_SS1`` without gravity softening)."""
    from harness.physics.structure import turbine_parameters

    tp = turbine_parameters(spec).tower
    t = full.time
    sel = (t >= window[0]) & (t <= window[1])
    mx = float(full["RtAeroMxh"][sel].mean())
    q_tss = tp.dphi_ss_top[0] * mx / tp.k_ss[0, 0]
    return {
        "rotor_torque_Nm": mx,
        "dphi_ss_top_per_m": float(tp.dphi_ss_top[0]),
        "k_ss1_N_per_m": float(tp.k_ss[0, 0]),
        "q_tss1_m": float(q_tss),
        "ttdspss_m": float(-tp.phi_ss_top[0] * q_tss),
        "ttdspss_full_mean_m": float(full["TTDspSS"][sel].mean()),
    }


def _ss_mode(a: np.ndarray, names: list[str]) -> dict[str, Any] | None:
    """The oscillatory eigenpair of the state matrix ``a`` whose shape is dominated by ``TSS1``."""
    n = len(names)
    lam, vec = np.linalg.eig(a)
    best = None
    for lk, vk in zip(lam, vec.T, strict=True):
        if lk.imag <= 0:
            continue
        shape = np.abs(vk[:n])
        shape = shape / shape.max()
        if names[int(np.argmax(shape))] != "TSS1":
            continue
        mode = {
            "frequency_hz": float(abs(lk) / (2 * math.pi)),
            "damping_ratio": float(-lk.real / abs(lk)),
            "participation": {nm: float(v) for nm, v in zip(names, shape, strict=True) if v >= 0.05},
        }
        if best is None or mode["frequency_hz"] < best["frequency_hz"]:
            best = mode
    return best


def ss_mode_with_generator(
    spec: TurbineSpec, case: Case, rotor_rpm: float, rel_step: float = 1e-6
) -> dict[str, Any] | None:
    """kane_native's side-to-side mode with ServoDyn's loads but no aerodynamics: the state matrix of
    ``M du/dt = f(q, u, loads(q, u))`` with the generator torque law (``simple_vs``) and the yaw
    spring, by central differences about zero deflection at rotor speed ``rotor_rpm``. In region 2 1/2 the
    torque ramp ``dT/dw_gen`` acts on the generator's speed relative to the nacelle, which the tower-top
    roll changes: a reaction torque on the nacelle that damps the roll."""
    from backends.kane_native.simulate import build, servo_loads
    from harness.physics.controller.simple_vs import SimpleVSController, generator_torque_fn
    from harness.spec.dofs import DOF_NAMES, I_GEAZ, NDOF

    model = build(spec, case).model
    loads = servo_loads(model, generator_torque_fn(spec, case.vscontrl))
    act = model.active
    n = act.size
    q0, u0 = np.zeros(NDOF), np.zeros(NDOF)
    u0[I_GEAZ] = rotor_rpm * math.pi / 30.0

    def g(x: np.ndarray) -> np.ndarray:
        q, u = q0.copy(), u0.copy()
        q[act], u[act] = x[:n], x[n:]
        udot, _ = model.accelerations(q, u, loads(0.0, q, u, model.kinematics(q, u)))
        return np.concatenate([u[act], udot[act]])

    x0 = np.concatenate([q0[act], u0[act]])
    a = np.empty((2 * n, 2 * n))
    for k in range(2 * n):
        h = rel_step * max(1.0, abs(x0[k]))
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        a[:, k] = (g(xp) - g(xm)) / (2 * h)
    mode = _ss_mode(a, [DOF_NAMES[i] for i in act])
    if mode is not None:
        ctrl = SimpleVSController.from_spec(spec)
        w = abs(model.gbr) * u0[I_GEAZ]
        dw = 1e-6 * w
        mode["rotor_rpm"] = float(rotor_rpm)
        mode["gen_torque_slope_Nms"] = float((ctrl.torque(1.0, w + dw) - ctrl.torque(1.0, w - dw)) / (2 * dw))
    return mode


def modal_summary(spec: TurbineSpec, case: Case, rotor_rpm: float) -> dict[str, Any]:
    """Side-to-side modes without aerodynamics:

    * ``full_structural``: kane_native linearized about the case's operating point (``backends.kane_native.
      linearize.modes``: structure only, no generator torque);
    * ``full_generator``, ``full_generator_region3``: with the generator torque law at ``rotor_rpm`` (the
      coupled run's mean rotor speed, region 2 1/2 for ``rated_steady``) and at the case's initial speed
      (above rated generator speed: constant torque, no damping from the generator);
      :func:`ss_mode_with_generator`;
    * ``reduced_structural``: the reduced model's closed form ``f = sqrt(k/m) / 2 pi``,
      ``zeta = c / (2 sqrt(k m))`` (its side-to-side DOF is uncoupled).
    """
    from backends.kane_native.linearize import state_matrix
    from backends.kane_native.simulate import build
    from backends.reduced.model import ReducedModel
    from harness.physics.structure import turbine_parameters
    from harness.spec.dofs import DOF_NAMES, I_GEAZ, NDOF

    setup = build(spec, case)
    q0, u0 = np.zeros(NDOF), np.zeros(NDOF)
    u0[I_GEAZ] = setup.x0[NDOF + I_GEAZ]
    a = state_matrix(setup.model, q0, u0)
    full = _ss_mode(a, [DOF_NAMES[i] for i in setup.model.active])
    model = ReducedModel.from_case(turbine_parameters(spec), case)
    mm = model.mass(np.zeros(5), 0.0)
    tp = model.params.tower
    k, c, m = tp.k_ss[0, 0], tp.c_ss[0, 0], float(mm[1, 1])
    return {
        "operating_rotor_rpm": float(rotor_rpm),
        "full_structural": full,
        "full_generator": ss_mode_with_generator(spec, case, rotor_rpm),
        "full_generator_region3": ss_mode_with_generator(spec, case, case.initial.RotSpeed),
        "reduced_structural": {
            "frequency_hz": math.sqrt(k / m) / (2 * math.pi),
            "damping_ratio": float(c / (2 * math.sqrt(k * m))),
            "generalized_mass_kg": m,
        },
    }


# ====================================================================== running
def _store(result: Result, path: Path) -> None:
    keep = [c for c in STORE_CHANNELS if c in result.channels]
    write_out(result.select(keep), path)


def run_one(
    run: Run, spec: TurbineSpec, base: Case, folder: Path, reuse: bool, log: Callable[[str], None] = print
) -> Result:
    """Simulate ``run`` (or read its stored file with ``reuse``), store its channels, return the result."""
    from harness.run.runner import run_backend

    path = folder / f"{run.key}.out.gz"
    if reuse and path.is_file():
        log(f"reuse {path}")
        return read_out(path)
    case = run.case(base)
    log(f"run {run.key}: {run.backend} {run.change}")
    res = run_backend(run.backend, run.spec(spec), case, quiet=True, extra=dict(run.extra))
    res.metadata["study_run"] = run.key
    _store(res, path)
    return read_out(path)  # the stored values, so that a --reuse run gives the same numbers


def run_all(
    out_dir: Path, reuse: bool = False, case_name: str = "rated_steady", log: Callable[[str], None] = print
) -> dict[str, Result]:
    """Every run of the study (:data:`MODELS` and :data:`ABLATIONS`), stored in
    ``out_dir/loss_of_dynamics``."""
    folder = Path(out_dir) / "loss_of_dynamics"
    folder.mkdir(parents=True, exist_ok=True)
    spec, base = default_spec(), get_case(case_name)
    return {run.key: run_one(run, spec, base, folder, reuse, log) for run in MODELS + ABLATIONS}


def load_runs(out_dir: Path) -> dict[str, Result]:
    """The stored runs of a previous study (``out_dir/loss_of_dynamics/<key>.out.gz``)."""
    folder = Path(out_dir) / "loss_of_dynamics"
    return {run.key: read_out(folder / f"{run.key}.out.gz") for run in MODELS + ABLATIONS}


def analyse(results: dict[str, Result], case_name: str = "rated_steady") -> dict[str, Any]:
    """The study's report from its runs (see :func:`study` for the schema)."""
    from harness.results.reference import load_reference

    spec, base = default_spec(), get_case(case_name)
    ref = load_reference(case_name)
    n = results["full"].time.size
    ref = Result(ref.time[:n], {c: ref[c][:n] for c in PAPER}, {c: ref.units[c] for c in PAPER})

    def entry(run: Run) -> dict[str, Any]:
        res = results[run.key]
        return {
            "label": run.label,
            "backend": run.backend,
            "change": run.change,
            "out_file": f"loss_of_dynamics/{run.key}.out.gz",
            "wall_time_s": res.metadata.get("wall_time_s"),
            "ttdspss": ss_metrics(res),
        }

    models = {
        "openfast": {
            "label": "OpenFAST v5.0.0",
            "backend": "openfast",
            "change": "reference",
            "out_file": None,
            "wall_time_s": None,
            "ttdspss": ss_metrics(ref),
        }
    }
    models.update({run.key: entry(run) for run in MODELS})
    full_ss = models["full"]["ttdspss"]
    red_ss = models["reduced"]["ttdspss"]
    basis = "reduced" if red_ss["damping"] else "reduced_kicked"
    verdict = claim(red_ss, models[basis]["ttdspss"]["damping"], full_ss)
    verdict["damping_basis"] = basis
    nr = {
        "reduced_vs_full": channel_nrmse(results["reduced"], results["full"]),
        "reduced_vs_openfast": channel_nrmse(results["reduced"], ref),
        "full_vs_openfast": channel_nrmse(results["full"], ref),
        "reduced_tower_rotation_vs_full": channel_nrmse(results["reduced_tower_rotation"], results["full"]),
    }
    errors = {
        "reduced_vs_full": channel_errors(results["reduced"], results["full"]),
        "full_vs_openfast": channel_errors(results["full"], ref),
    }
    ablations = []
    for run in ABLATIONS:
        e = entry(run)
        e["key"] = run.key
        e["delta"] = _delta(e["ttdspss"], full_ss)
        e["nrmse_vs_full"] = channel_nrmse(results[run.key], results["full"])
        ablations.append(e)
    full = results["full"]
    sel = (full.time >= WINDOW[0]) & (full.time <= WINDOW[1])
    rpm = float(full["LSSTipVxa"][sel].mean())
    mech = {"static_estimate": static_ss_estimate(spec, full), "modes": modal_summary(spec, base, rpm)}
    report = {
        "schema": SCHEMA,
        "case": case_name,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "kanewt_version": kanewt_version(),
        "window_s": list(WINDOW),
        "ss_band_hz": list(SS_BAND),
        "paper_channels": list(PAPER),
        "models": models,
        "nrmse": nr,
        "errors": errors,
        "claim": verdict,
        "ablations": ablations,
        "mechanism": mech,
    }
    mech["findings"] = findings(report)
    return _finite(report)


def study(
    out_dir: Path | None = None,
    reuse: bool = False,
    case_name: str = "rated_steady",
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run the study and write ``<out_dir>/loss_of_dynamics.json`` and ``<out_dir>/loss_of_dynamics/*.out.gz``
    (``out_dir`` defaults to ``<repo>/reports``).

    JSON schema (``"schema": "kanewt-loss-of-dynamics-1"``)::

        case, created, kanewt_version, window_s [t0, t1], ss_band_hz [f0, f1], paper_channels [...]
        models: {key: {label, backend, change, out_file (relative to out_dir; null for OpenFAST),
                       wall_time_s, ttdspss: <ss_metrics>}}         keys: openfast, full, reduced,
                                                                    reduced_kicked, reduced_tower_rotation
        nrmse: {"reduced_vs_full", "reduced_vs_openfast", "full_vs_openfast",
                "reduced_tower_rotation_vs_full": {channel: value}}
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
    """
    out_dir = Path(out_dir) if out_dir is not None else REPO / "reports"
    report = analyse(run_all(out_dir, reuse, case_name, log), case_name)
    path = out_dir / "loss_of_dynamics.json"
    path.write_text(json.dumps(report, indent=1) + "\n")
    log(f"wrote {path}")
    return report


def _delta(m: dict[str, Any], ref: dict[str, Any]) -> dict[str, float | None]:
    def rel(a, b):
        return None if a is None or b is None or b == 0 else (a - b) / abs(b)

    za = m["damping"]["zeta_fit"] if m["damping"] else None
    zb = ref["damping"]["zeta_fit"] if ref["damping"] else None
    return {
        "mean_rel": rel(m["mean_m"], ref["mean_m"]),
        "freq_rel": rel(m["dominant_freq_hz"], ref["dominant_freq_hz"]),
        "zeta_rel": rel(za, zb),
    }


def _finite(obj: Any) -> Any:
    """JSON has no inf/NaN: replace them by None."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def findings(report: dict[str, Any]) -> list[str]:
    """Plain-language statements generated from the numbers of ``report`` (no fixed conclusions)."""
    m = report["models"]
    c = report["claim"]
    out = []
    full, red = m["full"]["ttdspss"], m["reduced"]["ttdspss"]
    out.append(
        f"TTDspSS mean over {report['window_s'][0]:g}-{report['window_s'][1]:g} s: "
        f"full {full['mean_m']:.4f} m, "
        f"OpenFAST {m['openfast']['ttdspss']['mean_m']:.4f} m, reduced {red['mean_m']:.2e} m "
        f"(relative difference {c['mean_rel_diff']:.0%})."
    )
    if not red["excited"]:
        out.append(
            "In the reduced model nothing excites the side-to-side mode in this case: the decaying "
            "side-to-side oscillation of the full model is absent."
        )
    if c["damping_factor"] is not None:
        out.append(
            f"Side-to-side damping ratio: full {c['zeta_full']:.4f}, reduced ({c['damping_basis']}) "
            f"{c['zeta_reduced']:.4f}: factor {c['damping_factor']:.2f}."
        )
    rot = m["reduced_tower_rotation"]["ttdspss"]
    out.append(
        f"Restoring only the tower-top rotation in the reduced model gives a mean of {rot['mean_m']:.4f} m"
        + (f" and a damping ratio of {rot['damping']['zeta_fit']:.4f}" if rot["damping"] else "")
        + "."
    )
    est = report["mechanism"]["static_estimate"]
    out.append(
        f"Static estimate from the rotor torque through the tower-top slope: {est['ttdspss_m']:.4f} m "
        f"(full model mean {est['ttdspss_full_mean_m']:.4f} m)."
    )
    md = report["mechanism"]["modes"]
    if md["full_structural"] and md["full_generator"] and md["full_generator_region3"]:
        gen = md["full_generator"]
        out.append(
            f"Linearized kane_native side-to-side mode without aerodynamics: damping ratio "
            f"{md['full_structural']['damping_ratio']:.4f} (structure only), "
            f"{gen['damping_ratio']:.4f} with the generator torque law at {gen['rotor_rpm']:.2f} rpm "
            f"(torque slope {gen['gen_torque_slope_Nms']:.0f} N m s/rad on the HSS), "
            f"{md['full_generator_region3']['damping_ratio']:.4f} at "
            f"{md['full_generator_region3']['rotor_rpm']:.2f} rpm "
            f"(slope {md['full_generator_region3']['gen_torque_slope_Nms']:.0f}); reduced model "
            f"{md['reduced_structural']['damping_ratio']:.4f}."
        )
    big = [
        a
        for a in report["ablations"]
        if a["delta"]["zeta_rel"] is not None and abs(a["delta"]["zeta_rel"]) > 0.2
    ]
    for a in big:
        out.append(
            f"Ablation '{a['label']}' changes the side-to-side damping ratio by "
            f"{a['delta']['zeta_rel']:+.0%}."
        )
    out.append(
        "The paper's claim " + ("holds" if c["holds"] else "does not hold") + f" (mean: "
        f"{'yes' if c['mean_holds'] else 'no'}, damping: {'yes' if c['damping_holds'] else 'no'})."
    )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description="Loss-of-dynamics study (reduced model vs kane_native vs OpenFAST)"
    )
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: <repo>/reports)")
    ap.add_argument("--reuse", action="store_true", help="reuse stored run files instead of re-running")
    args = ap.parse_args(argv)
    study(args.out, reuse=args.reuse)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
