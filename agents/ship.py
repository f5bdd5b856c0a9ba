"""Ship one trial of a finished study as a policy in ``models/``, with its card.

    python -m agents.ship runs/studies/backbones proportional_blend_s0 --out models/ppo_hrp4_class_v2_proportional_blend

Copies the trial's final policy and its records out of the study folder (``model.zip``,
``vecnormalize.pkl``, ``config.yml``, ``args.yml``, ``run.json``, ``evaluations.npz``,
``progress.csv``; not ``best/``, ``checkpoints/`` or ``tb/``), its scores as ``scores.json`` (what
the study measured, policy and backbone alone on every suite), and writes ``CARD.md``: what it was
trained on, the budget, wall time, seed and commit, the suite scores, and the failure cases (the
suites where it still falls, the episodes it made fall that the backbone alone survives). Every
number on the card comes from those files. ``--out`` must not exist: the folder is written
whole into a temporary sibling and renamed (:func:`propgc_env.atomic.new_folder`).
"""

from __future__ import annotations

import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


from agents.cli import parse_args
from agents.jsonio import write_json
from agents.runs import RUN_JSON, read_json
from propgc_env import yamlfile
from propgc_env.atomic import new_folder, write_text

POLICY_FILES = ("model.zip", "vecnormalize.pkl", "config.yml", "args.yml", RUN_JSON, "evaluations.npz", "progress.csv")
"""What a shipped policy folder holds from its run folder (``vecnormalize.pkl`` where the run normalised)."""


@dataclass
class Args:
    """Ship one trial of a finished study as a policy folder with a card."""

    study_dir: str = field(default="", metadata={"positional": True})
    """The study folder (``runs/studies/<name>``: ``study.yml``, ``runs/``, ``scores/``)."""
    trial: str = field(default="", metadata={"positional": True})
    """The trial's name, ``<backbone>_s<seed>``."""
    out: str = ""
    """The policy folder to create (must not exist), e.g. models/ppo_hrp4_class_v2_direct."""


