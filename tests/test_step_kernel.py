"""The compiled env step (propgc_env.envs.step_kernel): the same numbers as the step with the
backbone's ticks in Python, to the bit; its parts against numpy and MuJoCo; the batched env's
key-by-key info against the world-by-world one."""

from __future__ import annotations

import contextlib

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from numba import njit

import propgc_env  # noqa: F401  (registers the ids)
from propgc_env import sim
from propgc_env.envs import HUMANOID_BALANCE_ID
from propgc_env.envs import humanoid_balance as hb
from propgc_env.envs import step_kernel as sk
from propgc_env.envs.vector import vector_info
from propgc_env.faults import Dropout, FaultChain, GaussianNoise, UniformNoise

pytestmark = pytest.mark.kernels      # also run under NUMBA_BOUNDSCHECK=1 (.ci/run)


@contextlib.contextmanager
def _python_ticks(monkeypatch):
    """The env steps with its backbone's ticks in Python (the path of the uncompiled estimators)."""
    with monkeypatch.context() as patch:
        patch.setattr(hb.HumanoidBalanceEnv, "compiled_ticks", False)
        yield


def _same(a, b, where: str) -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            _same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, (tuple, list)):
        assert type(a) is type(b) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert b.dtype == object and a.shape == b.shape and all(x == y for x, y in zip(a, b)), where
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), where
    else:
        assert type(a) is type(b) and (a == b or (a != a and b != b)), where


@pytest.mark.parametrize("kwargs", [{}, {"scenario": "hard"}, {"scenario": "faults", "privileged_obs": True},
                                    {"scenario": "loads", "backbone": "direct"},
                                    {"scenario": "paper", "backbone": "proportional", "action_filter_hz": 5.0},
                                    {"scenario": "faults", "backbone": "none"}],
                         ids=["default", "hard", "faults+privileged", "loads+direct", "paper+proportional+filter",
                              "faults+none"])
def test_the_compiled_step_is_the_python_ticks_step_to_the_bit(kwargs, monkeypatch):
    compiled = gym.make(HUMANOID_BALANCE_ID, **kwargs)
    python = gym.make(HUMANOID_BALANCE_ID, **kwargs)
    rng = np.random.default_rng(3)
    ends = 0
    for episode in range(2):
        a = compiled.reset(seed=40 + episode)
        with _python_ticks(monkeypatch):
            b = python.reset(seed=40 + episode)
        _same(a, b, "reset")
        for t in range(120):
            action = rng.uniform(-1, 1, compiled.action_space.shape)
            a = compiled.step(action)
            with _python_ticks(monkeypatch):
                b = python.step(action)
            _same(a, b, f"episode {episode}, step {t}")
            if a[2] or a[3]:
                ends += 1
                break
    assert compiled.unwrapped.backbone.supported_mass == python.unwrapped.backbone.supported_mass


def test_compiled_draws_are_numpys_numbers_from_the_same_stream():
    """The kernels draw a tick's fault numbers (draw_kernel) and the observation noise with numba's
    Generator: the same numbers as FaultChain.draw's numpy fills, from the same stream positions,
    the generator's state advanced alike (so whatever draws next, in Python or compiled, agrees)."""
    from propgc_env.faults import draw_kernel
    chain = FaultChain([GaussianNoise(force_std=1.0, torque_std=0.1), Dropout(probability=0.3),
                        UniformNoise(force_pp=2.0, torque_pp=0.2)])
    prog = chain.program(2)
    assert prog.normals.size and prog.uniforms.size           # both kinds: the interleaved order
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    normals, uniforms = np.zeros_like(prog.normals), np.zeros_like(prog.uniforms)
    for _ in range(4):
        draw_kernel(rng_a, normals, uniforms)
        chain.draw(rng_b)
        assert np.array_equal(normals, prog.normals) and np.array_equal(uniforms, prog.uniforms)
    assert rng_a.bit_generator.state == rng_b.bit_generator.state


