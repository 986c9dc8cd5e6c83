"""Time simulation of the reduced model: initial state, ABM4 with OpenFAST's loose coupling, outputs.

The scheme is kane_native's (``backends.kane_native.simulate``), so that differences between the two come
from the models: ElastoDyn's ABM4 (RK4 for the first three steps) at the case's ``dt``; the generalized
aerodynamic forces are computed once per step from the state at ``t_n`` and extrapolated linearly through
their values at ``t_{n-1}`` and ``t_n`` within the step (OpenFAST ``InterpOrder = 1``). The blade pitch is a
prescribed per-blade time series (:mod:`backends.reduced.pitch`, option ``pitch``), set before the
aerodynamics at ``t_n`` is evaluated, as AeroDyn at ``t_n`` sees ElastoDyn's ``BlPitch`` at ``t_n``; the wind of
every node is InflowWind's at its own position at ``t_n``.

Control: the rotor speed is constant by definition, so there is no ServoDyn torque path (``GenTq`` and
``GenPwr`` are not output: no generator DOF for a torque to act on) and a case with a controller DLL runs only
with a prescribed pitch (why: :mod:`backends.reduced.pitch`); a case without one (``PCMode = 0``) holds
``PitNeut = BlPitch`` on every blade, as ServoDyn does.

Initial state (ElastoDyn ``Init_ContStates`` restricted to the reduced DOFs, in the reduced model's own
kinematics, where the tower-top deflection is ``phi(top) q``): ``q_TFA1 = TTDspFA / phi_FA(top)``,
``q_TSS1 = -TTDspSS / phi_SS(top)``, ``q_BkF1 = OoPDefl / phi_F1(tip)`` (ElastoDyn's ``InitBlDefl``,
:func:`harness.physics.initial.initial_blade_modes`, with the flap mode only and at zero pitch: the reduced
blades are unpitched), rates zero; the rotor azimuth starts at the case's Azimuth and turns at RotSpeed.
``IPDefl`` has no DOF to go to and is ignored (recorded in the metadata).

Outputs with OpenFAST names, units and signs: ``OoPDefl{k} = phi_F1(tip) q_BkF1`` (tip deflection along the
downwind shaft, ElastoDyn's ``i1``), ``IPDefl{k} = 0`` (no in-plane deflection: the in-plane shape is the
edge mode's, not a DOF), ``TTDspFA = phi_FA(top) q_TFA1``, ``TTDspSS = -phi_SS(top) q_TSS1`` (ElastoDyn's
q_TSS points along -y), ``NacYaw = 0``, ``Azimuth``, ``RotSpeed = LSSTipVxa = Omega`` (constant),
``BldPitch1..3`` (deg, the prescribed pitch at ``t_n``; ``BlPitchC1..3`` are not output, no controller
commands it), ``Q_*``/``QD_*`` of the five DOFs, the AeroDyn rotor and blade-1 node channels and InflowWind's
``Wind1VelX/Y/Z`` (m/s).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from backends.reduced.coupling import ReducedAero
from backends.reduced.derive import DOF_NAMES, NB, NDOF
from backends.reduced.model import I_B1F1, I_TFA1, I_TSS1, ReducedModel
from backends.reduced.pitch import CASE, PitchSchedule, pitch_schedule
from harness.errors import SimulationError
from harness.physics.initial import initial_blade_modes
from harness.physics.integrate import ABM4, first_nonfinite_channel
from harness.physics.structure import turbine_parameters
from harness.results import Result
from harness.run.registry import Option, SimOptions
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

#: The backend's options: ``tower_rotation`` (false: the literature model; true: with tower-top rotation) and
#: ``pitch`` (the blade pitch's source: "case", "reference" or a result file; :mod:`backends.reduced.pitch`).
OPTIONS = {"tower_rotation": Option(False), "pitch": Option(CASE)}
RPM = 30.0 / np.pi
STRUCT_UNITS = {
    "Azimuth": "(deg)",
    "RotSpeed": "(rpm)",
    "LSSTipVxa": "(rpm)",
    "NacYaw": "(deg)",
    **{f"BldPitch{k}": "(deg)" for k in (1, 2, 3)},
    **{f"OoPDefl{k}": "(m)" for k in (1, 2, 3)},
    **{f"IPDefl{k}": "(m)" for k in (1, 2, 3)},
    "TTDspFA": "(m)",
    "TTDspSS": "(m)",
    **{f"Q_{d}": "(m)" for d in DOF_NAMES},
    **{f"QD_{d}": "(m/s)" for d in DOF_NAMES},
}


def initial_state(model: ReducedModel, case: Case) -> np.ndarray:
    """``x0 = (q0, u0)`` (10,) from the case's initial conditions (module docstring)."""
    ini = case.initial
    bp, tp = model.params.blade, model.params.tower
    q = np.zeros(NDOF)
    q[I_TFA1] = ini.TTDspFA / tp.phi_fa_top[0]
    q[I_TSS1] = -ini.TTDspSS / tp.phi_ss_top[0]
    q_flap, _ = initial_blade_modes(bp, ini.OoPDefl, 0.0, 0.0, flap1=True, edge=False)
    q[I_B1F1 : I_B1F1 + NB] = q_flap
    off = np.setdiff1d(np.arange(NDOF), model.active)
    q[off] = 0.0
    return np.concatenate([q, np.zeros(NDOF)])


