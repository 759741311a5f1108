"""``roadclass report --quick`` end to end (scenarios/validation/report_runner.py + reports/).

The quick run uses the first validation seed of each scenario (profile 1, curves and
hills 101) -- seeds that were not used while tuning.  Expected values come from the
paper (Table 2, Table 5, Fig. 11, Sec. 6.2) and from the test suite's own thresholds.
"""
from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

from roadclass.scenarios.validation import report_runner
from roadclass.scenarios.validation.config import load_scenario
from roadclass.models.vehicle import VehicleParams
from roadclass.scenarios.cli import build_parser, command_module
from roadclass.scenarios.validation import paper, profile_runner, targets

REPO = Path(__file__).resolve().parents[3]


def _cli(argv):
    args = build_parser("report").parse_args(argv)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = command_module("report").run(args)
    return rc, buf.getvalue()


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    rc, text = _cli(["report", "--out", str(out), "--quick", "--quiet"])
    data = json.loads((out / "report_data.json").read_text(encoding="utf-8"))
    return rc, text, out, data


@pytest.mark.slow
def test_cli_writes_data_html_and_pdf(quick):
    rc, text, out, _ = quick
    assert rc == 0
    written = [Path(line.removeprefix("wrote ")) for line in text.splitlines() if line.startswith("wrote ")]
    assert [p.name for p in written] == ["report_data.json", "report.html", "report.pdf"]
    for p in written:
        assert p.parent == out and p.stat().st_size > 10_000, p
    assert (out / "report.pdf").read_bytes().startswith(b"%PDF-")
    assert "<title>roadclass validation report</title>" in (out / "report.html").read_text(encoding="utf-8")


@pytest.mark.slow
def test_data_is_plain_json_with_every_part(quick):
    *_, data = quick
    json.dumps(data, allow_nan=False)  # no NaN, no numpy types
    assert data["schema"] == report_runner.SCHEMA
    for key in ("meta", "thresholds", "paper", "checks", "model", "roads", "profile", "curves", "hills", "robustness"):
        assert key in data, key
    meta = data["meta"]
    assert meta["quick"] is True
    first = load_scenario("paper_a_to_h")["seeds"][0]  # quick mode: the scenario's first seed
    assert meta["seeds"]["profile"] == [first] and meta["seeds"]["curves"] == [101] and meta["seeds"]["hills"] == [101]
    assert {"numpy", "matplotlib", "jinja2", "python"} <= meta["versions"].keys()
    assert meta["git"]["commit"] is None or re.fullmatch(r"[0-9a-f]{40}", meta["git"]["commit"])
    assert {f["name"] for f in meta["scenario_files"]} == set(report_runner.SCENARIOS.values())
    assert meta["wall_time_s"]["total_s"] > 0
    # every variant of the scenario, the paper's one named as such
    pr = data["profile"]
    assert pr["variant_order"] == load_scenario("paper_a_to_h")["variants"]
    assert pr["variant_order"][0] == "paper" and pr["variant_roles"]["paper"].startswith("the paper's method")
    assert all(pr["variant_roles"][v].startswith("ours") for v in pr["variant_order"][1:])
    assert pr["confusion_axes"].startswith("rows = true class")
    assert len(pr["fig8"]["examples"]) == 3


@pytest.mark.slow
def test_every_check_names_an_existing_test_and_passes(quick):
    *_, data = quick
    checks = data["checks"]
    assert len(checks) >= 2 * len(targets.PROFILE_ACCURACY)  # accuracy and class error per target
    for c in checks:
        path, _, name = c["source"].partition("::")
        test = name.split(" ")[0]
        src = (REPO / path.split(" ")[0]).read_text(encoding="utf-8")
        if test:
            assert f"def {test}(" in src, c["source"]
        assert c["threshold"], c
    failed = [c for c in checks if c["passed"] is False]
    assert not failed, failed
    sections = {c["section"] for c in checks}
    # the model's facts (Table 2, modes) are tested in tests/models, shown as tables, not re-checked
    assert sections == {"roads", "profile", "curves", "hills"}


