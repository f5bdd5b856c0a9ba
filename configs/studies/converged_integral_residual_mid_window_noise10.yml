# Issue 19: converged_integral_residual_mid_window_noise.yml (the spatial term's noise shaped by the
# sensors', caps_sigma_noise 1.0) with the spatial weight lambda_S 10 instead of 1. Why: at lambda_S = 1
# the policy's motion above 5 Hz on `default` is still mostly its sensors' noise passed on through its
# feedback on the joints (RMS above 5 Hz 0.0095 with the noise, 0.0031 without, seed 1; the shipped
# policy 0.0119 / 0.0032), and the term stays at about 0.004 (squared action units) against a policy
# loss of 0.01-0.03. With the perturbation at the sensors' own noise, lambda_S prices that feedback
# gain directly; this arm measures what pricing it 10 x harder costs the task.
#   python -m agents.study configs/studies/converged_integral_residual_mid_window_noise10.yml [--resume]
name: converged_integral_residual_mid_window_noise10
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5, posture_integral_start: action,
             posture_integral_start_s: 0.1}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 10.0, caps_sigma: 0.1, caps_sigma_noise: 1.0,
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
report: docs/learning_converged_integral_residual_mid_window_noise10.md
