"""Bounded resources and clocks that jump: options refused before allocating, long
lines and headers refused, time stamps beyond reason refused, clock jumps skipped (not
bridged), MF4 groups without a master, a channel in two groups at different rates."""
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadclass.scenarios.sources import csv as csv_format
from roadclass.scenarios.sources import inspect_log, read_log
from roadclass.scenarios.sources.options import MAX_CHUNK_SAMPLES, MAX_FS_HZ, ReadOptions

from .logfiles import FS, csv_file, csv_rows, mdf_blocks, problem


@pytest.mark.parametrize("kw,match", [
    ({"fs": 2 * MAX_FS_HZ}, "fs: at most"),
    ({"chunk_s": 1e6}, "chunk_s: .*more than"),
    ({"chunk_s": 2 * MAX_CHUNK_SAMPLES / 100.0}, "chunk_s"),
    ({"time_jump_s": 0.05}, "time_jump_s: must be longer than max_gap_s"),
    ({"time_jump_s": float("inf")}, "time_jump_s"),
    ({"max_channels": 0}, "max_channels"),
    ({"max_channels": 10 ** 9}, "max_channels"),
    ({"max_channels": 2.5}, "max_channels"),
])
def test_options_refused_before_anything_is_allocated(kw, match):
    with pytest.raises(ValueError, match=match):
        ReadOptions(**kw)


def jump_log(tmp_path, jump, name="jump.csv"):
    """10 s at 100 Hz, a clock jump of ``jump`` seconds, 10 s more; speed 10 m/s."""
    t = np.concatenate([np.arange(1000) / FS, 10.0 + jump + np.arange(1000) / FS])
    n = t.size
    return csv_file(tmp_path, "time [s],speed [m/s],defl_front [m]\n"
                    + csv_rows(t, np.full(n, 10.0), 0.001 * np.sin(t), fmt="{:.15g}"), name)


@pytest.mark.parametrize("jump", [86_400.0, 1.7e9])
@pytest.mark.parametrize("chunk_s", [1.0, 7.3, 60.0])
def test_clock_jump_is_skipped_not_bridged(tmp_path, jump, chunk_s):
    """A day (or a Unix time stamp) between two samples: no grid samples in the jump,
    so no NaN stretch for the distance to be bridged over; the same for any chunking."""
    p = jump_log(tmp_path, jump)
    d = read_log(p, chunk_s=chunk_s)
    assert d["time"].size == 2000 and not np.isnan(d["speed"]).any()
    assert np.all(np.diff(d["time"]) > 0)
    assert d["time"][999] == pytest.approx(9.99) and d["time"][1000] == pytest.approx(10.0 + jump, rel=1e-12)
    # distance from speed over the uniform steps, leaving out the jump: 2 x 999 steps of 0.1 m
    dt = np.diff(d["time"])
    assert np.sum(d["speed"][:-1][dt < 1.0] * dt[dt < 1.0]) == pytest.approx(2 * 999 * 0.1)
    info = inspect_log(p, chunk_s=chunk_s)
    assert info.time_jumps == ((pytest.approx(9.99), pytest.approx(10.0 + jump)),)
    assert info.skipped_s == pytest.approx(jump + 0.01, rel=1e-9)
    assert info.to_dict()["skipped_s"] == info.skipped_s
    pr = problem(info, "time_jump")
    assert pr.severity == "warning" and "skips it" in pr.message


def test_gap_shorter_than_time_jump_is_still_nan(tmp_path):
    """A 30 s gap (< time_jump_s = 60 s) stays a NaN stretch on the time base, as before."""
    d = read_log(jump_log(tmp_path, 30.0))
    assert d["time"].size == 5000 and np.isnan(d["speed"]).sum() == 3000


@pytest.mark.parametrize("t_bad,match", [
    (1e300, r"line 6: time 1e\+300 s after t = 0.03 s: beyond 1e\+10 s .*corrupt"),
    (1.7e12, r"time 1.7e\+12 s .*Unix time in ms or us labelled s"),
])
def test_absurd_time_is_refused_in_one_line(tmp_path, t_bad, match):
    t = [0.0, 0.01, 0.02, 0.03, t_bad]
    p = csv_file(tmp_path, "time [s],speed [m/s]\n" + csv_rows(t, [10] * 5, fmt="{:.15g}"))
    with pytest.raises(ValueError, match=match) as exc:
        read_log(p)
    assert "\n" not in str(exc.value)


