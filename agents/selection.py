"""Compare the arms of a selection study (issue 19) and pick one by a rule fixed before the runs.

    python -m agents.selection configs/studies/selection/*.yml [--out docs/selection/README.md]

Each arm is a study file (:mod:`agents.study`) that scores its policies on *validation* episodes
(its ``suites`` and ``eval_seed``: the training mixture at seeds no training env and no evaluation
suite uses). For every arm and suite the table gives, mean over the arm's seeds, from the study's
``scores/`` files: falls of the policy and of the backbone alone (the same episodes), the policy's
posture RMS over the backbone alone's, its chatter (mean ``|a_t - a_{t-1}|``, action units) and
share of action power above 5 Hz, and its return over the backbone alone's (within an arm; arms
with another reward, e.g. another ``posture_sigma``, have returns of another scale).

**The rule** (:func:`select`), in order, on the first suite:

1. arms whose policy falls no more often than the backbone alone;
2. of those, the lowest posture RMS ratio;
3. every arm within :data:`POSTURE_TIE` of that ratio ties; of the tied, the lowest chatter.

With no arm passing step 1 there is no choice: the report says so.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from propgc_env.atomic import write_text
from agents.cli import parse_args
from agents.runs import read_json
from agents.study import SCORES_DIR, StudyConfig, default_dir, load_study

POSTURE_TIE = 0.05
"""Posture RMS ratios this close to the best tie (step 3 of the rule)."""


@dataclass(frozen=True)
class ArmRow:
    """One arm on one suite, means over its seeds."""

    arm: str
    suite: str
    seeds: int
    policy_falls: float
    backbone_falls: float
    posture_ratio: float
    chatter: float
    high_freq_power: float
    return_ratio: float


def _mean(values: Sequence[float]) -> float:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def arm_rows(study: StudyConfig, scores: list[dict[str, Any]]) -> list[ArmRow]:
    """The rows of one arm (study) from its trials' scores, one per suite."""
    arm = study.name.removeprefix("select_")
    rows = []
    for suite in study.suites:
        cells = [s["suites"][suite] for s in scores if suite in s.get("suites", {})]
        if not cells:
            continue
        pol, bb = [c["policy"] for c in cells], [c["backbone"] for c in cells]
        rows.append(ArmRow(
            arm=arm, suite=suite, seeds=len(cells),
            policy_falls=_mean([p["fall_rate"] for p in pol]), backbone_falls=_mean([b["fall_rate"] for b in bb]),
            posture_ratio=_mean([p["posture_rms"] / b["posture_rms"] for p, b in zip(pol, bb)]),
            chatter=_mean([p.get("chatter") for p in pol]),
            high_freq_power=_mean([p.get("high_freq_power") for p in pol]),
            return_ratio=_mean([p["mean_return"] / b["mean_return"] for p, b in zip(pol, bb)])))
    return rows


def read_arm(path: str | Path) -> tuple[StudyConfig, list[dict[str, Any]]]:
    """A study file and the scores its trials have written so far (``runs/studies/<name>/scores``)."""
    study = load_study(path)
    folder = default_dir(study) / SCORES_DIR
    scores = [read_json(p) for p in sorted(folder.glob("*.json"))] if folder.is_dir() else []
    return study, scores


def select(rows: list[ArmRow]) -> tuple[str | None, str]:
    """The arm the rule (module docstring) picks among ``rows`` of one suite, and why in words."""
    safe = [r for r in rows if r.policy_falls <= r.backbone_falls]
    if not safe:
        return None, "no arm's policy falls no more often than the backbone alone: no choice"
    best = min(r.posture_ratio for r in safe)
    tied = [r for r in safe if r.posture_ratio <= best + POSTURE_TIE]
    pick = min(tied, key=lambda r: r.chatter)
    why = (f"{len(safe)} of {len(rows)} arms fall no more often than the backbone alone; lowest posture RMS "
           f"ratio x{best:.2f}; within {POSTURE_TIE} of it: {', '.join(r.arm for r in tied)}; lowest chatter of "
           f"those: {pick.arm} ({pick.chatter:.3f})")
    return pick.arm, why


def table(rows: list[ArmRow]) -> str:
    head = ("| arm | suite | seeds | falls, policy | falls, backbone alone | posture RMS / backbone's | "
            "chatter (mean abs. step) | power above 5 Hz | return / backbone's |")
    lines = [head, "| --- " * 9 + "|"]
    for r in rows:
        lines.append(f"| {r.arm} | {r.suite} | {r.seeds} | {r.policy_falls:.0%} | {r.backbone_falls:.0%} | "
                     f"x{r.posture_ratio:.2f} | {r.chatter:.3f} | {r.high_freq_power:.0%} | {r.return_ratio:.3f} |")
    return "\n".join(lines)


def report(paths: Sequence[str | Path]) -> str:
    """The comparison of the arms at ``paths`` (markdown), with the rule's pick."""
    rows, missing, first_suite = [], [], None
    for path in paths:
        study, scores = read_arm(path)
        first_suite = first_suite or study.suites[0]
        got = arm_rows(study, scores)
        rows += got
        if not got:
            missing.append(study.name)
    pick, why = select([r for r in rows if r.suite == first_suite])
    lines = ["# Selection study (issue 19)", "",
             "Validation episodes of the training mixture; every arm's study file is in "
             "`configs/studies/selection/`. Rerun: `bash configs/studies/selection/run.sh`.", "",
             table(rows), "",
             "One training seed per arm (a screen, not a study: differences of a few falls in 30 episodes are noise). "
             "Chatter and power above 5 Hz are of the policy's action a_t, before the env's action filter where an "
             "arm has one (the set points it applies move less).", "",
             f"**Rule** (agents/selection.py): {why}.", "",
             f"**Picked:** {pick if pick else 'none'}."]
    if missing:
        lines += ["", f"Arms without scores yet: {', '.join(missing)}."]
    return "\n".join(lines) + "\n"


@dataclass
class Args:
    """Compare the arms of a selection study and pick one by the fixed rule."""

    studies: list[str] = field(default_factory=list, metadata={"positional": True})
    """The arms' study files."""
    out: str | None = None
    """Write the report here (atomically) as well as printing it."""

    def __post_init__(self) -> None:
        if not self.studies:
            raise ValueError("give at least one arm's study file")


def main(argv: list[str] | None = None) -> None:
    args = parse_args(Args, argv)
    try:
        text = report(args.studies)
    except (OSError, ValueError) as e:           # a missing or bad study file, unreadable scores
        print(f"agents.selection: error: {' '.join(str(e).split())}", file=sys.stderr)
        sys.exit(2)
    print(text, end="")
    if args.out:
        path = Path(args.out)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(path, text)


if __name__ == "__main__":
    main()
