"""Evaluate a saved run: deterministic episodes of the policy, optionally against the zero-action
backbone, on one scenario or on a suite of them.

    python -m agents.evaluate RUN_DIR [--episodes N] [--scenario NAME] [--backbone NAME]
                              [--env-kwargs k=v ...] [--zero-action] [--video out.mp4]
    python -m agents.evaluate RUN_DIR --suite default paper hard      # one markdown table

The policy is ``RUN_DIR/model.zip``; its observations are normalised with ``RUN_DIR/vecnormalize.pkl``
loaded with ``training=False, norm_reward=False`` (frozen statistics, raw rewards). Returns and
lengths are the raw ones ``Monitor`` records. Episode ``i`` of every arm (policy, zero action) is
reset with seed ``seed + i``, so the two arms face the same initial states and disturbances and
their difference is a paired one.

A fall is an episode that ended by termination, not by the time limit: ``HumanoidBalance-v0``
terminates exactly when the robot falls (base too low or too tilted, or the simulation diverging)
and truncates at ``max_episode_seconds``. The zero-action arm sends the all-zero residual, i.e. the
backbone controller alone: the policy's gain over it is what learning added.
"""

from __future__ import annotations

import json
import os
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable
from urllib.parse import quote

import numpy as np
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm

from agents.cli import parse_args
from agents.config import TrainConfig, load_agent_file, parse_overrides
from agents.jsonio import write_json
from agents.train import ALGOS, has_module, make_vec_env

Policy = Callable[[np.ndarray], np.ndarray]
"""Batched observation ``(n_envs, *obs_shape)`` -> batched action ``(n_envs, *act_shape)``."""

DEFAULT_SEED = 20_000
"""Base reset seed of evaluation episodes (distinct from training seeds)."""


@dataclass
class Args:
    """Evaluate a trained run directory (model.zip + vecnormalize.pkl + config.yml)."""

    run_dir: str = field(default="", metadata={"positional": True})
    """Run directory written by agents.train."""
    episodes: int = 10
    """Deterministic episodes per arm (and per scenario in --suite), >= 1."""
    scenario: str | None = None
    """Evaluate on this scenario (env kwarg `scenario`: a name or a YAML path) instead of the training one."""
    backbone: str | None = None
    """Evaluate with this backbone controller (env kwarg `backbone`) instead of the training one."""
    env_kwargs: list[str] = field(default_factory=list)
    """Further env kwarg overrides, key=value."""
    zero_action: bool = False
    """Also run the zero-action baseline (the backbone alone) and report the policy's gain over it."""
    suite: list[str] = field(default_factory=list)
    """Score on several scenarios into one markdown table (always with the zero-action baseline).
    Each item is a scenario name/path, or k=v[,k=v] env kwargs."""
    video: str | None = None
    """Record the policy's first episode to this file (.mp4; .gif if no mp4 writer is installed); not with --suite."""
    best: bool = False
    """Evaluate best/model.zip (EvalCallback's best) instead of the final model."""
    seed: int = DEFAULT_SEED
    """Episode i is reset with seed + i."""
    json_out: str | None = None
    """Where to write the JSON result (default: RUN_DIR/eval[_<overrides>].json or eval_suite.json)."""

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")
        if self.suite and self.video:
            raise ValueError("--video records one episode of one setting; it cannot be combined with --suite")


# ---- loading a run ------------------------------------------------------------------------------
def load_run_config(run_dir: str | Path) -> TrainConfig:
    """The resolved ``config.yml`` of a run, with its algorithm from ``args.yml`` (both written by
    agents.train before training starts)."""
    run_dir = Path(run_dir)
    algo = (yaml.safe_load((run_dir / "args.yml").read_text()) or {}).get("algo")
    if algo is None:
        raise ValueError(f"{run_dir / 'args.yml'}: no field 'algo'")
    configs = load_agent_file(run_dir / "config.yml", algo)
    if len(configs) != 1:
        raise ValueError(f"{run_dir / 'config.yml'}: expected exactly one env id entry, got {len(configs)}")
    (config,) = configs.values()
    return config


