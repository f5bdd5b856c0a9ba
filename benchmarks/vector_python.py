"""Where the batched env's step spends its time outside the compiled call: resets, per-world
Python, the info.

    python benchmarks/vector_python.py [--env-id propgc_env/HumanoidBalance-v4] [--worlds 32]
        [--threads 1] [--steps 600] [--scenario train] [--action-scale 1.0]

Steps the batched env (random actions, uniform in ±``--action-scale``) through Gymnasium's API
(``env.step``: the info a dict of arrays) and through SB3's adapter (``agents.vec.BatchedVecEnv``:
one info dict per world, SAME_STEP autoresets), and splits each step's wall time, per
world-step, into: the compiled call (``step_kernel.env_step_worlds``, which holds the physics),
the worlds' resets (``HumanoidBalanceEnv.reset``), the per-world info dicts
(``HumanoidBalanceEnv.step_info``, SB3's path) and the rest (the arrays' checks, the batch's
bookkeeping, the vector info). The parts are timed by wrapping those three functions in this
process (a diagnostic: the env itself is not changed). ``benchmarks/bench_vector.py`` gives
the batched step against its raw physics; this says which part of the step above the call is
Python. The machine may be shared: read the shares, not the microseconds.
"""

from __future__ import annotations

import argparse
import time
from contextlib import contextmanager

import gymnasium as gym
import numpy as np

import propgc_env  # noqa: F401  (registers the env ids)
from agents.vec import BatchedVecEnv
from propgc_env.cli import positive_float, positive_int
from propgc_env.envs import HUMANOID_BALANCE_ID, humanoid_balance, step_kernel, vector


@contextmanager
def timed_parts(totals: dict[str, float]):
    """Wrap the compiled call, the reset and ``step_info`` so that their wall time adds up in
    ``totals`` ("call", "resets", "infos"); restored on exit."""
    call, reset, info = step_kernel.env_step_worlds, humanoid_balance.HumanoidBalanceEnv.reset, \
        humanoid_balance.HumanoidBalanceEnv.step_info

    def wrap(fn, key):
        def inner(*args, **kwargs):
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                totals[key] += time.perf_counter() - t
        return inner
    vector.sk.env_step_worlds = wrap(call, "call")
    humanoid_balance.HumanoidBalanceEnv.reset = wrap(reset, "resets")
    humanoid_balance.HumanoidBalanceEnv.step_info = wrap(info, "infos")
    try:
        yield
    finally:
        vector.sk.env_step_worlds = call
        humanoid_balance.HumanoidBalanceEnv.reset = reset
        humanoid_balance.HumanoidBalanceEnv.step_info = info


def split(step, n_worlds: int, n_steps: int) -> dict[str, float]:
    """µs per world-step of the whole step and of its parts, over ``n_steps`` calls of ``step()``
    after 50 untimed ones."""
    totals = {"call": 0.0, "resets": 0.0, "infos": 0.0}
    with timed_parts(totals):
        for _ in range(50):
            step()
        for key in totals:
            totals[key] = 0.0
        t0 = time.perf_counter()
        for _ in range(n_steps):
            step()
        wall = time.perf_counter() - t0
    out = {"step": wall, **totals, "rest": wall - sum(totals.values())}
    return {k: 1e6 * v / (n_steps * n_worlds) for k, v in out.items()}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env-id", default=HUMANOID_BALANCE_ID)
    p.add_argument("--worlds", type=positive_int, default=32)
    p.add_argument("--threads", type=positive_int, default=1)
    p.add_argument("--steps", type=positive_int, default=600)
    p.add_argument("--scenario", default="train")
    p.add_argument("--action-scale", type=positive_float, default=1.0,
                   help="random actions uniform in +-this (1: the box; smaller: fewer falls, fewer resets)")
    args = p.parse_args()
    rng = np.random.default_rng(0)
    gym_env = gym.make_vec(args.env_id, num_envs=args.worlds, vectorization_mode="vector_entry_point",
                           num_threads=args.threads, scenario=args.scenario)
    gym_env.reset(seed=0)
    shape = gym_env.action_space.shape
    sb3_env = BatchedVecEnv(args.env_id, args.worlds, {"scenario": args.scenario}, num_threads=args.threads)
    sb3_env.seed(0)
    sb3_env.reset()

    def actions():
        return rng.uniform(-args.action_scale, args.action_scale, shape).astype(np.float32)
    rows = {"Gymnasium API (env.step)": split(lambda: gym_env.step(actions()), args.worlds, args.steps),
            "SB3 adapter (BatchedVecEnv.step)": split(lambda: sb3_env.step(actions()), args.worlds, args.steps)}
    gym_env.close()
    sb3_env.close()
    print(f"{args.env_id}, {args.worlds} worlds, {args.threads} thread(s), scenario {args.scenario}, random actions "
          f"in +-{args.action_scale:g}, {args.steps} steps; us per world-step (share of the step)")
    print(f"{'path':36s}{'step':>9s}{'compiled call':>20s}{'resets':>17s}{'info dicts':>17s}{'the rest':>17s}")
    for name, r in rows.items():
        cells = "".join(f"{r[k]:9.1f} ({r[k] / r['step']:4.0%})" for k in ("call", "resets", "infos", "rest"))
        print(f"{name:36s}{r['step']:9.1f}   {cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
