"""Per-joint dynamic scales of a standing robot, from its model: what compliant gains derive from.

For joint ``i`` at the nominal posture (base upright, soles on the floor), with ``a_i`` its axis
and ``p_i`` its anchor:

* the **held part**: the bodies distal of the joint for an arm, head or torso joint; for a
  joint whose subtree holds a contact sensor (a leg joint, which in stance carries the body
  above it), the rest of the robot, shared equally between the contact limbs;
* ``m_i``, ``c_i``: its mass (kg) and centre of mass; ``l_i = |(c_i - p_i)_perp a_i|`` (m);
* the **gravity moment** ``m_i g l_i`` (N·m): the torque gravity exerts on the held part with
  its lever horizontal, the scale of the joint's gravity stiffness (N·m/rad);
* the **pendulum inertia** ``m_i l_i^2 + armature`` (kg·m²): the inertia that scale moves;
* the **tree inertia** ``M_ii`` (kg·m²): the joint-space mass matrix diagonal (armature
  included), the smallest inertia the joint's motor can meet, which bounds the damping an
  explicit physics step integrates stably (``kd dt / M_ii``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .base import Robot, subtree_mask


@dataclass(frozen=True)
class JointScales:
    """(n,) per controlled joint, actuator order: see the module docstring.

    Attributes:
        gravity_moment: m_i g l_i, N·m. pendulum_inertia: m_i l_i^2 + armature, kg·m².
        tree_inertia: M_ii at the posture, kg·m². supported_mass: m_i, kg.
    """

    gravity_moment: np.ndarray
    pendulum_inertia: np.ndarray
    tree_inertia: np.ndarray
    supported_mass: np.ndarray


def joint_scales(robot: Robot) -> JointScales:
    """The robot's :class:`JointScales` at its nominal standing posture."""
    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.initial_qpos()
    mujoco.mj_forward(m, d)
    sensor_bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, c.sensor_body) for c in robot.config.contacts]
    g = float(np.linalg.norm(m.opt.gravity))
    n = len(robot.joints)
    moment, pend, mass_out = np.zeros(n), np.zeros(n), np.zeros(n)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    joint_ids = m.actuator_trnid[:, 0]
    dofs = m.jnt_dofadr[joint_ids]
    for i, j in enumerate(joint_ids):
        distal = subtree_mask(m, int(m.jnt_bodyid[j]))
        leg = bool(distal[sensor_bodies].any())
        held = ~distal if leg else distal.copy()
        held[0] = False                                 # the world body
        mass = float(m.body_mass[held].sum())
        if mass <= 0.0:
            continue
        com = (m.body_mass[held, None] * d.xipos[held]).sum(axis=0) / mass
        share = mass / (len(sensor_bodies) if leg else 1)
        r = com - d.xanchor[j]
        a = d.xaxis[j]
        lever = float(np.linalg.norm(r - a * (r @ a)))
        moment[i] = share * g * lever
        pend[i] = share * lever ** 2 + float(m.dof_armature[dofs[i]])
        mass_out[i] = share
    return JointScales(moment, pend, full[dofs, dofs].copy(), mass_out)
