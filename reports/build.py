"""Build the validation report (HTML and PDF) from the results' dict.

:func:`build` turns the dict of :func:`scenarios.report_runner.collect` -- or the
``report_data.json`` written from it -- into ``report.html`` and ``report.pdf``.  Both
are rendered from one document (:func:`document`): sections of paragraphs, tables and
figures, so they carry the same content.  Nothing here runs a simulation or computes
physics; numbers are formatted, matrices transposed for the paper's layout, and the
figures of :mod:`reports.figures` drawn from the dict's arrays.

``python -m reports.build out/report_data.json [OUT]`` rebuilds a report from its data file.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from roadclass.reports import figures, html, pdf
from roadclass.reports.blocks import Bullets, Fig, Para, Section, Table, figure_numbers

__all__ = ["Para", "Bullets", "Table", "Fig", "Section", "document", "build", "figure_numbers", "n_words"]

PASS, FAIL, INFO = "PASS", "FAIL", "info"


def _verdict(passed) -> str:
    return INFO if passed is None else (PASS if passed else FAIL)


def _f(x, fmt: str = ".3g", unit: str = "") -> str:
    """Format a number (None / NaN -> '–')."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    s = format(x, fmt)
    return f"{s} {unit}".rstrip() if unit else s


def _pc(x, digits: int = 2) -> str:
    return "–" if x is None else f"{100 * x:.{digits}f} %"


def _seeds(s) -> str:
    return ", ".join(str(x) for x in s)


def _seeds_word(s) -> str:
    """'seed 11' or 'seeds 1, 2, 3'."""
    s = list(s)
    return ("seed " if len(s) == 1 else "seeds ") + _seeds(s)


def _test(source: str) -> str:
    """``tests/scenarios/test_x.py::test_y`` -> ``test_x.py::test_y`` (the folder mirrors the module)."""
    return source.rsplit("/", 1)[-1]


def _whose(v: str) -> str:
    return "the paper's method" if v == "paper" else "ours"


_NUMBER_WORDS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")


def n_words(n: int) -> str:
    """'three' for 3 (counts in prose come from the data, never from the text)."""
    return _NUMBER_WORDS[n] if 0 <= n < len(_NUMBER_WORDS) else str(n)


#: Finding kinds in the order the summary lists them, with their heading.
FINDING_KINDS = {"reproduced": "Reproduced", "not reproduced": "Not reproduced",
                 "beyond physics": "Where the model leaves physics", "worst errors": "Worst errors",
                 "reality twin": "In the reality twin"}


# -------------------------------------------------------------------------- sections
def _summary(data: dict) -> Section:
    checks = data["checks"]
    n_pass = sum(c["passed"] is True for c in checks)
    n_fail = sum(c["passed"] is False for c in checks)
    pr = data["profile"]
    meta = data["meta"]
    order = pr["variant_order"]
    ours = [v for v in order if v != "paper"]
    blocks = [
        Para("This report validates the road classification testbench against the paper (Sec. 6): first what "
             "it reproduces and what not, then every check against our own thresholds."
             + (" This is a QUICK run (one seed per scenario): the numbers have less statistical headroom than "
                "the test suite's." if meta.get("quick") else "")),
    ]
    found = data.get("findings", [])
    items = [(FINDING_KINDS.get(f["kind"], f["kind"]), f["text"])
             for k in list(FINDING_KINDS) + sorted({f["kind"] for f in found} - set(FINDING_KINDS))
             for f in found if f["kind"] == k]
    if items:
        blocks.append(Bullets("Findings", items))
    blocks.append(Para(f"Road profile estimator: {n_words(len(order))} variants, "
                       + "; ".join(f"'{v}' -- {pr['variant_roles'][v]}" for v in order) + ". "
                       + ("Only 'paper' is the paper's method; " if "paper" in order else "")
                       + (f"{', '.join(repr(v) for v in ours)} {'are' if len(ours) != 1 else 'is'} ours." if ours else "")))
    acc_rows = []
    for v in order:
        agg = pr["variants"][v]
        lo, hi = agg["ci95"]
        acc_rows.append([f"'{v}'", _whose(v), _pc(agg["accuracy"]), f"{100 * lo:.2f}-{100 * hi:.2f} %", str(agg["n"]),
                         str(agg["max_class_error"]),
                         f"{data['paper']['table5_overall_percent']:g} %" if v == "paper" else "–"])
    blocks.append(Table(f"Accuracy of the road profile estimator, {pr['buffer_s']:g} s buffers, "
                        f"{_seeds_word(pr['seeds'])}",
                        ["Variant", "Whose", "Accuracy", "95 % CI (Wilson)", "Buffers", "max class error",
                         "Paper (Table 5)"], acc_rows))
    rows = [[c["section"], c["item"], c["ours"], c["paper"], c["threshold"], _verdict(c["passed"]), _test(c["source"])]
            for c in checks]
    blocks.append(Table(f"Checks against our own thresholds (scenarios/validation/targets.py, read by the named "
                        f"tests): {n_pass} of {len(checks)} pass, {n_fail} fail",
                        ["Section", "Item", "Ours", "Paper", "Threshold", "Verdict", "Test"], rows, verdict_col=5))
    return Section("summary", "Summary", blocks)


