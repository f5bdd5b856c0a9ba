"""The built-in HRP-4-class humanoid, built with MuJoCo's ``MjSpec`` from one parameter table.

What is HRP-4's and what is not. Published for HRP-4 ([K11] Kaneko et al., "Humanoid robot
HRP-4 - humanoid robotics platform with lightweight and slim body", IROS 2011, and [P] the
paper, Sec. III-A): height 1514 mm, mass 39 kg, 37 rigid-joint DOF (arms 9 each: shoulder
pitch/roll/yaw, elbow pitch, wrist yaw/pitch/roll, 2 hand joints; legs 7 each: hip yaw/roll/pitch,
knee pitch, ankle pitch/roll, toe pitch; torso 3; head 2), an IMU in the waist, and a 6-axis F/T
sensor on each leg just below the ankle joints with the foot and toe links below it. Everything
else here - segment lengths, masses, centres of mass, inertias, joint ranges, rotor inertias,
torque limits - is human-proportioned (an average Japanese woman scaled to 1514 mm: Drillis &
Contini segment-length fractions of height, de Leva-style segment mass fractions, adjusted so
the total is 39 kg), NOT HRP-4's CAD. Treat it as an HRP-4-class robot, not as HRP-4.

Frames at q = 0: every body frame is aligned with the world (x forward, y left, z up); ``R_``
is the right (-y) side. Left limbs are the mirror image (y -> -y) of the right ones; hinge axes
are the same on both sides (as on HRP-4 and JVRC-1), so the ranges and postures of roll and yaw
joints change sign on the left. Sign conventions that matter: knee flexion is positive about
+y (a bent knee has q > 0, so gravity's holding torque on it is negative, Table I of [P]); hip
flexion, ankle dorsiflexion, shoulder forward flexion and elbow flexion are q < 0.

Names: the body moved by hinge ``J`` is ``J_LINK`` (``R_KNEE_P_LINK`` is the shank,
``R_ELBOW_P_LINK`` the forearm, ``NECK_P_LINK`` the head, ``CHEST_R_LINK`` the chest); the
pelvis is ``WAIST`` (free joint ``root``, IMU site ``imu``); below each ankle roll link, welded,
the F/T sensor body ``R_FT`` (site ``R_FT_site``), the foot ``R_FOOT`` (origin on the sole
plane under the ankle) and the toe ``R_TOE`` (hinge ``R_TOE_P``). Motors are ``J_motor``, in
the order right leg, left leg, torso, head, right arm and hand, left arm and hand. Keyframe
``stand`` is the half-sitting posture at ``config.base_height``; camera ``track`` follows the
robot from the front right.

Public API: :data:`NAME` and :func:`build`.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .base import ContactConfig, Gains, Robot, RobotConfig, lowest_point

NAME = "hrp4_class"

# ===================================== parameter table ======================================
# Sources: [K11] / [P] as in the module docstring; [H] human-proportioned (Drillis-Contini
# lengths x 1.514 m, de Leva-style mass fractions), our choice, not HRP-4 data; [D] a design
# choice of this model (simulation robustness, PD stability at 1 ms).

HEIGHT = 1.514  # m, standing height, top of head [K11]
MASS = 39.0  # kg, total [K11]

# --- vertical layout (standing straight, sole at z = 0), m ---
ANKLE_HEIGHT = 0.085  # ankle axes above the sole [H]+[D]: human 0.039 H, higher for the F/T sensor
FT_DROP = 0.035  # F/T sensor origin below the ankle axes ("just below the ankle") [K11]+[D]
SHANK = 0.33  # knee axis to ankle axes [H]: knee at 0.275 H = 0.415 m (Drillis 0.285 H)
THIGH = 0.33  # hip centre to knee axis [H]: hip joint centre at 0.49 H = 0.745 m
HIP_Y_DROP = 0.05  # waist origin to hip-yaw joint [D]
HIP_RP_DROP = 0.04  # hip-yaw joint to the hip roll/pitch centre [D]
HIP_WIDTH = 0.075  # |y| of the hip joints [H] (slim pelvis, as HRP-4's "slim body")
WAIST_Y_RISE = 0.08  # waist origin to waist-yaw joint [D]
CHEST_RISE = 0.10  # waist-yaw joint to chest pitch/roll centre [D]
SHOULDER_RISE = 0.223  # chest centre to shoulder centre: shoulders at 0.818 H = 1.238 m [H]
SHOULDER_WIDTH = 0.17  # |y| of the shoulder centres [H] (biacromial 0.259 H ~ 0.39 m)
NECK_RISE = 0.275  # chest centre to neck-yaw joint (1.290 m, below the chin at ~0.87 H) [H]
NECK_P_RISE = 0.04  # neck yaw to neck pitch (1.330 m) [D]
NECK_P_HEIGHT = (ANKLE_HEIGHT + SHANK + THIGH + HIP_RP_DROP + HIP_Y_DROP + WAIST_Y_RISE
                 + CHEST_RISE + NECK_RISE + NECK_P_RISE)  # 1.330 m above the sole
HEAD_TOP = HEIGHT - NECK_P_HEIGHT  # neck pitch to top of head, 0.184 m (head 0.13 H) [H]
UPPER_ARM = 0.27  # shoulder to elbow [H] (0.186 H = 0.28 m)
FOREARM = 0.22  # elbow to wrist [H] (0.146 H)
PALM = 0.085  # wrist to finger joints [H]
FOOT_HEEL = 0.07  # heel behind the ankle axis [H]
FOOT_FRONT = 0.09  # toe joint ahead of the ankle axis [H]
TOE = 0.06  # toe joint to toe tip [H]; sole length 0.22 m
FOOT_HALF_WIDTH = 0.05  # sole half width [H]
SOLE_THICK = 0.03  # sole / toe box thickness [D]


@dataclass(frozen=True)
class _Joint:
    """One hinge: axis in the body frame, range rad, armature kg m^2 (reflected rotor inertia
    J_rotor N^2 of a harmonic-drive joint), damping N m s/rad, torque limit N m, group."""

    name: str
    axis: tuple[float, float, float]
    range: tuple[float, float]
    armature: float
    damping: float
    tau_max: float
    group: str


@dataclass(frozen=True)
class _Link:
    """One body: parent, origin in the parent frame at q = 0, its joint (None = welded), mass kg,
    COM in the body frame, inertia envelope (full box size, inertia = solid box of this mass about
    the COM), geoms ``("capsule", fromto, radius)`` or ``("box", centre, half sizes)``, colour
    key, and whether the geoms collide with the floor."""

    body: str
    parent: str
    pos: tuple[float, float, float]
    joint: _Joint | None
    mass: float
    com: tuple[float, float, float]
    box: tuple[float, float, float]
    geoms: tuple
    rgba: str
    collide: bool = False


# Masses [H]: de Leva-style fractions of 39 kg (pelvis 12 %, trunk above it 27 %, head 6.7 %,
# each arm 4.8 %, each leg 22 %: thigh 14.3 % incl. hip actuators, shank 4.9 %, ankle + F/T +
# foot + toe 2.9 %). Armature [D]: 0.15-0.25 legs and torso, 0.03-0.08 arms, 0.03 toe, 0.02
# neck, 0.002 fingers (order of magnitude of J_rotor N^2 for N ~ 100-160, not HRP-4 data); it
# sets the stiff-PD stability margin at 1 ms (see GAINS). Torque limits [H]+[D]: legs
# 80-150 N m, torso 60-100, arms 30-50, wrist 10, neck 10, hand 5 (human-scale, an HRP-4-sized
# robot's peak torques are of this order); toe 30 N m and stiff, so the sole stays rigid up to
# the toe tip when the COP moves forward (loads at the elbows). Ranges [H]: human joint ranges,
# rounded.
_LINKS: tuple[_Link, ...] = (
    # ---- pelvis (free base) ----
    _Link("WAIST", "world", (0, 0, 0), None, 4.80, (0, 0, -0.02), (0.14, 0.22, 0.12),
          (("box", (0, 0, -0.02), (0.07, 0.11, 0.06)),), "pelvis"),
    # ---- right leg (mirrored to the left) ----
    _Link("R_HIP_Y_LINK", "WAIST", (0, -HIP_WIDTH, -HIP_Y_DROP),
          _Joint("R_HIP_Y", (0, 0, 1), (-0.7, 0.7), 0.15, 0.5, 80.0, "legs"),
          0.40, (0, 0, -0.02), (0.07, 0.07, 0.05),
          (("capsule", (0, 0, 0.0, 0, 0, -0.03), 0.035),), "joint"),
    _Link("R_HIP_R_LINK", "R_HIP_Y_LINK", (0, 0, -HIP_RP_DROP),
          _Joint("R_HIP_R", (1, 0, 0), (-0.6, 0.35), 0.25, 0.5, 150.0, "legs"),
          0.60, (0, 0, 0), (0.09, 0.08, 0.08),
          (("capsule", (-0.045, 0, 0, 0.045, 0, 0), 0.04),), "joint"),
    _Link("R_HIP_P_LINK", "R_HIP_R_LINK", (0, 0, 0),
          _Joint("R_HIP_P", (0, 1, 0), (-2.0, 0.5), 0.25, 0.5, 150.0, "legs"),
          4.56, (0, 0, -0.14), (0.12, 0.12, 0.33),
          (("capsule", (0, 0, -0.03, 0, 0, -THIGH + 0.03), 0.06),), "limb"),
    _Link("R_KNEE_P_LINK", "R_HIP_P_LINK", (0, 0, -THIGH),
          _Joint("R_KNEE_P", (0, 1, 0), (0.0, 2.4), 0.25, 0.5, 150.0, "legs"),
          1.90, (0, 0, -0.14), (0.09, 0.09, 0.33),
          (("capsule", (0, 0, -0.01, 0, 0, -SHANK + 0.04), 0.045),), "limb2"),
    _Link("R_ANKLE_P_LINK", "R_KNEE_P_LINK", (0, 0, -SHANK),
          _Joint("R_ANKLE_P", (0, 1, 0), (-1.0, 0.8), 0.20, 0.5, 120.0, "legs"),
          0.15, (0, 0, 0), (0.05, 0.07, 0.05),
          (("capsule", (0, -0.03, 0, 0, 0.03, 0), 0.028),), "joint"),
    _Link("R_ANKLE_R_LINK", "R_ANKLE_P_LINK", (0, 0, 0),
          _Joint("R_ANKLE_R", (1, 0, 0), (-0.5, 0.5), 0.15, 0.5, 100.0, "legs"),
          0.25, (0, 0, -0.015), (0.07, 0.06, 0.04),
          (("capsule", (-0.03, 0, 0, 0.03, 0, 0), 0.028),), "joint"),
    # F/T sensor body, welded below the ankle roll link [K11]; 0.15 kg is the sensor itself [D].
    _Link("R_FT", "R_ANKLE_R_LINK", (0, 0, -FT_DROP), None, 0.15, (0, 0, 0), (0.07, 0.07, 0.02),
          (("box", (0, 0, 0), (0.035, 0.035, 0.01)),), "sensor"),
    # Foot, welded below the sensor; its origin is on the sole plane, under the ankle.
    _Link("R_FOOT", "R_FT", (0, 0, -(ANKLE_HEIGHT - FT_DROP)), None, 0.45,
          ((FOOT_FRONT - FOOT_HEEL) / 2, 0, 0.02), (FOOT_HEEL + FOOT_FRONT, 0.10, 0.04),
          (("box", ((FOOT_FRONT - FOOT_HEEL) / 2, 0, SOLE_THICK / 2),
            ((FOOT_HEEL + FOOT_FRONT) / 2, FOOT_HALF_WIDTH, SOLE_THICK / 2)),
           ("capsule", (0, 0, SOLE_THICK, 0, 0, 0.04), 0.025)), "foot", True),
    _Link("R_TOE", "R_FOOT", (FOOT_FRONT, 0, SOLE_THICK / 2),
          _Joint("R_TOE_P", (0, 1, 0), (-0.8, 0.8), 0.03, 0.1, 30.0, "toes"),
          0.12, (TOE / 2, 0, 0), (TOE, 0.10, SOLE_THICK),
          (("box", (TOE / 2, 0, 0), (TOE / 2, FOOT_HALF_WIDTH, SOLE_THICK / 2)),), "toe", True),
    # ---- torso ----
    _Link("WAIST_Y_LINK", "WAIST", (0, 0, WAIST_Y_RISE),
          _Joint("WAIST_Y", (0, 0, 1), (-1.0, 1.0), 0.15, 0.5, 60.0, "torso"),
          1.50, (0, 0, 0.05), (0.12, 0.18, 0.10),
          (("box", (0, 0, 0.0375), (0.065, 0.095, 0.0725)),), "abdomen"),
    _Link("CHEST_P_LINK", "WAIST_Y_LINK", (0, 0, CHEST_RISE),
          _Joint("CHEST_P", (0, 1, 0), (-0.5, 1.0), 0.15, 0.5, 100.0, "torso"),
          0.50, (0, 0, 0), (0.06, 0.10, 0.06),
          (("capsule", (0, -0.04, 0, 0, 0.04, 0), 0.035),), "joint"),
    _Link("CHEST_R_LINK", "CHEST_P_LINK", (0, 0, 0),
          _Joint("CHEST_R", (1, 0, 0), (-0.5, 0.5), 0.15, 0.5, 100.0, "torso"),
          8.70, (-0.01, 0, 0.13), (0.18, 0.25, 0.24),
          (("box", (-0.01, 0, 0.135), (0.085, 0.125, 0.12)),
           ("capsule", (0, -SHOULDER_WIDTH + 0.04, SHOULDER_RISE, 0, SHOULDER_WIDTH - 0.04,
                        SHOULDER_RISE), 0.035)), "chest"),
    # ---- head ----
    _Link("NECK_Y_LINK", "CHEST_R_LINK", (0, 0, NECK_RISE),
          _Joint("NECK_Y", (0, 0, 1), (-1.2, 1.2), 0.02, 0.05, 10.0, "head"),
          0.25, (0, 0, 0.02), (0.05, 0.05, 0.04),
          (("capsule", (0, 0, -0.02, 0, 0, 0.03), 0.03),), "joint"),
    _Link("NECK_P_LINK", "NECK_Y_LINK", (0, 0, NECK_P_RISE),
          _Joint("NECK_P", (0, 1, 0), (-0.8, 0.8), 0.02, 0.05, 10.0, "head"),
          2.35, (0.01, 0, 0.09), (0.17, 0.15, 0.20),
          (("capsule", (0.01, 0, 0.06, 0.01, 0, HEAD_TOP - 0.084), 0.084),
           ("box", (0.075, 0, 0.095), (0.025, 0.06, 0.025))), "head"),
    # ---- right arm (mirrored to the left) ----
    _Link("R_SHOULDER_P_LINK", "CHEST_R_LINK", (0, -SHOULDER_WIDTH, SHOULDER_RISE),
          _Joint("R_SHOULDER_P", (0, 1, 0), (-3.0, 1.0), 0.08, 0.2, 50.0, "arms"),
          0.15, (0, 0, 0), (0.06, 0.06, 0.06),
          (("capsule", (0, 0.01, 0, 0, -0.02, 0), 0.04),), "joint"),
    _Link("R_SHOULDER_R_LINK", "R_SHOULDER_P_LINK", (0, 0, 0),
          _Joint("R_SHOULDER_R", (1, 0, 0), (-1.7, 0.2), 0.08, 0.2, 50.0, "arms"),
          0.15, (0, 0, 0), (0.06, 0.06, 0.06), (), "joint"),
    _Link("R_SHOULDER_Y_LINK", "R_SHOULDER_R_LINK", (0, 0, 0),
          _Joint("R_SHOULDER_Y", (0, 0, 1), (-1.5, 1.5), 0.06, 0.2, 30.0, "arms"),
          0.70, (0, 0, -0.11), (0.07, 0.07, 0.27),
          (("capsule", (0, 0, -0.04, 0, 0, -UPPER_ARM + 0.03), 0.035),), "limb"),
    _Link("R_ELBOW_P_LINK", "R_SHOULDER_Y_LINK", (0, 0, -UPPER_ARM),
          _Joint("R_ELBOW_P", (0, 1, 0), (-2.5, 0.0), 0.06, 0.2, 40.0, "arms"),
          0.55, (0, 0, -0.09), (0.06, 0.06, 0.22),
          (("capsule", (0, 0, 0, 0, 0, -FOREARM + 0.02), 0.03),), "limb2"),
    _Link("R_WRIST_Y_LINK", "R_ELBOW_P_LINK", (0, 0, -FOREARM),
          _Joint("R_WRIST_Y", (0, 0, 1), (-1.5, 1.5), 0.03, 0.05, 10.0, "arms"),
          0.08, (0, 0, 0), (0.04, 0.04, 0.03), (), "joint"),
    _Link("R_WRIST_P_LINK", "R_WRIST_Y_LINK", (0, 0, 0),
          _Joint("R_WRIST_P", (0, 1, 0), (-1.2, 1.2), 0.03, 0.05, 10.0, "arms"),
          0.06, (0, 0, 0), (0.04, 0.04, 0.03),
          (("capsule", (0, -0.015, 0, 0, 0.015, 0), 0.022),), "joint"),
    _Link("R_WRIST_R_LINK", "R_WRIST_P_LINK", (0, 0, 0),
          _Joint("R_WRIST_R", (1, 0, 0), (-1.0, 1.0), 0.03, 0.05, 10.0, "arms"),
          0.12, (0, 0, -0.045), (0.07, 0.025, 0.08),
          (("box", (0, 0, -0.045), (0.035, 0.0125, 0.04)),), "hand"),
    _Link("R_HAND_J0_LINK", "R_WRIST_R_LINK", (0.025, 0, -PALM),
          _Joint("R_HAND_J0", (0, 1, 0), (-1.0, 0.3), 0.002, 0.01, 5.0, "hands"),
          0.03, (0, 0, -0.025), (0.02, 0.02, 0.05),
          (("capsule", (0, 0, 0, 0, 0, -0.05), 0.01),), "hand"),
    _Link("R_HAND_J1_LINK", "R_WRIST_R_LINK", (-0.025, 0, -PALM),
          _Joint("R_HAND_J1", (0, 1, 0), (-0.3, 1.0), 0.002, 0.01, 5.0, "hands"),
          0.03, (0, 0, -0.025), (0.02, 0.02, 0.05),
          (("capsule", (0, 0, 0, 0, 0, -0.05), 0.01),), "hand"),
)

# Half-sitting neutral posture [P] Fig. 1 / Sec. III-C: "hips and knees slightly bent and arms
# extended out with a bend at the elbows". Right side, rad; the left is mirrored. Hip/knee/ankle
# pitch sum to zero (torso upright, feet flat); hip and ankle are offset by +/-0.01 from the
# symmetric -knee/2 so the whole-body COM sits above the centre of the support polygon (within
# 1 mm; the arms reach forward, the ankle is 4 cm behind the sole centre). The knee angle is
# chosen so the right knee carries about -20 N m standing still ([P] Table I: -20.03); at
# knee 0.9 it is -18, and a barely bent knee carries almost nothing.
POSTURE_RIGHT: dict[str, float] = {
    "R_HIP_P": -0.48,
    "R_KNEE_P": 0.98,
    "R_ANKLE_P": -0.50,
    "R_SHOULDER_P": -0.35,  # upper arms ~20 deg forward
    "R_SHOULDER_R": -0.15,  # slightly out from the body
    "R_ELBOW_P": -1.20,  # forearms pointing forward, ~5 deg below horizontal
}

# Stiff position gains per group [D]. Explicit PD at dt = 1 ms is stable when, for every joint,
# sqrt(kp / I_eff) dt < 0.2 and kd dt / I_eff < 0.5, with I_eff >= the joint's armature (the
# Schur complement of the mass matrix is at least the armature): the smallest armature in each
# group gives legs 0.14 / 0.20, toes 0.14 / 0.20, torso 0.12 / 0.13, arms 0.14 / 0.20, head and
# hands 0.10 / 0.10.
GAINS: dict[str, Gains] = {
    "legs": Gains(kp=3000.0, kd=30.0),
    "toes": Gains(kp=600.0, kd=6.0),
    "torso": Gains(kp=2000.0, kd=20.0),
    "head": Gains(kp=200.0, kd=2.0),
    "arms": Gains(kp=600.0, kd=6.0),
    "hands": Gains(kp=20.0, kd=0.2),
}

# Simulation settings [D].
TIMESTEP = 0.001  # s
SOLVER_ITERATIONS = 100
FLOOR_FRICTION = (1.0, 0.005, 0.0001)  # sliding, torsional, rolling (MuJoCo defaults)

_RGBA = {  # white shell, grey joints, dark feet, yellow F/T sensors
    "pelvis": (0.35, 0.37, 0.42, 1), "abdomen": (0.55, 0.57, 0.62, 1),
    "chest": (0.92, 0.92, 0.94, 1), "head": (0.95, 0.95, 0.97, 1),
    "limb": (0.85, 0.86, 0.90, 1), "limb2": (0.70, 0.74, 0.82, 1),
    "joint": (0.30, 0.32, 0.36, 1), "hand": (0.25, 0.27, 0.30, 1),
    "sensor": (0.95, 0.75, 0.10, 1), "foot": (0.20, 0.22, 0.26, 1), "toe": (0.45, 0.20, 0.20, 1),
    "visor": (0.08, 0.09, 0.12, 1),
}
# ============================================================================================


def _mirror_name(name: str) -> str:
    return "L_" + name[2:] if name.startswith("R_") else name


def _mirror_vec(v: tuple) -> tuple:
    """Mirror points (x, y, z, ...) in the x-z plane: every second of each triple negated."""
    return tuple(-c if i % 3 == 1 else c for i, c in enumerate(v))


def _mirror_joint(j: _Joint) -> _Joint:
    """Same axis; a roll or yaw joint's range changes sign, a pitch joint's does not."""
    lo, hi = j.range
    rng = (lo, hi) if j.axis == (0, 1, 0) else (-hi, -lo)
    return _Joint(_mirror_name(j.name), j.axis, rng, j.armature, j.damping, j.tau_max, j.group)


def _mirror_link(link: _Link) -> _Link:
    geoms = tuple((kind, _mirror_vec(where), size) for kind, where, size in link.geoms)
    return _Link(_mirror_name(link.body), _mirror_name(link.parent), _mirror_vec(link.pos),
                 _mirror_joint(link.joint) if link.joint else None, link.mass,
                 _mirror_vec(link.com), link.box, geoms, link.rgba, link.collide)


def _all_links() -> tuple[_Link, ...]:
    """The table with the left limbs added: pelvis, right leg, left leg, torso and head, right
    arm, left arm (parents before children; this is also the joint and actuator order)."""
    rows = {sec: [k for k in _LINKS if _section(k) == sec]
            for sec in ("base", "legs", "torso", "arms")}
    out = rows["base"] + rows["legs"] + [_mirror_link(k) for k in rows["legs"]] + rows["torso"]
    return tuple(out + rows["arms"] + [_mirror_link(k) for k in rows["arms"]])


def _section(link: _Link) -> str:
    name = link.body
    if name == "WAIST":
        return "base"
    if any(s in name for s in ("HIP", "KNEE", "ANKLE", "FT", "FOOT", "TOE")):
        return "legs"
    if any(s in name for s in ("SHOULDER", "ELBOW", "WRIST", "HAND")):
        return "arms"
    return "torso"  # WAIST_Y, CHEST, NECK


def _posture() -> dict[str, float]:
    """Both sides: pitch joints copied, roll and yaw joints negated on the left."""
    axes = {k.joint.name: k.joint.axis for k in _LINKS if k.joint}
    post = dict(POSTURE_RIGHT)
    for name, q in POSTURE_RIGHT.items():
        post[_mirror_name(name)] = q if axes[name] == (0, 1, 0) else -q
    return post


def _box_inertia(mass: float, size: tuple[float, float, float]) -> list[float]:
    """Principal inertia of a solid box of full size ``size`` and mass ``mass``, kg m^2."""
    x, y, z = size
    return [mass / 12 * (y * y + z * z), mass / 12 * (x * x + z * z), mass / 12 * (x * x + y * y)]


def _look_at_quat(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Quaternion of a camera at ``eye`` looking at ``target`` with the world z up."""
    back = eye - target
    back /= np.linalg.norm(back)  # camera +z points away from the scene
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([right, up, back]).flatten())
    return quat


