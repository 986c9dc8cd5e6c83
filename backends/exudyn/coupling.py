"""Loads applied once per step: aerodynamics (shared BEM, ``harness.physics.aero``, with InflowWind's wind at
every node at its own position and time) and the generator torque of the simple VS law
(``harness.physics.controller.simple_vs``; with a Bladed DLL ServoDyn's loose coupling, :mod:`.servo`, owns
the torque and the blade pitch instead).

Scheme (loose coupling, the state at the start of step n drives the loads applied over the step):

1. blade line-mesh motion from the Exudyn state (:meth:`ModalBlades.kinematics` /
   :meth:`BeamBlades.kinematics`): root, structural nodes, tip;
2. AeroDyn-node motion by OpenFAST's Line2-to-Line2 motion mapping (:class:`harness.physics.mapping.Line2MotionMap`):
   positions and velocities of the two mesh nodes of the node's element, each with its rotated arm to the
   AeroDyn node (span difference and the aerodynamic-centre offsets ``BlCrvAC``, ``BlSwpAC``), weighted
   linearly in undeflected span; the elastic rotation vector interpolated linearly, and the node frame the
   coned frame i rotated by it (ElastoDyn's n frame without pitch and twist, the frame
   :class:`harness.physics.aero.RotorState` wants);
3. ``RotorAero.evaluate`` (BEM with the previous step's inflow angles as warm start);
4. line loads -> structural point loads with the shared :class:`harness.physics.mapping.LineToPointMap`
   (OpenFAST's Line2-to-Point load mapping: augmented line mesh, lumping, nearest node with transfer moment;
   per unit length, times the element length);
5. generator torque ``T(t, GenSpeed)`` applied to the HSS coordinate as ``-T`` (its reaction through the
   gearbox is carried by the gear constraint and the drivetrain spring, as GBoxTrq in ElastoDyn).

The aerodynamic loads of step 4 are applied over the step as OpenFAST's ElastoDyn gets its inputs,
extrapolated linearly to the step end, ``2 u_n - u_n-1`` (:mod:`backends.exudyn.extrapolation`), on the
generalized forces Exudyn receives (the modal blades' frame force and moment, inertial, and modal forces,
body frame; the beam blades' nodal loads): the modal forces are projections on the blade frame at ``t_n``, so
extrapolating the inertial node loads instead would turn the thrust by ``omega dt`` into the rotor plane
(IPDefl1 0.2 -> 0.6 % NRMSE on rosco_step, measured). The simple-VS generator torque of step 5 is held
(zero-order).

Steps 2 to 4 run on the shared compiled kernels by default (:mod:`backends.exudyn.compiled_loads`), with the
modal blades' step 1 and load projection compiled too (:mod:`backends.exudyn.blade_kernels`); the numbers equal
the numpy path's to rounding. ``compiled=False`` keeps the numpy path above (:meth:`StepLoads.rotor_state`,
:meth:`harness.physics.aero.rotor.RotorAero.evaluate`, :class:`harness.physics.mapping.LineToPointMap`), which
also names the node and the reason when the compiled evaluation fails.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backends.exudyn import frames
from backends.exudyn.extrapolation import LinearExtrapolation
from backends.exudyn.servo import records_at
from harness.errors import CaseError, SimulationError
from harness.physics.aero.channels import ROTOR_UNITS, aero_output_units
from harness.physics.controller.simple_vs import (
    GENERATOR_UNITS,
    SimpleVSController,
    generator_outputs,
    generator_torque_fn,
)
from harness.physics.inflow import INFLOW_UNITS, inflow_channels
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec


def load_aero(spec: TurbineSpec, case: Case) -> tuple[Any, Any]:
    """The shared rotor aerodynamics (with the case's output nodes) and wind of ``case``
    (``harness.physics.aero.from_spec``)."""
    try:
        from harness.physics.aero.from_spec import rotor_aero_from_spec, wind_from_case
    except ImportError as exc:
        raise CaseError(f"exudyn: case {case.name} needs aerodynamics, but the shared set-up "
                        f"harness.physics.aero.from_spec (rotor_aero_from_spec, wind_from_case) is not available: "
                        f"{exc}") from exc
    return rotor_aero_from_spec(spec, case), wind_from_case(case, spec)


@dataclass
class StepLoads:
    """The per-step loads of one simulation and the output channels they produce."""

    model: Any
    aero: Any = None
    wind: Any = None
    torque_fn: Any = None
    controller: SimpleVSController | None = None
    warm: Any = None
    span_ad: np.ndarray | None = None
    gen_load: Any = None
    dt_out: float = 0.01
    records: dict[float, dict[str, float]] = field(default_factory=dict)
    load_map: Any = None
    load_dr: np.ndarray | None = None
    offsets: np.ndarray | None = None
    compiled: bool = True
    _motion: Any = None
    _kernel: Any = None
    _tables: Any = None
    _aero_rows: dict[float, np.ndarray] = field(default_factory=dict)
    #: the aerodynamic loads on Exudyn's coordinates (the modal blades' generalized loads, the beam blades' nodal
    #: loads) as applied over a step: OpenFAST's linear extrapolation to the step end of the step-start values
    aero_extrapolation: LinearExtrapolation = field(default_factory=LinearExtrapolation)

    @classmethod
    def create(cls, model: Any, spec: TurbineSpec, case: Case, compiled: bool = True) -> StepLoads:
        """The loads of ``case`` on ``model``; ``compiled`` the aerodynamics on the compiled kernels (module
        docstring)."""
        import exudyn.itemInterface as eii

        out = cls(model=model, dt_out=case.sim.dt_out, compiled=compiled)
        if case.aero_enabled:
            from harness.physics.aero.from_spec import aero_centre_offsets
            from harness.physics.mapping import LineToPointMap

            out.aero, out.wind = load_aero(spec, case)
            out.span_ad = np.asarray(spec.aero_blade.BlSpn, dtype=float)
            out.offsets = aero_centre_offsets(spec)
            span, dr = model.blades.load_spans()
            out.load_map = LineToPointMap(out.span_ad, span, dr, out.offsets)
            out.load_dr = dr
            model.blades.add_aero_loads()
        # with a Bladed DLL ServoDyn's coupling (backends.exudyn.servo) owns the generator torque
        out.torque_fn = None if case.control.uses_dll else generator_torque_fn(spec, case.vscontrl)
        if out.torque_fn is not None:
            out.controller = SimpleVSController.from_spec(spec)
        if out.torque_fn is not None and case.dofs["GenDOF"]:
            out.gen_load = model.mbs.AddLoad(eii.LoadCoordinate(markerNumber=model.marker_hss, load=0.0))
        return out

    @property
    def active(self) -> bool:
        return self.aero is not None or self.gen_load is not None or self.torque_fn is not None

    def rotor_state(self, kin: Any) -> Any:
        """:class:`harness.physics.aero.RotorState` at AeroDyn's nodes from the blade line-mesh motion."""
        from harness.physics.aero.rotor import RotorState
        from harness.physics.mapping import Line2MotionMap

        if self._motion is None:
            self._motion = Line2MotionMap(kin.span, self.span_ad, self.offsets)
        motion = self._motion
        pitched_nodes = np.swapaxes(frames.exp_rotations(kin.rotvec) @ kin.pitched[:, None], -1, -2)
        pos = motion.positions(kin.positions, pitched_nodes)
        vel = motion.velocities(pos, kin.positions, kin.velocities, kin.omega)
        rot = np.einsum("jm,kmx->kjx", motion.matrix, kin.rotvec)
        nb = pos.shape[0]
        node_frames = np.swapaxes(frames.exp_rotations(rot) @ kin.coned[:, None], -1, -2)
        root = np.transpose(kin.coned, (0, 2, 1))
        pitch = np.full(nb, self.model.init.pitch) if kin.pitch is None else kin.pitch
        return RotorState(positions=pos, velocities=vel, frames=node_frames, pitch=pitch,
                          hub_position=kin.apex, shaft_axis=kin.shaft_axis, rotor_speed=kin.rotor_speed,
                          root_frames=root)

    def step(self, t: float) -> None:
        """Evaluate and apply the loads for the step starting at ``t``; keep the output values."""
        import exudyn as exu

        rec: dict[str, float] = {}
        on_grid = self._on_output_grid(t)
        if self.aero is not None:
            self._aero_step(t, rec if on_grid else None)
        if self.torque_fn is not None:
            mbs, p = self.model.mbs, self.model.params
            rate = float(np.ravel(mbs.GetNodeOutput(self.model.node_geaz,
                                                    exu.OutputVariableType.Coordinates_t,
                                                    exu.ConfigurationType.Current))[0])
            gen_speed = abs(p.gb_ratio) * rate                      # rad/s
            torque = float(self.torque_fn(t, gen_speed * 30.0 / np.pi))
            if self.gen_load is not None:
                mbs.SetLoadParameter(self.gen_load, "load", -torque)
            if on_grid:
                rec.update(generator_outputs(torque, gen_speed, self.controller))
        if on_grid:
            self.records[round(t, 9)] = rec

    def _aero_step(self, t: float, rec: dict[str, float] | None) -> None:
        """Steps 1-4 of the module docstring for the step starting at ``t``; the output channels into ``rec``
        (None: not an output time). The compiled path runs the modal blades' motion and load projection
        compiled too (:mod:`backends.exudyn.blade_kernels`)."""
        from backends.exudyn import blade_kernels

        blades = self.model.blades
        modal = self.compiled and blades.kind == "modal"
        kin = blade_kernels.modal_kinematics(blades) if modal else blades.kinematics()
        nodes = blades.structural_nodes(kin)
        if not self.compiled:
            f_len, m_len = self._numpy_aero(kin, nodes, t, rec)
        else:
            f_len, m_len = self._compiled_aero(kin, nodes, t, rec is not None)

        def step_end(u: np.ndarray) -> np.ndarray:
            """The loads on Exudyn's coordinates at the step end: 2 u_n - u_n-1 (module docstring)."""
            return self.aero_extrapolation(t, u)

        if modal:
            if self._tables is None:
                self._tables = blade_kernels.ModalLoadTables(blades)
            blade_kernels.apply_modal_loads(blades, self._tables, kin, f_len, m_len, self.load_dr, step_end)
        else:
            dr = self.load_dr[:, None]
            blades.apply_point_loads(kin, f_len * dr, m_len * dr, step_end)

    def _numpy_aero(self, kin: Any, nodes: np.ndarray, t: float, rec: dict[str, float] | None
                    ) -> tuple[np.ndarray, np.ndarray]:
        """Steps 2-4 in numpy: the loads per unit length at the structural ``nodes``; the output channels into
        ``rec`` (None: not an output time)."""
        state = self.rotor_state(kin)
        res = self.aero.evaluate(state, self.wind, self.warm, t=t)
        self.warm = res.warm
        if rec is not None:
            rec.update({k: float(v) for k, v in res.rotor.items() if k in ROTOR_UNITS})
            rec.update(res.node_channels((0,)))
            rec.update(inflow_channels(self.wind, t))
        return self.load_map(state.positions, res.force, res.moment, nodes)

    def _compiled_aero(self, kin: Any, nodes: np.ndarray, t: float, on_grid: bool
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Steps 2-4 on the compiled kernels (:class:`backends.exudyn.compiled_loads.CompiledRotorLoads`); a
        failing evaluation is repeated by the numpy path, whose error names the node."""
        from backends.exudyn.compiled_loads import CompiledRotorLoads
        from harness.physics.aero.rotor_kernel import OK
        from harness.physics.mapping import Line2MotionMap

        if self._kernel is None:
            self._motion = self._motion or Line2MotionMap(kin.span, self.span_ad, self.offsets)
            self._kernel = CompiledRotorLoads(self.aero, self.wind, self.load_map, self._motion, nodes.shape[1])
        ker = self._kernel
        pitch = np.full(len(nodes), self.model.init.pitch) if kin.pitch is None else kin.pitch
        status = ker.evaluate_mesh(kin, nodes, t, pitch)
        if status != OK:
            self._numpy_aero(kin, nodes, t, None)
            raise SimulationError(f"exudyn: the compiled aerodynamics failed at t = {t:.4f} s (status {status}) "
                                  "where the numpy path did not")
        if on_grid:
            self._aero_rows[round(t, 9)] = ker.raw_row()
        return ker.f_struct, ker.m_struct

    def _on_output_grid(self, t: float) -> bool:
        k = round(t / self.dt_out)
        return abs(t - k * self.dt_out) < 1e-6 * self.dt_out

    def channels(self, times: np.ndarray) -> tuple[dict[str, np.ndarray], dict[str, str]]:
        """The recorded values at the output ``times`` (every time must have been a step start)."""
        if not self.records:
            return {}, {}
        n_out = 0 if self.aero is None else len(self.aero.out_nodes)
        units = {**aero_output_units(n_out), **GENERATOR_UNITS, **INFLOW_UNITS}
        ch: dict[str, np.ndarray] = {}
        if self._aero_rows:
            from backends.exudyn.compiled_loads import aero_channels

            raw = np.array(records_at(self._aero_rows, times, "aerodynamics"))
            ch.update({k: v for k, v in aero_channels(self.aero, self.wind, raw, times).items() if k in units})
        keys = list(next(iter(self.records.values())).keys())
        rows = records_at(self.records, times, "load")
        for name in keys:
            if name in units:
                ch[name] = np.array([r[name] for r in rows])
        return ch, {k: units[k] for k in ch}
