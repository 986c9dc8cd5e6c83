r"""kane_native's periodic linearization: the Campbell diagram of the structure (MBC3 over 36 azimuths).

Operating case (:func:`harness.run.campbell.campbell_case`): aerodynamics off, generator DOF off (the rotor is
held at ``Omega = RotSpeed pi / 30``: ``q_GeAz(t) = q_GeAz(0) + Omega t``, ``u_GeAz = Omega``, as ElastoDyn
does with ``GenDOF = False``), gravity, centrifugal and gyroscopic loads, the yaw spring and the case's
structural damping. The 15 active DOFs are ``TFA1 TFA2 TSS1 TSS2 Yaw DrTr B1F1 B1E1 B1F2 B2F1 ... B3F2`` and the
state is kanewt's ``x = [q_a; u_a]`` (30 states).

Periodic operating point: shooting, not time marching. OpenFAST's ``CalcSteady``
(``FAST_ModGlue.f90, ModGlue_CalcSteady``) marches until the outputs repeat from one revolution to the next;
with blade damping of 0.5 % that took 55 revolutions at 6 rpm. Here the periodicity condition is solved by
Newton's method. A symmetric rotor (identical blades, no aerodynamics) has a periodic response in which each
blade repeats the motion of the blade ahead of it one third of a revolution later,
``x(t + T/3) = P x(t)`` (``T = 2 pi / Omega``; ``P`` moves blade ``b + 1``'s coordinates to blade ``b``, fixed-frame
coordinates unchanged), so the unknowns are the 30 states ``x_0`` at the first azimuth and the equations
``F(x_0) = x(T/3; x_0) - P x_0 = 0`` (with ``N`` not a multiple of 3, or unequal blades, the full revolution
with ``P = I``). ``x(T/3; x_0)`` is the nonlinear model integrated with fixed-step classical RK4, a whole
number of steps of at most ``max_step`` (0.01 s) per azimuth interval ``T / N``. The Newton matrix is
``dF/dx_0 = Phi - P`` with the monodromy ``Phi`` of the variational equation ``dx/dt = A(t) dx`` along the
current trajectory: ``A`` at the sampled azimuths, a cubic spline in between, ``Phi`` integrated with RK4 on
the trajectory's steps (contraction rate of the iteration about 5e-4 at 6 rpm). Converged when every state repeats to
``|F_j| <= tol max(range_j, floor)`` with ``range_j`` its peak-to-peak over the revolution (the normalization
of ``CalcSteady``'s error, which uses ``TrimTol = 1e-4`` on a squared, averaged measure; here ``tol = 1e-7``,
``floor = 1e-6`` in the state's SI unit); three to five iterations from zero deflections.

Linearization: ``A_k`` by :func:`backends.kane_native.linearize.state_matrix` (central differences, step 1e-6
relative) of the compiled model (:class:`~backends.kane_native.fast.FastKane`) at the operating point of each
azimuth, blade-1 azimuth ``psi_k = q_GeAz + q_DrTr + AzimB1Up + pi/2`` (ElastoDyn's ``LSSTipPxa``, the ``.lin``
header's ``Azimuth``), ``psi_k = psi_0 + 2 pi k / N`` in the direction of rotation. The parked rotor
(``RotSpeed = 0``) is linearized once at its initial state with zero deflections, as ``kanewt modes`` does and
as OpenFAST does with ``LinTimes = 0`` (:mod:`backends.openfast.campbell`); no static equilibrium is sought.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from backends.kane_native.fast import FastKane
from backends.kane_native.linearize import state_matrix
from backends.kane_native.model import I_DRTR, I_GEAZ, NDOF, KaneModel
from backends.kane_native.simulate import build, make_rhs
from harness.errors import CaseError, SimulationError
from harness.physics.integrate import rk4_step
from harness.physics.modal.campbell import CampbellMode, identify_modes
from harness.physics.modal.mbc3 import MBCResult, StateLayout, mbc3
from harness.run.campbell import campbell_case, check_azimuths
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

__all__ = ["PeriodicLinearization", "PeriodicOperatingPoint", "campbell_for_case", "periodic_linearization",
           "periodic_operating_point"]

OPTIONS = ("max_step", "tolerance")
MAX_STEP = 0.01
TOLERANCE = 1e-7
FLOOR = 1e-6
MAX_ITERATIONS = 25
_BLADE_NAME = ("B1", "B2", "B3")


@dataclass(frozen=True)
class PeriodicOperatingPoint:
    """The periodic state at ``N`` azimuths: ``states[k]`` = ``(q, u)`` over all 16 DOFs (kanewt order)."""

    rotor_speed: float          # rad/s
    times: np.ndarray           # (N,) s after the first azimuth
    azimuths: np.ndarray        # (N,) blade-1 azimuth (LSSTipPxa), rad in [0, 2 pi)
    states: np.ndarray          # (N, 32)
    iterations: int             # Newton iterations
    residual: float             # max_j |F_j| / max(range_j, floor) at convergence
    sectors: int                # 3: shooting over a third of a revolution with the blade permutation; 1: whole


@dataclass(frozen=True)
class PeriodicLinearization:
    """State matrices ``a[k]`` (kanewt's ``x = [q_a; u_a]`` over ``dofs``) at the azimuths of the operating point."""

    dofs: tuple[str, ...]
    layout: StateLayout
    operating_point: PeriodicOperatingPoint
    a: np.ndarray

    def mbc(self) -> MBCResult:
        op = self.operating_point
        return mbc3(self.a, op.azimuths, op.rotor_speed, self.layout)

    def modes(self) -> list[CampbellMode]:
        """Modes of the azimuth-averaged non-rotating model, sorted by natural frequency."""
        return identify_modes(self.mbc().a_avg, self.layout)


class _Rhs:
    """The compiled model with the ``active`` / ``accelerations`` interface of :func:`state_matrix`."""

    def __init__(self, fast: FastKane) -> None:
        self.fast = fast
        self.active = fast.active

    def accelerations(self, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, None]:
        return self.fast.rhs(q, u), None


def _blade_permutation(dofs: Sequence[str]) -> np.ndarray:
    """``perm`` with ``(P x)[i] = x[perm[i]]`` over ``x = [q_a; u_a]``: blade ``b`` takes blade ``b + 1``'s value."""
    index = {d: i for i, d in enumerate(dofs)}
    src = []
    for d in dofs:
        if d[:2] in _BLADE_NAME:
            nxt = _BLADE_NAME[(_BLADE_NAME.index(d[:2]) + 1) % 3] + d[2:]
            src.append(index[nxt])
        else:
            src.append(index[d])
    src_a = np.array(src, dtype=int)
    return np.concatenate([src_a, src_a + len(dofs)])


def _symmetric_rotor(model: KaneModel) -> bool:
    cone = np.broadcast_to(model.cb, (3,))
    return bool(np.allclose(cone, cone[0], rtol=0, atol=1e-15) and np.all(model.tip_mass == model.tip_mass[0]))


class _Shooting:
    """The sector map ``x_0 -> x(T_s; x_0)`` sampled at the azimuth steps, and its Newton matrix."""

    def __init__(self, model: KaneModel, x_start: np.ndarray, omega: float, n_azimuth: int, sectors: int,
                 max_step: float) -> None:
        self.fast = FastKane(model)
        self.rhs = make_rhs(self.fast, None)
        self.lin = _Rhs(self.fast)
        act = self.fast.active
        self.idx = np.concatenate([act, NDOF + act])
        self.x_start = x_start.copy()
        self.x_start[NDOF + I_GEAZ] = omega
        self.n_per = n_azimuth // sectors
        self.h_seg = 2.0 * np.pi / omega / n_azimuth
        self.m = max(1, math.ceil(self.h_seg / max_step - 1e-9))
        self.perm = _blade_permutation(model.dofs) if sectors > 1 else np.arange(self.idx.size)

    def trajectory(self, xa0: np.ndarray) -> np.ndarray:
        """Full states (32) at the ``n_per + 1`` azimuth steps of one sector from active states ``xa0``."""
        x = self.x_start.copy()
        x[self.idx] = xa0
        out = [x.copy()]
        h = self.h_seg / self.m
        t = 0.0
        for _ in range(self.n_per):
            for _ in range(self.m):
                x = rk4_step(self.rhs, t, x, h)
                t += h
            out.append(x.copy())
        return np.array(out)

    def state_matrices(self, states: np.ndarray) -> np.ndarray:
        return np.array([state_matrix(self.lin, x[:NDOF], x[NDOF:]) for x in states])

    def newton_matrix(self, a: np.ndarray) -> np.ndarray:
        """``Phi - P``: ``Phi`` of ``dPhi/dt = A(t) Phi`` by RK4 on the trajectory's steps, ``A(t)`` the cubic
        spline through the sampled ``a[k]`` (a linear one would leave Newton a 10 % contraction rate)."""
        n = a.shape[1]
        h = self.h_seg / self.m
        n_steps = self.n_per * self.m
        a_t = CubicSpline(self.h_seg * np.arange(self.n_per + 1), a, axis=0)(0.5 * h * np.arange(2 * n_steps + 1))
        phi = np.eye(n)
        for k in range(n_steps):
            a0, am, a1 = a_t[2 * k], a_t[2 * k + 1], a_t[2 * k + 2]
            k1 = a0 @ phi
            k2 = am @ (phi + 0.5 * h * k1)
            k3 = am @ (phi + 0.5 * h * k2)
            k4 = a1 @ (phi + h * k3)
            phi = phi + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        p = np.zeros((n, n))
        p[np.arange(n), self.perm] = 1.0
        return phi - p

    def revolution(self, traj: np.ndarray, sectors: int) -> np.ndarray:
        """Active states at the ``N`` azimuths of the revolution from one sector's samples."""
        xa = traj[:-1, self.idx]
        blocks = [xa]
        for _ in range(sectors - 1):
            blocks.append(blocks[-1][:, self.perm])
        return np.concatenate(blocks)


def periodic_operating_point(model: KaneModel, x_start: np.ndarray, n_azimuth: int = 36, *,
                             max_step: float = MAX_STEP, tol: float = TOLERANCE
                             ) -> tuple[PeriodicOperatingPoint, np.ndarray]:
    """The periodic operating point of ``model`` (GenDOF off) from the initial state ``x_start`` (32,).

    The rotor speed is ``x_start[NDOF + GeAz]``. Returns the operating point and the state matrices at its
    azimuths (``(N, 2 n_a, 2 n_a)``); see the module docstring for the method.
    """
    if "GeAz" in model.dofs:
        raise CaseError("kane_native Campbell: the generator DOF must be off (GenDOF = False) to hold the rotor speed")
    omega = float(x_start[NDOF + I_GEAZ])
    if not math.isfinite(omega) or omega < 0:
        raise CaseError(f"kane_native Campbell: rotor speed must be >= 0, found {omega} rad/s")
    if omega == 0.0:
        return _parked(model, x_start)
    sectors = 3 if n_azimuth % 3 == 0 and _symmetric_rotor(model) else 1
    shoot = _Shooting(model, x_start, omega, n_azimuth, sectors, max_step)
    xa0 = shoot.x_start[shoot.idx].copy()
    residual = math.inf
    for iteration in range(1, MAX_ITERATIONS + 1):
        traj = shoot.trajectory(xa0)
        if not np.all(np.isfinite(traj)):
            raise SimulationError(f"kane_native Campbell: the trajectory became non-finite at {omega * 30 / np.pi:g} "
                                  f"rpm (Newton iteration {iteration})")
        f = traj[-1, shoot.idx] - xa0[shoot.perm]
        scale = np.maximum(np.ptp(shoot.revolution(traj, sectors), axis=0), FLOOR)
        residual = float(np.max(np.abs(f) / scale))
        if residual <= tol:
            break
        a_sector = shoot.state_matrices(traj)
        xa0 = xa0 - np.linalg.solve(shoot.newton_matrix(a_sector), f)
    else:
        raise SimulationError(f"kane_native Campbell: no periodic operating point at {omega * 30 / np.pi:g} rpm after "
                              f"{MAX_ITERATIONS} Newton iterations (periodicity error {residual:.3g} of the state "
                              f"ranges, tolerance {tol:g}); the rotor speed may excite a lightly damped mode")
    states = _revolution_states(shoot, traj, sectors)
    a = shoot.state_matrices(states)
    times = shoot.h_seg * np.arange(n_azimuth)
    op = PeriodicOperatingPoint(rotor_speed=omega, times=times, azimuths=_azimuths(model, states), states=states,
                                iterations=iteration, residual=residual, sectors=sectors)
    return op, a


def _revolution_states(shoot: _Shooting, traj: np.ndarray, sectors: int) -> np.ndarray:
    """Full 32-states at the ``N`` azimuths: sector ``s`` is the first sector's, permuted ``s`` times, turned on."""
    xa = shoot.revolution(traj, sectors)
    base = np.concatenate([traj[:-1]] * sectors)
    base[:, shoot.idx] = xa
    for s in range(sectors):
        base[s * shoot.n_per:(s + 1) * shoot.n_per, I_GEAZ] += s * 2.0 * np.pi / sectors
    return base


def _azimuths(model: KaneModel, states: np.ndarray) -> np.ndarray:
    """Blade-1 azimuth ``q_GeAz + q_DrTr + AzimB1Up + pi/2`` (ElastoDyn's LSSTipPxa) in [0, 2 pi)."""
    return np.mod(states[:, I_GEAZ] + states[:, I_DRTR] + model.params.azim_b1_up + 0.5 * np.pi, 2.0 * np.pi)


def _parked(model: KaneModel, x_start: np.ndarray) -> tuple[PeriodicOperatingPoint, np.ndarray]:
    states = x_start[None].copy()
    a = np.array([state_matrix(_Rhs(FastKane(model)), x_start[:NDOF], x_start[NDOF:])])
    op = PeriodicOperatingPoint(rotor_speed=0.0, times=np.zeros(1), azimuths=_azimuths(model, states), states=states,
                                iterations=0, residual=0.0, sectors=1)
    return op, a


def periodic_linearization(spec: TurbineSpec, case: Case, rpm: float, n_azimuth: int = 36, *,
                           max_step: float = MAX_STEP, tol: float = TOLERANCE) -> PeriodicLinearization:
    """kane_native's linearization of ``campbell_case(case, rpm)`` at ``n_azimuth`` azimuths (one if parked)."""
    n_azimuth = check_azimuths(n_azimuth)
    setup = build(spec, campbell_case(case, rpm))
    model = setup.model
    op, a = periodic_operating_point(model, setup.x0, n_azimuth, max_step=max_step, tol=tol)
    return PeriodicLinearization(dofs=tuple(model.dofs), layout=StateLayout.second_order(model.dofs),
                                 operating_point=op, a=a)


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
