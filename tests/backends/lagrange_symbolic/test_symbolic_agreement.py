"""Euler-Lagrange and Kane derivations of the same description give the same M and f (1e-10 relative).

Default run: the symengine pair on every DOF set up to tower_yaw_drivetrain plus the flap and full sets,
sympy's KanesMethod and LagrangesMethod on the sets they derive in seconds; the codegen path with one
symengine cse equals the direct translation. Nightly: every method on every set within its budget
(fresh processes, the saved casadi functions compared).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from backends.lagrange_symbolic.compare import random_states, relative_errors
from backends.lagrange_symbolic.constants import constant_values
from backends.lagrange_symbolic.dofsets import DOF_SETS
from backends.lagrange_symbolic.numeric import constant_values_names, derive_numeric, load_or_derive
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec

TOL = 1e-10
N_STATES = 50


@functools.lru_cache(maxsize=1)
def _p() -> np.ndarray:
    vals = constant_values(turbine_parameters(default_spec()))
    return np.array([vals[k] for k in constant_values_names()])


@functools.cache
def _function(method: str, set_name: str, symengine_cse: bool = False):
    if symengine_cse:
        return derive_numeric(method, DOF_SETS[set_name], symengine_cse=True)[0].function
    return load_or_derive(method, DOF_SETS[set_name])[0]   # derived once per test run (conftest cache)


def _worst(fa, fb, set_name: str) -> tuple[float, float]:
    p = _p()
    worst_m = worst_f = 0.0
    for q, u in random_states(DOF_SETS[set_name], N_STATES, seed=11):
        ma, fva = (np.array(x) for x in fa(q, u, p))
        mb, fvb = (np.array(x) for x in fb(q, u, p))
        em, ef = relative_errors(ma, fva.ravel(), mb, fvb.ravel())
        worst_m, worst_f = max(worst_m, em), max(worst_f, ef)
    return worst_m, worst_f


# full16 (all 16 DOFs, the costliest derivation: ~35 s of CPU) runs under nightly, beside
# test_every_method_that_derives_a_set_agrees; the default run holds the same identity on the seven smaller sets.
@pytest.mark.parametrize("set_name", ["tfa1", "tower1", "reduced", "tower", "tower_yaw", "tower_yaw_drivetrain",
                                      "flap1", pytest.param("full16", marks=pytest.mark.nightly)])
def test_symengine_lagrange_equals_symengine_kane(set_name):
    em, ef = _worst(_function("lagrange_se", set_name), _function("kane_se", set_name), set_name)
    assert em <= TOL and ef <= TOL, (em, ef)


# sympy.physics.mechanics is slow (~25 s of CPU for Lagrange on tfa1 or Kane on tower1): the default run checks
# its Kane on tfa1, nightly the other two (and every method on every set, below).
@pytest.mark.parametrize(("method", "set_name"), [("kane", "tfa1"),
                                                  pytest.param("lagrange", "tfa1", marks=pytest.mark.nightly),
                                                  pytest.param("kane", "tower1", marks=pytest.mark.nightly)])
def test_sympy_mechanics_equals_symengine_kane(method, set_name):
    em, ef = _worst(_function(method, set_name), _function("kane_se", set_name), set_name)
    assert em <= TOL and ef <= TOL, (em, ef)


def test_cse_codegen_equals_direct_translation():
    """The cost-measurement code path (one symengine.cse, then casadi) computes the same M and f as the
    direct DAG translation used by the simulation backends."""
    em, ef = _worst(_function("lagrange_se", "tower_yaw_drivetrain", True),
                    _function("lagrange_se", "tower_yaw_drivetrain"), "tower_yaw_drivetrain")
    assert em <= 1e-13 and ef <= 1e-13, (em, ef)


def test_the_comparison_detects_a_wrong_model():
    """A model with a different DOF set's physics (yaw spring off) is flagged far above the tolerance."""
    from backends.lagrange_symbolic.codegen import direct_casadi
    from backends.lagrange_symbolic.derive import derive

    der = derive("kane_se", DOF_SETS["tower_yaw"], yaw_spring=False)
    other = direct_casadi(der.m, der.f, der.dofs, constant_values_names()).function
    em, ef = _worst(other, _function("kane_se", "tower_yaw"), "tower_yaw")
    assert em <= TOL and ef > 1e-3


@pytest.mark.nightly
@pytest.mark.parametrize("set_name", list(DOF_SETS))
def test_every_method_that_derives_a_set_agrees(set_name, tmp_path):
    """Nightly: each of the four methods in a fresh process with the 30 min budget; all that finish
    agree with each other at 50 states."""
    import casadi as ca

    from backends.lagrange_symbolic.derive import METHODS
    from harness.studies.derivation_cost.measure import run_one, symbolic_derivation

    funs = {}
    for m in METHODS:
        path = tmp_path / f"{m}.casadi"
        rec = run_one(symbolic_derivation(), m, set_name, budget_s=1800.0, save=path)
        if rec["status"] == "ok":
            funs[m] = ca.Function.load(str(path))
    if len(funs) < 2:
        pytest.skip(f"fewer than two methods derived {set_name} within the budget: {sorted(funs)}")
    names = sorted(funs)
    for other in names[1:]:
        em, ef = _worst(funs[other], funs[names[0]], set_name)
        assert em <= TOL and ef <= TOL, (other, names[0], em, ef)
