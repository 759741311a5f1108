"""Reading logs: how many times faster than real time, and the memory of the 10 h MF4.

Rows: a 1 h CSV read chunk by chunk (``iter_log``), with exact and with CAN-jittered time
stamps (the latter put back on the sensor's clock, ``scenarios.sources.clock``); and the
whole reading layer --
parse, units, resampling onto the time base, plausibility (``iter_log`` +
``PlausibilityChecker``, what ``analyze_log`` runs before the estimators) -- over the
10 h log of ``bench_analyze`` (the default ride repeated, 100 Hz, seven channels) as
CSV and as MF4, each in a fresh process (imports excluded from the time), with the peak
RSS of that process.

``run()`` is called by the project's benchmark runner; importing this module does nothing.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from benchmarks.goals import Goal
from roadclass.scenarios.sources import iter_log, write_csv

DURATION_S = 3600.0  # [s] one hour of riding
FS = 100.0  # [Hz] logged and read at the estimators' rate
HOURS_LONG = 10.0  # [h] the long log of the reading-layer rows
#: The reading layer's share of the issue's budget: 1e4 x real time for the whole analysis
#: is 0.36 s per hour of log; the reading layer is given 0.1 s of it.
READING_S_PER_HOUR = 0.1
RSS_BUDGET_MB = 300.0
_ROOT = Path(__file__).resolve().parents[1]

GOALS = {
    "csv_1h": Goal(measures="1 h of log / wall time of iter_log over the 1 h CSV (60 s chunks), best of 3",
                   bound=1e4, why="issue 11: 1e4 x real time for a log (the reader alone must be faster)"),
    "reading_10h": Goal(
        measures="10 h of log / wall time of iter_log + PlausibilityChecker over it (fresh process, imports "
                 "excluded), best of 2",
        bound=3600.0 / READING_S_PER_HOUR,
        why="issue 11: the whole analysis >= 1e4 x real time (0.36 s per hour of log); the reading layer's "
            f"share is {READING_S_PER_HOUR:g} s per hour, the estimators take the rest"),
    "mf4_rss": Goal(measures="peak RSS of the process reading the 10 h MF4 (reading layer, imports included) "
                             "/ 300 MB", bound=1.0, higher_is_better=False,
                    why="issue 11: MF4 in <= 300 MB peak RSS"),
}

_CHILD = r"""
import json, resource, sys, time
from roadclass.scenarios.sources import PlausibilityChecker, iter_log
import roadclass.scenarios.sources.mf4 as mf4
from roadclass.scenarios.sources.resample import antialias_kernel
if sys.argv[1].endswith(".mf4"):
    mf4.import_asammdf()
antialias_kernel(100.0)  # imports scipy.signal (as the estimators do): imports are not timed
t0 = time.perf_counter()
n = 0
with iter_log(sys.argv[1], chunk_s=60.0, fs=100.0) as reader:
    checker = PlausibilityChecker(100.0, info=reader.info)
    for chunk in reader:
        n += checker.check(chunk)["time"].size
    n += len(checker.finish().get("time", ()))
wall = time.perf_counter() - t0
# the peak RSS of this process's own memory: VmHWM (ru_maxrss would start from the RSS of the
# forked parent, the benchmark runner, which holds the logs it wrote)
try:
    hwm = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM:"))
except (OSError, StopIteration):
    hwm = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"wall_s": wall, "n": n, "maxrss_mb": hwm / 1024}))
