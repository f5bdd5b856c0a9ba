"""Episode accounting on SB3 VecEnvs, shared by evaluation and the training logs: what counts as a
fall, and the per-episode sums of the env's reward terms.

A fall is an episode that ended by termination, not by the time limit: ``HumanoidBalance-v0``
terminates exactly when the robot falls (base too low or too tilted, or the simulation
diverging) and truncates at ``max_episode_seconds``.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any, Sequence

import numpy as np


def fell(info: dict[str, Any]) -> bool:
    """Whether the episode that just ended (its VecEnv ``done`` is set) was a fall, i.e. ended by
    termination.

    SB3's VecEnvs report done = terminated or truncated and, in that step's ``info``,
    ``"TimeLimit.truncated"`` = truncated and not terminated; so a done episode without it set
    was terminated.
    """
    return not info.get("TimeLimit.truncated", False)


class EpisodeTracker:
    """Running sums of ``info["reward_terms"]`` (when the env reports them) for each env of a VecEnv."""

    def __init__(self, n_envs: int):
        self._sums: list[dict[str, float]] = [defaultdict(float) for _ in range(n_envs)]

    def step(self, infos: Sequence[dict[str, Any]], dones: Sequence[bool]) -> list[tuple[dict[str, float], bool]]:
        """Add one VecEnv step; returns ``(term sums, fell)`` of each episode that ended in it."""
        ended = []
        for i, (info, done) in enumerate(zip(infos, dones)):
            for k, v in (info.get("reward_terms") or {}).items():
                self._sums[i][k] += float(v)
            if done:
                ended.append((dict(self._sums[i]), fell(info)))
                self._sums[i] = defaultdict(float)
        return ended


def play(venv, policy, seed: int) -> tuple[dict[str, float], np.ndarray, bool]:
    """One episode of ``policy`` (observations -> actions, batched) on a one-env VecEnv reset with
    ``seed``: the summed reward terms, the (steps, n_a) actions sent, and whether it fell."""
    venv.seed(seed)
    obs = venv.reset()
    tracker = EpisodeTracker(1)
    actions = []
    while True:
        a = policy(obs)
        obs, _, dones, infos = venv.step(a)
        actions.append(np.asarray(a[0], dtype=float))
        ended = tracker.step(infos, dones)
        if ended:
            terms, fall = ended[0]
            return terms, np.asarray(actions), fall
