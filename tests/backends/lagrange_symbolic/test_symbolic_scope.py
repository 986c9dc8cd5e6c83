"""The symbolic backends' declared scope (:class:`harness.run.capabilities.SimulationScope`): they simulate the
structure only, so aerodynamic cases and controller-DLL cases are refused before any derivation, with the
reason, as "unsupported" runs (``UnsupportedCaseError``: a CaseError, exit 2 in the CLI), and the registry says
so; backends without a declared scope run every case.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.cli import main
from harness.errors import CaseError, UnsupportedCaseError
from harness.run.capabilities import SimulationScope
from harness.run.registry import get_backend
from harness.run.runner import run_backend
from harness.run.store import classify_exception
from harness.spec import default_spec
from harness.spec.cases import get_case, read_case

SYMBOLIC = ("lagrange_symbolic", "kane_symbolic")


def _dll_case_without_aero(folder: Path) -> Path:
    """A structural case (aerodynamics off) whose ServoDyn calls a DLL (never loaded: refused first)."""
    (folder / "lib.so").write_bytes(b"")
    (folder / "ctrl.in").write_text("unused\n")
    path = folder / "dll_struct.toml"
    path.write_text('name = "dll_struct"\n[aero]\nenabled = false\n[control]\nVSContrl = 5\nPCMode = 5\n'
                    'dll = "lib.so"\ndll_input = "ctrl.in"\n[sim]\ntmax = 0.05\ndt = 0.005\ndt_out = 0.005\n')
    return path


@pytest.mark.parametrize("name", SYMBOLIC)
def test_symbolic_backends_declare_structure_only(name: str, tmp_path: Path) -> None:
    """Both reasons are declared; an aero case and a DLL case without aero are refused naming them and classified
    as unsupported; a structural case without a DLL is inside the scope."""
    scope = get_backend(name).scope
    assert isinstance(scope, SimulationScope)
    assert "structure only" in (scope.no_aerodynamics or "")
    assert "constant blade pitch" in (scope.no_controller_dll or "")
    spec = default_spec()
    with pytest.raises(UnsupportedCaseError, match=f"{name}: case 'rated_steady' has aerodynamics on; .*structure only"
                       ) as err:
        run_backend(name, spec, get_case("rated_steady").with_sim(tmax=0.1))
    assert isinstance(err.value, CaseError) and classify_exception(err.value)[0] == "unsupported"
    dll = read_case(_dll_case_without_aero(tmp_path))
    with pytest.raises(UnsupportedCaseError, match=r"calls a controller DLL \(VSContrl = 5, PCMode = 5\); .*constant"):
        run_backend(name, spec, dll)
    assert scope.refusal(get_case("free_decay_parked")) is None


def test_backends_without_a_scope_run_every_case() -> None:
    """kane_native and reduced declare no scope (reduced refuses a DLL case only for its pitch source, which an
    option can supply: backends/reduced/pitch.py)."""
    assert get_backend("kane_native").scope is None and get_backend("reduced").scope is None


def test_cli_refusal_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``kanewt simulate --backend kane_symbolic --case rated_steady``: exit 2, one line naming the reason, no
    output file."""
    out = tmp_path / "x.out"
    code = main(["simulate", "--backend", "kane_symbolic", "--case", "rated_steady", "--out", str(out), "--quiet"])
    assert code == 2 and not out.exists()
    err = capsys.readouterr().err
    assert "aerodynamics on" in err and "Traceback" not in err
