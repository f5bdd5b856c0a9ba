"""Robot YAML files: every field checked at load with the file and the field in the message,
non-motor actuators converted to torque motors (or refused with what to change), and a
hypothesis fuzz of random edits: a clean load (then finite robot arrays, and finite reset
observations for a few) or a RobotFileError naming a field, never NaN out."""

from __future__ import annotations

import itertools
import math
import re
import warnings
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

import propgc_env  # noqa: F401  (registers the env)
from propgc_env import robots
from propgc_env.controller import Backbone, apply_torque
from propgc_env.robots.loader import ConvertedActuatorsWarning, RobotFileError
from conftest import SHARED_ROBOTS, require_jvrc1

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "robots"
GYM_XML = Path(gym.__file__).parent / "envs" / "mujoco" / "assets" / "humanoid.xml"
nan, inf = float("nan"), float("inf")


def raw_of(name: str) -> dict:
    """The content of configs/robots/<name>.yaml, with its MJCF as an absolute path (so the
    edited copy can live anywhere)."""
    raw = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())
    if name == "jvrc1":
        require_jvrc1()
        raw["mjcf"] = str(SHARED_ROBOTS / "jvrc1" / "xml" / "scene.xml")
    return raw


def write(tmp_path: Path, raw: dict, name: str = "robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw))
    return path


def put(*keys_and_value):
    """An edit setting raw[k0][k1]... = value."""
    *keys, value = keys_and_value

    def edit(raw):
        d = raw
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = value
    return edit


def fails_naming(path: Path, field: str, also: str = "") -> None:
    """Loading ``path`` raises a RobotFileError whose message starts with the file and names ``field``."""
    with pytest.raises(RobotFileError) as info:
        robots.load(path)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    assert f"'{field}'" in msg, msg
    assert also in msg, msg
    assert len(msg) < 400, msg


# ----------------------------------------------------------------------------- one test per defect

JVRC_DEFECTS = [
    # (edit of jvrc1.yaml, field named, text in the message)
    (put("gains", "legs", "kp", nan), "gains.legs.kp", "finite"),              # env returned NaN obs
    (put("posture", "R_KNEE", nan), "posture.R_KNEE", "finite"),               # env returned NaN obs
    (put("posture", "R_KNEE", 5.0), "posture.R_KNEE", "in the joint's range [0, 2.61799], got 5.0"),
    (put("gains", "legs", "kp", -100.0), "gains.legs.kp", "[0, "),
    (put("gains", "legs", "kd", -1.0), "gains.legs.kd", "[0, "),
    (put("torque_limits", "legs", nan), "torque_limits.legs", "finite"),
    (put("torque_limits", "legs", -5.0), "torque_limits.legs", "(0, "),
    (put("timestep", 0.0), "timestep", "(0, 0.01]"),                           # was ZeroDivisionError
    (put("timestep", -0.001), "timestep", "(0, 0.01]"),
    (put("timestep", nan), "timestep", "finite"),
    (put("timestep", 0.1), "timestep", "(0, 0.01]"),
    (put("timestep", "1ms"), "timestep", "'1ms'"),                             # was "could not convert"
    (put("base_height", nan), "base_height", "finite"),
    (put("base_height", -0.5), "base_height", "(0, 10]"),
    (put("direct_band_hz", [30.0, 0.25]), "direct_band_hz", "low < high"),
    (put("direct_band_hz", [0.0, 30.0]), "direct_band_hz[0]", "(0, 1000]"),
    (put("direct_band_hz", [0.25]), "direct_band_hz", "list of 2"),
    (put("direct_band_hz", [nan, 30.0]), "direct_band_hz[0]", "finite"),
    (put("contacts", 1, "name", "right_foot"), "contacts[1].name", "also contacts[0]"),
    (put("contacts", 0, "site", "imu"), "contacts[0].site", "on body 'PELVIS_S'"),
    (put("contacts", 1, "site", "rf_force"), "contacts[1].site", "also contacts[0]"),
    (put("contacts", 0, "force_sensor", "RightFootForceSensor_tsensor"), "contacts[0].force_sensor",
     "is not a force sensor"),                                                 # was "is not a rce sensor"
    (put("base_body", "NOPE"), "base_body", "no body 'NOPE'"),                # was "has no free joint"
    (put("base_body", "R_KNEE_S"), "base_body", "no free joint"),
    (put("groups", "legs", ["[RL]_HIP_[PRY", "[RL]_KNEE", "[RL]_ANKLE_[PR]"]), "groups.legs",
     "not a regular expression"),                                              # was a raw re.error
    (put("load_bodies", ["R_ELBOW_P_S"]), "load_bodies", "exactly 2"),        # was IndexError in the env
    (put("load_bodies", ["R_ELBOW_P_S", "L_ELBOW_P_S", "PELVIS_S"]), "load_bodies", "exactly 2"),
    (put("load_bodies", ["R_ELBOW_P_S", "R_ELBOW_P_S"]), "load_bodies", "twice"),
    (put("load_bodies", ["R_ELBOW_P_S", "NOPE"]), "load_bodies[1]", "no body"),
]


def test_jvrc1_contacts_sharing_a_sensor_body_is_an_error(tmp_path):
    raw = raw_of("jvrc1")
    left = raw["contacts"][1]
    left["sensor_body"] = "R_ANKLE_P_S"
    for key in ("site", "force_sensor", "torque_sensor"):
        left.pop(key)
    fails_naming(write(tmp_path, raw), "contacts[1].sensor_body", "also contacts[0]")


GYM_DEFECTS = [
    (put("contacts", 0, "sensor_body", "torso"), "contacts[0].sensor_body", "not below the base"),
    (put("contacts", 0, "sensor_body", "left_shin"), "contacts[1].sensor_body", "limb of its own"),
    (put("contacts", 0, "sole_body", "left_foot"), "contacts[0].sole_body", "not below the sensor body"),
    (put("contacts", 0, "sole_center", [nan, 0.0, 0.0]), "contacts[0].sole_center[0]", "finite"),
    (put("contacts", 0, "sole_half_extent", [-0.03, 0.03]), "contacts[0].sole_half_extent[0]", "(0, 1]"),
    (put("gains", "legs", "kp", "stiff"), "gains.legs.kp", "'stiff'"),
    (put("gains", "tail", {"kp": 1, "kd": 1}), "gains.tail", "no group 'tail'"),
    (put("torque_limits", {"tail": 10}), "torque_limits.tail", "no group"),
    (put("armature", {"legs": nan}), "armature.legs", "finite"),
    (put("armature", {"tail": 0.1}), "armature.tail", "no group"),
    (put("posture", [1, 2]), "posture", "mapping"),
    (put("name", [1, 2]), "name", "string"),
    (put("name", "a/b"), "name", "letters"),
    (put("knees", ["right_knee"]), "knees", "exactly 2"),
    (put("knees", ["left_knee", "right_knee"]), "knees[0]", "not on contacts[0]'s own leg"),
    (put("hips", ["abdomen_x"]), "hips[0]", "on no contact's own leg"),
    (put("hips", []), "hips", "non-empty"),
    (put("contacts", []), "contacts", "two feet"),
    (lambda r: r["contacts"].pop(), "contacts", "two feet"),
    (put("mjcf", str(CONFIGS / "gym_humanoid.yaml")), "mjcf", "cannot be parsed"),
    (put("env_timestep", 0.0), "env_timestep", "(0, 0.01]"),
    (put("env_timestep", 0.05), "env_timestep", "(0, 0.01]"),
]


DEFECTS = [("jvrc1", *d) for d in JVRC_DEFECTS] + [("gym_humanoid", *d) for d in GYM_DEFECTS]


@pytest.mark.parametrize("robot, edit, field, also", DEFECTS, ids=[f"{d[0]}:{d[2]}:{d[3]}" for d in DEFECTS])
def test_a_robot_file_defect_is_an_error_naming_file_and_field(tmp_path, robot, edit, field, also):
    raw = raw_of(robot)
    edit(raw)
    fails_naming(write(tmp_path, raw), field, also)


def test_an_mjcf_that_does_not_parse_names_the_field_and_the_line(tmp_path):
    """Was a bare 'XML parse error 14:' with no file or field."""
    xml = tmp_path / "bad.xml"
    xml.write_text("<mujoco>\n<worldbody>\n<body>\n</worldbody>\n</mujoco>\n")
    raw = raw_of("gym_humanoid")
    raw["mjcf"] = str(xml)
    fails_naming(write(tmp_path, raw), "mjcf", "Line number=3")


@pytest.mark.parametrize("text, what", [
    ("x: &a 1\nname: *a\n", "aliases"),
    ("name: a\nname: b\n", "given twice"),
    ("1: a\n", "not a string"),
])
def test_yaml_aliases_duplicate_and_non_string_keys_are_refused(tmp_path, text, what):
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    with pytest.raises(RobotFileError, match=f"{re.escape(str(path))}: cannot read robot file: .*line.*{what}"):
        robots.load(path)


def test_a_yaml_number_written_as_1e_3_is_read_as_a_number(tmp_path):
    """PyYAML reads '1e-3' (no dot) as a string; the loader reads it as the number it means."""
    raw = raw_of("gym_humanoid")
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(raw) + "timestep: 1e-3\n")
    assert robots.load(path).model.opt.timestep == 0.001


