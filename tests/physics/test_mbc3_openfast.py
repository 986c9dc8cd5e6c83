"""MBC3 + azimuth averaging + eigen-analysis of OpenFAST v5's 36-azimuth linearization reproduce its freq.txt.

Reference: NREL 5MW, aerodynamics off, generator DOF off (rotor held at 6.0 rpm), 15 DOFs, CalcSteady periodic
operating point, ``NLinTimes = 36`` (``shared/reference/openfast/campbell_6rpm``). ``freq.txt`` gives each
mode's natural frequency to 1e-4 Hz and damping ratio to 1e-3 %, so agreement can only be shown to half a unit
of those digits: every value computed here rounds to the listed one.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from harness.physics.modal.campbell import identify_modes
from harness.physics.modal.floquet import match_exponents, periodic_interpolant, rotor_floquet
from harness.physics.modal.lin_files import LinSeries, read_lin_series
from harness.physics.modal.mbc3 import MBCResult, StateLayout, mbc3

# names in increasing frequency, as identified from the participation factors
EXPECTED_NAMES = ["TSS1", "TFA1", "F1 BW", "DrTr", "F1 coll", "F1 FW", "E1 BW", "E1 FW", "F2 BW", "F2 coll",
                  "F2 FW", "TFA2", "TSS2", "E1 coll", "Yaw"]
RPM = 6.0


def read_freq_txt(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(natural frequency in Hz, damping ratio as a fraction)`` of each line ``f Hz  zeta z %``."""
    rows = [re.match(r"^\s*([\d.]+)\s+Hz\s+zeta\s+([-\d.]+)\s+%\s*$", line) for line in path.read_text().splitlines()
            if not line.startswith("#")]
    assert rows and all(rows), f"unexpected line in {path}"
    return np.array([float(m.group(1)) for m in rows if m]), np.array([float(m.group(2)) / 100 for m in rows if m])


@pytest.fixture(scope="module")
def series(lin_dir: Path) -> LinSeries:
    return read_lin_series(sorted(lin_dir.glob("case.*.lin")))


@pytest.fixture(scope="module")
def mbc(series: LinSeries) -> MBCResult:
    return mbc3(series.a, series.azimuths, series.rotor_speed, series.layout)


def test_series_is_the_documented_linearization(series: LinSeries) -> None:
    assert len(series.files) == 36
    assert series.rotor_speed == pytest.approx(RPM * np.pi / 30, abs=5e-5)   # header printed to 1e-4 rad/s
    assert [c.name for c in series.layout.coordinates] == ["TFA1", "TSS1", "TFA2", "TSS2", "Yaw", "DrTr",
                                                          "B1F1", "B2F1", "B3F1", "B1E1", "B2E1", "B3E1",
                                                          "B1F2", "B2F2", "B3F2"]
    steps = np.diff(series.azimuths)
    assert np.all(np.abs(steps - 2 * np.pi / 36) < RPM * np.pi / 30 * 0.005 + 1e-4)   # 10 deg, within one DT


def test_reproduces_openfast_frequencies_and_damping(campbell_ref: Path, mbc: MBCResult) -> None:
    f_ref, zeta_ref = read_freq_txt(campbell_ref / "freq.txt")
    modes = identify_modes(mbc.a_avg, mbc.layout)
    assert len(modes) == f_ref.size == 15
    f = np.array([m.natural_frequency_hz for m in modes])
    zeta = np.array([m.damping_ratio for m in modes])
    assert np.max(np.abs(f - f_ref)) <= 0.5e-4 + 1e-9           # measured 4.1e-5 Hz: the rounding of freq.txt
    assert np.max(np.abs(zeta - zeta_ref)) <= 0.5e-5 + 1e-11    # measured 4.5e-6 (0.00045 %)


def test_modes_are_identified_with_whirl_direction(mbc: MBCResult) -> None:
    modes = identify_modes(mbc.a_avg, mbc.layout)
    assert [m.name for m in modes] == EXPECTED_NAMES
    for m in modes:
        assert m.dominant == m.name
        assert m.participation[m.name] > 0.5
        assert m.damped_frequency_hz < m.natural_frequency_hz
        if m.name.endswith(("BW", "FW")):
            group = m.name.split()[0]
            assert m.whirl_phase_deg[group] == pytest.approx(90.0 if m.name.endswith("BW") else -90.0, abs=5.0)
    by = {m.name: m.natural_frequency_hz for m in modes}
    for group in ("F1", "E1"):   # isotropic-rotor kinematics: FW - BW = 2 Omega within the coupling shift
        assert by[f"{group} FW"] - by[f"{group} BW"] == pytest.approx(2 * RPM / 60, rel=0.05)


