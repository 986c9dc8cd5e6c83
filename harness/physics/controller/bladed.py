"""A Bladed-style controller library called through ctypes exactly as OpenFAST's ServoDyn calls it.

ServoDyn (``BladedInterface.f90`` at OpenFAST v5.0.0) always uses the *legacy* Bladed interface
(``BladedInterface_Init`` sets ``p%UseLegacyInterface = .TRUE.``): one C-bound procedure, by default
``DISCON``, with the signature (``BladedDLL_Legacy_Procedure``)::

    void DISCON(float *avrSWAP, int *aviFAIL, const char *accINFILE, char *avcOUTNAME, char *avcMSG);

* ``avrSWAP``: the swap array, single precision (``REAL(C_FLOAT)``), 1-based record numbers in the
  Bladed manual. ServoDyn always allocates the *extended* array (``ServoDyn_IO.f90`` hard-codes
  ``EXavrSWAP = .TRUE.``), ``EXavrSWAP_Size = 3300`` records (``BladedInterface_EX.f90``), zeroed once at
  initialisation and then kept between calls: records ServoDyn does not fill keep the values the DLL
  wrote (record 36, the brake flag, for instance).
* ``aviFAIL``: 0 on entry (ServoDyn resets it before every call); the DLL returns 0 (success), > 0
  (success, ``avcMSG`` is a warning; ServoDyn: ``ErrID_Info``) or < 0 (stop; ``ErrID_Fatal``).
* ``accINFILE``: the DLL input file name (``DLL_InFile``, made absolute relative to the ServoDyn file),
  NUL-terminated; record 50 holds its length + 1.
* ``avcOUTNAME``: in: the simulation root name (ServoDyn's ``RootName``, which the glue code makes
  ``<OutFileRoot>.SrvD``), NUL-terminated, in a buffer of ``avcOUTNAME_LEN = max(len(root), 300 x 2 x
  (1 + ChanLen)) + 1 = 12601`` characters (record 64); record 51 holds ``len(root) + 1``. Out: logging
  channel names (``name:units;`` list) if the DLL returns any.
* ``avcMSG``: ``ErrMsgLen + 1 = 8197`` characters (record 49), set to NUL before the call; the DLL's
  message (read up to its first NUL) when ``aviFAIL /= 0``.

:class:`BladedDLL` owns the library handle, the swap array and the string buffers; it sets records
49, 50, 51 and 64 itself (the buffer sizes it passes) and leaves every other record to the caller
(:mod:`harness.physics.controller.servodyn` fills them as ``Fill_avrSWAP`` does).

Many controllers (ROSCO among them) keep their state in Fortran ``SAVE`` variables of the library,
and ROSCO refuses a second initialisation call in the same loaded library ("This ROSCO dynamic library
has already been loaded"). OpenFAST loads the library once per run; to give each :class:`BladedDLL`
the same fresh start, ``private_copy=True`` (the default) loads a private copy of the file (a new
inode, hence a new instance of the library's static data), after loading the original once so that
the copy's dependencies (for ROSCO: the wheel's bundled ``libgfortran``, found through the original's
``$ORIGIN`` run path) are already in the process. The copy is deleted right after it is mapped.
The dynamic loader matches dependencies by soname, so a library already loaded under the same name is
reused (SciPy's wheel bundles the very same ``libgfortran-8f1e9814.so.5.0.0`` as ROSCO's).

A Fortran DLL's console output (``PRINT *``) is buffered by libgfortran; when the library exports
``_gfortran_flush_i4`` (a gfortran-built DLL does, through its dependency), unit 6 is flushed after each
call so the messages appear when written rather than at process exit.
"""

from __future__ import annotations

import ctypes
import logging
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from harness.physics.controller.errors import ControllerAbort, ControllerLoadError

__all__ = [
    "BladedDLL",
    "EXAVRSWAP_SIZE",
    "ERR_MSG_LEN",
    "MAX_LOGGING_CHANNELS",
    "CHAN_LEN",
    "outname_buffer_length",
]

log = logging.getLogger(__name__)

