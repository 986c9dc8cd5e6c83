r"""Campbell-diagram modes: eigen-analysis of the azimuth-averaged non-rotating model, named by participation.

Frequencies. Each eigenvalue ``lambda = sigma + i omega_d`` of ``A_avg`` with ``omega_d > 0`` (one per
complex-conjugate pair) is a mode with natural frequency ``|lambda| / 2 pi`` (Hz), damped frequency
``omega_d / 2 pi`` (Hz) and damping ratio ``zeta = -sigma / |lambda|``, as OpenFAST's MBC3 post-processing
reports them.

Participation. ``v`` is the right and ``u`` the left eigenvector of ``lambda`` (``u^H A = lambda u^H``); the
participation factor of state ``j`` is ``p_j = conj(u_j) v_j / (u^H v)`` (Perez-Arriaga, Verghese and
Schweppe, IEEE PAS-101, 1982): ``sum_j p_j = 1``, and unlike the eigenvector entries themselves it does not
depend on the units of the states (it is unchanged by any diagonal scaling of ``x``); for a lightly damped
structure it is the share of the modal energy held by each coordinate. A coordinate's participation is
``|p_q| + |p_qdot|``. A blade group's cosine and sine coordinates ``(c, s)`` are recombined into forward- and
backward-whirl coordinates ``F = (c + i s)/sqrt 2``, ``B = (c - i s)/sqrt 2`` (a unitary change of basis, so
``p_F + p_B = p_c + p_s``): with ``omega_d > 0``, ``q_c(t) + i q_s(t) = v_F e^{i omega_d t} + conj(v_B)
e^{-i omega_d t}`` (per sqrt 2), i.e. ``F`` is the part of the cyclic motion whose pattern ``q_b = A cos(psi_b -
theta(t))`` turns with the rotor (``theta`` increasing: forward whirl) and ``B`` the part turning against it.
Equivalently the q-part phase ``phi_s - phi_c`` is near -90 deg for forward and +90 deg for backward whirl
(:attr:`CampbellMode.whirl_phase_deg`). Participations are normalized to sum 1 over the labels
(fixed-frame DOFs by name, blade groups as ``<label> coll``, ``<label> BW``, ``<label> FW``).

Why not the eigenvector magnitudes (OpenFAST's ``MagnitudeModes``, the q-part ``|v_j|`` normalized to its
largest entry, kept here as :attr:`CampbellMode.shape`): the yaw and drivetrain DOFs are in rad and the tower
and blade DOFs in m, and a 2nd tower mode has a small tower-top displacement but a large rotor motion, so on
the NREL 5MW at 6 rpm the magnitudes name the yaw mode (6.14 Hz) and the 2nd tower modes (2.92, 2.95 Hz) as
flap or edge modes, where the participation factors give 0.90 yaw, 0.85 TFA2 and 0.87 TSS2.

Names. Modes and labels are paired by the assignment that maximizes the total participation
(``scipy.optimize.linear_sum_assignment``), so each label names at most one mode whatever the eigenvalue order;
modes beyond the number of labels keep their dominant label with a ``#2``, ``#3`` suffix.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from harness.physics.modal.mbc3 import ModalError, StateLayout

__all__ = ["CampbellMode", "ModeTrack", "identify_modes", "mac", "participation_labels", "track_modes"]

FIXED_DOF_TEXT = {
    "TFA1": "1st tower fore-aft", "TFA2": "2nd tower fore-aft", "TSS1": "1st tower side-to-side",
    "TSS2": "2nd tower side-to-side", "Yaw": "nacelle yaw", "DrTr": "drivetrain torsion",
    "GeAz": "generator azimuth", "RFrl": "rotor furl", "TFrl": "tail furl", "Teet": "hub teeter",
    "PtfmSurge": "platform surge", "PtfmSway": "platform sway", "PtfmHeave": "platform heave",
    "PtfmRoll": "platform roll", "PtfmPitch": "platform pitch", "PtfmYaw": "platform yaw",
}
GROUP_TEXT = {"F1": "1st flap", "E1": "1st edge", "F2": "2nd flap", "P": "blade pitch"}
_WHIRL_TEXT = {"coll": "collective", "BW": "backward whirl", "FW": "forward whirl"}
_IMAG_TOL = 1e-9


@dataclass(frozen=True)
class CampbellMode:
    """One mode of the averaged non-rotating model (frequencies in Hz, damping ratio as a fraction)."""

    name: str
    description: str
    eigenvalue: complex
    natural_frequency_hz: float
    damped_frequency_hz: float
    damping_ratio: float
    participation: dict[str, float]
    shape: dict[str, complex]
    whirl_phase_deg: dict[str, float]

    @property
    def dominant(self) -> str:
        """The label with the largest participation."""
        return max(self.participation, key=self.participation.__getitem__)


def participation_labels(layout: StateLayout) -> list[str]:
    """Labels of the participation vector: fixed coordinates by name, then ``<g> coll/BW/FW`` per blade group."""
    rot = layout.rotating()
    labels = [c.name for i, c in enumerate(layout.coordinates) if i not in rot]
    for g in layout.blade_groups:
        labels += [f"{g.label} {w}" for w in ("coll", "BW", "FW")]
    return labels


def _describe(label: str) -> str:
    if label in FIXED_DOF_TEXT:
        return FIXED_DOF_TEXT[label]
    group, _, whirl = label.partition(" ")
    if whirl in _WHIRL_TEXT:
        return f"{GROUP_TEXT.get(group, group)} {_WHIRL_TEXT[whirl]}"
    return label


def _participation(v: np.ndarray, w: np.ndarray, layout: StateLayout) -> np.ndarray:
    """Label participation of a mode from ``v`` (right) and ``w = conj(u) / (u^H v)`` (so ``p = w * v``)."""
    rot = layout.rotating()
    out = [sum(abs(w[s] * v[s]) for s in c.states) for i, c in enumerate(layout.coordinates) if i not in rot]
    for g in layout.blade_groups:
        coll, cos_, sin_ = (layout.coordinates[m].states for m in g.members)
        out.append(sum(abs(w[s] * v[s]) for s in coll))
        bw = fw = 0.0
        for sc, ss in zip(cos_, sin_, strict=True):
            fw += abs((w[sc] - 1j * w[ss]) * (v[sc] + 1j * v[ss])) / 2.0
            bw += abs((w[sc] + 1j * w[ss]) * (v[sc] - 1j * v[ss])) / 2.0
        out += [bw, fw]
    p = np.asarray(out, dtype=float)
    total = p.sum()
    return p / total if total > 0 else p


def _shape(v: np.ndarray, layout: StateLayout) -> tuple[dict[str, complex], dict[str, float]]:
    """q-part eigenvector over the NR coordinates (largest entry 1, real) and the cos/sin phase per group."""
    names = layout.nonrotating_names()
    q = np.array([v[c.states[0]] for c in layout.coordinates])
    k = int(np.argmax(np.abs(q)))
    q = q / q[k] if abs(q[k]) > 0 else q
    phase = {}
    for g in layout.blade_groups:
        vc, vs = q[g.members[1]], q[g.members[2]]
        phase[g.label] = float(np.degrees(np.angle(vs * np.conj(vc)))) if abs(vc) * abs(vs) > 0 else float("nan")
    return {nm: complex(x) for nm, x in zip(names, q, strict=True)}, phase


def _assign_names(p: np.ndarray, labels: Sequence[str]) -> list[str]:
    """Unique names by the participation-maximizing assignment; extra modes get ``<dominant> #k``."""
    names: list[str | None] = [None] * p.shape[0]
    rows, cols = linear_sum_assignment(-p)
    for r, c in zip(rows, cols, strict=True):
        names[r] = labels[c]
    count = Counter(n for n in names if n is not None)
    for r in range(p.shape[0]):
        if names[r] is None:
            base = labels[int(np.argmax(p[r]))]
            count[base] += 1
            names[r] = f"{base} #{count[base]}"
    return [str(n) for n in names]