"""


def _write_log(path: Path, jitter: bool = False) -> int:
    """A 1 h, 100 Hz log with the six canonical channels besides time, in logger units;
    ``jitter``: time stamped at reception as on a CAN bus (2 ms latency, 0.5 ms
    jitter, the reality twin's bus), which the reader puts back on the sensor's clock."""
    rng = np.random.default_rng(7)
    t = np.arange(int(DURATION_S * FS)) / FS
    if jitter:
        t = t + 0.002 + np.clip(np.random.default_rng(8).normal(0.0, 0.0005, t.size), -0.004, 0.004)
    speed = 20 + 5 * np.sin(2 * np.pi * t / 300)
    signals = {
        "time": t,
        "speed": speed + 0.05 * rng.standard_normal(t.size),
        "roll": 0.4 * np.sin(2 * np.pi * t / 20) + 0.002 * rng.standard_normal(t.size),
        "slope": 0.03 * np.sin(2 * np.pi * t / 600),
        "accel_x": 0.3 * rng.standard_normal(t.size),
        "defl_front": 0.004 * rng.standard_normal(t.size),
        "defl_rear": 0.005 * rng.standard_normal(t.size),
    }
    write_csv(path, signals, {"speed": "km/h", "roll": "deg", "slope": "deg",
                              "defl_front": "mm", "defl_rear": "mm"}, precision=7)
    return t.size


def _read(path: Path) -> int:
    n = 0
    for chunk in iter_log(path, chunk_s=60.0, fs=FS):
        n += chunk["time"].size
    return n


def _read_1h(jitter: bool = False) -> dict:
    """Time ``iter_log`` over a 1 h log (360 000 rows x 7 columns, units converted).

    The ratio is real time over read time (3600 s / seconds to read), best of three
    runs.  A second, untimed pass under ``tracemalloc`` gives the peak memory the
    reader allocates (numpy arrays included), to show it does not grow with the log.
    """
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "ride_1h.csv"
        rows = _write_log(path, jitter)
        size_mb = path.stat().st_size / 1e6
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            n = _read(path)
            best = min(best, time.perf_counter() - t0)
        assert n == rows, (n, rows)
        tracemalloc.start()
        _read(path)
        peak_mb = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    return {
        "name": "CSV read 1 h log (chunked)" + (", CAN-jittered time stamps" if jitter else ""),
        "ratio": DURATION_S / best,
        "goal": "csv_1h",
        "fast_s": best,
        "reference_s": DURATION_S,
        "note": (
            f"{rows} rows x 7 columns, {size_mb:.0f} MB, 60 s chunks at 100 Hz; "
            f"{rows / best:.3g} samples/s per channel; peak allocation {peak_mb:.0f} MB "
            f"(the file alone would take {rows * 7 * 8 / 1e6:.0f} MB as float64)"
        ),
    }


def _reading_layer(path: Path, repeat: int = 2) -> dict:
    """The reading layer over ``path`` in fresh processes: best wall time, peak RSS."""
    runs = []
    for _ in range(repeat):
        r = subprocess.run([sys.executable, "-c", _CHILD, str(path)], capture_output=True, text=True, cwd=str(_ROOT))
        if r.returncode:
            raise RuntimeError(f"reading {path} failed: {r.stderr.strip().splitlines()[-1:]}")
        runs.append(json.loads(r.stdout.strip().splitlines()[-1]))
    return {"wall_s": min(x["wall_s"] for x in runs), "n": runs[0]["n"], "maxrss_mb": max(x["maxrss_mb"] for x in runs)}


def _read_10h() -> list[dict]:
    from benchmarks.bench_analyze import make_long_csv, make_long_mf4
    from roadclass.models.ride import load_ride, virtual_ride
    from roadclass.scenarios.validation.virtual_log import DEFAULT_RIDE

    rows = []
    real = HOURS_LONG * 3600.0
    with tempfile.TemporaryDirectory() as tmp:
        sig = virtual_ride(load_ride(DEFAULT_RIDE)).signals  # the ride bench_analyze repeats, simulated once
        for fmt, maker in (("CSV", make_long_csv), ("MF4", make_long_mf4)):
            log = Path(tmp) / f"ride_10h.{fmt.lower()}"
            n = maker(log, HOURS_LONG, sig)
            size_mb = log.stat().st_size / 1e6
            m = _reading_layer(log)
            log.unlink()
            assert m["n"] == n, (m["n"], n)
            rows.append({
                "name": f"reading layer, 10 h {fmt} log: real time / wall time",
                "ratio": real / m["wall_s"], "goal": "reading_10h", "fast_s": m["wall_s"], "reference_s": real,
                "note": (f"{n} samples x 7 channels, {size_mb:.0f} MB; parse + units + time base + plausibility "
                         f"{m['wall_s']:.2f} s = {m['wall_s'] / HOURS_LONG:.3f} s per hour of log; "
                         f"peak RSS {m['maxrss_mb']:.0f} MB"),
            })
            if fmt == "MF4":
                rows.append({
                    "name": "reading layer, 10 h MF4 log: peak RSS / 300 MB",
                    "ratio": m["maxrss_mb"] / RSS_BUDGET_MB, "goal": "mf4_rss", "fast_s": m["maxrss_mb"],
                    "reference_s": RSS_BUDGET_MB,
                    "note": f"peak RSS {m['maxrss_mb']:.0f} MB of the reading process (numpy, scipy, asammdf "
                            "imported); fast_s / reference_s hold MB here",
                })
    return rows


def run() -> list[dict]:
    return [_read_1h(), _read_1h(jitter=True)] + _read_10h()


if __name__ == "__main__":
    print(run())
