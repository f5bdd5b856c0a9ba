# Issue 19's item 4, the backbone question on the recipe shipped now: converged_integral_residual_mid.yml
# (CAPS lambda_T = lambda_S = 1, sigma_S = 0.1, zero-initialised action head, posture_sigma 0.03 rad,
# the integral posture law at 2.5 /s, residual_magnitude lambda_M = 0.3) on the other three
# backbones, at the same 1M steps, seeds, suites, paired episodes (seeds 20000 + i) and "backbone
# alone" (the zero action without the law). Its proportional_blend trials are that study's; the
# four backbones' report together:
#   python -m agents.study configs/studies/converged_integral_residual_mid_backbones.yml [--resume]
#   python -m agents.study_report runs/studies/converged_integral_residual_mid \
#       runs/studies/converged_integral_residual_mid_backbones --report docs/learning_converged_integral_residual_mid_all.md
name: converged_integral_residual_mid_backbones
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional, direct, none]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5}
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
report: docs/learning_converged_integral_residual_mid_backbones.md
