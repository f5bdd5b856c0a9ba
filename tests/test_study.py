"""The backbone x policy study (agents.study) on Ray Tune: the smoke study runs its two trials,
scores them on paired episodes (the backbone-alone arm is the same episode-for-episode as
``propgc analyse backbones``), and writes the report from Tune's results; a study killed with
SIGKILL mid-run finishes with ``--resume`` (a trial continues from its checkpoint); bad study
files name the field."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ray.tune")

from agents.study import ROOT, load_study, study_from_dict  # noqa: E402
from agents.study_report import mean_se  # noqa: E402

SMOKE = ROOT / "configs" / "studies" / "smoke.yml"
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}


def study_cmd(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "agents.study", str(SMOKE), "--out", str(out), *extra]


def run_study(out: Path, *extra: str, timeout: float = 300) -> subprocess.CompletedProcess:
    proc = subprocess.run(study_cmd(out, *extra), cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def check_report(out: Path) -> None:
    from agents.study import collect

    text = (out / "learning.md").read_text()
    for b in ("proportional_blend", "none"):
        assert f"| {b} | hard |" in text
    assert "## Conclusion" in text and "plain PD" in text
    assert "## Falls against the load's margin" in text        # hard's episodes 20000 and 20001 hang loads
    for png in ("learning_curves.png", "learning_hard.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    results = collect(out / "tune")                       # from Tune's files, not from memory
    assert sorted(r["name"] for r in results) == ["none_s0", "proportional_blend_s0"]
    for r in results:
        assert r["n_timesteps"] == 2048
        assert r["curve"]["timesteps"] == [1024, 2048]
        for arm in ("policy", "backbone"):
            s = r["suites"]["hard"][arm]
            assert len(s["falls"]) == 2 and s["fall_rate"] == sum(s["falls"]) / 2
            assert 0.0 < s["posture_rms"] < 0.5            # rad: a standing robot, not NaN
    return results


def test_smoke_study_trains_scores_paired_and_writes_the_report(tmp_path):
    from propgc_env.experiments.suites import run_cell

    out = tmp_path / "smoke"
    t = time.perf_counter()
    run_study(out)
    print(f"smoke study: {time.perf_counter() - t:.0f} s")
    results = check_report(out)
    # The zero-action arm is the backbone alone on the same seeded episodes as the analysis tool.
    blend = next(r for r in results if r["backbone"] == "proportional_blend")
    cell = run_cell("proportional_blend", 200, "hard", 2, seed=20_000, env_id=load_study(SMOKE).env_id)
    assert [int(f) for f in blend["suites"]["hard"]["backbone"]["falls"]] == cell.fell
    assert blend["suites"]["hard"]["backbone"]["posture_rms"] == pytest.approx(cell.posture_rms, rel=1e-6)
    # A second start in the same folder is refused, naming --resume.
    again = subprocess.run(study_cmd(out), cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and "not empty; give --resume" in again.stderr
    # The study split by backbone into two folders and combined again gives the same results table.
    halves = split_by_backbone(out, tmp_path)
    combined = tmp_path / "combined.md"
    proc = subprocess.run([sys.executable, "-m", "agents.study_combine", *map(str, halves), "--report", str(combined)],
                          cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert _results_table(combined) == _results_table(out / "learning.md")
    assert "agents.study_combine" in combined.read_text()
    # --partial: a trial without scores is left out and named; the rest is reported
    (halves[1] / "scores" / "none_s0.json").rename(tmp_path / "none_s0.json")
    interim = tmp_path / "interim.md"
    proc = subprocess.run([sys.executable, "-m", "agents.study_combine", *map(str, halves), "--report", str(interim),
                           "--partial"], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = interim.read_text()
    assert "**Interim report**: 1 trials had not finished" in text and "smoke_none/none_s0" in text
    assert "| proportional_blend | hard |" in text and "| none | hard |" not in text
    (tmp_path / "none_s0.json").rename(halves[1] / "scores" / "none_s0.json")
    check_validation(out, halves, tmp_path)


def split_by_backbone(out: Path, tmp_path: Path) -> list[Path]:
    """The study folder ``out`` as one folder per backbone (study.yml with that backbone alone, its
    trials' scores and run folders), as two studies that differ only in their backbones would be."""
    import shutil

    import yaml

    study = yaml.safe_load((out / "study.yml").read_text())
    folders = []
    for b in study["backbones"]:
        part = tmp_path / f"part_{b}"
        (part / "scores").mkdir(parents=True)
        (part / "runs").mkdir()
        (part / "study.yml").write_text(yaml.safe_dump({**study, "name": f"{study['name']}_{b}", "backbones": [b]}))
        for s in study["seeds"]:
            shutil.copy(out / "scores" / f"{b}_s{s}.json", part / "scores")
            (part / "runs" / f"{b}_s{s}").symlink_to(out / "runs" / f"{b}_s{s}")
        folders.append(part)
    return folders


def _results_table(report: Path) -> str:
    text = report.read_text()
    return text[text.index("## Results"):text.index("## Learning curves")]


def _study_folder(root: Path, **changes) -> Path:
    import yaml

    study = {**yaml.safe_load(SMOKE.read_text()), **changes}
    root.mkdir(parents=True)
    (root / "study.yml").write_text(yaml.safe_dump(study))
    return root


@pytest.mark.parametrize("second, what", [
    (dict(backbones=["none"], seeds=[1]), "seeds"),
    (dict(backbones=["none"], episodes=3), "episodes"),
    (dict(backbones=["proportional_blend"]), "more than one study"),
    (None, "not a study folder"),
])
def test_combined_studies_may_differ_only_in_their_backbones(tmp_path, second, what):
    from agents.study_combine import combine

    first = _study_folder(tmp_path / "a", backbones=["proportional_blend"])
    other = tmp_path / "b" if second is None else _study_folder(tmp_path / "b", **second)
    with pytest.raises(ValueError, match=what):
        combine([first, other])
    with pytest.raises(ValueError, match="no scores"):          # a study whose trials have not finished
        combine([first, _study_folder(tmp_path / "c", backbones=["none"])])
    with pytest.raises(ValueError, match="no trial of these studies has scores"):     # --partial, nothing finished
        combine([first, _study_folder(tmp_path / "d", backbones=["none"])], partial=True)


@pytest.mark.slow
def test_a_study_killed_mid_run_finishes_with_resume(tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen(study_cmd(out), cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        while not list((out / "runs").glob("*/checkpoints/step_*")):   # a trial has saved a checkpoint
            assert proc.poll() is None, "the study ended before its first checkpoint"
            assert time.monotonic() < deadline, "no checkpoint within 240 s"
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)           # the study and the Ray processes it started
        proc.wait()
    assert not (out / "learning.md").exists()
    run_study(out, "--resume")
    results = check_report(out)
    assert len(results) == 2
    resumed = [r for r in results if r["name"] and (out / "runs" / r["name"] / "run.json").read_text().count("from_step")]
    assert resumed, "no trial continued from its checkpoint"


def test_bad_study_files_name_the_field(tmp_path):
    good = load_study(SMOKE)
    assert good.backbones == ("proportional_blend", "none") and good.seeds == (0,)
    raw = {"name": "x", "backbones": ["none"], "seeds": [0], "n_timesteps": 10}
    with pytest.raises(ValueError, match="unknown field 'seed'"):
        study_from_dict({**raw, "seed": 1}, "s.yml")
    with pytest.raises(ValueError, match="'seeds' must be a non-empty list without repeats"):
        study_from_dict({**raw, "seeds": [0, 0]}, "s.yml")
    with pytest.raises(ValueError, match="'n_timesteps' must be an integer >= 1"):
        study_from_dict({**raw, "n_timesteps": 0}, "s.yml")
    with pytest.raises(ValueError, match="'env_kwargs' must be a mapping without 'backbone'"):
        study_from_dict({**raw, "env_kwargs": {"backbone": "direct"}}, "s.yml")
    with pytest.raises(ValueError, match="'train_overrides' must be a mapping"):
        study_from_dict({**raw, "train_overrides": ["zero_init_head"]}, "s.yml")
    with pytest.raises(ValueError, match="'baseline_env_kwargs' must be a mapping without 'backbone'"):
        study_from_dict({**raw, "baseline_env_kwargs": {"scenario": "hard"}}, "s.yml")
    with pytest.raises(ValueError, match="'baseline_env_kwargs' must be a mapping"):
        study_from_dict({**raw, "baseline_env_kwargs": ["posture_integral"]}, "s.yml")
    assert mean_se([0.0, 1.0]) == pytest.approx((0.5, 0.5))


@pytest.mark.parametrize("text, what", [("name: x\nname: y\n", "given twice"),
                                        ("a: &a [1]\nb: *a\n", "alias"), ("name: [\n", "not valid YAML")])
def test_a_study_file_is_read_by_the_strict_reader(tmp_path, text, what):
    """Study files go through propgc_env.yamlfile (issue 17): a duplicate key, an alias or broken
    YAML is an error naming the file, not a silently merged or expanded mapping."""
    path = tmp_path / "s.yml"
    path.write_text(text)
    with pytest.raises(ValueError, match=f"study file {path}: cannot read: .*{what}"):
        load_study(path)


def test_the_report_checks_the_policy_targets_per_seed():
    """Issue 11's targets on hard: falls <= 5 %, posture RMS <= 0.5 x the backbone alone's, no
    episode made to fall that the backbone alone survives; all three or the row says no."""
    from agents.study_report import targets

    def trial(seed, falls, posture, bb_falls):
        n = len(falls)
        return {"backbone": "direct", "seed": seed, "suites": {"hard": {
            "policy": {"fall_rate": sum(falls) / n, "posture_rms": posture, "falls": falls},
            "backbone": {"fall_rate": sum(bb_falls) / n, "posture_rms": 0.1, "falls": bb_falls}}}}

    ok = trial(0, [0] * 20, 0.04, [1] * 5 + [0] * 15)
    worse = trial(1, [0] * 19 + [1], 0.04, [0] * 20)                 # 5 % but a new fall
    loose = trial(2, [0] * 20, 0.06, [0] * 20)                       # posture 0.6 x
    rows = targets([ok, worse, loose]).splitlines()[2:]
    assert rows[0] == "| direct | 0 | 0% | 0.40 | 0 | yes |"
    assert rows[1] == "| direct | 1 | 5% | 0.40 | 1 | no |"
    assert rows[2] == "| direct | 2 | 0% | 0.60 | 0 | no |"


def test_the_capture_section_bins_episodes_by_their_strongest_push():
    """Per bin of the capture ratio: the episodes in it and the share of (trial, episode) pairs
    that fell, policies over every trial, backbones alone once per backbone."""
    from agents.study_report import capture_table

    def trial(backbone, seed, falls, bb_falls):
        return {"backbone": backbone, "seed": seed, "suites": {"hard": {
            "policy": {"falls": falls}, "backbone": {"falls": bb_falls}}}}

    results = [trial("direct", 0, [0, 0, 1, 1], [0, 1, 1, 1]), trial("direct", 1, [0, 1, 0, 1], [0, 1, 1, 1]),
               trial("none", 0, [0, 0, 0, 1], [0, 0, 1, 1])]
    rows = capture_table(results, "hard", [0.0, 0.1, 0.8, 1.2]).splitlines()[2:]
    assert rows == ["| no push | 1 | 0% | 0% |", "| 0-0.25 | 1 | 33% | 50% |",
                    "| 0.75-1 | 1 | 33% | 100% |", "| >= 1 | 1 | 100% | 100% |"]
    for bad in ([0.0], [0.0, 0.1, float("nan"), 1.2], [0.0, -0.1, 0.8, 1.2]):
        with pytest.raises(ValueError, match="one per episode"):
            capture_table(results, "hard", bad)
    assert capture_table(results, "hard", [0.0, 0.25, 1.0, float("inf")]).splitlines()[2:] == [
        "| no push | 1 | 0% | 0% |", "| 0.25-0.5 | 1 | 33% | 50% |", "| >= 1 | 2 | 67% | 100% |"]


def test_the_curve_is_flat_when_its_last_quarter_moves_within_twice_its_standard_error():
    from agents.study_report import curve_flatness

    def trial(backbone, falls):
        return {"backbone": backbone, "curve": {"timesteps": [250, 500, 750, 1000], "fall_rate": falls}}

    results = [trial("a", [0.5, 0.3, 0.20, 0.20]), trial("a", [0.5, 0.3, 0.30, 0.20]), trial("a", [0.5, 0.3, 0.25, 0.30]),
               trial("b", [0.6, 0.5, 0.50, 0.30]), trial("b", [0.6, 0.5, 0.45, 0.25]), trial("c", [0.2, 0.2, 0.2, 0.2])]
    rows = curve_flatness(results).splitlines()[2:]
    assert rows[0] == "| a | 3 | 750 to 1000 | 0.25 ± 0.03 | 0.23 ± 0.03 | -0.02 ± 0.04 | yes |"
    assert rows[1] == "| b | 2 | 750 to 1000 | 0.47 ± 0.02 | 0.28 ± 0.02 | -0.20 ± 0.00 | no |"
    assert rows[2] == "| c | 1 | 750 to 1000 | 0.20 | 0.20 | +0.00 | n/a |"


def test_the_load_section_splits_episodes_at_the_margin_per_backbone():
    """Per backbone and group of episodes (no load, below LOAD_EDGE, at or past it): the policy's
    fall rate in the group, mean ± s.e. over seeds, and the backbone alone's; groups without an
    episode are left out; bad ratios name the argument."""
    from agents.study_report import LOAD_EDGE, load_table

    def trial(backbone, seed, falls, bb_falls):
        return {"backbone": backbone, "seed": seed, "suites": {"loads": {
            "policy": {"falls": falls}, "backbone": {"falls": bb_falls}}}}

    results = [trial("direct", 0, [0, 0, 1, 1], [0, 0, 1, 1]), trial("direct", 1, [0, 1, 0, 1], [0, 0, 1, 1]),
               trial("none", 0, [0, 0, 0, 1], [1, 0, 1, 1])]
    lines = load_table(results, "loads", [0.0, 0.2, LOAD_EDGE, 0.9]).splitlines()
    assert lines[0].startswith("| backbone | no load (1 episodes)") and "past it (2 episodes)" in lines[0]
    assert lines[2:] == ["| direct | 0% ± 0%; 0% | 50% ± 50%; 0% | 75% ± 25%; 100% |",
                         "| none | 0%; 100% | 0%; 0% | 50%; 100% |"]
    assert load_table(results, "loads", [0.1, 0.2, 0.3, 0.4]).splitlines()[2] == "| direct | 50% ± 0%; 50% |"
    for bad in ([0.0], [0.0, 0.1, float("nan"), 0.6], [0.0, -0.1, 0.5, 0.6], [0.0, 0.1, 0.5, float("inf")]):
        with pytest.raises(ValueError, match="one per episode"):
            load_table(results, "loads", bad)


def test_every_selection_arm_is_a_valid_study_that_differs_only_in_its_arm_lines():
    """configs/studies/selection/: the arms share everything but train_overrides, env_kwargs and
    baseline_env_kwargs, and score on validation seeds (the training mixture at 50000+, not the
    suites' 20000+)."""
    import dataclasses
    arms = [load_study(p) for p in sorted((ROOT / "configs" / "studies" / "selection").glob("*.yml"))]
    assert len(arms) >= 2
    shared = [dataclasses.replace(a, name="", report=None, train_overrides={}, env_kwargs={}, baseline_env_kwargs={})
              for a in arms]
    assert all(s == shared[0] for s in shared)
    assert arms[0].suites == (arms[0].train_scenario,) and arms[0].eval_seed == 50_000


def test_the_selection_rule_keeps_safe_arms_then_lowest_posture_then_lowest_chatter():
    from agents.selection import ArmRow, select

    def row(arm, falls, posture, chatter):
        return ArmRow(arm, "train", 1, falls, 0.2, posture, chatter, 0.1, 1.0)
    rows = [row("unsafe", 0.3, 0.1, 0.01), row("a", 0.1, 0.80, 0.20), row("b", 0.2, 0.83, 0.05), row("c", 0.0, 1.2, 0.0)]
    assert select(rows)[0] == "b"                     # a and b tie on posture (0.03 apart); b chatters less
    assert select([row("a", 0.1, 0.5, 0.2), row("b", 0.1, 0.6, 0.01)])[0] == "a"
    pick, why = select([row("unsafe", 0.3, 0.1, 0.01)])
    assert pick is None and "no choice" in why


def test_the_smoothness_targets_mark_each_criterion_and_skip_unscored_suites():
    from agents.study_report import smooth_targets

    def arm(falls, ret, posture, chatter=None, hf=None):
        return {"fall_rate": sum(falls) / len(falls), "falls": falls, "mean_return": ret, "posture_rms": posture,
                "chatter": chatter, "high_freq_power": hf}
    good = {"backbone": "b", "seed": 0, "suites": {
        "default": {"policy": arm([0, 0], 995.0, 0.01, 0.02, 0.1), "backbone": arm([0, 0], 1000.0, 0.01)},
        "loads": {"policy": arm([0, 0], 900.0, 0.004, 0.01, 0.1), "backbone": arm([1, 0], 800.0, 0.01)},
        "hard": {"policy": arm([0, 1, 0, 0], 700.0, 0.01, 0.03, 0.15), "backbone": arm([1, 1, 0, 0], 600.0, 0.01)}}}
    text = smooth_targets([good], ["default", "loads", "hard"])
    assert "faults" not in text and text.splitlines()[-1].endswith("| yes |")
    bad = {**good, "suites": {**good["suites"], "hard": {"policy": arm([1, 0, 0, 1], 700.0, 0.01, 0.05, 0.3),
                                                         "backbone": arm([1, 1, 0, 0], 600.0, 0.01)}}}
    row = smooth_targets([bad], ["default", "loads", "hard"]).splitlines()[-1]
    assert "0.050 no" in row and "30% no" in row and "50% vs 50%, 1 no" in row and row.endswith("| no |")
    assert "RMS above 5 Hz" not in smooth_targets([good], ["default", "loads", "hard"])   # scores without it
    sized = {**good, "suites": {s: {**v, "policy": {**v["policy"], "high_freq_rms": 0.01 * (k + 1)}}
                                for k, (s, v) in enumerate(good["suites"].items())}}
    text = smooth_targets([sized], ["default", "loads", "hard"])
    assert "RMS above 5 Hz, worst suite" in text.splitlines()[0] and "| 0.0300 |" in text.splitlines()[-1]
    assert text.splitlines()[-1].endswith("| yes |")                                      # informative, not a target
    # the within-reach criterion: hard's episodes whose push is below 0.6 of the bound (here 1 and 2 of 0-3);
    # the policy falls in episode 1 of them: 1 of 2, missed; without episode 1's load past the margin: 0 of 1
    row = smooth_targets([good], ["default", "loads", "hard"], capture=[0.9, 0.3, 0.1, 0.7],
                         hard_loads=[0.0, 0.55, 0.2, 0.0]).splitlines()
    assert "push < 0.6 of the bound (<= 2%)" in row[0] and "without loads past 0.5" in row[0]
    assert "| 1 of 2 (50%) no | 0 of 1 (0%) | no |" in row[-1]
    with pytest.raises(ValueError, match="one ratio per hard episode"):
        smooth_targets([good], ["default", "loads", "hard"], capture=[0.1])
    with pytest.raises(ValueError, match="capture"):
        smooth_targets([good], ["default", "loads", "hard"], capture=[0.9, float("nan"), 0.1, 0.7])
    for bad in ([0.0, 0.55], [0.0, 0.55, float("nan"), 0.0], [0.0, -0.1, 0.2, 0.0]):
        with pytest.raises(ValueError, match="hard_loads"):
            smooth_targets([good], ["default", "loads", "hard"], capture=[0.9, 0.3, 0.1, 0.7], hard_loads=bad)


def test_the_selection_report_of_a_missing_study_file_is_one_line_and_exit_2(tmp_path, capsys):
    from agents.selection import main as selection_main
    with pytest.raises(SystemExit) as info:
        selection_main([str(tmp_path / "nope.yml")])
    err = capsys.readouterr().err.strip()
    assert info.value.code == 2 and err.startswith("agents.selection: error:") and "\n" not in err


# ---- agents.validation --------------------------------------------------------------------------
def _val_trial(arm: str, seed: int, ratio: float):
    from agents.validation import Trial
    return Trial(arm, "s", f"b_s{seed}", seed, ratio, 0.5, 0.6, 0.01, 0.2, 0.005, 1.01)


def test_validation_ranks_arms_by_mean_ratio_and_ties_within_two_standard_errors_of_the_difference():
    from agents.validation import Arm, ranking

    a = Arm("a", tuple(_val_trial("a", s, r) for s, r in enumerate([0.50, 0.52, 0.54])))   # 0.52 +- 0.0115
    b = Arm("b", tuple(_val_trial("b", s, r) for s, r in enumerate([0.53, 0.54, 0.55])))   # 0.54 +- 0.0058
    c = Arm("c", tuple(_val_trial("c", s, r) for s, r in enumerate([0.60, 0.61, 0.62])))
    one = Arm("one", (_val_trial("one", 0, 0.55),))
    rows = ranking([c, b, one, a])
    assert [r[0].label for r in rows] == ["a", "b", "one", "c"]
    (_, d0, se0, t0), (_, d1, se1, t1), (_, _, _, t2), (_, d3, se3, t3) = rows
    assert (d0, se0, t0) == (0.0, 0.0, True)
    assert d1 == pytest.approx(0.02) and se1 == pytest.approx(np.hypot(0.02 / np.sqrt(3), 0.01 / np.sqrt(3)))
    assert t1 is True and d1 <= 2 * se1                 # 0.02 apart, s.e. of the difference 0.0129: tied
    assert t2 is None                                     # one seed: no s.e., no verdict
    assert t3 is False and d3 == pytest.approx(0.09)


def test_validation_refuses_evaluation_episodes_missing_folders_and_unfinished_studies(tmp_path, capsys):
    import yaml
    from agents.validation import main as validation_main, settings

    study = study_from_dict({"name": "x", "backbones": ["none"], "seeds": [0], "n_timesteps": 10,
                             "episodes": 50, "eval_seed": 20000}, "s.yml")
    with pytest.raises(ValueError, match="overlap study x's evaluation episodes"):
        settings(study, None, 30, 20040)
    assert settings(study, None, 30, 20050)["scenario"] == "train"          # right after the suites: fine
    from agents.validation import trial_row
    with pytest.raises(ValueError, match="no policy, zero_action and gain"):
        trial_row("a", "x", "none_s0", 0, {"policy": {}})                  # scored without the backbone alone
    with pytest.raises(ValueError, match="no finite posture RMS ratio"):
        trial_row("a", "x", "none_s0", 0, {"policy": {}, "zero_action": {}, "gain": {"posture_rms_ratio": None}})

    def fails(*argv: str) -> str:
        with pytest.raises(SystemExit) as info:
            validation_main(list(argv))
        assert info.value.code == 2
        return capsys.readouterr().err.strip()
    (tmp_path / "empty").mkdir()
    assert "not a study folder" in fails(str(tmp_path / "empty"), "--out", str(tmp_path / "v"))
    (tmp_path / "st").mkdir()
    (tmp_path / "st" / "study.yml").write_text(yaml.safe_dump({"name": "x", "backbones": ["none"], "seeds": [0],
                                                               "n_timesteps": 10}))
    assert "has a final policy" in fails(str(tmp_path / "st"), "--out", str(tmp_path / "v"))
    err = fails(str(tmp_path / "st"), "--out", str(tmp_path / "st" / "v"))
    assert "inside the study folder" in err and err.startswith("agents.validation: error:") and "\n" not in err
    assert "--out is required" in fails(str(tmp_path / "st"))
    assert "--episodes must be >= 1" in fails(str(tmp_path / "st"), "--out", "v", "--episodes", "0")
    assert not (tmp_path / "v").exists()


def check_validation(out: Path, halves: list[Path], tmp_path: Path) -> None:
    """agents.validation on the smoke study split by backbone, plus a second study of the blend's
    recipe under another name (as a study's ``_more`` seeds are): each trial's record is
    agents.evaluate's result for the same call, a second run reuses it, and the report pools the
    two blend studies into one arm and keeps the other backbone apart."""
    import shutil

    import yaml
    from agents.evaluate import evaluate_run
    from agents.jsonio import jsonable

    blend = next(h for h in halves if h.name.endswith("proportional_blend"))
    more = tmp_path / "part_more"
    shutil.copytree(blend, more, symlinks=True)
    study = yaml.safe_load((more / "study.yml").read_text())
    (more / "study.yml").write_text(yaml.safe_dump({**study, "name": "smoke_more"}))
    val = tmp_path / "validation"
    cmd = [sys.executable, "-m", "agents.validation", *map(str, halves), str(more), "--out", str(val), "--episodes", "1"]
    proc = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    record = json.loads((val / "smoke_proportional_blend" / "proportional_blend_s0.json").read_text())
    direct = evaluate_run(out / "runs" / "proportional_blend_s0", 1, {"scenario": "train"}, zero_action=True, seed=50_000,
                          vec="batched")
    for arm in ("policy", "zero_action", "gain"):      # to the bit (JSON keeps a float's digits; NaN is null)
        assert record["result"][arm] == jsonable(direct[arm]), arm
    assert record["settings"] == {"scenario": "train", "episodes": 1, "seed": 50_000, "baseline_env_kwargs": {}}
    stamp = (val / "smoke_proportional_blend" / "proportional_blend_s0.json").stat().st_mtime_ns
    again = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and again.stdout == proc.stdout
    assert (val / "smoke_proportional_blend" / "proportional_blend_s0.json").stat().st_mtime_ns == stamp
    report = (val / "README.md").read_text()
    assert report == proc.stdout
    assert "| smoke_proportional_blend (+1 more), proportional_blend | 0, 0 |" in report
    assert "| smoke_none, none | 0 |" in report and "smoke_more/proportional_blend_s0" in report
