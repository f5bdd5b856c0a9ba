# Issue 11's posture target (posture RMS <= 0.5 x the backbone alone's) against the reward that
# is meant to ask for it. The default posture term, exp(-e^2 / 0.2^2) with e the RMS set-point
# error of the action joints (rad), is flat where the errors are: the backbone alone's posture
# RMS on `hard` is 0.011-0.018 rad, where the term is 0.992-0.997 of its maximum, so halving the
# error gains under 0.5 % of it. Its slope in e peaks at e = sigma / sqrt(2); posture_sigma 0.03
# puts that peak at 0.021 rad. One change against backbones.yml (same env, budget, scenario,
# suites, seeds, paired evaluation), on the default backbone:
#   python -m agents.study configs/studies/posture.yml
# Its returns are of another reward than backbones.yml's: compare falls and posture RMS, not returns.
name: posture
algo: ppo
env_id: propgc_env/HumanoidBalance-v2
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend]
seeds: [0, 1, 2]
n_timesteps: 400000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03}
suites: [default, paper, pushes, faults, loads, masses, friction, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 50000
curve_episodes: 10
checkpoint_freq: 50000
num_cpus: 1
report: docs/learning_posture.md
