# Issue 11's calm-suite cost: on every suite where the backbone alone never falls, the study's
# policies score below it. agents.chatter shows where it goes (default, 3 episodes, the shipped
# seed-0 policies): their mean action held constant scores like the zero action (1217-1247 of
# 1245-1249); the policy itself chatters (mean |a_t - a_{t-1}| 0.15-0.25 per 20 ms step, 76 % of
# the blend policy's action power above 12.5 Hz) and loses 100-240 through the feet and COM
# terms. The action_rate term that should price that motion sums to about -1 per episode at its
# default weight 0.1. One change against backbones.yml: action_rate_weight 10 (100x), at which
# the measured chatter (mean ((a_t - a_{t-1}) / 2)^2 = 0.02) would cost about -100 per episode,
# the order of what it costs now through the other terms. One value, not tuned on any suite.
#   python -m agents.study configs/studies/smooth.yml
# Its returns are of another reward than backbones.yml's: compare falls and posture RMS, not returns.
name: smooth
algo: ppo
env_id: propgc_env/HumanoidBalance-v2
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 400000
train_scenario: train
env_kwargs: {robot: hrp4_class, action_rate_weight: 10.0}
suites: [default, paper, pushes, faults, loads, masses, friction, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 50000
curve_episodes: 10
checkpoint_freq: 50000
num_cpus: 2
report: docs/learning_smooth.md