def _model(data: dict) -> Section:
    m = data["model"]
    rows = [[k, m["names"].get(k, ""), _f(v, "g"), m["units"].get(k, "")] for k, v in m["params"].items()]
    t2 = Table("Model parameters (the paper's Table 2)", ["Symbol", "Description", "Value", "Unit"], rows,
               note=("The defaults of VehicleParams, which are Table 2 (tests/models/test_vehicle.py compares them "
                     "with the printed table)." if m.get("params_are_table2", True) else
                     "NOT the defaults of VehicleParams (Table 2): this run used other parameters."))
    mrows = []
    for md in sorted(m["modes"], key=lambda d: d["natural_frequency_hz"]):
        share = max(md["energy_share"].items(), key=lambda kv: kv[1])
        mrows.append([md["name"], _f(md["natural_frequency_hz"], ".3f"), _f(md["damping_ratio"], ".3f"),
                      _f(md["damped_frequency_hz"], ".3f"), _f(md.get("single_dof_estimate_hz"), ".2f"),
                      f"{share[0]} {100 * share[1]:.0f} %"])
    modes = Table("Vibration modes of the 4-DOF model (the paper gives them only graphically, Fig. 6)",
                  ["Mode", "f_n [Hz]", "ζ [-]", "f_d [Hz]", "single-DOF estimate [Hz]", "dominant coordinate (kinetic energy)"],
                  mrows, note=m["modes_note"] + "; f_n undamped natural frequency, ζ damping ratio, f_d damped frequency.")
    return Section("model", "Vehicle model (the paper, Sec. 5.3)", [
        Para("The 4-DOF in-plane motorcycle (Eq. 15-29) with the parameters of Table 2. The transfer functions "
             "H_ft and H_rr relate the front and rear spring deflections to the road height under the front wheel; "
             "the rear wheel sees the same road delayed by p/v (Eq. 20)."),
        t2, modes,
        Fig("fig6_bode", "Bode magnitude at 15 m/s (the paper, Fig. 6)",
            f"|H_ft| and |H_rr| at v = {m['bode']['speed']:g} m/s with the {n_words(len(m['modes']))} vibration modes (dashed). The paper "
            "shows this plot without numbers; the mode frequencies are checked against single-DOF estimates."),
        Fig("bode_speed_grid", "Bode magnitude over the speed grid",
            "The transfer-function stack H(f, v) that the estimator interpolates (Sec. 5.4), at "
            + ", ".join(f"{v:g}" for v in m["speed_grid"]["speeds"]) + " m/s."),
    ])


def _roads(data: dict) -> Section:
    r = data["roads"]
    tr, psd, t1, t3 = r["track"], r["psd"], r["table1"], r["table3"]
    labels = data["labels"]
    rows = []
    for c in labels:
        x = t1["classes"][c]
        rows.append([c, _f(x["gd_n0_m3"] * 1e6, ".0f"), _f(x["iri_table1_m_per_km"], ".1f"),
                     _f(x["iri_paper_convention_m_per_km"], ".2f"), _f(x["ratio_paper_convention_to_table1"], ".3f"),
                     _f(x["iri_iso_convention_m_per_km"], ".2f"), _f(x["ratio_iso_convention_to_table1"], ".3f"),
                     _f(x["ratio_iso_to_paper_convention"], ".4f"), _f(x["v_max_m_per_s"], ".0f"), x["description"]])
    s = t1["settings"]
    table1 = Table("Table 1: IRI of generated roads, the paper against ours in both amplitude conventions",
                   ["Class", "G_d(n0) [1e-6 m³]", "IRI Table 1 [m/km]", "ours, paper ampl. [m/km]", "ours / Table 1",
                    "ours, ISO ampl. [m/km]", "ours / Table 1", "ISO / paper ampl.", "v_max [m/s]", "Description"], rows,
                   note=(f"{s['profiles_per_class']} profile(s) of {s['profile_length_m'] / 1000:g} km per class, "
                         f"dx = {100 * s['dx_m']:g} cm; IRI per ASTM E1926. 'paper amplitudes': A_i = sqrt(G_d Δn) "
                         "as printed in Eq. 14 (half the ISO PSD); 'ISO amplitudes': A_i = sqrt(2 G_d Δn), the "
                         "one-sided PSD of ISO 8608 (the project default). The paper's Table 1 matches its own "
                         "convention; the ISO values are √2 larger. Class E: the paper prints 4094e-6 m³, ISO's "
                         "geometric mean 4096e-6 m³ is used."))
    t3rows = []
    for i, e in enumerate(t3["exp"]):
        cells = []
        for j in range(len(labels)):
            ours = t3["ours_1e6"][i][j]
            cells.append(_f(ours, ".3g") if ours < 10 else f"{ours:.0f}")
        t3rows.append([str(e), _f(t3["n_c"][i], ".5g")] + cells)
    table3 = Table("Table 3: octave bands and class geometric means G_d(n_c) [1e-6 m³]",
                   ["EXP", "n_c [cycles/m]"] + labels, t3rows,
                   note=("The class matrix of models.iso8608 (Eq. 12 at the octave centres n_c = 2^EXP), which the "
                         "estimator classifies against; tests/models/test_iso8608.py compares it with the printed "
                         "table (within its last digit). The paper prints n_c = 0.00786 for 2^-7 = 0.0078125."))
    blocks = [
        Para(f"The test track of the profile validation (seed {tr['seed']}): classes A-H, "
             f"{tr['length_m'] / 1000:.2f} km, generated as a sum of sinusoids (Eq. 13-14) in the "
             f"{tr['convention'].upper()} amplitude convention; each class is as long as the 100 s speed ramp "
             "covers on it (the paper's 1 km per class cannot hold with its ramps)."),
        Fig("fig4_track", "Test track (the paper, Fig. 4)",
            "Top: the whole A-H track (min/max envelope). Middle: RMS per 100 m against the class's expected RMS. "
            "Bottom: 100 m of class C (shaded red above)."),
        Fig("fig3_psd", "PSD with straight-line fit and class ranges (the paper, Fig. 3)",
            f"Welch PSD of the class-C segment; the ISO 8608 straight line fitted through third-octave band means "
            f"(linear-domain averages, so no log bias) gives G_d(n0) = {psd['gd_n0_fit'] * 1e6:.0f}e-6 m³ and "
            f"w = {psd['waviness_fit']:.2f} (nominal 256e-6 m³, w = 2): class {psd['class_of_fit']}."),
        table1, table3,
    ]
    return Section("roads", "Road profiles (the paper, Sec. 5.1-5.2)", blocks)


