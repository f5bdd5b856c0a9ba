"""The generic YAML robot loader: any MJCF humanoid, with F/T sensors added where missing, and
clear errors naming the field of a bad robot file."""

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from propgc_env import robots, sim
from propgc_env.controller import Backbone
from propgc_env.standing import settle
from propgc_env.robots.loader import ConvertedActuatorsWarning, RobotFileError
from conftest import require_booster_t1, require_jvrc1

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "robots"


def test_gym_humanoid_gets_sensors_and_direct_is_exact_on_it():
    """Gymnasium's humanoid.xml has no F/T sensors: the loader adds them at the foot bodies.
    Direct tau_gc equals MuJoCo's static joint torque in any state (here: pressed 5 mm into
    the floor, not balanced), which checks the added sensors' frames and signs."""
    robot = robots.load("gym_humanoid")
    m = robot.model
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, "right_foot_force") >= 0
    d = mujoco.MjData(m)
    d.qpos[:] = robot.initial_qpos()
    d.qpos[2] -= 0.005
    sim.make_static(m, d)
    bb = Backbone(robot, "direct")
    r = sim.read(m, d, bb.idx)
    assert (r.F_s[:, 2] > 50).all()                       # both feet carry load
    truth = sim.static_joint_torque(m, d, bb.idx)
    est = bb.estimate(r, r.F_s, r.T_s, in_contact=np.ones(2, bool))
    np.testing.assert_allclose(est.tau_gc, truth, atol=1e-9)
    assert len(robot.joints) == 17 and robot.torque_limit.max() == pytest.approx(120.0)


def test_standing_height_puts_the_soles_on_the_floor():
    for name in ("hrp4_class", "gym_humanoid"):
        robot = robots.load(name)
        d = mujoco.MjData(robot.model)
        d.qpos[:] = robot.initial_qpos()
        mujoco.mj_forward(robot.model, d)
        depth = min((c.dist for c in d.contact[:d.ncon]), default=np.inf)
        assert abs(depth) < 2e-3, name


def test_jvrc1_loads_with_its_own_sensors():
    require_jvrc1()
    robot = robots.load("jvrc1")
    assert robot.config.contacts[0].force_sensor == "RightFootForceSensor_fsensor"
    assert robot.joint_mask("legs").sum() == 12


def test_booster_t1_servos_become_motors_with_the_joints_limits():
    """The T1 ships with 23 position servos (ctrlrange = joint range, so the old limit was the
    joint range in rad read as N·m): one warning, 23 motors, limits from actuatorfrcrange."""
    require_booster_t1()
    assert "booster_t1" in robots.available()
    with pytest.warns(ConvertedActuatorsWarning, match="23 of 23 actuators"):
        robot = robots.load("booster_t1")
    m = robot.model
    assert m.nu == 23 and not m.actuator_biastype.any() and (m.actuator_gainprm[:, 0] == 1).all()
    limits = dict(zip(robot.joints, robot.torque_limit))
    assert (limits["Right_Knee_Pitch"], limits["Left_Hip_Pitch"], limits["Right_Ankle_Roll"],
            limits["Waist"], limits["Head_pitch"]) == (60.0, 45.0, 15.0, 30.0, 7.0)
    knee = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "Right_Knee_Pitch")]
    neck = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "Head_pitch")]
    assert (m.dof_armature[knee], m.dof_armature[neck]) == (0.005, 0.005)   # the model's own rotor inertia
    assert m.opt.timestep == 0.001 and m.body_subtreemass[1] == pytest.approx(31.614, abs=1e-3)


def test_booster_t1_stands_under_stiff_pd_with_the_model_only_split_not_with_direct():
    """settle() from touch-down with the model-only split: after 3 s the base has sunk less than
    1 mm (the contacts' give), is upright within 0.05 deg and at rest, the joints at the posture.
    With the direct estimator the light joints (armature 0.005 kg m^2) never come to rest, which
    is why the env's standing state falls back to the model-only split."""
    require_booster_t1()
    with pytest.warns(ConvertedActuatorsWarning):
        robot = robots.load("booster_t1")
    data = settle(robot, 3.0, estimator="model_only")
    tilt = np.degrees(np.arccos(data.xmat[1].reshape(3, 3)[2, 2]))
    assert abs(data.qpos[2] - robot.config.base_height) < 1e-3 and tilt < 0.05
    assert np.abs(data.qvel).max() < 1e-4
    q = data.qpos[sim.index(robot).qpos_ids]
    assert np.abs(q - robot.q_nominal).max() < 1e-2
    assert np.abs(settle(robot, 3.0, estimator="direct").qvel).max() > 0.05


def write(tmp_path, raw) -> Path:
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture()
def gym_raw():
    raw = yaml.safe_load((CONFIGS / "gym_humanoid.yaml").read_text())
    return raw


@pytest.mark.parametrize("edit, field", [
    (lambda r: r.pop("base_body"), "base_body"),
    (lambda r: r.update(colour="red"), "colour"),
    (lambda r: r["contacts"][0].pop("sole_center"), "contacts[0].sole_center"),
    (lambda r: r["contacts"][0].update(sensor_body="nope"), "contacts[0].sensor_body"),
    (lambda r: r["contacts"][1].update(sole_half_extent=[0.1]), "contacts[1].sole_half_extent"),
    (lambda r: r["groups"].update(arms=["(right|left)_shoulder[12]"]), "groups"),
    (lambda r: r["groups"]["legs"].append("tail_.*"), "groups.legs"),
    (lambda r: r["posture"].update(tail=0.1), "posture"),
    (lambda r: r["gains"].update(legs={"kp": 1}), "gains.legs"),
    (lambda r: r.update(mjcf="missing.xml"), "mjcf"),
    (lambda r: r.update(knees=["right_knee", "tail"]), "knees"),
])
def test_bad_robot_file_names_the_field(tmp_path, gym_raw, edit, field):
    edit(gym_raw)
    with pytest.raises(RobotFileError, match=field.replace("[", r"\[").replace("]", r"\]")):
        robots.load(write(tmp_path, gym_raw))


def test_unknown_robot_name_lists_the_available_ones():
    with pytest.raises(ValueError, match="hrp4_class"):
        robots.load("asimo")


def test_not_yaml_is_a_clear_error(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text("[unclosed")
    with pytest.raises(RobotFileError, match="cannot read"):
        robots.load(path)
