"""Evaluate a saved run: deterministic episodes of the policy, optionally against the zero-action
backbone, on one scenario or on a suite of them.

    python -m agents.evaluate RUN_DIR [--episodes N] [--scenario NAME] [--backbone NAME]
                              [--env-kwargs k=v ...] [--zero-action] [--video] [--out DIR]
    python -m agents.evaluate RUN_DIR --suite default paper hard      # one markdown table

Results go to ``--out`` (default: a new folder ``runs/eval/<run name>[-best]-<time>/``):
``eval.json`` (and ``video.mp4`` with ``--video``), or ``eval_suite.json`` and ``eval_suite.md``
for a suite. Nothing is ever written into the run folder (an ``--out`` inside it is refused).

The policy is ``RUN_DIR/model.zip`` (``--best``: the best policy of the periodic evaluations);
its observations are normalised with the ``vecnormalize.pkl`` beside it, loaded with
``training=False, norm_reward=False`` (frozen statistics, raw rewards). Both files are pickles:
evaluate run folders only from a trusted source (see :mod:`agents.runs`). Before the episodes the
env's behavioural fingerprint is compared with the one the run was trained on
(:mod:`agents.fingerprint`; a warning if it differs). Returns and lengths are the raw ones
``Monitor`` records. Episode ``i`` of every arm (policy, zero action) is reset with seed
``seed + i``, so the two arms face the same initial states and disturbances and their
difference is a paired one.

A fall is an episode that ended by termination, not by the time limit (:func:`agents.episodes.fell`).
The zero-action arm sends the all-zero residual, i.e. the backbone controller alone: the
policy's gain over it is what learning added.

Per arm the summary holds the return, the falls, the posture RMS (``posture_rms``, rad, where
the env reports ``info["posture_error"]``) and the action's smoothness, measured on the actions
the env received (clipped into the box), per episode then averaged (:mod:`agents.smoothness`):
``chatter``, the mean ``|a_t - a_{t-1}|`` (action units), ``high_freq_power``, the share
of the action power above 5 Hz at the policy rate ``1 / env.dt``, and ``high_freq_rms``, the RMS
of the actions' part above 5 Hz (action units: the size of that motion). ``gain`` holds their
differences, policy minus baseline, and ``posture_rms_ratio``.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from propgc_env.atomic import replacing, write_text
from agents.cli import parse_args
from agents.config import TrainConfig, parse_overrides
from agents.envs import check_env_kwargs, make_vec_env
from agents.episodes import EpisodeTracker
from agents.extras import missing
from agents.fingerprint import check_run_env
from agents.jsonio import write_json
from agents.runs import (
    CHECKPOINTS,
    MODEL,
    RUN_JSON,
    VECNORMALIZE,
    RunError,
    best_policy,
    latest_policy,
    load_model,
    load_run_config,
    read_json,
)
from agents.smoothness import HIGH_FREQ_HZ, chatter, high_freq_power, high_freq_rms

Policy = Callable[[np.ndarray], np.ndarray]
"""Batched observation ``(n_envs, *obs_shape)`` -> batched action ``(n_envs, *act_shape)``."""

DEFAULT_SEED = 20_000
"""Base reset seed of evaluation episodes (distinct from training seeds)."""

EVAL_ROOT = Path("runs") / "eval"
"""Where the default ``--out`` folders are made (relative to the working directory)."""


@dataclass
class Args:
    """Evaluate a trained run folder (model.zip + vecnormalize.pkl + config.yml); writes only to --out."""

    run_dir: str = field(default="", metadata={"positional": True})
    """Run folder written by agents.train (its files are pickles: trusted sources only)."""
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
    baseline_env_kwargs: list[str] = field(default_factory=list)
    """Env kwargs of the zero-action baseline only, key=value, on top of the evaluated ones: e.g.
    posture_integral=null for a policy whose action holds a built-in law, so that the baseline
    is the backbone alone and not the law (the same episodes)."""
    video: bool = False
    """Record the policy's first episode to OUT/video.mp4 (rendered off-screen, MUJOCO_GL=egl); not with --suite."""
    video_beside_backbone: bool = False
    """With --video: the same seeded episode under the backbone alone (zero action) rendered beside the
    policy's (left: policy, right: backbone alone), so the video shows what the policy changed."""
    best: bool = False
    """Evaluate the best policy of the periodic evaluations (best/) instead of the final model."""
    seed: int = DEFAULT_SEED
    """Episode i is reset with seed + i."""
    out: str | None = None
    """Folder for the results (default: runs/eval/<run name>[-best]-<time>); never the run folder or inside it."""
    torch_threads: int = 1
    """torch.set_num_threads, as in training (0: torch's default)."""
    vec: str = field(default="dummy", metadata={"choices": ("dummy", "batched")})
    """The one-env VecEnv of the episodes: DummyVecEnv over a Monitor-wrapped env, or the batched
    env's SB3 adapter (agents.vec, one world); the same episodes either way."""

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")
        if self.suite and self.video:
            raise ValueError("--video records one episode of one setting; it cannot be combined with --suite")
        if self.video_beside_backbone and not self.video:
            raise ValueError("--video-beside-backbone needs --video")
        if self.baseline_env_kwargs and not (self.zero_action or self.suite):
            raise ValueError("--baseline-env-kwargs sets the zero-action baseline: it needs --zero-action or --suite")


