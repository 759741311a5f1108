"""Road profile estimator: streaming == batch, the expected periodogram against a
Monte-Carlo average of simulated rides, bias and accuracy on constant-speed roads,
bad input, distance bookkeeping.

Seeds: 11 (constant-speed road) and 100/101 (A-H track) were used while developing
the estimator; the seeds below (3xx) were not.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadclass.estimators.profile import (VALIDITY_CHECKS, VARIANTS, ProfileEstimator, ProfileParams, _Core,
                                         classify_log)
from roadclass.models import iso8608
from roadclass.models.road import generate_profile
from roadclass.models.simulate import constant_speed, simulate
from roadclass.models.vehicle import FullVehicleModel

MODEL = FullVehicleModel()


def ride(road_class="C", speed=15.0, duration=60.0, seed=301, antialias="fir"):
    prof = generate_profile(road_class, speed * duration + 30.0, dx=0.01, seed=seed)
    res = simulate(MODEL, prof, constant_speed(speed, duration), antialias=antialias)
    return res.signals()


@pytest.fixture(scope="module")
def log_c15():
    return ride()


def as_dicts(results):
    return [r.to_dict() for r in results]


#: Option sets of the streaming test: the defaults and each option of "estimators that hold".
HOLD_OPTIONS = ({}, {"contact_length": 0.15}, {"contact_length": 0.15, "contact_filter": False},
                {"validity": VALIDITY_CHECKS, "kurtosis_max": 3.3, "limit_margin": 0.06},  # some buffers rejected
                {"sensors": ("acc_body", "pitch_rate"), "validity": VALIDITY_CHECKS, "free_fall_margin": 0.7},
                {"sensors": ("acc_body", "pitch_rate"), "line_mask": True, "line_ratio": 3.0},
                {"unilateral_tyre": True, "contact_length": 0.15, "tyre_iterations": 2},
                {"friction_front": 40.0, "friction_rear": 20.0, "unilateral_tyre": True, "tyre_iterations": 2})


@settings(max_examples=25, deadline=None)
@given(cuts=st.lists(st.integers(1, 6000), min_size=0, max_size=12), variant=st.sampled_from(VARIANTS),
       buffer_s=st.sampled_from([0.25, 1.0, 2.0]), opts=st.sampled_from(HOLD_OPTIONS))
def test_streaming_equals_batch(log_c15, cuts, variant, buffer_s, opts):
    batch = classify_log(log_c15, buffer_s=buffer_s, variant=variant, **opts)
    est = ProfileEstimator(buffer_s=buffer_s, variant=variant, **opts)
    edges = [0] + sorted(set(cuts)) + [log_c15["time"].size]
    for a, b in zip(edges[:-1], edges[1:]):
        est.update({k: v[a:b] for k, v in log_c15.items()})
    est.finish()
    assert as_dicts(est.results) == as_dicts(batch)


@pytest.mark.parametrize("opts", [{"unilateral_tyre": True, "contact_length": 0.15, "tyre_iterations": 2},
                                  {"unilateral_tyre": True, "friction_front": 40.0, "friction_rear": 20.0}])
def test_streaming_equals_batch_with_the_equivalent_terms(log_c15, opts):
    """The case Hypothesis found: 240 buffers of 0.25 s at once against 18 and then the
    rest -- the equivalent terms' solves must not depend on how many buffers share them."""
    batch = classify_log(log_c15, buffer_s=0.25, variant="ml", **opts)
    est = ProfileEstimator(buffer_s=0.25, variant="ml", **opts)
    est.update({k: v[:450] for k, v in log_c15.items()})
    est.update({k: v[450:] for k, v in log_c15.items()})
    est.finish()
    assert as_dicts(est.results) == as_dicts(batch)


def test_ring_buffer_memory_is_fixed(log_c15):
    est = ProfileEstimator(buffer_s=1.0)
    ring = est._ring
    for a in range(0, 3000, 37):
        est.update({k: v[a:a + 37] for k, v in log_c15.items()})
    assert est._ring is ring and ring.shape == (4, 100)


@pytest.mark.slow
def test_expected_periodogram_matches_monte_carlo():
    """The mean periodogram of many simulated buffers equals E_k(v) * G_d(n0) -- the
    leakage-aware expectation the corrected variants divide by -- while the paper's
    |H(f_k)|^2 G_d(n_k)/v misses it at the lowest bins (leakage)."""
    v, dur = 10.0, 1000.0
    sig = ride("D", v, dur, seed=302, antialias="none")
    cfg = ProfileParams(variant="ml")
    core = _Core(cfg, MODEL)
    n = cfg.n_samples
    nb = sig["time"].size // n
    x = np.stack([sig["defl_front"][:nb * n].reshape(nb, n), sig["defl_rear"][:nb * n].reshape(nb, n)], 1)
    x = x - x.mean(2, keepdims=True)
    X = np.fft.rfft(x * core.win, axis=2)
    mean_p = ((np.abs(X) ** 2) * core.scale).mean(0)  # (2, nf)
    gd = iso8608.gd_n0("D")
    expected = core.expected(np.array([v]))[0] * gd
    k = np.arange(1, 41)  # 1 ... 40 Hz
    ratio = mean_p[:, k] / expected[:, k]
    # nb = 1000 buffers: the mean of 1000 exponentials has a relative SE of 3.2 %;
    # road periodicity and neighbouring buffers add correlation: allow 5 SE = 16 %
    assert np.all(np.abs(np.log(ratio)) < 0.16), ratio
    naive = MODEL.frequency_response(core.f[k], v)[:2]
    naive = np.abs(naive) ** 2 * gd * (core.f[k] / v / iso8608.N0) ** -2 / v
    assert np.max(mean_p[0, k[:2]] / naive[0, :2]) > 1.3  # leakage is real at 1-2 Hz


