"""Comparison of a usage profile with the truth profile of a virtual ride.

:func:`load_truth` reads the truth file ``roadclass simulate`` writes (schema
``roadclass.usage_profile.truth/1``, ``models.ride.VirtualRide.truth_profile``);
:func:`compare_with_truth` gives estimated vs true; :func:`match_spans` is the one
matcher of detected curves to true curves (also used by the curve scenario runner).
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from roadclass.models.iso8608 import ROAD_CLASSES
from roadclass.scenarios.validation.metrics import CONFUSION_AXES, class_scores, confusion_matrix

__all__ = ["TRUTH_SCHEMA", "CurveMatch", "match_spans", "load_truth", "compare_with_truth"]

TRUTH_SCHEMA = "roadclass.usage_profile.truth/1"


# ---------------------------------------------------------------------------- matching
@dataclass(frozen=True)
class CurveMatch:
    """Detected curves matched to true curves (:func:`match_spans`).

    Attributes
    ----------
    hits : list of int or None
        ``hits[i]``: index of the detection matched to the i-th *counting* true curve,
        or None (missed).
    false : list of int
        Indices of detections that are no counting curve, or a second detection of one.
    false_on : list of int or None
        For each entry of ``false``: index of the true span it overlaps most, or None.
    counting : list of int
        Indices of the counting true spans, in the order of ``hits``.
    """

    hits: list
    false: list
    false_on: list
    counting: list


def match_spans(true_spans: Sequence[tuple[float, float]], detected_spans: Sequence[tuple[float, float]],
                counts: Sequence[bool] | None = None) -> CurveMatch:
    """Match detected curves to true curves by the overlap of their spans.

    Each detection, in order, belongs to the true span it overlaps most (on one axis:
    time [s] or path position [m]).  If that span counts and has no detection yet, the
    detection is its hit; otherwise it is a false detection (a detection of a bend that
    does not count, a second detection of a curve, or one on no curve at all).

    Parameters
    ----------
    true_spans : sequence of (start, end)
        True curves.
    detected_spans : sequence of (start, end)
        Detections, same axis and unit.
    counts : sequence of bool, optional
        Which true spans count (default: all).

    Returns
    -------
    CurveMatch
    """
    counts = [True] * len(true_spans) if counts is None else [bool(c) for c in counts]
    counting = [i for i, c in enumerate(counts) if c]
    slot = {i: k for k, i in enumerate(counting)}
    hits: list = [None] * len(counting)
    false, false_on = [], []
    for j, (a, b) in enumerate(detected_spans):
        best, ov = None, 0.0
        for i, (s0, s1) in enumerate(true_spans):
            o = min(b, s1) - max(a, s0)
            if o > ov:
                best, ov = i, o
        if best is not None and counts[best] and hits[slot[best]] is None:
            hits[slot[best]] = j
            continue
        false.append(j)
        false_on.append(best)
    return CurveMatch(hits, false, false_on, counting)


# ------------------------------------------------------------------------------- truth
def load_truth(path: str | os.PathLike) -> dict:
    """Read a truth file written by ``roadclass simulate``; errors name the file."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"truth: no such file {str(path)!r}")
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"truth {p}: not a JSON file ({' '.join(str(exc).split())})") from None
    if not isinstance(d, dict) or d.get("schema") != TRUTH_SCHEMA:
        raise ValueError(f"truth {p}: not a truth file of roadclass simulate (schema {TRUTH_SCHEMA!r})")
    return d


def _rel(est, true):
    if est is None or true is None or true == 0:
        return None
    return est / true - 1.0


