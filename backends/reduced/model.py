"""Numeric reduced model: parameters from the spec (shape integrals) and the generated equations.

Parameters (``harness.physics.structure``, ElastoDyn's ``Coeff`` discretisation, SI units):

* blade shape integrals ``B_ij = sum_n m_n r_n^i f_n^j`` over the 17 blade elements (element masses
  ``m_n`` = ``BElmntMass``, spans ``r_n`` from the root, ``f_n`` the first flap mode's twisted shape along
  ``j1`` (= out of plane at zero pitch)), plus the tip mass at ``r = BldFlexL`` with ``f = phi_tip``;
  ``B00`` = blade mass, ``B01`` the flap mode's first moment, ``B02`` its generalized mass;
* tower integrals ``T_ij = sum_n m_n phi_FA1(h_n)^i phi_SS1(h_n)^j`` over the 20 tower elements;
* ``m_O`` = NacMass + YawBrMass at the tower top, ``m_hub`` = HubMass and ``J_hub`` = HubIner at the apex;
  tower-top mode values and slopes ``phi(top)``, ``phi'(top)``; ``H`` = TowerHt, ``z_s`` = Twr2Shft,
  ``R_h`` = HubRad;
* generalized stiffness and damping of the first modes: ``k_fa = K_TFA(1,1)``, ``c_fa = C_TFA(1,1)``, the
  same for side-to-side, ``k_b = K_BF(1,1)``, ``c_b = C_BF(1,1)`` (untwisted curvature; damping
  ``0.01 zeta K / (pi f)``, ElastoDyn's definition);
* the prescribed rotor motion ``psi(t) = psi0 + Omega t``: ``Omega`` = the case's RotSpeed, ``psi0`` = its
  Azimuth (blade 1 pointing up at 0, positive about the downwind shaft).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from backends.reduced.derive import (
    BLADE_DEGREES,
    DOF_NAMES,
    NB,
    NDOF,
    SCALAR_PARAMS,
    TOWER_DEGREES,
    equations,
)
from harness.errors import CaseError
from harness.physics.structure import TurbineParameters, turbine_parameters
from harness.run.capabilities import LinearModel
from harness.spec.cases import Case
from harness.spec.dofs import FLAG_OF_DOF
from harness.spec.model import TurbineSpec

I_TFA1, I_TSS1, I_B1F1 = 0, 1, 2


def parameter_vector(params: TurbineParameters, omega: float, psi0: float, gravity: float) -> np.ndarray:
    """The parameter vector ``p`` of :func:`backends.reduced.derive.equations` (order of ``param_names``)."""
    spec = params.spec
    bp, tp = params.blade, params.tower
    r = bp.r_nodes
    f = bp.phi[0]
    m = bp.elem_mass
    r_all = np.concatenate([r, [bp.flex_length]])
    f_all = np.concatenate([f, [bp.phi_tip[0]]])
    m_all = np.concatenate([m, [bp.tip_mass]])
    scal = {
        "g": gravity,
        "Omega": omega,
        "psi0": psi0,
        "H": spec.tower.TowerHt,
        "z_s": spec.nacelle.Twr2Shft,
        "R_h": spec.rotor.HubRad,
        "m_O": params.nac_mass + params.yaw_br_mass,
        "m_hub": params.hub_mass,
        "J_hub": params.hub_iner,
        "phi_fa_top": tp.phi_fa_top[0],
        "phi_ss_top": tp.phi_ss_top[0],
        "dphi_fa_top": tp.dphi_fa_top[0],
        "dphi_ss_top": tp.dphi_ss_top[0],
        "k_fa": tp.k_fa[0, 0],
        "c_fa": tp.c_fa[0, 0],
        "k_ss": tp.k_ss[0, 0],
        "c_ss": tp.c_ss[0, 0],
        "k_b": bp.k_modal[0, 0],
        "c_b": bp.c_modal[0, 0],
    }
    blade = [float(np.sum(m_all * r_all**i * f_all**j)) for i, j in BLADE_DEGREES]
    a, b = tp.phi_fa[0], tp.phi_ss[0]
    tower = [float(np.sum(tp.elem_mass * a**i * b**j)) for i, j in TOWER_DEGREES]
    return np.array([float(scal[k]) for k in SCALAR_PARAMS] + blade + tower)


@dataclass
class ReducedModel:
    """The 5-DOF model for one spec and case. ``active`` indexes the DOFs switched on by the case flags
    (TwFADOF1, TwSSDOF1, FlapDOF1, :data:`harness.spec.dofs.FLAG_OF_DOF`); disabled DOFs keep zero rate."""

    params: TurbineParameters
    p: np.ndarray
    omega: float
    psi0: float
    active: np.ndarray
    tower_rotation: bool = False

    @classmethod
    def from_case(cls, params: TurbineParameters, case: Case, tower_rotation: bool = False) -> ReducedModel:
        ini = case.initial
        if ini.NacYaw != 0.0:
            raise CaseError(
                f"case {case.name}: the reduced model has no nacelle yaw; initial NacYaw must be 0, "
                f"found {ini.NacYaw} deg"
            )
        omega = ini.RotSpeed * np.pi / 30.0
        psi0 = np.deg2rad(ini.Azimuth)
        active = np.array(
            [k for k, d in enumerate(DOF_NAMES) if case.dofs.get(FLAG_OF_DOF[d], True)], dtype=int
        )
        return cls(
            params=params,
            p=parameter_vector(params, omega, psi0, case.gravity),
            omega=omega,
            psi0=psi0,
            active=active,
            tower_rotation=tower_rotation,
        )

    def __post_init__(self) -> None:
        eq = equations(self.tower_rotation)
        self._p_list = self.p.tolist()  # Python floats: the generated arithmetic without numpy-scalar overhead
        self._full = self.active.size == NDOF
        varying = eq.mass_sym.free_symbols & {*eq.q, eq.t}
        # the literature model's mass matrix depends on neither q nor t: evaluated once (the same numbers)
        self._mass_active = None if varying else self._active_block(self.mass(np.zeros(NDOF), 0.0))

    @property
    def eq(self):
        return equations(self.tower_rotation)

    @property
    def dofs(self) -> list[str]:
        return [DOF_NAMES[k] for k in self.active]

    def _active_block(self, m: np.ndarray) -> np.ndarray:
        return m if self._full else m[np.ix_(self.active, self.active)]

    def mass(self, q: np.ndarray, t: float) -> np.ndarray:
        """``M(q, t)`` (5 x 5), all DOFs."""
        return np.asarray(self.eq.mass(q, t, self.p), dtype=float)

    def forcing(self, q: np.ndarray, u: np.ndarray, t: float, qa: np.ndarray | None = None) -> np.ndarray:
        """``f(q, u, t) + Q_aero`` (5,), all DOFs."""
        qa = np.zeros(NDOF) if qa is None else qa
        return np.asarray(self.eq.forcing(q, u, t, self.p, qa), dtype=float).reshape(NDOF)

    def accelerations(
        self, q: np.ndarray, u: np.ndarray, t: float, qa: np.ndarray | None = None
    ) -> np.ndarray:
        """``du/dt`` (5,): the active block of ``M du/dt = f`` solved, zero for disabled DOFs. The generated
        functions get Python floats (IEEE double arithmetic as with numpy scalars, the same numbers)."""
        a = self.active
        out = np.zeros(NDOF)
        if a.size:
            eq = self.eq
            ql, ul, tf = q.tolist(), u.tolist(), float(t)
            qal = [0.0] * NDOF if qa is None else qa.tolist()
            m = self._mass_active
            if m is None:
                m = self._active_block(np.asarray(eq.mass(ql, tf, self._p_list), dtype=float))
            f = np.asarray(eq.forcing(ql, ul, tf, self._p_list, qal), dtype=float).reshape(NDOF)
            if self._full:
                out[:] = np.linalg.solve(m, f)
            else:
                out[a] = np.linalg.solve(m, f[a])
        return out

    def blade_points(
        self, q: np.ndarray, u: np.ndarray, t: float, span: np.ndarray, flap: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions ``(3, N, 3)``, velocities ``(3, N, 3)`` and partial velocities ``(3, N, 5, 3)`` (IEC, m
        and m/s) of the points at spans ``span`` (N,) with flap values ``flap`` (N,) on the three blades.
        The generated expressions act element by element on ``span`` and ``flap``, so one call on several
        concatenated span sets gives each set's numbers exactly (what :class:`backends.reduced.coupling.
        ReducedAero` does with AeroDyn's and the structural spans)."""
        nn = np.asarray(span).size
        vals = np.empty((NB, 21, nn))
        ql, ul, tf = q.tolist(), u.tolist(), float(t)
        for k, fn in enumerate(self.eq.points):
            for i, v in enumerate(fn(ql, ul, tf, self._p_list, span, flap)):
                vals[k, i] = v
        vals = np.swapaxes(vals, 1, 2)  # (3, N, 21)
        pos = vals[..., 0:3]
        vel = vals[..., 3:6]
        part = vals[..., 6:].reshape(NB, nn, NDOF, 3)
        return pos, vel, part

    def rotor(
        self, q: np.ndarray, u: np.ndarray, t: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Rotor frame (rows ``R.x, R.y, R.z``), angular velocity (3,), partial angular velocities (5, 3) and
        apex position (3,), IEC components."""
        dcm, om, wp, apex = self.eq.rotor(q.tolist(), u.tolist(), float(t), self._p_list)
        return (
            np.asarray(dcm, dtype=float),
            np.asarray(om, dtype=float).reshape(3),
            np.asarray(wp, dtype=float).reshape(NDOF, 3),
            np.asarray(apex, dtype=float).reshape(3),
        )


def linear_model(spec: TurbineSpec, case: Case, rotor_rpm: float, servo: bool) -> LinearModel:
    """The reduced model about zero deflections and rates at ``t = 0`` (azimuth ``psi0``), rotor at
    ``rotor_rpm``: ``M du/dt = -K q - C u`` with ``K = diag(k_fa, k_ss, k_b, k_b, k_b)`` and ``C`` likewise
    (about zero deflection the derived forcing has no other linear term: gravity does no work on these DOFs
    and the prescribed rotation adds no stiffness or gyroscopic coupling;
    tests/backends/reduced/test_reduced_model.py
    checks it against central differences). ``servo`` changes nothing: the rotor speed is prescribed, so
    the generator torque has no DOF to act on."""
    del servo
    initial = dataclasses.replace(case.initial, RotSpeed=rotor_rpm)
    model = ReducedModel.from_case(turbine_parameters(spec), dataclasses.replace(case, initial=initial))
    act = model.active
    p = dict(zip(SCALAR_PARAMS, model.p, strict=False))
    k = np.diag([p["k_fa"], p["k_ss"], p["k_b"], p["k_b"], p["k_b"]])[np.ix_(act, act)]
    c = np.diag([p["c_fa"], p["c_ss"], p["c_b"], p["c_b"], p["c_b"]])[np.ix_(act, act)]
    m = model.mass(np.zeros(NDOF), 0.0)[np.ix_(act, act)]
    n = act.size
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    return LinearModel(dofs=tuple(DOF_NAMES[i] for i in act), a=a, mass=m)
