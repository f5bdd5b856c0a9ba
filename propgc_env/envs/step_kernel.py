"""``HumanoidBalance``'s env step compiled: one call steps a world (or many) with no Python between
its backbone ticks and physics steps.

A world's arrays are one :class:`StepArrays`, a named tuple of views of its env's, backbone's
and ``MjData``'s buffers (built by the env at each reset, after the checks of its parts:
:meth:`~propgc_env.controller.Backbone.kernel_args`, :func:`propgc_env.sim.step_handles`). The
kernels write through those views, so the env's Python state (``info``, rendering, the next
reset) sees every step as if the env had run it itself.

One env step (:func:`env_step`), in the order :meth:`HumanoidBalanceEnv.step` documents:

1. the command (the action into the set points, ``ctrl = kp q_des + tau_gc``);
2. ``ticks`` times: a backbone tick (all but the first: the previous step's last tick
   holds), then ``substeps`` physics steps, the loads and pushes changing at their steps;
3. the divergence check (MuJoCo's bad-state warnings), the step's last tick, whose state is
   the observation's;
4. the true contacts and sole centres, the reward terms, the termination, the observation and
   ``info``'s torques and posture error.

The random numbers are drawn inside the call, from the same ``numpy.random.Generator`` objects
in the same order as the uncompiled path (each tick's fault numbers from the backbone's
generator, :func:`propgc_env.faults.draw_kernel`; the observation noise from the episode's):
numba runs numpy's algorithms on the generators' own bit generators, so a compiled step is the
same numbers as the Python one (tested to the bit), and no Python runs per world and step.

``clock`` and ``out`` hold a world's counters and scalar results (indices below).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.typed import List

from ..controller import TickArrays, TickSettings, update_kernel
from .observation import OBS_CLIP, observation
from .reward import reward_terms, sole_centres, true_contact

STEP_I, EVENT_I, STEPS, DIVERGED, DIVERGENCE_SEEN = range(5)
"""``clock`` (int64): physics steps since reset, loads/pushes events passed, env steps since
reset, 1 once the episode diverged, MuJoCo's bad-state warning count at reset."""
CLOCK_SIZE = 5

REWARD, HEIGHT, TILT, TERMINATED, TRUNCATED, POSTURE_ERROR, SUPPORTED = range(7)
"""``out`` (float64): the step's reward, the base height (m) and torso-free base tilt (rad), the
termination and truncation (0 / 1), the RMS set-point error of the action joints (rad) and the
last tick's supported mass (kg, NaN after a diverged tick)."""
OUT_SIZE = 7

OK, TICK_FAILED = 0, 1
""":func:`env_step`'s status: done; a tick's estimate was not finite while the state was
(the env raises the backbone's ``ValueError``; the world stopped mid-step)."""

_NEVER = 2 ** 62


