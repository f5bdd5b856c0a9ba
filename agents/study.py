"""The backbone x policy study on Ray Tune: one trial per (backbone, seed), one report.

    python -m agents.study configs/studies/backbones.yml [--out DIR] [--address RAY_ADDRESS] [--resume]

Each trial trains a residual policy on one backbone with :func:`agents.train.train` (in the
trial's process, in ``OUT/runs/<backbone>_s<seed>/``, with its checkpoints), its periodic
evaluations run on the study's ``curve_suite`` (the learning curve), then scores the final policy
and the backbone alone (zero action) on every suite with :func:`agents.evaluate.evaluate_suite`
(episode i of every arm, backbone and seed reset with ``eval_seed + i``: paired) and reports the
scores to Tune (``tune.report``). The study folder ``OUT`` (default ``runs/studies/<name>``) holds
``study.yml`` (the study config as run), ``runs/`` (the trials' run folders), ``scores/`` (each
trial's scores, JSON) and ``tune/`` (Tune's experiment: its state and each trial's
``result.json``). When every trial has finished, the results are read back from Tune's files
(:class:`ray.tune.ExperimentAnalysis`) and :mod:`agents.study_report` writes the report (the study
config's ``report``, default ``OUT/learning.md``) with its figures beside it.

Resuming. After a kill (of the command or of a trial), ``--resume`` restores the Tune experiment
(``Tuner.restore``: finished trials are kept, unfinished and errored ones are run again) and a
trial that runs again continues its training from its run folder's latest checkpoint
(``agents.train --resume``), or starts it afresh if it had none yet; its scores are kept once
written. Ray runs locally by default (``num_cpus`` CPUs, one per trial, no dashboard; its
temporary files in ``/tmp/ray-study-<hash of OUT>``, removed at the end), or on the cluster at ``--address``, whose nodes need
this checkout importable (same commit) and ``OUT`` on storage they share.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from propgc_env import fields, yamlfile
from propgc_env.atomic import write_text
from agents.cli import parse_args
from agents.jsonio import write_json
from agents.runs import CHECKPOINTS, EVALUATIONS, RUN_JSON, latest_policy, read_json

ROOT = Path(__file__).resolve().parents[1]
"""The checkout: relative paths in a study config are read from here."""

TUNE_DIR, RUNS_DIR, SCORES_DIR, STUDY_FILE = "tune", "runs", "scores", "study.yml"
"""The study folder's parts."""


