"""agents/: typed configs, a tiny PPO/SAC train on Pendulum-v1, evaluation of the saved run.

Fast (seconds): the Pendulum-v1 entries of configs/agents/{ppo,sac}.yml train a few hundred steps.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from agents import evaluate as ev
from agents.cli import field_docs, parse_args
from agents.config import (
    PPOHyperparams,
    TrainConfig,
    config_path,
    load_agent_file,
    load_train_config,
    parse_overrides,
)
from agents.jsonio import jsonable, write_json
from agents.train import Args, train

HUMANOID = "propgc_env/HumanoidBalance-v0"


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


def test_unknown_field_is_a_value_error_naming_it(tmp_path):
    path = write(tmp_path, "Pendulum-v1:\n  n_timesteps: 100\n  n_step: 64\n")
    with pytest.raises(ValueError, match=r"unknown field 'n_step'.*did you mean 'n_steps'"):
        load_train_config(path, "Pendulum-v1")


def test_unknown_normalize_field_is_named(tmp_path):
    path = write(tmp_path, "Pendulum-v1:\n  n_timesteps: 100\n  normalize: {norm_ob: true}\n")
    with pytest.raises(ValueError, match=r"normalize.*unknown field 'norm_ob'"):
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
    [("tau: 0", "tau"), ("tau: 1.5", "tau"), ("learning_starts: -1", "learning_starts"), ("gradient_steps: 0", "gradient_steps"),
     ("ent_coef: autoo", "ent_coef"), ("ent_coef: auto_0", "ent_coef"), ("ent_coef: .nan", "ent_coef"),
     ("target_entropy: big", "target_entropy")],
)
def test_sac_out_of_range_field_is_named(tmp_path, line, field):
    path = write(tmp_path, f"Pendulum-v1:\n  n_timesteps: 100\n  {line}\n", "sac.yml")
    with pytest.raises(ValueError, match=rf"field '{field}' must"):
        load_train_config(path, "Pendulum-v1")


def test_in_range_string_forms_are_accepted(tmp_path):
    path = write(tmp_path, "Pendulum-v1:\n  n_timesteps: 100\n  ent_coef: auto_0.1\n  target_entropy: auto\n  learning_starts: 0\n",
                 "sac.yml")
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


@pytest.mark.parametrize("argv", [["--n-eval-episodes", "0"], ["--final-eval-episodes", "-1"]])
def test_train_cli_rejects_too_few_evaluation_episodes(argv, capsys):
    with pytest.raises(SystemExit):
        parse_args(Args, argv)
    assert "episodes must be >= " in capsys.readouterr().err
    Args(final_eval_episodes=0)  # 0 skips the final evaluation
    with pytest.raises(ValueError, match="n-eval-episodes"):
        Args(n_eval_episodes=0)


@pytest.mark.parametrize("argv, message", [(["run", "--episodes", "0"], "--episodes must be >= 1"),
                                           (["run", "--suite", "default", "--video", "x.mp4"], "cannot be combined with --suite")])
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


def test_eval_file_labels_keep_numbers_whole_and_stay_file_names():
    assert ev._label({"g": 9.0}) != ev._label({"g": 9.5})
    assert ev._label({"g": 9.5, "scenario": "configs/scenarios/hard.yaml"}) == "g=9.5,scenario=hard"
    assert ev._label({"gains": [1, 2]}) != ev._label({"gains": [12]})
    assert "/" not in ev._label({"robot": "a/b.xml"}) and ev._label({"a": "1,b=2"}) != ev._label({"a": 1, "b": 2})


# ---- a tiny PPO run on Pendulum-v1 ----------------------------------------------------------------
@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "ppo_pendulum"
    # subproc: the env thunks must pickle into fresh processes, as on the humanoid.
    return train(Args(algo="ppo", env_id="Pendulum-v1", seed=3, out=str(out), vec="subproc", eval_freq=128,
                      n_eval_episodes=1, final_eval_episodes=2, progress_bar=False, verbose=0))


def test_train_writes_model_vecnormalize_config_and_run_record(ppo_run):
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "args.yml", "run.json", "evaluations.npz",
                 "best/model.zip", "best/vecnormalize.pkl"):
        assert (ppo_run / name).is_file(), name
    run = json.loads((ppo_run / "run.json").read_text())
    assert (run["algo"], run["env_id"], run["seed"], run["n_envs"]) == ("ppo", "Pendulum-v1", 3, 2)
    assert run["n_timesteps"] >= 256 and run["steps_per_s"] > 0
    final = run["final_eval"]
    assert final["policy"]["episodes"] == 2 and final["zero_action"]["lengths"] == [200, 200]
    assert np.isfinite(final["policy"]["mean_return"]) and np.isfinite(final["gain"]["mean_return"])
    assert ev.load_run_config(ppo_run) == load_train_config(config_path("ppo"), "Pendulum-v1")


def test_loaded_vecnormalize_is_frozen_and_equals_the_saved_statistics(ppo_run):
    with open(ppo_run / "vecnormalize.pkl", "rb") as fh:
        saved = pickle.load(fh)
    assert saved.obs_rms.count >= 256  # the statistics of training, not a fresh VecNormalize
    config = ev.load_run_config(ppo_run)
    venv = ev.make_eval_env(config, ppo_run / "vecnormalize.pkl")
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


def test_evaluate_gives_finite_paired_reproducible_scores(ppo_run):
    a = ev.evaluate_run(ppo_run, episodes=2, zero_action=True, seed=7)
    b = ev.evaluate_run(ppo_run, episodes=2, zero_action=True, seed=7)
    assert a["policy"]["returns"] == b["policy"]["returns"]  # deterministic policy, seeded resets
    for arm in ("policy", "zero_action"):
        assert np.all(np.isfinite(a[arm]["returns"])) and a[arm]["lengths"] == [200, 200]
        assert a[arm]["fall_rate"] == 0.0  # Pendulum only ends by its time limit
    diff = np.subtract(a["policy"]["returns"], a["zero_action"]["returns"])
    assert a["gain"]["mean_return"] == pytest.approx(diff.mean())


def test_evaluate_cli_writes_json_and_suite_writes_a_markdown_row_per_setting(ppo_run, capsys):
    result = ev.main([str(ppo_run), "--episodes", "1", "--zero-action", "--env-kwargs", "g=9.0"])
    assert (ppo_run / "eval_g=9.0.json").is_file() and result["env_kwargs"] == {"g": 9.0}
    saved = json.loads((ppo_run / "eval_g=9.0.json").read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    assert saved["gain"]["sem_return"] is None  # one episode: no sem, written as null (not NaN)
    assert "zero-action" in capsys.readouterr().out
    ev.main([str(ppo_run), "--episodes", "1", "--suite", "g=10.0", "g=5.0"])
    table = (ppo_run / "eval_suite.md").read_text().splitlines()
    assert table[0].startswith("| setting | policy return | zero-action return | gain")
    assert [row.split("|")[1].strip() for row in table[2:4]] == ["g=10.0", "g=5.0"]


def test_suite_loads_and_checks_the_run_once(ppo_run, monkeypatch):
    calls = []
    monkeypatch.setattr(ev, "warn_if_env_changed", lambda run_dir, env_id: calls.append(env_id) or False)
    results, _ = ev.evaluate_suite(ppo_run, {"a": {"g": 10.0}, "b": {"g": 5.0}}, episodes=1)
    assert calls == ["Pendulum-v1"] and [r["env_kwargs"] for r in results.values()] == [{"g": 10.0}, {"g": 5.0}]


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
    assert ev.fell({"TimeLimit.truncated": True}) is False and ev.fell({"TimeLimit.truncated": False}) is True


def test_write_video_produces_a_file_even_without_an_mp4_writer(tmp_path):
    frames = [np.full((16, 16, 3), i * 20, dtype=np.uint8) for i in range(5)]
    path = ev.write_video(frames, tmp_path / "clip.mp4", fps=10)
    assert path.is_file() and path.stat().st_size > 0 and path.suffix in (".mp4", ".gif")


def test_evaluate_warns_once_when_the_env_source_changed_under_a_run(tmp_path, capsys):
    from agents.train import env_fingerprint

    now = env_fingerprint("Pendulum-v1")
    assert now["entry_point"] == "gymnasium.envs.classic_control.pendulum:PendulumEnv" and len(now["package_sha256"]) == 64
    assert set(now) == {"entry_point", "package_sha256"}
    (tmp_path / "run.json").write_text(json.dumps({"env_source": now}))
    assert ev.warn_if_env_changed(tmp_path, "Pendulum-v1") is False
    # An old run.json also has the module hash: it is ignored, the package hash decides.
    (tmp_path / "run.json").write_text(json.dumps({"env_source": {**now, "source_sha256": "1" * 64}}))
    assert ev.warn_if_env_changed(tmp_path, "Pendulum-v1") is False
    assert capsys.readouterr().err == ""
    (tmp_path / "run.json").write_text(json.dumps({"env_source": {**now, "package_sha256": "0" * 64}}))
    assert ev.warn_if_env_changed(tmp_path, "Pendulum-v1") is True
    assert capsys.readouterr().err.count("changed since this run was trained") == 1


# ---- seeding and SAC ----------------------------------------------------------------------------
def test_same_seed_gives_the_same_policy(tmp_path):
    def params(name: str) -> list[np.ndarray]:
        run = train(Args(algo="ppo", env_id="Pendulum-v1", seed=5, n_timesteps=128, out=str(tmp_path / name), vec="dummy",
                         eval_freq=0, final_eval_episodes=0, progress_bar=False, verbose=0))
        model = ev.ALGOS["ppo"].load(run / "model.zip", device="cpu")
        return [p.detach().numpy().copy() for p in model.policy.parameters()]

    for x, y in zip(params("a"), params("b")):
        np.testing.assert_array_equal(x, y)


def test_sac_trains_and_evaluates_without_normalisation(tmp_path):
    run = train(Args(algo="sac", env_id="Pendulum-v1", seed=1, out=str(tmp_path / "sac"), vec="dummy", eval_freq=0,
                     final_eval_episodes=1, progress_bar=False, verbose=0))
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
