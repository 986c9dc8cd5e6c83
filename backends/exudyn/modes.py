"""Natural frequencies and damping of the Exudyn turbine from Exudyn's own linearization.

``mbs.ComputeLinearizedSystem(projectIntoConstraintNullspace=True)`` linearizes the redundant-coordinate
equations ``M qdd + D qd + K q = 0`` about the current state and projects them onto the null space N of the
constraint Jacobian (singular value decomposition), i.e. onto the independent motions the joints allow. The
eigenvalues of the first-order form ``[[0, I], [-M^-1 K, -M^-1 D]]`` give, per conjugate pair lambda, the
natural frequency ``|lambda| / 2 pi`` and damping ratio ``-Re(lambda) / |lambda|`` (the definitions of
``kanewt modes``). The undamped frequencies of ``mbs.ComputeODE2Eigenvalues(ignoreAlgebraicEquations=False)``
agree with ``|lambda|`` to the damping's second order.

The operating point is the case's with all deflections and rates zero (azimuth, pitch, yaw and rotor speed
as the case sets them, gravity on), the blades' geometric stiffness for that state included. Each mode's
participation is the magnitude of its motion in ElastoDyn's coordinates (m for tower and blade modes, rad
for Yaw, GeAz, DrTr), normalized to the largest; yaw and drivetrain twist are read from the two coordinate
spring-dampers by finite differences of their outputs.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from harness.physics.modal.modes import Mode, modes_from_eigen
from harness.spec.cases import Case
from harness.spec.dofs import BLADE_MODES, TOWER_DOFS
from harness.spec.model import TurbineSpec


def operating_point_case(case: Case) -> Case:
    """``case`` with zero initial deflections (tower, blades); azimuth, yaw, pitch and rotor speed kept."""
    ini = dataclasses.replace(case.initial, OoPDefl=0.0, IPDefl=0.0, TTDspFA=0.0, TTDspSS=0.0)
    return dataclasses.replace(case, initial=ini)


def _dof_map(model: Any) -> tuple[list[str], np.ndarray]:
    """ElastoDyn DOF names and the (n_dof, n_ode2) matrix taking Exudyn coordinates to them."""
    import exudyn as exu

    mbs = model.mbs
    sd = mbs.systemData
    n = len(sd.GetODE2Coordinates())
    names: list[str] = []
    rows: list[np.ndarray] = []

    def unit(index: int) -> np.ndarray:
        r = np.zeros(n)
        r[index] = 1.0
        return r

    tower_ltg = sd.GetNodeLTGODE2(model.tower.node_modal) if hasattr(sd, "GetNodeLTGODE2") else None
    if tower_ltg is None:
        raise RuntimeError("exudyn: SystemData.GetNodeLTGODE2 is missing")
    for i, nm in enumerate(TOWER_DOFS):
        names.append(nm)
        rows.append(unit(tower_ltg[i]))
    # yaw and drivetrain twist: measured by the spring-dampers; finite differences of their outputs
    x0 = np.array(sd.GetODE2Coordinates(exu.ConfigurationType.Current))
    meas = [("Yaw", model.yaw_spring)]
    if model.drivetrain_flexible:
        meas.append(("DrTr", model.drivetrain))
    jac = np.zeros((len(meas), n))
    eps = 1e-7
    for i in range(n):
        for sign in (1.0, -1.0):
            x = x0.copy()
            x[i] += sign * eps
            sd.SetODE2Coordinates(x, exu.ConfigurationType.Current)
            for r, (_, obj) in enumerate(meas):
                value = np.ravel(mbs.GetObjectOutput(obj, exu.OutputVariableType.Displacement))[0]
                jac[r, i] += sign * float(value) / (2 * eps)
    sd.SetODE2Coordinates(x0, exu.ConfigurationType.Current)
    names.append("Yaw")
    rows.append(jac[0])
    names.append("GeAz")
    rows.append(unit(sd.GetNodeLTGODE2(model.node_geaz)[0]))
    if model.drivetrain_flexible:
        names.append("DrTr")
        rows.append(jac[1])
    blades = model.blades
    if hasattr(blades, "bodies"):
        for k, body in enumerate(blades.bodies):
            ltg = sd.GetNodeLTGODE2(body.node_modal)
            for i, nm in enumerate(BLADE_MODES):
                names.append(f"B{k + 1}{nm}")
                rows.append(unit(ltg[i]))
    return names, np.array(rows)


def linear_modes(model: Any) -> list[Mode]:
    """Modes of the assembled ``model`` about its current state (see the module docstring)."""
    mbs = model.mbs
    m, k, d, _c, null = mbs.ComputeLinearizedSystem(projectIntoConstraintNullspace=True,
                                                    returnConstraintNullspace=True)
    m, k, d, null = (np.asarray(a, dtype=float) for a in (m, k, d, null))
    nr = m.shape[0]
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((nr, nr)), np.eye(nr)], [-minv @ k, -minv @ d]])
    lam, vec = np.linalg.eig(a)
    names, dof = _dof_map(model)
    full = null.T @ vec[:nr]                     # mode shapes in the redundant coordinates (N: nr x n)
    # real eigenvalues: rigid-body (free azimuth) or overdamped motion, not vibration modes
    return modes_from_eigen(lam, dof @ full, names, keep_real=False)


def undamped_frequencies(model: Any) -> np.ndarray:
    """Undamped natural frequencies (Hz) from ``ComputeODE2Eigenvalues`` with the constraints."""
    f, _ = model.mbs.ComputeODE2Eigenvalues(ignoreAlgebraicEquations=False, convert2Frequencies=True)
    f = np.sort(np.asarray(f, dtype=float))
    return f[f > 1e-3]


def prepared_model(spec: TurbineSpec, case: Case, blades: str = "modal") -> Any:
    """The assembled model at the operating point of ``case`` with the blade stiffening set."""
    from backends.exudyn.simulate import ExudynOptions, build

    model = build(spec, operating_point_case(case), ExudynOptions(blades=blades))
    model.mbs.Assemble()
    model.blades.update_stiffening()
    return model


def modes_for_case(spec: TurbineSpec, case: Case, blades: str = "modal") -> list[Mode]:
    """``kanewt modes --backend exudyn``: the modes of ``case``'s operating point."""
    return linear_modes(prepared_model(spec, case, blades))