def warn_if_env_changed(run_dir: Path, env_id: str) -> bool:
    """Warn (stderr) when the env's package source differs from the one the run was trained on
    (``run.json``'s ``env_source.package_sha256``); True if so. Runs without that hash are not checked."""
    from agents.train import env_fingerprint

    run_json = run_dir / "run.json"
    saved = json.loads(run_json.read_text()).get("env_source") if run_json.is_file() else None
    if not saved or not saved.get("package_sha256"):
        return False
    now = env_fingerprint(env_id).get("package_sha256")
    if now == saved["package_sha256"]:
        return False
    print(f"[evaluate] WARNING: {saved['entry_point'].split(':')[0]} (its package) changed since this run was trained "
          f"(sha256 {saved['package_sha256'][:12]} -> {str(now)[:12]}); scores may not be comparable", file=sys.stderr)
    return True


@dataclass(frozen=True)
class LoadedRun:
    """A run directory's config and policy, loaded (and its env source checked) once."""

    run_dir: Path
    """The run directory written by agents.train."""
    config: TrainConfig
    """The run's resolved ``config.yml``."""
    files: Path
    """Where ``model.zip`` (and ``vecnormalize.pkl``) were read: the run directory or its ``best/``."""
    model: BaseAlgorithm
    """The policy, on the CPU."""


def load_run(run_dir: str | Path, best: bool = False) -> LoadedRun:
    """Load a run's config and model (``best/`` with ``best=True``); warns once if the env changed."""
    run_dir = Path(run_dir)
    config = load_run_config(run_dir)
    warn_if_env_changed(run_dir, config.env_id)
    files = run_dir / "best" if best else run_dir
    return LoadedRun(run_dir, config, files, ALGOS[config.algo].load(files / "model.zip", device="cpu"))


def make_eval_env(config: TrainConfig, stats_path: Path | None, render_mode: str | None = None):
    """One env (DummyVecEnv) with the run's VecNormalize statistics, frozen, rewards raw."""
    if config.normalize is not None and (stats_path is None or not stats_path.is_file()):
        raise FileNotFoundError(f"the run normalises observations but {stats_path} is missing")
    return make_vec_env(config, 1, DEFAULT_SEED, "dummy", training=False, stats_path=stats_path, render_mode=render_mode)


# ---- episodes -----------------------------------------------------------------------------------
@dataclass
class EpisodeStats:
    """Per-episode results of one arm."""

    returns: list[float] = field(default_factory=list)
    lengths: list[int] = field(default_factory=list)
    falls: list[bool] = field(default_factory=list)
    reward_terms: list[dict[str, float]] = field(default_factory=list)
    """Per-episode sums of ``info["reward_terms"]`` when the env reports them."""

    def summary(self) -> dict[str, Any]:
        r = np.asarray(self.returns, dtype=float)
        out: dict[str, Any] = {
            "episodes": len(r),
            "mean_return": float(r.mean()),
            "std_return": float(r.std()),
            "mean_length": float(np.mean(self.lengths)),
            "fall_rate": float(np.mean(self.falls)),
            "returns": [float(x) for x in r],
            "lengths": [int(x) for x in self.lengths],
        }
        if self.reward_terms and self.reward_terms[0]:
            keys = sorted(set().union(*self.reward_terms))
            out["mean_reward_terms"] = {k: float(np.mean([t.get(k, 0.0) for t in self.reward_terms])) for k in keys}
        return out


def fell(info: dict[str, Any]) -> bool:
    """Whether the episode that just ended (its VecEnv ``done`` is set) was a fall, i.e. ended by
    termination (see module docstring).

    SB3's VecEnvs report done = terminated or truncated and, in that step's ``info``,
    ``"TimeLimit.truncated"`` = truncated and not terminated; so a done episode without it set
    was terminated.
    """
    return not info.get("TimeLimit.truncated", False)


