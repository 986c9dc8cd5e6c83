"""The openfast backend: bad executables and failed runs raise one-line KanewtErrors and leave nothing
behind; with a real OpenFAST v5 executable, kanewt's deck reproduces the OpenFAST reference runs."""

from __future__ import annotations

import re
import stat
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from backends.openfast import executable as exe_mod
from backends.openfast.run import fatal_message
from harness.errors import KanewtError, SimulationError
from harness.paths import REPO_ROOT, SHARED_DIR
from harness.results import Result, read_out
from harness.run.registry import SimOptions, get_backend
from harness.spec import default_spec
from harness.spec.cases import Case, get_case

REPO = REPO_ROOT
REFERENCES = SHARED_DIR / "reference" / "openfast"
NRMSE_TOL = 1e-4

BANNER = """ **************************************************************************************************
 OpenFAST

 Copyright (C) 2026 National Renewable Energy Laboratory
 **************************************************************************************************

 OpenFAST-{version}
 Compile Info:
  - Compiler: GCC version 12.2.0
  - Architecture: 64 bit
  - Precision: double
"""
FATAL = (r"\n  Running ElastoDyn.\n\n FAST_InitializeAll:ED_Init:ED_ValidateInput:ValidatePrimaryData:Integration "
         r"method must be 1\n (RK4), 2 (AB4), or 3 (ABM4)\n\n\a OpenFAST encountered an error during module "
         r"initialization.\n  Simulation error level: FATAL ERROR\n\n  Aborting OpenFAST.\n")


