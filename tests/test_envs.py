"""``propgc_env/HumanoidBalance`` (the class: v4's defaults): API conformance, determinism, reward bookkeeping, robustness
under every fault kind, argument and scenario validation, and the backbone standing alone.

``PROPGC_RANDOM_STEPS`` sets the length of the random-action robustness run (default 3000;
the issue's 10^5 is run by hand: ``PROPGC_RANDOM_STEPS=100000 pytest tests/test_envs.py -k finite``).
"""

from __future__ import annotations

import os
import pickle
import re
import warnings

os.environ.setdefault("MUJOCO_GL", "egl")          # headless rendering (before any GL context)

import gymnasium as gym
import mujoco
import numpy as np
import pytest
import yaml

import propgc_env  # noqa: F401  (registers the env)
from propgc_env.controller import ESTIMATORS
from propgc_env.envs import HUMANOID_BALANCE_ID, V1_KWARGS
from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv
from propgc_env.envs.scenario import ScenarioError, available_scenarios, load_scenario
from propgc_env.faults import FAULT_KINDS
from propgc_env.impedance import impedance_torque, motor_torque

RANDOM_STEPS = int(os.environ.get("PROPGC_RANDOM_STEPS", "3000"))

EVERY_FAULT = {
    "name": "every_fault",
    "loads": {"probability": 1.0, "attach": ["hands", "right_elbow"], "mass_range": [0.0, 10.0],
              "n_steps": [1, 3], "t_range": [0.0, 2.0]},
    "pushes": {"probability": 1.0, "n": [1, 2], "force_range": [20.0, 80.0], "t_range": [0.0, 2.0]},
    "faults": [
        {"kind": "uniform_noise", "params": {"force_pp": [0.0, 20.0], "torque_pp": [0.0, 3.0]}},
        {"kind": "gaussian_noise", "sensors": "each", "params": {"force_std": [0.0, 5.0], "torque_std": 0.5}},
        {"kind": "rotation", "sensors": "one", "params": {"roll": [-0.1, 0.1], "pitch": 0.05, "yaw": [-0.1, 0.1]}},
        {"kind": "scale", "sensors": [0], "params": {"factor": [0.8, 1.2]}},
        {"kind": "bias", "sensors": "each", "params": {"force": [-10.0, 10.0], "torque": [0.1, -0.2, 0.3]}},
        {"kind": "dropout", "params": {"probability": [0.05, 0.3], "value": "nan"}},
        {"kind": "latency", "params": {"samples": [1, 4]}},
        {"kind": "saturation", "sensors": "each", "params": {"force_limit": [150.0, 400.0], "torque_limit": [10.0, 40.0]}},
    ],
    "link_mass": {"probability": 1.0, "relative": 0.1},
    "obs_noise": {"joint_pos": 0.01, "joint_vel": 0.1, "gyro": 0.05, "accelerometer": 0.3, "gravity": 0.02},
}


def _flat_values(x):
    """Every numeric array / number inside nested info dicts."""
    if isinstance(x, dict):
        for v in x.values():
            yield from _flat_values(v)
    elif isinstance(x, (np.ndarray, float, int, np.floating, np.integer)) and not isinstance(x, bool):
        yield np.asarray(x, dtype=float)


def _rollout(env, seed: int, steps: int, action_seed: int = 0):
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for _ in range(steps):
        out.append(env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)))
    return out


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    return a == b


# ------------------------------------------------------------------ API conformance


def test_registered_without_time_limit_wrapper():
    env = gym.make(HUMANOID_BALANCE_ID)
    assert env.spec.id == "propgc_env/HumanoidBalance-v4"
    assert env.spec.max_episode_steps is None          # the env truncates itself
    u = env.unwrapped
    assert isinstance(u, HumanoidBalanceEnv)
    assert u.dt == pytest.approx(0.02) and u.frame_skip == 4 and u.max_episode_steps == 500
    assert u.model.opt.timestep == 0.005 and u.model.opt.integrator == int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    assert env.action_space.shape == (len(u.action_joints),) == (15,)
    assert env.observation_space.shape == (sum(u.observation_structure.values()),)


