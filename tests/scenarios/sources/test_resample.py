"""Resampling (scenarios/sources/resample.py): common time base, chunks, anti-alias, hold, gaps, angles.

Expected values come from the definitions of the units (1 km/h = 1/3.6 m/s, 1 mph =
0.44704 m/s, g_n = 9.80665 m/s^2), from closed forms (linear interpolation reproduces a
ramp exactly; an ideal low-pass passes a 10 Hz sine and removes a 70 Hz one at 100 Hz
sampling) and from the construction of the test files (which rows were dropped).
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadclass.scenarios.sources import csv as csv_format
from roadclass.scenarios.sources import (
    iter_log,
    read_log,
    write_csv,
)

from .logfiles import FS, csv_file, gather, mixed_log_file, problem, ramp_log


def test_chunks_contiguous_and_equal_to_read_log(tmp_path):
    p = ramp_log(tmp_path, n=1234)
    chunks = list(iter_log(p, chunk_s=1.7))
    assert [c["time"].size for c in chunks] == [170] * 7 + [44]
    t = np.concatenate([c["time"] for c in chunks])
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(np.diff(t), 1 / FS, rtol=1e-9)
    whole = read_log(p)
    assert list(whole) == ["time", "speed", "defl_front"]
    for k in whole:
        np.testing.assert_array_equal(np.concatenate([c[k] for c in chunks]), whole[k])
    np.testing.assert_allclose(whole["speed"], 10 + 0.5 * whole["time"], rtol=1e-12)


@pytest.fixture(scope="module")
def mixed_log(tmp_path_factory):
    return mixed_log_file(tmp_path_factory.mktemp("mixed") / "mixed.csv")


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(chunk_s=st.floats(0.03, 15.0), block=st.sampled_from([200, 4096, 1 << 20]))
@pytest.mark.slow
def test_chunking_and_blocks_do_not_change_values(mixed_log, chunk_s, block, monkeypatch):
    monkeypatch.setattr(csv_format, "BLOCK_CHARS", block)
    ref = read_log(mixed_log, chunk_s=100.0)
    got = read_log(mixed_log, chunk_s=chunk_s)
    assert list(got) == list(ref)
    for k in ref:
        np.testing.assert_allclose(got[k], ref[k], rtol=0, atol=1e-15, equal_nan=True)


def test_multi_rate_csv_common_time_base(tmp_path):
    """speed at 10 Hz from 0 to 10 s, roll at 100 Hz from 0.5 s to 9 s (empty cells
    elsewhere): the time base runs from 0.5 s to 9 s and speed is the ramp."""
    t = np.round(np.arange(0, 10.001, 0.01), 2)
    lines = ["time [s],speed [km/h],roll [rad]"]
    for i, ti in enumerate(t):
        s = f"{36 + 3.6 * ti:.6f}" if i % 10 == 0 else ""
        r = f"{0.01 * ti:.6f}" if 0.5 <= ti <= 9.0 else ""
        lines.append(f"{ti:.2f},{s},{r}")
    r = iter_log(csv_file(tmp_path, "\n".join(lines) + "\n"))
    chunks = list(r)
    d = {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
    assert d["time"][0] == pytest.approx(0.5) and d["time"][-1] == pytest.approx(9.0)
    assert d["time"].size == 851
    np.testing.assert_allclose(d["speed"], 10 + d["time"], rtol=1e-9)
    np.testing.assert_allclose(d["roll"], 0.01 * d["time"], atol=1e-9)
    info = r.info
    assert info.channel("speed").rate_hz == pytest.approx(10.0)
    assert info.channel("roll").rate_hz == pytest.approx(100.0)
    assert info.channel("speed").resampling == "linear"
    assert info.start_time == pytest.approx(0.5) and info.duration_s == pytest.approx(8.5)
    assert info.channel("speed").n_nan == 0 and info.channel("roll").n_nan == 0


@pytest.mark.parametrize("fs_native", [500.0, 333.3, 1000.0])
def test_anti_alias_when_downsampling(tmp_path, fs_native):
    """A 10 Hz sine passes and a 70 Hz sine (it would fold to 30 Hz at 100 Hz) is
    removed: pass band to 40 Hz, >= 80 dB from 50 Hz (amplitude 1e-4)."""
    t = np.arange(0, 10, 1 / fs_native)
    x10 = np.sin(2 * np.pi * 10 * t + 0.4)
    x70 = np.sin(2 * np.pi * 70 * t + 1.1)
    p = tmp_path / "fast.csv"
    write_csv(p, {"time": t, "defl_front": x10 + x70, "defl_rear": x70}, precision=17)
    r = iter_log(p)
    d = {k: np.concatenate(v) for k, v in gather(r).items()}
    assert r.info.channel("defl_front").resampling == "anti-alias"
    tt = d["time"]
    inner = (tt > 0.3) & (tt < tt[-1] - 0.3)  # the kernel is 0.25 s each side
    np.testing.assert_allclose(d["defl_front"][inner], np.sin(2 * np.pi * 10 * tt[inner] + 0.4), atol=2e-4)
    assert np.max(np.abs(d["defl_rear"][inner])) < 2e-4
    assert np.all(np.isfinite(d["defl_front"]))


def test_channel_at_the_target_rate_is_not_filtered(tmp_path):
    t = np.arange(0, 2, 0.01)
    x = np.sin(2 * np.pi * 45 * t)  # would be attenuated by the anti-alias filter
    p = tmp_path / "a.csv"
    write_csv(p, {"time": t, "defl_front": x}, precision=17)
    r = iter_log(p)
    d = next(r)
    assert r.info.channel("defl_front").resampling == "linear"
    np.testing.assert_allclose(d["defl_front"], x, atol=1e-14)


def test_hold_channel(tmp_path):
    t = np.arange(0, 3.001, 0.01)
    lines = ["time [s],speed [m/s],Gear"]
    for ti in t:
        gear = f"{1 + int(round(ti * 100)) // 100}" if round(ti * 100) % 100 == 0 else ""
        lines.append(f"{ti:.2f},10,{gear}")
    p = csv_file(tmp_path, "\n".join(lines) + "\n")
    d = read_log(p, hold=("Gear",), max_gap_s=1.5)
    expect = 1 + np.floor(d["time"] + 1e-9)
    np.testing.assert_array_equal(d["Gear"], expect)
    lin = read_log(p, max_gap_s=1.5)
    np.testing.assert_allclose(lin["Gear"], 1 + lin["time"], atol=1e-9)


def test_short_gap_interpolated_long_gap_nan(tmp_path):
    """Rows 300-302 missing (0.04 s between samples): interpolated; rows 500-549
    missing (0.51 s): the 50 grid points in between are NaN, the rest is the ramp."""
    p = ramp_log(tmp_path, n=1000, drop=list(range(300, 303)) + list(range(500, 550)))
    r = iter_log(p, chunk_s=2.0)
    d = {k: np.concatenate(v) for k, v in gather(r).items()}
    k = np.round(d["time"] * FS).astype(int)
    np.testing.assert_array_equal(k, np.arange(1000))
    nan = np.isnan(d["speed"])
    np.testing.assert_array_equal(np.flatnonzero(nan), np.arange(500, 550))
    np.testing.assert_array_equal(np.isnan(d["defl_front"]), nan)
    np.testing.assert_allclose(d["speed"][~nan], 10 + 0.5 * d["time"][~nan], rtol=1e-12)
    info = r.info
    assert problem(info, "gap_bridged", "speed").count == 3
    gap = problem(info, "gap_nan", "speed")
    assert gap.count == 50 and "1 stretch" in gap.message and "t = 5 s" in gap.message
    assert info.channel("speed").n_nan == 50


def test_gap_threshold_is_an_option(tmp_path):
    p = ramp_log(tmp_path, n=1000, drop=range(500, 550))
    d = read_log(p, max_gap_s=0.6)
    assert not np.isnan(d["speed"]).any()
    np.testing.assert_allclose(d["speed"], 10 + 0.5 * d["time"], rtol=1e-12)


def test_nan_cells_and_runs(tmp_path):
    """An isolated NaN is bridged; a run of 30 NaN (0.31 s between valid samples) is NaN;
    'nan' cells count as invalid samples."""
    t = np.arange(400) / FS
    speed = 10 + 0.5 * t
    speed[100] = np.nan
    speed[200:230] = np.nan
    text = "time,speed\n" + "".join(f"{a:.2f},{'nan' if np.isnan(b) else f'{b:.10g}'}\n" for a, b in zip(t, speed))
    r = iter_log(csv_file(tmp_path, text))
    d = next(r)
    np.testing.assert_array_equal(np.flatnonzero(np.isnan(d["speed"])), np.arange(200, 230))
    assert d["speed"][100] == pytest.approx(10 + 0.5 * t[100], rel=1e-12)
    assert problem(r.info, "invalid_value", "speed").count == 31


def test_empty_cells_give_a_channel_its_own_rate(tmp_path):
    t = np.arange(0, 5.001, 0.01)
    lines = ["time,speed,roll"] + [f"{ti:.2f},{f'{10 + ti:.6f}' if i % 20 == 0 else ''},{0.1:.3f}"
                                   for i, ti in enumerate(t)]
    r = iter_log(csv_file(tmp_path, "\n".join(lines) + "\n"))
    d = next(r)
    assert r.info.channel("speed").rate_hz == pytest.approx(5.0)
    assert r.info.channel("speed").gap_s == pytest.approx(0.5)
    np.testing.assert_allclose(d["speed"], 10 + d["time"], rtol=1e-9)


def test_channel_silent_longer_than_chunk_does_not_stop_the_log(tmp_path):
    """roll stops at 2 s of a 10 s log; with chunk_s = 1 s it no longer holds the time
    base back: the log runs to 10 s and roll is NaN after 2 s.  With chunk_s = 60 s the
    time base ends at roll's last sample (the common span)."""
    t = np.arange(0, 10.001, 0.01)
    lines = ["time,speed,roll"] + [f"{ti:.2f},10,{'0.1' if ti <= 2.0 else ''}" for ti in t]
    p = csv_file(tmp_path, "\n".join(lines) + "\n")
    short = read_log(p, chunk_s=1.0)
    assert short["time"][-1] == pytest.approx(10.0)
    assert np.all(np.isnan(short["roll"][short["time"] > 2.005]))
    assert np.all(short["roll"][short["time"] <= 2.0] == 0.1)
    whole = read_log(p, chunk_s=60.0)
    assert whole["time"][-1] == pytest.approx(2.0)


