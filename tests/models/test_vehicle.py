"""4-DOF vehicle model: Eq. 16-18 as printed, Eq. 26 solved directly, physics properties."""
import dataclasses

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from roadclass.models.vehicle import OUTPUTS, FullVehicleModel, VehicleParams

TABLE2 = dict(m_s=283, m_ft=26, m_rr=32, J_s=55, k_ft=17000, k_rr=16000, c_ft=500, c_rr=1000,
              k_T=170000, c_T=500, p=1.5, b=0.7)


def eq26_direct(params, f, speed):
    """Independent solve of the paper's Eq. 26-29 for each frequency, written from the
    printed matrices (not from the model's state space)."""
    P = params
    a, b = P.p - P.b, P.b
    M = np.diag([P.m_s, P.J_s, P.m_ft, P.m_rr])
    C = np.array([[P.c_ft + P.c_rr, P.c_ft * a - P.c_rr * b, -P.c_ft, -P.c_rr],
                  [P.c_ft * a - P.c_rr * b, P.c_ft * a * a + P.c_rr * b * b, -P.c_ft * a, P.c_rr * b],
                  [-P.c_ft, -P.c_ft * a, P.c_ft + P.c_T, 0],
                  [-P.c_rr, P.c_rr * b, 0, P.c_rr + P.c_T]])
    K = np.array([[P.k_ft + P.k_rr, P.k_ft * a - P.k_rr * b, -P.k_ft, -P.k_rr],
                  [P.k_ft * a - P.k_rr * b, P.k_ft * a * a + P.k_rr * b * b, -P.k_ft * a, P.k_rr * b],
                  [-P.k_ft, -P.k_ft * a, P.k_ft + P.k_T, 0],
                  [-P.k_rr, P.k_rr * b, 0, P.k_rr + P.k_T]])
    out = []
    for fi in f:
        s = 2j * np.pi * fi
        tau = P.p / speed
        F = np.array([0, 0, P.k_T + s * P.c_T, (P.k_T + s * P.c_T) * np.exp(-tau * s)])
        X = np.linalg.solve(s * s * M + s * C + K, F)
        s_ft = X[0] + a * X[1] - X[2]  # Eq. 27
        s_rr = X[0] - b * X[1] - X[3]  # Eq. 28
        acc = s * s * X[0]
        out.append([s_ft, s_rr, acc, s * X[1], X[2], X[3]])
    return np.array(out).T


def test_defaults_are_table2():
    assert dataclasses.asdict(VehicleParams()) == pytest.approx(TABLE2)


@pytest.mark.parametrize("speed", [3.0, 15.0, 60.0])
def test_frequency_response_equals_eq26(speed):
    f = np.array([0.05, 0.5, 1.7, 2.8, 7.0, 12.0, 13.4, 25.0, 49.0])
    m = FullVehicleModel()
    H = m.frequency_response(f, speed)
    ref = eq26_direct(m.params, f, speed)
    np.testing.assert_allclose(H, ref, rtol=1e-9, atol=1e-14)


def test_matrices_symmetric_and_match_eq17_18():
    m = FullVehicleModel()
    for mat in (m.damping_matrix(), m.stiffness_matrix()):
        np.testing.assert_allclose(mat, mat.T)
    K = m.stiffness_matrix()
    assert K[0, 1] == pytest.approx(17000 * 0.8 - 16000 * 0.7)
    assert K[1, 1] == pytest.approx(17000 * 0.64 + 16000 * 0.49)
    assert K[1, 3] == pytest.approx(16000 * 0.7)


def test_undamped_modes_match_generalised_eigenproblem():
    """With (nearly) no damping, the modal frequencies are sqrt(eig(K, M)) / 2 pi."""
    p = dataclasses.replace(VehicleParams(), c_ft=1e-6, c_rr=1e-6, c_T=1e-6)
    m = FullVehicleModel(p)
    w2 = scipy.linalg.eigh(m.stiffness_matrix(), m.mass_matrix(), eigvals_only=True)
    ref = np.sort(np.sqrt(w2) / (2 * np.pi))
    got = np.sort([md.natural_frequency_hz for md in m.modes()])
    np.testing.assert_allclose(got, ref, rtol=1e-6)


