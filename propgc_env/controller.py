"""The backbone: impedance + gravity compensation, one control tick at a time.

Data flows one way::

    MuJoCo state -> sim.read -> sensor faults -> hold-last-finite -> contact rule
                 -> estimator (base frame) -> compensation (world frame) -> impedance -> torque

:class:`Backbone` owns the per-episode state that flows through that chain (fault buffers, the
contact hysteresis, the last finite sensor reading). The math it calls is pure.

The compiled kernels (here and in the modules they come from) use numba's
``error_model="numpy"``: a division by zero gives inf or NaN instead of raising, and every
entry point either validates its inputs first (the public functions; a :class:`Readout` through
:meth:`Readout.check`, against the robot the backbone was built for) or checks that its result
is finite (:meth:`Backbone.update`, after checking that ``data`` is an ``MjData`` of its robot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np
from numba import njit

from . import checks, estimation
from .compensation import (MassModel, gravity_torque, gravity_torque_kernel, gravity_torque_work,
                           supported_mass_and_com, supported_mass_and_com_kernel)
from .contacts import DEFAULT_OVERLOAD, ContactDetector, contact_update_kernel, implausible_kernel, sensor_limits
from .estimation import MIN_RATIO_FLOOR, model_only_kernel, proportional_blend_kernel
from .faults import Fault, FaultChain, apply_faults_kernel, draw_kernel
from .filters import band_pass_step, band_pass_coefficients
from .frames import to_base, up_load
from .impedance import impedance_torque
from .optimisation import optimisation
from .robots.base import Robot
from .sim import Readout, RobotIndex, sensor_wrenches_kernel, check_data, index, read

ESTIMATORS = ("proportional", "proportional_blend", "direct", "model_only", "optimisation", "none")
"""Backbone estimator names: how the contact wrenches in ``tau_gc`` are obtained ("none": no
gravity compensation at all, impedance only; "proportional_blend": the stabilised backbone,
:func:`estimation.proportional_blend`)."""

COMPILED_ESTIMATORS = ("proportional", "proportional_blend", "direct", "none")
"""The estimators whose whole tick is one compiled call (:meth:`Backbone.update`,
:meth:`Backbone.kernel_args`): the RL backbones."""


NOT_FINITE = "the state is not finite (diverged simulation): no tau_gc"
"""The error of a tick whose estimate is not finite on a finite state (:meth:`Backbone.update`,
and the compiled env step's tick)."""


class TickSettings(NamedTuple):
    """The first arguments of :func:`update_kernel`: the settings of a tick (read by
    :meth:`Backbone.kernel_args`) and the contact and band-hold state it updates."""

    proportional: bool          # the proportional estimators (False: direct)
    weight: float               # the blend's proportional weight (1: plain proportional)
    mass_scale: float           # the model mass's scale (start-up ramp), >= 0
    min_ratio: float            # estimation.proportional's denominator floor
    force_limit: np.ndarray     # (m,) N, the sensors' range (inf: unknown)
    torque_limit: np.ndarray    # (m,) N·m
    max_force: float            # N, overload x weight: a larger reading is implausible
    state: np.ndarray           # (m,) bool, the contact rule's state
    implausible: np.ndarray     # (m,) bool, the limbs whose reading is replaced
    band: bool                  # the direct band on
    a_h: float                  # its high-pass and low-pass coefficients
    a_l: float
    hold_cos: float             # cos of the band-hold tilt (-2: never)
    band_hold: np.ndarray       # (m,) bool, the limbs whose band is held
    compensate: bool            # False for "none": the readings, faults and contact rule run, no wrench, tau_gc 0


class TickWork(NamedTuple):
    """The tick's scratch buffers (:func:`update_kernel` writes each before it reads it, so that a
    tick allocates nothing): ``g_base`` (3,) gravity in the base frame, m/s²; ``anchors``,
    ``axes`` (n, 3) and ``sensor_pos`` (m, 3) the joints' and sensors' world frames, m; ``com``
    (3,) the supported part's COM, world, m; ``r`` (m, 3) COM to sensor, base frame, m;
    ``F_use``, ``T_use`` the held readings with the implausible ones replaced and ``F_b``,
    ``T_b`` an estimate, (m, 3) base frame, N and N·m; ``band_x`` (m, 6) the band's input;
    ``sole_up`` (m,) the soles' world-z components; and :func:`compensation.gravity_torque_kernel`'s
    (``mc`` (nb, 3), ``below_m`` (m,), ``below_mc``, ``moment`` (m, 3))."""

    g_base: np.ndarray
    anchors: np.ndarray
    axes: np.ndarray
    sensor_pos: np.ndarray
    com: np.ndarray
    r: np.ndarray
    F_use: np.ndarray
    T_use: np.ndarray
    F_b: np.ndarray
    T_b: np.ndarray
    band_x: np.ndarray
    sole_up: np.ndarray
    mc: np.ndarray
    below_m: np.ndarray
    below_mc: np.ndarray
    moment: np.ndarray


def tick_work(m: int, n: int, nb: int) -> TickWork:
    """Fresh :class:`TickWork` for ``m`` sensors, ``n`` joints and ``nb`` bodies."""
    return TickWork(np.empty(3), np.empty((n, 3)), np.empty((n, 3)), np.empty((m, 3)), np.empty(3),
                    np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3)),
                    np.empty((m, 6)), np.empty(m), *gravity_torque_work(m, nb))


