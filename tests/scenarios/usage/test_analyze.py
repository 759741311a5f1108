"""``roadclass simulate`` -> ``roadclass analyze`` on the default ride against its truth,
and the bad-input table of scenarios/usage/analyze.py, one test per row; planning by the
estimator registry (every sensor set of a log, IMU only included) and a new estimator
added by one registry entry.

Accuracy targets are those of the estimator issues: road class distance per class
within 3 % of the truth, every curve that counts detected with no false detection,
radius and angle within 10 % (curve_runner's targets; the noisy sensors of the ride
included), the curve count per bin equal to the truth, elevation gains within 1 %
with the logged (true) slope and within 3 % with the Kalman filter
(mountain_road's targets).  The ride's seeds (road 2024, sensors 11) were not used
to choose any estimator setting.
"""
import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from roadclass.estimators.registry import REGISTRY, EstimatorSpec, Requirement, channel_users
from roadclass.models.road import generate_profile
from roadclass.models.simulate import constant_speed, simulate
from roadclass.models.vehicle import FullVehicleModel
from roadclass.scenarios import cli
from roadclass.scenarios.sources import read_log, write_csv, write_mf4
from roadclass.scenarios.usage.analyze import AnalyzeOptions, analyze_log, plan
from roadclass.scenarios.usage.profile import UsageProfile


def cli_main_quiet(argv):
    """The roadclass CLI; the exit code."""
    return cli.main([str(a) for a in argv])