@dataclass(frozen=True)
class StudyConfig:
    """A study file (``configs/studies/<name>.yml``), field for field. Paths are relative to the checkout."""

    name: str
    """The study's name (the default folder ``runs/studies/<name>``)."""
    backbones: tuple[str, ...]
    """Env ``backbone`` of each arm (one policy per backbone and seed)."""
    seeds: tuple[int, ...]
    """Training seeds; every backbone is trained with each."""
    n_timesteps: int
    """Env steps per trial: the same budget for every cell."""
    algo: str = "ppo"
    """``ppo`` or ``sac`` (agents.train's --algo)."""
    env_id: str = "propgc_env/HumanoidBalance-v2"
    """Gymnasium id; its entry in the hyperparameter file is used."""
    agent_config: str | None = None
    """Hyperparameter file (default: configs/agents/<algo>.yml)."""
    train_scenario: str = "train"
    """The training scenario (name or path), the same for every trial."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Further env kwargs of training and evaluation (e.g. robot, backbone_hz)."""
    train_overrides: dict[str, Any] = field(default_factory=dict)
    """Run-level fields of the agent config's entry to override (agents.train's ``--overrides``:
    zero_init_head, caps_temporal, caps_spatial, caps_sigma, n_envs, ...)."""
    baseline_env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Env kwargs of the zero-action arm only (agents.evaluate's ``--baseline-env-kwargs``): e.g.
    ``{posture_integral: null}`` for a policy whose action holds the integral law, so that "the
    backbone alone" is the backbone and not the law (the same episodes)."""
    suites: tuple[str, ...] = ("default", "pushes", "faults", "loads", "masses", "friction", "hard")
    """Scenario suites every policy and backbone is scored on."""
    episodes: int = 50
    """Episodes per (trial, suite, arm), paired."""
    eval_seed: int = 20_000
    """Episode i of every suite is reset with eval_seed + i."""
    curve_suite: str = "hard"
    """The scenario of the periodic evaluations (the learning curves)."""
    eval_freq: int = 50_000
    """Env steps between periodic evaluations."""
    curve_episodes: int = 10
    """Episodes per periodic evaluation."""
    checkpoint_freq: int = 50_000
    """Env steps between training checkpoints (what a killed trial resumes from)."""
    num_cpus: int = 2
    """CPUs of the local Ray instance (one per trial); ignored with --address."""
    report: str | None = None
    """The report's path (default OUT/learning.md); figures go beside it."""

    def __post_init__(self) -> None:
        """The ranges; the types are :func:`study_from_dict`'s (:func:`propgc_env.fields.build`)."""
        for name in ("n_timesteps", "episodes", "eval_freq", "curve_episodes", "num_cpus"):
            v = getattr(self, name)
            if v < 1:
                raise ValueError(f"field {name!r} must be an integer >= 1, got {v!r}")
        for name in ("backbones", "seeds", "suites"):
            v = getattr(self, name)
            if not v or len(set(v)) != len(v):
                raise ValueError(f"field {name!r} must be a non-empty list without repeats, got {list(v)!r}")
        if any(s < 0 for s in self.seeds):
            raise ValueError(f"field 'seeds' must hold integers >= 0, got {list(self.seeds)!r}")
        if self.checkpoint_freq < 0 or self.eval_seed < 0:
            raise ValueError("fields 'checkpoint_freq' and 'eval_seed' must be >= 0")
        if {"backbone", "scenario"} & set(self.baseline_env_kwargs):
            raise ValueError("field 'baseline_env_kwargs' must be a mapping without 'backbone' or 'scenario'")
        if {"backbone", "scenario"} & set(self.env_kwargs):
            raise ValueError("field 'env_kwargs' must be a mapping without 'backbone' or 'scenario' "
                             "(use the fields 'backbones' and 'train_scenario')")

    def trials(self) -> list[dict[str, Any]]:
        """One cell per (backbone, seed), seed-major: every backbone's first seed runs before any
        second seed, so a study cut short (and resumed later) holds every backbone."""
        return [{"backbone": b, "seed": s, "name": f"{b}_s{s}"} for s in self.seeds for b in self.backbones]

    def path(self, p: str) -> Path:
        """``p`` read from the checkout when relative."""
        return Path(p) if Path(p).is_absolute() else ROOT / p


def load_study(path: str | Path) -> StudyConfig:
    """The study file at ``path``; ``ValueError`` naming the file and the field."""
    path = Path(path)
    try:
        raw = yamlfile.read(path)
    except (OSError, ValueError) as e:
        raise ValueError(f"study file {path}: cannot read: {e}") from None
    return study_from_dict(raw, str(path))


def study_from_dict(raw: dict[str, Any], where: str) -> StudyConfig:
    """A :class:`StudyConfig` from a mapping (a study file's content or ``study.yml``), each field
    checked by its type (:func:`propgc_env.fields.build`: lists to tuples) and its range;
    ``ValueError`` naming the file and the field."""
    return fields.build(StudyConfig, raw, f"study file {where}")


def study_to_dict(study: StudyConfig) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(study).items()}


# ---- one trial ----------------------------------------------------------------------------------
def run_trial(config: dict[str, Any]) -> None:
    """The Tune trainable: train (or resume) one cell, score it on every suite, report the scores."""
    from ray import tune

    study = study_from_dict(config["study"], STUDY_FILE)
    out, cell = Path(config["out"]), config["cell"]
    tune.report(score_trial(study, out, cell["backbone"], cell["seed"]))


