r"""Periodic operating point and periodic linearization of a turbine structure with its rotor speed held.

A backend describes its structural model as a :class:`RotorModel`: accelerations ``du/dt = g(q, u)`` over full
state vectors in its DOF order (inactive DOFs: ``du/dt = 0``, so a disabled generator DOF ``GeAz`` keeps its
rate and the rotor turns at ``Omega = u_GeAz``, as ElastoDyn does with ``GenDOF = False``), the active DOFs, and
the blade-1 azimuth ``psi = q_GeAz + q_DrTr + azimuth_offset`` (ElastoDyn's ``LSSTipPxa``, the ``.lin``
header's ``Azimuth``: ``azimuth_offset = AzimB1Up + pi/2``). The linearized state is ``x = [q_a; u_a]``.

Periodic operating point: shooting with Newton's method, not time marching. OpenFAST's ``CalcSteady``
(``FAST_ModGlue.f90, ModGlue_CalcSteady``) marches until the outputs repeat from one revolution to the next;
with blade damping of 0.5 % that took 55 revolutions at 6 rpm. A symmetric rotor (identical blades, no
aerodynamics) has a periodic response in which each blade repeats the motion of the blade ahead of it a third
of a revolution later, ``x(t + T/3) = P x(t)`` (``T = 2 pi / Omega``; ``P`` gives blade ``b`` the coordinates of
blade ``b + 1``, fixed-frame coordinates unchanged), so the unknowns are the states ``x_0`` at the first azimuth
and the equations ``F(x_0) = x(T/3; x_0) - P x_0 = 0`` (with ``N`` not a multiple of 3, or an asymmetric
rotor, the whole revolution with ``P = I``). ``x(T/3; x_0)`` is the nonlinear model integrated with classical
RK4, a whole number of steps of at most ``max_step`` (0.01 s) per azimuth interval ``T / N``. The Newton matrix
is ``dF/dx_0 = Phi - P`` with the monodromy ``Phi`` of the variational equation ``d(dx)/dt = A(t) dx`` along the
current trajectory: ``A`` at the sampled azimuths, a cubic spline in between, ``Phi`` integrated by RK4 on the
trajectory's steps (the iteration then contracts by about 5e-4 per step at 6 rpm; a linear spline would give
0.1). Converged when every state repeats to ``|F_j| <= tol max(range_j, floor)``, ``range_j`` its peak-to-peak
value over the revolution (``CalcSteady`` normalizes its error the same way, with ``TrimTol = 1e-4`` on a
squared, averaged measure; here ``tol = 1e-7``, ``floor = 1e-6`` in the state's SI unit): four or five
iterations from zero deflections.

Linearization: ``A_k = d(u_a, g_a)/d(q_a, u_a)`` at the operating point of each azimuth
``psi_k = psi_0 + 2 pi k / N`` (central differences with steps ``1e-6 max(1, |x_j|)`` unless the model brings its
own), then MBC3 and the azimuth average (:mod:`.mbc3`) and mode identification (:mod:`.campbell`). A parked
rotor (``Omega = 0``) is linearized once, at its initial state.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from harness.errors import CaseError, SimulationError
from harness.physics.integrate import rk4_step
from harness.physics.modal.campbell import CampbellMode, identify_modes
from harness.physics.modal.mbc3 import MBCResult, StateLayout, mbc3

__all__ = ["PeriodicLinearization", "PeriodicOperatingPoint", "RotorModel", "blade_permutation",
           "central_difference_state_matrix", "periodic_linearization", "state_matrices"]

MAX_STEP = 0.01
TOLERANCE = 1e-7
FLOOR = 1e-6
MAX_ITERATIONS = 25
_BLADES = ("B1", "B2", "B3")

Accelerations = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class RotorModel:
    """A backend's structural model as the periodic linearization sees it (see the module docstring)."""

    dof_names: tuple[str, ...]          # all DOFs of q and u (must include GeAz and DrTr), e.g. kanewt's 16
    active: np.ndarray                  # indices of the active DOFs (GeAz not among them)
    accelerations: Accelerations        # (q, u) -> du/dt over all DOFs
    azimuth_offset: float               # psi = q_GeAz + q_DrTr + azimuth_offset (rad)
    symmetric: bool = True              # identical blades: shoot over a third of a revolution
    state_matrix: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None   # (q, u) -> A; None: differences

    @property
    def active_names(self) -> list[str]:
        return [self.dof_names[i] for i in self.active]


