"""The 4-DOF in-plane full-vehicle model of a motorcycle (the paper, Sec. 5.3).

Coordinates (Eq. 16): q = (z_s, Theta, z_ft, z_rr) -- sprung-mass heave [m] at the
centre of gravity, pitch [rad] (positive nose up: the front suspension point rises by
(p - b)*Theta), front and rear unsprung-mass heave [m].  Equations of motion (Eq. 15):

    M q'' + C q' + K q = F,   F = K_u u + C_u u',   u = (z_R,front, z_R,rear)

with M, C, K of Eq. 16-18 and the tyre forces of Eq. 19: k_T z_R + c_T z_R' on each
wheel.  The rear wheel sees the front wheel's road delayed by tau = p / v (Eq. 20).

State-space form (exact, no numerical derivative of the road).  With the shifted
velocity state w = q' - M^-1 C_u u the road rate u' drops out:

    d/dt [q; w] = [[0, I], [-M^-1 K, -M^-1 C]] [q; w]
                  + [[M^-1 C_u], [M^-1 (K_u - C M^-1 C_u)]] u

which is a two-input system ``(z_R,front, z_R,rear)``.  The velocity of coordinate q_i
is w_i + (M^-1 C_u u)_i; only the wheel coordinates carry that feed-through.

Outputs, in this order (``OUTPUTS``):

=============  =====  ====================================================
``s_ft``       [m]    front spring deflection z_s + (p-b) Theta - z_ft (Eq. 27)
``s_rr``       [m]    rear spring deflection z_s - b Theta - z_rr (Eq. 28)
``acc_body``   [m/s²] vertical acceleration of the sprung mass at the COG
``pitch_rate`` [rad/s] Theta'
``z_ft``       [m]    front unsprung-mass displacement
``z_rr``       [m]    rear unsprung-mass displacement
=============  =====  ====================================================

Deflection is positive when the suspension extends (body moves up relative to the
wheel), as Eq. 27-28 are written.  Gravity and static sag are left out: the model is
linear about its static equilibrium.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from roadclass.models.checks import positive

__all__ = ["VehicleParams", "FullVehicleModel", "Mode", "OUTPUTS", "TransferStack", "PARAM_RANGES", "MODE_BANDS",
           "GYRATION_RANGE_M", "FRONT_LOAD_RANGE", "MAX_DAMPING_RATIO"]

#: Output names of the state-space model, in row order.
OUTPUTS: tuple[str, ...] = ("s_ft", "s_rr", "acc_body", "pitch_rate", "z_ft", "z_rr")

#: Units of OUTPUTS.
OUTPUT_UNITS: dict[str, str] = {
    "s_ft": "m", "s_rr": "m", "acc_body": "m/s²", "pitch_rate": "rad/s", "z_ft": "m", "z_rr": "m",
}


#: Unit of each VehicleParams field (for validation messages).
_UNITS = {"m_s": "kg", "m_ft": "kg", "m_rr": "kg", "J_s": "kg m^2", "k_ft": "N/m", "k_rr": "N/m", "c_ft": "N s/m",
          "c_rr": "N s/m", "k_T": "N/m", "c_T": "N s/m", "p": "m", "b": "m"}

#: Plausible range of each parameter of a road motorcycle with its rider, SI units:
#: ``name: (low, high, unit, what, ((factor, unit it was probably given in), ...))``.
#: The factor turns the value as given into SI (a stiffness of 17 given in N/mm is
#: 17 * 1000 N/m).  Sources and reasoning (see :class:`VehicleParams`).
PARAM_RANGES: dict[str, tuple[float, float, str, str, tuple[tuple[float, str], ...]]] = {
    "m_s": (50.0, 800.0, "kg", "sprung mass with rider", ()),
    "m_ft": (3.0, 80.0, "kg", "front unsprung mass", ()),
    "m_rr": (3.0, 80.0, "kg", "rear unsprung mass", ()),
    "J_s": (5.0, 400.0, "kg m^2", "pitch inertia of the sprung mass", ()),
    "k_ft": (2e3, 2e5, "N/m", "front suspension stiffness at the wheel", ((1e3, "N/mm"),)),
    "k_rr": (2e3, 2e5, "N/m", "rear suspension stiffness at the wheel", ((1e3, "N/mm"),)),
    "c_ft": (0.0, 2e4, "N s/m", "front suspension damping at the wheel", ((1e3, "N s/mm"),)),
    "c_rr": (0.0, 2e4, "N s/m", "rear suspension damping at the wheel", ((1e3, "N s/mm"),)),
    "k_T": (3e4, 1e6, "N/m", "tyre radial stiffness", ((1e3, "N/mm"),)),
    "c_T": (0.0, 5e3, "N s/m", "tyre damping", ((1e3, "N s/mm"),)),
    "p": (0.9, 2.2, "m", "wheelbase", ((1e-3, "mm"), (1e-2, "cm"))),
    "b": (0.15, 1.8, "m", "COG to rear axle", ((1e-3, "mm"), (1e-2, "cm"))),
}
#: The undamped natural frequencies of Table 2, for the messages.
_TABLE2_HZ = {"body bounce": "1.6 Hz", "body pitch": "2.8 Hz", "wheel hop": "12.2 and 13.5 Hz"}
#: Bands of the undamped natural frequencies [Hz]: (lowest, second, the two highest).
MODE_BANDS: dict[str, tuple[float, float]] = {
    "body bounce": (0.8, 3.0), "body pitch": (0.8, 4.5), "wheel hop": (6.0, 20.0)}
#: Radius of gyration sqrt(J_s / m_s) of the sprung mass in pitch [m].
GYRATION_RANGE_M = (0.15, 0.9)
#: Static load on the front wheel b / p [-].
FRONT_LOAD_RANGE = (0.25, 0.75)
#: Largest damping ratio of a suspension corner or a tyre, c / (2 sqrt(k m)) [-].
MAX_DAMPING_RATIO = 2.0


def _plausibility_error(name: str, v: float) -> str | None:
    lo, hi, unit, what, confusions = PARAM_RANGES[name]
    if (lo < v if lo == 0.0 else lo <= v) and v <= hi:
        return None
    hint = next((f"; is it in {u}?" for f, u in confusions if lo <= v * f <= hi), "")
    low = f"> {lo:g}" if lo == 0.0 else f"{lo:g}"
    return (f"VehicleParams.{name}: {v!r} {unit} is outside the plausible range {low}..{hi:g} {unit} "
            f"({what}){hint}")


@dataclass(frozen=True)
class VehicleParams:
    """Parameters of the 4-DOF full-vehicle model; defaults are the paper's Table 2
    (BMW R1200GS, reduced coefficients from a multi-body model).

    Attributes
    ----------
    m_s : float
        Sprung mass (frame, engine, rider, part of the suspension) [kg].
    m_ft, m_rr : float
        Front / rear unsprung mass [kg].
    J_s : float
        Pitch moment of inertia of the sprung mass about its COG [kg m²].
    k_ft, k_rr : float
        Reduced front / rear suspension stiffness [N/m].
    c_ft, c_rr : float
        Reduced front / rear suspension damping [N s/m].
    k_T : float
        Tyre radial stiffness, both wheels [N/m].
    c_T : float
        Tyre damping, both wheels [N s/m].
    p : float
        Wheelbase [m].
    b : float
        Horizontal distance of the COG from the rear-wheel axis [m]; 0 < b < p.

    Notes
    -----
    Every parameter must lie in a range that a road motorcycle with its rider can have
    (:data:`PARAM_RANGES`); the derived quantities are checked too.  The error names
    the parameter, its value, the range and the unit, and the likely unit when the
    value fits the range in another one (a stiffness of 17 is "N/mm?").

    ============  ====================  ==================================================
    parameter     range                 source / reasoning
    ============  ====================  ==================================================
    m_s           50 .. 800 kg          a 50 cc moped without rider (about 55 kg sprung)
                                        to the heaviest tourers (about 400 kg) with two
                                        riders and luggage; Table 2: 283 kg
    m_ft, m_rr    3 .. 80 kg            wheel, tyre, brake, fork lowers or swingarm share;
                                        a light wheel is 3-5 kg, a cruiser's shaft-drive
                                        rear end 40-50 kg; Table 2: 26 / 32 kg
    J_s           5 .. 400 kg m^2       and the radius of gyration sqrt(J_s / m_s) in
                                        0.15 .. 0.9 m: a uniform bar the length of the
                                        wheelbase has p / sqrt(12) = 0.43 m; Table 2:
                                        0.44 m
    k_ft, k_rr    2e3 .. 2e5 N/m        wheel rates of road motorcycles are of the order
                                        of 10-40 N/mm (1e4-4e4 N/m); Table 2: 17000 /
                                        16000 N/m.  A value in N/mm is 1000x too small.
    c_ft, c_rr    > 0 .. 2e4 N s/m      and a corner damping ratio c / (2 sqrt(k m)) <= 2
                                        (m: the sprung mass share of the corner); a
                                        damper far beyond critical damping locks the
                                        suspension.  0 is excluded (undamped is only
                                        a limit); Table 2: 500 / 1000 N s/m
    k_T           3e4 .. 1e6 N/m        radial stiffness of motorcycle tyres is of the
                                        order of 1e5-3e5 N/m; Table 2: 170000 N/m
    c_T           > 0 .. 5e3 N s/m      tyres damp little; damping ratio <= 2 as above
    p             0.9 .. 2.2 m          wheelbases of mini bikes (about 1.1 m) to long
                                        cruisers (about 1.7-1.9 m); Table 2: 1.5 m
    b             b / p in 0.25 .. 0.75  the static front load share b / p of
                                        motorcycles is 40-55 %; Table 2: 0.47
    ============  ====================  ==================================================

    Derived checks (undamped natural frequencies of the 4-DOF model, the eigenvalues of
    (K, M), Eq. 16-18): the lowest (body bounce) in 0.8 .. 3 Hz, the second (body pitch)
    in 0.8 .. 4.5 Hz, the two highest (front and rear wheel hop) in 6 .. 20 Hz.  Ride
    frequencies of road vehicles lie at 1-1.5 Hz for cars and somewhat higher for
    motorcycles, and wheel hop at about 10-15 Hz (Gillespie, *Fundamentals of Vehicle
    Dynamics*, SAE 1992, Ch. 5; Cossalter, *Motorcycle Dynamics*, 2nd ed. 2006, on the
    in-plane vibration modes); Table 2 gives 1.6, 2.8, 12.2 and 13.5 Hz.  The bands
    leave a margin of about 2x either side of the usual values (the wheel-hop band goes
    down to 6 Hz for soft tyres: k_T = 40 kN/m gives 6.7 Hz); a parameter in a wrong
    unit moves a frequency by sqrt(1000) = 32x.
    """

    m_s: float = 283.0
    m_ft: float = 26.0
    m_rr: float = 32.0
    J_s: float = 55.0
    k_ft: float = 17000.0
    k_rr: float = 16000.0
    c_ft: float = 500.0
    c_rr: float = 1000.0
    k_T: float = 170000.0
    c_T: float = 500.0
    p: float = 1.5
    b: float = 0.7

    def __post_init__(self):
        for f in dataclasses.fields(self):
            positive(f"VehicleParams.{f.name}", getattr(self, f.name), _UNITS.get(f.name))
        if not self.b < self.p:
            raise ValueError(
                f"VehicleParams.b: the COG must lie between the axles (0 < b < p = {self.p}), got {self.b!r}"
            )
        for f in dataclasses.fields(self):
            msg = _plausibility_error(f.name, float(getattr(self, f.name)))
            if msg is not None:
                raise ValueError(msg)
        self._check_derived()

    def _check_derived(self) -> None:
        """Ratios and modes in their plausible bands (see the class notes)."""
        share = self.b / self.p
        if not FRONT_LOAD_RANGE[0] <= share <= FRONT_LOAD_RANGE[1]:
            raise ValueError(
                f"VehicleParams.b: front load share b/p = {self.b:g}/{self.p:g} m = {share:.2f} is outside "
                f"{FRONT_LOAD_RANGE[0]:g}..{FRONT_LOAD_RANGE[1]:g} (the COG of a motorcycle lies near mid-wheelbase)")
        k = math.sqrt(self.J_s / self.m_s)
        if not GYRATION_RANGE_M[0] <= k <= GYRATION_RANGE_M[1]:
            raise ValueError(
                f"VehicleParams.J_s: {self.J_s!r} kg m^2 gives a radius of gyration sqrt(J_s/m_s) = {k:.3g} m with "
                f"m_s = {self.m_s:g} kg, outside {GYRATION_RANGE_M[0]:g}..{GYRATION_RANGE_M[1]:g} m")
        corners = (("c_ft", self.c_ft, self.k_ft, self.m_s * share),
                   ("c_rr", self.c_rr, self.k_rr, self.m_s * (1 - share)),
                   ("c_T", self.c_T, self.k_T, min(self.m_ft, self.m_rr)))
        for name, c, kk, m in corners:
            zeta = c / (2 * math.sqrt(kk * m))
            if zeta > MAX_DAMPING_RATIO:
                raise ValueError(
                    f"VehicleParams.{name}: {c!r} N s/m gives a damping ratio {zeta:.3g} (with {kk:g} N/m and "
                    f"{m:.4g} kg), more than {MAX_DAMPING_RATIO:g}: the suspension would be locked")
        a, b = self.p - self.b, self.b
        K = np.array([[self.k_ft + self.k_rr, self.k_ft * a - self.k_rr * b, -self.k_ft, -self.k_rr],
                      [self.k_ft * a - self.k_rr * b, self.k_ft * a ** 2 + self.k_rr * b ** 2, -self.k_ft * a,
                       self.k_rr * b],
                      [-self.k_ft, -self.k_ft * a, self.k_ft + self.k_T, 0.0],
                      [-self.k_rr, self.k_rr * b, 0.0, self.k_rr + self.k_T]])
        m_inv_sqrt = 1.0 / np.sqrt(np.array([self.m_s, self.J_s, self.m_ft, self.m_rr]))
        w2 = np.linalg.eigvalsh(K * m_inv_sqrt[:, None] * m_inv_sqrt[None, :])
        f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
        for label, values, who in (("body bounce", f[:1], "m_s, k_ft, k_rr"),
                                   ("body pitch", f[1:2], "J_s, k_ft, k_rr, p, b"),
                                   ("wheel hop", f[2:], "m_ft, m_rr, k_T, k_ft, k_rr")):
            lo, hi = MODE_BANDS[label]
            for v in values:
                if not lo <= v <= hi:
                    raise ValueError(
                        f"VehicleParams: {label} at {v:.3g} Hz is outside {lo:g}..{hi:g} Hz (Table 2: "
                        f"{_TABLE2_HZ[label]}): check {who} and their units (kg, kg m^2, N/m, m)")

    @classmethod
    def from_dict(cls, d: dict) -> "VehicleParams":
        """Build from a mapping; unknown keys raise ``ValueError`` naming them."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ValueError(f"VehicleParams: unknown key(s) {', '.join(unknown)}; valid: {', '.join(sorted(names))}")
        return cls(**d)

    @classmethod
    def from_toml(cls, path: str | Path) -> "VehicleParams":
        """Load from a TOML file: top-level keys or a ``[vehicle]`` table, SI units."""
        data = tomllib.loads(Path(path).read_text())
        return cls.from_dict(data.get("vehicle", data))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Mode:
    """One vibration mode: name, undamped natural frequency [Hz], damping ratio [-],
    damped frequency [Hz] and the share of modal kinetic energy per coordinate."""

    name: str
    natural_frequency_hz: float
    damping_ratio: float
    damped_frequency_hz: float
    energy_share: dict

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class FullVehicleModel:
    """Linear 4-DOF motorcycle of the paper (Sec. 5.3, Eq. 15-29).

    Parameters
    ----------
    params : VehicleParams, optional
        Table 2 defaults if omitted.

    Examples
    --------
    >>> m = FullVehicleModel()
    >>> H = m.frequency_response([1.0, 10.0], speed=15.0)   # (6, 2) complex
    >>> abs(H[0, 0]) > 0
    True
    """

    outputs = OUTPUTS

    def __init__(self, params: VehicleParams | None = None):
        self.params = params if params is not None else VehicleParams()
        if not isinstance(self.params, VehicleParams):
            raise TypeError("params: expected a VehicleParams instance")

    # -- Eq. 16-19 -------------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        """M of Eq. 16 [kg, kg m²]."""
        p = self.params
        return np.diag([p.m_s, p.J_s, p.m_ft, p.m_rr])

    @staticmethod
    def _coupling(kf: float, kr: float, kt: float, a: float, b: float) -> np.ndarray:
        # The same pattern builds K (Eq. 18) and C (Eq. 17); a = p - b is the lever of
        # the front suspension ahead of the COG, b that of the rear behind it.
        return np.array(
            [
                [kf + kr, kf * a - kr * b, -kf, -kr],
                [kf * a - kr * b, kf * a**2 + kr * b**2, -kf * a, kr * b],
                [-kf, -kf * a, kf + kt, 0.0],
                [-kr, kr * b, 0.0, kr + kt],
            ]
        )

    def damping_matrix(self) -> np.ndarray:
        """C of Eq. 17 [N s/m, N s, N m s]."""
        p = self.params
        return self._coupling(p.c_ft, p.c_rr, p.c_T, p.p - p.b, p.b)

    def stiffness_matrix(self) -> np.ndarray:
        """K of Eq. 18 [N/m, N, N m]."""
        p = self.params
        return self._coupling(p.k_ft, p.k_rr, p.k_T, p.p - p.b, p.b)

    def input_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(K_u, C_u), 4x2: the road enters through the tyres only (Eq. 19)."""
        p = self.params
        ku = np.zeros((4, 2))
        cu = np.zeros((4, 2))
        ku[2, 0] = ku[3, 1] = p.k_T
        cu[2, 0] = cu[3, 1] = p.c_T
        return ku, cu

    # -- state space ---------------------------------------------------------------
    @cached_property
    def abcd(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of the two-input state-space model (see module docstring)."""
        M, Cm, K = self.mass_matrix(), self.damping_matrix(), self.stiffness_matrix()
        ku, cu = self.input_matrices()
        Mi = np.diag(1.0 / np.diag(M))
        G = Mi @ cu  # velocity feed-through of the road, d q / dt = w + G u
        A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Mi @ K, -Mi @ Cm]])
        B = np.vstack([G, Mi @ (ku - Cm @ G)])
        a, b = self.params.p - self.params.b, self.params.b
        C = np.zeros((6, 8))
        D = np.zeros((6, 2))
        C[0, [0, 1, 2]] = [1.0, a, -1.0]  # Eq. 27
        C[1, [0, 1, 3]] = [1.0, -b, -1.0]  # Eq. 28
        # body acceleration: row 0 of M^-1 (-K q - C q' + K_u u + C_u u'); the sprung
        # mass has no road-rate term, and q' = w + G u.
        C[2, :4] = -(Mi @ K)[0]
        C[2, 4:] = -(Mi @ Cm)[0]
        D[2] = -(Mi @ Cm)[0] @ G + (Mi @ ku)[0]
        C[3, 5] = 1.0  # pitch rate: G has no pitch row
        C[4, 2] = 1.0
        C[5, 3] = 1.0
        for x in (A, B, C, D):
            x.setflags(write=False)
        return A, B, C, D

    def state_space(self):
        """The model as a python-control ``StateSpace`` with inputs
        ``('zr_front', 'zr_rear')`` [m] and outputs ``OUTPUTS``.

        The rear input is the front road delayed by p/v; this two-input form keeps the
        delay exact (apply it to the input signal, or use :meth:`frequency_response`).
        """
        import control

        A, B, C, D = self.abcd
        states = ["z_s", "theta", "z_ft", "z_rr", "w_s", "w_theta", "w_ft", "w_rr"]
        return control.ss(A, B, C, D, inputs=["zr_front", "zr_rear"], outputs=list(OUTPUTS),
                          states=states, name="full_vehicle_4dof")

    @cached_property
    def _eig(self):
        A, B, C, D = self.abcd
        lam, V = np.linalg.eig(A)
        Vi = np.linalg.inv(V)
        return lam, V, Vi, C @ V, Vi @ B

    def poles(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        return self._eig[0].copy()

    def modes(self) -> list[Mode]:
        """Bounce, pitch, front and rear wheel hop: natural frequency, damping ratio.

        Each complex pole pair is named by the coordinate holding most of its modal
        kinetic energy (m_i |v_i|², J_s |v_theta|²).  Over-damped (real) poles are
        reported with damping ratio >= 1 and named the same way.
        """
        lam, V, *_ = self._eig
        mdiag = np.diag(self.mass_matrix())
        names = {0: "bounce", 1: "pitch", 2: "front wheel hop", 3: "rear wheel hop"}
        coord = ["z_s", "theta", "z_ft", "z_rr"]
        out = []
        used = set()
        order = np.argsort(np.abs(lam))
        for i in order:
            if lam[i].imag < 0 or i in used:
                continue
            used.add(i)
            e = mdiag * np.abs(V[:4, i]) ** 2
            e = e / e.sum()
            wn = abs(lam[i])
            zeta = -lam[i].real / wn
            out.append(Mode(names[int(np.argmax(e))], wn / (2 * np.pi), float(zeta),
                            abs(lam[i].imag) / (2 * np.pi), {c: float(s) for c, s in zip(coord, e)}))
        return out

    # -- frequency response (Eq. 26-29) ---------------------------------------------
    def input_response(self, f_hz) -> np.ndarray:
        """Speed-independent response to each road input: complex array
        (n_outputs, 2, len(f)), G(j 2 pi f) = C (jw I - A)^-1 B + D.

        Parameters
        ----------
        f_hz : array_like
            Frequencies f [Hz], finite, >= 0.
        """
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        if f.ndim != 1 or np.any(~np.isfinite(f)) or np.any(f < 0):
            raise ValueError("f_hz: frequencies must be a 1-D array of finite values >= 0 [Hz]")
        lam, V, Vi, CV, ViB = self._eig
        D = self.abcd[3]
        s = 2j * np.pi * f
        r = 1.0 / (s[None, :] - lam[:, None])  # (8, nf)
        G = np.einsum("om,mn,mi->oin", CV, r, ViB)
        return G + D[:, :, None]

    def frequency_response(self, f_hz, speed: float) -> np.ndarray:
        """Road-to-output frequency response with the exact rear delay (Eq. 26-29):

            H(f, v) = G_front(f) + G_rear(f) * exp(-j 2 pi f p / v)

        Parameters
        ----------
        f_hz : array_like
            Frequencies f [Hz].
        speed : float
            Vehicle speed v [m/s], > 0.

        Returns
        -------
        numpy.ndarray
            Complex (n_outputs, len(f)), rows in ``OUTPUTS`` order (s_ft, s_rr, ...).
        """
        v = _check_speed(speed)
        G = self.input_response(f_hz)
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        delay = np.exp(-2j * np.pi * f * self.params.p / v)
        return G[:, 0, :] + G[:, 1, :] * delay[None, :]

    def tyre_gain_response(self, f_hz, speed, gain_front, gain_rear, damping_front=None,
                           damping_rear=None, outputs=None) -> np.ndarray:
        """Road-to-output frequency response, rear input delayed by p / v, of the model
        whose front and rear tyre stiffness k_T is scaled by a gain each (c_T kept) and
        whose suspensions carry an extra viscous damping each -- the equivalent linear
        tyre spring and the equivalent damping of seal friction of a statistical
        linearisation (used by the profile estimator's ``unilateral_tyre`` and
        ``friction_front`` / ``friction_rear``).  Gains of 1 and no extra damping give
        :meth:`frequency_response`; equal gains g give the model with k_T scaled by g,
        extra damping d the model with c_ft (c_rr) raised by d.

        Solves (K - w² M + j w C) q = (K_u + j w C_u) (1, e^{-j w p / v}) at each
        frequency, for B cases at once: each wheel couples to the body only, so the
        wheels are eliminated and the body's heave-pitch system solved in closed form
        (a batched 4x4 solve took 2.4 times as long, 400 cases x 161 frequencies).

        Parameters
        ----------
        f_hz : array_like
            Frequencies [Hz] >= 0: (F,) for every case, or (B, F).
        speed, gain_front, gain_rear : array_like
            Speed v [m/s] > 0 and tyre gains [-] > 0 of each case, (B,).
        damping_front, damping_rear : array_like, optional
            Extra damping of the front and rear suspension [N s/m] >= 0 of each case,
            (B,) (default none).
        outputs : sequence of str, optional
            Names of ``OUTPUTS`` to return, in this order (default all six).

        Returns
        -------
        numpy.ndarray
            Complex (B, len(outputs), F), rows in ``outputs`` (default ``OUTPUTS``) order.
        """
        names = OUTPUTS if outputs is None else tuple(outputs)
        if not names or any(o not in OUTPUTS for o in names):
            raise ValueError(f"outputs: names of {', '.join(OUTPUTS)}, got {outputs!r}")
        v = np.atleast_1d(np.asarray(speed, dtype=float))
        gf = np.atleast_1d(np.asarray(gain_front, dtype=float))
        gr = np.atleast_1d(np.asarray(gain_rear, dtype=float))
        if v.ndim != 1 or gf.shape != v.shape or gr.shape != v.shape:
            raise ValueError("speed, gain_front, gain_rear: 1-D arrays of one length (one value per case)")
        if not (np.all(v > 0) and np.all(gf > 0) and np.all(gr > 0)):
            raise ValueError("speed [m/s] and the tyre gains [-] must be > 0")
        extra = []
        for name, d in (("damping_front", damping_front), ("damping_rear", damping_rear)):
            d = np.zeros(v.shape) if d is None else np.atleast_1d(np.asarray(d, dtype=float))
            if d.shape != v.shape or not np.all(np.isfinite(d) & (d >= 0)):
                raise ValueError(f"{name}: finite extra damping >= 0 [N s/m], one value per case")
            extra.append(d)
        f = np.asarray(f_hz, dtype=float)
        f = np.broadcast_to(f, (v.size, f.shape[-1])) if f.ndim == 1 else f
        if f.shape[0] != v.size or np.any(~np.isfinite(f)) or np.any(f < 0):
            raise ValueError("f_hz: finite frequencies >= 0 [Hz], (F,) or (B, F)")
        # in blocks of rows: numpy computes an operation on a temporary larger than
        # 256 KiB in place, which swaps the operands of a complex product and, with
        # fused multiply-adds, its last bit -- a case would then depend on how many
        # others it is solved with (the estimator's streaming and batch runs must agree)
        rows = max(1, _RESPONSE_BLOCK // max(f.shape[1], 1))
        if v.size > rows:
            return np.concatenate([self._gain_block(f[i:i + rows], v[i:i + rows], gf[i:i + rows], gr[i:i + rows],
                                                    extra[0][i:i + rows], extra[1][i:i + rows], names)
                                   for i in range(0, v.size, rows)])
        return self._gain_block(f, v, gf, gr, extra[0], extra[1], names)

    def _gain_block(self, f, v, gf, gr, df, dr, names) -> np.ndarray:
        """:meth:`tyre_gain_response` of one block of cases (inputs checked)."""
        p = self.params
        a, b = p.p - p.b, p.b
        w = 2 * np.pi * f  # (B, F)
        jw = 1j * w
        # the system's pattern (Eqs. 16-19): each wheel couples to the body only, so the
        # wheels are eliminated and the body's 2x2 system solved in closed form
        zf = p.k_ft + jw * (p.c_ft + df[:, None])  # front suspension's dynamic stiffness
        zr = p.k_rr + jw * (p.c_rr + dr[:, None])
        tf = gf[:, None] * p.k_T + jw * p.c_T  # the tyres' (k_T scaled by the gain)
        tr = gr[:, None] * p.k_T + jw * p.c_T
        w2 = w ** 2
        zw_f = zf + tf - w2 * p.m_ft  # the wheels' diagonal terms
        zw_r = zr + tr - w2 * p.m_rr
        r_r = tr * np.exp(-jw * p.p / v[:, None])  # the rear road's force on its wheel, delayed by p / v
        uf, ur = zf / zw_f, zr / zw_r
        a00 = zf + zr - w2 * p.m_s - zf * uf - zr * ur
        a01 = zf * a - zr * b - a * zf * uf + b * zr * ur
        a11 = zf * a ** 2 + zr * b ** 2 - w2 * p.J_s - a ** 2 * zf * uf - b ** 2 * zr * ur
        gf_, gr_ = tf / zw_f, r_r / zw_r  # the wheels' motion with the body held (tf: the front road's force)
        b0 = zf * gf_ + zr * gr_
        b1 = a * zf * gf_ - b * zr * gr_
        det = a00 * a11 - a01 ** 2
        z = (b0 * a11 - a01 * b1) / det  # heave
        th = (a00 * b1 - a01 * b0) / det  # pitch
        zft = gf_ + uf * (z + a * th)  # front wheel
        zrr = gr_ + ur * (z - b * th)  # rear wheel
        row = {"s_ft": lambda: z + a * th - zft, "s_rr": lambda: z - b * th - zrr, "acc_body": lambda: -w2 * z,
               "pitch_rate": lambda: jw * th, "z_ft": lambda: zft, "z_rr": lambda: zrr}
        return np.stack([row[o]() for o in names], axis=1)

    def transfer_stack(self, f_hz, speeds, outputs=("s_ft", "s_rr")) -> "TransferStack":
        """Precomputed |H(f, v)|² over a speed grid (Sec. 5.4); see :class:`TransferStack`."""
        return TransferStack.from_model(self, f_hz, speeds, outputs)


#: Frequency points per block of :meth:`FullVehicleModel.tyre_gain_response` (8192
#: complex values: 128 KiB per array, below numpy's 256 KiB threshold for computing on
#: temporaries in place).
_RESPONSE_BLOCK: int = 8192


def _check_speed(speed) -> float:
    return positive("speed", speed, "m/s")


class TransferStack:
    """The transfer-function stack H(f, v) of the paper (Sec. 5.4, Fig. 7).

    Holds, for each selected output, |H(f, v)|² on a grid of frequencies f [Hz] and
    speeds v [m/s], plus the speed-independent input responses G_front(f), G_rear(f).
    Two ways to read it:

    * ``method="linear"`` -- the paper's stack: bilinear interpolation of |H|² between
      grid speeds and grid frequencies.  Between grid speeds the front/rear
      interference pattern exp(-j 2 pi f p/v) moves, so this is only accurate where the
      speed grid is fine compared with v²/(f p) (a low speed and high frequency need a
      dense grid).
    * ``method="exact"`` -- G_front and G_rear interpolated linearly in f (smooth:
      they hold no delay) and combined with the exact delay for the requested speed.
      Exact on grid frequencies for any speed.

    Speeds outside the grid raise ``ValueError`` (the estimator turns that into an
    unclassified buffer with its reason).
    """

    def __init__(self, f_hz, speeds, outputs, mag2, g_front, g_rear, wheelbase):
        self.f_hz = np.asarray(f_hz, dtype=float)
        self.speeds = np.asarray(speeds, dtype=float)
        self.outputs = tuple(outputs)
        self.mag2 = np.asarray(mag2)  # (n_out, n_v, n_f)
        self.g_front = np.asarray(g_front)  # (n_out, n_f)
        self.g_rear = np.asarray(g_rear)
        self.wheelbase = float(wheelbase)

    @classmethod
    def from_model(cls, model: FullVehicleModel, f_hz, speeds, outputs=("s_ft", "s_rr")):
        f = np.asarray(f_hz, dtype=float)
        v = np.asarray(speeds, dtype=float)
        if v.ndim != 1 or v.size < 2 or np.any(np.diff(v) <= 0) or v[0] <= 0:
            raise ValueError("speeds: need an increasing 1-D grid of at least 2 speeds > 0 [m/s]")
        if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0):
            raise ValueError("f_hz: need an increasing 1-D grid of at least 2 frequencies [Hz]")
        unknown = [o for o in outputs if o not in OUTPUTS]
        if unknown:
            raise ValueError(f"outputs: unknown {unknown}; valid: {', '.join(OUTPUTS)}")
        rows = [OUTPUTS.index(o) for o in outputs]
        G = model.input_response(f)[rows]
        delay = np.exp(-2j * np.pi * f[None, :] * model.params.p / v[:, None])  # (n_v, n_f)
        H = G[:, None, 0, :] + G[:, None, 1, :] * delay[None]
        return cls(f, v, outputs, np.abs(H) ** 2, G[:, 0, :], G[:, 1, :], model.params.p)

    def magnitude_squared(self, f_hz, speed: float, method: str = "linear") -> np.ndarray:
        """|H(f, v)|² for every stored output: array (n_outputs, len(f)).

        Parameters
        ----------
        f_hz : array_like
            Frequencies [Hz] within the stack's frequency grid.
        speed : float
            Speed v [m/s] within the stack's speed grid.
        method : {"linear", "exact"}
            See the class docstring.
        """
        v = _check_speed(speed)
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        if v < self.speeds[0] or v > self.speeds[-1]:
            raise ValueError(f"speed: {v:.3f} m/s outside the stack ({self.speeds[0]:g}..{self.speeds[-1]:g} m/s)")
        if np.any(f < self.f_hz[0]) or np.any(f > self.f_hz[-1]):
            raise ValueError(f"f_hz: outside the stack ({self.f_hz[0]:g}..{self.f_hz[-1]:g} Hz)")
        if method == "exact":
            gf = _interp_rows(f, self.f_hz, self.g_front)
            gr = _interp_rows(f, self.f_hz, self.g_rear)
            h = gf + gr * np.exp(-2j * np.pi * f * self.wheelbase / v)[None, :]
            return np.abs(h) ** 2
        if method != "linear":
            raise ValueError(f"method: unknown {method!r}; valid: 'linear', 'exact'")
        j = int(np.clip(np.searchsorted(self.speeds, v) - 1, 0, self.speeds.size - 2))
        t = (v - self.speeds[j]) / (self.speeds[j + 1] - self.speeds[j])
        lo = _interp_rows(f, self.f_hz, self.mag2[:, j, :])
        hi = _interp_rows(f, self.f_hz, self.mag2[:, j + 1, :])
        return (1.0 - t) * lo + t * hi


def _interp_rows(x, xp, rows):
    """np.interp on each row (complex allowed)."""
    rows = np.asarray(rows)
    if np.iscomplexobj(rows):
        return np.array([np.interp(x, xp, r.real) + 1j * np.interp(x, xp, r.imag) for r in rows])
    return np.array([np.interp(x, xp, r) for r in rows])
