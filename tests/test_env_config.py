"""The env's keywords (``EnvConfig``), its gains (``propgc_env.gains``), its physics keywords
(``timestep``, ``integrator``) and stepping before reset."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import math
import pickle
import warnings

import mujoco
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

from propgc_env import gains, robots, sim
from propgc_env.envs import (HUMANOID_BALANCE_ID, HUMANOID_BALANCE_V0_ID, HUMANOID_BALANCE_V1_ID, HUMANOID_BALANCE_V2_ID,
                             HUMANOID_BALANCE_V3_ID, V1_KWARGS, make_version)
from propgc_env.envs.config import MAX_REWARD_WEIGHT, EnvConfig, Rates
from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv
from propgc_env.standing import standing_state
from propgc_env.robots.dynamics import joint_scales

# ------------------------------------------------------------------ the typed config


def test_config_defaults_are_the_env_signature_defaults():
    """EnvConfig mirrors the env's keywords one for one (the manual's Arguments table)."""
    sig = inspect.signature(HumanoidBalanceEnv.__init__).parameters
    env_defaults = {k: p.default for k, p in sig.items() if k != "self"}
    cfg = EnvConfig()
    assert set(env_defaults) == {f for f in cfg.__dataclass_fields__}
    for name, default in env_defaults.items():
        assert getattr(cfg, name) == default, name


VERSIONED = ("backbone", "gain_rule", "timestep", "integrator", "direct_band_hz", "direct_band_hold_deg")
"""The keywords whose defaults differ between the registered ids."""


@pytest.mark.parametrize("env_id, documented", [
    (HUMANOID_BALANCE_ID, ("proportional_blend", "dynamics", "robot", "implicitfast", "robot", 3.0)),
    (HUMANOID_BALANCE_V3_ID, ("proportional_blend", "dynamics", 0.005, "implicitfast", "robot", None)),
    (HUMANOID_BALANCE_V2_ID, ("proportional_blend", "dynamics", 0.005, "implicitfast", None, None)),
    (HUMANOID_BALANCE_V1_ID, ("proportional_blend", "dynamics", None, None, None, None)),
    (HUMANOID_BALANCE_V0_ID, ("proportional", "ratios", None, None, None, None)),
])
def test_each_registered_id_has_its_documented_defaults_and_the_class_is_the_newest(env_id, documented):
    """Each id's config holds the defaults of its Version History (the manual's Arguments table),
    every other keyword the class's; ``HumanoidBalanceEnv()`` built directly is the recommended id."""
    env = make_version(env_id)
    config = env.unwrapped.config
    env.close()
    assert {k: getattr(config, k) for k in VERSIONED} == dict(zip(VERSIONED, documented))
    assert dataclasses.replace(config, **{k: getattr(EnvConfig(), k) for k in VERSIONED}) == EnvConfig()
    if env_id == HUMANOID_BALANCE_ID:
        assert HumanoidBalanceEnv().config == config


@pytest.mark.parametrize("kwargs, field", [
    ({"robot": 3}, "robot"),
    ({"backbone": "magic"}, "backbone"),
    ({"scenario": 1.0}, "scenario"),
    ({"backbone_hz": 200.0}, "backbone_hz"),          # an integer, not a float
    ({"backbone_hz": True}, "backbone_hz"),
    ({"backbone_hz": 100}, "backbone_hz"),
    ({"policy_hz": 33}, "policy_hz"),
    ({"policy_hz": 100}, "policy_hz"),
    ({"policy_hz": 20, "backbone_hz": 200}, "policy_hz"),
    ({"action_scale": 0.0}, "action_scale"),
    ({"action_scale": float("nan")}, "action_scale"),
    ({"posture_sigma": 0.0}, "posture_sigma"),
    ({"posture_sigma": float("inf")}, "posture_sigma"),
    ({"action_groups": "legs"}, "field 'action_groups' must be a list, got 'legs'"),
    ({"action_groups": ()}, "action_groups"),
    ({"action_groups": ("legs", 3)}, "action_groups"),
    ({"compliant_groups": "legs"}, "field 'compliant_groups' must be a list or None, got 'legs'"),
    ({"impedance_kp_ratio": -0.1}, "impedance_kp_ratio"),
    ({"impedance_kd_ratio": float("inf")}, "impedance_kd_ratio"),
    ({"posture_weight": 1e308}, "posture_weight"),
    ({"upright_weight": -2e3}, "upright_weight"),
    ({"com_weight": float("nan")}, "com_weight"),
    ({"feet_weight": float("inf")}, "feet_weight"),
    ({"torque_weight": 1e4}, "torque_weight"),
    ({"action_rate_weight": "big"}, "action_rate_weight"),
    ({"fall_height_ratio": 0.0}, "fall_height_ratio"),
    ({"fall_height_ratio": 1.0}, "fall_height_ratio"),
    ({"fall_tilt": 4.0}, "fall_tilt"),
    ({"max_episode_seconds": 0.0}, "max_episode_seconds"),
    ({"reset_noise_scale": -1e-3}, "reset_noise_scale"),
    ({"diagnostics": 1}, "diagnostics"),
    ({"privileged_obs": "yes"}, "privileged_obs"),
    ({"render_mode": "ascii"}, "render_mode"),
    ({"width": 0}, "width"),
    ({"height": 48.0}, "height"),
    ({"camera": 1.5}, "camera"),
    ({"camera": True}, "camera"),
    ({"timestep": 0.0}, "timestep"),
    ({"timestep": -1e-3}, "timestep"),
    ({"timestep": float("nan")}, "timestep"),
    ({"timestep": "model"}, "timestep"),
    ({"integrator": "RK4"}, "integrator"),
    ({"integrator": "verlet"}, "integrator"),
])
def test_every_bad_keyword_raises_naming_it(kwargs, field):
    with pytest.raises(ValueError, match=field):
        EnvConfig(**kwargs)
    with pytest.raises(ValueError, match=field):      # the env checks through its config
        HumanoidBalanceEnv(**kwargs)


