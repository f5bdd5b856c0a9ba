"""The batched env (propgc_env.envs.vector): world i reproduces the single env step by step,
through autoresets, for every scenario file and every backbone; its bad-input errors; worlds
that never touch each other."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode

import propgc_env  # noqa: F401  (registers the ids)
from propgc_env.controller import ESTIMATORS
from propgc_env.envs import HUMANOID_BALANCE_ID, V4_KWARGS
from propgc_env.envs.scenario import SCENARIO_DIR, available_scenarios
from propgc_env.envs.vector import ClosedEnvError, HumanoidBalanceVectorEnv, vector_info

RTOL = 1e-9
"""Relative tolerance of the equivalence (the worlds run the single env's code: in practice 0)."""

SHORT = {"max_episode_seconds": 0.3, "fall_tilt": 0.06}
"""15-step episodes, and a fall at 0.06 rad of tilt, which random actions reach in some of them:
every rollout below goes through terminations and truncations, hence autoresets."""


def _early(name: str) -> dict:
    """The scenario file ``name`` with its loads and pushes moved into the first 0.25 s, so that
    they act within the short episodes."""
    raw = yaml.safe_load((SCENARIO_DIR / f"{name}.yaml").read_text())
    for part in ("loads", "pushes"):
        if part in raw:
            raw[part]["t_range"] = [0.02, 0.25]
    return raw


def _make_vec(n: int, mode: AutoresetMode, threads: int = 2, **kwargs) -> HumanoidBalanceVectorEnv:
    env = gym.make_vec(HUMANOID_BALANCE_ID, num_envs=n, vectorization_mode="vector_entry_point",
                       num_threads=threads, autoreset_mode=mode, **kwargs)
    assert isinstance(env, HumanoidBalanceVectorEnv)
    return env


def _close(a, b, where: str) -> None:
    """``a`` (the batched env's entry) equals ``b`` (the single env's) to :data:`RTOL`."""
    if isinstance(b, dict):
        assert set(a) == set(b), where
        for k in b:
            _close(a[k], b[k], f"{where}.{k}")
    elif isinstance(b, (np.ndarray, float)) and not isinstance(b, bool):
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=0.0, err_msg=where)
    else:
        assert a == b, where


