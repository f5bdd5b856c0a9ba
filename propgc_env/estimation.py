"""Contact-wrench estimators: direct (Eq. 5), proportional (Eqs. 6-14, 16-17), model-only.

Pure numpy: arrays in, arrays out, no MuJoCo. The optimisation baseline lives in
:mod:`propgc_env.optimisation` (it needs a QP solver and the sole geometry).

Conventions, for every function here (and every module that takes wrenches):

* ``m`` contact limbs, each with a 6-axis F/T sensor. ``F_s``, ``T_s`` are ``(m, 3)`` arrays: the
  force (N) and torque (N·m, about the sensor origin) that the **supported part** (everything
  above the sensors) receives through sensor ``j``. In static balance
  ``sum_j F_j + M g = 0`` (Eq. 8) and ``sum_j (T_j + r_j x F_j) = 0`` (Eq. 11).
* Every vector is expressed in one frame, the robot's base frame in the paper. The
  proportional split works per axis, so the frame matters: pass base-frame arrays.
* ``gravity`` is the gravity acceleration vector (m/s², ``[0, 0, -9.81]`` in the world) in that
  frame; ``com_to_sensor`` is ``r_j = s_j - c``, m, from the supported part's centre of mass to
  each sensor origin.
* ``in_contact`` is an ``(m,)`` bool mask. A limb not in contact gets a zero wrench and its
  below-sensor mass must be counted in the supported part (see :mod:`compensation`).

Non-finite or wrongly shaped inputs, and inputs beyond the physical bounds of
:mod:`propgc_env.checks` (masses, gravity, lengths, forces, torques), raise ``ValueError``
naming the argument; the outputs are always finite.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import checks
from .frames import up_load

E_HAT = np.full(3, 1.0 / math.sqrt(3.0))
"""The unit vector [1, 1, 1]/sqrt(3) that Eq. 16 rotates the sensor sums onto."""

DEFAULT_MIN_RATIO = 0.02
"""Default ``min_ratio`` of :func:`proportional`: below it an axis blends to the load-share split."""

MIN_RATIO_FLOOR = 1e-6
"""Smallest ``min_ratio``: the split amplifies a resultant at most ``1 + 1/min_ratio`` times."""


def direct(F_s: np.ndarray, T_s: np.ndarray, in_contact: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Direct sensor method (Eq. 5): the estimate is the sensor reading itself.

    Args:
        F_s, T_s: (m, 3) sensor force (N) and torque (N·m) on the supported part.
        in_contact: optional (m,) mask; limbs not in contact get a zero wrench.

    Returns:
        (F, T): (m, 3) copies of the readings (zeroed where not in contact).
    """
    F_s, T_s, mask = checks.wrenches(F_s, T_s, in_contact)
    return F_s * mask[:, None], T_s * mask[:, None]


def rotation_onto_e_hat(phi: np.ndarray) -> np.ndarray:
    """Smallest rotation R with ``R @ phi == |phi| * E_HAT`` (Eqs. 16-17, made unambiguous).

    The axis is along ``phi x e_hat`` as in Eq. 16; the angle is ``atan2(|phi x e|, phi . e)``,
    which covers angles above 90° without Eq. 16's ``sgn`` device. Eq. 17 as printed is the
    transpose of the usual axis-angle matrix; this function is defined by what R must do.

    Edge cases: ``phi ~ 0`` (norm <= 1e-12) gives the identity; ``phi`` antiparallel to
    ``e_hat`` gives the half-turn about the axis ``[1, -1, 0]/sqrt(2)`` (perpendicular to e_hat).

    Args:
        phi: (3,) finite vector, any unit, entries at most 1e150 in magnitude (its squared
            norm must not overflow).

    Returns:
        (3, 3) rotation matrix.
    """
    R = np.empty((3, 3))
    _rotation_onto_e_hat(checks.array(phi, (3,), "phi", _PHI_BOUND), R)
    return R


