"""The estimator registry: what the usage-profile pipeline runs, from which channels,
and how each result enters the usage profile.

One :class:`EstimatorSpec` per estimator in :data:`REGISTRY`.  The pipeline
(``roadclass.scenarios.usage.analyze``) walks it: for each entry it picks the first
:class:`Requirement` the log's channels satisfy (or the one an option forces), builds
the estimator with :attr:`EstimatorSpec.build`, feeds it the log chunk by chunk (through
the requirement's filter, if any), and puts the sections :attr:`EstimatorSpec.contribute`
returns into the usage profile.  A new estimator is one module plus one entry here.

| estimator | needs | gives |
|---|---|---|
| profile | speed + any of defl_front, defl_rear, acc_body, pitch_rate (all present are used) | road class per buffer (the paper, Sec. 5.5, ``estimators.profile``) |
| curves | speed + roll | curves, curve counts, curviness (Sec. 3, ``estimators.curves``) |
| hilliness | speed + slope, or speed + accel_x through the slope Kalman filter | elevation gains, hilliness (Sec. 4, ``estimators.hilliness``, ``estimators.slope``) |

Which estimator uses which canonical channel is derived from the entries
(:func:`channel_users`), not written down a second time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from roadclass.estimators.base import Estimator, Filter
from roadclass.estimators.curves import CurveEstimator, CurveParams
from roadclass.estimators.hilliness import HillinessEstimator, HillinessParams
from roadclass.estimators.profile import ProfileEstimator, ProfileParams, hold_options
from roadclass.estimators.slope import SlopeKalmanFilter, SlopeParams
from roadclass.models.channels import CHANNELS
from roadclass.models.iso8608 import ROAD_CLASSES
from roadclass.models.vehicle import FullVehicleModel

__all__ = ["Requirement", "Context", "EstimatorSpec", "REGISTRY", "channel_users", "edges_list", "merge_sections",
           "profile_params"]


@dataclass(frozen=True)
class Requirement:
    """One way to feed an estimator from a log.

    Attributes
    ----------
    key : str
        Name of this way (e.g. ``"channel"``, ``"kalman"``; the value of the option
        that forces it, see :attr:`EstimatorSpec.option`).
    channels : tuple of str
        Canonical log channels that must all be present (``time`` is implied).
    any_of : tuple of str
        At least one of these must be present; every one present is used.
    via : callable, optional
        ``via(context) -> Filter``: a filter (``estimators.base.Filter``) that turns
        ``channels`` into the channels the estimator reads (its ``outputs``).
    label : str
        How this way is described in the usage profile (``"slope channel"``).
    """

    key: str
    channels: tuple = ()
    any_of: tuple = ()
    via: Callable[["Context"], Filter] | None = None
    label: str = ""

    def describe(self) -> str:
        """``"speed + roll"``, ``"speed + any of a, b"``."""
        parts = list(self.channels)
        if self.any_of:
            parts.append("any of " + ", ".join(self.any_of))
        return " + ".join(parts)

    def log_channels(self) -> tuple:
        """Every log channel this way can read."""
        return tuple(self.channels) + tuple(self.any_of)

    def satisfied(self, have) -> tuple | None:
        """The channels used from a log with channels ``have``, or None if impossible."""
        have = set(have)
        if not set(self.channels) <= have:
            return None
        extra = tuple(c for c in self.any_of if c in have)
        if self.any_of and not extra:
            return None
        return tuple(self.channels) + extra

    def missing(self, have) -> list[str]:
        """What the log lacks for this way (``"roll"``, ``"any of a, b"``)."""
        have = set(have)
        out = [c for c in self.channels if c not in have]
        if self.any_of and not any(c in have for c in self.any_of):
            out.append("any of " + ", ".join(self.any_of))
        return out


@dataclass
class Context:
    """What an entry's functions get from the pipeline.

    Attributes
    ----------
    options : object
        The pipeline's options (``scenarios.usage.analyze.AnalyzeOptions``: ``variant``,
        ``buffer_s`` [s], ``fs`` [Hz], ``segment_length`` [m], ...).
    vehicle : VehicleParams
        The vehicle of the log.
    channels : tuple of str
        Log channels the estimator reads (empty when it does not run).
    requirement : Requirement or None
        The way chosen (None when it does not run).
    reason : str
        Why it runs or not, one line.
    buffers : dict or None
        For :attr:`EstimatorSpec.contribute`: the pipeline's odometer per profile buffer,
        ``t_start`` [s], ``n`` (samples), ``distance`` [m] arrays; an entry may add
        per-buffer columns (the profile adds ``class_index``, ``reason``).
    """

    options: Any
    vehicle: Any
    channels: tuple = ()
    requirement: Requirement | None = None
    reason: str = ""
    buffers: dict | None = None

    @property
    def ran(self) -> bool:
        return self.requirement is not None


@dataclass(frozen=True)
class EstimatorSpec:
    """One registry entry.

    Attributes
    ----------
    name : str
        Key of the estimator in the usage profile's ``estimators`` block.
    requirements : tuple of Requirement
        Ways to feed it, in order of preference.
    build : callable
        ``build(context) -> Estimator`` (``estimators.base.Estimator``).
    contribute : callable
        ``contribute(result, context) -> dict``: top-level sections of the usage profile
        from the result of ``finish()`` (``result`` is None when it did not run: the
        sections must then say so, e.g. be None).
    describe : callable
        ``describe(context) -> dict``: settings added to its ``estimators`` entry.
    option : str, optional
        Name of a pipeline option that forces a requirement by its key (``"auto"``: the
        first one the log satisfies).
    sections : tuple of str
        The top-level keys ``contribute`` returns (what ``merge`` merges).
    merge : callable
        ``merge(parts) -> dict``: its sections of several usage profiles merged into one
        (``parts``: a list of ``{key: value}``, the keys ``contribute`` returns, in a
        canonical order); must be commutative and associative so that a fleet is a
        reduction (``UsageProfile.merge``).  Default :func:`merge_sections`.
    """

    name: str
    requirements: tuple
    build: Callable[[Context], Estimator]
    contribute: Callable[[Any, Context], dict]
    describe: Callable[[Context], dict] = field(default=lambda ctx: {})
    option: str | None = None
    sections: tuple = ()
    merge: Callable[[list], dict] = field(default=lambda parts: merge_sections(parts))

    def needs(self) -> str:
        """``"speed + slope, or speed + accel_x"``."""
        return ", or ".join(r.describe() for r in self.requirements)


def edges_list(edges, scale: float = 1.0) -> list:
    """Histogram edges for JSON: floats, ``None`` for an infinite edge."""
    return [float(e) * scale if math.isfinite(e) else None for e in edges]


def _merge_value(key: str, vals: list, same: tuple):
    """One value of several profiles merged (rules in :func:`merge_sections`)."""
    vals = [v for v in vals if v is not None]
    if not vals:
        return None
    v0 = vals[0]
    if key in same or isinstance(v0, str) or isinstance(v0, bool):
        if any(v != v0 for v in vals[1:]):
            if key not in same and all(isinstance(v, str) for v in vals):
                return "; ".join(sorted({p for v in vals for p in v.split("; ")}))
            raise ValueError(f"cannot merge usage profiles: {key} differs ({v0!r} vs "
                             f"{next(v for v in vals if v != v0)!r})")
        return v0
    if isinstance(v0, dict):
        keys = list(dict.fromkeys(k for v in vals for k in v))
        return {k: _merge_value(k, [v.get(k) for v in vals], same) for k in keys}
    if isinstance(v0, (int, float)):
        if all(isinstance(v, int) for v in vals):
            return sum(vals)
        return math.fsum(vals)
    if isinstance(v0, list):
        if any(isinstance(x, dict) for v in vals for x in v):
            return [x for v in vals for x in v]
        arr = [np.asarray(v) for v in vals]
        if any(a.shape != arr[0].shape for a in arr):
            raise ValueError(f"cannot merge usage profiles: {key} has shapes "
                             f"{' vs '.join(str(a.shape) for a in arr)}")
        return np.sum(arr, axis=0).tolist()
    raise ValueError(f"cannot merge usage profiles: {key} holds {type(v0).__name__}")


def merge_sections(parts: list, same: tuple = ()) -> dict:
    """The default merge of an entry's sections over several usage profiles.

    Rules, key by key (a section that is None in a profile -- the estimator did not
    run there -- is left out): dicts merge key by key; numbers add (integers exactly,
    floats by ``math.fsum``); lists of records (dicts) are concatenated in the order of
    ``parts``; lists of numbers (histogram counts, nested for 2-D) add element-wise and
    must have one shape; strings equal in every part are kept, different ones become
    their sorted distinct values joined by ``"; "``; keys named in ``same`` (histogram
    edges, segment lengths: settings) must be equal, else ValueError.
    """
    keys = list(dict.fromkeys(k for p in parts for k in p))
    return {k: _merge_value(k, [p.get(k) for p in parts], tuple(same)) for k in keys}


# ------------------------------------------------------------------------- profile
def profile_params(ctx: Context) -> ProfileParams:
    """The profile estimator's settings of a pipeline run: the options' variant (``"auto"``:
    ``"ml"`` with a deflection sensor, else ``"robust"``) and buffer, the log's sensors; with ``options.hold`` the real-bike options
    (``estimators.profile.hold_options`` of the log's vehicle: validity checks with
    lower bounds, the tyre's contact filter, the line mask; travel convention told
    from the signals), ``options.contact_length`` [m] replacing the vehicle's static
    contact length, ``options.sensor_cutoff_hz`` [Hz] the travel sensors' low-pass and
    ``options.unilateral_tyre`` the tyre model and ``options.friction_front`` /
    ``friction_rear`` [N] the seal friction when given (fitted ones: ``roadclass
    calibrate``)."""
    o = ctx.options
    sensors = tuple(c for c in ctx.channels if c != "speed")
    defl = tuple(c for c in sensors if c in ("defl_front", "defl_rear"))
    if getattr(o, "profile_sensors", "all") == "auto" and defl:
        sensors = defl  # the deflections alone held up best (AnalyzeOptions.profile_sensors)
    variant = o.variant
    if variant == "auto":  # ml with deflections, robust for an IMU alone (AnalyzeOptions.variant)
        variant = "ml" if any(c in ("defl_front", "defl_rear") for c in sensors) else "robust"
    extra = {}
    if getattr(o, "hold", False):
        extra = hold_options(ctx.vehicle, absolute_travel="auto")
        for k in ("contact_length", "sensor_cutoff_hz", "friction_front", "friction_rear"):  # fitted, or given
            if getattr(o, k, None) is not None:
                extra[k] = float(getattr(o, k))
        if getattr(o, "unilateral_tyre", None) is not None:
            extra["unilateral_tyre"] = bool(o.unilateral_tyre)
    return ProfileParams(buffer_s=o.buffer_s, fs=o.fs, variant=variant, sensors=sensors, **extra)


def _profile_build(ctx: Context) -> ProfileEstimator:
    return ProfileEstimator(profile_params(ctx), FullVehicleModel(ctx.vehicle))


def _profile_contribute(res, ctx: Context) -> dict:
    """Road class distances and runs of buffers: every buffer's odometer distance goes
    to its class, or to ``unclassified`` with the estimator's reason."""
    b = ctx.buffers
    dist = b["distance"]
    nb = dist.size
    if res is not None:
        cols = res.columns
        cls = np.asarray(cols["class_index"], dtype=np.int8)
        bound = np.asarray(cols["bound_index"], dtype=np.int8)
        reason = np.asarray(cols["reason"], dtype=object)
        if cls.size != nb:  # cannot happen: same samples, same buffers
            raise RuntimeError(f"profile buffers {cls.size} != odometer buffers {nb}")
    else:
        cls = np.full(nb, -1, dtype=np.int8)
        bound = np.full(nb, -1, dtype=np.int8)
        reason = np.full(nb, "profile estimator not run (" + ctx.reason + ")", dtype=object)
    b["class_index"], b["reason"] = cls, reason
    sums = np.bincount(cls.astype(np.int64) + 1, weights=dist, minlength=len(ROAD_CLASSES) + 1)
    rcd = {c: float(sums[i + 1]) for i, c in enumerate(ROAD_CLASSES)}
    rcd["unclassified"] = float(sums[0])
    by_reason = {why: float(dist[(cls < 0) & (reason == why)].sum())
                 for why in sorted({r for r in reason if r is not None})}
    # of the unclassified distance, the part whose class has a lower bound ("at least F")
    bsum = np.bincount(bound.astype(np.int64) + 1, weights=dist, minlength=len(ROAD_CLASSES) + 1)
    at_least = {c: float(bsum[i + 1]) for i, c in enumerate(ROAD_CLASSES)}
    return {"road_class_distance_m": rcd, "unclassified_by_reason_m": by_reason,
            "unclassified_at_least_m": at_least, "segments": _runs(b, ctx.options.fs)}


