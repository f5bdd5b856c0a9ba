"""Per-joint gravity-compensation torque ``tau_gc`` (Eq. 4 / 15) from contact wrenches.

Pure numpy. The robot's mass data is a :class:`MassModel` (built from a MuJoCo model by
:func:`propgc_env.sim.mass_model`, or by hand for any kinematic tree); the posture enters as
world- (or any one-) frame arrays of joint anchors and axes, body centres of mass and sensor
origins. ``tau_gc`` is frame-invariant, so any single frame works for this module.

Sign: ``tau_gc_i`` is the joint torque, in the joint's positive
direction, that holds the posture statically,

    tau_gc_i = -a_i . [ sum_j ((s_j - p_i) x F_j + T_j) + (c_i_above - p_i) x m_i_above g ]

summed over the in-contact sensors ``j`` distal of joint ``i``; ``(F_j, T_j)`` is the wrench
the supported part receives through sensor ``j`` at its origin ``s_j``; ``m_i_above``,
``c_i_above`` are the mass and COM distal of joint ``i`` but not below an in-contact sensor.
A joint with no in-contact sensor distal of it gets the open-chain gravity torque; joints
below a sensor (a toe) get zero (they are position-controlled).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from . import checks


@dataclass(frozen=True)
class MassModel:
    """Constant mass and topology data of a robot (``n`` joints, ``m`` sensors, ``nb`` bodies).

    Attributes:
        body_mass: (nb,) kg, the controller's model of each body's mass, each in
            ``[0, checks.MASS]``.
        joint_subtree: (n, nb) bool, body b is distal of joint i (in the subtree of its body).
        joint_sensor: (n, m) bool, sensor j is distal of joint i (the sensor body is in the
            joint body's subtree, the joint's own body included, and the joint is not below it).
        below: (m, nb) bool, body b is below sensor j (in the sensor body's subtree).
        compensated: (n,) bool, False for joints below a sensor.
        subtree_ptr, subtree_idx: ``joint_subtree`` as index lists (derived): joint i's distal
            bodies are ``subtree_idx[subtree_ptr[i]:subtree_ptr[i + 1]]``, in increasing order.
    """

    body_mass: np.ndarray
    joint_subtree: np.ndarray
    joint_sensor: np.ndarray
    below: np.ndarray
    compensated: np.ndarray

    def __post_init__(self) -> None:
        if np.ndim(self.body_mass) != 1 or np.ndim(self.joint_sensor) != 2:
            raise ValueError(f"MassModel.body_mass must be (nb,) and joint_sensor (n, m), got shapes "
                             f"{np.shape(self.body_mass)} and {np.shape(self.joint_sensor)}")
        nb = self.body_mass.shape[0]
        n, m = self.joint_sensor.shape
        for name, arr, shape in (("joint_subtree", self.joint_subtree, (n, nb)),
                                 ("below", self.below, (m, nb)), ("compensated", self.compensated, (n,))):
            if arr.shape != shape:
                raise ValueError(f"MassModel.{name} must have shape {shape}, got {arr.shape}")
        body_mass = checks.array(self.body_mass, (nb,), "MassModel.body_mass", checks.MASS)
        if (body_mass < 0).any():
            raise ValueError("MassModel.body_mass must be >= 0")
        for name in ("joint_subtree", "joint_sensor", "below", "compensated"):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name), dtype=np.bool_))
        object.__setattr__(self, "body_mass", np.ascontiguousarray(self.body_mass, dtype=float))
        object.__setattr__(self, "below_mass", self.below @ self.body_mass)   # (m,) kg
        sizes = self.joint_subtree.sum(axis=1)
        object.__setattr__(self, "subtree_ptr", np.concatenate(([0], np.cumsum(sizes))).astype(np.int64))
        object.__setattr__(self, "subtree_idx", np.nonzero(self.joint_subtree)[1].astype(np.int64))

    @property
    def total_mass(self) -> float:
        return float(self.body_mass.sum())


def supported_mass_and_com(mm: MassModel, body_com: np.ndarray, in_contact: np.ndarray) -> tuple[float, np.ndarray]:
    """Mass M (kg) and COM c (3,) of the supported part: every body not below an in-contact sensor.

    Args:
        mm: mass model. body_com: (nb, 3) body centres of mass, m, at most :data:`checks.LENGTH`.
        in_contact: (m,) bool.
    """
    nb, m = len(mm.body_mass), len(mm.below)
    body_com = checks.array(body_com, (nb, 3), "body_com", checks.LENGTH)
    in_contact = checks.mask(in_contact, m, optional=False)
    com = np.empty(3)
    M = supported_mass_and_com_kernel(mm.body_mass, mm.below, in_contact, body_com, com)
    if not M > 0.0:
        raise ValueError("supported part has no mass: every body is below an in-contact sensor")
    return M, com


@njit(cache=True, error_model="numpy")
def supported_mass_and_com_kernel(body_mass, below, in_contact, body_com, com):  # pragma: no cover
    M = 0.0
    com[:] = 0.0
    for b in range(body_mass.shape[0]):
        carried = False
        for j in range(below.shape[0]):
            carried |= in_contact[j] and below[j, b]
        if not carried:
            M += body_mass[b]
            for k in range(3):
                com[k] += body_mass[b] * body_com[b, k]
    if M > 0.0:
        com /= M
    return M


def gravity_torque(mm: MassModel, anchors: np.ndarray, axes: np.ndarray, body_com: np.ndarray,
                   sensor_pos: np.ndarray, F: np.ndarray, T: np.ndarray, in_contact: np.ndarray,
                   gravity: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``tau_gc`` (n,), N·m, for every joint (Eq. 4 / 15, sign as in the module docstring).

    Args:
        mm: the robot's mass model.
        anchors, axes: (n, 3) joint anchor points (m) and unit axes, one frame.
        body_com: (nb, 3) body centres of mass, m, same frame.
        sensor_pos: (m, 3) sensor origins ``s_j``, m, same frame.
        F, T: (m, 3) estimated wrenches on the supported part at the sensors, N and N·m, same frame.
        in_contact: (m,) bool; sensors out of contact carry nothing and their below-sensor
            mass hangs from the joints above (open chain).
        gravity: (3,) gravity vector, m/s², same frame.
        out: optional buffer for the result, a writeable C-contiguous float64 (n,) array.

    Wrong shapes, non-finite values and values beyond the bounds of :mod:`propgc_env.checks`
    (positions :data:`~propgc_env.checks.LENGTH`, axes :data:`~propgc_env.checks.UNIT`,
    :data:`~propgc_env.checks.FORCE`, :data:`~propgc_env.checks.TORQUE`,
    :data:`~propgc_env.checks.GRAVITY`) raise ``ValueError`` naming the argument. (The backbone
    calls the compiled kernel directly, after :meth:`propgc_env.sim.Readout.check`.)

    Returns:
        (n,) joint torques; zero for joints below a sensor.
    """
    n, m = mm.joint_sensor.shape
    L = checks.LENGTH
    args = [checks.array(a, shape, name, bound) for a, shape, name, bound in (
        (anchors, (n, 3), "anchors", L), (axes, (n, 3), "axes", checks.UNIT),
        (body_com, (len(mm.body_mass), 3), "body_com", L), (sensor_pos, (m, 3), "sensor_pos", L),
        (F, (m, 3), "F", checks.FORCE), (T, (m, 3), "T", checks.TORQUE))]
    gravity = checks.array(gravity, (3,), "gravity", checks.GRAVITY)
    in_contact = checks.mask(in_contact, m, optional=False)
    out = np.empty(n) if out is None else checks.out_buffer("out", out, (n,))
    gravity_torque_kernel(mm.body_mass, mm.subtree_ptr, mm.subtree_idx, mm.joint_sensor, mm.below, mm.compensated,
                    *args, in_contact, gravity, out, *gravity_torque_work(m, len(mm.body_mass)))
    return out


@njit(cache=True, error_model="numpy")
def gravity_torque_work(m, nb):  # pragma: no cover - compiled
    """Fresh scratch of :func:`gravity_torque_kernel` for ``m`` sensors and ``nb`` bodies:
    ``(mc, below_m, below_mc, moment)`` (the one place their shapes are written)."""
    return np.empty((nb, 3)), np.empty(m), np.empty((m, 3)), np.empty((m, 3))


@njit(cache=True, error_model="numpy")
def gravity_torque_kernel(body_mass, subtree_ptr, subtree_idx, joint_sensor, below, compensated, anchors, axes,
                    body_com, sensor_pos, F, T, in_contact, g, out, mc, below_m, below_mc,
                    wrench_moment):  # pragma: no cover - compiled
    """:func:`gravity_torque` for checked inputs into ``out`` (each joint's distal bodies from
    :class:`MassModel`'s ``subtree_ptr``, ``subtree_idx``, in increasing order), with the scratch ``mc`` (nb, 3), kg m,
    ``below_m`` (m,), kg, ``below_mc`` (m, 3), kg m, and ``wrench_moment`` (m, 3), N·m
    (:func:`gravity_torque_work`; overwritten: the kernel allocates nothing)."""
    n, m = joint_sensor.shape
    nb = body_mass.shape[0]
    # Moments of the gravity of all bodies and of the sensor wrenches about the origin, and
    # the part of each that lies below an in-contact sensor.
    for b in range(nb):                            # mc: m_b * c_b
        for k in range(3):
            mc[b, k] = body_mass[b] * body_com[b, k]
    below_m[:] = 0.0
    below_mc[:] = 0.0
    wrench_moment[:] = 0.0                         # s_j x F_j + T_j
    for j in range(m):
        if in_contact[j]:
            for b in range(nb):
                if below[j, b]:
                    below_m[j] += body_mass[b]
                    for k in range(3):
                        below_mc[j, k] += mc[b, k]
            s, f = sensor_pos[j], F[j]
            wrench_moment[j, 0] = s[1] * f[2] - s[2] * f[1] + T[j, 0]
            wrench_moment[j, 1] = s[2] * f[0] - s[0] * f[2] + T[j, 1]
            wrench_moment[j, 2] = s[0] * f[1] - s[1] * f[0] + T[j, 2]
    for i in range(n):
        if not compensated[i]:
            out[i] = 0.0
            continue
        # mass m_above and first moment mc_above distal of joint i, not below a loaded sensor;
        # F_sum, M_sum: the in-contact sensor wrenches distal of joint i
        m_above = 0.0
        c0 = c1 = c2 = 0.0
        for p in range(subtree_ptr[i], subtree_ptr[i + 1]):
            b = subtree_idx[p]
            m_above += body_mass[b]
            c0 += mc[b, 0]
            c1 += mc[b, 1]
            c2 += mc[b, 2]
        f0 = f1 = f2 = n0 = n1 = n2 = 0.0
        for j in range(m):
            if in_contact[j] and joint_sensor[i, j]:
                m_above -= below_m[j]
                c0 -= below_mc[j, 0]
                c1 -= below_mc[j, 1]
                c2 -= below_mc[j, 2]
                f0 += F[j, 0]
                f1 += F[j, 1]
                f2 += F[j, 2]
                n0 += wrench_moment[j, 0]
                n1 += wrench_moment[j, 1]
                n2 += wrench_moment[j, 2]
        # moment about p: M_sum - p x F_sum + (mc_above - m_above p) x g, projected on a
        p0, p1, p2 = anchors[i, 0], anchors[i, 1], anchors[i, 2]
        l0, l1, l2 = c0 - m_above * p0, c1 - m_above * p1, c2 - m_above * p2
        mom0 = n0 - (p1 * f2 - p2 * f1) + l1 * g[2] - l2 * g[1]
        mom1 = n1 - (p2 * f0 - p0 * f2) + l2 * g[0] - l0 * g[2]
        mom2 = n2 - (p0 * f1 - p1 * f0) + l0 * g[1] - l1 * g[0]
        out[i] = -(axes[i, 0] * mom0 + axes[i, 1] * mom1 + axes[i, 2] * mom2)
