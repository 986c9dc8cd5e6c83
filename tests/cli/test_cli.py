"""The ``kanewt`` command line: help, cases, backends, simulate, and the exit-code contract
(0 success, 2 bad input with a one-line ``kanewt: error: ...`` message and no traceback)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import types
from collections.abc import Callable
from pathlib import Path

import click
import numpy as np
import pytest

from harness.cli import cli, main
from harness.errors import SimulationError
from harness.results import Result, read_out
from harness.run import registry
from harness.run.registry import Backend, SimOptions
from harness.spec import default_spec, spec_hash
from harness.spec.cases import Case, get_case
from harness.spec.model import TurbineSpec

BUILTINS = ("free_decay_parked", "free_decay_spinning", "rated_steady", "rigid_rated_aero")




# ----------------------------------------------------------------------------------------------- help
def test_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Usage: kanewt")
    for command in ("spec", "cases", "simulate", "backends"):
        assert f"\n  {command} " in out


def test_simulate_help_lists_its_options(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--help"]) == 0
    out = capsys.readouterr().out
    for option in ("--backend", "--case", "--deck", "--out", "--tmax"):
        assert option in out


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("kanewt, version ")


# ---------------------------------------------------------------------------------------------- cases
def test_cases_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["cases", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(BUILTINS)
    rows = {line.split()[0]: line for line in lines}
    assert "no aero" in rows["free_decay_parked"] and " 0.0 rpm" in rows["free_decay_parked"]
    assert "9 ElastoDyn DOF flags on" in rows["free_decay_parked"]
    assert "11.4 m/s" in rows["rated_steady"] and "100.0 s" in rows["rated_steady"]
    assert "0 ElastoDyn DOF flags on" in rows["rigid_rated_aero"] and "10.0 s" in rows["rigid_rated_aero"]


def test_cases_show_prints_every_key(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["cases", "show", "free_decay_spinning"]) == 0
    assert json.loads(capsys.readouterr().out) == get_case("free_decay_spinning").to_dict()


def test_cases_show_unknown(capsys: pytest.CaptureFixture[str],
        one_line_error: Callable[[pytest.CaptureFixture[str]], str]) -> None:
    assert main(["cases", "show", "rated"]) == 2
    assert "unknown case 'rated'" in one_line_error(capsys)


# ------------------------------------------------------------------------------------------- backends
def _rigid_rotor(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
    """Exact kinematics of a rotor held at its initial speed (GenDOF off, ElastoDyn convention):
    Azimuth(t) = Azimuth0 + 6 * RotSpeed[rpm] * t  (deg), RotSpeed constant."""
    if case.dofs["GenDOF"]:
        raise SimulationError("rigid_kinematics: only cases with GenDOF = false")
    t = np.arange(0.0, case.sim.tmax + 0.5 * case.sim.dt_out, case.sim.dt_out)
    if options.progress is not None:
        options.progress(case.sim.tmax, case.sim.tmax)
    azimuth = np.mod(case.initial.Azimuth + 6.0 * case.initial.RotSpeed * t, 360.0)
    return Result(time=t, channels={"Azimuth": azimuth, "RotSpeed": np.full(t.shape, case.initial.RotSpeed)},
                  units={"Azimuth": "(deg)", "RotSpeed": "(rpm)"})


@pytest.fixture
def test_backend(monkeypatch: pytest.MonkeyPatch) -> str:
    """Register a backend package ``kanewt_test_backend`` providing ``rigid_kinematics`` for this test."""
    mod = types.ModuleType("kanewt_test_backend")
    backend = Backend(name="rigid_kinematics", description="rigid rotor at constant speed (test)",
                      simulate=_rigid_rotor, version=lambda: "test-1")
    mod.backends = lambda: [backend]
    monkeypatch.setitem(sys.modules, mod.__name__, mod)
    monkeypatch.setattr(registry, "BACKEND_PACKAGES", (*registry.BACKEND_PACKAGES, mod.__name__))
    return "rigid_kinematics"


def test_unknown_backend_lists_the_available_ones(test_backend: str, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str],
        one_line_error: Callable[[pytest.CaptureFixture[str]], str]) -> None:
    out = tmp_path / "x.out"
    assert main(["simulate", "--backend", "kane_nativ", "--case", "rated_steady", "--out", str(out)]) == 2
    msg = one_line_error(capsys)
    names = sorted(registry.available_backends())
    assert test_backend in names
    assert f"unknown backend 'kane_nativ'; available: {', '.join(names)}" in msg
    assert not out.exists()


def test_backends_command_lists_registered_backends(test_backend: str,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["backends"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    assert [test_backend, "test-1", "rigid"] in [r[:3] for r in rows]


def test_simulate_writes_the_result(test_backend: str, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rigid.out"
    rc = main(["simulate", "--backend", test_backend, "--case", "rigid_rated_aero", "--tmax", "1.0",
               "--out", str(out), "--quiet"])
    assert rc == 0
    assert f"wrote {out}" in capsys.readouterr().out
    res = read_out(out)
    np.testing.assert_allclose(res.time, np.linspace(0.0, 1.0, 101), rtol=0, atol=1e-12)
    # 12.1 rpm = 72.6 deg/s; the .out file keeps 8 significant digits (ES15.7E2).
    np.testing.assert_allclose(res["Azimuth"], 72.6 * res.time, rtol=1e-7, atol=1e-12)
    assert res.metadata["backend"] == test_backend and res.metadata["case"] == "rigid_rated_aero"
    assert res.metadata["spec_hash"] == spec_hash(default_spec())
    assert res.metadata["case_settings"]["sim"]["tmax"] == 1.0


def test_simulation_error_is_a_one_line_exit_2(test_backend: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str],
        one_line_error: Callable[[pytest.CaptureFixture[str]], str]) -> None:
    rc = main(["simulate", "--backend", test_backend, "--case", "rated_steady",
               "--out", str(tmp_path / "x.out")])
    assert rc == 2
    assert "only cases with GenDOF = false" in one_line_error(capsys)


# ------------------------------------------------------------------------------------ exit-code contract
@pytest.mark.parametrize(("argv", "words"), [
    (["simulate", "--case", "rated_steady", "--out", "x.out"], "Missing option '--backend'"),
    (["spec", "show", "--colour"], "--colour"),
    (["spec", "show", "--spec", "/nonexistent/turbine"], "turbine file not found"),
    (["simulate", "--backend", "b", "--out", "x.out"], "give --case NAME_OR_FILE"),
    (["simulate", "--backend", "b", "--case", "nocase.toml", "--out", "x.out"], "case file not found"),
    (["simulate", "--backend", "b", "--case", "rated_steady", "--out", "x.out", "--option", "novalue"],
     "--option expects KEY=VALUE"),
    (["simulate", "--backend", "b", "--case", "rated_steady", "--out", "x.out", "--tmax", "soon"],
     "'soon' is not a valid float"),
    (["nonsense"], "No such command 'nonsense'"),
])
def test_bad_input_exits_2_with_one_line(argv: list[str], words: str,
                                        capsys: pytest.CaptureFixture[str],
        one_line_error: Callable[[pytest.CaptureFixture[str]], str]) -> None:
    assert main(argv) == 2
    assert words in one_line_error(capsys)


def test_a_commands_exit_code_is_returned(capsys: pytest.CaptureFixture[str]) -> None:
    """A command that ends with ctx.exit(1) (a failed comparison, later) must exit 1, not 0."""

    @click.command("fail-gate")
    @click.pass_context
    def fail_gate(ctx: click.Context) -> None:
        click.echo("gate failed")
        ctx.exit(1)

    cli.add_command(fail_gate)
    try:
        assert main(["fail-gate"]) == 1
    finally:
        cli.commands.pop("fail-gate")
    assert capsys.readouterr().out == "gate failed\n"


def test_console_script_bad_input() -> None:
    """The installed ``kanewt`` script in a fresh process: exit code 2, one stderr line, no traceback."""
    exe = shutil.which("kanewt", path=str(Path(sys.executable).parent))
    assert exe is not None, f"no kanewt console script beside {sys.executable}"
    proc = subprocess.run([exe, "simulate", "--backend", "nope", "--case", "rated_steady", "--out", "x.out"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2
    assert proc.stdout == "" and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1
    assert proc.stderr.startswith("kanewt: error: unknown backend 'nope'; available: ")


def test_compare_runs_a_backend_on_the_spec_given(test_backend: str, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str],
        one_line_error: Callable[[pytest.CaptureFixture[str]], str]) -> None:
    """``kanewt compare BACKEND --spec FOLDER`` simulates the turbine of FOLDER (like ``simulate``), not the
    embedded one, and compares it with a reference made for that turbine (here a user reference holding the
    package data under FOLDER's spec hash); the embedded turbine's reference is refused for it."""
    from harness.results.library import store_reference
    from harness.results.reference import load_reference
    from harness.spec.files import read_spec

    folder = tmp_path / "t"
    assert main(["spec", "write", str(folder)]) == 0
    toml = folder / "turbine.toml"
    toml.write_text(toml.read_text().replace("TowerHt = 87.6 ", "TowerHt = 87.7 ", 1))
    monkeypatch.delenv("KANEWT_REFS", raising=False)
    capsys.readouterr()
    assert main(["compare", test_backend, "--case", "rigid_rated_aero", "--spec", str(folder)]) == 2
    assert "is for turbine" in one_line_error(capsys)
    store_reference(load_reference("rigid_rated_aero").window(0.0, 1.0).select(["Azimuth"]),
                    get_case("rigid_rated_aero").to_dict(), "modified", spec_hash(read_spec(folder)), tmp_path / "refs")
    seen: list[str] = []
    original = registry.get_backend(test_backend).simulate

    def recording(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
        seen.append(spec_hash(spec))
        return original(spec, case, options)

    monkeypatch.setattr(registry, "_collect", lambda: ({test_backend: Backend(
        name=test_backend, description="recording", simulate=recording, version=lambda: "test-1")}, {}))
    rc = main(["compare", test_backend, "--case", "rigid_rated_aero", "--spec", str(folder), "--channels",
               "Azimuth", "--tmax", "1.0", "--quiet", "--json", str(tmp_path / "c.json"),
               "--refs", str(tmp_path / "refs")])
    capsys.readouterr()
    assert rc in (0, 1)
    assert len(seen) == 1 and seen[0] != spec_hash(default_spec())
    assert main(["compare", test_backend, "--case", "rigid_rated_aero", "--spec", str(folder), "--write-golden",
                 "--json", str(tmp_path / "d.json")]) == 2
    assert "--write-golden stores the golden metrics of the case's own turbine" in one_line_error(capsys)