def run_episodes(venv, policy: Policy, episodes: int, seed: int, frames: list[np.ndarray] | None = None) -> EpisodeStats:
    """``episodes`` episodes of ``policy`` on a one-env VecEnv; episode i reset with ``seed + i``.

    With ``frames`` given, the first episode's rendered frames are appended to it.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    stats = EpisodeStats()
    for i in range(episodes):
        venv.seed(seed + i)
        obs = venv.reset()
        terms: dict[str, float] = defaultdict(float)
        record = frames is not None and i == 0
        if record:
            frames.append(venv.get_images()[0])
        while True:
            obs, _, dones, infos = venv.step(policy(obs))
            info = infos[0]
            for k, v in (info.get("reward_terms") or {}).items():
                terms[k] += float(v)
            if dones[0]:
                stats.returns.append(float(info["episode"]["r"]))
                stats.lengths.append(int(info["episode"]["l"]))
                stats.falls.append(fell(info))
                stats.reward_terms.append(dict(terms))
                break
            if record:
                frames.append(venv.get_images()[0])
    return stats


def zero_policy(action_space) -> Policy:
    """The all-zero action (clipped into the box): the residual that leaves the backbone alone."""
    zero = np.clip(np.zeros(action_space.shape, dtype=action_space.dtype), action_space.low, action_space.high)
    return lambda obs: np.repeat(zero[None], len(obs), axis=0)


def compare(policy: dict[str, Any], baseline: dict[str, Any]) -> dict[str, Any]:
    """Paired gain of the policy over the baseline (same episode seeds)."""
    diff = np.asarray(policy["returns"]) - np.asarray(baseline["returns"])
    n = len(diff)
    return {
        "mean_return": float(diff.mean()),
        "sem_return": float(diff.std(ddof=1) / np.sqrt(n)) if n > 1 else float("nan"),
        "fall_rate": policy["fall_rate"] - baseline["fall_rate"],
        "mean_length": policy["mean_length"] - baseline["mean_length"],
    }


# ---- one run, one setting -----------------------------------------------------------------------
def evaluate_run(run_dir: str | Path, episodes: int = 10, env_overrides: dict[str, Any] | None = None, zero_action: bool = False,
                 seed: int = DEFAULT_SEED, video: str | Path | None = None, best: bool = False) -> dict[str, Any]:
    """Score a saved run's policy (and optionally the zero-action backbone) on ``episodes`` episodes."""
    return evaluate_loaded(load_run(run_dir, best), episodes, env_overrides, zero_action, seed, video)


def evaluate_loaded(run: LoadedRun, episodes: int = 10, env_overrides: dict[str, Any] | None = None, zero_action: bool = False,
                    seed: int = DEFAULT_SEED, video: str | Path | None = None) -> dict[str, Any]:
    """:func:`evaluate_run` on an already loaded run, with the env kwargs ``env_overrides`` applied."""
    config, files, model = run.config, run.files, run.model
    if env_overrides:
        config = config.replace(env_kwargs={**config.env_kwargs, **env_overrides})
    stats_path = files / "vecnormalize.pkl" if config.normalize is not None else None

    frames: list[np.ndarray] | None = [] if video else None
    venv = make_eval_env(config, stats_path, render_mode="rgb_array" if video else None)
    try:
        policy_stats = run_episodes(venv, lambda obs: model.predict(obs, deterministic=True)[0], episodes, seed, frames)
        baseline_stats = run_episodes(venv, zero_policy(venv.action_space), episodes, seed) if zero_action else None
        fps = venv.get_attr("metadata")[0].get("render_fps", 30)
    finally:
        venv.close()

    result: dict[str, Any] = {
        "run_dir": str(run.run_dir),
        "model": str(files / "model.zip"),
        "algo": config.algo,
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "episodes": episodes,
        "seed": seed,
        "policy": policy_stats.summary(),
    }
    if baseline_stats is not None:
        result["zero_action"] = baseline_stats.summary()
        result["gain"] = compare(result["policy"], result["zero_action"])
    if video:
        result["video"] = str(write_video(frames or [], Path(video), fps))
    return result


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> Path:
    """Write frames with imageio; falls back to a GIF when no mp4 writer (imageio-ffmpeg/pyav) is installed."""
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() != ".gif":
        if any(has_module(m) for m in ("imageio_ffmpeg", "av")):
            imageio.mimsave(path, frames, fps=fps)
            return path
        path = path.with_suffix(".gif")
        print(f"[evaluate] no mp4 writer (pip install imageio-ffmpeg); writing {path} instead", file=sys.stderr)
    imageio.mimsave(path, frames, duration=1000.0 / fps, loop=0)
    return path


# ---- a suite of settings ------------------------------------------------------------------------
def suite_variants(items: list[str]) -> dict[str, dict[str, Any]]:
    """``["default", "hard", "robot=jvrc1,scenario=paper"]`` -> label -> env kwarg overrides.

    A plain item is a scenario (name or path); an item with ``=`` is comma-separated key=value.
    """
    variants: dict[str, dict[str, Any]] = {}
    for item in items:
        variants[item] = parse_overrides(item.split(",")) if "=" in item else {"scenario": item}
    return variants


