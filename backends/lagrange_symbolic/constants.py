"""Named constants of the symbolic turbine: geometry, masses, stiffness and the shape integrals.

Every number the equations need is a named symbol; its value is computed here, numerically, from
:func:`harness.physics.structure.turbine_parameters` (ElastoDyn's ``Coeff`` discretisation). The
expressions therefore do not grow with the number of analysis nodes.

Flexible bodies (tower, blades) are described by *shape integrals* (Schwertassek & Wallrapp's standard
description of flexible bodies; Shabana, *Dynamics of Multibody Systems*, ch. 5). The position of a
blade node J relative to the rotor apex, in the pitched blade frame j (ElastoDyn ``rS0S``, ED.f90:6760),

    r_J = (sum_m Phi_m(J) q_m) j1 + (sum_m Psi_m(J) q_m) j2 + (rho_J - 1/2 sum_mn S_mn(J) q_m q_n) j3,

with ``rho_J = HubRad + R_J``, the twisted shapes Phi, Psi and the axial-reduction integrals
S = AxRedBld, is *linear in the node's feature vector*

    w_J = (1, rho_J, Phi_m(J), Psi_m(J), S_mn(J))      (m <= n over the modes),

so every node sum of a product of two such linear expressions collapses to the Gram matrix of the
features, ``G_fg = sum_J m_J w_Jf w_Jg``. Its entries are the classical shape integrals: the body mass
``G_1_1``, first and second mass moments ``G_1_rho``, ``G_rho_rho``, the first and second moments of the
modes ``G_1_PhiF1``, ``G_rho_PhiF1``, the generalized mass ``G_PhiF1_PhiF1 + G_PsiF1_PsiF1``, and the
axial-shortening integrals of first (``G_1_SF1F1``), second (``G_rho_SF1F1``, ``G_PhiF1_SF1E1``) and third
kind (``G_SF1F1_SF1F1``). The tower is treated the same way with features
``(PhiFA_i(J), PhiSS_i(J), SFA_ij(J), SSS_ij(J))`` in the tower-base frame and first moments
``Twr_mu_f = sum_J m_J w_Jf``. Nothing is truncated: with these integrals the kinetic and potential
energies of ElastoDyn's point-mass bodies are reproduced exactly.

Units: SI, angles in rad. Blade modes are named and ordered as in :data:`harness.spec.dofs.BLADE_MODES`
(F1, E1, F2), the order of the blade arrays of :mod:`harness.physics.structure`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from harness.errors import SpecError
from harness.physics.structure import TurbineParameters
from harness.spec.dofs import BLADE_MODES

#: Index of each blade mode in the blade parameter arrays.
_MODE_INDEX = {m: i for i, m in enumerate(BLADE_MODES)}


def mode_pairs(modes: Sequence[str]) -> list[tuple[str, str]]:
    """Unordered pairs ``(a, b)``, a before-or-equal b in ``modes`` order."""
    return [(a, b) for i, a in enumerate(modes) for b in modes[i:]]


def blade_features(modes: Sequence[str]) -> list[str]:
    """Feature names of a blade with active ``modes`` (kanewt order), in canonical order."""
    modes = [m for m in BLADE_MODES if m in set(modes)]
    return (["1", "rho"] + [f"Phi{m}" for m in modes] + [f"Psi{m}" for m in modes]
            + [f"S{a}{b}" for a, b in mode_pairs(modes)])


def tower_features(fa: Sequence[int], ss: Sequence[int]) -> list[str]:
    """Feature names of the tower with active fore-aft modes ``fa`` and side-side modes ``ss`` (1, 2)."""
    return ([f"PhiFA{i}" for i in fa] + [f"PhiSS{i}" for i in ss]
            + [f"SFA{a}{b}" for a, b in mode_pairs([str(i) for i in fa])]
            + [f"SSS{a}{b}" for a, b in mode_pairs([str(i) for i in ss])])


def gram_name(prefix: str, canon: Sequence[str], f: str, g: str) -> str:
    """Symbol name of the Gram entry of features ``f``, ``g`` (order-independent)."""
    i, j = canon.index(f), canon.index(g)
    if i > j:
        f, g = g, f
    return f"{prefix}_G_{f}_{g}"


BLADE_CANON = blade_features(BLADE_MODES)
TOWER_CANON = tower_features((1, 2), (1, 2))


def _blade_node_features(p: TurbineParameters) -> tuple[np.ndarray, np.ndarray]:
    """``(masses, W)``: node masses (tip mass appended) and feature matrix ``W[f, J]`` (BLADE_CANON)."""
    b = p.blade
    hub_rad = p.spec.rotor.HubRad
    rows = []
    for f in BLADE_CANON:
        if f == "1":
            node, tip = np.ones_like(b.r_nodes), 1.0
        elif f == "rho":
            node, tip = hub_rad + b.r_nodes, hub_rad + b.flex_length
        elif f.startswith("Phi"):
            k = _MODE_INDEX[f[3:]]
            node, tip = b.phi[k], b.phi_tip[k]
        elif f.startswith("Psi"):
            k = _MODE_INDEX[f[3:]]
            node, tip = b.psi[k], b.psi_tip[k]
        else:
            ka, kb = _MODE_INDEX[f[1:3]], _MODE_INDEX[f[3:5]]
            node, tip = b.axred[ka, kb], b.axred_tip[ka, kb]
        rows.append(np.append(node, tip))
    return np.append(b.elem_mass, b.tip_mass), np.array(rows)


def _tower_node_features(p: TurbineParameters) -> tuple[np.ndarray, np.ndarray]:
    t = p.tower
    rows = []
    for f in TOWER_CANON:
        if f.startswith("Phi"):
            arr = t.phi_fa if f[3:5] == "FA" else t.phi_ss
            rows.append(arr[int(f[5]) - 1])
        else:
            ax = t.axred_fa if f[1:3] == "FA" else t.axred_ss
            rows.append(ax[int(f[3]) - 1, int(f[4]) - 1])
    return t.elem_mass, np.array(rows)


def check_supported(p: TurbineParameters) -> None:
    """Raise :class:`SpecError` for spec features the symbolic description does not model."""
    s = p.spec
    problems = []
    for label, value in (("nacelle.NacCMyn", s.nacelle.NacCMyn), ("rotor.HubCM", s.rotor.HubCM),
                         ("rotor.UndSling", s.rotor.UndSling), ("masses.YawBrMass", s.masses.YawBrMass),
                         ("rotor.Delta3", s.rotor.Delta3)):
        if value != 0.0:
            problems.append(f"{label} = {value} (the symbolic models assume 0)")
    if s.rotor.NumBl != 3:
        problems.append(f"rotor.NumBl = {s.rotor.NumBl} (only 3 blades)")
    if s.drivetrain.GBoxEff != 100.0:
        problems.append(f"drivetrain.GBoxEff = {s.drivetrain.GBoxEff} (only 100 %)")
    if problems:
        raise SpecError("lagrange_symbolic: unsupported turbine: " + "; ".join(problems), problems)


def constant_values(p: TurbineParameters, gravity: float | None = None, pitch: float = 0.0) -> dict[str, float]:
    """Values of every named constant (all 16 DOFs), in a fixed order. ``pitch`` in rad."""
    check_supported(p)
    s, b, t = p.spec, p.blade, p.tower
    v: dict[str, float] = {
        "g": p.gravity if gravity is None else float(gravity),
        "NacMass": p.nac_mass, "NacCMxn": s.nacelle.NacCMxn, "NacCMzn": s.nacelle.NacCMzn,
        "Nacd2Iner": p.nacd2_iner, "Twr2Shft": s.nacelle.Twr2Shft, "OverHang": s.nacelle.OverHang,
        "ShftTilt": p.shaft_tilt, "HubMass": p.hub_mass, "HubIner": p.hub_iner, "GenIner": p.gen_iner,
        "GBRatio": p.gb_ratio, "DTTorSpr": s.drivetrain.DTTorSpr, "DTTorDmp": s.drivetrain.DTTorDmp,
        "YawSpr": s.yaw.YawSpr, "YawDamp": s.yaw.YawDamp, "YawNeut": float(np.deg2rad(s.yaw.YawNeut)),
        "BlPitch": float(pitch),
    }
    for k in range(3):
        v[f"PreCone{k + 1}"] = float(p.precone[k])
    # tower top: slopes and axial reduction (ED TwrFASF(.,TTopNode,1), AxRedTFA(.,.,TTopNode))
    for i in (1, 2):
        v[f"Twr_dphiFA_top{i}"] = float(t.dphi_fa_top[i - 1])
        v[f"Twr_dphiSS_top{i}"] = float(t.dphi_ss_top[i - 1])
    for fam, ax in (("FA", t.axred_fa_top), ("SS", t.axred_ss_top)):
        for a, bb in mode_pairs(["1", "2"]):
            v[f"Twr_S{fam}_top{a}{bb}"] = float(ax[int(a) - 1, int(bb) - 1])
    # tower stiffness and damping (ED KTFA, CTFA, KTSS, CTSS); C is not symmetric
    for fam, kk, cc in (("FA", t.k_fa, t.c_fa), ("SS", t.k_ss, t.c_ss)):
        for i, j in itertools.product((1, 2), (1, 2)):
            if i <= j:
                v[f"Twr_K_{fam}{i}{j}"] = float(kk[i - 1, j - 1])
            v[f"Twr_C_{fam}{i}{j}"] = float(cc[i - 1, j - 1])
    # tower shape integrals
    m_t, w_t = _tower_node_features(p)
    for i, f in enumerate(TOWER_CANON):
        v[f"Twr_mu_{f}"] = float(np.sum(m_t * w_t[i]))
        for j in range(i, len(TOWER_CANON)):
            v[gram_name("Twr", TOWER_CANON, f, TOWER_CANON[j])] = float(np.sum(m_t * w_t[i] * w_t[j]))
    # blade stiffness and damping (ED KBF, KBE, CBF, CBE): flap block and edge, uncoupled
    for a, bb in mode_pairs(["F1", "F2"]) + [("E1", "E1")]:
        v[f"Bl_K_{a}{bb}"] = float(b.k_modal[_MODE_INDEX[a], _MODE_INDEX[bb]])
    for a, bb in [("F1", "F1"), ("F1", "F2"), ("F2", "F1"), ("F2", "F2"), ("E1", "E1")]:
        v[f"Bl_C_{a}{bb}"] = float(b.c_modal[_MODE_INDEX[a], _MODE_INDEX[bb]])
    # blade shape integrals
    m_b, w_b = _blade_node_features(p)
    for i, f in enumerate(BLADE_CANON):
        for j in range(i, len(BLADE_CANON)):
            v[gram_name("Bl", BLADE_CANON, f, BLADE_CANON[j])] = float(np.sum(m_b * w_b[i] * w_b[j]))
    return v


def blade_stiffness_name(a: str, b: str) -> str | None:
    """Name of the blade stiffness entry of modes ``a``, ``b`` (None: structurally zero, flap-edge)."""
    if (a == "E1") != (b == "E1"):
        return None
    if a == "E1":
        return "Bl_K_E1E1"
    a, b = sorted((a, b))
    return f"Bl_K_{a}{b}"


def blade_damping_name(a: str, b: str) -> str | None:
    """Name of the blade damping entry ``C[a, b]`` (row a, column b), None if structurally zero."""
    if (a == "E1") != (b == "E1"):
        return None
    return f"Bl_C_{a}{b}"
