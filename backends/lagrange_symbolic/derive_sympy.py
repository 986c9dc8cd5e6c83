"""sympy.physics.mechanics derivations of the shared description: (a) LagrangesMethod, (c) KanesMethod.

Both take the :class:`~.kinematics.Description` built with sympy and ``dynamicsymbols`` (see
:mod:`.coords`) and return ``(M, f)`` as sympy matrices in the method's own variables; :func:`export`
turns them into plain-symbol symengine expressions for counting and code generation.

(a) ``LagrangesMethod(L, q, forcelist, frame=N)`` with ``L = T - V`` from :mod:`.energy` (gravity and
springs in the potential, the natural Lagrangian workflow) and the non-conservative damping
``-C dq/dt`` as forces on auxiliary points whose velocity is ``dq_k/dt N.x`` (so that the generalized
force on q_k is exactly the damping force; sympy's LagrangesMethod takes loads only as point forces).

(c) ``KanesMethod(N, q, u, kd_eqs = q' - u)`` with the particles and rigid bodies of the description as
sympy ``Particle``/``RigidBody`` objects (frames carry the description's angular velocities, points its
velocities, so sympy sees exactly the same kinematics), gravity ``-m g z2`` as point forces, springs and
dampers on auxiliary points as in (a). The flexible bodies are passed as :class:`FlexibleBody` objects,
for which :class:`FlexKanesMethod` extends ``KanesMethod._form_frstar`` with the shape-integral
generalized inertia force ``F*_r = -sum_fg G_fg v_r,f . a_g`` (in the way welib's YAMSKanesMethod extends
it for its flexible bodies); their gravity is the point force ``-g z2`` on a point whose velocity is
``sum_f mu_f v_f``. Everything else is sympy's own KanesMethod.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp
from sympy.physics.mechanics import (
    KanesMethod,
    LagrangesMethod,
    Particle,
    Point,
    ReferenceFrame,
    RigidBody,
    dynamicsymbols,
    inertia,
    msubs,
    partial_velocity,
)

from backends.lagrange_symbolic.energy import damping_forces, kinetic_energy, potential_energy
from backends.lagrange_symbolic.kinematics import Description


@dataclass
class FlexibleBody:
    """Shape-integral flexible body for :class:`FlexKanesMethod`: feature velocities (sympy Vectors) and
    the Gram entries ``gram[(i, j)]`` (i <= j)."""

    name: str
    vel: list[Any]
    gram: dict[tuple[int, int], Any]

    def g(self, i: int, j: int) -> Any:
        return self.gram[(i, j) if i <= j else (j, i)]


class FlexKanesMethod(KanesMethod):
    """sympy's KanesMethod with :class:`FlexibleBody` support in the generalized inertia forces."""

    def _form_frstar(self, bl):  # noqa: ANN001, ANN202 - sympy's signature
        rigid = [b for b in bl if not isinstance(b, FlexibleBody)]
        flex = [b for b in bl if isinstance(b, FlexibleBody)]
        super()._form_frstar(rigid)
        if not flex:
            self._bodylist = bl
            return self._frstar
        t = dynamicsymbols._t
        n_frame = self._inertial
        udot_zero = dict.fromkeys(self._udot, 0)
        q_ddot_u_map = {k.diff(t): v.diff(t).xreplace(self._qdot_u_map) for (k, v) in self._qdot_u_map.items()}
        q_ddot_u_map.update(self._qdot_u_map)
        o = len(self.u)
        mm = sp.zeros(o, o)
        non_mm = sp.zeros(o, 1)
        for body in flex:
            vels = [msubs(v, self._qdot_u_map) for v in body.vel]
            parts = partial_velocity(vels, self.u, n_frame)
            accs = [msubs(msubs(v.dt(n_frame), q_ddot_u_map), udot_zero) for v in vels]
            nf = len(vels)
            for fi in range(nf):
                for k in range(o):
                    w_k = sum((body.g(fi, fj) * parts[fj][k] for fj in range(nf)), sp.S.Zero * n_frame.x)
                    for r in range(o):
                        mm[r, k] += parts[fi][r].dot(w_k)
                a_w = sum((body.g(fi, fj) * accs[fj] for fj in range(nf)), sp.S.Zero * n_frame.x)
                for r in range(o):
                    non_mm[r] += parts[fi][r].dot(a_w)
        self._bodylist = bl
        self._k_d = self._k_d + mm
        self._f_d = self._f_d + non_mm
        self._frstar = -(self._k_d * sp.Matrix(self._udot) + (self._f_d + self._fr))
        return self._frstar


