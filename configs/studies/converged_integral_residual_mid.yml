# Issue 19: converged_integral.yml's recipe on the default backbone (CAPS at lambda_T = lambda_S = 1,
# sigma_S = 0.1, zero-initialised action head, posture_sigma 0.03 rad, the integral posture law at
# 2.5 /s) with the residual's size priced (residual_magnitude, lambda_M = 0.3: agents/caps.py), at the
# same 1M steps, seeds, suites, paired episodes (seeds 20000 + i) and "backbone alone" (the zero
# action without the law). Why: under the law a constant offset of the policy is cancelled in steady
# state, so no reward term pins it; the shipped policy holds 0.15-0.17 action units RMS in calm suites
# and pays for it in posture error after every reset (the selection arm
# offsets_integral_caps_magnitude_mid_posture screened it on validation episodes; converged_integral_residual.yml is lambda_M = 1).
#   python -m agents.study configs/studies/converged_integral_residual_mid.yml [--resume]
name: converged_integral_residual_mid
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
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
report: docs/learning_converged_integral_residual_mid.md
