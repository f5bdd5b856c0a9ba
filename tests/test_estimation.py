"""The estimators' stated properties (the paper's and our own: balance, scale invariance, fallbacks), on synthetic data."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from propgc_env import contacts, estimation as est

pytestmark = pytest.mark.kernels      # also run under NUMBA_BOUNDSCHECK=1 (.ci/run)

G = np.array([0.0, 0.0, -9.81])
M = 38.0
# Two feet 0.2 m apart, sensors 0.7 m below and 2 cm behind the COM (base frame).
R_FEET = np.array([[-0.02, -0.1, -0.7], [-0.02, 0.1, -0.7]])


def balanced_readings(rng, internal=20.0):
    """Sensor wrenches that balance the model exactly (Eq. 8 and 11) plus internal forces."""
    share = rng.uniform(0.2, 0.8)
    F = np.outer([share, 1 - share], -M * G)
    f_int = rng.normal(size=3) * internal          # equal and opposite: sums to zero
    F += np.array([f_int, -f_int])
    T = rng.normal(size=(2, 3)) * 5.0
    T[1] = -np.cross(R_FEET, F).sum(axis=0) - T[0]  # close Eq. 11
    return F, T


def check_balance(F, T, mass=M):
    np.testing.assert_allclose(F.sum(axis=0), -mass * G, atol=1e-9)                      # Eq. 8
    np.testing.assert_allclose((T + np.cross(R_FEET, F)).sum(axis=0), 0.0, atol=1e-9)   # Eq. 11


vec3 = arrays(float, 3, elements=st.floats(-1e3, 1e3))


@given(vec3)
def test_rotation_takes_phi_onto_e_hat(phi):
    R = est.rotation_onto_e_hat(phi)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    if np.linalg.norm(phi) > 1e-9:
        np.testing.assert_allclose(R @ phi, np.linalg.norm(phi) * est.E_HAT, atol=1e-9 * (1 + np.linalg.norm(phi)))


def test_rotation_edge_cases_zero_and_antiparallel():
    np.testing.assert_array_equal(est.rotation_onto_e_hat(np.zeros(3)), np.eye(3))
    np.testing.assert_allclose(est.rotation_onto_e_hat(est.E_HAT * 5.0), np.eye(3), atol=1e-15)
    R = est.rotation_onto_e_hat(-est.E_HAT * 2.0)
    np.testing.assert_allclose(R @ (-est.E_HAT * 2.0), 2.0 * est.E_HAT, atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)


@settings(max_examples=200)
@given(st.integers(0, 2**32 - 1))
def test_proportional_satisfies_force_and_moment_balance(seed):
    rng = np.random.default_rng(seed)
    F_s, T_s = rng.normal(size=(2, 3)) * 100, rng.normal(size=(2, 3)) * 10
    F, T = est.proportional(F_s, T_s, M, G, R_FEET)
    check_balance(F, T)


@settings(max_examples=100)
@given(st.integers(0, 2**32 - 1), st.floats(0.05, 20.0))
def test_proportional_ignores_common_scale(seed, scale):
    F_s, T_s = balanced_readings(np.random.default_rng(seed))
    F_s, T_s = F_s * 1.1, T_s * 0.9       # readings off the model, as real sensors are
    F1, T1 = est.proportional(F_s, T_s, M, G, R_FEET)
    F2, T2 = est.proportional(scale * F_s, scale * T_s, M, G, R_FEET)
    np.testing.assert_allclose(F2, F1, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(T2, T1, rtol=1e-10, atol=1e-9)


@given(st.integers(0, 2**32 - 1))
def test_proportional_returns_readings_that_already_balance(seed):
    F_s, T_s = balanced_readings(np.random.default_rng(seed))
    F, T = est.proportional(F_s, T_s, M, G, R_FEET)
    np.testing.assert_allclose(F, F_s, atol=1e-9)
    np.testing.assert_allclose(T, T_s, atol=1e-8)
    F_d, T_d = est.direct(F_s, T_s)
    np.testing.assert_array_equal(F_d, F_s)


def test_one_sensor_scaled_moves_proportional_forces_less_than_direct():
    """Forces only: with arbitrary synthetic torques the torque split can amplify an error
    (the realistic case, on tau_gc of a standing robot, is in test_mujoco_oracle.py)."""
    F_s, T_s = balanced_readings(np.random.default_rng(1), internal=5.0)
    F_bad = F_s.copy()
    F_bad[0] *= 1.2
    F_p, _ = est.proportional(F_bad, T_s, M, G, R_FEET)
    assert np.abs(F_p - F_s).max() < 0.6 * np.abs(F_bad - F_s).max()


def test_foot_in_the_air_takes_no_load_and_the_other_takes_all():
    F_s, T_s = balanced_readings(np.random.default_rng(2))
    F, T = est.proportional(F_s, T_s, M, G, R_FEET, in_contact=np.array([True, False]))
    np.testing.assert_array_equal(F[1], 0.0)
    np.testing.assert_array_equal(T[1], 0.0)
    np.testing.assert_allclose(F[0], -M * G, atol=1e-9)
    np.testing.assert_allclose(T[0], -np.cross(R_FEET[0], F[0]), atol=1e-9)


def test_no_contact_gives_zero_wrenches():
    F, T = est.proportional(np.ones((2, 3)), np.ones((2, 3)), M, G, R_FEET, in_contact=np.zeros(2, bool))
    assert not F.any() and not T.any()


def test_zero_readings_fall_back_to_equal_shares():
    F, T = est.proportional(np.zeros((2, 3)), np.zeros((2, 3)), M, G, R_FEET)
    assert np.isfinite(F).all() and np.isfinite(T).all()
    np.testing.assert_allclose(F, np.outer([0.5, 0.5], -M * G), atol=1e-9)
    check_balance(F, T)


@settings(max_examples=200)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1e-6))
def test_near_zero_denominators_stay_bounded_and_balanced(seed, eps):
    """Torques equal and opposite (their sum ~0) on every axis: Eq. 13's denominator vanishes."""
    rng = np.random.default_rng(seed)
    F_s, _ = balanced_readings(rng)
    t = rng.normal(size=3) * 10
    T_s = np.array([t, -t + eps])
    F, T = est.proportional(F_s, T_s, M, G, R_FEET)
    check_balance(F, T)
    T_diff = np.abs(-np.cross(R_FEET, F).sum(axis=0)).max()
    assert np.abs(T).max() <= math.sqrt(3) * T_diff * (1 + 1 / est.DEFAULT_MIN_RATIO) + 1e-9


