"""AeroDyn v15 input files as OpenFAST v5.0.0 reads them: the primary file (AeroDyn_IO.f90,
ParsePrimaryFileInfo), the blade files (ReadBladeInputs) and the airfoil files (AirfoilInfo.f90, ReadAFfile).

Optional lines are read where OpenFAST's parsers read them optionally, with OpenFAST's value when absent:

* primary file: the legacy inputs ``WakeMod``, ``AFAeroMod``, ``FrozenWake``, ``SkewMod``, ``SkewModFactor``
  (renamed ``SkewRedistrFactor``) and ``UAMod`` (``legacyInputPresent``, mapped to the new inputs as
  ParsePrimaryFileInfo's "Legacy logic" does), the newer inputs ``Wake_Mod`` (1), ``BEM_Mod`` (1),
  ``Skew_Mod`` (1), ``SkewMomCorr`` (False), ``SkewRedistr_Mod`` (1), ``SectAvg`` (False, then without its four
  parameters), ``AoA34``, ``UA_Mod`` (from ``UAMod``), ``IntegrationMethod``, ``UAStartRad``, ``UAEndRad``
  (``newInputMissing`` or an unchecked error status), the tail-fin lines ``TFinAero``/``TFinFile`` (legacy
  files without them) and the whole blade-node output section (``BldNd_BladesOut`` ...), which AeroDyn
  ignores when it is missing or ill-formed;
* blade file: the columns ``BlCrvAng``, ``t_c``, ``BlCb``, ``BlCenBn``, ``BlCenBt``, ``BlCpn``, ``BlCpt``,
  ``BlCan``, ``BlCat``, ``BlCam`` (the others, ``BlSpn BlCrvAC BlSwpAC BlTwist BlChord BlAFID``, are required;
  columns are found by name and unknown ones ignored). Without a ``BlCrvAng`` column AeroDyn computes the
  curvature angle from the mid-chord prebend (AeroDyn_IO.f90, setCantAngle: ``atan`` of the slope of
  ``BlCrvAC + 0.25 BlChord sin(BlTwist)`` against ``BlSpn``, from 3-point Lagrange derivatives); with the
  column, it is zeroed when every ``BlCrvAC`` is 0;
* airfoil files: ``RelThickness``, ``BL_file``, ``InclUAdata`` (False) and every unsteady-aerodynamics
  coefficient; ``Ctrl`` for ``UserProp``; ``@file`` includes (e.g. the shape coordinates). With
  ``AFTabMod = 1`` AeroDyn uses the first table of a file (AFI_ComputeAirfoilCoefs1D), so kanewt keeps the
  first of ``NumTabs`` tables.

The mass of buoyancy and MHK inputs (hub/nacelle volumes, ``BlCb``...) is read and ignored: ``MHK = 0`` is
required by the ``.fst`` reader. What changes the physics and is not modelled is refused, naming the variable.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import harness.spec.model as m
from harness.deck.lines import DeckFile, resolve, to_bool, to_float, to_float_or_default, to_int, tokens, unquote
from harness.errors import DeckError

#: AirfoilInfo.f90 ReadAFfile: the unsteady-aerodynamics coefficients of a table, each optional.
UA_COEFFICIENTS = ("alpha0", "alpha1", "alpha2", "alphaUpper", "alphaLower", "eta_e", "C_nalpha", "C_lalpha", "T_f0",
                   "T_V0", "T_p", "T_VL", "b1", "b2", "b5", "A1", "A2", "A5", "S1", "S2", "S3", "S4", "Cn1", "Cn2",
                   "St_sh", "Cd0", "Cm0", "k0", "k1", "k2", "k3", "k1_hat", "x_cp_bar", "UACutout", "UACutout_delta",
                   "filtCutOff")
_OPTIONAL_COLUMNS = ("BlCrvAng", "t_c", "BlCb", "BlCenBn", "BlCenBt", "BlCpn", "BlCpt", "BlCan", "BlCat", "BlCam")


def _default_int(default: int):
    def conv(tok: str) -> int:
        return default if unquote(tok).strip().lower() == "default" else to_int(tok)
    return conv


def _legacy_then_new(d: DeckFile, old: str, new: str, default: int) -> tuple[int | None, int | None]:
    """(legacy value or None, new value or None) of a renamed switch; both present is OpenFAST's LegacyAbort."""
    old_value = d.optional(old, to_int, None)
    new_value = d.optional(new, to_int, None)
    if old_value is not None and new_value is not None:
        raise d.error(d.line(new), f"either '{old}' (legacy) or '{new}', not both (AeroDyn LegacyAbort)",
                      f"{old} = {old_value}, {new} = {new_value}")
    return old_value, new_value if new_value is not None or old_value is not None else default


