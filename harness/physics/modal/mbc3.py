r"""Multi-blade coordinate transformation (MBC3) of a periodic linear model of a three-bladed rotor.

Reference: G. Bir, "Multi-Blade Coordinate Transformation and its Application to Wind Turbine Analysis",
NREL/CP-500-42553 (2008); the transformation OpenFAST's MBC3 post-processors apply to the ``.lin`` files
written by ``FAST_ModGlue.f90, ModGlue_Linearize_OP`` at the azimuths chosen by ``ModGlue_CalcSteady``.

Coordinates. Blade ``b = 1, 2, 3`` is at azimuth ``psi_b = psi + 2 pi (b - 1) / 3``, ``psi`` the azimuth of
blade 1 (OpenFAST's ``Azimuth`` in the ``.lin`` header, rad), ``Omega = dpsi/dt`` (rad/s). A rotating-frame
blade coordinate triplet ``(q_1, q_2, q_3)`` (the same DOF of each blade) is replaced by the collective,
cosine and sine coordinates ``(q_0, q_c, q_s)``::

    q_b = q_0 + q_c cos(psi_b) + q_s sin(psi_b),   i.e.  q = T1(psi) q_NR,  T1 = blockdiag(I, t(psi), ...),
    t(psi) = [[1, cos psi_1, sin psi_1], [1, cos psi_2, sin psi_2], [1, cos psi_3, sin psi_3]].

Fixed-frame coordinates are unchanged. With ``T2 = dT1/dpsi`` and ``T3 = d^2 T1/dpsi^2`` (zero on the fixed
DOFs; ``[0, -sin psi_b, cos psi_b]`` and ``[0, -cos psi_b, -sin psi_b]`` on the blade rows)::

    qdot  = T1 qdot_NR + Omega T2 q_NR
    qddot = T1 qddot_NR + 2 Omega T2 qdot_NR + (Omega^2 T3 + Omegadot T2) q_NR

Second-order (q, qdot) states. For ``x = [q; qdot] = T x_NR`` with ``x_NR = [q_NR; qdot_NR]``::

    T = [[T1, 0], [Omega T2, T1]],   dT/dt = [[Omega T2, 0], [Omega^2 T3 + Omegadot T2, Omega T2]],

and ``xdot = A x`` becomes ``xdot_NR = A_NR x_NR`` with ::

    A_NR = T^-1 (A T - dT/dt)

For a second-order system (the q rows of ``A`` are ``[0, I]``: ``d/dt q = qdot``) this equals Bir's form
``A_NR = blockdiag(T1^-1, T1^-1) (A [[T1, 0], [Omega T2, T1]] - [[Omega T2, 0], [Omega^2 T3 + Omegadot T2,
2 Omega T2]])``: moving ``Omega T2 qdot_NR`` of ``T xdot_NR`` to the right-hand side gives the factor 2, and
the q rows of ``A_NR`` stay ``[0, I]``. A first-order rotating state triplet ``x_b`` (e.g. an aerodynamic state)
transforms with ``T1`` alone, its ``dT/dt`` row being ``Omega T2``. Inputs and outputs transform without
rate terms, ``u = T1u u_NR``, ``y = T1y y_NR``: ``B_NR = T^-1 B T1u``, ``C_NR = T1y^-1 C T``,
``D_NR = T1y^-1 D T1u`` (Bir eqs. 30-32).

The implementation builds ``T`` and ``dT/dt`` for any ordering of the state vector (a :class:`StateLayout`
says which states are the displacement and the rate of which DOF and which DOFs form blade triplets), so it
serves both OpenFAST's ordering (all q, then all qdot, DOF-major blades) and kanewt's (blade-major).

Azimuth averaging. For a periodic operating point linearized at ``N`` azimuths the time-invariant
approximation is the mean ``A_avg = (1/N) sum_k A_NR(psi_k)`` (rectangle rule of ``(1/2pi) int A_NR dpsi``,
which needs the azimuths spread evenly over one revolution, as CalcSteady's ``2 pi / NLinTimes`` schedule is).
For an isotropic rotor ``A_NR`` is exactly azimuth independent (for three or more blades), and its eigenvalues
are the Floquet exponents of the periodic system.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from harness.errors import KanewtError

__all__ = [
    "BladeGroup",
    "Coordinate",
    "MBCResult",
    "ModalError",
    "StateLayout",
    "find_blade_groups",
    "mbc3",
    "signal_transform",
    "state_transform",
]

NUM_BLADES = 3
_BLADE_PHASE = 2.0 * np.pi / NUM_BLADES
_KANEWT_BLADE_DOF = re.compile(r"^B([1-9])(\w+)$")


class ModalError(KanewtError):
    """Bad input to the modal analysis (matrix shapes, state layout, azimuth schedule)."""


@dataclass(frozen=True)
class Coordinate:
    """One generalized coordinate: ``states = (q, qdot)`` for a second-order DOF, ``(x,)`` for a first-order one.

    ``name`` is kanewt's DOF name when known (``TFA1``, ``Yaw``, ``DrTr``, ``B2F1``, ...).
    """

    name: str
    states: tuple[int, ...]

    @property
    def order(self) -> int:
        return len(self.states)


@dataclass(frozen=True)
class BladeGroup:
    """The same DOF on blades 1, 2, 3: ``members`` are indices into :attr:`StateLayout.coordinates`.

    After the transformation the member of blade 1 holds the collective, blade 2 the cosine and blade 3 the
    sine coordinate. ``label`` names the DOF without the blade (``F1``, ``E1``, ``F2``, ``P``).
    """

    label: str
    members: tuple[int, int, int]


@dataclass(frozen=True)
class StateLayout:
    """Meaning of each entry of a state vector of length ``n_states`` (every state in exactly one coordinate)."""

    n_states: int
    coordinates: tuple[Coordinate, ...]
    blade_groups: tuple[BladeGroup, ...] = ()

    def __post_init__(self) -> None:
        seen = np.zeros(self.n_states, dtype=int)
        for c in self.coordinates:
            if c.order not in (1, 2):
                raise ModalError(f"coordinate {c.name!r}: expected 1 or 2 states, found {c.order}")
            for s in c.states:
                if not 0 <= s < self.n_states:
                    raise ModalError(f"coordinate {c.name!r}: state index {s} outside 0..{self.n_states - 1}")
                seen[s] += 1
        if np.any(seen != 1):
            bad = np.flatnonzero(seen != 1).tolist()
            raise ModalError(f"state layout: states {bad} are not in exactly one coordinate")
        used: set[int] = set()
        for g in self.blade_groups:
            if len(g.members) != NUM_BLADES or len(set(g.members)) != NUM_BLADES:
                raise ModalError(f"blade group {g.label!r}: expected {NUM_BLADES} distinct coordinates")
            if used & set(g.members):
                raise ModalError(f"blade group {g.label!r}: a coordinate is already in another group")
            used |= set(g.members)
            orders = {self.coordinates[m].order for m in g.members}
            if len(orders) != 1:
                raise ModalError(f"blade group {g.label!r}: members mix first- and second-order coordinates")

    @classmethod
    def second_order(cls, dof_names: Sequence[str],
                     blade_groups: Mapping[str, Sequence[str]] | None = None) -> StateLayout:
        """Layout of ``x = [q; qdot]`` over ``dof_names`` (``q_i`` at ``i``, ``qdot_i`` at ``i + n``).

        ``blade_groups`` maps a label to the DOF names of blades 1, 2, 3; by default the groups are found from
        kanewt's names ``B<k><dof>`` (:func:`find_blade_groups`).
        """
        names = list(dof_names)
        n = len(names)
        coords = tuple(Coordinate(nm, (i, i + n)) for i, nm in enumerate(names))
        groups = find_blade_groups(names) if blade_groups is None else blade_groups
        index = {nm: i for i, nm in enumerate(names)}
        try:
            bg = tuple(BladeGroup(lab, tuple(index[m] for m in members)) for lab, members in groups.items())
        except KeyError as err:
            raise ModalError(f"blade group names a DOF {err} that is not in {names}") from None
        return cls(2 * n, coords, bg)

    def rotating(self) -> set[int]:
        """Indices of the coordinates that are blade (rotating-frame) coordinates."""
        return {m for g in self.blade_groups for m in g.members}

    def nonrotating_names(self) -> list[str]:
        """Name of each coordinate after MBC3: blade members become ``<label> coll``, ``cos``, ``sin``."""
        names = [c.name for c in self.coordinates]
        for g in self.blade_groups:
            for m, suffix in zip(g.members, ("coll", "cos", "sin"), strict=True):
                names[m] = f"{g.label} {suffix}"
        return names


def find_blade_groups(dof_names: Sequence[str]) -> dict[str, tuple[str, str, str]]:
    """Blade triplets among kanewt DOF names ``B1F1, B2F1, B3F1 -> {"F1": ("B1F1", "B2F1", "B3F1")}``.

    Raises :class:`ModalError` when a blade DOF is not present on all three blades or a fourth blade appears.
    """
    found: dict[str, dict[int, str]] = {}
    for nm in dof_names:
        m = _KANEWT_BLADE_DOF.match(nm)
        if m:
            found.setdefault(m.group(2), {})[int(m.group(1))] = nm
    groups: dict[str, tuple[str, str, str]] = {}
    for label, blades in found.items():
        if sorted(blades) != [1, 2, 3]:
            raise ModalError(f"blade DOF {label!r} found on blades {sorted(blades)}; MBC3 needs blades 1, 2, 3")
        groups[label] = (blades[1], blades[2], blades[3])
    return groups


def state_transform(layout: StateLayout, azimuth: float, rotor_speed: float,
                    rotor_acceleration: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``T(psi)`` with ``x = T x_NR`` and its time derivative ``dT/dt`` (see the module docstring).

    ``azimuth``: blade-1 azimuth (rad); ``rotor_speed``: ``Omega`` (rad/s); ``rotor_acceleration``:
    ``dOmega/dt`` (rad/s^2).
    """
    n = layout.n_states
    t = np.eye(n)
    tdot = np.zeros((n, n))
    om, omd = float(rotor_speed), float(rotor_acceleration)
    for g in layout.blade_groups:
        cols = [layout.coordinates[m].states for m in g.members]   # states of the NR coll, cos, sin coordinates
        for b, member in enumerate(g.members):
            psi_b = azimuth + b * _BLADE_PHASE
            c, s = np.cos(psi_b), np.sin(psi_b)
            states = layout.coordinates[member].states
            for level, row in enumerate(states):
                t[row, row] = 0.0
                t[row, [cols[0][level], cols[1][level], cols[2][level]]] = (1.0, c, s)
                tdot[row, [cols[1][level], cols[2][level]]] = (-om * s, om * c)
            if len(states) == 2:   # rate row: Omega T2 on the displacements; its derivative Omega^2 T3 + Omegadot T2
                row = states[1]
                t[row, [cols[1][0], cols[2][0]]] = (-om * s, om * c)
                tdot[row, [cols[1][0], cols[2][0]]] = (-om * om * c - omd * s, -om * om * s + omd * c)
    return t, tdot


