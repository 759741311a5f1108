"""The sensor's clock behind jittered time stamps (scenarios/sources/clock.py).

Expected values come from the construction of the stamps: a regular clock of 10 ms
plus a constant latency and Gaussian jitter, some frames dropped; the sampling instants
are known exactly, so the error of the stamps before and after is measured against
them.  The end point of a straight-line fit through W points has the variance
4 sigma^2 / W (for large W), so 64 samples leave a quarter of the jitter.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadclass.scenarios.sources import read_log, write_csv
from roadclass.scenarios.sources.clock import ClockRegulariser

DT = 0.01


def jittered(n=6000, jitter=0.0005, drop=0.01, seed=1):
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    keep = rng.random(n) > drop
    keep[:40] = True
    true = k * DT
    stamps = true + 0.002 + np.clip(rng.normal(0.0, jitter, n), -0.004, 0.004)
    return true[keep], stamps[keep]


def test_regularised_stamps_are_four_times_closer_to_the_clock():
    true, stamps = jittered()
    clock = ClockRegulariser(DT, 0.1)
    out = clock.push(stamps)
    err_raw = np.std((stamps - true - 0.002)[100:])
    err = np.std((out - true - 0.002)[100:])
    assert err_raw == pytest.approx(0.0005, rel=0.05)
    assert err < err_raw / 3  # theory: 1/4 of it for a 64-sample fit
    assert np.all(np.diff(out) > 0) and clock.n_moved == out.size - 32  # the first 32 start the fit
    np.testing.assert_array_equal(out[:32], stamps[:32])
    assert abs(clock.origin - 0.002) < 0.0003  # the tick at the first sample: its true instant + latency


@settings(max_examples=20, deadline=None)
@given(cuts=st.lists(st.integers(1, 3999), min_size=1, max_size=10))
def test_chunking_does_not_change_the_stamps(cuts):
    _, stamps = jittered(n=4000, seed=2)
    whole = ClockRegulariser(DT, 0.1).push(stamps)
    clock = ClockRegulariser(DT, 0.1)
    edges = [0] + sorted(set(cuts)) + [stamps.size]
    parts = [clock.push(stamps[a:b]) for a, b in zip(edges[:-1], edges[1:])]
    assert np.array_equal(np.concatenate(parts), whole)


def test_decide_takes_jittered_clocks_only():
    _, stamps = jittered(n=64)
    assert ClockRegulariser.decide(stamps, DT)
    assert not ClockRegulariser.decide(np.arange(64) * DT, DT)  # exact: nothing to do
    rng = np.random.default_rng(3)
    assert not ClockRegulariser.decide(np.cumsum(rng.uniform(0.002, 0.018, 64)), DT)  # no regular clock


def test_a_gap_starts_a_new_fit():
    _, stamps = jittered(n=400, drop=0.0, seed=4)
    stamps[200:] += 5.0  # 5 s without frames (longer than the gap threshold)
    clock = ClockRegulariser(DT, 0.1)
    out = clock.push(stamps)
    np.testing.assert_array_equal(out[200:207], stamps[200:207])  # too few samples of the new fit yet
    assert not np.array_equal(out[210:], stamps[210:])


def write(tmp_path, t, x):
    p = tmp_path / "log.csv"
    write_csv(p, {"time": t, "speed": np.full(t.size, 10.0), "defl_front": x})
    return p


def test_read_log_recovers_a_30_hz_sine_from_jittered_frames(tmp_path):
    """The reader with and without the clock: the error of a 30 Hz sine on the time
    base (against its value at the true sampling instant + latency) falls, and the
    sine's amplitude, which interpolation at random fractions damps, comes back."""
    true, stamps = jittered(n=20000, drop=0.0, seed=5)
    p = write(tmp_path, stamps, np.sin(2 * np.pi * 30.0 * true))
    out = {}
    for reg in (True, False):
        sig = read_log(p, regularise_clock=reg)
        phase = 2 * np.pi * 30.0 * (sig["time"] - 0.002)
        y = sig["defl_front"]
        out[reg] = (np.sqrt(np.mean((y - np.sin(phase)) ** 2)), 2 * np.mean(y * np.sin(phase)))
    assert out[True][0] < 0.5 * out[False][0], out
    assert out[True][1] > 0.975 and out[False][1] < 0.96, out  # measured 0.981 and 0.951


def test_exact_stamps_are_read_bit_for_bit(tmp_path):
    t = np.arange(3000) * DT
    p = write(tmp_path, t, np.sin(2 * np.pi * 7.0 * t))
    a, b = read_log(p), read_log(p, regularise_clock=False)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_regularise_clock_is_validated():
    from roadclass.scenarios.sources.options import ReadOptions
    with pytest.raises(ValueError, match="regularise_clock"):
        ReadOptions(regularise_clock="yes")
