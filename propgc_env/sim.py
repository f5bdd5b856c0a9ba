"""The one place that reads MuJoCo state into the arrays the method uses.

* :func:`index` resolves a :class:`~propgc_env.robots.base.Robot`'s names into index arrays and
  its :class:`~propgc_env.compensation.MassModel` (topology and masses).
* :func:`read` turns one ``MjData`` into a :class:`Readout`: sensor wrenches in DESIGN's
  convention and the base frame, joint anchors and axes, body COMs, sensor origins. A readout
  names the robot it was read from, and :meth:`Readout.check` is the one check, before any
  compiled kernel indexes its arrays, that it fits a robot's index. (The
  backbone's per-tick path, :meth:`~propgc_env.controller.Backbone.update`, runs the same
  sensor conversion, :func:`sensor_wrenches_kernel`, inside its compiled call.)
* :data:`MJ_STEP` and :func:`step_handles` let a compiled kernel step an ``MjData`` itself
  (``mj_step`` of the library the bindings loaded, called with the GIL released), so that an
  env step runs with no Python between its physics steps (:mod:`propgc_env.envs.step_kernel`).
* :func:`static_sensor_readings` and :func:`static_joint_torque` give the truth the tests and
  experiments compare against (the torque that holds the current state statically).

MuJoCo's ``force`` / ``torque`` sensors report the wrench the *parent* body exerts on the site's
body, at the site, in the site frame. The supported part (above the sensor) receives the
opposite: ``F_j = -R_site f``, ``T_j = -R_site t`` (world), converted here once.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numba import boolean, float64, int64, njit

from . import checks
from .compensation import MassModel
from .robots.base import Robot, subtree_mask

INTEGRATORS = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
               "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
               "rk4": mujoco.mjtIntegrator.mjINT_RK4}
"""Integrator name (the env's ``integrator`` keyword, the CLIs' choices) -> MuJoCo's integrator."""


def _library_mj_step():
    """``mj_step(const mjModel*, mjData*)`` of the MuJoCo library that the Python bindings loaded
    (``libmujoco.so.<version>`` beside them: the same code, and the same process-wide state,
    as ``mujoco.mj_step``), as a ctypes function a numba kernel can call."""
    folder = Path(mujoco.__file__).parent
    names = [f"libmujoco.so.{mujoco.__version__}", f"libmujoco.{mujoco.__version__}.dylib", "mujoco.dll"]
    path = next((folder / n for n in names if (folder / n).exists()), None)
    if path is None:
        raise ImportError(f"the MuJoCo library of mujoco {mujoco.__version__} is not beside its bindings ({folder})")
    fn = ctypes.CDLL(str(path)).mj_step
    fn.argtypes, fn.restype = (ctypes.c_void_p, ctypes.c_void_p), None
    return fn


MJ_STEP = _library_mj_step()
"""MuJoCo's ``mj_step`` for compiled kernels: pass it as an argument (numba types it as a
first-class function, so the kernel stays cacheable) with :func:`step_handles`' addresses.
Bit-identical to ``mujoco.mj_step`` (tested). Warnings go where ``mujoco.mj_step``'s go (the
data's ``warning`` counters); a MuJoCo *error* (``mju_error``: out of arena memory) raised
inside a compiled kernel would end the process, where the bindings would raise: the env's
models never reach one (their arena holds every contact the feet make)."""


