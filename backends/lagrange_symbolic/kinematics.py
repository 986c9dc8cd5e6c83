"""The one symbolic description of the turbine that every derivation (Lagrange or Kane) starts from.

It is ElastoDyn's kinematics (ElastoDyn.f90 SetCoordSy, CalculatePositions at OpenFAST v5.0.0) written for
symbolic differentiation, in ElastoDyn's internal basis ``(x, z, -y)`` (downwind, up, minus lateral). Frames,
each with its angular velocity and the "up" unit vector z2 in its own components:

* a: tower base (inertial);
* b: tower top, the small rotation ``SmllRotTrans(theta_SS, 0, theta_FA)`` of the tower-top slopes
  ``theta_FA = -sum_i phi'_FAi(top) q_TFAi``, ``theta_SS = sum_i phi'_SSi(top) q_TSSi`` (ED.f90:6146-6158;
  v5 quaternion form, exactly orthonormal, with ``h = theta/2``, ``w = sqrt(1 - |h|^2)``);
* d: nacelle, yaw about b2; c: shaft, tilt; g_k: azimuth ``psi + 2 pi (k-1)/3`` about c1 with
  ``psi = q_GeAz + q_DrTr``; j_k: blade k coned by the precone and pitched by ``BlPitch`` about -i3.

Small-angle approximations are made here, in the kinematics, and nowhere else: the blade and tower
deflections are linear in the mode amplitudes along the modes plus the second-order axial shortening
along the undeflected axis (the positions of :mod:`.constants`), and the tower-top frame is ElastoDyn's
quaternion ``SmllRotTrans``. Velocities are the exact time derivatives of these positions and the
angular velocities the exact ones of these frames, so that Lagrange's and Kane's equations of the same
description are the same equations (the check of :mod:`tests.test_symbolic_agreement`).

Deliberate difference from ElastoDyn (and ``backends.kane_native``): ElastoDyn takes the tower-top
angular velocity as ``omega_b = sum_i phi'_i(top) u_i`` (about -a3 for fore-aft, a1 for side-side; its
"small-slope" partial angular velocities, ED.f90:6875-6878) while the frame b it uses for positions is
the quaternion rotation, whose exact angular velocity is ``omega_b = 2 (w h' - w' h + h x h')`` =
``theta' + theta x theta' / 2 + O(|theta|^2 theta')``. The mass matrix and forcing therefore differ from
ElastoDyn's by O(theta) when both tower planes are deflected; with one plane the frame turns about a fixed
axis by ``2 asin(theta/2)``, so M differs at O(theta^2) and f at O(theta) (the centripetal term
``theta theta'^2 / 4`` of that angle's second derivative). Both agree exactly at zero tower deflection,
for any rates (tests/backends/lagrange_symbolic/test_symbolic_kane_native.py). In a free decay the largest
effect is on the tiny
yaw response driven by the tower-top rate about the yaw axis, ``w (theta_SS theta_FA' - theta_FA
theta_SS')`` in ElastoDyn and half of it in the exact rate (NacYaw NRMSE 0.14 % against kane_native in
the tower + yaw + drivetrain decay; everything else below 0.1 %). Everything else (nacelle inertia about the yaw axis
only, hub inertia about the shaft only, generator inertia on the HSS through the gearbox, point-mass
blade and tower nodes, twisted shapes, axial shortening in all positions and velocities) is ElastoDyn's.

Loads: gravity ``-g z2`` on every mass, the modal stiffness and (non-symmetric) damping of tower and
blades, the drivetrain spring-damper on DrTr, ServoDyn's yaw spring-damper on Yaw (optional).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from backends.lagrange_symbolic.constants import (
    BLADE_CANON,
    TOWER_CANON,
    blade_damping_name,
    blade_features,
    blade_stiffness_name,
    gram_name,
    tower_features,
)
from backends.lagrange_symbolic.dofsets import blade_modes
from backends.lagrange_symbolic.symlib import SymLib, Vec, add, cross, dot, matvec, scale
from harness.spec.dofs import DOF_NAMES

Expr = Any


@dataclass
class PointMass:
    """A particle: mass, velocity and height (z2 . position) with components in ``frame``."""

    name: str
    frame: str
    mass: Expr
    vel: Vec
    height: Expr


@dataclass
class RigidInertia:
    """Rotary inertia of a rigid body about its mass centre: ``inertia`` (3x3, constant in ``frame``
    components, and fixed in the body) and the body's angular velocity ``omega`` in ``frame`` components.
    The body's mass is a separate :class:`PointMass`."""

    name: str
    frame: str
    inertia: list[list[Expr]]
    omega: Vec


