"""Optimisation baseline: contact-wrench distribution by a quadratic programme.

The paper's refs [13] (Lee & Goswami 2010) and [14] (Ott et al. 2011) distribute the weight over
the feet by optimisation under contact limits; the paper names it as future work. This module is
that baseline, in the conventions of :mod:`propgc_env.estimation`: ``(m, 3)``
arrays, base frame, the wrench the **supported part** receives through each sensor, at the
sensor origin. Pure numpy plus a small dense QP solver, no MuJoCo.

The problem, over the 6-D wrench ``w_j = (F_j, T_j)`` of each limb in contact::

    minimise   sensor_weight * |W - W_s|_Q^2 + regularisation * |W|_Q^2     (sensor readings given)
               |W|_Q^2                                                      (no readings)
    subject to sum_j F_j + M g = 0                     (Eq. 8)
               sum_j (T_j + r_j x F_j) = 0             (Eq. 11)
               C_j w_j >= d                            (contact limits of each sole, below)

with ``|W|_Q^2 = sum_j |F_j|^2 + torque_weight |T_j|^2``. Without readings this is the classic
minimum-norm distribution, free of internal forces; with readings it is the balanced, feasible
wrench closest to what the sensors read.

Contact limits (:func:`contact_limits`), per limb in the sole frame ``R_j = [x y n]`` (columns in
the base frame) with ``f = R_j^T F_j`` and the torque about the sole centre
``tau = R_j^T (T_j - o_j x F_j)``, ``o_j`` = sole centre - sensor origin, ``(X, Y)`` = half length
and half width:

* unilateral: ``f_n >= min_normal``;
* friction pyramid: ``|f_x| <= mu f_n``, ``|f_y| <= mu f_n``;
* CoP in the rectangle: ``|tau_x| <= Y f_n`` (a torque about x moves the CoP along y) and
  ``|tau_y| <= X f_n``;
* yaw friction (``yaw_friction=True``, the default): the 8 rows of the exact contact wrench cone
  of a rectangle (Caron, Pham & Nakamura, ICRA 2015), which with the rows above is exactly the
  set of wrenches that four corner forces inside their friction pyramids can produce.

Simplification: the foot mass below the sensor is ignored in these limits (the sensor wrench is
taken for the ground-reaction wrench).

Solver: DAQP (dual active-set, dense, MIT licence): about 7 µs per solve of the two-foot
problem, about 0.12 ms per call with validation and set-up. SciPy's SLSQP is the
dependency-free fallback (``solver="slsqp"``, or ``"auto"`` without DAQP): 0.25-0.6 ms per call.
When the limits cannot be met (COM outside the support polygon, ``min_normal`` too high) the
function does not fail: it returns the same objective minimised under Eq. 8 and Eq. 11 alone
(equality-constrained least squares, closed form), with ``feasible=False``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from . import checks

try:  # DAQP is the preferred solver; SLSQP (SciPy) stands in when it is missing.
    import daqp as _daqp
except ImportError:  # pragma: no cover - exercised only where daqp is not installed
    _daqp = None

DEFAULT_MU = 0.7
"""Default friction coefficient of the sole (pyramid half-width ratio)."""

DEFAULT_TORQUE_WEIGHT = 100.0
"""Default ``torque_weight``, 1/m²: a torque costs as much as the force that produces it on a
10 cm lever arm (about half a foot length)."""

SOLVERS = ("auto", "daqp", "slsqp")
"""``solver`` choices: "auto" uses DAQP when it is installed, otherwise SLSQP."""

STATUSES = ("optimal", "infeasible", "solver_error", "no_contact")
"""``OptimisationResult.status`` values."""

_FEASIBILITY_TOL = 1e-7
"""Tolerance on the limits and balance, relative to the problem's force scale."""


@dataclass(frozen=True)
class OptimisationResult:
    """Result of :func:`optimisation_result`.

    Attributes:
        F, T: (m, 3) wrenches on the supported part at the sensors, N and N·m, base frame; zero
            for limbs not in contact. They satisfy Eq. 8 and Eq. 11 whenever a limb is in contact.
        feasible: True when ``(F, T)`` also meets every contact limit (within 1e-7 of the force
            scale, the larger of the weight and the readings); False for the least-squares
            fallback (unless it happens to meet them) and for ``no_contact``.
        status: "optimal" (QP solved), "infeasible" (no wrench meets the limits: least-squares
            fallback), "solver_error" (the solver failed otherwise: least-squares fallback),
            "no_contact" (no limb in contact: zeros).
    """

    F: np.ndarray
    T: np.ndarray
    feasible: bool
    status: str


