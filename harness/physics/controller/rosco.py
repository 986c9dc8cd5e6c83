"""ROSCO, NREL's reference controller, as kanewt uses it: the compiled ``libdiscon.so`` of the ``rosco`` wheel.

Installation: kanewt needs only the controller library, not ROSCO's Python toolbox (whose dependencies,
``wisdem``, ``openfast_io``, ``pyzmq``, ``control``, ... are heavy). ``pip install --no-deps rosco==2.10.6``
installs the manylinux wheel as it is: ``rosco/lib/libdiscon.so`` with its own ``libgfortran``,
``libquadmath`` and ``libmvec`` in ``rosco.libs/`` (found through the library's ``$ORIGIN`` run path), so
the only system libraries it needs are ``libc``/``libm``, ``libgcc_s`` and ``libz`` (glibc >= 2.28,
present on any Debian >= 10). The wheel also installs the top-level folders ``Examples/`` (the test
cases, among them ``Examples/Test_Cases/NREL-5MW/DISCON.IN`` and ``Cp_Ct_Cq.NREL5MW.txt``), ``docs/``
and ``Matlab_Toolbox/`` into site-packages.

:func:`find_rosco` locates the library through the installed distribution's file list
(``importlib.metadata``), without importing the ``rosco`` package; ``KANEWT_ROSCO_LIB`` overrides it.

ROSCO 2.10.6 behaviour that matters to a caller (from its Fortran source in the wheel,
``rosco/controller/src``):

* It reads its input file and the files it names (``PerfFileName`` when ``WE_Mode > 0``, ``OL_Filename``
  when ``OL_Mode > 0``) with Fortran ``OPEN`` without status checks: a missing file ends the *process*.
  :func:`check_discon` verifies them beforehand. Relative names are relative to the input file's folder.
* Debug files (``LoggingLevel`` 1, 2, 3) are ``<root>.RO.dbg``, ``.RO.dbg2``, ``.RO.dbg3`` where ``<root>``
  is ``avcOUTNAME`` without its last extension: pass ``"<folder>/<case>.SrvD"`` (as ServoDyn does) so that
  a dot in a folder name is not taken for the extension. :func:`rosco_settings` does this.
* It keeps its state in ``SAVE`` variables and rejects a second initialisation of the same loaded
  library, hence :class:`~harness.physics.controller.bladed.BladedDLL`'s private copies.
* After the first call it ignores the measured pitch (records 4, 33, 34) and uses its own previous
  command instead (``ReadAvrSWAP``); it uses records 2, 3, 14, 15, 20, 21, 23, 24, 27, 30-32, 37, 53,
  54, 60, 61, 83 (and 1001-1018 with ``Ext_Interface = 1``).
"""

from __future__ import annotations

import importlib.metadata
import os
import re
from dataclasses import dataclass
from pathlib import Path

from harness.physics.controller.errors import ControllerLoadError
from harness.physics.controller.servodyn import BladedSettings

__all__ = ["RoscoInstall", "find_rosco", "check_discon", "rosco_settings", "ROSCO_VERSION"]

ROSCO_VERSION = "2.10.6"      # the version of the OpenFAST reference runs
ENV_LIBRARY = "KANEWT_ROSCO_LIB"
_LIB = "rosco/lib/libdiscon.so"
_NREL5MW = "Examples/Test_Cases/NREL-5MW"
INSTALL_HINT = f"install it with: pip install --no-deps rosco=={ROSCO_VERSION}"


@dataclass(frozen=True)
class RoscoInstall:
    """Where ROSCO is: ``library`` (``libdiscon.so``), ``version`` and the wheel's NREL-5MW example folder
    ``nrel5mw`` (``DISCON.IN``, ``Cp_Ct_Cq.NREL5MW.txt``; None when not installed from the wheel)."""

    library: Path
    version: str | None
    nrel5mw: Path | None

    @property
    def nrel5mw_discon(self) -> Path:
        """The wheel's ``Examples/Test_Cases/NREL-5MW/DISCON.IN``."""
        if self.nrel5mw is None:
            raise ControllerLoadError(f"ROSCO's NREL-5MW example files are not installed; {INSTALL_HINT}")
        return self.nrel5mw / "DISCON.IN"


def find_rosco(require_version: str | None = ROSCO_VERSION) -> RoscoInstall:
    """Locate ROSCO's controller library without importing the ``rosco`` Python package.

    Order: the environment variable ``KANEWT_ROSCO_LIB`` (a path to ``libdiscon.so``), then the installed
    ``rosco`` distribution's file list. ``require_version`` (default 2.10.6, the reference runs' version;
    None for any) is checked against the installed distribution.

    Raises:
        ControllerLoadError: not installed (with the install command), wrong version, or the library file
            is missing from the installation.
    """
    env = os.environ.get(ENV_LIBRARY)
    if env:
        path = Path(env).expanduser()
        if not path.is_file():
            raise ControllerLoadError(f"{path}: ROSCO library named by {ENV_LIBRARY} not found", str(path))
        return RoscoInstall(path, None, None)
    try:
        dist = importlib.metadata.distribution("rosco")
    except importlib.metadata.PackageNotFoundError:
        raise ControllerLoadError(f"the ROSCO controller (Python distribution 'rosco') is not installed; "
                                  f"{INSTALL_HINT}, or set {ENV_LIBRARY}") from None
    version = dist.version
    if require_version is not None and version != require_version:
        raise ControllerLoadError(f"ROSCO {version} is installed but {require_version} is required (the OpenFAST "
                                  f"reference runs use it); {INSTALL_HINT}")
    library = Path(str(dist.locate_file(_LIB)))
    if not library.is_file():
        raise ControllerLoadError(f"{library}: the rosco {version} installation has no {_LIB} (a source install "
                                  f"without the compiled controller?); {INSTALL_HINT}", str(library))
    examples = Path(str(dist.locate_file(_NREL5MW)))
    return RoscoInstall(library, version, examples if (examples / "DISCON.IN").is_file() else None)


