"""The sensor's clock behind a channel's time stamps (``ChannelStream``, step 2b of
``scenarios.sources.resample``).

A CAN logger stamps each frame when it receives it; the sensor sampled the value
earlier, on its own regular clock.  The stamps then scatter about that clock by the
bus's arbitration and gateway delays (fractions of a millisecond), and taking them at
face value costs twice when a channel is put on the common time base: the value is
placed at the wrong instant (an error e = x'(t) d, white, growing with the signal's
high frequencies), and each grid value becomes an interpolation between two samples
at a random fraction of their interval, which takes up to a few tens of per cent of
the power near the Nyquist frequency (a 30 Hz sine read with 0.5 ms of jitter: its
amplitude 0.95, with the clock 0.98; tests/scenarios/sources/test_clock.py).  On the
reality twin's bus (0.5 ms jitter at 100 Hz) it made smooth roads at speed read
smoother: all effects, tuning seeds 9203-9204, ``"ml"`` on the deflections, 96.2 % of
the buffers right without the clock, 96.8 % with it.

:class:`ClockRegulariser` recovers the sampling instants: each sample's index on the
sensor's clock is counted from the intervals (j += round(dt_i / dt), so dropped frames
keep their place), and the stamp is replaced by the value at j of a straight line
t = a + b j fitted by least squares to the last ``window`` samples (the sample itself
included: causal, so nothing is held back, and the result does not depend on how the
log is read in blocks).  The line follows a clock that runs fast or slow and any
error of dt.  The residual timing error is the jitter times sqrt(4 / window) (the
end point of a straight-line fit), 0.25 of it for 64 samples.

It is switched on per channel from the intervals of its first samples
(:meth:`ClockRegulariser.decide`): only when they are whole multiples of dt give or
take jitter (median |deviation| <= ``MAX_JITTER`` dt: a regular clock), and when they
are not exact already (a logger that stamps at the sampling instant, or a simulation,
is left untouched, bit for bit).  A gap longer than the channel's gap threshold starts
a new fit (the count of missed samples is not trusted across it); a fitted stamp more
than 0.45 dt from its raw one, or one that would not keep the stamps increasing, is
not used (the raw stamp is kept).

A channel's first ``PRIME`` samples keep their stamps (they start the fit); the line
through them gives the clock's tick at the first sample (:attr:`ClockRegulariser.
origin`), where the common time base starts, so that the regularised samples fall on
grid times and are not interpolated at all.  Cost: the stamps are put on the grid of
clock ticks (a dropped frame's tick filled in linearly between its neighbours) and the
line's value at each sample is then one correlation with the fixed least-squares
weights of 64 ticks; only the first 63 samples of a fit get an explicit fit each.
"""
from __future__ import annotations

import numpy as np

__all__ = ["ClockRegulariser", "MAX_JITTER", "WINDOW", "MIN_FIT", "PRIME"]

#: Largest median |interval - k dt| of the first samples, as a share of dt, for which
#: a channel's stamps are read as a regular clock with jitter [-].
MAX_JITTER = 0.1
#: Samples of the straight-line fit.
WINDOW = 64
#: A channel's first samples: their stamps are kept, and the straight line through them
#: gives the clock's tick at the first one (:attr:`ClockRegulariser.origin`).
PRIME = 32
#: Fewest samples of a fit; before that many since the start of a fit the raw stamps
#: are kept.
MIN_FIT = 8


def _intercept_weights(m: int) -> np.ndarray:
    """Weights c_k of the least-squares line's value at the last of m equally spaced
    points (x_k = k - (m - 1), k = 0 ... m - 1): c_k = 1/m + (0 - x̄)(x_k - x̄) / Σ(x - x̄)²."""
    x = np.arange(m, dtype=float) - (m - 1)
    xm = x.mean()
    return 1.0 / m + (0.0 - xm) * (x - xm) / np.sum((x - xm) ** 2)


