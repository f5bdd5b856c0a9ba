"""The plant the stability analysis linearises: a robot with the env's actuator law, standing.

The analysed closed loop is the one :class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv`
runs with a zero action: every physics step MuJoCo applies ``tau = ctrl - K q - D qd`` (affine
actuators, the impedance integrated by MuJoCo) with ``ctrl = K q_nom + tau_gc``, and ``tau_gc``
is recomputed by the backbone every ``substeps`` physics steps from the sensors (sample and
hold). This module builds that plant at given gains and joint friction and brings it to rest.

Units: K in N·m/rad, D in N·m·s/rad, friction loss in N·m, time in s.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from .. import checks
from ..controller import Backbone
from ..standing import stand
from ..gains import configure_actuators
from ..robots.base import Robot
from ..sim import INTEGRATORS


@dataclass
class Plant:
    """A private copy of a robot's model with the env's actuator law, at one set of gains.

    Attributes:
        robot: the robot, its model a private copy (actuators rewritten, friction set).
        kp, kd: (n,) joint stiffness and damping, actuator order.
        friction: (n,) MuJoCo ``frictionloss`` on the actuated joints, N·m.
        q_des: (n,) the set point (the nominal posture), rad.
    """

    robot: Robot
    kp: np.ndarray
    kd: np.ndarray
    friction: np.ndarray
    q_des: np.ndarray

    @property
    def model(self) -> mujoco.MjModel:
        return self.robot.model

    @property
    def base_body(self) -> int:
        """Body id of the free base."""
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, self.robot.config.base_body)


def make_plant(robot: Robot, kp: np.ndarray, kd: np.ndarray, friction: float | None = None,
               timestep: float | None = None, integrator: int | None = None) -> Plant:
    """The robot's model copied, its motors turned into the env's affine actuators at (kp, kd),
    and ``friction`` N·m of joint friction loss on every actuated joint (None: the model's own,
    as the env runs it); ``timestep`` (s) and ``integrator`` (``mjtIntegrator``) written into
    the copy where not None, as the env's keywords of those names do."""
    model = copy.deepcopy(robot.model)
    if timestep is not None:
        model.opt.timestep = checks.positive("timestep", timestep)
    if integrator is not None:
        if int(integrator) not in {int(v) for v in INTEGRATORS.values()}:
            raise ValueError(f"integrator must be one of {list(INTEGRATORS)} (as mjtIntegrator), got {integrator!r}")
        model.opt.integrator = int(integrator)
    r = Robot(robot.config, model)
    n = len(r.joints)
    kp, kd = np.broadcast_to(np.asarray(kp, float), (n,)).copy(), np.broadcast_to(np.asarray(kd, float), (n,)).copy()
    bb = Backbone(r, "direct")
    if friction is not None:
        model.dof_frictionloss[bb.idx.dof_ids] = checks.non_negative("friction", friction)
    configure_actuators(model, bb.idx, kp, kd, r.torque_limit)
    return Plant(r, kp, kd, model.dof_frictionloss[bb.idx.dof_ids].copy(), r.q_nominal.copy())


def hold(plant: Plant, data: mujoco.MjData, backbone: Backbone, seconds: float, substeps: int,
         external=None) -> None:
    """Run the loop for ``seconds``: every ``substeps`` physics steps the backbone updates
    ``tau_gc`` (after the step that produced the readings), held in ``ctrl`` in between.
    ``external(step, data)``, if given, sets ``xfrc_applied`` before each physics step."""
    m = plant.model
    kpq = plant.kp * plant.q_des
    steps = int(round(seconds / m.opt.timestep))
    for i in range(steps):
        if i % substeps == 0:
            data.ctrl[:] = kpq + backbone.update(data)
        if external is not None:
            external(i, data)
        mujoco.mj_step(m, data)


def equilibrium(plant: Plant, robot: Robot, estimator: str = "direct", seconds: float = 4.0,
                weight: float = 1.0) -> mujoco.MjData:
    """The plant at rest: the robot settled under stiff PD
    (:func:`standing.stand` on ``robot``, the plant's source, 3 s), then ``seconds`` of the
    plant's own gains with ``estimator`` updated every physics step and extra joint damping
    (which changes the path, not the static equilibrium), then 0.5 s without it. The direct, proportional and optimisation
    estimators are exact in a static state, so they share this equilibrium; an inexact one
    (model_only, a blend with it: ``weight``) settles to its own, hence ``estimator``.

    Returns the ``MjData`` after the last step with ``mj_forward`` applied (sensors current)
    and ``ctrl`` holding ``K q_des + tau_gc`` of that state.
    """
    base = stand(robot, 3.0)                      # on the robot's own model: plain motors
    data = mujoco.MjData(plant.model)
    data.qpos[:], data.qvel[:] = base.qpos, base.qvel
    mujoco.mj_forward(plant.model, data)
    bb = Backbone(plant.robot, estimator, blend_weight=weight)
    bb.reset(np.random.default_rng(0), data)
    # A static equilibrium does not depend on damping: settle it with extra joint damping
    # (integrated implicitly by MuJoCo), so that a lightly damped or marginal loop reaches it
    # too, then let it sit a moment with the plant's own damping.
    m = plant.model
    dofs = bb.idx.dof_ids
    own = m.dof_damping[dofs].copy()
    m.dof_damping[dofs] = own + 10.0 * plant.kd + 1.0
    try:
        hold(plant, data, bb, seconds, 1)
    finally:
        m.dof_damping[dofs] = own
    hold(plant, data, bb, 0.5, 1)
    mujoco.mj_forward(plant.model, data)
    data.ctrl[:] = plant.kp * plant.q_des + bb.update(data)
    return data

