"""The one place that reads MuJoCo state into the arrays the method uses.

* :func:`index` resolves a :class:`~propgc_env.robots.base.Robot`'s names into index arrays and
  its :class:`~propgc_env.compensation.MassModel` (topology and masses).
* :func:`read` turns one ``MjData`` into a :class:`Readout`: sensor wrenches in DESIGN's
  convention and the base frame, joint anchors and axes, body COMs, sensor origins. (The
  backbone's per-tick path, :meth:`~propgc_env.controller.Backbone.update`, runs the same
  sensor conversion, :func:`_sensor_wrenches`, inside its compiled call.)
* :func:`static_sensor_readings` and :func:`static_joint_torque` give the truth the tests and
  experiments compare against (the torque that holds the current state statically).

MuJoCo's ``force`` / ``torque`` sensors report the wrench the *parent* body exerts on the site's
body, at the site, in the site frame. The supported part (above the sensor) receives the
opposite: ``F_j = -R_site f``, ``T_j = -R_site t`` (world), converted here once.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from .compensation import MassModel
from .robots.base import Robot, subtree_mask


@dataclass(frozen=True)
class RobotIndex:
    """Index arrays into a compiled model for one robot (``n`` controlled joints, ``m`` sensors).

    Attributes:
        base_body: body id of the floating base.
        joint_ids, dof_ids, qpos_ids: (n,) per controlled joint, in actuator order.
        actuator_ids: (n,) motor of each joint; gear: (n,) its gear (torque = gear * ctrl).
        sensor_body, site, force_adr, torque_adr: (m,) per contact limb.
        joint_sel, dof_sel, qpos_sel: the same as the id arrays, as slices where they are ranges
            (a slice copies faster than fancy indexing).
        sole_body: (m,) body carrying each sole; sole_center: (m, 3) sole centre in its frame, m.
        mass_model: topology and masses for :mod:`compensation`.
    """

    base_body: int
    joint_ids: np.ndarray
    dof_ids: np.ndarray
    qpos_ids: np.ndarray
    actuator_ids: np.ndarray
    gear: np.ndarray
    sensor_body: np.ndarray
    site: np.ndarray
    force_adr: np.ndarray
    torque_adr: np.ndarray
    joint_sel: slice | np.ndarray
    dof_sel: slice | np.ndarray
    qpos_sel: slice | np.ndarray
    sole_body: np.ndarray
    sole_center: np.ndarray
    mass_model: MassModel


@dataclass
class Readout:
    """One MuJoCo state as the estimators see it.

    Attributes:
        R_base: (3, 3) base orientation, world <- base. x_base: (3,) base origin, world, m.
        F_s, T_s: (m, 3) sensor wrenches on the supported part, **base frame**, N and N·m.
        sensor_pos: (m, 3) sensor origins, world, m.
        sole_pos: (m, 3) sole centres, world, m. sole_rotation: (m, 3, 3) sole frames, world <- sole.
            Both None unless read with ``soles=True`` (only the optimisation baseline needs them).
        anchors, axes: (n, 3) joint anchors (m) and unit axes, world.
        body_com: (nb, 3) body centres of mass, world, m.
        gravity: (3,) world gravity, m/s².
        q, qd: (n,) joint positions (rad) and velocities (rad/s).
    """

    R_base: np.ndarray
    x_base: np.ndarray
    F_s: np.ndarray
    T_s: np.ndarray
    sensor_pos: np.ndarray
    sole_pos: np.ndarray | None
    sole_rotation: np.ndarray | None
    anchors: np.ndarray
    axes: np.ndarray
    body_com: np.ndarray
    gravity: np.ndarray
    q: np.ndarray
    qd: np.ndarray

    def to_base(self, v_world: np.ndarray) -> np.ndarray:
        """Free vectors (..., 3) from world to base frame."""
        return v_world @ self.R_base

    def to_world(self, v_base: np.ndarray) -> np.ndarray:
        """Free vectors (..., 3) from base to world frame."""
        return v_base @ self.R_base.T


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str, robot: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise ValueError(f"robot {robot!r}: model has no {kind.name[6:].lower()} named {name!r}")
    return i


def _as_slice(ids: np.ndarray) -> slice | np.ndarray:
    """``ids`` as a slice when they are consecutive, else the array itself."""
    ids = np.asarray(ids)
    if len(ids) and np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids))):
        return slice(int(ids[0]), int(ids[0]) + len(ids))
    return ids.copy()


def index(robot: Robot, body_mass: np.ndarray | None = None) -> RobotIndex:
    """Resolve ``robot``'s names into a :class:`RobotIndex`.

    Args:
        robot: the robot.
        body_mass: optional (nb,) masses for the controller's mass model (default: the model's
            own). Pass the nominal masses when the simulated model has been perturbed.
    """
    m, cfg = robot.model, robot.config
    name = cfg.name
    joint_ids = m.actuator_trnid[:, 0].copy()
    for j in joint_ids:
        if m.jnt_type[j] not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise ValueError(f"robot {name!r}: actuated joint {j} is not a hinge or slide joint")
    sensor_body = np.array([_id(m, mujoco.mjtObj.mjOBJ_BODY, c.sensor_body, name) for c in cfg.contacts])
    site = np.array([_id(m, mujoco.mjtObj.mjOBJ_SITE, c.site, name) for c in cfg.contacts])
    force_adr, torque_adr = [], []
    for c, s in zip(cfg.contacts, site):
        for sensor, kind, out in ((c.force_sensor, mujoco.mjtSensor.mjSENS_FORCE, force_adr),
                                  (c.torque_sensor, mujoco.mjtSensor.mjSENS_TORQUE, torque_adr)):
            k = _id(m, mujoco.mjtObj.mjOBJ_SENSOR, sensor, name)
            if m.sensor_type[k] != int(kind) or m.sensor_objid[k] != s:
                raise ValueError(f"robot {name!r}: sensor {sensor!r} is not a {kind.name[9:].lower()} "
                                 f"sensor on site {c.site!r}")
            out.append(m.sensor_adr[k])
    below = np.array([subtree_mask(m, b) for b in sensor_body], dtype=float)
    joint_body = m.jnt_bodyid[joint_ids]
    joint_subtree = np.array([subtree_mask(m, b) for b in joint_body], dtype=float)
    # A joint on the sensor body itself acts across the sensor; deeper ones are below it.
    strictly_below = below.astype(bool)[:, joint_body].T & (joint_body[:, None] != sensor_body[None, :])
    compensated = ~strictly_below.any(axis=1)
    joint_sensor = joint_subtree[:, sensor_body] * compensated[:, None]
    masses = m.body_mass.copy() if body_mass is None else np.asarray(body_mass, dtype=float)
    if masses.shape != (m.nbody,):
        raise ValueError(f"body_mass must have shape ({m.nbody},), got {masses.shape}")
    return RobotIndex(
        base_body=_id(m, mujoco.mjtObj.mjOBJ_BODY, cfg.base_body, name),
        joint_ids=joint_ids, dof_ids=m.jnt_dofadr[joint_ids].copy(), qpos_ids=m.jnt_qposadr[joint_ids].copy(),
        joint_sel=_as_slice(joint_ids), dof_sel=_as_slice(m.jnt_dofadr[joint_ids]),
        qpos_sel=_as_slice(m.jnt_qposadr[joint_ids]),
        actuator_ids=np.arange(m.nu), gear=m.actuator_gear[:, 0].copy(),
        sensor_body=sensor_body, site=site, force_adr=np.array(force_adr), torque_adr=np.array(torque_adr),
        sole_body=np.array([_id(m, mujoco.mjtObj.mjOBJ_BODY, c.sole_body, name) for c in cfg.contacts]),
        sole_center=np.array([c.sole_center for c in cfg.contacts], dtype=float),
        mass_model=MassModel(masses, joint_subtree, joint_sensor, below, compensated),
    )


def sensor_wrenches_world(data: mujoco.MjData, idx: RobotIndex) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3) force and torque on the supported part at each sensor, **world** frame."""
    F, T = np.empty((len(idx.site), 3)), np.empty((len(idx.site), 3))
    _sensor_wrenches(data.site_xmat, data.sensordata, idx.site, idx.force_adr, idx.torque_adr, np.eye(3), F, T)
    return F, T


