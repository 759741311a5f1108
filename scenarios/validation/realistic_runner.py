"""The realistic scenario family (``kind = "realistic"``, issue 9 part 2): the road profile
estimator in the reality twin's world (``roadclass.models.twin``) instead of the linear
model it inverts.

Worlds
------
``"ideal"`` -- the twin with every effect off (``TwinParams.with_effects()``: the linear
model of the paper with the linear simulator's sensors); one world per twin effect
(``models.twin.params.EFFECTS``) switched on alone at its default magnitude
(``TwinParams.with_effects(name, base=...)``); ``"all"`` -- every effect together.  The
base the effects are taken from is the catalogue vehicle's twin
(``models.twin.vehicles.VEHICLES``) with the scenario's payload variant
(``models.twin.vehicles.PAYLOADS``): the twin's own default payload is none, so the
``payload`` effect needs a payload variant to mean anything.

What the estimator is given
---------------------------
Only what a user has: the nominal ``VehicleParams`` of the bike (the catalogue's design
vehicle, rider only -- not the twin's payload, progression, stops, ...), the default
estimator settings of each variant, and the log as a user would read it: every twin
ride is written as a CSV log (``scenarios.sources.write_csv``: the received frames with
their jittered time stamps, dropped frames missing) and read back onto the 100 Hz time
base with ``scenarios.sources.read_log`` (short gaps bridged, as ``roadclass analyze``
does).

What the estimator knows of the vehicle (``run(..., vehicle_knowledge=)``)
------------------------------------------------------------------------
``"nominal"`` (default) -- the design ``VehicleParams`` above.  ``"calibrated"`` -- what
``estimators.calibrate.calibrate`` fits (the payload from the sag of the travel sensors)
from a *different* ride of the same world: the full ``[ramp]`` track (also under
``quick``) of a tuning seed (``calibration_seed``, default the first of
``tuning_seeds``; a seed the run scores is refused), starting from the catalogue bike's
nominal vehicle and springs (``estimators.calibrate.catalogue_nominal``: its manual's
sag, travel and progression), the travel mode (absolute or about the equilibrium) as
the world's sensors.  ``"oracle"`` -- the twin's own loaded vehicle (the payload known
exactly; a diagnostic bound, not what a user has).  ``profile_options`` may give
``contact_length = "vehicle"``: the tyre contact length of the vehicle the estimator
uses (``estimators.profile.tyre_contact_length``; a payload lengthens the patch), or
``contact_length = "fitted"`` (with ``"calibrated"``): the tyre's effective contact length,
the tyre model and the seal friction fitted on the calibration seed's ramp and
constant-speed rides (``estimators.calibrate.fit_contact``, as ``roadclass calibrate``
does on its ride).

``profile_options`` may also give ``sensor_cutoff_hz = "world"``: the deflection
sensors' anti-alias cutoff as the world's potentiometer spec states it
(:func:`sensor_cutoff`; the ``"hold"`` and ``"calibrated"`` knowledge do), and the
contact length is then fitted for that filter.

Measured on the held-out seeds 9101-9102 (calibration ride: tuning seed 9201; ramp and
constant tracks pooled; accuracy of the classified buffers / errors of 2+ classes;
nominal -> hold -> calibrated; the full table is in the README): ``"ml"`` on the
deflections -- ideal 99.8 -> 98.0 -> 99.6 %, all effects 60.8 % / 29 -> 97.0 % / 0 ->
97.9 % / 0 (92 % of the distance classified, + 8 % bounded); ``"robust"`` on the IMU --
ideal 99.7 -> 97.2 -> 99.7 %, payload 83.8 -> 89.6 -> 99.2 %, all effects 61.9 % / 51 ->
81.5 % / 0 -> 91.4 % / 0 (the calibration with the tyre model and the seal friction
fitted; with the contact length alone 97.3 % and 89.3 %).  ``"oracle"`` scored within about 1 point of ``"calibrated"``
(measured before the sensor filter was modelled): the payload is found.

Tracks
------
``"ramp"`` -- the paper's A-H track (Sec. 6.3, Fig. 13): the road of
``profile_runner.profile_track`` (the track ``profile_runner.simulate_ride`` drives) for
the ``[ramp]`` settings, driven with ``models.simulate.paper_ramp``.  ``"constant"`` --
one ride per class on a road of that class alone at a constant speed per class
(``[constant] speeds``); the first ``settle_s`` of each ride (the start from rest at
full speed) is cut from the log, which then holds ``duration_s`` exactly.

Scores
------
Per world x track x variant x sensor set, pooled over seeds (and the constant track's
classes), buffers scored by ``profile_runner.score_ride`` (true class: majority under the
front wheel): accuracy of the classified buffers with its 95 % Wilson interval, ``n``,
share of the distance classified (by the estimator's own distance, v-bar * buffer
length), bias (mean signed class error of the classified buffers [classes], > 0: reads
rougher than the road), errors of 2 or more classes, per-class recall, the confusion
matrix (rows true), unclassified buffers by reason, and the distances (classified,
unclassified, total; the true distance beside them).
"""
from __future__ import annotations

import dataclasses
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from roadclass.estimators.calibrate import CalibrationOptions, calibrate, catalogue_nominal, fit_contact
from roadclass.estimators.profile import SENSOR_OUTPUTS, VARIANTS, ProfileParams, hold_options, tyre_contact_length
from roadclass.models.constants import G_N
from roadclass.models import iso8608
from roadclass.models.road import build_track
from roadclass.models.simulate import constant_speed, paper_ramp
from roadclass.models.twin.params import EFFECTS, TwinParams
from roadclass.models.twin.simulate import TwinModel, simulate_twin
from roadclass.models.twin.vehicles import PAYLOADS, VEHICLES
from roadclass.models.vehicle import FullVehicleModel
from roadclass.scenarios.progress import progress as _progress
from roadclass.scenarios.sources import read_log, write_csv
from roadclass.scenarios.validation import profile_runner
from roadclass.scenarios.validation.metrics import CONFUSION_AXES, class_scores

