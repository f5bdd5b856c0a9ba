# Tiny PPO hyperparameters for the smoke study (configs/studies/smoke.yml): one env, 256-step
# rollouts, a small network. Format: configs/agents/ppo.yml.
propgc_env/HumanoidBalance-v2:
  n_envs: 1
  n_timesteps: 2048
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  policy_kwargs: {net_arch: {pi: [32, 32], vf: [32, 32]}, activation_fn: tanh, log_std_init: -1.5}
  env_kwargs: {robot: hrp4_class, backbone: proportional_blend, scenario: default}
  n_steps: 256
  batch_size: 128
  n_epochs: 2
  learning_rate: 3e-4
  target_kl: 0.02