def test_header_rounding_of_azimuth_and_speed_is_harmless(series: LinSeries, mbc: MBCResult) -> None:
    """The header prints azimuth and rotor speed to 1e-4. Azimuths from the simulation time (``Omega t``, the
    rotor started at azimuth 0 and is held at 6 rpm) differ from the printed ones by up to 5.1e-5 rad (the
    printed azimuths lag ``Omega t`` by 1e-6 to 5e-5 rad: rounding plus a slow drift of OpenFAST's azimuth), and
    with the exact 6 rpm they move the frequencies by under 1e-5 Hz (measured 3e-6 Hz, on the whirl modes)."""
    omega = RPM * np.pi / 30
    from_time = np.mod(omega * np.array([f.time for f in series.files]), 2 * np.pi)
    assert np.max(np.abs(from_time - series.azimuths)) < 1e-4
    res = mbc3(series.a, from_time, omega, series.layout)
    f_hdr = [m.natural_frequency_hz for m in identify_modes(mbc.a_avg, mbc.layout)]
    f_time = [m.natural_frequency_hz for m in identify_modes(res.a_avg, res.layout)]
    assert np.max(np.abs(np.subtract(f_hdr, f_time))) < 1e-5


def test_floquet_analysis_of_the_sampled_system_agrees_with_the_average(series: LinSeries, mbc: MBCResult) -> None:
    """The periodic system (A(psi) fitted through the 36 samples) has Floquet exponents within 2e-4 Hz (modulo
    the rotor frequency) and 1e-5 1/s in real part of the averaged MBC eigenvalues: at 6 rpm without
    aerodynamics the periodic terms left after MBC3 (gravity; A_NR varies by 0.3 % over azimuth) are weak."""
    assert 1e-4 < mbc.azimuth_spread() < 1e-2
    lam = np.linalg.eigvals(mbc.a_avg)
    a_of_psi = periodic_interpolant(series.azimuths, series.a)
    fl = rotor_floquet(a_of_psi, series.rotor_speed, rtol=1e-10, atol=1e-12)
    _, diff = match_exponents(lam, fl.exponents, fl.period)
    assert np.max(np.abs(diff.real)) < 1e-5
    assert np.max(np.abs(diff.imag)) / (2 * np.pi) < 2e-4


def test_kanewt_state_order_gives_the_same_modes(series: LinSeries, mbc: MBCResult) -> None:
    """The same matrices reordered to kane_native's layout (``x = [q; u]``, DOFs TFA1 TFA2 TSS1 TSS2 Yaw DrTr
    B1F1 B1E1 B1F2 B2F1 ...) with the layout found from kanewt names give the same modes."""
    of_names = [c.name for c in series.layout.coordinates]
    blades = [f"B{b}{d}" for b in (1, 2, 3) for d in ("F1", "E1", "F2")]
    kanewt = ["TFA1", "TFA2", "TSS1", "TSS2", "Yaw", "DrTr", *blades]
    perm_dof = [of_names.index(nm) for nm in kanewt]
    perm = np.array(perm_dof + [i + len(kanewt) for i in perm_dof])
    layout = StateLayout.second_order(kanewt)
    res = mbc3(series.a[:, perm][:, :, perm], series.azimuths, series.rotor_speed, layout)
    ref = identify_modes(mbc.a_avg, mbc.layout)
    got = identify_modes(res.a_avg, layout)
    assert [m.name for m in got] == [m.name for m in ref]
    np.testing.assert_allclose([m.natural_frequency_hz for m in got], [m.natural_frequency_hz for m in ref],
                               rtol=1e-11)


def test_eigenvector_magnitudes_alone_would_misname_modes(mbc: MBCResult) -> None:
    """Why the names come from participation factors: in the q-part magnitudes (rad for yaw, m for the tower
    and blades) the yaw mode and the 2nd tower modes are dominated by blade coordinates."""
    modes = {m.name: m for m in identify_modes(mbc.a_avg, mbc.layout)}
    for name in ("Yaw", "TFA2", "TSS2"):
        shape = modes[name].shape
        assert max(shape, key=lambda k: abs(shape[k])) != name
        assert modes[name].participation[name] > 0.8
