"""ServoDyn with a Bladed DLL (ROSCO) in OpenFAST's loose coupling, driving the Exudyn turbine.

The same sequence as kane_native and OpenFAST v5.0.0 (``FAST_Solver.f90`` ``FAST_SolverStep0``/
``FAST_SolverStep``; :class:`harness.physics.controller.coupling.LooseServoCoupling` does the ServoDyn side):

* t = 0 (before the solver starts): ServoDyn's inputs ``y_init`` from the initial state (motion and hub wind;
  the load- and acceleration-dependent records are 0, as no loads or accelerations exist yet in Exudyn), the
  DLL's first call gives ``out_0``, whose pitch the blades already have (``PitNeut = BlPitch``) and whose
  torque the generator gets;
* at the start of each step ``t_n`` (Exudyn's pre-step function, the converged state at ``t_n``): ElastoDyn's
  outputs ``y_n`` from the state (:func:`servo_inputs`) go into ServoDyn's input history, then ServoDyn at
  ``t_n+1`` with the extrapolated inputs ``2 y_n - y_n-1`` (the DLL call at ``t_n+1``, ``DLL_DT`` hold)
  gives ``out_n+1``;
* over the step the commands are ElastoDyn's inputs interpolated between ``out_n`` and ``out_n+1``
  (``ED_Input_ExtrapInterp1``): the blade pitch per blade through
  :func:`~harness.physics.controller.pitch.elastodyn_pitch_input` (:class:`PrescribedPitch`; the rotation of
  each blade-root clamp about the pitch axis holds the step-end value, to which the blades are turned at the
  step start after the loads, :meth:`ExudynServo.advance_pitch`: the pitch is an angle, never a rate, as in
  ElastoDyn) and the generator torque linearly (a ``LoadCoordinate`` user function on the HSS coordinate,
  ``-GenTrq``).

Outputs at ``t_n``: ``BlPitchC1..3`` = ``BldPitch1..3`` (``PitchDOF = False``: ElastoDyn's pitch is the
command), ``GenTq``, ``GenPwr`` (ServoDyn's, from the extrapolated speed) of ``out_n``.

ServoDyn's yaw moment is not applied: Exudyn's yaw spring-damper is implicit (``turbine.py``), as in the
cases without a DLL.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.errors import SimulationError
from harness.physics.controller.avrswap import ServoInputs
from harness.physics.controller.coupling import LooseServoCoupling
from harness.physics.controller.pitch import elastodyn_pitch_input
from harness.physics.controller.servo import SERVO_UNITS, ServoDyn, servo_channels
from harness.physics.controller.servodyn import ServoOutputs

__all__ = ["PrescribedPitch", "ExudynServo", "servo_inputs", "PITCH_UNITS"]

TWO_PI = 2.0 * math.pi
#: largest difference (rad) between the DLL's first pitch command and the initial BlPitch (ROSCO returns the
#: measured pitch at its first call: a float32 round-off)
PITCH_START_TOL = 1e-6
#: ServoDyn's channels and ElastoDyn's pitch (``BldPitch{k}`` = ``BlPitchC{k}`` with ``PitchDOF = False``)
PITCH_UNITS: dict[str, str] = {**SERVO_UNITS, **{f"BldPitch{k}": "(deg)" for k in (1, 2, 3)}}


@dataclass
class PrescribedPitch:
    """The blade pitch per blade (rad) within the current step: ElastoDyn's input interpolation between the
    commands ``com_n`` at ``t_n`` and ``com_next`` at ``t_n + dt`` (``Angles_ExtrapInterp``, 2 pi-aware).

    Outside the step the end values are held (Exudyn only evaluates its constraints within the step).
    """

    dt: float
    com_n: np.ndarray
    t_n: float = 0.0
    com_next: np.ndarray | None = None

    def set_step(self, t_n: float, com_n: np.ndarray, com_next: np.ndarray) -> None:
        """The step ``[t_n, t_n + dt]`` with the commands at its ends."""
        self.t_n = float(t_n)
        self.com_n = np.asarray(com_n, dtype=float)
        self.com_next = np.asarray(com_next, dtype=float)

    def at(self, t: float) -> np.ndarray:
        """The pitch (rad) of every blade at time ``t`` (s)."""
        if self.com_next is None:
            return self.com_n.copy()
        s = min(max((t - self.t_n) / self.dt, 0.0), 1.0)
        return elastodyn_pitch_input(self.com_n, self.com_next, s)

    def held(self) -> np.ndarray:
        """The pitch (rad) of every blade at the step end ``t_n + dt``, which the root clamps hold over the
        step (the blades are turned to it at the step start, :meth:`ExudynServo.advance_pitch`)."""
        return self.at(self.t_n + self.dt)

    def root_offset(self, k: int, pitch_ref: float) -> Callable[[Any, float, int, Any], list[float]]:
        """Exudyn's ``offsetUserFunction`` of blade ``k``'s root clamp, whose hub-side frame is the blade frame
        pitched by ``pitch_ref`` (rad): the extra Tait-Bryan rotation ``(0, 0, -(pitch_k(t) - pitch_ref))``
        about the pitch axis j3 (positive pitch turns j1, j2 about ``-j3``; ``frames.pitched_rotation``)."""
        def offset(mbs: Any, t: float, item: int, par: Any) -> list[float]:
            return [0.0, 0.0, 0.0, 0.0, 0.0, -(float(self.held()[k]) - pitch_ref)]

        return offset


@dataclass
class TorqueCommand:
    """The generator torque (N m) within the current step: linear between ``out_n`` and ``out_n+1``."""

    dt: float
    t_n: float = 0.0
    trq_n: float = 0.0
    trq_next: float | None = None

    def at(self, t: float) -> float:
        if self.trq_next is None:
            return self.trq_n
        s = min(max((t - self.t_n) / self.dt, 0.0), 1.0)
        return self.trq_n + s * (self.trq_next - self.trq_n)

    def load(self, mbs: Any, t: float, load: float) -> float:
        """Exudyn's ``loadUserFunction`` of the HSS coordinate load: ``-GenTrq(t)``."""
        return -self.at(t)