@pytest.mark.parametrize("road_class,speed", [("B", 40.0), ("D", 15.0), ("F", 4.0)])
def test_ml_unbiased_and_accurate_at_constant_speed(road_class, speed):
    sig = ride(road_class, speed, 100.0, seed=303)
    res = classify_log(sig, variant="ml")
    ok = [r for r in res if r.road_class]
    g = np.array([r.gd_n0 for r in ok])
    # median log error within 0.05 decades (a class is 0.60 wide)
    assert abs(np.median(np.log10(g / iso8608.gd_n0(road_class)))) < 0.05
    acc = np.mean([r.road_class == road_class for r in ok])
    assert acc >= 0.95, acc  # measured 0.98-1.00 on other seeds


def test_classification_fields_and_bands(log_c15):
    res = classify_log(log_c15, variant="paper")
    r = res[3]
    assert r.road_class in iso8608.ROAD_CLASSES and r.reason is None
    assert r.t_start == pytest.approx(3.0) and r.t_end == pytest.approx(3.99)
    assert r.mean_speed == pytest.approx(15.0) and r.distance == pytest.approx(15.0)
    assert len(r.band_psd) == 10
    # at 15 m/s and 1 s buffers, f = 1..50 Hz covers n = 0.067..3.3 cycles/m: the
    # lowest three bands (n_c <= 0.031) hold no bin and are left out
    assert all(np.isnan(r.band_psd[:3])) and np.isfinite(r.band_psd[4])
    assert r.n_bands == sum(np.isfinite(r.band_psd))


def test_distances_add_up(log_c15):
    est = ProfileEstimator(variant="ml")
    est.update(log_c15)
    est.finish()
    d = est.class_distance()
    assert d["total"] == pytest.approx(sum(v for k, v in d.items() if k != "total"))
    assert d["total"] == pytest.approx(15.0 * 60.0, rel=1e-3)
    assert d["unclassified"] == pytest.approx(15.0 * 0.01)  # the single extra sample at t = 60 s


def bad_stretch(log, key, a, b, value):
    d = {k: v.copy() for k, v in log.items()}
    d[key][a:b] = value
    return d


@pytest.mark.parametrize("variant", VARIANTS)
def test_bad_stretches_are_unclassified_with_reason(log_c15, variant):
    d = bad_stretch(log_c15, "defl_front", 150, 160, np.nan)
    d["defl_rear"][150:160] = np.nan  # both sensors dead in buffer 1
    d["time"][420:] += 0.5  # a dropped stretch of CAN frames inside buffer 4
    d["speed"][700:800] = 2.0  # below v_min
    d["speed"][900:905] = -1.0
    res = classify_log(d, variant=variant)
    why = {i: r.reason for i, r in enumerate(res)}
    assert why[1] == "non-finite samples" and res[1].road_class is None
    assert why[4] == "time gap"
    assert why[7] == "speed below v_min" and why[9] == "negative speed"
    assert why[2] is None and res[2].road_class is not None
    d2 = {k: v.copy() for k, v in log_c15.items()}
    d2["time"][1250] = d2["time"][1248]
    assert classify_log(d2, variant=variant)[12].reason == "non-monotonic time"


def test_speed_outside_stack(log_c15):
    d = {k: v.copy() for k, v in log_c15.items()}
    d["speed"][:] = 90.0
    assert classify_log(d)[0].reason == "speed outside stack"


def test_malformed_calls_raise(log_c15):
    with pytest.raises(ValueError, match="missing channel.*defl_rear"):
        classify_log({k: v for k, v in log_c15.items() if k != "defl_rear"})
    d = dict(log_c15)
    d["speed"] = d["speed"][:-5]
    with pytest.raises(ValueError, match="equal length"):
        classify_log(d)
    d = dict(log_c15)
    d["time"] = d["time"] * 2  # 50 Hz
    with pytest.raises(ValueError, match="fs = 100 Hz"):
        classify_log(d)
    with pytest.raises(ValueError, match="variant"):
        classify_log(log_c15, variant="best")
    with pytest.raises(TypeError):
        ProfileEstimator(bufer_s=1.0)
    with pytest.raises(ValueError, match="buffer_s"):
        ProfileParams(buffer_s=0.013)
    with pytest.raises(ValueError, match="sensors"):
        ProfileParams(sensors=("defl_side",))


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("dead, alive", [("defl_front", "defl_rear"), ("defl_rear", "defl_front")])
def test_a_dead_sensor_falls_back_to_the_other(log_c15, variant, dead, alive):
    """Issue 12: a dead deflection sensor in some buffers does not throw them away: those
    buffers are classified from the other sensor, as an estimator with only that sensor
    classifies them (same class and reason; the FFT of a differently shaped batch may
    differ in the last bits); the buffers with both sensors are unchanged."""
    d = {k: v.copy() for k, v in log_c15.items()}
    d[dead][1000:3000] = np.nan  # buffers 10-29
    both = classify_log(log_c15, variant=variant)
    fell = classify_log(d, variant=variant)
    alone = classify_log(log_c15, variant=variant, sensors=(alive,))
    for i, r in enumerate(fell):
        ref = alone[i] if 10 <= i < 30 else both[i]
        assert (r.road_class, r.reason, r.n_bands) == (ref.road_class, ref.reason, ref.n_bands), i
        assert np.allclose(r.band_psd, ref.band_psd, rtol=1e-9, equal_nan=True), i
        assert r.gd_n0 == pytest.approx(ref.gd_n0, rel=1e-9, nan_ok=True), i
    assert sum(r.road_class is not None for r in fell[10:30]) >= 15


