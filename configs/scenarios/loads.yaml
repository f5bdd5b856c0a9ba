# Loads only (the hard scenario's): 0-10 kg at the elbows or hands, one side or both, on a step
# schedule; no pushes, no sensor faults, exact model, no noise. Not a target for the backbone
# alone: a proportional backbone leaves loads to the impedance and the policy, by design.
name: loads
description: hard's loads alone, 0-10 kg at elbows or hands, one side or both
loads:
  probability: 1.0
  attach: [elbows, hands, right_elbow, left_elbow, right_hand, left_hand]
  mass_range: [0.0, 10.0]
  n_steps: [1, 4]
  t_range: [0.5, 9.5]
link_mass: {probability: 0.0, relative: 0.0}
