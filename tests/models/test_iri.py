"""IRI (models/iri.py) against published and closed-form references.

References used (expected values never come from models/iri.py itself):

* ASTM E1926, "Standard Practice for Computing International Roughness Index of Roads
  from Longitudinal Profile Measurements", and M. W. Sayers, "On the Calculation of
  International Roughness Index from Longitudinal Road Profile", Transportation
  Research Record 1501 (1995): Golden Car k1 = 653 s^-2, k2 = 63.3 s^-2, c = 6.0 s^-1,
  mu = 0.15 at 80 km/h, and the state-transition coefficients ST, PR printed for a
  sample interval of 0.25 m.  The table is reproduced in open implementations, e.g. as
  the commented "default for 0.25" in iri.m of https://github.com/michalsorel/iri
  (code for F. Sroubek, M. Sorel, J. Zak, "Precise International Roughness Index
  Calculation", Int. J. Pavement Res. Technol., 2021, doi:10.1007/s42947-021-00097-z).
* Closed forms written here independently of the time-domain code: the Golden Car's
  complex frequency response (a 2x2 complex solve per frequency), the mean of a
  rectified sinusoid (2/pi of its amplitude) and, for random ISO 8608 roads, the mean
  of a rectified Gaussian (sqrt(2/pi) of its standard deviation).
* An independent slower method: scipy's RK45 on the continuous quarter car.
* The paper's Table 1 for the IRI of generated ISO 8608 roads.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from roadclass.models import iri as iri_mod
from roadclass.models.iri import IRIResult, iri, state_transition

# Golden Car as printed in ASTM E1926 / World Bank TP 45-46 (typed in, not imported).
K1, K2, C, MU = 653.0, 63.3, 6.0, 0.15
V80 = 80.0 / 3.6

# ST and PR for dx = 0.25 m, as printed (ASTM E1926; Sayers 1995, TRR 1501).
PUBLISHED_ST_025 = [
    [0.9966071, 0.01091514, -0.002083274, 0.0003190145],
    [-0.5563044, 0.9438768, -0.8324718, 0.05064701],
    [0.02153176, 0.002126763, 0.7508714, 0.008221888],
    [3.335013, 0.3376467, -39.12762, 0.4347564],
]
PUBLISHED_PR_025 = [0.005476107, 1.388776, 0.2275968, 35.79262]

# The paper, Table 1: IRI of the generated class A-H roads [m/km].
TABLE1_IRI = {"A": 1.6, "B": 3.1, "C": 6.3, "D": 12.5, "E": 25.1, "F": 49.7, "G": 99.1, "H": 198.5}


def stroke_gain(wavelength, speed=V80):
    """|(z_s - z_u) / z_R| of the Golden Car for a sinusoidal road of this wavelength.

    Solved as a 2x2 complex linear system per frequency, from the equations of motion
    per unit sprung mass (independent of the state-space code under test).
    """
    wavelength = np.atleast_1d(np.asarray(wavelength, dtype=float))
    s = 2j * math.pi * speed / wavelength
    m = np.empty(wavelength.shape + (2, 2), dtype=complex)
    m[..., 0, 0] = s * s + C * s + K2
    m[..., 0, 1] = m[..., 1, 0] = -(C * s + K2)
    m[..., 1, 1] = MU * s * s + C * s + K1 + K2
    rhs = np.broadcast_to(np.array([0.0, K1], dtype=complex), wavelength.shape + (2,))
    zs_zu = np.linalg.solve(m, rhs[..., None])[..., 0]  # batched 2x2 solves
    return np.abs(zs_zu[..., 0] - zs_zu[..., 1])


def sinusoid_iri(amplitude, wavelength, base=0.25):
    """Closed-form IRI [m/km] of z = a sin(2 pi x / lambda) in steady state.

    The slope has amplitude 2 pi a / lambda; the base-length difference quotient of the
    standard scales it by sin(pi b / lambda) / (pi b / lambda); the car scales it by
    the stroke gain; a rectified sinusoid averages 2/pi of its amplitude.
    """
    ma = np.sinc(base / wavelength)  # numpy sinc(x) = sin(pi x) / (pi x)
    return 1000.0 * (2.0 / math.pi) * stroke_gain(wavelength)[0] * ma * 2 * math.pi * amplitude / wavelength


# --------------------------------------------------------------------------- coefficients
def test_state_transition_matches_published_025_table():
    """ST and PR for dx = 0.25 m agree with the printed 7-digit table.

    The printed values are up to 3 units off in their 7th digit (relative 3.8e-7 at
    most), the accuracy of the single-precision arithmetic they were computed in, so
    the tolerance is 5e-7 relative.  PR1 = 0.005476107 is the difference
    1 - ST11 - ST13 of numbers near 1 (a car on a constant grade stays on it), so in
    single precision it keeps only about five digits: it is 1.8e-5 relative below the
    value the printed ST itself implies (0.00547617) and 2e-5 is allowed for it."""
    st_, pr = state_transition(0.25)
    np.testing.assert_allclose(st_, PUBLISHED_ST_025, rtol=5e-7, atol=0)
    np.testing.assert_allclose(pr[1:], PUBLISHED_PR_025[1:], rtol=1e-6, atol=0)
    assert pr[0] == pytest.approx(PUBLISHED_PR_025[0], rel=2e-5)


def test_published_table_is_a_steady_state_on_a_grade():
    """On a constant slope s the state (s, 0, s, 0) reproduces itself: PR = (I - ST) e13.
    Checked on the printed ST (to its rounding) and exactly on ours."""
    e13 = np.array([1.0, 0.0, 1.0, 0.0])
    pr_from_printed_st = (np.eye(4) - np.array(PUBLISHED_ST_025)) @ e13
    np.testing.assert_allclose(pr_from_printed_st[1:], PUBLISHED_PR_025[1:], rtol=1e-6)
    for dx in (0.01, 0.05, 0.25, 0.3048):
        st_, pr = state_transition(dx)
        np.testing.assert_allclose(pr, (np.eye(4) - st_) @ e13, rtol=1e-10, atol=1e-14)


# --------------------------------------------------------------------------- sinusoids
@pytest.mark.parametrize("wavelength", [1.0, 2.4, 5.0, 10.0, 15.4, 30.0, 60.0])
def test_sinusoid_matches_frequency_response(wavelength):
    """IRI of a sinusoid = (2/pi) |H| (2 pi a / lambda) sinc(b / lambda) * 1000, within 1 %.

    dx = 1 cm.  Segments are whole numbers of periods; the first two (where the
    start-up transient lives) are skipped, every later segment must match, and so must
    the whole profile (within 1.5 %, as it includes the transient)."""
    dx, a = 0.01, 0.002
    periods = max(1, round(120.0 / wavelength))
    seg = periods * wavelength
    x = np.arange(0.0, 12 * seg + dx / 2, dx)
    z = a * np.sin(2 * math.pi * x / wavelength)
    res = iri(z, dx, segment_length=seg)
    expected = sinusoid_iri(a, wavelength)
    np.testing.assert_allclose(res.segment_iri[2:], expected, rtol=0.01)
    assert res.iri == pytest.approx(expected, rel=0.015)


@pytest.mark.parametrize("wavelength", [5.0, 15.4, 40.0])
def test_sinusoid_at_standard_quarter_metre_spacing(wavelength):
    """At dx = 0.25 m the base is one sample (b = dx); still within 1 % for lambda >= 5 m."""
    dx, a = 0.25, 0.005
    x = np.arange(0.0, wavelength * round(3000.0 / wavelength) + dx / 2, dx)
    z = a * np.sin(2 * math.pi * x / wavelength)
    res = iri(z, dx, segment_length=wavelength * round(300.0 / wavelength))
    np.testing.assert_allclose(res.segment_iri[1:], sinusoid_iri(a, wavelength), rtol=0.01)


def test_response_peaks_near_axle_hop_and_body_bounce():
    """The IRI of unit-slope-amplitude sinusoids has two maxima over wavelength, near
    2.4 m (axle hop) and 15 m (body bounce), the sensitivity peaks usually quoted for
    the IRI (e.g. Sayers & Karamihas, The Little Book of Profiling, 1998: 2.4 m and
    15.4 m).  That text could not be retrieved to check its exact figures, so the
    test allows 10 %; the Golden Car's own frequency response puts the maxima at
    2.30 m and 15.8 m."""
    dx = 0.02
    lams = np.geomspace(1.2, 40.0, 31)
    gains = []
    for lam in lams:
        seg = lam * max(1, round(80.0 / lam))  # whole periods; skip the first (transient)
        x = np.arange(0.0, 5 * seg + dx / 2, dx)
        z = lam / (2 * math.pi) * 1e-3 * np.sin(2 * math.pi * x / lam)  # slope amplitude 1e-3
        res = iri(z, dx, segment_length=seg)
        gains.append(np.mean(res.segment_iri[1:]) / (1000 * 1e-3 * 2 / math.pi))
    gains = np.array(gains)
    interior = np.flatnonzero((gains[1:-1] > gains[:-2]) & (gains[1:-1] > gains[2:])) + 1
    peaks = lams[interior]
    assert peaks.size == 2, peaks
    assert peaks[0] == pytest.approx(2.4, rel=0.10)
    assert peaks[1] == pytest.approx(15.4, rel=0.10)
    # and the analytic curve agrees with the simulated one at the peaks
    np.testing.assert_allclose(gains[interior], stroke_gain(peaks) * np.sinc(0.25 / peaks), rtol=0.02)


# --------------------------------------------------------------------------- RK45 reference
@pytest.mark.slow
def test_matches_rk45_of_the_continuous_quarter_car():
    """Same smoothed, piecewise-linear input into the continuous Golden Car, integrated
    by RK45 (tight tolerances, one internal step per sample at most): the rectified
    stroke rate at the sample instants agrees to 1e-6 relative, which checks the exact
    discretisation.  The profile starts flat for 15 m so both start states are rest."""
    rng = np.random.default_rng(20240611)
    dx, n = 0.05, 1400
    z = np.zeros(n)
    z[300:] = np.cumsum(rng.normal(0.0, 2e-3, n - 300))
    m = round(0.25 / dx)  # 5 samples = 0.25 m base
    p = np.convolve(z, np.ones(m) / m, mode="valid")  # p_k: mean of z[k .. k+m-1]
    dt = dx / V80
    t_knots = np.arange(p.size) * dt

    def rhs(t, y):
        zs, vs, zu, vu = y
        zr = np.interp(t, t_knots, p)
        f = K2 * (zs - zu) + C * (vs - vu)
        return [vs, -f, vu, (f - K1 * (zu - zr)) / MU]

    t_eval = t_knots[1:]
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), [0.0] * 4, t_eval=t_eval, rtol=1e-10,
                    atol=1e-13, max_step=dt)
    assert sol.success
    ref = 1000.0 * np.mean(np.abs(sol.y[1] - sol.y[3])) / V80
    assert iri(z, dx).iri == pytest.approx(ref, rel=1e-6)
    assert iri(z, dx, initialization="zero").iri == pytest.approx(ref, rel=1e-6)


# --------------------------------------------------------------------------- invariances
def test_constant_slope_and_offset_give_zero():
    """A plane road (any offset and grade) has IRI 0 with the standard start; started
    level on a 3 % grade instead, the car shows a transient that the standard start
    avoids."""
    dx = 0.1
    x = np.arange(0.0, 200.0 + dx / 2, dx)
    for grade in (0.0, 0.03, -0.07):
        res = iri(1.7 + grade * x, dx, segment_length=20.0)
        assert res.iri == pytest.approx(0.0, abs=1e-9)
        np.testing.assert_allclose(res.segment_iri, 0.0, atol=1e-9)
    assert iri(0.03 * x, dx, initialization="zero").iri > 0.5
    assert iri(np.full(x.size, 3.0), dx, initialization="zero").iri == pytest.approx(0.0, abs=1e-12)


def _random_profile(seed: int, n: int = 600) -> np.ndarray:
    return np.cumsum(np.random.default_rng(seed).normal(0.0, 1e-3, n))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1),
       scale=st.floats(1e-3, 1e3).flatmap(lambda s: st.sampled_from([s, -s])))
def test_linear_in_amplitude(seed, scale):
    z = _random_profile(seed)
    assert iri(scale * z, 0.05).iri == pytest.approx(abs(scale) * iri(z, 0.05).iri, rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), offset=st.floats(-100, 100), grade=st.floats(-0.2, 0.2))
def test_offset_and_grade_do_not_change_iri(seed, offset, grade):
    """With the standard start the IRI sees only the departure from the initial grade."""
    dx = 0.05
    z = _random_profile(seed)
    x = np.arange(z.size) * dx
    a = iri(z, dx, segment_length=5.0)
    b = iri(z + offset + grade * x, dx, segment_length=5.0)
    assert b.iri == pytest.approx(a.iri, rel=1e-7, abs=1e-9)
    np.testing.assert_allclose(b.segment_iri, a.segment_iri, rtol=1e-7, atol=1e-9)


def test_segments_average_to_whole_profile():
    """The car runs through segment boundaries, so the segment values are shares of the
    one continuous response: their mean (equal-length segments) equals the whole-profile
    IRI to within the first segment's missing half base (0.125 m of 100 m)."""
    dx = 0.01
    z = np.cumsum(np.random.default_rng(7).normal(0.0, 3e-4, 100_001))
    res = iri(z, dx, segment_length=100.0)
    assert res.segment_iri.size == 10
    np.testing.assert_allclose(res.segment_start, np.arange(10) * 100.0)
    assert res.segment_length == 100.0
    assert np.mean(res.segment_iri) == pytest.approx(res.iri, rel=2e-3)
    # a trailing remainder shorter than a segment is not reported as a segment
    assert iri(z[:95_001], dx, segment_length=100.0).segment_iri.size == 9
    # no segmentation: one segment, the profile
    whole = iri(z, dx)
    assert whole.segment_iri.tolist() == [whole.iri]
    assert whole.segment_length == pytest.approx(1000.0)


