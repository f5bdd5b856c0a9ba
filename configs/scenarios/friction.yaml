# Joint-friction errors only: each controlled joint's dry friction (MuJoCo frictionloss) is
# 0.5 N·m x U(0.5, 2), drawn per joint and per episode (MuJoCo Playground's friction-loss range
# on a base level, since the shipped robots' nominal friction is 0); the controller does not
# know it. No loads, no pushes, no sensor faults, exact masses, no observation noise.
name: friction
description: joint friction loss 0.5 N·m x U(0.5, 2) per joint (unknown to the controller), nothing else
link_mass: {probability: 0.0, relative: 0.0}
joint_friction: {probability: 1.0, base: 0.5, scale_range: [0.5, 2.0]}
