# The smoke study of tests/test_study.py: 2 trials x 2048 steps, 2 episodes on one suite.
# Minutes on a 2-core CPU; its numbers mean nothing, it checks that the machinery runs.
name: smoke
algo: ppo
env_id: propgc_env/HumanoidBalance-v2
agent_config: configs/studies/smoke_ppo.yml
backbones: [proportional_blend, none]
seeds: [0]
n_timesteps: 2048
train_scenario: train
env_kwargs: {robot: hrp4_class}
suites: [hard]
episodes: 2
eval_seed: 20000
curve_suite: hard
eval_freq: 1024
curve_episodes: 1
checkpoint_freq: 512
num_cpus: 2