def test_moving_average_is_rounded_to_samples_and_can_be_disabled():
    """The base is rounded to whole samples, half up, as the standard's INT(b/dx + 0.5):
    0.25 m at dx = 0.1 m becomes 3 samples (0.3 m).  A 1.5 m sinusoid tells 0.3 m from
    0.25 m (2 % apart); at 15 samples per period the slope held over each sample adds
    its own factor sinc(dx / lambda) to the closed form.  At dx = 0.01 m, disabling the
    moving average raises the IRI of short wavelengths."""
    dx, lam = 0.1, 1.5
    x = np.arange(0.0, 300.0 + dx / 2, dx)
    z = 0.002 * np.sin(2 * math.pi * x / lam)
    got = iri(z, dx, segment_length=30.0).segment_iri[2:]
    hold = np.sinc(dx / lam)
    np.testing.assert_allclose(got, sinusoid_iri(0.002, lam, base=0.3) * hold, rtol=0.005)
    assert np.all(got < 0.985 * sinusoid_iri(0.002, lam, base=0.25) * hold)
    dx = 0.01
    x = np.arange(0.0, 200.0 + dx / 2, dx)
    z = 1e-4 * np.sin(2 * math.pi * x / 0.5)
    assert iri(z, dx, moving_average=None).iri > 1.5 * iri(z, dx).iri
    assert iri(z, dx, moving_average=0).iri == iri(z, dx, moving_average=None).iri


