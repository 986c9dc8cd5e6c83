"""exudyn: the NREL 5MW as an independent Exudyn flexible multibody model (redundant coordinates,
FFRF reduced-order tower and blades with ElastoDyn's assumed modes, or geometrically exact beam blades)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from harness.results import Result
    from harness.run.registry import Backend, SimOptions
    from harness.spec.cases import Case
    from harness.spec.model import TurbineSpec


def _simulate(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
    from backends.exudyn.simulate import simulate

    return simulate(spec, case, options)


def _modes(spec: TurbineSpec, case: Case, **kwargs: Any) -> list[Any]:
    from backends.exudyn.modes import modes_for_case

    return modes_for_case(spec, case, **kwargs)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("exudyn")
    except PackageNotFoundError:
        return "unknown"


def backends() -> list[Backend]:
    from harness.run.registry import Backend

    return [Backend(
        name="exudyn",
        description="Exudyn 1.13 flexible multibody model: FFRF modal tower/blades "
                    "(or --option blades=beam), generalized-alpha",
        simulate=_simulate, version=_version, modes=_modes)]
