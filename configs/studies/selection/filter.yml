# Issue 19's selection study, arm `filter`: zero + the env's first-order action filter at 4 Hz (its state observed).
# Trained before the filter was made exactly -3 dB at its cutoff (filters.low_pass_alpha): with the
# backward-Euler alpha of then (0.335) its -3 dB point was 3.3 Hz.
# Every arm: v4, proportional_blend, seed 0, 500k steps on the `train` scenario, scored on 30
# *validation* episodes of the same `train` mixture (reset seeds 50000 + i: neither the training
# envs' seeds 0-31 and 10000+ nor the evaluation suites' 20000+). The arms differ only in the lines
# `train_overrides` and `env_kwargs`. Run all: bash configs/studies/selection/run.sh
name: select_filter
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0]
n_timesteps: 500000
train_scenario: train
env_kwargs: {"robot": "hrp4_class", "action_filter_hz": 4.0}
train_overrides: {"zero_init_head": true}
suites: [train]
episodes: 30
eval_seed: 50000
curve_suite: train
eval_freq: 100000
curve_episodes: 10
checkpoint_freq: 100000
num_cpus: 1
report: docs/selection/filter.md
