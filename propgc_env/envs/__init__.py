"""Gymnasium environments; importing ``propgc_env`` registers them.

* ``propgc_env/HumanoidBalance-v4``: :class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv`
  with its defaults (``HumanoidBalanceEnv()`` built directly is v4; residual balance on top of the
  compliant, gravity-compensated backbone; its docstring is the manual): v3 with the band **held
  while a sole is tilted** (``direct_band_hold_deg`` 3°: a heel-off stance after a diagonal push
  is compensated from the readings for as long as it lasts, not forgotten at the band's 0.64 s
  time constant; issue 16, docs/reproduction.md §8).
* ``propgc_env/HumanoidBalance-v3``: v2 with the blend's **direct band** (``direct_band_hz``, the
  robot's: 0.25-30 Hz unless its file says otherwise; issue 16: the blend at DC, the readings as
  measured in the band where a push lives; docs/reproduction.md §8).
* ``propgc_env/HumanoidBalance-v2``: the blend without the band on a 5 ms ``implicitfast``
  physics step: v1's controller, 3.2x the simulated seconds per wall second, chosen by
  ``benchmarks/physics_step.py`` (``docs/physics.md``). Kept for the models trained on it.
* ``propgc_env/HumanoidBalance-v1``: the stabilised backbone (``proportional_blend``) and
  compliant gains from the robot's dynamics, on the robot model's own step (1 ms Euler for the
  built-in robots).
* ``propgc_env/HumanoidBalance-v0``: v1 with v0's defaults pinned (the paper's ``proportional``
  backbone, compliant gains 0.1 x stiff kp and 3 x stiff kd), kept so that runs and models made
  on v0 reproduce.

Each older id is registered with its full difference from the class's defaults (``V3_KWARGS`` ...
``V0_KWARGS``, :data:`VERSION_KWARGS`), so ``HumanoidBalanceEnv(**V1_KWARGS)`` is v1, and so on.

Episodes are truncated by the env itself (``max_episode_seconds``), so no
``max_episode_steps`` is registered and gym.make adds no TimeLimit. Every id's
``vector_entry_point`` is :class:`~propgc_env.envs.vector.HumanoidBalanceVectorEnv` (N worlds in
one process, on threads): ``gym.make_vec(id, num_envs=N)`` returns it (``vectorization_mode="sync"``
or ``"async"`` still give Gymnasium's own). The entry points are strings: registering imports
nothing heavy.
"""

from __future__ import annotations

import gymnasium

HUMANOID_BALANCE_ID = "propgc_env/HumanoidBalance-v4"
HUMANOID_BALANCE_V3_ID = "propgc_env/HumanoidBalance-v3"
HUMANOID_BALANCE_V2_ID = "propgc_env/HumanoidBalance-v2"
HUMANOID_BALANCE_V1_ID = "propgc_env/HumanoidBalance-v1"
HUMANOID_BALANCE_V0_ID = "propgc_env/HumanoidBalance-v0"

V4_KWARGS: dict = {}
"""v4's defaults where they differ from the class's: none, v4 is the class (``HumanoidBalanceEnv()``
built directly is v4)."""

V3_KWARGS = {**V4_KWARGS, "direct_band_hold_deg": None, "timestep": 0.005}
"""v3's defaults where they differ from the class's: v4 without the band's hold on a tilted sole,
on 5 ms whatever the robot file's ``env_timestep`` (v4's ``timestep="robot"``)."""

V2_KWARGS = {**V3_KWARGS, "direct_band_hz": None}
"""v2's defaults where they differ from the class's: v3 without the direct band (the blend alone), on
the class's 5 ms ``implicitfast`` physics step (issue 9)."""

V1_KWARGS = {**V2_KWARGS, "timestep": None, "integrator": None}
"""v1's defaults where they differ from the class's: v2 on the robot model's own physics step and
integrator (1 ms Euler for the built-in robots)."""

V0_KWARGS = {**V1_KWARGS, "backbone": "proportional", "gain_rule": "ratios", "impedance_kp_ratio": 0.1,
             "impedance_kd_ratio": 3.0}
"""v0's defaults where they differ from the class's: v1 with the paper's ``proportional`` backbone and
compliant gains 0.1 x stiff kp, 3 x stiff kd."""

VERSION_KWARGS = {HUMANOID_BALANCE_ID: V4_KWARGS, HUMANOID_BALANCE_V3_ID: V3_KWARGS,
                  HUMANOID_BALANCE_V2_ID: V2_KWARGS, HUMANOID_BALANCE_V1_ID: V1_KWARGS,
                  HUMANOID_BALANCE_V0_ID: V0_KWARGS}
"""Each registered id -> its keywords where they differ from the class's defaults (what it is
registered with)."""

_ENTRY = "propgc_env.envs.humanoid_balance:HumanoidBalanceEnv"
_VECTOR_ENTRY = "propgc_env.envs.vector:HumanoidBalanceVectorEnv"
for _id, _kwargs in VERSION_KWARGS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_ENTRY, vector_entry_point=_VECTOR_ENTRY, kwargs=dict(_kwargs))



def make_version(env_id: str, **kwargs):
    """``gymnasium.make(env_id, **kwargs)`` of a version chosen on purpose (an older one, for a
    comparison or a model trained on it), without Gymnasium's "out of date" warning."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is out of date", category=DeprecationWarning)
        return gymnasium.make(env_id, **kwargs)


__all__ = ["make_version", "VERSION_KWARGS", "V4_KWARGS", "V3_KWARGS", "V2_KWARGS", "V1_KWARGS", "V0_KWARGS",
           "HUMANOID_BALANCE_ID", "HUMANOID_BALANCE_V3_ID", "HUMANOID_BALANCE_V2_ID", "HUMANOID_BALANCE_V1_ID",
           "HUMANOID_BALANCE_V0_ID"]
