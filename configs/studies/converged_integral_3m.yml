# Issue 19, item 4 (a budget where the learning curve is flat): converged_integral.yml's recipe
# (CAPS at lambda_T = lambda_S = 1, sigma_S = 0.1, zero-initialised action head, posture_sigma
# 0.03 rad, the integral posture law at 2.5 /s) on the default backbone only, at 3M env steps
# (3 x converged_integral's 1M), the same seeds, suites, paired episodes (seeds 20000 + i) and
# "backbone alone" (the zero action without the law), the hard curve every 250k steps. Does the
# shipped recipe's policy still improve after 1M steps?
#   python -m agents.study configs/studies/converged_integral_3m.yml [--resume]
name: converged_integral_3m
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 3000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 1.0, caps_sigma: 0.1}
baseline_env_kwargs: {posture_integral: null}
suites: [default, faults, loads, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 250000
curve_episodes: 20
checkpoint_freq: 250000
num_cpus: 2
report: docs/learning_converged_integral_3m.md