def test_mode_names_and_ranges():
    modes = {md.name: md for md in FullVehicleModel().modes()}
    assert set(modes) == {"bounce", "pitch", "front wheel hop", "rear wheel hop"}
    # single-DOF estimates: sprung mass on both suspensions in series with tyres ~1.7 Hz,
    # wheel hop sqrt((k_T + k_s)/m_u) / 2 pi ~ 13.5 Hz (front) and 12.0 Hz (rear)
    assert 1.3 < modes["bounce"].natural_frequency_hz < 2.0
    assert modes["front wheel hop"].natural_frequency_hz == pytest.approx(
        np.sqrt((170000 + 17000) / 26) / (2 * np.pi), rel=0.05)
    assert modes["rear wheel hop"].natural_frequency_hz == pytest.approx(
        np.sqrt((170000 + 16000) / 32) / (2 * np.pi), rel=0.05)
    for md in modes.values():
        assert 0 < md.damping_ratio < 1


def test_low_frequency_limits():
    m = FullVehicleModel()
    f = np.array([1e-3, 2e-3])
    H = np.abs(m.frequency_response(f, 15.0))
    i = {o: k for k, o in enumerate(OUTPUTS)}
    # deflections and body acceleration vanish like f^2; wheels follow the road
    for o in ("s_ft", "s_rr", "acc_body"):
        assert np.log(H[i[o], 1] / H[i[o], 0]) / np.log(2) == pytest.approx(2.0, abs=1e-3)
    for o in ("z_ft", "z_rr"):
        assert H[i[o], 0] == pytest.approx(1.0, abs=1e-4)
    # pitch rate: the wheelbase delay makes a pitch angle ~ 2 pi f p/v / p; rate ~ f^2
    assert np.log(H[i["pitch_rate"], 1] / H[i["pitch_rate"], 0]) / np.log(2) == pytest.approx(2.0, abs=1e-3)


def test_state_space_matches_python_control():
    import control
    m = FullVehicleModel()
    sys = m.state_space()
    assert (sys.ninputs, sys.noutputs, sys.nstates) == (2, 6, 8)
    f = np.array([0.3, 3.0, 30.0])
    resp = control.frequency_response(sys, 2 * np.pi * f)
    np.testing.assert_allclose(np.asarray(resp.frdata), m.input_response(f), rtol=1e-10)


NAMES = ["m_s", "m_ft", "m_rr", "J_s", "k_ft", "k_rr", "c_ft", "c_rr", "k_T", "c_T"]


def plausible_or_none(**kw):
    try:
        return VehicleParams(**kw)
    except ValueError:
        return None


@settings(max_examples=60, deadline=None)
@given(factors=st.lists(st.floats(0.4, 2.5), min_size=10, max_size=10),
       p=st.floats(0.9, 2.2), frac=st.floats(0.25, 0.75))
def test_stable_for_any_plausible_parameters(factors, p, frac):
    """Table 2 scaled by 0.4-2.5 per parameter, any wheelbase and COG position: every
    vehicle the range checks admit has all poles in the left half-plane."""
    params = plausible_or_none(**{n: f * TABLE2[n] for n, f in zip(NAMES, factors)}, p=p, b=frac * p)
    assume(params is not None)
    poles = FullVehicleModel(params).poles()
    assert np.all(poles.real < 0)


@settings(max_examples=30, deadline=None)
@given(speed=st.floats(0.5, 100.0))
def test_constant_offset_gives_no_deflection(speed):
    m = FullVehicleModel()
    H0 = m.frequency_response([0.0], speed)
    assert abs(H0[0, 0]) < 1e-12 and abs(H0[1, 0]) < 1e-12
    # and the DC gain per input: a common offset on both wheels deflects nothing
    G0 = m.input_response([0.0])
    assert abs(G0[0, 0, 0] + G0[0, 1, 0]) < 1e-12