def contact_limits(sole_offset: np.ndarray, sole_rotation: np.ndarray, sole_half_extent: np.ndarray,
                   mu: float = DEFAULT_MU, min_normal: float = 0.0, yaw_friction: bool = True,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The linear contact limits ``C[j] @ concat(F_j, T_j) >= d`` of each limb.

    ``(F_j, T_j)`` is the wrench the supported part receives at sensor j (base frame). Rows, in
    the sole frame (see the module docstring): 0 unilateral (``f_n >= min_normal``), 1-4
    friction pyramid, 5-8 CoP in the rectangle, 9-16 yaw friction (only if ``yaw_friction``).
    Rows 0-4 are in N, the CoP and yaw rows in N·m (e.g. ``Y f_n - tau_x``).

    Args:
        sole_offset: (m, 3) sole centre - sensor origin, m, base frame.
        sole_rotation: (m, 3, 3) rotations base <- sole: columns are the sole x, y and normal
            axes in the base frame (orthonormal, det +1).
        sole_half_extent: (m, 2) half length (along x) and half width (along y), m, >= 0.
        mu: friction coefficient, >= 0. min_normal: least normal force, N, >= 0.
        yaw_friction: include the 8 yaw rows of the rectangle's contact wrench cone.

    Returns:
        (C, d): (m, r, 6) row matrices and (r,) bounds, r = 17 (9 without yaw friction).
    """
    offset = np.asarray(sole_offset, dtype=float)
    if offset.ndim != 2 or offset.shape[1] != 3 or offset.shape[0] == 0:
        raise ValueError(f"sole_offset must have shape (m, 3) with m >= 1, got {offset.shape}")
    offset = checks.array(offset, offset.shape, "sole_offset")
    R, half = _check_soles(sole_rotation, sole_half_extent, len(offset))
    mu, min_normal = _check_limits(mu, min_normal)
    return _limits(offset, R, half, mu, min_normal, bool(yaw_friction))


def optimisation_result(supported_mass: float, gravity: np.ndarray, com_to_sensor: np.ndarray,
                        sole_offset: np.ndarray, sole_rotation: np.ndarray,
                        sole_half_extent: np.ndarray, in_contact: np.ndarray | None = None,
                        F_s: np.ndarray | None = None, T_s: np.ndarray | None = None,
                        mu: float = DEFAULT_MU, min_normal: float = 0.0, sensor_weight: float = 1.0,
                        torque_weight: float = DEFAULT_TORQUE_WEIGHT, regularisation: float = 0.0,
                        yaw_friction: bool = True, solver: str = "auto") -> OptimisationResult:
    """Optimisation baseline (refs [13], [14]): balanced contact wrenches under contact limits.

    Args:
        supported_mass: M, kg, the mass above the in-contact sensors (model value), >= 0.
        gravity: (3,) gravity vector, m/s², base frame.
        com_to_sensor: (m, 3) ``r_j = s_j - c``, m, base frame.
        sole_offset, sole_rotation, sole_half_extent: the soles, see :func:`contact_limits`.
        in_contact: optional (m,) bool; default all in contact. Limbs out of contact get zero.
        F_s, T_s: optional (m, 3) sensor readings, N and N·m, on the supported part, base frame
            (both or neither). Given, the result is the feasible balanced wrench closest to them.
        mu: friction coefficient, >= 0. min_normal: least normal force per limb, N, >= 0.
        sensor_weight, regularisation: dimensionless weights of ``|W - W_s|_Q^2`` and
            ``|W|_Q^2`` (both in N²) when readings are given; only their ratio matters. The
            problem is strictly convex without a regulariser, so ``regularisation`` defaults to
            0; a positive value pulls the result towards the minimum-norm split (it shrinks the
            reference by ``sensor_weight / (sensor_weight + regularisation)``).
        torque_weight: 1/m², converts torques (N·m) into the force units of the norm ``Q``.
        yaw_friction: bound the yaw torque by the rectangle's contact wrench cone.
        solver: one of :data:`SOLVERS`.

    Returns:
        :class:`OptimisationResult`; ``F``, ``T`` are always finite.
    """
    gravity = checks.vector(gravity, "gravity")
    r = np.asarray(com_to_sensor, dtype=float)
    if r.ndim != 2 or r.shape[1] != 3 or r.shape[0] == 0:
        raise ValueError(f"com_to_sensor must have shape (m, 3) with m >= 1, got {r.shape}")
    r = checks.array(r, r.shape, "com_to_sensor")
    m = len(r)
    offset = checks.array(sole_offset, (m, 3), "sole_offset")
    R, half = _check_soles(sole_rotation, sole_half_extent, m)
    mask = checks.mask(in_contact, m)
    mu, min_normal = _check_limits(mu, min_normal)
    if (F_s is None) != (T_s is None):
        raise ValueError("pass both F_s and T_s, or neither")
    if F_s is not None:
        F_s = checks.array(F_s, (m, 3), "F_s")
        T_s = checks.array(T_s, (m, 3), "T_s")
    if not (math.isfinite(supported_mass) and supported_mass >= 0.0):
        raise ValueError(f"supported_mass must be finite and >= 0, got {supported_mass}")
    for name, value, positive in (("sensor_weight", sensor_weight, True),
                                  ("torque_weight", torque_weight, True),
                                  ("regularisation", regularisation, False)):
        if not (math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)):
            raise ValueError(f"{name} must be finite and {'>' if positive else '>='} 0, got {value}")
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; choose one of {SOLVERS}")
    weight = float(supported_mass) * gravity                       # M g, N
    if not np.isfinite(weight).all():
        raise ValueError("supported_mass * gravity overflows")

    F = np.zeros((m, 3))
    T = np.zeros((m, 3))
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return OptimisationResult(F, T, False, "no_contact")
    k = idx.size

    # Work in units of a force scale s so that the numbers are O(1) whatever M and the readings.
    ref = None if F_s is None else np.hstack([F_s[idx], T_s[idx]])          # (k, 6)
    s = float(np.abs(weight).max())
    if ref is not None:
        s = max(s, float(np.abs(ref).max()))
    s = s if s > 0.0 else 1.0
    q = np.empty((k, 6))                                                    # diag(Q)
    q[:, :3], q[:, 3:] = 1.0, torque_weight
    q = q.ravel()
    y = np.zeros(6 * k) if ref is None else (ref / s).ravel() * (
        sensor_weight / (sensor_weight + regularisation))                   # target, scaled

    A = np.zeros((6, k, 6))                                  # Eq. 8 and Eq. 11, x = (F_j, T_j)_j
    A[[0, 1, 2, 3, 4, 5], :, [0, 1, 2, 3, 4, 5]] = 1.0                     # F_j and T_j
    rx, ry, rz = r[idx].T                                                   # + r_j x F_j
    A[3, :, 1], A[3, :, 2] = -rz, ry
    A[4, :, 0], A[4, :, 2] = rz, -rx
    A[5, :, 0], A[5, :, 1] = -ry, rx
    A = A.reshape(6, 6 * k)
    b = np.concatenate([-weight / s, np.zeros(3)])
    C_l, d = _limits(offset[idx], R[idx], half[idx], mu, min_normal / s, bool(yaw_friction))
    n_rows = len(d)
    C = np.zeros((k * n_rows, 6 * k))
    for i in range(k):
        C[i * n_rows:(i + 1) * n_rows, 6 * i:6 * i + 6] = C_l[i]
    d = np.resize(d, k * n_rows)                                            # repeated per limb

    backend = solver if solver != "auto" else ("daqp" if _daqp is not None else "slsqp")
    if backend == "daqp" and _daqp is None:
        raise ImportError("solver='daqp' needs the daqp package (pip install daqp)")
    if solver == "auto" and backend == "slsqp":
        warnings.warn("daqp is not installed; the optimisation baseline uses SciPy's SLSQP "
                      "(slower). pip install daqp", RuntimeWarning, stacklevel=2)
    x, status = _solve(backend, q, y, A, b, C, d)
    W = (x * s).reshape(k, 6)
    if not np.isfinite(W).all():                      # pragma: no cover - readings near 1e308
        W = (_equality_least_squares(q, np.zeros_like(y), A, b) * s).reshape(k, 6)
    F[idx], T[idx] = W[:, :3], W[:, 3:]
    feasible = status == "optimal" or _satisfies(x, A, b, C, d)
    return OptimisationResult(F, T, bool(feasible), status)


def optimisation(supported_mass: float, gravity: np.ndarray, com_to_sensor: np.ndarray,
                 sole_offset: np.ndarray, sole_rotation: np.ndarray, sole_half_extent: np.ndarray,
                 in_contact: np.ndarray | None = None, F_s: np.ndarray | None = None,
                 T_s: np.ndarray | None = None, mu: float = DEFAULT_MU, min_normal: float = 0.0,
                 sensor_weight: float = 1.0, torque_weight: float = DEFAULT_TORQUE_WEIGHT,
                 regularisation: float = 0.0, yaw_friction: bool = True, solver: str = "auto",
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Optimisation baseline, wrenches only: ``(F, T)`` of :func:`optimisation_result`.

    Returns:
        (F, T): (m, 3) wrenches on the supported part, base frame, satisfying Eq. 8 and Eq. 11
        (zeros when no limb is in contact). When the contact limits cannot be met this is the
        least-squares balanced wrench; call :func:`optimisation_result` to learn which.
    """
    res = optimisation_result(supported_mass, gravity, com_to_sensor, sole_offset, sole_rotation,
                              sole_half_extent, in_contact, F_s, T_s, mu=mu, min_normal=min_normal,
                              sensor_weight=sensor_weight, torque_weight=torque_weight,
                              regularisation=regularisation, yaw_friction=yaw_friction,
                              solver=solver)
    return res.F, res.T


def _limit_templates() -> tuple[np.ndarray, ...]:
    """Constant (17, 6) templates: ``U = B + mu Bmu + X (BX + mu BmuX) + Y (BY + mu BmuY)``
    gives the rows on the local wrench ``(f_x, f_y, f_n, tau_x, tau_y, tau_n)``."""
    B, Bmu, BX, BY, BmuX, BmuY = np.zeros((6, 17, 6))
    B[0, 2] = 1.0                                   # f_n >= min_normal
    B[1:5, 0:2] = [[-1, 0], [1, 0], [0, -1], [0, 1]]
    Bmu[1:5, 2] = 1.0                               # mu f_n -+ f_x >= 0, mu f_n -+ f_y >= 0
    BY[5:7, 2] = 1.0                                # Y f_n -+ tau_x >= 0 (CoP along y)
    B[5:7, 3] = [-1, 1]
    BX[7:9, 2] = 1.0                                # X f_n -+ tau_y >= 0 (CoP along x)
    B[7:9, 4] = [-1, 1]
    # Yaw (Caron et al. 2015): tau_min <= tau_n <= tau_max, with
    # tau_min = -mu (X+Y) f_n + |Y f_x - mu tau_x| + |X f_y - mu tau_y|,
    # tau_max = +mu (X+Y) f_n - |Y f_x + mu tau_x| - |X f_y + mu tau_y|.
    row = 9
    for s1 in (-1.0, 1.0):
        for s2 in (-1.0, 1.0):
            for side in (1.0, -1.0):                # tau_n - tau_min >= 0, tau_max - tau_n >= 0
                BY[row, 0] = -s1
                BX[row, 1] = -s2
                BmuX[row, 2] = BmuY[row, 2] = 1.0
                Bmu[row, 3:5] = side * s1, side * s2
                B[row, 5] = side
                row += 1
    return B, Bmu, BX, BY, BmuX, BmuY


_TEMPLATES = _limit_templates()


def _limits(offset, R, half, mu, min_normal, yaw_friction):
    """Rows on the sensor wrench ``(F, T)``: the local rows ``U`` composed with
    ``f = R^T F``, ``tau = R^T (T - o x F)``."""
    B, Bmu, BX, BY, BmuX, BmuY = _TEMPLATES
    n = 17 if yaw_friction else 9
    U = (B[:n] + mu * Bmu[:n]
         + half[:, 0, None, None] * (BX[:n] + mu * BmuX[:n])
         + half[:, 1, None, None] * (BY[:n] + mu * BmuY[:n]))        # (m, r, 6)
    U_t = U[:, :, 3:] @ R.transpose(0, 2, 1)                         # rows on T
    C = np.empty_like(U)
    C[:, :, :3] = U[:, :, :3] @ R.transpose(0, 2, 1) + _cross(offset[:, None, :], U_t)
    C[:, :, 3:] = U_t
    d = np.zeros(n)
    d[0] = min_normal
    return C, d


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis, broadcast (np.cross costs ~50 µs on these small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _solve(backend, q, y, A, b, C, d):
    """``(x, status)``: the QP of :func:`_solve_daqp` solved with ``backend`` ("daqp" or "slsqp"); where
    the status is not "optimal", ``x`` is :func:`_equality_least_squares` (Eq. 8 and Eq. 11 alone)."""
    if np.isfinite(q * y).all():                      # else the QP's linear term overflows
        x, status = (_solve_daqp if backend == "daqp" else _solve_slsqp)(q, y, A, b, C, d)
    else:
        x, status = None, "solver_error"

    if status == "optimal" and not _satisfies(x, A, b, C, d):
        status = "solver_error"
    if status != "optimal":
        x = _equality_least_squares(q, y, A, b)
        if not np.isfinite(x).all():                  # a reference too large to square
            x = _equality_least_squares(q, np.zeros_like(y), A, b)
    return x, status


def _solve_daqp(q, y, A, b, C, d):
    """``min 0.5 (x - y)' Q (x - y)`` s.t. ``A x = b``, ``C x >= d``, with DAQP."""
    H = np.diag(q)
    f = -q * y
    A_all = np.vstack([A, C])
    upper = np.concatenate([b, np.full(len(d), 1e30)])          # DAQP's infinity
    lower = np.concatenate([b, d])
    sense = np.zeros(len(upper), dtype=np.int32)
    sense[:len(b)] = 5                                           # equality rows
    x, _, flag, _ = _daqp.solve(H, f, A_all, upper, lower, sense, primal_tol=1e-10)
    if flag == 1:
        return np.asarray(x, dtype=float), "optimal"
    return None, "infeasible" if flag == -1 else "solver_error"


def _solve_slsqp(q, y, A, b, C, d):
    """The same QP with SciPy's SLSQP (no extra dependency), then an exact balance polish."""
    from scipy.optimize import linprog, minimize

    res = minimize(lambda x: 0.5 * np.dot(q * (x - y), x - y), _equality_least_squares(q, y, A, b),
                   jac=lambda x: q * (x - y), method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda x: A @ x - b, "jac": lambda x: A},
                                {"type": "ineq", "fun": lambda x: C @ x - d, "jac": lambda x: C}],
                   options={"ftol": 1e-14, "maxiter": 200})
    if not res.success:                  # SLSQP does not tell infeasible apart: ask an LP
        lp = linprog(np.zeros(len(q)), A_ub=-C, b_ub=-d, A_eq=A, b_eq=b,
                     bounds=[(None, None)] * len(q), method="highs")
        return None, "infeasible" if lp.status == 2 else "solver_error"
    x = res.x
    return x - _project_correction(q, A, A @ x - b), "optimal"