@dataclass
class FlexBody:
    """A flexible body by its shape integrals: feature velocities ``vel[f]`` and heights ``height[f]``
    (frame components), Gram entries ``gram[(f, g)]`` (f <= g) and first moments ``mu[f]`` (gravity).
    Kinetic energy ``1/2 sum_fg G_fg v_f . v_g``, potential ``g sum_f mu_f h_f``."""

    name: str
    frame: str
    features: list[str]
    vel: list[Vec]
    height: list[Expr]
    gram: dict[tuple[int, int], Expr]
    mu: list[Expr]

    def g(self, i: int, j: int) -> Expr:
        return self.gram[(i, j) if i <= j else (j, i)]


@dataclass
class Frame:
    name: str
    omega: Vec           # angular velocity in own components
    up: Vec              # z2 (vertical, up) in own components


@dataclass
class Spring:
    """Linear spring ``V = 1/2 sum_ab K_ab (q_a - q0_a)(q_b - q0_b)``, generalized force ``-dV/dq``."""

    dofs: list[str]
    stiffness: list[list[Expr]]       # symmetric
    offset: list[Expr]


@dataclass
class Damper:
    """Linear damper, generalized force ``-sum_b C_ab u_b`` on DOF a (C need not be symmetric)."""

    dofs: list[str]
    damping: list[list[Expr]]


@dataclass
class Description:
    """Everything a derivation needs. ``q``/``u`` are the active coordinates and speeds (kanewt order);
    ``prescribed`` lists ``(q, rate)`` of inactive DOFs that keep a value (rate constant in time)."""

    lib: SymLib
    dofs: tuple[str, ...]
    q: list[Expr]
    u: list[Expr]
    prescribed: list[tuple[Expr, Expr]]
    frames: dict[str, Frame]
    points: list[PointMass]
    rigid: list[RigidInertia]
    flex: list[FlexBody]
    springs: list[Spring]
    dampers: list[Damper]
    gravity: Expr
    coords: dict[str, tuple[Expr, Expr]]
    authored: Counter = field(default_factory=Counter)

    @property
    def n(self) -> int:
        return len(self.dofs)


def _rot_x(c: Expr, s: Expr) -> list[list[Expr]]:
    """Rows of a frame rotated by an angle (cos c, sin s) about its parent's axis 1."""
    return [[1, 0, 0], [0, c, s], [0, -s, c]]


def smll_rot_trans(lib: SymLib, t1: Expr, t3: Expr) -> tuple[list[list[Expr]], Expr]:
    """OpenFAST v5 ``SmllRotTrans(t1, 0, t3)`` (NWTC_Num.f90:5842-5918) and its ``w``: rows are the
    rotated unit vectors in the original components, ``x_i = T_ij X_j``."""
    half = lib.rational(1, 2)
    w = lib.sqrt(1 - lib.rational(1, 4) * (t1 * t1 + t3 * t3))
    rows = [[1 - half * t3 * t3, t3 * w, half * t1 * t3],
            [-t3 * w, 1 - half * (t1 * t1 + t3 * t3), t1 * w],
            [half * t1 * t3, -t1 * w, 1 - half * t1 * t1]]
    return rows, w


