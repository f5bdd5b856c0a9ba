algo: ppo
env_id: propgc_env/HumanoidBalance-v4
config: /work/main/configs/agents/ppo.yml
seed: 0
n_timesteps: 1000000
env_kwargs:
- backbone=proportional_blend
- scenario=train
- robot="hrp4_class"
- posture_sigma=0.03
overrides:
- zero_init_head=true
- caps_temporal=1.0
- caps_spatial=1.0
- caps_sigma=0.1
out: /work/main/runs/studies/converged/runs/proportional_blend_s0
checkpoint_freq: 100000
vec: dummy
eval_freq: 100000
n_eval_episodes: 20
eval_env_kwargs:
- scenario=hard
final_eval_episodes: 0
progress_bar: false
tensorboard: true
torch_threads: 1
device: cpu
verbose: 0
