"""Every compiled kernel is reached only through a check of every array it indexes (issue 10).

Wrong-robot readouts, wrong shapes, wrong dtypes, non-finite values and values beyond the
physical bounds of :mod:`propgc_env.checks` reach no kernel: each public entry point raises a
``ValueError`` naming the argument. The cases that used to corrupt memory (the interpreter
aborted with rc -6 / 134 / 139) run in a subprocess, so the suite survives a regression.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import mujoco
import numpy as np
import pytest

from propgc_env import checks, compensation, contacts, estimation, robots, sim
from propgc_env.controller import Backbone, apply_torque
from propgc_env.faults import (Bias, Dropout, FaultChain, GaussianNoise, Latency, Rotation, Saturation, Scale,
                               UniformNoise)
from propgc_env.impedance import impedance_torque, motor_torque

pytestmark = pytest.mark.kernels

ROOT = Path(__file__).resolve().parents[1]
G = np.array([0.0, 0.0, -9.81])


def standing_state(name: str):
    """(robot, data, backbone, readout) at the robot's initial posture (sensors current)."""
    robot = robots.load(name)
    data = mujoco.MjData(robot.model)
    data.qpos[:] = robot.initial_qpos()
    mujoco.mj_forward(robot.model, data)
    bb = Backbone(robot, "proportional")
    bb.reset(np.random.default_rng(0), data)
    return robot, data, bb, sim.read(robot.model, data, bb.idx)


@pytest.fixture(scope="module")
def hrp4():
    return standing_state("hrp4_class")


@pytest.fixture(scope="module")
def gym():
    return standing_state("gym_humanoid")


def entry_points(robot, bb):
    """Every Backbone entry point that takes a readout, as name -> call(readout)."""
    n = len(robot.joints)
    return {
        "sense": lambda r: bb.sense(r),
        "estimate": lambda r: bb.estimate(r, np.zeros((2, 3)), np.zeros((2, 3))),
        "estimate(in_contact)": lambda r: bb.estimate(r, np.zeros((2, 3)), np.zeros((2, 3)),
                                                      in_contact=np.ones(2, bool)),
        "step": lambda r: bb.step(r, robot.q_nominal, np.zeros(n), robot.kp, robot.kd),
    }


# ---------------------------------------------------------------- readouts of another robot


@pytest.mark.parametrize("reader, user", [("gym", "hrp4"), ("hrp4", "gym")])
@pytest.mark.parametrize("entry", ["sense", "estimate", "estimate(in_contact)", "step"])
def test_a_readout_of_another_robot_is_refused_by_every_entry_point(request, reader, user, entry):
    r = request.getfixturevalue(reader)[3]
    robot, _, bb, _ = request.getfixturevalue(user)
    with pytest.raises(ValueError, match=f"read from robot {r.robot!r}, not {robot.config.name!r}"):
        entry_points(robot, bb)[entry](r)


@pytest.mark.parametrize("entry", ["sense", "estimate", "step"])
def test_a_readout_of_another_robot_under_this_robots_name_is_refused_by_shape(hrp4, gym, entry):
    robot, _, bb, _ = hrp4
    disguised = dataclasses.replace(gym[3], robot=robot.config.name)
    with pytest.raises(ValueError, match=r"readout\.\w+ must be a float64 array of shape"):
        entry_points(robot, bb)[entry](disguised)


# ---------------------------------------------------------------- each field of a readout

FIELDS = ["R_base", "x_base", "F_s", "T_s", "sensor_pos", "sole_pos", "sole_rotation", "anchors", "axes",
          "body_com", "gravity", "q", "qd"]


def wrong_versions(a: np.ndarray):
    """Versions of one array made wrong in shape or dtype (or not an array at all)."""
    return [a[:1], np.concatenate([a, a]), a[..., None], a.astype(int), a.astype(np.float32), a.tolist(), None]


