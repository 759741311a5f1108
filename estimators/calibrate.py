"""Calibration of the estimator's vehicle from a ride (issue 9 part 3, "adapting to the
real vehicle"): the payload from the sag of the suspension travel sensors.

The road profile estimator (``estimators.profile``) inverts the linear 4-DOF model of
the paper (Sec. 5.3, Eq. 15-29; ``models.vehicle.VehicleParams``) of the *nominal* bike:
its design load, a 75 kg rider.  A passenger or luggage adds sprung mass, moves the
centre of gravity and adds pitch inertia; the springs, tuned for the design load, sag
further.  :func:`calibrate` fits that from the deflection channels of a ride log
(canonical channels, SI: ``time`` [s], ``speed`` [m/s], ``defl_front``,
``defl_rear`` [m]) and returns the vehicle the estimator should use.

Method
------
1. Buffers of ``buffer_s`` seconds; a buffer is used when every sample is finite, the
   time steps are regular, the bike moves (mean speed >= ``v_min``) and hardly
   accelerates (|dv/dt| from the buffer's speed, end to end, <= ``accel_max``; on a
   real bike braking and accelerating shift load between the ends).  At standstill the
   fork seals' Coulomb friction holds the suspension anywhere within +-F_c / k of its
   equilibrium (40 N / 17 kN/m = 2.4 mm for the paper's bike), so a moving bike is
   used: the road's vibration dithers the friction away.
2. The static travel of each end is the mean travel the buffers would have without
   vibration: the intercept of a least-squares line of the buffer mean travel against
   the buffer's RMS travel rate sigma_v, over the smoothest ``smooth_share`` of the used
   buffers (smallest sigma_v).  Vibration shifts the mean travel: a damper with more
   rebound than compression damping (2:1 on motorcycles) packs the suspension down,
   for a Gaussian travel rate by (c_reb - c_comp) sigma_v / (sqrt(2 pi) k) -- linear in
   sigma_v (7.8 mm per m/s at the paper bike's front, 16.6 mm per m/s at its rear for
   2:1; the twin's A-H ramp ride shows 9 and 17) -- while a progressive spring and the
   top-out stop push the other way on rough roads, which the smoothest share leaves
   out.  The line's slope times the median sigma_v of the share is reported as
   ``vibration_shift``; a ride over a range of roughness (several road classes or
   speeds) makes the intercept well determined, a ride on one rough road does not
   (its standard error says so).  ``extrapolate=False`` takes the median of the share
   instead (biased by the shift).
3. Spring law of each end (:class:`SpringSpec`, reduced to the wheel as the paper's
   k_ft, k_rr of Table 2): the rate rises linearly with travel x (compression from full
   extension), k(x) = k0 (1 + beta x), beta = (progression - 1) / travel, and equals the
   nominal k at the nominal static travel s (the spring is tuned for the design load:
   k0 = k / (1 + beta s)).  The load change from s to the fitted static travel x is
   dW = k0 ((x - s) + beta (x^2 - s^2) / 2) [N]; a linear spring (progression 1) gives
   dW = k (x - s).
4. Payload: a point mass m = (dW_front + dW_rear) / g_n at x_p = p dW_front / (m g_n)
   ahead of the rear axle (statics of the sprung mass on the two springs; the unsprung
   masses and the tyres carry the same load as before plus the payload's, so they do
   not enter the spring loads).  The fitted vehicle: m_s + m, the COG
   b' = (m_s b + m x_p) / (m_s + m) and the pitch inertia by the parallel-axis theorem,
   J' = J + m_s (b - b')^2 + m ((x_p - b')^2 + h^2), **assuming** the payload's own
   centre of mass lies ``payload_height`` h above the sprung COG (default 0.3 m, a
   seated passenger or a top case; the in-plane model has no COG height, and the sag
   cannot tell it) and that the payload has no inertia of its own about its centre.
   With a progressive spring the rates k_ft, k_rr become the local rates k(x) at the
   fitted static travel (the linear model linearises about the loaded equilibrium).
   A negative payload (a lighter rider than the design load) is allowed.

What is not fitted: the tyre (its static deflection is not measured), the dampers and
the unsprung masses stay nominal.

A joint fit of a damping scale (c_ft, c_rr) and a tyre stiffness scale (k_T) with the
road was tried and left out.  Method: the Whittle likelihood of the deflection
periodograms (Hann, 1 s buffers, the profile estimator's usable bins) summed over the
buffers of a ride, each buffer's G_d(n0) profiled out (its closed-form ML estimate, the
mean of P_k / E_k), on a 6 x 5 grid of the two scales.  Measured on the twin's A-H ramp
ride of tuning seed 9201: with the profile estimator's expected periodogram E_k (window
leakage included) it recovers a vehicle with damping x1.25 and k_T x0.85 in the ideal
world exactly on the grid (1.25, 0.85); with the plain |H|^2 (no leakage) the damping
scale came out 1.35-1.5.  In the all-effects world, starting from the payload fitted
here, the optimum was damping x1.0, k_T x0.95; using k_T x0.95 on tuning seeds
9202-9208 (hold options) moved the "ml" variant from 95.0 to 96.4 % with the
deflections but from 71.4 to 67.2 % with the IMU (robust: 90.6 -> 92.1 % and 90.4 ->
89.4 %), so no clear gain.  Fitted on the IMU channels (alone or with the deflections)
the optimum ran to the grid's edge (damping x2, k_T x1.05): the IMU's noise floor
(engine vibration, MEMS noise), which the linear model lacks, is then explained by
the vehicle -- no physical recovery.  The fit also needs the expected periodogram,
which is private to ``estimators.profile``.

Uncertainty: the standard error of the intercept (least squares; of the median,
1.2533 sigma / sqrt(n), without extrapolation), propagated linearly through the spring
laws.  Adjacent buffers are correlated and a sensor's calibration offset (0.5 mm on a
potentiometer is 8.5 N, 0.9 kg, at the paper's front rate) is not seen by it: treat it
as a lower bound.

Measured on the reality twin (every effect on; truth: the payload variants of
``models.twin.vehicles`` and the twin's static equilibrium): on the 400 s A-H ramp ride
of tuning seed 9201 with a passenger (75 kg at 0.30 m) 77.0 +- 0.4 kg at 0.31 m, m_s
360.0 kg (twin 358.0), b 0.616 m (0.616), J_s 71.2 kg m^2 (73.7: the assumed height),
static travel 66.1 / 96.5 mm (65.6 / 95.9); over the ramp rides of the eight tuning
seeds 9201-9208 73.0 ... 77.1 kg (standard deviation 1.4 kg, the reported standard
errors 0.4 ... 2.7 kg) at 0.30 ... 0.35 m; on 120 s rides over classes A-C at 12 m/s
the paper, sport and touring bikes with a passenger or passenger + luggage (105 kg)
give +1.8 ... +2.6 kg too much (0.5-0.8 mm too much travel: the potentiometers' 0.5
mm offset is 1.7 kg on the paper bike) and the position within 0.015 m; rider only
+1 ... +2 kg.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from roadclass.models.checks import positive_fields
from roadclass.models.constants import G_N
from roadclass.estimators.profile import FRICTION_GRID, ContactFit, ProfileParams, fit_contact_length, hold_options
from roadclass.models.vehicle import FullVehicleModel, VehicleParams

__all__ = ["SpringSpec", "CalibrationOptions", "CalibrationResult", "calibrate", "fit_contact", "catalogue_nominal",
           "load_nominal", "REQUIRED_CHANNELS"]

#: Channels :func:`calibrate` needs.
REQUIRED_CHANNELS: tuple[str, ...] = ("time", "speed", "defl_front", "defl_rear")

_ENDS = ("front", "rear")


@dataclass(frozen=True)
class SpringSpec:
    """Static characteristic of one suspension as the set-up data give it, reduced to the
    wheel (like the paper's k_ft, k_rr of Table 2).

    Attributes
    ----------
    sag : float
        Static travel with the design load (the bike with its rider) [m], from full
        extension (set-up guides: 25-33 % of the travel).
    travel : float
        Full wheel travel [m] (manufacturer's data).
    progression : float
        Rate at full compression over the rate at full extension [-]; the rate grows
        linearly with travel.  1 (default): a linear spring.
    """

    sag: float
    travel: float
    progression: float = 1.0

    def __post_init__(self):
        positive_fields(self, ("sag", "travel", "progression"), {"sag": "m", "travel": "m", "progression": "-"})
        if not self.sag < self.travel:
            raise ValueError(f"SpringSpec.sag: {self.sag!r} m must be less than the travel {self.travel!r} m")

    @property
    def beta(self) -> float:
        """Relative rate rise per metre of travel, (progression - 1) / travel [1/m]."""
        return (self.progression - 1.0) / self.travel

    def rate(self, k_nominal: float, x: float) -> float:
        """Spring rate at travel ``x`` [N/m] of a spring whose rate at the nominal sag is
        ``k_nominal`` [N/m]."""
        return k_nominal * (1.0 + self.beta * x) / (1.0 + self.beta * self.sag)

    def load_change(self, k_nominal: float, x: float) -> float:
        """Spring force at travel ``x`` minus that at the nominal sag [N]."""
        k0 = k_nominal / (1.0 + self.beta * self.sag)
        return k0 * ((x - self.sag) + 0.5 * self.beta * (x * x - self.sag * self.sag))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class CalibrationOptions:
    """Settings of :func:`calibrate`.

    Attributes
    ----------
    absolute_travel : bool
        The deflection channels carry absolute travel (compression from full extension,
        sag included, like a potentiometer; default) -- or the deflection about the
        nominal static equilibrium, extension positive (the paper, Eq. 27-28), whose
        mean is then minus the extra sag.
    buffer_s : float
        Buffer length [s] (default 1).
    fs : float
        Sample rate of the log [Hz] (default 100).
    v_min : float
        Minimum mean speed of a used buffer [m/s] (default 3, the estimator's).
    accel_max : float
        Largest |dv/dt| of a used buffer [m/s^2] (default 1.5).
    smooth_share : float
        Share of the used buffers, the smoothest, that the static travel is fitted on
        [-] (default 0.5).
    extrapolate : bool
        Static travel as the zero-vibration intercept (default) or the median of the
        smooth share (module docstring, step 2).
    min_buffers : int
        Fewest smooth buffers for a fit (default 20: with ``smooth_share`` 0.5 a ride
        of at least 40 s of usable buffers).
    payload_height : float
        Assumed height of the payload's centre of mass above the sprung COG [m], for the
        pitch inertia (default 0.3).
    contact : bool
        Also fit the tyre's effective contact length for the profile estimator
        (``estimators.profile.fit_contact_length`` with the fitted vehicle, the ``"ml"``
        variant, every validity check and the line mask, on the deflections; default
        True), with the deflection sensors' anti-alias low-pass: ``sensor_cutoff_hz``.
    sensor_cutoff_hz : float or None
        -3 dB frequency of the travel sensors' anti-alias filter as their spec states
        it [Hz] (``ProfileParams.sensor_cutoff_hz``; 0: none); the contact length is
        then fitted for it.  None (default): fitted with the contact length (on the
        twin it finds a single filter, 33.6 Hz for 30 Hz, but not beside friction and
        the contact patch: all effects, 0 Hz and 0.24 m -- give the spec if you have it).
    fit_tyre : bool
        Also choose the profile estimator's tyre model by the likelihood, the linear
        tyre or the unilateral one that cannot pull (``fit_contact_length(tyre=True)``,
        ``ProfileParams.unilateral_tyre``; default True; False: the linear tyre).
    fit_friction : bool
        Also fit the seal friction of the suspensions for the profile estimator
        (``fit_contact_length(friction=FRICTION_GRID)``, ``ProfileParams.friction_front``
        / ``friction_rear``; default True; False: none, the paper's model).  With both
        fits the twin's lift-off and all-effects worlds hold together
        (``estimators.profile``, Seal friction); a fit that finds nothing leaves the
        linear model as it was.
    """

    absolute_travel: bool = True
    buffer_s: float = 1.0
    fs: float = 100.0
    v_min: float = 3.0
    accel_max: float = 1.5
    smooth_share: float = 0.5
    extrapolate: bool = True
    min_buffers: int = 20
    payload_height: float = 0.3
    contact: bool = True
    sensor_cutoff_hz: float | None = None
    fit_tyre: bool = True
    fit_friction: bool = True

    def __post_init__(self):
        for name in ("absolute_travel", "extrapolate", "contact", "fit_tyre", "fit_friction"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"CalibrationOptions.{name}: must be true or false, got {getattr(self, name)!r}")
        if self.sensor_cutoff_hz is not None:
            positive_fields(self, ("sensor_cutoff_hz",), {"sensor_cutoff_hz": "Hz"}, allow_zero=True)
        positive_fields(self, ("buffer_s", "fs", "v_min", "accel_max", "smooth_share"),
                        {"buffer_s": "s", "fs": "Hz", "v_min": "m/s", "accel_max": "m/s^2", "smooth_share": "-"})
        if self.smooth_share > 1:
            raise ValueError(f"CalibrationOptions.smooth_share: must be <= 1, got {self.smooth_share!r}")
        if isinstance(self.min_buffers, bool) or not isinstance(self.min_buffers, int) or self.min_buffers < 3:
            raise ValueError(f"CalibrationOptions.min_buffers: must be an int >= 3, got {self.min_buffers!r}")
        n = self.buffer_s * self.fs
        if abs(n - round(n)) > 1e-9 or round(n) < 8:
            raise ValueError(f"CalibrationOptions.buffer_s: buffer_s * fs must be a whole number >= 8 of samples, "
                             f"got {self.buffer_s!r} s at {self.fs!r} Hz")
        h = self.payload_height
        if isinstance(h, bool) or not isinstance(h, (int, float)) or not math.isfinite(h) or abs(h) > 2:
            raise ValueError(f"CalibrationOptions.payload_height: must be finite, |h| <= 2 [m], got {h!r}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class CalibrationResult:
    """What :func:`calibrate` fitted.

    Attributes
    ----------
    vehicle : VehicleParams
        The fitted vehicle (nominal with the payload: m_s, b, J_s and, with progressive
        springs, k_ft, k_rr).
    nominal : VehicleParams
        The nominal vehicle it started from.
    springs : dict
        ``front`` / ``rear`` -> :class:`SpringSpec` used.
    static_travel, static_travel_se : dict
        Fitted static travel per end and its standard error [m].
    vibration_shift : dict
        Slope of the mean travel over the RMS travel rate times the share's median RMS
        travel rate [m] (> 0: the travel grows with vibration, e.g. damper packing).
    load_change, load_change_se : dict
        Static spring load minus the nominal per end [N].
    payload_mass, payload_mass_se : float
        Added sprung mass [kg] (negative: lighter than the design load).
    payload_x_from_rear, payload_x_se : float
        Its position ahead of the rear axle [m] (NaN for a payload of 0).
    n_buffers, n_used, n_smooth : int
        Buffers in the log, used (moving, steady, finite), in the smooth share.
    duration_s : float
        Length of the log [s].
    options : CalibrationOptions
    contact : ContactFit or None
        The fitted effective tyre contact length (``options.contact``; None when off or
        when no buffer of the ride passes the estimator's checks).
    """

    vehicle: VehicleParams
    nominal: VehicleParams
    springs: dict
    static_travel: dict
    static_travel_se: dict
    vibration_shift: dict
    load_change: dict
    load_change_se: dict
    payload_mass: float
    payload_mass_se: float
    payload_x_from_rear: float
    payload_x_se: float
    n_buffers: int
    n_used: int
    n_smooth: int
    duration_s: float
    options: CalibrationOptions = field(default_factory=CalibrationOptions)
    contact: ContactFit | None = None

    def to_dict(self) -> dict:
        def num(v):
            return None if not math.isfinite(v) else float(v)
        return {"vehicle": self.vehicle.to_dict(), "nominal": self.nominal.to_dict(),
                "springs": {e: s.to_dict() for e, s in self.springs.items()},
                "static_travel_m": {e: num(v) for e, v in self.static_travel.items()},
                "static_travel_se_m": {e: num(v) for e, v in self.static_travel_se.items()},
                "vibration_shift_m": {e: num(v) for e, v in self.vibration_shift.items()},
                "load_change_n": {e: num(v) for e, v in self.load_change.items()},
                "load_change_se_n": {e: num(v) for e, v in self.load_change_se.items()},
                "payload_mass_kg": num(self.payload_mass), "payload_mass_se_kg": num(self.payload_mass_se),
                "payload_x_from_rear_m": num(self.payload_x_from_rear), "payload_x_se_m": num(self.payload_x_se),
                "n_buffers": self.n_buffers, "n_used": self.n_used, "n_smooth": self.n_smooth,
                "duration_s": self.duration_s, "options": self.options.to_dict(),
                "contact": None if self.contact is None else self.contact.to_dict()}

    def summary(self) -> str:
        """A few lines for the terminal."""
        v, n = self.vehicle, self.nominal
        st, se = self.static_travel, self.static_travel_se
        x = "" if not math.isfinite(self.payload_x_from_rear) else \
            f" at {self.payload_x_from_rear:.2f} +- {self.payload_x_se:.2f} m ahead of the rear axle"
        return "\n".join([
            f"static travel front {1e3 * st['front']:.1f} +- {1e3 * se['front']:.1f} mm (nominal "
            f"{1e3 * self.springs['front'].sag:.1f}), rear {1e3 * st['rear']:.1f} +- {1e3 * se['rear']:.1f} mm "
            f"(nominal {1e3 * self.springs['rear'].sag:.1f}); {self.n_smooth} smoothest of {self.n_used} used "
            f"buffers ({self.n_buffers} in {self.duration_s:.0f} s)",
            f"payload {self.payload_mass:+.1f} +- {self.payload_mass_se:.1f} kg{x}",
            f"m_s {n.m_s:g} -> {v.m_s:.1f} kg, b {n.b:g} -> {v.b:.3f} m, J_s {n.J_s:g} -> {v.J_s:.1f} kg m^2 "
            f"(payload {self.options.payload_height:g} m above the COG, assumed), k_ft {n.k_ft:g} -> {v.k_ft:.0f}, "
            f"k_rr {n.k_rr:g} -> {v.k_rr:.0f} N/m"]
            + ([] if self.contact is None else [
                f"tyre contact length (effective, for the profile estimator) {1e3 * self.contact.contact_length:.0f} mm "
                f"(95 % {1e3 * self.contact.interval[0]:.0f}-{1e3 * self.contact.interval[1]:.0f} mm, "
                f"{self.contact.n_buffers} buffers" + (", at the grid's edge" if self.contact.at_edge else "") + "); "
                + ("travel sensors' low-pass: none" if self.contact.sensor_cutoff_hz <= 0 else
                   f"travel sensors' low-pass {self.contact.sensor_cutoff_hz:.1f} Hz")
                + (" (given)" if self.options.sensor_cutoff_hz is not None else " (fitted)")
                + "; tyre: " + ("unilateral (cannot pull)" if self.contact.unilateral_tyre else "linear (the paper's)")
                + (f", fitted (NLL unilateral - linear {self.contact.tyre_nll:+.0f})" if self.options.fit_tyre
                   else "")
                + "; seal friction: " + (f"{self.contact.friction_front:.0f} N front, {self.contact.friction_rear:.0f} N "
                                         f"rear" if self.contact.friction_front > 0 else "none")
                + (" (fitted)" if self.options.fit_friction else "")]))

    def to_toml(self) -> str:
        """The fitted vehicle as TOML: a ``[vehicle]`` table (``VehicleParams.from_toml``
        reads it), the springs of the fitted vehicle (``[springs.front]``,
        ``[springs.rear]``: the fitted static travel as the sag, where the rate is the
        fitted k -- what :func:`load_nominal` needs to calibrate from this file again)
        the profile estimator's fitted settings (``[estimator]``: ``contact_length``
        [m], ``sensor_cutoff_hz`` [Hz], ``unilateral_tyre``, ``friction_front`` and
        ``friction_rear`` [N], which ``roadclass
        analyze --vehicle`` reads) and the fit's diagnostics
        (``[calibration]``, informative)."""
        lines = ["# Vehicle fitted by roadclass calibrate (estimators.calibrate): the nominal vehicle",
                 "# with the payload from the sag of the travel sensors.  SI units.", "[vehicle]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in self.vehicle.to_dict().items()]
        for e in _ENDS:
            # the springs of the fitted vehicle: its static travel is the sag, where the rate is k_ft / k_rr
            spec = dataclasses.replace(self.springs[e], sag=self.static_travel[e]).to_dict()
            lines += ["", f"[springs.{e}]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in spec.items()]
        if self.contact is not None:
            lines += ["", "[estimator]", f"contact_length = {_toml_value(self.contact.contact_length)}",
                      f"sensor_cutoff_hz = {_toml_value(self.contact.sensor_cutoff_hz)}",
                      f"unilateral_tyre = {'true' if self.contact.unilateral_tyre else 'false'}",
                      f"friction_front = {_toml_value(self.contact.friction_front)}",
                      f"friction_rear = {_toml_value(self.contact.friction_rear)}"]
        lines += ["", "[calibration]"]
        d = self.to_dict()
        for k in ("payload_mass_kg", "payload_mass_se_kg", "payload_x_from_rear_m", "payload_x_se_m",
                  "n_buffers", "n_used", "n_smooth", "duration_s"):
            if d[k] is not None:
                lines.append(f"{k} = {_toml_value(d[k])}")
        for k in ("static_travel_m", "static_travel_se_m", "vibration_shift_m", "load_change_n"):
            lines.append(f"{k} = {{ " + ", ".join(f"{e} = {_toml_value(v)}" for e, v in d[k].items()
                                                  if v is not None) + " }")
        lines.append("nominal = { " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in d["nominal"].items()) + " }")
        lines.append(f"payload_height_assumed_m = {_toml_value(self.options.payload_height)}")
        lines.append(f"absolute_travel = {_toml_value(self.options.absolute_travel)}")
        return "\n".join(lines) + "\n"

    def write_toml(self, path) -> Path:
        """Write :meth:`to_toml` to ``path`` and check that ``VehicleParams.from_toml``
        reads back the fitted vehicle; returns the path."""
        p = Path(path)
        p.write_text(self.to_toml(), encoding="utf-8")
        back = VehicleParams.from_toml(p)
        if back != self.vehicle:  # pragma: no cover - repr round-trips floats exactly
            raise ValueError(f"{p}: the written vehicle does not read back as written")
        return p


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    return json.dumps(str(v))


def catalogue_nominal(name: str) -> tuple[VehicleParams, dict]:
    """The nominal vehicle and springs of a catalogue bike (``models.twin.vehicles``):
    its design ``VehicleParams`` and, per end, the set-up sag (``sag_fraction`` x
    ``travel``), travel and progression of its suspension data -- what an owner of
    that bike knows from the manual.

    Parameters
    ----------
    name : str
        ``"paper"``, ``"sport"`` or ``"touring"`` (``models.twin.vehicles.VEHICLES``).

    Returns
    -------
    (VehicleParams, dict)
        The vehicle and ``{"front": SpringSpec, "rear": SpringSpec}``.
    """
    from roadclass.models.twin.vehicles import VEHICLES

    if name not in VEHICLES:
        raise ValueError(f"vehicle: unknown {name!r}; built-in: {', '.join(VEHICLES)} (or a vehicle TOML file)")
    v, tp = VEHICLES[name]
    springs = {e: SpringSpec(sag=s.sag_fraction * s.travel, travel=s.travel, progression=s.progression)
               for e, s in (("front", tp.front), ("rear", tp.rear))}
    return v, springs


def _pair(name: str, values, unit: str, factor: float = 1.0):
    if values is None:
        return None
    vals = list(values)
    if len(vals) != 2:
        raise ValueError(f"{name}: need two values (front, rear) [{unit}], got {vals!r}")
    return tuple(float(v) * factor for v in vals)


def load_nominal(vehicle: str = "paper", sag=None, travel=None, progression=None) -> tuple[VehicleParams, dict]:
    """The nominal vehicle and springs to calibrate from.

    Parameters
    ----------
    vehicle : str
        A built-in bike (:func:`catalogue_nominal`) or a vehicle TOML file
        (``VehicleParams.from_toml``: a ``[vehicle]`` table or top-level keys; with a
        ``[vehicle]`` table it may hold ``[springs.front]`` / ``[springs.rear]`` with
        the :class:`SpringSpec` fields, as :meth:`CalibrationResult.to_toml` writes).
    sag, travel : (float, float), optional
        Nominal static travel with the design load and full travel, front and rear [m];
        override the file's or the catalogue's springs (needed for a file without
        springs).
    progression : (float, float), optional
        Spring progression front, rear [-] (default: the file's / catalogue's, else 1).

    Returns
    -------
    (VehicleParams, dict)
        As :func:`catalogue_nominal`.

    Raises
    ------
    FileNotFoundError, ValueError
        One line naming the file or the missing values.
    """
    import tomllib

    sag, travel = _pair("sag", sag, "m"), _pair("travel", travel, "m")
    progression = _pair("progression", progression, "-")
    from roadclass.models.twin.vehicles import VEHICLES

    specs: dict = {}
    if vehicle in VEHICLES:
        nominal, specs = catalogue_nominal(vehicle)
        specs = {e: s.to_dict() for e, s in specs.items()}
    else:
        p = Path(vehicle)
        if not p.is_file():
            raise FileNotFoundError(f"vehicle: {vehicle!r} is neither a built-in bike ({', '.join(VEHICLES)}) nor a "
                                    "file")
        try:
            nominal = VehicleParams.from_toml(p)
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except (ValueError, TypeError) as exc:  # tomllib.TOMLDecodeError is a ValueError
            raise ValueError(f"vehicle {p}: {' '.join(str(exc).split())}") from None
        table = data.get("springs", {}) if "vehicle" in data else {}
        if not isinstance(table, dict) or set(table) - set(_ENDS):
            raise ValueError(f"vehicle {p}: [springs] must hold tables front and rear")
        for e in _ENDS:
            t = table.get(e, {})
            bad = sorted(set(t) - {"sag", "travel", "progression"}) if isinstance(t, dict) else ["(not a table)"]
            if bad:
                raise ValueError(f"vehicle {p}: [springs.{e}]: unknown key(s) {', '.join(bad)}; valid: progression, "
                                 "sag, travel")
            specs[e] = dict(t)
    for i, e in enumerate(_ENDS):
        for key, val in (("sag", sag), ("travel", travel), ("progression", progression)):
            if val is not None:
                specs[e][key] = val[i]
        missing = [k for k in ("sag", "travel") if k not in specs[e]]
        if missing:
            raise ValueError(f"vehicle {vehicle}: the {e} spring's {' and '.join(missing)} are not known; give them "
                             "(--sag FRONT REAR, --travel FRONT REAR in mm) or a [springs.front/rear] table")
    try:
        springs = {e: SpringSpec(**specs[e]) for e in _ENDS}
    except (ValueError, TypeError) as exc:
        raise ValueError(f"vehicle {vehicle}: {exc}") from None
    return nominal, springs


def _buffers(signals: Mapping, opts: CalibrationOptions, sags: tuple):
    """Per buffer: mean travel per end (B, 2), RMS travel rate (B, 2), used mask (B,);
    ``sags``: nominal static travel per end [m] (for deflections about the nominal
    equilibrium)."""
    missing = [c for c in REQUIRED_CHANNELS if c not in signals]
    if missing:
        have = ", ".join(sorted(signals)) or "none"
        raise ValueError(f"calibrate: the log lacks {', '.join(missing)} (the payload is fitted from the sag of the "
                         f"front and rear travel sensors with the speed); it has: {have}")
    arrs = {c: np.asarray(signals[c], dtype=float) for c in REQUIRED_CHANNELS}
    sizes = {a.shape for a in arrs.values()}
    if len(sizes) != 1 or arrs["time"].ndim != 1:
        raise ValueError("calibrate: channels must be 1-D arrays of equal length; got "
                         + ", ".join(f"{c}={a.shape}" for c, a in arrs.items()))
    n = int(round(opts.buffer_s * opts.fs))
    B = arrs["time"].size // n
    if B == 0:
        return np.empty((0, 2)), np.empty((0, 2)), np.zeros(0, bool)
    blk = {c: a[:B * n].reshape(B, n) for c, a in arrs.items()}
    t, v = blk["time"], blk["speed"]
    x = np.stack([blk["defl_front"], blk["defl_rear"]], axis=1)  # (B, 2, n)
    if not opts.absolute_travel:
        x = np.asarray(sags, dtype=float)[None, :, None] - x  # extension about the nominal equilibrium -> travel
    with np.errstate(invalid="ignore"):
        finite = np.isfinite(t).all(1) & np.isfinite(v).all(1) & np.isfinite(x).all((1, 2))
        dt = np.diff(t, axis=1)
        regular = (dt > 0).all(1) & (dt < 1.5 / opts.fs).all(1)
        vbar = v.mean(1)
        accel = np.abs(v[:, -1] - v[:, 0]) / np.maximum(t[:, -1] - t[:, 0], 1e-9)
        used = finite & regular & (vbar >= opts.v_min) & (accel <= opts.accel_max)
    mean = np.where(used[:, None], np.nanmean(np.where(np.isfinite(x), x, np.nan), axis=2), np.nan)
    rate = np.where(used[:, None], np.sqrt(np.nanmean((np.diff(x, axis=2) * opts.fs) ** 2, axis=2)), np.nan)
    return mean, rate, used


def fit_contact(logs, vehicle: VehicleParams, *, absolute_travel: bool, buffer_s: float = 1.0,
                fs: float = 100.0, sensor_cutoff_hz: float | None = None, tyre: bool = False,
                friction: bool = False) -> ContactFit | None:
    """The tyre's effective contact length and the deflection sensors' low-pass for the
    profile estimator of ``vehicle``
    (``estimators.profile.fit_contact_length`` on the spring deflections with the
    ``"ml"`` variant, every validity check and the line mask, as ``roadclass analyze``
    runs it), with the tyre model when ``tyre`` and the seal friction when ``friction``
    (on ``FRICTION_GRID``); None when no buffer of ``logs`` (one signal mapping or
    several) passes the checks."""
    hold = {**hold_options(vehicle, absolute_travel=absolute_travel), "contact_length": 0.0}
    cfg = ProfileParams(buffer_s=buffer_s, fs=fs, variant="ml", sensors=("defl_front", "defl_rear"), **hold)
    try:
        return fit_contact_length(logs, cfg, FullVehicleModel(vehicle), tyre=tyre,
                                  friction=FRICTION_GRID if friction else None,
                                  **({} if sensor_cutoff_hz is None else {"cutoffs": (float(sensor_cutoff_hz),)}))
    except ValueError:  # no buffer passes the estimator's checks: no contact length to fit
        return None


def calibrate(signals: Mapping[str, np.ndarray], nominal: VehicleParams | None = None, springs: dict | None = None,
              options: CalibrationOptions | None = None, **overrides) -> CalibrationResult:
    """Fit the payload of a ride from the sag of its travel sensors (module docstring).

    Parameters
    ----------
    signals : mapping of str to array_like
        ``time`` [s], ``speed`` [m/s], ``defl_front``, ``defl_rear`` [m] on one uniform
        time base at ``options.fs`` (as ``scenarios.sources.read_log`` gives them).
    nominal : VehicleParams, optional
        The nominal vehicle with its design load (default: the paper's Table 2).
    springs : dict, optional
        ``{"front": SpringSpec, "rear": SpringSpec}`` of the nominal vehicle (default:
        those of the paper's bike, :func:`catalogue_nominal` ``("paper")``).
    options : CalibrationOptions, optional
        Settings; keyword arguments override its fields (unknown ones raise TypeError).

    Returns
    -------
    CalibrationResult

    Raises
    ------
    ValueError
        One line: missing channels, too few usable buffers (too short, standing,
        gaps), a fitted vehicle outside the plausible ranges of ``VehicleParams``.
    """
    opts = options or CalibrationOptions()
    if overrides:
        names = {f.name for f in dataclasses.fields(CalibrationOptions)}
        bad = sorted(set(overrides) - names)
        if bad:
            raise TypeError(f"calibrate: unexpected keyword argument(s) {', '.join(bad)}")
        opts = dataclasses.replace(opts, **overrides)
    if nominal is None or springs is None:
        cat_v, cat_s = catalogue_nominal("paper")
        nominal = cat_v if nominal is None else nominal
        springs = cat_s if springs is None else springs
    if not isinstance(nominal, VehicleParams):
        raise TypeError("nominal: expected a VehicleParams instance")
    if set(springs) != set(_ENDS) or not all(isinstance(s, SpringSpec) for s in springs.values()):
        raise TypeError("springs: expected {'front': SpringSpec, 'rear': SpringSpec}")
    mean, rate, used = _buffers(signals, opts, (springs["front"].sag, springs["rear"].sag))
    t = np.asarray(signals["time"], dtype=float)
    duration = float(t[-1] - t[0]) if t.size > 1 and np.isfinite(t[[0, -1]]).all() else 0.0
    n_used = int(used.sum())
    n_smooth = int(math.floor(opts.smooth_share * n_used))
    if n_smooth < opts.min_buffers:
        need = math.ceil(opts.min_buffers / opts.smooth_share) * opts.buffer_s
        raise ValueError(f"calibrate: only {n_used} of {used.size} buffers of {opts.buffer_s:g} s are usable (moving at "
                         f">= {opts.v_min:g} m/s, |dv/dt| <= {opts.accel_max:g} m/s^2, finite, no gaps); need "
                         f"{need:.0f} s of such riding")
    k_nom = {"front": nominal.k_ft, "rear": nominal.k_rr}
    st, st_se, shift, dW, dW_se, rates = {}, {}, {}, {}, {}, {}
    for i, e in enumerate(_ENDS):
        m, r = mean[used, i], rate[used, i]
        sel = np.argsort(r, kind="stable")[:n_smooth]
        sm, sr = m[sel], r[sel]
        A = np.column_stack([np.ones(sm.size), sr - np.median(sr)])
        coef, *_ = np.linalg.lstsq(A, sm, rcond=None)
        resid = sm - A @ coef
        cov = np.linalg.pinv(A.T @ A) * float(resid @ resid) / max(sm.size - 2, 1)
        shift[e] = float(coef[1] * np.median(sr))
        if opts.extrapolate:  # intercept at sigma_v = 0
            x = float(coef[0] - coef[1] * np.median(sr))
            se = float(math.sqrt(max(cov[0, 0] + cov[1, 1] * np.median(sr) ** 2
                                     - 2 * cov[0, 1] * np.median(sr), 0.0)))
        else:
            x = float(np.median(sm))
            se = float(1.2533 * np.std(sm, ddof=1) / math.sqrt(sm.size))
        spec = springs[e]
        st[e], st_se[e] = x, se
        dW[e] = spec.load_change(k_nom[e], x)
        rates[e] = spec.rate(k_nom[e], x)
        dW_se[e] = rates[e] * se
    total = dW["front"] + dW["rear"]
    mass = total / G_N
    mass_se = math.hypot(dW_se["front"], dW_se["rear"]) / G_N
    p = nominal.p
    if abs(total) > 1e-9 * nominal.m_s * G_N:
        xp = p * dW["front"] / total
        # d xp = p (dWr dWf' - dWf dWr') / total^2
        xp_se = p * math.hypot(dW["rear"] * dW_se["front"], dW["front"] * dW_se["rear"]) / total ** 2
    else:
        xp, xp_se = float("nan"), float("nan")
    ms = nominal.m_s + mass
    if not ms > 0:
        raise ValueError(f"calibrate: the fitted payload {mass:.1f} kg leaves no sprung mass (nominal {nominal.m_s:g} kg); "
                         "check the sensors' zero, the travel mode (absolute or deflection) and the nominal sag")
    if math.isfinite(xp):
        b = (nominal.m_s * nominal.b + mass * xp) / ms
        h = opts.payload_height
        J = nominal.J_s + nominal.m_s * (nominal.b - b) ** 2 + mass * ((xp - b) ** 2 + h * h)
    else:
        b, J = nominal.b, nominal.J_s
    d = nominal.to_dict()
    d.update(m_s=ms, b=b, J_s=J, k_ft=rates["front"], k_rr=rates["rear"])
    try:
        vehicle = VehicleParams(**d)
    except ValueError as exc:
        raise ValueError(f"calibrate: the fitted vehicle is implausible (payload {mass:+.1f} kg at "
                         f"{xp:.2f} m ahead of the rear axle): {exc}") from None
    contact = (fit_contact(signals, vehicle, absolute_travel=opts.absolute_travel, buffer_s=opts.buffer_s, fs=opts.fs,
                           sensor_cutoff_hz=opts.sensor_cutoff_hz, tyre=opts.fit_tyre,
                           friction=opts.fit_friction) if opts.contact else None)
    return CalibrationResult(vehicle=vehicle, nominal=nominal, springs=dict(springs), static_travel=st,
                             static_travel_se=st_se, vibration_shift=shift, load_change=dW, load_change_se=dW_se,
                             payload_mass=mass, payload_mass_se=mass_se, payload_x_from_rear=xp, payload_x_se=xp_se,
                             n_buffers=int(used.size), n_used=n_used, n_smooth=n_smooth, duration_s=duration,
                             options=opts, contact=contact)
