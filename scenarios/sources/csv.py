"""CSV logs: the reader's source, the writer, and the format's registry entry.

Format
------
One header row of channel names, each with its unit in brackets if it has one
(``speed [km/h]``, ``roll [deg]``); one row per time stamp below it.  The delimiter is
taken from the header (``,``, else ``;``, else tab); lines starting with ``#`` (before
or inside the data) and blank lines are skipped; a UTF-8 byte order mark and CRLF line
ends are accepted; the decimal separator is ``.``.  One column must be the time
(``time``, or mapped to it).  An *empty cell* means the channel has no sample at that
time stamp: a CSV export of CAN signals with different rates leaves the slower
channels empty in most rows, and each channel is read on its own time stamps.  A cell
reading ``nan`` (or ``inf``) is a sample with an invalid value.  Any other cell that is
not a number is an error.  A canonical column without a unit is taken to be in SI and
listed as a ``unit_assumed`` problem.

Reading
-------
The file is read in blocks of about :data:`BLOCK_CHARS` characters.  With pyarrow
installed (the ``fleet`` extra), :data:`FAST_READER` true and a file of at least
:data:`FAST_READER_MIN_BYTES`, pyarrow's multi-threaded CSV reader parses a block (every
column as float64, an empty cell as "no sample"); a block it refuses, or that holds a
``#`` (comments) or a ``(`` (pyarrow takes ``nan(...)`` for NaN, the numpy path refuses
it), goes to the numpy path: numpy's C reader (empty cells replaced by a sentinel number
first), and only a block that one refuses is parsed row by row, which is also where the
error messages with line and column come from.  Both parsers round the same text to the
same float64 (correctly rounded decimal conversion); the tests run on both paths.  Line
numbers count every line of the file (comments included). pyarrow costs memory: its
library and buffers add about 80 MB to the peak RSS of an analysis (10 h log at 100 Hz:
235 MB instead of 140 MB with 2 MiB blocks; larger blocks are faster and take more); its
buffers come from the system allocator, which gives them back, not from pyarrow's pool,
which keeps them.

Bounded resources: a header line longer than
:data:`~roadclass.scenarios.sources.options.MAX_HEADER_CHARS`, a data line longer than
:data:`~roadclass.scenarios.sources.options.MAX_LINE_CHARS` and more columns than
``ReadOptions.max_channels`` are refused before they are held or parsed; every line is
read once (no quadratic joining of a long line), so the reader is linear in the header
and the data.
"""
from __future__ import annotations

import csv
import math
import re
import warnings
from pathlib import Path
from typing import Mapping

import numpy as np

from roadclass.scenarios.sources.base import LogFormat, LogProblem
from roadclass.scenarios.sources.channel_map import ChannelMap, assign_channels, split_name_unit
from roadclass.scenarios.sources.options import MAX_HEADER_CHARS, MAX_LINE_CHARS, MAX_TIME_S, ReadOptions
from roadclass.scenarios.sources.resample import channel_streams, time_too_large
from roadclass.scenarios.sources.units import columns_in_units, resolve_unit, unit_assumed

__all__ = ["FORMAT", "BLOCK_CHARS", "FAST_READER", "FAST_READER_MIN_BYTES", "CsvSource", "open_csv", "sniff_csv",
           "write_csv"]

#: Rows of a CSV log are read in blocks of about this many characters.
BLOCK_CHARS = 1 << 21
#: Whether blocks are parsed with pyarrow's CSV reader when pyarrow is installed
#: (False: always the numpy path; the tests run both).
FAST_READER = True
#: Files smaller than this are parsed on the numpy path even with pyarrow: importing
#: pyarrow (about 0.15 s) costs more than it saves on them (about 9 ms per MB).
FAST_READER_MIN_BYTES = 16 << 20
#: pyarrow parses a block in pieces of this many bytes, on its thread pool.
_ARROW_PIECE = 1 << 19
#: Empty CSV cells are replaced by this number before parsing and mean "no sample".
_SENTINEL_TEXT = "-1.7976931348623157e308"
_SENTINEL = -np.finfo(float).max


