"""The closed loop linearised about a standing equilibrium: plant x backbone, sample and hold.

Pieces, all by finite differences around the equilibrium ``(x*, u*)``:

* MuJoCo's discrete transition (``mujoco.mjd_transitionFD``, one physics step ``dt``):
  ``dx' = A dx + B du`` and the sensors computed in that step ``dy = C dx + D du``
  (``x`` is MuJoCo's tangent state ``(dqpos [nv], qvel [nv])``, ``u = ctrl``: joint torque).
* The backbone (estimator + ``tau_gc``), through the public functions
  (:func:`propgc_env.sim.read`, :meth:`Backbone.estimate` with the contact mask held):
  ``dtau = J_y dy + J_q dq`` — the sensor readings and the posture (kinematics) it reads.
* Timing, as the env runs it: after physics step ``a`` the backbone reads the sensors and poses
  of that step (computed at ``x_a`` with ``u_a``), so ``tau_new = J_x x_a + J_u u_a`` with
  ``J_x = J_y C + J_q P``, ``J_u = J_y D``; ``tau_new`` is then held for ``N`` physics steps
  (``N = physics rate / backbone rate``). An optional sensor latency of ``L`` backbone samples
  adds ``L`` delayed copies of the F/T reading to the state.
* A backbone with a direct band (:class:`~propgc_env.controller.Backbone`'s ``direct_band_hz``)
  adds the band-pass's state: the band's input ``b = X_y dy + X_q dq`` (the direct wrenches
  minus the estimator's, 6 per limb, world frame) and ``tau_new = J b_est + G w``, ``G`` the
  gravity torque's derivative in the added wrench ``w``, the filter's output. Its states
  ``(b_prev, h, w)`` join ``z``.

The tick map ``z_{t+1} = M z_t`` with ``z = (x_a, u_a[, y delays])`` has eigenvalues ``lambda``
per backbone period ``N dt``; the loop is stable when every ``|lambda| < 1`` apart from the
neutral rigid motions (horizontal translation and yaw of the whole robot, ``lambda = 1``
exactly, which no controller here acts on). Growth rate ``sigma = ln|lambda| / (N dt)`` (1/s),
frequency ``arg(lambda) / (2 pi N dt)`` (Hz).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..compensation import gravity_torque
from ..controller import Backbone
from ..sim import read
from .plant import Plant

FD_EPS = 1e-6
"""Finite-difference step for states (rad, m, rad/s), controls (N·m) and readings (N, N·m)."""


@dataclass
class Linearisation:
    """The pieces of the linear closed loop at one equilibrium (``nv`` dofs, ``nu`` motors,
    ``ns`` sensor values).

    Attributes:
        A: (2nv, 2nv), B: (2nv, nu): one physics step. C: (ns, 2nv), D: (ns, nu): the sensors.
        J_y: (nu, ns) d tau_gc / d sensordata. J_q: (nu, nv) d tau_gc / d qpos (tangent).
        dt: physics step, s. ft_rows: the sensordata rows of the F/T sensors.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    J_y: np.ndarray
    J_q: np.ndarray
    dt: float
    ft_rows: np.ndarray
    band: Band | None = None


@dataclass
class Band:
    """The direct band's linear pieces: its input ``b = X_y dy + X_q dq`` ((6m,),
    :meth:`Backbone.band_input`: the direct wrenches, common scale removed, minus the
    estimator's, per limb in contact, world frame, force then torque),
    ``dtau = G w`` for the filter output ``w`` (6m,), and the filter's coefficients
    (:func:`propgc_env.filters.band_pass_coefficients`)."""

    X_y: np.ndarray
    X_q: np.ndarray
    G: np.ndarray
    a_h: float
    a_l: float