EXAVRSWAP_SIZE = 3300          # BladedInterface_EX.f90, EXavrSWAP_Size
ERR_MSG_LEN = 8196             # NWTC_Base.f90, ErrMsgLen (ServoDyn passes LEN(ErrMsg) + 1 characters)
MAX_LOGGING_CHANNELS = 300     # BladedInterface.f90, MaxLoggingChannels (dynamic loading)
CHAN_LEN = 20                  # NWTC_Base.f90, ChanLen

_FLOAT_P = ctypes.POINTER(ctypes.c_float)


def outname_buffer_length(root: str) -> int:
    """``p%avcOUTNAME_LEN`` of ``BladedInterface_Init``: room for the root name or 300 ``name:units;`` pairs."""
    return max(len(os.fsencode(root)), MAX_LOGGING_CHANNELS * 2 * (1 + CHAN_LEN)) + 1


def _load_private_copy(path: Path) -> ctypes.CDLL:
    ctypes.CDLL(str(path))  # maps the original and its dependencies (never called)
    tmpdir = Path(tempfile.mkdtemp(prefix="kanewt-dll-"))
    try:
        copy = tmpdir / path.name
        shutil.copyfile(path, copy)
        return ctypes.CDLL(str(copy))
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)


#: the 0-based indices of records 49, 50, 51, 64 (the buffer lengths :meth:`BladedDLL.call` passes)
_LENGTH_RECORDS = np.array([48, 49, 50, 63])


