"""The second turbine: the WindPACT 1.5 MW of OpenFAST's regression tests (issue 18), from its deck in
``../shared/reference/openfast/windpact_9ms/deck/`` and from kanewt's own format in ``reference/windpact/``.

NRMSE over a window = RMS(kanewt - OpenFAST over the window) / (max - min of OpenFAST over its whole record).
The accuracy targets over the full records (60 s) are the gates of ``tests/verify/test_gates.py`` (windpact_* cases of
``reference/tolerances.toml``, 20 s / 10 s in the default run, 60 s nightly); here: the package data equals the
deck, every backend runs the turbine, a short run reproduces OpenFAST, and the report, the reference library
and the nightly take the deck as a case.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.deck.reader import read_deck
from harness.paths import REFERENCE_DIR, SHARED_DIR
from harness.results import read_out
from harness.results.library import find_reference, load_reference
from harness.run.inputs import case_inputs, declared_name, load_spec, resolve_inputs
from harness.run.nightly import load_matrix, plan
from harness.run.registry import SimOptions, get_backend
from harness.run.store import ResultStore, execute
from harness.spec import spec_hash
from harness.spec.case_compare import physics_difference
from harness.spec.model import compare_specs
from harness.verify.channels import PAPER_CHANNELS
from harness.verify.metrics import nrmse

DECK = SHARED_DIR / "reference" / "openfast" / "windpact_9ms" / "deck" / "WP.fst"
SHARED_OUT = SHARED_DIR / "reference" / "openfast" / "windpact_9ms" / "windpact_9ms.out.gz"
TURBINE = REFERENCE_DIR / "windpact" / "turbine"
WINDPACT_CASES = ("windpact_9ms", "windpact_6ms", "windpact_12ms", "windpact_free_decay_parked",
                  "windpact_free_decay_spinning")

needs_deck = pytest.mark.skipif(not (DECK.is_file() and SHARED_OUT.is_file()),
                                reason=f"the shared WindPACT deck and run are not at {DECK.parent.parent}")


def _nrmse(res, ref, ch: str, t0: float = 0.0) -> float:
    n = res.time.size
    assert np.allclose(res.time, ref.time[:n], atol=1e-9)
    sel = res.time >= t0 - 1e-9
    return nrmse(res[ch][sel], ref[ch][:n][sel], float(np.ptp(ref[ch])))


# ---------------------------------------------------------------------------------------------- package data
@needs_deck
def test_package_turbine_is_the_decks() -> None:
    """reference/windpact/turbine (kanewt's format, written by scripts/windpact_references.py) holds the deck's
    numbers: equal field by field (1e-12) and the same spec hash; the WindPACT's node counts are not the
    NREL 5MW's."""
    deck_spec, pkg = read_deck(DECK).spec, load_spec(TURBINE)
    assert compare_specs(deck_spec, pkg) == []
    assert spec_hash(deck_spec) == spec_hash(pkg)
    assert (len(pkg.aero_blade.BlSpn), pkg.blade.BldNodes, pkg.tower.TwrNodes) == (17, 15, 10)
    assert pkg.drivetrain.GBRatio == 87.965 and pkg.rotor.TipRad == 35.0


@needs_deck
def test_the_decks_own_case_is_windpact_9ms() -> None:
    """`--deck WP.fst` without a case is the tolerance file's windpact_9ms (same turbine, same physics), so its
    reference, tolerances and golden metrics are found under that name."""
    spec, case = resolve_inputs(None, DECK)
    assert case.name == "windpact_9ms" and declared_name(spec, case) == "windpact_9ms"
    pkg_spec, pkg_case = case_inputs("windpact_9ms")
    assert spec_hash(pkg_spec) == spec_hash(spec)
    assert physics_difference(pkg_case.to_dict(), case.to_dict(), spec.hub_height) is None
    assert (case.wind.speed, case.initial.RotSpeed, case.initial.BlPitch, case.sim.tmax) == (9.0, 20.463, 2.6, 60.0)
    entry = find_reference("windpact_9ms", spec, case.to_dict())
    assert entry.source == "shared" and entry.location.endswith("windpact_9ms")


def test_every_windpact_case_has_its_reference_in_the_package() -> None:
    """The generated references (scripts/windpact_references.py) are package data, found for the package
    turbine and the case file's physics, compact (0.02 s output step, the channels the checks use)."""
    for name in WINDPACT_CASES[1:]:
        spec, case = case_inputs(name)
        entry = find_reference(name, spec, case.to_dict())
        assert entry.source == "package" and entry.provenance["openfast_version"].startswith("v5"), name
        size = sum(p.stat().st_size for p in Path(entry.location).iterdir())
        assert size < 1.0e6, (name, size)
        ref = entry.load()
        assert ref.time[-1] == pytest.approx(60.0) and ref.dt == pytest.approx(0.02)
        assert set(PAPER_CHANNELS) <= set(ref.names) and "Q_B1F1" in ref.names


# ---------------------------------------------------------------------------------------------- short runs
@needs_deck
def test_short_windpact_run_from_the_deck_reproduces_openfast(tmp_path: Path) -> None:
    """`kanewt simulate --backend kane_native --deck WP.fst`, 5 s: the start-up transient of the six paper
    channels within NRMSE 2e-3 of OpenFAST (measured 1.6e-3 NacYaw, <= 1.5e-5 the others), the rotor power
    coefficient within 1e-4."""
    out = tmp_path / "wp.out"
    assert main(["simulate", "--backend", "kane_native", "--deck", str(DECK), "--tmax", "5", "--quiet",
                 "--out", str(out)]) == 0
    res, ref = read_out(out), read_out(SHARED_OUT)
    assert res.metadata["case"] == "windpact_9ms" and res.time[-1] == pytest.approx(5.0)
    for ch in PAPER_CHANNELS:
        assert _nrmse(res, ref, ch) <= (2e-3 if ch == "NacYaw" else 1e-4), ch
    assert _nrmse(res, ref, "RtAeroCp") <= 1e-4


@pytest.mark.parametrize("backend", ["exudyn", "reduced"])
def test_other_backends_run_the_windpact(backend: str) -> None:
    """exudyn and the reduced model build and run the WindPACT (15 blade nodes, 10 tower nodes, 17 AeroDyn
    nodes, 6 output nodes) for 1 s: finite output, and the rotor extracts power (Cp within 0.2..0.6)."""
    if backend == "exudyn":
        pytest.importorskip("exudyn")
    spec, case = case_inputs("windpact_6ms")
    res = get_backend(backend).simulate(spec, case.with_sim(tmax=1.0), SimOptions())
    assert all(np.isfinite(res[n]).all() for n in res.names)
    assert 0.2 < float(res["RtAeroCp"][-1]) < 0.6
    assert {f"B1N{m}Fx" for m in range(1, 7)} <= set(res.names) and "B1N7Fx" not in res.names


def test_windpact_node_aerodynamics_match_openfast() -> None:
    """windpact_6ms, 2 s, kane_native against the package reference: the AeroDyn node channels of the
    case's BlOutNd (3, 6, 9, 12, 15, 17 of 17 nodes, the tip last) within 1e-3 of the node load range."""
    spec, case = case_inputs("windpact_6ms")
    res = get_backend("kane_native").simulate(spec, case.with_sim(tmax=2.0), SimOptions())
    ref = load_reference("windpact_6ms", spec, case.to_dict())
    for m in range(1, 7):
        for q in ("Fx", "Fy", "Alpha"):
            assert _nrmse(res, ref, f"B1N{m}{q}") <= 1e-3, f"B1N{m}{q}"


# ---------------------------------------------------------------------------------------------- deck as a case
@needs_deck
def test_report_takes_the_deck_as_a_case(tmp_path: Path) -> None:
    """`kanewt report --deck WP.fst --backends kane_native --tmax 2`: the deck's own case (windpact_9ms), its
    shared reference, the tolerance file's checks (those that fit 2 s) pass."""
    rc = main(["report", "--deck", str(DECK), "--backends", "kane_native", "--tmax", "2", "--out",
               str(tmp_path / "reports"), "--store", str(tmp_path / "store")])
    assert rc == 0
    metrics = json.loads((tmp_path / "reports" / "windpact_9ms" / "metrics.json").read_text())
    text = json.dumps(metrics)
    assert "kane_native" in text and "OoPDefl1" in text
    assert (tmp_path / "reports" / "windpact_9ms" / "index.html").is_file()


@needs_deck
def test_nightly_matrix_takes_a_deck(tmp_path: Path) -> None:
    """A matrix task with a deck and no case is the deck's own case on the deck's turbine; the task ships
    the deck to its worker, whose run is of that turbine."""
    matrix = tmp_path / "matrix.toml"
    matrix.write_text(f'[[task]]\nbackend = "kane_native"\ndeck = "{DECK}"\noverride = {{ sim = {{ tmax = 0.5 }} }}\n'
                      '[[task]]\nbackend = "kane_native"\ncase = "windpact_free_decay_parked"\n'
                      'override = { sim = { tmax = 0.5 } }\n')
    m = load_matrix(matrix)
    assert [(e.case.name, e.case.sim.tmax) for e in m.entries] == [("windpact_9ms", 0.5),
                                                                   ("windpact_free_decay_parked", 0.5)]
    assert m.entries[0].deck == str(DECK) and m.entries[1].spec_path == str(TURBINE.resolve())
    store = ResultStore(tmp_path / "store")
    states = plan(m, store)
    rec = execute(states[0].task, store.root)
    assert rec["status"] == "ok" and rec["spec_hash"] == spec_hash(load_spec(TURBINE))
