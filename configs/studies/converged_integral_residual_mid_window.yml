# Issue 19: the shipped recipe (converged_integral_residual_mid.yml: CAPS, zero-initialised head,
# posture_sigma 0.03 rad, the integral posture law at 2.5 /s, lambda_M = 0.3) with a 0.1 s bumpless
# window (posture_integral_start: action, posture_integral_start_s: 0.1: the law takes up each change
# of the action in each episode's first 5 steps) and the law's state still observed, at the same 1M
# steps, seeds, suites, paired episodes (seeds 20000 + i) and "backbone alone". Why: of the two
# couplings behind the calm suites' start-up transient (docs/study_history.md, "The start-up transient, traced"),
# the window takes out the reset's (the action's jump at the second step, 0.035 action units),
# which the first-step bumpless start missed; hiding the law's state as well
# (converged_integral_residual_mid_hidden.yml) made the policy ring with the law, so this arm keeps
# it observed and asks what the window alone does.
#   python -m agents.study configs/studies/converged_integral_residual_mid_window.yml [--resume]
name: converged_integral_residual_mid_window
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5, posture_integral_start: action,
             posture_integral_start_s: 0.1}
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
report: docs/learning_converged_integral_residual_mid_window.md
