"""curvy_road and mountain_road through the CLI: every target with its threshold.

The scenarios' seeds 101-103 are accuracy seeds; the estimator thresholds (roll_on,
roll_off, slope_variability) were chosen with seeds 1-3, which no test uses.  The exact
(noise-free) curvy_road run is deterministic and was visible while tuning.
"""
import json
import math

import pytest

from roadclass.scenarios.cli import main
from roadclass.scenarios.validation.config import load_scenario
from roadclass.scenarios.validation import paper, targets
from roadclass.scenarios.validation.curve_runner import run


@pytest.fixture(scope="module")
def curvy(tmp_path_factory):
    out = tmp_path_factory.mktemp("curvy")
    assert main(["validate", "curvy_road", "--out", str(out), "--quiet"]) == 0
    return json.loads((out / "curvy_road.json").read_text())


@pytest.fixture(scope="module")
def mountain(tmp_path_factory):
    out = tmp_path_factory.mktemp("mountain")
    assert main(["validate", "mountain_road", "--out", str(out), "--quiet"]) == 0
    return json.loads((out / "mountain_road.json").read_text())


def _targets(d, run_label):
    return {t["name"]: t for t in d["targets"] if t["run"] == run_label}


def test_curvy_road_all_targets_pass(curvy):
    failed = [t for t in curvy["targets"] if not t["passed"]]
    assert not failed, failed
    assert curvy["seeds"] == [101, 102, 103]


def test_curvy_road_detects_14_of_14_without_false_detections(curvy):
    for run_ in curvy["runs"]:
        assert run_["detected"] == run_["n_true"] == paper.N_CURVES, run_["label"]
        assert run_["false"] == 0, run_["false_list"]
        assert run_["n_small"] > 20  # the bends and lane changes were candidates and were dropped


def test_curvy_road_exact_accuracy(curvy):
    exact = curvy["runs"][0]
    assert exact["label"] == "exact"
    tg = targets.CURVES
    for c in exact["curves"]:
        assert abs(c["radius_err"]) <= tg["radius_rel"], c["label"]
        assert c["radius_err"] > 0  # the clothoid overestimation (Sec. 6.1)
        assert abs(c["angle_err"]) <= tg["angle_rel"]
        assert abs(c["curviness_err"]) <= tg["curviness_rel"]
    assert len(exact["segments"]) == len(paper.FIG11_CURVINESS_RAD)
    for s in exact["segments"]:
        assert abs(s["err"]) <= tg["segment_curviness_rel"]
    # the twin's true road curviness is close to the paper's Fig. 11
    truth = [round(s["curviness_true"]) for s in exact["segments"]]
    assert truth == list(paper.FIG11_CURVINESS_RAD)


def test_curvy_road_noise_and_bias_reported(curvy):
    rep = [t for t in curvy["report"] if t["run"].startswith("noise seed")]
    assert len(rep) == 4 * 3
    for t in rep:  # 0.5 deg roll noise and 1 deg roll bias
        assert t["measured"] < targets.CURVES_NOISY[t["name"]], t


@pytest.mark.slow
def test_mountain_road_all_targets_pass(mountain):
    failed = [t for t in mountain["targets"] if not t["passed"]]
    assert not failed, failed
    true = _targets(mountain, "true slope")
    assert true["|h_p / h_p_true - 1|"]["measured"] <= targets.HILLS["true_slope_rel"]
    for seed in (101, 102, 103):
        k = _targets(mountain, f"kalman seed {seed}")
        assert k["|h_p / h_p_true - 1|"]["measured"] <= targets.HILLS["kalman_rel"]
        assert k["|h_n / h_n_true - 1|"]["measured"] <= targets.HILLS["kalman_rel"]


def test_mountain_road_noise_inflates_both_gains(mountain):
    runs = {r["label"]: r for r in mountain["runs"]}
    g = runs["true slope"]["gains"]
    assert g["h_p_true"] == pytest.approx(paper.H_P_M) and g["h_n_true"] == pytest.approx(paper.H_N_M)
    prev = 0.0
    for sd in ("0.5", "1", "2"):
        n = runs[f"true slope + {sd} deg noise"]["gains"]
        infl = n["h_p"] - g["h_p_true"]
        assert infl > prev  # grows with the noise
        assert -(n["h_n"] - g["h_n_true"]) > 0
        prev = infl
    # closed form of the inflation (half-normal mean per metre)
    for t in mountain["report"]:
        if t["name"].startswith("slope noise"):
            assert t["measured"] == pytest.approx(t["threshold"], rel=targets.HILLS_NOISE_CLOSED_FORM_REL)
    assert runs["raw slope"]["gains"]["h_p"] > targets.HILLS_RAW_FACTOR * g["h_p_true"]


def test_unknown_option_is_a_type_error():
    with pytest.raises(TypeError, match="buffer_s"):
        run(load_scenario("curvy_road"), buffer_s=1.0)


def test_unknown_target_key_is_an_error():
    with pytest.raises(ValueError, match="radius_rell"):
        run({**load_scenario("curvy_road"), "targets": {"radius_rell": 0.1}}, seeds=[101], progress=False)


def test_wrong_kind_and_bad_section():
    cfg = load_scenario("curvy_road")
    with pytest.raises(ValueError, match="kind"):
        run({**cfg, "kind": "profile"})
    with pytest.raises(ValueError, match="rider"):
        run({**cfg, "rider": {"top_speed": 3.0}})


def test_summary_is_a_table():
    cfg = load_scenario("curvy_road")
    res = run(cfg, seeds=[101], progress=False)
    text = res.summary()
    assert "R_min" in text and "C per km" in text and text.strip().endswith("PASS")
    assert math.isfinite(res.to_dict()["targets"][2]["measured"])
