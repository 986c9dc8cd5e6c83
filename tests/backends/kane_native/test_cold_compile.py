"""The split first compilation of the fused loop (backends/kane_native/cold_compile.py)."""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from backends.kane_native import cold_compile
from backends.kane_native.compiled_loop import run_chunk
from harness.paths import REPO_ROOT


def test_argument_names_are_run_chunks() -> None:
    """:func:`cold_compile.chunk_args` names the arguments in ``run_chunk``'s order (the groups' signatures are
    read from them by name)."""
    names = list(inspect.signature(run_chunk.py_func).parameters)
    assert list(cold_compile.chunk_args(tuple(range(len(names))))) == names


def test_is_cached_reads_numbas_index(tmp_path: Path) -> None:
    """A cached kernel is found in numba's index by a fresh process before it is loaded; an uncompiled signature
    and an uncompiled kernel are not."""
    (tmp_path / "tiny_kernel.py").write_text(textwrap.dedent("""
        from numba import njit

        @njit(cache=True)
        def twice(x):
            return 2.0 * x
    """))
    probe = textwrap.dedent("""
        import json, sys
        from numba import types
        from backends.kane_native.cold_compile import is_cached
        import tiny_kernel
        before = is_cached(tiny_kernel.twice, (types.float64,))
        if sys.argv[1] == "compile":
            tiny_kernel.twice(1.5)
        print(json.dumps([before, is_cached(tiny_kernel.twice, (types.float64,)),
                          is_cached(tiny_kernel.twice, (types.int64,)), len(tiny_kernel.twice.overloads)]))
    """)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(REPO_ROOT)])}
    env.pop("NUMBA_CACHE_DIR", None)

    def run(mode: str) -> list:
        out = subprocess.run([sys.executable, "-c", probe, mode], env=env, capture_output=True, text=True,
                             check=True, cwd=tmp_path)
        return json.loads(out.stdout.strip().splitlines()[-1])

    assert run("compile") == [False, True, False, 1]     # compiled here: in this process and written to the cache
    assert run("look") == [True, True, False, 0]         # the next process finds it in the index, nothing loaded


_SPLIT_PROBE = textwrap.dedent("""
    import json, sys
    from numba.core import event
    compiled = []

    class Listener(event.Listener):
        def on_start(self, e):
            pass

        def on_end(self, e):
            f = getattr(e.data.get("dispatcher"), "py_func", None)
            if f is not None and f.__module__.startswith("backends."):
                compiled.append(f.__qualname__)

    event.register("numba:compile", Listener())
    from harness.run.inputs import case_inputs
    from harness.run.runner import run_backend
    spec, case = case_inputs(sys.argv[1])
    res = run_backend("kane_native", spec, case.with_sim(tmax=float(sys.argv[2])), quiet=True)
    print(json.dumps({"compiled": compiled, "samples": res.n_samples}))
""")


@pytest.mark.nightly
def test_split_compilation_loads_the_aero_group_from_the_cache(tmp_path: Path) -> None:
    """On an empty numba cache the first run compiles AeroDyn's group in the child process only (this process
    compiles ElastoDyn's group and ``run_chunk``, loading ``_level_aero`` and ``_row`` from the cache: the
    signatures match those ``run_chunk``'s typing asks for); the next process compiles nothing."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"), "PYTHONPATH": str(REPO_ROOT)}

    def run(case: str, tmax: float) -> dict:
        out = subprocess.run([sys.executable, "-c", _SPLIT_PROBE, case, repr(tmax)], env=env, capture_output=True,
                             text=True, check=True, cwd=tmp_path, timeout=1800)
        return json.loads(out.stdout.strip().splitlines()[-1])

    first = run("rated_steady", 1.0)
    assert "run_chunk" in first["compiled"]
    for name in ("kinematics", "assemble", "structural_channels_kin"):
        assert name in first["compiled"]
    for name in ("_level_aero", "_row", "node_motion_kin", "rotor_loads", "bem_kernel", "rotor_prepare"):
        assert name not in first["compiled"]
    assert first["samples"] == 101                   # 1 s at DT_Out = 0.01 s
    second = run("free_decay_parked", 1.0)          # another case, the same compiled signature
    assert second["compiled"] == []