class ClockRegulariser:
    """Causal regularisation of one channel's time stamps (module docstring).

    Parameters
    ----------
    dt : float
        The channel's median sample interval [s].
    gap_s : float
        The channel's gap threshold [s]: a longer interval starts a new fit.
    window : int
        Samples of the fit.
    """

    def __init__(self, dt: float, gap_s: float, window: int = WINDOW):
        self.dt, self.gap_s, self.window = float(dt), float(gap_s), int(window)
        self._j = np.empty(0, dtype=np.int64)  # the last window - 1 samples: clock index
        self._t = np.empty(0)  # ... and raw stamps
        self._seg = np.empty(0, dtype=np.int64)  # ... and fit number
        self._seg_now = 0
        self.n_moved = 0  # stamps replaced
        self._last_out = -np.inf  # the last stamp given out [s]
        self.origin: float | None = None  # the clock's tick at the first sample [s] (after PRIME samples)
        self._head: list = []
        self._n_head = 0
        self._prev: float | None = None

    @staticmethod
    def decide(t: np.ndarray, dt: float) -> bool:
        """Whether stamps ``t`` (the first samples of a channel) scatter about a regular
        clock of interval ``dt``: every interval a whole number (>= 1) of dt, give or take
        ``MAX_JITTER`` dt in the median, and not all of them exact (<= 1e-9 s off)."""
        d = np.diff(np.asarray(t, dtype=float))
        if d.size < MIN_FIT or not dt > 0:
            return False
        k = np.rint(d / dt)
        if (k < 1).any():
            return False
        dev = np.abs(d - k * dt)
        return bool(np.median(dev) <= MAX_JITTER * dt and dev.max() > 1e-9)

    def push(self, t: np.ndarray) -> np.ndarray:
        """The regularised stamps of a channel's next valid samples ``t`` (strictly
        increasing, after the previous ones): the first ``PRIME`` samples of the channel
        keep their raw stamps (they start the fit), the others get the fitted ones.
        The result does not depend on how the samples are split into calls."""
        t = np.asarray(t, dtype=float)
        if t.size == 0:
            return t
        out = t.copy()
        k = max(0, min(PRIME - self._n_head, t.size))
        if k:
            self._head.append(t[:k])
            self._n_head += k
            if self._n_head == PRIME:
                self._set_origin(np.concatenate(self._head))
            self.apply(t[:k], self._prev, emit=False)  # into the fit's window, the stamps kept
            self._prev = float(t[k - 1])
        if k < t.size:
            out[k:] = self.apply(t[k:], self._prev)
        self._prev = float(t[-1])
        return out

    def _set_origin(self, head: np.ndarray) -> None:
        """The clock's tick at the channel's first sample, from a straight line through
        its first ``PRIME`` stamps (:attr:`origin`)."""
        d = np.diff(head)
        if (d > self.gap_s).any():
            return
        j = np.concatenate(([0.0], np.cumsum(np.maximum(np.rint(d / self.dt), 1))))
        b, a = np.polyfit(j - j.mean(), head - head[0], 1)
        t0 = head[0] + a - b * j.mean()
        if abs(t0 - head[0]) <= 0.45 * self.dt:
            self.origin = float(t0)

    def apply(self, t: np.ndarray, t_prev: float | None, emit: bool = True) -> np.ndarray:
        """The regularised stamps of the next samples ``t`` (strictly increasing, after
        ``t_prev``, the raw stamp of the channel's previous sample, None for the first);
        ``emit`` False: the samples only enter the window, their raw stamps returned."""
        t = np.asarray(t, dtype=float)
        n = t.size
        if n == 0:
            return t
        # clock index and fit number of each new sample
        d = np.diff(t, prepend=t[0] if t_prev is None else t_prev)
        new_fit = d > self.gap_s
        if t_prev is None:
            new_fit[0] = True
        # a new fit jumps m ticks, so that the ticks increase and no m-tick window spans two fits
        step = np.where(new_fit, self.window, np.maximum(np.rint(d / self.dt), 1)).astype(np.int64)
        j0 = self._j[-1] if self._j.size else 0
        j = j0 + np.cumsum(step)
        seg = self._seg_now + np.cumsum(new_fit)
        self._seg_now = int(seg[-1])
        # windows over [carried samples, new samples]
        m = self.window
        jj = np.concatenate((self._j, j))
        tt = np.concatenate((self._t, t))
        ss = np.concatenate((self._seg, seg))
        c = self._j.size
        pad = m - 1 - c  # no carried samples at the start: pad with an empty fit number
        if pad > 0:
            jj = np.concatenate((np.zeros(pad, np.int64), jj))
            tt = np.concatenate((np.zeros(pad), tt))
            ss = np.concatenate((np.full(pad, -1, np.int64), ss))
        keep = m - 1
        if not emit:  # into the window only
            self._j, self._t, self._seg = jj[-keep:].copy(), tt[-keep:].copy(), ss[-keep:].copy()
            self._last_out = float(t[-1])
            return t.copy()
        # rows whose last m clock ticks all lie in their fit: the ticks of dropped frames
        # filled in by linear interpolation between their neighbours, the line's value at
        # the sample is a fixed weighted sum of the m stamps (the least-squares intercept),
        # one correlation over the tick grid for all of them
        r0 = max(pad, 0)
        jr, tr, sr = jj[r0:], tt[r0:], ss[r0:]  # the real samples: carried, then new
        first = np.r_[True, sr[1:] != sr[:-1]]
        start = jr[np.maximum.accumulate(np.where(first, np.arange(jr.size), 0))][-n:]  # tick the fit starts
        steady = j - (m - 1) >= start
        a = np.full(n, np.nan)
        if steady.any():
            ticks = np.arange(jr[0], jr[-1] + 1)
            on_grid = np.interp(ticks.astype(float), jr.astype(float), tr)
            fitted = np.correlate(on_grid, _intercept_weights(m), mode="valid")  # entry k: ticks k ... k + m - 1
            k = j[steady] - (m - 1) - jr[0]
            a[steady] = fitted[k] - t[steady]
        rest = ~steady
        if rest.any():  # the others: the least-squares line through their fit's samples
            win = np.lib.stride_tricks.sliding_window_view  # (n, m); row i ends at new sample i
            W_j, W_t = win(jj, m)[rest], win(tt, m)[rest]
            w = (win(ss, m)[rest] == seg[rest, None]).astype(float)
            x = (W_j - j[rest, None]).astype(float)  # index relative to the sample itself
            y = W_t - t[rest, None]  # stamp relative to its own
            s0 = w.sum(1)
            s1 = (w * x).sum(1)
            s2 = (w * x * x).sum(1)
            sy = (w * y).sum(1)
            sxy = (w * x * y).sum(1)
            den = s0 * s2 - s1 * s1
            with np.errstate(invalid="ignore", divide="ignore"):
                b_ = (s0 * sxy - s1 * sy) / den
                a_r = (sy - b_ * s1) / s0  # the line at x = 0, relative to the raw stamp
            a[rest] = np.where(s0 >= MIN_FIT, a_r, np.nan)
        use = np.isfinite(a) & (np.abs(a) <= 0.45 * self.dt)  # NaN: fewer than MIN_FIT samples
        out = np.where(use, t + np.where(use, a, 0.0), t)
        if not (out[0] > self._last_out and (np.diff(out) > 0).all()):
            out = t.copy()  # would not keep the order: the raw stamps
            use[:] = False
        self.n_moved += int(use.sum())
        self._last_out = float(out[-1])
        self._j, self._t, self._seg = jj[-keep:].copy(), tt[-keep:].copy(), ss[-keep:].copy()
        return out
