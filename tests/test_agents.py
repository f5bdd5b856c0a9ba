"""agents/: typed configs, tiny PPO/SAC runs on Pendulum-v1, evaluation of the saved run, and
what must survive misuse: kills and Ctrl-C mid-run, reused or foreign output folders, typos in env
kwargs, damaged run files, evaluation beside a shipped model.

Fast (seconds): the Pendulum-v1 entries of configs/agents/{ppo,sac}.yml train a few hundred steps;
the kill test runs agents.train in subprocesses for a few thousand.
"""

from __future__ import annotations

import ast
import graphlib
import importlib
import json
import os
import pickle
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from agents import evaluate as ev
from propgc_env.atomic import new_folder, replacing, write_text
from agents.callbacks import EpisodeLog, StopOnSignal
from agents.cli import field_docs, parse_args
from agents.config import (
    PPOHyperparams,
    TrainConfig,
    config_path,
    load_agent_file,
    load_train_config,
    parse_overrides,
)
from agents.episodes import EpisodeTracker, fell
from agents.fingerprint import env_fingerprint
from agents.jsonio import jsonable, write_json
from agents.runs import ALGOS, RunError, latest_policy, policy_step
from agents.train import Args, prepare, train
from agents.train import main as train_main

HUMANOID = "propgc_env/HumanoidBalance-v0"
ROOT = Path(__file__).resolve().parents[1]
SUBPROCESS_ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
"""Subprocesses import this checkout's agents/ (the same PYTHONPATH as the tests)."""
QUIET = ["--verbose", "0", "--no-progress-bar"]