def _out(mbs: Any, kind: str, item: Any, var: str) -> np.ndarray:
    import exudyn as exu

    ov, cur = getattr(exu.OutputVariableType, var), exu.ConfigurationType.Current
    if kind == "node":
        return np.ravel(mbs.GetNodeOutput(item, ov, cur))
    return np.ravel(mbs.GetObjectOutput(item, ov))


def servo_inputs(model: Any, pitch: np.ndarray, hub_wind: np.ndarray, gen_trq: float | None,
                 loads: bool) -> ServoInputs:
    """ServoDyn's inputs from the Exudyn state (``FAST_Mapping.f90`` ``Custom_ED_to_SrvD``, ElastoDyn's outputs;
    SI units, angles in rad).

    ``BlPitch`` = ``pitch`` (the command the blades have); ``HSS_Spd = |GBRatio| qd_GeAz``; ``RotSpeed = qd_GeAz +
    qd_DrTr``; ``Yaw = YawAngle`` and ``YawRate`` of the yaw coordinate; ``LSSTipPxa = q_GeAz + q_DrTr + AzimB1Up +
    pi/2`` in [0, 2 pi); the hub wind ``hub_wind`` (3,) m/s at the moving apex (``with_wind``). With ``loads``
    (the state's accelerations and reaction forces exist): ``LSShftMxa`` = the torque the massless gearbox
    passes on, ``GBRatio (GenTrq + GenIner GBRatio qdd_GeAz)`` (N m, ``gen_trq`` the generator torque at the
    time), ``RotPwr = RotSpeed LSShftMxa`` (W), ``RootMxc/RootMyc 1..3`` (N m; the root clamps' torques, coned
    frame, :meth:`ModalBlades.root_moments`) and ``YawBrTAxp/TAyp`` (m/s^2): the yaw bearing's acceleration
    along ``b1`` and ``-b3`` (x and y of the tower-top frame), gravity excluded as in ElastoDyn's ``LinAccEO``.
    The other load records stay 0 (ROSCO 2.10.6 reads none of them).
    """
    p = model.params
    geaz, geaz_d = float(_out(model.mbs, "node", model.node_geaz, "Coordinates")[0]), \
        float(_out(model.mbs, "node", model.node_geaz, "Coordinates_t")[0])
    if model.drivetrain_flexible:
        drtr = float(_out(model.mbs, "object", model.drivetrain, "Displacement")[0])
        drtr_d = float(_out(model.mbs, "object", model.drivetrain, "Velocity")[0])
    else:
        drtr = drtr_d = 0.0
    yaw = float(_out(model.mbs, "object", model.yaw_spring, "Displacement")[0])
    yaw_d = float(_out(model.mbs, "object", model.yaw_spring, "Velocity")[0])
    rot_speed = geaz_d + drtr_d
    values: dict[str, object] = {
        "bl_pitch": tuple(float(a) for a in pitch), "hss_spd": abs(p.gb_ratio) * geaz_d, "rot_speed": rot_speed,
        "yaw": yaw, "yaw_angle": yaw, "yaw_rate": yaw_d,
        "lss_tip_pxa": (geaz + drtr + p.azim_b1_up + 0.5 * math.pi) % TWO_PI}
    if loads:
        geaz_dd = float(_out(model.mbs, "node", model.node_geaz, "Coordinates_tt")[0])
        lss = p.gb_ratio * ((gen_trq or 0.0) + p.gen_iner * p.gb_ratio * geaz_dd)
        mxc, myc = model.blades.root_moments(pitch)
        brg = model.extra["bearing_node"]
        acc = _out(model.mbs, "node", brg, "Acceleration")
        r_b = _out(model.mbs, "node", brg, "RotationMatrix").reshape(3, 3)
        values.update(rot_pwr=rot_speed * lss, lss_tip_mxa=lss, root_mxc=tuple(mxc), root_myc=tuple(myc),
                      yaw_br_taxp=float(acc @ r_b[:, 0]), yaw_br_tayp=float(acc @ r_b[:, 1]))
    return ServoInputs(**values).with_wind(float(hub_wind[0]), float(hub_wind[1]))  # type: ignore[arg-type]


