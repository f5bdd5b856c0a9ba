# Issue 19: the shipped recipe (converged_integral_residual_mid_window.yml: CAPS, zero-initialised head,
# posture_sigma 0.03 rad, the integral posture law at 2.5 /s, lambda_M = 0.3, the 0.1 s bumpless window)
# with the spatial term's noise shaped by the sensors' (caps_sigma_noise: 1.0: each observation entry
# perturbed by sqrt(0.1^2 + (its sensor noise / its running std)^2), agents.caps.spatial_sigma), at the
# same 1M steps, seeds, suites, paired episodes (seeds 20000 + i) and "backbone alone". Why: two thirds
# of the shipped policy's motion above 5 Hz answers the joint sensors' noise (docs/study_history.md, "What the power
# above 5 Hz is"), and under `train`'s noise (3 mrad, 0.05 rad/s) that noise is 0.24-0.39 of the joint
# entries' running std (median; up to 0.99) while the common sigma of 0.1 perturbs them by 0.1: the
# spatial term never asked the policy to ignore the noise it is fed.
#   python -m agents.study configs/studies/converged_integral_residual_mid_window_noise.yml [--resume]
name: converged_integral_residual_mid_window_noise
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5, posture_integral_start: action,
             posture_integral_start_s: 0.1}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 1.0, caps_sigma: 0.1, caps_sigma_noise: 1.0,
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
report: docs/learning_converged_integral_residual_mid_window_noise.md
