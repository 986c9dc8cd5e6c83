"""What a backend can offer besides simulation, for the studies (``harness.studies``).

A :class:`harness.run.registry.Backend` may carry

* ``linear_model(spec, case, rotor_rpm, servo) -> LinearModel``: its free motion linearized about zero
  deflections and rates, with the rotor turning at ``rotor_rpm`` (the loss-of-dynamics study's
  side-to-side modes);
* ``derivation``: a :class:`Derivation`, for a backend that derives its equations of motion
  symbolically by several methods (the derivation-cost study);
* ``scope``: a :class:`SimulationScope`, for a backend whose ``simulate`` covers only part of the cases
  (structure only, no controller DLL, no time-varying pitch), each limit with its reason; its
  :meth:`SimulationScope.check` raises :class:`harness.errors.UnsupportedCaseError` (an "unsupported" run in
  the store and the nightly, exit 2 in the CLI).

A study reaches these through the registry only (``get_backend(name).linear_model``), never by importing
a backend.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from harness.errors import UnsupportedCaseError

if TYPE_CHECKING:
    import numpy as np

    from harness.spec.cases import Case
    from harness.spec.model import TurbineSpec

__all__ = ["Derivation", "LinearModel", "LinearModelFn", "MeasureJob", "SimulationScope"]


@dataclass(frozen=True)
class LinearModel:
    """``dx/dt = a x``, ``x = (q, u)`` over the active DOFs ``dofs`` (kanewt DOF names: m for the modal
    coordinates, rad for the rotations, and their rates), the free motion linearized about the operating
    point; ``mass`` is the generalized mass matrix ``M`` there (n x n, kg / kg m / kg m^2) when the backend
    provides it."""

    dofs: tuple[str, ...]
    a: np.ndarray
    mass: np.ndarray | None = None


#: ``linear_model(spec, case, rotor_rpm, servo)``: linearized about zero deflections and rates at the
#: backend's zero azimuth coordinate, rotor at ``rotor_rpm`` (rpm); with ``servo`` ServoDyn's
#: generator-torque law of ``case.vscontrl`` acts as a load (without it the generator torque is zero).
LinearModelFn = Callable[["TurbineSpec", "Case", float, bool], LinearModel]


@dataclass(frozen=True)
class MeasureJob:
    """One derivation to measure in a fresh process: ``method`` on the DOF set ``dofs`` (a named set or a
    comma-separated DOF list); the record is written to ``out`` (JSON) after every stage. ``compile_c``:
    also generate and compile C; ``rhs_time``: seconds spent timing the right-hand side; ``save``: where to
    save the numeric function (None: not saved); ``started``: ``time.perf_counter()`` at process start
    (the import time is counted from it)."""

    method: str
    dofs: str
    out: str
    compile_c: bool = False
    rhs_time: float = 0.3
    save: str | None = None
    started: float = 0.0


@dataclass(frozen=True)
class Derivation:
    """A backend's symbolic derivations of its equations of motion, for the derivation-cost study.

    * ``methods``: the derivation methods; ``pairs``: library -> (Euler-Lagrange method, Kane method)
      on that library;
    * ``dof_sets``: named DOF sets, in order of increasing coupling; ``ci_sets``: those the default run
      measures;
    * ``resolve_dofs(text) -> (label, dofs)``: a named set or a comma-separated DOF list, checked
      (:class:`harness.errors.KanewtError` otherwise);
    * ``worker``: the module run as ``python -m <worker> <MeasureJob as JSON>`` in a fresh process to
      measure one derivation (it writes the record to the job's ``out``);
    * ``labour(dofs)``: the model-author labour counts of the model with active ``dofs``.
    """

    methods: tuple[str, ...]
    pairs: Mapping[str, tuple[str, str]]
    dof_sets: Mapping[str, tuple[str, ...]]
    ci_sets: tuple[str, ...]
    resolve_dofs: Callable[[str], tuple[str, tuple[str, ...]]]
    worker: str
    labour: Callable[[Sequence[str]], dict[str, Any]]


@dataclass(frozen=True)
class SimulationScope:
    """Which cases a backend's ``simulate`` runs, with the reason for each limit (``None``: no limit).

    * ``no_aerodynamics``: why cases with ``[aero] enabled = true`` are refused (AeroDyn/InflowWind not
      coupled: the model only simulates its structure);
    * ``no_controller_dll``: why cases with a Bladed-style DLL (``VSContrl = 5`` or ``PCMode = 5``) are
      refused (the DLL's time-varying pitch and torque commands are not inputs of the model).
    """

    no_aerodynamics: str | None = None
    no_controller_dll: str | None = None

    def refusal(self, case: Case) -> str | None:
        """Why ``case`` is outside the scope, or None when the backend can run it."""
        if self.no_aerodynamics is not None and case.aero_enabled:
            return f"case {case.name!r} has aerodynamics on; {self.no_aerodynamics}"
        if self.no_controller_dll is not None and case.control.uses_dll:
            return (f"case {case.name!r} calls a controller DLL (VSContrl = {case.control.VSContrl}, "
                    f"PCMode = {case.control.PCMode}); {self.no_controller_dll}")
        return None

    def check(self, backend: str, case: Case) -> None:
        """Raise :class:`harness.errors.UnsupportedCaseError` naming ``backend`` when ``case`` is outside the
        scope."""
        why = self.refusal(case)
        if why is not None:
            raise UnsupportedCaseError(f"{backend}: {why}")
