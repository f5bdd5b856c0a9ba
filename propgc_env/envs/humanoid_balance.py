"""``propgc_env/HumanoidBalance-v4`` (and ``-v3`` ... ``-v0``): learn a residual on top of a compliant, gravity-compensated
humanoid that stands under loads, pushes, sensor faults and model errors.

The class docstring of :class:`HumanoidBalanceEnv` is the user manual.
"""

from __future__ import annotations

import copy
import math
import re
import warnings
from dataclasses import dataclass
from typing import Any, Mapping

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.utils import EzPickle

from .. import checks, filters, gains, sim
from ..controller import COMPILED_ESTIMATORS, ESTIMATORS, NOT_FINITE, Backbone
from ..standing import Standing, standing_state
from ..estimation import DEFAULT_BLEND_WEIGHT
from ..gains import DAMPING_TIME, STIFFNESS_RATIO
from ..faults import FAULT_PARAMS, FaultChain, describe_fault, encode_faults, sensor_ranges
from ..impedance import impedance_torque
from ..robots.base import Robot
from . import overlays
from .bodies import Bodies
from . import step_kernel as sk
from .config import DIRECT_BAND_HOLD_DEG, RENDER_MODES, ROBOT_BAND, ROBOT_STEP, EnvConfig, Rates
from .observation import OBS_CLIP, STANDARD_GRAVITY, TORQUE_LENGTH, VEL_SCALE
from .reward import REWARD_TERMS, REWARD_WEIGHTS, SIGMA_POSTURE, rewards_markdown, weight_vector
from .scenario import Episode, ScenarioConfig, check_sensors, load_scenario, sample_episode

LOAD_SCALE, PUSH_SCALE = 10.0, 100.0
"""Privileged loads (kg) and push forces (N) are divided by these."""


def structure_slices(structure: dict[str, int]) -> dict[str, slice]:
    """The slice of each named part of a flat layout (an ``observation_structure``)."""
    out, start = {}, 0
    for name, size in structure.items():
        out[name] = slice(start, start + size)
        start += size
    return out


@dataclass(eq=False, slots=True)
class ModelConstants:
    """What the robot, the config and the nominal model fix for the env's life: set by
    ``__init__``'s set-up, never written after it (a declared field each: slots)."""

    standing: Standing | None = None        # the robot and its settled standing state (shared, read-only)
    idx: Any = None                         # sim.RobotIndex: joint, sensor and site ids
    bodies: Bodies | None = None            # base, torso, load and push bodies, IMU
    m: int = 0                              # F/T sensors
    act_mask: np.ndarray | None = None      # (n,) bool, the action joints
    act_idx: np.ndarray | None = None       # (n_a,) their indices among the n
    q_nom: np.ndarray | None = None         # (n,) nominal posture, rad
    q_nom_act: np.ndarray | None = None     # (n_a,) of the action joints, rad
    qpos_act: np.ndarray | None = None      # (n_a,) their qpos addresses
    obs_slices: dict | None = None          # observation_structure's slices
    priv_slices: dict | None = None         # privileged_structure's slices
    mass0: np.ndarray | None = None         # nominal body masses, kg (the scenario scales them per episode)
    inertia0: np.ndarray | None = None      # nominal body inertias, kg m²
    friction0: np.ndarray | None = None     # nominal joint friction loss, N·m
    weight: float = 0.0                     # the controller model's M g, N
    leg: np.ndarray | None = None           # (n,) bool, joints whose subtree holds a foot (no reset noise)
    inv_limit: np.ndarray | None = None     # (n,) 1 / torque limit, 1/(N·m)
    torque_scale: np.ndarray | None = None  # (n,) gear / torque limit
    weight_vec: np.ndarray | None = None    # the reward's weights, reward.REWARD_TABLE's order
    base_z0: float = 0.0                    # standing base height, m
    noise_std: np.ndarray | None = None     # (n_obs,) observation noise, obs units (empty: off)
    gyro_src: np.ndarray | None = None      # MjData.sensordata or qvel: where the gyro is read (a view)
    gyro_idx: np.ndarray | None = None      # (3,)
    acc_idx: np.ndarray | None = None       # (3,) or (0,)
    divergence_ids: np.ndarray | None = None  # MuJoCo's diverged-state warnings
    filter_alpha: float = 1.0               # the action filter's coefficient (1: none)
    obs_alpha: float = 1.0                  # the joint observation filter's coefficient (1: none)
    rate_step: float = 0.0                  # set_point_rate * dt, rad per unit action and step
    integral_step: float = 0.0              # posture_integral * dt, offset per rad of error and step
    integral_command: bool = False          # the law's reference is the commanded posture (else q_nom)
    integral_start: int = 0                 # steps from reset whose law offsets start at minus the action's (0: none)


@dataclass(eq=False, slots=True)
class EpisodeState:
    """What ``reset`` sets: the episode's draw and what each step carries to the next (in
    place). Nothing here outlives an episode."""

    episode: Episode | None = None          # the scenario's draw (None before the first reset)
    noise_rng: np.random.Generator | None = None   # the observation noise's stream
    fault_names: tuple[str, ...] = ()       # info["faults"]
    disturbances: tuple | None = None       # the loads and pushes table (_setup_disturbances)
    arrays: Any = None                      # step_kernel.StepArrays, the compiled step's views
    q_des: np.ndarray | None = None         # (n,) set points, rad
    kpq: np.ndarray | None = None           # (n,) kp q_des, N·m
    action: np.ndarray | None = None        # (n_a,) the last clipped action; prev_action the one before
    prev_action: np.ndarray | None = None
    filtered: np.ndarray | None = None      # (n_a,) the action filter's state
    offset: np.ndarray | None = None        # (n_a,) the integrated set-point offsets, rad
    obs_state: np.ndarray | None = None     # (2n,) the joint observation filter's state (obs units)
    sole: np.ndarray | None = None          # (m, 3) sole centres at the last step, world, m
    sole_prev: np.ndarray | None = None
    contact_prev: np.ndarray | None = None  # (m,) true contact at the step before


@dataclass(eq=False, slots=True)
class Buffers:
    """Arrays written in place: the rows each step leaves its outputs in (``use_output_rows``;
    ``clock``'s counters are zeroed by ``reset``), the step's random numbers and scratch."""

    rows: dict | None = None                # name -> row (output_rows)
    obs: np.ndarray | None = None           # (n_obs,) float32; privileged (n_priv,) float32
    privileged: np.ndarray | None = None
    clock: np.ndarray | None = None         # step_kernel.STEP_I ... counters
    out: np.ndarray | None = None           # step_kernel.REWARD ... a step's scalars
    terms: np.ndarray | None = None         # the weighted reward terms
    tau_imp: np.ndarray | None = None       # (n,) N·m
    contact: np.ndarray | None = None       # (m,) bool, true contact now
    load_now: np.ndarray | None = None      # (4,) kg; push_now (3,) N, world
    push_now: np.ndarray | None = None
    tau_gc: np.ndarray | None = None        # (n,) N·m, the backbone's buffer (a view)
    noise: np.ndarray | None = None         # (n_obs,) the step's standard normals (empty: no noise)
    scratch: Any = None                     # MjData for diagnostics
    world: Any = None                       # step_kernel.Worlds holding the one world
    world_ids: np.ndarray | None = None     # (1,) int64, the world's index and status
    status: np.ndarray | None = None


_DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                        mujoco.mjtWarning.mjWARN_BADQACC)
"""MuJoCo's warnings of a diverged state. On the first two ``mj_step`` resets the data to the
model's default pose and carries on, so an episode that hit one is over (terminated), not
silently restarted."""


