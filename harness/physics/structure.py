"""Derived structural parameters of the ElastoDyn-class model, computed from a :class:`TurbineSpec`.

This repeats ElastoDyn's parameter set-up (``Coeff``, ``SetBladeParameters``, ``SetTowerParameters``,
ElastoDyn.f90:2586-3200 and 4659-5320 at OpenFAST v5.0.0):

* uniform elements with nodes at element centres, ``R_J = (J - 1/2) dR``, ``H_J = (J - 1/2) dH``;
  properties interpolated linearly at the nodes (clamped), adjustment factors applied;
* polynomial modes ``phi(x) = sum_{k=2..6} C_k x^k`` with ``x = r / L`` (``SHP``);
* blade *twisted* shape functions: the modal curvature in the principal axes rotated into the pitched
  blade frame j by the structural twist, integrated twice numerically from the root with the half-element
  rule ``I[g](J) = sum_{i<J} g_i dR + g_J dR / 2``, ``I[g](tip) = sum_i g_i dR``;
* axial-reduction ("S") integrals ``AxRed_ab = I[phi'_a phi'_b (+ psi'_a psi'_b)]``, the only route by
  which rotation stiffens the blades and gravity softens the tower in the equations of motion;
* generalized stiffness from the *untwisted* curvature, ``K_il = sum EI dR phi''_i phi''_l``, times the
  stiffness tuners; damping ``C_il = 0.01 zeta_l K_il / (pi f_l)`` with ``f_l`` the non-rotating,
  no-tip-mass (no-top-mass) uncoupled frequency (ED.f90:5036-5042, 5275-5279), not symmetric;
* mass summary (RotMass, RotIner, BldMass, FirstMom, SecondMom, TwrMass, TwrTpMass, TurbMass, HubHt) as
  ElastoDyn prints it in its ``.sum`` file.

Everything is SI; angles in radians from here on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.spec.dofs import BLADE_MODES, MODE_E1, MODE_F1, MODE_F2
from harness.spec.model import TurbineSpec

#: Indices of the two flap modes in the blade arrays (the flap block of the stiffness and damping).
_FLAP = [MODE_F1, MODE_F2]


def shp(x: np.ndarray | float, length: float, coeffs: np.ndarray, deriv: int) -> np.ndarray:
    """ElastoDyn ``SHP``: the mode ``sum_{k=2..6} C_k x^k`` (deriv 0), its slope d/dr (1, in 1/m) or its
    curvature d2/dr2 (2, in 1/m^2), at the fractional position ``x = r / length``."""
    x = np.asarray(x, dtype=float)
    c = np.asarray(coeffs, dtype=float)
    out = np.zeros_like(x)
    for i, ck in enumerate(c):
        k = i + 2
        if deriv == 0:
            out = out + ck * x**k
        elif deriv == 1:
            out = out + k * ck * x ** (k - 1) / length
        elif deriv == 2:
            out = out + k * (k - 1) * ck * x ** (k - 2) / length**2
        else:
            raise ValueError("deriv must be 0, 1 or 2")
    return out


def half_element_integral(g: np.ndarray, dr: float) -> tuple[np.ndarray, np.ndarray]:
    """ElastoDyn's cumulative integral from the root: values at the nodes ``sum_{i<J} g_i dr + g_J dr/2``
    and at the tip ``sum_i g_i dr``. ``g`` has the node index on its last axis."""
    cum = np.cumsum(g, axis=-1) * dr
    at_nodes = cum - 0.5 * g * dr
    return at_nodes, cum[..., -1]


def interp_stations(frac_nodes: np.ndarray, stations: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Linear interpolation of a distributed property at the nodes, clamped at the ends (ElastoDyn
    ``InterpStp``)."""
    return np.interp(frac_nodes, stations, values)


