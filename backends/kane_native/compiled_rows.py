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
from backends.kane_native.servo_loop import R_GEN, R_PWR
from harness.physics.aero import kernel as bem_rows
from harness.physics.aero.channels import ROTOR_UNITS
from harness.physics.aero.polars import wrap_angle
from harness.spec.dofs import NB, NDOF

__all__ = ["RowStore"]

_ROTOR_ORDER = ("RtAeroFxh", "RtAeroMxh", "RtAeroPwr", "RtTSR", "RtVAvgxh", "RtSkew", "RtArea", "RtSpeed", "RtAeroCp",
                "RtAeroCt", "RtAeroCq")
#: the raw AeroDyn quantities of a row: rotor (V_dot_x, chi0, TSR, r_max, Omega, hub force (3), hub moment (3),
#: unit shaft axis (3), InflowWind at the reference point (3)) and per output node of blade 1
_RAW_ROTOR = ("v_dot_x", "chi0", "tsr", "r_max", "omega", "fx", "fy", "fz", "mx", "my", "mz", "xs_x", "xs_y", "xs_z",
              "wind_x", "wind_y", "wind_z")
_RAW_NODE = ("phi", "theta", "a", "ap", "cx", "cy", "w", "cl", "cd", "cm", "vx", "vy")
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
        self.names = list(STRUCT_NAMES) + servo
        self.aero_names = aero
        self.out_index = np.array([] if aero_model is None else [nd - 1 for nd in aero_model.aero.out_nodes], dtype=int)
        self.raw = np.zeros((n_rows, len(_RAW_ROTOR) + len(_RAW_NODE) * self.out_index.size))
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

    def structure_now(self, x: np.ndarray, f: np.ndarray, bf: np.ndarray, bm: np.ndarray, servo: np.ndarray
                      ) -> dict[str, float]:
        """ElastoDyn's output channels at a level as a dict (ServoDyn's inputs for a DLL)."""
        self._structure(x, f, bf, bm, servo[:NB].copy(), self._scratch)
        return dict(zip(STRUCT_NAMES, self._scratch.tolist(), strict=True))

    def _aero_raw(self, t: float, raw: np.ndarray) -> None:
        """The level's AeroDyn quantities the channels are made of (:data:`_RAW_ROTOR` then :data:`_RAW_NODE` per
        output node of blade 1) and InflowWind's velocity at the reference point into ``raw``."""
        lv = self.levels
        nb = NB
        raw[:5] = lv.rotor_out[:5]
        raw[5:11] = lv.rotor_out[5 + nb:11 + nb]
        xs = lv.xs
        raw[11:14] = xs / math.sqrt(xs[0] * xs[0] + xs[1] * xs[1] + xs[2] * xs[2])
        raw[14:17] = lv.reference_wind(t)
        b, nd = lv.bem_out, lv.node_out
        j = self.out_index
        rows = raw[len(_RAW_ROTOR):].reshape(len(_RAW_NODE), -1)
        for r, src in enumerate((b[bem_rows.OUT_PHI], nd[3], b[bem_rows.OUT_A], b[bem_rows.OUT_AP], b[bem_rows.OUT_CX],
                                 b[bem_rows.OUT_CY], b[bem_rows.OUT_W], b[bem_rows.OUT_CL], b[bem_rows.OUT_CD],
                                 b[bem_rows.OUT_CM], nd[0], nd[1])):
            rows[r] = src[j]

    def _aero_channels(self) -> dict[str, np.ndarray]:
        """AeroDyn's and InflowWind's channels of every row from the raw rows (module docstring)."""
        raw = self.raw[:self.n]
        ra = self.mods.aero.aero
        v, chi0, tsr, r_max, omega = (raw[:, i] for i in range(5))
        xs = raw[:, 11:14]
        fxh = (raw[:, 5:8] * xs).sum(axis=1)
        mxh = (raw[:, 8:11] * xs).sum(axis=1)
        pwr = omega * mxh
        area = np.pi * r_max**2
        den = 0.5 * ra.rho * area * v**2
        small = np.abs(v) < 0.04
        safe = np.where(small, 1.0, den)
        out = {"RtAeroFxh": fxh, "RtAeroMxh": mxh, "RtAeroPwr": pwr, "RtTSR": tsr, "RtVAvgxh": v,
               "RtSkew": np.degrees(chi0), "RtArea": area, "RtSpeed": omega * 30.0 / np.pi,
               "RtAeroCp": np.where(small, 0.0, pwr / (safe * np.where(small, 1.0, v))),
               "RtAeroCt": np.where(small, 0.0, fxh / safe), "RtAeroCq": np.where(small, 0.0, mxh / (safe * r_max))}
        nodes = raw[:, len(_RAW_ROTOR):].reshape(self.n, len(_RAW_NODE), -1)
        for m, j in enumerate(self.out_index, start=1):
            phi, theta, a, ap, cx, cy, w, cl, cd, cm, vx, vy = (nodes[:, r, m - 1] for r in range(len(_RAW_NODE)))
            qc = (0.5 * ra.rho) * ra.chord[j] * w**2
            pre = f"B1N{m}"
            out.update({pre + "Alpha": np.rad2deg(wrap_angle(phi - theta)), pre + "AxInd": a, pre + "TnInd": ap,
                        pre + "Phi": np.rad2deg(phi), pre + "Fx": cx * qc, pre + "Fy": -(-cy * qc), pre + "Vx": vx,
                        pre + "Vy": vy, pre + "Vrel": w, pre + "Cl": cl, pre + "Cd": cd, pre + "Cm": cm})
        out.update(Wind1VelX=raw[:, 14], Wind1VelY=raw[:, 15], Wind1VelZ=raw[:, 16])
        return out

    def add(self, t: float, x: np.ndarray, f: np.ndarray, servo: np.ndarray) -> None:
        """The row at output time ``t`` from the level just evaluated (state ``x``, derivative ``f``, ServoDyn's
        outputs ``servo``, a row of :mod:`.servo_loop`)."""
        row = self.data[self.n]
        lv = self.levels
        self._structure(x, f, lv.bf, lv.bm, servo[:NB].copy(), row[:self.n_struct])
        i = self.n_struct
        row[i] = 1e-3 * servo[R_GEN]
        row[i + 1] = 1e-3 * servo[R_PWR]
        for k in range(NB):
            row[i + 2 + k] = math.degrees(float(servo[k]))
        if lv.has_aero:
            self._aero_raw(t, self.raw[self.n])
        self._time[self.n] = t
        self.n += 1

    def times(self) -> np.ndarray:
        """The output times (s)."""
        return self._time[:self.n].copy()

    def channels(self) -> dict[str, np.ndarray]:
        """Every channel's record by name (the rows added so far)."""
        out = {nm: self.data[:self.n, k].copy() for k, nm in enumerate(self.names)}
        if self.aero_names:
            aero = self._aero_channels()
            out.update({nm: aero[nm] for nm in self.aero_names})
        return out
