# Link-mass errors only: every simulated body's mass (and inertia) x U(0.9, 1.1), drawn per body
# and per episode (MuJoCo Playground's mass randomisation); the controller keeps the nominal
# masses. No loads, no pushes, no sensor faults, nominal friction, no observation noise.
name: masses
description: link masses x U(0.9, 1.1) per body (the controller keeps the nominal ones), nothing else
link_mass: {probability: 1.0, relative: 0.1}