@pytest.mark.parametrize("field", FIELDS)
@pytest.mark.parametrize("entry", ["sense", "estimate", "estimate(in_contact)", "step"])
def test_every_wrong_shape_or_dtype_of_every_field_is_named(hrp4, field, entry):
    robot, _, bb, r = hrp4
    call = entry_points(robot, bb)[entry]
    for bad in wrong_versions(getattr(r, field)):
        with pytest.raises(ValueError, match=rf"readout\.{field} must be a float64 array of shape"):
            call(dataclasses.replace(r, **{field: bad}))


def test_a_readout_without_sole_frames_is_valid_unless_the_optimisation_needs_them(hrp4):
    robot, data, bb, r = hrp4
    bare = sim.read(robot.model, data, bb.idx, soles=False)
    np.testing.assert_array_equal(bb.estimate(bare, r.F_s, r.T_s).tau_gc, bb.estimate(r, r.F_s, r.T_s).tau_gc)
    with pytest.raises(ValueError, match="needs the sole frames"):
        bb.estimate(bare, r.F_s, r.T_s, estimator="optimisation")


BAD_VALUES = [(f, v, msg) for f in FIELDS if f not in ("F_s", "T_s")       # readings: held by sense
              for v, msg in ((np.nan, "non-finite"), (np.inf, "non-finite"), (1e200, "magnitude <="))
              if not (f in ("q", "qd") and v == 1e200)]                     # joint states: finite only


@pytest.mark.parametrize("field, value, message", BAD_VALUES)
def test_non_finite_or_unbounded_readout_values_are_named(hrp4, field, value, message):
    robot, _, bb, r = hrp4
    bad_array = getattr(r, field).copy()
    bad_array.flat[0] = value
    bad = dataclasses.replace(r, **{field: bad_array})
    for entry, call in entry_points(robot, bb).items():
        with pytest.raises(ValueError, match=rf"readout\.{field} .*{message}"):
            call(bad)


def test_zero_gravity_in_a_readout_is_named(hrp4):
    robot, _, bb, r = hrp4
    with pytest.raises(ValueError, match="readout.gravity must be a non-zero vector"):
        bb.estimate(dataclasses.replace(r, gravity=np.zeros(3)), r.F_s, r.T_s)


def test_a_dead_sensor_in_a_readout_is_held_not_refused(hrp4):
    robot, _, bb, r = hrp4
    bb.sense(r)
    dead = r.F_s.copy()
    dead[0] = np.nan
    F, _ = bb.sense(dataclasses.replace(r, F_s=dead))
    np.testing.assert_array_equal(F, r.F_s)                  # the last finite reading, held


def test_a_valid_read_only_readout_passes_the_field_by_field_check(hrp4):
    """The one-call check takes writeable arrays only; a read-only but valid readout is checked
    field by field and accepted."""
    robot, _, bb, r = hrp4
    frozen = {}
    for f in FIELDS:
        frozen[f] = getattr(r, f).copy()
        frozen[f].flags.writeable = False
    F, T = bb.sense(dataclasses.replace(r, **frozen))
    np.testing.assert_array_equal(F, r.F_s)
    np.testing.assert_array_equal(T, r.T_s)


# ---------------------------------------------------------------- the other estimate arguments


@pytest.mark.parametrize("arg, value, match", [
    ("F_s", np.zeros((3, 3)), "F_s must have shape"), ("T_s", np.zeros(6), "T_s must have shape"),
    ("F_s", np.full((2, 3), np.nan), "F_s has non-finite"), ("T_s", np.full((2, 3), np.inf), "T_s has non-finite"),
    ("F_s", np.full((2, 3), 1e10), r"F_s must have entries of magnitude <= 1e\+09 N"),
    ("T_s", np.full((2, 3), 1e13), r"T_s must have entries of magnitude <= 1e\+12 N·m"),
    ("in_contact", np.ones(3, bool), "in_contact must have shape"), ("estimator", "nope", "unknown estimator"),
])
def test_bad_estimate_arguments_are_named(hrp4, arg, value, match):
    robot, _, bb, r = hrp4
    kwargs = dict(F_s=r.F_s, T_s=r.T_s) | {arg: value}
    with pytest.raises(ValueError, match=match):
        bb.estimate(r, **kwargs)


