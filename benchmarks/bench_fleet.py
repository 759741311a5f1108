"""``roadclass fleet`` on Dask: throughput with 1 and 2 workers, the scaling factor, and
the per-log overhead of the Dask path against a plain loop (issue 11, "Speed").

The issue's fleet: ``N_LOGS`` = 100 logs of ``LOG_H`` = 1 h each at 100 Hz (100 h of log;
the whole benchmark takes about a quarter of an hour on this shared 2-core machine).
``ROADCLASS_BENCH_FLEET=NxH`` (e.g. ``20x0.1``) runs a smaller fleet for a quick look;
the rows then say so.  The logs are CSV files of the default virtual ride's 29-minute log
repeated (as ``bench_analyze.make_long_csv``), log k starting ``OFFSET`` * k samples
into the ride, so that no two files have the same content (the fleet caches by content
hash); the ride's rows are formatted once and the time column once for all logs, so
writing a 34 MB log is a string join (about a second).

Each measurement analyses every log with :func:`roadclass.scenarios.usage.fleet.process_log`
(read, all three estimators, the usage profile as a dict):

* plain loop: ``process_log`` called on each log in a separate process, one after
  another, with one BLAS/OpenMP thread as a Dask worker has (``OMP_NUM_THREADS=1``,
  ...), so that the ratio is the cost of Dask, not of the thread count;
* Dask: :func:`~roadclass.scenarios.usage.fleet.run_tasks` (what ``roadclass fleet``
  runs) on a ``LocalCluster`` of 1 and of 2 worker processes, started before the clock
  starts (the start-up, a few seconds per run, not per log, is given in the note) and
  warmed up with one log each, so the timing is submission, scheduling, the analysis
  in the worker, and the result travelling back.

The plain loop and Dask with 1 worker run alternately on blocks of ``BLOCK`` logs (both
processes started and warmed up once), so that the overhead ratio compares runs under
the same load of the shared machine; run one after the other, the other engineers' jobs
had made it +13 % one time.

Rows: real time / wall time with 1 and with 2 workers (goal 1e3x: the fleet of 100
one-hour logs in 3 min per core would need 2000x), the scaling factor 1 -> 2 workers
(goal 1.5 on 2 cores shared with the other engineers), and Dask-with-1-worker time /
plain-loop time (goal <= 1.10: at most 10 % overhead per log).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.goals import Goal

N_LOGS = 100
LOG_H = 1.0
OFFSET = 997  # samples between the starts of consecutive logs in the ride
BLOCK = 10  # logs per block of the alternating plain-loop / Dask-1-worker measurement


def fleet_size() -> tuple[int, float]:
    """(logs, hours per log): the issue's 100 x 1 h, or ``ROADCLASS_BENCH_FLEET=NxH``."""
    env = os.environ.get("ROADCLASS_BENCH_FLEET")
    if not env:
        return N_LOGS, LOG_H
    n, h = env.lower().split("x")
    return int(n), float(h)


GOALS = {
    "throughput": Goal(measures="hours of log analysed / wall hours (real time / wall time), Dask LocalCluster",
                       bound=1e3,
                       why="issue 11 names no bound for the fleet; a tenth of its single-log goal (1e4x in-process)"),
    "scaling": Goal(measures="wall time with 1 worker / wall time with 2 workers", bound=1.5,
                    why="2 cores; the machine is shared, so less than the ideal 2"),
    "overhead": Goal(measures="wall time of the Dask path with 1 worker / wall time of a plain loop, same logs",
                     bound=1.10, higher_is_better=False, why="issue 11: per-log overhead of Dask <= 10 %"),
}


