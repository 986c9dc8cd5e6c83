"""A derived symbolic model as a numeric model: ``M(q)``, ``f(q, u)`` and accelerations, with a disk cache.

:class:`SymbolicModel` has the interface of ``backends.kane_native.model.KaneModel`` (``mass_matrix``,
``forcing`` over the active DOFs from full 16-vectors ``q16``, ``u16`` in kanewt order), so the two can be
compared state by state. The casadi function is derived once per (method, DOFs, options, source
version) and kept in ``$KANEWT_CACHE/symbolic`` (default ``~/.cache/kanewt/symbolic``); the turbine's
numbers are an input vector (:func:`.constants.constant_values`), so the cache does not depend on them.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from backends.lagrange_symbolic.constants import constant_values
from backends.lagrange_symbolic.dofsets import ordered
from harness.atomicio import atomic_write, folder_lock
from harness.physics.structure import TurbineParameters
from harness.spec.dofs import DOF_NAMES

_SOURCES = ("kinematics.py", "constants.py", "coords.py", "energy.py", "symlib.py", "derive.py",
            "derive_symengine.py", "derive_sympy.py", "codegen.py")


def source_version() -> str:
    """Hash of the modules that determine the derived expressions (invalidates the cache)."""
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    for name in _SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    root = os.environ.get("KANEWT_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "kanewt"
    return base / "symbolic"


def derive_numeric(method: str, dofs: Sequence[str], yaw_spring: bool = True, symengine_cse: bool = False):
    """Derive and build the casadi ``Mf`` function (no cache). Returns ``(NumericModel, Derived)``.
    ``symengine_cse``: the cost-measurement path (one ``symengine.cse``, :func:`.codegen.to_casadi`);
    otherwise :func:`.codegen.direct_casadi`."""
    from backends.lagrange_symbolic.codegen import direct_casadi, reduce, to_casadi
    from backends.lagrange_symbolic.derive import derive

    der = derive(method, dofs, yaw_spring=yaw_spring)
    names = list(constant_values_names())
    if symengine_cse:
        return to_casadi(reduce(der.m, der.f, count_raw=False), der.dofs, names), der
    return direct_casadi(der.m, der.f, der.dofs, names), der


_NAMES: list[str] | None = None


def constant_values_names() -> list[str]:
    """The names of all named constants in the order of the casadi ``p`` input (spec-independent)."""
    global _NAMES
    if _NAMES is None:
        from harness.physics.structure import turbine_parameters
        from harness.spec import default_spec

        _NAMES = list(constant_values(turbine_parameters(default_spec())))
    return list(_NAMES)


_MEMO: dict[tuple, tuple[ca.Function, list[str], dict]] = {}


def load_or_derive(method: str, dofs: Sequence[str], yaw_spring: bool = True,
                   use_cache: bool = True) -> tuple[ca.Function, list[str], dict]:
    """The ``Mf`` casadi function for ``(method, dofs)``, its parameter names and build info; derived
    once per process (memo) and, with ``use_cache``, kept on disk between processes."""
    dofs = ordered(dofs)
    memo_key = (method, dofs, yaw_spring)
    if memo_key in _MEMO:
        return _MEMO[memo_key]
    result = _load_or_derive(method, dofs, yaw_spring, use_cache)
    _MEMO[memo_key] = result
    return result


def _load_or_derive(method: str, dofs: tuple[str, ...], yaw_spring: bool,
                    use_cache: bool) -> tuple[ca.Function, list[str], dict]:
    """With ``use_cache``, one process derives a missing entry while the others asking for it wait for it
    (a lock file per entry) and then load it."""
    if not use_cache:
        return _derive_entry(method, dofs, yaw_spring, None, None)
    key = json.dumps({"m": method, "d": list(dofs), "y": yaw_spring, "v": source_version()}, sort_keys=True)
    tag = hashlib.sha256(key.encode()).hexdigest()[:20]
    folder = cache_dir()
    fpath, mpath = folder / f"{method}_{len(dofs)}_{tag}.casadi", folder / f"{method}_{len(dofs)}_{tag}.json"
    with folder_lock(folder, f".{fpath.stem}.lock"):
        if fpath.is_file() and mpath.is_file():
            try:
                meta = json.loads(mpath.read_text())
                return ca.Function.load(str(fpath)), meta["param_names"], {**meta, "cached": True}
            except (RuntimeError, ValueError, KeyError, OSError):
                pass
        return _derive_entry(method, dofs, yaw_spring, fpath, mpath)


def _derive_entry(method: str, dofs: tuple[str, ...], yaw_spring: bool, fpath: Path | None,
                  mpath: Path | None) -> tuple[ca.Function, list[str], dict]:
    """Derive the function and its build info; save both to ``fpath``/``mpath`` when given."""
    t0 = time.perf_counter()
    nm, der = derive_numeric(method, dofs, yaw_spring)
    meta = {"method": method, "dofs": list(dofs), "yaw_spring": yaw_spring, "param_names": nm.param_names,
            "derive_s": der.derive_s, "build_s": time.perf_counter() - t0,
            "casadi_instructions": nm.n_instructions, "source_version": source_version()}
    if fpath is not None and mpath is not None:
        try:
            tmp = fpath.parent / f".{fpath.name}.{os.getpid()}"
            nm.function.save(str(tmp))
            os.replace(tmp, fpath)
            with atomic_write(mpath) as fh:
                fh.write(json.dumps(meta, indent=1))
        except OSError:
            pass
    return nm.function, nm.param_names, {**meta, "cached": False}


class SymbolicModel:
    """Numeric ``M du/dt = f`` of a symbolic derivation, ``KaneModel``-compatible.

    ``method``: ``lagrange``, ``lagrange_se``, ``kane`` or ``kane_se``; ``pitch`` (rad) is the collective
    blade pitch; ``yaw_spring`` adds ServoDyn's yaw spring-damper. Inactive DOFs take their values from
    the 16-vectors (only Yaw and GeAz matter, see :mod:`.dofsets`)."""

    def __init__(self, params: TurbineParameters, dofs: Sequence[str], method: str = "kane_se",
                 gravity: float | None = None, pitch: float = 0.0, yaw_spring: bool = True,
                 use_cache: bool = True) -> None:
        self.params = params
        self.dofs = list(ordered(dofs))
        self.active = np.array([DOF_NAMES.index(d) for d in self.dofs], dtype=int)
        self.method = method
        self.pitch = float(pitch)
        self.gravity = params.gravity if gravity is None else float(gravity)
        self.function, names, self.info = load_or_derive(method, self.dofs, yaw_spring, use_cache)
        values = constant_values(params, gravity=self.gravity, pitch=self.pitch)
        self.p = np.array([values[k] for k in names])

    def evaluate(self, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m, f = self.function(np.asarray(q, dtype=float), np.asarray(u, dtype=float), self.p)
        return np.array(m), np.array(f).ravel()

    def mass_matrix(self, q: np.ndarray, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        return self.evaluate(q, u)[0]

    def forcing(self, q: np.ndarray, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        return self.evaluate(q, u)[1]

    def accelerations(self, q: np.ndarray, u: np.ndarray, gen_force: np.ndarray | None = None) -> np.ndarray:
        """Full 16-vector du/dt (zero for inactive DOFs); ``gen_force`` adds generalized forces (active)."""
        m, f = self.evaluate(q, u)
        if gen_force is not None:
            f = f + gen_force
        out = np.zeros(len(DOF_NAMES))
        out[self.active] = np.linalg.solve(m, f)
        return out