def test_single_sensor_and_extra_outputs(log_c15):
    for sensors in (("defl_front",), ("defl_rear",), ("defl_front", "defl_rear", "acc_body")):
        res = classify_log(log_c15, variant="ml", sensors=sensors)
        acc = np.mean([r.road_class == "C" for r in res if r.road_class])
        assert acc > 0.9, (sensors, acc)


def test_robust_variant_withstands_sensor_noise():
    """White noise of 0.3 mm on both deflections (held-out measurement: ml 74.9 %,
    robust 98.6 % on the A-H track): on a smooth class-B road at 40 m/s (deflection
    RMS ~ 4 mm) the noise floor fit keeps the class while the plain ML reads the
    noise as road (measured: ml 43 %, robust 98 %)."""
    sig = ride("B", 40.0, 100.0, seed=304)
    rng = np.random.default_rng(305)
    noisy = dict(sig)
    for ch in ("defl_front", "defl_rear"):
        noisy[ch] = sig[ch] + rng.normal(0.0, 3e-4, sig[ch].size)
    acc = {v: np.mean([r.road_class == "B" for r in classify_log(noisy, variant=v) if r.road_class])
           for v in ("ml", "robust")}
    assert acc["robust"] >= 0.95, acc
    assert acc["ml"] < 0.8, acc  # the failure the robust variant exists for
    clean = np.mean([r.road_class == "B" for r in classify_log(sig, variant="robust") if r.road_class])
    assert clean >= 0.95


def test_robust_keeps_the_ml_estimate_where_the_floors_are_not_called_for():
    """The noise floors' likelihood-ratio test (noise_level): without noise most
    buffers keep the "ml" estimate exactly, with the floor always kept (level 0)
    hardly any (a floor fitted to nothing); with 0.3 mm of noise nearly every buffer
    keeps its floors (the test does not undo the fit where it is needed), and a
    stricter level keeps the ml estimate at least as often as a looser one."""
    sig = ride("B", 40.0, 60.0, seed=306)
    gd = {k: np.array([r.gd_n0 for r in classify_log(sig, variant=v, **kw)])
          for k, v, kw in (("ml", "ml", {}), ("test", "robust", {}), ("always", "robust", {"noise_level": 0.0}),
                           ("loose", "robust", {"noise_level": 0.2}))}
    fin = np.isfinite(gd["ml"])
    same = {k: np.mean(gd[k][fin] == gd["ml"][fin]) for k in ("test", "always", "loose")}
    assert same["test"] >= 0.8 and same["always"] <= 0.1, same
    assert same["loose"] <= same["test"], same
    rng = np.random.default_rng(307)
    noisy = dict(sig)
    for ch in ("defl_front", "defl_rear"):
        noisy[ch] = sig[ch] + rng.normal(0.0, 3e-4, sig[ch].size)
    a = np.array([r.gd_n0 for r in classify_log(noisy, variant="robust")])
    b = np.array([r.gd_n0 for r in classify_log(noisy, variant="ml")])
    assert np.mean(a[fin] < b[fin]) >= 0.75  # the floor takes the noise (measured: 85 % of 60 buffers)


@pytest.mark.parametrize("bad", [-0.1, 1.0, True, "0.01"])
def test_noise_level_must_be_a_level(bad):
    with pytest.raises(ValueError, match="noise_level"):
        ProfileParams(variant="robust", noise_level=bad)


# --- tyre enveloping (contact_length) -------------------------------------------------


def test_tyre_contact_length_closed_form():
    """L = 2 sqrt(2 R d - d^2), d = W / k_T, by hand for Table 2: W_f = (283 * 0.7 / 1.5
    + 26) 9.80665 N, W_r = (283 * 0.8 / 1.5 + 32) 9.80665 N, k_T = 170 kN/m."""
    from roadclass.estimators.profile import tyre_contact_length
    from roadclass.models.vehicle import VehicleParams
    g = 9.80665
    d_f, d_r = (283 * 0.7 / 1.5 + 26) * g / 170000, (283 * 0.8 / 1.5 + 32) * g / 170000
    want = np.sqrt(2 * 0.325 * d_f - d_f**2) + np.sqrt(2 * 0.318 * d_r - d_r**2)
    assert tyre_contact_length(VehicleParams()) == pytest.approx(want, rel=1e-12)


def enveloped_ride(road_class, speed, duration, seed, length):
    """A linear-model ride on a road averaged over ``length`` [m] (a box filter: the
    fixed-footprint tyre), so the road the wheels see has the PSD |sinc(n L)|^2 G_d(n)."""
    from roadclass.models.road import RoadProfile
    prof = generate_profile(road_class, speed * duration + 30.0, dx=0.01, seed=seed)
    m = int(round(length / prof.dx))
    z = np.convolve(prof.z, np.ones(m) / m, mode="same")
    env = RoadProfile(prof.x, z, prof.dx, prof.class_index)
    return simulate(MODEL, env, constant_speed(speed, duration)).signals()


@pytest.mark.parametrize("variant", ["ml", "robust"])
def test_contact_filter_removes_enveloping_bias(variant):
    """On a class-F road enveloped over L = 0.15 m at 5 m/s (bins up to n = 8 cycles/m,
    far beyond the filter's -3 dB point 2.9 cycles/m), point contact reads the road
    smoother; with ``contact_length`` = L the median G_d(n0) is back on the truth
    (within 0.1 decade; a class is 0.6 wide).  (The paper variant's band average is
    hardly biased here: measured -0.02 decade without, +0.06 with the filter.)"""
    L = 0.15
    sig = enveloped_ride("F", 5.0, 100.0, 306, L)
    truth = np.log10(iso8608.gd_n0("F"))
    err = {}
    for cl in (0.0, L):
        res = [r for r in classify_log(sig, variant=variant, contact_length=cl) if r.road_class]
        err[cl] = np.median(np.log10([r.gd_n0 for r in res])) - truth
    assert err[0.0] < -0.15, err  # the bias the option removes
    assert abs(err[L]) < 0.1, err