__all__ = ["RealisticScenario", "RealisticValidation", "TRACKS", "RAMP_KEYS", "WORLD_IDEAL", "WORLD_ALL",
           "VEHICLE_KNOWLEDGE", "KNOWLEDGE", "knowledge_run_args", "world_params", "catalogue", "twin_ride",
           "ramp_rides", "constant_rides",
           "score_rows", "estimator_vehicle", "run"]

#: Tracks of the family.
TRACKS: tuple[str, ...] = ("ramp", "constant")
#: Keys of the ``[ramp]`` table (fields of ``profile_runner.ProfileScenario`` that shape
#: the track and the speed; the sensors' rate and filters are the twin's).
RAMP_KEYS: tuple[str, ...] = ("classes", "duration_s", "v_start", "v_max", "generator", "convention",
                              "transition_m", "dx")
#: World names besides the effects.
WORLD_IDEAL, WORLD_ALL = "ideal", "all"
_CONSTANT_KEYS = ("duration_s", "settle_s", "speeds")
#: What the estimator may know of the vehicle (``run(..., vehicle_knowledge=)``, module docstring).
VEHICLE_KNOWLEDGE: tuple[str, ...] = ("nominal", "calibrated", "oracle")
#: Margin of road beyond the last front-wheel position of a constant-speed ride [s of
#: driving] (the twin's anti-alias filter looks ahead a fraction of a second) plus [m].
_ROAD_MARGIN = (1.0, 5.0)


def _tuple(v):
    return tuple(v) if isinstance(v, list) else v