# ---- configs ------------------------------------------------------------------------------------
def write(tmp_path: Path, text: str, name: str = "ppo.yml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_shipped_configs_load_every_entry_with_their_values():
    ppo = load_agent_file(config_path("ppo"))
    sac = load_agent_file(config_path("sac"))
    assert {"Pendulum-v1", HUMANOID} <= set(ppo) and {"Pendulum-v1", HUMANOID} <= set(sac)
    tiny = ppo["Pendulum-v1"]
    assert (tiny.n_envs, tiny.n_timesteps, tiny.hyperparams.n_steps, tiny.hyperparams.batch_size) == (2, 256, 64, 64)
    assert tiny.hyperparams.learning_rate == pytest.approx(1e-3)  # `1e-3` without a dot is still a float
    assert tiny.policy_kwargs == {"net_arch": [32, 32]}
    humanoid = ppo[HUMANOID]
    assert humanoid.env_kwargs["robot"] in ("hrp4_class", "jvrc1")
    assert humanoid.normalize is not None and humanoid.normalize.norm_obs and humanoid.normalize.norm_reward
    assert isinstance(humanoid.policy_kwargs, dict)  # a mapping, not a "dict(...)" string
    assert sac["Pendulum-v1"].normalize is None


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_zero_init_head_makes_the_untrained_policy_the_zero_action(tmp_path, algo):
    """``zero_init_head: true`` (issue 19): the model built for training outputs the zero action
    for any observation, deterministically, so step 0 is the backbone alone; the field is read
    from the YAML entry and written back only when set."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.train import zero_action_head
    path = write(tmp_path, "Pendulum-v1:\n  n_timesteps: 100\n  zero_init_head: true\n", f"{algo}.yml")
    config = load_agent_file(path)["Pendulum-v1"]
    assert config.zero_init_head and config.to_entry()["zero_init_head"] is True
    assert "zero_init_head" not in load_agent_file(config_path(algo))["Pendulum-v1"].to_entry()
    env = DummyVecEnv([lambda: gym.make("Pendulum-v1")])
    model = ALGOS[algo](config.policy, env, seed=0, device="cpu", **config.algo_kwargs())
    obs = np.random.default_rng(0).normal(size=(16, 3)).astype(np.float32)
    assert np.abs(model.predict(obs, deterministic=True)[0]).max() > 1e-3     # an ordinary init moves
    zero_action_head(model)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], 0.0)
    env.close()


def test_unknown_field_is_a_value_error_naming_it(tmp_path):
    path = write(tmp_path, "Pendulum-v1:\n  n_timesteps: 100\n  n_step: 64\n")
    with pytest.raises(ValueError, match=r"unknown field 'n_step'.*did you mean 'n_steps'"):
        load_train_config(path, "Pendulum-v1")


def test_unknown_normalize_field_is_named(tmp_path):
    path = write(tmp_path, "Pendulum-v1:\n  n_timesteps: 100\n  normalize: {norm_ob: true}\n")
    with pytest.raises(ValueError, match=r"unknown field 'normalize.norm_ob'.*did you mean 'norm_obs'"):
        load_train_config(path, "Pendulum-v1")


@pytest.mark.parametrize(
    "line, field",
    [("n_steps: '64'", "n_steps"), ("n_envs: true", "n_envs"), ("gamma: fast", "gamma"),
     ("policy_kwargs: [64, 64]", "policy_kwargs"), ("learning_rate: cosine", "learning_rate"),
     ("n_envs: 0", "n_envs"), ("policy_kwargs: {activation_fn: swish}", "activation_fn")],
)
def test_ill_typed_or_out_of_range_field_is_named(tmp_path, line, field):
    path = write(tmp_path, f"Pendulum-v1:\n  n_timesteps: 100\n  {line}\n")
    with pytest.raises(ValueError, match=field):
        load_train_config(path, "Pendulum-v1")


@pytest.mark.parametrize(
    "line, field",
    [("learning_rate: lin_nan", "learning_rate"), ("learning_rate: .inf", "learning_rate"),
     ("learning_rate: -1.0e-3", "learning_rate"), ("clip_range: .nan", "clip_range"),
     ("gae_lambda: -3", "gae_lambda"), ("vf_coef: -0.5", "vf_coef"), ("max_grad_norm: 0", "max_grad_norm"),
     ("normalize: {clip_obs: 0}", "normalize.clip_obs"), ("normalize: {clip_reward: .nan}", "normalize.clip_reward")],
)
def test_non_finite_or_out_of_range_float_is_named(tmp_path, line, field):
    path = write(tmp_path, f"Pendulum-v1:\n  n_timesteps: 100\n  {line}\n")
    with pytest.raises(ValueError, match=rf"field '{field}' must be"):
        load_train_config(path, "Pendulum-v1")


@pytest.mark.parametrize(
    "line, field",
    [("tau: 0", "tau"), ("tau: 1.5", "tau"), ("learning_starts: -1", "learning_starts"),
     ("gradient_steps: 0", "gradient_steps"),
     ("ent_coef: autoo", "ent_coef"), ("ent_coef: auto_0", "ent_coef"), ("ent_coef: .nan", "ent_coef"),
     ("target_entropy: big", "target_entropy")],
)
def test_sac_out_of_range_field_is_named(tmp_path, line, field):
    path = write(tmp_path, f"Pendulum-v1:\n  n_timesteps: 100\n  {line}\n", "sac.yml")
    with pytest.raises(ValueError, match=rf"field '{field}' must"):
        load_train_config(path, "Pendulum-v1")


def test_in_range_string_forms_are_accepted(tmp_path):
    path = write(tmp_path, "Pendulum-v1:\n  n_timesteps: 100\n  ent_coef: auto_0.1\n  target_entropy: auto\n"
                 "  learning_starts: 0\n", "sac.yml")
    config = load_train_config(path, "Pendulum-v1")
    assert (config.hyperparams.ent_coef, config.hyperparams.target_entropy, config.hyperparams.learning_starts) == (
        "auto_0.1", "auto", 0)


def test_missing_env_id_lists_the_entries(tmp_path):
    path = write(tmp_path, "Pendulum-v1:\n  n_timesteps: 100\n")
    with pytest.raises(ValueError, match=r"no entry for env id 'CartPole-v1'.*Pendulum-v1"):
        load_train_config(path, "CartPole-v1")


def test_resolved_config_round_trips_through_yaml(tmp_path):
    config = load_train_config(config_path("ppo"), HUMANOID).replace(n_timesteps=1234, env_kwargs={"robot": "jvrc1"})
    again = load_train_config(write(tmp_path, config.to_yaml(), "config.yml"), HUMANOID, "ppo")
    assert again == config
    assert again.n_timesteps == 1234 and again.env_kwargs == {"robot": "jvrc1"}


def test_linear_learning_rate_and_activation_resolve_to_sb3_objects():
    config = TrainConfig(env_id="x", algo="ppo", n_timesteps=10, hyperparams=PPOHyperparams(learning_rate="lin_2e-4"),
                         policy_kwargs={"activation_fn": "ReLU", "net_arch": [8]})
    config.validate()
    kwargs = config.algo_kwargs()
    assert kwargs["learning_rate"](1.0) == pytest.approx(2e-4) and kwargs["learning_rate"](0.25) == pytest.approx(5e-5)
    assert kwargs["policy_kwargs"]["activation_fn"] is torch.nn.ReLU


def test_env_kwargs_overrides_are_typed_like_yaml():
    assert parse_overrides(["robot=jvrc1", "max_steps=500", "dt=0.5e-3", "fixed=true", "gains=[1, 2]", "x=null"]) == {
        "robot": "jvrc1", "max_steps": 500, "dt": 5e-4, "fixed": True, "gains": [1, 2], "x": None}
    with pytest.raises(ValueError, match="key=value"):
        parse_overrides(["robot"])


def test_cli_reads_field_docstrings_and_overrides():
    docs = field_docs(Args)
    assert set(docs) == {f for f in Args.__dataclass_fields__} and "Seed" in docs["seed"]
    args = parse_args(Args, ["--algo", "sac", "--env-id", "Pendulum-v1", "--n-timesteps", "7", "--env-kwargs", "g=9.0",
                             "--vec", "dummy", "--no-progress-bar"])
    assert (args.algo, args.env_id, args.n_timesteps, args.env_kwargs, args.vec, args.progress_bar) == (
        "sac", "Pendulum-v1", 7, ["g=9.0"], "dummy", False)
    with pytest.raises(SystemExit):
        parse_args(Args, ["--vec", "threads"])


def test_train_overrides_set_run_level_fields_and_name_what_they_may_not():
    from agents.train import resolve_config
    args = parse_args(Args, ["--env-id", "Pendulum-v1", "--overrides", "zero_init_head=true", "caps_temporal=0.5"])
    config = resolve_config(args)
    assert config.zero_init_head is True and config.caps_temporal == 0.5
    for bad, what in [("learning_rate=1", "'learning_rate' is not a run-level field"),
                      ("caps_temporal=-1", "caps_temporal"), ("n_envs=two", "n_envs")]:
        with pytest.raises(ValueError, match=what):
            resolve_config(parse_args(Args, ["--env-id", "Pendulum-v1", "--overrides", bad]))


@pytest.mark.parametrize("argv", [["--n-eval-episodes", "0"], ["--final-eval-episodes", "-1"]])
def test_train_cli_rejects_too_few_evaluation_episodes(argv, capsys):
    with pytest.raises(SystemExit):
        parse_args(Args, argv)
    assert "episodes must be >= " in capsys.readouterr().err
    Args(final_eval_episodes=0)  # 0 skips the final evaluation
    with pytest.raises(ValueError, match="n-eval-episodes"):
        Args(n_eval_episodes=0)


@pytest.mark.parametrize("argv, message", [(["--checkpoint-freq", "-1"], "--checkpoint-freq must be >= 0"),
                                           (["--resume", "x", "--overwrite"], "give one of them")])
def test_train_cli_rejects_bad_run_options(argv, message, capsys):
    with pytest.raises(SystemExit):
        parse_args(Args, argv)
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [(["run", "--episodes", "0"], "--episodes must be >= 1"),
                                           (["run", "--suite", "default", "--video"], "cannot be combined with --suite"),
                                           (["run", "--video-beside-backbone"], "needs --video"),
                                           (["run", "--baseline-env-kwargs", "g=5.0"], "needs --zero-action or --suite")])
def test_evaluate_cli_rejects_bad_options(argv, message, capsys):
    with pytest.raises(SystemExit):
        ev.main(argv)
    assert message in capsys.readouterr().err


def test_json_output_is_strict_with_numpy_values_and_rejects_unknown_objects(tmp_path):
    data = {"a": np.float32(1.5), "n": np.int64(3), "ok": np.bool_(True), "x": np.array([1.0, np.nan]), "nan": float("nan"),
            "inf": -np.inf, "t": (1, "s", None)}
    path = write_json(tmp_path / "out.json", data)
    assert json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}")) == {
        "a": 1.5, "n": 3, "ok": True, "x": [1.0, None], "nan": None, "inf": None, "t": [1, "s", None]}
    with pytest.raises(TypeError, match="Path"):
        jsonable({"p": Path("x")})


def test_atomic_writes_leave_the_old_file_or_no_folder_when_interrupted(tmp_path):
    path = write_text(tmp_path / "a.txt", "old")
    with pytest.raises(RuntimeError), replacing(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed while writing")
    assert path.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["a.txt"]
    folder = tmp_path / "step_7"
    with pytest.raises(RuntimeError), new_folder(folder) as tmp:
        (tmp / "model.zip").write_text("x")
        raise RuntimeError("killed between the two files")
    assert not folder.exists() and sorted(os.listdir(tmp_path)) == ["a.txt"]
    with new_folder(folder) as tmp:
        (tmp / "model.zip").write_text("x")
        (tmp / "vecnormalize.pkl").write_text("y")
    assert sorted(os.listdir(folder)) == ["model.zip", "vecnormalize.pkl"]
    with pytest.raises(FileExistsError), new_folder(folder):
        pass  # an existing folder is never mixed with new files
    assert sorted(os.listdir(folder)) == ["model.zip", "vecnormalize.pkl"]


def test_agents_modules_import_each_other_without_a_circle():
    graph: dict[str, set[str]] = {}
    for path in (ROOT / "agents").glob("*.py"):
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("agents."):
                deps.add(node.module.split(".")[1])
            elif isinstance(node, ast.Import):
                deps.update(a.name.split(".")[1] for a in node.names if a.name.startswith("agents."))
        graph[path.stem] = deps
    graphlib.TopologicalSorter(graph).prepare()  # CycleError on a circle
    assert not any("train" in deps for name, deps in graph.items() if name != "study")  # only the study driver calls it
    assert "evaluate" in graph["train"]  # train evaluates its saved run through evaluate, one way


# ---- a tiny PPO run on Pendulum-v1 ----------------------------------------------------------------
@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "ppo_pendulum"
    # subproc: the env thunks must pickle into fresh processes, as on the humanoid. 512 steps: each
    # of the 2 envs ends one 200-step episode.
    return train(Args(algo="ppo", env_id="Pendulum-v1", seed=3, n_timesteps=512, out=str(out), vec="subproc", eval_freq=128,
                      n_eval_episodes=1, final_eval_episodes=2, progress_bar=False, verbose=0))


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every path under ``folder`` with its mtime and size."""
    return {str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.stat().st_size) for p in sorted(folder.rglob("*"))}


