import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.linalg import null_space
from scipy.optimize import linprog, minimize

from propgc_env import optimisation as opt
from propgc_env.optimisation import contact_limits, optimisation, optimisation_result

# Two feet 0.2 m apart, sensors 0.08 m above the sole centres, soles 0.22 m x 0.12 m, COM 0.8 m
# above the ground between them; base frame = world axes, origin on the ground between the feet.
M = 38.0
G = np.array([0.0, 0.0, -9.81])
WEIGHT = M * 9.81
HALF = np.array([[0.11, 0.06], [0.11, 0.06]])
MU = 0.7


def feet(com=(0.0, 0.0, 0.8), sole_rotation=None, half=HALF):
    """Keyword arguments of :func:`optimisation` for the two-foot stance."""
    sole = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]])
    sensor = sole + [0.0, 0.0, 0.08]
    R = np.stack([np.eye(3)] * 2) if sole_rotation is None else sole_rotation
    return dict(supported_mass=M, gravity=G, com_to_sensor=sensor - np.asarray(com),
                sole_offset=sole - sensor, sole_rotation=R, sole_half_extent=np.asarray(half))


def balance_residuals(F, T, kw):
    """Eq. 8 and Eq. 11 residuals, N and N·m."""
    r = kw["com_to_sensor"]
    return F.sum(axis=0) + kw["supported_mass"] * kw["gravity"], (T + np.cross(r, F)).sum(axis=0)


def sole_wrench(F, T, kw):
    """Force and torque about the sole centre, both in the sole frame: (m, 3) each."""
    R = kw["sole_rotation"]
    f = np.einsum("mji,mj->mi", R, F)
    tau = np.einsum("mji,mj->mi", R, T - np.cross(kw["sole_offset"], F))
    return f, tau


def corner_decomposable(f, tau, X, Y, mu):
    """Can four corner forces in friction pyramids make the sole wrench (f, tau)? (LP)"""
    corners = [np.array([sx * X, sy * Y, 0.0]) for sx in (-1, 1) for sy in (-1, 1)]
    A_eq = np.zeros((6, 12))
    A_ub = []
    for i, c in enumerate(corners):
        A_eq[:3, 3 * i:3 * i + 3] = np.eye(3)
        A_eq[3:, 3 * i:3 * i + 3] = np.column_stack([np.cross(c, e) for e in np.eye(3)])  # c x f
        for axis in (0, 1):
            for sign in (-1.0, 1.0):
                row = np.zeros(12)
                row[3 * i + axis], row[3 * i + 2] = sign, -mu
                A_ub.append(row)
    res = linprog(np.zeros(12), A_ub=np.array(A_ub), b_ub=np.zeros(len(A_ub)), A_eq=A_eq,
                  b_eq=np.concatenate([f, tau]), bounds=[(None, None)] * 12, method="highs")
    return res.status == 0


def assert_within_limits(F, T, kw, mu=MU, min_normal=0.0, tol=1e-6):
    f, tau = sole_wrench(F, T, kw)
    X, Y = kw["sole_half_extent"].T
    assert (f[:, 2] >= min_normal - tol).all()
    assert (np.abs(f[:, 0]) <= mu * f[:, 2] + tol).all()
    assert (np.abs(f[:, 1]) <= mu * f[:, 2] + tol).all()
    cop_x, cop_y = -tau[:, 1] / f[:, 2], tau[:, 0] / f[:, 2]            # tau = cop x f
    assert (np.abs(cop_x) <= X + tol).all() and (np.abs(cop_y) <= Y + tol).all()


