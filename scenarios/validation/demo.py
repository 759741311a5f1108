"""The ``roadclass demo``: the paper's A-H test track, one ride over it, Fig. 3/4/6, Table 1.

:func:`run_demo` rebuilds the material of the paper's Sec. 5.1-5.3 and the validation
ride of Sec. 6.3 from the project's models and writes it into one folder:

==============================  ============================================================
``fig4_test_track.png/.svg``    the A-H test track z(x), its 100 m block RMS per class and a
                                detailed class-C extract (the paper, Fig. 4)
``fig3_psd_class_c.png/.svg``   Welch PSD of the track's class-C segment against the ISO 8608
                                class ranges, with its straight-line fit (the paper, Fig. 3)
``fig6_bode_15ms.png/.svg``     |H_ft| and |H_rr| at v = 15 m/s with the four vibration modes
                                (the paper, Fig. 6)
``simulation_a_to_h.png/.svg``  speed, road under the front wheel, spring deflections and
                                their 1 s RMS over the 800 s ride (the paper, Fig. 13, upper
                                and middle panels)
``table1_iri.txt/.json``        IRI of generated class A-H roads in both amplitude
                                conventions against the paper's Table 1
``modes.json``                  natural frequency and damping of the four modes
``demo_summary.json``           seed, track, ride, per-class ride statistics, wall times
==============================  ============================================================

The figures are drawn by :mod:`roadclass.reports.figures` (the same functions as the
validation report's) from plain data computed here: :func:`track_data` (Fig. 4),
:func:`psd_data` (Fig. 3), :func:`bode_data` (Fig. 6) and :func:`ride_data`.

The track and the ride
----------------------
Segment lengths come from :func:`models.road.ramp_track_segments`: each class is driven
for 100 s with constant acceleration from 3 m/s to its v_max (Table 1), which is
:func:`models.simulate.paper_ramp`.  The simulator puts the rear wheel at x = 0, so the
front wheel starts at x = p (wheelbase, 1.5 m, the paper's Table 2); the first segment is
lengthened by p so that the front wheel crosses every class boundary exactly when the
speed ramp restarts (t = 100 s, 200 s, ...).  The track uses the ISO 8608 amplitude
convention (one-sided PSD, the project default), so its class-C segment carries
G_d(n0) = 256e-6 m^3 and not half of it.

Randomness
----------
All random numbers derive from the one ``seed``: ``numpy.random.SeedSequence(seed)``
yields the integer seed of the track and of every Table 1 profile.  They are written to
the JSON files, so each profile can be regenerated on its own with
``generate_profile(road_class, length, dx, seed=...)``.
"""
from __future__ import annotations

import math
import numbers
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from roadclass.estimators.profile import static_wheel_loads
from roadclass.models import iso8608
from roadclass.models.iri import iri
from roadclass.models.iso8608 import BAND_MAX, BAND_MIN, N0, ROAD_CLASSES
from roadclass.models.road import CONVENTIONS, build_track, generate_profile, ramp_track_segments, welch_psd
from roadclass.models.simulate import paper_ramp, simulate
from roadclass.models.vehicle import OUTPUTS, FullVehicleModel
from roadclass.scenarios.jsonio import write_json
from roadclass.scenarios.validation import targets

__all__ = [
    "FIT_BAND",
    "BODE_SPEED",
    "TABLE1_LENGTH",
    "TABLE1_SEEDS_PER_CLASS",
    "TABLE1_DX",
    "run_demo",
    "table1",
    "track_data",
    "psd_data",
    "bode_data",
    "ride_data",
    "envelope",
]

#: Spatial band of the ISO 8608 straight-line fit [cycles/m] (the paper, Eq. 12).
FIT_BAND: tuple[float, float] = (0.011, 2.83)

#: Speed of the Bode plot [m/s] (the paper, Fig. 6).
BODE_SPEED: float = 15.0

#: Length of each Table 1 profile [m], its sampling step [m] and profiles per class.
TABLE1_LENGTH: float = 4000.0
TABLE1_DX: float = 0.01
TABLE1_SEEDS_PER_CLASS: int = 3

