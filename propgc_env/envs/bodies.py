"""The bodies and sensors of a robot that the env refers to: base, torso, load points, IMU."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import mujoco
import numpy as np

from ..robots.base import Robot, subtree_mask
from ..sim import RobotIndex
from .scenario import PUSH_BODIES


@dataclass(frozen=True)
class Bodies:
    """Body ids and sensor addresses in the env's model.

    Attributes:
        base: the floating base body. base_qadr: its free joint's qpos address (position, then
            the quaternion w, x, y, z). base_dof: its free joint's first dof (linear, then angular).
        torso: the body of the most distal torso joint (the chest), else the base.
        attach: load attachment name of the scenario (``elbows``, ``hands``, ``right_elbow``,
            ...) -> body ids.
        load_rows: (4,) bodies of the right elbow, left elbow, right hand, left hand (the rows of
            ``load_mass`` in info and the privileged observation).
        push_body: the body pushes act on (the scenario's ``pushes.body``).
        gyro_adr, acc_adr: (3,) ``sensordata`` addresses of a gyro and an accelerometer on a site
            of the base body, or None where the model has none.
    """

    base: int
    base_qadr: int
    base_dof: int
    torso: int
    attach: Mapping[str, tuple[int, ...]]
    load_rows: np.ndarray
    push_body: int
    gyro_adr: np.ndarray | None
    acc_adr: np.ndarray | None

    @classmethod
    def find(cls, robot: Robot, idx: RobotIndex, push_body: str) -> Bodies:
        """Look the bodies up in ``robot.model``; ValueError naming the robot file's
        ``load_bodies`` or the scenario's ``pushes.body`` when a body is missing."""
        m = robot.model
        base = idx.base_body
        torso = _torso_body(robot, idx)
        elbows = tuple(_body_id(m, b, "robot load_bodies") for b in robot.config.load_bodies)
        hands = tuple(_hand_body(robot, idx, e) for e in elbows)
        attach = {"elbows": elbows, "hands": hands, "right_elbow": (elbows[0],), "left_elbow": (elbows[1],),
                  "right_hand": (hands[0],), "left_hand": (hands[1],)}
        symbolic = dict(zip(PUSH_BODIES, (torso, base)))
        push = symbolic[push_body] if push_body in symbolic else _body_id(m, push_body, "scenario field 'pushes.body'")
        gyro, acc = _imu_sensors(m, base)
        jnt = m.body_jntadr[base]
        return cls(base=base, base_qadr=int(m.jnt_qposadr[jnt]), base_dof=int(m.jnt_dofadr[jnt]), torso=torso,
                   attach=attach, load_rows=np.array([elbows[0], elbows[1], hands[0], hands[1]]),
                   push_body=push, gyro_adr=gyro, acc_adr=acc)


def _body_id(m: mujoco.MjModel, name: str, what: str) -> int:
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    if i < 0:
        raise ValueError(f"{what}: the model has no body named {name!r}")
    return int(i)


def _torso_body(robot: Robot, idx: RobotIndex) -> int:
    """The body of the most distal torso joint (the chest), else the base."""
    if "torso" not in robot.config.groups:
        return idx.base_body
    return int(robot.model.jnt_bodyid[idx.joint_ids[robot.joint_mask("torso")]].max())


def _hand_body(robot: Robot, idx: RobotIndex, elbow: int) -> int:
    """The deepest body below ``elbow`` moved by a joint of the elbow joint's group (the wrist)."""
    joint_bodies = robot.model.jnt_bodyid[idx.joint_ids]
    candidates = subtree_mask(robot.model, elbow)[joint_bodies]
    own = np.flatnonzero(joint_bodies == elbow)
    if len(own):                              # only joints of the elbow joint's group
        candidates &= robot.joint_mask(robot.config.group_of(robot.joints[own[0]]))
    return int(joint_bodies[candidates].max(initial=elbow))


def _imu_sensors(m: mujoco.MjModel, base: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Addresses of a gyro and an accelerometer on a site of the base body (None if absent)."""
    found = {}
    for s in range(m.nsensor):
        if m.sensor_objtype[s] != int(mujoco.mjtObj.mjOBJ_SITE) or m.site_bodyid[m.sensor_objid[s]] != base:
            continue
        for kind in (mujoco.mjtSensor.mjSENS_GYRO, mujoco.mjtSensor.mjSENS_ACCELEROMETER):
            if m.sensor_type[s] == int(kind) and kind not in found:
                found[kind] = m.sensor_adr[s] + np.arange(3)
    return found.get(mujoco.mjtSensor.mjSENS_GYRO), found.get(mujoco.mjtSensor.mjSENS_ACCELEROMETER)