def min_norm_balanced(kw, torque_weight=opt.DEFAULT_TORQUE_WEIGHT, ref=None):
    """Equality-constrained least squares by an explicit KKT solve (independent of the module)."""
    r = kw["com_to_sensor"]
    m = len(r)
    A = np.zeros((6, 6 * m))
    for j in range(m):
        A[:3, 6 * j:6 * j + 3] = np.eye(3)
        A[3:, 6 * j:6 * j + 3] = np.column_stack([np.cross(r[j], e) for e in np.eye(3)])
        A[3:, 6 * j + 3:6 * j + 6] = np.eye(3)
    b = np.concatenate([-kw["supported_mass"] * kw["gravity"], np.zeros(3)])
    Q = np.diag(np.tile([1, 1, 1, torque_weight, torque_weight, torque_weight], m))
    y = np.zeros(6 * m) if ref is None else ref.ravel()
    K = np.block([[2 * Q, A.T], [A, np.zeros((6, 6))]])
    x = np.linalg.solve(K, np.concatenate([2 * Q @ y, b]))[:6 * m].reshape(m, 6)
    return x[:, :3], x[:, 3:]


def test_optimisation_splits_weight_equally_on_symmetric_feet():
    F, T = optimisation(**feet())
    np.testing.assert_allclose(F, [[0.0, 0.0, WEIGHT / 2], [0.0, 0.0, WEIGHT / 2]], atol=1e-9)
    np.testing.assert_allclose(T, 0.0, atol=1e-9)


@pytest.mark.parametrize(
    "case",
    ["min_norm", "offset_com", "sensors", "infeasible", "single", "tilted"],
)
def test_optimisation_satisfies_balance(case):
    com = {"offset_com": (0.03, 0.04, 0.8), "infeasible": (0.0, 0.3, 0.8), "single": (0.02, 0.1, 0.8)}
    kw = feet(com=com.get(case, (0.0, 0.0, 0.8)))
    extra = {}
    if case == "sensors":
        extra = dict(F_s=[[30.0, 50.0, 250.0], [-10.0, -5.0, 90.0]], T_s=[[3.0, -8.0, 2.0], [1.0, 0.5, -4.0]])
    if case == "single":
        extra = dict(in_contact=[True, False])
    if case == "tilted":
        c, s = np.cos(0.2), np.sin(0.2)
        kw["sole_rotation"] = np.stack([[[1, 0, 0], [0, c, -s], [0, s, c]],
                                        [[c, 0, s], [0, 1, 0], [-s, 0, c]]]).astype(float)
    res = optimisation_result(**kw, **extra)
    e8, e11 = balance_residuals(res.F, res.T, kw)
    assert np.abs(e8).max() < 1e-8 and np.abs(e11).max() < 1e-8
    assert res.feasible == (case not in ("infeasible",))


def test_optimisation_respects_contact_limits_when_sensors_break_them():
    # Readings with a large internal force, a CoP off the sole and sideways slip: the result
    # must pull every limit back while staying balanced.
    kw = feet(com=(0.02, -0.03, 0.8))
    F_s = np.array([[0.0, 160.0, 220.0], [40.0, -160.0, 150.0]])
    T_s = np.array([[25.0, -30.0, 9.0], [-5.0, 20.0, -9.0]])
    res = optimisation_result(**kw, F_s=F_s, T_s=T_s, min_normal=30.0)
    assert res.feasible and res.status == "optimal"
    assert_within_limits(res.F, res.T, kw, min_normal=30.0)
    f, tau = sole_wrench(res.F, res.T, kw)
    for j in range(2):
        assert corner_decomposable(f[j], tau[j] * (1 - 1e-9), *HALF[j], MU * (1 + 1e-9))
    # Some limit is active, so the answer is not the reading.
    assert np.abs(res.F - F_s).max() > 1.0


def test_optimisation_single_support_gives_unique_balanced_wrench():
    kw = feet(com=(0.05, 0.1, 0.8))                    # above the front of the left sole
    res = optimisation_result(**kw, in_contact=[True, False],
                              F_s=[[10.0, 3.0, 300.0], [1.0, 1.0, 1.0]], T_s=np.ones((2, 3)))
    F_expected = -M * G
    T_expected = -np.cross(kw["com_to_sensor"][0], F_expected)
    np.testing.assert_allclose(res.F[0], F_expected, atol=1e-9)
    np.testing.assert_allclose(res.T[0], T_expected, atol=1e-9)
    np.testing.assert_array_equal(res.F[1], 0.0)
    np.testing.assert_array_equal(res.T[1], 0.0)
    assert res.feasible
    # The CoP is the COM's ground projection: 5 cm forward of the sole centre, on its axis.
    f, tau = sole_wrench(res.F, res.T, kw)
    np.testing.assert_allclose([-tau[0, 1] / f[0, 2], tau[0, 0] / f[0, 2]], [0.05, 0.0], atol=1e-12)


