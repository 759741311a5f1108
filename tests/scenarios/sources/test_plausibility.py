"""The plausibility layer: accept, repair with a reason, mark invalid, or refuse in one line.

The valid log is built from closed forms (speed, slope and a_x = dv/dt + g sin(slope)
consistent by construction), so every expectation comes from the construction, not
from the code under test.
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from roadclass.models.constants import G_N
from roadclass.scenarios.sources import LogProblem, inspect_log, iter_log
from roadclass.scenarios.sources.plausibility import LIMITS, PlausibilityChecker, check_rate

from .logfiles import FS, csv_file, csv_rows

N = 30_000  # 5 min at 100 Hz


def signals(t):
    """Riding at the times ``t`` [s]: speed 7-23 m/s, a_x = dv/dt + g sin(slope) exactly,
    roll +-0.4 rad, deflections of a few mm, body acceleration of about 2 m/s^2."""
    w1, w2 = 2 * np.pi / 40, 2 * np.pi / 17
    speed = 15 + 5 * np.sin(w1 * t) + 3 * np.sin(w2 * t)
    dvdt = 5 * w1 * np.cos(w1 * t) + 3 * w2 * np.cos(w2 * t)
    slope = 0.05 * np.sin(2 * np.pi * t / 60)
    return {
        "time": t,
        "speed": speed,
        "roll": 0.4 * np.sin(2 * np.pi * t / 25),
        "slope": slope,
        "accel_x": dvdt + G_N * np.sin(slope) + 0.2 * np.sin(2 * np.pi * 9.1 * t),
        "defl_front": 0.005 * np.sin(2 * np.pi * 1.7 * t) + 0.002 * np.sin(2 * np.pi * 11.3 * t + 0.3),
        "defl_rear": 0.004 * np.sin(2 * np.pi * 1.9 * t + 1.0) + 0.002 * np.sin(2 * np.pi * 12.7 * t),
        "acc_body": 2.0 * np.sin(2 * np.pi * 1.7 * t + 0.5) + 0.5 * np.sin(2 * np.pi * 13.1 * t),
    }


def valid_log(n=N):
    """``n`` samples at 100 Hz of :func:`signals`."""
    return signals(np.arange(n) / FS)


CLEAN = valid_log()


def run(log, chunk=6000, **kw):
    """Checked log (all chunks and the finish joined) and the problems."""
    c = PlausibilityChecker(FS, **kw)
    n = log["time"].size
    outs = [c.check({k: v[a:a + chunk] for k, v in log.items()}) for a in range(0, n, chunk)]
    outs.append(c.finish())
    return {k: np.concatenate([o[k] for o in outs if k in o]) for k in log}, c.problems


def corrupt(**changes):
    log = {k: v.copy() for k, v in CLEAN.items()}
    for k, f in changes.items():
        log[k] = f(log[k])
    return log


def kinds(problems, channel=None):
    return {(p.kind, p.severity) for p in problems if channel is None or p.channel == channel}


@pytest.mark.parametrize("chunk", [997, 6000, N])
def test_valid_log_passes_unchanged_and_silent(chunk):
    out, probs = run(CLEAN, chunk)
    assert probs == ()
    for k in CLEAN:
        np.testing.assert_array_equal(out[k], CLEAN[k])


def test_glitch_sample_is_repaired_by_interpolation():
    def glitch(x):
        x[5000] = 1e6
        return x
    out, probs = run(corrupt(speed=glitch))
    expected = 0.5 * (CLEAN["speed"][4999] + CLEAN["speed"][5001])  # uniform grid: the midpoint
    assert out["speed"][5000] == pytest.approx(expected, abs=1e-12)
    assert kinds(probs) == {("out_of_range", "info")}
    assert "repaired by interpolation" in probs[0].message and "t = 50 s" in probs[0].message


def test_glitch_within_range_is_found_by_the_median_of_its_neighbours():
    def glitch(x):
        x[8000:8002] = x[8000:8002] + 30.0  # two samples 30 m/s off, still < 120 m/s
        return x
    out, probs = run(corrupt(speed=glitch))
    assert kinds(probs) == {("glitch", "info")}
    assert np.abs(out["speed"] - CLEAN["speed"]).max() < 0.01


@pytest.mark.parametrize("seed", range(4))
def test_glitches_are_those_of_the_median_of_five(seed):
    """A noisy roll with spikes, ties, NaN samples and runs (and a sample near overflow),
    read in chunks of random lengths: the glitch samples are exactly those further than
    the threshold from statistics.median of the finite samples among the five around
    them (at least three), the definition in the module notes."""
    import statistics

    rng = np.random.default_rng(seed)
    n = 4000
    t = np.arange(n) / FS
    x = np.round(0.3 * np.sin(t) + 0.05 * rng.standard_normal(n), 2)  # rounded: ties in the windows
    spikes = rng.choice(n, 80, replace=False)
    x[spikes] += rng.choice([-0.5, 0.5, 0.12], 80)
    x[rng.random(n) < 0.1] = np.nan
    for a in rng.choice(n - 10, 8, replace=False):
        x[a:a + rng.integers(1, 6)] = np.nan
    x = np.clip(x, -1.1, 1.1)
    huge = int(rng.integers(100, n - 100))
    x[huge] = 1e301  # out of range (not a glitch by kind); its chunk takes the sorting branch
    thr = max(LIMITS["roll"].glitch_floor, LIMITS["roll"].glitch_rate * 2 / FS)
    pad = np.concatenate(([np.nan] * 2, x, [np.nan] * 2))
    expected = 0
    for i in range(n):
        w = [v for v in pad[i:i + 5] if np.isfinite(v)]
        if np.isfinite(x[i]) and abs(x[i]) <= 1.2 and len(w) >= 3 and abs(x[i] - statistics.median(w)) > thr:
            expected += 1
    c = PlausibilityChecker(FS, repair_s=0.05)
    a = 0
    while a < n:
        b = min(n, a + int(rng.integers(1, 700)))
        c.check({"time": t[a:b], "roll": x[a:b]})
        a = b
    c.finish()
    found = sum(p.count for p in c.problems if p.kind == "glitch" and p.channel == "roll")
    assert expected > 50 and found == expected


def test_not_available_code_in_logger_units_is_named(tmp_path):
    """0xFFFF * 0.01 km/h = 655.35 km/h: a 'not available' code in the log's unit."""
    t = np.arange(3000) / FS
    v = 36.0 + 0 * t
    v[1500] = 655.35
    p = csv_file(tmp_path, "time [s],speed [km/h],defl_front [m]\n" + csv_rows(t, v, 0.003 * np.sin(7 * t)))
    reader = iter_log(p)
    c = PlausibilityChecker(FS, info=reader.info)
    out = [c.check(ch) for ch in reader] + [c.finish()]
    speed = np.concatenate([o["speed"] for o in out])
    assert speed[1500] == pytest.approx(10.0)
    assert kinds(c.problems) == {("not_available", "info")}


