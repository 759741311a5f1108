"""``roadclass calibrate LOG --vehicle NOMINAL --out vehicle.toml``: fit the vehicle the
road profile estimator needs from a ride (``roadclass.estimators.calibrate``: the payload
from the sag of the front and rear travel sensors) and write it as a vehicle TOML that
``roadclass analyze --vehicle`` and ``VehicleParams.from_toml`` read.

NOMINAL is a built-in bike (paper, sport, touring: its design vehicle and its manual's
sag, travel and spring progression) or a vehicle TOML file; a file without
``[springs.front]`` / ``[springs.rear]`` tables needs ``--sag`` and ``--travel``.
"""
from __future__ import annotations

import argparse

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    """Options of ``roadclass calibrate``."""
    a = parser
    a.add_argument("log", help="CSV, MF4, BLF or ASC log of a ride (speed, defl_front, defl_rear)")
    a.add_argument("--vehicle", default="paper",
                   help="nominal vehicle: built-in bike (paper, sport, touring) or a vehicle TOML (default: paper)")
    a.add_argument("--out", required=True, help="vehicle TOML to write")
    a.add_argument("--sag", type=float, nargs=2, metavar=("FRONT", "REAR"),
                   help="nominal static travel with the design load (rider) [mm]")
    a.add_argument("--travel", type=float, nargs=2, metavar=("FRONT", "REAR"), help="full wheel travel [mm]")
    a.add_argument("--progression", type=float, nargs=2, metavar=("FRONT", "REAR"),
                   help="spring rate at full over at no compression [-] (default: the vehicle's, else 1)")
    a.add_argument("--relative", action="store_true",
                   help="the deflection channels are about the nominal static equilibrium, extension positive "
                        "(default: absolute travel, compression from full extension, like a potentiometer)")
    a.add_argument("--payload-height", type=float, default=0.3, dest="payload_height",
                   help="assumed height of the payload above the sprung COG for the pitch inertia [m] (default 0.3)")
    a.add_argument("--sensor-cutoff", type=float, dest="sensor_cutoff", metavar="HZ",
                   help="-3 dB frequency of the travel sensors' anti-alias filter from their spec [Hz] (0: none; "
                        "default: fitted with the tyre contact length)")
    a.add_argument("--fit-tyre", action=argparse.BooleanOptionalAction, default=True, dest="fit_tyre",
                   help="choose the profile estimator's tyre model by the likelihood: linear (the paper's) or "
                        "unilateral (cannot pull); default: fitted (--no-fit-tyre: linear)")
    a.add_argument("--fit-friction", action=argparse.BooleanOptionalAction, default=True, dest="fit_friction",
                   help="fit the seal friction of the suspensions for the profile estimator [N] (default: fitted; "
                        "--no-fit-friction: none)")
    a.add_argument("--map", action="append", metavar="CANONICAL=RAW[UNIT]",
                   help="channel map entry (repeatable), e.g. defl_front=ForkPos[mm]; or one TOML file")
    a.add_argument("--dbc", help="DBC file decoding a log of raw CAN frames (BLF, ASC, MF4 bus logging)")


def run(args) -> int:
    """Read the log, fit, write the TOML; print the fit and the file written."""
    from pathlib import Path

    from roadclass.estimators.calibrate import calibrate, load_nominal
    from roadclass.scenarios.sources import read_log

    out = Path(args.out)
    if not out.parent.is_dir():
        raise FileNotFoundError(f"--out {out}: no such folder {str(out.parent)!r}")
    mm = (lambda v: None if v is None else [x / 1000.0 for x in v])
    nominal, springs = load_nominal(args.vehicle, sag=mm(args.sag), travel=mm(args.travel),
                                    progression=args.progression)
    log = Path(args.log)
    if not log.is_file():
        raise FileNotFoundError(f"log: no such file {str(log)!r}")
    cmap = args.map
    if cmap and len(cmap) == 1 and cmap[0].strip().lower().endswith(".toml"):
        cmap = cmap[0]
    signals = read_log(log, channel_map=cmap, dbc=args.dbc)
    result = calibrate(signals, nominal, springs, absolute_travel=not args.relative,
                       payload_height=args.payload_height, sensor_cutoff_hz=args.sensor_cutoff,
                       fit_tyre=args.fit_tyre, fit_friction=args.fit_friction)
    print(result.summary())
    print(f"wrote {result.write_toml(out)}")
    return 0
