"""The generic YAML robot loader: any MJCF humanoid, with F/T sensors added where missing, and
clear errors naming the field of a bad robot file."""

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from propgc_env import robots, sim
from propgc_env.controller import Backbone
from propgc_env.robots.loader import RobotFileError
from conftest import require_jvrc1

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