def _main(argv, capsys):
    """(exit code, stdout, stderr) of the CLI."""
    capsys.readouterr()
    rc = cli_main_quiet(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture(scope="module")
def ride_files(tmp_path_factory):
    """The default ride simulated once: CSV log and truth."""
    d = tmp_path_factory.mktemp("ride")
    rc = cli_main_quiet(["simulate", "--out", d / "ride.csv", "--quiet"])
    assert rc == 0
    return d / "ride.csv", d / "ride.truth.json"


@pytest.fixture(scope="module")
def round_trip(ride_files, tmp_path_factory):
    """The default ride analysed as defaults do (the real-bike options on)."""
    log, truth = ride_files
    out = tmp_path_factory.mktemp("analysis")
    assert cli_main_quiet(["analyze", log, "--truth", truth, "--out", out, "--quiet"]) == 0
    return json.loads((out / "usage_profile.json").read_text()), out


@pytest.fixture(scope="module")
def round_trip_linear(ride_files, tmp_path_factory):
    """The default ride (the linear model's world) with the paper's linear-world
    estimator (``--no-hold``): every buffer classified."""
    log, truth = ride_files
    out = tmp_path_factory.mktemp("analysis_linear")
    assert cli_main_quiet(["analyze", log, "--truth", truth, "--out", out, "--quiet", "--no-hold"]) == 0
    return json.loads((out / "usage_profile.json").read_text()), out


def _adds_up(p):
    rcd = p["road_class_distance_m"]
    assert set(rcd) == set("ABCDEFGH") | {"unclassified"}
    assert sum(rcd.values()) == pytest.approx(p["distance_m"], rel=1e-9, abs=1e-9)
    assert sum(s["distance_m"] for s in p["segments"]) == pytest.approx(p["distance_m"], rel=1e-9, abs=1e-9)
    assert sum(p["unclassified_by_reason_m"].values()) == pytest.approx(rcd["unclassified"], rel=1e-9, abs=1e-9)
    for s in p["segments"]:  # never a silent class: a class, or no class and a reason
        assert (s["road_class"] is None) == (s["reason"] is not None)


# ----------------------------------------------------------------------- round trip
def test_round_trip_road_classes(round_trip_linear):
    p, _ = round_trip_linear
    t = p["truth"]
    _adds_up(p)
    assert t["distance_m"]["rel_err"] == pytest.approx(0.0, abs=0.002)
    for c, row in t["road_class_distance_m"].items():
        if c == "unclassified":
            assert row["estimated"] <= 0.005 * p["distance_m"]  # stand-stills, parking
        else:
            assert abs(row["diff"]) <= 0.03 * row["true"] + 1e-9, (c, row)
    assert t["buffers"]["accuracy"] >= 0.98
    # more than one class off: only buffers that straddle a class change may be
    cm = np.array(t["buffers"]["confusion"])
    i, j = np.indices(cm.shape)
    assert cm[np.abs(i - j) >= 2].sum() <= 10  # the default ride changes class 10 times


def test_round_trip_with_the_real_bike_options_keeps_the_rough_classes_as_bounds(round_trip):
    """With the defaults (``hold``) the default ride's rough stretches, whose linear-model
    deflections go beyond a real suspension's travel, are unclassified with the reason
    of their check and keep a lower bound: per class, classified + bounded distance is
    the true distance within 3 % of it + 0.2 % of the ride (the linear world reads the
    bound's class right most of the time; a few G buffers read H)."""
    p, _ = round_trip
    t = p["truth"]
    _adds_up(p)
    assert p["estimators"]["profile"]["variant"] == "ml" and "hold" in p["estimators"]["profile"]
    bound = p["unclassified_at_least_m"]
    assert sum(bound.values()) <= p["road_class_distance_m"]["unclassified"] + 1e-9
    assert sum(bound.values()) > 0.01 * p["distance_m"]  # the ride's F and G stretches
    assert set(p["unclassified_by_reason_m"]) <= {"lift-off", "travel limit", "speed change", "speed below v_min",
                                                  "incomplete buffer", "impulsive", "clipped"}
    for c, row in t["road_class_distance_m"].items():
        if c != "unclassified":
            assert abs(row["estimated"] + bound[c] - row["true"]) <= 0.03 * row["true"] + 0.002 * p["distance_m"], \
                (c, row, bound[c])


def test_round_trip_curves(round_trip):
    p, _ = round_trip
    c = p["truth"]["curves"]
    assert c["n_true"] >= 15
    assert c["detected"] == c["n_true"] and c["false"] == 0
    assert c["max_abs_radius_err"] <= 0.10 and c["max_abs_angle_err"] <= 0.10
    assert c["max_abs_curviness_err"] <= 0.10
    assert all(r["direction_ok"] for r in c["curves"])
    assert c["counts_estimated"] == c["counts_true"]
    assert np.sum(p["curve_counts"]["counts"]) == len(p["curves"])


def test_round_trip_elevation_true_slope(round_trip):
    e = round_trip[0]["truth"]["elevation_gain_m"]
    assert abs(e["positive"]["rel_err"]) <= 0.01 and abs(e["negative"]["rel_err"]) <= 0.01


@pytest.mark.slow
def test_round_trip_elevation_kalman(ride_files, tmp_path):
    log, truth = ride_files
    assert cli_main_quiet(["analyze", log, "--truth", truth, "--slope-source", "kalman", "--out", tmp_path,
                           "--quiet"]) == 0
    p = json.loads((tmp_path / "usage_profile.json").read_text())
    assert p["estimators"]["hilliness"]["slope_source"] == "kalman"
    e = p["truth"]["elevation_gain_m"]
    assert abs(e["positive"]["rel_err"]) <= 0.03 and abs(e["negative"]["rel_err"]) <= 0.03


def test_schema_and_html(round_trip):
    p, out = round_trip
    assert p["schema"] == "roadclass.usage_profile/1"
    for k in ("distance_m", "road_class_distance_m", "segments", "curves", "curve_counts", "curviness_per_km",
              "elevation_gain_m", "hilliness_per_km", "estimators", "source"):
        assert k in p
    assert all(e["ran"] for e in p["estimators"].values())
    cc = p["curve_counts"]
    assert len(cc["counts"]) == len(cc["radius_edges_m"]) - 1 and len(cc["counts"][0]) == len(cc["angle_edges_deg"]) - 1
    assert cc["radius_edges_m"][-1] is None  # infinity
    for c in p["curves"]:
        assert {"t_start_s", "t_end_s", "mean_radius_m", "mean_angle_deg", "curviness_rad", "direction"} <= set(c)
    assert set(p["elevation_gain_m"]) >= {"positive", "negative"}
    html = (out / "usage_profile.html").read_text()
    assert html.count("<svg") >= 4  # classes, curve heat maps, hilliness, timeline
    low = html.lower()
    for bad in ("<script", 'src="http', "src='http", 'href="http', "url(http", "@import", "<img", "<link"):
        assert bad not in low


def test_privacy_no_timestamps(ride_files, tmp_path):
    log, truth = ride_files
    assert cli_main_quiet(["analyze", log, "--truth", truth, "--no-timestamps", "--out", tmp_path, "--quiet"]) == 0
    text = (tmp_path / "usage_profile.json").read_text()
    p = json.loads(text)
    assert p["privacy"] == {"timestamps": False}

    def keys(o):
        if isinstance(o, dict):
            for k, v in o.items():
                yield k
                yield from keys(v)
        elif isinstance(o, list):
            for v in o:
                yield from keys(v)

    found = set(keys(p))
    assert not {k for k in found if k.startswith("t_") or k.endswith("time_s")}, found
    assert "path" not in p["source"] and str(log) not in text
    _adds_up(p)
    assert p["curves"] and "mean_radius_m" in p["curves"][0]
    assert "no time stamps" in (tmp_path / "usage_profile.html").read_text()


@pytest.mark.slow
def test_mf4_log(ride_files, tmp_path):
    log, truth = ride_files
    sig = read_log(log)
    mf4 = write_mf4(tmp_path / "ride.mf4", sig)
    # the linear world's round trip (as test_round_trip_road_classes): the paper's estimator
    assert cli_main_quiet(["analyze", mf4, "--truth", truth, "--out", tmp_path / "o", "--quiet", "--no-hold"]) == 0
    p = json.loads((tmp_path / "o" / "usage_profile.json").read_text())
    assert p["source"]["format"] == "mf4"
    for c, row in p["truth"]["road_class_distance_m"].items():
        if c != "unclassified":
            assert abs(row["diff"]) <= 0.03 * row["true"] + 1e-9, c


# ---------------------------------------------------------------- a short, clean log
@pytest.fixture(scope="module")
def clean(ride_files):
    """120 s of the default ride (motorway and a bit of the town exit)."""
    sig = read_log(ride_files[0])
    m = (sig["time"] >= 100.0) & (sig["time"] < 220.0)
    return {k: v[m].copy() for k, v in sig.items()}


@pytest.fixture(scope="module")
def clean_profile(clean, tmp_path_factory):
    """The usage profile of the clean short log (the reference of the stretch cases)."""
    d = tmp_path_factory.mktemp("clean")
    write_csv(d / "log.csv", clean)
    assert cli_main_quiet(["analyze", d / "log.csv", "--out", d / "out", "--quiet"]) == 0
    return json.loads((d / "out" / "usage_profile.json").read_text())


def _analyze(tmp_path, sig, capsys, *extra, raw=None):
    tmp_path.mkdir(parents=True, exist_ok=True)
    log = tmp_path / "log.csv"
    if raw is not None:
        log.write_text(raw)
    else:
        write_csv(log, sig)
    rc, out, err = _main(["analyze", log, "--out", tmp_path / "out", "--quiet", *extra], capsys)
    assert rc == 0, err
    return json.loads((tmp_path / "out" / "usage_profile.json").read_text())


def _raw_csv(sig, rows):
    names = list(sig)
    head = ",".join(names)
    return head + "\n" + "\n".join(",".join(f"{sig[n][i]:.12g}" for n in names) for i in rows) + "\n"


def test_vehicle_is_used(clean, clean_profile, tmp_path, capsys):
    """The profile estimator uses the given vehicle's transfer functions: Table 2 from a
    file gives the default result; much softer tyres (k_T 40 kN/m instead of 170)
    change the classification (the fork's stiffness hardly does: above the body modes
    the spring deflection follows the road whatever the spring)."""
    table2 = tmp_path / "t2.toml"
    table2.write_text("[vehicle]\nm_s = 283.0\nk_ft = 17000.0\np = 1.5\n")
    soft = tmp_path / "soft.toml"
    soft.write_text("[vehicle]\nk_T = 40000.0\n")
    base = clean_profile
    same = _analyze(tmp_path / "b", clean, capsys, "--vehicle", table2)
    other = _analyze(tmp_path / "c", clean, capsys, "--vehicle", soft)
    assert same["road_class_distance_m"] == base["road_class_distance_m"]
    assert other["estimators"]["profile"]["vehicle"]["k_T"] == 40000.0
    assert other["road_class_distance_m"] != base["road_class_distance_m"]


def test_estimator_not_run(clean, tmp_path, capsys):
    """A log without deflections: curves and hilliness run, the profile estimator does
    not, says why, and all the distance is unclassified with that reason."""
    sig = {k: v for k, v in clean.items() if k not in ("defl_front", "defl_rear", "slope")}
    p = _analyze(tmp_path, sig, capsys)
    e = p["estimators"]
    assert not e["profile"]["ran"] and "defl" in e["profile"]["reason"]
    assert e["curves"]["ran"] and e["hilliness"]["ran"] and e["hilliness"]["slope_source"] == "kalman"
    _adds_up(p)
    assert p["road_class_distance_m"]["unclassified"] == pytest.approx(p["distance_m"])
    assert all("not run" in s["reason"] for s in p["segments"])


def _drop(sig, t0, dur):
    m = ~((sig["time"] >= t0) & (sig["time"] < t0 + dur))
    return {k: v[m] for k, v in sig.items()}


def _set(sig, name, t0, dur, value):
    out = {k: v.copy() for k, v in sig.items()}
    m = (out["time"] >= t0) & (out["time"] < t0 + dur)
    out[name][m] = value(out[name][m]) if callable(value) else value
    return out


def _standstill(sig, t0, dur):
    k = int(np.searchsorted(sig["time"], t0))
    n = int(round(dur * 100))
    out = {}
    for name, v in sig.items():
        if name == "time":
            ins = v[k] + np.arange(n) / 100.0
            out[name] = np.concatenate([v[:k], ins, v[k:] + dur])
        else:
            fill = 0.0 if name in ("speed", "roll", "accel_x") else v[k]
            out[name] = np.concatenate([v[:k], np.full(n, fill), v[k:]])
    return out


STRETCHES = {
    # case: (make the log, reason expected on an unclassified stretch or None)
    "duplicates": (None, None),
    "gap_tiny": (lambda s: _drop(s, 150.0, 0.05), None),
    "gap_short": (lambda s: _drop(s, 150.0, 0.5), "non-finite samples"),
    "gap_long": (lambda s: _drop(s, 150.0, 20.0), "non-finite samples"),
    "nan_run": (lambda s: _set(s, "defl_front", 150.0, 5.0, np.nan), None),  # defl_rear takes over
    "nan_both": (lambda s: _set(_set(s, "defl_front", 150.0, 5.0, np.nan), "defl_rear", 150.0, 5.0, np.nan),
                 "non-finite samples"),
    "negative_speed": (lambda s: _set(s, "speed", 150.0, 10.0, lambda x: -x), "negative speed"),
    "standstill": (lambda s: _standstill(s, 150.0, 180.0), "speed below v_min"),
    "roll_spike": (lambda s: _set(s, "roll", 150.0, 0.2, 2.0), None),
}


@pytest.mark.parametrize("case", list(STRETCHES))
def test_bad_input_stretch(case, clean, clean_profile, tmp_path, capsys):
    make, reason = STRETCHES[case]
    ref = clean_profile
    if case == "duplicates":
        rows = [i for i in range(clean["time"].size) for _ in range(2 if 4950 <= i < 5000 else 1)]  # 50 rows twice
        p = _analyze(tmp_path, None, capsys, raw=_raw_csv(clean, rows))
    else:
        p = _analyze(tmp_path, make(clean), capsys)
    _adds_up(p)
    segs = p["segments"]
    if reason is not None:
        hit = [s for s in segs if s["road_class"] is None and s["reason"] == reason]
        assert hit, [(s["road_class"], s["reason"]) for s in segs]
        assert p["unclassified_by_reason_m"][reason] == pytest.approx(sum(s["distance_m"] for s in hit))
    if case == "duplicates":
        kinds = {q["kind"] for q in p["source"]["problems"]}
        assert "duplicate_time" in kinds
        assert p["road_class_distance_m"] == pytest.approx(ref["road_class_distance_m"], rel=1e-6, abs=1e-6)
    elif case == "gap_tiny":  # 5 dropped frames: bridged by the reader, still classified
        assert "gap_bridged" in {q["kind"] for q in p["source"]["problems"]}
        assert p["road_class_distance_m"]["unclassified"] == pytest.approx(
            ref["road_class_distance_m"]["unclassified"], abs=1.0)
        assert p["distance_m"] == pytest.approx(ref["distance_m"], rel=1e-4)
    elif case in ("gap_short", "gap_long"):
        # the time base keeps the gap (NaN), the distance over it is bridged: nothing lost
        assert p["bridged_distance_m"] > 0
        assert p["distance_m"] == pytest.approx(ref["distance_m"], rel=0.002)
        assert p["duration_s"] == pytest.approx(ref["duration_s"], abs=0.02)
        lost = sum(s["duration_s"] for s in segs if s["reason"] == reason)
        dur = 0.5 if case == "gap_short" else 20.0
        assert dur <= lost <= dur + 2.0  # the buffers that touch the gap
    elif case in ("nan_run", "nan_both"):
        assert p["distance_m"] == pytest.approx(ref["distance_m"], rel=1e-9)
        assert p["bridged_distance_m"] == 0.0
        if case == "nan_run":  # sensor fallback: classified from defl_rear, nothing lost
            assert "non-finite samples" not in p["unclassified_by_reason_m"]
            assert p["road_class_distance_m"]["unclassified"] == pytest.approx(
                ref["road_class_distance_m"]["unclassified"], abs=1.0)
    elif case == "negative_speed":
        neg = sum(s["distance_m"] for s in segs if s["reason"] == "negative speed")
        assert neg == pytest.approx(0.0, abs=1.0)  # negative speed counts as 0 m
        assert p["curves"] is not None
    elif case == "standstill":
        still = [s for s in segs if s["reason"] == reason]
        assert max(s["duration_s"] for s in still) >= 179.0
        assert sum(s["distance_m"] for s in still) < 5.0
        assert p["distance_m"] == pytest.approx(ref["distance_m"], rel=0.002)
        assert p["duration_s"] == pytest.approx(ref["duration_s"] + 180.0, abs=0.02)
    elif case == "roll_spike":
        # set invalid by the plausibility layer (out of the roll range, a warning) or the pipeline's note
        assert any("roll" in n and "invalid" in n for n in p["notes"]) or any(
            q["kind"] == "out_of_range" and q["channel"] == "roll" and q["severity"] == "warning"
            for q in p["source"]["problems"])
        assert p["road_class_distance_m"] == pytest.approx(ref["road_class_distance_m"], rel=1e-9, abs=1e-9)


# ------------------------------------------------------------------------ clean errors
def _csv(text):
    return lambda d: _write(d / "log.csv", text)


def _roll_degrees(d, clean):
    sig = {k: v.copy() for k, v in clean.items()}
    sig["roll"] = np.degrees(sig["roll"])
    p = d / "log.csv"
    write_csv(p, sig)  # written as [rad]: the values are degrees
    return p


def _mf4(d, clean, how):
    p = write_mf4(d / "log.mf4", clean)
    data = p.read_bytes()
    if how == "truncated":
        p.write_bytes(data[: len(data) // 3])
    else:
        rng = np.random.default_rng(0)
        p.write_bytes(data[:64] + rng.integers(0, 256, 4096, dtype=np.uint8).tobytes())
    return p


ERRORS = {
    # case: (make the log -> path, extra CLI args (d -> list), words the message must hold)
    "empty": (_csv(""), None, ["empty"]),
    "header_only": (_csv("time [s],speed [m/s],roll [rad]\n"), None, ["header"]),
    "no_speed": (_csv("time [s],roll [rad]\n0,0\n0.01,0\n0.02,0\n"), None, ["speed", "it has: time, roll"]),
    "no_estimator": (_csv("time [s],speed [m/s]\n0,1\n0.01,1\n0.02,1\n"), None, ["no estimator", "time, speed"]),
    "unknown_unit": (_csv("time [s],speed [furlong/fortnight],roll [rad]\n0,1,0\n0.01,1,0\n"), None,
                     ["unknown unit", "furlong/fortnight"]),
    "non_numeric": (_csv("time [s],speed [m/s],roll [rad]\n0,1,0\n0.01,abc,0\n0.02,1,0\n"), None,
                    ["line 3", "abc"]),
    "backwards": (_csv("time [s],speed [m/s],roll [rad]\n0,1,0\n0.02,1,0\n0.01,1,0\n0.03,1,0\n"), None,
                  ["backwards"]),
    "roll_degrees": ("roll_degrees", None, ["roll", "deg"]),
    "mf4_truncated": ("mf4_truncated", None, ["log.mf4", "MF4"]),
    "mf4_corrupt": ("mf4_corrupt", None, ["log.mf4", "MF4"]),
    "vehicle_unknown_key": ("clean", lambda d: ["--vehicle", _write(d / "v.toml", "[vehicle]\nwheel = 1.0\n")],
                            ["v.toml", "unknown key", "wheel"]),
    "vehicle_negative": ("clean", lambda d: ["--vehicle", _write(d / "v.toml", "[vehicle]\nk_ft = -17000.0\n")],
                         ["v.toml", "k_ft", "-17000"]),
    "out_not_writable": ("clean", lambda d: ["--out", _write(d / "afile", "")], ["--out", "afile"]),
}


def _write(p, text):
    p.write_text(text)
    return p


@pytest.mark.parametrize("case", list(ERRORS))
def test_bad_input_error(case, clean, tmp_path, capsys):
    make, extra, words = ERRORS[case]
    if make == "roll_degrees":
        log = _roll_degrees(tmp_path, clean)
    elif make in ("mf4_truncated", "mf4_corrupt"):
        log = _mf4(tmp_path, clean, make[4:])
    elif make == "clean":
        log = tmp_path / "log.csv"
        write_csv(log, clean)
    else:
        log = make(tmp_path)
    args = ["analyze", log, "--quiet"]
    extra_args = extra(tmp_path) if extra else []
    if "--out" not in extra_args:
        args += ["--out", tmp_path / "out"]
    rc, out, err = _main(args + extra_args, capsys)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("roadclass: error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not (tmp_path / "out" / "usage_profile.json").exists()


def test_simulate_errors(tmp_path, capsys):
    rc, _, err = _main(["simulate", "--out", tmp_path / "ride.txt"], capsys)
    assert rc == 2 and "use .csv or .mf4" in err
    bad = tmp_path / "r.toml"
    bad.write_text("name = 'x'\n[route]\nelements = [{ type = 'straight', length = 100.0 }]\n")
    rc, _, err = _main(["simulate", bad, "--out", tmp_path / "ride.csv"], capsys)
    assert rc == 2 and "road_class" in err and len(err.strip().splitlines()) == 1


def test_truth_file_errors(clean, tmp_path, capsys):
    log = tmp_path / "log.csv"
    write_csv(log, clean)
    (tmp_path / "t.json").write_text('{"schema": "other"}')
    rc, _, err = _main(["analyze", log, "--truth", tmp_path / "t.json", "--out", tmp_path / "o"], capsys)
    assert rc == 2 and "truth" in err


def test_channel_map(clean, clean_profile, tmp_path, capsys):
    """Logger names and units through --map (the reading layer's channel map)."""
    sig = {("VehSpd" if k == "speed" else "Lean" if k == "roll" else k): v for k, v in clean.items()}
    sig["VehSpd"] = sig["VehSpd"] * 3.6
    log = tmp_path / "log.csv"
    write_csv(log, sig)
    p = _analyze(tmp_path, None, capsys, "--map", "speed=VehSpd[km/h]", "--map", "roll=Lean", raw=log.read_text())
    ref = clean_profile
    assert p["distance_m"] == pytest.approx(ref["distance_m"], rel=1e-6)
    assert p["estimators"]["curves"]["ran"]
    assert math.isclose(p["road_class_distance_m"]["A"], ref["road_class_distance_m"]["A"], rel_tol=1e-6)


def test_chunking_does_not_change_results(clean, clean_profile, tmp_path, capsys):
    p = _analyze(tmp_path, clean, capsys, "--chunk-s", "7.3")
    assert p["road_class_distance_m"] == pytest.approx(clean_profile["road_class_distance_m"], rel=1e-12, abs=1e-9)
    assert [(x["road_class"], x["reason"], x["t_start_s"]) for x in p["segments"]] == [
        (x["road_class"], x["reason"], x["t_start_s"]) for x in clean_profile["segments"]]
    assert p["curves"] == clean_profile["curves"]
    assert p["elevation_gain_m"] == clean_profile["elevation_gain_m"]


# ------------------------------------------------------------- planning by the registry
def test_plan_uses_every_sensor_set_the_log_has():
    imu = plan(["time", "speed", "acc_body", "pitch_rate"])
    assert imu["profile"].ran and imu["profile"].channels == ("speed", "acc_body", "pitch_rate")
    assert not imu["curves"].ran and imu["curves"].reason == "needs speed + roll; the log has no roll"
    assert not imu["hilliness"].ran and "no accel_x, no slope" in imu["hilliness"].reason
    assert plan(["time", "speed", "pitch_rate"])["profile"].channels == ("speed", "pitch_rate")
    assert plan(["time", "speed", "defl_rear"])["profile"].channels == ("speed", "defl_rear")
    both = plan(["time", "speed", "defl_front", "defl_rear", "acc_body", "slope", "accel_x"])
    assert both["profile"].channels == ("speed", "defl_front", "defl_rear", "acc_body")
    assert both["hilliness"].requirement.key == "channel"
    assert plan(["time", "speed", "slope", "accel_x"], AnalyzeOptions(slope_source="kalman"))[
        "hilliness"].channels == ("speed", "accel_x")
    none = plan(["time", "speed"])["profile"]
    assert not none.ran and "defl_front" in none.reason and "acc_body" in none.reason


def test_plan_forced_slope_source_must_be_possible():
    with pytest.raises(ValueError, match="--slope-source kalman: the log has no accel_x"):
        plan(["time", "speed", "slope"], AnalyzeOptions(slope_source="kalman"))
    with pytest.raises(ValueError, match="--slope-source channel: the log has no slope"):
        plan(["time", "speed", "accel_x"], AnalyzeOptions(slope_source="channel"))


@pytest.fixture(scope="module")
def imu_ride():
    """A simulated class C road at 15 m/s (seed 402, not used for any setting): the
    linear model's outputs, with the IMU channels acc_body and pitch_rate."""
    road = generate_profile("C", 15.0 * 60.0 + 30.0, dx=0.01, seed=402)
    return simulate(FullVehicleModel(), road, constant_speed(15.0, 60.0)).signals()


@pytest.mark.parametrize("sensors", [("acc_body", "pitch_rate"), ("acc_body",), ("pitch_rate",),
                                     ("defl_front", "defl_rear", "acc_body", "pitch_rate")])
def test_imu_only_log_is_classified(imu_ride, sensors, tmp_path):
    log = write_csv(tmp_path / "imu.csv", {k: imu_ride[k] for k in ("time", "speed") + sensors})
    p = analyze_log(log, options=AnalyzeOptions(variant="ml")).to_dict()
    e = p["estimators"]["profile"]
    assert e["ran"] and e["channels"] == ["speed", *sensors]
    assert not p["estimators"]["curves"]["ran"] and not p["estimators"]["hilliness"]["ran"]
    _adds_up(p)
    rcd = p["road_class_distance_m"]
    assert p["distance_m"] == pytest.approx(15.0 * 60.0, rel=1e-3)
    assert rcd["C"] >= 0.95 * p["distance_m"], rcd  # the road is ISO class C


# ------------------------------------------------------------- a new estimator, one entry
@dataclass
class _ToyResult:
    n: int
    max_speed: float

    def to_dict(self):
        return {"n": self.n, "max_speed": self.max_speed}


class _ToyEstimator:
    """Counts samples and the highest speed: the smallest estimator of the protocol."""

    channels = ("time", "speed")

    def __init__(self):
        self.n, self.vmax, self.latest = 0, -np.inf, None

    def update(self, chunk):
        v = np.asarray(chunk["speed"], dtype=float)
        self.n += v.size
        if v.size:
            self.vmax = max(self.vmax, float(np.nanmax(v)))
        return self

    def finish(self):
        return _ToyResult(self.n, self.vmax)


def test_a_new_estimator_is_one_registry_entry(clean, tmp_path, monkeypatch):
    spec = EstimatorSpec("toy", (Requirement("speed", ("speed",)),), build=lambda ctx: _ToyEstimator(),
                         contribute=lambda res, ctx: {"toy": None if res is None else res.to_dict()},
                         describe=lambda ctx: {"answer": 42})
    monkeypatch.setitem(REGISTRY, "toy", spec)
    log = write_csv(tmp_path / "log.csv", clean)
    p = analyze_log(log, options=AnalyzeOptions(variant="ml"))
    d = p.to_dict()
    assert d["estimators"]["toy"] == {"ran": True, "reason": "speed", "channels": ["speed"], "answer": 42}
    assert d["toy"] == {"n": clean["time"].size, "max_speed": pytest.approx(float(np.max(clean["speed"])))}
    assert channel_users()["speed"][-1] == "toy"
    assert UsageProfile.from_dict(d).sections["toy"] == d["toy"]
    # the registry can also be given explicitly: only that estimator then runs
    q = analyze_log(log, options=AnalyzeOptions(variant="ml"), registry={"toy": spec}).to_dict()
    assert list(q["estimators"]) == ["toy"] and q["toy"]["n"] == clean["time"].size


# ------------------------------------------------------------------ imports of analyze
@pytest.mark.slow
def test_analyze_without_truth_imports_no_plotting_and_no_ride_models(clean, tmp_path):
    """`roadclass analyze` imports only what it needs (issue 11, Speed): the usage page is
    hand-written SVG (no matplotlib) and the ride models of the truth comparison (with
    them scipy.signal's filter design) are imported only for a truth file."""
    import subprocess
    import sys

    log = write_csv(tmp_path / "log.csv", clean)
    probe = ("import json, sys\n"
             "from roadclass.scenarios.cli import main\n"
             f"rc = main(['analyze', {str(log)!r}, '--out', {str(tmp_path / 'out')!r}, '--quiet'])\n"
             "heavy = ('matplotlib', 'roadclass.models.ride', 'roadclass.models.rider', "
             "'roadclass.scenarios.usage.truth', 'roadclass.scenarios.validation.metrics')\n"
             "print(json.dumps({'rc': rc, 'loaded': [m for m in heavy if m in sys.modules]}))")
    res = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out == {"rc": 0, "loaded": []}
    assert (tmp_path / "out" / "usage_profile.html").read_text().count("<svg") >= 4


def test_a_calibrated_contact_length_reaches_the_profile_estimator(ride_files, tmp_path, capsys):
    """The vehicle TOML's [estimator] contact_length and sensor_cutoff_hz (what roadclass
    calibrate writes) are the real-bike options' contact length and sensor filter;
    --contact-length [mm] and --sensor-cutoff [Hz] override them; an unknown key of that
    table is an error naming it."""
    log, _ = ride_files
    short = tmp_path / "short.csv"
    lines = log.read_text().splitlines()
    short.write_text("\n".join(lines[:6002]) + "\n")  # the header and 60 s
    veh = tmp_path / "bike.toml"
    veh.write_text("[vehicle]\nm_s = 283.0\n\n[estimator]\ncontact_length = 0.2\n")
    out = tmp_path / "a"
    assert cli_main_quiet(["analyze", short, "--vehicle", veh, "--out", out, "--quiet"]) == 0
    hold = json.loads((out / "usage_profile.json").read_text())["estimators"]["profile"]["hold"]
    assert hold["contact_length_m"] == 0.2
    out = tmp_path / "b"
    assert cli_main_quiet(["analyze", short, "--vehicle", veh, "--contact-length", "100", "--out", out,
                           "--quiet"]) == 0
    assert json.loads((out / "usage_profile.json").read_text())["estimators"]["profile"]["hold"][
        "contact_length_m"] == pytest.approx(0.1)
    veh.write_text("[vehicle]\nm_s = 283.0\n\n[estimator]\ncontact_length = 0.2\nsensor_cutoff_hz = 30.0\n")
    out = tmp_path / "d"
    assert cli_main_quiet(["analyze", short, "--vehicle", veh, "--out", out, "--quiet"]) == 0
    hold = json.loads((out / "usage_profile.json").read_text())["estimators"]["profile"]["hold"]
    assert hold["sensor_cutoff_hz"] == 30.0 and hold["contact_length_m"] == 0.2
    out = tmp_path / "e"
    assert cli_main_quiet(["analyze", short, "--vehicle", veh, "--sensor-cutoff", "0", "--out", out, "--quiet"]) == 0
    assert json.loads((out / "usage_profile.json").read_text())["estimators"]["profile"]["hold"][
        "sensor_cutoff_hz"] == 0.0
    veh.write_text("[vehicle]\nm_s = 283.0\n\n[estimator]\ncontact = 0.2\n")
    rc, _, err = _main(["analyze", short, "--vehicle", veh, "--out", tmp_path / "c", "--quiet"], capsys)
    assert rc == 2 and "unknown key(s) contact" in err and len(err.strip().splitlines()) == 1


def test_a_fitted_tyre_model_reaches_the_profile_estimator(ride_files, tmp_path, capsys):
    """[estimator] unilateral_tyre (roadclass calibrate --fit-tyre) switches the
    profile estimator's unilateral tyre on; --tyre overrides it; it must be a boolean."""
    log, _ = ride_files
    short = tmp_path / "short.csv"
    short.write_text("\n".join(log.read_text().splitlines()[:6002]) + "\n")
    veh = tmp_path / "bike.toml"
    veh.write_text("[vehicle]\nm_s = 283.0\n\n[estimator]\nunilateral_tyre = true\n")
    for name, extra, want in (("a", [], True), ("b", ["--tyre", "linear"], False)):
        out = tmp_path / name
        assert cli_main_quiet(["analyze", short, "--vehicle", veh, "--out", out, "--quiet", *extra]) == 0
        assert json.loads((out / "usage_profile.json").read_text())["estimators"]["profile"]["hold"][
            "unilateral_tyre"] is want
    out = tmp_path / "c"
    assert cli_main_quiet(["analyze", short, "--out", out, "--quiet"]) == 0  # no TOML: the linear tyre
    assert json.loads((out / "usage_profile.json").read_text())["estimators"]["profile"]["hold"][
        "unilateral_tyre"] is False
    veh.write_text("[vehicle]\nm_s = 283.0\n\n[estimator]\nunilateral_tyre = 1\n")
    rc, _, err = _main(["analyze", short, "--vehicle", veh, "--out", tmp_path / "d", "--quiet"], capsys)
    assert rc == 2 and "unilateral_tyre" in err and "true or false" in err


def test_a_fitted_friction_reaches_the_profile_estimator(ride_files, tmp_path, capsys):
    """[estimator] friction_front / friction_rear (roadclass calibrate --fit-friction)
    reach the profile estimator; --friction overrides them; a negative force is refused
    naming the file."""
    log, _ = ride_files
    short = tmp_path / "short.csv"
    short.write_text("\n".join(log.read_text().splitlines()[:3002]) + "\n")
    veh = tmp_path / "bike.toml"
    veh.write_text("[vehicle]\nm_s = 283.0\n\n[estimator]\nfriction_front = 35.0\nfriction_rear = 17.5\n")
    for name, extra, want in (("a", [], (35.0, 17.5)), ("b", ["--friction", "0", "0"], (0.0, 0.0))):
        out = tmp_path / name
        assert cli_main_quiet(["analyze", short, "--vehicle", veh, "--out", out, "--quiet", *extra]) == 0
        hold = json.loads((out / "usage_profile.json").read_text())["estimators"]["profile"]["hold"]
        assert (hold["friction_front_n"], hold["friction_rear_n"]) == want
    veh.write_text("[vehicle]\nm_s = 283.0\n\n[estimator]\nfriction_front = -3.0\n")
    rc, _, err = _main(["analyze", short, "--vehicle", veh, "--out", tmp_path / "d", "--quiet"], capsys)
    assert rc == 2 and "friction_front" in err and str(veh) in err


def test_profile_sensors_auto_takes_the_deflections_when_the_log_has_both(tmp_path):
    """A log with deflections and IMU: ``profile_sensors="auto"`` runs the profile
    estimator on the deflections (variant auto -> ml), ``"all"`` on all four; an IMU
    alone gets the robust variant."""
    rng = np.random.default_rng(5)
    n = 6000
    t = np.arange(n) / 100.0
    sig = {"time": t, "speed": np.full(n, 12.0), "defl_front": 1e-3 * rng.standard_normal(n),
           "defl_rear": 1e-3 * rng.standard_normal(n), "acc_body": 0.3 * rng.standard_normal(n),
           "pitch_rate": 0.02 * rng.standard_normal(n)}
    log = tmp_path / "both.csv"
    write_csv(log, sig)
    prof = analyze_log(log, options=AnalyzeOptions()).to_dict()["estimators"]["profile"]
    assert (prof["variant"], prof["sensors"]) == ("ml", ["defl_front", "defl_rear"])
    prof = analyze_log(log, options=AnalyzeOptions(profile_sensors="all")).to_dict()["estimators"]["profile"]
    assert prof["sensors"] == ["defl_front", "defl_rear", "acc_body", "pitch_rate"]
    imu = tmp_path / "imu.csv"
    write_csv(imu, {k: v for k, v in sig.items() if not k.startswith("defl")})
    prof = analyze_log(imu, options=AnalyzeOptions()).to_dict()["estimators"]["profile"]
    assert (prof["variant"], prof["sensors"]) == ("robust", ["acc_body", "pitch_rate"])
    with pytest.raises(ValueError, match="profile_sensors"):
        AnalyzeOptions(profile_sensors="imu")
