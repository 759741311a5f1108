"""The roadclass command line: the command table, parsing, ``--version``, help texts
without RST markup, exit code 2 for errors the user can fix, and which modules a
``--help`` loads (numerical libraries only when a command runs)."""
from __future__ import annotations

import importlib
import json
import re
import subprocess
import sys
import tomllib
import types
from pathlib import Path

import pytest

from roadclass.scenarios.cli import COMMANDS, build_parser, main

REPO = Path(__file__).resolve().parents[3]
CLI_DIR = REPO / "scenarios" / "cli"
HEAVY = ("numpy", "scipy", "matplotlib", "control", "asammdf")

#: RST / Sphinx markup that must not reach a terminal: ``literal``, :role:`x`, `link`_,
#: directives, **strong**.
MARKUP = re.compile(r"``|:[a-z]+:`|`[^`\n]+`_|^\s*\.\. \w|\*\*\w", re.MULTILINE)


def _run(argv, capsys):
    capsys.readouterr()
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


# ------------------------------------------------------------------------ the command table
def test_every_command_module_is_in_the_table_and_follows_the_pattern():
    modules = {p.stem for p in CLI_DIR.glob("*.py") if p.stem not in ("__init__", "__main__")}
    assert {m.rsplit(".", 1)[1] for m, _ in COMMANDS.values()} == modules
    for name, (module, help_text) in COMMANDS.items():
        assert module == f"roadclass.scenarios.cli.{name.replace('-', '_')}"
        mod = importlib.import_module(module)
        assert callable(mod.add_arguments) and callable(mod.run), name
        assert help_text and "\n" not in help_text


def test_the_documented_commands_are_there():
    assert set(COMMANDS) == {"demo", "validate", "sweep-buffer", "sweep", "regress", "report", "simulate",
                             "analyze", "fleet", "calibrate"}


# ------------------------------------------------------------------------ parsing
def test_parsing_of_each_command():
    a = build_parser("validate").parse_args(["validate", "curvy_road", "--seed", "3", "--seed", "4",
                                             "--out", "o", "--quiet"])
    assert (a.command, a.scenario, a.seed, a.out, a.quiet, a.buffer_s, a.variant) == \
        ("validate", "curvy_road", [3, 4], "o", True, None, None)
    a = build_parser("validate").parse_args(["validate"])
    assert (a.scenario, a.out, a.seed, a.quiet) == ("paper_a_to_h", "out", None, False)
    a = build_parser("sweep-buffer").parse_args(["sweep-buffer", "--buffers", "0.5", "2", "--variant", "ml"])
    assert (a.scenario, a.buffers, a.variant) == ("paper_a_to_h", [0.5, 2.0], "ml")
    a = build_parser("sweep").parse_args(["sweep", "default", "--workers", "2"])
    assert (a.file, a.workers, a.out) == ("default", 2, None)
    a = build_parser("regress").parse_args(["regress", "--update-baseline"])
    assert (a.run_dir, a.update_baseline, a.quick) == (None, True, False)
    a = build_parser("report").parse_args(["report", "--seed", "7", "8", "--seed", "9"])
    assert a.seed == [7, 8, 9]
    a = build_parser("demo").parse_args(["demo"])
    assert (a.out, a.seed) == ("out", 2024)
    a = build_parser("simulate").parse_args(["simulate", "--out", "r.csv"])
    assert (a.ride, a.out, a.truth) == (None, "r.csv", None)
    a = build_parser("analyze").parse_args(["analyze", "log.csv", "--out", "o", "--map", "speed=V[km/h]",
                                            "--map", "roll=R[deg]", "--no-timestamps"])
    assert (a.log, a.map, a.no_timestamps, a.variant, a.buffer_s) == \
        ("log.csv", ["speed=V[km/h]", "roll=R[deg]"], True, "auto", 1.0)


def test_a_command_parser_is_built_only_for_the_named_command():
    p = build_parser()
    with pytest.raises(SystemExit):  # validate's arguments are not known without its module
        p.parse_args(["validate", "--seed", "1"])


# ------------------------------------------------------------------------ --version
def test_version_is_the_installed_distributions(capsys):
    version = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"]
    rc, out, err = _run(["--version"], capsys)
    assert (rc, out, err) == (0, f"roadclass {version}\n", "")


