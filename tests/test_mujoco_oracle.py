"""Estimators + compensation held against MuJoCo's own dynamics (oracles 1,
3 and 4): in a settled static state, tau_gc must equal the torque that holds the state,
``qfrc_bias - qfrc_constraint - J^T xfrc`` on the actuated joints (sim.static_joint_torque).

Tolerances. Direct uses the very sensor wrenches MuJoCo balances against, so it is exact to
round-off: 1e-9 N·m. Proportional replaces the sensors' resultant by the model's weight, so
its error follows how far the state is from static; that is measured by the base's residual
generalized force (sim.base_residual, N and N·m): we allow 1e-6 N·m plus ten times the
residual (the error is a lever arm < 1 m times a force of the residual's size).
"""

import dataclasses

import mujoco
import numpy as np
import pytest

from propgc_env import robots, sim
from propgc_env.controller import Backbone
from propgc_env.standing import settle
from propgc_env.faults import paper_case
from propgc_env.robots.base import Robot
from propgc_env.robots.loader import standing_base_height
from conftest import require_booster_t1, require_jvrc1

ALL_IN = np.ones(2, dtype=bool)


def static_state(robot: Robot, seconds_direct: float, seconds_prop: float, first: str = "direct"):
    data = settle(robot, seconds_direct, first)
    if seconds_prop:
        data = settle(robot, seconds_prop, "proportional", data=data)
    sim.make_static(robot.model, data)
    bb = Backbone(robot, "proportional")
    return data, bb, sim.read(robot.model, data, bb.idx), sim.static_joint_torque(robot.model, data, bb.idx)


def compared(robot: Robot, bb: Backbone) -> np.ndarray:
    """Joints the oracle covers: compensated, and not the JVRC-1 fingers (coupled by equality
    constraints, which are not gravity)."""
    mask = bb.mm.compensated.copy()
    if "hands" in robot.config.groups and robot.config.name == "jvrc1":
        mask &= ~robot.joint_mask("hands")
    return mask


@pytest.fixture(scope="module")
def hrp4():
    robot = robots.load("hrp4_class")
    return (robot, *static_state(robot, 2.0, 3.0))


@pytest.fixture(scope="module")
def jvrc():
    require_jvrc1()
    robot = robots.load("jvrc1")
    return (robot, *static_state(robot, 3.0, 4.0))


@pytest.fixture(scope="module")
def booster():
    """The Booster T1 (position servos converted to motors). Its joints have frictionloss 0.1
    N·m, a constraint force in qfrc_constraint that is not gravity: zeroed here, on the test's
    own copy of the model, so the oracle holds gravity compensation alone."""
    require_booster_t1()
    with pytest.warns(UserWarning, match="23 of 23 actuators"):
        robot = robots.load("booster_t1")
    robot.model.dof_frictionloss[:] = 0.0
    return (robot, *static_state(robot, 3.0, 4.0, first="model_only"))   # direct does not rest on it