@pytest.mark.parametrize("kwargs", [{}, {"privileged_obs": True, "diagnostics": True, "scenario": "hard"}])
def test_gymnasium_check_env_passes_without_warnings(kwargs):
    from gymnasium.utils.env_checker import check_env
    env = gym.make(HUMANOID_BALANCE_ID, **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)   # "human" needs a display
    assert [str(w.message) for w in caught] == []


def test_sb3_check_env_passes_without_warnings():
    from stable_baselines3.common.env_checker import check_env
    env = gym.make(HUMANOID_BALANCE_ID)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


def test_reset_with_seed_gives_bit_identical_rollouts():
    a = _rollout(HumanoidBalanceEnv(scenario="hard", diagnostics=True), seed=7, steps=60)
    env = HumanoidBalanceEnv(scenario="hard", diagnostics=True)
    _rollout(env, seed=3, steps=13)                    # a different history first
    b = _rollout(env, seed=7, steps=60)
    assert all(_same(x, y) for x, y in zip(a, b))
    c = _rollout(env, seed=8, steps=60)
    assert not np.array_equal(a[-1][0], c[-1][0])


def test_diagnostics_do_not_disturb_the_simulation():
    with_diag = _rollout(HumanoidBalanceEnv(scenario="hard", diagnostics=True), seed=2, steps=40)
    without = _rollout(HumanoidBalanceEnv(scenario="hard"), seed=2, steps=40)
    for x, y in zip(with_diag[1:], without[1:]):
        assert np.array_equal(x[0], y[0]) and x[1] == y[1]
    info = with_diag[-1][-1]
    others = set(ESTIMATORS) - {"none"}            # the default backbone is banded: its unbanded estimate is listed too
    assert set(info["diagnostics"]) == others | {"true"}
    assert "diagnostics" not in without[-1][-1]


def test_reward_is_the_sum_of_its_terms():
    env = HumanoidBalanceEnv(scenario="hard")
    names = {"posture", "upright", "com", "feet", "torque", "action_rate"}
    for obs, reward, term, trunc, info in _rollout(env, seed=1, steps=150)[1:]:
        assert set(info["reward_terms"]) == names
        assert reward == sum(info["reward_terms"].values())
        if term:
            break


def _imu(model, base):
    """Addresses of the base's gyro and accelerometer (None if absent), found independently."""
    found = {}
    for s in range(model.nsensor):
        if model.sensor_objtype[s] == mujoco.mjtObj.mjOBJ_SITE and model.site_bodyid[model.sensor_objid[s]] == base:
            found.setdefault(int(model.sensor_type[s]), model.sensor_adr[s] + np.arange(3))
    return found.get(int(mujoco.mjtSensor.mjSENS_GYRO)), found.get(int(mujoco.mjtSensor.mjSENS_ACCELEROMETER))


def _numpy_observation(env, r):
    """The manual's Observation table restated in plain numpy from ``sim.read``."""
    d, bb = env.data, env.backbone
    W = bb.mm.total_mass * np.linalg.norm(r.gravity)
    gyro, acc = _imu(env.model, bb.idx.base_body)
    limit = env.robot.torque_limit
    assert np.isfinite(limit).all()
    F, T = bb.held_readings
    parts = [r.q - env.robot.q_nominal, 0.1 * r.qd, r.to_base(np.array([0.0, 0.0, -1.0])),
             d.sensordata[gyro], d.sensordata[acc] / 9.81, F.ravel() / W, T.ravel() / (W * 0.1),
             bb.tau_gc / limit, env._ep.action]
    assert sum(map(len, parts)) == env.observation_space.shape[0]
    return np.clip(np.concatenate(parts), -100, 100)