def structural_outputs(
    model: ReducedModel, t: np.ndarray, q: np.ndarray, u: np.ndarray, pitch: np.ndarray
) -> dict[str, np.ndarray]:
    """The structural channels (module docstring) at the output times ``t`` (n,) s from the states ``q``, ``u``
    (n, 5) and the blade pitch ``pitch`` (n, 3) rad, in the output order."""
    bp, tp = model.params.blade, model.params.tower
    n = np.asarray(t).size
    out: dict[str, np.ndarray] = {}
    az = (model.psi0 + model.omega * np.asarray(t, dtype=float)) % (2.0 * np.pi)
    out["Azimuth"] = np.rad2deg(az)
    out["RotSpeed"] = np.full(n, float(model.omega * RPM))
    out["LSSTipVxa"] = out["RotSpeed"].copy()
    out["NacYaw"] = np.zeros(n)
    for k in range(NB):
        out[f"OoPDefl{k + 1}"] = bp.phi_tip[0] * q[:, I_B1F1 + k]
        out[f"IPDefl{k + 1}"] = np.zeros(n)
    out["TTDspFA"] = tp.phi_fa_top[0] * q[:, I_TFA1]
    out["TTDspSS"] = -tp.phi_ss_top[0] * q[:, I_TSS1]
    for i, d in enumerate(DOF_NAMES):
        out[f"Q_{d}"] = q[:, i].copy()
        out[f"QD_{d}"] = u[:, i].copy()
    out.update({f"BldPitch{k + 1}": np.rad2deg(pitch[:, k]) for k in range(NB)})
    return out


def _check(x: np.ndarray, n: int, t: float) -> None:
    """Raise when the state is non-finite or a deflection exceeds 100 m."""
    if np.abs(x).max() <= 100.0:   # every entry finite and at most 100 (NaN fails the comparison): nothing to say
        return
    name = first_nonfinite_channel(x, DOF_NAMES)
    if name is not None:
        raise SimulationError(
            f"reduced: the state became non-finite ({name}) at step {n}, t = {t:.4f} s; "
            "reduce sim.dt or check the spec"
        )
    if np.max(np.abs(x[:NDOF])) > 100.0:
        raise SimulationError(
            f"reduced: deflections exceed 100 m at step {n}, t = {t:.4f} s; the simulation "
            "is unstable (reduce sim.dt or check the spec)"
        )


def simulate(
    spec: TurbineSpec,
    case: Case,
    progress: Callable[[float, float], None] | None = None,
    tower_rotation: bool = False,
    pitch: PitchSchedule | None = None,
) -> Result:
    """Run ``case`` with the reduced model (module docstring); returns the outputs every ``dt_out``.

    ``pitch``: the blade pitch per blade over time (default: the case's, :func:`~backends.reduced.pitch.
    pitch_schedule` with ``"case"``, which refuses a case with a controller DLL).
    """
    pitch = pitch or pitch_schedule(spec, case, CASE)
    params = turbine_parameters(spec)
    model = ReducedModel.from_case(params, case, tower_rotation=tower_rotation)
    aero = ReducedAero(model, spec, case) if case.aero_enabled else None
    x = initial_state(model, case)
    dt, tmax = case.sim.dt, case.sim.tmax
    every = case.output_every
    stepper = ABM4(dt)
    states: list[np.ndarray] = []   # the state and the pitch at every output time
    pitches: list[np.ndarray] = []
    times: list[float] = []
    zero = np.zeros(NDOF)
    previous: np.ndarray | None = None
    for n in range(case.n_steps + 1):
        t = n * dt
        q, u = x[:NDOF], x[NDOF:]
        theta = pitch(t)
        if aero is not None:
            aero.pitch = theta
        qa = aero(t, q, u) if aero is not None else zero
        xdot = np.concatenate([u, model.accelerations(q, u, t, qa)])
        if n % every == 0:
            states.append(x)
            pitches.append(np.array(theta, dtype=float))
            times.append(t)
            if aero is not None:
                aero.record(t)
            if progress is not None:
                progress(t, tmax)
        if n == case.n_steps:
            break
        old = qa if previous is None else previous

        def rhs(
            tt: float, xx: np.ndarray, t0: float = t, cur: np.ndarray = qa, prev: np.ndarray = old
        ) -> np.ndarray:
            qe = cur + ((tt - t0) / dt) * (cur - prev)
            return np.concatenate([xx[NDOF:], model.accelerations(xx[:NDOF], xx[NDOF:], tt, qe)])

        previous = qa
        x = stepper.step(n, t, x, xdot, rhs)
        _check(x, n + 1, t + dt)
    xs = np.array(states)
    channels = structural_outputs(model, np.array(times), xs[:, :NDOF], xs[:, NDOF:], np.array(pitches))
    if aero is not None:
        channels.update(aero.output_table(np.array(times)))
    units = {**STRUCT_UNITS, **(aero.units if aero is not None else {})}
    ignored = [k for k in ("IPDefl",) if getattr(case.initial, k) != 0.0]
    meta = {
        "integrator": f"ABM4 dt={dt}",
        "coupling": "loose",
        "dofs": model.dofs,
        "model": "reduced literature model (paper section 4)"
        + (" + tower-top rotation" if tower_rotation else ""),
        "tower_rotation": tower_rotation,
        "ignored_initial": ignored,
        "pitch": pitch.source,
    }
    return Result(
        np.array(times),
        channels,
        {nm: units.get(nm, "(-)") for nm in channels},
        meta,
    )


def run_case(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
    """The registered backend's entry point. Option ``tower_rotation=false|true`` (default false: the
    literature model; true: the variant with tower-top rotation, see :mod:`backends.reduced.derive`) and option
    ``pitch=case|reference|FILE`` (default case; :mod:`backends.reduced.pitch`)."""
    opts = options.checked("reduced", OPTIONS)
    schedule = pitch_schedule(spec, case, str(opts["pitch"]))
    return simulate(spec, case, progress=options.progress, tower_rotation=opts["tower_rotation"], pitch=schedule)