def step_handles(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """(2,) uint64: the addresses of ``model`` and ``data`` for :data:`MJ_STEP` in a kernel, valid
    while both live (the caller keeps them). ``data`` must be of ``model`` (``ValueError``)."""
    check_data(data, model)
    return np.array([model._address, data._address], dtype=np.uint64)


def steps_per_update(timestep: float, rate_hz: float) -> int | None:
    """Physics steps of ``timestep`` s per update at ``rate_hz`` Hz (a backbone's), or None when
    the rate does not divide the physics rate (or exceeds it). The one test of that, for the env,
    the stability analysis and the suites."""
    n = 1.0 / (timestep * rate_hz)
    return int(round(n)) if round(n) >= 1 and abs(n - round(n)) <= 1e-9 else None


def integrator_name(integrator: int) -> str:
    """The :data:`INTEGRATORS` name of a ``mjtIntegrator`` value (``model.opt.integrator``)."""
    return mujoco.mjtIntegrator(int(integrator)).name.split("_", 1)[1].lower()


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
        robot: the robot's name; model_sizes: ``(nbody, njnt, nsite, nsensordata)`` of its model
            (what every array read with this index is checked against).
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
    robot: str
    model_sizes: tuple[int, int, int, int]


def _model_sizes(model: mujoco.MjModel) -> tuple[int, int, int, int]:
    return model.nbody, model.njnt, model.nsite, model.nsensordata


def check_data(data: mujoco.MjData, model: mujoco.MjModel | None = None, idx: RobotIndex | None = None) -> None:
    """``ValueError`` unless ``data`` is an ``MjData`` of ``model`` and of the model ``idx`` was
    built for (compiled kernels index ``data``'s arrays with ``idx``'s ids and do not
    bound-check; the sizes compared are ``(nbody, njnt, nsite, nsensordata)``)."""
    if not isinstance(data, mujoco.MjData):
        raise ValueError(f"data must be a mujoco.MjData, got {type(data).__name__}")
    got = (data.xmat.shape[0], data.xanchor.shape[0], data.site_xpos.shape[0], data.sensordata.shape[0])
    if model is not None and got != _model_sizes(model):
        what, sizes = "this model", _model_sizes(model)
    elif idx is not None and got != idx.model_sizes:
        what, sizes = f"robot {idx.robot!r}'s model", idx.model_sizes
    else:
        return
    raise ValueError(f"data is not an MjData of {what}: (nbody, njnt, nsite, nsensordata) {got} vs {sizes}")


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
        robot: the name of the robot it was read from (:attr:`RobotIndex.robot`).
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
    robot: str

    def check(self, idx: RobotIndex) -> None:
        """``ValueError`` naming the field unless this readout fits ``idx``'s robot: read from
        the robot of that name, every array float64 of that robot's shape (``n`` joints, ``m``
        sensors, ``nb`` bodies), and, except the sensor readings ``F_s``, ``T_s`` (a dead
        sensor's NaN is the backbone's to hold), finite: positions within
        :data:`~propgc_env.checks.LENGTH`, rotations and axes within
        :data:`~propgc_env.checks.UNIT`, gravity non-zero within :data:`~propgc_env.checks.GRAVITY`.

        The backbone calls it before its compiled kernels index these arrays. One compiled call
        checks a valid readout (its signature takes float64 arrays only); anything else goes
        through the field-by-field check that names what is wrong."""
        if self.robot != idx.robot:
            raise ValueError(f"readout was read from robot {self.robot!r}, not {idx.robot!r}")
        n, m, nb = len(idx.joint_ids), len(idx.site), idx.model_sizes[0]
        L, U = checks.LENGTH.limit, checks.UNIT.limit
        try:
            ok = _readout_ok(self.R_base, self.x_base, self.F_s, self.T_s, self.sensor_pos, self.anchors, self.axes,
                             self.body_com, self.gravity, self.q, self.qd, n, m, nb, L, U, checks.GRAVITY.limit)
            if ok and (self.sole_pos is not None or self.sole_rotation is not None):
                ok = _soles_ok(self.sole_pos, self.sole_rotation, m, L, U)
        except TypeError:                   # not float64 arrays of the right dimensions (or read-only)
            ok = False
        if not ok:
            self._check_fields(idx.robot, n, m, nb)

    def _check_fields(self, robot: str, n: int, m: int, nb: int) -> None:
        """:meth:`check` field by field: raises naming the first bad field."""
        L, U, finite = checks.LENGTH, checks.UNIT, checks.Bound(checks.FLOAT_MAX, "")
        fields = [("R_base", (3, 3), U), ("x_base", (3,), L), ("F_s", (m, 3), None), ("T_s", (m, 3), None),
                  ("sensor_pos", (m, 3), L), ("anchors", (n, 3), L), ("axes", (n, 3), U), ("body_com", (nb, 3), L),
                  ("gravity", (3,), checks.GRAVITY), ("q", (n,), finite), ("qd", (n,), finite)]
        if self.sole_pos is not None or self.sole_rotation is not None:
            fields += [("sole_pos", (m, 3), L), ("sole_rotation", (m, 3, 3), U)]
        for name, shape, bound in fields:
            a = getattr(self, name)
            if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == shape):
                got = f"{a.dtype} array of shape {a.shape}" if isinstance(a, np.ndarray) else type(a).__name__
                raise ValueError(f"readout.{name} must be a float64 array of shape {shape} (robot {robot!r}), "
                                 f"got {got}")
            if bound is not None:
                checks.array(a, shape, f"readout.{name}", bound)
        if not self.gravity.any():
            raise ValueError("readout.gravity must be a non-zero vector")

    def to_base(self, v_world: np.ndarray) -> np.ndarray:
        """Free vectors (..., 3) from world to base frame."""
        return v_world @ self.R_base

    def to_world(self, v_base: np.ndarray) -> np.ndarray:
        """Free vectors (..., 3) from base to world frame."""
        return v_base @ self.R_base.T


