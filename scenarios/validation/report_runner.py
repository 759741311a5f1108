"""The validation report's data: run the default validations, collect one plain dict.

``roadclass report`` (and ``make report``) calls :func:`run_report`, which calls
:func:`collect` and hands the result to :func:`reports.build.build`.  Everything the
report shows -- numbers *and* the arrays behind its figures -- is computed here, in the
``scenarios`` room; ``reports`` only formats and draws (docs/ARCHITECTURE.md).

What is run (default / ``quick=True``):

=====================  ===========================================  =======================
part                   source                                       quick
=====================  ===========================================  =======================
vehicle model          ``models.vehicle`` (Table 2, Eq. 26-29)      same
test track, PSD        ``models.road`` on the first profile seed    same
Table 1 IRI            ``scenarios.demo`` helpers, 3 x 4 km/class   1 x 4 km per class
profile estimator      ``paper_a_to_h``, its seeds, every variant   first seed only
buffer-length sweep    0.25 ... 8 s, every variant                  0.5, 1, 2 s
shaping-filter roads   ``shaping_filter_a_to_h``, ``ml`` variant    first seed only
curves                 ``curvy_road`` (exact + 3 noise seeds)       exact + 1 noise seed
hilliness              ``mountain_road`` (3 Kalman seeds, studies)  1 seed
robustness             ``realistic``'s quick subset with every      its quick subset (ideal,
                       effect alone, constant-speed track, every    2 effects, all; both
                       variant (28 s measured)                      tracks; 2 variants; 17 s)
=====================  ===========================================  =======================

The report leads with findings (:func:`findings`: what is reproduced, what is not, where
the model leaves physics, the worst errors), computed here from the runs; then every item
with a threshold gets a verdict.  Thresholds come from :mod:`.targets` (which the tests
read too), the paper's values from :mod:`.paper` (Tables 1 and 3 from
``models.iso8608``, Table 2 from ``VehicleParams``' defaults).
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import math
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np

from roadclass.estimators.profile import ProfileParams, classify_log
from roadclass.estimators.slope import SlopeParams, estimate_slope
from roadclass.models import iso8608
from roadclass.models.iso8608 import ROAD_CLASSES
from roadclass.models.rider import RiderParams, SensorParams, ride
from roadclass.models.route import route_from_dict
from roadclass.models.simulate import paper_ramp
from roadclass.models.vehicle import OUTPUTS, FullVehicleModel, VehicleParams
from roadclass.scenarios.jsonio import to_jsonable
from roadclass.scenarios.validation import curve_runner, demo, paper, profile_runner, realistic_runner, targets
from roadclass.scenarios.validation.config import load_scenario
from roadclass.scenarios.validation.metrics import CONFUSION_AXES

__all__ = ["VARIANT_ROLES", "collect", "findings", "robustness_scenario", "pool_tracks", "robustness_findings",
           "robustness_finding", "robustness_knowledge_finding", "robustness_checks", "ROBUSTNESS_CONFIGS", "run_report"]

REPO = Path(__file__).resolve().parents[2]

#: Version of the layout of :func:`collect`'s dict.
SCHEMA = "roadclass-report/1"

#: Which variant of the road profile estimator is whose (estimators/profile.py).
VARIANT_ROLES: dict = {
    "paper": "the paper's method as published (Sec. 5.4-5.5, Eq. 30-33): rectangular-window "
             "periodogram divided by |H|^2, Gaussian smoothing in the ten octave bands, "
             "minimum-distance classifier",
    "improved": "ours: the paper's octave-band classifier with a Hann window and each bin divided by "
                "its expected periodogram (leakage and rear delay exact), periodogram bias removed",
    "ml": "ours: maximum-likelihood fit of G_d(n0) over all usable bins (same spectra as 'improved'), "
          "class of the nearest ISO geometric mean -- the best variant on clean signals",
    "robust": "ours: 'ml' with a white sensor-noise floor fitted per buffer and sensor, kept where a "
              "likelihood-ratio test at 1 % calls for it -- close to 'ml' on clean signals, far above it "
              "with noisy sensors (analyze's default for an IMU)",
}

#: Scenario files of the report.
SCENARIOS: dict = {"profile": "paper_a_to_h", "shaping_filter": "shaping_filter_a_to_h",
                   "curves": "curvy_road", "hills": "mountain_road", "robustness": "realistic"}

#: What the estimator knows in the Robustness section's comparison (issue 9 part 3); the
#: first is the section's main table (``realistic_runner.KNOWLEDGE``).
ROBUSTNESS_CONFIGS: dict = realistic_runner.KNOWLEDGE

#: Fields of a realistic cell the Robustness section shows.
ROBUSTNESS_FIELDS: tuple = ("accuracy", "ci95", "n", "share_classified", "bias_classes", "errors_2plus",
                            "max_class_error", "recall")

#: Speed of the Bode plot [m/s] (the paper, Fig. 6) and the speed grid of the stack [m/s].
BODE_SPEED: float = 15.0
BODE_SPEEDS: tuple = (3.0, 5.0, 10.0, 15.0, 20.0, 30.0, 45.0, 60.0)

#: Root seed of the Table 1 profiles (the demo's default).
TABLE1_SEED: int = 2024

#: Buffer lengths of the quick sweep [s].
QUICK_BUFFERS: tuple = (0.5, 1.0, 2.0)

#: Grid step of the plan-view path and of the altitude plot [m].
PATH_STEP: float = 5.0
ALTITUDE_STEP: float = 20.0

#: Curve shown in detail (the paper, Fig. 10).
DETAIL_CURVE: str = "7"


# ---------------------------------------------------------------------------- helpers
def _sig(a, digits: int = 6) -> list:
    """Array rounded to ``digits`` significant digits (for figure arrays), NaN -> None."""
    out = []
    for x in np.asarray(a, dtype=float).ravel().tolist():
        out.append(float(f"{x:.{digits}g}") if math.isfinite(x) else None)
    return out


def _say(progress: bool, msg: str) -> None:
    if progress:
        print(f"report: {msg}", file=sys.stderr, flush=True)


def _check(section, item, ours, paper, threshold, passed, source, note="") -> dict:
    """One row of the pass/fail table (display strings and the verdict)."""
    return {"section": section, "item": item, "ours": ours, "paper": paper, "threshold": threshold,
            "passed": None if passed is None else bool(passed), "source": source, "note": note}


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.2f} %"


# -------------------------------------------------------------------------- the model
def _model_part(model: FullVehicleModel) -> dict:
    """Table 2 (``VehicleParams``' defaults), modes, |H_ft|, |H_rr| at 15 m/s and over a
    speed grid (Fig. 6).  The modes are facts, not checks here: their ranges are tested in
    tests/models/test_vehicle.py."""
    P = model.params
    modes = [m.to_dict() for m in model.modes()]
    single = {"front wheel hop": math.sqrt((P.k_T + P.k_ft) / P.m_ft) / (2 * math.pi),
              "rear wheel hop": math.sqrt((P.k_T + P.k_rr) / P.m_rr) / (2 * math.pi)}
    for m in modes:
        m["single_dof_estimate_hz"] = single.get(m["name"])
    f = np.geomspace(0.1, 50.0, 600)
    i_ft, i_rr = OUTPUTS.index("s_ft"), OUTPUTS.index("s_rr")
    grid = {"speeds": list(BODE_SPEEDS), "f_hz": _sig(f), "mag_ft": [], "mag_rr": []}
    for v in BODE_SPEEDS:
        Hv = model.frequency_response(f, v)
        grid["mag_ft"].append(_sig(np.abs(Hv[i_ft]), 5))
        grid["mag_rr"].append(_sig(np.abs(Hv[i_rr]), 5))
    return {
        "params": P.to_dict(),
        "params_are_table2": P == VehicleParams(),
        "names": {k: v[0] for k, v in paper.TABLE2_LABELS.items()},
        "units": {k: v[1] for k, v in paper.TABLE2_LABELS.items()},
        "modes": modes,
        "modes_note": "speed-independent: the rear-wheel delay p/v acts on the input, not on the poles",
        "bode": demo.bode_data(model, BODE_SPEED),
        "speed_grid": grid,
    }


# ---------------------------------------------------------------------------- the roads
def _roads_part(track, scn, table1_seeds: dict, checks: list) -> dict:
    """Fig. 4 (track), Fig. 3 (class-C PSD with fit and class ranges), Table 1, Table 3."""
    fig4 = demo.track_data(track)
    fig3 = demo.psd_data(track, scn.transition_m)
    gd_fit, w_fit, nominal = fig3["gd_n0_fit"], fig3["waviness_fit"], fig3["gd_n0_nominal"]
    src = "tests/scenarios/validation/test_demo.py::test_class_c_psd_fit_is_class_c"
    rel = targets.PSD_FIT_GD_REL
    checks.append(_check("roads", "class-C PSD fit: G_d(n0)", f"{gd_fit * 1e6:.0f}e-6 m³",
                         f"{nominal * 1e6:.0f}e-6 m³ (ISO, Fig. 3)", f"± {100 * rel:g} %",
                         abs(gd_fit / nominal - 1) <= rel, src))
    wa = targets.PSD_FIT_W_ABS
    checks.append(_check("roads", "class-C PSD fit: waviness w", f"{w_fit:.3f}", f"{iso8608.WAVINESS:g}",
                         f"± {wa:g}", abs(w_fit - iso8608.WAVINESS) <= wa, src))

    # -- Table 1: IRI of generated roads in both amplitude conventions
    t1 = demo.table1(table1_seeds)
    r_p, r_q = targets.IRI_PAPER_REL, targets.IRI_RATIO_REL
    worst = {"paper": 0.0, "iso": 0.0, "ratio": 0.0}
    for c, row in t1["classes"].items():
        tab = row["iri_table1_m_per_km"]
        worst["paper"] = max(worst["paper"], abs(row["iri_paper_convention_m_per_km"] / tab - 1))
        worst["iso"] = max(worst["iso"], abs(row["iri_iso_convention_m_per_km"] / (math.sqrt(2) * tab) - 1))
        worst["ratio"] = max(worst["ratio"], abs(row["ratio_iso_to_paper_convention"] / math.sqrt(2) - 1))
    checks.append(_check("roads", "Table 1 IRI, paper amplitudes (Eq. 14): max |ours/Table 1 - 1|",
                         f"{100 * worst['paper']:.2f} %", "Table 1", f"≤ {100 * r_p:g} %", worst["paper"] <= r_p,
                         "tests/scenarios/validation/test_demo.py::test_table1_paper_convention_within_5_percent"))
    checks.append(_check("roads", "IRI ratio ISO / paper amplitudes: max |ratio/√2 - 1|", f"{worst['ratio']:.1e}",
                         "-", f"≤ {r_q:g}", worst["ratio"] <= r_q,
                         "tests/scenarios/validation/test_demo.py::test_table1_iso_convention_is_sqrt2_larger"))

    # -- Table 3: the class matrix of models.iso8608 (checked against the printed table
    # by tests/models/test_iso8608.py)
    table3 = {"exp": iso8608.OCTAVE_EXP.tolist(), "n_c": iso8608.octave_centres().tolist(),
              "ours_1e6": (iso8608.class_matrix() * 1e6).tolist()}
    table1 = {"classes": t1["classes"], "settings": t1["settings"], "note": t1["note"], "worst": worst}
    return {"track": fig4, "psd": fig3, "table1": table1, "table3": table3}


# ------------------------------------------------------------------ profile estimator
def _per_bin_road_psd(signals: dict, i0: int, n: int, fs: float, vbar: float, model: FullVehicleModel) -> dict:
    """Unsmoothed road PSD of one buffer per bin (Eq. 30-32 with a rectangular window,
    mean removed): what the octave smoothing of Fig. 8 starts from.  For display only;
    the estimator's own computation is ``estimators.profile``."""
    f = np.fft.rfftfreq(n, 1.0 / fs)[1:]
    H = model.frequency_response(f, vbar)
    out = {"n": _sig(f / vbar)}
    for ch, row in (("defl_front", "s_ft"), ("defl_rear", "s_rr")):
        x = np.asarray(signals[ch][i0:i0 + n], dtype=float)
        X = np.fft.rfft(x - x.mean())[1:]
        P = 2.0 * np.abs(X) ** 2 / (fs * n)
        if n % 2 == 0:
            P[-1] /= 2
        out["front" if ch == "defl_front" else "rear"] = _sig(vbar * P / np.abs(H[OUTPUTS.index(row)]) ** 2, 5)
    return out


def _examples(ride_, scn, model, buffer_s: float) -> dict:
    """The paper's Fig. 8: three buffers (class A at ~60 m/s, D at ~15 m/s, G at ~5 m/s)."""
    res = {v: classify_log(ride_.signals, ProfileParams(buffer_s=buffer_s, fs=scn.fs, variant=v,
                                                         sensors=tuple(scn.sensors)), model)
           for v in scn.variants}
    first = res[scn.variants[0]]
    n = int(round(buffer_s * scn.fs))
    truth = profile_runner.buffer_truth(ride_.true_class, n, len(first))
    picks = []
    for cls, v_target in paper.FIG8_EXAMPLES:
        cand = [i for i, t in enumerate(truth) if t == cls and np.isfinite(first[i].mean_speed)]
        if not cand:
            continue
        i = min(cand, key=lambda k: abs(first[k].mean_speed - v_target))
        row = first[i]
        ml_line = None
        if "ml" in res and np.isfinite(res["ml"][i].gd_n0):
            nl = np.geomspace(iso8608.BAND_MIN, iso8608.BAND_MAX, 40)
            ml_line = {"n": _sig(nl), "psd": _sig(iso8608.displacement_psd(nl, res["ml"][i].gd_n0), 6)}
        picks.append({
            "true_class": cls, "paper_speed": v_target, "index": i, "t_start": row.t_start, "t_end": row.t_end,
            "mean_speed": row.mean_speed,
            "raw": _per_bin_road_psd(ride_.signals, i * n, n, scn.fs, row.mean_speed, model),
            "band_psd": {v: _sig(res[v][i].band_psd, 5) for v in res},
            "pred": {v: res[v][i].road_class for v in res},
            "gd_n0": {v: res[v][i].gd_n0 for v in res},
            "ml_line": ml_line,
        })
    m = iso8608.class_matrix()
    lines = {"n_c": iso8608.octave_centres().tolist(),
             "mean": {c: m[:, j].tolist() for j, c in enumerate(ROAD_CLASSES)},
             "edges": [e.tolist() for e in iso8608.octave_edges()]}
    return {"buffer_s": buffer_s, "seed": ride_.seed, "examples": picks, "table3_lines": lines}


def _timeline(ride_, track, scn, model, validation: dict) -> dict:
    """The paper's Fig. 13: speed, road under the front wheel and class over time."""
    sig = ride_.signals
    t = np.asarray(sig["time"])
    speed = np.asarray(sig["speed"])
    sp = paper_ramp(scn.classes, scn.duration_s, scn.v_start, scn.v_max)
    x_front = model.params.p + sp.distance(t)
    z = np.interp(x_front, track.x, track.z)
    te, ze = demo.envelope(t, z, 2000)
    step = max(1, int(round(0.5 * scn.fs)))
    segs = []
    for k, c in enumerate(scn.classes):
        segs.append({"road_class": c, "t0": k * scn.duration_s, "t1": (k + 1) * scn.duration_s,
                     "v_max": (scn.v_max[k] if scn.v_max else iso8608.class_spec(c).v_max)})
    buffers = {"pred": {}}
    for v, rows in validation["per_seed"].items():
        tl = rows[0]["timeline"]
        buffers["t_end"] = tl["t_end"]
        buffers["true"] = tl["true"]
        buffers["pred"][v] = tl["pred"]
    return {"seed": ride_.seed, "t": _sig(t[::step]), "speed": _sig(speed[::step], 5),
            "road_t": _sig(te), "road_z": _sig(ze, 5), "segments": segs, "buffers": buffers,
            "buffer_s": validation["buffer_s"]}


def _profile_checks(val: dict, sweep: dict, shaping: dict | None, checks: list) -> None:
    rows = {(r["variant"], float(r["buffer_s"])): r for r in sweep["rows"]}
    for v, agg in val["variants"].items():
        rows.setdefault((v, float(val["buffer_s"])), agg)
    src = "tests/scenarios/validation/test_profile_runner.py::test_accuracy_on_paper_scenario"
    for th in targets.PROFILE_ACCURACY:
        r = rows.get((th.variant, th.buffer_s))
        if r is None:
            continue
        lo, hi = r["ci95"]
        is_paper = th.buffer_s == paper.TABLE5_BUFFER_S and th.variant == "paper"
        checks.append(_check("profile", f"accuracy, variant '{th.variant}', buffer {th.buffer_s:g} s",
                             f"{_pct(r['accuracy'])} (95 % CI {100 * lo:.2f}-{100 * hi:.2f} %, n = {r['n']})",
                             f"{100 * paper.TABLE5_ACCURACY:g} % (its own simulation)" if is_paper else "-",
                             f"≥ {100 * th.min_accuracy:g} %", r["accuracy"] >= th.min_accuracy, src))
        checks.append(_check("profile", f"largest class error, '{th.variant}', {th.buffer_s:g} s",
                             f"{r['max_class_error']} class(es)",
                             f"{paper.TABLE5_MAX_CLASS_ERROR} class (Table 5)" if is_paper else "-",
                             f"≤ {th.max_class_error}", r["max_class_error"] <= th.max_class_error, src))
    if shaping is not None:
        th = targets.SHAPING_FILTER_ML_ACCURACY
        acc = shaping["accuracy"]
        checks.append(_check("profile", "accuracy on shaping-filter roads, 'ml', 1 s", _pct(acc), "-",
                             f"≥ {100 * th:g} %", acc >= th,
                             "tests/scenarios/validation/test_profile_runner.py::test_accuracy_on_shaping_filter_roads"))
    ml = val["per_seed"].get("ml")
    if ml:
        rel, ab = targets.DISTANCE_REL, targets.DISTANCE_ABS_M
        worst, ok = 0.0, True
        for r in ml:
            for c in ROAD_CLASSES:
                e, t = r["class_distance_est_m"][c], r["class_distance_true_m"][c]
                worst = max(worst, abs(e - t))
                ok &= abs(e - t) <= ab + rel * abs(t)
        checks.append(_check("profile", "distance per class, 'ml', 1 s: max |est - true|", f"{worst:.1f} m", "-",
                             f"≤ {ab:g} m + {100 * rel:g} % of the true distance", ok,
                             "tests/scenarios/validation/test_profile_runner.py::test_distance_per_class_estimate_vs_truth"))


def _profile_part(seeds, quick: bool, progress: bool, checks: list, timing: dict):
    cfg = load_scenario(SCENARIOS["profile"])
    scn = profile_runner.ProfileScenario.from_config(cfg)
    seeds = list(seeds) if seeds else (list(scn.seeds[:1]) if quick else list(scn.seeds))
    model = scn.model()

    t0 = time.perf_counter()
    _say(progress, f"profile estimator: {scn.name}, seeds {seeds}, variants {', '.join(scn.variants)}")
    val = profile_runner.run(cfg, seeds=seeds, progress=progress).to_dict(timelines=True)
    timing["profile_validation_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    buffers = QUICK_BUFFERS if quick else profile_runner.DEFAULT_BUFFERS
    _say(progress, f"buffer sweep {', '.join(f'{b:g}' for b in buffers)} s")
    sweep = profile_runner.sweep_buffer(cfg, seeds=seeds, progress=progress, buffers=buffers).to_dict()
    timing["buffer_sweep_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    cfg_sf = load_scenario(SCENARIOS["shaping_filter"])
    _say(progress, f"shaping-filter roads: {cfg_sf['name']}, variant ml")
    sf = profile_runner.run(cfg_sf, seeds=seeds, progress=progress, variant="ml").to_dict()
    shaping = {"name": cfg_sf["name"], "description": cfg_sf.get("description", ""), "seeds": sf["seeds"],
               **{k: sf["variants"]["ml"][k] for k in ("accuracy", "ci95", "n", "max_class_error", "recall",
                                                       "precision", "confusion", "accuracy_min")}}
    timing["shaping_filter_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    ride_ = profile_runner.simulate_ride(scn, seeds[0], model)
    track = profile_runner.profile_track(scn, seeds[0], model.params.p)
    examples = _examples(ride_, scn, model, scn.buffer_s)
    timeline = _timeline(ride_, track, scn, model, val)
    timing["profile_figures_s"] = time.perf_counter() - t0
    _profile_checks(val, sweep, shaping, checks)

    per_seed = {v: [{k: r[k] for k in ("seed", "accuracy", "ci95", "n", "max_class_error", "n_buffers",
                                        "unclassified", "reaction_time_s", "class_distance_est_m",
                                        "class_distance_true_m", "real_time_factor")} for r in rs]
                for v, rs in val["per_seed"].items()}
    sweep_rows = [{k: r[k] for k in ("variant", "buffer_s", "accuracy", "ci95", "n", "accuracy_min", "accuracy_mean",
                                     "max_class_error", "reaction_time_mean_s", "reaction_time_max_s",
                                     "reaction_missed", "recall", "precision", "unclassified")} for r in sweep["rows"]]
    # direction of the errors: one class too rough (above the diagonal, rows = true) or too smooth
    errors = {}
    for v, agg in val["variants"].items():
        cm = np.array(agg["confusion"])
        errors[v] = {"rougher": int(np.triu(cm, 1).sum()), "smoother": int(np.tril(cm, -1).sum())}
    part = {
        "deflection_peak_m": _deflection_peaks(ride_),
        "error_direction": errors,
        "scenario": {"name": scn.name, "description": scn.description, "source": cfg["_source"],
                     "generator": scn.generator, "convention": scn.convention, "fs": scn.fs,
                     "duration_s": scn.duration_s, "v_start": scn.v_start, "classes": list(scn.classes),
                     "tuning_seeds": list(scn.tuning_seeds), "sensors": list(scn.sensors)},
        "seeds": seeds,
        "buffer_s": val["buffer_s"],
        "labels": val["labels"],
        "confusion_axes": CONFUSION_AXES,
        "variants": val["variants"],
        "variant_order": list(scn.variants),
        "variant_roles": {v: VARIANT_ROLES[v] for v in scn.variants},
        "per_seed": per_seed,
        "sweep": {"buffers_s": sweep["buffers_s"], "seeds": sweep["seeds"], "rows": sweep_rows},
        "shaping_filter": shaping,
        "fig8": examples,
        "fig13": timeline,
    }
    return part, track, scn, seeds


def _deflection_peaks(ride_) -> dict:
    """Largest |spring deflection| per true class of the first profile ride [m]: front,
    rear (the linear model has no travel limit, so these show where it leaves physics)."""
    cls = np.asarray(ride_.true_class)
    out = {}
    for c in ROAD_CLASSES:
        sel = cls == c
        if sel.any():
            out[c] = {"front": float(np.max(np.abs(ride_.signals["defl_front"][sel]))),
                      "rear": float(np.max(np.abs(ride_.signals["defl_rear"][sel])))}
    return {"seed": ride_.seed, "per_class": out}


# ---------------------------------------------------------------------------- curves
def _arc_xy(x0: float, y0: float, heading: float, radius: float, angle: float, turn: str, n: int = 100):
    """Plan-view circular arc from (x0, y0) with the given start heading [rad], radius
    [m] and turn angle [rad]; ``turn`` 'left' (counter-clockwise) or 'right'."""
    sgn = 1.0 if turn == "left" else -1.0
    cx, cy = x0 - sgn * radius * math.sin(heading), y0 + sgn * radius * math.cos(heading)
    th = heading + sgn * np.linspace(0.0, angle, n)
    return cx + sgn * radius * np.sin(th), cy - sgn * radius * np.cos(th)


def _curves_part(seeds, quick: bool, progress: bool, checks: list, timing: dict) -> dict:
    t0 = time.perf_counter()
    cfg = load_scenario(SCENARIOS["curves"])
    seeds = list(seeds) if seeds else (list(cfg["seeds"][:1]) if quick else list(cfg["seeds"]))
    _say(progress, f"curves: {cfg['name']}, noise seeds {seeds}")
    res = curve_runner.run(cfg, seeds=seeds, progress=False).to_dict()
    route = route_from_dict(cfg["route"])
    # plan view integrated once on a fine grid (route.xy integrates the whole route per call)
    s_grid = np.linspace(0.0, route.length, int(math.ceil(route.length / 0.25)) + 1)
    gx, gy = route.xy(s_grid, step=0.05)

    def xy(ss):
        ss = np.asarray(ss, dtype=float)
        return np.interp(ss, s_grid, gx), np.interp(ss, s_grid, gy)

    s = np.arange(0.0, route.length + PATH_STEP / 2, PATH_STEP)
    x, y = xy(s)
    s_fine = np.arange(0.0, route.length, 1.0)
    along = {"s": _sig(s_fine), "kappa": _sig(np.abs(route.curvature(s_fine)), 5)}
    exact = res["runs"][0]
    spans = []
    for c in exact["curves"]:
        e = c["est"]
        if e is None:
            continue
        ss = np.linspace(e["x_start"], e["x_end"], 60)  # odometer of the noise-free run = path length
        xs, ys = xy(ss)
        spans.append({"label": c["label"], "curviness": e["curviness"], "x": _sig(xs), "y": _sig(ys),
                      "s_start": e["x_start"], "s_end": e["x_end"]})
    bends = []
    for c in route.curves():
        if not c.counts and c.kind == "curve":
            ss = np.linspace(c.s_start, c.s_end, 20)
            xs, ys = xy(ss)
            bends.append({"x": _sig(xs), "y": _sig(ys)})
    # Fig. 10: one curve in detail with its estimated arc
    detail = None
    for c in exact["curves"]:
        if c["label"] == DETAIL_CURVE and c["est"] is not None:
            e = c["est"]
            ss = np.linspace(c["s_start"] - 40.0, c["s_end"] + 40.0, 300)
            px, py = xy(ss)
            ts = np.linspace(c["s_start"], c["s_end"], 150)
            tx, ty = xy(ts)
            ds = np.linspace(e["x_start"], e["x_end"], 150)
            dx_, dy_ = xy(ds)
            hx, hy = xy(np.array([e["x_start"]]))
            ax, ay = _arc_xy(float(hx[0]), float(hy[0]), float(route.heading(np.array([e["x_start"]]))[0]),
                             e["radius"], e["angle"], e["direction"])
            kap = np.abs(route.curvature(ss))
            detail = {"label": c["label"], "turn": c["turn"], "min_radius": c["min_radius"],
                      "mean_radius": c.get("mean_radius"), "angle": c["angle"],
                      "curviness": c["curviness"], "est": e,
                      "path": {"x": _sig(px), "y": _sig(py), "s": _sig(ss), "kappa": _sig(kap, 5)},
                      "truth": {"x": _sig(tx), "y": _sig(ty)}, "detected": {"x": _sig(dx_), "y": _sig(dy_)},
                      "arc": {"x": _sig(ax), "y": _sig(ay)}}
    # checks
    src = "tests/scenarios/validation/test_curve_runner.py"
    src_det = src + "::test_curvy_road_detects_14_of_14_without_false_detections"
    for run_ in res["runs"]:
        n_paper = paper.N_CURVES
        checks.append(_check("curves", f"curves detected [{run_['label']}]", f"{run_['detected']} of {run_['n_true']}",
                             f"{n_paper} of {n_paper}", f"all {n_paper}",
                             run_["detected"] == run_["n_true"] == n_paper, src_det))
        fd = targets.CURVES["false_detections"]
        checks.append(_check("curves", f"false detections [{run_['label']}]", str(run_["false"]), "-",
                             f"≤ {fd}", run_["false"] <= fd, src_det))
    limits = {"max |r_bar_c / R_min - 1|": ("radius_err", "radius_rel"),
              "max |gamma_bar / gamma - 1|": ("angle_err", "angle_rel"),
              "max |c / int kappa dx - 1|": ("curviness_err", "curviness_rel"),
              "max |C / C_true - 1| per km": ("err", "segment_curviness_rel")}
    for name, (key, th_key) in limits.items():
        rows = exact["segments"] if key == "err" else exact["curves"]
        vals = [abs(r[key]) for r in rows if r.get(key) is not None]
        val = max(vals) if vals else float("nan")
        th = targets.CURVES[th_key]
        checks.append(_check("curves", f"{name} [exact]", f"{100 * val:.2f} %", "-", f"≤ {100 * th:g} %",
                             val <= th, src + "::test_curvy_road_exact_accuracy"))
    for t in res["report"]:
        if t["run"].startswith("noise seed") and t["name"] in targets.CURVES_NOISY:
            th = targets.CURVES_NOISY[t["name"]]
            checks.append(_check("curves", f"{t['name']} [{t['run']}]", f"{100 * t['measured']:.2f} %", "-",
                                 f"< {100 * th:g} %", t["measured"] < th,
                                 src + "::test_curvy_road_noise_and_bias_reported",
                                 "0.5° roll noise and 1° roll bias"))
    truth_r = [round(sg["curviness_true"]) for sg in exact["segments"]]
    checks.append(_check("curves", "true road curviness per km of the twin (rounded)",
                         ", ".join(map(str, truth_r)) + " rad", ", ".join(map(str, paper.FIG11_CURVINESS_RAD)) + " rad",
                         "equal to Fig. 11", truth_r == list(paper.FIG11_CURVINESS_RAD),
                         src + "::test_curvy_road_exact_accuracy"))
    timing["curves_s"] = time.perf_counter() - t0
    return {"scenario": {"name": cfg["name"], "description": cfg.get("description", ""), "source": cfg["_source"],
                         "seeds": seeds},
            "result": res, "path": {"x": _sig(x), "y": _sig(y), "step_m": PATH_STEP}, "along": along, "spans": spans,
            "bends": bends, "detail": detail,
            "paper": {"radius": list(paper.TABLE4_RADIUS_M), "curviness": list(paper.TABLE4_CURVINESS_RAD),
                      "segments": list(paper.FIG11_CURVINESS_RAD)}}


# --------------------------------------------------------------------------- hilliness
def _hills_part(seeds, quick: bool, progress: bool, checks: list, timing: dict) -> dict:
    t0 = time.perf_counter()
    cfg = load_scenario(SCENARIOS["hills"])
    seeds = list(seeds) if seeds else (list(cfg["seeds"][:1]) if quick else list(cfg["seeds"]))
    _say(progress, f"hilliness: {cfg['name']}, seeds {seeds}")
    res = curve_runner.run(cfg, seeds=seeds, progress=False).to_dict()
    route = route_from_dict(cfg["route"])
    # altitude: truth and the integral of sin(slope) of the Kalman filter (first seed)
    r = ride(route, RiderParams(**cfg.get("rider", {})), SensorParams(**cfg.get("sensors", {})), seed=seeds[0])
    sig = r.signals
    est = estimate_slope(sig["time"], sig["speed"], sig["accel_x"], SlopeParams(**cfg.get("slope_filter", {})))
    dt = np.diff(sig["time"], prepend=sig["time"][0])
    odo = np.cumsum(sig["speed"] * dt)
    alt = np.cumsum(np.sin(np.nan_to_num(est.slope)) * sig["speed"] * dt)
    grid = np.arange(0.0, float(odo[-1]), ALTITUDE_STEP)
    alt_true = route.height(grid)
    alt_est = np.interp(grid, odo, alt)
    runs = {x["label"]: x for x in res["runs"]}
    src = "tests/scenarios/validation/test_curve_runner.py"
    paper_gain = {"h_p": paper.H_P_M, "h_n": paper.H_N_M}
    for label, x in runs.items():
        g = x["gains"]
        if label == "true slope":
            th = targets.HILLS["true_slope_rel"]
        elif label.startswith("kalman"):
            th = targets.HILLS["kalman_rel"]
        else:
            continue
        for k in ("h_p", "h_n"):
            err = abs(g[k + "_err"])
            checks.append(_check("hills", f"{k} [{label}]", f"{g[k]:.1f} m ({100 * g[k + '_err']:+.2f} %)",
                                 f"{paper_gain[k]:g} m", f"|error| ≤ {100 * th:g} % of {g[k + '_true']:g} m", err <= th,
                                 src + "::test_mountain_road_all_targets_pass"))
    ts = runs["true slope"]["gains"]
    checks.append(_check("hills", "true elevation gains of the twin", f"{ts['h_p_true']:g} m / {ts['h_n_true']:g} m",
                         f"{paper.H_P_M:g} m / {paper.H_N_M:g} m", "equal to Sec. 6.2",
                         math.isclose(ts["h_p_true"], paper.H_P_M) and math.isclose(ts["h_n_true"], paper.H_N_M),
                         src + "::test_mountain_road_noise_inflates_both_gains"))
    rel = targets.HILLS_NOISE_CLOSED_FORM_REL
    for t in res["report"]:
        if t["name"].startswith("slope noise"):
            checks.append(_check("hills", t["name"].split(":")[0] + ": h_p inflation vs closed form",
                                 f"{t['measured']:.2f} m", "-", f"{t['threshold']:.2f} m ± {100 * rel:g} %",
                                 abs(t["measured"] / t["threshold"] - 1) <= rel,
                                 src + "::test_mountain_road_noise_inflates_both_gains"))
    if "raw slope" in runs:
        hp = runs["raw slope"]["gains"]["h_p"]
        fac = targets.HILLS_RAW_FACTOR
        checks.append(_check("hills", "raw slope arcsin((a_x - dv/dt)/g) is useless: h_p", f"{hp:.0f} m", "-",
                             f"> {fac:g} × {ts['h_p_true']:g} m", hp > fac * ts["h_p_true"],
                             src + "::test_mountain_road_noise_inflates_both_gains"))
    timing["hills_s"] = time.perf_counter() - t0
    return {"scenario": {"name": cfg["name"], "description": cfg.get("description", ""), "source": cfg["_source"],
                         "seeds": seeds},
            "result": res,
            "altitude": {"s_km": _sig(grid / 1000.0), "true_m": _sig(alt_true, 6), "kalman_m": _sig(alt_est, 6),
                         "seed": seeds[0]},
            "paper": {"h_p": paper.H_P_M, "h_n": paper.H_N_M}}


# ---------------------------------------------------------------------------- robustness
def _seeds_phrase(seeds) -> str:
    seeds = list(seeds)
    return f"seed {seeds[0]}" if len(seeds) == 1 else "seeds " + ", ".join(str(x) for x in seeds)


def robustness_scenario(quick: bool) -> realistic_runner.RealisticScenario:
    """The realistic run of the report: the scenario's quick subset (``quick``), or that
    subset with every effect of the scenario alone on the constant-speed track, at the
    scenario's full constant-speed ride length (30 s a class: 240 buffers a cell of one
    seed, where the quick subset's 6 s give 48), with every variant of the scenario (the
    default report)."""
    full = realistic_runner.RealisticScenario.from_config(load_scenario(SCENARIOS["robustness"]))
    sub = full.quick_subset()
    if quick:
        return sub
    return dataclasses.replace(sub, effects=full.effects, tracks=("constant",), variants=full.variants,
                               constant=full.constant)


def pool_tracks(rows: list) -> dict:
    """One cell pooled over its tracks: accuracy and bias from the summed confusion
    matrices, shares classified and bounded (``at_least``) from the summed distances,
    the bounds and how many held."""
    cm = np.sum([np.array(r["confusion"]) for r in rows], axis=0)
    n = int(cm.sum())
    i, j = np.indices(cm.shape)
    dist = {k: float(sum(r["distance_m"][k] for r in rows)) for k in ("classified", "unclassified", "total")}
    bounded = float(sum(r.get("share_bounded", 0.0) * r["distance_m"]["total"] for r in rows))
    return {"accuracy": float(np.trace(cm) / n) if n else None, "n": n,
            "share_classified": dist["classified"] / dist["total"] if dist["total"] > 0 else None,
            "share_bounded": bounded / dist["total"] if dist["total"] > 0 else None,
            "bounds": {k: int(sum(r.get("bounds", {}).get(k, 0) for r in rows)) for k in ("n", "right")},
            "bias_classes": float(((j - i) * cm).sum() / n) if n else None,
            "errors_2plus": int(cm[np.abs(i - j) >= 2].sum()),
            "max_class_error": int(np.abs(i - j)[cm > 0].max()) if n else 0}


def _robustness_part(quick: bool, progress: bool, timing: dict) -> dict:
    """The Robustness section: the realistic scenario family (the reality twin) per
    world x variant x sensor set, each track and pooled over the tracks."""
    t0 = time.perf_counter()
    scn = robustness_scenario(quick)
    _say(progress, f"robustness: {scn.name}, worlds {', '.join(scn.worlds())}, tracks {', '.join(scn.tracks)}")
    configs = []
    full = realistic_runner.RealisticScenario.from_config(load_scenario(SCENARIOS["robustness"]))
    for name, (label, kw) in ROBUSTNESS_CONFIGS.items():
        # the most the estimator knows (the last configuration, whose numbers the targets
        # table and tests/scenarios/validation/test_realistic_targets.py hold) on the
        # whole held-out set: both seeds, both tracks
        scn_c = full if (name == list(ROBUSTNESS_CONFIGS)[-1] and not quick) else scn
        kw = realistic_runner.knowledge_run_args(name, scn_c)
        if kw.get("vehicle_knowledge") == "calibrated":  # on the full scenario's rides, not the cut-down ones
            kw["calibration_scenario"] = load_scenario(SCENARIOS["robustness"])
        _say(progress, f"robustness: what the estimator knows: {name}")
        res = realistic_runner.run(scn_c, progress=progress, **kw)
        pooled = []
        for w in scn.worlds():
            for v in scn.variants:
                for sname in scn.sensor_sets:
                    cell = [r for r in res.rows if (r["world"], r["variant"], r["sensor_set"]) == (w, v, sname)]
                    pooled.append({"world": w, "variant": v, "sensor_set": sname, **pool_tracks(cell)})
        sample = (f"{_seeds_phrase(res.seeds)}, track{'s' if len(scn_c.tracks) > 1 else ''} "
                  f"{' + '.join(scn_c.tracks)}")
        configs.append({"name": name, "label": label, "pooled": pooled, "wall_time_s": res.timing["total_s"],
                        "sample": sample,
                        "calibration": {w: {"seed": c.get("seed"), "payload_kg": (c.get("fit") or {}).get("payload_mass_kg"),
                                            "contact_length_m": c.get("contact_length_m"),
                                            "unilateral_tyre": bool(c.get("unilateral_tyre", False)),
                                            "friction_front_n": float(c.get("friction_front", 0.0))}
                                        for w, c in res.calibration.items()},
                        "rows": [{k: r[k] for k in ("world", "track", "variant", "sensor_set", *ROBUSTNESS_FIELDS)}
                                 for r in res.rows]})
    rows, pooled = configs[0]["rows"], configs[0]["pooled"]
    timing["robustness_s"] = time.perf_counter() - t0
    cfg = load_scenario(SCENARIOS["robustness"])
    return {"scenario": {"name": scn.name, "description": cfg.get("description", ""), "source": cfg["_source"],
                         "vehicle": scn.vehicle, "payload": scn.payload, "seeds": list(scn.seeds),
                         "tuning_seeds": list(scn.tuning_seeds), "buffer_s": scn.buffer_s,
                         "subset": "quick" if quick else "quick subset, every effect, constant-speed track",
                         "ramp": scn.ramp_scenario().to_dict() if "ramp" in scn.tracks else None,
                         "constant": scn.constant_settings() if "constant" in scn.tracks else None},
            "worlds": scn.worlds(), "effects": list(scn.effects), "tracks": list(scn.tracks),
            "variants": list(scn.variants),
            "sensor_sets": [{"name": k, "channels": list(v)} for k, v in scn.sensor_sets.items()],  # in order
            "rows": rows, "pooled": pooled, "diagnostics": res.diagnostics,
            "configs": [{k: c[k] for k in ("name", "label", "sample", "pooled", "calibration", "wall_time_s")}
                        for c in configs],
            "wall_time_s": float(sum(c["wall_time_s"] for c in configs))}


def robustness_findings(rob: dict) -> dict:
    """The worst effect and the all-effects accuracy of the best variant, from the
    section's cells pooled over the tracks (first sensor set: the deflections).

    The worst effect is the single-effect world whose best variant is the least
    accurate; the best variant in the all-effects world is the most accurate one there.

    Returns
    -------
    dict
        ``sensor_set``, ``ideal`` {variant: accuracy}, ``worst_effect`` (world, variant,
        the cell) or None, ``best_all`` (variant, the cell) or None.
    """
    sname = rob["sensor_sets"][0]["name"]
    cells = {(r["world"], r["variant"]): r for r in rob["pooled"] if r["sensor_set"] == sname}

    def acc(w, v):
        a = cells[(w, v)]["accuracy"]
        return -1.0 if a is None else a

    def best(w):
        return max(rob["variants"], key=lambda v: acc(w, v))

    worst = None
    if rob["effects"]:
        w = min(rob["effects"], key=lambda e: acc(e, best(e)))
        worst = {"world": w, "variant": best(w), **cells[(w, best(w))]}
    best_all = None
    if realistic_runner.WORLD_ALL in rob["worlds"]:
        v = best(realistic_runner.WORLD_ALL)
        best_all = {"variant": v, **cells[(realistic_runner.WORLD_ALL, v)]}
    return {"sensor_set": sname, "ideal": {v: cells[(realistic_runner.WORLD_IDEAL, v)]["accuracy"]
                                          for v in rob["variants"]} if realistic_runner.WORLD_IDEAL in rob["worlds"]
            else {}, "worst_effect": worst, "best_all": best_all}


def robustness_finding(rob: dict) -> str | None:
    """The summary's line on the reality twin: the worst effect alone and the
    all-effects accuracy of the best variant (:func:`robustness_findings`), None when
    the run has neither."""
    f = robustness_findings(rob)
    sc = rob["scenario"]
    txt = (f"In the reality twin's world (scenario {sc['name']}, {sc['subset']}, "
           f"seed{'s' if len(sc['seeds']) != 1 else ''} {', '.join(map(str, sc['seeds']))}, "
           f"{sc['buffer_s']:g} s buffers, sensors '{f['sensor_set']}', "
           + (f"tracks {' + '.join(rob['tracks'])} pooled; " if len(rob["tracks"]) > 1 else
              f"track {rob['tracks'][0]}; ") +
           "the estimator knows the nominal bike only)")
    parts = []
    we = f["worst_effect"]
    if we and we["accuracy"] is None:
        parts.append(f"the worst effect alone is '{we['world']}': no variant classifies a single buffer")
    elif we:
        ideal = f["ideal"].get(we["variant"])
        parts.append(f"the worst effect alone is '{we['world']}': even its best variant '{we['variant']}' "
                     f"classifies {_pct(we['accuracy'])} of the buffers right"
                     + (f" (ideal world: {_pct(ideal)})" if ideal is not None else ""))
    ba = f["best_all"]
    if ba and ba["accuracy"] is None:
        parts.append("with all effects together no variant classifies a single buffer")
    elif ba:
        bias = ba["bias_classes"]
        parts.append(f"with all effects together the best variant '{ba['variant']}' reaches {_pct(ba['accuracy'])} "
                     f"of the classified buffers (n = {ba['n']}), {_pct(ba['share_classified'])} of the distance "
                     f"classified, bias {bias:+.2f} classes "
                     f"({'reads rougher' if bias > 0 else 'reads smoother' if bias < 0 else 'unbiased'}), "
                     f"{ba['errors_2plus']} error(s) of 2 or more classes")
    return txt + ": " + "; ".join(parts) + "." if parts else None


def robustness_knowledge_finding(rob: dict) -> str | None:
    """The summary's line on what the estimator's knowledge buys (``ROBUSTNESS_CONFIGS``):
    for the last configuration (the most the estimator knows) against the first, the
    all-effects world and the ideal world with the variant ``analyze`` picks for the first
    sensor set (``"ml"`` with deflections, ``"robust"`` for the IMU; the best one when the
    run lacks it), with the issue's targets (``targets.REALISTIC``).  None without
    configurations."""
    cfgs = rob.get("configs") or []
    if len(cfgs) < 2 or realistic_runner.WORLD_ALL not in rob["worlds"]:
        return None
    sname = rob["sensor_sets"][0]["name"]
    first, last = cfgs[0], cfgs[-1]

    def cells(c, w):
        return {r["variant"]: r for r in c["pooled"] if r["world"] == w and r["sensor_set"] == sname}

    def best(c, w):
        cs = cells(c, w)
        v = max(cs, key=lambda k: -1.0 if cs[k]["accuracy"] is None else cs[k]["accuracy"])
        return v, cs[v]

    v0 = v1 = "ml" if sname == "deflections" else "robust"  # the variant analyze picks (variant "auto")
    if v0 not in rob["variants"]:
        v0, _ = best(first, realistic_runner.WORLD_ALL)
        v1, _ = best(last, realistic_runner.WORLD_ALL)
    a0, a1 = cells(first, realistic_runner.WORLD_ALL)[v0], cells(last, realistic_runner.WORLD_ALL)[v1]
    t = targets.REALISTIC
    def sample(c, a):
        return f"{c['sample']}, n = {a['n']}" if c.get("sample") else f"n = {a['n']}"

    txt = (f"What the estimator knows, all effects together (sensors '{sname}', the variant analyze picks): "
           f"'{first['name']}' {_pct(a0['accuracy'])} ('{v0}', {_pct(a0['share_classified'])} classified; "
           f"{sample(first, a0)}) -> "
           f"'{last['name']}' {_pct(a1['accuracy'])} ('{v1}', {sample(last, a1)}, "
           f"{_pct(a1['share_classified'])} classified"
           + (f" + {_pct(a1['share_bounded'])} bounded, {a1['bounds']['right']} of {a1['bounds']['n']} bounds held"
              if a1.get("share_bounded") else "")
           + f", {a1['errors_2plus']} error(s) of 2+ classes); the issue's targets: >= {_pct(t['all_accuracy'])} "
             f"right, >= {_pct(t['all_classified'])} classified, no error of 2+ classes -- "
           + ("met" if (a1["accuracy"] or 0) >= t["all_accuracy"] and (a1["share_classified"] or 0) >= t["all_classified"]
              and a1["errors_2plus"] == 0 else "not met"))
    if realistic_runner.WORLD_IDEAL in rob["worlds"]:
        ci = cells(last, realistic_runner.WORLD_IDEAL).get(v1)
        if ci and ci["accuracy"] is not None:
            txt += (f"; the ideal world with '{last['name']}' ('{v1}'): {_pct(ci['accuracy'])} (target >= "
                    f"{_pct(t['ideal_accuracy'])})")
    return txt + "."


def robustness_checks(rob: dict) -> list:
    """Issue 9's targets (``targets.REALISTIC`` for the deflections, our
    ``targets.REALISTIC_IMU`` for the IMU) as rows of the Robustness section's targets
    table (in the layout of the checks; tests/scenarios/validation/
    test_realistic_targets.py holds them on the same run), on the last configuration of
    ``rob["configs"]`` (the most the estimator knows; the whole held-out set) and the variant
    ``roadclass analyze`` picks for the sensor set (``"auto"``: ``"ml"`` with
    deflections, ``"robust"`` for an IMU alone): all effects together (accuracy, share
    classified, errors of 2+ classes), the worst effect alone, the ideal world."""
    cfgs = rob.get("configs") or []
    if not cfgs:
        return []
    last = cfgs[-1]
    out = []
    for sname, tgt, variant in (("deflections", targets.REALISTIC, "ml"), ("imu", targets.REALISTIC_IMU, "robust")):
        if sname not in [s["name"] for s in rob["sensor_sets"]] or variant not in rob["variants"]:
            continue
        cells = {r["world"]: r for r in last["pooled"] if r["sensor_set"] == sname and r["variant"] == variant}
        src = "scenarios/validation/targets.py: " + ("REALISTIC" if sname == "deflections" else "REALISTIC_IMU")
        where = f"'{last['name']}', '{variant}', {sname}" + (f"; {last['sample']}" if last.get("sample") else "")
        a = cells.get(realistic_runner.WORLD_ALL)
        if a is not None:
            acc = a["accuracy"]
            out.append(_check("robustness", f"all effects: accuracy ({where})", _pct(acc) if acc is not None else "–",
                              "-", f">= {_pct(tgt['all_accuracy'])}", acc is not None and acc >= tgt["all_accuracy"], src))
            sh = a["share_classified"]
            out.append(_check("robustness", f"all effects: share of the distance classified ({where})",
                              _pct(sh) if sh is not None else "–", "-", f">= {_pct(tgt['all_classified'])}",
                              sh is not None and sh >= tgt["all_classified"], src,
                              note=f"+ {_pct(a.get('share_bounded') or 0.0)} with a lower bound"))
            out.append(_check("robustness", f"all effects: errors of 2+ classes ({where})", str(a["errors_2plus"]),
                              "-", f"<= {tgt['all_errors_2plus']}", a["errors_2plus"] <= tgt["all_errors_2plus"], src))
        alone = [(w, cells[w]["accuracy"]) for w in rob["effects"] if w in cells]
        if alone:
            w, acc = min(alone, key=lambda x: -1.0 if x[1] is None else x[1])
            out.append(_check("robustness", f"each effect alone: the worst, '{w}' ({where})",
                              _pct(acc) if acc is not None else "–", "-", f">= {_pct(tgt['each_accuracy'])}",
                              acc is not None and acc >= tgt["each_accuracy"], src))
        i = cells.get(realistic_runner.WORLD_IDEAL)
        if i is not None:
            acc = i["accuracy"]
            out.append(_check("robustness", f"ideal world: accuracy ({where})", _pct(acc) if acc is not None else "–",
                              "-", f">= {_pct(tgt['ideal_accuracy'])}", acc is not None and acc >= tgt["ideal_accuracy"],
                              src))
    return out


# ---------------------------------------------------------------------------- findings
def _classes(n: int) -> str:
    return f"{n} class" + ("" if n == 1 else "es")


def findings(data: dict) -> list:
    """What a reader needs first, from the collected runs: what is reproduced, what is
    not, where the model leaves physics, the worst errors.

    Parameters
    ----------
    data : dict
        The dict of :func:`collect` before the findings are added.

    Returns
    -------
    list of dict
        ``{"kind": "reproduced" | "not reproduced" | "beyond physics" | "worst errors" |
        "reality twin", "text": str}``, in that order (the last from the Robustness
        section's data, :func:`robustness_findings`).
    """
    out = []

    def add(kind, text):
        out.append({"kind": kind, "text": text})

    pr, cu, hi, ro = data["profile"], data["curves"], data["hills"], data["roads"]
    v1 = pr["variants"]
    buf = pr["buffer_s"]
    # -- reproduced
    w = ro["table1"]["worst"]
    add("reproduced", f"Table 1: the IRI of generated roads in the paper's amplitude convention is within "
                      f"{100 * w['paper']:.1f} % of the printed values for every class (the ISO convention is "
                      f"√2 larger; the paper's Eq. 14 halves the ISO PSD).")
    exact = cu["result"]["runs"][0]
    noisy = cu["result"]["runs"][1:]
    all_runs = cu["result"]["runs"]
    if len({(r["detected"], r["n_true"]) for r in all_runs}) == 1:
        det = f"{exact['detected']} of {exact['n_true']} curves detected in every run"
    else:
        det = "curves detected " + ", ".join(f"{r['detected']} of {r['n_true']} ({r['label']})" for r in all_runs)
    det += f" (noise-free and {len(noisy)} noisy)" if noisy else " (noise-free)"
    false = sum(r["false"] for r in all_runs)
    rad = [c["radius_err"] for c in exact["curves"] if c.get("radius_err") is not None]
    seg = [abs(sg["err"]) for sg in exact["segments"]]
    add("reproduced", f"Curves (Sec. 6.1): {det}, {false} false detection(s); the estimated mean radius r̄_c lies "
                      f"{100 * min(rad):+.1f} to {100 * max(rad):+.1f} % above the minimum radius (the clothoid "
                      f"effect the paper describes); road curviness per km within {100 * max(seg):.1f} % of the "
                      "truth, which rounds to the paper's Fig. 11.")
    runs = {r["label"]: r for r in hi["result"]["runs"]}
    kal = [r for k, r in runs.items() if k.startswith("kalman")]
    if "true slope" in runs:
        g = runs["true slope"]["gains"]
        txt = (f"Hilliness (Sec. 6.2): the twin's elevation gains are the paper's h_p = {hi['paper']['h_p']:g} m, "
               f"h_n = {hi['paper']['h_n']:g} m; estimated from the true slope {g['h_p']:.1f} / {g['h_n']:.1f} m")
        if kal:
            e = max(max(abs(r["gains"]["h_p_err"]), abs(r["gains"]["h_n_err"])) for r in kal)
            txt += (f", from the Kalman-filter slope within {100 * e:.1f} % "
                    f"({len(kal)} seed{'s' if len(kal) != 1 else ''})")
        add("reproduced", txt + ".")
    best = max(v1, key=lambda v: v1[v]["accuracy"])
    add("reproduced", f"The paper's accuracy level is reached by our variant '{best}': it gives {100 * v1[best]['accuracy']:.2f} % at "
                      f"{buf:g} s buffers (95 % CI {100 * v1[best]['ci95'][0]:.2f}-{100 * v1[best]['ci95'][1]:.2f} %, "
                      f"largest error {_classes(v1[best]['max_class_error'])}) against the paper's "
                      f"{data['paper']['table5_overall_percent']:g} %.")
    # -- not reproduced
    if "paper" in v1:
        a = v1["paper"]
        pe = data["paper"]["table5_max_class_error"]
        err = (f"errors of up to {_classes(a['max_class_error'])} where the paper has {_classes(pe)}"
               if a["max_class_error"] > pe else f"errors of at most {_classes(a['max_class_error'])}, as in the paper")
        add("not reproduced", f"The paper's {data['paper']['table5_overall_percent']:g} % at "
                              f"{data['paper']['table5_buffer_s']:g} s buffers (Table 5) is not reached by its literal "
                              f"method: variant 'paper' gives {100 * a['accuracy']:.1f} % (95 % CI "
                              f"{100 * a['ci95'][0]:.1f}-{100 * a['ci95'][1]:.1f} %, n = {a['n']}), {err}; "
                              f"{sum(1 for x in a['recall'].values() if x is not None and x < 0.95)} of "
                              f"{len(a['recall'])} classes have a recall below 95 %.")
    # -- beyond physics
    dp = pr.get("deflection_peak_m")
    if dp and dp["per_class"]:
        lo, hi_ = data["thresholds"]["spring_travel_m"]
        peaks = {c: max(x["front"], x["rear"]) for c, x in dp["per_class"].items()}
        beyond = [c for c, x in peaks.items() if x > hi_]
        txt = ("Spring deflections of the linear model (peak |s| per class, front / rear, seed "
               f"{dp['seed']}): " + ", ".join(f"{c} {1e3 * x['front']:.0f} / {1e3 * x['rear']:.0f} mm"
                                               for c, x in dp["per_class"].items())
               + f"; a real suspension has about {1e3 * lo:.0f}-{1e3 * hi_:.0f} mm of travel.")
        if beyond:
            txt += (f" On {', '.join(beyond)} the model leaves physics (up to ±{1e3 * max(peaks.values()):.0f} mm: "
                    "no bump stops, tyres that never leave the road), so the accuracy on these classes is that of "
                    "a linear model, not of a motorcycle.")
        add("beyond physics", txt)
    # -- worst errors
    rows = list(pr["sweep"]["rows"])
    seen = {(r["variant"], r["buffer_s"]) for r in rows}
    rows += [dict(a, variant=v, buffer_s=buf) for v, a in v1.items() if (v, buf) not in seen]
    parts = []
    for v in pr["variant_order"]:
        rs = [r for r in rows if r["variant"] == v and r.get("max_class_error") is not None]
        if not rs:
            continue
        worst = max(rs, key=lambda r: (r["max_class_error"], -r["buffer_s"]))
        low = min(rs, key=lambda r: r["accuracy"])
        parts.append(f"'{v}' errs by up to {_classes(worst['max_class_error'])} (at {worst['buffer_s']:g} s buffers), "
                     f"lowest accuracy {100 * low['accuracy']:.1f} % (at {low['buffer_s']:g} s)")
    if parts:
        add("worst errors", "Largest class error and lowest accuracy per variant over the buffer lengths "
                            f"{', '.join(f'{b:g}' for b in pr['sweep']['buffers_s'])} s: " + "; ".join(parts) + ".")
    # -- the reality twin
    if data.get("robustness"):
        txt = robustness_finding(data["robustness"])
        if txt:
            add("reality twin", txt)
        txt = robustness_knowledge_finding(data["robustness"])
        if txt:
            add("reality twin", txt)
    return out


# ---------------------------------------------------------------------------- metadata
def _git() -> dict:
    def run(*args):
        try:
            p = subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, timeout=10)
        except (OSError, subprocess.SubprocessError):
            return None
        return p.stdout.strip() if p.returncode == 0 else None

    commit = run("rev-parse", "HEAD")
    status = run("status", "--porcelain", "--untracked-files=no")
    return {"commit": commit, "branch": run("rev-parse", "--abbrev-ref", "HEAD"),
            "dirty": None if status is None else bool(status)}


def _versions() -> dict:
    out = {"python": platform.python_version()}
    for pkg in ("roadclass", "numpy", "scipy", "control", "matplotlib", "jinja2"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def _scenario_file(name: str) -> dict:
    p = Path(load_scenario(name)["_source"])
    try:
        shown = str(p.relative_to(REPO))
    except ValueError:
        shown = str(p)
    return {"name": name, "path": shown, "sha256": hashlib.sha256(p.read_bytes()).hexdigest()}


# ------------------------------------------------------------------------------ public
def collect(seeds=None, quick: bool = False, progress: bool = True) -> dict:
    """Run the default validations of the three estimators and collect everything the
    report shows in one plain, JSON-ready dict.

    Parameters
    ----------
    seeds : list of int, optional
        Seeds for every scenario (profile rides, curve-road sensor noise, mountain-road
        sensor noise) and the root of the Table 1 profiles; default: each scenario's own
        seeds and :data:`TABLE1_SEED`.
    quick : bool
        One seed per scenario, three buffer lengths, one Table 1 profile per class, the
        realistic scenario's quick subset (for tests; the verdicts then have less
        statistical headroom).  The seeds do not apply to the realistic run, which
        keeps its family's held-out seeds.
    progress : bool
        Progress messages on stderr.

    Returns
    -------
    dict
        Keys ``schema``, ``title``, ``meta``, ``thresholds``, ``paper``, ``checks``,
        ``model``, ``roads``, ``profile``, ``curves``, ``hills``, ``robustness``; numbers in SI units
        (keys name the unit where it is not obvious), non-finite values as None.
    """
    if seeds is not None:
        seeds = [int(s) for s in seeds]
        if not seeds or any(s < 0 for s in seeds):
            raise ValueError(f"seeds: need non-negative integers, got {seeds!r}")
    t_all = time.perf_counter()
    timing: dict = {}
    checks: list = []

    t0 = time.perf_counter()
    _say(progress, "vehicle model")
    model = FullVehicleModel(VehicleParams())
    model_part = _model_part(model)
    timing["model_s"] = time.perf_counter() - t0

    profile_part, track, scn, pseeds = _profile_part(seeds, quick, progress, checks, timing)

    t0 = time.perf_counter()
    root = seeds[0] if seeds else TABLE1_SEED
    per_class = 1 if quick else demo.TABLE1_SEEDS_PER_CLASS
    state = np.random.SeedSequence(root).generate_state(len(ROAD_CLASSES) * per_class, dtype=np.uint32)
    t1_seeds = {c: [int(s) for s in state[k * per_class:(k + 1) * per_class]] for k, c in enumerate(ROAD_CLASSES)}
    _say(progress, f"roads: test track of seed {pseeds[0]}, Table 1 ({per_class} x "
                   f"{demo.TABLE1_LENGTH / 1000:g} km per class and convention)")
    roads_part = _roads_part(track, scn, t1_seeds, checks)
    roads_part["track"]["seed"] = pseeds[0]
    timing["roads_s"] = time.perf_counter() - t0

    curves_part = _curves_part(seeds, quick, progress, checks, timing)
    hills_part = _hills_part(seeds, quick, progress, checks, timing)
    robustness_part = _robustness_part(quick, progress, timing)
    # issue 9's targets are shown with the Robustness section, not among the checks: those
    # are our thresholds that named tests hold; these are targets not (all) reached yet
    robustness_part["targets"] = robustness_checks(robustness_part)
    timing["total_s"] = time.perf_counter() - t_all

    order = {"model": 0, "roads": 1, "profile": 2, "curves": 3, "hills": 4}
    checks.sort(key=lambda c: order[c["section"]])  # stable: keeps the order within a section
    meta = {
        "created_utc": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat(),
        "quick": bool(quick),
        "versions": _versions(),
        "git": _git(),
        "platform": f"{platform.system()} {platform.machine()}",
        "seeds": {"profile": pseeds, "curves": curves_part["scenario"]["seeds"],
                  "hills": hills_part["scenario"]["seeds"], "robustness": robustness_part["scenario"]["seeds"],
                  "robustness_tuning_seeds": robustness_part["scenario"]["tuning_seeds"], "table1_root": root, "table1": t1_seeds,
                  "track": pseeds[0], "profile_tuning_seeds": list(scn.tuning_seeds)},
        "scenario_files": [_scenario_file(n) for n in SCENARIOS.values()],
        "wall_time_s": {k: round(v, 2) for k, v in timing.items()},
        "notes": [
            "Seeds: the scenario files' validation seeds, which were not used while tuning the estimators "
            "(tuning seeds are listed in the files).",
        ] + (["Quick run: one seed per scenario and three buffer lengths -- the verdicts have less "
              "statistical headroom than the test suite's."] if quick else []),
    }
    data = {
        "schema": SCHEMA,
        "title": "roadclass validation report",
        "subtitle": "Road classification for two-wheeled vehicles: roughness (ISO 8608), curves, hilliness",
        "meta": meta,
        "thresholds": targets.as_dict(),
        "paper": paper.as_dict(),
        "checks": checks,
        "labels": list(ROAD_CLASSES),
        "model": model_part,
        "roads": roads_part,
        "profile": profile_part,
        "curves": curves_part,
        "hills": hills_part,
        "robustness": robustness_part,
    }
    data = to_jsonable(data)
    data["findings"] = findings(data)
    return data


def run_report(out: Path, seeds=None, quick: bool = False, progress: bool = True) -> list[Path]:
    """Collect, write ``out/report_data.json``, then build ``out/report.html`` and
    ``out/report.pdf`` from the JSON (so a report can be rebuilt from the data file).

    Returns
    -------
    list of pathlib.Path
        The data file, the HTML and the PDF.
    """
    from roadclass.reports.build import build
    from roadclass.scenarios.jsonio import write_json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    data = collect(seeds=seeds, quick=quick, progress=progress)
    path = out / "report_data.json"
    write_json(data, path)
    data = json.loads(path.read_text())  # build from what was written
    _say(progress, "rendering HTML and PDF")
    t1 = time.perf_counter()
    paths = build(data, out)
    _say(progress, f"collect {t1 - t0:.1f} s, render {time.perf_counter() - t1:.1f} s")
    return [path, Path(paths["html"]), Path(paths["pdf"])]