def test_numpy_sum_is_numpys_sum_to_the_bit():
    rng = np.random.default_rng(0)
    for n in [*range(0, 40), 127, 128, 129, 256, 1000, 1001]:
        for _ in range(20):
            a = rng.standard_normal(n) * rng.uniform(0.1, 10.0)
            assert sk.numpy_sum(a) == np.add.reduce(a), n


@njit(cache=True)
def _steps(mj_step, handles, n):  # pragma: no cover - compiled
    for _ in range(n):
        mj_step(handles[0], handles[1])


def test_mj_step_from_a_kernel_is_mujocos_to_the_bit():
    env = gym.make(HUMANOID_BALANCE_ID).unwrapped
    env.reset(seed=0)
    m, d = env.model, env.data
    d.ctrl[:] += 0.5
    ref = mujoco.MjData(m)
    mujoco.mj_copyData(ref, m, d)
    _steps(sim.MJ_STEP, sim.step_handles(m, d), 25)
    mujoco.mj_step(m, ref, 25)
    for field in ("qpos", "qvel", "sensordata", "xmat", "actuator_force"):
        assert np.array_equal(getattr(d, field), getattr(ref, field)), field
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='.1'/></body>"
                                           "</worldbody></mujoco>")
    with pytest.raises(ValueError):
        sim.step_handles(m, mujoco.MjData(other))


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_the_batched_info_built_key_by_key_is_the_world_by_world_one(mode):
    kwargs = dict(num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode=mode, num_threads=2,
                  max_episode_seconds=0.2, fall_tilt=0.06, scenario="hard")
    fast = gym.make_vec(HUMANOID_BALANCE_ID, **kwargs)
    slow = gym.make_vec(HUMANOID_BALANCE_ID, **kwargs)
    fast.reset(seed=2)
    slow.reset(seed=2)
    rng = np.random.default_rng(2)
    finals = 0
    for t in range(30):
        actions = rng.uniform(-1, 1, fast.action_space.shape)
        *_, info = fast.step(actions)
        *_, world_infos, world_finals = slow.step_per_world(actions)
        merged = [i if f is None else {"final_obs": f[0], "final_info": f[1], **i}
                  for i, f in zip(world_infos, world_finals)]
        expected = vector_info(merged)
        assert set(info) == set(expected), t
        for key, value in expected.items():
            got = info[key]
            if key == "final_obs":
                for i in np.flatnonzero(expected["_final_obs"]):
                    _same(got[i], value[i], f"step {t}, final_obs, world {i}")
                finals += 1
            elif isinstance(value, dict):
                _same(got, value, f"step {t}, {key}")
            else:
                assert got.dtype == value.dtype, (t, key)
                assert all(g == v for g, v in zip(got, value)) if value.dtype == object \
                    else np.array_equal(got, value), (t, key)
    assert mode == AutoresetMode.NEXT_STEP or finals
    fast.close()
    slow.close()


def test_output_rows_are_checked_and_fixed_at_the_first_reset():
    env = hb.HumanoidBalanceEnv()
    rows = env.output_rows
    with pytest.raises(ValueError, match="obs"):
        env.use_output_rows({**rows, "obs": np.zeros(3, dtype=np.float32)})
    with pytest.raises(ValueError, match="keys"):
        env.use_output_rows({k: v for k, v in rows.items() if k != "obs"})
    mine = {k: np.zeros_like(v) for k, v in rows.items()}
    env.use_output_rows(mine)
    obs, _ = env.reset(seed=0)
    assert np.array_equal(mine["obs"], obs)                     # the env writes the rows it was given
    obs, reward, *_ = env.step(np.zeros(env.action_space.shape))
    assert np.array_equal(mine["obs"], obs) and mine["out"][sk.REWARD] == reward
    with pytest.raises(ValueError, match="before the first reset"):
        env.use_output_rows(mine)