_M2, _V = float64[:, :], float64[:]


@njit(boolean(_M2, _V, _M2, _M2, _M2, _M2, _M2, _M2, _V, _V, _V, int64, int64, int64, float64, float64, float64),
      cache=True)
def _readout_ok(R_base, x_base, F_s, T_s, sensor_pos, anchors, axes, body_com, gravity, q, qd, n, m, nb, length,
                unit, g):  # pragma: no cover - compiled
    """:meth:`Readout.check` of a readout's arrays in one call: shapes for ``n`` joints, ``m``
    sensors, ``nb`` bodies; values (all but ``F_s``, ``T_s``) finite and within the bounds."""
    shapes = (R_base.shape == (3, 3) and x_base.shape[0] == 3 and F_s.shape == (m, 3) and T_s.shape == (m, 3)
              and sensor_pos.shape == (m, 3) and anchors.shape == (n, 3) and axes.shape == (n, 3)
              and body_com.shape == (nb, 3) and gravity.shape[0] == 3 and q.shape[0] == n and qd.shape[0] == n)
    L, U, F = length, unit, checks.FLOAT_MAX
    return (shapes and checks.within(R_base, -U, U) and checks.within(x_base, -L, L)
            and checks.within(sensor_pos, -L, L) and checks.within(anchors, -L, L)
            and checks.within(axes, -U, U) and checks.within(body_com, -L, L)
            and checks.within(gravity, -g, g) and gravity[0] ** 2 + gravity[1] ** 2 + gravity[2] ** 2 > 0.0
            and checks.within(q, -F, F) and checks.within(qd, -F, F))


@njit(boolean(_M2, float64[:, :, :], int64, float64, float64), cache=True)
def _soles_ok(sole_pos, sole_rotation, m, length, unit):  # pragma: no cover - compiled
    """The sole frames' part of :meth:`Readout.check`."""
    return (sole_pos.shape == (m, 3) and sole_rotation.shape == (m, 3, 3)
            and checks.within(sole_pos, -length, length) and checks.within(sole_rotation, -unit, unit))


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
                raise ValueError(f"robot {name!r}: sensor {sensor!r} is not a {kind.name.removeprefix('mjSENS_').lower()} "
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
        robot=name, model_sizes=_model_sizes(m),
    )


