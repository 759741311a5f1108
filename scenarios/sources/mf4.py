"""ASAM MDF 4 (MF4) logs: the reader's source, the writer, and the format's registry entry.

What CAN loggers write; read through asammdf (``pip install roadclass[io]``, imported
only when an MF4 file is opened or written).  Every channel group has its own master
(time) channel, so channels come on different time bases; units come from the file
(the channel's conversion, else the channel), invalidation bits mark invalid samples,
non-numeric channels are skipped.  A channel name in several channel groups is read
from the fastest group (the most samples per second of its master channel) and listed
as a ``duplicate_channel`` problem that names the rates.

A channel group without a master (time) channel has no time stamps (asammdf would
number its samples 0, 1, 2, ... as if they were seconds): a canonical or mapped channel
found only there is refused; another channel there is skipped (a ``no_master``
problem).  The number of channels is bounded by ``ReadOptions.max_channels``.

Reading is bounded in memory: each channel group is read a block of records at a time
(about :data:`_RECORD_BYTES` bytes; ``MDF.select`` with a record offset and count), all
the group's channels from one read, the group furthest behind in time first; a
finalised file is handed to asammdf as an open file, so that it reads with seek/read
instead of mapping the whole file (every page of a mapping it touched stayed resident).

Before asammdf sees a file, its block structure is walked (:func:`check_mdf_structure`):
a file cut off while being written (logger power loss, an aborted copy) has blocks
pointing beyond its end, on which asammdf may fail with an unclear message.

Unfinalised files, as CAN loggers write them (identification ``UnFinMF `` and flags
saying what is left to update: cycle counters, the length of the last data block), are
read too: asammdf finalises them in a temporary copy; if it cannot, the error says so.
"""
from __future__ import annotations

import contextlib
import gc
import io
import math
import struct
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Mapping

import numpy as np

from roadclass.scenarios.sources.base import LogFormat, LogProblem, optional_import
from roadclass.scenarios.sources.channel_map import ChannelMap, assign_channels
from roadclass.scenarios.sources.options import ReadOptions
from roadclass.scenarios.sources.resample import channel_streams
from roadclass.scenarios.sources.units import CANONICAL, columns_in_units

__all__ = ["FORMAT", "MDF_IDS", "UNFIN_DATA_LENGTH_FLAGS", "DATA_BLOCK_IDS", "MdfIdentification", "Mf4Source",
           "open_mf4", "sniff_mf4", "read_identification", "check_mdf_structure", "import_asammdf", "write_mf4"]

#: File identifications of MDF files: finalised, and unfinalised as loggers leave them.
MDF_IDS = (b"MDF     ", b"UnFinMF ")
#: Unfinalisation flags meaning "update the length of the last DT / RD block" (MDF 4.1).
UNFIN_DATA_LENGTH_FLAGS = 0x4 | 0x8
#: Records of a channel group are read in blocks of about this many bytes.
_RECORD_BYTES = 1 << 22
#: Blocks that hold data, no links.
DATA_BLOCK_IDS = (b"##DT", b"##RD", b"##SD", b"##DV", b"##DI", b"##RV", b"##RI")


def import_asammdf() -> ModuleType:
    """The asammdf package, or an ImportError naming the extra ``io`` that installs it."""
    return optional_import("asammdf", "io", "reading or writing MF4")


@dataclass(frozen=True)
class MdfIdentification:
    """The identification block of an MDF file (its first 64 bytes).

    Attributes
    ----------
    finalised : bool
        False for ``UnFinMF `` (a file a logger has not finalised).
    version : int
        MDF version times 100 (``410`` for 4.10).
    unfinalised_flags : int
        Standard unfinalisation flags (``id_unfin_flags``: what a reader has to
        update, e.g. 0x1 cycle counters, 0x4 the length of the last DT block).
    """

    finalised: bool
    version: int
    unfinalised_flags: int