def test_transfer_stack_exact_and_linear():
    m = FullVehicleModel()
    f = np.linspace(0.0, 50.0, 501)
    speeds = np.arange(3.0, 61.0, 0.5)
    stack = m.transfer_stack(f, speeds)
    ref = np.abs(m.frequency_response(f, 17.3)[:2]) ** 2
    np.testing.assert_allclose(stack.magnitude_squared(f, 17.3, method="exact"), ref, rtol=1e-9)
    # on a grid speed, linear interpolation is exact too
    ref = np.abs(m.frequency_response(f, 20.0)[:2]) ** 2
    np.testing.assert_allclose(stack.magnitude_squared(f, 20.0), ref, rtol=1e-9)
    with pytest.raises(ValueError, match="outside the stack"):
        stack.magnitude_squared(f, 70.0)
    with pytest.raises(ValueError, match="method"):
        stack.magnitude_squared(f, 20.0, method="cubic")


@pytest.mark.parametrize("field,value", [("m_s", -1.0), ("k_T", 0.0), ("c_rr", float("nan")), ("b", 1.5), ("p", "x")])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        VehicleParams(**{field: value})


def test_from_toml(tmp_path):
    f = tmp_path / "v.toml"
    f.write_text("[vehicle]\nm_s = 300.0\nk_ft = 18000.0\n")
    p = VehicleParams.from_toml(f)
    assert p.m_s == 300.0 and p.k_ft == 18000.0 and p.m_ft == 26.0
    f.write_text("m_s = 300.0\nmass = 2\n")
    with pytest.raises(ValueError, match="unknown key.*mass"):
        VehicleParams.from_toml(f)


@pytest.mark.parametrize("speed", [0.0, -3.0, float("nan")])
def test_bad_speed(speed):
    with pytest.raises(ValueError, match="speed"):
        FullVehicleModel().frequency_response([1.0], speed)


def test_bad_frequency():
    with pytest.raises(ValueError, match="f_hz"):
        FullVehicleModel().frequency_response([-1.0], 10.0)


# -- physically plausible ranges (issue 12) ---------------------------------------------

def test_table2_and_the_test_vehicles_are_plausible():
    VehicleParams()
    for kw in ({"k_ft": 20000.0}, {"m_s": 233.0}, {"m_s": 383.0}, {"c_ft": 1e-6, "c_rr": 1e-6, "c_T": 1e-6}):
        VehicleParams(**kw)


@pytest.mark.parametrize("field,value,match", [
    ("m_s", 1e-9, r"VehicleParams.m_s: 1e-09 kg is outside the plausible range 50..800 kg \(sprung mass"),
    ("k_ft", 17.0, r"VehicleParams.k_ft: 17.0 N/m is outside the plausible range 2000..200000 N/m .*is it in N/mm\?"),
    ("k_rr", 16.0, r"k_rr: 16.0 N/m .*N/mm\?"),
    ("k_T", 170.0, r"k_T: 170.0 N/m .*N/mm\?"),
    ("c_rr", 1.0e6, r"c_rr: 1000000.0 N s/m is outside the plausible range > 0..20000 N s/m"),
    ("p", 1500.0, r"p: 1500.0 m is outside the plausible range 0.9..2.2 m \(wheelbase\); is it in mm\?"),
    ("J_s", 1e4, r"J_s: 10000.0 kg m\^2 is outside"),
    ("m_ft", 500.0, r"m_ft: 500.0 kg is outside the plausible range 3..80 kg"),
])
def test_implausible_parameter_names_value_range_and_unit(field, value, match):
    with pytest.raises(ValueError, match=match) as exc:
        VehicleParams(**{field: value})
    assert "\n" not in str(exc.value)


