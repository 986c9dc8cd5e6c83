"""Stored numbers of the loss-of-dynamics study (``reference/reduced/``), for the gates.

* ``short_run.json``: a 20 s ``rated_steady`` run of the reduced model (:func:`short_run_numbers`): modal
  coordinates and aerodynamic channels sampled at 5, 10, 15 and 20 s and means over 10..20 s. Recomputed
  by the default test run.
* ``short_study.json``: the short study's numbers (:func:`study_numbers` of the ``SHORT`` variant: full,
  reduced and kicked reduced model over 50 s); recomputed by the default test run (about 45 s of CPU).
* ``study.json``: the full study's numbers (:func:`study_numbers` of ``reports/loss_of_dynamics.json``);
  re-checked by the nightly run, which repeats the whole study.

Each is a flat ``{"path.to.number": value}`` dict. ``kanewt study loss --write-golden`` refreshes
``study.json``; ``kanewt study loss --short --write-golden`` refreshes ``short_study.json`` and
``short_run.json``.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from harness.atomicio import atomic_write
from harness.paths import REFERENCE_DIR
from harness.spec import default_spec
from harness.spec.cases import get_case

GOLDEN_DIR = REFERENCE_DIR / "reduced"
SHORT_TMAX = 20.0
SHORT_TIMES = (5.0, 10.0, 15.0, 20.0)
SHORT_CHANNELS = ("Q_TFA1", "Q_B1F1", "Q_B2F1", "QD_TFA1", "QD_B1F1", "OoPDefl1", "TTDspFA", "RtAeroCp",
                  "RtAeroCt", "RtAeroMxh", "B1N5Alpha", "B1N9Fx")
#: golden file of each study variant
STUDY_FILES = {"full": "study.json", "short": "short_study.json"}
#: report entries that are not results of the physics (timings, provenance)
_VOLATILE = ("wall_time_s", "created", "kanewt_version")


def short_run_numbers() -> dict[str, float]:
    """The reduced model on ``rated_steady`` for 20 s: ``<channel>@<t>`` samples and ``<channel>:mean``
    over 10..20 s, and ``TTDspSS:maxabs`` (m)."""
    from harness.run.runner import run_backend

    res = run_backend("reduced", default_spec(), get_case("rated_steady").with_sim(tmax=SHORT_TMAX))
    out: dict[str, float] = {}
    t = res.time
    for ch in SHORT_CHANNELS:
        x = res[ch]
        for tk in SHORT_TIMES:
            out[f"{ch}@{tk:g}"] = float(x[int(np.argmin(np.abs(t - tk)))])
        out[f"{ch}:mean"] = float(x[t >= 10.0 - 1e-9].mean())
    out["TTDspSS:maxabs"] = float(np.max(np.abs(res["TTDspSS"])))
    return out


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": [1, 2]}}`` -> ``{"a.b.0": 1, "a.b.1": 2}`` (numbers, booleans and None only)."""
    out: dict[str, Any] = {}
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.update(flatten(v, f"{prefix}{k}."))
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}{i}."))
    elif obj is None or isinstance(obj, bool | int | float):
        out[prefix[:-1]] = obj
    return out


def study_numbers(report: dict[str, Any]) -> dict[str, Any]:
    """The numbers of a study report, flattened (ablations keyed by their ``key``), without timings and
    provenance."""
    doc = {k: v for k, v in report.items() if k not in _VOLATILE}
    doc["ablations"] = {a["key"]: a for a in report.get("ablations", [])}  # keyed by name, not position
    flat = flatten(doc)
    return {k: v for k, v in flat.items() if not any(part in _VOLATILE for part in k.split("."))}


def compare(found: dict[str, Any], stored: dict[str, Any], rtol: float, atol: float) -> list[str]:
    """Differences between two flat number dicts: missing keys, changed booleans/None, numbers outside
    ``|a - b| <= atol + rtol |b|``."""
    bad = []
    for key, ref in stored.items():
        if key not in found:
            bad.append(f"{key}: missing")
            continue
        val = found[key]
        if isinstance(ref, bool) or ref is None or isinstance(val, bool) or val is None:
            if val != ref:
                bad.append(f"{key}: {val!r} != stored {ref!r}")
        elif not (math.isfinite(val) and abs(val - ref) <= atol + rtol * abs(ref)):
            bad.append(f"{key}: {val!r} vs stored {ref!r}")
    bad += [f"{key}: not stored" for key in found if key not in stored]
    return bad


def load(name: str) -> dict[str, Any]:
    """A stored golden file of ``reference/reduced/`` by name."""
    return json.loads((GOLDEN_DIR / name).read_text())


def write(name: str, numbers: dict[str, Any]) -> str:
    """Store ``numbers`` as ``reference/reduced/<name>`` (sorted keys); returns the path."""
    GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
    path = GOLDEN_DIR / name
    with atomic_write(path) as fh:
        fh.write(json.dumps(numbers, indent=1, sort_keys=True) + "\n")
    return str(path)
