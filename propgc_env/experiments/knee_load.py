"""Fig. 3 of the paper: a load on an impedance-controlled robot, knees compliant (Sec. III-B).

Protocol. From a settled stance, both knees switch to impedance (``K``, ``D`` below), every
other joint stays under the robot's stiff position gains, and a mass is hung at ``t_load``
(a step: the paper's "load applied at t = 4 s"). Two runs: the proportional estimator in the
loop (the direct one computed side by side from the same readings), then the direct estimator
in the loop (the proportional one side by side).

The paper's claim, Sec. III-B / II-E: with proportional compensation the knee yields to the
load (``tau_imp`` takes it) while ``tau_gc^p`` moves only with the posture, and
``tau_gc^s = tau_gc^p + tau_imp`` (the direct estimate sees gravity and the load together);
with direct compensation the knee does not yield. In a static state the identity is exact
(both sides are the torque the joint applies); :attr:`KneeRun.residual_rms` measures it.

Gains (the paper gives none for this experiment): ``K = 200 N·m/rad``, ``D = 10 N·m·s/rad``,
twice the paper's hip impedance (K = 100, D = 5, Sec. III-C) since a half-sitting knee carries
about twice the hip's gravity torque, with the same D/K = 0.05 s.

Load (the paper does not say where): by default 5 kg hung in equal halves at the elbow bodies,
where Sec. III-C hangs its weights; ``load_at="pelvis"`` hangs it at the base body instead.
Signs: a knee flexes with q > 0 (both robots); a load ahead of the knees (elbows, arms reaching
forward) extends them (q decreases), a load on the pelvis (behind the bent knees) flexes them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import gains
from ..controller import Backbone
from ..disturbances import LoadSchedule, LoadStep
from ..robots.base import Robot
from . import common

K_KNEE = 200.0
"""Knee impedance stiffness, N·m/rad (our choice, see the module docstring)."""
D_KNEE = 10.0
"""Knee impedance damping, N·m·s/rad."""


@dataclass
class KneeRun:
    """One run of the knee-load experiment.

    Attributes:
        in_loop: the estimator in the loop ("proportional" or "direct").
        t: (k,) s. q: (k, 2) knee angles (right, left), rad. q_des: (2,) their set points, rad.
        tau_imp, tau_p, tau_s: (k, 2) impedance torque and the proportional / direct ``tau_gc``
            of the knees, N·m (one of the two is in the loop, the other side by side).
        deflection_deg: (2,) mean knee deflection ``q - q_des`` over the last ``steady_s`` s, deg.
        peak_deflection_deg: (2,) largest |q - q_des| after the load, deg.
        residual_rms: RMS over both knees of ``tau_s - (tau_p + tau_imp)`` after the load, N·m.
        residual_rms_steady: the same over the last ``steady_s`` s.
        load_torque: (2,) change of ``tau_s`` (= the joint's torque) from before the load to the
            steady part, N·m. prop_change: (2,) the same for ``tau_p``.
        tilt_change_deg: base tilt, steady part minus the second before the load, deg (the
            whole robot leaning on the soft contacts moves ``tau_p`` even when no joint moves).
        rocking: :func:`common.rocking` over the steady part; fell: base past 30°.
    """

    in_loop: str
    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    q_des: np.ndarray
    tau_imp: np.ndarray = field(repr=False)
    tau_p: np.ndarray = field(repr=False)
    tau_s: np.ndarray = field(repr=False)
    deflection_deg: np.ndarray
    peak_deflection_deg: np.ndarray
    residual_rms: float
    residual_rms_steady: float
    load_torque: np.ndarray
    prop_change: np.ndarray
    tilt_change_deg: float
    rocking: dict[str, float]
    fell: bool


@dataclass
class KneeLoad:
    """Both runs (``runs["proportional"]``, ``runs["direct"]``) and the set-up."""

    robot: str
    K: float
    D: float
    mass: float
    load_at: str
    load_bodies: tuple[str, ...]
    t_load: float
    steady_s: float
    runs: dict[str, KneeRun]


def load_bodies(robot: Robot, load_at: str) -> tuple[str, ...]:
    """Body names for ``load_at``: "elbows" (the config's load bodies) or "pelvis" (base)."""
    if load_at == "elbows":
        return tuple(robot.config.load_bodies)
    if load_at == "pelvis":
        return (robot.config.base_body,)
    raise ValueError(f"load_at must be 'elbows' or 'pelvis', got {load_at!r}")


def run(robot: Robot, K: float = K_KNEE, D: float = D_KNEE, mass: float = 5.0, load_at: str = "elbows",
        t_load: float = 4.0, duration: float = 12.0, steady_s: float = 4.0,
        in_loop: tuple[str, ...] = ("proportional", "direct"), progress: bool = False) -> KneeLoad:
    """Run the knee-load experiment once per estimator in ``in_loop``.

    Args:
        robot: the robot. K, D: knee impedance, N·m/rad and N·m·s/rad.
        mass: hung mass, kg. load_at: "elbows" or "pelvis". t_load: when it is hung, s.
        duration: run length, s. steady_s: the final window used for the steady numbers, s.
        in_loop: estimators to put in the loop, one run each.
        progress: tqdm bars.
    """
    if not (t_load >= 1.0 and steady_s > 0.0 and t_load + steady_s <= duration):
        raise ValueError(f"need t_load >= 1 s (the second before the load is the reference), steady_s > 0 "
                         f"and t_load + steady_s <= duration, got t_load={t_load}, steady_s={steady_s}, "
                         f"duration={duration}")
    for est in in_loop:
        if est not in ("proportional", "direct"):
            raise ValueError(f"in_loop: the knee-load experiment compares 'proportional' and 'direct', got {est!r}")
    names = load_bodies(robot, load_at)
    bodies = common.body_ids(robot, names)
    schedule = LoadSchedule((LoadStep(t_load, mass),), tuple(int(b) for b in bodies))
    kp, kd = gains.with_impedance(robot, gains.named_joints(robot, tuple(robot.config.knees)), K, D)
    runs = {}
    for est in in_loop:
        data = common.settled(robot)
        loop = Backbone(robot, est)
        loop.reset(np.random.default_rng(0), data)
        other = "direct" if est == "proportional" else "proportional"
        tr = common.run(robot, data, loop, duration, kp, kd, side=(other,),
                        external=common.hang(schedule, bodies, 0.0, robot.model.opt.gravity),
                        progress=f"knee-load {est}" if progress else None)
        runs[est] = _summarise(robot, tr, est, other, t_load, steady_s)
    return KneeLoad(robot=robot.config.name, K=K, D=D, mass=mass, load_at=load_at, load_bodies=names,
                    t_load=t_load, steady_s=steady_s, runs=runs)


def _summarise(robot: Robot, tr: common.Trace, est: str, other: str, t_load: float,
               steady_s: float) -> KneeRun:
    cols = [tr.col(j) for j in robot.config.knees]
    q_des = robot.q_nominal[cols]
    gc = {est: tr.tau_gc[:, cols], other: tr.side[other][:, cols]}
    tau_p, tau_s = gc["proportional"], gc["direct"]
    tau_imp = tr.tau_imp[:, cols]
    q = tr.q[:, cols]
    after = tr.t >= t_load
    steady = tr.t >= tr.t[-1] - steady_s
    before = (tr.t >= t_load - 1.0) & (tr.t < t_load)
    res = tau_s - (tau_p + tau_imp)
    dq = np.rad2deg(q - q_des)
    return KneeRun(
        in_loop=est, t=tr.t, q=q, q_des=q_des, tau_imp=tau_imp, tau_p=tau_p, tau_s=tau_s,
        deflection_deg=dq[steady].mean(axis=0), peak_deflection_deg=np.abs(dq[after]).max(axis=0),
        residual_rms=float(np.sqrt((res[after] ** 2).mean())),
        residual_rms_steady=float(np.sqrt((res[steady] ** 2).mean())),
        load_torque=tau_s[steady].mean(axis=0) - tau_s[before].mean(axis=0),
        prop_change=tau_p[steady].mean(axis=0) - tau_p[before].mean(axis=0),
        tilt_change_deg=float(np.rad2deg(tr.base_tilt[steady].mean() - tr.base_tilt[before].mean())),
        rocking=common.rocking(tr, steady), fell=common.fallen(tr))
