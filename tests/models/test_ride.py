"""Virtual rides (models/ride.py): the general speed input against RK45 and against the
piecewise-linear simulator, the wheel geometry, the ride file, and the default ride's
contents against the issue ("~30 minutes that mixes all of it") and ISO 8608 Table 1."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from roadclass.models import iso8608
from roadclass.models.ride import (CHANNELS, RideSpec, RoadStretch, curve_histogram, load_ride, ride_from_dict,
                         simulate_trace, virtual_ride)
from roadclass.models.route import Route, Straight
from roadclass.models.simulate import SpeedProfile, simulate
from roadclass.models.vehicle import FullVehicleModel, VehicleParams
from roadclass.scenarios.validation.virtual_log import DEFAULT_RIDE

from _reference import SineRoad  # tests/models/_reference.py


def _v(t):
    """A speed that is not piecewise linear: 9 +- 6 m/s, period 1.6 s [m/s]."""
    return 9.0 + 6.0 * np.sin(2 * np.pi * t / 1.6)


def _x(t):
    """Its exact integral [m]."""
    return 9.0 * t + 6.0 * 1.6 / (2 * np.pi) * (1 - np.cos(2 * np.pi * t / 1.6))


def _rk45(model, road, t_eval):
    """Eq. 15-19 with RK45, the road rate from the analytic slope, u' = v dz/dx; the
    front wheel at p + x(t), the rear wheel p behind."""
    M, C, K = model.mass_matrix(), model.damping_matrix(), model.stiffness_matrix()
    ku, cu = model.input_matrices()
    p = model.params.p

    def rhs(t, y):
        q, qd = y[:4], y[4:]
        xf = p + _x(t)
        u = np.array([road.z(xf)[0], road.z(xf - p)[0]])
        ud = _v(t) * np.array([road.dz(xf), road.dz(xf - p)])
        return np.concatenate([qd, np.linalg.solve(M, ku @ u + cu @ ud - C @ qd - K @ q)])

    u0 = np.array([road.z(p)[0], road.z(0.0)[0]])
    q0 = np.linalg.solve(K, ku @ u0)
    y = solve_ivp(rhs, (0, t_eval[-1]), np.concatenate([q0, np.zeros(4)]), t_eval=t_eval, rtol=1e-9,
                  atol=1e-12, method="RK45").y
    a, b = p - model.params.b, model.params.b
    return {"s_ft": y[0] + a * y[1] - y[2], "s_rr": y[0] - b * y[1] - y[3]}


@pytest.mark.slow
def test_trace_against_rk45():
    """A speed that is not piecewise linear, 3 s at 3 ... 15 m/s: both start in the
    steady state of the road under the wheels (measured error 0.08-0.12 % of RMS)."""
    model = FullVehicleModel()
    road = SineRoad(seed=5)
    t = np.arange(0, 301) / 100.0
    ref = _rk45(model, road, t)
    x = np.arange(0, 120.0, 0.005)
    res = simulate_trace(model, (0.005, road.z(x)), _v(t), 100.0, antialias="none")
    for name, r in ref.items():
        err = np.sqrt(np.mean((res.outputs[name] - r) ** 2)) / np.sqrt(np.mean(r**2))
        assert err < 0.002, (name, err)  # the speed is linear between 100 Hz samples only


def test_trace_equals_piecewise_linear_simulator():
    """A speed that is linear between its 100 Hz samples is a SpeedProfile: both
    simulators solve the same problem and must agree to rounding."""
    model = FullVehicleModel()
    sp = SpeedProfile((0.0, 2.0, 5.0, 6.0), (3.0, 15.0, 15.0, 0.0), (15.0, 15.0, 0.0, 0.0), 8.0)
    t = np.arange(0, 801) / 100.0
    rng = np.random.default_rng(1)
    z = np.cumsum(rng.normal(size=20000)) * 1e-4
    ref = simulate(model, (0.01, z), sp)
    res = simulate_trace(model, (0.01, z), sp.speed(t), 100.0, outputs=("s_ft", "s_rr", "acc_body"))
    np.testing.assert_allclose(res.x_front, ref.x_front, rtol=0, atol=1e-9)
    for o in ("s_ft", "s_rr", "acc_body"):
        np.testing.assert_allclose(res.outputs[o], ref.outputs[o], rtol=0, atol=1e-9 * np.abs(ref.outputs[o]).max())


def test_rear_wheel_exactly_p_behind_and_standstill():
    """With a stand-still the rear wheel stays p behind in space (not p / v in time),
    and the deflections settle to the steady state of the road under the wheels,
    which is zero deflection (a static road offset does not deflect the springs)."""
    model = FullVehicleModel()
    p = model.params.p
    dx = 0.01
    z = np.random.default_rng(2).normal(size=5000) * 1e-3
    v = np.concatenate([np.linspace(0, 5, 200), np.full(300, 5.0), np.linspace(5, 0, 100), np.zeros(600)])
    res = simulate_trace(model, (dx, z), v, 100.0)
    xr = res.x_front - p
    np.testing.assert_allclose(res.road_rear, np.interp(xr, np.arange(z.size) * dx, z), atol=1e-15)
    still = res.time > res.time[-1] - 2.0  # the last 2 s of 6 s of stand-still
    for o in ("s_ft", "s_rr"):
        assert np.max(np.abs(res.outputs[o][still])) < 1e-4 * np.max(np.abs(res.outputs[o]))
    assert np.ptp(res.x_front[still]) == 0.0


def test_trace_bad_input():
    model = FullVehicleModel()
    road = (0.01, np.zeros(1000))
    with pytest.raises(ValueError, match="speed"):
        simulate_trace(model, road, [1.0, -1.0, 2.0])
    with pytest.raises(ValueError, match="too short"):
        simulate_trace(model, road, np.full(1000, 10.0))
    with pytest.raises(ValueError, match="fs_internal"):
        simulate_trace(model, road, np.ones(10), fs_internal=1050.0)


# ----------------------------------------------------------------------- ride files
_SMALL = {
    "name": "small", "seed": 3,
    "road": {"seed": 9, "dx": 0.02},
    "rider": {"straight_speed": 15.0},
    "sensors": {"deflection_noise": 0.0, "speed_noise": 0.05},
    "route": {"elements": [
        {"type": "straight", "length": 300.0, "road_class": "B"},
        {"type": "curve", "radius": 60.0, "angle_deg": 100.0, "turn": "left"},
        {"type": "straight", "length": 200.0, "road_class": "D", "speed": 10.0},
        {"type": "straight", "length": 150.0},
    ]},
}


def test_ride_from_dict_sticky_classes():
    spec = ride_from_dict(_SMALL)
    curve = spec.route.elements[1]
    assert [s.road_class for s in spec.stretches] == ["B", "D"]
    assert spec.stretches[0].s_end == pytest.approx(300.0 + curve.length)
    assert spec.stretches[-1].s_end == pytest.approx(spec.route.length)
    assert spec.road.dx == 0.02 and spec.rider.straight_speed == 15.0


@pytest.mark.parametrize("change,match", [
    (lambda c: c["route"]["elements"][0].pop("road_class"), "first element must set road_class"),
    (lambda c: c["route"]["elements"][2].update(road_class="Z"), "road_class"),
    (lambda c: c.update(colour="red"), "unknown key"),
    (lambda c: c["rider"].update(top_speed=3.0), r"\[rider\]"),
    (lambda c: c.update(vehicle={"k_ft": -1.0}), "k_ft"),
    (lambda c: c.update(vehicle={"wheel": 1.0}), "unknown key"),
    (lambda c: c["road"].update(generator="perlin"), "generator"),
])
def test_ride_from_dict_errors(change, match):
    import copy

    cfg = copy.deepcopy(_SMALL)
    change(cfg)
    with pytest.raises(ValueError, match=match):
        ride_from_dict(cfg)


def test_load_ride_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_ride(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(ValueError, match="invalid TOML"):
        load_ride(bad)


def test_stretches_must_cover_route():
    route = Route((Straight(100.0),))
    with pytest.raises(ValueError, match="cover"):
        RideSpec("x", route, (RoadStretch("A", 0.0, 50.0),))


def test_small_ride_signals_and_truth():
    spec = ride_from_dict(_SMALL)
    vr = virtual_ride(spec)
    assert tuple(vr.signals) == CHANNELS
    t = vr.signals["time"]
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-9)
    # true class under the front wheel: the stretch of its route position
    s = vr.truth["distance"]
    b = spec.stretches[0].s_end
    assert np.all(vr.class_index[s < b - 1] == iso8608.ROAD_CLASSES.index("B"))
    assert np.all(vr.class_index[s > b + 1] == iso8608.ROAD_CLASSES.index("D"))
    tp = vr.truth_profile((0, 50, 100, math.inf), (math.radians(60), math.inf))
    assert sum(tp["road_class_distance_m"].values()) == pytest.approx(tp["distance_m"])
    assert tp["distance_m"] == pytest.approx(spec.route.length, abs=0.5)
    assert len(tp["curves"]) == 1 and tp["curve_counts"]["counts"] == [[0], [1], [0]]
    # another sensor seed keeps the road (and so the deflections without noise)
    other = virtual_ride(spec, seed=99)
    np.testing.assert_array_equal(other.signals["defl_front"], vr.signals["defl_front"])
    assert not np.array_equal(other.signals["speed"], vr.signals["speed"])


def test_curve_histogram():
    c = curve_histogram([30.0, 60.0, 60.0, 500.0], [1.2, 2.0, 1.2, 1.2], (0, 50, 100), (1.0, 1.5, math.inf))
    assert c.tolist() == [[1, 0], [1, 1]]  # the 500 m curve is outside the radius edges


# ------------------------------------------------------------------- the default ride
@pytest.fixture(scope="module")
def default_ride():
    spec = load_ride(DEFAULT_RIDE)
    return spec, virtual_ride(spec)


@pytest.mark.slow
def test_default_ride_mixes_all_of_it(default_ride):
    spec, vr = default_ride
    sig, tr = vr.signals, vr.truth
    assert 27 * 60 <= vr.duration <= 33 * 60  # ~30 minutes
    assert tuple(sig) == CHANNELS and all(np.all(np.isfinite(sig[c])) for c in CHANNELS)
    v = tr["speed"]
    classes = np.array(iso8608.ROAD_CLASSES)[vr.class_index]
    moving = v > 3.0
    for c in "ABCDEFG":
        on = (classes == c) & moving
        assert on.sum() > 60 * 100, c  # more than a minute on every class A-G
        # speeds within the class's v_max (the paper, Table 1)
        assert np.percentile(v[classes == c], 99) <= iso8608.class_spec(c).v_max + 1e-9, c
    for c in "FG":  # walking-ish, yet above the profile estimator's v_min = 3 m/s
        assert 3.5 <= np.median(v[classes == c]) <= 5.0
    assert np.median(v[classes == "A"]) > 30.0  # motorway
    # a stand-still of minutes and a parking lean at walking speed
    still = v <= 0.0
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate(([0], still.astype(int), [0])))))[::2]
    assert runs.max() >= 100 * 100
    lean = (np.abs(tr["roll"]) > math.radians(10)) & (v < 2.0)
    assert lean.sum() > 100
    # overtaking, curves that count, hills
    kinds = [c.kind for c in spec.route.curves()]
    assert kinds.count("lane_change") >= 6
    assert sum(c.counts for c in spec.route.curves()) >= 15
    hp, hn = spec.route.elevation_gains()
    assert hp > 300 and hn < -300
    assert np.max(np.abs(sig["slope"])) < 0.1  # grades below 10 %


def test_default_ride_truth_profile(default_ride):
    from roadclass.estimators.curves import CurveParams

    spec, vr = default_ride
    cp = CurveParams()
    tp = vr.truth_profile(cp.radius_edges, cp.angle_edges)
    assert sum(tp["road_class_distance_m"].values()) == pytest.approx(tp["distance_m"], rel=1e-12)
    assert sum(s["distance_m"] for s in tp["segments"]) == pytest.approx(tp["distance_m"])
    assert np.sum(tp["curve_counts"]["counts"]) == len(tp["curves"])  # no radius/angle on an edge
    for c in tp["curves"]:  # radii and angles keep clear of the histogram edges
        assert min(abs(c["min_radius_m"] - e) for e in cp.radius_edges) >= 0.1 * c["min_radius_m"]
        assert min(abs(math.radians(c["mean_angle_deg"]) - e) for e in cp.angle_edges) >= math.radians(10)
    times = [s["t_start_s"] for s in tp["segments"]]
    assert times == sorted(times) and tp["segments"][-1]["t_end_s"] == pytest.approx(vr.duration, abs=0.02)
    assert tp["elevation_gain_m"]["positive"] == pytest.approx(spec.route.elevation_gains()[0], rel=1e-6)


def test_default_ride_vehicle_from_file(tmp_path):
    veh = tmp_path / "veh.toml"
    veh.write_text("[vehicle]\nk_ft = 20000.0\n")
    src = DEFAULT_RIDE.read_text().replace('antialias = "fir"', f'antialias = "fir"\nvehicle = "{veh.name}"')
    p = tmp_path / "ride.toml"
    p.write_text(src)
    spec = load_ride(p)
    assert spec.vehicle == VehicleParams(k_ft=20000.0)