def single_support_robot(robot: Robot) -> Robot:
    """The posture shifted over the left foot (hip and ankle roll, feet kept parallel to the
    floor) with the right foot lifted 12 cm and spread outwards; the lean is solved so the COM
    is above the left sole."""
    m = robot.model
    d = mujoco.MjData(m)
    left = robot.config.contacts[1]
    sole = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, left.sole_body)

    def make(lean: float) -> Robot:
        p = dict(robot.config.posture)
        p["L_HIP_R"] = p.get("L_HIP_R", 0.0) - lean
        p["L_ANKLE_R"] = p.get("L_ANKLE_R", 0.0) + lean
        p["R_HIP_R"] = p.get("R_HIP_R", 0.0) - lean - 0.1
        p["R_ANKLE_R"] = p.get("R_ANKLE_R", 0.0) + lean + 0.1
        p["R_HIP_P"] -= 0.3
        p[robot.config.knees[0]] += 0.6
        p["R_ANKLE_P"] -= 0.3
        r = Robot(dataclasses.replace(robot.config, posture=p), m)
        return Robot(dataclasses.replace(r.config, base_height=standing_base_height(r)), m)

    def offset(lean: float) -> float:
        r = make(lean)
        d.qpos[:] = r.initial_qpos()
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        centre = d.xpos[sole] + d.xmat[sole].reshape(3, 3) @ np.array(left.sole_center)
        return d.subtree_com[0][1] - centre[1]

    lo, hi = 0.0, 0.4
    assert offset(lo) < 0 < offset(hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if offset(mid) < 0 else (lo, mid)
    return make(0.5 * (lo + hi))


@pytest.fixture(scope="module", params=["hrp4_class", "jvrc1"])
def single(request):
    """HRP-4-class stands on one flat foot indefinitely. JVRC-1's convex foot mesh touches
    the floor along an edge (2 contacts) and topples after ~1.5 s: taken at 0.8 s it is upright
    but not static (base residual ~16 N), so there only the direct estimate, which is exact in
    any state, is held to the oracle tightly; proportional is held to its residual bound."""
    if request.param == "jvrc1":
        require_jvrc1()
    robot = single_support_robot(robots.load(request.param))
    seconds = (3.0, 2.0) if request.param == "hrp4_class" else (0.8, 0.0)
    return (robot, *static_state(robot, *seconds))


def assert_exact(robot, data, bb, readout, truth, in_contact):
    mask = compared(robot, bb)
    residual = np.abs(sim.base_residual(robot.model, data, bb.idx)).max()
    direct = bb.estimate(readout, readout.F_s, readout.T_s, "direct", in_contact).tau_gc
    prop = bb.estimate(readout, readout.F_s, readout.T_s, "proportional", in_contact).tau_gc
    np.testing.assert_allclose(direct[mask], truth[mask], atol=1e-9)
    np.testing.assert_allclose(prop[mask], truth[mask], atol=1e-6 + 10 * residual)
    return residual


def test_direct_and_proportional_equal_mujoco_static_torque_hrp4(hrp4):
    robot, data, bb, readout, truth = hrp4
    residual = assert_exact(robot, data, bb, readout, truth, ALL_IN)
    assert residual < 1e-4                                   # the state really is static
    knee = robot.joints.index(robot.config.knees[0])
    assert -25.0 < truth[knee] < -15.0                       # the paper's ~-20 N·m


def test_direct_and_proportional_equal_mujoco_static_torque_jvrc1(jvrc):
    robot, data, bb, readout, truth = jvrc
    residual = assert_exact(robot, data, bb, readout, truth, ALL_IN)
    assert residual < 5e-2


def test_direct_and_proportional_equal_mujoco_static_torque_booster_t1(booster):
    robot, data, bb, readout, truth = booster
    residual = assert_exact(robot, data, bb, readout, truth, ALL_IN)
    assert residual < 1e-3                                 # its light joints settle slowly
    knee = robot.joints.index(robot.config.knees[0])
    assert -8.0 < truth[knee] < -5.0                       # the bent knee holds ~6.5 N·m


def test_single_support_matches_mujoco_and_the_swing_leg_is_open_chain(single):
    robot, data, bb, readout, truth = single
    assert readout.F_s[0, 2] < 0 < readout.F_s[1, 2]        # right foot hangs, left carries
    contact = bb.contacts.update(readout.F_s, readout.to_base(readout.gravity))
    assert contact.tolist() == [False, True]
    residual = assert_exact(robot, data, bb, readout, truth, contact)
    if robot.config.name == "hrp4_class":
        assert residual < 1e-3


def test_model_only_misses_the_internal_forces_that_proportional_sees(jvrc):
    robot, data, bb, readout, truth = jvrc
    mask = compared(robot, bb)
    err = {e: np.abs(bb.estimate(readout, readout.F_s, readout.T_s, e, ALL_IN).tau_gc - truth)[mask].max()
           for e in ("proportional", "model_only")}
    assert err["model_only"] > 0.1 > err["proportional"]


def test_common_scale_on_all_sensors_changes_nothing(hrp4):
    robot, data, bb, readout, truth = hrp4
    base = bb.estimate(readout, readout.F_s, readout.T_s, "proportional", ALL_IN).tau_gc
    for scale in (0.5, 1.2, 3.0):
        scaled = bb.estimate(readout, scale * readout.F_s, scale * readout.T_s, "proportional", ALL_IN).tau_gc
        np.testing.assert_allclose(scaled, base, atol=1e-9)
        direct = bb.estimate(readout, scale * readout.F_s, scale * readout.T_s, "direct", ALL_IN).tau_gc
        assert np.abs(direct - base).max() > 0.1 * abs(scale - 1) * np.abs(base).max()


@pytest.mark.parametrize("case", ["rotation", "rotation_neg", "scaling"])
def test_error_on_one_sensor_moves_proportional_knee_less_than_direct(hrp4, case):
    robot, data, bb, readout, truth = hrp4
    knee = robot.joints.index(robot.config.knees[0])
    F, T = paper_case(case).apply(readout.F_s, readout.T_s, np.random.default_rng(0))
    err = {e: abs(bb.estimate(readout, F, T, e, ALL_IN).tau_gc[knee] - truth[knee]) for e in ("direct", "proportional")}
    assert err["proportional"] < 0.6 * err["direct"]


def test_external_load_moves_direct_leg_torque_not_proportional():
    """Oracle 4: 10 kg hung at the elbows (the paper's L4). Direct tau_gc of the legs takes the load's torque
    (it equals the static torque with the load); proportional stays with the posture."""
    robot = robots.load("hrp4_class")
    data = settle(robot, 2.0, "direct")
    sim.make_static(robot.model, data)
    bb = Backbone(robot, "proportional")
    before = sim.read(robot.model, data, bb.idx)
    p0 = bb.estimate(before, before.F_s, before.T_s, "proportional", ALL_IN).tau_gc
    elbows = np.array([mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_BODY, b) for b in robot.config.load_bodies])
    sim.apply_body_forces(data, elbows, np.tile([0.0, 0.0, -5.0 * 9.81], (2, 1)))
    sim.make_static(robot.model, data)          # same posture, sensors now carry the load
    after = sim.read(robot.model, data, bb.idx)
    with_load = sim.static_joint_torque(robot.model, data, bb.idx)
    legs = robot.joint_mask("legs")
    d1 = bb.estimate(after, after.F_s, after.T_s, "direct", ALL_IN).tau_gc
    p1 = bb.estimate(after, after.F_s, after.T_s, "proportional", ALL_IN).tau_gc
    np.testing.assert_allclose(d1[legs], with_load[legs], atol=1e-9)   # direct: load's torque included
    assert np.abs(d1 - p0)[legs].max() > 1.0
    assert np.abs(p1 - p0)[legs].max() < 0.05 * np.abs(d1 - p0)[legs].max()


