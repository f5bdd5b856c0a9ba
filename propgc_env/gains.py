"""Joint gains, and the MuJoCo actuators that apply them: one home for the env, the paper's
experiments and :func:`propgc_env.standing.settle`.

Every gain array is per controlled joint in actuator order (``Robot.joints``): ``kp`` in
N·m/rad, ``kd`` in N·m·s/rad, for the impedance law ``tau_imp = -kp (q - q_d) - kd (qd - qd_d)``
(Eq. 1) in MuJoCo's positive joint direction.

* :func:`stiff`: the robot's stiff position gains (its YAML / parameter table).
* :func:`with_impedance`: stiff, with a given impedance ``(K, D)`` on some joints (the paper's
  Fig. 3 / Fig. 4 protocols; :func:`named_joints` turns joint names into the mask).
* :func:`compliant`: the env's rule for the gains of its compliant joints, from the robot's
  own dynamics (:class:`DynamicGains`, the default) or as ratios of the stiff gains
  (:class:`ImpedanceRatios`, ``HumanoidBalance-v0``).
* :func:`configure_actuators`: a model's motors turned into affine actuators that evaluate the
  impedance at every physics step.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from . import checks
from .robots.base import Robot
from .robots.dynamics import joint_scales
from .sim import RobotIndex, integrator_name


def stiff(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kd): copies of the robot's stiff position gains."""
    return robot.kp.copy(), robot.kd.copy()


def named_joints(robot: Robot, joints: tuple[str, ...]) -> np.ndarray:
    """(n,) bool: the named joints; ValueError naming the robot if one is not a controlled joint."""
    mask = np.array([j in joints for j in robot.joints])
    if mask.sum() != len(set(joints)):
        raise ValueError(f"robot {robot.config.name!r}: unknown joints among {joints}")
    return mask


