"""Where a policy's return goes on a scenario: the policy against the zero action and against its
own mean action held constant, with the policy's action chatter.

    python -m agents.chatter RUN_DIR [RUN_DIR ...] [--scenario default] [--episodes 3] [--seed 20000]

Three arms per run, episode ``i`` of each reset with ``seed + i`` (paired): the deterministic
policy; the zero action (the backbone alone); and the policy's mean action over its own
episodes, from the first second on, sent unchanged every step (its *stance*, without its
step-to-step motion). The chatter is the mean over steps and action entries of
``|a_t - a_{t-1}|`` (action units; the set point moves ``action_scale`` times that, rad). If the
held stance scores like the zero action while the policy scores lower, the loss is in the
policy's motion, not in where it stands (:func:`agents.smoothness.chatter`, the measure
``agents.evaluate`` reports too). Prints one markdown table: per arm the sum of each
reward term, the return and the chatter (means over the episodes).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from agents.cli import parse_args
from agents.episodes import play
from agents.evaluate import load_run, make_eval_env
from agents.smoothness import chatter

SETTLE_STEPS = 50
"""Policy steps (1 s at 50 Hz) left out of the mean stance: the policy's first reaction."""


@dataclass
class Args:
    runs: list[str] = field(default_factory=list, metadata={"positional": True})
    """Run folders (agents.train's, or a shipped model's)."""
    scenario: str = "default"
    """Scenario of every episode (name or YAML path)."""
    episodes: int = 3
    """Paired episodes per arm (>= 1)."""
    seed: int = 20_000
    """Episode i is reset with seed + i."""

    def __post_init__(self) -> None:
        if not self.runs:
            raise ValueError("give at least one run folder")
        if self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")


def arms(run_dir: str, scenario: str, episodes: int, seed: int) -> dict[str, dict[str, float]]:
    """Per arm (policy, zero action, held mean stance): mean reward-term sums, return, chatter."""
    run = load_run(run_dir)
    config = run.config.replace(env_kwargs={**run.config.env_kwargs, "scenario": scenario})
    venv = make_eval_env(config, run.files)
    try:
        shape = (1, *venv.action_space.shape)
        policies = {"policy": lambda o: run.model.predict(o, deterministic=True)[0],
                    "zero action": lambda o: np.zeros(shape, dtype=np.float32)}
        runs = {name: [play(venv, p, seed + i)[:2] for i in range(episodes)] for name, p in policies.items()}
        stance = np.concatenate([a[SETTLE_STEPS:] for _, a in runs["policy"]]).mean(axis=0)
        held = np.broadcast_to(stance.astype(np.float32), shape)
        runs["held mean stance"] = [play(venv, lambda o: held, seed + i)[:2] for i in range(episodes)]
    finally:
        venv.close()
    if not runs["policy"][0][0]:
        raise ValueError(f"{run_dir}: its env ({config.env_id}) reports no info['reward_terms']; "
                         "agents.chatter needs a HumanoidBalance env")
    out = {}
    for name, eps in runs.items():
        keys = list(eps[0][0])
        row = {k: float(np.mean([t[k] for t, _ in eps])) for k in keys}
        row["return"] = float(np.mean([sum(t.values()) for t, _ in eps]))
        row["chatter"] = float(np.mean([chatter(a) for _, a in eps]))
        out[name] = row
    return out


def markdown(results: dict[str, dict[str, dict[str, float]]]) -> str:
    first = next(iter(next(iter(results.values())).values()))
    keys = [k for k in first if k not in ("return", "chatter")]
    lines = ["| run | arm | " + " | ".join(keys) + " | return | chatter |",
             "| --- | --- | " + " | ".join("---" for _ in keys) + " | --- | --- |"]
    for run, rows in results.items():
        for arm, row in rows.items():
            lines.append(f"| {run} | {arm} | " + " | ".join(f"{row[k]:.0f}" for k in keys)
                         + f" | {row['return']:.0f} | {row['chatter']:.3f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, dict[str, dict[str, float]]]:
    args = parse_args(Args, argv, description=__doc__.splitlines()[0])
    try:
        results = {r.rstrip("/").split("/")[-1]: arms(r, args.scenario, args.episodes, args.seed) for r in args.runs}
    except ValueError as e:
        print(f"agents.chatter: error: {e}", file=sys.stderr)
        sys.exit(2)
    print(f"{args.scenario}, {args.episodes} paired episodes (seed {args.seed} + i):\n")
    print(markdown(results))
    return results


if __name__ == "__main__":
    main()
