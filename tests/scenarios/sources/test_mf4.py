"""MF4 logs (scenarios/sources/mf4.py): asammdf optional, multi-rate groups, writer, damaged files.

Expected values come from the definitions of the units (1 km/h = 1/3.6 m/s, 1 mph =
0.44704 m/s, g_n = 9.80665 m/s^2), from closed forms (linear interpolation reproduces a
ramp exactly; an ideal low-pass passes a 10 Hz sine and removes a 70 Hz one at 100 Hz
sampling) and from the construction of the test files (which rows were dropped).
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from roadclass.scenarios.sources import (
    detect_format,
    iter_log,
    read_log,
    write_mf4,
)

from .logfiles import gather, mdf_blocks, multi_rate_mf4, unfinalise


def test_mf4_needs_asammdf(tmp_path, monkeypatch):
    p = tmp_path / "x.mf4"
    p.write_bytes(b"MDF     4.10    " + bytes(100))
    monkeypatch.setitem(sys.modules, "asammdf", None)
    with pytest.raises(ImportError, match=r"pip install roadclass\[io\]"):
        read_log(p)
    with pytest.raises(ImportError, match=r"pip install roadclass\[io\]"):
        write_mf4(tmp_path / "y.mf4", {"time": [0.0, 1.0], "speed": [1.0, 2.0]})


def test_mf4_multi_rate_units_and_map(tmp_path):
    p = multi_rate_mf4(tmp_path / "ride.mf4")
    r = iter_log(p, chunk_s=3.0, channel_map=["speed=VehSpd", "defl_front=SusF", "roll=Lean", "accel_x=AccX"])
    info = r.info
    assert info.format == "mf4"
    assert info.channel("speed").rate_hz == pytest.approx(10.0)
    assert info.channel("defl_front").rate_hz == pytest.approx(500.0)
    assert info.channel("defl_front").resampling == "anti-alias"
    assert info.units == {"time": "s", "speed": "km/h", "roll": "°", "accel_x": "m/s^2", "defl_front": "mm"}
    d = {k: np.concatenate(v) for k, v in gather(r).items()}
    t = d["time"]
    assert t[0] == pytest.approx(0.05) and t[-1] == pytest.approx(19.49)  # latest start, earliest end
    np.testing.assert_allclose(np.diff(t), 0.01, rtol=1e-9)
    np.testing.assert_allclose(d["speed"], 10 + t, rtol=1e-12)
    np.testing.assert_allclose(d["roll"], math.radians(12.0), rtol=1e-12)
    np.testing.assert_allclose(d["accel_x"], np.round(np.sin(t) * 1000) * 0.001, atol=1e-12)
    inner = (t > 0.3) & (t < t[-1] - 0.3)
    np.testing.assert_allclose(d["defl_front"][inner], 0.003 * np.sin(2 * np.pi * 5 * t[inner]), atol=0.001 * 2e-4)
    assert r.info.complete and not r.info.problems
    whole = read_log(p, channel_map=["speed=VehSpd", "defl_front=SusF", "roll=Lean", "accel_x=AccX"])
    for k in whole:
        np.testing.assert_allclose(whole[k], d[k], rtol=0, atol=1e-15)


def test_mf4_is_read_in_blocks_of_records(tmp_path, monkeypatch):
    """A group is read a block of records at a time (the memory of a block, not of the
    file), and the values do not depend on the block: 1024 records per read give the
    chunks of one read per group bit for bit."""
    from roadclass.scenarios.sources import mf4 as mf4_format

    p = multi_rate_mf4(tmp_path / "ride.mf4")
    cmap = ["speed=VehSpd", "defl_front=SusF", "roll=Lean", "accel_x=AccX"]
    monkeypatch.setattr(mf4_format, "_RECORD_BYTES", 1 << 30)
    whole = read_log(p, chunk_s=3.0, channel_map=cmap)
    reads = []
    real = mf4_format.Mf4Source._select
    monkeypatch.setattr(mf4_format.Mf4Source, "_select", lambda self, grp: reads.append(grp.block) or real(self, grp))
    monkeypatch.setattr(mf4_format, "_RECORD_BYTES", 1)  # the floor: 1024 records
    blocks = read_log(p, chunk_s=3.0, channel_map=cmap)
    assert set(reads) == {1024} and len(reads) >= 10_000 // 1024  # the 500 Hz group alone: 10 000 records
    assert list(blocks) == list(whole)
    for k in whole:
        assert blocks[k].tobytes() == whole[k].tobytes()


def test_write_mf4_round_trip(tmp_path):
    pytest.importorskip("asammdf")
    t = np.arange(0, 5, 0.01)
    sig = {"time": t, "speed": 15 + np.sin(t), "roll": 0.2 * np.sin(t), "defl_front": 0.01 * np.cos(3 * t)}
    p = write_mf4(tmp_path / "ride.mf4", sig, {"speed": "km/h"})
    r = iter_log(p)
    back = {k: np.concatenate(v) for k, v in gather(r).items()}
    assert r.info.units["speed"] == "km/h"
    for k in sig:
        np.testing.assert_allclose(back[k], sig[k], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("damage, match", [
    (lambda b: b[: len(b) // 2], r"truncated or corrupt MF4"),
    (lambda b: b[:-10], r"truncated or corrupt MF4"),
    (lambda b: b[:100], r"truncated or corrupt MF4"),
    (lambda b: b[:40], r"not an MDF file"),
    (lambda b: b"PK\x03\x04" + b[4:], r"not an MDF file"),
    (lambda b: b[:64] + bytes(200) + b[264:], r"corrupt MF4"),
])
def test_truncated_or_corrupt_mf4(tmp_path, damage, match):
    p = multi_rate_mf4(tmp_path / "ok.mf4")
    bad = tmp_path / "bad.mf4"
    bad.write_bytes(damage(p.read_bytes()))
    with pytest.raises(ValueError, match=match) as exc:
        read_log(bad)
    assert "\n" not in str(exc.value)


def test_mf4_time_going_backwards(tmp_path):
    asammdf = pytest.importorskip("asammdf")
    t = np.arange(0, 2, 0.01)
    t[150] = t[149] - 0.5
    mdf = asammdf.MDF(version="4.10")
    mdf.append([asammdf.Signal(np.ones(t.size), t, unit="m/s", name="speed")])
    mdf.save(tmp_path / "back.mf4", overwrite=True)
    mdf.close()
    with pytest.raises(ValueError, match=r"channel 'speed': time goes backwards from 1.49 s to 0.99 s"):
        read_log(tmp_path / "back.mf4")


@pytest.mark.parametrize("flags, dt_length", [
    (0x0, None),  # identification only
    (0x5, 24),  # cycle counters and last DT length to update; DT blocks as opened (header only)
    (0x5, 0),  # ... or with a zero length field
])
def test_unfinalised_mf4_as_loggers_write_it(tmp_path, flags, dt_length):
    p = multi_rate_mf4(tmp_path / "ride.mf4")
    data = p.read_bytes()
    assert any(block_id == b"##DT" for block_id, _ in mdf_blocks(data).values())
    raw = tmp_path / "00000001.MF4"
    raw.write_bytes(unfinalise(data, flags, dt_length))
    assert raw.read_bytes()[:8] == b"UnFinMF "
    r = iter_log(raw, channel_map=["speed=VehSpd", "defl_front=SusF", "roll=Lean", "accel_x=AccX"])
    d = {k: np.concatenate(v) for k, v in gather(r).items()}
    assert r.info.format == "mf4"
    t = d["time"]
    assert t[0] == pytest.approx(0.05) and t[-1] == pytest.approx(19.49)
    np.testing.assert_allclose(d["speed"], 10 + t, rtol=1e-12)
    np.testing.assert_allclose(d["roll"], math.radians(12.0), rtol=1e-12)
    np.testing.assert_allclose(d["accel_x"], np.round(np.sin(t) * 1000) * 0.001, atol=1e-12)
    assert raw.read_bytes()[:8] == b"UnFinMF "  # finalised in a copy, the log left as it is
    (tmp_path / "log.bin").write_bytes(raw.read_bytes())
    assert detect_format(tmp_path / "log.bin").name == "mf4"  # by its identification


def test_unfinalised_mf4_asammdf_cannot_finalise(tmp_path, monkeypatch):
    asammdf = pytest.importorskip("asammdf")
    p = multi_rate_mf4(tmp_path / "ride.mf4")
    raw = tmp_path / "raw.mf4"
    raw.write_bytes(unfinalise(p.read_bytes(), 0x5, 24))

    def refuse(*args, **kwargs):
        raise asammdf.mdf.MdfException("finalisation failed")

    monkeypatch.setattr(asammdf, "MDF", refuse)
    with pytest.raises(ValueError, match=r"cannot read unfinalised MF4 \(identification 'UnFinMF', flags 0x0005\): "
                                         r"asammdf could not finalise it: MdfException: finalisation failed") as exc:
        read_log(raw)
    assert "\n" not in str(exc.value)


def test_finalised_mf4_keeps_the_strict_block_check(tmp_path):
    """Only an unfinalised file with the flag 'update the last DT length' may have DT
    lengths that do not fit; in a finalised file that is corruption."""
    p = multi_rate_mf4(tmp_path / "ride.mf4")
    data = bytearray(unfinalise(p.read_bytes(), 0x0, 0))
    data[0:8] = b"MDF     "
    bad = tmp_path / "bad.mf4"
    bad.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"corrupt MF4: no valid block"):
        read_log(bad)


def test_importing_the_sources_imports_neither_asammdf_nor_scipy():
    """asammdf (the ``io`` extra) and scipy are imported only when an MF4 or any log is read."""
    code = ("import sys, roadclass.scenarios.sources; "
            "print(sorted(m for m in ('asammdf', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
