"""``kanewt reference make`` and ``list``, and ``compare``/``modes`` with references made on demand.

Bad input (no folder, no executable, a program that is not OpenFAST, OpenFAST's fatal error) exits 2 with one
line and leaves no reference behind; with a real OpenFAST v5 executable (skipped, saying so, without one), a case
file that ships no reference gets one and ``kanewt compare kane_native`` then verifies it.
"""

from __future__ import annotations

import json
import stat
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.results.library import REFS_ENV, find_reference, load_reference, store_reference
from harness.results.reference import load_reference as load_package_reference
from harness.run.registry import get_backend
from harness.spec import default_spec, spec_hash
from harness.spec.cases import get_case, read_case

EXE_ENV = "KANEWT_OPENFAST"
CASE_TOML = """name = "{name}"
[wind]
speed = 10.0
[initial]
RotSpeed = 11.0
[sim]
tmax = {tmax}
dt = {dt}
dt_out = {dt_out}
"""


@pytest.fixture(autouse=True)
def _no_env_refs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(REFS_ENV, raising=False)


def case_file(folder: Path, name: str = "rated_10ms_short", tmax: float = 1.0, dt: float = 0.005,
              dt_out: float = 0.01) -> Path:
    """A case file that ships no reference (its name is none of the package's or shared cases)."""
    path = folder / f"{name}.toml"
    path.write_text(CASE_TOML.format(name=name, tmax=tmax, dt=dt, dt_out=dt_out))
    return path


def one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("kanewt: error: "), err
    return lines[0]


def live_executable() -> Path:
    """The OpenFAST executable of ``$KANEWT_OPENFAST`` or ``openfast`` on PATH (the backend's own lookup); skips
    the test, saying how to point kanewt at one, when there is none."""
    from backends.openfast.executable import find_executable
    from harness.errors import KanewtError

    try:
        return find_executable()
    except KanewtError as exc:
        pytest.skip(str(exc))


