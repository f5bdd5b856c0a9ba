# Issue 19's study at a larger budget, with the recipe the selection study picked
# (configs/studies/selection/, docs/selection/README.md: arm caps_high_posture: CAPS at
# lambda_T = lambda_S = 1, sigma_S = 0.1, zero-initialised action head, and the posture term at
# the loads' scale, posture_sigma 0.03 rad; its returns are of that reward). Four backbones x 3 seeds on v4, 1M env steps per
# cell (2.5 x the 400k of backbones.yml), scored on the issue's four suites, 50 paired episodes
# each (seeds 20000 + i), learning curves on `hard` (20 episodes every 100k steps).
# Measured on this 2-core machine: about 1000 steps/s per trial with CAPS, two trials at a time,
# about 100 minutes for the 12 cells. Trials run seed-major; resume a cut study with --resume.
#   python -m agents.study configs/studies/converged.yml [--resume]
name: converged
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend, proportional, direct, none]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 1.0, caps_sigma: 0.1}
suites: [default, faults, loads, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 100000
curve_episodes: 20
checkpoint_freq: 100000
num_cpus: 2
report: docs/learning_converged.md
