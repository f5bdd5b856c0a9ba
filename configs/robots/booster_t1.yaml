# Booster T1 (Booster Robotics; MJCF from MuJoCo Menagerie), third-party test data, Apache-2.0.
# Reached from ../shared/robots/booster_t1 beside the checkout; never copied into the project.
# 31.6 kg, 23 joints. It ships with position servos (kp 75, kv 5): the loader replaces them by
# torque motors with the joints' own limits (actuatorfrcrange: hips 45/30/30, knees 60, ankles
# 20/15, waist 30, arms 18, head 7 N·m) and warns once. No F/T sensors in the model: the loader
# adds a site and force/torque sensors at each foot link's origin, on the ankle roll axis (the
# foot link carries the ankle roll joint, which acts across the sensor; the ankle pitch is on
# the small Ankle_Cross link above it).
name: booster_t1
mjcf: ../../../shared/robots/booster_t1/scene.xml
base_body: Trunk                    # the free body; the legs hang from its Waist link
# The direct band of env v3's backbone (Hz). Not the default 0.25 Hz lower corner: its light
# feet leave the ankles' damping at its cap (0.5 M_ii / dt), and the in-phase ankle sway at
# 4-5 Hz is barely damped even under direct at 200 Hz (-0.044 /s at 1 ms; +23 /s at the env's
# 2.5 ms). A band's phase there, the high-pass lead minus the low-pass lag, decides it. The
# linearised loop's 4-5 Hz mode (propgc analyse stability; docs/reproduction.md §8):
#   at 1 ms:   0.25-30 Hz +1.39 /s, 0.5-30 Hz -0.20 /s, 1-30 Hz -3.7 /s;
#   at 2.5 ms (implicitfast): 0.5-30 Hz +0.20 /s, 1-30 Hz -3.3 /s.
direct_band_hz: [1.0, 30.0]
contacts:
  - name: right_foot
    sensor_body: right_foot_link
    # The collision box under the foot: size 0.1115 0.05 0.015 at (0.01, 0, -0.015) in the
    # foot frame, so its bottom face is centred at (0.01, 0, -0.03).
    sole_center: [0.01, 0.0, -0.03]
    sole_half_extent: [0.1115, 0.05]
  - name: left_foot
    sensor_body: left_foot_link
    sole_center: [0.01, 0.0, -0.03]
    sole_half_extent: [0.1115, 0.05]
# Bent knees with the trunk upright (hip and ankle pitch -knee/2), arms down as in the model's
# `home` keyframe (shoulder roll 1.4, elbow yaw 0.4, mirrored on the left).
posture:
  Right_Hip_Pitch: -0.3
  Right_Knee_Pitch: 0.6
  Right_Ankle_Pitch: -0.3
  Left_Hip_Pitch: -0.3
  Left_Knee_Pitch: 0.6
  Left_Ankle_Pitch: -0.3
  Right_Shoulder_Roll: 1.4
  Left_Shoulder_Roll: -1.4
  Right_Elbow_Yaw: 0.4
  Left_Elbow_Yaw: -0.4
groups:
  legs: ["(Right|Left)_Hip_(Pitch|Roll|Yaw)", "(Right|Left)_Knee_Pitch", "(Right|Left)_Ankle_(Pitch|Roll)"]
  torso: ["Waist"]                  # waist yaw, between the trunk and the legs
  arms: ["(Right|Left)_Shoulder_(Pitch|Roll)", "(Right|Left)_Elbow_(Pitch|Yaw)"]
  head: ["AAHead_yaw", "Head_pitch"]
# Rotor inertia: the model's own (0.005 kg m^2 on every joint; light). With it, stiff PD with the
# direct estimator in the loop does not come to rest (direct feedback at 1 kHz acts like integral
# control, which such light joints do not take: docs/reproduction.md, Stability); the env settles
# the T1 with the model-only split instead (envs.humanoid_balance.standing_state), and the
# stabilised backbone stands it.
# Explicit PD at 1 ms is stable while kd * dt / I_eff is well below 1 (and kp * dt^2 / I_eff
# below ~4). I_eff = armature + the link inertia below the joint about its axis (joint-space
# mass matrix diagonal at this posture), kg m^2: legs 0.102 (ankle roll) to 0.66 (hip pitch),
# waist 0.19, arms 0.0076 (elbow pitch) to 0.078, head 0.0069 to 0.013. kd * dt / I_eff at the
# lightest joint of each group: legs 0.20, torso 0.05, arms 0.13, head 0.07.
gains:
  legs: {kp: 1000, kd: 20}
  torso: {kp: 300, kd: 10}
  arms: {kp: 50, kd: 1}
  head: {kp: 20, kd: 0.5}
knees: [Right_Knee_Pitch, Left_Knee_Pitch]
hips: [Right_Hip_Pitch, Left_Hip_Pitch]
load_bodies: [AR3, AL3]             # the forearms (the links the elbow pitch joints move)
timestep: 0.001                     # the model's 2 ms is too coarse for explicit PD; 1 ms gives the env 200 Hz
# The env's default step on the T1 (v4's timestep="robot"; the built-ins run 5 ms). Its light ankles
# are not resolved at 5 ms (sqrt(kp / M_ii) dt = 1.9; the env warns), where v3's band grows into a
# fall at 9.7 s of a zero action and v4's at 2.0 s (seed 0); at 2.5 ms v3 and v4 stand but rock on
# the sole edges (peak tilt 0.033 rad, v2 0.007); at 1 ms they stand as v2 does (0.005). Measured with
# python scripts/zero_action_steps.py --robot booster_t1 --ids v2 v3 v4 --timesteps 0.005 0.0025 robot
env_timestep: 0.001