#: Sampling step of the test track [m].
TRACK_DX: float = 0.01

#: Welch segment for the class-C PSD [m]: about seven 50 %-overlapping segments in the
#: 1.6 km class-C stretch, bins every 0.0025 cycles/m (four below 0.011 cycles/m).
PSD_SEGMENT: float = 400.0

#: Block lengths of the RMS panels: along the track [m] and over time [s].
TRACK_RMS_BLOCK: float = 100.0
RIDE_RMS_BLOCK: float = 1.0

#: Length of the detailed class-C extract of Fig. 4 [m].
EXTRACT_LENGTH: float = 100.0

#: Output file stem -> figure of ``reports.figures`` (all drawing lives there).
_FIGURES = {"fig4_test_track": "fig4_track", "fig3_psd_class_c": "fig3_psd", "fig6_bode_15ms": "fig6_bode",
            "simulation_a_to_h": "ride_a_to_h"}

_SQRT2_NOTE = (
    "ISO 8608 defines G_d(n) as a one-sided PSD: a sinusoid of amplitude A carries the "
    "variance A^2/2, so a road with PSD G_d(n) needs A_i = sqrt(2 G_d(n_i) dn). The paper "
    "prints A_i = sqrt(G_d(n_i) dn) (Eq. 14), which gives half the PSD, i.e. amplitudes "
    "1/sqrt(2) of the ISO ones. The IRI is linear in the profile amplitude, so the 'iso' "
    "values are sqrt(2) = 1.414 times the 'paper' values (exactly, per profile: both "
    "conventions use the same phases). The paper's Table 1 matches the 'paper' convention."
)


