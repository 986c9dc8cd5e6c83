"""Closed-form equations of motion of the reduced literature model (sympy, Kane's method).

The model (paper section 4; the kind of tower-blade model used in structural-control studies) has the
five DOFs ``q = (TFA1, TSS1, B1F1, B2F1, B3F1)`` with generalized speeds ``u = dq/dt`` and the rotor
azimuth prescribed, ``psi(t) = psi0 + Omega t`` (constant rotor speed, no generator or drivetrain DOF).
Its assumptions, all of them built into the kinematics below:

* tower: first fore-aft and first side-to-side modes only; blades: first flap mode only; no nacelle yaw,
  no drivetrain torsion, rotor speed constant;
* the tower top and the blades translate but do not rotate with their elastic deformation (no slopes
  in the kinematics), and there is no axial shortening anywhere;
* two reference frames only: the inertial frame ``N`` (IEC: ``x`` downwind, ``y`` to the left looking
  downwind, ``z`` up) and the rotor frame ``R``, turned about ``N.x`` by the prescribed azimuth; the
  blades lie in the rotor plane at fixed 120 deg offsets (no precone, no pitch), the shaft is horizontal
  (no tilt, no skew);
* the nacelle (with the yaw bearing) is a point mass at the tower top ``O``, the hub a point mass with its
  polar inertia about the shaft at the apex ``Q = O + z_s N.z`` (``z_s`` = Twr2Shft), so the nacelle, hub
  and blade mass centres lie on the tower centre line; the generator inertia is neglected;
* the out-of-plane blade deflection is the flap mode's out-of-plane shape along the shaft ``N.x``
  (ElastoDyn's twisted shape component along ``j1``, which is out of plane at zero pitch); the in-plane
  deflection would be the edge mode's, which is not a DOF, so the in-plane deflection is zero.

Kinematics (the tower node at height ``h`` with mode values ``a = phi_FA(h)``, ``b = phi_SS(h)``; the node of
blade ``k`` at span ``r`` from the root with flap value ``f = phi_F1(r)``; ``e_k`` the unit vector of blade
``k`` in ``R``; ElastoDyn's sign for the side-to-side DOF, positive along ``-N.y``):

    r_T   = a q_TFA N.x - b q_TSS N.y + h N.z
    r_O   = phi_FA(top) q_TFA N.x - phi_SS(top) q_TSS N.y + H N.z
    r_Pk  = r_O + z_s N.z + (R_h + r) e_k(psi(t) + 2 pi k / 3) + f q_Bk N.x

Kane's equations ``F_r + F*_r = 0`` with point masses give ``M(q, t) du/dt = f(q, u, t) + Q_aero``. The
distributed masses enter through shape integrals: the equations are derived for one generic point of
each blade (mass ``m``, span ``r``, flap value ``f``) and one generic tower point; being linear in ``m`` and
polynomial in ``r, f`` (``a, b``), every monomial ``m r^i f^j`` is replaced by the blade integral
``B_ij = sum_n m_n r_n^i f_n^j`` (``m a^i b^j`` by ``T_ij``), computed numerically from the ElastoDyn
discretisation (:mod:`backends.reduced.params`). Gravity (``-g N.z`` on every point) is kept; with no axial
shortening and no rotation it does no work on any DOF and drops out. Generalized stiffness ``K`` and
damping ``C`` are ElastoDyn's (``harness.physics.structure``), acting as ``-K q - C u``.

``tower_rotation=True`` derives a variant that is *not* the literature model: the tower-top frame ``T``
turns with the first-mode slopes (``N -> T``: body rotations ``beta = phi'_SS(top) q_TSS`` about ``x`` and
``gamma = phi'_FA(top) q_TFA`` about the new ``y``), the apex lies at ``O + z_s T.z`` and the rotor turns
about ``T.x``. It restores the one coupling through which the rotor torque reaches the tower side-to-side
motion and serves the loss-of-dynamics study (:mod:`harness.studies.loss_of_dynamics`) as an inverse ablation.

Numeric code: :func:`equations` lambdifies ``M``, ``f``, the generic blade point's position, velocity and
partial velocities, and the rotor's angular velocity and partial angular velocities, each with common
subexpression elimination (``lambdify(..., cse=True)``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp
from sympy.physics import mechanics as me

from harness.spec.dofs import NB

#: The reduced model's DOFs (names of :mod:`harness.spec.dofs`), in the order of its q vector.
DOF_NAMES: tuple[str, ...] = ("TFA1", "TSS1", *(f"B{k}F1" for k in range(1, NB + 1)))
NDOF = len(DOF_NAMES)
#: degrees (i, j) of the blade shape integrals B_ij = sum m r^i f^j that the equations can contain
BLADE_DEGREES = tuple((i, j) for i in range(3) for j in range(3))
#: degrees (i, j) of the tower integrals T_ij = sum m phi_FA^i phi_SS^j
TOWER_DEGREES = tuple((i, j) for i in range(3) for j in range(3))

#: scalar parameter symbols (besides the shape integrals), in the order of the parameter vector
SCALAR_PARAMS: tuple[str, ...] = (
    "g",
    "Omega",
    "psi0",
    "H",
    "z_s",
    "R_h",
    "m_O",
    "m_hub",
    "J_hub",
    "phi_fa_top",
    "phi_ss_top",
    "dphi_fa_top",
    "dphi_ss_top",
    "k_fa",
    "c_fa",
    "k_ss",
    "c_ss",
    "k_b",
    "c_b",
)


@dataclass(frozen=True)
class Equations:
    """Numeric functions generated from the derivation; ``p`` is the parameter vector (:func:`param_names`).

    * ``mass(q, t, p) -> (5, 5)``, ``forcing(q, u, t, p, Q) -> (5,)``: ``M du/dt = forcing`` with the
      generalized aerodynamic forces ``Q`` (5,) included;
    * ``points[k](q, u, t, p, r, f) -> list of 21 scalars``: position (3), velocity (3) and partial velocities
      (5 x 3, row-major) of the point of blade ``k`` (0-based) at span ``r`` with flap value ``f``, IEC
      components; ``r``, ``f`` may be arrays, and entries that do not depend on them stay scalars;
    * ``rotor(q, u, t, p) -> (R (3, 3), omega (3,), partial_omega (5, 3), apex (3,))``: rows of ``R`` are
      ``R.x, R.y, R.z`` in ``N`` components;
    * ``mass_sym``, ``forcing_sym``: the sympy matrices (plain symbols) for inspection and tests.
    """

    mass: Callable
    forcing: Callable
    points: tuple[Callable, ...]
    rotor: Callable
    mass_sym: sp.Matrix
    forcing_sym: sp.Matrix
    q: tuple[sp.Symbol, ...]
    u: tuple[sp.Symbol, ...]
    t: sp.Symbol
    params: tuple[sp.Symbol, ...]
    tower_rotation: bool


def param_names() -> list[str]:
    """Names of the parameter vector ``p``: the scalars, then ``B_ij``, then ``T_ij``."""
    return (
        list(SCALAR_PARAMS) + [f"B{i}{j}" for i, j in BLADE_DEGREES] + [f"T{i}{j}" for i, j in TOWER_DEGREES]
    )


def _integrals(expr: sp.Expr, groups: list[tuple[sp.Symbol, sp.Symbol, sp.Symbol, dict]]) -> sp.Expr:
    """Replace every monomial ``m x^i y^j`` of ``expr`` by the integral symbol ``table[(i, j)]`` for each
    group ``(m, x, y, table)``; ``expr`` must be polynomial in ``m, x, y`` and at most linear in each ``m``,
    and no term may contain two groups' masses (points of different bodies never multiply in Kane's
    equations)."""
    expr = sp.expand(expr, power_exp=False, power_base=False, log=False)
    out = []
    for term in sp.Add.make_args(expr):
        powers = term.as_powers_dict()
        hit = [gr for gr in groups if gr[0] in powers]
        if not hit:
            out.append(term)
            continue
        if len(hit) > 1:
            raise ValueError(f"term {term} holds the masses of two bodies")
        m, x, y, table = hit[0]
        if powers[m] != 1:
            raise ValueError(f"term {term} is not linear in the mass symbol {m}")
        i, j = int(powers.get(x, 0)), int(powers.get(y, 0))
        rest = sp.Mul(*[b**e for b, e in powers.items() if b not in (m, x, y)])
        out.append(rest * table[(i, j)])
    result = sp.Add(*out)
    left = result.free_symbols & {s for gr in groups for s in gr[:3]}
    if left:
        raise ValueError(f"generic point symbols {sorted(map(str, left))} left after the shape integrals")
    return result


@dataclass
class _Mechanics:
    """The symbolic model of :func:`equations`: frames, points, Kane's equations and the symbols."""

    t: sp.Symbol
    qd: list
    ud: list
    sc: dict[str, sp.Symbol]
    bsym: dict[tuple[int, int], sp.Symbol]
    tsym: dict[tuple[int, int], sp.Symbol]
    n: me.ReferenceFrame
    rot: me.ReferenceFrame
    origin: me.Point
    p_q: me.Point
    mass: sp.Matrix
    forcing: sp.Matrix
    groups: list