def identify_modes(a: np.ndarray, layout: StateLayout, *, keep_real: bool = False,
                   unique_names: bool = True) -> list[CampbellMode]:
    """Modes of the (averaged, non-rotating) state matrix ``a`` over ``layout``, sorted by natural frequency.

    ``keep_real``: also return non-oscillating modes (real eigenvalues, damped frequency 0; a zero eigenvalue
    gets damping ratio 0). ``unique_names``: name modes by the one-to-one assignment (see the module docstring)
    instead of each mode's dominant label.
    """
    a = np.asarray(a, dtype=float)
    if a.shape != (layout.n_states, layout.n_states):
        raise ModalError(f"A: expected {layout.n_states} x {layout.n_states} for the layout, found {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ModalError("A: non-finite entries")
    lam, left, right = scipy.linalg.eig(a, left=True, right=True)
    scale = np.maximum(np.abs(lam), 1e-300)
    keep = np.flatnonzero(lam.imag > _IMAG_TOL * scale)
    if keep_real:
        keep = np.concatenate([keep, np.flatnonzero(np.abs(lam.imag) <= _IMAG_TOL * scale)])
    labels = participation_labels(layout)
    parts, shapes = [], []
    for k in keep:
        v, u = right[:, k], left[:, k]
        denom = np.vdot(u, v)
        if abs(denom) < 1e-12 * np.linalg.norm(u) * np.linalg.norm(v):   # defective (e.g. rigid azimuth)
            w = np.conj(v) / max(np.vdot(v, v).real, 1e-300)
        else:
            w = np.conj(u) / denom
        parts.append(_participation(v, w, layout))
        shapes.append(_shape(v, layout))
    p = np.array(parts).reshape(len(keep), len(labels))
    names = _assign_names(p, labels) if unique_names else [labels[int(np.argmax(r))] for r in p]
    modes = []
    for i, k in enumerate(keep):
        lk = complex(lam[k])
        wn = abs(lk)
        modes.append(CampbellMode(
            name=names[i], description=_describe(names[i].split(" #")[0]), eigenvalue=lk,
            natural_frequency_hz=wn / (2 * np.pi), damped_frequency_hz=abs(lk.imag) / (2 * np.pi),
            damping_ratio=-lk.real / wn if wn > 0 else 0.0,
            participation={lab: float(x) for lab, x in zip(labels, p[i], strict=True)},
            shape=shapes[i][0], whirl_phase_deg=shapes[i][1]))
    modes.sort(key=lambda m: m.natural_frequency_hz)
    return modes


def mac(p: dict[str, float], q: dict[str, float]) -> float:
    """Modal assurance criterion ``(p.q)^2 / ((p.p)(q.q))`` of two participation vectors (labels as keys)."""
    keys = sorted(set(p) | set(q))
    x = np.array([p.get(k, 0.0) for k in keys])
    y = np.array([q.get(k, 0.0) for k in keys])
    den = float(x @ x) * float(y @ y)
    return float((x @ y) ** 2 / den) if den > 0 else 0.0


@dataclass
class ModeTrack:
    """One mode followed over rotor speed; ``nan`` where it was not found."""

    name: str
    description: str
    rotor_speed_rpm: np.ndarray
    natural_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    names: list[str | None]


def track_modes(rotor_speeds_rpm: Sequence[float], mode_sets: Sequence[Sequence[CampbellMode]], *,
                min_mac: float = 0.5) -> list[ModeTrack]:
    """Follow modes from one rotor speed to the next for a Campbell diagram.

    Consecutive sets are matched by the assignment maximizing the MAC of their participation vectors
    (:func:`mac`; each track compares with its last found mode); a pair with MAC below ``min_mac`` is not
    linked and the mode starts a new track. A track is named by the name it carries most often.
    """
    speeds = np.asarray(rotor_speeds_rpm, dtype=float)
    if speeds.ndim != 1 or speeds.size != len(mode_sets) or speeds.size == 0:
        raise ModalError(f"track_modes: expected one mode set per rotor speed, found {speeds.size} speeds and "
                         f"{len(mode_sets)} sets")
    n = speeds.size
    tracks: list[list[CampbellMode | None]] = [[m] + [None] * (n - 1) for m in mode_sets[0]]
    last: list[CampbellMode] = list(mode_sets[0])
    for i in range(1, n):
        new = list(mode_sets[i])
        matched: set[int] = set()
        if last and new:
            sim = np.array([[mac(t.participation, m.participation) for m in new] for t in last])
            rows, cols = linear_sum_assignment(-sim)
            for r, c in zip(rows, cols, strict=True):
                if sim[r, c] >= min_mac:
                    tracks[r][i] = new[c]
                    last[r] = new[c]
                    matched.add(c)
        for c, m in enumerate(new):
            if c not in matched:
                tracks.append([None] * i + [m] + [None] * (n - 1 - i))
                last.append(m)
    return [_make_track(speeds, t) for t in tracks]


def _make_track(speeds: np.ndarray, modes: list[CampbellMode | None]) -> ModeTrack:
    found = [m for m in modes if m is not None]
    name = Counter(m.name for m in found).most_common(1)[0][0]
    nan = float("nan")
    return ModeTrack(name=name, description=_describe(name.split(" #")[0]), rotor_speed_rpm=speeds.copy(),
                     natural_frequency_hz=np.array([m.natural_frequency_hz if m else nan for m in modes]),
                     damping_ratio=np.array([m.damping_ratio if m else nan for m in modes]),
                     names=[m.name if m else None for m in modes])
