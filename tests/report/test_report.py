"""The HTML reports (harness/report/): self-contained, well formed, every figure embedded, sections fed by
side files, and results reused from the store instead of rerun."""

from __future__ import annotations

import base64
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest
from click.testing import CliRunner

from harness.cli.verify import report as report_cmd
from harness.report import Entry, build_case_report, build_index
from harness.report.sections import ReportInputError, load_derivation_cost
from harness.results import Result
from harness.results.reference import load_reference
from harness.verify.tolerances import load_tolerances

CASE = "free_decay_parked"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}


class PageChecker(HTMLParser):
    """Collects tag-balance errors, src/href attributes and ids of an HTML page."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[tuple[str, tuple[int, int]]] = []
        self.errors: list[str] = []
        self.srcs: list[str] = []
        self.hrefs: list[str] = []
        self.ids: set[str] = set()
        self.tags: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        self.tags.append(tag)
        if a.get("id"):
            self.ids.add(str(a["id"]))
        for key in ("src", "href", "data", "poster", "action"):
            if key in a:
                (self.srcs if key != "href" else self.hrefs).append(str(a[key]))
        if tag not in VOID:
            self.stack.append((tag, self.getpos()))

    def handle_endtag(self, tag: str) -> None:
        if tag in VOID:
            self.errors.append(f"end tag for void element <{tag}> at {self.getpos()}")
        elif not self.stack or self.stack[-1][0] != tag:
            top = self.stack[-1] if self.stack else None
            self.errors.append(f"</{tag}> at {self.getpos()} closes {top}")
        else:
            self.stack.pop()


def check_page(path: Path) -> PageChecker:
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    p = PageChecker()
    p.feed(text)
    p.close()
    assert not p.errors, p.errors[:5]
    assert not p.stack, f"unclosed: {p.stack[:5]}"
    assert "script" not in p.tags and "link" not in p.tags and "iframe" not in p.tags
    assert not re.search(r"url\(\s*['\"]?(?!data:)", text), "CSS must not load anything"
    return p


def perturbed(ref: Result, backend: str, scale: float) -> Result:
    chans = {n: (scale * v if n in ("OoPDefl1", "TTDspFA") else v) for n, v in ref.channels.items()}
    return Result(ref.time, chans, ref.units, {
        "backend": backend, "case": ref.metadata["case"], "backend_version": "9.9", "wall_time_s": 12.0,
        "spec_hash": "e11f689f5def3dd3", "git_commit": "abc123",
        "case_settings": {"name": ref.metadata["case"], "sim": {"tmax": 60.0}}})


@pytest.fixture(scope="module")
def ref() -> Result:
    return load_reference(CASE)


def test_case_report_is_self_contained_and_well_formed(ref: Result, tmp_path: Path) -> None:
    entries = [Entry("kane_native", perturbed(ref, "kane_native", 1.00001)),
               Entry("exudyn", perturbed(ref, "exudyn", 1.3)),
               Entry("reduced", None, "unsupported", "needs module backends.reduced.aero, which does not exist")]
    rep = build_case_report(CASE, entries, tmp_path, golden_folder=tmp_path / "no-golden")
    page = check_page(rep.index)
    # every referenced resource is embedded: data: PNGs only, links are in-page anchors
    assert page.srcs and all(s.startswith("data:image/png;base64,") for s in page.srcs)
    for s in page.srcs:
        assert base64.b64decode(s.split(",", 1)[1], validate=True).startswith(PNG_MAGIC)
    assert page.hrefs and all(h.startswith("#") for h in page.hrefs)
    assert {h[1:] for h in page.hrefs} <= page.ids  # every anchor exists
    paper = load_tolerances().paper_channels
    assert {f"fig-{c}" for c in paper} <= page.ids  # one figure row per paper channel
    # one figure per paper channel plus the derivation-cost plot of the stored measured table
    # (reference/derivation/derivation_cost.json, used when the output folder has no newer one)
    assert len(page.srcs) == len(paper) + 1
    html = rep.index.read_text()
    assert 'id="derivation"' in html and "full16" in html
    # the 30 % scaled exudyn OoPDefl1 fails its 3 % NRMSE tolerance, the 1e-5 scaled kane_native one passes its
    # 1e-5 (kane_native reproduces the free decays to ~1e-8)
    fail_rows = re.findall(r'<tr class="fail">(.*?)</tr>', html)
    assert any("<td>exudyn</td><td>OoPDefl1</td><td>nrmse</td>" in r for r in fail_rows)
    assert not any("<td>kane_native</td><td>OoPDefl1</td><td>nrmse</td>" in r for r in fail_rows)
    assert "needs module backends.reduced.aero" in html
    assert rep.failed and rep.counts["fail"] >= 2  # exudyn OoPDefl1 and TTDspFA
    # runtime: OpenFAST's stored 8.0 s for 60 s (another machine) is shown with its source, never divided by;
    # the run's own 12 s wall for 60 s is 0.2 s per simulated s (tests/report/test_report_runtime.py)
    assert "Stored OpenFAST wall time (not measured here): 8 s for 60 s simulated" in html
    assert "No ratio is shown" in html and '<td class="num">0.2</td>' in html
    assert "not yet measured" in html and "not yet produced" in html
    doc = json.loads((tmp_path / CASE / "metrics.json").read_text(),
                     parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert doc["counts"] == rep.counts
    assert {e["backend"]: e["status"] for e in doc["entries"]} == {
        "kane_native": "ok", "exudyn": "ok", "reduced": "unsupported"}
    md = (tmp_path / CASE / "summary.md").read_text()
    assert md.startswith(f"# kanewt report: {CASE}") and "| exudyn | OoPDefl1 | nrmse |" in md


def test_side_sections_render_when_their_files_exist(ref: Result, tmp_path: Path) -> None:
    # the layout of harness.studies.derivation_cost: {"meta", "runs", ...}, derive_s, skipped rows short
    cost = {"meta": {"budget_s": 1800}, "runs": [
        {"method": "lagrange", "dof_set": "tower_flap", "dofs": ["TFA1", "B1F1"], "n_dof": 2, "derive_s": 0.8,
         "ops_raw": 5000, "ops_cse": 900, "status": "ok"},
        {"method": "kane", "dofs": ["TFA1", "B1F1"], "n_dof": 2, "derive_time_s": 0.3, "ops_raw": 2100,
         "ops_cse": 700, "status": "ok"},
        {"method": "lagrange", "dof_set": "all16", "dofs": [], "n_dof": 16, "status": "skipped",
         "reason": "contains a DOF set on which this method ran out of budget"}]}
    (tmp_path / "derivation_cost.json").write_text(json.dumps(cost))
    lod = {"cases": {CASE: {"note": "5-DOF reduced model", "rows": [
        {"channel": "TTDspFA", "metric": "nrmse", "reduced": 0.041, "full": 2e-8}]}}}
    (tmp_path / "loss_of_dynamics.json").write_text(json.dumps(lod))
    (tmp_path / "bench").mkdir()
    bench = {"machine_info": {"kanewt_cores": 2, "kanewt_loadavg": [0.5, 0.4, 0.3]}, "datetime": "now",
             "benchmarks": [{"name": "test_full_run[kane_native-free_decay_parked]", "fullname": "a", "group": "g",
                             "stats": {"median": 2.0, "min": 1.9, "rounds": 3},
                             "extra_info": {"case": "free_decay_parked", "simulated_s": 10.0,
                                            "ratio_group": "full_run:free_decay_parked", "baseline": True}}]}
    (tmp_path / "bench" / "bench-20260101T000000Z.json").write_text(json.dumps(bench))
    rep = build_case_report(CASE, [Entry("kane_native", perturbed(ref, "kane_native", 1.0))], tmp_path)
    page = check_page(rep.index)
    html = rep.index.read_text()
    assert "ran out of budget" in html and "tower_flap" in html and "0.18" in html  # 900 / 5000 after CSE
    assert '<td class="num">0.8</td>' in html  # derive_s read as the derivation time
    assert "derivation cost" in [alt for alt in re.findall(r'alt="([^"]*)"', html)]
    assert "5-DOF reduced model" in html and "0.041" in html
    # the pytest-benchmark suite run is listed without a ratio to the stored OpenFAST time (another machine)
    assert "bench-20260101T000000Z.json" in html and '<td class="num">1.9</td>' in html
    assert "x faster than OpenFAST" not in html
    assert len(page.srcs) == len(load_tolerances().paper_channels) + 1


def test_malformed_derivation_cost_names_the_run(tmp_path: Path) -> None:
    p = tmp_path / "derivation_cost.json"
    p.write_text(json.dumps({"runs": [{"method": "kane", "n_dof": 1, "status": "ok"},
                                      {"method": "kane", "dofs": [], "n_dof": 2, "ops_raw": 1}]}))
    with pytest.raises(ReportInputError, match="run 1 lacks key.*status"):
        load_derivation_cost(p)
    p.write_text(json.dumps([{"method": "kane", "n_dof": 2, "status": "ok", "ops_cse": "many"}]))
    with pytest.raises(ReportInputError, match="run 0: 'ops_cse' must be a number or null"):
        load_derivation_cost(p)
    assert load_derivation_cost(tmp_path / "absent.json") is None


def test_loss_of_dynamics_study_is_rendered(ref: Result, tmp_path: Path) -> None:
    # the schema of harness.studies.loss_of_dynamics (abridged to the keys the report shows)
    ss = {"mean_m": -0.012, "std_m": 0.004, "excited": True, "dominant_freq_hz": 0.31,
          "damping": {"zeta_fit": 0.011, "zeta_logdec": 0.012}, "note": ""}
    study = {"schema": "kanewt-loss-of-dynamics-1", "case": CASE, "window_s": [20, 100],
             "paper_channels": ["TTDspSS"],
             "models": {"full": {"label": "kane_native 16 DOF", "change": "none", "ttdspss": ss},
                        "reduced": {"label": "5-DOF reduced", "change": "literature model",
                                    "ttdspss": dict(ss, mean_m=-0.0003, damping=None, note="not excited")}},
             "nrmse": {"reduced_vs_full": {"TTDspSS": 0.47}, "full_vs_openfast": {"TTDspSS": 0.0004}},
             "claim": {"mean_rel_diff": 0.97, "holds": True},
             "ablations": [{"key": "no_yaw", "label": "no yaw DOF", "change": "YawDOF off",
                            "delta": {"mean_rel": 0.02, "freq_rel": None, "zeta_rel": -0.1}}],
             "mechanism": {"findings": ["the rotor torque sets the side-to-side mean"]}}
    (tmp_path / "loss_of_dynamics.json").write_text(json.dumps(study))
    rep = build_case_report(CASE, [Entry("kane_native", perturbed(ref, "kane_native", 1.0))], tmp_path)
    check_page(rep.index)
    html = rep.index.read_text()
    for text in ("5-DOF reduced", "not excited", "0.47", "reduced_vs_full", "no yaw DOF",
                 "the rotor torque sets the side-to-side mean", "mean_rel_diff"):
        assert text in html, text
    study["case"] = "rated_steady"  # a study of another case is not shown here
    (tmp_path / "loss_of_dynamics.json").write_text(json.dumps(study))
    rep = build_case_report(CASE, [Entry("kane_native", perturbed(ref, "kane_native", 1.0))], tmp_path)
    assert "the study is about rated_steady" in rep.index.read_text()


def test_index_links_every_case_report(tmp_path: Path) -> None:
    for case in ("free_decay_parked", "free_decay_spinning"):
        r = load_reference(case)
        build_case_report(case, [Entry("kane_native", perturbed(r, "kane_native", 1.0))], tmp_path)
    page = check_page(build_index(tmp_path))
    assert sorted(page.hrefs) == ["free_decay_parked/index.html", "free_decay_spinning/index.html"]
    assert all((tmp_path / h).is_file() for h in page.hrefs)


def test_report_command_reuses_stored_results(tmp_path: Path) -> None:
    runner = CliRunner()
    args = ["--case", CASE, "--backends", "kane_native", "--tmax", "2", "--out", str(tmp_path / "reports"),
            "--store", str(tmp_path / "store")]
    first = runner.invoke(report_cmd, args)
    assert first.exit_code == 0, first.output
    assert "running kane_native on free_decay_parked" in first.output
    records = list((tmp_path / "store" / "results").glob("*.json"))
    assert len(records) == 1
    stamp = records[0].stat().st_mtime_ns
    second = runner.invoke(report_cmd, args)
    assert second.exit_code == 0 and "running" not in second.output
    assert records[0].stat().st_mtime_ns == stamp
    html = (tmp_path / "reports" / CASE / "index.html").read_text()
    assert "cached result" in html and records[0].stem in html  # the store key is in the provenance
    # a different case setting is a different key: --no-run finds nothing stored for it
    third = runner.invoke(report_cmd, args[:-4] + ["--tmax", "3", "--no-run"] + args[-4:])
    assert third.exit_code == 0, third.output
    doc = json.loads((tmp_path / "reports" / CASE / "metrics.json").read_text())
    assert doc["entries"] == [{"backend": "kane_native", "status": "missing",
                               "message": "not in the results store (run without --no-run)"}]
    check_page(tmp_path / "reports" / "index.html")
