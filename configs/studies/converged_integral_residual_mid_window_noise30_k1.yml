# Issue 19: converged_integral_residual_mid_window_noise30.yml with the built-in posture law at
# posture_integral 1.0 /s instead of 2.5 (a 1 s time constant instead of 0.4 s), 3 seeds x 1M steps.
# Why (validation episodes only, seeds 50000 + i, 50 per suite; the law alone is the zero action in
# the run's env: `python scripts/law_edges.py models/ppo_hrp4_class_v4_proportional_blend_integral_spatial_noise
# --suite S --episodes 50 --seed 50000 --law-gain 0.5 1 5`): under
# `faults` the law's posture error rises with its gain, x0.82 / 0.87 / 1.00 / 1.80 of the backbone
# alone's at K = 0.5 / 1 / 2.5 / 5, so at 2.5 it takes out nothing there (the error is not a steady
# offset); at K = 1 it keeps most of the loads gain (x0.46 against 2.5's x0.33) and falls less on
# `hard` (36 % against 42 %, the backbone alone 42 %).
#   python -m agents.study configs/studies/converged_integral_residual_mid_window_noise30_k1.yml [--resume]
name: converged_integral_residual_mid_window_noise30_k1
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 1.0, posture_integral_start: action,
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
num_cpus: 1
report: docs/learning_converged_integral_residual_mid_window_noise30_k1.md
