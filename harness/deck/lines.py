"""Line-by-line reading of OpenFAST input files with OpenFAST's conventions.

OpenFAST input files are sequences of *value-then-name* lines (``63   TipRad  - comment``), separated by
section lines (``---- BLADE ----``, ``====``) and, in AirfoilInfo files, ``!`` comments. Strings may be
quoted, logicals are ``True/False/T/F`` in any case, some reals accept ``"default"``, several values may
precede one name separated by commas or blanks, OutList blocks end in ``END``, and tables are found by
their column names (NWTC_IO ReadVar, ReadCom, ReadOutputList, ParseAry). Lines whose first character is one
of NWTC_IO's comment characters ``!#%`` are comments (NWTC_IO ReadComFile/ReadLine).

Some variables are *optional*: OpenFAST's parsers try ``ParseVar`` and, when the line does not carry the
variable's name, keep the line for the next variable and use a default (for example AirfoilInfo.f90,
ReadAFfile: ``BL_file``, ``RelThickness``; AeroDyn_IO.f90, ParsePrimaryFileInfo: ``newInputMissing``).
:meth:`DeckFile.optional` does the same: it reads the variable if the next line names it and otherwise
leaves the cursor where it was.

Unlike ElastoDyn's ``ReadVar`` (which ignores the name), :class:`DeckFile` checks that every line carries
the expected variable name, so an input file of another format version fails at the first misplaced line
with ``FILE:LINE: expected variable 'X', found ...`` instead of silently misparsing.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from harness.errors import DeckError, MissingDeckFile

_TOKEN = re.compile(r'"[^"]*"|\'[^\']*\'|[^\s,]+')
_TRUE = {"true", "t", ".true."}
_FALSE = {"false", "f", ".false."}


def tokens(text: str) -> list[str]:
    """Split a line into tokens: quoted strings stay whole; blanks and commas separate."""
    return _TOKEN.findall(text)


def unquote(tok: str) -> str:
    if len(tok) >= 2 and tok[0] == tok[-1] and tok[0] in "\"'":
        return tok[1:-1]
    return tok


def is_separator(text: str) -> bool:
    s = text.strip()
    return not s or s.startswith(("--", "==", "!", "#", "%"))


def _short(text: str, n: int = 70) -> str:
    s = text.strip()
    return repr(s if len(s) <= n else s[: n - 3] + "...")


class DeckFile:
    """A cursor over one OpenFAST input file.

    ``header_lines`` lines at the top (file type line and title) are skipped, as OpenFAST does.
    """

    def __init__(self, path: Path, header_lines: int = 2, what: str = "input file", includes: bool = False) -> None:
        self.path = Path(path)
        main = self._read(self.path, what, None)
        #: (file, 1-based line) each line of :attr:`lines` comes from (differs from this file after an include).
        self.origins: list[tuple[str, int]] = [(str(self.path), i + 1) for i in range(len(main))]
        self.lines = main
        if includes:
            self.lines, self.origins = self._expand(self.path, main, depth=0)
        self._main_lines = len(main)
        if len(self.lines) < header_lines:
            raise DeckError(str(self.path), len(self.lines) + 1, f"{header_lines} header lines",
                            "end of file (empty or truncated file?)")
        self.pos = header_lines
        #: 1-based line number at which each variable was read (lower-case name), for later error messages.
        self.line_of: dict[str, int] = {}
        self.title = self.lines[1].strip() if len(self.lines) > 1 else ""

    @staticmethod
    def _read(path: Path, what: str, included_by: tuple[str, int] | None) -> list[str]:
        if not path.is_file():
            file, line = included_by if included_by else (str(path), None)
            found = "no such file" if included_by is None else f"no file {path}"
            raise MissingDeckFile(file, line, f"an existing {what}", found)
        try:
            return path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError as exc:
            raise DeckError(str(path), None, f"a readable {what}", str(exc)) from exc

    def _expand(self, path: Path, lines: list[str], depth: int) -> tuple[list[str], list[tuple[str, int]]]:
        """Lines with every ``@file`` line replaced by that file's lines, recursively (NWTC_IO ReadComFile;
        the file name is relative to the including file, ParseInclInfo)."""
        out: list[str] = []
        origins: list[tuple[str, int]] = []
        for i, text in enumerate(lines, start=1):
            stripped = text.lstrip()
            if not stripped.startswith("@"):
                out.append(text)
                origins.append((str(path), i))
                continue
            toks = tokens(stripped[1:])
            if not toks or depth > 10 or (len(toks) > 1 and toks[1].upper() == "IN"):
                raise DeckError(str(path), i, "an include line '@FILE' (kanewt reads whole included files)",
                                _short(text))
            inc = Path(unquote(toks[0]))
            inc = inc if inc.is_absolute() else path.parent / inc
            sub, sub_origins = self._expand(inc, self._read(inc, "included file", (str(path), i)), depth + 1)
            out += sub
            origins += sub_origins
        return out, origins

    # -- low level -------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return str(self.path)

    def where(self, lineno: int | None) -> tuple[str, int | None]:
        """The file and 1-based line of line ``lineno`` of :attr:`lines` (past the end: this file's end)."""
        if lineno is None:
            return self.name, None
        if 1 <= lineno <= len(self.origins):
            return self.origins[lineno - 1]
        return self.name, self._main_lines + 1

    def error(self, lineno: int | None, expected: str, found: str, hint: str = "") -> DeckError:
        file, line = self.where(lineno)
        return DeckError(file, line, expected, found, hint)

    def next_content(self, expected: str) -> tuple[int, str]:
        """The next non-separator line as ``(1-based line number, text)``."""
        while self.pos < len(self.lines):
            text = self.lines[self.pos]
            self.pos += 1
            if not is_separator(text):
                return self.pos, text
        raise self.error(len(self.lines) + 1, expected, "end of file (file truncated?)")

    def next_line(self, expected: str) -> tuple[int, str]:
        """The next line whatever it holds (for table header and units lines)."""
        if self.pos >= len(self.lines):
            raise self.error(len(self.lines) + 1, expected, "end of file (file truncated?)")
        self.pos += 1
        return self.pos, self.lines[self.pos - 1]

    # -- variables -------------------------------------------------------------------------------
    def raw(self, name: str, count: int = 1) -> tuple[int, list[str]]:
        """Read the line holding variable ``name``; return its line number and the ``count`` value tokens."""
        lineno, text = self.next_content(f"variable '{name}'")
        toks = tokens(text)
        lowered = [unquote(t).lower() for t in toks]
        key = name.lower()
        if key not in lowered[1:]:
            raise self.error(lineno, f"variable '{name}'", _short(text))
        idx = lowered.index(key, 1)
        values = toks[:idx]
        if len(values) < count:
            raise self.error(lineno, f"{count} value(s) before '{name}'", _short(text))
        self.line_of[key] = lineno
        return lineno, values[:count]

    def line(self, name: str) -> int | None:
        """The line at which variable ``name`` was read (``None`` if it has not been read)."""
        return self.line_of.get(name.lower())

    def value(self, name: str, conv: Callable[[str], Any]) -> Any:
        lineno, vals = self.raw(name)
        return self._convert(lineno, name, vals[0], conv)

    def values(self, name: str, count: int, conv: Callable[[str], Any]) -> list[Any]:
        lineno, vals = self.raw(name, count)
        return [self._convert(lineno, name, v, conv) for v in vals]

    def real(self, name: str) -> float:
        return self.value(name, to_float)

    def integer(self, name: str) -> int:
        return self.value(name, to_int)

    def logical(self, name: str) -> bool:
        return self.value(name, to_bool)

    def string(self, name: str) -> str:
        return self.value(name, unquote)

    def real_or_default(self, name: str) -> float | None:
        return self.value(name, to_float_or_default)

    def require(self, name: str, conv: Callable[[str], Any], want: Any, expected: str) -> Any:
        """Read ``name``; unless it equals ``want``, raise an error stating ``expected`` and the value."""
        value = self.value(name, conv)
        if value != want:
            raise self.error(self.line(name), expected, str(value))
        return value

    def skip(self, *names: str) -> None:
        """Read and discard variables (their names are still checked)."""
        for n in names:
            self.raw(n)

    def has_next(self, name: str) -> bool:
        """Whether the next non-separator line carries variable ``name`` (the cursor does not move)."""
        pos = self.pos
        while pos < len(self.lines) and is_separator(self.lines[pos]):
            pos += 1
        if pos >= len(self.lines):
            return False
        lowered = [unquote(t).lower() for t in tokens(self.lines[pos])]
        return name.lower() in lowered[1:]

    def optional(self, name: str, conv: Callable[[str], Any], default: Any) -> Any:
        """Variable ``name`` if the next line carries it, else ``default`` with the cursor left in place
        (an optional input line, as OpenFAST's parsers treat it)."""
        return self.value(name, conv) if self.has_next(name) else default

    def rest(self) -> list[tuple[int, str]]:
        """The remaining non-separator lines as ``(1-based line number, text)`` (the cursor moves to the end)."""
        out = [(i + 1, self.lines[i]) for i in range(self.pos, len(self.lines)) if not is_separator(self.lines[i])]
        self.pos = len(self.lines)
        return out

    def _convert(self, lineno: int, name: str, tok: str, conv: Callable[[str], Any]) -> Any:
        try:
            return conv(tok)
        except ValueError:
            kind = {to_float: "a real number", to_int: "an integer", to_bool: "True/False",
                    to_float_or_default: 'a real number or "default"'}.get(conv, "a value")
            raise self.error(lineno, f"{kind} for '{name}'", repr(tok)) from None

    # -- blocks ----------------------------------------------------------------------------------
    def outlist(self, keyword: str = "outlist") -> list[str]:
        """An ``OutList`` block: the keyword line, then channel names until an item starting with ``END``.

        As NWTC_IO ReadOutputList/ReadOutputListFromFileInfo: each line contributes its first list-directed
        item, a quoted string holding one or more names separated by blanks or commas, or one unquoted word;
        the block ends at the first item whose first three characters are ``END`` (any case).
        """
        lineno, text = self.next_content(f"'{keyword}'")
        if not any(unquote(t).lower().startswith(keyword) for t in tokens(text)[:2]):
            raise self.error(lineno, f"'{keyword}'", _short(text))
        names: list[str] = []
        while True:
            lineno, text = self.next_content("END of the OutList")
            toks = tokens(text)
            item = unquote(toks[0]) if toks else ""
            if item[:3].upper() == "END":
                return names
            names.extend(w for w in re.split(r"[\s,]+", item) if w)

    def table(self, columns: list[str], nrows: int, what: str, first_n: int | None = None,
              optional: tuple[str, ...] = (), all_columns: bool = True) -> dict[str, np.ndarray]:
        """A table with a column-name line and a units line, then ``nrows`` rows of numbers.

        Columns are found by name (case-insensitive); with ``first_n`` the first ``first_n`` columns are
        taken in order instead (ElastoDyn reads the tower table that way), the names being checked.
        Columns in ``optional`` may be absent; they are then left out of the result. Each row must hold a
        value for every column of the header (ElastoDyn's blade table) or, with ``all_columns=False``, up to
        the last column read (AeroDyn_IO.f90, ConvertLineToCols reads ``MAXVAL(Indx)`` words).
        """
        lineno, header = self.next_content(f"the column names of the {what} table")
        names = [unquote(t) for t in tokens(header)]
        lower = [n.lower() for n in names]
        index: dict[str, int] = {}
        for i, col in enumerate(columns):
            if first_n is not None:
                if i >= len(lower) or lower[i] != col.lower():
                    raise self.error(lineno, f"column {i + 1} of the {what} table named '{col}'",
                                     _short(header))
                index[col] = i
            elif col.lower() in lower:
                index[col] = lower.index(col.lower())
            elif col not in optional:
                raise self.error(lineno, f"a column '{col}' in the {what} table", _short(header))
        self.next_line(f"the units line of the {what} table")
        columns = [c for c in columns if c in index]
        ncols = len(names) if all_columns else max(index.values()) + 1
        data = np.empty((nrows, len(columns)))
        for r in range(nrows):
            lineno, text = self.next_line(f"row {r + 1} of {nrows} of the {what} table")
            toks = tokens(text)
            if len(toks) < ncols:
                raise self.error(lineno, f"{ncols} columns in row {r + 1} of the {what} table",
                                 f"{len(toks)} value(s): {_short(text)}")
            for c, col in enumerate(columns):
                tok = toks[index[col]]
                try:
                    data[r, c] = to_float(tok)
                except ValueError:
                    raise self.error(lineno, f"a number in column '{col}' of the {what} table",
                                     repr(tok)) from None
        return {col: data[:, c].copy() for c, col in enumerate(columns)}


def to_float(tok: str) -> float:
    t = unquote(tok).strip().replace("D", "E").replace("d", "e")
    v = float(t)
    if not np.isfinite(v):
        raise ValueError(tok)
    return v


def to_float_or_default(tok: str) -> float | None:
    if unquote(tok).strip().lower() == "default":
        return None
    return to_float(tok)


def to_int(tok: str) -> int:
    t = unquote(tok).strip()
    v = float(t.replace("D", "E").replace("d", "e"))
    if not v.is_integer():
        raise ValueError(tok)
    return int(v)


def to_bool(tok: str) -> bool:
    t = unquote(tok).strip().lower()
    if t in _TRUE:
        return True
    if t in _FALSE:
        return False
    raise ValueError(tok)


def resolve(base: DeckFile, name: str, what: str, var: str, line: int | None = None) -> Path:
    """The file ``name`` given by variable ``var`` of ``base`` (relative to ``base``'s folder, as OpenFAST's
    ``PathIsRelative`` handling does); it must exist. The error names ``base``, the line and the path."""
    path = Path(name)
    if not path.is_absolute():
        path = base.path.parent / path
    if not path.is_file():
        raise MissingDeckFile(base.name, base.line(var) if line is None else line,
                              f"{what} named by '{var}' to exist", f"no file {path}")
    return path