def test_sensor_convention_matches_a_welded_body_at_rest():
    """MuJoCo's force sensor reads what the parent exerts on the child; the supported part
    (the parent) receives the opposite: F = m g, T = (c - s) x m g, in world."""
    xml = """<mujoco><worldbody><body name="a" pos="0 0 1"><body name="b" pos="0.1 0 0" euler="0 0 90">
    <geom type="sphere" size="0.05" mass="2" pos="0.2 0 0"/><site name="s"/></body></body></worldbody>
    <sensor><force name="f" site="s"/><torque name="t" site="s"/></sensor></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    idx = type("I", (), {})()
    idx.site, idx.force_adr, idx.torque_adr = np.array([0]), np.array([0]), np.array([3])
    F, T = sim.sensor_wrenches_world(d, idx)
    weight = 2.0 * m.opt.gravity
    np.testing.assert_allclose(F[0], weight, atol=1e-9)
    np.testing.assert_allclose(T[0], np.cross(d.xipos[2] - d.site_xpos[0], weight), atol=1e-9)


@pytest.mark.parametrize("estimator", ["proportional", "direct"])
def test_backbone_fast_path_equals_the_public_functions(hrp4, estimator):
    """The backbone's one-call kernel gives what estimation + compensation give step by step,
    on faulted readings off the static balance, with one foot out of contact too."""
    from propgc_env import compensation, estimation
    robot, data, bb, readout, truth = hrp4
    F, T = paper_case("noise").apply(readout.F_s, readout.T_s, np.random.default_rng(5))
    for contact in (ALL_IN, np.array([True, False])):
        fast = bb.estimate(readout, F, T, estimator, contact)
        M, com = compensation.supported_mass_and_com(bb.mm, readout.body_com, contact)
        if estimator == "proportional":
            F_b, T_b = estimation.proportional(F, T, M, readout.to_base(readout.gravity),
                                               readout.to_base(readout.sensor_pos - com), contact)
        else:
            F_b, T_b = estimation.direct(F, T, contact)
        F_w, T_w = readout.to_world(F_b), readout.to_world(T_b)
        tau = compensation.gravity_torque(bb.mm, readout.anchors, readout.axes, readout.body_com,
                                          readout.sensor_pos, F_w, T_w, contact, readout.gravity)
        np.testing.assert_allclose(fast.F, F_w, atol=1e-10)
        np.testing.assert_allclose(fast.T, T_w, atol=1e-10)
        np.testing.assert_allclose(fast.tau_gc, tau, atol=1e-10)
        assert fast.supported_mass == pytest.approx(M)


def test_bad_input_to_compensation_and_backbone_is_a_clear_error(hrp4):
    from propgc_env import compensation
    robot, data, bb, readout, truth = hrp4
    args = [bb.mm, readout.anchors, readout.axes, readout.body_com, readout.sensor_pos,
            readout.F_s, readout.T_s, ALL_IN, readout.gravity]
    bad_F = readout.F_s.copy()
    bad_F[0, 2] = np.nan
    for i, value, match in ((5, bad_F, "F has non-finite"), (5, readout.F_s[:1], "F must have shape"),
                            (7, np.ones(3, bool), "in_contact must have shape"),
                            (3, readout.body_com[:-1], "body_com must have shape")):
        with pytest.raises(ValueError, match=match):
            compensation.gravity_torque(*args[:i], value, *args[i + 1:])
    with pytest.raises(ValueError, match="in_contact"):
        bb.estimate(readout, readout.F_s, readout.T_s, "proportional", np.ones(3, bool))
    with pytest.raises(ValueError, match="in_contact must have shape"):
        compensation.supported_mass_and_com(bb.mm, readout.body_com, [True])