def test_derived_checks():
    # front load share: the COG almost over the rear axle
    with pytest.raises(ValueError, match=r"VehicleParams.b: front load share b/p = 0.2/1.5 m = 0.13 is outside 0.25"):
        VehicleParams(b=0.2)
    # radius of gyration sqrt(300 / 60) = 2.2 m: a pitch inertia for a bus
    with pytest.raises(ValueError, match=r"VehicleParams.J_s: 300.0 kg m\^2 gives a radius of gyration .*2.24 m"):
        VehicleParams(m_s=60.0, J_s=300.0)
    # damping ratio of the front corner 20000 / (2 sqrt(17000 * 283 * 0.7 / 1.5)) = 6.7
    with pytest.raises(ValueError, match=r"VehicleParams.c_ft: 20000.0 N s/m gives a damping ratio 6.67"):
        VehicleParams(c_ft=20000.0)
    # body bounce: stiff springs on a light body, sqrt((2 x 2e5) / 60) / 2 pi is about 13 Hz
    with pytest.raises(ValueError, match=r"VehicleParams: body (bounce|pitch) at .* Hz is outside 0.8..(3|4.5) Hz"):
        VehicleParams(m_s=60.0, J_s=10.0, k_ft=2e5, k_rr=2e5, k_T=1e6)
    # wheel hop: soft tyres on heavy wheels, sqrt((3e4 + 17000) / 80) / 2 pi = 3.9 Hz
    with pytest.raises(ValueError, match=r"VehicleParams: wheel hop at 3.\d+ Hz is outside 6..20 Hz"):
        VehicleParams(m_ft=80.0, m_rr=80.0, k_T=3e4)


@settings(max_examples=60, deadline=None)
@given(field=st.sampled_from(NAMES + ["p"]), exponent=st.sampled_from([-9, -3, 3, 6]))
def test_unit_mistakes_are_refused_and_named(field, exponent):
    """A parameter off by a unit factor (1e-3: N/mm taken as N/m; 1e3: g as kg...) is
    refused, and the message names it (or a derived check names the mode).  Damping
    has no lower bound (the undamped limit is admitted, see the eigenproblem test)."""
    assume(not (field.startswith("c_") and exponent < 0))
    value = TABLE2[field] * 10.0 ** exponent
    with pytest.raises(ValueError, match=rf"VehicleParams(\.{field}|: |\.b: )"):
        VehicleParams(**{field: value})


def _per_axle_state_space(m: FullVehicleModel, gain_front: float, gain_rear: float):
    """The model's state space (module docstring) rebuilt with the tyre stiffness k_T
    scaled per axle (c_T kept), as python-control sees it."""
    import control
    p = m.params
    M, Cm, K = m.mass_matrix(), m.damping_matrix(), m.stiffness_matrix().copy()
    ku, cu = m.input_matrices()
    ku = ku.copy()
    K[2, 2] += (gain_front - 1.0) * p.k_T
    K[3, 3] += (gain_rear - 1.0) * p.k_T
    ku[2, 0], ku[3, 1] = gain_front * p.k_T, gain_rear * p.k_T
    Mi = np.diag(1.0 / np.diag(M))
    G = Mi @ cu
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Mi @ K, -Mi @ Cm]])
    B = np.vstack([G, Mi @ (ku - Cm @ G)])
    C, D = np.zeros((6, 8)), np.zeros((6, 2))
    a, b = p.p - p.b, p.b
    C[0, [0, 1, 2]], C[1, [0, 1, 3]] = [1.0, a, -1.0], [1.0, -b, -1.0]
    C[2, :4], C[2, 4:] = -(Mi @ K)[0], -(Mi @ Cm)[0]
    D[2] = -(Mi @ Cm)[0] @ G + (Mi @ ku)[0]
    C[3, 5], C[4, 2], C[5, 3] = 1.0, 1.0, 1.0
    return control.ss(A, B, C, D)


