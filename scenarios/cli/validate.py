"""``roadclass validate [SCENARIO] [--seed N ...] [--buffer-s S] [--variant V] [--quick] [--out DIR]
[--quiet]``: run a scenario with its runner (``validation.runners``), print the summary,
write ``OUT/<scenario>.json``.  ``--quick`` runs the scenario's small subset (its
``[quick]`` table) with runners that take a ``quick`` option (``realistic``); for the
others it is an error.  Exit code 1 when a scored target of the scenario fails
(curves and hills scenarios score targets; profile scenarios report accuracy only)."""
from __future__ import annotations


def add_arguments(parser) -> None:
    parser.add_argument("scenario", nargs="?", default="paper_a_to_h",
                        help="built-in name or TOML path (default: paper_a_to_h)")
    parser.add_argument("--seed", type=int, action="append", help="seed (repeatable); default: the scenario's")
    parser.add_argument("--buffer-s", type=float, dest="buffer_s", help="buffer length [s] (profile scenarios)")
    parser.add_argument("--variant", help="estimator variant (profile scenarios)")
    parser.add_argument("--quick", action="store_true",
                        help="the scenario's small subset (runners with a quick option: realistic)")
    parser.add_argument("--knowledge", choices=("nominal", "hold", "calibrated"),
                        help="realistic scenarios: what the estimator knows -- nominal (default), hold (the "
                             "real-bike options), calibrated (bike and contact length fitted on a tuning seed)")
    parser.add_argument("--out", default="out", help="output folder (default: out)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args) -> int:
    import inspect
    from pathlib import Path

    from roadclass.scenarios.jsonio import write_json
    from roadclass.scenarios.validation.config import load_scenario
    from roadclass.scenarios.validation.runners import RUNNERS, runner

    cfg = load_scenario(args.scenario)
    kind = cfg["kind"]
    options = {}
    for opt in ("buffer_s", "variant"):
        if getattr(args, opt) is not None:
            if kind != "profile":
                raise ValueError(f"--{opt.replace('_', '-')} applies to profile scenarios only; "
                                 f"{cfg['name']!r} is of kind {kind!r}")
            options[opt] = getattr(args, opt)
    try:
        run_scenario = runner(kind)
    except ValueError as exc:
        raise ValueError(f"scenario {cfg['name']!r}: {exc}") from None
    if args.quick:
        if "quick" not in inspect.signature(run_scenario).parameters:
            quick_kinds = [k for k in RUNNERS if "quick" in inspect.signature(runner(k)).parameters]
            raise ValueError(f"--quick: the runner of {cfg['name']!r} (kind {kind!r}) has no quick subset; "
                             f"kinds with one: {', '.join(quick_kinds) or 'none'}")
        options["quick"] = True
    if args.knowledge is not None:
        if kind != "realistic":
            raise ValueError(f"--knowledge applies to realistic scenarios only; {cfg['name']!r} is of kind {kind!r}")
        from roadclass.scenarios.validation import realistic_runner

        scn = realistic_runner.RealisticScenario.from_config(cfg)
        options.update(realistic_runner.knowledge_run_args(args.knowledge, scn))
    result = run_scenario(cfg, seeds=args.seed, out=Path(args.out), progress=not args.quiet, **options)
    print(result.summary())
    path = write_json(result.to_dict(), Path(args.out) / f"{cfg['name']}.json")
    print(f"wrote {path}")
    return 1 if getattr(result, "passed", True) is False else 0
