# The backbone x policy study of issue 11 (python -m agents.study configs/studies/backbones.yml):
# a PPO residual policy per backbone x seed, all trained for the same budget on the `train`
# scenario (a distribution covering every suite), then each policy and each backbone alone scored
# on every suite with 50 paired episodes. Format: agents.study.StudyConfig.
# Budget: 400k env steps per cell, the shipped v0 policy's (401k). Measured on HumanoidBalance-v2
# (5 ms physics) on a 2-core machine, 2 trials at a time: 6-9 min of training per trial at
# 715-1134 steps/s plus the scoring (8 suites x 50 episodes x 2 arms): 95 min for the 15 trials.
name: backbones
algo: ppo
env_id: propgc_env/HumanoidBalance-v2
agent_config: configs/agents/ppo.yml        # its v1 entry (PPO with target_kl)
backbones: [proportional_blend, proportional, direct, model_only, none]
seeds: [0, 1, 2]
n_timesteps: 400000
train_scenario: train
env_kwargs: {robot: hrp4_class}
suites: [default, paper, pushes, faults, loads, masses, friction, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 50000
curve_episodes: 10
checkpoint_freq: 50000
num_cpus: 2
report: docs/learning.md
