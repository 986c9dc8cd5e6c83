"""Whether two cases simulate the same physics: what a stored reference or golden run may differ in.

A reference, a golden metric set or a Campbell point stays valid for a case when everything that determines
the physics is equal. Left out of the comparison: the case's ``name``, the output selection ``[outputs]``
and the record length ``sim.tmax`` (a shorter run is compared over the overlap). A default wind reference
height (None) is the hub height; a steady wind without shear does not depend on its reference height,
which is then left out. Older stored settings (written before a key existed) are read with today's
defaults first, so adding a case key never invalidates a stored run.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from harness.errors import CaseError

__all__ = ["physics_settings", "physics_difference"]


def physics_settings(settings: Mapping[str, Any], hub_height: float | None = None,
                     ignore: Iterable[str] = ()) -> dict[str, Any]:
    """The case in file form, every key explicit, without what does not change the physics (see the
    module docstring). ``ignore`` drops further top-level tables (e.g. ``wind`` for a structural point)."""
    from harness.spec.cases import case_from_dict

    doc = json.loads(json.dumps(dict(settings), default=str))
    try:
        doc = case_from_dict(doc, "stored case settings", base_dir=Path.cwd()).to_dict(resolved=True)
    except CaseError:
        pass  # settings naming a wind or controller file that is not here: compare them as stored
    for key in ("name", "outputs", *ignore):
        doc.pop(key, None)
    (doc.get("sim") or {}).pop("tmax", None)
    wind = doc.get("wind")
    if isinstance(wind, dict):
        if wind.get("type", "steady") == "steady" and not wind.get("shear_exp"):
            wind.pop("ref_height", None)
        elif wind.get("ref_height") is None and wind.get("type") != "turbsim" and hub_height is not None:
            wind["ref_height"] = hub_height
    return doc


def physics_difference(stored: Mapping[str, Any], case: Mapping[str, Any], hub_height: float | None = None,
                       ignore: Iterable[str] = ()) -> str | None:
    """None when ``stored`` and ``case`` simulate the same physics, else the first difference as
    ``"key.path: stored X, case Y"``."""
    ignore = tuple(ignore)
    return _first_difference(physics_settings(stored, hub_height, ignore), physics_settings(case, hub_height, ignore))


def _first_difference(have: Any, want: Any, path: str = "") -> str | None:
    if isinstance(have, dict) and isinstance(want, dict):
        for key in sorted(set(have) | set(want)):
            diff = _first_difference(have.get(key), want.get(key), f"{path}.{key}" if path else key)
            if diff is not None:
                return diff
        return None
    return None if have == want else f"{path}: stored {have!r}, case {want!r}"