@dataclass(frozen=True)
class RealisticScenario:
    """A realistic scenario (TOML keys of the same names, see
    ``scenarios/validation/realistic.toml``).

    Attributes
    ----------
    name, description : str
    vehicle : str
        Catalogue vehicle (``models.twin.vehicles.VEHICLES``): the twin rides it, the
        estimator gets its nominal ``VehicleParams``.  Caveat for "sport" and
        "touring": ``TwinParams.with_effects`` builds a single-effect world on
        ``TwinParams.ideal()``, which keeps the paper bike's travel (0.19 / 0.20 m) and
        engine, so their single-effect worlds of end stops and engine vibration are
        not quite those bikes' (``"all"`` is the bike's own twin); the default is
        "paper", for which they agree.
    payload : str
        Payload variant (``PAYLOADS``) of the ``payload`` effect and of ``"all"``.
    effects : tuple of str
        Effects run alone (``models.twin.params.EFFECTS``), one world each.
    together : bool
        Also the world ``"all"`` (every effect of ``EFFECTS`` at once).
    tracks : tuple of str
        ``TRACKS`` to drive.
    ramp : dict
        ``RAMP_KEYS`` of the A-H ramp track (defaults: those of ``ProfileScenario``).
    constant : dict
        ``duration_s`` [s] scored per class, ``settle_s`` [s] cut before it,
        ``speeds`` {class: speed [m/s]}.
    buffer_s : float
        Buffer length [s].
    variants : tuple of str
        Estimator variants (``estimators.profile.VARIANTS``).
    sensor_sets : dict
        Name -> tuple of log channels (``estimators.profile.SENSOR_OUTPUTS``).
    seeds, tuning_seeds : tuple of int
        Validation seeds and the seeds kept for tuning estimators (never run here).
    quick : dict
        Overrides of these fields for ``run(..., quick=True)`` (tests).
    """

    name: str
    description: str = ""
    vehicle: str = "paper"
    payload: str = "passenger"
    effects: tuple = tuple(EFFECTS)
    together: bool = True
    tracks: tuple = TRACKS
    ramp: dict = field(default_factory=dict)
    constant: dict = field(default_factory=dict)
    buffer_s: float = 1.0
    variants: tuple = VARIANTS
    sensor_sets: dict = field(default_factory=lambda: {"deflections": ("defl_front", "defl_rear"),
                                                        "imu": ("acc_body", "pitch_rate")})
    seeds: tuple = (1,)
    tuning_seeds: tuple = ()
    quick: dict = field(default_factory=dict)

    @classmethod
    def from_config(cls, cfg: dict) -> "RealisticScenario":
        """From a parsed scenario TOML; unknown keys raise ValueError naming the valid ones."""
        names = {f.name for f in dataclasses.fields(cls)}
        extra = sorted(set(cfg) - names - {"kind", "_source"})
        if extra:
            raise ValueError(f"scenario {cfg.get('name')!r}: unknown key(s) {', '.join(extra)}; "
                             f"valid: {', '.join(sorted(names))}")
        kw = {k: _tuple(v) for k, v in cfg.items() if k in names}
        if "sensor_sets" in kw and isinstance(kw["sensor_sets"], dict):
            kw["sensor_sets"] = {k: _tuple(v) for k, v in kw["sensor_sets"].items()}
        return cls(**kw)

    def __post_init__(self):
        w = f"scenario {self.name!r}"
        if self.vehicle not in VEHICLES:
            raise ValueError(f"{w}: vehicle: unknown {self.vehicle!r}; valid: {', '.join(VEHICLES)}")
        if self.payload not in PAYLOADS:
            raise ValueError(f"{w}: payload: unknown {self.payload!r}; valid: {', '.join(PAYLOADS)}")
        bad = [e for e in self.effects if e not in EFFECTS]
        if bad:
            raise ValueError(f"{w}: effects: unknown {', '.join(map(repr, bad))}; valid: {', '.join(EFFECTS)}")
        if len(set(self.effects)) != len(self.effects):
            raise ValueError(f"{w}: effects: each effect once, got {list(self.effects)}")
        if not isinstance(self.together, bool):
            raise ValueError(f"{w}: together: must be true or false, got {self.together!r}")
        bad = [t for t in self.tracks if t not in TRACKS]
        if bad or not self.tracks:
            raise ValueError(f"{w}: tracks: need one or more of {', '.join(TRACKS)}, got {list(self.tracks)}")
        for v in self.variants:
            if v not in VARIANTS:
                raise ValueError(f"{w}: variants: unknown {v!r}; valid: {', '.join(VARIANTS)}")
        if not self.variants:
            raise ValueError(f"{w}: variants: need at least one")
        if not isinstance(self.sensor_sets, dict) or not self.sensor_sets:
            raise ValueError(f"{w}: sensor_sets: need a table of name = [channels]")
        for k, chans in self.sensor_sets.items():
            bad = [c for c in (chans if isinstance(chans, tuple) else ()) if c not in SENSOR_OUTPUTS]
            if not isinstance(chans, tuple) or not chans or bad:
                raise ValueError(f"{w}: sensor_sets.{k}: need a list of channels from "
                                 f"{', '.join(SENSOR_OUTPUTS)}, got {chans!r}")
        if not self.seeds:
            raise ValueError(f"{w}: seeds: need at least one seed")
        both = sorted(set(self.seeds) & set(self.tuning_seeds))
        if both:
            raise ValueError(f"{w}: seeds {both} are also tuning_seeds; validation and tuning seeds must differ")
        for tname, table, keys in (("ramp", self.ramp, RAMP_KEYS), ("constant", self.constant, _CONSTANT_KEYS)):
            if not isinstance(table, dict):
                raise ValueError(f"{w}: {tname}: must be a table, got {table!r}")
            bad = sorted(set(table) - set(keys))
            if bad:
                raise ValueError(f"{w}: {tname}: unknown key(s) {', '.join(bad)}; valid: {', '.join(keys)}")
        self.ramp_scenario()  # validates the ramp track
        c = self.constant_settings()
        for k in ("duration_s", "settle_s"):
            v = c[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (v > 0 if k == "duration_s" else v >= 0):
                raise ValueError(f"{w}: constant.{k}: must be a number {'> 0' if k == 'duration_s' else '>= 0'} "
                                 f"[s], got {v!r}")
        if not isinstance(c["speeds"], dict) or not c["speeds"]:
            raise ValueError(f"{w}: constant.speeds: need a table class = speed [m/s]")
        for cls_, v in c["speeds"].items():
            iso8608.validate_road_class(cls_)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 3.0:
                raise ValueError(f"{w}: constant.speeds.{cls_}: must be a speed >= 3 m/s (the estimator's "
                                 f"v_min), got {v!r}")
        if not isinstance(self.quick, dict):
            raise ValueError(f"{w}: quick: must be a table of overrides, got {self.quick!r}")
        bad = sorted(set(self.quick) - ({f.name for f in dataclasses.fields(self)} - {"name", "quick"}))
        if bad:
            raise ValueError(f"{w}: quick: unknown key(s) {', '.join(bad)}")

    def ramp_scenario(self) -> profile_runner.ProfileScenario:
        """The A-H ramp track as a ``ProfileScenario`` (its track fields; the sensor
        fields of the linear simulator are not used by the twin)."""
        return profile_runner.ProfileScenario.from_config(
            {"name": f"{self.name}:ramp", "seeds": list(self.seeds), "variants": list(self.variants),
             **{k: (list(v) if isinstance(v, tuple) else v) for k, v in self.ramp.items()}})

    def constant_settings(self) -> dict:
        """``[constant]`` with defaults: 30 s per class after 2 s settling, speeds from
        A 45 to H 3.6 m/s in equal ratios (the issue's end points)."""
        ratio = (3.6 / 45.0) ** (1 / 7)
        speeds = {c: round(45.0 * ratio**k, 1) for k, c in enumerate(iso8608.ROAD_CLASSES)}
        return {"duration_s": 30.0, "settle_s": 2.0, "speeds": speeds, **self.constant}

    def quick_subset(self) -> "RealisticScenario":
        """This scenario with the ``quick`` overrides applied."""
        q = {k: _tuple(v) for k, v in self.quick.items()}
        if "sensor_sets" in q:
            q["sensor_sets"] = {k: _tuple(v) for k, v in q["sensor_sets"].items()}
        return dataclasses.replace(self, **q, quick={})

    def worlds(self) -> list[str]:
        """World names in table order: ideal, each effect, all."""
        return [WORLD_IDEAL, *self.effects] + ([WORLD_ALL] if self.together else [])

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def world_params(world: str, base: TwinParams) -> TwinParams:
    """Twin parameters of a world: ``"ideal"``, an effect name of ``EFFECTS`` or ``"all"``."""
    if world == WORLD_IDEAL:
        return TwinParams.with_effects(base=base)
    if world == WORLD_ALL:
        return TwinParams.with_effects(*EFFECTS, base=base)
    if world not in EFFECTS:
        raise ValueError(f"world: unknown {world!r}; valid: {WORLD_IDEAL}, {', '.join(EFFECTS)}, {WORLD_ALL}")
    return TwinParams.with_effects(world, base=base)


def twin_ride(vehicle, road, speed, params: TwinParams, rng: np.random.Generator, seed: int, workdir: Path,
              settle_s: float = 0.0, until_s: float | None = None) -> tuple[profile_runner.Ride, dict]:
    """Drive the twin, write its log as CSV and read it back as a user would; the truth
    (class under the front wheel) on the log's time base.

    Parameters
    ----------
    vehicle : VehicleParams
        Design vehicle of the twin.
    road : RoadProfile
        The road (its class per position is the truth).
    speed : SpeedProfile
        Speed over time.
    params : TwinParams
        The world.
    rng : numpy.random.Generator
        Sensor noise and bus randomness.
    seed : int
        Recorded in the ride.
    workdir : Path
        Folder for the temporary log.
    settle_s : float
        Log time cut from the start [s].
    until_s : float, optional
        Log time from which on the log is cut [s] (None: keep to the end).

    Returns
    -------
    (profile_runner.Ride, dict)
        The ride (signals on the 100 Hz time base) and twin diagnostics: share of the
        frames in which a tyre's force reached zero (``TwinResult.to_dict``'s
        lift-off share; a tyre that cannot lift off pulls then), frames received /
        sent, largest travel per end [m].
    """
    t0 = time.perf_counter()
    res = simulate_twin(vehicle, road, speed, params, rng=rng)
    t1 = time.perf_counter()
    path = Path(workdir) / "twin_log.csv"
    write_csv(path, res.signals())
    sig = read_log(path, fs=res.fs)
    path.unlink()
    tr = res.truth
    t_true = sig["time"] - params.can.latency  # sampling instant of each log time
    keep = t_true >= settle_s - 1e-9
    if until_s is not None:
        keep &= t_true < until_s - 1e-9
    sig = {k: v[keep] for k, v in sig.items()}
    x = np.interp(t_true[keep], tr["sample_time"], tr["x_front"])
    truth = road.class_at(x)
    seg = road.segments()
    starts = [s["start_m"] for s in seg[1:]]
    change_t = [float(np.interp(xs, x, sig["time"])) for xs in starts if x[0] < xs <= x[-1]]
    change_c = [s["road_class"] for s in seg[1:] if x[0] < s["start_m"] <= x[-1]]
    dxs = np.diff(x, prepend=x[0])
    true_dist = {c: float(dxs[truth == c].sum()) for c in iso8608.ROAD_CLASSES}
    ride = profile_runner.Ride(seed, sig, truth, change_t, change_c, true_dist,
                               {"simulate_s": t1 - t0, "log_s": time.perf_counter() - t1})
    s = res.to_dict()
    diag = {"lift_off_share": s["lift_off_share"], "frames_received": s["n_received"], "frames": s["n_frames"],
            "max_travel_m": {"front": float(np.max(tr["travel_front"])), "rear": float(np.max(tr["travel_rear"]))}}
    return ride, diag


def ramp_rides(scn: RealisticScenario, world: str, seed: int, road, workdir: Path,
               params: TwinParams | None = None) -> list:
    """The A-H ramp ride of ``world`` for ``seed`` on ``road`` (``profile_track``);
    ``params`` replaces the world's twin parameters (a sweep's scaled effect)."""
    vehicle, base = catalogue(scn)
    rs = scn.ramp_scenario()
    speed = paper_ramp(rs.classes, rs.duration_s, rs.v_start, rs.v_max)
    rng = np.random.default_rng([seed, 2, 0])  # the same noise in every world
    tp = world_params(world, base) if params is None else params
    return [twin_ride(vehicle, road, speed, tp, rng, seed, workdir)]


def constant_roads(scn: RealisticScenario, seed: int) -> dict:
    """One road per class of ``[constant] speeds`` for ``seed``: class, length for the
    ride plus margin [m] (a road of its own per class, independent of the others)."""
    vehicle, _ = catalogue(scn)
    c = scn.constant_settings()
    rs = scn.ramp_scenario()  # the same road generator as the ramp track
    out = {}
    for k, (cls_, v) in enumerate(c["speeds"].items()):
        length = v * (c["settle_s"] + c["duration_s"] + _ROAD_MARGIN[0]) + vehicle.p + _ROAD_MARGIN[1]
        out[cls_] = build_track([(cls_, length)], dx=rs.dx, generator=rs.generator, convention=rs.convention,
                                rng=np.random.default_rng([seed, 1, k]))
    return out


def constant_rides(scn: RealisticScenario, world: str, seed: int, roads: dict, workdir: Path,
                   params: TwinParams | None = None) -> list:
    """One constant-speed ride per class of ``world`` for ``seed`` on ``roads``
    (:func:`constant_roads`); ``params`` replaces the world's twin parameters."""
    vehicle, base = catalogue(scn)
    tp = world_params(world, base) if params is None else params
    c = scn.constant_settings()
    out = []
    for k, (cls_, v) in enumerate(c["speeds"].items()):
        rng = np.random.default_rng([seed, 2, 1 + k])
        out.append(twin_ride(vehicle, roads[cls_], constant_speed(float(v), c["settle_s"] + c["duration_s"]),
                             tp, rng, seed, workdir, settle_s=c["settle_s"],
                             until_s=c["settle_s"] + c["duration_s"]))
    return out


def catalogue(scn: RealisticScenario):
    """The scenario's catalogue vehicle: (design ``VehicleParams``, its ``TwinParams``
    with the scenario's payload variant) -- the base of every world."""
    vehicle, tp = VEHICLES[scn.vehicle]
    return vehicle, tp.replace(payload=PAYLOADS[scn.payload])


def pooled_scores(per_ride: list) -> dict:
    """Pool ``profile_runner.score_ride`` dicts of one cell (world, track, variant,
    sensor set): ``profile_runner.aggregate`` plus share classified, bias, errors of
    2+ classes and summed distances."""
    agg = profile_runner.aggregate(per_ride)
    cm = np.array(agg["confusion"])
    n = int(cm.sum())
    i, j = np.indices(cm.shape)
    est = {k: float(sum(r["class_distance_est_m"][k] for r in per_ride)) for k in per_ride[0]["class_distance_est_m"]}
    true = {k: float(sum(r["class_distance_true_m"][k] for r in per_ride)) for k in per_ride[0]["class_distance_true_m"]}
    classified = float(sum(est[c] for c in iso8608.ROAD_CLASSES))
    nb = {k: sum(r.get("bounds", {}).get(k, 0) for r in per_ride) for k in ("n", "right", "distance_m")}
    return {
        "accuracy": agg["accuracy"], "ci95": agg["ci95"], "n": n,
        "share_classified": 1.0 - est["unclassified"] / est["total"] if est["total"] > 0 else float("nan"),
        # lower bounds ("at least F") of buffers rejected by a validity check: share of the
        # distance, and how many held (true class >= bound)
        "share_bounded": nb["distance_m"] / est["total"] if est["total"] > 0 else float("nan"),
        "bounds": {"n": int(nb["n"]), "right": int(nb["right"])},
        "bias_classes": float(((j - i) * cm).sum() / n) if n else float("nan"),
        "errors_2plus": int(cm[np.abs(i - j) >= 2].sum()),
        "max_class_error": agg["max_class_error"],
        "recall": agg["recall"], "precision": agg["precision"], "confusion": agg["confusion"],
        "unclassified": agg["unclassified"],
        "n_buffers": int(sum(r["n_buffers"] for r in per_ride)),
        "distance_m": {"classified": classified, "unclassified": est["unclassified"], "total": est["total"],
                       "true": float(sum(true.values())), "per_class_est": {c: est[c] for c in iso8608.ROAD_CLASSES},
                       "per_class_true": {c: true[c] for c in iso8608.ROAD_CLASSES}},
        "reaction_time_mean_s": agg["reaction_time_mean_s"],
    }


def score_rows(rides: list, scn: RealisticScenario, model: FullVehicleModel, options: dict | None = None) -> dict:
    """Score rides (of one world and track) for every variant x sensor set:
    {(variant, sensor set): list of ``score_ride`` dicts without timelines}; ``options``:
    further ``ProfileParams`` fields for every cell (default none)."""
    out = {}
    for v in scn.variants:
        for sname, chans in scn.sensor_sets.items():
            rows = []
            for ride in rides:
                r = profile_runner.score_ride(ride, scn.buffer_s, v, chans, model, options=options)
                r.pop("timeline", None)
                rows.append(r)
            out[(v, sname)] = rows
    return out


@dataclass
class RealisticValidation:
    """Result of ``roadclass validate realistic``.

    Attributes
    ----------
    scenario : RealisticScenario
    seeds : list of int
    rows : list of dict
        One per world x track x variant x sensor set: keys ``world``, ``track``,
        ``variant``, ``sensor_set``, ``sensors`` and the scores of the module docstring.
    diagnostics : dict
        world -> track -> twin diagnostics (lift-off share, frames, travel), averaged
        (lift-off, frames summed, travel the maximum).
    timing : dict
    vehicle_knowledge : str
        ``VEHICLE_KNOWLEDGE``: what the estimator knew of the vehicle.
    calibration : dict
        world -> the estimator's vehicle (``vehicle``) and, for ``"calibrated"``, the
        calibration ride (``seed``) and ``CalibrationResult.to_dict()`` (``fit``);
        empty for ``"nominal"``.
    """

    scenario: RealisticScenario
    seeds: list
    rows: list
    diagnostics: dict
    timing: dict
    vehicle_knowledge: str = "nominal"
    calibration: dict = field(default_factory=dict)

    def row(self, world: str, track: str, variant: str, sensor_set: str) -> dict:
        """The row of one cell (KeyError if it was not run)."""
        for r in self.rows:
            if (r["world"], r["track"], r["variant"], r["sensor_set"]) == (world, track, variant, sensor_set):
                return r
        raise KeyError((world, track, variant, sensor_set))

    def to_dict(self) -> dict:
        return {"scenario": self.scenario.to_dict(), "kind": "realistic", "seeds": self.seeds,
                "buffer_s": self.scenario.buffer_s, "labels": list(iso8608.ROAD_CLASSES),
                "confusion_axes": CONFUSION_AXES, "worlds": self.scenario.worlds(),
                "tracks": list(self.scenario.tracks), "variants": list(self.scenario.variants),
                "sensor_sets": {k: list(v) for k, v in self.scenario.sensor_sets.items()},
                "rows": self.rows, "diagnostics": self.diagnostics, "timing": self.timing,
                **({} if self.vehicle_knowledge == "nominal" else
                   {"vehicle_knowledge": self.vehicle_knowledge, "calibration": self.calibration})}

    def summary(self) -> str:
        scn = self.scenario
        knows = {"nominal": "its nominal VehicleParams", "oracle": "the twin's loaded vehicle (oracle)",
                 "calibrated": "VehicleParams calibrated from a tuning ride per world"}[self.vehicle_knowledge]
        lines = [f"scenario {scn.name}: vehicle {scn.vehicle!r} (estimator: {knows}), "
                 f"payload of the payload effect {scn.payload!r}, seeds {self.seeds}, buffer_s = {scn.buffer_s:g} s",
                 "cell: accuracy % of classified buffers (n, share of distance classified, bias [classes], "
                 "errors of 2+ classes)"]
        run_worlds = [w for w in scn.worlds() if any(r["world"] == w for r in self.rows)]  # run(worlds=...)
        w0 = max(len(w) for w in run_worlds)
        for track in scn.tracks:
            for sname, chans in scn.sensor_sets.items():
                lines += ["", f"track {track}, sensors {sname} ({', '.join(chans)})",
                          f"{'world':<{w0}s}  " + "  ".join(f"{v:<30s}" for v in scn.variants)]
                for w in run_worlds:
                    cells = []
                    for v in scn.variants:
                        r = self.row(w, track, v, sname)
                        cells.append(f"{_pct(r['accuracy']):>5s} ({r['n']}, {_pct(r['share_classified'], 0)} %, "
                                     f"{r['bias_classes']:+.2f}, {r['errors_2plus']})")
                    lines.append(f"{w:<{w0}s}  " + "  ".join(f"{c:<30s}" for c in cells))
        v = "ml" if "ml" in scn.variants else scn.variants[0]
        for track in scn.tracks:
            for sname in scn.sensor_sets:
                lines += ["", f"per-class recall % ({v!r}, track {track}, sensors {sname})",
                          f"{'world':<{w0}s}  " + " ".join(f"{c:>4s}" for c in iso8608.ROAD_CLASSES)]
                for w in run_worlds:
                    rec = self.row(w, track, v, sname)["recall"]
                    lines.append(f"{w:<{w0}s}  " + " ".join(
                        f"{'--' if rec[c] is None else f'{100 * rec[c]:.0f}':>4s}" for c in iso8608.ROAD_CLASSES))
        lines.append("")
        lines.append("twin truth: share of time a tyre is unloaded (front/rear; where the tyre cannot lift off, "
                     "it pulls), largest travel from full extension (front/rear), frames lost on the bus:")
        for w, per in self.diagnostics.items():
            lines.append(f"  {w:<{w0}s}  " + "; ".join(
                f"{t}: unloaded {100 * d['lift_off_share']['front']:.1f}/{100 * d['lift_off_share']['rear']:.1f} %, "
                f"max travel {1e3 * d['max_travel_m']['front']:.0f}/{1e3 * d['max_travel_m']['rear']:.0f} mm, "
                f"lost {d['frames'] - d['frames_received']}" for t, d in per.items()))
        for w, c in self.calibration.items():
            v = c["vehicle"]
            fit = c.get("fit")
            extra = "" if fit is None else (f", payload {fit['payload_mass_kg']:+.1f} kg fitted from the ramp ride of "
                                            f"seed {c['seed']}")
            lines.append(f"  estimator's vehicle in {w}: m_s {v['m_s']:.1f} kg, b {v['b']:.3f} m, J_s {v['J_s']:.1f} "
                         f"kg m^2, k_ft {v['k_ft']:.0f}, k_rr {v['k_rr']:.0f} N/m{extra}")
        lines.append(f"wall time {self.timing['total_s']:.1f} s")
        return "\n".join(lines)


def _pct(x, digits=1):
    return "-" if x is None or not np.isfinite(x) else f"{100 * x:.{digits}f}"


def _pool_diag(diags: list) -> dict:
    n = len(diags)
    return {"lift_off_share": {w: float(sum(d["lift_off_share"][w] for d in diags) / n) for w in ("front", "rear")},
            "frames": int(sum(d["frames"] for d in diags)),
            "frames_received": int(sum(d["frames_received"] for d in diags)),
            "max_travel_m": {e: float(max(d["max_travel_m"][e] for d in diags)) for e in ("front", "rear")}}


#: What the estimator knows (``roadclass validate realistic --knowledge``, the report's
#: Robustness comparison): name -> (label, ``run`` arguments; ``"hold"`` stands for
#: ``estimators.profile.hold_options`` of the scenario's bike with each world's travel
#: sensors).
KNOWLEDGE: dict = {
    "nominal": ("nominal bike, each variant's defaults (point contact, no checks)", {}),
    "hold": ("nominal bike + real-bike options (validity checks with lower bounds, the static tyre contact "
             "filter, the travel sensors' filter from their spec, the line mask)", {"profile_options": "hold"}),
    "calibrated": ("bike, tyre contact length, tyre model and seal friction calibrated on a tuning seed's rides "
                   "(for the travel sensors' filter from their spec) + real-bike options",
                   {"profile_options": "hold", "contact_length": "fitted", "vehicle_knowledge": "calibrated"}),
}


def sensor_cutoff(tp: TwinParams) -> float:
    """The -3 dB frequency of the world's deflection sensors' anti-alias filter as their
    spec states it (``ProfileParams.sensor_cutoff_hz``; what the user knows of their
    sensors, like the travel convention): a Butterworth filter's cutoff, 0 for the
    linear simulator's flat FIR or none (the estimator models a 2nd-order filter, the
    twin's potentiometer)."""
    ch = tp.sensors.defl_front
    return float(ch.cutoff_hz) if ch.filter == "butterworth" else 0.0


def knowledge_run_args(name: str, scn: RealisticScenario) -> dict:
    """The keyword arguments of :func:`run` for a ``KNOWLEDGE`` entry."""
    if name not in KNOWLEDGE:
        raise ValueError(f"knowledge: unknown {name!r}; valid: {', '.join(KNOWLEDGE)}")
    kw = dict(KNOWLEDGE[name][1])
    if kw.get("profile_options") == "hold":
        opts = {**hold_options(catalogue(scn)[0]), "absolute_travel": "world", "sensor_cutoff_hz": "world"}
        if "contact_length" in kw:
            opts["contact_length"] = kw.pop("contact_length")
        kw["profile_options"] = opts
    return kw


def estimator_vehicle(scn: RealisticScenario, world: str, knowledge: str = "nominal",
                      calibration_seed: int | None = None, workdir: Path | None = None,
                      scored_seeds=(), fit_tyre: bool | None = None, fit_friction: bool | None = None) -> tuple:
    """The vehicle the estimator uses in ``world`` (module docstring): (VehicleParams,
    dict of what it is).

    Parameters
    ----------
    scn : RealisticScenario
        The scenario (its full ``[ramp]`` track is the calibration ride, also for a
        quick subset).
    world : str
        World name (:meth:`RealisticScenario.worlds`).
    knowledge : str
        ``VEHICLE_KNOWLEDGE``.
    calibration_seed : int, optional
        Seed of the calibration ride (default: the first tuning seed); must not be a
        validation seed.
    workdir : Path, optional
        Folder for the calibration ride's temporary log (default: a temporary one).
    scored_seeds : iterable of int
        Seeds of the rides the estimator is scored on besides the scenario's
        ``seeds``; the calibration seed must be none of them (a ride is never both
        fitted and scored).
    fit_tyre : bool or None
        ``"calibrated"``: choose the profile estimator's tyre model by the likelihood
        (``estimators.calibrate.fit_contact``; None, default: as ``roadclass
        calibrate`` does, ``CalibrationOptions.fit_tyre``); the dict says
        ``unilateral_tyre``, which ``contact_length = "fitted"`` takes with the contact
        length.
    fit_friction : bool or None
        ``"calibrated"``: fit the seal friction (``fit_contact(friction=True)``; None,
        default: ``CalibrationOptions.fit_friction``); the dict says ``friction_front``
        / ``friction_rear`` [N], which ``contact_length = "fitted"`` takes as well.
    """
    dflt = CalibrationOptions()
    fit_tyre = dflt.fit_tyre if fit_tyre is None else fit_tyre
    fit_friction = dflt.fit_friction if fit_friction is None else fit_friction
    vehicle, base = catalogue(scn)
    if knowledge not in VEHICLE_KNOWLEDGE:
        raise ValueError(f"vehicle_knowledge: unknown {knowledge!r}; valid: {', '.join(VEHICLE_KNOWLEDGE)}")
    if knowledge == "nominal":
        return vehicle, {"vehicle": vehicle.to_dict()}
    tp = world_params(world, base)
    if knowledge == "oracle":
        loaded = TwinModel(vehicle, tp).loaded
        return loaded, {"vehicle": loaded.to_dict()}
    if calibration_seed is None:
        if not scn.tuning_seeds:
            raise ValueError(f"scenario {scn.name!r}: vehicle_knowledge 'calibrated' needs tuning_seeds (or a "
                             "calibration_seed) for the calibration ride")
        calibration_seed = scn.tuning_seeds[0]
    scored = sorted(set(scn.seeds) | set(scored_seeds))
    if calibration_seed in scored:
        raise ValueError(f"calibration_seed {calibration_seed} is a seed the estimator is scored on ({scored}); "
                         f"calibrate on another ride (tuning_seeds: {list(scn.tuning_seeds)})")
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="roadclass-calibration-") as tmp:
            return estimator_vehicle(scn, world, knowledge, calibration_seed, Path(tmp), scored_seeds, fit_tyre,
                                     fit_friction)
    road = profile_runner.profile_track(scn.ramp_scenario(), calibration_seed, vehicle.p)
    (ride, _), = ramp_rides(scn, world, calibration_seed, road, Path(workdir))
    nominal, springs = catalogue_nominal(scn.vehicle)
    fit = calibrate(ride.signals, nominal, springs, absolute_travel=tp.sensors.absolute_travel,
                    buffer_s=scn.buffer_s, contact=False)
    # the tyre's effective contact length from the same seed's ramp and constant-speed
    # rides (more buffers at low and high speeds than the ramp alone: on tuning seeds
    # 9202-9203 the ramp alone gave 0.045 m in the ideal world, where the truth is 0)
    rides = [ride] + [r for r, _ in constant_rides(scn, world, calibration_seed, constant_roads(scn, calibration_seed),
                                                   Path(workdir))]
    contact = fit_contact([r.signals for r in rides], fit.vehicle, absolute_travel=tp.sensors.absolute_travel,
                          buffer_s=scn.buffer_s, sensor_cutoff_hz=sensor_cutoff(tp), tyre=fit_tyre,
                          friction=fit_friction)
    return fit.vehicle, {"vehicle": fit.vehicle.to_dict(), "seed": int(calibration_seed), "fit": fit.to_dict(),
                         "contact": None if contact is None else contact.to_dict(),
                         "contact_length_m": None if contact is None else contact.contact_length,
                         "unilateral_tyre": False if contact is None else contact.unilateral_tyre,
                         "friction_front": 0.0 if contact is None else contact.friction_front,
                         "friction_rear": 0.0 if contact is None else contact.friction_rear}


