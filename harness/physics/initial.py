"""ElastoDyn's initial conditions and its azimuth wrap, for every ElastoDyn-class backend.

Initial state (ElastoDyn.f90 ``Init_ContStates``, OpenFAST v5.0.0), in kanewt's DOF order
(:mod:`harness.spec.dofs`), SI units and radians:

* generator azimuth ``q_GeAz = Azimuth - AzimB1Up - pi/2`` wrapped to [0, 2 pi) (``Zero2TwoPi``), its rate
  ``u_GeAz = RotSpeed`` (rpm -> rad/s); drivetrain twist and its rate 0;
* nacelle yaw ``q_Yaw = NacYaw``, rate 0;
* tower ``q_TFA1 = TTDspFA`` and ``q_TSS1 = -TTDspSS`` (q_TSS moves the top along -y); a second mode takes
  the value only when the first is switched off; rates 0;
* blades: ``(q_F1, q_E1)`` of every blade from the tip deflections OoPDefl and IPDefl
  (:func:`initial_blade_modes`, ElastoDyn ``InitBlDefl``), ``q_F2 = 0``, rates 0;
* every DOF the case switches off starts at 0 (except the rigid-body angles above, which ElastoDyn sets
  whether or not their DOF is enabled).

After every time step ElastoDyn keeps the rotor azimuth below 2 pi (``ED_UpdateStates``):
``q_GeAz -= 2 pi`` when ``q_GeAz + q_DrTr >= 2 pi`` (:func:`wrap_azimuth`).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from harness.physics.structure import BladeParameters, TurbineParameters
from harness.spec.cases import Case, Initial
from harness.spec.dofs import (
    DOF_NAMES,
    I_GEAZ,
    I_YAW,
    MODE_E1,
    MODE_F1,
    NB,
    NDOF,
    blade_dof,
    dofs_from_flags,
)

TWO_PI = 2.0 * np.pi


def initial_blade_modes(bp: BladeParameters, oop: float, ip: float, pitch_rad: float, flap1: bool,
                        edge: bool) -> tuple[float, float]:
    """ElastoDyn ``InitBlDefl``: the modal amplitudes ``(q_F1, q_E1)`` (m) giving the tip deflections
    ``oop`` (m, along the coned i1) and ``ip`` (m, along i2), with the twisted tip shapes (phi along j1,
    psi along j2) turned by the pitch angle ``pitch_rad``:

        oop = (phi_F1 cos p + psi_F1 sin p) q_F1 + (phi_E1 cos p + psi_E1 sin p) q_E1
        ip  = (-phi_F1 sin p + psi_F1 cos p) q_F1 + (-phi_E1 sin p + psi_E1 cos p) q_E1

    solved for both when both modes are on; with one mode only its own equation (the other deflection is
    then ignored); (0, 0) with neither."""
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    f, e = MODE_F1, MODE_E1
    a = np.array([[bp.phi_tip[f] * cp + bp.psi_tip[f] * sp, bp.phi_tip[e] * cp + bp.psi_tip[e] * sp],
                  [-bp.phi_tip[f] * sp + bp.psi_tip[f] * cp, -bp.phi_tip[e] * sp + bp.psi_tip[e] * cp]])
    if flap1 and edge:
        qf, qe = np.linalg.solve(a, [oop, ip])
        return float(qf), float(qe)
    if flap1:
        return float(oop / a[0, 0]), 0.0
    if edge:
        return 0.0, float(ip / a[1, 1])
    return 0.0, 0.0


def initial_azimuth(params: TurbineParameters, initial: Initial) -> float:
    """``Azimuth - AzimB1Up - pi/2`` (rad), not wrapped: the generator azimuth q_GeAz at t = 0 of a model
    that keeps the rotor angle continuous (ElastoDyn wraps it, :func:`initial_state`)."""
    return float(np.deg2rad(initial.Azimuth)) - params.azim_b1_up - 0.5 * np.pi


def initial_state(params: TurbineParameters, case: Case, dofs: Iterable[str] | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``(q0, u0)``: the 16-vectors of ElastoDyn's initial coordinates and rates of ``case`` on the turbine
    ``params`` (module docstring). The enabled DOFs are ``dofs`` (names of :mod:`harness.spec.dofs`), by
    default those the case's flags switch on."""
    ini = case.initial
    active = set(dofs_from_flags(case.dofs) if dofs is None else dofs)
    q = np.zeros(NDOF)
    u = np.zeros(NDOF)
    for modes, value in ((("TFA1", "TFA2"), ini.TTDspFA), (("TSS1", "TSS2"), -ini.TTDspSS)):
        enabled = [d for d in modes if d in active]
        if enabled:                  # the first enabled mode of the family takes the tower-top deflection
            q[DOF_NAMES.index(enabled[0])] = value
    q[I_YAW] = np.deg2rad(ini.NacYaw)
    q[I_GEAZ] = initial_azimuth(params, ini) % TWO_PI
    u[I_GEAZ] = ini.RotSpeed * np.pi / 30.0
    pitch = float(np.deg2rad(ini.BlPitch))
    for k in range(NB):
        flap1, edge = (DOF_NAMES[blade_dof(k, m)] in active for m in ("F1", "E1"))
        qf, qe = initial_blade_modes(params.blade, ini.OoPDefl, ini.IPDefl, pitch, flap1, edge)
        q[blade_dof(k, "F1")] = qf
        q[blade_dof(k, "E1")] = qe
    return q, u


def wrap_azimuth(q_geaz: float, q_drtr: float) -> float:
    """ElastoDyn's azimuth wrap after a step (``ED_UpdateStates``): ``q_GeAz - 2 pi`` when
    ``q_GeAz + q_DrTr >= 2 pi``, else ``q_GeAz`` (rad)."""
    return q_geaz - TWO_PI if q_geaz + q_drtr >= TWO_PI else q_geaz
