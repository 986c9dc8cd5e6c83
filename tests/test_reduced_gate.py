"""Gate on the reduced model and the loss-of-dynamics study (issue 9; paper section 4, Fig 12).

Stored numbers live in ``reference/reduced/`` (written by ``python -m backends.reduced.golden --write``):
``short_run.json`` (a 20 s reduced run, recomputed here to 1e-6) and ``study.json`` (every number of
``reports/loss_of_dynamics.json``; the whole study is repeated under ``nightly``, about 10 min).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from backends.reduced import golden
from backends.reduced.loss import REPO, analyse, claim, load_runs, modal_summary, study
from harness.spec import default_spec
from harness.spec.cases import get_case


@pytest.fixture(scope="module")
def stored() -> dict:
    return golden.load("study.json")


def _ss(stored: dict, key: str) -> dict:
    """The stored TTDspSS metrics of one model as an ``ss_metrics``-like dict."""
    pre = f"models.{key}.ttdspss."
    damp = None
    if stored.get(pre + "damping.zeta_fit") is not None:
        damp = {"zeta_fit": stored[pre + "damping.zeta_fit"]}
    return {"mean_m": stored[pre + "mean_m"], "damping": damp, "excited": stored[pre + "excited"]}


@pytest.mark.gate
def test_short_reduced_run_matches_stored_numbers() -> None:
    """20 s of rated_steady with the reduced model: samples and means of the modal coordinates and the
    aerodynamics equal the stored values to 1e-6 (relative)."""
    diff = golden.compare(golden.short_run_numbers(), golden.load("short_run.json"), rtol=1e-6, atol=1e-9)
    assert not diff, "\n".join(diff)


@pytest.mark.gate
def test_stored_study_numbers_state_the_findings(stored) -> None:
    """The stored study: kane_native reproduces OpenFAST's side-to-side mean (1 %) and damping (5 %); the
    reduced model's side-to-side motion is not excited (mean 0); its own damping (kicked run) is far below
    the coupled one; restoring the tower-top rotation brings the mean back within 15 %; the stored
    verdict follows from the stored metrics."""
    full, of = _ss(stored, "full"), _ss(stored, "openfast")
    red, kick, rot = (
        _ss(stored, "reduced"),
        _ss(stored, "reduced_kicked"),
        _ss(stored, "reduced_tower_rotation"),
    )
    assert full["mean_m"] == pytest.approx(of["mean_m"], rel=0.01)
    assert full["damping"]["zeta_fit"] == pytest.approx(of["damping"]["zeta_fit"], rel=0.05)
    assert not red["excited"] and abs(red["mean_m"]) < 1e-9
    assert kick["damping"]["zeta_fit"] < 0.5 * full["damping"]["zeta_fit"]
    assert rot["mean_m"] == pytest.approx(full["mean_m"], rel=0.15)
    verdict = claim(red, kick["damping"], full)
    for key in ("mean_rel_diff", "damping_factor"):
        assert verdict[key] == pytest.approx(stored[f"claim.{key}"], rel=1e-12)
    for key in ("mean_holds", "damping_holds", "holds"):
        assert verdict[key] is stored[f"claim.{key}"]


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


@pytest.mark.gate
def test_stored_runs_give_the_stored_numbers(stored) -> None:
    """The analysis of the stored run files (reports/loss_of_dynamics/*.out.gz) reproduces study.json."""
    folder = REPO / "reports"
    if not (folder / "loss_of_dynamics" / "full.out.gz").is_file():
        pytest.skip("the study's run files are not in reports/loss_of_dynamics/")
    found = golden.study_numbers(analyse(load_runs(folder)))
    diff = golden.compare(found, stored, rtol=1e-9, atol=1e-12)
    assert not diff, "\n".join(diff)


@pytest.mark.nightly
def test_full_study_reproduces_stored_numbers(stored, tmp_path: Path) -> None:
    """The whole study (13 runs of 100 s) from scratch reproduces every stored number."""
    found = golden.study_numbers(study(tmp_path, log=lambda _msg: None))
    diff = golden.compare(found, stored, rtol=1e-5, atol=1e-9)
    assert not diff, "\n".join(diff)