@dataclass
class _Parts:
    """What :func:`describe` collects while it walks down the turbine: the frames, point masses, rotary
    inertias and flexible bodies, and the count of what the model author writes (``au``, the labour)."""

    lib: SymLib
    coords: Mapping[str, tuple[Expr, Expr]]
    frames: dict[str, Frame] = field(default_factory=dict)
    points: list[PointMass] = field(default_factory=list)
    rigid: list[RigidInertia] = field(default_factory=list)
    flex: list[FlexBody] = field(default_factory=list)
    au: Counter = field(default_factory=Counter)

    def q(self, d: str) -> Expr:
        return self.coords[d][0] if d in self.coords else self.lib.zero

    def qd(self, d: str) -> Expr:
        return self.coords[d][1] if d in self.coords else self.lib.zero


@dataclass
class _TowerTop:
    """Tower-top motion: velocity of O in frame a, height of O, the frame b (rows ``t_b`` in a), its angular
    velocity and up vector in b components."""

    v_o_a: Vec
    h_o: Expr
    t_b: list[list[Expr]]
    om_b: Vec
    up_b: Vec


@dataclass
class _Shaft:
    """Shaft frame c (angular velocity, up vector), the apex velocity in c, its height and the rotor angle
    ``psi = q_GeAz + q_DrTr`` with its rate."""

    om_c: Vec
    up_c: Vec
    v_q_c: Vec
    h_q: Expr
    psi: Expr
    psid: Expr


def describe(lib: SymLib, dofs: Sequence[str], coords: Mapping[str, tuple[Expr, Expr]],
             yaw_spring: bool = True) -> Description:
    """The turbine with active ``dofs``. ``coords[d] = (q_d, dq_d/dt)`` for every active DOF and every
    inactive DOF that keeps a value (see :mod:`.dofsets`); DOFs absent from ``coords`` are zero."""
    dofs = tuple(d for d in DOF_NAMES if d in set(dofs))
    parts = _Parts(lib, coords)
    fa = [i for i in (1, 2) if f"TFA{i}" in coords]
    ss = [i for i in (1, 2) if f"TSS{i}" in coords]
    top = _tower(parts, fa, ss)
    shaft = _nacelle_and_shaft(parts, top)
    for k in (1, 2, 3):
        _blade(parts, k, blade_modes(dofs, k), shaft)
    springs, dampers = _springs_and_dampers(parts, dofs, fa, ss, yaw_spring)
    return Description(
        lib=lib, dofs=dofs, q=[coords[d][0] for d in dofs], u=[coords[d][1] for d in dofs],
        prescribed=[coords[d] for d in DOF_NAMES if d in coords and d not in dofs],
        frames=parts.frames, points=parts.points, rigid=parts.rigid, flex=parts.flex, springs=springs,
        dampers=dampers, gravity=lib.const("g"), coords=dict(coords), authored=parts.au)


