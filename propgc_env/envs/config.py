"""The keywords of ``HumanoidBalance`` (every version: v0-v4 differ only in defaults), typed and checked once.

:class:`EnvConfig` holds every constructor keyword of
:class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv` with its default (v4's; the older
ids' differences are ``propgc_env.envs.V3_KWARGS`` ... ``V0_KWARGS``); building one
checks every value that does not need the robot and raises ``ValueError`` naming the keyword.
What needs the robot (joint groups, camera names, the physics rate the backbone rate must
divide) is checked where the env meets the robot, naming the keyword too: :class:`Rates` here,
the rest in the env's set-up.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Mapping

import mujoco

from .. import checks, fields
from ..controller import ESTIMATORS, direct_band
from ..estimation import DEFAULT_BLEND_WEIGHT
from ..gains import DAMPING_TIME, STIFFNESS_RATIO, DynamicGains, ImpedanceRatios
from ..robots.base import RobotConfig
from ..sim import INTEGRATORS, steps_per_update
from .reward import REWARD_TERMS, REWARD_WEIGHTS, SIGMA_POSTURE
from .scenario import ScenarioConfig

RENDER_MODES = ("human", "rgb_array")

MAX_REWARD_WEIGHT = 1e3
"""|weight| bound of every reward term: each term is at most 1 in magnitude before its weight,
so the reward stays finite (below 6e3 in magnitude)."""

MIN_BACKBONE_HZ = 200
POLICY_HZ_RANGE = (25, 50)

GAIN_RULES = ("dynamics", "ratios")
"""``gain_rule`` keyword: the compliant gains from the robot's dynamics (``gains.DynamicGains``) or
as ratios of its stiff gains (``gains.ImpedanceRatios``, ``HumanoidBalance-v0``)."""

ROBOT_BAND = "robot"
"""``direct_band_hz`` value: the robot file's band (``RobotConfig.direct_band_hz``), the default (v4, v3)."""

ROBOT_STEP = "robot"
"""``timestep`` value: the robot file's ``env_timestep`` (``RobotConfig.env_timestep``: 5 ms unless the
file names a finer step its light joints need; booster_t1: 1 ms), the default (v4)."""

DIRECT_BAND_HOLD_DEG = 3.0
"""``direct_band_hold_deg`` default (v4), degrees: the band is held on a sole tilted beyond it
(issue 16). The flat stance tilts its soles by 0.1° or less and a heel-off stance by 4-8°; on the
basin map's validation seeds any threshold from 2° to 4° closed the same cells, and 1° made
jvrc1's (45°, 160 N) cell worse (docs/reproduction.md §8)."""

POSTURE_REFERENCES = ("nominal", "command")
"""``posture_integral_reference`` values: the posture the integral law drives the action joints to.
"nominal" (the default): ``q_nom``, so that any constant offset, a load's or the policy's own, is
taken out. "command": the policy's commanded posture ``q_nom + action_scale * a``, so that the law
takes out the joints' yield under a load while a lean the policy holds stays (issue 19: under
heavy loads one no-law policy held the COM 45 mm behind the support centre where the "nominal"
law's held 25 mm; docs/study_history.md, "Why the law raises hard's falls")."""

POSTURE_STARTS = ("zero", "action")
"""``posture_integral_start`` values: where the integral law's offsets start each episode. "zero"
(the default): at zero, so that a policy's constant offset ``action_scale * a`` acts from the first
step and the law takes it out at its own rate ``posture_integral`` (time constant ``1 / k``): a
start-up transient of the offset's size. "action": at ``-action_scale * a_0``, the first step's
action, so that the first set points are the zero action's and the law integrates from there (a
bumpless start, as an integrator is initialised when a controller is switched in): a constant
offset of the policy's never reaches the joints (issue 19: that transient was most of the calm
suites' posture error, docs/selection/validation/)."""



