"""Which limbs are in contact, and which readings are plausible: the backbone's contact rule
(:class:`ContactDetector`, the pseudo-unilateral rule at the end of Sec. II-C, with hysteresis)
and its implausible-reading test (:func:`implausible`). Pure numpy (compiled kernels); readings
in the base frame as in :mod:`propgc_env.estimation`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import checks
from .frames import up_load


class ContactDetector:
    """Pseudo-unilateral contact rule (end of Sec. II-C) with hysteresis.

    A limb is in contact when its sensor force opposing gravity, ``F_j . up`` (N), rises above
    ``on_force``; it leaves contact when that force falls below ``off_force``. A foot pushing
    up on something (force along gravity) is never in contact. Non-finite readings keep the
    previous state.

    Args:
        n_limbs: m >= 1, the number of limbs (rows of every reading).
        on_force, off_force: thresholds, N, ``0 <= off_force <= on_force < inf``.
    """

    def __init__(self, n_limbs: int, on_force: float = 20.0, off_force: float = 10.0):
        if isinstance(n_limbs, bool) or not isinstance(n_limbs, (int, np.integer)) or n_limbs < 1:
            raise ValueError(f"n_limbs must be an integer >= 1, got {n_limbs!r}")
        if not (0.0 <= off_force <= on_force and math.isfinite(on_force)):
            raise ValueError(f"need 0 <= off_force <= on_force < inf, got {off_force}, {on_force}")
        self.on_force, self.off_force = float(on_force), float(off_force)
        self._state = np.zeros(int(n_limbs), dtype=bool)

    @property
    def state(self) -> np.ndarray:
        """(m,) bool, the current contact mask (the detector's own buffer; :meth:`reset` sets it)."""
        return self._state

    def reset(self, in_contact: np.ndarray | None = None) -> None:
        """Clear the state (no contact) or set it to ``in_contact``, an (m,) bool mask."""
        self._state[:] = False if in_contact is None else checks.mask(in_contact, len(self._state))

    def update(self, F_s: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """New (m,) contact mask from (m, 3) sensor forces (N; NaN rows keep their state) and the
        (3,) gravity vector (m/s², the readings' frame, finite, non-zero, at most
        :data:`checks.GRAVITY`)."""
        F_s = checks.as_float(F_s, "F_s")
        if F_s.shape != (len(self._state), 3):
            raise ValueError(f"F_s must have shape ({len(self._state)}, 3), got {F_s.shape}")
        contact_update_kernel(F_s, checks.gravity(gravity), self._state, self.on_force, self.off_force)
        return self._state.copy()


@njit(cache=True, error_model="numpy")
def contact_update_kernel(F_s, gravity, state, on_force, off_force):  # pragma: no cover - compiled
    for j in range(F_s.shape[0]):
        load = up_load(F_s[j], gravity)
        if load > on_force:          # NaN compares False both ways: the state is kept
            state[j] = True
        elif load < off_force:
            state[j] = False


DEFAULT_OVERLOAD = 2.0
"""Default ``overload`` of :func:`implausible`: one limb reading more than twice the robot's
weight is not a reading of this robot standing."""


def implausible(F_s: np.ndarray, T_s: np.ndarray, weight: float, force_limit=math.inf,
                torque_limit=math.inf, overload: float = DEFAULT_OVERLOAD) -> np.ndarray:
    """(m,) bool: the limbs whose reading cannot be a reading of this robot's load.

    A limb is implausible when its sensor reads exactly zero on all six axes (a dead or
    disconnected sensor: a lifted foot reads the weight of what hangs below the sensor, never
    an exact zero), when a component reaches the sensor's range (``force_limit`` N,
    ``torque_limit`` N·m: saturated), or when its force exceeds ``overload`` times the robot's
    ``weight`` (N). The backbone replaces such a limb's reading by the model's lever-rule
    wrench for it (:func:`model_only`) and counts the limb in contact.

    Args:
        F_s, T_s: (m, 3) readings, N and N·m (any frame). weight: M g of the model, N, > 0.
        force_limit, torque_limit: the sensors' ranges, scalars or (m,) per sensor (inf:
            unknown, the rule is off).
        overload: the force bound as a multiple of ``weight``, > 0.
    """
    F_s, T_s, _ = checks.wrenches(F_s, T_s, None)
    max_force = checks.positive("weight", weight) * checks.positive("overload", overload)
    f_lim = sensor_limits(force_limit, len(F_s), "force_limit")
    t_lim = sensor_limits(torque_limit, len(F_s), "torque_limit")
    flags = np.zeros(len(F_s), dtype=bool)
    implausible_kernel(F_s, T_s, float(max_force), f_lim, t_lim, flags)
    return flags


def sensor_limits(value, m: int, name: str) -> np.ndarray:
    """(m,) float: a sensor range given as a scalar or per sensor, each > 0 (inf allowed)."""
    try:
        out = np.broadcast_to(np.asarray(value, dtype=float), (m,)).copy()
    except (TypeError, ValueError):
        out = None
    if out is None or not (out > 0).all():                     # NaN compares False
        raise ValueError(f"{name} must be > 0 (inf: unknown), a scalar or ({m},), got {value!r}")
    return out


@njit(cache=True, error_model="numpy")
def implausible_kernel(F_s, T_s, max_force, force_limit, torque_limit, flags):  # pragma: no cover - compiled
    """:func:`implausible` into ``flags`` (``max_force = overload * weight``)."""
    for j in range(F_s.shape[0]):
        zero = True
        saturated = False
        norm2 = 0.0
        for k in range(3):
            zero = zero and F_s[j, k] == 0.0 and T_s[j, k] == 0.0
            saturated = saturated or abs(F_s[j, k]) >= force_limit[j] or abs(T_s[j, k]) >= torque_limit[j]
            norm2 += F_s[j, k] * F_s[j, k]
        flags[j] = zero or saturated or norm2 > max_force * max_force
