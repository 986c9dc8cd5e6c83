"""kane_native's Campbell diagram against OpenFAST v5's periodic linearization (issue 17's verification).

* 6 rpm: the shared ``campbell_6rpm/freq.txt`` (15 modes, no names): every mode below 3 Hz within 1 % in
  frequency and 0.5 percentage points in damping ratio (the issue's target); measured 0.0077 % and 0.00044 pp,
  the rounding of the file's 4 and 3 printed decimals.
* The other speeds: ``reference/campbell/openfast_<rpm>rpm.json`` (OpenFAST's own CalcSteady linearization at
  0, 3, 6, 9 and 12.1 rpm, written by ``scripts/campbell_reference.py``), paired by mode name.
* Parked (0 rpm): identical to ``kanewt modes`` (the single-azimuth linearization of today's command).
"""

from __future__ import annotations

import numpy as np
import pytest

from backends.kane_native.campbell import campbell_for_case, periodic_linearization
from backends.kane_native.run import modes_for_case
from harness.physics.modal.periodic import PeriodicLinearization
from harness.spec import default_spec, spec_hash
from harness.spec.cases import get_case
from harness.verify.campbell import (
    DAMPING_TOL,
    FREQ_REL_TOL,
    FREQ_TXT,
    compare_modes,
    load_reference,
    read_freq_txt,
    reference_path,
)

CASE = "free_decay_parked"
STORED_RPMS = (0.0, 3.0, 6.0, 9.0, 12.1)
# measured worst |f/f_ref - 1| and |zeta - zeta_ref| (percentage points) over the modes below 3 Hz
# (3 rpm: F1 BW at 0.6187 Hz and the drivetrain mode at 0.6212 Hz nearly coincide and share their damping)
MEASURED = {0.0: (1.8e-5, 3e-5), 3.0: (4.2e-5, 3.6e-3), 6.0: (1.9e-5, 3.1e-4), 9.0: (2.5e-5, 1.7e-4),
            12.1: (2.1e-5, 1.3e-4)}
_CACHE: dict[float, PeriodicLinearization] = {}


def linearization(rpm: float) -> PeriodicLinearization:
    if rpm not in _CACHE:
        _CACHE[rpm] = periodic_linearization(default_spec(), get_case(CASE), rpm, 36)
    return _CACHE[rpm]


def test_6rpm_meets_the_issue_target_against_freq_txt() -> None:
    if not FREQ_TXT.is_file():
        pytest.skip(f"OpenFAST Campbell reference not found at {FREQ_TXT}")
    ref = read_freq_txt(FREQ_TXT)
    assert ref.rpm == 6.0 and ref.n_azimuth == 36 and len(ref.modes) == 15
    rows = compare_modes(linearization(6.0).modes(), ref)
    checked = [r for r in rows if r.checked]
    assert len(checked) == 13                                   # 13 of the 15 modes are below 3 Hz
    for r in checked:
        assert abs(r.frequency_rel_error) <= FREQ_REL_TOL, r
        assert abs(r.damping_error_pp) <= 100 * DAMPING_TOL, r
    # and far inside it: measured 7.7e-5 (TSS1, 0.313924 against the printed 0.3139) and 4.4e-4 pp (print digits)
    assert max(abs(r.frequency_rel_error) for r in rows) < 2e-4
    assert max(abs(r.damping_error_pp) for r in rows) < 2e-3
    assert all(r.name is not None for r in rows)             # every OpenFAST mode is paired


@pytest.mark.parametrize("rpm", STORED_RPMS)
def test_other_rotor_speeds_against_stored_openfast_linearizations(rpm: float) -> None:
    """Same target at 0, 3, 6, 9, 12.1 rpm against OpenFAST's own linearizations; the modes pair by name
    (kane_native names every OpenFAST mode the same way) and the agreement is far inside the target."""
    ref = load_reference(reference_path(rpm))
    assert ref.metadata["spec_hash"] == spec_hash(default_spec())
    modes = linearization(rpm).modes()
    rows = compare_modes(modes, ref)
    assert sorted(m.name for m in modes) == sorted(m.name for m in ref.modes)
    assert all(r.name == r.reference_name for r in rows)
    checked = [r for r in rows if r.checked]
    assert len(checked) == 13
    for r in checked:
        assert abs(r.frequency_rel_error) <= FREQ_REL_TOL and abs(r.damping_error_pp) <= 100 * DAMPING_TOL, r
    f_meas, z_meas = MEASURED[rpm]
    assert max(abs(r.frequency_rel_error) for r in rows) <= 5 * f_meas
    assert max(abs(r.damping_error_pp) for r in rows) <= 5 * z_meas


def test_parked_equals_kanewt_modes() -> None:
    """0 rpm: one linearization at zero deflections, the operating point of ``kanewt modes --case C``; the
    frequencies agree to 1e-10 (measured; compiled against reference model evaluation in the differences)."""
    lin = linearization(0.0)
    assert lin.operating_point.states.shape[0] == 1
    campbell = lin.modes()
    today = [m for m in modes_for_case(default_spec(), get_case(CASE)) if m.frequency_hz > 0]
    assert len(campbell) == len(today) == 15
    np.testing.assert_allclose([m.natural_frequency_hz for m in campbell], [m.frequency_hz for m in today],
                               rtol=1e-8)
    np.testing.assert_allclose([m.damping_ratio for m in campbell], [m.damping_ratio for m in today], atol=1e-9)


def test_registry_capability_returns_one_mode_set_per_speed() -> None:
    from harness.run.registry import get_backend

    backend = get_backend("kane_native")
    assert backend.campbell is campbell_for_case
    sets = backend.campbell(default_spec(), get_case(CASE), [0.0, 12.1], 12)
    assert len(sets) == 2 and all(len(s) == 15 for s in sets)
    by_name = [{m.name: m.natural_frequency_hz for m in s} for s in sets]
    # rotor-speed effects the Campbell diagram shows: whirl modes split by about 2 Omega, flap stiffens
    omega_hz = 12.1 / 60
    assert by_name[1]["F1 FW"] - by_name[1]["F1 BW"] == pytest.approx(2 * omega_hz, rel=0.1)
    assert by_name[1]["F1 coll"] > by_name[0]["F1 coll"] * 1.05


def test_unknown_option_is_refused() -> None:
    from harness.errors import CaseError

    with pytest.raises(CaseError, match="unknown option"):
        campbell_for_case(default_spec(), get_case(CASE), [6.0], options={"max_stepp": "0.01"})