def test_time_in_seconds_labelled_ms_is_refused(tmp_path):
    t = np.arange(100) / FS
    p = csv_file(tmp_path, "time [ms],speed [m/s]\n" + csv_rows(t, np.full(100, 10.0)))
    with pytest.raises(ValueError, match=r"100 kHz|1e\+05 Hz.*in s labelled ms"):
        read_log(p)


@pytest.mark.parametrize("value", ["1e20", "-1e20", "1e300", "1.7976931348623157e308"])
def test_huge_values_do_not_crash(tmp_path, value):
    rows = "".join(f"{k / FS:.2f},{value if k == 50 else 10},0.001\n" for k in range(200))
    p = csv_file(tmp_path, "time [s],speed [km/h],defl_front [mm]\n" + rows)
    d = read_log(p)
    assert d["time"].size == 200
    assert np.all(np.isfinite(d["speed"][:50])) and np.all(np.isfinite(d["speed"][51:]))


def test_header_line_too_long_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(csv_format, "MAX_HEADER_CHARS", 1000)
    p = csv_file(tmp_path, "time [s]," + "x" * 200_000 + "\n0,1\n")
    with pytest.raises(ValueError, match="line 1 is longer than 1000 characters"):
        read_log(p)


def test_data_line_too_long_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(csv_format, "MAX_LINE_CHARS", 5000)
    monkeypatch.setattr(csv_format, "BLOCK_CHARS", 1000)
    p = csv_file(tmp_path, "time [s],speed [m/s]\n" + csv_rows(np.arange(50) / FS, np.full(50, 10.0))
                 + "0.5," + "1" * 100_000 + "\n")
    with pytest.raises(ValueError, match="line 52 is longer than 5000 characters"):
        read_log(p)


def test_too_many_columns_are_refused(tmp_path):
    p = csv_file(tmp_path, "time [s],speed [m/s],a,b,c\n0,1,2,3,4\n0.01,1,2,3,4\n")
    with pytest.raises(ValueError, match="5 columns, more than max_channels = 3"):
        read_log(p, max_channels=3)
    assert read_log(p, max_channels=4)["time"].size == 2


def two_group_mf4(path, drop_master_of=None):
    """MF4: group 0 speed at 100 Hz; group 1 speed at 10 Hz and defl_front; optionally
    the master (time) channel of a group turned into a plain channel."""
    asammdf = pytest.importorskip("asammdf")
    t = np.arange(0, 5, 0.01)
    t2 = np.arange(0, 5, 0.1)
    mdf = asammdf.MDF(version="4.10")
    mdf.append([asammdf.Signal(10 + t, t, unit="m/s", name="speed")])
    mdf.append([asammdf.Signal(10 + t2, t2, unit="m/s", name="speed"),
                asammdf.Signal(0.001 * t2, t2, unit="m", name="defl_front"),
                asammdf.Signal(t2, t2, unit="", name="Counter")])
    mdf.save(path, overwrite=True)
    mdf.close()
    if drop_master_of is not None:
        data = bytearray(path.read_bytes())
        masters = [a for a, (bid, _) in sorted(mdf_blocks(bytes(data)).items()) if bid == b"##CN"
                   and data[a + 24 + 8 * struct.unpack_from("<Q", data, a + 16)[0]] == 2]
        a = masters[drop_master_of]
        n_links = struct.unpack_from("<Q", data, a + 16)[0]
        data[a + 24 + 8 * n_links] = 0  # cn_type: fixed-length data channel instead of master
        data[a + 25 + 8 * n_links] = 0  # cn_sync_type: none
        path.write_bytes(bytes(data))
    return path


def test_mf4_channel_in_two_groups_takes_the_faster(tmp_path):
    p = two_group_mf4(tmp_path / "two.mf4")
    info = inspect_log(p)
    assert info.channel("speed").rate_hz == pytest.approx(100.0)
    pr = problem(info, "duplicate_channel", "speed")
    assert "group 0 at 100 Hz, group 1 at 10 Hz" in pr.message and "fastest (group 0" in pr.message


def test_mf4_group_without_master_is_refused_for_a_canonical_channel(tmp_path):
    p = two_group_mf4(tmp_path / "nomaster.mf4", drop_master_of=1)
    with pytest.raises(ValueError, match="'defl_front'.*no master \\(time\\) channel"):
        inspect_log(p)