bad = st.sampled_from([np.nan, np.inf, -np.inf])


@given(bad, st.integers(0, 5), st.sampled_from(["F", "T", "r", "g"]))
def test_non_finite_input_raises_a_clear_error(value, k, which):
    F_s, T_s = balanced_readings(np.random.default_rng(0))
    r, g = R_FEET.copy(), G.copy()
    arr = {"F": F_s, "T": T_s, "r": r, "g": g}[which]
    arr.flat[k % arr.size] = value
    with pytest.raises(ValueError, match="non-finite"):
        est.proportional(F_s, T_s, M, g, r)


@pytest.mark.parametrize("shape", [(3,), (2, 2), (0, 3), (2, 3, 1)])
def test_wrong_shapes_raise(shape):
    with pytest.raises(ValueError, match="shape"):
        est.proportional(np.zeros(shape), np.zeros(shape), M, G, R_FEET)
    with pytest.raises(ValueError, match="shape"):
        est.direct(np.zeros(shape), np.zeros((2, 3)))


@pytest.mark.parametrize("kwargs", [dict(supported_mass=-1.0), dict(supported_mass=np.nan),
                                    dict(mass_scale=-0.1), dict(min_ratio=0.0), dict(gravity=np.zeros(3))])
def test_bad_parameters_raise(kwargs):
    F_s, T_s = balanced_readings(np.random.default_rng(0))
    args = dict(supported_mass=M, gravity=G, com_to_sensor=R_FEET) | kwargs
    with pytest.raises(ValueError):
        est.proportional(F_s, T_s, **args)


def test_mass_scale_scales_the_estimated_load():
    F_s, T_s = balanced_readings(np.random.default_rng(3))
    F, T = est.proportional(F_s, T_s, M, G, R_FEET, mass_scale=0.4)
    check_balance(F, T, mass=0.4 * M)


