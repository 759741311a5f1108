"""Resampling: each channel's samples onto one common, uniform time base at ``fs``.

A log's channels come on time stamps of their own (CAN signals at 10, 100 or 500 Hz,
with jitter and dropped frames).  :class:`ChannelStream` holds one channel while a log
is read and resamples it; :class:`CommonTimeBase` decides the time base from all of
them and cuts it into chunks, so that a log of many hours needs little memory.

1. Time base: t_k = t_0 + k / fs from the first to the last time stamp the channels
   have in common: t_0 is the latest first sample, the end the earliest last sample,
   taken over the canonical channels (over all channels if there is none).  A channel
   that has no sample for more than ``chunk_s`` (or its gap threshold, if longer) --
   it starts late, falls silent or ends early -- no longer holds the others back: the
   time base runs on, and that channel reads NaN where it has no data.  This keeps the
   memory bounded while streaming.  The values depend on ``chunk_s`` only through this
   rule, never on how the file happens to be read (block sizes, chunk boundaries).
2. Each channel is read on its valid samples (finite values; duplicated time stamps
   dropped, the first kept).  Between two consecutive valid samples further apart
   than the gap threshold ``max(max_gap_s, gap_factor * dt)`` (dt: the channel's
   median sample interval at the start of the log; defaults 0.1 s and 2.5) nothing is
   interpolated: those grid points are NaN, which the estimators report as
   unclassified.  Shorter gaps (a few dropped CAN frames, a short NaN run) are
   bridged by linear interpolation.  Outside a channel's samples it is NaN.
2b. The stamps of a channel that scatter about a regular clock (a CAN logger stamps
   each frame at reception; the sensor sampled it on its own clock) are put back on
   that clock first (:mod:`roadclass.scenarios.sources.clock`, ``ReadOptions.
   regularise_clock``): a straight line through the last 64 stamps against the
   sample count; exact stamps are left untouched.
3. A channel at or below fs (native rate <= 1.05 fs) is interpolated linearly between
   its samples.  A faster channel first passes an anti-alias low-pass: a Kaiser-windowed
   sinc h evaluated at the actual sample times, y(t) = sum_i w_i x_i / sum_i w_i with
   w_i = h(t - t_i) dt_i (dt_i: the sample's share of the time axis, half the distance
   to its neighbours; a quadrature of the convolution integral, so jittered time stamps
   are taken at face value), with the specification of the simulator's sensor filter
   (:func:`roadclass.models.simulate.antialias_filter`): pass band to 0.8 of the output
   Nyquist frequency (40 Hz at 100 Hz), stop band from the output Nyquist frequency
   with >= 80 dB, linear phase (no delay).  The kernel is a function of time, not of
   sample index, so a non-integer rate ratio, time-stamp jitter, dropped frames and the
   edges of gaps need no special case; normalising by the sum of the weights keeps the
   DC gain exactly 1.  Within the kernel's half width (0.25 s at 100 Hz) of the ends of
   a channel's data or of a gap the filter sees one side only; inside bridged gaps, and
   where less than half of the kernel is covered by samples, the value is interpolated
   linearly instead.
4. Channels named in ``hold`` (discrete states: gear, flags) take the last valid
   sample instead (sample-and-hold), with the same gap rule.

A canonical angle (``roll``, ``slope``) read in rad whose magnitude exceeds pi/2 for
``angle_check_s`` is refused as degrees labelled rad (:class:`ChannelStream`).

Clocks that jump
----------------
5. A stretch longer than ``time_jump_s`` (default 60 s) in which no channel has a
   valid sample is a clock jump (a logger left running over a stop, a clock reset, a
   Unix time stamp in the middle of a relative time): the time base is not run through
   it -- it ends at the last sample before the jump and starts again at the first
   sample after it (t_k = t_seg + (k - k_seg) / fs), so no grid samples, no NaN
   stretch to bridge and no invented distance lie in the jump, and the reader's work
   does not grow with its length (a jump of 1.7e9 s costs as much as one of 61 s).
   Each jump is a ``time_jump`` problem and is listed in ``CommonTimeBase.jumps``.
   The decision is taken with ``time_jump_s`` of look-ahead, so it does not depend on
   how the file is read.
6. A time stamp beyond :data:`~roadclass.scenarios.sources.options.MAX_TIME_S`
   (1e10 s, 317 years) and a native rate above
   :data:`~roadclass.scenarios.sources.options.MAX_RATE_HZ` (25 kHz) are refused with
   a hint at the unit (Unix time in ms labelled s; time in s labelled ms).
"""
from __future__ import annotations