class TickArrays(NamedTuple):
    """The other arguments of :func:`update_kernel`: the mass model, the robot's indices, the
    ``MjData`` arrays read (views), the compiled fault chain (:class:`ChainProgram`'s fields) and
    the backbone's buffers (base frame unless named: ``F_w``, ``T_w`` world, ``tau_*`` N·m;
    ``supported`` (1,), kg, the supported mass, which the callers of :func:`update_kernel` write
    from its return) and the tick's scratch (:class:`TickWork`). The backbone's generator is
    :func:`update_kernel`'s own argument: a ``numpy.random.Generator`` inside the tuple would
    make numba type the whole tuple in Python at every call from Python (milliseconds)."""

    body_mass: np.ndarray
    below: np.ndarray
    subtree_ptr: np.ndarray
    subtree_idx: np.ndarray
    joint_sensor: np.ndarray
    compensated: np.ndarray
    xmat: np.ndarray
    base: int
    site_xmat: np.ndarray
    sensordata: np.ndarray
    site: np.ndarray
    force_adr: np.ndarray
    torque_adr: np.ndarray
    xanchor: np.ndarray
    xaxis: np.ndarray
    joint_ids: np.ndarray
    xipos: np.ndarray
    site_xpos: np.ndarray
    gravity: np.ndarray
    kinds: np.ndarray
    rows: np.ndarray
    params: np.ndarray
    ring: np.ndarray
    offset: np.ndarray
    capacity: np.ndarray
    count: np.ndarray
    normals: np.ndarray
    uniforms: np.ndarray
    F_raw: np.ndarray
    T_raw: np.ndarray
    F: np.ndarray
    T: np.ndarray
    last_F: np.ndarray
    last_T: np.ndarray
    on_force: float
    off_force: float
    F_w: np.ndarray
    T_w: np.ndarray
    tau_new: np.ndarray
    tau_gc: np.ndarray
    supported: np.ndarray
    primed: np.ndarray
    band_prev: np.ndarray
    band_h: np.ndarray
    band_y: np.ndarray
    D_F: np.ndarray
    D_T: np.ndarray
    sole_body: np.ndarray
    work: TickWork


@dataclass
class Estimate:
    """One tick's estimate.

    Attributes:
        F, T: (m, 3) estimated wrenches on the supported part at the sensors, **world** frame.
        in_contact: (m,) contact mask used.
        tau_gc: (n,) gravity-compensation torque, N·m.
        F_s, T_s: (m, 3) the (faulted, held) sensor readings it used, base frame.
        supported_mass: M of the model's supported part, kg (times the mass scale for the
            model-based estimators; direct does not use it).
    """

    F: np.ndarray
    T: np.ndarray
    in_contact: np.ndarray
    tau_gc: np.ndarray
    F_s: np.ndarray
    T_s: np.ndarray
    supported_mass: float


