"""Gate on the reduced model and the loss-of-dynamics study (paper section 4, Fig 12).

Stored numbers live in ``reference/reduced/`` (:mod:`harness.studies.loss_of_dynamics.golden`):

* ``short_run.json``: a 20 s reduced run, recomputed here to 1e-6;
* ``short_study.json``: the short study (full, reduced and kicked reduced model over 50 s of
  ``rated_steady``, about 95 s on a quiet 2-core machine), re-run by the default run and compared number by
  number to 1e-6; its findings are checked on the fresh numbers (the reduced model's part of them, the
  side-to-side motion not excited, also on the 20 s run); the run files it stores, read back and analysed
  again, give the same numbers (as ``kanewt study loss --reuse`` does);
* ``study.json``: every number of ``reports/loss_of_dynamics.json``; the whole study (13 runs of 100 s,
  about 10 min) is repeated under ``nightly``, its findings are checked on the fresh numbers and its stored
  run files analysed again.

Refresh with ``kanewt study loss --short --write-golden`` (short_study.json and short_run.json) and
``kanewt study loss --write-golden`` (study.json).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.studies.loss_of_dynamics import golden
from harness.studies.loss_of_dynamics.metrics import claim
from harness.studies.loss_of_dynamics.modes import modal_summary
from harness.studies.loss_of_dynamics.runs import FULL, SHORT, StudyConfig
from harness.studies.loss_of_dynamics.study import analyse, load_runs, study


@pytest.fixture(scope="module")
def stored() -> dict:
    return golden.load("study.json")


#: The tests that read the short study run once by the module fixture :func:`short_study` (one xdist worker). The
#: group is the one of tests/backends/kane_native/test_compiled_step.py: on an empty numba cache both compile
#: kane_native's kernels first, and on one worker they do it one after the other instead of one waiting, idle, for
#: the other's lock.
SHORT_STUDY = pytest.mark.xdist_group("kane_native_compiling")


@pytest.fixture(scope="module")
def short_study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """The short study, run now: its output folder (report and run files) and its numbers."""
    out = tmp_path_factory.mktemp("loss_short")
    report = study(out, SHORT, log=lambda _msg: None)
    return out, golden.study_numbers(report)


@pytest.fixture(scope="module")
def short_numbers(short_study: tuple[Path, dict[str, Any]]) -> dict[str, Any]:
    """The numbers of the short study run now."""
    return short_study[1]


def _ss(numbers: dict, key: str) -> dict:
    """The TTDspSS metrics of one model (flat study numbers) as an ``ss_metrics``-like dict."""
    pre = f"models.{key}.ttdspss."
    damp = None
    if numbers.get(pre + "damping.zeta_fit") is not None:
        damp = {"zeta_fit": numbers[pre + "damping.zeta_fit"]}
    return {"mean_m": numbers[pre + "mean_m"], "damping": damp, "excited": numbers[pre + "excited"]}


def _assert_findings(numbers: dict, tower_rotation: bool) -> None:
    """kane_native reproduces OpenFAST's side-to-side mean (1 %) and damping (5 %); the reduced model's
    side-to-side motion is not excited (mean 0); its own damping (kicked run) is far below the coupled one;
    restoring the tower-top rotation (when run) brings the mean back within 15 %; the verdict follows from
    the metrics."""
    full, of = _ss(numbers, "full"), _ss(numbers, "openfast")
    red, kick = _ss(numbers, "reduced"), _ss(numbers, "reduced_kicked")
    assert full["mean_m"] == pytest.approx(of["mean_m"], rel=0.01)
    assert full["damping"]["zeta_fit"] == pytest.approx(of["damping"]["zeta_fit"], rel=0.05)
    assert not red["excited"] and abs(red["mean_m"]) < 1e-9
    assert kick["damping"]["zeta_fit"] < 0.5 * full["damping"]["zeta_fit"]
    if tower_rotation:
        assert _ss(numbers, "reduced_tower_rotation")["mean_m"] == pytest.approx(full["mean_m"], rel=0.15)
    verdict = claim(red, kick["damping"], full)
    for key in ("mean_rel_diff", "damping_factor"):
        assert verdict[key] == pytest.approx(numbers[f"claim.{key}"], rel=1e-12)
    for key in ("mean_holds", "damping_holds", "holds"):
        assert verdict[key] is numbers[f"claim.{key}"]
    assert numbers["claim.holds"] is True


@pytest.mark.gate
def test_short_reduced_run_matches_stored_numbers() -> None:
    """20 s of rated_steady with the reduced model: samples and means of the modal coordinates and the
    aerodynamics equal the stored values to 1e-6 (relative); the study's finding on the reduced model holds
    on it: without the tower-top rotation its side-to-side motion is not excited (max |TTDspSS| < 1e-9 m, as
    the short and full studies assert of its mean)."""
    numbers = golden.short_run_numbers()
    diff = golden.compare(numbers, golden.load("short_run.json"), rtol=1e-6, atol=1e-9)
    assert not diff, "\n".join(diff)
    assert numbers["TTDspSS:maxabs"] < 1e-9


@pytest.mark.gate
@SHORT_STUDY
def test_short_study_reproduces_stored_numbers(short_numbers: dict) -> None:
    """The short study run now gives every number of short_study.json (1e-6 relative)."""
    diff = golden.compare(short_numbers, golden.load("short_study.json"), rtol=1e-6, atol=1e-9)
    assert not diff, "\n".join(diff)


@pytest.mark.gate
@SHORT_STUDY
def test_short_study_states_the_findings(short_numbers: dict) -> None:
    """The findings of the paper's section 4 hold on the short study run now (no tower-rotation run)."""
    _assert_findings(short_numbers, tower_rotation=False)


