# Issue 19: converged_integral_residual_mid_window_noise10.yml with the spatial weight lambda_S 30.
# Why: at lambda_S = 10 the motion above 5 Hz halved against lambda_S = 1 (RMS on `hard` 0.0100-0.0103
# against 0.0183-0.0192; share 21-39 %, target < 20 %) with no cost in falls on the validation
# episodes (47 % against 50-53 %); this arm asks where along that price the task starts to pay.
#   python -m agents.study configs/studies/converged_integral_residual_mid_window_noise30.yml [--resume]
name: converged_integral_residual_mid_window_noise30
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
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
report: docs/learning_converged_integral_residual_mid_window_noise30.md