class Backbone:
    """Gravity compensation from (possibly faulted) F/T sensors, plus joint impedance.

    Args:
        robot: the robot (its model provides the structure).
        estimator: one of :data:`ESTIMATORS`.
        faults: sensor fault chain applied to every reading the backbone takes.
        body_mass: the controller's model of the body masses (nb,), default the model's own
            (pass the nominal masses when the simulated model's masses are perturbed).
        contact_on, contact_off: contact hysteresis thresholds, N of load opposing gravity;
            default 5 % and 2.5 % of the robot's weight.
        min_ratio: the proportional split's fallback threshold (see :func:`estimation.proportional`).
        mu: friction coefficient assumed by the optimisation baseline.
        blend_weight: weight of the proportional part in "proportional_blend" (ignored by the
            other estimators), in [0, 1].
        force_limit, torque_limit: the F/T sensors' range, N and N·m, scalars or per sensor
            (inf: not known); a component at the range reads as saturated
            (:func:`contacts.implausible`). :meth:`set_sensor_limits` changes them.
        overload: a limb force above ``overload`` x the robot's weight is implausible.
        direct_band_hz: ``(low, high)``, Hz, or None (off): the **direct band**. Inside it the
            wrenches follow the readings as measured (direct compensation, with the readings'
            common scale removed), outside it the estimator's own:
            ``W = W_est + BP(k W_direct - W_est)`` per limb in contact, world frame, ``BP`` the
            first-order band-pass of :mod:`propgc_env.filters`, ``k`` of :meth:`band_input`. At
            DC the estimate is the estimator's (a sustained external load stays felt, sensor
            scale and rotation errors cancel as before; a common scale on all sensors cancels at
            every frequency); in the band a push is compensated as direct does.
            Needs ``rate_hz``. "direct" and "none" take no band.
        band_hold_tilt: rad in (0, pi/2), or None (off); no effect without a direct band. A
            limb in contact whose sole is tilted more than this from the floor (the angle
            between its sole body's z axis and the world's vertical: a heel or toe off a
            horizontal floor; kinematics only, so no sensor fault can trigger it) holds the
            band's high-pass (``a_h = 1``): while the foot rolls on an edge the band stops
            forgetting and passes the whole change of ``k W_direct - W_est`` since the sole
            tilted, so the estimate follows the readings until the sole is flat again. The
            band's DC is the static offset between the readings and the estimator, which the
            flat stance defines; a heel-off stance lasting longer than the band's time
            constant ``1 / (2 pi low)`` was forgotten while it lasted (issue 16,
            docs/reproduction.md §8). :attr:`band_hold` says which limbs the last update held.
        rate_hz: the rate :meth:`update` / :meth:`step` is called at, Hz (the band's sampling).

    Implausible readings (:func:`contacts.implausible`: a sensor reading exactly zero,
    saturated, or beyond ``overload`` weights) are replaced, for that limb, by the model's
    lever-rule wrench, and the limb counts as in contact; :attr:`implausible` says which limbs
    the last tick replaced.
    """

    def __init__(self, robot: Robot, estimator: str = "proportional", faults: Fault | None = None,
                 body_mass: np.ndarray | None = None, contact_on: float | None = None,
                 contact_off: float | None = None, min_ratio: float = estimation.DEFAULT_MIN_RATIO,
                 mu: float = 0.7, blend_weight: float = estimation.DEFAULT_BLEND_WEIGHT,
                 force_limit: float = math.inf, torque_limit: float = math.inf,
                 overload: float = DEFAULT_OVERLOAD,
                 direct_band_hz: tuple[float, float] | None = None, rate_hz: float | None = None,
                 band_hold_tilt: float | None = None):
        if estimator not in ESTIMATORS:
            raise ValueError(f"unknown estimator {estimator!r}; choose one of {ESTIMATORS}")
        # "direct" would band direct minus itself and "none" compensates nothing: no band for them,
        # so a default band (env v3) does not stop anyone choosing them
        band = direct_band(direct_band_hz, rate_hz)
        self.direct_band_hz = None if estimator in ("direct", "none") else band
        self.band_hold_tilt = None if band_hold_tilt is None else checks.positive("band_hold_tilt", band_hold_tilt)
        if self.band_hold_tilt is not None and not self.band_hold_tilt < math.pi / 2:
            raise ValueError(f"band_hold_tilt must be in (0, pi/2) rad, got {band_hold_tilt}")
        self.robot = robot
        self.estimator = estimator
        self.idx: RobotIndex = index(robot, body_mass)
        self.mm: MassModel = self.idx.mass_model
        g = float(np.linalg.norm(robot.model.opt.gravity))
        if not (math.isfinite(g) and g > 0.0):
            raise ValueError(f"the model's gravity must be finite and non-zero, got {robot.model.opt.gravity}")
        weight = self.mm.total_mass * g
        on = 0.05 * weight if contact_on is None else contact_on
        off = 0.5 * on if contact_off is None else contact_off
        self.contacts = ContactDetector(len(self.idx.site), on, off)
        self.faults = faults
        self.min_ratio = checks.at_least("min_ratio", min_ratio, MIN_RATIO_FLOOR)
        self.mu = mu
        self.blend_weight = checks.probability("blend_weight", blend_weight)     # a fraction in [0, 1]
        self._max_force = checks.positive("overload", overload) * weight
        self.set_sensor_limits(force_limit, torque_limit)
        self.mass_scale = 1.0
        self._half_extent = np.array([c.sole_half_extent for c in robot.config.contacts])
        m, n = len(self.idx.site), len(robot.joints)
        self._last_F = np.zeros((m, 3))
        self._last_T = np.zeros((m, 3))
        self.implausible = np.zeros(m, dtype=bool)
        """(m,) bool: limbs whose reading the last tick replaced by the model's wrench."""
        self._rng = np.random.default_rng()
        # Buffers of :meth:`update`: the raw readings, and the latest estimate.
        self._F_raw, self._T_raw = np.zeros((m, 3)), np.zeros((m, 3))
        self._F_work, self._T_work = np.zeros((m, 3)), np.zeros((m, 3))
        self._F_w, self._T_w, self._tau_gc = np.zeros((m, 3)), np.zeros((m, 3)), np.zeros(n)
        self._tau_new = np.zeros(n)
        self._M = np.zeros(1)                     # the supported mass, kg: the compiled env step writes it
        # The direct band's state (world frame, per limb: force then torque) and coefficients.
        self._band_coef = (band_pass_coefficients(*self.direct_band_hz, rate_hz) if self.direct_band_hz
                           else (0.0, 0.0))
        self._band_primed = np.zeros(1, dtype=bool)
        self._band_prev, self._band_h, self._band_y = np.zeros((m, 6)), np.zeros((m, 6)), np.zeros((m, 6))
        self._D_F, self._D_T = np.zeros((m, 3)), np.zeros((m, 3))
        self._band_hold = np.zeros(m, dtype=bool)
        self._bound: tuple = (None, None, ())    # see _bind
        self._head: tuple = ((), ())              # the settings kernel_args' head was made of, and it

    def set_sensor_limits(self, force_limit=math.inf, torque_limit=math.inf) -> None:
        """The F/T sensors' ranges, N and N·m, scalars or (m,) per sensor (inf: unknown)."""
        m = len(self.idx.site)
        self.force_limit = sensor_limits(force_limit, m, "force_limit")
        self.torque_limit = sensor_limits(torque_limit, m, "torque_limit")

    @property
    def faults(self) -> FaultChain:
        """The sensor faults on every reading the backbone takes (a chain; setting a single
        fault or None wraps it)."""
        return self._faults

    @faults.setter
    def faults(self, faults: Fault | None) -> None:
        self._faults = faults if isinstance(faults, FaultChain) else FaultChain([] if faults is None else [faults])

    def reset(self, rng: np.random.Generator, data: mujoco.MjData | None = None) -> None:
        """Start an episode: resample fault randomness, clear buffers; with ``data``, initialise
        the contact state and the held reading from the current (un-faulted) sensors."""
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator (np.random.default_rng), got {type(rng).__name__}")
        self._rng = rng
        self.faults.reset(rng)
        self.mass_scale = 1.0
        self._M[0] = 0.0
        self._tau_gc[:] = 0.0
        self._last_F[:] = 0.0
        self._last_T[:] = 0.0
        self.implausible[:] = False
        self._band_primed[0] = False
        for a in (self._band_prev, self._band_h, self._band_y):
            a[:] = 0.0
        self._band_hold[:] = False
        self.contacts.reset()
        if data is not None:
            r = read(self.robot.model, data, self.idx)
            self._last_F[:], self._last_T[:] = r.F_s, r.T_s
            self.contacts.update(r.F_s, r.to_base(r.gravity))

    def update(self, data: mujoco.MjData) -> np.ndarray:
        """One control tick straight from ``data`` (after ``mj_forward`` / ``mj_step``): read the
        sensors, fault them, hold the last finite reading, update the contact rule, estimate.

        The same numbers as :meth:`sense` then :meth:`estimate` on :func:`sim.read` (tested),
        with the episode state advanced alike. For the estimators of :data:`COMPILED_ESTIMATORS`
        (the proportional ones, direct and "none") the tick is one compiled call (the fault chain's
        random numbers drawn inside it), with no :class:`Readout` built: the env's 200 Hz path.
        The other estimators go through :meth:`estimate`. With a direct band,
        :meth:`apply_direct_band` follows (in the compiled call too).

        Returns:
            ``tau_gc`` (n,), N·m: :attr:`tau_gc`, the backbone's buffer, overwritten by the next
            update (:meth:`latest` returns the whole estimate as copies).

        Raises:
            ValueError: the state is not finite (a diverged simulation); :attr:`tau_gc` keeps
                the last finite value.
        """
        if self.estimator not in COMPILED_ESTIMATORS:
            r = read(self.robot.model, data, self.idx,
                     soles=self.estimator == "optimisation" or self.band_hold_tilt is not None)
            self._F_raw[:], self._T_raw[:] = r.F_s, r.T_s
            est = self.apply_direct_band(r, self.estimate(r, *self.sense(r)))
            self._F_w[:], self._T_w[:], self._tau_gc[:] = est.F, est.T, est.tau_gc
            self._M[0] = est.supported_mass
            return self._tau_gc
        head, args = self.kernel_args(data)
        self._M[0] = update_kernel(head, args, self._rng)
        if not math.isfinite(self._M[0]):
            raise ValueError(NOT_FINITE)
        return self._tau_gc

    def kernel_args(self, data: mujoco.MjData) -> tuple[TickSettings, TickArrays]:
        """``(head, args)``: :func:`update_kernel`'s arguments for ``data`` (an ``MjData`` of this
        backbone's robot, checked), so that ``update_kernel(head, args, backbone.rng)`` is one
        compiled tick of :meth:`update`, its random numbers drawn inside from :attr:`rng` (a
        compiled env step calls it so: :mod:`propgc_env.envs.step_kernel`). ``head`` holds the
        settings read now (estimator, blend weight, ``mass_scale``, limits, band coefficients) and
        the contact and band-hold buffers;
        ``args`` the arrays bound to ``data`` and to the current fault chain (rebound when either
        changes). Both are the same objects from call to call until a setting, the fault chain or
        ``data`` changes (a compiled step compares them by identity). Only for the compiled
        estimators (``ValueError`` otherwise)."""
        if self.estimator not in COMPILED_ESTIMATORS:
            raise ValueError(f"the {self.estimator!r} estimator has no compiled tick")
        bound = self._bound
        if data is not bound[0] or self._faults is not bound[1]:
            self._bind(data)
        cached, head = self._head
        if not (cached and cached[0] is self.mass_scale and cached[1] is self.min_ratio   # called per env step:
                and cached[2] is self.blend_weight and cached[3] is self.force_limit     # identity checks only
                and cached[4] is self.torque_limit):
            settings = (self.mass_scale, self.min_ratio, self.blend_weight, self.force_limit, self.torque_limit)
            head = TickSettings(
                self.estimator != "direct", float(self._weight(self.estimator)),
                float(checks.non_negative("mass_scale", self.mass_scale)), float(self.min_ratio),
                self.force_limit, self.torque_limit, float(self._max_force), self.contacts.state,
                self.implausible, self.direct_band_hz is not None, *(float(c) for c in self._band_coef),
                self._hold_cos(), self._band_hold, self.estimator != "none")
            self._head = (settings, head)
        return head, self._bound[2]

    @property
    def rng(self) -> np.random.Generator:
        """The generator of the fault chain's random numbers (:meth:`reset`'s; a fresh one before)."""
        return self._rng

    @property
    def supported_mass(self) -> float:
        """The supported mass of the last update, kg (times ``mass_scale`` for the proportional
        estimators; 0 after :meth:`reset`)."""
        return float(self._M[0])

    @property
    def tau_gc(self) -> np.ndarray:
        """(n,) N·m: the gravity compensation of the last successful :meth:`update` (zero after
        :meth:`reset`), a view of a buffer that every update overwrites."""
        return self._tau_gc

    @property
    def band_state(self) -> np.ndarray:
        """The direct band's filter state, a copy: ``(0, m, 6)`` without a band, else
        ``(3, m, 6)``: the last input, the high-pass output and the band-pass output (the
        wrench added), per limb, force then torque, world frame, N and N·m."""
        if self.direct_band_hz is None:
            return np.zeros((0,) + self._band_y.shape)
        return np.stack([self._band_prev, self._band_h, self._band_y])

    @property
    def raw_readings(self) -> tuple[np.ndarray, np.ndarray]:
        """The last :meth:`update`'s sensor readings before the faults, (m, 3) each, base frame,
        N and N·m (views of buffers the next update overwrites)."""
        return self._F_raw, self._T_raw

    @property
    def held_readings(self) -> tuple[np.ndarray, np.ndarray]:
        """The faulted, held readings the last :meth:`update` or :meth:`sense` gave, (m, 3)
        each, base frame (views of buffers the next one overwrites)."""
        return self._last_F, self._last_T

    def _bind(self, data: mujoco.MjData) -> None:
        """Gather :meth:`update`'s kernel arguments that stay the same from call to call: the
        mass model, index arrays, ``data``'s arrays (views that live as long as ``data``), the
        compiled fault chain and the buffers. ``data`` of another model is a ``ValueError``."""
        check_data(data, idx=self.idx)                  # the kernel does not bound-check
        idx, c, mm = self.idx, self.contacts, self.mm
        args = TickArrays(
            mm.body_mass, mm.below, mm.subtree_ptr, mm.subtree_idx, mm.joint_sensor, mm.compensated, data.xmat,
            idx.base_body, data.site_xmat, data.sensordata, idx.site, idx.force_adr, idx.torque_adr, data.xanchor,
            data.xaxis, idx.joint_ids, data.xipos, data.site_xpos, self.robot.model.opt.gravity,
            *self._faults.program(len(idx.site)), self._F_raw, self._T_raw, self._F_work, self._T_work,
            self._last_F, self._last_T, c.on_force, c.off_force, self._F_w, self._T_w, self._tau_new,
            self._tau_gc, self._M, self._band_primed, self._band_prev, self._band_h, self._band_y, self._D_F, self._D_T,
            self.idx.sole_body, tick_work(len(idx.site), len(idx.joint_ids), len(mm.body_mass)))
        self._bound = (data, self._faults, args)

    def _hold_cos(self) -> float:
        """``cos(band_hold_tilt)``: a sole whose z axis has a world-z component below it holds
        the band (-2, never, when off)."""
        return -2.0 if self.band_hold_tilt is None else math.cos(self.band_hold_tilt)

    @property
    def band_hold(self) -> np.ndarray:
        """(m,) bool, a copy: the limbs whose band high-pass the last update held (sole tilted
        beyond ``band_hold_tilt``)."""
        return self._band_hold.copy()

    def latest(self) -> Estimate:
        """The estimate of the last :meth:`update`, as copies (readings: faulted and held, base frame)."""
        return Estimate(self._F_w.copy(), self._T_w.copy(), self.contacts.state.copy(), self._tau_gc.copy(),
                        self._last_F.copy(), self._last_T.copy(), float(self._M[0]))

    def apply_direct_band(self, readout: Readout, est: Estimate) -> Estimate:
        """``est`` with the direct band applied (``direct_band_hz``; ``est`` itself when off),
        advancing the band's state by one sample: the band-passed difference between the
        direct wrenches of the same readings (:meth:`estimate` with "direct" on ``est.F_s``,
        ``est.T_s`` and its contact mask) and ``est``'s, added to ``est``'s wrenches, and
        ``tau_gc`` recomputed from them. The first call after :meth:`reset` primes the filter
        (adds nothing). With ``band_hold_tilt`` the limbs in contact whose sole (``readout``'s
        sole frames: read with ``soles=True``) tilts beyond it are held (:attr:`band_hold`).
        ``readout`` must be the one ``est`` came from."""
        if self.direct_band_hz is None:
            return est
        x = self.band_input(readout, est)
        if self.band_hold_tilt is not None:
            if readout.sole_rotation is None:
                raise ValueError("band_hold_tilt needs the sole frames: read the readout with soles=True")
            _sole_hold(np.ascontiguousarray(readout.sole_rotation[:, 2, 2]), self._hold_cos(), est.in_contact,
                       self._band_hold)
        else:
            self._band_hold[:] = False
        _band_advance(x, self._band_primed, self._band_prev, self._band_h, self._band_y, *self._band_coef,
                      self._band_hold)
        F, T = est.F + self._band_y[:, :3], est.T + self._band_y[:, 3:]
        tau_gc = gravity_torque(self.mm, readout.anchors, readout.axes, readout.body_com, readout.sensor_pos,
                                F, T, est.in_contact, readout.gravity)
        return Estimate(F, T, est.in_contact, tau_gc, est.F_s, est.T_s, est.supported_mass)

    def band_input(self, readout: Readout, est: Estimate) -> np.ndarray:
        """(m, 6) the direct band's input for ``est`` (world frame, per limb: force then torque,
        zero for a limb out of contact): the direct wrenches of ``est``'s readings, times the
        factor ``k`` that makes their vertical load the model's weight ``W = est.supported_mass
        |g|``, minus ``est``'s wrenches. ``k = W / max(F_up, W / 2)`` (at most 2, never a
        division by ~0; 1 when ``W`` is 0) removes the readings' common scale, as Eq. 8 removes
        it from the proportional estimate: a scale error on a sensor then enters the band only
        through the split, not through the total (without ``k``, the ``paper`` suite's x1.2 right
        sensor under the load staircase felled 3 of 30 zero-action episodes that v2's blend
        stands; docs/reproduction.md §8)."""
        d = self.estimate(readout, est.F_s, est.T_s, estimator="direct", in_contact=est.in_contact)
        x = np.empty((len(est.F), 6))
        if not _band_input(d.F, d.T, est.F, est.T, est.in_contact, est.supported_mass, readout.gravity, x):
            raise ValueError("the direct band's input is not finite")
        return x

    def sense(self, readout: Readout) -> tuple[np.ndarray, np.ndarray]:
        """Faulted sensor readings (base frame); a non-finite sensor repeats its last finite value.
        Also flags the implausible limbs (:attr:`implausible`) for the next :meth:`estimate`.
        ``readout`` must be of this backbone's robot (:meth:`Readout.check`)."""
        readout.check(self.idx)
        F, T = self.faults.apply(readout.F_s, readout.T_s, self._rng)
        _hold_last_finite(np.ascontiguousarray(F, dtype=float), np.ascontiguousarray(T, dtype=float),
                          self._last_F, self._last_T)
        F, T = self._last_F.copy(), self._last_T.copy()
        implausible_kernel(self._last_F, self._last_T, self._max_force, self.force_limit, self.torque_limit,
                     self.implausible)
        return F, T

    def estimate(self, readout: Readout, F_s: np.ndarray, T_s: np.ndarray,
                 estimator: str | None = None, in_contact: np.ndarray | None = None) -> Estimate:
        """Contact wrenches and ``tau_gc`` from given readings (does not touch the episode state
        unless ``in_contact`` is None, in which case the contact rule is updated). The limbs
        :meth:`sense` flagged implausible count as in contact and get the model's wrench.

        ``readout`` must be of this backbone's robot (:meth:`Readout.check`); ``F_s``, ``T_s``
        (m, 3), base frame, finite, within :data:`checks.FORCE` and :data:`checks.TORQUE`;
        ``in_contact`` (m,) bool; else ``ValueError`` naming the argument."""
        name = self.estimator if estimator is None else estimator
        if name not in ESTIMATORS:
            raise ValueError(f"unknown estimator {name!r}; choose one of {ESTIMATORS}")
        readout.check(self.idx)
        m = len(self.idx.site)
        F_s = checks.array(F_s, (m, 3), "F_s", checks.FORCE)
        T_s = checks.array(T_s, (m, 3), "T_s", checks.TORQUE)
        g_base = readout.to_base(readout.gravity)
        flags = self.implausible
        if in_contact is None:
            self.contacts.update(F_s, g_base)
            np.logical_or(self.contacts.state, flags, out=self.contacts.state)
            in_contact = self.contacts.state.copy()
        else:
            in_contact = checks.mask(in_contact, m)
        if name == "none":
            zeros = np.zeros((m, 3))
            return Estimate(zeros, zeros, in_contact, np.zeros(len(readout.q)), F_s, T_s, 0.0)
        if name in COMPILED_ESTIMATORS:                        # the backbones of RL loops: one compiled call
            F_w, T_w, tau_gc = np.empty((m, 3)), np.empty((m, 3)), np.empty(len(readout.q))
            mm = self.mm
            M = _sensor_based_tau_gc(
                name != "direct", self._weight(name), mm.body_mass, mm.below, mm.subtree_ptr, mm.subtree_idx,
                mm.joint_sensor, mm.compensated, readout.R_base, F_s, T_s, in_contact, flags, readout.anchors, readout.axes,
                readout.body_com, readout.sensor_pos, readout.gravity,
                checks.non_negative("mass_scale", self.mass_scale), self.min_ratio,
                F_w, T_w, tau_gc)
            return Estimate(F_w, T_w, in_contact, tau_gc, F_s, T_s, M)
        M, com = supported_mass_and_com(self.mm, readout.body_com, in_contact)
        r = readout.to_base(readout.sensor_pos - com)
        if name == "model_only":
            F_b, T_b = estimation.model_only(self.mass_scale * M, g_base, r, in_contact)
        else:
            F_use, T_use = _substitute_implausible(F_s, T_s, flags, self.mass_scale * M, g_base, r, in_contact)
            F_b, T_b = self._optimisation(readout, F_use, T_use, M * self.mass_scale, g_base, r, in_contact)
        M *= self.mass_scale
        F_w, T_w = readout.to_world(F_b), readout.to_world(T_b)
        tau_gc = gravity_torque(self.mm, readout.anchors, readout.axes, readout.body_com,
                                readout.sensor_pos, F_w, T_w, in_contact, readout.gravity)
        return Estimate(F_w, T_w, in_contact, tau_gc, F_s, T_s, M)

    def _weight(self, name: str) -> float:
        """Weight of the proportional part for the compiled kernels (1 for plain proportional)."""
        return self.blend_weight if name == "proportional_blend" else 1.0

    def _optimisation(self, readout, F_s, T_s, M, g_base, r, in_contact):
        if readout.sole_pos is None:
            raise ValueError("the optimisation estimator needs the sole frames: sim.read(..., soles=True)")
        R_sole = np.einsum("ji,mjk->mik", readout.R_base, readout.sole_rotation)   # base <- sole
        offset = readout.to_base(readout.sole_pos - readout.sensor_pos)
        return optimisation(M, g_base, r, offset, R_sole, self._half_extent, in_contact,
                            F_s=F_s, T_s=T_s, mu=self.mu)

    def step(self, readout: Readout, q_des: np.ndarray, qd_des: np.ndarray, kp: np.ndarray,
             kd: np.ndarray) -> tuple[np.ndarray, np.ndarray, Estimate]:
        """One control tick (:meth:`sense`, :meth:`estimate`, :meth:`apply_direct_band`): returns
        ``(tau_m, tau_imp, estimate)``, ``tau_m = tau_imp + tau_gc``
        clipped at the robot's torque limits (Eq. 3). ``readout`` is checked by :meth:`sense`,
        the set points and gains by :func:`impedance_torque`."""
        F_s, T_s = self.sense(readout)
        est = self.apply_direct_band(readout, self.estimate(readout, F_s, T_s))
        tau_imp = impedance_torque(readout.q, readout.qd, q_des, qd_des, kp, kd)
        tau_m = np.clip(tau_imp + est.tau_gc, -self.robot.torque_limit, self.robot.torque_limit)
        return tau_m, tau_imp, est