def test_backbone_refuses_a_min_ratio_the_split_cannot_use(hrp4):
    for bad in (0.0, 1e-9, np.nan):
        with pytest.raises(ValueError, match="min_ratio"):
            Backbone(hrp4[0], min_ratio=bad)


@pytest.mark.parametrize("arg", ["q_des", "qd_des", "kp", "kd"])
def test_bad_step_set_points_and_gains_are_named(hrp4, arg):
    robot, _, bb, r = hrp4
    n = len(robot.joints)
    good = dict(q_des=robot.q_nominal, qd_des=np.zeros(n), kp=robot.kp, kd=robot.kd)
    for bad in (np.zeros(n + 1), np.full(n, np.nan)):
        with pytest.raises(ValueError, match=arg):
            bb.step(r, **(good | {arg: bad}))


# ---------------------------------------------------------------- MjData of another model


def test_sim_functions_refuse_data_of_another_model(hrp4, gym):
    robot, data, bb, _ = hrp4
    other_model, other_data = gym[0].model, gym[1]
    calls = {
        "read": lambda: sim.read(robot.model, other_data, bb.idx),
        "read(model)": lambda: sim.read(other_model, other_data, bb.idx),
        "static_joint_torque": lambda: sim.static_joint_torque(robot.model, other_data, bb.idx),
        "base_residual": lambda: sim.base_residual(other_model, other_data, bb.idx),
        "make_static": lambda: sim.make_static(robot.model, other_data),
        "Backbone.reset": lambda: bb.reset(np.random.default_rng(0), other_data),
        "Backbone.update": lambda: Backbone(robot, "proportional").update(other_data),
        "Backbone.update(model_only)": lambda: Backbone(robot, "model_only").update(other_data),
        "apply_torque": lambda: apply_torque(other_data, bb.idx, np.zeros(len(robot.joints))),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match="not an MjData of"):
            call()
    with pytest.raises(ValueError, match="data must be a mujoco.MjData"):
        sim.read(robot.model, "data", bb.idx)


def test_sensor_wrenches_world_checks_the_ids_against_data(hrp4, gym):
    robot, data, bb, _ = hrp4
    with pytest.raises(ValueError, match="idx.site"):
        sim.sensor_wrenches_world(gym[1], bb.idx)              # hrp4's site ids beyond gym's sites
    bad = dataclasses.replace(bb.idx, force_adr=bb.idx.force_adr + data.sensordata.shape[0])
    with pytest.raises(ValueError, match="idx.force_adr"):
        sim.sensor_wrenches_world(data, bad)


@pytest.mark.parametrize("bodies, forces, match", [
    ([1, 1], np.zeros((2, 3)), "bodies"), ([-1], np.zeros((1, 3)), "bodies"), ([10_000], np.zeros((1, 3)), "bodies"),
    ([1.5], np.zeros((1, 3)), "bodies"), ([1, 2], np.zeros((1, 3)), "forces must have shape"),
    ([1], np.full((1, 3), np.nan), "forces has non-finite"), ([1], np.full((1, 3), 1e12), "forces must have entries"),
])
def test_apply_body_forces_checks_bodies_and_forces(hrp4, bodies, forces, match):
    data = mujoco.MjData(hrp4[0].model)
    with pytest.raises(ValueError, match=match):
        sim.apply_body_forces(data, np.array(bodies), forces)
    assert not data.xfrc_applied.any()


def test_apply_torque_checks_tau(hrp4):
    robot, data, bb, _ = hrp4
    d = mujoco.MjData(robot.model)
    for bad in (np.zeros(3), np.full(len(robot.joints), np.nan)):
        with pytest.raises(ValueError, match="tau"):
            apply_torque(d, bb.idx, bad)


# ---------------------------------------------------------------- the contact rule


