"""``kanewt spec show``: the ElastoDyn mass summary of the NREL 5MW turbine.

Expected values are ElastoDyn's ``.sum`` numbers for the NREL 5MW land-based deck (the issue's acceptance
numbers): RotMass 109389.84 kg, TwrMass 347460.23 kg, HubHt 90.000 m, BldMass 17536.61 kg, each within 0.01 %.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from harness.cli import main
from harness.spec import default_spec

EXPECTED = {"RotMass": 109389.84, "TwrMass": 347460.23, "HubHt": 90.000, "BldMass": 17536.61}
REL_TOL = 1e-4  # 0.01 %


def parse_summary(text: str) -> dict[str, float]:
    """``{key: value}`` of the ``  KEY   VALUE UNIT label`` rows of ``spec show``."""
    rows = re.findall(r"^\s+([A-Za-z0-9]+)\s+(-?\d+\.\d+)\s", text, flags=re.MULTILINE)
    return {k: float(v) for k, v in rows}


def check_numbers(values: dict[str, float]) -> None:
    for key, want in EXPECTED.items():
        assert key in values, f"{key} missing from spec show"
        assert math.isclose(values[key], want, rel_tol=REL_TOL), (key, values[key], want)


def test_spec_show_default(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["spec", "show"]) == 0
    out = capsys.readouterr().out
    values = parse_summary(out)
    check_numbers(values)
    assert "embedded default" in out


def test_spec_show_masses_are_consistent(capsys: pytest.CaptureFixture[str]) -> None:
    """Rigid-body bookkeeping of the printed numbers (ElastoDyn Coeff: RotMass = NumBl*BldMass + HubMass
    with no tip masses; TwrTpMass = RotMass + NacMass + YawBrMass; TurbMass = TwrTpMass + TwrMass) and the
    hub height HubHt = TowerHt + Twr2Shft + OverHang*sin(ShftTilt) (ElastoDyn SetOtherParameters)."""
    assert main(["spec", "show"]) == 0
    v = parse_summary(capsys.readouterr().out)
    s = default_spec()
    assert sum(s.masses.TipMass) == 0.0
    # Printed with two decimals: compare within the print resolution.
    assert v["RotMass"] == pytest.approx(3 * v["BldMass"] + s.masses.HubMass, abs=0.02)
    assert v["TwrTpMass"] == pytest.approx(v["RotMass"] + s.masses.NacMass + s.masses.YawBrMass, abs=0.02)
    assert v["TurbMass"] == pytest.approx(v["TwrTpMass"] + v["TwrMass"], abs=0.02)
    tilt = math.radians(s.nacelle.ShftTilt)
    hub_ht = s.tower.TowerHt + s.nacelle.Twr2Shft + s.nacelle.OverHang * math.sin(tilt)
    assert v["HubHt"] == pytest.approx(hub_ht, abs=5e-4)


def test_spec_show_from_deck(nrel5mw_fst: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["spec", "show", "--deck", str(nrel5mw_fst)]) == 0
    out = capsys.readouterr().out
    check_numbers(parse_summary(out))
    assert str(nrel5mw_fst) in out


def test_spec_show_from_written_spec_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`spec write` then `spec show --spec`: the same numbers and the same spec hash."""
    assert main(["spec", "write", str(tmp_path / "t")]) == 0
    assert main(["spec", "show"]) == 0
    first = capsys.readouterr().out
    assert main(["spec", "show", "--spec", str(tmp_path / "t")]) == 0
    second = capsys.readouterr().out
    assert parse_summary(second) == parse_summary(first)
    hash_of = re.compile(r"spec hash ([0-9a-f]{16})")
    assert hash_of.search(second).group(1) == hash_of.search(first).group(1)


def test_spec_show_console_script() -> None:
    """The installed ``kanewt`` console script, in a fresh process."""
    exe = shutil.which("kanewt", path=str(Path(sys.executable).parent))
    assert exe is not None, f"no kanewt console script beside {sys.executable} (pip install -e '.[test]')"
    proc = subprocess.run([exe, "spec", "show"], capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    check_numbers(parse_summary(proc.stdout))
