"""Env throughput: ``propgc_env/HumanoidBalance-v0`` steps/s against the raw physics inside it.

One env step (policy_hz = 50: 20 physics steps of 1 ms, 4 backbone updates at 200 Hz) is timed
against ``mj_step`` x 20 on the same model (the env's own, with its affine actuators) from the
same state, interleaved step by step in the same run; the ratio is the env's overhead factor
(target <= 1.3). Gymnasium's ``Humanoid-v5``
steps/s is printed beside it for scale (it steps 5 ms of physics per env step).

    python benchmarks/bench_env.py [--steps 2000] [--robot hrp4_class] [--backbone proportional]
                                   [--scenario default] [--repeats 3]

The repeat with the fastest env step is reported (the machine may be shared); the ratio of
every repeat is printed too.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import propgc_env  # noqa: F401  (registers the env)


def time_interleaved(env: gym.Env, steps: int, rng: np.random.Generator, zero: bool) -> tuple[float, float]:
    """Seconds per env step and per its raw physics (``mj_step`` x ``frame_skip`` on the same
    model from the same state), interleaved step by step so machine load hits both alike.

    Before each physics block the env's state is copied into a second ``MjData`` (untimed),
    so the raw physics sees the same contacts and the same actuators as the env step did.
    """
    u = env.unwrapped
    m, skip = u.model, u.frame_skip
    d_raw = mujoco.MjData(m)
    env.reset(seed=0)
    shape = env.action_space.shape
    t_env = t_raw = 0.0
    for _ in range(steps):
        a = np.zeros(shape, np.float32) if zero else rng.uniform(-1, 1, shape).astype(np.float32)
        mujoco.mj_copyData(d_raw, m, u.data)
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        t1 = time.perf_counter()
        for _ in range(skip):
            mujoco.mj_step(m, d_raw)
        t2 = time.perf_counter()
        t_env += t1 - t0
        t_raw += t2 - t1
        if term or trunc:
            env.reset()
    return t_env / steps, t_raw / steps


def time_reference(env: gym.Env, steps: int, rng: np.random.Generator) -> float:
    """Seconds per step of a reference env under random actions (resets untimed)."""
    env.reset(seed=0)
    total = 0.0
    for _ in range(steps):
        a = env.action_space.sample()
        t = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        total += time.perf_counter() - t
        if term or trunc:
            env.reset()
    return total / steps


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--robot", default="hrp4_class")
    p.add_argument("--backbone", default="proportional")
    p.add_argument("--scenario", default="default")
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()

    env = gym.make("propgc_env/HumanoidBalance-v0", robot=args.robot, backbone=args.backbone,
                   scenario=args.scenario)
    u = env.unwrapped
    rng = np.random.default_rng(0)
    time_interleaved(env, 200, rng, zero=True)                          # warm-up (JIT, caches)
    zero = [time_interleaved(env, args.steps, rng, zero=True) for _ in range(args.repeats)]
    rand = [time_interleaved(env, args.steps, rng, zero=False) for _ in range(args.repeats)]
    ref = gym.make("Humanoid-v5")
    ref_step = min(time_reference(ref, args.steps, rng) for _ in range(args.repeats))

    def best(runs):                                # the repeat with the fastest env step
        return min(runs, key=lambda r: r[0])

    (z_env, z_raw), (r_env, r_raw) = best(zero), best(rand)
    print(f"robot {args.robot}, backbone {args.backbone}, scenario {args.scenario}: "
          f"{u.frame_skip} physics steps ({u.model.opt.timestep * 1e3:g} ms) and "
          f"{u.backbone_hz // u.policy_hz} backbone updates per env step")
    print(f"{'':40s}{'steps/s':>10s}{'us/step':>10s}")
    rows = [("HumanoidBalance-v0, zero action", z_env), (f"  its raw physics (mj_step x {u.frame_skip})", z_raw),
            ("HumanoidBalance-v0, random action", r_env), (f"  its raw physics (mj_step x {u.frame_skip})", r_raw),
            ("Gymnasium Humanoid-v5, random action", ref_step)]
    for name, s in rows:
        print(f"{name:40s}{1.0 / s:10.0f}{s * 1e6:10.0f}")
    ratios = lambda runs: ", ".join(f"{e / p:.2f}" for e, p in runs)     # noqa: E731
    print(f"ratio env step / raw physics (target <= 1.3): zero action {z_env / z_raw:.2f} "
          f"(repeats: {ratios(zero)}), random {r_env / r_raw:.2f} (repeats: {ratios(rand)})")
    print(f"overhead per env step: {(z_env - z_raw) * 1e6:.0f} us "
          f"({(z_env - z_raw) * 1e6 / (u.backbone_hz // u.policy_hz):.0f} us per backbone update)")


if __name__ == "__main__":
    main()
