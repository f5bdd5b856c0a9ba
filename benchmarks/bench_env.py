"""Env throughput: ``propgc_env/HumanoidBalance-v0`` steps/s against the raw physics inside it.

One env step (policy_hz = 50: 20 physics steps of 1 ms, 4 backbone updates at 200 Hz) is timed
against the raw physics it contains: its ``mj_step`` calls replayed on a copy of its state with
the same motor commands and applied forces (the same model, with its affine actuators),
interleaved step by step in the same run; the ratio is the env's overhead factor (target
<= 1.3). Gymnasium's ``Humanoid-v5``
steps/s is printed beside it for scale (it steps 5 ms of physics per env step).

    python benchmarks/bench_env.py [--steps 2000] [--robot hrp4_class] [--backbone proportional]
                                   [--scenario default] [--repeats 3]

The repeat with the fastest env step is reported (the machine may be shared); the ratio of
every repeat is printed too. The exit status is 1 when the raw physics did not replay the env's
state bit for bit: the ratio then compares different physics and is not valid.
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np

import propgc_env  # noqa: F401  (registers the env)


def positive_int(text: str) -> int:
    """argparse type: an int >= 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


class _PhysicsRecorder:
    """Wraps ``mujoco.mj_step`` to record each call the env makes (its ``ctrl``, its
    ``xfrc_applied`` and the step count), so that the raw physics can replay exactly the env's
    physics. The recording (two small copies per call) is timed as part of the env step."""

    def __init__(self) -> None:
        self.calls: list[tuple[np.ndarray, np.ndarray, int]] = []
        self._mj_step = mujoco.mj_step

    def __enter__(self):
        def recorded(m, d, nstep=1):
            self.calls.append((d.ctrl.copy(), d.xfrc_applied.copy(), nstep))
            self._mj_step(m, d, nstep)
        mujoco.mj_step = recorded
        return self

    def __exit__(self, *exc) -> None:
        mujoco.mj_step = self._mj_step


def time_interleaved(env: gym.Env, steps: int, rng: np.random.Generator, zero: bool) -> tuple[float, float, bool]:
    """Seconds per env step and per the raw physics inside it, interleaved step by step so
    machine load hits both alike; and whether the raw physics reproduced the env's state.

    Before each env step its state is copied into a second ``MjData`` (untimed); after it, the
    env's ``mj_step`` calls are replayed on that copy with the same ``ctrl`` and applied forces
    (set untimed), so the raw physics is exactly the physics the env step contained: the same
    contacts, solver iterations and end state (checked bit for bit).
    """
    u = env.unwrapped
    m = u.model
    d_raw = mujoco.MjData(m)
    env.reset(seed=0)
    shape = env.action_space.shape
    t_env = t_raw = 0.0
    same = True
    with _PhysicsRecorder() as rec:
        for _ in range(steps):
            a = np.zeros(shape, np.float32) if zero else rng.uniform(-1, 1, shape).astype(np.float32)
            mujoco.mj_copyData(d_raw, m, u.data)
            rec.calls.clear()
            t0 = time.perf_counter()
            _, _, term, trunc, _ = env.step(a)
            t_env += time.perf_counter() - t0
            for ctrl, xfrc, nstep in rec.calls:
                d_raw.ctrl[:] = ctrl
                d_raw.xfrc_applied[:] = xfrc
                t1 = time.perf_counter()
                rec._mj_step(m, d_raw, nstep)
                t_raw += time.perf_counter() - t1
            same = same and np.array_equal(d_raw.qpos, u.data.qpos) and np.array_equal(d_raw.qvel, u.data.qvel)
            if term or trunc:
                env.reset()
    return t_env / steps, t_raw / steps, same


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


def main() -> int:
    """Print the table; 0, or 1 when the replay check failed (see module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=positive_int, default=2000, help="env steps per timed run")
    p.add_argument("--robot", default="hrp4_class")
    p.add_argument("--backbone", default="proportional")
    p.add_argument("--scenario", default="default")
    p.add_argument("--repeats", type=positive_int, default=3, help="timed runs per case; the fastest is reported")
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

    (z_env, z_raw, _), (r_env, r_raw, _) = best(zero), best(rand)
    print(f"robot {args.robot}, backbone {args.backbone}, scenario {args.scenario}: "
          f"{u.frame_skip} physics steps ({u.model.opt.timestep * 1e3:g} ms) and "
          f"{u.backbone_hz // u.policy_hz} backbone updates per env step")
    print(f"{'':40s}{'steps/s':>10s}{'us/step':>10s}")
    rows = [("HumanoidBalance-v0, zero action", z_env), (f"  its raw physics (mj_step x {u.frame_skip})", z_raw),
            ("HumanoidBalance-v0, random action", r_env), (f"  its raw physics (mj_step x {u.frame_skip})", r_raw),
            ("Gymnasium Humanoid-v5, random action", ref_step)]
    for name, s in rows:
        print(f"{name:40s}{1.0 / s:10.0f}{s * 1e6:10.0f}")
    ratios = lambda runs: ", ".join(f"{e / p:.2f}" for e, p, _ in runs)     # noqa: E731
    print(f"ratio env step / raw physics (target <= 1.3): zero action {z_env / z_raw:.2f} "
          f"(repeats: {ratios(zero)}), random {r_env / r_raw:.2f} (repeats: {ratios(rand)})")
    same = all(r[2] for r in zero + rand)
    print(f"raw physics replays the env's state bit for bit: {same}")
    print(f"overhead per env step: {(z_env - z_raw) * 1e6:.0f} us "
          f"({(z_env - z_raw) * 1e6 / (u.backbone_hz // u.policy_hz):.0f} us per backbone update)")
    if not same:
        print("error: the raw physics did not reproduce the env's state; the ratio above is not valid", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
