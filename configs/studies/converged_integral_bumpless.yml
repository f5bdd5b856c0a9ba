# Issue 19: converged_integral.yml's recipe on the default backbone (CAPS at lambda_T = lambda_S = 1,
# sigma_S = 0.1, zero-initialised action head, posture_sigma 0.03 rad, the integral posture law at
# 2.5 /s) with the law's offsets started bumpless (posture_integral_start: action: they start at minus
# the first action's offset, so that a constant offset of the policy's never reaches the joints), at
# the same 1M steps, seeds, suites, paired episodes (seeds 20000 + i) and "backbone alone" (the zero
# action without the law). Why: under the law a policy's constant offset is cancelled in steady state,
# so nothing prices it, and the law's start-up transient (the offset decaying at 2.5 /s after each
# reset) was most of the calm suites' posture error (docs/selection/validation/). Pricing the offset
# (residual_magnitude, converged_integral_residual*.yml) also shrank the push and load response; this
# removes the transient instead and leaves the policy's size free.
#   python -m agents.study configs/studies/converged_integral_bumpless.yml [--resume]
name: converged_integral_bumpless
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5, posture_integral_start: action}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 1.0, caps_sigma: 0.1}
baseline_env_kwargs: {posture_integral: null, posture_integral_start: zero}
suites: [default, faults, loads, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 250000
curve_episodes: 20
checkpoint_freq: 250000
num_cpus: 2
report: docs/learning_converged_integral_bumpless.md
