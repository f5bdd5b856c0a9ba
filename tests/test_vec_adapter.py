"""agents.vec: the batched env as an SB3 VecEnv gives what DummyVecEnv over Monitor-wrapped single
envs gives, step for step (observations, rewards, dones, infos with terminal_observation,
TimeLimit.truncated and Monitor's episode); agents.train picks it for more than two envs and
agents.evaluate scores the same episodes through it."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

import propgc_env  # noqa: F401  (registers the ids)
from agents import evaluate as ev
from agents.envs import resolve_vec
from agents.runs import RunError
from agents.train import Args, train
from agents.vec import BatchedVecEnv
from propgc_env.envs import HUMANOID_BALANCE_ID

SHORT = {"scenario": "hard", "max_episode_seconds": 0.3, "fall_tilt": 0.06}
"""15-step episodes that random actions sometimes fell: both kinds of episode end."""


def _same_info(a: dict, b: dict, where: str) -> None:
    assert set(a) == set(b), where
    for k in b:
        if k == "episode":                                # "t" is wall time
            assert (a[k]["r"], a[k]["l"]) == (b[k]["r"], b[k]["l"]), where
        elif isinstance(b[k], dict):
            _same_info(a[k], b[k], f"{where}.{k}")
        elif isinstance(b[k], np.ndarray):
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"{where}.{k}")
        else:
            assert a[k] == b[k], f"{where}.{k}"


@pytest.mark.kernels
def test_batched_vecenv_steps_as_dummy_vecenv_over_monitored_single_envs():
    n = 3
    batched = BatchedVecEnv(HUMANOID_BALANCE_ID, n, SHORT, num_threads=2)
    dummy = DummyVecEnv([lambda: Monitor(gym.make(HUMANOID_BALANCE_ID, **SHORT)) for _ in range(n)])
    assert isinstance(batched, VecEnv) and batched.env_is_wrapped(Monitor) == [True] * n
    for venv in (batched, dummy):
        venv.seed(21)
    np.testing.assert_array_equal(batched.reset(), dummy.reset())
    for a, b in zip(batched.reset_infos, dummy.reset_infos):
        _same_info(a, b, "reset info")
    rng = np.random.default_rng(0)
    ends = {True: 0, False: 0}
    for t in range(40):
        actions = rng.uniform(-1, 1, (n, *batched.action_space.shape)).astype(np.float32)
        o_b, r_b, d_b, i_b = batched.step(actions)
        o_d, r_d, d_d, i_d = dummy.step(actions)
        np.testing.assert_array_equal(o_b, o_d)
        np.testing.assert_array_equal(r_b, r_d)
        assert r_b.dtype == r_d.dtype and d_b.dtype == d_d.dtype
        np.testing.assert_array_equal(d_b, d_d)
        for i in range(n):
            _same_info(i_b[i], i_d[i], f"step {t}, env {i}")
            if d_b[i]:
                ends[i_b[i]["TimeLimit.truncated"]] += 1
                _same_info(batched.reset_infos[i], dummy.reset_infos[i], f"reset info {t}, {i}")
    assert ends[True] > 0 and ends[False] > 0                # time limits and falls both seen
    assert batched.get_attr("dt") == dummy.get_attr("dt")
    rows_b, rows_d = batched.get_attr("output_rows", indices=[1])[0], dummy.get_attr("output_rows", indices=[1])[0]
    assert rows_b["out"].tolist() == rows_d["out"].tolist()
    batched.set_attr("tag", 5, indices=[0, 2])
    assert [getattr(e, "tag", None) for e in batched.env.envs] == [5, None, 5]
    batched.close()
    dummy.close()


def test_auto_vec_is_batched_past_two_envs_of_an_env_that_has_it():
    assert resolve_vec("auto", HUMANOID_BALANCE_ID, 3) == "batched"
    assert resolve_vec("auto", HUMANOID_BALANCE_ID, 2) == "subproc"
    assert resolve_vec("auto", "Pendulum-v1", 8) == "subproc"
    assert resolve_vec("dummy", HUMANOID_BALANCE_ID, 8) == "dummy"
    with pytest.raises(RunError, match="vec"):
        resolve_vec("threads", HUMANOID_BALANCE_ID, 8)
    with pytest.raises(ValueError, match="env_id"):
        BatchedVecEnv("Pendulum-v1", 2)


TINY = f"""
{HUMANOID_BALANCE_ID}:
  n_envs: 3
  n_timesteps: 48
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {{net_arch: [16, 16]}}
  env_kwargs: {json.dumps(SHORT)}
  n_steps: 16
  batch_size: 24
  n_epochs: 1
"""


def test_train_uses_the_batched_env_and_evaluate_scores_the_same_episodes_through_it(tmp_path):
    config = tmp_path / "ppo.yml"
    config.write_text(TINY)
    run = train(Args(algo="ppo", env_id=HUMANOID_BALANCE_ID, config=str(config), seed=2, out=str(tmp_path / "run"),
                     eval_freq=0, final_eval_episodes=0, progress_bar=False, tensorboard=False, verbose=0))
    record = json.loads((run / "run.json").read_text())
    assert record["vec"] == "batched" and record["n_timesteps"] == 48
    dummy = ev.evaluate_run(run, episodes=2, zero_action=True, seed=3)
    batched = ev.evaluate_run(run, episodes=2, zero_action=True, seed=3, vec="batched")
    for arm in ("policy", "zero_action"):
        assert batched[arm] == dummy[arm]


def test_vec_threads_reach_the_batched_env_and_are_checked():
    from agents.config import config_path, load_train_config
    from agents.envs import make_vec_env
    from agents.train import Args

    config = load_train_config(config_path("ppo"), HUMANOID_BALANCE_ID)
    venv = make_vec_env(config, 3, seed=0, vec="batched", vec_threads=1)
    assert venv.venv.env.num_threads == 1                  # under VecNormalize
    venv.close()
    with pytest.raises(ValueError, match="--vec-threads"):
        Args(vec_threads=-1)