def _make_spec(base_z: float) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = NAME
    spec.compiler.degree = False  # radians everywhere (MuJoCo 4 defaults to degrees)
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = TIMESTEP
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.iterations = SOLVER_ITERATIONS
    spec.option.ls_iterations = 50
    spec.option.tolerance = 1e-10
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]

    world = spec.worldbody
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512,
                     rgb1=[0.25, 0.30, 0.36], rgb2=[0.18, 0.22, 0.27])
    mat = spec.add_material(name="grid", texrepeat=[8, 8], reflectance=0.1)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[10, 10, 0.05],
                   material="grid", contype=1, conaffinity=1, friction=list(FLOOR_FRICTION))
    world.add_light(name="sun", pos=[0.5, -1.0, 3.5], dir=[-0.15, 0.3, -1.0],
                    diffuse=[0.8, 0.8, 0.8], castshadow=True)

    bodies = {"world": world}
    for link in _all_links():
        parent = bodies[link.parent]
        pos = [0.0, 0.0, base_z] if link.body == "WAIST" else list(link.pos)
        body = parent.add_body(name=link.body, pos=pos)
        body.explicitinertial = True
        body.mass = link.mass
        body.ipos = list(link.com)
        body.inertia = _box_inertia(link.mass, link.box)
        bodies[link.body] = body
        if link.body == "WAIST":
            body.add_freejoint(name="root")
            body.add_site(name="imu", pos=[0, 0, 0], size=[0.01, 0.01, 0.01])
            eye = np.array([2.1, -1.6, 0.3])
            look = _look_at_quat(eye, np.array([0.0, 0.0, -0.08]))
            body.add_camera(name="track", pos=eye.tolist(), quat=look.tolist(), fovy=42,
                            mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM)
        if link.joint is not None:
            j = link.joint
            body.add_joint(name=j.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(j.axis),
                           range=list(j.range), limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                           armature=j.armature, damping=j.damping)
        if link.body.endswith("_FT"):
            body.add_site(name=f"{link.body}_site", pos=[0, 0, 0], size=[0.012, 0.012, 0.012])
        for k, (kind, a, b) in enumerate(link.geoms):
            rgba = list(_RGBA["visor" if (link.body == "NECK_P_LINK" and k == 1) else link.rgba])
            # contype 1 / conaffinity 0: touches the floor (conaffinity 1), never another link
            bits = dict(contype=int(link.collide), conaffinity=0)
            if kind == "capsule":
                body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=list(a), size=[b, 0, 0],
                              rgba=rgba, **bits)
            else:
                body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(a), size=list(b),
                              rgba=rgba, friction=list(FLOOR_FRICTION), **bits)

    site = mujoco.mjtObj.mjOBJ_SITE
    spec.add_sensor(name="imu_gyro", type=mujoco.mjtSensor.mjSENS_GYRO, objtype=site, objname="imu")
    spec.add_sensor(name="imu_acc", type=mujoco.mjtSensor.mjSENS_ACCELEROMETER, objtype=site,
                    objname="imu")
    spec.add_sensor(name="imu_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=site,
                    objname="imu")
    for side in ("R", "L"):
        spec.add_sensor(name=f"{side}_FT_force", type=mujoco.mjtSensor.mjSENS_FORCE, objtype=site,
                        objname=f"{side}_FT_site")
        spec.add_sensor(name=f"{side}_FT_torque", type=mujoco.mjtSensor.mjSENS_TORQUE, objtype=site,
                        objname=f"{side}_FT_site")

    for link in _all_links():
        if link.joint is None:
            continue
        j = link.joint
        act = spec.add_actuator(name=f"{j.name}_motor", target=j.name,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.gear = [1, 0, 0, 0, 0, 0]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-j.tau_max, j.tau_max]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-j.tau_max, j.tau_max]
    return spec


