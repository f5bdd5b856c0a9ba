"""Train a Stable-Baselines3 agent from ``configs/agents/<algo>.yml`` (CleanRL-style script).

    python -m agents.train --algo ppo --env-id propgc_env/HumanoidBalance-v4 --seed 0 \
        --n-timesteps 200000 --env-kwargs robot=hrp4_class scenario=default --out runs/ppo_hrp4
    python -m agents.train --resume runs/ppo_hrp4     # after a kill or Ctrl-C: on to the same total

The run folder ``--out`` (layout: :mod:`agents.runs`) ends up holding everything needed to
evaluate or reproduce the run: ``model.zip`` with its ``vecnormalize.pkl``, the resolved
``config.yml``, ``args.yml``, ``run.json`` (seed, commit, versions, env fingerprint, timesteps,
wall time, steps/s, final evaluation of the policy against the zero-action backbone),
``evaluations.npz`` and ``best/``, ``progress.csv`` and TensorBoard logs in ``tb/``.

Crash safety. Every file is written atomically (:mod:`propgc_env.atomic`). Every ``--checkpoint-freq``
env steps the model, its VecNormalize statistics and its step count (plus the replay buffer of
an off-policy algorithm) are saved together in ``checkpoints/step_<k>/``. Ctrl-C (SIGINT) or
SIGTERM stops at the next env step, saves a checkpoint and exits 0, from the start-up on (one
during start-up: nothing is trained; while SubprocVecEnv workers start, it is ignored:
``agents.envs._signals_ignored``); after a SIGKILL the latest checkpoint is still there.
``--resume RUN`` continues from it to the run's total ``n_timesteps``, with its saved args and
config; the logs continue from step k. A resumed run is not bit-identical to an uninterrupted
one (its envs restart their episodes and its generators are seeded ``seed + k``). A non-empty
``--out`` is refused unless ``--overwrite`` (which removes the old run whole first) or ``--resume``.

Bad input fails before anything starts: the config and the overrides are checked, and one env
is built in the main process (for the env fingerprint) before any worker process or file; the
error is one line on stderr and the exit status 2.

Evaluate with ``python -m agents.evaluate RUN_DIR``.
"""

from __future__ import annotations

import dataclasses
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv

from propgc_env.atomic import remove_tree, write_text
from agents.callbacks import Checkpoints, Clock, EpisodeLog, GracefulStop, RunEvalCallback, StopOnSignal
from agents.caps import CapsPPO
from agents.cli import parse_args
from agents.config import TrainConfig, config_path, load_train_config, parse_overrides
from agents.envs import VEC_KINDS, check_env_kwargs, make_vec_env, resolve_vec
from agents.evaluate import evaluate_run, print_result
from agents.extras import missing
from agents.fingerprint import check_run_env, env_fingerprint
from agents.jsonio import write_json
from agents.logs import make_logger
from agents.runs import (
    ALGOS,
    ARGS,
    CHECKPOINTS,
    CONFIG,
    MODEL,
    RUN_JSON,
    VECNORMALIZE,
    RunError,
    check_new_run_dir,
    clear_run_dir,
    latest_policy,
    load_model,
    load_run_config,
    policy_info,
    read_json,
    read_yaml,
    remove_leftovers,
    restore_replay_buffer,
    write_final_policy,
)

EVAL_SEED_OFFSET = 10_000
"""Eval envs are seeded ``seed + EVAL_SEED_OFFSET`` so they never replay a training episode."""