@njit(cache=True, error_model="numpy")
def _sensor_based_tau_gc(proportional, weight, body_mass, below, subtree_ptr, subtree_idx, joint_sensor, compensated,
                         R_base, F_s, T_s, in_contact, implausible, anchors, axes, body_com, sensor_pos, gravity,
                         mass_scale, min_ratio, F_w, T_w, tau_gc):  # pragma: no cover - compiled
    """:meth:`Backbone.estimate` for the direct and proportional estimators in one compiled call:
    :func:`_sensor_based_wrenches` then :func:`compensation.gravity_torque`, composed without
    Python in between. Writes world-frame ``F_w``, ``T_w`` and ``tau_gc``; returns the
    supported mass used (times ``mass_scale`` for the proportional ones)."""
    M = _sensor_based_wrenches(proportional, weight, body_mass, below, R_base, F_s, T_s, in_contact, implausible,
                               body_com, sensor_pos, gravity, mass_scale, min_ratio, F_w, T_w)
    m, nb = F_s.shape[0], body_mass.shape[0]
    gravity_torque_kernel(body_mass, subtree_ptr, subtree_idx, joint_sensor, below, compensated, anchors, axes,
                    body_com, sensor_pos, F_w, T_w, in_contact, gravity, tau_gc, *gravity_torque_work(m, nb))
    return M