def test_config_normalises_values():
    cfg = EnvConfig(action_groups=["legs"], compliant_groups=["legs", "torso"], action_scale=1, width=np.int64(64),
                    diagnostics=np.bool_(True), posture_weight=-MAX_REWARD_WEIGHT)
    assert cfg.action_groups == ("legs",) and cfg.compliant_groups == ("legs", "torso")
    assert type(cfg.action_scale) is float and type(cfg.width) is int and cfg.diagnostics is True
    assert cfg.weights["posture"] == -1e3
    with pytest.raises(AttributeError):                # frozen
        cfg.action_scale = 2.0


def test_largest_reward_weights_give_a_finite_reward():
    """Each term is bounded by its weight: at the bound every reward stays finite."""
    w = MAX_REWARD_WEIGHT
    env = HumanoidBalanceEnv(scenario="hard", posture_weight=w, upright_weight=w, com_weight=w, feet_weight=w,
                             torque_weight=w, action_rate_weight=w)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(30):
        _, reward, term, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert math.isfinite(reward) and abs(reward) <= 6 * w
        assert reward == pytest.approx(sum(info["reward_terms"].values()))
        if term:
            break


@pytest.mark.parametrize("kwargs, field", [
    ({"action_groups": ("legs", "wings")}, "action_groups"),
    ({"compliant_groups": ("fins",)}, "compliant_groups"),
    ({"backbone_hz": 300, "timestep": 0.001}, "backbone_hz"),   # does not divide 1 kHz
    ({"timestep": 0.003}, "backbone_hz"),              # 200 Hz does not divide 333 Hz
    ({"timestep": 0.01}, "backbone_hz"),               # physics slower than the backbone
    ({"camera": "no_such_camera"}, "camera"),
    ({"camera": 99}, "camera"),
])
def test_keywords_checked_against_the_robot_are_named(kwargs, field):
    EnvConfig(**kwargs)                                # fine without the robot
    with pytest.raises(ValueError, match=field):
        HumanoidBalanceEnv(**kwargs)


def test_rates_follow_the_timestep():
    r = Rates.of(EnvConfig(), 0.001)
    assert (r.substeps_per_tick, r.ticks_per_step, r.frame_skip, r.max_episode_steps) == (5, 4, 20, 500)
    assert r.dt == pytest.approx(0.02)
    r = Rates.of(EnvConfig(backbone_hz=250, policy_hz=25), 0.002)
    assert (r.substeps_per_tick, r.ticks_per_step, r.frame_skip) == (2, 10, 20) and r.dt == pytest.approx(0.04)
    r = Rates.of(EnvConfig(), 0.005)
    assert (r.substeps_per_tick, r.frame_skip) == (1, 4)


# ------------------------------------------------------------------ physics keywords


def _rollout(env, seed=0, steps=40):
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, term, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        out += [obs, np.array([reward, term]), info["tau_gc"]]
        if term:
            break
    return np.concatenate([np.ravel(x) for x in out])


def test_v1_physics_keywords_are_the_models_own():
    """v1's timestep=None, integrator=None and their explicit values give bit-identical rollouts."""
    a = _rollout(HumanoidBalanceEnv(scenario="hard", **V1_KWARGS))
    b = _rollout(HumanoidBalanceEnv(scenario="hard", **{**V1_KWARGS, "timestep": 0.001, "integrator": "euler"}))
    assert np.array_equal(a, b)