def _numpy_reward_terms(env, r, prev, action, prev_action):
    """The manual's Reward table restated in plain numpy; ``prev``: (contact, sole centres) of
    the previous step. Returns the terms and this step's (contact, sole centres)."""
    w, d, bb = env.weights, env.data, env.backbone
    W = bb.mm.total_mass * np.linalg.norm(r.gravity)
    contact = r.F_s @ (-r.to_base(r.gravity) / np.linalg.norm(r.gravity)) > 0.05 * W
    act = env.robot.joint_mask("legs", "torso")
    posture = w["posture"] * np.exp(-np.mean((r.q[act] - env.robot.q_nominal[act]) ** 2) / env.config.posture_sigma ** 2)
    torso_tilt = np.arccos(np.clip(d.xmat[env._const.bodies.torso][8], -1, 1))
    support = r.sole_pos[contact, :2].mean(axis=0) if contact.any() else r.sole_pos[:, :2].mean(axis=0)
    com = w["com"] * np.exp(-np.sum((d.subtree_com[0, :2] - support) ** 2) / 0.05 ** 2)
    foot_tilt = np.arccos(np.clip(r.sole_rotation[:, 2, 2], -1, 1))
    slip = np.where(prev[0], np.linalg.norm(r.sole_pos[:, :2] - prev[1][:, :2], axis=1) / env.dt, 0.0)
    bad = contact * (1 - np.exp(-(foot_tilt / 0.1) ** 2 - (slip / 0.05) ** 2))
    tau = d.actuator_force * bb.idx.gear / env.robot.torque_limit
    terms = {"posture": posture, "upright": w["upright"] * np.exp(-(torso_tilt / 0.2) ** 2), "com": com,
             "feet": -w["feet"] * bad.mean(), "torque": -w["torque"] * np.mean(tau ** 2),
             "action_rate": -w["action_rate"] * np.mean(((action - prev_action) / 2) ** 2)}
    return terms, (contact, r.sole_pos.copy())


@pytest.mark.parametrize("posture_sigma", [None, 0.03])
def test_compiled_observation_and_reward_match_the_manuals_formulas(posture_sigma):
    """The env builds its observation and reward in compiled kernels; here they are held
    against the manual's tables restated in numpy, through faults, loads, pushes and falls
    (with the default posture width, 0.2 rad, and a narrower one)."""
    from propgc_env import sim
    quiet = {**EVERY_FAULT, "name": "no_obs_noise", "obs_noise": {}}
    env = HumanoidBalanceEnv(scenario=quiet, **({} if posture_sigma is None else {"posture_sigma": posture_sigma}))
    assert env.config.posture_sigma == (0.2 if posture_sigma is None else posture_sigma)
    rng = np.random.default_rng(5)
    for seed in range(2):
        obs, info = env.reset(seed=seed)
        r = sim.read(env.model, env.data, env.backbone.idx)
        np.testing.assert_allclose(obs, _numpy_observation(env, r), rtol=1e-6, atol=1e-6)
        prev, prev_a = (info["contact"], r.sole_pos.copy()), np.zeros(env.action_space.shape)
        for _ in range(120):
            a = np.clip(rng.normal(0, 0.7, env.action_space.shape), -1, 1)
            obs, reward, term, trunc, info = env.step(a)
            r = sim.read(env.model, env.data, env.backbone.idx)
            np.testing.assert_allclose(obs, _numpy_observation(env, r), rtol=1e-6, atol=1e-6)
            expect, prev = _numpy_reward_terms(env, r, prev, a, prev_a)
            np.testing.assert_array_equal(info["contact"], prev[0])
            for name, value in expect.items():
                assert info["reward_terms"][name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
            prev_a = a
            if term or trunc:
                break


def test_pickles_and_runs_in_vector_envs():
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
    env = HumanoidBalanceEnv(scenario="paper", action_scale=0.1)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.action_scale == 0.1 and clone.scenario.name == "paper"
    assert _same(_rollout(env, 4, 10), _rollout(clone, 4, 10))

    vec = gym.vector.SyncVectorEnv([lambda: gym.make(HUMANOID_BALANCE_ID) for _ in range(2)])
    obs, info = vec.reset(seed=0)
    assert obs.shape == (2, 147)
    obs, reward, term, trunc, info = vec.step(vec.action_space.sample())
    assert reward.shape == (2,) and info["tau_gc"][0].shape == (37,)
    vec.close()

    def make():                                          # "module:id": the worker imports propgc_env
        return gym.make("propgc_env:" + HUMANOID_BALANCE_ID)

    for cls in (DummyVecEnv, SubprocVecEnv):
        v = cls([make, make])
        v.seed(0)
        obs = v.reset()
        obs, reward, done, infos = v.step(np.zeros((2, 15), np.float32))
        assert obs.shape == (2, 147) and np.isfinite(reward).all()
        v.close()


# ------------------------------------------------------------------ robustness


def test_every_fault_kind_gives_finite_obs_reward_and_info():
    env = HumanoidBalanceEnv(scenario=EVERY_FAULT, diagnostics=True, privileged_obs=True)
    assert {f.kind for f in env.scenario.faults} == set(FAULT_KINDS)
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=0)
    kinds_seen, episodes = set(), 1
    for _ in range(RANDOM_STEPS):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert all(np.isfinite(v).all() for v in obs.values())
        assert env.observation_space.contains(obs)
        assert np.isfinite(reward)
        assert all(np.isfinite(v).all() for v in _flat_values(info))
        kinds_seen.update(f.split("(")[0] for f in info["faults"])
        if term or trunc:
            obs, info = env.reset()
            episodes += 1
    assert kinds_seen == set(FAULT_KINDS)
    assert episodes > 1                                  # random actions do fall: resets covered