def _contact(side: str) -> ContactConfig:
    return ContactConfig(
        name="right_foot" if side == "R" else "left_foot",
        sensor_body=f"{side}_FT", site=f"{side}_FT_site",
        force_sensor=f"{side}_FT_force", torque_sensor=f"{side}_FT_torque",
        sole_body=f"{side}_FOOT",
        # the whole sole, heel to toe tip with the toe flat, on the sole plane (foot origin)
        sole_center=((FOOT_FRONT + TOE - FOOT_HEEL) / 2, 0.0, 0.0),
        sole_half_extent=((FOOT_HEEL + FOOT_FRONT + TOE) / 2, FOOT_HALF_WIDTH),
    )


def build() -> Robot:
    """The HRP-4-class humanoid: compiled model (floor, IMU, F/T sensors, 37 motors) and config.

    ``config.base_height`` is computed by forward kinematics so that the soles just touch the
    floor in ``config.posture``; the model's keyframe ``stand`` holds that state
    (``Robot.initial_qpos()``). The model's ``qpos0`` (all joints 0) stands straight-kneed with
    the soles just touching the floor.
    """
    posture = _posture()
    probe = _make_spec(0.0).compile()
    bent = probe.qpos0.copy()
    bent[2] = 0.0
    for name, q in posture.items():
        bent[probe.jnt_qposadr[mujoco.mj_name2id(probe, mujoco.mjtObj.mjOBJ_JOINT, name)]] = q
    straight = probe.qpos0.copy()
    straight[2] = 0.0
    straight_height, base_height = -lowest_point(probe, straight), -lowest_point(probe, bent)

    spec = _make_spec(straight_height)
    model = spec.compile()
    qpos = model.qpos0.copy()
    qpos[2] = base_height
    for name, q in posture.items():
        qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]] = q
    spec.add_key(name="stand", qpos=qpos.tolist())
    model = spec.compile()
    if abs(model.body_subtreemass[0] - MASS) > 1e-9:
        raise ValueError(f"{NAME}: link masses sum to {model.body_subtreemass[0]} kg, not {MASS}")

    groups: dict[str, list[str]] = {g: [] for g in GAINS}
    limits: dict[str, float] = {g: 0.0 for g in GAINS}
    for link in _all_links():
        if link.joint is not None:
            groups[link.joint.group].append(link.joint.name)
            limits[link.joint.group] = max(limits[link.joint.group], link.joint.tau_max)

    config = RobotConfig(
        name=NAME,
        base_body="WAIST",
        contacts=(_contact("R"), _contact("L")),
        posture=posture,
        groups={g: tuple(j) for g, j in groups.items()},
        gains=GAINS,
        torque_limits=limits,
        knees=("R_KNEE_P", "L_KNEE_P"),
        hips=("R_HIP_P", "L_HIP_P"),
        load_bodies=("R_ELBOW_P_LINK", "L_ELBOW_P_LINK"),
        base_height=base_height,
    )
    return Robot(config=config, model=model)
