"""Issue 9's targets in the reality twin, on the run of the report's Robustness
section with the most the estimator knows (its last configuration,
``realistic_runner.KNOWLEDGE["calibrated"]``: the bike, the tyre contact length, the
tyre model and the seal friction calibrated on tuning seed 9201, the sensors' filter
from their spec, the real-bike options): the whole ``realistic`` scenario -- held-out seeds 9101-9102, every effect
alone and all together, the A-H ramp and the constant-speed track pooled -- with the
variant ``roadclass analyze`` picks for the sensor set (``"ml"`` on the deflections,
``"robust"`` on an IMU alone).  Each cell is computed on its own, so these are the
numbers of the report's targets table.

A target that is not reached is marked ``xfail(strict=True)`` with the measured
number: the test fails the day it passes, so the mark cannot outlive the shortfall.
The thresholds are the issue's (``targets.REALISTIC``) and ours for the IMU
(``targets.REALISTIC_IMU``), not lowered to what was measured.
"""
from __future__ import annotations

import dataclasses

import pytest

from roadclass.scenarios.validation import realistic_runner, targets
from roadclass.scenarios.validation.config import load_scenario
from roadclass.scenarios.validation.report_runner import SCENARIOS, pool_tracks

pytestmark = pytest.mark.slow

EFFECTS = realistic_runner.EFFECTS
#: Targets measured short of the threshold on this run (item -> what was measured), the
#: deflections with "ml" and the IMU with "robust"; an item is an effect's name,
#: "ideal" or a key of the all-effects targets.
SHORT_DEFLECTIONS: dict = {}
SHORT_IMU: dict = {}


@pytest.fixture(scope="module")
def cells():
    scn = realistic_runner.RealisticScenario.from_config(load_scenario(SCENARIOS["robustness"]))
    scn = dataclasses.replace(scn, variants=("ml", "robust"),
                              sensor_sets={k: v for k, v in scn.sensor_sets.items() if k in ("deflections", "imu")})
    kw = realistic_runner.knowledge_run_args("calibrated", scn)
    kw["calibration_scenario"] = load_scenario(SCENARIOS["robustness"])
    res = realistic_runner.run(scn, progress=False, **kw)
    out = {}
    for r in res.rows:
        out.setdefault((r["world"], r["variant"], r["sensor_set"]), []).append(r)
    return {k: pool_tracks(v) for k, v in out.items()}


def _mark(short: dict, item: str):
    if item in short:
        return pytest.mark.xfail(strict=True, reason=f"not reached: {short[item]} measured")
    return ()


ALL_ITEMS = ("all_accuracy", "all_classified", "all_errors_2plus")


#: sensor set -> (the variant analyze picks, the targets, what is short of them)
SETS: dict = {"deflections": ("ml", targets.REALISTIC, SHORT_DEFLECTIONS),
              "imu": ("robust", targets.REALISTIC_IMU, SHORT_IMU)}


def _cases(items) -> list:
    return [pytest.param(sname, i, marks=_mark(short, i), id=f"{sname}-{i}")
            for sname, (_, _, short) in SETS.items() for i in items]


@pytest.mark.parametrize("sname, world", _cases(EFFECTS))
def test_each_effect_alone(cells, sname, world):
    variant, tgt, _ = SETS[sname]
    assert cells[(world, variant, sname)]["accuracy"] >= tgt["each_accuracy"]


@pytest.mark.parametrize("sname, world", _cases(["ideal"]))
def test_ideal_world(cells, sname, world):
    variant, tgt, _ = SETS[sname]
    assert cells[(realistic_runner.WORLD_IDEAL, variant, sname)]["accuracy"] >= tgt["ideal_accuracy"]


@pytest.mark.parametrize("sname, what", _cases(ALL_ITEMS))
def test_all_effects(cells, sname, what):
    variant, tgt, _ = SETS[sname]
    c = cells[(realistic_runner.WORLD_ALL, variant, sname)]
    if what == "all_accuracy":
        assert c["accuracy"] >= tgt[what]
    elif what == "all_classified":
        assert c["share_classified"] >= tgt[what]
    else:
        assert c["errors_2plus"] <= tgt[what]