def test_zero_action_stands_through_default_episodes():
    """The backbone alone (proportional, compliant legs) stands through the default scenario."""
    env = gym.make(HUMANOID_BALANCE_ID)                  # defaults: proportional_blend, "default"
    zero = np.zeros(env.action_space.shape, np.float32)
    for seed in range(3):
        env.reset(seed=seed)
        for step in range(1, 501):
            obs, reward, term, trunc, info = env.step(zero)
            assert not term, f"seed {seed}: fell at step {step}"
            if trunc:
                break
        assert trunc and step == 500
        assert info["contact"].all()                     # still on both feet
        assert info["tilt"] < 0.1


def test_zero_action_commands_impedance_about_nominal_plus_held_tau_gc():
    env = HumanoidBalanceEnv(scenario="hard")
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.zeros(env.action_space.shape))
    m, d, idx = env.model, env.data, env.backbone.idx
    assert np.array_equal(env._ep.q_des, env.robot.q_nominal)
    mujoco.mj_forward(m, d)
    q, qd = d.qpos[idx.qpos_ids], d.qvel[idx.dof_ids]
    tau = motor_torque(impedance_torque(q, qd, env.robot.q_nominal, 0.0, env.kp, env.kd),
                       env._buf.tau_gc, env.robot.torque_limit)
    np.testing.assert_allclose(d.actuator_force * idx.gear, tau, atol=1e-9)


def test_action_moves_the_set_points_of_the_action_joints_only():
    env = HumanoidBalanceEnv(action_scale=0.2)
    env.reset(seed=0)
    a = np.linspace(-1, 1, env.action_space.shape[0])
    env.step(a)
    delta = env._ep.q_des - env.robot.q_nominal
    mask = env.robot.joint_mask("legs", "torso")
    np.testing.assert_allclose(delta[mask], 0.2 * a)
    assert not delta[~mask].any()


def test_loads_and_pushes_act_on_schedule():
    scen = {"loads": {"probability": 1.0, "attach": ["elbows"], "levels": [6.0], "n_steps": [1, 1],
                      "t_range": [0.1, 0.1]},
            "pushes": {"probability": 1.0, "n": [1, 1], "force_range": [50.0, 50.0],
                       "duration_range": [0.1, 0.1], "t_range": [0.3, 0.3]}}
    env = HumanoidBalanceEnv(scenario=scen, privileged_obs=True)
    obs, info = env.reset(seed=0)
    assert not info["load_mass"].any()
    elbows = [mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, b) for b in env.robot.config.load_bodies]
    for _ in range(6):                                   # to t = 0.12 s
        obs, *_, info = env.step(np.zeros(15))
    np.testing.assert_allclose(info["load_mass"], [3.0, 3.0, 0.0, 0.0])
    np.testing.assert_allclose(obs["privileged"][:4], [0.3, 0.3, 0.0, 0.0], rtol=1e-6)
    np.testing.assert_allclose(env.data.xfrc_applied[elbows, 2], 3.0 * env.model.opt.gravity[2])
    for _ in range(10):                                  # to t = 0.32 s: the push is on
        *_, info = env.step(np.zeros(15))
    assert np.linalg.norm(info["push_force"]) == pytest.approx(50.0)
    assert info["push_force"][2] == 0.0
    for _ in range(10):                                  # to t = 0.52 s: over
        *_, info = env.step(np.zeros(15))
    assert not info["push_force"].any()