@njit(cache=True, error_model="numpy")
def _rotation_onto_e_hat(phi, R):  # pragma: no cover - compiled
    x, y, z = phi[0], phi[1], phi[2]
    norm = math.sqrt(x * x + y * y + z * z)
    for a in range(3):
        for b in range(3):
            R[a, b] = 1.0 if a == b else 0.0
    if not norm > 1e-12:
        return
    e = 1.0 / math.sqrt(3.0)
    # k = (phi / |phi|) x e_hat = sin(theta) * axis;  c = cos(theta)
    kx, ky, kz = (y - z) * e / norm, (z - x) * e / norm, (x - y) * e / norm
    c = (x + y + z) * e / norm
    s2 = kx * kx + ky * ky + kz * kz
    if s2 < 1e-24:
        if c < 0.0:   # antiparallel: half-turn about n = [1, -1, 0]/sqrt(2), R = 2 n n^T - I
            R[0, 0], R[0, 1], R[1, 0], R[1, 1], R[2, 2] = 0.0, -1.0, -1.0, 0.0, -1.0
        return
    # Rodrigues with the unnormalised axis k: R = I + [k]x + [k]x^2 (1 - c) / s^2
    f = (1.0 - c) / s2
    R[0, 0] = 1.0 - f * (ky * ky + kz * kz)
    R[1, 1] = 1.0 - f * (kx * kx + kz * kz)
    R[2, 2] = 1.0 - f * (kx * kx + ky * ky)
    R[0, 1] = -kz + f * kx * ky
    R[1, 0] = kz + f * kx * ky
    R[0, 2] = ky + f * kx * kz
    R[2, 0] = -ky + f * kx * kz
    R[1, 2] = -kx + f * ky * kz
    R[2, 1] = kx + f * ky * kz


def load_shares(F_s: np.ndarray, gravity: np.ndarray, in_contact: np.ndarray) -> np.ndarray:
    """Each limb's share of the load opposing gravity: (m,) weights >= 0 summing to 1.

    The share of limb j is ``max(F_j . up, 0) / sum``, ``up = -gravity/|gravity|``, over the limbs
    in contact; equal shares when none carries load; all zeros when none is in contact.
    ``F_s`` (m, 3), N; ``gravity`` (3,), m/s²; ``in_contact`` (m,) bool.
    """
    F_s, _, mask = checks.wrenches(F_s, np.zeros_like(F_s), in_contact)
    w = np.empty(len(F_s))
    _load_shares(F_s, checks.gravity(gravity), mask, w)
    return w


@njit(cache=True, error_model="numpy")
def _load_shares(F_s, gravity, mask, w):  # pragma: no cover - compiled
    total, n = 0.0, 0
    for j in range(F_s.shape[0]):
        load = up_load(F_s[j], gravity)
        w[j] = max(load, 0.0) if mask[j] else 0.0
        total += w[j]
        n += mask[j]
    for j in range(F_s.shape[0]):
        if total > 0.0:
            w[j] /= total
        else:
            w[j] = (1.0 / n) if (mask[j] and n > 0) else 0.0


