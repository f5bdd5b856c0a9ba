"""Train a Stable-Baselines3 agent from ``configs/agents/<algo>.yml`` (CleanRL-style script).

    python -m agents.train --algo ppo --env-id propgc_env/HumanoidBalance-v0 --seed 0 \
        --n-timesteps 200000 --env-kwargs robot=hrp4_class scenario=default --out runs/ppo_hrp4

The run directory ``--out`` ends up holding everything needed to evaluate or reproduce the run:

    model.zip          the final policy (``ALGOS[algo].load``)
    vecnormalize.pkl   VecNormalize statistics of the final policy (EvalCallback does not save them)
    config.yml         the resolved TrainConfig (overrides applied), loadable by agents.config
    args.yml           the command-line Args
    run.json           algo, env id, seed, git commit, versions, timesteps, wall time, steps/s,
                       final evaluation (policy vs the zero-action backbone)
    evaluations.npz    EvalCallback's periodic scores; progress.csv: SB3's training log
    best/              the best periodic-eval policy, with its own vecnormalize.pkl

Evaluate with ``python -m agents.evaluate RUN_DIR``.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np
import torch
import yaml
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from agents.cli import parse_args
from agents.config import TrainConfig, config_path, load_train_config, parse_overrides
from agents.jsonio import write_json

ALGOS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}
"""SB3 class of each ``--algo`` name."""

EVAL_SEED_OFFSET = 10_000
"""Eval envs are seeded ``seed + EVAL_SEED_OFFSET`` so they never replay a training episode."""


@dataclass
class Args:
    """Train an SB3 agent on a Gymnasium env with hyperparameters from configs/agents/<algo>.yml."""

    algo: str = field(default="ppo", metadata={"choices": tuple(ALGOS)})
    """RL algorithm; selects the SB3 class and the default hyperparameter file."""
    env_id: str = "propgc_env/HumanoidBalance-v0"
    """Gymnasium env id; the entry looked up in the hyperparameter file."""
    config: str | None = None
    """Hyperparameter YAML file (default: configs/agents/<algo>.yml)."""
    seed: int = 0
    """Seed of every generator (python, numpy, torch, envs, action spaces)."""
    n_timesteps: int | None = None
    """Override the config's total env steps."""
    env_kwargs: list[str] = field(default_factory=list)
    """Overrides of the config's env_kwargs, as key=value (values read as YAML: 1, 0.5, true, [1, 2])."""
    out: str | None = None
    """Run directory (default: runs/<algo>_<env>_s<seed>_<time>)."""
    vec: str = field(default="subproc", metadata={"choices": ("subproc", "dummy")})
    """Vectorised env: SubprocVecEnv (one process per env) or DummyVecEnv (in-process)."""
    eval_freq: int = 10_000
    """Evaluate (deterministic policy, separate env) every this many env steps; <= 0 disables."""
    n_eval_episodes: int = 5
    """Episodes per periodic evaluation (>= 1)."""
    final_eval_episodes: int = 10
    """Episodes of the final evaluation of the saved run (policy and zero-action backbone); 0 skips it."""
    progress_bar: bool = True
    """Show SB3's tqdm/rich progress bar."""
    torch_threads: int = 1
    """torch.set_num_threads; 1 leaves the cores to the env subprocesses (0: torch's default)."""
    device: str = "cpu"
    """Torch device of the policy."""
    verbose: int = 1
    """SB3 verbosity (1: log table each rollout, including time/fps)."""

    def __post_init__(self) -> None:
        if self.n_eval_episodes < 1:
            raise ValueError(f"--n-eval-episodes must be >= 1, got {self.n_eval_episodes}")
        if self.final_eval_episodes < 0:
            raise ValueError(f"--final-eval-episodes must be >= 0 (0 skips the final evaluation), got {self.final_eval_episodes}")


def make_env(env_id: str, rank: int, seed: int, env_kwargs: dict[str, Any], render_mode: str | None = None) -> Callable[[], gym.Env]:
    """A thunk building env number ``rank``: ``gym.make`` -> ``Monitor``.

    ``Monitor`` sits directly on the env so ``info["episode"]`` holds the raw return and length
    (before ``VecNormalize`` scales rewards). The env itself is seeded at its first reset through
    ``VecEnv.seed`` (see :func:`seed_everything`); its action space is seeded here.
    """

    def thunk() -> gym.Env:
        import propgc_env  # noqa: F401  registers propgc_env/* ids; the thunk may run in a fresh subprocess

        kwargs = dict(env_kwargs)
        if render_mode is not None:
            kwargs["render_mode"] = render_mode
        env = gym.make(env_id, **kwargs)
        env = Monitor(env)
        env.action_space.seed(seed + rank)
        return env

    return thunk