def _linear_sag(v) -> tuple[float, float]:
    # the sag the profile estimator's travel checks use for deflections about the
    # equilibrium (estimators.profile, "Validity"): m_s g b / (p k_ft), m_s g (p - b) / (p k_rr)
    return (v.m_s * G_N * v.b / v.p / v.k_ft, v.m_s * G_N * (v.p - v.b) / v.p / v.k_rr)


def _nominal_reference(opts: dict, nominal, used) -> dict:
    """For deflections about the *nominal* equilibrium (not absolute travel): the
    ``lift_off`` and ``travel`` checks of the profile estimator turn them into travel
    with the sag of the vehicle it is given (``_linear_sag``); a calibrated vehicle
    sags further, but the sensors' zero is still the nominal bike's.  With d_e the
    difference of the two sags of end e: ``limit_margin`` + min(d) (the lift-off check
    exact for the end with the smaller d and d_e - min(d) less sensitive for the
    other) and ``travel_e`` + d_e + min(d) (the travel check exact for both ends)."""
    d = [a - b for a, b in zip(_linear_sag(used), _linear_sag(nominal))]
    dm = min(d)
    dflt = {f.name: f.default for f in dataclasses.fields(ProfileParams)}
    get = lambda k: opts.get(k, dflt[k])  # noqa: E731
    return {"limit_margin": get("limit_margin") + dm, "travel_front": get("travel_front") + d[0] + dm,
            "travel_rear": get("travel_rear") + d[1] + dm}


