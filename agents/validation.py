"""Validation scores of finished studies' trials, pooled into arms by recipe (issue 19's seed-to-ship question).

    python -m agents.validation runs/studies/A runs/studies/A_more runs/studies/B --out runs/validation/AB
        [--scenario train] [--episodes 30] [--seed 50000]

*Validation* episodes are the training mixture at seeds that neither training nor any evaluation
suite uses: here a study's ``train_scenario`` (or ``--scenario``), episode i reset with
``--seed`` + i, as ``agents.evaluate RUN --scenario S --episodes N --seed K --zero-action
--baseline-env-kwargs <the study's baseline_env_kwargs> --vec batched`` scores them (the same call).
The evaluation suites' episodes (``eval_seed`` + i, i < ``episodes``) are refused as validation ones.

For each study folder and each of its trials with a final policy it writes
``OUT/<study name>/<trial>.json`` (atomically): that evaluation's result, the model's SHA-256 and
the settings. A file already there for the same model and settings is reused, not recomputed;
nothing is written into the study folders.

Trials are pooled into **arms** by recipe: studies with the same env, algorithm, hyperparameter
file, budget, training scenario, env kwargs, training overrides and baseline (a study and its
``_more`` seeds) form one arm per backbone. ``OUT/README.md`` holds, per arm, each seed's posture
RMS ratio (policy over the backbone alone, paired episodes), its mean ± s.e. over seeds (s.e. =
std (ddof 1) / sqrt(seeds)), the falls, chatter and motion above 5 Hz; the arms ranked by their
mean ratio, each with its difference from the best and whether that difference is within 2 s.e.
(sqrt(se_best^2 + se_arm^2)); and every trial. It picks nothing: which rule ships a seed is the
issue's open decision.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from propgc_env import yamlfile
from propgc_env.atomic import write_text
from agents.cli import parse_args
from agents.jsonio import write_json
from agents.runs import MODEL, read_json
from agents.study import RUNS_DIR, STUDY_FILE, StudyConfig, study_from_dict
from agents.study_report import mean_se

DEFAULT_SEED = 50_000
"""Base reset seed of the validation episodes (the evaluation suites start at 20000)."""

RECIPE = ("env_id", "algo", "agent_config", "n_timesteps", "train_scenario", "env_kwargs", "train_overrides",
          "baseline_env_kwargs")
"""The study fields that make an arm: studies equal in all of them (and a backbone) pool their seeds."""

TIE_SE = 2.0
"""Arms whose mean ratio is within this many standard errors of the difference from the best are tied."""


@dataclass(frozen=True)
class Trial:
    """One trial's validation score."""

    arm: str
    study: str
    name: str
    seed: int
    posture_ratio: float
    policy_falls: float
    backbone_falls: float
    chatter: float
    high_freq_power: float
    high_freq_rms: float
    return_ratio: float


@dataclass(frozen=True)
class Arm:
    """An arm's trials and their means (ratio with its s.e.)."""

    label: str
    trials: tuple[Trial, ...]

    def ratio(self) -> tuple[float, float]:
        return mean_se([t.posture_ratio for t in self.trials])

    def mean(self, key: str) -> float:
        return float(sum(getattr(t, key) for t in self.trials) / len(self.trials))


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_study(folder: Path) -> StudyConfig:
    """The study saved in ``folder`` (its ``study.yml``); ``ValueError`` naming what is missing."""
    path = folder / STUDY_FILE
    if not path.is_file():
        raise ValueError(f"{folder}: no {STUDY_FILE}: not a study folder (agents.study writes one)")
    return study_from_dict(yamlfile.read(path), str(path))


def recipe_key(study: StudyConfig, backbone: str) -> str:
    """The arm a study's trials of ``backbone`` belong to (:data:`RECIPE`), as a canonical string."""
    return json.dumps({**{k: getattr(study, k) for k in RECIPE}, "backbone": backbone}, sort_keys=True)


def settings(study: StudyConfig, scenario: str | None, episodes: int, seed: int) -> dict[str, Any]:
    """What a validation result depends on besides the model; ``ValueError`` if its episodes
    overlap the study's evaluation episodes."""
    first, last = seed, seed + episodes - 1
    if first <= study.eval_seed + study.episodes - 1 and study.eval_seed <= last:
        raise ValueError(f"--seed {seed} with --episodes {episodes}: seeds {first}-{last} overlap study "
                         f"{study.name}'s evaluation episodes ({study.eval_seed}-{study.eval_seed + study.episodes - 1})")
    return {"scenario": scenario or study.train_scenario, "episodes": episodes, "seed": seed,
            "baseline_env_kwargs": dict(study.baseline_env_kwargs)}


