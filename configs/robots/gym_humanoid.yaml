# Gymnasium's own humanoid.xml (MuJoCo's classic humanoid), loaded from the installed package.
# It has no F/T sensors: the loader adds a site and force/torque sensors at each foot body's
# origin (the foot is welded to the shin, so the sensor sits between shin and foot).
# Point-like spherical feet: it cannot stand still unaided; it serves as a second, very
# different kinematic tree for the loader and the compensation oracle.
name: gym_humanoid
mjcf: pkg:gymnasium/envs/mujoco/assets/humanoid.xml
base_body: torso
contacts:
  - name: right_foot
    sensor_body: right_foot
    sole_center: [0.0, 0.0, 0.025]      # lowest point of the r = 0.075 m foot sphere
    sole_half_extent: [0.03, 0.03]
  - name: left_foot
    sensor_body: left_foot
    sole_center: [0.0, 0.0, 0.025]
    sole_half_extent: [0.03, 0.03]
posture:                                 # rad; the knee bends negative on this model
  right_hip_y: -0.3
  right_knee: -0.6
  left_hip_y: -0.3
  left_knee: -0.6
groups:
  torso: ["abdomen_[xyz]"]
  legs: ["(right|left)_hip_[xyz]", "(right|left)_knee"]
  arms: ["(right|left)_shoulder[12]", "(right|left)_elbow"]
gains:
  torso: {kp: 100, kd: 5}
  legs: {kp: 200, kd: 5}
  arms: {kp: 30, kd: 1}
knees: [right_knee, left_knee]
hips: [right_hip_y, left_hip_y]
load_bodies: [right_lower_arm, left_lower_arm]