def _tower(parts: _Parts, fa: list[int], ss: list[int]) -> _TowerTop:
    """The tower top O (ED rZO, ED.f90:6706-6713: a1 (q_FA1 + q_FA2), a2 axial shortening, a3 SS), the
    tower as a flexible body in the base frame a, and the tower-top frame b."""
    lib, au, q, qd = parts.lib, parts.au, parts.q, parts.qd
    C = lib.const
    zero, half = lib.zero, lib.rational(1, 2)

    def quad(fam: str, idx: list[int], x: dict[int, Expr], y: dict[int, Expr]) -> Expr:
        """sum_ij S_top_ij x_i y_j with the symmetric tower-top axial-reduction matrix."""
        out = zero
        for i in idx:
            for j in idx:
                a, b = min(i, j), max(i, j)
                out += C(f"Twr_S{fam}_top{a}{b}") * x[i] * y[j]
        return out

    qfa = {i: q(f"TFA{i}") for i in fa}
    ufa = {i: qd(f"TFA{i}") for i in fa}
    qss = {i: q(f"TSS{i}") for i in ss}
    uss = {i: qd(f"TSS{i}") for i in ss}
    v_o_a = (sum(ufa.values(), zero), -quad("FA", fa, qfa, ufa) - quad("SS", ss, qss, uss),
             sum(uss.values(), zero))
    h_o = -half * (quad("FA", fa, qfa, qfa) + quad("SS", ss, qss, qss))
    au["point velocity"] += 1
    au["height"] += 1
    parts.frames["a"] = Frame("a", (zero, zero, zero), (zero, lib.one, zero))
    _tower_body(parts, fa, ss)

    # ---- tower-top frame b
    th_fa = -sum((C(f"Twr_dphiFA_top{i}") * qfa[i] for i in fa), zero)
    th_ss = sum((C(f"Twr_dphiSS_top{i}") * qss[i] for i in ss), zero)
    thd_fa = -sum((C(f"Twr_dphiFA_top{i}") * ufa[i] for i in fa), zero)
    thd_ss = sum((C(f"Twr_dphiSS_top{i}") * uss[i] for i in ss), zero)
    t_b, w = smll_rot_trans(lib, th_ss, th_fa)
    h = (half * th_ss, zero, half * th_fa)
    hd = (half * thd_ss, zero, half * thd_fa)
    wd = -dot(h, hd) / w
    # angular velocity of the quaternion (w, h): 2 (w h' - w' h + h x h'), in a, then in b components
    om_b = matvec(t_b, scale(2, add(scale(w, hd), scale(-wd, h), cross(h, hd))))
    up_b = matvec(t_b, parts.frames["a"].up)
    parts.frames["b"] = Frame("b", om_b, up_b)
    au["frame rotation"] += 1
    au["angular velocity"] += 1
    return _TowerTop(v_o_a=v_o_a, h_o=h_o, t_b=t_b, om_b=om_b, up_b=up_b)


def _tower_body(parts: _Parts, fa: list[int], ss: list[int]) -> None:
    """The tower as a flexible body in frame a: feature velocities and heights of its mode shapes and
    axial-reduction integrals (:func:`.constants.tower_features`)."""
    lib, au, q, qd = parts.lib, parts.au, parts.q, parts.qd
    C = lib.const
    zero, half = lib.zero, lib.rational(1, 2)
    tf = tower_features(fa, ss)
    if not tf:
        return
    vel, hgt = [], []
    for f in tf:
        if f.startswith("Phi"):
            i = int(f[5])
            u_i = qd(f"T{f[3:5]}{i}")
            vel.append((u_i, zero, zero) if f[3:5] == "FA" else (zero, zero, u_i))
            hgt.append(zero)
        else:
            fam, i, j = f[1:3], int(f[3]), int(f[4])
            qi, qj = q(f"T{fam}{i}"), q(f"T{fam}{j}")
            ui, uj = qd(f"T{fam}{i}"), qd(f"T{fam}{j}")
            if i == j:
                s, sd = -half * qi * qi, -qi * ui
            else:
                s, sd = -qi * qj, -(ui * qj + qi * uj)
            vel.append((zero, sd, zero))
            hgt.append(s)
        au["flexible feature"] += 1
        au["height"] += 1
    gram = {(i, j): C(gram_name("Twr", TOWER_CANON, tf[i], tf[j]))
            for i in range(len(tf)) for j in range(i, len(tf))}
    parts.flex.append(FlexBody("tower", "a", tf, vel, hgt, gram, [C(f"Twr_mu_{f}") for f in tf]))


