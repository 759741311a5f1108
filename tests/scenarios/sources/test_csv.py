"""CSV logs (scenarios/sources/csv.py): dialects, bad input with line numbers, the writer.

Expected values come from the definitions of the units (1 km/h = 1/3.6 m/s, 1 mph =
0.44704 m/s, g_n = 9.80665 m/s^2), from closed forms (linear interpolation reproduces a
ramp exactly; an ideal low-pass passes a 10 Hz sine and removes a 70 Hz one at 100 Hz
sampling) and from the construction of the test files (which rows were dropped).
"""
from __future__ import annotations

import numpy as np
import pytest

from roadclass.scenarios.sources import csv as csv_format
from roadclass.scenarios.sources import (
    iter_log,
    read_log,
    write_csv,
)

from roadclass.scenarios.sources.channel_map import as_channel_map

from .logfiles import csv_file, problem


@pytest.mark.parametrize("text, match", [
    ("", r"empty file"),
    ("\n\n# only a comment\n", r"no header row"),
    ("time [s],speed [m/s]\n", r"header but no data rows"),
    ("time [s],speed [m/s]", r"header but no data rows"),
    ("time [s],speed [m/s]\n\n\n", r"header but no data rows"),
    ("t [s],speed [m/s]\n0,1\n", r"no time column among t, speed; name it 'time \[s\]' or map it, e.g. time=t"),
    ("time [s]\n0\n0.01\n", r"no channels to read besides the time"),
    ("time,speed,speed\n0,1,1\n", r"duplicate column name\(s\) speed"),
    ("time,,speed\n0,1,1\n", r"column 2 has no name"),
    ("time,speed\n0,1\n0.01,abc\n", r"line 3, column 'speed': 'abc' is not a number"),
    ("time;speed\n0;1,5\n", r"line 2, column 'speed': '1,5' is not a number \(decimal comma\? use '\.'\)"),
    ("time,speed,roll\n0,1,2\n0.01,1\n0.02,1,2\n", r"line 3: 2 fields, but the header has 3"),
    ("time,speed\n0,1\n0.01,1\n0.03,1\n0.02,1\n", r"line 5: time goes backwards from 0.03 s to 0.02 s"),
    ("time,speed\n0,1\n,1\n", r"line 3: time is empty"),
    ("time,speed\n0,1\nnan,1\n", r"line 3: time is nan"),
])
def test_bad_csv(tmp_path, text, match):
    p = csv_file(tmp_path, text)
    with pytest.raises(ValueError, match=match) as exc:
        read_log(p)
    assert "\n" not in str(exc.value)


def test_error_line_numbers_count_comments_and_blocks(tmp_path, monkeypatch):
    monkeypatch.setattr(csv_format, "BLOCK_CHARS", 64)
    rows = "".join(f"{i / 100:.2f},{i}\n" for i in range(40))
    p = csv_file(tmp_path, "# comment\n\ntime,speed\n" + rows + "0.40,x\n")
    with pytest.raises(ValueError, match=r"line 44, column 'speed': 'x'"):
        read_log(p)


def test_truncated_last_line_dropped(tmp_path):
    p = csv_file(tmp_path, "time,speed,roll\n0,1,0\n0.01,1,0\n0.02,1,0\n0.03,1")
    r = iter_log(p)
    d = next(r)
    assert d["time"].size == 3
    tr = problem(r.info, "truncated_line")
    assert tr is not None and "line 5" in tr.message


def test_not_a_text_file(tmp_path):
    p = tmp_path / "bin.csv"
    p.write_bytes(b"time,speed\n" + bytes(range(128, 256)) * 10)
    with pytest.raises(ValueError, match="not a text"):
        read_log(p)


def test_csv_dialects(tmp_path):
    """BOM, tab delimiter, quoted header, trailing delimiter, comment and blank lines."""
    text = "\ufeff# exported\n\"time [s]\"\t\"speed [km/h]\"\t\n0\t36\t\n\n0.01\t36\t\n# note\n0.02\t\"36\"\t\n"
    d = read_log(csv_file(tmp_path, text))
    np.testing.assert_allclose(d["time"], [0, 0.01, 0.02], atol=1e-12)
    np.testing.assert_allclose(d["speed"], 10.0)


def test_column_without_any_sample_reads_nan(tmp_path):
    r = iter_log(csv_file(tmp_path, "time,speed,roll\n0,1,\n0.01,2,\n"))
    d = next(r)
    np.testing.assert_allclose(d["speed"], [1, 2])
    assert np.isnan(d["roll"]).all()
    assert problem(r.info, "no_samples", "roll") is not None


def test_write_csv_round_trip(tmp_path):
    t = np.arange(0, 3, 0.01)
    sig = {"time": t, "speed": 12 + np.sin(t), "roll": 0.3 * np.sin(2 * t), "slope": np.full(t.size, 0.02),
           "accel_x": np.cos(t), "defl_front": 0.01 * np.sin(9 * t), "defl_rear": 0.012 * np.sin(7 * t),
           "Yaw rate": 0.1 * np.cos(t)}
    sig["defl_rear"][100:130] = np.nan  # a long NaN run survives the round trip
    units = {"speed": "km/h", "roll": "deg", "defl_front": "mm", "Yaw rate": "deg/s"}
    p = write_csv(tmp_path / "ride.csv", sig, units)
    header = p.read_text().splitlines()[0]
    assert header == ("time [s],speed [km/h],roll [deg],slope [rad],accel_x [m/s^2],defl_front [mm],"
                      "defl_rear [m],Yaw rate [deg/s]")
    assert p.read_text().splitlines()[1].split(",")[1] == "43.2"  # 12 m/s
    back = read_log(p)
    assert list(back) == list(sig)
    for k in sig:
        np.testing.assert_allclose(back[k], sig[k], rtol=1e-9, atol=1e-15, equal_nan=True)