@functools.lru_cache(maxsize=2)
def equations(tower_rotation: bool = False) -> Equations:
    """Derive (Kane's method) and generate the numeric equations of the reduced model. Cached per variant;
    a derivation takes a few seconds."""
    mech = _mechanics(tower_rotation)
    t, qd, ud, sc = mech.t, mech.qd, mech.ud, mech.sc
    # plain symbols for code generation
    qs = sp.symbols("q_TFA1 q_TSS1 q_B1F1 q_B2F1 q_B3F1", real=True)
    us = sp.symbols("u_TFA1 u_TSS1 u_B1F1 u_B2F1 u_B3F1", real=True)
    ts = sp.Symbol("t", real=True)
    plain = {**dict(zip(ud, us, strict=True)), **dict(zip(qd, qs, strict=True))}

    def to_plain(expr):
        return me.msubs(expr, plain).subs(t, ts)

    def shape_integrals(expr):
        return _integrals(to_plain(expr), mech.groups)

    mass_i = mech.mass.applyfunc(shape_integrals)
    forcing_i = mech.forcing.applyfunc(shape_integrals)
    kmat = sp.diag(sc["k_fa"], sc["k_ss"], sc["k_b"], sc["k_b"], sc["k_b"])
    cmat = sp.diag(sc["c_fa"], sc["c_ss"], sc["c_b"], sc["c_b"], sc["c_b"])
    qa = sp.symbols("Q_1:6", real=True)
    qvec, uvec = sp.Matrix(qs), sp.Matrix(us)
    forcing_i = forcing_i - kmat * qvec - cmat * uvec + sp.Matrix(qa)

    params = (
        tuple(sc[nm] for nm in SCALAR_PARAMS)
        + tuple(mech.bsym[d] for d in BLADE_DEGREES)
        + tuple(mech.tsym[d] for d in TOWER_DEGREES)
    )
    pvec = sp.Matrix(params)
    mass_fn = sp.lambdify((qvec, ts, pvec), mass_i, modules="numpy", cse=True)
    forcing_fn = sp.lambdify((qvec, uvec, ts, pvec, sp.Matrix(qa)), forcing_i, modules="numpy", cse=True)
    point_fns, rotor_fn = _kinematic_functions(mech, to_plain, (qvec, uvec, ts, pvec))
    return Equations(
        mass=mass_fn,
        forcing=forcing_fn,
        points=point_fns,
        rotor=rotor_fn,
        mass_sym=mass_i,
        forcing_sym=forcing_i,
        q=tuple(qs),
        u=tuple(us),
        t=ts,
        params=params,
        tower_rotation=tower_rotation,
    )