def _general_options(d: DeckFile) -> dict[str, Any]:
    """General options and environment, to ``AA_InputFile``/``Pvap``; the legacy switches mapped."""
    d.skip("Echo", "DTAero")
    wake_old, wake = _legacy_then_new(d, "WakeMod", "Wake_Mod", 1)
    afaero = d.optional("AFAeroMod", to_int, None)
    for n in ("TwrPotent", "TwrShadow"):
        d.require(n, to_int, 0, f"{n} = 0 (no tower influence)")
    if d.logical("TwrAero"):
        raise d.error(d.pos, "TwrAero = False", "True")
    frozen = d.optional("FrozenWake", to_bool, None)
    if frozen:
        raise d.error(d.line("FrozenWake"), "FrozenWake = False (a frozen wake, DBEMT_Mod = -1, is not modelled)",
                      "True")
    for n in ("CavitCheck", "NacelleDrag", "CompAA"):
        if d.logical(n):
            raise d.error(d.pos, f"{n} = False", "True")
    d.skip("AA_InputFile")
    air = d.real_or_default("AirDens")
    d.skip("KinVisc", "SpdSound", "Patm", "Pvap")
    if wake_old is not None:
        # AeroDyn legacy logic: WakeMod 1 -> Wake_Mod 1, DBEMT off; 2 -> Wake_Mod 1 with DBEMT; 0, 3 kept.
        wake = 1 if wake_old == 2 else wake_old
        if wake_old == 2:
            raise d.error(d.line("WakeMod"), "WakeMod = 1 (quasi-steady BEM; 2 is dynamic BEM)", "2")
    if wake != 1:
        raise d.error(d.line("Wake_Mod") or d.line("WakeMod"), "Wake_Mod = 1 (quasi-steady BEM)", str(wake))
    return {"AirDens": air, "AFAeroMod": afaero, "wake_old": wake_old}


def _bem_options(d: DeckFile) -> dict[str, Any]:
    """BEM options from ``BEM_Mod`` to ``MaxIter`` and the sector-averaging block."""
    bem = d.optional("BEM_Mod", to_int, 1)
    if bem != 1:
        raise d.error(d.line("BEM_Mod"), "BEM_Mod = 1 (legacy blade-element frame)", str(bem))
    skew_old, skew = _legacy_then_new(d, "SkewMod", "Skew_Mod", 1)
    if skew_old is not None:
        mapping = {0: -1, 1: 0, 2: 1}  # AeroDyn legacy logic: SkewMod 0, 1, 2 -> Skew_Mod -1, 0, 1
        if skew_old not in mapping:
            raise d.error(d.line("SkewMod"), "SkewMod = 0, 1 or 2", str(skew_old))
        skew = mapping[skew_old]
    if skew not in (0, 1):
        raise d.error(d.line("Skew_Mod") or d.line("SkewMod"), "Skew_Mod = 0 or 1 (no skew model or Pitt/Peters)",
                      str(skew))
    if d.optional("SkewMomCorr", to_bool, False):
        raise d.error(d.line("SkewMomCorr"), "SkewMomCorr = False", "True")
    redistr = d.optional("SkewRedistr_Mod", _default_int(1), 1)
    if skew == 1 and redistr != 1:
        raise d.error(d.line("SkewRedistr_Mod"), "SkewRedistr_Mod = 1 (Pitt/Peters)", str(redistr))
    if d.has_next("SkewModFactor"):
        d.skip("SkewModFactor")
    else:
        d.skip("SkewRedistrFactor")
    opts = {n: d.logical(n) for n in ("TipLoss", "HubLoss", "TanInd", "AIDrag", "TIDrag")}
    opts["IndToler"] = d.real_or_default("IndToler")
    d.skip("MaxIter")
    if d.has_next("SectAvg"):
        if d.logical("SectAvg"):
            raise d.error(d.pos, "SectAvg = False", "True")
        d.skip("SectAvgWeighting", "SectAvgNPoints", "SectAvgPsiBwd", "SectAvgPsiFwd")
    opts["Skew_Mod"] = skew
    return opts


