algo: ppo
env_id: propgc_env/HumanoidBalance-v4
config: /tmp/s3m/configs/agents/ppo.yml
seed: 0
n_timesteps: 3000000
env_kwargs:
- backbone=proportional_blend
- scenario=train
- robot="hrp4_class"
- posture_sigma=0.03
- posture_integral=2.5
- posture_integral_start="action"
- posture_integral_start_s=0.1
overrides:
- zero_init_head=true
- caps_temporal=1.0
- caps_spatial=30.0
- caps_sigma=0.1
- caps_sigma_noise=1.0
- residual_magnitude=0.3
out: /tmp/s3m/runs/studies/converged_integral_residual_mid_window_noise30_3m/runs/proportional_blend_s0
checkpoint_freq: 250000
vec: batched
vec_threads: 1
eval_freq: 250000
n_eval_episodes: 20
eval_env_kwargs:
- scenario=hard
final_eval_episodes: 0
progress_bar: false
tensorboard: true
torch_threads: 1
device: cpu
verbose: 0
