"""``roadclass analyze LOG --out DIR``: the usage profile of a log.

Reads the log chunk by chunk, runs every estimator its channels allow and writes
``DIR/usage_profile.json`` and ``DIR/usage_profile.html``
(``roadclass.scenarios.usage.analyze.analyze_log``), both at once
(``roadclass.scenarios.usage.outputs.publish``); a second run into the same ``DIR``
while one is running is refused (a lock file beside it).  The problems found in the log
are printed with their severity; ``--strict`` makes a warning exit with code 1 (the
outputs are still written).
"""
from __future__ import annotations

from roadclass.scenarios.cli import add_profile_arguments

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    """Options of ``roadclass analyze``."""
    a = parser
    a.add_argument("log", help="CSV, MF4, BLF or ASC log")
    a.add_argument("--out", required=True, help="output folder for usage_profile.json / .html")
    a.add_argument("--vehicle", help="vehicle TOML (VehicleParams; default: the paper's Table 2)")
    a.add_argument("--map", action="append", metavar="CANONICAL=RAW[UNIT]",
                   help="channel map entry (repeatable), e.g. speed=VehSpd[km/h]; or one TOML file")
    a.add_argument("--dbc", help="DBC file decoding a log of raw CAN frames (BLF, ASC, MF4 bus logging)")
    a.add_argument("--truth", help="truth file of a virtual ride: adds estimated vs true")
    a.add_argument("--no-timestamps", action="store_true", dest="no_timestamps",
                   help="privacy: leave every time stamp out of the usage profile (the paper, Sec. 7)")
    add_profile_arguments(a)
    a.add_argument("--contact-length", type=float, dest="contact_length", metavar="MM",
                   help="tyre contact length for the real-bike options [mm] (default: the vehicle TOML's fitted "
                        "one from roadclass calibrate, else the vehicle's static contact length)")
    a.add_argument("--sensor-cutoff", type=float, dest="sensor_cutoff", metavar="HZ",
                   help="-3 dB frequency of the travel sensors' anti-alias filter for the real-bike options [Hz] "
                        "(default: the vehicle TOML's from roadclass calibrate, else none)")
    a.add_argument("--tyre", choices=("linear", "unilateral"), default=None,
                   help="tyre model of the profile estimator for the real-bike options: linear (the paper's, it can "
                        "pull) or unilateral (it cannot; default: the vehicle TOML's from roadclass calibrate, else "
                        "linear)")
    a.add_argument("--friction", type=float, nargs=2, metavar=("FRONT", "REAR"), default=None,
                   help="seal friction of the front and rear suspension for the real-bike options [N] (default: the "
                        "vehicle TOML's from roadclass calibrate, else none)")
    a.add_argument("--slope-source", default="auto", dest="slope_source",
                   help="slope for the hilliness: channel (the log's slope), kalman (filter on accel_x) or "
                        "auto (default: channel if the log has one)")
    a.add_argument("--chunk-s", type=float, default=60.0, dest="chunk_s", help="log chunk length [s] (default 60)")
    a.add_argument("--quiet", action="store_true", help="no progress bar")
    a.add_argument("--strict", action="store_true",
                   help="exit with code 1 when the log has a problem of severity warning or error")


def _channel_map_arg(items):
    if not items:
        return None
    if len(items) == 1 and items[0].strip().lower().endswith(".toml"):
        return items[0]
    return list(items)


def run(args) -> int:
    """Analyse, print the summary and the files written; the exit code."""
    import sys
    from pathlib import Path

    from roadclass.scenarios.jsonio import check_writable
    from roadclass.scenarios.usage.analyze import AnalyzeOptions, analyze_log, load_vehicle, vehicle_estimator_settings
    from roadclass.scenarios.usage.outputs import OutputLock, problem_lines, publish, strict_failures

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    check_writable(out.parent)  # fail before reading a long log (the outputs are made beside --out)
    with OutputLock(out):
        vehicle = load_vehicle(args.vehicle)
        truth = None
        if args.truth:  # the truth comparison only when asked for (it imports the ride models)
            from roadclass.scenarios.usage.truth import load_truth

            truth = load_truth(args.truth)
        fitted = vehicle_estimator_settings(args.vehicle)
        contact = args.contact_length / 1000.0 if args.contact_length is not None else fitted.get("contact_length")
        cutoff = args.sensor_cutoff if args.sensor_cutoff is not None else fitted.get("sensor_cutoff_hz")
        tyre = (args.tyre == "unilateral") if args.tyre is not None else fitted.get("unilateral_tyre")
        fr_f, fr_r = (args.friction if args.friction is not None
                      else (fitted.get("friction_front"), fitted.get("friction_rear")))
        opts = AnalyzeOptions(variant=args.variant, hold=args.hold, profile_sensors=args.profile_sensors,
                              contact_length=contact, sensor_cutoff_hz=cutoff, unilateral_tyre=tyre,
                              friction_front=fr_f, friction_rear=fr_r,
                              buffer_s=args.buffer_s, chunk_s=args.chunk_s,
                              timestamps=not args.no_timestamps, slope_source=args.slope_source)
        prof = analyze_log(args.log, vehicle=vehicle, channel_map=_channel_map_arg(args.map), options=opts,
                           truth=truth, progress=not args.quiet, dbc=args.dbc)
        print(prof.summary())
        problems = list(prof.source.get("problems", []))
        if problems:
            print(f"problems in the log ({len(problems)}):")
            print("\n".join(problem_lines(problems)))
        for p in publish(prof, out):
            print(f"wrote {p}")
    failing = strict_failures(problems)
    if args.strict and failing:
        print(f"roadclass: --strict: {len(failing)} problem(s) of severity warning or error", file=sys.stderr)
        return 1
    return 0