def make_vec_env(config: TrainConfig, n_envs: int, seed: int, vec: str = "dummy", training: bool = True,
                 stats_path: str | Path | None = None, render_mode: str | None = None) -> VecEnv:
    """``n_envs`` copies of the config's env in a DummyVecEnv/SubprocVecEnv, wrapped in VecNormalize
    when the config normalises.

    ``training=False`` freezes the statistics and returns raw rewards (``norm_reward=False``), as an
    evaluation env must. ``stats_path`` loads saved statistics (``vecnormalize.pkl``).
    """
    fns = [make_env(config.env_id, i, seed, config.env_kwargs, render_mode) for i in range(n_envs)]
    venv: VecEnv = SubprocVecEnv(fns) if vec == "subproc" and n_envs > 1 else DummyVecEnv(fns)
    if config.normalize is None:
        return venv
    if stats_path is not None:
        venv = VecNormalize.load(str(stats_path), venv)
    else:
        n = config.normalize
        venv = VecNormalize(venv, norm_obs=n.norm_obs, norm_reward=n.norm_reward, clip_obs=n.clip_obs,
                            clip_reward=n.clip_reward, gamma=config.hyperparams.gamma)
    if not training:
        venv.training = False
        venv.norm_reward = False
    return venv


def seed_everything(seed: int, train_env: VecEnv, eval_env: VecEnv | None = None) -> None:
    """The one place where generators are seeded.

    python ``random``, numpy's global generator and torch (``set_random_seed``); training env ``i``
    with ``seed + i`` and eval env ``i`` with ``seed + EVAL_SEED_OFFSET + i`` at their next reset;
    the vec envs' action spaces (used by SAC's random warm-up). The model is built with
    ``seed=None`` so SB3 does not reseed behind our back; the policy's initial weights come from
    the torch generator seeded here.
    """
    set_random_seed(seed)
    train_env.seed(seed)
    train_env.action_space.seed(seed)
    if eval_env is not None:
        eval_env.seed(seed + EVAL_SEED_OFFSET)
        eval_env.action_space.seed(seed + EVAL_SEED_OFFSET)


class SaveVecNormalizeCallback(BaseCallback):
    """Save the training env's VecNormalize statistics; used as EvalCallback's ``callback_on_new_best``
    so ``best/model.zip`` gets the ``best/vecnormalize.pkl`` it was evaluated with."""

    def __init__(self, path: str | Path):
        super().__init__()
        self.path = Path(path)

    def _on_step(self) -> bool:
        venv = self.model.get_vec_normalize_env()
        if venv is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            venv.save(str(self.path))
        return True


def resolve_config(args: Args) -> TrainConfig:
    """The hyperparameter file's entry for ``args.env_id`` with the command-line overrides applied."""
    config = load_train_config(args.config or config_path(args.algo), args.env_id, args.algo)
    changes: dict[str, Any] = {}
    if args.n_timesteps is not None:
        changes["n_timesteps"] = args.n_timesteps
    if args.env_kwargs:
        changes["env_kwargs"] = {**config.env_kwargs, **parse_overrides(args.env_kwargs)}
    return config.replace(**changes) if changes else config


def git_commit() -> str | None:
    """HEAD of the checkout holding this file (with ``-dirty`` if it has changes), or None."""
    root = Path(__file__).resolve().parents[1]
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return sha + ("-dirty" if dirty else "") if sha else None


def env_fingerprint(env_id: str) -> dict[str, str | None]:
    """The env's entry point and the sha256 of every ``*.py`` of its top-level package (the module
    defining the env included: everything the env imports from its package).

    Saved in run.json so an evaluation can tell when the env code changed under a saved policy
    (the version in the id should change with the reward or observation, but during development
    it may not).
    """
    import hashlib

    import propgc_env  # noqa: F401  registers propgc_env/* ids

    entry = gym.spec(env_id).entry_point
    if not isinstance(entry, str):
        return {"entry_point": getattr(entry, "__qualname__", str(entry)), "package_sha256": None}
    package = importlib.util.find_spec(entry.split(":")[0].split(".")[0])
    if package is None or not package.origin:
        return {"entry_point": entry, "package_sha256": None}
    root = Path(package.origin).parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())  # path, then bytes
        h.update(p.read_bytes())
    return {"entry_point": entry, "package_sha256": h.hexdigest()}


def default_run_dir(args: Args) -> Path:
    env = args.env_id.replace("/", "_").replace(":", "_")
    return Path("runs") / f"{args.algo}_{env}_s{args.seed}_{time.strftime('%Y%m%d-%H%M%S')}"