def _resolve(config) -> RealisticScenario:
    return config if isinstance(config, RealisticScenario) else RealisticScenario.from_config(config)


def run(config, seeds=None, out=None, progress=True, *, quick=False, worlds=None,
        profile_options: dict | None = None, vehicle_knowledge: str = "nominal",
        calibration_seed: int | None = None, calibration_scenario=None, fit_tyre: bool | None = None,
        fit_friction: bool | None = None) -> RealisticValidation:
    """Run the realistic scenario family.

    Parameters
    ----------
    config : dict or RealisticScenario
        Parsed scenario TOML.
    seeds : list of int, optional
        Override the scenario's seeds.
    out : Path, optional
        Unused (the CLI writes the JSON); accepted for the common runner signature.
    progress : bool
        Progress bar on stderr.
    quick : bool
        Apply the scenario's ``quick`` overrides (a small subset for tests).
    worlds : list of str, optional
        Run only these worlds (names of :meth:`RealisticScenario.worlds`).
    profile_options : dict, optional
        Further ``estimators.profile.ProfileParams`` fields for every cell (default
        none: each variant's defaults).  ``absolute_travel = "world"`` takes it from
        the world's deflection sensors (what the user knows of their sensors);
        ``contact_length = "vehicle"`` from the estimator's vehicle.
    vehicle_knowledge : str
        What the estimator knows of the vehicle (``VEHICLE_KNOWLEDGE``, module
        docstring): ``"nominal"`` (default), ``"calibrated"`` or ``"oracle"``.
    calibration_seed : int, optional
        Seed of the calibration ride for ``"calibrated"`` (default the first tuning seed).
    calibration_scenario : dict or RealisticScenario, optional
        The scenario whose rides calibrate (default ``config``): a run of a cut-down
        scenario (the report's) still calibrates on the full one's rides.
    fit_tyre, fit_friction : bool or None
        The calibration chooses the tyre model, fits the seal friction
        (:func:`estimator_vehicle`; None, default: as ``roadclass calibrate`` does).
    """
    t_start = time.perf_counter()
    full = _resolve(config)
    if vehicle_knowledge not in VEHICLE_KNOWLEDGE:
        raise ValueError(f"vehicle_knowledge: unknown {vehicle_knowledge!r}; valid: {', '.join(VEHICLE_KNOWLEDGE)}")
    scn = full.quick_subset() if quick else full
    seeds = list(seeds) if seeds else list(scn.seeds)
    names = scn.worlds()
    if worlds is not None:
        bad = [w for w in worlds if w not in names]
        if bad:
            raise ValueError(f"worlds: unknown {bad}; this scenario has {', '.join(names)}")
        names = [w for w in names if w in worlds]
    vehicle, _ = catalogue(scn)
    models, calibration = {}, {}  # world -> the estimator's model (the nominal bike by default)
    cells = {}  # (world, track, variant, set) -> list of score dicts
    diags = {}
    timing = {"simulate_s": 0.0, "log_s": 0.0, "score_s": 0.0}
    jobs = [(s, w, t) for s in seeds for t in scn.tracks for w in names]
    roads = {}
    with tempfile.TemporaryDirectory(prefix="roadclass-realistic-") as tmp:
        t0 = time.perf_counter()
        for world in names:
            # the calibration ride: the full scenario's ramp (seed not a validation seed)
            v_est, info = estimator_vehicle(full if calibration_scenario is None else _resolve(calibration_scenario),
                                            world, vehicle_knowledge, calibration_seed, Path(tmp), seeds, fit_tyre,
                                            fit_friction)
            models[world] = FullVehicleModel(v_est)
            if vehicle_knowledge != "nominal":
                calibration[world] = info
        if vehicle_knowledge != "nominal":
            timing["calibrate_s"] = time.perf_counter() - t0
        for seed, world, track in _progress(jobs, scn.name, enabled=progress):
            if (seed, track) not in roads:
                roads = {(seed, track): (profile_runner.profile_track(scn.ramp_scenario(), seed, vehicle.p) if track == "ramp"
                                         else constant_roads(scn, seed))}
            road = roads[(seed, track)]
            rides = (ramp_rides if track == "ramp" else constant_rides)(scn, world, seed, road, Path(tmp))
            for ride, _ in rides:
                timing["simulate_s"] += ride.timing["simulate_s"]
                timing["log_s"] += ride.timing["log_s"]
            diags.setdefault(world, {}).setdefault(track, []).extend(d for _, d in rides)
            t0 = time.perf_counter()
            opts = dict(profile_options or {})
            if opts.get("absolute_travel") == "world":
                opts["absolute_travel"] = world_params(world, catalogue(scn)[1]).sensors.absolute_travel
            if opts.get("sensor_cutoff_hz") == "world":
                opts["sensor_cutoff_hz"] = sensor_cutoff(world_params(world, catalogue(scn)[1]))
            if opts.get("contact_length") == "vehicle":
                opts["contact_length"] = tyre_contact_length(models[world].params)
            elif opts.get("contact_length") == "fitted":  # what calibrate fitted on the calibration ride
                fitted = calibration.get(world, {}).get("contact_length_m")
                if fitted is None:
                    raise ValueError("profile_options contact_length='fitted' needs vehicle_knowledge='calibrated' "
                                     "and a calibration ride whose buffers pass the checks")
                opts["contact_length"] = fitted
                opts["unilateral_tyre"] = bool(calibration[world].get("unilateral_tyre", False))
                opts["friction_front"] = float(calibration[world].get("friction_front", 0.0))
                opts["friction_rear"] = float(calibration[world].get("friction_rear", 0.0))
            if opts.get("absolute_travel", False) is False and models[world].params != vehicle:
                opts.update(_nominal_reference(opts, vehicle, models[world].params))
            for (v, sname), rs in score_rows([r for r, _ in rides], scn, models[world], opts).items():
                cells.setdefault((world, track, v, sname), []).extend(rs)
            timing["score_s"] += time.perf_counter() - t0
    rows = []
    for w in names:
        for track in scn.tracks:
            for v in scn.variants:
                for sname, chans in scn.sensor_sets.items():
                    rows.append({"world": w, "track": track, "variant": v, "sensor_set": sname,
                                 "sensors": list(chans), **pooled_scores(cells[(w, track, v, sname)])})
    diagnostics = {w: {t: _pool_diag(d) for t, d in per.items()} for w, per in diags.items()}
    timing["total_s"] = time.perf_counter() - t_start
    return RealisticValidation(scn, seeds, rows, diagnostics, timing, vehicle_knowledge, calibration)
