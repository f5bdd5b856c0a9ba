"""The shared simulation loop of the paper's experiments, and what it records.

One physics step (1 ms on both robots) runs, in this order:

1. ``external(t, data)`` writes the external forces of this step (hung loads, a crane);
2. :func:`propgc_env.sim.read` reads the state; the in-loop :class:`~propgc_env.controller.Backbone`
   senses (applies its faults), estimates ``tau_gc`` and adds the joint impedance
   ``tau_imp = -K (q - q_des) - D qd`` (Eq. 1 with the sign of :mod:`propgc_env.impedance`);
3. ``tau_m = clip(tau_imp + tau_gc)`` (Eq. 3) goes to the motors and MuJoCo steps.

The in-loop estimator runs every physics step. Every ``sample_every`` steps (5: 200 Hz, the
paper's sampling) the loop also records the state and evaluates other estimators **side by side**
from the same faulted readings the loop used (``side``), or from the readings of separate
observer backbones with their own faults (``observers``, Table I); neither touches the loop.

Signs and units: joint angles rad, torques N·m in MuJoCo's positive joint direction (a bent knee
has q > 0 and holds gravity with a negative torque), forces N, world frame z up.
"""

from __future__ import annotations

import math

from dataclasses import dataclass, field
from typing import Callable, Mapping

import mujoco
import numpy as np
from tqdm import tqdm

from ..controller import Backbone, apply_torque
from ..envs.config import DIRECT_BAND_HOLD_DEG
from ..standing import settle
from ..disturbances import LoadSchedule
from ..robots.base import Robot
from ..sim import apply_body_forces, read

BANDED = "banded"
"""Observer column: the observer backbone's own estimator with its direct band
(:meth:`Backbone.apply_direct_band`; stateful, advanced once per sample, so the observer's
``rate_hz`` must be the sampling rate)."""

BAND_HOLD_TILT = math.radians(DIRECT_BAND_HOLD_DEG)
"""The default env's (v4) hold of the direct band, rad: the banded runs and columns are v4's backbone."""

SAMPLE_EVERY = 5
"""Physics steps per recorded sample: 5 x 1 ms = 200 Hz, the paper's sampling rate."""

SETTLE_SECONDS = 6.0
"""Stiff PD + direct compensation before an experiment starts, s. JVRC-1 rocks slowly: its base
residual is 0.2 N after 3 s, 8e-4 N after 5 s, 1e-5 N after 8 s (HRP-4-class: 2e-6 N after 3 s)."""


