"""The run folder that agents.train writes and agents.evaluate reads: its layout, and every save
and load of its files.

    RUN/
      args.yml, config.yml    the command-line Args and the resolved TrainConfig (written first)
      run.json                status (running / interrupted / finished), seed, commit, versions,
                              env fingerprint, timesteps, wall time, final evaluation
      model.zip               the final policy; present only once the run has finished
      vecnormalize.pkl        the final policy's VecNormalize statistics
      checkpoints/step_<k>/   the latest checkpoint, while the run is unfinished
      best/step_<k>/          the best policy of the periodic evaluations so far (step_<k>.<j>
                              when a resumed run found a better one at a step evaluated before)
      evaluations.npz         EvalCallback's periodic scores; progress.csv, tb/: training logs

A *policy folder* (``checkpoints/step_<k>/``, ``best/step_<k>/``) holds ``model.zip``,
``vecnormalize.pkl`` (when the run normalises), ``policy.json`` (``num_timesteps`` and what else
the writer records) and, in a checkpoint of an off-policy algorithm, ``replay_buffer.pkl``. It
is written into a temporary folder and renamed in one step (:func:`propgc_env.atomic.new_folder`),
so its files always belong together and a folder named ``step_<k>`` is always complete; of
several, the one with the largest ``(k, j)`` is the current one, and older ones are removed only
once a newer one is complete.

At the top level ``model.zip`` is the commit mark of the final pair: it is removed before the new
``vecnormalize.pkl`` is written and written last, so whenever ``model.zip`` is present the
``vecnormalize.pkl`` beside it is its own.

**Trust.** ``vecnormalize.pkl`` and ``replay_buffer.pkl`` are pickles, and ``model.zip`` holds
pickled objects too (SB3 stores its schedules and spaces that way): loading any of them runs code
stored in the file. Load run folders only from a source you trust. :func:`load_vecnormalize`
checks what it unpickled before using it, but the check comes after the unpickling.
"""

from __future__ import annotations

import json
import pickle
import re
import shutil
from pathlib import Path
from typing import Any

from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from propgc_env import yamlfile
from propgc_env.atomic import new_folder, remove_tree, replacing
from agents.config import TrainConfig, load_agent_file
from agents.jsonio import write_json

ALGOS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}
"""SB3 class of each ``--algo`` name."""

ARGS, CONFIG, RUN_JSON = "args.yml", "config.yml", "run.json"
MODEL, VECNORMALIZE, POLICY_JSON, REPLAY_BUFFER = "model.zip", "vecnormalize.pkl", "policy.json", "replay_buffer.pkl"
CHECKPOINTS, BEST = "checkpoints", "best"
EVALUATIONS, PROGRESS, TENSORBOARD = "evaluations.npz", "progress.csv", "tb"

_STEP_DIR = re.compile(r"step_(\d+)(?:\.(\d+))?")
"""``step_<k>``, or ``step_<k>.<j>`` for the j-th replacement of a policy of the same step."""


class RunError(ValueError):
    """A run folder, one of its files or an option that cannot be used; its message names the file
    or option, and the command lines print it as one line."""


# ---- reading ------------------------------------------------------------------------------------
def read_yaml(path: Path) -> dict[str, Any]:
    """The YAML mapping in ``path``; ``RunError`` naming the file if it is missing, unreadable or
    not a mapping."""
    try:
        data = yamlfile.read(path)
    except FileNotFoundError:
        raise RunError(f"{path}: missing") from None
    except (OSError, ValueError) as e:
        raise RunError(f"{path}: not readable YAML ({type(e).__name__}: {str(e).splitlines()[0]})") from e
    if not isinstance(data, dict):
        raise RunError(f"{path}: expected a mapping, got {type(data).__name__}")
    return data


