"""Gymnasium environments; importing ``propgc_env`` registers them.

* ``propgc_env/HumanoidBalance-v0``: :class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv`
  (residual balance on top of the compliant, gravity-compensated backbone; its docstring is the
  manual). Episodes are truncated by the env itself (``max_episode_seconds``), so no
  ``max_episode_steps`` is registered and gym.make adds no TimeLimit.

The entry point is a string: registering imports nothing heavy.
"""

from __future__ import annotations

import gymnasium

HUMANOID_BALANCE_ID = "propgc_env/HumanoidBalance-v0"

if HUMANOID_BALANCE_ID not in gymnasium.registry:
    gymnasium.register(id=HUMANOID_BALANCE_ID,
                       entry_point="propgc_env.envs.humanoid_balance:HumanoidBalanceEnv")

__all__ = ["HUMANOID_BALANCE_ID"]