def validate_trial(run_dir: Path, record_path: Path, wanted: dict[str, Any]) -> dict[str, Any]:
    """The validation record of the policy in ``run_dir`` (``record_path`` reused when it holds the
    same model and settings, else computed and written atomically)."""
    from agents.evaluate import evaluate_run

    digest = sha256(run_dir / MODEL)
    saved = read_json(record_path)
    if saved is not None and saved.get("model_sha256") == digest and saved.get("settings") == wanted:
        return saved
    result = evaluate_run(run_dir, wanted["episodes"], {"scenario": wanted["scenario"]}, zero_action=True,
                          seed=wanted["seed"], vec="batched", baseline_overrides=wanted["baseline_env_kwargs"] or None)
    record = {"run_dir": str(run_dir.resolve()), "model_sha256": digest, "settings": wanted, "result": result}
    record_path.parent.mkdir(parents=True, exist_ok=True)
    write_json(record_path, record)
    return record


def trial_row(arm: str, study: str, name: str, seed: int, result: dict[str, Any]) -> Trial:
    """A :class:`Trial` from an ``agents.evaluate`` result with its zero-action arm; ``ValueError``
    for a result without that arm or without a finite posture RMS ratio (a baseline without
    posture error)."""
    if not all(isinstance(result.get(k), dict) for k in ("policy", "zero_action", "gain")):
        raise ValueError(f"{study}/{name}: its validation result has no policy, zero_action and gain entries")
    p, z, g = result["policy"], result["zero_action"], result["gain"]
    ratio = g.get("posture_rms_ratio")
    if ratio is None or not math.isfinite(ratio):
        raise ValueError(f"{study}/{name}: no finite posture RMS ratio in its validation result ({ratio!r})")

    def num(x: Any) -> float:                   # a record's null (an unmeasured NaN) as NaN
        return math.nan if x is None else float(x)
    return Trial(arm=arm, study=study, name=name, seed=seed, posture_ratio=float(ratio),
                 policy_falls=num(p["fall_rate"]), backbone_falls=num(z["fall_rate"]), chatter=num(p.get("chatter")),
                 high_freq_power=num(p.get("high_freq_power")), high_freq_rms=num(p.get("high_freq_rms")),
                 return_ratio=num(p["mean_return"]) / num(z["mean_return"]))


def collect(folders: Sequence[Path], out: Path, scenario: str | None, episodes: int,
            seed: int) -> tuple[list[Arm], list[str]]:
    """Every finished trial of the study ``folders`` scored (or read back) into ``out``, pooled into
    arms in the order first met, each labelled by its first study (and how many more) and its
    backbone; and the trials without a final policy, as ``study/trial``."""
    studies = [(Path(f), read_study(Path(f))) for f in folders]
    names = [s.name for _, s in studies]
    if len(set(names)) != len(names):
        raise ValueError(f"the study folders hold studies of the same name: {names}")
    # every study's settings first, so that an overlap is refused before the first episode
    wanted = [settings(study, scenario, episodes, seed) for _, study in studies]
    scored: dict[str, list[tuple[str, dict[str, Any], dict[str, Any]]]] = {}   # arm key -> (study, cell, result)
    missing = []
    for (folder, study), study_settings in zip(studies, wanted):
        for cell in study.trials():
            run_dir = folder / RUNS_DIR / cell["name"]
            if not (run_dir / MODEL).is_file():
                missing.append(f"{study.name}/{cell['name']}")
                continue
            record = validate_trial(run_dir, out / study.name / f"{cell['name']}.json", study_settings)
            scored.setdefault(recipe_key(study, cell["backbone"]), []).append((study.name, cell, record["result"]))
    if not scored:
        raise ValueError(f"no trial of {[str(f) for f, _ in studies]} has a final policy ({MODEL}) to validate")
    arms = []
    for key, rows in scored.items():
        studies_of_arm = list(dict.fromkeys(study for study, _, _ in rows))
        more = len(studies_of_arm) - 1
        label = f"{studies_of_arm[0]}{f' (+{more} more)' if more else ''}, {json.loads(key)['backbone']}"
        trials = [trial_row(label, study, cell["name"], cell["seed"], result) for study, cell, result in rows]
        arms.append(Arm(label, tuple(sorted(trials, key=lambda t: t.seed))))
    return arms, missing


def ranking(arms: Sequence[Arm]) -> list[tuple[Arm, float, float, bool | None]]:
    """The arms by mean ratio, lowest first: (arm, difference from the best, s.e. of that
    difference, tied with the best: within :data:`TIE_SE` s.e.; None where an arm has one seed)."""
    ordered = sorted(arms, key=lambda a: a.ratio()[0])
    best, best_se = ordered[0].ratio()
    rows = []
    for arm in ordered:
        m, se = arm.ratio()
        diff_se = math.sqrt(best_se ** 2 + se ** 2) if arm is not ordered[0] else 0.0
        tied = None if math.isnan(diff_se) else (m - best <= TIE_SE * diff_se)
        rows.append((arm, m - best, diff_se, tied))
    return rows