@pytest.mark.parametrize("sig, units, match", [
    ({"speed": [1.0]}, None, "need a 'time' channel"),
    ({"time": [0.0, 1.0], "speed": [1.0]}, None, "speed has 1 samples, time has 2"),
    ({"time": [0.0, 1.0], "a,b": [1.0, 2.0]}, None, "cannot be written"),
    ({"time": [0.0, 1.0], "speed": [1.0, 2.0]}, {"speed": "knots"}, "unknown unit 'knots'"),
    ({"time": [0.0, 1.0], "speed": [1.0, 2.0]}, {"roll": "deg"}, "units given for channels not in signals"),
    ({"time": [1.0, 0.0], "speed": [1.0, 2.0]}, None, "strictly increasing"),
])
def test_write_csv_errors(tmp_path, sig, units, match):
    with pytest.raises(ValueError, match=match):
        write_csv(tmp_path / "x.csv", sig, units)


# Cells whose float64 value is Python's float() of the text (correctly rounded decimal
# conversion, the reference both parsers must meet): signs, no digits before or after
# the point, exponents, under- and overflow, subnormals, 17 significant digits, blanks
# around a cell, a quoted cell, nan/inf spellings.
_EDGE_CELLS = ["-0", "+1.5", ".5", "5.", "0001.5000", "1e5", "1E+05", "1.5e0009", "1e-400", "1e400", "-1e400",
               "1.7976931348623157e308", "1.7976931348623159e308", "4.9e-324", "2.4703282292062328e-324",
               "2.4703282292062327e-324", "0.1e-310", "123456789012345678901234567890",
               "3.14159265358979323846264338327950288", " 1.25", "1.25 ", "\t2.5", '"36"', "nan", "NaN", "-inf",
               "Infinity"]


def test_both_parsers_round_the_same_text_to_the_same_float(tmp_path, monkeypatch, csv_parser):
    """Cell by cell the value is float(text) bit for bit, on the pyarrow and the numpy path,
    with empty cells (no sample) and a trailing delimiter in the same file."""
    calls = []
    real = csv_format._loadtxt
    monkeypatch.setattr(csv_format, "_loadtxt", lambda *a: calls.append(1) or real(*a))
    rng = np.random.default_rng(3)
    cells = _EDGE_CELLS + [repr(float(v)) for v in rng.standard_normal(200) * 10.0 ** rng.integers(-30, 30, 200)]
    cells += [f"{v:.10g}" for v in rng.standard_normal(200)]
    rows = "".join(f"{k / 100:.2f},{c},{'' if k % 3 else c},\n" for k, c in enumerate(cells))
    p = csv_file(tmp_path, "time [s],a,b,\n" + rows)
    src = csv_format.open_csv(p, csv_format.ReadOptions(), as_channel_map(None), [])
    try:
        while not src.exhausted:
            src.advance()
        got = {c.name: c for c in src.channels}
        expected = np.array([float(c.strip().strip('"')) for c in cells])
        finite = np.isfinite(expected)
        # a channel keeps its finite samples (NaN/inf are invalid samples: counted, not kept)
        assert got["a"].xv.tobytes() == expected[finite].tobytes()
        assert got["a"].n_invalid == int((~finite).sum())
        k = np.arange(len(cells))
        assert got["b"].xv.tobytes() == expected[(k % 3 == 0) & finite].tobytes()
        assert got["b"].n == int((k % 3 == 0).sum())  # the empty cells are no samples
        assert bool(calls) == (csv_parser == "numpy")  # pyarrow parsed the whole file itself
    finally:
        src.close()


def test_the_fast_path_is_pyarrow(tmp_path, monkeypatch, csv_parser):
    """With pyarrow, a plain block never reaches numpy's reader; with a comment it does."""
    calls = []
    real = csv_format._loadtxt
    monkeypatch.setattr(csv_format, "_loadtxt", lambda *a: calls.append(1) or real(*a))
    read_log(csv_file(tmp_path, "time,speed\n0,1\n0.01,2\n", "plain.csv"))
    assert bool(calls) == (csv_parser == "numpy")
    calls.clear()
    read_log(csv_file(tmp_path, "time,speed\n0,1\n# note\n0.01,2\n", "comment.csv"))
    assert calls


@pytest.mark.parametrize("cell", ["nan(1)", "nan()", "1_000", "0x10", "1.5f", "1 5", "--1", "1e", "true"])
def test_cells_no_parser_takes(tmp_path, cell):
    """pyarrow would read nan(...) as NaN; both paths refuse it like any other non-number."""
    p = csv_file(tmp_path, f"time,speed\n0,1\n0.01,{cell}\n")
    if cell == "1_000":  # Python's float() takes the underscore (the row-by-row parser uses it)
        np.testing.assert_array_equal(read_log(p)["speed"], [1.0, 1000.0])
        return
    with pytest.raises(ValueError, match=r"line 3, column 'speed': .* is not a number"):
        read_log(p)


def test_small_files_skip_pyarrow(tmp_path, monkeypatch, csv_parser):
    """Below FAST_READER_MIN_BYTES the numpy path reads (importing pyarrow would cost more)."""
    calls = []
    real = csv_format._loadtxt
    monkeypatch.setattr(csv_format, "_loadtxt", lambda *a: calls.append(1) or real(*a))
    p = csv_file(tmp_path, "time,speed\n0,1\n0.01,2\n")
    monkeypatch.setattr(csv_format, "FAST_READER_MIN_BYTES", p.stat().st_size + 1)
    np.testing.assert_array_equal(read_log(p)["speed"], [1.0, 2.0])
    assert calls
