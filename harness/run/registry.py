"""The backend registry: which structural models kanewt can run.

A backend package (``backends/<name>/``) registers itself by defining ``backends() -> list[Backend]`` in
its ``__init__``; a package that does not (not implemented yet) is simply not registered. Third-party
backends can register through the ``kanewt.backends`` entry-point group with the same function.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import TYPE_CHECKING, Any

from harness.errors import KanewtError

if TYPE_CHECKING:
    from harness.results import Result
    from harness.run.capabilities import Derivation, LinearModelFn
    from harness.spec.cases import Case
    from harness.spec.model import TurbineSpec

BACKEND_PACKAGES = ("backends.kane_native", "backends.exudyn", "backends.lagrange_symbolic", "backends.reduced")


@dataclass
class SimOptions:
    """Options every backend accepts. ``progress(t, tmax)`` is called as the simulation advances."""

    progress: Callable[[float, float], None] | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class Backend:
    """A registered backend. Besides ``simulate`` it may offer ``modes(spec, case)`` (its linearized modes,
    ``kanewt modes``) and the capabilities of :mod:`harness.run.capabilities` the studies use:
    ``linear_model`` (the state matrix about an operating point) and ``derivation`` (symbolic derivations
    of its equations of motion)."""

    name: str
    description: str
    simulate: Callable[[TurbineSpec, Case, SimOptions], Result]
    version: Callable[[], str]
    modes: Callable[..., Any] | None = None
    linear_model: LinearModelFn | None = None
    derivation: Derivation | None = None


def _collect() -> tuple[dict[str, Backend], dict[str, str]]:
    found: dict[str, Backend] = {}
    broken: dict[str, str] = {}
    providers: list[tuple[str, Callable[[], list[Backend]]]] = []
    for pkg in BACKEND_PACKAGES:
        try:
            mod = importlib.import_module(pkg)
        except ModuleNotFoundError as exc:
            if exc.name == pkg:
                continue
            broken[pkg] = f"{type(exc).__name__}: {exc}"
            continue
        except Exception as exc:  # noqa: BLE001 - a broken backend must not take the others down
            broken[pkg] = f"{type(exc).__name__}: {exc}"
            continue
        fn = getattr(mod, "backends", None)
        if callable(fn):
            providers.append((pkg, fn))
    for ep in entry_points(group="kanewt.backends"):
        try:
            providers.append((ep.name, ep.load()))
        except Exception as exc:  # noqa: BLE001
            broken[ep.name] = f"{type(exc).__name__}: {exc}"
    for origin, fn in providers:
        try:
            for b in fn():
                found[b.name] = b
        except Exception as exc:  # noqa: BLE001
            broken[origin] = f"{type(exc).__name__}: {exc}"
    return found, broken


def available_backends() -> dict[str, Backend]:
    return _collect()[0]


def broken_backends() -> dict[str, str]:
    """Backend packages that exist but failed to load, with the reason."""
    return _collect()[1]


def get_backend(name: str) -> Backend:
    found, broken = _collect()
    if name in found:
        return found[name]
    names = ", ".join(sorted(found)) or "none"
    msg = f"unknown backend '{name}'; available: {names}"
    if broken:
        msg += "; failed to load: " + "; ".join(f"{k} ({v})" for k, v in broken.items())
    raise KanewtError(msg)