@dataclass
class Args:
    """Train an SB3 agent on a Gymnasium env with hyperparameters from configs/agents/<algo>.yml."""

    algo: str = field(default="ppo", metadata={"choices": tuple(ALGOS)})
    """RL algorithm; selects the SB3 class and the default hyperparameter file."""
    env_id: str = "propgc_env/HumanoidBalance-v4"
    """Gymnasium env id; the entry looked up in the hyperparameter file."""
    config: str | None = None
    """Hyperparameter YAML file (default: configs/agents/<algo>.yml)."""
    seed: int = 0
    """Seed of every generator (python, numpy, torch, envs, action spaces)."""
    n_timesteps: int | None = None
    """Override the config's total env steps."""
    env_kwargs: list[str] = field(default_factory=list)
    """Overrides of the config's env_kwargs, as key=value (values read as YAML: 1, 0.5, true, [1, 2])."""
    overrides: list[str] = field(default_factory=list)
    """Overrides of the config's run-level fields, as key=value (values read as YAML), e.g.
    zero_init_head=true caps_temporal=0.1 caps_spatial=0.1 caps_sigma=0.05 n_envs=16; not
    hyperparams, normalize or env_kwargs (--env-kwargs); an unknown field is an error."""
    out: str | None = None
    """Run folder (default: runs/<algo>_<env>_s<seed>_<time>); must be new or empty unless --overwrite."""
    overwrite: bool = False
    """Replace a non-empty --out that holds an earlier run (it is removed whole first)."""
    resume: str | None = None
    """Continue the run in this folder from its latest checkpoint to its total n_timesteps, with its
    saved args.yml and config.yml; other options may only repeat them, except the runtime ones
    (--vec, --vec-threads, --checkpoint-freq, --final-eval-episodes, --progress-bar, --tensorboard, --torch-threads,
    --device, --verbose)."""
    checkpoint_freq: int = 50_000
    """Save a checkpoint (model, VecNormalize statistics, step count; replay buffer for SAC) in
    OUT/checkpoints/ every this many env steps; 0: only on Ctrl-C/SIGTERM and at the end."""
    vec: str = field(default="auto", metadata={"choices": VEC_KINDS})
    """Vectorised env: batched (all envs as worlds of one batched env in this process, on threads),
    subproc (SubprocVecEnv, one process per env), dummy (DummyVecEnv, in-process loop), or auto:
    batched when n_envs > 2 and the env has it, else subproc."""
    vec_threads: int = 0
    """Threads of the batched env (--vec batched): 0, one per core this process may use (at most
    one per world); 1 steps every world on the calling thread (one trial per core, as a study runs)."""
    eval_freq: int = 10_000
    """Evaluate (deterministic policy, separate env) every this many env steps; <= 0 disables."""
    n_eval_episodes: int = 5
    """Episodes per periodic evaluation (>= 1)."""
    eval_env_kwargs: list[str] = field(default_factory=list)
    """Overrides of the env kwargs of the periodic evaluations only, key=value (e.g. scenario=hard
    for a learning curve on another scenario than the training one); default: the training env."""
    final_eval_episodes: int = 10
    """Episodes of the final evaluation of the saved run (policy and zero-action backbone); 0 skips it."""
    progress_bar: bool = True
    """Show SB3's progress bar (needs tqdm and rich, both in the train extra)."""
    tensorboard: bool = True
    """Write TensorBoard logs to OUT/tb/ (needs tensorboard, in the train extra)."""
    torch_threads: int = 1
    """torch.set_num_threads; 1 leaves the cores to the env subprocesses (0: torch's default)."""
    device: str = "cpu"
    """Torch device of the policy."""
    verbose: int = 1
    """SB3 verbosity (1: log table each rollout, including time/fps)."""

    def __post_init__(self) -> None:
        if not 0 <= self.seed < 2 ** 32:
            raise ValueError(f"--seed must be in [0, 2**32 - 1] (numpy's and Gymnasium's seeds), got {self.seed}")
        if self.n_eval_episodes < 1:
            raise ValueError(f"--n-eval-episodes must be >= 1, got {self.n_eval_episodes}")
        if self.final_eval_episodes < 0:
            raise ValueError(f"--final-eval-episodes must be >= 0 (0 skips the final evaluation), "
                             f"got {self.final_eval_episodes}")
        if self.checkpoint_freq < 0:
            raise ValueError(f"--checkpoint-freq must be >= 0 (0: checkpoints only on a stop and at the end), "
                             f"got {self.checkpoint_freq}")
        if self.vec_threads < 0:
            raise ValueError(f"--vec-threads must be >= 0 (0: one per core), got {self.vec_threads}")
        if self.resume is not None and self.overwrite:
            raise ValueError("--resume continues a run and --overwrite replaces it: give one of them")