class BladedDLL:
    """One loaded Bladed-style controller and its persistent ``avrSWAP`` array.

    Args:
        library: the shared library (``DLL_FileName``).
        proc_name: the procedure to call (``DLL_ProcName``, case sensitive; default ``"DISCON"``).
        swap_size: number of ``avrSWAP`` records (ServoDyn: 3300, the extended array).
        private_copy: load a private copy of the library (fresh static data; see the module docstring).

    Raises:
        ControllerLoadError: the file does not exist, cannot be loaded (the loader's message is quoted,
            e.g. a missing dependency), or has no procedure ``proc_name``.
    """

    def __init__(self, library: str | os.PathLike[str], proc_name: str = "DISCON", *,
                 swap_size: int = EXAVRSWAP_SIZE, private_copy: bool = True) -> None:
        path = Path(library).expanduser()
        if not path.is_file():
            raise ControllerLoadError(f"{path}: controller library not found (DLL_FileName)", str(path))
        if swap_size < 129:
            raise ControllerLoadError(f"{path}: avrSWAP needs at least 129 records, asked for {swap_size}", str(path))
        self.library = path.resolve()
        self.proc_name = proc_name
        try:
            self._lib = _load_private_copy(self.library) if private_copy else ctypes.CDLL(str(self.library))
        except OSError as err:
            raise ControllerLoadError(f"{self.library}: cannot load the controller library: {err}",
                                      str(self.library)) from err
        try:
            proc = getattr(self._lib, proc_name)
        except AttributeError:
            raise ControllerLoadError(f"{self.library}: the library has no procedure {proc_name!r} "
                                      "(DLL_ProcName, case sensitive)", str(self.library)) from None
        proc.restype = None
        proc.argtypes = [_FLOAT_P, ctypes.POINTER(ctypes.c_int), ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p]
        self._proc = proc
        # a Fortran DLL's PRINT output sits in libgfortran's buffer until exit; flush unit 6 after each call
        flush = getattr(self._lib, "_gfortran_flush_i4", None)
        self._flush_stdout = None
        if flush is not None:
            flush.restype, flush.argtypes = None, [ctypes.POINTER(ctypes.c_int)]
            self._stdout_unit = ctypes.c_int(6)
            self._flush_stdout = (flush, ctypes.byref(self._stdout_unit))
        self.swap = np.zeros(swap_size, dtype=np.float32)
        self._fail = ctypes.c_int(0)
        self._msg = ctypes.create_string_buffer(ERR_MSG_LEN + 1)
        self._swap_ptr = self.swap.ctypes.data_as(_FLOAT_P)
        self._names: tuple[str, str] | None = None
        self._infile = b"\0"
        self._root = b""
        self._outname = ctypes.create_string_buffer(1)
        self.messages: list[str] = []
        self.logging_channels = ""
        self.closed = False

    # -- records ---------------------------------------------------------------------------------------------------
    def __getitem__(self, record: int) -> float:
        """``avrSWAP(record)`` (1-based, as in the Bladed manual), as a Python float."""
        return float(self.swap[record - 1])

    def __setitem__(self, record: int, value: float) -> None:
        self.swap[record - 1] = value

    # -- calling ---------------------------------------------------------------------------------------------------
    def call(self, in_file: str | os.PathLike[str], root_name: str) -> str:
        """Call the procedure once with the current ``avrSWAP``; return the DLL's warning ("" if none).

        ``in_file`` is passed as ``accINFILE`` and ``root_name`` as ``avcOUTNAME``. Records 49, 50, 51
        and 64 are set to the buffer lengths passed (``Fill_avrSWAP``). On the initialisation call
        (``avrSWAP(1) = 0``) the input file must be a readable file and the root name's folder a
        writable folder, else :class:`ControllerLoadError` (checked here: a Fortran DLL that cannot open
        a file stops the process).

        Raises:
            ControllerAbort: the DLL returned ``aviFAIL < 0`` (its message is carried).
        """
        if self.closed:
            raise ControllerLoadError(f"{self.library}: the controller library was already closed", str(self.library))
        key = (os.fspath(in_file), root_name)
        if key != self._names:
            self._set_names(*key)
        infile, root = self._infile, self._root
        if int(round(self[1])) == 0:
            _check_files(Path(os.fsdecode(infile[:-1])), Path(root_name), self.library)
        self._outname.value = root  # ServoDyn re-sends the root name on every call
        self._msg[0] = b"\0"
        self.swap[_LENGTH_RECORDS] = self._lengths     # records 49, 50, 51, 64
        self._fail.value = 0
        self._proc(self._swap_ptr, ctypes.byref(self._fail), infile, self._outname, self._msg)
        if self._flush_stdout is not None:
            self._flush_stdout[0](self._flush_stdout[1])
        fail = self._fail.value
        if fail == 0:
            return ""
        message = self._msg.value.decode("utf-8", errors="replace").strip()
        if fail < 0:
            raise ControllerAbort(message, library=str(self.library), time=self[2], status=int(round(self[1])),
                                  fail=fail)
        self.messages.append(message)
        log.info("%s (t = %.4f s): %s", self.library.name, self[2], message)
        return message

    def _set_names(self, in_file: str, root_name: str) -> None:
        self._names = (in_file, root_name)
        self._infile = os.fsencode(in_file) + b"\0"
        self._root = os.fsencode(root_name)
        if len(self._outname) < outname_buffer_length(root_name):
            self._outname = ctypes.create_string_buffer(outname_buffer_length(root_name))
        self._lengths = np.array([len(self._msg), len(self._infile), len(self._root) + 1, len(self._outname)],
                                 dtype=np.float32)

    def close(self) -> None:
        """Release the library handle (the caller makes the final ``avrSWAP(1) = -1`` call first)."""
        if self.closed:
            return
        self.closed = True
        handle = getattr(self._lib, "_handle", None)
        dlclose = getattr(ctypes, "_dlclose", None) or getattr(__import__("_ctypes"), "dlclose", None)
        if handle and dlclose is not None:
            try:
                dlclose(handle)
            except OSError:  # pragma: no cover - the handle stays mapped; harmless
                pass

    def __enter__(self) -> BladedDLL:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _check_files(in_file: Path, root: Path, library: Path) -> None:
    if not in_file.is_file():
        raise ControllerLoadError(f"{in_file}: controller input file not found (DLL_InFile of {library.name})",
                                  str(in_file))
    if not os.access(in_file, os.R_OK):
        raise ControllerLoadError(f"{in_file}: controller input file is not readable", str(in_file))
    folder = root.parent if str(root.parent) else Path(".")
    if not folder.is_dir():
        raise ControllerLoadError(f"{folder}: folder for the controller's output files (root {root.name!r}) "
                                  "does not exist", str(folder))
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ControllerLoadError(f"{folder}: folder for the controller's output files is not writable",
                                  str(folder))