def test_result_to_dict_is_json_ready():
    z = _random_profile(3, 2000)
    res = iri(z, 0.05, segment_length=20.0)
    assert isinstance(res, IRIResult)
    d = json.loads(json.dumps(res.to_dict()))
    assert set(d) == {"iri", "segment_iri", "segment_start", "segment_length"}
    assert d["segment_iri"] == pytest.approx(res.segment_iri.tolist())
    with pytest.raises(AttributeError):
        res.iri = 0.0  # frozen


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"z": [0.0, np.nan] + [0.0] * 300}, r"^z: .*non-finite"),
        ({"z": [0.0, np.inf] + [0.0] * 300}, r"^z: .*non-finite"),
        ({"z": np.zeros((2, 300))}, r"^z: .*one-dimensional"),
        ({"dx": 0.0}, r"^dx: "),
        ({"dx": -0.1}, r"^dx: "),
        ({"dx": float("nan")}, r"^dx: "),
        ({"z": np.zeros(100)}, r"^z: .*shorter than the 11 m"),
        ({"segment_length": 0.0}, r"^segment_length: "),
        ({"segment_length": -5.0}, r"^segment_length: "),
        ({"segment_length": float("inf")}, r"^segment_length: "),
        ({"segment_length": 0.1}, r"^segment_length: .*shorter"),
        ({"segment_length": 1000.0}, r"^segment_length: .*longer than the profile"),
        ({"initialization": "warm"}, r"^initialization: "),
        ({"speed": 0.0}, r"^speed: "),
        ({"moving_average": -0.25}, r"^moving_average: "),
    ],
)
def test_bad_input_names_the_argument(kwargs, match):
    args = {"z": np.zeros(301), "dx": 0.1}  # 30 m
    args.update(kwargs)
    z = args.pop("z")
    dx = args.pop("dx")
    with pytest.raises(ValueError, match=match):
        iri(z, dx, **args)


