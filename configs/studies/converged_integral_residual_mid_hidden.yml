# Issue 19: the shipped recipe (converged_integral_residual_mid.yml: CAPS, zero-initialised head,
# posture_sigma 0.03 rad, the integral posture law at 2.5 /s, lambda_M = 0.3) with the law's start-up
# transient taken out by construction, at the same 1M steps, seeds, suites, paired episodes (seeds
# 20000 + i) and "backbone alone". Why (probes on the shipped policy, faults, seeds 20000 + i): its
# calm suites' posture error beyond the law alone's is all in each episode's first 2 s (2.8 against
# 0.7 mrad; after 2 s both 0.5). Two couplings make it: (1) the observed law state (`set_point`):
# as the law integrates, the policy answers it and its constant offset grows from 0.043 to 0.07
# action units RMS over 2 s (with `set_point` held at zero it stays at 0.046); (2) the reset's
# observation (`prev_action` = 0): the action jumps by 0.035 at the second step, so absorbing the
# first action alone (`posture_integral_start: action`, converged_integral_bumpless.yml) misses it.
# Here the law's offsets are not observed (observe_set_point: false) and take up each change of the
# action in the first 0.1 s (posture_integral_start_s; 5 steps). On the shipped policy with its
# `set_point` entries held at zero, this start took faults' posture from 1.61 to 0.92 mrad
# (20 episodes; the backbone alone 1.31).
#   python -m agents.study configs/studies/converged_integral_residual_mid_hidden.yml [--resume]
name: converged_integral_residual_mid_hidden
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5, observe_set_point: false,
             posture_integral_start: action, posture_integral_start_s: 0.1}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 1.0, caps_sigma: 0.1, residual_magnitude: 0.3}
baseline_env_kwargs: {posture_integral: null, posture_integral_start: zero, posture_integral_start_s: 0.0}
suites: [default, faults, loads, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 250000
curve_episodes: 20
checkpoint_freq: 250000
num_cpus: 2
report: docs/learning_converged_integral_residual_mid_hidden.md
