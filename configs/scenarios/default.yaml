# Mild randomisation: the training default. The backbone alone (zero action, proportional)
# stands through every episode of it (tests/test_envs.py checks this).
# Units SI; [lo, hi] is drawn uniformly per episode (format: propgc_env/envs/scenario.py).
name: default
description: mild loads at the elbows, light pushes, small sensor noise and bias, 3 % mass error
loads:
  probability: 0.5
  attach: [elbows]
  mass_range: [0.0, 4.0]      # kg, total over both elbows
  n_steps: [1, 2]
  t_range: [1.0, 8.0]         # s
pushes:
  probability: 0.3
  body: torso
  n: [1, 1]
  force_range: [10.0, 30.0]   # N, horizontal, random azimuth
  duration_range: [0.05, 0.15]
  t_range: [2.0, 8.0]
faults:
  - kind: gaussian_noise
    probability: 1.0
    sensors: all
    params: {force_std: [0.0, 2.0], torque_std: [0.0, 0.2]}
  - kind: bias
    probability: 0.3
    sensors: each
    params: {force: [-2.0, 2.0], torque: [-0.2, 0.2]}
link_mass: {probability: 1.0, relative: 0.03}
obs_noise: {joint_pos: 0.001, joint_vel: 0.02, gyro: 0.01, accelerometer: 0.05, gravity: 0.005}
