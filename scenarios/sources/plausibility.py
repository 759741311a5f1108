"""Trust no log: physical plausibility of the channels between the reader and the estimators.

A log can lie in ways its format cannot show: a channel labelled in one unit and logged in
another (mm as m, km/h as m/s, g as m/s^2, ms as s), a single glitch sample of 1e6 m/s, a
"not available" code (0xFFFF) used as a value, a dead sensor that repeats one value, a
sensor that saturates.  :class:`PlausibilityChecker` looks at every canonical channel of
the chunks a :class:`~roadclass.scenarios.sources.reader.LogReader` delivers (SI units,
common time base) and, for every channel, either

- **accepts** it (nothing said),
- **repairs** a short bad stretch (at most ``repair_s``, bounded by valid samples on both
  sides) by linear interpolation, with a named reason: ``glitch`` (a sample far from
  the median of its neighbours), ``not_available`` (a raw "not available" code),
  ``out_of_range`` (outside the physical range below) -- severity ``info``,
- **marks** a longer bad stretch invalid (NaN, so the estimators leave those buffers
  unclassified with their reason and the distance is bridged from the valid speed),
  also ``stuck`` runs of a dead sensor -- severity ``warning``,
- or **refuses** the log with a one-line :class:`ValueError` that names the channel,
  the evidence and the likely fix (``defl_front: RMS 41 m, more than the 0.3 m travel:
  is it in mm?``).

Each finding is a :class:`~roadclass.scenarios.sources.base.LogProblem` with a severity.

Entry point
-----------
::

    checker = PlausibilityChecker(fs=info.fs, info=reader.info)
    for chunk in reader:
        feed(checker.check(chunk))      # the checked chunk (a few samples may be held back)
    feed(checker.finish())              # the held-back rest; raises for a log refused at the end
    problems = checker.problems         # tuple of LogProblem

:meth:`PlausibilityChecker.check` holds back at most ``max(stuck_s, repair_s)`` plus two
samples (the decision on a stretch needs its end), so the memory is that of a chunk and
the result does not depend on the chunk lengths (deterministic; the tests check it).
Rate and time-stamp resolution requirements of the estimators: :func:`check_rate`.

Limits
------
Each canonical channel has a physical range (a sample outside it is wrong), a largest
plausible change over two samples (a sample further than that from the median of the
five around it is a glitch) and the units it is often confused with (for the hint):

============  ===================  ==================  ======================================================
channel       range                glitch threshold    source / reasoning
============  ===================  ==================  ======================================================
speed         -120 .. 120 m/s      max(1 m/s,          Fastest motorcycle ever homologated or raced on a road
                                   5 g * 2/fs)         course is below 400 km/h (111 m/s; road bikes are
                                                       limited to 299 km/h = 83 m/s by the manufacturers'
                                                       agreement); 120 m/s = 432 km/h.  Negative values are
                                                       left to the pipeline ("negative speed").  Tyre-road
                                                       friction bounds the vehicle's dv/dt to about 1.2 g
                                                       (mu <= 1.2 for road tyres); a wheel-speed sensor sees
                                                       more under ABS cycles, hence 5 g.
defl_front,   -travel .. travel    max(0.2 m,          Suspension travel of motorcycles: 120 mm (sport) to
defl_rear     (travel = 0.30 m     10 m/s * 2/fs)      300 mm (enduro, motocross; the longest production
              by default)                              travel is about 310 mm).  A deflection about the static
                                                       position (the paper's Eq. 27-28) or from one end both
                                                       lie in +-travel.  Damper speeds stay below 10 m/s (the
                                                       linear model on class H at 5 m/s reaches 8 m/s).
roll          -1.2 .. 1.2 rad      max(0.1 rad,        Largest lean angles measured in racing are about 64-68
                                   5 rad/s * 2/fs)     deg (1.12-1.19 rad); a road tyre with mu ~ 1.1 allows
                                                       atan(mu) = 48 deg.  Roll rates of quick direction
                                                       changes stay below about 3 rad/s.
slope         -0.6 .. 0.6 rad      max(0.05 rad,       The steepest public roads have gradients of about 35 %
                                   1 rad/s * 2/fs)     (19 deg, 0.34 rad); 0.6 rad (34 deg) covers off-road
                                                       climbs.  A road's slope changes over metres, not
                                                       samples.
accel_x,      -16 g .. 16 g        none (vibration)    The largest range of the MEMS accelerometers used in
acc_body      (157 m/s^2)                              vehicle IMUs is +-16 g; a value beyond it cannot have
                                                       been measured.
pitch_rate    -35 .. 35 rad/s      none (vibration)    The largest range of MEMS gyroscopes is +-2000 deg/s
                                                       (34.9 rad/s).
time          see the reader       --                  |t| <= 1e10 s, native rate <= 25 kHz, clock jumps
                                                       (:mod:`~roadclass.scenarios.sources.resample`).
============  ===================  ==================  ======================================================

"Not available" codes: a sample whose value in the log's unit (SI value / the channel's
scale) is 0xFF, 0xFE, 0x7F, 0xFFFF, 0xFFFE, 0x7FFF, 0x8000 (-32768), 0xFFFFFFFF,
0x7FFFFFFF or -2^31, times 10^-k for k = 0..4 (a CAN signal's raw value with the usual
decimal factors), is such a code when it is also out of range or a glitch (a code that
is a plausible value cannot be told from one).

Units that lie
--------------
From the first ``prime_s`` (30 s) of valid samples while riding (speed above
``v_moving``) of each channel: more than 5 % of them out of range refuses the log, with
the unit that would bring them into range as the hint (defl: mm, cm; speed: km/h, mph;
angles: deg; accelerations: g).  A median speed below -1 m/s refuses it as an inverted
sign.  Cross-check (physics): on a road of slope alpha, a_x = dv/dt + g sin(alpha)
(accel_x includes gravity).  From 1 s block means, least squares of
a_x = (1/r) dv/dt + beta g sin(alpha) (beta fitted when the slope is logged: a unit error
of accel_x scales both terms, one of speed or time only the first; else beta = 0) over
the first 30 blocks with |dv/dt| > 0.3 or |a_x - g sin alpha| > 0.5 m/s^2 at v > 3 m/s
gives r about 1 for an honest log (and beta about 1; a beta outside 0.5-1.5 is a
``cross_check`` warning on the slope: -1 is an inverted sign); 3.6
means km/h labelled m/s, 1/3.6 m/s labelled km/h, 2.24 mph labelled m/s, 9.81 accel_x
in g labelled m/s^2, 1/9.81 the reverse, 1/1000 a time in ms labelled s: each refuses
the log; other ratios outside 0.6-1.6 are a ``cross_check`` warning.  A distance
channel of the log (name with ``odo`` or ``dist``, length unit) or a second speed (a
non-canonical speed channel, e.g. GPS) is compared with the distance from ``speed`` at
the end the same way.  At the end, more than 5 % of a channel's samples out of range
refuses the log with the same hint.  Roll that never exceeds 0.02 rad over more than 2 km of riding
is a ``unit_suspect`` warning (rad labelled deg?).  A speed without a single valid sample
refuses the log (no distance can be counted); another channel without one is a
``no_valid`` warning.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from roadclass.models.constants import G_N
from roadclass.scenarios.sources.base import LogInfo, LogProblem

__all__ = [
    "ChannelLimit",
    "LIMITS",
    "NA_CODES",
    "UNIT_RATIOS",
    "PlausibilityChecker",
    "RateCheck",
    "check_rate",
]


@dataclass(frozen=True)
class ChannelLimit:
    """The plausible values of one canonical channel (see the module's table).

    Attributes
    ----------
    lo, hi : float
        Physical range [SI]; None for defl (from ``travel_m``).
    glitch_rate : float or None
        Largest plausible rate of change [SI/s]; the glitch threshold over two
        samples is ``max(glitch_floor, glitch_rate * 2 / fs)``.  None: no glitch check.
    glitch_floor : float
        Smallest glitch threshold [SI].
    stuck : bool
        Whether an exactly repeated value for ``stuck_s`` while riding means a dead
        sensor (vibration channels only).
    confusions : tuple of (str, float)
        Units the channel is often logged in by mistake: (how the hint says it,
        factor that brings the values to SI).
    unit : str
        SI unit, for messages.
    typical : float
        A typical 90th percentile of |x| while riding [SI]: among the confused units
        that bring a log into range, the hint names the one that brings it closest to
        this (mm and cm both bring a deflection in mm into range; mm makes it typical).
    """

    lo: float | None
    hi: float | None
    glitch_rate: float | None
    glitch_floor: float
    stuck: bool
    confusions: tuple[tuple[str, float], ...]
    unit: str
    typical: float = 1.0


#: Limits of the canonical channels (the module's table).
LIMITS: dict[str, ChannelLimit] = {
    "speed": ChannelLimit(-120.0, 120.0, 5 * G_N, 1.0, False,
                          (("km/h labelled m/s", 1 / 3.6), ("mph labelled m/s", 0.44704)), "m/s", 30.0),
    "defl_front": ChannelLimit(None, None, 10.0, 0.2, True, (("mm", 1e-3), ("cm", 1e-2)), "m", 0.01),
    "defl_rear": ChannelLimit(None, None, 10.0, 0.2, True, (("mm", 1e-3), ("cm", 1e-2)), "m", 0.01),
    "roll": ChannelLimit(-1.2, 1.2, 5.0, 0.1, False, (("deg labelled rad", math.pi / 180),), "rad", 0.4),
    "slope": ChannelLimit(-0.6, 0.6, 1.0, 0.05, False,
                          (("deg labelled rad", math.pi / 180), ("% labelled rad", 0.01)), "rad", 0.06),
    "accel_x": ChannelLimit(-16 * G_N, 16 * G_N, None, 0.0, False, (("m/s^2 labelled g", 1 / G_N),), "m/s^2", 2.0),
    "acc_body": ChannelLimit(-16 * G_N, 16 * G_N, None, 0.0, True, (("m/s^2 labelled g", 1 / G_N),), "m/s^2",
                             3.0),
    "pitch_rate": ChannelLimit(-35.0, 35.0, None, 0.0, True, (("deg/s labelled rad/s", math.pi / 180),), "rad/s",
                               0.5),
}

#: Raw "not available" codes of CAN signals (unsigned and signed 8, 16, 32 bit).
NA_CODES: tuple[int, ...] = (0xFF, 0xFE, 0x7F, 0xFFFF, 0xFFFE, 0x7FFF, -0x8000, 0xFFFFFFFF, 0x7FFFFFFF, -0x80000000)
_NA_VALUES = np.array(sorted({c * 10.0 ** -k for c in NA_CODES for k in range(5)}))

#: Ratios r = (dv/dt) / (a_x - g sin alpha) that mean a unit mix-up: (low, high, message).
UNIT_RATIOS: tuple[tuple[float, float, str], ...] = (
    (2.9, 4.5, "speed: dv/dt is {r:.2f} x what accel_x says (median speed {v:.3g} m/s): is it km/h labelled m/s?"),
    (0.2, 0.36, "speed: dv/dt is {r:.2f} x what accel_x says (median speed {v:.3g} m/s): is it m/s labelled km/h?"),
    (1.8, 2.7, "speed: dv/dt is {r:.2f} x what accel_x says (median speed {v:.3g} m/s): is it mph labelled m/s?"),
    (7.0, 14.0, "accel_x: {inv:.3g} x the dv/dt of speed: is it in g labelled m/s^2?"),
    (0.07, 0.14, "accel_x: {inv:.3g} x the dv/dt of speed: is it in m/s^2 labelled g?"),
    (5e-4, 2e-3, "time: the speed changes {r:.2g} x as fast as accel_x says: is the time in ms labelled s?"),
)
#: Ratios (dv/dt) / a accepted without a word.
RATIO_OK = (0.6, 1.6)


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the runs of True in ``mask``."""
    if not mask.size:
        return np.empty(0, int), np.empty(0, int)
    d = np.diff(np.concatenate(([0], mask.view(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def _glitches(pad: np.ndarray, x: np.ndarray, fin: np.ndarray, thr: float) -> np.ndarray:
    """Which samples of ``x`` lie further than ``thr`` from the median of the finite
    samples of the five around them (``pad``: ``x`` with two samples of context, or NaN,
    on each side; at least three finite ones needed).

    The median is sorted out only where a sample can be a glitch: one further than
    ``thr`` from the median has, among its (at least two) finite neighbours, at most
    one within ``thr`` (the median lies between two order statistics that are both
    further), so a sample whose two next neighbours are finite and within ``thr`` is
    none.  That holds for the floating-point differences too (rounding is monotonic;
    the midpoint of two floats lies between them), as long as no value is infinite
    or near overflow: then every sample is sorted out, as before.
    """
    n = x.size
    with np.errstate(invalid="ignore", over="ignore"):
        if np.fmax.reduce(np.abs(pad)) >= 1e300:  # an inf, or a value near overflow (fmax skips NaN)
            rows = np.arange(n)
        else:
            d = np.diff(pad)  # pad[i+1] - pad[i]
            near = np.abs(d, out=d) <= thr  # False next to a NaN
            # x[i] = pad[i + 2]: its left neighbour's difference is near[i + 1], its right one near[i + 2]
            cand = np.logical_and(near[1:n + 1], near[2:n + 2])
            np.logical_not(cand, out=cand)
            rows = np.flatnonzero(np.logical_and(cand, fin, out=cand))
        glitch = np.zeros(n, bool)
        if not rows.size:
            return glitch
        w = pad[rows[:, None] + np.arange(5)]  # the windows pad[i:i + 5] around x[i] = pad[i + 2]
        # the median of the finite samples of each window (NaN count differs per row)
        srt = np.sort(w, axis=1)  # NaN last
        cnt = np.isfinite(w).sum(axis=1)
        lo_i = np.clip((cnt - 1) // 2, 0, 4)
        hi_i = np.clip(cnt // 2, 0, 4)
        k = np.arange(rows.size)
        med = 0.5 * (srt[k, lo_i] + srt[k, hi_i])
        glitch[rows] = fin[rows] & (cnt >= 3) & (np.abs(x[rows] - med) > thr)
    return glitch


class _Count:
    """Samples of one kind found in one channel: count and first time."""

    __slots__ = ("n", "t")

    def __init__(self):
        self.n, self.t = 0, None

    def add(self, n: int, t: float) -> None:
        if n:
            self.n += n
            if self.t is None:
                self.t = t


class PlausibilityChecker:
    """Checks, repairs or refuses the canonical channels of a log, chunk by chunk.

    Parameters
    ----------
    fs : float
        Rate of the common time base [Hz].
    info : LogInfo, optional
        The reader's info: the channels' scales (for the "not available" codes) and
        the other channels for the cross-checks.  Without it, scales are 1.
    travel_m : float
        Suspension travel of the vehicle [m] (default 0.30 m: the longest production
        travel; pass the vehicle's own for a tighter check).
    prime_s : float
        Riding time of valid samples per channel on which the unit checks decide [s].
    repair_s : float
        Longest bad stretch that is repaired by interpolation [s] (default 0.1 s, the
        reader's ``max_gap_s`` for dropped frames).
    stuck_s : float
        An exactly repeated value of a vibration channel for this long while riding is
        a dead sensor [s].
    v_moving : float
        Speed above which the vehicle counts as riding [m/s].

    Raises
    ------
    ValueError
        For a bad parameter; from :meth:`check` and :meth:`finish`, a refused log.
    TypeError
        For an unknown keyword.
    """

    def __init__(self, fs: float = 100.0, *, info: LogInfo | None = None, travel_m: float = 0.30,
                 prime_s: float = 30.0, repair_s: float = 0.1, stuck_s: float = 2.0, v_moving: float = 1.0):
        for name, v in (("fs", fs), ("travel_m", travel_m), ("prime_s", prime_s), ("repair_s", repair_s),
                        ("stuck_s", stuck_s), ("v_moving", v_moving)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"PlausibilityChecker: {name} must be a finite number > 0, got {v!r}")
        if not 0.01 <= travel_m <= 1.0:
            raise ValueError(f"PlausibilityChecker: travel_m must be in 0.01..1 m, got {travel_m!r}")
        self.fs, self.travel_m = float(fs), float(travel_m)
        self.info = info
        self.repair_n = max(1, int(round(repair_s * fs)))
        self.stuck_n = max(3, int(round(stuck_s * fs)))
        self.prime_n = max(10, int(round(prime_s * fs)))
        self.v_moving = float(v_moving)
        self.hold_n = max(self.repair_n, self.stuck_n) + 4
        self.scale = {c.name: c.scale for c in info.channels} if info is not None else {}
        self._held: dict[str, np.ndarray] | None = None
        self._ctx: dict[str, np.ndarray] = {}  # the last two emitted raw samples per channel
        self._last_out: dict[str, float] = {}  # the last emitted checked sample per channel
        self._last_t = math.nan  # its time [s]
        self._long_bad: dict[str, bool] = {}  # the emitted part ended inside a long bad stretch
        self._run: dict[str, tuple[float, int]] = {}  # (value, length) of the repeated run at the end
        self._counts: dict[tuple[str, str, str], _Count] = {}
        self._prime: dict[str, list] = {}
        self._primed: set[str] = set()
        self._ext: dict[str, list] = {}  # [max, n at max, min, n at min, n valid]
        self._roll_max = 0.0
        self._n_seen: dict[str, int] = {}
        self._n_valid: dict[str, int] = {}
        self._dist = 0.0  # distance from speed while riding [m]
        self._reg = _RatioBlocks(self.fs)
        self._other = _OtherDistance(info)
        self._problems_extra: list[LogProblem] = []
        self._finished = False
        self._n_in = self._n_out = 0

    # -- public
    def check(self, chunk: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Check one chunk of the reader; return the checked samples.

        Parameters
        ----------
        chunk : mapping of str to numpy.ndarray
            ``time`` and the channels, SI units, one length (a reader's chunk).

        Returns
        -------
        dict of str to numpy.ndarray
            The same keys: the samples decided so far (the chunk's start, after the
            samples held back from the chunk before), repaired or set to NaN; the
            canonical channels as float copies, the others unchanged.

        Raises
        ------
        ValueError
            When the log is refused (one line: channel, evidence, likely fix).
        """
        if self._finished:
            raise ValueError("PlausibilityChecker: check() after finish()")
        if "time" not in chunk:
            raise ValueError("PlausibilityChecker: a chunk needs 'time'")
        n = np.asarray(chunk["time"]).size
        for k, v in chunk.items():
            if np.asarray(v).shape != (n,):
                raise ValueError(f"PlausibilityChecker: {k} has shape {np.asarray(v).shape}, time has ({n},)")
        self._n_in += n
        if self._held is None:
            buf = {k: np.array(v, dtype=float) if k in LIMITS else np.asarray(v) for k, v in chunk.items()}
        else:
            if set(chunk) != set(self._held):
                raise ValueError("PlausibilityChecker: every chunk needs the same channels")
            buf = {k: np.concatenate((self._held[k], np.asarray(v, dtype=self._held[k].dtype)))
                   for k, v in chunk.items()}
        return self._process(buf, final=False)

    def finish(self) -> dict[str, np.ndarray]:
        """Check the samples held back and run the end-of-log checks.

        Returns
        -------
        dict of str to numpy.ndarray
            The rest of the samples (possibly none), as :meth:`check` returns them.

        Raises
        ------
        ValueError
            When the log is refused (a check that needed the whole log).
        """
        if self._finished:
            raise ValueError("PlausibilityChecker: finish() called twice")
        out = self._process(self._held, final=True) if self._held is not None else {}
        self._finished = True
        for name in list(self._prime):
            self._decide_units(name)
        self._reg.finish_check(self._problems_extra)
        self._other.finish_check(self._dist, self._problems_extra)
        self._finish_checks()
        return out

    @property
    def problems(self) -> tuple[LogProblem, ...]:
        """What was found so far, one problem per kind, channel and action, sorted by
        channel and kind (final after :meth:`finish`)."""
        out = []
        for (name, kind, action), c in sorted(self._counts.items()):  # an order independent of the chunking
            if not c.n:
                continue
            out.append(self._message(name, kind, action, c))
        return tuple(out) + tuple(self._problems_extra)

    # -- internals
    def _limits(self, name: str) -> tuple[float, float, float | None]:
        lim = LIMITS[name]
        lo = -self.travel_m if lim.lo is None else lim.lo
        hi = self.travel_m if lim.hi is None else lim.hi
        thr = None if lim.glitch_rate is None else max(lim.glitch_floor, lim.glitch_rate * 2 / self.fs)
        return lo, hi, thr

    def _count(self, name, kind, action, n, t) -> None:
        self._counts.setdefault((name, kind, action), _Count()).add(int(n), float(t))

    def _message(self, name, kind, action, c: _Count) -> LogProblem:
        lo, hi, thr = self._limits(name) if name in LIMITS else (None, None, None)
        unit = LIMITS[name].unit if name in LIMITS else ""
        what = {
            "glitch": f"glitch samples (further than {thr:g} {unit} from the median of their neighbours)"
            if thr is not None else "glitch samples",
            "not_available": "'not available' codes (0xFFFF-type raw values)",
            "out_of_range": f"samples outside the physical range {lo:g}..{hi:g} {unit}",
            "stuck": f"samples of a sensor stuck at one value for >= {self.stuck_n / self.fs:g} s while riding",
        }[kind]
        if action == "repaired":
            msg = f"{name}: {c.n} {what} repaired by interpolation (stretches <= {self.repair_n / self.fs:g} s), " \
                  f"first at t = {c.t:.6g} s"
            sev = "info"
        else:
            msg = f"{name}: {c.n} {what} set invalid (NaN: those buffers unclassified), first at t = {c.t:.6g} s"
            sev = "warning"
        return LogProblem(kind, name, c.n, msg, sev)

    def _moving(self, buf) -> np.ndarray | None:
        v = buf.get("speed")
        if v is None:
            return None
        with np.errstate(invalid="ignore"):
            return np.abs(v) > self.v_moving

    def _process(self, buf: dict[str, np.ndarray], final: bool) -> dict[str, np.ndarray]:
        n = buf["time"].size
        moving = self._moving(buf)
        raw = {k: buf[k] for k in buf if k in LIMITS}  # float copies already (check); only read
        plan = {}
        e = n if final else max(0, n - 4)
        for name in raw:
            p = self._plan(name, raw[name], moving, final)
            plan[name] = p
            if not final:
                e = min(e, p["safe"])
        e = max(e, 0)
        t = buf["time"]
        out = {}
        for k in buf:
            out[k] = buf[k][:e]
        for name, p in plan.items():
            x = raw[name]
            y = x[:e].copy()
            bad_kind, stuck = p["kind"], p["stuck"]
            # stuck runs first: invalid
            st = stuck[:e]
            if st.any():
                self._count(name, "stuck", "invalid", int(st.sum()), t[np.argmax(st)])
                y[st] = np.nan
            bad = (bad_kind[:e] > 0) & ~st
            if bad.any():
                starts, ends = _runs(bad)
                for a, b in zip(starts, ends):
                    kinds = bad_kind[a:b]
                    kind = ("not_available" if (kinds == 2).any() else
                            "out_of_range" if (kinds == 3).any() else "glitch")
                    cont = a == 0 and self._long_bad.get(name, False)
                    left_ok = (np.isfinite(y[a - 1]) if a > 0 else
                               not cont and math.isfinite(self._last_out.get(name, math.nan)))
                    right_ok = b < n and np.isfinite(x[b]) and bad_kind[b] == 0 and not stuck[b]
                    if b - a <= self.repair_n and left_ok and right_ok and not cont:
                        x0 = y[a - 1] if a > 0 else self._last_out[name]
                        ta = t[a - 1] if a > 0 else self._last_t
                        y[a:b] = x0 + (x[b] - x0) * (t[a:b] - ta) / (t[b] - ta)
                        self._count(name, kind, "repaired", b - a, t[a])
                    else:
                        y[a:b] = np.nan
                        self._count(name, kind, "invalid", b - a, t[a])
                self._long_bad[name] = bool(bad[e - 1]) if e else self._long_bad.get(name, False)
            elif e:
                self._long_bad[name] = False
            out[name] = y
            # statistics on the emitted raw samples
            xe = x[:e]
            self._stats(name, xe, y, None if moving is None else moving[:e])
            if e:
                self._ctx[name] = np.concatenate((self._ctx.get(name, np.empty(0)), xe))[-2:]
                self._last_out[name] = float(y[-1])
                self._run[name] = p["run_end"](e)
        for name in list(self._prime):
            if len(self._prime[name]) and sum(a.size for a in self._prime[name]) >= self.prime_n:
                self._decide_units(name)
        if e:
            self._reg.add(out, t[:e])
            if "speed" in out:
                v = out["speed"]
                with np.errstate(invalid="ignore"):
                    ok = np.isfinite(v) & (v > self.v_moving)
                self._dist += float(v[ok].sum()) / self.fs
                self._other.add(buf, e, ok, self.fs)
        self._n_out += e
        if e:
            self._last_t = float(t[e - 1])
        self._held = None if final else {k: buf[k][e:] for k in buf}
        return out

    def _plan(self, name: str, x: np.ndarray, moving, final: bool) -> dict:
        """Classify the samples of one channel: 0 good, 1 glitch, 2 NA code, 3 out of range;
        the stuck runs; and how far the decisions are final (``safe``)."""
        n = x.size
        lo, hi, thr = self._limits(name)
        ctx = self._ctx.get(name, np.empty(0))
        fin = np.isfinite(x)
        with np.errstate(invalid="ignore"):
            out_r = fin & ((x < lo) | (x > hi))
        glitch = np.zeros(n, bool)
        if thr is not None and n:
            xx = np.concatenate((ctx, x))
            pad = np.concatenate((xx, np.full(2, np.nan)))
            if ctx.size < 2:
                pad = np.concatenate((np.full(2 - ctx.size, np.nan), pad))
            glitch = _glitches(pad, x, fin, thr)
        kind = np.zeros(n, np.int8)
        kind[glitch] = 1
        kind[out_r] = 3
        cand = glitch | out_r
        if cand.any():
            scale = self.scale.get(name, 1.0) or 1.0
            v = x[cand] / scale
            j = np.clip(np.searchsorted(_NA_VALUES, v), 1, _NA_VALUES.size - 1)
            near = np.minimum(np.abs(v - _NA_VALUES[j - 1]), np.abs(v - _NA_VALUES[j]))
            is_na = near <= 1e-9 * np.maximum(1.0, np.abs(v))
            idx = np.flatnonzero(cand)[is_na]
            kind[idx] = 2
        # stuck: exactly repeated values while riding
        stuck = np.zeros(n, bool)
        run_val, run_len = self._run.get(name, (math.nan, 0))
        lim = LIMITS[name]
        if lim.stuck and n:
            prev = np.concatenate(([run_val], x[:-1]))
            rep = fin & (x == prev)
            if moving is not None:
                rep &= moving
            rep_starts, rep_ends = _runs(rep)
            for a, b in zip(rep_starts, rep_ends):
                total = b - a + (run_len if a == 0 and run_len else 1)  # the first of the plateau too
                if total >= self.stuck_n:
                    stuck[max(a - 1, 0):b] = True
        # how far the decisions are final: a sample's class needs two samples after it,
        # a repair the good sample after the stretch, a repeated run its length
        safe = n
        if not final and n:
            safe = max(n - 4, 0)
            starts, ends = _runs(kind > 0)
            for a, b in zip(starts, ends):
                if b > safe and b - a <= self.repair_n and not (a == 0 and self._long_bad.get(name, False)):
                    safe = min(safe, a)  # may still be repaired: wait for its end
            if lim.stuck:  # the repeated runs found above (rep, rep_starts)
                if rep[-1]:
                    a = rep_starts[-1]
                    total = n - a + (run_len if a == 0 and run_len else 1)
                    if total < self.stuck_n:
                        safe = min(safe, max(a - 1, 0))

        def run_end(e, x=x, run_val=run_val, run_len=run_len):
            """(value, length) of the plateau of equal samples ending at sample e - 1."""
            if e == 0:
                return run_val, run_len
            v = x[e - 1]
            if not np.isfinite(v):
                return math.nan, 0
            rev = (x[:e] == v)[::-1]
            length = e if rev.all() else int(np.argmin(rev))
            if length == e and run_val == v:
                length += run_len
            return float(v), length

        return {"kind": kind, "stuck": stuck, "safe": safe, "run_end": run_end}

    def _stats(self, name: str, x: np.ndarray, y: np.ndarray, moving) -> None:
        """Statistics: the raw samples ``x`` for the unit checks, the checked ``y`` for the rest."""
        fy = np.isfinite(y)
        nv = int(np.count_nonzero(fy))
        self._n_seen[name] = self._n_seen.get(name, 0) + x.size
        self._n_valid[name] = self._n_valid.get(name, 0) + nv
        if name not in self._primed:
            fin = np.isfinite(x)
            sel = fin if (moving is None or name == "speed") else fin & moving
            if name == "speed":
                with np.errstate(invalid="ignore"):
                    sel = fin & (np.abs(x) > self.v_moving)
            lst = self._prime.setdefault(name, [])
            have = sum(a.size for a in lst)
            if have < self.prime_n:
                lst.append(x[sel][: self.prime_n - have].copy())
        xv = y if nv == y.size else y[fy]
        if xv.size:
            e = self._ext.setdefault(name, [-math.inf, 0, math.inf, 0, 0])
            mx, mn = float(xv.max()), float(xv.min())
            if mx > e[0]:
                e[0], e[1] = mx, 0
            if mn < e[2]:
                e[2], e[3] = mn, 0
            if mx == e[0]:  # (below the maximum so far, no sample is at it)
                e[1] += int(np.count_nonzero(xv == e[0]))
            if mn == e[2]:
                e[3] += int(np.count_nonzero(xv == e[2]))
            e[4] += xv.size
            if name == "roll":
                self._roll_max = max(self._roll_max, abs(mx), abs(mn))  # the largest |y|

    def _decide_units(self, name: str) -> None:
        """The unit checks of one channel on its first ``prime_s`` of riding (once)."""
        if name in self._primed:
            return
        lst = self._prime.pop(name, [])
        self._primed.add(name)
        x = np.concatenate(lst) if lst else np.empty(0)
        if x.size < 10:
            return
        lo, hi, _ = self._limits(name)
        lim = LIMITS[name]
        out = (x < lo) | (x > hi)
        frac = float(out.mean())
        med = float(np.median(x))
        if name == "speed" and med < -self.v_moving:
            raise ValueError(f"speed: median {med:.3g} m/s while riding: the sign looks inverted (a speed over "
                             f"ground is >= 0); negate the channel")
        if name == "speed" and med > 45.0:
            self._problems_extra.append(LogProblem(
                "unit_suspect", "speed", 0,
                f"speed: median {med:.3g} m/s ({3.6 * med:.0f} km/h) over the first {x.size / self.fs:g} s of riding: "
                f"is it km/h labelled m/s? (no accel_x or distance channel to cross-check)", "warning"))
        if frac <= 0.05:
            return
        if name.startswith("defl"):
            rms = float(np.sqrt(np.mean((x - med) ** 2)))
            evidence = f"RMS {rms:.3g} m, more than the {self.travel_m:g} m travel"
        else:
            evidence = (f"{100 * frac:.0f} % of the samples while riding outside {lo:g}..{hi:g} {lim.unit} "
                        f"(median {med:.3g} {lim.unit})")
        p90 = float(np.percentile(np.abs(x - med if name.startswith("defl") else x), 90))
        fits = [(abs(math.log(max(p90 * f, 1e-300) / lim.typical)), label) for label, f in lim.confusions
                if np.mean((x * f < lo) | (x * f > hi)) <= 0.01]
        hint = f"is it in {min(fits)[1]}?" if fits else "check the channel and its unit"
        raise ValueError(f"{name}: {evidence}: {hint}")

    def _finish_checks(self) -> None:
        for name in self._n_valid:
            if self._n_valid[name] or not self._n_seen.get(name):
                continue
            if name == "speed":
                raise ValueError("speed: no valid sample in the whole log (all NaN or invalid): no distance can be "
                                 "counted; check the channel and the channel map")
            self._problems_extra.append(LogProblem(
                "no_valid", name, 0, f"{name}: no valid sample in the whole log; the estimators that need it "
                                     f"cannot use it", "warning"))
        for name, (mx, _, mn, _, nv) in self._ext.items():
            n_out = sum(c.n for (nm, kind, _), c in self._counts.items() if nm == name and kind == "out_of_range")
            if nv < 100 or n_out <= 0.05 * nv:
                continue
            lo, hi, _ = self._limits(name)
            lim = LIMITS[name]
            big = max(abs(mx), abs(mn))
            fits = [(abs(math.log(max(big * f, 1e-300) / lim.typical)), label) for label, f in lim.confusions
                    if lo <= mn * f and mx * f <= hi]
            hint = f"is it in {min(fits)[1]}?" if fits else "check the channel and its unit"
            raise ValueError(f"{name}: {100 * n_out / nv:.0f} % of the samples outside {lo:g}..{hi:g} {lim.unit} "
                             f"(from {mn:.3g} to {mx:.3g}): {hint}")
        for name, (mx, nmx, mn, nmn, nv) in self._ext.items():
            if name not in ("defl_front", "defl_rear", "acc_body", "pitch_rate") or nv < 100 or mx <= mn:
                continue
            for level, cnt, side in ((mx, nmx, "maximum"), (mn, nmn, "minimum")):
                if cnt >= 10 and cnt / nv > 1e-3:
                    self._problems_extra.append(LogProblem(
                        "saturated", name, cnt,
                        f"{name}: {cnt} samples ({100 * cnt / nv:.2g} %) at exactly {level:.6g} "
                        f"{LIMITS[name].unit}, its {side}: the sensor saturates (clipped); the roughness of the "
                        f"stretches with clipping is underestimated", "warning"))
        if "roll" in self._ext and self._dist > 2000.0 and self._roll_max < 0.02:
            self._problems_extra.append(LogProblem(
                "unit_suspect", "roll", 0,
                f"roll: largest |roll| {self._roll_max:.3g} rad ({math.degrees(self._roll_max):.2g} deg) over "
                f"{self._dist / 1000:.3g} km of riding: no curve is ridden that upright; is it in rad labelled deg?",
                "warning"))


class _RatioBlocks:
    """The ratio r of dv/dt (from speed) to what accel_x says, on 1 s blocks of the time
    base counted from its first sample (independent of the chunking).

    Least squares of a_x = (1/r) dv/dt + beta g sin(alpha) over the blocks (beta fitted
    too when the slope is logged: a unit error of accel_x scales both terms, one of
    speed or time only the first; without a slope channel, beta = 0)."""

    #: Blocks used at most (the unit decision is taken after the first 30; the final
    #: ratio and the slope's factor use up to this many).
    MAX_BLOCKS = 1200

    def __init__(self, fs: float):
        self.fs = fs
        self.n = max(1, int(round(fs)))
        self.part: dict[str, list] = {}
        self.blocks = np.empty((0, 4))  # the last blocks not yet used: (t_start, mean v, mean a_x, mean g sin)
        self.S = np.zeros(5)  # sums dd, ds, ss, da, sa
        self.count = 0
        self.decided = False
        self.has_slope = None
        self.vs: list[float] = []
        self.r = math.nan

    def add(self, chunk: Mapping[str, np.ndarray], t: np.ndarray) -> None:
        if self.count >= self.MAX_BLOCKS or "speed" not in chunk or "accel_x" not in chunk:
            return
        if self.has_slope is None:
            self.has_slope = "slope" in chunk
        gs = G_N * np.sin(chunk["slope"]) if self.has_slope else np.zeros(t.size)
        for key, arr in (("t", t), ("v", chunk["speed"]), ("a", chunk["accel_x"]), ("g", gs)):
            self.part.setdefault(key, []).append(np.asarray(arr, dtype=float))
        cat = {k: np.concatenate(v) for k, v in self.part.items()}
        nb = cat["t"].size // self.n
        m = nb * self.n
        if nb:
            tb = cat["t"][:m].reshape(nb, self.n)
            span_ok = np.abs((tb[:, -1] - tb[:, 0]) - (self.n - 1) / self.fs) < 0.5 / self.fs
            means = [cat[k][:m].reshape(nb, self.n).mean(axis=1) for k in ("v", "a", "g")]
            new = np.column_stack([np.where(span_ok, tb[:, 0], math.nan)] + means)
            self.blocks = np.concatenate((self.blocks, new))
        self.part = {k: [v[m:]] for k, v in cat.items()}
        self._use()

    def _use(self) -> None:
        """Use every three consecutive blocks (the middle one's acceleration, the outer
        ones' speeds) that pass the selection, in order, up to :attr:`MAX_BLOCKS`; the
        sums are accumulated one block after the other (a cumulative sum), as a loop would."""
        b = self.blocks
        if b.shape[0] >= 3 and self.count < self.MAX_BLOCKS:
            (t0, v0), (t1, v1, a1, g1), (t2, v2) = b[:-2, :2].T, b[1:-1].T, b[2:, :2].T
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                ok = (np.isfinite(b[:-2, :2]).all(axis=1) & np.isfinite(b[1:-1]).all(axis=1)
                      & np.isfinite(b[2:, :2]).all(axis=1))
                ok &= ~(np.abs(t2 - t0 - 2 * self.n / self.fs) > 1 / self.fs) & ~(np.abs(v1) <= 3.0)
                dv = (v2 - v0) / (t2 - t0)
                ok &= ~((np.abs(dv) <= 0.3) & (np.abs(a1 - g1) <= 0.5))
            use = np.flatnonzero(ok)[: self.MAX_BLOCKS - self.count]
            if use.size:
                d, g, a = dv[use], g1[use], a1[use]
                rows = np.column_stack((d * d, d * g, g * g, d * a, g * a))
                sums = np.cumsum(np.vstack((self.S, rows)), axis=0)[1:]
                take = 30 - len(self.vs)
                if take > 0:
                    self.vs.extend(float(v) for v in v1[use[:take]])
                c0 = self.count
                if c0 < 30 <= c0 + use.size:  # the unit decision on the first 30 blocks used
                    self.S, self.count, self.decided = sums[30 - c0 - 1].copy(), 30, True
                    self._judge()
                self.S, self.count = sums[-1].copy(), c0 + int(use.size)
        if b.shape[0] > 2:
            self.blocks = b[-2:]

    def _ratio(self) -> float:
        dd, ds, ss, da, sa = self.S
        det = dd * ss - ds * ds
        self.beta = math.nan
        if self.has_slope and ss > 0.05 ** 2 * self.count and det > 1e-3 * dd * ss:
            inv_r = (da * ss - ds * sa) / det  # both terms fitted
            self.beta = (dd * sa - ds * da) / det
        else:  # the slope term too small (or absent) to fit: a = a_x - g sin(alpha)
            inv_r = (da - sa) / dd if dd > 0 else math.nan
        return 1.0 / inv_r if inv_r != 0 and math.isfinite(inv_r) else math.nan

    def _judge(self) -> None:
        r = self.r = self._ratio()
        if not math.isfinite(r):
            return
        v = float(np.median(self.vs)) if self.vs else math.nan
        for lo, hi, msg in UNIT_RATIOS:
            if lo <= r <= hi:
                raise ValueError(msg.format(r=r, inv=1 / r, v=v))

    def finish_check(self, problems: list) -> None:
        if self.count < 10:
            return
        self._judge()
        r, beta = self.r, getattr(self, "beta", math.nan)
        if math.isfinite(r) and RATIO_OK[0] <= r <= RATIO_OK[1] and math.isfinite(beta) and not 0.5 <= beta <= 1.5:
            hint = "is its sign inverted (downhill positive)?" if -1.5 <= beta <= -0.5 else "is its unit right?"
            problems.append(LogProblem(
                "cross_check", "slope", self.count,
                f"slope vs accel_x: g sin(slope) enters accel_x with the factor {beta:.3g} over {self.count} s of "
                f"acceleration, expected about 1 (a_x = dv/dt + g sin(slope)): {hint}", "warning"))
        if math.isfinite(r) and not RATIO_OK[0] <= r <= RATIO_OK[1]:
            # the ratio cannot tell which of the two is wrong: both are named
            for channel in ("speed", "accel_x"):
                problems.append(LogProblem(
                    "cross_check", channel, self.count,
                    f"speed vs accel_x: dv/dt = {r:.3g} x what accel_x says (a_x - g sin(slope)) over {self.count} s "
                    f"of acceleration, expected about 1: a unit, sign or scale of speed or accel_x is wrong",
                    "warning"))


class _OtherDistance:
    """The distance from ``speed`` against a distance channel (odometer) or a second
    speed channel (GPS) of the log, where present."""

    def __init__(self, info: LogInfo | None):
        self.odo = self.gps = None
        if info is not None:
            for c in info.channels:
                if c.canonical or not c.converted:
                    continue
                low = c.name.lower()
                if self.odo is None and c.si_unit == "m" and ("odo" in low or "dist" in low):
                    self.odo = c.name
                elif self.gps is None and c.si_unit == "m/s":
                    self.gps = c.name
        self.d_speed = self.d_odo = self.d_gps_speed = self.d_gps = 0.0
        self.last_odo = math.nan

    def add(self, buf, e: int, ok: np.ndarray, fs: float) -> None:
        v = buf["speed"][:e]
        if self.odo is not None:
            o = np.asarray(buf[self.odo][:e], dtype=float)
            prev = np.concatenate(([self.last_odo], o[:-1]))
            d = o - prev
            both = ok & np.isfinite(d) & (d >= 0) & (d < 200.0 / fs)  # an odometer reset is not distance
            self.d_odo += float(d[both].sum())
            self.d_speed += float(v[both].sum()) / fs
            if e:
                self.last_odo = float(o[-1])
        if self.gps is not None:
            g = np.asarray(buf[self.gps][:e], dtype=float)
            both = ok & np.isfinite(g)
            self.d_gps += float(g[both].sum()) / fs
            self.d_gps_speed += float(v[both].sum()) / fs

    def finish_check(self, dist: float, problems: list) -> None:
        for other, d_other, d_v in ((self.odo, self.d_odo, self.d_speed), (self.gps, self.d_gps, self.d_gps_speed)):
            if other is None or d_other < 500.0 or d_v <= 0:
                continue
            r = d_v / d_other
            if 2.9 <= r <= 4.5:
                raise ValueError(f"speed: {d_v / 1000:.3g} km from speed but {d_other / 1000:.3g} km from {other} "
                                 f"({r:.2f} x): is it km/h labelled m/s?")
            if 0.2 <= r <= 0.36:
                raise ValueError(f"speed: {d_v / 1000:.3g} km from speed but {d_other / 1000:.3g} km from {other} "
                                 f"({r:.2f} x): is it m/s labelled km/h?")
            if not 0.9 <= r <= 1.1:
                problems.append(LogProblem(
                    "cross_check", "speed", 0,
                    f"speed: {d_v / 1000:.4g} km from speed but {d_other / 1000:.4g} km from {other} ({r:.3g} x): "
                    f"the distances disagree by more than 10 %", "warning"))


@dataclass(frozen=True)
class RateCheck:
    """Whether a log's channels are fast and fine enough for an estimator.

    Attributes
    ----------
    ok : bool
        True if every channel meets the requirement.
    reason : str
        Empty if ok, else one line (the first problem's message).
    problems : tuple of LogProblem
        ``rate_too_low`` / ``resolution_too_coarse`` per channel that fails.
    """

    ok: bool
    reason: str
    problems: tuple[LogProblem, ...]

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {"ok": self.ok, "reason": self.reason, "problems": [p.to_dict() for p in self.problems]}


def check_rate(info: LogInfo, channels: Sequence[str], min_rate_hz: float, *, estimator: str = "estimator",
               tolerance: float = 0.95, max_duplicate_share: float = 0.5) -> RateCheck:
    """Check that the channels an estimator needs are logged fast and fine enough.

    The requirement comes from the estimator (the profile estimator needs 100 Hz spectra
    up to its band limits; curves and hilliness are fine at a few Hz): the pipeline
    passes it, this module does not know the estimators.

    Parameters
    ----------
    info : LogInfo
        The reader's info (native rates are known once the reader is open; the
        duplicate counts grow while it reads -- call it again on the final info).
    channels : sequence of str
        The channels the estimator uses (absent ones are skipped: :func:`require`
        reports those).
    min_rate_hz : float
        Native rate the estimator needs [Hz].
    estimator : str
        Its name, for the messages.
    tolerance : float
        A native rate of at least ``tolerance * min_rate_hz`` passes (jitter of the
        median sample interval) [-].
    max_duplicate_share : float
        A channel whose share of samples dropped for a repeated time stamp exceeds
        this has time stamps too coarse for its rate [-].

    Returns
    -------
    RateCheck
    """
    if isinstance(min_rate_hz, bool) or not isinstance(min_rate_hz, (int, float)) or not (
            math.isfinite(min_rate_hz) and min_rate_hz > 0):
        raise ValueError(f"check_rate: min_rate_hz must be a finite number > 0, got {min_rate_hz!r}")
    probs = []
    have = {c.name: c for c in info.channels}
    for name in channels:
        c = have.get(name)
        if c is None:
            continue
        total = c.n_samples + c.n_duplicate
        share = c.n_duplicate / total if total else 0.0
        if share > max_duplicate_share:
            eff = (c.rate_hz or 0.0)
            probs.append(LogProblem(
                "resolution_too_coarse", name, c.n_duplicate,
                f"{name}: {100 * share:.0f} % of its samples share a time stamp with the one before (time stamps too "
                f"coarse); {eff:.3g} Hz remain, {estimator} needs {min_rate_hz:g} Hz: {estimator} not run",
                "warning"))
        elif c.rate_hz is not None and c.rate_hz < tolerance * min_rate_hz:
            probs.append(LogProblem(
                "rate_too_low", name, 0,
                f"{name}: logged at {c.rate_hz:.3g} Hz, {estimator} needs {min_rate_hz:g} Hz: {estimator} not run",
                "warning"))
    return RateCheck(not probs, probs[0].message if probs else "", tuple(probs))