def _runs(b: dict, fs: float) -> list[dict]:
    """Runs of consecutive buffers with the same class and reason."""
    cls, reason, dist = b["class_index"], b["reason"], b["distance"]
    nb = cls.size
    if nb == 0:
        return []
    codes = {r: i for i, r in enumerate(sorted({r for r in reason if r is not None}))}
    key = cls.astype(np.int64) * (len(codes) + 1) + np.array([codes.get(r, -1) + 1 for r in reason])
    cuts = np.flatnonzero(np.diff(key)) + 1
    starts = np.concatenate(([0], cuts))
    ends = np.concatenate((cuts, [nb]))
    cd = np.concatenate(([0.0], np.cumsum(dist)))
    cn = np.concatenate(([0], np.cumsum(b["n"])))
    out = []
    for a, e in zip(starts, ends):
        dur = (cn[e] - cn[a]) / fs
        d = float(cd[e] - cd[a])
        k = int(cls[a])
        t_a = float(b["t_start"][a])
        out.append({"t_start_s": t_a, "t_end_s": t_a + dur, "duration_s": dur, "distance_m": d,
                    "mean_speed_mps": d / dur if dur > 0 else 0.0,
                    "road_class": ROAD_CLASSES[k] if k >= 0 else None,
                    "reason": None if k >= 0 else reason[a]})
    return out