def score_trial(study: StudyConfig, out: Path, backbone: str, seed: int) -> dict[str, Any]:
    """Train the cell's policy to the budget (resuming its run folder if it has a checkpoint),
    then its scores: the policy and the backbone alone on each suite, and the learning curve.
    The scores are kept in ``OUT/scores/<name>.json`` and reused when the trial runs again."""
    from agents.train import Args, train
    from agents.vec import has_batched_env

    name = f"{backbone}_s{seed}"
    scores_file = out / SCORES_DIR / f"{name}.json"
    saved = read_json(scores_file) if scores_file.is_file() else None
    if saved is not None:
        return saved
    run_dir = out / RUNS_DIR / name
    # in this process: the batched env on one thread (a trial per core), or SB3's DummyVecEnv
    vec = "batched" if has_batched_env(study.env_id) else "dummy"
    runtime = dict(vec=vec, vec_threads=1, checkpoint_freq=study.checkpoint_freq, final_eval_episodes=0, progress_bar=False,
                   tensorboard=True, torch_threads=1, verbose=0)
    record = read_json(run_dir / RUN_JSON) if (run_dir / RUN_JSON).is_file() else None
    if record is not None and (record.get("status") == "finished" or latest_policy(run_dir / CHECKPOINTS) is not None):
        train(Args(resume=str(run_dir), **runtime))
    else:                                          # new, or killed before its first checkpoint
        train(Args(algo=study.algo, env_id=study.env_id,
                   config=str(study.path(study.agent_config)) if study.agent_config else None, seed=seed,
                   n_timesteps=study.n_timesteps, out=str(run_dir), overwrite=True,
                   overrides=_key_values(study.train_overrides),
                   env_kwargs=[f"backbone={backbone}", f"scenario={study.train_scenario}", *_key_values(study.env_kwargs)],
                   eval_env_kwargs=[f"scenario={study.curve_suite}"], eval_freq=study.eval_freq,
                   n_eval_episodes=study.curve_episodes, **runtime))
    scores = {"backbone": backbone, "seed": seed, "name": name, **_run_facts(run_dir),
              "curve": learning_curve(study, run_dir), "suites": suite_scores(study, run_dir)}
    scores_file.parent.mkdir(parents=True, exist_ok=True)
    write_json(scores_file, scores)
    return scores


def _key_values(mapping: dict[str, Any]) -> list[str]:
    """``mapping`` as agents.train's ``key=value`` items (values as JSON, which YAML reads back)."""
    return [f"{k}={json.dumps(v)}" for k, v in mapping.items()]


def _run_facts(run_dir: Path) -> dict[str, Any]:
    record = read_json(run_dir / RUN_JSON) or {}
    return {k: record.get(k) for k in ("n_timesteps", "wall_time_s", "steps_per_s", "git_commit")}


def learning_curve(study: StudyConfig, run_dir: Path) -> dict[str, list[float]]:
    """The periodic evaluations on ``curve_suite``: env steps, fall rate (an episode shorter than
    the env's ``max_episode_steps`` fell), mean return."""
    from agents.envs import build_env

    env = build_env(study.env_id, {**study.env_kwargs, "scenario": study.curve_suite})
    try:
        full = env.unwrapped.max_episode_steps
    finally:
        env.close()
    path = run_dir / EVALUATIONS
    if not path.is_file():
        return {"timesteps": [], "fall_rate": [], "mean_return": []}
    with np.load(path) as data:
        steps, results, lengths = data["timesteps"], data["results"], data["ep_lengths"]
    return {"timesteps": [int(t) for t in steps], "fall_rate": [float(np.mean(l < full)) for l in lengths],
            "mean_return": [float(np.mean(r)) for r in results]}