@dataclass
class BladeParameters:
    """Per-blade structural parameters (all three blades are identical). Mode order ``(F1, E1, F2)``
    (:data:`harness.spec.dofs.BLADE_MODES`, the order of each blade's coordinates in q)."""

    flex_length: float          # BldFlexL = TipRad - HubRad (m)
    dr: float                   # element length (m)
    r_nodes: np.ndarray         # node positions from the root (m), shape (N,)
    mass_den: np.ndarray        # kg/m at the nodes
    elem_mass: np.ndarray       # kg, BElmntMass
    twist: np.ndarray           # structural twist at the nodes (rad)
    ei_flap: np.ndarray
    ei_edge: np.ndarray
    tip_mass: float
    # Twisted shapes, shape (3 modes, N): displacement along j1 (phi) and j2 (psi) and their slopes.
    phi: np.ndarray
    psi: np.ndarray
    dphi: np.ndarray
    dpsi: np.ndarray
    phi_tip: np.ndarray         # (3,)
    psi_tip: np.ndarray
    dphi_tip: np.ndarray
    dpsi_tip: np.ndarray
    axred: np.ndarray           # (3, 3, N) axial reduction at nodes (1/m)
    axred_tip: np.ndarray       # (3, 3)
    # Generalized stiffness and damping; the flap modes (F1, F2) and the edge mode are uncoupled.
    k_modal: np.ndarray         # (3, 3) N/m
    c_modal: np.ndarray         # (3, 3) N s/m (not symmetric)
    m_modal: np.ndarray         # (3,) generalized masses incl. tip mass (frequencies only)
    freq: np.ndarray            # (3,) non-rotating, no-tip-mass uncoupled frequencies (Hz)
    mass: float                 # BldMass
    first_mom: float
    second_mom: float

    @property
    def cg(self) -> float:
        return self.first_mom / self.mass


@dataclass
class TowerParameters:
    """Tower parameters. Mode order ``(FA1, FA2)`` and ``(SS1, SS2)``."""

    flex_length: float
    dh: float
    h_nodes: np.ndarray
    mass_den: np.ndarray
    elem_mass: np.ndarray
    ei_fa: np.ndarray
    ei_ss: np.ndarray
    phi_fa: np.ndarray          # (2, N) mode values at the nodes
    phi_ss: np.ndarray
    dphi_fa: np.ndarray         # (2, N) slopes (1/m)
    dphi_ss: np.ndarray
    phi_fa_top: np.ndarray      # (2,) sum of coefficients
    phi_ss_top: np.ndarray
    dphi_fa_top: np.ndarray     # (2,)
    dphi_ss_top: np.ndarray
    axred_fa: np.ndarray        # (2, 2, N)
    axred_ss: np.ndarray
    axred_fa_top: np.ndarray    # (2, 2)
    axred_ss_top: np.ndarray
    k_fa: np.ndarray            # (2, 2)
    k_ss: np.ndarray
    c_fa: np.ndarray
    c_ss: np.ndarray
    m_fa: np.ndarray            # (2,) generalized masses incl. top mass
    m_ss: np.ndarray
    freq_fa: np.ndarray         # (2,) no-top-mass uncoupled (Hz)
    freq_ss: np.ndarray
    mass: float                 # TwrMass


@dataclass
class TurbineParameters:
    spec: TurbineSpec
    blade: BladeParameters
    tower: TowerParameters
    precone: np.ndarray         # (3,) rad
    shaft_tilt: float           # rad
    azim_b1_up: float           # rad
    gravity: float
    gb_ratio: float
    gen_iner: float
    hub_mass: float
    hub_iner: float
    nac_mass: float
    nacd2_iner: float           # nacelle inertia about the yaw axis through its CM
    yaw_br_mass: float
    rot_mass: float
    rot_iner: float
    twr_top_mass: float
    turb_mass: float
    hub_height: float

    def summary(self) -> dict[str, float]:
        """The mass and geometry summary, with ElastoDyn ``.sum`` names and SI units."""
        b, t = self.blade, self.tower
        return {
            "HubHt": self.hub_height,
            "RotMass": self.rot_mass,
            "RotIner": self.rot_iner,
            "TwrMass": t.mass,
            "TwrTpMass": self.twr_top_mass,
            "TurbMass": self.turb_mass,
            "BldMass": b.mass,
            "FirstMom": b.first_mom,
            "SecondMom": b.second_mom,
            "BldCG": b.cg,
            "FreqBF1": b.freq[MODE_F1],
            "FreqBF2": b.freq[MODE_F2],
            "FreqBE1": b.freq[MODE_E1],
            "FreqTFA1": t.freq_fa[0],
            "FreqTFA2": t.freq_fa[1],
            "FreqTSS1": t.freq_ss[0],
            "FreqTSS2": t.freq_ss[1],
        }


