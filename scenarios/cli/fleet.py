"""``roadclass fleet LOGS... | --manifest fleet.toml --out DIR``: usage profiles of a fleet.

One usage profile per log, per group and for the whole fleet, Parquet tables and a
fleet report, computed on Dask (``roadclass.scenarios.usage.fleet.run_fleet``): a local
cluster of ``--workers`` processes, or the scheduler at ``--scheduler``.  A rerun into
the same ``--out`` reuses every finished log.
"""
from __future__ import annotations

from roadclass.scenarios.cli import add_profile_arguments

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    """Options of ``roadclass fleet``."""
    a = parser
    a.add_argument("logs", nargs="*", help="logs (CSV, MF4, BLF, ASC), one group 'fleet'; or --manifest")
    a.add_argument("--manifest", help="fleet TOML: groups with their logs, vehicle, DBC and channel map")
    a.add_argument("--out", required=True, help="output folder (also the cache of finished logs)")
    a.add_argument("--vehicle", help="vehicle TOML for the logs given on the command line")
    a.add_argument("--dbc", help="DBC file decoding raw CAN logs given on the command line")
    a.add_argument("--map", action="append", metavar="CANONICAL=RAW[UNIT]",
                   help="channel map entry (repeatable) or one TOML file, for the logs on the command line")
    a.add_argument("--bike", default="stem", choices=("stem", "folder"),
                   help="bike of a log on the command line: its file name (default) or its folder")
    a.add_argument("--workers", type=int, default=None, help="local Dask workers (default: the number of CPUs)")
    a.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler (tcp://host:8786) instead of a local cluster")
    a.add_argument("--no-timestamps", action="store_true", dest="no_timestamps",
                   help="privacy: no time stamps, dates or paths in the profiles (the paper, Sec. 7)")
    add_profile_arguments(a)
    a.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args) -> int:
    """Run the fleet, print what was done and the files written; the exit code."""
    import os

    from roadclass.scenarios.usage.analyze import AnalyzeOptions
    from roadclass.scenarios.usage.fleet import load_manifest, run_fleet, single_group

    if bool(args.logs) == bool(args.manifest):
        raise ValueError("give either logs or --manifest FILE")
    if args.manifest:
        if args.vehicle or args.dbc or args.map:
            raise ValueError("--vehicle, --dbc and --map are for logs on the command line; "
                             "with --manifest put them in its groups")
        groups = load_manifest(args.manifest)
    else:
        cmap = None
        if args.map:
            cmap = args.map[0] if len(args.map) == 1 and args.map[0].lower().endswith(".toml") else list(args.map)
        groups = [single_group(args.logs, vehicle=args.vehicle, dbc=args.dbc, channel_map=cmap, bike=args.bike)]
    opts = AnalyzeOptions(variant=args.variant, hold=args.hold, profile_sensors=args.profile_sensors,
                          buffer_s=args.buffer_s,
                          timestamps=not args.no_timestamps)
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    res = run_fleet(groups, args.out, options=opts, workers=workers, scheduler=args.scheduler,
                    progress=not args.quiet)
    s = res.summary
    for g, r in s["groups"].items():
        print(f"{g}: {r['logs_ok']} logs, {r['bikes']} bikes, {r['distance_m'] / 1000:.2f} km"
              + (f", {r['logs_failed']} failed" if r["logs_failed"] else ""))
    for f in s["failed"]:
        print(f"failed: {f.get('path') or f['id']}: {f['error']}")
    print(f"{res.computed} logs analysed, {res.reused} reused from {args.out}, {res.failed} failed; wrote")
    for p in res.files:
        print(f"  {p}")
    return 0
