"""Accuracy targets of the validation -- the one place they live.

Read by the scenario runners (:mod:`.curve_runner` scores its targets with them unless a
scenario file overrides one in its ``[targets]`` table), by the tests
(tests/scenarios/validation/) and by the report (:mod:`.report_runner`).  They are *our*
thresholds; the paper's printed values are in :mod:`.paper`.

Profile thresholds sit below held-out measurements (seeds 11-20, 10 seeds) with binomial
headroom: 3 seeds give 2400 buffers, so at p = 99.66 % the standard deviation of the
accuracy is 0.12 %.

=====================================  =======================  =========
variant, buffer                        measured on seeds 11-20  threshold
=====================================  =======================  =========
ml, 1 s                                99.66 %                  99.0 %
ml, 0.5 s                              98.27 %                  96.5 %
ml, 2 s                                99.98 %                  99.5 %
improved, 1 s                          95.16 %                  93.0 %
paper, 1 s                             91.69 %                  89.0 %
robust, 1 s                            99.49 %                  98.5 %
ml, 1 s, shaping-filter roads          99.58 %                  99.0 %
=====================================  =======================  =========
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["ProfileTarget", "PROFILE_ACCURACY", "SHAPING_FILTER_ML_ACCURACY", "DISTANCE_REL", "DISTANCE_ABS_M",
           "CURVES", "CURVES_NOISY", "HILLS", "HILLS_NOISE_CLOSED_FORM_REL", "HILLS_RAW_FACTOR", "PSD_FIT_GD_REL",
           "PSD_FIT_W_ABS", "IRI_PAPER_REL", "IRI_RATIO_REL", "SPRING_TRAVEL_M", "REALISTIC", "REALISTIC_IMU",
           "as_dict"]


@dataclass(frozen=True)
class ProfileTarget:
    """Accuracy target of one profile-estimator variant and buffer length.

    Attributes
    ----------
    variant : str
        Estimator variant (``estimators.profile``).
    buffer_s : float
        Buffer length [s].
    min_accuracy : float
        Pooled accuracy over the validation seeds must be at least this [-].
    max_class_error : int
        Largest |predicted - true| class distance allowed [classes].
    """

    variant: str
    buffer_s: float
    min_accuracy: float
    max_class_error: int


#: Road profile estimator on ``paper_a_to_h`` (three validation seeds pooled).
PROFILE_ACCURACY: tuple = (
    ProfileTarget("ml", 1.0, 0.990, 1),
    ProfileTarget("ml", 0.5, 0.965, 2),
    ProfileTarget("ml", 2.0, 0.995, 1),
    ProfileTarget("improved", 1.0, 0.930, 2),
    ProfileTarget("paper", 1.0, 0.890, 2),
    ProfileTarget("robust", 1.0, 0.985, 2),
)

#: 'ml', 1 s buffers, on ``shaping_filter_a_to_h`` (roads the estimator was not developed on) [-].
SHAPING_FILTER_ML_ACCURACY: float = 0.990

#: Distance per class, 'ml', 1 s: |estimated - true| <= DISTANCE_ABS_M + DISTANCE_REL * true.
DISTANCE_REL: float = 0.05
DISTANCE_ABS_M: float = 20.0

#: Curve estimator on ``curvy_road`` (keys of a scenario's ``[targets]`` table): every
#: curve of the route found (``detected``, default: all of them), none false; noise-free
#: accuracy of radius, angle and curviness per curve and of the road curviness per 1 km
#: segment [-].
CURVES: dict = {
    "false_detections": 0,
    "radius_rel": 0.10,
    "angle_rel": 0.10,
    "curviness_rel": 0.05,
    "segment_curviness_rel": 0.05,
}

#: Curve estimator with 0.5° roll noise and 1° roll bias: limits of the noisy runs [-]
#: (about 5.5 % of the error is the bias, which changes tan|phi| by 1° / (sin phi cos phi)
#: relative at 20° of roll).
CURVES_NOISY: dict = {
    "max |r_bar_c / R_min - 1|": 0.20,
    "max |gamma_bar / gamma - 1|": 0.13,
    "max |c / int kappa dx - 1|": 0.13,
    "max |C / C_true - 1| per km": 0.08,
}

#: Hilliness on ``mountain_road`` (keys of a scenario's ``[targets]`` table): total gains
#: |h / h_true - 1| [-] and per 1 km |H - H_true| <= rel |H_true| + abs [-, m], with the
#: true slope and with the Kalman-filter slope.
HILLS: dict = {
    "true_slope_rel": 0.01,
    "true_segment_rel": 0.01,
    "true_segment_abs": 0.2,
    "kalman_rel": 0.03,
    "kalman_segment_rel": 0.03,
    "kalman_segment_abs": 1.5,
}

#: Slope-noise study: h_p inflation within this fraction of its closed form [-].
HILLS_NOISE_CLOSED_FORM_REL: float = 0.25
#: The raw slope arcsin((a_x - dv/dt) / g) inflates h_p by more than this factor [-].
HILLS_RAW_FACTOR: float = 2.0

#: Class-C straight-line PSD fit (the paper, Fig. 3): G_d(n0) within this fraction of
#: the ISO value [-], waviness w within this of 2 [-].
PSD_FIT_GD_REL: float = 0.20
PSD_FIT_W_ABS: float = 0.1

#: Table 1: IRI of generated roads in the paper's amplitude convention within this
#: fraction of the printed value [-]; ISO / paper convention within this of sqrt(2) [-].
IRI_PAPER_REL: float = 0.05
IRI_RATIO_REL: float = 0.01

#: Usable spring travel of a real motorcycle suspension [m] (about 120-150 mm; not from
#: the paper): the linear model has no travel limit, so simulated deflections beyond it
#: are outside the physics of a real vehicle (bump stops, tyre lift-off).
SPRING_TRAVEL_M: tuple = (0.120, 0.150)


#: The reality twin (``realistic`` scenario family, 1 s buffers, held-out seeds): issue 9's
#: targets for the best variant on the spring deflections -- all effects together at
#: least ``all_accuracy`` of the classified buffers right with at least ``all_classified``
#: of the distance classified and no error of 2+ classes; every effect alone at least
#: ``each_accuracy``; the ideal world (every effect off) at least ``ideal_accuracy``.
REALISTIC: dict = {"all_accuracy": 0.97, "all_classified": 0.90, "all_errors_2plus": 0,
                   "each_accuracy": 0.98, "ideal_accuracy": 0.995}

#: Our targets for the IMU sensor set (body vertical acceleration, pitch rate) in the
#: same table: lower than the deflections', because an IMU also sees what is not the
#: road through the suspension -- the engine's firing vibration, gravity projected by
#: pitch, fork friction -- and its bump-stop impacts (no lower bounds from an IMU).
REALISTIC_IMU: dict = {"all_accuracy": 0.90, "all_classified": 0.85, "all_errors_2plus": 0,
                       "each_accuracy": 0.95, "ideal_accuracy": 0.99}


def as_dict() -> dict:
    """The targets as one plain dict (the report's ``data["thresholds"]``)."""
    return {
        "profile.accuracy": [asdict(t) for t in PROFILE_ACCURACY],
        "profile.shaping_filter_ml_accuracy": SHAPING_FILTER_ML_ACCURACY,
        "profile.distance_rel": DISTANCE_REL, "profile.distance_abs_m": DISTANCE_ABS_M,
        "curves": dict(CURVES), "curves.noisy_limits": dict(CURVES_NOISY),
        "hills": dict(HILLS), "hills.noise_closed_form_rel": HILLS_NOISE_CLOSED_FORM_REL,
        "hills.raw_factor": HILLS_RAW_FACTOR,
        "roads.psd_fit_gd_rel": PSD_FIT_GD_REL, "roads.psd_fit_w_abs": PSD_FIT_W_ABS,
        "roads.iri_paper_rel": IRI_PAPER_REL, "roads.iri_ratio_rel": IRI_RATIO_REL,
        "spring_travel_m": list(SPRING_TRAVEL_M),
        "realistic": dict(REALISTIC), "realistic.imu": dict(REALISTIC_IMU),
    }
