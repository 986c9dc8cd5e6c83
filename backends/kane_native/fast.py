"""Numba-compiled evaluation of the kane_native equations of motion (same physics as :mod:`.model`).

:class:`backends.kane_native.model.KaneModel` is the readable, vectorised reference: it builds every
partial velocity as a dense ``(..., 16, 3)`` array and assembles ``M`` and ``f`` with ``einsum`` (about
1 ms per right-hand side, almost all of it numpy call overhead). :class:`FastKane` evaluates the identical
equations (ElastoDyn.f90 SetCoordSy, CalculatePositions, CalculateAngularPosVelPAcc,
CalculateLinearVelPAcc, FillAugMat at OpenFAST v5.0.0) with three compiled kernels:

* :func:`.fast_kinematics.kinematics` -- frames, positions, partial velocities, ``a_t`` terms;
* :func:`.fast_assembly.assemble` -- ``M`` and ``f``;
* :func:`.fast_assembly.solve` -- the active-DOF block by Cholesky factorisation;

and :func:`.fast_assembly.rhs`, the three in one call for the integrator. The two implementations sum the
same terms in different orders, so they agree to rounding, not bit for bit: about 1e-15 of each array's
largest entry for the kinematics, ``M`` and ``f``, about 1e-14 for ``du/dt`` (the conditioning of ``M``).

Constants are packed once from a :class:`KaneModel` (:func:`.fast_layout.pack`); only the three blade pitch
angles are re-read from the model at every call (a pitch controller changes ``model.pitch``). Every kernel has a
single signature (``FastKane`` normalises its inputs to C-contiguous float64) and is cached on disk
(``cache=True``, numba's ``__pycache__``).
"""

from __future__ import annotations

import numpy as np

from backends.kane_native import fast_layout as lay
from backends.kane_native.fast_assembly import assemble, rhs, solve
from backends.kane_native.fast_kinematics import kinematics
from backends.kane_native.fast_layout import KIN_FIELDS, KinArrays
from backends.kane_native.model import KaneModel, Kinematics, Loads
from harness.errors import SimulationError
from harness.spec.dofs import NB, NDOF

__all__ = ["FastKane", "KIN_FIELDS", "LOADS_FIELDS"]

#: Loads fields the kernels apply (tests check that this is all of them)
LOADS_FIELDS: tuple[str, ...] = ("blade_force", "blade_moment", "nacelle_force", "nacelle_moment",
                                 "gen_torque", "yaw_moment")


def _vec(a, n: int, what: str) -> np.ndarray:
    """``a`` as a writeable C-contiguous float64 array of ``n`` elements (one kernel signature only)."""
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.shape != (n,):
        raise SimulationError(f"kane_native: {what} must have shape ({n},), got {arr.shape}")
    return arr if arr.flags.writeable else arr.copy()


