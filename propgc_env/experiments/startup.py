"""Start-up (Sec. III-C): lowering the robot onto its feet, with and without the mass ramp.

The paper: while a scaffold still carries part of the robot, the proportional method (which
assumes the feet carry the whole model mass) gives too large a ``tau_gc``; HRP-4 was therefore
lowered with 40 % of the model mass in the estimate, then moved slowly to 100 %.

Protocol. The robot starts ``drop`` m above its standing height, joints at the posture, held by
a crane (:func:`crane`): an upward force ``s(t) (M g - c v_z)`` at the whole-body centre of mass
(applied to the base as a force plus the torque that moves it to the COM, so hanging does not
tip the robot), ``M`` the robot's mass, ``c = CRANE_DAMPING * M`` a vertical damper that makes the
descent gentle. The support fraction ``s`` is 1 until ``t_release``, then falls smoothly
(smoothstep) to 0 over ``release_s``. The feet touch while the crane still carries most of the
weight, and the load moves to the feet as ``s`` falls.

Runs, for each gain set (``stiff``: all joints stiff; ``hips``: hips at the paper's K = 100,
D = 5 as in its loading experiment, all else stiff):

* ``ramp``: proportional in the loop from the start, model mass scaled 40 % -> 100 % by
  :func:`propgc_env.estimation.startup_mass_scale` (smoothstep) over ``[t_ramp, t_ramp + ramp_s]``,
  ``t_ramp`` = when the crane has let go;
* ``no_ramp``: proportional in the loop with 100 % from the first touch;
* ``direct``: the direct estimator in the loop (reference);
* ``blend_no_ramp``: the stabilised ``proportional_blend`` with 100 % from the first touch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from .. import gains
from ..controller import Backbone
from ..estimation import startup_mass_scale
from ..robots.base import Robot
from . import common
from .hip_load import D_HIP, K_HIP

CRANE_DAMPING = 10.0
"""Vertical damping of the crane per kg of robot, N·s/m/kg (1/s): descent time constant 0.1 s."""

VARIANTS = {
    # name: (estimator in the loop, mass ramp)
    "ramp": ("proportional", True),
    "no_ramp": ("proportional", False),
    "direct": ("direct", False),
    "blend_no_ramp": ("proportional_blend", False),     # the stabilised backbone, no ramp
}
GAIN_SETS = ("stiff", "hips")


def crane(robot: Robot, t_release: float, release_s: float):
    """``external`` callback: the crane described in the module docstring. Returns (callback,
    support fraction function ``s(t)``)."""
    m = robot.model
    mass = float(m.body_subtreemass[0])
    g = float(-m.opt.gravity[2])
    base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.config.base_body)
    vz_dof = m.jnt_dofadr[m.body_jntadr[base]] + 2

    def support(t: float) -> float:
        u = min(max((t - t_release) / release_s, 0.0), 1.0)
        return 1.0 - u * u * (3.0 - 2.0 * u)

    def apply(t: float, data: mujoco.MjData) -> None:
        s = support(t)
        fz = s * (mass * g - CRANE_DAMPING * mass * data.qvel[vz_dof])
        lever = data.subtree_com[0] - data.xipos[base]
        data.xfrc_applied[base, :3] = (0.0, 0.0, fz)
        data.xfrc_applied[base, 3:] = np.cross(lever, (0.0, 0.0, fz))
    return apply, support


@dataclass
class StartupRun:
    """One start-up run.

    Attributes:
        gains, variant, in_loop: gain set, variant name, estimator in the loop.
        t: (k,) s. support: (k,) crane support fraction. mass_scale: (k,) model-mass scale.
        Fz: (k, 2) load on each foot (right, left; fault-free sensor z), N.
        asymmetry: (k,) :func:`common.load_asymmetry`. base_pos: (k, 3), m. tilt: (k,) rad.
        leg_dev_deg: (k,) largest |q - q_des| over the leg joints, deg.
        ankle_gap: (k,) largest |tau_gc (in loop) - tau_gc (other estimator)| over the ankle
            joints, N·m: how far the proportional estimate departs from the measured wrench.
        t_touch, t_both: first sample with a foot / both feet in contact, s.
        peak_leg_dev_deg: largest leg deviation after the first touch, deg.
        late_leg_dev_deg: largest leg deviation in the last ``late_s`` s, deg.
        peak_tilt_deg, late_tilt_deg: base tilt, deg (peak after touch; max in the late window).
        base_excursion_mm: largest horizontal base displacement from the start, mm.
        late_rocking: :func:`common.rocking` in the last ``late_s`` s.
            The late numbers are NaN when the robot fell before that window.
        fell_at: s (NaN if it stood).
    """

    gains: str
    variant: str
    in_loop: str
    t: np.ndarray = field(repr=False)
    support: np.ndarray = field(repr=False)
    mass_scale: np.ndarray = field(repr=False)
    Fz: np.ndarray = field(repr=False)
    asymmetry: np.ndarray = field(repr=False)
    base_pos: np.ndarray = field(repr=False)
    tilt: np.ndarray = field(repr=False)
    leg_dev_deg: np.ndarray = field(repr=False)
    ankle_gap: np.ndarray = field(repr=False)
    t_touch: float
    t_both: float
    peak_leg_dev_deg: float
    late_leg_dev_deg: float
    peak_tilt_deg: float
    late_tilt_deg: float
    base_excursion_mm: float
    late_rocking: dict[str, float]
    fell_at: float


@dataclass
class Startup:
    """All start-up runs, keyed ``(gains, variant)``, and the protocol's times (s)."""

    robot: str
    drop: float
    t_release: float
    release_s: float
    t_ramp: float
    ramp_s: float
    duration: float
    late_s: float
    runs: dict[tuple[str, str], StartupRun]