def test_tyre_gain_response_against_python_control():
    """Per-axle tyre gains: the direct solve of the second-order system equals the
    state space with k_T scaled per axle (python-control), rear delayed by p / v; gains
    of 1 give frequency_response."""
    import control
    m = FullVehicleModel()
    f = np.array([0.0, 0.7, 2.0, 9.0, 14.0, 31.0])
    v = np.array([4.0, 12.0, 30.0])
    gf, gr = np.array([1.0, 0.55, 0.2]), np.array([1.0, 0.8, 0.35])
    H = m.tyre_gain_response(f, v, gf, gr)
    assert H.shape == (3, 6, f.size)
    def close(a, ref):  # relative to each output's largest value
        assert np.all(np.abs(a - ref) <= 1e-10 * np.abs(ref).max(axis=1, keepdims=True))

    close(H[0], m.frequency_response(f, 4.0))
    np.testing.assert_array_equal(m.tyre_gain_response(f, v, gf, gr, outputs=("z_rr", "s_ft")), H[:, [5, 0]])
    for i in (1, 2):
        G = np.asarray(control.frequency_response(_per_axle_state_space(m, gf[i], gr[i]), 2 * np.pi * f).frdata)
        close(H[i], G[:, 0, :] + G[:, 1, :] * np.exp(-2j * np.pi * f * m.params.p / v[i])[None, :])


def test_tyre_gain_response_extra_damping_is_the_model_with_more_damping():
    """Extra suspension damping (the seal friction's equivalent damper): the model built
    with c_ft + d_f and c_rr + d_r, on its own and beside per-axle tyre gains
    (python-control's state space of that model)."""
    import control
    import dataclasses
    m = FullVehicleModel()
    f = np.array([0.0, 0.9, 2.5, 11.0, 30.0])
    v = np.array([6.0, 25.0])
    df, dr = np.array([300.0, 4000.0]), np.array([150.0, 0.0])
    gf, gr = np.array([1.0, 0.4]), np.array([1.0, 0.7])
    H = m.tyre_gain_response(f, v, gf, gr, df, dr)
    for i in range(2):
        more = FullVehicleModel(dataclasses.replace(m.params, c_ft=m.params.c_ft + df[i], c_rr=m.params.c_rr + dr[i]))
        G = np.asarray(control.frequency_response(_per_axle_state_space(more, gf[i], gr[i]), 2 * np.pi * f).frdata)
        ref = G[:, 0, :] + G[:, 1, :] * np.exp(-2j * np.pi * f * m.params.p / v[i])[None, :]
        assert np.all(np.abs(H[i] - ref) <= 1e-10 * np.abs(ref).max(axis=1, keepdims=True))
    np.testing.assert_allclose(H[0], FullVehicleModel(dataclasses.replace(m.params, c_ft=800.0, c_rr=1150.0))
                               .frequency_response(f, 6.0), rtol=0, atol=1e-10 * np.abs(H[0]).max())


def test_tyre_gain_response_of_a_case_does_not_depend_on_the_others():
    """Bit for bit the same response for a case solved alone or among 240 (numpy's
    in-place work on large temporaries must not reach the last bit)."""
    m = FullVehicleModel()
    n = np.geomspace(0.011, 2.83, 81)
    v = np.linspace(5.0, 40.0, 240)
    g = np.linspace(0.2, 1.0, 240)
    H = m.tyre_gain_response(v[:, None] * n[None, :], v, g, g[::-1], 300 * g, 100 * g)
    for i in (0, 17, 239):
        one = m.tyre_gain_response(v[i] * n[None, :], v[i:i + 1], g[i:i + 1], g[::-1][i:i + 1], 300 * g[i:i + 1],
                                   100 * g[i:i + 1])
        assert np.array_equal(one[0], H[i])


@pytest.mark.parametrize("bad", [dict(speed=[0.0]), dict(gain_front=[0.0]), dict(gain_rear=[1.0, 1.0]),
                                 dict(damping_front=[-1.0]), dict(damping_rear=[np.nan]), dict(damping_front=[1.0, 2.0]),
                                 dict(outputs=("s_ft", "z_body")), dict(outputs=())])
def test_tyre_gain_response_refuses_bad_input(bad):
    kw = {**dict(speed=[10.0], gain_front=[1.0], gain_rear=[1.0]), **bad}
    with pytest.raises(ValueError):
        FullVehicleModel().tyre_gain_response(np.array([1.0, 2.0]), **kw)
