"""Campbell diagrams of the symbolic backends: the derived model's periodic linearization after MBC3.

The operating case is :func:`harness.run.campbell.campbell_case` (aerodynamics off, generator DOF off, zero
initial deflections); the model is the symbolic derivation over its 15 DOFs (:class:`.numeric.SymbolicModel`,
casadi, derived once and cached on disk); the periodic operating point, the ``N`` state matrices (central
differences of the derived accelerations) and MBC3 are those of :mod:`harness.physics.modal.periodic`, so the
three Kane-type models (kane_native, kane_symbolic, lagrange_symbolic) are analysed by one procedure. Options:
``method`` (as for simulation), ``cache`` (``false`` to derive afresh), ``max_step``, ``tolerance``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from backends.lagrange_symbolic.numeric import SymbolicModel
from backends.lagrange_symbolic.simulate import initial_state
from harness.errors import CaseError
from harness.physics.modal.campbell import CampbellMode
from harness.physics.modal.periodic import MAX_STEP, TOLERANCE, PeriodicLinearization, RotorModel
from harness.physics.modal.periodic import periodic_linearization as _periodic_linearization
from harness.physics.structure import turbine_parameters
from harness.run.campbell import campbell_case, check_azimuths
from harness.spec.cases import Case
from harness.spec.dofs import DOF_NAMES, dofs_from_flags
from harness.spec.model import TurbineSpec

__all__ = ["campbell_function", "periodic_linearization"]

OPTIONS = ("method", "cache", "max_step", "tolerance")


def periodic_linearization(spec: TurbineSpec, case: Case, rpm: float, n_azimuth: int = 36, *, method: str,
                           use_cache: bool = True, max_step: float = MAX_STEP,
                           tol: float = TOLERANCE) -> PeriodicLinearization:
    """The derived model's linearization of ``campbell_case(case, rpm)`` at ``n_azimuth`` azimuths."""
    n_azimuth = check_azimuths(n_azimuth)
    ccase = campbell_case(case, rpm)
    params = turbine_parameters(spec)
    dofs = list(dofs_from_flags(ccase.dofs))
    model = SymbolicModel(params, dofs, method=method, gravity=ccase.gravity,
                          pitch=float(np.deg2rad(ccase.initial.BlPitch)), use_cache=use_cache)
    q0, u0 = initial_state(params, ccase, dofs)
    cone = np.broadcast_to(np.asarray(params.precone, dtype=float), (3,))
    rotor = RotorModel(dof_names=DOF_NAMES, active=model.active, accelerations=model.accelerations,
                       azimuth_offset=params.azim_b1_up + 0.5 * np.pi, symmetric=bool(np.all(cone == cone[0])))
    return _periodic_linearization(rotor, np.concatenate([q0, u0]), n_azimuth, max_step=max_step, tol=tol)


def _float(opts: Mapping[str, Any], key: str, default: float, backend: str) -> float:
    if key not in opts:
        return default
    try:
        value = float(opts[key])
    except (TypeError, ValueError):
        raise CaseError(f"{backend} campbell: option {key} must be a number, found {opts[key]!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise CaseError(f"{backend} campbell: option {key} must be > 0, found {opts[key]!r}")
    return value


def campbell_function(backend: str, default_method: str, allowed: tuple[str, ...]):
    """The registry's ``campbell`` capability of ``backend`` (derivation ``method`` among ``allowed``)."""

    def campbell(spec: TurbineSpec, case: Case, rpms: Sequence[float], n_azimuth: int = 36, *,
                 options: Mapping[str, Any] | None = None) -> list[list[CampbellMode]]:
        opts = dict(options or {})
        unknown = sorted(set(opts) - set(OPTIONS))
        if unknown:
            raise CaseError(f"{backend} campbell: unknown option(s) {', '.join(unknown)}; known: {', '.join(OPTIONS)}")
        method = str(opts.get("method", default_method))
        if method not in allowed:
            raise CaseError(f"{backend}: option method={method!r} not one of {', '.join(allowed)}")
        use_cache = str(opts.get("cache", "true")).lower() not in ("0", "false", "no")
        step = _float(opts, "max_step", MAX_STEP, backend)
        tol = _float(opts, "tolerance", TOLERANCE, backend)
        return [periodic_linearization(spec, case, float(r), n_azimuth, method=method, use_cache=use_cache,
                                       max_step=step, tol=tol).modes() for r in rpms]

    return campbell
