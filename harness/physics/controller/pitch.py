"""Blade pitch between the controller and ElastoDyn: ServoDyn's pitch command and how ElastoDyn uses it.

ServoDyn side (``ServoDyn.f90``, ``Pitch_CalcOutput``), evaluated at every ServoDyn output time ``t``:

* ``t < TPCOn`` or ``PCMode = 0``: ``BlPitchCom = PitNeut``, ``BlPRateCom = 0`` ("maintain initial pitch
  angles"). This is the *PitNeut trap*: the held pitch is ServoDyn's ``PitNeut``, not ElastoDyn's
  initial ``BlPitch``; if they differ, ElastoDyn's pitch jumps to ``PitNeut`` at the very first output
  (t = 0), because with ``PitchDOF = False`` ElastoDyn's pitch *is* ServoDyn's command.
* ``PCMode = 5`` (Bladed DLL): the DLL's demand ``BlPitchCom_dll`` (records 42-44 for ``Ptch_Cntrl = 1``,
  record 45 for all blades otherwise) is held between DLL calls (a zero-order hold over ``DLL_DT``), or,
  with ``DLL_Ramp = True``, ramped linearly from the previous demand ``PrevBlPitch``:
  ``BlPitchCom = PrevBlPitch + (t - LastTimeCalled)/DLL_DT (BlPitchCom_dll - PrevBlPitch)``
  (this delays the command by one ``DLL_DT``). The rate is the finite difference
  ``BlPRateCom = (BlPitchCom_dll - PrevBlPitch)/DLL_DT`` whether or not the ramp is on.
  Both then pass through a first-order low-pass filter with ``alpha = exp(-2 pi DT BPCutoff)``
  (``BladedInterface_Init``): the filter state is advanced once per time step (when
  ``t - DT = LastTimeFiltered``), ``x <- alpha x + (1 - alpha) c``, and the output is
  ``alpha x + (1 - alpha) c``. ROSCO's ServoDyn file uses ``BPCutoff = 9999.9`` Hz, so ``alpha`` is
  ``exp(-314) ~ 1e-137``: no filtering. There is no rate limit and no actuator model in ServoDyn; a
  controller that wants an actuator models it itself (ROSCO: ``PA_Mode``, off in the NREL-5MW file).
* ``BlPitchMom = -PitSpr (BlPitch - BlPitchCom) - PitDamp (BlPRate - BlPRateCom)`` is sent too but
  ElastoDyn adds it only to an *enabled* pitch DOF (``FillAugMat``), so it is unused with
  ``PitchDOF = False``.

ElastoDyn side (``ElastoDyn.f90``) with ``PitchDOF = False``:

* The blade pitch angle is the input ``u%BlPitchCom``: ``SetCoordSy`` rotates the blade frame
  ``j1 = cos(theta) i1 - sin(theta) i2``, ``j2 = sin(theta) i1 + cos(theta) i2`` with
  ``theta = u%BlPitchCom(K)``; the output ``y%BlPitch = u%BlPitchCom`` and ``y%BlPRate = 0``.
* The pitch *rate* does not enter the equations: the pitch DOF's partial angular velocity
  ``-j3`` exists (``CalculateAngularPosVelPAcc``), but it is multiplied by ``x%QDT(DOF_BP)``, which
  stays at its initial value 0 for a disabled DOF (``Init_ContStates`` sets it to 0 and only enabled DOFs
  get accelerations). So the blade's angular velocity has no pitch-rate term, there is no pitch-rate
  Coriolis/gyroscopic term and no pitch inertia (``PitchIner`` is zeroed for a disabled DOF): pitch is a
  quasi-static, time-varying parameter of the kinematics. ``BlPRateCom`` is not used by ElastoDyn.
* Within an ElastoDyn step from ``t_n`` to ``t_n+1`` the pitch at a stage time comes from
  ``ED_Input_ExtrapInterp`` over the input history, ``Angles_ExtrapInterp`` (linear, after moving the
  older angle by multiples of 2 pi to within pi of the newer one; ``NWTC_Num.f90``). In loose coupling
  the two inputs are ServoDyn's commands at ``t_n`` and ``t_n+1`` (the latter computed before
  ElastoDyn's step), so the pitch is *interpolated* linearly across the step:
  :func:`elastodyn_pitch_input`.

Angles are in rad, rates in rad/s, times in s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "add_or_sub_2pi",
    "angles_extrap_interp",
    "elastodyn_pitch_input",
    "dll_pitch_demand",
    "BladePitchFilter",
    "pitch_command",
    "equal_real_nos",
]

TWO_PI = 2.0 * math.pi
_EQUAL_TOL = 50.0 * float(np.finfo(np.float64).eps)


def equal_real_nos(a: float, b: float) -> bool:
    """``EqualRealNos`` (``NWTC_Num.f90``, double precision): ``|a - b| <= max(|a + b|, 1) 50 eps``."""
    return abs(a - b) <= max(abs(a + b), 1.0) * _EQUAL_TOL


def add_or_sub_2pi(old: float, new: float) -> float:
    """``AddOrSub2Pi`` (``NWTC_Num.f90``): ``new`` shifted by multiples of 2 pi to within pi of ``old``."""
    new = new + int((old - new) / TWO_PI) * TWO_PI
    for _ in range(10):
        delta = old - new
        if abs(delta) <= math.pi or equal_real_nos(old, new):
            break
        new += math.copysign(TWO_PI, delta)
    return new


def angles_extrap_interp(angle_1: float, angle_2: float, t_1: float, t_2: float, t_out: float) -> float:
    """``Angles_ExtrapInterp1`` (``NWTC_Num.f90``): linear in time through (t_1, angle_1), (t_2, angle_2).

    ``angle_1`` is the newer value (``t_1 > t_2``); ``angle_2`` is first moved to within pi of it.
    """
    if angle_1 == angle_2:
        return angle_1
    a2 = add_or_sub_2pi(angle_1, angle_2)
    return angle_1 + (a2 - angle_1) * (t_out - t_1) / (t_2 - t_1)


def elastodyn_pitch_input(com_n: Sequence[float], com_next: Sequence[float], s: float) -> np.ndarray:
    """ElastoDyn's ``BlPitchCom`` at ``t_n + s DT`` from ServoDyn's commands at ``t_n`` and ``t_n+1``.

    ``ED_Input_ExtrapInterp`` with inputs at (``t_n+1``, ``t_n``), i.e. :func:`angles_extrap_interp` per
    blade; ``s`` in [0, 1] within the step (0.5 for the RK4 midpoints, 1 for the ABM4 corrector).
    """
    return np.array([angles_extrap_interp(b, a, 1.0, 0.0, s) for a, b in zip(com_n, com_next, strict=True)])


def dll_pitch_demand(t: float, last_time_called: float, dll_dt: float, prev_pitch: np.ndarray,
                     dll_pitch: np.ndarray, ramp: bool) -> tuple[np.ndarray, np.ndarray]:
    """ServoDyn's unfiltered pitch command and rate from the DLL's demand (``Pitch_CalcOutput``, ``PCMode = 5``).

    Returns ``(BlPitchCom, BlPRateCom)``: the held demand (or the ``DLL_Ramp`` ramp from ``prev_pitch``)
    and the finite-difference rate ``(dll_pitch - prev_pitch)/DLL_DT``.
    """
    rate = (dll_pitch - prev_pitch) / dll_dt
    if ramp:
        factor = (t - last_time_called) / dll_dt
        return prev_pitch + factor * (dll_pitch - prev_pitch), rate
    return dll_pitch.copy(), rate


@dataclass
class BladePitchFilter:
    """ServoDyn's low-pass filter on the DLL pitch command (``BPCutoff``; ``Pitch_CalcOutput``).

    ``alpha = exp(-2 pi DT BPCutoff)``. Both states start at 0: ``SrvD_Init`` (v5.0.0) sets the pitch
    state to ``BlPitchInit`` and then overwrites it with 0 after allocating the rate state (which is left
    at its allocation value, 0). They are advanced at most once per time step, the first time ``t - DT``
    equals the last filter time (initially ``-DT``, so the first update is at ``t = 0``).
    """

    dt: float
    cutoff_hz: float
    num_blades: int = 3
    pitch_state: np.ndarray = field(init=False)
    rate_state: np.ndarray = field(init=False)
    last_time_filtered: float = field(init=False)

    def __post_init__(self) -> None:
        if not self.cutoff_hz > 0.0:
            raise ValueError(f"BPCutoff must be greater than 0, found {self.cutoff_hz}")
        self.alpha = math.exp(-2.0 * math.pi * self.dt * self.cutoff_hz)
        self.pitch_state = np.zeros(self.num_blades)
        self.rate_state = np.zeros(self.num_blades)
        self.last_time_filtered = -self.dt

    def __call__(self, t: float, pitch: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = self.alpha
        if equal_real_nos(t - self.dt, self.last_time_filtered):
            self.pitch_state = a * self.pitch_state + (1.0 - a) * pitch
            self.rate_state = a * self.rate_state + (1.0 - a) * rate
            self.last_time_filtered = t
        return a * self.pitch_state + (1.0 - a) * pitch, a * self.rate_state + (1.0 - a) * rate


def pitch_command(t: float, pcmode: int, tpcon: float, pit_neut: Sequence[float],
                  dll_command: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """ServoDyn's ``(BlPitchCom, BlPRateCom)`` at ``t`` for ``PCMode`` 0 or 5 (``Pitch_CalcOutput``).

    ``dll_command`` is the (filtered) DLL command and rate for ``PCMode = 5``; before ``TPCOn`` and for
    ``PCMode = 0`` the command is ``PitNeut`` with zero rate (the PitNeut trap, see the module docstring).
    Override pitch maneuvers (``TPitManS``) are not modelled.
    """
    if pcmode not in (0, 5):
        raise ValueError(f"PCMode must be 0 (none) or 5 (Bladed DLL) here, found {pcmode}")
    if pcmode == 5 and t >= tpcon:
        if dll_command is None:
            raise ValueError("PCMode = 5 needs the DLL's pitch command")
        return np.array(dll_command[0], dtype=float), np.array(dll_command[1], dtype=float)
    neutral = np.array(pit_neut, dtype=float)
    return neutral, np.zeros_like(neutral)