class StepArrays(NamedTuple):
    """One world's arrays and constants for the compiled step (views; see the module docstring).

    Shapes: ``n`` joints, ``n_a`` action joints, ``m`` sensors, ``T`` ticks per step, ``E``
    load/push events (table rows ``E + 1``: row ``e`` holds what acts after ``e`` events), ``k``
    disturbed bodies. Frames and units are those of the env's buffers they view.
    """

    mj: np.ndarray              # (2,) uint64, mjModel* and mjData* (sim.step_handles)
    clock: np.ndarray           # (CLOCK_SIZE,) int64
    out: np.ndarray             # (OUT_SIZE,) float64
    ticks: int                  # backbone ticks per env step
    substeps: int               # physics steps per tick
    max_steps: int              # env steps before truncation
    # the command
    act_idx: np.ndarray         # (n_a,) action joints among the n
    q_nom: np.ndarray           # (n,) rad
    kp: np.ndarray              # (n,) N·m/rad
    kd: np.ndarray              # (n,) N·m s/rad
    action: np.ndarray          # (n_a,) clipped action; prev_action the last step's
    prev_action: np.ndarray
    filtered: np.ndarray        # (n_a,) the action filter's output (the action without a filter)
    q_des: np.ndarray           # (n,) rad
    kpq: np.ndarray             # (n,) kp q_des, N·m
    ctrl: np.ndarray            # MjData.ctrl
    action_scale: float         # rad per unit action
    alpha: float                # the action filter's coefficient (1: none)
    # the backbone's tick (Backbone.kernel_args; its generator is beside these arrays: Worlds)
    bb_head: TickSettings       # Backbone.kernel_args
    bb_args: TickArrays
    tau_gc: np.ndarray          # (n,) N·m, the backbone's buffer
    # divergence
    warnings: np.ndarray        # MjData.warning.number, int32
    divergence_ids: np.ndarray  # the bad qpos / qvel / qacc warnings
    # loads and pushes
    event_steps: np.ndarray     # (E,) int64, physics-step indices where they change
    event_force: np.ndarray     # (E + 1, k, 3) N, world
    event_load: np.ndarray      # (E + 1, 4) kg hung (info, privileged)
    event_push: np.ndarray      # (E + 1, 3) N, world, the total push
    dist_bodies: np.ndarray     # (k,) body ids
    xfrc_applied: np.ndarray    # MjData.xfrc_applied
    load_now: np.ndarray        # (4,) kg
    push_now: np.ndarray        # (3,) N
    # MjData's state and kinematics
    qpos: np.ndarray
    qvel: np.ndarray
    xmat: np.ndarray
    xpos: np.ndarray
    subtree_com: np.ndarray
    actuator_force: np.ndarray
    sensordata: np.ndarray
    gravity: np.ndarray         # model.opt.gravity, m/s²
    # feet and reward (envs.reward)
    F_raw: np.ndarray           # (m, 3) the backbone's unfaulted readings, base frame, N
    base: int                   # base body id
    weight: float               # controller model's M g, N
    contact: np.ndarray         # (m,) bool, true contact now / at the last step
    contact_prev: np.ndarray
    sole: np.ndarray            # (m, 3) sole centres now / at the last step, world, m
    sole_prev: np.ndarray
    sole_body: np.ndarray       # (m,)
    sole_center: np.ndarray     # (m, 3) in the sole body's frame, m
    qpos_act: np.ndarray        # (n_a,) qpos addresses of the action joints
    q_nom_act: np.ndarray       # (n_a,) rad
    torso: int                  # torso body id
    dt: float                   # env step, s
    torque_scale: np.ndarray    # (n,) gear / torque limit
    reward_weights: np.ndarray  # (len(REWARD_TERMS),)
    posture_sigma: float        # rad
    terms: np.ndarray           # (len(REWARD_TERMS),) the weighted terms
    # termination
    base_qadr: int              # the free joint's qpos address
    fall_height: float          # fall_height_ratio and the standing base height z0 (m): fall below ratio * z0
    base_z0: float
    fall_tilt: float            # rad
    # observation (envs.observation)
    qpos_ids: np.ndarray        # (n,)
    dof_ids: np.ndarray         # (n,)
    gyro_src: np.ndarray        # sensordata or qvel
    gyro_idx: np.ndarray        # (3,)
    acc_idx: np.ndarray         # (3,) or (0,)
    held_F: np.ndarray          # (m, 3) the backbone's faulted, held readings, base frame
    held_T: np.ndarray
    inv_limit: np.ndarray       # (n,) 1 / torque limit
    noise_std: np.ndarray       # (n_obs,) or (0,)
    noise: np.ndarray           # the step's standard normals
    obs: np.ndarray             # (n_obs,) float32
    filtered_at: int            # where the filtered action sits in obs (-1: no filter)
    obs_alpha: float            # the joint-angle and joint-velocity observation filter's coefficient (1: none)
    obs_state: np.ndarray       # (2n,) its state: the filtered joint_pos, then joint_vel entries (obs units)
    privileged: np.ndarray      # float32, (0,) without privileged observations
    load_at: int                # the privileged load_mass and push_force slices' starts
    push_at: int
    load_scale: float           # kg and N per unit
    push_scale: float
    # info
    tau_imp: np.ndarray         # (n,) N·m
    # set-point rate actions (set_point_rate)
    rate_step: float            # rad per unit action per env step (0: the action is the offset itself)
    integral_step: float        # posture_integral * dt: offset per rad of action-joint error and step (0: none)
    integral_command: bool      # the law's error is q - (q_nom + action_scale * filtered) (else q - q_nom)
    integral_start: int         # steps from each reset whose offsets take -action_scale * the filtered action first (0: none)
    offset: np.ndarray          # (n_a,) the integrated set-point offsets, rad
    set_point_at: int           # where offset / action_scale sits in obs (-1: not observed)
    gear: np.ndarray            # (n,) the motors' gears (tau = gear * actuator force)
    contact_state: np.ndarray   # (m,) bool, the backbone's contact rule and implausible flags
    implausible: np.ndarray
    info_tau_gc: np.ndarray     # (n,) N·m: info's copies of tau_gc, of the motor torque,
    info_tau_motor: np.ndarray
    info_in_contact: np.ndarray  # and of the two flags
    info_implausible: np.ndarray


