# Issue 19: the shipped recipe (converged_integral_residual_mid.yml: CAPS, zero-initialised head,
# posture_sigma 0.03 rad, the integral posture law at 2.5 /s, the residual's size priced) with the
# four terms in the CAPS paper's unsquared form (caps_norm: norm, agents/caps.py), at the same 1M
# steps, seeds, suites, paired episodes (seeds 20000 + i) and "backbone alone". Why: squared terms
# are scale-free, so pricing the size (lambda_M) shrank the calm offset and left the step-to-step
# jitter's share of the motion as it was (27-42 % of the action power above 5 Hz, target < 20 %);
# a norm's gradient keeps its size down to small moves, so it drives a small jitter and a small
# calm offset towards zero and charges a large reactive move only in proportion. The weights give
# each term the squared recipe's gradient near the training mixture's typical size (logged:
# ||mu_t - mu_t+1|| ~ 0.16, ||mu|| ~ 0.22-0.26 action units) and more below it:
# lambda_T 0.3 (squared 1: 2 x 0.16), lambda_M 0.2 (squared 0.3: 0.16 at 0.26), lambda_S 0.1
# (squared 1 at 0.022: 0.044; raised, as the calm jitter answers sensor noise).
#   python -m agents.study configs/studies/converged_integral_residual_norm.yml [--resume]
name: converged_integral_residual_norm
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5}
train_overrides: {zero_init_head: true, caps_norm: norm, caps_temporal: 0.3, caps_spatial: 0.1, caps_sigma: 0.1, residual_magnitude: 0.2}
baseline_env_kwargs: {posture_integral: null}
suites: [default, faults, loads, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 250000
curve_episodes: 20
checkpoint_freq: 250000
num_cpus: 2
report: docs/learning_converged_integral_residual_norm.md
