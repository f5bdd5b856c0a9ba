"""The compliant gains of v1 come from each robot's dynamics, and stay integrable at its step."""

import mujoco
import numpy as np
import pytest

import gymnasium as gym
import propgc_env  # noqa: F401
from propgc_env import gains, robots
from propgc_env.envs import (HUMANOID_BALANCE_ID, HUMANOID_BALANCE_V0_ID, HUMANOID_BALANCE_V1_ID,
                             HUMANOID_BALANCE_V2_ID, make_version)
from propgc_env.robots.dynamics import joint_scales
from conftest import require_jvrc1


@pytest.mark.parametrize("name", ["hrp4_class", "jvrc1", "gym_humanoid"])
def test_dynamic_gains_follow_the_gravity_moment_and_respect_the_explicit_damping_bound(name):
    if name == "jvrc1":
        require_jvrc1()
    r = robots.load(name)
    mask = r.joint_mask("legs")
    dt = 0.001
    rule = gains.DynamicGains()
    kp, kd = gains.compliant(r, mask, rule, dt)
    s = joint_scales(r)
    np.testing.assert_allclose(kp[mask], rule.stiffness_ratio * s.gravity_moment[mask])
    assert (kd[mask] <= rule.damping_time * kp[mask] + 1e-12).all()           # D/K <= the paper's 0.05 s
    assert (kd[mask] * dt / s.tree_inertia[mask] <= rule.damping_limit + 1e-12).all()
    np.testing.assert_array_equal(kp[~mask], r.kp[~mask])


def test_paper_hip_ratio_is_the_damping_time_and_the_hips_scale_with_the_held_mass():
    r = robots.load("hrp4_class")
    s = joint_scales(r)
    i = r.joints.index("R_HIP_P")
    # a leg joint holds half of what is above it: about half the body minus one leg
    assert 10.0 < s.supported_mass[i] < 19.5
    assert gains.DAMPING_TIME == pytest.approx(5.0 / 100.0)


def test_v1_is_the_stabilised_backbone_and_v0_keeps_its_defaults():
    v1 = gym.make(HUMANOID_BALANCE_V1_ID).unwrapped
    v0 = gym.make(HUMANOID_BALANCE_V0_ID).unwrapped
    assert v1.config.backbone == "proportional_blend" and v1.config.gain_rule == "dynamics"
    assert v0.config.backbone == "proportional" and v0.config.gain_rule == "ratios"
    legs = v0.robot.joint_mask("legs")
    np.testing.assert_array_equal(v0.kd[legs], 3.0 * v0.robot.kd[legs])
    assert (v1.kd[legs] <= 0.05 * v1.kp[legs] + 1e-12).all()


def test_v2_is_v1_on_a_5_ms_implicitfast_step():
    """The same controller (gains, backbone), only the physics step and integrator differ."""
    v1 = gym.make(HUMANOID_BALANCE_V1_ID).unwrapped
    v2 = gym.make(HUMANOID_BALANCE_ID).unwrapped
    assert (v1.model.opt.timestep, v2.model.opt.timestep) == (0.001, 0.005)
    assert v2.model.opt.integrator == int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    np.testing.assert_array_equal(v1.kp, v2.kp)
    np.testing.assert_array_equal(v1.kd, v2.kd)
    assert v1.config.backbone == v2.config.backbone and v1.backbone_hz == v2.backbone_hz == 200


@pytest.mark.parametrize("name", ["hrp4_class", "jvrc1", "booster_t1"])
def test_every_robot_stands_with_a_zero_action_under_the_default_env(name):
    """The default env (stabilised backbone, gains from the robot's dynamics, the robot file's
    physics step) stands any robot that can stand, with no per-robot tuning of the gains: 4 s of a
    zero action on the default scenario (the T1 fell at 2.0 s on the 5 ms step under v4:
    scripts/zero_action_steps.py)."""
    from conftest import require_booster_t1
    {"jvrc1": require_jvrc1, "booster_t1": require_booster_t1}.get(name, lambda: None)()
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                     # the T1's converted servos
        env = gym.make(HUMANOID_BALANCE_ID, robot=name)
    env.reset(seed=0)
    for _ in range(200):
        _, _, term, _, info = env.step(np.zeros(env.action_space.shape))
        assert not term
    assert info["tilt"] < 0.05
    assert env.unwrapped.model.opt.timestep == env.unwrapped.robot.config.env_timestep


def test_v2_warns_on_the_booster_t1_whose_light_ankles_the_5_ms_step_does_not_resolve():
    """sqrt(kp / M_ii) dt = 1.88 on the T1's ankles at 5 ms (hrp4_class, jvrc1: <= 0.96); at
    2.5 ms (0.94) no warning."""
    from conftest import require_booster_t1
    require_booster_t1()
    import warnings
    with pytest.warns(RuntimeWarning, match=r"Ankle.*stiffness at sqrt\(kp / M_ii\) dt = 1\.8"):
        make_version(HUMANOID_BALANCE_V2_ID, robot="booster_t1")
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*integrator at a", category=RuntimeWarning)
        make_version(HUMANOID_BALANCE_V2_ID, robot="booster_t1", timestep=0.0025)
        gym.make(HUMANOID_BALANCE_ID, robot="booster_t1")          # v4: the robot file's 1 ms
        gym.make(HUMANOID_BALANCE_ID, robot="hrp4_class")
