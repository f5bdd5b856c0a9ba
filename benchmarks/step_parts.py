"""Where the batched env's step goes: its compiled call taken apart on the worlds' own data.

    python benchmarks/step_parts.py [--env-id propgc_env/HumanoidBalance-v4] [--worlds 32]
        [--seconds 8] [--actions zero|random]

``bench_vector.py`` compares the batched step with the same physics stepped on copies of the
worlds' data. This script asks what each part of the step costs where it runs: in one loop, round
after round on the same N worlds (one thread), it times

* the compiled step (``step_kernel.env_step`` for every world, as ``env_step_worlds`` runs it);
* the same without the backbone's ticks (the command held between the physics steps);
* the same without the end of the step (true contacts, reward, observation, ``info`` terms);
* the physics alone: the step's ``mj_step`` calls and its loads and pushes, nothing else;
* the ticks alone (as many per world as a step has), no physics between them;

and prints each in µs per world-step, and each against the physics alone, so that the data a
part leaves in the caches is charged to it. The variants step the worlds' physics as the env
never would (the command held, the clock moved without a step): the worlds are a timing
fixture, and the env is not used for anything after. The Python around the compiled call and
the resets are not in these figures (``bench_vector.py`` times the whole step). Read ratios, not
µs: the machines here are shared.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from numba import njit

import propgc_env  # noqa: F401  (registers the env ids)
from propgc_env import sim
from propgc_env.cli import positive_float, positive_int
from propgc_env.envs import HUMANOID_BALANCE_ID
from propgc_env.envs import step_kernel as sk


@njit(nogil=True)
def step_variant(mj_step, worlds, actions, ids, ticks, end):  # pragma: no cover - compiled
    """``step_kernel.env_step`` of the worlds ``ids`` with its ticks (``ticks``) and its end
    (``end``: the observation noise, ``end_step``) optionally left out; the command always runs."""
    for i in ids:
        w, fault_rng, noise_rng = worlds[i]
        sk.command(w, actions[i])
        for k in range(w.ticks):
            if k and ticks:
                sk.tick(w.bb_head, w.bb_args, fault_rng, w.out, w.qpos, w.clock, w.kpq, w.tau_gc, w.ctrl)
            sk.advance(mj_step, w, w.substeps)
        sk.after_physics(w)
        if ticks:
            sk.tick(w.bb_head, w.bb_args, fault_rng, w.out, w.qpos, w.clock, w.kpq, w.tau_gc, w.ctrl)
        if end:
            for j in range(w.noise.shape[0]):
                w.noise[j] = noise_rng.standard_normal()
            sk.end_step(w)


@njit(nogil=True)
def physics_only(mj_step, worlds, ids):  # pragma: no cover - compiled
    """The step's physics of the worlds ``ids``: ``ticks x substeps`` ``mj_step`` calls with the loads and pushes."""
    for i in ids:
        w = worlds[i][0]
        sk.advance(mj_step, w, w.ticks * w.substeps)


@njit(nogil=True)
def ticks_only(worlds, ids):  # pragma: no cover - compiled
    """A step's worth of backbone ticks of the worlds ``ids`` (``ticks`` each), no physics between."""
    for i in ids:
        w, fault_rng, _ = worlds[i]
        for _ in range(w.ticks):
            sk.tick(w.bb_head, w.bb_args, fault_rng, w.out, w.qpos, w.clock, w.kpq, w.tau_gc, w.ctrl)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env-id", default=HUMANOID_BALANCE_ID)
    p.add_argument("--worlds", type=positive_int, default=32)
    p.add_argument("--seconds", type=positive_float, default=8.0, help="wall time of the timed rounds")
    p.add_argument("--actions", choices=("zero", "random"), default="zero")
    args = p.parse_args()
    n = args.worlds
    env = gym.make_vec(args.env_id, num_envs=n, vectorization_mode="vector_entry_point", num_threads=1)
    if not env.envs[0].compiled_ticks:
        raise SystemExit(f"{args.env_id}: its backbone has no compiled tick; nothing to take apart")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    space = env.action_space

    def actions() -> np.ndarray:
        return (np.zeros(space.shape, space.dtype) if args.actions == "zero"
                else rng.uniform(space.low, space.high).astype(space.dtype))

    env.step(actions())                          # the compiled step's world list exists from here
    worlds, ids = env._worlds.list, np.arange(n, dtype=np.int64)
    a = np.zeros((n, space.shape[1]))
    cases = {
        "compiled step": lambda: step_variant(sim.MJ_STEP, worlds, a, ids, True, True),
        "  without the ticks": lambda: step_variant(sim.MJ_STEP, worlds, a, ids, False, True),
        "  without the step's end": lambda: step_variant(sim.MJ_STEP, worlds, a, ids, True, False),
        "physics alone": lambda: physics_only(sim.MJ_STEP, worlds, ids),
        "ticks alone": lambda: ticks_only(worlds, ids),
    }
    for run in cases.values():                   # compile and warm up outside the timing
        run()
    spent = dict.fromkeys(cases, 0.0)
    rounds, t_end = 0, time.perf_counter() + args.seconds
    while time.perf_counter() < t_end:
        for name, run in cases.items():
            a[:] = actions()
            t0 = time.perf_counter()
            run()
            spent[name] += time.perf_counter() - t0
        rounds += 1
    physics = spent["physics alone"]
    print(f"{args.env_id}, {n} worlds, one thread, {args.actions} actions, {rounds} rounds")
    print(f"{'case':32s} {'µs per world-step':>18s} {'x physics alone':>16s}")
    for name, s in spent.items():
        print(f"{name:32s} {s / (rounds * n) * 1e6:18.1f} {s / physics:16.3f}")
    env.close()


if __name__ == "__main__":
    main()