def _mechanics(tower_rotation: bool) -> _Mechanics:
    """Frames, points and bodies of the reduced model (module docstring) and its Kane's equations
    ``M(q, t) u' = f(q, u, t)`` with generic blade and tower points."""
    t = me.dynamicsymbols._t
    qd = me.dynamicsymbols("q_TFA1 q_TSS1 q_B1F1 q_B2F1 q_B3F1")
    ud = me.dynamicsymbols("u_TFA1 u_TSS1 u_B1F1 u_B2F1 u_B3F1")
    sc = {name: sp.Symbol(name, real=True) for name in SCALAR_PARAMS}
    bsym = {d: sp.Symbol(f"B{d[0]}{d[1]}", real=True) for d in BLADE_DEGREES}
    tsym = {d: sp.Symbol(f"T{d[0]}{d[1]}", real=True) for d in TOWER_DEGREES}
    q_fa, q_ss = qd[0], qd[1]

    n = me.ReferenceFrame("N")
    origin = me.Point("Og")
    origin.set_vel(n, 0)
    if tower_rotation:
        top = n.orientnew("T", "Body", (sc["dphi_ss_top"] * q_ss, sc["dphi_fa_top"] * q_fa, 0), "XYZ")
    else:
        top = n
    psi = sc["psi0"] + sc["Omega"] * t
    rot = top.orientnew("R", "Axis", (psi, top.x))

    r_o = sc["phi_fa_top"] * q_fa * n.x - sc["phi_ss_top"] * q_ss * n.y + sc["H"] * n.z
    p_o = origin.locatenew("O", r_o)
    p_q = p_o.locatenew("Q", sc["z_s"] * top.z)
    for p in (p_o, p_q):
        p.set_vel(n, p.pos_from(origin).dt(n))

    bodies: list = []
    forces: list = []
    g = sc["g"]
    # nacelle + yaw bearing at O; hub at Q with its polar inertia about the shaft
    bodies.append(me.Particle("nacelle", p_o, sc["m_O"]))
    forces.append((p_o, -sc["m_O"] * g * n.z))
    hub_inertia = (me.inertia(rot, sc["J_hub"], 0, 0), p_q)
    bodies.append(me.RigidBody("hub", p_q, rot, sc["m_hub"], hub_inertia))
    forces.append((p_q, -sc["m_hub"] * g * n.z))

    # one generic point per blade (mass m_k, span r_k, flap value f_k)
    blade_syms = []
    for k in range(NB):
        mk, rk, fk = sp.symbols(f"m_b{k} r_b{k} f_b{k}", real=True)
        blade_syms.append((mk, rk, fk))
        ang = 2 * sp.pi * k / NB
        e_k = sp.cos(ang) * rot.z - sp.sin(ang) * rot.y
        pk = p_q.locatenew(f"P{k}", (sc["R_h"] + rk) * e_k + fk * qd[2 + k] * rot.x)
        pk.set_vel(n, pk.pos_from(origin).dt(n))
        bodies.append(me.Particle(f"blade{k}", pk, mk))
        forces.append((pk, -mk * g * n.z))
    # one generic tower point (mass m_t, FA value a_t, SS value b_t, height h_t)
    mt, at, bt, ht = sp.symbols("m_t a_t b_t h_t", real=True)
    pt = origin.locatenew("Pt", at * q_fa * n.x - bt * q_ss * n.y + ht * n.z)
    pt.set_vel(n, pt.pos_from(origin).dt(n))
    bodies.append(me.Particle("tower", pt, mt))
    forces.append((pt, -mt * g * n.z))

    kd = [qi.diff(t) - ui for qi, ui in zip(qd, ud, strict=True)]
    km = me.KanesMethod(n, q_ind=list(qd), u_ind=list(ud), kd_eqs=kd)
    km.kanes_equations(bodies, forces)
    groups = [(mk, rk, fk, bsym) for mk, rk, fk in blade_syms] + [(mt, at, bt, tsym)]
    return _Mechanics(t=t, qd=list(qd), ud=list(ud), sc=sc, bsym=bsym, tsym=tsym, n=n, rot=rot, origin=origin,
                      p_q=p_q, mass=km.mass_matrix, forcing=km.forcing, groups=groups)