@njit(cache=True, error_model="numpy")
def _sensor_wrenches(site_xmat, sensordata, site, force_adr, torque_adr, R_base, F, T):  # pragma: no cover
    """F_j = -R_base^T R_site f_j (and T_j alike): DESIGN's convention, in R_base's frame."""
    for j in range(site.shape[0]):
        R = site_xmat[site[j]].reshape(3, 3)
        f = sensordata[force_adr[j]:force_adr[j] + 3]
        t = sensordata[torque_adr[j]:torque_adr[j] + 3]
        fw0 = R[0, 0] * f[0] + R[0, 1] * f[1] + R[0, 2] * f[2]
        fw1 = R[1, 0] * f[0] + R[1, 1] * f[1] + R[1, 2] * f[2]
        fw2 = R[2, 0] * f[0] + R[2, 1] * f[1] + R[2, 2] * f[2]
        tw0 = R[0, 0] * t[0] + R[0, 1] * t[1] + R[0, 2] * t[2]
        tw1 = R[1, 0] * t[0] + R[1, 1] * t[1] + R[1, 2] * t[2]
        tw2 = R[2, 0] * t[0] + R[2, 1] * t[1] + R[2, 2] * t[2]
        for k in range(3):
            F[j, k] = -(R_base[0, k] * fw0 + R_base[1, k] * fw1 + R_base[2, k] * fw2)
            T[j, k] = -(R_base[0, k] * tw0 + R_base[1, k] * tw1 + R_base[2, k] * tw2)


