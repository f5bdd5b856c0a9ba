"""The policy observation of ``HumanoidBalance`` (every version), in one compiled call per env step.

The layout and scales are the manual's Observation table (the class docstring of
:class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv`); this module holds the scales and
the kernel that fills the vector from MuJoCo's arrays and the backbone's buffers, so an env step
builds its observation without a :class:`~propgc_env.sim.Readout` or a chain of small numpy
calls (the speed target of issue 4).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..frames import to_base

VEL_SCALE = 0.1
"""Joint velocities enter the observation times this (rad/s -> O(1))."""

TORQUE_LENGTH = 0.1
"""Sensor torques enter the observation divided by weight x this length, m (a foot's size)."""

OBS_CLIP = 100.0
"""Every observation entry (scaled as in the manual) is clipped to [-OBS_CLIP, OBS_CLIP]."""

STANDARD_GRAVITY = 9.81
"""The accelerometer enters divided by this, m/s²."""


@njit(cache=True, error_model="numpy", nogil=True)
def observation(qpos, qvel, qpos_ids, dof_ids, q_nom, xmat, base, gravity, gyro_src, gyro_idx,
                acc_src, acc_idx, F, T, weight, tau_gc, inv_limit, action, noise_std, noise,
                out):  # pragma: no cover - compiled
    """Fill ``out`` (n_obs,) float32 with the observation, in the manual's order and scales.

    Args:
        qpos, qvel: MuJoCo's ``qpos`` and ``qvel``; ``qpos_ids``, ``dof_ids`` (n,): the
            controlled joints'; ``q_nom`` (n,): nominal posture, rad.
        xmat, base: MuJoCo's ``xmat`` and the base body id (for the base-frame gravity).
        gravity: (3,) world gravity, m/s² (the no-accelerometer fallback reads its static
            specific force, ``-R^T g``).
        gyro_src, gyro_idx: the array holding the angular velocity (``sensordata`` of a base
            gyro, else ``qvel`` of the free joint) and its 3 indices, rad/s, base frame.
        acc_src, acc_idx: ``sensordata`` and the 3 accelerometer indices; ``acc_idx`` empty when
            the base has no accelerometer.
        F, T: (m, 3) the backbone's faulted, held readings, base frame, N and N·m.
        weight: M g of the controller's model, N.
        tau_gc: (n,) the held compensation, N·m; ``inv_limit`` (n,): 1 / torque limit.
        action: (n_a,) the current action (the next step's ``prev_action``).
        noise_std, noise: (n_obs,) noise standard deviation in observation units and a standard
            normal draw; ``noise_std`` empty: no noise.
    """
    n, m = qpos_ids.shape[0], F.shape[0]
    R = xmat[base].reshape(3, 3)
    for i in range(n):
        out[i] = qpos[qpos_ids[i]] - q_nom[i]
        out[n + i] = qvel[dof_ids[i]] * VEL_SCALE
    i = 2 * n
    for k in range(3):                            # base-frame unit gravity: R^T [0, 0, -1]
        out[i + k] = -R[2, k]
    i += 3
    for k in range(3):
        out[i + k] = gyro_src[gyro_idx[k]]
    i += 3
    g_base = to_base(R, gravity, np.empty(3))
    for k in range(3):
        if acc_idx.shape[0]:
            out[i + k] = acc_src[acc_idx[k]] / STANDARD_GRAVITY
        else:                                     # the static specific force, -R^T g
            out[i + k] = -g_base[k] / STANDARD_GRAVITY
    i += 3
    for j in range(m):
        for k in range(3):
            out[i + 3 * j + k] = F[j, k] / weight
            out[i + 3 * m + 3 * j + k] = T[j, k] / (weight * TORQUE_LENGTH)
    i += 6 * m
    for k in range(n):
        out[i + k] = tau_gc[k] * inv_limit[k]
    i += n
    for k in range(action.shape[0]):
        out[i + k] = action[k]
    for k in range(out.shape[0]):
        v = out[k]
        if noise_std.shape[0]:
            v = np.float32(v + noise_std[k] * noise[k])
        out[k] = min(max(v, -OBS_CLIP), OBS_CLIP)