def test_short_profile_allowed_with_zero_start_and_unknown_keyword_rejected():
    assert iri(np.zeros(20), 0.1, initialization="zero").iri == 0.0
    with pytest.raises(ValueError, match=r"^z: "):
        iri(np.zeros(2), 0.1, initialization="zero")
    with pytest.raises(TypeError):
        iri(np.zeros(301), 0.1, segment=100.0)


def test_golden_car_defaults_are_the_standard():
    car = iri_mod.GOLDEN_CAR
    assert (car.k1, car.k2, car.c, car.mu) == (K1, K2, C, MU)
    assert iri_mod.IRI_SPEED == pytest.approx(22.2222, rel=1e-5)
    with pytest.raises(ValueError, match="^mu: "):
        iri_mod.GoldenCar(mu=0.0)


# --------------------------------------------------------------------------- Table 1
def random_road_iri(road_class: str, convention: str, moving_average: float = 0.25) -> float:
    """Expected IRI [m/km] of an ISO 8608 road (w = 2) by random-vibration theory.

    A sum of many random-phase sinusoids is nearly Gaussian, so the mean rectified
    stroke slope is sqrt(2/pi) times its RMS, and the mean square is the integral of
    |H|^2 |sinc(b n)|^2 (2 pi n)^2 G(n) over the band 0.011 ... 2.83 cycles/m (the paper,
    Eq. 12; with the moving average, the octave bands' wider 0.0055 ... 5.66 adds
    < 0.01 %).  G is the ISO one-sided PSD, halved in the paper's convention (Eq. 14).
    """
    k = "ABCDEFGH".index(road_class)
    n = np.linspace(0.011, 2.83, 200_001)
    psd = 16e-6 * 4.0**k * (n / 0.1) ** -2 * (0.5 if convention == "paper" else 1.0)
    integrand = (stroke_gain(1.0 / n) * np.sinc(moving_average * n) * 2 * math.pi * n) ** 2 * psd
    mean_square = np.sum((integrand[1:] + integrand[:-1]) / 2 * np.diff(n))
    return 1000.0 * math.sqrt(2.0 / math.pi * mean_square)


