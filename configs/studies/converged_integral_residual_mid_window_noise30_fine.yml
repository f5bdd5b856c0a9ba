# Issue 19: converged_integral_residual_mid_window_noise30.yml with the posture term 3 x narrower (posture_sigma 0.01 rad).
# Why: faults' posture error lies at 1-5 mrad (the rocking episodes 3.5-6.5 mrad after 2 s, the calm ones 0.5-2.5),
# where posture_sigma 0.03 prices it at under 2 % of the term (exp(-(0.004/0.03)^2) = 0.98): about 2 of an
# episode's return, below the suites' return noise. At 0.01 a 4 mrad error costs 15 % of the term and the loads'
# 13 mrad under the backbone alone still has a gradient (exp(-1.7) = 0.18). Started after every earlier arm's
# suite scores were seen.
#   python -m agents.study configs/studies/converged_integral_residual_mid_window_noise30_fine.yml [--resume]
name: converged_integral_residual_mid_window_noise30_fine
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.01, posture_integral: 2.5, posture_integral_start: action,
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
report: docs/learning_converged_integral_residual_mid_window_noise30_fine.md
