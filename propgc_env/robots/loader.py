"""Any MJCF humanoid as a :class:`Robot`, described by a small YAML robot file.

The YAML file names what the method needs and the MJCF lacks (see ``configs/robots/*.yaml``)::

    name: jvrc1                     # letters, digits, '_', '-', '.'
    mjcf: ../../../shared/robots/jvrc1/xml/jvrc1.xml   # relative to this YAML file, or
                                                       # pkg:gymnasium/envs/mujoco/assets/humanoid.xml
    base_body: PELVIS_S             # the floating base (a body with a free joint)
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
    gains: {legs: {kp: 1000, kd: 20}}        # N·m/rad, N·m·s/rad
    torque_limits: {legs: 200}               # N·m, where the model has no actuator limit
    armature: {legs: 0.05}                   # optional: rotor inertia, kg m², replaces the MJCF's
    knees: [R_KNEE, L_KNEE]
    hips: [R_HIP_P, L_HIP_P]
    load_bodies: [R_ELBOW_P_S, L_ELBOW_P_S]
    base_height: 0.8                          # optional: default puts the soles on the floor
    direct_band_hz: [0.25, 30.0]              # optional: the env v3 backbone's direct band, Hz
    timestep: 0.001                           # optional override of the model's option, s
    env_timestep: 0.005                       # optional: the env's default physics step on it (v4), s

Checked at load, each error a :class:`RobotFileError` naming the file and the field:

* numbers finite and in the ranges of :data:`RANGES` (timestep, gains, torque limits, base
  height, sole geometry); posture values inside the joint's range when the joint is limited;
* names unique: contacts, their sensor bodies, sites and sensors; an existing site must be on
  the contact's sensor body and an existing sensor of the right type on that site;
* at least two contacts (the feet, right first); each contact's sensor body strictly below the
  base and on a limb of its own (no contact's sensor body inside another's subtree), its sole
  body in the sensor body's subtree. A contact's own leg is the chain of bodies from its
  sensor body up to where it meets another contact's way to the base (the pelvis or waist not
  included): knee ``i`` is on contact ``i``'s own leg, every hip on some contact's own leg;
* ``direct_band_hz`` (optional) two corners, Hz, low < high; ``env_timestep`` (optional) in (0, 10] ms;
* ``load_bodies`` exactly two distinct bodies; every actuated joint in exactly one group;
  ``gains``, ``torque_limits`` and ``armature`` name groups only (``gains`` every group).

``armature`` sets the rotor inertia (reflected through the gear) of every joint of a group,
replacing the MJCF's: published models often carry a placeholder, and explicit PD at 1 ms with
the direct estimator needs a realistic one (``configs/robots/booster_t1.yaml`` says why).

Actuators: the method drives one torque motor per joint (``ctrl = tau / gear``). An actuator
that is not one (gain fixed at 1, no bias, no dynamics, no delay: position and velocity servos,
as most published humanoids ship) is replaced by a motor on the same joint with the same gear
and force range: its ``forcerange`` if limited, else what the servo could produce at rest
(gain x control range + bias over the joint range), else none (``torque_limits`` then applies).
One :class:`ConvertedActuatorsWarning` per robot says how many. Tendon, site or other
non-joint transmissions, several actuators on one joint and actuated ball / free joints cannot
be converted and are errors that say what to change in the MJCF. Joints with no actuator are
left passive; a floor plane is added when the model has none.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import re
import warnings
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from .. import yamlfile
from .base import (DEFAULT_DIRECT_BAND_HZ, DEFAULT_ENV_TIMESTEP, ContactConfig, Gains, Robot, RobotConfig, lowest_point,
                   subtree_mask)

_TOP_FIELDS = {"name", "mjcf", "base_body", "contacts", "posture", "groups", "gains", "torque_limits",
               "armature", "knees", "hips", "load_bodies", "base_height", "timestep", "direct_band_hz",
               "env_timestep"}
_REQUIRED = ("name", "mjcf", "base_body", "contacts", "groups", "gains", "knees", "hips", "load_bodies")
_CONTACT_FIELDS = {"name", "sensor_body", "site", "force_sensor", "torque_sensor", "sole_body",
                   "sole_center", "sole_half_extent"}
_NAME = re.compile(r"[A-Za-z0-9_.\-]{1,64}")

RANGES = {
    "timestep": (0.0, 0.01),          # s, (lo, hi]: explicit PD on a stiff humanoid needs ~1 ms
    "env_timestep": (0.0, 0.01),      # s, (lo, hi]
    "kp": (0.0, 1e6),                 # N·m/rad, [lo, hi]
    "kd": (0.0, 1e5),                 # N·m·s/rad, [lo, hi]
    "torque_limits": (0.0, 1e5),      # N·m, (lo, hi]
    "armature": (0.0, 10.0),          # kg m², [lo, hi]
    "base_height": (0.0, 10.0),       # m, (lo, hi]
    "direct_band_hz": (0.0, 1000.0),  # Hz, (lo, hi] each corner; low < high
    "sole_center": (-1.0, 1.0),       # m, [lo, hi] each component
    "sole_half_extent": (0.0, 1.0),   # m, (lo, hi] each component
    "posture": (-2 * math.pi, 2 * math.pi),   # rad (m on a slide joint), [lo, hi] when unlimited
}
"""Accepted ranges of the numeric fields; ``(lo, hi]`` where zero is not physical."""
_OPEN_LOW = {"timestep", "env_timestep", "torque_limits", "base_height", "sole_half_extent", "direct_band_hz"}


class RobotFileError(ValueError):
    """A robot YAML file that cannot be used; the message names the file and the field."""


class ConvertedActuatorsWarning(UserWarning):
    """Some actuators of the MJCF were not torque motors and were replaced by motors."""


def load_yaml(path: str | Path) -> Robot:
    """Build a :class:`Robot` from a YAML robot file (format and checks in the module docstring).

    Raises:
        RobotFileError: the file, the MJCF or a field cannot be used (the message names them).
    Warns:
        ConvertedActuatorsWarning: once, if actuators were replaced by torque motors.
    """
    path = Path(path)
    try:
        raw = yamlfile.read(path)
    except (OSError, ValueError) as e:
        raise RobotFileError(f"{path}: cannot read robot file: {e}") from None
    if not isinstance(raw, dict):
        raise RobotFileError(f"{path}: expected a mapping at the top level, got {yamlfile.excerpt(raw)}")
    robot, converted = _Builder(path, raw).build()
    if converted:
        warnings.warn(f"{path}: robot {robot.config.name!r}: {converted} of {robot.model.nu} actuators "
                      "were not torque motors (position or velocity servos); each was replaced by a "
                      "motor on the same joint with the same force range", ConvertedActuatorsWarning,
                      stacklevel=2)
    return robot


def _resolve_mjcf(value: str, path: Path) -> Path:
    """``pkg:NAME/sub/path.xml`` inside the installed top-level package ``NAME``, else relative to
    the YAML file. The package is *found*, not imported (``importlib.util.find_spec`` of a
    top-level name runs none of its code), so a robot file cannot make the loader run a module."""
    if value.startswith("pkg:"):
        package, _, rest = value[4:].partition("/")
        if not package.isidentifier():
            raise RobotFileError(f"{path}: field 'mjcf': {package!r} is not a top-level package name")
        spec = importlib.util.find_spec(package)
        if spec is None:
            raise RobotFileError(f"{path}: field 'mjcf': package {package!r} is not installed")
        if not spec.submodule_search_locations:
            raise RobotFileError(f"{path}: field 'mjcf': {package!r} is a module, not a package with files")
        return Path(list(spec.submodule_search_locations)[0]) / rest
    return (path.parent / value).resolve()


class _Builder:
    """One robot file being read: typed access to its fields, each error naming the field."""

    def __init__(self, path: Path, raw: dict):
        self.path, self.raw = path, raw

    def fail(self, field: str, message: str) -> RobotFileError:
        return RobotFileError(f"{self.path}: field '{field}': {message}")

    # ------------------------------------------------------------------ typed fields

    def mapping(self, value: Any, field: str, allowed: set | None = None) -> dict:
        if not isinstance(value, dict):
            raise self.fail(field, f"must be a mapping, got {yamlfile.excerpt(value)}")
        if allowed is not None:
            extra = sorted(set(value) - allowed)
            if extra:
                prefix = f"{field}." if field else ""
                raise RobotFileError(f"{self.path}: unknown field(s) {[prefix + k for k in extra]}; "
                                     f"allowed: {sorted(allowed)}")
        return value

    def string(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(field, f"must be a non-empty string, got {yamlfile.excerpt(value)}")
        return value

    def strings(self, value: Any, field: str, n: int | None = None) -> tuple[str, ...]:
        """A list of distinct non-empty strings (exactly ``n`` if given, else at least one)."""
        if not isinstance(value, list) or (len(value) != n if n is not None else not value):
            what = f"exactly {n}" if n is not None else "a non-empty list of"
            raise self.fail(field, f"must be {what} names, got {yamlfile.excerpt(value)}")
        names = tuple(self.string(v, f"{field}[{i}]") for i, v in enumerate(value))
        if len(set(names)) != len(names):
            raise self.fail(field, f"names a body or joint twice: {yamlfile.excerpt(list(names))}")
        return names

    def number(self, value: Any, field: str, kind: str, bounds: tuple[float, float] | None = None,
               what: str = "") -> float:
        """A finite number in ``RANGES[kind]`` (or in the closed ``bounds``, described as ``what``).
        A string is read as a number (YAML reads ``1e-3`` as a string); anything else, a bool or
        a non-number string is an error."""
        lo, hi = RANGES[kind] if bounds is None else bounds
        open_low = kind in _OPEN_LOW and bounds is None
        interval = f"{what}{'(' if open_low else '['}{lo:g}, {hi:g}]"
        x = math.nan
        if isinstance(value, (int, float, str)) and not isinstance(value, bool):
            try:
                x = float(value)
            except (ValueError, OverflowError):
                pass
        if not (math.isfinite(x) and (lo < x if open_low else lo <= x) and x <= hi):
            raise self.fail(field, f"must be a finite number in {interval}, got {yamlfile.excerpt(value)}")
        return x

    def band(self, value: Any) -> tuple[float, float]:
        """``direct_band_hz``: two corners, Hz, in :data:`RANGES`, the first below the second."""
        low, high = self.numbers(value, "direct_band_hz", "direct_band_hz", 2)
        if not low < high:
            raise self.fail("direct_band_hz", f"needs low < high, got {yamlfile.excerpt(value)}")
        return low, high

    def numbers(self, value: Any, field: str, kind: str, n: int) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(field, f"must be a list of {n} numbers, got {yamlfile.excerpt(value)}")
        return tuple(self.number(v, f"{field}[{i}]", kind) for i, v in enumerate(value))

    def get(self, raw: dict, key: str, where: str = "") -> Any:
        if key not in raw:
            raise RobotFileError(f"{self.path}: missing field '{where}{key}'")
        return raw[key]

    # ------------------------------------------------------------------ the build

    def build(self) -> tuple[Robot, int]:
        """The robot and how many actuators were converted to motors."""
        raw = self.mapping(self.raw, "", _TOP_FIELDS)
        for key in _REQUIRED:
            self.get(raw, key)
        name = self.string(raw["name"], "name")
        if not _NAME.fullmatch(name):
            raise self.fail("name", f"must be 1 to 64 letters, digits, '_', '-' or '.', got {yamlfile.excerpt(name)}")
        spec, mjcf = self.spec(raw)
        model = self.compile(spec, mjcf)              # as published: names, tree, actuators
        converted = self.convert_actuators(spec, model, mjcf)
        base = self.base_body(raw["base_body"], model)
        contacts = self.contacts(raw["contacts"], spec, model, base)
        actuated = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[a, 0])
                    for a in range(model.nu)]
        groups = self.groups(raw["groups"], actuated)
        for g, value in self.per_group(raw, "armature", groups).items():
            for j in groups[g]:
                spec.joint(j).armature = value
        if not any(g.type == mujoco.mjtGeom.mjGEOM_PLANE for g in spec.geoms):
            spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                                    rgba=[0.8, 0.85, 0.8, 1.0])
        model = self.compile(spec, mjcf)              # with the motors, sensors, rotor inertias, floor

        chains = self.leg_chains(model, contacts, base)
        config = RobotConfig(
            name=name, base_body=mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, base),
            contacts=tuple(contacts), posture=self.posture(raw.get("posture", {}), model, actuated),
            groups=groups, gains=self.gains(raw["gains"], groups),
            torque_limits=self.per_group(raw, "torque_limits", groups),
            knees=self.leg_joints(raw, "knees", model, actuated, chains),
            hips=self.leg_joints(raw, "hips", model, actuated, chains),
            load_bodies=self.load_bodies(raw["load_bodies"], model), base_height=0.0,
            direct_band_hz=self.band(raw["direct_band_hz"]) if "direct_band_hz" in raw else DEFAULT_DIRECT_BAND_HZ,
            env_timestep=(self.number(raw["env_timestep"], "env_timestep", "env_timestep") if "env_timestep" in raw
                          else DEFAULT_ENV_TIMESTEP))
        if "base_height" in raw:
            height = self.number(raw["base_height"], "base_height", "base_height")
        else:
            try:
                height = standing_base_height(Robot(config, model))
            except ValueError as e:
                raise self.fail("contacts", f"cannot stand the soles on the floor ({e}): give 'base_height'") from None
            if not RANGES["base_height"][0] < height <= RANGES["base_height"][1]:
                raise self.fail("base_height", f"the soles' standing height is {height:g} m, outside "
                                               f"(0, {RANGES['base_height'][1]:g}]: give 'base_height'")
        return Robot(dataclasses.replace(config, base_height=height), model), converted

    def spec(self, raw: dict) -> tuple[mujoco.MjSpec, Path]:
        """The parsed MJCF named by ``mjcf``, with the file's timestep."""
        mjcf = _resolve_mjcf(self.string(raw["mjcf"], "mjcf"), self.path)
        if not mjcf.is_file():
            raise self.fail("mjcf", f"points to {mjcf}, which does not exist")
        try:
            spec = mujoco.MjSpec.from_file(str(mjcf))
        except ValueError as e:
            raise self.fail("mjcf", f"{mjcf} cannot be parsed (an MJCF .xml file): {' '.join(str(e).split())}") from None
        if "timestep" in raw:
            spec.option.timestep = self.number(raw["timestep"], "timestep", "timestep")
        elif not 0.0 < spec.option.timestep <= RANGES["timestep"][1]:
            raise self.fail("timestep", f"{mjcf.name}'s timestep {spec.option.timestep:g} s is outside "
                                        f"(0, {RANGES['timestep'][1]:g}]: set 'timestep' in the robot file")
        return spec, mjcf

    def gains(self, value: Any, groups: dict) -> dict[str, Gains]:
        raw = self.mapping(value, "gains")
        for g in groups:
            if g not in raw:
                raise self.fail("gains", f"has no entry for group {g!r}")
        out = {}
        for g, v in raw.items():
            where = f"gains.{g}"
            if g not in groups:
                raise self.fail(where, f"there is no group {g!r}; groups: {sorted(groups)}")
            v = self.mapping(v, where)
            if set(v) != {"kp", "kd"}:
                raise self.fail(where, f"must be a mapping with kp and kd, got keys {yamlfile.excerpt(sorted(v))}")
            out[g] = Gains(self.number(v["kp"], where + ".kp", "kp"), self.number(v["kd"], where + ".kd", "kd"))
        return out

    def per_group(self, raw: dict, key: str, groups: dict) -> dict[str, float]:
        """The optional group -> number mapping ``key`` (``torque_limits``, ``armature``)."""
        out = {}
        for g, v in self.mapping(raw.get(key, {}), key).items():
            if g not in groups:
                raise self.fail(f"{key}.{g}", f"there is no group {g!r}; groups: {sorted(groups)}")
            out[g] = self.number(v, f"{key}.{g}", key)
        return out

    def leg_joints(self, raw: dict, key: str, model: mujoco.MjModel, actuated: list[str],
                   chains: list[set[int]]) -> tuple[str, ...]:
        """``knees`` (two: knee i on contact i's own chain) or ``hips`` (each on a contact's chain)."""
        names = self.strings(raw[key], key, n=2 if key == "knees" else None)
        for i, j in enumerate(names):
            self.actuated_joint(j, f"{key}[{i}]", actuated)
            body = model.jnt_bodyid[self.joint_id(model, j)]
            if key == "knees" and body not in chains[i]:
                raise self.fail(f"knees[{i}]", f"joint {j!r} is not on contacts[{i}]'s own leg (the chain "
                                               "from its sensor body up to where the legs meet)")
            if not any(body in chain for chain in chains):
                raise self.fail(f"{key}[{i}]", f"joint {j!r} is on no contact's own leg")
        return names

    def load_bodies(self, value: Any, model: mujoco.MjModel) -> tuple[str, str]:
        names = self.strings(value, "load_bodies", n=2)
        for i, b in enumerate(names):
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) <= 0:
                raise self.fail(f"load_bodies[{i}]", f"no body {b!r} in the model")
        return names

    def compile(self, spec: mujoco.MjSpec, mjcf: Path) -> mujoco.MjModel:
        try:
            return spec.compile()
        except ValueError as e:
            raise self.fail("mjcf", f"{mjcf.name} does not compile: {' '.join(str(e).split())}") from None

    # ------------------------------------------------------------------ actuators

    def convert_actuators(self, spec: mujoco.MjSpec, model: mujoco.MjModel, mjcf: Path) -> int:
        """Check the transmissions and replace every non-motor actuator by a torque motor, in
        place in ``spec`` (same order, joint and gear). Returns how many were replaced."""
        owner: dict[int, str] = {}
        converted = 0
        for a, act in enumerate(spec.actuators):
            label = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
            if model.actuator_trntype[a] != int(mujoco.mjtTrn.mjTRN_JOINT):
                kind = mujoco.mjtTrn(model.actuator_trntype[a]).name.removeprefix("mjTRN_").lower()
                raise self.fail("mjcf", f"actuator {label!r} in {mjcf.name} has a {kind} transmission: the "
                                        "method needs one torque motor per joint; make it a <motor joint=...> "
                                        "or remove it")
            j = int(model.actuator_trnid[a, 0])
            joint = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
            if model.jnt_type[j] not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise self.fail("mjcf", f"actuator {label!r} in {mjcf.name} drives joint {joint!r}, which is "
                                        "not a hinge or slide joint: remove the actuator")
            if joint is None:
                raise self.fail("mjcf", f"actuator {label!r} in {mjcf.name} drives an unnamed joint: name it")
            if j in owner:
                raise self.fail("mjcf", f"actuators {owner[j]!r} and {label!r} in {mjcf.name} both drive "
                                        f"joint {joint!r}: keep one (the method needs one motor per joint)")
            owner[j] = label
            if model.actuator_gear[a, 0] == 0:
                raise self.fail("mjcf", f"actuator {label!r} in {mjcf.name} has gear 0")
            if _is_torque_motor(model, a):
                continue
            force = _force_bound(model, a)
            act.set_to_motor()
            act.gainprm = np.eye(1, len(act.gainprm)).ravel()
            act.biasprm = np.zeros(len(act.biasprm))
            act.dynprm = np.eye(1, len(act.dynprm)).ravel()
            act.inheritrange = 0.0
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
            act.ctrlrange = [0.0, 0.0]
            act.actlimited = mujoco.mjtLimited.mjLIMITED_FALSE
            act.actdim = -1
            act.actearly = False
            act.delay = 0.0
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE if force else mujoco.mjtLimited.mjLIMITED_FALSE
            if not model.actuator_forcelimited[a]:          # a limited forcerange is kept as it is
                act.forcerange = [-force, force] if force else [0.0, 0.0]
            converted += 1
        return converted

    # ------------------------------------------------------------------ bodies and contacts

    def base_body(self, value: Any, model: mujoco.MjModel) -> int:
        name = self.string(value, "base_body")
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if b <= 0:
            raise self.fail("base_body", f"no body {name!r} in the model")
        jnt = model.body_jntadr[b]
        if jnt < 0 or model.jnt_type[jnt] != int(mujoco.mjtJoint.mjJNT_FREE):
            raise self.fail("base_body", f"body {name!r} has no free joint: the base is the floating body")
        return b

    def leg_chains(self, model: mujoco.MjModel, contacts: list[ContactConfig], base: int) -> list[set[int]]:
        """Each contact's own chain: the bodies from its sensor body up towards the base that
        are on no other contact's way to the base (a leg, without the shared pelvis or waist)."""
        full = []
        for c in contacts:
            body, chain = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, c.sensor_body), set()
            while body not in (base, 0):
                chain.add(body)
                body = int(model.body_parentid[body])
            full.append(chain)
        return [chain.difference(*(other for k, other in enumerate(full) if k != i)) for i, chain in enumerate(full)]

    def contacts(self, value: Any, spec: mujoco.MjSpec, model: mujoco.MjModel, base: int) -> list[ContactConfig]:
        """Check the contacts against ``model`` and add their missing sites and sensors to ``spec``."""
        if not isinstance(value, list) or len(value) < 2:
            raise self.fail("contacts", f"must list at least the two feet (right first), got {yamlfile.excerpt(value)}")
        below_base = subtree_mask(model, base)
        seen: dict[str, dict[str, int]] = {"name": {}, "sensor_body": {}, "site": {}, "sensor": {}}
        bodies, out = [], []

        def unique(kind: str, item: str, i: int, field: str) -> None:
            if item in seen[kind]:
                raise self.fail(f"contacts[{i}].{field}", f"{item!r} is also contacts[{seen[kind][item]}]'s {kind}")
            seen[kind][item] = i

        for i, rc in enumerate(value):
            where = f"contacts[{i}]"
            rc = self.mapping(rc, where, _CONTACT_FIELDS)
            limb = self.string(self.get(rc, "name", where + "."), where + ".name")
            unique("name", limb, i, "name")
            body_name = self.string(self.get(rc, "sensor_body", where + "."), where + ".sensor_body")
            body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body_name)
            if body <= 0:
                raise self.fail(where + ".sensor_body", f"no body {body_name!r} in the model")
            if body == base or not below_base[body]:
                raise self.fail(where + ".sensor_body", f"body {body_name!r} is not below the base body: "
                                                        "the sensor body is a limb's link (the foot)")
            unique("sensor_body", body_name, i, "sensor_body")
            bodies.append(body)

            site = self.string(rc.get("site", f"{limb}_ft"), where + ".site")
            unique("site", site, i, "site")
            site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            if site_id >= 0 and model.site_bodyid[site_id] != body:
                other = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.site_bodyid[site_id])
                raise self.fail(where + ".site", f"site {site!r} is on body {other!r}, not on the sensor "
                                                 f"body {body_name!r}")
            if site_id < 0:
                spec.body(body_name).add_site(name=site, pos=[0.0, 0.0, 0.0])
            sensors = {}
            for key, kind in (("force_sensor", mujoco.mjtSensor.mjSENS_FORCE),
                              ("torque_sensor", mujoco.mjtSensor.mjSENS_TORQUE)):
                sensor = self.string(rc.get(key, f"{limb}_{key.split('_')[0]}"), f"{where}.{key}")
                unique("sensor", sensor, i, key)
                s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, sensor)
                if s >= 0 and (model.sensor_type[s] != int(kind) or site_id < 0
                               or model.sensor_objtype[s] != int(mujoco.mjtObj.mjOBJ_SITE)
                               or model.sensor_objid[s] != site_id):
                    raise self.fail(f"{where}.{key}", f"sensor {sensor!r} is not a "
                                                      f"{kind.name.removeprefix('mjSENS_').lower()} sensor on site {site!r}")
                if s < 0:
                    spec.add_sensor(name=sensor, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
                sensors[key] = sensor
            if len(set(sensors.values())) != 2:
                raise self.fail(f"{where}.torque_sensor", "force and torque sensors must differ")
            sole_body = self.string(rc.get("sole_body", body_name), where + ".sole_body")
            sole = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, sole_body)
            if sole <= 0:
                raise self.fail(where + ".sole_body", f"no body {sole_body!r} in the model")
            if not subtree_mask(model, body)[sole]:
                raise self.fail(where + ".sole_body", f"body {sole_body!r} is not below the sensor body "
                                                      f"{body_name!r}")
            out.append(ContactConfig(
                name=limb, sensor_body=body_name, site=site, sole_body=sole_body,
                sole_center=self.numbers(self.get(rc, "sole_center", where + "."), where + ".sole_center",
                                         "sole_center", 3),
                sole_half_extent=self.numbers(self.get(rc, "sole_half_extent", where + "."),
                                              where + ".sole_half_extent", "sole_half_extent", 2),
                **sensors))
        self._separate_limbs(model, bodies, out)
        return out

    def _separate_limbs(self, model: mujoco.MjModel, bodies: list[int], out: list[ContactConfig]) -> None:
        """Fail where a contact's sensor body (``bodies``, ids of ``out``'s) is below another's."""
        for i, b in enumerate(bodies):
            inside = subtree_mask(model, b)
            for k, other in enumerate(bodies):
                if k != i and inside[other]:
                    raise self.fail(f"contacts[{k}].sensor_body", f"body {out[k].sensor_body!r} is below "
                                                                  f"contacts[{i}]'s sensor body {out[i].sensor_body!r}: "
                                                                  "each contact needs a limb of its own")

    # ------------------------------------------------------------------ joints

    def joint_id(self, model: mujoco.MjModel, name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def actuated_joint(self, name: Any, field: str, actuated: list[str]) -> str:
        name = self.string(name, field)
        if name not in actuated:
            raise self.fail(field, f"{name!r} is not an actuated joint")
        return name

    def posture(self, value: Any, model: mujoco.MjModel, actuated: list[str]) -> dict[str, float]:
        out = {}
        for j, v in self.mapping(value, "posture").items():
            self.actuated_joint(j, "posture", actuated)
            jid = self.joint_id(model, j)
            limited = bool(model.jnt_limited[jid])
            out[j] = self.number(v, f"posture.{j}", "posture", tuple(model.jnt_range[jid]) if limited else None,
                                 "the joint's range " if limited else "")
        return out

    def groups(self, value: Any, actuated: list[str]) -> dict[str, tuple[str, ...]]:
        """Expand the group patterns; every actuated joint must match exactly one group."""
        raw = self.mapping(value, "groups")
        if not raw:
            raise self.fail("groups", "must be a non-empty mapping")
        groups: dict[str, list[str]] = {}
        owner: dict[str, str] = {}
        for g, patterns in raw.items():
            where = f"groups.{g}"
            if not isinstance(patterns, list) or not patterns:
                raise self.fail(where, f"must be a non-empty list of joint-name patterns, got {yamlfile.excerpt(patterns)}")
            groups[g] = []
            for i, p in enumerate(patterns):
                p = self.string(p, f"{where}[{i}]")
                try:
                    rx = re.compile(p)
                except re.error as e:
                    raise self.fail(where, f"pattern {yamlfile.excerpt(p)} is not a regular expression: {e}") from None
                hits = [j for j in actuated if rx.fullmatch(j)]
                if not hits:
                    raise self.fail(where, f"pattern {yamlfile.excerpt(p)} matches no actuated joint")
                for j in hits:
                    if j in owner and owner[j] != g:
                        raise self.fail(where, f"joint {j!r} is in groups {owner[j]!r} and {g!r}")
                    owner[j] = g
                    if j not in groups[g]:
                        groups[g].append(j)
        missing = [j for j in actuated if j not in owner]
        if missing:
            raise self.fail("groups", f"leaves actuated joints {yamlfile.excerpt(missing)} in no group")
        return {g: tuple(js) for g, js in groups.items()}


def _is_torque_motor(model: mujoco.MjModel, a: int) -> bool:
    """Actuator ``a`` is a plain torque motor: force = ctrl (gain 1, no bias, no dynamics, no delay)."""
    return (model.actuator_gaintype[a] == int(mujoco.mjtGain.mjGAIN_FIXED) and model.actuator_gainprm[a, 0] == 1.0
            and model.actuator_biastype[a] == int(mujoco.mjtBias.mjBIAS_NONE)
            and model.actuator_dyntype[a] == int(mujoco.mjtDyn.mjDYN_NONE)
            and not model.actuator_delay[a])


def _force_bound(model: mujoco.MjModel, a: int) -> float:
    """The largest |actuator force| actuator ``a`` can exert at rest, in actuator units (joint
    torque / gear): its forcerange if limited, else for a fixed-gain actuator with affine or no
    bias the maximum of ``|gain u + b0 + b1 gear q|`` over its control (or activation) range
    and the joint's range; 0 when unbounded or unknown."""
    if model.actuator_forcelimited[a]:
        return float(np.max(np.abs(model.actuator_forcerange[a])))
    if model.actuator_gaintype[a] != int(mujoco.mjtGain.mjGAIN_FIXED) or model.actuator_biastype[a] not in (
            int(mujoco.mjtBias.mjBIAS_NONE), int(mujoco.mjtBias.mjBIAS_AFFINE)):
        return 0.0
    integrates = model.actuator_dyntype[a] == int(mujoco.mjtDyn.mjDYN_INTEGRATOR)
    if integrates and not model.actuator_actlimited[a] or not integrates and not model.actuator_ctrllimited[a]:
        return 0.0
    u = model.actuator_actrange[a] if integrates else model.actuator_ctrlrange[a]
    gain = model.actuator_gainprm[a, 0]
    affine = model.actuator_biastype[a] == int(mujoco.mjtBias.mjBIAS_AFFINE)
    b0, b1 = (model.actuator_biasprm[a, 0], model.actuator_biasprm[a, 1]) if affine else (0.0, 0.0)
    j = model.actuator_trnid[a, 0]
    if b1 != 0.0 and not model.jnt_limited[j]:
        return 0.0
    q = model.jnt_range[j] if b1 != 0.0 else np.zeros(2)
    length = model.actuator_gear[a, 0] * q
    corners = [gain * ui + b0 + b1 * li for ui in u for li in length]
    bound = float(np.max(np.abs(corners)))
    return bound if math.isfinite(bound) else 0.0


def standing_base_height(robot: Robot) -> float:
    """Base height (m) at which the lowest point of the soles' collision geoms touches z = 0,
    with the base upright and the joints at the posture."""
    m = robot.model
    sole_bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, c.sole_body) for c in robot.config.contacts]
    in_limb = np.any([subtree_mask(m, b) for b in sole_bodies], axis=0)
    geoms = [g for g in range(m.ngeom) if in_limb[m.geom_bodyid[g]]]
    return -lowest_point(m, robot.initial_qpos(base_height=0.0), geoms)