def test_truncates_at_max_episode_seconds():
    # 0.04 s steps at a non-default backbone rate, which needs the 1 ms step (250 Hz does not divide 5 ms)
    env = HumanoidBalanceEnv(max_episode_seconds=0.2, policy_hz=25, backbone_hz=250, **V1_KWARGS)
    env.reset(seed=0)
    flags = [env.step(np.zeros(15))[3] for _ in range(5)]
    assert flags == [False, False, False, False, True]


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize("kwargs, field", [
    ({"policy_hz": 33}, "policy_hz"),
    ({"policy_hz": 100}, "policy_hz"),
    ({"backbone_hz": 100}, "backbone_hz"),
    ({"backbone_hz": 300}, "backbone_hz"),
    ({"backbone": "magic"}, "backbone"),
    ({"action_scale": -0.1}, "action_scale"),
    ({"action_groups": ("legs", "wings")}, "action_groups"),
    ({"compliant_groups": ("fins",)}, "compliant_groups"),
    ({"impedance_kp_ratio": float("nan")}, "impedance_kp_ratio"),
    ({"torque_weight": float("inf")}, "torque_weight"),
    ({"fall_height_ratio": 1.5}, "fall_height_ratio"),
    ({"render_mode": "ascii"}, "render_mode"),
    ({"width": 0}, "width"),
    ({"robot": "no_such_robot"}, "no_such_robot"),
    ({"scenario": "no_such_scenario"}, "no_such_scenario"),
    ({"diagnostics": "false"}, "diagnostics"),
    ({"camera": 1.5}, "camera"),
    ({"camera": 99}, "camera"),
    ({"scenario": {"faults": [{"kind": "scale", "sensors": [5], "params": {"factor": 1.2}}]}},
     r"faults\[0\].sensors"),                        # the robot has 2 F/T sensors
])
def test_bad_arguments_raise_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        HumanoidBalanceEnv(**kwargs)


def test_unknown_argument_is_named():
    with pytest.raises(TypeError, match="actoin_scale"):
        gym.make(HUMANOID_BALANCE_ID, actoin_scale=0.1)