def _trial_files(study_dir: Path, trial: str) -> tuple[dict[str, Any], dict[str, Any], Path]:
    """(study config, the trial's scores, its run folder); ``ValueError`` saying what is missing."""
    study_file, scores_file, run_dir = (study_dir / "study.yml", study_dir / "scores" / f"{trial}.json",
                                        study_dir / "runs" / trial)
    for p in (study_file, scores_file, run_dir / "model.zip"):
        if not p.exists():
            raise ValueError(f"{p} is missing: ship a trial of a study that has finished it")
    return yamlfile.read(study_file), read_json(scores_file), run_dir


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def card(study: dict[str, Any], scores: dict[str, Any], run: dict[str, Any], name: str) -> str:
    """The card's markdown, from the study config, the trial's scores and its ``run.json``."""
    suites = scores["suites"]
    rows = ["| suite | policy falls | backbone alone falls | policy return | backbone return | policy posture RMS (rad) "
            "| backbone posture RMS (rad) | fell where the backbone alone did not | policy chatter | power above 5 Hz |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    failures, calm = [], []
    for suite, s in suites.items():
        p, b = s["policy"], s["backbone"]
        worse = [i for i, (fp, fb) in enumerate(zip(p["falls"], b["falls"])) if fp and not fb]
        chatter, hf = p.get("chatter"), p.get("high_freq_power")
        rows.append(f"| {suite} | {_pct(p['fall_rate'])} | {_pct(b['fall_rate'])} | {p['mean_return']:.1f} | "
                    f"{b['mean_return']:.1f} | {p['posture_rms']:.4f} | {b['posture_rms']:.4f} | {len(worse)} | "
                    f"{'n/a' if chatter is None else f'{chatter:.3f}'} | {'n/a' if hf is None else _pct(hf)} |")
        if b["fall_rate"] == 0 and p["mean_return"] < b["mean_return"]:
            calm.append(f"{suite} {p['mean_return']:.0f} / {b['mean_return']:.0f}")
        if p["fall_rate"] > 0.05 or worse:
            seeds = ", ".join(str(study["eval_seed"] + i) for i in worse)
            failures.append(f"- `{suite}`: falls in {_pct(p['fall_rate'])} of the episodes (backbone alone "
                            f"{_pct(b['fall_rate'])})" + (f"; falls where the backbone alone stands in episodes "
                                                          f"with reset seeds {seeds}" if worse else "") + ".")
    if calm:
        failures.append("- Where the backbone alone never falls, the policy's return is lower than the backbone "
                        f"alone's (policy / backbone): {', '.join(calm)}.")
    env_kwargs = {**study.get("env_kwargs", {}), "backbone": scores["backbone"], "scenario": study["train_scenario"]}
    wall = run.get("wall_time_s")
    commit = run.get("git_commit") or "unknown"
    lines = [
        f"# `{name}`: {study['algo'].upper()} residual policy on the `{scores['backbone']}` backbone", "",
        f"Shipped from trial `{scores['name']}` of the study `{study['name']}` (`python -m agents.study "
        f"configs/studies/{study['name']}.yml`; report: `{study.get('report') or 'learning.md in the study folder'}`) "
        "with `python -m agents.ship`.", "",
        "| | |", "| --- | --- |",
        f"| env id | `{study['env_id']}` |",
        f"| trained on | {', '.join(f'`{k}={v}`' for k, v in env_kwargs.items())} |",
        f"| algorithm | SB3 {study['algo'].upper()}, hyperparameters in [`config.yml`](config.yml) |",
        *([f"| training overrides | {', '.join(f'`{k}={v}`' for k, v in study['train_overrides'].items())} |"]
          if study.get("train_overrides") else []),
        f"| seed | {scores['seed']} |",
        f"| budget | {scores['n_timesteps']:,} env steps |",
        f"| wall time | {wall:.0f} s at {scores['steps_per_s']:.0f} steps/s (2-core CPU, one CPU per trial) |"
        if wall else "| wall time | not recorded |",
        f"| code | git commit `{str(commit)[:12]}`"
        + (" with uncommitted changes in the working tree" if str(commit).endswith("-dirty") else "")
        + "; env fingerprint in [`run.json`](run.json) |", "",
        "## Scores", "",
        f"{study['episodes']} deterministic episodes per suite, episode i reset with seed {study['eval_seed']} + i for "
        "both arms (policy and the backbone alone, zero action): paired. Chatter: the policy's mean "
        "|a_t - a_{t-1}| (action units) and the share of its action power above 5 Hz (agents.smoothness).", "",
        *rows, "",
        "## Known failure cases", "",
        *(failures or ["- none on these suites (falls <= 5 % and no episode made to fall)."]), "",
        "**Trust.** `model.zip` and `vecnormalize.pkl` hold pickles: load them only from a trusted source "
        "(this repository).", "",
    ]
    return "\n".join(lines)


def ship(study_dir: Path, trial: str, out: Path) -> Path:
    study, scores, run_dir = _trial_files(study_dir, trial)
    run = read_json(run_dir / RUN_JSON) or {}
    with new_folder(out) as tmp:
        for f in POLICY_FILES:
            if (run_dir / f).is_file():
                shutil.copy2(run_dir / f, tmp / f)
        write_json(tmp / "scores.json", scores)
        write_text(tmp / "CARD.md", card(study, scores, run, out.name))
    return out


def main(argv: list[str] | None = None) -> None:
    args = parse_args(Args, argv)
    if not args.out:
        print("agents.ship: error: --out is required", file=sys.stderr)
        sys.exit(2)
    try:
        path = ship(Path(args.study_dir), args.trial, Path(args.out))
    except (ValueError, FileExistsError) as e:
        print(f"agents.ship: error: {e}", file=sys.stderr)
        sys.exit(2)
    print(f"[ship] {path}")


if __name__ == "__main__":
    main()
