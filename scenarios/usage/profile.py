"""The usage profile of a log: :class:`UsageProfile` and its schema
``roadclass.usage_profile/1``.

usage_profile.json (schema ``roadclass.usage_profile/1``)
--------------------------------------------------------
Units are in the key names (``_m``, ``_s``, ``_deg``, ``_rad``, ``_mps``).  Histogram
edges: a ``null`` edge means +infinity; bins are [lo, hi).  Non-finite numbers are
written as ``null``.  With ``--no-timestamps`` (the paper, Sec. 7: no time and
location stamps are collected) every ``t_start_s`` / ``t_end_s``, the log's start
time, its path and the log reader's problem messages (which quote times) are left
out; durations, distances and the order of the segments stay.

| key | contents |
|---|---|
| ``schema`` | ``"roadclass.usage_profile/1"`` |
| ``privacy`` | ``{"timestamps": bool}`` |
| ``source`` | ``format``, ``path``, ``channels`` ({name: {raw_name, unit, rate_hz}}), ``fs_hz``, ``n_samples``, ``duration_s``, ``start_time_s``, ``problems`` ([{kind, channel, count, message}] from ``scenarios.sources``) |
| ``estimators`` | one entry per estimator of the registry (``estimators.registry``): ``ran`` (bool), ``reason`` (why it ran or not), ``channels`` used; ``variant``, ``buffer_s``, ``vehicle`` (profile); ``params`` (curves); ``slope_source`` ``"channel"`` / ``"kalman"``, ``slope_filter`` (hilliness) |
| ``distance_m`` | odometer distance [m] |
| ``duration_s`` | length of the log [s] |
| ``bridged_distance_m`` | part of ``distance_m`` bridged over missing speed [m] |
| ``road_class_distance_m`` | {"A" ... "H", "unclassified"} [m], summing to ``distance_m`` |
| ``unclassified_by_reason_m`` | {reason: distance [m]}, summing to the unclassified distance |
| ``unclassified_at_least_m`` | {"A" ... "H": distance [m]}: the part of the unclassified distance whose class has a lower bound ("at least F": buffers a validity check rejected, estimated from the deflections) |
| ``segments`` | runs of buffers with the same class and reason: [{t_start_s, t_end_s, duration_s, distance_m, mean_speed_mps, road_class ("A" ... "H" or null), reason (null when classified)}], distances summing to ``distance_m`` |
| ``curves`` | [{t_start_s, t_end_s, duration_s, mean_radius_m (Eq. 4), mean_angle_deg (Eq. 4), curviness_rad (Eq. 5), direction ("left" / "right"), mean_speed_mps, mean_roll_deg, length_m}], or null |
| ``curve_counts`` | {radius_edges_m, angle_edges_deg, counts (rows = radius bins, columns = angle bins), counts_left, counts_right, curviness_edges_rad, curviness_counts, n_out_of_range, n_small (candidates turning <= 60 deg), n_interrupted, n_incomplete, axes}, or null |
| ``curviness_per_km`` | {segment_length_m, segments [{index, t_start_s, t_end_s, length_m, curviness_rad, complete}], total_rad, mean_rad_per_km} (Eq. 7), or null |
| ``elevation_gain_m`` | {positive, negative (<= 0), source, measured_distance_m} [m] (Eq. 9), or null |
| ``hilliness_per_km`` | {segment_length_m, segments [{index, t_start_s, t_end_s, length_m, h_p_m, h_n_m, complete}], bin_edges_m, counts_positive, counts_negative (of abs(H_n), complete segments)} (Eq. 10), or null |
| ``notes`` | [str]: what the analysis noticed (angle samples set invalid, ...) |
| ``truth`` | only with a truth profile: estimated vs true (``scenarios.usage.truth``) |
| ``logs`` | provenance, one record per log: {id, sha256, format, path, group, bike, vehicle, t_start_s, t_end_s, date_start, date_end, duration_s, distance_m}; absent when unknown |

Merging (fleets)
----------------
:meth:`UsageProfile.merge` and :func:`merge_profiles` turn the profiles of several
logs into one (a bike, a group, a fleet).  Every record of a list (segments, curves,
per-km segments, problems) gets ``log``: the id of its log (``logs[].id``, the first 16
hex digits of the file's SHA-256), and the lists are concatenated in the order of the
log ids, each log's records in their own order; distances, durations, histogram counts
and elevation gains add; each registry entry merges its own sections
(``EstimatorSpec.merge``).  ``source`` becomes {logs, format, fs_hz, n_samples,
duration_s, problems}; each ``estimators`` entry counts ``logs`` and ``logs_ran``; notes
are prefixed with their log's id; ``truth`` is left out.  A merged profile carries no
time stamps if any of its parts carries none.  The merge is commutative and, up to the
rounding of float sums, associative; :func:`merge_profiles` of many profiles sums with
``math.fsum`` and does not depend on their order at all.

The sections from ``road_class_distance_m`` to ``hilliness_per_km`` are those the
registry's estimators contribute; an estimator added to the registry adds its own.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

from roadclass.scenarios.jsonio import check_writable, to_jsonable, write_json

__all__ = ["SCHEMA", "UsageProfile", "merge_profiles", "log_id"]

SCHEMA = "roadclass.usage_profile/1"

#: Keys the pipeline itself writes; every other top-level key is an estimator's section.
_CORE = ("schema", "privacy", "source", "estimators", "distance_m", "duration_s", "bridged_distance_m")
_TIME_KEYS = ("t_start_s", "t_end_s", "start_time_s", "path", "message", "t_start_true_s", "t_end_true_s",
              "date_start", "date_end")


def _strip_timestamps(obj):
    """Drop every time stamp (and the log path and problem messages, which carry times)."""
    if isinstance(obj, dict):
        return {k: _strip_timestamps(v) for k, v in obj.items() if k not in _TIME_KEYS}
    if isinstance(obj, list):
        return [_strip_timestamps(v) for v in obj]
    return obj


def _pct(x) -> str:
    return "n/a" if x is None else f"{100 * x:+.2f} %"


@dataclass
class UsageProfile:
    """The usage profile of one log (schema in the module notes).

    Attributes
    ----------
    source : dict
        The log: format, path, channels, rate, samples, duration, problems.
    estimators : dict
        Per registry entry: ran, reason, channels and its settings.
    distance_m, duration_s, bridged_distance_m : float
        Odometer distance [m], log length [s], distance bridged over missing speed [m].
    sections : dict
        The estimators' sections by top-level key (``road_class_distance_m``,
        ``segments``, ``curves``, ..., and those of further registry entries).
    notes : list of str
        What the analysis noticed.
    logs : list of dict
        Provenance, one record per log (module notes); empty when not known.
    timestamps : bool
        False when every time stamp is left out (privacy, the paper, Sec. 7).
    truth : dict or None
        Estimated vs true (``scenarios.usage.truth.compare_with_truth``).
    buffers : dict or None
        Per profile buffer: ``t_start`` [s], ``n`` (samples), ``distance`` [m],
        ``class_index`` (-1 = unclassified), ``reason``; for the truth comparison,
        not serialised.

    Indexing reads the JSON form: ``profile["distance_m"]``, ``profile["curves"]``.
    """

    source: dict
    estimators: dict
    distance_m: float
    duration_s: float
    bridged_distance_m: float
    sections: dict
    notes: list = field(default_factory=list)
    timestamps: bool = True
    truth: dict | None = None
    buffers: dict | None = field(default=None, repr=False, compare=False)
    logs: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The JSON form (schema ``roadclass.usage_profile/1``), numbers cleaned."""
        d = {"schema": SCHEMA, "privacy": {"timestamps": self.timestamps}, "source": self.source,
             "estimators": self.estimators, "distance_m": self.distance_m, "duration_s": self.duration_s,
             "bridged_distance_m": self.bridged_distance_m, **self.sections, "notes": list(self.notes)}
        if self.truth is not None:
            d["truth"] = self.truth
        if self.logs:
            d["logs"] = list(self.logs)
        return to_jsonable(d)

    @classmethod
    def from_dict(cls, d: Mapping) -> "UsageProfile":
        """A profile from its JSON form; ValueError if the schema is not ours."""
        if not isinstance(d, Mapping) or d.get("schema") != SCHEMA:
            got = d.get("schema") if isinstance(d, Mapping) else type(d).__name__
            raise ValueError(f"usage profile: schema {got!r}, expected {SCHEMA!r}")
        missing = [k for k in _CORE if k not in d]
        if missing:
            raise ValueError(f"usage profile: missing key(s) {', '.join(missing)}")
        sections = {k: v for k, v in d.items() if k not in _CORE + ("notes", "truth", "logs")}
        return cls(source=dict(d["source"]), estimators=dict(d["estimators"]), distance_m=d["distance_m"],
                   duration_s=d["duration_s"], bridged_distance_m=d["bridged_distance_m"], sections=sections,
                   notes=list(d.get("notes", [])), timestamps=bool(d["privacy"].get("timestamps", True)),
                   truth=d.get("truth"), logs=[dict(x) for x in d.get("logs", [])])

    @classmethod
    def load(cls, path: str | os.PathLike) -> "UsageProfile":
        """Read a ``usage_profile.json``."""
        import json

        p = Path(path)
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ValueError(f"usage profile {p}: cannot read it ({' '.join(str(exc).split())})") from None
        return cls.from_dict(d)

    def merge(self, other: "UsageProfile", registry=None) -> "UsageProfile":
        """This profile and ``other`` as one (module notes, "Merging")."""
        return merge_profiles([self, other], registry=registry)

    def __getitem__(self, key: str):
        return self.to_dict()[key]

    def without_timestamps(self) -> "UsageProfile":
        """A copy with every time stamp, the log path and the problem messages left out."""
        out = UsageProfile.from_dict(_strip_timestamps(self.to_dict()))
        out.timestamps = False
        out.buffers = self.buffers
        return out

    def save(self, out: str | os.PathLike) -> list[Path]:
        """Write ``usage_profile.json`` and ``usage_profile.html`` into the folder ``out``
        (created if needed; the JSON atomically).  Returns both paths."""
        from roadclass.reports.usage import write_usage_html

        d = check_writable(out)
        data = self.to_dict()
        pj = write_json(data, d / "usage_profile.json")
        ph = write_usage_html(data, d / "usage_profile.html")
        return [pj, Path(ph)]

    def summary(self) -> str:
        """A few lines for the terminal."""
        d = self.to_dict()
        lines = []
        for name, e in d["estimators"].items():
            lines.append(f"{name:9s} {'ran' if e['ran'] else 'not run'}: {e['reason']}")
        lines.append(f"distance {d['distance_m'] / 1000:.3f} km in {d['duration_s']:.0f} s"
                     + (f" ({d['bridged_distance_m']:.0f} m bridged over missing speed)"
                        if d["bridged_distance_m"] > 0 else ""))
        rcd = d.get("road_class_distance_m") or {}
        lines.append("road class distance [km]: " + "  ".join(
            f"{k} {v / 1000:.3f}" for k, v in rcd.items() if v > 0 or k == "unclassified"))
        for why, m in (d.get("unclassified_by_reason_m") or {}).items():
            lines.append(f"  unclassified, {why}: {m:.1f} m")
        bound = {c: m for c, m in (d.get("unclassified_at_least_m") or {}).items() if m > 0}
        if bound:
            lines.append("  of the unclassified, with a lower bound [km]: " + "  ".join(
                f"at least {c} {m / 1000:.3f}" for c, m in bound.items()))
        if d.get("curves") is not None:
            c = d["curviness_per_km"]["mean_rad_per_km"]
            lines.append(f"curves: {len(d['curves'])}, curviness " + (f"{c:.2f} rad/km" if c is not None else "n/a"))
        if d.get("elevation_gain_m") is not None:
            e = d["elevation_gain_m"]
            lines.append(f"elevation gain: +{e['positive']:.1f} m / {e['negative']:.1f} m ({e['source']})")
        t = d.get("truth")
        if t:
            lines.append("vs truth:")
            for c, row in t["road_class_distance_m"].items():
                if row["true"] > 0 or row["estimated"] > 0:
                    lines.append(f"  {c:12s} {row['estimated']:9.1f} m  true {row['true']:9.1f} m  "
                                 f"({row['diff'] / max(t['distance_m']['true'], 1e-9) * 100:+.2f} % of the ride)")
            if t.get("curves"):
                c = t["curves"]
                lines.append(f"  curves detected {c['detected']}/{c['n_true']}, false {c['false']}, "
                             f"max |radius err| {_pct(c['max_abs_radius_err'])}, max |angle err| "
                             f"{_pct(c['max_abs_angle_err'])}")
            if t.get("elevation_gain_m"):
                e = t["elevation_gain_m"]
                lines.append(f"  elevation +{e['positive']['estimated']:.1f} / true +{e['positive']['true']:.1f} m "
                             f"({_pct(e['positive']['rel_err'])}), {e['negative']['estimated']:.1f} / true "
                             f"{e['negative']['true']:.1f} m ({_pct(e['negative']['rel_err'])})")
        return "\n".join(lines)


