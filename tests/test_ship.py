"""agents.ship: a study trial becomes a policy folder with a card whose numbers are the trial's
scores; the folder is written whole or not at all, never over an existing one."""

from __future__ import annotations

import json

import pytest
import yaml

from agents.ship import card, main, ship


def _study(tmp_path):
    study = {"name": "s", "algo": "ppo", "env_id": "propgc_env/HumanoidBalance-v2", "env_kwargs": {"robot": "hrp4_class"},
             "train_scenario": "train", "episodes": 4, "eval_seed": 20000}
    scores = {"backbone": "direct", "seed": 1, "name": "direct_s1", "n_timesteps": 4096, "wall_time_s": 10.0,
              "steps_per_s": 409.6, "git_commit": "abc", "curve": {},
              "suites": {"hard": {"policy": {"fall_rate": 0.25, "mean_return": 900.0, "posture_rms": 0.05,
                                             "falls": [0, 1, 0, 0]},
                                  "backbone": {"fall_rate": 0.5, "mean_return": 700.0, "posture_rms": 0.08,
                                               "falls": [1, 0, 1, 0]}},
                         "default": {"policy": {"fall_rate": 0.0, "mean_return": 1200.0, "posture_rms": 0.01,
                                                "falls": [0] * 4},
                                     "backbone": {"fall_rate": 0.0, "mean_return": 1190.0, "posture_rms": 0.01,
                                                  "falls": [0] * 4}}}}
    d = tmp_path / "study"
    (d / "scores").mkdir(parents=True)
    (d / "runs" / "direct_s1").mkdir(parents=True)
    (d / "study.yml").write_text(yaml.safe_dump(study))
    (d / "scores" / "direct_s1.json").write_text(json.dumps(scores))
    for f in ("model.zip", "vecnormalize.pkl", "config.yml", "args.yml"):
        (d / "runs" / "direct_s1" / f).write_bytes(b"x")
    (d / "runs" / "direct_s1" / "run.json").write_text(json.dumps({"wall_time_s": 10.0, "git_commit": "abc"}))
    (d / "runs" / "direct_s1" / "tb").mkdir()
    return d, study, scores


def test_ship_copies_the_policy_and_writes_a_card_from_the_scores(tmp_path):
    d, study, scores = _study(tmp_path)
    out = ship(d, "direct_s1", tmp_path / "models" / "ppo_direct")
    assert sorted(p.name for p in out.iterdir()) == ["CARD.md", "args.yml", "config.yml", "model.zip", "run.json",
                                                     "scores.json", "vecnormalize.pkl"]
    assert json.loads((out / "scores.json").read_text()) == scores
    text = (out / "CARD.md").read_text()
    assert "| hard | 25 % | 50 % | 900.0 | 700.0 | 0.0500 | 0.0800 | 1 |" in text
    assert "| default | 0 % | 0 % |" in text
    assert "falls where the backbone alone stands in episodes with reset seeds 20001" in text
    assert "`backbone=direct`" in text and "`scenario=train`" in text and "| seed | 1 |" in text
    assert card(study, scores, {}, "x").count("not recorded") == 1
    assert "never falls" not in text                     # default: policy 1200 >= backbone 1190
    scores["suites"]["default"]["policy"]["mean_return"] = 1100.0
    assert "never falls, the policy's return is lower than the backbone alone's (policy / backbone): default 1100 / 1190" \
        in card(study, scores, {"git_commit": "abc-dirty"}, "x")


def test_ship_refuses_an_existing_folder_and_a_missing_trial(tmp_path, capsys):
    d, _, _ = _study(tmp_path)
    out = tmp_path / "models" / "ppo_direct"
    out.mkdir(parents=True)
    (out / "mine.txt").write_text("keep")
    with pytest.raises(SystemExit) as e:
        main([str(d), "direct_s1", "--out", str(out)])
    assert e.value.code == 2 and "already exists" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["mine.txt"]
    with pytest.raises(SystemExit):
        main([str(d), "none_s0", "--out", str(tmp_path / "other")])
    assert "none_s0.json is missing" in capsys.readouterr().err and not (tmp_path / "other").exists()
