# Everything at once: loads up to 10 kg at the elbows or hands (both or one side), repeated
# pushes on the torso, every sensor fault kind with ranges (each drawn independently),
# 10 % link-mass error and observation noise. Uses every field of the format.
name: hard
description: all disturbances, every sensor fault kind, 10 % mass error, observation noise
loads:
  probability: 0.8
  attach: [elbows, hands, right_elbow, left_elbow, right_hand, left_hand]
  mass_range: [0.0, 10.0]
  levels: []
  staircase: false
  n_steps: [1, 4]
  t_range: [0.5, 9.5]
pushes:
  probability: 0.7
  body: torso
  n: [1, 3]
  force_range: [20.0, 80.0]
  duration_range: [0.05, 0.25]
  t_range: [1.0, 9.0]
  azimuth_range: [0.0, 6.283185307179586]   # rad, every direction (the default)
fault_selection: independent
faults:
  - kind: uniform_noise
    probability: 0.5
    sensors: all
    params: {force_pp: [0.0, 20.0], torque_pp: [0.0, 3.0]}
  - kind: gaussian_noise
    probability: 0.5
    sensors: each
    params: {force_std: [0.0, 5.0], torque_std: [0.0, 0.5]}
  - kind: rotation             # up to 5 deg about each axis
    probability: 0.3
    sensors: each
    params: {roll: [-0.0873, 0.0873], pitch: [-0.0873, 0.0873], yaw: [-0.0873, 0.0873]}
  - kind: scale
    probability: 0.3
    sensors: each
    params: {factor: [0.8, 1.2]}
  - kind: bias
    probability: 0.3
    sensors: each
    params: {force: [-10.0, 10.0], torque: [[-1.0, 1.0], [-1.0, 1.0], [-0.5, 0.5]]}
  - kind: dropout
    probability: 0.2
    sensors: each
    params: {probability: [0.0, 0.1], value: [zero, nan]}
  - kind: latency              # in backbone samples (5 ms at 200 Hz)
    probability: 0.2
    sensors: all
    params: {samples: [0, 4]}
  - kind: saturation
    probability: 0.2
    sensors: each
    params: {force_limit: [400.0, 1000.0], torque_limit: [40.0, 100.0]}
link_mass: {probability: 1.0, relative: 0.1}
obs_noise: {joint_pos: 0.003, joint_vel: 0.05, gyro: 0.03, accelerometer: 0.2, gravity: 0.01}