# ----------------------------------------------------------------------------- actuator conversion

def gym_xml(tmp_path: Path, *replacements: tuple[str, str], extra_actuators: str = "") -> dict:
    """gym_humanoid.yaml on an edited copy of Gymnasium's humanoid.xml."""
    text = GYM_XML.read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    text = text.replace("</actuator>", extra_actuators + "</actuator>")
    xml = tmp_path / "humanoid.xml"
    xml.write_text(text)
    raw = raw_of("gym_humanoid")
    raw["mjcf"] = str(xml)
    return raw


def knee_servo(tmp_path: Path, attrs: str) -> dict:
    return gym_xml(tmp_path, ('<motor gear="200" joint="right_knee" name="right_knee"/>',
                              f'<position joint="right_knee" name="right_knee" {attrs}/>'))


def test_position_servo_becomes_a_motor_that_gives_the_asked_torque(tmp_path):
    """A position servo on the right knee: converted to a motor on the same joint, one warning
    naming the count; writing tau through apply_torque gives the joint exactly tau (the servo
    would give kp (tau - q) instead, tens of N·m off), and its limit is what the servo could
    produce at rest: kp x max |ctrl - q| over the control and joint ranges."""
    raw = knee_servo(tmp_path, 'kp="100" kv="5" ctrlrange="-1 1"')
    path = write(tmp_path, raw)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = robots.load(path)
    converted = [w for w in caught if issubclass(w.category, ConvertedActuatorsWarning)]
    assert len(converted) == 1 and "1 of 17 actuators" in str(converted[0].message)
    m = robot.model
    knee = robot.joints.index("right_knee")
    assert (m.actuator_gaintype[knee], m.actuator_biastype[knee], m.actuator_dyntype[knee]) == (0, 0, 0)
    assert m.actuator_gainprm[knee, 0] == 1.0 and not m.actuator_ctrllimited[knee]
    lo, hi = m.jnt_range[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "right_knee")]
    assert robot.torque_limit[knee] == pytest.approx(100.0 * max(1.0 - lo, hi + 1.0))

    d = mujoco.MjData(m)
    d.qpos[:] = robot.initial_qpos()
    bb = Backbone(robot, "direct")
    tau = np.linspace(-9.0, 9.0, len(robot.joints))          # inside every limit (arms: 0.4 x 25)
    apply_torque(d, bb.idx, tau)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.qfrc_actuator[bb.idx.dof_ids], tau, atol=1e-12)