def table1_iri(convention: str, seeds, length: float = 2000.0, dx: float = 0.01) -> dict[str, float]:
    """Mean IRI [m/km] per class A-H of profiles from models.road.generate_profile."""
    from roadclass.models.road import generate_profile

    out = {}
    for road_class in TABLE1_IRI:
        values = [
            iri(generate_profile(road_class, length, dx=dx, convention=convention, seed=s).z, dx).iri
            for s in seeds
        ]
        out[road_class] = float(np.mean(values))
    return out


@pytest.fixture(scope="module")
def table1_measured():
    # Four seeds of 2 km at 1 cm (seeds not used while exploring).  The IRI of one such
    # profile scatters by 0.33 % (1 sigma, measured over 20 other seeds), so the mean of
    # four by 0.17 %.
    seeds = (31, 32, 33, 34)
    return {conv: table1_iri(conv, seeds) for conv in ("paper", "iso")}


@pytest.mark.slow
def test_table1_paper_convention(table1_measured):
    """The paper's Table 1 within 5 % with the paper's amplitudes (Eq. 14, half the ISO
    PSD).  Measured (seeds 31-34): 1.54, 3.09, 6.18, 12.35, 24.7, 49.4, 98.8, 197.6,
    i.e. 0.3 ... 3.5 % below Table 1 (class A, printed 1.6 to two digits, is the
    worst).  Also within 1 % of the random-vibration expectation (6 sigma of the
    mean): the residual offset from Table 1 is the paper's, not sampling noise."""
    measured = table1_measured["paper"]
    for road_class, printed in TABLE1_IRI.items():
        assert measured[road_class] == pytest.approx(printed, rel=0.05), road_class
        assert measured[road_class] == pytest.approx(random_road_iri(road_class, "paper"), rel=0.01)


@pytest.mark.slow
def test_table1_iso_convention_is_sqrt2_larger(table1_measured):
    """With ISO 8608's one-sided PSD (A_i = sqrt(2 G dn)) every value is sqrt(2) times
    Table 1, within 5 %; per class the two conventions differ by exactly sqrt(2)
    (same phases, IRI linear in amplitude)."""
    iso, paper = table1_measured["iso"], table1_measured["paper"]
    for road_class, printed in TABLE1_IRI.items():
        assert iso[road_class] == pytest.approx(math.sqrt(2.0) * printed, rel=0.05), road_class
        assert iso[road_class] / paper[road_class] == pytest.approx(math.sqrt(2.0), rel=1e-9)
        assert iso[road_class] == pytest.approx(random_road_iri(road_class, "iso"), rel=0.01)