def _vec(frame: ReferenceFrame, comps: Any) -> Any:
    return comps[0] * frame.x + comps[1] * frame.y + comps[2] * frame.z


def _frames(desc: Description) -> tuple[ReferenceFrame, dict[str, ReferenceFrame]]:
    n_frame = ReferenceFrame("N")
    frames = {"a": n_frame}
    for name, fr in desc.frames.items():
        if name == "a":
            continue
        f = ReferenceFrame(f"F_{name}")
        f.set_ang_vel(n_frame, _vec(f, fr.omega))
        frames[name] = f
    return n_frame, frames


def _aux_loads(desc: Description, n_frame: ReferenceFrame, conservative: bool) -> list[tuple[Any, Any]]:
    """Damping (and with ``conservative`` the springs) as forces on auxiliary points moving with dq_k/dt
    along N.x."""
    gen = damping_forces(desc)
    pos = {d: i for i, d in enumerate(desc.dofs)}
    if conservative:
        for s in desc.springs:
            x = [desc.coords[d][0] - s.offset[a] for a, d in enumerate(s.dofs)]
            for a, da in enumerate(s.dofs):
                for b in range(len(s.dofs)):
                    gen[pos[da]] -= s.stiffness[a][b] * x[b]
    loads = []
    for k, d in enumerate(desc.dofs):
        if gen[k] == 0:
            continue
        p = Point(f"aux_{d}")
        p.set_vel(n_frame, desc.u[k] * n_frame.x)
        loads.append((p, gen[k] * n_frame.x))
    return loads


def lagranges_method(desc: Description) -> tuple[sp.Matrix, sp.Matrix]:
    """(a) sympy LagrangesMethod; ``(M, f)`` with ``M q'' = f`` in dynamicsymbols."""
    n_frame = ReferenceFrame("N")
    lagrangian = kinetic_energy(desc) - potential_energy(desc)
    loads = _aux_loads(desc, n_frame, conservative=False)
    lm = LagrangesMethod(lagrangian, desc.q, forcelist=loads or None, frame=n_frame)
    lm.form_lagranges_equations()
    return lm.mass_matrix, lm.forcing