def _confusion_table(m, labels, rows_are: str, title: str, note: str = "") -> Table:
    """Counts with the row share (last column) and column share (last row) in percent."""
    n = len(labels)
    row_sum = [sum(r) for r in m]
    col_sum = [sum(m[i][j] for i in range(n)) for j in range(n)]
    other = "predicted" if rows_are == "true" else "actual (true)"
    rows = []
    for i, c in enumerate(labels):
        pct = "–" if not row_sum[i] else f"{100 * m[i][i] / row_sum[i]:.1f}"
        rows.append([f"{rows_are} {c}"] + [str(int(v)) for v in m[i]] + [str(int(row_sum[i])), pct])
    tot = sum(row_sum)
    acc = "–" if not tot else f"{100 * sum(m[i][i] for i in range(n)) / tot:.2f}"
    rows.append(["Σ"] + [str(int(v)) for v in col_sum] + [str(int(tot)), ""])
    rows.append(["%"] + ["–" if not col_sum[j] else f"{100 * m[j][j] / col_sum[j]:.1f}" for j in range(n)] + ["", acc])
    share_row = "recall" if rows_are == "true" else "precision"
    share_col = "precision" if rows_are == "true" else "recall"
    header = [f"{rows_are} ↓ / {other} →"] + labels + ["Σ", f"% ({share_row})"]
    note = (f"Rows = {rows_are} class, columns = {other} class. Last column: share of the row on the diagonal "
            f"({share_row}); last row: share of the column on the diagonal ({share_col}); bottom right: accuracy. "
            + note).strip()
    return Table(title, header, rows, note=note, first_col_header=True)