def _profile_describe(ctx: Context) -> dict:
    if not ctx.channels:
        return {"variant": ctx.options.variant, "buffer_s": ctx.options.buffer_s, "vehicle": ctx.vehicle.to_dict()}
    p = profile_params(ctx)
    d = {"variant": p.variant, "sensors": list(p.sensors), "buffer_s": ctx.options.buffer_s,
         "vehicle": ctx.vehicle.to_dict()}
    if getattr(ctx.options, "hold", False):
        d["hold"] = {"validity": list(p.validity), "contact_length_m": p.contact_length, "line_mask": p.line_mask,
                     "absolute_travel": p.absolute_travel, "bounds": p.bounds, "limit_share": p.limit_share,
                     "sensor_cutoff_hz": p.sensor_cutoff_hz, "unilateral_tyre": p.unilateral_tyre,
                     "friction_front_n": p.friction_front, "friction_rear_n": p.friction_rear}
    return d


# -------------------------------------------------------------------------- curves
def _curve_params(ctx: Context) -> CurveParams:
    return CurveParams(segment_length=ctx.options.segment_length)


def _curves_contribute(res, ctx: Context) -> dict:
    if res is None:
        return {"curves": None, "curve_counts": None, "curviness_per_km": None}
    p = res.params
    curves = [{"t_start_s": c.t_start, "t_end_s": c.t_end, "duration_s": c.duration, "mean_radius_m": c.radius,
               "mean_angle_deg": math.degrees(c.angle), "curviness_rad": c.curviness, "direction": c.direction,
               "mean_speed_mps": c.mean_speed, "mean_roll_deg": math.degrees(c.mean_roll), "length_m": c.length}
              for c in res.curves]
    return {
        "curves": curves,
        "curve_counts": {
            "radius_edges_m": edges_list(p.radius_edges),
            "angle_edges_deg": edges_list(p.angle_edges, 180.0 / math.pi),
            "counts": res.counts.tolist(),
            "counts_left": res.counts_left.tolist(),
            "counts_right": res.counts_right.tolist(),
            "curviness_edges_rad": edges_list(p.curviness_edges),
            "curviness_counts": res.curviness_counts.tolist(),
            "n_out_of_range": res.n_out_of_range,
            "n_small": res.n_small,
            "n_interrupted": res.n_interrupted,
            "n_incomplete": res.n_incomplete,
            "axes": "rows: radius bins [m]; columns: angle bins [deg]; bins [lo, hi), null edge = infinity",
        },
        "curviness_per_km": {
            "segment_length_m": p.segment_length,
            "segments": [{"index": s.index, "t_start_s": s.t_start, "t_end_s": s.t_end, "length_m": s.length,
                          "curviness_rad": s.curviness, "complete": s.complete} for s in res.segments],
            "total_rad": res.total_curviness,
            "mean_rad_per_km": 1000.0 * res.total_curviness / res.distance if res.distance > 0 else None,
        },
    }


