"""The first compilation of kane_native's fused loop (:func:`~backends.kane_native.compiled_loop.run_chunk`):
split over two processes, and done by one process at a time.

On an empty numba cache (a fresh clone, a new numba, an edited kernel) the first call of ``run_chunk`` compiles
it with every kernel under it: about 80-110 s on one core of a 2-core machine, against about 1 s to load it
from numba's cache afterwards. The kernels under ``run_chunk`` fall into two groups that do not call each
other (:func:`compile_structural`, :func:`aero_signatures`):

* ElastoDyn's: the kinematics, the mass matrix and forcing and their solve (``fast_kinematics``,
  ``fast_assembly``), the stage inputs and the step checks (``compiled_step``), the output channels
  (``compiled_outputs``) and ServoDyn's simple laws and DLL measurements (``compiled_loop``);
* AeroDyn's and InflowWind's: :func:`~backends.kane_native.compiled_loop._level_aero` (node motion, wind at the
  nodes, BEM, load mapping) and the output row :func:`~backends.kane_native.compiled_loop._row`.

:func:`ensure_compiled` compiles the first group in this process and the second in a child process
(``python -m backends.kane_native.cold_compile SIGNATURES``) at the same time, each into numba's cache, and
then ``run_chunk`` itself, whose compilation loads both groups from the cache instead of compiling them again.
The signatures are numba types derived from the run's own arguments and from the compiled kernels' return types
(so they are those ``run_chunk``'s typing asks for); the compiled code is the same as a serial compilation's.
A lock file beside numba's cache makes concurrent first runs (pytest-xdist workers, a nightly matrix, two
terminals) wait for the one that compiles and then load its result. Anything that goes wrong here (no second
process, a signature that does not match) only costs time: ``run_chunk`` compiles what is not cached itself.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numba import types

from backends.kane_native import compiled_loop as loop
from backends.kane_native import compiled_outputs, compiled_step, fast_assembly, fast_kinematics
from harness.atomicio import numba_cache_lock
from harness.physics.aero.rotor_kernel import first_compile_lock
from harness.spec.dofs import NB, NDOF

__all__ = ["aero_signatures", "compile_kinematics", "compile_structural", "ensure_compiled", "is_cached"]

#: The child process that compiles AeroDyn's group gets this long (s) before it is stopped.
CHILD_TIMEOUT_S = 1800.0
#: numba's type of a float64 vector (C order), the type of every ``.copy()`` of a state slice in run_chunk
VEC = types.float64[::1]


def _typeof(value: Any) -> types.Type:
    return loop.run_chunk.typeof_pyval(value)


def is_cached(dispatcher: Any, sig: tuple[types.Type, ...]) -> bool:
    """Whether ``dispatcher`` has ``sig`` compiled in this process or in numba's cache (its index file lists
    the signature for this source and this machine)."""
    if tuple(sig) in dispatcher.overloads:
        return True
    cache = dispatcher._cache
    try:
        key = cache._index_key(tuple(sig), dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except (AttributeError, OSError, EOFError, pickle.UnpicklingError):
        return False


def _compile(dispatcher: Any, sig: tuple[types.Type, ...]) -> types.Type:
    """Compile (or load from the cache) ``dispatcher`` for ``sig``; its return type."""
    dispatcher.compile(tuple(sig))
    return dispatcher.overloads[tuple(sig)].signature.return_type


def chunk_args(args: tuple) -> dict[str, Any]:
    """``run_chunk``'s arguments by name (its signature's order)."""
    names = ("n0", "n1", "n_steps", "every", "dt", "st", "has_aero", "sp", "motion", "wind", "rotor", "ab", "struct",
             "outc", "out_index", "data", "raw", "times", "init")
    return dict(zip(names, args, strict=True))


def compile_kinematics(args: tuple) -> types.Type:
    """Compile the kinematics for ``run_chunk(*args)`` (the level's call); their type (``KinArrays``), which both
    groups need."""
    sc, bl, tw = (_typeof(v) for v in chunk_args(args)["struct"][:3])
    return _compile(fast_kinematics.kinematics, (VEC, VEC, VEC, sc, bl, tw))


def compile_structural(args: tuple, kin: types.Type) -> None:
    """Compile the rest of ElastoDyn's group for ``run_chunk(*args)``, each kernel with the argument types of its
    call sites in ``run_chunk`` and ``_abm4`` (``kin`` the kinematics' type, :func:`compile_kinematics`)."""
    a = chunk_args(args)
    x_s, _, _, servo, servo_next, bf, bm, bf_prev, bm_prev, ext, sstate, yh, _, chan, meas, _ = a["st"]
    sc, bl, tw, kc, active = (_typeof(v) for v in a["struct"])
    f64, i64, t_bf, t_ext = types.float64, types.int64, _typeof(bf), _typeof(ext)
    stage = _compile(compiled_step.stage_inputs, (f64, f64, f64, _typeof(np.empty((2, NB + 3))), t_bf,
                                                  _typeof(bm), _typeof(bf_prev), _typeof(bm_prev), t_ext))
    pitch_s, bf_s, bm_s, ext_s = stage.types
    for p_t, b_t, m_t, e_t in ((VEC, t_bf, _typeof(bm), t_ext), (pitch_s, bf_s, bm_s, ext_s)):
        if p_t != VEC:
            _compile(fast_kinematics.kinematics, (VEC, VEC, p_t, sc, bl, tw))
        mass, fv = _compile(fast_assembly.assemble, (VEC, VEC, kin, sc, bl, tw, kc, b_t, m_t, e_t)).types
        _compile(fast_assembly.solve, (mass, fv, active))
    _compile(compiled_step.check_step, (_typeof(np.empty(2 * NDOF)),))
    outc = a["outc"]
    _compile(compiled_outputs.structural_channels_kin, (VEC, VEC, VEC, VEC, kin, t_bf, _typeof(bm), types.boolean,
                                                        *(_typeof(v) for v in outc[:3]), _typeof(chan)))
    _compile(loop._servo_step, (i64, _typeof(a["sp"]), _typeof(sstate), _typeof(yh), _typeof(servo_next)))
    _compile(loop._dll_measure, (_typeof(x_s), _typeof(servo), _typeof(a["sp"]), _typeof(chan), _typeof(meas)))


def aero_signatures(args: tuple, kin: types.Type) -> list[tuple[str, tuple[types.Type, ...]]]:
    """AeroDyn's group for ``run_chunk(*args)``: ``(kernel name in compiled_loop, argument types)`` of
    ``_level_aero`` and ``_row`` (``kin`` the kinematics' type)."""
    a = chunk_args(args)
    st, f64 = a["st"], types.float64
    bf, bm, servo, chan = st[5], st[6], st[3], st[13]
    t = _typeof
    consts = tuple(t(a[k]) for k in ("motion", "wind", "rotor", "ab"))
    return [("_level_aero", (f64, VEC, VEC, VEC, kin, *consts, t(bf), t(bm))),
            ("_row", (types.int64, f64, t(servo), types.boolean, consts[1], consts[3], t(a["out_index"]), t(chan),
                      t(a["data"]), t(a["raw"]), t(a["times"])))]


def _start_child(jobs: list[tuple[str, tuple[types.Type, ...]]]) -> tuple[subprocess.Popen, Path] | None:
    """The child process compiling ``jobs`` (its signature file is removed by :func:`_finish_child`)."""
    fd, name = tempfile.mkstemp(prefix="kanewt-compile-", suffix=".pkl")
    path = Path(name)
    try:
        with os.fdopen(fd, "wb") as f:
            pickle.dump(jobs, f)
        root = str(Path(loop.__file__).resolve().parents[2])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
        proc = subprocess.Popen([sys.executable, "-m", "backends.kane_native.cold_compile", str(path)], env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except (OSError, pickle.PicklingError, TypeError):
        path.unlink(missing_ok=True)
        return None
    return proc, path


def _finish_child(child: tuple[subprocess.Popen, Path] | None) -> None:
    if child is None:
        return
    proc, path = child
    try:
        proc.wait(timeout=CHILD_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    finally:
        path.unlink(missing_ok=True)


def ensure_compiled(args: tuple, log: Callable[[str], None] | None = None) -> bool:
    """Compile ``run_chunk`` for ``run_chunk(*args)`` unless this process or numba's cache has it (module
    docstring); True when this call compiled it. ``log`` gets one line before a compilation starts."""
    sig = tuple(_typeof(v) for v in args)
    if is_cached(loop.run_chunk, sig):
        return False
    # without a cache folder (or without file locks) concurrent first runs each compile
    with numba_cache_lock(loop.run_chunk, "kanewt-run_chunk.lock"):
        if is_cached(loop.run_chunk, sig):      # another process compiled it while this one waited
            return False
        if log is not None:
            log("kane_native: compiling the fused loop (first run on this numba cache; about a minute on two "
                "cores, cached afterwards)")
        kin = compile_kinematics(args)
        child = _start_child(aero_signatures(args, kin))
        try:
            compile_structural(args, kin)
        finally:
            _finish_child(child)
        loop.run_chunk.compile(sig)
    return True


def main(argv: list[str] | None = None) -> int:
    """``python -m backends.kane_native.cold_compile SIGNATURES``: compile the pickled jobs of
    :func:`aero_signatures` into numba's cache."""
    path = Path((sys.argv[1:] if argv is None else argv)[0])
    with open(path, "rb") as f:
        jobs = pickle.load(f)
    with first_compile_lock():      # not at the same time as an exudyn or reduced run compiling rotor_loads
        for name, sig in jobs:
            _compile(getattr(loop, name), sig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