def test_servo_force_range_and_joint_actuator_range_set_the_torque_limit(tmp_path):
    raw = knee_servo(tmp_path, 'kp="100" ctrlrange="-1 1" forcelimited="true" forcerange="-50 30"')
    with pytest.warns(ConvertedActuatorsWarning, match="1 of 17"):
        robot = robots.load(write(tmp_path, raw))
    knee = robot.joints.index("right_knee")
    assert robot.torque_limit[knee] == 50.0
    assert robot.model.actuator_forcelimited[knee] and list(robot.model.actuator_forcerange[knee]) == [-50, 30]

    raw = gym_xml(tmp_path, ('name="right_knee" pos="0 0 .02" range="-160 -2"',
                             'name="right_knee" pos="0 0 .02" range="-160 -2" actuatorfrcrange="-30 30"'))
    robot = robots.load(write(tmp_path, raw))
    assert robot.torque_limit[robot.joints.index("right_knee")] == 30.0   # motor: 0.4 x 200 = 80, joint: 30


def test_torque_motors_are_left_as_they_are(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvertedActuatorsWarning)
        robot = robots.load("gym_humanoid")
    assert robot.torque_limit.max() == pytest.approx(120.0)             # 0.4 x gear 300


@pytest.mark.parametrize("extra, match", [
    ('<motor tendon="left_hipknee" name="hipknee" gear="1"/>', "actuator 'hipknee' .* tendon transmission"),
    ('<motor joint="right_knee" name="knee2" gear="1"/>',
     "actuators 'right_knee' and 'knee2' .* both drive joint 'right_knee'"),
])
def test_unconvertible_actuators_are_errors_that_say_what_to_change(tmp_path, extra, match):
    raw = gym_xml(tmp_path, extra_actuators=extra)
    path = write(tmp_path, raw)
    with pytest.raises(RobotFileError, match=f"field 'mjcf': {match}") as info:
        robots.load(path)
    assert str(info.value).startswith(str(path))
    assert "remove" in str(info.value) or "keep one" in str(info.value)


