# Pushes only: one push on the torso per episode, 20-120 N for 0.1 s, random horizontal
# direction (sideways and fore-aft alike); no loads, no sensor faults, exact model, no noise.
name: pushes
description: one 20-120 N, 0.1 s push on the torso in a random horizontal direction, nothing else
pushes:
  probability: 1.0
  body: torso
  n: [1, 1]
  force_range: [20.0, 120.0]    # N
  duration_range: [0.1, 0.1]    # s
  t_range: [1.0, 6.0]           # s
link_mass: {probability: 0.0, relative: 0.0}
