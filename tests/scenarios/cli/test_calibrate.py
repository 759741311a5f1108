"""``roadclass calibrate``: a twin ride's CSV log in, a vehicle TOML out that
``VehicleParams.from_toml`` (and so ``roadclass analyze --vehicle``) reads; errors the
user can fix are one line with exit code 2 and write nothing."""
from __future__ import annotations

import numpy as np
import pytest

from roadclass.models.road import build_track
from roadclass.models.simulate import constant_speed
from roadclass.models.twin.simulate import TwinModel, simulate_twin
from roadclass.models.twin.vehicles import PAYLOADS, vehicle
from roadclass.models.vehicle import VehicleParams
from roadclass.scenarios.cli import main
from roadclass.scenarios.sources import write_csv


@pytest.fixture(scope="module")
def ride_csv(tmp_path_factory):
    """60 s over classes A and B at 12 m/s, every twin effect, a passenger; the log as
    the twin's CAN frames (jittered time stamps, dropped frames missing)."""
    v, tp = vehicle("paper", "passenger")
    road = build_track([("A", 370.0), ("B", 370.0)], dx=0.01, generator="sinusoids", rng=np.random.default_rng(5))
    res = simulate_twin(v, road, constant_speed(12.0, 60.0), tp, rng=np.random.default_rng(6))
    d = tmp_path_factory.mktemp("calibrate")
    full = write_csv(d / "ride.csv", res.signals())
    sig = res.signals()
    imu = write_csv(d / "imu.csv", {k: sig[k] for k in ("time", "speed", "acc_body", "pitch_rate")})
    short = write_csv(d / "short.csv", {k: x[:2000] for k, x in sig.items()})
    return {"full": full, "imu": imu, "short": short}


def _run(argv, capsys):
    capsys.readouterr()
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_round_trip_writes_a_vehicle_that_loads(ride_csv, tmp_path, capsys):
    out = tmp_path / "vehicle.toml"
    rc, stdout, err = _run(["calibrate", ride_csv["full"], "--vehicle", "paper", "--out", out], capsys)
    assert rc == 0, err
    assert f"wrote {out}" in stdout and "payload +" in stdout
    fitted = VehicleParams.from_toml(out)
    loaded = TwinModel(*vehicle("paper", "passenger")).loaded  # the twin's truth
    assert abs(fitted.m_s - loaded.m_s) < 0.03 * loaded.m_s
    assert abs(fitted.b - loaded.b) < 0.02
    # the written file is a nominal vehicle for the next calibration (its springs inside)
    out2 = tmp_path / "again.toml"
    rc, stdout, err = _run(["calibrate", ride_csv["full"], "--vehicle", out, "--out", out2], capsys)
    assert rc == 0, err
    again = VehicleParams.from_toml(out2)
    assert abs(again.m_s - fitted.m_s) < 0.5  # kg: nothing more to add
    assert PAYLOADS["passenger"].mass > 0


def test_a_toml_without_springs_needs_sag_and_travel(ride_csv, tmp_path, capsys):
    nominal = tmp_path / "nominal.toml"
    nominal.write_text("[vehicle]\nm_s = 283.0\n")
    out = tmp_path / "v.toml"
    rc, _, err = _run(["calibrate", ride_csv["full"], "--vehicle", nominal, "--out", out], capsys)
    assert rc == 2 and err.startswith("roadclass: error: ") and err.count("\n") == 1
    assert "--sag" in err and not out.exists()
    rc, _, err = _run(["calibrate", ride_csv["full"], "--vehicle", nominal, "--out", out,
                       "--sag", "57", "60", "--travel", "190", "200", "--progression", "1.3", "1.3"], capsys)
    assert rc == 0, err
    assert VehicleParams.from_toml(out).m_s > 340.0


@pytest.mark.parametrize("case,word", [
    ("imu", "lacks defl_front, defl_rear"),
    ("short", "need 40 s"),
    ("missing", "no such file"),
    ("vehicle", "neither a built-in bike"),
    ("folder", "no such folder"),
])
def test_errors_are_one_line_and_write_nothing(ride_csv, tmp_path, capsys, case, word):
    out = tmp_path / "v.toml"
    log = ride_csv.get(case, ride_csv["full"])
    args = ["calibrate", log, "--out", out]
    if case == "missing":
        args[1] = tmp_path / "none.csv"
    elif case == "vehicle":
        args += ["--vehicle", "superbike"]
    elif case == "folder":
        args[3] = tmp_path / "no" / "v.toml"
    rc, _, err = _run(args, capsys)
    assert rc == 2
    assert err.startswith("roadclass: error: ") and err.count("\n") == 1, err
    assert word in err
    assert not any(p.is_file() for p in tmp_path.rglob("*"))
