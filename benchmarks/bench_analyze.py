"""``roadclass analyze`` on a 10 h ride at 100 Hz: speed against real time and peak
memory against the 300 MB budget (issue 6, "Scale and memory").

The 10 h log (3.6 M samples per channel, the seven canonical channels) is made once
per run in a temporary folder by repeating the default virtual ride's 30 min log
with increasing time stamps: the ride is simulated once (``models.ride``), its rows
are formatted once, and only the time column is written anew for every repetition,
so making the file costs a few seconds.  The ride starts and ends at a stand-still,
so the joins are a stand-still too.

Each measurement runs the whole analysis (read the log chunk by chunk, all three
estimators, write usage_profile.json and .html) in a fresh Python process, started
by a small wrapper process: the wrapper's ``resource.getrusage(RUSAGE_CHILDREN)
.ru_maxrss`` is then the peak resident set of the analysis process alone (the
interpreter and numpy/scipy/matplotlib included).  The time is measured inside the
analysis process around ``analyze_log`` + ``UsageProfile.save`` (imports and
interpreter start excluded; they are given in the note, with the time the reading
layer alone needs for the same log, measured after the analysis in the same
process, so that the share of the reader is visible).

Rows: ``ratio = real time / wall time`` (goal 1e4) and ``ratio = 300 MB / peak RSS``
(goal 1), for the CSV log and, for comparison, the same log as MF4.

End to end (issue 11, "Speed"): ``roadclass analyze`` on the default 29-minute ride
(the CSV ``roadclass demo`` writes, 1754 s), as a user runs it -- a fresh process of the
installed ``roadclass`` script, interpreter start, imports, reading, the estimators and
usage_profile.json / .html included -- best of ``CLI_REPEAT``; ``ratio = ride duration /
wall time`` (goal 1e3).  The note gives the import time of the command's modules alone
(a fresh ``python -c "import ..."``) and that of scipy.signal beside numpy, to show
what the imports cost of the total.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.goals import Goal

HOURS = 10.0
BUDGET_MB = 300.0
CLI_REPEAT = 3
_ROOT = Path(__file__).resolve().parents[1]

GOALS = {
    "estimators": Goal(measures="1 h of log / wall time of the three estimators alone (profile as analyze runs it on deflections, curves, "
                                "hilliness on the slope channel) on the default ride's arrays, fed as analyze feeds them "
                                "(FEED_S pieces), best of 3",
                       bound=1e4, why="issue 11, Speed: the estimator side's share of the 1e4x goal (the reading "
                                      "layer needs its own share on top)"),
    "cli": Goal(measures="duration of the default ride (1754 s) / wall time of `roadclass analyze ride.csv --out DIR` "
                         f"in a fresh process (imports, reading, estimators, JSON and HTML), best of {CLI_REPEAT}",
                bound=1e3, why="issue 11, Speed: the default 29 min ride end to end >= 1e3x real time"),
}

_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from roadclass.scenarios.usage.analyze import AnalyzeOptions, analyze_log
t1 = time.perf_counter()
prof = analyze_log(sys.argv[1], options=AnalyzeOptions())
t2 = time.perf_counter()
prof.save(sys.argv[2])
t3 = time.perf_counter()
from roadclass.scenarios.sources import iter_log
for _ in iter_log(sys.argv[1]):  # the reading layer alone, for the note
    pass
t4 = time.perf_counter()
d = prof.to_dict()
print(json.dumps({"import_s": t1 - t0, "analyze_s": t2 - t1, "write_s": t3 - t2, "read_only_s": t4 - t3,
                  "duration_s": d["duration_s"], "distance_m": d["distance_m"],
                  "n_curves": len(d["curves"] or []), "n_segments": len(d["segments"])}))
"""

_WRAPPER = r"""
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
r = subprocess.run([sys.executable, "-c", sys.argv[1], sys.argv[2], sys.argv[3]], capture_output=True, text=True,
                   cwd=sys.argv[4])
wall = time.perf_counter() - t0
if r.returncode:
    sys.stderr.write(r.stderr)
    sys.exit(r.returncode)
out = json.loads(r.stdout.strip().splitlines()[-1])
out["process_wall_s"] = wall
out["maxrss_kb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
print(json.dumps(out))
"""


def _base_log() -> dict:
    from roadclass.models.ride import load_ride, virtual_ride
    from roadclass.scenarios.validation.virtual_log import DEFAULT_RIDE

    return virtual_ride(load_ride(DEFAULT_RIDE)).signals


