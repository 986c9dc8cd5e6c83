"""The backend registry: which structural models kanewt can run.

A backend package (``backends/<name>/``) registers itself by defining ``backends() -> list[Backend]`` in
its ``__init__``; a package that does not (not implemented yet) is simply not registered. Third-party
backends can register through the ``kanewt.backends`` entry-point group with the same function.

Backend options (``kanewt simulate --option KEY=VALUE``) arrive as strings (or typed values from Python) in
:attr:`SimOptions.extra`; a backend declares what it accepts as :class:`Option` records and reads them
through :meth:`SimOptions.checked`, which fills in the defaults, converts the values and refuses unknown
options and bad values with a :class:`~harness.errors.CaseError` naming the backend, the option and what is
allowed.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness.errors import CaseError, KanewtError

if TYPE_CHECKING:
    from harness.results import Result
    from harness.run.capabilities import Derivation, LinearModelFn, SimulationScope
    from harness.spec.cases import Case
    from harness.spec.model import TurbineSpec

BACKEND_PACKAGES = ("backends.kane_native", "backends.exudyn", "backends.lagrange_symbolic", "backends.reduced",
                    "backends.openfast")


_TRUE, _FALSE = ("true", "yes", "1"), ("false", "no", "0")


@dataclass(frozen=True)
class Option:
    """One backend option: its default, whose type (str, bool, int or float) is the option's type, and what
    it accepts: ``choices`` for a string option, an inclusive range ``[low, high]`` for a number. A boolean
    accepts true/false, yes/no, 1/0 (any case) or a Python bool."""

    default: str | bool | int | float
    choices: tuple[str, ...] = ()
    low: float | None = None
    high: float | None = None

    def allowed(self) -> str:
        """What the option accepts, in words (for error messages)."""
        if isinstance(self.default, bool):
            return "true or false"
        if self.choices:
            quoted = [repr(c) for c in self.choices]
            return quoted[0] if len(quoted) == 1 else f"{', '.join(quoted[:-1])} or {quoted[-1]}"
        kind = "an integer" if isinstance(self.default, int) else "a number"
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        return f"{kind} in [{lo}, {hi}]"

    def convert(self, value: Any) -> str | bool | int | float:
        """``value`` as the option's type; ValueError when it is not one of the allowed values."""
        if isinstance(self.default, bool):
            text = str(value).strip().lower()
            if text not in _TRUE + _FALSE:
                raise ValueError(value)
            return text in _TRUE
        if isinstance(self.default, int | float):
            if isinstance(value, bool):
                raise ValueError(value)
            number = int(value) if isinstance(self.default, int) else float(value)
            if not math.isfinite(number) or (self.low is not None and number < self.low) or \
                    (self.high is not None and number > self.high):
                raise ValueError(value)
            return number
        text = str(value)
        if self.choices and text not in self.choices:
            raise ValueError(value)
        return text


@dataclass
class SimOptions:
    """Options every backend accepts. ``progress(t, tmax)`` is called as the simulation advances;
    ``extra`` holds the backend's own options (see :meth:`checked`).

    ``output_dir`` is the run's output folder: files a backend writes beside its result (a controller DLL's
    debug files, ``<output_dir>/<output_stem>.RO.dbg`` for ROSCO) go there, named after ``output_stem``
    (default: the case name); ``kanewt simulate --out X.out`` passes X's folder and stem. Without an
    ``output_dir`` (a run in memory) such files go to a temporary folder that is deleted after the run.
    """

    progress: Callable[[float, float], None] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    output_dir: Path | None = None
    output_stem: str | None = None

    def checked(self, backend: str, allowed: Mapping[str, Option]) -> dict[str, Any]:
        """Every option of ``allowed`` with its value from :attr:`extra` (converted) or its default.

        Raises :class:`CaseError` naming ``backend`` for an option not in ``allowed`` (listing the known
        ones) and for a value the option does not accept (saying what it accepts)."""
        unknown = sorted(set(self.extra) - set(allowed))
        if unknown:
            raise CaseError(f"{backend}: unknown option(s) {', '.join(unknown)}; known: {', '.join(allowed)}")
        values: dict[str, Any] = {}
        for name, option in allowed.items():
            if name not in self.extra:
                values[name] = option.default
                continue
            try:
                values[name] = option.convert(self.extra[name])
            except (TypeError, ValueError):
                raise CaseError(f"{backend}: option {name} must be {option.allowed()}, "
                                f"found {self.extra[name]!r}") from None
        return values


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
    #: ``campbell(spec, case, rpms, n_azimuth, options=None) -> [[CampbellMode, ...] per rpm]``: the modes of the
    #: periodic linearization after MBC3 (``harness.run.campbell``); ``None``: the backend cannot do it.
    campbell: Callable[..., list[list[Any]]] | None = None
    linear_model: LinearModelFn | None = None
    derivation: Derivation | None = None
    #: which cases ``simulate`` runs (:class:`harness.run.capabilities.SimulationScope`, each limit with its
    #: reason); ``None``: every case.
    scope: SimulationScope | None = None
    #: ``fingerprint(spec, case) -> str``: what determines the backend's results besides the turbine, the case and
    #: :attr:`version`, for the key of the results store (:func:`harness.run.store.make_task`). ``None``: the
    #: source files of the backend's package and of the harness modules every backend builds on
    #: (:data:`harness.run.store.SIMULATION_SOURCES`), so that any edit of a model recomputes its results. A
    #: backend whose results do not depend on kanewt's physics (``openfast``: a deck run by an external program)
    #: declares its own, so that it is not recomputed when another backend's code changes.
    fingerprint: Callable[[TurbineSpec, Case], str] | None = None
    #: ``unavailable() -> str | None``: why the backend cannot run on this machine (an external program it drives
    #: is missing), or None when it can. A matrix's ``"*"`` leaves such a backend out, saying why; naming it
    #: explicitly still runs it (and fails with that reason). ``None``: always available.
    unavailable: Callable[[], str | None] | None = None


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
