"""The roadclass command line: parse, call one library function, print/write.

``COMMANDS`` names every sub-command, its module and its one-line help.  The
top-level parser is built from this table alone; a command's module
(``roadclass.scenarios.cli.<module>``, with ``add_arguments(parser)`` and
``run(args) -> int``) is imported only when that command, or its ``--help``, runs, so
``roadclass --help`` and ``roadclass <command> --help`` load no numerical library.

Exit codes: 0 success; 1 a failed check (a regression in ``regress``, a failed target in
``validate``) or a closed output pipe; 2 an error the user can fix (bad arguments, a
missing file, an invalid value: one line ``roadclass: error: <message>`` on stderr);
130 interrupted.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

__all__ = ["COMMANDS", "DESCRIPTION", "build_parser", "command_module", "add_profile_arguments", "main"]

DESCRIPTION = ("Road classification of motorcycles from onboard signals (ISO 8608 road classes, curves, "
               "hilliness): the validation testbench and the analysis of logs into usage profiles.")

#: name -> (module, one-line help).  Adding a command: one module and one entry here.
COMMANDS: dict[str, tuple[str, str]] = {
    "demo": ("roadclass.scenarios.cli.demo",
             "A-H track, simulation, Fig. 3/4/6 and Table 1 into --out"),
    "validate": ("roadclass.scenarios.cli.validate",
                 "run a scenario and score it against its ground truth"),
    "sweep-buffer": ("roadclass.scenarios.cli.sweep_buffer",
                     "accuracy and reaction time over buffer lengths (profile scenarios)"),
    "sweep": ("roadclass.scenarios.cli.sweep",
              "run a sweep file (grid/list over seeds and parameters) in parallel; "
              "resumes, then writes a summary table and plots"),
    "regress": ("roadclass.scenarios.cli.regress",
                "compare key metrics with a committed baseline; exit 1 on a regression"),
    "report": ("roadclass.scenarios.cli.report",
               "validation report of all three estimators: out/report.html and .pdf"),
    "simulate": ("roadclass.scenarios.cli.simulate",
                 "ride a virtual ride file into a log (CSV/MF4) and its truth"),
    "analyze": ("roadclass.scenarios.cli.analyze",
                "usage profile of a log: road classes, curves, hilliness"),
    "fleet": ("roadclass.scenarios.cli.fleet",
              "usage profiles of many logs (per log, group, fleet) on Dask; resumes; Parquet and a fleet report"),
    "calibrate": ("roadclass.scenarios.cli.calibrate",
                  "fit the vehicle (payload from the sag of the travel sensors) from a ride; write a vehicle TOML"),
}


class _VersionAction(argparse.Action):
    """``--version``: the installed distribution's version, looked up only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from importlib import metadata

        try:
            version = metadata.version("roadclass")
        except metadata.PackageNotFoundError:
            version = "unknown (not installed)"
        sys.stdout.write(f"roadclass {version}\n")
        parser.exit()


def add_profile_arguments(parser) -> None:
    """Add the profile estimator's options shared by ``analyze`` and ``fleet`` (--variant,
    --profile-sensors, --no-hold, --buffer-s; ``AnalyzeOptions``) to ``parser``."""
    a = parser
    a.add_argument("--variant", default="auto",
                   help="profile estimator variant (estimators.profile.VARIANTS) or auto (default: ml with "
                        "deflection sensors, robust for an IMU alone)")
    a.add_argument("--profile-sensors", default="auto", dest="profile_sensors", choices=("auto", "all"),
                   help="vibration channels of the profile estimator: auto (default: the spring deflections if the "
                        "log has any, else the IMU) or all the log has")
    a.add_argument("--no-hold", action="store_false", dest="hold",
                   help="the paper's linear-world estimator: no validity checks, lower bounds, tyre contact "
                        "filter or line mask (default: the real-bike options)")
    a.add_argument("--buffer-s", type=float, default=1.0, dest="buffer_s", help="buffer length [s] (default 1)")


def command_module(name: str):
    """The module of command ``name`` (imported now)."""
    return importlib.import_module(COMMANDS[name][0])


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``roadclass`` parser: every command with its one-line help, and the full
    arguments of ``command`` (whose module is imported) when one is given."""
    p = argparse.ArgumentParser(prog="roadclass", description=DESCRIPTION,
                                epilog="roadclass COMMAND --help shows the options of a command.")
    p.add_argument("--version", action=_VersionAction, help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (_, help_text) in COMMANDS.items():
        sp = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            command_module(name).add_arguments(sp)
    return p


def _command_in(argv: list[str]) -> str | None:
    """The sub-command named in ``argv``: its first word that is not an option."""
    for a in argv:
        if not a.startswith("-"):
            return a if a in COMMANDS else None
    return None


def _run(argv: list[str]) -> int:
    command = _command_in(argv)
    try:
        args = build_parser(command).parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a usage error (2), already printed
        return 0 if exc.code is None else exc.code if isinstance(exc.code, int) else 2
    try:
        return command_module(args.command).run(args)
    except KeyboardInterrupt:
        print("roadclass: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        raise
    except (ValueError, OSError, ImportError) as exc:  # errors the user can fix: one line
        print(f"roadclass: error: {exc}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); the exit code.

    A closed standard output (``roadclass validate | head -1``) ends the program quietly
    with exit code 1, as the Python documentation recommends for SIGPIPE (signal module,
    "Note on SIGPIPE"): the rest of the output goes to ``os.devnull``.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        rc = _run(argv)
        sys.stdout.flush()  # a closed pipe shows here rather than at interpreter exit
        return rc
    except BrokenPipeError:
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):  # stdout without a file descriptor (tests)
            pass
        return 1