def _project_correction(q, A, residual):
    """``Q^-1 A^T (A Q^-1 A^T)^-1 residual``: the Q-smallest step that removes ``A x - b``."""
    AQi = A / q
    return AQi.T @ np.linalg.solve(AQi @ A.T, residual)


def _equality_least_squares(q, y, A, b):
    """Closed-form KKT solution of ``min (x - y)' Q (x - y)`` s.t. ``A x = b`` (A has full row
    rank: its torque columns hold an identity), so Eq. 8 and Eq. 11 hold exactly."""
    return y - _project_correction(q, A, A @ y - b)


def _satisfies(x, A, b, C, d) -> bool:
    if x is None or not np.isfinite(x).all():
        return False
    return bool(np.abs(A @ x - b).max() <= _FEASIBILITY_TOL and (C @ x - d).min() >= -_FEASIBILITY_TOL)


def _check_soles(sole_rotation, sole_half_extent, m):
    R = checks.array(sole_rotation, (m, 3, 3), "sole_rotation")
    err = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max()
    if err > 1e-6 or (np.linalg.det(R) <= 0.0).any():
        raise ValueError(f"sole_rotation must hold rotation matrices (orthonormal, det +1); "
                         f"|R^T R - I| = {err:.3g}")
    half = checks.array(sole_half_extent, (m, 2), "sole_half_extent")
    if (half < 0.0).any():
        raise ValueError(f"sole_half_extent must be >= 0, got {half.tolist()}")
    return R, half


def _check_limits(mu, min_normal):
    if not (math.isfinite(mu) and mu >= 0.0):
        raise ValueError(f"mu must be finite and >= 0, got {mu}")
    if not (math.isfinite(min_normal) and min_normal >= 0.0):
        raise ValueError(f"min_normal must be finite and >= 0, got {min_normal}")
    return float(mu), float(min_normal)
