"""Calibration of the estimator's vehicle from the sag (estimators.calibrate).

Expected values come from outside the fitting code: the twin's payload variants
(models.twin.vehicles.PAYLOADS: 75 kg at 0.30 m ahead of the rear axle), the twin's
static equilibrium (models.twin.vehicles.static_sag) and its loaded vehicle
(TwinModel.loaded), and closed forms (statics of a point mass on two springs, the
integral of a linearly rising spring rate)."""
import dataclasses
import math
import tomllib

import numpy as np
import pytest
from scipy import integrate

from roadclass.estimators.calibrate import (CalibrationOptions, SpringSpec, calibrate, catalogue_nominal,
                                            load_nominal)
from roadclass.models.constants import G_N
from roadclass.models.road import build_track
from roadclass.models.simulate import constant_speed
from roadclass.models.twin.params import TwinParams
from roadclass.models.twin.simulate import TwinModel, simulate_twin
from roadclass.models.twin.vehicles import PAYLOADS, static_sag, vehicle
from roadclass.models.vehicle import VehicleParams

DURATION = 120.0  # s: 120 buffers of 1 s, 60 in the smooth share
CLASSES = ("A", "B", "C")  # a range of roughness, one after the other, at one speed


def _ride(world_params: TwinParams, seed: int, speed=12.0, bike="paper"):
    v, _ = vehicle(bike)
    seg = (speed * DURATION + 20) / len(CLASSES)
    road = build_track([(c, seg) for c in CLASSES], dx=0.01, generator="sinusoids",
                       rng=np.random.default_rng([seed, 1]))
    res = simulate_twin(v, road, constant_speed(speed, DURATION), world_params, rng=np.random.default_rng(seed))
    # onto the uniform 100 Hz base of the sensors' sampling instants (dropped frames as NaN)
    sig = {k: np.full(res.truth["sample_time"].size, np.nan) for k in res.channels}
    for k, x in res.channels.items():
        sig[k][res.truth["received"]] = x
    sig["time"] = res.truth["sample_time"]
    return sig


@pytest.fixture(scope="module")
def all_effects_passenger():
    _, tp = vehicle("paper", "passenger")
    return _ride(tp, 11)


def test_spring_law_closed_forms():
    s = SpringSpec(sag=0.06, travel=0.2, progression=1.3)
    k = 16000.0
    assert s.rate(k, 0.06) == pytest.approx(k)
    # the rate rises linearly from full extension to full travel by the progression
    assert s.rate(k, 0.2) / s.rate(k, 0.0) == pytest.approx(1.3)
    # load change = integral of the rate from the sag
    ref, _ = integrate.quad(lambda x: s.rate(k, x), 0.06, 0.097)
    assert s.load_change(k, 0.097) == pytest.approx(ref, rel=1e-12)
    lin = SpringSpec(sag=0.06, travel=0.2)
    assert lin.load_change(k, 0.07) == pytest.approx(k * 0.01)


def test_payload_recovered_in_the_all_effects_world(all_effects_passenger):
    """Every twin effect on (absolute travel, progressive springs, damper asymmetry,
    friction, sensor bias and noise, CAN drops) with a passenger."""
    nominal, springs = catalogue_nominal("paper")
    r = calibrate(all_effects_passenger, nominal, springs)
    pay = PAYLOADS["passenger"]
    sag_f, sag_r = static_sag("paper", "passenger")  # the twin's static equilibrium
    # static travel within 1.5 mm (the potentiometers' 0.5 mm offset, what is left of the damper packing)
    assert abs(r.static_travel["front"] - sag_f) < 1.5e-3
    assert abs(r.static_travel["rear"] - sag_r) < 1.5e-3
    assert abs(r.payload_mass - pay.mass) < 0.06 * pay.mass
    assert abs(r.payload_x_from_rear - pay.x_from_rear) < 0.03
    loaded = TwinModel(*vehicle("paper", "passenger")).loaded
    assert abs(r.vehicle.m_s - loaded.m_s) < 0.02 * loaded.m_s
    assert abs(r.vehicle.b - loaded.b) < 0.01
    # J_s: the assumed height 0.3 m against the passenger's 0.35 m, the fitted mass
    assert abs(r.vehicle.J_s - loaded.J_s) < 0.1 * loaded.J_s
    # the local rate of the progressive spring at the loaded sag (closed form of the twin's law)
    beta_r = (1.3 - 1) / 0.20
    k_true = 16000.0 * (1 + beta_r * sag_r) / (1 + beta_r * 0.060)
    assert abs(r.vehicle.k_rr - k_true) < 0.01 * k_true
    assert r.payload_mass_se > 0 and r.n_smooth >= 20
    d = r.to_dict()
    assert d["vehicle"] == r.vehicle.to_dict() and d["payload_mass_kg"] == pytest.approx(r.payload_mass)


@pytest.mark.parametrize("bike,payload", [("paper", "passenger_luggage"), ("sport", "passenger"),
                                          ("sport", "passenger_luggage"), ("touring", "passenger"),
                                          ("touring", "passenger_luggage")])
def test_payload_recovered_on_every_catalogue_bike(bike, payload):
    """The light sport and the heavy touring bike, passenger and passenger + luggage
    (luggage behind the rear axle), every effect on."""
    _, tp = vehicle(bike, payload)
    r = calibrate(_ride(tp, 3, bike=bike), *catalogue_nominal(bike))
    pay = PAYLOADS[payload]
    loaded = TwinModel(*vehicle(bike, payload)).loaded
    assert abs(r.payload_mass - pay.mass) < 0.05 * pay.mass
    assert abs(r.payload_x_from_rear - pay.x_from_rear) < 0.03
    assert abs(r.vehicle.m_s - loaded.m_s) < 0.01 * loaded.m_s
    assert abs(r.vehicle.b - loaded.b) < 0.01
    for end, sag in zip(("front", "rear"), static_sag(bike, payload)):
        assert abs(r.static_travel[end] - sag) < 1.5e-3


