"""Road profile estimator: ISO 8608 class from speed and spring deflections
(the paper, Sec. 5.4-5.5, Fig. 7, Eq. 30-33).

Per buffer of ``buffer_s`` seconds (Δt_buf) of onboard signals at ``fs`` [Hz]:

1. mean speed v̄ of the buffer;
2. one-sided PSD of each response (spring deflection) PSD_res(f);
3. |H(f, v̄)|² from the transfer-function stack (``models.vehicle.TransferStack``);
4. road PSD in the spatial domain, PSD_road(n) = v̄ PSD_res(f) / |H(f)|², n = f / v̄
   (Eq. 30-32);
5. Gaussian-weighted average of PSD_road within each of the ten octave bands of
   Table 3 (Sec. 5.5), the sensors' band values averaged;
6. minimum-distance classifier (Eq. 33): the class whose Table 3 column is closest
   in the sum over bands of |log10 PSD_smoothed - log10 M|.

Variants (``variant=``), what each does line by line:

``"paper"`` -- the literal reading of the paper:
    * periodogram with a rectangular window, mean removed, no overlap (Sec. 6.3);
    * |H|² bilinearly interpolated from a stack on a speed grid (Sec. 5.4), grid step
      ``speed_step`` = 0.5 m/s (the paper gives none);
    * every bin with f > 0 up to the Nyquist frequency is used;
    * smoothing: a normalised Gaussian on the log2(n) axis, centred at n_c with
      standard deviation ``sigma_octaves`` = 0.25 octave, truncated to the band (our
      reading of "normalised Gaussian window function for each octave band");
    * the sensors' smoothed spectra are averaged (Fig. 8: "the mean of the two");
    * Eq. 33 over the bands that hold at least one bin.

``"improved"`` -- the same octave-band classifier with the known physics traps (window
leakage, the log-periodogram bias, empty bands) fixed:
    * Hann window, mean removed;
    * instead of dividing each bin by |H(f_k)|², each bin is divided by its *expected
      periodogram* for a unit ISO road, E_k(v̄): the window's spectral kernel (mean
      removal included) integrated against |H(f, v̄)|² G_d(f / v̄) / v̄ with G_d(n0) = 1
      and w = 2.  P_k / E_k is then an unbiased estimate of G_d(n0) from bin k even
      where leakage from the strong body modes dominates a bin in which |H| is small
      (the leakage trap), and the rear delay p / v̄ enters exactly (no interpolation
      between grid speeds);
    * only bins with ``f_min_hz`` <= f <= ``f_max_hz`` (the sensor's anti-alias pass
      band, 40 Hz at 100 Hz) and |H(f_k)|² >= ``h2_floor`` times its maximum;
    * band value = G_d(n_c) of the weighted mean of the bins' G_d(n0) estimates (so a
      road on the ISO line gives its centre value exactly, no convexity bias across
      the band);
    * the bias of averaging few exponentially distributed periodogram bins is
      removed: the band value is divided by the median of Gamma(k, 1/k), k the band's
      effective number of independent bins (weights and the window's bin
      correlation) -- median, because Eq. 33's L1 distance follows the median of the
      band deviations (a mean correction would leave it biased);
    * Eq. 33 over the bands that hold data.

``"ml"`` -- maximum-likelihood fit of the roughness coefficient (beyond the paper):
    * window, expected periodogram and bin selection as ``"improved"``;
    * every usable bin k of every sensor with n_k inside the classifier's band range
      gives P_k / E_k; their mean is the maximum-likelihood G_d(n0) for exponentially
      distributed bins of an ISO road (unbiased in the linear domain);
    * that mean is made median-unbiased -- divided by the median of Gamma(K, 1/K), K
      the effective number of independent bins of one sensor (Hann correlation; the
      sensors see the same road, so their bins are not counted as independent) --
      because the class is decided in log10, where the mean of few bins leans low;
    * the class is the one whose geometric mean is nearest in log10 (ISO limits).
    A rectangular window was tried for this variant too (leakage is accounted for by
    E_k): it scored lower (94.7 % vs 99.7 % at 1 s on the tuning seeds), as the
    leakage-dominated bins then add correlated noise.
    The band values are computed as in ``"improved"`` for reporting.

``"robust"`` -- ``"ml"`` with a white sensor-noise floor fitted jointly (beyond the paper):
    * the expected periodogram of bin k of sensor s is G_d(n0) E_k + N_s, N_s the
      (unknown) one-sided noise PSD of that sensor [m²/Hz];
    * G_d(n0) and every N_s are the maximum-likelihood values for exponentially
      distributed bins, found by the multiplicative (Itakura-Saito) updates
      G <- G Σ P E / m² / Σ E / m,  N <- N Σ P / m² / Σ 1 / m  (m = G E + N), which
      never increase the negative log-likelihood; ``noise_iterations`` = 40 of them,
      starting from the ``"ml"`` estimate and a floor at 1 % of the smallest bin.
      Stopping early is deliberate: the fully converged fit (150 iterations) has
      more variance, as a free floor per buffer competes with the road for the few
      high-frequency bins (tuning seeds, 1 s: 98.3 % converged vs 98.8 % at 40);
    * the floors are kept only where the data call for them: a likelihood-ratio test
      of the fit with floors against the ``"ml"`` fit without (``noise_level``, 1 %:
      2 ΔNLL / (1 + 2 ρ1 + 2 ρ2) > the χ² quantile with one degree of freedom per
      sensor, ρ the periodogram's correlation of neighbouring bins); otherwise the
      buffer keeps the ``"ml"`` estimate;
    * median-unbiased and classified as ``"ml"``.
    Without sensor noise N_s tends to 0 and the result is that of ``"ml"``; with it,
    bins above wheel hop, where the road's response is tiny, no longer read the
    noise as road.  The test matters because a free floor per buffer competes with
    the road for the few high-frequency bins even where there is no noise: the IMU
    on the twin's tuning seeds 9203-9204 (1 s, calibrated bike) read the ideal world
    98.0 % right with the floor always kept, 99.1 % at 1 %, 98.7 % at 5 %; the
    contact-patch world 95.5 / 98.2 / 97.8 %, lift-off 96.7 / 97.9 / 97.8 %, all
    effects 88.9 / 90.8 / 90.8 %, but fork friction 96.8 / 92.6 / 93.9 % (its
    stick-slip is broadband power a floor takes up in every buffer).

The corrected variants assume the ISO shape (w = 2) inside one buffer to weigh the
leakage; that is the assumption the classifier makes anyway (Table 3).

Options for a world richer than the model (beyond the paper; all off by default, so the
results above are unchanged; issue 9 part 3, measured on the twin's tuning seeds):

* ``contact_length`` L: the tyre envelopes the road over its contact patch, a moving
  average over L, so the road input is multiplied by |sinc(n L)|².  The factor is applied
  to E_k at the bin's own spatial frequency n_k = f_k / v̄ (not inside the window's
  kernel integral, which would make E_k depend on v̄ beyond the factor v and tau):
  the leakage E_k accounts for comes from the body modes at n << 1 / L, where the
  factor is 1, and bins with n L > ``contact_cut`` (0.44, the -3 dB point) are left out,
  so that the factor stays within 1 ... 0.5 where it is used.
* ``validity``: buffers outside the model's validity are not classified (see Validity).
* ``line_mask``: narrow spectral lines (the engine's firing frequency in an IMU) are left
  out of every corrected variant.
* ``unilateral_tyre``: a tyre that cannot pull, by its equivalent linear spring (see
  Unilateral tyre).
* ``friction_front`` / ``friction_rear``: the suspensions' seal friction, by its
  equivalent linear damper (see Seal friction).

Validity (``ProfileParams.validity``, each check by name; reasons in ``VALIDITY_REASONS``):

* ``"lift_off"`` -> ``"lift-off"``: the model's tyre can pull and its springs never top
  out; a real wheel leaves the road once its spring is unloaded.  Evidence: a
  suspension at full extension -- absolute travel within ``limit_margin`` of 0, or the
  extension about the static equilibrium within ``limit_margin`` of the nominal sag
  m_s g b / (p k_ft) (front), m_s g (p - b) / (p k_rr) (rear) -- or, from the IMU, the
  body falling faster than -(1 - ``free_fall_margin``) g about its mean (no spring or
  tyre can pull it down harder than gravity; rebound damping a little).  The estimate
  of such a buffer is too smooth (the wheel's stroke is cut), i.e. a lower bound.
* ``"travel"`` -> ``"travel limit"``: compression within ``limit_margin`` of full travel
  (``travel_front`` / ``travel_rear``): the bump stop, not the spring, carries the wheel.
* ``"clipping"`` -> ``"clipped"``: ``clip_run`` equal samples at a sensor's maximum or
  minimum (a saturated sensor or a flat top).
* ``"speed_change"`` -> ``"speed change"``: |v_last - v_first| > ``speed_change_max`` v̄.
* ``"impulsive"`` -> ``"impulsive"``: sample kurtosis of a sensor's buffer above
  ``kurtosis_max`` (discrete events, impacts on the stops: the Gaussian road gives 3).

The thresholds are physical (sag, travel, g, the Gaussian's kurtosis) with margins; they
were checked on the twin's tuning seeds 9201-9203 only.

Measured on the held-out seeds 9101-9102 of ``realistic.toml`` (1 s buffers, A-H ramp
and constant speeds pooled; accuracy of the classified buffers / share of the distance
classified (+ share with a lower bound) / errors of 2+ classes; ``"ml"``, deflections;
``roadclass validate realistic --knowledge ...``): with the paper's defaults (nominal
bike, no checks) ideal 99.8 % / 100 % / 0, contact patch 73.8 %, lift-off 82.9 %, all
effects 60.8 % / 100 % / 29; with :func:`hold_options` (``absolute_travel`` and
``sensor_cutoff_hz`` as the world's sensors) ideal 98.0 % / 93 % (+7) / 0, every effect
alone 95.4-98.3 %, all 97.0 % / 92 % (+8) / 0; with the vehicle, the contact length, the
tyre model and the seal friction calibrated on tuning seed 9201 (``estimators.calibrate``,
:func:`fit_contact_length` with ``tyre`` and ``friction``, as ``roadclass calibrate``
does by default) ideal 99.6 %, every effect alone 98.7 % (contact patch) ... 99.9 %,
lift-off 99.2 %, all effects 97.9 % / 92 % (+8) / 0
(tests/scenarios/validation/test_realistic_targets.py); the IMU alone (``"robust"``)
ideal 99.7 %, every effect alone 97.7 % (engine vibration) ... 99.7 %, all effects
91.4 %.  Before the tyre model and the friction were fitted (the contact length alone)
the same table read lift-off 97.6 %, all effects 97.3 %, and for the IMU fork friction
92.4 %, all effects 89.3 %.  What the remaining all-effects errors were, on tuning
seeds 9203-9204 (before the friction): B read as A at speed (fork friction: the linear
model has no stick phase; what is left of the bus's jitter) and low-speed buffers of
the ramp read a class off either way; the rejected distance is mostly G and H (at
top-out or full travel for more than a tenth of the buffer), whose lower bounds hold.
The steps there, same seeds, all effects: 94.7 % / 87.3 % (every check strict, no
sensor filter) -> 94.7 % / 91.4 % (``limit_share`` 0.1) -> 96.2 % (the sensors' 30 Hz
filter in E and the contact length fitted for it, on the buffers above the noise
floor) -> 96.8 % (the reader puts the CAN stamps back on the sensor's clock) -> 97.4 %
(``sensor_cut`` 1.1: the bins just above f_c kept).

Tried for the lift-off world and left out: a gain correction G_d / (1 - P_u), P_u the
share of time the linear model's Gaussian tyre force (k_T, c_T on the road minus the
wheel) falls below the static wheel load, iterated with the estimate.  On tuning seeds
9203-9204 it lifted the lift-off world from 98.2 % (calibrated contact length 0.125 m,
which mimics the wheel in the air) to 98.8 % (with L = 0), but read the ideal world
(tyres that pull) 98.0 % instead of 99.2 % and all effects 95.6 % instead of 97.0 %
(both with L = 0.188 m; the fitted contact length already takes the lift-off's
smoothing); the skewness of the travel signal did not tell lift-off from road either
(±0.5 over 1 s on every class).  The unilateral tyre below puts the same idea into
the transfer function instead of a gain on the whole estimate.

Unilateral tyre (``ProfileParams.unilateral_tyre``, beyond the paper).  The paper's
tyre (Eq. 19) is a linear spring that also pulls the wheel down; a real tyre only
pushes, and on rough roads the wheel leaves the road (in the twin's lift-off world an
F road at 7.4 m/s keeps the front wheel off it 58 % of the time).  In flight the road
does not drive the wheel, so the bins at and above wheel hop carry less response than
the linear model expects and the road reads smoother, up to a class.  The option
replaces the tyre spring by its equivalent linear spring of statistical linearisation
(Gaussian closure, Roberts & Spanos, "Random Vibration and Statistical
Linearization", 1990): for a zero-mean Gaussian tyre deflection δ with standard
deviation σ_δ, the expected slope of the force max(0, W + k_T δ) is k_T Φ(δ_s / σ_δ),
δ_s = W / k_T the static deflection.  Each axle's tyre stiffness becomes N k_T with
N = Φ(δ_s / σ_δ) (c_T kept), σ_δ from the model with the tyres at N for the buffer's
own road level (:meth:`_Core.equivalent_terms`), and each pass multiplies E_k by
|H_N|² / |H|² (``FullVehicleModel.tyre_gain_response``); the estimate and the gains
are iterated ``tyre_iterations`` times from N = 1.  Where a smooth road keeps the tyre
loaded, N rounds to 1 and the estimate is that of the linear tyre.

Choices, measured on the twin's tuning seeds 9203-9208 (1 s, ``"ml"``, deflections,
bike and contact length calibrated on seed 9201): with c_T scaled as well as k_T the
lift-off world read 98.8 % right (fitted contact length 0 m) and all effects 96.8 %
(0.144 m); k_T alone 99.1 % (0.034 m) and 97.1 % (0.146 m), against 98.2 % and 97.2 %
with the linear tyre.  A prototype of the same equations (contact length fixed at 0)
gave: the mean-corrected gain (μ with E[F] = W, whose contact share matches the twin's
better) over-corrects, lift-off world 91.3 %; 1 / 2 / 5 gain updates 98.4 / 98.8 /
98.8 % (c_T scaled).  The gain is not the share of time in contact (front, F at 7.4
m/s: N 0.72, the twin's wheel on the road 42 % of the time); it is the slope that
reproduces the response spectrum.  The feedback of the estimate on its gains widens
the scatter a little (all effects, E at 6-20 m/s, c_T scaled: standard deviation of
log2 G_d 0.41 -> 0.48).  Not on by itself: in the linear world the tyre does pull, and
there the option reads rough roads rougher (ideal twin, contact length 0: 91.3 %
instead of 99.5 %).  ``fit_contact_length(tyre=True)`` (``roadclass calibrate``, by
default) decides from a ride by the likelihood (calibration seed 9201, ΔNLL
unilateral - linear: ideal +297, contact patch +189, lift-off -226, all effects -71).
Fitted without the seal friction, the unilateral tyre cost accuracy with every effect
together (held-out: all effects 96.4 % against 97.3 %, contact length 0.146 m), though
the lift-off world combined with any one other effect on tuning seeds 9203-9204 read
better with it (end stops 97.3 % against 95.4 %, contact patch 97.8 / 96.7 %, friction
98.3 / 97.5 %, progressive springs 99.1 / 98.1 %, damper asymmetry 97.8 / 97.5 %,
payload 99.2 / 99.0 %); with the friction fitted as well (below) the all-effects world
reads 97.9 %.

Seal friction (``ProfileParams.friction_front`` / ``friction_rear``, beyond the paper).
The paper's suspension is a linear spring and damper; a fork's seals and bushings add a
Coulomb force F_c sign(v) (the twin: 40 N front, 20 N rear).  A smooth road moves the
suspension slowly, the fork sticks for part of the time and passes more of the road to
the body: the IMU reads a B road at 25 m/s rougher by 0.54 in log2 G_d (a quarter of a
class; A at 40 m/s by 1.0).  The option adds the equivalent viscous damper of
statistical linearisation (Gaussian closure, as the tyre): for a zero-mean Gaussian deflection rate v with standard deviation σ_v the
expected slope of F_c sign(v) is sqrt(2 / π) F_c / σ_v, σ_v² = G_d ∫ |2π v n s(v n)|²
(n / n0)^-2 dn over the ISO band, s the suspension deflection of the model with that
damping (:meth:`_Core.equivalent_terms`), capped at ``FRICTION_DAMPING_MAX``.  It is
iterated with the estimate and the unilateral tyre's gains (``tyre_iterations``), each
update relaxed to the geometric mean of the old and the new damping
(:meth:`_Core.next_terms`: without it one buffer of the twin's all-effects ride cycled
between 62 and 177 N s/m, and the fit's likelihood jumped by 70 at one force).

``fit_contact_length(friction=FRICTION_GRID)`` fits the front force (the rear's
``FRICTION_REAR_SHARE`` of it) from a ride, by turns with the contact length.  On the
twin's calibration seed 9201: 35 N in the friction world (the twin's 40 N), 0 N in the
ideal, lift-off and most other worlds, 10 N with the sensor errors, 36 N with every
effect (and the unilateral tyre, contact length 0.158 m: the twin's static 0.158 m);
on a 60 s ride of one road: 37-43 N on A, B, C and E roads.  Tuning seeds 9203-9206 (1 s,
calibrated; deflections ``"ml"`` / IMU ``"robust"``): the friction fitted, the linear
tyre: friction world 99.4 / 99.0 % (seeds 9203-9204: 99.2 / 99.0 %, without it 99.2 /
92.6 %), lift-off 98.1 / 96.9 %, all effects 97.6 / 92.8 %; with the tyre fitted as
well lift-off 99.1 / 98.5 %, all effects 97.6 / 92.4 %, every other world as with the
linear tyre (the fit keeps it there).  Hence both are fitted by ``roadclass calibrate`` by default.  Cost:
the equivalent terms are solved on ``TYRE_GRID`` points for every buffer and pass.

"No data" in a band: no usable bin inside the band edges n_c/√2 ... n_c√2 (for the
paper variant: no bin with f > 0 at all).  A buffer with fewer than ``min_bands``
bands with data is not classified.

Unclassified buffers carry a reason: ``"speed below v_min"``, ``"negative speed"``,
``"non-finite samples"`` (in time or speed, or in every sensor), ``"time gap"``,
``"non-monotonic time"``, ``"speed outside stack"``, ``"too few bands"``,
``"incomplete buffer"`` (the last, partial buffer of a log), and those of the validity
checks.  Every buffer's distance v̄·Δt counts towards the total, classified or not.

Sensor fallback: a sensor with a non-finite sample in a buffer (a dead or missing
stretch, which the log's plausibility checks set to NaN and report) is left out of that
buffer, and the other sensors classify it; the result is then the same as that of an
estimator with those sensors only.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from scipy.special import ndtr
from scipy.stats import chi2

from roadclass.models import iso8608
from roadclass.models.channels import model_output_of
from roadclass.models.checks import positive, positive_fields
from roadclass.models.constants import G_N
from roadclass.models.twin.params import TyreParams
from roadclass.models.vehicle import OUTPUTS, FullVehicleModel, TransferStack, VehicleParams

__all__ = [
    "VARIANTS",
    "VALIDITY_CHECKS",
    "VALIDITY_REASONS",
    "BOUND_CHECKS",
    "SENSOR_OUTPUTS",
    "ProfileParams",
    "Classification",
    "ProfileEstimator",
    "ProfileResult",
    "classify_log",
    "class_distance_summary",
    "tyre_contact_length",
    "sensor_filter_h2",
    "ContactFit",
    "CONTACT_GRID",
    "CUTOFF_GRID",
    "FRICTION_GRID",
    "FRICTION_REAR_SHARE",
    "fit_contact_length",
    "hold_options",
]

#: Estimator variants, see the module docstring.
VARIANTS: tuple[str, ...] = ("paper", "improved", "ml", "robust")

#: Validity checks (``ProfileParams.validity``) and the reason each gives a buffer it rejects.
VALIDITY_REASONS: dict[str, str] = {"lift_off": "lift-off", "travel": "travel limit", "clipping": "clipped",
                                    "speed_change": "speed change", "impulsive": "impulsive"}
VALIDITY_CHECKS: tuple[str, ...] = tuple(VALIDITY_REASONS)
#: Validity checks whose buffers read too smooth (the stroke, the signal or its peaks are
#: cut), so that their estimate is a lower bound of the class (``ProfileParams.bounds``).
BOUND_CHECKS: tuple[str, ...] = ("lift_off", "travel", "clipping", "impulsive")

#: Canonical log channel -> model output it is the measurement of.
SENSOR_OUTPUTS: dict[str, str] = model_output_of()

_VARIANT_DEFAULTS = {
    "paper": dict(window="boxcar", expected=False, classifier="bands"),
    "improved": dict(window="hann", expected=True, classifier="bands"),
    "ml": dict(window="hann", expected=True, classifier="ml"),
    "robust": dict(window="hann", expected=True, classifier="ml", noise_fit=True),
}


_UNITS = {"buffer_s": "s", "fs": "Hz", "v_min": "m/s", "gap_factor": "-", "sigma_octaves": "octaves",
          "speed_step": "m/s", "speed_max": "m/s", "f_max_hz": "Hz", "h2_floor": "-",
          "contact_length": "m", "contact_cut": "-", "travel_front": "m", "travel_rear": "m",
          "limit_margin": "m", "limit_share": "-", "sensor_cutoff_hz": "Hz", "sensor_cut": "-", "noise_level": "-", "free_fall_margin": "-", "kurtosis_max": "-", "speed_change_max": "-",
          "line_ratio": "-", "unilateral_tyre": "-", "tyre_iterations": "-", "friction_front": "N",
          "friction_rear": "N"}


@dataclass(frozen=True)
class ProfileParams:
    """Settings of the road profile estimator.

    Attributes
    ----------
    buffer_s : float
        Buffer length Δt_buf [s] (paper: 1 s).
    fs : float
        Sample rate of the signals [Hz] (paper: 100 Hz).
    variant : str
        One of ``VARIANTS``.
    sensors : tuple of str
        Log channels used, from ``SENSOR_OUTPUTS`` (default both spring deflections).
    v_min : float
        Minimum mean speed [m/s] (paper: 3 m/s).
    gap_factor : float
        A time step longer than ``gap_factor / fs`` inside a buffer is a gap.
    min_bands : int
        Minimum number of octave bands with data for a classification.
    sigma_octaves : float
        Standard deviation of the Gaussian band weight [octaves].
    speed_step : float
        Speed grid step of the stack [m/s] (used by the ``"linear"`` stack).
    speed_max : float
        Highest speed of the stack [m/s].
    f_min_hz, f_max_hz : float
        Frequency range of usable bins [Hz] (variants with band limits).
    h2_floor : float
        Bins with |H|² below this fraction of the buffer's maximum |H|² are left out
        (variants with band limits).
    noise_iterations : int
        Itakura-Saito updates of the ``"robust"`` noise floor fit.
    noise_level : float
        ``"robust"``: significance level of the likelihood-ratio test that keeps a
        buffer's fitted noise floors (default 0.01); 0 keeps them always (the variant
        before the test), values towards 1 keep them more often [-].
    contact_length : float
        Static tyre contact length L [m] (:func:`contact_length` gives it from the
        vehicle and its tyre radii; about 0.15 m for the paper's bike).  0 (default):
        point contact, as the paper's model (Eq. 19).  With L > 0 the road input the
        estimator inverts is the road averaged over the contact patch (the tyre
        envelopes wavelengths shorter than its footprint): a moving average over L
        multiplies the road PSD by |sinc(n L)|² (sinc(x) = sin(πx)/(πx)), n the
        spatial frequency of the bin -- applied to the expected periodogram E_k
        (corrected variants) or to |H|² (``"paper"``).
    contact_cut : float
        With ``contact_length`` > 0, bins with n L > ``contact_cut`` are left out: the
        box filter's attenuation grows fast towards its first zero at n L = 1, where a
        small error of L becomes a large error of G_d(n0).  Default 0.44: the
        filter's -3 dB point (|sinc(0.44)|² = 0.50).  A large value keeps every bin.
    contact_filter : bool
        With ``contact_length`` > 0: multiply by |sinc(n L)|² (default); False: only
        leave out the bins beyond ``contact_cut`` (a point-contact model on the bins
        the patch hardly touches -- no bias when the tyre is a point after all).
    validity : tuple of str
        Checks of the model's validity (``VALIDITY_CHECKS``; default none): a buffer
        that fails one is not classified, with the check's reason (``VALIDITY_REASONS``),
        its distance kept.  See "Validity" in the module docstring.
    absolute_travel : bool or "auto"
        The deflection channels carry absolute travel (compression from full extension,
        sag included, like a potentiometer) instead of the deflection about the static
        equilibrium (extension positive, Eq. 27).  ``"auto"``: decided per buffer and
        sensor -- absolute travel when the buffer's mean exceeds half the nominal sag
        (absolute travel rides about the sag, 76 / 82 mm for Table 2; a deflection about
        the equilibrium about 0).  Only the ``"lift_off"`` and ``"travel"`` checks read
        it (the spectra remove the mean).
    travel_front, travel_rear : float
        Full suspension travel [m] (defaults: the R1200GS, 190 / 200 mm, the
        manufacturer's specification).
    limit_margin : float
        Travel within this distance of full extension or full travel counts as at the
        limit [m] (default 10 mm: the potentiometer's bias and its filter's overshoot at
        a hard stop, a few mm, plus headroom).
    limit_share : float
        ``"lift_off"`` and ``"travel"`` reject a buffer when more than this share of its
        samples is at the limit (default 0: a single sample, the strictest reading).
        :func:`hold_options` uses ``HOLD_LIMIT_SHARE`` = 0.1, chosen on the twin's tuning
        seeds 9203-9204 (``"ml"``, deflections, calibrated vehicle): with a single
        sample the E-G buffers that touched a limit had estimates as right as the
        others (all effects: 275 of 283 of their lower bounds were the true class), so
        rejecting them lost distance, not errors.  All effects, share of the distance
        classified / accuracy: 87.3 / 94.7 % (0), 91.4 / 94.7 % (0.1), 92.9 / 94.8 %
        (0.2), 94.8 / 94.3 % (0.35, H read smoother); but the lift-off world alone
        (point contact) loses accuracy as the share grows: 98.6 % (0), 97.7 % (0.1),
        96.9 % (0.2) -- a wheel in the air longer reads smoother (measured before the
        reader put CAN stamps on the sensor's clock).
    sensor_cutoff_hz : float
        -3 dB frequency f_c [Hz] of the spring deflection sensors' anti-alias low-pass
        (a potentiometer's RC input stages), modelled as a 2nd-order Butterworth
        magnitude |H_s|² = 1 / (1 + (f / f_c)^4) (:func:`sensor_filter_h2`) that
        multiplies E_k (corrected variants) or |H|² (``"paper"``) of those sensors;
        their bins above ``sensor_cut`` f_c are left out (noise there outgrows the
        filtered response: the ideal twin read rougher with them).  0 (default): the
        sensors pass the band unfiltered, as the paper's and the linear simulator's.
        Beyond the paper: a causal filter at 30 Hz takes 10-25 % of the power of the
        20-40 Hz bins, so a smooth road at speed, whose estimate those bins dominate,
        reads up to a class smoother (twin, all effects, tuning seeds 9203-9204: B read A in 22 of 158
        buffers; with the filter known 13).  :func:`fit_contact_length` fits it with
        the contact length (``roadclass calibrate``).
    sensor_cut : float
        With ``sensor_cutoff_hz`` f_c > 0, the deflection sensors' bins above
        ``sensor_cut`` f_c are left out [-]; 1.1 (default) keeps the bins down to
        |H_s|² = 0.41.  Tuned on the twin's tuning seeds (all effects / sensor errors
        alone, 1 s buffers, calibrated bike, the contact length fixed at 0.188 m):
        seeds 9205-9208 1.0 (the -3 dB point) 96.7 / 99.3 %, 1.1 97.0 / 99.3 %, 1.2
        96.9 / 98.7 %; seeds 9203-9204 1.0 96.8 / 99.1 %, 1.1 97.0 / 99.4 %, 1.2
        97.2 / 98.8 %, 1.34 95.6 / 96.7 % -- the bins just above f_c still carry the
        road of a smooth road at speed, farther up the noise divided by the filter's
        gain takes over.
    free_fall_margin : float
        ``"lift_off"`` from the IMU: body vertical acceleration below
        -(1 - margin) g about the buffer mean [-] (default 0.1).
    kurtosis_max : float
        ``"impulsive"``: sample kurtosis of a sensor's buffer above this [-] (a Gaussian
        signal has 3; default 6).
    speed_change_max : float
        ``"speed_change"``: |v_last - v_first| / v̄ above this [-] (default 0.5: the bins'
        spatial frequencies then spread over ±25 %, 0.3 octave, more than the band
        weight's σ = 0.25 octave).
    clip_run : int
        ``"clipping"``: this many consecutive equal samples at a sensor's buffer
        maximum or minimum (default 5, 50 ms at 100 Hz).
    bounds : bool
        Buffers rejected by a check of ``BOUND_CHECKS`` (lift-off, travel limit,
        clipping, impulsive) are still estimated, from the spring deflection sensors
        only, and their class is reported as a lower bound,
        ``Classification.at_least`` ("at least F"), the buffer itself staying
        unclassified with its reason (default True; only with ``validity``; no bound
        without a deflection sensor).  Why a bound: the wheel's stroke is cut at
        top-out or at the bump stop and a saturated sensor cuts the signal, which
        removes response power the linear model would have, so the road reads smoother
        than it is.  Not from the IMU: the impacts on the stops add power to the body's
        acceleration and pitch rate (on the twin's end-stop world, tuning seeds
        9201-9202, an IMU bound was wrong for 158 of 500 buffers).  Measured on the
        twin's tuning seeds 9201-9202, ``"ml"``, hold options: all effects, the bound
        held for 441 of 444 buffers; the end-stop world alone (deflections about the
        equilibrium), 362 of 386 -- there the bump stop's impact sometimes reads one
        class rougher.  A bound is a statement about the true class, scored as such
        (``bounds right`` in the realistic validation), not a classification.
    line_mask : bool
        Leave out narrow spectral lines (the engine's firing frequency in an IMU, which
        the road model does not know; corrected variants): a bin whose G_d(n0) estimate
        P_k / E_k exceeds ``line_ratio`` times the median of its neighbours k±3 ... k±5
        is a line; it and the bins next to it (the Hann main lobe) are left out.
        Default off.
    unilateral_tyre : bool
        The tyres cannot pull: each axle's k_T is replaced by its equivalent linear
        stiffness N k_T, N = Φ(δ_s / σ_δ) for the buffer's road level, iterated with
        the estimate (corrected variants; the paper's ignores it; see Unilateral tyre
        in the module docstring).  Default False (the paper's tyre);
        ``fit_contact_length(tyre=True)`` (``roadclass calibrate``, by default) decides
        it from a ride.  Costly: the passes solve the 4-DOF model at every bin and
        grid point; ``"ml"`` on a 600 s E road at 10 m/s took 0.28 s with it (0.31 s
        with the seal friction as well) against 0.034 s without (about 2000x against
        18000x real time, this machine).
    tyre_iterations : int
        Updates of the equivalent linear terms (``unilateral_tyre``, ``friction_front``,
        ``friction_rear``) [-] (default 5; see Unilateral tyre).
    friction_front, friction_rear : float
        Coulomb friction F_c of the front and rear suspension's seals and bushings [N]
        (default 0: none, the paper's model).  The stick phase of a fork stiffens a
        smooth road's response; the estimator adds the equivalent viscous damping of
        statistical linearisation, sqrt(2 / pi) F_c / σ_v, σ_v the RMS deflection rate
        of the model with that damping for the buffer's road level, iterated with the
        estimate as the unilateral tyre (corrected variants; see Seal friction in the
        module docstring).  ``roadclass calibrate`` fits it from a ride (by default).
    line_ratio : float
        Threshold of ``line_mask`` [-].  For an ISO road P_k / E_k is exponential and
        the neighbours' median about ln 2 of its mean, so a bin of the road alone
        exceeds r times it with probability ~exp(-r ln 2): 0.1 % at r = 10.  Default 40
        (~1e-12): the road's own features that the linear model does not fit (lift-off,
        contact patch) are not lines to be removed -- on the tuning seeds 9201-9203
        (IMU, ml) r = 10 also masked those (ideal twin 99.5 -> 98.2 %, lift-off world
        84.4 -> 76.5 %), r = 40 keeps the ideal twin at 99.4 % and still takes the engine
        vibration world from 79.1 to 97.4 % (errors of 2+ classes 272 -> 2); a firing
        line holds the power of a sinusoid in one or two bins, orders above the road.
    """

    buffer_s: float = 1.0
    fs: float = 100.0
    variant: str = "paper"
    sensors: tuple = ("defl_front", "defl_rear")
    v_min: float = 3.0
    gap_factor: float = 1.5
    min_bands: int = 3
    sigma_octaves: float = 0.25
    speed_step: float = 0.5
    speed_max: float = 80.0
    f_min_hz: float = 0.0
    f_max_hz: float = 40.0
    h2_floor: float = 1e-3
    noise_iterations: int = 40
    noise_level: float = 0.01
    contact_length: float = 0.0
    contact_cut: float = 0.44
    contact_filter: bool = True
    validity: tuple = ()
    absolute_travel: bool = False
    travel_front: float = 0.19
    travel_rear: float = 0.20
    limit_margin: float = 0.01
    limit_share: float = 0.0
    sensor_cutoff_hz: float = 0.0
    sensor_cut: float = 1.1
    free_fall_margin: float = 0.1
    kurtosis_max: float = 6.0
    speed_change_max: float = 0.5
    clip_run: int = 5
    bounds: bool = True
    line_mask: bool = False
    line_ratio: float = 40.0
    unilateral_tyre: bool = False
    tyre_iterations: int = 5
    friction_front: float = 0.0
    friction_rear: float = 0.0

    def __post_init__(self):
        if self.variant not in VARIANTS:
            raise ValueError(f"variant: unknown {self.variant!r}; valid: {', '.join(VARIANTS)}")
        positive_fields(self, ("buffer_s", "fs", "v_min", "gap_factor", "sigma_octaves", "speed_step", "speed_max",
                               "f_max_hz", "h2_floor", "contact_cut", "sensor_cut"), _UNITS)
        positive_fields(self, ("contact_length", "sensor_cutoff_hz"), _UNITS, allow_zero=True)
        lvl = self.noise_level
        if isinstance(lvl, bool) or not isinstance(lvl, (int, float)) or not 0.0 <= lvl < 1.0:
            raise ValueError(f"ProfileParams.noise_level: a significance level in [0, 1) [-], got {lvl!r}")
        n = self.buffer_s * self.fs
        if abs(n - round(n)) > 1e-9 or round(n) < 8:
            raise ValueError(f"ProfileParams.buffer_s: buffer_s * fs must be a whole number >= 8 "
                             f"of samples, got {self.buffer_s!r} s at {self.fs!r} Hz")
        if not self.sensors or any(s not in SENSOR_OUTPUTS for s in self.sensors):
            raise ValueError(f"ProfileParams.sensors: got {self.sensors!r}; valid: "
                             f"{', '.join(SENSOR_OUTPUTS)}")
        if isinstance(self.sensors, list):
            object.__setattr__(self, "sensors", tuple(self.sensors))
        if not (isinstance(self.min_bands, int) and 1 <= self.min_bands <= 10):
            raise ValueError(f"ProfileParams.min_bands: must be an int in 1..10, got {self.min_bands!r}")
        if isinstance(self.validity, list):
            object.__setattr__(self, "validity", tuple(self.validity))
        bad = [c for c in self.validity if c not in VALIDITY_CHECKS]
        if not isinstance(self.validity, tuple) or bad:
            raise ValueError(f"ProfileParams.validity: unknown check(s) {bad or self.validity!r}; "
                             f"valid: {', '.join(VALIDITY_CHECKS)}")
        positive_fields(self, ("travel_front", "travel_rear", "limit_margin", "free_fall_margin", "kurtosis_max",
                               "speed_change_max", "line_ratio"), _UNITS)
        if not (isinstance(self.absolute_travel, bool) or self.absolute_travel == "auto"):
            raise ValueError(f"ProfileParams.absolute_travel: must be True, False or 'auto', got "
                             f"{self.absolute_travel!r}")
        if not (isinstance(self.limit_share, (int, float)) and 0.0 <= self.limit_share < 1.0):
            raise ValueError(f"ProfileParams.limit_share: must be in [0, 1), got {self.limit_share!r}")
        if not (isinstance(self.clip_run, int) and self.clip_run >= 2):
            raise ValueError(f"ProfileParams.clip_run: must be an int >= 2, got {self.clip_run!r}")
        if not isinstance(self.unilateral_tyre, bool):
            raise ValueError(f"ProfileParams.unilateral_tyre: must be True or False, got {self.unilateral_tyre!r}")
        if isinstance(self.tyre_iterations, bool) or not (isinstance(self.tyre_iterations, int)
                                                          and 1 <= self.tyre_iterations <= 50):
            raise ValueError(f"ProfileParams.tyre_iterations: must be an int in 1..50, got {self.tyre_iterations!r}")
        for name in ("friction_front", "friction_rear"):
            val = getattr(self, name)
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not 0.0 <= val <= FRICTION_MAX:
                raise ValueError(f"ProfileParams.{name}: a friction force in [0, {FRICTION_MAX:g}] N, got {val!r}")
        if self.speed_max <= self.v_min:
            raise ValueError("ProfileParams.speed_max: must exceed v_min")

    @property
    def n_samples(self) -> int:
        """Samples per buffer."""
        return int(round(self.buffer_s * self.fs))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Classification:
    """The estimate of one buffer.

    Attributes
    ----------
    t_start, t_end : float
        Time of the first and last sample [s].
    mean_speed : float
        v̄ [m/s] (NaN when not computable).
    distance : float
        v̄ · Δt of the buffer [m] (0 when v̄ is not computable).
    band_psd : tuple of float
        Smoothed road PSD per octave band [m^3] (Table 3 order; NaN = no data).
    n_bands : int
        Bands with data.
    road_class : str or None
        A-H, or None when not classified.
    reason : str or None
        Why not classified.
    gd_n0 : float
        Roughness coefficient estimate G_d(n0) [m^3] (``"ml"``; for the band variants
        the geometric mean of the band values brought to n0 along the ISO slope).
        For a bounded buffer (``at_least``) the estimate behind the bound.
    at_least : str or None
        For a buffer left unclassified by a check of ``BOUND_CHECKS``: the class its
        estimate gives, a lower bound of the true class ("at least F";
        ``ProfileParams.bounds``).  None otherwise.
    """

    t_start: float
    t_end: float
    mean_speed: float
    distance: float
    band_psd: tuple
    n_bands: int
    road_class: str | None
    reason: str | None
    gd_n0: float = float("nan")
    at_least: str | None = None

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["band_psd"] = [None if not np.isfinite(v) else float(v) for v in self.band_psd]
        for k in ("mean_speed", "gd_n0"):
            d[k] = None if not np.isfinite(d[k]) else float(d[k])
        return d


def _window(name: str, n: int) -> np.ndarray:
    if name == "boxcar":
        return np.ones(n)
    if name == "hann":
        return np.hanning(n + 1)[:-1]  # periodic Hann
    raise ValueError(f"window: unknown {name!r}")


def _bin_correlation(name: str) -> tuple[float, float]:
    """Correlation of the power of bins 1 and 2 apart (for the effective bin count)."""
    if name == "hann":
        return (2.0 / 3.0) ** 2, (1.0 / 6.0) ** 2
    return 0.0, 0.0


class _ExpectedPeriodogram:
    """Expected one-sided periodogram of each sensor for a unit ISO road (G_d(n0) = 1,
    w = 2) as a function of speed: E_k(v) = v (A_k + 2 Re B_k(p / v)).

    Derivation: with the window w_n and the mean removed, bin k of the periodogram of a
    stationary signal with one-sided PSD S(f) has the mean
        E[P_k] = c_k ∫_0^{fs/2} S(f) Q_k(f) / 2 df,   Q_k = |K_k(f)|² + |K_{N-k}(f)|²,
    K_k(f) the DFT at bin k of w_n (e^{j2πfn/fs} - mean_m e^{j2πfm/fs}), c_k the
    periodogram scaling.  For the ISO road seen through the vehicle,
        S(f) = |G_f + G_r e^{-j2πf p/v}|² (f / (v n0))^-2 / v
             = v n0² f^-2 (|G_f|² + |G_r|² + 2 Re(G_f conj(G_r) e^{j2πf p/v})),
    so the speed enters as the factor v and through tau = p / v only.  A_k is a
    constant; B_k(tau) is tabulated on a 1 ms grid of tau and read by cubic Hermite
    interpolation (error ~ (2π f dtau)^4 / 384 < 1e-4 at 40 Hz).  The integral is a
    midpoint sum on a grid ``oversample`` times finer than the bins.
    """

    def __init__(self, model: FullVehicleModel, outputs, n: int, fs: float, window: np.ndarray,
                 scale: np.ndarray, v_lo: float, v_hi: float, dtau: float = 1e-3):
        L = 8 if n <= 256 else 4
        m = n * L // 2
        df = fs / (n * L)
        f = (np.arange(m) + 0.5) * df
        t = np.arange(n) / fs
        e = np.exp(2j * np.pi * f[:, None] * t[None, :])
        e -= e.mean(axis=1, keepdims=True)
        K = np.fft.fft(e * window[None, :], axis=1)  # (m, n): K_k(f_j)
        nf = scale.size
        k = np.arange(nf)
        Q = np.abs(K[:, k]) ** 2 + np.abs(K[:, (n - k) % n]) ** 2  # (m, nf)
        rows = [OUTPUTS.index(o) for o in outputs]
        G = model.input_response(f)[rows]  # (S, 2, m)
        base = 0.5 * iso8608.N0**2 * f**-2.0 * df
        gf, gr = G[:, 0, :], G[:, 1, :]
        self.A = ((np.abs(gf) ** 2 + np.abs(gr) ** 2) * base) @ Q * scale  # (S, nf)
        cross = gf * np.conj(gr) * base  # (S, m)
        p = model.params.p
        self.tau0 = p / v_hi
        ntau = int(np.ceil((p / v_lo - self.tau0) / dtau)) + 3
        tau = self.tau0 + (np.arange(ntau) - 1) * dtau
        ph = np.exp(2j * np.pi * tau[:, None] * f[None, :])  # (ntau, m)
        # only Re B enters E_k, and interpolation commutes with Re: keep the real part
        self.Bt = np.ascontiguousarray(np.stack([((ph * cross[s_][None, :]) @ Q * scale).real
                                                 for s_ in range(len(rows))], axis=1))
        self.dtau = dtau
        self.tau_first = tau[0]
        self.p = p

    def __call__(self, vbar: np.ndarray) -> np.ndarray:
        """E_k(v̄) for each buffer: (B, S, nf)."""
        x = (self.p / vbar - self.tau_first) / self.dtau
        i = np.clip(np.floor(x).astype(int), 1, self.Bt.shape[0] - 3)
        u = (x - i)[:, None, None]
        y0, y1, y2, y3 = (self.Bt[i + d] for d in (-1, 0, 1, 2))
        # Catmull-Rom cubic Hermite
        b = y1 + 0.5 * u * (y2 - y0 + u * (2 * y0 - 5 * y1 + 4 * y2 - y3 + u * (3 * (y1 - y2) + y3 - y0)))
        return vbar[:, None, None] * (self.A[None] + 2.0 * b)


_EXPECTED_CACHE: dict = {}

#: ``ProfileParams.unilateral_tyre`` and friction: points of the log grid of n over the
#: ISO band on which σ_δ and σ_v are integrated (81: the tyre gains within 1.4e-4 of
#: those on 161 points, for half the solves), and the least equivalent tyre gain.
TYRE_GRID: int = 81
TYRE_GAIN_MIN: float = 0.05
#: ``ProfileParams.friction_front`` / ``friction_rear``: the largest friction force
#: accepted [N] and the largest equivalent damping [N s/m] (the damper range of
#: ``VehicleParams``; beyond it the suspension is as good as locked in the band).
FRICTION_MAX: float = 2000.0
FRICTION_DAMPING_MAX: float = 2e4


class _Core:
    """Vectorised per-buffer computation shared by streaming and batch use."""

    def __init__(self, config: ProfileParams, model: FullVehicleModel):
        self.cfg = config
        self.opts = _VARIANT_DEFAULTS[config.variant]
        n = config.n_samples
        self.n = n
        self.f = np.fft.rfftfreq(n, 1.0 / config.fs)
        speeds = np.arange(1.0, config.speed_max + config.speed_step / 2, config.speed_step)
        outs = [SENSOR_OUTPUTS[s] for s in config.sensors]
        self.stack = TransferStack.from_model(model, self.f, speeds, outputs=outs)
        self.wheelbase = model.params.p
        self.win = _window(self.opts["window"], n)
        # one-sided PSD scaling of |rfft|^2 (density, window power-normalised)
        scale = np.full(self.f.size, 2.0 / (config.fs * np.sum(self.win**2)))
        scale[0] /= 2
        if n % 2 == 0:
            scale[-1] /= 2
        self.scale = scale
        usable = self.f > 0
        if self.opts["expected"]:
            usable &= (self.f >= config.f_min_hz) & (self.f <= config.f_max_hz)
            key = (model.params, tuple(outs), n, config.fs, self.opts["window"], speeds[0], speeds[-1])
            if key not in _EXPECTED_CACHE:
                if len(_EXPECTED_CACHE) >= 8:  # bounded memory in long sweeps
                    _EXPECTED_CACHE.pop(next(iter(_EXPECTED_CACHE)))
                _EXPECTED_CACHE[key] = _ExpectedPeriodogram(model, outs, n, config.fs, self.win, scale,
                                                            speeds[0], speeds[-1])
            self.expected = _EXPECTED_CACHE[key]
        self.f_usable = np.repeat(usable[None, :], len(outs), axis=0)  # (S, nf)
        self._h2_const = np.abs(self.stack.g_front) ** 2 + np.abs(self.stack.g_rear) ** 2
        self._h2_cross = self.stack.g_front * np.conj(self.stack.g_rear)
        self.exp = iso8608.OCTAVE_EXP.astype(float)
        self.lo, self.hi = iso8608.octave_edges()
        self.M_log = np.log10(iso8608.class_matrix())  # (10, 8)
        self.gm_log = np.log10([iso8608.gd_n0(c) for c in iso8608.ROAD_CLASSES])
        self.to_n0 = iso8608.WAVINESS * np.log10(2.0 ** self.exp / iso8608.N0)  # log10 G(n_c) -> G(n0)
        self.rho = _bin_correlation(self.opts["window"])
        # neighbouring bins are correlated: K bins carry the information of K / bin_count_factor
        self.bin_count_factor = 1 + 2 * self.rho[0] + 2 * self.rho[1]
        # the noise floors' likelihood-ratio test ("robust", noise_level): the least
        # NLL drop that keeps the floors of a buffer with k sensors, [k - 1]
        lvl = config.noise_level
        self.noise_nll_min = (np.array([chi2.ppf(1.0 - lvl, k) for k in range(1, len(outs) + 1)])
                              * self.bin_count_factor / 2 if lvl > 0 else np.full(len(outs), -np.inf))
        # static spring deflection (sag) of the nominal bike: the spring carries the
        # sprung mass's share of the weight, W_s = m_s g b / p (front), m_s g (p - b) / p
        vp = model.params
        self.sag = {"defl_front": vp.m_s * G_N * vp.b / vp.p / vp.k_ft,
                    "defl_rear": vp.m_s * G_N * (vp.p - vp.b) / vp.p / vp.k_rr}
        self.travel = {"defl_front": config.travel_front, "defl_rear": config.travel_rear}
        self._bound_sensor = np.array([s in self.sag for s in config.sensors])
        # the deflection sensors' anti-alias low-pass (sensor_cutoff_hz): |H_s|² per sensor
        fc = config.sensor_cutoff_hz
        self.sensor_h2 = np.stack([sensor_filter_h2(self.f, fc) if s in self.sag else np.ones_like(self.f)
                                   for s in config.sensors])  # (S, nf)
        self._filtered = fc > 0 and bool(self._bound_sensor.any())
        if self._filtered and self.opts["expected"]:
            # bins beyond sensor_cut f_c are left out (as beyond contact_cut)
            self.f_usable &= ~(self._bound_sensor[:, None] & (self.f[None, :] > config.sensor_cut * fc))
        self.friction = np.array([config.friction_front, config.friction_rear], dtype=float)
        self._friction = bool(np.any(self.friction > 0))
        self.equivalent = bool(self.opts["expected"] and (config.unilateral_tyre or self._friction))
        # the model outputs the equivalent terms integrate: the wheels (tyre), the suspensions (friction)
        self._equiv_outputs = ("z_ft", "z_rr") * config.unilateral_tyre + ("s_ft", "s_rr") * self._friction
        if self.equivalent:
            # the equivalent linear tyre and friction damping (unilateral_tyre,
            # friction_front / _rear): the model, the rows of the sensors' outputs, the
            # static tyre deflections W / k_T and the ISO band on a log grid of n with
            # the weights of a trapezoid in ln n times n (n / n0)^-2
            self.model = model
            self._outs = tuple(outs)
            self.tyre_static = np.array(static_wheel_loads(vp)) / vp.k_T
            ln = np.linspace(np.log(iso8608.BAND_MIN), np.log(iso8608.BAND_MAX), TYRE_GRID)
            tw = np.full(ln.size, ln[1] - ln[0])
            tw[[0, -1]] /= 2
            self.tyre_n = np.exp(ln)
            self.tyre_w = tw * self.tyre_n * (self.tyre_n / iso8608.N0) ** -iso8608.WAVINESS
            self.tyre_delay = np.exp(-2j * np.pi * self.tyre_n * self.wheelbase)  # the rear road at n

    def h2(self, vbar: np.ndarray) -> np.ndarray:
        """|H(f_k, v̄)|² for each buffer: (B, n_sensors, nf); bilinear from the stack
        (paper) or exact (corrected variants)."""
        st = self.stack
        if self.opts["expected"]:
            # |G_f + G_r e^{-jwt}|² = |G_f|² + |G_r|² + 2 Re(G_f conj(G_r) e^{jwt}), tau = p / v̄
            wt = 2 * np.pi * self.f[None, :] * (self.wheelbase / vbar[:, None])  # (B, nf)
            c, s_ = np.cos(wt)[:, None, :], np.sin(wt)[:, None, :]
            return self._h2_const[None] + 2 * (self._h2_cross.real[None] * c - self._h2_cross.imag[None] * s_)
        j = np.clip(np.searchsorted(st.speeds, vbar) - 1, 0, st.speeds.size - 2)
        t = ((vbar - st.speeds[j]) / (st.speeds[j + 1] - st.speeds[j]))[:, None, None]
        lo = np.moveaxis(st.mag2[:, j, :], 1, 0)  # (B, n_s, nf)
        hi = np.moveaxis(st.mag2[:, j + 1, :], 1, 0)
        return (1.0 - t) * lo + t * hi

    def classify(self, time: np.ndarray, speed: np.ndarray, resp: np.ndarray) -> dict:
        """Classify B complete buffers: time, speed (B, n); resp (B, n_sensors, n).

        Returns the columns of a :class:`ProfileResult` (one row per buffer)."""
        cfg = self.cfg
        B = time.shape[0]
        # sensor fallback: a sensor with a non-finite sample in a buffer is left out of
        # that buffer, the others classify it; with none left the buffer is unclassified
        sensor_ok = np.isfinite(resp).all(2)  # (B, S)
        finite = np.isfinite(time).all(1) & np.isfinite(speed).all(1) & sensor_ok.any(1)
        with np.errstate(invalid="ignore"):
            dt = np.diff(time, axis=1)
            nonmono = (dt <= 0).any(1)
            gap = (dt > cfg.gap_factor / cfg.fs).any(1)
            vbar = speed.mean(1)
            negative = (speed < 0).any(1)
        reason = np.full(B, None, dtype=object)
        if cfg.validity:
            with np.errstate(invalid="ignore", divide="ignore"):
                for check, mask in self._validity(speed, vbar, resp).items():
                    reason[mask] = VALIDITY_REASONS[check]
        bound_reasons = ([VALIDITY_REASONS[c] for c in BOUND_CHECKS if c in cfg.validity]
                         if cfg.bounds and self._bound_sensor.any() else [])
        for mask, why in ((vbar > self.stack.speeds[-1], "speed outside stack"),
                          (vbar < cfg.v_min, "speed below v_min"),
                          (negative, "negative speed"),
                          (gap, "time gap"),
                          (nonmono, "non-monotonic time"),
                          (~finite, "non-finite samples")):
            reason[mask] = why  # later entries win: the most basic fault is reported
        ok = np.equal(reason, None)
        # a buffer whose final reason is a bound check is estimated too (a lower bound)
        bounded = np.isin(reason, bound_reasons) if bound_reasons else np.zeros(B, dtype=bool)
        band = np.full((B, 10), np.nan)
        nb = np.zeros(B, dtype=np.int16)
        gd = np.full(B, np.nan)
        cls = np.full(B, -1, dtype=np.int8)
        bound = np.full(B, -1, dtype=np.int8)
        est = ok | bounded
        if est.any():
            use = sensor_ok.copy()
            use[bounded] &= self._bound_sensor[None, :]  # a bound from the suspension's travel only
            b_band, b_nb, b_gd, b_cls = self._estimate(vbar[est], resp[est], use[est])
            band[est], nb[est], gd[est] = b_band, b_nb, b_gd
            cls[est] = np.where(ok[est], b_cls, -1)
            bound[est] = np.where(bounded[est], b_cls, -1)
            sub = reason[est]
            sub[ok[est] & (b_cls < 0)] = "too few bands"
            reason[est] = sub
        with np.errstate(invalid="ignore"):
            dist = np.where(np.isfinite(vbar) & (vbar > 0), vbar * (self.n / cfg.fs), 0.0)
        return {"t_start": time[:, 0].copy(), "t_end": time[:, -1].copy(), "mean_speed": vbar, "distance": dist,
                "band_psd": band, "n_bands": nb, "class_index": cls, "reason": reason, "gd_n0": gd,
                "bound_index": bound}

    def _lines(self, value: np.ndarray, usable: np.ndarray) -> np.ndarray:
        """Bins (B, S, nf) of narrow spectral lines (``line_mask``): value_k above
        ``line_ratio`` times the median of the usable bins k±3 ... k±5, widened by one bin
        each side."""
        nf = value.shape[2]
        k = np.arange(nf)
        offs = np.array([-5, -4, -3, 3, 4, 5])
        j = k[:, None] + offs[None, :]  # (nf, 6)
        inside = (j >= 0) & (j < nf)
        jc = np.clip(j, 0, nf - 1)
        nb = np.where(inside[None, None] & usable[:, :, jc], value[:, :, jc], np.nan)  # (B, S, nf, 6)
        # median of the finite neighbours (np.nanmedian's result, without its per-slice
        # masked-array path): sorted, NaN last, the middle one or the mean of the two
        srt = np.sort(nb, axis=3)
        k = np.isfinite(srt).sum(axis=3, keepdims=True)
        lo = np.take_along_axis(srt, np.maximum(k - 1, 0) // 2, axis=3)[..., 0]
        hi = np.take_along_axis(srt, np.minimum(k // 2, 5), axis=3)[..., 0]
        ref = np.where(k[..., 0] > 0, (lo + hi) / 2, np.nan)
        with np.errstate(invalid="ignore"):
            peak = usable & (value > self.cfg.line_ratio * ref)
        line = peak.copy()
        line[:, :, 1:] |= peak[:, :, :-1]
        line[:, :, :-1] |= peak[:, :, 1:]
        return line

    def _validity(self, speed: np.ndarray, vbar: np.ndarray, resp: np.ndarray) -> dict:
        """Masks (B,) of the buffers each configured validity check rejects (in the order
        of ``VALIDITY_CHECKS``; a later check's reason wins)."""
        cfg = self.cfg
        out = {}
        names = list(cfg.sensors)
        for check in VALIDITY_CHECKS:
            if check not in cfg.validity:
                continue
            m = np.zeros(resp.shape[0], dtype=bool)
            if check in ("lift_off", "travel"):
                for s, name in enumerate(names):
                    if name not in self.sag:
                        continue
                    x = resp[:, s, :]
                    if cfg.absolute_travel == "auto":
                        absolute = x.mean(1, keepdims=True) > 0.5 * self.sag[name]
                        travel = np.where(absolute, x, self.sag[name] - x)
                    elif cfg.absolute_travel:
                        travel = x  # compression from full extension
                    else:  # extension about the static equilibrium -> compression from full extension
                        travel = self.sag[name] - x
                    full = self.travel[name]
                    at = (travel <= cfg.limit_margin) if check == "lift_off" else (travel >= full - cfg.limit_margin)
                    m |= at.mean(1) > cfg.limit_share
                if check == "lift_off" and "acc_body" in names:
                    a = resp[:, names.index("acc_body"), :]
                    fall = (a - a.mean(1, keepdims=True)) < -(1.0 - cfg.free_fall_margin) * G_N
                    m |= fall.mean(1) > cfg.limit_share
            elif check == "clipping":
                r = cfg.clip_run
                for s in range(resp.shape[1]):
                    x = resp[:, s, :]
                    for ext in (x.max(1, keepdims=True), x.min(1, keepdims=True)):
                        at = x == ext
                        # a run of r equal samples at the extreme
                        run = at[:, :x.shape[1] - r + 1].copy()
                        for j in range(1, r):
                            run &= at[:, j:x.shape[1] - r + 1 + j]
                        m |= run.any(1) & (x.max(1) > x.min(1))
            elif check == "speed_change":
                m = np.abs(speed[:, -1] - speed[:, 0]) > cfg.speed_change_max * vbar
            elif check == "impulsive":
                x = resp - resp.mean(2, keepdims=True)
                m2 = (x * x).mean(2)
                kurt = (x**4).mean(2) / (m2 * m2)
                m = (kurt > cfg.kurtosis_max).any(1)
            out[check] = m
        return out

    def _band_sums(self, bidx: np.ndarray, valid: np.ndarray, ws: np.ndarray, value: np.ndarray):
        """Per-band sums over the bins of each buffer (a bin lies in one band at most):
        Σw, Σw·value and the correlation-weighted Σw² of the effective bin count."""
        B = ws.shape[0]
        flat = (np.arange(B)[:, None] * 10 + bidx)
        m = valid & (ws > 0)
        f = flat[m]
        wv = ws[m]
        W = np.bincount(f, wv, minlength=B * 10).reshape(B, 10)
        num = np.bincount(f, wv * value[m], minlength=B * 10).reshape(B, 10)
        q = None
        if self.opts["expected"]:
            q = np.bincount(f, wv * wv, minlength=B * 10).astype(float)  # int64 when no bin is used
            r1, r2 = self.rho
            for lag, r in ((1, r1), (2, r2)):
                if r:
                    same = m[:, lag:] & m[:, :-lag] & (bidx[:, lag:] == bidx[:, :-lag])
                    prod = (ws[:, lag:] * ws[:, :-lag])[same]
                    q += 2 * r * np.bincount(flat[:, lag:][same], prod, minlength=B * 10)
            q = q.reshape(B, 10)
        return W, num, q

    def _estimate(self, vbar: np.ndarray, resp: np.ndarray, sensor_ok: np.ndarray):
        """Band values, band count, G_d(n0) and class of B buffers; ``sensor_ok`` (B, S)
        says which sensors of each buffer take part (the others' bins are not usable)."""
        cfg, opts = self.cfg, self.opts
        resp = np.where(sensor_ok[:, :, None], resp, 0.0)
        x = resp - resp.mean(axis=2, keepdims=True)
        X = np.fft.rfft(x * self.win, axis=2)
        P = (X.real**2 + X.imag**2) * self.scale  # (B, S, nf) one-sided PSD of the response
        H2 = self.h2(vbar)
        n = self.f[None, :] / vbar[:, None]  # (B, nf) spatial frequency [cycles/m]
        usable = self.f_usable[None] & sensor_ok[:, :, None]
        if cfg.contact_length > 0:
            # tyre enveloping: the road input is the road averaged over the contact length
            nl = n * cfg.contact_length
            env = (np.sinc(nl) ** 2)[:, None, :] if cfg.contact_filter else None  # (B, 1, nf)
            usable &= (nl <= cfg.contact_cut)[:, None, :]
        else:
            env = None
        if not self.equivalent:
            return self._estimate_pass(P, H2, n, usable, env, vbar, sensor_ok, None)
        # (a pass narrows its ``usable`` in place: each repeated pass gets a copy)
        # the unilateral tyre and the seal friction: each pass's estimate sets the
        # equivalent terms of the next (module docstring, "Unilateral tyre")
        terms = self.no_terms(vbar.size)
        ratio = None
        for _ in range(cfg.tyre_iterations):
            out = self._estimate_pass(P, H2, n, usable.copy(), env, vbar, sensor_ok, ratio)
            terms = self.next_terms(vbar, out[2], terms)
            ratio = self.equivalent_ratio(vbar, terms, H2)
        return self._estimate_pass(P, H2, n, usable, env, vbar, sensor_ok, ratio)

    def _estimate_pass(self, P, H2, n, usable, env, vbar, sensor_ok, ratio):
        """One estimate of :meth:`_estimate` (band values, band count, G_d(n0), class),
        the expected periodogram multiplied by ``ratio`` (B, S, nf) when given (the
        unilateral tyre's |H_N|² / |H|²).  Narrows ``usable`` (B, S, nf) in place."""
        cfg, opts = self.cfg, self.opts
        with np.errstate(divide="ignore", invalid="ignore"):
            log2n = np.log2(n)
            if opts["expected"]:
                usable &= H2 >= cfg.h2_floor * H2.max(axis=2, keepdims=True)
                E = self.expected(vbar)
                if ratio is not None:
                    E = E * ratio
                if env is not None:
                    E = E * env
                if self._filtered:
                    E = E * self.sensor_h2[None]
                value = P / E  # G_d(n0) estimate of each bin
                if cfg.line_mask:
                    usable &= ~self._lines(value, usable)
                # the band variant averages G_d(n0) estimates and reports G_d(n_c)
                centre = (2.0 ** self.exp / iso8608.N0) ** -iso8608.WAVINESS
            else:
                if env is not None:
                    H2 = H2 * env
                if self._filtered:
                    H2 = H2 * self.sensor_h2[None]
                value, centre = vbar[:, None, None] * P / H2, np.ones(10)  # Eq. 32
        # band of each bin: edges at 2^(EXP +- 1/2), so index = floor(log2 n + 7.5)
        with np.errstate(invalid="ignore"):
            bidx = np.floor(log2n + 7.5)
        valid = np.isfinite(bidx) & (bidx >= 0) & (bidx <= 9)
        bidx = np.where(valid, bidx, 0).astype(np.intp)
        w = np.where(valid, np.exp(-0.5 * ((log2n - self.exp[bidx]) / cfg.sigma_octaves) ** 2), 0.0)
        B, S = P.shape[:2]
        # all sensors at once: rows are (buffer, sensor) pairs
        ws = np.where(usable, w[:, None, :], 0.0).reshape(B * S, -1)
        vals = np.where(usable, value, 0.0).reshape(B * S, -1)
        bi = np.repeat(bidx, S, axis=0)
        va = np.repeat(valid, S, axis=0)
        W, num, q = self._band_sums(bi, va, ws, vals)
        with np.errstate(invalid="ignore", divide="ignore"):
            val = num / W * centre[None, :]
            if q is not None:
                val = val / self._gamma_median(W * W / q)
        band_s = np.where(W > 0, val, np.nan).reshape(B, S, 10)
        has = np.isfinite(band_s)
        band = np.where(has.any(1), np.where(has, band_s, 0.0).sum(1) / np.maximum(has.sum(1), 1), np.nan)
        nb = np.isfinite(band).sum(1)
        if opts["classifier"] == "ml":
            sel = usable & ((n >= iso8608.BAND_MIN) & (n <= iso8608.BAND_MAX))[:, None, :]
            cnt = sel.sum((1, 2))
            with np.errstate(invalid="ignore", divide="ignore"):
                gd = np.where(cnt > 0, np.where(sel, value, 0.0).sum((1, 2)) / np.maximum(cnt, 1), np.nan)
                if opts.get("noise_fit"):
                    gd = self._noise_fit(gd, P, E, sel)
                # median-unbiased: K_eff independent bins per sensor (the sensors see the
                # same road, so they add little independent information)
                gd = gd / self._gamma_median(cnt / self.bin_count_factor / sensor_ok.sum(1))
                pick = np.argmin(np.abs(np.log10(gd)[:, None] - self.gm_log[None, :]), axis=1)
            good = (nb >= cfg.min_bands) & (gd > 0)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                lb = np.log10(band)  # (B, 10)
            fin = np.isfinite(lb)
            dist = np.where(fin[:, :, None], np.abs(lb[:, :, None] - self.M_log[None, :, :]), 0.0).sum(1)  # Eq. 33
            pick = np.argmin(dist, axis=1)
            # G_d(n0) implied by the bands (geometric mean along the ISO slope), for reports
            lg = np.where(fin, lb + self.to_n0[None, :], 0.0)
            gd = np.where(nb > 0, 10 ** (lg.sum(1) / np.maximum(nb, 1)), np.nan)
            good = nb >= cfg.min_bands
        cls = np.where(good, pick, -1).astype(np.int8)
        return band, nb, gd, cls

    @staticmethod
    def no_terms(size: int) -> np.ndarray:
        """The linear model's equivalent terms (B, 4): tyre gains 1, no extra damping."""
        return np.tile([1.0, 1.0, 0.0, 0.0], (size, 1))

    def equivalent_terms(self, vbar: np.ndarray, gd: np.ndarray, terms: np.ndarray,
                         contact_length: float | None = None) -> np.ndarray:
        """Equivalent linear terms (B, 4) of the buffers: front and rear tyre gains [-]
        (``unilateral_tyre``, else 1) and extra damping of the front and rear
        suspension [N s/m] (``friction_front`` / ``friction_rear``, else 0), from the
        model with the current ``terms`` (B, 4) and the road level G_d = ``gd``.

        Tyre: N = Φ(δ_s / σ_δ), the probability that the linear tyre deflection stays
        above -δ_s, δ_s = W / k_T the static one.  Friction: c = sqrt(2 / π) F_c / σ_v,
        the expected slope of F_c sign(v) for a zero-mean Gaussian deflection rate v.
        σ² = G_d ∫ |x(v n)|² (n / n0)^-2 dn over the ISO band (the contact filter
        applied as in E_k), x the tyre deflection or the suspension's deflection rate.
        Gains clipped to ``TYRE_GAIN_MIN`` ... 1, damping to ``FRICTION_DAMPING_MAX``;
        the linear terms where ``gd`` is not a positive number.  ``contact_length``: L
        of the contact filter [m] (default the configuration's)."""
        ok = np.isfinite(gd) & (gd > 0)
        out = self.no_terms(vbar.size)
        if not ok.any():
            return out
        v = vbar[ok]
        t = terms[ok]
        uni, fric = self.cfg.unilateral_tyre, self._friction
        H = self.model.tyre_gain_response(v[:, None] * self.tyre_n[None, :], v, t[:, 0], t[:, 1], t[:, 2], t[:, 3],
                                          outputs=self._equiv_outputs)
        w = self.tyre_w[None, :]
        L = self.cfg.contact_length if contact_length is None else contact_length
        if L > 0 and self.cfg.contact_filter:
            w = w * np.sinc(self.tyre_n * L)[None, :] ** 2
        g = gd[ok, None]
        if uni:
            d_front = 1.0 - H[:, 0]  # the front road minus the wheel
            d_rear = self.tyre_delay[None, :] - H[:, 1]
            var = np.stack([(np.abs(d_front) ** 2 * w).sum(1), (np.abs(d_rear) ** 2 * w).sum(1)], axis=1) * g
            out[ok, :2] = np.clip(ndtr(self.tyre_static[None, :] / np.sqrt(var)), TYRE_GAIN_MIN, 1.0)
        if fric:
            s_front, s_rear = H[:, -2], H[:, -1]  # the suspensions' deflections
            om2 = (2 * np.pi * v[:, None] * self.tyre_n[None, :]) ** 2  # ω² of the deflection rate
            var = np.stack([(np.abs(s_front) ** 2 * om2 * w).sum(1), (np.abs(s_rear) ** 2 * om2 * w).sum(1)],
                           axis=1) * g
            with np.errstate(divide="ignore", invalid="ignore"):
                c = np.sqrt(2.0 / np.pi) * self.friction[None, :] / np.sqrt(var)
            out[ok, 2:] = np.where(self.friction[None, :] > 0, np.minimum(c, FRICTION_DAMPING_MAX), 0.0)
        return out

    def next_terms(self, vbar: np.ndarray, gd: np.ndarray, terms: np.ndarray,
                   contact_length: float | None = None) -> np.ndarray:
        """One update of the equivalent terms in the estimate's iteration:
        :meth:`equivalent_terms`, the friction damping relaxed to the geometric mean of
        the previous and the new value (where the previous is > 0).  Without it a
        buffer can cycle between two dampings: more damping, a smoother reading, a
        larger road level, less damping (twin, all effects: one buffer at 10 m/s
        between 62 and 177 N s/m, which made the fit's likelihood jump by 70 at one
        force); with it the cycle closes on the fixed point."""
        new = self.equivalent_terms(vbar, gd, terms, contact_length)
        prev = terms[:, 2:]
        new[:, 2:] = np.where(prev > 0, np.sqrt(prev * new[:, 2:]), new[:, 2:])
        return new

    def equivalent_ratio(self, vbar: np.ndarray, terms: np.ndarray, H2: np.ndarray) -> np.ndarray:
        """|H_N(f_k, v̄)|² / |H(f_k, v̄)|² (B, S, nf) of each sensor: the model with the
        equivalent ``terms`` (B, 4) of :meth:`equivalent_terms` over the model's own
        (``H2`` from :meth:`h2`); 1 for a buffer with the linear terms and where |H|² is 0."""
        ratio = np.ones(H2.shape)
        part = (terms[:, :2] < 1.0).any(1) | (terms[:, 2:] > 0.0).any(1)
        if part.any():
            t = terms[part]
            H = self.model.tyre_gain_response(self.f, vbar[part], t[:, 0], t[:, 1], t[:, 2], t[:, 3],
                                              outputs=self._outs)
            h = H2[part]
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio[part] = np.where(h > 0, (H.real ** 2 + H.imag ** 2) / h, 1.0)
        return ratio

    def _noise_fit(self, g0: np.ndarray, P: np.ndarray, E: np.ndarray, sel: np.ndarray) -> np.ndarray:
        """Joint maximum-likelihood G_d(n0) and white noise floors N_s (``"robust"``):
        multiplicative Itakura-Saito updates, vectorised over buffers.  Returns G_d(n0).

        With the model m = G E + N and r = G / m = 1 / (E + N / G) the updates read
        G <- Σ P E r² / Σ E r (summed over the buffer's sensors) and
        N <- N Σ P r² / (G Σ r), the updates of the module docstring with G cancelled.

        Layout: the selected bins of each (buffer, sensor) row are packed to the front,
        in bin order, and the rows laid side by side in a C-ordered array (K, rows), K
        the most selected bins of any row; the padding has P = E = 0 and an infinite
        model (r = 0 exactly), so each update is two passes over contiguous arrays and
        two fused sums, without masks.  numpy sums such an array over K row by row,
        vectorised across the columns, i.e. in bin order for each column: adding the
        padding's exact zeros changes nothing, so a buffer's result does not depend on
        K or on the other buffers of the call (streaming = batch; a single column is
        given a second, empty one, as numpy sums a lone column pairwise).  Equal to the
        masked form of the module docstring up to the order of the additions (~1e-15
        relative)."""
        B, S, nf = P.shape
        tiny = 1e-300
        rows = S * B  # sensor-major: column s * B + b
        s2 = sel.transpose(1, 0, 2).reshape(rows, nf)
        k_max = int(s2.sum(1).max()) if s2.size else 0
        if k_max == 0:
            return np.full(B, np.nan)
        cols = max(rows, 2)
        order = np.argsort(~s2, axis=1, kind="stable")[:, :k_max]

        def packed(x, fill):
            out = np.full((k_max, cols), fill)
            v = np.take_along_axis(x.transpose(1, 0, 2).reshape(rows, nf), order, 1).T
            out[:, :rows] = np.where(msk, v, fill)
            return out

        msk = np.take_along_axis(s2, order, 1).T
        Pc = packed(P, 0.0)
        Ec = packed(E, 0.0)
        Ep = packed(E, np.inf)  # the padding's r = 1 / inf = 0 exactly: it adds nothing to any sum
        PE = Pc * Ec
        Pm = packed(P, np.inf).min(axis=0)[:rows]
        N = np.where(np.isfinite(Pm) & (Pm > 0), 0.01 * Pm, 0.0).reshape(S, B)  # start: 1 % of the smallest bin
        ok = np.isfinite(g0) & (g0 > 0)  # without a start value G stays 0: no estimate
        g = np.where(ok, g0, 1.0)
        r = np.empty_like(Pc)
        t = np.zeros(cols)
        ein = np.einsum
        for _ in range(self.cfg.noise_iterations):
            t[:rows] = ((N + tiny) / g).ravel()
            np.add(Ep, t, out=r)
            np.divide(1.0, r, out=r)
            g = (ein("kr,kr,kr->r", PE, r, r)[:rows].reshape(S, B).sum(0)
                 / np.maximum(ein("kr,kr->r", Ec, r)[:rows].reshape(S, B).sum(0), tiny))
            t[:rows] = ((N + tiny) / g).ravel()
            np.add(Ep, t, out=r)
            np.divide(1.0, r, out=r)
            N = N * ein("kr,kr,kr->r", Pc, r, r)[:rows].reshape(S, B) / np.maximum(
                g * r.sum(0)[:rows].reshape(S, B), tiny)
        # the likelihood-ratio test: a buffer keeps its floors only when they lower the
        # Whittle NLL Σ (log m + P / m) by more than noise_nll_min; else the "ml" G_d
        g_ml = np.where(ok, g0, 1.0)
        mk = np.zeros(Pc.shape, dtype=bool)
        mk[:, :rows] = msk
        drop = self._whittle_nll(Pc, Ec, mk, g_ml, np.zeros((S, B))) - self._whittle_nll(Pc, Ec, mk, g, N)
        k = msk.any(0).reshape(S, B).sum(0)  # sensors with bins in the buffer
        keep = (k > 0) & (drop > self.noise_nll_min[np.maximum(k, 1) - 1])
        g = np.where(keep, g, g_ml)
        return np.where(ok & (g > 0), g, np.nan)

    @staticmethod
    def _whittle_nll(Pc, Ec, mk, g, N) -> np.ndarray:
        """Whittle negative log-likelihood Σ (log m + P / m), m = G E + N, of each buffer
        (G: (B,), N: (S, B)) over its selected bins ``mk``, in the packed layout of
        :meth:`_noise_fit` (all of its columns, so that a lone buffer is summed as in a
        batch)."""
        S, B = N.shape
        rows = S * B
        gc, nc = np.ones(Pc.shape[1]), np.zeros(Pc.shape[1])
        gc[:rows], nc[:rows] = np.tile(g, S), N.reshape(rows)
        m = np.where(mk, np.maximum(Ec * gc[None, :] + nc[None, :], 1e-300), 1.0)
        v = np.where(mk, np.log(m) + Pc / m, 0.0)
        return v.sum(0)[:rows].reshape(S, B).sum(0)

    def periodogram(self, resp: np.ndarray) -> np.ndarray:
        """One-sided PSD (B, S, nf) of buffers of the response, mean removed, windowed."""
        x = resp - resp.mean(axis=2, keepdims=True)
        X = np.fft.rfft(x * self.win, axis=2)
        return (X.real**2 + X.imag**2) * self.scale

    def contact_nll(self, vbar: np.ndarray, resp: np.ndarray, lengths: np.ndarray, reference: float,
                    cutoffs: np.ndarray = np.zeros(1), equivalent: bool = False) -> np.ndarray:
        """Whittle negative log-likelihood summed over B buffers (every sensor taking
        part) for each contact length of ``lengths`` [m] and each deflection sensor
        cutoff of ``cutoffs`` [Hz] (0: none), shape (lengths, cutoffs), on the bins with
        n ``reference`` <= ``contact_cut`` (:func:`fit_contact_length`).  ``equivalent``:
        with the equivalent terms of this core's ``unilateral_tyre`` and friction,
        iterated with each buffer's road level as the estimator does."""
        if equivalent and not self.equivalent:
            raise ValueError("contact_nll: equivalent needs a core configured with unilateral_tyre or friction")
        cfg = self.cfg
        P = self.periodogram(resp)
        H2 = self.h2(vbar)
        E = self.expected(vbar)
        n = self.f[None, :] / vbar[:, None]
        sel = (self.f_usable[None] & (H2 >= cfg.h2_floor * H2.max(axis=2, keepdims=True))
               & ((n >= iso8608.BAND_MIN) & (n <= iso8608.BAND_MAX)
                  & (n * reference <= cfg.contact_cut))[:, None, :])
        if cfg.line_mask:
            with np.errstate(divide="ignore", invalid="ignore"):
                sel &= ~self._lines(P / E, sel)
        K = sel.sum((1, 2))
        out = np.empty((lengths.size, cutoffs.size))
        for c, fc in enumerate(cutoffs):
            hs = np.where(self._bound_sensor[:, None], sensor_filter_h2(self.f, float(fc))[None, :], 1.0)  # (S, nf)
            Ec = E * hs[None]
            for j, L in enumerate(lengths):
                Ek = Ec * (np.sinc(n * L) ** 2)[:, None, :]
                Ez = np.where(sel, Ek, 1.0)
                G = np.where(sel, P / Ez, 0.0).sum((1, 2)) / np.maximum(K, 1)
                if equivalent:
                    terms = self.no_terms(vbar.size)
                    k_eff = K / self.bin_count_factor / P.shape[1]
                    for _ in range(cfg.tyre_iterations):
                        gd = np.where(K > 0, G / self._gamma_median(k_eff), np.nan)  # as the estimator's
                        terms = self.next_terms(vbar, gd, terms, contact_length=float(L))
                        Ez = np.where(sel, Ek * self.equivalent_ratio(vbar, terms, H2), 1.0)
                        G = np.where(sel, P / Ez, 0.0).sum((1, 2)) / np.maximum(K, 1)
                with np.errstate(divide="ignore"):
                    nll = np.log(Ez).sum((1, 2)) + K * np.log(np.where(G > 0, G, 1.0)) + K
                out[j, c] = float(nll[(K > 0) & (G > 0)].sum())
        return out

    def noise_floor(self, P: np.ndarray) -> np.ndarray:
        """White noise floor N_s of each sensor [unit²/Hz] from periodograms (B, S, nf)
        of many buffers: the 5th percentile over the buffers of each buffer's median
        above ``f_max_hz`` (out of the estimator's band, where the response has been
        cut by the sensor's filter and the smoothest buffers hold little else than
        noise); zeros when no bin lies above ``f_max_hz``."""
        hi = self.f > self.cfg.f_max_hz
        if not hi.any() or P.shape[0] == 0:
            return np.zeros(P.shape[1])
        return np.percentile(np.median(P[:, :, hi], axis=2), 5, axis=0)

    @staticmethod
    def _gamma_median(k: np.ndarray) -> np.ndarray:
        """Median of Gamma(k, 1/k) -- a weighted mean of k independent exponential
        bins -- by the asymptotic series of the Gamma median (Choi 1994),
        1 - 1/(3k) + 8/(405k²) + 184/(25515k³); 0.07 % off at k = 1 (exact ln 2).

        Eq. 33 is an L1 distance whose minimiser over a shift of all bands is the
        median of the band deviations, so band values are made median-unbiased."""
        k = np.clip(k, 1.0, None)
        return 1.0 - 1.0 / (3 * k) + 8.0 / (405 * k**2) + 184.0 / (25515 * k**3)


_CORE_CACHE: dict = {}


def _core_for(cfg: ProfileParams, model: FullVehicleModel) -> _Core:
    """Prepared core (stack, windows, expected periodogram) for a configuration and a
    vehicle; the last few are kept, so repeated runs do not rebuild them.  Cores are
    read-only after construction, so sharing them is safe."""
    key = (cfg, model.params)
    core = _CORE_CACHE.get(key)
    if core is None:
        if len(_CORE_CACHE) >= 8:
            _CORE_CACHE.pop(next(iter(_CORE_CACHE)))
        core = _CORE_CACHE[key] = _Core(cfg, model)
    return core


class ProfileResult(Sequence):
    """Classifications of consecutive buffers, stored as columns (fast for long logs);
    indexing or iterating gives :class:`Classification` objects.

    Columns (``.columns``): t_start, t_end [s], mean_speed [m/s], distance [m],
    band_psd (n, 10) [m^3], n_bands, class_index (-1 = not classified), reason,
    gd_n0 [m^3], bound_index (class index of ``at_least``, -1 = none).
    """

    _KEYS = ("t_start", "t_end", "mean_speed", "distance", "band_psd", "n_bands", "class_index", "reason", "gd_n0",
             "bound_index")

    def __init__(self, parts: Sequence[dict] = ()):
        parts = [p for p in parts if len(p["t_start"])]
        if parts:
            self.columns = {k: np.concatenate([p[k] for p in parts]) for k in self._KEYS}
        else:
            self.columns = {k: np.empty((0, 10) if k == "band_psd" else 0) for k in self._KEYS}
            self.columns["reason"] = np.empty(0, dtype=object)
            self.columns["class_index"] = np.empty(0, dtype=np.int8)
            self.columns["bound_index"] = np.empty(0, dtype=np.int8)

    def __len__(self) -> int:
        return int(self.columns["t_start"].size)

    def _row(self, i: int) -> Classification:
        c = self.columns
        k = int(c["class_index"][i])
        b = int(c["bound_index"][i])
        return Classification(float(c["t_start"][i]), float(c["t_end"][i]), float(c["mean_speed"][i]),
                              float(c["distance"][i]), tuple(float(x) for x in c["band_psd"][i]),
                              int(c["n_bands"][i]), iso8608.ROAD_CLASSES[k] if k >= 0 else None,
                              c["reason"][i], float(c["gd_n0"][i]), iso8608.ROAD_CLASSES[b] if b >= 0 else None)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self._row(j) for j in range(*i.indices(len(self)))]
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(i)
        return self._row(i)

    @property
    def road_class(self) -> list:
        """Class per buffer (None where not classified)."""
        return [iso8608.ROAD_CLASSES[k] if k >= 0 else None for k in self.columns["class_index"]]

    def class_distance(self) -> dict:
        """Distance per class A-H, ``unclassified`` and ``total`` [m]."""
        c = self.columns
        d = {name: float(c["distance"][c["class_index"] == i].sum()) for i, name in enumerate(iso8608.ROAD_CLASSES)}
        d["unclassified"] = float(c["distance"][c["class_index"] < 0].sum())
        d["total"] = float(sum(d.values()))
        return d

    def bound_distance(self) -> dict:
        """Of the unclassified distance, the part with a lower bound: distance per
        ``at_least`` class A-H [m] (zeros without ``ProfileParams.bounds``)."""
        c = self.columns
        return {name: float(c["distance"][c["bound_index"] == i].sum()) for i, name in enumerate(iso8608.ROAD_CLASSES)}

    def to_dicts(self) -> list:
        """One dict per buffer (:meth:`Classification.to_dict`)."""
        return [r.to_dict() for r in self]

    def to_dict(self) -> dict:
        """``class_distance`` (:meth:`class_distance` [m]), ``bound_distance``
        (:meth:`bound_distance` [m]) and ``buffers`` (:meth:`to_dicts`)."""
        return {"class_distance": self.class_distance(), "bound_distance": self.bound_distance(),
                "buffers": self.to_dicts()}


class ProfileEstimator:
    """Streaming road profile estimator, like an ECU (Fig. 7): feed chunks of samples
    with :meth:`update` (the estimator protocol, ``estimators.base``), get one
    :class:`Classification` per completed buffer (:attr:`latest`), and all of them
    from :meth:`finish`.

    Memory is fixed: a ring buffer of one buffer length per channel (plus the chunk
    being processed); buffers are consecutive and do not overlap.  Completed buffers
    of a chunk are classified together, vectorised; the result of a buffer does not
    depend on how the log was chunked (bit-identical to :func:`classify_log`).

    Parameters
    ----------
    params : ProfileParams, optional
        Settings; keyword arguments override its fields.
    model : FullVehicleModel, optional
        The vehicle model whose transfer functions form the stack (Table 2 default).
    keep_results : bool
        Keep every classification (``results``); switch off for endless streams and
        read :meth:`class_distance` only (running totals are always kept).

    Examples
    --------
    >>> est = ProfileEstimator(buffer_s=1.0, variant="ml")
    >>> # for chunk in log: est.update(chunk).latest   # dict of arrays -> new buffers
    >>> # est.finish(); est.class_distance()
    """

    def __init__(self, params: ProfileParams | None = None, model: FullVehicleModel | None = None,
                 keep_results: bool = True, **overrides):
        cfg = params or ProfileParams()
        if overrides:
            names = {f.name for f in dataclasses.fields(ProfileParams)}
            bad = sorted(set(overrides) - names)
            if bad:
                raise TypeError(f"ProfileEstimator: unexpected keyword argument(s) {', '.join(bad)}")
            cfg = dataclasses.replace(cfg, **overrides)
        self.params = cfg
        self.model = model or FullVehicleModel()
        self._core = _core_for(cfg, self.model)
        self._channels = ("time", "speed") + tuple(cfg.sensors)
        n = cfg.n_samples
        self._ring = np.empty((len(self._channels), n))
        self._fill = 0
        self._checked_rate = False
        self._keep = keep_results
        self._parts: list[dict] = []
        self._totals = {c: 0.0 for c in iso8608.ROAD_CLASSES} | {"unclassified": 0.0}
        self._result_cache: ProfileResult | None = None
        #: Buffers completed by the last :meth:`update` (a :class:`ProfileResult`).
        self.latest: ProfileResult = ProfileResult()

    @property
    def channels(self) -> tuple:
        """Channels :meth:`update` needs."""
        return self._channels

    @property
    def results(self) -> ProfileResult:
        """Every classification so far (when ``keep_results``)."""
        if self._result_cache is None or len(self._result_cache) != sum(len(p["t_start"]) for p in self._parts):
            self._result_cache = ProfileResult(self._parts)
        return self._result_cache

    def _arrays(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        missing = [c for c in self._channels if c not in chunk]
        if missing:
            raise ValueError(f"signals: missing channel(s) {', '.join(missing)}; got {', '.join(sorted(chunk))}")
        arrs = [np.asarray(chunk[c], dtype=float) for c in self._channels]
        if len({a.shape for a in arrs}) != 1 or arrs[0].ndim != 1:
            raise ValueError("signals: channels must be 1-D arrays of equal length; got "
                             + ", ".join(f"{c}={a.shape}" for c, a in zip(self._channels, arrs)))
        return np.vstack(arrs) if arrs[0].size else np.empty((len(arrs), 0))

    def _check_rate(self, t: np.ndarray) -> None:
        dt = np.diff(t[np.isfinite(t)])
        if dt.size >= 2:
            med = float(np.median(dt))
            if not abs(med * self.params.fs - 1.0) < 0.01:
                raise ValueError(f"time: sample interval {med:.6g} s does not match the estimator's "
                                 f"fs = {self.params.fs:g} Hz (resample the log first)")
            self._checked_rate = True

    def update(self, chunk: Mapping[str, np.ndarray]) -> "ProfileEstimator":
        """Add samples; the classifications of the buffers completed by them are in
        :attr:`latest` (a :class:`ProfileResult`: a sequence whose
        :class:`Classification` objects are only built when read, so long streams
        cost no Python objects).

        Parameters
        ----------
        chunk : mapping of str to array_like
            ``time`` [s], ``speed`` [m/s] and the configured sensor channels
            (``defl_front``, ``defl_rear`` [m], ...), equal lengths, any chunk size.

        Returns
        -------
        ProfileEstimator
            ``self``.
        """
        self.latest = ProfileResult(self._update(chunk))
        return self

    def _update(self, chunk) -> list:
        a = self._arrays(chunk)
        if not self._checked_rate:
            self._check_rate(np.concatenate([self._ring[0, :self._fill], a[0]]))
        n = self.params.n_samples
        blocks = []
        pos = 0
        total = a.shape[1]
        if self._fill:
            take = min(n - self._fill, total)
            self._ring[:, self._fill:self._fill + take] = a[:, :take]
            self._fill += take
            pos = take
            if self._fill == n:
                blocks.append(self._ring[None].copy())
                self._fill = 0
        nfull = (total - pos) // n
        if nfull:
            blocks.append(a[:, pos:pos + nfull * n].reshape(a.shape[0], nfull, n).transpose(1, 0, 2))
            pos += nfull * n
        rest = total - pos
        if rest:
            self._ring[:, :rest] = a[:, pos:]
            self._fill = rest
        if not blocks:
            return []
        blk = blocks[0] if len(blocks) == 1 else np.concatenate(blocks)
        cols = self._core.classify(blk[:, 0, :], blk[:, 1, :], blk[:, 2:, :])
        self._record(cols)
        return [cols]

    def _record(self, cols: dict) -> None:
        ci, d = cols["class_index"], cols["distance"]
        for i, c in enumerate(iso8608.ROAD_CLASSES):
            self._totals[c] += float(d[ci == i].sum())
        self._totals["unclassified"] += float(d[ci < 0].sum())
        if self._keep:
            self._parts.append(cols)

    def finish(self) -> "ProfileResult":
        """Close the log: a partial last buffer is reported unclassified
        (``"incomplete buffer"``) with its distance, so nothing is lost (it is
        :attr:`latest` then).  Returns every classification (:attr:`results`; empty
        without ``keep_results``: read :meth:`class_distance`)."""
        self.latest = ProfileResult()
        if not self._fill:
            return self.results
        part = self._ring[:, :self._fill]
        fin = np.isfinite(part[1])
        v = float(part[1][fin].mean()) if fin.any() else float("nan")
        dist = v * self._fill / self.params.fs if np.isfinite(v) and v > 0 else 0.0
        cols = {"t_start": part[0, :1].copy(), "t_end": part[0, -1:].copy(), "mean_speed": np.array([v]),
                "distance": np.array([dist]), "band_psd": np.full((1, 10), np.nan),
                "n_bands": np.zeros(1, dtype=np.int16), "class_index": np.full(1, -1, dtype=np.int8),
                "reason": np.array(["incomplete buffer"], dtype=object), "gd_n0": np.full(1, np.nan),
                "bound_index": np.full(1, -1, dtype=np.int8)}
        self._fill = 0
        self._record(cols)
        self.latest = ProfileResult([cols])
        return self.results

    def class_distance(self) -> dict:
        """Distance travelled per class so far [m] (end of Sec. 5.5): keys A-H,
        ``unclassified`` and ``total`` (= the sum of the others)."""
        d = dict(self._totals)
        d["total"] = float(sum(d.values()))
        return d


@dataclass(frozen=True)
class ContactFit:
    """Result of :func:`fit_contact_length`.

    Attributes
    ----------
    contact_length : float
        Fitted effective contact length L [m] (for ``ProfileParams.contact_length``).
    grid : tuple of float
        Candidate lengths [m].
    nll : tuple of float
        Negative log-likelihood of each candidate, relative to the best [-].
    interval : tuple of float
        Candidates within the likelihood-ratio bound of 95 % (Δ NLL <= 1.92, the
        bins' correlation accounted for) [m]: (lowest, highest).
    n_buffers : int
        Buffers that entered the fit.
    at_edge : bool
        The best candidate is the largest of the grid (the fit wants more: widen it).
    sensor_cutoff_hz : float
        Fitted -3 dB frequency of the deflection sensors' low-pass [Hz] (for
        ``ProfileParams.sensor_cutoff_hz``; 0: none fits better than any candidate, or
        the fit was not asked for).
    cutoff_grid : tuple of float
        Candidate cutoffs [Hz] (0: no filter).
    cutoff_nll : tuple of float
        Negative log-likelihood of each candidate cutoff at its best contact length,
        relative to the best [-].
    unilateral_tyre : bool
        The unilateral tyre fits better than the linear model's (for
        ``ProfileParams.unilateral_tyre``); the contact length is then fitted with it.
    tyre_nll : float
        Least negative log-likelihood with the unilateral tyre minus that with the
        linear one [-] (< 0: the unilateral fits better; 0 when not fitted).
    friction_front, friction_rear : float
        Fitted seal friction of the front and rear suspension [N] (for
        ``ProfileParams.friction_front`` / ``friction_rear``; 0 when none fits better
        or the fit was not asked for).
    friction_grid : tuple of float
        Candidate front friction forces [N] (the rear's is ``FRICTION_REAR_SHARE``
        times it).
    friction_nll : tuple of float
        Negative log-likelihood of each candidate at its best contact length, relative
        to the best [-].
    """

    contact_length: float
    grid: tuple
    nll: tuple
    interval: tuple
    n_buffers: int
    at_edge: bool
    sensor_cutoff_hz: float = 0.0
    cutoff_grid: tuple = (0.0,)
    cutoff_nll: tuple = (0.0,)
    unilateral_tyre: bool = False
    tyre_nll: float = 0.0
    friction_front: float = 0.0
    friction_rear: float = 0.0
    friction_grid: tuple = (0.0,)
    friction_nll: tuple = (0.0,)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


#: Default candidates of :func:`fit_contact_length` [m]: point contact to twice the
#: static contact length of a large touring tyre.
CONTACT_GRID: tuple = tuple(round(0.02 * i, 2) for i in range(16))

#: Default candidate cutoffs of the deflection sensors' low-pass for
#: :func:`fit_contact_length` [Hz]: none (0), then 10 ... 80 Hz in quarter octaves (a
#: cutoff above the estimator's ``f_max_hz`` of 40 Hz hardly differs from none).
CUTOFF_GRID: tuple = (0.0,) + tuple(round(10.0 * 2 ** (i / 4), 1) for i in range(13))

#: Default candidates of the front suspension's seal friction for
#: :func:`fit_contact_length` (``friction=True``) [N]: none (0), then 10 ... 160 N in
#: half octaves (fork seals and bushings of a pair of legs: some tens of N).
FRICTION_GRID: tuple = (0.0,) + tuple(round(10.0 * 2 ** (i / 2), 1) for i in range(9))

#: The rear suspension's seal friction at the wheel as a share of the front's [-]: one
#: damper seal and the linkage's bearings, seen through the linkage's motion ratio,
#: against two fork legs' seals and bushings (an assumption, not fitted: the two
#: sensors see both ends, so one scale is what a ride tells reliably).
FRICTION_REAR_SHARE: float = 0.5

#: :func:`fit_contact_length` with ``friction``: most rounds of the force's profile at
#: the contact length and the length's profile at the force (coordinate descent; it
#: stops once neither moves).
FRICTION_ROUNDS: int = 3

#: :func:`fit_contact_length` uses the buffers whose mean periodogram over
#: f_max / 2 ... f_max is at least this many times the sensor's noise floor
#: (``_Core.noise_floor``) on every deflection sensor [-] (20 dB).  On the twin's
#: calibration seed 9201: sensor-error world (30 Hz filter, no contact patch) 320 of 542
#: buffers, fitted 33.6 Hz / 0.013 m, with every buffer 40 Hz / 0.114 m (the noise
#: read as a weaker roll-off and as a contact patch); all effects with the 30 Hz
#: filter given, 197 of 510 buffers, 0.127 m, with every buffer 0.000 m (the twin's
#: static contact length 0.158 m).
FIT_SNR: float = 100.0


def _parabola_min(x: np.ndarray, y: np.ndarray) -> float:
    """Abscissa of the minimum of the parabola through three points, the middle one the
    lowest (clipped to the outer two; the middle one when the parabola is not convex)."""
    den = (x[0] - x[1]) * (x[0] - x[2]) * (x[1] - x[2])
    a2 = (x[2] * (y[1] - y[0]) + x[1] * (y[0] - y[2]) + x[0] * (y[2] - y[1])) / den
    b2 = (x[2] ** 2 * (y[0] - y[1]) + x[1] ** 2 * (y[2] - y[0]) + x[0] ** 2 * (y[1] - y[2])) / den
    return float(np.clip(-b2 / (2 * a2), x[0], x[2])) if a2 > 0 else float(x[1])


def fit_contact_length(logs, params: ProfileParams | None = None, model: FullVehicleModel | None = None,
                       grid=CONTACT_GRID, reference: float = 0.2, cutoffs=CUTOFF_GRID, tyre: bool = False,
                       friction=None) -> ContactFit:
    """Fit the tyre's effective contact length L from rides (beyond the paper; issue 9
    part 3, "adapting to the real vehicle"): the L whose contact filter |sinc(n L)|²
    makes the spectra of every buffer most likely under the estimator's model.

    Method: for each candidate L and each buffer that the estimator would classify
    (``params``' validity checks applied), the Whittle negative log-likelihood of the
    usable bins, NLL = Σ_k [ln(G E_k(L)) + P_k / (G E_k(L))], with the buffer's road
    level G profiled out (its maximum-likelihood value, the mean of P_k / E_k(L));
    summed over buffers and sensors.  The bins are the same for every candidate, so
    the sums compare: those of the ``"ml"`` classifier with n ``reference`` <=
    ``contact_cut`` (n <= 2.2 cycles/m by default).  The best grid point is refined by a
    parabola through it and its neighbours.  The road's level G cancels, so a ride
    over any roads will do; its shape is assumed ISO (w = 2), as by the classifier.

    The deflection sensors' low-pass (``ProfileParams.sensor_cutoff_hz``) is fitted
    with it, on a grid of ``cutoffs`` (the likelihood over both; the cutoff keeps its
    grid value, quarter octaves apart): the contact filter acts at a spatial frequency
    n L, the sensor's at a temporal f = n v, so rides over a range of speeds tell them
    apart.  Without it the contact length absorbs the sensor's filter (twin, all
    effects, calibration seed 9201: 0.215 m fitted for the tyre's static 0.158 m; with
    the 30 Hz filter given, 0.175 m).  The joint fit finds a single filter (sensor-error
    world: 34.3 Hz for 30 Hz) but not beside friction and the contact patch (all
    effects: none, 0.24 m): give the sensors' spec where it is known.

    The fitted L is *effective*: whatever removes the road's short wavelengths from
    the response in the same way -- the tyre's envelope, but also fork friction --
    ends up in it, which is what the estimator needs.  Fit it on a ride other than the
    ones it will classify (``roadclass calibrate``).

    Only the spring deflection sensors of ``params`` enter the fit when it has any:
    in an IMU the gravity projection, fork friction and the engine add power at high
    frequencies that the fit then reads as "no contact filter" (on the twin's tuning
    seeds 9203-9204, all effects: IMU fit 0.000 m, deflections 0.215 m; the IMU's
    accuracy with the IMU fit 61.6 % against 79.0 % with the static 0.158 m).  An
    IMU-only fit is possible but not to be trusted in a world with those effects.

    Parameters
    ----------
    logs : mapping or sequence of mappings
        Signals as for :func:`classify_log` (``time``, ``speed`` and the sensors).
    params : ProfileParams, optional
        Estimator settings (a corrected variant; default ``"ml"`` with both
        deflections); ``contact_length`` is ignored.
    model : FullVehicleModel, optional
        The vehicle model (default: Table 2).
    grid : sequence of float
        Candidate lengths L >= 0 [m], at least three, increasing.
    cutoffs : sequence of float
        Candidate cutoffs of the deflection sensors' low-pass [Hz], 0 for none
        (default ``CUTOFF_GRID``; ``(0,)``: the contact length alone).
    tyre : bool
        Also decide ``ProfileParams.unilateral_tyre`` (default False: the linear tyre):
        the contact length's likelihood profile is computed again with the unilateral
        tyre, and the tyre whose best point is the more likely one is kept, with its
        contact length (``ContactFit.unilateral_tyre``, ``tyre_nll``).  Opt-in: the
        choice helps the twin's lift-off world but not all effects together (module
        docstring, Unilateral tyre).
    friction : sequence of float, optional
        Also fit the seal friction (``ProfileParams.friction_front``, the rear
        ``FRICTION_REAR_SHARE`` times it) on these candidate front forces [N]
        (``FRICTION_GRID`` is the usual choice; default None: the friction of
        ``params``, not fitted).  By turns (coordinate descent, at most
        ``FRICTION_ROUNDS``): the force's likelihood profile at the best contact length,
        then the length's profile at the best force, until neither moves; the force is
        refined by a parabola in log2 F through the best candidate and its neighbours
        (when they are > 0), ``ContactFit.friction_nll`` is the last force profile.  After
        the tyre's choice (``tyre``), with that tyre.
    reference : float
        Length [m] that sets the bins (above).  More bins (a shorter reference) see
        more of the filter but also more of what the linear model misses; 0.2 m was
        chosen on the twin's tuning seeds 9203-9204: the contact-patch world's fit is
        0.141 m there (the twin's mean static length 0.158 m; a 0.01 m reference gives
        0.150 m, 0.3 m gives 0.092 m), the point-contact worlds give 0.000-0.031 m.

    Returns
    -------
    ContactFit
    """
    positive("fit_contact_length: reference", reference, "m")
    cfg = params or ProfileParams(variant="ml")
    if not _VARIANT_DEFAULTS[cfg.variant]["expected"]:
        raise ValueError(f"fit_contact_length: needs a corrected variant (improved, ml, robust), got {cfg.variant!r}")
    g = np.asarray(grid, dtype=float)
    if g.ndim != 1 or g.size < 3 or not np.all(np.isfinite(g)) or g[0] < 0 or np.any(np.diff(g) <= 0):
        raise ValueError(f"fit_contact_length: grid must hold >= 3 increasing lengths >= 0 m, got {grid!r}")
    fc = np.asarray(cutoffs, dtype=float)
    if fc.ndim != 1 or fc.size < 1 or not np.all(np.isfinite(fc)) or np.any(fc < 0) or np.any(np.diff(fc) <= 0):
        raise ValueError(f"fit_contact_length: cutoffs must hold increasing frequencies >= 0 Hz, got {cutoffs!r}")
    if isinstance(logs, Mapping):
        logs = [logs]
    model = model or FullVehicleModel()
    defl = tuple(s for s in cfg.sensors if SENSOR_OUTPUTS[s].startswith("s_"))
    core = _core_for(dataclasses.replace(cfg, contact_length=0.0, sensor_cutoff_hz=0.0, bounds=False,
                                         sensors=defl or cfg.sensors, unilateral_tyre=False), model)
    cfg = core.cfg
    n = core.n
    kept_v, kept_r = [], []
    for sig in logs:
        chans = ("time", "speed") + tuple(cfg.sensors)
        missing = [c for c in chans if c not in sig]
        if missing:
            raise ValueError(f"fit_contact_length: missing channel(s) {', '.join(missing)}")
        a = np.vstack([np.asarray(sig[c], dtype=float) for c in chans])
        nb = a.shape[1] // n
        if nb == 0:
            continue
        blk = a[:, :nb * n].reshape(a.shape[0], nb, n).transpose(1, 0, 2)
        cols = core.classify(blk[:, 0, :], blk[:, 1, :], blk[:, 2:, :])
        keep = cols["class_index"] >= 0  # buffers the estimator classifies (every check passed)
        if not keep.any():
            continue
        kept_v.append(cols["mean_speed"][keep])
        kept_r.append(blk[keep, 2:, :])
    used = int(sum(v.size for v in kept_v))
    if used == 0:
        raise ValueError("fit_contact_length: no buffer the estimator would classify (too short, too slow, "
                         "or every buffer failed a check)")
    vbar, resp = np.concatenate(kept_v), np.concatenate(kept_r)
    P = core.periodogram(resp)  # the same for every core of the fit (one window, one buffer length)
    floor = core.noise_floor(P)

    def evidence(f_top: float):
        """The buffers whose mean periodogram over f_top / 2 ... f_top stands FIT_SNR
        above the sensors' noise floor on every sensor (noise flattens a roll-off: it
        reads as "no filter")."""
        top = (core.f > f_top / 2) & (core.f <= f_top)
        keep = (P[:, :, top].mean(2) / np.maximum(floor, 1e-300)[None, :] >= FIT_SNR).all(1)
        if not keep.any():
            raise ValueError(f"fit_contact_length: no buffer whose response at {f_top / 2:g}-{f_top:g} Hz is "
                             f"{FIT_SNR:g} times the sensors' noise floor (ride over rougher roads)")
        return vbar[keep], resp[keep]

    def nll(c: _Core, v: np.ndarray, r: np.ndarray, cuts: np.ndarray, lengths: np.ndarray = g) -> np.ndarray:
        out = np.zeros((lengths.size, cuts.size))
        for i0 in range(0, v.size, 512):  # in slices: bounded memory for long rides
            out += c.contact_nll(v[i0:i0 + 512], r[i0:i0 + 512], lengths, reference, cuts, c.equivalent)
        return out

    # stage 1, the cutoff (when not given): every candidate on the same bins, to f_max
    if fc.size > 1:
        prof = nll(core, *evidence(cfg.f_max_hz), fc).min(axis=0)  # profile likelihood of the cutoff
        cbest = int(np.argmin(prof))
        cut_rel = prof - prof.min()
        cut = float(fc[cbest])
        if 0 < cbest < fc.size - 1 and fc[cbest - 1] > 0:  # parabola in log2 f_c through the minimum
            cut = float(2 ** _parabola_min(np.log2(fc[cbest - 1:cbest + 2]), prof[cbest - 1:cbest + 2]))
    else:
        cut, cut_rel = float(fc[0]), np.zeros(1)
    # stage 2, the contact length on the bins the estimator uses with that cutoff (none
    # above it: there the sensor noise and the time-stamp jitter of the bus, divided by
    # the filter's small gain, outweigh the response)
    core2 = _core_for(dataclasses.replace(cfg, sensor_cutoff_hz=cut), model) if cut > 0 else core
    v_fit, r_fit = evidence(min(cut, cfg.f_max_hz) if cut > 0 else cfg.f_max_hz)
    used = int(v_fit.size)
    total = nll(core2, v_fit, r_fit, np.array([cut]))[:, 0]
    unilateral, tyre_nll = False, 0.0
    if tyre:  # stage 3, the tyre: the unilateral tyre's profile over the same bins
        core3 = _core_for(dataclasses.replace(core2.cfg, unilateral_tyre=True), model)
        total_u = nll(core3, v_fit, r_fit, np.array([cut]))[:, 0]
        tyre_nll = float(total_u.min() - total.min())
        if tyre_nll < 0:
            unilateral, total = True, total_u
    fr_front, fr_rear = core2.cfg.friction_front, core2.cfg.friction_rear
    fr_grid, fr_rel = (float(fr_front),), np.zeros(1)
    if friction is not None:  # stage 4, the seal friction, by turns with the contact length
        fg = np.asarray(friction, dtype=float)
        if fg.ndim != 1 or fg.size < 1 or not np.all(np.isfinite(fg)) or np.any(fg < 0) or np.any(np.diff(fg) <= 0):
            raise ValueError(f"fit_contact_length: friction must hold increasing forces >= 0 N, got {friction!r}")

        def core_f(F: float) -> _Core:
            return _core_for(dataclasses.replace(core2.cfg, unilateral_tyre=unilateral, friction_front=float(F),
                                                 friction_rear=float(F) * FRICTION_REAR_SHARE), model)

        cut_a = np.array([cut])
        li, fbest = int(np.argmin(total)), -1
        for _ in range(FRICTION_ROUNDS):
            # the force's profile at the current contact length, then the length's at that force
            prof = np.array([nll(core_f(F), v_fit, r_fit, cut_a, g[li:li + 1])[0, 0] for F in fg])
            if int(np.argmin(prof)) == fbest:
                break
            fbest = int(np.argmin(prof))
            total = nll(core_f(fg[fbest]), v_fit, r_fit, cut_a)[:, 0]
            if int(np.argmin(total)) == li:
                break
            li = int(np.argmin(total))
        fr_rel, fr_grid = prof - prof.min(), tuple(float(x) for x in fg)
        fr_front = float(fg[fbest])
        if 0 < fbest < fg.size - 1 and fg[fbest - 1] > 0:
            fr_front = float(2 ** _parabola_min(np.log2(fg[fbest - 1:fbest + 2]), prof[fbest - 1:fbest + 2]))
        fr_rear = fr_front * FRICTION_REAR_SHARE
    i = int(np.argmin(total))
    best = float(g[i])
    if 0 < i < g.size - 1:  # parabola through the minimum and its neighbours
        best = _parabola_min(g[i - 1:i + 2], total[i - 1:i + 2])
    rel = total - total[i]
    within = g[rel <= 1.92 * core.bin_count_factor]  # chi2(1) 95 %, correlated bins count less
    return ContactFit(best, tuple(float(v) for v in g), tuple(float(v) for v in rel),
                      (float(within.min()), float(within.max())), used, bool(i == g.size - 1),
                      cut, tuple(float(v) for v in fc), tuple(float(v) for v in cut_rel), unilateral, tyre_nll,
                      float(fr_front), float(fr_rear), fr_grid, tuple(float(v) for v in fr_rel))

def sensor_filter_h2(f: np.ndarray, cutoff_hz: float) -> np.ndarray:
    """|H_s(f)|² of a sensor's anti-alias low-pass (``ProfileParams.sensor_cutoff_hz``):
    a 2nd-order Butterworth magnitude 1 / (1 + (f / f_c)^4); ones for f_c = 0 (none)."""
    f = np.asarray(f, dtype=float)
    if cutoff_hz <= 0:
        return np.ones_like(f)
    return 1.0 / (1.0 + (f / cutoff_hz) ** 4)


def static_wheel_loads(vehicle: VehicleParams) -> tuple[float, float]:
    """Static tyre loads (W_front, W_rear) [N]: the sprung mass's share of the weight
    on each axle, m_s g b / p and m_s g (p - b) / p, plus the unsprung mass's own."""
    return ((vehicle.m_s * vehicle.b / vehicle.p + vehicle.m_ft) * G_N,
            (vehicle.m_s * (vehicle.p - vehicle.b) / vehicle.p + vehicle.m_rr) * G_N)


def tyre_contact_length(vehicle: VehicleParams, radius_front: float = 0.325, radius_rear: float = 0.318) -> float:
    """Static tyre contact length L [m] for ``ProfileParams.contact_length``: the mean of
    the front and rear chords L = 2 sqrt(2 R d - d²) of a rigid circle of radius R
    pressed d = W / k_T into a flat road by the static wheel load W
    (``models.twin.params.TyreParams.contact_length``; the fixed-footprint model).

    Parameters
    ----------
    vehicle : VehicleParams
        The nominal vehicle (static wheel loads from m_s, b, p and the unsprung masses;
        k_T).
    radius_front, radius_rear : float
        Unloaded tyre radii R [m] (defaults: the R1200GS's 120/70 R19 and 170/60 R17,
        from the ISO tyre size designation).

    Returns
    -------
    float
        L [m] (0.158 m for the paper's Table 2 vehicle).
    """
    w_f, w_r = static_wheel_loads(vehicle)
    return 0.5 * (TyreParams.contact_length(radius_front, w_f, vehicle.k_T)
                  + TyreParams.contact_length(radius_rear, w_r, vehicle.k_T))


#: ``ProfileParams.limit_share`` of :func:`hold_options` (see there).
HOLD_LIMIT_SHARE: float = 0.1


def hold_options(vehicle: VehicleParams, absolute_travel: bool | str = False, **tyre) -> dict:
    """The ``ProfileParams`` fields for a real bike (issue 9 part 3): the tyre's contact
    filter of ``vehicle`` (:func:`tyre_contact_length`, ``tyre``: its radii), every
    validity check (a limit touched by more than ``HOLD_LIMIT_SHARE`` of a buffer) and
    the spectral-line mask.  ``absolute_travel``: the deflection
    channels carry absolute travel (a potentiometer; ``"auto"``: told per buffer).  Not
    ``ProfileParams``' default, which is the paper's linear world (point contact, no
    travel limits; see the module docstring), but ``roadclass analyze``'s
    (``AnalyzeOptions.hold``)."""
    return {"contact_length": tyre_contact_length(vehicle, **tyre), "validity": VALIDITY_CHECKS,
            "absolute_travel": absolute_travel if absolute_travel == "auto" else bool(absolute_travel),
            "limit_share": HOLD_LIMIT_SHARE, "line_mask": True}


def class_distance_summary(results: Sequence[Classification]) -> dict:
    """Distance per class A-H, ``unclassified`` and ``total`` [m] of classifications."""
    if isinstance(results, ProfileResult):
        return results.class_distance()
    d = {c: 0.0 for c in iso8608.ROAD_CLASSES}
    d["unclassified"] = 0.0
    for r in results:
        d[r.road_class if r.road_class else "unclassified"] += r.distance
    d["total"] = float(sum(d.values()))
    return d


def classify_log(signals: Mapping[str, np.ndarray], params: ProfileParams | None = None,
                 model: FullVehicleModel | None = None, **overrides) -> ProfileResult:
    """Batch classification of a whole log: consecutive buffers from the first sample,
    the partial last buffer reported as ``"incomplete buffer"``.  Gives exactly the
    results of feeding the same log to :class:`ProfileEstimator` in any chunks.

    Parameters
    ----------
    signals : mapping of str to array_like
        ``time`` [s], ``speed`` [m/s] and the sensor channels (``defl_front``,
        ``defl_rear`` [m] by default).
    params, model, **overrides
        As for :class:`ProfileEstimator`.

    Returns
    -------
    ProfileResult
        Sequence of :class:`Classification`, one per buffer.
    """
    return ProfileEstimator(params, model, **overrides).update(signals).finish()