def test_timestep_and_integrator_set_the_private_model_only():
    with pytest.raises(ValueError, match="backbone_hz"):           # 200 Hz does not divide 500 Hz
        HumanoidBalanceEnv(timestep=0.002)
    env = HumanoidBalanceEnv(timestep=0.002, integrator="implicitfast", backbone_hz=250)
    assert env.model.opt.timestep == 0.002
    assert env.model.opt.integrator == int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    assert env.frame_skip == 10 and env.dt == pytest.approx(0.02) and env.rates.substeps_per_tick == 2
    nominal = standing_state("hrp4_class").robot.model           # shared, never modified
    assert nominal.opt.timestep == 0.001 and nominal.opt.integrator == int(mujoco.mjtIntegrator.mjINT_EULER)
    _, info = env.reset(seed=0)
    for _ in range(50):                                # 1 s of zero action: still standing, 10 steps each
        _, _, term, _, info = env.step(np.zeros(env.action_space.shape))
        assert not term
    assert info["time"] == pytest.approx(1.0)
    clone = pickle.loads(pickle.dumps(env))            # EzPickle carries the new keywords
    assert clone.model.opt.timestep == 0.002 and clone.config.integrator == "implicitfast"


def test_a_robot_that_cannot_stand_is_refused_naming_it():
    """Gymnasium's humanoid stands on two spheres (no ankles, point feet): no posture controller
    holds it statically, and settling it ends lying down. The env says so instead of handing
    the policy a fallen robot as its standing state."""
    with pytest.raises(ValueError, match="'gym_humanoid' does not stand"):
        HumanoidBalanceEnv(robot="gym_humanoid", timestep=0.001)


# ------------------------------------------------------------------ stepping before reset


def test_step_before_reset_raises_and_leaves_the_physics_untouched():
    env = HumanoidBalanceEnv()
    d = env.data
    before = (d.time, d.qpos.copy(), d.qvel.copy(), d.ctrl.copy(), env._ep.q_des.copy(), env._ep.action.copy())
    with pytest.raises(ResetNeeded, match=r"reset\(\)"):
        env.step(np.ones(env.action_space.shape))
    after = (d.time, d.qpos, d.qvel, d.ctrl, env._ep.q_des, env._ep.action)
    assert before[0] == after[0] and all(np.array_equal(x, y) for x, y in zip(before[1:], after[1:]))
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape))         # and works after a reset


# ------------------------------------------------------------------ gains


def test_compliant_rule_scales_the_stiff_gains_on_the_compliant_joints_only():
    rb = robots.load("hrp4_class")
    mask = rb.joint_mask("legs")
    kp, kd = gains.compliant(rb, mask, gains.ImpedanceRatios(kp_ratio=0.1, kd_ratio=3.0))
    np.testing.assert_array_equal(kp[mask], 0.1 * rb.kp[mask])
    np.testing.assert_array_equal(kd[mask], 3.0 * rb.kd[mask])
    np.testing.assert_array_equal(kp[~mask], rb.kp[~mask])
    np.testing.assert_array_equal(kd[~mask], rb.kd[~mask])
    env = HumanoidBalanceEnv(compliant_groups=("legs",), gain_rule="ratios", impedance_kp_ratio=0.1,
                             impedance_kd_ratio=3.0)
    np.testing.assert_array_equal(env.kp, kp)
    np.testing.assert_array_equal(env.kd, kd)
    with pytest.raises(ValueError, match="kd_ratio"):
        gains.ImpedanceRatios(kd_ratio=-1.0)
    with pytest.raises(ValueError, match="mask"):
        gains.compliant(rb, mask[:-1], gains.ImpedanceRatios())


def test_with_impedance_sets_K_and_D_on_the_named_joints():
    rb = robots.load("hrp4_class")
    hips = gains.named_joints(rb, tuple(rb.config.hips))
    assert hips.sum() == len(rb.config.hips)
    kp, kd = gains.with_impedance(rb, hips, 100.0, 5.0)
    assert (kp[hips] == 100.0).all() and (kd[hips] == 5.0).all()
    assert np.array_equal(kp[~hips], rb.kp[~hips]) and np.array_equal(kd[~hips], rb.kd[~hips])
    skp, skd = gains.stiff(rb)
    assert np.array_equal(skp, rb.kp) and skp is not rb.kp and np.array_equal(skd, rb.kd)
    with pytest.raises(ValueError, match="unknown joints"):
        gains.named_joints(rb, ("NO_SUCH_JOINT",))