def test_no_common_time_span(tmp_path):
    lines = ["time,speed,roll"] + [f"{i / 100:.2f},{'1' if i < 100 else ''},{'0' if i >= 200 else ''}"
                                   for i in range(300)]
    with pytest.raises(ValueError, match=r"no common time span \(speed 0\.\.0\.99 s, roll 2\.\.2\.99 s\)"):
        read_log(csv_file(tmp_path, "\n".join(lines) + "\n"))


def test_duplicated_time_stamps_keep_first(tmp_path):
    p = csv_file(tmp_path, "time,speed\n0,1\n0.01,2\n0.01,99\n0.02,3\n0.02,98\n0.03,4\n")
    r = iter_log(p)
    d = next(r)
    np.testing.assert_allclose(d["speed"], [1, 2, 3, 4])
    dup = problem(r.info, "duplicate_time", "speed")
    assert dup.count == 2 and "the first kept" in dup.message


def test_roll_in_degrees_labelled_rad(tmp_path):
    t = np.arange(0, 5, 0.01)
    roll_deg = 25 * np.sin(2 * np.pi * t / 5)
    p = tmp_path / "r.csv"
    write_csv(p, {"time": t, "speed": np.full(t.size, 15.0), "roll": roll_deg})  # labelled [rad]
    with pytest.raises(ValueError, match=r"roll.*> pi/2 rad.*look like degrees.*'roll \[deg\]'.*roll=roll\[deg\]"):
        read_log(p)
    d = read_log(p, channel_map=["roll=roll[deg]"])
    np.testing.assert_allclose(d["roll"], np.radians(roll_deg), atol=1e-9)
    assert read_log(p, angle_check_s=None)["roll"].max() > 20


def test_short_roll_spike_is_not_degrees(tmp_path):
    t = np.arange(0, 3, 0.01)
    roll = np.where((t > 1.0) & (t < 1.3), 2.0, 0.1)  # 0.3 s above pi/2: a glitch, not degrees
    p = tmp_path / "r.csv"
    write_csv(p, {"time": t, "roll": roll})
    d = read_log(p)
    assert d["roll"].max() == 2.0


def test_kaiser_beta_is_scipys():
    """The anti-alias kernel's beta written out (Kaiser's formula for A > 50 dB) is what
    scipy.signal.kaiser_beta gives for the kernel's 80 dB."""
    from scipy.signal import kaiser_beta

    from roadclass.scenarios.sources import resample

    assert 0.1102 * (80.0 - 8.7) == kaiser_beta(80.0)
    assert "kaiser_beta(" not in __import__("inspect").getsource(resample.antialias_kernel)
