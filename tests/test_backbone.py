"""``Backbone.update`` (the env's compiled 200 Hz tick) against the readable path it replaces,
``sense`` then ``estimate`` on ``sim.read``, and its behaviour on bad states."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from propgc_env import robots, sim
from propgc_env.controller import Backbone, apply_torque
from propgc_env.standing import settle
from propgc_env.faults import (Bias, Dropout, FaultChain, GaussianNoise, Latency, Rotation, Saturation, Scale,
                               UniformNoise)


pytestmark = pytest.mark.kernels      # also run under NUMBA_BOUNDSCHECK=1 (.ci/run)

def every_fault() -> FaultChain:
    return FaultChain([
        Latency(2),
        UniformNoise(20.0, 3.0),
        GaussianNoise(5.0, 0.5, sensors=(0,)),
        Rotation(0.1, -0.05, 0.08, sensors=(1,)),
        Scale(1.2, sensors=(0,)),
        Bias([3.0, -2.0, 1.0], [0.1, 0.2, -0.3]),
        Dropout(0.2, "nan"),
        Saturation(300.0, 30.0, sensors=(1,)),
    ])


@pytest.fixture(scope="module")
def standing():
    robot = robots.load("hrp4_class")
    return robot, settle(robot, 1.0)


@pytest.mark.parametrize("estimator, mass_scale, band, hold", [
    ("proportional", 1.0, None, None), ("proportional", 0.7, None, None), ("direct", 1.0, None, None),
    ("proportional_blend", 1.0, (0.25, 30.0), None), ("proportional", 0.7, (1.0, 5.0), None),
    ("proportional_blend", 1.0, (0.25, 30.0), 3.2e-4), ("none", 1.0, None, None)])
def test_update_equals_sense_then_estimate_through_every_fault_kind(standing, estimator, mass_scale, band, hold):
    """With a direct band the readable path is sense, estimate, then apply_direct_band. The hold
    case's 3.2e-4 rad is just above the settled soles' tilt (2.9e-4), so the shoves hold it on some ticks only."""
    robot, settled = standing
    m = robot.model
    data = mujoco.MjData(m)
    mujoco.mj_copyData(data, m, settled)
    fast = Backbone(robot, estimator, faults=every_fault(), direct_band_hz=band, rate_hz=1000.0, band_hold_tilt=hold)
    slow = Backbone(robot, estimator, faults=every_fault(), direct_band_hz=band, rate_hz=1000.0, band_hold_tilt=hold)
    held = []
    fast.reset(np.random.default_rng(7), data)
    slow.reset(np.random.default_rng(7), data)
    fast.mass_scale = slow.mass_scale = mass_scale
    for tick in range(300):
        if tick % 50 == 10:                       # sideways shoves: load moves between the feet
            data.xfrc_applied[robot.model.nbody - 1, :3] = (0.0, 40.0 * (-1) ** (tick // 50), 0.0)
        elif tick % 50 == 20:
            data.xfrc_applied[:] = 0.0
        r = sim.read(m, data, slow.idx)
        F, T = slow.sense(r)
        expect = slow.apply_direct_band(r, slow.estimate(r, F, T))
        tau = fast.update(data)
        got = fast.latest()
        np.testing.assert_array_equal(got.in_contact, expect.in_contact)
        np.testing.assert_array_equal(got.F_s, expect.F_s)       # faulted and held: identical draws
        np.testing.assert_array_equal(got.T_s, expect.T_s)
        np.testing.assert_allclose(got.F, expect.F, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got.T, expect.T, rtol=0, atol=1e-9)
        np.testing.assert_allclose(tau, expect.tau_gc, rtol=0, atol=1e-9)
        np.testing.assert_allclose(fast.band_state, slow.band_state, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(fast.band_hold, slow.band_hold)
        held.append(fast.band_hold.any())
        np.testing.assert_array_equal(fast.raw_readings[0], r.F_s)
        assert got.supported_mass == pytest.approx(expect.supported_mass, rel=1e-12)
        apply_torque(data, fast.idx, np.clip(tau + robot.kp * (robot.q_nominal - r.q) - robot.kd * r.qd,
                                             -robot.torque_limit, robot.torque_limit))
        mujoco.mj_step(m, data)
    assert np.isfinite(fast.tau_gc).all()
    if hold is not None:
        assert 0 < sum(held) < len(held)          # both branches of the hold ran
    else:
        assert not any(held)


def test_update_keeps_the_last_tau_gc_and_raises_on_a_non_finite_state(standing):
    robot, settled = standing
    data = mujoco.MjData(robot.model)
    mujoco.mj_copyData(data, robot.model, settled)
    bb = Backbone(robot)
    bb.reset(np.random.default_rng(0), data)
    held = bb.update(data).copy()
    data.xipos[3] = np.nan                        # a diverged simulation
    with pytest.raises(ValueError, match="not finite"):
        bb.update(data)
    np.testing.assert_array_equal(bb.tau_gc, held)


def test_update_on_a_zero_state_gives_finite_torques_not_a_division_error(standing):
    robot, _ = standing
    data = mujoco.MjData(robot.model)             # never forwarded: every pose array is zero
    bb = Backbone(robot)
    bb.reset(np.random.default_rng(0))
    assert np.isfinite(bb.update(data)).all()


def test_backbone_rejects_a_model_without_gravity():
    robot = robots.load("hrp4_class")
    robot.model.opt.gravity[:] = 0.0
    with pytest.raises(ValueError, match="gravity"):
        Backbone(robot)


def test_faults_attribute_is_always_a_chain(standing):
    robot, _ = standing
    bb = Backbone(robot, faults=Scale(2.0))
    assert isinstance(bb.faults, FaultChain) and len(bb.faults.faults) == 1
    bb.faults = None
    assert isinstance(bb.faults, FaultChain) and not bb.faults.faults


def test_update_rejects_data_of_another_model(standing):
    robot, _ = standing
    other = robots.load("gym_humanoid")
    with pytest.raises(ValueError, match="not an MjData of robot 'hrp4_class'"):
        Backbone(robot).update(mujoco.MjData(other.model))