# ------------------------------------------------------------------------ public entry
def run_demo(out: Path, seed: int = 2024) -> list[Path]:
    """Build the A-H track, ride it, and write the paper's Fig. 3, 4, 6 and Table 1.

    Parameters
    ----------
    out : pathlib.Path or str
        Output folder; created (with parents) if missing.
    seed : int, optional
        Non-negative root seed of every random number of the demo (track phases and
        the Table 1 profiles).

    Returns
    -------
    list of pathlib.Path
        The files written, in the order of the module docstring's table.

    Raises
    ------
    OSError
        If ``out`` cannot be created or written to (checked before any computation);
        the message names the folder and the reason.
    ValueError
        If ``seed`` is not a non-negative integer.
    """
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    out = _prepare_out(out)
    t_total = time.perf_counter()
    wall: dict[str, float] = {}

    # Seeds: one for the track, TABLE1_SEEDS_PER_CLASS per class for Table 1.
    state = np.random.SeedSequence(seed).generate_state(
        1 + len(ROAD_CLASSES) * TABLE1_SEEDS_PER_CLASS, dtype=np.uint32
    )
    track_seed = int(state[0])
    table_seeds = {
        c: [int(s) for s in state[1 + k * TABLE1_SEEDS_PER_CLASS: 1 + (k + 1) * TABLE1_SEEDS_PER_CLASS]]
        for k, c in enumerate(ROAD_CLASSES)
    }

    # -- track and ride (the paper, Sec. 5.2 and 6.3) ---------------------------------
    t = time.perf_counter()
    model = FullVehicleModel()
    p = model.params.p
    segments = ramp_track_segments()
    segments[0] = (segments[0][0], segments[0][1] + p)  # front wheel starts at x = p
    track = build_track(segments, TRACK_DX, seed=track_seed)
    wall["track_s"] = time.perf_counter() - t

    t = time.perf_counter()
    ride = simulate(model, track, paper_ramp())
    wall["simulation_s"] = time.perf_counter() - t

    # -- Table 1 --------------------------------------------------------------------
    t = time.perf_counter()
    table = table1(table_seeds)
    wall["table1_s"] = time.perf_counter() - t

    # -- figures --------------------------------------------------------------------
    from roadclass.reports import figures  # matplotlib only when figures are drawn

    t = time.perf_counter()
    written: list[Path] = []
    psd = psd_data(track)
    data = {"labels": list(ROAD_CLASSES),
            "model": {"bode": bode_data(model), "modes": [m.to_dict() for m in model.modes()]},
            "roads": {"track": track_data(track, seed=track_seed), "psd": psd},
            "ride": ride_data(ride, track)}
    for name, fig_id in _FIGURES.items():
        written += _save(figures.FIGURES[fig_id](data), out / name)
    fit = {"segment_m": psd["segment_m"], "welch_segment_m": psd["welch_segment_m"],
           "fit_band_cycles_per_m": psd["fit_band"], "fit_method": psd["fit_method"],
           "gd_n0_fit_m3": psd["gd_n0_fit"], "waviness_fit": psd["waviness_fit"],
           "gd_n0_nominal_m3": psd["gd_n0_nominal"], "class_of_fit": psd["class_of_fit"]}
    wall["figures_s"] = time.perf_counter() - t

    # -- tables and summaries -------------------------------------------------------
    written.append(_write_text(out / "table1_iri.txt", _table1_text(table)))
    written.append(write_json(table, out / "table1_iri.json", sort_keys=False))
    modes = {
        "description": "Vibration modes of the 4-DOF full-vehicle model (the paper, Sec. 5.3, "
                       "Table 2 parameters); speed-independent (the rear-wheel delay p/v "
                       "acts on the input, not on the poles).",
        "vehicle": model.params.to_dict(),
        "modes": [m.to_dict() for m in model.modes()],
    }
    written.append(write_json(modes, out / "modes.json", sort_keys=False))
    wall["total_s"] = time.perf_counter() - t_total
    summary = {
        "seed": seed,
        "derived_seeds": {"track": track_seed, "table1": table_seeds},
        "track": {
            "length_m": float(track.length),
            "dx_m": float(track.dx),
            "convention": track.convention,
            "generator": track.generator,
            "band_cycles_per_m": [BAND_MIN, BAND_MAX],
            "segments": track.segments(),
            "first_segment_lengthened_by_wheelbase_m": float(p),
        },
        "simulation": {
            "duration_s": float(ride.time[-1] - ride.time[0]),
            "distance_front_wheel_m": float(ride.x_front[-1] - ride.x_front[0]),
            "x_front_start_m": float(ride.x_front[0]),
            "x_front_end_m": float(ride.x_front[-1]),
            "fs_hz": float(ride.fs),
            "n_samples": int(ride.time.size),
            "meta": ride.meta,
        },
        "class_c_psd_fit": fit,
        "ride_statistics": _ride_statistics(ride, track, model),
        "wall_time_s": {k[:-2]: round(v, 3) for k, v in wall.items()},
        "files": [p_.name for p_ in written] + ["demo_summary.json"],
    }
    written.append(write_json(summary, out / "demo_summary.json", sort_keys=False))
    return written


