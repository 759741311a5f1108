"""Road profile estimator speed: batch and streaming classification as multiples of
real time (also with the equivalent terms of a calibrated bike), and one seed of the paper scenario end to end (generate, simulate,
estimate, score) against the issue's 2 s budget."""
from __future__ import annotations

from benchmarks._timing import best


def run():
    from roadclass.estimators.profile import VARIANTS, ProfileEstimator, classify_log
    from roadclass.scenarios.validation.config import load_scenario
    from roadclass.scenarios.validation.profile_runner import ProfileScenario, score_ride, simulate_ride

    scn = ProfileScenario.from_config(load_scenario("paper_a_to_h"))
    ride = simulate_ride(scn, 100)
    sig = ride.signals
    duration = float(sig["time"][-1] - sig["time"][0])
    rows = []
    for v in VARIANTS:
        classify_log(sig, variant=v)  # warm: the prepared core is cached per configuration
        t = best(lambda: classify_log(sig, variant=v))
        rows.append({"name": f"profile batch, variant {v!r} (800 s log, 1 s buffers)", "ratio": duration / t,
                     "goal": 1e5, "fast_s": t, "reference_s": duration, "note": "ratio = real time / run time"})
    # what a calibrated bike runs (roadclass calibrate fits the tyre model and the seal
    # friction): the equivalent linear terms iterated per buffer
    eq = dict(variant="ml", unilateral_tyre=True, friction_front=40.0, friction_rear=20.0)
    classify_log(sig, **eq)
    t = best(lambda: classify_log(sig, **eq))
    rows.append({"name": "profile batch, 'ml' with the unilateral tyre and 40 / 20 N seal friction (800 s log)",
                 "ratio": duration / t, "goal": 1e3, "fast_s": t, "reference_s": duration,
                 "note": "ratio = real time / run time; 5 updates of the equivalent terms per buffer"})
    for chunk_s in (1.0, 10.0):
        n = int(chunk_s * 100)

        def stream():
            est = ProfileEstimator(variant="ml", keep_results=False)
            for a in range(0, sig["time"].size, n):
                est.update({k: x[a:a + n] for k, x in sig.items()})
            est.finish()

        stream()
        t = best(stream, 3)
        rows.append({"name": f"profile streaming, 'ml', chunks of {chunk_s:g} s", "ratio": duration / t,
                     "goal": 1e4, "fast_s": t, "reference_s": duration,
                     "note": "update() per chunk incl. slicing the log; one classification per 1 s buffer"})

    def end_to_end():
        r = simulate_ride(scn, 100)
        score_ride(r, 1.0, "ml", scn.sensors, scn.model(), scn.fs)

    t = best(end_to_end, 3)
    rows.append({"name": "paper scenario, one seed end to end (generate+simulate+ml+score)", "ratio": 2.0 / t,
                 "goal": 1.0, "fast_s": t, "reference_s": 2.0, "note": "ratio = 2 s budget / wall time"})
    return rows