def test_long_bad_stretch_is_marked_invalid_with_a_warning():
    def bad(x):
        x[10_000:10_050] = 65535.0  # 0.5 s of a 'not available' code
        return x
    out, probs = run(corrupt(defl_front=bad))
    assert np.isnan(out["defl_front"][10_000:10_050]).all()
    assert not np.isnan(out["defl_front"][:10_000]).any() and not np.isnan(out["defl_front"][10_050:]).any()
    assert kinds(probs) == {("not_available", "warning")}
    assert probs[0].count == 50


def test_dead_sensor_is_marked_invalid():
    def stuck(x):
        x[12_000:13_000] = x[12_000]
        return x
    out, probs = run(corrupt(defl_rear=stuck))
    assert np.isnan(out["defl_rear"][12_000:13_000]).all() and np.isfinite(out["defl_rear"][13_000:]).all()
    assert np.isfinite(out["defl_rear"][:12_000]).all()
    assert kinds(probs) == {("stuck", "warning")}


def test_standstill_is_not_a_dead_sensor():
    def stop(x):
        x[12_000:13_000] = 0.0
        return x
    log = corrupt(speed=stop)
    log["defl_rear"][12_000:13_000] = 0.001
    _, probs = run(log)
    assert ("stuck", "warning") not in kinds(probs)


def test_saturated_sensor_is_reported():
    _, probs = run(corrupt(defl_front=lambda x: np.clip(x, -0.005, 0.005)))
    assert kinds(probs, "defl_front") == {("saturated", "warning")}
    assert "0.005 m, its maximum" in " ".join(p.message for p in probs)


@pytest.mark.parametrize("channel,factor,match", [
    ("defl_front", 1e3, r"defl_front: RMS 3.\d+ m, more than the 0.3 m travel: is it in mm\?"),
    ("defl_rear", 1e2, r"defl_rear: RMS 0.3\d+ m, more than the 0.3 m travel: is it in cm\?"),
    ("speed", 3.6, r"speed: dv/dt is 3.\d+ x what accel_x says .*: is it km/h labelled m/s\?"),
    ("speed", 1 / 3.6, r"is it m/s labelled km/h\?"),
    ("speed", 1 / 0.44704, r"is it mph labelled m/s\?"),
    ("accel_x", 1 / G_N, r"accel_x: .* is it in g labelled m/s\^2\?"),
    ("accel_x", G_N, r"accel_x: .* is it in m/s\^2 labelled g\?"),
    ("speed", -1.0, r"speed: median -1\d.\d m/s while riding: the sign looks inverted"),
    ("roll", 180 / math.pi, r"roll: .*outside -1.2..1.2 rad.*is it in deg labelled rad\?"),
    ("slope", 180 / math.pi, r"slope: .*outside -0.6..0.6 rad.*is it in deg labelled rad\?"),
])
def test_units_that_lie_are_refused_in_one_line(channel, factor, match):
    with pytest.raises(ValueError, match=match) as exc:
        run(corrupt(**{channel: lambda x: x * factor}))
    assert "\n" not in str(exc.value)