def test_the_tick_arguments_are_named_as_the_kernel_names_them():
    import inspect

    from propgc_env.controller import TickArrays, TickSettings, update_kernel
    assert tuple(inspect.signature(update_kernel.py_func).parameters) == ("settings", "arrays", "rng")
    fields = TickSettings._fields + TickArrays._fields                  # unpacked first, in this order
    assert update_kernel.py_func.__code__.co_varnames[3:3 + len(fields)] == fields
    env = hb.HumanoidBalanceEnv()
    env.reset(seed=0)
    head, args = env.backbone.kernel_args(env.data)
    assert isinstance(head, TickSettings) and isinstance(args, TickArrays)
    assert args.tau_gc is env.backbone.tau_gc and args.sensordata.base is not None   # views, not copies
    again = env.backbone.kernel_args(env.data)
    assert again[0] is head and again[1] is args                                      # unchanged: the same objects
    env.backbone.mass_scale = 0.9
    assert env.backbone.kernel_args(env.data)[0] is not head                          # a setting changed: a new head


def test_set_point_rate_integrates_the_action_and_a_zero_action_holds_it():
    env = hb.HumanoidBalanceEnv(set_point_rate=0.5)
    env.reset(seed=0)
    n_a, step = env.action_space.shape[0], 0.5 * env.dt
    assert "set_point" in env.observation_structure
    at = hb.structure_slices(env.observation_structure)["set_point"]
    a = np.linspace(-1.0, 1.0, n_a)
    for k in range(1, 4):
        obs, *_ = env.step(a)
        np.testing.assert_allclose(env._ep.q_des[env._const.act_idx] - env._const.q_nom[env._const.act_idx],
                                   np.clip(k * step * a, -env.action_scale, env.action_scale), atol=1e-15)
    held = env._ep.q_des.copy()
    obs, *_ = env.step(np.zeros(n_a))
    assert np.array_equal(env._ep.q_des, held)                               # a zero action holds the offsets
    np.testing.assert_allclose(obs[at], 3 * step * a / env.action_scale, rtol=0.0, atol=1e-6)   # float32, observed
    for _ in range(40):                                                   # clipped at +-action_scale
        env.step(np.ones(n_a))
    act = env._const.act_idx
    np.testing.assert_allclose(env._ep.q_des[act] - env._const.q_nom[act], env.action_scale, atol=1e-15)
    env.reset(seed=1)
    assert np.array_equal(env._ep.q_des, env._const.q_nom)                         # reset clears them


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), True, "1", 1000.0])
def test_set_point_rate_is_checked_naming_it(value):
    from propgc_env.envs.config import EnvConfig
    with pytest.raises(ValueError, match="set_point_rate"):
        EnvConfig(set_point_rate=value)


def test_posture_integral_moves_the_set_points_against_the_joint_error():
    """A zero action under ``posture_integral`` is the integral law
    ``offset -= k dt (q - q_nom)`` on the action joints, from the angles before the step."""
    env = hb.HumanoidBalanceEnv(set_point_rate=0.5, posture_integral=2.5)
    env.reset(seed=0)
    n_a, act = env.action_space.shape[0], env._const.act_idx
    a = np.linspace(-1.0, 1.0, n_a)
    for _ in range(5):
        q = env.data.qpos[env._const.qpos_act].copy()
        before = env._ep.q_des[act] - env._const.q_nom[act]
        env.step(a)
        expected = np.clip(before + 0.5 * env.dt * a - 2.5 * env.dt * (q - env._const.q_nom_act),
                           -env.action_scale, env.action_scale)
        np.testing.assert_allclose(env._ep.q_des[act] - env._const.q_nom[act], expected, rtol=0.0, atol=1e-15)