def kanes_method(desc: Description) -> tuple[sp.Matrix, sp.Matrix]:
    """(c) sympy KanesMethod (with :class:`FlexibleBody`); ``(M, f)`` with ``M u' = f``."""
    n_frame, frames = _frames(desc)
    g = desc.gravity
    bodies: list[Any] = []
    loads: list[tuple[Any, Any]] = []
    pts: dict[str, Point] = {}
    for pm in desc.points:
        p = Point(pm.name)
        fr = frames[pm.frame]
        p.set_vel(n_frame, _vec(fr, pm.vel))
        pts[pm.name] = p
        loads.append((p, -pm.mass * g * _vec(fr, desc.frames[pm.frame].up)))
    masses = {pm.name: pm.mass for pm in desc.points}
    for rb in desc.rigid:
        fr = frames[rb.frame]
        body_frame = ReferenceFrame(f"B_{rb.name}")
        body_frame.set_ang_vel(n_frame, _vec(fr, rb.omega))
        ii = rb.inertia
        dyadic = inertia(fr, ii[0][0], ii[1][1], ii[2][2], ii[0][1], ii[1][2], ii[0][2])
        centre = pts.get(rb.name, pts["hub"])
        bodies.append(RigidBody(rb.name, centre, body_frame, masses.get(rb.name, sp.S.Zero), (dyadic, centre)))
    for pm in desc.points:
        if pm.name not in {rb.name for rb in desc.rigid}:
            bodies.append(Particle(pm.name, pts[pm.name], pm.mass))
    for fb in desc.flex:
        fr = frames[fb.frame]
        vels = [_vec(fr, v) for v in fb.vel]
        bodies.append(FlexibleBody(fb.name, vels, fb.gram))
        mom = Point(f"{fb.name}_moment")
        mom.set_vel(n_frame, sum((mu * v for mu, v in zip(fb.mu, vels, strict=True)), sp.S.Zero * n_frame.x))
        loads.append((mom, -g * _vec(fr, desc.frames[fb.frame].up)))
    loads += _aux_loads(desc, n_frame, conservative=True)
    t = dynamicsymbols._t
    kd = [qk.diff(t) - uk for qk, uk in zip(desc.q, desc.u, strict=True)]
    km = FlexKanesMethod(n_frame, q_ind=desc.q, u_ind=desc.u, kd_eqs=kd)
    km.kanes_equations(bodies, loads)
    return km.mass_matrix, km.forcing


def to_symengine(exprs: list[Any], back: dict[Any, Any]) -> list[Any]:
    """Convert sympy expressions to symengine, replacing the dynamicsymbols by ``back`` on the way.

    One walk over the expression DAG with a memo (sympy's ``xreplace`` and symengine's ``sympify`` walk
    the *tree*, which for these expressions is orders of magnitude larger than the DAG)."""
    import symengine as se

    memo: dict[Any, Any] = {}
    funcs = {sp.sin: se.sin, sp.cos: se.cos}

    def conv(e: Any) -> Any:
        hit = memo.get(e)
        if hit is not None:
            return hit
        if e in back:
            r = conv(back[e])
        elif e.is_Symbol:
            r = se.Symbol(e.name)
        elif e.is_Integer:
            r = se.Integer(int(e))
        elif e.is_Rational:
            r = se.Rational(int(e.p), int(e.q))
        elif e.is_Float:
            r = se.RealDouble(float(e))
        elif e is sp.pi:
            r = se.pi
        elif e.is_Add:
            r = se.Add(*[conv(a) for a in e.args])
        elif e.is_Mul:
            r = se.Mul(*[conv(a) for a in e.args])
        elif e.is_Pow:
            r = se.Pow(conv(e.args[0]), conv(e.args[1]))
        elif e.func in funcs:
            r = funcs[e.func](conv(e.args[0]))
        else:
            raise RuntimeError(f"cannot export {type(e).__name__}: {str(e)[:200]}")
        memo[e] = r
        return r

    return [conv(e) for e in exprs]


def export(m: sp.Matrix, f: sp.Matrix, back: dict[Any, Any]) -> tuple[list[list[Any]], list[Any]]:
    """Plain-symbol symengine ``(M, f)`` from a sympy result in dynamicsymbols (``back`` from
    :func:`.coords.sympy_coords`)."""
    n = m.shape[0]
    flat = [m[i, j] for i in range(n) for j in range(i, n)] + [f[i] for i in range(n)]
    out = to_symengine(flat, back)
    mm: list[list[Any]] = [[None] * n for _ in range(n)]
    k = 0
    for i in range(n):
        for j in range(i, n):
            mm[i][j] = mm[j][i] = out[k]
            k += 1
    ff = out[k:]
    leftover = set()
    for e in out:
        leftover |= {s for s in e.free_symbols if str(s).startswith("ud_")}
    if leftover:
        raise RuntimeError(f"accelerations left in the exported equations: {sorted(map(str, leftover))}")
    return mm, ff