def test_contact_detector_checks_readings_gravity_and_masks():
    det = contacts.ContactDetector(2, 20.0, 10.0)
    with pytest.raises(ValueError, match=r"F_s must have shape \(2, 3\), got \(5, 3\)"):
        det.update(np.zeros((5, 3)), G)
    with pytest.raises(ValueError, match="gravity must have shape"):
        det.update(np.zeros((2, 3)), G[:2])
    with pytest.raises(ValueError, match="gravity has non-finite"):
        det.update(np.zeros((2, 3)), [0.0, 0.0, np.nan])
    with pytest.raises(ValueError, match="gravity must have entries of magnitude"):
        det.update(np.zeros((2, 3)), [0.0, 0.0, -1e4])
    with pytest.raises(ValueError, match="in_contact must have shape"):
        det.reset(np.ones(5, bool))
    with pytest.raises(AttributeError):
        det.state = np.zeros(1, bool)                      # the hot path writes into it
    det.reset([True, False])
    assert det.state.tolist() == [True, False]
    for n in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="n_limbs"):
            contacts.ContactDetector(n)


# ---------------------------------------------------------------- bounds: results stay finite

R = np.array([[0.0, 0.1, -0.8], [0.0, -0.1, -0.8]])
F_UP = np.array([[0.0, 0.0, 300.0], [0.0, 0.0, 300.0]])