def test_train_writes_model_vecnormalize_config_and_run_record(ppo_run):
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "args.yml", "run.json", "evaluations.npz", "progress.csv"):
        assert (ppo_run / name).is_file(), name
    best = latest_policy(ppo_run / "best")
    assert best is not None and {p.name for p in best.iterdir()} == {"model.zip", "vecnormalize.pkl", "policy.json"}
    assert not (ppo_run / "checkpoints").exists()  # a finished run's final policy is its last checkpoint
    assert not [p for p in ppo_run.rglob(".*")]  # no temporaries left
    run = json.loads((ppo_run / "run.json").read_text())
    assert (run["status"], run["algo"], run["env_id"], run["seed"], run["n_envs"]) == ("finished", "ppo", "Pendulum-v1", 3, 2)
    assert run["n_timesteps"] == 512 and run["steps_per_s"] > 0
    assert run["env_fingerprint"] == env_fingerprint("Pendulum-v1", {})
    final = run["final_eval"]
    assert final["policy"]["episodes"] == 2 and final["zero_action"]["lengths"] == [200, 200]
    assert np.isfinite(final["policy"]["mean_return"]) and np.isfinite(final["gain"]["mean_return"])
    assert ev.load_run_config(ppo_run) == load_train_config(config_path("ppo"), "Pendulum-v1").replace(n_timesteps=512)


