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
    """:func:`_rotation_entries` of ``phi`` (3,) into the (3, 3) ``R``."""
    e = _rotation_entries(phi[0], phi[1], phi[2])
    for a in range(3):
        for b in range(3):
            R[a, b] = e[3 * a + b]


@njit(cache=True, error_model="numpy", inline="always")
def _rotation_entries(x, y, z):  # pragma: no cover - compiled
    """:func:`rotation_onto_e_hat` of ``phi = (x, y, z)`` as a 9-tuple, row-major (no array:
    the per-tick estimators call it twice a tick)."""
    norm = math.sqrt(x * x + y * y + z * z)
    if not norm > 1e-12:
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    e = 1.0 / math.sqrt(3.0)
    # k = (phi / |phi|) x e_hat = sin(theta) * axis;  c = cos(theta)
    kx, ky, kz = (y - z) * e / norm, (z - x) * e / norm, (x - y) * e / norm
    c = (x + y + z) * e / norm
    s2 = kx * kx + ky * ky + kz * kz
    if s2 < 1e-24:
        if c < 0.0:   # antiparallel: half-turn about n = [1, -1, 0]/sqrt(2), R = 2 n n^T - I
            return (0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0)
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    # Rodrigues with the unnormalised axis k: R = I + [k]x + [k]x^2 (1 - c) / s^2
    f = (1.0 - c) / s2
    return (1.0 - f * (ky * ky + kz * kz), -kz + f * kx * ky, ky + f * kx * kz,
            kz + f * kx * ky, 1.0 - f * (kx * kx + kz * kz), -kx + f * ky * kz,
            -ky + f * kx * kz, kx + f * ky * kz, 1.0 - f * (kx * kx + ky * ky))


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
    """:func:`load_shares` into ``w`` (m,)."""
    total, n = _load_sums(F_s, gravity, mask)
    for j in range(F_s.shape[0]):
        w[j] = _load_share(F_s, gravity, mask, j, total, n)


@njit(cache=True, error_model="numpy", inline="always")
def _load_sums(F_s, gravity, mask):  # pragma: no cover - compiled
    """``(total, n)``: the summed up-loads ``max(F_j . up, 0)`` of the limbs in contact, and their number."""
    total, n = 0.0, 0
    for j in range(F_s.shape[0]):
        total += max(up_load(F_s[j], gravity), 0.0) if mask[j] else 0.0
        n += mask[j]
    return total, n


@njit(cache=True, error_model="numpy", inline="always")
def _load_share(F_s, gravity, mask, j, total, n):  # pragma: no cover - compiled
    """Limb ``j``'s :func:`load_shares` entry, from :func:`_load_sums`' ``total`` and ``n``."""
    w = max(up_load(F_s[j], gravity), 0.0) if mask[j] else 0.0
    if total > 0.0:
        return w / total
    return (1.0 / n) if (mask[j] and n > 0) else 0.0


@njit(cache=True, error_model="numpy")
def _proportional_split(W_s, total, F_load, gravity, mask, min_ratio, out):  # pragma: no cover - compiled
    """Split the resultant ``total`` (a 3-tuple) over the limbs in proportion to the readings ``W_s``.

    Eq. 6: rotate the readings by R (Eqs. 16-17) so their sum lies along e_hat. Eq. 7:
    ``alpha_jk = W_jk / sum_j |W_jk|``. Eq. 9: ``W_tot_k = total_k / |sum_j alpha_jk|``.
    Eq. 10: ``W_j = R^T (alpha_j * W_tot)``. Writes (m, 3) into ``out``.

    Fallback: ``d_k = sum_j alpha_jk`` (Eq. 9's denominator; > 0 after the rotation unless the
    readings sum to zero). Where ``d_k < min_ratio`` the axis blends linearly towards the split by
    the load shares of the force readings ``F_load`` (:func:`load_shares`), reaching it at
    ``d_k <= 0``. Both parts sum to ``total_k``, so the balance holds exactly and
    ``|W_jk| <= |total_k| (1 + 1/min_ratio)``: never a division by ~0. Allocates nothing (it runs
    twice a tick): the rotated readings are recomputed where they are needed.
    """
    m = W_s.shape[0]
    p0, p1, p2 = 0.0, 0.0, 0.0                       # phi: the readings' sum
    for j in range(m):
        if mask[j]:
            p0 += W_s[j, 0]
            p1 += W_s[j, 1]
            p2 += W_s[j, 2]
    R = _rotation_entries(p0, p1, p2)
    t0, t1, t2 = _rotated(R, total[0], total[1], total[2])     # R total
    a0 = _axis_ratios(R, W_s, mask, 0, min_ratio)
    a1 = _axis_ratios(R, W_s, mask, 1, min_ratio)
    a2 = _axis_ratios(R, W_s, mask, 2, min_ratio)
    load_total, n = _load_sums(F_load, gravity, mask)
    for j in range(m):
        share = _load_share(F_load, gravity, mask, j, load_total, n)
        s0 = _split_entry(R, W_s, mask, j, 0, a0, share, t0)
        s1 = _split_entry(R, W_s, mask, j, 1, a1, share, t1)
        s2 = _split_entry(R, W_s, mask, j, 2, a2, share, t2)
        for b in range(3):                         # R^T split_j
            out[j, b] = R[b] * s0 + R[3 + b] * s1 + R[6 + b] * s2


