# SAC hyperparameters, rl-baselines3-zoo style: one entry per Gymnasium env id.
# Run-level fields (agents.config.TrainConfig): n_envs, n_timesteps, policy, normalize, zero_init_head,
# policy_kwargs, env_kwargs; every other field is a stable_baselines3.SAC argument
# (agents.config.SACHyperparams). Unknown fields are an error.
#   python -m agents.train --algo sac --env-id propgc_env/HumanoidBalance-v4

propgc_env/HumanoidBalance-v2: &humanoid   # the stabilised backbone on the 5 ms step (v2's defaults)
  n_envs: 1
  n_timesteps: 200000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}   # replay buffer holds normalised obs; keep rewards raw
  policy_kwargs: "dict(net_arch=[256, 256], log_std_init=-2.0)"   # the zoo's string form
  env_kwargs: {robot: hrp4_class, backbone: proportional_blend, scenario: default}
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto

# v4 (the default env): v3 with the band held while a sole is tilted (issue 16); the same hyperparameters.
propgc_env/HumanoidBalance-v4:
  <<: *humanoid

# v3: v2 with the blend's direct band (issue 16).
propgc_env/HumanoidBalance-v3:
  <<: *humanoid

# v1: v2's controller on the 1 ms Euler step.
propgc_env/HumanoidBalance-v1:
  <<: *humanoid

# v0 (the paper's proportional backbone, damped gains): what the shipped policy was trained on.
propgc_env/HumanoidBalance-v0:
  <<: *humanoid
  env_kwargs: {robot: hrp4_class, backbone: proportional, scenario: default}

# Tiny entry for tests/test_agents.py.
Pendulum-v1:
  n_envs: 1
  n_timesteps: 300
  policy: MlpPolicy
  normalize: false
  policy_kwargs: {net_arch: [32, 32]}
  env_kwargs: {}
  learning_rate: 1.0e-3
  buffer_size: 10000
  learning_starts: 100
  batch_size: 64
  gamma: 0.9