World = tuple
"""A world of :class:`Worlds`: ``(StepArrays, the backbone's Generator, the observation noise's
Generator)``."""


class Worlds:
    """The worlds in the typed list :func:`env_step_worlds` steps (:attr:`list`), kept current by
    :meth:`bind`: per world a :class:`World`, its :class:`StepArrays` and its two
    ``numpy.random.Generator`` objects (the backbone's, for the fault chain's numbers, and the
    episode's observation noise's). The generators are not fields of :class:`StepArrays`: numba
    would then type the whole tuple in Python at every call from Python (milliseconds a reset)."""

    def __init__(self, worlds: list[World]):
        self.list = world_list(*worlds[0])
        for w in worlds[1:]:
            append_world(self.list, *w)
        self._bound = list(worlds)

    def bind(self, i: int, w: World) -> None:
        """World ``i`` is ``w`` from now on (the list is written only when one of its parts
        changed: a reset, or a backbone setting changed)."""
        old = self._bound[i]
        if w[0] is not old[0] or w[1] is not old[1] or w[2] is not old[2]:
            set_world(self.list, i, *w)
            self._bound[i] = w


@njit(cache=True)
def world_list(w, fault_rng, noise_rng):  # pragma: no cover - compiled
    """A typed list holding the world ``(w, fault_rng, noise_rng)`` (:class:`Worlds`; made in a
    cached kernel, so that numba compiles the list's operations for this item type once, not in
    every process)."""
    worlds = List()
    worlds.append((w, fault_rng, noise_rng))
    return worlds


@njit(cache=True)
def append_world(worlds, w, fault_rng, noise_rng):  # pragma: no cover - compiled
    """Append the world ``(w, fault_rng, noise_rng)`` to the typed list ``worlds`` (:func:`world_list`)."""
    worlds.append((w, fault_rng, noise_rng))


@njit(cache=True)
def set_world(worlds, i, w, fault_rng, noise_rng):  # pragma: no cover - compiled
    """``worlds[i] = (w, fault_rng, noise_rng)`` in the typed list ``worlds`` (:func:`world_list`)."""
    worlds[i] = (w, fault_rng, noise_rng)


@njit(cache=True, nogil=True)
def env_step_worlds(mj_step, worlds, actions, ids, status):  # pragma: no cover - compiled
    """:func:`env_step` of the worlds ``ids`` (int64) of the typed list ``worlds`` with their rows
    of ``actions`` ((N, n_a), finite: checked by the caller), their statuses into ``status`` (N,)."""
    for i in ids:
        w, fault_rng, noise_rng = worlds[i]
        status[i] = env_step(mj_step, w, fault_rng, noise_rng, actions[i])


