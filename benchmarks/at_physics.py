"""pytest plugin: run tests at another physics step and integrator.

    PROPGC_PHYSICS="timestep=0.005 integrator=implicitfast scope=env" \\
        python -m pytest -p benchmarks.at_physics tests/test_mujoco_oracle.py tests/test_envs.py

``scope=env``: the env's defaults of ``timestep`` and ``integrator`` (and ``backbone_hz``, if
given) become the setting, as if the env's default were changed; the robot models, the
settling and the oracles' static states stay at the models' own step.
``scope=models``: every model :func:`propgc_env.robots.load` returns gets that
``opt.timestep`` and ``opt.integrator``, so the settling, the oracles' static states and the env
(whose default is the model's own step) all run at the setting.

Used to check the static exactness tests at a candidate default of
``benchmarks/physics_step.py`` (docs/physics.md). Tests that assert the 1 ms step itself
(``frame_skip == 20``) fail by construction.
"""

from __future__ import annotations

import functools
import os

from propgc_env.sim import INTEGRATORS


def _setting() -> dict[str, str]:
    raw = os.environ.get("PROPGC_PHYSICS", "")
    fields = dict(part.split("=", 1) for part in raw.split() if "=" in part)
    ok = ({"timestep", "integrator", "scope"} <= set(fields) <= {"timestep", "integrator", "scope", "backbone_hz"}
          and fields["integrator"] in INTEGRATORS and fields["scope"] in ("env", "models"))
    if not ok:
        raise ValueError("PROPGC_PHYSICS must be 'timestep=<s> integrator=<euler|implicitfast|implicit|rk4> "
                         f"scope=<env|models> [backbone_hz=<Hz>]', got {raw!r}")
    if not float(fields["timestep"]) > 0:
        raise ValueError(f"PROPGC_PHYSICS timestep must be > 0, got {fields['timestep']}")
    return fields


def pytest_configure(config) -> None:
    s = _setting()
    timestep = float(s["timestep"])
    if s["scope"] == "models":
        from propgc_env import robots
        load = robots.load

        def load_at_setting(name_or_path):
            robot = load(name_or_path)
            robot.model.opt.timestep = timestep
            robot.model.opt.integrator = int(INTEGRATORS[s["integrator"]])
            return robot

        robots.load = load_at_setting
        return
    from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv
    defaults = {"timestep": timestep, "integrator": s["integrator"]}
    if "backbone_hz" in s:
        defaults["backbone_hz"] = int(s["backbone_hz"])
    init = HumanoidBalanceEnv.__init__

    @functools.wraps(init)
    def init_at_setting(self, **kwargs):
        init(self, **{**defaults, **kwargs})

    HumanoidBalanceEnv.__init__ = init_at_setting


def pytest_report_header(config) -> str:
    return f"at_physics: {os.environ.get('PROPGC_PHYSICS')}"