def _kinematic_functions(mech: _Mechanics, to_plain: Callable, args: tuple) -> tuple[tuple[Callable, ...], Callable]:
    """Generated functions of the generic point of each blade at span r with flap value f (position, velocity,
    partial velocities: 3 + 3 + 15 values) and of the rotor (frame rows, angular velocity, its partials, apex
    position), all in N components; ``args = (q, u, t, p)``."""
    t, qd, ud, sc, n, rot = mech.t, mech.qd, mech.ud, mech.sc, mech.n, mech.rot
    rr, ff = sp.symbols("r f", real=True)
    sub_u = {qi.diff(t): ui for qi, ui in zip(qd, ud, strict=True)}
    point_fns = []
    for k in range(NB):
        ang = 2 * sp.pi * k / NB
        e_k = sp.cos(ang) * rot.z - sp.sin(ang) * rot.y
        pos = mech.p_q.pos_from(mech.origin) + (sc["R_h"] + rr) * e_k + ff * qd[2 + k] * rot.x
        pos_n = pos.to_matrix(n)
        vel_n = pos.dt(n).subs(sub_u).to_matrix(n)
        partial = sp.Matrix([[vel_n[c].diff(ui) for c in range(3)] for ui in ud])
        flat = [*to_plain(pos_n), *to_plain(vel_n), *to_plain(partial)]  # 3 + 3 + 15 scalars
        point_fns.append(sp.lambdify((*args, rr, ff), flat, modules="numpy", cse=True))
    dcm = rot.dcm(n)  # rows: R.x, R.y, R.z in N components
    omega = rot.ang_vel_in(n).subs(sub_u).to_matrix(n)
    w_partial = sp.Matrix([[omega[c].diff(ui) for c in range(3)] for ui in ud])
    apex = mech.p_q.pos_from(mech.origin).to_matrix(n)
    rotor_fn = sp.lambdify(
        args,
        [to_plain(dcm), to_plain(omega), to_plain(w_partial), to_plain(apex)],
        modules="numpy",
        cse=True,
    )
    return tuple(point_fns), rotor_fn