def sensor_wrenches_world(data: mujoco.MjData, idx: RobotIndex) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3) force and torque on the supported part at each sensor, **world** frame.

    ``idx`` needs only ``site``, ``force_adr`` and ``torque_adr`` (m,): site ids of ``data``'s
    model and the addresses of 3-entry sensors in its ``sensordata``, else ``ValueError``."""
    check_data(data)
    m = len(idx.site)
    for name, ids, end, width in (("site", idx.site, data.site_xmat.shape[0], 1),
                                  ("force_adr", idx.force_adr, data.sensordata.shape[0], 3),
                                  ("torque_adr", idx.torque_adr, data.sensordata.shape[0], 3)):
        ids = np.asarray(ids)
        if not (ids.shape == (m,) and ids.dtype.kind in "iu" and ((ids >= 0) & (ids + width <= end)).all()):
            raise ValueError(f"idx.{name} must be ({m},) integer ids with id + {width} <= {end} (data's model), "
                             f"got {ids!r}")
    F, T = np.empty((len(idx.site), 3)), np.empty((len(idx.site), 3))
    sensor_wrenches_kernel(data.site_xmat, data.sensordata, idx.site, idx.force_adr, idx.torque_adr, np.eye(3), F, T)
    return F, T


@njit(cache=True, error_model="numpy")
def sensor_wrenches_kernel(site_xmat, sensordata, site, force_adr, torque_adr, R_base, F, T):  # pragma: no cover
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
    ``model`` must be the model ``idx`` was built for and ``data`` one of its ``MjData``
    (:func:`check_data`).
    """
    check_data(data, model, idx)
    R_base = data.xmat[idx.base_body].reshape(3, 3).copy()
    m = len(idx.site)
    F_s, T_s = np.empty((m, 3)), np.empty((m, 3))
    sensor_wrenches_kernel(data.site_xmat, data.sensordata, idx.site, idx.force_adr, idx.torque_adr, R_base, F_s, T_s)
    sole_pos = sole_R = None
    if soles:
        sole_R = data.xmat[idx.sole_body].reshape(-1, 3, 3)
        sole_pos = data.xpos[idx.sole_body] + (sole_R @ idx.sole_center[:, :, None])[:, :, 0]
    return Readout(
        R_base=R_base, x_base=data.xpos[idx.base_body].copy(), F_s=F_s, T_s=T_s,
        sensor_pos=data.site_xpos[idx.site], sole_pos=sole_pos, sole_rotation=sole_R,
        anchors=data.xanchor[idx.joint_sel].copy(), axes=data.xaxis[idx.joint_sel].copy(),
        body_com=data.xipos.copy(), gravity=model.opt.gravity.copy(),
        q=data.qpos[idx.qpos_sel].copy(), qd=data.qvel[idx.dof_sel].copy(), robot=idx.robot,
    )


def make_static(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Put ``data`` in the static version of its state: qvel = 0, forward dynamics for the
    contact forces at this posture, then qacc = 0 and the sensors recomputed from those forces.

    Afterwards the F/T sensors read the static wrenches that balance the contact forces MuJoCo
    solved for, and :func:`static_joint_torque` is the torque that holds this state with them.
    """
    check_data(data, model)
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
    check_data(data, model, idx)
    return _static_generalized_force(model, data)[idx.dof_ids]


def base_residual(model: mujoco.MjModel, data: mujoco.MjData, idx: RobotIndex) -> np.ndarray:
    """(6,) unbalanced generalized force on the free base, N and N·m (0 when truly static)."""
    check_data(data, model, idx)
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
    their ``xfrc_applied``; torques zero). Used for hung loads and pushes.

    ``bodies``: distinct body ids in ``[0, nbody)``; ``forces``: finite, within
    :data:`~propgc_env.checks.FORCE`; else ``ValueError`` naming the argument."""
    nbody = data.xfrc_applied.shape[0]
    ids = np.asarray(bodies)
    if not (ids.ndim == 1 and (ids.dtype.kind in "iu" or ids.size == 0) and ((ids >= 0) & (ids < nbody)).all()
            and len(np.unique(ids)) == len(ids)):
        raise ValueError(f"bodies must be distinct integer body ids in [0, {nbody}), got {bodies!r}")
    forces = checks.array(forces, (len(ids), 3), "forces", checks.FORCE)
    ids = ids.astype(np.intp)
    data.xfrc_applied[ids, :3] = forces
    data.xfrc_applied[ids, 3:] = 0.0


def floor_contact_points(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """(k, 2) horizontal positions (world, m) of the active contacts between the robot and a
    world-body geom (the floor): the corners of the support polygon
    (:func:`propgc_env.capture.support_polygon`). Needs ``mj_forward`` (or a step) on ``data``."""
    con = data.contact[:data.ncon]
    on_floor = (model.geom_bodyid[con.geom1] == 0) | (model.geom_bodyid[con.geom2] == 0)
    return np.array(con.pos[on_floor, :2], dtype=float).reshape(-1, 2)