def train(args: Args) -> Path:
    """Train, save the run directory, evaluate the saved run; returns the run directory."""
    config = resolve_config(args)
    out = Path(args.out) if args.out else default_run_dir(args)
    out.mkdir(parents=True, exist_ok=True)
    if args.torch_threads > 0:
        torch.set_num_threads(args.torch_threads)
    (out / "config.yml").write_text(config.to_yaml())
    (out / "args.yml").write_text(yaml.safe_dump(dataclasses.asdict(args), sort_keys=False))

    # ---- envs and seeding -----------------------------------------------------------------
    fingerprint = env_fingerprint(config.env_id)  # before the envs import it: the code they will run
    train_env = make_vec_env(config, config.n_envs, args.seed, args.vec, training=True)
    eval_env = make_vec_env(config, 1, args.seed + EVAL_SEED_OFFSET, "dummy", training=False) if args.eval_freq > 0 else None
    seed_everything(args.seed, train_env, eval_env)

    # ---- model ----------------------------------------------------------------------------
    model = ALGOS[args.algo](config.policy, train_env, seed=None, device=args.device, verbose=args.verbose, **config.algo_kwargs())
    model.set_logger(configure(str(out), ["stdout", "csv"] if args.verbose else ["csv"]))

    callbacks: list[BaseCallback] = []
    if eval_env is not None:
        callbacks.append(EvalCallback(
            eval_env,
            n_eval_episodes=args.n_eval_episodes,
            eval_freq=max(args.eval_freq // config.n_envs, 1),  # EvalCallback counts vec-env steps
            log_path=str(out),
            best_model_save_path=str(out / "best"),
            callback_on_new_best=SaveVecNormalizeCallback(out / "best" / "vecnormalize.pkl"),
            deterministic=True,
            verbose=args.verbose,
        ))

    # ---- train ----------------------------------------------------------------------------
    print(f"[train] {args.algo} on {config.env_id} {config.env_kwargs} | n_envs={config.n_envs} ({args.vec}) "
          f"| {config.n_timesteps} steps | seed {args.seed} | -> {out}", flush=True)
    progress_bar = args.progress_bar and has_module("rich")  # SB3's bar needs rich and tqdm (a core dependency)
    if args.progress_bar and not progress_bar:
        print("[train] no progress bar: install rich (pip install 'stable-baselines3[extra]')", flush=True)
    start = time.perf_counter()
    model.learn(total_timesteps=config.n_timesteps, callback=CallbackList(callbacks), progress_bar=progress_bar)
    wall = time.perf_counter() - start
    steps_per_s = model.num_timesteps / wall
    print(f"[train] {model.num_timesteps} steps in {wall:.1f} s: {steps_per_s:.1f} steps/s", flush=True)

    # ---- save: the model and its VecNormalize statistics, together ------------------------
    model.save(out / "model.zip")
    if isinstance(train_env, VecNormalize):
        train_env.save(str(out / "vecnormalize.pkl"))
    train_env.close()
    if eval_env is not None:
        eval_env.close()
    if (out / "best" / "best_model.zip").is_file():  # EvalCallback's name; use the same layout as the run dir
        (out / "best" / "best_model.zip").replace(out / "best" / "model.zip")

    run = {
        "algo": args.algo,
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "seed": args.seed,
        "n_timesteps": int(model.num_timesteps),
        "n_envs": config.n_envs,
        "vec": args.vec,
        "wall_time_s": round(wall, 2),
        "steps_per_s": round(steps_per_s, 2),
        "git_commit": git_commit(),
        "env_source": fingerprint,
        "command": "python -m agents.train " + " ".join(sys.argv[1:]) if Path(sys.argv[0]).stem == "train" else None,
        "versions": _versions(),
    }
    write_json(out / "run.json", run)

    # ---- final evaluation of the saved files (what a user would load) ---------------------
    if args.final_eval_episodes > 0:
        from agents.evaluate import evaluate_run

        result = evaluate_run(out, episodes=args.final_eval_episodes, zero_action=True, seed=args.seed + EVAL_SEED_OFFSET)
        run["final_eval"] = {k: result[k] for k in ("episodes", "seed", "policy", "zero_action", "gain")}
        write_json(out / "run.json", run)
    return out


def has_module(name: str) -> bool:
    """Whether the optional top-level module ``name`` is installed (without importing it)."""
    return importlib.util.find_spec(name) is not None


def _versions() -> dict[str, str]:
    import stable_baselines3

    return {"python": platform.python_version(), "torch": torch.__version__, "stable_baselines3": stable_baselines3.__version__,
            "gymnasium": gym.__version__, "numpy": np.__version__}


def main(argv: list[str] | None = None) -> None:
    train(parse_args(Args, argv))


if __name__ == "__main__":
    main()
