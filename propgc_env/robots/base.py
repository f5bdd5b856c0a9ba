"""What the rest of the project needs to know about a humanoid, and the compiled model.

A robot is a MuJoCo model (with a floor, F/T sensors on each contact limb and one motor per
controlled joint) plus a :class:`RobotConfig` that names the parts the method needs: the base
body whose frame the estimation uses, the contact limbs and their sensors, the standing
posture, the joint groups and their stiff position gains.

Every robot module (``hrp4.py`` builds one from a parameter table, ``loader.py`` wraps any
MJCF humanoid described by a YAML file) returns a :class:`Robot`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import mujoco
import numpy as np


@dataclass(frozen=True)
class ContactConfig:
    """One contact limb and its 6-axis F/T sensor.

    Attributes:
        name: limb name, e.g. ``"right_foot"``.
        sensor_body: the body just below the sensor. The sensor measures the wrench across the
            connection between this body and its parent; everything in this body's subtree is
            "below the sensor" (its mass is carried by the sensor wrench while in contact).
            Joints on ``sensor_body`` itself act across the sensor (e.g. JVRC-1's ankle pitch,
            whose torque the sensor reads); joints deeper in the subtree (a toe) are below it.
        site: the sensor site (on ``sensor_body``); its origin is the sensor origin ``s_j``.
        force_sensor, torque_sensor: names of MuJoCo ``force`` / ``torque`` sensors at ``site``.
        sole_body: body carrying the sole geometry (defaults to ``sensor_body``).
        sole_center: sole centre on the ground plane, in ``sole_body``'s frame, m.
        sole_half_extent: half length (x) and half width (y) of the sole rectangle, m.
    """

    name: str
    sensor_body: str
    site: str
    force_sensor: str
    torque_sensor: str
    sole_body: str
    sole_center: tuple[float, float, float]
    sole_half_extent: tuple[float, float]


@dataclass(frozen=True)
class Gains:
    """Stiff position-control gains of one joint group: kp N·m/rad, kd N·m·s/rad."""

    kp: float
    kd: float


DEFAULT_DIRECT_BAND_HZ = (0.25, 30.0)
"""The direct band of a robot whose file names none, Hz: the lower corner below the sway a push
excites (0.64 s high-pass time constant: the 160 N diagonal pushes of hrp4_class need <= 0.25
Hz), the upper one where the sensor noise is cut (Table I's noise variance about half of
direct's). A robot whose lightly damped ankle sway the filter's phase lag destabilises takes a
higher lower corner (``configs/robots/booster_t1.yaml``); docs/reproduction.md §8."""

DEFAULT_ENV_TIMESTEP = 0.005
"""The env's physics step on a robot whose file names none, s (5 ms ``implicitfast``: the built-in
robots resolve it, docs/physics.md)."""


@dataclass(frozen=True)
class RobotConfig:
    """The named parts of a humanoid that the method and the experiments refer to.

    Attributes:
        name: robot name (``"hrp4c"``, ``"jvrc1"``, ...).
        base_body: the floating base (waist / pelvis); estimation is done in its frame.
        contacts: the contact limbs, right first by convention (Table I reads the right knee).
        posture: nominal standing posture, joint name -> rad; joints not named stand at 0.
        groups: joint groups, group name -> joint names (``legs``, ``torso``, ``arms``,
            ``head``, ``toes``, ...). Every controlled joint is in exactly one group.
        gains: stiff position gains per group.
        torque_limits: |tau| limit per group, N·m, used where the model has no actuator limit.
        knees: (right, left) knee joint names.
        hips: the hip joints put under impedance in the paper's Fig. 4 experiment.
        load_bodies: (right, left) bodies where external arm loads hang (the elbows).
        base_height: initial height of the base origin, m, for the standing posture.
        direct_band_hz: ``(low, high)``, Hz: the band in which the env's default backbone
            (HumanoidBalance-v3) compensates from the readings as measured
            (:class:`propgc_env.controller.Backbone`'s ``direct_band_hz``); default
            :data:`DEFAULT_DIRECT_BAND_HZ`.
        env_timestep: the physics step the env runs this robot on by default (its ``timestep="robot"``,
            HumanoidBalance-v4), s; default :data:`DEFAULT_ENV_TIMESTEP`. A robot whose light
            joints the 5 ms step does not resolve names a finer one (``configs/robots/booster_t1.yaml``).
    """

    name: str
    base_body: str
    contacts: tuple[ContactConfig, ...]
    posture: Mapping[str, float]
    groups: Mapping[str, tuple[str, ...]]
    gains: Mapping[str, Gains]
    torque_limits: Mapping[str, float]
    knees: tuple[str, str]
    hips: tuple[str, ...]
    load_bodies: tuple[str, str]
    base_height: float
    direct_band_hz: tuple[float, float] = DEFAULT_DIRECT_BAND_HZ
    env_timestep: float = DEFAULT_ENV_TIMESTEP

    def __post_init__(self) -> None:
        if not (isinstance(self.env_timestep, (int, float)) and 0.0 < self.env_timestep <= 0.01):
            raise ValueError(f"robot {self.name!r}: 'env_timestep' must be in (0, 0.01] s, got {self.env_timestep!r}")
        object.__setattr__(self, "env_timestep", float(self.env_timestep))
        band = tuple(float(x) for x in self.direct_band_hz)
        if len(band) != 2 or not (math.isfinite(band[1]) and 0.0 < band[0] < band[1]):
            raise ValueError(f"robot {self.name!r}: 'direct_band_hz' must be [low, high] Hz with 0 < low < high, "
                             f"got {self.direct_band_hz!r}")
        object.__setattr__(self, "direct_band_hz", band)
        object.__setattr__(self, "posture", MappingProxyType(dict(self.posture)))
        object.__setattr__(self, "groups", MappingProxyType({k: tuple(v) for k, v in self.groups.items()}))
        object.__setattr__(self, "gains", MappingProxyType(dict(self.gains)))
        object.__setattr__(self, "torque_limits", MappingProxyType(dict(self.torque_limits)))
        if not self.contacts:
            raise ValueError(f"robot {self.name!r}: 'contacts' must name at least one limb")
        missing = set(self.groups) - set(self.gains)
        if missing:
            raise ValueError(f"robot {self.name!r}: 'gains' has no entry for groups {sorted(missing)}")

    def group_of(self, joint: str) -> str:
        """The group a joint belongs to; KeyError naming the joint if none."""
        for group, joints in self.groups.items():
            if joint in joints:
                return group
        raise KeyError(f"robot {self.name!r}: joint {joint!r} is in no group")


@dataclass
class Robot:
    """A compiled robot: the MuJoCo model and its config.

    Attributes:
        config: the named parts.
        model: compiled MuJoCo model with a floor, the F/T sensors and one motor per joint.
        joints: names of the controlled joints, in actuator order (one motor each).
        q_nominal: (len(joints),) standing posture in actuator order, rad.
        kp, kd: (len(joints),) stiff position gains in actuator order.
        torque_limit: (len(joints),) |tau| limit, N·m, in actuator order.
    """

    config: RobotConfig
    model: mujoco.MjModel
    joints: tuple[str, ...] = field(init=False)
    q_nominal: np.ndarray = field(init=False)
    kp: np.ndarray = field(init=False)
    kd: np.ndarray = field(init=False)
    torque_limit: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        m, cfg = self.model, self.config
        joints = []
        for a in range(m.nu):
            if m.actuator_trntype[a] != int(mujoco.mjtTrn.mjTRN_JOINT):
                raise ValueError(f"robot {cfg.name!r}: actuator {a} does not drive a joint")
            joints.append(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.actuator_trnid[a, 0]))
        self.joints = tuple(joints)
        unknown = set(cfg.posture) - set(joints)
        if unknown:
            raise ValueError(f"robot {cfg.name!r}: posture names unknown joints {sorted(unknown)}")
        groups = [cfg.group_of(j) for j in joints]
        self.q_nominal = np.array([cfg.posture.get(j, 0.0) for j in joints])
        self.kp = np.array([cfg.gains[g].kp for g in groups])
        self.kd = np.array([cfg.gains[g].kd for g in groups])
        self.torque_limit = np.array([_actuator_torque_limit(m, a, cfg.torque_limits.get(g, np.inf))
                                      for a, g in enumerate(groups)])

    def joint_mask(self, *groups: str) -> np.ndarray:
        """(len(joints),) bool: joints in any of the named groups (KeyError on an unknown group)."""
        names = set()
        for g in groups:
            if g not in self.config.groups:
                raise KeyError(f"robot {self.config.name!r} has no joint group {g!r}; "
                               f"groups: {sorted(self.config.groups)}")
            names.update(self.config.groups[g])
        return np.array([j in names for j in self.joints])

    def initial_qpos(self, base_height: float | None = None) -> np.ndarray:
        """(nq,) standing state: base upright at ``base_height`` (default the config's), joints
        at the posture."""
        m = self.model
        qpos = m.qpos0.copy()
        base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, self.config.base_body)
        if base < 0:
            raise ValueError(f"robot {self.config.name!r}: no base body {self.config.base_body!r} in the model")
        jnt = m.body_jntadr[base]
        if jnt < 0 or m.jnt_type[jnt] != int(mujoco.mjtJoint.mjJNT_FREE):
            raise ValueError(f"robot {self.config.name!r}: base body {self.config.base_body!r} has no free joint")
        adr = m.jnt_qposadr[jnt]
        z = self.config.base_height if base_height is None else base_height
        qpos[adr:adr + 7] = [0.0, 0.0, z, 1.0, 0.0, 0.0, 0.0]
        for name, value in self.config.posture.items():
            qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = value
        return qpos


def _actuator_torque_limit(m: mujoco.MjModel, a: int, fallback: float) -> float:
    """|joint torque| limit of motor ``a``: forcerange, else ctrlrange, times the gear, else
    ``fallback``; never above the joint's own ``actuatorfrcrange`` (MuJoCo clips the joint's
    total actuator torque to it)."""
    gear = abs(m.actuator_gear[a, 0])
    if m.actuator_forcelimited[a]:
        limit = float(np.max(np.abs(m.actuator_forcerange[a])) * gear)
    elif m.actuator_ctrllimited[a]:
        limit = float(np.max(np.abs(m.actuator_ctrlrange[a])) * gear)
    else:
        limit = float(fallback)
    j = m.actuator_trnid[a, 0]
    if m.jnt_actfrclimited[j]:
        limit = min(limit, float(np.max(np.abs(m.jnt_actfrcrange[j]))))
    return limit


def subtree_mask(model: mujoco.MjModel, root: int) -> np.ndarray:
    """(nb,) bool: the bodies in the subtree of body ``root`` (inclusive)."""
    inside = np.zeros(model.nbody, dtype=bool)
    inside[root] = True
    for b in range(root + 1, model.nbody):           # parents precede children in MuJoCo
        inside[b] = inside[model.body_parentid[b]]
    return inside


def lowest_point(model: mujoco.MjModel, qpos: np.ndarray, geoms: list[int] | None = None) -> float:
    """World z (m) of the lowest point of the floor-colliding ``geoms`` (default: all geoms not
    on the world body) at ``qpos``; exact for spheres, capsules, boxes and meshes."""
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model, d)
    if geoms is None:
        geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    heights = [_lowest_point(model, d, g) for g in geoms if model.geom_contype[g] or model.geom_conaffinity[g]]
    if not heights:
        raise ValueError("no floor-colliding geoms to stand on")
    return min(heights)


def _lowest_point(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> float:
    R, pos, size = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g], m.geom_size[g]
    kind = m.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(pos[2] - size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return float(pos[2] - abs(R[2, 2]) * size[1] - size[0])
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = m.geom_dataid[g]
        local = m.mesh_vert[m.mesh_vertadr[mesh]:m.mesh_vertadr[mesh] + m.mesh_vertnum[mesh]]
    else:   # a box, or the bounding box of any other shape
        half = size if kind == mujoco.mjtGeom.mjGEOM_BOX else m.geom_aabb[g, 3:]
        centre = np.zeros(3) if kind == mujoco.mjtGeom.mjGEOM_BOX else m.geom_aabb[g, :3]
        local = centre + half * np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    return float((pos + local @ R.T)[:, 2].min())