RUNTIME = ("vec", "vec_threads", "checkpoint_freq", "final_eval_episodes", "progress_bar", "tensorboard",
           "torch_threads", "device", "verbose")
"""Args a resumed run may change: they do not change what is trained."""
NOT_SAVED = ("overwrite", "resume")
"""Args that say how to start, not what the run is (not in args.yml)."""


@dataclass
class Plan:
    """A run ready to train: checked, its folder claimed and its records written."""

    args: Args
    """The run's args (on a resume: the saved ones with the runtime options applied)."""
    config: TrainConfig
    """The resolved config."""
    out: Path
    """The run folder."""
    record: dict[str, Any]
    """run.json as written so far."""
    checkpoint: Path | None = None
    """The checkpoint to resume from (None: a new run)."""


# ---- preparing ----------------------------------------------------------------------------------
def resolve_config(args: Args) -> TrainConfig:
    """The hyperparameter file's entry for ``args.env_id`` with the command-line overrides applied."""
    config = load_train_config(args.config or config_path(args.algo), args.env_id, args.algo)
    changes: dict[str, Any] = run_overrides(args.overrides)
    if args.n_timesteps is not None:
        changes["n_timesteps"] = args.n_timesteps
    if args.env_kwargs:
        changes["env_kwargs"] = {**config.env_kwargs, **parse_overrides(args.env_kwargs)}
    return config.replace(**changes) if changes else config


OVERRIDABLE = tuple(f.name for f in dataclasses.fields(TrainConfig)
                    if f.name not in ("algo", "env_id", "hyperparams", "normalize", "env_kwargs", "n_timesteps"))
"""Run-level fields ``--overrides`` may set (``n_timesteps`` has its own option)."""


def run_overrides(items: list[str]) -> dict[str, Any]:
    """``--overrides`` as ``{field: value}``; ``ValueError`` naming a field it may not set."""
    changes = parse_overrides(items)
    for name in changes:
        if name not in OVERRIDABLE:
            raise ValueError(f"--overrides: {name!r} is not a run-level field it may set; one of {list(OVERRIDABLE)}")
    return changes


def eval_config(args: Args, config: TrainConfig) -> TrainConfig:
    """The config of the periodic evaluations: ``config`` with ``args.eval_env_kwargs`` applied."""
    if not args.eval_env_kwargs:
        return config
    return config.replace(env_kwargs={**config.env_kwargs, **parse_overrides(args.eval_env_kwargs)})


def default_run_dir(args: Args) -> Path:
    env = args.env_id.replace("/", "_").replace(":", "_")
    return Path("runs") / f"{args.algo}_{env}_s{args.seed}_{time.strftime('%Y%m%d-%H%M%S')}"


def saved_args(args: Args) -> dict[str, Any]:
    """``args`` as written to ``args.yml``: what the run is, not how it was started."""
    return {k: v for k, v in dataclasses.asdict(args).items() if k not in NOT_SAVED}