# ----------------------------------------------------------------------------- fuzz

def _paths(x, prefix=()):
    """Every key path into the nested mapping/list ``x`` (the root excluded)."""
    items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, list) else ()
    for k, v in items:
        yield prefix + (k,)
        yield from _paths(v, prefix + (k,))


FUZZ_BASE = {**raw_of("gym_humanoid"), "timestep": 0.001}      # 1 ms: the env's 200 Hz divides it
FUZZ_PATHS = sorted(_paths(FUZZ_BASE), key=str)
OPS = ("nan", "inf", "-inf", "negate", "string", "list", "delete", "add_key", "duplicate", "huge")


def _edit(raw: dict, path: tuple, op: str) -> str:
    """Apply one edit; returns the YAML text (a duplicated mapping key can only be written as text)."""
    parent = raw
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1]
    value = parent[key]
    if op == "delete":
        del parent[key]
    elif op == "add_key":
        if isinstance(value, dict):
            value["colour"] = 1
        else:
            raw["colour"] = "red"
    elif op == "duplicate":
        if isinstance(value, list) and value:
            value.append(value[0])
        else:                                          # the same key twice in one mapping
            text = yaml.safe_dump(raw, sort_keys=False)
            line = next((ln for ln in text.splitlines() if ln.startswith("name:")), "name: x")
            return text + line + "\n"
    elif op == "negate":
        parent[key] = -value if isinstance(value, (int, float)) and not isinstance(value, bool) else -1.0
    else:
        parent[key] = {"nan": nan, "inf": inf, "-inf": -inf, "string": "x", "list": [1, 2], "huge": 1e300}[op]
    return yaml.safe_dump(raw, sort_keys=False)


FIELD = re.compile(r"(?:field '|field\(s\) \[')([A-Za-z_]+)")


def _check_edit(tmp_path: Path, path: tuple, op: str, name: str):
    raw = yaml.safe_load(yaml.safe_dump(FUZZ_BASE))
    text = _edit(raw, path, op)
    file = tmp_path / name
    file.write_text(text)
    try:
        robot = robots.load(file)
    except RobotFileError as e:
        msg = str(e)
        assert msg.startswith(str(file)), msg
        named = FIELD.findall(msg)
        assert named or "cannot read robot file" in msg, msg
        if op not in ("delete", "add_key", "duplicate") and named:
            assert str(path[0]) in named, (path, op, msg)
        assert len(msg) < 400, msg
        return None
    for a in (robot.q_nominal, robot.kp, robot.kd, robot.initial_qpos()):
        assert np.isfinite(a).all()
    assert not np.isnan(robot.torque_limit).any() and (robot.torque_limit > 0).all()
    assert math.isfinite(robot.config.base_height) and robot.config.base_height > 0
    return file


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(FUZZ_PATHS), op=st.sampled_from(OPS))
def test_fuzzed_robot_file_loads_cleanly_or_names_the_field(tmp_path, path, op):
    _check_edit(tmp_path, path, op, "robot.yaml")


_counter = itertools.count()
GYM_GROUPS = sorted(FUZZ_BASE["groups"])

