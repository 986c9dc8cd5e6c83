r"""Numerical Floquet analysis of a periodic linear system ``xdot = A(t) x``, ``A(t + T) = A(t)``.

The monodromy matrix ``Phi(T)`` solves ``dPhi/dt = A(t) Phi``, ``Phi(t0) = I`` over one period (here with
``scipy.integrate.solve_ivp``, DOP853). Its eigenvalues are the characteristic multipliers ``rho_k``; the
Floquet exponents ``lambda_k = ln(rho_k) / T`` are defined modulo ``2 pi i / T`` (the principal logarithm is
returned, ``|Im lambda| <= pi / T``). For a rotor with ``T = 2 pi / Omega`` the exponents are defined modulo
``i Omega``; MBC3 of an isotropic rotor gives one representative of each class exactly (Bir 2008, sec. 4), so
``exp(lambda_MBC T)`` equals a multiplier. This is the independent check of :mod:`.mbc3`.

:func:`periodic_interpolant` turns matrices sampled at ``N`` azimuths (e.g. the ``A`` of OpenFAST's ``.lin``
files) into a trigonometric polynomial ``A(psi)`` so the sampled system can be Floquet-analysed too.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment

from harness.physics.modal.mbc3 import ModalError

__all__ = ["FloquetResult", "floquet", "match_exponents", "monodromy", "periodic_interpolant", "rotor_floquet"]


@dataclass(frozen=True)
class FloquetResult:
    """Monodromy matrix, characteristic multipliers and principal Floquet exponents (1/s) of period ``period``."""

    period: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    exponents: np.ndarray


def monodromy(a_of_t: Callable[[float], np.ndarray], period: float, *, t0: float = 0.0, rtol: float = 1e-11,
              atol: float = 1e-13) -> np.ndarray:
    """``Phi(t0 + T)`` of ``dPhi/dt = A(t) Phi``, ``Phi(t0) = I`` (DOP853 with tolerances ``rtol``, ``atol``)."""
    if not (np.isfinite(period) and period > 0):
        raise ModalError(f"Floquet period: expected a positive time (s), found {period!r}")
    a0 = np.asarray(a_of_t(t0), dtype=float)
    if a0.ndim != 2 or a0.shape[0] != a0.shape[1]:
        raise ModalError(f"A(t): expected a square matrix, found shape {a0.shape}")
    n = a0.shape[0]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        return (np.asarray(a_of_t(t), dtype=float) @ y.reshape(n, n)).ravel()

    sol = solve_ivp(rhs, (t0, t0 + period), np.eye(n).ravel(), method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise ModalError(f"monodromy integration failed: {sol.message}")
    return sol.y[:, -1].reshape(n, n)


def floquet(a_of_t: Callable[[float], np.ndarray], period: float, **kwargs: float) -> FloquetResult:
    """Floquet analysis of ``A(t)`` with period ``period`` (s); ``kwargs`` go to :func:`monodromy`."""
    phi = monodromy(a_of_t, period, **kwargs)
    rho = np.linalg.eigvals(phi)
    return FloquetResult(period=period, monodromy=phi, multipliers=rho, exponents=np.log(rho.astype(complex)) / period)


def rotor_floquet(a_of_azimuth: Callable[[float], np.ndarray], rotor_speed: float, azimuth0: float = 0.0,
                  **kwargs: float) -> FloquetResult:
    """Floquet analysis of ``A(psi)`` of a rotor turning at constant ``rotor_speed`` (rad/s), ``T = 2 pi / Omega``."""
    if not (np.isfinite(rotor_speed) and rotor_speed > 0):
        raise ModalError(f"rotor speed: expected a positive value (rad/s), found {rotor_speed!r}")
    return floquet(lambda t: a_of_azimuth(azimuth0 + rotor_speed * t), 2.0 * np.pi / rotor_speed, **kwargs)


def match_exponents(eigenvalues: Sequence[complex] | np.ndarray, exponents: Sequence[complex] | np.ndarray,
                    period: float) -> tuple[np.ndarray, np.ndarray]:
    """Pair eigenvalues with Floquet exponents modulo ``2 pi i / T``; return the pairing and the differences.

    The difference of a pair is ``lambda - mu`` with its imaginary part wrapped to ``(-pi/T, pi/T]``; pairs are
    the assignment minimizing the total ``|difference|``. Returns ``(order, diff)`` with ``exponents[order[k]]``
    paired with ``eigenvalues[k]``.
    """
    lam = np.asarray(eigenvalues, dtype=complex)
    mu = np.asarray(exponents, dtype=complex)
    if lam.shape != mu.shape or lam.ndim != 1:
        raise ModalError(f"match_exponents: expected two equal-length lists, found {lam.shape} and {mu.shape}")
    w = 2.0 * np.pi / period
    d = lam[:, None] - mu[None, :]
    d = d.real + 1j * ((d.imag + w / 2) % w - w / 2)
    rows, cols = linear_sum_assignment(np.abs(d))
    order = np.empty(lam.size, dtype=int)
    order[rows] = cols
    return order, d[rows, cols]


def periodic_interpolant(azimuths: Sequence[float] | np.ndarray, mats: np.ndarray,
                         harmonics: int | None = None) -> Callable[[float], np.ndarray]:
    """Least-squares trigonometric fit ``A(psi) = A_0 + sum_h (A_ch cos h psi + A_sh sin h psi)`` of samples.

    ``mats``: ``(N, n, m)`` matrices at ``azimuths`` (rad); ``harmonics`` defaults to ``(N - 1) // 2`` (then the
    fit interpolates the samples when they are evenly spaced).
    """
    psi = np.asarray(azimuths, dtype=float)
    arr = np.asarray(mats, dtype=float)
    if arr.ndim != 3 or arr.shape[0] != psi.size:
        raise ModalError(f"periodic_interpolant: expected {psi.size} matrices, found array of shape {arr.shape}")
    h_max = (psi.size - 1) // 2 if harmonics is None else int(harmonics)
    if not 0 <= h_max <= (psi.size - 1) // 2:
        raise ModalError(f"periodic_interpolant: {harmonics} harmonics need at least {2 * h_max + 1} azimuths")

    def basis(p: np.ndarray) -> np.ndarray:
        h = np.arange(1, h_max + 1)
        return np.column_stack([np.ones_like(p), np.cos(np.outer(p, h)), np.sin(np.outer(p, h))])

    coef, *_ = np.linalg.lstsq(basis(psi), arr.reshape(psi.size, -1), rcond=None)
    shape = arr.shape[1:]

    def a_of_psi(p: float) -> np.ndarray:
        return (basis(np.array([p])) @ coef).reshape(shape)

    return a_of_psi