def test_contact_cut_drops_bins_beyond_the_filter():
    """With contact_length L, only bins with n L <= contact_cut enter: at 5 m/s and
    L = 0.15 m, contact_cut = 0.44 leaves f <= 0.44 * 5 / 0.15 = 14.7 Hz, i.e. 14 bins
    of 1 Hz, each sensor; the band values above n = 2.93 cycles/m are empty."""
    sig = enveloped_ride("F", 5.0, 10.0, 307, 0.15)
    r = classify_log(sig, variant="ml", contact_length=0.15)[3]
    lo, hi = iso8608.octave_edges()
    assert all(np.isnan(r.band_psd[i]) for i in range(10) if lo[i] > 0.44 / 0.15)
    r0 = classify_log(sig, variant="ml")[3]
    assert sum(np.isfinite(r0.band_psd)) > sum(np.isfinite(r.band_psd))


# --- validity checks -------------------------------------------------------------------

SAG_FRONT = 283.0 * 9.80665 * 0.7 / 1.5 / 17000.0  # Table 2: m_s g b / p / k_ft = 0.0762 m


def synthetic_log(n_buf=6, seed=310):
    """Six 1 s buffers at 10 m/s: small random deflections (1 mm RMS), a smooth IMU."""
    rng = np.random.default_rng(seed)
    n = 100 * n_buf
    t = np.arange(n) / 100.0
    return {"time": t, "speed": np.full(n, 10.0), "defl_front": 1e-3 * rng.standard_normal(n),
            "defl_rear": 1e-3 * rng.standard_normal(n), "acc_body": 0.5 * rng.standard_normal(n),
            "pitch_rate": 0.05 * rng.standard_normal(n)}


def reasons(log, **kw):
    return [r.reason for r in classify_log(log, variant="ml", **kw)]


def test_clean_buffers_pass_every_check():
    log = synthetic_log()
    assert set(reasons(log, validity=VALIDITY_CHECKS)[:6]) <= {None, "too few bands"}
    assert set(reasons(log, validity=VALIDITY_CHECKS, sensors=("acc_body", "pitch_rate"))[:6]) <= {None, "too few bands"}


def test_lift_off_from_deflection_about_equilibrium():
    """Extension about the static equilibrium beyond sag - margin = 0.0762 - 0.01 m: the
    spring is at top-out (unloaded), the wheel about to leave the road."""
    log = synthetic_log()
    t = log["time"][100:200]
    log["defl_front"][100:200] = 0.070 * np.sin(2 * np.pi * 2 * t)  # > 0.0662: top-out
    log["defl_front"][300:400] = 0.060 * np.sin(2 * np.pi * 2 * t)  # < 0.0662: fine
    why = reasons(log, validity=("lift_off",))
    assert why[1] == "lift-off" and why[3] != "lift-off" and why[0] != "lift-off"
    assert reasons(log)[1] != "lift-off"  # off by default


def test_lift_off_and_travel_limit_from_absolute_travel():
    """Absolute travel (compression from full extension): <= 10 mm is top-out, >= full
    travel - 10 mm = 0.18 m (front) is the end of travel."""
    log = synthetic_log()
    t = log["time"][:100]
    for ch in ("defl_front", "defl_rear"):
        log[ch] = log[ch] + 0.08
    log["defl_front"][100:200] = 0.08 + 0.075 * np.sin(2 * np.pi * 2 * t)  # min 0.005
    log["defl_front"][300:400] = 0.10 + 0.085 * np.sin(2 * np.pi * 2 * t)  # max 0.185
    log["defl_rear"][400:500] = 0.10 + 0.085 * np.sin(2 * np.pi * 2 * t)  # max 0.185 < 0.19 (rear 0.20 m)
    why = reasons(log, validity=("lift_off", "travel"), absolute_travel=True)
    assert why[1] == "lift-off" and why[3] == "travel limit"
    assert why[0] is None and why[2] is None and why[4] is None


def test_lift_off_from_imu_free_fall():
    """Body vertical acceleration below -(1 - 0.1) g about the mean: free fall."""
    log = synthetic_log()
    log["acc_body"][150:153] -= 9.0  # -9 m/s^2 < -8.83 m/s^2
    log["acc_body"][350:353] -= 8.0
    why = reasons(log, validity=("lift_off",), sensors=("acc_body", "pitch_rate"))
    assert why[1] == "lift-off" and why[3] != "lift-off"


def test_clipping_speed_change_and_impulsive():
    log = synthetic_log()
    x = log["defl_front"]
    x[100:200] = np.clip(x[100:200], None, np.sort(x[100:200])[-8])  # 8 samples clipped ... not a run
    t = log["time"][:100]
    x[200:300] = np.clip(0.01 * np.sin(2 * np.pi * 1.0 * t), -0.008, 0.008)  # flat tops of 10 samples
    log["speed"][300:400] = np.linspace(6.0, 14.0, 100)  # |14 - 6| / 10 = 0.8 > 0.5
    log["speed"][400:500] = np.linspace(8.0, 12.0, 100)  # 0.4
    x[550] = 0.01  # a 10-sigma spike: sample kurtosis ~ (3 * 99 + 1e4) / 2^2 / 100 ~ 26 > 6
    why = reasons(log, validity=("clipping", "speed_change", "impulsive"))
    assert why[1] is None and why[2] == "clipped" and why[3] == "speed change"
    assert why[4] is None and why[5] == "impulsive" and why[0] is None