def _profile(data: dict) -> Section:
    pr = data["profile"]
    pp = data["paper"]
    labels = pr["labels"]
    order = pr["variant_order"]
    sc = pr["scenario"]
    blocks = [
        Para(f"Scenario {sc['name']}: {sc['description']}. Validation seeds {_seeds(pr['seeds'])} "
             f"(tuning seeds {_seeds(sc['tuning_seeds']) or '–'} are not used); sensors "
             f"{', '.join(sc['sensors'])} at {sc['fs']:g} Hz; buffers of {pr['buffer_s']:g} s."),
        Para("Which variant is whose: " + "; ".join(f"'{v}' = {pr['variant_roles'][v]}" for v in order) + "."),
    ]
    rows = []
    for v in order:
        a = pr["variants"][v]
        lo, hi = a["ci95"]
        unc = ", ".join(f"{n} ({why})" for why, n in sorted(a["unclassified"].items())) or "0"
        rows.append([f"'{v}'", _whose(v), _pc(a["accuracy"]), f"{100 * lo:.2f}-{100 * hi:.2f} %", str(a["n"]),
                     _pc(a["accuracy_min"]), str(a["max_class_error"]), _f(a["reaction_time_mean_s"], ".2f"),
                     _f(a["reaction_time_max_s"], ".2f"), str(a["reaction_missed"]), unc,
                     f"{pp['table5_overall_percent']:g} %" if v == "paper" else "–"])
    blocks.append(Table(f"Accuracy per variant ({pr['buffer_s']:g} s buffers, seeds pooled)",
                        ["Variant", "Whose", "Accuracy", "95 % CI", "n", "worst seed", "max class error",
                         "reaction mean [s]", "reaction max [s]", "never reached", "unclassified",
                         "paper, Table 5"], rows,
                        note="Reaction time: from the front wheel entering a new class to the end of the first "
                             f"buffer classified as that class. The paper states {pp['table5_overall_percent']:g} % "
                             "for its method on its own "
                             f"simulation ({int(sum(map(sum, pp['table5'])))} buffers, "
                             f"{n_words(int(sum(map(sum, pp['table5'])) - sum(pp['table5'][i][i] for i in range(len(labels)))))} "
                             "errors of one class)."))
    ed = pr.get("error_direction")
    if ed:
        blocks.append(Para("Direction of the errors (misclassified buffers one or more classes too rough / too "
                           "smooth): " + "; ".join(f"'{v}' {ed[v]['rougher']} / {ed[v]['smoother']}" for v in order
                                                   if v in ed) + ". A one-sided excess points to a bias of the "
                           "estimated PSD level rather than to scatter.", "note"))
    blocks += [
        Fig("fig8_examples", f"Classification examples at {n_words(len(pr['fig8']['examples']))} speeds (the paper, Fig. 8)",
            "Per-bin road PSD estimates from the front and rear spring deflections (Eq. 32), their octave-band "
            "smoothing per band variant, the 'ml' fit, and the Table 3 class lines the classifier measures the "
            "distance to (Eq. 33)."),
        Fig("fig13_timeline", "Speed, road profile and class over time (the paper, Fig. 13)",
            "Top: the speed ramps 3 m/s → v_max per class. Middle: the road under the front wheel. Bottom: true "
            "class and the class of every buffer per variant; misclassified buffers are circled."),
        Fig("confusion_true_rows", "Confusion matrices, our layout (rows = true class)",
            "Rows = true class, columns = predicted class (scikit-learn's convention, used throughout the project)."),
    ]
    for v in order:
        blocks.append(_confusion_table(pr["variants"][v]["confusion"], labels, "true",
                                       f"Confusion matrix, {_whose(v)} '{v}', OUR layout (rows = true class)"))
    blocks.append(_confusion_table(pp["table5"], labels, "predicted",
                                   "The paper's Table 5 as printed, THE PAPER'S layout (rows = predicted class)",
                                   note="Per-class percentages as printed: recall "
                                        + "/".join(str(x) for x in pp["table5_col_percent"]) + ", precision "
                                        + "/".join(str(x) for x in pp["table5_row_percent"]) + "; overall "
                                        f"{pp['table5_overall_percent']:g} %."))
    for v in [x for x in ("paper", "ml") if x in pr["variants"]]:
        m = pr["variants"][v]["confusion"]
        mt = [[m[j][i] for j in range(len(labels))] for i in range(len(labels))]
        blocks.append(_confusion_table(mt, labels, "predicted",
                                       f"Ours, '{v}', transposed to THE PAPER'S layout (rows = predicted class)"))
    blocks.append(Fig("confusion_paper_layout", "Confusion matrices in the paper's layout (rows = predicted class)",
                      "The paper's Table 5 beside ours transposed to its layout. Our counts pool all seeds, so "
                      "they are larger than the paper's 100 per class."))
    rrows = []
    for i, c in enumerate(labels):
        row = [c, f"{pp['table5_col_percent'][i]:g}", f"{pp['table5_row_percent'][i]:g}"]
        for v in order:
            a = pr["variants"][v]
            row += [_f(None if a["recall"][c] is None else 100 * a["recall"][c], ".1f"),
                    _f(None if a["precision"][c] is None else 100 * a["precision"][c], ".1f")]
        rrows.append(row)
    hdr = ["Class", "paper recall [%]", "paper precision [%]"]
    for v in order:
        hdr += [f"'{v}' recall [%]", f"'{v}' precision [%]"]
    blocks.append(Table("Per-class recall (per true class) and precision (per predicted class)", hdr, rrows,
                        note="Paper values from Table 5: recall = its Σ(%) row (per actual class), precision = its "
                             "Σ(%) column (per predicted class)."))
    blocks.append(Fig("recall_precision", "Per-class recall and precision",
                      f"Bars per class for the {n_words(len(order))} variants and the paper's Table 5."))
    sw = pr["sweep"]
    srows = []
    for r in sorted(sw["rows"], key=lambda r: (order.index(r["variant"]) if r["variant"] in order else 9, r["buffer_s"])):
        lo, hi = r["ci95"]
        srows.append([f"'{r['variant']}'", _f(r["buffer_s"], "g"), _pc(r["accuracy"]), f"{100 * lo:.2f}-{100 * hi:.2f} %",
                      str(r["n"]), _pc(r["accuracy_min"]), str(r["max_class_error"]),
                      _f(r["reaction_time_mean_s"], ".2f"), _f(r["reaction_time_max_s"], ".2f"),
                      str(r["reaction_missed"])])
    blocks += [
        Fig("buffer_sweep", "Buffer-length sweep: accuracy and reaction time vs buffer_s",
            "Accuracy with its 95 % interval and the reaction time after a class change over Δt_buf, per variant; "
            f"the paper's single point ({data['paper']['table5_buffer_s']:g} s, "
            f"{data['paper']['table5_overall_percent']:g} %) and the test thresholds are marked."),
        Table(f"Buffer-length sweep, {_seeds_word(sw['seeds'])}",
              ["Variant", "buffer_s [s]", "Accuracy", "95 % CI", "n", "worst seed", "max class error",
               "reaction mean [s]", "reaction max [s]", "never reached"], srows),
    ]
    sf = pr["shaping_filter"]
    if sf:
        lo, hi = sf["ci95"]
        blocks.append(Para(f"Roads the estimator was not developed on ({sf['name']}: {sf['description']}): variant "
                           f"'ml' reaches {_pc(sf['accuracy'])} (95 % CI {100 * lo:.2f}-{100 * hi:.2f} %, n = "
                           f"{sf['n']}, seeds {_seeds(sf['seeds'])}), largest class error {sf['max_class_error']}."))
    if "ml" in pr["per_seed"]:
        drows = []
        ps = pr["per_seed"]["ml"]
        for c in labels:
            est = sum(r["class_distance_est_m"][c] for r in ps) / len(ps)
            tru = sum(r["class_distance_true_m"][c] for r in ps) / len(ps)
            drows.append([c, _f(tru, ".1f"), _f(est, ".1f"), _f(est - tru, "+.1f")])
        blocks.append(Table("Distance driven per class, 'ml', mean over seeds [m] (the usage profile the estimator "
                            "records, Sec. 5.5)", ["Class", "true [m]", "estimated [m]", "difference [m]"], drows))
    return Section("profile", "Road profile estimator (the paper, Sec. 5.4-5.5 and 6.3)", blocks)


