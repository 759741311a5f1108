"""The realistic runner's ``vehicle_knowledge``: the estimator given the nominal bike
(default, output unchanged), the vehicle ``calibrate`` fitted from a tuning seed's ride
of the same world (never a scored seed), or the twin's loaded vehicle (oracle)."""
from __future__ import annotations

import pytest

from roadclass.models.twin.simulate import TwinModel
from roadclass.models.twin.vehicles import vehicle
from roadclass.scenarios.validation.config import load_scenario
from roadclass.scenarios.validation.realistic_runner import RealisticScenario, estimator_vehicle, run


@pytest.fixture(scope="module")
def calibrated():
    return run(load_scenario("realistic"), progress=False, quick=True, worlds=["all"],
               vehicle_knowledge="calibrated")


@pytest.mark.slow
def test_calibrated_run_fits_the_payload_on_a_tuning_seed(calibrated):
    scn = RealisticScenario.from_config(load_scenario("realistic"))
    cal = calibrated.calibration["all"]
    assert cal["seed"] == scn.tuning_seeds[0] and cal["seed"] not in calibrated.seeds
    truth = TwinModel(*vehicle(scn.vehicle, scn.payload)).loaded  # the twin's loaded bike
    assert abs(cal["vehicle"]["m_s"] - truth.m_s) < 0.03 * truth.m_s
    assert abs(cal["vehicle"]["b"] - truth.b) < 0.02
    d = calibrated.to_dict()
    assert d["vehicle_knowledge"] == "calibrated" and d["calibration"]["all"]["fit"]["n_smooth"] >= 20
    assert {r["world"] for r in d["rows"]} == {"all"}
    assert "estimator's vehicle in all" in calibrated.summary()


@pytest.mark.slow
def test_nominal_is_the_default_and_its_output_has_no_calibration():
    res = run(load_scenario("realistic"), progress=False, quick=True, worlds=["ideal"])
    assert res.vehicle_knowledge == "nominal" and res.calibration == {}
    assert set(res.to_dict()) == {"scenario", "kind", "seeds", "buffer_s", "labels", "confusion_axes", "worlds",
                                  "tracks", "variants", "sensor_sets", "rows", "diagnostics", "timing"}


def test_a_scored_seed_is_never_the_calibration_ride():
    cfg = load_scenario("realistic")
    with pytest.raises(ValueError, match="calibration_seed 9201 is a seed the estimator is scored on"):
        run(cfg, seeds=[9201], progress=False, quick=True, worlds=["all"], vehicle_knowledge="calibrated")
    with pytest.raises(ValueError, match="calibration_seed 9101"):
        run(cfg, progress=False, quick=True, worlds=["all"], vehicle_knowledge="calibrated",
            calibration_seed=9101)
    with pytest.raises(ValueError, match="vehicle_knowledge: unknown 'exact'"):
        run(cfg, progress=False, quick=True, worlds=["all"], vehicle_knowledge="exact")


def test_oracle_is_the_twins_loaded_vehicle_per_world():
    scn = RealisticScenario.from_config(load_scenario("realistic"))
    design, _ = vehicle(scn.vehicle)
    v, _ = estimator_vehicle(scn, "ideal", "oracle")
    assert v == design  # the ideal world carries no payload
    v, _ = estimator_vehicle(scn, "all", "oracle")
    assert v.m_s == pytest.approx(design.m_s + 75.0)  # the passenger of models.twin.vehicles.PAYLOADS