def _nacelle_and_shaft(parts: _Parts, top: _TowerTop) -> _Shaft:
    """The nacelle d (yaw about b2) with its mass and yaw inertia, the shaft c (tilt), the hub mass at the
    apex and the hub and generator inertias about the shaft."""
    lib, au, q, qd = parts.lib, parts.au, parts.q, parts.qd
    C = lib.const
    zero = lib.zero
    # ---- nacelle d: yaw about b2
    cy, sy = lib.cos(q("Yaw")), lib.sin(q("Yaw"))
    r_db = [[cy, 0, -sy], [0, 1, 0], [sy, 0, cy]]
    om_d = add(matvec(r_db, top.om_b), (zero, qd("Yaw"), zero))
    up_d = matvec(r_db, top.up_b)
    parts.frames["d"] = Frame("d", om_d, up_d)
    v_o_d = matvec(r_db, matvec(top.t_b, top.v_o_a))
    au["frame rotation"] += 1
    au["angular velocity"] += 1
    r_ou = (C("NacCMxn"), C("NacCMzn"), zero)
    parts.points.append(PointMass("nacelle", "d", C("NacMass"), add(v_o_d, cross(om_d, r_ou)),
                                  top.h_o + dot(up_d, r_ou)))
    parts.rigid.append(RigidInertia("nacelle", "d", [[0, 0, 0], [0, C("Nacd2Iner"), 0], [0, 0, 0]], om_d))
    au["point velocity"] += 1
    au["height"] += 1
    au["inertia"] += 1

    # ---- shaft c: tilt (constant)
    ct, st = lib.cos(C("ShftTilt")), lib.sin(C("ShftTilt"))
    r_cd = [[ct, st, 0], [-st, ct, 0], [0, 0, 1]]
    om_c = matvec(r_cd, om_d)
    up_c = matvec(r_cd, up_d)
    parts.frames["c"] = Frame("c", om_c, up_c)
    au["frame rotation"] += 1
    r_oq = (C("OverHang") + C("Twr2Shft") * st, C("Twr2Shft") * ct, zero)
    v_q_c = add(matvec(r_cd, v_o_d), cross(om_c, r_oq))
    h_q = top.h_o + dot(up_c, r_oq)
    parts.points.append(PointMass("hub", "c", C("HubMass"), v_q_c, h_q))
    au["point velocity"] += 1
    au["height"] += 1
    psi = q("GeAz") + q("DrTr")
    psid = qd("GeAz") + qd("DrTr")
    # hub inertia about the shaft (HubIner), generator inertia about c1 spinning at GBRatio * dq_GeAz/dt
    parts.rigid.append(RigidInertia("hub", "c", [[C("HubIner"), 0, 0], [0, 0, 0], [0, 0, 0]],
                                    add(om_c, (psid, zero, zero))))
    parts.rigid.append(RigidInertia("generator", "c", [[C("GenIner"), 0, 0], [0, 0, 0], [0, 0, 0]],
                                    add(om_c, (C("GBRatio") * qd("GeAz"), zero, zero))))
    au["angular velocity"] += 2
    au["inertia"] += 2
    return _Shaft(om_c=om_c, up_c=up_c, v_q_c=v_q_c, h_q=h_q, psi=psi, psid=psid)