@njit(cache=True, error_model="numpy", nogil=True)
def env_step(mj_step, w, fault_rng, noise_rng, a):  # pragma: no cover - compiled
    """One env step of the world ``w`` (:class:`StepArrays`) with the finite action ``a``, the
    fault chain's numbers drawn from ``fault_rng`` (the backbone's generator) and the observation
    noise from ``noise_rng``; returns
    :data:`OK` or :data:`TICK_FAILED`. The per-tick parts take ``w``'s arrays, not ``w``: numba
    counts a reference on each of its arrays where a function takes it (~1.5 us a call, measured)."""
    command(w, a)
    for k in range(w.ticks):
        if k and not tick(w.bb_head, w.bb_args, fault_rng, w.out, w.qpos, w.clock, w.kpq, w.tau_gc, w.ctrl):
            return TICK_FAILED
        physics_steps(mj_step, w.mj, w.substeps, w.clock, w.event_steps, w.dist_bodies, w.event_force,
                      w.event_load, w.event_push, w.xfrc_applied, w.load_now, w.push_now)
    count_step(w.clock, w.warnings, w.divergence_ids)
    if not tick(w.bb_head, w.bb_args, fault_rng, w.out, w.qpos, w.clock, w.kpq, w.tau_gc, w.ctrl):
        return TICK_FAILED
    for i in range(w.noise.shape[0]):            # the observation noise (the uncompiled step's _draw_noise)
        w.noise[i] = noise_rng.standard_normal()
    end_step(w)
    return OK


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def command(w, a):  # pragma: no cover - compiled
    """:func:`set_points` of the world ``w`` (:class:`StepArrays`) with the finite action ``a``."""
    set_points(a, w.prev_action, w.action, w.alpha, w.filtered, w.act_idx, w.rate_step, w.integral_step,
               w.integral_command, w.clock[STEPS] < w.integral_start, w.qpos, w.qpos_act, w.q_nom_act,
               w.offset, w.action_scale, w.q_des, w.q_nom, w.kp, w.kpq, w.ctrl, w.tau_gc)


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def set_points(a, prev_action, action, alpha, filtered, act_idx, rate_step, integral_step, integral_command,
               absorb, qpos, qpos_act, q_nom_act, offset, action_scale, q_des, q_nom, kp, kpq, ctrl,
               tau_gc):  # pragma: no cover - compiled
    """The step's set points and motor command from the finite action ``a`` (n_a,):
    ``action = clip(a, -1, 1)`` (the old one into ``prev_action``); with the action filter
    (``alpha < 1``) ``filtered += alpha (action - filtered)``, else ``filtered = action``; the
    action joints' ``q_des = q_nom + action_scale * filtered`` (rad); the integrated offsets
    ``offset = clip(offset + rate_step * filtered - integral_step * (q - q_nom), ±action_scale)``
    (``q``: the action joint's angle now, rad) move with ``set_point_rate`` (``rate_step > 0``:
    ``q_des = q_nom + offset``) or ``posture_integral`` (``integral_step > 0``; without a rate:
    ``q_des = q_nom + offset + action_scale * filtered``; with ``integral_command`` the law's error is
    taken from the commanded posture instead, ``q - (q_nom + action_scale * filtered)``, so that the
    offsets converge to the joints' yield and ``q`` to the command); with ``absorb`` (the first step of
    an episode under ``posture_integral_start="action"``, and those of its first
    ``posture_integral_start_s``) the offsets first take up the step's change of the filtered
    action, ``-action_scale * (filtered - filtered before)`` (from the reset's zero: at the first
    step ``-action_scale * filtered``), so that the law starts from the action (a bumpless start:
    the set points are the zero action's, ``q_nom`` plus the law's own integral, as long as no
    clipping binds); ``kpq = kp q_des`` and
    ``ctrl = kpq + tau_gc`` (N·m: the affine actuators' input, ``gains.configure_actuators``); the arrays
    of :class:`StepArrays`."""
    prev_action[:] = action
    for i in range(a.shape[0]):
        action[i] = min(max(a[i], -1.0), 1.0)
        before = filtered[i]
        if alpha < 1.0:
            filtered[i] += alpha * (action[i] - filtered[i])
        else:
            filtered[i] = action[i]
        j = act_idx[i]
        if absorb:                                     # the law takes up the action's change
            offset[i] = min(max(offset[i] - action_scale * (filtered[i] - before), -action_scale), action_scale)
        if rate_step > 0.0 or integral_step > 0.0:    # the integrated offsets move
            err = qpos[qpos_act[i]] - q_nom_act[i]
            if integral_command:
                err -= action_scale * filtered[i]
            step = rate_step * filtered[i] - integral_step * err
            offset[i] = min(max(offset[i] + step, -action_scale), action_scale)
        if rate_step > 0.0:                    # set_point_rate: the action moves the offset
            q_des[j] = q_nom[j] + offset[i]
        elif integral_step > 0.0:              # the law's offset, the action's on top
            q_des[j] = q_nom[j] + offset[i] + action_scale * filtered[i]
        else:
            q_des[j] = q_nom[j] + action_scale * filtered[i]
    for i in range(kp.shape[0]):
        kpq[i] = kp[i] * q_des[i]
        ctrl[i] = kpq[i] + tau_gc[i]


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def tick(head, args, rng, out, qpos, clock, kpq, tau_gc, ctrl):  # pragma: no cover - compiled
    """One backbone tick (:func:`controller.update_kernel` of ``head``, ``args``, ``rng``: the
    world's ``bb_head``, ``bb_args`` and backbone generator; it draws the tick's random numbers), its ``tau_gc`` held in
    ``ctrl = kpq + tau_gc`` (N·m), the supported mass into ``out`` and the backbone's
    ``args.supported``. A tick whose estimate is not finite keeps the last
    ``tau_gc``: on a diverged state (non-finite ``qpos``, or a divergence already seen in
    ``clock``) it marks the episode diverged; on a finite one it returns False (the env raises)."""
    M = update_kernel(head, args, rng)             # controller.TickSettings, TickArrays, Generator
    out[SUPPORTED] = M
    args.supported[0] = M
    if not math.isfinite(M):
        finite = True
        for v in qpos:
            finite = finite and math.isfinite(v)
        if finite and not clock[DIVERGED]:
            return False
        clock[DIVERGED] = 1
    for i in range(kpq.shape[0]):
        ctrl[i] = kpq[i] + tau_gc[i]
    return True


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def advance(mj_step, w, n):  # pragma: no cover - compiled
    """``n`` physics steps of the world ``w`` (:func:`physics_steps`)."""
    physics_steps(mj_step, w.mj, n, w.clock, w.event_steps, w.dist_bodies, w.event_force, w.event_load,
                  w.event_push, w.xfrc_applied, w.load_now, w.push_now)


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def physics_steps(mj_step, mj, n, clock, event_steps, dist_bodies, event_force, event_load, event_push,
                  xfrc_applied, load_now, push_now):  # pragma: no cover - compiled
    """``n`` physics steps of the world of ``mj`` (``mj_step``: :data:`propgc_env.sim.MJ_STEP`; the
    arrays of :class:`StepArrays`), the loads and pushes changing at their steps (:func:`apply_events`)."""
    while n > 0:
        if clock[EVENT_I] < event_steps.shape[0] and clock[STEP_I] >= event_steps[clock[EVENT_I]]:
            apply_events(clock, event_steps, dist_bodies, event_force, event_load, event_push, xfrc_applied,
                         load_now, push_now)
        nxt = event_steps[clock[EVENT_I]] if clock[EVENT_I] < event_steps.shape[0] else _NEVER
        s = min(n, nxt - clock[STEP_I])
        for _ in range(s):
            mj_step(mj[0], mj[1])
        clock[STEP_I] += s
        n -= s


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def apply_events(clock, event_steps, dist_bodies, event_force, event_load, event_push, xfrc_applied, load_now,
                 push_now):  # pragma: no cover - compiled
    """Pass the events at or before the current physics step and write what then acts: the
    disturbed bodies' ``xfrc_applied`` (force at the COM, world frame; torque zero), the hung
    loads and the total push (table row = events passed; the arrays of :class:`StepArrays`)."""
    while clock[EVENT_I] < event_steps.shape[0] and event_steps[clock[EVENT_I]] <= clock[STEP_I]:
        clock[EVENT_I] += 1
    if not dist_bodies.shape[0]:
        return
    row = clock[EVENT_I]
    load_now[:] = event_load[row]
    push_now[:] = event_push[row]
    for b in range(dist_bodies.shape[0]):
        for k in range(3):
            xfrc_applied[dist_bodies[b], k] = event_force[row, b, k]
            xfrc_applied[dist_bodies[b], 3 + k] = 0.0


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def divergence_count(warnings, divergence_ids):  # pragma: no cover - compiled
    """How many times MuJoCo warned of a non-finite or huge ``qpos``, ``qvel`` or ``qacc`` in
    this data's life (``warnings``: ``MjData.warning.number``)."""
    total = 0
    for i in divergence_ids:
        total += warnings[i]
    return total


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def after_physics(w):  # pragma: no cover - compiled
    """:func:`count_step` of the world ``w`` (:class:`StepArrays`)."""
    count_step(w.clock, w.warnings, w.divergence_ids)


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def count_step(clock, warnings, divergence_ids):  # pragma: no cover - compiled
    """Count the step in ``clock``; a new bad-state warning since reset marks the episode diverged
    (MuJoCo reset the data to the default pose and carried on)."""
    clock[STEPS] += 1
    if divergence_count(warnings, divergence_ids) > clock[DIVERGENCE_SEEN]:
        clock[DIVERGED] = 1


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def end_step(w):  # pragma: no cover - compiled
    """After the step's last tick: the true contacts and sole centres, the reward terms and
    their sum, the step's contacts and soles kept for the next, the termination and truncation,
    the observation and ``info``'s terms."""
    feet(w.F_raw, w.xmat, w.base, w.gravity, w.weight, w.contact, w.xpos, w.sole_body, w.sole_center, w.sole)
    reward_terms(w.qpos, w.qpos_act, w.q_nom_act, w.xmat, w.torso, w.subtree_com[0, :2], w.sole, w.sole_body,
                 w.contact, w.sole_prev, w.contact_prev, w.dt, w.actuator_force, w.torque_scale, w.action,
                 w.prev_action, w.reward_weights, w.posture_sigma, w.terms)
    reward = 0.0
    for v in w.terms:
        reward += v
    w.out[REWARD] = reward
    w.contact_prev[:] = w.contact
    w.sole_prev[:] = w.sole
    info_terms(w.qpos, w.qvel, w.base_qadr, w.q_des, w.kp, w.kd, w.qpos_ids, w.dof_ids, w.qpos_act, w.q_nom_act, w.out,
               w.tau_imp)
    write_info(w.tau_gc, w.actuator_force, w.gear, w.contact_state, w.implausible, w.info_tau_gc, w.info_tau_motor,
               w.info_in_contact, w.info_implausible)
    terminated = w.clock[DIVERGED] == 1 or w.out[HEIGHT] < w.fall_height * w.base_z0 or w.out[TILT] > w.fall_tilt
    w.out[TERMINATED] = 1.0 if terminated else 0.0
    w.out[TRUNCATED] = 1.0 if w.clock[STEPS] >= w.max_steps and not terminated else 0.0
    observe(w.filtered_at, w.filtered, w.obs, w.set_point_at, w.offset, w.action_scale, w.qpos, w.qvel, w.qpos_ids,
            w.dof_ids, w.q_nom, w.xmat, w.base, w.gravity, w.gyro_src, w.gyro_idx, w.sensordata, w.acc_idx,
            w.held_F, w.held_T, w.weight, w.tau_gc, w.inv_limit, w.action, w.noise_std, w.noise, w.privileged,
            w.load_at, w.load_now, w.load_scale, w.push_at, w.push_now, w.push_scale, w.obs_alpha, w.obs_state,
            False)