@pytest.mark.parametrize(("com", "feasible"), [((0.10, 0.1, 0.8), True), ((0.12, 0.1, 0.8), False),
                                               ((0.0, 0.155, 0.8), True), ((0.0, 0.165, 0.8), False)])
def test_optimisation_single_support_is_feasible_only_with_com_over_the_sole(com, feasible):
    # Sole x half length 0.11 m, y half width 0.06 m: a torque about x moves the CoP along y.
    res = optimisation_result(**feet(com=com), in_contact=[True, False])
    assert res.feasible == feasible
    assert res.status == ("optimal" if feasible else "infeasible")
    np.testing.assert_allclose(res.F[0], -M * G, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-25.0, 25.0), min_size=6, max_size=6))
def test_optimisation_returns_a_feasible_balanced_reference(z):
    kw = feet(com=(0.01, 0.02, 0.8))
    F0, T0 = min_norm_balanced(kw)
    r = kw["com_to_sensor"]
    A = np.hstack([np.vstack([np.eye(3), np.column_stack([np.cross(r[j], e) for e in np.eye(3)])]) if
                   k == 0 else np.vstack([np.zeros((3, 3)), np.eye(3)])
                   for j in range(2) for k in range(2)])
    W = np.hstack([F0, T0]).ravel() + null_space(A) @ np.array(z)        # balanced by construction
    F_s, T_s = W.reshape(2, 6)[:, :3], W.reshape(2, 6)[:, 3:]
    C, d = contact_limits(kw["sole_offset"], kw["sole_rotation"], HALF, MU)
    margin = np.einsum("mrk,mk->mr", C, W.reshape(2, 6)) - d
    assume(margin.min() > 1e-3)
    F, T = optimisation(**kw, F_s=F_s, T_s=T_s)
    np.testing.assert_allclose(F, F_s, atol=1e-6)
    np.testing.assert_allclose(T, T_s, atol=1e-6)


@pytest.mark.parametrize(("com", "min_normal"), [((0.0, 0.3, 0.8), 0.0), ((0.0, 0.0, 0.8), 200.0),
                                                 ((0.4, 0.0, 0.8), 0.0)])
def test_optimisation_falls_back_to_least_squares_when_infeasible(com, min_normal):
    kw = feet(com=com)
    res = optimisation_result(**kw, min_normal=min_normal)
    assert not res.feasible and res.status == "infeasible"
    assert np.isfinite(res.F).all() and np.isfinite(res.T).all()
    F_ls, T_ls = min_norm_balanced(kw)
    np.testing.assert_allclose(res.F, F_ls, atol=1e-8)
    np.testing.assert_allclose(res.T, T_ls, atol=1e-8)
    # With readings, the fallback is the balanced wrench closest to them.
    F_s = np.array([[0.0, 0.0, 100.0], [0.0, 0.0, 300.0]])
    T_s = np.array([[1.0, 2.0, 3.0], [-1.0, 0.0, 0.5]])
    res = optimisation_result(**kw, F_s=F_s, T_s=T_s, min_normal=min_normal)
    F_ls, T_ls = min_norm_balanced(kw, ref=np.hstack([F_s, T_s]))
    assert not res.feasible
    np.testing.assert_allclose(res.F, F_ls, atol=1e-8)
    np.testing.assert_allclose(res.T, T_ls, atol=1e-8)