@pytest.mark.parametrize("call, match", [
    (lambda: estimation.proportional(F_UP, np.zeros((2, 3)), 1e308, G, R), r"supported_mass .*1e\+06 kg"),
    (lambda: estimation.proportional(F_UP, np.zeros((2, 3)), 1e5, G, R, mass_scale=100.0), r"mass_scale \* supported_mass"),
    (lambda: estimation.proportional(F_UP, np.zeros((2, 3)), 38.0, G * 1e3, R), r"gravity .*1000 m/s²"),
    (lambda: estimation.proportional(F_UP, np.zeros((2, 3)), 38.0, G, R * 1e4), r"com_to_sensor .*1000 m"),
    (lambda: estimation.proportional(F_UP * 1e10, np.zeros((2, 3)), 38.0, G, R), r"F_s .*1e\+09 N"),
    (lambda: estimation.proportional(F_UP, np.full((2, 3), 1e13), 38.0, G, R), r"T_s .*1e\+12 N·m"),
    (lambda: estimation.proportional(F_UP, np.zeros((2, 3)), 38.0, G, R, min_ratio=1e-9), r"min_ratio must be >= 1e-06"),
    (lambda: estimation.proportional(F_UP, np.zeros((2, 3)), 38.0, G, R, min_ratio=np.nan), "min_ratio must be finite"),
    (lambda: estimation.model_only(1e308, G, R), r"supported_mass .*1e\+06 kg"),
    (lambda: estimation.model_only(38.0, G, R * 1e4), r"com_to_sensor .*1000 m"),
    (lambda: estimation.load_shares(F_UP, G * 1e3, np.ones(2, bool)), "gravity"),
    (lambda: estimation.rotation_onto_e_hat([1e200, 0.0, 0.0]), r"phi .*1e\+150"),
    (lambda: estimation.direct(F_UP * 1e10, np.zeros((2, 3))), "F_s"),
])
def test_inputs_beyond_the_physical_bounds_are_named_with_the_bound(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_estimators_at_every_bound_stay_finite_and_balanced():
    """The largest inputs the bounds allow: the results are finite and Eq. 8 still holds."""
    M, g = checks.MASS.limit, np.full(3, -checks.GRAVITY.limit)
    r = np.array([[1.0, 1.0, -1.0], [-1.0, 1.0, -1.0]]) * checks.LENGTH.limit
    F_s = np.array([[1.0, -1.0, 1.0], [1.0, 1.0, 1.0]]) * checks.FORCE.limit
    T_s = np.array([[1.0, 1.0, 1.0], [-1.0, -1.0, 1.0 - 1e-12]]) * checks.TORQUE.limit   # a vanishing sum
    for F, T in (estimation.proportional(F_s, T_s, M, g, r, min_ratio=estimation.MIN_RATIO_FLOOR),
                 estimation.model_only(M, g, r)):
        assert np.isfinite(F).all() and np.isfinite(T).all()
        np.testing.assert_allclose(F.sum(axis=0), -M * g, rtol=1e-9)


def test_gravity_torque_at_every_bound_stays_finite(hrp4):
    robot, _, bb, r = hrp4
    L = checks.LENGTH.limit
    n, m = bb.mm.joint_sensor.shape
    tau = compensation.gravity_torque(bb.mm, np.full((n, 3), L), r.axes, np.full((robot.model.nbody, 3), -L),
                                      np.full((m, 3), L), np.full((m, 3), checks.FORCE.limit),
                                      np.full((m, 3), checks.TORQUE.limit), np.ones(m, bool),
                                      np.full(3, checks.GRAVITY.limit))
    assert np.isfinite(tau).all()


@pytest.mark.parametrize("arg, scale, match", [
    ("anchors", 1e200, "anchors must have entries of magnitude <= 1000 m"), ("axes", 2.0, "axes"),
    ("body_com", 1e200, "body_com"), ("sensor_pos", 1e200, "sensor_pos"), ("F", 1e200, "F must"),
    ("T", 1e200, "T must"), ("gravity", 1e200, "gravity"),
])
def test_gravity_torque_refuses_unbounded_inputs_by_name(hrp4, arg, scale, match):
    robot, _, bb, r = hrp4
    F_w, T_w = r.to_world(r.F_s) + 1.0, r.to_world(r.T_s) + 1.0        # no zeros: a scale shows
    args = dict(anchors=r.anchors, axes=r.axes, body_com=r.body_com, sensor_pos=r.sensor_pos, F=F_w, T=T_w,
                gravity=r.gravity)
    args[arg] = args[arg] * scale
    with pytest.raises(ValueError, match=match):
        compensation.gravity_torque(bb.mm, in_contact=np.ones(2, bool), **args)


def test_mass_models_refuse_masses_beyond_the_bound(hrp4):
    mm = hrp4[2].mm
    with pytest.raises(ValueError, match="MassModel.body_mass"):
        compensation.MassModel(np.full_like(mm.body_mass, 1e7), mm.joint_subtree, mm.joint_sensor, mm.below,
                               mm.compensated)


# ---------------------------------------------------------------- out= buffers


def out_buffers(n: int):
    ro = np.zeros(n)
    ro.flags.writeable = False
    return {"int": np.zeros(n, int), "bool": np.zeros(n, bool), "float32": np.zeros(n, np.float32),
            "short": np.zeros(n - 1), "strided": np.zeros(2 * n)[::2], "read-only": ro, "list": [0.0] * n}


def test_every_out_buffer_is_checked(hrp4):
    robot, _, bb, r = hrp4
    n = len(robot.joints)
    F_w, T_w = r.to_world(r.F_s), r.to_world(r.T_s)
    calls = {
        "gravity_torque": lambda out: compensation.gravity_torque(bb.mm, r.anchors, r.axes, r.body_com, r.sensor_pos,
                                                                  F_w, T_w, np.ones(2, bool), r.gravity, out),
        "impedance_torque": lambda out: impedance_torque(r.q, r.qd, robot.q_nominal, 0.0, robot.kp, robot.kd, out),
        "motor_torque": lambda out: motor_torque(np.ones(n), np.ones(n), robot.torque_limit, out),
    }
    for name, call in calls.items():
        for label, out in out_buffers(n).items():
            before = np.array(out).copy()
            with pytest.raises(ValueError, match="out must be a writeable, C-contiguous float64 array"):
                call(out)
            np.testing.assert_array_equal(np.array(out), before)      # nothing written
        good = np.empty(n)
        assert call(good) is good


# ---------------------------------------------------------------- impedance and motor torque


@pytest.mark.parametrize("arg", ["q", "qd", "q_des", "qd_des", "kp", "kd"])
def test_impedance_torque_refuses_nan_inf_and_wrong_shapes_by_name(arg):
    good = dict(q=np.zeros(3), qd=np.zeros(3), q_des=np.zeros(3), qd_des=np.zeros(3), kp=np.ones(3), kd=np.ones(3))
    for bad in ([0.0, np.nan, 0.0], [np.inf, 0.0, 0.0], np.zeros((3, 1))) + ((np.zeros(4),) if arg != "q" else ()):
        with pytest.raises(ValueError, match=rf"^{arg} "):            # (q sets n: a longer q is the others' error)
            impedance_torque(**(good | {arg: bad}))
    if arg in ("kp", "kd"):
        with pytest.raises(ValueError, match=rf"{arg} must be finite and >= 0"):
            impedance_torque(**(good | {arg: [1.0, -1.0, 1.0]}))


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
def test_impedance_and_motor_torque_refuse_results_that_overflow():
    with pytest.raises(ValueError, match="tau_imp overflows"):
        impedance_torque([0.0], [1e308], [1e308], [-1e308], [1e308], [1e308])
    with pytest.raises(ValueError, match="overflows"):
        motor_torque([1e308], [1e308], np.inf)


@pytest.mark.parametrize("arg, bad, match", [
    ("tau_imp", [np.nan, 0.0], "tau_imp must be finite"), ("tau_gc", [0.0, np.inf], "tau_gc must be finite"),
    ("limit", [np.nan, 1.0], r"limit must be >= 0 \(inf: unlimited\)"), ("limit", [-1.0, 1.0], "limit must be >= 0"),
    ("tau_gc", [0.0, 0.0, 0.0], "tau_gc must be a scalar or of shape"),
])
def test_motor_torque_refuses_bad_torques_and_limits_by_name(arg, bad, match):
    good = dict(tau_imp=[1.0, 2.0], tau_gc=[0.5, 0.5], limit=[10.0, np.inf])
    with pytest.raises(ValueError, match=match):
        motor_torque(**(good | {arg: bad}))


# ---------------------------------------------------------------- faults are immutable

FAULTS = [UniformNoise(1.0, 1.0), GaussianNoise(1.0, 1.0), Rotation(0.1, 0.2, 0.3), Scale(2.0),
          Bias([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]), Dropout(0.5, "nan"), Latency(2), Saturation(1.0, 1.0)]


@pytest.mark.parametrize("fault", FAULTS, ids=lambda f: type(f).__name__)
def test_fault_parameters_cannot_change_after_construction(fault):
    rng = np.random.default_rng(0)
    F, T = np.ones((2, 3)), np.ones((2, 3))
    expected = fault.apply(F, T, np.random.default_rng(1))
    for f in dataclasses.fields(fault):
        if f.init:
            with pytest.raises(dataclasses.FrozenInstanceError):
                setattr(fault, f.name, np.nan)
    fault.reset(rng)
    again = fault.apply(F, T, np.random.default_rng(1))
    np.testing.assert_array_equal(again[0], expected[0])
    first = next(f for f in dataclasses.fields(fault) if f.init and f.name != "sensors")
    with pytest.raises(ValueError, match=first.name):        # a changed copy is validated again
        dataclasses.replace(fault, **{first.name: np.nan})


def test_a_fault_chain_cannot_be_changed_after_construction():
    chain = FaultChain([Scale(2.0)])
    with pytest.raises(AttributeError):
        chain.faults = ()
    with pytest.raises(ValueError, match=r"F and T must both have shape \(m, 3\)"):
        chain.apply(np.ones((2, 3)), np.ones((3, 3)), np.random.default_rng(0))


# ---------------------------------------------------------------- what used to abort the interpreter


def run_isolated(code: str, env: dict | None = None) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter (a memory corruption kills it, not the suite)."""
    full_env = os.environ | {"PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")} | (env or {})
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=300, cwd=ROOT, env=full_env)


PRELUDE = """
import dataclasses, mujoco, numpy as np
from propgc_env import contacts, robots, sim, estimation
from propgc_env.controller import Backbone
def state(name):
    robot = robots.load(name)
    d = mujoco.MjData(robot.model); d.qpos[:] = robot.initial_qpos(); mujoco.mj_forward(robot.model, d)
    bb = Backbone(robot, "proportional"); bb.reset(np.random.default_rng(0), d)
    return robot, bb, sim.read(robot.model, d, bb.idx)
"""

ABORTED_BEFORE = {      # each aborted or corrupted memory at commit 91438f0
    "step with a readout of another robot (double free, rc 134)": """
        robot, bb, _ = state("hrp4_class"); _, _, r = state("gym_humanoid")
        for _ in range(3):
            try:
                bb.step(r, robot.q_nominal, np.zeros(len(robot.joints)), robot.kp, robot.kd)
            except ValueError as e:
                print("ValueError:", e)
        """,
    "estimate with a readout whose q is short (segfault, rc 139)": """
        robot, bb, r = state("hrp4_class")
        try:
            bb.estimate(dataclasses.replace(r, q=r.q[:1]), r.F_s, r.T_s)
        except ValueError as e:
            print("ValueError:", e)
        """,
    "ContactDetector(2).update with 200000 rows (heap corruption)": """
        det = contacts.ContactDetector(2)
        try:
            det.update(np.tile([0.0, 0.0, 100.0], (200000, 1)), [0.0, 0.0, -9.81])
        except ValueError as e:
            print("ValueError:", e)
        """,
}


@pytest.mark.parametrize("case", list(ABORTED_BEFORE))
def test_cases_that_used_to_corrupt_memory_raise_a_named_error_in_a_clean_process(case):
    res = run_isolated(PRELUDE + textwrap.dedent(ABORTED_BEFORE[case]))
    assert res.returncode == 0, f"rc {res.returncode}: {res.stderr[-2000:]}"
    lines = res.stdout.splitlines()
    assert lines and all(line.startswith("ValueError: ") for line in lines), res.stdout
    assert any(word in res.stdout for word in ("readout", "F_s must have shape")), res.stdout


def test_boundscheck_turns_an_out_of_bounds_write_into_an_index_error(tmp_path):
    """What CI's second pass relies on: under NUMBA_BOUNDSCHECK=1, with a cache of its own
    (numba's on-disk cache ignores the flag and would hand back unchecked code), a kernel
    writing past an array raises IndexError instead of corrupting memory."""
    cache = os.environ.get("NUMBA_CACHE_DIR") if os.environ.get("NUMBA_BOUNDSCHECK") == "1" else str(tmp_path)
    res = run_isolated("""
        import numpy as np
        from propgc_env.contacts import contact_update_kernel
        state = np.zeros(2, dtype=bool)
        try:
            contact_update_kernel(np.tile([0.0, 0.0, 100.0], (5, 1)), np.array([0.0, 0.0, -9.81]), state, 20.0, 10.0)
            print("no error")
        except IndexError as e:
            print("IndexError:", e)
        """, env={"NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": cache})
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.startswith("IndexError"), res.stdout


def test_the_cli_refuses_a_robot_that_cannot_stand_and_an_unwritable_out_in_one_line(tmp_path, capsys):
    """Issue 17's audit: `propgc reproduce table1 --robot gym_humanoid` exited 0 with a Table I in
    which no fault changed anything (the env refuses that robot); `--out` on an unwritable path
    printed a traceback. Both are now one line on stderr and exit status 1, with nothing written."""
    from propgc_env.cli import main
    out = tmp_path / "out"
    assert main(["reproduce", "table1", "--robot", "gym_humanoid", "--quick", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("propgc reproduce: robot 'gym_humanoid' does not stand") and "\n" not in err
    assert not out.exists()
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["reproduce", "table1", "--quick", "--out", str(blocker / "x")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("propgc reproduce: --out") and "\n" not in err


def test_train_refuses_a_seed_out_of_range_before_writing_anything(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "agents.train", "--n-timesteps", "100", "--seed", "-1",
                           "--out", str(tmp_path / "run")], capture_output=True, text=True, timeout=120,
                          cwd=Path(__file__).resolve().parents[1])
    assert proc.returncode == 2 and "--seed must be in [0, 2**32 - 1]" in proc.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("argv", [["--env-kwargs", "action_scale=[0.1"], ["--overrides", "n_envs=[2"]])
def test_train_refuses_a_key_value_that_is_not_yaml_in_one_line_before_writing_anything(argv, tmp_path, capsys):
    """Issue 17's audit: ``--env-kwargs 'action_scale=[0.1'`` gave yaml's traceback."""
    from agents import train
    with pytest.raises(SystemExit) as exit_:
        train.main([*argv, "--n-timesteps", "10", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip()
    assert exit_.value.code == 2 and "\n" not in err and "not valid YAML" in err and argv[1].split("=")[0] in err
    assert not (tmp_path / "run").exists()