@pytest.mark.parametrize("raw, field", [
    ({"lods": {}}, "lods"),
    ({"loads": {"mas_range": [0, 1]}}, "loads.mas_range"),
    ({"loads": {"mass_range": [0, "ten"]}}, r"loads.mass_range\[1\]"),
    ({"loads": {"mass_range": [5, 1]}}, "loads.mass_range"),
    ({"loads": {"probability": 2.0}}, "loads.probability"),
    ({"loads": {"attach": ["feet"]}}, "loads.attach"),
    ({"loads": {"staircase": "yes"}}, "loads.staircase"),
    ({"pushes": {"n": 2}}, "pushes.n"),
    ({"pushes": {"n": [1.5, 2]}}, r"pushes.n\[0\]"),
    ({"faults": [{"kind": "gremlins"}]}, r"faults\[0\].kind"),
    ({"faults": [{"kind": "scale", "params": {"factr": 1.2}}]}, r"faults\[0\].params.factr"),
    ({"faults": [{"kind": "scale", "params": {"factor": "big"}}]}, r"faults\[0\].params.factor"),
    ({"faults": [{"kind": "scale"}]}, r"faults\[0\].params"),             # factor missing
    ({"faults": [{"kind": "latency", "params": {"samples": [0.5, 2]}}]}, r"faults\[0\].params.samples"),
    ({"faults": [{"kind": "bias", "params": {"force": [1, 2, 3, 4]}}]}, r"faults\[0\].params.force"),
    ({"faults": [{"kind": "scale", "sensors": "some", "params": {"factor": 1.0}}]}, r"faults\[0\].sensors"),
    ({"fault_selection": "several"}, "fault_selection"),
    ({"link_mass": {"relative": 1.5}}, "link_mass.relative"),
    ({"obs_noise": {"gyro": -1.0}}, "obs_noise.gyro"),
    # the upper ends of the ranges are checked too, and ranges must be finite
    ({"faults": [{"kind": "dropout", "params": {"probability": [0.5, 1.5]}}]}, r"faults\[0\].params"),
    ({"faults": [{"kind": "scale", "params": {"factor": [1.0, float("inf")]}}]}, r"faults\[0\].params.factor"),
    ({"faults": [{"kind": "scale", "sensors": [0, 0], "params": {"factor": 1.2}}]}, r"faults\[0\].sensors"),
])
def test_bad_scenario_raises_naming_the_field(raw, field):
    with pytest.raises(ValueError, match=field):
        load_scenario(raw)


def test_bad_scenario_file_names_file_and_field(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump({"pushes": {"force_range": [10.0]}}))
    with pytest.raises(ScenarioError, match=r"broken.yaml.*pushes.force_range"):
        HumanoidBalanceEnv(scenario=str(path))
    path.write_text("loads: [unclosed")
    with pytest.raises(ScenarioError, match="broken.yaml"):
        load_scenario(path)


def test_bad_push_body_is_named():
    with pytest.raises(ValueError, match="pushes.body"):
        HumanoidBalanceEnv(scenario={"pushes": {"body": "tail"}})


def test_scenario_files_load_and_hard_uses_every_fault_kind():
    assert {"default", "paper", "hard"} <= set(available_scenarios())
    hard = load_scenario("hard")
    assert {f.kind for f in hard.faults} == set(FAULT_KINDS)
    paper = load_scenario("paper")
    assert paper.loads.levels == (0.0, 1.3, 2.5, 5.0, 7.5, 10.0) and paper.fault_selection == "one"
    assert [f.kind for f in paper.faults] == ["uniform_noise", "rotation", "scale"]


def test_paper_scenario_draws_one_table_i_case_per_episode():
    env = HumanoidBalanceEnv(scenario="paper")
    cases = set()
    for seed in range(40):
        _, info = env.reset(seed=seed)
        assert len(info["faults"]) <= 1
        cases.add(info["faults"][0].split("(")[0] if info["faults"] else "baseline")
    assert cases == {"baseline", "uniform_noise", "rotation", "scale"}


# ------------------------------------------------------------------ rendering


def test_render_rgb_array_shows_the_robot():
    try:
        env = HumanoidBalanceEnv(render_mode="rgb_array", width=160, height=120)
        env.reset(seed=0)
        frame = env.render()
    except Exception as e:                               # no EGL / OSMesa on this machine
        pytest.skip(f"offscreen rendering unavailable: {e}")
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5                               # not a blank image
    env.close()
    env.close()                                          # closing twice is allowed