@njit(cache=True, error_model="numpy")
def _band_input(D_F, D_T, F, T, in_contact, mass, gravity, x):  # pragma: no cover - compiled
    """:meth:`Backbone.band_input` into (m, 6) ``x``, for the compiled tick and the readable path
    alike: from the direct wrenches ``D_F``, ``D_T`` and the estimate's ``F``, ``T`` (world frame,
    (m, 3)), the contact mask, the model's supported mass ``mass`` (kg) and ``gravity``. False
    when an entry is not finite."""
    W = mass * math.sqrt(gravity[0] ** 2 + gravity[1] ** 2 + gravity[2] ** 2)
    load = 0.0
    for j in range(D_F.shape[0]):
        if in_contact[j]:
            load += up_load(D_F[j], gravity)
    k = W / max(load, 0.5 * W) if W > 0.0 else 1.0
    for j in range(D_F.shape[0]):
        for c in range(3):
            x[j, c] = k * D_F[j, c] - F[j, c] if in_contact[j] else 0.0
            x[j, 3 + c] = k * D_T[j, c] - T[j, c] if in_contact[j] else 0.0
            if not (math.isfinite(x[j, c]) and math.isfinite(x[j, 3 + c])):
                return False
    return True


@njit(cache=True, error_model="numpy")
def _band_advance(x, primed, prev, h, y, a_h, a_l, hold):  # pragma: no cover - compiled
    """One sample of the direct band's filter on the input ``x`` (m, 6) (:mod:`propgc_env.filters`),
    the first after a reset (``primed[0]`` False) priming it so that it adds nothing. A limb
    with ``hold[j]`` takes ``a_h = 1``: its high-pass integrates the input's change without
    forgetting (see ``Backbone``'s ``band_hold_tilt``)."""
    if not primed[0]:
        prev[:] = x
        h[:] = 0.0
        y[:] = 0.0
        primed[0] = True
    for j in range(x.shape[0]):
        band_pass_step(x[j], prev[j], h[j], y[j], 1.0 if hold[j] else a_h, a_l)