@njit(cache=True, error_model="numpy", nogil=True)
def begin_episode(w):  # pragma: no cover - compiled
    """What reset leaves after its backbone tick, in one call (the noise drawn): the loads and
    pushes at t = 0 (visible in the first info), the feet now and as the first step's previous
    ones, the observation and ``info``'s terms."""
    apply_events(w.clock, w.event_steps, w.dist_bodies, w.event_force, w.event_load, w.event_push, w.xfrc_applied,
                 w.load_now, w.push_now)
    feet(w.F_raw, w.xmat, w.base, w.gravity, w.weight, w.contact, w.xpos, w.sole_body, w.sole_center, w.sole)
    w.contact_prev[:] = w.contact
    w.sole_prev[:] = w.sole
    observe(w.filtered_at, w.filtered, w.obs, w.set_point_at, w.offset, w.action_scale, w.qpos, w.qvel, w.qpos_ids,
            w.dof_ids, w.q_nom, w.xmat, w.base, w.gravity, w.gyro_src, w.gyro_idx, w.sensordata, w.acc_idx,
            w.held_F, w.held_T, w.weight, w.tau_gc, w.inv_limit, w.action, w.noise_std, w.noise, w.privileged,
            w.load_at, w.load_now, w.load_scale, w.push_at, w.push_now, w.push_scale, w.obs_alpha, w.obs_state,
            True)
    info_terms(w.qpos, w.qvel, w.base_qadr, w.q_des, w.kp, w.kd, w.qpos_ids, w.dof_ids, w.qpos_act, w.q_nom_act, w.out,
               w.tau_imp)
    write_info(w.tau_gc, w.actuator_force, w.gear, w.contact_state, w.implausible, w.info_tau_gc, w.info_tau_motor,
               w.info_in_contact, w.info_implausible)


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def feet(F_raw, xmat, base, gravity, weight, contact, xpos, sole_body, sole_center, sole):  # pragma: no cover
    """The true contact state and the sole centres now (``contact``, ``sole``; the arrays of
    :class:`StepArrays`)."""
    true_contact(F_raw, xmat, base, gravity, weight, contact)
    sole_centres(xpos, xmat, sole_body, sole_center, sole)


