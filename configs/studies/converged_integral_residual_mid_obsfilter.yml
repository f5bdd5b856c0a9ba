# Issue 19: the shipped recipe (converged_integral_residual_mid.yml: CAPS, zero-initialised head,
# posture_sigma 0.03 rad, the integral posture law at 2.5 /s, lambda_M = 0.3) with the observed joint
# angles and velocities low-passed at 5 Hz (obs_filter_hz), at the same 1M steps, seeds, suites,
# paired episodes (seeds 20000 + i) and "backbone alone". Why (probes on the shipped policy, seeds
# 20000 + i): two thirds of its motion above 5 Hz is its answer to the observation noise on the
# joint angles (1 mrad) and velocities (0.02 rad/s): RMS above 5 Hz 0.0094 action units on
# `default` with the noise, 0.0032 without; only the joint-angle noise 0.0070, only the velocity
# noise 0.0071, the other channels' 0.0032-0.0035. The same policy, untrained with it, behind the
# filter: `default` share of power above 5 Hz 27 -> 9 %, `hard` 36 -> 13 % (30 episodes, falls
# 33 -> 30 %). The filter's state is the observation itself, so the policy stays Markov in it.
#   python -m agents.study configs/studies/converged_integral_residual_mid_obsfilter.yml [--resume]
name: converged_integral_residual_mid_obsfilter
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5, obs_filter_hz: 5.0}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 1.0, caps_sigma: 0.1, residual_magnitude: 0.3}
baseline_env_kwargs: {posture_integral: null}
suites: [default, faults, loads, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 250000
curve_episodes: 20
checkpoint_freq: 250000
num_cpus: 2
report: docs/learning_converged_integral_residual_mid_obsfilter.md