def make_long_csv(path: Path, hours: float = HOURS, signals: dict | None = None) -> int:
    """Write a ``hours`` long CSV log at 100 Hz by repeating the default ride's log.

    Returns the number of rows.  The header and number format are those of
    ``scenarios.logs.write_csv`` (time with 15 significant digits, values with 10).
    """
    from roadclass.models.ride import CHANNELS, UNITS

    sig = signals or _base_log()
    fs = 100.0
    n_base = sig["time"].size
    n_total = int(round(hours * 3600 * fs))
    header = ",".join(f"{c} [{UNITS[c]}]" for c in CHANNELS)
    body = np.column_stack([sig[c] for c in CHANNELS[1:]])
    fmt = "," + ",".join(["%.10g"] * body.shape[1]) + "\n"
    rest = [fmt % tuple(r) for r in body.tolist()]
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(header + "\n")
        k = 0
        while k < n_total:
            m = min(n_base, n_total - k)
            f.write("".join(f"{(k + i) / fs:.15g}{rest[i]}" for i in range(m)))
            k += m
    return n_total


def make_long_mf4(path: Path, hours: float = HOURS, signals: dict | None = None) -> int:
    """The same log as :func:`make_long_csv` as MF4 (one channel group, extended
    repetition by repetition, so the writer never holds the 10 h in memory)."""
    import asammdf

    from roadclass.models.ride import CHANNELS, UNITS

    sig = signals or _base_log()
    fs = 100.0
    n_base = sig["time"].size
    n_total = int(round(hours * 3600 * fs))
    mdf = asammdf.MDF(version="4.10")
    try:
        k = 0
        first = True
        while k < n_total:
            m = min(n_base, n_total - k)
            t = (k + np.arange(m)) / fs
            if first:
                mdf.append([asammdf.Signal(sig[c][:m], t, unit=UNITS[c], name=c) for c in CHANNELS[1:]],
                           comment="roadclass bench")
                first = False
            else:
                mdf.extend(0, [(t, None)] + [(sig[c][:m], None) for c in CHANNELS[1:]])
            k += m
        mdf.save(path, overwrite=True)
    finally:
        mdf.close()
    return n_total


def measure(log: Path, out: Path) -> dict:
    """Analyse ``log`` into ``out`` in a fresh process; timings and peak RSS."""
    r = subprocess.run([sys.executable, "-c", _WRAPPER, _CHILD, str(log), str(out), str(_ROOT)],
                       capture_output=True, text=True, cwd=str(_ROOT))
    if r.returncode:
        raise RuntimeError(f"analysis of {log} failed: {r.stderr.strip().splitlines()[-1:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def _roadclass() -> list[str]:
    """The installed ``roadclass`` script beside this interpreter, else ``python -m``."""
    script = Path(sys.executable).with_name("roadclass")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "roadclass.scenarios.cli"]


def _wall(argv: list[str]) -> float:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, check=True, cwd=str(_ROOT))
    return time.perf_counter() - t0


def cli_row(sig: dict, tmp: Path, repeat: int = CLI_REPEAT) -> dict:
    """``roadclass analyze`` end to end on the default ride (module notes)."""
    from roadclass.scenarios.sources import write_csv

    log = write_csv(tmp / "ride.csv", sig)
    real = float(sig["time"][-1] - sig["time"][0]) + 0.01  # n samples at 100 Hz
    walls = [_wall([*_roadclass(), "analyze", str(log), "--out", str(tmp / f"cli_{k}"), "--quiet"])
             for k in range(repeat)]
    imports = min(_wall([sys.executable, "-c", "import roadclass.scenarios.cli.analyze, "
                         "roadclass.scenarios.usage.analyze, roadclass.scenarios.usage.outputs, "
                         "roadclass.reports.usage"]) for _ in range(repeat))
    start = min(_wall([sys.executable, "-c", "pass"]) for _ in range(repeat))
    numpy = min(_wall([sys.executable, "-c", "import numpy"]) for _ in range(repeat))
    signal = min(_wall([sys.executable, "-c", "import numpy, scipy.signal"]) for _ in range(repeat))
    wall = min(walls)
    return {"name": "roadclass analyze, default 29 min ride, fresh process: real time / wall time", "goal": "cli",
            "ratio": real / wall, "fast_s": wall, "reference_s": real,
            "note": f"best of {repeat}: {wall:.2f} s (runs {', '.join(f'{w:.2f}' for w in walls)} s); of it "
                    f"interpreter start {start:.2f} s, imports of the command's modules {imports - start:.2f} s; "
                    f"scipy.signal, if the reading layer imports it, adds {signal - numpy:.2f} s"}