# ------------------------------------------------------------------------ help texts
@pytest.mark.parametrize("argv", [[]] + [[name] for name in COMMANDS], ids=lambda a: a[0] if a else "top")
def test_help_has_no_rst_markup(argv, capsys):
    rc, out, err = _run([*argv, "--help"], capsys)
    assert rc == 0 and err == ""
    assert out.startswith("usage: roadclass")
    assert MARKUP.findall(out) == [], out
    if argv:
        assert COMMANDS[argv[0]][1].split()[0] in out  # the one-line help is the description
    else:
        assert all(name in out for name in COMMANDS)


def test_the_markup_pattern_finds_markup():
    for text in ("see ``x``", ":func:`f`", "a `link`_", ".. note:: x", "**bold**"):
        assert MARKUP.search(text), text
    for text in ("speed=VehSpd[km/h]", "out/report.html and .pdf", "Fig. 3/4/6", "--buffer-s BUFFER_S"):
        assert not MARKUP.search(text), text


# ------------------------------------------------------------------------ exit codes
def test_usage_errors_exit_2(capsys):
    rc, out, err = _run([], capsys)
    assert rc == 2 and "required: COMMAND" in err
    rc, _, err = _run(["no-such-command"], capsys)
    assert rc == 2 and "invalid choice: 'no-such-command'" in err
    rc, _, err = _run(["validate", "--no-such-option"], capsys)
    assert rc == 2 and "roadclass: error: unrecognized arguments: --no-such-option" in err
    rc, _, err = _run(["sweep-buffer", "--buffers", "one"], capsys)
    assert rc == 2 and "invalid float value: 'one'" in err


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("roadclass: error: "), err
    return lines[0]


def test_errors_the_user_can_fix_exit_2_with_one_line(tmp_path, capsys):
    rc, out, err = _run(["validate", "no_such_scenario", "--out", tmp_path], capsys)
    assert rc == 2 and out == "" and "no_such_scenario" in _one_error_line(err)
    rc, out, err = _run(["validate", "curvy_road", "--variant", "ml", "--out", tmp_path], capsys)
    assert rc == 2 and "--variant applies to profile scenarios only" in _one_error_line(err)
    rc, out, err = _run(["sweep-buffer", "curvy_road", "--out", tmp_path], capsys)
    assert rc == 2 and "not 'profile'" in _one_error_line(err)
    rc, out, err = _run(["sweep", tmp_path / "missing.toml", "--out", tmp_path], capsys)
    assert rc == 2 and "missing.toml" in _one_error_line(err)
    rc, out, err = _run(["regress", tmp_path, "--quick"], capsys)
    assert rc == 2 and "RUN_DIR or --quick" in _one_error_line(err)
    rc, out, err = _run(["analyze", tmp_path / "missing.csv", "--out", tmp_path / "o", "--quiet"], capsys)
    assert rc == 2 and "missing.csv" in _one_error_line(err)
    rc, out, err = _run(["simulate", "--out", tmp_path / "ride.txt"], capsys)
    assert rc == 2 and "unknown log format" in _one_error_line(err)
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []  # no file written by a failed command


def test_unknown_scenario_kind_names_the_known_ones(tmp_path, capsys):
    bad = tmp_path / "odd.toml"
    bad.write_text('name = "odd"\nkind = "boats"\n')
    rc, out, err = _run(["validate", bad, "--out", tmp_path / "o"], capsys)
    line = _one_error_line(err)
    assert rc == 2 and "'boats'" in line and all(k in line for k in ("profile", "curves", "hills"))


# ------------------------------------------------------------------------ imports
def _modules_after(code: str) -> dict:
    probe = (f"import json, sys\n{code}\n"
             f"print(json.dumps({{m: m in sys.modules for m in {HEAVY!r}}}))")
    res = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_building_every_parser_imports_no_numerical_library():
    loaded = _modules_after("from roadclass.scenarios.cli import COMMANDS, build_parser\n"
                            "for name in COMMANDS:\n    build_parser(name)")
    assert not any(loaded.values()), loaded


@pytest.mark.parametrize("command", ["analyze", "validate", "sweep", "report"])
def test_command_help_imports_no_numerical_library(command):
    loaded = _modules_after("import contextlib, io\nfrom roadclass.scenarios.cli import main\n"
                            f"with contextlib.redirect_stdout(io.StringIO()):\n    rc = main([{command!r}, '--help'])\n"
                            "assert rc == 0")
    assert not any(loaded.values()), loaded


