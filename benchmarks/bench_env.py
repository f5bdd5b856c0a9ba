"""Env throughput: ``propgc_env/HumanoidBalance-v4`` (or ``--env-id``) against the raw physics inside it and
against Gymnasium's ``Humanoid-v5``, in simulated seconds per wall second and in PPO steps/s.

1. Overhead. One env step (at v2's defaults: 4 physics steps of 5 ms, 4 backbone updates at
   200 Hz) is timed against the raw physics of the same robot in the same state: before each
   env step its state (with its motor command and applied forces) is copied into a second
   ``MjData`` (untimed), and after it that copy is stepped ``frame_skip`` times by
   ``mujoco.mj_step`` with the env step's last motor command and applied forces held,
   interleaved step by step in the same run; the ratio is the env's overhead factor (issue 18's
   target: <= 1.25). The env's physics runs inside its compiled step
   (``propgc_env.envs.step_kernel``), whose command changes at every backbone tick, so the two
   trajectories differ by that change within one step (the same contacts in practice; the mean
   of the largest ``qpos`` gap is printed).
2. Simulated seconds per wall second: env dt (0.02 s) / wall time per env step, zero and random
   action, beside ``Humanoid-v5``'s (dt 0.015 s, random action) from the same repeats; their
   ratio per repeat is printed.
3. PPO: SB3 PPO learning ``--ppo-steps`` env steps with each of ``--ppo-envs`` env counts (1:
   DummyVecEnv; more: SubprocVecEnv, one process per env; VecNormalize, the hyperparameters of
   ``configs/agents/ppo.yml`` for ``--env-id``, used for both envs), ``torch.set_num_threads(1)``;
   steps/s of the whole ``learn`` call. ``--ppo-in-process 16 32``: the same with N envs in one
   process (DummyVecEnv, one batched policy call per step, no pipes), ``n_steps = rollout / N``,
   against the config's two subprocesses with the same rollout, interleaved; ``--ppo-batched 16
   32``: the same with the batched env's SB3 adapter (``agents.vec``, N worlds on each of the
   ``--ppo-threads`` thread counts), in the same repeats.

With ``--candidate '{"timestep": 0.001, "integrator": "euler"}'`` (v1's step) a second
configuration of the env (these keywords on top of the others) is measured in the same run,
interleaved with the first, and the ratios candidate / env are printed.

    python benchmarks/bench_env.py [--env-id ID] [--steps 2000] [--robot hrp4_class]
        [--backbone proportional_blend] [--scenario default] [--repeats 3] [--ppo-steps 4096]
        [--ppo-repeats 2] [--ppo-envs 1 2] [--ppo-in-process 16 32] [--ppo-batched 16 32]
        [--ppo-threads 1 2] [--ppo-rollout 2048]
        [--env-kwargs JSON] [--candidate JSON]

The repeat with the fastest env step is reported (the machine may be shared); the ratio of
every repeat is printed too.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np

import propgc_env  # noqa: F401  (registers the env)
from propgc_env.cli import positive_int
from propgc_env.envs import HUMANOID_BALANCE_ID


def time_interleaved(env: gym.Env, steps: int, rng: np.random.Generator, zero: bool) -> tuple[float, float, float]:
    """Seconds per env step and per the raw physics of the same state, interleaved step by step
    so machine load hits both alike (module docstring, 1.), and the mean over steps of the
    largest ``qpos`` gap between the env's step and the raw one."""
    u = env.unwrapped
    m = u.model
    d_raw = mujoco.MjData(m)
    env.reset(seed=0)
    shape = env.action_space.shape
    t_env = t_raw = gap = 0.0
    for _ in range(steps):
        a = np.zeros(shape, np.float32) if zero else rng.uniform(-1, 1, shape).astype(np.float32)
        mujoco.mj_copyData(d_raw, m, u.data)
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        t_env += time.perf_counter() - t0
        d_raw.ctrl[:] = u.data.ctrl                     # the step's last command (its new action's)
        d_raw.xfrc_applied[:] = u.data.xfrc_applied
        t1 = time.perf_counter()
        mujoco.mj_step(m, d_raw, u.frame_skip)
        t_raw += time.perf_counter() - t1
        gap += float(np.abs(d_raw.qpos - u.data.qpos).max())
        if term or trunc:
            env.reset()
    return t_env / steps, t_raw / steps, gap / steps


