"""Many worlds at once: env steps/s and simulated seconds per wall second against the anchors.

    python benchmarks/bench_vector.py [--env-id propgc_env/HumanoidBalance-v3] [--worlds 1 2 8 32]
        [--envpool-worlds 8 32] [--threads 2] [--seconds 3] [--repeats 2]

In one run, interleaved (every case once per repeat; the fastest repeat is reported, each
repeat's figure printed too, since the machine may be shared):

* ``--env-id`` through Gymnasium's ``SyncVectorEnv`` with N worlds (random actions): what the
  project offers today, one Python loop over the worlds (issue 18's batched env is to beat it);
* Gymnasium's ``Humanoid-v5`` through the same ``SyncVectorEnv``;
* EnvPool's ``Humanoid-v5`` (C++ batched MuJoCo worlds, ``--threads`` threads), the anchor issue
  18 names, when ``envpool`` is installed (``pip install envpool``: a benchmark-only dependency,
  not one of the project's; skipped with a message otherwise).

Simulated seconds per wall second are env steps/s x the env's ``dt`` (0.02 s here, 0.015 s for
Humanoid-v5), so envs with different steps compare by how much simulated time they deliver.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import propgc_env  # noqa: F401  (registers the env ids)
from propgc_env.cli import positive_int
from propgc_env.envs import HUMANOID_BALANCE_ID

HUMANOID_V5_DT = 0.015
"""Humanoid-v5's env step, s (5 x 3 ms)."""


def rate(step, n: int, seconds: float) -> float:
    """Env steps/s of ``step()`` (one call steps ``n`` worlds) over about ``seconds`` s."""
    step()                                           # warm-up outside the timing
    k, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        step()
        k += 1
    return k * n / (time.perf_counter() - t0)


def sync_case(env_id: str, n: int, rng: np.random.Generator):
    """(step function, its close) of ``n`` worlds of ``env_id`` in a ``SyncVectorEnv``."""
    vec = gym.vector.SyncVectorEnv([lambda: gym.make(env_id) for _ in range(n)])
    vec.reset(seed=0)
    space = vec.action_space

    def step():
        vec.step(rng.uniform(space.low, space.high).astype(space.dtype))
    return step, vec.close


def envpool_case(n: int, threads: int, rng: np.random.Generator):
    """(step function, its close) of EnvPool's Humanoid-v5 with ``n`` worlds, or None when
    ``envpool`` is not installed."""
    try:
        import envpool
    except ImportError:
        return None
    env = envpool.make("Humanoid-v5", env_type="gymnasium", num_envs=n, batch_size=n, num_threads=threads, seed=0)
    env.reset()
    low, high = env.action_space.low, env.action_space.high

    def step():
        env.step(rng.uniform(low, high, (n,) + low.shape).astype(np.float32))
    return step, env.close


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env-id", default=HUMANOID_BALANCE_ID)
    p.add_argument("--worlds", type=positive_int, nargs="+", default=[1, 2, 8, 32])
    p.add_argument("--envpool-worlds", type=positive_int, nargs="*", default=[8, 32])
    p.add_argument("--threads", type=positive_int, default=2, help="EnvPool threads")
    p.add_argument("--seconds", type=float, default=3.0, help="timed seconds per case and repeat")
    p.add_argument("--repeats", type=positive_int, default=2)
    args = p.parse_args()
    if not args.seconds > 0:
        p.error(f"--seconds must be > 0, got {args.seconds}")
    rng = np.random.default_rng(0)
    dt = gym.make(args.env_id).unwrapped.dt
    cases = {}
    for n in args.worlds:
        cases[(args.env_id.split("/")[-1] + ", SyncVectorEnv", n)] = (sync_case(args.env_id, n, rng), dt)
        cases[("Humanoid-v5, SyncVectorEnv", n)] = (sync_case("Humanoid-v5", n, rng), HUMANOID_V5_DT)
    for n in args.envpool_worlds:
        made = envpool_case(n, args.threads, rng)
        if made is None:
            print("envpool is not installed (pip install envpool): its rows are left out")
            break
        cases[(f"Humanoid-v5, EnvPool, {args.threads} threads", n)] = (made, HUMANOID_V5_DT)
    runs = {k: [] for k in cases}
    for _ in range(args.repeats):
        for k, ((step, _), _) in cases.items():
            runs[k].append(rate(step, k[1], args.seconds))
    print(f"{'case':42s}{'worlds':>7s}{'steps/s':>10s}{'sim s/s':>9s}   repeats (sim s/s)")
    for k, ((_, close), env_dt) in cases.items():
        best = max(runs[k])
        print(f"{k[0]:42s}{k[1]:7d}{best:10.0f}{best * env_dt:9.1f}   "
              + ", ".join(f"{r * env_dt:.1f}" for r in runs[k]))
        close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
