"""Accuracy of the road profile estimator on the paper's scenario -- the way a user of
the testbench checks it.

Seeds 201-203 were never used while developing the estimator (tuning: 100-107;
held-out validation reported in the closing notes: 1-5 and 11-20).  The thresholds and
the held-out measurements they sit below are in scenarios/validation/targets.py (read
here and by the report).
"""
import json

import numpy as np
import pytest

from roadclass.scenarios.cli import main
from roadclass.scenarios.validation.config import load_scenario
from roadclass.scenarios.validation.metrics import class_scores, confusion_matrix, format_confusion, reaction_times, wilson_interval
from roadclass.scenarios.validation.profile_runner import ProfileScenario, run, score_ride, simulate_ride
from roadclass.scenarios.validation import targets

SEEDS = [201, 202, 203]


@pytest.fixture(scope="module")
def rides():
    scn = ProfileScenario.from_config(load_scenario("paper_a_to_h"))
    model = scn.model()
    return scn, model, [simulate_ride(scn, s, model) for s in SEEDS]


def pooled(rides, variant, buffer_s):
    scn, model, rs = rides
    res = [score_ride(r, buffer_s, variant, scn.sensors, model) for r in rs]
    cm = np.sum([np.array(r["confusion"]) for r in res], axis=0)
    return class_scores(cm), res


@pytest.mark.slow
@pytest.mark.parametrize("target", targets.PROFILE_ACCURACY, ids=lambda t: f"{t.variant}-{t.buffer_s:g}s")
def test_accuracy_on_paper_scenario(rides, target):
    sc, res = pooled(rides, target.variant, target.buffer_s)
    assert sc.accuracy >= target.min_accuracy, (target, sc.accuracy)
    assert sc.max_class_error <= target.max_class_error
    for r in res:  # every buffer is accounted for
        n_cls = int(np.sum(r["confusion"]))
        assert n_cls + sum(r["unclassified"].values()) == r["n_buffers"]
        d = r["class_distance_est_m"]
        assert d["total"] == pytest.approx(sum(v for k, v in d.items() if k != "total"))


@pytest.mark.slow
def test_accuracy_on_shaping_filter_roads():
    """A road the estimator was not developed on (white noise through a filter)."""
    res = run(load_scenario("shaping_filter_a_to_h"), seeds=SEEDS, progress=False, variant="ml")
    assert res.variants["ml"]["accuracy"] >= targets.SHAPING_FILTER_ML_ACCURACY


@pytest.mark.slow
def test_distance_per_class_estimate_vs_truth(rides):
    _, res = pooled(rides, "ml", 1.0)
    for r in res:
        est, true = r["class_distance_est_m"], r["class_distance_true_m"]
        for c in "ABCDEFGH":
            assert est[c] == pytest.approx(true[c], rel=targets.DISTANCE_REL, abs=targets.DISTANCE_ABS_M), c


def test_cli_validate_writes_labelled_json(tmp_path, capsys):
    assert main(["validate", "paper_a_to_h", "--seed", "201", "--variant", "ml", "--out", str(tmp_path),
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "rows = true class, columns = predicted class" in out and "predicted class →" in out
    data = json.loads((tmp_path / "paper_a_to_h.json").read_text())
    assert data["confusion_axes"].startswith("rows = true class")
    assert data["labels"] == list("ABCDEFGH")
    agg = data["variants"]["ml"]
    assert np.array(agg["confusion"]).shape == (8, 8) and 0 <= agg["ci95"][0] <= agg["accuracy"] <= agg["ci95"][1]


@pytest.mark.slow
def test_cli_sweep_buffer(tmp_path):
    assert main(["sweep-buffer", "--seed", "201", "--buffers", "0.5", "2", "--variant", "ml", "--out",
                 str(tmp_path), "--quiet"]) == 0
    data = json.loads((tmp_path / "paper_a_to_h_buffer_sweep.json").read_text())
    assert [r["buffer_s"] for r in data["rows"]] == [0.5, 2.0]
    assert all(r["reaction_time_mean_s"] is not None for r in data["rows"])


def test_cli_errors(tmp_path, capsys):
    assert main(["validate", "no_such_scenario", "--out", str(tmp_path)]) == 2
    assert "built-in" in capsys.readouterr().err
    assert main(["validate", "paper_a_to_h", "--variant", "best", "--seed", "1", "--out", str(tmp_path),
                 "--quiet"]) == 2
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nkind = "profile"\nclasses = ["A", "Q"]\n')
    assert main(["validate", str(bad), "--out", str(tmp_path)]) == 2
    assert "unknown road class" in capsys.readouterr().err


def test_scenario_rejects_unknown_keys():
    with pytest.raises(ValueError, match="unknown key"):
        ProfileScenario.from_config({"name": "x", "kind": "profile", "bufer_s": 2.0})


# --- metrics, against hand-computed values -------------------------------------------
def test_confusion_axes_and_scores():
    cm = confusion_matrix(["A", "A", "B", "C", None], ["A", "B", "B", "A", "A"])
    assert cm[0, 0] == 1 and cm[0, 1] == 1 and cm[1, 1] == 1 and cm[2, 0] == 1 and cm.sum() == 4
    sc = class_scores(cm)
    assert sc.accuracy == 0.5 and sc.max_class_error == 2
    assert sc.recall["A"] == 0.5 and sc.precision["A"] == 0.5 and sc.precision["B"] == 0.5
    assert "predicted ↓" in format_confusion(cm, layout="paper")


def test_wilson_interval_reference():
    # Wilson 95 % interval for 99/100: (0.9455, 0.9982) (Newcombe 1998 method 3)
    lo, hi = wilson_interval(99, 100)
    assert lo == pytest.approx(0.9455, abs=1e-4) and hi == pytest.approx(0.9982, abs=1e-4)


def test_reaction_times():
    rt = reaction_times([10.0, 20.0], ["B", "C"], [9.99, 10.99, 11.99, 20.99, 21.99],
                        ["A", "A", "B", "B", "C"])
    assert rt == [pytest.approx(1.99), pytest.approx(1.99)]


def test_profile_options_rejected_for_other_kinds(tmp_path, capsys):
    assert main(["validate", "curvy_road", "--variant", "ml", "--out", str(tmp_path), "--quiet"]) == 2
    assert "profile scenarios only" in capsys.readouterr().err


@pytest.mark.parametrize("k,n", [(0, 7), (800, 800), (8000, 8000), (1, 1), (3, 10)])
def test_wilson_interval_contains_the_estimate(k, n):
    lo, hi = wilson_interval(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
