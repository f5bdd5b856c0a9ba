"""Joint impedance control (paper Eq. 1) and the motor torque command (Eq. 3).

All arrays are per actuated joint, shape ``(n,)``, in MuJoCo's positive joint direction:
angles in rad, velocities in rad/s, torques in N·m, stiffness ``kp`` in N·m/rad and damping
``kd`` in N·m·s/rad.

Sign convention: ``tau_imp = -kp (q - q_des) - kd (qd - qd_des)`` is the restoring torque the
motor applies. The paper's Eq. 1 writes ``tau_imp = D_d (qd - qd_d) + K_d (q - q_d)``, the
torque the joint feels from the environment, i.e. the same quantity with the opposite sign.

The paper's experiments run stiff position control on some joints and impedance on others
(Sec. III-C: hips at K = 100 N·m/rad, D = 5 N·m·s/rad, all else stiff). Both are the same
law with different per-joint gains; :mod:`propgc_env.gains` builds those gain vectors.

:func:`impedance_torque` and :func:`motor_torque` check their inputs like every public
function (shapes, NaN and inf, negative gains or limits, the ``out`` buffer: ``ValueError``
naming the argument) and accept an ``out`` buffer to avoid allocations. (The env does not call
them per physics step: its impedance is MuJoCo's affine actuators.)
"""

from __future__ import annotations

import numpy as np

from . import checks


def _per_joint(name: str, value, n: int, low: float = -checks.FLOAT_MAX,
               high: float = checks.FLOAT_MAX) -> np.ndarray:
    """``value`` as a float scalar or ``(n,)`` array with every entry in ``[low, high]`` (by
    default: finite); else ValueError naming it."""
    arr = checks.as_float(value, name)
    if arr.ndim and arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or of shape ({n},), got shape {arr.shape}")
    if not checks.within(arr, low, high):
        need = (f">= {low:g} (inf: unlimited)" if high > checks.FLOAT_MAX
                else "finite" + (f" and >= {low:g}" if low > -checks.FLOAT_MAX else ""))
        bad = arr[~((arr >= low) & (arr <= high))] if arr.ndim else arr.ravel()
        raise ValueError(f"{name} must be {need}, got {bad[:3].tolist()}{' ...' if bad.size > 3 else ''}")
    return arr


def impedance_torque(q, qd, q_des, qd_des, kp, kd, out: np.ndarray | None = None) -> np.ndarray:
    """Restoring impedance torque ``tau_imp = -kp (q - q_des) - kd (qd - qd_des)``.

    Args:
        q: joint angle, shape ``(n,)``, rad. q_des: its set point, shape ``(n,)`` (or scalar), rad.
        qd, qd_des: joint velocity and its set point, shape ``(n,)`` (or scalar), rad/s.
        kp: stiffness, shape ``(n,)`` (or scalar), N·m/rad, >= 0.
        kd: damping, shape ``(n,)`` (or scalar), N·m·s/rad, >= 0.
        out: optional buffer to write the result into, a writeable C-contiguous float64 ``(n,)``
            array.

    Every input finite; a wrong shape, NaN, inf, a negative gain or a result that overflows
    raises ``ValueError`` naming the argument.

    Returns:
        ``tau_imp``, shape ``(n,)``, N·m, positive along MuJoCo's joint axis. This is minus
        the paper's Eq. 1 (see the module docstring).
    """
    q = checks.as_float(q, "q")
    if q.ndim != 1:
        raise ValueError(f"q must have shape (n,), got {q.shape}")
    n = len(q)
    q = _per_joint("q", q, n)
    q_des, qd, qd_des = (_per_joint(name, v, n) for name, v in (("q_des", q_des), ("qd", qd), ("qd_des", qd_des)))
    kp, kd = _per_joint("kp", kp, n, low=0.0), _per_joint("kd", kd, n, low=0.0)
    if out is not None:
        checks.out_buffer("out", out, (n,))
    return _finite_result("tau_imp", impedance_unchecked(q, qd, q_des, qd_des, kp, kd, out),
                          "kp, kd or the set-point errors")


def impedance_unchecked(q, qd, q_des, qd_des, kp, kd, out: np.ndarray | None = None) -> np.ndarray:
    """:func:`impedance_torque`'s arithmetic (the same operations, so the same bits) without its
    input checks, for a hot loop whose gains and set points are checked already: float arrays of
    shape ``(n,)`` (or scalars where :func:`impedance_torque` takes them). The result is not
    checked: it is not finite when an input is not (the caller checks, and calls
    :func:`impedance_torque` for the error naming the input)."""
    out = np.subtract(q_des, q, out=out, dtype=float)
    out *= kp
    out += kd * np.subtract(qd_des, qd)
    return out


def motor_torque(tau_imp, tau_gc, limit, out: np.ndarray | None = None) -> np.ndarray:
    """Motor torque command ``tau_m = clip(tau_imp + tau_gc, -limit, limit)`` (Eq. 3).

    Args:
        tau_imp: impedance torque from :func:`impedance_torque`, shape ``(n,)``, N·m.
        tau_gc: gravity compensation torque, shape ``(n,)`` (or scalar), N·m, same sign convention.
        limit: torque limit per joint, >= 0, shape ``(n,)`` (or scalar), N·m; ``inf`` means
            unlimited.
        out: optional buffer to write the result into, a writeable C-contiguous float64 ``(n,)``
            array.

    A wrong shape, NaN or inf torques, a NaN or negative limit, or a sum that overflows raises
    ``ValueError`` naming the argument.

    Returns:
        ``tau_m``, shape ``(n,)``, N·m.
    """
    tau_imp = checks.as_float(tau_imp, "tau_imp")
    if tau_imp.ndim != 1:
        raise ValueError(f"tau_imp must have shape (n,), got {tau_imp.shape}")
    n = len(tau_imp)
    tau_imp, tau_gc = _per_joint("tau_imp", tau_imp, n), _per_joint("tau_gc", tau_gc, n)
    limit = _per_joint("limit", limit, n, low=0.0, high=np.inf)
    if out is not None:
        checks.out_buffer("out", out, (n,))
    out = _finite_result("tau_imp + tau_gc", np.add(tau_imp, tau_gc, out=out, dtype=float), "tau_imp or tau_gc")
    return np.clip(out, np.negative(limit), limit, out=out)


def _finite_result(name: str, value: np.ndarray, inputs: str) -> np.ndarray:
    """``value`` if finite, else ValueError: finite inputs whose result overflowed."""
    if not checks.within(value, -checks.FLOAT_MAX, checks.FLOAT_MAX):
        raise ValueError(f"{name} overflows (not finite): {inputs} too large")
    return value
