"""The usage-profile pipeline: a log in, a :class:`~roadclass.scenarios.usage.profile.UsageProfile` out.

:func:`analyze_log` reads the log chunk by chunk (``roadclass.scenarios.sources``),
plans by walking the estimator registry (``roadclass.estimators.registry``: every
estimator whose channels the log has runs, each reported with why it ran or not),
feeds the estimators the chunks (joined to ``FEED_S`` of log at a time), keeps the
odometer, and assembles the usage profile
from what each registry entry contributes.  ``roadclass analyze`` is its command
(``roadclass.scenarios.cli.analyze``).

The profile estimator uses every sensor channel of the log it can (deflections,
IMU ``acc_body`` / ``pitch_rate``, or both); the hilliness estimator takes the
``slope`` channel when there is one and the slope Kalman filter on ``accel_x``
otherwise (``slope_source`` forces one; an error if impossible).

Distance, nothing lost
----------------------
The odometer integrates the logged speed, sample k standing for [t_k, t_k + 1/fs)
(left rectangles, so a buffer's distance is the profile estimator's v_bar * Delta t
exactly).  Negative speed counts as 0.  Where the speed is missing (a long time gap
or NaN run, which the log reader leaves NaN) the distance is bridged with the mean of
the last valid speed before and the first one after (held at the end of a log) and
reported as ``bridged_distance_m``.  Every buffer's distance goes to its class or to
``unclassified`` with the estimator's reason, so ``road_class_distance_m`` adds up to
``distance_m``.  Curves and hilliness skip the missing stretches (they cannot be
measured); ``elevation_gain_m.measured_distance_m`` says how much was measured.


Bad input (the table of the README)
-----------------------------------
Every case is a test in ``tests/scenarios/usage/test_analyze.py``.  An error is exit code 2
and one line ``roadclass: error: <message>`` on stderr, before any output is written;
a problem inside an otherwise valid log becomes an unclassified stretch with its
reason, and the distances still add up (classes + unclassified = ``distance_m``).

| case | behaviour | test |
|---|---|---|
| empty file | error: empty file | ``test_bad_input_error[empty]`` |
| header only | error: header but no data rows | ``test_bad_input_error[header_only]`` |
| required channel missing (speed) | error naming it and listing the channels the log has | ``test_bad_input_error[no_speed]`` |
| no channel for any estimator | error listing what each estimator needs and what the log has | ``test_bad_input_error[no_estimator]`` |
| channels of one estimator missing | that estimator reported as not run, with the reason; its distance unclassified with that reason | ``test_estimator_not_run`` |
| unknown unit | error naming the column and unit, listing the known units | ``test_bad_input_error[unknown_unit]`` |
| non-numeric cell | error with line, column and cell | ``test_bad_input_error[non_numeric]`` |
| time going backwards (non-monotonic) | error with the line and both times | ``test_bad_input_error[backwards]`` |
| duplicated time stamps | first sample kept, later ones dropped; listed in ``source.problems``; classes unchanged | ``test_bad_input_stretch[duplicates]`` |
| a few dropped CAN frames (gap <= 0.1 s) | interpolated by the log reader (``gap_bridged`` in ``source.problems``); still classified | ``test_bad_input_stretch[gap_tiny]`` |
| time gap shorter than a buffer (0.5 s of dropped frames) | unclassified "non-finite samples" over the buffers touching it; the distance over the gap bridged (``bridged_distance_m``) | ``test_bad_input_stretch[gap_short]`` |
| time gap longer than a buffer (20 s) | as above, over the whole gap | ``test_bad_input_stretch[gap_long]`` |
| NaN run (5 s in defl_front) | unclassified "non-finite samples"; distance from the valid speed | ``test_bad_input_stretch[nan_run]`` |
| negative speed (10 s) | unclassified "negative speed"; counted as 0 m | ``test_bad_input_stretch[negative_speed]`` |
| standstill for minutes (3 min) | unclassified "speed below v_min", about 0 m | ``test_bad_input_stretch[standstill]`` |
| roll apparently in degrees (labelled rad) | error: roll exceeds pi/2, suggests ``[deg]`` | ``test_bad_input_error[roll_degrees]`` |
| roll spike beyond 90 deg (0.2 s) | those samples invalid (a note), curves skip them; classes unchanged | ``test_bad_input_stretch[roll_spike]`` |
| truncated MF4 | error naming the file | ``test_bad_input_error[mf4_truncated]`` |
| corrupt MF4 | error naming the file | ``test_bad_input_error[mf4_corrupt]`` |
| vehicle TOML with an unknown key | error naming the file, the key and the valid keys | ``test_bad_input_error[vehicle_unknown_key]`` |
| vehicle TOML with a non-physical value | error naming the file, the parameter and the value | ``test_bad_input_error[vehicle_negative]`` |
| output folder that cannot be written | error before the log is read | ``test_bad_input_error[out_not_writable]`` |
| truth file of the wrong kind | error naming the file | ``test_truth_file_errors`` |
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from roadclass.estimators.profile import VARIANTS
from roadclass.estimators.registry import REGISTRY, Context, EstimatorSpec
from roadclass.models.channels import CHANNELS
from roadclass.models.checks import positive
from roadclass.models.vehicle import VehicleParams
from roadclass.scenarios.progress import progress as _progress
from roadclass.scenarios.sources import PlausibilityChecker, check_rate, iter_log, require
from roadclass.scenarios.usage.profile import UsageProfile

__all__ = ["ESTIMATOR_KEYS", "vehicle_estimator_settings", "SLOPE_SOURCES", "RATE_NEEDS", "MAX_BUFFER_S", "FEED_S", "AnalyzeOptions", "Plan", "plan", "analyze_log",
           "load_vehicle"]

#: Native rate each estimator needs of its channels [Hz] (``sources.check_rate``): the
#: profile estimator takes 100 Hz spectra of its vibration channels up to the band
#: limits (the paper, Sec. 5.5: f = 100 Hz); curvature and slope change over seconds,
#: so curves and hilliness are fine at a few Hz.  The speed is not a vibration channel.
RATE_NEEDS: dict[str, tuple[tuple[str, ...], float]] = {
    "profile": (("defl_front", "defl_rear", "acc_body", "pitch_rate"), 100.0),
    "curves": (("speed", "roll"), 5.0),
    "hilliness": (("speed", "slope", "accel_x"), 5.0),
}
#: Longest buffer of the profile estimator [s] (a buffer is held in memory and
#: transformed whole: 1 h at 100 Hz is 360 000 samples).
MAX_BUFFER_S = 3600.0

#: The estimators are fed at least this much of the log at once [s] (the reader's chunks
#: are joined up to it): each estimator call has a fixed cost (the profile estimator's
#: noise fit is 40 vectorised updates per call, whatever the number of buffers), so
#: 60 s chunks spent about half the estimators' time on it; 10 min at 100 Hz and seven
#: channels is 3.4 MB.  Results do not depend on it (the estimators are chunk-invariant).
FEED_S = 600.0

#: Values of ``AnalyzeOptions.slope_source``.
SLOPE_SOURCES = ("auto", "channel", "kalman")


# ----------------------------------------------------------------------------- options
@dataclass(frozen=True)
class AnalyzeOptions:
    """Settings of an analysis.

    Attributes
    ----------
    variant : str
        Profile estimator variant (``estimators.profile.VARIANTS``) or ``"auto"``
        (default): ``"ml"`` when the log has a spring deflection sensor, ``"robust"``
        for an IMU alone -- the variants that held up best in the reality twin's
        all-effects world with ``hold`` (issue 9; README, "The reality twin").  In the
        linear world with white sensor noise and without ``hold``, ``"robust"`` is the
        one that tolerates the noise (``"ml"`` 95.9 % instead of 99.7 % at 0.1 mm).
    hold : bool
        The profile estimator's real-bike options (default True;
        ``estimators.registry.profile_params``): validity checks that leave lift-off,
        travel-limit, clipped, impulsive and fast-speed-change buffers unclassified
        with their reason and keep a lower bound ("at least F") from the deflections,
        the tyre's contact filter, the spectral line mask; the travel convention is
        told from the signals.  False: the paper's linear-world estimator.
    profile_sensors : str
        Which of the log's vibration channels the profile estimator uses: ``"auto"``
        (default) -- the spring deflections when the log has any, else the IMU
        (``acc_body``, ``pitch_rate``); ``"all"`` -- every one the log has.  In the
        reality twin's all-effects world (held-out seeds, calibrated) the deflections
        alone were right for 97.9 % of the classified buffers, deflections + IMU for
        91.1 % (``"ml"``; 97.0 % ``"robust"``): the IMU adds what is not the road
        (engine, gravity, friction).
    contact_length : float or None
        Tyre contact length for ``hold`` [m]; None (default): the vehicle's static
        contact length (``estimators.profile.tyre_contact_length``); ``roadclass
        calibrate`` fits an effective one (its TOML's ``[estimator]`` table).
    sensor_cutoff_hz : float or None
        -3 dB frequency of the travel sensors' anti-alias low-pass for ``hold`` [Hz]
        (``estimators.profile.ProfileParams.sensor_cutoff_hz``); None (default): none
        (0), or the vehicle TOML's from ``roadclass calibrate``.
    unilateral_tyre : bool or None
        The profile estimator's equivalent tyre of a tyre that cannot pull, for
        ``hold`` (``estimators.profile.ProfileParams.unilateral_tyre``); None
        (default): off (the paper's tyre), or the vehicle TOML's from ``roadclass
        calibrate`` (which switches it on where it fits the ride better).
    friction_front, friction_rear : float or None
        Seal friction of the front and rear suspension for ``hold`` [N]
        (``estimators.profile.ProfileParams.friction_front`` / ``friction_rear``);
        None (default): none (0), or the vehicle TOML's from ``roadclass calibrate``
        (which fits them).
    buffer_s : float
        Buffer length Delta t_buf [s] of the profile estimator.
    fs : float
        Rate of the common time base [Hz] (the estimators' rate).
    chunk_s : float
        Chunk length of the log reader [s] (memory only; results do not depend on it).
    timestamps : bool
        False leaves every time stamp out of the usage profile (``--no-timestamps``).
    slope_source : {"auto", "channel", "kalman"}
        Where the hilliness estimator's slope comes from (module notes).
    segment_length : float
        Standard distance of curviness and hilliness per km [m] (the paper: 1 km).
    """

    variant: str = "auto"
    hold: bool = True
    profile_sensors: str = "auto"
    contact_length: float | None = None
    sensor_cutoff_hz: float | None = None
    unilateral_tyre: bool | None = None
    friction_front: float | None = None
    friction_rear: float | None = None
    buffer_s: float = 1.0
    fs: float = 100.0
    chunk_s: float = 60.0
    timestamps: bool = True
    slope_source: str = "auto"
    segment_length: float = 1000.0

    def __post_init__(self):
        if self.variant != "auto" and self.variant not in VARIANTS:
            raise ValueError(f"AnalyzeOptions.variant: unknown {self.variant!r}; valid: auto, {', '.join(VARIANTS)}")
        if self.profile_sensors not in ("auto", "all"):
            raise ValueError(f"AnalyzeOptions.profile_sensors: must be 'auto' or 'all', got {self.profile_sensors!r}")
        if not isinstance(self.hold, bool):
            raise ValueError(f"AnalyzeOptions.hold: must be a bool, got {self.hold!r}")
        if self.contact_length is not None:
            positive("AnalyzeOptions.contact_length", self.contact_length, "m", allow_zero=True)
        if self.sensor_cutoff_hz is not None:
            positive("AnalyzeOptions.sensor_cutoff_hz", self.sensor_cutoff_hz, "Hz", allow_zero=True)
        for name in ("friction_front", "friction_rear"):
            if getattr(self, name) is not None:
                positive(f"AnalyzeOptions.{name}", getattr(self, name), "N", allow_zero=True)
        if self.unilateral_tyre is not None and not isinstance(self.unilateral_tyre, bool):
            raise ValueError(f"AnalyzeOptions.unilateral_tyre: must be a bool or None, got {self.unilateral_tyre!r}")
        if self.slope_source not in SLOPE_SOURCES:
            raise ValueError(f"AnalyzeOptions.slope_source: unknown {self.slope_source!r}; valid: "
                             f"{', '.join(SLOPE_SOURCES)}")
        for name, unit in (("buffer_s", "s"), ("fs", "Hz"), ("chunk_s", "s"), ("segment_length", "m")):
            positive(f"AnalyzeOptions.{name}", getattr(self, name), unit)
        if self.buffer_s > MAX_BUFFER_S:
            raise ValueError(f"AnalyzeOptions.buffer_s: at most {MAX_BUFFER_S:g} s (the buffer is held and "
                             f"transformed whole), got {self.buffer_s!r}")
        if not isinstance(self.timestamps, bool):
            raise ValueError(f"AnalyzeOptions.timestamps: must be a bool, got {self.timestamps!r}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def load_vehicle(path: str | os.PathLike | None) -> VehicleParams:
    """Vehicle parameters from a TOML file (``VehicleParams.from_toml``), Table 2
    without one; errors name the file."""
    if path is None:
        return VehicleParams()
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"vehicle: no such file {str(path)!r}")
    try:
        return VehicleParams.from_toml(p)
    except (ValueError, TypeError) as exc:  # ValueError includes tomllib.TOMLDecodeError
        raise ValueError(f"vehicle {p}: {' '.join(str(exc).split())}") from None


#: Keys of a vehicle TOML's ``[estimator]`` table (``roadclass calibrate`` writes them)
#: and their units: the fitted tyre contact length, the travel sensors' low-pass, the
#: seal friction; the tyre model is a switch (``bool``: true or false).
ESTIMATOR_KEYS: dict = {"contact_length": "m", "sensor_cutoff_hz": "Hz", "unilateral_tyre": bool,
                        "friction_front": "N", "friction_rear": "N"}


def vehicle_estimator_settings(path: str | os.PathLike | None) -> dict:
    """The profile estimator's fitted settings of a vehicle TOML written by ``roadclass
    calibrate`` (its ``[estimator]`` table: ``ESTIMATOR_KEYS``), an empty dict when the
    file has none (or there is no file); errors name the file."""
    if path is None:
        return {}
    import tomllib

    p = Path(path)
    try:
        est = tomllib.loads(p.read_text(encoding="utf-8")).get("estimator", {})
    except (OSError, ValueError) as exc:
        raise ValueError(f"vehicle {p}: {' '.join(str(exc).split())}") from None
    bad = sorted(set(est) - set(ESTIMATOR_KEYS))
    if bad:
        raise ValueError(f"vehicle {p}: [estimator] has unknown key(s) {', '.join(bad)}; valid: "
                         f"{', '.join(ESTIMATOR_KEYS)}")
    out = {}
    for k, v in est.items():
        if ESTIMATOR_KEYS[k] is bool:  # a switch, not a quantity
            if not isinstance(v, bool):
                raise ValueError(f"vehicle {p}: [estimator] {k}: must be true or false, got {v!r}")
            out[k] = v
        else:
            out[k] = positive(f"vehicle {p}: [estimator] {k}", v, ESTIMATOR_KEYS[k], allow_zero=True)
    return out


# ------------------------------------------------------------------------- planning
@dataclass(frozen=True)
class Plan:
    """Whether and how one registry entry runs on a log.

    Attributes
    ----------
    spec : EstimatorSpec
    ran : bool
    channels : tuple of str
        Log channels it reads (empty when it does not run).
    reason : str
        Why it runs (the channels and the way) or why not (what the log lacks).
    requirement : Requirement or None
        The way chosen.
    """

    spec: EstimatorSpec
    ran: bool
    channels: tuple
    reason: str
    requirement: object = None

    def to_dict(self) -> dict:
        return {"ran": self.ran, "reason": self.reason, "channels": list(self.channels)}


def _plan_one(spec: EstimatorSpec, have: set, opts) -> Plan:
    forced = getattr(opts, spec.option) if spec.option else "auto"
    reqs = spec.requirements
    if forced != "auto":
        reqs = [r for r in reqs if r.key == forced]
        if not reqs:
            raise ValueError(f"--{spec.option.replace('_', '-')} {forced}: not a way to feed {spec.name}; valid: "
                             f"auto, {', '.join(r.key for r in spec.requirements)}")
        if reqs[0].satisfied(have) is None:
            raise ValueError(f"--{spec.option.replace('_', '-')} {forced}: the log has no "
                             f"{' and no '.join(reqs[0].missing(have))} channel")
    for r in reqs:
        used = r.satisfied(have)
        if used is not None:
            return Plan(spec, True, used, " + ".join(used) + (f" ({r.label})" if r.label else ""), r)
    lacks = sorted({m for r in reqs for m in r.missing(have)})
    return Plan(spec, False, (), f"needs {spec.needs()}; the log has no {', no '.join(lacks)}")


def plan(names, options: AnalyzeOptions | None = None, registry: Mapping[str, EstimatorSpec] | None = None
         ) -> dict[str, Plan]:
    """Which estimators of the registry run on a log with the channels ``names``.

    Parameters
    ----------
    names : iterable of str
        Canonical channels of the log.
    options : AnalyzeOptions, optional
    registry : mapping, optional
        Estimator registry (default ``estimators.registry.REGISTRY``).

    Returns
    -------
    dict of str to Plan
        One plan per entry, in registry order.

    Raises
    ------
    ValueError
        When an option forces a way the log does not allow.
    """
    opts = options or AnalyzeOptions()
    reg = REGISTRY if registry is None else registry
    have = set(names)
    return {name: _plan_one(spec, have, opts) for name, spec in reg.items()}


# ----------------------------------------------------------------------- the odometer
class _Odometer:
    """Distance per profile buffer from the logged speed (module notes), streaming.

    Per buffer of ``n`` samples: the distance [m] and the sample count.  Missing speed
    (NaN) is bridged with the mean of the valid neighbours, across chunks."""

    def __init__(self, n: int, fs: float):
        self.n, self.fs = n, fs
        self.k = 0  # samples seen
        self.dist = np.zeros(1024)
        self.last_valid = None
        self.pending: list[tuple[np.ndarray, np.ndarray]] = []  # (buffer index, NaN count) of an open run
        self.bridged = 0.0
        self.n_bridged = 0

    def _grow(self, nb: int) -> None:
        if nb > self.dist.size:
            new = np.zeros(max(nb, 2 * self.dist.size))
            new[: self.dist.size] = self.dist
            self.dist = new

    def _add(self, bidx: np.ndarray, w: np.ndarray) -> None:
        if bidx.size == 0:
            return
        b0 = int(bidx[0])
        acc = np.bincount(bidx - b0, weights=w)
        self.dist[b0:b0 + acc.size] += acc

    def _resolve(self, v_after: float | None) -> None:
        if not self.pending:
            return
        ends = [x for x in (self.last_valid, v_after) if x is not None]
        vb = float(np.mean(ends)) if ends else 0.0
        for bidx, cnt in self.pending:
            w = cnt * (vb / self.fs)
            self.dist[bidx] += w
            self.bridged += float(w.sum())
            self.n_bridged += int(cnt.sum())
        self.pending = []

    def _pend(self, bidx: np.ndarray) -> None:
        if bidx.size:
            u, c = np.unique(bidx, return_counts=True)
            self.pending.append((u, c.astype(float)))

    def update(self, v: np.ndarray) -> None:
        m = v.size
        if m == 0:
            return
        bidx = (self.k + np.arange(m)) // self.n
        self._grow(int(bidx[-1]) + 1)
        self.k += m
        valid = np.isfinite(v)
        vi = np.flatnonzero(valid)
        if vi.size == 0:
            self._pend(bidx)
            return
        vp = np.where(valid, np.maximum(np.where(valid, v, 0.0), 0.0), np.nan)
        first, last = int(vi[0]), int(vi[-1])
        self._pend(bidx[:first])
        self._resolve(float(vp[first]))
        seg = vp[first:last + 1]
        d = np.where(np.isfinite(seg), seg, 0.0) / self.fs
        inner = ~valid[first:last + 1]
        if inner.any():
            pos = np.arange(seg.size)
            prev = np.maximum.accumulate(np.where(~inner, pos, 0))
            nxt = np.minimum.accumulate(np.where(~inner, pos, seg.size - 1)[::-1])[::-1]
            vb = 0.5 * (seg[prev] + seg[nxt])
            d = np.where(inner, vb / self.fs, d)
            self.bridged += float(d[inner].sum())
            self.n_bridged += int(inner.sum())
        self._add(bidx[first:last + 1], d)
        self.last_valid = float(vp[last])
        self._pend(bidx[last + 1:])

    def finish(self) -> np.ndarray:
        """Distance per buffer [m]; an open run at the end is held at the last speed."""
        self._resolve(None)
        nb = -(-self.k // self.n)
        return self.dist[:nb].copy()


def _sanitize_angle(x: np.ndarray, name: str, counts: dict) -> np.ndarray:
    """Set |angle| > pi/2 (not an angle in radians: a glitch) to NaN, counting them."""
    with np.errstate(invalid="ignore"):
        bad = np.abs(x) > math.pi / 2
    if bad.any():
        counts[name] = counts.get(name, 0) + int(bad.sum())
        x = np.where(bad, np.nan, x)
    return x


def _estimate_rows(path: Path, fs: float, chunk_s: float) -> int | None:
    """Rough number of chunks of a CSV log from its size and first lines (progress bar)."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return None
    lines = head.splitlines()
    if head[:8] == b"MDF     " or len(lines) < 4:
        return None
    body = lines[1:-1]
    per_line = sum(len(x) + 1 for x in body) / max(len(body), 1)
    try:
        t = [float(x.split(b",")[0]) for x in body[:200] if x and not x.startswith(b"#")]
        dt = float(np.median(np.diff(t)))
    except (ValueError, IndexError):
        return None
    if not (dt > 0 and per_line > 0):
        return None
    rows = size / per_line
    return max(1, int(math.ceil(rows * dt / chunk_s)))


# ----------------------------------------------------------------------------- analyze
def analyze_log(path, *, vehicle: VehicleParams | None = None, channel_map=None,
                options: AnalyzeOptions | None = None, truth: Mapping | None = None,
                progress: bool = False, registry: Mapping[str, EstimatorSpec] | None = None,
                dbc=None) -> UsageProfile:
    """Run every estimator of the registry the log's channels allow, chunk by chunk.

    Parameters
    ----------
    path : str or path-like
        CSV or MF4 log (``roadclass.scenarios.sources``).
    vehicle : VehicleParams, optional
        The vehicle whose transfer functions the profile estimator uses (Table 2).
    channel_map : optional
        Raw -> canonical channel map (``scenarios.sources.parse_channel_map``, or a
        TOML file name).
    options : AnalyzeOptions, optional
    truth : mapping, optional
        A truth profile (``roadclass simulate``); adds ``truth`` (estimated vs true).
    progress : bool
        Progress bar on stderr for long logs.
    registry : mapping, optional
        Estimator registry (default ``estimators.registry.REGISTRY``).
    dbc : str or path-like, optional
        DBC file decoding a log of raw CAN frames (``scenarios.sources.dbc``).

    Returns
    -------
    UsageProfile

    Raises
    ------
    ValueError, FileNotFoundError
        For the bad input of the module table, with a one-line message.
    """
    opts = options or AnalyzeOptions()
    vehicle = vehicle or VehicleParams()
    reg = REGISTRY if registry is None else registry
    path = Path(path)
    reader = iter_log(path, chunk_s=opts.chunk_s, fs=opts.fs, channel_map=channel_map, dbc=dbc)
    notes: list[str] = []
    with reader:
        info = reader.info
        require(info, ["speed"])
        plans = plan(info.names, opts, reg)
        rate_problems = []
        for n, (chans, need) in RATE_NEEDS.items():
            if n not in plans or n not in reg:
                continue
            rc = {c: check_rate(info, [c], need, estimator=n) for c in chans if c in info.names}
            slow = {c for c, r in rc.items() if not r.ok}
            if not slow:
                continue
            for c in sorted(slow):
                rate_problems.extend(rc[c].problems)
            p2 = _plan_one(reg[n], set(info.names) - slow, opts)
            if not p2.ran:
                p2 = Plan(reg[n], False, (), rc[sorted(slow)[0]].reason)
            plans[n] = p2
        if not any(p.ran for p in plans.values()):
            needs = ", ".join(f"{n} {s.needs()}" for n, s in reg.items())
            slow = "".join(f"; {pr.message}" for pr in rate_problems)
            raise ValueError(f"log {path}: no estimator can run ({needs}); it has: {', '.join(info.names)}{slow}")
        ctx = {n: Context(opts, vehicle, p.channels, p.requirement, p.reason) for n, p in plans.items()}
        running = []  # (name, estimator, filter or None)
        for n, p in plans.items():
            if p.ran:
                via = p.requirement.via(ctx[n]) if p.requirement.via is not None else None
                running.append((n, reg[n].build(ctx[n]), via))
        angles = [c for c in dict.fromkeys(c for p in plans.values() for c in p.channels)
                  if c in CHANNELS and CHANNELS[c].quantity == "angle"]
        n_buf = int(round(opts.buffer_s * opts.fs))
        odo = _Odometer(n_buf, opts.fs)
        bad_angles: dict = {}
        t0 = None
        total = _estimate_rows(path, opts.fs, opts.chunk_s)
        show = progress and (total is None or total > 10)
        checker = PlausibilityChecker(opts.fs, info=info)

        def process(chunk):
            nonlocal t0
            if "time" not in chunk or chunk["time"].size == 0:
                return
            if t0 is None:
                t0 = float(chunk["time"][0])
            odo.update(chunk["speed"])
            chunk = dict(chunk)
            for c in angles:
                chunk[c] = _sanitize_angle(chunk[c], c, bad_angles)
            for _, est, via in running:
                feed = chunk
                if via is not None:
                    out = via.update({c: chunk[c] for c in via.channels}).latest
                    feed = {**chunk, **{o: getattr(out, o) for o in via.outputs}}
                est.update({c: feed[c] for c in est.channels})

        feed_n = max(1, int(round(max(FEED_S, opts.chunk_s) * opts.fs)))
        pending: list = []

        def flush():
            if pending:
                joined = pending[0] if len(pending) == 1 else {
                    c: np.concatenate([p[c] for p in pending]) for c in pending[0]}
                pending.clear()
                process(joined)

        def feed(chunk):
            if "time" not in chunk or chunk["time"].size == 0:
                return
            if pending and chunk.keys() != pending[0].keys():
                flush()
            pending.append(chunk)
            if sum(p["time"].size for p in pending) >= feed_n:
                flush()

        for chunk in _progress(reader, f"analyze {path.name}", total=total, enabled=show):
            feed(checker.check(chunk))  # the plausibility layer: repaired, invalid or refused
        feed(checker.finish())
        flush()
        info = reader.info
    if t0 is None:
        raise ValueError(f"log {path}: no samples on the time base")
    for name, k in bad_angles.items():
        notes.append(f"{name}: {k} samples with |{name}| > 90 deg set invalid (not an angle in radians)")

    dist = odo.finish()
    nb = dist.size
    n_total = odo.k
    counts = np.full(nb, n_buf, dtype=np.int64)
    counts[-1] = n_total - (nb - 1) * n_buf
    buffers = {"t_start": t0 + np.arange(nb) * (n_buf / opts.fs), "n": counts, "distance": dist}
    results = {n: est.finish() for n, est, _ in running}
    sections: dict = {}
    estimators: dict = {}
    for n, spec in reg.items():
        c = ctx[n]
        c.buffers = buffers
        sections.update(spec.contribute(results.get(n), c))
        estimators[n] = {**plans[n].to_dict(), **spec.describe(c)}
    buffers.setdefault("class_index", np.full(nb, -1, dtype=np.int8))
    buffers.setdefault("reason", np.full(nb, None, dtype=object))

    duration = n_total / opts.fs
    source = {
        "path": str(path),
        "format": info.format,
        "channels": {c.name: {"raw_name": c.raw_name, "unit": c.unit, "rate_hz": c.rate_hz} for c in info.channels},
        "fs_hz": opts.fs,
        "n_samples": int(n_total),
        "duration_s": duration,
        "start_time_s": t0,
        "problems": [p.to_dict() for p in (*info.problems, *checker.problems, *rate_problems)],
    }
    prof = UsageProfile(source=source, estimators=estimators, distance_m=float(dist.sum()), duration_s=duration,
                        bridged_distance_m=odo.bridged, sections=sections, notes=notes, buffers=buffers)
    if truth is not None:  # truth matching only when asked for: it imports the ride models
        from roadclass.scenarios.usage.truth import compare_with_truth

        prof.truth = compare_with_truth(prof.to_dict(), truth, buffers)
    if not opts.timestamps:
        prof = prof.without_timestamps()
    return prof
