# Issue 19: the shipped recipe (converged_integral_residual_mid.yml: CAPS, zero-initialised head,
# posture_sigma 0.03 rad, the integral posture law at 2.5 /s, lambda_M = 0.3) behind the env's action
# filter (action_filter_hz 4: first order, its state observed as `filtered_action`), at the same 1M
# steps, seeds, suites, paired episodes (seeds 20000 + i) and "backbone alone". Why (probes on the
# shipped policy, `default`, seeds 20000 + i): two thirds of its motion above 5 Hz is its answer to
# the observation noise on the joint angles (1 mrad) and velocities (0.02 rad/s): RMS above 5 Hz
# 0.0094 action units with the noise, 0.0032 without; the share of power above 5 Hz rose to 27-38 %
# when pricing the size shrank the slow part. A filter between the policy and the set points takes
# that motion off the joints by construction; the study asks what it costs in falls and posture
# (the selection arm `filter` tried it without CAPS and without the law).
#   python -m agents.study configs/studies/converged_integral_residual_mid_filter.yml [--resume]
name: converged_integral_residual_mid_filter
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5, action_filter_hz: 4.0}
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
report: docs/learning_converged_integral_residual_mid_filter.md
