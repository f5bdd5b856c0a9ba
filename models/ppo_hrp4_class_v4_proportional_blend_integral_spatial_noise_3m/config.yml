propgc_env/HumanoidBalance-v4:
  n_envs: 32
  n_timesteps: 3000000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    clip_reward: 10.0
  policy_kwargs:
    net_arch:
      pi:
      - 128
      - 128
      vf:
      - 128
      - 128
    activation_fn: tanh
    log_std_init: -1.5
  env_kwargs:
    robot: hrp4_class
    backbone: proportional_blend
    scenario: train
    posture_sigma: 0.03
    posture_integral: 2.5
    posture_integral_start: action
    posture_integral_start_s: 0.1
  zero_init_head: true
  caps_temporal: 1.0
  caps_spatial: 30.0
  caps_sigma: 0.1
  caps_sigma_noise: 1.0
  residual_magnitude: 0.3
  learning_rate: 0.0003
  n_steps: 64
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: false
  sde_sample_freq: -1
  target_kl: 0.02
  normalize_advantage: true