def _curves(data: dict) -> Section:
    cu = data["curves"]
    res = cu["result"]
    exact = res["runs"][0]
    sc = cu["scenario"]
    rows = []
    for i, c in enumerate(exact["curves"]):
        e = c["est"]
        pr_r = cu["paper"]["radius"][i] if i < len(cu["paper"]["radius"]) else None
        pr_c = cu["paper"]["curviness"][i] if i < len(cu["paper"]["curviness"]) else None
        if e is None:
            rows.append([c["label"], c["turn"], _f(c["min_radius"], ".0f"), "missed"] + ["–"] * 8)
            continue
        rows.append([c["label"], c["turn"], _f(c["min_radius"], ".0f"), _f(e["radius"], ".1f"), _f(pr_r, "g"),
                     _f(100 * c["radius_err"], "+.1f"), _f(math.degrees(c["angle"]), ".1f"),
                     _f(math.degrees(e["angle"]), ".1f"), _f(100 * c["angle_err"], "+.1f"),
                     _f(c["curviness"], ".3f"), _f(e["curviness"], ".3f"), _f(pr_c, ".2f"),
                     _f(100 * c["curviness_err"], "+.1f")])
    t4 = Table("Table 4 twin: properties of the 14 curves, noise-free run (ours) against the truth and the paper",
               ["No.", "turn", "R_min true [m]", "r̄_c ours [m]", "r̄_c paper [m]", "err vs R_min [%]",
                "γ true [°]", "γ̄ ours [°]", "err [%]", "c true [rad]", "c ours [rad]", "c paper [rad]", "err [%]"],
               rows, note="The twin's curves use the paper's r̄_c as minimum radius and its c as turn angle (clothoids "
                          "L = R/9 at both ends), so the paper's columns are also the twin's design values. The "
                          "paper's γ̄ row did not survive in our copy of it.")
    segs = exact["segments"]
    hdr = ["km", "C true [rad]", "C ours, noise-free [rad]", "err [%]"]
    noisy = res["runs"][1:]
    hdr += [f"C ours, {r['label']} [rad]" for r in noisy] + ["C paper, Fig. 11 [rad]"]
    srows = []
    for k, s in enumerate(segs):
        row = [f"{s['index']}-{s['index'] + 1}", _f(s["curviness_true"], ".2f"), _f(s["curviness"], ".2f"),
               _f(100 * s["err"], "+.2f")]
        for r in noisy:
            row.append(_f(r["segments"][k]["curviness"], ".2f") if k < len(r["segments"]) else "–")
        row.append(_f(cu["paper"]["segments"][k], "g") if k < len(cu["paper"]["segments"]) else "–")
        srows.append(row)
    per_km = Table("Road curviness C per km (Eq. 7)", hdr, srows)
    targets = Table("All targets of the curve runner (thresholds: scenarios/validation/targets.py)",
                    ["Run", "Target", "Measured", "op", "Threshold", "Verdict", "Note"], _runner_rows(res), verdict_col=5,
                    note="Rows marked 'info' are reported, not scored: the noisy runs are compared with the noise-free "
                         "thresholds for orientation; their own limits (targets.CURVES_NOISY) are in the summary's checks.")
    blocks = [
        Para(f"Scenario {sc['name']}: {sc['description']}. Noise seeds {_seeds(sc['seeds'])}; the first run uses "
             "exact signals (noise-free, only the rider's roll lag)."),
        Fig("fig9_curves_map", "The curvy road from above (the paper, Fig. 9)",
            "Detected curves coloured by their estimated curviness c; grey: the rest of the road."),
        Fig("fig10_curve_detail", f"Curve No. {cu['detail']['label'] if cu['detail'] else '?'} in detail "
                                  "(the paper, Fig. 10)",
            "Left: the true curve, the detected span and the circular arc of the estimated radius and angle, "
            "started where the detection starts. Right: the curvature along the path; the clothoid ends pull the "
            "mean curvature below 1/R_min, so r̄_c overestimates the minimum radius (Sec. 6.1)."),
        t4,
        Fig("table4_curves", "Curve properties against the truth (Table 4 twin)",
            "Radius, angle and curviness per curve: truth, ours (noise-free and noisy runs), the paper."),
        Fig("fig11_curviness", "Road curviness per km (the paper, Fig. 11)",
            "Truth, ours and the paper's rounded values per kilometre."),
        per_km, targets,
    ] + [Para(n, "note") for n in res.get("notes", [])]
    return Section("curves", "Curves (the paper, Sec. 3 and 6.1)", blocks)


def _runner_rows(res: dict) -> list:
    """Targets (scored) and reported rows (no verdict) of a curve/hills runner result."""
    rows = []
    for t, scored in [(t, True) for t in res["targets"]] + [(t, False) for t in res["report"]]:
        note = t.get("note", "")
        if not scored and t["passed"] is False:
            note = (note + "; " if note else "") + "beyond this threshold"
        rows.append([t["run"], t["name"], _f(t["measured"], ".4g"), t["op"], _f(t["threshold"], ".4g"),
                     _verdict(t["passed"] if scored else None), note])
    return rows