def compare_with_truth(profile: Mapping, truth: Mapping, buffers: Mapping | None = None) -> dict:
    """Estimated vs true usage profile.

    Parameters
    ----------
    profile : mapping
        A usage profile in its JSON form (with time stamps: matching is by time).
    truth : mapping
        The truth profile of the ride (``models.ride.VirtualRide.truth_profile``).
    buffers : mapping, optional
        :attr:`UsageProfile.buffers`, for the per-buffer class accuracy.

    Returns
    -------
    dict
        ``distance_m`` {estimated, true, rel_err}; ``road_class_distance_m`` {class:
        {estimated, true, diff, rel_err}} (diff = estimated - true [m]); ``buffers``
        (classified share, accuracy with its 95 % Wilson interval, confusion matrix
        with ``axes`` = rows true, columns predicted, distance-weighted accuracy);
        ``curves`` (n_true, detected, missed, false, per true curve the matched
        estimate and the errors of radius vs the minimum radius, angle and curviness,
        max |errors|, both histograms); ``curviness_per_km`` and ``hilliness_per_km``
        per complete segment; ``elevation_gain_m`` {positive, negative: {estimated,
        true, rel_err}}.
    """
    out: dict = {"ride": truth.get("ride")}
    out["distance_m"] = {"estimated": profile["distance_m"], "true": truth["distance_m"],
                         "rel_err": _rel(profile["distance_m"], truth["distance_m"])}
    rows = {}
    for c in list(ROAD_CLASSES) + ["unclassified"]:
        e = float(profile["road_class_distance_m"][c])
        t = float(truth["road_class_distance_m"].get(c, 0.0))
        rows[c] = {"estimated": e, "true": t, "diff": e - t, "rel_err": _rel(e, t)}
    out["road_class_distance_m"] = rows
    out["road_class_distance_m_axes"] = "diff = estimated - true [m]; rel_err relative to the true distance"

    tsegs = truth.get("segments", [])
    out["segments"] = [{"t_start_s": x["t_start_s"], "t_end_s": x["t_end_s"], "distance_m": x["distance_m"],
                        "road_class": x["road_class"]} for x in tsegs]
    if buffers is not None and tsegs:
        tb = np.array([s["t_start_s"] for s in tsegs] + [tsegs[-1]["t_end_s"]])
        tcls = [s["road_class"] for s in tsegs]
        mid = buffers["t_start"] + 0.5 * buffers["n"] / float(profile["source"]["fs_hz"])
        j = np.clip(np.searchsorted(tb, mid, side="right") - 1, 0, len(tcls) - 1)
        true_c = [tcls[k] for k in j]
        pred_c = [ROAD_CLASSES[k] if k >= 0 else None for k in buffers["class_index"]]
        ok = np.array([p is not None for p in pred_c])
        cm = confusion_matrix(true_c, pred_c)
        sc = class_scores(cm)
        dist = buffers["distance"]
        same = np.array([p == t for p, t in zip(pred_c, true_c)])
        out["buffers"] = {
            "n": int(len(pred_c)),
            "classified": int(ok.sum()),
            "classified_share": float(ok.mean()) if ok.size else None,
            "accuracy": sc.accuracy,
            "accuracy_ci95": list(sc.ci95),
            "distance_weighted_accuracy": float(dist[same].sum() / dist[ok].sum()) if dist[ok].sum() > 0 else None,
            "max_class_error": sc.max_class_error,
            "confusion": cm.tolist(),
            "confusion_axes": CONFUSION_AXES,
            "labels": list(ROAD_CLASSES),
        }

    if profile.get("curves") is not None and "curves" in truth:
        out["curves"] = _compare_curves(profile, truth)
    if profile.get("curviness_per_km") is not None and "curviness_per_km" in truth:
        est = {s["index"]: s for s in profile["curviness_per_km"]["segments"] if s["complete"]}
        segs = []
        for s in truth["curviness_per_km"]["segments"]:
            e = est.get(s["index"])
            if s["complete"] and e is not None:
                segs.append({"index": s["index"], "estimated": e["curviness_rad"], "true": s["curviness_rad"],
                             "rel_err": _rel(e["curviness_rad"], s["curviness_rad"])})
        out["curviness_per_km"] = {
            "segments": segs,
            "mean_rad_per_km": {"estimated": profile["curviness_per_km"]["mean_rad_per_km"],
                                "true": truth["curviness_per_km"]["mean_rad_per_km"]},
        }
    if profile.get("elevation_gain_m") is not None and "elevation_gain_m" in truth:
        e, t = profile["elevation_gain_m"], truth["elevation_gain_m"]
        out["elevation_gain_m"] = {k: {"estimated": e[k], "true": t[k], "rel_err": _rel(e[k], t[k])}
                                   for k in ("positive", "negative")}
        out["elevation_gain_m"]["source"] = e["source"]
        est = {s["index"]: s for s in profile["hilliness_per_km"]["segments"] if s["complete"]}
        segs = []
        for s in truth["hilliness_per_km"]["segments"]:
            x = est.get(s["index"])
            if s["complete"] and x is not None:
                segs.append({"index": s["index"], "h_p_m": x["h_p_m"], "h_p_true_m": s["h_p_m"],
                             "h_n_m": x["h_n_m"], "h_n_true_m": s["h_n_m"]})
        out["hilliness_per_km"] = {"segments": segs}
    return out