def _ua_options(d: DeckFile, afaero: int | None, wake_old: int | None) -> None:
    """Dynamic wake, OLAF and unsteady-aerodynamics options (``DBEMT_Mod`` to ``UAEndRad``)."""
    dbemt = d.integer("DBEMT_Mod")
    if wake_old == 1:
        dbemt = 0  # AeroDyn legacy logic: WakeMod = 1 switches DBEMT off
    if dbemt != 0:
        raise d.error(d.line("DBEMT_Mod"), "DBEMT_Mod = 0 (no dynamic wake)", str(dbemt))
    d.skip("tau1_const", "OLAFInputFileName")
    d.optional("AoA34", to_bool, None)  # read, unused by AeroDyn v5.0.0
    ua_old, ua = _legacy_then_new(d, "UAMod", "UA_Mod", -1)
    if ua_old is None and ua == -1:
        d.integer("UA_Mod")  # neither UA_Mod nor UAMod: the error names the line found instead
    ua = ua_old if ua_old is not None else ua
    if afaero == 1:
        ua = 0  # AeroDyn legacy logic: AFAeroMod = 1 -> UA_Mod = 0
    elif afaero is not None:
        raise d.error(d.line("AFAeroMod"), "AFAeroMod = 1 (steady airfoil aerodynamics)", str(afaero))
    if ua != 0:
        raise d.error(d.line("UA_Mod") or d.line("UAMod"), "UA_Mod = 0 (no unsteady aerodynamics)", str(ua))
    d.skip("FLookup")
    for n in ("IntegrationMethod", "UAStartRad", "UAEndRad"):
        d.optional(n, to_float, None)


def read_aerodyn(path: Path) -> dict[str, Any]:
    """The AeroDyn primary file and the blade and airfoil files it names.

    Returns ``blade`` (:class:`~harness.spec.model.AeroBlade`), ``airfoils``, ``options``
    (:class:`~harness.spec.model.AeroOptions`), ``AirDens`` (None for "default"), ``blade_nodes``,
    ``tower_nodes`` (``BlOutNd``/``TwOutNd``, the first ``NBlOuts``/``NTwOuts``) and ``channels`` (OutList).
    """
    d = DeckFile(path, what="AeroDyn file", includes=True)
    general = _general_options(d)
    opts = _bem_options(d)
    _ua_options(d, general["AFAeroMod"], general["wake_old"])
    d.require("AFTabMod", to_int, 1, "AFTabMod = 1 (one table per airfoil)")
    incol = [d.integer(n) for n in ("InCol_Alfa", "InCol_Cl", "InCol_Cd", "InCol_Cm")]
    d.skip("InCol_Cpmin")
    airfoils = [read_airfoil(p, incol) for p in _airfoil_paths(d)]
    use_cm = d.logical("UseBlCm")
    bl_names = [d.string(f"ADBlFile({k})") for k in (1, 2, 3)]
    paths = [resolve(d, b, "the AeroDyn blade file", f"ADBlFile({k + 1})") for k, b in enumerate(bl_names)]
    if len({p.read_text(errors="replace") for p in paths}) != 1:
        raise d.error(d.line("ADBlFile(3)"), "three identical AeroDyn blade files", ", ".join(bl_names))
    blade = read_ad_blade(paths[0], len(airfoils))
    d.skip("VolHub", "HubCenBx", "VolNac")
    for n in ("NacCenB", "NacArea", "NacCd", "NacDragAC"):
        d.values(n, 3, to_float)
    if d.has_next("TFinAero"):
        if d.logical("TFinAero"):
            raise d.error(d.pos, "TFinAero = False (no tail fin)", "True")
        d.skip("TFinFile")
    n_twr = _tower_table(d)
    out = _outputs(d, len(blade.BlSpn), n_twr)
    _nodal_and_advanced(d)
    tol = opts.pop("IndToler")
    options = m.AeroOptions(**opts, IndToler=5e-10 if tol is None else tol, UseBlCm=use_cm)
    return {"blade": blade, "airfoils": airfoils, "options": options, "AirDens": general["AirDens"], **out}


def _airfoil_paths(d: DeckFile) -> list[Path]:
    naf = d.integer("NumAFfiles")
    if naf < 1:
        raise d.error(d.pos, "NumAFfiles >= 1", str(naf))
    first = d.string("AFNames")
    names: list[tuple[int | None, str]] = [(d.line("AFNames"), first)]
    for k in range(naf - 1):
        lineno, text = d.next_content(f"airfoil file name {k + 2} of {naf} (NumAFfiles)")
        toks = tokens(text)
        if not toks:
            raise d.error(lineno, "an airfoil file name", repr(text))
        names.append((lineno, unquote(toks[0])))
    return [resolve(d, name, "the airfoil file", "AFNames", line) for line, name in names]


