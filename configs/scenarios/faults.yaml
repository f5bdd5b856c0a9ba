# Sensor faults only: one fault entry per episode (every kind; on the right sensor, the left,
# or both), nothing else: no loads, no pushes, exact model, no observation noise.
name: faults
description: one sensor fault per episode, every kind, one or both sensors, nothing else
fault_selection: one
faults:
  - kind: uniform_noise        # the paper's noise, both sensors
    probability: 0.08
    sensors: all
    params: {force_pp: 20.0, torque_pp: 3.0}
  - kind: gaussian_noise
    probability: 0.08
    sensors: each
    params: {force_std: [0.0, 5.0], torque_std: [0.0, 0.5]}
  - kind: rotation             # up to 5 deg about each axis, one sensor
    probability: 0.08
    sensors: one
    params: {roll: [-0.0873, 0.0873], pitch: [-0.0873, 0.0873], yaw: [-0.0873, 0.0873]}
  - kind: rotation             # both sensors, independently
    probability: 0.08
    sensors: each
    params: {roll: [-0.0873, 0.0873], pitch: [-0.0873, 0.0873], yaw: [-0.0873, 0.0873]}
  - kind: scale                # one sensor x0.8-1.2
    probability: 0.08
    sensors: one
    params: {factor: [0.8, 1.2]}
  - kind: scale                # a common scale on both
    probability: 0.08
    sensors: all
    params: {factor: [0.8, 1.2]}
  - kind: bias
    probability: 0.08
    sensors: each
    params: {force: [-10.0, 10.0], torque: [-1.0, 1.0]}
  - kind: dropout              # lost samples, read as zeros or NaN
    probability: 0.08
    sensors: each
    params: {probability: [0.0, 0.1], value: [zero, nan]}
  - kind: dropout              # a dead sensor: reads zero throughout
    probability: 0.08
    sensors: one
    params: {probability: 1.0, value: zero}
  - kind: latency              # backbone samples (5 ms at 200 Hz)
    probability: 0.08
    sensors: all
    params: {samples: [1, 4]}
  - kind: saturation           # a sensor whose range is below the load it carries
    probability: 0.1
    sensors: one
    params: {force_limit: [150.0, 400.0], torque_limit: [20.0, 100.0]}
  - kind: saturation
    probability: 0.1
    sensors: all
    params: {force_limit: [250.0, 1000.0], torque_limit: [40.0, 100.0]}
link_mass: {probability: 0.0, relative: 0.0}