def test_training_logs_fall_rate_to_csv_and_tensorboard(ppo_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    header = (ppo_run / "progress.csv").read_text().splitlines()[0].split(",")
    assert "rollout/fall_rate" in header and "eval/mean_reward" in header
    events = EventAccumulator(str(ppo_run / "tb"))
    events.Reload()
    falls = events.Scalars("rollout/fall_rate")
    assert falls and all(e.value == 0.0 for e in falls)  # Pendulum only ends by its time limit


def test_episode_log_reports_the_fall_rate_and_mean_reward_terms(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv

    class Terms(gym.Env):
        """3-step episodes with two reward terms; every second episode ends by termination (a fall)."""
        observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        episode = -1

        def reset(self, seed=None, options=None):
            super().reset(seed=seed)
            self.t, self.episode = 0, self.episode + 1
            return np.zeros(1, np.float32), {}

        def step(self, action):
            self.t += 1
            end = self.t == 3
            return (np.zeros(1, np.float32), 0.5, end and self.episode % 2 == 1, end and self.episode % 2 == 0,
                    {"reward_terms": {"a": 1.0, "b": -0.5}})

    model = PPO("MlpPolicy", DummyVecEnv([Terms]), n_steps=12, batch_size=12, n_epochs=1, seed=0)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(24, callback=EpisodeLog())
    rows = (tmp_path / "progress.csv").read_text().splitlines()
    header = rows[0].split(",")
    for row in rows[1:]:
        values = dict(zip(header, row.split(",")))
        assert float(values["rollout/fall_rate"]) == 0.5
        assert float(values["reward_terms/a"]) == 3.0 and float(values["reward_terms/b"]) == -1.5
    tracker = EpisodeTracker(2)
    assert tracker.step([{"reward_terms": {"a": 1.0}}, {}], [False, True]) == [({}, True)]
    assert (tracker.step([{"reward_terms": {"a": 2.0}, "TimeLimit.truncated": True}, {}], [True, False])
            == [({"a": 3.0}, False)])


def test_a_new_best_policy_is_a_new_complete_folder_even_at_a_step_saved_before(ppo_run, tmp_path):
    from agents.runs import best_policy, policy_info, save_best

    model = ALGOS["ppo"].load(ppo_run / "model.zip", device="cpu")
    first = save_best(tmp_path, model, -5.0)
    second = save_best(tmp_path, model, -2.0)  # a resumed run evaluating the same step again
    assert (first.name, second.name) == (f"step_{model.num_timesteps}", f"step_{model.num_timesteps}.1")
    assert best_policy(tmp_path) == second and [p.name for p in (tmp_path / "best").iterdir()] == [second.name]
    assert policy_info(second) == {"num_timesteps": model.num_timesteps, "mean_reward": -2.0}


def test_loaded_vecnormalize_is_frozen_and_equals_the_saved_statistics(ppo_run):
    with open(ppo_run / "vecnormalize.pkl", "rb") as fh:
        saved = pickle.load(fh)
    assert saved.obs_rms.count >= 512  # the statistics of training, not a fresh VecNormalize
    config = ev.load_run_config(ppo_run)
    venv = ev.make_eval_env(config, ppo_run)
    try:
        assert venv.training is False and venv.norm_reward is False
        np.testing.assert_array_equal(venv.obs_rms.mean, saved.obs_rms.mean)
        np.testing.assert_array_equal(venv.obs_rms.var, saved.obs_rms.var)
        assert venv.obs_rms.count == saved.obs_rms.count
        np.testing.assert_array_equal(venv.ret_rms.var, saved.ret_rms.var)
        # A frozen env does not move its statistics while stepping, and returns raw rewards.
        venv.seed(0)
        venv.reset()
        obs, reward, _, _ = venv.step(np.zeros((1, 1), dtype=np.float32))
        np.testing.assert_array_equal(venv.obs_rms.mean, saved.obs_rms.mean)
        assert reward[0] == pytest.approx(venv.get_original_reward()[0])
        np.testing.assert_allclose(obs, venv.normalize_obs(venv.get_original_obs()), rtol=1e-6)
    finally:
        venv.close()


def test_evaluate_gives_finite_paired_reproducible_scores_and_loads_the_best_policy(ppo_run):
    a = ev.evaluate_run(ppo_run, episodes=2, zero_action=True, seed=7)
    b = ev.evaluate_run(ppo_run, episodes=2, zero_action=True, seed=7)
    assert a["policy"]["returns"] == b["policy"]["returns"]  # deterministic policy, seeded resets
    assert a["env_fingerprint"] == "same"
    for arm in ("policy", "zero_action"):
        assert np.all(np.isfinite(a[arm]["returns"])) and a[arm]["lengths"] == [200, 200]
        assert a[arm]["fall_rate"] == 0.0  # Pendulum only ends by its time limit
    diff = np.subtract(a["policy"]["returns"], a["zero_action"]["returns"])
    assert a["gain"]["mean_return"] == pytest.approx(diff.mean())
    assert a["policy"]["chatter"] > 0.0 and 0.0 <= a["policy"]["high_freq_power"] <= 1.0
    assert a["zero_action"]["chatter"] == 0.0 == a["zero_action"]["high_freq_power"]  # the zero action never moves
    assert a["gain"]["chatter"] == pytest.approx(a["policy"]["chatter"])
    best = ev.evaluate_run(ppo_run, episodes=1, best=True)
    assert best["model"] == str(latest_policy(ppo_run / "best") / "model.zip") and np.isfinite(best["policy"]["mean_return"])


def test_evaluation_writes_only_to_its_out_folder_never_into_the_run(ppo_run, tmp_path, monkeypatch, capsys):
    before = snapshot(ppo_run)
    monkeypatch.chdir(tmp_path)
    ev.main([str(ppo_run), "--episodes", "1"])  # default: a new folder under runs/eval/
    (default,) = (tmp_path / "runs" / "eval").iterdir()
    assert default.name.startswith("ppo_pendulum-") and [p.name for p in default.iterdir()] == ["eval.json"]
    result = ev.main([str(ppo_run), "--episodes", "1", "--zero-action", "--env-kwargs", "g=9.0", "--out", "e1"])
    saved = json.loads((tmp_path / "e1" / "eval.json").read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    assert result["env_kwargs"] == {"g": 9.0} == saved["env_kwargs"]
    assert saved["gain"]["sem_return"] is None  # one episode: no sem, written as null (not NaN)
    for arm in ("policy", "zero_action"):
        assert {"chatter", "high_freq_power", "high_freq_rms", "fall_rate", "mean_return"} <= set(saved[arm]), arm
    assert {"chatter", "high_freq_power", "high_freq_rms"} <= set(saved["gain"])
    ev.main([str(ppo_run), "--episodes", "1", "--suite", "g=10.0", "g=5.0", "--out", "e2"])
    table = (tmp_path / "e2" / "eval_suite.md").read_text().splitlines()
    assert table[0].startswith("| setting | policy return | zero-action return | gain")
    assert [row.split("|")[1].strip() for row in table[2:4]] == ["g=10.0", "g=5.0"]
    header = [c.strip() for c in table[0].split("|")[1:-1]]
    for column in ("policy chatter", "zero-action chatter", "policy power > 5 Hz", "zero-action power > 5 Hz",
                   "policy posture RMS (rad)", "zero-action posture RMS (rad)"):
        assert column in header, column
    assert all(len(row.split("|")) == len(table[0].split("|")) for row in table[1:4])
    row = dict(zip(header, (c.strip() for c in table[2].split("|")[1:-1])))
    assert row["zero-action chatter"] == "0.000" and row["zero-action power > 5 Hz"] == "0%"
    assert row["policy posture RMS (rad)"] == "n/a"  # Pendulum reports no posture error
    suite = json.loads((tmp_path / "e2" / "eval_suite.json").read_text())
    for label in ("g=10.0", "g=5.0"):
        for arm in ("policy", "zero_action"):
            assert {"chatter", "high_freq_power"} <= set(suite[label][arm]), (label, arm)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        ev.main([str(ppo_run), "--episodes", "1", "--out", str(ppo_run / "eval")])
    assert exit_.value.code == 2 and "never writes into a run folder" in capsys.readouterr().err
    assert snapshot(ppo_run) == before  # same files, same sizes, same mtimes


def test_suite_loads_and_checks_the_run_once(ppo_run, monkeypatch):
    calls = []
    monkeypatch.setattr(ev, "check_run_env", lambda run_dir, run, env_id, env_kwargs: calls.append(env_id) or "same")
    results, _ = ev.evaluate_suite(ppo_run, {"a": {"g": 10.0}, "b": {"g": 5.0}}, episodes=1)
    assert calls == ["Pendulum-v1"] and [r["env_kwargs"] for r in results.values()] == [{"g": 10.0}, {"g": 5.0}]
    with pytest.raises(RunError, match="env kwarg 'gg'.*did you mean 'g'"):  # every variant checked before any episode
        ev.evaluate_suite(ppo_run, {"a": {"g": 10.0}, "b": {"gg": 5.0}}, episodes=1)


def test_the_baseline_env_kwargs_change_the_zero_action_arm_only(ppo_run):
    """--baseline-env-kwargs (issue 19: the backbone alone beside a policy whose action holds a law):
    the policy's episodes are the same, the zero action's are those of the other env, and an
    unknown name is refused before any episode."""
    same = ev.evaluate_run(ppo_run, episodes=2, zero_action=True, seed=7)
    other = ev.evaluate_run(ppo_run, episodes=2, zero_action=True, seed=7, baseline_overrides={"g": 5.0})
    alone = ev.evaluate_run(ppo_run, episodes=2, zero_action=True, seed=7, env_overrides={"g": 5.0})
    assert other["policy"]["returns"] == same["policy"]["returns"]
    assert other["zero_action"]["returns"] == alone["zero_action"]["returns"] != same["zero_action"]["returns"]
    assert other["baseline_env_kwargs"] == {"g": 5.0} and "baseline_env_kwargs" not in same
    with pytest.raises(RunError, match="env kwarg 'gg'"):
        ev.evaluate_suite(ppo_run, {"a": {"g": 10.0}}, episodes=1, baseline_overrides={"gg": 5.0})


def _damage(kind: str, path: Path) -> None:
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 3])
    elif kind == "other object":
        path.write_bytes(pickle.dumps({"obs_rms": None}))
    elif kind == "missing":
        path.unlink()
    elif kind == "not yaml":
        path.write_text("Pendulum-v1: [unclosed\n")


@pytest.mark.parametrize("name, kind", [("vecnormalize.pkl", "empty"), ("vecnormalize.pkl", "truncated"),
                                        ("vecnormalize.pkl", "other object"), ("vecnormalize.pkl", "missing"),
                                        ("model.zip", "empty"), ("model.zip", "truncated"), ("model.zip", "missing"),
                                        ("config.yml", "not yaml"), ("config.yml", "missing"), ("args.yml", "missing")])
def test_a_damaged_or_missing_run_file_is_named_in_one_error_line(ppo_run, tmp_path, capsys, name, kind):
    run = tmp_path / "run"
    shutil.copytree(ppo_run, run)
    _damage(kind, run / name)
    with pytest.raises(SystemExit) as exit_:
        ev.main([str(run), "--episodes", "1", "--out", str(tmp_path / "eval")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.startswith("agents.evaluate: error: ") and err.count("\n") == 1, err
    assert str(run / name) in err and "Traceback" not in err
    assert not (tmp_path / "eval").exists()


def test_the_fingerprint_follows_behaviour_not_source_files(tmp_path, monkeypatch):
    package = tmp_path / "fpkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "other.py").write_text("X = 1\n")
    source = ("import gymnasium as gym\nimport numpy as np\n\nREWARD = WEIGHT\n\n\nclass Env(gym.Env):\n"
              "    observation_space = gym.spaces.Box(-10.0, 10.0, (2,), np.float64)\n"
              "    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)\n\n"
              "    def reset(self, seed=None, options=None):\n        super().reset(seed=seed)\n"
              "        self.x = self.np_random.uniform(-1, 1, 2)\n        return self.x, {}\n\n"
              "    def step(self, action):\n        self.x = 0.9 * self.x + 0.1 * float(action[0])\n"
              "        return self.x, REWARD * float(self.x.sum()), False, False, {}\n")
    (package / "env.py").write_text(source.replace("WEIGHT", "1.0"))
    monkeypatch.syspath_prepend(str(tmp_path))
    gym.register("Fingerprint-v0", entry_point="fpkg.env:Env")
    try:
        first = env_fingerprint("Fingerprint-v0", {})
        (package / "other.py").write_text("X = 2  # an edit elsewhere in the package\n")
        (package / "env.py").write_text(source.replace("WEIGHT", "1.0") + "\n# a comment in the env's own module\n")
        importlib.reload(importlib.import_module("fpkg.env"))
        assert env_fingerprint("Fingerprint-v0", {}) == first
        (package / "env.py").write_text(source.replace("WEIGHT", "1.25"))  # the reward changes
        importlib.reload(importlib.import_module("fpkg.env"))
        assert env_fingerprint("Fingerprint-v0", {})["rollout_sha256"] != first["rollout_sha256"]
    finally:
        gym.registry.pop("Fingerprint-v0")
    pendulum = env_fingerprint("Pendulum-v1", {})["rollout_sha256"]
    assert env_fingerprint("Pendulum-v1", {"g": 9.0})["rollout_sha256"] != pendulum  # kwargs are part of the behaviour
    assert env_fingerprint("Pendulum-v1", {})["rollout_sha256"] == pendulum


def test_evaluate_warns_when_the_env_behaves_differently_or_the_run_has_no_fingerprint(ppo_run, tmp_path, capsys):
    from agents.fingerprint import check_run_env

    now = env_fingerprint("Pendulum-v1", {})
    assert check_run_env(tmp_path, {"env_fingerprint": now}, "Pendulum-v1", {}) == "same"
    assert capsys.readouterr().err == ""
    changed = {"env_fingerprint": {**now, "rollout_sha256": "0" * 64}}
    assert check_run_env(tmp_path, changed, "Pendulum-v1", {}) == "changed"
    assert capsys.readouterr().err.count("behaves differently") == 1
    # A run folder from before fingerprints (the old source hash only): a warning, and it still evaluates.
    run = tmp_path / "old"
    shutil.copytree(ppo_run, run)
    record = json.loads((run / "run.json").read_text())
    record.pop("env_fingerprint")
    record["env_source"] = {"entry_point": "x:Y", "package_sha256": "1" * 64}
    (run / "run.json").write_text(json.dumps(record))
    result = ev.evaluate_run(run, episodes=1)
    assert result["env_fingerprint"] == "unknown" and np.isfinite(result["policy"]["mean_return"])
    assert capsys.readouterr().err.count("has no behavioural env fingerprint") == 1


# ---- run folders: refused, overwritten, typos ---------------------------------------------------
TINY_DUMMY = ["--env-id", "Pendulum-v1", "--n-timesteps", "128", "--vec", "dummy", "--eval-freq", "0",
              "--final-eval-episodes", "0", "--no-tensorboard", *QUIET]


def test_a_non_empty_out_is_refused_and_overwrite_replaces_only_a_run_folder_whole(ppo_run, tmp_path, capsys):
    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("mine")
    for extra, message in (([], "not empty"), (["--overwrite"], "not a run folder")):
        with pytest.raises(SystemExit) as exit_:
            train_main([*TINY_DUMMY, "--out", str(foreign), *extra])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and message in err and err.count("\n") == 1
        assert sorted(os.listdir(foreign)) == ["keep.txt"]
    old = tmp_path / "old"
    shutil.copytree(ppo_run, old)
    (old / "stale.txt").write_text("x")
    with pytest.raises(SystemExit):
        train_main([*TINY_DUMMY, "--out", str(old)])
    assert "--resume" in capsys.readouterr().err and (old / "stale.txt").is_file()
    train_main([*TINY_DUMMY, "--out", str(old), "--overwrite"])
    assert not (old / "stale.txt").exists() and not (old / "best").exists() and not (old / "evaluations.npz").exists()
    assert json.loads((old / "run.json").read_text())["n_timesteps"] == 128
    with open(old / "vecnormalize.pkl", "rb") as fh:
        assert pickle.load(fh).obs_rms.count < 256  # the new run's statistics, not the old run's


@pytest.mark.parametrize("env_id, kwarg, message", [("Pendulum-v1", "gg=9.0",
                                                     "env kwarg 'gg': Pendulum-v1 takes no such argument; did you mean 'g'?"),
                                                    ("Pendulum-v1", "g=heavy", "fails in its first steps"),
                                                    (HUMANOID, "scenario=hardd", "unknown scenario 'hardd'")])
def test_an_env_kwarg_error_is_one_line_before_any_worker_or_file(tmp_path, capsys, monkeypatch, env_id, kwarg, message):
    import agents.envs

    monkeypatch.setattr(agents.envs, "SubprocVecEnv", lambda *a, **k: pytest.fail("a worker process was started"))
    with pytest.raises(SystemExit) as exit_:
        train_main(["--env-id", env_id, "--env-kwargs", kwarg, "--vec", "subproc", "--out", str(tmp_path / "run"), *QUIET])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.startswith("agents.train: error: ") and err.count("\n") == 1, err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


def test_resume_refuses_options_that_change_the_run(ppo_run):
    with pytest.raises(RunError, match=r"--seed 99 differs from the run's 3"):
        prepare(Args(resume=str(ppo_run), seed=99))
    with pytest.raises(RunError, match="different folders"):
        prepare(Args(resume=str(ppo_run), out=str(ppo_run.parent / "elsewhere")))
    assert prepare(Args(resume=str(ppo_run), verbose=0)).record["status"] == "finished"  # nothing left to train


# ---- killed runs --------------------------------------------------------------------------------
def _wait_for(condition, proc: subprocess.Popen, timeout: float = 180.0) -> None:
    end = time.monotonic() + timeout
    while not condition():
        assert proc.poll() is None, f"agents.train ended (rc {proc.returncode}) before the condition was met"
        assert time.monotonic() < end, "timed out"
        time.sleep(0.02)


def _checkpoint_step(run: Path) -> int | None:
    latest = latest_policy(run / "checkpoints")
    return policy_step(latest) if latest else None


def test_a_run_killed_by_sigint_and_sigkill_resumes_to_its_total_and_evaluates(tmp_path):
    run, total, rollout = tmp_path / "run", 2048, 128  # Pendulum entry: 2 envs x n_steps 64
    tiny = ["--env-id", "Pendulum-v1", "--n-timesteps", str(total), "--checkpoint-freq", "256", "--eval-freq", "512",
            "--n-eval-episodes", "1", "--final-eval-episodes", "1", *QUIET]

    def start(*argv: str, log: str) -> subprocess.Popen:
        # A new session, so a signal can go to the whole process group as a terminal's Ctrl-C does.
        return subprocess.Popen([sys.executable, "-m", "agents.train", *argv], cwd=tmp_path, env=SUBPROCESS_ENV,
                                stdout=open(tmp_path / log, "w"), stderr=subprocess.STDOUT, start_new_session=True)

    # Ctrl-C mid-run: the workers ignore it, the main process saves a checkpoint and exits 0 with one line.
    proc = start(*tiny, "--out", str(run), log="a.log")
    _wait_for(lambda: _checkpoint_step(run) is not None, proc)
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=120) == 0, (tmp_path / "a.log").read_text()
    last = (tmp_path / "a.log").read_text().strip().splitlines()[-1]
    assert re.fullmatch(rf"\[train\] SIGINT: stopped at step \d+ of {total}, checkpoint .+; continue with: "
                        rf"python -m agents\.train --resume {re.escape(str(run))}", last), last
    first = _checkpoint_step(run)
    assert first < total and not (run / "model.zip").exists()
    assert json.loads((run / "run.json").read_text())["status"] == "interrupted"

    # SIGKILL mid-resume, once a newer checkpoint exists: nothing is saved, the checkpoint is complete.
    proc = start("--resume", str(run), "--vec", "dummy", log="b.log")  # a runtime option: no worker start-up
    _wait_for(lambda: (_checkpoint_step(run) or 0) > first, proc)
    os.killpg(proc.pid, signal.SIGKILL)
    assert proc.wait(timeout=60) == -signal.SIGKILL
    second = _checkpoint_step(run)
    assert first < second < total and not (run / "model.zip").exists()
    assert {"model.zip", "vecnormalize.pkl", "policy.json"} <= {p.name for p in latest_policy(run / "checkpoints").iterdir()}

    # Resumed again: on to the same total, one continuous log, and the result loads in agents.evaluate.
    done = subprocess.run([sys.executable, "-m", "agents.train", "--resume", str(run), "--vec", "dummy", *QUIET], cwd=tmp_path,
                          env=SUBPROCESS_ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    record = json.loads((run / "run.json").read_text())
    assert record["status"] == "finished" and total <= record["n_timesteps"] < total + rollout
    assert [r["from_step"] for r in record["resumes"]] == [first, second]
    assert not (run / "checkpoints").exists() and (run / "model.zip").is_file()
    rows = (run / "progress.csv").read_text().splitlines()
    col = rows[0].split(",").index("time/total_timesteps")
    steps = [int(r.split(",")[col]) for r in rows[1:]]
    assert steps == sorted(set(steps)) and steps[0] == rollout and steps[-1] == record["n_timesteps"]
    evaluations = np.load(run / "evaluations.npz")["timesteps"]
    assert list(evaluations) == list(range(512, total + 1, 512))  # one history, each evaluation once
    shown = subprocess.run([sys.executable, "-m", "agents.evaluate", str(run), "--episodes", "1",
                            "--out", str(tmp_path / "eval")],
                           cwd=tmp_path, env=SUBPROCESS_ENV, capture_output=True, text=True, timeout=300)
    assert shown.returncode == 0, shown.stderr
    assert json.loads((tmp_path / "eval" / "eval.json").read_text())["policy"]["episodes"] == 1


def test_sac_stopped_by_sigint_resumes_with_its_replay_buffer(tmp_path, monkeypatch):
    stop_check = StopOnSignal._on_step

    def interrupted_at_150(self):
        if self.num_timesteps == 150:
            signal.raise_signal(signal.SIGINT)  # what Ctrl-C does, caught by agents.callbacks.GracefulStop
        return stop_check(self)

    monkeypatch.setattr(StopOnSignal, "_on_step", interrupted_at_150)
    run = train(Args(algo="sac", env_id="Pendulum-v1", seed=1, out=str(tmp_path / "sac"), vec="dummy", eval_freq=0,
                     final_eval_episodes=0, checkpoint_freq=0, progress_bar=False, tensorboard=False, verbose=0))
    checkpoint = latest_policy(run / "checkpoints")
    step = policy_step(checkpoint)
    assert step in (150, 151) and json.loads((run / "run.json").read_text())["status"] == "interrupted"
    with open(checkpoint / "replay_buffer.pkl", "rb") as fh:
        assert pickle.load(fh).size() == step - 1  # all transitions but the stopping step's (SB3 stops before storing it)
    train(Args(resume=str(run), progress_bar=False, verbose=0))
    record = json.loads((run / "run.json").read_text())
    assert record["status"] == "finished" and record["n_timesteps"] == 300  # the Pendulum entry's total


# ---- seeding and SAC ----------------------------------------------------------------------------
def test_zero_action_policy_is_zero_inside_the_box():
    space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    act = ev.zero_policy(space)(np.zeros((2, 5)))
    assert act.shape == (2, 3) and not act.any()


@pytest.mark.parametrize("max_steps, falls", [(500, True), (5, False)])
def test_a_fall_is_a_termination_and_the_time_limit_is_not(max_steps, falls):
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    # CartPole pushed left every step terminates (pole past 12 deg) after ~10 steps: a fall,
    # unless its time limit truncates it first.
    venv = DummyVecEnv([lambda: Monitor(gym.make("CartPole-v1", max_episode_steps=max_steps))])
    try:
        stats = ev.run_episodes(venv, lambda obs: np.zeros(len(obs), dtype=np.int64), episodes=2, seed=0)
    finally:
        venv.close()
    assert stats.falls == [falls, falls]
    assert all(n < 50 for n in stats.lengths) if falls else stats.lengths == [5, 5]
    assert fell({"TimeLimit.truncated": True}) is False and fell({"TimeLimit.truncated": False}) is True


def test_write_video_writes_an_mp4_of_the_frames(tmp_path):
    import imageio.v3 as iio

    frames = [np.full((16, 16, 3), i * 40, dtype=np.uint8) for i in range(5)]
    path = ev.write_video(frames, tmp_path / "clip.mp4", fps=10)
    assert path == tmp_path / "clip.mp4" and os.listdir(tmp_path) == ["clip.mp4"]  # imageio-ffmpeg: in the train extra
    back = iio.imread(path)
    assert back.shape == (5, 16, 16, 3) and abs(float(back[-1].mean()) - 160) < 5


def test_the_train_extra_installs_every_optional_feature():
    import tomllib

    from agents.extras import OPTIONAL, missing

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    declared = {re.split(r"[<>=\[ ]", d)[0].lower()
                for d in project["dependencies"] + project["optional-dependencies"]["train"]}
    for feature, (modules, _) in OPTIONAL.items():
        assert {m.replace("_", "-") for m in modules} <= declared, feature
        assert missing(feature) is None, feature  # progress bar, TensorBoard and mp4 work out of the box


def test_same_seed_gives_the_same_policy(tmp_path):
    def params(name: str) -> list[np.ndarray]:
        run = train(Args(algo="ppo", env_id="Pendulum-v1", seed=5, n_timesteps=128, out=str(tmp_path / name), vec="dummy",
                         eval_freq=0, final_eval_episodes=0, progress_bar=False, tensorboard=False, verbose=0))
        model = ALGOS["ppo"].load(run / "model.zip", device="cpu")
        return [p.detach().numpy().copy() for p in model.policy.parameters()]

    for x, y in zip(params("a"), params("b")):
        np.testing.assert_array_equal(x, y)


def test_sac_trains_and_evaluates_without_normalisation(tmp_path):
    run = train(Args(algo="sac", env_id="Pendulum-v1", seed=1, out=str(tmp_path / "sac"), vec="dummy", eval_freq=0,
                     final_eval_episodes=1, progress_bar=False, tensorboard=False, verbose=0))
    assert (run / "model.zip").is_file() and not (run / "vecnormalize.pkl").exists()
    record = json.loads((run / "run.json").read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert record["final_eval"]["gain"]["sem_return"] is None  # one episode: no sem, written as null (not NaN)
    result = ev.evaluate_run(run, episodes=1)
    assert np.isfinite(result["policy"]["mean_return"])


# ---- the humanoid entry against the real env (once it is registered) ------------------------------
def _humanoid_registered() -> bool:
    import propgc_env  # noqa: F401

    return HUMANOID in gym.registry


@pytest.mark.skipif(not _humanoid_registered(), reason="propgc_env/HumanoidBalance-v0 not registered yet")
def test_humanoid_entry_builds_its_env_with_a_matching_action_box():
    config = load_train_config(config_path("ppo"), HUMANOID)
    env = gym.make(HUMANOID, **config.env_kwargs)
    try:
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)
        _, reward, _, _, info = env.step(np.zeros(env.action_space.shape, dtype=env.action_space.dtype))
        assert np.isfinite(reward) and "reward_terms" in info
    finally:
        env.close()


def test_chatter_and_high_frequency_power_of_known_signals():
    from agents.smoothness import chatter, high_freq_power

    t = np.arange(250) / 50.0  # 5 s at 50 Hz
    constant = np.full((250, 3), 0.3)
    assert chatter(constant) == 0.0 and high_freq_power(constant, 50.0) == 0.0
    assert high_freq_power(np.sin(2 * np.pi * 10.0 * t), 50.0) == pytest.approx(1.0)
    assert high_freq_power(np.sin(2 * np.pi * 1.0 * t), 50.0) == pytest.approx(0.0, abs=1e-12)
    assert high_freq_power(np.sin(2 * np.pi * 10.3 * t[:233]), 50.0) > 0.99  # off a bin: leakage stays above 5 Hz
    both = np.stack([np.sin(2 * np.pi * 10.0 * t), np.sin(2 * np.pi * 1.0 * t)], axis=1)
    assert high_freq_power(both, 50.0) == pytest.approx(0.5)  # pooled over the entries, by power
    alternating = np.tile([1.0, -1.0], 25)
    assert chatter(alternating) == 2.0 and high_freq_power(alternating, 50.0) == pytest.approx(1.0)
    assert np.isnan(high_freq_power(np.array([0.0, 1.0, 0.0]), 50.0))  # too short for a spectrum
    assert high_freq_power(np.sin(2 * np.pi * 4.0 * t), 10.0) == 0.0  # nothing above 5 Hz below a 5 Hz Nyquist
    with pytest.raises(ValueError, match="rate_hz"):
        high_freq_power(constant, 0.0)


def test_the_size_of_the_motion_above_5_hz_is_the_rms_of_that_part_whatever_the_slow_part_does():
    from agents.smoothness import high_freq_power, high_freq_rms

    t = np.arange(250) / 50.0
    fast = 0.02 * np.sin(2 * np.pi * 10.0 * t)
    assert high_freq_rms(fast, 50.0) == pytest.approx(0.02 / np.sqrt(2), rel=1e-9)
    assert high_freq_rms(0.3 * np.sin(2 * np.pi * 1.0 * t), 50.0) == pytest.approx(0.0, abs=1e-12)
    assert high_freq_rms(np.full((250, 2), 0.3), 50.0) == 0.0
    for slow in (0.0, 0.05, 0.5):                     # the share falls as the slow part grows; the size does not
        a = fast + slow * np.sin(2 * np.pi * 0.4 * t)
        assert high_freq_rms(a, 50.0) == pytest.approx(0.02 / np.sqrt(2), rel=1e-9)
    assert high_freq_power(fast + 0.5 * np.sin(2 * np.pi * 0.4 * t), 50.0) < 0.01
    both = np.stack([fast, np.zeros_like(fast)], axis=1)  # the mean over the entries
    assert high_freq_rms(both, 50.0) == pytest.approx(0.02 / 2, rel=1e-9)
    assert np.isnan(high_freq_rms(np.array([0.0, 1.0, 0.0]), 50.0))
    with pytest.raises(ValueError, match="rate_hz"):
        high_freq_rms(fast, -1.0)


def test_evaluate_measures_the_clipped_actions_the_env_received():
    """Pendulum's box is [-2, 2] at 20 Hz: a policy asking for ±10 sends ±2, every step."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: Monitor(gym.make("Pendulum-v1"))])
    try:
        flip = iter(range(10**6))
        stats = ev.run_episodes(venv, lambda obs: np.full((1, 1), 10.0 if next(flip) % 2 else -10.0), 1, 0)
        held = ev.run_episodes(venv, lambda obs: np.full((1, 1), 10.0), 1, 0)
    finally:
        venv.close()
    assert stats.chatter == [4.0] and stats.high_freq_power == [pytest.approx(1.0)]
    assert held.chatter == [0.0] and held.high_freq_power == [0.0]
    assert held.summary()["chatter"] == 0.0 and "posture_rms" not in held.summary()


def test_chatter_separates_the_policys_stance_from_its_motion():
    """agents.chatter on a shipped policy: the zero action and the held mean stance do not move
    (chatter 0), the policy does; the reward terms add up to each arm's return."""
    from agents.chatter import arms, chatter

    assert chatter(np.array([[0.0, 1.0], [0.5, 0.0], [0.5, 0.5]])) == pytest.approx((0.5 + 1 + 0 + 0.5) / 4)
    assert chatter(np.zeros((1, 3))) == 0.0
    rows = arms(str(ROOT / "models" / "ppo_hrp4_class_v2_model_only"), "default", 1, 20000)
    assert set(rows) == {"policy", "zero action", "held mean stance"}
    assert rows["zero action"]["chatter"] == 0.0 and rows["held mean stance"]["chatter"] == 0.0
    assert rows["policy"]["chatter"] > 0.0
    for row in rows.values():
        terms = sum(v for k, v in row.items() if k not in ("return", "chatter"))
        assert terms == pytest.approx(row["return"])


def test_push_limit_finds_the_falling_force_below_the_capture_bound():
    """agents.push_limit on a shipped policy, one direction: the capture-point bound is
    optimistic, so the backbone alone falls from a push below it (and survives 0.3 of it, as
    tests/test_capture.py shows); the bisection brackets the policy's limit too."""
    from agents.push_limit import FORCE_RANGE, limits, markdown

    (row,) = limits(str(ROOT / "models" / "ppo_hrp4_class_v2_model_only"), directions=1)
    assert 0.3 < row["backbone"] / row["bound"] < 1.0, row
    assert FORCE_RANGE[0] < row["policy"] < FORCE_RANGE[1], row
    assert -180.0 <= row["azimuth"] <= 180.0
    assert markdown([row], 0.1).splitlines()[2].startswith(f"| 0 | {row['azimuth']:.0f} |")


@pytest.mark.parametrize("module", ["agents.chatter", "agents.push_limit"])
def test_chatter_and_push_limit_refuse_a_run_that_is_not_a_humanoid_balance_run(module, ppo_run, tmp_path):
    """A Pendulum run (no scenario, no reward terms) and a folder that is no run: one line, exit 2."""
    for run in (ppo_run, tmp_path):
        proc = subprocess.run([sys.executable, "-m", module, str(run)], cwd=ROOT, env=SUBPROCESS_ENV,
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, proc.stderr[-2000:]
        assert proc.stderr.strip().splitlines()[-1].startswith(f"{module}: error: "), proc.stderr[-2000:]


def test_rl_zoo3_trains_on_our_ppo_file_as_it_is_in_the_repository(tmp_path):
    """configs/agents/ppo.yml is rl-baselines3-zoo's format (issue 17): ``rl_zoo3.train`` reads the
    v4 entry unchanged (floats with a dot, the zoo's policy_kwargs string) and trains one rollout."""
    pytest.importorskip("rl_zoo3")
    config = Path(__file__).resolve().parents[1] / "configs" / "agents" / "ppo.yml"
    proc = subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "propgc_env/HumanoidBalance-v4",
                           "--gym-packages", "propgc_env", "-conf", str(config), "-n", "2048", "--log-folder", "logs",
                           "--eval-freq", "-1", "--save-freq", "-1", "--seed", "0"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    saved = list((tmp_path / "logs" / "ppo").glob("*/propgc_env-HumanoidBalance-v4.zip"))
    assert len(saved) == 1
    from stable_baselines3 import PPO
    model = PPO.load(saved[0], device="cpu")
    assert model.policy.action_net.out_features == gym.make("propgc_env/HumanoidBalance-v4").action_space.shape[0]


def test_the_zoo_policy_kwargs_string_is_read_without_evaluating_it():
    from agents.config import zoo_policy_kwargs
    assert zoo_policy_kwargs("dict(net_arch=dict(pi=[64, 64], vf=[64]), activation_fn=nn.Tanh, log_std_init=-1.5, "
                             "ortho_init=False)") == {"net_arch": {"pi": [64, 64], "vf": [64]}, "activation_fn": "tanh",
                                                      "log_std_init": -1.5, "ortho_init": False}
    assert zoo_policy_kwargs("{'net_arch': (32, 32), 'activation_fn': th.nn.ReLU}") == {"net_arch": [32, 32],
                                                                                      "activation_fn": "relu"}
    for bad in ("__import__('os').system('true')", "dict(a=open('x'))", "dict(**x)", "nn.Sigmoid2", "[1, 2]", "dict(a="):
        with pytest.raises(ValueError, match="policy_kwargs"):
            zoo_policy_kwargs(bad)


def test_agent_configs_refuse_an_alias_bomb_but_take_merge_keys(tmp_path):
    """Agent files go through propgc_env.yamlfile: ``<<: *base`` works (the shipped files use it); an
    alias anywhere else, or merges that expand past MAX_NODES, is one ValueError in well under a second."""
    from agents.config import load_agent_file
    base = "Pendulum-v1: &base\n  n_timesteps: 64\n  policy: MlpPolicy\n"
    merged = tmp_path / "ppo.yml"
    merged.write_text(base + "Other-v0:\n  <<: *base\n  n_timesteps: 128\n")
    assert load_agent_file(merged)["Other-v0"].n_timesteps == 128
    bomb = tmp_path / "bomb.yml"
    bomb.write_text("a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
                    "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nPendulum-v1: {n_timesteps: 64, env_kwargs: {x: *c}}\n")
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="alias"):
        load_agent_file(bomb)
    lines = ["m0: &m0 {a: 1, b: 2}"] + [f"m{i}: &m{i} {{x: {{<<: *m{i - 1}}}, y: {{<<: *m{i - 1}}}, z: {{<<: *m{i - 1}}}}}"
                                        for i in range(1, 14)]
    deep = tmp_path / "deep.yml"
    deep.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="more than"):
        load_agent_file(deep)
    assert time.perf_counter() - t0 < 1.0


def _report_sigint(queue) -> None:
    """A spawned process's first act: say how it handles SIGINT (before any code of ours sets it)."""
    queue.put(str(signal.getsignal(signal.SIGINT)))


def test_workers_start_with_the_signals_ignored_and_the_main_handler_comes_back():
    """Issue 17's audit: a Ctrl-C during a resume's start-up killed half-started SubprocVecEnv
    workers (BrokenPipe tracebacks). While make_vec_env starts them (agents.envs._signals_ignored),
    a process spawned then ignores SIGINT from its first instruction; afterwards the main process's
    handler is back."""
    import multiprocessing as mp

    from agents.envs import _signals_ignored

    ctx = mp.get_context("spawn")
    before = signal.getsignal(signal.SIGINT)
    queue = ctx.Queue()
    with _signals_ignored():
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN == signal.getsignal(signal.SIGTERM)
        child = ctx.Process(target=_report_sigint, args=(queue,))
        child.start()
    assert signal.getsignal(signal.SIGINT) is before
    assert queue.get(timeout=120) == str(signal.SIG_IGN)
    child.join(timeout=60)