def test_validity_keeps_the_distance():
    log = synthetic_log()
    log["speed"][300:400] = np.linspace(6.0, 14.0, 100)
    est = ProfileEstimator(variant="ml", validity=("speed_change",))
    est.update(log)
    est.finish()
    d = est.class_distance()
    assert d["total"] == pytest.approx(6 * 10.0 - 0.0, rel=1e-9)
    assert d["unclassified"] == pytest.approx(np.mean(np.linspace(6.0, 14.0, 100)) * 1.0)


def test_validity_options_are_checked():
    with pytest.raises(ValueError, match="validity"):
        ProfileParams(validity=("potholes",))
    with pytest.raises(ValueError, match="kurtosis_max"):
        ProfileParams(kurtosis_max=0.0)
    with pytest.raises(ValueError, match="clip_run"):
        ProfileParams(clip_run=1)
    with pytest.raises(ValueError, match="contact_length"):
        ProfileParams(contact_length=-0.1)


# --- narrow spectral lines (line_mask) ---------------------------------------------------


def imu_ride_with_line(seed, amplitude):
    sig = ride("D", 15.0, 60.0, seed=seed)
    t = sig["time"]
    out = dict(sig)
    out["acc_body"] = sig["acc_body"] + amplitude * np.sin(2 * np.pi * 35.2 * t + 0.3)  # a firing line
    return out


def test_line_mask_removes_a_firing_line():
    """A 35.2 Hz sinusoid of 3 m/s^2 (its power 4.5 m^2/s^4 in one or two bins, orders
    above the road's response there) on the body acceleration: the plain ML reads it as
    road (rougher); with the line left out the class of the road is back."""
    sig = imu_ride_with_line(311, 3.0)
    imu = ("acc_body", "pitch_rate")
    acc = {m: np.mean([r.road_class == "D" for r in classify_log(sig, variant="ml", sensors=imu, line_mask=m)
                       if r.road_class]) for m in (False, True)}
    assert acc[False] < 0.5, acc
    assert acc[True] >= 0.95, acc


def test_line_mask_leaves_a_clean_ride_alone():
    """Without a line a road bin seldom exceeds 40 times its neighbours' median (an ISO
    road alone: ~exp(-40 ln 2) per bin; the IMU's deep wheelbase-filter notches and the
    sensor's anti-alias filter, which the model does not hold, add a few): most
    buffers are unchanged and the classes stay."""
    sig = ride("D", 15.0, 60.0, seed=312)
    imu = ("acc_body", "pitch_rate")
    a = classify_log(sig, variant="ml", sensors=imu)
    b = classify_log(sig, variant="ml", sensors=imu, line_mask=True)
    same = np.mean([x.gd_n0 == y.gd_n0 for x, y in zip(a[:-1], b[:-1])])
    assert same >= 0.8, same  # measured 0.88
    assert np.mean([x.road_class == y.road_class for x, y in zip(a, b)]) >= 0.98


def test_hold_options_build_valid_params():
    from roadclass.estimators.profile import hold_options, tyre_contact_length
    from roadclass.models.vehicle import VehicleParams
    o = hold_options(VehicleParams(), absolute_travel=True)
    cfg = ProfileParams(variant="ml", **o)
    assert cfg.contact_length == tyre_contact_length(VehicleParams()) and cfg.absolute_travel and cfg.line_mask
    assert cfg.validity == VALIDITY_CHECKS


# --- lower bounds of rejected buffers ------------------------------------------------------

def test_a_rejected_buffer_keeps_its_estimate_as_a_lower_bound():
    """The lift-off buffer stays unclassified with its reason; its ``at_least`` is the
    class the deflections give with the check off; the other buffers carry none."""
    log = synthetic_log()
    t = log["time"][100:200]
    log["defl_front"][100:200] = 0.070 * np.sin(2 * np.pi * 2 * t)  # top-out (see above)
    res = classify_log(log, variant="ml", validity=("lift_off",))
    free = classify_log(log, variant="ml")
    assert res[1].road_class is None and res[1].reason == "lift-off"
    assert res[1].at_least is not None and res[1].at_least == free[1].road_class
    assert all(r.at_least is None for i, r in enumerate(res) if i != 1)
    bd = res.bound_distance()
    assert bd[res[1].at_least] == pytest.approx(res[1].distance) and sum(bd.values()) == pytest.approx(10.0)
    off = classify_log(log, variant="ml", validity=("lift_off",), bounds=False)
    assert off[1].at_least is None and sum(off.bound_distance().values()) == 0.0
    assert res.to_dict()["buffers"][1]["at_least"] == res[1].at_least


def test_no_bound_from_the_imu_nor_from_a_speed_change():
    """Impacts on the stops add power to an IMU, so it gives no bound; a speed change
    does not make the road read smoother, so it is no bound check."""
    log = synthetic_log()
    log["acc_body"][150:153] -= 9.0
    log["speed"][300:400] = np.linspace(6.0, 14.0, 100)
    imu = classify_log(log, variant="ml", validity=("lift_off",), sensors=("acc_body", "pitch_rate"))
    assert imu[1].reason == "lift-off" and imu[1].at_least is None
    sc = classify_log(log, variant="ml", validity=("speed_change",))
    assert sc[3].reason == "speed change" and sc[3].at_least is None


# --- fitted contact length ----------------------------------------------------------------