def signal_transform(n: int, triplets: Sequence[Sequence[int]], azimuth: float) -> np.ndarray:
    """``T1(psi)`` of an input or output vector of length ``n``: ``u = T1 u_NR`` on each index triplet."""
    t = np.eye(n)
    for trip in triplets:
        if len(trip) != NUM_BLADES or len(set(trip)) != NUM_BLADES or not all(0 <= i < n for i in trip):
            raise ModalError(f"signal triplet {tuple(trip)}: expected {NUM_BLADES} distinct indices in 0..{n - 1}")
        for b, row in enumerate(trip):
            psi_b = azimuth + b * _BLADE_PHASE
            t[row, :] = 0.0
            t[row, list(trip)] = (1.0, np.cos(psi_b), np.sin(psi_b))
    return t


@dataclass(frozen=True)
class MBCResult:
    """Non-rotating matrices at each azimuth (``*_nr``, shape ``(N, ., .)``) and their azimuth average."""

    layout: StateLayout
    azimuths: np.ndarray
    rotor_speed: float
    a_nr: np.ndarray
    a_avg: np.ndarray
    b_nr: np.ndarray | None = None
    b_avg: np.ndarray | None = None
    c_nr: np.ndarray | None = None
    c_avg: np.ndarray | None = None
    d_nr: np.ndarray | None = None
    d_avg: np.ndarray | None = None
    names: tuple[str, ...] = field(default=())

    def azimuth_spread(self) -> float:
        """``max_k |A_NR(psi_k) - A_avg| / max |A_avg|``: zero for an isotropic rotor."""
        scale = max(float(np.max(np.abs(self.a_avg))), np.finfo(float).tiny)
        return float(np.max(np.abs(self.a_nr - self.a_avg[None]))) / scale


