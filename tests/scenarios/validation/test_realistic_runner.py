"""The realistic scenario family (issue 9 part 2): the scenario file, the runner's output
and the ideal twin against the linear world.

Seeds: the scenario's validation seeds (9101, 9102) and tuning seeds (9201-9208) are
named in scenarios/validation/realistic.toml; these tests use 9101 (the quick subset)
and 9301-9302 (the ideal-vs-linear comparison), none of which the linear validation or
any tuning uses.  No test asserts the issue's targets for the realistic worlds (97 %,
98 %): they are not met before the estimator work of part 3, and the measured numbers
are reported by ``roadclass validate realistic`` instead.

Measured before part 3 (default scenario, seeds 9101-9102, 1 s buffers, the paper's
bike; accuracy % of classified buffers, spring deflections, A-H ramp / constant speeds;
100 % of the distance classified everywhere; the full table with IMU and both sensor
sets, bias and 2+ errors is the runner's summary):

==================  ==========  ==========  ==========  ==========
world               paper       improved    ml          robust
==================  ==========  ==========  ==========  ==========
ideal               91.8/87.3   95.5/97.3   99.9/99.8   98.1/98.8
contact_patch       85.0/85.6   86.1/90.0   70.5/79.4   70.2/78.8
lift_off            83.8/78.3   88.2/88.5   84.9/79.6   83.9/78.1
end_stops           87.6/82.7   92.1/90.4   98.4/93.5   94.9/93.5
sensor_errors       92.5/88.1   93.6/94.6   98.0/96.0   96.8/95.8
all                 74.5/70.6   78.4/80.6   60.6/71.0   58.4/69.8
==================  ==========  ==========  ==========  ==========
"""
import dataclasses
import json

import numpy as np
import pytest

from roadclass.models import iso8608
from roadclass.models.twin.params import EFFECTS, TwinParams
from roadclass.scenarios.cli import main
from roadclass.scenarios.validation import profile_runner, targets
from roadclass.scenarios.validation.config import load_scenario
from roadclass.scenarios.validation.metrics import wilson_interval
from roadclass.scenarios.validation.realistic_runner import (RealisticScenario, pooled_scores, ramp_rides, run,
                                                             world_params)
from roadclass.scenarios.validation.profile_runner import profile_track
from roadclass.scenarios.validation.runners import runner

ROW_KEYS = {"world", "track", "variant", "sensor_set", "sensors", "accuracy", "ci95", "n", "share_classified",
            "bias_classes", "errors_2plus", "max_class_error", "recall", "precision", "confusion",
            "unclassified", "n_buffers", "distance_m", "share_bounded", "bounds"}


def scenario(**overrides) -> RealisticScenario:
    cfg = load_scenario("realistic")
    cfg.update(overrides)
    return RealisticScenario.from_config(cfg)


# ------------------------------------------------------------------- scenario file
def test_scenario_file_validates_and_lists_every_effect():
    scn = scenario()
    assert scn.worlds() == ["ideal", *EFFECTS, "all"]
    assert set(scn.sensor_sets) == {"deflections", "imu", "both"}
    assert set(scn.sensor_sets["both"]) == {"defl_front", "defl_rear", "acc_body", "pitch_rate"}
    assert scn.tracks == ("ramp", "constant")
    assert scn.quick_subset().seeds == (9101,)


def test_seeds_apart_from_tuning_and_from_the_linear_validation():
    scn = scenario()
    assert not set(scn.seeds) & set(scn.tuning_seeds)
    linear = load_scenario("paper_a_to_h")
    used = set(linear["seeds"]) | set(linear["tuning_seeds"]) | set(range(1, 21)) | {201, 202, 203}
    assert not (set(scn.seeds) | set(scn.tuning_seeds)) & used
    with pytest.raises(ValueError, match="tuning"):
        scenario(seeds=[9101, 9201])