def with_impedance(robot: Robot, mask: np.ndarray, K: float, D: float) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kd): the robot's stiff gains, with stiffness ``K`` (N·m/rad) and damping ``D``
    (N·m·s/rad) on the joints of ``mask`` ((n,) bool)."""
    mask = _mask(robot, mask)
    return np.where(mask, K, robot.kp), np.where(mask, D, robot.kd)


@dataclass(frozen=True)
class ImpedanceRatios:
    """Compliant gains as multiples of the stiff ones (``HumanoidBalance-v0``'s rule).

    Attributes:
        kp_ratio: compliant kp / stiff kp (>= 0). kd_ratio: compliant kd / stiff kd (>= 0).
    """

    kp_ratio: float = 0.1
    kd_ratio: float = 3.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp_ratio", checks.non_negative("kp_ratio", self.kp_ratio))
        object.__setattr__(self, "kd_ratio", checks.non_negative("kd_ratio", self.kd_ratio))

    def gains(self, robot: Robot, mask: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        return self.kp_ratio * robot.kp, self.kd_ratio * robot.kd


STIFFNESS_RATIO = 12.0
"""Default compliant K / gravity moment m g l (:mod:`propgc_env.robots.dynamics`): the
smallest ratio of the grid 3, 4, 6, 8, 12 at which direct compensation at 1 kHz is stable on
both hrp4_class and jvrc1 at D/K = 0.05 s (``propgc analyse stability``; at 4, the paper's
hip ratio, it has a growing mode on both). hrp4_class: hips 180-350 N·m/rad, knees 930,
ankles 1530 (its stiff gains: 3000)."""

DAMPING_TIME = 0.05
"""Default compliant D / K, s: the paper's hip ratio (D = 5 N·m·s/rad for K = 100 N·m/rad)."""

DAMPING_LIMIT = 0.5
"""Largest ``D dt / M_ii`` (explicit damping stays well inside its stability bound of 2)."""


@dataclass(frozen=True)
class DynamicGains:
    """Compliant gains from the robot's own dynamics (:func:`robots.dynamics.joint_scales`).

    On each compliant joint ``K = stiffness_ratio * m g l`` (the gravity moment of what the
    joint holds: the scale of its gravity stiffness) and
    ``D = min(damping_time * K, damping_limit * M_ii / dt)`` (``M_ii``: the joint's tree
    inertia with armature; ``dt``: the step the gains are designed at, so that explicit integration of the
    damping stays stable on a light joint).

    Attributes:
        stiffness_ratio: K / (m g l), > 0. damping_time: D / K, s, >= 0.
        damping_limit: the largest ``D dt / M_ii``, in (0, 2).
    """

    stiffness_ratio: float = STIFFNESS_RATIO
    damping_time: float = DAMPING_TIME
    damping_limit: float = DAMPING_LIMIT

    def __post_init__(self) -> None:
        object.__setattr__(self, "stiffness_ratio", checks.positive("stiffness_ratio", self.stiffness_ratio))
        object.__setattr__(self, "damping_time", checks.non_negative("damping_time", self.damping_time))
        limit = checks.positive("damping_limit", self.damping_limit)
        if limit >= 2.0:
            raise ValueError(f"damping_limit must be < 2 (explicit damping diverges beyond), got {limit}")
        object.__setattr__(self, "damping_limit", limit)

    def gains(self, robot: Robot, mask: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        s = joint_scales(robot)
        K = self.stiffness_ratio * s.gravity_moment
        D = np.minimum(self.damping_time * K, self.damping_limit * s.tree_inertia / checks.positive("dt", dt))
        return K, D


def compliant(robot: Robot, mask: np.ndarray, params: DynamicGains | ImpedanceRatios,
              dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kd) of the env: ``params``' rule on the compliant joints (``mask``, (n,) bool), the
    stiff gains elsewhere. ``dt``: the step the gains are designed at (the damping cap of
    :class:`DynamicGains`), s; default the robot model's own. The env passes the robot model's
    own step whatever its physics ``timestep``, so that a change of step does not change the
    controller; :func:`integration_warning` then says where the step cannot integrate it.

    This is the one place the compliant-gain rule lives; the env's manual (Gains) describes it.
    """
    mask = _mask(robot, mask)
    K, D = params.gains(robot, mask, float(robot.model.opt.timestep) if dt is None else dt)
    return np.where(mask, K, robot.kp), np.where(mask, D, robot.kd)


EXPLICIT_DAMPING_BOUND = {int(mujoco.mjtIntegrator.mjINT_EULER): 2.0, int(mujoco.mjtIntegrator.mjINT_RK4): 2.785}
"""Integrator -> the ``kd dt / M_ii`` at which it diverges on a joint whose damping it integrates
explicitly (the affine actuators' velocity term: explicit under Euler and RK4; ``implicitfast``
and ``implicit`` integrate it implicitly, with no such bound). Euler: ``|1 - x| < 1``; RK4: the
real stability limit of its polynomial, 2.785."""


STIFFNESS_STEP_LIMIT = 1.0
"""Largest ``sqrt(kp / M_ii) * dt`` a step is trusted with. Position-dependent actuator forces are
explicit in every MuJoCo integrator (semi-implicit Euler on the stiffness: it diverges at 2, and
its frequency error is 5 % at 1, 32 % at 1.9). Measured (``benchmarks/physics_step.py steps``,
``docs/physics.md``): the Booster T1's ankles reach 1.5 at 4 ms and 1.9 at 5 ms, where its
default-suite posture error doubles against both 1 ms and a converged 0.25 ms run and the
proportional loop at 5 ms has a growing mode at the 100 Hz Nyquist rate of its backbone; at
2.5 ms (0.94) it passes against the converged run. hrp4_class and jvrc1 stay <= 0.96 at 5 ms."""


def integration_warning(robot: Robot, kp: np.ndarray, kd: np.ndarray, timestep: float,
                        integrator: int) -> str | None:
    """A warning naming the joint where ``integrator`` at ``timestep`` (s) cannot be trusted with
    the gains ``kp``, ``kd`` ((n,), N·m/rad and N·m·s/rad, actuator order); None where it can.
    ``M_ii``: the joint's tree inertia with armature at the reference posture (with nothing but
    its own subtree to move).

    * Damping: ``kd dt / M_ii`` at or above :data:`EXPLICIT_DAMPING_BOUND` under Euler or RK4
      (implicitfast and implicit integrate it implicitly). Measured: at 5 ms Euler the ankles
      of hrp4_class and jvrc1 reach 2.5; standing they are still stable (a foot on the ground
      makes the ankle move far more than its subtree), but jvrc1's hard suite departs (posture
      +54 %, falls 43 -> 63 %) once feet lift.
    * Stiffness: ``sqrt(kp / M_ii) dt`` at or above :data:`STIFFNESS_STEP_LIMIT`, any integrator.
    """
    dt = checks.positive("timestep", timestep)
    M = joint_scales(robot).tree_inertia
    where = f"robot {robot.config.name!r}: the {integrator_name(integrator)} integrator at a {dt * 1e3:g} ms step"
    bound = EXPLICIT_DAMPING_BOUND.get(int(integrator))
    if bound is not None:
        ratio = np.asarray(kd, float) * dt / M
        k = int(np.argmax(ratio))
        if ratio[k] >= bound:
            return (f"{where} integrates joint {robot.joints[k]!r}'s damping explicitly at kd dt / M_ii = "
                    f"{ratio[k]:.2f} >= {bound:g} (stable while its foot is on the ground, past the bound "
                    "for a foot in the air): integrator='implicitfast' or a smaller timestep has no such limit")
    omega_dt = np.sqrt(np.asarray(kp, float) / M) * dt
    k = int(np.argmax(omega_dt))
    if omega_dt[k] >= STIFFNESS_STEP_LIMIT:
        return (f"{where} resolves joint {robot.joints[k]!r}'s stiffness at sqrt(kp / M_ii) dt = {omega_dt[k]:.2f} "
                f">= {STIFFNESS_STEP_LIMIT:g} (explicit in every integrator; semi-implicit Euler diverges at 2): "
                f"use a timestep <= {1e3 * dt * STIFFNESS_STEP_LIMIT / omega_dt[k]:.2g} ms")
    return None


def configure_actuators(model: mujoco.MjModel, idx: RobotIndex, kp: np.ndarray, kd: np.ndarray,
                        torque_limit: np.ndarray) -> None:
    """Turn the robot's motors in ``model`` (modified in place) into affine actuators.

    Joint torque = ``clip(ctrl - kp q - kd qd, ±torque_limit)`` (N·m; ``q`` rad, ``qd`` rad/s;
    an infinite limit leaves the actuator unclipped). With ``ctrl = kp q_d + tau_gc`` that is the
    impedance law about ``q_d`` plus the held compensation (Eq. 3), evaluated by MuJoCo at every
    physics step: with the Euler integrator explicitly, exactly as computing it in Python per
    step; ``implicitfast`` and ``implicit`` integrate the ``kd`` term implicitly.

    Args:
        model: the model to change (a private copy: the robot's own model stays a motor model).
        idx: the robot's index into ``model`` (``actuator_ids``, ``gear``).
        kp, kd: (n,) gains in actuator order. torque_limit: (n,) |tau| limit, N·m (> 0 or inf).
    """
    n = len(idx.actuator_ids)
    for name, v in (("kp", kp), ("kd", kd), ("torque_limit", torque_limit)):
        if np.shape(v) != (n,):
            raise ValueError(f"{name} must have shape ({n},), got {np.shape(v)}")
    if not (np.isfinite(kp).all() and np.isfinite(kd).all()):
        raise ValueError("kp and kd must be finite")
    if not (np.asarray(torque_limit) > 0).all():
        raise ValueError("torque_limit must be > 0 (inf: unlimited)")
    gear = idx.gear
    a = idx.actuator_ids
    model.actuator_dyntype[a] = int(mujoco.mjtDyn.mjDYN_NONE)
    model.actuator_gaintype[a] = int(mujoco.mjtGain.mjGAIN_FIXED)
    model.actuator_biastype[a] = int(mujoco.mjtBias.mjBIAS_AFFINE)
    model.actuator_gainprm[a] = 0.0
    model.actuator_biasprm[a] = 0.0
    model.actuator_gainprm[a, 0] = 1.0 / gear                # force = ctrl / gear + bias
    model.actuator_biasprm[a, 1] = -kp / gear ** 2            # actuator length = gear q
    model.actuator_biasprm[a, 2] = -kd / gear ** 2            # actuator velocity = gear qd
    model.actuator_ctrllimited[a] = 0
    finite = np.isfinite(torque_limit)
    model.actuator_forcelimited[a] = finite.astype(np.uint8)
    bound = np.where(finite, torque_limit, 0.0) / np.abs(gear)
    model.actuator_forcerange[a, 0] = -bound
    model.actuator_forcerange[a, 1] = bound


def _mask(robot: Robot, mask: np.ndarray) -> np.ndarray:
    mask = np.asarray(mask)
    if mask.dtype != bool or mask.shape != (len(robot.joints),):
        raise ValueError(f"mask must be a ({len(robot.joints)},) bool array over the robot's joints, "
                         f"got {mask.dtype} {mask.shape}")
    return mask