def test_time_in_ms_labelled_s_is_refused():
    """What the reader delivers from a log whose time in ms is labelled s: on its time
    base t, every channel is the ride at t / 1000 s."""
    log = signals(CLEAN["time"] / 1000.0)
    log["time"] = CLEAN["time"]
    with pytest.raises(ValueError, match=r"time: the speed changes .* as fast as accel_x says: is the time in ms"):
        run(log)


def test_slope_with_inverted_sign_is_found_by_accel_x():
    _, probs = run(corrupt(slope=lambda x: -x))
    assert kinds(probs) == {("cross_check", "warning")}
    assert probs[0].channel == "slope" and "factor -1" in probs[0].message and "sign inverted" in probs[0].message


def test_upright_roll_is_suspect():
    _, probs = run(corrupt(roll=lambda x: x * math.pi / 180))
    assert kinds(probs) == {("unit_suspect", "warning")}
    assert "rad labelled deg" in probs[0].message


def test_speed_against_an_odometer(tmp_path):
    """No accel_x: the distance from speed (3.6 x too long) against an odometer channel."""
    t = np.arange(60_000) / FS
    v = 12.0 + 2 * np.sin(t / 30)
    odo = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / FS))) / 1000  # [km], trapezoid
    p = csv_file(tmp_path, "time [s],speed [m/s],odometer [km]\n" + csv_rows(t, 3.6 * v, odo, fmt="{:.12g}"))
    reader = iter_log(p)
    c = PlausibilityChecker(FS, info=reader.info)
    for ch in reader:
        c.check(ch)
    with pytest.raises(ValueError, match=r"speed: 26 km from speed but 7.24 km from odometer \(3.60 x\): "
                                         r"is it km/h labelled m/s"):
        c.finish()
    # an honest speed: no problem
    p = csv_file(tmp_path, "time [s],speed [m/s],odometer [km]\n" + csv_rows(t, v, odo, fmt="{:.12g}"), "ok.csv")
    reader = iter_log(p)
    c = PlausibilityChecker(FS, info=reader.info)
    for ch in reader:
        c.check(ch)
    c.finish()
    assert c.problems == ()


def test_all_nan_channels():
    with pytest.raises(ValueError, match="speed: no valid sample in the whole log"):
        run(corrupt(speed=lambda x: x * np.nan))
    out, probs = run(corrupt(defl_front=lambda x: x * np.nan))
    assert kinds(probs) == {("no_valid", "warning")}
    np.testing.assert_array_equal(out["defl_rear"], CLEAN["defl_rear"])


def test_problem_is_backwards_compatible():
    p = LogProblem("gap_nan", "speed", 3, "msg")
    assert p.severity == "warning" and p.to_dict()["severity"] == "warning"
    assert LogProblem("whatever", None, 0, "m").severity == "info"
    with pytest.raises(ValueError, match="severity"):
        LogProblem("gap_nan", "speed", 3, "msg", "fatal")


@pytest.mark.parametrize("kw", [{"fs": 0}, {"travel_m": 5.0}, {"repair_s": float("nan")}])
def test_bad_parameters(kw):
    with pytest.raises(ValueError):
        PlausibilityChecker(**{"fs": FS, **kw})
    with pytest.raises(TypeError):
        PlausibilityChecker(FS, travel=0.2)


# -- property: a corrupted log never gives a silently different result --------------------

TOL = {"speed": 0.5, "roll": 0.05, "slope": 0.01, "accel_x": 1.0, "defl_front": 0.01, "defl_rear": 0.01,
       "acc_body": 1.5, "time": 0.0}
LIES = [("speed", 3.6), ("speed", 1 / 3.6), ("defl_front", 1e3), ("defl_rear", 100.0),
        ("roll", 180 / math.pi), ("roll", math.pi / 180), ("slope", 180 / math.pi), ("accel_x", G_N),
        ("accel_x", 1 / G_N), ("speed", -1.0), ("slope", -1.0)]
CHANNELS = [k for k in CLEAN if k in LIMITS]