def suite_scores(study: StudyConfig, run_dir: Path) -> dict[str, dict[str, Any]]:
    """Policy and backbone alone (with ``baseline_env_kwargs``) on every suite (paired episodes): per arm the fall rate, mean
    return, posture RMS (rad), the per-episode falls and the policy's chatter (mean |a_t - a_{t-1}|,
    action units), share of action power above 5 Hz and that motion's RMS (agents.smoothness)."""
    from agents.evaluate import evaluate_suite, suite_variants

    variants = {label: {**study.env_kwargs, **v} for label, v in suite_variants(list(study.suites)).items()}
    results, _ = evaluate_suite(run_dir, variants, episodes=study.episodes, seed=study.eval_seed,
                                baseline_overrides=study.baseline_env_kwargs or None)
    keep = ("fall_rate", "mean_return", "posture_rms", "falls", "chatter", "high_freq_power", "high_freq_rms")
    return {label: {"policy": {k: r["policy"].get(k) for k in keep},
                    "backbone": {k: r["zero_action"].get(k) for k in keep}} for label, r in results.items()}


# ---- the study ----------------------------------------------------------------------------------
@dataclass
class Args:
    """Run the backbone x policy study of a study file on Ray Tune and write its report."""

    study: str = field(default="", metadata={"positional": True})
    """Study file (configs/studies/<name>.yml)."""
    out: str | None = None
    """Study folder (default: runs/studies/<name>); the report goes to OUT/learning.md unless the study names one."""
    address: str | None = None
    """Ray cluster address (default: a local Ray instance with the study's num_cpus)."""
    resume: bool = False
    """Continue the study in OUT after a kill: Tune's restore plus each trial's checkpoints."""


def default_dir(study: StudyConfig) -> Path:
    """A study's folder when no ``--out`` is given: ``runs/studies/<name>`` in the checkout."""
    return ROOT / "runs" / "studies" / study.name


def study_dir(study: StudyConfig, args: Args) -> Path:
    return Path(args.out) if args.out else default_dir(study)


def report_path(study: StudyConfig, out: Path, args: Args) -> Path:
    """``OUT/learning.md`` with ``--out``; else the study's ``report`` (default the same)."""
    if args.out is None and study.report:
        return study.path(study.report)
    return out / "learning.md"


def prepare(study: StudyConfig, out: Path, resume: bool) -> None:
    """Claim the study folder: a new one must be empty or absent; ``--resume`` needs the same
    study as the one saved there. ``ValueError`` saying which."""
    saved = out / STUDY_FILE
    if resume:
        if not saved.is_file():
            raise ValueError(f"--resume: {saved} is missing: no study to resume in {out}")
        was = study_from_dict(yamlfile.read(saved), str(saved))
        if was != study:
            diff = sorted(k for k in study_to_dict(study) if study_to_dict(study)[k] != study_to_dict(was)[k])
            raise ValueError(f"--resume: the study file differs from {saved} in {diff}; a study resumes as it was started")
        return
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"--out {out}: not empty; give --resume to continue the study there, or another --out")
    out.mkdir(parents=True, exist_ok=True)
    write_text(saved, yaml.safe_dump(study_to_dict(study), sort_keys=False))