@njit(cache=True, error_model="numpy")
def _sole_hold(up, hold_cos, in_contact, hold):  # pragma: no cover - compiled
    """``hold[j] = in_contact[j] and up[j] < hold_cos``: the limbs in contact whose sole's z
    axis has a world-z component ``up`` (m,) (``R[2, 2]`` of the sole body) below the cosine of
    the hold tilt (a lifted foot's band forgets as usual)."""
    for j in range(up.shape[0]):
        hold[j] = in_contact[j] and up[j] < hold_cos


@njit(cache=True, error_model="numpy")
def _hold_last_finite(F, T, last_F, last_T):  # pragma: no cover - compiled
    """The hold of :meth:`Backbone.sense` and :meth:`Backbone.update`: each sensor whose reading
    (a row of ``F``, ``T``, (m, 3)) is finite becomes the held one (``last_F``, ``last_T``);
    a sensor with any non-finite component keeps its last finite reading."""
    for j in range(F.shape[0]):
        finite = True
        for k in range(3):
            finite = finite and math.isfinite(F[j, k]) and math.isfinite(T[j, k])
        if finite:
            for k in range(3):
                last_F[j, k] = F[j, k]
                last_T[j, k] = T[j, k]


@njit(cache=True, error_model="numpy")
def _substitute_implausible(F_s, T_s, implausible, mass, g_base, r, in_contact):  # pragma: no cover
    """``(F_use, T_use)``: the base-frame readings with each ``implausible`` limb's replaced by
    the model's lever-rule wrench (:func:`_substitute_implausible_into`); new arrays, the inputs
    untouched."""
    F_use, T_use = np.empty_like(F_s), np.empty_like(T_s)
    _substitute_implausible_into(F_s, T_s, implausible, mass, g_base, r, in_contact, F_use, T_use)
    return F_use, T_use


