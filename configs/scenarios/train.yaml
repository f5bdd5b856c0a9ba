# The training distribution of the backbone x policy study (configs/studies/backbones.yml): one
# scenario whose per-episode draws cover the support of every evaluation suite (default, paper,
# pushes, faults, loads, masses, friction, hard), each cause also drawn alone or not at all, so a
# policy meets single causes and combinations. It is a mixture by independent gates, not a
# curriculum: every episode draws loads (p 0.6), pushes (p 0.6), each sensor-fault entry
# (p 0.1 each, independently: none in ~28 % of episodes, two or more in ~34 %), link masses
# (always, x U(0.9, 1.1)) and joint friction (p 0.5). Its ranges are the suites' own (the union
# of them), not tuned on any evaluation result; evaluation episodes use other seeds.
name: train
description: every suite's causes, each gated independently; the study's training distribution
loads:                         # loads.yaml / hard.yaml (paper's staircase levels lie in the range)
  probability: 0.6
  attach: [elbows, hands, right_elbow, left_elbow, right_hand, left_hand]
  mass_range: [0.0, 10.0]
  n_steps: [1, 5]
  t_range: [0.5, 9.5]
pushes:                        # pushes.yaml (one 20-120 N push) and hard.yaml (1-3, 20-80 N)
  probability: 0.6
  body: torso
  n: [1, 3]
  force_range: [20.0, 120.0]
  duration_range: [0.05, 0.25]
  t_range: [1.0, 9.0]
fault_selection: independent
faults:                        # faults.yaml's entries (each kind, one/both sensors, a dead sensor)
  - kind: uniform_noise
    probability: 0.1
    sensors: all
    params: {force_pp: [0.0, 20.0], torque_pp: [0.0, 3.0]}
  - kind: gaussian_noise
    probability: 0.1
    sensors: each
    params: {force_std: [0.0, 5.0], torque_std: [0.0, 0.5]}
  - kind: rotation
    probability: 0.1
    sensors: one
    params: {roll: [-0.0873, 0.0873], pitch: [-0.0873, 0.0873], yaw: [-0.0873, 0.0873]}
  - kind: rotation
    probability: 0.1
    sensors: each
    params: {roll: [-0.0873, 0.0873], pitch: [-0.0873, 0.0873], yaw: [-0.0873, 0.0873]}
  - kind: scale
    probability: 0.1
    sensors: one
    params: {factor: [0.8, 1.2]}
  - kind: scale
    probability: 0.1
    sensors: all
    params: {factor: [0.8, 1.2]}
  - kind: bias
    probability: 0.1
    sensors: each
    params: {force: [-10.0, 10.0], torque: [[-1.0, 1.0], [-1.0, 1.0], [-0.5, 0.5]]}
  - kind: dropout
    probability: 0.1
    sensors: each
    params: {probability: [0.0, 0.1], value: [zero, nan]}
  - kind: dropout              # a dead sensor
    probability: 0.1
    sensors: one
    params: {probability: 1.0, value: zero}
  - kind: latency
    probability: 0.1
    sensors: all
    params: {samples: [0, 4]}
  - kind: saturation
    probability: 0.1
    sensors: one
    params: {force_limit: [150.0, 400.0], torque_limit: [20.0, 100.0]}
  - kind: saturation
    probability: 0.1
    sensors: all
    params: {force_limit: [250.0, 1000.0], torque_limit: [40.0, 100.0]}
link_mass: {probability: 1.0, relative: 0.1}        # masses.yaml, hard.yaml
joint_friction: {probability: 0.5, base: 0.5, scale_range: [0.5, 2.0]}   # friction.yaml
obs_noise: {joint_pos: 0.003, joint_vel: 0.05, gyro: 0.03, accelerometer: 0.2, gravity: 0.01}