@pytest.mark.parametrize("scale", [0.0, 1e-12, 1e-3, 1e3, 1e9, 1e150])
def test_optimisation_common_scale_on_sensors_stays_finite_and_balanced(scale):
    kw = feet(com=(0.02, 0.01, 0.8))
    F_s = scale * np.array([[5.0, 20.0, 190.0], [-3.0, -20.0, 180.0]])
    T_s = scale * np.array([[1.0, 2.0, 0.5], [0.0, 1.0, -0.3]])
    res = optimisation_result(**kw, F_s=F_s, T_s=T_s)
    assert np.isfinite(res.F).all() and np.isfinite(res.T).all()
    e8, e11 = balance_residuals(res.F, res.T, kw)
    assert np.abs(e8).max() < 1e-8 * max(1.0, scale) and np.abs(e11).max() < 1e-8 * max(1.0, scale)
    if scale == 0.0:                                      # zero readings: the minimum-norm split
        F0, T0 = optimisation(**kw)
        np.testing.assert_allclose(res.F, F0, atol=1e-9)
        np.testing.assert_allclose(res.T, T0, atol=1e-9)


def test_optimisation_no_contact_gives_zeros():
    res = optimisation_result(**feet(), in_contact=[False, False])
    assert res.status == "no_contact" and not res.feasible
    np.testing.assert_array_equal(res.F, np.zeros((2, 3)))
    np.testing.assert_array_equal(res.T, np.zeros((2, 3)))


def test_optimisation_is_the_closest_feasible_wrench_to_the_sensors():
    # Independent oracle: SLSQP over four corner forces per sole (each in its friction pyramid),
    # whose wrench set is the sole's contact wrench cone; the optimal wrench is unique.
    kw = feet(com=(0.03, -0.02, 0.8))
    F_s = np.array([[60.0, 120.0, 260.0], [-20.0, -40.0, 80.0]])
    T_s = np.array([[15.0, -20.0, 6.0], [-2.0, 8.0, -5.0]])
    tw = opt.DEFAULT_TORQUE_WEIGHT
    corners = [np.array([sx * 0.11, sy * 0.06, 0.0]) for sx in (-1, 1) for sy in (-1, 1)]

    def wrench(u):
        fc = u.reshape(2, 4, 3)
        F = fc.sum(axis=1)
        T = np.array([sum(np.cross(c + kw["sole_offset"][j], fc[j, i]) for i, c in enumerate(corners))
                      for j in range(2)])
        return F, T

    def cost(u):
        F, T = wrench(u)
        return (np.sum((F - F_s) ** 2) + tw * np.sum((T - T_s) ** 2)) / WEIGHT ** 2

    def eq(u):
        e8, e11 = balance_residuals(*wrench(u), kw)
        return np.concatenate([e8, e11]) / WEIGHT

    def pyramids(u):
        fc = u.reshape(-1, 3)
        return np.concatenate([MU * fc[:, 2] - fc[:, 0], MU * fc[:, 2] + fc[:, 0],
                               MU * fc[:, 2] - fc[:, 1], MU * fc[:, 2] + fc[:, 1]]) / WEIGHT

    u0 = np.tile([0.0, 0.0, WEIGHT / 8], 8)
    ref = minimize(cost, u0, method="SLSQP", constraints=[{"type": "eq", "fun": eq},
                                                          {"type": "ineq", "fun": pyramids}],
                   options={"ftol": 1e-15, "maxiter": 500})
    assert ref.success
    F_ref, T_ref = wrench(ref.x)
    F, T = optimisation(**kw, F_s=F_s, T_s=T_s)
    np.testing.assert_allclose(F, F_ref, atol=1e-3 * WEIGHT)
    np.testing.assert_allclose(T, T_ref, atol=1e-4 * WEIGHT)