def run(robot: Robot, drop: float = 0.03, t_release: float = 0.5, release_s: float = 3.0,
        ramp_s: float = 2.0, duration: float = 15.0, late_s: float = 3.0,
        gain_sets: tuple[str, ...] = GAIN_SETS, variants: tuple[str, ...] = tuple(VARIANTS),
        progress: bool = False) -> Startup:
    """Run the start-up experiment for every gain set and variant.

    Args:
        robot: the robot. drop: initial height of the soles above the floor, m.
        t_release, release_s: the crane lets go over ``[t_release, t_release + release_s]``, s.
        ramp_s: duration of the 40 % -> 100 % mass ramp, starting when the crane has let go, s.
        duration: run length, s. late_s: final window for the "late" numbers, s.
        gain_sets: among :data:`GAIN_SETS`. variants: among :data:`VARIANTS`.
        progress: tqdm bars.
    """
    t_ramp = t_release + release_s
    legs = robot.joint_mask("legs")
    ankles = np.array(["ANKLE" in j for j in robot.joints])
    if not ankles.any():
        raise ValueError(f"robot {robot.config.name!r}: no joint named *ANKLE*, which the start-up "
                         "experiment compares the estimators on")
    out = {}
    for gain_set in gain_sets:
        if gain_set == "stiff":
            kp, kd = gains.stiff(robot)
        elif gain_set == "hips":
            kp, kd = gains.with_impedance(robot, gains.named_joints(robot, tuple(robot.config.hips)), K_HIP, D_HIP)
        else:
            raise ValueError(f"unknown gain set {gain_set!r}; choose from {GAIN_SETS}")
        for variant in variants:
            est, ramped = VARIANTS[variant]
            m = robot.model
            data = mujoco.MjData(m)
            data.qpos[:] = robot.initial_qpos(robot.config.base_height + drop)
            mujoco.mj_forward(m, data)
            loop = Backbone(robot, est)
            loop.reset(np.random.default_rng(0), data)
            apply, support = crane(robot, t_release, release_s)
            scale = (lambda t: startup_mass_scale(t, t_ramp, t_ramp + ramp_s)) if ramped else None
            other = "direct" if est == "proportional" else "proportional"
            tr = common.run(robot, data, loop, duration, kp, kd, side=(other,), external=apply,
                            mass_scale=scale, progress=f"start-up {gain_set}/{variant}" if progress else None)
            out[(gain_set, variant)] = _summarise(tr, robot, gain_set, variant, est, other, support, legs,
                                                  ankles, late_s)
    return Startup(robot=robot.config.name, drop=drop, t_release=t_release, release_s=release_s,
                   t_ramp=t_ramp, ramp_s=ramp_s, duration=duration, late_s=late_s, runs=out)


def _first(t: np.ndarray, mask: np.ndarray) -> float:
    return float(t[np.argmax(mask)]) if mask.any() else float("nan")


def _summarise(tr, robot, gains, variant, est, other, support, legs, ankles, late_s) -> StartupRun:
    dev = np.rad2deg(np.abs(tr.q[:, legs] - robot.q_nominal[legs]).max(axis=1))
    gap = np.abs(tr.tau_gc[:, ankles] - tr.side[other][:, ankles]).max(axis=1)
    t_touch = _first(tr.t, tr.in_contact.any(axis=1))
    after = tr.t >= (t_touch if np.isfinite(t_touch) else np.inf)
    t_fall = common.fall_time(tr)
    late = common.still_window(tr.t, tr.t[-1] - late_s, np.inf, 0.0, t_fall)
    tilt = np.rad2deg(tr.base_tilt)
    return StartupRun(
        gains=gains, variant=variant, in_loop=est, t=tr.t, support=np.array([support(t) for t in tr.t]),
        mass_scale=tr.mass_scale, Fz=tr.F_true[:, :, 2], asymmetry=common.load_asymmetry(tr),
        base_pos=tr.base_pos, tilt=tr.base_tilt, leg_dev_deg=dev, ankle_gap=gap,
        t_touch=t_touch, t_both=_first(tr.t, tr.in_contact.all(axis=1)),
        peak_leg_dev_deg=float(dev[after].max()) if after.any() else float("nan"),
        late_leg_dev_deg=float(dev[late].max()) if late.any() else float("nan"),
        peak_tilt_deg=float(tilt[after].max()) if after.any() else float("nan"),
        late_tilt_deg=float(tilt[late].max()) if late.any() else float("nan"),
        base_excursion_mm=float(1e3 * np.linalg.norm(tr.base_pos[:, :2] - tr.base_pos[0, :2], axis=1).max()),
        late_rocking=common.rocking(tr, late), fell_at=t_fall)