def prepare(args: Args) -> Plan:
    """Check everything a run needs and claim its folder, before any worker process starts.

    A new run: config and overrides checked, the folder checked (:func:`~agents.runs.check_new_run_dir`),
    one env built in this process (its kwargs checked, its fingerprint taken), then the folder
    cleared and ``config.yml``, ``args.yml``, ``run.json`` written. ``ValueError`` / ``OSError``
    naming what is wrong, with nothing written.
    """
    if args.resume is not None:
        return _prepare_resume(args)
    config = resolve_config(args)
    out = Path(args.out) if args.out else default_run_dir(args)
    check_new_run_dir(out, args.overwrite)
    fingerprint = env_fingerprint(config.env_id, config.env_kwargs)
    check_env_kwargs(config.env_id, eval_config(args, config).env_kwargs)
    clear_run_dir(out)
    args = dataclasses.replace(args, out=str(out), overwrite=False)
    write_text(out / CONFIG, config.to_yaml())
    write_text(out / ARGS, yaml.safe_dump(saved_args(args), sort_keys=False))
    record = {
        "status": "running",
        "algo": args.algo,
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "seed": args.seed,
        "n_timesteps_total": config.n_timesteps,
        "n_envs": config.n_envs,
        "vec": resolve_vec(args.vec, config.env_id, config.n_envs),
        "git_commit": git_commit(),
        "env_fingerprint": fingerprint,
        "command": _command(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "versions": _versions(),
    }
    write_json(out / RUN_JSON, record)
    return Plan(args, config, out, record)


def _prepare_resume(cli: Args) -> Plan:
    """The plan of ``--resume RUN``: its saved args (with the runtime options of ``cli``), its
    config, its latest checkpoint; the env's fingerprint compared with the saved one (a warning if
    it changed, recorded in ``run.json``'s ``resumes``)."""
    out = Path(cli.resume)
    if cli.out is not None and Path(cli.out).resolve() != out.resolve():
        raise RunError(f"--out {cli.out} and --resume {out} name different folders; a resumed run stays in its folder")
    args = _resumed_args(cli, read_yaml(out / ARGS), out / ARGS)
    config = load_run_config(out)
    record = read_json(out / RUN_JSON) or {}
    checkpoint = latest_policy(out / CHECKPOINTS)
    if record.get("status") == "finished":
        return Plan(args, config, out, record)
    if checkpoint is None:
        raise RunError(f"{out / CHECKPOINTS}: no checkpoint to resume from (the run stopped before its first one); "
                       f"start it again with --overwrite")
    remove_leftovers(out)
    step = int(policy_info(checkpoint)["num_timesteps"])
    env = check_run_env(out, record, config.env_id, config.env_kwargs, who="train")
    record["status"] = "running"
    record.setdefault("resumes", []).append({"from_step": step, "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                                             "git_commit": git_commit(), "env_fingerprint": env, "command": _command()})
    write_json(out / RUN_JSON, record)
    return Plan(args, config, out, record, checkpoint)


def _resumed_args(cli: Args, saved: dict[str, Any], where: Path) -> Args:
    """The saved args of a resumed run, with the runtime options given on the command line; a
    ``RunError`` for any other option given with a value other than the saved one."""
    names = {f.name for f in dataclasses.fields(Args)}
    unknown = sorted(set(saved) - names)
    if unknown:
        raise RunError(f"{where}: unknown field {unknown[0]!r}")
    default = Args()
    merged = {k: v for k, v in saved.items() if k not in (*NOT_SAVED, "out")}  # the folder is where it is now
    for name in names - {*NOT_SAVED, "out"}:
        given, was = getattr(cli, name), saved.get(name, getattr(default, name))
        if given == getattr(default, name):
            continue
        if name in RUNTIME:
            merged[name] = given
        elif given != was:
            raise RunError(f"--{name.replace('_', '-')} {given!r} differs from the run's {was!r} ({where}); "
                           f"--resume continues a run as it was started")
    try:
        return Args(**merged, out=str(cli.resume))
    except (TypeError, ValueError) as e:
        raise RunError(f"{where}: {e}") from e


# ---- training -----------------------------------------------------------------------------------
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


def train(args: Args) -> Path:
    """Train (or resume), save the run folder, evaluate the saved run; returns the run folder."""
    return run(prepare(args))


def run(plan: Plan) -> Path:
    """Train a prepared run to its total, or until a signal; see the module docstring."""
    args, out, record = plan.args, plan.out, plan.record
    if record.get("status") == "finished":
        print(f"[train] {out} has finished already ({record.get('n_timesteps')} steps): nothing to resume", flush=True)
        return out
    if args.torch_threads > 0:
        torch.set_num_threads(args.torch_threads)
    stop = GracefulStop()               # from here a first Ctrl-C (or SIGTERM) stops the run at a clean point
    with stop:
        trained = _start_and_learn(plan, stop)
    if trained:
        _finish(args, out, record)
    return out


def _start_and_learn(plan: Plan, stop: GracefulStop) -> bool:
    """:func:`run`'s part while ``stop`` watches the signals: start-up, learning (skipped when a
    signal came during start-up), the checkpoint and the records. True when the run reached its
    total (False: stopped by a signal, its checkpoint saved and its record "interrupted")."""
    args, config, out, record, checkpoint = plan.args, plan.config, plan.out, plan.record, plan.checkpoint
    info = policy_info(checkpoint) if checkpoint else {}
    start_step = int(info.get("num_timesteps", 0))
    seed = args.seed + start_step
    stats = checkpoint / VECNORMALIZE if checkpoint and config.normalize is not None else None
    train_env = make_vec_env(config, config.n_envs, seed, args.vec, training=True, stats_path=stats,
                             vec_threads=args.vec_threads or None)
    eval_env: VecEnv | None = None
    logger = None
    try:
        eval_env = (make_vec_env(eval_config(args, config), 1, seed + EVAL_SEED_OFFSET, "dummy", training=False)
                    if args.eval_freq > 0 else None)
        seed_everything(seed, train_env, eval_env)
        model = _model(args, config, train_env, checkpoint)
        tensorboard = args.tensorboard and _available("tensorboard")
        logger = make_logger(out, stdout=args.verbose > 0, tensorboard=tensorboard,
                             resume_step=start_step if checkpoint else None)
        model.set_logger(logger)
        clock = Clock(float(info.get("wall_time_s", 0.0)))
        checkpoints = Checkpoints(out, args.checkpoint_freq, clock, start_step)
        callbacks: list[BaseCallback] = [StopOnSignal(stop), EpisodeLog(), checkpoints]
        if eval_env is not None:
            callbacks.append(RunEvalCallback(eval_env, out, resume_step=start_step if checkpoint else None,
                                             n_eval_episodes=args.n_eval_episodes, deterministic=True, verbose=args.verbose,
                                             eval_freq=max(args.eval_freq // config.n_envs, 1)))  # counts vec-env steps

        remaining = config.n_timesteps - model.num_timesteps
        print(f"[train] {args.algo} on {config.env_id} {config.env_kwargs} | n_envs={config.n_envs} "
              f"({resolve_vec(args.vec, config.env_id, config.n_envs)}) "
              f"| {config.n_timesteps} steps" + (f" (resumed at {start_step})" if checkpoint else "")
              + f" | seed {args.seed} | -> {out}", flush=True)
        if remaining > 0 and stop.signal is None:
            progress_bar = args.progress_bar and _available("progress_bar")
            model.learn(total_timesteps=remaining, callback=CallbackList(callbacks), progress_bar=progress_bar,
                        reset_num_timesteps=checkpoint is None)
        last = latest_policy(out / CHECKPOINTS)
        if model.num_timesteps != checkpoints.last_step or last is None:   # (a signal before step 0: a step-0 one)
            last = checkpoints.save()
        wall = clock.elapsed()
        record.update(n_timesteps=int(model.num_timesteps), wall_time_s=round(wall, 2),
                      steps_per_s=round(model.num_timesteps / wall, 2) if wall > 0 else None)
        if stop.signal is not None:
            record["status"] = "interrupted"
            write_json(out / RUN_JSON, record)
            print(f"[train] {stop.signal}: stopped at step {model.num_timesteps} of {config.n_timesteps}, checkpoint {last}; "
                  f"continue with: python -m agents.train --resume {out}", flush=True)
            return False
        print(f"[train] {model.num_timesteps} steps in {wall:.1f} s: {record['steps_per_s']} steps/s", flush=True)
        write_final_policy(out, model)
    finally:
        if logger is not None:
            logger.close()  # flushes the TensorBoard events
        train_env.close()
        if eval_env is not None:
            eval_env.close()
    return True


def zero_action_head(model: BaseAlgorithm) -> None:
    """Zero the action-mean layer of ``model``'s policy (PPO: ``policy.action_net``; SAC:
    ``actor.mu``), weights and bias, in place: its deterministic action is then the zero action
    (the middle of a symmetric box) for every observation (:attr:`TrainConfig.zero_init_head`)."""
    import torch

    layer = getattr(model.policy, "action_net", None)
    if layer is None:
        layer = model.actor.mu
    with torch.no_grad():
        layer.weight.zero_()
        layer.bias.zero_()


def _model(args: Args, config: TrainConfig, env: VecEnv, checkpoint: Path | None) -> BaseAlgorithm:
    """A new model, or the checkpoint's (with its replay buffer for an off-policy algorithm);
    :class:`~agents.caps.CapsPPO` when the config sets a CAPS weight."""
    cls = CapsPPO if config.caps_kwargs() else ALGOS[args.algo]
    if checkpoint is None:
        model = cls(config.policy, env, seed=None, device=args.device, verbose=args.verbose,
                    **config.algo_kwargs(), **config.caps_kwargs())
        if config.zero_init_head:
            zero_action_head(model)
        return model
    model = load_model(checkpoint / MODEL, args.algo, env=env, device=args.device, cls=cls)
    restore_replay_buffer(model, checkpoint)
    model.verbose = args.verbose
    return model


def _finish(args: Args, out: Path, record: dict[str, Any]) -> None:
    """After the final policy is saved: the final evaluation (printed and kept in run.json), the
    run marked finished, its checkpoints removed (the final policy is the last one)."""
    if args.final_eval_episodes > 0:
        result = evaluate_run(out, episodes=args.final_eval_episodes, zero_action=True, seed=args.seed + EVAL_SEED_OFFSET,
                              check_env=False)
        record["final_eval"] = {k: result[k] for k in ("episodes", "seed", "policy", "zero_action", "gain")}
        print_result(result, prefix="[train] final evaluation:")
    record["status"] = "finished"
    write_json(out / RUN_JSON, record)
    if (out / CHECKPOINTS).is_dir():
        remove_tree(out / CHECKPOINTS)
    remove_leftovers(out)


def _available(feature: str) -> bool:
    """Whether an optional feature's packages are installed; prints what is lost if not."""
    message = missing(feature)
    if message:
        print(f"[train] {message}", flush=True)
    return message is None


def git_commit() -> str | None:
    """HEAD of the checkout holding this file (with ``-dirty`` if it has changes), or None."""
    root = Path(__file__).resolve().parents[1]
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True,
                               timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return sha + ("-dirty" if dirty else "") if sha else None


def _command() -> str | None:
    return "python -m agents.train " + " ".join(sys.argv[1:]) if Path(sys.argv[0]).stem == "train" else None


def _versions() -> dict[str, str]:
    import stable_baselines3

    return {"python": platform.python_version(), "torch": torch.__version__,
            "stable_baselines3": stable_baselines3.__version__, "gymnasium": gym.__version__, "numpy": np.__version__}


def main(argv: list[str] | None = None) -> None:
    args = parse_args(Args, argv)
    try:
        try:
            plan = prepare(args)
        except (ValueError, OSError) as e:  # config, overrides, run folder, env kwargs: nothing has started
            print(f"agents.train: error: {e}", file=sys.stderr)
            sys.exit(2)
        run(plan)
    except KeyboardInterrupt:  # outside learning (where the first Ctrl-C is caught), or a second Ctrl-C
        print("[train] interrupted; python -m agents.train --resume RUN continues from its latest checkpoint, if any",
              file=sys.stderr)
        sys.exit(130)



if __name__ == "__main__":
    main()