@njit(cache=True, error_model="numpy", inline="always")
def _rotated(R, x, y, z):  # pragma: no cover - compiled
    """``R (x, y, z)`` for the row-major 9-tuple ``R``, each entry summed from 0 in axis order."""
    r0, r1, r2 = 0.0, 0.0, 0.0
    r0 += R[0] * x
    r0 += R[1] * y
    r0 += R[2] * z
    r1 += R[3] * x
    r1 += R[4] * y
    r1 += R[5] * z
    r2 += R[6] * x
    r2 += R[7] * y
    r2 += R[8] * z
    return r0, r1, r2


@njit(cache=True, error_model="numpy", inline="always")
def _rotated_reading(R, W_s, mask, j, k):  # pragma: no cover - compiled
    """Entry ``k`` of ``R W_j`` (0 for a limb not in contact)."""
    if not mask[j]:
        return 0.0
    return _rotated(R, W_s[j, 0], W_s[j, 1], W_s[j, 2])[k]


@njit(cache=True, error_model="numpy", inline="always")
def _axis_ratios(R, W_s, mask, k, min_ratio):  # pragma: no cover - compiled
    """``(sum_j |W_jk|, d_k, lambda_k)`` of the rotated readings' axis ``k``
    (:func:`_proportional_split`)."""
    abs_sum = 0.0
    for j in range(W_s.shape[0]):
        abs_sum += abs(_rotated_reading(R, W_s, mask, j, k))
    d = 0.0
    if abs_sum > 0.0:
        for j in range(W_s.shape[0]):
            d += _rotated_reading(R, W_s, mask, j, k) / abs_sum
    return abs_sum, d, min(max(d / min_ratio, 0.0), 1.0)


@njit(cache=True, error_model="numpy", inline="always")
def _split_entry(R, W_s, mask, j, k, ratios, share, total_k):  # pragma: no cover - compiled
    """Limb ``j``'s part of the rotated resultant's axis ``k`` (:func:`_proportional_split`;
    ``ratios`` from :func:`_axis_ratios`)."""
    abs_sum, d, lam = ratios
    w = _rotated_reading(R, W_s, mask, j, k)
    alpha = w / abs_sum if abs_sum > 0.0 else 0.0
    prop = alpha / d if lam > 0.0 else 0.0
    return (lam * prop + (1.0 - lam) * share) * total_k