@njit(cache=True, error_model="numpy")
def _proportional_split(W_s, total, shares, mask, min_ratio, out):  # pragma: no cover - compiled
    """Split the resultant ``total`` (3,) over the limbs in proportion to the readings ``W_s``.

    Eq. 6: rotate the readings by R (Eqs. 16-17) so their sum lies along e_hat. Eq. 7:
    ``alpha_jk = W_jk / sum_j |W_jk|``. Eq. 9: ``W_tot_k = total_k / |sum_j alpha_jk|``.
    Eq. 10: ``W_j = R^T (alpha_j * W_tot)``. Writes (m, 3) into ``out``.

    Fallback: ``d_k = sum_j alpha_jk`` (Eq. 9's denominator; > 0 after the rotation unless the
    readings sum to zero). Where ``d_k < min_ratio`` the axis blends linearly towards the
    ``shares`` split, reaching it at ``d_k <= 0``. Both parts sum to ``total_k``, so the balance
    holds exactly and ``|W_jk| <= |total_k| (1 + 1/min_ratio)``: never a division by ~0.
    """
    m = W_s.shape[0]
    phi = np.zeros(3)
    for j in range(m):
        if mask[j]:
            for k in range(3):
                phi[k] += W_s[j, k]
    R = np.empty((3, 3))
    _rotation_onto_e_hat(phi, R)
    W_rot = np.zeros((m, 3))                          # R W_j
    total_rot = np.zeros(3)                           # R total
    for a in range(3):
        for b in range(3):
            total_rot[a] += R[a, b] * total[b]
            for j in range(m):
                if mask[j]:
                    W_rot[j, a] += R[a, b] * W_s[j, b]
    split = np.empty((m, 3))
    for k in range(3):
        abs_sum = 0.0
        for j in range(m):
            abs_sum += abs(W_rot[j, k])
        d = 0.0
        if abs_sum > 0.0:
            for j in range(m):
                d += W_rot[j, k] / abs_sum
        lam = min(max(d / min_ratio, 0.0), 1.0)
        for j in range(m):
            alpha = W_rot[j, k] / abs_sum if abs_sum > 0.0 else 0.0
            prop = alpha / d if lam > 0.0 else 0.0
            split[j, k] = (lam * prop + (1.0 - lam) * shares[j]) * total_rot[k]
    for j in range(m):                                # R^T split_j
        for b in range(3):
            out[j, b] = R[0, b] * split[j, 0] + R[1, b] * split[j, 1] + R[2, b] * split[j, 2]


@njit(cache=True, error_model="numpy")
def _proportional(F_s, T_s, mass, gravity, r, mask, min_ratio, F_p, T_p):  # pragma: no cover
    """Eqs. 6-14 for finite inputs, writing (m, 3) ``F_p`` and ``T_p`` (see :func:`proportional`)."""
    m = F_s.shape[0]
    shares = np.empty(m)
    _load_shares(F_s, gravity, mask, shares)
    _proportional_split(F_s, -mass * gravity, shares, mask, min_ratio, F_p)
    T_diff = np.zeros(3)                                  # Eq. 12: -sum_j r_j x F_j^p
    for j in range(m):
        T_diff[0] -= r[j, 1] * F_p[j, 2] - r[j, 2] * F_p[j, 1]
        T_diff[1] -= r[j, 2] * F_p[j, 0] - r[j, 0] * F_p[j, 2]
        T_diff[2] -= r[j, 0] * F_p[j, 1] - r[j, 1] * F_p[j, 0]
    _proportional_split(T_s, T_diff, shares, mask, min_ratio, T_p)