@pytest.mark.slow
def test_numbers_against_the_paper(quick):
    *_, data = quick
    assert data["model"]["params"] == pytest.approx(VehicleParams().to_dict())
    assert data["paper"]["table5_overall_percent"] == pytest.approx(100 * paper.TABLE5_ACCURACY)
    t5 = np.array(data["paper"]["table5"])  # rows = predicted: column sums are 100 per actual class
    assert t5.sum(0).tolist() == [100] * 8 and np.trace(t5) == 796
    # rounded true road curviness of the twin is Fig. 11
    exact = data["curves"]["result"]["runs"][0]
    assert [round(s["curviness_true"]) for s in exact["segments"]] == list(paper.FIG11_CURVINESS_RAD)
    g = data["hills"]["result"]["runs"][0]["gains"]
    assert (g["h_p_true"], g["h_n_true"]) == pytest.approx((paper.H_P_M, paper.H_N_M))
    # the per-class IRI of Table 1 in the paper's convention, within the test threshold
    for c, row in data["roads"]["table1"]["classes"].items():
        assert row["ratio_paper_convention_to_table1"] == pytest.approx(1.0, abs=targets.IRI_PAPER_REL), c


@pytest.mark.slow
def test_summary_leads_with_findings_from_the_data(quick):
    _, _, out, data = quick
    kinds = [f["kind"] for f in data["findings"]]
    assert kinds[0] == "reproduced" and {"not reproduced", "beyond physics", "worst errors"} <= set(kinds)
    text = " ".join(f["text"] for f in data["findings"])
    acc = data["profile"]["variants"]["paper"]["accuracy"]
    assert f"{100 * acc:.1f} %" in text  # the measured accuracy of the paper's method, not a copy
    peaks = data["profile"]["deflection_peak_m"]["per_class"]
    assert set(peaks) == set(data["labels"])
    for c, p in peaks.items():  # peak |deflection| per class grows with the roughness
        assert p["front"] > 0 and p["rear"] > 0, c
    assert max(peaks["H"].values()) > targets.SPRING_TRAVEL_M[1] > max(peaks["A"].values())
    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.index("<h3>Findings</h3>") < html.index("Checks against our own thresholds")


def test_rebuilt_track_is_the_one_the_ride_drives():
    """profile_runner.profile_track repeats simulate_ride's track arguments; the ride over
    it must give the same spring deflections bit for bit."""
    from roadclass.models.simulate import paper_ramp, simulate
    from roadclass.scenarios.validation.config import load_scenario
    from roadclass.scenarios.validation.profile_runner import ProfileScenario, simulate_ride

    scn = ProfileScenario.from_config({**load_scenario("paper_a_to_h"), "duration_s": 10.0})
    model = scn.model()
    ride = simulate_ride(scn, 3, model)
    track = profile_runner.profile_track(scn, 3, model.params.p)
    sim = simulate(model, track, paper_ramp(scn.classes, scn.duration_s, scn.v_start, scn.v_max), fs_out=scn.fs,
                   fs_internal=scn.fs_internal, antialias=scn.antialias, outputs=("s_ft", "s_rr"))
    np.testing.assert_array_equal(sim.outputs["s_ft"], ride.signals["defl_front"])
    np.testing.assert_array_equal(sim.outputs["s_rr"], ride.signals["defl_rear"])


def test_report_reads_the_targets_and_the_paper_once():
    """The report's thresholds and paper values are targets.py's and paper.py's (no copies)."""
    src = (REPO / "scenarios/validation/report_runner.py").read_text(encoding="utf-8")
    for copied in ("0.990", "0.965", "99.5", "342", "343", "[9, 11, 15, 17, 6]", "17000"):
        assert copied not in src, copied
    th = targets.as_dict()
    assert {t["variant"] for t in th["profile.accuracy"]} == set(load_scenario("paper_a_to_h")["variants"])


def test_seed_option_and_bad_seeds():
    args = build_parser("report").parse_args(["report", "--seed", "7", "8", "--seed", "9", "--quick"])
    assert args.seed == [7, 8, 9] and args.quick and args.out == "out"
    with pytest.raises(ValueError, match="seeds"):
        report_runner.collect(seeds=[-1], progress=False)


# ------------------------------------------------------------------------ robustness
def _cell(cm, classified=100.0, unclassified=0.0):
    return {"confusion": cm, "distance_m": {"classified": classified, "unclassified": unclassified,
                                            "total": classified + unclassified}}


def test_cells_pool_over_the_tracks_by_hand():
    z = [[0] * 8 for _ in range(8)]
    a = [row[:] for row in z]
    b = [row[:] for row in z]
    a[0][0], a[0][1], a[2][2] = 3, 1, 2  # 5 of 6 right, one read a class rougher
    b[5][3], b[5][5] = 1, 3  # 3 of 4 right, one read two classes smoother
    p = report_runner.pool_tracks([_cell(a, 80.0, 20.0), _cell(b, 50.0, 50.0)])
    assert p["n"] == 10 and p["accuracy"] == pytest.approx(8 / 10)
    assert p["bias_classes"] == pytest.approx((+1 - 2) / 10)
    assert p["share_classified"] == pytest.approx(130.0 / 200.0)
    assert p["errors_2plus"] == 1 and p["max_class_error"] == 2
    empty = report_runner.pool_tracks([_cell(z, 0.0, 10.0)])
    assert empty["accuracy"] is None and empty["bias_classes"] is None and empty["share_classified"] == 0.0


