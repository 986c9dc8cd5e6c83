"""The blade pitch of the reduced model: a prescribed per-blade time series, an input of its aerodynamics only.

In the literature model (:mod:`backends.reduced.derive`) the blades are structurally unpitched and the rotor
speed is prescribed, so the pitch is a kinematic input of the aerodynamics alone: it turns AeroDyn's node
frames (:class:`harness.physics.aero.rotor.RotorState` ``pitch``, per blade) and the aerodynamic-centre
offsets (:mod:`backends.reduced.coupling`). It is therefore a prescribed function of time ``theta_k(t)``
(rad), from one of three sources (backend option ``pitch``):

* ``"case"`` (default): ServoDyn's command of a case without a DLL: ``PCMode = 0`` holds ``PitNeut``, which
  kanewt's cases set to the initial ``BlPitch`` (:mod:`harness.physics.controller.pitch`), on every blade.
* ``"reference"``: the blade pitch ``BldPitch1..3`` (deg) of the case's OpenFAST reference
  (:func:`harness.results.library.load_reference`), i.e. the pitch the full turbine had in closed loop.
* any other value: a result file (``.out``, ``.out.gz``, ``.outb``) with the channels ``Time`` and
  ``BldPitch1`` (and ``BldPitch2``, ``BldPitch3``; a missing blade takes blade 1's pitch), in deg.

Between the samples ``t_i`` of a series the pitch is interpolated linearly per blade (as ElastoDyn
interpolates ServoDyn's ``BlPitchCom`` within a step, ``ED_Input_ExtrapInterp1``; a 2 pi jump never occurs in
a pitch series). The series must cover the simulated time ``[0, TMax]`` to 1e-9 s; no extrapolation.

Why a case with a Bladed-style DLL (``VSContrl = 5`` or ``PCMode = 5``) is refused unless the pitch is
prescribed: the DLL is a feedback controller on the generator speed (``avrSWAP`` records 20, 21), and the
reduced model's rotor speed is constant *by definition* (no drivetrain or generator DOF). Driven with the
constant speed the loop is open: ROSCO's pitch PI acts on a speed error that never changes (below rated
speed: pitch held at its minimum for ever, whatever the wind; at rated speed: zero error, the integrator
frozen), its wind-speed estimator integrates the rotor's speed dynamics the model does not have, and its
torque demand has no DOF to act on. The pitch it would command is no turbine's pitch, and the comparison of
the reduced model with the full ones would mix that artefact with the loss of dynamics the model is used to
study. Prescribing the reference's pitch (``pitch=reference``) gives the reduced model the blade pitch the
full turbine actually had, which isolates the dynamics the model leaves out.

Measured on rosco_step (ROSCO 2.10.6, wind 10 -> 16 m/s at 40 s): ROSCO replayed open loop
(:func:`harness.physics.controller.replay.replay`) with OpenFAST's recorded signals but ``RotSpeed``/
``GenSpeed`` held at the initial 11.2 rpm commands 0.000 deg at 20, 39, 45, 55 and 69 s and a frozen
29.9 kN m (its wind estimate stays at 9.8-9.9 m/s), where OpenFAST's closed loop pitches to 10.07 deg at 55 s
and 11.90 deg at 69 s. The reduced model over 60 s with that zero pitch: mean thrust ``RtAeroFxh`` over
50..60 s 883 kN against OpenFAST's 383 kN, ``OoPDefl1`` 6.99 m against 2.18 m; with ``pitch=reference``
430 kN and 2.53 m (the rest is the constant 11.2 rpm against OpenFAST's 11.8 rpm, and the lost DOFs).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness.errors import CaseError, UnsupportedCaseError
from harness.results import Result, load_result
from harness.results.library import load_reference
from harness.spec.cases import Case
from harness.spec.dofs import NB
from harness.spec.model import TurbineSpec

__all__ = ["PitchSchedule", "pitch_schedule", "CASE", "REFERENCE"]

CASE, REFERENCE = "case", "reference"
_TIME_SLACK = 1e-9


@dataclass(frozen=True)
class PitchSchedule:
    """A per-blade pitch series: ``times`` (n,) s strictly increasing, ``angles`` (n, 3) rad; ``source`` says
    where it came from (for the result's metadata)."""

    times: np.ndarray
    angles: np.ndarray
    source: str

    @classmethod
    def constant(cls, pitch_rad: float, source: str) -> PitchSchedule:
        """The same pitch (rad) on every blade at all times."""
        return cls(np.array([0.0]), np.full((1, NB), float(pitch_rad)), source)

    @classmethod
    def from_result(cls, result: Result, source: str) -> PitchSchedule:
        """``BldPitch1..3`` (deg) of ``result`` (blade 1's for a missing blade); KanewtError naming ``source``
        when ``BldPitch1`` is missing, a value is not finite or the times do not increase."""
        if "BldPitch1" not in result.channels:
            raise CaseError(f"{source}: no channel BldPitch1 to prescribe the blade pitch from")
        first = np.asarray(result["BldPitch1"], dtype=float)
        deg = np.column_stack([np.asarray(result[f"BldPitch{k}"], dtype=float) if f"BldPitch{k}" in result.channels
                               else first for k in range(1, NB + 1)])
        times = np.asarray(result.time, dtype=float)
        if not (np.all(np.isfinite(deg)) and np.all(np.isfinite(times))):
            raise CaseError(f"{source}: the blade pitch or time is not finite")
        if times.size > 1 and not np.all(np.diff(times) > 0.0):
            raise CaseError(f"{source}: the time must increase strictly")
        return cls(times, np.deg2rad(deg), source)

    def covers(self, t_end: float) -> None:
        """KanewtError unless the series covers ``[0, t_end]`` (a constant covers every time)."""
        if self.times.size == 1:
            return
        if self.times[0] > _TIME_SLACK or self.times[-1] < t_end - _TIME_SLACK:
            raise CaseError(f"{self.source}: the blade pitch is given over [{self.times[0]:g}, {self.times[-1]:g}] s, "
                            f"the simulation needs [0, {t_end:g}] s")

    def __call__(self, t: float) -> np.ndarray:
        """The pitch (3,) rad of each blade at ``t`` (s), linear between samples."""
        if self.times.size == 1:
            return self.angles[0].copy()
        return np.array([np.interp(t, self.times, self.angles[:, k]) for k in range(NB)])


def _dll_refusal(case: Case) -> UnsupportedCaseError:
    ctl = case.control
    return UnsupportedCaseError(
        f"reduced: case {case.name!r} calls a controller DLL (VSContrl = {ctl.VSContrl}, PCMode = {ctl.PCMode}); the "
        "reduced model's rotor speed is constant by definition, so the DLL's speed feedback loop would be open "
        "(its pitch would not be any turbine's pitch, its torque acts on no DOF). Prescribe the blade pitch "
        "instead: --option pitch=reference (BldPitch1..3 of the case's OpenFAST reference) or "
        "--option pitch=FILE (a .out/.outb with BldPitch1..3)")


def pitch_schedule(spec: TurbineSpec, case: Case, source: str) -> PitchSchedule:
    """The blade pitch of ``case`` from ``source`` (module docstring), checked to cover ``[0, TMax]``.

    Raises:
        UnsupportedCaseError: ``source = "case"`` for a case with a controller DLL (why: module docstring).
        CaseError: no matching reference, an unreadable file, no ``BldPitch1`` or too short a series.
    """
    if source == CASE:
        if case.control.uses_dll:
            raise _dll_refusal(case)
        schedule = PitchSchedule.constant(np.deg2rad(case.initial.BlPitch), "case (PCMode = 0: PitNeut = BlPitch)")
    elif source == REFERENCE:
        ref = load_reference(case.name, spec, case.to_dict())
        schedule = PitchSchedule.from_result(ref, f"OpenFAST reference of {case.name} "
                                                  f"({ref.metadata.get('reference_source', 'library')})")
    else:
        path = Path(source)
        if not path.is_file():
            raise CaseError(f"{path}: pitch file (reduced option pitch) does not exist")
        schedule = PitchSchedule.from_result(load_result(path), str(path))   # OutFileError names the file
    schedule.covers(case.sim.tmax)
    return schedule
