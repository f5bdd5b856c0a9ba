# Issue 19's study at 1M steps with the recipe the selection study's rule picks now
# (configs/studies/selection/, docs/selection/README.md: arm offsets_integral_caps_posture):
# converged.yml's recipe (CAPS at lambda_T = lambda_S = 1, sigma_S = 0.1, zero-initialised
# action head, posture_sigma 0.03 rad) with the integral posture law built into the action
# (posture_integral 2.5 /s: the action's offset on top of the law's integrated offsets). The
# same four backbones x 3 seeds, budget, suites and episodes as converged.yml, so the two
# reports compare the law against no law one to one. "The backbone alone" is the zero action
# without the law (baseline_env_kwargs), as in converged.yml. Trials run seed-major; resume a
# cut study with --resume.
#   python -m agents.study configs/studies/converged_integral.yml [--resume]
name: converged_integral
algo: ppo
env_id: propgc_env/HumanoidBalance-v4
agent_config: configs/agents/ppo.yml
backbones: [proportional_blend, proportional, direct, none]
seeds: [0, 1, 2]
n_timesteps: 1000000
train_scenario: train
env_kwargs: {robot: hrp4_class, posture_sigma: 0.03, posture_integral: 2.5}
train_overrides: {zero_init_head: true, caps_temporal: 1.0, caps_spatial: 1.0, caps_sigma: 0.1}
baseline_env_kwargs: {posture_integral: null}
suites: [default, faults, loads, hard]
episodes: 50
eval_seed: 20000
curve_suite: hard
eval_freq: 100000
curve_episodes: 20
checkpoint_freq: 100000
num_cpus: 2
report: docs/learning_converged_integral.md
