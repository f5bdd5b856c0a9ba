# Issue 11's "try SAC too": the same study as backbones.yml (same env, training scenario, suites,
# paired evaluation seeds) with SB3's SAC (configs/agents/sac.yml: rl-baselines3-zoo's SAC
# defaults, 256x256, one gradient step per env step) on the default backbone, one seed.
#   python -m agents.study configs/studies/sac.yml
# Budget: 200k env steps, half of the PPO cells' 400k, because SAC's updates are the cost on a CPU:
# measured ~65 updates/s on one core here (about 55 min of training for 200k steps).
name: sac
algo: sac
env_id: propgc_env/HumanoidBalance-v2
agent_config: configs/agents/sac.yml
backbones: [proportional_blend]
seeds: [0]
n_timesteps: 200000
train_scenario: train
env_kwargs: {robot: hrp4_class}
suites: [default, paper, pushes, faults, loads, masses, friction, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 50000
curve_episodes: 10
checkpoint_freq: 25000
num_cpus: 1
report: docs/learning_sac.md
