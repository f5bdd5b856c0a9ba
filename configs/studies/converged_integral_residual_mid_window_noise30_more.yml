# Issue 19: converged_integral_residual_mid_window_noise30.yml at three more seeds (3-5), the same recipe and budget.
# Why: the ship rule ranks single trials, and the two prices' seeds 0-2 disagree with it (lambda_S = 10's
# seed 0 has the lowest validation ratio, x0.485; lambda_S = 30 is the steadier arm on faults,
# x0.87-1.06 against x1.04-1.97). Three more seeds per price say how much of that is seed noise.
# Nothing is shipped from these trials: they were started after seeds 0-2's suite scores were seen.
#   python -m agents.study configs/studies/converged_integral_residual_mid_window_noise30_more.yml [--resume]
name: converged_integral_residual_mid_window_noise30_more
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [3, 4, 5]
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
num_cpus: 1
report: docs/learning_converged_integral_residual_mid_window_noise30_more.md
