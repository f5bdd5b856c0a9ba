# Issue 19, item 4 (a budget where the learning curve is flat): converged_integral_residual_mid_window_noise30.yml's
# recipe at 3M env steps instead of 1M, the same seeds (0-2), suites, paired episodes and baseline.
# Why: at 1M that arm's hard curve returns were still rising on every seed (20 episodes every 250k steps:
# 1061 -> 1142, 1096 -> 1125, 970 -> 1159), so 1M is not the budget the issue asks for; the earlier
# recipe's 3M arm (converged_integral_3m.yml) kept improving its hard falls and motion above 5 Hz after 1M.
#   python -m agents.study configs/studies/converged_integral_residual_mid_window_noise30_3m.yml [--resume]
name: converged_integral_residual_mid_window_noise30_3m
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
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
report: docs/learning_converged_integral_residual_mid_window_noise30_3m.md
