"""Gymnasium environments; importing ``propgc_env`` registers them.

* ``propgc_env/HumanoidBalance-v1``: :class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv`
  with its defaults (residual balance on top of the compliant, gravity-compensated backbone;
  its docstring is the manual): the stabilised backbone (``proportional_blend``) and compliant
  gains from the robot's dynamics.
* ``propgc_env/HumanoidBalance-v0``: the same class with v0's defaults pinned (the paper's
  ``proportional`` backbone, compliant gains 0.1 x stiff kp and 3 x stiff kd), kept so that
  runs and models made on v0 reproduce.

Episodes are truncated by the env itself (``max_episode_seconds``), so no
``max_episode_steps`` is registered and gym.make adds no TimeLimit. The entry point is a
string: registering imports nothing heavy.
"""

from __future__ import annotations

import gymnasium

HUMANOID_BALANCE_ID = "propgc_env/HumanoidBalance-v1"
HUMANOID_BALANCE_V0_ID = "propgc_env/HumanoidBalance-v0"

V0_KWARGS = {"backbone": "proportional", "gain_rule": "ratios", "impedance_kp_ratio": 0.1, "impedance_kd_ratio": 3.0}
"""v0's defaults where they differ from the class's (v1's)."""

_ENTRY = "propgc_env.envs.humanoid_balance:HumanoidBalanceEnv"
for _id, _kwargs in ((HUMANOID_BALANCE_ID, {}), (HUMANOID_BALANCE_V0_ID, V0_KWARGS)):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_ENTRY, kwargs=dict(_kwargs))

__all__ = ["HUMANOID_BALANCE_ID", "HUMANOID_BALANCE_V0_ID"]