@njit(cache=True, error_model="numpy")
def _substitute_implausible_into(F_s, T_s, implausible, mass, g_base, r, in_contact, F_use,
                                 T_use):  # pragma: no cover - compiled
    """The base-frame readings ``F_s``, ``T_s`` into ``F_use``, ``T_use`` (m, 3), each
    ``implausible`` limb's replaced by the model's lever-rule wrench (:func:`estimation.model_only`
    with ``mass``, kg, the base-frame gravity ``g_base`` and ``r_j = s_j - c``, m). The one copy of
    this step for the compiled tick and :meth:`Backbone.estimate`."""
    F_use[:] = F_s
    T_use[:] = T_s
    if implausible.any():
        m = F_s.shape[0]
        F_m, T_m = np.empty((m, 3)), np.empty((m, 3))
        model_only_kernel(mass, g_base, r, in_contact, F_m, T_m)
        for j in range(m):
            if implausible[j]:
                F_use[j], T_use[j] = F_m[j], T_m[j]


@njit(cache=True, error_model="numpy")
def _sensor_based_wrenches(proportional, weight, body_mass, below, R_base, F_s, T_s, in_contact, implausible,
                           body_com, sensor_pos, gravity, mass_scale, min_ratio, F_w, T_w):  # pragma: no cover
    """The contact wrenches of the direct (``proportional`` False) or proportional estimators
    (the kernels of :func:`estimation.proportional_blend`, ``weight`` 1: plain proportional),
    world frame, into ``F_w``, ``T_w``: :func:`_supported_part` then :func:`_estimate_world`.
    Returns the supported mass (times ``mass_scale`` for the proportional ones)."""
    m = F_s.shape[0]
    com, g_base, r = np.empty(3), np.empty(3), np.empty((m, 3))
    F_use, T_use, F_b, T_b = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3))
    M = _supported_part(body_mass, below, R_base, F_s, T_s, in_contact, implausible, body_com, sensor_pos, gravity,
                        mass_scale, com, g_base, r, F_use, T_use)
    if proportional:
        M *= mass_scale
    _estimate_world(proportional, weight, M, R_base, F_use, T_use, in_contact, g_base, r, min_ratio, F_b, T_b,
                    F_w, T_w)
    return M


@njit(cache=True, error_model="numpy")
def _supported_part(body_mass, below, R_base, F_s, T_s, in_contact, implausible, body_com, sensor_pos, gravity,
                    mass_scale, com, g_base, r, F_use, T_use):  # pragma: no cover - compiled
    """What the sensor-based estimates share, into the buffers: the supported part's COM ``com``
    (3,) (world, m), the gravity ``g_base`` (3,) (base frame, m/s²), ``r_j = s_j - c`` (m, 3)
    (base frame, m), and the readings ``F_s``, ``T_s`` with the ``implausible`` limbs' replaced
    by the model's lever-rule wrench for the mass ``M * mass_scale`` (``F_use``, ``T_use``, base
    frame, :func:`_substitute_implausible_into`). Returns the supported mass ``M``, kg."""
    M = supported_mass_and_com_kernel(body_mass, below, in_contact, body_com, com)
    to_base(R_base, gravity, g_base)
    for j in range(F_s.shape[0]):                  # r_j = R_base^T (s_j - c), frames.to_base's operations
        d0, d1, d2 = sensor_pos[j, 0] - com[0], sensor_pos[j, 1] - com[1], sensor_pos[j, 2] - com[2]
        for k in range(3):
            r[j, k] = R_base[0, k] * d0 + R_base[1, k] * d1 + R_base[2, k] * d2
    _substitute_implausible_into(F_s, T_s, implausible, M * mass_scale, g_base, r, in_contact, F_use, T_use)
    return M


@njit(cache=True, error_model="numpy")
def _estimate_world(proportional, weight, M, R_base, F_use, T_use, in_contact, g_base, r, min_ratio, F_b, T_b, F_w,
                    T_w):  # pragma: no cover - compiled
    """From :func:`_supported_part`'s results: the direct estimate (``proportional`` False: the
    readings ``F_use``, ``T_use`` of the limbs in contact) or the proportional one
    (:func:`estimation.proportional_blend`'s kernel with the supported mass ``M``, kg, and
    ``weight``; 1: plain proportional), base frame into ``F_b``, ``T_b``, then world frame
    (``R_base`` base) into ``F_w``, ``T_w``, all (m, 3)."""
    m = F_use.shape[0]
    if proportional:
        proportional_blend_kernel(F_use, T_use, M, g_base, r, in_contact, min_ratio, weight, F_b, T_b)
    else:
        for j in range(m):
            for k in range(3):
                F_b[j, k] = F_use[j, k] if in_contact[j] else 0.0
                T_b[j, k] = T_use[j, k] if in_contact[j] else 0.0
    for j in range(m):                             # world = R_base base
        for k in range(3):
            F_w[j, k] = R_base[k, 0] * F_b[j, 0] + R_base[k, 1] * F_b[j, 1] + R_base[k, 2] * F_b[j, 2]
            T_w[j, k] = R_base[k, 0] * T_b[j, 0] + R_base[k, 1] * T_b[j, 1] + R_base[k, 2] * T_b[j, 2]