def time_reference(env: gym.Env, steps: int, rng: np.random.Generator) -> float:
    """Seconds per step of a reference env under random actions (resets untimed); its action
    space is seeded from ``rng``, so the actions are reproducible."""
    env.reset(seed=0)
    env.action_space.seed(int(rng.integers(2**32)))
    total = 0.0
    for _ in range(steps):
        a = env.action_space.sample()
        t = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        total += time.perf_counter() - t
        if term or trunc:
            env.reset()
    return total / steps


HUMANOID_V5_DT = 0.015
"""Humanoid-v5's env step: frame_skip 5 x 3 ms, s."""


def time_ppo(make, steps: int, env_id: str, n_envs: int = 1, seed: int = 0, in_process: bool = False,
             rollout: int | None = None, batched: dict | None = None, threads: int | None = None) -> float:
    """Steps/s of SB3 PPO learning ``steps`` env steps on ``n_envs`` envs made by ``make``
    (1 or ``in_process``: DummyVecEnv, else SubprocVecEnv, one process per env; with
    ``batched``, the env kwargs: the batched env's adapter on ``threads`` threads instead;
    VecNormalize; the ``env_id`` hyperparameters of configs/agents/ppo.yml, with ``n_steps =
    rollout / n_envs`` when ``rollout`` is given, so that the rollout size stays the same)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    from agents.config import config_path, load_train_config

    torch.set_num_threads(1)
    cfg = load_train_config(config_path("ppo"), env_id)
    n = cfg.normalize
    if batched is not None:
        from agents.vec import BatchedVecEnv

        vec = BatchedVecEnv(env_id, n_envs, batched, num_threads=threads)
    else:
        vec = (DummyVecEnv([make] * n_envs) if n_envs == 1 or in_process
               else SubprocVecEnv([make] * n_envs, start_method="fork"))
    venv = VecNormalize(vec, norm_obs=n.norm_obs, norm_reward=n.norm_reward, clip_obs=n.clip_obs,
                        clip_reward=n.clip_reward, gamma=cfg.hyperparams.gamma)
    kwargs = cfg.algo_kwargs()
    if rollout is not None:
        kwargs["n_steps"] = rollout // n_envs
    model = PPO(cfg.policy, venv, seed=seed, device="cpu", verbose=0, **kwargs)
    t = time.perf_counter()
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - t
    venv.close()
    return model.num_timesteps / wall


def ppo_by_env_count(args: argparse.Namespace, configs: dict[str, dict]) -> None:
    """Print PPO's steps/s (step 3) with each of ``--ppo-envs`` env counts: every config and ``Humanoid-v5``."""
    makers = {k: (lambda kw=kw: gym.make(args.env_id, **kw)) for k, kw in configs.items()}
    makers["Humanoid-v5"] = lambda: gym.make("Humanoid-v5")
    for n_envs in args.ppo_envs:
        ppo = {k: [] for k in makers}
        for _ in range(args.ppo_repeats):      # interleaved, like the steps above
            for k, make in makers.items():
                ppo[k].append(time_ppo(make, args.ppo_steps, args.env_id, n_envs))
        print(f"\nPPO, {n_envs} env{'s' if n_envs > 1 else ''}, {args.ppo_steps} steps, torch 1 thread "
              f"(steps/s, fastest of {args.ppo_repeats}; runs):")
        for k, runs in ppo.items():
            print(f"  {k:12s}{max(runs):8.0f}   ({', '.join(f'{x:.0f}' for x in runs)})")
        for k in configs:
            r = [a / b for a, b in zip(ppo[k], ppo["Humanoid-v5"])]
            print(f"  {k} / Humanoid-v5 (same repeat): {', '.join(f'{x:.2f}' for x in r)}")
        if "candidate" in configs:
            r = [a / b for a, b in zip(ppo["candidate"], ppo["env"])]
            print(f"  candidate / env (same repeat): {', '.join(f'{x:.2f}' for x in r)}")