def _hills(data: dict) -> Section:
    hi = data["hills"]
    res = hi["result"]
    sc = hi["scenario"]
    rows = []
    for r in res["runs"]:
        g = r["gains"]
        rows.append([r["label"], _f(g["h_p"], ".1f"), _f(g["h_p_true"], ".1f"), _f(100 * g["h_p_err"], "+.2f"),
                     _f(g["h_n"], ".1f"), _f(g["h_n_true"], ".1f"), _f(100 * g["h_n_err"], "+.2f")])
    gains = Table(f"Elevation gains h_p, h_n (Eq. 9); the paper, Sec. 6.2: h_p = {hi['paper']['h_p']:g} m, "
                  f"h_n = {hi['paper']['h_n']:g} m",
                  ["Slope used", "h_p [m]", "h_p true [m]", "err [%]", "h_n [m]", "h_n true [m]", "err [%]"], rows)
    first = next((r for r in res["runs"] if r["label"] == "true slope"), None)
    kal = next((r for r in res["runs"] if r["label"].startswith("kalman")), None)
    krows = []
    if first:
        for k, s in enumerate(first["segments"]):
            ks = kal["segments"][k] if kal and k < len(kal["segments"]) else None
            krows.append([str(s["index"] + 1), _f(s["h_p_true"], ".1f"), _f(s["h_p"], ".1f"),
                          _f(None if ks is None else ks["h_p"], ".1f"), _f(s["h_n_true"], ".1f"), _f(s["h_n"], ".1f"),
                          _f(None if ks is None else ks["h_n"], ".1f")])
    kname = kal["label"] if kal else "Kalman"
    per_km = Table("Hilliness per km H_p, H_n (Eq. 10)",
                   ["km No.", "H_p true [m]", "H_p true slope [m]", f"H_p {kname} [m]", "H_n true [m]",
                    "H_n true slope [m]", f"H_n {kname} [m]"], krows)
    targets = Table("All targets and studies of the hilliness runner", ["Run", "Target", "Measured", "op",
                                                                        "Threshold", "Verdict", "Note"],
                    _runner_rows(res), verdict_col=5,
                    note="Rows marked 'info' are studies (reported, not scored); op '~' compares with a reference "
                         "value given in the threshold column.")
    blocks = [
        Para(f"Scenario {sc['name']}: {sc['description']}. Seeds {_seeds(sc['seeds'])}. The hilliness estimator "
             "integrates sin α of the slope over the odometer distance, split by sign (Eq. 8-10)."),
        Fig("fig12_hilliness", "Altitude and hilliness per km (the paper, Fig. 12)",
            "Top: the twin's altitude and the altitude integrated from the Kalman-filter slope. Bottom: H_p and H_n "
            "per kilometre, truth against ours."),
        gains, per_km, targets,
    ] + [Para(n, "note") for n in res.get("notes", [])]
    return Section("hills", "Hilliness (the paper, Sec. 4 and 6.2)", blocks)


def _bias(x) -> str:
    return "–" if x is None else f"{x:+.2f}"


def _robustness(data: dict) -> Section | None:
    """The reality twin (scenario family ``realistic``): accuracy, share of the distance
    classified and bias per world x variant x sensor set, the ideal world first."""
    rob = data.get("robustness")
    if not rob:
        return None
    sc = rob["scenario"]
    variants, worlds = rob["variants"], rob["worlds"]
    pooled = {(r["world"], r["variant"], r["sensor_set"]): r for r in rob["pooled"]}
    ideal = worlds[0] if worlds and worlds[0] == "ideal" else None
    tracks = " + ".join(rob["tracks"])
    blocks = [
        Para(f"Scenario {sc['name']} ({sc['subset']}): {sc['description']}. The reality twin (a nonlinear "
             f"motorcycle with realistic tyres, suspension, sensors and CAN bus) rides vehicle '{sc['vehicle']}' "
             f"(payload of the payload effect: '{sc['payload']}'); the estimator knows only the bike's nominal "
             f"parameters and reads the twin's log as a user would. {_seeds_word(sc['seeds']).capitalize()} (held "
             f"out; tuning seeds {_seeds(sc['tuning_seeds'])} are not used), {sc['buffer_s']:g} s buffers, "
             f"world 'ideal' = every effect off (the linear model the estimator inverts), each effect alone at its "
             f"default magnitude, 'all' = every effect together."),
        Para("Per cell: accuracy of the classified buffers (in brackets: percentage points against the ideal "
             "world of the same variant and sensors), share of the distance classified (by the estimator's own "
             "distance), bias = mean signed class error of the classified buffers [classes] (> 0: reads the road "
             f"rougher than it is, < 0: smoother). Tracks pooled ({tracks}); per track in the table after.", "note"),
        Fig("fig_robustness", "Accuracy in the reality twin's worlds",
            "Accuracy of the classified buffers per world (ideal, each effect alone, all together) and variant, "
            "one panel per sensor set, tracks pooled; dashed lines: each variant's accuracy in the ideal world. "
            "The share of the distance classified and the bias are in the tables."),
    ]
    for ss in rob["sensor_sets"]:
        sname, chans = ss["name"], ss["channels"]
        header = ["World"]
        for v in variants:
            header += [f"'{v}' accuracy", f"'{v}' classified", f"'{v}' bias"]
        rows = []
        for w in worlds:
            row = [w]
            for v in variants:
                c = pooled[(w, v, sname)]
                acc = _pc(c["accuracy"], 1)
                if ideal and w != ideal and c["accuracy"] is not None and pooled[(ideal, v, sname)]["accuracy"] is not None:
                    acc += f" ({100 * (c['accuracy'] - pooled[(ideal, v, sname)]['accuracy']):+.1f})"
                if c["errors_2plus"]:
                    acc += f", {c['errors_2plus']} × 2+"
                row += [acc, _pc(c["share_classified"], 0), _bias(c["bias_classes"])]
            rows.append(row)
        blocks.append(Table(f"Sensors '{sname}' ({', '.join(chans)}), tracks pooled", header, rows,
                            note="Accuracy (points against 'ideal'), share of the distance classified and bias per "
                                 "world and variant; 'k × 2+': k buffers off by two classes or more."))
    blocks += _knowledge_tables(rob)
    if rob.get("targets"):
        n_met = sum(t["passed"] is True for t in rob["targets"])
        blocks.append(Table(f"Issue 9's targets (ours for the IMU), configuration '{rob['configs'][-1]['name']}': "
                            f"{n_met} of {len(rob['targets'])} met", ["Item", "Ours", "Target", "Verdict", "Note"],
                            [[t["item"], t["ours"], t["threshold"], _verdict(t["passed"]), t.get("note", "")]
                             for t in rob["targets"]], verdict_col=3,
                            note="Targets of scenarios/validation/targets.py (REALISTIC, REALISTIC_IMU) on this "
                                 "run's cells; tests/scenarios/validation/test_realistic_targets.py holds them "
                                 "(marked as expected to fail, strictly, where not reached)."))
    trows = []
    for r in rob["rows"]:
        trows.append([r["world"], r["track"], f"'{r['variant']}'", r["sensor_set"], _pc(r["accuracy"], 1),
                      f"{100 * r['ci95'][0]:.1f}-{100 * r['ci95'][1]:.1f} %" if r["ci95"][0] is not None else "–",
                      str(r["n"]), _pc(r["share_classified"], 1), _bias(r["bias_classes"]), str(r["errors_2plus"])])
    c0 = (rob.get("configs") or [{}])[0]  # the rows are the first configuration's
    which = "" if not c0.get("name") else f" ('{c0['name']}'" + (f"; {c0['sample']}" if c0.get("sample") else "") + ")"
    blocks.append(Table("Every cell, per track" + which, ["World", "Track", "Variant", "Sensors", "Accuracy",
                                                          "95 % CI (Wilson)", "Buffers", "Classified", "Bias",
                                                          "2+ errors"], trows))
    drows = []
    diag = rob.get("diagnostics", {})
    for w in worlds:
        for t in rob["tracks"]:
            d = diag.get(w, {}).get(t)
            if d is None:
                continue
            drows.append([w, t, f"{100 * d['lift_off_share']['front']:.1f} / {100 * d['lift_off_share']['rear']:.1f} %",
                          f"{1e3 * d['max_travel_m']['front']:.0f} / {1e3 * d['max_travel_m']['rear']:.0f} mm",
                          str(d["frames"] - d["frames_received"])])
    if drows:
        blocks.append(Table("The twin's truth per world and track", ["World", "Track", "Unloaded front / rear",
                                                                   "Max travel front / rear", "Frames lost"], drows,
                            note="Share of time a tyre is unloaded (where it cannot lift off, it pulls), largest "
                                 "travel from full extension, frames lost on the CAN bus."))
    blocks.append(Para(f"Wall time of this run: {rob['wall_time_s']:.1f} s.", "note"))
    return Section("robustness", "Robustness: the reality twin (issue 9)", blocks)