def test_payload_recovered_from_deflections_about_the_equilibrium():
    """The payload alone, linear springs, deflection sensors about the nominal
    equilibrium (extension positive): the closed form of the statics is exact."""
    v, tp = vehicle("paper", "passenger")
    world = TwinParams.with_effects("payload", base=tp)
    sig = _ride(world, 12)
    nominal, springs = catalogue_nominal("paper")
    springs = {e: dataclasses.replace(s, progression=1.0) for e, s in springs.items()}  # linear, as this world
    r = calibrate(sig, nominal, springs, absolute_travel=False)
    pay = PAYLOADS["passenger"]
    w = pay.mass * G_N
    assert r.load_change["front"] == pytest.approx(w * pay.x_from_rear / v.p, rel=0.03)
    assert r.load_change["rear"] == pytest.approx(w * (v.p - pay.x_from_rear) / v.p, rel=0.03)
    assert r.payload_mass == pytest.approx(pay.mass, rel=0.02)
    assert r.payload_x_from_rear == pytest.approx(pay.x_from_rear, abs=0.01)
    assert (r.vehicle.k_ft, r.vehicle.k_rr) == (v.k_ft, v.k_rr)  # linear springs keep their rate


def test_rider_only_gives_no_payload():
    _, tp = vehicle("paper")
    r = calibrate(_ride(tp, 13))
    assert abs(r.payload_mass) < 3.0  # kg: the sensors' offsets and the damper's packing
    assert abs(r.vehicle.m_s - VehicleParams().m_s) < 3.0


def test_toml_round_trip_and_recalibration(all_effects_passenger, tmp_path):
    nominal, springs = catalogue_nominal("paper")
    r = calibrate(all_effects_passenger, nominal, springs)
    path = r.write_toml(tmp_path / "vehicle.toml")
    assert VehicleParams.from_toml(path) == r.vehicle
    est = tomllib.loads(path.read_text())["estimator"]
    # the tyre model and the seal friction are fitted by default, and the TOML carries them
    c = r.contact
    assert est["unilateral_tyre"] is c.unilateral_tyre and c.tyre_nll != 0.0
    assert (est["friction_front"], est["friction_rear"]) == (c.friction_front, c.friction_rear)
    assert 10.0 < c.friction_front < 160.0 and c.friction_rear == c.friction_front / 2  # the twin's fork: 40 N
    off = calibrate(all_effects_passenger, nominal, springs, fit_tyre=False, fit_friction=False).contact
    assert (off.unilateral_tyre, off.tyre_nll, off.friction_front, off.friction_grid) == (False, 0.0, 0.0, (0.0,))
    v2, s2 = load_nominal(str(path))
    assert v2 == r.vehicle and s2["rear"].sag == pytest.approx(r.static_travel["rear"])
    # calibrating the calibrated vehicle on the same ride finds nothing more to add
    r2 = calibrate(all_effects_passenger, v2, s2)
    assert abs(r2.payload_mass) < 1e-6
    for k, x in r.vehicle.to_dict().items():
        assert math.isclose(getattr(r2.vehicle, k), x, rel_tol=1e-9), k


def test_load_nominal_sources_and_errors(tmp_path):
    v, s = load_nominal("paper")
    assert v == VehicleParams() and s["front"].sag == pytest.approx(0.3 * 0.19)
    f = tmp_path / "v.toml"
    f.write_text("m_s = 300.0\n")
    with pytest.raises(ValueError, match="sag and travel are not known"):
        load_nominal(str(f))
    v, s = load_nominal(str(f), sag=(0.05, 0.06), travel=(0.15, 0.16))
    assert v.m_s == 300.0 and s["rear"] == SpringSpec(0.06, 0.16, 1.0)
    with pytest.raises(FileNotFoundError, match="neither a built-in bike"):
        load_nominal(str(tmp_path / "none.toml"))
    f.write_text("[vehicle]\nm_s = 300.0\n[springs.front]\nsag = 0.05\nstiff = 2\n")
    with pytest.raises(ValueError, match="unknown key.*stiff"):
        load_nominal(str(f))
    with pytest.raises(ValueError, match="less than the travel"):
        load_nominal("paper", sag=(0.3, 0.06))


def test_errors_are_one_line(all_effects_passenger):
    sig = dict(all_effects_passenger)
    imu_only = {k: sig[k] for k in ("time", "speed", "acc_body", "pitch_rate")}
    with pytest.raises(ValueError, match="lacks defl_front, defl_rear") as e:
        calibrate(imu_only)
    assert "\n" not in str(e.value)
    short = {k: x[:3000] for k, x in sig.items()}  # 30 s
    with pytest.raises(ValueError, match="only .* usable.*need 40 s") as e:
        calibrate(short)
    assert "\n" not in str(e.value)
    standing = dict(sig, speed=np.zeros_like(sig["speed"]))
    with pytest.raises(ValueError, match="only 0 of"):
        calibrate(standing)
    with pytest.raises(TypeError, match="smoothness"):
        calibrate(sig, smoothness=1)
    with pytest.raises(ValueError, match="smooth_share"):
        CalibrationOptions(smooth_share=1.5)
    with pytest.raises(ValueError, match="payload"):
        calibrate(dict(sig, defl_rear=sig["defl_rear"] + 0.5))  # 0.5 m more sag: no such bike