corruption = st.one_of(
    st.tuples(st.just("glitch"), st.sampled_from(CHANNELS), st.integers(0, N - 1),
              st.sampled_from([1e3, -1e6, 1e20, 65535.0, 32767.0, -32768.0])),
    st.tuples(st.just("nan_run"), st.sampled_from(CHANNELS), st.integers(0, N - 1), st.integers(1, 600)),
    st.tuples(st.just("stuck"), st.sampled_from(["defl_front", "defl_rear", "acc_body"]), st.integers(0, N - 1),
              st.integers(250, 2000)),
    st.tuples(st.just("lie"), st.sampled_from(LIES)),
)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ops=st.lists(corruption, min_size=1, max_size=4), chunk=st.integers(50, 20_000))
@example(ops=[("lie", ("speed", 3.6)), ("lie", ("accel_x", 9.80665))], chunk=50)  # both lie: both named
def test_corruptions_are_never_silent(ops, chunk):
    """Either a one-line error, or every sample that differs from the clean log is in a
    channel with a named problem (or NaN in the input: the reader names those), and
    where only repairs (info) were made the repaired values lie within the tolerance."""
    log = {k: v.copy() for k, v in CLEAN.items()}
    lied = set()
    for op in ops:
        if op[0] == "glitch":
            _, ch, i, val = op
            log[ch][i] = val
        elif op[0] == "nan_run":
            _, ch, i, m = op
            log[ch][i:i + m] = np.nan
        elif op[0] == "stuck":  # a dead sensor for m >= 250 samples (stuck_s = 2 s: shorter is accepted)
            _, ch, i, m = op
            i = min(i, N - m)
            log[ch][i:i + m] = log[ch][i]
        else:  # a channel lies about its unit once (two mix-ups on one channel are not a unit)
            ch, factor = op[1]
            if ch in lied:
                continue
            lied.add(ch)
            log[ch] = log[ch] * factor
    input_nan = {k: np.isnan(v) for k, v in log.items()}
    try:
        out, probs = run(log, chunk)
    except ValueError as exc:
        assert "\n" not in str(exc) and ":" in str(exc)
        return
    named = {}
    for p in probs:
        named.setdefault(p.channel, set()).add(p.severity)
    for k in CLEAN:
        a, b = out[k], CLEAN[k]
        differs = ~np.isclose(a, b, rtol=0, atol=1e-12, equal_nan=False) & ~input_nan[k]
        if not differs.any():
            continue
        assert k in named, (k, ops, probs)
        if named[k] == {"info"}:
            assert np.all(np.abs(a[differs] - b[differs]) <= TOL[k]), (k, ops)
    # deterministic: the same result for another chunking
    out2, probs2 = run(log, 6000)
    assert probs2 == probs
    for k in CLEAN:
        np.testing.assert_array_equal(out2[k], out[k])


# -- rate and time-stamp resolution ------------------------------------------------------

def rate_log(tmp_path, dt, n, resolution=None, name="rate.csv"):
    t = np.arange(n) * dt
    if resolution is not None:
        t = np.floor(t / resolution) * resolution
    return csv_file(tmp_path, "time [s],speed [m/s],defl_front [m]\n"
                    + csv_rows(t, 10 + 0 * t, 0.003 * np.sin(7 * t), fmt="{:.10g}"), name)


def test_rate_too_low_for_an_estimator(tmp_path):
    info = inspect_log(rate_log(tmp_path, 0.02, 2000))  # 50 Hz
    rc = check_rate(info, ["speed", "defl_front"], 100.0, estimator="profile")
    assert not rc.ok and rc.reason == "speed: logged at 50 Hz, profile needs 100 Hz: profile not run"
    assert {p.kind for p in rc.problems} == {"rate_too_low"}
    assert check_rate(info, ["speed"], 10.0, estimator="curves").ok
    assert check_rate(info, ["roll"], 100.0).ok  # absent channels are require()'s business


def test_time_stamps_too_coarse(tmp_path):
    """100 Hz samples stamped to 0.1 s: nine of ten dropped as duplicates."""
    info = inspect_log(rate_log(tmp_path, 0.01, 3000, resolution=0.1))
    rc = check_rate(info, ["speed", "defl_front"], 100.0, estimator="profile")
    assert not rc.ok and rc.problems[0].kind == "resolution_too_coarse"
    assert "90 % of its samples share a time stamp" in rc.reason and "10 Hz remain" in rc.reason


def test_rate_fine(tmp_path):
    info = inspect_log(rate_log(tmp_path, 0.01, 2000))
    rc = check_rate(info, ["speed", "defl_front"], 100.0, estimator="profile")
    assert rc.ok and rc.reason == "" and rc.to_dict()["problems"] == []
    with pytest.raises(ValueError, match="min_rate_hz"):
        check_rate(info, ["speed"], 0.0)