def make_logs(folder: Path, n: int = N_LOGS, hours: float = LOG_H) -> list[Path]:
    """``n`` CSV logs of ``hours`` each at 100 Hz (module notes); header and number
    format of ``scenarios.sources.write_csv`` (time with 15 significant digits, values
    with 10)."""
    import numpy as np

    from roadclass.models.ride import CHANNELS, UNITS, load_ride, virtual_ride
    from roadclass.scenarios.validation.virtual_log import DEFAULT_RIDE

    sig = virtual_ride(load_ride(DEFAULT_RIDE)).signals
    fs = 100.0
    n_base = sig["time"].size
    m = int(round(hours * 3600 * fs))
    header = ",".join(f"{c} [{UNITS[c]}]" for c in CHANNELS) + "\n"
    body = np.column_stack([sig[c] for c in CHANNELS[1:]])
    fmt = "," + ",".join(["%.10g"] * body.shape[1]) + "\n"
    rows = [fmt % tuple(r) for r in body.tolist()]
    times = [f"{i / fs:.15g}" for i in range(m)]
    reps = -(-m // n_base) + 1
    out = []
    for k in range(n):
        off = (k * OFFSET) % n_base
        seq = (rows[off:] + rows[:off]) * reps
        p = folder / f"log{k:03d}.csv"
        with open(p, "w", encoding="utf-8", newline="\n") as f:
            f.write(header)
            f.write("".join(map(str.__add__, times, seq[:m])))
        out.append(p)
    return out


def _tasks(paths: list[Path]) -> list[dict]:
    from roadclass.scenarios.usage.analyze import AnalyzeOptions
    from roadclass.scenarios.usage.fleet import file_sha256

    opts = AnalyzeOptions().to_dict()
    out = []
    for k, p in enumerate(paths):
        sha = file_sha256(p)
        out.append({"path": str(p), "sha256": sha, "key": f"{sha}-{k}", "group": "bench", "bike": p.stem,
                    "vehicle": None, "dbc": None, "channel_map": None, "options": opts, "index": k})
    return out


def _dask(tasks: list[dict], workers: int) -> tuple[float, float]:
    """(wall time of the tasks, cluster start-up time) on a LocalCluster of ``workers``."""
    from roadclass.scenarios.usage.fleet import make_client, run_tasks

    t0 = time.perf_counter()
    client, cluster = make_client(workers)  # as roadclass fleet makes it
    try:
        warm = [{**t, "key": f"warm-{w}-{t['key']}"} for w, t in enumerate(tasks[:workers])]
        run_tasks(warm, lambda r: None, client=client)  # imports in each worker
        t1 = time.perf_counter()
        got = []
        run_tasks(tasks, got.append, client=client)
        wall = time.perf_counter() - t1
    finally:
        client.close()
        cluster.close()
    bad = [r for r in got if r["status"] != "ok"]
    if bad:
        raise RuntimeError(f"bench_fleet: {bad[0]['path']}: {bad[0]['error']}")
    return wall, t1 - t0


_LOOP = r"""
import json, sys, time
from roadclass.scenarios.usage.fleet import process_log
tasks = json.loads(open(sys.argv[1]).read())
process_log(tasks[0])  # imports and caches, as the workers are warmed up
print("ready", flush=True)
for line in sys.stdin:  # one block of task indices per line; answers its wall time
    idx = json.loads(line)
    t0 = time.perf_counter()
    bad = [r["error"] for r in (process_log(tasks[i]) for i in idx) if r["status"] != "ok"]
    print(json.dumps({"wall": time.perf_counter() - t0, "bad": bad}), flush=True)
"""


def _loop_vs_dask1(tasks: list[dict], folder: Path, block: int = BLOCK) -> tuple[float, float, float, float]:
    """The plain loop and Dask with 1 worker over the same logs, alternating block by
    block (``block`` logs each, which one goes first alternating too), so that both see
    the same load of the shared machine.  Returns (loop wall, Dask wall, time inside
    ``process_log`` in the worker, cluster start-up) [s]."""
    from roadclass.scenarios.usage.fleet import make_client, run_tasks

    f = folder / "tasks.json"
    f.write_text(json.dumps(tasks))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    proc = subprocess.Popen([sys.executable, "-c", _LOOP, str(f)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True, env=env)
    loop = dask = compute = 0.0
    try:
        if proc.stdout.readline().strip() != "ready":
            raise RuntimeError("bench_fleet: the plain loop's process did not start")
        t0 = time.perf_counter()
        client, cluster = make_client(1)  # as roadclass fleet makes it
        try:
            run_tasks([{**tasks[0], "key": f"warm-{tasks[0]['key']}"}], lambda r: None, client=client)
            startup = time.perf_counter() - t0

            def plain(idx):
                proc.stdin.write(json.dumps(idx) + "\n")
                proc.stdin.flush()
                out = json.loads(proc.stdout.readline())
                if out["bad"]:
                    raise RuntimeError(f"bench_fleet: {out['bad'][0]}")
                return out["wall"]

            def on_dask(idx):
                got = []
                t1 = time.perf_counter()
                run_tasks([tasks[i] for i in idx], got.append, client=client)
                wall = time.perf_counter() - t1
                bad = [r for r in got if r["status"] != "ok"]
                if bad:
                    raise RuntimeError(f"bench_fleet: {bad[0]['path']}: {bad[0]['error']}")
                return wall, sum(r["compute_s"] for r in got)

            for k, a in enumerate(range(0, len(tasks), block)):
                idx = list(range(a, min(a + block, len(tasks))))
                if k % 2:
                    w, c = on_dask(idx)
                    loop += plain(idx)
                else:
                    loop += plain(idx)
                    w, c = on_dask(idx)
                dask += w
                compute += c
        finally:
            client.close()
            cluster.close()
    finally:
        proc.stdin.close()
        proc.wait(timeout=120)
    return loop, dask, compute, startup


def run() -> list[dict]:
    n_logs, hours = fleet_size()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        paths = make_logs(Path(tmp), n_logs, hours)
        setup = time.perf_counter() - t0
        tasks = _tasks(paths)
        real = n_logs * hours * 3600
        loop, w1, c1, s1 = _loop_vs_dask1(tasks, Path(tmp))
        w2, s2 = _dask(tasks, 2)
    issue = "the issue's fleet" if (n_logs, hours) == (100, 1.0) else "ROADCLASS_BENCH_FLEET; the issue's is 100 x 1 h"
    scale = f"{n_logs} CSV logs x {hours:g} h ({real / 3600:g} h of log, {issue}; written in {setup:.0f} s)"
    return [
        {"name": "fleet, Dask 1 worker: real time / wall time", "goal": "throughput", "ratio": real / w1,
         "fast_s": w1, "reference_s": real,
         "note": f"{scale}; {w1 / n_logs:.2f} s per log, of it {c1 / n_logs:.2f} s inside process_log; cluster "
                 f"start-up {s1:.1f} s (once per run)"},
        {"name": "fleet, Dask 2 workers: real time / wall time", "goal": "throughput", "ratio": real / w2,
         "fast_s": w2, "reference_s": real,
         "note": f"{scale}; {w2 / n_logs:.2f} s per log; cluster start-up {s2:.1f} s"},
        {"name": "fleet: 1 worker / 2 workers (scaling factor)", "goal": "scaling", "ratio": w1 / w2,
         "fast_s": w2, "reference_s": w1, "note": f"{scale}; ideal 2 on 2 idle cores"},
        {"name": "fleet: Dask 1 worker / plain loop (per-log overhead)", "goal": "overhead", "ratio": w1 / loop,
         "fast_s": w1, "reference_s": loop,
         "note": f"{scale}; alternating blocks of {BLOCK} logs; plain loop {loop / n_logs:.3f} s per log, Dask "
                 f"{w1 / n_logs:.3f} s per log ({100 * (w1 / loop - 1):+.1f} %; inside process_log "
                 f"{c1 / n_logs:.3f} s)"},
    ]


if __name__ == "__main__":  # pragma: no cover
    for row in run():
        print(f"{row['name']:55s} {row['ratio']:10.3g}  {row['note']}")
