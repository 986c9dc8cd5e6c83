"""lagrange_symbolic: the turbine derived symbolically by Euler-Lagrange and by Kane's method.

Two registered backends run the same cases from one shared kinematic description
(:mod:`.kinematics`): ``lagrange_symbolic`` (structured Euler-Lagrange in symengine by default;
``--option method=lagrange`` for sympy's LagrangesMethod) and ``kane_symbolic`` (Jacobian Kane in
symengine by default; ``--option method=kane`` for sympy's KanesMethod). ``lagrange_symbolic`` also offers
the four derivations to the derivation-cost study (:mod:`harness.studies.derivation_cost`, ``kanewt study
derive``) as its ``derivation`` capability: one derivation is measured in a fresh process by :mod:`.worker`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from harness.run.registry import Backend


def backends() -> list[Backend]:
    from backends.lagrange_symbolic.derive import METHODS, PAIRS
    from backends.lagrange_symbolic.dofsets import CI_SETS, DOF_SETS, resolve_dofs
    from backends.lagrange_symbolic.labour import labour
    from backends.lagrange_symbolic.scope import SCOPE
    from harness.results import kanewt_version
    from harness.run.capabilities import Derivation
    from harness.run.registry import Backend

    derivation = Derivation(methods=METHODS, pairs=PAIRS, dof_sets=DOF_SETS, ci_sets=CI_SETS,
                            resolve_dofs=resolve_dofs, worker="backends.lagrange_symbolic.worker", labour=labour)

    def campbell(backend: str, method: str, allowed: tuple[str, ...]):
        def run(spec, case, rpms, n_azimuth=36, *, options=None):
            from backends.lagrange_symbolic.campbell import campbell_function

            return campbell_function(backend, method, allowed)(spec, case, rpms, n_azimuth, options=options)

        return run

    def lagrange(spec, case, options):
        from backends.lagrange_symbolic.simulate import simulate_case

        return simulate_case(spec, case, "lagrange_symbolic", "lagrange_se", ("lagrange", "lagrange_se"), options)

    def kane(spec, case, options):
        from backends.lagrange_symbolic.simulate import simulate_case

        return simulate_case(spec, case, "kane_symbolic", "kane_se", ("kane", "kane_se"), options)

    return [
        Backend(name="lagrange_symbolic",
                description="ElastoDyn-class model derived symbolically by Euler-Lagrange (symengine or sympy)",
                simulate=lagrange, version=kanewt_version, derivation=derivation, scope=SCOPE,
                campbell=campbell("lagrange_symbolic", "lagrange_se", ("lagrange", "lagrange_se"))),
        Backend(name="kane_symbolic",
                description="ElastoDyn-class model derived symbolically by Kane's method (symengine or sympy)",
                simulate=kane, version=kanewt_version, scope=SCOPE,
                campbell=campbell("kane_symbolic", "kane_se", ("kane", "kane_se"))),
    ]
