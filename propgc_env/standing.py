"""Standing a robot up: the settled stance every experiment, env and analysis starts from.

:func:`settle` runs stiff PD plus a compensation from the nominal posture; :func:`stand` picks
the first compensation of :data:`SETTLE_ESTIMATORS` whose result :func:`check_standing` accepts;
:func:`standing_state` is the env's per-process cache of a robot's settled state.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from .controller import Backbone, apply_torque
from .robots import load as load_robot
from .robots.base import Robot
from .sim import read


def settle(robot: Robot, seconds: float = 3.0, estimator: str = "direct",
           data: mujoco.MjData | None = None) -> mujoco.MjData:
    """Stand ``robot`` in its nominal posture under stiff PD (:func:`propgc_env.gains.stiff`)
    + ``estimator`` compensation.

    Starts from :meth:`Robot.initial_qpos` (soles just touching the floor) unless ``data`` is
    given. The direct estimator is the default because it is stable through the touch-down
    transient without a start-up phase; the proportional one needs either a settled start or
    the mass ramp of Sec. III-C (see ``propgc_env.experiments``).

    Returns:
        the ``MjData`` after ``seconds`` of simulation, with ``mj_forward`` applied.
    """
    from .gains import stiff
    m = robot.model
    if data is None:
        data = mujoco.MjData(m)
        data.qpos[:] = robot.initial_qpos()
        mujoco.mj_forward(m, data)
    bb = Backbone(robot, estimator)
    bb.reset(np.random.default_rng(0), data)
    qd_des = np.zeros(len(robot.joints))
    kp, kd = stiff(robot)
    for _ in range(int(round(seconds / m.opt.timestep))):
        tau, _, _ = bb.step(read(m, data, bb.idx), robot.q_nominal, qd_des, kp, kd)
        apply_torque(data, bb.idx, tau)
        mujoco.mj_step(m, data)
    mujoco.mj_forward(m, data)
    return data


SETTLE_ESTIMATORS = ("direct", "model_only")
"""Compensations :func:`stand` settles a robot with, in order of preference."""

STANDING_TILT = 0.1
"""Largest base tilt (rad) of a settled standing state."""

STANDING_SPEED = 0.05
"""Largest joint or base speed (rad/s, m/s) of a settled standing state."""


def check_standing(robot: Robot, data: mujoco.MjData) -> None:
    """ValueError naming the robot unless ``data`` stands: base tilt below
    :data:`STANDING_TILT`, the base at least 90 % of its nominal height, every speed below
    :data:`STANDING_SPEED`, both feet loaded (more than 10 % of the weight each)."""
    m = robot.model
    base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.config.base_body)
    tilt = float(np.arccos(np.clip(data.xmat[base].reshape(3, 3)[2, 2], -1.0, 1.0)))
    z, z0 = float(data.xpos[base][2]), float(robot.config.base_height)
    speed = float(np.abs(data.qvel).max())
    bb = Backbone(robot, "direct")
    F = read(m, data, bb.idx, soles=False).F_s
    loaded = F[:, 2] > 0.1 * bb.mm.total_mass * float(np.linalg.norm(m.opt.gravity))
    if tilt > STANDING_TILT or z < 0.9 * z0 or speed > STANDING_SPEED or not loaded.all():
        raise ValueError(f"robot {robot.config.name!r} does not stand: base tilt {tilt:.3f} rad, height {z:.3f} m "
                         f"of {z0:.3f}, max speed {speed:.3g}, feet loaded {loaded.tolist()}")


def stand(robot: Robot, seconds: float = 3.0) -> mujoco.MjData:
    """The robot settled standing: :func:`settle` with the first of :data:`SETTLE_ESTIMATORS`
    whose result passes :func:`check_standing`. Direct compensation is tried first (stable
    through the touch-down transient); on a robot whose light joints do not come to rest under
    it (direct feedback at 1 kHz acts like integral control), the model-only split. ValueError
    naming the robot when none stands it."""
    errors = []
    for estimator in SETTLE_ESTIMATORS:
        d = settle(robot, seconds, estimator=estimator)
        try:
            check_standing(robot, d)
            return d
        except ValueError as e:
            errors.append(f"{estimator}: {e}")
    raise ValueError(f"robot {robot.config.name!r} does not stand after settling {seconds:g} s under stiff PD "
                     f"with any of {', '.join(SETTLE_ESTIMATORS)} compensation ({'; '.join(errors)}): check its "
                     "posture, gains and base_height in the robot file")


SETTLE_SECONDS = 3.0
"""Simulated time the env's standing state is settled for (:func:`stand`), s."""


@dataclass(frozen=True)
class Standing:
    """A robot (nominal, shared, never modified) and its settled standing state."""

    robot: Robot
    qpos: np.ndarray
    qvel: np.ndarray
    tau: np.ndarray         # (n,) joint torques holding that state (the settle's last command), N·m


_STANDING: dict[str, Standing] = {}


def standing_state(robot: str) -> Standing:
    """The robot and its settled standing state, computed once per process and robot (cached).

    :func:`stand` (stiff PD with the first compensation that stands the robot) for
    ``SETTLE_SECONDS``; ValueError naming the robot when none does.
    """
    path = Path(str(robot))
    key = str(path.resolve()) if path.suffix in (".yaml", ".yml") else str(robot)
    if key not in _STANDING:
        r = load_robot(robot)
        d = stand(r, SETTLE_SECONDS)
        tau = d.actuator_force * r.model.actuator_gear[:, 0]
        _STANDING[key] = Standing(r, d.qpos.copy(), d.qvel.copy(), tau.copy())
    return _STANDING[key]
