"""The turbine specification: model, validation, kanewt's file format and the embedded default."""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

import numpy as np

from harness.paths import REFERENCE_DIR
from harness.spec.model import TurbineSpec, iter_fields

DEFAULT_DIR = REFERENCE_DIR / "nrel5mw"


def default_spec_dir() -> Path:
    """Folder of the embedded NREL 5MW land-based turbine (package data of ``reference``)."""
    try:
        import reference

        return Path(reference.__file__).resolve().parent / "nrel5mw"
    except ImportError:  # pragma: no cover - running from a bare source tree
        return DEFAULT_DIR


@lru_cache(maxsize=1)
def _default() -> TurbineSpec:
    from harness.spec.files import read_spec
    from harness.spec.validate import validate

    return validate(read_spec(default_spec_dir()), "embedded default turbine")


def default_spec() -> TurbineSpec:
    """The embedded NREL 5MW land-based turbine."""
    return _default()


def spec_hash(spec: TurbineSpec) -> str:
    """A short, stable hash of every physical field value (16 hex digits; the name is left out)."""
    h = hashlib.sha256()
    for name, value, _ in iter_fields(spec):
        if name == "name":
            continue
        h.update(name.encode())
        if isinstance(value, str | bool | int):
            h.update(repr(value).encode())
        else:
            h.update(np.ascontiguousarray(np.asarray(value, dtype=float)).tobytes())
    return h.hexdigest()[:16]


__all__ = ["TurbineSpec", "default_spec", "default_spec_dir", "spec_hash"]