def test_unknown_effect_is_an_error_naming_the_valid_ones():
    with pytest.raises(ValueError) as exc:
        scenario(effects=["contact_patch", "tyre_wobble"])
    msg = str(exc.value)
    assert "tyre_wobble" in msg
    for name in EFFECTS:
        assert name in msg


@pytest.mark.parametrize("overrides, word", [
    ({"colour": "red"}, "colour"),
    ({"sensor_sets": {"imu": ["acc_body", "yaw_rate"]}}, "yaw_rate"),
    ({"ramp": {"fs_internal": 4000.0}}, "fs_internal"),
    ({"constant": {"speeds": {"A": 2.0}}}, "v_min"),
    ({"constant": {"speeds": {"Z": 10.0}}}, "Z"),
    ({"tracks": ["ramp", "oval"]}, "oval"),
    ({"vehicle": "scooter"}, "scooter"),
    ({"payload": "elephant"}, "elephant"),
    ({"variants": ["ml", "magic"]}, "magic"),
])
def test_bad_scenario_keys_are_errors_naming_them(overrides, word):
    with pytest.raises(ValueError, match=word):
        scenario(**overrides)


def test_kind_realistic_is_registered():
    assert runner("realistic") is run


def test_worlds_are_the_twins_effects():
    base = TwinParams()
    assert world_params("ideal", base) == TwinParams.with_effects(base=base)
    assert world_params("lift_off", base).tyre.unilateral is True
    assert world_params("ideal", base).tyre.unilateral is False
    assert world_params("all", base) == base
    with pytest.raises(ValueError, match="contact_patch"):
        world_params("wobble", base)


# ------------------------------------------------------------------------ scoring
def _score_dict(cm, unclassified=0, dist=None):
    """A per-ride dict in the format of profile_runner.score_ride."""
    cm = np.asarray(cm)
    n = int(cm.sum())
    d = dist or {c: 0.0 for c in iso8608.ROAD_CLASSES}
    d = {**d, "unclassified": 10.0 * unclassified}
    d["total"] = sum(d.values())
    return {"confusion": cm.tolist(), "accuracy": float(np.trace(cm) / n), "unclassified":
            {"too few bands": unclassified} if unclassified else {}, "reaction_time_s": {},
            "class_distance_est_m": d, "class_distance_true_m": dict(d), "estimate_s": 0.0,
            "n_buffers": n + unclassified}


def test_pooled_scores_by_hand():
    # 3 A read A, 1 A read C (+2 classes), 1 C read B (-1 class); 1 unclassified buffer
    cm = np.zeros((8, 8), int)
    cm[0, 0], cm[0, 2], cm[2, 1] = 3, 1, 1
    dist = {c: 0.0 for c in iso8608.ROAD_CLASSES}
    dist.update(A=30.0, B=10.0, C=10.0)
    r = pooled_scores([_score_dict(cm, unclassified=1, dist=dist)])
    assert r["accuracy"] == pytest.approx(3 / 5)
    assert r["n"] == 5 and r["n_buffers"] == 6
    assert r["bias_classes"] == pytest.approx((2 - 1) / 5)
    assert r["errors_2plus"] == 1 and r["max_class_error"] == 2
    assert r["share_classified"] == pytest.approx(50.0 / 60.0)
    assert r["recall"]["A"] == pytest.approx(3 / 4) and r["recall"]["C"] == 0.0 and r["recall"]["D"] is None
    lo, hi = r["ci95"]
    assert (lo, hi) == pytest.approx(wilson_interval(3, 5))
    # two rides pool their counts and distances
    r2 = pooled_scores([_score_dict(cm, 1, dist), _score_dict(cm, 1, dist)])
    assert r2["n"] == 10 and r2["distance_m"]["total"] == pytest.approx(120.0)
    assert r2["accuracy"] == pytest.approx(3 / 5)


# --------------------------------------------------------------------- quick run
@pytest.fixture(scope="module")
def quick():
    return run(load_scenario("realistic"), quick=True, progress=False)


