r"""kane_native's periodic linearization: the Campbell diagram of the structure (MBC3 over N azimuths).

Operating case (:func:`harness.run.campbell.campbell_case`): aerodynamics off, generator DOF off (the rotor is
held at ``Omega = RotSpeed pi / 30``: ``q_GeAz(t) = q_GeAz(0) + Omega t``, ``u_GeAz = Omega``, as ElastoDyn
does with ``GenDOF = False``), gravity, centrifugal and gyroscopic loads, the yaw spring (no generator torque)
and the case's structural damping. The 15 active DOFs are ``TFA1 TFA2 TSS1 TSS2 Yaw DrTr B1F1 B1E1 B1F2 B2F1
... B3F2``, the state kanewt's ``x = [q_a; u_a]`` (30 states).

The periodic operating point is found by Newton shooting over a third of a revolution
(:mod:`harness.physics.modal.periodic`, where the method and its convergence test are stated) with the
compiled model (:class:`~backends.kane_native.fast.FastKane`, RK4 steps of at most 0.01 s); the state matrices
``A_k`` at the ``N`` azimuths are :func:`backends.kane_native.linearize.state_matrix` (central differences, step
1e-6 relative, the function ``kanewt modes`` uses) of the same compiled model; blade-1 azimuth
``psi_k = q_GeAz + q_DrTr + AzimB1Up + pi/2`` (ElastoDyn's ``LSSTipPxa``, the ``.lin`` header's ``Azimuth``).
The parked rotor (``RotSpeed = 0``) is linearized once at its initial state with zero deflections, as
``kanewt modes`` does and as OpenFAST does with ``LinTimes = 0`` (:mod:`backends.openfast.campbell`).
At 6 rpm a 36-azimuth point takes about 0.7 s (5 Newton iterations).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from backends.kane_native.fast import FastKane
from backends.kane_native.linearize import state_matrix
from backends.kane_native.model import KaneModel
from backends.kane_native.simulate import build
from harness.errors import CaseError
from harness.physics.modal.campbell import CampbellMode
from harness.physics.modal.periodic import MAX_STEP, TOLERANCE, PeriodicLinearization, RotorModel
from harness.physics.modal.periodic import periodic_linearization as _periodic_linearization
from harness.run.campbell import campbell_case, check_azimuths
from harness.spec.cases import Case
from harness.spec.dofs import DOF_NAMES
from harness.spec.model import TurbineSpec

__all__ = ["campbell_for_case", "periodic_linearization", "rotor_model"]

OPTIONS = ("max_step", "tolerance")


def _symmetric_rotor(model: KaneModel) -> bool:
    cone = np.broadcast_to(model.cb, (3,))
    return bool(np.all(cone == cone[0]) and np.all(model.tip_mass == model.tip_mass[0]))


def rotor_model(model: KaneModel) -> RotorModel:
    """``model`` (compiled) as the periodic linearization's :class:`RotorModel`."""
    fast = FastKane(model)
    return RotorModel(dof_names=DOF_NAMES, active=np.asarray(model.active), accelerations=fast.rhs,
                      azimuth_offset=model.params.azim_b1_up + 0.5 * np.pi, symmetric=_symmetric_rotor(model),
                      state_matrix=lambda q, u: state_matrix(fast, q, u))


def periodic_linearization(spec: TurbineSpec, case: Case, rpm: float, n_azimuth: int = 36, *,
                           max_step: float = MAX_STEP, tol: float = TOLERANCE) -> PeriodicLinearization:
    """kane_native's linearization of ``campbell_case(case, rpm)`` at ``n_azimuth`` azimuths (one if parked)."""
    n_azimuth = check_azimuths(n_azimuth)
    setup = build(spec, campbell_case(case, rpm))
    return _periodic_linearization(rotor_model(setup.model), setup.x0, n_azimuth, max_step=max_step, tol=tol)


def _options(options: Mapping[str, Any] | None) -> dict[str, float]:
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(OPTIONS))
    if unknown:
        raise CaseError(f"kane_native campbell: unknown option(s) {', '.join(unknown)}; known: {', '.join(OPTIONS)}")
    out = {"max_step": MAX_STEP, "tol": TOLERANCE}
    for key, name in (("max_step", "max_step"), ("tolerance", "tol")):
        if key in opts:
            try:
                value = float(opts[key])
            except (TypeError, ValueError):
                raise CaseError(f"kane_native campbell: option {key} must be a number, found {opts[key]!r}") from None
            if not (math.isfinite(value) and value > 0):
                raise CaseError(f"kane_native campbell: option {key} must be > 0, found {opts[key]!r}")
            out[name] = value
    return out


def campbell_for_case(spec: TurbineSpec, case: Case, rpms: Sequence[float], n_azimuth: int = 36, *,
                      options: Mapping[str, Any] | None = None) -> list[list[CampbellMode]]:
    """The registry's ``campbell`` capability: the modes at each rotor speed of ``rpms`` (rpm).

    Options: ``max_step`` (s, the RK4 step bound) and ``tolerance`` (the periodicity tolerance).
    """
    opts = _options(options)
    return [periodic_linearization(spec, case, float(r), n_azimuth, **opts).modes() for r in rpms]