def _tower_table(d: DeckFile) -> int:
    """The AeroDyn tower table (``NumTwrNds`` rows of 7 numbers); unused without tower influence or drag."""
    n = d.integer("NumTwrNds")
    if n < 0:
        raise d.error(d.pos, "NumTwrNds >= 0", str(n))
    d.next_content("the column names of the AeroDyn tower table")
    d.next_line("the units line of the AeroDyn tower table")
    for r in range(n):
        lineno, text = d.next_content(f"row {r + 1} of {n} of the AeroDyn tower table")
        toks = tokens(text)
        try:
            if len(toks) < 7:
                raise ValueError
            [to_float(t) for t in toks[:7]]
        except ValueError:
            raise d.error(lineno, f"7 numbers in row {r + 1} of the AeroDyn tower table", repr(text.strip())) from None
    return n


def _node_list(d: DeckFile, count_name: str, list_name: str, n_nodes: int, what: str) -> list[int]:
    n = d.integer(count_name)
    if not 0 <= n:
        raise d.error(d.pos, f"{count_name} in 0..9", str(n))
    n = min(n, 9)  # AeroDyn warns and keeps 9 (ParsePrimaryFileInfo)
    nodes = d.values(list_name, n, to_int)
    bad = [k for k in nodes if not 1 <= k <= n_nodes]
    if bad:
        raise d.error(d.line(list_name), f"{list_name} in 1..{n_nodes} ({what})", str(bad))
    return nodes


def _outputs(d: DeckFile, n_blade_nodes: int, n_tower_nodes: int) -> dict[str, Any]:
    d.skip("SumPrint")
    blade_nodes = _node_list(d, "NBlOuts", "BlOutNd", n_blade_nodes, "NumBlNds of the AeroDyn blade")
    tower_nodes = _node_list(d, "NTwOuts", "TwOutNd", n_tower_nodes, "NumTwrNds")
    return {"blade_nodes": blade_nodes, "tower_nodes": tower_nodes, "channels": d.outlist()}


def skip_nodal_outputs(d: DeckFile) -> None:
    """The optional blade-node output section (``BldNd_BladesOut``, ``BldNd_BlOutNd``, an OutList): skipped;
    AeroDyn and ElastoDyn ignore it when it is missing or ill-formed (``FailedNodal``)."""
    if d.has_next("BldNd_BladesOut"):
        start = d.pos
        try:
            d.skip("BldNd_BladesOut")
            d.next_content("variable 'BldNd_BlOutNd'")
            d.outlist()
        except DeckError:
            d.pos = start


def _nodal_and_advanced(d: DeckFile) -> None:
    """The optional blade-node output section and the "advanced options" lines after it, of which
    ``SectAvg`` would switch sector averaging on."""
    skip_nodal_outputs(d)
    for lineno, text in d.rest():
        upper = text.upper()
        if upper.find("SECTAVG") > 0 and text.lstrip()[:1].upper() == "T":
            raise d.error(lineno, "no advanced option 'SectAvg = True' (sector averaging is not modelled)",
                          repr(text.strip()))


def read_ad_blade(path: Path, naf: int) -> m.AeroBlade:
    """An AeroDyn blade file (AeroDyn_IO.f90, ReadBladeInputs): columns by name, optional ones allowed."""
    d = DeckFile(path, what="AeroDyn blade file")
    n = d.integer("NumBlNds")
    if n < 2:
        raise d.error(d.pos, "NumBlNds >= 2", str(n))
    cols = ["BlSpn", "BlCrvAC", "BlSwpAC", "BlCrvAng", "BlTwist", "BlChord", "BlAFID", *_OPTIONAL_COLUMNS[1:]]
    tab = d.table(cols, n, "AeroDyn blade", optional=_OPTIONAL_COLUMNS, all_columns=False)
    ids = tab["BlAFID"]
    for j, k in enumerate(ids):
        if k != int(k) or not 1 <= k <= naf:
            line = d.pos - n + j + 1
            raise d.error(line, f"BlAFID in 1..{naf} (NumAFfiles)", repr(float(k)))
    if "BlCrvAng" not in tab:
        if n < 3:
            raise d.error(d.pos, "NumBlNds >= 3 to compute BlCrvAng (AeroDyn, ValidateInputData)", str(n))
        tab["BlCrvAng"] = cant_angle_deg(tab["BlSpn"], tab["BlCrvAC"], tab["BlChord"], tab["BlTwist"])
    elif not np.any(tab["BlCrvAC"]):
        tab["BlCrvAng"] = np.zeros(n)
    return m.AeroBlade(**{k: tab[k] for k in ("BlSpn", "BlCrvAC", "BlSwpAC", "BlCrvAng", "BlTwist", "BlChord",
                                              "BlAFID")})