@pytest.mark.parametrize("L", [0.0, 0.15])
def test_fit_contact_length_recovers_the_box_filter(L):
    """Rides over a road averaged over L (the box filter of ``enveloped_ride``, its PSD
    |sinc(n L)|^2 G_d(n) by construction) at 5 and 10 m/s: the fit lands within 0.02 m
    of L and its interval holds L."""
    from roadclass.estimators.profile import fit_contact_length
    logs = [enveloped_ride("E", v, 60.0, 320 + k, L) if L else
            simulate(MODEL, generate_profile("E", v * 60.0 + 30.0, dx=0.01, seed=320 + k),
                     constant_speed(v, 60.0)).signals() for k, v in enumerate((5.0, 10.0))]
    fit = fit_contact_length(logs, ProfileParams(variant="ml"), MODEL)
    assert abs(fit.contact_length - L) <= 0.02, fit
    assert fit.interval[0] - 1e-9 <= L <= fit.interval[1] + 1e-9 or abs(fit.contact_length - L) < 0.01, fit
    assert fit.n_buffers >= 100 and not fit.at_edge and min(fit.nll) == 0.0


def test_fit_contact_length_refuses_what_it_cannot_fit(log_c15):
    from roadclass.estimators.profile import fit_contact_length
    with pytest.raises(ValueError, match="corrected variant"):
        fit_contact_length(log_c15, ProfileParams(variant="paper"))
    with pytest.raises(ValueError, match="grid"):
        fit_contact_length(log_c15, ProfileParams(variant="ml"), grid=[0.1, 0.0, 0.2])
    slow = {k: (np.full_like(v, 1.0) if k == "speed" else v) for k, v in log_c15.items()}
    with pytest.raises(ValueError, match="no buffer"):
        fit_contact_length(slow, ProfileParams(variant="ml"))
    with pytest.raises(ValueError, match="missing channel"):
        fit_contact_length({"time": log_c15["time"], "speed": log_c15["speed"]}, ProfileParams(variant="ml"))


def test_auto_travel_tells_absolute_travel_from_deflection():
    """``absolute_travel="auto"`` gives the checks' reasons of the right convention on
    both logs: absolute travel (riding about 80 mm, above half the sag) and the
    deflection about the equilibrium (about 0)."""
    rel = synthetic_log()
    t = rel["time"][100:200]
    rel["defl_front"][100:200] = 0.070 * np.sin(2 * np.pi * 2 * t)
    ab = synthetic_log()
    for ch in ("defl_front", "defl_rear"):
        ab[ch] = ab[ch] + 0.08
    ab["defl_front"][100:200] = 0.08 + 0.075 * np.sin(2 * np.pi * 2 * t)
    ab["defl_front"][300:400] = 0.10 + 0.085 * np.sin(2 * np.pi * 2 * t)
    checks = ("lift_off", "travel")
    assert reasons(rel, validity=checks, absolute_travel="auto") == reasons(rel, validity=checks)
    assert reasons(ab, validity=checks, absolute_travel="auto") == reasons(ab, validity=checks, absolute_travel=True)
    assert reasons(ab, validity=checks, absolute_travel=True) != reasons(ab, validity=checks)
    with pytest.raises(ValueError, match="absolute_travel"):
        ProfileParams(absolute_travel="yes")


# --- the travel sensors' low-pass (sensor_cutoff_hz) and the share at a limit -----------

def filtered_ride(road_class, speed, duration, seed, cutoff_hz):
    """A linear-model ride whose deflection channels pass a causal 2nd-order digital
    Butterworth low-pass at ``cutoff_hz`` (scipy, at the log's 100 Hz), as a
    potentiometer's input stage would filter them."""
    from scipy import signal
    sig = simulate(MODEL, generate_profile(road_class, speed * duration + 30.0, dx=0.01, seed=seed),
                   constant_speed(speed, duration)).signals()
    sos = signal.butter(2, cutoff_hz, fs=100.0, output="sos")
    for ch in ("defl_front", "defl_rear"):
        sig[ch] = signal.sosfilt(sos, sig[ch])
    return sig


def test_sensor_filter_h2_closed_form():
    from roadclass.estimators.profile import sensor_filter_h2
    f = np.array([0.0, 10.0, 30.0, 60.0])
    assert np.array_equal(sensor_filter_h2(f, 0.0), np.ones(4))
    assert sensor_filter_h2(f, 30.0) == pytest.approx([1.0, 1 / (1 + (1 / 3) ** 4), 0.5, 1 / 17], rel=1e-12)


def test_sensor_cutoff_removes_the_filter_bias():
    """Class B at 30 m/s through a 20 Hz filter: without the filter in the model the
    road reads smoother (the 20-40 Hz bins lose power); with ``sensor_cutoff_hz`` = 20
    the median G_d(n0) is back on the unfiltered ride's (within 0.05 decade)."""
    sig = filtered_ride("B", 30.0, 60.0, 330, 20.0)
    clean = simulate(MODEL, generate_profile("B", 30.0 * 60.0 + 30.0, dx=0.01, seed=330),
                     constant_speed(30.0, 60.0)).signals()

    def med(log, **kw):
        return np.median(np.log10([r.gd_n0 for r in classify_log(log, variant="ml", **kw) if r.road_class]))

    ref = med(clean)
    assert med(sig) - ref < -0.1
    assert abs(med(sig, sensor_cutoff_hz=20.0) - ref) < 0.05


def test_sensor_cutoff_leaves_out_bins_above_it_for_the_deflections_only():
    """f_c = 25 Hz: the deflection sensor keeps its bins up to sensor_cut f_c (27.5 Hz
    by default, exactly f_c with sensor_cut = 1), the IMU every bin to f_max."""
    core = _Core(ProfileParams(variant="ml", sensors=("defl_front", "acc_body"), sensor_cutoff_hz=25.0), MODEL)
    assert core.f_usable[0][(core.f >= 1.0) & (core.f <= 27.5)].all() and not core.f_usable[0][core.f > 27.5].any()
    assert core.f_usable[1][(core.f > 25.0) & (core.f <= 40.0)].all()
    assert np.array_equal(core.sensor_h2[1], np.ones(core.f.size))
    at_fc = _Core(ProfileParams(variant="ml", sensors=("defl_front",), sensor_cutoff_hz=25.0, sensor_cut=1.0), MODEL)
    assert at_fc.f_usable[0][core.f == 25.0].all() and not at_fc.f_usable[0][core.f > 25.0].any()