valid_edits = st.one_of(
    # in every posture joint's range: the knees stop at -0.0349 rad (2 deg), so 0.0 is not valid for them
    st.tuples(st.just("posture"), st.sampled_from(sorted(FUZZ_BASE["posture"])), st.floats(-0.5, -0.035)),
    st.tuples(st.just("gains"), st.sampled_from(GYM_GROUPS), st.floats(0.5, 2.0)),
    st.tuples(st.just("torque_limits"), st.sampled_from(GYM_GROUPS), st.floats(20.0, 300.0)),
    st.tuples(st.just("armature"), st.sampled_from(GYM_GROUPS), st.floats(0.0, 0.5)),
    st.tuples(st.just("delete"), st.sampled_from(sorted(FUZZ_BASE["posture"])), st.just(0.0)),
)


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edit=valid_edits)                 # each example settles a new robot for the env: ~2 s
def test_fuzzed_valid_robot_file_loads_finite_and_the_env_refuses_it_cleanly(tmp_path, edit):
    """Random valid edits (a posture value in the joint's range, a gain scaled, a torque limit
    or a rotor inertia added, a posture entry removed): the file loads cleanly, to finite
    arrays, and the env refuses the robot cleanly (it cannot stand)."""
    kind, key, x = edit
    raw = yaml.safe_load(yaml.safe_dump(FUZZ_BASE))
    if kind == "posture":                 # every posture joint of gym_humanoid bends negative
        raw["posture"][key] = x
    elif kind == "gains":
        raw["gains"][key] = {k: v * x for k, v in raw["gains"][key].items()}
    elif kind == "delete":
        del raw["posture"][key]
    else:
        raw.setdefault(kind, {})[key] = x
    file = write(tmp_path, raw, f"robot_{next(_counter)}.yaml")    # a new name: the env caches by path
    robot = robots.load(file)
    assert np.isfinite(robot.q_nominal).all() and np.isfinite(robot.kp).all()
    # Gymnasium's humanoid stands on two spheres: no posture holds it, and the env refuses it
    # with an error naming the robot (never NaN out, never a traceback from inside the env).
    with pytest.raises(ValueError, match="'gym_humanoid' does not stand"):
        gym.make("propgc_env/HumanoidBalance-v0", robot=str(file), scenario="default")


def test_a_robot_files_direct_band_is_read_and_the_default_applies_without_it(tmp_path):
    """``direct_band_hz`` (env v3's band) from the file; absent: ``DEFAULT_DIRECT_BAND_HZ``."""
    from propgc_env.robots.base import DEFAULT_DIRECT_BAND_HZ
    raw = raw_of("jvrc1")
    assert robots.load(write(tmp_path, raw)).config.direct_band_hz == DEFAULT_DIRECT_BAND_HZ
    raw["direct_band_hz"] = [1.0, 30.0]
    assert robots.load(write(tmp_path, raw, "banded.yaml")).config.direct_band_hz == (1.0, 30.0)


def test_a_robot_files_env_timestep_is_the_default_envs_physics_step(tmp_path):
    """``env_timestep`` (the step of the env's ``timestep="robot"``) from the file; absent: 5 ms.
    The v3 id keeps 5 ms whatever the file says."""
    import gymnasium as gym
    from propgc_env.envs import HUMANOID_BALANCE_ID, HUMANOID_BALANCE_V3_ID
    raw = raw_of("jvrc1")
    path = write(tmp_path, raw)
    assert robots.load(path).config.env_timestep == 0.005
    raw["env_timestep"] = 0.0025
    fine = write(tmp_path, raw, "fine.yaml")
    assert robots.load(fine).config.env_timestep == 0.0025
    assert gym.make(HUMANOID_BALANCE_ID, robot=str(fine)).unwrapped.model.opt.timestep == 0.0025
    assert gym.make(HUMANOID_BALANCE_V3_ID, robot=str(fine)).unwrapped.model.opt.timestep == 0.005
    assert gym.make(HUMANOID_BALANCE_ID, robot=str(path)).unwrapped.model.opt.timestep == 0.005


@pytest.mark.parametrize("mjcf, what", [("pkg:this/x.xml", "a module, not a package"),
                                        ("pkg:os.path/x.xml", "not a top-level package name"),
                                        ("pkg:no_such_package_xyz/x.xml", "not installed")])
def test_a_pkg_path_finds_the_package_without_running_any_module(tmp_path, mjcf, what):
    """Issue 17's audit: ``pkg:NAME/...`` imported NAME to find it (the standard library's ``this``
    printed its poem). Now it is found, never imported; a module or an unknown name is an error."""
    import subprocess
    import sys
    raw = raw_of("gym_humanoid")
    raw["mjcf"] = mjcf
    path = write(tmp_path, raw)
    code = (f"from propgc_env import robots\ntry:\n    robots.load({str(path)!r})\n"
            "except ValueError as e:\n    print('ERR', e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120).stdout
    assert "Zen of Python" not in out and "ERR" in out and what in out and "field 'mjcf'" in out
    assert robots.load(CONFIGS / "gym_humanoid.yaml").config.name == "gym_humanoid"   # pkg:gymnasium/... still resolves