def _knowledge_tables(rob: dict) -> list:
    """What the estimator knows (issue 9 part 3): per sensor set, each world and variant
    under each configuration of ``rob["configs"]`` -- accuracy, share classified and
    the share with a lower bound (and how many bounds held)."""
    cfgs = rob.get("configs") or []
    if len(cfgs) < 2:
        return []
    out = [Para("What the estimator knows: " + "; ".join(
        f"'{c['name']}' = {c['label']}" + (f" ({c['sample']})" if c.get("sample") else "") for c in cfgs) + ". "
                "A buffer rejected by a validity check (lift-off, travel limit, clipping, impulsive) stays "
                "unclassified with its reason; with the deflections it keeps its estimate as a lower bound "
                "(\"at least F\"), counted as bounded, not as classified.", "note")]
    cal = next((c["calibration"] for c in cfgs if c.get("calibration")), {})
    if cal:
        out.append(Para("Calibration per world (tuning seed " +
                        ", ".join(sorted({str(v["seed"]) for v in cal.values()})) + ": the payload from its ramp "
                        "ride, the contact length, the tyre model and the seal friction from its ramp and "
                        "constant-speed rides; U = the unilateral tyre, a tyre that cannot pull; F = the front "
                        "seal friction fitted, the rear's half of it): " + "; ".join(
                            f"{w}: payload {v['payload_kg']:+.1f} kg, contact length "
                            + ("–" if v["contact_length_m"] is None else f"{1e3 * v['contact_length_m']:.0f} mm")
                            + (" U" if v.get("unilateral_tyre") else "")
                            + (f" F {v['friction_front_n']:.0f} N" if v.get("friction_front_n") else "")
                            for w, v in cal.items()) + ".", "note"))
    for ss in rob["sensor_sets"]:
        sname = ss["name"]
        header = ["World", "Variant"]
        for c in cfgs:
            header += [f"'{c['name']}' accuracy", f"'{c['name']}' classified + bounded"]
        cells = {c["name"]: {(r["world"], r["variant"]): r for r in c["pooled"] if r["sensor_set"] == sname}
                 for c in cfgs}
        rows = []
        for w in rob["worlds"]:
            for v in rob["variants"]:
                row = [w, f"'{v}'"]
                for c in cfgs:
                    r = cells[c["name"]][(w, v)]
                    acc = _pc(r["accuracy"], 1) + (f", {r['errors_2plus']} × 2+" if r["errors_2plus"] else "")
                    sb = r.get("share_bounded") or 0.0
                    b = r.get("bounds") or {"n": 0, "right": 0}
                    cl = _pc(r["share_classified"], 0) + (f" + {_pc(sb, 0)} ({b['right']}/{b['n']} held)" if b["n"] else "")
                    row += [acc, cl]
                rows.append(row)
        out.append(Table(f"What the estimator knows, sensors '{sname}', tracks pooled", header, rows,
                         note="Accuracy of the classified buffers ('k × 2+': errors of two classes or more); share "
                              "of the distance classified + share bounded (bounds that held: true class at least "
                              "the bound)."))
    return out