def _discon_value(lines: list[str], name: str) -> str | None:
    """The value token before ``! name`` on a DISCON.IN line (quotes removed), or None if absent."""
    pattern = re.compile(rf"^\s*(\"[^\"]*\"|'[^']*'|\S+)\s[^!]*!\s*{re.escape(name)}\b")
    for line in lines:
        m = pattern.match(line)
        if m:
            return m.group(1).strip("\"'")
    return None


def _discon_int(lines: list[str], name: str, path: Path, default: int = 0) -> int:
    value = _discon_value(lines, name)
    if value is None:
        return default
    try:
        return int(float(value))
    except ValueError:
        raise ControllerLoadError(f"{path}: {name} must be an integer, found {value!r}", str(path)) from None


def check_discon(in_file: str | os.PathLike[str]) -> list[Path]:
    """Check a ROSCO input file before the library reads it; return the files it will open.

    Verifies the file exists and is readable, and that ``PerfFileName`` (``WE_Mode > 0``) and
    ``OL_Filename`` (``OL_Mode > 0``) name existing files (relative to the input file's folder), and
    rejects ``Echo = 1`` (ROSCO 2.10.6 builds the echo file's name from the root name cut to the input
    file name's length, which can put it anywhere).

    Raises:
        ControllerLoadError: naming the file and the DISCON.IN parameter.
    """
    path = Path(in_file)
    if not path.is_file() or not os.access(path, os.R_OK):
        raise ControllerLoadError(f"{path}: ROSCO input file (DLL_InFile) not found or not readable", str(path))
    lines = path.read_text(errors="replace").splitlines()
    if _discon_int(lines, "Echo", path) != 0:
        raise ControllerLoadError(f"{path}: Echo must be 0 (ROSCO's echo file name depends on the input file "
                                  "name's length, so its location is not controlled)", str(path))
    needed = []
    for name, mode in (("PerfFileName", "WE_Mode"), ("OL_Filename", "OL_Mode")):
        if _discon_int(lines, mode, path) <= 0:
            continue
        value = _discon_value(lines, name)
        if value is None:
            raise ControllerLoadError(f"{path}: {name} is missing ({mode} > 0 needs it)", str(path))
        target = Path(value) if Path(value).is_absolute() else path.parent / value
        if not target.is_file():
            raise ControllerLoadError(f"{target}: file named by {name} in {path} not found", str(target))
        needed.append(target)
    return needed


def rosco_settings(in_file: str | os.PathLike[str], output_root: str | os.PathLike[str], *, dt: float,
                   bl_pitch_init: float, gen_eff: float, library: str | os.PathLike[str] | None = None,
                   **overrides: object) -> BladedSettings:
    """:class:`BladedSettings` for ROSCO as in ROSCO's NREL-5MW ServoDyn file (the reference decks).

    ``output_root`` is the path prefix for the controller's files (``<output_root>.RO.dbg``); it is passed
    as ``avcOUTNAME = <output_root>.SrvD`` and must not point into a read-only input folder. ``bl_pitch_init``
    (rad) is ElastoDyn's initial pitch of every blade, also used as ``PitNeut``; ``gen_eff`` is GenEff/100.
    Defaults: ``Ptch_Cntrl = 1`` (individual pitch records 42-44), ``DLL_DT`` = ``dt``, no ramp,
    ``BPCutoff = 9999.9`` Hz, every ServoDyn record-parameter 0; ``overrides`` replace any field.

    Raises:
        ControllerLoadError: from :func:`find_rosco` and :func:`check_discon`, or an output folder that
            does not exist.
    """
    in_path = Path(in_file).resolve()
    check_discon(in_path)
    root = Path(output_root).resolve()
    if not root.parent.is_dir():
        raise ControllerLoadError(f"{root.parent}: folder for ROSCO's output files does not exist", str(root.parent))
    lib = Path(library) if library is not None else find_rosco().library
    pitch = (float(bl_pitch_init),) * 3
    fields: dict[str, object] = {"library": lib, "in_file": in_path, "root_name": f"{root}.SrvD", "dt": dt,
                                 "bl_pitch_init": pitch, "pit_neut": pitch, "ptch_cntrl": 1, "gen_eff": gen_eff}
    fields.update(overrides)
    return BladedSettings(**fields)  # type: ignore[arg-type]
