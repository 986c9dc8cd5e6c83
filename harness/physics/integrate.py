"""Time integration: ElastoDyn's ABM4 predictor-corrector with an RK4 start, and an adaptive integrator.

ABM4 (ElastoDyn.f90:9766, ``ED_ABM4``), with ``f_n = f(t_n, x_n)`` evaluated at the corrected state:

    predictor  x_p     = x_n + h/24 (55 f_n - 59 f_{n-1} + 37 f_{n-2} - 9 f_{n-3})
    corrector  x_{n+1} = x_n + h/24 (9 f(t_{n+1}, x_p) + 19 f_n - 5 f_{n-1} + f_{n-2})

and the first three steps (n = 0, 1, 2) are classical RK4 (ED_RK4), as in ElastoDyn's ``IF (n <= 2)``.
Each ABM4 step costs two right-hand-side evaluations. :class:`RK4` steps with RK4 throughout (ElastoDyn
``Method = 1``). Both steppers take ``step(n, t, x, f_n, rhs)``; :func:`integrate_fixed_step` drives either
over a whole record when nothing else happens between the steps but an ``after_step`` update.

The adaptive integrator is scipy's DOP853 (8th order Dormand-Prince) with tight tolerances, used for the
convergence and energy checks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

Rhs = Callable[[float, np.ndarray], np.ndarray]


def rk4_step(rhs: Rhs, t: float, x: np.ndarray, h: float, f0: np.ndarray | None = None) -> np.ndarray:
    """One classical RK4 step of size ``h`` from ``(t, x)``; ``f0 = rhs(t, x)`` if the caller has it."""
    k1 = rhs(t, x) if f0 is None else f0
    k2 = rhs(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = rhs(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = rhs(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


class ABM4:
    """Stateful ABM4 stepper. ``step(n, t, x, f_n, rhs)`` returns ``x_{n+1}``; ``f_n = rhs(t, x)`` is
    supplied by the caller (who also uses it for outputs at ``t_n``), exactly as ElastoDyn re-evaluates it.
    ``rhs`` may change from step to step (inputs extrapolated over the step, as OpenFAST's glue code does)."""

    def __init__(self, h: float) -> None:
        self.h = h
        self.hist: list[np.ndarray] = []   # f_n, f_{n-1}, f_{n-2}, f_{n-3}

    def step(self, n: int, t: float, x: np.ndarray, f_n: np.ndarray, rhs: Rhs) -> np.ndarray:
        h = self.h
        self.hist.insert(0, f_n)
        del self.hist[4:]
        if n <= 2:
            return rk4_step(rhs, t, x, h, f0=f_n)
        f0, f1, f2, f3 = self.hist
        xp = x + (h / 24.0) * (55.0 * f0 - 59.0 * f1 + 37.0 * f2 - 9.0 * f3)
        fp = rhs(t + h, xp)
        return x + (h / 24.0) * (9.0 * fp + 19.0 * f0 - 5.0 * f1 + f2)


class RK4:
    """Classical RK4 at every step, with the interface of :class:`ABM4` (``f_n`` is the first stage)."""

    def __init__(self, h: float) -> None:
        self.h = h

    def step(self, n: int, t: float, x: np.ndarray, f_n: np.ndarray, rhs: Rhs) -> np.ndarray:
        return rk4_step(rhs, t, x, self.h, f0=f_n)


#: The fixed-step integrators by name (ElastoDyn's ``Method`` 3 and 1).
STEPPERS: dict[str, type[ABM4] | type[RK4]] = {"abm4": ABM4, "rk4": RK4}


def integrate_fixed_step(rhs: Rhs, x0: np.ndarray, dt: float, n_steps: int, every: int, method: str = "abm4",
                         after_step: Callable[[np.ndarray], np.ndarray] | None = None,
                         progress: Callable[[float, float], None] | None = None) -> np.ndarray:
    """The states at steps 0, every, 2 every, ... (rows) of ``n_steps`` steps of size ``dt`` from ``x0``
    with the stepper ``method`` (:data:`STEPPERS`); ``after_step(x)`` returns the state to continue from
    after each step (it may change ``x`` in place; e.g. ElastoDyn's azimuth wrap); ``progress(t, tmax)`` is
    called at every kept state."""
    if method not in STEPPERS:
        raise ValueError(f"unknown integrator {method!r}; known: {', '.join(STEPPERS)}")
    stepper = STEPPERS[method](dt)
    x = np.array(x0, dtype=float)
    out = [x.copy()]
    tmax = n_steps * dt
    for n in range(n_steps):
        t = n * dt
        x = stepper.step(n, t, x, rhs(t, x), rhs)
        if after_step is not None:
            x = after_step(x)
        if (n + 1) % every == 0:
            out.append(x.copy())
            if progress is not None:
                progress((n + 1) * dt, tmax)
    return np.array(out)


def first_nonfinite_channel(x: np.ndarray, dofs: Sequence[str]) -> str | None:
    """The channel name (``Q_<DOF>`` or ``QD_<DOF>``) of the first non-finite entry of a state
    ``x = (q, u)`` over ``dofs``, or None when every entry is finite."""
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size == 0:
        return None
    n = len(dofs)
    return ("Q_" if bad[0] < n else "QD_") + dofs[int(bad[0]) % n]


def integrate_adaptive(rhs: Rhs, x0: np.ndarray, t_eval: np.ndarray, rtol: float = 1e-10,
                       atol: float = 1e-12, max_step: float = np.inf) -> np.ndarray:
    """DOP853 solution at ``t_eval`` (rows = times)."""
    sol = solve_ivp(rhs, (float(t_eval[0]), float(t_eval[-1])), x0, method="DOP853", t_eval=t_eval, rtol=rtol,
                    atol=atol, max_step=max_step)
    if not sol.success:
        raise RuntimeError(f"adaptive integration failed: {sol.message}")
    return sol.y.T
