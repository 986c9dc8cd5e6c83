"""The InflowWind input file as OpenFAST v5.0.0 reads it (InflowWind_Subs.f90, InflowWind_ParseInputFileInfo;
every line is required, ``VFlowAng`` and ``XOffset`` may say "default") and the case's ``[wind]`` it gives.

``WindType`` 1 (steady: ``HWindSpeed``, ``RefHt``, ``PLExp``), 2 (uniform wind file ``FileName_Uni`` with
``RefHt_Uni``, ``RefLength``) and 3 (TurbSim full-field file ``FileName_BTS``) are modelled; the file names are
relative to the InflowWind file (``PathIsRelative``) and must exist. ``PropagationDir`` is kept; an upflow
angle ``VFlowAng`` and cubic time interpolation (``VelInterpCubic`` with a wind file) are refused. The
wind-output points (``NWindVel``, ``WindV[xyz]iList``), the other wind types' sections and the lidar section
are read (names checked) and not kept.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from harness.deck.lines import DeckFile, resolve, to_float, to_float_or_default, unquote

_TYPES = {1: "steady", 2: "uniform", 3: "turbsim"}


def read_inflowwind(path: Path) -> dict[str, Any]:
    """The InflowWind file: ``wind`` (the case's ``[wind]`` table) and ``channels`` (its OutList)."""
    d = DeckFile(path, what="InflowWind file", includes=True)
    d.skip("Echo")
    wt = d.integer("WindType")
    if wt not in _TYPES:
        raise d.error(d.pos, "WindType = 1 (steady wind), 2 (uniform wind file) or 3 (TurbSim full field)", str(wt))
    direction = d.real("PropagationDir")
    upflow = d.value("VFlowAng", to_float_or_default)
    if upflow not in (None, 0.0):
        raise d.error(d.pos, "VFlowAng = 0", str(upflow))
    if d.logical("VelInterpCubic") and wt != 1:
        raise d.error(d.pos, "VelInterpCubic = False (linear interpolation in time)", "True")
    nvel = d.integer("NWindVel")
    if not 0 <= nvel <= 9:
        raise d.error(d.pos, "NWindVel in 0..9", str(nvel))
    for n in ("WindVxiList", "WindVyiList", "WindVziList"):
        d.values(n, nvel, to_float)
    speed, ref, shear = d.real("HWindSpeed"), d.real("RefHt"), d.real("PLexp")
    uni_file = d.string("FileName_Uni")
    ref_uni, ref_length = d.real("RefHt_Uni"), d.real("RefLength")
    bts_file = d.string("FileName_BTS")
    d.skip("FileNameRoot", "TowerFile", "FileName_u", "FileName_v", "FileName_w", "nx", "ny", "nz", "dx", "dy",
           "dz", "RefHt_Hawc", "ScaleMethod", "SFx", "SFy", "SFz", "SigmaFx", "SigmaFy", "SigmaFz", "URef",
           "WindProfile", "PLExp_Hawc", "Z0", "XOffset", "SensorType", "NumPulseGate", "PulseSpacing")
    nbeam = max(d.integer("NumBeam"), 1)  # InflowWind reads at least one beam
    for n in ("FocalDistanceX", "FocalDistanceY", "FocalDistanceZ"):
        d.values(n, nbeam, to_float)
    d.values("RotorApexOffsetPos", 3, to_float)
    d.skip("URefLid", "MeasurementInterval", "LidRadialVel", "ConsiderHubMotion", "SumPrint")
    channels = d.outlist()
    wind: dict[str, Any] = {"type": _TYPES[wt], "direction_deg": direction}
    if wt == 1:
        wind.update(speed=speed, shear_exp=shear, ref_height=ref)
    elif wt == 2:
        wind.update(file=os.path.abspath(resolve(d, unquote(uni_file), "the uniform wind file", "FileName_Uni")),
                    ref_height=ref_uni, ref_length=ref_length)
    else:
        wind["file"] = os.path.abspath(resolve(d, unquote(bts_file), "the TurbSim file", "FileName_BTS"))
    return {"wind": wind, "channels": channels}


__all__ = ["read_inflowwind"]
