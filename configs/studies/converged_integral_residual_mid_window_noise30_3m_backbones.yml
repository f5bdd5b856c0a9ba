# Issue 19, item 4 (the backbone question at convergence, on the recipe shipped now):
# converged_integral_residual_mid_window_noise30_3m.yml's recipe (CAPS lambda_T = 1, lambda_S = 30 with the
# noise-shaped spatial draw, zero-initialised action head, posture_sigma 0.03 rad, the integral posture law
# at 2.5 /s from the first action, residual_magnitude 0.3) on the other three backbones, at the same 3M
# steps, seeds, suites, paired episodes (seeds 20000 + i) and "backbone alone" (the zero action without
# the law). Its proportional_blend trials are that study's; the four backbones' report together:
#   python -m agents.study configs/studies/converged_integral_residual_mid_window_noise30_3m_backbones.yml [--resume]
#   python -m agents.study_combine runs/studies/converged_integral_residual_mid_window_noise30_3m \
#       runs/studies/converged_integral_residual_mid_window_noise30_3m_backbones \
#       --report docs/learning_converged_integral_residual_mid_window_noise30_3m_all.md
name: converged_integral_residual_mid_window_noise30_3m_backbones
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional, direct, none]
seeds: [0, 1, 2]
n_timesteps: 3000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5, posture_integral_start: action,
             posture_integral_start_s: 0.1}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 30.0, caps_sigma: 0.1, caps_sigma_noise: 1.0,
                  residual_magnitude: 0.3}
baseline_env_kwargs: {posture_integral: null, posture_integral_start: zero, posture_integral_start_s: 0.0}
suites: [default, faults, loads, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 250000
curve_episodes: 20
checkpoint_freq: 250000
num_cpus: 2
report: docs/learning_converged_integral_residual_mid_window_noise30_3m_backbones.md