def test_posture_integral_alone_adds_the_action_to_the_laws_offsets_and_takes_a_bias_out():
    """Without ``set_point_rate``: ``q_des = q_nom + offset + action_scale a``, the law's offset
    integrating the joint error, so that a constant action's posture error decays (to zero, in
    the limit) where without the law it stays."""
    n_steps, bias = 150, 0.1

    def run(**kw):
        env = hb.HumanoidBalanceEnv(scenario={}, reset_noise_scale=0.0, **kw)   # nothing drawn
        env.reset(seed=0)
        a = np.full(env.action_space.shape[0], bias)
        for _ in range(n_steps):
            q = env.data.qpos[env._const.qpos_act].copy()
            before = env._ep.offset.copy()
            _, _, term, _, info = env.step(a)
            assert not term
        return env, q, before, info["posture_error"]

    env, q, before, with_law = run(posture_integral=2.5)
    assert "set_point" in env.observation_structure
    offset = np.clip(before - 2.5 * env.dt * (q - env._const.q_nom_act), -env.action_scale, env.action_scale)
    np.testing.assert_allclose(env._ep.offset, offset, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(env._ep.q_des[env._const.act_idx], env._const.q_nom_act + offset + env.action_scale * bias,
                               rtol=0.0, atol=1e-15)
    _, _, _, without = run()
    assert without > 0.005 and with_law < 0.1 * without       # 3 s at k = 2.5 /s: e^-7.5 of the bias left


def test_the_laws_state_is_public_read_only_and_follows_the_law():
    """``set_point_offsets``, ``action_joint_error`` and ``action_joint_qpos`` (what scripts read
    of the law): zero offsets after reset and without the law; under it, each zero-action step
    moves the offsets by ``-k dt`` times the error read before the step; copies, not views."""
    env = hb.HumanoidBalanceEnv(posture_integral=2.5)
    env.reset(seed=3)
    n_a = env.action_space.shape[0]
    assert env.set_point_offsets.shape == (n_a,) and not env.set_point_offsets.any()
    assert [env.model.jnt_qposadr[env.model.joint(name).id] for name in env.action_joints] == list(env.action_joint_qpos)
    for _ in range(20):
        before, err = env.set_point_offsets, env.action_joint_error
        np.testing.assert_array_equal(err, env.data.qpos[env.action_joint_qpos] - env._const.q_nom_act)
        env.step(np.zeros(n_a))
        np.testing.assert_allclose(env.set_point_offsets, np.clip(before - 2.5 * env.dt * err, -env.action_scale,
                                                                  env.action_scale), rtol=0.0, atol=1e-15)
    assert env.set_point_offsets.any()
    env.set_point_offsets[:] = 1.0                       # a copy: the env's own offsets are untouched
    env.action_joint_qpos[:] = 0
    assert not (env.set_point_offsets == 1.0).any() and env.action_joint_qpos.any()
    env.reset(seed=3)
    assert not env.set_point_offsets.any()
    plain = hb.HumanoidBalanceEnv()
    plain.reset(seed=3)
    plain.step(np.full(n_a, 0.5))
    assert not plain.set_point_offsets.any()             # no law, no set_point_rate: no offsets


def test_posture_integral_to_the_command_takes_out_the_yield_and_keeps_the_commanded_posture():
    """``posture_integral_reference="command"``: the law's error is ``q - (q_nom + action_scale a)``.
    Under a 6 kg elbow load and a constant crouch-and-lean command (both legs alike, so that double
    support can take it) the joints go to the commanded posture (the offsets to the yield), where
    the "nominal" law takes the command out too and no law leaves the yield."""
    crouch = {"R_HIP_P": -0.2, "L_HIP_P": -0.2, "R_KNEE_P": 0.4, "L_KNEE_P": 0.4, "R_ANKLE_P": -0.2,
              "L_ANKLE_P": -0.2, "CHEST_P": 0.3}
    load = {"loads": {"probability": 1.0, "attach": ["elbows"], "mass_range": [6.0, 6.0], "n_steps": [1, 1],
                      "t_range": [0.2, 0.2]}}

    def run(**kw):
        env = hb.HumanoidBalanceEnv(scenario=load, reset_noise_scale=0.0, **kw)
        env.reset(seed=0)
        a = np.array([crouch.get(name, 0.0) for name in env.action_joints])
        for _ in range(200):                      # 4 s: 1 / k = 0.4 s
            q = env.data.qpos[env._const.qpos_act].copy()
            before = env._ep.offset.copy()
            _, _, term, _, _ = env.step(a)
            assert not term
        command = env.action_scale * a
        return env, q, before, command, env.data.qpos[env._const.qpos_act] - env._const.q_nom_act - command

    env, q, before, command, off_command = run(posture_integral=2.5, posture_integral_reference="command")
    offset = np.clip(before - 2.5 * env.dt * (q - env._const.q_nom_act - command), -env.action_scale,
                     env.action_scale)
    np.testing.assert_allclose(env._ep.offset, offset, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(env._ep.q_des[env._const.act_idx], env._const.q_nom_act + offset + command,
                               rtol=0.0, atol=1e-15)
    *_, no_law = run()
    *_, nominal = run(posture_integral=2.5)
    yield_ = np.abs(no_law).max()
    assert yield_ > 0.01                                         # the load bends the compliant joints
    assert np.abs(off_command).max() < 0.01 * yield_             # the command reached, the yield taken out
    np.testing.assert_allclose(nominal, -command, rtol=0.0, atol=0.01 * yield_)   # nominal: back to q_nom


@pytest.mark.parametrize("kwargs, match", [
    (dict(set_point_rate=0.5, posture_integral=0.0), "posture_integral"),
    (dict(set_point_rate=0.5, posture_integral=float("nan")), "posture_integral"),
    (dict(set_point_rate=0.5, posture_integral=51.0), "posture_integral"),
])
def test_posture_integral_is_checked_naming_it(kwargs, match):
    from propgc_env.envs.config import EnvConfig
    with pytest.raises(ValueError, match=match):
        EnvConfig(**kwargs)


@pytest.mark.parametrize("kwargs", [
    dict(posture_integral=2.5, posture_integral_reference="commanded"),
    dict(posture_integral_reference="command"),
    dict(posture_integral=2.5, set_point_rate=0.5, posture_integral_reference="command"),
])
def test_posture_integral_reference_is_checked_naming_it(kwargs):
    from propgc_env.envs.config import EnvConfig
    with pytest.raises(ValueError, match="posture_integral_reference"):
        EnvConfig(**kwargs)


def test_a_bumpless_law_start_keeps_a_constant_action_off_the_joints_in_every_episode():
    """``posture_integral_start="action"``: the law's offsets start at ``-action_scale a_0``, so that
    under a constant action ``q_des = q_nom + offset + action_scale a`` is the zero action's at every
    step (no clipping binds) and the robot moves exactly as under the zero action, episode after
    episode; with the "zero" start the same action moves it."""
    n_steps, bias = 60, 0.3

    def run(a_value, **kw):
        env = hb.HumanoidBalanceEnv(scenario={}, reset_noise_scale=0.0, posture_integral=2.5, **kw)
        q = []
        for seed in (0, 1):
            env.reset(seed=seed)
            a = np.full(env.action_space.shape[0], a_value)
            for _ in range(n_steps):
                _, _, term, _, _ = env.step(a)
                assert not term
                q.append(env.data.qpos.copy())
        return env, np.array(q)

    env, zero = run(0.0)
    _, bumpless = run(bias, posture_integral_start="action")
    _, plain = run(bias)
    act = env._const.qpos_act
    np.testing.assert_allclose(bumpless, zero, rtol=0.0, atol=1e-9)
    assert np.abs(plain[:, act] - zero[:, act]).max() > 0.01      # the "zero" start lets the offset act


def test_a_bumpless_start_window_takes_up_every_change_of_the_action_inside_it():
    """``posture_integral_start_s``: inside the window the law's offsets take up each change of the
    action, so that an action that ramps up over the window's steps and then holds moves the robot
    exactly as the zero action does; absorbing the first step only (``0.0``) lets the ramp act."""
    n_steps, bias, window = 60, 0.3, 0.1

    def run(**kw):
        env = hb.HumanoidBalanceEnv(scenario={}, reset_noise_scale=0.0, posture_integral=2.5, **kw)
        steps_in = round(window * env.config.policy_hz)
        env.reset(seed=0)
        q = []
        for t in range(n_steps):
            ramp = bias * min(1.0, (t + 1) / steps_in) if kw else 0.0
            env.step(np.full(env.action_space.shape[0], ramp))
            q.append(env.data.qpos.copy())
        return env, np.array(q)

    env, zero = run()
    _, windowed = run(posture_integral_start="action", posture_integral_start_s=window)
    _, first = run(posture_integral_start="action", posture_integral_start_s=0.0)
    act = env._const.qpos_act
    np.testing.assert_allclose(windowed, zero, rtol=0.0, atol=1e-9)
    assert np.abs(first[:, act] - zero[:, act]).max() > 0.01


def test_observe_set_point_false_leaves_the_law_state_out_of_the_observation():
    seen = hb.HumanoidBalanceEnv(scenario={}, posture_integral=2.5)     # no observation noise to draw
    hidden = hb.HumanoidBalanceEnv(scenario={}, posture_integral=2.5, observe_set_point=False)
    n_a = seen.action_space.shape[0]
    assert "set_point" in seen.observation_structure and "set_point" not in hidden.observation_structure
    assert hidden.observation_space.shape[0] == seen.observation_space.shape[0] - n_a
    o_seen, _ = seen.reset(seed=3)
    o_hidden, _ = hidden.reset(seed=3)
    a = np.full(n_a, 0.2)
    for _ in range(5):                                # the same motion; only the observation differs
        o_seen, *_ = seen.step(a)
        o_hidden, *_ = hidden.step(a)
    np.testing.assert_array_equal(seen.data.qpos, hidden.data.qpos)
    sl = seen._const.obs_slices["set_point"]
    np.testing.assert_array_equal(np.delete(o_seen, np.arange(sl.start, sl.stop)), o_hidden)


def test_the_observation_filter_is_the_one_pole_low_pass_of_the_joint_entries_from_the_reset_on():
    """``obs_filter_hz``: the joint_pos and joint_vel entries are the one-pole filter of the
    unfiltered env's (the same seed, actions and noise draws: the observation does not act on the
    physics), started at the reset's; every other entry is the unfiltered one."""
    from propgc_env.filters import low_pass_alpha
    raw_env, env = hb.HumanoidBalanceEnv(), hb.HumanoidBalanceEnv(obs_filter_hz=5.0)
    n = len(env.robot.joints)
    alpha = low_pass_alpha(5.0, env.config.policy_hz)
    raw, _ = raw_env.reset(seed=4)
    obs, _ = env.reset(seed=4)
    state = raw[:2 * n].astype(float)
    rng = np.random.default_rng(0)
    for t in range(40):
        np.testing.assert_allclose(obs[:2 * n], state.astype(np.float32), rtol=1e-6, atol=1e-9)
        np.testing.assert_array_equal(obs[2 * n:], raw[2 * n:])
        a = rng.uniform(-0.3, 0.3, env.action_space.shape)
        raw, *_ = raw_env.step(a)
        obs, *_ = env.step(a)
        state += alpha * (raw[:2 * n].astype(float) - state)
    assert np.abs(obs[:n] - raw[:n]).max() > 1e-4       # the noise is smoothed, not passed


@pytest.mark.parametrize("value", [0.0, -1.0, 25.5])
def test_obs_filter_hz_is_checked_naming_it(value):
    from propgc_env.envs.config import EnvConfig
    with pytest.raises(ValueError, match="obs_filter_hz"):
        EnvConfig(obs_filter_hz=value)


@pytest.mark.parametrize("kwargs", [
    dict(posture_integral=2.5, posture_integral_start_s=0.1),
    dict(posture_integral=2.5, posture_integral_start="action", posture_integral_start_s=-0.1),
    dict(posture_integral=2.5, observe_set_point="no"),
])
def test_the_start_window_and_observe_set_point_are_checked_naming_them(kwargs):
    from propgc_env.envs.config import EnvConfig
    name = next(k for k in kwargs if k != "posture_integral")
    with pytest.raises(ValueError, match=name):
        EnvConfig(**kwargs)


@pytest.mark.parametrize("kwargs", [
    dict(posture_integral=2.5, posture_integral_start="first"),
    dict(posture_integral_start="action"),
    dict(posture_integral=2.5, set_point_rate=0.5, posture_integral_start="action"),
    dict(posture_integral=2.5, posture_integral_reference="command", posture_integral_start="action"),
])
def test_posture_integral_start_is_checked_naming_it(kwargs):
    from propgc_env.envs.config import EnvConfig
    with pytest.raises(ValueError, match="posture_integral_start"):
        EnvConfig(**kwargs)
