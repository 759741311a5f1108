"""The road profile testbench: build the track, drive the model over it, estimate,
score (the paper, Sec. 6.3, Fig. 13, Table 5).

One simulated ride per seed serves every variant and buffer length, so the variants
are compared on exactly the same signals.  The estimator sees only the onboard
signals (time, speed, spring deflections); the truth (the class under the front
wheel) is used for scoring only.

True class of a buffer: the class under the front wheel for the majority of its
samples (the A-H ramp track changes class exactly at buffer edges for buffers that
divide 100 s; the rear wheel follows p = 1.5 m later).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from roadclass.estimators.profile import VARIANTS, ProfileParams, class_distance_summary, classify_log
from roadclass.models import iso8608
from roadclass.models.road import build_track, ramp_track_segments
from roadclass.models.simulate import paper_ramp, simulate
from roadclass.models.vehicle import FullVehicleModel, VehicleParams
from roadclass.scenarios.validation.metrics import CONFUSION_AXES, class_scores, confusion_matrix, format_confusion, reaction_times
from roadclass.scenarios.progress import progress as _progress

__all__ = ["ProfileScenario", "Ride", "profile_track", "simulate_ride", "score_ride", "aggregate", "run", "sweep_buffer",
           "ProfileValidation", "BufferSweep", "DEFAULT_BUFFERS", "buffer_truth"]

#: Buffer lengths of the sweep [s] (issue 3).
DEFAULT_BUFFERS: tuple = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)


@dataclass(frozen=True)
class ProfileScenario:
    """A road profile scenario (TOML keys of the same names; see
    ``scenarios/validation/paper_a_to_h.toml``)."""

    name: str
    classes: tuple = iso8608.ROAD_CLASSES
    duration_s: float = 100.0
    v_start: float = 3.0
    v_max: tuple | None = None
    fs: float = 100.0
    fs_internal: float = 1000.0
    antialias: str = "fir"
    buffer_s: float = 1.0
    variants: tuple = VARIANTS
    sensors: tuple = ("defl_front", "defl_rear")
    generator: str = "sinusoids"
    convention: str = "iso"
    transition_m: float = 5.0
    dx: float = 0.01
    seeds: tuple = (1, 2, 3, 4, 5)
    tuning_seeds: tuple = ()
    vehicle: dict = field(default_factory=dict)
    description: str = ""

    @classmethod
    def from_config(cls, cfg: dict) -> "ProfileScenario":
        names = {f.name for f in dataclasses.fields(cls)}
        extra = sorted(set(cfg) - names - {"kind", "_source"})
        if extra:
            raise ValueError(f"scenario {cfg.get('name')!r}: unknown key(s) {', '.join(extra)}; "
                             f"valid: {', '.join(sorted(names))}")
        kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in cfg.items() if k in names}
        return cls(**kw)

    def __post_init__(self):
        for c in self.classes:
            iso8608.validate_road_class(c)
        for v in self.variants:
            if v not in VARIANTS:
                raise ValueError(f"variants: unknown {v!r}; valid: {', '.join(VARIANTS)}")
        if not self.seeds:
            raise ValueError("seeds: need at least one seed")
        VehicleParams.from_dict(self.vehicle)  # validates the overrides

    def model(self) -> FullVehicleModel:
        return FullVehicleModel(VehicleParams.from_dict(self.vehicle))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class Ride:
    """One simulated ride: onboard signals, the truth under the front wheel, and the
    times at which the front wheel enters each segment."""

    seed: int
    signals: dict
    true_class: np.ndarray  # per sample, letters
    change_times: list
    change_classes: list
    true_distance: dict
    timing: dict


def profile_track(scn: ProfileScenario, seed: int, p: float):
    """The A-H track of ``scn`` for ``seed`` (the one :func:`simulate_ride` drives): the
    segments of the paper's ramp (or of ``v_max``), the first one longer by the
    wheelbase ``p`` [m] so that the front wheel starts at ``p``."""
    segs = ramp_track_segments(scn.classes, scn.duration_s, scn.v_start) if scn.v_max is None else [
        (c, scn.duration_s * (scn.v_start + v) / 2) for c, v in zip(scn.classes, scn.v_max)]
    if scn.v_max is not None:
        segs[-1] = (segs[-1][0], segs[-1][1] + 5.0)
    segs = [(c, L + (p if i == 0 else 0.0)) for i, (c, L) in enumerate(segs)]  # front wheel starts at p
    return build_track(segs, dx=scn.dx, transition=scn.transition_m, generator=scn.generator,
                       convention=scn.convention, seed=seed)


def simulate_ride(scn: ProfileScenario, seed: int, model: FullVehicleModel | None = None) -> Ride:
    """Generate the A-H track for ``seed`` (:func:`profile_track`) and drive the model over it."""
    model = model or scn.model()
    p = model.params.p
    t0 = time.perf_counter()
    road = profile_track(scn, seed, p)
    t1 = time.perf_counter()
    speed = paper_ramp(scn.classes, scn.duration_s, scn.v_start, scn.v_max)
    sim = simulate(model, road, speed, fs_out=scn.fs, fs_internal=scn.fs_internal, antialias=scn.antialias,
                   outputs=("s_ft", "s_rr", "acc_body", "pitch_rate"))
    t2 = time.perf_counter()
    truth = road.class_at(sim.x_front)
    starts = [s["start_m"] for s in road.segments()]
    classes = [s["road_class"] for s in road.segments()]
    change_t = [float(np.interp(x, sim.x_front, sim.time)) for x in starts[1:]]
    dxs = np.diff(sim.x_front, prepend=sim.x_front[0])
    true_dist = {c: float(dxs[truth == c].sum()) for c in iso8608.ROAD_CLASSES}
    return Ride(seed, sim.signals(), truth, change_t, classes[1:], true_dist,
                {"generate_s": t1 - t0, "simulate_s": t2 - t1})


def buffer_truth(true_class: np.ndarray, n: int, count: int) -> list:
    """True class of each of ``count`` buffers of ``n`` samples: the majority class of
    its samples (per-sample letters ``true_class``)."""
    out = []
    for i in range(count):
        seg = true_class[i * n:(i + 1) * n]
        if seg.size < n:
            out.append(None)
            continue
        vals, cnt = np.unique(seg, return_counts=True)
        out.append(str(vals[np.argmax(cnt)]))
    return out


def score_ride(ride: Ride, buffer_s: float, variant: str, sensors: Sequence[str], model: FullVehicleModel,
               fs: float = 100.0, options: dict | None = None) -> dict:
    """Classify one ride and score it: a plain dict (JSON-ready).  ``options``: further
    ``ProfileParams`` fields (default none: the variant's defaults)."""
    t0 = time.perf_counter()
    cfg = ProfileParams(buffer_s=buffer_s, fs=fs, variant=variant, sensors=tuple(sensors), **(options or {}))
    res = classify_log(ride.signals, cfg, model)
    el = time.perf_counter() - t0
    n = cfg.n_samples
    truth = buffer_truth(ride.true_class, n, len(res))
    pred = [r.road_class for r in res]
    cm = confusion_matrix(truth, pred)
    sc = class_scores(cm)
    unclassified = {}
    bounds = {"n": 0, "right": 0, "distance_m": 0.0}  # lower bounds of rejected buffers (at_least)
    classes = list(iso8608.ROAD_CLASSES)
    for r, t in zip(res, truth):
        if r.road_class is None:
            unclassified[r.reason] = unclassified.get(r.reason, 0) + 1
            if r.at_least is not None and t is not None:
                bounds["n"] += 1
                bounds["right"] += int(classes.index(t) >= classes.index(r.at_least))
                bounds["distance_m"] += r.distance
    rt = reaction_times(ride.change_times, ride.change_classes, [r.t_end for r in res], pred)
    dist = class_distance_summary(res)
    return {
        "seed": ride.seed, "variant": variant, "buffer_s": buffer_s,
        "confusion": cm.tolist(), **sc.to_dict(),
        "n_buffers": len(res), "unclassified": unclassified, "bounds": bounds,
        # keyed by the class entered at each change: time to its first correct buffer [s]
        "reaction_time_s": dict(zip(ride.change_classes, rt)),
        "class_distance_est_m": dist, "class_distance_true_m": ride.true_distance,
        "estimate_s": el, "real_time_factor": float(ride.signals["time"][-1] / el) if el > 0 else None,
        "timeline": {"t_end": [r.t_end for r in res], "pred": pred, "true": truth,
                     "mean_speed": [r.mean_speed for r in res],
                     "gd_n0": [None if not np.isfinite(r.gd_n0) else r.gd_n0 for r in res]},
    }


def aggregate(per_seed: list) -> dict:
    """Pool per-seed scores (from :func:`score_ride`) of one variant and buffer length:
    summed confusion matrix and its scores, accuracy spread over seeds, unclassified
    counts, reaction times and mean distances per class."""
    cm = np.sum([np.array(r["confusion"]) for r in per_seed], axis=0)
    sc = class_scores(cm)
    accs = [r["accuracy"] for r in per_seed]
    rts = [v for r in per_seed for v in r["reaction_time_s"].values() if v is not None]
    missed = sum(1 for r in per_seed for v in r["reaction_time_s"].values() if v is None)
    unc = {}
    for r in per_seed:
        for k, v in r["unclassified"].items():
            unc[k] = unc.get(k, 0) + v
    dist_est = {k: float(np.mean([r["class_distance_est_m"][k] for r in per_seed]))
                for k in per_seed[0]["class_distance_est_m"]}
    dist_true = {k: float(np.mean([r["class_distance_true_m"][k] for r in per_seed]))
                 for k in per_seed[0]["class_distance_true_m"]}
    return {
        "confusion": cm.tolist(), **sc.to_dict(),
        "accuracy_mean": float(np.mean(accs)), "accuracy_min": float(np.min(accs)),
        "accuracy_std": float(np.std(accs)), "accuracy_per_seed": accs,
        "unclassified": unc,
        "reaction_time_mean_s": float(np.mean(rts)) if rts else None,
        "reaction_time_max_s": float(np.max(rts)) if rts else None,
        "reaction_missed": missed,
        "class_distance_est_m": dist_est, "class_distance_true_m": dist_true,
        "estimate_s_mean": float(np.mean([r["estimate_s"] for r in per_seed])),
    }


@dataclass
class ProfileValidation:
    """Result of ``roadclass validate`` on a profile scenario."""

    scenario: ProfileScenario
    seeds: list
    buffer_s: float
    variants: dict  # variant -> aggregate dict
    per_seed: dict  # variant -> list of per-seed dicts
    timing: dict

    def to_dict(self, timelines: bool = False) -> dict:
        per = {v: [{k: x for k, x in r.items() if timelines or k != "timeline"} for r in rs]
               for v, rs in self.per_seed.items()}
        return {"scenario": self.scenario.to_dict(), "kind": "profile", "seeds": self.seeds,
                "buffer_s": self.buffer_s, "labels": list(iso8608.ROAD_CLASSES),
                "confusion_axes": CONFUSION_AXES, "variants": self.variants, "per_seed": per,
                "timing": self.timing}

    def summary(self) -> str:
        lines = [f"scenario {self.scenario.name}: seeds {self.seeds}, buffer_s = {self.buffer_s:g} s, "
                 f"generator {self.scenario.generator}, road convention {self.scenario.convention}",
                 f"confusion matrices: {CONFUSION_AXES}"]
        for v, agg in self.variants.items():
            lo, hi = agg["ci95"]
            lines += ["", f"variant {v!r}: accuracy {100 * agg['accuracy']:.2f} % (95 % CI {100 * lo:.2f}-"
                          f"{100 * hi:.2f} %, n = {agg['n']}), mean over seeds {100 * agg['accuracy_mean']:.2f} %, "
                          f"worst seed {100 * agg['accuracy_min']:.2f} %, largest class error "
                          f"{agg['max_class_error']}",
                      format_confusion(np.array(agg["confusion"]))]
            if agg["unclassified"]:
                lines.append("unclassified buffers: " + ", ".join(f"{k}: {n}" for k, n in agg["unclassified"].items()))
            rt, rm = agg["reaction_time_mean_s"], agg["reaction_time_max_s"]
            lines.append(f"reaction time after a class change: mean {'-' if rt is None else f'{rt:.2f}'} s, "
                         f"max {'-' if rm is None else f'{rm:.2f}'} s, never reached: {agg['reaction_missed']}")
        lines.append("")
        lines.append(f"wall time {self.timing['total_s']:.1f} s")
        return "\n".join(lines)


def _resolve(config: dict | ProfileScenario) -> ProfileScenario:
    return config if isinstance(config, ProfileScenario) else ProfileScenario.from_config(config)


def run(config, seeds=None, out=None, progress=True, *, buffer_s=None, variant=None) -> ProfileValidation:
    """Validate the road profile estimator on a scenario.

    Parameters
    ----------
    config : dict or ProfileScenario
        Parsed scenario TOML.
    seeds : list of int, optional
        Override the scenario's seeds.
    out : Path, optional
        Unused here (the CLI writes the JSON); accepted for the common runner signature.
    progress : bool
        Progress bar on stderr.
    buffer_s : float, optional
        Override Δt_buf [s].
    variant : str, optional
        Run one variant only.
    """
    t0 = time.perf_counter()
    scn = _resolve(config)
    seeds = list(seeds) if seeds else list(scn.seeds)
    buf = float(buffer_s) if buffer_s is not None else scn.buffer_s
    variants = [variant] if variant else list(scn.variants)
    for v in variants:
        if v not in VARIANTS:
            raise ValueError(f"variant: unknown {v!r}; valid: {', '.join(VARIANTS)}")
    model = scn.model()
    per_seed = {v: [] for v in variants}
    timing = {"generate_s": 0.0, "simulate_s": 0.0}
    for seed in _progress(seeds, f"{scn.name}", enabled=progress):
        ride = simulate_ride(scn, seed, model)
        for k in timing:
            timing[k] += ride.timing[k]
        for v in variants:
            per_seed[v].append(score_ride(ride, buf, v, scn.sensors, model, scn.fs))
    agg = {v: aggregate(rs) for v, rs in per_seed.items()}
    timing["total_s"] = time.perf_counter() - t0
    return ProfileValidation(scn, seeds, buf, agg, per_seed, timing)


@dataclass
class BufferSweep:
    """Accuracy and reaction time over buffer lengths, per variant."""

    scenario: ProfileScenario
    seeds: list
    buffers: list
    rows: list  # one aggregate dict per (variant, buffer_s)
    timing: dict

    def to_dict(self) -> dict:
        return {"scenario": self.scenario.to_dict(), "kind": "buffer_sweep", "seeds": self.seeds,
                "buffers_s": self.buffers, "labels": list(iso8608.ROAD_CLASSES),
                "confusion_axes": CONFUSION_AXES, "rows": self.rows, "timing": self.timing}

    def summary(self) -> str:
        lines = [f"buffer-length sweep on {self.scenario.name}, seeds {self.seeds}",
                 f"{'variant':10s} {'buffer_s':>8s} {'accuracy %':>10s} {'95 % CI':>15s} {'worst seed':>10s} "
                 f"{'max err':>7s} {'react mean s':>12s} {'react max s':>11s}  per-class recall %"]
        for r in self.rows:
            lo, hi = r["ci95"]
            rec = " ".join(f"{c}{'--' if r['recall'][c] is None else round(100 * r['recall'][c])}"
                           for c in iso8608.ROAD_CLASSES)
            rt = r["reaction_time_mean_s"]
            rm = r["reaction_time_max_s"]
            lines.append(f"{r['variant']:10s} {r['buffer_s']:8g} {100 * r['accuracy']:10.2f} "
                         f"{100 * lo:7.2f}-{100 * hi:6.2f} {100 * r['accuracy_min']:10.2f} {r['max_class_error']:7d} "
                         f"{'-' if rt is None else f'{rt:.2f}':>12s} {'-' if rm is None else f'{rm:.2f}':>11s}  {rec}")
        lines.append(f"wall time {self.timing['total_s']:.1f} s")
        return "\n".join(lines)


def sweep_buffer(config, seeds=None, out=None, progress=True, *, buffers=DEFAULT_BUFFERS, variant=None,
                 buffer_s=None) -> BufferSweep:
    """Accuracy, per-class accuracy and reaction time over buffer lengths (issue 3):
    one ride per seed, every (variant, buffer_s) scored on it."""
    if buffer_s is not None:
        buffers = [buffer_s]
    t0 = time.perf_counter()
    scn = _resolve(config)
    seeds = list(seeds) if seeds else list(scn.seeds)
    variants = [variant] if variant else list(scn.variants)
    model = scn.model()
    acc = {(v, b): [] for v in variants for b in buffers}
    for seed in _progress(seeds, f"sweep {scn.name}", enabled=progress):
        ride = simulate_ride(scn, seed, model)
        for v in variants:
            for b in buffers:
                acc[(v, b)].append(score_ride(ride, float(b), v, scn.sensors, model, scn.fs))
    rows = []
    for (v, b), rs in acc.items():
        rows.append({"variant": v, "buffer_s": float(b), **aggregate(rs)})
    return BufferSweep(scn, seeds, [float(b) for b in buffers], rows, {"total_s": time.perf_counter() - t0})