import functools
import math
from typing import Sequence

import numpy as np

from roadclass.scenarios.sources.base import ChannelInfo, LogProblem, LogSource
from roadclass.scenarios.sources.channel_map import ChannelSpec
from roadclass.scenarios.sources.clock import ClockRegulariser
from roadclass.scenarios.sources.options import MAX_RATE_HZ, MAX_TIME_S, ReadOptions
from roadclass.scenarios.sources.units import QUANTITY_OF, resolve_unit, unit_assumed

__all__ = [
    "PRIME_SAMPLES",
    "FILTER_ABOVE",
    "antialias_kernel",
    "ChannelStream",
    "channel_streams",
    "CommonTimeBase",
]

#: Samples a channel needs (or ``chunk_s`` of log) before its rate is estimated.
PRIME_SAMPLES = 32
#: A channel faster than this times fs goes through the anti-alias filter.
FILTER_ABOVE = 1.05


@functools.lru_cache(maxsize=8)
def antialias_kernel(fs: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Kaiser-windowed sinc low-pass for resampling to ``fs``, tabulated over |tau|.

    Pass band to 0.8 * fs/2, stop band from fs/2, 80 dB (the specification of
    :func:`roadclass.models.simulate.antialias_filter`).  Kaiser's length formula
    written for a continuous kernel: duration D = (A - 7.95) / (14.36 * transition
    width) [s].

    Parameters
    ----------
    fs : float
        Output rate [Hz].

    Returns
    -------
    half : float
        Half width of the kernel [s] (0.25 s at 100 Hz).
    tau : numpy.ndarray
        Table of |t| from 0 to ``half`` [s].
    h : numpy.ndarray
        Kernel values at ``tau`` [1/s]; h integrates to 1 over -half..half.
    """
    attenuation = 80.0
    nyq = fs / 2
    f_pass, f_stop = 0.8 * nyq, nyq
    cutoff = (f_pass + f_stop) / 2
    half = (attenuation - 7.95) / (14.36 * (f_stop - f_pass)) / 2
    # Kaiser's beta for an attenuation above 50 dB (Kaiser 1974; Oppenheim & Schafer,
    # Eq. 7.62): beta = 0.1102 (A - 8.7), the formula scipy.signal.kaiser_beta uses there
    # (test_resample pins it); written out, as importing scipy.signal costs 1-2 s
    beta = 0.1102 * (attenuation - 8.7)
    tau = np.linspace(0.0, half, 8193)
    window = np.i0(beta * np.sqrt(np.clip(1 - (tau / half) ** 2, 0, None))) / np.i0(beta)
    h = 2 * cutoff * np.sinc(2 * cutoff * tau) * window
    return half, tau, h


class ChannelStream:
    """One channel while a log is read: its valid samples, bookkeeping and resampling.

    A format's source hands it samples with :meth:`add` (in SI, on the channel's own
    time stamps, in time order) and moves :attr:`known_t` on; the time base asks how
    far it can compute (:meth:`safe`), takes values on grid times (:meth:`resample`)
    and lets it drop what no later grid time needs (:meth:`trim`).

    Parameters
    ----------
    name : str
        Output name (canonical, or the raw name for other channels).
    raw_name : str
        Name in the log.
    unit : str
        Unit in the log (or from the channel map); ``""`` for none.
    si_unit : str
        Unit of the values handed to :meth:`add`.
    scale : float
        SI value = scale * logged value (the source applies it).
    canonical : bool
        Whether ``name`` is a canonical channel.
    converted : bool
        False for an other channel with an unknown unit, kept as logged.
    opts : ReadOptions
        Settings (``fs``, gap rule, ``hold``, ``angle_check_s``).
    where : str
        The log, for error messages.

    Attributes
    ----------
    first_t, last_t : float or None
        First and last sample time so far [s].
    known_t : float
        All samples up to this time are known [s] (set by the source; inf when done).
    done : bool
        True once the source has no more samples of this channel.
    n_init : int
        Samples seen while the native rate is not yet fixed.
    rate, dt : float or None
        Native rate [Hz] and median sample interval [s], once fixed.
    gap_s : float
        Gap threshold [s].
    mode : str
        ``"linear"``, ``"anti-alias"`` or ``"hold"``.
    """

    def __init__(self, name, raw_name, unit, si_unit, scale, canonical, converted, opts: ReadOptions,
                 where: str = "log"):
        self.name, self.raw_name, self.unit, self.where = name, raw_name, unit, where
        self.si_unit, self.scale, self.canonical, self.converted = si_unit, scale, canonical, converted
        self.opts = opts
        self.tv = np.empty(0)  # valid samples not yet consumed: times [s]
        self.xv = np.empty(0)  # ... and values (SI)
        self.first_t = self.last_t = None
        self.end_t = None  # last_t as the time base sees it (the last valid sample on its clock, step 2b)
        self.known_t = -math.inf  # the samples up to this time are all known
        self.done = False
        self.n = self.n_invalid = self.n_dup = 0
        self.first_invalid_t = self.first_dup_t = None
        self.rate = self.dt = None
        self.mode = "hold" if name in opts.hold else "linear"
        self.gap_s = opts.max_gap_s
        self._init_t: list | None = []
        self.n_init = 0
        self.angle_check = (canonical and QUANTITY_OF.get(name) == "angle" and scale == 1.0
                            and opts.angle_check_s is not None)
        self._over_start = None
        self.n_out = self.n_nan = self.nan_runs = self.n_bridged = 0
        self.first_nan_t = None
        self._prev_nan = False
        self.clock: ClockRegulariser | None = None  # step 2b: the sensor's clock, once the rate is fixed
        self._first_valid_raw = None  # raw stamp of the first valid sample

    # -- input
    def add(self, t: np.ndarray, x: np.ndarray, checked: bool = False) -> None:
        """Take samples: times ``t`` [s] (not decreasing) and SI values ``x`` (NaN: invalid).

        ``checked``: the caller has made sure that the times are finite, within
        :data:`MAX_TIME_S`, strictly increasing and after the channel's last sample (a
        CSV block checks its time column once for all its channels); the checks below
        would find nothing then.

        Raises
        ------
        ValueError
            For a non-finite time stamp or time going backwards.
        """
        if t.size == 0:
            return
        if not checked:
            t, x = self._checked(t, x)
            if t.size == 0:
                return
        if self.first_t is None:
            self.first_t = float(t[0])
        if self._first_valid_raw is None:
            fin = np.isfinite(x)
            if fin.any():
                self._first_valid_raw = float(t[fin][0])
        self.last_t = self.end_t = float(t[-1])
        self.n += t.size
        if self._init_t is not None:
            self._init_t.append(t)
            self.n_init += t.size
            if self.n_init >= PRIME_SAMPLES:
                self.fix_rate()
        valid = np.isfinite(x)
        if not valid.all():
            self.n_invalid += int(t.size - valid.sum())
            if self.first_invalid_t is None:
                self.first_invalid_t = float(t[~valid][0])
            t, x = t[valid], x[valid]
        if t.size == 0:
            return
        if self.clock is not None:  # step 2b: on the sensor's clock
            last_valid = float(t[-1]) == self.last_t
            t = self.clock.push(t)
            self.end_t = float(t[-1]) if last_valid else self.last_t
        if self.angle_check:
            self._check_angle(t, x)
        self.tv = np.concatenate((self.tv, t)) if self.tv.size else t.astype(float, copy=True)
        self.xv = np.concatenate((self.xv, x)) if self.xv.size else x.astype(float, copy=True)

    def _checked(self, t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The samples of :meth:`add` with the time checked and repeated time stamps dropped."""
        prev = -math.inf if self.last_t is None else self.last_t
        if not np.all(np.isfinite(t)):
            raise ValueError(f"{self.where}: channel {self.raw_name!r}: time stamp "
                             f"{t[~np.isfinite(t)][0]!s} after t = {prev:.9g} s")
        big = np.abs(t) > MAX_TIME_S
        if big.any():
            raise ValueError(time_too_large(f"{self.where}: channel {self.raw_name!r}", float(t[big][0]), prev))
        back = np.flatnonzero(np.diff(t) < 0)
        if t[0] < prev or back.size:
            i = 0 if t[0] < prev else back[0] + 1
            before = prev if i == 0 else t[i - 1]
            raise ValueError(f"{self.where}: channel {self.raw_name!r}: time goes backwards "
                             f"from {before:.9g} s to {t[i]:.9g} s")
        keep = np.empty(t.size, bool)
        keep[0] = t[0] > prev
        np.greater(t[1:], t[:-1], out=keep[1:])
        if not keep.all():
            self.n_dup += int(t.size - keep.sum())
            if self.first_dup_t is None:
                self.first_dup_t = float(t[~keep][0])
            t, x = t[keep], x[keep]
        return t, x

    def fix_rate(self) -> None:
        """Estimate the native rate from the samples so far (once)."""
        if self._init_t is None or self.n_init < 2:
            return
        t = np.concatenate(self._init_t)
        self._init_t = None
        self.dt = float(np.median(np.diff(t)))
        self.rate = 1.0 / self.dt
        if self.rate > MAX_RATE_HZ:
            raise ValueError(
                f"{self.where}: time of channel {self.raw_name!r}: median sample interval {self.dt:.3g} s "
                f"({self.rate:.3g} Hz), faster than any vehicle bus carries one signal (<= {MAX_RATE_HZ:g} Hz): "
                f"is the time in s labelled ms (or us)?")
        self.gap_s = max(self.opts.max_gap_s, self.opts.gap_factor * self.dt)
        if self.mode != "hold" and self.rate > FILTER_ABOVE * self.opts.fs:
            self.mode = "anti-alias"
        if self.mode == "linear" and self.opts.regularise_clock and ClockRegulariser.decide(t, self.dt):
            self.clock = ClockRegulariser(self.dt, self.gap_s)
            if self.tv.size:  # the valid samples so far (none has been resampled yet)
                self.tv = self.clock.push(self.tv)

    def start_t(self) -> float:
        """Where the common time base may start for this channel: its first sample, or
        with a clock (step 2b) that knows its tick, the first tick of the sensor's clock at
        or after it, so that the regularised samples fall on grid times."""
        c = self.clock
        if c is None or c.origin is None or self.first_t != self._first_valid_raw:
            return self.first_t
        return c.origin if c.origin >= self.first_t else c.origin + self.dt

    def _check_angle(self, t, x) -> None:
        over = np.abs(x) > math.pi / 2
        if not over.any():
            self._over_start = None
            return
        edges = np.flatnonzero(np.diff(np.concatenate(([False], over, [False])).astype(np.int8)))
        starts, ends = edges[::2], edges[1::2] - 1
        t_start = t[starts].astype(float)
        if starts[0] == 0 and self._over_start is not None:
            t_start[0] = self._over_start
        long = np.flatnonzero(t[ends] - t_start >= self.opts.angle_check_s)
        if long.size:
            i = long[0]
            raise ValueError(
                f"{self.where}: {self.name} (channel {self.raw_name!r}): |{self.name}| > pi/2 rad for "
                f"{t[ends[i]] - t_start[i]:.2f} s from t = {t_start[i]:.2f} s; the values look like degrees: "
                f"label it '{self.name} [deg]' or map it as {self.name}={self.raw_name}[deg]")
        self._over_start = float(t_start[-1]) if over[-1] else None

    # -- output
    def safe(self, half: float) -> float:
        """Latest grid time that can be computed from the samples known so far."""
        if self.done:
            return math.inf
        k = self.known_t
        tlv = self.tv[-1] if self.tv.size else -math.inf
        s = k if k - tlv > self.gap_s else tlv
        if self.mode == "anti-alias":
            s = min(s, k - half)
        return s

    def resample(self, tg: np.ndarray, tol: float) -> np.ndarray:
        """Values on the grid times ``tg`` (see the module notes)."""
        y = self._on_grid(tg, tol)
        tv, xv, n = self.tv, self.xv, self.tv.size
        if y is None and not n:
            y = np.full(tg.size, np.nan)
        elif y is None:
            y = np.full(tg.size, np.nan)
            a = np.searchsorted(tv, tg + tol, side="right") - 1
            ac = np.clip(a, 0, n - 1)
            bc = np.minimum(ac + 1, n - 1)
            exact = (a >= 0) & (np.abs(tg - tv[ac]) <= tol)
            interval = np.where((a >= 0) & (a + 1 < n), tv[bc] - tv[ac], np.inf)
            ok = (interval <= self.gap_s) & ~exact
            if self.mode == "hold":
                y[ok] = xv[ac[ok]]
            else:
                i, j = ac[ok], bc[ok]
                y[ok] = xv[i] + (xv[j] - xv[i]) * ((tg[ok] - tv[i]) / interval[ok])
            y[exact] = xv[ac[exact]]
            regular = interval <= 1.5 * self.dt if self.dt else np.zeros(tg.size, bool)
            self.n_bridged += int(np.count_nonzero(ok & ~regular))
            if self.mode == "anti-alias":
                sel = np.flatnonzero(exact | (ok & regular))
                if sel.size:
                    self._filter(tg, sel, y)
        nan = np.isnan(y)
        n_nan = int(np.count_nonzero(nan))
        self.n_out += tg.size
        if n_nan:
            self.n_nan += n_nan
            if self.first_nan_t is None:
                self.first_nan_t = float(tg[np.argmax(nan)])
            starts = np.count_nonzero(nan[1:] & ~nan[:-1]) + int(nan[0] and not self._prev_nan)
            self.nan_runs += int(starts)
        self._prev_nan = bool(nan[-1]) if tg.size else self._prev_nan
        return y

    def _on_grid(self, tg: np.ndarray, tol: float) -> np.ndarray | None:
        """The values when every grid time has a sample within ``tol`` (a channel logged at
        fs on the grid, the usual case), else None.  What :meth:`resample` computes then
        (every grid time *exact*: the last sample <= t + tol, within tol), without a
        search per grid time; the anti-alias mode filters even those, so it has none."""
        tv, m = self.tv, tg.size
        if self.mode == "anti-alias" or not m or not tv.size:
            return None
        a0 = int(np.searchsorted(tv, tg[0] + tol, side="right")) - 1
        if a0 < 0 or a0 + m > tv.size:
            return None
        seg = tv[a0:a0 + m]
        if not (np.abs(tg - seg) <= tol).all():
            return None
        # the sample after each one lies beyond its grid time + tol (so it is the last one <= t + tol)
        if m > 1 and not (seg[1:] > tg[:-1] + tol).all():
            return None
        if a0 + m < tv.size and not tv[a0 + m] > tg[-1] + tol:
            return None
        return self.xv[a0:a0 + m].copy()

    def _filter(self, tg, sel, y) -> None:
        half, tab_t, tab_h = antialias_kernel(self.opts.fs)
        tv, xv = self.tv, self.xv
        # each sample's share of the time axis (half the distance to its neighbours,
        # capped at 1.5 dt so that the samples at the edge of a gap do not fill it)
        cell = np.full(tv.size, self.dt)
        if tv.size > 1:
            d = np.minimum(np.diff(tv), 1.5 * self.dt)
            cell[1:-1] = (d[1:] + d[:-1]) / 2
            cell[0], cell[-1] = d[0], d[-1]
        tq = tg[sel]
        lo = np.searchsorted(tv, tq - half, side="left")
        hi = np.searchsorted(tv, tq + half, side="right")
        width = int((hi - lo).max())
        step = max(1, (1 << 18) // max(width, 1))
        for s in range(0, sel.size, step):
            q, l, h = tq[s:s + step], lo[s:s + step], hi[s:s + step]
            j = l[:, None] + np.arange(width)[None, :]
            inside = j < h[:, None]
            np.minimum(j, tv.size - 1, out=j)
            w = np.interp(np.abs(q[:, None] - tv[j]), tab_t, tab_h, right=0.0)
            w *= cell[j]
            w *= inside
            sw = w.sum(axis=1)  # the kernel's integral over the samples: 1 when fully covered
            covered = sw >= 0.5
            val = (w * xv[j]).sum(axis=1)
            idx = sel[s:s + step]
            y[idx[covered]] = val[covered] / sw[covered]

    def trim(self, t_next: float) -> None:
        """Drop the samples no grid time from ``t_next`` on needs."""
        cut = t_next - (antialias_kernel(self.opts.fs)[0] if self.mode == "anti-alias" else 0.0)
        i = int(np.searchsorted(self.tv, cut, side="right")) - 1
        if i > 0:
            self.tv, self.xv = self.tv[i:], self.xv[i:]

    def info(self) -> ChannelInfo:
        """What is known of the channel so far."""
        return ChannelInfo(
            name=self.name, raw_name=self.raw_name, unit=self.unit, si_unit=self.si_unit,
            scale=self.scale, canonical=self.canonical, converted=self.converted, rate_hz=self.rate,
            resampling=self.mode, gap_s=self.gap_s, n_samples=self.n, n_invalid=self.n_invalid,
            n_duplicate=self.n_dup, first_time=self.first_t, last_time=self.last_t,
            n_resampled=self.n_out, n_nan=self.n_nan)

    def problems(self) -> list[LogProblem]:
        """Problems found in the channel so far (duplicates, invalid samples, gaps)."""
        out, nm = [], self.name
        if self.n_dup:
            out.append(LogProblem("duplicate_time", nm, self.n_dup,
                                  f"{nm}: {self.n_dup} samples with a repeated time stamp dropped (the first kept), "
                                  f"first at t = {self.first_dup_t:g} s"))
        if self.n_invalid:
            out.append(LogProblem("invalid_value", nm, self.n_invalid,
                                  f"{nm}: {self.n_invalid} NaN/inf samples (read as missing), "
                                  f"first at t = {self.first_invalid_t:g} s"))
        if self.n == 0:
            out.append(LogProblem("no_samples", nm, 0, f"{nm}: no samples in the log"))
        if self.n_bridged:
            out.append(LogProblem("gap_bridged", nm, self.n_bridged,
                                  f"{nm}: {self.n_bridged} samples on the time base interpolated across short gaps "
                                  f"(<= {self.gap_s:g} s)"))
        if self.n_nan:
            out.append(LogProblem("gap_nan", nm, self.n_nan,
                                  f"{nm}: {self.n_nan} samples ({self.n_nan / self.opts.fs:g} s) NaN on the time base "
                                  f"in {self.nan_runs} stretch{'es' if self.nan_runs != 1 else ''} (no valid data, "
                                  f"or gaps > {self.gap_s:g} s), first at t = {self.first_nan_t:g} s"))
        return out


def time_too_large(where: str, t: float, prev: float) -> str:
    """The message for a time stamp beyond :data:`MAX_TIME_S` (with a unit hint)."""
    hint = ("is it a Unix time in ms or us labelled s?" if abs(t) < 1e17
            else "the time column looks corrupt (a 'not available' code or garbage)")
    after = f" after t = {prev:.9g} s" if math.isfinite(prev) else ""
    return f"{where}: time {t:.6g} s{after}: beyond {MAX_TIME_S:g} s (317 years); {hint}"


def channel_streams(specs: Sequence[ChannelSpec], raw_names: Sequence[str], labels: Sequence[str],
                    opts: ReadOptions, problems: list[LogProblem], where: str) -> list[ChannelStream]:
    """One :class:`ChannelStream` per channel to read, with its unit resolved.

    Parameters
    ----------
    specs : sequence of ChannelSpec
        The channels to read (:func:`~roadclass.scenarios.sources.channel_map.assign_channels`).
    raw_names : sequence of str
        The log's channel names, indexed by ``ChannelSpec.index``.
    labels : sequence of str
        How each channel is named in error messages (``"column 'speed [m/s]'"``).
    opts : ReadOptions
        Settings.
    problems : list of LogProblem
        ``unit_assumed`` and ``unit_not_converted`` problems are appended.
    where : str
        The log, for error messages.

    Raises
    ------
    ValueError
        For a canonical channel in an unknown unit or a unit of the wrong kind.
    """
    chans = []
    for i, name, unit, canonical in specs:
        res = resolve_unit(name, canonical, unit or "", labels[i])
        if res.assumed:
            problems.append(unit_assumed(name, labels[i], unit or "", res.si_unit))
        if not res.converted:
            problems.append(LogProblem("unit_not_converted", name, 0,
                                       f"{name}: unit {unit!r} not known; values kept as logged"))
        chans.append(ChannelStream(name, raw_names[i], (unit or "").strip(), res.si_unit, res.scale,
                                   canonical, res.converted, opts, where))
    return chans


class CommonTimeBase:
    """The common time base of a log's channels, delivered chunk by chunk.

    Opening reads from the source until every channel's native rate is known (or the
    channel is silent) and fixes t_0; :meth:`next_chunk` then reads on until the next
    ``chunk_s * fs`` grid times can be computed from every channel (see the module
    notes for the rules).

    Parameters
    ----------
    source : LogSource
        The open log (its ``channels`` are :class:`ChannelStream`).
    options : ReadOptions
        Settings (``fs``, ``chunk_s``).
    where : str
        The log, for error messages.

    Attributes
    ----------
    t0 : float
        First time on the time base [s].
    n_delivered : int
        Grid samples delivered so far.
    t_end : float or None
        Last grid time delivered so far [s] (None before the first chunk).

    Raises
    ------
    ValueError
        If no channel has a sample.
    """

    def __init__(self, source: LogSource, options: ReadOptions, where: str):
        self.source, self.options, self.where = source, options, where
        self.channels: list[ChannelStream] = source.channels
        self.n_delivered = 0
        self.t_end: float | None = None
        self._tol = 1e-4 / options.fs
        self.jumps: list[tuple[float, float]] = []  # (last sample before, first after) [s]
        self._prime()
        self._seg_t0, self._seg_k = self.t0, 0  # the current stretch: t_k = seg_t0 + (k - seg_k) / fs

    def _grid(self, k) -> np.ndarray | float:
        return self._seg_t0 + (k - self._seg_k) / self.options.fs

    def problems(self) -> list[LogProblem]:
        """``time_jump`` problems of the jumps found so far."""
        out = []
        for a, b in self.jumps:
            out.append(LogProblem(
                "time_jump", "time", 1,
                f"time: no sample in any channel from t = {a:.9g} s to {b:.9g} s ({b - a:.6g} s, more than "
                f"time_jump_s = {self.options.time_jump_s:g} s): a clock jump or the logger left running; "
                f"the time base skips it (no distance counted over it)", "warning"))
        return out

    def _latest(self) -> float:
        return max((c.last_t for c in self.channels if c.last_t is not None), default=-math.inf)

    def _earliest(self) -> float:
        return min((c.first_t for c in self.channels if c.first_t is not None), default=math.inf)

    def _stale(self, c: ChannelStream, latest: float) -> bool:
        """Whether ``c`` has had no sample for more than chunk_s of known log time."""
        ref = c.last_t if c.last_t is not None else self._earliest()
        return (latest if c.done else c.known_t) - ref > max(self.options.chunk_s, c.gap_s)

    def constraining(self) -> list[ChannelStream]:
        """The channels that bound the time base: the canonical ones, else all."""
        can = [c for c in self.channels if c.canonical]
        return can or self.channels

    def _prime(self) -> None:
        src = self.source
        while not src.exhausted:
            latest = self._latest()
            if all(c.done or c.n_init >= PRIME_SAMPLES or c.rate is not None or self._stale(c, latest)
                   for c in self.channels) and latest > -math.inf:
                break
            src.advance()
        for c in self.channels:
            c.fix_rate()
        latest = self._latest()
        started = [c for c in self.constraining() if c.first_t is not None and not self._stale(c, latest)]
        if not started:
            started = [c for c in self.channels if c.first_t is not None]
        if not started:
            raise ValueError(f"{self.where}: no samples in any channel")
        self.t0 = max(c.start_t() for c in started)

    def _limit(self) -> float:
        half = antialias_kernel(self.options.fs)[0]
        latest = self._latest()
        lim = min(c.safe(half) for c in self.channels)
        for c in self.constraining():
            # the time base ends at the earliest last sample, unless that channel has
            # fallen silent for longer than chunk_s (then it reads NaN from there on)
            if c.last_t is not None and not self._stale(c, latest):
                lim = min(lim, c.end_t)
        return lim

    def _jump_ahead(self, end: float) -> tuple[float, float] | None | str:
        """The first stretch without a valid sample in any channel, longer than
        ``time_jump_s``, that starts before the grid time ``end``: ``(a, b)``, the last
        sample before and the first after it; None if there is none; ``"more"`` if that
        cannot be decided from the samples read so far.

        Only a stretch that is still open at ``end`` needs look-ahead, so the memory
        stays that of a chunk while the samples keep coming."""
        tj = self.options.time_jump_s
        s = float(self._grid(self.n_delivered))
        known = min((c.known_t for c in self.channels if not c.done), default=math.inf)
        horizon = end + tj
        prev, parts = -math.inf, []
        for c in self.channels:
            tv = c.tv
            if not tv.size:
                continue
            i = int(np.searchsorted(tv, s, side="right"))
            if i > 0:
                prev = max(prev, float(tv[i - 1]))
            j = int(np.searchsorted(tv, horizon, side="right"))
            if i < tv.size:
                part = tv[i:j + 1]
                # channels on the same time stamps (one CSV row, one MF4 channel group) add
                # nothing to the union's gaps: each set of time stamps is taken once
                if not any(q.size == part.size and q[0] == part[0] and np.array_equal(q, part) for q in parts):
                    parts.append(part)
        if not math.isfinite(prev):
            return None
        u = np.concatenate([[prev]] + parts) if parts else np.array([prev])
        if len(parts) > 1:  # one part lies after prev (its samples are > s >= prev): sorted already
            u.sort(kind="stable")
        d = np.diff(u)
        big = np.flatnonzero((d > tj) & (u[:-1] <= end + self._tol))
        if big.size:
            i = int(big[0])
            return (float(u[i]), float(u[i + 1])) if u[i] + tj <= known else "more"
        last = float(u[-1])
        if last < end - self._tol and math.isfinite(known):
            return "more"  # open at the end of the chunk: wait for the next sample or the end of the log
        return None

    def next_chunk(self) -> dict[str, np.ndarray]:
        """The next chunk: ``{"time": t, name: values, ...}`` on the time base.

        A chunk ends early at the last sample before a clock jump (module notes, 5).

        Raises
        ------
        StopIteration
            When the log is exhausted.
        ValueError
            If the channels have no common time span, or for bad input found while
            reading on.
        """
        src = self.source
        fs, n = self.options.fs, self.options.chunk_n
        while True:
            lim = self._limit()
            if not math.isfinite(lim):
                if not src.exhausted:
                    src.advance()
                    continue
                lim = min(c.end_t for c in self.channels if c.last_t is not None)
            k_max = math.floor((lim - self._seg_t0) * fs + 1e-4) + self._seg_k
            if k_max >= self.n_delivered + n - 1:
                m = n
            elif src.exhausted and k_max >= self.n_delivered:
                m = k_max - self.n_delivered + 1
            else:
                m = 0
            end = float(self._grid(self.n_delivered + max(m, 1) - 1))
            jump = self._jump_ahead(end)
            if jump == "more" and not src.exhausted:
                src.advance()
                continue
            if isinstance(jump, tuple):
                a, b = jump
                k_a = math.floor((a - self._seg_t0) * fs + 1e-4) + self._seg_k
                if k_a >= self.n_delivered:
                    return self._emit(min(m or n, k_a - self.n_delivered + 1))
                self.jumps.append(jump)
                self._seg_t0, self._seg_k = b, self.n_delivered
                continue
            if m:
                return self._emit(m)
            if src.exhausted:
                if self.n_delivered == 0:
                    spans = ", ".join(f"{c.name} {c.first_t:g}..{c.last_t:g} s"
                                      for c in self.constraining() if c.first_t is not None)
                    raise ValueError(f"{self.where}: the channels have no common time span ({spans})")
                raise StopIteration
            src.advance()

    def _emit(self, m: int) -> dict[str, np.ndarray]:
        tg = self._grid(self.n_delivered + np.arange(m))
        out = {"time": tg}
        for c in self.channels:
            out[c.name] = c.resample(tg, self._tol)
        self.n_delivered += m
        self.t_end = float(tg[-1])
        t_next = float(self._grid(self.n_delivered))
        for c in self.channels:
            c.trim(t_next)
        return out