def test_model_only_is_the_lever_rule_and_balances():
    F, T = est.model_only(M, G, R_FEET)
    np.testing.assert_allclose(F, np.outer([0.5, 0.5], -M * G), atol=1e-9)
    check_balance(F, T)
    r = R_FEET + np.array([0.0, 0.05, 0.0])           # COM 5 cm towards the right foot
    F, _ = est.model_only(M, G, r)
    np.testing.assert_allclose(F[:, 2] / (M * 9.81), [0.75, 0.25], atol=1e-9)


def _lever_system(P: np.ndarray) -> np.ndarray:
    A = np.zeros((4, P.shape[1]))
    A[0], A[1:] = 1.0, P
    return A


def test_the_two_limb_lever_shares_are_pinvs_without_the_svd():
    """The closed form of model_only_kernel's two-limb least squares (issue 18): equal to numpy's
    pinv to 1e-12 relative wherever A is not ill-conditioned (cond < 1e4: feet at least a few
    mm apart), and closer than pinv to the exact rational solution; one and three limbs too;
    coincident sensors give pinv's minimum-norm split."""
    from fractions import Fraction

    rng = np.random.default_rng(0)
    b = np.array([1.0, 0.0, 0.0, 0.0])
    for k in (1, 2, 3):
        for _ in range(2000):
            A = _lever_system(rng.normal(scale=rng.choice([0.01, 0.1, 1.0]), size=(3, k)))
            if np.linalg.cond(A) >= 1e4:
                continue
            ref = np.linalg.pinv(A) @ b
            np.testing.assert_allclose(est._lever_shares(A), ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    for _ in range(200):                                  # exact: the normal equations in rationals
        A = _lever_system(rng.normal(scale=0.1, size=(3, 2)))
        p1, p2 = ([Fraction(float(x)) for x in A[1:, j]] for j in (0, 1))
        a, c = sum(x * x for x in p1), sum(x * x for x in p2)
        ab = sum(x * y for x, y in zip(p1, p2))
        det = (1 + a) * (1 + c) - (1 + ab) ** 2
        exact = np.array([float((c - ab) / det), float((a - ab) / det)])
        assert np.abs(est._lever_shares(A) - exact).max() <= 1e-14 * np.abs(exact).max()
    same = _lever_system(np.array([[0.03, 0.03], [0.09, 0.09], [-0.7, -0.7]]))
    np.testing.assert_allclose(est._lever_shares(same), np.linalg.pinv(same) @ b, rtol=1e-12)


def test_model_only_ignores_internal_forces_that_the_sensors_see():
    F_s, T_s = balanced_readings(np.random.default_rng(4), internal=30.0)
    F, _ = est.model_only(M, G, R_FEET)
    assert np.abs(F[:, :2]).max() < 1e-9 < np.abs(F_s[:, :2]).max()


def test_contact_detector_has_hysteresis_and_ignores_pulling_and_nan():
    det = contacts.ContactDetector(2, on_force=20.0, off_force=10.0)
    up = lambda fz: np.array([[0, 0, fz[0]], [0, 0, fz[1]]], float)
    assert det.update(up([25, 15]), G).tolist() == [True, False]
    assert det.update(up([15, 15]), G).tolist() == [True, False]     # between thresholds: keeps
    assert det.update(up([5, -300]), G).tolist() == [False, False]   # pushing up on something
    det.update(up([25, 25]), G)
    assert det.update(up([np.nan, 5]), G).tolist() == [True, False]  # NaN keeps the state
    with pytest.raises(ValueError):
        contacts.ContactDetector(2, on_force=5.0, off_force=10.0)


def test_startup_mass_scale_ramps_smoothly_from_40_to_100_percent():
    s = [est.startup_mass_scale(t, 1.0, 3.0) for t in np.linspace(0, 4, 401)]
    assert s[0] == pytest.approx(0.4) and s[-1] == pytest.approx(1.0)
    assert np.all(np.diff(s) >= 0)
    assert max(np.abs(np.diff(s))) < 0.01          # no jump
    with pytest.raises(ValueError):
        est.startup_mass_scale(0.0, 2.0, 1.0)