def _world_info(infos: dict, i: int) -> dict:
    """World ``i``'s entries of a vector info (the keys whose ``_key`` mask holds it)."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_") or not infos[f"_{key}"][i]:
            continue
        out[key] = _world_info(value, i) if isinstance(value, dict) else value[i]
    return out


def _check_equivalent(kwargs: dict, n: int, seed: int, steps: int, mode: AutoresetMode,
                      threads: int = 2) -> tuple[int, int]:
    """Step ``n`` batched worlds (on ``threads`` threads) and ``n`` single envs (reset with ``seed +
    i``) with the same random actions, autoresetting the singles as ``mode`` says, and compare
    everything; returns the numbers of terminations and truncations seen."""
    vec = _make_vec(n, mode, threads, **kwargs)
    singles = [gym.make(HUMANOID_BALANCE_ID, **kwargs) for _ in range(n)]
    obs, infos = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=seed + i)
        _close(obs[i] if not isinstance(o, dict) else {k: v[i] for k, v in obs.items()}, o, f"reset obs {i}")
        _close(_world_info(infos, i), info, f"reset info {i}")
    rng = np.random.default_rng(seed)
    ended = np.zeros(n, dtype=bool)
    counts = [0, 0]
    for t in range(steps):
        actions = rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32)
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        for i, env in enumerate(singles):
            final = None
            if mode == AutoresetMode.NEXT_STEP and ended[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = env.step(actions[i])
                if mode == AutoresetMode.SAME_STEP and (te or tr):
                    final = (o, info)
                    o, info = env.reset()
            where = f"step {t}, world {i}"
            _close(obs[i] if not isinstance(o, dict) else {k: v[i] for k, v in obs.items()}, o, where + " obs")
            _close(float(rewards[i]), r, where + " reward")
            assert (terminated[i], truncated[i]) == (te, tr), where
            world = _world_info(infos, i)
            if final is not None:
                _close(world.pop("final_obs"), final[0], where + " final_obs")
                _close(world.pop("final_info"), final[1], where + " final_info")
            _close(world, info, where + " info")
            ended[i] = te or tr
            counts[0] += te
            counts[1] += tr
    vec.close()
    return counts[0], counts[1]


CASES = ([{"scenario": _early(name)} for name in available_scenarios()]
         + [{"scenario": _early("hard"), "backbone": b} for b in ESTIMATORS if b != "proportional_blend"]
         + [{"scenario": _early("hard"), "privileged_obs": True, "diagnostics": True}]
         + [{"scenario": _early("hard"), "posture_integral": 2.5, "posture_integral_start": "action"},
            {"scenario": _early("hard"), "posture_integral": 2.5, "posture_integral_start": "action",
             "posture_integral_start_s": 0.1, "observe_set_point": False},
            {"scenario": _early("hard"), "obs_filter_hz": 5.0, "action_filter_hz": 4.0}])
IDS = ([f"scenario={name}" for name in available_scenarios()]
       + [f"backbone={b}" for b in ESTIMATORS if b != "proportional_blend"] + ["privileged+diagnostics",
                                                                              "bumpless-law", "bumpless-window-hidden",
                                                                              "filters"])


@pytest.mark.kernels
@pytest.mark.parametrize("kwargs", CASES, ids=IDS)
def test_world_i_reproduces_the_single_env_reset_with_seed_plus_i_through_autoresets(kwargs):
    terminated, truncated = _check_equivalent({**SHORT, **kwargs}, n=2, seed=11, steps=32,
                                              mode=AutoresetMode.NEXT_STEP)
    assert terminated + truncated >= 2                    # at least one autoreset per world on average


@pytest.mark.kernels
def test_same_step_autoreset_reports_the_final_observation_and_info():
    terminated, truncated = _check_equivalent({**SHORT, "scenario": _early("hard")}, n=3, seed=5, steps=36,
                                              mode=AutoresetMode.SAME_STEP)
    assert terminated > 0 and truncated > 0


def test_the_short_episodes_end_in_falls_and_time_limits_also_on_one_thread():
    """The cases above go through both kinds of episode end (else they would not test autoreset);
    the serial path (one thread) gives the same worlds."""
    t, tr = _check_equivalent({**SHORT, "scenario": "default"}, n=2, seed=11, steps=32, mode=AutoresetMode.NEXT_STEP,
                              threads=1)
    assert t > 0 and tr > 0


# ------------------------------------------------------------------ the Gymnasium vector API


def test_make_vec_returns_the_batched_env_with_its_autoreset_mode_in_metadata():
    env = gym.make_vec(HUMANOID_BALANCE_ID, num_envs=3)
    assert isinstance(env, HumanoidBalanceVectorEnv)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    single = gym.make(HUMANOID_BALANCE_ID)
    assert env.single_observation_space == single.observation_space
    assert env.single_action_space == single.action_space
    assert env.observation_space.shape == (3, *single.observation_space.shape)
    assert env.action_space.shape == (3, *single.action_space.shape)
    assert env.get_attr("dt") == (single.unwrapped.dt,) * 3
    same = gym.make_vec(HUMANOID_BALANCE_ID, num_envs=2, autoreset_mode="SameStep")
    assert same.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    sync = gym.make_vec(HUMANOID_BALANCE_ID, num_envs=2, vectorization_mode="sync")
    assert isinstance(sync, gym.vector.SyncVectorEnv)    # Gymnasium's own modes still there
    for e in (env, same, sync):
        e.close()


def _same_vector_info(a: dict, b: dict) -> None:
    assert list(a) == list(b)                             # the same keys in the same order
    for k in b:
        if isinstance(b[k], dict):
            _same_vector_info(a[k], b[k])
        else:
            assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, k
            for x, y in zip(a[k], b[k]):
                assert np.array_equal(x, y, equal_nan=True) if isinstance(y, np.ndarray) else x == y, k


def test_vector_info_is_gymnasiums_add_info_world_by_world():
    env = HumanoidBalanceVectorEnv(num_envs=3, num_threads=2, autoreset_mode="SameStep", privileged_obs=True,
                                   diagnostics=True, **{**SHORT, "scenario": _early("hard")}, **V4_KWARGS)
    cases = [env.reset_per_world(seed=1)[1],
             env.reset_per_world(seed=[4, None, 5], options={"reset_mask": np.array([True, False, True])})[1]]
    rng = np.random.default_rng(1)
    while len(cases) < 4:                                 # a step where some world ended, and the reset
        _, _, te, tr, infos, finals = env.step_per_world(rng.uniform(-1, 1, env.action_space.shape))
        if (te | tr).any() and not (te | tr).all():
            cases.append([info if f is None else {"final_obs": f[0], "final_info": f[1], **info}
                          for info, f in zip(infos, finals)])
            cases.append(env.reset_per_world(seed=[None, 2, None],
                                             options={"reset_mask": np.array([False, True, False])})[1])
    for world_infos in cases:
        expected: dict = {}
        for i, info in enumerate(world_infos):
            if info is not None:
                expected = env._add_info(expected, info, i)
        _same_vector_info(vector_info(world_infos), expected)
    env.close()


def test_reset_takes_a_seed_per_world_and_a_reset_mask():
    env = HumanoidBalanceVectorEnv(num_envs=3, num_threads=2, scenario="hard", **V4_KWARGS)
    single = gym.make(HUMANOID_BALANCE_ID, scenario="hard")
    obs, _ = env.reset(seed=[4, None, 9])
    np.testing.assert_array_equal(obs[0], single.reset(seed=4)[0])
    np.testing.assert_array_equal(obs[2], single.reset(seed=9)[0])
    env.step(np.zeros(env.action_space.shape))
    before = env.get_attr("data")[0].qpos.copy()
    obs2, info = env.reset(seed=[None, None, 9], options={"reset_mask": np.array([False, False, True])})
    np.testing.assert_array_equal(obs2[2], obs[2])
    np.testing.assert_array_equal(env.get_attr("data")[0].qpos, before)     # world 0 not reset
    assert info["_time"].tolist() == [False, False, True]
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": np.zeros(3, dtype=bool)})
    env.close()


def test_call_get_attr_and_set_attr_reach_every_world():
    env = HumanoidBalanceVectorEnv(num_envs=2, num_threads=1, **V4_KWARGS)
    assert env.call("backbone_hz") == (200, 200)
    env.set_attr("tag", ["a", "b"])
    assert env.get_attr("tag") == ("a", "b")
    env.set_attr("tag", "c")
    assert env.get_attr("tag") == ("c", "c")
    with pytest.raises(ValueError, match="values"):
        env.set_attr("tag", [1, 2, 3])
    env.close()


def test_render_draws_the_chosen_world():
    try:
        env = HumanoidBalanceVectorEnv(num_envs=2, num_threads=1, render_mode="rgb_array", render_world=1,
                                       width=64, height=48)
        env.reset(seed=0)
        frame = env.render()
    except Exception as e:                               # no EGL / OSMesa on this machine
        pytest.skip(f"offscreen rendering unavailable: {e}")
    assert frame.shape == (48, 64, 3) and frame.std() > 5
    np.testing.assert_array_equal(frame, env.envs[1].render())
    env.close()


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("kwargs, name", [
    ({"num_envs": 0}, "num_envs"),
    ({"num_envs": 2, "num_threads": 0}, "num_threads"),
    ({"num_envs": 2, "autoreset_mode": "Disabled"}, "autoreset_mode"),
    ({"num_envs": 2, "render_world": 2}, "render_world"),
    ({"num_envs": 1, "render_mode": "human"}, "render_mode"),
    ({"num_envs": 1, "action_scale": -1.0}, "action_scale"),     # the single env's own checks
])
def test_bad_arguments_raise_naming_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        HumanoidBalanceVectorEnv(**kwargs)


def test_bad_actions_and_a_closed_env_raise_naming_the_argument_and_step_no_world():
    env = HumanoidBalanceVectorEnv(num_envs=3, num_threads=2, **V4_KWARGS)
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(env.action_space.shape))
    env.reset(seed=0, options={"reset_mask": np.array([True, False, True])})
    with pytest.raises(ResetNeeded, match=r"worlds \[1\]"):
        env.step(np.zeros(env.action_space.shape))
    env.reset(seed=0)
    qpos = [d.qpos.copy() for d in env.get_attr("data")]
    with pytest.raises(ValueError, match=r"actions must have shape \(3, 15\)"):
        env.step(np.zeros((2, 15)))
    bad = np.zeros(env.action_space.shape)
    bad[1, 4] = np.nan
    with pytest.raises(ValueError, match="world 1"):
        env.step(bad)
    for before, d in zip(qpos, env.get_attr("data")):
        np.testing.assert_array_equal(d.qpos, before)
    env.close()
    with pytest.raises(ClosedEnvError, match="closed"):
        env.step(np.zeros(env.action_space.shape))
    with pytest.raises(ValueError, match="closed"):
        env.reset()


def test_a_diverging_world_ends_its_own_episode_and_touches_no_other():
    kwargs = {"num_envs": 3, "num_threads": 2, "scenario": "hard", **V4_KWARGS}
    hit, clean = HumanoidBalanceVectorEnv(**kwargs), HumanoidBalanceVectorEnv(**kwargs)
    for env in (hit, clean):
        env.reset(seed=3)
    hit.envs[1].data.qvel[:] = 1e10                       # world 1 blows up (MuJoCo's bad-qacc warning)
    hit.envs[2].data.qvel[:] = np.nan                     # world 2 gets a NaN state (MuJoCo resets its data)
    rng = np.random.default_rng(0)
    for t in range(6):
        a = rng.uniform(-1, 1, hit.action_space.shape)
        o_h, r_h, te_h, tr_h, _ = hit.step(a)
        o_c, r_c, te_c, tr_c, _ = clean.step(a)
        np.testing.assert_array_equal(o_h[0], o_c[0])     # world 0 as if nothing happened
        assert r_h[0] == r_c[0] and te_h[0] == te_c[0]
        assert np.isfinite(o_h).all() and np.isfinite(r_h).all()
        if t == 0:
            assert te_h[1] and not te_c[1]                # the diverged world terminated
        if t == 1:
            assert r_h[1] == 0.0 and not te_h[1]          # and was reset (NEXT_STEP)
    hit.close()
    clean.close()
