"""The push-recovery limit of a policy and of its backbone alone, against the capture-point bound.

    python -m agents.push_limit RUN_DIR [--directions 8] [--duration 0.1] [--seed 0]

Per push direction: one torso push of ``duration`` s at t = 1 s on the standing robot, nothing
else (no load, fault, model error or noise), episode 4 s; the direction is the one the scenario
draws for reset seed ``seed + k`` (uniform azimuth, the same for every force). By bisection
(9 halvings of [0, 600] N) the smallest force that fells the robot, for the deterministic
policy and for the zero action (the backbone alone); and the force at which the push reaches
the linear inverted pendulum's capture-point bound in that direction
(:func:`propgc_env.experiments.suites.capture_ratios`, ratio 1). A limit as a fraction of that
force is the fraction of the bound the controller stops in practice. The bisection assumes a
harder push never fells the robot less. Prints a markdown table; writes nothing.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from agents.cli import parse_args
from agents.envs import check_env_kwargs
from agents.episodes import play
from agents.evaluate import load_run, make_eval_env

FORCE_RANGE = (0.0, 600.0)
"""N: the bisection's bracket (600 N for 0.1 s is over 3x the bound on the built-in robot)."""
HALVINGS = 9
EPISODE_SECONDS = 4.0
PUSH_TIME = 1.0


@dataclass
class Args:
    run: str = field(default="", metadata={"positional": True})
    """Run folder (agents.train's, or a shipped model's)."""
    directions: int = 8
    """Push directions (reset seeds seed, seed + 1, ...)."""
    duration: float = 0.1
    """Push duration, s."""
    seed: int = 0
    """Reset seed of the first direction."""

    def __post_init__(self) -> None:
        if not self.run:
            raise ValueError("give a run folder")
        if self.directions < 1:
            raise ValueError(f"--directions must be >= 1, got {self.directions}")
        if not 0 < self.duration <= 1:
            raise ValueError(f"--duration must be in (0, 1] s, got {self.duration}")


def push_scenario(force: float, duration: float) -> dict:
    """One torso push of ``force`` N for ``duration`` s at ``PUSH_TIME``, in a random horizontal direction."""
    return {"name": f"push_{force:.1f}N", "pushes": {"probability": 1.0, "body": "torso", "n": [1, 1],
                                                    "force_range": [force, force], "duration_range": [duration, duration],
                                                    "t_range": [PUSH_TIME, PUSH_TIME]}}


def limits(run_dir: str, directions: int = 8, duration: float = 0.1, seed: int = 0) -> list[dict[str, float]]:
    """Per direction (reset seed): the push's azimuth (deg, world, 0 = +x forward, 90 = +y left),
    the bound's force and the smallest falling force, policy and zero action, N."""
    import gymnasium as gym

    from propgc_env.experiments.suites import capture_ratios

    run = load_run(run_dir)
    check_env_kwargs(run.config.env_id, {**run.config.env_kwargs, "scenario": None})   # a HumanoidBalance run

    def falls(force: float, s: int, policy: bool) -> bool:
        kwargs = {**run.config.env_kwargs, "scenario": push_scenario(force, duration),
                  "max_episode_seconds": EPISODE_SECONDS}
        venv = make_eval_env(run.config.replace(env_kwargs=kwargs), run.files)
        zero = np.zeros((1, *venv.action_space.shape), dtype=np.float32)
        act = (lambda o: run.model.predict(o, deterministic=True)[0]) if policy else (lambda o: zero)
        try:
            return play(venv, act, s)[2]
        finally:
            venv.close()

    def smallest_falling(s: int, policy: bool) -> float:
        lo, hi = FORCE_RANGE
        for _ in range(HALVINGS):
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if falls(mid, s, policy) else (mid, hi)
        return (lo + hi) / 2

    env_kwargs = {k: v for k, v in run.config.env_kwargs.items() if k != "scenario"}
    probe = 100.0                                 # N: the bound's force is probe / its ratio
    ratios = capture_ratios(push_scenario(probe, duration), directions, seed, run.config.env_id, env_kwargs)
    env = gym.make(run.config.env_id, scenario=push_scenario(probe, duration), **env_kwargs)
    rows = []
    for s, ratio in zip(range(seed, seed + directions), ratios):
        env.reset(seed=s)
        fx, fy = env.unwrapped.episode.pushes.pushes[0].force[:2]
        rows.append({"seed": s, "azimuth": float(np.degrees(np.arctan2(fy, fx))), "bound": probe / ratio,
                     "backbone": smallest_falling(s, False), "policy": smallest_falling(s, True)})
    env.close()
    return rows


def markdown(rows: list[dict[str, float]], duration: float) -> str:
    lines = [f"| reset seed | azimuth (deg, 0 = forward, 90 = left) | bound, N for {duration:g} s | "
             "falls from, backbone alone | falls from, policy |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        b = r["bound"]
        lines.append(f"| {r['seed']} | {r['azimuth']:.0f} | {b:.0f} | {r['backbone']:.0f} N ({r['backbone'] / b:.2f}) | "
                     f"{r['policy']:.0f} N ({r['policy'] / b:.2f}) |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> list[dict[str, float]]:
    args = parse_args(Args, argv, description=__doc__.splitlines()[0])
    try:
        rows = limits(args.run, args.directions, args.duration, args.seed)
    except ValueError as e:                       # a run folder that is not one, an env that is not a HumanoidBalance
        print(f"agents.push_limit: error: {e}", file=sys.stderr)
        sys.exit(2)
    print(f"{args.run}: one {args.duration:g} s torso push, nothing else; (fraction of the capture-point bound)\n")
    print(markdown(rows, args.duration))
    return rows


if __name__ == "__main__":
    main()
