"""The stabilised estimator, ``proportional_blend``: the properties it keeps from the paper."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from propgc_env import estimation as est
from test_estimation import G, M, R_FEET, balanced_readings, check_balance


@settings(max_examples=100)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_blend_satisfies_force_and_moment_balance(seed, w):
    rng = np.random.default_rng(seed)
    F_s, T_s = rng.normal(size=(2, 3)) * 100, rng.normal(size=(2, 3)) * 10
    check_balance(*est.proportional_blend(F_s, T_s, M, G, R_FEET, weight=w))


def test_blend_ends_are_proportional_and_model_only():
    F_s, T_s = balanced_readings(np.random.default_rng(1))
    for a, b in zip(est.proportional_blend(F_s, T_s, M, G, R_FEET, weight=1.0), est.proportional(F_s, T_s, M, G, R_FEET)):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(est.proportional_blend(F_s, T_s, M, G, R_FEET, weight=0.0), est.model_only(M, G, R_FEET)):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_blend_ignores_a_common_scale_and_rotation_on_all_sensors():
    F_s, T_s = balanced_readings(np.random.default_rng(2))
    ref = est.proportional_blend(F_s, T_s, M, G, R_FEET, weight=0.6)
    for a, b in zip(est.proportional_blend(1.3 * F_s, 1.3 * T_s, M, G, R_FEET, weight=0.6), ref):
        np.testing.assert_allclose(a, b, atol=1e-9)


def test_blend_moves_less_than_proportional_under_one_scaled_sensor():
    F_s, T_s = balanced_readings(np.random.default_rng(3), internal=0.0)
    S = np.array([1.2, 1.0])[:, None]
    p0, p1 = est.proportional(F_s, T_s, M, G, R_FEET)[0], est.proportional(S * F_s, S * T_s, M, G, R_FEET)[0]
    b0 = est.proportional_blend(F_s, T_s, M, G, R_FEET, weight=0.5)[0]
    b1 = est.proportional_blend(S * F_s, S * T_s, M, G, R_FEET, weight=0.5)[0]
    np.testing.assert_allclose(b1 - b0, 0.5 * (p1 - p0), atol=1e-9)


@pytest.mark.parametrize("w", [-0.1, 1.5, float("nan")])
def test_blend_rejects_a_weight_outside_0_1(w):
    F_s, T_s = balanced_readings(np.random.default_rng(4))
    with pytest.raises(ValueError, match="weight"):
        est.proportional_blend(F_s, T_s, M, G, R_FEET, weight=w)


def test_the_blend_is_its_two_parts_mixed_for_any_number_of_limbs_in_contact():
    """``weight * proportional + (1 - weight) * model_only`` to the last bit, on one to four limbs
    with any of them out of contact: the compiled blend's allocation-free two-limb path (issue 18)
    and its SVD path for three or more."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        m = int(rng.integers(1, 5))
        F_s = rng.normal(0.0, 60.0, (m, 3)) + np.array([0.0, 0.0, 200.0])
        T_s = rng.normal(0.0, 8.0, (m, 3))
        r = rng.normal(0.0, 0.2, (m, 3)) + np.array([0.0, 0.0, -0.7])
        mask = rng.random(m) < 0.75
        w = float(rng.uniform())
        F, T = est.proportional_blend(F_s, T_s, M, G, r, mask, weight=w)
        F_p, T_p = est.proportional(F_s, T_s, M, G, r, mask)
        F_m, T_m = est.model_only(M, G, r, mask)
        assert np.array_equal(F, w * F_p + (1.0 - w) * F_m) and np.array_equal(T, w * T_p + (1.0 - w) * T_m)