class FastKane:
    """Compiled ``kinematics``/``assemble``/``accelerations`` of a :class:`KaneModel` (same results).

    The constants (geometry, masses, shapes, K, C, active DOFs, gravity) are packed at construction; the
    blade pitch angles are read from ``model.pitch`` at every call. The first call compiles the kernels (or
    loads them from numba's on-disk cache in ``__pycache__``).
    """

    def __init__(self, model: KaneModel) -> None:
        if np.any(model.tip_mass):
            raise NotImplementedError("blade tip masses are not modelled by kane_native yet")
        self.model = model
        self.active = np.ascontiguousarray(model.active, dtype=np.int64)
        self._sc, self._bl, self._tw, self._kc = lay.pack(model)
        self._nbn = model.n_bn
        self._no_line = np.zeros((NB, self._nbn, 3))
        self._no_ext = np.zeros(lay.N_EXT)

    # ------------------------------------------------------------------------------------------ input
    def _line(self, a, what: str) -> np.ndarray:
        arr = np.ascontiguousarray(a, dtype=np.float64)
        if arr.shape != (NB, self._nbn, 3):
            raise SimulationError(f"kane_native: Loads.{what} must have shape ({NB}, {self._nbn}, 3) "
                                  f"(blade, node, vector), got {arr.shape}")
        return arr if arr.flags.writeable else arr.copy()

    def _loads(self, loads: Loads | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``Loads`` as the kernels' ``(bf, bm, ext)``."""
        if loads is None:
            return self._no_line, self._no_line, self._no_ext
        ext = np.zeros(lay.N_EXT)
        bf = bm = self._no_line
        if loads.blade_force is not None:
            bf = self._line(loads.blade_force, "blade_force")
            ext[lay.E_HAS_BF] = 1.0
        if loads.blade_moment is not None:
            bm = self._line(loads.blade_moment, "blade_moment")
            ext[lay.E_HAS_BM] = 1.0
        if loads.nacelle_force is not None:
            ext[lay.E_NF:lay.E_NF + 3] = _vec(loads.nacelle_force, 3, "Loads.nacelle_force")
            ext[lay.E_HAS_NF] = 1.0
        if loads.nacelle_moment is not None:
            ext[lay.E_NM:lay.E_NM + 3] = _vec(loads.nacelle_moment, 3, "Loads.nacelle_moment")
            ext[lay.E_HAS_NM] = 1.0
        ext[lay.E_GEN] = float(loads.gen_torque)
        if loads.yaw_moment is not None:
            ext[lay.E_YAW] = float(loads.yaw_moment)
            ext[lay.E_HAS_YAW] = 1.0
        return bf, bm, ext

    def _state(self, q, u) -> tuple[np.ndarray, np.ndarray]:
        return _vec(q, NDOF, "q"), _vec(u, NDOF, "u")

    def _kin(self, q: np.ndarray, u: np.ndarray) -> KinArrays:
        return kinematics(q, u, self.model.pitch, self._sc, self._bl, self._tw)

    def _assemble(self, q: np.ndarray, u: np.ndarray, kin: KinArrays, loads: Loads | None
                  ) -> tuple[np.ndarray, np.ndarray]:
        bf, bm, ext = self._loads(loads)
        return assemble(q, u, kin, self._sc, self._bl, self._tw, self._kc, bf, bm, ext)

    def _not_spd(self, q: np.ndarray) -> None:
        raise SimulationError(
            "kane_native: the mass matrix over the active DOFs is not positive definite at q = "
            f"{np.array2string(q, precision=4)}; check the spec's masses and inertias")

    # ------------------------------------------------------------------------------------------- API
    def kinematics(self, q: np.ndarray, u: np.ndarray) -> Kinematics:
        """Frames, positions, partial velocities and velocity-dependent accelerations at ``(q, u)``
        (:meth:`KaneModel.kinematics`)."""
        q, u = self._state(q, u)
        return Kinematics(q, u, *self._kin(q, u))

    def assemble(self, kin_or_state: Kinematics | tuple[np.ndarray, np.ndarray], loads: Loads | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Full 16 x 16 mass matrix and 16-vector forcing (:meth:`KaneModel.assemble`).

        ``kin_or_state`` is a :class:`Kinematics` or a state ``(q, u)``; with a ``Kinematics`` only its
        ``q`` and ``u`` are used (the kinematics are recomputed: they are a function of ``(q, u)`` and the
        pitch alone).
        """
        if isinstance(kin_or_state, Kinematics):
            q, u = kin_or_state.q, kin_or_state.u
        else:
            q, u = kin_or_state
        q, u = self._state(q, u)
        return self._assemble(q, u, self._kin(q, u), loads)

    def accelerations(self, q: np.ndarray, u: np.ndarray, loads: Loads | None = None
                      ) -> tuple[np.ndarray, Kinematics]:
        """Full 16-vector ``du/dt`` (zero for disabled DOFs) and the kinematics used
        (:meth:`KaneModel.accelerations`)."""
        q, u = self._state(q, u)
        kin = self._kin(q, u)
        udot, status = solve(*self._assemble(q, u, kin, loads), self.active)
        if status != 0:
            self._not_spd(q)
        return udot, Kinematics(q, u, *kin)

    def rhs(self, q: np.ndarray, u: np.ndarray, loads: Loads | None = None) -> np.ndarray:
        """``du/dt`` (16,) only: the integrator's right-hand side without building :class:`Kinematics`."""
        q, u = self._state(q, u)
        bf, bm, ext = self._loads(loads)
        udot, status = rhs(q, u, self.model.pitch, self._sc, self._bl, self._tw, self._kc, bf, bm, ext,
                           self.active)
        if status != 0:
            self._not_spd(q)
        return udot