@pytest.mark.gate
def test_structural_modes_match_stored(stored) -> None:
    """The side-to-side modes without aerodynamics (kane_native linearized with and without the generator
    torque law, reduced closed form) are unchanged, and the generator law in region 2 1/2 at least doubles
    the structural damping ratio (the mechanism of the coupled damping)."""
    rpm = stored["mechanism.modes.operating_rotor_rpm"]
    summary = modal_summary(default_spec(), get_case("rated_steady"), rpm)
    assert summary["full_generator"]["damping_ratio"] > 2 * summary["full_structural"]["damping_ratio"]
    assert summary["full_generator_region3"]["damping_ratio"] == pytest.approx(
        summary["full_structural"]["damping_ratio"], rel=1e-3
    )
    modes = golden.flatten(summary, "mechanism.modes.")
    sub = {k: v for k, v in stored.items() if k.startswith("mechanism.modes.")}
    diff = golden.compare(modes, sub, rtol=1e-6, atol=1e-9)
    assert not diff, "\n".join(diff)


def _reanalysed(out_dir: Path, config: StudyConfig) -> dict[str, Any]:
    """The numbers of the study's analysis of the run files a study stored in ``out_dir`` (read back, as
    ``kanewt study loss --reuse`` does)."""
    return golden.study_numbers(analyse(load_runs(out_dir, config), config))


@pytest.mark.gate
@SHORT_STUDY
def test_stored_runs_give_the_stored_numbers(short_study: tuple[Path, dict[str, Any]]) -> None:
    """The analysis of the run files the short study stored (``<out>/loss_of_dynamics_short/*.out.gz``, read
    back) reproduces the numbers of the study itself (1e-9 relative), and so short_study.json; the report file
    it wrote holds the same numbers. (The full study's run files get the same check in the nightly run.)"""
    out, numbers = short_study
    diff = golden.compare(_reanalysed(out, SHORT), numbers, rtol=1e-9, atol=1e-12)
    assert not diff, "\n".join(diff)
    written = golden.study_numbers(json.loads((out / f"{SHORT.name}.json").read_text()))
    assert not golden.compare(written, numbers, rtol=1e-12, atol=0.0)


@pytest.mark.nightly
def test_full_study_reproduces_stored_numbers(stored, tmp_path: Path) -> None:
    """The whole study (13 runs of 100 s) from scratch reproduces every stored number and states the
    findings."""
    found = golden.study_numbers(study(tmp_path, FULL, log=lambda _msg: None))
    diff = golden.compare(found, stored, rtol=1e-5, atol=1e-9)
    assert not diff, "\n".join(diff)
    _assert_findings(found, tower_rotation=True)
    diff = golden.compare(_reanalysed(tmp_path, FULL), found, rtol=1e-9, atol=1e-12)
    assert not diff, "stored run files re-analysed: " + "\n".join(diff)