SUMMARY_UNITS = {"HubHt": "m", "RotMass": "kg", "RotIner": "kg m^2", "TwrMass": "kg", "TwrTpMass": "kg",
                 "TurbMass": "kg", "BldMass": "kg", "FirstMom": "kg m", "SecondMom": "kg m^2", "BldCG": "m"}


def blade_parameters(spec: TurbineSpec) -> BladeParameters:
    b, rot = spec.blade, spec.rotor
    length = rot.TipRad - rot.HubRad
    n = b.BldNodes
    dr = length / n
    r = (np.arange(1, n + 1) - 0.5) * dr
    x = r / length
    mass_den = interp_stations(x, b.BlFract, b.BMassDen) * b.AdjBlMs
    ei_f = interp_stations(x, b.BlFract, b.FlpStff) * b.AdjFlSt
    ei_e = interp_stations(x, b.BlFract, b.EdgStff) * b.AdjEdSt
    twist = np.deg2rad(interp_stations(x, b.BlFract, b.StrcTwst))
    elem_mass = mass_den * dr
    tip_mass = float(spec.masses.TipMass[0])

    shape_coeffs = {"F1": b.BldFl1Sh, "E1": b.BldEdgSh, "F2": b.BldFl2Sh}
    coeffs = [shape_coeffs[m] for m in BLADE_MODES]
    curv = np.array([shp(x, length, c, 2) for c in coeffs])          # untwisted SHP'' (3, N)
    cth, sth = np.cos(twist), np.sin(twist)
    # ED Coeff: flap curvature -> (cos, -sin), edge curvature -> (sin, cos) in (j1, j2).
    is_edge = np.array([m == "E1" for m in BLADE_MODES])[:, None]
    ddphi = curv * np.where(is_edge, sth, cth)
    ddpsi = curv * np.where(is_edge, cth, -sth)
    dphi, dphi_tip = half_element_integral(ddphi, dr)
    dpsi, dpsi_tip = half_element_integral(ddpsi, dr)
    phi, phi_tip = half_element_integral(dphi, dr)
    psi, psi_tip = half_element_integral(dpsi, dr)
    prod = dphi[:, None, :] * dphi[None, :, :] + dpsi[:, None, :] * dpsi[None, :, :]
    axred, axred_tip = half_element_integral(prod, dr)

    tun = np.sqrt(np.outer(b.FlStTunr, b.FlStTunr))
    k = np.zeros((3, 3))
    k[np.ix_(_FLAP, _FLAP)] = np.einsum("j,aj,bj->ab", ei_f * dr, curv[_FLAP], curv[_FLAP]) * tun
    k[MODE_E1, MODE_E1] = float(np.sum(ei_e * dr * curv[MODE_E1] ** 2))
    shp0 = np.array([shp(x, length, c, 0) for c in coeffs])
    m_no_tip = np.einsum("j,aj->a", elem_mass, shp0**2)
    m_modal = m_no_tip + tip_mass
    freq = np.sqrt(np.diag(k) / m_no_tip) / (2 * np.pi)
    zeta = np.array([{"F1": b.BldFlDmp[0], "E1": b.BldEdDmp[0], "F2": b.BldFlDmp[1]}[m] for m in BLADE_MODES])
    c = 0.01 * zeta[None, :] * k / (np.pi * freq[None, :])
    mass = tip_mass + float(elem_mass.sum())
    first = float(np.sum(elem_mass * r)) + tip_mass * length
    second = float(np.sum(elem_mass * r**2)) + tip_mass * length**2
    return BladeParameters(
        flex_length=length, dr=dr, r_nodes=r, mass_den=mass_den, elem_mass=elem_mass, twist=twist,
        ei_flap=ei_f, ei_edge=ei_e, tip_mass=tip_mass, phi=phi, psi=psi, dphi=dphi, dpsi=dpsi,
        phi_tip=phi_tip, psi_tip=psi_tip, dphi_tip=dphi_tip, dpsi_tip=dpsi_tip, axred=axred,
        axred_tip=axred_tip, k_modal=k, c_modal=c, m_modal=m_modal, freq=freq, mass=mass, first_mom=first,
        second_mom=second)