@njit(cache=True, error_model="numpy")
def _proportional(F_s, T_s, mass, gravity, r, mask, min_ratio, F_p, T_p):  # pragma: no cover
    """Eqs. 6-14 for finite inputs, writing (m, 3) ``F_p`` and ``T_p`` (see :func:`proportional`)."""
    total = (-mass * gravity[0], -mass * gravity[1], -mass * gravity[2])     # Eq. 8: -M g
    _proportional_split(F_s, total, F_s, gravity, mask, min_ratio, F_p)
    d0, d1, d2 = 0.0, 0.0, 0.0                            # Eq. 12: -sum_j r_j x F_j^p
    for j in range(F_s.shape[0]):
        d0 -= r[j, 1] * F_p[j, 2] - r[j, 2] * F_p[j, 1]
        d1 -= r[j, 2] * F_p[j, 0] - r[j, 0] * F_p[j, 2]
        d2 -= r[j, 0] * F_p[j, 1] - r[j, 1] * F_p[j, 0]
    _proportional_split(T_s, (d0, d1, d2), F_s, gravity, mask, min_ratio, T_p)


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
    """:func:`proportional_blend` for finite inputs, into (m, 3) ``F``, ``T`` (allocating nothing
    for up to two limbs in contact: :func:`_lever_pair`)."""
    _proportional(F_s, T_s, mass, gravity, r, mask, min_ratio, F, T)
    if weight >= 1.0:
        return
    k, j1, j2, w1, w2, n0, n1, n2 = _lever_pair(mass, gravity, r, mask)
    if k > 2:                                      # three or more limbs: the SVD path's arrays
        F_m, T_m = np.empty_like(F), np.empty_like(T)
        model_only_kernel(mass, gravity, r, mask, F_m, T_m)
        for j in range(F.shape[0]):
            for a in range(3):
                F[j, a] = weight * F[j, a] + (1.0 - weight) * F_m[j, a]
                T[j, a] = weight * T[j, a] + (1.0 - weight) * T_m[j, a]
        return
    lever = (k, j1, j2, w1, w2, n0, n1, n2)
    for j in range(F.shape[0]):
        for a in range(3):
            f_m, t_m = _lever_wrench(lever, j, a, mass, gravity)
            F[j, a] = weight * F[j, a] + (1.0 - weight) * f_m
            T[j, a] = weight * T[j, a] + (1.0 - weight) * t_m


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
    lever = _lever_pair(mass, gravity, r, mask)
    k = lever[0]
    if k == 0:
        return
    if k <= 2:
        for j in range(F.shape[0]):
            for a in range(3):
                F[j, a], T[j, a] = _lever_wrench(lever, j, a, mass, gravity)
        return
    idx = np.flatnonzero(mask)                     # three or more limbs: the least squares by SVD
    gn = math.sqrt(gravity[0] ** 2 + gravity[1] ** 2 + gravity[2] ** 2)
    up = -gravity / gn
    A = np.zeros((4, k))
    for c in range(k):
        A[0, c] = 1.0
        A[1, c], A[2, c], A[3, c] = _horizontal(r, idx[c], up[0], up[1], up[2])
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
def _lever_pair(mass, gravity, r, mask):  # pragma: no cover - compiled
    """The lever rule of :func:`model_only_kernel` for up to two limbs in contact, in scalars:
    ``(k, j1, j2, w1, w2, n0, n1, n2)``: ``k`` limbs in contact (0 also when gravity is zero),
    for ``k <= 2`` their indices ``j1``, ``j2`` (-1: none), their vertical load shares ``w``
    (:func:`_lever_shares`, clipped at 0 and renormalised) and the moment ``n = sum_k r_k x F_k``
    of ``F_k = -w_k M g``, N·m; for ``k > 2`` only ``k`` (the caller takes the SVD path)."""
    k, j1, j2 = 0, -1, -1
    for j in range(mask.shape[0]):
        if mask[j]:
            if k == 0:
                j1 = j
            elif k == 1:
                j2 = j
            k += 1
    gn = math.sqrt(gravity[0] ** 2 + gravity[1] ** 2 + gravity[2] ** 2)
    if k == 0 or gn == 0.0:
        return 0, -1, -1, 0.0, 0.0, 0.0, 0.0, 0.0
    if k > 2:
        return k, -1, -1, 0.0, 0.0, 0.0, 0.0, 0.0
    u0, u1, u2 = -gravity[0] / gn, -gravity[1] / gn, -gravity[2] / gn
    a0, a1, a2 = _horizontal(r, j1, u0, u1, u2)
    if k == 1:
        w1, w2 = _lever_one(a0, a1, a2), 0.0
    else:
        b0, b1, b2 = _horizontal(r, j2, u0, u1, u2)
        w1, w2 = _lever_two(a0, a1, a2, b0, b1, b2)
    w1 = max(w1, 0.0)
    w2 = max(w2, 0.0)
    total = w1 + w2 if k == 2 else w1
    w1 = w1 / total if total > 0.0 else 1.0 / k
    w2 = (w2 / total if total > 0.0 else 1.0 / k) if k == 2 else 0.0
    n0, n1, n2 = 0.0, 0.0, 0.0
    for j, w in ((j1, w1), (j2, w2)):
        if j >= 0:
            f0, f1, f2 = -w * mass * gravity[0], -w * mass * gravity[1], -w * mass * gravity[2]
            n0 += r[j, 1] * f2 - r[j, 2] * f1
            n1 += r[j, 2] * f0 - r[j, 0] * f2
            n2 += r[j, 0] * f1 - r[j, 1] * f0
    return k, j1, j2, w1, w2, n0, n1, n2