@njit(cache=True, error_model="numpy", nogil=True)
def update_kernel(settings, arrays, rng):  # pragma: no cover - compiled
    """:meth:`Backbone.update` on MuJoCo's arrays, ``settings`` a :class:`TickSettings` and
    ``arrays`` a :class:`TickArrays` (two arguments, not their ~60 fields: numba passes each
    field of an argument list on every call): draw the fault chain's random numbers from the
    backbone's ``numpy.random.Generator`` ``rng`` (:func:`~propgc_env.faults.draw_kernel`), read the sensors
    (``F_raw``, ``T_raw``, base frame), apply the compiled fault chain (into ``F``, ``T``), hold the last finite reading per
    sensor (``last_F``, ``last_T``), flag the implausible limbs (``implausible``), the contact
    rule (``state``, flagged limbs in contact); for "none" (``settings.compensate`` False) zero
    wrenches and ``tau_gc`` and a supported mass of 0 there, as :meth:`Backbone.estimate` gives;
    else the wrenches of :func:`_supported_part` and
    :func:`_estimate_world` (into ``F_w``, ``T_w``); with ``band``, the direct band
    (:meth:`Backbone.apply_direct_band`: the direct wrenches into ``D_F``, ``D_T``, the filter
    state ``primed``, ``band_prev``, ``band_h``, ``band_y``, coefficients ``a_h``, ``a_l``, the
    hold of the limbs whose sole body ``sole_body`` tilts below ``hold_cos`` into ``band_hold``); then
    the gravity torque into ``tau_new``, copied to ``tau_gc`` if finite. Returns the supported
    mass, NaN (``tau_gc`` kept; the band's state not advanced) if not finite. Allocates nothing
    (its scratch: ``arrays.work``, :class:`TickWork`) unless a reading is implausible."""
    (proportional, weight, mass_scale, min_ratio, force_limit, torque_limit, max_force, state, implausible, band, a_h,
     a_l, hold_cos, band_hold, compensate) = settings
    (body_mass, below, subtree_ptr, subtree_idx, joint_sensor, compensated, xmat, base, site_xmat, sensordata, site,
     force_adr, torque_adr, xanchor, xaxis, joint_ids, xipos, site_xpos, gravity, kinds, rows, params, ring, offset,
     capacity, count, normals, uniforms, F_raw, T_raw, F, T, last_F, last_T, on_force, off_force, F_w, T_w,
     tau_new, tau_gc, supported, primed, band_prev, band_h, band_y, D_F, D_T, sole_body, work) = arrays
    (g_base, anchors, axes, sensor_pos, com, r, F_use, T_use, F_b, T_b, band_x, sole_up, mc, below_m, below_mc,
     moment) = work
    draw_kernel(rng, normals, uniforms)
    R_base = xmat[base].reshape(3, 3)
    sensor_wrenches_kernel(site_xmat, sensordata, site, force_adr, torque_adr, R_base, F_raw, T_raw)
    F[:] = F_raw
    T[:] = T_raw
    apply_faults_kernel(kinds, rows, params, ring, offset, capacity, count, normals, uniforms, F, T)
    m, n = F.shape[0], joint_ids.shape[0]
    _hold_last_finite(F, T, last_F, last_T)
    to_base(R_base, gravity, g_base)
    implausible_kernel(last_F, last_T, max_force, force_limit, torque_limit, implausible)
    contact_update_kernel(last_F, g_base, state, on_force, off_force)
    for j in range(m):
        state[j] = state[j] or implausible[j]
    if not compensate:                             # "none": no wrench, no torque (Backbone.estimate's zeros)
        F_w[:] = 0.0
        T_w[:] = 0.0
        tau_gc[:] = 0.0
        return 0.0
    for i in range(n):
        for k in range(3):
            anchors[i, k] = xanchor[joint_ids[i], k]
            axes[i, k] = xaxis[joint_ids[i], k]
    for j in range(m):
        for k in range(3):
            sensor_pos[j, k] = site_xpos[site[j], k]
    M = _supported_part(body_mass, below, R_base, last_F, last_T, state, implausible, xipos, sensor_pos, gravity,
                        mass_scale, com, g_base, r, F_use, T_use)
    if proportional:
        M *= mass_scale
    _estimate_world(proportional, weight, M, R_base, F_use, T_use, state, g_base, r, min_ratio, F_b, T_b, F_w, T_w)
    if band:                                       # Backbone.apply_direct_band, on the same supported part
        _estimate_world(False, 1.0, M, R_base, F_use, T_use, state, g_base, r, min_ratio, F_b, T_b, D_F, D_T)
        if not _band_input(D_F, D_T, F_w, T_w, state, M, gravity, band_x):
            return np.nan
        for j in range(m):
            sole_up[j] = xmat[sole_body[j], 8]
        _sole_hold(sole_up, hold_cos, state, band_hold)
        _band_advance(band_x, primed, band_prev, band_h, band_y, a_h, a_l, band_hold)
        for j in range(m):
            for k in range(3):
                F_w[j, k] += band_y[j, k]
                T_w[j, k] += band_y[j, 3 + k]
    gravity_torque_kernel(body_mass, subtree_ptr, subtree_idx, joint_sensor, below, compensated, anchors, axes,
                    xipos, sensor_pos, F_w, T_w, state, gravity, tau_new, mc, below_m, below_mc, moment)
    for i in range(n):
        if not math.isfinite(tau_new[i]):
            return np.nan
    tau_gc[:] = tau_new
    return M


def direct_band(band, rate_hz) -> tuple[float, float] | None:
    """``direct_band_hz`` checked for a backbone updated at ``rate_hz`` Hz (the band's
    coefficients check the numbers): None, or a pair ``(low, high)`` of floats."""
    if band is None:
        return None
    if rate_hz is None:
        raise ValueError("direct_band_hz needs rate_hz, the rate the backbone is updated at")
    if isinstance(band, (str, bytes)) or np.ndim(band) != 1 or len(band) != 2:
        raise ValueError(f"direct_band_hz must be a pair (low, high) in Hz, got {band!r}")
    band = (float(band[0]), float(band[1]))
    try:
        band_pass_coefficients(*band, rate_hz)
    except ValueError as e:
        raise ValueError(f"direct_band_hz {band}: {e}") from None
    return band


def apply_torque(data: mujoco.MjData, idx: RobotIndex, tau: np.ndarray) -> None:
    """Write joint torques (n,), N·m, finite, to the motors (``ctrl = tau / gear``) of ``data``, an
    ``MjData`` of ``idx``'s robot."""
    check_data(data, idx=idx)
    data.ctrl[idx.actuator_ids] = checks.array(tau, (len(idx.actuator_ids),), "tau") / idx.gear