def _rob(acc: dict) -> dict:
    worlds = ["ideal", "contact_patch", "lift_off", "all"]
    pooled = [{"world": w, "variant": v, "sensor_set": s, "accuracy": a, "n": 100, "share_classified": 0.9,
               "bias_classes": -0.25, "errors_2plus": 1, "max_class_error": 2}
              for (w, v, s), a in acc.items()]
    return {"scenario": {"name": "realistic", "subset": "quick", "seeds": [9101], "buffer_s": 1.0},
            "worlds": worlds, "effects": worlds[1:3], "tracks": ["ramp", "constant"], "variants": ["ml", "robust"],
            "sensor_sets": [{"name": "deflections", "channels": ["defl_front", "defl_rear"]},
                            {"name": "imu", "channels": ["acc_body", "pitch_rate"]}],
            "pooled": pooled}


def test_robustness_findings_name_the_worst_effect_and_the_best_all_effects_variant():
    acc = {("ideal", "ml", "deflections"): 1.0, ("ideal", "robust", "deflections"): 0.94,
           ("contact_patch", "ml", "deflections"): 0.60, ("contact_patch", "robust", "deflections"): 0.70,
           ("lift_off", "ml", "deflections"): 0.80, ("lift_off", "robust", "deflections"): 0.75,
           ("all", "ml", "deflections"): 0.50, ("all", "robust", "deflections"): 0.55}
    # the IMU cells are worse everywhere but the findings read the first sensor set only
    acc.update({(w, v, "imu"): 0.1 for (w, v, _) in list(acc)})
    f = report_runner.robustness_findings(_rob(acc))
    assert f["sensor_set"] == "deflections"
    # contact_patch: best variant 70 % < lift_off's best 80 %
    assert (f["worst_effect"]["world"], f["worst_effect"]["variant"], f["worst_effect"]["accuracy"]) == \
        ("contact_patch", "robust", 0.70)
    assert (f["best_all"]["variant"], f["best_all"]["accuracy"]) == ("robust", 0.55)
    assert f["ideal"] == {"ml": 1.0, "robust": 0.94}
    text = report_runner.robustness_finding(_rob(acc))
    assert "sensors 'deflections', tracks ramp + constant pooled; the estimator" in text
    assert "the worst effect alone is 'contact_patch'" in text and "'robust' classifies 70.00 %" in text
    assert "(ideal world: 94.00 %)" in text
    assert "best variant 'robust' reaches 55.00 % of the classified buffers (n = 100), 90.00 % of the distance" in text
    assert "bias -0.25 classes (reads smoother), 1 error(s) of 2 or more classes" in text


def test_knowledge_finding_compares_the_first_and_last_configuration_with_the_targets():
    """Best variant of the all-effects world (first sensor set) under the first and the
    last configuration, the bounds, the issue's targets (targets.REALISTIC) and the
    ideal world of the last configuration."""
    from roadclass.scenarios.validation import targets
    acc = {(w, v, s): 0.5 for w in ("ideal", "contact_patch", "lift_off", "all") for v in ("ml", "robust")
           for s in ("deflections", "imu")}
    rob = _rob(acc)
    assert report_runner.robustness_knowledge_finding(rob) is None  # no configurations
    better = [dict(r) for r in rob["pooled"]]
    for r in better:
        if r["sensor_set"] == "deflections" and r["variant"] == "ml":
            r.update(accuracy=0.98 if r["world"] == "all" else 0.996, share_classified=0.91, share_bounded=0.08,
                     bounds={"n": 50, "right": 49}, errors_2plus=0)
    rob["configs"] = [{"name": "nominal", "pooled": rob["pooled"], "sample": "seed 9101, track constant"},
                      {"name": "calibrated", "pooled": better}]
    text = report_runner.robustness_knowledge_finding(rob)
    assert ("'nominal' 50.00 % ('ml', 90.00 % classified; seed 9101, track constant, n = 100) -> 'calibrated' "
            "98.00 % ('ml', n = 100, 91.00 % classified") in text
    assert "+ 8.00 % bounded, 49 of 50 bounds held, 0 error(s)" in text
    assert f">= {100 * targets.REALISTIC['all_accuracy']:.2f} % right" in text and "-- met" in text
    assert "ideal world with 'calibrated' ('ml'): 99.60 % (target >= 99.50 %)" in text
    for r in better:
        r["errors_2plus"] = 1
    assert "-- not met" in report_runner.robustness_knowledge_finding(rob)


