"""Any MJCF humanoid as a :class:`Robot`, described by a small YAML robot file.

The YAML file names what the method needs and the MJCF lacks (see ``configs/robots/*.yaml``)::

    name: jvrc1
    mjcf: ../../../shared/robots/jvrc1/xml/jvrc1.xml   # relative to this YAML file, or
                                                       # pkg:gymnasium/envs/mujoco/assets/humanoid.xml
    base_body: PELVIS_S
    contacts:                       # right first
      - name: right_foot
        sensor_body: R_ANKLE_P_S    # the body just below the F/T sensor
        site: rf_force              # optional; created at sensor_body's origin when missing
        force_sensor: RightFootForceSensor_fsensor    # optional; created when missing
        torque_sensor: RightFootForceSensor_tsensor
        sole_body: R_ANKLE_P_S      # optional, default sensor_body
        sole_center: [0.03, 0.0, -0.1]   # m, in sole_body's frame
        sole_half_extent: [0.11, 0.05]   # m
    posture: {R_HIP_P: -0.45, R_KNEE: 0.9}   # rad; joints not named stand at 0
    groups: {legs: ["R_HIP_.*", "R_KNEE"]}   # regular expressions, full match
    gains: {legs: {kp: 1000, kd: 20}}
    torque_limits: {legs: 200}               # N·m, where the model has no actuator limit
    knees: [R_KNEE, L_KNEE]
    hips: [R_HIP_P, L_HIP_P]
    load_bodies: [R_ELBOW_P_S, L_ELBOW_P_S]
    base_height: 0.8                          # optional: default puts the soles on the floor
    timestep: 0.001                           # optional override of the model's option

Joints with no actuator are left passive; a floor plane is added when the model has none.
Every error names the file and the field.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import re
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import yaml

from .base import ContactConfig, Gains, Robot, RobotConfig, lowest_point, subtree_mask

_TOP_FIELDS = {"name", "mjcf", "base_body", "contacts", "posture", "groups", "gains", "torque_limits",
               "knees", "hips", "load_bodies", "base_height", "timestep"}
_CONTACT_FIELDS = {"name", "sensor_body", "site", "force_sensor", "torque_sensor", "sole_body",
                   "sole_center", "sole_half_extent"}


class RobotFileError(ValueError):
    """A robot YAML file that cannot be used; the message names the file and the field."""


def load_yaml(path: str | Path) -> Robot:
    """Build a :class:`Robot` from a YAML robot file (format in the module docstring)."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise RobotFileError(f"{path}: cannot read robot file: {e}") from e
    if not isinstance(raw, dict):
        raise RobotFileError(f"{path}: expected a mapping at the top level")
    return _build(path, raw)


def _resolve_mjcf(value: str, path: Path) -> Path:
    """``pkg:NAME/sub/path.xml`` inside an installed package, else relative to the YAML file."""
    if value.startswith("pkg:"):
        package, _, rest = value[4:].partition("/")
        try:
            return Path(str(importlib.resources.files(package))) / rest
        except ModuleNotFoundError as e:
            raise RobotFileError(f"{path}: field 'mjcf': package {package!r} is not installed") from e
    return (path.parent / value).resolve()


def _field(raw: dict, key: str, path: Path, where: str = "") -> Any:
    if key not in raw:
        raise RobotFileError(f"{path}: missing field '{where}{key}'")
    return raw[key]


def _unknown(raw: dict, allowed: set, path: Path, where: str = "") -> None:
    extra = set(raw) - allowed
    if extra:
        raise RobotFileError(f"{path}: unknown field(s) {sorted(where + k for k in extra)}; "
                             f"allowed: {sorted(allowed)}")