def central_difference_state_matrix(model: RotorModel, q0: np.ndarray, u0: np.ndarray,
                                    rel_step: float = 1e-6) -> np.ndarray:
    """``A = d(u_a, g_a)/d(q_a, u_a)`` by central differences, steps ``rel_step max(1, |x_j|)``."""
    act = model.active
    n = act.size
    x0 = np.concatenate([q0[act], u0[act]])
    steps = rel_step * np.maximum(1.0, np.abs(x0))
    a = np.empty((2 * n, 2 * n))
    for k in range(2 * n):
        cols = []
        for sign in (1.0, -1.0):
            x = x0.copy()
            x[k] += sign * steps[k]
            q, u = q0.copy(), u0.copy()
            q[act], u[act] = x[:n], x[n:]
            cols.append(np.concatenate([x[n:], model.accelerations(q, u)[act]]))
        a[:, k] = (cols[0] - cols[1]) / (2 * steps[k])
    return a


@dataclass(frozen=True)
class PeriodicOperatingPoint:
    """The periodic state at ``N`` azimuths: ``states[k] = (q, u)`` over all the model's DOFs."""

    rotor_speed: float          # rad/s
    times: np.ndarray           # (N,) s after the first azimuth
    azimuths: np.ndarray        # (N,) blade-1 azimuth, rad in [0, 2 pi)
    states: np.ndarray          # (N, 2 n_dof)
    iterations: int             # Newton iterations
    residual: float             # max_j |F_j| / max(range_j, floor) at convergence
    sectors: int                # 3: shooting over a third of a revolution with the blade permutation; 1: whole


@dataclass(frozen=True)
class PeriodicLinearization:
    """State matrices ``a[k]`` over ``x = [q_a; u_a]`` of ``dofs`` at the azimuths of the operating point."""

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


def blade_permutation(dofs: Sequence[str]) -> np.ndarray:
    """``perm`` with ``(P x)[i] = x[perm[i]]`` over ``x = [q_a; u_a]``: blade ``b`` takes blade ``b + 1``'s value."""
    index = {d: i for i, d in enumerate(dofs)}
    src = []
    for d in dofs:
        if d[:2] in _BLADES:
            nxt = _BLADES[(_BLADES.index(d[:2]) + 1) % 3] + d[2:]
            if nxt not in index:
                raise CaseError(f"periodic linearization: {d} is active but {nxt} is not; the blades must match")
            src.append(index[nxt])
        else:
            src.append(index[d])
    src_a = np.array(src, dtype=int)
    return np.concatenate([src_a, src_a + len(dofs)])


def state_matrices(model: RotorModel, states: np.ndarray) -> np.ndarray:
    """``A`` at each row ``(q, u)`` of ``states`` (the model's own, or central differences)."""
    nd = len(model.dof_names)
    fn = model.state_matrix
    if fn is None:
        return np.array([central_difference_state_matrix(model, x[:nd], x[nd:]) for x in states])
    return np.array([fn(x[:nd], x[nd:]) for x in states])


class _Shooting:
    """The sector map ``x_0 -> x(T_s; x_0)`` sampled at the azimuth steps, and its Newton matrix."""

    def __init__(self, model: RotorModel, x_start: np.ndarray, n_azimuth: int, sectors: int,
                 max_step: float) -> None:
        self.model = model
        self.nd = len(model.dof_names)
        self.geaz = model.dof_names.index("GeAz")
        self.idx = np.concatenate([model.active, self.nd + model.active])
        self.x_start = np.asarray(x_start, dtype=float).copy()
        omega = float(self.x_start[self.nd + self.geaz])
        self.n_per = n_azimuth // sectors
        self.h_seg = 2.0 * np.pi / omega / n_azimuth
        self.m = max(1, math.ceil(self.h_seg / max_step - 1e-9))
        self.perm = blade_permutation(model.active_names) if sectors > 1 else np.arange(self.idx.size)
        self.sectors = sectors

    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[self.nd:], self.model.accelerations(x[:self.nd], x[self.nd:])])

    def trajectory(self, xa0: np.ndarray) -> np.ndarray:
        """Full states at the ``n_per + 1`` azimuth steps of one sector from active states ``xa0``."""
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
        return state_matrices(self.model, states)

    def newton_matrix(self, a: np.ndarray) -> np.ndarray:
        """``Phi - P``: ``Phi`` of ``dPhi/dt = A(t) Phi`` by RK4 on the trajectory's steps, ``A(t)`` the cubic
        spline through the sampled ``a[k]``."""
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

    def revolution(self, traj: np.ndarray) -> np.ndarray:
        """Full states at the ``N`` azimuths: sector ``s`` is the first sector's permuted ``s`` times, turned on."""
        xa = [traj[:-1, self.idx]]
        for _ in range(self.sectors - 1):
            xa.append(xa[-1][:, self.perm])
        full = np.concatenate([traj[:-1]] * self.sectors)
        full[:, self.idx] = np.concatenate(xa)
        for s in range(self.sectors):
            full[s * self.n_per:(s + 1) * self.n_per, self.geaz] += s * 2.0 * np.pi / self.sectors
        return full