# ------------------------------------------------------------------------------ output
def _prepare_out(out) -> Path:
    """Create ``out`` and check that a file can be written there (fail before the work)."""
    if not isinstance(out, (str, os.PathLike)):
        raise TypeError(f"out: expected a path, got {type(out).__name__}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"out: output folder {str(out)!r} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise OSError(f"out: cannot write to output folder {str(out)!r}: {reason}") from exc
    return out


def _save(fig, stem: Path) -> list[Path]:
    import matplotlib

    paths = []
    with matplotlib.rc_context({"svg.hashsalt": "roadclass-demo"}):
        for ext, kw in (("png", {"dpi": 150}), ("svg", {"metadata": {"Date": None}})):
            path = stem.with_suffix("." + ext)
            fig.savefig(path, format=ext, **kw)
            paths.append(path)
    return paths


def _write_text(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- Table 1
def table1(seeds: dict[str, list[int]]) -> dict:
    """Mean IRI per class of generated profiles in both amplitude conventions."""
    classes = {}
    for c in ROAD_CLASSES:
        spec = iso8608.class_spec(c)
        each = {}
        for conv in ("paper", "iso"):
            each[conv] = [
                float(iri(generate_profile(c, TABLE1_LENGTH, TABLE1_DX, convention=conv, seed=s).z,
                          TABLE1_DX).iri)
                for s in seeds[c]
            ]
        paper_mean = float(np.mean(each["paper"]))
        iso_mean = float(np.mean(each["iso"]))
        classes[c] = {
            "gd_n0_m3": spec.gd_n0_mean,
            "iri_table1_m_per_km": spec.iri_paper,
            "iri_paper_convention_m_per_km": paper_mean,
            "iri_iso_convention_m_per_km": iso_mean,
            "ratio_paper_convention_to_table1": paper_mean / spec.iri_paper,
            "ratio_iso_convention_to_table1": iso_mean / spec.iri_paper,
            "ratio_iso_to_paper_convention": iso_mean / paper_mean,
            "v_max_m_per_s": spec.v_max,
            "description": spec.description,
            "iri_paper_convention_each_m_per_km": each["paper"],
            "iri_iso_convention_each_m_per_km": each["iso"],
            "seeds": seeds[c],
        }
    return {
        "title": "IRI of generated ISO 8608 roads against the paper's Table 1",
        "settings": {
            "profile_length_m": TABLE1_LENGTH,
            "dx_m": TABLE1_DX,
            "profiles_per_class": TABLE1_SEEDS_PER_CLASS,
            "band_cycles_per_m": [BAND_MIN, BAND_MAX],
            "waviness": iso8608.WAVINESS,
            "generator": "models.road.generate_profile (sum of sinusoids, Eq. 13-14)",
            "iri": "models.iri.iri (ASTM E1926: Golden Car at 80 km/h, 250 mm moving average)",
        },
        "classes": classes,
        "note": _SQRT2_NOTE,
    }


def _table1_text(table: dict) -> str:
    s = table["settings"]
    lines = [
        "Table 1 (the paper): IRI of generated ISO 8608 roads, reproduced",
        f"{s['profiles_per_class']} profiles of {s['profile_length_m'] / 1000:g} km per class, "
        f"dx = {s['dx_m'] * 100:g} cm, band {s['band_cycles_per_m'][0]:.4f}-"
        f"{s['band_cycles_per_m'][1]:.2f} cycles/m, w = {s['waviness']:g}; IRI per ASTM E1926.",
        "",
        "class  G_d(n0)     IRI Table 1  IRI 'paper'  ratio to  IRI 'iso'  ratio to  iso /   v_max",
        "       [1e-6 m^3]  [m/km]       [m/km]       Table 1   [m/km]     Table 1   paper   [m/s]",
        "-" * 91,
    ]
    for c, r in table["classes"].items():
        lines.append(
            f"{c:<5}  {r['gd_n0_m3'] * 1e6:>9.0f}  {r['iri_table1_m_per_km']:>11.1f}  "
            f"{r['iri_paper_convention_m_per_km']:>11.2f}  {r['ratio_paper_convention_to_table1']:>8.3f}  "
            f"{r['iri_iso_convention_m_per_km']:>9.2f}  {r['ratio_iso_convention_to_table1']:>8.3f}  "
            f"{r['ratio_iso_to_paper_convention']:>6.4f}  {r['v_max_m_per_s']:>5.0f}"
        )
    lines += [
        "",
        "'paper': amplitudes A_i = sqrt(G_d dn) as printed in the paper's Eq. 14 (half the PSD);",
        "'iso':   amplitudes A_i = sqrt(2 G_d dn), the one-sided PSD of ISO 8608.",
        "Class E: the paper prints G_d(n0) = 4094e-6 m^3; ISO 8608's geometric mean 4096e-6 is used.",
        "",
    ]
    words, line = table["note"].split(), "Note:"
    for w in words:  # wrap the note at ~90 characters
        if len(line) + 1 + len(w) > 90:
            lines.append(line)
            line = "     " + w
        else:
            line += " " + w
    lines.append(line)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- ride statistics
def _ride_statistics(ride, track, model) -> dict:
    """Per class: speed range, RMS and peak spring deflections, approximate tyre lift-off.

    Lift-off is flagged where the dynamic tyre compression z_R - z_wheel (stiffness part
    of the tyre force only) falls below minus the static tyre deflection F_static / k_T,
    i.e. where a real tyre would leave the road; the linear model keeps pulling on it.
    """
    prm = model.params
    static_front, static_rear = static_wheel_loads(prm)  # [N]
    cls = track.class_at(np.clip(ride.x_front, 0.0, track.length), as_index=True)
    out = {"liftoff_definition": (
        "fraction of samples with z_wheel - z_R > F_static / k_T (tyre stiffness part only); "
        f"F_static front {static_front:.0f} N, rear {static_rear:.0f} N"
    )}
    for k, c in enumerate(ROAD_CLASSES):
        sel = cls == k
        if not sel.any():
            continue
        s_ft, s_rr = ride.outputs["s_ft"][sel], ride.outputs["s_rr"][sel]
        lift_f = (ride.outputs["z_ft"][sel] - ride.road_front[sel]) > static_front / prm.k_T
        lift_r = (ride.outputs["z_rr"][sel] - ride.road_rear[sel]) > static_rear / prm.k_T
        out[c] = {
            "duration_s": float(sel.sum() / ride.fs),
            "speed_min_m_per_s": float(ride.speed[sel].min()),
            "speed_max_m_per_s": float(ride.speed[sel].max()),
            "road_rms_m": float(np.std(ride.road_front[sel])),
            "s_ft_rms_mm": float(1e3 * np.sqrt(np.mean(s_ft**2))),
            "s_rr_rms_mm": float(1e3 * np.sqrt(np.mean(s_rr**2))),
            "s_ft_peak_mm": float(1e3 * np.abs(s_ft).max()),
            "s_rr_peak_mm": float(1e3 * np.abs(s_rr).max()),
            "tyre_liftoff_fraction_front": float(lift_f.mean()),
            "tyre_liftoff_fraction_rear": float(lift_r.mean()),
        }
    return out


# -------------------------------------------------------------------- figure data
def _sig(a, digits: int = 6) -> list:
    """Array rounded to ``digits`` significant digits (figure arrays), NaN -> None."""
    return [float(f"{x:.{digits}g}") if math.isfinite(x) else None
            for x in np.asarray(a, dtype=float).ravel().tolist()]


def envelope(x: np.ndarray, y: np.ndarray, n_bins: int):
    """Min/max envelope of y in ``n_bins`` bins (keeps every peak of a long signal while
    plotting a few thousand points); returns (x, y) zig-zagging min -> max per bin."""
    if y.size <= 2 * n_bins:
        return x, y
    edges = np.linspace(0, y.size, n_bins + 1).astype(np.intp)
    lo = np.minimum.reduceat(y, edges[:-1])
    hi = np.maximum.reduceat(y, edges[:-1])
    xm = 0.5 * (x[edges[:-1]] + x[edges[1:] - 1])
    return np.repeat(xm, 2), np.column_stack([lo, hi]).ravel()


def _block_rms(y: np.ndarray, block: int) -> np.ndarray:
    n = y.size // block
    return np.sqrt(np.mean(y[: n * block].reshape(n, block) ** 2, axis=1))


def _iso_rms(road_class: str, convention: str = "iso") -> float:
    """RMS [m] of a w = 2 ISO 8608 road over the generator band BAND_MIN ... BAND_MAX."""
    var = CONVENTIONS[convention] * iso8608.gd_n0(road_class) * N0**2 * (1 / BAND_MIN - 1 / BAND_MAX)
    return math.sqrt(var)


def _third_octave_means(n: np.ndarray, g: np.ndarray, band: tuple[float, float]):
    """Linear-domain means of the PSD bins in ISO third-octave bands whose centre
    0.1 * 2**(k/3) [cycles/m] lies in ``band``; returns (centres, means)."""
    k = np.arange(math.ceil(3 * math.log2(band[0] / N0)), math.floor(3 * math.log2(band[1] / N0)) + 1)
    centres = N0 * 2.0 ** (k / 3.0)
    lo, hi = centres * 2 ** (-1 / 6), centres * 2 ** (1 / 6)
    means = np.array([g[(n >= a) & (n < b)].mean() if np.any((n >= a) & (n < b)) else np.nan
                      for a, b in zip(lo, hi)])
    ok = np.isfinite(means)
    return centres[ok], means[ok]


def track_data(track, seed=None) -> dict:
    """The paper, Fig. 4, as plain data (``reports.figures.fig_track``): the whole track
    as a min/max envelope per class, its 100 m block RMS against the class's expected
    RMS, and a detailed class-C extract."""
    segs = track.segments()
    env, blocks = [], []
    block = int(round(TRACK_RMS_BLOCK / track.dx))
    for s in segs:
        m0, m1 = int(round(s["start_m"] / track.dx)), int(round(s["end_m"] / track.dx))
        xe, ze = envelope(track.x[m0:m1] / 1000.0, track.z[m0:m1], max(50, int(3000 * (m1 - m0) / track.n_points)))
        env.append({"road_class": s["road_class"], "x_km": _sig(xe), "z_m": _sig(ze, 5)})
        rms = _block_rms(track.z[m0:m1], block)
        xb = (s["start_m"] + (np.arange(rms.size) + 0.5) * TRACK_RMS_BLOCK) / 1000.0
        blocks.append({"road_class": s["road_class"], "x_km": _sig(xb), "rms_m": _sig(rms, 5),
                       "expected_rms_m": _iso_rms(s["road_class"], track.convention)})
    sc = next(s for s in segs if s["road_class"] == "C")
    x0 = round(0.5 * (sc["start_m"] + sc["end_m"] - EXTRACT_LENGTH))
    m0, m1 = int(round(x0 / track.dx)), int(round((x0 + EXTRACT_LENGTH) / track.dx))
    extract = {"x_m": _sig(track.x[m0:m1:2]), "z_m": _sig(track.z[m0:m1:2], 5), "step_m": 2 * track.dx}
    return {"segments": segs, "envelope": env, "blocks": blocks, "block_m": TRACK_RMS_BLOCK, "extract": extract,
            "length_m": float(track.length), "dx_m": float(track.dx), "convention": track.convention,
            "generator": track.generator, "seed": seed, "band": [BAND_MIN, BAND_MAX]}


def _class_bands(n: np.ndarray) -> dict:
    """ISO 8608 class ranges G_d(n) (Eq. 12, w = 2) on the grid ``n`` [cycles/m]."""
    out = {"n": _sig(n), "lower": {}, "upper": {}, "mean": {}}
    for c in ROAD_CLASSES:
        s = iso8608.class_spec(c)
        out["lower"][c] = _sig(iso8608.displacement_psd(n, s.gd_n0_lower), 5)
        out["upper"][c] = _sig(iso8608.displacement_psd(n, s.gd_n0_upper), 5)
        out["mean"][c] = _sig(iso8608.displacement_psd(n, s.gd_n0_mean), 5)
    return out


def psd_data(track, transition_m: float = 20.0) -> dict:
    """The paper, Fig. 3, as plain data (``reports.figures.fig_psd``): Welch PSD of the
    track's class-C segment, its straight-line ISO 8608 fit and the class ranges.

    The fit is the least-squares line of log10 G on log10 n (Eq. 12 with free w) through
    the linear-domain means of the Welch bins in third-octave bands between 0.011 and
    2.83 cycles/m.  The band means weight every third octave equally (raw Welch bins
    are spaced linearly, so 90 % of them would lie in the top decade) and average the
    PSD before taking its logarithm, which avoids the downward bias of a mean of
    log-PSD values.  Half of ``transition_m`` [m] (the crossfade) is skipped at both ends.
    """
    sc = next(s for s in track.segments() if s["road_class"] == "C")
    half_fade = max(transition_m, 20.0) / 2
    a = int(round((sc["start_m"] + half_fade) / track.dx))
    b = int(round((sc["end_m"] - half_fade) / track.dx))
    n, g = welch_psd(track.z[a:b], track.dx, nperseg=int(round(PSD_SEGMENT / track.dx)))
    nc, gm = _third_octave_means(n, g, FIT_BAND)
    slope, intercept = np.polyfit(np.log10(nc / N0), np.log10(gm), 1)
    gd_fit, w_fit = float(10.0 ** intercept), float(-slope)
    keep = (n > 0) & (n <= 10.0)
    nf = np.geomspace(*FIT_BAND, 50)
    return {"segment_m": [a * track.dx, b * track.dx], "welch_segment_m": PSD_SEGMENT,
            "n": _sig(n[keep]), "psd": _sig(g[keep], 5), "band_n": _sig(nc), "band_mean": _sig(gm, 6),
            "fit_band": list(FIT_BAND), "gd_n0_fit": gd_fit,
            "fit_method": "least squares of log10 G on log10 n through third-octave band means",
            "fit_line": {"n": _sig(nf), "psd": _sig(gd_fit * (nf / N0) ** (-w_fit), 6)},
            "waviness_fit": w_fit,
            "gd_n0_nominal": iso8608.gd_n0("C") * (0.5 if track.convention == "paper" else 1.0),
            "class_of_fit": iso8608.class_from_gd_n0(gd_fit),
            "class_bands": _class_bands(np.geomspace(0.004, 8.0, 120)), "n0": N0,
            "generator_band": [BAND_MIN, BAND_MAX]}


def bode_data(model, speed: float = BODE_SPEED) -> dict:
    """The paper, Fig. 6, as plain data (``reports.figures.fig_bode_15``): |H_ft|, |H_rr|
    at ``speed`` [m/s] and the rear-wheel delay p / v [s]."""
    f = np.geomspace(0.1, 50.0, 600)
    H = model.frequency_response(f, speed)
    i_ft, i_rr = OUTPUTS.index("s_ft"), OUTPUTS.index("s_rr")
    return {"speed": speed, "f_hz": _sig(f), "mag_ft": _sig(np.abs(H[i_ft]), 5), "mag_rr": _sig(np.abs(H[i_rr]), 5),
            "delay_s": model.params.p / speed}


def ride_data(ride, track) -> dict:
    """The ride over the A-H track as plain data (``reports.figures.fig_ride``): speed,
    road under the front wheel and spring deflections (min/max envelopes), their 1 s RMS
    and the class segments in time."""
    t = ride.time
    n_bins = 3000
    cls = track.class_at(np.clip(ride.x_front, 0.0, track.length), as_index=True)
    changes = np.flatnonzero(np.diff(cls)) + 1
    starts, ends = np.concatenate([[0], changes]), np.concatenate([changes, [t.size]])
    segs = [{"road_class": ROAD_CLASSES[int(cls[a])], "t0": float(t[a]), "t1": float(t[b - 1]),
             "v_max": iso8608.class_spec(ROAD_CLASSES[int(cls[a])]).v_max} for a, b in zip(starts, ends)]
    block = int(round(RIDE_RMS_BLOCK * ride.fs))
    out = {"segments": segs, "rms_block_s": RIDE_RMS_BLOCK, "spring_travel_m": list(targets.SPRING_TRAVEL_M)}
    out["speed"] = dict(zip(("t", "v"), map(_sig, envelope(t, ride.speed, n_bins))))
    out["road"] = dict(zip(("t", "z_m"), map(_sig, envelope(t, ride.road_front, n_bins))))
    for name in ("s_ft", "s_rr"):
        te, se = envelope(t, ride.outputs[name], n_bins)
        rms = _block_rms(ride.outputs[name], block)
        out[name] = {"t": _sig(te), "s_m": _sig(se, 5), "rms_t": _sig((np.arange(rms.size) + 0.5) * RIDE_RMS_BLOCK),
                     "rms_m": _sig(rms, 5)}
    return out