def test_the_privileged_fault_layout_is_one_table_every_kind_is_in_it_and_each_column_reads_its_fault():
    """FAULT_ENCODING (issue 17): every fault kind the scenarios can draw has its columns; the
    layout, the slices and each column's value follow from it. One fault per episode, scaled
    as the table says, is read back at its named column of its sensor."""
    from propgc_env.envs.humanoid_balance import structure_slices
    from propgc_env.faults import FAULT_ENCODING, FAULT_PARAMS, MULTIPLIED
    from propgc_env.faults import Bias, Scale

    assert {kind for kind, _ in FAULT_ENCODING} == set(FAULT_KINDS.values())
    assert FAULT_PARAMS == tuple(name for _, cols in FAULT_ENCODING for name, _ in cols)
    assert len(set(FAULT_PARAMS)) == len(FAULT_PARAMS) and set(MULTIPLIED) <= set(FAULT_PARAMS)
    env = HumanoidBalanceEnv(privileged_obs=True, scenario={"name": "none"})
    u = env.unwrapped
    s = structure_slices(u.privileged_structure)
    assert s["faults"].stop == env.observation_space["privileged"].shape[0]
    W = u._const.weight
    for fault, name, expect in [(Bias(force=[6.0, 0.0, 0.0], sensors=(1,)), "bias_fx", 6.0 / W),
                                (Scale(factor=1.25, sensors=(1,)), "scale", 0.25)]:
        obs, _ = env.reset(seed=0)
        u._ep.episode.faults = [fault]
        u._episode_constants(u._ep.episode)
        per_sensor = u._buf.privileged[s["faults"]].reshape(u._const.m, len(FAULT_PARAMS))
        col = FAULT_PARAMS.index(name)
        assert per_sensor[1, col] == pytest.approx(expect)
        assert per_sensor[0, col] == 0.0 and np.count_nonzero(per_sensor) == 1


def test_the_action_filter_low_passes_the_set_points_and_observes_its_state():
    """``action_filter_hz`` (issue 19): a step of the action from 0 to 1 moves the set points by
    ``alpha``, ``1 - (1 - alpha)^2``, ... of ``action_scale``; the filter's state is the
    observation's ``filtered_action`` part (the policy stays Markov), reset to 0; off, the
    layout and the set points are the unfiltered ones."""
    from propgc_env.filters import low_pass_alpha
    env = gym.make(HUMANOID_BALANCE_ID, action_filter_hz=2.0)
    u = env.unwrapped
    alpha = low_pass_alpha(2.0, 1.0 / u.dt)
    s = u._const.obs_slices["filtered_action"]
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs[s], 0.0)
    one = np.ones(env.action_space.shape, dtype=np.float32)
    for k in (1, 2, 3):
        obs, *_ = env.step(one)
        expect = 1.0 - (1.0 - alpha) ** k
        np.testing.assert_allclose(obs[s], expect, rtol=1e-6)
        offsets = u._ep.q_des[u._const.act_idx] - u._const.q_nom[u._const.act_idx]
        np.testing.assert_allclose(offsets, u.config.action_scale * expect, rtol=1e-12)
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs[s], 0.0)
    plain = gym.make(HUMANOID_BALANCE_ID).unwrapped
    assert "filtered_action" not in plain.observation_structure
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + len(u._const.act_idx)
    for bad in (0.0, -1.0, 30.0, float("nan")):
        with pytest.raises(ValueError, match="action_filter_hz"):
            gym.make(HUMANOID_BALANCE_ID, action_filter_hz=bad)