def run_study(study: StudyConfig, out: Path, address: str | None = None, resume: bool = False) -> list[dict[str, Any]]:
    """Run (or resume) every trial on Ray Tune; returns the trials' scores read back from Tune."""
    import ray
    from ray import tune

    out = out.resolve()
    temp = None
    if address is None:   # short (Ray's socket paths), one per study folder: a resume reuses and removes a killed run's
        temp = Path("/tmp") / f"ray-study-{hashlib.sha1(str(out).encode()).hexdigest()[:12]}"
        temp.mkdir(exist_ok=True)
    pythonpath = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])
    try:
        init = dict(include_dashboard=False, log_to_driver=False, runtime_env={"env_vars": {"PYTHONPATH": pythonpath}})
        if address is None:
            ray.init(num_cpus=study.num_cpus, _temp_dir=str(temp), **init)
        else:
            ray.init(address=address, **init)
        # The trainable by reference to this module, imported in the trial's process: under `python -m
        # agents.study` this module is __main__, which Ray would pickle by value, without the globals
        # that StudyConfig's type hints name (propgc_env.fields reads them).
        from agents import study as module
        trainable = tune.with_resources(module.run_trial, {"cpu": 1})
        path = out / TUNE_DIR
        if resume and tune.Tuner.can_restore(str(path)):
            tuner = tune.Tuner.restore(str(path), trainable, resume_unfinished=True, resume_errored=True)
        else:
            space = {"study": study_to_dict(study), "out": str(out), "cell": tune.grid_search(study.trials())}
            tuner = tune.Tuner(trainable, param_space=space,
                               tune_config=tune.TuneConfig(max_concurrent_trials=None, reuse_actors=False),
                               run_config=tune.RunConfig(name=TUNE_DIR, storage_path=str(out), verbose=1,
                                                         failure_config=tune.FailureConfig(max_failures=1)))
        grid = tuner.fit()
        errors = [r.error for r in grid if r.error is not None]
        if errors:
            raise RuntimeError(f"{len(errors)} trial(s) failed (see {path}); the first: {errors[0]}")
        return collect(path)
    finally:
        ray.shutdown()
        if temp is not None:
            shutil.rmtree(temp, ignore_errors=True)


def collect(path: Path) -> list[dict[str, Any]]:
    """Every trial's last reported result, read from Tune's files in ``path``."""
    from ray.tune import ExperimentAnalysis

    analysis = ExperimentAnalysis(str(path))
    results = []
    for trial in analysis.trials:
        r = trial.last_result
        if not r or "suites" not in r:
            raise RuntimeError(f"{path}: trial {trial.trial_id} has no scores; run the study again with --resume")
        results.append({k: r[k] for k in ("backbone", "seed", "name", "n_timesteps", "wall_time_s", "steps_per_s",
                                          "git_commit", "curve", "suites")})
    return sorted(results, key=lambda r: r["name"])


def capture_ratios(study: StudyConfig) -> list[float] | None:
    """Per paired episode of the study's targets suite (``hard``, else the curve suite): its
    strongest push's capture ratio (:func:`propgc_env.experiments.suites.capture_ratios`); None
    when the study scores neither."""
    from agents.study_report import targets_suite
    from propgc_env.experiments.suites import capture_ratios as ratios

    suite = targets_suite(study)
    if suite is None:
        return None
    return ratios(suite, study.episodes, study.eval_seed, study.env_id, dict(study.env_kwargs))


def load_ratios(study: StudyConfig) -> dict[str, list[float]]:
    """Per suite of the study that hangs a load in any of its paired episodes: per episode, its
    heaviest load's static COM shift over the support margin
    (:func:`propgc_env.experiments.suites.load_ratios`)."""
    from propgc_env.experiments.suites import load_ratios as ratios

    out = {s: ratios(s, study.episodes, study.eval_seed, study.env_id, dict(study.env_kwargs)) for s in study.suites}
    return {s: r for s, r in out.items() if any(x > 0.0 for x in r)}


def main(argv: list[str] | None = None) -> None:
    from agents.study_report import write_report

    args = parse_args(Args, argv)
    try:
        study = load_study(args.study)
        out = study_dir(study, args)
        prepare(study, out, args.resume)
    except ValueError as e:
        print(f"agents.study: error: {e}", file=sys.stderr)
        sys.exit(2)
    t = time.perf_counter()
    results = run_study(study, out, args.address, args.resume)
    report = write_report(study, results, report_path(study, out, args), runs_dir=out / RUNS_DIR,
                          capture=capture_ratios(study), loads=load_ratios(study))
    print(f"[study] {len(results)} trials in {time.perf_counter() - t:.0f} s; wrote {report}", flush=True)


if __name__ == "__main__":
    main()
