"""Time integration: Exudyn's implicit generalized-alpha solver (index 3) at the case's fixed step.

Settings (measured here with Exudyn 1.13.6; ``SimulationSettings.timeIntegration``):

* ``GeneralizedAlpha`` with spectral radius rho_inf = 0.9 (Chung-Hulbert; the free decays change by less than
  0.01 % of the range between rho_inf = 0.8 and 1.0), fixed step ``case.sim.dt``, no adaptive step: a step
  whose Newton iteration does not converge stops the run with a :class:`SimulationError` naming the step and
  the time instead of halving the step size silently (which can grind on for minutes);
* Newton: relative tolerance 1e-8 (Exudyn's default) on the scaled residual, at most 12 iterations, modified
  Newton (Jacobian re-used while the contraction is good);
* dense linear solver for the small modal model (about 60 coordinates), sparse (Eigen) for the beam blades;
* sensors stored in memory every ``case.sim.dt_out``.

Per-step work (geometric stiffness, aerodynamics, generator torque) runs in Exudyn's pre-step user function,
i.e. from the state at the start of the step (loose coupling, as OpenFAST's ``ModCoupling = 1`` without
correction steps); the aerodynamic loads are applied over the step extrapolated linearly to its end as
OpenFAST extrapolates ElastoDyn's inputs (:mod:`backends.exudyn.extrapolation`), the rest is held. With a Bladed
DLL, ServoDyn is called there too (once per step, :mod:`backends.exudyn.servo`) and its pitch and torque
commands are interpolated within the step by user functions (the blade-root clamps' offsets, the HSS load).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from harness.errors import SimulationError


@dataclass(frozen=True)
class SolverOptions:
    """Integrator settings (see module docstring)."""

    spectral_radius: float = 0.9
    relative_tolerance: float = 1e-8
    absolute_tolerance: float = 1e-10
    max_iterations: int = 12
    sparse: bool = False


def simulation_settings(tmax: float, dt: float, dt_out: float, opts: SolverOptions) -> Any:
    """Exudyn ``SimulationSettings`` for a fixed-step run to ``tmax``."""
    import exudyn as exu

    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = int(round(tmax / dt))
    ti.endTime = tmax
    ti.verboseMode = 0
    ti.adaptiveStep = False
    ti.automaticStepSize = False
    ti.generalizedAlpha.spectralRadius = opts.spectral_radius
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.relativeTolerance = opts.relative_tolerance
    ti.newton.absoluteTolerance = opts.absolute_tolerance
    ti.newton.maxIterations = opts.max_iterations
    ti.newton.useModifiedNewton = True
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = dt_out
    ss.show.computationTime = False
    ss.show.statistics = False
    ss.show.globalTimers = False
    if opts.sparse:
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return ss


def run(mbs: Any, tmax: float, dt: float, dt_out: float, opts: SolverOptions,
        pre_step: Callable[[float], None] | None = None,
        progress: Callable[[float, float], None] | None = None) -> Any:
    """Integrate ``mbs`` (assembled) from 0 to ``tmax``; ``pre_step(t)`` runs before every step.

    Raises:
        SimulationError: a Newton iteration failed (step index and time in the message) or a pre-step
            function raised (the original exception is chained).
    """
    import exudyn as exu

    ss = simulation_settings(tmax, dt, dt_out, opts)
    failure: list[BaseException] = []
    every = max(1, int(round(0.5 / dt)))
    counter = [0]
    last_start = [0.0]

    def hook(mbs_: Any, t_end: float) -> bool:
        # Exudyn calls the pre-step function with the time at the END of the coming step, while the
        # coordinates are still those at its start (measured); the loads belong to the start time.
        t = round((t_end - dt) / dt) * dt
        last_start[0] = t
        try:
            if pre_step is not None:
                pre_step(t)
            if progress is not None and counter[0] % every == 0:
                progress(t, tmax)
            counter[0] += 1
        except BaseException as exc:  # noqa: BLE001 - re-raised after the solver has stopped
            failure.append(exc)
            return False
        return True

    mbs.SetPreStepUserFunction(hook)
    solver = exu.MainSolverImplicitSecondOrder()
    try:
        ok = solver.SolveSystem(mbs, ss)
    except Exception as exc:  # Exudyn raises on model/user-function errors
        if failure:
            raise _failed(last_start[0], dt, _describe(failure[0])) from failure[0]
        why = f"Exudyn raised {type(exc).__name__}: {exc}"
        raise _failed(float(solver.it.currentTime) - dt, dt, why) from exc
    finally:
        mbs.SetPreStepUserFunction(0)
    if failure:
        raise _failed(last_start[0], dt, _describe(failure[0])) from failure[0]
    if not ok:
        why = "Newton iteration did not converge"
        try:
            text = solver.GetErrorString()
            if text:
                why += f" ({' '.join(str(text).split())})"
        except Exception:  # noqa: BLE001 - the message is optional
            pass
        # the solver has already advanced its time to the end of the step it could not complete
        raise _failed(float(solver.it.currentTime) - dt, dt, why)
    if progress is not None:
        progress(tmax, tmax)
    return solver


def _describe(exc: BaseException) -> str:
    return f"a pre-step function raised {type(exc).__name__}: {exc}"


def _failed(t_start: float, dt: float, why: str) -> SimulationError:
    """The error for the step starting at ``t_start`` (steps counted from 1)."""
    step = int(round(t_start / dt)) + 1
    return SimulationError(f"exudyn: {why} in step {step} (t = {t_start:.4f} s to {t_start + dt:.4f} s); the "
                           "fixed-step generalized-alpha solver stops instead of reducing the step")