@pytest.mark.slow
def test_quick_run_has_every_cell_and_field(quick):
    scn = quick.scenario
    assert scn.worlds() == ["ideal", "contact_patch", "lift_off", "all"]
    assert len(quick.rows) == len(scn.worlds()) * len(scn.tracks) * len(scn.variants) * len(scn.sensor_sets)
    for r in quick.rows:
        assert ROW_KEYS <= set(r), ROW_KEYS - set(r)
        assert set(r["recall"]) == set(iso8608.ROAD_CLASSES)
        assert 0.0 <= r["share_classified"] <= 1.0
        lo, hi = r["ci95"]
        assert lo <= r["accuracy"] <= hi
        # every buffer is either scored or unclassified (with a reason)
        assert r["n"] + sum(r["unclassified"].values()) == r["n_buffers"]
        cm = np.array(r["confusion"])
        assert cm.sum() == r["n"]
        i, j = np.indices(cm.shape)
        assert r["errors_2plus"] == cm[np.abs(i - j) >= 2].sum()
    d = quick.to_dict()
    json.dumps(d)  # JSON-ready
    assert d["kind"] == "realistic" and d["worlds"] == scn.worlds()
    assert "contact_patch" in quick.summary() and "track constant" in quick.summary()


@pytest.mark.slow
def test_quick_run_distances_add_up(quick):
    e = TwinParams().tyre.speed_radius_error  # the all-effects world's wheel speed reads 1 + e high
    for r in quick.rows:
        dm = r["distance_m"]
        assert dm["classified"] + dm["unclassified"] == pytest.approx(dm["total"], rel=1e-12)
        assert sum(dm["per_class_est"].values()) == pytest.approx(dm["classified"], rel=1e-12)
        # the estimator's distance (speed x time) against the distance the front wheel ran
        factor = 1.0 + e if r["world"] == "all" else 1.0
        assert dm["total"] == pytest.approx(factor * dm["true"], rel=2e-3)
        # the true class distances: the classes driven
        assert sum(dm["per_class_true"].values()) == pytest.approx(dm["true"], rel=1e-12)


@pytest.mark.slow
def test_quick_run_ideal_world_reads_the_classes(quick):
    """The ideal twin on the constant-speed roads: every class driven is read (the
    linear world the estimator was built on)."""
    r = quick.row("ideal", "constant", "ml", "deflections")
    assert r["share_classified"] == 1.0
    assert r["errors_2plus"] == 0
    assert r["accuracy"] >= wilson_interval(r["n"] - 1, r["n"])[0]


def test_cli_validate_runs_a_realistic_scenario(tmp_path, capsys):
    toml = tmp_path / "tiny_realistic.toml"
    toml.write_text('name = "tiny_realistic"\nkind = "realistic"\nseeds = [9101]\neffects = []\n'
                    'together = false\ntracks = ["constant"]\nvariants = ["ml"]\n'
                    '[constant]\nduration_s = 4.0\nsettle_s = 1.0\nspeeds = { C = 20.0 }\n'
                    '[sensor_sets]\ndeflections = ["defl_front", "defl_rear"]\n')
    assert main(["validate", str(toml), "--out", str(tmp_path), "--quiet"]) == 0
    out = json.loads((tmp_path / "tiny_realistic.json").read_text())
    assert out["kind"] == "realistic" and out["worlds"] == ["ideal"]
    (row,) = out["rows"]
    assert row["n"] + sum(row["unclassified"].values()) == row["n_buffers"] >= 4
    assert "track constant" in capsys.readouterr().out


