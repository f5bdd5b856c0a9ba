import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from propgc_env.impedance import impedance_torque, motor_torque


def test_impedance_torque_restores_towards_set_point():
    # Paper hip gains: K = 100 N·m/rad, D = 5 N·m·s/rad.
    tau = impedance_torque(
        q=[0.1, -0.2], qd=[0.0, 1.0], q_des=[0.0, 0.0], qd_des=[0.0, 0.0], kp=[100.0, 100.0],
        kd=[5.0, 5.0],
    )
    np.testing.assert_allclose(tau, [-10.0, 20.0 - 5.0])


def test_impedance_torque_is_minus_paper_eq1():
    rng = np.random.default_rng(0)
    q, qd, q_des, qd_des = rng.normal(size=(4, 7))
    kp, kd = rng.uniform(0.0, 200.0, size=(2, 7))
    paper_eq1 = kd * (qd - qd_des) + kp * (q - q_des)
    np.testing.assert_allclose(impedance_torque(q, qd, q_des, qd_des, kp, kd), -paper_eq1)


def test_impedance_torque_writes_into_out_buffer_and_leaves_inputs():
    q = np.array([0.5, 0.0])
    out = np.empty(2)
    result = impedance_torque(q, np.zeros(2), np.zeros(2), np.zeros(2), 2.0, 1.0, out=out)
    assert result is out
    np.testing.assert_allclose(out, [-1.0, 0.0])
    np.testing.assert_array_equal(q, [0.5, 0.0])


def test_impedance_torque_is_zero_at_the_set_point():
    q = np.array([0.3, -1.2, 2.0])
    qd = np.array([0.1, 0.0, -0.4])
    np.testing.assert_array_equal(impedance_torque(q, qd, q, qd, 1e3, 50.0), np.zeros(3))


def test_motor_torque_adds_gravity_compensation_then_clips():
    tau_m = motor_torque(
        tau_imp=[1.0, 50.0, -50.0, 3.0], tau_gc=[-20.0, 10.0, -10.0, 1e6],
        limit=[30.0, 30.0, 30.0, np.inf],
    )
    np.testing.assert_allclose(tau_m, [-19.0, 30.0, -30.0, 1e6 + 3.0])


@given(
    st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=8),
    st.floats(0.0, 1e3),
)
def test_motor_torque_never_exceeds_the_limit(values, limit):
    tau_imp = np.array(values)
    tau_m = motor_torque(tau_imp, 0.5 * tau_imp, np.full(tau_imp.shape, limit))
    assert np.all(np.abs(tau_m) <= limit)
    inside = np.abs(1.5 * tau_imp) <= limit
    np.testing.assert_allclose(tau_m[inside], 1.5 * tau_imp[inside], atol=1e-12)