def _pm(m: float, se: float, fmt: str = "{:.3f}") -> str:
    return fmt.format(m) + ("" if math.isnan(se) else " ± " + fmt.format(se))


def report(arms: Sequence[Arm], missing: Sequence[str], scenario: str | None, episodes: int, seed: int,
           command: str) -> str:
    """The markdown report (module docstring)."""
    where = f"`{scenario}`" if scenario else "each study's `train_scenario`"
    lines = ["# Validation scores by arm", "",
             f"Episodes: {where}, {episodes} per trial, episode i reset with seed {seed} + i; the policy against "
             "the backbone alone (zero action with the study's `baseline_env_kwargs`) on the same episodes. "
             f"Command: `{command}`.", "",
             "| arm | seeds | posture RMS ratio per seed | mean ± s.e. | policy falls per seed | backbone alone falls "
             "| chatter | power above 5 Hz | RMS above 5 Hz | return / alone's |",
             "| --- " * 10 + "|"]
    for arm in arms:
        ts = arm.trials
        falls_alone = sorted({f"{t.backbone_falls:.0%}" for t in ts})
        lines.append(
            f"| {arm.label} | {', '.join(str(t.seed) for t in ts)} | {', '.join(f'{t.posture_ratio:.3f}' for t in ts)} "
            f"| {_pm(*arm.ratio())} | {', '.join(f'{t.policy_falls:.0%}' for t in ts)} | {', '.join(falls_alone)} "
            f"| {arm.mean('chatter'):.4f} | {arm.mean('high_freq_power'):.0%} | {arm.mean('high_freq_rms'):.4f} "
            f"| {arm.mean('return_ratio'):.3f} |")
    lines += ["", f"## Arms by mean ratio (tied: within {TIE_SE:g} s.e. of the difference from the best)", "",
              "| arm | mean ratio | difference from the best | s.e. of the difference | tied with the best |",
              "| --- | --- | --- | --- | --- |"]
    for arm, diff, diff_se, tied in ranking(arms):
        tie = "n/a (one seed)" if tied is None else ("yes" if tied else "no")
        lines.append(f"| {arm.label} | {arm.ratio()[0]:.3f} | {diff:+.3f} | {diff_se:.3f} | {tie} |")
    lines += ["", "## Every trial", "",
              "| arm | trial | posture RMS ratio | policy falls | backbone alone falls | chatter | power above 5 Hz |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for arm in arms:
        for t in arm.trials:
            lines.append(f"| {arm.label} | {t.study}/{t.name} | {t.posture_ratio:.3f} | {t.policy_falls:.0%} "
                         f"| {t.backbone_falls:.0%} | {t.chatter:.4f} | {t.high_freq_power:.0%} |")
    if missing:
        lines += ["", f"Trials without a final policy (not scored): {', '.join(missing)}."]
    return "\n".join(lines) + "\n"


@dataclass
class Args:
    """Score finished studies' trials on validation episodes and pool them into arms by recipe."""

    studies: list[str] = field(default_factory=list, metadata={"positional": True})
    """Study folders (runs/studies/<name>: study.yml, runs/)."""
    out: str = ""
    """Folder for the per-trial records (OUT/<study>/<trial>.json, reused when current) and OUT/README.md."""
    scenario: str | None = None
    """The validation scenario (default: each study's train_scenario)."""
    episodes: int = 30
    """Validation episodes per trial and arm, >= 1."""
    seed: int = DEFAULT_SEED
    """Episode i is reset with seed + i; must not overlap a study's evaluation episodes."""

    def __post_init__(self) -> None:
        if not self.studies:
            raise ValueError("give at least one study folder")
        if not self.out:
            raise ValueError("--out is required: the folder for the validation records and the report")
        if self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")
        if self.seed < 0:
            raise ValueError(f"--seed must be >= 0, got {self.seed}")


def main(argv: list[str] | None = None) -> None:
    args = parse_args(Args, argv)
    out = Path(args.out)
    for folder in args.studies:
        if out.resolve().is_relative_to(Path(folder).resolve()):
            print(f"agents.validation: error: --out {out} is inside the study folder {folder}: "
                  "nothing is written into a study folder", file=sys.stderr)
            sys.exit(2)
    try:
        arms, missing = collect([Path(f) for f in args.studies], out, args.scenario, args.episodes, args.seed)
    except (OSError, ValueError) as e:           # a missing or bad study folder, unreadable records
        print(f"agents.validation: error: {' '.join(str(e).split())}", file=sys.stderr)
        sys.exit(2)
    command = "python -m agents.validation " + " ".join(
        [*args.studies, "--out", args.out, *(["--scenario", args.scenario] if args.scenario else []),
         "--episodes", str(args.episodes), "--seed", str(args.seed)])
    text = report(arms, missing, args.scenario, args.episodes, args.seed, command)
    print(text, end="")
    write_text(out / "README.md", text)


if __name__ == "__main__":
    main()