_CURVE_SAME = ("radius_edges_m", "angle_edges_deg", "curviness_edges_rad", "segment_length_m", "axes")


def _curves_merge(parts: list) -> dict:
    """Curves and segments concatenated, counts added; the mean curviness per km over
    the merged distance (the paper, Eq. 7)."""
    out = merge_sections(parts, same=_CURVE_SAME)
    c = out.get("curviness_per_km")
    if c is not None:
        dist = math.fsum(s["length_m"] for s in c["segments"])
        c["mean_rad_per_km"] = 1000.0 * c["total_rad"] / dist if dist > 0 else None
    return out


def _curves_describe(ctx: Context) -> dict:
    return {"params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in _curve_params(ctx).to_dict().items()}}


# ----------------------------------------------------------------------- hilliness
_KALMAN_SOURCE = "Kalman filter from speed + accel_x (estimators.slope)"


def _hilliness_contribute(res, ctx: Context) -> dict:
    if res is None:
        return {"elevation_gain_m": None, "hilliness_per_km": None}
    p = res.params
    return {
        "elevation_gain_m": {"positive": res.h_p, "negative": res.h_n,
                             "source": _KALMAN_SOURCE if ctx.requirement.via is not None else "slope channel",
                             "measured_distance_m": res.distance},
        "hilliness_per_km": {
            "segment_length_m": p.segment_length,
            "segments": [{"index": s.index, "t_start_s": s.t_start, "t_end_s": s.t_end, "length_m": s.length,
                          "h_p_m": s.h_p, "h_n_m": s.h_n, "complete": s.complete} for s in res.segments],
            "bin_edges_m": edges_list(p.hilliness_edges),
            "counts_positive": res.counts_p.tolist(),
            "counts_negative": res.counts_n.tolist(),
        },
    }


def _hilliness_describe(ctx: Context) -> dict:
    r = ctx.requirement
    d = {"slope_source": None if r is None else r.key}
    if r is not None and r.via is not None:
        d["slope_filter"] = SlopeParams().to_dict()
    return d


#: The estimators the pipeline runs, by name, in the order they are reported.
REGISTRY: dict[str, EstimatorSpec] = {s.name: s for s in (
    EstimatorSpec(
        "profile",
        (Requirement("sensors", ("speed",), any_of=("defl_front", "defl_rear", "acc_body", "pitch_rate")),),
        build=_profile_build, contribute=_profile_contribute, describe=_profile_describe,
        sections=("road_class_distance_m", "unclassified_by_reason_m", "unclassified_at_least_m", "segments")),
    EstimatorSpec(
        "curves", (Requirement("roll", ("speed", "roll")),),
        build=lambda ctx: CurveEstimator(_curve_params(ctx)), contribute=_curves_contribute,
        describe=_curves_describe, sections=("curves", "curve_counts", "curviness_per_km"), merge=_curves_merge),
    EstimatorSpec(
        "hilliness",
        (Requirement("channel", ("speed", "slope"), label="slope channel"),
         Requirement("kalman", ("speed", "accel_x"), via=lambda ctx: SlopeKalmanFilter(SlopeParams(), keep_results=False),
                     label="through the slope Kalman filter")),
        build=lambda ctx: HillinessEstimator(HillinessParams(segment_length=ctx.options.segment_length)),
        contribute=_hilliness_contribute, describe=_hilliness_describe, option="slope_source",
        sections=("elevation_gain_m", "hilliness_per_km"),
        merge=lambda parts: merge_sections(parts, same=("segment_length_m", "bin_edges_m"))),
)}


def channel_users(registry: dict[str, EstimatorSpec] | None = None) -> dict[str, list[str]]:
    """Which estimators use each canonical channel (``roadclass.models.channels``), derived
    from the registry: ``{"roll": ["curves"], "accel_x": ["hilliness"], ...}`` (every
    estimator uses ``time``; a channel no estimator reads maps to an empty list)."""
    reg = REGISTRY if registry is None else registry
    out: dict[str, list[str]] = {name: [] for name in CHANNELS}
    for spec in reg.values():
        used = {"time"}
        for r in spec.requirements:
            used.update(r.log_channels())
        for c in used:
            if c in out and spec.name not in out[c]:
                out[c].append(spec.name)
    return out
