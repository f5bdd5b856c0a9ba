import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from propgc_env.faults import (
    PAPER_CASES,
    Bias,
    Dropout,
    FaultChain,
    GaussianNoise,
    Latency,
    Rotation,
    Saturation,
    Scale,
    UniformNoise,
    make_fault,
    paper_case,
    rotation_matrix,
)

pytestmark = pytest.mark.kernels      # also run under NUMBA_BOUNDSCHECK=1 (.ci/run)

wrenches = arrays(float, (2, 3), elements=st.floats(-1e3, 1e3))
angles = st.floats(-np.pi, np.pi)


def reading(m=2, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 100.0, size=(m, 3)), rng.normal(0.0, 10.0, size=(m, 3))


def test_apply_never_mutates_its_inputs():
    F, T = reading()
    F0, T0 = F.copy(), T.copy()
    rng = np.random.default_rng(1)
    for fault in [
        UniformNoise(1.0, 1.0), GaussianNoise(1.0, 1.0), Rotation(0.1, 0.2, 0.3), Scale(2.0),
        Bias([1, 2, 3], [4, 5, 6]), Dropout(1.0, "nan"), Latency(1), Saturation(1.0, 1.0),
        FaultChain([]),
    ]:
        F1, T1 = fault.apply(F, T, rng)
        assert F1 is not F and T1 is not T
        np.testing.assert_array_equal(F, F0)
        np.testing.assert_array_equal(T, T0)


def test_scale_fault_multiplies_force_and_torque_of_its_sensors_only():
    F, T = reading(m=3)
    F1, T1 = Scale(1.2, sensors=(1,)).apply(F, T, np.random.default_rng(0))
    np.testing.assert_allclose(F1[1], 1.2 * F[1])
    np.testing.assert_allclose(T1[1], 1.2 * T[1])
    np.testing.assert_array_equal(F1[[0, 2]], F[[0, 2]])
    np.testing.assert_array_equal(T1[[0, 2]], T[[0, 2]])


@given(wrenches, wrenches, st.floats(0.1, 10.0))
def test_scale_on_all_sensors_is_a_common_scale(F, T, factor):
    F1, T1 = Scale(factor).apply(F, T, np.random.default_rng(0))
    np.testing.assert_allclose(F1, factor * F)
    np.testing.assert_allclose(T1, factor * T)


@given(wrenches, wrenches, angles, angles, angles)
def test_rotation_preserves_the_norm_of_force_and_torque(F, T, roll, pitch, yaw):
    F1, T1 = Rotation(roll, pitch, yaw).apply(F, T, np.random.default_rng(0))
    np.testing.assert_allclose(np.linalg.norm(F1, axis=1), np.linalg.norm(F, axis=1), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(T1, axis=1), np.linalg.norm(T, axis=1), atol=1e-9)


