"""Minimal local readers of the shared NREL 5MW AeroDyn data for the aero tests.

(The project's deck reader is written elsewhere; these helpers only read what the aero tests
need.)  Other ``test_aero_*`` modules import from here; the tests below check the readers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness.paths import SHARED_DIR

SHARED = SHARED_DIR
NREL5MW = SHARED / "nrel5mw"
RIGID_OUT = SHARED / "reference" / "openfast" / "rigid_rated_aero" / "rigid_rated_aero.out"
AIRFOILS = (
    "Cylinder1",
    "Cylinder2",
    "DU40_A17",
    "DU35_A17",
    "DU30_A17",
    "DU25_A17",
    "DU21_A17",
    "NACA64_A17",
)

needs_shared = pytest.mark.skipif(
    not (NREL5MW / "AD_blade.dat").exists(), reason="shared/ data not available"
)


def read_polar_table(path: Path) -> np.ndarray:
    """(NumAlf, 4) table alpha(deg), Cl, Cd, Cm of a one-table AirfoilInfo v1.01 file."""
    lines = path.read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if "NumAlf" in line)
    n = int(lines[i].split()[0])
    rows: list[list[float]] = []
    k = i + 1
    while len(rows) < n:
        line = lines[k].strip()
        k += 1
        if line and not line.startswith("!"):
            rows.append([float(x) for x in line.split()[:4]])
    return np.array(rows)


def read_ad_blade(path: Path | None = None) -> dict[str, np.ndarray]:
    """AeroDyn blade table: span (m), twist (deg), chord (m), af (0-based airfoil index)."""
    lines = (path or NREL5MW / "AD_blade.dat").read_text().splitlines()
    n = int(lines[3].split()[0])
    t = np.array([[float(x) for x in line.split()] for line in lines[6 : 6 + n]])
    return {"span": t[:, 0], "twist": t[:, 4], "chord": t[:, 5], "af": t[:, 6].astype(int) - 1}


def nrel5mw_polars():
    """PolarSet of the eight NREL 5MW airfoils (index = BlAFID - 1)."""
    from harness.physics.aero.polars import Polar, PolarSet

    return PolarSet([Polar(*read_polar_table(NREL5MW / "Airfoils" / f"{a}.dat").T, name=a) for a in AIRFOILS])


def read_out(path: Path) -> dict[str, np.ndarray]:
    """Columns of a tab-separated OpenFAST .out file (header lines, names row, units row, data)."""
    lines = path.read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("Time"))
    names = [x.strip() for x in lines[i].split("\t")]
    data = np.array([[float(x) for x in line.split()] for line in lines[i + 2 :] if line.strip()])
    return {name: data[:, c] for c, name in enumerate(names)}


@needs_shared
def test_readers_read_the_nrel5mw_blade_and_polars() -> None:
    blade = read_ad_blade()
    assert blade["span"].size == 19
    assert blade["span"][-1] == pytest.approx(61.4999)
    assert blade["chord"][4] == pytest.approx(4.557)
    assert set(blade["af"].tolist()) == set(range(8))
    tab = read_polar_table(NREL5MW / "Airfoils" / "DU21_A17.dat")
    assert tab.shape == (142, 4)
    assert tab[0, 0] == -180.0 and tab[-1, 0] == 180.0
