"""The output rows of kane_native's compiled step loop, gathered into one preallocated array.

Each row holds the channels of :meth:`backends.kane_native.simulate.CoupledModules.row` at an output time:
ElastoDyn's (:func:`backends.kane_native.compiled_outputs.structural_channels`), ServoDyn's (``GenTq``,
``GenPwr`` in kN m and kW from ``GenTrq``, ``ElecPwr``; ``BlPitchC{k}`` in deg), AeroDyn's rotor channels
(:func:`harness.physics.aero.rotor_outputs.rotor_channels` of the Line2-lumped hub loads,
:func:`~harness.physics.aero.rotor_outputs.hub_loads`) and node channels of blade 1 at ``BlOutNd``
(:meth:`harness.physics.aero.rotor_outputs.RotorResult.node_channels`: Alpha and Phi in deg, ``Fx = X``,
``Fy = -Y`` in N/m with ``X = Cx q c``, ``Y = -Cy q c``, ``q = rho W^2/2``), and InflowWind's ``Wind1VelX/Y/Z``
(m/s) at the reference point.
"""

from __future__ import annotations

import math

import numpy as np

from backends.kane_native.compiled_outputs import STRUCT_NAMES, output_constants, structural_channels
from harness.physics.aero import kernel as bem_rows
from harness.physics.aero.channels import ROTOR_UNITS
from harness.physics.aero.polars import wrap_angle
from harness.physics.aero.rotor_outputs import hub_loads, rotor_channels
from harness.physics.controller.servodyn import ServoOutputs
from harness.physics.inflow import inflow_channels
from harness.spec.dofs import NB, NDOF

__all__ = ["RowStore"]

_ROTOR_ORDER = ("RtAeroFxh", "RtAeroMxh", "RtAeroPwr", "RtTSR", "RtVAvgxh", "RtSkew", "RtArea", "RtSpeed", "RtAeroCp",
                "RtAeroCt", "RtAeroCq")
_NODE_FIELDS = ("Alpha", "AxInd", "TnInd", "Phi", "Fx", "Fy", "Vx", "Vy", "Vrel", "Cl", "Cd", "Cm")


class RowStore:
    """Output rows of one run (``n_rows`` at most): :meth:`add` at every output time, :meth:`channels` after."""

    def __init__(self, mods, levels, n_rows: int) -> None:  # noqa: ANN001 - CoupledModules, CompiledLevels
        self.mods, self.levels = mods, levels
        self.consts = output_constants(mods.model)
        self.kin_consts = levels.struct[:3]
        servo = ["GenTq", "GenPwr"] + [f"BlPitchC{k}" for k in range(1, NB + 1)]
        aero: list[str] = []
        aero_model = mods.aero
        if aero_model is not None:
            units = aero_model.units
            aero = [nm for nm in _ROTOR_ORDER if nm in ROTOR_UNITS and nm in units]
            aero += [nm for m in range(1, len(aero_model.aero.out_nodes) + 1) for f in _NODE_FIELDS
                     if (nm := f"B1N{m}{f}") in units]
            aero += [nm for nm in ("Wind1VelX", "Wind1VelY", "Wind1VelZ") if nm in units]
        self.names = list(STRUCT_NAMES) + servo + aero
        self.n_struct = len(STRUCT_NAMES)
        self.data = np.zeros((n_rows, len(self.names)))
        self._time = np.zeros(n_rows)
        self.n = 0
        self._scratch = np.zeros(self.n_struct)

    def _structure(self, x: np.ndarray, f: np.ndarray, bf: np.ndarray, bm: np.ndarray, pitch: np.ndarray,
                   out: np.ndarray) -> None:
        c, m_bn, m_tn = self.consts
        structural_channels(x[:NDOF], x[NDOF:], f[NDOF:], pitch, bf, bm, self.levels.has_aero, *self.kin_consts, c,
                            m_bn, m_tn, out)

    def structure_now(self, x: np.ndarray, f: np.ndarray, bf: np.ndarray, bm: np.ndarray, servo: ServoOutputs
                      ) -> dict[str, float]:
        """ElastoDyn's output channels at a level as a dict (ServoDyn's inputs for a DLL)."""
        self._structure(x, f, bf, bm, np.ascontiguousarray(servo.bl_pitch_com, dtype=float), self._scratch)
        return dict(zip(STRUCT_NAMES, self._scratch.tolist(), strict=True))

    def _aero_values(self, t: float) -> list[float]:
        """AeroDyn's and InflowWind's channels at the level just evaluated (module docstring)."""
        lv, aero = self.levels, self.mods.aero
        ra = aero.aero
        f_tot, m_tot = hub_loads(ra._lumping, lv.force, lv.moment, lv.pos - lv.hub)
        v_dot_x, chi0, tsr, r_max, omega = lv.rotor_out[:5].tolist()
        xs = lv.xs / np.linalg.norm(lv.xs)
        values = rotor_channels(f_tot, m_tot, xs, omega, tsr, v_dot_x, chi0, r_max, ra.rho)
        b, nd = lv.bem_out, lv.node_out
        for m, node in enumerate(ra.out_nodes, start=1):
            j = node - 1                                    # blade 1: flat index j
            w = b[bem_rows.OUT_W, j]
            qc = (0.5 * ra.rho) * ra.chord[j] * w ** 2
            phi, theta = b[bem_rows.OUT_PHI, j], nd[3, j]
            pre = f"B1N{m}"
            values.update({pre + "Alpha": float(np.rad2deg(wrap_angle(phi - theta))),
                           pre + "AxInd": float(b[bem_rows.OUT_A, j]), pre + "TnInd": float(b[bem_rows.OUT_AP, j]),
                           pre + "Phi": float(np.rad2deg(phi)), pre + "Fx": float(b[bem_rows.OUT_CX, j] * qc),
                           pre + "Fy": float(-(-b[bem_rows.OUT_CY, j] * qc)), pre + "Vx": float(nd[0, j]),
                           pre + "Vy": float(nd[1, j]), pre + "Vrel": float(w),
                           pre + "Cl": float(b[bem_rows.OUT_CL, j]), pre + "Cd": float(b[bem_rows.OUT_CD, j]),
                           pre + "Cm": float(b[bem_rows.OUT_CM, j])})
        values.update(inflow_channels(aero.wind, t))
        return [values[nm] for nm in self.names[self.n_struct + 2 + NB:]]

    def add(self, t: float, x: np.ndarray, f: np.ndarray, servo: ServoOutputs) -> None:
        """The row at output time ``t`` from the level just evaluated (state ``x``, derivative ``f``, ServoDyn's
        outputs ``servo``)."""
        row = self.data[self.n]
        lv = self.levels
        self._structure(x, f, lv.bf, lv.bm, np.ascontiguousarray(servo.bl_pitch_com, dtype=float),
                        row[:self.n_struct])
        i = self.n_struct
        row[i] = 1e-3 * (servo.gen_trq or 0.0)
        row[i + 1] = 1e-3 * (servo.elec_pwr or 0.0)
        for k in range(NB):
            row[i + 2 + k] = math.degrees(float(servo.bl_pitch_com[k]))
        if lv.has_aero:
            row[i + 2 + NB:] = self._aero_values(t)
        self._time[self.n] = t
        self.n += 1

    def times(self) -> np.ndarray:
        """The output times (s)."""
        return self._time[:self.n].copy()

    def channels(self) -> dict[str, np.ndarray]:
        """Every channel's record by name (the rows added so far)."""
        return {nm: self.data[:self.n, k].copy() for k, nm in enumerate(self.names)}