def test_robustness_checks_hold_the_issues_targets_against_the_last_configuration():
    """targets.REALISTIC for the deflections with 'ml', targets.REALISTIC_IMU for the IMU
    with 'robust' (analyze's auto variant), on the last configuration: all effects
    (accuracy, share classified, 2+ errors), the worst effect alone, the ideal world."""
    from roadclass.scenarios.validation import targets
    acc = {(w, v, s): 0.99 for w in ("ideal", "contact_patch", "lift_off", "all") for v in ("ml", "robust")
           for s in ("deflections", "imu")}
    rob = _rob(acc)
    assert report_runner.robustness_checks(rob) == []  # no configurations
    last = [dict(r) for r in rob["pooled"]]
    for r in last:
        if (r["world"], r["variant"], r["sensor_set"]) == ("lift_off", "ml", "deflections"):
            r["accuracy"] = 0.97  # the worst effect alone, below 98 %
        if r["world"] == "all":
            r.update(accuracy=0.975, share_classified=0.95, errors_2plus=0, share_bounded=0.04)
        if r["world"] == "ideal" and r["sensor_set"] == "deflections":
            r["accuracy"] = 0.996
    rob["configs"] = [{"name": "nominal", "pooled": rob["pooled"]}, {"name": "calibrated", "pooled": last}]
    checks = report_runner.robustness_checks(rob)
    by = {(c["item"].split(" (")[0], c["item"].rsplit(", ", 1)[-1].rstrip(")")): c for c in checks}
    assert len(checks) == 10 and all(c["section"] == "robustness" for c in checks)
    d = "deflections"
    assert by[("all effects: accuracy", d)]["passed"] is True
    assert by[("all effects: share of the distance classified", d)]["note"] == "+ 4.00 % with a lower bound"
    assert by[("each effect alone: the worst, 'lift_off'", d)]["passed"] is False
    assert by[("ideal world: accuracy", d)]["passed"] is True
    assert "'calibrated', 'robust', imu" in by[("ideal world: accuracy", "imu")]["item"]
    assert by[("ideal world: accuracy", "imu")]["threshold"] == f">= {100 * targets.REALISTIC_IMU['ideal_accuracy']:.2f} %"


def test_robustness_findings_without_classified_buffers():
    acc = {(w, v, s): None for w in ("ideal", "contact_patch", "lift_off", "all") for v in ("ml", "robust")
           for s in ("deflections", "imu")}
    rob = dict(_rob(acc), tracks=["constant"])
    text = report_runner.robustness_finding(rob)
    assert "no variant classifies a single buffer" in text and "track constant; the estimator" in text


def test_robustness_run_of_the_report():
    full = load_scenario("realistic")
    quick = report_runner.robustness_scenario(quick=True)
    assert list(quick.effects) == full["quick"]["effects"] and list(quick.variants) == full["quick"]["variants"]
    assert list(quick.tracks) == full["tracks"]
    default = report_runner.robustness_scenario(quick=False)
    assert list(default.effects) == full["effects"] and list(default.variants) == full["variants"]
    assert default.tracks == ("constant",)
    assert default.constant == report_runner.realistic_runner.RealisticScenario.from_config(full).constant


@pytest.mark.slow
def test_report_has_the_robustness_section(quick):
    _, _, out, data = quick
    rob = data["robustness"]
    scn = report_runner.robustness_scenario(quick=True)
    assert rob["worlds"] == scn.worlds() and rob["variants"] == list(scn.variants)
    assert len(rob["pooled"]) == len(scn.worlds()) * len(scn.variants) * len(scn.sensor_sets)
    assert len(rob["rows"]) == len(rob["pooled"]) * len(scn.tracks)
    assert data["meta"]["seeds"]["robustness"] == list(scn.seeds)
    assert [s["name"] for s in rob["sensor_sets"]] == list(scn.sensor_sets)  # order survives the JSON file
    lines = [f["text"] for f in data["findings"] if f["kind"] == "reality twin"]
    assert lines == [report_runner.robustness_finding(rob), report_runner.robustness_knowledge_finding(rob)]
    assert [c["name"] for c in rob["configs"]] == list(report_runner.ROBUSTNESS_CONFIGS)
    assert all(len(c["pooled"]) == len(rob["pooled"]) for c in rob["configs"])
    cal = rob["configs"][-1]["calibration"]
    assert set(cal) == set(scn.worlds()) and all(c["seed"] in scn.tuning_seeds for c in cal.values())
    html = (out / "report.html").read_text(encoding="utf-8")
    assert '<section id="robustness">' in html