def ppo_rollout_kept(args: argparse.Namespace, base_kwargs: dict, env_name: str) -> None:
    """Print PPO's steps/s (step 3) for ``--ppo-in-process`` and ``--ppo-batched`` against the config's two
    subprocesses, the rollout (``--ppo-rollout``) kept."""
    make = (lambda: gym.make(args.env_id, **base_kwargs))
    cases = {"2 subprocesses": {"n_envs": 2},
             **{f"{n} in one process": {"n_envs": n, "in_process": True} for n in args.ppo_in_process},
             **{f"{n} batched, {t} thread{'s' if t > 1 else ''}": {"n_envs": n, "batched": base_kwargs, "threads": t}
                for n in args.ppo_batched for t in args.ppo_threads}}
    ppo = {k: [] for k in cases}
    for _ in range(args.ppo_repeats):
        for k, kw in cases.items():
            ppo[k].append(time_ppo(make, args.ppo_steps, args.env_id, rollout=args.ppo_rollout, **kw))
    print(f"\nPPO on {env_name}, rollout {args.ppo_rollout} transitions kept ({args.ppo_steps} steps, "
          f"torch 1 thread; steps/s, fastest of {args.ppo_repeats}; runs; / 2 subprocesses, same repeat):")
    for k, runs in ppo.items():
        r = [a / b for a, b in zip(runs, ppo["2 subprocesses"])]
        print(f"  {k:28s}{max(runs):8.0f}   ({', '.join(f'{x:.0f}' for x in runs)})   "
              f"x {', '.join(f'{x:.2f}' for x in r)}")