@dataclass
class Trace:
    """What one run recorded, at the sample times ``t`` (``k`` samples, ``n`` joints, ``m`` limbs).

    Attributes:
        t: (k,) time since the start of the run, s.
        q, qd: (k, n) joint angles (rad) and velocities (rad/s), actuator order.
        tau_m: (k, n) motor torque commanded after the limits, N·m.
        tau_act: (k, n) torque the joints actually received in the step (``qfrc_actuator``), N·m:
            the paper's "joint torque readout".
        tau_imp: (k, n) impedance part of the command, N·m.
        tau_gc: (k, n) in-loop gravity compensation, N·m.
        side: estimator name -> (k, n) ``tau_gc`` computed side by side from the loop's readings.
        observed: observer label -> estimator name -> (k, n) ``tau_gc`` from that observer's readings.
        F_s: (k, m, 3) the (faulted) sensor forces the loop used, base frame, N.
        F_true: (k, m, 3) the fault-free sensor forces, base frame, N.
        in_contact: (k, m) the loop's contact mask.
        base_pos: (k, 3) base origin, world, m. base_tilt: (k,) angle of the base z axis from
            the vertical, rad.
        mass_scale: (k,) the model-mass scale used by the loop's estimator.
        external: (k,) total external vertical force on the robot (loads < 0, a crane > 0), N.
        weight: the robot's weight (total mass x |g|), N.
        joints: joint names, actuator order.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau_m: np.ndarray
    tau_act: np.ndarray
    tau_imp: np.ndarray
    tau_gc: np.ndarray
    side: dict[str, np.ndarray]
    observed: dict[str, dict[str, np.ndarray]]
    F_s: np.ndarray
    F_true: np.ndarray
    in_contact: np.ndarray
    base_pos: np.ndarray
    base_tilt: np.ndarray
    mass_scale: np.ndarray
    external: np.ndarray
    weight: float
    joints: tuple[str, ...] = field(default=())

    def col(self, joint: str) -> int:
        """Column of ``joint`` in the (k, n) arrays."""
        return self.joints.index(joint)


def settled(robot: Robot, seconds: float = SETTLE_SECONDS) -> mujoco.MjData:
    """The robot standing still in its nominal posture: ``seconds`` of stiff PD with the direct
    estimator (stable through touch-down, unlike the proportional one without its start-up ramp)."""
    return settle(robot, seconds, estimator="direct")


def run(robot: Robot, data: mujoco.MjData, loop: Backbone, duration: float, kp: np.ndarray,
        kd: np.ndarray, q_des: np.ndarray | None = None, side: tuple[str, ...] = (),
        observers: Mapping[str, tuple[Backbone, tuple[str, ...]]] | None = None,
        external: Callable[[float, mujoco.MjData], None] | None = None,
        mass_scale: Callable[[float], float] | None = None, sample_every: int = SAMPLE_EVERY,
        progress: str | None = None) -> Trace:
    """Run the loop for ``duration`` s from ``data`` (modified in place) and record a :class:`Trace`.

    Args:
        robot: the robot. data: its state, e.g. from :func:`settled`.
        loop: the in-loop backbone (estimator and faults); the caller has reset it.
        duration: simulated time, s.
        kp, kd: (n,) joint gains, N·m/rad and N·m·s/rad (stiff or impedance per joint).
        q_des: (n,) set point, rad; default the nominal posture. qd_des is zero.
        side: estimators evaluated side by side from the loop's own (faulted) readings.
        observers: label -> (backbone, estimators): each observer senses the same state through
            its own faults and evaluates the estimators with the loop's contact mask
            (:data:`BANDED`: its own estimator with its direct band).
        external: called before every step with (t, data) to set ``data.xfrc_applied``.
        mass_scale: t -> model-mass scale for the loop's estimator (start-up ramp); default 1.
        sample_every: physics steps per sample.
        progress: tqdm description; None hides the bar.
    """
    m = robot.model
    idx = loop.idx
    n, nl = len(robot.joints), len(idx.site)
    q_des = robot.q_nominal.copy() if q_des is None else np.asarray(q_des, dtype=float)
    qd_des = np.zeros(n)
    observers = dict(observers or {})
    if not (isinstance(sample_every, int) and sample_every >= 1):
        raise ValueError(f"sample_every must be an integer >= 1, got {sample_every!r}")
    for lab, (obs, ests) in observers.items():
        if BANDED in ests and obs.direct_band_hz is None:
            raise ValueError(f"observer {lab!r} has no direct band for the {BANDED!r} column")
    steps = int(round(duration / m.opt.timestep))
    k = (steps + sample_every - 1) // sample_every
    if k < 2:
        raise ValueError(f"duration {duration} s gives {k} sample(s) every {sample_every} physics steps; "
                         "need at least 2")
    rec = {name: np.zeros((k, n)) for name in ("q", "qd", "tau_m", "tau_act", "tau_imp", "tau_gc")}
    side_rec = {e: np.zeros((k, n)) for e in side}
    obs_rec = {lab: {e: np.zeros((k, n)) for e in ests} for lab, (_, ests) in observers.items()}
    F_s, F_true = np.zeros((k, nl, 3)), np.zeros((k, nl, 3))
    contact = np.zeros((k, nl), dtype=bool)
    base_pos, tilt = np.zeros((k, 3)), np.zeros(k)
    scale, ext = np.ones(k), np.zeros(k)
    t_rec = np.zeros(k)
    for i in tqdm(range(steps), desc=progress, disable=progress is None, leave=False, mininterval=0.5):
        t = i * m.opt.timestep
        if external is not None:
            external(t, data)
        if mass_scale is not None:
            loop.mass_scale = float(mass_scale(t))
        r = read(m, data, idx)
        tau, tau_imp, est = loop.step(r, q_des, qd_des, kp, kd)
        apply_torque(data, idx, tau)
        mujoco.mj_step(m, data)
        if i % sample_every:
            continue
        s = i // sample_every
        t_rec[s] = t
        rec["q"][s], rec["qd"][s] = r.q, r.qd
        rec["tau_m"][s], rec["tau_imp"][s], rec["tau_gc"][s] = tau, tau_imp, est.tau_gc
        rec["tau_act"][s] = data.qfrc_actuator[idx.dof_ids]
        for e in side:
            side_rec[e][s] = loop.estimate(r, est.F_s, est.T_s, estimator=e, in_contact=est.in_contact).tau_gc
        for lab, (obs, ests) in observers.items():
            Fo, To = obs.sense(r)
            for e in ests:
                if e == BANDED:
                    got = obs.apply_direct_band(r, obs.estimate(r, Fo, To, in_contact=est.in_contact))
                else:
                    got = obs.estimate(r, Fo, To, estimator=e, in_contact=est.in_contact)
                obs_rec[lab][e][s] = got.tau_gc
        F_s[s], F_true[s], contact[s] = est.F_s, r.F_s, est.in_contact
        base_pos[s] = r.x_base
        tilt[s] = np.arccos(np.clip(r.R_base[2, 2], -1.0, 1.0))
        scale[s] = loop.mass_scale
        ext[s] = data.xfrc_applied[:, 2].sum()
    mujoco.mj_forward(m, data)
    return Trace(t=t_rec, side=side_rec, observed=obs_rec, F_s=F_s, F_true=F_true, in_contact=contact,
                 base_pos=base_pos, base_tilt=tilt, mass_scale=scale, external=ext,
                 weight=float(m.body_subtreemass[0] * np.linalg.norm(m.opt.gravity)),
                 joints=tuple(robot.joints), **rec)


def body_ids(robot: Robot, names: tuple[str, ...]) -> np.ndarray:
    """Body ids of ``names`` in the robot's model (ValueError naming a missing one)."""
    ids = []
    for name in names:
        b = mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 0:
            raise ValueError(f"robot {robot.config.name!r} has no body {name!r}")
        ids.append(b)
    return np.array(ids)