@pytest.mark.parametrize("cutoff", [1.0, 4.0, 12.5, 25.0])
def test_the_action_filters_gain_at_its_cutoff_is_minus_3_db(cutoff):
    """Issue 19: the env's action filter at 50 Hz, driven by a sine at its cutoff (up to the
    Nyquist rate), has a steady-state gain of -3 dB within 0.1 dB (measured on the filter's
    recursion, not its formula)."""
    from propgc_env.filters import low_pass_alpha
    alpha, n = low_pass_alpha(cutoff, 50.0), 4000
    x = np.cos(2 * np.pi * cutoff * np.arange(n) / 50.0)        # amplitude 1 as sampled, the Nyquist rate too
    y = np.zeros(n)
    for t in range(1, n):
        y[t] = y[t - 1] + alpha * (x[t] - y[t - 1])
    tail = slice(n // 2, n)
    fit = np.linalg.lstsq(np.stack([np.cos(2 * np.pi * cutoff * np.arange(n)[tail] / 50.0),
                                    np.sin(2 * np.pi * cutoff * np.arange(n)[tail] / 50.0)], 1), y[tail], rcond=None)[0] \
        if cutoff < 25.0 else np.array([np.abs(y[tail]).max(), 0.0])
    gain_db = 20 * np.log10(np.hypot(*fit))
    assert abs(gain_db + 3.0103) < 0.1
    with pytest.raises(ValueError, match="cutoff_hz"):
        low_pass_alpha(25.1, 50.0)


@pytest.mark.parametrize("field", ["qvel", "qpos"])
def test_a_nan_state_ends_the_episode_instead_of_mujocos_silent_reset(field):
    """MuJoCo meets a NaN ``qvel`` or ``qpos`` with a warning and a reset of the data to the
    model's default pose; the env must not carry on from there as if nothing happened."""
    env = gym.make(HUMANOID_BALANCE_ID)
    env.reset(seed=0)
    getattr(env.unwrapped.data, field)[10] = np.nan
    obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
    assert terminated and not truncated
    assert np.isfinite(obs).all() and np.isfinite(reward)
    env.reset(seed=0)                                 # a new episode starts clean
    _, _, terminated, _, _ = env.step(np.zeros(env.action_space.shape, np.float32))
    assert not terminated


def test_step_and_reset_after_close_raise_and_closing_twice_is_fine():
    """Issue 17's audit: ``step`` after ``close`` returned a reward."""
    env = gym.make(HUMANOID_BALANCE_ID)
    env.reset(seed=0)
    env.close()
    env.close()
    for call in (lambda: env.step(np.zeros(env.action_space.shape)), lambda: env.reset(seed=0)):
        with pytest.raises(RuntimeError, match="after close"):
            call()


@pytest.mark.parametrize("bad, match", [
    (lambda n: np.zeros(n, dtype=complex), "real numbers, got dtype complex"),
    (lambda n: np.zeros(n, dtype=bool), "real numbers, got dtype bool"),
    (lambda n: np.ma.masked_array(np.zeros(n), mask=np.zeros(n, dtype=bool)), "masked array"),
    (lambda n: np.array(["0"] * n), "real numbers, got dtype <U1"),
])
def test_complex_boolean_masked_or_text_actions_are_refused(bad, match):
    """Issue 17's audit: such actions were accepted, dropping an imaginary part or a mask."""
    env = gym.make(HUMANOID_BALANCE_ID).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape(match)):
        env.step(bad(env.action_space.shape[0]))
    env.step(np.zeros(env.action_space.shape[0], dtype=np.int64))     # integers are real numbers


def test_observation_noise_std_is_the_std_of_the_noise_the_observation_carries():
    """What agents.caps's noise-shaped spatial term reads: per entry, the std of the noise the
    scenario adds (against the same episode without it), zero where none is added."""
    quiet = {**EVERY_FAULT, "name": "no_obs_noise", "obs_noise": {}}
    noisy, clean = HumanoidBalanceEnv(scenario=EVERY_FAULT), HumanoidBalanceEnv(scenario=quiet)
    std = noisy.observation_noise_std
    assert std.shape == noisy.observation_space.shape and not clean.observation_noise_std.any()
    s = noisy.observation_structure
    from propgc_env.envs.observation import STANDARD_GRAVITY, VEL_SCALE
    expected = {"joint_pos": 0.01, "joint_vel": 0.1 * VEL_SCALE, "gravity": 0.02, "gyro": 0.05,
                "accelerometer": 0.3 / STANDARD_GRAVITY}
    start = 0
    for name, size in s.items():                      # joint_vel in VEL_SCALE units, accelerometer in g
        np.testing.assert_allclose(std[start:start + size], expected.get(name, 0.0), rtol=1e-12, err_msg=name)
        start += size
    diffs = []
    for env in (noisy, clean):
        obs, _ = env.reset(seed=3)
        rows = [obs]
        for _ in range(40):
            rows.append(env.step(np.zeros(env.action_space.shape, np.float32))[0])
        diffs.append(np.array(rows))
    d = diffs[0] - diffs[1]
    np.testing.assert_array_equal(d[:, std == 0], 0.0)
    z = d[:, std > 0] / std[std > 0]
    assert abs(z.std() - 1.0) < 0.05 and abs(z.mean()) < 0.05