def test_fit_recovers_the_sensor_cutoff():
    """Point-contact rides at 5, 10 and 20 m/s through a 20 Hz filter: the joint fit
    finds the cutoff within a quarter octave and no contact patch (<= 0.03 m); with the
    cutoff given it fits the contact length alone."""
    from roadclass.estimators.profile import fit_contact_length
    logs = [filtered_ride("E", v, 60.0, 340 + k, 20.0) for k, v in enumerate((5.0, 10.0, 20.0))]
    fit = fit_contact_length(logs, ProfileParams(variant="ml"), MODEL)
    assert 20.0 * 2 ** -0.25 <= fit.sensor_cutoff_hz <= 20.0 * 2 ** 0.25, fit
    assert fit.contact_length <= 0.03 and min(fit.cutoff_nll) == 0.0
    given = fit_contact_length(logs, ProfileParams(variant="ml"), MODEL, cutoffs=(20.0,))
    assert given.sensor_cutoff_hz == 20.0 and given.contact_length <= 0.03


def test_limit_share_lets_a_brief_touch_pass():
    """Top-out for 5 of 100 samples: rejected by the strict check (limit_share 0),
    classified with 0.1; top-out for 20 samples: rejected by both."""
    log = synthetic_log()
    log["defl_front"][150:155] = SAG_FRONT  # at full extension (relative travel: the sag)
    log["defl_front"][350:370] = SAG_FRONT
    strict = reasons(log, validity=("lift_off",))
    share = reasons(log, validity=("lift_off",), limit_share=0.1)
    assert strict[1] == "lift-off" and share[1] is None
    assert strict[3] == share[3] == "lift-off"


@pytest.mark.parametrize("bad", [{"limit_share": 1.0}, {"limit_share": -0.1}, {"sensor_cutoff_hz": -1.0},
                                 {"sensor_cutoff_hz": float("nan")}])