def test_configured_actuators_apply_clipped_impedance_plus_ctrl():
    """After configure_actuators, MuJoCo's joint torque is clip(ctrl - kp q - kd qd, ±limit)."""
    rb = robots.load("hrp4_class")
    m = copy.deepcopy(rb.model)
    idx = sim.index(rb)
    rng = np.random.default_rng(0)
    n = len(rb.joints)
    kp, kd = rng.uniform(10, 500, n), rng.uniform(1, 50, n)
    limit = rb.torque_limit.copy()
    limit[0] = np.inf
    gains.configure_actuators(m, idx, kp, kd, limit)
    d = mujoco.MjData(m)
    d.qpos[:] = rb.initial_qpos()
    d.qpos[idx.qpos_ids] += rng.uniform(-0.3, 0.3, n)
    d.qvel[idx.dof_ids] = rng.uniform(-2, 2, n)
    d.ctrl[:] = rng.uniform(-200, 200, n) * 3
    mujoco.mj_forward(m, d)
    q, qd = d.qpos[idx.qpos_ids], d.qvel[idx.dof_ids]
    expect = np.clip(d.ctrl[idx.actuator_ids] - kp * q - kd * qd, -limit, limit)
    np.testing.assert_allclose(d.actuator_force[idx.actuator_ids] * idx.gear, expect, rtol=1e-12, atol=1e-9)
    assert (np.abs(expect[1:]) == limit[1:]).any()     # the clip was exercised
    with pytest.raises(ValueError, match="kp"):
        gains.configure_actuators(m, idx, kp[:-1], kd, limit)
    with pytest.raises(ValueError, match="torque_limit"):
        gains.configure_actuators(m, idx, kp, kd, np.zeros(n))


def test_the_gains_do_not_change_with_the_physics_step():
    """The compliant gains are the controller, designed at the robot model's own step: a
    longer physics step integrates the same kp, kd (before, v1's damping cap followed the env's
    step and a 5 ms run had 45 % less leg damping than the 1 ms one it was compared with)."""
    ref = HumanoidBalanceEnv(timestep=0.001, integrator="euler")
    env = HumanoidBalanceEnv()                         # 5 ms implicitfast
    assert env.design_timestep == 0.001
    assert np.array_equal(env.kp, ref.kp) and np.array_equal(env.kd, ref.kd)
    assert np.array_equal(env.model.actuator_biasprm, ref.model.actuator_biasprm)


def test_explicit_damping_past_its_bound_warns_naming_the_joint():
    """Euler integrates the actuators' damping explicitly: at 5 ms the ankles' kd dt / M_ii is
    2.5 >= 2, and the env says so; implicitfast integrates it implicitly and does not warn."""
    with pytest.warns(RuntimeWarning, match=r"euler integrator at a 5 ms step .*ANKLE.*damping.* 2\.50 >= 2"):
        HumanoidBalanceEnv(timestep=0.005, integrator="euler")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        HumanoidBalanceEnv(timestep=0.005, integrator="implicitfast")
        HumanoidBalanceEnv(timestep=0.0025, integrator="euler")      # 1.25 at most: inside the bound


def test_integration_warning_per_integrator_and_for_stiffness():
    robot = standing_state("hrp4_class").robot
    M = joint_scales(robot).tree_inertia
    dt = 0.001
    I = mujoco.mjtIntegrator
    kp, kd = np.zeros(len(robot.joints)), np.zeros(len(robot.joints))
    kd[3] = 2.5 * M[3] / dt                            # between Euler's bound (2) and RK4's (2.785)
    assert robot.joints[3] in gains.integration_warning(robot, kp, kd, dt, int(I.mjINT_EULER))
    assert gains.integration_warning(robot, kp, kd, dt, int(I.mjINT_RK4)) is None
    assert gains.integration_warning(robot, kp, kd, dt, int(I.mjINT_IMPLICITFAST)) is None
    assert gains.integration_warning(robot, kp, 0.99 * kd * 2 / 2.5, dt, int(I.mjINT_EULER)) is None
    kp[5] = (1.2 / dt) ** 2 * M[5]                     # sqrt(kp / M) dt = 1.2: stiffness, any integrator
    for integ in (I.mjINT_IMPLICITFAST, I.mjINT_IMPLICIT):
        message = gains.integration_warning(robot, kp, 0 * kd, dt, int(integ))
        assert robot.joints[5] in message and "1.20 >= 1" in message and "<= 0.83 ms" in message
    assert gains.integration_warning(robot, 0.6 * kp, 0 * kd, dt, int(I.mjINT_IMPLICITFAST)) is None