def parse_args() -> argparse.Namespace:
    """The command line (module docstring), checked."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env-id", default=HUMANOID_BALANCE_ID, help="the env (default: %(default)s)")
    p.add_argument("--steps", type=positive_int, default=2000, help="env steps per timed run")
    p.add_argument("--robot", default="hrp4_class")
    p.add_argument("--backbone", default="proportional_blend")
    p.add_argument("--scenario", default="default")
    p.add_argument("--repeats", type=positive_int, default=3, help="timed runs per case; the fastest is reported")
    p.add_argument("--ppo-steps", type=int, default=4096, help="PPO env steps per run (0: no PPO measurement)")
    p.add_argument("--ppo-repeats", type=positive_int, default=2, help="PPO runs per env; the fastest is reported")
    p.add_argument("--ppo-envs", type=positive_int, nargs="*", default=[1],
                   help="PPO env counts (one process each past 1; none: skip these runs)")
    p.add_argument("--ppo-in-process", type=positive_int, nargs="*", default=[],
                   help="also PPO with these env counts in one process (DummyVecEnv), each against the config's "
                        "two-subprocess setting in the same repeat, with the rollout size kept (--ppo-rollout)")
    p.add_argument("--ppo-batched", type=positive_int, nargs="*", default=[],
                   help="also PPO with these env counts as worlds of the batched env (agents.vec), in the same "
                        "repeats as --ppo-in-process")
    p.add_argument("--ppo-threads", type=positive_int, nargs="+", default=[2],
                   help="thread counts of the batched env in --ppo-batched (each measured)")
    p.add_argument("--ppo-rollout", type=positive_int, default=2048,
                   help="transitions per PPO rollout for --ppo-in-process (default: the config's 2 x 1024)")
    p.add_argument("--env-kwargs", type=json.loads, default={}, help="JSON: further keywords of the env")
    p.add_argument("--candidate", type=json.loads, default=None,
                   help="JSON: keywords of a second configuration measured beside the first")
    args = p.parse_args()
    if args.ppo_steps < 0:
        p.error(f"--ppo-steps must be >= 0, got {args.ppo_steps}")
    kept = (*args.ppo_in_process, *args.ppo_batched)
    for n in (2, *kept):                            # the rollout is kept only if each env count divides it
        if kept and args.ppo_rollout % n:
            p.error(f"--ppo-rollout {args.ppo_rollout} must be a multiple of every env count, got {n}")
    return args


def main() -> int:
    """Print the tables."""
    args = parse_args()
    kept = (*args.ppo_in_process, *args.ppo_batched)  # the env counts of the PPO runs with the rollout kept

    base_kwargs = dict(robot=args.robot, backbone=args.backbone, scenario=args.scenario, **args.env_kwargs)
    configs = {"env": base_kwargs}
    if args.candidate is not None:
        configs["candidate"] = {**base_kwargs, **args.candidate}
    envs = {k: gym.make(args.env_id, **kw) for k, kw in configs.items()}
    env_name = args.env_id.split("/")[-1]
    rng = np.random.default_rng(0)
    for env in envs.values():
        time_interleaved(env, 200, rng, zero=True)                       # warm-up (JIT, caches)
    ref = gym.make("Humanoid-v5")
    time_reference(ref, 200, rng)
    zero = {k: [] for k in envs}
    rand = {k: [] for k in envs}
    v5 = []
    for _ in range(args.repeats):                  # interleaved: every case once per repeat
        for k, env in envs.items():
            zero[k].append(time_interleaved(env, args.steps, rng, zero=True))
        for k, env in envs.items():
            rand[k].append(time_interleaved(env, args.steps, rng, zero=False))
        v5.append(time_reference(ref, args.steps, rng))

    def best(runs):                                # the repeat with the fastest env step
        return min(runs, key=lambda r: r[0])

    ratios = lambda runs: ", ".join(f"{e / p:.2f}" for e, p, _ in runs)     # noqa: E731
    for k, env in envs.items():
        u = env.unwrapped
        (z_env, z_raw, _), (r_env, r_raw, _) = best(zero[k]), best(rand[k])
        extra = "" if k == "env" else " " + json.dumps(args.candidate)
        print(f"{k}{extra}: robot {args.robot}, backbone {args.backbone}, scenario {args.scenario}: "
              f"{u.frame_skip} physics steps ({u.model.opt.timestep * 1e3:g} ms, "
              f"{mujoco.mjtIntegrator(u.model.opt.integrator).name}) and "
              f"{u.backbone_hz // u.policy_hz} backbone updates ({u.backbone_hz} Hz) per env step")
        print(f"{'':40s}{'steps/s':>10s}{'us/step':>10s}{'sim s/s':>10s}")
        rows = [(f"{env_name}, zero action", z_env, u.dt),
                (f"  raw physics (mj_step x {u.frame_skip})", z_raw, u.dt),
                (f"{env_name}, random action", r_env, u.dt),
                (f"  raw physics (mj_step x {u.frame_skip})", r_raw, u.dt)]
        for name, sec, dt in rows:
            print(f"{name:40s}{1.0 / sec:10.0f}{sec * 1e6:10.0f}{dt / sec:10.1f}")
        print(f"ratio env step / raw physics (target <= 1.25): zero action {z_env / z_raw:.2f} "
              f"(repeats: {ratios(zero[k])}), random {r_env / r_raw:.2f} (repeats: {ratios(rand[k])})")
        print(f"overhead per env step: {(z_env - z_raw) * 1e6:.0f} us "
              f"({(z_env - z_raw) * 1e6 / (u.backbone_hz // u.policy_hz):.0f} us per backbone update)")
        per = [(u.dt / z[0]) / (HUMANOID_V5_DT / h) for z, h in zip(zero[k], v5)]
        print(f"simulated s per wall s / Humanoid-v5's (same repeat): zero action "
              f"{', '.join(f'{x:.2f}' for x in per)}; random "
              f"{', '.join(f'{(u.dt / r[0]) / (HUMANOID_V5_DT / h):.2f}' for r, h in zip(rand[k], v5))}")
        print(f"raw physics vs the env's step, largest qpos gap, mean over steps: zero action "
              f"{best(zero[k])[2]:.1e}, random {best(rand[k])[2]:.1e}")
        print()
    v5_best = min(v5)
    print(f"{'Gymnasium Humanoid-v5, random action':40s}{1.0 / v5_best:10.0f}{v5_best * 1e6:10.0f}"
          f"{HUMANOID_V5_DT / v5_best:10.1f}")
    if "candidate" in envs:
        dt_c, dt_e = envs["candidate"].unwrapped.dt, envs["env"].unwrapped.dt
        sp = [(dt_c / c[0]) / (dt_e / e[0]) for c, e in zip(zero["candidate"], zero["env"])]
        print(f"candidate / env, simulated s per wall s, zero action (same repeat): {', '.join(f'{x:.2f}' for x in sp)}")

    if args.ppo_steps:
        ppo_by_env_count(args, configs)

    if args.ppo_steps and kept:
        ppo_rollout_kept(args, base_kwargs, env_name)

    return 0


if __name__ == "__main__":
    sys.exit(main())