def cant_angle_deg(span: np.ndarray, crv_ac: np.ndarray, chord: np.ndarray, twist_deg: np.ndarray) -> np.ndarray:
    """AeroDyn's curvature angle when the blade file has no ``BlCrvAng`` column (AeroDyn_IO.f90, setCantAngle):
    ``atan(dx/dz)`` of the mid-chord line ``x = BlCrvAC + 0.25 c sin(twist)``, ``z = BlSpn``, the slope from
    the derivative of the 3-point Lagrange polynomial through each node and its neighbours (the first and last
    three nodes at the ends; dfdxOfLagrangeInterpolant). Degrees."""
    x = crv_ac + 0.25 * chord * np.sin(np.deg2rad(twist_deg))
    z = span
    n = len(z)

    def slope(at: float, i: int) -> float:
        (x1, x2, x3), (f1, f2, f3) = z[i:i + 3], x[i:i + 3]
        return float(f1 * (2 * at - x2 - x3) / ((x1 - x2) * (x1 - x3))
                     + f2 * (2 * at - x1 - x3) / ((x2 - x1) * (x2 - x3))
                     + f3 * (2 * at - x1 - x2) / ((x3 - x1) * (x3 - x2)))

    s = [slope(z[0], 0), *(slope(z[k], k - 1) for k in range(1, n - 1)), slope(z[-1], n - 3)]
    return np.rad2deg(np.arctan2(np.array(s), 1.0))


def read_airfoil(path: Path, incol: list[int]) -> m.Airfoil:
    """An AirfoilInfo v1.01 file (AirfoilInfo.f90, ReadAFfile); the first of its tables (``AFTabMod = 1``)."""
    d = DeckFile(path, header_lines=0, what="airfoil file", includes=True)
    interp = d.value("InterpOrd", _default_int(1))
    if interp != 1:
        raise d.error(d.line("InterpOrd"), "InterpOrd = 1 or \"default\" (linear interpolation of the polar)",
                      str(interp))
    d.optional("RelThickness", to_float_or_default, None)
    d.skip("NonDimArea")
    ncoords = d.integer("NumCoords")
    for r in range(max(ncoords, 0)):
        lineno, text = d.next_content(f"coordinate {r + 1} of {ncoords} (NumCoords)")
        toks = tokens(text)
        try:
            [to_float(t) for t in toks[:2]]
            if len(toks) < 2:
                raise ValueError
        except ValueError:
            raise d.error(lineno, f"two numbers (x/c, y/c) for coordinate {r + 1} of {ncoords}",
                          repr(text.strip())) from None
    d.optional("BL_file", unquote, None)
    ntab = d.integer("NumTabs")
    if ntab < 1:
        raise d.error(d.pos, "NumTabs >= 1", str(ntab))
    tables = [_airfoil_table(d, incol, k + 1, ntab) for k in range(ntab)]
    alpha, cl, cd, cm = tables[0]
    return m.Airfoil(name=path.stem, alpha=alpha, cl=cl, cd=cd, cm=cm)


def _airfoil_table(d: DeckFile, incol: list[int], k: int, ntab: int) -> tuple[np.ndarray, ...]:
    d.skip("Re")
    d.skip("Ctrl" if d.has_next("Ctrl") and not d.has_next("UserProp") else "UserProp")  # Ctrl: the old name
    if d.optional("InclUAdata", to_bool, False):
        for n in UA_COEFFICIENTS:
            d.optional(n, unquote, None)
    nalf = d.integer("NumAlf")
    if nalf < 1:
        raise d.error(d.pos, "NumAlf >= 1", str(nalf))
    need = max(incol)
    rows = np.zeros((nalf, 4))
    table = "" if ntab == 1 else f" of table {k} of {ntab}"
    for r in range(nalf):
        lineno, text = d.next_content(f"row {r + 1} of {nalf} of the polar table{table}")
        toks = tokens(text)
        if len(toks) < need:
            raise d.error(lineno, f"at least {need} columns in polar row {r + 1}", f"{len(toks)}: {text!r}")
        for c, col in enumerate(incol):
            if col == 0:
                continue
            try:
                rows[r, c] = to_float(toks[col - 1])
            except ValueError:
                raise d.error(lineno, f"a number in column {col} of polar row {r + 1}", repr(toks[col - 1])) from None
    return rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
