"""The deck kanewt writes for a built-in case is the deck the OpenFAST reference was run from, variable by
variable as OpenFAST's own Python reader (openfast_io) reads both, except file names and variables that do
not take part in the run (each exception below says why)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from harness.deck.crosscheck import read_fst_vt
from harness.deck.writer import DEFAULT_OUTLIST, write_deck
from harness.spec import default_spec
from harness.spec.cases import get_case

MODULES = ("Fst", "ElastoDyn", "ElastoDynTower", "InflowWind", "AeroDyn", "AeroDynBlade", "ServoDyn")
_UA = ("alpha0 alpha1 alpha2 eta_e C_nalpha T_f0 T_V0 T_p T_VL b1 b2 b5 A1 A2 A5 S1 S2 S3 S4 Cn1 Cn2 St_sh Cd0 Cm0 "
       "k0 k1 k2 k3 k1_hat x_cp_bar UACutout filtCutOff").split()
#: (module, variable) -> why the written value may differ from the reference deck's.
EXCEPTIONS: dict[tuple[str, str], str] = {
    **{("Fst", k): "file name" for k in ("EDFile", "InflowFile", "AeroFile", "ServoFile")},
    ("Fst", "SttsTime"): "screen status interval", ("Fst", "ChkptTime"): "no checkpoint either way (> TMax)",
    **{("ElastoDyn", k): "file name" for k in ("BldFile1", "BldFile2", "BldFile3", "TwrFile", "FurlFile")},
    ("ElastoDyn", "DT"): '"default" = the glue-code DT, written as the number',
    **{("InflowWind", k): "file of another WindType" for k in (
        "FileName_Uni", "FileName_BTS", "FileNameRoot", "FileName_u", "FileName_v", "FileName_w")},
    ("InflowWind", "RefLength"): "WindType 2 only", ("InflowWind", "ScaleMethod"): "WindType 5 only",
    ("InflowWind", "RotorApexOffsetPos"): "lidar, SensorType 0",
    **{("AeroDyn", k): "file name" for k in ("ADBlFile1", "ADBlFile2", "ADBlFile3", "AFNames", "TFinFile",
                                             "OLAFInputFileName")},
    ("AeroDyn", "AirDens"): '"default" = the .fst AirDens, written as the number',
    ("AeroDyn", "IndToler"): '"default" = 5e-10 in double precision (AeroDyn_IO.f90), written as the number',
    **{("AeroDyn", k): "tower nodes, unused without tower influence or drag" for k in (
        "NumTwrNds", "TwrElev", "TwrDiam", "TwrCd", "TwrTI", "TwrCb", "TwrCp", "TwrCa", "TwOutNd")},
    ("AeroDyn", "ac"): "airfoil shape files (visualization only)", ("AeroDyn", "af_coord"): "same",
    ("AeroDyn", "BlOutNd"): "output nodes (the free-decay references output nodes 1-9)",
    **{("af_data", k): "unsteady-aerodynamics data, UA_Mod = 0" for k in ("InclUAdata", *_UA)},
    ("af_data", "InterpOrd"): '"default" = 1 (AirfoilInfo.f90), written as the number',
    ("af_data", "NumCoords"): "airfoil shape file (visualization only)",
    ("af_data", "Re"): "one table per airfoil (AFTabMod = 1): Re unused",
    **{("ServoDyn", k): "Bladed DLL, PCMode = VSContrl /= 5" for k in ("DLL_FileName", "DLL_InFile",
                                                                     "DLL_ProcName")},
    ("ServoDyn", "HSSBrDT"): "HSS brake, HSSBrMode = 0", ("ServoDyn", "HSSBrTqF"): "HSS brake, HSSBrMode = 0",
    ("ServoDyn", "SpdGenOn"): "GenTiStr = True: the generator starts at TimGenOn",
    ("ServoDyn", "TStart"): "ServoDyn output start, unused (OutFile = 1)",
}


def _same(a: Any, b: Any) -> bool:
    try:
        return bool(np.isclose(float(a), float(b), rtol=1e-12, atol=0.0))
    except (TypeError, ValueError):
        return str(a).strip('"').lower() == str(b).strip('"').lower()


def differences(ref: Any, mine: Any, path: tuple[str, ...]) -> list[str]:
    if isinstance(ref, dict) and isinstance(mine, dict):
        return [d for k in sorted(set(ref) | set(mine), key=str)
                for d in (differences(ref.get(k), mine.get(k), (*path, str(k))) if k in ref and k in mine
                          else [f"{'.'.join(path)}.{k}: only in one deck"])]
    if isinstance(ref, list | tuple) and isinstance(mine, list | tuple):
        if len(ref) != len(mine):
            return [f"{'.'.join(path)}: {len(ref)} != {len(mine)} entries"]
        return [d for i, (a, b) in enumerate(zip(ref, mine, strict=True)) for d in differences(a, b, (*path, str(i)))]
    return [] if _same(ref, mine) else [f"{'.'.join(path)}: {ref!r} != {mine!r}"]


def excepted(diff: str) -> bool:
    parts = diff.split(":")[0].split(".")
    module, var = parts[0], parts[1]
    if module == "AeroDyn" and var == "af_data":
        return ("af_data", parts[4] if len(parts) > 4 else "") in EXCEPTIONS
    return (module, var) in EXCEPTIONS


def test_written_deck_is_the_reference_deck(reference_deck: Callable[[str], Path], reference_case: str,
                                            tmp_path: Path) -> None:
    case = get_case(reference_case)
    ref = read_fst_vt(reference_deck(reference_case))
    mine = read_fst_vt(write_deck(default_spec(), case, tmp_path / "kanewt", root=reference_case))
    diffs = [d for mod in MODULES for d in differences(ref[mod], mine[mod], (mod,))]
    if not case.aero_enabled:
        # The references switch InflowWind off without aerodynamics; kanewt keeps it on (it feeds only AeroDyn,
        # which is off) so that the case's wind survives the deck.
        assert (ref["Fst"]["CompInflow"], mine["Fst"]["CompInflow"]) == (0, 1)
        diffs = [d for d in diffs if not d.startswith(("Fst.CompInflow", "InflowWind."))]
    unexplained = [d for d in diffs if not excepted(d)]
    assert unexplained == []
    assert any(d.startswith("ElastoDyn.TwrFile") for d in diffs)  # the comparison did see the differences


def test_default_outlist_is_the_references_plus_rates(shared_dir: Path) -> None:
    out = shared_dir / "reference" / "openfast" / "rated_steady" / "rated_steady.out"
    names = out.read_text().splitlines()[6].split("\t")
    glue = ["Time", "ConvIter", "ConvError", "NumUJac"]
    assert names[:4] == glue
    extra = [f"QD_B{k}{m}" for k in (2, 3) for m in ("F1", "E1", "F2")]
    assert [n for n in DEFAULT_OUTLIST if n not in extra] == names[4:]  # the same channels in the same order
    assert set(extra) <= set(DEFAULT_OUTLIST)
