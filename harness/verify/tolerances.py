"""The tolerance file ``reference/tolerances.toml``: which metric of which channel must stay within what.

One file serves ``kanewt compare``, the reports, ``kanewt nightly`` and the pytest gates. Its format is
documented at the top of the file itself; in short, a case lists *checks*::

    [[case.rated_steady.check]]
    backends = ["kane_native"]          # or ["*"]
    channels = ["OoPDefl1", "Q_*"]      # names or fnmatch patterns, resolved against the reference
    exclude = ["Q_GeAz"]                # optional
    min_ref_range = 0.005               # optional: reference max - min over its whole record
    metric = "nrmse"
    tol = 0.02                          # |value| <= tol   (or: min = 0.99 for value >= min)
    window = [20.0, 100.0]              # "full", [t0, t1] (s) or { last = T }

Shared lists of checks live in ``[[checkset.NAME.check]]`` and are pulled into a case with
``checksets = ["NAME"]``. A case's ``ci_tmax`` is the record of its default-run gates; ``nightly_only`` lists
the backends (or ``"*"``) whose default-run gates on it run only under the ``nightly`` marker. ``[drift]``
holds the golden-metric drift tolerances, ``[openfast]`` the stored OpenFAST wall times, ``[paper]`` the report
channels (the paper's Figs 6-11).

A case is by default the built-in case of its name on the embedded turbine; a case of another turbine names
it (``spec``: a kanewt turbine folder or ``turbine.toml``; or ``deck``: an OpenFAST ``.fst``) and its case
file (``case_file``; with a deck and no case file, the deck's own case), paths relative to the tolerance file
(:func:`harness.run.inputs.declared_inputs` builds them).
"""

from __future__ import annotations

import fnmatch
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from harness.errors import KanewtError

__all__ = [
    "FORMAT",
    "METRICS",
    "HIGHER_IS_BETTER",
    "TolerancesError",
    "Window",
    "Check",
    "CaseTolerances",
    "Tolerances",
    "default_tolerance_path",
    "load_tolerances",
    "window_label",
]

#: Value of the top-level ``format`` key.
FORMAT = "kanewt-tolerances-1"

#: Metric names a check may use (computed by :mod:`harness.verify.compare`).
METRICS = ("nrmse", "rms_error", "max_abs_error", "mean_error", "std_error", "correlation", "mean_rel_error",
           "dominant_peak_rel_error", "peak_freq_rel_error", "decay_freq_rel_error", "decay_zeta_error",
           "del_rel_error")

#: Metrics for which a bound is a lower bound (``min = ...``).
HIGHER_IS_BETTER = ("correlation",)

#: Case kinds: ``free_decay`` adds the decay metrics; ``turbulent`` makes the report show Welch PSDs and the
#: DEL table (as does a case whose ``[wind] type`` is ``"turbsim"``); ``operating`` is the default.
_CASE_KINDS = ("free_decay", "operating", "turbulent")
_CHECK_KEYS = ("backends", "channels", "exclude", "min_ref_range", "metric", "tol", "min", "window", "note")
_CASE_KEYS = ("kind", "ci_tmax", "nightly_only", "spectrum_window", "checksets", "check", "spec", "deck",
              "case_file")


class TolerancesError(KanewtError):
    """The tolerance file is malformed (message names the file and the offending entry)."""


@dataclass(frozen=True)
class Window:
    """A comparison window: ``kind`` is ``"full"``, ``"range"`` (``t0..t1`` s) or ``"last"`` (``span`` s)."""

    kind: str
    t0: float = 0.0
    t1: float = 0.0
    span: float = 0.0

    def resolve(self, start: float, end: float) -> tuple[float, float] | str:
        """The window inside a record spanning ``[start, end]`` s, or the reason it does not fit."""
        tol = 1e-6 * max(1.0, abs(end))
        if self.kind == "full":
            return (start, end)
        if self.kind == "last":
            if self.span > end - start + tol:
                return f"window 'last {self.span:g} s' is longer than the record [{start:g}, {end:g}] s"
            return (max(start, end - self.span), end)
        if self.t0 < start - tol or self.t1 > end + tol:
            return f"window [{self.t0:g}, {self.t1:g}] s is outside the record [{start:g}, {end:g}] s"
        return (self.t0, self.t1)

    def __str__(self) -> str:
        if self.kind == "full":
            return "full"
        if self.kind == "last":
            return f"last {self.span:g} s"
        return f"{self.t0:g}..{self.t1:g} s"