def proportional(F_s: np.ndarray, T_s: np.ndarray, supported_mass: float, gravity: np.ndarray,
                 com_to_sensor: np.ndarray, in_contact: np.ndarray | None = None,
                 mass_scale: float = 1.0, min_ratio: float = DEFAULT_MIN_RATIO,
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Proportional method (Eqs. 6-14 with the rotations of Eqs. 16-17).

    Forces: the model's resultant ``-mass_scale * M g`` (Eq. 8) is split over the limbs in the
    proportions the force sensors show (Eqs. 7, 9, 10, in the frame ``R^f`` that puts the
    sensor sum along e_hat). Torques: the resultant that Eq. 11 requires,
    ``-sum_j r_j x F_j^p`` (Eq. 12), is split in the proportions the torque sensors show
    (Eqs. 13-14, in the frame ``R^t``). A common scale on all sensors cancels out.

    Args:
        F_s, T_s: (m, 3) sensor readings, N and N·m, on the supported part, base frame, at most
            :data:`checks.FORCE` and :data:`checks.TORQUE` in magnitude.
        supported_mass: M, kg, the mass above the in-contact sensors (model value).
        gravity: (3,) gravity vector, m/s², base frame, at most :data:`checks.GRAVITY`.
        com_to_sensor: (m, 3) ``r_j = s_j - c``, m, base frame, at most :data:`checks.LENGTH`.
        in_contact: optional (m,) bool; default all in contact. Limbs out of contact get zero.
        mass_scale: multiplies M (the start-up ramp of Sec. III-C, see :func:`startup_mass_scale`);
            ``mass_scale * M`` at most :data:`checks.MASS`.
        min_ratio: per-axis denominator ``|sum_j alpha_jk|`` below which the split blends towards
            the load shares (:func:`load_shares`) instead of dividing by a vanishing number;
            at least :data:`MIN_RATIO_FLOOR`.

    Returns:
        (F_p, T_p): (m, 3) estimated wrenches on the supported part, base frame, satisfying
        Eq. 8 and Eq. 11 exactly. All zeros when no limb is in contact.
    """
    F_s, T_s, mask, mass, gravity, r, min_ratio = _check_proportional(
        F_s, T_s, supported_mass, gravity, com_to_sensor, in_contact, mass_scale, min_ratio)
    F_p, T_p = np.zeros_like(F_s), np.zeros_like(T_s)
    _proportional(F_s, T_s, mass, gravity, r, mask, min_ratio, F_p, T_p)
    return F_p, T_p


def _check_proportional(F_s, T_s, supported_mass, gravity, com_to_sensor, in_contact, mass_scale, min_ratio):
    """The inputs of :func:`proportional` (and :func:`proportional_blend`), checked:
    ``(F_s, T_s, mask, mass_scale * supported_mass, gravity, r, min_ratio)``."""
    F_s, T_s, mask = checks.wrenches(F_s, T_s, in_contact)
    gravity = checks.gravity(gravity)
    r = checks.array(com_to_sensor, F_s.shape, "com_to_sensor", checks.LENGTH)
    supported_mass = checks.at_most("supported_mass", supported_mass, checks.MASS)
    mass = checks.at_most("mass_scale * supported_mass", checks.non_negative("mass_scale", mass_scale)
                          * supported_mass, checks.MASS)
    return F_s, T_s, mask, float(mass), gravity, r, checks.at_least("min_ratio", min_ratio, MIN_RATIO_FLOOR)


DEFAULT_BLEND_WEIGHT = 0.5
"""Default weight of the proportional part in :func:`proportional_blend` (see
``docs/reproduction.md``, Stability: chosen from the closed-loop analysis)."""


def proportional_blend(F_s: np.ndarray, T_s: np.ndarray, supported_mass: float, gravity: np.ndarray,
                       com_to_sensor: np.ndarray, in_contact: np.ndarray | None = None,
                       weight: float = DEFAULT_BLEND_WEIGHT, mass_scale: float = 1.0,
                       min_ratio: float = DEFAULT_MIN_RATIO) -> tuple[np.ndarray, np.ndarray]:
    """The proportional estimate blended with the model's lever-rule split, the stabilised
    backbone: ``weight * proportional + (1 - weight) * model_only`` (both with the model mass
    ``mass_scale * M``).

    Why: linearised about a standing equilibrium, the proportional estimate passes the
    foot-to-foot difference of the readings with gain 1 (as the direct one does) while it
    replaces their common part (the body's measured inertial wrench) by the model's static
    one; that combination feeds a foot-to-foot rocking mode (``propgc analyse stability``).
    The lever-rule part follows the model's COM instead of the readings, so the blend scales
    the sensor-difference feedback down to ``weight``. Both parts satisfy Eq. 8 and Eq. 11, so
    the blend does too; both ignore a load the sensors see in common (the impedance feels it),
    and a common scale or rotation on all sensors still cancels. What the model part gives up
    is the paper's point against the lever rule: internal forces between the feet are seen
    only with ``weight``.

    Args: as :func:`proportional`, plus ``weight`` in [0, 1] (1: the paper's method, 0: model-only).

    Returns:
        (F, T): (m, 3) wrenches on the supported part, base frame (Eq. 8 and 11 exact).
    """
    F_s, T_s, mask, mass, gravity, r, min_ratio = _check_proportional(
        F_s, T_s, supported_mass, gravity, com_to_sensor, in_contact, mass_scale, min_ratio)
    weight = checks.probability("weight", weight)             # a fraction in [0, 1]
    F, T = np.zeros_like(F_s), np.zeros_like(T_s)
    proportional_blend_kernel(F_s, T_s, mass, gravity, r, mask, min_ratio, weight, F, T)
    return F, T


@njit(cache=True, error_model="numpy")
def proportional_blend_kernel(F_s, T_s, mass, gravity, r, mask, min_ratio, weight, F, T):  # pragma: no cover
    """:func:`proportional_blend` for finite inputs, into (m, 3) ``F``, ``T``."""
    _proportional(F_s, T_s, mass, gravity, r, mask, min_ratio, F, T)
    if weight >= 1.0:
        return
    F_m, T_m = np.empty_like(F), np.empty_like(T)
    model_only_kernel(mass, gravity, r, mask, F_m, T_m)
    for j in range(F.shape[0]):
        for k in range(3):
            F[j, k] = weight * F[j, k] + (1.0 - weight) * F_m[j, k]
            T[j, k] = weight * T[j, k] + (1.0 - weight) * T_m[j, k]


def model_only(supported_mass: float, gravity: np.ndarray, com_to_sensor: np.ndarray,
               in_contact: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Open-loop model split (Sec. II-A): the weight shared by the lever rule, no sensors.

    The vertical load share ``w_j`` of each limb in contact is the least-squares solution of
    ``sum_j w_j = 1`` and ``sum_j w_j r_j_perp = 0`` (the COM's projection on the ground lies at
    the load-weighted mean of the sensor positions), clipped at 0 and renormalised; for two
    feet this is the lever rule along the line between them. ``F_j = -w_j M g``;
    ``T_j = -w_j sum_k r_k x F_k`` closes Eq. 11. Internal forces are zero by construction,
    which is why the paper found this insufficient in double support.

    Args:
        supported_mass: M, kg, at most :data:`checks.MASS`. gravity: (3,), m/s², at most
            :data:`checks.GRAVITY`. com_to_sensor: (m, 3) ``r_j``, m, at most :data:`checks.LENGTH`.
        in_contact: optional (m,) bool mask, default all.

    Returns:
        (F, T): (m, 3) wrenches on the supported part satisfying Eq. 8 and Eq. 11.
    """
    gravity = checks.gravity(gravity)
    r = checks.as_float(com_to_sensor, "com_to_sensor")
    if r.ndim != 2 or r.shape[1] != 3:
        raise ValueError(f"com_to_sensor must have shape (m, 3), got {r.shape}")
    r = checks.array(r, r.shape, "com_to_sensor", checks.LENGTH)
    mask = checks.mask(in_contact, len(r))
    supported_mass = checks.at_most("supported_mass", supported_mass, checks.MASS)
    F = np.zeros_like(r)
    T = np.zeros_like(r)
    model_only_kernel(float(supported_mass), gravity, r, mask, F, T)
    return F, T


@njit(cache=True, error_model="numpy")
def model_only_kernel(mass, gravity, r, mask, F, T):  # pragma: no cover - compiled
    """The lever-rule split of :func:`model_only` for finite inputs, into (m, 3) ``F``, ``T``
    (zero where not in contact; all zero when no limb is, or gravity is zero)."""
    F[:] = 0.0
    T[:] = 0.0
    idx = np.flatnonzero(mask)
    k = idx.shape[0]
    gn = math.sqrt(gravity[0] ** 2 + gravity[1] ** 2 + gravity[2] ** 2)
    if k == 0 or gn == 0.0:
        return
    up = -gravity / gn
    A = np.zeros((4, k))
    for c in range(k):
        rj = r[idx[c]]
        h = rj[0] * up[0] + rj[1] * up[1] + rj[2] * up[2]
        A[0, c] = 1.0
        for a in range(3):
            A[1 + a, c] = rj[a] - h * up[a]
    w = _lever_shares(A)
    total = 0.0
    for c in range(k):
        w[c] = max(w[c], 0.0)
        total += w[c]
    for c in range(k):
        w[c] = w[c] / total if total > 0.0 else 1.0 / k
    moment = np.zeros(3)                               # sum_k r_k x F_k
    for c in range(k):
        j = idx[c]
        for a in range(3):
            F[j, a] = -w[c] * mass * gravity[a]
        moment[0] += r[j, 1] * F[j, 2] - r[j, 2] * F[j, 1]
        moment[1] += r[j, 2] * F[j, 0] - r[j, 0] * F[j, 2]
        moment[2] += r[j, 0] * F[j, 1] - r[j, 1] * F[j, 0]
    for c in range(k):
        for a in range(3):
            T[idx[c], a] = -w[c] * moment[a]


@njit(cache=True, error_model="numpy")
def _lever_shares(A):  # pragma: no cover - compiled
    """``pinv(A) @ [1, 0, 0, 0]`` for the (4, k) system of :func:`model_only_kernel` (row 0 ones, rows
    1-3 the sensors' horizontal offsets ``p_j`` from the COM). One limb: ``1 / (1 + |p|^2)``.
    Two limbs in closed form (the env's case, no SVD): with ``d = p1 - p2``, the normal
    equations give ``(-p2.d, p1.d) / det``, ``det = |d|^2 + |p1 x p2|^2`` (written so that
    nothing cancels); when ``A`` is rank 1 by pinv's own test (``det <= 1e-30 trace(A^T A)^2``:
    coincident sensors) pinv's minimum-norm ``1 / (2 + |p1|^2 + |p2|^2)`` each. Three or more:
    the SVD."""
    k = A.shape[1]
    if k == 1:
        return np.array([1.0 / (1.0 + A[1, 0] ** 2 + A[2, 0] ** 2 + A[3, 0] ** 2)])
    if k == 2:
        d0, d1, d2 = A[1, 0] - A[1, 1], A[2, 0] - A[2, 1], A[3, 0] - A[3, 1]
        x0 = A[2, 0] * A[3, 1] - A[3, 0] * A[2, 1]                  # p1 x p2
        x1 = A[3, 0] * A[1, 1] - A[1, 0] * A[3, 1]
        x2 = A[1, 0] * A[2, 1] - A[2, 0] * A[1, 1]
        det = d0 * d0 + d1 * d1 + d2 * d2 + x0 * x0 + x1 * x1 + x2 * x2
        a = A[1, 0] ** 2 + A[2, 0] ** 2 + A[3, 0] ** 2
        c = A[1, 1] ** 2 + A[2, 1] ** 2 + A[3, 1] ** 2
        if det <= 1e-30 * (2.0 + a + c) ** 2:
            return np.full(2, 1.0 / (2.0 + a + c))
        w1 = -(A[1, 1] * d0 + A[2, 1] * d1 + A[3, 1] * d2) / det
        w2 = (A[1, 0] * d0 + A[2, 0] * d1 + A[3, 0] * d2) / det
        return np.array([w1, w2])
    return np.linalg.pinv(A) @ np.array([1.0, 0.0, 0.0, 0.0])


def startup_mass_scale(t: float, t_start: float, t_end: float, initial: float = 0.4,
                       final: float = 1.0) -> float:
    """Model-mass scale of the start-up phase (Sec. III-C): ``initial`` before ``t_start``,
    ``final`` after ``t_end``, a smoothstep between (C1-continuous, no torque jump).

    The paper lowers HRP-4 onto its feet with 40 % of the model mass in the proportional
    estimate so the legs collapse onto the ground instead of pushing against the scaffold,
    then moves slowly to 100 %.
    """
    if not t_end > t_start:
        raise ValueError(f"need t_end > t_start, got {t_start}, {t_end}")
    u = min(max((t - t_start) / (t_end - t_start), 0.0), 1.0)
    return initial + (final - initial) * u * u * (3.0 - 2.0 * u)


_PHI_BOUND = checks.Bound(1e150, "")