def read_json(path: Path) -> dict[str, Any] | None:
    """The JSON object in ``path``, None if the file does not exist; ``RunError`` naming it if it
    is not a JSON object."""
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise RunError(f"{path}: not readable JSON ({type(e).__name__}: {e})") from e
    if not isinstance(data, dict):
        raise RunError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def load_run_config(run_dir: str | Path) -> TrainConfig:
    """The resolved ``config.yml`` of a run, with its algorithm from ``args.yml`` (both written by
    agents.train before training starts); ``RunError`` naming the file that is missing or wrong."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunError(f"{run_dir}: no such run folder")
    algo = read_yaml(run_dir / ARGS).get("algo")
    if algo not in ALGOS:
        raise RunError(f"{run_dir / ARGS}: field 'algo' must be one of {sorted(ALGOS)}, got {algo!r}")
    path = run_dir / CONFIG
    read_yaml(path)  # named errors for a missing or unparsable file
    try:
        configs = load_agent_file(path, algo)
    except RunError:
        raise
    except ValueError as e:  # load_agent_file's messages name the file and the field
        raise RunError(str(e)) from e
    if len(configs) != 1:
        raise RunError(f"{path}: expected exactly one env id entry, got {len(configs)}")
    (config,) = configs.values()
    return config


def load_model(path: Path, algo: str, env: VecEnv | None = None, device: str = "cpu",
               cls: type[BaseAlgorithm] | None = None) -> BaseAlgorithm:
    """``ALGOS[algo].load(path)``, or ``cls.load(path)`` for a subclass such as ``CapsPPO`` (a pickle
    inside: trusted files only); ``RunError`` naming the file if it is missing or cannot be loaded
    (truncated, empty, another algorithm, other spaces)."""
    if not path.is_file():
        raise RunError(f"{path}: missing")
    try:
        return (cls or ALGOS[algo]).load(path, env=env, device=device)
    except Exception as e:  # zipfile, pickle, torch and SB3 all raise their own types
        raise RunError(f"{path}: cannot be loaded as an SB3 {algo.upper()} model ({type(e).__name__}: {e})") from e


def load_vecnormalize(path: Path, venv: VecEnv) -> VecNormalize:
    """The VecNormalize statistics saved in ``path``, wrapping ``venv``: the one place where
    ``vecnormalize.pkl`` files are read.

    The file is a pickle (unpickling runs code stored in it: trusted files only). What comes out
    is checked before use: it must be a ``VecNormalize`` whose observation space equals
    ``venv``'s. ``RunError`` naming the file if it is missing, unreadable (truncated, empty) or
    holds something else.
    """
    if not path.is_file():
        raise RunError(f"{path}: missing (the run normalises observations; its statistics belong beside {MODEL})")
    try:
        with open(path, "rb") as fh:
            stats = pickle.load(fh)
    except Exception as e:  # UnpicklingError, EOFError, AttributeError, ... depending on the damage
        raise RunError(f"{path}: not readable VecNormalize statistics ({type(e).__name__}: {e})") from e
    if not isinstance(stats, VecNormalize):
        raise RunError(f"{path}: holds a {type(stats).__name__}, not VecNormalize statistics")
    if stats.observation_space != venv.observation_space:
        raise RunError(f"{path}: statistics of observations {stats.observation_space}, "
                       f"but the env observes {venv.observation_space}")
    stats.set_venv(venv)
    return stats


# ---- policy folders -----------------------------------------------------------------------------
def _order(folder: Path) -> tuple[int, int] | None:
    """``(k, j)`` of a policy folder named ``step_<k>[.<j>]``, None for any other name."""
    m = _STEP_DIR.fullmatch(folder.name)
    return (int(m.group(1)), int(m.group(2) or 0)) if m else None


def policy_step(folder: Path) -> int | None:
    """``k`` of a policy folder named ``step_<k>[.<j>]``, None for any other name."""
    order = _order(folder)
    return order[0] if order else None


def _policies(parent: Path) -> list[Path]:
    return [p for p in parent.glob("step_*") if p.is_dir() and _order(p) is not None] if parent.is_dir() else []


def latest_policy(parent: Path) -> Path | None:
    """The complete policy folder of ``parent`` with the largest ``(k, j)``, None if there is none."""
    return max(_policies(parent), key=_order, default=None)


def _new_name(parent: Path, step: int) -> Path:
    """``parent/step_<step>``, or ``step_<step>.<j>`` with the next free ``j`` if that is taken."""
    taken = [_order(p)[1] for p in _policies(parent) if _order(p)[0] == step]
    return parent / (f"step_{step}.{max(taken) + 1}" if taken else f"step_{step}")


def save_policy(dest: Path, model: BaseAlgorithm, info: dict[str, Any], replay_buffer: bool = False) -> Path:
    """Write the policy folder ``dest`` (must not exist) in one step: ``model.zip``, the model's
    VecNormalize statistics, ``policy.json`` (``info`` plus ``num_timesteps``) and, with
    ``replay_buffer`` and an off-policy model, its replay buffer."""
    with new_folder(dest) as tmp:
        model.save(tmp / MODEL)
        stats = model.get_vec_normalize_env()
        if stats is not None:
            with open(tmp / VECNORMALIZE, "wb") as fh:
                pickle.dump(stats, fh)  # what VecNormalize.save does
        if replay_buffer and isinstance(model, OffPolicyAlgorithm) and model.replay_buffer is not None:
            model.save_replay_buffer(tmp / REPLAY_BUFFER)
        write_json(tmp / POLICY_JSON, {"num_timesteps": int(model.num_timesteps), **info})
    return dest


def _keep_only(parent: Path, keep: Path) -> None:
    """Remove every policy folder of ``parent`` other than ``keep``."""
    for p in _policies(parent):
        if p != keep:
            remove_tree(p)


def save_checkpoint(run_dir: Path, model: BaseAlgorithm, wall_time_s: float) -> Path:
    """``RUN/checkpoints/step_<num_timesteps>/`` (model, statistics, step count, wall time so far,
    replay buffer of an off-policy model), then older checkpoints removed. A checkpoint of the same
    step already there is kept (no env step happened since)."""
    parent = run_dir / CHECKPOINTS
    dest = parent / f"step_{model.num_timesteps}"
    if not dest.is_dir():
        save_policy(dest, model, {"wall_time_s": round(wall_time_s, 3)}, replay_buffer=True)
    _keep_only(parent, dest)
    return dest


def save_best(run_dir: Path, model: BaseAlgorithm, mean_reward: float) -> Path:
    """``RUN/best/step_<num_timesteps>/`` with its evaluation score, then the previous best removed:
    ``best/`` always holds one complete, loadable policy once the first one is found."""
    parent = run_dir / BEST
    dest = _new_name(parent, model.num_timesteps)  # a resumed run may evaluate a step again: step_<k>.1
    save_policy(dest, model, {"mean_reward": float(mean_reward)})
    _keep_only(parent, dest)
    return dest


def best_policy(run_dir: Path) -> Path:
    """The folder of a run's best policy (``best/step_<k>/``; ``best/`` itself in runs written
    before policy folders); ``RunError`` if the run has none."""
    folder = latest_policy(run_dir / BEST)
    if folder is None and (run_dir / BEST / MODEL).is_file():
        folder = run_dir / BEST
    if folder is None:
        raise RunError(f"{run_dir / BEST}: no best policy (none saved yet, or the run evaluates with --eval-freq 0)")
    return folder


def policy_info(folder: Path) -> dict[str, Any]:
    """``policy.json`` of a policy folder; ``RunError`` naming it if missing or unreadable."""
    info = read_json(folder / POLICY_JSON)
    if info is None:
        raise RunError(f"{folder / POLICY_JSON}: missing")
    return info


def write_final_policy(run_dir: Path, model: BaseAlgorithm) -> None:
    """The run's final ``model.zip`` and ``vecnormalize.pkl``, each atomically and ``model.zip``
    last (removed first), so a present ``model.zip`` always has its own statistics beside it."""
    (run_dir / MODEL).unlink(missing_ok=True)
    stats = model.get_vec_normalize_env()
    if stats is None:
        (run_dir / VECNORMALIZE).unlink(missing_ok=True)
    else:
        with replacing(run_dir / VECNORMALIZE) as tmp, open(tmp, "wb") as fh:
            pickle.dump(stats, fh)
    with replacing(run_dir / MODEL) as tmp:
        model.save(tmp)


# ---- claiming a folder for a new run ------------------------------------------------------------
def check_new_run_dir(out: Path, overwrite: bool) -> None:
    """Whether a new run may be written to ``out``: yes if it does not exist or is empty; if not
    empty, only with ``overwrite`` and only if it is a run folder (it has ``args.yml`` or
    ``run.json``), so ``--overwrite`` never deletes a folder that agents.train did not write.
    ``RunError`` otherwise."""
    if out.exists() and not out.is_dir():
        raise RunError(f"--out {out}: exists and is not a folder")
    if not out.is_dir() or not any(out.iterdir()):
        return
    if not overwrite:
        raise RunError(f"--out {out}: not empty; continue that run with --resume {out}, or replace it with --overwrite")
    if not ((out / ARGS).is_file() or (out / RUN_JSON).is_file()):
        raise RunError(f"--out {out}: not a run folder (no {ARGS} or {RUN_JSON}); --overwrite only replaces run folders")


def clear_run_dir(out: Path) -> None:
    """Make ``out`` an empty folder (after :func:`check_new_run_dir`): an old run is removed whole
    (renamed aside, then deleted) before anything new is written, so no new policy can meet old
    statistics, configs or checkpoints."""
    if out.is_dir() and any(out.iterdir()):
        remove_tree(out)
    out.mkdir(parents=True, exist_ok=True)


def remove_leftovers(run_dir: Path) -> None:
    """Delete the hidden temporaries (``.<name>.tmp<pid>...``, ``.<name>.trash<pid>``) a killed run
    may have left."""
    for parent in (run_dir, run_dir / CHECKPOINTS, run_dir / BEST):
        for tmp in [*parent.glob(".*.tmp*"), *parent.glob(".*.trash*")]:
            if tmp.is_dir():
                shutil.rmtree(tmp)
            else:
                tmp.unlink()


def restore_replay_buffer(model: BaseAlgorithm, folder: Path) -> None:
    """Load an off-policy model's replay buffer from the checkpoint ``folder`` (a pickle: trusted
    files only); ``RunError`` naming the file if it is missing or unreadable. On-policy models
    have none."""
    if not isinstance(model, OffPolicyAlgorithm):
        return
    path = folder / REPLAY_BUFFER
    if not path.is_file():
        raise RunError(f"{path}: missing (an off-policy checkpoint carries its replay buffer)")
    try:
        model.load_replay_buffer(path)
    except Exception as e:
        raise RunError(f"{path}: not a readable replay buffer ({type(e).__name__}: {e})") from e