def test_contact_limits_equal_corner_force_decomposition():
    # The rows (with yaw friction) are exactly the wrenches four corner forces can make.
    rng = np.random.default_rng(3)
    X, Y = 0.11, 0.06
    C, d = contact_limits(np.zeros((1, 3)), np.eye(3)[None], [[X, Y]], MU)
    agree = 0
    for _ in range(300):
        f = rng.uniform([-0.8, -0.8, 0.0], [0.8, 0.8, 1.0])
        tau = rng.uniform(-0.12, 0.12, size=3) * [1.0, 1.0, 0.5]
        margin = (C[0] @ np.concatenate([f, tau]) - d) / np.linalg.norm(C[0], axis=1)
        if abs(margin.min()) < 1e-6:
            continue
        assert corner_decomposable(f, tau, X, Y, MU) == (margin.min() > 0.0)
        agree += 1
    assert agree > 250


def test_contact_limits_cop_axes_follow_the_sole_frame():
    # A sole yawed 90°: its x axis is the base y axis. A CoP 0.1 m along the base y axis is
    # 0.1 m along the sole's length (half length 0.11): allowed; 0.1 m across it is not.
    R = np.array([[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    C, d = contact_limits(np.zeros((1, 3)), R, [[0.11, 0.06]], MU)
    F = np.array([0.0, 0.0, 100.0])
    along = np.concatenate([F, np.cross([0.0, 0.1, 0.0], F)])
    across = np.concatenate([F, np.cross([0.1, 0.0, 0.0], F)])
    assert (C[0] @ along - d).min() >= 0.0
    assert (C[0] @ across - d).min() < 0.0
    # The torque is taken about the sole centre: an offset sole shifts the allowed region.
    C, d = contact_limits(np.array([[0.0, 0.1, -0.08]]), R, [[0.11, 0.06]], MU)
    centred = np.concatenate([F, np.cross([0.0, 0.1, -0.08], F)])
    assert (C[0] @ centred - d).min() >= -1e-12
    assert len(d) == 17 and len(contact_limits(np.zeros((1, 3)), R, [[0.11, 0.06]], yaw_friction=False)[1]) == 9


def test_optimisation_is_frame_invariant():
    # Unlike the proportional split, the QP uses only rotation-invariant norms and limits.
    kw = feet(com=(0.03, -0.02, 0.8))
    F_s = np.array([[60.0, 120.0, 260.0], [-20.0, -40.0, 80.0]])
    T_s = np.array([[15.0, -20.0, 6.0], [-2.0, 8.0, -5.0]])
    F, T = optimisation(**kw, F_s=F_s, T_s=T_s)
    a, b = 0.4, -0.7
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    Q = Rz @ Rx
    kw_rot = dict(kw, gravity=Q @ G, com_to_sensor=kw["com_to_sensor"] @ Q.T,
                  sole_offset=kw["sole_offset"] @ Q.T, sole_rotation=Q @ kw["sole_rotation"])
    F_r, T_r = optimisation(**kw_rot, F_s=F_s @ Q.T, T_s=T_s @ Q.T)
    np.testing.assert_allclose(F_r, F @ Q.T, atol=1e-6)
    np.testing.assert_allclose(T_r, T @ Q.T, atol=1e-6)


@pytest.mark.skipif(opt._daqp is None, reason="daqp not installed")
@pytest.mark.parametrize("com", [(0.0, 0.0, 0.8), (0.03, -0.02, 0.8), (0.0, 0.3, 0.8)])
def test_optimisation_daqp_and_slsqp_agree(com):
    kw = feet(com=com)
    F_s = np.array([[60.0, 120.0, 260.0], [-20.0, -40.0, 80.0]])
    T_s = np.array([[15.0, -20.0, 6.0], [-2.0, 8.0, -5.0]])
    a = optimisation_result(**kw, F_s=F_s, T_s=T_s, solver="daqp")
    b = optimisation_result(**kw, F_s=F_s, T_s=T_s, solver="slsqp")
    assert a.feasible == b.feasible
    np.testing.assert_allclose(a.F, b.F, atol=1e-5 * WEIGHT)
    np.testing.assert_allclose(a.T, b.T, atol=1e-5 * WEIGHT)


def test_optimisation_without_daqp_warns_and_uses_slsqp(monkeypatch):
    kw = feet(com=(0.03, -0.02, 0.8))
    F_s = np.array([[60.0, 120.0, 260.0], [-20.0, -40.0, 80.0]])
    T_s = np.array([[15.0, -20.0, 6.0], [-2.0, 8.0, -5.0]])
    expected = optimisation_result(**kw, F_s=F_s, T_s=T_s, solver="slsqp")
    monkeypatch.setattr(opt, "_daqp", None)
    with pytest.warns(RuntimeWarning, match="daqp"):
        res = optimisation_result(**kw, F_s=F_s, T_s=T_s)
    np.testing.assert_array_equal(res.F, expected.F)
    with pytest.raises(ImportError, match="daqp"):
        optimisation(**kw, solver="daqp")
    infeasible = optimisation_result(**feet(com=(0.0, 0.3, 0.8)), solver="slsqp")
    assert infeasible.status == "infeasible" and not infeasible.feasible


def test_optimisation_regularisation_pulls_towards_min_norm():
    kw = feet()
    F_s = np.array([[0.0, 20.0, 186.39], [0.0, -20.0, 186.39]])          # feasible, balanced
    F, _ = optimisation(**kw, F_s=F_s, T_s=np.zeros((2, 3)), regularisation=1.0)
    np.testing.assert_allclose(F[:, 1], [10.0, -10.0], atol=1e-6)       # shrunk by 1/(1+1)


ARRAY_ARGS = ["gravity", "com_to_sensor", "sole_offset", "sole_rotation", "sole_half_extent", "F_s", "T_s"]


def full_args():
    return dict(feet(), F_s=np.array([[0.0, 0.0, 186.0], [0.0, 0.0, 186.0]]), T_s=np.zeros((2, 3)))


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(ARRAY_ARGS), st.integers(0, 100), st.sampled_from([np.nan, np.inf, -np.inf]))
def test_optimisation_rejects_non_finite_inputs(name, position, bad):
    kw = full_args()
    x = np.array(kw[name], dtype=float)
    x.flat[position % x.size] = bad
    kw[name] = x
    with pytest.raises(ValueError, match=name):
        optimisation(**kw)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(ARRAY_ARGS + ["in_contact"]), st.integers(1, 4))
def test_optimisation_rejects_wrong_shapes(name, rows):
    kw = full_args()
    kw["in_contact"] = np.array([True, True])
    x = np.asarray(kw[name])
    shape = list(x.shape)
    if name == "gravity":
        shape = [rows + 3]                                        # (4,) ... (7,)
    elif name == "com_to_sensor":
        shape[-1] = 2 + 2 * (rows % 2)                            # (2, 2) or (2, 4)
    else:
        shape[0] = 2 + rows                                       # m disagrees with com_to_sensor
    kw[name] = np.resize(x, shape)
    with pytest.raises(ValueError):
        optimisation(**kw)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (dict(supported_mass=-1.0), "supported_mass"),
        (dict(supported_mass=np.nan), "supported_mass"),
        (dict(gravity=np.zeros(3)), "gravity"),
        (dict(mu=-0.1), "mu"),
        (dict(mu=np.inf), "mu"),
        (dict(min_normal=-1.0), "min_normal"),
        (dict(sensor_weight=0.0), "sensor_weight"),
        (dict(torque_weight=-1.0), "torque_weight"),
        (dict(regularisation=np.nan), "regularisation"),
        (dict(sole_half_extent=-HALF), "sole_half_extent"),
        (dict(sole_rotation=np.stack([np.eye(3), 2 * np.eye(3)])), "sole_rotation"),
        (dict(sole_rotation=np.stack([np.eye(3), -np.eye(3)])), "sole_rotation"),
        (dict(T_s=None), "both"),
        (dict(solver="cvx"), "solver"),
        (dict(com_to_sensor=np.zeros((0, 3))), "com_to_sensor"),
    ],
)
def test_optimisation_rejects_bad_values(change, match):
    kw = dict(full_args(), **change)
    with pytest.raises(ValueError, match=match):
        optimisation(**kw)