def _meta(data: dict) -> Section:
    meta = data["meta"]
    v = meta["versions"]
    git = meta.get("git") or {}
    blocks = [Table("Package versions", ["Package", "Version"], [[k, str(x)] for k, x in v.items()]),
              Table("Source", ["Item", "Value"],
                    [["git commit", str(git.get("commit"))], ["branch", str(git.get("branch"))],
                     ["uncommitted changes", str(git.get("dirty"))], ["platform", meta.get("platform", "")],
                     ["created (UTC)", meta.get("created_utc", "")], ["quick run", str(meta.get("quick"))],
                     ["data schema", data.get("schema", "")]])]
    s = meta["seeds"]
    srows = [["profile rides (test track of the first)", _seeds(s["profile"])],
             ["profile tuning seeds (not used)", _seeds(s.get("profile_tuning_seeds", []))],
             ["curvy road sensor noise", _seeds(s["curves"])], ["mountain road sensor noise", _seeds(s["hills"])]]
    if "robustness" in s:
        srows += [["reality twin (realistic)", _seeds(s["robustness"])],
                  ["reality twin tuning seeds (not used)", _seeds(s.get("robustness_tuning_seeds", []))]]
    srows += [
             ["Table 1 profiles: root seed", str(s["table1_root"])]]
    blocks.append(Table("Seeds", ["Use", "Seeds"], srows))
    blocks.append(Table("Scenario files", ["Scenario", "File", "SHA-256"],
                        [[f["name"], f["path"], f["sha256"]] for f in meta["scenario_files"]]))
    blocks.append(Table("Wall time", ["Part", "Time [s]"],
                        [[k.removesuffix("_s"), _f(x, ".2f")] for k, x in meta["wall_time_s"].items()]))
    blocks += [Para(n, "note") for n in meta.get("notes", [])]
    return Section("meta", "Run metadata", blocks)


def document(data: dict) -> list:
    """The report as a list of :class:`Section` (shared by the HTML and the PDF)."""
    secs = [_summary(data), _model(data), _roads(data), _profile(data), _curves(data), _hills(data),
            _robustness(data), _meta(data)]
    secs = [sec for sec in secs if sec is not None]
    for sec in secs:
        for b in sec.blocks:
            if isinstance(b, Fig):
                b.make = figures.FIGURES[b.id]
    return secs


# ------------------------------------------------------------------------------ build
def build(data: dict, out: Path) -> dict:
    """Write ``out/report.html`` and ``out/report.pdf`` from the results' dict.

    Parameters
    ----------
    data : dict
        As returned by :func:`scenarios.report_runner.collect` (or loaded from its JSON).
    out : pathlib.Path
        Output folder (created if missing).

    Returns
    -------
    dict
        ``{"html": Path, "pdf": Path}``.

    Notes
    -----
    For a fixed ``data`` both files are byte-identical between builds (fixed SVG hash
    salt, no dates in the SVG or PDF metadata).
    """
    import matplotlib

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sections = document(data)
    numbers = figure_numbers(sections)
    with matplotlib.rc_context(RC):
        figs, svgs = {}, {}
        for s in sections:
            for b in s.blocks:
                if isinstance(b, Fig):
                    # lay the figure out once, above the room the PDF page keeps for its
                    # caption; the SVG leaves that room out, the PDF page reuses the layout
                    fig = b.make(data)
                    frac = pdf.caption_fraction(pdf.figure_caption(b, numbers[b.id]))
                    _layout_once(fig, frac)
                    svgs[b.id] = html.svg_bytes(fig, crop_bottom=frac)
                    figs[b.id] = fig
        html_path = out / "report.html"
        html_path.write_text(html.render(data, sections, svgs), encoding="utf-8")
        pdf_path = out / "report.pdf"
        pdf.render(data, sections, figs, pdf_path)
    return {"html": html_path, "pdf": pdf_path}


def _layout_once(fig, bottom: float) -> None:
    """Run the figure's constrained layout once, above the bottom fraction ``bottom`` of
    the page, then freeze it: the SVG and the PDF page are drawn with the same
    positions, and without the layout's extra draw passes (about half of the time)."""
    engine = fig.get_layout_engine()
    if engine is None or not hasattr(engine, "set"):
        return
    engine.set(rect=(0.0, bottom, 1.0, 1.0 - bottom - TOP_MARGIN))
    engine.execute(fig)
    fig.set_layout_engine("none")
    # a placeholder engine (kept when a colorbar exists) still triggers a dry-run draw
    # in every savefig; the positions are final, so drop it
    if fig.get_layout_engine() is not None:
        fig._layout_engine = None


#: Fraction of the page height kept free above every figure (the PDF page's top margin).
TOP_MARGIN: float = 0.02

#: matplotlib settings of every report figure (deterministic SVG ids, embedded text as paths).
RC: dict = {"svg.hashsalt": "roadclass-report", "svg.fonttype": "path", "pdf.fonttype": 42,
            "font.size": 10, "axes.titlesize": 11, "figure.dpi": 100}


def main(argv=None) -> int:  # pragma: no cover - thin wrapper
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print("usage: python -m reports.build REPORT_DATA.json [OUT_DIR]", file=sys.stderr)
        return 2
    data = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
    out = Path(argv[1]) if len(argv) > 1 else Path(argv[0]).parent
    for p in build(data, out).values():
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
