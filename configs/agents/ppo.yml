# PPO hyperparameters, rl-baselines3-zoo style: one entry per Gymnasium env id.
# Run-level fields (agents.config.TrainConfig): n_envs, n_timesteps, policy, normalize, zero_init_head,
# caps_temporal, caps_spatial, caps_sigma, residual_magnitude, policy_kwargs, env_kwargs; every other field is a
# stable_baselines3.PPO argument (agents.config.PPOHyperparams). Unknown fields are an error.
# Written to the zoo's conventions too, so that rl-baselines3-zoo reads this file as it is
# (python -m rl_zoo3.train --algo ppo --env propgc_env/HumanoidBalance-v4 --gym-packages propgc_env
# -conf configs/agents/ppo.yml): floats with a dot (3.0e-4; YAML 1.1 reads 3e-4 as a string),
# policy_kwargs as the zoo's Python string, no field the zoo does not know (zero_init_head, caps_* and residual_magnitude
# go through agents.train --overrides).
#   python -m agents.train --algo ppo --env-id propgc_env/HumanoidBalance-v4

propgc_env/HumanoidBalance-v2: &humanoid   # the stabilised backbone on the 5 ms step (v2's defaults)
  n_envs: 2                      # 2-core CPU machine: SubprocVecEnv with one env per core
  n_timesteps: 400000           # v2: ~6 min at ~1100 steps/s with 2 envs on 2 CPU cores (bench_env --ppo-envs 2)
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}
  # the zoo's string form (agents.config.zoo_policy_kwargs reads it without evaluating it);
  # log_std_init -1.5: std 0.22 x action_scale 0.15 rad, explore without knocking the backbone over
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh, log_std_init=-1.5)"
  env_kwargs: {robot: hrp4_class, backbone: proportional_blend, scenario: default}
  n_steps: 1024                  # per env: 2048 transitions per rollout
  batch_size: 256
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  target_kl: 0.02                # stop an update's epochs once approx_kl > 1.5 x 0.02 (issue 11: 0.07-0.4 without)
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5

# v4 (the default env): v3 with the band held while a sole is tilted (issue 16); v2's hyperparameters
# with the same 2048-transition rollout spread over 32 worlds of the batched env (agents.vec; issue 18:
# on v2's study setting, 400k steps, seed 0: 3570 steps/s against 1195 with 2 subprocesses, and 24 % of
# `hard`'s 50 episodes fell against 34 % for that run and the study's 27 % +- 3 %; README "The batched env").
propgc_env/HumanoidBalance-v4:
  <<: *humanoid
  n_envs: 32                     # batched (agents.train --vec auto picks it past 2 envs)
  n_steps: 64                    # per env: 2048 transitions per rollout, as v2's
  # CAPS smoothness of the policy mean (issue 19, agents/caps.py; off while the weights are 0, the
  # default). Uncomment to train with it; starting points for a selection study, not tuned values:
  # caps_temporal: 0.1           # lambda_T x mean ||mu(s_t) - mu(s_t+1)||^2, summed over the action dims
  # caps_spatial: 0.1            # lambda_S x mean ||mu(s) - mu(s + N(0, caps_sigma^2))||^2
  # caps_sigma: 0.05             # sigma_S in VecNormalize's units: 0.05 of each observation's running std
  # residual_magnitude: 0.1     # lambda_M x mean ||mu(s)||^2: the residual's size (an offset the
  #                              # integral posture law cancels is otherwise unpriced)
  # caps_norm: squared          # the terms' form: squared ||x||^2, or norm ||x|| (the CAPS paper's;
  #                              # its weights per action unit, not per squared unit)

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

# Tiny entry for tests/test_agents.py: a few hundred steps, seconds on a CPU.
Pendulum-v1:
  n_envs: 2
  n_timesteps: 256
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [32, 32]}
  env_kwargs: {}
  n_steps: 64
  batch_size: 64
  n_epochs: 2
  learning_rate: 1.0e-3
  gamma: 0.9