def read_identification(path: Path) -> MdfIdentification:
    """Read and check the identification block of an MDF file.

    Raises
    ------
    ValueError
        If the file does not start with an MDF identification (``MDF     `` or
        ``UnFinMF ``) or its version is unreadable.
    """
    with open(path, "rb") as f:
        ident = f.read(64)
    if len(ident) < 64 or not ident.startswith(MDF_IDS):
        raise ValueError(f"{path}: not an MDF file (no 'MDF' identification block)")
    try:
        version = int(ident[8:16].decode("ascii").strip().replace(".", "")[:3])
    except (UnicodeDecodeError, ValueError):
        raise ValueError(f"{path}: corrupt MDF identification block") from None
    finalised = ident.startswith(MDF_IDS[0])
    flags = 0 if finalised else struct.unpack_from("<H", ident, 60)[0]
    return MdfIdentification(finalised, version, flags)


def check_mdf_structure(path: Path) -> MdfIdentification:
    """Walk the block links of an MDF 4 file and check every block lies inside it.

    A file cut off while being written (logger power loss, an aborted copy) has blocks
    pointing beyond its end; asammdf may fail on those with an unclear message.  In an
    unfinalised file whose flags say the length of the last data block is to be
    updated (:data:`UNFIN_DATA_LENGTH_FLAGS`), the lengths of data blocks are not
    checked: a logger leaves them as they were when the block was opened, and the
    data run to the next block or the end of the file (asammdf finalises them so).

    Returns
    -------
    MdfIdentification

    Raises
    ------
    ValueError
        For a file that is not MDF, or a block outside the file or without a valid
        header.
    """
    ident = read_identification(path)
    if ident.version < 400:
        return ident  # MDF 3: left to asammdf
    lenient = not ident.finalised and bool(ident.unfinalised_flags & UNFIN_DATA_LENGTH_FLAGS)
    size = path.stat().st_size
    with open(path, "rb") as f:
        todo, seen = [64], set()
        while todo:
            addr = todo.pop()
            if addr in seen:
                continue
            seen.add(addr)
            if addr + 24 > size:
                raise ValueError(
                    f"{path}: truncated or corrupt MF4: a block at 0x{addr:x} lies beyond the end of the file "
                    f"({size} bytes)")
            f.seek(addr)
            head = f.read(24)
            block_id, _, length, n_links = struct.unpack("<4s4sQQ", head)
            if lenient and block_id in DATA_BLOCK_IDS:
                continue  # no links; its length is the logger's last word, not the data's
            if not block_id.startswith(b"##") or length < 24 or n_links > (length - 24) // 8:
                raise ValueError(f"{path}: corrupt MF4: no valid block at 0x{addr:x}")
            if addr + length > size:
                raise ValueError(
                    f"{path}: truncated or corrupt MF4: block {block_id.decode('ascii', 'replace')} at 0x{addr:x} "
                    f"({length} bytes) extends beyond the end of the file ({size} bytes)")
            if n_links:
                links = struct.unpack(f"<{n_links}Q", f.read(8 * n_links))
                todo.extend(a for a in links if a)
    return ident


class _QuietUnraisable:
    """Silence asammdf's destructor complaints about an object it failed to build."""

    def __enter__(self):
        self._hook = sys.unraisablehook
        sys.unraisablehook = lambda _u: None

    def __exit__(self, *exc):
        sys.unraisablehook = self._hook
        return False