def test_limit_share_and_cutoff_are_validated(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        ProfileParams(**bad)


# ------------------------------------------------------------------- unilateral tyre
def test_tyre_gains_equal_the_integral_written_out():
    """N = Phi(delta_s / sigma_delta): sigma_delta^2 = G_d int |delta(v n)|^2 (n / n0)^-2
    sinc^2(n L) dn over the ISO band, here on a fine linear grid with the model's own
    frequency response (not the core's log-grid trapezoid and per-axle solve)."""
    from scipy.special import ndtr
    from roadclass.models.constants import G_N
    L = 0.1
    core = _Core(ProfileParams(variant="ml", unilateral_tyre=True, contact_length=L), MODEL)
    vp = MODEL.params
    static = np.array([(vp.m_s * vp.b / vp.p + vp.m_ft) * G_N, (vp.m_s * (vp.p - vp.b) / vp.p + vp.m_rr) * G_N]) / vp.k_T
    v, gd = np.array([5.0, 12.0, 30.0]), np.array([2e-3, 3e-4, 8e-6])
    got = core.equivalent_terms(v, gd, core.no_terms(3))[:, :2]
    n = np.linspace(iso8608.BAND_MIN, iso8608.BAND_MAX, 40001)
    for i in range(3):
        H = MODEL.frequency_response(v[i] * n, v[i])
        zf, zr = H[4], H[5]
        d = np.stack([1.0 - zf, np.exp(-2j * np.pi * n * vp.p) - zr])
        g = gd[i] * (n / iso8608.N0) ** -2.0 * np.sinc(n * L) ** 2
        var = np.trapezoid(np.abs(d) ** 2 * g[None, :], n, axis=1)
        np.testing.assert_allclose(got[i], np.clip(ndtr(static / np.sqrt(var)), 0.05, 1.0), rtol=2e-3)
    assert np.all(np.diff(got[:, 0]) > 0)  # rougher (here: slower, rougher) roads unload the tyre more
    assert np.array_equal(core.equivalent_terms(v, np.array([np.nan, 0.0, -1.0]), core.no_terms(3)), core.no_terms(3))


def test_unilateral_tyre_only_acts_where_the_tyre_would_pull():
    """In the linear world (the tyre pulls) a smooth fast road leaves the tyre loaded:
    the unilateral estimate equals the linear one; on a rough slow road the equivalent
    tyre is softer, the expected response smaller, the estimate rougher."""
    smooth, rough = ride("B", 30.0, 30.0, seed=331), ride("F", 7.0, 30.0, seed=332)
    for sig, same in ((smooth, True), (rough, False)):
        a = classify_log(sig, variant="ml")
        b = classify_log(sig, variant="ml", unilateral_tyre=True)
        ga, gb = a.columns["gd_n0"][:-1], b.columns["gd_n0"][:-1]  # the last, incomplete buffer has none
        if same:
            np.testing.assert_allclose(gb, ga, rtol=1e-3)  # gains of 0.9999: Phi far out
        else:
            assert np.all(gb > ga) and np.median(gb / ga) > 1.5, np.median(gb / ga)


def test_unilateral_tyre_holds_in_the_twin_with_lift_off():
    """The reality twin with unilateral tyres only (lift-off), an F road at 7.4 m/s
    (the wheels off the road ~55 % of the time): the linear tyre reads the road about
    a class smoother, the unilateral one within half a class, and a contact fit on the
    ride picks the unilateral tyre (a ride in the linear world: the linear one)."""
    from roadclass.estimators.profile import fit_contact_length
    from roadclass.models.road import build_track
    from roadclass.models.twin.params import TwinParams
    from roadclass.models.twin.simulate import simulate_twin
    v = 7.4
    road = build_track([("F", v * 60.0 + 30.0)], seed=333)
    twin = simulate_twin(None, road, constant_speed(v, 60.0), TwinParams.with_effects("lift_off"), seed=0)
    sig = twin.signals()
    assert 1.0 - np.mean(twin.truth["contact_front"]) > 0.3  # the wheel is in the air a lot
    true = iso8608.gd_n0("F")
    bias = {u: np.nanmean(np.log2(classify_log(sig, variant="ml", unilateral_tyre=u).columns["gd_n0"] / true))
            for u in (False, True)}
    assert bias[False] < -0.5 and abs(bias[True]) < 0.5, bias
    fit = fit_contact_length(sig, ProfileParams(variant="ml"), MODEL, cutoffs=(0.0,), tyre=True)
    assert fit.unilateral_tyre and fit.tyre_nll < 0, fit
    lin = fit_contact_length(ride("F", 7.4, 60.0, seed=334), ProfileParams(variant="ml"), MODEL, cutoffs=(0.0,),
                             tyre=True)
    assert not lin.unilateral_tyre and lin.tyre_nll > 0, lin


# ------------------------------------------------------------------- seal friction
def test_friction_damping_equals_the_integral_written_out():
    """c = sqrt(2 / pi) F_c / sigma_v: sigma_v^2 = G_d int |2 pi v n s(v n)|^2 (n / n0)^-2 dn
    over the ISO band, s the suspension deflection of the model with the current extra
    damping (here given, 250 / 120 N s/m), on a fine linear grid with that model's own
    frequency response."""
    import dataclasses
    core = _Core(ProfileParams(variant="ml", friction_front=40.0, friction_rear=20.0), MODEL)
    v, gd = np.array([6.0, 15.0, 40.0]), np.array([1e-3, 1e-4, 2e-6])
    terms = np.tile([1.0, 1.0, 250.0, 120.0], (3, 1))
    got = core.equivalent_terms(v, gd, terms)
    np.testing.assert_array_equal(got[:, :2], 1.0)  # no unilateral tyre: the tyre gains stay 1
    more = FullVehicleModel(dataclasses.replace(MODEL.params, c_ft=MODEL.params.c_ft + 250.0,
                                                c_rr=MODEL.params.c_rr + 120.0))
    n = np.linspace(iso8608.BAND_MIN, iso8608.BAND_MAX, 40001)
    for i in range(3):
        H = more.frequency_response(v[i] * n, v[i])
        rate2 = np.abs(2j * np.pi * v[i] * n * H[:2]) ** 2
        var = np.trapezoid(rate2 * gd[i] * (n / iso8608.N0) ** -2.0, n, axis=1)
        np.testing.assert_allclose(got[i, 2:], np.sqrt(2 / np.pi) * np.array([40.0, 20.0]) / np.sqrt(var), rtol=2e-3)
    assert np.all(np.diff(got[:, 2]) > 0)  # smoother roads (here: faster, smoother): less motion, more damping


def test_friction_holds_in_the_twin_with_seal_friction():
    """The reality twin with seal friction only (40 N front, 20 N rear), a B road at
    25 m/s, the IMU: the model without friction reads the road rougher by more than
    0.4 in log2 G_d (a class is 2; the stuck fork passes more of the road to the body),
    the friction given to the estimator takes at least 0.2 of it away; a friction fit on the ride finds the
    twin's force within the grid's neighbours and one on a linear-world ride none."""
    from roadclass.estimators.profile import fit_contact_length
    from roadclass.models.road import build_track
    from roadclass.models.twin.params import TwinParams
    from roadclass.models.twin.simulate import simulate_twin
    v = 25.0
    road = build_track([("B", v * 60.0 + 30.0)], seed=335)
    sig = simulate_twin(None, road, constant_speed(v, 60.0), TwinParams.with_effects("friction"), seed=0).signals()
    true = iso8608.gd_n0("B")
    bias = {F: np.nanmean(np.log2(classify_log(sig, variant="ml", sensors=("acc_body", "pitch_rate"), friction_front=F,
                                               friction_rear=F / 2).columns["gd_n0"] / true)) for F in (0.0, 40.0)}
    assert bias[0.0] > 0.4 and bias[40.0] < bias[0.0] - 0.2, bias
    kw = dict(grid=(0.0, 0.05, 0.1), cutoffs=(0.0,), friction=(0.0, 20.0, 40.0, 80.0))
    short = {k: a[:3000] for k, a in sig.items()}
    fit = fit_contact_length(short, ProfileParams(variant="ml"), MODEL, **kw)
    assert 20.0 < fit.friction_front < 80.0 and fit.friction_rear == fit.friction_front / 2, fit
    lin = fit_contact_length(ride("B", v, 30.0, seed=336), ProfileParams(variant="ml"), MODEL, **kw)
    assert lin.friction_front == 0.0 and lin.friction_nll[0] == 0.0 and min(lin.friction_nll[1:]) > 0, lin
    with pytest.raises(ValueError, match="friction"):
        fit_contact_length(short, ProfileParams(variant="ml"), MODEL, **{**kw, "friction": (20.0, 10.0)})


@pytest.mark.parametrize("bad", [{"friction_front": -1.0}, {"friction_rear": float("nan")}, {"friction_front": True},
                                 {"friction_rear": 5000.0}, {"friction_front": "40"}])
def test_friction_options_are_checked(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        ProfileParams(variant="ml", **bad)


@pytest.mark.parametrize("bad", [{"unilateral_tyre": 1}, {"tyre_iterations": 0}, {"tyre_iterations": True},
                                 {"tyre_iterations": 2.0}])
def test_unilateral_tyre_options_are_checked(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        ProfileParams(variant="ml", **bad)
