"""The built-in HRP-4-class humanoid: published HRP-4 numbers, structure, and a stiff-PD stance."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from propgc_env.robots import hrp4

G = 9.81
OBJ_BODY, OBJ_JOINT = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT


@pytest.fixture(scope="module")
def robot():
    return hrp4.build()


def _body(m, name):
    return mujoco.mj_name2id(m, OBJ_BODY, name)


def _dof(m, joint):
    return m.jnt_dofadr[mujoco.mj_name2id(m, OBJ_JOINT, joint)]


@pytest.fixture(scope="module")
def stance(robot):
    """3 s standing in the posture under the robot's stiff PD (no feedforward)."""
    m, cfg = robot.model, robot.config
    d = mujoco.MjData(m)
    d.qpos[:] = robot.initial_qpos()
    mujoco.mj_forward(m, d)
    qadr = m.jnt_qposadr[m.actuator_trnid[:, 0]]
    vadr = m.jnt_dofadr[m.actuator_trnid[:, 0]]
    feet = [_body(m, c.sole_body) for c in cfg.contacts]
    start = dict(base_z=d.qpos[2], feet=d.xpos[feet, :2].copy())
    at_2s = {}
    for step in range(3000):
        d.ctrl[:] = robot.kp * (robot.q_nominal - d.qpos[qadr]) - robot.kd * d.qvel[vadr]
        mujoco.mj_step(m, d)
        if step == 1999:
            at_2s = dict(base_z=d.qpos[2], feet=d.xpos[feet, :2].copy())
    return d, start, at_2s


def test_name_and_api(robot):
    assert hrp4.NAME == "hrp4_class" == robot.config.name
    assert robot.config.base_body == "WAIST"
    assert robot.config.knees == ("R_KNEE_P", "L_KNEE_P")
    assert robot.config.hips == ("R_HIP_P", "L_HIP_P")
    assert robot.config.load_bodies == ("R_ELBOW_P_LINK", "L_ELBOW_P_LINK")


def test_total_mass_is_hrp4s_39_kg(robot):
    assert robot.model.body_subtreemass[0] == pytest.approx(39.0, abs=0.5)