def still_window(t: np.ndarray, t0: float, t1: float, skip: float, t_fall: float = float("nan")) -> np.ndarray:
    """(k,) bool: samples in ``[t0 + skip, t1)`` (a phase without its transient), and before
    ``t_fall`` when the robot fell (NaN: it did not)."""
    w = (t >= t0 + skip) & (t < t1)
    return w & (t < t_fall) if np.isfinite(t_fall) else w


def ramped_mass(schedule: LoadSchedule, t: float, ramp: float) -> float:
    """Hung mass at ``t`` (kg) when every step of ``schedule`` is applied linearly over ``ramp``
    s from its ``t_start`` (weights placed by hand rather than dropped on); ``ramp = 0`` is the
    schedule's own piecewise-constant mass."""
    if ramp <= 0.0:
        return schedule.mass_at(t)
    mass = 0.0
    for step in schedule.steps:
        if t < step.t_start:
            break
        u = min((t - step.t_start) / ramp, 1.0)
        mass = mass + (step.mass - mass) * u
    return mass


def hang(schedule: LoadSchedule, bodies: np.ndarray, ramp: float, gravity: np.ndarray):
    """``external`` callback for :func:`run`: the schedule's mass (ramped, :func:`ramped_mass`)
    hung in equal parts at the COMs of ``bodies``, weight ``mass * gravity`` (world, N)."""
    def apply(t: float, data: mujoco.MjData) -> None:
        w = ramped_mass(schedule, t, ramp) / len(bodies) * np.asarray(gravity, dtype=float)
        apply_body_forces(data, bodies, np.tile(w, (len(bodies), 1)))
    return apply


FALL_TILT = np.deg2rad(30.0)
"""A run has fallen once the base z axis leans more than this from the vertical, rad."""


def fallen(trace: Trace) -> bool:
    """Whether the base tilted past :data:`FALL_TILT` at any sample."""
    return bool((trace.base_tilt > FALL_TILT).any())


def fall_time(trace: Trace) -> float:
    """First sample time with the base past :data:`FALL_TILT`, s (NaN if it never fell)."""
    over = np.flatnonzero(trace.base_tilt > FALL_TILT)
    return float(trace.t[over[0]]) if over.size else float("nan")


def load_asymmetry(trace: Trace) -> np.ndarray:
    """(k,) foot-load asymmetry ``(Fz_R - Fz_L) / (Fz_R + Fz_L)`` from the fault-free sensor
    forces (base-frame z, the load each foot carries): 0 balanced, +-1 all on one foot (a foot
    in the air reads its own small negative weight, so slightly beyond +-1). NaN while no foot
    is in contact (the loop's contact rule) or the feet carry less than 5 % of the weight (in
    the air, or fallen over)."""
    fz = trace.F_true[:, :, 2]
    total = fz[:, 0] + fz[:, 1]
    ok = trace.in_contact.any(axis=1) & (total > 0.05 * trace.weight)
    return np.where(ok, (fz[:, 0] - fz[:, 1]) / np.where(ok, total, 1.0), np.nan)


def rocking(trace: Trace, window: np.ndarray) -> dict[str, float]:
    """Foot-to-foot rocking over the samples in ``window``: the peak-to-peak of
    :func:`load_asymmetry` (0 still, 2 = the load swings fully from one foot to the other) and
    the fraction of samples with a foot out of contact (the loop's contact rule)."""
    asym = load_asymmetry(trace)[window]
    if not np.isfinite(asym).any():
        return {"asymmetry_ptp": float("nan"), "single_support_fraction": float("nan")}
    return {"asymmetry_ptp": float(np.nanmax(asym) - np.nanmin(asym)),
            "single_support_fraction": float((~trace.in_contact[window].all(axis=1)).mean())}


ROCKING_PTP = 0.5
"""Asymmetry peak-to-peak above which a run is called rocking (the load swings by more than a
quarter of the weight each way); a still stance reads < 1e-3."""