def plant_jacobians(plant: Plant, data: mujoco.MjData) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of one physics step at ``data``'s state and ``ctrl`` (centred differences)."""
    m = plant.model
    nx = 2 * m.nv + m.na
    A, B = np.zeros((nx, nx)), np.zeros((nx, m.nu))
    C, D = np.zeros((m.nsensordata, nx)), np.zeros((m.nsensordata, m.nu))
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, data)
    if m.opt.integrator != int(mujoco.mjtIntegrator.mjINT_RK4):
        mujoco.mjd_transitionFD(m, d, FD_EPS, True, A, B, C, D)
        return A, B, C, D
    # mjd_transitionFD does not take RK4: centred differences of mj_step itself.
    x0 = (data.qpos.copy(), data.qvel.copy(), data.ctrl.copy())

    def step(dq, dv, du):
        mujoco.mj_copyData(d, m, data)
        mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
        d.qvel[:] = x0[1] + dv
        d.ctrl[:] = x0[2] + du
        mujoco.mj_step(m, d)
        out = np.zeros(nx)
        mujoco.mj_differentiatePos(m, out[:m.nv], 1.0, x0[0], d.qpos)
        out[m.nv:2 * m.nv] = d.qvel
        return out, d.sensordata.copy()

    zero_v, zero_u = np.zeros(m.nv), np.zeros(m.nu)
    for i in range(nx + m.nu):
        res = []
        for s in (1.0, -1.0):
            dq, dv, du = zero_v.copy(), zero_v.copy(), zero_u.copy()
            (dq if i < m.nv else dv if i < 2 * m.nv else du)[i % m.nv if i < 2 * m.nv else i - nx] = s * FD_EPS
            res.append(step(dq, dv, du))
        dx = (res[0][0] - res[1][0]) / (2 * FD_EPS)
        dy = (res[0][1] - res[1][1]) / (2 * FD_EPS)
        if i < nx:
            A[:, i], C[:, i] = dx, dy
        else:
            B[:, i - nx], D[:, i - nx] = dx, dy
    return A, B, C, D


def ft_rows(backbone: Backbone) -> np.ndarray:
    """sensordata rows of the backbone's force and torque sensors (3 each, per limb)."""
    idx = backbone.idx
    return np.concatenate([np.concatenate([np.arange(f, f + 3), np.arange(t, t + 3)])
                           for f, t in zip(idx.force_adr, idx.torque_adr)])


