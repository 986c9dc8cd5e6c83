"""ServoDyn of a case (``[control]``) for every structural backend, and where a controller's files go.

:func:`servodyn_session` is the one entry point a backend uses::

    with servodyn_session(spec, case, output_dir=options.output_dir, stem=options.output_stem) as servo:
        ...  # LooseServoCoupling(servo) in the step loop
    servo.output_files   # the controller's files kept beside the results (empty without an output folder)

What it builds (:class:`~harness.physics.controller.servo.ServoDyn`): ``VSContrl`` 0/1/5 and ``PCMode`` 0/5 of
the case; ``PitNeut`` = the case's initial ``BlPitch`` (the reference decks set ``PitNeut = BlPitch``; see the
PitNeut trap in :mod:`harness.physics.controller.pitch`); ``GenEff``, ``TimGenOn``, the simple-VS constants
and the yaw spring ``YawSpr``/``YawDamp``/``YawNeut`` from the turbine spec. With ``VSContrl = 5`` or
``PCMode = 5`` the Bladed DLL: ``control.dll = "rosco"`` is ROSCO 2.10.6's ``libdiscon.so``
(:func:`~harness.physics.controller.rosco.find_rosco`, settings of ROSCO's NREL-5MW ServoDyn file:
:func:`~harness.physics.controller.rosco.rosco_settings`), any other value a library path; ``dll_input``,
``dll_proc``, ``dll_dt``, ``dll_ramp``, ``bp_cutoff``, ``nac_yaw_north``, ``individual_pitch`` are ServoDyn's
``DLL_InFile``, ``DLL_ProcName``, ``DLL_DT``, ``DLL_Ramp``, ``BPCutoff``, ``NacYaw_North``, ``Ptch_Cntrl``.

Controller files (ROSCO's ``<stem>.RO.dbg`` with ``LoggingLevel = 1``): the DLL gets the root name
``<work>/<stem>.SrvD`` in a fresh private folder ``<work>``, never the (possibly read-only) folder of its input
file. When the run succeeds the files are moved (``os.replace``) into ``output_dir`` (``kanewt simulate``
passes the folder of ``--out``, and ``--out X.out`` gives the stem ``X``); without an ``output_dir`` (a run in
memory: the gates, ``kanewt compare BACKEND``) the private folder is a temporary one and is deleted with its
files: a :class:`~harness.results.Result` carries channels, not side files. When the run fails (a missing
library or procedure, the DLL's abort flag, any other error) the private folder is deleted and nothing is
written to ``output_dir``.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from harness.errors import CaseError
from harness.physics.controller.rosco import rosco_settings
from harness.physics.controller.servo import ServoDyn
from harness.physics.controller.servodyn import BladedInterface, BladedSettings
from harness.physics.controller.simple_vs import SimpleVSController
from harness.spec.case_parts import ROSCO
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

__all__ = ["servodyn_session", "servodyn_from_case", "bladed_settings_from_case"]


def bladed_settings_from_case(spec: TurbineSpec, case: Case, output_root: Path) -> BladedSettings:
    """ServoDyn's BLADED INTERFACE settings of ``case`` (module docstring); ``output_root`` is the path prefix of
    the controller's files (``avcOUTNAME = <output_root>.SrvD``)."""
    ctl = case.control
    if ctl.dll_input is None or ctl.dll is None:
        raise CaseError(f"case {case.name!r}: VSContrl = 5 or PCMode = 5 needs control.dll and control.dll_input")
    pitch = math.radians(case.initial.BlPitch)
    common: dict[str, Any] = {
        "proc_name": ctl.dll_proc, "dll_dt": ctl.dll_dt, "dll_ramp": ctl.dll_ramp, "bp_cutoff": ctl.bp_cutoff,
        "nac_yaw_north": math.radians(ctl.nac_yaw_north), "ptch_cntrl": 1 if ctl.individual_pitch else 0,
        "vscontrl": ctl.VSContrl, "pcmode": ctl.PCMode, "tim_gen_on": spec.generator.TimGenOn,
        "yaw_spr": spec.yaw.YawSpr, "yaw_damp": spec.yaw.YawDamp, "yaw_neut": math.radians(spec.yaw.YawNeut),
        "air_dens": spec.environment.AirDens, "num_blades": spec.rotor.NumBl,
    }
    gen_eff = spec.generator.GenEff / 100.0
    if ctl.dll == ROSCO:
        return rosco_settings(ctl.dll_input, output_root, dt=case.sim.dt, bl_pitch_init=pitch, gen_eff=gen_eff,
                              **common)
    blades = (pitch,) * spec.rotor.NumBl
    return BladedSettings(library=Path(ctl.dll), in_file=Path(ctl.dll_input).resolve(),
                          root_name=f"{Path(output_root).resolve()}.SrvD", dt=case.sim.dt, bl_pitch_init=blades,
                          pit_neut=blades, gen_eff=gen_eff, **common)


def servodyn_from_case(spec: TurbineSpec, case: Case, output_root: Path | None = None) -> ServoDyn:
    """The case's :class:`ServoDyn` (module docstring); ``output_root`` is required when the case uses a DLL.

    Raises:
        ControllerLoadError: the DLL or its input file cannot be used (missing, no such procedure, ROSCO not
            installed; the message names the file).
    """
    ctl = case.control
    dll = None
    if ctl.uses_dll:
        if output_root is None:
            raise CaseError(f"case {case.name!r} calls a controller DLL: it needs a folder for the DLL's files")
        dll = BladedInterface(bladed_settings_from_case(spec, case, output_root))
    g, y = spec.generator, spec.yaw
    return ServoDyn(dt=case.sim.dt, vscontrl=ctl.VSContrl, pcmode=ctl.PCMode,
                    pit_neut=(math.radians(case.initial.BlPitch),) * spec.rotor.NumBl, gen_eff=g.GenEff / 100.0,
                    yaw_spr=y.YawSpr, yaw_damp=y.YawDamp, yaw_neut=math.radians(y.YawNeut), tim_gen_on=g.TimGenOn,
                    simple_vs=SimpleVSController.from_spec(spec) if ctl.VSContrl == 1 else None, dll=dll)


def _output_folder(output_dir: str | os.PathLike[str] | None) -> Path | None:
    if output_dir is None:
        return None
    folder = Path(output_dir)
    if not folder.is_dir():
        raise CaseError(f"{folder}: output folder for the controller's files does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CaseError(f"{folder}: output folder for the controller's files is not writable")
    return folder


@contextmanager
def servodyn_session(spec: TurbineSpec, case: Case, *, output_dir: str | os.PathLike[str] | None = None,
                     stem: str | None = None) -> Iterator[ServoDyn]:
    """The case's ServoDyn for one run: closed (the DLL's final call) when the block ends, its files then kept in
    ``output_dir`` as ``<stem>.*`` (default stem: the case name) or deleted (module docstring).

    After the block, ``servo.output_files`` lists the files kept (absolute paths).
    """
    folder = _output_folder(output_dir)
    work = Path(tempfile.mkdtemp(prefix=".kanewt-servo-", dir=folder)) if case.control.uses_dll else None
    try:
        servo = servodyn_from_case(spec, case, None if work is None else work / (stem or case.name))
        with servo:
            yield servo
        if work is not None and folder is not None:
            for path in sorted(work.iterdir()):
                target = folder / path.name
                os.replace(path, target)
                servo.output_files.append(target.resolve())
    finally:
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