def test_mf4_group_without_master_other_channels_are_skipped(tmp_path):
    """A master-less group holding only a channel nobody needs: skipped with a
    ``no_master`` problem, never read with its sample index as time."""
    asammdf = pytest.importorskip("asammdf")
    t = np.arange(0, 5, 0.01)
    mdf = asammdf.MDF(version="4.10")
    mdf.append([asammdf.Signal(10 + t, t, unit="m/s", name="speed")])
    mdf.append([asammdf.Signal(t, t, unit="", name="Counter")])
    q = tmp_path / "other.mf4"
    mdf.save(q, overwrite=True)
    mdf.close()
    data = bytearray(q.read_bytes())
    masters = [a for a, (bid, _) in sorted(mdf_blocks(bytes(data)).items()) if bid == b"##CN"
               and data[a + 24 + 8 * struct.unpack_from("<Q", data, a + 16)[0]] == 2]
    a = masters[1]
    data[a + 24 + 8 * struct.unpack_from("<Q", data, a + 16)[0]] = 0
    q.write_bytes(bytes(data))
    info = inspect_log(q)
    assert info.names == ("time", "speed")
    assert problem(info, "no_master", "Counter") is not None
    assert info.duration_s == pytest.approx(4.99)


# -- property: clocks that jump, rows that drop, stamps that repeat ----------------------

clock_fault = st.one_of(
    st.tuples(st.just("jump"), st.integers(1, 2998),
              st.sampled_from([0.05, 5.0, 30.0, 61.0, 3600.0, 86_400.0, 1.7e9])),
    st.tuples(st.just("drop"), st.integers(1, 2998), st.integers(1, 300)),
    st.tuples(st.just("dup"), st.integers(1, 2998), st.integers(1, 5)),
)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(faults=st.lists(clock_fault, min_size=1, max_size=3), chunk_s=st.sampled_from([0.37, 1.0, 7.3, 60.0]))
def test_clock_faults_are_never_silent(tmp_path, faults, chunk_s):
    """A 30 s log with forward clock jumps, dropped rows and repeated stamps: reading it
    never hangs; a jump longer than time_jump_s is skipped and named, shorter losses are
    NaN stretches that are named; the samples do not depend on the chunk length; the
    time base holds no more samples than the log has seconds of data."""
    t = np.arange(3000) / FS
    keep = np.ones(t.size, bool)
    shift = np.zeros(t.size)
    dups = []
    for f in faults:
        if f[0] == "jump":
            shift[f[1]:] += f[2]
        elif f[0] == "drop":
            keep[f[1]:f[1] + f[2]] = False
        else:
            dups.append((f[1], f[2]))
    tt = t + shift
    rows = []
    for k in np.flatnonzero(keep):
        rows.append((tt[k], 10.0 + 0.01 * k))
        for i, m in dups:
            if i == k:
                rows.extend([(tt[k], 99.0)] * m)
    body = "".join(f"{a!r},{b!r}\n" for a, b in ((float(a), float(b)) for a, b in rows))
    p = tmp_path / "clock.csv"
    p.write_text("time [s],speed [m/s]\n" + body)
    d = read_log(p, chunk_s=chunk_s)
    info = inspect_log(p, chunk_s=chunk_s)
    ref = read_log(p, chunk_s=60.0)
    np.testing.assert_array_equal(d["time"], ref["time"])
    np.testing.assert_array_equal(d["speed"], ref["speed"])
    written = np.array([r[0] for r in rows])
    gaps = np.diff(np.unique(written))
    assert len(info.time_jumps) == int(np.count_nonzero(gaps > 60.0))  # the gaps of the file, as written
    if info.time_jumps:
        assert problem(info, "time_jump") is not None
    for a, b in info.time_jumps:
        # a few float64 steps of the stamps' size: after a jump to epoch time (1.7e9 s,
        # spacing 2.4e-7 s) the time base's t0 + k / fs sits within them of the stamps
        tol = 1e-9 + 4 * np.spacing(max(abs(a), abs(b)))
        assert not np.any((d["time"] > a + tol) & (d["time"] < b - tol))
    # no more grid samples than the time the file covers outside its jumps
    span = float(np.sum(gaps[gaps <= 60.0]))
    assert d["time"].size <= span * FS + len(info.time_jumps) + 2  # one sample more per stretch
    if np.isnan(d["speed"]).any():
        assert problem(info, "gap_nan", "speed") is not None
    if dups and any(keep[i] for i, _ in dups):
        assert problem(info, "duplicate_time", "speed") is not None
        assert not np.any(d["speed"] == 99.0)  # the first sample of a stamp is kept