@njit(cache=True, error_model="numpy", nogil=True)
def observe(filtered_at, filtered, obs, set_point_at, offset, action_scale, qpos, qvel, qpos_ids, dof_ids, q_nom,
            xmat, base, gravity, gyro_src, gyro_idx, sensordata, acc_idx, held_F, held_T, weight, tau_gc, inv_limit,
            action, noise_std, noise, privileged, load_at, load_now, load_scale, push_at, push_now,
            push_scale, obs_alpha, obs_state, start):  # pragma: no cover - compiled
    """The observation into ``obs`` (the step's noise drawn), and the privileged load and push
    now (the episode's constants are written at reset); the arrays of :class:`StepArrays`. With
    the observation filter (``obs_alpha < 1``) the joint_pos and joint_vel entries (noise
    included) pass the one-pole low-pass ``state += obs_alpha (x - state)``, its state taking the
    reset's observation as it is (``start``)."""
    if filtered_at >= 0:                        # written first: the kernel's last pass clips it
        for i in range(filtered.shape[0]):
            obs[filtered_at + i] = filtered[i]
    if set_point_at >= 0:
        for i in range(offset.shape[0]):
            obs[set_point_at + i] = offset[i] / action_scale
    observation(qpos, qvel, qpos_ids, dof_ids, q_nom, xmat, base, gravity, gyro_src,
                gyro_idx, sensordata, acc_idx, held_F, held_T, weight, tau_gc, inv_limit,
                action, noise_std, noise, obs)
    if obs_alpha < 1.0:                         # joint_pos, joint_vel: obs[:2n]
        for i in range(obs_state.shape[0]):
            if start:
                obs_state[i] = obs[i]
            else:
                obs_state[i] += obs_alpha * (obs[i] - obs_state[i])
            obs[i] = obs_state[i]
    if privileged.shape[0]:
        p = privileged
        for k in range(4):
            p[load_at + k] = load_now[k] / load_scale
        for k in range(3):
            p[push_at + k] = push_now[k] / push_scale
        for k in range(push_at + 3):
            p[k] = min(max(p[k], -OBS_CLIP), OBS_CLIP)


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def info_terms(qpos, qvel, base_qadr, q_des, kp, kd, qpos_ids, dof_ids, qpos_act, q_nom_act, out,
               tau_imp):  # pragma: no cover - compiled
    """``info``'s computed entries into ``out`` and ``tau_imp``: the base height and tilt
    (``acos R[2, 2]`` of the base quaternion), the impedance torque ``kp (q_des - q) - kd qd``
    (N·m, ``impedance_unchecked``'s operations) and the RMS set-point error of the action joints
    (numpy's summation, :func:`numpy_sum`); the arrays of :class:`StepArrays`."""
    q0 = base_qadr
    out[HEIGHT] = qpos[q0 + 2]
    qw, x, y, z = qpos[q0 + 3], qpos[q0 + 4], qpos[q0 + 5], qpos[q0 + 6]
    n2 = qw * qw + x * x + y * y + z * z
    cos_tilt = 1.0 - 2.0 * (x * x + y * y) / n2 if n2 > 0 else -1.0
    out[TILT] = math.acos(min(1.0, max(-1.0, cos_tilt)))
    for i in range(kp.shape[0]):
        e = (q_des[i] - qpos[qpos_ids[i]]) * kp[i]
        tau_imp[i] = e + kd[i] * (0.0 - qvel[dof_ids[i]])
    sq = np.empty(qpos_act.shape[0])
    for i in range(sq.shape[0]):
        err = qpos[qpos_act[i]] - q_nom_act[i]
        sq[i] = err * err
    out[POSTURE_ERROR] = math.sqrt(numpy_sum(sq) / sq.shape[0])


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def write_info(tau_gc, actuator_force, gear, contact_state, implausible, info_tau_gc, info_tau_motor,
               info_in_contact, info_implausible):  # pragma: no cover - compiled
    """``info``'s copies of the backbone's buffers (``tau_gc``, contact rule, implausible flags)
    and the motor torque ``gear * actuator_force`` (N·m), as they are now (the arrays of
    :class:`StepArrays`)."""
    info_tau_gc[:] = tau_gc
    for i in range(gear.shape[0]):
        info_tau_motor[i] = actuator_force[i] * gear[i]
    info_in_contact[:] = contact_state
    info_implausible[:] = implausible


@njit(cache=True, error_model="numpy", nogil=True)
def numpy_sum(a):  # pragma: no cover - compiled
    """``np.add.reduce`` of a 1-d float64 array ``a`` to the bit: numpy's pairwise summation
    (a plain loop below 8 elements; 8 accumulators over blocks of up to 128; halves, cut at a
    multiple of 8, above). Tested against numpy."""
    n = a.shape[0]
    if n < 8:
        res = 0.0 if n == 0 else a[0]
        for i in range(1, n):
            res += a[i]
        return res
    if n <= 128:
        r = a[:8].copy()
        i = 8
        while i < n - n % 8:
            for j in range(8):
                r[j] += a[i + j]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        while i < n:
            res += a[i]
            i += 1
        return res
    half = n // 2
    half -= half % 8
    return numpy_sum(a[:half]) + numpy_sum(a[half:])