def window_label(t0: float, t1: float) -> str:
    """Compact label ``"t0:t1"`` of a resolved window (s), used as a JSON key."""
    return f"{t0:g}:{t1:g}"


@dataclass(frozen=True)
class Check:
    """One declared tolerance (before channel patterns are resolved)."""

    backends: tuple[str, ...]
    channels: tuple[str, ...]
    metric: str
    bound: float
    lower: bool  # True: value >= bound; False: |value| <= bound
    window: Window
    exclude: tuple[str, ...] = ()
    min_ref_range: float | None = None
    note: str = ""
    origin: str = ""  # where in the file it was declared

    def applies_to(self, backend: str) -> bool:
        return "*" in self.backends or backend in self.backends

    def resolve_channels(self, ref_channels: Sequence[str], ref_range: Mapping[str, float]) -> list[str]:
        """The reference channels this check covers, in reference order for patterns.

        Explicit (pattern-free) names are kept even if the reference lacks them, so a missing channel
        shows up as a failure instead of silently disappearing.
        """
        out: list[str] = []
        for pat in self.channels:
            if any(ch in pat for ch in "*?["):
                hits = [c for c in ref_channels if fnmatch.fnmatchcase(c, pat)]
            else:
                hits = [pat]
            for c in hits:
                if c in out or any(fnmatch.fnmatchcase(c, ex) for ex in self.exclude):
                    continue
                if self.min_ref_range is not None and c in ref_range and ref_range[c] < self.min_ref_range:
                    continue
                out.append(c)
        return out

    def passes(self, value: float) -> bool:
        """Whether ``value`` satisfies the bound (NaN never does)."""
        if not math.isfinite(value):
            return False
        return value >= self.bound if self.lower else abs(value) <= self.bound

    @property
    def bound_text(self) -> str:
        return f">= {self.bound:g}" if self.lower else f"<= {self.bound:g}"


@dataclass(frozen=True)
class CaseTolerances:
    """Everything the tolerance file says about one case."""

    name: str
    kind: str
    ci_tmax: float | None
    spectrum_window: Window
    checks: tuple[Check, ...]
    spec_path: str | None = None     # the turbine (kanewt folder/toml), absolute; None: the embedded one
    deck_path: str | None = None     # or an OpenFAST deck, absolute
    case_path: str | None = None     # the case file, absolute; None: the built-in case (or the deck's own)
    #: backends (or ``"*"``) whose default-run gates (the ``ci_tmax`` record) on this case are left to the
    #: nightly run (``pytest -m nightly``): an expensive backend on a long case keeps the default run cheap
    nightly_only: tuple[str, ...] = ()

    @property
    def declares_inputs(self) -> bool:
        """Whether the file names this case's turbine or case file (else: built-in case, embedded turbine)."""
        return any(p is not None for p in (self.spec_path, self.deck_path, self.case_path))

    def checks_for(self, backend: str) -> list[Check]:
        return [c for c in self.checks if c.applies_to(backend)]

    def ci_gate_is_nightly(self, backend: str) -> bool:
        """Whether ``backend``'s default-run (``ci_tmax``) gates on this case run only under ``nightly``."""
        return "*" in self.nightly_only or backend in self.nightly_only

    def backends(self) -> list[str]:
        """Backend names explicitly named by this case's checks (``*`` excluded)."""
        seen: list[str] = []
        for c in self.checks:
            for b in c.backends:
                if b != "*" and b not in seen:
                    seen.append(b)
        return seen


@dataclass(frozen=True)
class Tolerances:
    """The parsed tolerance file."""

    path: str
    paper_channels: tuple[str, ...]
    cases: dict[str, CaseTolerances]
    drift: dict[str, float] = field(default_factory=dict)
    openfast_walltime_s: dict[str, float] = field(default_factory=dict)
    openfast_simulated_s: dict[str, float] = field(default_factory=dict)
    #: Where and when the stored OpenFAST wall times were measured (``[openfast] source``).
    openfast_source: str | None = None

    def case(self, name: str) -> CaseTolerances:
        """The tolerances of case ``name``; a case not in the file has no checks."""
        if name in self.cases:
            return self.cases[name]
        return CaseTolerances(name=name, kind="operating", ci_tmax=None, spectrum_window=Window("full"),
                              checks=())

    def drift_tolerance(self, metric: str) -> float:
        """Allowed ``|metric - golden|``."""
        return float(self.drift.get(metric, self.drift.get("default", 0.0)))

    def openfast_seconds_per_simulated_second(self, case: str) -> float | None:
        """OpenFAST wall time per simulated second for ``case`` (s/s), if stored."""
        wall = self.openfast_walltime_s.get(case)
        sim = self.openfast_simulated_s.get(case)
        if wall is None or not sim:
            return None
        return wall / sim