def _stack(mats: np.ndarray | Sequence[np.ndarray] | None, n_az: int, what: str) -> np.ndarray | None:
    if mats is None:
        return None
    arr = np.asarray(mats, dtype=float)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[0] != n_az:
        raise ModalError(f"{what}: expected {n_az} matrices (one per azimuth), found array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ModalError(f"{what}: non-finite entries")
    return arr


def _check_schedule(azimuths: np.ndarray) -> None:
    """The azimuths must spread over one revolution: largest circular gap at most 1.5 x 2 pi / N."""
    n = azimuths.size
    if n < 2:
        return
    wrapped = np.sort(np.mod(azimuths, 2.0 * np.pi))
    gaps = np.diff(np.concatenate([wrapped, wrapped[:1] + 2.0 * np.pi]))
    if gaps.max() > 1.5 * 2.0 * np.pi / n or gaps.min() <= 0.0:
        raise ModalError(f"azimuths (deg) {np.round(np.degrees(wrapped), 2).tolist()} are not spread evenly over "
                         f"one revolution (largest gap {np.degrees(gaps.max()):.2f} deg, expected about "
                         f"{360.0 / n:.2f}); azimuth averaging needs an even schedule")


def mbc3(a: np.ndarray | Sequence[np.ndarray], azimuths: Sequence[float] | np.ndarray, rotor_speed: float,
         layout: StateLayout, *, b: np.ndarray | Sequence[np.ndarray] | None = None,
         c: np.ndarray | Sequence[np.ndarray] | None = None, d: np.ndarray | Sequence[np.ndarray] | None = None,
         input_triplets: Sequence[Sequence[int]] = (), output_triplets: Sequence[Sequence[int]] = (),
         rotor_acceleration: float = 0.0, check_schedule: bool = True) -> MBCResult:
    """MBC3 of the linear models ``xdot = A_k x + B_k u, y = C_k x + D_k u`` at blade-1 azimuths ``psi_k``.

    ``a``: ``(N, n, n)`` (or one ``(n, n)`` matrix with one azimuth); ``azimuths``: ``psi_k`` (rad);
    ``rotor_speed``: ``Omega`` (rad/s, > 0 in the direction of increasing azimuth); ``layout``: the state
    layout (which states are blade DOFs of which blade); ``input_triplets`` / ``output_triplets``: index
    triplets (blades 1, 2, 3) of rotating-frame inputs and outputs. Returns the per-azimuth non-rotating
    matrices ``A_NR,k = T_k^-1 (A_k T_k - dT_k/dt)`` (and ``B``, ``C``, ``D``) and their means over azimuth.
    """
    az = np.atleast_1d(np.asarray(azimuths, dtype=float))
    if az.ndim != 1 or az.size == 0 or not np.all(np.isfinite(az)):
        raise ModalError(f"azimuths: expected a non-empty list of finite angles (rad), found {azimuths!r}")
    a_k = _stack(a, az.size, "A")
    assert a_k is not None
    n = layout.n_states
    if a_k.shape[1:] != (n, n):
        raise ModalError(f"A: expected {n} x {n} matrices for the state layout, found {a_k.shape[1:]}")
    if not np.isfinite(rotor_speed):
        raise ModalError(f"rotor speed: expected a finite value (rad/s), found {rotor_speed!r}")
    if check_schedule:
        _check_schedule(az)
    b_k, c_k, d_k = _stack(b, az.size, "B"), _stack(c, az.size, "C"), _stack(d, az.size, "D")
    n_u = b_k.shape[2] if b_k is not None else (d_k.shape[2] if d_k is not None else 0)
    n_y = c_k.shape[1] if c_k is not None else (d_k.shape[1] if d_k is not None else 0)
    _check_io_shapes(n, n_u, n_y, b_k, c_k, d_k)
    a_nr = np.empty_like(a_k)
    b_nr = None if b_k is None else np.empty_like(b_k)
    c_nr = None if c_k is None else np.empty_like(c_k)
    d_nr = None if d_k is None else np.empty_like(d_k)
    for k, psi in enumerate(az):
        t, tdot = state_transform(layout, psi, rotor_speed, rotor_acceleration)
        a_nr[k] = np.linalg.solve(t, a_k[k] @ t - tdot)
        t_u = signal_transform(n_u, input_triplets, psi)
        t_y = signal_transform(n_y, output_triplets, psi)
        if b_k is not None and b_nr is not None:
            b_nr[k] = np.linalg.solve(t, b_k[k] @ t_u)
        if c_k is not None and c_nr is not None:
            c_nr[k] = np.linalg.solve(t_y, c_k[k] @ t)
        if d_k is not None and d_nr is not None:
            d_nr[k] = np.linalg.solve(t_y, d_k[k] @ t_u)

    def mean(x: np.ndarray | None) -> np.ndarray | None:
        return None if x is None else x.mean(axis=0)

    a_avg = a_nr.mean(axis=0)
    return MBCResult(layout=layout, azimuths=az, rotor_speed=float(rotor_speed), a_nr=a_nr, a_avg=a_avg,
                     b_nr=b_nr, b_avg=mean(b_nr), c_nr=c_nr, c_avg=mean(c_nr), d_nr=d_nr, d_avg=mean(d_nr),
                     names=tuple(layout.nonrotating_names()))


def _check_io_shapes(n: int, n_u: int, n_y: int, b: np.ndarray | None, c: np.ndarray | None,
                     d: np.ndarray | None) -> None:
    if b is not None and b.shape[1:] != (n, n_u):
        raise ModalError(f"B: expected {n} x {n_u} matrices, found {b.shape[1:]}")
    if c is not None and c.shape[1:] != (n_y, n):
        raise ModalError(f"C: expected {n_y} x {n} matrices, found {c.shape[1:]}")
    if d is not None and d.shape[1:] != (n_y, n_u):
        raise ModalError(f"D: expected {n_y} x {n_u} matrices, found {d.shape[1:]}")