# ------------------------------------------------------------------------- merging
def log_id(sha256: str) -> str:
    """The id of a log in a merged profile: the first 16 hex digits of its SHA-256."""
    return sha256[:16]


def _own_logs(p: UsageProfile) -> list[dict]:
    """The provenance of ``p``; a profile without any gets one record derived from its
    source (id from the SHA-256 of its JSON form: stable, not the file's hash)."""
    if p.logs:
        return [dict(x) for x in p.logs]
    import hashlib
    import json

    h = hashlib.sha256(json.dumps(p.to_dict(), sort_keys=True).encode()).hexdigest()
    rec = {"id": log_id(h), "format": p.source.get("format"), "duration_s": p.duration_s,
           "distance_m": p.distance_m}
    if "path" in p.source:
        rec["path"] = p.source["path"]
    return [rec]


def _is_merged(p: UsageProfile) -> bool:
    return "logs" in p.source


def _tag(obj, lid: str):
    """Every record (dict) in a list anywhere in ``obj`` gets ``log: lid`` (if it has none)."""
    if isinstance(obj, dict):
        return {k: _tag(v, lid) for k, v in obj.items()}
    if isinstance(obj, list):
        return [({"log": lid, **_tag(x, lid)} if "log" not in x else _tag(x, lid)) if isinstance(x, dict)
                else _tag(x, lid) for x in obj]
    return obj