def read(model: mujoco.MjModel, data: mujoco.MjData, idx: RobotIndex, soles: bool = True) -> Readout:
    """Read the state after ``mj_forward`` / ``mj_step`` (sensors and kinematics current).

    After ``mj_step`` the sensors and poses are those computed at the start of the step while
    ``q``, ``qd`` are already integrated: they lag by one timestep, as a real robot's sensors
    lag its encoders by a sample. ``soles=False`` skips the sole frames (see :class:`Readout`).
    """
    R_base = data.xmat[idx.base_body].reshape(3, 3).copy()
    m = len(idx.site)
    F_s, T_s = np.empty((m, 3)), np.empty((m, 3))
    _sensor_wrenches(data.site_xmat, data.sensordata, idx.site, idx.force_adr, idx.torque_adr, R_base, F_s, T_s)
    sole_pos = sole_R = None
    if soles:
        sole_R = data.xmat[idx.sole_body].reshape(-1, 3, 3)
        sole_pos = data.xpos[idx.sole_body] + (sole_R @ idx.sole_center[:, :, None])[:, :, 0]
    return Readout(
        R_base=R_base, x_base=data.xpos[idx.base_body].copy(), F_s=F_s, T_s=T_s,
        sensor_pos=data.site_xpos[idx.site], sole_pos=sole_pos, sole_rotation=sole_R,
        anchors=data.xanchor[idx.joint_sel].copy(), axes=data.xaxis[idx.joint_sel].copy(),
        body_com=data.xipos.copy(), gravity=model.opt.gravity.copy(),
        q=data.qpos[idx.qpos_sel].copy(), qd=data.qvel[idx.dof_sel].copy(),
    )


def make_static(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Put ``data`` in the static version of its state: qvel = 0, forward dynamics for the
    contact forces at this posture, then qacc = 0 and the sensors recomputed from those forces.

    Afterwards the F/T sensors read the static wrenches that balance the contact forces MuJoCo
    solved for, and :func:`static_joint_torque` is the torque that holds this state with them.
    """
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    data.qacc[:] = 0.0
    mujoco.mj_rnePostConstraint(model, data)
    mujoco.mj_sensorAcc(model, data)


def static_joint_torque(model: mujoco.MjModel, data: mujoco.MjData, idx: RobotIndex) -> np.ndarray:
    """(n,) joint torque that gives ``qacc = 0`` with the current constraint forces, N·m.

    ``qfrc_bias - qfrc_constraint - qfrc_applied - J^T xfrc_applied`` on the controlled joints
    (at ``qvel = 0`` this is the static torque). Passive forces (joint springs, damping) are not
    gravity and are left out, as a gravity compensator leaves them out. The six rows of the base
    (:func:`base_residual`) say how far from static the state is.
    """
    return _static_generalized_force(model, data)[idx.dof_ids]


def base_residual(model: mujoco.MjModel, data: mujoco.MjData, idx: RobotIndex) -> np.ndarray:
    """(6,) unbalanced generalized force on the free base, N and N·m (0 when truly static)."""
    dof = model.jnt_dofadr[model.body_jntadr[idx.base_body]]
    return _static_generalized_force(model, data)[dof:dof + 6]


def _static_generalized_force(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    xfrc = np.zeros(model.nv)
    for b in np.flatnonzero(np.any(data.xfrc_applied != 0.0, axis=1)):
        mujoco.mj_applyFT(model, data, data.xfrc_applied[b, :3], data.xfrc_applied[b, 3:],
                          data.xipos[b], b, xfrc)
    return data.qfrc_bias - data.qfrc_constraint - data.qfrc_applied - xfrc


def apply_body_forces(data: mujoco.MjData, bodies: np.ndarray, forces: np.ndarray) -> None:
    """Set external forces (k, 3), N, world frame, at the COMs of ``bodies`` (k,) (overwrites
    their ``xfrc_applied``; torques zero). Used for hung loads and pushes."""
    data.xfrc_applied[bodies, :3] = forces
    data.xfrc_applied[bodies, 3:] = 0.0
