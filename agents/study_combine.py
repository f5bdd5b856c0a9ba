"""One report of several finished studies that differ only in their backbones.

    python -m agents.study_combine runs/studies/A runs/studies/B --report docs/learning_AB.md

A study on the backbones it lacks, with the same budget, seeds, suites, paired episodes and
recipe, extends an earlier one without training its trials again. Each study folder's
``study.yml`` must equal the first's in every field but ``name``, ``backbones`` and ``report``
(a ``ValueError`` names the fields that differ), and no backbone may be in two of them. The
report is :func:`agents.study_report.write_report`'s, from each study's ``scores/`` and
``runs/``, written atomically to ``--report`` with its figures beside it. ``--partial`` reports
the trials finished so far (a study still running, or one cut short): the report names the
trials it leaves out.
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from propgc_env import yamlfile
from agents.cli import parse_args
from agents.runs import read_json
from agents.study import (RUNS_DIR, SCORES_DIR, STUDY_FILE, StudyConfig, capture_ratios, load_ratios, study_from_dict,
                          study_to_dict)

FREE_FIELDS = ("name", "backbones", "report")
"""The fields in which combined studies may differ."""


@dataclass
class Args:
    """Write one report of several finished studies that differ only in their backbones."""

    studies: list[str] = field(default_factory=list, metadata={"positional": True})
    """Study folders (runs/studies/<name>: study.yml, scores/, runs/), the first one's backbones first."""
    report: str = ""
    """The report to write (markdown; its figures beside it, named after its stem)."""
    partial: bool = False
    """Report the trials that have scores and name the others, instead of refusing an unfinished study."""


def combine(folders: list[Path], partial: bool = False) -> tuple[StudyConfig, list[dict[str, Any]], list[Path],
                                                                list[str]]:
    """The combined study (the first one's, with every study's backbones in order and the name
    ``A+B``), every trial's scores, the studies' run folders and the trials left out (``partial``:
    those without scores yet; else none); ``ValueError`` when a folder is not a study, a study is
    not finished (without ``partial``; with it, when no trial has scores) or the studies differ in
    more than their backbones."""
    if len(folders) < 2:
        raise ValueError(f"give at least two study folders, got {len(folders)}")
    studies = []
    for folder in folders:
        saved = folder / STUDY_FILE
        if not saved.is_file():
            raise ValueError(f"{folder}: no {STUDY_FILE}: not a study folder")
        studies.append(study_from_dict(yamlfile.read(saved), str(saved)))
    first = study_to_dict(studies[0])
    for folder, study in zip(folders[1:], studies[1:]):
        other = study_to_dict(study)
        diff = sorted(k for k in first if k not in FREE_FIELDS and first[k] != other[k])
        if diff:
            raise ValueError(f"{folder}: differs from {folders[0]} in {diff}; only {list(FREE_FIELDS)} may differ")
    backbones = [b for s in studies for b in s.backbones]
    twice = sorted({b for b in backbones if backbones.count(b) > 1})
    if twice:
        raise ValueError(f"backbones {twice} are in more than one study")
    results, missing = [], []
    for folder, study in zip(folders, studies):
        for cell in study.trials():
            scores = folder / SCORES_DIR / f"{cell['name']}.json"
            if scores.is_file():
                results.append(read_json(scores))
            elif partial:
                missing.append(f"{study.name}/{cell['name']}")
            else:
                raise ValueError(f"{folder}: trial {cell['name']} has no scores ({scores}): the study is not finished "
                                 "(--partial reports the finished trials)")
    if not results:
        raise ValueError("no trial of these studies has scores yet")
    combined = dataclasses.replace(studies[0], name="+".join(s.name for s in studies), backbones=tuple(backbones))
    return combined, results, [folder / RUNS_DIR for folder in folders], missing


def main(argv: list[str] | None = None) -> None:
    from agents.study_report import write_report

    args = parse_args(Args, argv)
    try:
        if not args.report:
            raise ValueError("--report is required")
        study, results, runs, missing = combine([Path(s) for s in args.studies], args.partial)
    except ValueError as e:
        print(f"agents.study_combine: error: {e}", file=sys.stderr)
        sys.exit(2)
    report = write_report(study, results, Path(args.report), runs_dir=runs, capture=capture_ratios(study),
                          loads=load_ratios(study), missing=missing,
                          reproduce=f"python -m agents.study_combine {' '.join(args.studies)} --report {args.report}"
                                    + (" --partial" if args.partial else ""))
    print(f"[study_combine] {len(results)} trials of {len(args.studies)} studies; wrote {report}", flush=True)


if __name__ == "__main__":
    main()