def _floats(value: Any, n: int, path: Path, field: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        out = ()
    if len(out) != n or not all(np.isfinite(out)):
        raise RobotFileError(f"{path}: field '{field}' must be {n} finite numbers, got {value!r}")
    return out


def _build(path: Path, raw: dict) -> Robot:
    _unknown(raw, _TOP_FIELDS, path)
    name = str(_field(raw, "name", path))
    mjcf = _resolve_mjcf(str(_field(raw, "mjcf", path)), path)
    if not mjcf.is_file():
        raise RobotFileError(f"{path}: field 'mjcf' points to {mjcf}, which does not exist")
    spec = mujoco.MjSpec.from_file(str(mjcf))
    if "timestep" in raw:
        spec.option.timestep = float(raw["timestep"])

    contacts = []
    raw_contacts = _field(raw, "contacts", path)
    if not isinstance(raw_contacts, list) or not raw_contacts:
        raise RobotFileError(f"{path}: field 'contacts' must be a non-empty list")
    for i, rc in enumerate(raw_contacts):
        where = f"contacts[{i}]."
        if not isinstance(rc, dict):
            raise RobotFileError(f"{path}: field 'contacts[{i}]' must be a mapping")
        _unknown(rc, _CONTACT_FIELDS, path, where)
        limb = str(_field(rc, "name", path, where))
        body_name = str(_field(rc, "sensor_body", path, where))
        body = spec.body(body_name)
        if body is None:
            raise RobotFileError(f"{path}: field '{where}sensor_body': no body {body_name!r} in {mjcf.name}")
        site = str(rc.get("site", f"{limb}_ft"))
        if spec.site(site) is None:
            body.add_site(name=site, pos=[0.0, 0.0, 0.0])
        sensors = {}
        for key, kind in (("force_sensor", mujoco.mjtSensor.mjSENS_FORCE),
                          ("torque_sensor", mujoco.mjtSensor.mjSENS_TORQUE)):
            sensor = str(rc.get(key, f"{limb}_{key.split('_')[0]}"))
            if spec.sensor(sensor) is None:
                spec.add_sensor(name=sensor, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
            sensors[key] = sensor
        sole_body = str(rc.get("sole_body", body_name))
        if spec.body(sole_body) is None:
            raise RobotFileError(f"{path}: field '{where}sole_body': no body {sole_body!r} in {mjcf.name}")
        contacts.append(ContactConfig(
            name=limb, sensor_body=body_name, site=site, sole_body=sole_body,
            sole_center=_floats(_field(rc, "sole_center", path, where), 3, path, where + "sole_center"),
            sole_half_extent=_floats(_field(rc, "sole_half_extent", path, where), 2, path,
                                     where + "sole_half_extent"),
            **sensors))

    if not any(g.type == mujoco.mjtGeom.mjGEOM_PLANE for g in spec.geoms):
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                                rgba=[0.8, 0.85, 0.8, 1.0])
    try:
        model = spec.compile()
    except ValueError as e:
        raise RobotFileError(f"{path}: {mjcf.name} does not compile: {e}") from e

    actuated = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[a, 0])
                for a in range(model.nu)]
    groups = _groups(_field(raw, "groups", path), actuated, path)
    gains = {}
    for g, v in dict(_field(raw, "gains", path)).items():
        if not isinstance(v, dict) or set(v) != {"kp", "kd"}:
            raise RobotFileError(f"{path}: field 'gains.{g}' must be a mapping with kp and kd")
        gains[g] = Gains(float(v["kp"]), float(v["kd"]))
    posture = {str(k): float(v) for k, v in dict(raw.get("posture", {})).items()}
    for j in posture:
        if j not in actuated:
            raise RobotFileError(f"{path}: field 'posture' names {j!r}, which is not an actuated joint")
    for key in ("knees", "hips"):
        for j in raw.get(key, []):
            if j not in actuated:
                raise RobotFileError(f"{path}: field '{key}' names {j!r}, which is not an actuated joint")
    for b in raw.get("load_bodies", []):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) < 0:
            raise RobotFileError(f"{path}: field 'load_bodies' names {b!r}, which is not a body")
    named = dict(base_body=str(_field(raw, "base_body", path)), knees=tuple(_field(raw, "knees", path)),
                 hips=tuple(_field(raw, "hips", path)), load_bodies=tuple(_field(raw, "load_bodies", path)))
    try:
        config = RobotConfig(
            name=name, contacts=tuple(contacts), posture=posture, groups=groups, gains=gains,
            torque_limits={str(k): float(v) for k, v in dict(raw.get("torque_limits", {})).items()},
            base_height=0.0, **named)
        height = float(raw["base_height"]) if "base_height" in raw else standing_base_height(Robot(config, model))
        return Robot(dataclasses.replace(config, base_height=height), model)
    except (KeyError, ValueError) as e:
        raise RobotFileError(f"{path}: {e}") from e


def _groups(raw: Any, actuated: list[str], path: Path) -> dict[str, tuple[str, ...]]:
    """Expand the group patterns; every actuated joint must match exactly one group."""
    if not isinstance(raw, dict) or not raw:
        raise RobotFileError(f"{path}: field 'groups' must be a non-empty mapping")
    groups: dict[str, list[str]] = {}
    owner: dict[str, str] = {}
    for g, patterns in raw.items():
        if isinstance(patterns, str) or not isinstance(patterns, list):
            raise RobotFileError(f"{path}: field 'groups.{g}' must be a list of joint-name patterns")
        groups[g] = []
        for p in patterns:
            hits = [j for j in actuated if re.fullmatch(str(p), j)]
            if not hits:
                raise RobotFileError(f"{path}: field 'groups.{g}': pattern {p!r} matches no actuated joint")
            for j in hits:
                if j in owner and owner[j] != g:
                    raise RobotFileError(f"{path}: joint {j!r} is in groups {owner[j]!r} and {g!r}")
                owner[j] = g
                if j not in groups[g]:
                    groups[g].append(j)
    missing = [j for j in actuated if j not in owner]
    if missing:
        raise RobotFileError(f"{path}: field 'groups' leaves actuated joints {missing} in no group")
    return {g: tuple(js) for g, js in groups.items()}


def standing_base_height(robot: Robot) -> float:
    """Base height (m) at which the lowest point of the soles' collision geoms touches z = 0,
    with the base upright and the joints at the posture."""
    m = robot.model
    sole_bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, c.sole_body) for c in robot.config.contacts]
    in_limb = np.any([subtree_mask(m, b) for b in sole_bodies], axis=0)
    geoms = [g for g in range(m.ngeom) if in_limb[m.geom_bodyid[g]]]
    return -lowest_point(m, robot.initial_qpos(base_height=0.0), geoms)
