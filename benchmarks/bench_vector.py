"""Many worlds at once: env steps/s and simulated seconds per wall second against the anchors.

    python benchmarks/bench_vector.py [--env-id propgc_env/HumanoidBalance-v4] [--worlds 1 2 8 32 64]
        [--envpool-worlds 8 32] [--threads 1 2] [--seconds 3] [--repeats 2] [--no-sync]

In one run, interleaved (every case once per repeat; the fastest repeat is reported, each
repeat's figure printed too, since the machine may be shared):

* ``--env-id``'s batched env (``propgc_env.envs.vector``, ``gym.make_vec``'s default for it) with
  N worlds on each of ``--threads`` thread counts (1: serial, the calling thread only), random
  actions, Gymnasium's API (full info); beside it, in
  the same timed loop, its own raw physics: before each batched step every world's state is
  copied (untimed) into a second ``MjData`` of the world's model, and after it those copies are
  stepped ``frame_skip`` times with ``mj_step`` on the same threads (``map_worlds``), so the
  physics is the same robots in the same states (contacts, solver iterations); the ratio
  batched step / raw physics is the batched env's overhead (issue 18's target: <= 1.25 at N = 32);
  the batched env is also timed alone (``alone``: nothing between its steps, as the rows below),
  since the copies and the raw steps between its steps take its data out of the caches;
* ``--env-id`` through Gymnasium's ``SyncVectorEnv`` with N worlds (random actions): one Python
  loop over single envs, what the project offered before the batched env (``--no-sync``: skipped);
* Gymnasium's ``Humanoid-v5`` through the same ``SyncVectorEnv``;
* EnvPool's ``Humanoid-v5`` (C++ batched MuJoCo worlds, the largest of ``--threads``), the anchor issue
  18 names, when ``envpool`` is installed (``pip install envpool``: a benchmark-only dependency,
  not one of the project's; skipped with a message otherwise).

Simulated seconds per wall second are env steps/s x the env's ``dt`` (0.02 s here, 0.015 s for
Humanoid-v5), so envs with different steps compare by how much simulated time they deliver.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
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


class BatchedCase:
    """The batched env with ``n`` worlds on ``threads`` threads and, timed in the same loop, its
    raw physics (see the module docstring): :meth:`step` returns the seconds of the batched step
    and of the raw physics."""

    def __init__(self, env_id: str, n: int, threads: int, rng: np.random.Generator):
        self.env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", num_threads=threads)
        self.env.reset(seed=0)
        self.rng = rng
        self.raw = [mujoco.MjData(w.model) for w in self.env.envs]
        self.frame_skip = self.env.envs[0].frame_skip

    def step(self) -> tuple[float, float]:
        env, raw, k = self.env, self.raw, self.frame_skip
        for w, d in zip(env.envs, raw):
            mujoco.mj_copyData(d, w.model, w.data)
        a = self.rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        t0 = time.perf_counter()
        env.step(a)
        t1 = time.perf_counter()
        env.map_worlds(lambda i: mujoco.mj_step(env.envs[i].model, raw[i], k), range(env.num_envs))
        return t1 - t0, time.perf_counter() - t1


def batched_rates(case: BatchedCase, seconds: float) -> tuple[float, float]:
    """Env steps/s of the batched step and of its raw physics, over about ``seconds`` s of both."""
    case.step()                                      # warm-up outside the timing
    calls, t_env, t_raw = 0, 0.0, 0.0
    while t_env + t_raw < seconds:
        e, r = case.step()
        calls, t_env, t_raw = calls + 1, t_env + e, t_raw + r
    n = case.env.num_envs
    return calls * n / t_env, calls * n / t_raw


def batched_alone(case: BatchedCase):
    """(step function, its close) of the batched env of ``case`` stepped alone (random actions)."""
    env, rng = case.env, case.rng

    def step():
        env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
    return step, env.close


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
    p.add_argument("--worlds", type=positive_int, nargs="+", default=[1, 2, 8, 32, 64])
    p.add_argument("--envpool-worlds", type=positive_int, nargs="*", default=[8, 32])
    p.add_argument("--threads", type=positive_int, nargs="+", default=[1, 2],
                   help="thread counts of the batched env (each measured); EnvPool gets the largest")
    p.add_argument("--seconds", type=float, default=3.0, help="timed seconds per case and repeat")
    p.add_argument("--repeats", type=positive_int, default=2)
    p.add_argument("--no-sync", action="store_true", help="leave out the SyncVectorEnv rows")
    args = p.parse_args()
    if not args.seconds > 0:
        p.error(f"--seconds must be > 0, got {args.seconds}")
    rng = np.random.default_rng(0)
    dt = gym.make(args.env_id).unwrapped.dt
    name = args.env_id.split("/")[-1]
    batched = {(n, t): BatchedCase(args.env_id, n, t, rng) for n in args.worlds for t in args.threads}
    threads = max(args.threads)
    cases = {}
    for (n, t), case in batched.items():
        cases[(f"{name}, batched alone, {t} thread{'s' if t > 1 else ''}", n)] = (batched_alone(case), dt)
    for n in [] if args.no_sync else args.worlds:
        cases[(name + ", SyncVectorEnv", n)] = (sync_case(args.env_id, n, rng), dt)
        cases[("Humanoid-v5, SyncVectorEnv", n)] = (sync_case("Humanoid-v5", n, rng), HUMANOID_V5_DT)
    for n in args.envpool_worlds:
        made = envpool_case(n, threads, rng)
        if made is None:
            print("envpool is not installed (pip install envpool): its rows are left out")
            break
        cases[(f"Humanoid-v5, EnvPool, {threads} threads", n)] = (made, HUMANOID_V5_DT)
    runs = {k: [] for k in cases}
    pairs = {k: [] for k in batched}
    for _ in range(args.repeats):
        for k, case in batched.items():
            pairs[k].append(batched_rates(case, args.seconds))
        for k, ((step, _), _) in cases.items():
            runs[k].append(rate(step, k[1], args.seconds))
    print(f"{'case':46s}{'worlds':>7s}{'steps/s':>10s}{'sim s/s':>9s}   repeats (sim s/s)")
    for (n, t), rates in pairs.items():
        best = max(rates)                             # the repeat with the fastest batched step
        for label, k in ((f"{name}, batched, {t} thread{'s' if t > 1 else ''}", 0),
                         ("  its raw physics, same threads", 1)):
            print(f"{label:46s}{n:7d}{best[k]:10.0f}{best[k] * dt:9.1f}   "
                  + ", ".join(f"{r[k] * dt:.1f}" for r in rates))
        print(f"{'  batched step / raw physics':46s}{'':7s}{best[1] / best[0]:10.2f}{'':9s}   "
              + ", ".join(f"{r[1] / r[0]:.2f}" for r in rates))
        batched[(n, t)].env.close()
    for k, ((_, close), env_dt) in cases.items():
        best = max(runs[k])
        print(f"{k[0]:46s}{k[1]:7d}{best:10.0f}{best * env_dt:9.1f}   "
              + ", ".join(f"{r * env_dt:.1f}" for r in runs[k]))
        close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
