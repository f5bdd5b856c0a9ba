"""Fig. 4 of the paper: loads hung at the elbows, hips compliant (Sec. III-C).

Protocol. From a settled stance both hip pitch joints switch to impedance (K = 100 N·m/rad,
D = 5 N·m·s/rad, the paper's), every other joint stays under stiff position control, and loads
hang in equal halves at the elbow bodies on the paper's schedule
(:func:`propgc_env.disturbances.paper_hip_load_schedule`: NL 0 kg, L0 the 1.3 kg bar, then
the bar plus 2.5 / 5.0 / 7.5 / 10.0 kg, then all removed; ``hold`` s each). A weight placed by
hand takes a moment, so by default each change is applied linearly over ``ramp`` = 1 s;
``ramp = 0`` gives the instantaneous steps of the schedule (a sensitivity run).

Runs (``RUNS``):

* ``proportional``: proportional in the loop, clean sensors (the paper's compliant case);
* ``direct``: direct in the loop, clean sensors (the paper: no significant hip motion);
* ``proportional_step``: as ``proportional`` with instantaneous load changes;
* ``noise``: proportional in the loop with the paper's sensor noise on both feet, the direct
  estimate computed side by side from the same noisy readings: the variance comparison of the
  still phases (the paper: 33-85 % less with proportional);
* ``proportional_blend``: the stabilised backbone in the loop, clean sensors (do the hips
  still yield?);
* ``banded``: the same with the robot's direct band and its hold (HumanoidBalance-v4's backbone): a load is
  compensated as direct does while it changes, and felt once it is held.

Per phase the "still" window is its last ``still_s`` s. Deflection is ``q - q_des`` of the hip
pitch joints, deg (negative: the hip flexes, the trunk leans forward under the load).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import gains
from ..controller import Backbone
from ..disturbances import paper_hip_load_schedule
from ..faults import paper_case
from ..robots.base import Robot
from . import common

K_HIP = 100.0
"""Hip impedance stiffness, N·m/rad (paper Sec. III-C; printed as N/m there)."""
D_HIP = 5.0
"""Hip impedance damping, N·m·s/rad (paper: 5 Ns/m)."""

RUNS = {
    # name: (estimator in the loop, sensor fault case, load ramp factor: 1 = ramped, 0 = steps)
    # (the "banded" run adds the direct band, BANDED_RUNS)
    "proportional": ("proportional", "baseline", 1.0),
    "direct": ("direct", "baseline", 1.0),
    "proportional_step": ("proportional", "baseline", 0.0),
    "noise": ("proportional", "noise", 1.0),
    "proportional_blend": ("proportional_blend", "baseline", 1.0),     # the stabilised backbone
    "banded": ("proportional_blend", "baseline", 1.0),                 # v4's: with the direct band and its hold
}

BANDED_RUNS = ("banded",)
"""Runs whose loop has the robot's direct band (``RobotConfig.direct_band_hz``) with the default
env's hold (:data:`common.BAND_HOLD_TILT`): v4's backbone."""

PHASES = ("NL", "L0", "L1", "L2", "L3", "L4", "removed")


@dataclass
class HipRun:
    """One run.

    Attributes:
        name, in_loop, faults: run name, loop estimator, fault case.
        t: (k,) s; q: (k, 2) hip pitch angles (right, left), rad; q_des: (2,) set points.
        tau_imp, tau_gc: (k, 2) hip impedance and in-loop compensation torques, N·m.
        tau_side: (k, 2) the other estimator's hip ``tau_gc`` from the same readings, N·m.
        side: name of that estimator.
        mass: (k,) hung mass, kg.
        deflection_deg: (phases, 2) mean hip deflection in each still window, deg. Every
            per-phase number is NaN for the phases whose still window starts after a fall.
        var_in_loop, var_side: (phases,) variance of the right hip's in-loop / side-by-side
            ``tau_gc`` in each still window, N²·m².
        rocking: (phases,) asymmetry peak-to-peak in each still window (:func:`common.rocking`).
        fell_at: time the base passed 30°, s (NaN: stood throughout).
    """

    name: str
    in_loop: str
    faults: str
    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    q_des: np.ndarray
    tau_imp: np.ndarray = field(repr=False)
    tau_gc: np.ndarray = field(repr=False)
    tau_side: np.ndarray = field(repr=False)
    side: str
    mass: np.ndarray = field(repr=False)
    deflection_deg: np.ndarray
    var_in_loop: np.ndarray
    var_side: np.ndarray
    rocking: np.ndarray
    fell_at: float


@dataclass
class HipLoad:
    """All runs and the set-up: phase masses (kg) and still windows."""

    robot: str
    K: float
    D: float
    hold: float
    ramp: float
    still_s: float
    phase_mass: tuple[float, ...]
    runs: dict[str, HipRun]


def run(robot: Robot, hold: float = 10.0, ramp: float = 1.0, still_s: float = 5.0, seed: int = 0,
        runs: tuple[str, ...] = tuple(RUNS), progress: bool = False) -> HipLoad:
    """Run the hip-load experiment.

    Args:
        robot: the robot. hold: duration of each load phase, s (7 phases).
        ramp: seconds over which each load change is applied in the ramped runs.
        still_s: the still window at the end of each phase, s (< hold).
        seed: noise seed of the ``noise`` run.
        runs: which of :data:`RUNS` to run.
        progress: tqdm bars.
    """
    if not 0.0 < still_s < hold:
        raise ValueError(f"need 0 < still_s < hold, got {still_s}, {hold}")
    bodies = common.body_ids(robot, tuple(robot.config.load_bodies))
    schedule = paper_hip_load_schedule(tuple(int(b) for b in bodies), hold=hold)
    kp, kd = gains.with_impedance(robot, gains.named_joints(robot, tuple(robot.config.hips)), K_HIP, D_HIP)
    cols = [robot.joints.index(j) for j in robot.config.hips[:2]]
    out = {}
    for name in runs:
        est, case, ramp_on = RUNS[name]
        data = common.settled(robot)
        loop = Backbone(robot, est, faults=paper_case(case),
                        direct_band_hz=robot.config.direct_band_hz if name in BANDED_RUNS else None,
                        band_hold_tilt=common.BAND_HOLD_TILT if name in BANDED_RUNS else None,
                        rate_hz=1.0 / robot.model.opt.timestep)          # the loop ticks every physics step
        loop.reset(np.random.default_rng(seed), data)
        other = "direct" if est == "proportional" else "proportional"
        tr = common.run(robot, data, loop, 7 * hold, kp, kd, side=(other,),
                        external=common.hang(schedule, bodies, ramp * ramp_on, robot.model.opt.gravity),
                        progress=f"hip-load {name}" if progress else None)
        t_fall = common.fall_time(tr)
        windows = [common.still_window(tr.t, i * hold, (i + 1) * hold, hold - still_s, t_fall) for i in range(7)]
        q = tr.q[:, cols]
        q_des = robot.q_nominal[cols]
        gc, side = tr.tau_gc[:, cols], tr.side[other][:, cols]
        out[name] = HipRun(
            name=name, in_loop=est, faults=case, t=tr.t, q=q, q_des=q_des, tau_imp=tr.tau_imp[:, cols],
            tau_gc=gc, tau_side=side, side=other,
            mass=np.array([common.ramped_mass(schedule, t, ramp * ramp_on) for t in tr.t]),
            deflection_deg=np.array([np.rad2deg(q[w] - q_des).mean(axis=0) if w.sum() > 1 else [np.nan] * 2
                                     for w in windows]),
            var_in_loop=np.array([gc[w, 0].var(ddof=1) if w.sum() > 1 else np.nan for w in windows]),
            var_side=np.array([side[w, 0].var(ddof=1) if w.sum() > 1 else np.nan for w in windows]),
            rocking=np.array([common.rocking(tr, w)["asymmetry_ptp"] for w in windows]),
            fell_at=t_fall)
    return HipLoad(robot=robot.config.name, K=K_HIP, D=D_HIP, hold=hold, ramp=ramp, still_s=still_s,
                   phase_mass=tuple(schedule.mass_at(i * hold + 1e-9) for i in range(7)), runs=out)


def variance_reduction(run: HipRun) -> np.ndarray:
    """(phases,) ``1 - var(tau_gc^p) / var(tau_gc^s)`` of the right hip in the still windows of
    a run with proportional in the loop and direct side by side (the ``noise`` run)."""
    if run.in_loop != "proportional":
        raise ValueError("variance_reduction needs a run with proportional in the loop")
    return 1.0 - run.var_in_loop / run.var_side