def _arrow():
    """``(pyarrow, pyarrow.csv)`` if the fast reader is on and pyarrow is installed, else None."""
    if not FAST_READER:
        return None
    try:
        import pyarrow
        import pyarrow.csv
    except ImportError:
        return None
    return pyarrow, pyarrow.csv


def _loadtxt(lines: list[str], delim: str) -> np.ndarray:
    """numpy's C reader on a list of lines (comments and blank lines skipped)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
        return np.loadtxt(lines, delimiter=delim, ndmin=2, comments="#", quotechar='"')


class CsvSource:
    """An open CSV log (a :class:`~roadclass.scenarios.sources.base.LogSource`).

    Parameters
    ----------
    path : pathlib.Path
        The file.
    opts : ReadOptions
        Settings.
    cmap : ChannelMap
        Raw -> canonical channels.
    problems : list of LogProblem
        Problems found are appended.

    Raises
    ------
    ValueError
        For an empty file, a file that is not UTF-8 text, a missing or bad header, no
        time column, no channels, or a unit problem (see the module notes).
    """

    format = "csv"

    def __init__(self, path: Path, opts: ReadOptions, cmap: ChannelMap, problems: list):
        self.path, self.opts, self.problems = path, opts, problems
        if path.stat().st_size == 0:
            raise ValueError(f"{path}: empty file")
        self.f = open(path, "r", encoding="utf-8-sig", newline=None)
        try:
            self._open(cmap)
        except BaseException:
            self.close()
            raise

    def _text(self, n: int) -> str:
        try:
            return self.f.read(n)
        except UnicodeDecodeError as exc:
            raise ValueError(f"{self.path}: not a text (UTF-8) file ({exc.reason})") from None

    def _open(self, cmap: ChannelMap) -> None:
        self.line = 0  # lines consumed
        self._eof = False
        buf, header = "", None
        pieces: list[str] = []  # an unfinished line, read in pieces (joined once: linear)
        held = 0
        while header is None:
            nl = buf.find("\n")
            if nl < 0:
                pieces.append(buf)
                held += len(buf)
                if held > MAX_HEADER_CHARS:
                    raise ValueError(
                        f"{self.path}: line {self.line + 1} is longer than {MAX_HEADER_CHARS} characters before "
                        f"the header ends; not a CSV log (or a header of more than {MAX_HEADER_CHARS} characters)")
                buf = self._text(1 << 16)
                if buf:
                    continue
                rest = "".join(pieces)
                if rest.strip() and not rest.lstrip().startswith("#"):
                    header = rest
                    self.line += 1
                    break
                raise ValueError(f"{self.path}: no header row (only blank or comment lines)")
            ln = "".join(pieces) + buf[:nl]
            buf = buf[nl + 1:]
            pieces, held = [], 0
            self.line += 1
            if ln.strip() and not ln.lstrip().startswith("#"):
                header = ln
        self._carry = buf
        self.header_line = self.line
        counts = {d: header.count(d) for d in (",", ";", "\t")}
        self.delim = next((d for d in (",", ";", "\t") if counts[d]), ",")
        fields = [f.strip() for f in next(csv.reader([header], delimiter=self.delim))]
        self.trailing = len(fields) > 1 and fields[-1] == ""
        if self.trailing:
            fields = fields[:-1]
        names, units = [], []
        for k, fl in enumerate(fields):
            name, unit = split_name_unit(fl)
            if not name:
                raise ValueError(f"{self.path}: line {self.header_line}: column {k + 1} has no name")
            names.append(name)
            units.append(unit or "")
        if len(fields) > self.opts.max_channels + 1:
            raise ValueError(f"{self.path}: line {self.header_line}: {len(fields)} columns, more than "
                             f"max_channels = {self.opts.max_channels} (+ time)")
        seen: set[str] = set()
        dup = sorted({n for n in names if n in seen or seen.add(n)})
        if dup:
            raise ValueError(f"{self.path}: line {self.header_line}: duplicate column name(s) {', '.join(dup)}")
        self.ncols = len(fields)
        self.fields = fields
        time_idx, specs = assign_channels(names, units, cmap, str(self.path), self.opts.others, self.problems,
                                          allow_time=True)
        if time_idx is None:
            raise ValueError(
                f"{self.path}: no time column among {', '.join(names)}; name it 'time [s]' or map it, "
                f"e.g. time={names[0]}")
        self.time_col = time_idx[0]
        tunit = time_idx[1] or ""
        labels = [f"column {f!r}" for f in fields]
        res = resolve_unit("time", True, tunit, labels[self.time_col])
        if res.assumed:
            self.problems.append(unit_assumed("time", labels[self.time_col], tunit, res.si_unit))
        self.time_scale = res.scale
        self.time_channel, self.time_unit = names[self.time_col], tunit.strip()
        self.channels = channel_streams(specs, names, labels, self.opts, self.problems, str(self.path))
        if not self.channels:
            raise ValueError(f"{self.path}: no channels to read besides the time"
                             + (" (others='drop' dropped the unmapped ones)" if self.opts.others == "drop" else ""))
        self.cols = [s.index for s in specs]
        self.last_time = -math.inf
        self.n_rows = 0
        self._pa = _arrow() if self.path.stat().st_size >= FAST_READER_MIN_BYTES else None

    @property
    def exhausted(self) -> bool:
        """Whether the whole file has been read."""
        return self._eof

    def close(self) -> None:
        """Close the file (idempotent)."""
        if not self.f.closed:
            self.f.close()

    def advance(self) -> None:
        """Read the next block of rows and hand each channel its samples."""
        pieces, held = [self._carry], len(self._carry)
        while True:
            data = self._text(BLOCK_CHARS)
            if not data:
                block, self._carry, self._eof = "".join(pieces), "", True
                break
            cut = data.rfind("\n")
            if cut < 0:
                pieces.append(data)
                held += len(data)
                if held > MAX_LINE_CHARS:
                    ln = self.line + 1 + sum(piece.count("\n") for piece in pieces)
                    raise ValueError(f"{self.path}: line {ln} is longer than {MAX_LINE_CHARS} characters; "
                                     f"not a CSV log?")
                continue
            pieces.append(data[:cut + 1])
            block, self._carry = "".join(pieces), data[cut + 1:]
            break
        first_line = self.line + 1
        unterminated = self._eof and not block.endswith("\n") and bool(block)
        self.line += block.count("\n") + unterminated
        cols = self._parse_arrow(block) if block else None
        lines = None
        if cols is None:
            lines = block.split("\n")
            if lines and lines[-1] == "":
                lines.pop()
            arr = self._parse(block, lines, first_line, unterminated) if lines else np.empty((0, self.ncols))
            cols = [arr[:, j] for j in range(self.ncols)]
        if cols[0].size:
            self._feed(cols, block, lines, first_line)
        if self._eof:
            self.close()
            for c in self.channels:
                c.done = True
                c.known_t = math.inf
            if self.n_rows == 0:
                raise ValueError(f"{self.path}: header but no data rows")

    def _parse_arrow(self, block: str) -> list[np.ndarray] | None:
        """The columns of a block parsed by pyarrow (an empty cell as the sentinel), or
        None where the numpy path has to decide (no pyarrow, comments, ``(``, or a
        block pyarrow refuses: the numpy path gives the same values or the error)."""
        if self._pa is None or "#" in block or "(" in block:
            return None
        pa, pacsv = self._pa
        names = [f"c{j}" for j in range(self.ncols + self.trailing)]
        try:
            table = pacsv.read_csv(
                pa.py_buffer(block.encode("utf-8")),
                read_options=pacsv.ReadOptions(column_names=names, use_threads=True, block_size=_ARROW_PIECE),
                parse_options=pacsv.ParseOptions(delimiter=self.delim, quote_char='"', newlines_in_values=False,
                                                 ignore_empty_lines=True),
                convert_options=pacsv.ConvertOptions(column_types={n: pa.float64() for n in names},
                                                     null_values=[""], quoted_strings_can_be_null=True),
                memory_pool=pa.system_memory_pool())  # malloc: freed blocks go back (jemalloc keeps them)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError):
            return None
        if self.trailing:
            last = table.column(self.ncols)
            if last.null_count != len(last):
                return None
        cols = []
        for j in range(self.ncols):
            col = table.column(j)
            if col.null_count:
                col = col.fill_null(_SENTINEL)
            cols.append(np.asarray(col.to_numpy(), dtype=float))
        return cols

    def _parse(self, block, lines, first_line, unterminated) -> np.ndarray:
        """Parse a block of rows: numpy's C reader first; empty cells are replaced by a
        sentinel number and parsed again; whatever still fails goes row by row."""
        d = self.delim
        arr = None
        if not self.trailing:
            try:
                arr = _loadtxt(lines, d)
            except ValueError:
                arr = None
        if arr is None:
            s = block.replace(d + d, d + _SENTINEL_TEXT + d).replace(d + d, d + _SENTINEL_TEXT + d)
            s = s.replace("\n" + d, "\n" + _SENTINEL_TEXT + d).replace(d + "\n", d + _SENTINEL_TEXT + "\n")
            if s.startswith(d):
                s = _SENTINEL_TEXT + s
            if s.endswith(d):
                s = s + _SENTINEL_TEXT
            sl = s.split("\n")
            if sl and sl[-1] == "":
                sl.pop()
            try:
                arr = _loadtxt(sl, d)
            except ValueError:
                arr = None
            if arr is not None and self.trailing:
                if arr.shape[1] == self.ncols + 1 and np.all(arr[:, -1] == _SENTINEL):
                    arr = arr[:, :-1]
                else:
                    arr = None
        if arr is None or arr.shape[1] != self.ncols:
            arr = self._parse_slow(lines, first_line, unterminated)
        return arr

    def _parse_slow(self, lines, first_line, unterminated) -> np.ndarray:
        """Row by row; the source of the error messages (and of quoted or odd cells)."""
        rows = []
        for k, row in enumerate(csv.reader(lines, delimiter=self.delim)):
            ln = first_line + k
            last = unterminated and k == len(lines) - 1
            if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
                continue
            if self.trailing and len(row) == self.ncols + 1 and not row[-1].strip():
                row = row[:-1]
            if len(row) != self.ncols:
                if last:
                    self._truncated(ln, f"has {len(row)} of {self.ncols} fields")
                    continue
                raise ValueError(f"{self.path}: line {ln}: {len(row)} fields, but the header has {self.ncols}")
            vals = []
            for j, cell in enumerate(row):
                cell = cell.strip()
                if not cell:
                    vals.append(_SENTINEL)
                    continue
                try:
                    vals.append(float(cell))
                except ValueError:
                    if last:
                        self._truncated(ln, f"has {cell!r} in column {self.fields[j]!r}")
                        vals = None
                        break
                    hint = " (decimal comma? use '.')" if re.fullmatch(r"[-+]?\d+,\d*", cell) else ""
                    raise ValueError(
                        f"{self.path}: line {ln}, column {self.fields[j]!r}: {cell!r} is not a number{hint}") from None
            if vals is not None:
                rows.append(vals)
        return np.array(rows, dtype=float).reshape(-1, self.ncols)

    def _truncated(self, ln, what) -> None:
        self.problems.append(LogProblem("truncated_line", None, 1,
                                        f"line {ln} (the last, without a line end) {what}; dropped"))

    def _row_line(self, lines, first_line, row: int) -> int:
        k = -1
        for i, ln in enumerate(lines):
            if ln.strip() and not ln.lstrip().startswith("#"):
                k += 1
                if k == row:
                    return first_line + i
        return first_line + row

    def _feed(self, cols: list[np.ndarray], block: str, lines, first_line) -> None:
        def line_of(r):  # the line of data row r, for a message (the lines are split only then)
            return self._row_line(block.split("\n") if lines is None else lines, first_line, r)

        t = cols[self.time_col]
        bad = (t == _SENTINEL) | ~np.isfinite(t)
        if bad.any():
            r = int(np.argmax(bad))
            what = "empty" if t[r] == _SENTINEL else f"{t[r]:g}"
            raise ValueError(f"{self.path}: line {line_of(r)}: time is {what}")
        t = t * self.time_scale
        big = np.abs(t) > MAX_TIME_S
        if big.any():
            r = int(np.argmax(big))
            raise ValueError(time_too_large(f"{self.path}: line {line_of(r)}",
                                            float(t[r]), self.last_time if r == 0 else float(t[r - 1])))
        back = np.flatnonzero(np.diff(np.concatenate(([self.last_time], t))) < 0)
        if back.size:
            r = int(back[0])
            before = self.last_time if r == 0 else t[r - 1]
            raise ValueError(
                f"{self.path}: line {line_of(r)}: time goes backwards "
                f"from {before:.9g} s to {t[r]:.9g} s")
        # finite, within MAX_TIME_S, not backwards (above); strictly increasing and after the
        # previous block (so after every channel's last sample): then the channels need not check
        strict = bool(t[0] > self.last_time and (t.size == 1 or (t[1:] > t[:-1]).all()))
        self.last_time = float(t[-1])
        self.n_rows += t.size
        for c, col in zip(self.channels, self.cols):
            x = cols[col]
            present = x != _SENTINEL
            if present.all():
                c.add(t, x * c.scale if c.scale != 1.0 else x, checked=strict)
            else:
                c.add(t[present], x[present] * c.scale, checked=strict)
            c.known_t = self.last_time


def write_csv(path, signals: Mapping[str, np.ndarray], units: Mapping[str, str] | None = None, *,
              precision: int = 10) -> Path:
    """Write signals as a CSV log that :func:`read_log` reads back.

    Parameters
    ----------
    path : str or path-like
        File to write.
    signals : mapping of str to array_like
        ``time`` [s] and the channels, SI units (canonical names in SI; other channels
        as they are), all of one length.
    units : mapping of str to str, optional
        Unit to write a channel in (``{"speed": "km/h", "roll": "deg"}``): the values
        are converted from SI and the header says so.  Canonical channels default to
        their SI unit, other channels to none.
    precision : int
        Significant digits of the values (the time is written with 15).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    labels, cols = columns_in_units(signals, units, "write_csv")
    if not (isinstance(precision, int) and 1 <= precision <= 17):
        raise ValueError(f"write_csv: precision must be an integer in 1..17, got {precision!r}")
    header = ",".join(f"{n} [{u}]" if u else n for n, u in labels)
    fmt = ",".join(["%.15g"] + [f"%.{precision}g"] * (len(cols) - 1)) + "\n"
    data = np.column_stack(cols) if cols else np.empty((0, 0))
    p = Path(path)
    with open(p, "w", encoding="utf-8", newline="\n") as f:
        f.write(header + "\n")
        for s in range(0, data.shape[0], 50_000):
            f.write("".join(fmt % tuple(r) for r in data[s:s + 50_000].tolist()))
    return p


def open_csv(path: Path, options: ReadOptions, channel_map: ChannelMap, problems: list[LogProblem]) -> CsvSource:
    """Open a CSV log for the reader (the ``open`` of :data:`FORMAT`)."""
    return CsvSource(path, options, channel_map, problems)


def sniff_csv(head: bytes) -> bool:
    """Whether the start of a file can be a CSV log: UTF-8 text without NUL bytes.

    Parameters
    ----------
    head : bytes
        The first bytes of the file (a multi-byte character cut at the end is allowed).
    """
    if not head or b"\0" in head:
        return False
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as exc:
        return exc.reason == "unexpected end of data" and exc.start >= len(head) - 3
    return True


#: The registry entry: CSV is generic text, so it is sniffed after the formats with a signature.
FORMAT = LogFormat(name="csv", suffixes=(".csv", ".txt"), sniff=sniff_csv, open=open_csv, write=write_csv)
