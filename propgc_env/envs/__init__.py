"""Gymnasium environments; importing ``propgc_env`` registers them.

* ``propgc_env/HumanoidBalance-v4``: :class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv`
  (residual balance on top of the compliant, gravity-compensated backbone; its docstring is the
  manual): v3 with the band **held while a sole is tilted** (``direct_band_hold_deg`` 3°: a
  heel-off stance after a diagonal push is compensated from the readings for as long as it
  lasts, not forgotten at the band's 0.64 s time constant; issue 16, docs/reproduction.md §8).
* ``propgc_env/HumanoidBalance-v3``: v2 with the blend's **direct band** (``direct_band_hz``, the robot's: 0.25-30 Hz
  unless its file says otherwise; issue 16: the blend at DC, the readings as measured in the
  band where a push lives; docs/reproduction.md §8).
* ``propgc_env/HumanoidBalance-v2``: the blend without the band on a 5 ms ``implicitfast``
  physics step: v1's controller, 3.2x the simulated seconds per wall second, chosen by
  ``benchmarks/physics_step.py`` (``docs/physics.md``). Kept for the models trained on it.
* ``propgc_env/HumanoidBalance-v1``: the class with its defaults: the stabilised backbone
  (``proportional_blend``) and compliant gains from the robot's dynamics, on the robot model's
  own step (1 ms Euler for the built-in robots).
* ``propgc_env/HumanoidBalance-v0``: the same class with v0's defaults pinned (the paper's
  ``proportional`` backbone, compliant gains 0.1 x stiff kp and 3 x stiff kd), kept so that
  runs and models made on v0 reproduce.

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

V2_KWARGS = {"timestep": 0.005, "integrator": "implicitfast"}
"""v2's defaults where they differ from the class's (v1's): the physics step (issue 9)."""

V3_KWARGS = {**V2_KWARGS, "direct_band_hz": "robot"}
"""v3's defaults where they differ from the class's (v1's): v2's plus the robot's direct band
(``RobotConfig.direct_band_hz``, default 0.25-30 Hz; issue 16)."""

V4_KWARGS = {**V3_KWARGS, "direct_band_hold_deg": 3.0}
"""v4's defaults where they differ from the class's (v1's): v3's plus the band's hold on a sole
tilted beyond 3° (issue 16). The flat stance tilts its soles by 0.1° or less and a heel-off
stance by 4-8°; on the basin map's validation seeds any threshold from 2° to 4° closed the same
cells, and 1° made jvrc1's (45°, 160 N) cell worse (docs/reproduction.md §8)."""

V0_KWARGS = {"backbone": "proportional", "gain_rule": "ratios", "impedance_kp_ratio": 0.1, "impedance_kd_ratio": 3.0}
"""v0's defaults where they differ from the class's (v1's)."""

_ENTRY = "propgc_env.envs.humanoid_balance:HumanoidBalanceEnv"
_VECTOR_ENTRY = "propgc_env.envs.vector:HumanoidBalanceVectorEnv"
for _id, _kwargs in ((HUMANOID_BALANCE_ID, V4_KWARGS), (HUMANOID_BALANCE_V3_ID, V3_KWARGS),
                     (HUMANOID_BALANCE_V2_ID, V2_KWARGS), (HUMANOID_BALANCE_V1_ID, {}),
                     (HUMANOID_BALANCE_V0_ID, V0_KWARGS)):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_ENTRY, vector_entry_point=_VECTOR_ENTRY, kwargs=dict(_kwargs))



def make_version(env_id: str, **kwargs):
    """``gymnasium.make(env_id, **kwargs)`` of a version chosen on purpose (an older one, for a
    comparison or a model trained on it), without Gymnasium's "out of date" warning."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is out of date", category=DeprecationWarning)
        return gymnasium.make(env_id, **kwargs)


__all__ = ["make_version", "HUMANOID_BALANCE_ID", "HUMANOID_BALANCE_V3_ID", "HUMANOID_BALANCE_V2_ID", "HUMANOID_BALANCE_V1_ID", "HUMANOID_BALANCE_V0_ID"]