def fake_openfast(folder: Path, run: str, version: str = "v5.0.0") -> Path:
    """A shell script that answers ``-v`` like OpenFAST and runs ``run`` (shell code) for a simulation."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "openfast"
    path.write_text(f"#!/bin/sh\ncat <<'EOF'\n{BANNER.format(version=version)}EOF\n"
                    f'if [ "$1" = "-v" ]; then printf "\\n  OpenFAST terminated normally.\\n"; exit 0; fi\n{run}\n')
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


@pytest.fixture
def private_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The temporary folder the backend makes its run folders in (to see that none is left behind)."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def run(case: Case, **extra: object) -> Result:
    return get_backend("openfast").simulate(default_spec(), case, SimOptions(extra=dict(extra)))


SHORT = get_case("rated_steady").with_sim(tmax=0.1)


# ---------------------------------------------------------------------------------------------- bad executables
def test_no_executable_says_how_to_point_kanewt_at_one(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(exe_mod.ENV_VAR, raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(KanewtError) as err:
        run(SHORT)
    msg = str(err.value)
    assert "no OpenFAST executable found" in msg and "\n" not in msg
    assert "--option exe=" in msg and "KANEWT_OPENFAST" in msg and "PATH" in msg
    assert get_backend("openfast").version() == "not found"


def test_missing_explicit_executable_is_named(tmp_path: Path) -> None:
    with pytest.raises(KanewtError, match=r"nowhere/openfast \(from the backend option exe\) is not an executable"):
        run(SHORT, exe=str(tmp_path / "nowhere" / "openfast"))


def test_environment_variable_is_used(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(exe_mod.ENV_VAR, "/bin/true")
    with pytest.raises(KanewtError, match=r"/bin/true is not OpenFAST"):
        run(SHORT)


@pytest.mark.parametrize("program", ["/bin/true", "/bin/echo"])
def test_a_program_that_is_not_openfast_is_refused(program: str, private_tmp: Path) -> None:
    with pytest.raises(KanewtError) as err:
        run(SHORT, exe=program)
    msg = str(err.value)
    assert f"{program} is not OpenFAST" in msg and "OpenFAST-v5" in msg and "\n" not in msg
    assert list(private_tmp.iterdir()) == []


def test_another_major_version_is_refused(tmp_path: Path) -> None:
    fake = fake_openfast(tmp_path / "bin", "exit 0", version="v3.5.3")
    with pytest.raises(KanewtError, match=r"is OpenFAST v3\.5\.3; kanewt writes OpenFAST v5 input files"):
        run(SHORT, exe=str(fake))


def test_identify_reads_version_and_precision(tmp_path: Path) -> None:
    found = exe_mod.identify(fake_openfast(tmp_path / "bin", "exit 0", version="v5.0.0-12-gabcdef"))
    assert (found.version, found.precision, found.compiler) == ("v5.0.0-12-gabcdef", "double", "GCC version 12.2.0")


# ---------------------------------------------------------------------------------------------- failed runs
def test_fatal_error_is_surfaced_in_one_line(tmp_path: Path, private_tmp: Path) -> None:
    fake = fake_openfast(tmp_path / "bin", f"printf '{FATAL}'\nexit 1")
    with pytest.raises(SimulationError) as err:
        run(SHORT, exe=str(fake))
    msg = str(err.value)
    assert msg == ("openfast: OpenFAST failed (exit code 1): FAST_InitializeAll:ED_Init:ED_ValidateInput:"
                   "ValidatePrimaryData:Integration method must be 1 (RK4), 2 (AB4), or 3 (ABM4) "
                   "[OpenFAST encountered an error during module initialization.]")
    assert list(private_tmp.iterdir()) == []


def test_failed_run_in_a_kept_folder_leaves_no_result(tmp_path: Path) -> None:
    fake = fake_openfast(tmp_path / "bin", f"printf '{FATAL}'\nexit 1")
    with pytest.raises(SimulationError):
        run(SHORT, exe=str(fake), run_dir=str(tmp_path / "kept"))
    assert not (tmp_path / "kept").exists()


def test_killed_run(tmp_path: Path, private_tmp: Path) -> None:
    fake = fake_openfast(tmp_path / "bin", "printf '\\r Time: 3 of 100 seconds.'\nkill -9 $$")
    with pytest.raises(SimulationError, match=r"killed by signal SIGKILL .*t = 3 of 100 s\); no result written"):
        run(SHORT, exe=str(fake))
    assert list(private_tmp.iterdir()) == []


def test_normal_end_without_output_file(tmp_path: Path, private_tmp: Path) -> None:
    fake = fake_openfast(tmp_path / "bin", "printf '\\n  OpenFAST terminated normally.\\n'\nexit 0")
    with pytest.raises(SimulationError, match=r"ended without writing kanewt\.out"):
        run(SHORT, exe=str(fake))
    assert list(private_tmp.iterdir()) == []


def _alive(pid: int) -> bool:
    status = Path(f"/proc/{pid}/status")
    try:
        return "\nState:\tZ" not in status.read_text()
    except OSError:
        return False


def test_timeout_stops_the_run_and_its_children(tmp_path: Path, private_tmp: Path) -> None:
    pidfile = tmp_path / "child.pid"
    fake = fake_openfast(tmp_path / "bin", f"sleep 60 &\necho $! > {pidfile}\nwait")
    with pytest.raises(SimulationError, match=r"did not finish within the timeout of 0\.5 s"):
        run(SHORT, exe=str(fake), timeout="0.5")
    assert list(private_tmp.iterdir()) == []
    child = int(pidfile.read_text())
    for _ in range(100):  # SIGTERM to OpenFAST's process group; the orphaned child is reaped by init
        if not _alive(child):
            break
        time.sleep(0.05)
    assert not _alive(child)


def test_unknown_option_and_bad_timeout(tmp_path: Path) -> None:
    with pytest.raises(KanewtError, match="unknown option.*exe, run_dir, timeout"):
        run(SHORT, exee="/bin/true")
    with pytest.raises(KanewtError, match="timeout must be > 0"):
        run(SHORT, exe=str(fake_openfast(tmp_path / "bin", "exit 0")), timeout="-1")


def test_fatal_message_without_the_encountered_line() -> None:
    assert fatal_message(["", "  Running AeroDyn.", " AD_Init: Error reading file x.dat", ""]) == (
        "AD_Init: Error reading file x.dat")
    assert fatal_message([" Time: 1 of 2 seconds.", "segmentation fault"]) == "segmentation fault"
    assert fatal_message([]) == "no output at all"


# ---------------------------------------------------------------------------------------------- live runs
def live_executable() -> Path:
    """The OpenFAST executable of ``$KANEWT_OPENFAST`` or ``openfast`` on PATH (the backend's own lookup); skips
    the test, saying how to point kanewt at one, when there is none."""
    from backends.openfast.executable import find_executable
    from harness.errors import KanewtError

    try:
        return find_executable()
    except KanewtError as exc:
        pytest.skip(str(exc))


def reference(name: str) -> Result:
    path = REFERENCES / name / f"{name}.out"
    if not path.is_file():
        pytest.skip(f"OpenFAST reference {path} not found")
    return read_out(path)


def nrmse_by_channel(result: Result, ref: Result) -> dict[str, float]:
    """RMS(result - reference) / (max - min of the reference) per channel both hold, on the result's times;
    a constant reference channel is scaled by max(1, |value|) instead."""
    n = result.n_samples
    np.testing.assert_allclose(result.time, ref.time[:n], rtol=0, atol=1e-9)
    out = {}
    for name in ref.names:
        if name in result.names:
            r, x = ref[name][:n], result[name]
            span = float(r.max() - r.min()) or max(1.0, float(np.abs(r).max()))
            out[name] = float(np.sqrt(np.mean((x - r) ** 2)) / span)
    return out


def assert_reproduces(case: Case, tmp: Path) -> dict[str, float]:
    exe = live_executable()
    ticks: list[float] = []
    result = get_backend("openfast").simulate(default_spec(), case, SimOptions(
        progress=lambda t, tmax: ticks.append(t), extra={"exe": str(exe), "run_dir": str(tmp / "run")}))
    assert result.time[-1] == pytest.approx(case.sim.tmax) and ticks[-1] == case.sim.tmax
    ref = reference(case.name)
    errors = nrmse_by_channel(result, ref)
    assert set(errors) == set(ref.names)  # every reference channel is in the result
    worst = max(errors, key=errors.get)
    assert errors[worst] <= NRMSE_TOL, f"{worst}: NRMSE {errors[worst]:.3e}"
    meta = result.metadata
    assert meta["openfast_version"].startswith("v5") and meta["openfast_exe"] == str(exe.resolve())
    assert "using OpenFAST" in meta["openfast_header"] and meta["openfast_commit"] != "unknown"
    assert len(meta["deck_sha256"]) == 64 and "kanewt.fst" in meta["deck_files"]
    return errors


def test_live_rated_steady_first_two_seconds(tmp_path: Path) -> None:
    assert_reproduces(get_case("rated_steady").with_sim(tmax=2.0), tmp_path)


def test_live_parked_free_decay_first_two_seconds(tmp_path: Path) -> None:
    """Aerodynamics off, rotor held (GenDOF off), generator off line (VSContrl = 0)."""
    assert_reproduces(get_case("free_decay_parked").with_sim(tmax=2.0), tmp_path)


def test_live_fatal_error(tmp_path: Path, private_tmp: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A deck OpenFAST refuses (ElastoDyn Method 7): OpenFAST's own message, on one line, no result left."""
    exe = live_executable()
    import backends.openfast.run as backend_run

    write = backend_run.write_deck

    def broken_deck(*args: object, **kwargs: object) -> Path:
        fst = write(*args, **kwargs)
        ed = fst.parent / "kanewt_ElastoDyn.dat"
        ed.write_text(re.sub(r"^3(\s+Method\b)", r"7\1", ed.read_text(), flags=re.MULTILINE))
        return fst

    monkeypatch.setattr(backend_run, "write_deck", broken_deck)
    with pytest.raises(SimulationError) as err:
        run(SHORT, exe=str(exe))
    msg = str(err.value)
    assert "ValidatePrimaryData:Integration method must be 1 (RK4), 2 (AB4), or 3 (ABM4)" in msg
    assert "[OpenFAST encountered an error during module initialization.]" in msg and "\n" not in msg
    assert list(private_tmp.iterdir()) == []


@pytest.mark.nightly
@pytest.mark.parametrize("name", ["rated_steady", "free_decay_parked", "free_decay_spinning", "rigid_rated_aero"])
def test_live_full_reference_run(name: str, tmp_path: Path) -> None:
    errors = assert_reproduces(get_case(name), tmp_path)
    assert all(np.isfinite(v) for v in errors.values())

