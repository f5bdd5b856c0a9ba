# The paper's experiments (Wong, Ayusawa, Yoshida; Sec. III, DESIGN.md section 4):
# loads hung at both elbows in rising steps from the levels of Fig. 4 (NL 0 kg, L0 the 1.3 kg
# bar, then 2.5, 5.0, 7.5, 10.0 kg, read as totals), and one Table I sensor error per episode
# (baseline with the remaining probability 0.25). No pushes, exact masses, no observation noise.
name: paper
description: Fig. 4 load staircase at the elbows + one Table I sensor error per episode
loads:
  probability: 1.0
  attach: [elbows]
  levels: [0.0, 1.3, 2.5, 5.0, 7.5, 10.0]   # kg
  staircase: true
  n_steps: [1, 5]
  t_range: [1.0, 9.0]
fault_selection: one
faults:
  - kind: uniform_noise        # 20 N peak-to-peak on forces, 3 N·m on torques, both feet
    probability: 0.25
    sensors: all
    params: {force_pp: 20.0, torque_pp: 3.0}
  - kind: rotation             # right sensor rotated 5 deg in roll, pitch and yaw
    probability: 0.25
    sensors: [0]
    params: {roll: 0.0872665, pitch: 0.0872665, yaw: 0.0872665}
  - kind: scale                # right sensor x1.2
    probability: 0.25
    sensors: [0]
    params: {factor: 1.2}