# ---- loading a run ------------------------------------------------------------------------------
@dataclass(frozen=True)
class LoadedRun:
    """A run folder's config and policy, loaded (and its env checked) once."""

    run_dir: Path
    """The run folder written by agents.train."""
    config: TrainConfig
    """The run's resolved ``config.yml``."""
    files: Path
    """Where ``model.zip`` (and ``vecnormalize.pkl``) were read: the run folder or its best policy's folder."""
    model: BaseAlgorithm
    """The policy, on the CPU."""
    env_fingerprint: str
    """The env check against ``run.json``: "same", "changed", "unknown" (no fingerprint saved) or "not checked"."""


def load_run(run_dir: str | Path, best: bool = False, check_env: bool = True) -> LoadedRun:
    """Load a run's config and model (its best policy with ``best=True``), then compare the env's
    fingerprint with the saved one (``check_env``; one warning if it differs). ``RunError``
    naming the file that is missing or unreadable; for an unfinished run, saying how to finish it."""
    run_dir = Path(run_dir)
    config = load_run_config(run_dir)
    record = read_json(run_dir / RUN_JSON)
    files = best_policy(run_dir) if best else run_dir
    checkpoint = latest_policy(run_dir / CHECKPOINTS)
    if not (files / MODEL).is_file() and checkpoint is not None:
        raise RunError(f"{files / MODEL}: missing; the run has not finished (latest checkpoint: {checkpoint}): "
                       f"finish it with python -m agents.train --resume {run_dir}")
    model = load_model(files / MODEL, config.algo)
    env = check_run_env(run_dir, record, config.env_id, config.env_kwargs) if check_env else "not checked"
    return LoadedRun(run_dir, config, files, model, env)


def make_eval_env(config: TrainConfig, files: Path | None, render_mode: str | None = None, vec: str = "dummy"):
    """One env (``vec``: DummyVecEnv or the batched env's adapter) with the VecNormalize statistics
    in ``files`` (when the run normalises; None: fresh ones, for an arm that ignores its
    observations), frozen, rewards raw."""
    stats = files / VECNORMALIZE if config.normalize is not None and files is not None else None
    return make_vec_env(config, 1, DEFAULT_SEED, vec, training=False, stats_path=stats, render_mode=render_mode)


