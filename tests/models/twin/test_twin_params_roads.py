"""Twin parameters (TOML, validation), vehicles, roads, and a no-blow-up property."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadclass.models.road import build_track, welch_psd
from roadclass.models.simulate import constant_speed
from roadclass.models.twin.params import (ChannelParams, PayloadParams, SuspensionParams, TwinParams,
                                          TyreParams)
from roadclass.models.twin.roads import Event, add_events, cobblestones, laplace_road, wavy_road
from roadclass.models.twin.simulate import simulate_twin
from roadclass.models.twin.vehicles import PAYLOADS, VEHICLES, static_sag, vehicle


def test_toml_round_trip(tmp_path):
    f = tmp_path / "twin.toml"
    f.write_text("fs_internal = 4000.0\n[tyre]\nunilateral = false\n[suspension.rear]\nfriction = 5.0\n"
                 "[sensors.acc_body]\nbias = 0.5\n[can]\ndrop_probability = 0.0\n")
    tp = TwinParams.from_toml(f)
    assert tp.fs_internal == 4000.0 and tp.tyre.unilateral is False
    assert tp.rear.friction == 5.0 and tp.rear.travel == 0.20  # rear defaults kept
    assert tp.sensors.acc_body.bias == 0.5 and tp.sensors.acc_body.noise_density > 0  # BMI088 noise kept
    assert tp.can.drop_probability == 0.0


@pytest.mark.parametrize("text,msg", [
    ("[tyre]\nradius_front = -0.3\n", "TyreParams.radius_front"),
    ("[suspension.front]\nfriction = -1.0\n", "SuspensionParams.friction"),
    ("[can]\njiter_std = 0.001\n", "jiter_std"),
    ("[sensors.defl_front]\nfilter = 'bessel'\n", "ChannelParams.filter"),
    ("fs_internal = 1000.0\n", "TwinParams.fs_internal"),
])
def test_invalid_values_name_the_field(tmp_path, text, msg):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ValueError, match=msg):
        TwinParams.from_toml(f)


def test_message_has_value_and_unit():
    with pytest.raises(ValueError, match=r"SuspensionParams.travel: .*\[m\], got 0\.01 m"):
        SuspensionParams(travel=0.01)


def test_catalogue_vehicles_sag_more_with_payload():
    for name in VEHICLES:
        base = static_sag(name)
        _, tp = vehicle(name)
        assert base[0] == pytest.approx(tp.front.sag_fraction * tp.front.travel, rel=1e-9)
        for pl in ("passenger", "passenger_luggage"):
            s = static_sag(name, pl)
            assert s[1] > base[1] and s[1] < tp.rear.travel  # rear sags further, within travel


@pytest.mark.parametrize("w", [1.5, 3.0])
def test_wavy_road_psd_slope(w):
    r = wavy_road([("C", 4000.0)], w, seed=4)
    n, g = welch_psd(r.profile)
    sel = (n > 0.05) & (n < 2.0)
    slope = np.polyfit(np.log(n[sel]), np.log(g[sel]), 1)[0]
    assert slope == pytest.approx(-w, abs=0.1)  # ISO 8608: G_d(n) ~ n^-w
    with pytest.raises(ValueError, match="waviness"):
        wavy_road([("C", 100.0)], 1.4, seed=4)


def _kurtosis(x):
    x = x - x.mean()
    return float(np.mean(x**4) / np.mean(x**2) ** 2)


@pytest.mark.slow
def test_laplace_road_is_heavy_tailed_and_keeps_the_class_on_average():
    # a Gaussian scale mixture with gamma(k) variance has kurtosis 3 (1 + 1 / k): 6 for
    # the Laplace road (k = 1), about 3 for large k; the short-wave increments show it
    lap = laplace_road("D", 30000.0, section_length=30.0, shape=1.0, transition=0.0, seed=8)
    gau = laplace_road("D", 30000.0, section_length=30.0, shape=1e4, transition=0.0, seed=8)
    assert _kurtosis(np.diff(lap.z)) > 4.5
    assert _kurtosis(np.diff(gau.z)) < 3.3
    assert np.mean(lap.variance_factor) == pytest.approx(1.0, abs=0.15)  # 1000 sections: sd 0.03
    assert set(lap.profile.class_at(lap.profile.x[::1000])) == {"D"}


def test_events_and_cobblestones():
    base = build_track([("B", 100.0)], seed=1)
    ev = [Event("pothole", 20.0, 0.4, 0.05), Event("speed_hump", 50.0, 3.7, 0.075),
          Event("expansion_joint", 80.0, 0.05, 0.01)]
    r = add_events(base, ev)
    x = base.x
    d = r.z - base.z
    assert d[np.argmin(np.abs(x - 20.2))] == pytest.approx(-0.05, abs=1e-9)
    assert d[np.argmin(np.abs(x - 51.85))] == pytest.approx(0.075, abs=1e-6)
    assert d[np.argmin(np.abs(x - 80.02))] == pytest.approx(-0.01)
    assert np.all(d[(x < 19.99) | ((x > 20.41) & (x < 49.99))] == 0)
    assert [e.kind for e in r.events] == ["pothole", "speed_hump", "expansion_joint"]
    c = cobblestones(r, 10.0, 5.0, height_sd=0.0, seed=2)
    dc = c.z - r.z
    assert dc.max() == pytest.approx(0.008, abs=1e-5) and np.all(dc[(x < 10) | (x >= 15)] == 0)
    assert len(c.events) == 3


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(friction=st.floats(0, 200), rebound=st.floats(0.5, 4), progression=st.floats(0.8, 2.5),
       mass=st.floats(0, 150), cls=st.sampled_from("ABCDEFG"), v_share=st.floats(0.1, 1.0))
def test_no_blow_up(friction, rebound, progression, mass, cls, v_share):
    """For parameters in their valid ranges, at speeds up to the class's v_max of the
    paper's Table 1, the ride stays bounded: finite signals, the travel within the
    suspension's travel plus the stops, tyre forces below 20 times the wheel load."""
    from roadclass.models import iso8608

    v = max(3.0, v_share * iso8608.class_spec(cls).v_max)
    tp = TwinParams(front=SuspensionParams(friction=friction, rebound_ratio=rebound, progression=progression),
                    rear=SuspensionParams.rear(friction=friction, rebound_ratio=rebound, progression=progression),
                    payload=PayloadParams(mass=mass))
    road = build_track([(cls, v * 2.0 + 30.0)], seed=3)
    r = simulate_twin(None, road, constant_speed(v, 2.0), tp, seed=0)
    for k, a in {**r.channels, **{n: r.truth[n] for n in ("travel_front", "travel_rear", "tyre_force_front")}}.items():
        assert np.all(np.isfinite(a)), k
    assert np.all(np.abs(r.truth["travel_front"]) < 0.19 + 0.1)
    assert np.all(np.abs(r.truth["travel_rear"]) < 0.20 + 0.1)
    assert np.max(r.truth["tyre_force_front"]) < 20 * 1600


def test_effects_one_by_one_and_together():
    from roadclass.models.twin.params import EFFECTS

    base = TwinParams()
    assert TwinParams.with_effects(*[e for e in EFFECTS if e != "payload"]) == base
    ideal = TwinParams.ideal()
    for e in EFFECTS:
        one = TwinParams.with_effects(e, base=base.replace(payload=PAYLOADS["passenger"]))
        changed = [n for n in ("tyre", "front", "rear", "sensors", "engine", "imu", "can", "payload")
                   if getattr(one, n) != getattr(ideal, n)]
        assert changed, e
    with pytest.raises(ValueError, match="unknown"):
        TwinParams.with_effects("wind")