def evaluate_suite(run_dir: str | Path, variants: dict[str, dict[str, Any]], episodes: int = 10, seed: int = DEFAULT_SEED,
                   best: bool = False) -> tuple[dict[str, Any], str]:
    """Policy vs zero-action backbone on each variant: (results by label, markdown table).

    The run is loaded (and its env source checked) once for all variants.
    """
    run = load_run(run_dir, best)
    results = {label: evaluate_loaded(run, episodes, overrides, zero_action=True, seed=seed)
               for label, overrides in variants.items()}
    return results, markdown_table(results)


def markdown_table(results: dict[str, dict[str, Any]]) -> str:
    """One row per setting: returns (mean ± std), paired gain (± sem), fall rates, lengths."""
    lines = [
        "| setting | policy return | zero-action return | gain (± sem) | policy falls | zero-action falls | policy length | zero-action length |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for label, r in results.items():
        p, z, g = r["policy"], r["zero_action"], r["gain"]
        lines.append(
            f"| {label} | {p['mean_return']:.2f} ± {p['std_return']:.2f} | {z['mean_return']:.2f} ± {z['std_return']:.2f} "
            f"| {g['mean_return']:+.2f} ± {g['sem_return']:.2f} | {p['fall_rate']:.0%} | {z['fall_rate']:.0%} "
            f"| {p['mean_length']:.0f} | {z['mean_length']:.0f} |"
        )
    n = next(iter(results.values()))["episodes"] if results else 0
    return "\n".join(lines) + f"\n\n{n} deterministic episodes per cell; episode i of both arms reset with the same seed.\n"


def format_summary(name: str, s: dict[str, Any]) -> str:
    return (f"{name:<12} return {s['mean_return']:.2f} ± {s['std_return']:.2f} | length {s['mean_length']:.1f} "
            f"| fall rate {s['fall_rate']:.0%} ({s['episodes']} episodes)")


def _label(overrides: dict[str, Any]) -> str:
    """File-name part naming env kwarg overrides, e.g. ``{"g": 9.5, "scenario": "s/hard.yaml"}`` ->
    ``g=9.5,scenario=hard``.

    A value that is a YAML file path stands for its stem, any other value for its ``str``. Every
    character of a key or value other than letters, digits and ``_.-~`` is percent-encoded (``=``
    and ``,`` included), so the label is a safe file name and distinct overrides get distinct labels.
    """
    def part(value: Any) -> str:
        text = str(value)
        return quote(Path(text).stem if text.endswith((".yaml", ".yml")) else text, safe="")

    return ",".join(f"{part(k)}={part(v)}" for k, v in overrides.items())


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = parse_args(Args, argv)
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must precede the first mujoco import
    run_dir = Path(args.run_dir)
    overrides = parse_overrides(args.env_kwargs)
    if args.scenario is not None:
        overrides["scenario"] = args.scenario
    if args.backbone is not None:
        overrides["backbone"] = args.backbone

    if args.suite:
        variants = {label: {**overrides, **v} for label, v in suite_variants(args.suite).items()}
        results, table = evaluate_suite(run_dir, variants, args.episodes, args.seed, args.best)
        print(table)
        out = write_json(Path(args.json_out) if args.json_out else run_dir / "eval_suite.json", results)
        out.with_suffix(".md").write_text(table)
        print(f"[evaluate] wrote {out} and {out.with_suffix('.md')}")
        return results

    result = evaluate_run(run_dir, args.episodes, overrides, args.zero_action, args.seed, args.video, args.best)
    print(f"[evaluate] {result['model']} on {result['env_id']} {result['env_kwargs']}")
    print(format_summary("policy", result["policy"]))
    if "zero_action" in result:
        g = result["gain"]
        print(format_summary("zero-action", result["zero_action"]))
        print(f"{'gain':<12} return {g['mean_return']:+.2f} ± {g['sem_return']:.2f} (paired sem) | fall rate {g['fall_rate']:+.0%}")
    default = run_dir / (f"eval_{_label(overrides)}.json" if overrides else "eval.json")
    out = write_json(Path(args.json_out) if args.json_out else default, result)
    print(f"[evaluate] wrote {out}" + (f"; video {result['video']}" if "video" in result else ""))
    return result


if __name__ == "__main__":
    main()