class Mf4Source:
    """An open MF4 log (a :class:`~roadclass.scenarios.sources.base.LogSource`).

    Parameters
    ----------
    path : pathlib.Path
        The file.
    opts : ReadOptions
        Settings.
    cmap : ChannelMap
        Raw -> canonical channels (a ``time`` entry is ignored: MF4 time is the master
        channel of each channel group).
    problems : list of LogProblem
        Problems found are appended.

    Raises
    ------
    ImportError
        Without asammdf.
    ValueError
        For an empty, truncated or corrupt file, no (numeric) data channels, no
        samples, or a unit problem.
    """

    format = "mf4"

    def __init__(self, path: Path, opts: ReadOptions, cmap: ChannelMap, problems: list):
        self.path, self.opts, self.problems = path, opts, problems
        asammdf = import_asammdf()
        if path.stat().st_size == 0:
            raise ValueError(f"{path}: empty file")
        ident = check_mdf_structure(path)
        message = None
        self._file = None
        with _QuietUnraisable(), contextlib.redirect_stdout(io.StringIO()):  # asammdf prints tracebacks
            try:
                if ident.finalised:
                    # an open file, not the path: asammdf then reads with seek/read instead of
                    # mapping the whole file into memory (every page it touched stayed resident)
                    self._file = open(path, "rb")
                    self.mdf = asammdf.MDF(self._file)
                else:
                    self.mdf = asammdf.MDF(path)  # finalised by asammdf in a temporary copy
            except Exception as exc:  # asammdf raises many kinds on bad files
                message = f"{type(exc).__name__}: {exc}"
            if message is not None:
                gc.collect()
        if message is not None:
            if self._file is not None:
                self._file.close()
            if not ident.finalised:
                raise ValueError(f"{path}: cannot read unfinalised MF4 (identification 'UnFinMF', flags "
                                 f"0x{ident.unfinalised_flags:04x}): asammdf could not finalise it: {message}")
            raise ValueError(f"{path}: cannot read MF4 (truncated or corrupt?): {message}")
        try:
            self._open(cmap)
        except BaseException:
            self.close()
            raise

    def _group_rate(self, g: int) -> float:
        """Samples per second of channel group ``g`` from its first and last time stamp [Hz]."""
        n = int(self.mdf.groups[g].channel_group.cycles_nr)
        if n < 2:
            return 0.0
        t0 = self.mdf.get_master(g, record_offset=0, record_count=1)
        t1 = self.mdf.get_master(g, record_offset=n - 1, record_count=1)
        span = float(t1[0]) - float(t0[0]) if len(t0) and len(t1) else 0.0
        return (n - 1) / span if span > 0 else 0.0

    def _fail(self, what: str, exc: Exception):
        return ValueError(f"{self.path}: cannot read {what} (truncated or corrupt MF4?): {type(exc).__name__}: {exc}")

    def _open(self, cmap: ChannelMap) -> None:
        mdf = self.mdf
        try:
            mdf.configure(read_fragment_size=1 << 22)
            masters = dict(mdf.masters_db)
            if len(mdf.channels_db) > self.opts.max_channels + len(masters):
                raise ValueError(f"{self.path}: {len(mdf.channels_db)} channels, more than max_channels = "
                                 f"{self.opts.max_channels}")
            found: dict[str, tuple[int, int]] = {}
            taken: set[tuple[int, int]] = set()  # a channel may be listed under a display name too
            rates: dict[int, float] = {}

            def needed(n):
                return n != "time" and (n in CANONICAL or any(e.raw.lower() == n.lower() for e in cmap.entries))

            for name, occ in mdf.channels_db.items():
                occ = [(g, i) for g, i in occ if masters.get(g) != i and (g, i) not in taken]
                if not occ:
                    continue
                timed = [(g, i) for g, i in occ if g in masters]
                if not timed:
                    groups = ", ".join(str(g) for g, _ in occ)
                    if needed(name):
                        raise ValueError(
                            f"{self.path}: channel {name!r}: its channel group ({groups}) has no master (time) "
                            f"channel, so its samples have no time stamps; log it with a time channel")
                    self.problems.append(LogProblem(
                        "no_master", name, len(occ),
                        f"{name!r}: channel group {groups} has no master (time) channel; skipped (its sample "
                        f"index is not a time)"))
                    continue
                if len(occ) > 1:
                    for g, _ in timed:
                        if g not in rates:
                            rates[g] = self._group_rate(g)
                    best = max(timed, key=lambda gi: (rates[gi[0]], -gi[0]))
                    listing = ", ".join(f"group {g} at {rates[g]:.4g} Hz" if g in rates else f"group {g} without time"
                                        for g, _ in occ)
                    self.problems.append(LogProblem(
                        "duplicate_channel", name, len(occ),
                        f"{name!r} is in {len(occ)} channel groups ({listing}); the fastest (group {best[0]}, "
                        f"{rates[best[0]]:.4g} Hz) is used"))
                    timed = [best]
                found[name] = timed[0]
                taken.add(timed[0])
            raw_names = list(found)
            units = []
            for name in raw_names:
                g, i = found[name]
                ch = mdf.groups[g].channels[i]
                conv = ch.conversion
                unit = conv.unit if conv is not None and getattr(conv, "unit", "") else ch.unit
                units.append(unit or "")
        except ValueError:
            raise
        except Exception as exc:
            raise self._fail("the channel list", exc) from None
        if not raw_names:
            raise ValueError(f"{self.path}: no data channels")
        if self.opts.others == "drop" and not any(
                n in CANONICAL or any(e.raw.lower() == n.lower() for e in cmap.entries) for n in raw_names):
            raise ValueError(f"{self.path}: no channels to read (others='drop' dropped the unmapped ones)")
        if cmap.get("time") is not None:
            self.problems.append(LogProblem("map_unused", "time", 0,
                                            f"channel map: {cmap.get('time')} ignored; MF4 time is the master channel "
                                            "of each channel group"))
        _, specs = assign_channels(raw_names, units, cmap, str(self.path), self.opts.others, self.problems,
                                   allow_time=False)
        self.time_channel, self.time_unit = "time", "s"
        chans = channel_streams(specs, raw_names, [f"channel {r!r}" for r in raw_names], self.opts,
                                self.problems, str(self.path))
        # the channels are read group by group, a block of records at a time: one read of a
        # group's records serves all its channels (never the whole file at once)
        by_group: dict[int, list] = {}
        for c, spec in zip(chans, specs):
            g, i = found[raw_names[spec.index]]
            by_group.setdefault(g, []).append((c, (raw_names[spec.index], g, i)))
        self.channels = []
        self._groups: list[_Group] = []
        for g, members in by_group.items():
            cg = mdf.groups[g].channel_group
            record = int(cg.samples_byte_nr) + int(getattr(cg, "invalidation_bytes_nr", 0) or 0)
            grp = _Group(g, [c for c, _ in members], [r for _, r in members],
                         max(1024, _RECORD_BYTES // max(record, 1)), int(cg.cycles_nr))
            first = self._select(grp)
            keep = []
            for c, ref, sig in zip(grp.chans, grp.refs, first):
                samples = np.asarray(sig.samples)
                if samples.size and (samples.ndim != 1 or samples.dtype.kind not in "biuf"):
                    self.problems.append(LogProblem("skipped_channel", c.name, 1,
                                                    f"{c.raw_name!r} is not a numeric channel; skipped"))
                    continue
                keep.append((c, ref, sig))
            if keep:
                grp.chans, grp.refs, grp.pending = [k[0] for k in keep], [k[1] for k in keep], [k[2] for k in keep]
                self.channels.extend(grp.chans)
                self._groups.append(grp)
        order = {id(c): k for k, c in enumerate(chans)}
        self.channels.sort(key=lambda c: order[id(c)])  # the channels in the order of the log's list
        if not self.channels:
            raise ValueError(f"{self.path}: no numeric data channels")
        g0 = found[self.channels[0].raw_name][0]
        if g0 in masters:
            self.time_channel = mdf.groups[g0].channels[masters[g0]].name or "time"
        if all(not grp.pending[0].samples.size for grp in self._groups):
            raise ValueError(f"{self.path}: header but no samples")

    def _select(self, grp: "_Group") -> list:
        """The signals of the channels of ``grp`` from its next record on (one block of records)."""
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # asammdf prints read rates on slow reads
                return self.mdf.select(grp.refs, record_offset=grp.offset, record_count=grp.block)
        except Exception as exc:
            names = ", ".join(repr(c.raw_name) for c in grp.chans)
            raise self._fail(f"channel{'s' if len(grp.chans) > 1 else ''} {names}", exc) from None

    @property
    def exhausted(self) -> bool:
        """Whether every channel has been read to its end."""
        return all(c.done for c in self.channels)

    def close(self) -> None:
        """Close the file (idempotent)."""
        mdf = getattr(self, "mdf", None)
        if mdf is not None:
            self.mdf = None
            with _QuietUnraisable():
                try:
                    mdf.close()
                except Exception:
                    pass
        f = getattr(self, "_file", None)
        if f is not None:
            self._file = None
            f.close()

    def advance(self) -> None:
        """Read the next block of records of the channel group that is furthest behind."""
        live = [grp for grp in self._groups if not grp.chans[0].done]
        if not live:
            return
        grp = min(live, key=lambda grp: min(c.known_t for c in grp.chans))
        sigs, grp.pending = grp.pending, None
        if sigs is None:
            sigs = self._select(grp)
        n = 0
        for c, sig in zip(grp.chans, sigs):
            t = np.asarray(sig.timestamps, dtype=float)
            x = np.asarray(sig.samples, dtype=float) * c.scale
            inv = getattr(sig, "invalidation_bits", None)
            if inv is not None:
                x = x.copy()
                x[np.asarray(inv, dtype=bool)] = np.nan
            if t.size != x.size:
                raise ValueError(f"{self.path}: channel {c.raw_name!r}: {x.size} samples but {t.size} time stamps")
            c.add(t, x)
            if t.size:
                c.known_t = max(c.known_t, float(t[-1]))
            n = max(n, t.size)
        grp.offset += n
        if n == 0 or (n < grp.block and grp.offset >= grp.cycles):  # the group's last records
            for c in grp.chans:
                c.done, c.known_t = True, math.inf
            if self.exhausted:
                self.close()


class _Group:
    """One channel group while it is read: its channels, their (name, group, index), the
    next record, the records per read, the records the file says it has (a short read
    before those is read on, not taken for the end) and the signals already read but
    not yet handed on."""

    __slots__ = ("g", "chans", "refs", "offset", "block", "cycles", "pending")

    def __init__(self, g: int, chans: list, refs: list, block: int, cycles: int):
        self.g, self.chans, self.refs, self.offset, self.block = g, chans, refs, 0, block
        self.cycles, self.pending = cycles, None


def write_mf4(path, signals: Mapping[str, np.ndarray], units: Mapping[str, str] | None = None) -> Path:
    """Write signals as an MF4 file (one channel group, master ``time``) with asammdf.

    Parameters as in :func:`write_csv`; needs ``pip install roadclass[io]``.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    asammdf = import_asammdf()
    labels, cols = columns_in_units(signals, units, "write_mf4")
    t = cols[0]
    sigs = [asammdf.Signal(x, t, unit=u, name=n) for (n, u), x in zip(labels[1:], cols[1:])]
    if not sigs:
        raise ValueError("write_mf4: signals need at least one channel besides time")
    p = Path(path)
    mdf = asammdf.MDF(version="4.10")
    try:
        mdf.append(sigs, comment="roadclass")
        mdf.save(p, overwrite=True)
    finally:
        mdf.close()
    return p


def open_mf4(path: Path, options: ReadOptions, channel_map: ChannelMap, problems: list[LogProblem]) -> Mf4Source:
    """Open an MF4 log for the reader (the ``open`` of :data:`FORMAT`); with a DBC
    (``options.dbc``) its bus logging is decoded (:mod:`~.mf4_bus`)."""
    if options.dbc is not None:
        from roadclass.scenarios.sources.mf4_bus import open_mf4_bus

        return open_mf4_bus(path, options, channel_map, problems, import_asammdf(), check_mdf_structure)
    return Mf4Source(path, options, channel_map, problems)


def sniff_mf4(head: bytes) -> bool:
    """Whether the start of a file is an MDF identification block (finalised or not)."""
    return head.startswith(MDF_IDS)


#: The registry entry.
FORMAT = LogFormat(name="mf4", suffixes=(".mf4", ".mdf"), sniff=sniff_mf4, open=open_mf4, write=write_mf4,
                   extra="io")