def estimator_row(sig: dict, hours: float = 1.0, repeat: int = 3) -> dict:
    """The three estimators alone on ``hours`` of the default ride's arrays (repeated, time
    stamps continued), fed in ``FEED_S`` pieces as ``analyze_log`` feeds them."""
    from roadclass.estimators.curves import CurveEstimator
    from roadclass.estimators.hilliness import HillinessEstimator
    from roadclass.estimators.profile import ProfileEstimator
    from roadclass.estimators.registry import Context, profile_params
    from roadclass.models.vehicle import VehicleParams
    from roadclass.scenarios.usage.analyze import FEED_S, AnalyzeOptions

    opts = AnalyzeOptions()
    n = int(round(hours * 3600 * opts.fs))
    reps = -(-n // sig["time"].size)
    big = {c: np.tile(v, reps)[:n] for c, v in sig.items()}
    big["time"] = np.arange(n) / opts.fs
    step = int(round(FEED_S * opts.fs))

    # the profile estimator as analyze runs it on this log (registry.profile_params: variant
    # auto -> ml on the deflections, the real-bike options of the default vehicle)
    ctx = Context(options=opts, vehicle=VehicleParams(), channels=("speed", "defl_front", "defl_rear"),
                  requirement=None, reason="")
    params = profile_params(ctx)

    def once():
        ests = [ProfileEstimator(params), CurveEstimator(), HillinessEstimator()]
        for a in range(0, n, step):
            for est in ests:
                est.update({c: big[c][a:a + step] for c in est.channels})
        for est in ests:
            est.finish()

    once()  # the profile estimator's prepared core is cached per configuration, as in a long run
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        once()
        walls.append(time.perf_counter() - t0)
    wall = min(walls)
    real = n / opts.fs
    return {"name": f"estimators alone, {hours:g} h of the default ride: real time / wall time", "goal": "estimators",
            "ratio": real / wall, "fast_s": wall, "reference_s": real,
            "note": f"best of {repeat}: {wall:.3f} s (runs {', '.join(f'{w:.3f}' for w in walls)} s), fed in "
                    f"{FEED_S:g} s pieces; profile variant {params.variant!r}, validity {len(params.validity)} checks"}


def run(repeat: int = 2) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sig = _base_log()
        rows.append(estimator_row(sig))
        rows.append(cli_row(sig, tmp))
        for fmt, maker in (("CSV", make_long_csv), ("MF4", make_long_mf4)):
            log = tmp / f"ride_10h.{fmt.lower()}"
            n = maker(log, HOURS, sig)
            size_mb = log.stat().st_size / 1e6
            runs = [measure(log, tmp / f"out_{fmt}_{k}") for k in range(repeat)]
            best = min(runs, key=lambda r: r["analyze_s"] + r["write_s"])
            wall = best["analyze_s"] + best["write_s"]
            peak_mb = max(r["maxrss_kb"] for r in runs) / 1024.0
            real = best["duration_s"]
            rows.append({
                "name": f"analyze 10 h {fmt} log at 100 Hz: real time / wall time",
                "ratio": real / wall, "goal": 1e4, "fast_s": wall, "reference_s": real,
                "note": (f"{n} samples x 7 channels, {size_mb:.0f} MB; best of {repeat}: analyze {best['analyze_s']:.2f} s "
                         f"+ write json/html {best['write_s']:.2f} s (imports {best['import_s']:.2f} s); of the analysis, "
                         f"reading the log alone (scenarios.logs.iter_log) takes {best['read_only_s']:.2f} s "
                         f"({real / best['read_only_s']:.0f}x real time); {best['n_curves']} curves, "
                         f"{best['n_segments']} segments"),
            })
            rows.append({
                "name": f"analyze 10 h {fmt} log: 300 MB / peak RSS",
                "ratio": BUDGET_MB / peak_mb, "goal": 1.0, "fast_s": peak_mb, "reference_s": BUDGET_MB,
                "note": f"peak RSS {peak_mb:.0f} MB of the analysis process (RUSAGE_CHILDREN of a wrapper); "
                        "fast_s / reference_s hold MB here",
            })
    return rows


if __name__ == "__main__":  # pragma: no cover
    for row in run():
        print(f"{row['name']:55s} {row['ratio']:10.2f} (goal {row['goal']:g})  {row['note']}")