@njit(cache=True, error_model="numpy", inline="always")
def _lever_wrench(lever, j, a, mass, gravity):  # pragma: no cover - compiled
    """``(F_ja, T_ja)``: axis ``a`` of limb ``j``'s lever-rule wrench, ``F_j = -w_j M g`` and ``T_j =
    -w_j n``, from :func:`_lever_pair`'s ``lever`` (up to two limbs in contact); zero for a limb
    out of contact."""
    k, j1, j2, w1, w2, n0, n1, n2 = lever
    if k == 0 or (j != j1 and j != j2):
        return 0.0, 0.0
    w = w1 if j == j1 else w2
    return -w * mass * gravity[a], -w * (n0 if a == 0 else n1 if a == 1 else n2)


@njit(cache=True, error_model="numpy", inline="always")
def _horizontal(r, j, u0, u1, u2):  # pragma: no cover - compiled
    """``p_j = r_j - (r_j . up) up``: limb ``j``'s offset from the COM across ``up``, m."""
    h = r[j, 0] * u0 + r[j, 1] * u1 + r[j, 2] * u2
    return r[j, 0] - h * u0, r[j, 1] - h * u1, r[j, 2] - h * u2


@njit(cache=True, error_model="numpy")
def _lever_shares(A):  # pragma: no cover - compiled
    """``pinv(A) @ [1, 0, 0, 0]`` for the (4, k) system of :func:`model_only_kernel` (row 0 ones, rows
    1-3 the sensors' horizontal offsets ``p_j`` from the COM): :func:`_lever_one`,
    :func:`_lever_two`, or for three or more limbs the SVD."""
    k = A.shape[1]
    if k == 1:
        return np.array([_lever_one(A[1, 0], A[2, 0], A[3, 0])])
    if k == 2:
        w1, w2 = _lever_two(A[1, 0], A[2, 0], A[3, 0], A[1, 1], A[2, 1], A[3, 1])
        return np.array([w1, w2])
    return np.linalg.pinv(A) @ np.array([1.0, 0.0, 0.0, 0.0])


@njit(cache=True, error_model="numpy", inline="always")
def _lever_one(p0, p1, p2):  # pragma: no cover - compiled
    """One limb's least-squares share, ``1 / (1 + |p|^2)`` (pinv of the (4, 1) system)."""
    return 1.0 / (1.0 + p0 ** 2 + p1 ** 2 + p2 ** 2)


@njit(cache=True, error_model="numpy", inline="always")
def _lever_two(a0, a1, a2, b0, b1, b2):  # pragma: no cover - compiled
    """Two limbs' least-squares shares in closed form (the env's case, no SVD), offsets ``p1 = a``,
    ``p2 = b``: with ``d = p1 - p2`` the normal equations give ``(-p2.d, p1.d) / det``, ``det =
    |d|^2 + |p1 x p2|^2`` (written so that nothing cancels); when the system is rank 1 by pinv's own
    test (``det <= 1e-30 trace(A^T A)^2``: coincident sensors) pinv's minimum-norm ``1 / (2 +
    |p1|^2 + |p2|^2)`` each."""
    d0, d1, d2 = a0 - b0, a1 - b1, a2 - b2
    x0 = a1 * b2 - a2 * b1                                    # p1 x p2
    x1 = a2 * b0 - a0 * b2
    x2 = a0 * b1 - a1 * b0
    det = d0 * d0 + d1 * d1 + d2 * d2 + x0 * x0 + x1 * x1 + x2 * x2
    a = a0 ** 2 + a1 ** 2 + a2 ** 2
    c = b0 ** 2 + b1 ** 2 + b2 ** 2
    if det <= 1e-30 * (2.0 + a + c) ** 2:
        v = 1.0 / (2.0 + a + c)
        return v, v
    return -(b0 * d0 + b1 * d1 + b2 * d2) / det, (a0 * d0 + a1 * d1 + a2 * d2) / det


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