# ---- episodes -----------------------------------------------------------------------------------
@dataclass
class EpisodeStats:
    """Per-episode results of one arm."""

    returns: list[float] = field(default_factory=list)
    lengths: list[int] = field(default_factory=list)
    falls: list[bool] = field(default_factory=list)
    reward_terms: list[dict[str, float]] = field(default_factory=list)
    """Per-episode sums of ``info["reward_terms"]`` when the env reports them."""
    posture_rms: list[float] = field(default_factory=list)
    """Per-episode RMS over the steps of ``info["posture_error"]`` (rad) when the env reports it."""
    chatter: list[float] = field(default_factory=list)
    """Per-episode mean ``|a_t - a_{t-1}|`` of the actions the env received (action units,
    :func:`agents.smoothness.chatter`)."""
    high_freq_power: list[float] = field(default_factory=list)
    """Per-episode fraction of those actions' power above 5 Hz (:func:`agents.smoothness.high_freq_power`;
    NaN for an episode of fewer than 4 steps)."""
    high_freq_rms: list[float] = field(default_factory=list)
    """Per-episode RMS of those actions' part above 5 Hz (action units, :func:`agents.smoothness.high_freq_rms`;
    NaN for an episode of fewer than 4 steps)."""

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
            "falls": [bool(x) for x in self.falls],
        }
        if self.reward_terms and self.reward_terms[0]:
            keys = sorted(set().union(*self.reward_terms))
            out["mean_reward_terms"] = {k: float(np.mean([t.get(k, 0.0) for t in self.reward_terms])) for k in keys}
        if self.posture_rms:
            out["posture_rms"] = float(np.mean(self.posture_rms))
        if self.chatter:
            out["chatter"] = float(np.mean(self.chatter))
            for key in ("high_freq_power", "high_freq_rms"):
                hf = np.asarray(getattr(self, key), dtype=float)
                # the mean over the episodes long enough for a spectrum (NaN if none is)
                out[key] = float(hf[~np.isnan(hf)].mean()) if (~np.isnan(hf)).any() else float("nan")
        return out


def run_episodes(venv, policy: Policy, episodes: int, seed: int, frames: list[np.ndarray] | None = None) -> EpisodeStats:
    """``episodes`` episodes of ``policy`` on a one-env VecEnv; episode i reset with ``seed + i``.

    With a ``Box`` action space the policy's actions are clipped into the box before the env
    receives them, and each episode's chatter and power above 5 Hz are measured on what it
    received, at the policy rate ``1 / env.dt`` (NaN power for an env without ``dt``); other
    action spaces are passed through unmeasured. With ``frames`` given, the first episode's
    rendered frames are appended to it.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    stats = EpisodeStats()
    box = isinstance(venv.action_space, gym.spaces.Box)
    rate_hz = policy_rate(venv) if box else float("nan")
    for i in range(episodes):
        venv.seed(seed + i)
        obs = venv.reset()
        tracker = EpisodeTracker(1)
        posture_sq, steps = 0.0, 0
        actions = []
        record = frames is not None and i == 0
        if record:
            frames.append(venv.get_images()[0])
        while True:
            action = policy(obs)
            if box:
                action = np.clip(action, venv.action_space.low, venv.action_space.high)
                actions.append(np.array(action[0], dtype=float))
            obs, _, dones, infos = venv.step(action)
            if "posture_error" in infos[0]:
                posture_sq += infos[0]["posture_error"] ** 2
                steps += 1
            ended = tracker.step(infos, dones)
            if ended:
                (terms, fall), info = ended[0], infos[0]
                stats.returns.append(float(info["episode"]["r"]))
                stats.lengths.append(int(info["episode"]["l"]))
                stats.falls.append(fall)
                stats.reward_terms.append(terms)
                if steps:
                    stats.posture_rms.append(float(np.sqrt(posture_sq / steps)))
                if box:
                    sent = np.asarray(actions)
                    stats.chatter.append(chatter(sent))
                    stats.high_freq_power.append(high_freq_power(sent, rate_hz) if rate_hz > 0 else float("nan"))
                    stats.high_freq_rms.append(high_freq_rms(sent, rate_hz) if rate_hz > 0 else float("nan"))
                break
            if record:
                frames.append(venv.get_images()[0])
    return stats


def policy_rate(venv) -> float:
    """The env's policy rate ``1 / env.dt`` (Hz); NaN when the env has no ``dt``."""
    try:
        return 1.0 / float(venv.get_attr("dt")[0])
    except AttributeError:
        return float("nan")


def zero_policy(action_space) -> Policy:
    """The all-zero action (clipped into the box): the residual that leaves the backbone alone."""
    zero = np.clip(np.zeros(action_space.shape, dtype=action_space.dtype), action_space.low, action_space.high)
    return lambda obs: np.repeat(zero[None], len(obs), axis=0)