def _shoot(shoot: _Shooting, tol: float) -> tuple[np.ndarray, int, float]:
    """Newton's iteration on the sector map; returns the converged trajectory, iterations and residual."""
    xa0 = shoot.x_start[shoot.idx].copy()
    rpm = shoot.x_start[shoot.nd + shoot.geaz] * 30.0 / np.pi
    residual = math.inf
    for iteration in range(1, MAX_ITERATIONS + 1):
        traj = shoot.trajectory(xa0)
        if not np.all(np.isfinite(traj)):
            raise SimulationError(f"periodic operating point at {rpm:g} rpm: the trajectory became non-finite "
                                  f"(Newton iteration {iteration})")
        f = traj[-1, shoot.idx] - xa0[shoot.perm]
        scale = np.maximum(np.ptp(shoot.revolution(traj)[:, shoot.idx], axis=0), FLOOR)
        residual = float(np.max(np.abs(f) / scale))
        if residual <= tol:
            return traj, iteration, residual
        xa0 = xa0 - np.linalg.solve(shoot.newton_matrix(shoot.state_matrices(traj)), f)
    raise SimulationError(f"no periodic operating point at {rpm:g} rpm after {MAX_ITERATIONS} Newton iterations "
                          f"(periodicity error {residual:.3g} of the state ranges, tolerance {tol:g}); the rotor "
                          "speed may excite a lightly damped mode")


def periodic_linearization(model: RotorModel, x_start: np.ndarray, n_azimuth: int = 36, *,
                           max_step: float = MAX_STEP, tol: float = TOLERANCE) -> PeriodicLinearization:
    """Operating point and state matrices at ``n_azimuth`` azimuths from the initial state ``x_start``
    (``(q, u)`` over all DOFs; the rotor speed is its ``u_GeAz``); one linearization if the rotor is parked."""
    names = tuple(model.dof_names)
    if "GeAz" not in names or "DrTr" not in names:
        raise CaseError("periodic linearization: the model's DOFs must include GeAz and DrTr")
    nd, geaz, drtr = len(names), names.index("GeAz"), names.index("DrTr")
    if geaz in set(model.active.tolist()):
        raise CaseError("periodic linearization: the generator DOF must be off (GenDOF = False) to hold the rotor "
                        "speed")
    x_start = np.asarray(x_start, dtype=float)
    omega = float(x_start[nd + geaz])
    if not math.isfinite(omega) or omega < 0:
        raise CaseError(f"periodic linearization: rotor speed must be >= 0, found {omega} rad/s")
    if not (math.isfinite(max_step) and max_step > 0 and math.isfinite(tol) and tol > 0):
        raise CaseError(f"periodic linearization: max_step and tol must be > 0, found {max_step!r}, {tol!r}")
    if omega == 0.0:
        states = x_start[None].copy()
        sectors, iterations, residual = 1, 0, 0.0
    else:
        sectors = 3 if n_azimuth % 3 == 0 and model.symmetric else 1
        shoot = _Shooting(model, x_start, n_azimuth, sectors, max_step)
        traj, iterations, residual = _shoot(shoot, tol)
        states = shoot.revolution(traj)
    a = state_matrices(model, states)
    azimuths = np.mod(states[:, geaz] + states[:, drtr] + model.azimuth_offset, 2.0 * np.pi)
    times = (2.0 * np.pi / omega / n_azimuth) * np.arange(len(states)) if omega > 0 else np.zeros(1)
    op = PeriodicOperatingPoint(rotor_speed=omega, times=times, azimuths=azimuths, states=states,
                                iterations=iterations, residual=residual, sectors=sectors)
    dofs = tuple(model.active_names)
    return PeriodicLinearization(dofs=dofs, layout=StateLayout.second_order(dofs), operating_point=op, a=a)