def test_standing_height_is_hrp4s_1514_mm(robot):
    m = robot.model
    d = mujoco.MjData(m)  # qpos0: all joints 0, base at the straight-knee standing height
    mujoco.mj_forward(m, d)
    tops = [d.geom_xpos[g, 2] + m.geom_aabb[g, 2] + m.geom_aabb[g, 5]
            for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
    assert max(tops) == pytest.approx(1.514, abs=0.02)
    # and the soles are on the floor there
    soles = [d.xpos[_body(m, c.sole_body), 2] for c in robot.config.contacts]
    np.testing.assert_allclose(soles, 0.0, atol=1e-9)


def test_37_hinge_dof_split_like_hrp4(robot):
    m, groups = robot.model, robot.config.groups
    hinges = [mujoco.mj_id2name(m, OBJ_JOINT, j) for j in range(m.njnt)
              if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert len(hinges) == 37 == m.nu
    assert m.nv == 37 + 6
    for side in "RL":
        assert len([j for j in groups["arms"] + groups["hands"] if j.startswith(side)]) == 9
        assert len([j for j in groups["legs"] + groups["toes"] if j.startswith(side)]) == 7
    assert {g: len(j) for g, j in groups.items()} == {
        "legs": 12, "toes": 2, "torso": 3, "head": 2, "arms": 14, "hands": 4}


def test_every_actuated_joint_in_exactly_one_group(robot):
    cfg = robot.config
    for joint in robot.joints:
        assert sum(joint in members for members in cfg.groups.values()) == 1, joint
    assert sorted(j for members in cfg.groups.values() for j in members) == sorted(robot.joints)


def test_one_motor_per_joint_limited_by_its_torque(robot):
    m = robot.model
    for a in range(m.nu):
        joint = mujoco.mj_id2name(m, OBJ_JOINT, m.actuator_trnid[a, 0])
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) == f"{joint}_motor"
        assert m.actuator_gear[a, 0] == 1.0
        assert m.actuator_ctrllimited[a] and m.actuator_forcelimited[a]
        np.testing.assert_array_equal(m.actuator_ctrlrange[a], m.actuator_forcerange[a])
    limit = dict(zip(robot.joints, robot.torque_limit))
    assert 100 <= limit["R_KNEE_P"] <= 150 and 100 <= limit["L_HIP_P"] <= 150
    assert 20 <= limit["R_SHOULDER_P"] <= 50 and 5 <= limit["R_WRIST_P"] <= 10
    assert limit["R_HAND_J0"] <= 10


def test_imu_and_ft_sensors_where_hrp4_has_them(robot):
    m = robot.model
    site_body = lambda s: mujoco.mj_id2name(m, OBJ_BODY, m.site_bodyid[m.site(s).id])
    assert site_body("imu") == "WAIST"
    imu = (("imu_gyro", "GYRO"), ("imu_acc", "ACCELEROMETER"), ("imu_quat", "FRAMEQUAT"))
    for name, kind in imu:
        assert m.sensor(name).type == getattr(mujoco.mjtSensor, f"mjSENS_{kind}")
    for c in robot.config.contacts:
        ft = _body(m, c.sensor_body)
        assert site_body(c.site) == c.sensor_body
        assert m.sensor(c.force_sensor).type == mujoco.mjtSensor.mjSENS_FORCE
        assert m.sensor(c.torque_sensor).type == mujoco.mjtSensor.mjSENS_TORQUE
        assert m.body_jntnum[ft] == 0  # welded under the ankle roll link
        assert mujoco.mj_id2name(m, OBJ_BODY, m.body_parentid[ft]).endswith("_ANKLE_R_LINK")
        sole = _body(m, c.sole_body)
        assert m.body_parentid[sole] == ft and m.body_jntnum[sole] == 0


def test_mass_below_each_ft_sensor(robot):
    m = robot.model
    for c in robot.config.contacts:
        below = m.body_subtreemass[_body(m, c.sensor_body)]
        assert 0.5 <= below <= 0.8  # sensor + foot + toe, as on HRP-4


def test_only_feet_and_toes_touch_the_floor(robot):
    m = robot.model
    floor = m.geom("floor").id
    for g in range(m.ngeom):
        if g == floor:
            continue
        body = mujoco.mj_id2name(m, OBJ_BODY, m.geom_bodyid[g])
        with_floor = bool(m.geom_contype[g] & m.geom_conaffinity[floor]
                          or m.geom_contype[floor] & m.geom_conaffinity[g])
        assert with_floor == body.endswith(("_FOOT", "_TOE")), body
        for h in range(m.ngeom):  # no self-collision
            if h != floor:
                assert not (m.geom_contype[g] & m.geom_conaffinity[h]), (g, h)


def test_left_is_the_mirror_of_the_right(robot):
    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.initial_qpos()
    mujoco.mj_kinematics(m, d)
    for b in range(m.nbody):
        name = mujoco.mj_id2name(m, OBJ_BODY, b)
        if name.startswith("R_"):
            left = _body(m, "L_" + name[2:])
            assert m.body_mass[left] == m.body_mass[b]
            np.testing.assert_allclose(d.xpos[left], d.xpos[b] * [1, -1, 1], atol=1e-12)


def test_knee_flexion_is_positive_about_y(robot):
    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[_dof(m, "R_KNEE_P") + 1] = 0.5  # qpos index = dof index + 1 past the free joint
    mujoco.mj_kinematics(m, d)
    knee, ankle = d.xpos[_body(m, "R_KNEE_P_LINK")], d.xpos[_body(m, "R_ANKLE_P_LINK")]
    assert ankle[0] < knee[0] - 0.1  # a bent knee puts the ankle behind it
    lo, hi = m.jnt_range[m.joint("R_KNEE_P").id]
    assert lo == 0.0 and hi > 2.0


def test_base_height_puts_the_soles_on_the_floor_in_posture(robot):
    m, cfg = robot.model, robot.config
    d = mujoco.MjData(m)
    d.qpos[:] = robot.initial_qpos()
    mujoco.mj_forward(m, d)
    for c in cfg.contacts:
        sole = _body(m, c.sole_body)
        centre = d.xpos[sole] + d.xmat[sole].reshape(3, 3) @ c.sole_center
        assert centre[2] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(m.key("stand").qpos, robot.initial_qpos())
    # the posture is a half-sit: knees bent, torso upright, arms forward, elbows bent
    post = cfg.posture
    assert post["R_KNEE_P"] > 0.5 and post["R_ELBOW_P"] < -0.5 and post["R_SHOULDER_P"] < 0
    assert post["R_HIP_P"] + post["R_KNEE_P"] + post["R_ANKLE_P"] == pytest.approx(0.0)
    # and the COM is above the middle of the support polygon
    centres = [d.xpos[_body(m, c.sole_body)] + c.sole_center for c in cfg.contacts]
    np.testing.assert_allclose(d.subtree_com[0, :2], np.mean(centres, axis=0)[:2], atol=0.005)


def test_stiff_pd_at_1ms_is_within_the_stability_margin(robot):
    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.initial_qpos()
    mujoco.mj_forward(m, d)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass)  # MuJoCo 4: mj_fullM(m, d, dst)
    dofs = m.jnt_dofadr[m.actuator_trnid[:, 0]]
    inertia = 1.0 / np.diag(np.linalg.inv(mass))[dofs]  # every other DOF free: the smallest
    dt = m.opt.timestep
    assert dt == 0.001
    assert np.all(np.sqrt(robot.kp / inertia) * dt < 0.2)
    assert np.all(robot.kd * dt / inertia < 0.5)


