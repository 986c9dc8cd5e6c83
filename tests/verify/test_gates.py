"""Regression gates: every registered backend x every case in reference/tolerances.toml, against the OpenFAST
reference (tolerances) and against the stored golden metrics (drift). The reference is found through the
reference library (:func:`harness.results.library.load_reference`: ``$KANEWT_REFS``, the package data,
``../shared``) for the case's turbine and physics: the embedded turbine and the built-in case, or the turbine
and case file the tolerance file declares for the case (the WindPACT 1.5 MW cases,
:func:`harness.run.inputs.case_inputs`); a case whose reference is not there (``../shared`` absent) is skipped.

The default run simulates each pair over the case's ``ci_tmax`` (a backend the case's ``nightly_only`` names
runs that record only under ``nightly``) (20 s for the free decays, rated_steady and the
ROSCO/turbulence cases, the whole 10 s of rigid_rated_aero); checks whose window does not fit that record
(20..100 s) are evaluated by the ``nightly`` variants, which simulate the full case. A case of the tolerance
file is a built-in case or, by name, a reference of the library with its ``case.json``
(:func:`harness.results.library.find_case`: the shared ``../shared/reference/openfast/<case>/case.json`` with
its wind, DLL input and Cp files). The pairs are the (backend, case) pairs the tolerance file declares checks
for; one is skipped, with the reason, only when the case's reference folder is absent (no ``../shared``) or
the case calls ROSCO and ROSCO is not installed (external programs); any other error fails, a backend that
cannot run a declared case (``NotImplementedError``) too. A backend package that fails to load because of
kanewt's own code fails :func:`test_every_backend_package_loads` (a missing external program may still leave
it out). Run all of them with ``pytest -m gate``.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable

import pytest

from harness.errors import CaseError
from harness.physics.controller.errors import ControllerLoadError
from harness.physics.controller.rosco import find_rosco
from harness.results import Result
from harness.results.library import load_reference
from harness.run.inputs import case_inputs
from harness.run.registry import BACKEND_PACKAGES, available_backends
from harness.run.store import classify_exception
from harness.spec.case_parts import ROSCO
from harness.spec.cases import Case, builtin_case_names
from harness.spec.model import TurbineSpec
from harness.verify.compare import Comparison, compare
from harness.verify.golden import drift_outcomes
from harness.verify.tolerances import load_tolerances

Simulated = Callable[[str, str, float], Result]

TOL = load_tolerances()
#: Every (registered backend, case) the tolerance file declares checks for: a pair without checks is no gate.
PAIRS = [(b, c) for b in sorted(available_backends()) for c in sorted(TOL.cases) if TOL.case(c).checks_for(b)]
IDS = [f"{b}-{c}" for b, c in PAIRS]
#: The default-run pairs; those the tolerance file leaves to the nightly run (``nightly_only``) carry its marker.
CI_PAIRS = [pytest.param(b, c, id=f"{b}-{c}", marks=[pytest.mark.nightly] if TOL.case(c).ci_gate_is_nightly(b) else [])
            for b, c in PAIRS]


@functools.cache
def _inputs(case_name: str) -> tuple[TurbineSpec, Case] | str:
    """The turbine and case of the tolerance file's ``case_name`` (declared with its own turbine, built in, or a
    library reference's case.json), or why it is not available here (a shared reference without ``../shared``;
    ROSCO not installed)."""
    try:
        spec, case = case_inputs(case_name, TOL)
    except CaseError as exc:
        if case_name in builtin_case_names():
            raise
        return f"reference case {case_name} not available: {exc}"
    if case.control.uses_dll and case.control.dll == ROSCO:
        try:
            find_rosco()
        except ControllerLoadError as exc:
            return f"{case_name} needs the ROSCO controller: {exc}"
    return spec, case


@functools.cache
def _run(backend: str, case_name: str, tmax: float, simulated: Simulated) -> Result | str:
    """The result of ``backend`` on ``case_name`` over ``tmax`` s, or why it cannot run (one simulation per
    session, shared with the backend tests through the ``simulated`` fixture of ``tests/conftest.py``)."""
    found = _inputs(case_name)
    if isinstance(found, str):
        return found
    try:
        return simulated(backend, case_name, tmax)
    except Exception as exc:  # noqa: BLE001 - a declared pair must run: "unsupported" fails as well
        status, message = classify_exception(exc)
        if status == "unsupported":
            pytest.fail(f"the tolerance file declares checks of {backend} on {case_name}, but it cannot run it: "
                        f"{message}")
        raise


@pytest.mark.parametrize("package", BACKEND_PACKAGES)
def test_every_backend_package_loads(package: str) -> None:
    """Each backend package imports and registers its backends; only a missing external module (not
    ``harness`` or ``backends``) may keep it out, as a skip."""
    try:
        module = importlib.import_module(package)
    except ModuleNotFoundError as exc:
        if (exc.name or "").split(".")[0] in ("harness", "backends"):
            raise
        pytest.skip(f"{package} needs {exc.name}, which is not installed")
    assert [b.name for b in module.backends()]


@functools.cache
def _compare(backend: str, case_name: str, variant: str, simulated: Simulated) -> tuple[Comparison, Result]:
    ct = TOL.case(case_name)
    if not ct.checks_for(backend):
        pytest.skip(f"no tolerances declared for {backend} on {case_name} in {TOL.path}")
    found = _inputs(case_name)
    if isinstance(found, str):
        pytest.skip(found)
    spec, case = found
    try:
        ref = load_reference(case_name, spec, case.to_dict())  # user folders, package, shared
    except CaseError as exc:
        pytest.skip(str(exc))
    tmax = ct.ci_tmax if variant == "ci" and ct.ci_tmax else case.sim.tmax
    result = _run(backend, case_name, tmax, simulated)
    if isinstance(result, str):
        pytest.skip(result)
    comp = compare(result, ref, case=case_name, backend=backend, tolerances=TOL, info_channels=[])
    return comp, result


def _gate(backend: str, case_name: str, variant: str, simulated: Simulated) -> None:
    comp, _ = _compare(backend, case_name, variant, simulated)
    evaluated = [o for o in comp.checks if o.status != "skip"]
    assert evaluated, f"no check of {backend} on {case_name} fits a {comp.record[1]:g} s record"
    failed = comp.failures
    assert not failed, f"{len(failed)} of {len(evaluated)} checks failed:\n" + "\n".join(
        o.describe() for o in failed)


def _drift(backend: str, case_name: str, variant: str, simulated: Simulated) -> None:
    comp, result = _compare(backend, case_name, variant, simulated)
    outcomes = drift_outcomes(comp, result, TOL)
    if isinstance(outcomes, str):
        pytest.skip(outcomes)
    failed = [o for o in outcomes if o.status == "fail"]
    assert outcomes and not failed, f"{len(failed)} of {len(outcomes)} metrics drifted from golden:\n" + "\n".join(
        o.describe() for o in failed)


@pytest.mark.gate
@pytest.mark.parametrize(("backend", "case_name"), CI_PAIRS)
def test_gate_ci(backend: str, case_name: str, simulated: Simulated) -> None:
    """Tolerances over the default-run record (``ci_tmax``)."""
    _gate(backend, case_name, "ci", simulated)


@pytest.mark.gate
@pytest.mark.parametrize(("backend", "case_name"), CI_PAIRS)
def test_drift_ci(backend: str, case_name: str, simulated: Simulated) -> None:
    """Golden metrics of the default-run record."""
    _drift(backend, case_name, "ci", simulated)


@pytest.mark.gate
@pytest.mark.nightly
@pytest.mark.parametrize(("backend", "case_name"), PAIRS, ids=IDS)
def test_gate_full(backend: str, case_name: str, simulated: Simulated) -> None:
    """Tolerances over the full-length case (all windows, 20..100 s included)."""
    _gate(backend, case_name, "full", simulated)


@pytest.mark.gate
@pytest.mark.nightly
@pytest.mark.parametrize(("backend", "case_name"), PAIRS, ids=IDS)
def test_drift_full(backend: str, case_name: str, simulated: Simulated) -> None:
    """Golden metrics of the full-length case."""
    _drift(backend, case_name, "full", simulated)