def tower_parameters(spec: TurbineSpec, top_mass: float) -> TowerParameters:
    t = spec.tower
    length = t.TowerHt - t.TowerBsHt
    n = t.TwrNodes
    dh = length / n
    h = (np.arange(1, n + 1) - 0.5) * dh
    x = h / length
    mass_den = interp_stations(x, t.HtFract, t.TMassDen) * t.AdjTwMa
    ei_fa = interp_stations(x, t.HtFract, t.TwFAStif) * t.AdjFASt
    ei_ss = interp_stations(x, t.HtFract, t.TwSSStif) * t.AdjSSSt
    elem_mass = mass_den * dh

    def family(c1: np.ndarray, c2: np.ndarray, ei: np.ndarray, tuners, zeta):
        cs = [c1, c2]
        phi = np.array([shp(x, length, c, 0) for c in cs])
        dphi = np.array([shp(x, length, c, 1) for c in cs])
        curv = np.array([shp(x, length, c, 2) for c in cs])
        phi_top = np.array([float(np.sum(c)) for c in cs])
        dphi_top = np.array([float(shp(1.0, length, c, 1)) for c in cs])
        axred, axred_top = half_element_integral(dphi[:, None, :] * dphi[None, :, :], dh)
        k = np.einsum("j,aj,bj->ab", ei * dh, curv, curv) * np.sqrt(np.outer(tuners, tuners))
        m_no_top = np.einsum("j,aj->a", elem_mass, phi**2)
        freq = np.sqrt(np.diag(k) / m_no_top) / (2 * np.pi)
        c = 0.01 * np.asarray(zeta)[None, :] * k / (np.pi * freq[None, :])
        return phi, dphi, phi_top, dphi_top, axred, axred_top, k, c, m_no_top + top_mass, freq

    fa = family(t.TwFAM1Sh, t.TwFAM2Sh, ei_fa, t.FAStTunr, t.TwrFADmp)
    ss = family(t.TwSSM1Sh, t.TwSSM2Sh, ei_ss, t.SSStTunr, t.TwrSSDmp)
    return TowerParameters(
        flex_length=length, dh=dh, h_nodes=h, mass_den=mass_den, elem_mass=elem_mass, ei_fa=ei_fa,
        ei_ss=ei_ss, phi_fa=fa[0], phi_ss=ss[0], dphi_fa=fa[1], dphi_ss=ss[1], phi_fa_top=fa[2],
        phi_ss_top=ss[2], dphi_fa_top=fa[3], dphi_ss_top=ss[3], axred_fa=fa[4], axred_ss=ss[4],
        axred_fa_top=fa[5], axred_ss_top=ss[5], k_fa=fa[6], k_ss=ss[6], c_fa=fa[7], c_ss=ss[7], m_fa=fa[8],
        m_ss=ss[8], freq_fa=fa[9], freq_ss=ss[9], mass=float(elem_mass.sum()))


def turbine_parameters(spec: TurbineSpec) -> TurbineParameters:
    """All derived parameters of ``spec`` (ElastoDyn ``Coeff`` and ``SetOtherParameters``)."""
    rot, nac, ms = spec.rotor, spec.nacelle, spec.masses
    blade = blade_parameters(spec)
    precone = np.deg2rad(np.asarray(rot.PreCone, dtype=float))
    rot_mass = ms.HubMass + rot.NumBl * blade.mass
    rot_iner = ms.HubIner + float(np.sum(
        (blade.second_mom + blade.mass * rot.HubRad * (2 * blade.cg + rot.HubRad)) * np.cos(precone) ** 2))
    twr_top_mass = rot_mass + ms.NacMass + ms.YawBrMass
    tower = tower_parameters(spec, twr_top_mass)
    tilt = np.deg2rad(nac.ShftTilt)
    return TurbineParameters(
        spec=spec, blade=blade, tower=tower, precone=precone, shaft_tilt=float(tilt),
        azim_b1_up=float(np.deg2rad(rot.AzimB1Up)), gravity=spec.environment.Gravity,
        gb_ratio=spec.drivetrain.GBRatio, gen_iner=ms.GenIner, hub_mass=ms.HubMass, hub_iner=ms.HubIner,
        nac_mass=ms.NacMass, nacd2_iner=ms.NacYIner - ms.NacMass * (nac.NacCMxn**2 + nac.NacCMyn**2),
        yaw_br_mass=ms.YawBrMass, rot_mass=rot_mass, rot_iner=rot_iner, twr_top_mass=twr_top_mass,
        turb_mass=twr_top_mass + tower.mass,
        hub_height=spec.hub_height,
    )
