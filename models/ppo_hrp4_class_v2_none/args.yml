algo: ppo
env_id: propgc_env/HumanoidBalance-v2
config: /work/main/configs/agents/ppo.yml
seed: 0
n_timesteps: 400000
env_kwargs:
- backbone=none
- scenario=train
- robot="hrp4_class"
out: /work/main/runs/studies/backbones/runs/none_s0
checkpoint_freq: 50000
vec: dummy
eval_freq: 50000
n_eval_episodes: 10
eval_env_kwargs:
- scenario=hard
final_eval_episodes: 0
progress_bar: false
tensorboard: true
torch_threads: 1
device: cpu
verbose: 0
