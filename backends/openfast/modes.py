r"""``kanewt modes --backend openfast``: the modes of OpenFAST's own linearization of the case's operating point.

The operating point is the one kane_native's ``modes`` uses (``backends/kane_native/run.py, modes_for_case``):
the structure alone (aerodynamics off, ``CompAero = 0``; no generator torque, ``VSContrl = 0`` and no pitch
control, ``PCMode = 0`` with ``PitNeut = BlPitch``), every blade and tower deflection and rate zero, and the
case's DOF flags (the generator DOF included), rotor speed, azimuth, pitch and yaw. OpenFAST linearizes it once,
at ``t = 0`` (``Linearize = True``, ``CalcSteady = False``, ``NLinTimes = 1``, ``LinTimes = 0``, ``TMax`` two
steps: :func:`backends.openfast.campbell.linearization_overrides` with ``parked=True``; ``FAST_Subs.f90,
FAST_Linearize_OP``), and writes the state matrix ``A`` of the coupled ElastoDyn-ServoDyn system (the yaw spring
included) to ``kanewt.1.lin``, read by :func:`harness.physics.modal.lin_files.read_lin_series`.

The modes are the eigenvalues of ``A`` in the rotating frame at that azimuth (no MBC3; for the azimuth-averaged
modes of a spinning rotor use ``kanewt campbell``): each complex pair ``lambda = -zeta w_n +- i w_d`` is a mode of
natural frequency ``w_n / 2 pi`` (Hz) and damping ratio ``zeta = -Re(lambda) / |lambda|``, its participation the
eigenvector's magnitudes on the DOF displacements (:func:`harness.physics.modal.modes.modes_from_eigen`); a free
generator DOF adds a zero (rigid rotation) eigenvalue pair, as in kane_native's list.

Backend options: ``exe``, ``run_dir`` (keep the run there), ``timeout`` (s).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from backends.openfast.campbell import linearization_overrides, run_linearization
from harness.errors import CaseError
from harness.physics.modal.modes import Mode, modes_from_eigen
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

__all__ = ["modal_case", "modes_for_case"]

OPTIONS = ("exe", "run_dir", "timeout")


def modal_case(case: Case) -> Case:
    """The structural operating case of ``case``: aerodynamics off, no generator torque or pitch control, zero
    blade and tower deflections, two time steps; DOFs, rotor speed, azimuth, pitch and yaw as in ``case``."""
    ini = dataclasses.replace(case.initial, OoPDefl=0.0, IPDefl=0.0, TTDspFA=0.0, TTDspSS=0.0)
    control = dataclasses.replace(case.control, VSContrl=0, PCMode=0, dll=None, dll_input=None)
    modal = dataclasses.replace(case, name=f"{case.name}_modes", aero_enabled=False, initial=ini, control=control)
    tmax = 2.0 * case.sim.dt
    return modal.with_sim(tmax=tmax, dt_out=tmax)


def modes_for_case(spec: TurbineSpec, case: Case, options: Mapping[str, Any] | None = None) -> list[Mode]:
    """The registry's ``modes`` capability: OpenFAST's modes about the case's state with zero deflections."""
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(OPTIONS))
    if unknown:
        raise CaseError(f"openfast modes: unknown option(s) {', '.join(unknown)}; known: {', '.join(OPTIONS)}")
    lin_case = modal_case(case)
    overrides = linearization_overrides(1, lin_case.sim.tmax, lin_case.sim.dt_out, parked=True)
    series, _ = run_linearization(spec, lin_case, overrides, 1, f"of case {case.name}", opts)
    a = series.a[0]
    coords = series.layout.coordinates
    lam, vec = np.linalg.eig(a)
    return modes_from_eigen(lam, vec[[c.states[0] for c in coords]], [c.name for c in coords])