@dataclass
class ExudynServo:
    """ServoDyn (``servo``, with its DLL) coupled to an Exudyn turbine (module docstring).

    ``hub_wind(t, apex)`` is InflowWind's velocity at the moving hub. Use: :meth:`install` before
    ``mbs.Assemble()``, :meth:`start` after it (t = 0), :meth:`pre_step` at the start of every step.
    """

    model: Any
    servo: ServoDyn
    dt: float
    hub_wind: Callable[[float, np.ndarray], np.ndarray]
    pitch: PrescribedPitch = field(init=False)
    torque: TorqueCommand = field(init=False)
    coupling: LooseServoCoupling = field(init=False)
    records: dict[float, dict[str, float]] = field(default_factory=dict)
    out_n: ServoOutputs | None = None

    def __post_init__(self) -> None:
        nb = self.model.params.spec.rotor.NumBl
        self.pitch = PrescribedPitch(self.dt, np.full(nb, self.model.init.pitch))
        self.torque = TorqueCommand(self.dt)
        self.coupling = LooseServoCoupling(self.servo)

    def install(self) -> None:
        """The pitch drives of the blade-root clamps and the generator-torque load (before ``Assemble``)."""
        import exudyn.itemInterface as eii

        self.model.blades.prescribe_pitch(self.pitch)
        if self.model.case.dofs["GenDOF"]:
            self.model.mbs.AddLoad(eii.LoadCoordinate(markerNumber=self.model.marker_hss, load=0.0,
                                                      loadUserFunction=self.torque.load))

    def _hub_apex(self) -> np.ndarray:
        import exudyn as exu

        return np.ravel(self.model.mbs.GetObjectOutputBody(self.model.hub, exu.OutputVariableType.Position,
                                                           localPosition=[0.0, 0.0, 0.0],
                                                           configuration=exu.ConfigurationType.Current))

    def _measure(self, t: float, loads: bool) -> ServoInputs:
        gen = None if self.out_n is None else self.out_n.gen_trq
        return servo_inputs(self.model, self.pitch.at(t), self.hub_wind(t, self._hub_apex()), gen, loads)

    def _keep(self, t: float, out: ServoOutputs) -> None:
        row = servo_channels(out)
        for k in range(len(out.bl_pitch_com)):
            row[f"BldPitch{k + 1}"] = row[f"BlPitchC{k + 1}"]
        self.records[round(t, 9)] = row

    def start(self) -> ServoOutputs:
        """t = 0: the DLL's first call with ``y_init``; the blades take its pitch, the generator its torque."""
        self.out_n = self.coupling.start(self._measure(0.0, loads=False))
        jump = np.abs(np.asarray(self.out_n.bl_pitch_com) - self.model.init.pitch)
        if np.max(jump) > PITCH_START_TOL:
            got = ", ".join(f"{math.degrees(a):.6g}" for a in self.out_n.bl_pitch_com)
            raise SimulationError(
                f"exudyn: case {self.model.case.name!r}: the controller's first pitch command at t = 0 ({got} deg) "
                f"differs from the initial BlPitch {math.degrees(self.model.init.pitch):.6g} deg the blades are "
                "built with; ElastoDyn would start from the command (set [initial] BlPitch to it)")
        self._apply(0.0, self.out_n, None)
        self._keep(0.0, self.out_n)
        return self.out_n

    def _apply(self, t_n: float, out_n: ServoOutputs, out_next: ServoOutputs | None) -> None:
        nxt = out_n if out_next is None else out_next
        self.pitch.set_step(t_n, out_n.bl_pitch_com, nxt.bl_pitch_com)
        self.torque.t_n, self.torque.trq_n = t_n, out_n.gen_trq or 0.0
        self.torque.trq_next = nxt.gen_trq or 0.0
        self.model.blades.pitch = np.asarray(out_n.bl_pitch_com, dtype=float).copy()

    def pre_step(self, t_n: float) -> None:
        """At the start of the step from ``t_n``: record ``y_n``, call ServoDyn at ``t_n+1``, set the step's
        interpolated commands."""
        if self.out_n is None:
            raise RuntimeError("ExudynServo.pre_step() needs start() first")
        self.coupling.record(self._measure(t_n, loads=True))
        out_next = self.coupling.step()
        self._apply(t_n, self.out_n, out_next)
        self._keep(t_n + self.dt, out_next)
        self.out_n = out_next

    def advance_pitch(self, t_n: float) -> None:
        """After the step's loads: turn the blades from the pitch at ``t_n`` to the step-end pitch, which the
        root clamps hold over the step (:meth:`ModalBlades.turn_pitch`; ElastoDyn's pitch is an angle only)."""
        delta = self.pitch.at(t_n + self.dt) - self.pitch.at(t_n)
        self.model.blades.turn_pitch((delta + math.pi) % TWO_PI - math.pi)

    def channels(self, times: np.ndarray) -> tuple[dict[str, np.ndarray], dict[str, str]]:
        """``BldPitch1..3``, ``BlPitchC1..3``, ``GenTq``, ``GenPwr`` at the output ``times``."""
        rows = records_at(self.records, times, "ServoDyn")
        names = list(rows[0])
        return {nm: np.array([r[nm] for r in rows]) for nm in names}, {nm: PITCH_UNITS[nm] for nm in names}


def records_at(records: dict[float, dict[str, float]], times: np.ndarray, what: str) -> list[dict[str, float]]:
    """The per-step records (keyed by time rounded to 1e-9 s) at the output ``times``; a missing one is a
    RuntimeError naming ``what`` and the time (a bug of the step hooks, never bad input)."""
    rows = []
    for t in times:
        r = records.get(round(float(t), 9))
        if r is None:
            raise RuntimeError(f"exudyn: no {what} record at t = {t:.4f} s")
        rows.append(r)
    return rows