def compare(policy: dict[str, Any], baseline: dict[str, Any]) -> dict[str, Any]:
    """Paired gain of the policy over the baseline (same episode seeds): differences, policy minus
    baseline, of the return (with its paired sem), fall rate and length; and, where both arms
    report them, of the posture RMS, the chatter and the power above 5 Hz (with
    ``posture_rms_ratio``, policy over baseline, NaN for a baseline of 0)."""
    diff = np.asarray(policy["returns"]) - np.asarray(baseline["returns"])
    n = len(diff)
    out = {
        "mean_return": float(diff.mean()),
        "sem_return": float(diff.std(ddof=1) / np.sqrt(n)) if n > 1 else float("nan"),
        "fall_rate": policy["fall_rate"] - baseline["fall_rate"],
        "mean_length": policy["mean_length"] - baseline["mean_length"],
    }
    for key in ("posture_rms", "chatter", "high_freq_power", "high_freq_rms"):
        if key in policy and key in baseline:
            out[key] = float(policy[key] - baseline[key])
    if "posture_rms" in out:
        out["posture_rms_ratio"] = (float(policy["posture_rms"] / baseline["posture_rms"]) if baseline["posture_rms"]
                                    else float("nan"))
    return out


# ---- one run, one setting -----------------------------------------------------------------------
def evaluate_run(run_dir: str | Path, episodes: int = 10, env_overrides: dict[str, Any] | None = None,
                 zero_action: bool = False, seed: int = DEFAULT_SEED, video: Path | None = None, best: bool = False,
                 check_env: bool = True, vec: str = "dummy", beside_backbone: bool = False,
                 baseline_overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Score a saved run's policy (and optionally the zero-action backbone) on ``episodes`` episodes;
    with ``video``, the policy's first episode is written to that file (with ``beside_backbone``, the
    same seeded episode under the zero action to its right); ``vec`` as :func:`make_eval_env`'s;
    ``baseline_overrides``: env kwargs of the zero-action arm only (:func:`evaluate_loaded`)."""
    return evaluate_loaded(load_run(run_dir, best, check_env), episodes, env_overrides, zero_action, seed, video, vec,
                           beside_backbone, baseline_overrides)


def evaluate_loaded(run: LoadedRun, episodes: int = 10, env_overrides: dict[str, Any] | None = None, zero_action: bool = False,
                    seed: int = DEFAULT_SEED, video: Path | None = None, vec: str = "dummy",
                    beside_backbone: bool = False, baseline_overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """:func:`evaluate_run` on an already loaded run, with the env kwargs ``env_overrides`` applied;
    the zero-action arm (baseline and video) runs with ``baseline_overrides`` on top, in an env of
    its own when they are given (the same episode seeds)."""
    config, files, model = run.config, run.files, run.model
    if env_overrides:
        config = config.replace(env_kwargs={**config.env_kwargs, **env_overrides})
    frames: list[np.ndarray] | None = [] if video else None
    render_mode = "rgb_array" if video else None
    venv = make_eval_env(config, files, render_mode=render_mode, vec=vec)
    # the zero action reads no observation: its env needs no statistics (its observation may differ)
    alone_venv = (make_eval_env(config.replace(env_kwargs={**config.env_kwargs, **baseline_overrides}), None,
                                render_mode=render_mode, vec=vec) if baseline_overrides else venv)
    try:
        policy_stats = run_episodes(venv, lambda obs: model.predict(obs, deterministic=True)[0], episodes, seed, frames)
        zero = zero_policy(alone_venv.action_space)
        baseline_stats = run_episodes(alone_venv, zero, episodes, seed) if zero_action else None
        if video and beside_backbone:
            alone: list[np.ndarray] = []
            run_episodes(alone_venv, zero, 1, seed, alone)
            frames = side_by_side(frames or [], alone)
        fps = venv.get_attr("metadata")[0].get("render_fps", 30)
    finally:
        venv.close()
        if alone_venv is not venv:
            alone_venv.close()

    result: dict[str, Any] = {
        "run_dir": str(run.run_dir),
        "model": str(files / MODEL),
        "algo": config.algo,
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "env_fingerprint": run.env_fingerprint,
        "episodes": episodes,
        "seed": seed,
        "policy": policy_stats.summary(),
    }
    if baseline_overrides:
        result["baseline_env_kwargs"] = dict(baseline_overrides)
    if baseline_stats is not None:
        result["zero_action"] = baseline_stats.summary()
        result["gain"] = compare(result["policy"], result["zero_action"])
    if video:
        result["video"] = str(write_video(frames or [], Path(video), fps))
    return result


def side_by_side(left: list[np.ndarray], right: list[np.ndarray]) -> list[np.ndarray]:
    """Frames of two episodes (H, W, 3 each, the same H) side by side; the shorter episode (one
    that fell sooner) holds its last frame to the end of the longer."""
    if not left or not right:
        return list(left or right)
    if left[0].shape[0] != right[0].shape[0]:
        raise ValueError(f"side by side needs frames of one height, got {left[0].shape[0]} and {right[0].shape[0]} px")
    n = max(len(left), len(right))
    return [np.concatenate([left[min(i, len(left) - 1)], right[min(i, len(right) - 1)]], axis=1) for i in range(n)]


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> Path:
    """Write frames atomically with imageio: mp4 through imageio-ffmpeg (in the train extra), a GIF
    (``path`` with the suffix .gif) when it is not installed; returns the path written."""
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() != ".gif":
        message = missing("mp4")
        if message is None:
            with replacing(path) as tmp:
                imageio.mimsave(tmp, frames, fps=fps)
            return path
        path = path.with_suffix(".gif")
        print(f"[evaluate] {message}: {path}", file=sys.stderr)
    with replacing(path) as tmp:
        imageio.mimsave(tmp, frames, duration=1000.0 / fps, loop=0)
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
                   best: bool = False, vec: str = "dummy",
                   baseline_overrides: dict[str, Any] | None = None) -> tuple[dict[str, Any], str]:
    """Policy vs zero-action backbone on each variant: (results by label, markdown table);
    ``baseline_overrides`` as :func:`evaluate_loaded`'s.

    The run is loaded (and its env checked) once for all variants, and every variant's kwarg
    names are checked before the first episode.
    """
    run = load_run(run_dir, best)
    for overrides in variants.values():
        check_env_kwargs(run.config.env_id, {**run.config.env_kwargs, **overrides})
        if baseline_overrides:
            check_env_kwargs(run.config.env_id, {**run.config.env_kwargs, **overrides, **baseline_overrides})
    results = {label: evaluate_loaded(run, episodes, overrides, zero_action=True, seed=seed, vec=vec,
                                      baseline_overrides=baseline_overrides)
               for label, overrides in variants.items()}
    return results, markdown_table(results)


SMOOTHNESS = (("posture_rms", "posture RMS (rad)", "{:.4f}"), ("chatter", "chatter", "{:.3f}"),
              ("high_freq_power", f"power > {HIGH_FREQ_HZ:g} Hz", "{:.0%}"),
              ("high_freq_rms", f"RMS > {HIGH_FREQ_HZ:g} Hz", "{:.4f}"))
"""Per-arm summary keys shown after the returns and falls: (key, label, format)."""


def _cell(summary: dict[str, Any], key: str, fmt: str) -> str:
    """``summary[key]`` formatted; "n/a" where the arm does not report it (or it is NaN)."""
    value = summary.get(key)
    return "n/a" if value is None or value != value else fmt.format(value)


def markdown_table(results: dict[str, dict[str, Any]]) -> str:
    """One row per setting: returns (mean ± std), paired gain (± sem), fall rates, lengths; then
    per arm the posture RMS, the chatter and the share of the action power above 5 Hz."""
    extra = [f"{arm} {label}" for _, label, _ in SMOOTHNESS for arm in ("policy", "zero-action")]
    lines = [
        "| setting | policy return | zero-action return | gain (± sem) | policy falls | zero-action falls "
        "| policy length | zero-action length | "
        + " | ".join(extra) + " |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | " + " | ".join("---" for _ in extra) + " |",
    ]
    for label, r in results.items():
        p, z, g = r["policy"], r["zero_action"], r["gain"]
        lines.append(
            f"| {label} | {p['mean_return']:.2f} ± {p['std_return']:.2f} | {z['mean_return']:.2f} ± {z['std_return']:.2f} "
            f"| {g['mean_return']:+.2f} ± {g['sem_return']:.2f} | {p['fall_rate']:.0%} | {z['fall_rate']:.0%} "
            f"| {p['mean_length']:.0f} | {z['mean_length']:.0f} | "
            + " | ".join(_cell(arm, key, fmt) for key, _, fmt in SMOOTHNESS for arm in (p, z)) + " |"
        )
    n = next(iter(results.values()))["episodes"] if results else 0
    return "\n".join(lines) + (f"\n\n{n} deterministic episodes per cell; episode i of both arms reset with the same seed. "
                               "Chatter: mean |a_t - a_{t-1}| of the actions the env received (action units); "
                               f"power > {HIGH_FREQ_HZ:g} Hz: the share of their power above it at the policy rate.\n")


def format_summary(name: str, s: dict[str, Any]) -> str:
    extra = "".join(f" | {label} {_cell(s, key, fmt)}" for key, label, fmt in SMOOTHNESS if key in s)
    return (f"{name:<12} return {s['mean_return']:.2f} ± {s['std_return']:.2f} | length {s['mean_length']:.1f} "
            f"| fall rate {s['fall_rate']:.0%}{extra} ({s['episodes']} episodes)")


def print_result(result: dict[str, Any], prefix: str = "[evaluate]") -> None:
    """The result of one setting on stdout: a header line, the policy, the zero-action arm and the gain."""
    print(f"{prefix} {result['model']} on {result['env_id']} {result['env_kwargs']}")
    print(format_summary("policy", result["policy"]))
    if "zero_action" in result:
        g = result["gain"]
        print(format_summary("zero-action", result["zero_action"]))
        extra = f" | posture RMS x{g['posture_rms_ratio']:.2f}" if "posture_rms_ratio" in g else ""
        extra += f" | chatter {g['chatter']:+.3f}" if "chatter" in g else ""
        print(f"{'gain':<12} return {g['mean_return']:+.2f} ± {g['sem_return']:.2f} (paired sem) "
              f"| fall rate {g['fall_rate']:+.0%}{extra}", flush=True)


# ---- where results go ---------------------------------------------------------------------------
def output_dir(args: Args) -> Path:
    """``--out``, or a new folder under ``runs/eval/``; ``RunError`` if it is the run folder or inside it."""
    run_dir = Path(args.run_dir).resolve()
    if args.out is not None:
        out = Path(args.out)
    else:
        stem = EVAL_ROOT / f"{run_dir.name}{'-best' if args.best else ''}-{time.strftime('%Y%m%d-%H%M%S')}"
        out, n = stem, 1
        while out.exists():
            n += 1
            out = stem.with_name(f"{stem.name}-{n}")
    if out.resolve() == run_dir or run_dir in out.resolve().parents:
        raise RunError(f"--out {out}: inside the run folder {args.run_dir}; evaluation never writes into a run folder "
                       "(give --out elsewhere)")
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = parse_args(Args, argv)
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must precede the first mujoco import
    try:
        return _evaluate(args)
    except (RunError, OSError) as e:  # a run folder, an option, an output folder
        print(f"agents.evaluate: error: {e}", file=sys.stderr)
        sys.exit(2)


def _evaluate(args: Args) -> dict[str, Any]:
    import torch

    if args.torch_threads > 0:
        torch.set_num_threads(args.torch_threads)
    out = output_dir(args)
    try:
        overrides = parse_overrides(args.env_kwargs)
        variants = suite_variants(args.suite)
        baseline = parse_overrides(args.baseline_env_kwargs)
    except ValueError as e:
        raise RunError(f"--env-kwargs / --suite / --baseline-env-kwargs: {e}") from e
    if args.scenario is not None:
        overrides["scenario"] = args.scenario
    if args.backbone is not None:
        overrides["backbone"] = args.backbone

    if args.suite:
        results, table = evaluate_suite(args.run_dir, {label: {**overrides, **v} for label, v in variants.items()},
                                        args.episodes, args.seed, args.best, args.vec, baseline or None)
        print(table)
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "eval_suite.json", results)
        write_text(out / "eval_suite.md", table)
        print(f"[evaluate] wrote {out / 'eval_suite.json'} and {out / 'eval_suite.md'}")
        return results

    result = evaluate_run(args.run_dir, args.episodes, overrides, args.zero_action, args.seed,
                          out / "video.mp4" if args.video else None, args.best, vec=args.vec,
                          beside_backbone=args.video_beside_backbone, baseline_overrides=baseline or None)
    print_result(result)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "eval.json", result)
    print(f"[evaluate] wrote {out / 'eval.json'}" + (f"; video {result['video']}" if "video" in result else ""))
    return result


if __name__ == "__main__":
    main()
