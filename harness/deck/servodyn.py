"""The ServoDyn input file as OpenFAST v5.0.0 reads it (ServoDyn_IO.f90, ParseInputFileInfo; every line is
required there) and what kanewt takes from it.

Modelled: ``PCMode`` 0 (pitch held at ``PitNeut``) or 5 (Bladed-style DLL), ``VSContrl`` 0 (with the
generator never switched on), 1 (simple variable-speed law) or 5 (DLL), the yaw spring and damper
(``YCMode = 0``), and the BLADED INTERFACE section for a DLL: ``DLL_FileName`` and ``DLL_InFile`` (relative to
the ServoDyn file, ``PathIsRelative``), ``DLL_ProcName``, ``DLL_DT`` ("default" = DT), ``DLL_Ramp``,
``BPCutoff``, ``NacYaw_North``, ``Ptch_Cntrl``, all of which the controller layer
(:mod:`harness.physics.controller.servodyn`) reproduces.

Refused with a named error: pitch control before ``TPCOn`` (``TPCOn > 0`` with ``PCMode = 5``), override
pitch or yaw manoeuvres starting before ``TMax``, ``VSContrl = 0`` with the generator on (ServoDyn's induction
generator), a generator switched off before ``TMax``, HSS brake and yaw control (``HSSBrMode``, ``YCMode``
other than 0), structural controllers, a ServoDyn ``DT`` other than the glue code's, and, with a DLL, non-zero
optimal-mode records 5-22 or a torque-speed table (``DLL_NumTrq``): kanewt passes 0 in those records.
Airfoil and cable control (``AfCmode``, ``CCmode``) are read and ignored: with ``AFTabMod = 1`` AeroDyn uses the
first airfoil table whatever ``UserProp`` the controller sets, and cables need a substructure.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from harness.deck.lines import DeckFile, resolve, to_float, to_float_or_default, tokens, unquote
from harness.errors import KanewtError
from harness.spec.case_parts import ROSCO

#: Bladed-interface records kanewt leaves at 0, with their ServoDyn names (BladedInterface.f90, Fill_avrSWAP).
_ZERO_RECORDS = (("Ptch_SetPnt", 5), ("Ptch_Min", 6), ("Ptch_Max", 7), ("PtchRate_Min", 8), ("PtchRate_Max", 9),
                 ("Gain_OM", 16), ("GenSpd_MinOM", 17), ("GenSpd_MaxOM", 18), ("GenSpd_Dem", 19),
                 ("GenTrq_Dem", 22), ("GenPwr_Dem", 13))


def _after_tmax(d: DeckFile, name: str, tmax: float, what: str) -> float:
    value = d.real(name)
    if value <= tmax:
        raise d.error(d.line(name), f"{name} > TMax = {tmax} s ({what} is not modelled)", str(value))
    return value


def _pitch(d: DeckFile, s: dict[str, Any], tmax: float) -> None:
    s["PCMode"] = d.integer("PCMode")
    if s["PCMode"] not in (0, 5):
        raise d.error(d.pos, "PCMode = 0 (no pitch control) or 5 (Bladed-style DLL)", str(s["PCMode"]))
    tpcon = d.real("TPCOn")
    if s["PCMode"] == 5 and tpcon > 0.0:
        raise d.error(d.pos, "TPCOn <= 0 with PCMode = 5 (the DLL pitches from the start)", str(tpcon))
    s["PitNeut"] = [d.real(f"PitNeut({k})") for k in (1, 2, 3)]
    s["PitNeut_at"] = d.where(d.line("PitNeut(1)"))
    d.skip(*(f"{n}({k})" for n in ("PitSpr", "PitDamp") for k in (1, 2, 3)))
    for k in (1, 2, 3):
        _after_tmax(d, f"TPitManS({k})", tmax, "an override pitch manoeuvre")
    d.skip(*(f"{n}({k})" for n in ("PitManRat", "BlPitchF") for k in (1, 2, 3)))


def _generator(d: DeckFile, s: dict[str, Any], tmax: float) -> None:
    s["VSContrl"] = d.integer("VSContrl")
    if s["VSContrl"] not in (0, 1, 5):
        raise d.error(d.pos, "VSContrl = 0, 1 (simple variable-speed control) or 5 (Bladed-style DLL)",
                      str(s["VSContrl"]))
    d.skip("GenModel")
    s["GenEff"] = d.real("GenEff")
    if not d.logical("GenTiStr"):
        raise d.error(d.pos, "GenTiStr = True (generator switched on at TimGenOn)", "False")
    stop_timed = d.logical("GenTiStp")
    d.skip("SpdGenOn")
    s["TimGenOn"] = d.real("TimGenOn")
    if s["VSContrl"] == 0 and s["TimGenOn"] <= tmax:
        raise d.error(d.pos, f"TimGenOn > TMax = {tmax} s with VSContrl = 0 (ServoDyn's induction generator is not "
                      "modelled; kanewt's VSContrl = 0 is a generator never switched on)", str(s["TimGenOn"]))
    tim_gen_of = d.real("TimGenOf")
    if stop_timed and tim_gen_of <= tmax:
        raise d.error(d.pos, f"TimGenOf > TMax = {tmax} s (a generator shut-down is not modelled)", str(tim_gen_of))
    for n in ("VS_RtGnSp", "VS_RtTq", "VS_Rgn2K", "VS_SlPc"):
        s[n] = d.real(n)
    d.skip("SIG_SlPc", "SIG_SySp", "SIG_RtTq", "SIG_PORt", "TEC_Freq", "TEC_NPol", "TEC_SRes", "TEC_RRes",
           "TEC_VLL", "TEC_SLR", "TEC_RLR", "TEC_MR")


def _brake_yaw_others(d: DeckFile, s: dict[str, Any], tmax: float) -> None:
    mode = d.integer("HSSBrMode")
    if mode != 0:
        raise d.error(d.pos, "HSSBrMode = 0 (no HSS brake)", str(mode))
    d.skip("THSSBrDp", "HSSBrDT", "HSSBrTqF")
    mode = d.integer("YCMode")
    if mode != 0:
        raise d.error(d.pos, "YCMode = 0 (no yaw control)", str(mode))
    d.skip("TYCOn")
    for n in ("YawNeut", "YawSpr", "YawDamp"):
        s[n] = d.real(n)
    _after_tmax(d, "TYawManS", tmax, "an override yaw manoeuvre")
    d.skip("YawManRat", "NacYawF", "AfCmode", "AfC_Mean", "AfC_Amp", "AfC_Phase")
    for kind in ("B", "N", "T", "S"):
        n = d.integer(f"Num{kind}StC")
        if n != 0:
            raise d.error(d.pos, f"Num{kind}StC = 0 (no structural controllers)", str(n))
        d.values(f"{kind}StCfiles", 0, unquote)
    d.skip("CCmode")


def _bladed_interface(d: DeckFile, uses_dll: bool) -> dict[str, Any]:
    """The BLADED INTERFACE section and its torque-speed table; in case-file terms when a DLL is used."""
    names = {n: d.string(n) for n in ("DLL_FileName", "DLL_InFile", "DLL_ProcName")}
    dll_dt = d.real_or_default("DLL_DT")
    ramp = d.logical("DLL_Ramp")
    cutoff = d.real("BPCutoff")
    north = d.real("NacYaw_North")
    ptch = d.integer("Ptch_Cntrl")
    records = {n: d.real(n) for n, _ in _ZERO_RECORDS}
    ntrq = d.integer("DLL_NumTrq")
    d.next_content("the column names of the torque-speed table (GenSpd_TLU GenTrq_TLU)")
    d.next_content("the units line of the torque-speed table")
    for r in range(max(ntrq, 0)):
        lineno, text = d.next_content(f"row {r + 1} of {ntrq} of the torque-speed table")
        try:
            speed_torque = [to_float(t) for t in tokens(text)[:2]]
        except ValueError:
            speed_torque = []
        if len(speed_torque) != 2:
            raise d.error(lineno, f"two numbers (GenSpd_TLU, GenTrq_TLU) in row {r + 1} of the torque-speed table",
                          repr(text.strip()))
    if not uses_dll:
        return {}
    if ptch not in (0, 1):
        raise d.error(d.line("Ptch_Cntrl"), "Ptch_Cntrl = 0 (collective) or 1 (individual pitch)", str(ptch))
    for n, record in _ZERO_RECORDS:
        if records[n] != 0.0:
            raise d.error(d.line(n), f"{n} = 0 (kanewt passes 0 in avrSWAP record {record})", str(records[n]))
    if ntrq != 0:
        raise d.error(d.line("DLL_NumTrq"), "DLL_NumTrq = 0 (kanewt passes no torque-speed table, record 26)",
                      str(ntrq))
    library = resolve(d, names["DLL_FileName"], "the controller library", "DLL_FileName")
    infile = resolve(d, names["DLL_InFile"], "the controller input file", "DLL_InFile")
    return {"dll": _library(library), "dll_input": os.path.abspath(infile), "dll_proc": names["DLL_ProcName"],
            "dll_dt": dll_dt, "dll_ramp": ramp, "bp_cutoff": cutoff, "nac_yaw_north": north,
            "individual_pitch": ptch == 1}


def _library(path: Path) -> str:
    """``"rosco"`` when ``path`` is the library of the installed ``rosco`` package (the same file, e.g. through a
    link, :func:`harness.physics.controller.rosco.find_rosco`), else its absolute path."""
    from harness.physics.controller.rosco import find_rosco

    try:
        rosco = find_rosco(require_version=None).library
    except KanewtError:
        return os.path.abspath(path)
    return ROSCO if rosco.is_file() and os.path.samefile(rosco, path) else os.path.abspath(path)


def read_servodyn(path: Path, dt: float, tmax: float) -> dict[str, Any]:
    """The ServoDyn file; ``dt``/``tmax`` are the glue code's ``DT`` and ``TMax`` (s).

    Returns the spec values (``GenEff``, ``TimGenOn``, ``VS_*``, ``YawNeut``, ``YawSpr``, ``YawDamp``), ``PitNeut``
    (and where it was read, ``PitNeut_at``), ``control`` (the case's ``[control]`` table) and ``channels``.
    """
    d = DeckFile(path, what="ServoDyn file", includes=True)
    s: dict[str, Any] = {}
    d.skip("Echo")
    srv_dt = d.value("DT", to_float_or_default)
    if srv_dt is not None and abs(srv_dt - dt) > 1e-9 * dt:
        raise d.error(d.pos, f'DT = "default" or the glue-code DT = {dt} s (ServoDyn sub-steps are not modelled)',
                      str(srv_dt))
    _pitch(d, s, tmax)
    _generator(d, s, tmax)
    _brake_yaw_others(d, s, tmax)
    uses_dll = s["VSContrl"] == 5 or s["PCMode"] == 5
    control: dict[str, Any] = {"VSContrl": s["VSContrl"], "PCMode": s["PCMode"]}
    control.update(_bladed_interface(d, uses_dll))
    d.skip("SumPrint", "OutFile", "TabDelim", "OutFmt", "TStart")
    s["channels"] = d.outlist()
    s["control"] = control
    return s


__all__ = ["read_servodyn"]