@pytest.mark.slow
def test_the_probe_sees_an_import():
    """The import check can fail: running a command's library code loads numpy."""
    loaded = _modules_after("import roadclass.scenarios.validation.runners as r\nr.runner('profile')")
    assert loaded["numpy"]


def test_library_code_does_not_import_the_cli():
    pattern = re.compile(r"^\s*((from|import)\s+roadclass\.scenarios\.cli\b"
                         r"|from\s+roadclass\.scenarios\s+import\s+[^\n]*\bcli\b)", re.MULTILINE)
    assert pattern.search("    from roadclass.scenarios import cli\n")  # the pattern can find one
    offenders = [str(p.relative_to(REPO)) for room in ("models", "estimators", "scenarios", "reports")
                 for p in (REPO / room).rglob("*.py")
                 if CLI_DIR not in p.parents and pattern.search(p.read_text(encoding="utf-8"))]
    assert offenders == []


def test_main_module_runs_the_cli():
    res = subprocess.run([sys.executable, "-m", "roadclass.scenarios.cli", "--version"], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0 and res.stdout.startswith("roadclass ") and res.stderr == ""


# ------------------------------------------------------------------------ validate's exit code
class _FakeResult:
    def __init__(self, passed):
        self.passed = passed

    def summary(self):
        return "PASS" if self.passed else "FAIL"

    def to_dict(self):
        return {"passed": self.passed}


@pytest.mark.parametrize("passed, code", [(True, 0), (False, 1)])
def test_validate_exits_1_when_a_scored_target_fails(tmp_path, capsys, monkeypatch, passed, code):
    from roadclass.scenarios.validation import runners

    fake = types.ModuleType("fake_runner_for_tests")
    fake.run = lambda cfg, seeds=None, out=None, progress=True: _FakeResult(passed)
    monkeypatch.setitem(sys.modules, fake.__name__, fake)
    monkeypatch.setitem(runners.RUNNERS, "fake", f"{fake.__name__}:run")
    scenario = tmp_path / "fake.toml"
    scenario.write_text('name = "fakescn"\nkind = "fake"\n')
    rc, out, err = _run(["validate", scenario, "--out", tmp_path / "o"], capsys)
    assert (rc, err) == (code, "")
    assert out.splitlines()[0] == ("PASS" if passed else "FAIL")
    assert json.loads((tmp_path / "o" / "fakescn.json").read_text()) == {"passed": passed}


def test_validate_knowledge_reaches_the_realistic_runner(tmp_path, capsys, monkeypatch):
    """--knowledge hands the realistic runner the arguments of realistic_runner.KNOWLEDGE
    (hold: the real-bike options with each world's travel sensors; calibrated: also the
    calibrated vehicle and the fitted contact length); other kinds refuse it."""
    from roadclass.scenarios.validation import realistic_runner, runners

    seen = {}

    def fake_run(cfg, seeds=None, out=None, progress=True, quick=False, **kw):
        seen.update(kw)
        return _FakeResult(True)

    fake = types.ModuleType("fake_realistic_for_tests")
    fake.run = fake_run
    monkeypatch.setitem(sys.modules, fake.__name__, fake)
    monkeypatch.setitem(runners.RUNNERS, "realistic", f"{fake.__name__}:run")
    rc, _, err = _run(["validate", "realistic", "--knowledge", "calibrated", "--out", tmp_path], capsys)
    assert (rc, err) == (0, "")
    assert seen["vehicle_knowledge"] == "calibrated" and seen["profile_options"]["contact_length"] == "fitted"
    assert seen["profile_options"]["absolute_travel"] == "world" and seen["profile_options"]["validity"]
    seen.clear()
    assert _run(["validate", "realistic", "--knowledge", "nominal", "--out", tmp_path], capsys)[0] == 0
    assert seen == {}
    rc, _, err = _run(["validate", "curvy_road", "--knowledge", "hold", "--out", tmp_path], capsys)
    assert rc == 2 and "--knowledge applies to realistic scenarios only" in _one_error_line(err)
    assert set(realistic_runner.KNOWLEDGE) == {"nominal", "hold", "calibrated"}
