"""Settings of reading a log: the common time base, chunking, gap rule, others, hold.

:class:`ReadOptions` is one frozen dataclass shared by every format and by the
resampler; :func:`make_options` builds it from the keyword arguments of the public
functions (:func:`~roadclass.scenarios.sources.iter_log` and friends), so an unknown
keyword is a TypeError that lists the valid ones.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

__all__ = ["ReadOptions", "make_options", "MAX_FS_HZ", "MAX_CHUNK_SAMPLES", "MAX_CHANNELS", "MAX_TIME_S",
           "MAX_HEADER_CHARS", "MAX_LINE_CHARS", "MAX_RATE_HZ"]

#: Highest rate of the common time base [Hz]: 100x the paper's 100 Hz; a faster
#: time base only costs memory (the estimators' band limits are below 50 Hz).
MAX_FS_HZ = 10_000.0
#: Most samples in one chunk (per channel: 8 bytes each, 16 MB): refused above, before
#: anything is allocated (``chunk_s * fs``).
MAX_CHUNK_SAMPLES = 2_000_000
#: Most channels a log may have (CSV columns, MF4 channels): a CAN logger's export of a
#: whole bus has a few thousand signals.
MAX_CHANNELS = 20_000
#: Largest time stamp accepted [s]: 1e10 s is 317 years; Unix time now is 1.8e9 s, in ms
#: 1.8e12 (so a Unix time in ms labelled s is refused, with that hint).
MAX_TIME_S = 1e10
#: Longest header line of a CSV log [characters].
MAX_HEADER_CHARS = 1 << 20
#: Longest data line of a CSV log [characters].
MAX_LINE_CHARS = 1 << 20
#: Fastest native channel rate accepted [Hz]: no vehicle bus carries one signal faster
#: (CAN FD at 8 Mbit/s: at most about 1e5 frames/s for the whole bus); a 100 Hz log with
#: time in s labelled ms reads as 100 kHz.
MAX_RATE_HZ = 25_000.0


@dataclass(frozen=True)
class ReadOptions:
    """How a log is read and resampled.

    Parameters
    ----------
    fs : float
        Rate of the common time base [Hz] (the estimators' rate; the paper: 100 Hz).
    chunk_s : float
        Length of one chunk [s]; also how long a silent channel may hold the others
        back (see :mod:`roadclass.scenarios.sources.resample`).
    max_gap_s : float
        Shortest gap between two valid samples that is not interpolated [s]; the
        threshold of a channel is ``max(max_gap_s, gap_factor * dt)``.
    gap_factor : float
        Gap threshold in multiples of the channel's median sample interval dt [-].
    others : {"keep", "drop"}
        What to do with channels that are neither canonical nor mapped.
    hold : tuple of str
        Channels (output names) resampled by sample-and-hold instead of linearly.
    angle_check_s : float or None
        A canonical angle (``roll``, ``slope``) logged without a unit or in rad whose
        magnitude exceeds pi/2 for this long [s] is taken to be in degrees and
        rejected; None switches the check off.
    time_jump_s : float
        A stretch longer than this [s] in which no channel has a sample is a clock
        jump (logger off, clock reset): the time base skips it (no samples, so no
        distance is bridged over it) and a ``time_jump`` problem says so.  Must be
        longer than ``max_gap_s``.  Default 60 s: far longer than a logger's dropouts
        (buffer flushes, bus-off recovery take well under a second), far shorter than a
        stop with the ignition off.
    max_channels : int
        Most channels a log may have (default :data:`MAX_CHANNELS`).
    dbc : str or None
        DBC file that decodes a log of raw CAN frames (BLF, ASC, MF4 bus logging;
        ``scenarios.sources.dbc``); other formats ignore it.
    regularise_clock : bool
        Put the stamps of a channel that scatter about a regular clock (CAN frames
        stamped at reception) back on that clock before resampling
        (:mod:`roadclass.scenarios.sources.clock`; default True).  Stamps that are exact
        already, or irregular, are never changed.
    """

    fs: float = 100.0
    chunk_s: float = 60.0
    max_gap_s: float = 0.1
    gap_factor: float = 2.5
    others: str = "keep"
    hold: tuple[str, ...] = ()
    angle_check_s: float | None = 0.5
    time_jump_s: float = 60.0
    max_channels: int = MAX_CHANNELS
    dbc: str | None = None
    regularise_clock: bool = True

    def __post_init__(self):
        def positive(name):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"ReadOptions.{name}: must be a finite number > 0, got {v!r}")

        for name in ("fs", "chunk_s", "max_gap_s", "time_jump_s"):
            positive(name)
        if self.fs > MAX_FS_HZ:
            raise ValueError(f"ReadOptions.fs: at most {MAX_FS_HZ:g} Hz, got {self.fs!r}")
        if self.chunk_s * self.fs > MAX_CHUNK_SAMPLES:
            raise ValueError(
                f"ReadOptions.chunk_s: {self.chunk_s!r} s at fs = {self.fs:g} Hz is {self.chunk_s * self.fs:.3g} "
                f"samples per chunk, more than {MAX_CHUNK_SAMPLES}; use chunk_s <= {MAX_CHUNK_SAMPLES / self.fs:g}")
        if self.time_jump_s <= self.max_gap_s:
            raise ValueError(f"ReadOptions.time_jump_s: must be longer than max_gap_s = {self.max_gap_s:g} s, "
                             f"got {self.time_jump_s!r}")
        if (isinstance(self.max_channels, bool) or not isinstance(self.max_channels, int)
                or not 1 <= self.max_channels <= MAX_CHANNELS):
            raise ValueError(f"ReadOptions.max_channels: must be an integer in 1..{MAX_CHANNELS}, "
                             f"got {self.max_channels!r}")
        if self.angle_check_s is not None:
            positive("angle_check_s")
        positive("gap_factor")
        if self.gap_factor < 1:
            raise ValueError(f"ReadOptions.gap_factor: must be >= 1, got {self.gap_factor!r}")
        if self.chunk_s * self.fs < 1:
            raise ValueError(
                f"ReadOptions.chunk_s: must hold at least one sample at fs = {self.fs} Hz, got {self.chunk_s!r}")
        if not isinstance(self.regularise_clock, bool):
            raise ValueError(f"ReadOptions.regularise_clock: must be True or False, got {self.regularise_clock!r}")
        if self.others not in ("keep", "drop"):
            raise ValueError(f"ReadOptions.others: must be 'keep' or 'drop', got {self.others!r}")
        hold = (self.hold,) if isinstance(self.hold, str) else tuple(self.hold)
        if not all(isinstance(h, str) for h in hold):
            raise ValueError(f"ReadOptions.hold: must be channel names, got {self.hold!r}")
        object.__setattr__(self, "hold", hold)
        if self.dbc is not None:
            if not isinstance(self.dbc, (str, os.PathLike)):
                raise ValueError(f"ReadOptions.dbc: must be a file name, got {self.dbc!r}")
            object.__setattr__(self, "dbc", os.fspath(self.dbc))

    @property
    def chunk_n(self) -> int:
        """Samples per chunk on the time base."""
        return max(1, int(round(self.chunk_s * self.fs)))

    def to_dict(self) -> dict:
        """The fields as a JSON-ready dict (``hold`` as a list)."""
        d = dataclasses.asdict(self)
        d["hold"] = list(self.hold)
        return d


def make_options(func: str, **kw) -> ReadOptions:
    """:class:`ReadOptions` from keyword arguments of the public function ``func``.

    Raises
    ------
    TypeError
        For a keyword that is not a field of :class:`ReadOptions`, naming it and the
        valid ones.
    ValueError
        For an invalid value (from :class:`ReadOptions`).
    """
    names = [f.name for f in dataclasses.fields(ReadOptions)]
    unknown = sorted(set(kw) - set(names))
    if unknown:
        raise TypeError(f"{func}() got unknown option(s) {', '.join(unknown)}; valid: {', '.join(names)}")
    return ReadOptions(**kw)