class HumanoidBalanceEnv(gymnasium.Env, EzPickle):
    r"""
    ## Description
    A torque-controlled humanoid (default: the built-in 39 kg, 37-DOF HRP-4-class robot) stands
    on flat ground. Its legs and torso are under **low-stiffness joint impedance** with
    **gravity compensation** from the two ankle F/T sensors (the *backbone*, by default the
    paper's proportional method blended with the model's lever-rule split, which makes it
    stable at low impedance; see Backbone); arms, head, hands and toes are under stiff position control.
    Each episode draws a *scenario*: loads hung at the elbows or hands on a step schedule, pushes
    on the torso, faults on the F/T sensors, errors in the simulated link masses and observation
    noise. The policy adds a residual to the impedance set points to keep the robot upright,
    its centre of mass over the feet and its feet flat, with little torque. With a zero action
    the backbone stands alone.

    The motor torque on every joint, held between physics steps (`timestep`, default 5 ms;
    v1, v0: the robot model's own, 1 ms for hrp4_class and jvrc1), is

    $$\tau = \mathrm{clip}\big(K (q_{nom} + \Delta q_d - q) - D \dot q + \tau_{gc},\ \pm\tau_{max}\big),
    \qquad \Delta q_d = \texttt{action\_scale} \cdot a$$

    on the action joints ($\Delta q_d = 0$ elsewhere). $\tau_{gc}$ is recomputed from the
    (faulted) sensor readings at `backbone_hz` and held in between; the impedance part is
    evaluated by MuJoCo at every physics step (an affine actuator, `ctrl = K q_d + tau_gc`,
    `forcerange` = torque limit), which is the same explicit law as computing it in Python
    per step, without the Python cost (with the Euler integrator; `integrator="implicitfast"`
    or `"implicit"` integrate the damping term implicitly). MuJoCo's sensors are computed at
    every physics step; the backbone reads them at its ticks.

    ### Gains
    Set by `propgc_env.gains.compliant` (the one home of the rule; the paper's experiments, the
    settling and `propgc analyse stability` take their gains from `propgc_env.gains` too) and
    written into the affine actuators by `propgc_env.gains.configure_actuators`.
    With `gain_rule="dynamics"` (v4-v1) the compliant joints (`compliant_groups`, default the
    action groups) get gains from the robot's own dynamics (`propgc_env.robots.dynamics`):
    $K = \texttt{stiffness\_ratio} \cdot m g l$, with $m g l$ the gravity moment of what the
    joint holds (a leg joint: its share of the body above it; any other joint: what hangs from
    it), and $D = \min(\texttt{damping\_time} \cdot K,\ 0.5\, M_{ii} / dt)$ with $M_{ii}$ the
    joint's tree inertia incl. armature and $dt$ the robot model's own step (1 ms; not the env's
    `timestep`: the gains are the controller, the same at every physics step).
    Defaults: K = 12 m g l, D/K = 0.05 s, the paper's hip ratio (K = 100, D = 5); on hrp4_class
    the hips get K = 180-350 N·m/rad, knees 930, ankles 1530, waist and chest 48-290. With
    `gain_rule="ratios"` (v0) they get `impedance_kp_ratio` x the stiff kp and
    `impedance_kd_ratio` x the stiff kd (v0: 0.1 and 3, D/K = 0.3 s: v0 needed that much
    damping because its proportional backbone rocks from foot to foot at lower damping, see
    `propgc analyse stability`). All other joints keep the robot's stiff gains.

    ### Backbone
    `proportional_blend` (the default, v4-v1) is `blend_weight * proportional + (1 - blend_weight) *
    model_only` (`propgc_env.estimation.proportional_blend`): the paper's estimate blended with
    the model's lever-rule split, which removes the foot-to-foot rocking mode of the plain
    proportional loop (docs/reproduction.md, Stability). `proportional` is the paper's method as
    printed. With `direct_band_hz` (the default, v4 and v3: the robot's band, 0.25-30 Hz on hrp4_class)
    the estimate is the blend's at DC and the readings' as measured inside the band:
    $W = W_{blend} + BP(W_{direct} - W_{blend})$ per foot, a first-order band-pass
    (`propgc_env.filters`). A push is then compensated as direct compensation does (v2's blend
    fell after 120 N forward pushes that direct survives, issue 16), while a load held for
    seconds is felt by the impedance and a common sensor scale or rotation still cancels
    (docs/reproduction.md §8). With `direct_band_hold_deg` (v4's default: 3°) a foot in contact
    whose sole is tilted beyond it from the floor (heel or toe off; from kinematics, not the
    sensors) holds the band: it stops forgetting, so a heel-off stance is compensated from the
    readings for as long as it lasts. A limb whose reading is implausible (exactly zero, at a saturation fault's limit,
    or beyond twice the robot's weight) gets the model's wrench instead (`info["implausible"]`).

    ## Action Space
    `Box(-1, 1, (n_a,), float32)`, one entry per joint of `action_groups` in actuator order
    (`env.unwrapped.action_joints`; legs and torso of hrp4_class: 15). Entry $a_i$ moves joint
    $i$'s set point by `action_scale * a_i` rad from the nominal posture. Out-of-range actions
    are clipped; non-finite ones raise `ValueError`.

    ## Observation Space
    With `privileged_obs=False` (default): `Box(-100, 100, (n_obs,), float32)` (every entry,
    scaled as below, clipped to ±100), in order
    (`env.unwrapped.observation_structure` gives the sizes; n joints, m = 2 sensors, n_a
    action joints; hrp4_class: n = 37, n_a = 15, n_obs = 147):

    | Part | Size | Content | Scale |
    | --- | --- | --- | --- |
    | `joint_pos` | n | $q - q_{nom}$, every controlled joint (with `obs_filter_hz` this and `joint_vel` low-passed) | rad |
    | `joint_vel` | n | $\dot q$ | x 0.1 (rad/s) |
    | `gravity` | 3 | unit gravity direction in the base frame (from the base orientation) | 1 |
    | `gyro` | 3 | IMU angular velocity (gyro sensor on the base, else the base's) | rad/s |
    | `accelerometer` | 3 | IMU specific force (accelerometer on the base) | / 9.81 m/s² |
    | `force` | 3m | F/T forces on the supported part, base frame, **as faulted** (what the backbone used) | / (M g) |
    | `torque` | 3m | F/T torques, same | / (M g · 0.1 m) |
    | `tau_gc` | n | the backbone's gravity compensation torque, held now | / torque limit |
    | `prev_action` | n_a | the previous action | 1 |
    | `filtered_action` | n_a | only with `action_filter_hz`: the filter's state, the set-point offsets applied / `action_scale` | 1 |
    | `set_point` | n_a | only with `set_point_rate` or `posture_integral` (and `observe_set_point`): the integrated set-point offsets / `action_scale` | 1 |

    Observation noise (scenario `obs_noise`) is added to `joint_pos`, `joint_vel`, `gravity`,
    `gyro` and `accelerometer`; the sensor faults act on `force`/`torque` and the backbone alike.

    With `privileged_obs=True`: `Dict({"policy": <the Box above>, "privileged": Box})` (SB3:
    `MultiInputPolicy`). `privileged` holds true quantities the policy cannot measure:

    | Part | Size | Content | Scale |
    | --- | --- | --- | --- |
    | `load_mass` | 4 | hung mass at right elbow, left elbow, right hand, left hand | / 10 kg |
    | `push_force` | 3 | push force on the push body, world frame | / 100 N |
    | `mass_error` | nb - 1 | simulated / nominal mass - 1, per body | 1 |
    | `faults` | <FAULT_COUNT> m | per sensor: `FAULT_PARAMS` (<FAULT_PARAMS>) | forces / (M g), torques / (M g · 0.1 m), rad, samples / 10, limits as weight / limit |

    Repeated faults of one kind add their parameters (scales multiply). The diagnostics below
    are never part of the observation.

    ## Rewards
    `reward = sum(info["reward_terms"].values())`; each term is bounded:

    <REWARDS_TABLE>

    ## Starting State
    The robot's settled standing state (3 s under stiff PD with direct compensation on the
    robot's own model, at its own timestep and integrator; computed once per process and
    robot), then U(±`reset_noise_scale`) added to the positions (rad) and velocities (rad/s) of
    the joints outside the legs (the feet stay settled on the floor; noise on the leg joints
    would start the episode with a touch-down transient). The motors start with the settled
    holding torque, so the first sensor readings are those of a standing robot. Simulated link
    masses are perturbed per the scenario (the controller keeps the nominal ones). The
    backbone's contact state and held readings start from the unfaulted sensors.

    ## Episode End
    ### Termination
    A fall: the base height below `fall_height_ratio` x its standing height, the base tilted
    more than `fall_tilt` rad from vertical, or the simulation diverging (MuJoCo's bad-qpos,
    bad-qvel or bad-qacc warning: on those MuJoCo resets the data to the model's default pose
    and carries on, so the episode ends there instead).
    ### Truncation
    After `max_episode_seconds` (default 10 s = 500 steps at 50 Hz), counted by the env itself
    (no `TimeLimit` wrapper is registered).

    ## Info
    `step` and `reset`: `tau_gc`, `tau_imp` (the impedance torque now), `tau_motor` (the last
    applied torque), `in_contact` (the backbone's contact rule on faulted readings), `contact`
    (true), `load_mass` (4, kg, as in privileged), `push_force` (3, N), `faults` (active faults,
    strings), `time`, `base_height`, `tilt`, `posture_error` (RMS of $q - q_{nom}$ over the action
    joints now, rad), and in `step` `reward_terms`. With
    `diagnostics=True`, `info["diagnostics"]` also holds, from the same readings and contact mask
    as the backbone's last update, the `tau_gc` of every other estimator (`direct`,
    `proportional`, `model_only`, `optimisation`; with a direct band, the backbone's own estimator
    without it too) and `true`: the torque that holds the current
    state statically (`sim.static_joint_torque` on a copy of the data, loads included).

    ## Arguments
    ```python
    import gymnasium as gym, propgc_env
    env = gym.make("propgc_env/HumanoidBalance-v4", scenario="hard", backbone="direct")

    from propgc_env.envs import V1_KWARGS
    from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv
    v4 = HumanoidBalanceEnv(scenario="hard")                # the class built directly is v4
    v1 = HumanoidBalanceEnv(scenario="hard", **V1_KWARGS)   # an older version, built directly
    ```

    The class's defaults are v4's: `HumanoidBalanceEnv()` is `HumanoidBalance-v4`. Where an older
    id's default differs, the Default column says so; each older id is the class with its full
    difference pinned (`propgc_env.envs.V3_KWARGS` ... `V0_KWARGS`).

    | Parameter | Type | Default | Description |
    | --- | --- | --- | --- |
    | `robot` | **str** | `"hrp4_class"` | robot name (`propgc_env.robots.available()`) or robot YAML path |
    | `backbone` | **str** | v4-v1: `"proportional_blend"`; v0: `"proportional"` | estimator in the loop: proportional_blend, proportional, direct, model_only, optimisation, none |
    | `scenario` | **str / dict** | `"default"` | name under `configs/scenarios/`, YAML path, or the YAML's content as a dict |
    | `backbone_hz` | **int** | `200` | backbone (estimator + tau_gc) rate, Hz, >= 200, divides the physics rate (1 / `timestep`) |
    | `policy_hz` | **int** | `50` | policy rate, Hz, 25-50, divides `backbone_hz` |
    | `action_scale` | **float** | `0.15` | set-point offset at a = ±1, rad |
    | `action_filter_hz` | **float / None** | `None` | first-order low-pass of the action at the policy rate, Hz, `0 < f <= policy_hz / 2`: the set points follow `y += alpha (a - y)`, `alpha` such that the gain at `f` is -3 dB exactly (`filters.low_pass_alpha`); its state is observed (`filtered_action`); None: off (`y = a`) |
    | `obs_filter_hz` | **float / None** | `None` | first-order low-pass of the observed joint angles and velocities (`joint_pos`, `joint_vel`, their noise included) at the policy rate, Hz, `0 < f <= policy_hz / 2`, the same filter as `action_filter_hz`'s, started at each reset's observation; the policy sees the filtered values (they are the filter's state). Issue 19: two thirds of the shipped policy's motion above 5 Hz answered these two channels' noise. None: off |
    | `set_point_rate` | **float / None** | `None` | rad/s per unit action, `0 < r <= 100`: the action is the set points' *rate*: each step the action joints' offsets from the nominal posture move by `set_point_rate * dt * a` (after the action filter, if any), clipped to ±`action_scale`, so that a zero action holds the offsets (observed: `set_point`); None: the action is the offset itself (`action_scale * a`) |
    | `posture_integral` | **float / None** | `None` | 1/s, `0 < k <= policy_hz`: an integral posture law built into the action, the residual's starting point (issue 19): each step the integrated offsets move by `-posture_integral * dt * (q - q_nom)` on the action joints (the true joint angles before the step, rad; with `set_point_rate`, besides the action's rate), clipped to ±`action_scale` (observed: `set_point`). Without `set_point_rate` the action's offset `action_scale * a` adds to them, so that any constant error, a load's or the policy's own bias, is taken out with a time constant of `1 / k` s; None: no law |
    | `posture_integral_reference` | **str** | `"nominal"` | the posture `posture_integral` drives the action joints to: `"nominal"`, `q_nom` (any constant offset is taken out, the policy's own included); `"command"`, the commanded `q_nom + action_scale * a` (the law's error is `q - q_nom - action_scale * a`: it takes out the joints' yield under a load and keeps a lean the policy holds); `"command"` needs `posture_integral` and no `set_point_rate` |
    | `posture_integral_start` | **str** | `"zero"` | where `posture_integral`'s offsets start each episode: `"zero"`; `"action"`, at `-action_scale * a_0` (the first step's action after the filter), so that the first set points are the zero action's and a constant offset of the policy's never reaches the joints (a bumpless start; `config.POSTURE_STARTS`); `"action"` needs `posture_integral`, no `set_point_rate` and the `"nominal"` reference |
    | `posture_integral_start_s` | **float** | `0.0` | s, `>= 0`, only with `posture_integral_start="action"`: the offsets also take up each change of the action (`-action_scale` times it) on every step of the episode's first `posture_integral_start_s` seconds, so that the set points stay the zero action's until the policy's start-up reaction (its first steps' answer to the reset's observation, e.g. `prev_action` = 0) has passed; 0: the first step only |
    | `observe_set_point` | **bool** | `True` | with `set_point_rate` or `posture_integral`: the offsets are in the observation (`set_point`); False leaves them out, so that the policy does not answer the law's own state (issue 19: through it the policy's calm offset builds up over the law's first seconds) |
    | `action_groups` | **tuple[str]** | `("legs", "torso")` | joint groups the policy drives (add `"arms"` for the arms); a bare string is an error |
    | `compliant_groups` | **tuple[str] / None** | `None` | groups under impedance (None: the action groups); the others keep the stiff gains |
    | `gain_rule` | **str** | v4-v1: `"dynamics"`; v0: `"ratios"` | compliant gains from the robot's dynamics, or `"ratios"` of its stiff gains (see Gains) |
    | `stiffness_ratio` | **float** | `12.0` | `dynamics`: K / (m g l) |
    | `damping_time` | **float** | `0.05` | `dynamics`: D / K, s |
    | `impedance_kp_ratio` | **float** | `0.1` | `ratios`: compliant kp / stiff kp (hrp4_class legs 300 N·m/rad) |
    | `impedance_kd_ratio` | **float** | `3.0` | `ratios`: compliant kd / stiff kd (hrp4_class legs 90 N·m·s/rad) |
    | `blend_weight` | **float** | `0.5` | weight of the proportional part in `proportional_blend`, [0, 1] |
    | `direct_band_hz` | **(float, float) / "robot" / None** | v4, v3: `"robot"`; v2-v0: `None` | the direct band, Hz (see Backbone): `(low, high)`, `0 < low < high < backbone_hz / 2`; `"robot"`: the robot file's (`RobotConfig.direct_band_hz`, 0.25-30 Hz unless it says otherwise); None: off. No effect on `direct` and `none` |
    | `direct_band_hold_deg` | **float / None** | v4: `3.0`; v3-v0: `None` | with a direct band: hold it on a foot in contact whose sole tilts more than this from the floor, degrees, in (0, 90); None: never (see Backbone) |
    | `posture_weight` ... `action_rate_weight` | **float** | see Rewards | reward weights, finite, \|w\| <= 1000 |
    | `posture_sigma` | **float** | `0.2` | width of the posture term, rad, > 0 (see Rewards) |
    | `fall_height_ratio` | **float** | `0.7` | termination below this fraction of the standing base height |
    | `fall_tilt` | **float** | `0.6` | termination above this base tilt, rad |
    | `max_episode_seconds` | **float** | `10.0` | truncation time, s |
    | `reset_noise_scale` | **float** | `0.01` | starting-state noise (see Starting State) |
    | `diagnostics` | **bool** | `False` | add the other estimators' and the true gravity torques to info |
    | `privileged_obs` | **bool** | `False` | Dict observation with the privileged part |
    | `render_mode` | **str / None** | `None` | `"rgb_array"` or `"human"` (headless: `MUJOCO_GL=egl`) |
    | `render_effects` | **bool** | `True` | shadows and floor reflections; off, a 480 x 480 frame renders 3.6 x faster on a software renderer (Mesa llvmpipe, no GPU: 100 ms with them, 28 ms without) |
    | `render_overlays` | **bool** | `True` | draw the push (red arrow, 4 mm/N), the hung loads (grey spheres) and each foot's force as read (blue) and as estimated by the backbone (green, 2 mm/N) over the rendered robot (`propgc_env.envs.overlays`) |
    | `width`, `height` | **int** | `480` | render size, px |
    | `camera` | **str / int / None** | `None` | model camera name or id; None: a camera tracking the base |
    | `timestep` | **float / str / None** | v4: `"robot"`; v3, v2: `0.005`; v1, v0: `None` | physics step, s; `"robot"`: the robot file's `env_timestep` (5 ms unless the file names one; booster_t1: 1 ms); None: the robot model's own (hrp4_class, jvrc1: 0.001; gym_humanoid: 0.003, which no `backbone_hz` >= 200 divides: give it one). The gains do not change with it (see Gains) |
    | `integrator` | **str / None** | v4-v2: `"implicitfast"`; v1, v0: `None` | `"euler"`, `"implicitfast"`, `"implicit"` or `"rk4"`; None: the robot model's own (hrp4_class, jvrc1: Euler; gym_humanoid: RK4). Euler or RK4 on a step where a joint's `kd dt / M_ii` passes their explicit bound, or any integrator where `sqrt(kp / M_ii) dt >= 1`, warns naming the joint (`gains.integration_warning`; booster_t1 at 5 ms: use its file's 1 ms, v4's default) |

    The keywords are held, checked, in `env.unwrapped.config` (`propgc_env.envs.config.EnvConfig`);
    a bad value raises `ValueError` naming the keyword. `step` before the first `reset` raises
    `gymnasium.error.ResetNeeded` and leaves the simulation untouched.

    ## Vectorised
    `gym.make_vec("propgc_env/HumanoidBalance-v3", num_envs=N)` returns the batched env
    (`propgc_env.envs.vector.HumanoidBalanceVectorEnv`: N of these envs as worlds in one process,
    stepped on threads, world i the env reset with seed + i; `agents.vec` is its SB3 `VecEnv`).
    The env pickles through `EzPickle` (its constructor arguments), so it runs in
    `gymnasium.vector.SyncVectorEnv`, SB3's `DummyVecEnv` and `SubprocVecEnv`. In worker
    processes that have not imported `propgc_env`, make it as
    `gym.make("propgc_env:propgc_env/HumanoidBalance-v2")` (Gymnasium imports the module first).
    The settled standing state is computed once per process and robot (about 1 s).

    ## Version History
    * v4: v3 with the direct band held while a sole is tilted beyond 3° (`direct_band_hold_deg`):
      after a diagonal push the robot can rock on its toe edges for seconds, longer than the
      band's 0.64 s memory, and v3 forgot the readings while it did (held-out basin cells of
      issue 16; docs/reproduction.md §8). Since: the class's own defaults are v4's (before, v1's:
      `HumanoidBalanceEnv()` was v1), and each older id is registered with its full difference
      from them (`propgc_env.envs.V3_KWARGS` ... `V0_KWARGS`), so every id behaves as before.
    * v3: v2 with the blend's direct band (`direct_band_hz="robot"`, issue 16).
    * v2: v1 on a 5 ms `implicitfast` physics step (4 physics steps per env step instead of 20 of
      1 ms Euler; 3.2x the simulated seconds per wall second on hrp4_class), chosen by
      `benchmarks/physics_step.py steps` against 1 ms Euler on the default, paper and hard suites
      (`docs/physics.md`). Since (all versions): the compliant gains are designed at the robot
      model's own step whatever `timestep` is, so that the step changes only the integration.
    * v1: the stabilised backbone `proportional_blend` and compliant gains from the robot's
      dynamics by default; implausible readings replaced by the model's wrench
      (`info["implausible"]`); a robot that does not stand after settling is an error.
    * v0: initial version (issue 4), still registered with its defaults pinned
      (`backbone="proportional"`, `gain_rule="ratios"`). Since: the `timestep` and `integrator`
      keywords (defaults: the model's own), keywords checked in `EnvConfig`, the implausible-
      reading fallback.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def __init__(
        self,
        robot: str = "hrp4_class",
        backbone: str = "proportional_blend",
        scenario: str | Mapping[str, Any] = "default",
        backbone_hz: int = 200,
        policy_hz: int = 50,
        action_scale: float = 0.15,
        action_filter_hz: float | None = None,
        obs_filter_hz: float | None = None,
        set_point_rate: float | None = None,
        posture_integral: float | None = None,
        posture_integral_reference: str = "nominal",
        posture_integral_start: str = "zero",
        posture_integral_start_s: float = 0.0,
        observe_set_point: bool = True,
        action_groups: tuple[str, ...] = ("legs", "torso"),
        compliant_groups: tuple[str, ...] | None = None,
        gain_rule: str = "dynamics",
        stiffness_ratio: float = STIFFNESS_RATIO,
        damping_time: float = DAMPING_TIME,
        impedance_kp_ratio: float = 0.1,
        impedance_kd_ratio: float = 3.0,
        blend_weight: float = DEFAULT_BLEND_WEIGHT,
        direct_band_hz: tuple[float, float] | str | None = ROBOT_BAND,
        direct_band_hold_deg: float | None = DIRECT_BAND_HOLD_DEG,
        posture_weight: float = REWARD_WEIGHTS["posture"],
        posture_sigma: float = SIGMA_POSTURE,
        upright_weight: float = REWARD_WEIGHTS["upright"],
        com_weight: float = REWARD_WEIGHTS["com"],
        feet_weight: float = REWARD_WEIGHTS["feet"],
        torque_weight: float = REWARD_WEIGHTS["torque"],
        action_rate_weight: float = REWARD_WEIGHTS["action_rate"],
        fall_height_ratio: float = 0.7,
        fall_tilt: float = 0.6,
        max_episode_seconds: float = 10.0,
        reset_noise_scale: float = 0.01,
        diagnostics: bool = False,
        privileged_obs: bool = False,
        render_mode: str | None = None,
        render_overlays: bool = True,
        render_effects: bool = True,
        width: int = 480,
        height: int = 480,
        camera: str | int | None = None,
        timestep: float | str | None = ROBOT_STEP,
        integrator: str | None = "implicitfast",
    ):
        kwargs = {name: value for name, value in locals().items() if name not in ("self", "__class__")}
        self._const, self._ep, self._buf = ModelConstants(), EpisodeState(), Buffers()   # the env's state, by kind
        EzPickle.__init__(self, **kwargs)
        self.config = cfg = EnvConfig(**kwargs)              # every keyword checked here
        self.render_mode = cfg.render_mode
        self.scenario: ScenarioConfig = load_scenario(cfg.scenario)
        self._const.standing = standing_state(cfg.robot)
        self.model, self.robot, self.data = _private_model(self._const.standing.robot, cfg)
        self.rates = Rates.of(cfg, self.model.opt.timestep)
        self.metadata = {**self.metadata, "render_fps": cfg.policy_hz}
        self._set_joints_and_gains()
        self.backbone = Backbone(self.robot, cfg.backbone, body_mass=self.model.body_mass.copy(),
                                 blend_weight=cfg.blend_weight, direct_band_hz=self._direct_band(cfg),
                                 rate_hz=cfg.backbone_hz, band_hold_tilt=_radians(cfg.direct_band_hold_deg))
        self._const.idx = self.backbone.idx
        gains.configure_actuators(self.model, self._const.idx, self.kp, self.kd, self.robot.torque_limit)
        self._const.m = len(self._const.idx.site)
        check_sensors(self.scenario, self._const.m)
        self._const.bodies = Bodies.find(self.robot, self._const.idx, self.scenario.pushes.body)
        self._set_spaces()
        self._allocate()
        self.mujoco_renderer = _renderer(self.model, self.data, self._const.bodies.base, cfg)

    # ------------------------------------------------------------------ set-up parts

    @property
    def dt(self) -> float:
        """Env step, s."""
        return self.rates.dt

    @property
    def frame_skip(self) -> int:
        """Physics steps per env step."""
        return self.rates.frame_skip

    @property
    def max_episode_steps(self) -> int:
        """Env steps before truncation."""
        return self.rates.max_episode_steps

    @property
    def design_timestep(self) -> float:
        """The step the compliant gains are designed at, s: the robot model's own (1 ms for the
        built-in robots), whatever the env's ``timestep``."""
        return float(self._const.standing.robot.model.opt.timestep)

    @property
    def episode(self) -> Episode | None:
        """This episode's draw from the scenario (loads, pushes, faults, mass and friction
        factors), fixed at ``reset``; None before the first reset. Read-only: the env keeps it."""
        return self._ep.episode

    @property
    def set_point_offsets(self) -> np.ndarray:
        """(n_a,) the action joints' set-point offsets that ``posture_integral`` (or
        ``set_point_rate``) integrates, rad, in :attr:`action_joints`' order, as the last step left
        them: what the next step adds to the action's own offset. Zero after ``reset`` and always
        without either keyword. A copy."""
        return self._ep.offset.copy()

    @property
    def action_joint_error(self) -> np.ndarray:
        """(n_a,) the action joints' true angles now minus their nominal posture ``q_nom``, rad, in
        :attr:`action_joints`' order: the error ``posture_integral``'s law integrates (with the
        ``"nominal"`` reference). A new array."""
        return self.data.qpos[self._const.qpos_act] - self._const.q_nom_act

    @property
    def action_joint_qpos(self) -> np.ndarray:
        """(n_a,) the ``qpos`` addresses of :attr:`action_joints` in :attr:`data`. A copy."""
        return self._const.qpos_act.copy()

    @property
    def fault_names(self) -> tuple[str, ...]:
        """This episode's sensor faults, described (``info["faults"]``); () before the first reset."""
        return self._ep.fault_names

    @property
    def observation_noise_std(self) -> np.ndarray:
        """(n_obs,) the standard deviation of the noise the scenario's ``obs_noise`` adds to each
        entry of the policy's observation, in observation units (``joint_vel`` x ``VEL_SCALE``,
        ``accelerometer`` in g), zero where none is added (every entry zero: no noise). A copy."""
        noise = self._const.noise_std
        return noise.copy() if noise.size else np.zeros(sum(self.observation_structure.values()))

    @property
    def backbone_hz(self) -> int:
        return self.config.backbone_hz

    @property
    def policy_hz(self) -> int:
        return self.config.policy_hz

    @property
    def action_scale(self) -> float:
        return self.config.action_scale

    @property
    def weights(self) -> dict[str, float]:
        """Reward term -> weight (the manual's Rewards table)."""
        return self.config.weights

    def _direct_band(self, cfg: EnvConfig) -> tuple[float, float] | None:
        """The backbone's direct band: the robot file's for ``"robot"`` (v3), else the keyword's."""
        return self.robot.config.direct_band_hz if cfg.direct_band_hz == ROBOT_BAND else cfg.direct_band_hz

    def _set_joints_and_gains(self) -> None:
        """The action joints and the gains: compliant on ``compliant_groups``, stiff elsewhere."""
        cfg, rb = self.config, self.robot
        self._const.act_mask = _group_mask(rb, "action_groups", cfg.action_groups)
        compliant = _group_mask(rb, "compliant_groups",
                                cfg.action_groups if cfg.compliant_groups is None else cfg.compliant_groups)
        self._const.act_idx = np.flatnonzero(self._const.act_mask)
        self.action_joints = tuple(rb.joints[i] for i in self._const.act_idx)
        # The gains are the controller: designed at the robot model's own step (its damping cap),
        # not at the env's ``timestep``, so that every physics step runs the same controller.
        self.kp, self.kd = gains.compliant(rb, compliant, cfg.impedance, self.design_timestep)
        message = gains.integration_warning(rb, self.kp, self.kd, float(self.model.opt.timestep),
                                            int(self.model.opt.integrator))
        if message is not None:
            warnings.warn(message, RuntimeWarning, stacklevel=3)
        self._const.q_nom = rb.q_nominal.copy()

    def _set_spaces(self) -> None:
        """Observation and action spaces (the manual's tables) and their layouts."""
        n, m_s, n_a = len(self.robot.joints), self._const.m, len(self._const.act_idx)
        self.observation_structure = {"joint_pos": n, "joint_vel": n, "gravity": 3, "gyro": 3,
                                      "accelerometer": 3, "force": 3 * m_s, "torque": 3 * m_s,
                                      "tau_gc": n, "prev_action": n_a}
        if self.config.action_filter_hz is not None:      # the filter's state: the set points applied
            self.observation_structure["filtered_action"] = n_a
        if self.config.observe_set_point and (self.config.set_point_rate is not None
                                              or self.config.posture_integral is not None):
            self.observation_structure["set_point"] = n_a     # the integrated set-point offsets
        self._const.obs_slices = structure_slices(self.observation_structure)
        self.privileged_structure = {"load_mass": 4, "push_force": 3, "mass_error": self.model.nbody - 1,
                                     "faults": len(FAULT_PARAMS) * m_s}
        self._const.priv_slices = structure_slices(self.privileged_structure)
        policy_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (sum(self.observation_structure.values()),), np.float32)
        if self.config.privileged_obs:
            n_priv = sum(self.privileged_structure.values())
            self.observation_space = spaces.Dict(
                {"policy": policy_space, "privileged": spaces.Box(-OBS_CLIP, OBS_CLIP, (n_priv,), np.float32)})
        else:
            self.observation_space = policy_space
        self.action_space = spaces.Box(-1.0, 1.0, (n_a,), np.float32)

    def _allocate(self) -> None:
        """The constants derived from the robot (:class:`ModelConstants`), the episode state's
        arrays (:class:`EpisodeState`) and every reusable buffer (:class:`Buffers`)."""
        m, d, rb, c = self.model, self.data, self.robot, self._const
        idx, bd = c.idx, c.bodies
        m_s, n_a = c.m, len(c.act_idx)
        n_obs = sum(self.observation_structure.values())
        c.mass0 = m.body_mass.copy()
        c.inertia0 = m.body_inertia.copy()
        c.friction0 = m.dof_frictionloss[idx.dof_ids].copy()
        mm = self.backbone.mm
        c.weight = mm.total_mass * float(np.linalg.norm(m.opt.gravity))
        c.leg = mm.joint_sensor.any(axis=1) | ~mm.compensated     # joints whose subtree holds a foot
        limit = rb.torque_limit
        c.inv_limit = np.where(np.isfinite(limit), 1.0 / np.where(np.isfinite(limit), limit, 1.0), 0.01)
        c.q_nom_act = c.q_nom[c.act_idx]
        c.qpos_act = idx.qpos_ids[c.act_idx]
        c.torque_scale = idx.gear * c.inv_limit    # actuator force -> tau / tau_max
        c.weight_vec = weight_vector(self.weights)
        c.base_z0 = float(c.standing.qpos[bd.base_qadr + 2])
        c.noise_std = self._obs_noise_std()
        # where the observation's gyro and accelerometer entries come from (live views, see step_kernel.observe)
        c.gyro_src = d.sensordata if bd.gyro_adr is not None else d.qvel
        c.gyro_idx = bd.gyro_adr if bd.gyro_adr is not None else bd.base_dof + np.arange(3, 6)
        c.acc_idx = bd.acc_adr if bd.acc_adr is not None else np.zeros(0, dtype=int)
        c.divergence_ids = np.array([int(w) for w in _DIVERGENCE_WARNINGS], dtype=np.int64)
        f = self.config.action_filter_hz
        c.filter_alpha = 1.0 if f is None else filters.low_pass_alpha(f, 1.0 / self.dt)
        f_obs = self.config.obs_filter_hz
        c.obs_alpha = 1.0 if f_obs is None else filters.low_pass_alpha(f_obs, 1.0 / self.dt)
        rate, k_i = self.config.set_point_rate, self.config.posture_integral
        c.rate_step = 0.0 if rate is None else rate * self.dt        # rad per unit action and env step
        c.integral_step = 0.0 if k_i is None else k_i * self.dt      # rad of offset per rad of error and step
        c.integral_command = self.config.posture_integral_reference == "command"
        c.integral_start = (max(1, math.ceil(self.config.posture_integral_start_s * self.config.policy_hz - 1e-9))
                            if self.config.posture_integral_start == "action" else 0)
        self._closed = False
        ep = self._ep                             # reset sets the rest (episode None: not reset yet)
        ep.noise_rng = np.random.default_rng(0)
        ep.q_des = c.q_nom.copy()
        ep.kpq = self.kp * ep.q_des
        ep.action, ep.prev_action, ep.filtered = np.zeros(n_a), np.zeros(n_a), np.zeros(n_a)
        ep.offset = np.zeros(n_a)
        ep.obs_state = np.zeros(2 * len(c.q_nom))
        ep.sole, ep.sole_prev = np.zeros((m_s, 3)), np.zeros((m_s, 3))
        ep.contact_prev = np.zeros(m_s, dtype=bool)
        b = self._buf
        b.tau_gc = self.backbone.tau_gc           # held by the backbone (a view)
        b.world_ids, b.status = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
        b.noise = np.zeros(n_obs if c.noise_std.size else 0)
        b.scratch = mujoco.MjData(m) if self.config.diagnostics else None
        n = len(self._const.q_nom)
        self.use_output_rows({          # what a step leaves for step()'s return (the batched env's rows)
            "obs": np.zeros(n_obs, dtype=np.float32),
            "privileged": np.zeros(sum(self.privileged_structure.values()), dtype=np.float32),
            "clock": np.zeros(sk.CLOCK_SIZE, dtype=np.int64),     # step_kernel.STEP_I ... (counters)
            "out": np.zeros(sk.OUT_SIZE),                         # step_kernel.REWARD ... (a step's scalars)
            "reward_terms": np.zeros(len(REWARD_TERMS)),
            "tau_gc": np.zeros(n), "tau_imp": np.zeros(n), "tau_motor": np.zeros(n),
            "in_contact": np.zeros(m_s, dtype=bool), "implausible": np.zeros(m_s, dtype=bool),
            "contact": np.zeros(m_s, dtype=bool), "load_mass": np.zeros(4), "push_force": np.zeros(3)})

    def use_output_rows(self, rows: dict[str, np.ndarray]) -> None:
        """Write each step's outputs into ``rows`` from now on: the observation, the privileged
        part, the counters (``clock``), the step's scalars (``out``: ``step_kernel.REWARD`` ...),
        the weighted reward terms and ``info``'s arrays, each a writeable C-contiguous array of
        the shape and dtype of the env's own (:attr:`output_rows`). The batched env hands every
        world rows of its batch arrays, so that the compiled step writes the batch in place.
        Before the first :meth:`reset` (a ``ValueError`` after it, or for a wrong row)."""
        if self._ep.episode is not None:
            raise ValueError("use_output_rows: call it before the first reset()")
        own = self._buf.rows if self._buf.rows is not None else rows
        for key, row in own.items():
            new = rows.get(key)
            if not (isinstance(new, np.ndarray) and new.shape == row.shape and new.dtype == row.dtype
                    and new.flags.c_contiguous and new.flags.writeable) or rows.keys() != own.keys():
                raise ValueError(f"use_output_rows: rows[{key!r}] must be a writeable C-contiguous {row.dtype} "
                                 f"array of shape {row.shape} (and the keys {sorted(own)})")
        self._buf.rows = dict(rows)
        r = self._buf.rows
        self._buf.obs, self._buf.privileged, self._buf.clock, self._buf.out = r["obs"], r["privileged"], r["clock"], r["out"]
        self._buf.terms, self._buf.tau_imp, self._buf.contact = r["reward_terms"], r["tau_imp"], r["contact"]
        self._buf.load_now, self._buf.push_now = r["load_mass"], r["push_force"]

    @property
    def output_rows(self) -> dict[str, np.ndarray]:
        """The arrays each step writes its outputs into (:meth:`use_output_rows`), by name."""
        return dict(self._buf.rows)

    # ------------------------------------------------------------------ Gymnasium API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if self._closed:
            raise RuntimeError("reset() after close(): the env is closed; make a new one")
        super().reset(seed=seed)
        rng = self.np_random
        m, d, std = self.model, self.data, self._const.standing
        ep = sample_episode(self.scenario, rng, self._const.bodies.attach, self._const.bodies.push_body, self._const.m, m.nbody,
                            len(self._const.idx.dof_ids))
        self._ep.episode = ep
        m.body_mass[:] = self._const.mass0 * ep.mass_factor
        m.body_inertia[:] = self._const.inertia0 * ep.mass_factor[:, None]
        friction = self._const.friction0                # N·m; the controller's model keeps the nominal one
        if ep.friction_factor is not None:
            friction = (friction + self.scenario.joint_friction.base) * ep.friction_factor
        m.dof_frictionloss[self._const.idx.dof_ids] = friction

        mujoco.mj_resetData(m, d)
        d.qpos[:] = std.qpos
        d.qvel[:] = std.qvel
        s = self.config.reset_noise_scale
        idx = self._const.idx
        upper = ~self._const.leg
        k = int(upper.sum())
        d.qpos[idx.qpos_ids[upper]] += rng.uniform(-s, s, size=k)   # U(±s) rad, joints outside the legs
        d.qvel[idx.dof_ids[upper]] += rng.uniform(-s, s, size=k)    # U(±s) rad/s, same joints
        # Command the settled holding torque, so that the first sensor readings are those of a
        # robot standing (not of one with its motors off): ctrl - kp q - kd qd = tau_settled.
        d.ctrl[:] = std.tau + self.kp * d.qpos[idx.qpos_ids] + self.kd * d.qvel[idx.dof_ids]
        mujoco.mj_forward(m, d)
        c = self._buf.clock
        c[:] = 0
        c[sk.DIVERGENCE_SEEN] = int(d.warning.number[self._const.divergence_ids].sum())

        fault_seed, noise_seed = rng.integers(0, 2 ** 63 - 1, size=2)
        self.backbone.faults = FaultChain(ep.faults)
        self.backbone.set_sensor_limits(*sensor_ranges(ep.faults, self._const.m))
        self.backbone.reset(np.random.default_rng(int(fault_seed)), d)
        self._ep.noise_rng = np.random.default_rng(int(noise_seed))

        self._setup_disturbances(ep)
        self._ep.q_des[:] = self._const.q_nom
        np.multiply(self.kp, self._ep.q_des, out=self._ep.kpq)
        self._ep.action[:] = 0.0
        self._ep.prev_action[:] = 0.0
        self._ep.filtered[:] = 0.0
        self._ep.offset[:] = 0.0
        self._episode_constants(ep)
        self._tick()
        self._ep.arrays = self._step_arrays()
        self._draw_noise()
        sk.begin_episode(self._ep.arrays)            # loads at t = 0, feet, observation, info terms
        obs = self._observation()
        info = self._get_info()
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        if self._closed:
            raise RuntimeError("step() after close(): the env is closed; make a new one")
        if self._ep.episode is None:
            raise ResetNeeded("call reset() before step(): the env has no episode yet")
        if np.ma.isMaskedArray(action):
            raise ValueError("action must be a plain array of real numbers, got a masked array")
        a = np.asarray(action)
        if a.dtype.kind not in "fiu":                    # a bool, complex or object action is not an action
            raise ValueError(f"action must hold real numbers, got dtype {a.dtype}")
        a = a.astype(np.float64, copy=False)
        if a.shape != self._ep.action.shape:
            raise ValueError(f"action must have shape {self._ep.action.shape}, got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError("action must be finite")
        if self.compiled_ticks:
            w = self.step_world()
            if self._buf.world is None:               # the one-world typed list: a cheaper call than w itself
                self._buf.world = sk.Worlds([w])
            self._buf.world.bind(0, w)
            sk.env_step_worlds(sim.MJ_STEP, self._buf.world.list, a.reshape(1, -1), self._buf.world_ids, self._buf.status)
            if self._buf.status[0] != sk.OK:
                raise ValueError(NOT_FINITE)
        else:
            w = self._ep.arrays                                     # the same step with the backbone's ticks in Python
            sk.command(w, a)
            for k in range(self.rates.ticks_per_step):
                if k:
                    self._tick()
                sk.advance(sim.MJ_STEP, w, self.rates.substeps_per_tick)
            sk.after_physics(w)
            self._tick()                          # the next block's update; its state is the obs
            self._draw_noise()
            sk.end_step(w)
        return self.step_result()

    @property
    def compiled_ticks(self) -> bool:
        """Whether ``step`` runs as one compiled call (``step_kernel.env_step``): the backbone's
        estimator has a compiled tick and its ``update`` is :class:`Backbone`'s own (a subclass
        that overrides it, as an experiment may, gets its ticks called from Python)."""
        bb = self.backbone
        return bb.estimator in COMPILED_ESTIMATORS and type(bb).update is Backbone.update

    def step_arrays(self) -> sk.StepArrays:
        """The compiled step's arrays for the next step (:mod:`propgc_env.envs.step_kernel`),
        made again when the backbone's kernel arguments changed since reset (a new fault chain,
        sensor limits or ``mass_scale`` set on :attr:`backbone`)."""
        w = self._ep.arrays
        head, args = self.backbone.kernel_args(self.data)
        if head is not w.bb_head or args is not w.bb_args:
            w = self._ep.arrays = self._step_arrays()
        return w

    def step_world(self) -> sk.World:
        """The compiled step's world for the next step (:class:`step_kernel.Worlds`):
        :meth:`step_arrays`, the backbone's generator and the observation noise's."""
        return self.step_arrays(), self.backbone.rng, self._ep.noise_rng

    def step_result(self):
        """``step``'s return after a step ran (compiled or not): the observation, the reward,
        terminated, truncated and ``info`` (read from the step's buffers)."""
        out = self._buf.out
        obs = self._observation()
        info = self.step_info()
        if self.render_mode == "human":
            self.render()
        return obs, float(out[sk.REWARD]), bool(out[sk.TERMINATED]), bool(out[sk.TRUNCATED]), info

    def step_info(self) -> dict[str, Any]:
        """``step``'s ``info`` after a step ran: the state's and the reward terms."""
        info = self._get_info()
        info["reward_terms"] = dict(zip(REWARD_TERMS, self._buf.terms.tolist()))
        return info

    def render(self):
        if self.mujoco_renderer is None:
            gymnasium.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array' or 'human'")
            return None
        viewer = self.mujoco_renderer._get_viewer(self.render_mode)   # gymnasium's viewer for the mode
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            viewer.scn.flags[flag] = self.config.render_effects
        if self.config.render_overlays and self._ep.episode is not None:
            for marker in self.overlay_markers():     # drawn by the next render, then cleared
                viewer.add_marker(**marker)
        return self.mujoco_renderer.render(self.render_mode)

    def overlay_markers(self) -> list[dict[str, Any]]:
        """What :meth:`render` draws over the robot now (:mod:`propgc_env.envs.overlays`, world
        frame): the push while it acts, the hung loads, and each foot's force as the backbone read
        it and as it estimated it."""
        d, bd, bb = self.data, self._const.bodies, self.backbone
        R = d.xmat[bd.base].reshape(3, 3)
        F_read, _ = bb.held_readings                   # base frame
        return (overlays.push_markers(d.xipos[bd.push_body], self._buf.push_now)
                + overlays.load_markers(d.xipos[bd.load_rows], self._buf.load_now)
                + overlays.foot_markers(d.site_xpos[self._const.idx.site], F_read @ R.T, bb.latest().F))

    def close(self):
        """Close the renderer; the env is then closed: ``step`` and ``reset`` raise ``RuntimeError``
        (closing twice is fine)."""
        self._closed = True
        if self.mujoco_renderer is not None:
            self.mujoco_renderer.close()
            self.mujoco_renderer = None

    # ------------------------------------------------------------------ simulation

    def _tick(self) -> None:
        """One backbone update in Python (read, fault, estimate ``tau_gc``), held in ``ctrl``:
        reset's, and each tick of the estimators without a compiled one."""
        try:
            self.backbone.update(self.data)
        except ValueError:
            if np.isfinite(self.data.qpos).all() and not self._buf.clock[sk.DIVERGED]:
                raise
            self._buf.clock[sk.DIVERGED] = 1          # a diverged state: hold the previous torque
        np.add(self._ep.kpq, self._buf.tau_gc, out=self.data.ctrl)

    def _draw_noise(self) -> None:
        if self._buf.noise.size:                      # scenario obs_noise, Gaussian, one draw per step
            self._ep.noise_rng.standard_normal(out=self._buf.noise)

    def _setup_disturbances(self, ep: Episode) -> None:
        """The episode's loads and pushes as a table: the physics-step indices where one changes
        (a change at time t applies from the first physics step whose midpoint is at or after t)
        and, per row (row e: after e changes; row 0 at step 0), the forces on the disturbed
        bodies (N, world, at their COMs), the hung masses and the total push, evaluated at the
        midpoint of the row's first physics step (``step_kernel.apply_events`` writes them)."""
        dt = self.model.opt.timestep
        times = [] if ep.loads is None else [s.t_start for s in ep.loads.steps]
        for p in ep.pushes.pushes:
            times += [p.t_start, p.t_start + p.duration]
        steps = sorted({max(0, math.ceil(t / dt - 0.5)) for t in times})
        bodies = sorted(set(ep.pushes.bodies) | (set(ep.loads.bodies) if ep.loads is not None else set()))
        rows = {b: i for i, b in enumerate(bodies)}
        force = np.zeros((len(steps) + 1, len(bodies), 3))
        load, push = np.zeros((len(steps) + 1, 4)), np.zeros((len(steps) + 1, 3))
        for e, step_i in enumerate([0] + steps):
            t = (step_i + 0.5) * dt
            load[e], push[e] = self._load_masses(t), self._push_force(t)
            if ep.loads is not None:
                for b, fb in zip(ep.loads.bodies, ep.loads.force_world(t, self.model.opt.gravity)):
                    force[e, rows[b]] += fb
            if ep.pushes.pushes:
                for b, fb in zip(ep.pushes.bodies, ep.pushes.force_at(t)):
                    force[e, rows[b]] += fb
        checks.array(force, force.shape, "the episode's load and push forces", checks.FORCE)
        self._ep.disturbances = (np.array(steps, dtype=np.int64), force, load, push, np.array(bodies, dtype=np.int64))
        self._buf.load_now[:] = 0.0
        self._buf.push_now[:] = 0.0

    def _step_arrays(self) -> sk.StepArrays:
        """The compiled step's views of this env's buffers (after reset's set-up: the fault
        chain and the disturbance table are the episode's)."""
        d, m, idx, bd, bb, cfg = self.data, self.model, self._const.idx, self._const.bodies, self.backbone, self.config
        if self.compiled_ticks:
            head, args = bb.kernel_args(d)
        else:                                     # ticks in Python (``step``): no kernel arguments
            head, args = (), ()
        events, force, load, push, bodies = self._ep.disturbances
        s, F_raw = self._const.obs_slices, bb.raw_readings[0]
        held_F, held_T = bb.held_readings
        priv = self._buf.privileged if cfg.privileged_obs else np.zeros(0, dtype=np.float32)
        return sk.StepArrays(
            sim.step_handles(m, d), self._buf.clock, self._buf.out, self.rates.ticks_per_step,
            self.rates.substeps_per_tick, self.max_episode_steps,
            self._const.act_idx, self._const.q_nom, self.kp, self.kd, self._ep.action, self._ep.prev_action, self._ep.filtered,
            self._ep.q_des, self._ep.kpq, d.ctrl, float(cfg.action_scale), float(self._const.filter_alpha),
            head, args, self._buf.tau_gc,
            d.warning.number, self._const.divergence_ids,
            events, force, load, push, bodies, d.xfrc_applied, self._buf.load_now, self._buf.push_now,
            d.qpos, d.qvel, d.xmat, d.xpos, d.subtree_com, d.actuator_force, d.sensordata, m.opt.gravity,
            F_raw, int(bd.base), float(self._const.weight), self._buf.contact, self._ep.contact_prev, self._ep.sole, self._ep.sole_prev,
            idx.sole_body, idx.sole_center, self._const.qpos_act, self._const.q_nom_act, int(bd.torso), float(self.dt),
            self._const.torque_scale, self._const.weight_vec, float(cfg.posture_sigma), self._buf.terms,
            int(bd.base_qadr), float(cfg.fall_height_ratio), float(self._const.base_z0), float(cfg.fall_tilt),
            idx.qpos_ids, idx.dof_ids, self._const.gyro_src, self._const.gyro_idx, self._const.acc_idx, held_F, held_T,
            self._const.inv_limit, self._const.noise_std, self._buf.noise, self._buf.obs,
            s["filtered_action"].start if "filtered_action" in s else -1, float(self._const.obs_alpha), self._ep.obs_state, priv,
            self._const.priv_slices["load_mass"].start, self._const.priv_slices["push_force"].start, LOAD_SCALE, PUSH_SCALE,
            self._buf.tau_imp, self._const.rate_step, self._const.integral_step, self._const.integral_command, self._const.integral_start, self._ep.offset, s["set_point"].start if "set_point" in s else -1,
            idx.gear, bb.contacts.state, bb.implausible, self._buf.rows["tau_gc"],
            self._buf.rows["tau_motor"], self._buf.rows["in_contact"], self._buf.rows["implausible"])

    # ------------------------------------------------------------------ observation, reward, info

    def _observation(self):
        """The observation the last step or reset wrote (copies)."""
        if not self.config.privileged_obs:
            return self._buf.obs.copy()
        return {"policy": self._buf.obs.copy(), "privileged": self._buf.privileged.copy()}

    def _obs_noise_std(self) -> np.ndarray:
        """(n_obs,) standard deviation of the observation noise, in observation units (empty: off)."""
        nz, s = self.scenario.obs_noise, self.observation_structure
        parts = {"joint_pos": nz.joint_pos, "joint_vel": VEL_SCALE * nz.joint_vel, "gravity": nz.gravity,
                 "gyro": nz.gyro, "accelerometer": nz.accelerometer / STANDARD_GRAVITY}
        std = np.concatenate([np.full(size, parts.get(name, 0.0)) for name, size in s.items()])
        return std if std.any() else np.zeros(0)

    def _load_masses(self, t: float) -> np.ndarray:
        """(4,) kg hung at right elbow, left elbow, right hand, left hand at time ``t``."""
        ep = self._ep.episode
        out = np.zeros(4)
        if ep.loads is not None:
            mass = ep.loads.mass_at(t) / len(ep.loads.bodies)
            for b in ep.loads.bodies:
                out[np.flatnonzero(self._const.bodies.load_rows == b)[:1]] += mass
        return out

    def _push_force(self, t: float) -> np.ndarray:
        """(3,) N, world: the total push force at time ``t``."""
        ep = self._ep.episode
        if not ep.pushes.pushes:
            return np.zeros(3)
        return ep.pushes.force_at(t).sum(axis=0)

    def _episode_constants(self, ep: Episode) -> None:
        """What stays fixed through the episode: the privileged observation's ``mass_error`` and
        ``faults`` parts (per sensor in the layout of :data:`propgc_env.faults.FAULT_PARAMS`, scaled by
        :func:`propgc_env.faults.encode_faults`) and the
        fault descriptions of ``info``."""
        faults = ep.faults
        v = encode_faults(faults, self._const.m, self._const.weight, self._const.weight * TORQUE_LENGTH)
        s, p = self._const.priv_slices, self._buf.privileged
        p[s["mass_error"]] = ep.mass_factor[1:] - 1.0
        p[s["faults"]] = v.ravel()
        constant = slice(s["mass_error"].start, None)
        np.clip(p[constant], -OBS_CLIP, OBS_CLIP, out=p[constant])
        self._ep.fault_names = tuple(describe_fault(f) for f in faults)

    def _get_info(self) -> dict[str, Any]:
        """``info`` of the state the last step or reset left (copies of its output rows, written
        by ``step_kernel.info_terms`` and ``write_info``)."""
        r, out = self._buf.rows, self._buf.out
        tau_imp = r["tau_imp"].copy()
        if not np.isfinite(tau_imp).all():        # a non-finite state: the checked call names it
            d, idx = self.data, self._const.idx
            tau_imp = impedance_torque(d.qpos[idx.qpos_sel], d.qvel[idx.dof_sel], self._ep.q_des, 0.0, self.kp, self.kd)
        info = {
            "tau_gc": r["tau_gc"].copy(),
            "tau_imp": tau_imp,
            "tau_motor": r["tau_motor"].copy(),
            "in_contact": r["in_contact"].copy(),
            "implausible": r["implausible"].copy(),
            "contact": r["contact"].copy(),
            "load_mass": r["load_mass"].copy(),
            "push_force": r["push_force"].copy(),
            "faults": self._ep.fault_names,
            "time": int(self._buf.clock[sk.STEP_I]) * self.model.opt.timestep,
            "base_height": float(out[sk.HEIGHT]),
            "tilt": float(out[sk.TILT]),
            "posture_error": float(out[sk.POSTURE_ERROR]),
        }
        if self.config.diagnostics:
            info["diagnostics"] = self._diagnostics()
        return info

    def _diagnostics(self) -> dict[str, np.ndarray]:
        """Every other estimator's ``tau_gc`` from the backbone's readings and contact mask, and
        the true static torque of the current state (computed on a copy of the data)."""
        out = {}                                  # an estimator that cannot run on this state is left out
        r = sim.read(self.model, self.data, self._const.idx)
        F, T = (x.copy() for x in self.backbone.held_readings)
        mask = self.backbone.contacts.state.copy()
        for name in ESTIMATORS:
            if name == "none" or (name == self.backbone.estimator and self.backbone.direct_band_hz is None):
                continue
            try:
                out[name] = self.backbone.estimate(r, F, T, estimator=name, in_contact=mask).tau_gc
            except ValueError:
                continue
        scratch = self._buf.scratch
        mujoco.mj_copyData(scratch, self.model, self.data)
        sim.make_static(self.model, scratch)
        out["true"] = sim.static_joint_torque(self.model, scratch, self._const.idx)
        return out


def manual_tables(doc: str, rewards: str = rewards_markdown(), fault_params: tuple[str, ...] = FAULT_PARAMS) -> str:
    """The manual ``doc`` with the tables that have one definition elsewhere written in: the
    Rewards table (:func:`~propgc_env.envs.reward.rewards_markdown`, each row indented as the
    marker ``<REWARDS_TABLE>``) and the privileged ``faults`` row's columns (``<FAULT_COUNT>``,
    ``<FAULT_PARAMS>``: :data:`~propgc_env.faults.FAULT_PARAMS`); a marker that is not there is
    left out."""
    doc = re.sub(r"^( *)<REWARDS_TABLE>", lambda m: m.group(1) + ("\n" + m.group(1)).join(rewards.splitlines()),
                 doc, flags=re.M)
    return (doc.replace("<FAULT_COUNT>", str(len(fault_params)))
            .replace("<FAULT_PARAMS>", ", ".join(f"`{p}`" for p in fault_params)))


if HumanoidBalanceEnv.__doc__ is not None:       # None under python -OO
    HumanoidBalanceEnv.__doc__ = manual_tables(HumanoidBalanceEnv.__doc__)


def _private_model(nominal: Robot, config: EnvConfig) -> tuple[mujoco.MjModel, Robot, mujoco.MjData]:
    """A private copy of the robot's model (the env changes its masses and actuators) with the
    config's ``timestep`` and ``integrator``, the robot on it and its data."""
    model = copy.deepcopy(nominal.model)
    config.set_physics(model, nominal.config)
    return model, Robot(nominal.config, model), mujoco.MjData(model)


def _radians(deg: float | None) -> float | None:
    return None if deg is None else math.radians(deg)


def _group_mask(robot: Robot, name: str, groups: tuple[str, ...]) -> np.ndarray:
    """(n,) bool: the joints of ``groups``; ValueError naming the keyword ``name`` on an unknown
    group, or for ``action_groups`` when no joint is selected."""
    try:
        mask = robot.joint_mask(*groups)
    except KeyError as e:
        raise ValueError(f"{name}: {e.args[0]}") from None
    if name == "action_groups" and not mask.any():
        raise ValueError(f"action_groups must name at least one joint group, got {groups!r}")
    return mask


def _renderer(model: mujoco.MjModel, data: mujoco.MjData, base: int, config: EnvConfig):
    """The MuJoCo renderer for ``render_mode`` (None without one), after checking ``camera``
    against the model; the default camera tracks the base."""
    camera = config.camera
    cam_name = camera if isinstance(camera, str) else None
    cam_id = None if camera is None or cam_name is not None else int(camera)
    if cam_name is not None and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, cam_name) < 0:
        raise ValueError(f"camera: the model has no camera named {cam_name!r}")
    if cam_id is not None and not 0 <= cam_id < model.ncam:
        raise ValueError(f"camera: id {cam_id} out of range, the model has {model.ncam} cameras")
    if config.render_mode is None:
        return None
    from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer
    width, height = config.width, config.height
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    default_cam = {"type": int(mujoco.mjtCamera.mjCAMERA_TRACKING), "trackbodyid": int(base),
                   "distance": 2.6, "elevation": -12.0, "azimuth": 135.0}
    return MujocoRenderer(model, data, default_cam, width, height, camera_id=cam_id, camera_name=cam_name)