def backbone_jacobians(plant: Plant, data: mujoco.MjData, backbone: Backbone,
                       in_contact: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(J_y, J_q): d tau_gc / d sensordata (F/T rows only, others zero) and d tau_gc / d qpos
    (tangent, nv columns), by centred differences of :meth:`Backbone.estimate` (without the
    direct band: see :func:`band_jacobians`) with the contact mask held at ``in_contact`` and
    the readings taken without faults."""
    return _jacobians(plant, data, backbone, lambda r: backbone.estimate(r, r.F_s, r.T_s, in_contact=in_contact).tau_gc)


def band_jacobians(plant: Plant, data: mujoco.MjData, backbone: Backbone, in_contact: np.ndarray) -> Band:
    """The :class:`Band` of ``backbone``'s direct band at ``data`` (centred differences; ``G`` is
    exact up to rounding, ``tau_gc`` being affine in the wrenches)."""
    def band_input(r) -> np.ndarray:
        return backbone.band_input(r, backbone.estimate(r, r.F_s, r.T_s, in_contact=in_contact)).ravel()

    X_y, X_q = _jacobians(plant, data, backbone, band_input)
    m = plant.model
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, data)
    mujoco.mj_kinematics(m, d)
    r = read(m, d, backbone.idx)
    e = backbone.estimate(r, r.F_s, r.T_s, in_contact=in_contact)
    W0 = np.concatenate([e.F, e.T], axis=1)
    G = np.zeros((m.nu, W0.size))
    for i in range(W0.size):
        out = []
        for s in (1.0, -1.0):
            W = W0.copy().ravel()
            W[i] += s * FD_EPS
            W = W.reshape(W0.shape)
            out.append(gravity_torque(backbone.mm, r.anchors, r.axes, r.body_com, r.sensor_pos, W[:, :3], W[:, 3:],
                                      in_contact, r.gravity))
        G[:, i] = (out[0] - out[1]) / (2 * FD_EPS)
    return Band(X_y, X_q, G, *backbone._band_coef)


def _jacobians(plant: Plant, data: mujoco.MjData, backbone: Backbone, f) -> tuple[np.ndarray, np.ndarray]:
    """(d f / d sensordata (F/T rows only), d f / d qpos (tangent)) of ``f(readout)`` at
    ``data``, by centred differences."""
    m = plant.model
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, data)
    mujoco.mj_kinematics(m, d)
    q0, y0 = data.qpos.copy(), data.sensordata.copy()

    def value() -> np.ndarray:
        return f(read(m, d, backbone.idx, soles=backbone.estimator == "optimisation"))

    rows = ft_rows(backbone)
    k = len(value())
    J_y = np.zeros((k, m.nsensordata))
    for row in rows:
        out = []
        for s in (1.0, -1.0):
            d.sensordata[:] = y0
            d.sensordata[row] += s * FD_EPS
            out.append(value())
        J_y[:, row] = (out[0] - out[1]) / (2 * FD_EPS)
    d.sensordata[:] = y0
    J_q = np.zeros((k, m.nv))
    dq = np.zeros(m.nv)
    for i in range(m.nv):
        out = []
        for s in (1.0, -1.0):
            dq[:] = 0.0
            dq[i] = s * FD_EPS
            d.qpos[:] = q0
            mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
            mujoco.mj_kinematics(m, d)
            out.append(value())
        J_q[:, i] = (out[0] - out[1]) / (2 * FD_EPS)
    return J_y, J_q


def linearise(plant: Plant, data: mujoco.MjData, backbone: Backbone, in_contact: np.ndarray | None = None
              ) -> Linearisation:
    """Every piece of the linear closed loop at the equilibrium ``data`` (see the module doc)."""
    mask = np.ones(len(backbone.idx.site), dtype=bool) if in_contact is None else np.asarray(in_contact, bool)
    A, B, C, D = plant_jacobians(plant, data)
    if backbone.estimator == "none":
        J_y, J_q = np.zeros((plant.model.nu, plant.model.nsensordata)), np.zeros((plant.model.nu, plant.model.nv))
    else:
        J_y, J_q = backbone_jacobians(plant, data, backbone, mask)
    band = band_jacobians(plant, data, backbone, mask) if backbone.direct_band_hz is not None else None
    return Linearisation(A, B, C, D, J_y, J_q, float(plant.model.opt.timestep), ft_rows(backbone), band)


def tick_map(lin: Linearisation, substeps: int, latency: int = 0) -> np.ndarray:
    """The closed loop over one backbone period: ``z' = M z`` (module doc).

    Args:
        lin: the linear pieces.
        substeps: N, physics steps per backbone update (1: every step, 5: 200 Hz at 1 ms).
        latency: L, backbone samples of F/T sensor delay (the ``Latency`` fault); the state
            then also holds the last L F/T readings.

    With a direct band (``lin.band``) the last ``3 * 6m`` entries of ``z`` are its filter
    state ``(b_prev, h, w)`` (:mod:`propgc_env.filters`).
    """
    A, B, J_q = lin.A, lin.B, lin.J_q
    nx, nu = B.shape
    ny = len(lin.ft_rows)
    nb = 0 if lin.band is None else lin.band.G.shape[1]
    AN1 = np.linalg.matrix_power(A, substeps - 1)
    S = sum((np.linalg.matrix_power(A, i) for i in range(substeps - 1)), np.zeros_like(A))
    dim = nx + nu + latency * ny + 3 * nb
    tau = _backbone_rows(lin, lin.J_y, J_q, dim, latency)            # tau_new as a row block over z
    M = np.zeros((dim, dim))
    if nb:
        band, f = lin.band, nx + nu + latency * ny                   # b_prev, h, w at f, f + nb, f + 2 nb
        b = _backbone_rows(lin, band.X_y, band.X_q, dim, latency)    # the band's input now
        h = band.a_h * b
        h[:, f + nb:f + 2 * nb] += band.a_h * np.eye(nb)
        h[:, f:f + nb] -= band.a_h * np.eye(nb)
        w = band.a_l * h
        w[:, f + 2 * nb:f + 3 * nb] += (1.0 - band.a_l) * np.eye(nb)
        tau = tau + band.G @ w
        M[f:f + nb], M[f + nb:f + 2 * nb], M[f + 2 * nb:f + 3 * nb] = b, h, w
    M[:nx, :nx] = AN1 @ A                                  # x_{a+N} = A^{N-1}(A x_a + B u_a) + S B tau_new
    M[:nx, nx:nx + nu] = AN1 @ B
    M[:nx] += S @ B @ tau
    M[nx:nx + nu] = tau
    if latency:
        Cy, Dy = lin.C[lin.ft_rows], lin.D[lin.ft_rows]
        y_now = np.zeros((ny, dim))
        y_now[:, :nx], y_now[:, nx:nx + nu] = Cy, Dy
        M[nx + nu:nx + nu + ny] = y_now                    # newest delayed copy <- this reading
        for k in range(1, latency):
            M[nx + nu + k * ny:nx + nu + (k + 1) * ny, nx + nu + (k - 1) * ny:nx + nu + k * ny] = np.eye(ny)
    return M


def _backbone_rows(lin: Linearisation, J_y: np.ndarray, J_q: np.ndarray, dim: int, latency: int) -> np.ndarray:
    """A backbone output ``J_y y_used + J_q P x_a`` as a row block over ``z`` (``y_used``: this
    tick's reading, or the oldest delayed copy with a latency)."""
    nx, nu = lin.B.shape
    nv, ny = nx // 2, len(lin.ft_rows)
    Jy = J_y[:, lin.ft_rows]
    out = np.zeros((J_y.shape[0], dim))
    out[:, :nv] = J_q
    if latency == 0:
        out[:, :nx] += Jy @ lin.C[lin.ft_rows]
        out[:, nx:nx + nu] += Jy @ lin.D[lin.ft_rows]
    else:
        out[:, nx + nu + (latency - 1) * ny:nx + nu + latency * ny] += Jy
    return out


def neutral_modes(plant: Plant, data: mujoco.MjData, dim: int) -> np.ndarray:
    """(dim, 3) orthonormal basis of the rigid motions no controller acts on: horizontal
    translation of the free base (world x, y) and rotation about the world vertical."""
    m, base = plant.model, plant.base_body
    base_dof = int(m.jnt_dofadr[m.body_jntadr[base]])
    R = data.xmat[base].reshape(3, 3)
    V = np.zeros((dim, 3))
    V[base_dof + 0, 0] = 1.0
    V[base_dof + 1, 1] = 1.0
    V[base_dof + 3:base_dof + 6, 2] = R.T @ np.array([0.0, 0.0, 1.0])   # free-joint angular part: local frame
    q, _ = np.linalg.qr(V)
    return q


def loop_spectrum(plant: Plant, data: mujoco.MjData, lin: Linearisation, substeps: int,
                  latency: int = 0) -> tuple[np.ndarray, Spectrum]:
    """The tick map (:func:`tick_map`) at ``data``'s equilibrium and its :class:`Spectrum`
    without the neutral rigid motions."""
    M = tick_map(lin, substeps, latency)
    V = neutral_modes(plant, data, M.shape[0])
    if lin.band is not None:                 # a rigid motion moves the band's steady input too
        nb = lin.band.G.shape[1]
        f = M.shape[0] - 3 * nb
        V[f:f + nb] = M[f:f + nb] @ V
        V, _ = np.linalg.qr(V)
    return M, spectrum(M, V, substeps * lin.dt)


@dataclass
class Spectrum:
    """Eigen-analysis of a tick map with the neutral rigid motions removed.

    Attributes:
        eigvals: (k,) eigenvalues per backbone period, sorted by decreasing modulus.
        eigvecs: (dim, k) the matching right eigenvectors of the full map.
        period: the backbone period N dt, s.
        neutral_residual: |M V - V| of the neutral basis (how neutral the rigid motions are).
    """

    eigvals: np.ndarray
    eigvecs: np.ndarray
    period: float
    neutral_residual: float

    @property
    def radius(self) -> float:
        """Spectral radius without the neutral modes (< 1: asymptotically stable)."""
        return float(np.abs(self.eigvals[0]))

    @property
    def growth_rate(self) -> float:
        """ln radius / period, 1/s (> 0: the dominant mode grows)."""
        return float(np.log(self.radius) / self.period)

    @property
    def frequency(self) -> float:
        """Frequency of the dominant mode, Hz (0 for a real eigenvalue)."""
        return float(abs(np.angle(self.eigvals[0])) / (2 * np.pi * self.period))


def spectrum(M: np.ndarray, V: np.ndarray, period: float) -> Spectrum:
    """Eigenvalues of ``M`` on the complement of the neutral subspace ``V`` (dim, r).

    ``M V ~ V`` (checked: ``neutral_residual``), so in the basis ``[V, Q]`` the map is block
    upper-triangular and ``Q^T M Q`` carries every other eigenvalue. The eigenvectors are those
    of the full ``M`` closest to each of them.
    """
    dim = M.shape[0]
    full_q, _ = np.linalg.qr(np.hstack([V, np.eye(dim)]))
    Q = full_q[:, V.shape[1]:]
    lam = np.linalg.eigvals(Q.T @ M @ Q)
    w, vecs = np.linalg.eig(M)
    order = np.argsort(-np.abs(lam))
    lam = lam[order]
    used, cols = set(), []
    for x in lam:
        dist = np.abs(w - x)
        for i in np.argsort(dist):
            if i not in used:
                used.add(i)
                cols.append(i)
                break
    return Spectrum(lam, vecs[:, cols], period, float(np.abs(M @ V - V).max()))
