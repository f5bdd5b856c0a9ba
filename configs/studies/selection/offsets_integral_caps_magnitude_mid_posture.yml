# Issue 19's selection study, arm `offsets_integral_caps_magnitude_mid_posture`: offsets_integral_caps_posture (the shipped recipe) with the residual's size priced, residual_magnitude (lambda_M) 0.3: under the law a constant offset of the policy is cancelled in steady state, so no reward term pins it (the shipped policy holds 0.15 action units RMS in calm suites).
# Every arm: v4, proportional_blend, seed 0, 500k steps on the `train` scenario, scored on 30
# *validation* episodes of the same `train` mixture (reset seeds 50000 + i: neither the training
# envs' seeds 0-31 and 10000+ nor the evaluation suites' 20000+). The arms differ only in the lines
# `train_overrides`, `env_kwargs` and `baseline_env_kwargs`. Run all: bash configs/studies/selection/run.sh
# Its "backbone alone" is the plain backbone (baseline_env_kwargs: the zero action without the law),
# as every other arm's; the law alone's figures are in docs/selection/README.md.
name: select_offsets_integral_caps_magnitude_mid_posture
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0]
n_timesteps: 500000
train_scenario: train
env_kwargs: {"robot": "hrp4_class", "posture_integral": 2.5, "posture_sigma": 0.03}
train_overrides: {"zero_init_head": true, "caps_temporal": 1.0, "caps_spatial": 1.0, "caps_sigma": 0.1, "residual_magnitude": 0.3}
baseline_env_kwargs: {"posture_integral": null}
suites: [train]
episodes: 30
eval_seed: 50000
curve_suite: train
eval_freq: 100000
curve_episodes: 10
checkpoint_freq: 100000
num_cpus: 1
report: docs/selection/offsets_integral_caps_magnitude_mid_posture.md
