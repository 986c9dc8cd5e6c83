"""``simulate(spec, case, options) -> Result`` of the Exudyn backend.

Options (``kanewt simulate --backend exudyn --option KEY=VALUE``):

* ``blades=modal`` (default): blades as reduced-order FFRF bodies with ElastoDyn's assumed modes and the
  explicit geometric stiffness (:mod:`backends.exudyn.modal_blades`);
* ``blades=beam``: blades as geometrically exact beams (:mod:`backends.exudyn.beam_blades`), stiffening
  automatic; ``beam_elements=N`` (default 24) elements per blade;
* ``spectral_radius=R`` (generalized-alpha rho_inf, default 0.9);
* ``aero_kernel=compiled`` (default): the per-step aerodynamics on the shared compiled kernels
  (:mod:`backends.exudyn.compiled_loads`); ``aero_kernel=numpy``: the numpy path (the same equations, equal to
  rounding, :mod:`backends.exudyn.coupling`).

Cases with a Bladed DLL (``VSContrl = 5`` / ``PCMode = 5``, e.g. ROSCO) run ServoDyn in OpenFAST's loose
coupling with the blade pitch prescribed per blade (:mod:`backends.exudyn.servo`; modal blades only); the
other cases keep the simple VS torque of :mod:`backends.exudyn.coupling` (computed at the step start, held)
and the initial pitch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from backends.exudyn.coupling import StepLoads
from backends.exudyn.initial import initial_state
from backends.exudyn.outputs import StructureSensors, output_rows, structure_channels
from backends.exudyn.solver import SolverOptions, run
from backends.exudyn.turbine import update_gravity_torque
from harness.errors import CaseError
from harness.physics.structure import turbine_parameters
from harness.results import Result
from harness.run.registry import Option, SimOptions
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

DEFAULT_BEAM_ELEMENTS = 24
#: The backend's options (module docstring).
OPTIONS = {"blades": Option("modal", choices=("modal", "beam")),
           "beam_elements": Option(DEFAULT_BEAM_ELEMENTS, low=2, high=200),
           "spectral_radius": Option(0.9, low=0.0, high=1.0),
           "aero_kernel": Option("compiled", choices=("compiled", "numpy"))}


@dataclass(frozen=True)
class ExudynOptions:
    blades: str = "modal"
    beam_elements: int = DEFAULT_BEAM_ELEMENTS
    spectral_radius: float = 0.9
    aero_kernel: str = "compiled"


def parse_options(extra: dict[str, Any]) -> ExudynOptions:
    """Check the backend options (strings from the command line or typed values)."""
    return ExudynOptions(**SimOptions(extra=dict(extra)).checked("exudyn", OPTIONS))


def build(spec: TurbineSpec, case: Case, opts: ExudynOptions) -> Any:
    """The assembled-ready :class:`backends.exudyn.turbine.TurbineModel` of ``case``."""
    from backends.exudyn.turbine import build_turbine

    params = turbine_parameters(spec)
    init = initial_state(params, case)
    if opts.blades == "modal":
        from backends.exudyn.modal_blades import ModalBlades

        factory = ModalBlades.attach
    else:
        from backends.exudyn.beam_blades import BeamBlades

        def factory(model: Any) -> Any:
            return BeamBlades.attach(model, opts.beam_elements)

    return build_turbine(params, case, init, factory)


def simulate(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
    """Run ``case`` and return the OpenFAST-named channels (see :mod:`backends.exudyn.outputs`).

    With a Bladed DLL (``VSContrl = 5`` / ``PCMode = 5``) ServoDyn runs in OpenFAST's loose coupling
    (:mod:`backends.exudyn.servo`): the controller's files go to ``options.output_dir`` as
    ``<options.output_stem or case name>.*`` (deleted without an output folder,
    :func:`harness.physics.controller.from_case.servodyn_session`).
    """
    opts = parse_options(options.extra)
    if case.control.uses_dll and opts.blades != "modal":
        raise CaseError(f"exudyn: case {case.name!r} drives the blade pitch by a controller DLL, which only "
                        "blades=modal supports (the beam blades keep the initial pitch); use --option blades=modal")
    model = build(spec, case, opts)
    loads = StepLoads.create(model, spec, case, compiled=opts.aero_kernel == "compiled")
    if not case.control.uses_dll:
        return _run(model, loads, case, opts, options, None)
    from backends.exudyn.servo import ExudynServo
    from harness.physics.controller.from_case import servodyn_session

    with servodyn_session(spec, case, output_dir=options.output_dir, stem=options.output_stem) as servo:
        hub_wind = loads.wind.velocity if loads.wind is not None else _no_wind
        coupled = ExudynServo(model, servo, case.sim.dt, hub_wind)
        result = _run(model, loads, case, opts, options, coupled)
    result.metadata["servodyn"] = f"VSContrl = {case.control.VSContrl}, PCMode = {case.control.PCMode}, " \
                                  f"DLL {case.control.dll}"
    result.metadata["controller_files"] = [str(p) for p in servo.output_files]
    return result


def _no_wind(t: float, position: np.ndarray) -> np.ndarray:
    return np.zeros(3)


def _run(model: Any, loads: StepLoads, case: Case, opts: ExudynOptions, options: SimOptions,
         servo: Any) -> Result:
    """Assemble, integrate and collect the channels; ``servo`` an :class:`backends.exudyn.servo.ExudynServo`
    (or None: the simple torque law of :class:`StepLoads` and the initial pitch)."""
    sens = StructureSensors.add(model)
    model.blades.add_sensors()
    if servo is not None:
        servo.install()
    mbs = model.mbs
    mbs.Assemble()
    blades = model.blades
    if servo is not None:
        servo.start()

    def step_loads(t: float) -> None:
        update_gravity_torque(mbs, model.tower, model.gravity)
        blades.update_stiffening()
        if loads.active:
            loads.step(t)

    def pre_step(t: float) -> None:
        """Exudyn's pre-step work at the step start ``t``: ServoDyn (once per step) before the loads, whose
        aerodynamics then see the blades at the pitch of ``t``; then the blades turn to the step-end pitch."""
        if servo is not None:
            servo.pre_step(t)
        step_loads(t)
        if servo is not None:
            servo.advance_pitch(t)

    step_loads(0.0)  # loads at t = 0 enter the initial accelerations and the t = 0 outputs
    sim = case.sim
    solver_opts = SolverOptions(spectral_radius=opts.spectral_radius, sparse=opts.blades == "beam")
    run(mbs, sim.tmax, sim.dt, sim.dt_out, solver_opts, pre_step=pre_step, progress=options.progress)
    if loads.active:
        loads.step(sim.tmax)  # the outputs at the end time (no step follows)
    import exudyn as exu

    time = mbs.GetSensorStoredData(sens.ids["tower_q"])[:, 0]
    rows = output_rows(time, sim.dt_out, sim.tmax)
    t_out = np.rint(time[rows] / sim.dt_out) * sim.dt_out
    pitch = None
    ch_s: dict[str, np.ndarray] = {}
    un_s: dict[str, str] = {}
    if servo is not None:
        ch_s, un_s = servo.channels(t_out)
        pitch = np.deg2rad(np.column_stack([ch_s[f"BldPitch{k + 1}"] for k in range(len(blades.bodies))]))
    channels, units = structure_channels(model, sens, rows, pitch)
    ch_b, un_b = blades.channels(rows, pitch) if servo is not None else blades.channels(rows)
    channels.update(ch_b)
    units.update(un_b)
    if loads.active:
        ch_l, un_l = loads.channels(t_out)
        channels.update(ch_l)
        units.update(un_l)
    channels.update(ch_s)
    units.update(un_s)
    meta = {"exudyn_version": exu.config.Version(), "blades": opts.blades,
            "integrator": f"generalized-alpha rho_inf={opts.spectral_radius}, dt={sim.dt}"}
    if opts.blades == "beam":
        meta["beam_elements"] = opts.beam_elements
    return Result(time=t_out, channels=channels, units=units, metadata=meta)