# ---------------------------------------------------------------- ideal = linear
@pytest.mark.slow
def test_ideal_twin_scores_as_the_linear_world(tmp_path):
    """On the paper's A-H ramp (100 s per class) with the same road and seeds, the twin
    with every effect off (through its CSV log) reads the buffers as the linear
    simulator's ride does: the same class in at least 99 % of the buffers, the same
    accuracy within the binomial interval of the linear count, and the linear
    validation's accuracy target ('ml', 1 s) holds for both."""
    seeds = [9301, 9302]
    scn = dataclasses.replace(scenario(ramp={"duration_s": 100.0}), seeds=tuple(seeds), tracks=("ramp",),
                              effects=(), together=False, variants=("ml",),
                              sensor_sets={"deflections": ("defl_front", "defl_rear")})
    ramp = scn.ramp_scenario()
    model = ramp.model()
    sensors = ("defl_front", "defl_rear")
    lin, tw, same, total = [], [], 0, 0
    for s in seeds:
        a = profile_runner.score_ride(profile_runner.simulate_ride(ramp, s, model), 1.0, "ml", sensors, model)
        road = profile_track(ramp, s, model.params.p)
        ((ride, _),) = ramp_rides(scn, "ideal", s, road, tmp_path)
        b = profile_runner.score_ride(ride, 1.0, "ml", sensors, model)
        assert len(a["timeline"]["pred"]) == len(b["timeline"]["pred"])
        assert a["timeline"]["true"] == b["timeline"]["true"]
        same += sum(x == y for x, y in zip(a["timeline"]["pred"], b["timeline"]["pred"]))
        total += len(a["timeline"]["pred"])
        lin.append(a)
        tw.append(b)
    assert same >= 0.99 * total, (same, total)
    cm_l = np.sum([r["confusion"] for r in lin], axis=0)
    n_l, k_l = int(cm_l.sum()), int(np.trace(cm_l))
    twin = pooled_scores(tw)
    target = next(t for t in targets.PROFILE_ACCURACY if (t.variant, t.buffer_s) == ("ml", 1.0))
    assert twin["n"] == n_l
    assert k_l / n_l >= target.min_accuracy
    assert twin["accuracy"] >= target.min_accuracy
    lo, hi = wilson_interval(k_l, n_l)
    assert lo <= twin["accuracy"] <= hi
    assert twin["max_class_error"] <= target.max_class_error
    # nothing unclassified but the last sample of each ride (800 s + 1 sample), as in the linear runner
    assert twin["unclassified"] == {"incomplete buffer": len(seeds)}
    assert twin["unclassified"] == profile_runner.aggregate(lin)["unclassified"]
    # and run() gives the same numbers for the ideal world
    row = run(scn, progress=False).row("ideal", "ramp", "ml", "deflections")
    assert (row["n"], row["accuracy"]) == (twin["n"], twin["accuracy"])


@pytest.mark.slow
def test_hold_options_with_the_worlds_travel_sensors_give_bounds():
    """``profile_options`` with ``absolute_travel = "world"``: each world's deflection
    channels as its sensors give them (the all-effects world: absolute travel).  The
    validity checks reject buffers; those with a bound are scored, and the bounded and
    classified shares never exceed the whole."""
    from roadclass.estimators.profile import hold_options
    from roadclass.models.twin.vehicles import vehicle
    opts = {**hold_options(vehicle("paper")[0]), "absolute_travel": "world"}
    res = run(load_scenario("realistic"), quick=True, progress=False, worlds=["ideal", "all"],
              profile_options=opts)
    rows = [r for r in res.rows if r["sensor_set"] == "deflections"]
    assert rows
    for r in rows:
        assert 0.0 <= r["share_bounded"] <= 1.0 - r["share_classified"] + 1e-12
        assert 0 <= r["bounds"]["right"] <= r["bounds"]["n"] <= sum(r["unclassified"].values())
    # the all-effects world rides into the stops on G and H: some buffers are bounded
    assert sum(r["bounds"]["n"] for r in rows if r["world"] == "all") > 0
    imu = [r for r in res.rows if r["sensor_set"] == "imu"]
    assert all(r["bounds"]["n"] == 0 for r in imu)  # no bound from an IMU
