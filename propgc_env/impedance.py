"""Joint impedance control (paper Eq. 1) and the motor torque command (Eq. 3).

All arrays are per actuated joint, shape ``(n,)``, in MuJoCo's positive joint direction:
angles in rad, velocities in rad/s, torques in N·m, stiffness ``kp`` in N·m/rad and damping
``kd`` in N·m·s/rad.

Sign convention: ``tau_imp = -kp (q - q_des) - kd (qd - qd_des)`` is the restoring torque the
motor applies. The paper's Eq. 1 writes ``tau_imp = D_d (qd - qd_d) + K_d (q - q_d)``, the
torque the joint feels from the environment, i.e. the same quantity with the opposite sign.

The paper's experiments run stiff position control on some joints and impedance on others
(Sec. III-C: hips at K = 100 N·m/rad, D = 5 N·m·s/rad, all else stiff). Both are the same
law with different per-joint gains; :func:`gains_for_modes` builds that gain vector.

:func:`impedance_torque` and :func:`motor_torque` run at 1 kHz inside RL loops: they do no
validation beyond numpy's broadcasting and accept an ``out`` buffer to avoid allocations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _gain(name: str, value) -> np.ndarray:
    """Return ``value`` as a read-only finite, non-negative float vector, else ValueError."""
    arr = np.array(value, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array of shape (n,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    if np.any(arr < 0):
        raise ValueError(f"{name} must be non-negative, got {arr}")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class ImpedanceGains:
    """Per-joint impedance gains.

    Attributes:
        kp: stiffness, shape ``(n,)``, N·m/rad, finite and >= 0.
        kd: damping, shape ``(n,)``, N·m·s/rad, finite and >= 0.

    Both are stored as read-only float copies; a shape mismatch, NaN, inf or a negative
    entry raises ValueError naming the field.
    """

    kp: np.ndarray
    kd: np.ndarray

    def __post_init__(self) -> None:
        kp = _gain("kp", self.kp)
        kd = _gain("kd", self.kd)
        if kp.shape != kd.shape:
            raise ValueError(f"kp and kd must have the same shape, got {kp.shape} and {kd.shape}")
        object.__setattr__(self, "kp", kp)
        object.__setattr__(self, "kd", kd)


def impedance_torque(q, qd, q_des, qd_des, kp, kd, out: np.ndarray | None = None) -> np.ndarray:
    """Restoring impedance torque ``tau_imp = -kp (q - q_des) - kd (qd - qd_des)``.

    Args:
        q, q_des: joint angle and its set point, shape ``(n,)``, rad.
        qd, qd_des: joint velocity and its set point, shape ``(n,)``, rad/s.
        kp: stiffness, shape ``(n,)`` (or scalar), N·m/rad.
        kd: damping, shape ``(n,)`` (or scalar), N·m·s/rad.
        out: optional float buffer of shape ``(n,)`` to write the result into.

    Returns:
        ``tau_imp``, shape ``(n,)``, N·m, positive along MuJoCo's joint axis. This is minus
        the paper's Eq. 1 (see the module docstring).
    """
    out = np.subtract(q_des, q, out=out, dtype=float)
    out *= kp
    out += kd * np.subtract(qd_des, qd)
    return out


def motor_torque(tau_imp, tau_gc, limit, out: np.ndarray | None = None) -> np.ndarray:
    """Motor torque command ``tau_m = clip(tau_imp + tau_gc, -limit, limit)`` (Eq. 3).

    Args:
        tau_imp: impedance torque from :func:`impedance_torque`, shape ``(n,)``, N·m.
        tau_gc: gravity compensation torque, shape ``(n,)``, N·m, same sign convention.
        limit: positive torque limit per joint, shape ``(n,)`` (or scalar), N·m; ``inf``
            means unlimited.
        out: optional float buffer of shape ``(n,)`` to write the result into.

    Returns:
        ``tau_m``, shape ``(n,)``, N·m.
    """
    out = np.add(tau_imp, tau_gc, out=out, dtype=float)
    return np.clip(out, np.negative(limit), limit, out=out)


def gains_for_modes(
    stiff: ImpedanceGains, compliant: ImpedanceGains, compliant_mask
) -> ImpedanceGains:
    """Pick, per joint, the compliant gains where ``compliant_mask`` is True, else the stiff ones.

    Args:
        stiff: gains of the position-controlled joints, shape ``(n,)``.
        compliant: gains of the impedance-controlled joints, shape ``(n,)``.
        compliant_mask: boolean array, shape ``(n,)``.

    Returns:
        ImpedanceGains of shape ``(n,)``.

    Raises:
        ValueError: if the shapes differ or the mask is not boolean.
    """
    mask = np.asarray(compliant_mask)
    if mask.dtype != bool:
        raise ValueError(f"compliant_mask must be a boolean array, got dtype {mask.dtype}")
    if not (mask.shape == stiff.kp.shape == compliant.kp.shape):
        raise ValueError(
            "compliant_mask, stiff and compliant must have the same shape (n,), got "
            f"{mask.shape}, {stiff.kp.shape} and {compliant.kp.shape}"
        )
    return ImpedanceGains(
        kp=np.where(mask, compliant.kp, stiff.kp), kd=np.where(mask, compliant.kd, stiff.kd)
    )
