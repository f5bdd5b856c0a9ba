"""SB3's ``VecEnv`` over the batched env (:mod:`propgc_env.envs.vector`): all the worlds in one
process, stepped on threads, one call per vector step (no pipes, no per-env Python in SB3).

It behaves as ``DummyVecEnv`` over ``Monitor``-wrapped single envs does (tested step for step):

* the batched env runs in Gymnasium's SAME_STEP autoreset mode: a world whose episode ended
  returns its reset observation, and that step's info (the final step's) holds
  ``terminal_observation``; the reset's info goes to :attr:`reset_infos`;
* every step's info holds ``TimeLimit.truncated`` (truncated and not terminated), SB3's way to
  tell a time limit from a termination (:func:`agents.episodes.fell` reads it);
* the info of a world whose episode ended holds ``episode`` = ``{"r", "l", "t"}`` as SB3's
  ``Monitor`` writes it (raw return, length, wall time since the env was made), which SB3's logs,
  ``evaluate_policy`` and :mod:`agents.evaluate` read; :meth:`env_is_wrapped` says True for
  ``Monitor`` for that reason.

Seeds (:meth:`seed`) reach world i as ``seed + i`` at the next :meth:`reset`, as with SB3's
other VecEnvs.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import load_env_creator
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from propgc_env.envs.vector import HumanoidBalanceVectorEnv


class BatchedVecEnv(VecEnv):
    """``n_envs`` worlds of ``env_id`` (its registered ``vector_entry_point``, a
    :class:`HumanoidBalanceVectorEnv`) as an SB3 ``VecEnv``; ``num_threads`` as that env's
    (default: one per core, at most one per world). ``env_kwargs`` are the single env's."""

    def __init__(self, env_id: str, n_envs: int, env_kwargs: dict[str, Any] | None = None,
                 num_threads: int | None = None, render_mode: str | None = None):
        if not has_batched_env(env_id):
            raise ValueError(f"env_id: {env_id} has no batched env (its vector_entry_point is not "
                             f"HumanoidBalanceVectorEnv); use the dummy or subproc VecEnv")
        kwargs = dict(env_kwargs or {})
        if render_mode is not None:
            kwargs["render_mode"] = render_mode
        self.env = env = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                                      autoreset_mode=AutoresetMode.SAME_STEP, num_threads=num_threads, **kwargs)
        super().__init__(n_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None
        self._episode_rewards: list[list[float]] = [[] for _ in range(n_envs)]
        self._t_start = time.time()

    def reset(self) -> VecEnvObs:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        given = [o for o in self._options if o]
        if given and (len(given) != self.num_envs or any(o != given[0] for o in given)):
            raise ValueError("set_options: the batched env takes the same reset options for every world")
        obs, infos = self.env.reset_per_world(seed=seeds, options=given[0] if given else None)
        self.reset_infos = list(infos)
        self._episode_rewards = [[] for _ in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, infos, finals = self.env.step_per_world(self._actions)
        out = []
        for i in range(self.num_envs):
            ep = self._episode_rewards[i]
            ep.append(float(rewards[i]))
            final = finals[i]
            if final is None:
                info = dict(infos[i])
            else:                                   # as Monitor, then DummyVecEnv, write it
                info = dict(final[1])
                info["episode"] = {"r": round(sum(ep), 6), "l": len(ep), "t": round(time.time() - self._t_start, 6)}
                self._episode_rewards[i] = []
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if final is not None:
                info["terminal_observation"] = final[0]
                self.reset_infos[i] = infos[i]
            out.append(info)
        return obs, rewards.astype(np.float32), terminated | truncated, out

    def close(self) -> None:
        self.env.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """Every world's frame (``render_mode="rgb_array"``), as ``DummyVecEnv`` gives them."""
        return list(self.env.call("render"))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.env.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            setattr(self.env.envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        return [getattr(self.env.envs[i], method_name)(*method_args, **method_kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """True for SB3's ``Monitor`` (this VecEnv writes its ``episode`` info), False for any other wrapper."""
        return [issubclass(Monitor, wrapper_class)] * len(list(self._get_indices(indices)))


def has_batched_env(env_id: str) -> bool:
    """Whether ``env_id`` is registered with the batched env as its ``vector_entry_point``."""
    import propgc_env  # noqa: F401  registers the propgc_env ids

    try:
        entry = gym.spec(env_id).vector_entry_point
    except gym.error.Error:
        return False
    creator = load_env_creator(entry) if isinstance(entry, str) else entry
    return isinstance(creator, type) and issubclass(creator, HumanoidBalanceVectorEnv)