def test_rotation_matrix_is_rz_ry_rx():
    a = np.pi / 2
    # Rx(90°) takes y to z, Ry(90°) takes z to x, Rz(90°) takes x to y.
    np.testing.assert_allclose(rotation_matrix(a, 0, 0) @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(rotation_matrix(0, a, 0) @ [0, 0, 1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rotation_matrix(0, 0, a) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    # Roll first, then pitch, then yaw: y -> z -> x -> y.
    np.testing.assert_allclose(rotation_matrix(a, a, a) @ [0, 1, 0], [0, 1, 0], atol=1e-12)


def test_rotation_applies_r_to_each_sensor_row():
    F, T = reading()
    R = rotation_matrix(0.1, -0.2, 0.3)
    F1, T1 = Rotation(0.1, -0.2, 0.3, sensors=(0,)).apply(F, T, np.random.default_rng(0))
    np.testing.assert_allclose(F1[0], R @ F[0])
    np.testing.assert_allclose(T1[0], R @ T[0])
    np.testing.assert_array_equal(F1[1], F[1])


def test_bias_adds_constant_offsets():
    F, T = np.zeros((2, 3)), np.ones((2, 3))
    F1, T1 = Bias(force=[1.0, 2.0, 3.0], torque=[0.0, 0.0, -1.0], sensors=[1]).apply(
        F, T, np.random.default_rng(0)
    )
    np.testing.assert_array_equal(F1, [[0, 0, 0], [1, 2, 3]])
    np.testing.assert_array_equal(T1, [[1, 1, 1], [1, 1, 0]])


def test_uniform_noise_stays_within_half_peak_to_peak_with_zero_mean():
    fault = UniformNoise(20.0, 3.0)
    rng = np.random.default_rng(42)
    F, T = np.full((2, 3), 100.0), np.full((2, 3), -5.0)
    samples = [fault.apply(F, T, rng) for _ in range(5000)]
    dF = np.array([s[0] for s in samples]) - F
    dT = np.array([s[1] for s in samples]) - T
    assert np.all(np.abs(dF) <= 10.0) and np.all(np.abs(dT) <= 1.5)
    assert dF.max() > 9.9 and dF.min() < -9.9  # the full range is used
    # Standard error of the mean of U(-a, a) over N samples: a / sqrt(3 N).
    np.testing.assert_allclose(dF.mean(axis=0), 0.0, atol=5 * 10.0 / np.sqrt(3 * 5000))
    np.testing.assert_allclose(dT.mean(axis=0), 0.0, atol=5 * 1.5 / np.sqrt(3 * 5000))


def test_gaussian_noise_has_the_requested_std():
    fault = GaussianNoise(force_std=4.0, torque_std=0.5)
    rng = np.random.default_rng(7)
    samples = [fault.apply(np.zeros((2, 3)), np.zeros((2, 3)), rng) for _ in range(4000)]
    F = np.array([s[0] for s in samples])
    T = np.array([s[1] for s in samples])
    np.testing.assert_allclose(F.std(), 4.0, rtol=0.03)
    np.testing.assert_allclose(T.std(), 0.5, rtol=0.03)
    np.testing.assert_allclose(F.mean(), 0.0, atol=0.1)


def test_dropout_with_probability_one_gives_all_nan():
    F, T = reading(m=3)
    F1, T1 = Dropout(1.0, "nan").apply(F, T, np.random.default_rng(0))
    assert np.all(np.isnan(F1)) and np.all(np.isnan(T1))


def test_dropout_zero_drops_whole_sensors_at_the_given_rate():
    fault = Dropout(0.3, "zero", sensors=(0, 1))
    rng = np.random.default_rng(3)
    F, T = np.ones((3, 3)), np.ones((3, 3))
    dropped = []
    for _ in range(4000):
        F1, T1 = fault.apply(F, T, rng)
        zero_f = np.all(F1 == 0.0, axis=1)
        # A sensor reads all zeros in F and T together, or is untouched.
        np.testing.assert_array_equal(zero_f, np.all(T1 == 0.0, axis=1))
        assert np.all((F1 == 0.0) | (F1 == 1.0))
        dropped.append(zero_f)
    rate = np.mean(dropped, axis=0)
    np.testing.assert_allclose(rate[:2], 0.3, atol=0.03)
    assert rate[2] == 0.0


def test_dropout_with_probability_zero_is_the_identity():
    F, T = reading()
    F1, T1 = Dropout(0.0).apply(F, T, np.random.default_rng(0))
    np.testing.assert_array_equal(F1, F)
    np.testing.assert_array_equal(T1, T)


@settings(max_examples=30)
@given(st.integers(0, 6), st.integers(1, 20))
def test_latency_returns_the_kth_previous_reading(k, n_calls):
    fault = Latency(k)
    fault.reset(np.random.default_rng(0))
    rng = np.random.default_rng(0)
    readings = [(np.full((2, 3), float(i)), np.full((2, 3), -float(i))) for i in range(n_calls)]
    for i, (F, T) in enumerate(readings):
        F1, T1 = fault.apply(F, T, rng)
        expected = max(i - k, 0)  # the first reading until k readings have passed
        np.testing.assert_array_equal(F1, readings[expected][0])
        np.testing.assert_array_equal(T1, readings[expected][1])


def test_latency_reset_clears_the_buffer():
    fault = Latency(2)
    rng = np.random.default_rng(0)
    for i in range(5):
        fault.apply(np.full((1, 3), float(i)), np.zeros((1, 3)), rng)
    fault.reset(rng)
    F1, _ = fault.apply(np.full((1, 3), 9.0), np.zeros((1, 3)), rng)
    np.testing.assert_array_equal(F1, np.full((1, 3), 9.0))


def test_latency_delays_only_its_sensors():
    fault = Latency(1, sensors=(1,))
    rng = np.random.default_rng(0)
    fault.apply(np.zeros((2, 3)), np.zeros((2, 3)), rng)
    F1, _ = fault.apply(np.ones((2, 3)), np.ones((2, 3)), rng)
    np.testing.assert_array_equal(F1, [[1, 1, 1], [0, 0, 0]])


def test_saturation_clips_each_component():
    F = np.array([[500.0, -500.0, 10.0]])
    T = np.array([[-30.0, 5.0, 30.0]])
    F1, T1 = Saturation(force_limit=400.0, torque_limit=20.0).apply(F, T, np.random.default_rng(0))
    np.testing.assert_array_equal(F1, [[400.0, -400.0, 10.0]])
    np.testing.assert_array_equal(T1, [[-20.0, 5.0, 20.0]])


def test_empty_chain_is_the_identity():
    F, T = reading()
    F1, T1 = FaultChain([]).apply(F, T, np.random.default_rng(0))
    np.testing.assert_array_equal(F1, F)
    np.testing.assert_array_equal(T1, T)


def test_chain_applies_faults_in_order():
    F, T = np.ones((1, 3)), np.ones((1, 3))
    rng = np.random.default_rng(0)
    bias = Bias(force=[1.0, 1.0, 1.0])
    F1, _ = FaultChain([Scale(3.0), bias]).apply(F, T, rng)
    F2, _ = FaultChain([bias, Scale(3.0)]).apply(F, T, rng)
    np.testing.assert_array_equal(F1, [[4.0, 4.0, 4.0]])
    np.testing.assert_array_equal(F2, [[6.0, 6.0, 6.0]])


def make_chain():
    return FaultChain(
        [
            Latency(2),
            UniformNoise(20.0, 3.0),
            GaussianNoise(1.0, 0.1, sensors=(0,)),
            Rotation(0.1, 0.1, 0.1, sensors=(1,)),
            Dropout(0.2, "nan"),
        ]
    )


def run_chain(seed):
    chain = make_chain()
    rng = np.random.default_rng(seed)
    chain.reset(rng)
    F, T = reading()
    return np.array([np.concatenate(chain.apply(F + i, T - i, rng)) for i in range(50)])


def test_chain_with_same_seed_is_bit_identical_across_runs():
    a, b = run_chain(123), run_chain(123)
    assert a.tobytes() == b.tobytes()
    assert run_chain(124).tobytes() != a.tobytes()


def test_paper_noise_case_adds_uniform_noise_of_20n_and_3nm_peak_to_peak_on_all_sensors():
    rng = np.random.default_rng(0)
    chain = paper_case("noise")
    F, T = np.zeros((2, 3)), np.zeros((2, 3))
    samples = [chain.apply(F, T, rng) for _ in range(2000)]
    dF = np.array([s[0] for s in samples])
    dT = np.array([s[1] for s in samples])
    np.testing.assert_allclose(dF.max(axis=0), 10.0, atol=0.1)
    np.testing.assert_allclose(dF.min(axis=0), -10.0, atol=0.1)
    np.testing.assert_allclose(dT.max(axis=0), 1.5, atol=0.02)
    np.testing.assert_allclose(dT.min(axis=0), -1.5, atol=0.02)


@pytest.mark.parametrize(("name", "sign"), [("rotation", 1.0), ("rotation_neg", -1.0)])
def test_paper_rotation_cases_rotate_only_the_right_sensor_by_5_degrees(name, sign):
    F, T = reading()
    a = sign * np.deg2rad(5.0)
    R = rotation_matrix(a, a, a)
    F1, T1 = paper_case(name, right_index=1).apply(F, T, np.random.default_rng(0))
    np.testing.assert_allclose(F1[1], R @ F[1])
    np.testing.assert_allclose(T1[1], R @ T[1])
    np.testing.assert_array_equal(F1[0], F[0])
    np.testing.assert_array_equal(T1[0], T[0])


def test_paper_scaling_cases_scale_right_sensor_or_all_sensors_by_1_2():
    F, T = reading()
    rng = np.random.default_rng(0)
    F1, T1 = paper_case("scaling", right_index=0).apply(F, T, rng)
    np.testing.assert_allclose(F1, [1.2 * F[0], F[1]])
    np.testing.assert_allclose(T1, [1.2 * T[0], T[1]])
    F2, T2 = paper_case("common_scaling").apply(F, T, rng)
    np.testing.assert_allclose(F2, 1.2 * F)
    np.testing.assert_allclose(T2, 1.2 * T)


def test_paper_baseline_is_the_identity_and_all_cases_build():
    F, T = reading()
    F1, T1 = paper_case("baseline").apply(F, T, np.random.default_rng(0))
    np.testing.assert_array_equal(F1, F)
    np.testing.assert_array_equal(T1, T)
    assert [type(paper_case(name)) for name in PAPER_CASES] == [FaultChain] * len(PAPER_CASES)
    with pytest.raises(ValueError, match="no_such_case"):
        paper_case("no_such_case")


def test_make_fault_builds_the_named_kind_from_yaml_style_params():
    fault = make_fault("rotation", roll=0.1, pitch=0.0, yaw=0.0, sensors=[1])
    assert isinstance(fault, Rotation) and fault.sensors == (1,)
    assert make_fault("latency", samples=3).samples == 3
    F1, T1 = make_fault("bias", force=[1, 0, 0]).apply(
        np.zeros((1, 3)), np.zeros((1, 3)), np.random.default_rng(0)
    )
    np.testing.assert_array_equal(F1, [[1.0, 0.0, 0.0]])
    np.testing.assert_array_equal(T1, np.zeros((1, 3)))


def test_make_fault_rejects_unknown_kind_with_a_message_naming_it():
    with pytest.raises(ValueError, match="'gremlins'"):
        make_fault("gremlins", amount=1.0)


def test_make_fault_rejects_unknown_and_missing_parameters_by_name():
    with pytest.raises(ValueError, match="force_std"):
        make_fault("uniform_noise", force_pp=1.0, torque_pp=1.0, force_std=2.0)
    with pytest.raises(ValueError, match="torque_pp"):
        make_fault("uniform_noise", force_pp=1.0)
    with pytest.raises(ValueError, match="_rows"):
        make_fault("scale", factor=1.0, _rows=None)


@pytest.mark.parametrize(
    ("kind", "params", "field"),
    [
        ("uniform_noise", {"force_pp": -1.0, "torque_pp": 1.0}, "force_pp"),
        ("gaussian_noise", {"force_std": 1.0, "torque_std": np.nan}, "torque_std"),
        ("dropout", {"probability": 1.5}, "probability"),
        ("dropout", {"probability": -0.1}, "probability"),
        ("dropout", {"probability": 0.5, "value": "garbage"}, "value"),
        ("latency", {"samples": 2.5}, "samples"),
        ("latency", {"samples": -1}, "samples"),
        ("saturation", {"force_limit": 0.0, "torque_limit": 1.0}, "force_limit"),
        ("rotation", {"roll": np.inf, "pitch": 0.0, "yaw": 0.0}, "roll"),
        ("bias", {"force": [1.0, 2.0]}, "force"),
        ("scale", {"factor": 1.0, "sensors": (0, 0)}, "sensors"),
        ("scale", {"factor": 1.0, "sensors": (-1,)}, "sensors"),
    ],
)
def test_make_fault_rejects_out_of_range_parameters_naming_them(kind, params, field):
    with pytest.raises(ValueError, match=field):
        make_fault(kind, **params)


def test_chain_rejects_what_is_not_a_sensor_fault():
    with pytest.raises(TypeError, match="SensorFault"):
        FaultChain([lambda F, T, rng: (F, T)])


def test_sensors_beyond_the_reading_are_named():
    with pytest.raises(ValueError, match="out of range"):
        Scale(2.0, sensors=(2,)).apply(np.ones((2, 3)), np.ones((2, 3)), np.random.default_rng(0))


def test_nested_chains_flatten_and_keep_their_order():
    F, T = np.ones((1, 3)), np.ones((1, 3))
    inner = FaultChain([Scale(3.0), Bias(force=[1.0, 1.0, 1.0])])
    F1, _ = FaultChain([inner, Scale(2.0)]).apply(F, T, np.random.default_rng(0))
    np.testing.assert_array_equal(F1, [[8.0, 8.0, 8.0]])


def test_a_chain_draws_its_noise_from_the_generator_in_member_order():
    """One standard-normal draw per sample, each member's F rows then its T rows."""
    F, T = np.zeros((2, 3)), np.zeros((2, 3))
    chain = FaultChain([GaussianNoise(2.0, 0.5, sensors=(1,)), GaussianNoise(1.0, 3.0)])
    F1, T1 = chain.apply(F, T, np.random.default_rng(3))
    z = np.random.default_rng(3).standard_normal(3 + 3 + 6 + 6)
    np.testing.assert_array_equal(F1[1], 2.0 * z[0:3] + 1.0 * z[9:12])
    np.testing.assert_array_equal(T1[1], 0.5 * z[3:6] + 3.0 * z[15:18])
    np.testing.assert_array_equal(F1[0], 1.0 * z[6:9])


def test_readings_of_the_wrong_shape_are_an_error():
    with pytest.raises(ValueError, match=r"\(m, 3\)"):
        GaussianNoise(1.0, 1.0).apply(np.ones((2, 2)), np.ones((2, 2)), np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"\(m, 3\)"):
        FaultChain([]).apply(np.ones((2, 3)), np.ones((1, 3)), np.random.default_rng(0))