# ------------------------------------------------------------------------------------------------ bad input
def test_make_without_a_reference_folder_names_both_ways(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reference", "make", "--case", str(case_file(tmp_path))]) == 2
    msg = one_line_error(capsys)
    assert "--refs DIR" in msg and REFS_ENV in msg


def test_make_without_an_executable_says_how_to_point_kanewt_at_one(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv(EXE_ENV, raising=False)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    refs = tmp_path / "refs"
    assert main(["reference", "make", "--case", str(case_file(tmp_path)), "--refs", str(refs)]) == 2
    msg = one_line_error(capsys)
    assert "no OpenFAST executable found" in msg
    assert "--option exe=" in msg and EXE_ENV in msg and "PATH" in msg
    assert not refs.exists()


@pytest.mark.parametrize("program", ["/bin/true", "/bin/echo"])
def test_make_with_a_program_that_is_not_openfast(program: str, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    refs = tmp_path / "refs"
    code = main(["reference", "make", "--case", str(case_file(tmp_path)), "--out", str(refs), "--option",
                 f"exe={program}"])
    assert code == 2
    assert f"{program} is not OpenFAST" in one_line_error(capsys)
    assert not refs.exists()


def test_make_with_openfast_failing_stores_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A program that answers ``-v`` as OpenFAST v5 does and then fails as OpenFAST does on a fatal error."""
    fake = tmp_path / "bin" / "openfast"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\nprintf '\\n OpenFAST-v5.0.0\\n  - Precision: double\\n'\n"
                    "[ \"$1\" = \"-v\" ] && exit 0\n"
                    "printf '\\n FAST_Solution:SrvD_UpdateStates:HSS_Spd is negative.\\n\\n"
                    " OpenFAST encountered an error at simulation time 0.8 of 5 seconds.\\n"
                    "  Simulation error level: FATAL ERROR\\n'\nexit 1\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    refs = tmp_path / "refs"
    assert main(["reference", "make", "--case", str(case_file(tmp_path)), "--refs", str(refs), "--option",
                 f"exe={fake}", "--quiet"]) == 2
    assert one_line_error(capsys) == (
        "kanewt: error: openfast: OpenFAST failed (exit code 1): FAST_Solution:SrvD_UpdateStates:HSS_Spd is "
        "negative. [OpenFAST encountered an error at simulation time 0.8 of 5 seconds.]")
    assert not refs.exists()


def test_compare_without_a_reference_says_how_to_make_one(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    path = case_file(tmp_path)
    assert main(["compare", "kane_native", "--case", str(path), "--refs", str(tmp_path / "refs")]) == 2
    msg = one_line_error(capsys)
    assert "no OpenFAST reference for case 'rated_10ms_short'" in msg
    assert "kanewt reference make --case rated_10ms_short --refs DIR" in msg and REFS_ENV in msg


def test_a_replaced_reference_is_the_new_one(tmp_path: Path) -> None:
    """Storing again for the same case and turbine replaces the data and the provenance together."""
    case = get_case("free_decay_parked").to_dict()
    first = load_package_reference("free_decay_parked").window(0.0, 1.0).select(["TTDspFA"])
    second = load_package_reference("free_decay_parked").window(0.0, 2.0).select(["TTDspFA"])
    store_reference(first, case, "NREL 5MW", spec_hash(default_spec()), tmp_path, {"openfast_version": "v5.0.0"})
    store_reference(second, case, "NREL 5MW", spec_hash(default_spec()), tmp_path, {"openfast_version": "v5.0.1"})
    entry = find_reference("free_decay_parked", default_spec(), case, tmp_path)
    assert entry.provenance["openfast_version"] == "v5.0.1"
    assert entry.load().time[-1] == pytest.approx(2.0, abs=1e-9)


# ---------------------------------------------------------------------------------------------- live runs
def test_live_make_then_compare_a_case_file_without_a_reference(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    exe = live_executable()
    monkeypatch.setenv(EXE_ENV, str(exe))
    monkeypatch.chdir(tmp_path)
    path = case_file(tmp_path)
    refs = tmp_path / "refs"
    assert main(["reference", "make", "--case", str(path), "--refs", str(refs), "--quiet"]) == 0
    out = capsys.readouterr().out
    folder = refs / "rated_10ms_short" / spec_hash(default_spec())
    assert f"stored the reference in {folder}" in out
    assert {p.name for p in folder.iterdir()} == {"rated_10ms_short.out.gz", "case.json", "reference.json"}
    meta = json.loads((folder / "reference.json").read_text())
    assert meta["openfast_version"].startswith("v5") and meta["openfast_commit"] not in ("", "unknown")
    assert meta["openfast_exe"] == str(exe.resolve()) and len(meta["deck_sha256"]) == 64
    assert meta["spec_hash"] == spec_hash(default_spec()) and meta["spec_name"] == default_spec().name
    assert meta["kanewt_version"] and meta["created"] and meta["case_source"] == str(path.resolve())
    assert json.loads((folder / "case.json").read_text()) == read_case(path).to_dict()

    ref = load_reference("rated_10ms_short", default_spec(), read_case(path).to_dict(), refs)
    assert ref.time[-1] == pytest.approx(1.0, abs=1e-9) and ref.n_samples == 101
    assert ref["RotSpeed"][0] == pytest.approx(11.0, abs=1e-6)  # the case's initial rotor speed (rpm)
    assert float(np.mean(ref["Wind1VelX"])) == pytest.approx(10.0, abs=1e-6)  # its steady wind (m/s)

    assert main(["reference", "list", "--refs", str(refs)]) == 0
    listing = capsys.readouterr().out
    assert "user     rated_10ms_short" in listing and "wind steady 10 m/s" in listing and "[OpenFAST v5" in listing

    code = main(["compare", "kane_native", "--case", str(path), "--refs", str(refs), "--json", "c.json", "--quiet"])
    assert code == 0, capsys.readouterr()
    doc = json.loads((tmp_path / "c.json").read_text())
    nrmse = {o["channel"]: o["value"] for o in doc["comparisons"][0]["outcomes"] if o["metric"] == "nrmse"}
    assert doc["reference"]["reference_source"] == f"user reference rated_10ms_short ({folder})"
    assert set(nrmse) == {"OoPDefl1", "IPDefl1", "TTDspFA", "TTDspSS", "NacYaw", "LSSTipVxa"}
    # kane_native reproduces OpenFAST: measured 1 s NRMSE at most 2.0e-3 (NacYaw); the bound is 5 times that
    assert max(nrmse.values()) < 1e-2, nrmse


def test_live_fatal_error_of_openfast_stores_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """dt = 0.1 s: the rotor decelerates through zero within a second and ServoDyn's simple variable-speed law
    stops OpenFAST (SrvD ``CalculateTorque``: "HSS_Spd is negative")."""
    monkeypatch.setenv(EXE_ENV, str(live_executable()))
    refs = tmp_path / "refs"
    path = case_file(tmp_path, "unstable_dt", tmax=5.0, dt=0.1, dt_out=0.1)
    assert main(["reference", "make", "--case", str(path), "--refs", str(refs), "--quiet"]) == 2
    msg = one_line_error(capsys)
    assert "OpenFAST failed (exit code 1)" in msg and "HSS_Spd is negative" in msg
    assert "[OpenFAST encountered an error at simulation time" in msg
    assert not refs.exists()


@pytest.mark.parametrize("case_name", ["free_decay_parked", "free_decay_spinning"])
def test_live_openfast_modes_equal_kane_native_modes(case_name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """OpenFAST's linearization (its .lin file) and kane_native's about the same state: the same modes.

    Measured (15 modes parked, 17 at 12.1 rpm): frequencies within 1.9e-5 relative, damping ratios within 4.5e-7
    (OpenFAST's ``ES15.7E2`` matrices carry 8 digits); the bounds are 5 times that."""
    monkeypatch.setenv(EXE_ENV, str(live_executable()))
    case = get_case(case_name)
    ours = get_backend("kane_native").modes(default_spec(), case)
    theirs = get_backend("openfast").modes(default_spec(), case)
    assert len(theirs) == len(ours) == (15 if case.dofs["GenDOF"] is False else 17)
    rigid = 0 if case.dofs["GenDOF"] is False else 2  # a free generator DOF: the rotor's two zero eigenvalues
    assert all(m.frequency_hz == 0.0 for m in theirs[:rigid])
    for a, b in zip(ours[rigid:], theirs[rigid:], strict=True):
        assert b.frequency_hz == pytest.approx(a.frequency_hz, rel=1e-4)
        assert b.damping_ratio == pytest.approx(a.damping_ratio, abs=2.5e-6)
        assert b.dominant_dof == a.dominant_dof


def test_report_finds_a_user_reference_of_a_case_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``kanewt report --case FILE --refs DIR``: the case's reference comes from the user folder (no simulation
    here: ``--no-run`` on an empty store); without ``--refs`` it is not found and the message says how to make it."""
    doc = get_case("free_decay_parked").to_dict()
    doc["name"] = "parked_copy"
    path = tmp_path / "parked_copy.json"
    path.write_text(json.dumps(doc))
    data = load_package_reference("free_decay_parked").window(0.0, 5.0)
    store_reference(data, doc, default_spec().name, spec_hash(default_spec()), tmp_path / "refs")
    args = ["report", "--case", str(path), "--backends", "kane_native", "--no-run", "--store", str(tmp_path / "s"),
            "--out", str(tmp_path / "rep")]
    assert main([*args, "--refs", str(tmp_path / "refs")]) == 0
    capsys.readouterr()
    metrics = json.loads((tmp_path / "rep" / "parked_copy" / "metrics.json").read_text())
    assert metrics["entries"] == [{"backend": "kane_native", "status": "missing",
                                   "message": "not in the results store (run without --no-run)"}]
    assert metrics["compare"]["reference"]["reference_source"].startswith("user reference parked_copy")
    assert main(args) == 2
    assert "kanewt reference make --case parked_copy" in one_line_error(capsys)


def test_nightly_says_how_to_make_a_missing_reference(tmp_path: Path) -> None:
    from harness.run.nightly_refs import NightlyReferences
    from harness.run.store import make_task

    case = read_case(case_file(tmp_path))
    refs = NightlyReferences(tmp_path / "refs", default_spec())
    ref, why = refs.reference_of(make_task("kane_native", case, default_spec()))
    assert ref is None and "no OpenFAST reference for case 'rated_10ms_short'" in why
    assert "kanewt reference make --case rated_10ms_short" in why