@dataclass(frozen=True)
class EnvConfig:
    """Every keyword of the env, with the env's defaults (v4's; the manual's Arguments table).

    Values are checked and normalised on construction, by their type hints first
    (:func:`propgc_env.fields.convert`: numbers to ``float`` / ``int``, group lists to tuples),
    then by range. A bad value raises ``ValueError`` naming the keyword.
    """

    robot: str | os.PathLike = "hrp4_class"
    backbone: str = "proportional_blend"
    scenario: str | os.PathLike | Mapping[str, Any] | ScenarioConfig = "default"
    backbone_hz: int = 200
    policy_hz: int = 50
    action_scale: float = 0.15
    action_filter_hz: float | None = None
    obs_filter_hz: float | None = None
    set_point_rate: float | None = None
    posture_integral: float | None = None
    posture_integral_reference: str = "nominal"
    posture_integral_start: str = "zero"
    posture_integral_start_s: float = 0.0
    observe_set_point: bool = True
    action_groups: tuple[str, ...] = ("legs", "torso")
    compliant_groups: tuple[str, ...] | None = None
    gain_rule: str = "dynamics"
    stiffness_ratio: float = STIFFNESS_RATIO
    damping_time: float = DAMPING_TIME
    impedance_kp_ratio: float = 0.1
    impedance_kd_ratio: float = 3.0
    blend_weight: float = DEFAULT_BLEND_WEIGHT
    direct_band_hz: tuple[float, float] | str | None = ROBOT_BAND
    direct_band_hold_deg: float | None = DIRECT_BAND_HOLD_DEG
    posture_weight: float = REWARD_WEIGHTS["posture"]
    posture_sigma: float = SIGMA_POSTURE
    upright_weight: float = REWARD_WEIGHTS["upright"]
    com_weight: float = REWARD_WEIGHTS["com"]
    feet_weight: float = REWARD_WEIGHTS["feet"]
    torque_weight: float = REWARD_WEIGHTS["torque"]
    action_rate_weight: float = REWARD_WEIGHTS["action_rate"]
    fall_height_ratio: float = 0.7
    fall_tilt: float = 0.6
    max_episode_seconds: float = 10.0
    reset_noise_scale: float = 0.01
    diagnostics: bool = False
    privileged_obs: bool = False
    render_overlays: bool = True
    render_effects: bool = True
    render_mode: str | None = None
    width: int = 480
    height: int = 480
    camera: str | int | None = None
    timestep: float | str | None = ROBOT_STEP
    integrator: str | None = "implicitfast"

    def __post_init__(self) -> None:  # noqa: C901 (checks the fields one after another: a flat list)
        fields.convert(self)                     # each keyword's type (propgc_env.fields); its range below
        if self.backbone not in ESTIMATORS:
            raise ValueError(f"backbone must be one of {ESTIMATORS}, got {self.backbone!r}")
        if self.backbone_hz < MIN_BACKBONE_HZ:
            raise ValueError(f"backbone_hz must be >= {MIN_BACKBONE_HZ} and divide the physics rate, "
                             f"got {self.backbone_hz}")
        lo, hi = POLICY_HZ_RANGE
        if not lo <= self.policy_hz <= hi or self.backbone_hz % self.policy_hz:
            raise ValueError(f"policy_hz must be in [{lo}, {hi}] and divide backbone_hz={self.backbone_hz}, "
                             f"got {self.policy_hz}")
        checks.positive("action_scale", self.action_scale)
        for name in ("action_filter_hz", "obs_filter_hz"):      # one-pole filters at the policy rate
            cutoff = getattr(self, name)
            if cutoff is not None and not checks.positive(name, cutoff) <= self.policy_hz / 2:
                raise ValueError(f"{name} must be in (0, policy_hz / 2 = {self.policy_hz / 2:g}], got {cutoff}")
        if self.set_point_rate is not None:
            rate = checks.positive("set_point_rate", self.set_point_rate)
            if not rate <= MAX_SET_POINT_RATE:
                raise ValueError(f"set_point_rate must be in (0, {MAX_SET_POINT_RATE:g}] rad/s, got {rate}")
        if self.posture_integral is not None:
            k_i = checks.positive("posture_integral", self.posture_integral)
            if not k_i <= self.policy_hz:
                raise ValueError(f"posture_integral must be in (0, policy_hz = {self.policy_hz}] 1/s, got {k_i}")
        if self.posture_integral_reference not in POSTURE_REFERENCES:
            raise ValueError(f"posture_integral_reference must be one of {POSTURE_REFERENCES}, "
                             f"got {self.posture_integral_reference!r}")
        if self.posture_integral_reference == "command" and (self.posture_integral is None
                                                             or self.set_point_rate is not None):
            raise ValueError("posture_integral_reference='command' needs posture_integral and no set_point_rate "
                             "(the commanded posture is q_nom + action_scale * a, which a rate action does not "
                             f"have), got posture_integral={self.posture_integral}, "
                             f"set_point_rate={self.set_point_rate}")
        if self.posture_integral_start not in POSTURE_STARTS:
            raise ValueError(f"posture_integral_start must be one of {POSTURE_STARTS}, "
                             f"got {self.posture_integral_start!r}")
        if self.posture_integral_start == "action" and (self.posture_integral is None
                                                        or self.set_point_rate is not None
                                                        or self.posture_integral_reference != "nominal"):
            raise ValueError("posture_integral_start='action' needs posture_integral, no set_point_rate (a rate "
                             "action starts from zero offsets already) and posture_integral_reference='nominal' "
                             "(the 'command' law keeps the policy's offset, which this start would take out), got "
                             f"posture_integral={self.posture_integral}, set_point_rate={self.set_point_rate}, "
                             f"posture_integral_reference={self.posture_integral_reference!r}")
        checks.non_negative("posture_integral_start_s", self.posture_integral_start_s)
        if self.posture_integral_start_s > 0 and self.posture_integral_start != "action":
            raise ValueError("posture_integral_start_s > 0 needs posture_integral_start='action' (it is how long "
                             f"the law's offsets follow the action), got posture_integral_start_s="
                             f"{self.posture_integral_start_s}, posture_integral_start={self.posture_integral_start!r}")
        if not isinstance(self.observe_set_point, bool):
            raise ValueError(f"observe_set_point must be True or False, got {self.observe_set_point!r}")
        if not self.action_groups:
            raise ValueError("action_groups must name at least one joint group, got ()")
        if self.gain_rule not in GAIN_RULES:
            raise ValueError(f"gain_rule must be one of {GAIN_RULES}, got {self.gain_rule!r}")
        checks.positive("stiffness_ratio", self.stiffness_ratio)
        checks.non_negative("damping_time", self.damping_time)
        checks.probability("blend_weight", self.blend_weight)   # a fraction in [0, 1]
        if not (isinstance(self.direct_band_hz, str) and self.direct_band_hz == ROBOT_BAND):   # checked for any backbone
            object.__setattr__(self, "direct_band_hz", direct_band(self.direct_band_hz, self.backbone_hz))
        if self.direct_band_hold_deg is not None:
            hold = checks.positive("direct_band_hold_deg", self.direct_band_hold_deg)
            if not hold < 90.0:
                raise ValueError(f"direct_band_hold_deg must be in (0, 90) degrees, got {hold}")
        checks.non_negative("impedance_kp_ratio", self.impedance_kp_ratio)
        checks.non_negative("impedance_kd_ratio", self.impedance_kd_ratio)
        checks.positive("posture_sigma", self.posture_sigma)
        for term, w in self.weights.items():
            if abs(w) > MAX_REWARD_WEIGHT:
                raise ValueError(f"{term}_weight must be in [-{MAX_REWARD_WEIGHT:g}, {MAX_REWARD_WEIGHT:g}], got {w}")
        if not 0.0 < self.fall_height_ratio < 1.0:
            raise ValueError(f"fall_height_ratio must be in (0, 1), got {self.fall_height_ratio}")
        if not 0.0 < self.fall_tilt <= math.pi:
            raise ValueError(f"fall_tilt must be in (0, pi], got {self.fall_tilt}")
        checks.positive("max_episode_seconds", self.max_episode_seconds)
        checks.non_negative("reset_noise_scale", self.reset_noise_scale)
        if self.render_mode is not None and self.render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or one of {list(RENDER_MODES)}, got {self.render_mode!r}")
        for name in ("width", "height"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")
        if isinstance(self.timestep, str) and self.timestep != ROBOT_STEP:
            raise ValueError(f"timestep must be a step in s, {ROBOT_STEP!r} or None, got {self.timestep!r}")
        if isinstance(self.timestep, float):
            checks.positive("timestep", self.timestep)
        if self.integrator is not None and self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be None or one of {list(INTEGRATORS)}, got {self.integrator!r}")

    @property
    def weights(self) -> dict[str, float]:
        """Reward term -> weight, in the order of :data:`REWARD_TERMS`."""
        return {term: getattr(self, f"{term}_weight") for term in REWARD_TERMS}

    @property
    def impedance(self) -> DynamicGains | ImpedanceRatios:
        """The compliant-gain rule and its parameters (see :func:`propgc_env.gains.compliant`)."""
        if self.gain_rule == "ratios":
            return ImpedanceRatios(self.impedance_kp_ratio, self.impedance_kd_ratio)
        return DynamicGains(self.stiffness_ratio, self.damping_time)

    def set_physics(self, model: mujoco.MjModel, robot: RobotConfig) -> None:
        """Write ``timestep`` (``robot.env_timestep`` for :data:`ROBOT_STEP`) and ``integrator``
        (where not None) into ``model.opt``."""
        if self.timestep is not None:
            model.opt.timestep = robot.env_timestep if self.timestep == ROBOT_STEP else self.timestep
        if self.integrator is not None:
            model.opt.integrator = int(INTEGRATORS[self.integrator])


@dataclass(frozen=True)
class Rates:
    """The env's clocks: physics step, backbone tick, policy step.

    Attributes:
        timestep: physics step, s. substeps_per_tick: physics steps per backbone update.
        ticks_per_step: backbone updates per env step. frame_skip: physics steps per env step.
        dt: env step, s. max_episode_steps: env steps before truncation.
    """

    timestep: float
    substeps_per_tick: int
    ticks_per_step: int
    frame_skip: int
    dt: float
    max_episode_steps: int

    @classmethod
    def of(cls, config: EnvConfig, timestep: float) -> Rates:
        """The clocks of ``config`` on a model stepping ``timestep`` s; ValueError naming
        ``backbone_hz`` when it does not divide the physics rate."""
        dt = float(timestep)
        hz = config.backbone_hz
        substeps = steps_per_update(dt, hz)
        if substeps is None:
            raise ValueError(f"backbone_hz must be >= {MIN_BACKBONE_HZ} and divide the physics rate "
                             f"{1.0 / dt:g} Hz (timestep {dt * 1e3:g} ms), got {hz}")
        ticks = hz // config.policy_hz
        frame_skip = substeps * ticks
        return cls(timestep=dt, substeps_per_tick=substeps, ticks_per_step=ticks, frame_skip=frame_skip,
                   dt=dt * frame_skip,
                   max_episode_steps=max(1, int(round(config.max_episode_seconds * config.policy_hz))))


MAX_SET_POINT_RATE = 100.0
"""rad/s: the largest ``set_point_rate`` (at 50 Hz, 2 rad per step: far past ``action_scale``)."""