def _compare_curves(profile: Mapping, truth: Mapping) -> dict:
    from roadclass.models.ride import curve_histogram  # the ride models (scipy.signal) only for a truth file

    est = profile["curves"]
    tru = truth["curves"]
    m = match_spans([(c["t_start_s"], c["t_end_s"]) for c in tru], [(e["t_start_s"], e["t_end_s"]) for e in est])
    rows = []
    for c, hit in zip(tru, m.hits):
        row = {"label": c.get("label", ""), "direction": c["direction"], "t_start_true_s": c["t_start_s"],
               "t_end_true_s": c["t_end_s"], "min_radius_m": c["min_radius_m"], "mean_radius_true_m": c["mean_radius_m"],
               "angle_true_deg": c["mean_angle_deg"], "curviness_true_rad": c["curviness_rad"], "estimate": None}
        if hit is not None:
            e = est[hit]
            row["estimate"] = {k: e[k] for k in ("t_start_s", "t_end_s", "mean_radius_m", "mean_angle_deg",
                                                 "curviness_rad", "direction")}
            row["radius_err"] = _rel(e["mean_radius_m"], c["min_radius_m"])
            row["angle_err"] = _rel(e["mean_angle_deg"], c["mean_angle_deg"])
            row["curviness_err"] = _rel(e["curviness_rad"], c["curviness_rad"])
            row["direction_ok"] = e["direction"] == c["direction"]
        rows.append(row)
    false = [{k: est[j][k] for k in ("t_start_s", "t_end_s", "mean_radius_m", "mean_angle_deg")} for j in m.false]

    def worst(key):
        vals = [abs(r[key]) for r in rows if r.get(key) is not None]
        return max(vals) if vals else None

    cc = profile["curve_counts"]
    inf = math.inf
    re_ = [x if x is not None else inf for x in cc["radius_edges_m"]]
    ae_ = [math.radians(x) if x is not None else inf for x in cc["angle_edges_deg"]]
    true_counts = curve_histogram([c["min_radius_m"] for c in tru], [math.radians(c["mean_angle_deg"]) for c in tru],
                                  re_, ae_)
    est_counts = np.asarray(cc["counts"])
    return {
        "n_true": len(tru),
        "detected": sum(r["estimate"] is not None for r in rows),
        "missed": sum(r["estimate"] is None for r in rows),
        "false": len(false),
        "false_list": false,
        "curves": rows,
        "max_abs_radius_err": worst("radius_err"),
        "max_abs_angle_err": worst("angle_err"),
        "max_abs_curviness_err": worst("curviness_err"),
        "radius_reference": "the curve's minimum radius R (r_bar overestimates it by the clothoid share)",
        "counts_estimated": est_counts.tolist(),
        "counts_true": true_counts.tolist(),
        "counts_cells_differing": int(np.abs(est_counts - true_counts).sum()),
    }