def test_stands_under_stiff_pd_without_falling_or_sliding(robot, stance):
    _, start, at_2s = stance
    assert start["base_z"] - at_2s["base_z"] < 0.02
    assert np.max(np.linalg.norm(at_2s["feet"] - start["feet"], axis=1)) < 0.005


def test_right_knee_carries_about_minus_20_nm_like_table_1(robot, stance):
    d, _, _ = stance
    m = robot.model
    assert np.max(np.abs(d.qvel)) < 1e-2  # still
    tau = d.qfrc_actuator[_dof(m, "R_KNEE_P")]
    assert -25.0 <= tau <= -15.0
    assert d.qfrc_actuator[_dof(m, "L_KNEE_P")] == pytest.approx(tau, abs=0.5)


def test_ft_sensors_carry_the_weight_above_them(robot, stance):
    d, _, _ = stance
    m, cfg = robot.model, robot.config
    below = sum(m.body_subtreemass[_body(m, c.sensor_body)] for c in cfg.contacts)
    supported = (m.body_subtreemass[0] - below) * G
    # MuJoCo's force sensor: force the parent exerts on the site's body, in the site frame;
    # the supported part receives the opposite.
    lift = [-(d.site(c.site).xmat.reshape(3, 3) @ d.sensor(c.force_sensor).data)[2]
            for c in cfg.contacts]
    assert sum(lift) == pytest.approx(supported, rel=0.02)
    for f in lift:
        assert f == pytest.approx(supported / 2, rel=0.05)



def _hip_gravity_torque(m, d, robot, hips):
    """Gravity compensation of the hip joints in a symmetric double stance (the proportional
    split's answer there): each sensor carries half the supported weight at the supported COM,
    plus the leg's own weight above its sensor; tau_gc = -a . moment about the joint anchor."""
    ft = [_body(m, c.sensor_body) for c in robot.config.contacts]
    mass, com = m.body_subtreemass, d.subtree_com
    supported = mass[0] - sum(mass[f] for f in ft)
    c = (mass[0] * com[0] - sum(mass[f] * com[f] for f in ft)) / supported
    tau = []
    for joint, f in zip(hips, ft):
        j = mujoco.mj_name2id(m, OBJ_JOINT, joint)
        b, p, a = m.jnt_bodyid[j], d.xanchor[j], d.xaxis[j]
        m_leg = mass[b] - mass[f]
        c_leg = (mass[b] * com[b] - mass[f] * com[f]) / m_leg
        lift = np.array([0.0, 0.0, supported * G / 2])
        tau.append(-a @ (np.cross(c - p, lift) + np.cross(c_leg - p, [0.0, 0.0, -m_leg * G])))
    return np.array(tau)


def test_hips_under_impedance_hold_the_papers_heaviest_load(robot):
    """Fig. 4: hips under impedance (K = 100, D = 5) with gravity compensation, everything else
    stiff; L4 = 10 kg + the 1.3 kg bar hung at the elbows, added over 2 s. The hips yield a few
    degrees (the paper: up to 6.5 deg in simulation), the robot stays up, the heels stay down
    (the stiff toe keeps the sole rigid as the COP moves forward)."""
    m, cfg = robot.model, robot.config
    d = mujoco.MjData(m)
    d.qpos[:] = robot.initial_qpos()
    mujoco.mj_forward(m, d)
    qadr = m.jnt_qposadr[m.actuator_trnid[:, 0]]
    vadr = m.jnt_dofadr[m.actuator_trnid[:, 0]]
    hips = np.flatnonzero(np.isin(robot.joints, cfg.hips))
    kp, kd = robot.kp.copy(), robot.kd.copy()
    kp[hips], kd[hips] = 100.0, 5.0
    feet = [_body(m, c.sole_body) for c in cfg.contacts]
    elbows = [_body(m, b) for b in cfg.load_bodies]
    start_feet, start_z = d.xpos[feet].copy(), d.qpos[2]
    for step in range(3500):
        load = 11.3 * min(1.0, step / 2000)
        d.xfrc_applied[elbows, 2] = -load / 2 * G
        tau = kp * (robot.q_nominal - d.qpos[qadr]) - kd * d.qvel[vadr]
        tau[hips] += _hip_gravity_torque(m, d, robot, [robot.joints[h] for h in hips])
        d.ctrl[:] = tau
        mujoco.mj_step(m, d)
    yield_deg = np.degrees(d.qpos[qadr[hips]] - robot.q_nominal[hips])
    assert np.all((-10.0 < yield_deg) & (yield_deg < -3.0))  # hips flex under the load
    assert start_z - d.qpos[2] < 0.01
    np.testing.assert_allclose(d.xpos[feet], start_feet, atol=0.002)
    foot_pitch = [(d.xmat[f].reshape(3, 3) @ [1, 0, 0])[2] for f in feet]
    np.testing.assert_allclose(foot_pitch, 0.0, atol=0.01)