# ================================================================================= parsing
def _fail(path: str, where: str, msg: str) -> TolerancesError:
    return TolerancesError(f"{path}: {where}: {msg}")


def _str_list(path: str, where: str, key: str, value: Any) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) and v for v in value):
        raise _fail(path, where, f"'{key}' must be a non-empty list of strings, found {value!r}")
    return tuple(value)


def _number(path: str, where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(path, where, f"'{key}' must be a finite number, found {value!r}")
    return float(value)


def _window(path: str, where: str, value: Any) -> Window:
    if value == "full":
        return Window("full")
    if isinstance(value, list) and len(value) == 2:
        t0 = _number(path, where, "window[0]", value[0])
        t1 = _number(path, where, "window[1]", value[1])
        if not t1 > t0 >= 0:
            raise _fail(path, where, f"'window' [{t0:g}, {t1:g}] must satisfy 0 <= t0 < t1")
        return Window("range", t0=t0, t1=t1)
    if isinstance(value, dict) and set(value) == {"last"}:
        span = _number(path, where, "window.last", value["last"])
        if span <= 0:
            raise _fail(path, where, f"'window.last' must be positive, found {span:g}")
        return Window("last", span=span)
    raise _fail(path, where, f"'window' must be \"full\", [t0, t1] or {{ last = T }}, found {value!r}")


def _check(path: str, where: str, doc: Any) -> Check:
    if not isinstance(doc, dict):
        raise _fail(path, where, "a check must be a table")
    unknown = sorted(set(doc) - set(_CHECK_KEYS))
    if unknown:
        raise _fail(path, where, f"unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_CHECK_KEYS)}")
    for key in ("backends", "channels", "metric", "window"):
        if key not in doc:
            raise _fail(path, where, f"missing '{key}'")
    metric = doc["metric"]
    if metric not in METRICS:
        raise _fail(path, where, f"unknown metric {metric!r}; known: {', '.join(METRICS)}")
    if ("tol" in doc) == ("min" in doc):
        raise _fail(path, where, "give exactly one of 'tol' (|value| <= tol) or 'min' (value >= min)")
    lower = "min" in doc
    if lower and metric not in HIGHER_IS_BETTER:
        raise _fail(path, where, f"'min' is only meaningful for {', '.join(HIGHER_IS_BETTER)}; use 'tol'")
    bound = _number(path, where, "min" if lower else "tol", doc["min" if lower else "tol"])
    if not lower and bound < 0:
        raise _fail(path, where, f"'tol' must be >= 0, found {bound:g}")
    mrr = doc.get("min_ref_range")
    return Check(
        backends=_str_list(path, where, "backends", doc["backends"]),
        channels=_str_list(path, where, "channels", doc["channels"]),
        metric=metric, bound=bound, lower=lower, window=_window(path, where, doc["window"]),
        exclude=_str_list(path, where, "exclude", doc["exclude"]) if "exclude" in doc else (),
        min_ref_range=None if mrr is None else _number(path, where, "min_ref_range", mrr),
        note=str(doc.get("note", "")), origin=where)


def _checks(path: str, where: str, raw: Any) -> list[Check]:
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise _fail(path, where, "'check' must be an array of tables ([[...check]])")
    return [_check(path, f"{where}.check[{i}]", c) for i, c in enumerate(raw)]


def _float_table(path: str, where: str, raw: Any) -> dict[str, float]:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise _fail(path, where, "must be a table of numbers")
    return {str(k): _number(path, where, str(k), v) for k, v in raw.items()}


def _input_path(path: str, where: str, key: str, raw: Any) -> str | None:
    """A file named by a case table, relative to the tolerance file's folder, made absolute."""
    if raw is None:
        return None
    if not isinstance(raw, str) or not raw.strip():
        raise _fail(path, where, f"'{key}' must be a path (a string), found {raw!r}")
    p = Path(raw)
    return str(p if p.is_absolute() else (Path(path).parent / p).resolve())


def parse_tolerances(doc: Mapping[str, Any], path: str = "<tolerances>") -> Tolerances:
    """Build :class:`Tolerances` from the parsed TOML document."""
    allowed = ("format", "paper", "openfast", "drift", "checkset", "case")
    unknown = sorted(set(doc) - set(allowed))
    if unknown:
        raise _fail(path, "top level", f"unknown key(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
    if doc.get("format") != FORMAT:
        raise _fail(path, "format", f"expected {FORMAT!r}, found {doc.get('format')!r}")
    paper = _str_list(path, "paper", "channels", (doc.get("paper") or {}).get("channels"))
    openfast = doc.get("openfast") or {}
    sets_raw = doc.get("checkset") or {}
    if not isinstance(sets_raw, dict):
        raise _fail(path, "checkset", "must be a table of check sets")
    sets: dict[str, list[Check]] = {}
    for name, body in sets_raw.items():
        if not isinstance(body, dict) or set(body) - {"check"}:
            raise _fail(path, f"checkset.{name}", "a check set holds only [[checkset.NAME.check]] entries")
        sets[name] = _checks(path, f"checkset.{name}", body.get("check"))
    cases: dict[str, CaseTolerances] = {}
    for name, body in (doc.get("case") or {}).items():
        where = f"case.{name}"
        if not isinstance(body, dict):
            raise _fail(path, where, "must be a table")
        unknown = sorted(set(body) - set(_CASE_KEYS))
        if unknown:
            raise _fail(path, where, f"unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_CASE_KEYS)}")
        kind = body.get("kind", "operating")
        if kind not in _CASE_KINDS:
            raise _fail(path, where, f"'kind' must be one of {', '.join(_CASE_KINDS)}, found {kind!r}")
        ci = body.get("ci_tmax")
        ci_tmax = None if ci is None else _number(path, where, "ci_tmax", ci)
        nightly_only = () if "nightly_only" not in body else _str_list(path, where, "nightly_only",
                                                                         body["nightly_only"])
        checks: list[Check] = []
        for s in body.get("checksets", []):
            if s not in sets:
                raise _fail(path, where, f"unknown check set {s!r}; defined: {', '.join(sets) or 'none'}")
            checks.extend(sets[s])
        checks.extend(_checks(path, where, body.get("check")))
        spectrum = _window(path, where, body.get("spectrum_window", "full"))
        files = {k: _input_path(path, where, k, body.get(k)) for k in ("spec", "deck", "case_file")}
        if files["spec"] is not None and files["deck"] is not None:
            raise _fail(path, where, "give the turbine as 'spec' or as 'deck', not both")
        cases[name] = CaseTolerances(name=name, kind=kind, ci_tmax=ci_tmax, spectrum_window=spectrum,
                                     checks=tuple(checks), spec_path=files["spec"], deck_path=files["deck"],
                                     case_path=files["case_file"], nightly_only=nightly_only)
    return Tolerances(path=path, paper_channels=paper, cases=cases,
                      drift=_float_table(path, "drift", doc.get("drift")),
                      openfast_walltime_s=_float_table(path, "openfast.walltime_s",
                                                       openfast.get("walltime_s")),
                      openfast_simulated_s=_float_table(path, "openfast.simulated_s",
                                                        openfast.get("simulated_s")),
                      openfast_source=_openfast_source(path, openfast.get("source")))


def _openfast_source(path: str, raw: Any) -> str | None:
    """``[openfast] source``: a non-empty string or absent."""
    if raw is None:
        return None
    if not isinstance(raw, str) or not raw.strip():
        raise _fail(path, "openfast.source", f"must be a non-empty string, found {raw!r}")
    return raw.strip()


def default_tolerance_path() -> Path:
    """``reference/tolerances.toml`` of the installed (or checked-out) kanewt."""
    return Path(str(resources.files("reference").joinpath("tolerances.toml")))


@lru_cache(maxsize=8)
def _load_cached(path: str, mtime_ns: int) -> Tolerances:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise TolerancesError(f"{path}: cannot read: {exc}") from exc
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TolerancesError(f"{path}: not valid TOML: {exc}") from None
    return parse_tolerances(doc, path)


def load_tolerances(path: str | Path | None = None) -> Tolerances:
    """Read and check the tolerance file (default :func:`default_tolerance_path`)."""
    p = Path(path) if path is not None else default_tolerance_path()
    if not p.is_file():
        raise TolerancesError(f"{p}: tolerance file not found")
    return _load_cached(str(p.resolve()), p.stat().st_mtime_ns)