def _order(obj, rank: dict):
    """Lists of records sorted stably by the rank of their log."""
    if isinstance(obj, dict):
        return {k: _order(v, rank) for k, v in obj.items()}
    if isinstance(obj, list):
        out = [_order(x, rank) for x in obj]
        if out and all(isinstance(x, dict) and "log" in x for x in out):
            out.sort(key=lambda x: rank[x["log"]])
        return out
    return obj


def _same(vals: list):
    """Equal values kept; different ones as ``{"varies": [sorted distinct values]}``."""
    import json

    flat = []
    for v in vals:
        flat.extend(v["varies"] if isinstance(v, dict) and set(v) == {"varies"} else [v])
    distinct = {json.dumps(v, sort_keys=True): v for v in flat}
    if len(distinct) == 1:
        return flat[0]
    return {"varies": [distinct[k] for k in sorted(distinct)]}


def merge_profiles(profiles, registry=None) -> UsageProfile:
    """Several usage profiles as one (module notes, "Merging").

    Parameters
    ----------
    profiles : iterable of UsageProfile
        At least one; each log (by id) at most once over all of them.
    registry : mapping, optional
        Estimator registry whose ``merge`` functions merge the sections (default
        ``estimators.registry.REGISTRY``); sections no entry claims merge by
        ``estimators.registry.merge_sections``.

    Returns
    -------
    UsageProfile
        Does not depend on the order of ``profiles``.

    Raises
    ------
    ValueError
        For no profiles, a log twice, or sections that cannot be merged (different
        histogram edges or segment lengths).
    """
    from roadclass.estimators.registry import REGISTRY, merge_sections

    reg = REGISTRY if registry is None else registry
    parts = []
    for p in profiles:
        if not isinstance(p, UsageProfile):
            raise TypeError(f"merge_profiles: expected UsageProfile, got {type(p).__name__}")
        logs = _own_logs(p)
        d = p.to_dict()
        if not _is_merged(p):
            lid = logs[0]["id"]
            d = _tag(d, lid)
            d["notes"] = [f"log {lid}: {n}" for n in d["notes"]]
            d["source"]["problems"] = d["source"].get("problems", [])
        parts.append((min(x["id"] for x in logs), logs, d, p))
    if not parts:
        raise ValueError("merge_profiles: no profiles to merge")
    parts.sort(key=lambda x: x[0])
    logs = sorted((x for _, lg, _, _ in parts for x in lg), key=lambda x: x["id"])
    ids = [x["id"] for x in logs]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ValueError(f"merge_profiles: log {dup[0]} is in more than one profile")
    rank = {i: k for k, i in enumerate(ids)}
    ds = [d for _, _, d, _ in parts]
    fsum = math.fsum

    def n_logs(d):
        return d["source"]["logs"] if "logs" in d["source"] else 1

    source = {"logs": sum(n_logs(d) for d in ds),
              "format": _same([d["source"].get("format") for d in ds]),
              "fs_hz": _same([d["source"].get("fs_hz") for d in ds]),
              "n_samples": sum(d["source"].get("n_samples", 0) for d in ds),
              "duration_s": fsum(d["source"].get("duration_s", 0.0) for d in ds),
              "problems": _order([q for d in ds for q in d["source"].get("problems", [])], rank)}
    estimators = {}
    names = list(dict.fromkeys(k for d in ds for k in d["estimators"]))
    for n in names:
        es = [(d["estimators"].get(n), n_logs(d)) for d in ds]
        es = [(e, k) for e, k in es if e is not None]
        rec = {"ran": any(e["ran"] for e, _ in es),
               "logs": sum(e.get("logs", k) for e, k in es),
               "logs_ran": sum(e.get("logs_ran", k if e["ran"] else 0) for e, k in es),
               "channels": sorted({c for e, _ in es for c in e.get("channels", [])})}
        for key in dict.fromkeys(k for e, _ in es for k in e):
            if key not in rec:
                rec[key] = _same([e.get(key) for e, _ in es])
        estimators[n] = rec
    claimed = {}
    for n, spec in reg.items():
        keys = [k for k in spec.sections if any(k in d for d in ds)]
        if keys:
            claimed[n] = keys
    taken = {k for ks in claimed.values() for k in ks}
    sec_keys = [k for k in dict.fromkeys(k for d in ds for k in d)
                if k not in _CORE + ("notes", "truth", "logs")]
    sections: dict = {}
    for n, keys in claimed.items():
        sections.update(reg[n].merge([{k: d.get(k) for k in keys} for d in ds]))
    rest = [k for k in sec_keys if k not in taken]
    if rest:
        sections.update(merge_sections([{k: d.get(k) for k in rest} for d in ds]))
    sections = _order(sections, rank)
    notes = sorted((n for d in ds for n in d["notes"]), key=lambda n: rank.get(n[4:20], -1))
    out = UsageProfile(source=source, estimators=estimators, distance_m=fsum(d["distance_m"] for d in ds),
                       duration_s=fsum(d["duration_s"] for d in ds),
                       bridged_distance_m=fsum(d["bridged_distance_m"] for d in ds), sections=sections,
                       notes=notes, logs=logs)
    if not all(p.timestamps for _, _, _, p in parts):
        out = out.without_timestamps()
    return out