def _blade(parts: _Parts, k: int, modes: tuple[str, ...], shaft: _Shaft) -> None:
    """Blade ``k`` (1-based) with active ``modes``: its pitched frame j_k (azimuth, cone, pitch) and the
    blade as a flexible body in it (:func:`.constants.blade_features`)."""
    lib, au, q, qd = parts.lib, parts.au, parts.q, parts.qd
    C = lib.const
    zero, half = lib.zero, lib.rational(1, 2)
    ang = shaft.psi + 2 * lib.pi * lib.rational(k - 1, 3)
    r_gc = _rot_x(lib.cos(ang), lib.sin(ang))
    cb, sb = lib.cos(C(f"PreCone{k}")), lib.sin(C(f"PreCone{k}"))
    cp, sp = lib.cos(C("BlPitch")), lib.sin(C("BlPitch"))
    # j = pitch(cone(g)): i = [[cb,0,-sb],[0,1,0],[sb,0,cb]] g ; j = [[cp,-sp,0],[sp,cp,0],[0,0,1]] i
    r_jg = [[cp * cb, -sp, -cp * sb], [sp * cb, cp, -sp * sb], [sb, 0, cb]]
    om_g = add(matvec(r_gc, shaft.om_c), (shaft.psid, zero, zero))
    om_j = matvec(r_jg, om_g)
    up_j = matvec(r_jg, matvec(r_gc, shaft.up_c))
    fname = f"j{k}"
    parts.frames[fname] = Frame(fname, om_j, up_j)
    au["frame rotation"] += 2
    au["angular velocity"] += 1
    v_q_j = matvec(r_jg, matvec(r_gc, shaft.v_q_c))
    feats = blade_features(modes)
    vel, hgt = [], []
    e1, e2, e3 = (lib.one, zero, zero), (zero, lib.one, zero), (zero, zero, lib.one)
    for f in feats:
        if f == "1":
            vel.append(v_q_j)
            hgt.append(shaft.h_q)
        elif f == "rho":
            vel.append(cross(om_j, e3))
            hgt.append(up_j[2])
        elif f[:3] in ("Phi", "Psi"):
            d = f"B{k}{f[3:]}"
            e = e1 if f[:3] == "Phi" else e2
            vel.append(add(scale(qd(d), e), scale(q(d), cross(om_j, e))))
            hgt.append(q(d) * dot(up_j, e))
        else:
            da, db = f"B{k}{f[1:3]}", f"B{k}{f[3:5]}"
            if da == db:
                s, sd = -half * q(da) * q(da), -q(da) * qd(da)
            else:
                s, sd = -q(da) * q(db), -(qd(da) * q(db) + q(da) * qd(db))
            vel.append(add(scale(sd, e3), scale(s, cross(om_j, e3))))
            hgt.append(s * up_j[2])
        au["flexible feature"] += 1
        au["height"] += 1
    gram = {(i, j): C(gram_name("Bl", BLADE_CANON, feats[i], feats[j]))
            for i in range(len(feats)) for j in range(i, len(feats))}
    mu = [C(gram_name("Bl", BLADE_CANON, "1", f)) for f in feats]
    parts.flex.append(FlexBody(f"blade{k}", fname, feats, vel, hgt, gram, mu))


def _springs_and_dampers(parts: _Parts, dofs: tuple[str, ...], fa: list[int], ss: list[int], yaw_spring: bool
                         ) -> tuple[list[Spring], list[Damper]]:
    """Tower, blade, drivetrain and (with ``yaw_spring``, ServoDyn's) yaw springs and dampers of the
    active DOFs."""
    C, zero, au = parts.lib.const, parts.lib.zero, parts.au
    springs: list[Spring] = []
    dampers: list[Damper] = []
    for fam, idx in (("FA", fa), ("SS", ss)):
        act = [i for i in idx if f"T{fam}{i}" in dofs]
        if act:
            names = [f"T{fam}{i}" for i in act]
            springs.append(Spring(names, [[C(f"Twr_K_{fam}{min(i, j)}{max(i, j)}") for j in act] for i in act],
                                  [zero] * len(act)))
            dampers.append(Damper(names, [[C(f"Twr_C_{fam}{i}{j}") for j in act] for i in act]))
            au["spring"] += 1
            au["damper"] += 1
    for k in (1, 2, 3):
        modes = blade_modes(dofs, k)
        for group in ([m for m in modes if m != "E1"], [m for m in modes if m == "E1"]):
            if not group:
                continue
            names = [f"B{k}{m}" for m in group]
            springs.append(Spring(names, [[C(blade_stiffness_name(a, b)) for b in group] for a in group],
                                  [zero] * len(group)))
            dampers.append(Damper(names, [[C(blade_damping_name(a, b)) for b in group] for a in group]))
            au["spring"] += 1
            au["damper"] += 1
    if "DrTr" in dofs:
        springs.append(Spring(["DrTr"], [[C("DTTorSpr")]], [zero]))
        dampers.append(Damper(["DrTr"], [[C("DTTorDmp")]]))
        au["spring"] += 1
        au["damper"] += 1
    if "Yaw" in dofs and yaw_spring:
        springs.append(Spring(["Yaw"], [[C("YawSpr")]], [C("YawNeut")]))
        dampers.append(Damper(["Yaw"], [[C("YawDamp")]]))
        au["spring"] += 1
        au["damper"] += 1
    return springs, dampers
